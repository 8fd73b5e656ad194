"""Sensors: joint encoders, force/torque sensors and accelerometers, all seeded.

A controller sees only what these report. The force/torque sensor is where the project's
wrench convention meets a physical sensor: the sensor reads the wrench the environment
exerts ON the sensor, in the sensor frame S; :func:`wrench_from_reading` turns that into
``h``, the wrench the robot exerts on the environment, in W — the one place this conversion
is made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from ..robots.state import IDENTITY_ROTATION
from .signal import DelayLine, LowPass

if TYPE_CHECKING:  # pragma: no cover
    from ..sensing.pipeline import FTProcessing
    from ..sensing.tool import ToolLoad


def reading_from_wrench(h_W: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
    """(6,) what a sensor in frame S reads when the robot exerts h (in W) on the environment:
    the reaction ``−h``, expressed in S."""
    return _rotated_negated(R_WS if R_WS is IDENTITY_ROTATION else R_WS.T, h_W)  # Iᵀ = I, kept recognisable


def wrench_from_reading(r_S: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
    """(6,) the wrench h the robot exerts on the environment, in W, from a sensor reading
    r_S (the wrench on the sensor, in S). The inverse of :func:`reading_from_wrench`."""
    return _rotated_negated(R_WS, r_S)


_matmul, _dot, _negative, _empty, _isfinite = np.matmul, np.dot, np.negative, np.empty, math.isfinite
#: the strides [bytes] of a float (3, 3) matrix in C and in Fortran order, and of a float vector
#: in one block: the layouts in which ``np.dot`` and ``np.matmul`` make the same BLAS call
_BLAS_MATRIX_STRIDES = frozenset({(24, 8), (8, 24)})
_UNIT_STRIDE = (8,)
_F64 = np.dtype(float)
#: six zeros, read-only: ``x + ZEROS6`` is ``x + 0.0`` entry for entry (the same IEEE sums)
#: without numpy's handling of a Python scalar operand (a third of the addition's cost)
ZEROS6 = np.zeros(6)
ZEROS6.setflags(write=False)


def _rotated_negated(R: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(6,) ``−[R w_f; R w_μ]`` for a (3, 3) rotation R and a wrench w = [w_f; w_μ] (6,):
    each half rotated by its own product, written in place (the numbers of
    ``−concatenate((R @ w[:3], R @ w[3:]))``, without its temporaries; run twice per force
    sensor and control step).

    Each product is ``R @ x`` written into ``out``. For a float R in C or Fortran order and
    a float w in one block (every reading here) it is formed by ``np.dot(R, x, out)``, which
    makes the same BLAS call as ``np.matmul`` (dgemv, one transposition flag for each memory
    order of R: the same kernel once the CBLAS layer has turned a row-major call into its
    column-major twin) with less of the ufunc machinery around it; other layouts, for which
    matmul may take its own loop, keep matmul (both tested bit for bit).

    R the shared identity (:data:`~forcecontrol.robots.state.IDENTITY_ROTATION`, a frame
    aligned with the world) and w finite: ``−(w + 0.0)``, the product's floats without it
    (0.0 added as an array of zeros, :data:`ZEROS6`).
    Each entry of ``I @ x`` is x_i plus products 0 · x_j, exact zeros, on the product's +0
    accumulator: x_i + 0.0 whatever the kernel's order or fusing (−0 becomes +0; tested bit
    for bit). A non-finite w takes the product (0 · ∞ is NaN there)."""
    if R is IDENTITY_ROTATION and type(w) is np.ndarray and w.shape == (6,) and w.dtype is _F64 \
            and _isfinite(sum(w.tolist())):
        out = w + ZEROS6
        return _negative(out, out)
    out = _empty(6)
    product = _dot if (type(R) is np.ndarray and R.strides in _BLAS_MATRIX_STRIDES and type(w) is np.ndarray
                       and w.strides == _UNIT_STRIDE and w.dtype is R.dtype is _F64) else _matmul
    product(R, w[:3], out[:3])
    product(R, w[3:], out[3:])
    return _negative(out, out)


@dataclass(frozen=True)
class EncoderSpec:
    """Joint encoders.

    resolution_rad: quantization step of q [rad] (0: none).
    noise_std_rad: white noise on q [rad].
    velocity_noise_std: white noise on q̇ [rad/s].
    """

    resolution_rad: float = 0.0
    noise_std_rad: float = 0.0
    velocity_noise_std: float = 0.0

    def __post_init__(self) -> None:
        positive(self.resolution_rad, "encoders.resolution_rad", allow_zero=True)
        positive(self.noise_std_rad, "encoders.noise_std_rad", allow_zero=True)
        positive(self.velocity_noise_std, "encoders.velocity_noise_std", allow_zero=True)


@dataclass(frozen=True)
class ForceSensorSpec:
    """A six-axis force/torque sensor at a robot frame.

    name: key of the reading in ``Observation.wrenches``.
    frame: the sensor frame S.
    contacts: names of the contacts/constraints whose wrenches it feels (moments carried
        to S's origin); default all those acting at ``frame``.
    noise_std: (6,) white noise std in S [N, N m]; scalar broadcasts.
    bias: (6,) constant offset in S [N, N m].
    delay_samples: transport delay in control samples.
    cutoff_hz: first-order low-pass cutoff [Hz]; None for none.
    saturation: (6,) range ± in S [N, N m], applied to the raw reading before the filter
        and the delay; None for none.
    tool: the tool the sensor carries (:class:`~forcecontrol.sensing.tool.ToolLoad`: mass,
        centre of mass in S), whose weight it feels; None for none. It must be mass the
        plant already carries beyond the sensor (read it from the robot model with
        :func:`~forcecontrol.sensing.tool.tool_from_model`), never an extra body.
    processing: the sensor's software run on each reading
        (:class:`~forcecontrol.sensing.pipeline.FTProcessing`: tare, tool gravity
        compensation, low-pass, deadband, the wrench carried to the TCP); None: the raw
        reading is reported.
    """

    name: str
    frame: str
    contacts: tuple[str, ...] | None = None
    noise_std: float | Sequence[float] = 0.0
    bias: float | Sequence[float] = 0.0
    delay_samples: int = 0
    cutoff_hz: float | None = None
    saturation: float | Sequence[float] | None = None
    tool: "ToolLoad | None" = None
    processing: "FTProcessing | None" = None


@dataclass(frozen=True)
class AccelerometerSpec:
    """A three-axis accelerometer at a robot frame, reporting the frame origin's linear
    acceleration p̈ in W [m/s²] (gravity excluded).

    noise_std [m/s²], delay_samples, cutoff_hz as for the force sensor.
    """

    name: str
    frame: str
    noise_std: float = 0.0
    delay_samples: int = 0
    cutoff_hz: float | None = None


class Encoders:
    def __init__(self, spec: EncoderSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        # ideal encoders (the default): the readings are copies of q and q̇
        self._ideal = not (spec.noise_std_rad > 0 or spec.resolution_rad > 0 or spec.velocity_noise_std > 0)

    def measure(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._ideal:
            return q.copy(), qd.copy()
        s = self.spec
        qm = q
        if s.noise_std_rad > 0:
            qm = qm + self.rng.normal(0.0, s.noise_std_rad, q.shape)
        if s.resolution_rad > 0:
            qm = np.round(qm / s.resolution_rad) * s.resolution_rad
        qdm = qd
        if s.velocity_noise_std > 0:
            qdm = qdm + self.rng.normal(0.0, s.velocity_noise_std, qd.shape)
        return qm.copy(), qdm.copy()


#: readings of a force sensor's noise drawn at once
_NOISE_ROWS = 256


class ForceSensor:
    """Runs a :class:`ForceSensorSpec`: the raw reading in S, the contacts' reaction plus the
    tool's weight (:mod:`forcecontrol.sensing.tool`, eq. 1, with the plant's gravity g_W),
    bias and noise; saturation (the gauges' range, before any digital processing),
    low-pass, delay; then either back to ``h`` in W, or through the sensor's software
    (``spec.processing``: :class:`~forcecontrol.sensing.pipeline.InLoopFTPipeline`, which
    uses the orientation R_WS of the present sample).

    Neglected: the tool's inertial load. A tool of mass m whose centre of mass accelerates
    by a_c loads the sensor with ``m (g − a_c)``, not ``m g`` (and a moment of its rotational
    inertia); only the weight is felt here. In the demo's approach (the Panda's hand,
    0.73 kg; the TCP's acceleration, measured on the run, peaks at 0.50 m/s² in free space,
    2.8 m/s² in the 0.1 s after the impact and stays under 0.1 m/s² over the settle window)
    that is 0.37 N before contact, up to 2.1 N over the impact's transient and under
    0.07 N at rest, where the claims are measured. Including it would need q̈ at every
    step (a second solve of the dynamics) and the tool's inertia tensor.

    g_W: (3,) gravity in W [m/s²] (the plant's), for the tool's weight.
    """

    def __init__(self, spec: ForceSensorSpec, dt: float, rng: np.random.Generator,
                 g_W: Sequence[float] | np.ndarray = (0.0, 0.0, -9.81)) -> None:
        f = f"sensors.{spec.name}"
        self.spec = spec
        self.rng = rng
        self.noise = as_vector(spec.noise_std, 6, f"{f}.noise_std")
        if np.any(self.noise < 0):
            raise ConfigError(f"{f}.noise_std: expected non-negative values, got {self.noise.tolist()}")
        self.bias = as_vector(spec.bias, 6, f"{f}.bias")
        self.saturation = None if spec.saturation is None else as_vector(spec.saturation, 6, f"{f}.saturation")
        if self.saturation is not None and np.any(self.saturation <= 0):
            raise ConfigError(f"{f}.saturation: expected positive ranges, got {self.saturation.tolist()}")
        self.delay = DelayLine(spec.delay_samples, f"{f}.delay_samples")
        self.lowpass = LowPass(spec.cutoff_hz, dt, f"{f}.cutoff_hz")
        # whether the filter or the delay changes a reading (both pass it through otherwise)
        self._filtered = self.lowpass.alpha != 1.0 or self.delay.samples > 0
        self._noisy = bool(np.any(self.noise > 0))
        # the standard normal samples of the noise, drawn _NOISE_ROWS readings at a time: the
        # same numbers, in the same order, as one draw of six per reading
        self._unit_noise = np.empty((0, 6))
        self._noise_row = 0
        self.g_W = as_vector(g_W, 3, "g_W")
        from ..sensing.pipeline import InLoopFTPipeline
        from ..sensing.tool import ToolLoad

        if spec.tool is not None and not isinstance(spec.tool, ToolLoad):
            raise ConfigError(f"{f}.tool: expected a ToolLoad (mass, centre of mass in S) or None, "
                              f"got {type(spec.tool).__name__}")
        self.tool = spec.tool
        self.pipeline = None if spec.processing is None else \
            InLoopFTPipeline(spec.processing, dt, self.g_W, f"{f}.processing")

    def reset(self) -> None:
        self.delay.reset()
        self.lowpass.reset()
        if self.pipeline is not None:
            self.pipeline.reset()

    def measure(self, h_W: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
        """(6,) measured h in W from the true total wrench h_W at the sensor origin: at the
        sensor's origin, or with ``processing`` at its TCP, compensated."""
        r = reading_from_wrench(h_W, R_WS)
        r += self.bias  # in the fresh reading: the numbers of r + bias
        if self.tool is not None:
            r = r + self.tool.reading(R_WS, self.g_W)
        if self._noisy:
            if self._noise_row == len(self._unit_noise):
                self._unit_noise, self._noise_row = self.rng.normal(0.0, 1.0, (_NOISE_ROWS, 6)), 0
            r = r + self._unit_noise[self._noise_row] * self.noise
            self._noise_row += 1
        if self.saturation is not None:
            r = np.clip(r, -self.saturation, self.saturation)
        if self._filtered:
            r = self.delay(self.lowpass(r))
        if self.pipeline is not None:
            return self.pipeline(r, R_WS)
        return wrench_from_reading(r, R_WS)


class Accelerometer:
    def __init__(self, spec: AccelerometerSpec, dt: float, rng: np.random.Generator) -> None:
        f = f"sensors.{spec.name}"
        self.spec = spec
        self.rng = rng
        self.noise = positive(spec.noise_std, f"{f}.noise_std", allow_zero=True)
        self.delay = DelayLine(spec.delay_samples, f"{f}.delay_samples")
        self.lowpass = LowPass(spec.cutoff_hz, dt, f"{f}.cutoff_hz")
        # whether the filter or the delay changes a reading (both pass it through otherwise)
        self._filtered = self.lowpass.alpha != 1.0 or self.delay.samples > 0

    def reset(self) -> None:
        self.delay.reset()
        self.lowpass.reset()

    def measure(self, a_W: np.ndarray) -> np.ndarray:
        a = a_W
        if self.noise > 0:
            a = a + self.rng.normal(0.0, self.noise, 3)
        if self._filtered:
            a = self.delay(self.lowpass(a))
        return a.copy()

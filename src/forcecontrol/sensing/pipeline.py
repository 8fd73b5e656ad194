"""The processing chain of a wrist force/torque sensor, from a raw reading to the contact
wrench at the tool centre point (TCP), in the project's convention.

For a raw reading r (in S, the wrench on the sensor: :mod:`.tool`), each sample:

1. bias and tool removed: ``c = r − b − r_tool(R_WS)`` (b from :meth:`FTPipeline.tare` or a
   payload identification, r_tool from :class:`~forcecontrol.sensing.tool.ToolLoad`);
2. low-pass: the first-order filter of :class:`~forcecontrol.sim.signal.LowPass` (cutoff
   f_c), whose phase lag at f is :func:`lowpass_phase_lag_deg` (→ atan(f/f_c) well below the
   sampling rate: 45° at f_c, so a force loop of bandwidth near f_c loses that margin);
3. deadband: each axis ``sign(x) max(|x| − w, 0)`` (continuous, no jump at ±w; it removes
   noise and a residual bias of at most w, and biases every larger value by w toward zero);
4. to the project's wrench h (what the robot exerts on the environment, in W, moment about
   S's origin): ``h = −blockdiag(R_WS, R_WS) c`` (:func:`~forcecontrol.sim.sensors.wrench_from_reading`);
5. carried to the TCP at ``p_TCP = p_S + R_WS t_S``: ``μ_TCP = μ_S + (p_S − p_TCP) × f``
   (:func:`~forcecontrol.spatial.transport_wrench`).

In the loop (:class:`FTProcessing`, run by a simulated sensor through :class:`InLoopFTPipeline`):
the bias is tared over the first ``tare_samples`` readings, taken in free space (the robot at
rest or moving slowly toward the contact), as the mean of ``r_k − r_tool(R_WS,k)``; the
controller is given a zero wrench over those samples, then the chain above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from ..sim.sensors import wrench_from_reading
from ..sim.signal import LowPass
from ..spatial import check_rotation, transport_wrench
from .tool import ToolLoad


def deadband(x: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Per axis ``sign(x) max(|x| − w, 0)`` (w ≥ 0)."""
    return np.sign(x) * np.maximum(np.abs(x) - width, 0.0)


def lowpass_phase_lag_deg(f_hz: float, cutoff_hz: float, dt: float | None = None) -> float:
    """Phase lag [deg] at frequency f of the first-order low-pass of cutoff f_c: the
    continuous ``atan(f/f_c)``, or with ``dt`` the sampled filter's exact
    ``arg(1 − (1 − α) e^{−jωT})`` (α = 1 − e^{−2π f_c T}, :class:`~forcecontrol.sim.signal.LowPass`)."""
    positive(cutoff_hz, "cutoff_hz")
    positive(f_hz, "f_hz", allow_zero=True)
    if dt is None:
        return math.degrees(math.atan(f_hz / cutoff_hz))
    positive(dt, "dt")
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)
    w = 2.0 * math.pi * f_hz * dt
    return math.degrees(math.atan2((1.0 - a) * math.sin(w), 1.0 - (1.0 - a) * math.cos(w)))


class FTPipeline:
    """The chain of the module docstring.

    Parameters
    ----------
    dt: sample period [s] (for the low-pass).
    tool: the tool's load (default none).
    bias: (6,) sensor bias b in S [N, N m] (default zero; see :meth:`tare`).
    cutoff_hz: low-pass cutoff f_c [Hz], or None for none.
    deadband_N, deadband_Nm: deadband widths of the force and moment axes (≥ 0).
    tcp_S: (3,) the TCP's position in S [m].
    g_W: (3,) gravity in W [m/s²].
    """

    def __init__(self, dt: float, *, tool: ToolLoad | None = None, bias: Sequence[float] | None = None,
                 cutoff_hz: float | None = None, deadband_N: float = 0.0, deadband_Nm: float = 0.0,
                 tcp_S: Sequence[float] = (0.0, 0.0, 0.0), g_W: Sequence[float] = (0.0, 0.0, -9.81)) -> None:
        self.dt = positive(dt, "dt")
        self.tool = tool if tool is not None else ToolLoad()
        if not isinstance(self.tool, ToolLoad):
            raise ConfigError(f"tool: expected a ToolLoad, got {type(tool).__name__}")
        self.bias = np.zeros(6) if bias is None else as_vector(bias, 6, "bias")
        self.cutoff_hz = cutoff_hz
        self._lowpass = LowPass(cutoff_hz, self.dt, "cutoff_hz")
        self._width = np.array([positive(deadband_N, "deadband_N", allow_zero=True)] * 3
                               + [positive(deadband_Nm, "deadband_Nm", allow_zero=True)] * 3)
        self.tcp_S = as_vector(tcp_S, 3, "tcp_S")
        self.g_W = as_vector(g_W, 3, "g_W")

    def reset(self) -> None:
        """Forget the filter's state."""
        self._lowpass.reset()

    def tare(self, readings: Sequence[np.ndarray], R_WS: np.ndarray) -> np.ndarray:
        """Set and return the bias from readings (K, 6) taken at rest, out of contact, in
        one pose R_WS (3, 3): their mean less the tool's load there; or, R_WS (K, 3, 3) one
        pose per reading, the mean of ``r_k − r_tool(R_WS,k)``."""
        r = np.asarray(readings, dtype=float)
        if r.ndim != 2 or r.shape[1] != 6 or r.shape[0] < 1 or not np.all(np.isfinite(r)):
            raise ConfigError(f"readings: expected (K, 6) finite readings, K >= 1, got shape {r.shape}")
        R = np.asarray(R_WS, dtype=float)
        if R.ndim == 3:
            if R.shape[0] != r.shape[0]:
                raise ConfigError(f"R_WS: expected one orientation per reading ({r.shape[0]}), got {R.shape[0]}")
            tool = np.mean([self.tool.reading(Rk, self.g_W) for Rk in R], axis=0)
        else:
            tool = self.tool.reading(R, self.g_W)
        self.bias = r.mean(axis=0) - tool
        return self.bias.copy()

    def compensated(self, reading_S: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
        """Steps 1-3: (6,) the reading in S with bias and tool removed, filtered and
        deadbanded [N, N m]."""
        c = as_vector(reading_S, 6, "reading_S") - self.bias - self.tool.reading(R_WS, self.g_W)
        return deadband(self._lowpass(c), self._width)

    def __call__(self, reading_S: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
        """(6,) h at the TCP, in W [N, N m] (steps 1-5)."""
        R = check_rotation(R_WS, "R_WS")
        h_S_origin = wrench_from_reading(self.compensated(reading_S, R), R)
        return transport_wrench(h_S_origin, -(R @ self.tcp_S))


@dataclass(frozen=True)
class FTProcessing:
    """The settings of a sensor's software run in the loop (:class:`InLoopFTPipeline`).

    tare_samples: the bias is tared over this many first readings, in free space (0: no
        tare, the bias taken as zero); the controller sees a zero wrench over them.
    tool: the tool's load compensated (its model: given, or identified beforehand with
        :func:`~forcecontrol.sensing.payload.identify_payload`); None: no compensation (a
        tare then absorbs the tool's weight at the tare's orientation only).
    cutoff_hz: the chain's low-pass cutoff [Hz]; None for none.
    deadband_N, deadband_Nm: deadband widths (≥ 0) [N], [N m].
    tcp_S: (3,) the point the wrench is carried to, in S [m] (default S's origin).
    """

    tare_samples: int = 0
    tool: ToolLoad | None = None
    cutoff_hz: float | None = None
    deadband_N: float = 0.0
    deadband_Nm: float = 0.0
    tcp_S: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        n = self.tare_samples
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ConfigError(f"tare_samples: expected a whole number of samples >= 0, got {n!r}")
        if self.tool is not None and not isinstance(self.tool, ToolLoad):
            raise ConfigError(f"tool: expected a ToolLoad or None, got {type(self.tool).__name__}")
        object.__setattr__(self, "tcp_S", tuple(float(x) for x in as_vector(self.tcp_S, 3, "tcp_S")))


class InLoopFTPipeline:
    """An :class:`FTPipeline` run sample by sample on a sensor's readings: the tare over the
    first ``settings.tare_samples`` (a zero wrench out meanwhile), then the chain.

    settings: the :class:`FTProcessing`; dt: sample period [s]; g_W: (3,) gravity in W
    [m/s²]; field: the settings' name in error messages.
    """

    def __init__(self, settings: FTProcessing, dt: float, g_W: Sequence[float] | np.ndarray,
                 field: str = "processing") -> None:
        if not isinstance(settings, FTProcessing):
            raise ConfigError(f"{field}: expected an FTProcessing, got {type(settings).__name__}")
        self.settings = settings
        s = settings
        try:
            self.pipeline = FTPipeline(dt, tool=s.tool, cutoff_hz=s.cutoff_hz, deadband_N=s.deadband_N,
                                       deadband_Nm=s.deadband_Nm, tcp_S=s.tcp_S, g_W=tuple(np.asarray(g_W, dtype=float)))
        except ConfigError as exc:
            raise ConfigError(f"{field}.{exc}") from None
        self.reset()

    def reset(self) -> None:
        """Forget the tare and the filter's state."""
        self.pipeline.reset()
        self.pipeline.bias = np.zeros(6)
        self._readings: list[np.ndarray] = []
        self._orientations: list[np.ndarray] = []

    @property
    def bias(self) -> np.ndarray:
        """(6,) the bias in use, in S [N, N m] (zero until the tare is done)."""
        return self.pipeline.bias.copy()

    def __call__(self, reading_S: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
        """(6,) h at the TCP, in W [N, N m] (zero while taring)."""
        if len(self._readings) < self.settings.tare_samples:
            self._readings.append(np.array(reading_S, dtype=float))
            self._orientations.append(np.array(R_WS, dtype=float))
            if len(self._readings) == self.settings.tare_samples:
                self.pipeline.tare(self._readings, np.array(self._orientations))
            return np.zeros(6)
        return self.pipeline(reading_S, R_WS)


__all__ = ["FTPipeline", "FTProcessing", "InLoopFTPipeline", "deadband", "lowpass_phase_lag_deg"]

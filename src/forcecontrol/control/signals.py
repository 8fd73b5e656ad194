"""What a controller receives: the sensors' observation and the reference at time t, and
the component of a reading along a normal (:class:`NormalComponent`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .._validation import unit_vector
from ..errors import UnknownNameError

_EMPTY: Mapping[str, np.ndarray] = MappingProxyType({})


@dataclass(frozen=True)
class Observation:
    """Sensor readings at one control instant.

    Attributes
    ----------
    t: time [s].
    q: (n,) measured joint positions [rad].
    qd: (n,) measured joint velocities [rad/s].
    wrenches: sensor name → (6,) measured wrench h the robot exerts on the environment,
        in W, at the sensor frame's origin (at the tool point where the sensor's processing
        carries it there: :class:`~forcecontrol.sensing.FTProcessing`) [N, N m].
    accelerations: sensor name → (3,) measured linear acceleration in W [m/s²].
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    wrenches: Mapping[str, np.ndarray] = field(default_factory=lambda: _EMPTY)
    accelerations: Mapping[str, np.ndarray] = field(default_factory=lambda: _EMPTY)

    @classmethod
    def of_readings(cls, t: float, q: np.ndarray, qd: np.ndarray, wrenches: Mapping[str, np.ndarray],
                    accelerations: Mapping[str, np.ndarray]) -> "Observation":
        """``Observation(t, q, qd, wrenches, accelerations)``, the same frozen object, made
        without the frozen constructor's ``object.__setattr__`` per field (the sensor bank
        makes one at every control step; this takes about half the time). The fields are
        written into the new instance's ``__dict__``, where the constructor puts them."""
        if cls is not Observation:  # a subclass may have fields or checks of its own
            return cls(t, q, qd, wrenches, accelerations)
        obs = object.__new__(cls)
        fields = obs.__dict__
        fields["t"], fields["q"], fields["qd"] = t, q, qd
        fields["wrenches"], fields["accelerations"] = wrenches, accelerations
        return obs

    def wrench(self, sensor: str | None = None) -> np.ndarray:
        """The reading of ``sensor``; with None, the only force sensor's reading."""
        return _pick(self.wrenches, sensor, "force sensor")

    def acceleration(self, sensor: str | None = None) -> np.ndarray:
        return _pick(self.accelerations, sensor, "accelerometer")


def _pick(readings: Mapping[str, np.ndarray], name: str | None, kind: str) -> np.ndarray:
    if name is None:
        if len(readings) != 1:
            raise UnknownNameError(
                f"sensor: expected exactly one {kind} when none is named, got {sorted(readings)}"
            )
        return next(iter(readings.values()))
    try:
        return readings[name]
    except KeyError:
        raise UnknownNameError(f"sensor: no {kind} named {name!r}; have {sorted(readings)}") from None


class NormalComponent:
    """x ↦ nᵀ x[:3] [x's unit]: the component along a unit normal n (3,) in W of a vector x,
    (3,) or (6,) in W, the float of ``float(n @ x[:3])`` bit for bit.

    For a normal along a world axis (entries 0 and ±1, kept in ``axis``) every product
    n_i x_i is exact, so the sum has one non-zero term whatever the order or fusing of the dot
    product's kernel; summed from +0.0, as numpy's dot starts (it adds the kernel's sum to
    0.0), it is the same float (a zero's sign, an infinity and a NaN included), formed in
    Python floats without the array call. Any other normal takes the dot product."""

    __slots__ = ("normal", "axis")

    def __init__(self, normal: np.ndarray) -> None:
        self.normal = normal
        entries = tuple(normal.tolist())
        #: n's entries where n lies along a world axis, else None
        self.axis = entries if set(entries) <= {0.0, 1.0, -1.0} else None

    def __call__(self, x: np.ndarray) -> float:
        n = self.axis
        if n is None:
            return float(self.normal @ x[:3])
        n0, n1, n2 = n
        a, b, c = (x if type(x) is np.ndarray else np.asarray(x, dtype=float)).tolist()[:3]
        return 0.0 + n0 * a + n1 * b + n2 * c



class ProjectsOnNormal:
    """A law's contact normal ``normal``: n (3,), a unit vector in W, read-only (assign a new
    one to change it: it is validated, and the projection on it remade), and
    ``_along_normal``, its :class:`NormalComponent`, which the law projects readings with.
    Made once per normal, the projection would otherwise go on with a normal written over."""

    _along_normal: NormalComponent

    @property
    def normal(self) -> np.ndarray:
        return self._along_normal.normal

    @normal.setter
    def normal(self, value) -> None:
        n = unit_vector(value, "normal")
        n.setflags(write=False)
        self._along_normal = NormalComponent(n)

_Z3 = np.zeros(3)
_Z6 = np.zeros(6)
_I3 = np.eye(3)
for _a in (_Z3, _Z6, _I3):
    _a.flags.writeable = False


class Reference:
    """Desired motion and wrench at one instant, all in W.

    p_d, v_d, a_d: (3,) desired position [m], velocity [m/s], acceleration [m/s²].
    R_d: (3, 3) desired orientation; w_d, wd_d: (3,) desired angular velocity [rad/s] and
        acceleration [rad/s²].
    h_d: (6,) desired wrench the robot exerts on the environment [N, N m]; hd_d its rate.
    q_d, qd_d, qdd_d: (n,) desired joint motion, or None when the task is in operational space.

    Omitted motion terms are zero, R_d the identity; the defaults are shared read-only arrays.
    """

    __slots__ = ("p_d", "v_d", "a_d", "R_d", "w_d", "wd_d", "h_d", "hd_d", "q_d", "qd_d", "qdd_d")

    def __init__(
        self,
        p_d: np.ndarray = _Z3,
        v_d: np.ndarray = _Z3,
        a_d: np.ndarray = _Z3,
        R_d: np.ndarray = _I3,
        w_d: np.ndarray = _Z3,
        wd_d: np.ndarray = _Z3,
        h_d: np.ndarray = _Z6,
        hd_d: np.ndarray = _Z6,
        q_d: np.ndarray | None = None,
        qd_d: np.ndarray | None = None,
        qdd_d: np.ndarray | None = None,
    ) -> None:
        self.p_d, self.v_d, self.a_d = p_d, v_d, a_d
        self.R_d, self.w_d, self.wd_d = R_d, w_d, wd_d
        self.h_d, self.hd_d = h_d, hd_d
        self.q_d, self.qd_d, self.qdd_d = q_d, qd_d, qdd_d

    def __repr__(self) -> str:
        return "Reference(" + ", ".join(f"{k}={getattr(self, k)!r}" for k in self.__slots__) + ")"

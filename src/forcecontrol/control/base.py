"""The controller interface: ``reset(obs)`` and ``step(t, obs, ref) -> τ``.

A controller owns its own :class:`~forcecontrol.robots.RobotModel`, which may differ from the
plant's on purpose (mass error, stiffness error); it never reads the plant. Its internal
states (integrators, compliant frame, observer estimate) live in the one attribute
``internals`` (a dict of name → array), which the simulator logs as ``ctrl.<name>``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, Iterable, Mapping, TypeVar

import numpy as np

from .._linalg import SingularMatrixError
from ..errors import ConfigError, ControllerError
from ..robots.base import RobotModel
from .gains import Gain, document_gains
from .safety import SafetyLayer, check_rotation, non_finite_reference_field
from .signals import Observation, Reference


_C = TypeVar("_C", bound=type)

#: every registered controller, by class name (see :func:`register_controller`)
_REGISTRY: dict[str, type] = {}


def register_controller(cls: _C) -> _C:
    """Class decorator: list a controller in the catalogue (``forcecontrol list``) by its
    class name. A new controller in a new module of this package needs nothing else: the
    catalogue imports every module of the package. The class's gain table (``GAINS``,
    :mod:`.gains`) is appended to its docstring as a "Gains" section."""
    name = cls.__name__
    if name in _REGISTRY and _REGISTRY[name] is not cls:
        raise TypeError(f"controller name {name!r} is registered twice")
    _REGISTRY[name] = cls
    document_gains(cls)
    return cls


def registered_controllers() -> dict[str, type]:
    """name → class of every registered controller, after importing every module of
    :mod:`forcecontrol.control`, in the order of registration."""
    import importlib
    import pkgutil

    from .. import control

    for info in pkgutil.iter_modules(control.__path__):
        importlib.import_module(f"{control.__name__}.{info.name}")
    return dict(_REGISTRY)


_isfinite = math.isfinite


def _finite_reference(ref: Reference) -> bool:
    """Whether every entry of ``ref``'s vectors (p_d, v_d, a_d, w_d, wd_d, h_d, hd_d and the
    joint references given) is finite, cheaply: their sum is (NaN and ±inf propagate; a sum
    beyond 1e308 of finite entries reads False, and :func:`.safety.non_finite_reference_field`
    then finds nothing). R_d is checked as a rotation (:func:`.safety.check_rotation`). A
    reference of other types than float arrays takes the exact check."""
    try:
        total = (sum(ref.p_d.tolist()) + sum(ref.v_d.tolist()) + sum(ref.a_d.tolist()) + sum(ref.w_d.tolist())
                 + sum(ref.wd_d.tolist()) + sum(ref.h_d.tolist()) + sum(ref.hd_d.tolist()))
        for v in (ref.q_d, ref.qd_d, ref.qdd_d):
            if v is not None:
                total += sum(v.tolist())
    except (AttributeError, TypeError):
        return non_finite_reference_field(ref) is None
    return _isfinite(total)


class Controller(ABC):
    """Base class. Subclasses implement :meth:`compute` and, if stateful, :meth:`_reset`.

    ``step`` wraps ``compute`` in the safety layer ``self.safety`` (a
    :class:`~forcecontrol.control.safety.SafetyLayer`, default limits from the model; see
    ``docs/safety.md``):

    - the inputs are checked: time t finite and not going backwards (ConfigError naming
      ``t``), every reference vector finite (ConfigError naming the field, raised before the
      law runs, so that its integrators and states never take the value: the next finite
      reference is followed as if the bad one had not been given), the reference rotation
      R_d a rotation (checked once per new array), every
      reading of shape (6,) (ShapeError naming the sensor);
    - the sensor guard rejects non-finite or implausible readings, hands the law the last
      good one and sets ``sample_ok`` False, so that the law's integrators skip the sample
      (:meth:`integration_step`); too many bad samples in a row, or a measured force beyond
      the force limit, raise :class:`~forcecontrol.errors.SafetyStop`;
    - the command is checked and limited: a non-finite torque raises
      :class:`~forcecontrol.errors.NonFiniteCommand` (a SafetyStop and a ControllerError), one beyond the hard
      limit a SafetyStop, and the rest is clipped to the effort and rate limits, each clip
      counted in ``internals`` (``safety.*``) and ``safety.report()``.

    ``controller.safety = SafetyLayer(...)`` sets other limits; ``SafetyLayer.disabled()``
    turns them off (explicitly: the report says so; a non-finite torque is still refused).
    """

    #: the controller's own robot model
    model: RobotModel
    #: the frames whose kinematics the controller needs every step
    frames: tuple[str, ...] = ()
    #: one line for listings
    summary: str = ""
    #: constructor keyword → unit and meaning (merged along the MRO: :func:`.gains.gain_table`)
    GAINS: ClassVar[Mapping[str, Gain]] = {}
    #: False during a step whose sensor readings were rejected (the law sees held readings)
    sample_ok: bool = True
    #: True during a step that follows a command clipped at the effort or rate limit
    saturated: bool = False

    def __init__(self, model: RobotModel, frames: Iterable[str] = ()) -> None:
        self.model = model
        self.frames = model.check_frames(frames)
        self.internals: dict[str, np.ndarray] = {}
        self.safety = SafetyLayer()
        self._t_last = -math.inf
        self._R_ok: object = None

    @property
    def safety(self) -> SafetyLayer:
        """The safety layer (limits, sensor guard, counts); assign a SafetyLayer to change it."""
        return self._safety

    @safety.setter
    def safety(self, layer: SafetyLayer) -> None:
        if not isinstance(layer, SafetyLayer):
            raise ConfigError(f"safety: expected a SafetyLayer (SafetyLayer.disabled() to turn it off), got {type(layer).__name__}")
        self._safety = layer.bind(self.model)

    @property
    def name(self) -> str:
        return type(self).__name__

    def reset(self, obs: Observation) -> None:
        """Clear internal states, given the first observation (readings that are not finite
        are taken as zero)."""
        self.internals = {}
        self._safety.reset()
        self._t_last = -math.inf
        self.sample_ok, self.saturated = True, False
        if self._safety.enabled:
            obs = self._safety.sanitize(obs)
        self._reset(obs)

    def _reset(self, obs: Observation) -> None:
        """Subclass hook: initialise internal states."""

    def integration_step(self, dt: float, e=None, integral=None) -> float:
        """The step [s] an integrator of the law advances by in this step: dt, or 0 when
        the sample was rejected by the sensor guard or the previous command saturated at
        the effort or rate limit (conditional integration, the anti-windup of every
        integrating force loop).

        Given the integrand ``e`` and the integral ``∫e`` itself (a plain integral from zero,
        whose contribution to the command vanishes with it), a saturated step still
        integrates when that shrinks the integral, ``e · ∫e < 0``: the integral may unwind
        while the command is held at its limit, never grow. Without that, a pure-integral
        loop saturated by a large set-point stays at its limit for ever once the set-point
        falls (the held integral keeps the command saturated, and the saturation keeps it
        held)."""
        if self.sample_ok and not self.saturated:
            return dt
        if self.sample_ok and e is not None and integral is not None and float(np.vdot(e, integral)) < 0.0:
            return dt  # saturated, unwinding
        self._safety.integrator_holds += 1
        return 0.0

    def step(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        """(n,) joint torque command [N m] at time t [s]."""
        if not (self._t_last <= t < math.inf):
            raise ConfigError(
                f"t: expected a finite time not before the previous step ({self._t_last:.9g} s), got {t!r}"
            )
        self._t_last = t
        R_d = ref.R_d
        if R_d is not self._R_ok:
            check_rotation(R_d, "reference.R_d")
            self._R_ok = R_d
        if not _finite_reference(ref):  # refused before the law: its integrators never see it
            field = non_finite_reference_field(ref)
            if field is not None:
                raise ConfigError(f"reference.{field}: expected finite values, got {getattr(ref, field)!r} at t = {t:.6g} s")
        safety = self._safety
        if safety.enabled:
            obs, self.sample_ok = safety.screen(t, obs)
            self.saturated = safety.saturated
        try:
            tau = self.compute(t, obs, ref)
        except SingularMatrixError as exc:
            raise ControllerError(f"{self.name}: at t = {t:.6g} s, {exc}") from None
        tau = safety.limit(t, tau, self.name)
        if safety.enabled and self.internals.get("safety.rejected") is not safety.rejected_count:
            # the layer's counters are arrays it updates in place: entered once after each reset
            self.internals.update(safety.internals)
        return tau

    @abstractmethod
    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        """The control law; see each subclass for its equations."""

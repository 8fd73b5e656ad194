"""The controller interface: ``reset(obs)`` and ``step(t, obs, ref) -> τ``.

A controller owns its own :class:`~forcecontrol.robots.RobotModel`, which may differ from the
plant's on purpose (mass error, stiffness error); it never reads the plant. Its internal
states (integrators, compliant frame, observer estimate) live in the one attribute
``internals`` (a dict of name → array), which the simulator logs as ``ctrl.<name>``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Iterable, TypeVar

import numpy as np

from .._linalg import SingularMatrixError
from ..errors import ControllerError
from ..robots.base import RobotModel
from .signals import Observation, Reference


_C = TypeVar("_C", bound=type)

#: every registered controller, by class name (see :func:`register_controller`)
_REGISTRY: dict[str, type] = {}


def register_controller(cls: _C) -> _C:
    """Class decorator: list a controller in the catalogue (``forcecontrol list``) by its
    class name. A new controller in a new module of this package needs nothing else: the
    catalogue imports every module of the package."""
    name = cls.__name__
    if name in _REGISTRY and _REGISTRY[name] is not cls:
        raise TypeError(f"controller name {name!r} is registered twice")
    _REGISTRY[name] = cls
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


class Controller(ABC):
    """Base class. Subclasses implement :meth:`compute` and, if stateful, :meth:`_reset`.

    ``step`` wraps ``compute`` so that a controller never returns a non-finite torque: it
    raises :class:`ControllerError` naming the controller, the time and the joints instead.
    """

    #: the controller's own robot model
    model: RobotModel
    #: the frames whose kinematics the controller needs every step
    frames: tuple[str, ...] = ()
    #: one line for listings
    summary: str = ""

    def __init__(self, model: RobotModel, frames: Iterable[str] = ()) -> None:
        self.model = model
        self.frames = model.check_frames(frames)
        self.internals: dict[str, np.ndarray] = {}

    @property
    def name(self) -> str:
        return type(self).__name__

    def reset(self, obs: Observation) -> None:
        """Clear internal states, given the first observation."""
        self.internals = {}
        self._reset(obs)

    def _reset(self, obs: Observation) -> None:
        """Subclass hook: initialise internal states."""

    def step(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        """(n,) joint torque command [N m] at time t [s]."""
        try:
            tau = self.compute(t, obs, ref)
        except SingularMatrixError as exc:
            raise ControllerError(f"{self.name}: at t = {t:.6g} s, {exc}") from None
        if not math.isfinite(sum(tau.tolist())):  # NaN or ±inf anywhere (or beyond 1e308)
            bad = np.flatnonzero(~np.isfinite(tau)).tolist()
            raise ControllerError(f"{self.name}: non-finite torque at t = {t:.6g} s on joints {bad}")
        return tau

    @abstractmethod
    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        """The control law; see each subclass for its equations."""

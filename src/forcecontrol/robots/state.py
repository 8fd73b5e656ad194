"""Read-only snapshots of a robot's kinematic and dynamic quantities.

A :class:`RobotState` is made by :meth:`RobotModel.state` and passed around read-only:
every array in it is non-writeable, so that no consumer can change what another one sees.
(:meth:`PinocchioRobot.control_state <forcecontrol.robots.PinocchioRobot.control_state>`
makes the one exception, for a control law that reads the state at once and keeps nothing
of it: the same numbers as views of the model's buffers, neither copied nor read-only.)

The dynamic terms M, tau_bias and g are computed on demand: a model may leave any of them to be
computed on first read (from the state's own q and q̇, never from a model's scratch data
that a later call could have overwritten), so that a consumer that needs only the frames
(the plant on the articulated-body algorithm) or only g (PD plus gravity) does not pay for
the others. The frames are computed when the state is made, for the names the caller asks.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Callable, Mapping, NamedTuple, cast

import numpy as np

from ..errors import UnknownNameError


class FrameState(NamedTuple):
    """Kinematics of one named frame F, all expressed in the world (base) frame W.

    Attributes
    ----------
    p: (3,) position p_WF of the frame origin [m].
    R: (3, 3) rotation R_WF (columns: the frame's axes in W).
    J: (6, n) geometric Jacobian, linear rows first: ``[ṗ_WF; ω_WF] = J q̇``.
    Jdqd: (6,) the drift term ``J̇ q̇`` [m/s², rad/s²], the frame's classical acceleration
        when q̈ = 0.
    v: (6,) the twist ``[ṗ_WF; ω_WF] = J q̇`` [m/s, rad/s].
    """

    p: np.ndarray
    R: np.ndarray
    J: np.ndarray
    Jdqd: np.ndarray
    v: np.ndarray

    @classmethod
    def frozen(cls, p: np.ndarray, R: np.ndarray, J: np.ndarray, Jdqd: np.ndarray, v: np.ndarray) -> "FrameState":
        """A FrameState whose arrays are made read-only (they must not be shared)."""
        for a in (p, R, J, Jdqd, v):
            a.setflags(write=False)
        return cls(p, R, J, Jdqd, v)


#: R_WF = I, the orientation of a frame aligned with the world: one read-only array shared by
#: every such frame of a model that knows it (the linear axis's tip), so that a consumer can
#: tell it by identity (``R is IDENTITY_ROTATION``) and skip rotating by it
#: (:func:`~forcecontrol.sim.sensors.reading_from_wrench`)
IDENTITY_ROTATION = np.eye(3)
IDENTITY_ROTATION.setflags(write=False)

#: computes one dynamic term of a state from the state's q and q̇ (a fresh array)
TermFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]

_NO_FRAMES: Mapping[str, FrameState] = MappingProxyType({})


class RobotState:
    """Joint-space dynamics at (q, q̇) and the requested frames.

    The equation of motion is ``M(q) q̈ + τ_bias(q, q̇) = τ − Σ J_iᵀ h_i`` with h_i the
    wrench the robot exerts on the environment at frame i (Siciliano & Villani 2000, eq. 6,
    whose ``C q̇ + F q̇ + g`` is τ_bias: named so that it is never taken for a wrench h).

    Attributes
    ----------
    q: (n,) joint positions [rad].
    qd: (n,) joint velocities [rad/s].
    M: (n, n) joint-space inertia matrix [kg m²], symmetric positive definite.
    tau_bias: (n,) bias torques ``C(q, q̇) q̇ + F q̇ + g(q)`` [N m]: Coriolis, centrifugal,
        joint viscous friction and gravity.
    g: (n,) gravity torques g(q) [N m].
    frames: name → :class:`FrameState`.

    M, tau_bias and g are either given (a value) or left to a function of (q, q̇) called on the
    first read, whose result is kept and made read-only: a state is a value, the same
    numbers whenever it is read.
    """

    __slots__ = ("_q", "_qd", "_frames", "_M", "_tau_bias", "_g", "_terms")

    def __init__(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        M: np.ndarray | None = None,
        tau_bias: np.ndarray | None = None,
        g: np.ndarray | None = None,
        frames: Mapping[str, FrameState] = _NO_FRAMES,
        terms: Mapping[str, TermFunction] | None = None,
    ) -> None:
        self._q = q
        self._qd = qd
        self._frames = frames
        self._M, self._tau_bias, self._g = M, tau_bias, g
        self._terms = terms
        for name, value in (("M", M), ("tau_bias", tau_bias), ("g", g)):
            if value is None and (terms is None or name not in terms):
                raise TypeError(f"RobotState: {name} is neither given nor computable (no function for it in terms)")

    @classmethod
    def frozen(
        cls,
        q: np.ndarray,
        qd: np.ndarray,
        M: np.ndarray | None,
        tau_bias: np.ndarray | None,
        g: np.ndarray | None,
        frames: dict[str, FrameState],
        terms: Mapping[str, TermFunction] | None = None,
    ) -> "RobotState":
        """A RobotState whose arrays and frame mapping are read-only (arrays must not be
        shared with anything that writes them). A term given as None is computed on first
        read by ``terms[name](q, q̇)``."""
        for a in (q, qd, M, tau_bias, g):
            if a is not None:
                a.setflags(write=False)
        if terms is None:  # every term given: nothing to check against
            return cls(q, qd, M, tau_bias, g, MappingProxyType(frames) if frames else _NO_FRAMES)
        st = cls.__new__(cls)  # the model's own terms: each missing one has its function (a step's hot path)
        st._q, st._qd, st._M, st._tau_bias, st._g, st._terms = q, qd, M, tau_bias, g, terms
        st._frames = MappingProxyType(frames) if frames else _NO_FRAMES
        return st

    @classmethod
    def own(
        cls,
        q: np.ndarray,
        qd: np.ndarray,
        M: np.ndarray | None,
        tau_bias: np.ndarray | None,
        g: np.ndarray | None,
        frames: dict[str, FrameState],
        terms: Mapping[str, TermFunction],
    ) -> "RobotState":
        """A RobotState of arrays that the caller has already made read-only and shares with
        nothing that writes them, each term given as None computable by ``terms[name](q, q̇)``
        (a model's :meth:`~forcecontrol.robots.RobotModel.state`, every control step:
        nothing is checked or copied here). ``PinocchioRobot.control_state`` passes views of
        its model's buffers instead, for a law's immediate use (the module docstring)."""
        st = cls.__new__(cls)
        st._q, st._qd, st._M, st._tau_bias, st._g, st._terms = q, qd, M, tau_bias, g, terms
        st._frames = MappingProxyType(frames) if frames else _NO_FRAMES
        return st

    def _compute(self, name: str) -> np.ndarray:
        value = cast(Mapping[str, TermFunction], self._terms)[name](self.q, self.qd)  # not None: __init__
        value.setflags(write=False)
        return value

    # every field is a read-only property: a state is never changed after it is made
    @property
    def q(self) -> np.ndarray:
        """(n,) joint positions q [rad]."""
        return self._q

    @property
    def qd(self) -> np.ndarray:
        """(n,) joint velocities q̇ [rad/s]."""
        return self._qd

    @property
    def frames(self) -> Mapping[str, FrameState]:
        """name → :class:`FrameState` of the frames requested (a read-only mapping)."""
        return self._frames

    @property
    def M(self) -> np.ndarray:
        """(n, n) joint-space inertia matrix M(q) [kg m²]."""
        M = self._M
        if M is None:
            M = self._M = self._compute("M")
        return M

    @property
    def tau_bias(self) -> np.ndarray:
        """(n,) bias torques ``C(q, q̇) q̇ + F q̇ + g(q)`` [N m]."""
        tau_bias = self._tau_bias
        if tau_bias is None:
            tau_bias = self._tau_bias = self._compute("tau_bias")
        return tau_bias

    @property
    def g(self) -> np.ndarray:
        """(n,) gravity torques g(q) [N m]."""
        g = self._g
        if g is None:
            g = self._g = self._compute("g")
        return g

    def computed(self) -> tuple[str, ...]:
        """Which of M, tau_bias, g hold a value now (the others are computed on first read)."""
        return tuple(n for n, v in (("M", self._M), ("tau_bias", self._tau_bias), ("g", self._g)) if v is not None)

    def _replace(self, **changes) -> "RobotState":
        """A copy with some fields replaced (q, qd, M, tau_bias, g, frames), as a named tuple's."""
        fields: dict[str, Any] = dict(q=self.q, qd=self.qd, M=self._M, tau_bias=self._tau_bias, g=self._g, frames=self.frames)
        unknown = set(changes) - set(fields)
        if unknown:
            raise TypeError(f"RobotState._replace: unknown fields {sorted(unknown)}")
        fields.update(changes)
        return RobotState(terms=self._terms, **fields)

    def frame(self, name: str) -> FrameState:
        """The state of frame ``name``; it must have been requested when computing."""
        try:
            return self.frames[name]
        except KeyError:
            raise UnknownNameError(
                f"frame: {name!r} was not computed in this state; "
                f"computed frames are {sorted(self.frames)}"
            ) from None

    def __repr__(self) -> str:
        return (f"RobotState(q={self.q!r}, qd={self.qd!r}, frames={sorted(self.frames)}, "
                f"computed={list(self.computed())})")

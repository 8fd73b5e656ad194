"""A single prismatic axis: the one-degree-of-freedom contact model of force-control
analyses (Ohkami et al. 1996, Fig. 3: ``J ẍ + b ẋ = u − F``)."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from .._linalg import spd_inverse_root
from .._validation import as_vector, positive, unit_vector
from ..errors import ConfigError, ShapeError
from .base import RobotModel, limit_vector, position_limits
from .compiled import NO_TERMS, KernelByName, kernels, use_compiled
from .state import IDENTITY_ROTATION as _IDENTITY, FrameState, RobotState

_ZERO6 = np.zeros(6)
_ZERO6.setflags(write=False)

#: documented default limits of the axis (Ohkami et al. give none): a 1 m stroke either
#: side of the origin, 1 kN, 2 m/s, the full force in 10 ms. The paper scenarios move it by
#: at most 0.01 m at 0.22 m/s and command at most 28 N, changing at 1.1e4 N/s.
AXIS_TRAVEL_M = 1.0
AXIS_FORCE_LIMIT_N = 1000.0
AXIS_SPEED_LIMIT_M_PER_S = 2.0
AXIS_FORCE_RATE_LIMIT_N_PER_S = 1e5


class LinearAxis(KernelByName, RobotModel):
    """A point of mass ``mass`` [kg] sliding along ``axis`` from ``origin`` with viscous
    damping ``damping`` [N s/m]: q [m] is the displacement, the frame ``tip`` sits at
    ``origin + q axis`` with the world's orientation, and ``M = mass``, ``h = damping q̇ + g``
    with ``g = −mass gᵀ axis``.

    Parameters: mass [kg], damping [N s/m], axis (3,) in W, origin (3,) [m], gravity (3,)
    [m/s²] (default zero), name; limits (documented defaults, the constants above):
    q_limits (lower, upper) [m] (default ±1 m), tau_limits [N] (1 kN), qd_limits [m/s]
    (2 m/s), tau_rate_limits [N/s] (1e5 N/s); compiled: the state by the compiled kernel
    (:mod:`.compiled`; None: when numba is installed), the same floats as the Python path.

    Only p, v and h vary with (q, q̇): every state shares one read-only R = I
    (:data:`~forcecontrol.robots.state.IDENTITY_ROTATION`), J, J̇q̇ = 0, M and g. The plant
    steps on :meth:`step_frames` and :meth:`forward_dynamics_at` (``lean_step``), the
    numbers of a state without making one.
    """

    _KERNEL_NAME = "axis_state"

    def __init__(self, mass: float, damping: float = 0.0, axis=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0),
                 gravity=(0.0, 0.0, 0.0), name: str = "linear axis", *,
                 q_limits: tuple = (-AXIS_TRAVEL_M, AXIS_TRAVEL_M), tau_limits: float = AXIS_FORCE_LIMIT_N,
                 qd_limits: float = AXIS_SPEED_LIMIT_M_PER_S,
                 tau_rate_limits: float = AXIS_FORCE_RATE_LIMIT_N_PER_S, compiled: bool | None = None) -> None:
        self.nq = 1
        self.name = name
        self.mass = positive(mass, "mass")
        self._damping = np.array([positive(damping, "damping", allow_zero=True)])
        self.axis = unit_vector(axis, "axis")
        self.origin = as_vector(origin, 3, "origin")
        self._gravity = as_vector(gravity, 3, "gravity")
        self._J = np.zeros((6, 1))
        self._J[:3, 0] = self.axis
        self._g = np.array([-self.mass * float(self._gravity @ self.axis)])
        try:
            lower, upper = q_limits
        except (TypeError, ValueError):
            raise ConfigError(f"q_limits: expected (lower, upper) [m], got {q_limits!r}") from None
        self._q_limits = position_limits(lower, upper, 1)
        self._tau_limits = limit_vector(tau_limits, 1, "tau_limits", "N")
        self._qd_limits = limit_vector(qd_limits, 1, "qd_limits", "m/s")
        self._tau_rate_limits = limit_vector(tau_rate_limits, 1, "tau_rate_limits", "N/s")
        self._limit_args: dict[str, Any] = dict(q_limits=q_limits, tau_limits=tau_limits, qd_limits=qd_limits,
                                tau_rate_limits=tau_rate_limits, compiled=compiled)
        # what every state shares (read-only): J = [axis; 0], M = mass, g; and the floats of
        # the closed form of the rest (:meth:`_varying`)
        self._J_shared, self._M_shared, self._g_shared = self._J.copy(), np.array([[self.mass]]), self._g.copy()
        self._inverse_root_mass = spd_inverse_root(self.mass, "mass")  # r = 1/√m of forward_dynamics_at
        for a in (self._J_shared, self._M_shared, self._g_shared):
            a.setflags(write=False)
        self._damping_float, self._g_float = float(self._damping[0]), float(self._g[0])
        self._axis_floats, self._origin_floats = tuple(self.axis.tolist()), tuple(self.origin.tolist())
        self._compiled = use_compiled(compiled)
        if self._compiled:
            self._kernel = getattr(kernels(), self._KERNEL_NAME)
            # the kernel's one array of constants: damping, g, axis (3), origin (3)
            self._kernel_params = np.concatenate(((self._damping_float, self._g_float), self.axis, self.origin))
            self._kernel_params.setflags(write=False)

    @property
    def frame_names(self) -> tuple[str, ...]:
        return ("tip",)

    @property
    def joint_damping(self) -> np.ndarray:
        return self._damping.copy()

    @property
    def gravity(self) -> np.ndarray:
        return self._gravity.copy()

    @property
    def q_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self._q_limits[0].copy(), self._q_limits[1].copy()

    @property
    def tau_limits(self) -> np.ndarray:
        return self._tau_limits.copy()

    @property
    def qd_limits(self) -> np.ndarray:
        return self._qd_limits.copy()

    @property
    def tau_rate_limits(self) -> np.ndarray:
        return self._tau_rate_limits.copy()

    def state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = (), *, dynamics: bool = True) -> RobotState:
        q, qd = self.check_q_qd(q, qd)
        names = self.check_frames(frames)
        p, v, h, q_own, qd_own = self._varying(q.item(), qd.item())
        fs = FrameState(p, _IDENTITY, self._J_shared, _ZERO6, v)
        return RobotState.own(q_own, qd_own, self._M_shared, h, self._g_shared, dict.fromkeys(names, fs), NO_TERMS)

    def _varying(self, x: float, xd: float) -> tuple[np.ndarray, ...]:
        """The state's entries that vary with (q, q̇) = (x [m], ẋ [m/s]): p = origin + x axis
        (3,) [m], v = [ẋ axis; 0] (6,) [m/s], h = damping ẋ + g (1,) [N], q (1,), q̇ (1,), read-only
        views of one fresh array, by the kernel or in Python floats (the same operations,
        hence the same floats). R, J, J̇q̇ = 0, M and g are the same for every state: one
        read-only array each, shared (:meth:`__init__`)."""
        if self._compiled:
            buf = np.empty(12)
            self._kernel(self._kernel_params, x, xd, buf)
        else:
            (o0, o1, o2), (a0, a1, a2) = self._origin_floats, self._axis_floats
            buf = np.array((o0 + x * a0, o1 + x * a1, o2 + x * a2, a0 * xd, a1 * xd, a2 * xd, 0.0, 0.0, 0.0,
                            self._damping_float * xd + self._g_float, x, xd))
        buf.setflags(write=False)  # and with it every view below
        return buf[0:3], buf[3:9], buf[9:10], buf[10:11], buf[11:12]

    #: the plant steps on :meth:`step_frames` and :meth:`forward_dynamics_at` (no state made)
    lean_step = True

    def step_frames(self, q: np.ndarray, qd: np.ndarray, frames: tuple[str, ...]) -> dict[str, FrameState]:
        """The frames of :meth:`state` at (q [m], q̇ [m/s]) (float arrays), the same numbers."""
        if q.shape != (1,) or qd.shape != (1,):
            self.check_q_qd(q, qd)  # the ShapeError naming both shapes
        p, v, _, _, _ = self._varying(q.item(), qd.item())
        return dict.fromkeys(frames, FrameState(p, _IDENTITY, self._J_shared, _ZERO6, v))

    def step_origins(self, q: np.ndarray, qd: np.ndarray,
                     frames: tuple[str, ...]) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """name → (p, J, v) of :meth:`step_frames` at (q [m], q̇ [m/s]) (float arrays), the same
        arrays, without a frame state made for each physics step's stage."""
        if q.shape != (1,) or qd.shape != (1,):
            self.check_q_qd(q, qd)  # the ShapeError naming both shapes
        p, v, _, _, _ = self._varying(q.item(), qd.item())
        return dict.fromkeys(frames, (p, self._J_shared, v))

    def forward_dynamics_at(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹ (τ − h) [m/s²] at (q [m], q̇ [m/s]) of the net force τ [N]: the operations
        of :meth:`forward_dynamics` on :meth:`state` (h = damping q̇ + g formed as there)."""
        if q.shape != (1,) or qd.shape != (1,):
            self.check_q_qd(q, qd)
        h = self._damping_float * qd.item() + self._g_float
        net = np.asarray(tau, dtype=float) - h
        if net.shape != (1,):
            raise ShapeError(f"tau: expected the net force on the axis, shape (1,), got shape {net.shape}")
        # spd_solve's arithmetic on the constant [m]: (τ − h) r r, r = 1/√m (the same bits)
        return net * self._inverse_root_mass * self._inverse_root_mass

    def scaled_inertia(self, factor: float) -> "LinearAxis":
        f = positive(factor, "mass scale")
        return LinearAxis(self.mass * f, float(self._damping[0]), self.axis, self.origin, self._gravity,
                          f"{self.name} (inertia x{f:g})", **self._limit_args)

    def potential_energy(self, q: np.ndarray) -> float:
        q, _ = self.check_q_qd(q, np.zeros(1))
        return float(-self.mass * self._gravity @ (self.origin + q[0] * self.axis))

    @property
    def default_task_rows(self) -> tuple[int, ...]:
        return (0,)

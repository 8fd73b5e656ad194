"""The :class:`RobotModel` interface shared by the closed-form arms and Pinocchio models."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Iterable, Mapping

import numpy as np

from .._linalg import spd_inverse_root, spd_solve
from .._validation import as_vector
from ..errors import ConfigError, ShapeError, UnknownNameError
from .state import FrameState, RobotState

#: the dtype of a float64 array in native byte order (numpy keeps one such object: an array
#: whose ``dtype is _FLOAT64`` is what ``np.asarray(a, dtype=float)`` returns unchanged)
_FLOAT64 = np.dtype(np.float64)


def limit_vector(value, n: int, field: str, unit: str) -> np.ndarray:
    """``value`` (a scalar or n entries) as an (n,) vector of finite positive limits
    [``unit``], or a ConfigError naming ``field``: a limit is never infinite or absent."""
    arr = as_vector(value, n, field)
    if np.any(arr <= 0.0):
        raise ConfigError(f"{field}: expected {n} finite positive limits [{unit}], got {arr.tolist()}")
    return arr


def position_limits(lower, upper, n: int, field: str = "q_limits") -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) as two finite (n,) vectors with lower < upper, or a ConfigError."""
    lo, hi = as_vector(lower, n, f"{field} lower"), as_vector(upper, n, f"{field} upper")
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        j = int(bad[0])
        raise ConfigError(f"{field}: joint {j + 1}: expected lower < upper, got lower = {lo[j]:g}, upper = {hi[j]:g}")
    return lo, hi


class RobotModel(ABC):
    """A fixed-base serial robot with revolute or prismatic joints.

    Subclasses provide :meth:`state`. Everything is expressed in the world (base) frame W;
    gravity is a vector in W [m/s²]. Joint viscous friction ``F q̇`` (``joint_damping``,
    [N m s/rad]) is part of the bias torques h. Joint Coulomb friction
    (``joint_coulomb_friction``, [N m]) is not: it is a property of the true robot that the
    plant applies on request (``Plant(..., joint_friction=True)``), so that a controller's
    model, which computes h, never carries it unless the controller says so.
    """

    #: number of joints
    nq: int
    #: a short human name
    name: str

    @property
    @abstractmethod
    def frame_names(self) -> tuple[str, ...]:
        """Every frame that :meth:`state` can compute."""

    @property
    @abstractmethod
    def joint_damping(self) -> np.ndarray:
        """(n,) joint viscous friction coefficients [N m s/rad]."""

    @property
    def joint_coulomb_friction(self) -> np.ndarray:
        """(n,) joint Coulomb friction magnitudes f_c ≥ 0 [N m] (or [N] for a prismatic
        joint), symmetric: the torque −f_c sign(q̇) of a sliding joint. Not part of h; the
        plant applies it when asked (:class:`~forcecontrol.sim.Plant`). Default none."""
        return np.zeros(self.nq)

    @property
    @abstractmethod
    def gravity(self) -> np.ndarray:
        """(3,) gravity acceleration in W [m/s²]."""

    @abstractmethod
    def state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = (), *, dynamics: bool = True) -> RobotState:
        """M, τ_bias, g at (q, q̇) and the kinematics of each frame in ``frames``.

        The frames are computed for the names asked. ``dynamics`` says whether the caller
        will read M, τ_bias or g: with False a model may leave them to be computed on first
        read (:class:`RobotState`); a closed-form model computes them anyway. Either way
        the values read are the same.
        """

    def control_state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = ()) -> RobotState:
        """:meth:`state` at (q, q̇) with its dynamics, for a control law that reads it at once
        and keeps nothing of it. A model may return it without copies or read-only flags
        (:meth:`PinocchioRobot.control_state`); by default it is :meth:`state`."""
        return self.state(q, qd, frames)

    def law_arrays(self, q: np.ndarray, qd: np.ndarray, frame: str) -> tuple[np.ndarray, ...] | None:
        """The model's own arrays of :meth:`state` for a compiled law
        (:meth:`PinocchioRobot.law_arrays`), or None (the default) when it has none: the
        law then reads :meth:`state`."""
        return None

    # -- limits: finite, published or documented values for every model (never a silent
    # infinity). A subclass that does not state them cannot be instantiated.
    @property
    @abstractmethod
    def q_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) joint position limits [rad] (or [m] for a prismatic joint), two
        finite (n,) vectors with lower < upper. The simulated plant stops the joints there
        (:class:`~forcecontrol.sim.Plant`, hard stops)."""

    @property
    @abstractmethod
    def tau_limits(self) -> np.ndarray:
        """(n,) finite joint torque limits |τ| ≤ τ_max [N m] (or [N])."""

    @property
    @abstractmethod
    def qd_limits(self) -> np.ndarray:
        """(n,) finite joint velocity limits |q̇| ≤ q̇_max [rad/s] (or [m/s])."""

    @property
    @abstractmethod
    def tau_rate_limits(self) -> np.ndarray:
        """(n,) finite joint torque-rate limits |τ̇| ≤ τ̇_max [N m/s] (or [N/s])."""

    @property
    def q_home(self) -> np.ndarray:
        """(n,) a neutral configuration [rad]."""
        return np.zeros(self.nq)

    # -- helpers shared by every model -------------------------------------------------
    def check_frames(self, frames: Iterable[str]) -> tuple[str, ...]:
        """``frames`` as a tuple, each checked to exist on this model (tuples already
        checked once are remembered: this runs every control step)."""
        names = frames if type(frames) is tuple else tuple(frames)
        checked = self.__dict__.get("_checked_frames")
        if checked is None:
            checked = self.__dict__["_checked_frames"] = set()
        elif names in checked:
            return names
        known = self.frame_names
        for f in names:
            if f not in known:
                raise UnknownNameError(
                    f"frame: {f!r} is not a frame of robot {self.name!r}; "
                    f"known frames are {list(known)}"
                )
        checked.add(names)
        return names

    def check_q_qd(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) as float vectors of n entries (not copied when they already are)."""
        if (type(q) is np.ndarray and type(qd) is np.ndarray and q.dtype is _FLOAT64 and qd.dtype is _FLOAT64
                and q.shape == qd.shape == (self.nq,)):
            return q, qd  # what np.asarray returns for them, told in a few reads (every state, every step)
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if q.shape != (self.nq,) or qd.shape != (self.nq,):
            raise ShapeError(
                f"q, qd: expected vectors of {self.nq} entries for robot {self.name!r}, "
                f"got shapes {q.shape} and {qd.shape}"
            )
        return q, qd

    def forward_dynamics(self, state: RobotState, tau: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹ (τ − h) for free motion [rad/s²], τ [N m] the net joint torque (applied
        torques and the contacts' −Σ J_iᵀ h_i). A model may compute it without M (the
        articulated-body algorithm); the value is the same to round-off. One joint: LAPACK's
        arithmetic in floats, ``(τ − h) r r`` with r = 1/√M (:func:`~.._linalg.spd_inverse_root`)."""
        net = np.asarray(tau, dtype=float) - state.tau_bias
        if state.M.shape == (1, 1) and net.shape == (1,):  # (another τ: spd_solve's shape error)
            r = spd_inverse_root(state.M.item(), "M(q)")
            return net * r * r
        return spd_solve(state.M, net, "M(q)")

    #: whether :meth:`step_frames` and :meth:`forward_dynamics_at` are cheaper than a
    #: :meth:`state` (the plant then steps on them where nothing else reads the state; see
    #: :func:`takes_lean_step`)
    lean_step: bool = False

    def step_frames(self, q: np.ndarray, qd: np.ndarray, frames: tuple[str, ...]) -> Mapping[str, FrameState]:
        """The kinematics of ``frames`` (checked names) at (q [rad], q̇ [rad/s]), the same
        numbers as ``state(q, qd, frames).frames``, for the plant's use within one physics
        step (a model may skip copies and read-only flags). Default: a state's frames."""
        return self.state(q, qd, frames, dynamics=False).frames

    def step_origins(self, q: np.ndarray, qd: np.ndarray,
                     frames: tuple[str, ...]) -> Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """name → (p (3,) [m], J (6, n), v (6,) = J q̇ [m/s, rad/s]) of each of ``frames``
        (checked names) at (q [rad], q̇ [rad/s]): the origin's position, the Jacobian and the
        twist of :meth:`step_frames`, the same numbers, for a physics step whose contacts read
        nothing else (:attr:`Contact.origin_only
        <forcecontrol.environments.base.Contact.origin_only>`): a model may skip the
        rotation and J̇q̇. Default: :meth:`step_frames`'."""
        return {name: (fs.p, fs.J, fs.v) for name, fs in self.step_frames(q, qd, frames).items()}

    def forward_dynamics_at(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """:meth:`forward_dynamics` at (q [rad], q̇ [rad/s]) of the net torque τ [N m]
        [rad/s²]. Default: on a state made here."""
        return self.forward_dynamics(self.state(q, qd, dynamics=False), tau)

    def kinetic_energy(self, state: RobotState) -> float:
        """½ q̇ᵀ M q̇ [J]."""
        return 0.5 * float(state.qd @ state.M @ state.qd)

    @abstractmethod
    def scaled_inertia(self, factor: float) -> "RobotModel":
        """A copy whose link masses and inertia tensors are multiplied by ``factor`` (centres
        of mass, kinematics and friction unchanged): a controller model with a mass error."""

    @abstractmethod
    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy [J], zero at the base height."""

    def frame_state(self, q: np.ndarray, qd: np.ndarray, frame: str) -> FrameState:
        """Kinematics of one frame (not for a control loop: one state per call)."""
        return self.state(q, qd, (frame,), dynamics=False).frame(frame)

    @property
    def default_task_rows(self) -> tuple[int, ...]:
        """Rows of ``[ṗ; ω]`` a task-space controller uses by default: all six."""
        return (0, 1, 2, 3, 4, 5)


#: the methods whose numbers a lean physics step gives without calling them (the plant's)
_LEAN_STEP_METHODS = ("state", "forward_dynamics", "step_frames", "step_origins", "forward_dynamics_at")


def takes_lean_step(robot: RobotModel) -> bool:
    """Whether the plant may step ``robot`` on :meth:`~RobotModel.step_frames`,
    :meth:`~RobotModel.step_origins` and :meth:`~RobotModel.forward_dynamics_at` instead of
    its :meth:`~RobotModel.state` and :meth:`~RobotModel.forward_dynamics`: its class (or the
    nearest base) says ``lean_step = True`` and no class below that one redefines any of
    those methods. A subclass that redefines ``state`` or ``forward_dynamics`` (a model
    error, a fault, an added spring) is thus stepped on them, as it asks; one that also
    keeps the lean methods equal to them says ``lean_step = True`` itself."""
    cls = type(robot)
    owner = next((c for c in cls.__mro__ if "lean_step" in c.__dict__), None)
    if owner is None or not owner.__dict__["lean_step"]:
        return False
    return all(getattr(cls, name) is getattr(owner, name) for name in _LEAN_STEP_METHODS)

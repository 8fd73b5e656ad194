"""Multi-link multi-contact force control in the operational space (Park & Khatib 2005).

The torque (eq. 6) is the contact-force torque plus a motion torque through the null space,

    Γ = J_cᵀ F_c + N_0ᵀ Γ_0,
    F_c = Λ̂_c f*_c + μ̂_c + p̂_c + f̂_c                                            (13)

with the controller model's own estimates Λ̂_c, μ̂_c, p̂_c (eqs 8–12, see
:mod:`forcecontrol.control.operational`) and f̂_c the measured contact forces. With an exact
model the contact coordinates become decoupled unit masses (eqs 14–15),

    ϑ̇_c,i = f*_c,i,

and a spring contact ``ḟ_c,i = k_s,i ϑ_c,i`` (eq. 16) turns each into ``f̈_c,i = k_s,i f*_c,i``
(eq. 17), which a per-contact force loop closes: ``f*_c,i = loop_i.command(f_c,i, f_d,i)``.

The null-space torque moves the robot without changing the contact forces (N_0ᵀ is
dynamically consistent: J_c A⁻¹ N_0ᵀ = 0). It is written ``Γ_0 = Â a_0 + b̂ + ĝ``: since
``J_cᵀ μ_c + N_0ᵀ b = b − J_cᵀ Λ_c J̇_c q̇`` and ``J_cᵀ p_c + N_0ᵀ g = g``, the bias and gravity
torques are then compensated exactly once, whichever part of them the contact space takes,
and the closed loop is

    q̈ = J̄_c (f*_c − J̇_c q̇) + N_0 a_0,      N_0 = I − J̄_c J_c.

The joint acceleration a_0 serves a frame task (some position and orientation directions
of a frame; Park & Khatib hold the link-3 position along the link and steer the end
effector's orientation) with priority, and a joint posture in what the task leaves free:

    a_0 = J_{t|c}⁺ (a_t − J̇_t q̇ − J_t J̄_c (f*_c − J̇_c q̇)) + (I − J_{t|c}⁺ J_{t|c}) a_q,
    J_{t|c} = J_t N_0,
    a_t = S (a_d + K_D (v_d − v) + K_P e),        a_q = q̈_d + D_q (q̇_d − q̇) + K_q (q_d − q)

(J_t q̈ + J̇_t q̇ = a_t then holds while J_{t|c} has full row rank, since N_0 is idempotent).

``projector="kinematic"`` replaces the motion part's projector by the kinematic one,
``N = I − J_c⁺ J_c`` (Moore–Penrose): ``Γ = J_cᵀ F_c + N_0ᵀ (b̂ + ĝ) + Nᵀ Â a_0``. Only the
projection of the motion torque changes (the bias and gravity stay compensated as above),
so the difference between the two isolates dynamic consistency: with N, the null-space
motion accelerates the contact coordinates by ``J_c A⁻¹ N A a_0 ≠ 0`` and disturbs the
contact forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping, Protocol, Sequence, cast, runtime_checkable

import numpy as np

from .._linalg import spd_solve
from .._validation import as_vector, gain_matrix, positive
from ..errors import ConfigError, ShapeError
from ..profiles import Profile
from ..robots.base import RobotModel
from ..robots.state import RobotState
from ..spatial._checks import rot
from ..spatial.orientation_errors import _quaternion_error_world
from .base import Controller, register_controller
from .gains import MATN, Gain
from .operational import (
    ContactSpace,
    check_contact_spaces,
    contact_names,
    contact_space_dynamics,
    kinematic_null_space_projector,
    stacked_contact_jacobian,
)
from .signals import Observation, Reference
from .task_space import _floats

_PROJECTORS = ("dynamic", "kinematic")
_F64 = np.dtype(np.float64)
_ZERO6 = [0.0] * 6


def pseudo_inverse(a: np.ndarray, rcond: float) -> np.ndarray:
    """(n, k) the Moore–Penrose inverse a⁺ of a (k, n) float array, singular values at or
    below ``rcond`` times the largest discarded: ``np.linalg.pinv(a, rcond=rcond)``'s very
    computation (its SVD, cutoff, reciprocals and product, hence its bits), without the
    wrapper's handling of stacks, complex input and tolerance forms, which costs about as
    much as the SVD itself for the (k ≤ 6, n) task Jacobians of a control step."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    values = s.tolist()
    cutoff = rcond * max(values)
    inverse = np.array([[1.0 / x] if x > cutoff else [0.0] for x in values])
    return vt.T @ (inverse * u.T)


@runtime_checkable
class ForceLoop(Protocol):
    """A per-contact force loop on the decoupled contact coordinate ϑ_c,i.

    ``command`` returns f*_c,i, the commanded acceleration [m/s²] of the unit-mass contact
    coordinate (displacement along the normal, into the environment), whose force obeys
    ``ḟ = k_s ϑ̇`` (eq. 16) and ``f̈ = k_s f*`` (eq. 17). Forces are in N. A loop may expose
    ``internals`` (name → array), logged by the controller under ``<contact>.<name>``.
    """

    def reset(self, f_measured: float) -> None: ...

    def command(self, f_measured: float, f_desired: float) -> float: ...


class _HoldingLoop(ForceLoop, Protocol):
    """A force loop that can also hold (on a rejected reading or a saturated command)."""

    def hold(self, f_desired: float) -> float: ...


class ForcePDLoop:
    """PD on the contact force through the spring model (eq. 17):

        f* = (k_p (f_d − f) − k_v ḟ̂) / k̂_s

    so that, with the true stiffness k_s = k̂_s, ``f̈ + k_v ḟ + k_p f = k_p f_d``: natural
    frequency √k_p, damping ratio k_v / (2 √k_p), no steady-state error on a spring contact.
    ḟ̂ is the backward difference of the measured force over the control period, optionally
    low-passed by a first-order filter (``ḟ̂_k = ḟ̂_{k−1} + α (Δf_k / T − ḟ̂_{k−1})``,
    α = 1 − exp(−2π f_c T)).

    Parameters
    ----------
    k_p: force stiffness gain [1/s²].
    k_v: force damping gain [1/s].
    stiffness: the estimated contact stiffness k̂_s [N/m].
    period: the control period T [s] at which ``command`` is called.
    cutoff_hz: cutoff f_c of the derivative filter [Hz]; None for the raw difference.

    Internals: ``fdot_hat`` [N/s].
    """

    def __init__(self, k_p: float, k_v: float, stiffness: float, period: float, cutoff_hz: float | None = None) -> None:
        self.k_p = positive(k_p, "ForcePDLoop.k_p")
        self.k_v = positive(k_v, "ForcePDLoop.k_v", allow_zero=True)
        self.stiffness = positive(stiffness, "ForcePDLoop.stiffness")
        self.period = positive(period, "ForcePDLoop.period")
        if cutoff_hz is None:
            self.alpha = 1.0
        else:
            self.alpha = 1.0 - math.exp(-2.0 * math.pi * positive(cutoff_hz, "ForcePDLoop.cutoff_hz") * self.period)
        self.reset(0.0)

    def reset(self, f_measured: float) -> None:
        self._f_prev = float(f_measured)
        self._fdot = 0.0
        self.internals = {"fdot_hat": np.array([0.0])}

    def command(self, f_measured: float, f_desired: float) -> float:
        f = float(f_measured)
        self._fdot += self.alpha * ((f - self._f_prev) / self.period - self._fdot)
        self._f_prev = f
        self.internals = {"fdot_hat": np.array([self._fdot])}
        return (self.k_p * (float(f_desired) - f) - self.k_v * self._fdot) / self.stiffness


@dataclass(frozen=True)
class FrameTask:
    """Motion of a frame through the null space: some translational and rotational directions.

    The task rows are ``S [ṗ; ω]`` with S stacking ``position_axes`` (unit directions for ṗ)
    and ``orientation_axes`` (unit directions for ω); the task acceleration is
    ``a_t = S ([p̈_d; ω̇_d] + K_D ([ṗ_d; ω_d] − [ṗ; ω]) + K_P [p_d − p; ε])`` with ε the
    quaternion orientation error ``R ε^e_de`` in W (Siciliano & Villani 2000, eq. 22).

    Parameters
    ----------
    frame: the robot frame.
    position_axes: directions of ṗ to control (each (3,), normalised).
    orientation_axes: directions of ω to control (each (3,), normalised).
    axes_in: ``"world"`` (axes fixed in W) or ``"frame"`` (fixed in the task frame, turning
        with it; their rotation rate is neglected in J̇_t q̇).
    K_P: stiffness gain [1/s²]; K_D: damping gain [1/s] (scalars).
    target: ``"hold"``: the pose at reset, at rest; ``"reference"``: p_d, v_d, a_d, R_d, w_d,
        wd_d of the Reference.
    """

    frame: str
    position_axes: tuple[tuple[float, float, float], ...] = ()
    orientation_axes: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    axes_in: str = "world"
    K_P: float = 100.0
    K_D: float = 20.0
    target: str = "hold"

    # set by __post_init__ (object.__setattr__); declared for mypy only, so that it is not a
    # dataclass field at run time (no __init__ argument, not in repr, eq or fields())
    if TYPE_CHECKING:
        _S_local: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        label = f"FrameTask({self.frame!r})"
        if self.axes_in not in ("world", "frame"):
            raise ConfigError(f"{label}.axes_in: expected 'world' or 'frame', got {self.axes_in!r}")
        if self.target not in ("hold", "reference"):
            raise ConfigError(f"{label}.target: expected 'hold' or 'reference', got {self.target!r}")
        positive(self.K_P, f"{label}.K_P", allow_zero=True)
        positive(self.K_D, f"{label}.K_D", allow_zero=True)
        S = np.zeros((0, 6))
        for which, axes, offset in (("position_axes", self.position_axes, 0), ("orientation_axes", self.orientation_axes, 3)):
            for i, a in enumerate(axes):
                v = as_vector(a, 3, f"{label}.{which}[{i}]")
                norm = np.linalg.norm(v)
                if norm < 1e-12:
                    raise ConfigError(f"{label}.{which}[{i}]: expected a non-zero direction, got {v.tolist()}")
                row = np.zeros(6)
                row[offset : offset + 3] = v / norm
                S = np.vstack([S, row])
        if S.shape[0] == 0:
            raise ConfigError(f"{label}: expected at least one position or orientation axis")
        if np.linalg.matrix_rank(S) < S.shape[0]:
            raise ConfigError(f"{label}: the task axes are dependent")
        S.setflags(write=False)
        object.__setattr__(self, "_S_local", S)

    def selection(self, R_WF: np.ndarray) -> np.ndarray:
        """(k, 6) the task rows S in W."""
        S = self._S_local
        if self.axes_in == "world":
            return S
        return np.hstack([S[:, :3] @ R_WF.T, S[:, 3:] @ R_WF.T])


@register_controller
class MultiContactForceControl(Controller):
    """Force control of several contacts on several links, motion in the null space
    (Park & Khatib 2005, eqs 6, 13–15); see the module docstring for the law.

    Parameters
    ----------
    model: the controller's robot model (Λ̂_c, μ̂_c, p̂_c come from it).
    contacts: one :class:`ContactSpace` per control point (eqs 1–4), stacked in this order.
    loops: contact name → force loop (:class:`ForceLoop`), one per contact.
    desired_forces: contact name → desired force f_d,i [N] along its normal, a number or a
        :class:`~forcecontrol.profiles.Profile` of time; default: the Reference's wrench
        h_d read at every control point, ``f_d^l = N_c^l⁺ h_d`` (for a single control point).
    sensors: control-point frame → force sensor name; the sensor's wrench h (in W, at the
        control point's origin) gives the measured forces ``f^l = N_c^l⁺ h``. Default: the
        only force sensor, when there is a single control point.
    frame_task: optional :class:`FrameTask` served through the null space, with priority
        over the posture.
    K_q, D_q: the joint posture gains (Gains section). The posture target is the Reference's q_d (q̇_d, q̈_d) when given, else the
        configuration at reset, held.
    projector: ``"dynamic"`` (N_0ᵀ, eq. 10) or ``"kinematic"`` (N = I − J_c⁺ J_c, for
        comparison).

    Sensor faults and anti-windup (``docs/safety.md``): on a sample whose reading the
    sensor guard rejected (the law sees the last good one) and on a step that follows a
    command clipped at the effort limit, a loop with a ``hold(f_d)`` method (the Kalman
    loops: time update only, see :meth:`ActiveObserver.hold`) is held instead of updated;
    others (:class:`ForcePDLoop`, no integrator) get the held reading.

    Internals: per contact, ``<name>.f`` (measured) and ``<name>.f_d`` [N], ``<name>.f_star``
    [m/s²], ``<name>.theta_dot`` (ϑ_c,i [m/s]) and the loop's own internals prefixed
    ``<name>.``.
    """

    summary = "multi-link multi-contact force control, unit-mass contact coordinates, motion in the null space (Park & Khatib 2005)"
    GAINS = {
        "contacts": Gain("—", "one ContactSpace per control point (eqs 1-4), stacked in this order", "sequence"),
        "loops": Gain("—", "contact name → force loop (ForceLoop), whose command f* is an acceleration [m/s²] of the "
                      "unit-mass contact coordinate (eq. 17); its own gains (ForcePDLoop: k_p [1/s²], k_v [1/s], "
                      "stiffness [N/m]) carry their units", "mapping"),
        "desired_forces": Gain("N", "contact name → desired force f_d,i along its normal (a number or a Profile of "
                               "time); None: the Reference's wrench h_d", "mapping"),
        "frame_task": Gain("—", "a FrameTask served through the null space (its K_P [1/s²], K_D [1/s]); None: none",
                           "FrameTask"),
        "K_q": Gain("1/s²", "joint posture stiffness of the null-space acceleration a_q; 0: none", MATN),
        "D_q": Gain("1/s", "joint posture damping of a_q; None: 2 √K_q (critical damping of each mode)", MATN),
        "projector": Gain("—", "'dynamic' (N_0ᵀ, eq. 10) or 'kinematic' (N = I − J_c⁺ J_c, for comparison)"),
    }

    def __init__(
        self,
        model: RobotModel,
        contacts: Sequence[ContactSpace],
        loops: Mapping[str, ForceLoop],
        *,
        desired_forces: Mapping[str, float | Profile] | None = None,
        sensors: Mapping[str, str] | None = None,
        frame_task: FrameTask | None = None,
        K_q=0.0,
        D_q=None,
        projector: str = "dynamic",
    ) -> None:
        spaces = check_contact_spaces(contacts)
        names = contact_names(spaces)
        frames = [s.frame for s in spaces]
        if frame_task is not None:
            if not isinstance(frame_task, FrameTask):
                raise ConfigError(f"frame_task: expected a FrameTask or None, got {type(frame_task).__name__}")
            frames.append(frame_task.frame)
        super().__init__(model, dict.fromkeys(frames))
        self.contacts = spaces
        self.contact_names = names
        self.frame_task = frame_task
        if projector not in _PROJECTORS:
            raise ConfigError(f"projector: expected one of {list(_PROJECTORS)}, got {projector!r}")
        self.projector = projector
        self.loops = self._check_loops(loops, names)
        self._internal_names = {c: (f"{c}.f", f"{c}.f_d", f"{c}.f_star", f"{c}.theta_dot") for c in names}
        self.desired_forces = self._check_desired(desired_forces, names)
        self.sensors = self._check_sensors(sensors, spaces)
        n = model.nq
        self.K_q = gain_matrix(K_q, n, "K_q", allow_zero=True)
        if D_q is None:  # 2 √K_q, the symmetric square root (critical damping of each mode)
            w, V = np.linalg.eigh(0.5 * (self.K_q + self.K_q.T))
            D_q = 2.0 * (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T
            D_q = D_q if np.any(D_q) else 0.0
        self.D_q = gain_matrix(D_q, n, "D_q", allow_zero=True)
        self._q_hold = model.q_home
        self._pose_hold: tuple[np.ndarray, np.ndarray] | None = None
        # constants of the step, read only: the I of I − J_{t|c}⁺ J_{t|c}, the held posture's q̇_d, q̈_d
        self._identity, self._zeros = np.eye(n), np.zeros(n)
        self._identity.setflags(write=False)
        self._zeros.setflags(write=False)

    # -- validation ----------------------------------------------------------------------
    @staticmethod
    def _check_loops(loops: Mapping[str, ForceLoop], names: tuple[str, ...]) -> dict[str, ForceLoop]:
        if not isinstance(loops, Mapping):
            raise ConfigError(f"loops: expected a mapping contact name → force loop, got {type(loops).__name__}")
        missing, extra = set(names) - set(loops), set(loops) - set(names)
        if missing or extra:
            raise ConfigError(f"loops: expected one loop per contact {list(names)}, missing {sorted(missing)}, unknown {sorted(extra)}")
        for name, loop in loops.items():
            if not isinstance(loop, ForceLoop):
                raise ConfigError(f"loops[{name!r}]: expected an object with reset(f) and command(f, f_d), got {type(loop).__name__}")
        return {name: loops[name] for name in names}

    @staticmethod
    def _check_desired(desired, names: tuple[str, ...]) -> dict[str, Profile | float] | None:
        if desired is None:
            return None
        if not isinstance(desired, Mapping) or set(desired) != set(names):
            got = sorted(desired) if isinstance(desired, Mapping) else type(desired).__name__
            raise ConfigError(f"desired_forces: expected one set point per contact {list(names)}, got {got}")
        out: dict[str, Profile | float] = {}
        for name in names:
            value = desired[name]
            if isinstance(value, Profile):
                out[name] = value
            else:
                try:
                    x = float(value)
                except (TypeError, ValueError):
                    raise ConfigError(f"desired_forces[{name!r}]: expected a number [N] or a Profile, got {value!r}") from None
                if not math.isfinite(x):
                    raise ConfigError(f"desired_forces[{name!r}]: expected a finite force [N], got {value!r}")
                out[name] = x
        return out

    @staticmethod
    def _check_sensors(sensors, spaces: tuple[ContactSpace, ...]) -> dict[str, str | None]:
        frames = [s.frame for s in spaces]
        if sensors is None:
            if len(frames) > 1:
                raise ConfigError(f"sensors: expected a force sensor name for each control point {frames}, got none")
            return {frames[0]: None}
        if not isinstance(sensors, Mapping) or set(sensors) != set(frames):
            got = sorted(sensors) if isinstance(sensors, Mapping) else type(sensors).__name__
            raise ConfigError(f"sensors: expected one force sensor name per control point {frames}, got {got}")
        return {f: str(sensors[f]) for f in frames}

    # -- the law -------------------------------------------------------------------------
    def measured_forces(self, st: RobotState, obs: Observation) -> np.ndarray:
        """(m,) contact forces f̂_c [N]: per control point ``N_c^l⁺ h`` (least squares, by the
        normal equations N_cᵀ N_c f = N_cᵀ h; N_c has independent columns)."""
        return self._forces_along([s.normal_space(st.frames[s.frame].R) for s in self.contacts], obs)

    def _forces_along(self, normal_spaces: list[np.ndarray], obs: Observation) -> np.ndarray:
        """:meth:`measured_forces` from each contact space's N_c^l in W (in stacking order)."""
        out = []
        for s, N in zip(self.contacts, normal_spaces):
            h = np.asarray(obs.wrench(self.sensors[s.frame]), dtype=float)
            if h.shape != (6,):
                raise ShapeError(f"sensor {self.sensors[s.frame]!r}: expected a (6,) wrench, got shape {h.shape}")
            out.append(spd_solve(N.T @ N, N.T @ h, f"normal space of {s.frame!r}"))
        return np.concatenate(out)

    def desired(self, t: float, st: RobotState, ref: Reference) -> np.ndarray:
        """(m,) desired contact forces f_d [N] at time t [s]."""
        if self.desired_forces is not None:
            return np.array([v(t)[0] if isinstance(v, Profile) else v for v in self.desired_forces.values()])
        h_d = np.asarray(ref.h_d, dtype=float)
        return np.concatenate(
            [np.linalg.lstsq(s.normal_space(st.frames[s.frame].R), h_d, rcond=None)[0] for s in self.contacts]
        )

    def _reset(self, obs: Observation) -> None:
        st = self.model.state(obs.q, obs.qd, self.frames)
        f = self.measured_forces(st, obs)
        for loop, fi in zip(self.loops.values(), f):
            loop.reset(float(fi))
        self._q_hold = np.array(obs.q, dtype=float)
        if self.frame_task is not None:
            fs = st.frames[self.frame_task.frame]
            self._pose_hold = (fs.p.copy(), fs.R.copy())

    def _posture_acceleration(self, st: RobotState, ref: Reference) -> np.ndarray:
        if ref.q_d is not None:
            q_d = np.asarray(ref.q_d, dtype=float)
            qd_d = self._zeros if ref.qd_d is None else np.asarray(ref.qd_d, dtype=float)
            qdd_d = self._zeros if ref.qdd_d is None else np.asarray(ref.qdd_d, dtype=float)
        else:
            q_d, qd_d, qdd_d = self._q_hold, self._zeros, self._zeros
        return qdd_d + self.D_q @ (qd_d - st.qd) + self.K_q @ (q_d - st.q)

    def _frame_task_terms(self, st: RobotState, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
        """(J_t (k, n), a_t − J̇_t q̇ (k,)) of the frame task."""
        task = cast(FrameTask, self.frame_task)  # compute calls this only with a frame task
        fs = st.frames[task.frame]
        if task.target == "hold":
            if self._pose_hold is None:
                self._pose_hold = (fs.p.copy(), fs.R.copy())
            p_d, R_d = self._pose_hold
            v_d = a_d = _ZERO6
        else:
            p_d, R_d = np.asarray(ref.p_d, dtype=float), np.asarray(ref.R_d, dtype=float)
            v_d = _floats(ref.v_d, 3) + _floats(ref.w_d, 3)
            a_d = _floats(ref.a_d, 3) + _floats(ref.wd_d, 3)
        # e = [p_d − p; ε], ε = R_e ε_de (eq. 22) by quaternion_error_world's kernel, R_d and
        # the model's R_e checked as it checks them (finite (3, 3): a ConfigError naming them)
        e = (p_d - fs.p).tolist() + list(_quaternion_error_world(rot(fs.R, "R_e"), rot(R_d, "R_d")))
        # a_d + K_D (v_d − v) + K_P e entry by entry in plain floats: numpy's elementwise
        # operations on these 6-vectors, in the same order (the same bits), without a call each
        v, K_D, K_P = fs.v.tolist(), task.K_D, task.K_P
        drive = np.array([a_d[i] + K_D * (v_d[i] - v[i]) + K_P * e[i] for i in range(6)])
        S = task.selection(fs.R)
        a_t = S @ drive
        return S @ fs.J, a_t - S @ fs.Jdqd

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        # each N_c^l once a step, for J_c (eqs 3-4) and for the measured forces
        normals = [s.normal_space_and_offsets(st.frames[s.frame].R) for s in self.contacts]
        J_c, Jdqd_c = stacked_contact_jacobian(self.contacts, st, normals)
        dyn = contact_space_dynamics(st, J_c, Jdqd_c, self.contact_names)
        f = self._forces_along([N for N, _ in normals], obs)
        f_d = self.desired(t, st, ref)
        if self.sample_ok and not self.saturated:
            f_star = np.array([loop.command(float(fi), float(fdi)) for loop, fi, fdi in zip(self.loops.values(), f, f_d)])
        else:  # a rejected reading or a saturated command: the loops that can hold, hold
            self.integration_step(0.0)  # counted
            f_star = np.array([
                cast(_HoldingLoop, loop).hold(float(fdi)) if callable(getattr(loop, "hold", None))
                else loop.command(float(fi), float(fdi))
                for loop, fi, fdi in zip(self.loops.values(), f, f_d)
            ])
        F_c = dyn.Lambda_c @ f_star + dyn.mu_c + dyn.p_c + f  # eq. 13

        # null-space motion: frame task first, posture in what it leaves free
        a_q = self._posture_acceleration(st, ref)
        if self.frame_task is not None:
            J_t, r_t = self._frame_task_terms(st, ref)
            N0 = dyn.N0T.T
            J_tc = J_t @ N0
            r = r_t - J_t @ (dyn.Jbar_c @ (f_star - Jdqd_c))
            J_tc_pinv = pseudo_inverse(J_tc, rcond=1e-6)
            a_0 = J_tc_pinv @ r + (self._identity - J_tc_pinv @ J_tc) @ a_q
        else:
            a_0 = a_q
        bias = st.tau_bias  # b + g: Coriolis, centrifugal, joint friction and gravity
        if self.projector == "dynamic":
            tau = J_c.T @ F_c + dyn.N0T @ (st.M @ a_0 + bias)  # eq. 6
        else:
            N = kinematic_null_space_projector(J_c)
            tau = J_c.T @ F_c + dyn.N0T @ bias + N.T @ (st.M @ a_0)

        self.internals = self._internals(f, f_d, f_star, J_c @ st.qd)
        return tau

    def _internals(self, f: np.ndarray, f_d: np.ndarray, f_star: np.ndarray, theta_dot: np.ndarray) -> dict[str, np.ndarray]:
        """The logged internals (class docstring): per contact its forces, f*, ϑ̇ and its loop's own."""
        internals: dict[str, np.ndarray] = {}
        # (1,) views of the four (m,) arrays, made for this step and never written after
        for i, (name, loop) in enumerate(self.loops.items()):
            k_f, k_fd, k_star, k_theta = self._internal_names[name]
            one = slice(i, i + 1)
            internals[k_f] = f[one]
            internals[k_fd] = f_d[one]
            internals[k_star] = f_star[one]
            internals[k_theta] = theta_dot[one]
            for key, value in (getattr(loop, "internals", None) or {}).items():
                if not (type(value) is np.ndarray and value.dtype == _F64 and value.ndim):  # else as is, as
                    value = np.atleast_1d(np.asarray(value, dtype=float))  # asarray, atleast_1d return it
                internals[f"{name}.{key}"] = value
        return internals


__all__ = ["ForceLoop", "ForcePDLoop", "FrameTask", "MultiContactForceControl"]

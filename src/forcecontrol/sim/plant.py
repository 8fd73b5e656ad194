"""The true robot in its environment: joint accelerations under torque, contacts and
rigid constraints, and their integration over one physics step."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

from ..environments.base import Contact, RigidConstraint
from ..environments.constraint import PlaneConstraint
from .._linalg import spd_inverse_root, spd_solve
from .._validation import positive
from ..errors import ConfigError
from ..robots.base import RobotModel, takes_lean_step
from ..robots.state import FrameState, RobotState


class PlantInterface(Protocol):
    """What :func:`~forcecontrol.sim.simulate` asks of the true robot in its environment:
    :class:`Plant` (the project's) and :class:`~forcecontrol.sim.mujoco_plant.MujocoPlant`
    (MuJoCo) both have it. Each method is documented on :class:`Plant`.

    Optional (not a member: :class:`Plant` has none, and the
    :class:`~forcecontrol.sim.sensor_bank.SensorBank` looks it up): ``sensor_wrench(spec,
    terms) -> (6,) array or None``, the raw reading r_S [N, N m] of the force sensor ``spec``
    at the state of ``terms``, the wrench on the sensor in its frame S about S's origin (the
    tool's weight included), or None where the plant has no sensor of its own for it; the
    bank then sums the contacts it feels and the modelled tool's weight
    (:class:`~forcecontrol.sim.sensors.ForceSensor`)."""

    @property
    def robot(self) -> RobotModel: ...

    @property
    def contacts(self) -> tuple[Contact, ...]: ...

    @property
    def constraints(self) -> tuple[RigidConstraint, ...]: ...

    @property
    def frames(self) -> tuple[str, ...]: ...

    @property
    def joint_friction(self) -> bool: ...

    @joint_friction.setter
    def joint_friction(self, on: bool) -> None: ...

    def set_step(self, dt_physics: float, integrator: str = "semi-implicit-euler") -> None: ...

    def reset(self) -> None: ...

    def terms(self, q: np.ndarray, qd: np.ndarray, t: float, frames: Sequence[str] = ()) -> "Terms": ...

    def solve(self, terms: "Terms", tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def constraint_wrenches(self, terms: "Terms", lam: np.ndarray) -> np.ndarray: ...

    def step(self, integrator: str, q: Any, qd: Any, t: float, dt: float, tau: Any,
             first: "Terms | None" = None) -> tuple[np.ndarray, np.ndarray]: ...

    def contact_frequency_bound(self, q: np.ndarray) -> tuple[float, float]: ...

    def joint_rate_bound(self, q: np.ndarray) -> float: ...

    def joint_friction_metadata(self) -> dict: ...

    def joint_limit_metadata(self, q_log: np.ndarray) -> dict: ...


@dataclass(frozen=True)
class Evaluation:
    """Everything the plant computes at (q, q̇, t) for an applied torque.

    Attributes
    ----------
    state: the robot's state at the contact and constraint frames.
    wrenches: (c, 6) wrench each compliant contact receives from the robot, in W [N, N m].
    lam: (m,) multipliers of the rigid constraints [N] (force on the robot is Dᵀ λ).
    constraint_wrenches: (k, 6) wrench the robot exerts at each rigid constraint, in W.
    qdd: (n,) joint accelerations [rad/s²].
    phi: (m,) constraint violations Φ [m].
    """

    state: RobotState
    wrenches: np.ndarray
    lam: np.ndarray
    constraint_wrenches: np.ndarray
    qdd: np.ndarray
    phi: np.ndarray


@dataclass(eq=False)
class Terms:
    """The torque-independent part of the plant's equations at (q, q̇, t) (made once per
    physics step, hence a plain dataclass, not a frozen one: treat it as read-only).

    external: (n,) ``Σ J_iᵀ h_i`` [N m], the contacts' reaction torques (plus the joint
    friction ``f_c reg(q̇)`` when it is applied explicitly), so that the net joint torque
    is ``τ − external``; A, b: constraint rows ``A q̈ = b`` (None without constraints);
    Ds: each constraint's D; phi: (m,) violations; friction: per contact with friction in
    contact, when the step takes it implicitly, (J_v (3, n), its
    :class:`~forcecontrol.environments.base.FrictionLinearisation`) (empty otherwise).
    """

    state: RobotState
    wrenches: np.ndarray
    external: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    Ds: list | None
    phi: np.ndarray
    friction: tuple = ()
    _bias: np.ndarray | None = field(default=None, init=False, repr=False)

    @property
    def bias(self) -> np.ndarray:
        """(n,) ``h + Σ J_iᵀ h_i`` [N m] (plus the explicit joint friction): the torque M q̈
        balances against τ; h is computed on this first read, and the sum kept (a plain
        attribute, not a ``cached_property``, whose lock costs more than the sum)."""
        bias = self._bias
        if bias is None:
            bias = self._bias = self.state.tau_bias + self.external
        return bias


_NO_ROWS = np.zeros(0)  # no constraint rows: no multipliers λ, no violations Φ (read-only, shared)
_NO_ROWS.flags.writeable = False
_NO_WRENCHES = np.zeros((0, 6))  # no contacts: no contact wrenches (read-only, shared)
_NO_WRENCHES.flags.writeable = False
_F64 = np.dtype(float)
_ZERO_WRENCH = np.zeros(6)  # a contact's wrench out of contact (read-only, shared)
_ZERO_WRENCH.flags.writeable = False


class Plant:
    """``M q̈ + h = τ − Σ J_iᵀ h_i + Σ A_kᵀ λ_k`` with ``A_k = D_k J_k`` (linear rows).

    Rigid constraints are enforced at the acceleration level with Baumgarte stabilisation
    of the drift, ``Φ̈ + 2 ω_b Φ̇ + ω_b² Φ = 0``:

        A q̈ = −D J̇q̇ − γ − 2 ω_b Φ̇ − ω_b² Φ,      Φ̇ = D ṗ + ∂Φ/∂t,
        λ = (A M⁻¹ Aᵀ)⁻¹ (b − A M⁻¹ (τ − h − Σ Jᵀh)),

    which is the multiplier of Ohkami et al. 1996, eqs 15–26, in McClamroch's form.

    Without rigid constraints and without friction taken implicitly in the step, q̈ is the
    robot's forward dynamics of the net torque, ``q̈ = FD(q, q̇, τ − Σ J_iᵀ h_i)``
    (:meth:`RobotModel.forward_dynamics`: Featherstone's articulated-body algorithm on a
    Pinocchio model, which forms neither M nor h); the state then carries only the contact
    frames. Constraints and implicit friction change the system's matrix and form M.

    Joint Coulomb friction (``joint_friction=True``; off by default). Each joint receives

        τ_f,i = −f_c,i reg(q̇_i),     reg(q̇) = q̇ / v_reg for |q̇| < v_reg, sign(q̇) beyond,

    with f_c = ``robot.joint_coulomb_friction`` [N m] (the URDF's ``<dynamics friction>``)
    and v_reg = ``joint_friction_v_reg`` [rad/s]: the regularised Coulomb law of
    :mod:`forcecontrol.environments.friction` with one level for stick and slip (a URDF gives
    one magnitude). A joint loaded by |τ| < f_c creeps at ``q̇ = v_reg τ / f_c`` (below
    v_reg); a larger load breaks it away, and it slides under ``τ − f_c sign(q̇)``. The
    controller's model is not touched: f_c is not part of h.

    The band is stiff: its slope f_c / v_reg on a light joint is a damping rate of
    f_c / (v_reg M_ii), 4.3e4 1/s on the Panda's wrist at v_reg = 1e-3 rad/s. Semi-implicit
    Euler therefore takes the friction implicitly, at the new velocity q̇_{k+1} = q̇_k + Δt q̈:

        M q̈ = τ − h − Σ Jᵀh − f_c reg(q̇_{k+1}),

    solved exactly by an active set over the joints' modes (in the band: the slope f_c/v_reg
    joins M as Δt f_c/v_reg; sliding: the constant ±f_c), starting from the modes at q̇_k and
    switching a joint whose new velocity contradicts its mode (usually no switch, one
    solve). The law being continuous and monotone, the solution is unique; the step is
    stable at any Δt, the creep above is its exact fixed point, and a joint sliding under a
    constant load accelerates exactly at (τ − f_c)/M. RK4 applies τ_f explicitly, and its
    automatic step is bounded by the band's rate
    (:func:`~forcecontrol.sim.simulate.choose_substeps`).

    Contact friction is stiff in the same way (a regularised Coulomb band of slope
    μ f_n / v_reg at the tool's apparent mass) and semi-implicit Euler takes it linearly
    implicitly: with G_i = ∂F_i/∂ṗ the friction law's Jacobian at the contact
    (:meth:`~forcecontrol.environments.base.Contact.friction_linearisation`), F_i(ṗ_{k+1}) ≈ F_i(ṗ_k)
    + G_i J_v Δt q̈, so that

        (M + Δt Σ J_vᵀ G_i J_v) q̈ = τ − h − Σ J_iᵀ h_i(q, q̇_k).

    In the band the law is linear (the regularising chord), so this is exact there: a stuck
    contact creeps at exactly the law's fixed point, at any step; sliding, G holds the
    law's curvature across the direction of slip and its slope along it (a falling Stribeck
    branch left explicit); a sliding contact whose new velocity would enter the band or
    reverse is solved again in the band (:meth:`solve`). The automatic step is then bounded by the normal law alone, not
    by the band's slope (1.8e2 physics steps per control step on chiaverini-drift before,
    against a few now).

    Joint position limits (``joint_stops=True``, the default): hard stops at the robot's
    ``q_limits``, as an inelastic velocity constraint applied after every physics step.
    When a step would carry a set S of joints past their limits, those joints are put back
    on their limits and an impulse ``p = E λ`` on them (E: the columns of S) removes their
    outward velocity, with the rest of the arm responding through the inertia,

        q̇⁺ = q̇ + M⁻¹ E λ,     λ = −(Eᵀ M⁻¹ E)⁻¹ Eᵀ q̇    (for the joints of S moving outward),

    Newton's impact law with zero restitution (a perfectly plastic stop, as a mechanical
    end stop with its rubber buffer): the joints' velocity into the stop vanishes, nothing
    bounces back and kinetic energy only decreases. Why not a stiff spring-damper: its
    stiffness would bound the physics step (and change the step the papers' runs take
    today), while the projection costs nothing until a joint reaches a limit and is stable
    at any step. The logged q then never exceeds a limit; each engagement is counted
    (:meth:`joint_limit_metadata`, ``result.metadata["joint_limits"]``) with the largest
    penetration a step would have made. ``joint_stops=False`` leaves the joints free and
    only flags, in the same metadata, how far past its limits the run went.
    """

    def __init__(
        self,
        robot: RobotModel,
        contacts: Sequence[Contact] = (),
        constraints: Sequence[RigidConstraint] = (),
        *,
        joint_friction: bool = False,
        joint_friction_v_reg: float = 1e-3,
        joint_stops: bool = True,
    ) -> None:
        self.robot = robot
        self.contacts = tuple(contacts)
        self.constraints = tuple(constraints)
        names = [c.name for c in self.contacts] + [c.name for c in self.constraints]
        if len(set(names)) != len(names):
            raise ConfigError(f"environment: contact and constraint names must be unique, got {names}")
        frames = [c.frame for c in self.contacts] + [c.frame for c in self.constraints]
        self.frames = robot.check_frames(dict.fromkeys(frames))
        self.baumgarte_omega = 0.0
        self._n = robot.nq
        self._one_joint = robot.nq == 1  # the solve in Python floats (_solve_one_joint)
        # the constraint's row in Python floats (_plane_row_one_joint)
        self._plane_one_joint = self._one_joint and len(self.constraints) == 1 and type(self.constraints[0]) is PlaneConstraint
        plane = self.constraints[0] if self._plane_one_joint else None
        self._plane = plane if isinstance(plane, PlaneConstraint) else None  # that plane (typed as one)
        self.joint_friction = joint_friction
        self.joint_friction_v_reg = positive(joint_friction_v_reg, "plant.joint_friction_v_reg")
        f_c = np.asarray(robot.joint_coulomb_friction, dtype=float)
        if f_c.shape != (robot.nq,) or not np.all(np.isfinite(f_c)) or np.any(f_c < 0.0):
            raise ConfigError(f"robot.joint_coulomb_friction: expected {robot.nq} finite values >= 0 [N m], got {f_c.tolist()}")
        self._f_c = f_c
        self._dt = 0.0  # the physics step, for the implicit friction (0: explicit)
        self._implicit_friction = True
        if not isinstance(joint_stops, (bool, np.bool_)):
            raise ConfigError(f"plant.joint_stops: expected True or False, got {joint_stops!r}")
        self.joint_stops = bool(joint_stops)
        lo, hi = robot.q_limits
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if lo.shape != (robot.nq,) or hi.shape != (robot.nq,) or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
                                                                     and np.all(lo < hi)):
            raise ConfigError(f"robot.q_limits: expected finite (lower, upper) of {robot.nq} joints with lower < upper, "
                              f"got {lo.tolist()}, {hi.tolist()}")
        self._q_lo, self._q_hi = lo, hi
        self._q_lo_list, self._q_hi_list = lo.tolist(), hi.tolist()
        self._frames_asked: object = None  # the extra frames last given to terms(), and the frames computed
        self._frames_with: tuple[str, ...] = self.frames
        # the physics step on the robot's frames alone where it may (:meth:`_qdd`)
        self._lean = takes_lean_step(robot) and not self.constraints
        # each contact's wrench (and friction linearisation) from its frame origin's p, ṗ alone
        # (Contact.evaluate); where all of them are, the lean step forms no rotation nor J̇q̇
        self._at_origin = tuple(bool(c.origin_only) for c in self.contacts)
        self._origins_only = self._lean and all(self._at_origin)
        # the lean Euler step (:meth:`_euler_at_origins`): the frames' ids, where the robot lists
        # their origins by id (PinocchioRobot.step_origins_by_id; None: no such step), and each
        # contact with the index of its frame among them
        ids_of = getattr(robot, "lean_origin_ids", None)
        self._origin_ids = (ids_of(self.frames) if self._origins_only and not self._one_joint and callable(ids_of)
                            else None)
        self._contact_origins = tuple((c, self.frames.index(c.frame)) for c in self.contacts)
        self._friction_last_step = False  # whether the last such step had a contact's friction in its solve
        self._stop_steps = np.zeros(robot.nq, dtype=int)  # physics steps in which each stop engaged
        self._stop_depth = np.zeros(robot.nq)  # largest penetration a step would have made [rad]
        #: whether the lean Euler step takes its compiled arithmetic where it may (numba
        #: installed, frictionless planes of the library's normal laws on a Pinocchio robot:
        #: :mod:`._compiled_plane_step`, the Python step's to round-off); False: the Python step
        self.compiled_step = True
        self._plane_step: Any = None  # that step (None: not made yet; False: not carried)

    @property
    def joint_friction(self) -> bool:
        """Whether the robot's joint Coulomb friction is applied (see the class docstring)."""
        return self._joint_friction

    @joint_friction.setter
    def joint_friction(self, on: bool) -> None:
        if not isinstance(on, (bool, np.bool_)):
            raise ConfigError(f"plant.joint_friction: expected True or False, got {on!r}")
        self._joint_friction = bool(on)

    def set_step(self, dt_physics: float, integrator: str = "semi-implicit-euler") -> None:
        """Choose the drift-stabilisation rate for a physics step, ω_b = 0.2 / dt, and how
        the joint friction is integrated (implicitly by semi-implicit Euler, explicitly by
        RK4)."""
        self.baumgarte_omega = 0.2 / dt_physics
        self._dt = dt_physics
        self._implicit_friction = integrator == "semi-implicit-euler"

    def joint_friction_metadata(self) -> dict:
        """What the plant does with the robot's joint Coulomb friction, for a Result."""
        out = {"applied": self.joint_friction, "coulomb_N_m": self._f_c.tolist()}
        if self.joint_friction:
            out.update(v_reg_rad_per_s=self.joint_friction_v_reg,
                       law="tau_f = -f_c q̇ / max(|q̇|, v_reg) (regularised Coulomb)",
                       integration="implicit" if self._friction_in_solve() else "explicit")
        elif np.any(self._f_c > 0.0):
            out["note"] = "the robot's joint Coulomb friction is left out of the plant (Plant(joint_friction=False))"
        return out

    def terms(self, q: np.ndarray, qd: np.ndarray, t: float, frames: Sequence[str] = ()) -> "Terms":
        """Everything at (q, q̇, t) that does not depend on the torque.

        ``frames`` adds frames to compute (sensors, logging) beyond the contact frames.
        """
        # only the frames now: M and h are computed if the solve reads them (RobotState)
        if not frames:
            names = self.frames
        elif frames is self._frames_asked:  # the same tuple of extra frames as last time (simulate's, every step)
            names = self._frames_with
        else:
            names = tuple(dict.fromkeys(self.frames + tuple(frames)))
            if type(frames) is tuple:  # immutable: remembered with the frames it adds
                self._frames_asked, self._frames_with = frames, names
        st = self.robot.state(q, qd, names, dynamics=False)
        implicit = self._friction_in_solve()
        if self._joint_friction and not implicit:
            external = self._f_c * np.clip(st.qd / self.joint_friction_v_reg, -1.0, 1.0)  # f_c reg(q̇), explicit
        else:
            external = np.zeros(self._n)
        wrenches, friction = self._contact_terms(st, t, external, implicit) if self.contacts else (_NO_WRENCHES, ())
        if not self.constraints:
            return Terms(st, wrenches, external, None, None, None, _NO_ROWS, friction)
        wb = self.baumgarte_omega
        # one plane on one joint: its row in floats, in fresh arrays (no copy of Φ); the flag is the
        # switch (tests turn it off for the general path), the second test types the plane
        if self._plane_one_joint and self._plane is not None:
            D, A, b, phi = _plane_row_one_joint(self._plane, st.frames[self._plane.frame], t, wb)
            return Terms(st, wrenches, external, A, b, [D], phi, friction)
        rows = [_constraint_rows(rc, st.frames[rc.frame], t, wb) for rc in self.constraints]
        if len(rows) == 1:  # the one constraint's rows are the system's, fresh arrays (vstack would copy them)
            D, A, b, phi = rows[0]
            return Terms(st, wrenches, external, A, b, [D], np.array(phi, dtype=float), friction)
        Ds, A_rows, b_rows, phis = zip(*rows)
        return Terms(st, wrenches, external, np.vstack(A_rows), np.concatenate(b_rows), list(Ds), np.concatenate(phis),
                     friction)

    def _contact_terms(self, st: RobotState, t: float, external: np.ndarray,
                       implicit: bool) -> tuple[np.ndarray, tuple]:
        """The contacts' wrenches (c, 6) in W, their reaction torques added into ``external``
        (n,) [N m], and the friction linearisations the step takes implicitly (``implicit``)."""
        wrenches = np.zeros((len(self.contacts), 6))
        friction = []
        for i, c in enumerate(self.contacts):
            fs = st.frames[c.frame]
            if self._at_origin[i]:  # the wrench and the linearisation from one evaluation
                w, lin = c.evaluate(fs.p, fs.v[:3], t, implicit)
                if w is not None:
                    wrenches[i] = w
                self._add_reaction(external, fs.J, w)
            else:
                w = c.wrench(fs, t)
                wrenches[i] = w
                external += fs.J.T @ w
                lin = c.friction_linearisation(fs, t) if implicit else None
            if lin is not None:
                friction.append((fs.J[:3], lin))
        return wrenches, tuple(friction)

    def _add_reaction(self, external: np.ndarray, J: np.ndarray, h: np.ndarray | None) -> None:
        """``external += Jᵀ h`` [N m] for a contact's wrench h (6,) [N, N m] (or None: no
        wrench, out of contact) at a frame of Jacobian J (6, n).

        A zero wrench's torques are ±0: adding them changes nothing but a −0 of ``external``
        (into +0), which only the explicit joint friction can hold (``f_c reg(q̇)`` of a
        joint without friction); there they are added, elsewhere skipped (the same bits).
        ``J.T.dot(h)`` is the same BLAS product as ``J.T @ h`` (and ``np.dot``) with less
        overhead."""
        if h is not None:
            external += J.T.dot(h)
        elif self._joint_friction:
            external += J.T.dot(_ZERO_WRENCH)

    def _friction_in_solve(self) -> bool:
        """Whether friction (the joints' and the contacts') is taken implicitly, in :meth:`solve`."""
        return self._implicit_friction and self._dt > 0.0

    def solve(self, terms: "Terms", tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ [rad/s²], λ [N]) under the applied torque τ [N m] (with the joint and contact
        friction at the step's new velocity, when they are taken implicitly: class docstring).

        Contact friction: each contact starts in the mode of its velocity at the step's start
        (in the band |v_t| < v_reg: F = β v_t, exactly linear; sliding: the law's Jacobian
        G), and a sliding contact whose new velocity would enter the band or reverse is
        solved again in the band, where the linear law holds: the step does not carry it
        across the band (which a sliding step of Δv > 2 v_reg would).

        Without constraints and without implicit friction in this step, q̈ is the robot's
        forward dynamics of the net torque τ − Σ J_iᵀ h_i (Pinocchio's articulated-body
        algorithm: neither M nor its factorisation is formed); otherwise M is formed and
        the system above solved (the same q̈ to round-off where both apply)."""
        if not terms.friction:
            if terms.A is None and not (self._joint_friction and self._friction_in_solve()):
                return self.robot.forward_dynamics(terms.state, tau - terms.external), _NO_ROWS
            return self._solve_joints(terms, tau, terms.state.M)
        dt = self._dt
        qd = terms.state.qd
        band = [float(lin.v_t @ lin.v_t) < lin.band_edge**2 for _, lin in terms.friction]
        for _ in range(len(band) + 1):
            M = terms.state.M.copy()
            tau_eff = tau
            for (Jv, lin), in_band in zip(terms.friction, band):
                if in_band:  # F = β v_t at the new velocity: the force at the old one replaced
                    M += (dt * lin.band_slope) * (Jv.T @ lin.P_t @ Jv)
                    tau_eff = tau_eff + Jv.T @ (lin.F - lin.band_slope * lin.v_t)
                else:
                    M += dt * (Jv.T @ lin.G @ Jv)
            qdd, lam = self._solve_joints(terms, tau_eff, M)
            changed = False
            for i, (Jv, lin) in enumerate(terms.friction):
                if band[i]:
                    continue
                v_new = lin.P_t @ (Jv @ (qd + dt * qdd))
                if float(v_new @ v_new) < lin.band_edge**2 or float(v_new @ lin.v_t) < 0.0:
                    band[i], changed = True, True
            if not changed:
                return qdd, lam
        return qdd, lam  # pragma: no cover - each contact switches at most once

    def _solve_joints(self, terms: "Terms", tau: np.ndarray, M0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q̈, λ) with the inertia M0 (M plus the implicit contact friction), the joint
        friction taken implicitly when it is applied (class docstring); one joint without
        joint friction in the solve: ``τ − bias`` in floats, then :func:`_solve_one_joint`."""
        if not (self._joint_friction and self._friction_in_solve()):
            if self._one_joint and type(tau) is np.ndarray and tau.size == 1 and (terms.A is None or terms.A.shape[0] == 1):
                # one joint: τ − bias in floats (the same subtraction, without its array), then _solve's path
                return _solve_one_joint(tau.item() - terms.bias.item(), M0.item(), terms.A, terms.b)
            return self._solve(terms, tau - terms.bias, M0)
        qd, dt, v_reg, f_c = terms.state.qd, self._dt, self.joint_friction_v_reg, self._f_c
        mode = np.where(np.abs(qd) < v_reg, 0.0, np.sign(qd))  # 0: in the band, ±1: sliding
        slope = f_c / v_reg
        base = tau - terms.bias
        for _ in range(2 * self._n + 2):
            band = mode == 0.0
            # band: f_c (q̇ + Δt q̈) / v_reg; sliding: ±f_c
            rhs = base - np.where(band, slope * qd, f_c * mode)
            M = M0 + np.diag(np.where(band, dt * slope, 0.0))
            qdd, lam = self._solve(terms, rhs, M)
            v = qd + dt * qdd
            new = np.where(np.abs(v) <= v_reg, 0.0, np.sign(v))
            new[(f_c == 0.0)] = mode[(f_c == 0.0)]  # a joint without friction has no mode to switch
            if np.array_equal(new, mode):
                return qdd, lam
            mode = new
        return qdd, lam  # pragma: no cover - the active set settles in a few switches

    def _solve(self, terms: "Terms", rhs: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q̈, λ) of ``M q̈ = rhs + Aᵀ λ`` with the constraint rows of ``terms``: Cholesky
        solves of M for rhs and Aᵀ, then ``A M⁻¹ Aᵀ λ = b − A M⁻¹ rhs`` (one joint and at most
        one row: :func:`_solve_one_joint`, the same operations in Python floats)."""
        if self._one_joint and (terms.A is None or terms.A.shape[0] == 1):
            return _solve_one_joint(rhs.item(), M.item(), terms.A, terms.b)
        if terms.A is None:
            return spd_solve(M, rhs, "plant M(q)"), _NO_ROWS
        rhs_AT = np.empty((self._n, 1 + terms.A.shape[0]))  # [rhs, Aᵀ], what np.column_stack builds, without its checks
        rhs_AT[:, 0], rhs_AT[:, 1:] = rhs, terms.A.T
        sol = spd_solve(M, rhs_AT, "plant M(q)")
        Minv_rhs, Minv_AT = sol[:, 0], sol[:, 1:]
        lam = spd_solve(terms.A @ Minv_AT, terms.b - terms.A @ Minv_rhs, "constraint matrix A M⁻¹ Aᵀ (constraint rows dependent or singular)")
        return Minv_rhs + Minv_AT @ lam, lam

    def constraint_wrenches(self, terms: "Terms", lam: np.ndarray) -> np.ndarray:
        """(k, 6) wrench the robot exerts at each rigid constraint, ``[−Dᵀ λ; 0]`` in W (one
        plane on one joint: its one row in Python floats, each entry ``0 + (−d_i) λ`` as
        numpy's matmul of −Dᵀ (3, 1) by λ (1,) forms it, a −0 product made +0)."""
        if self._plane_one_joint and terms.Ds is not None and len(terms.Ds) == 1:
            d0, d1, d2 = terms.Ds[0][0].tolist()
            lam0 = lam.item()
            return np.array([[0.0 + -d0 * lam0, 0.0 + -d1 * lam0, 0.0 + -d2 * lam0, 0.0, 0.0, 0.0]])
        cw = np.zeros((len(self.constraints), 6))
        k = 0
        for i, D in enumerate(terms.Ds or ()):
            m = D.shape[0]
            cw[i, :3] = -D.T @ lam[k : k + m]
            k += m
        return cw

    def evaluate(self, q: np.ndarray, qd: np.ndarray, t: float, tau: np.ndarray, frames: Sequence[str] = ()) -> Evaluation:
        """All plant quantities at (q, q̇, t) under τ."""
        terms = self.terms(q, qd, t, frames)
        qdd, lam = self.solve(terms, tau)
        return Evaluation(terms.state, terms.wrenches, lam, self.constraint_wrenches(terms, lam), qdd, terms.phi)

    def reset(self) -> None:
        for c in self.contacts:
            c.reset()
        self._friction_last_step = False
        self._stop_steps[:] = 0
        self._stop_depth[:] = 0.0

    # -- joint position limits ---------------------------------------------------------
    def _joint_stops(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) after the hard stops (class docstring), for a step that left some joint
        outside its range (:meth:`step` tests that, every joint inside being the common
        case, with one pass over Python floats)."""
        below, above = q < self._q_lo, q > self._q_hi
        hit = below | above
        depth = np.where(below, self._q_lo - q, np.where(above, q - self._q_hi, 0.0))
        self._stop_steps += hit
        np.maximum(self._stop_depth, depth, out=self._stop_depth)
        q = np.clip(q, self._q_lo, self._q_hi)
        outward = (below & (qd < 0.0)) | (above & (qd > 0.0))
        if np.any(outward):
            S = np.flatnonzero(outward)
            M = self.robot.state(q, qd, dynamics=False).M
            MinvE = spd_solve(M, np.eye(self._n)[:, S], "plant M(q) (joint stop)")
            lam = spd_solve(MinvE[S], -qd[S], "joint-stop matrix Eᵀ M⁻¹ E")
            qd = qd + MinvE @ lam
            qd[S] = 0.0  # exactly, against rounding
        return q, qd

    def joint_limit_metadata(self, q_log: np.ndarray) -> dict:
        """What the joint limits did in a run, from its logged q (T, n) [rad] and the
        stops' counters: per joint, ``steps_at_limit`` (control steps whose q is on or
        past a limit, within 1e-9 rad), ``max_excursion`` [rad] (hard stops: the deepest a
        physics step would have gone past the limit before the stop took it back; no
        stops: how far past the limit the logged q went; 0 when never past),
        ``stop_engagements`` (physics steps in which the stop acted; hard stops only)."""
        lo, hi = self._q_lo, self._q_hi
        q_log = np.asarray(q_log, dtype=float).reshape(-1, self._n)
        past = np.maximum(q_log - hi, lo - q_log) if q_log.size else np.zeros((0, self._n))
        at = past >= -1e-9
        logged_excursion = np.maximum(past.max(axis=0), 0.0) if q_log.size else np.zeros(self._n)
        out: dict = {
            "mode": "hard-stop" if self.joint_stops else "flag only",
            "lower": lo.tolist(),
            "upper": hi.tolist(),
            "steps_at_limit": at.sum(axis=0).astype(int).tolist(),
            "max_excursion": (np.maximum(self._stop_depth, logged_excursion) if self.joint_stops
                              else logged_excursion).tolist(),
            "hit": bool(at.any()) or bool(np.any(self._stop_steps)),
        }
        if self.joint_stops:
            out["stop_engagements"] = self._stop_steps.astype(int).tolist()
            out["law"] = "inelastic joint stop: q projected on the limit, outward q̇ removed by an impulse through M"
        return out

    # -- one physics step --------------------------------------------------------------
    def _qdd(self, q: np.ndarray, qd: np.ndarray, t: float, tau: np.ndarray) -> np.ndarray:
        """q̈ [rad/s²] at (q, q̇, t) under τ, for a physics step that keeps nothing else:
        :meth:`solve` on :meth:`terms`, or, where the step is the robot's forward dynamics
        of ``τ − Σ J_iᵀ h_i`` (no constraint, no friction taken implicitly), the same
        operations on the frames alone: the same numbers, without the terms (and, where the
        robot computes them without a state, ``robot.lean_step``, without the state:
        :meth:`RobotModel.step_frames`, :meth:`RobotModel.forward_dynamics_at`; and where
        every contact reads its frame's origin alone, on the origins:
        :meth:`_qdd_at_origins`).

        A contact's friction taken implicitly is found on the frames (its linearisation),
        and the step then goes to :meth:`solve`; after such a step the next one goes there
        at once (a contact stays stuck or sliding for many steps; either way q̈ is the
        same, and the frames are not computed twice)."""
        implicit = self._implicit_friction and self._dt > 0.0  # _friction_in_solve()
        if self.constraints or (implicit and (self._joint_friction or self._friction_last_step)):
            return self._qdd_of_terms(q, qd, t, tau)
        robot = self.robot
        lean = self._lean and type(q) is np.ndarray is type(qd) and q.dtype == _F64 == qd.dtype
        if lean and self._origins_only:
            return self._qdd_at_origins(q, qd, t, tau, implicit)
        if lean:
            frames = robot.step_frames(q, qd, self.frames)
        else:
            st = robot.state(q, qd, self.frames, dynamics=False)
            frames, qd = st.frames, st.qd  # checked float arrays
        if self._joint_friction:  # explicit here (implicit: above)
            external = self._f_c * np.clip(qd / self.joint_friction_v_reg, -1.0, 1.0)  # f_c reg(q̇), explicit
        else:
            external = np.zeros(self._n)
        for c in self.contacts:
            fs = frames[c.frame]
            external += fs.J.T @ c.wrench(fs, t)
            if implicit and c.friction_linearisation(fs, t) is not None:  # a contact's friction in the solve
                return self._qdd_of_terms(q, qd, t, tau)
        return robot.forward_dynamics_at(q, qd, tau - external) if lean else robot.forward_dynamics(st, tau - external)

    def _qdd_at_origins(self, q: np.ndarray, qd: np.ndarray, t: float, tau: np.ndarray, implicit: bool) -> np.ndarray:
        """:meth:`_qdd` on a lean robot whose contacts read their frame's origin alone
        (:attr:`Contact.origin_only <forcecontrol.environments.base.Contact.origin_only>`):
        each frame's p, J and twist (:meth:`RobotModel.step_origins`), each contact's wrench
        and friction linearisation from one :meth:`Contact.evaluate`, the same numbers.

        Without joint friction the reactions are summed as they come, ``Σ J_iᵀ h_i`` from the
        first contact in (not from a vector of zeros: the same sums, but a zero's sign), and
        a step out of contact passes τ itself."""
        origins = self.robot.step_origins(q, qd, self.frames)
        if self._joint_friction:  # explicit here (implicit: in _qdd_of_terms)
            external = self._f_c * np.clip(qd / self.joint_friction_v_reg, -1.0, 1.0)  # f_c reg(q̇), explicit
            for c in self.contacts:
                p, J, v = origins[c.frame]
                h, lin = c.evaluate(p, v[:3], t, implicit)
                if lin is not None:  # a contact's friction in the solve
                    return self._qdd_of_terms(q, qd, t, tau)
                self._add_reaction(external, J, h)
            return self.robot.forward_dynamics_at(q, qd, tau - external)
        reaction = None  # Σ J_iᵀ h_i [N m] over the contacts in contact
        for c in self.contacts:
            p, J, v = origins[c.frame]
            h, lin = c.evaluate(p, v[:3], t, implicit)
            if lin is not None:  # a contact's friction in the solve
                return self._qdd_of_terms(q, qd, t, tau)
            if h is not None:
                r = J.T.dot(h)  # np.dot's BLAS product, as _add_reaction's
                reaction = r if reaction is None else reaction + r
        return self.robot.forward_dynamics_at(q, qd, tau if reaction is None else tau - reaction)

    def _qdd_of_terms(self, q: np.ndarray, qd: np.ndarray, t: float, tau: np.ndarray) -> np.ndarray:
        """q̈ [rad/s²] by :meth:`solve` on :meth:`terms` at (q, q̇, t) under τ (on a lean robot
        whose contacts read their frame's origin alone: :meth:`_terms_at_origins`, the same
        numbers), remembering whether a contact's friction was in the solve (:meth:`_qdd`)."""
        lean = self._origins_only and type(q) is np.ndarray is type(qd) and q.dtype == _F64 == qd.dtype
        terms = self._terms_at_origins(q, qd, t) if lean else self.terms(q, qd, t)
        self._friction_last_step = bool(terms.friction)
        return self.solve(terms, tau)[0]

    def _terms_at_origins(self, q: np.ndarray, qd: np.ndarray, t: float) -> "Terms":
        """:meth:`terms` at (q, q̇, t) (float vectors) for a physics step of a lean robot without
        constraints whose contacts read their frame's origin alone (``_origins_only``): the
        frames' p, J and twist of :meth:`RobotModel.step_origins` (not their rotation and
        J̇q̇, which neither the contacts nor the solve read), the state of q and q̇ alone (M
        and τ_bias computed on first read, as in :meth:`terms`' state); the same numbers."""
        origins = self.robot.step_origins(q, qd, self.frames)
        st = self.robot.state(q, qd, (), dynamics=False)  # no frame: nothing is computed now
        implicit = self._friction_in_solve()
        if self._joint_friction and not implicit:
            external = self._f_c * np.clip(st.qd / self.joint_friction_v_reg, -1.0, 1.0)  # f_c reg(q̇), explicit
        else:
            external = np.zeros(self._n)
        wrenches = np.zeros((len(self.contacts), 6))
        friction = []
        for i, c in enumerate(self.contacts):  # _contact_terms' loop, on the origins
            p, J, v = origins[c.frame]
            w, lin = c.evaluate(p, v[:3], t, implicit)
            if w is not None:
                wrenches[i] = w
            self._add_reaction(external, J, w)
            if lin is not None:
                friction.append((J[:3], lin))
        return Terms(st, wrenches, external, None, None, None, _NO_ROWS, tuple(friction))

    def step(self, integrator: str, q, qd, t: float, dt: float, tau, first: "Terms | None" = None):
        """Advance (q, q̇) by dt under a torque held constant over the step.

        ``first``: the torque-independent terms at (q, q̇, t), if already computed.

        Semi-implicit Euler without ``first`` on a lean robot that lists its frames' origins by
        id, whose contacts read their frame's origin alone, without joint friction and
        without a contact's friction in the last step's solve, float vectors q and q̇: the
        same step in one pass (:meth:`_euler_at_origins`, the same numbers); where its
        contacts are frictionless planes of the library's normal laws on a Pinocchio robot,
        numba installed, and τ too is a float vector of n entries, that step's arithmetic
        compiled (:meth:`plane_step`, :attr:`compiled_step`: the same operations, to
        round-off).
        """
        fast = self._plane_step
        if fast is None:
            fast = self.plane_step() or False
        if (fast and first is None and integrator == "semi-implicit-euler" and self.compiled_step
                and not self._joint_friction and type(q) is np.ndarray is type(qd) is type(tau)
                and q.dtype is _F64 is qd.dtype is tau.dtype and q.shape == qd.shape == tau.shape == fast.shape
                and fast.ready()):
            return fast.step(q, qd, t, dt, tau)
        if (first is None and integrator == "semi-implicit-euler" and self._origin_ids is not None
                and self._origins_only and not (self._joint_friction or self._friction_last_step)
                and type(q) is np.ndarray is type(qd) and q.dtype is _F64 is qd.dtype):
            return self._euler_at_origins(q, qd, t, dt, tau)
        k1 = self.solve(first, tau)[0] if first is not None else self._qdd(q, qd, t, tau)
        if integrator == "semi-implicit-euler":
            if self._one_joint and type(q) is np.ndarray is type(qd) and q.dtype == _F64 == qd.dtype:
                return self._euler_one_joint(q.item(), qd.item(), float(dt), k1.item())  # dt widened, as there
            qd_new = qd + dt * k1
            q_new = q + dt * qd_new
            if self.joint_stops:  # the hard stops: inline, one pass over Python floats (every physics step)
                for x, lo, hi in zip(q_new.tolist(), self._q_lo_list, self._q_hi_list):
                    if x < lo or x > hi:
                        return self._joint_stops(q_new, qd_new)
            return q_new, qd_new
        # classical Runge–Kutta 4 on x = (q, q̇)
        if self._one_joint and type(q) is np.ndarray is type(qd) and q.dtype == _F64 == qd.dtype and type(dt) is float:
            return self._rk4_one_joint(q.item(), qd.item(), t, dt, tau, k1.item())
        qd2 = qd + 0.5 * dt * k1
        k2 = self._qdd(q + 0.5 * dt * qd, qd2, t + 0.5 * dt, tau)
        qd3 = qd + 0.5 * dt * k2
        k3 = self._qdd(q + 0.5 * dt * qd2, qd3, t + 0.5 * dt, tau)
        qd4 = qd + dt * k3
        k4 = self._qdd(q + dt * qd3, qd4, t + dt, tau)
        q_new = q + dt / 6.0 * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4)
        qd_new = qd + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if self.joint_stops:
            for x, lo, hi in zip(q_new.tolist(), self._q_lo_list, self._q_hi_list):
                if x < lo or x > hi:
                    return self._joint_stops(q_new, qd_new)
        return q_new, qd_new

    def _euler_at_origins(self, q: np.ndarray, qd: np.ndarray, t: float, dt: float,
                          tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step`'s semi-implicit Euler at (q [rad], q̇ [rad/s], t [s]) over Δt [s] under
        τ [N m], in one pass, where :meth:`step` takes it (its docstring): the operations of
        :meth:`_qdd` → :meth:`_qdd_at_origins` (no joint friction) and of the Euler update
        with the hard stops, in the same order on the same arrays, hence the same numbers:

        1. each frame's origin p, Jacobian J and twist v = J q̇ (the robot's
           ``step_origins_by_id``: :meth:`RobotModel.step_origins`' calls, listed by id);
        2. each contact in turn, ``(h, linearisation) = Contact.evaluate(p, v[:3], t,
           implicit)``; a linearisation (the contact's friction taken implicitly) sends q̈ to
           :meth:`_qdd_of_terms`, as there; else the reactions ``Σ J_iᵀ h_i`` [N m] are
           summed from the first contact in contact on (``h.dot(J)``: ``J.T.dot(h)``'s
           BLAS product, the same gemv on the same memory, without the transposed view);
        3. q̈ = FD(q, q̇, τ − Σ J_iᵀ h_i) (τ itself out of contact), the articulated-body
           algorithm of :meth:`RobotModel.forward_dynamics_at`;
        4. ``q̇' = q̇ + Δt q̈``, ``q' = q + Δt q̇'``, then the hard stops as in :meth:`step`.

        Why it equals the general path: :meth:`_qdd` on such a step (no constraint, no joint
        friction, no friction in the last step's solve, a lean robot, float vectors, every
        contact at its origin) goes to :meth:`_qdd_at_origins`, whose branch without joint
        friction is steps 1–3 (its ``step_origins`` dict holds the arrays listed here); the
        Euler update and the stops are :meth:`step`'s lines."""
        robot = self.robot
        origins = robot.step_origins_by_id(q, qd, self._origin_ids)  # type: ignore[attr-defined]
        implicit = self._implicit_friction and self._dt > 0.0  # _friction_in_solve()
        reaction = None  # Σ J_iᵀ h_i [N m] over the contacts in contact
        for c, i in self._contact_origins:
            p, J, v = origins[i]
            h, lin = c.evaluate(p, v[:3], t, implicit)
            if lin is not None:  # a contact's friction in the solve
                qdd = self._qdd_of_terms(q, qd, t, tau)
                break
            if h is not None:
                r = h.dot(J)  # J.T.dot(h), the same BLAS product
                reaction = r if reaction is None else reaction + r
        else:
            qdd = robot.forward_dynamics_at(q, qd, tau if reaction is None else tau - reaction)
        qd_new = qd + dt * qdd
        q_new = q + dt * qd_new
        if self.joint_stops:  # the hard stops, as in step()
            for x, lo, hi in zip(q_new.tolist(), self._q_lo_list, self._q_hi_list):
                if x < lo or x > hi:
                    return self._joint_stops(q_new, qd_new)
        return q_new, qd_new

    def __getstate__(self) -> dict:
        """The plant's state for pickling and copying, without its compiled step (made again
        on first use: numba may be absent where it is unpickled, and a copy steps its own)."""
        state = self.__dict__.copy()
        state["_plane_step"] = None
        return state

    def plane_step(self) -> Any:
        """The compiled lean Euler step of this plant
        (:class:`~forcecontrol.sim._compiled_plane_step.CompiledPlaneStep`, made once), or
        None where numba is not installed or the step does not carry the plant (its
        ``why_not``; asked again, it looks again: a contact may have changed since)."""
        if not self._plane_step:
            from ..robots.compiled import AVAILABLE

            self._plane_step = False
            if AVAILABLE and self._origin_ids is not None:
                from ._compiled_plane_step import plane_step

                self._plane_step = plane_step(self) or False
        return self._plane_step or None

    def _rk4_one_joint(self, q: float, qd: float, t: float, dt: float, tau,
                       k1: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step`'s classical Runge–Kutta 4 on one joint (q [rad], q̇ [rad/s], t [s],
        Δt [s], τ [N m], k1 = q̈ at the start [rad/s²]), its combinations in Python floats:
        the same elementwise operations, in the same order, as on the (1,) arrays (Δt a
        Python float: a numpy scalar's own precision would round ``0.5 Δt`` otherwise), each
        stage's q̈ by :meth:`_qdd` on (1,) arrays; the hard stops as there."""
        h = 0.5 * dt
        qd2 = qd + h * k1
        k2 = self._qdd(np.array([q + h * qd]), np.array([qd2]), t + h, tau).item()
        qd3 = qd + h * k2
        k3 = self._qdd(np.array([q + h * qd2]), np.array([qd3]), t + h, tau).item()
        qd4 = qd + dt * k3
        k4 = self._qdd(np.array([q + dt * qd3]), np.array([qd4]), t + dt, tau).item()
        sixth = dt / 6.0
        q_new = q + sixth * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4)
        qd_new = qd + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if self.joint_stops and (q_new < self._q_lo_list[0] or q_new > self._q_hi_list[0]):  # a NaN passes, as there
            return self._joint_stops(np.array([q_new]), np.array([qd_new]))
        return np.array([q_new]), np.array([qd_new])

    def _euler_one_joint(self, q: float, qd: float, dt: float, qdd: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step`'s semi-implicit Euler on one joint, ``q̇' = q̇ + Δt q̈``, ``q' = q + Δt q̇'``
        (q [rad], q̇ [rad/s], Δt [s], q̈ [rad/s²]), in Python floats: the same elementwise
        operations as on the (1,) arrays, without four of them; the hard stops as there."""
        qd_new = qd + dt * qdd
        q_new = q + dt * qd_new
        if self.joint_stops and (q_new < self._q_lo_list[0] or q_new > self._q_hi_list[0]):  # a NaN passes, as there
            return self._joint_stops(np.array([q_new]), np.array([qd_new]))
        return np.array([q_new]), np.array([qd_new])

    def contact_frequency_bound(self, q: np.ndarray) -> tuple[float, float]:
        """(ω [rad/s], c/m [1/s]): the fastest contact mode and damping rate expected.

        Each contact's stiffness and damping bound acts on the robot's effective mass at the
        contact frame along its stiffest direction, the smallest eigenvalue of
        ``(J_v M⁻¹ J_vᵀ)⁻¹``; the bound is taken at ``q`` with a factor 2 of margin for
        configuration changes.
        """
        if not self.contacts:
            return 0.0, 0.0
        st = self.robot.state(q, np.zeros(self._n), self.frames)
        Minv = np.linalg.inv(st.M)
        omega, rate = 0.0, 0.0
        for c in self.contacts:
            J = st.frames[c.frame].J
            d_c = c.normal_damping_bound() if self._friction_in_solve() else c.damping_bound()
            for rows, k, d in ((slice(0, 3), c.stiffness_bound(), d_c),
                               (slice(3, 6), c.rotational_stiffness_bound(), 0.0)):
                if k == 0.0 and d == 0.0:
                    continue
                Jr = J[rows]
                mobility = float(np.max(np.linalg.eigvalsh(Jr @ Minv @ Jr.T)))  # 1 / smallest inertia
                omega = max(omega, float(np.sqrt(2.0 * k * mobility)))
                rate = max(rate, 2.0 * d * mobility)
        return omega, rate


    def joint_rate_bound(self, q: np.ndarray) -> float:
        """The fastest decay rate [1/s] of the joints' own velocity-dependent torques an
        explicit step must resolve: the largest eigenvalue of ``M⁻¹ D`` at ``q``, with D the
        joint damping plus, when the joint friction is applied and integrated explicitly
        (RK4), the band's slope ``f_c / v_reg``; a factor 2 of margin for configuration
        changes."""
        d = np.asarray(self.robot.joint_damping, dtype=float).copy()
        if self._joint_friction and not self._implicit_friction:
            d = d + self._f_c / self.joint_friction_v_reg
        if not np.any(d > 0.0):
            return 0.0
        M = self.robot.state(q, np.zeros(self._n), dynamics=False).M
        r = np.sqrt(d)
        # eigenvalues of M⁻¹ D are those of the symmetric D^½ M⁻¹ D^½
        return 2.0 * float(np.max(np.linalg.eigvalsh(r[:, None] * np.linalg.inv(M) * r[None, :])))


def _solve_one_joint(rhs: float, m: float, A: np.ndarray | None,
                     b: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(q̈, λ) of :meth:`Plant._solve` for one joint, M = [m] [kg m²], ``rhs`` [N m], and no
    constraint (A None) or one row A (1, 1), b (1,): the general path's operations in Python
    floats, which on 1×1 arrays cost a fraction of numpy's and LAPACK's calls. Each Cholesky
    solve of LAPACK is ``(y r) r``, r = 1/√(matrix) (:func:`~forcecontrol._linalg.spd_inverse_root`),
    each 1×1 product one multiply; the order of the operations is kept, so the numbers are
    the general path's (to round-off on another LAPACK), its errors the same."""
    r = spd_inverse_root(m, "plant M(q)")
    Minv_rhs = rhs * r * r  # (rhs r) r, left to right, as each solve below
    if A is None or b is None:
        return np.array([Minv_rhs]), _NO_ROWS
    a = A.item()
    Minv_AT = a * r * r
    s = spd_inverse_root(a * Minv_AT, "constraint matrix A M⁻¹ Aᵀ (constraint rows dependent or singular)")
    lam = (b.item() - a * Minv_rhs) * s * s
    return np.array([Minv_rhs + Minv_AT * lam]), np.array([lam])


def _constraint_rows(rc: RigidConstraint, fs: FrameState, t: float,
                     wb: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(D, A, b, Φ) of the rigid constraint ``rc`` at its frame's state ``fs`` and time t [s]:
    its rows ``A q̈ = b`` with Baumgarte's rate ω_b = ``wb`` [1/s] (the :class:`Plant`
    docstring), ``A = D J_v``, ``b = −D J̇q̇ − γ − 2 ω_b Φ̇ − ω_b² Φ``, ``Φ̇ = D ṗ + ∂Φ/∂t``."""
    D, phi, phi_t, gamma = rc.evaluate(fs.p, fs.v[:3], t)
    phid = D @ fs.v[:3] + phi_t
    A = D @ fs.J[:3]
    b = -D @ fs.Jdqd[:3] - gamma - 2.0 * wb * phid - wb * wb * phi
    return D, A, b, phi


def _plane_row_one_joint(rc: PlaneConstraint, fs: FrameState, t: float,
                         wb: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_constraint_rows` of a :class:`PlaneConstraint` (its one row D (1, 3), Φ, ∂Φ/∂t,
    γ: :meth:`PlaneConstraint.row_scalars`, in floats) on a robot of one joint, the same
    operations in Python floats: each product of D by a 3-vector x is the dot product
    ``0 + d₀x₀ + d₁x₁ + d₂x₂`` summed in this order (as numpy's matmul and BLAS sum it here,
    without fused multiply-adds; elsewhere the last bit may differ), the rest elementwise in
    the general path's order. A, b and Φ are fresh arrays (the Terms' own)."""
    p, v = fs.p, fs.v[:3]
    phi, phi_t, gamma = rc.row_scalars(p, v, t)
    D = rc.D(p, t)
    d0, d1, d2 = D[0].tolist()
    v0, v1, v2 = v.tolist()
    J0, J1, J2 = fs.J[:3, 0].tolist()
    c0, c1, c2 = fs.Jdqd[:3].tolist()
    # the leading 0 is the dot product's accumulator: it makes a sum of −0 products +0, as there
    phid = (0.0 + d0 * v0 + d1 * v1 + d2 * v2) + phi_t
    A = 0.0 + d0 * J0 + d1 * J1 + d2 * J2
    b = (0.0 + -d0 * c0 + -d1 * c1 + -d2 * c2) - gamma - 2.0 * wb * phid - wb * wb * phi  # −D J̇q̇ − γ − …
    return D, np.array([[A]]), np.array([b]), np.array([phi])


INTEGRATORS = ("semi-implicit-euler", "rk4")

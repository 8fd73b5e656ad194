"""The force loop in the plane (n, t) of a sliding contact, for every scheme whose law acts
on the frame's translation: the normal loop coupled with the tangential one through
friction, the robot's apparent mass and damping, and the law's own joint-space gains.

Frame. n is the unit contact normal (into the environment, the way the robot pushes), t a
unit tangent of the contact plane along the sliding velocity (v_t > 0), both in W; the rows
``P = [nᵀ; tᵀ]`` take W's translational coordinates to (n, t). f = [f_n; f_t] [N] is the
force the robot exerts on the environment along (n, t) (the sensor's sign: the environment
pushes back with −f).

The robot. With the frame's translational Jacobian J_p (3 × n) and the joint inertia M, the
robot's apparent mass in (n, t) at a configuration q is the 2 × 2

    Λ_nt = (P J_p M⁻¹ J_pᵀ Pᵀ)⁻¹      (:func:`apparent_mass_in_plane`),

whose off-diagonal term is the coupling: a force along t accelerates the tip along n; its
joint viscous damping F is ``D_nt = P J_p⁺ᵀ F J_p⁺ Pᵀ`` (:func:`robot_damping_in_plane`).
u = [u_n; u_t] [N] is the force the commanded torque exerts in (n, t) (τ = J_pᵀ Pᵀ u), and

    Λ_nt v̇ = u − f − D_nt v.                                                           (P2)

The laws, one structure. Every law of :mod:`forcecontrol.analysis.force_loops` (its
``_law_*``) is, along one axis e, linear in a few scalars that are matrices in the plane:
the apparent mass λ of its inverse dynamics, the robot damping b it compensates, and the
projection ``eᵀ J⁺ᵀ K J⁺ e`` of each joint-space gain K it reads (PD + gravity's K_D, the
admittance servo's K_Pj and K_Dj, the static compensations' K_D). Written u = Σ_p θ_p s_p +
rest, with s_p (the signal θ_p multiplies) and rest LTI in the axis's own [r, f_m, x, v] and
the law's state, the law in the plane is

    u = Σ_p Θ_p [s_p,n; s_p,t] + [rest_n; rest_t],                                    (U)

Θ_Λ = Λ_nt, Θ_D = D_nt and Θ_K = E J⁺ᵀ K J⁺ Eᵀ (E = [n; t] on the controller's task rows,
:func:`~forcecontrol.analysis.force_loops.joint_gain_between`). The s_p are read off the
builder (:func:`_axis_law`): built at λ = 1, 2, b = 0, 1 and each projection 0, 1 in turn
(force_loops' ``JOINT_GAIN_PROBE`` sets them), the differences are the s_p, and affinity is
checked at a further point. Examples, with an exact model:

- ImpedanceControl (Siciliano & Villani 2000, eqs 41, 42): ``u = Λ a + D v + f_m``,
  ``a_i = K_M,i⁻¹ (K_P,i (x_d,i − x_i) − K_D,i v_i − f_m,i)``, so v̇ = a + Λ⁻¹ (f_m − f);
  InnerLoopImpedance (eqs 49, 50), ForceRegulation and ParallelForcePosition with dynamic
  compensation (eqs 64, 68; 73–76), DecoupledParallelControl (Chiaverini & Sciavicco 1988,
  eq. 13, M_d Λ̂⁻¹ f_m its compensation) alike;
- ImpedanceWithoutForce (eqs 37–40): ``u = Λ a + D v``, v̇ = a − Λ⁻¹ f (eq. 38 with the
  coupled apparent mass of eq. 40);
- PDGravity / ComplianceControl (eqs 24–35): ``u = K_P (x_d − x) − K_Dx v``, the robot's
  Λ_nt and D_nt left in the loop, the joint damping seen as K_Dx = E J⁺ᵀ K_D J⁺ Eᵀ (its
  off-diagonal couples the axes even without friction);
- AdmittanceControl: the compliant frame of eq. 49 per axis, the closed-loop inverse
  kinematics, and the joint servo ``u = K_Px (x_r − x) + K_Dx (q̇_r − v)`` (position) or
  ``K_Dx (q̇_r − v)`` (velocity), both matrices in the plane;
- ForceRegulation / ParallelForcePosition with static compensation (eqs 60, 64, 71, 72):
  ``u = K_Pp (p_c − x) + f_d − K_Dx v`` per axis but for K_Dx;
- HybridControl (Raibert & Craig 1981, as coded after Chiaverini & Sciavicco): on a
  force-controlled axis its force-subspace law, on a position-controlled tangent its
  position-subspace law ``u_c = K_p (x_d − x) − K_v v`` (force_loops'
  ``_law_hybrid_position``), both exerted as Λ M_d⁻¹ u_c + D v; its compensation
  ``(I − S_W) M_d Λ̂⁻¹ f_m`` inside u_c is, in the plane, the force ``Λ_nt F Λ_nt⁻¹ f_m``
  (F = diag(1 on a force axis, 0 on a position axis)), which the scalar law (λ λ⁻¹ f_m = f_m)
  cannot show: it is put in (U) as such (:func:`_compensation`; = f_m when both axes are
  force-controlled).

Refused with a ConfigError naming the scheme and why: ExplicitForceControl (it exerts u n
along its normal alone: nothing drives or holds the tangent, no steady slide to linearise
about), DisturbanceFeedbackForceControl (a one-joint link: no plane), and the active
observer / state-feedback loops (a loop on one contact coordinate, with no law along t).

The contact. Along n a spring and damper, f_n = k δ + c δ̇. Along t the regularised Coulomb
law of :class:`~forcecontrol.environments.friction.Coulomb`: the robot exerts
``f_t = μ f_n v_t/|v_t|`` for |v_t| ≥ v_reg and the chord ``μ f_n v_t/v_reg`` below (the
force on the robot, −f_t, opposes the slip). Linearised about steady sliding at v_t = V,
f_n = F (:func:`sliding_linearisation`):

    δf_t = κ δf_n + g δv_t,
    κ = ∂f_t/∂f_n = μ,          g = ∂f_t/∂v_t = 0       (sliding, V ≥ v_reg),
    κ = μ V/v_reg,              g = μ F/v_reg           (in the band, V < v_reg).

Sensor, period, actuators: as :mod:`forcecontrol.analysis.force_loops` models them, on each
axis: the force sensor's first-order low-pass and its delay of d control periods on f_n
and f_t; the plant discretised with a zero-order hold at the control period; the actuators'
first-order lag and transport delay on u (both components).

Closed forms. (C) Where the law carries the apparent mass and its normal part reads the
normal only — u = Λ a + D v + c f_m with a_n a function of the normal quantities (the
inverse-dynamics laws, c = 1; ImpedanceWithoutForce, c = 0; HybridControl with a position
tangent, whose normal row is v̇_n = u_c,n/M_d + [Λ⁻¹]_n· (f_m − f)) — sliding at g = 0 the
normal loop is the scalar loop of force_loops with the normal apparent mass replaced by

    1/Λ_eff = [Λ_nt⁻¹]_nn + κ [Λ_nt⁻¹]_nt,                                             (C)

since f_t − c f_m,t = κ (f_n − c f_m,n) (the same sensor on both axes) and the tangential
position and velocity do not reach f_n. The normal-only model takes 1/Λ_n = [Λ_nt⁻¹]_nn:
the relative error of its residual gain is κ [Λ_nt⁻¹]_nt/[Λ_nt⁻¹]_nn. For the laws that
leave the robot in the loop (compliance, admittance, static compensations) there is no
scalar equivalent: the tangential position loop feeds back through Λ_nt⁻¹'s and K_x's
off-diagonals. Their closed form is the 2 × 2 matrix one, in continuous time and with
f = F(s) x, ``F(s) = [[k + c s, 0], [κ (k + c s), g s]]``:

    compliance:   (Λ s² + (K_Dx + D) s + K_P + F(s)) x = K_P x_d,
    admittance:   (Λ s² + D s + Σ + (I + Σ Φ S(s)) F(s)) x = Σ Φ K_p x_d
                  (Σ = K_Px + s K_Dx, the inverse kinematics giving x_r = p_c; Φ the
                  compliant frame 1/(M_p s² + D_p s + K_p); S(s) the sensor),
    static force regulation:  (Λ s² + (K_Dx + D) s + K_Pp + Π F(s)) x = Π f_d,
                  Π = 1 + K_Fp + K_Ip/s,

and, with an ideal sensor, the position-tangent hybrid is decoupled along n:
v̇ = M_d⁻¹ u_c − S Λ⁻¹ f, so f_n/f_d,n is the scalar force-subspace loop whatever Λ.
None of these is used to build the model (the loop is assembled from (P2), (U) and the
contact); they are its checks.

The break. The open loop is broken at the measured normal force f_m,n where the law reads
it (every use at once: a_n, any compensation), with the tangential loop closed inside and
the references held: ``L = −(the return of f_m,n)``; for a law that reads no force
(compliance, impedance without force) at the normal command u_n. ``control.feedback(L, 1)``
has the closed loop's characteristic polynomial and :func:`loop_margins` applies.

A law that integrates the tangential force error (ForceRegulation, ParallelForcePosition,
DecoupledParallelControl, HybridControl with a force tangent) meets no tangential
stiffness on friction at g = 0: that integrator is a closed-loop pole at z = 1 (s = 0) of
``plane`` (the sliding speed is neutral: a perturbation of f_n changes it for good), and
``normal.margins().stable`` may count it as unstable although f_n's own loop is stable.
With the static compensations the neutral speed reaches f_n through K_Dx's and D_nt's
off-diagonals.

Not modelled: the configuration's drift while sliding (Λ_nt, D_nt and K_x are taken at one
q) and, with it, the first-order terms of a law whose matrix parameters multiply a non-zero
steady signal: ImpedanceWithoutForce's Λ(q) a₀ with a₀ = Λ⁻¹ f₀ (the preload), which costs
its slide check 5 % at 10 N and 0.6 % at 2 N, and the static compensations' K_Dx(q) v₀,
D(q) v₀ whose δq grows with the neutral speed; rotation, the rows out of the plane (n, t),
stick (the linearisation holds while v_t stays on one branch of the law), the unilateral
contact, model errors, noise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import control as ct
import numpy as np

from .._validation import positive
from ..errors import ConfigError
from .force_loops import (
    JOINT_GAIN_PROBE,
    PADE_ORDER,
    ContactAxis,
    ForceLoopModel,
    LoopTiming,
    _builders,
    _columns,
    _delay_line,
    _describe,
    _law_hybrid_position,
    _named,
    _sensor,
    _six,
    joint_gain_between,
)


def apparent_mass_in_plane(robot, q, normal, tangent, frame: str) -> np.ndarray:
    """Λ_nt = (P J_p M⁻¹ J_pᵀ Pᵀ)⁻¹ [kg] (2 × 2), P = [nᵀ; tᵀ]: the mass the robot presents
    to forces along the unit normal n and tangent t (each (3,) in W, orthogonal) at frame
    ``frame``'s origin at the configuration q [rad]. Its [0, 0] entry is not the normal
    apparent mass of :func:`~forcecontrol.analysis.force_loops.apparent_mass_along`
    (1/[Λ_nt⁻¹]_nn) unless the off-diagonal term vanishes. Raises ConfigError when the robot
    cannot move in the plane (n, t) there."""
    n, t = _plane(normal, tangent)
    q = np.asarray(q, dtype=float)
    st = robot.state(q, np.zeros(robot.nq), (frame,))
    Jp = st.frames[frame].J[:3]
    PJ = np.vstack([n, t]) @ Jp
    inv = PJ @ np.linalg.solve(st.M, PJ.T)
    if np.linalg.cond(inv) > 1e12:
        raise ConfigError(f"tangent: the robot cannot move frame {frame!r} in the plane of n = {n.tolist()} and "
                          f"t = {t.tolist()} at q = {q.tolist()} (P J_p M⁻¹ J_pᵀ Pᵀ singular)")
    return np.linalg.inv(inv)


def robot_damping_in_plane(robot, q, normal, tangent, frame: str) -> np.ndarray:
    """D_nt = P J_p⁺ᵀ F J_p⁺ Pᵀ [N s/m] (2 × 2), P = [nᵀ; tᵀ]: the robot's joint viscous damping
    F (``robot.joint_damping``) seen in (n, t) at frame ``frame``'s origin at q [rad], on the
    frame's translational Jacobian J_p (the plane's generalisation of
    :func:`~forcecontrol.analysis.force_loops.robot_damping_along`; exact when J_p restricted
    to the plane is square, as on a planar 2-link arm)."""
    n, t = _plane(normal, tangent)
    q = np.asarray(q, dtype=float)
    Jp = robot.state(q, np.zeros(robot.nq), (frame,)).frames[frame].J[:3]
    Pinv = np.linalg.pinv(Jp)
    P = np.vstack([n, t])
    return P @ Pinv.T @ np.diag(np.asarray(robot.joint_damping, dtype=float)) @ Pinv @ P.T


def _plane(normal, tangent) -> tuple[np.ndarray, np.ndarray]:
    n6, t6 = _six(normal, "normal"), _six(tangent, "tangent")
    if np.linalg.norm(n6[3:]) > 1e-12 or np.linalg.norm(t6[3:]) > 1e-12:
        raise ConfigError("normal, tangent: expected force directions (3,) (no moment part)")
    n, t = n6[:3], t6[:3]
    if abs(float(n @ t)) > 1e-9:
        raise ConfigError(f"tangent: expected a direction orthogonal to the normal {n.tolist()}, got {t.tolist()} "
                          f"(nᵀt = {float(n @ t):.3g})")
    return n, t


def sliding_linearisation(friction, normal_force: float, sliding_speed: float) -> tuple[float, float]:
    """(κ, g): the regularised Coulomb law's ``δf_t = κ δf_n + g δv_t`` about steady sliding at
    speed V = ``sliding_speed`` > 0 [m/s] along t and normal force F = ``normal_force`` ≥ 0 [N]
    (module docstring): κ = μ, g = 0 for V ≥ v_reg; κ = μ V/v_reg, g = μ F/v_reg [N s/m]
    below. ``friction``: a :class:`~forcecontrol.environments.friction.Coulomb`."""
    from ..environments.friction import Coulomb

    if not isinstance(friction, Coulomb):
        raise ConfigError(f"friction: expected a Coulomb law, got {type(friction).__name__}")
    positive(normal_force, "normal_force", allow_zero=True)
    positive(sliding_speed, "sliding_speed")
    if sliding_speed >= friction.v_reg:
        return float(friction.mu), 0.0
    return float(friction.mu * sliding_speed / friction.v_reg), float(friction.mu * normal_force / friction.v_reg)


@dataclass(frozen=True)
class SlidingContact:
    """The contact in (n, t), linearised about steady sliding along t.

    apparent_mass_kg: Λ_nt (2 × 2) [kg] of the robot in (n, t) at its configuration
        (:func:`apparent_mass_in_plane`), symmetric positive definite.
    stiffness_N_per_m, damping_N_s_per_m: the normal law f_n = k δ + c δ̇.
    friction_gain: κ = ∂f_t/∂f_n [1] (μ while sliding; :func:`sliding_linearisation`).
    friction_slope_N_s_per_m: g = ∂f_t/∂v_t [N s/m] (0 while sliding on Coulomb friction).
    robot_damping_N_s_per_m: D_nt (2 × 2) [N s/m], the robot's joint viscous damping seen in
        (n, t) (:func:`robot_damping_in_plane`), symmetric positive semi-definite; None: zero.
    """

    apparent_mass_kg: np.ndarray
    stiffness_N_per_m: float
    damping_N_s_per_m: float = 0.0
    friction_gain: float = 0.0
    friction_slope_N_s_per_m: float = 0.0
    robot_damping_N_s_per_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        lam = np.asarray(self.apparent_mass_kg, dtype=float)
        if lam.shape != (2, 2) or not np.all(np.isfinite(lam)) or abs(lam[0, 1] - lam[1, 0]) > 1e-9 * np.max(np.abs(lam)):
            raise ConfigError(f"apparent_mass_kg: expected a symmetric (2, 2) matrix, got "
                              f"{np.asarray(self.apparent_mass_kg).tolist()}")
        if np.min(np.linalg.eigvalsh(lam)) <= 0.0:
            raise ConfigError(f"apparent_mass_kg: expected a positive definite matrix, got {lam.tolist()}")
        object.__setattr__(self, "apparent_mass_kg", lam)
        D = np.zeros((2, 2)) if self.robot_damping_N_s_per_m is None else np.asarray(self.robot_damping_N_s_per_m,
                                                                                     dtype=float)
        if (D.shape != (2, 2) or not np.all(np.isfinite(D)) or abs(D[0, 1] - D[1, 0]) > 1e-9 * max(1.0, np.max(np.abs(D)))
                or np.min(np.linalg.eigvalsh(D)) < -1e-12 * max(1.0, np.max(np.abs(D)))):
            raise ConfigError(f"robot_damping_N_s_per_m: expected a symmetric positive semi-definite (2, 2) matrix, "
                              f"got {np.asarray(self.robot_damping_N_s_per_m).tolist()}")
        object.__setattr__(self, "robot_damping_N_s_per_m", D)
        positive(self.stiffness_N_per_m, "stiffness_N_per_m")
        positive(self.damping_N_s_per_m, "damping_N_s_per_m", allow_zero=True)
        positive(self.friction_gain, "friction_gain", allow_zero=True)
        positive(self.friction_slope_N_s_per_m, "friction_slope_N_s_per_m", allow_zero=True)

    @property
    def robot_damping(self) -> np.ndarray:
        """D_nt (2 × 2) [N s/m], zero if none was given."""
        return cast(np.ndarray, self.robot_damping_N_s_per_m)

    def effective_normal_mass(self) -> float:
        """Λ_eff of eq. (C) [kg]: 1/([Λ_nt⁻¹]_nn + κ [Λ_nt⁻¹]_nt); exact for the normal loop at
        g = 0. Raises ConfigError if the bracket is not positive (the coupling reverses the
        residual's sign: no scalar equivalent)."""
        inv = np.linalg.inv(self.apparent_mass_kg)
        w = float(inv[0, 0] + self.friction_gain * inv[0, 1])
        if not w > 0.0:
            raise ConfigError(f"friction_gain: [Λ⁻¹]_nn + κ [Λ⁻¹]_nt = {w:.4g} 1/kg is not positive; no effective mass")
        return 1.0 / w


@dataclass(frozen=True)
class CoupledLoopModel:
    """The coupled loop: ``normal`` the loop along n (open loop broken at f_m,n, closed loop
    f_n/r_n), ``plane`` the closed loop in (n, t), inputs [r_n, r_t] (x_d [m] or f_d [N], as
    the scheme's scalar loop), outputs [f_n, f_t] [N] and [x_n, x_t] [m] (deviations from the
    sliding state)."""

    normal: ForceLoopModel
    plane: ct.StateSpace


def _plant_plane(contact: SlidingContact, timing: LoopTiming) -> ct.StateSpace:
    """(P2) with the linearised contact and the robot's damping, ``Λ_nt v̇ = u − f − D_nt v``: states [x_n, x_t, v_n, v_t] (+ the lag's u_a),
    inputs u = [u_n, u_t] [N], outputs [f_n, f_t, x_n, x_t, v_n, v_t]; ZOH-discretised, with
    the actuators' delay on both inputs."""
    W = np.linalg.inv(contact.apparent_mass_kg)
    k, c = contact.stiffness_N_per_m, contact.damping_N_s_per_m
    kappa, g = contact.friction_gain, contact.friction_slope_N_s_per_m
    F = np.array([[k, 0.0, c, 0.0], [kappa * k, 0.0, kappa * c, g]])  # f = F [x; v]
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, :] = -W @ F
    A[2:4, 2:4] -= W @ contact.robot_damping
    B = np.vstack([np.zeros((2, 2)), W])
    C = np.vstack([F, np.eye(4)])
    T = timing.actuator_time_constant_s
    if T > 0.0:
        A = np.block([[A, B], [np.zeros((2, 4)), -np.eye(2) / T]])
        B = np.vstack([np.zeros((4, 2)), np.eye(2) / T])
        C = np.hstack([C, np.zeros((6, 2))])
    P = ct.ss(A, B, C, np.zeros((6, 2)))
    dt = timing.period_s
    if dt is not None:
        P = ct.c2d(P, dt, "zoh")
        d = timing.delay_samples("actuator_delay_s")
        if d:
            P = ct.series(ct.append(_delay_line(d, dt), _delay_line(d, dt)), P)
    elif timing.actuator_delay_s > 0.0:
        pade = ct.ss(ct.tf(*ct.pade(timing.actuator_delay_s, PADE_ORDER)))
        P = ct.series(ct.append(pade, pade), P)
    return P


def _rows_of(P: ct.StateSpace, keep: list[int]) -> ct.StateSpace:
    return ct.ss(P.A, P.B, P.C[keep], P.D[keep], P.dt)


def _static(D: np.ndarray, dt: float | None) -> ct.StateSpace:
    rows, cols = D.shape
    return ct.ss(np.zeros((0, 0)), np.zeros((0, cols)), np.zeros((rows, 0)), D, dt if dt else 0)


def _covered() -> dict[type, Callable]:
    """The schemes modelled in (n, t), with force_loops' law builder (every scheme force_loops
    dispatches on, less :func:`_refused`'s)."""
    refused = _refused()
    return {cls: fn for cls, fn in _builders().items() if cls not in refused}


def _refused() -> dict[type, str]:
    """The schemes force_loops models along a normal that have no (n, t) loop here, and why."""
    from ..control import DisturbanceFeedbackForceControl, ExplicitForceControl

    return {
        ExplicitForceControl: "its law exerts u n along its normal alone (τ = Jᵀ [u n; 0] + g): nothing drives or "
                              "holds the tangent, so there is no steady slide to linearise about",
        DisturbanceFeedbackForceControl: "it controls a one-joint link (Ohkami et al. 1996, §4), which has no "
                                         "motion in a plane (n, t)",
    }


def coupled_schemes() -> list[str]:
    """The class names :func:`coupled_force_loop_model` models."""
    return [cls.__name__ for cls in _covered()]


#: the parameters of an axis's law that are matrices in (n, t): the apparent mass Λ (the law's
#: inverse dynamics) and the robot's damping D (its compensation); the joint-space gains are
#: named by their field ("K_D", "K_Pj", "K_Dj")
MASS, DAMPING = "Λ", "D"


@dataclass(frozen=True)
class _AxisLaw:
    """One axis's law split by the matrix parameters it is linear in: outputs
    ``[s_p for p in parameters] + [rest]`` over inputs [r, f_m, x, v] along the axis, so that
    the scalar law is ``u = Σ_p θ_p s_p + rest`` (θ_Λ = λ, θ_D = b, a joint gain's projection)."""

    system: ct.StateSpace
    parameters: tuple[str, ...]
    gains: dict[str, np.ndarray]  # a joint gain's field → its (n_q, n_q) matrix
    input: str
    reads_force: bool
    description: str


def _axis_law(builder, controller, e6: np.ndarray, field: str, contact: SlidingContact, dt: float | None,
              q) -> _AxisLaw:
    """The law along e read off force_loops' builder (module docstring): built with λ, b and
    each joint gain's projection set one at a time, the differences are the signals they
    multiply; affinity in them is checked at a further point (a law of another form is
    refused)."""
    fields: dict[str, np.ndarray] = {}

    def build(lam: float, b: float, values: dict[str, float]):
        def probe(name: str, K: np.ndarray) -> float:
            fields.setdefault(name, K)
            return values.get(name, 0.0)

        token = JOINT_GAIN_PROBE.set(probe)
        try:
            return builder(controller, e6, ContactAxis(lam, contact.stiffness_N_per_m, contact.damping_N_s_per_m, b),
                           dt, q)
        except ConfigError as err:
            text = str(err)
            raise ConfigError(field + text[len("direction"):] if text.startswith("direction") else text) from None
        finally:
            JOINT_GAIN_PROBE.reset(token)

    base = build(1.0, 0.0, {})
    names = [MASS, DAMPING, *fields]
    one = {MASS: build(2.0, 0.0, {}), DAMPING: build(1.0, 1.0, {})}
    one.update({name: build(1.0, 0.0, {name: 1.0}) for name in fields})
    point = {MASS: 2.5, DAMPING: 1.5, **{name: 0.7 + 0.1 * i for i, name in enumerate(fields)}}
    check = build(point[MASS], point[DAMPING], {name: point[name] for name in fields})
    B0 = base.system
    C = {p: one[p].system.C - B0.C for p in names}
    D = {p: one[p].system.D - B0.D for p in names}
    rest_C, rest_D = B0.C - C[MASS], B0.D - D[MASS]
    pred_C = rest_C + sum(point[p] * C[p] for p in names)
    pred_D = rest_D + sum(point[p] * D[p] for p in names)
    scale = max(1.0, float(np.max(np.abs(check.system.D))), float(np.max(np.abs(check.system.C), initial=0.0)))
    # the state equations must not depend on the parameters at all (force_loops' builders form
    # them from the gains alone, by the same operations, so equal means bit for bit)
    same = all(np.array_equal(law.system.A, B0.A) and np.array_equal(law.system.B, B0.B)
               for law in (*one.values(), check))
    if (not same or np.max(np.abs(check.system.C - pred_C), initial=0.0) > 1e-9 * scale
            or np.max(np.abs(check.system.D - pred_D)) > 1e-9 * scale):
        raise ConfigError(f"controller: {type(controller).__name__} as configured ({base.description}) is not affine "
                          f"in its apparent mass, robot damping and joint gains; no (n, t) model")
    used = [p for p in names if np.max(np.abs(C[p]), initial=0.0) > 0.0 or np.max(np.abs(D[p])) > 0.0]
    system = ct.ss(B0.A, B0.B, np.vstack([*(C[p] for p in used), rest_C]), np.vstack([*(D[p] for p in used), rest_D]),
                   B0.dt)
    return _AxisLaw(system, tuple(used), {p: fields[p] for p in used if p in fields}, base.input, base.reads_force,
                    base.description)


def _builder_along(builder, controller, e6: np.ndarray):
    """force_loops' builder for ``controller`` along the tangent e: HybridControl's
    force-subspace law on a force-controlled axis, its position-subspace law on a
    position-controlled one (the normal must be force-controlled: force_loops' law says so)."""
    from ..control import HybridControl

    if isinstance(controller, HybridControl):
        rows = list(controller.rows)
        u = e6[rows]
        if abs(np.linalg.norm(u) - 1.0) < 1e-9 and np.linalg.norm(controller.S_after @ u - u) < 1e-9:
            return _law_hybrid_position
    return builder


def _compensation(controller, laws: list[_AxisLaw], lam: np.ndarray) -> np.ndarray | None:
    """HybridControl's compensation ``(I − S_W) M_d Λ̂⁻¹ f_m`` inside u (its eq. 9 then exerts
    ``Λ M_d⁻¹ u``): in (n, t) the force ``Λ_nt F Λ_nt⁻¹ f_m``, F = diag(1 on a force axis, 0 on
    a position axis), which the scalar law (where it is λ λ⁻¹ f_m = f_m) cannot show. Returns
    that 2 × 2 (the f_m term then taken out of each axis's rest), or None for the other laws,
    whose f_m terms act along their own axis."""
    from ..control import HybridControl

    if not isinstance(controller, HybridControl):
        return None
    F = np.diag([1.0 if law.reads_force else 0.0 for law in laws])
    return lam @ F @ np.linalg.inv(lam)


def _plane_gain(name: str, controller, gains: dict[str, np.ndarray], contact: SlidingContact,
                e6: list[np.ndarray], q) -> np.ndarray:
    """Θ_p (2 × 2) in (n, t): Λ_nt, D_nt, or a joint gain's ``E K_x Eᵀ``."""
    if name == MASS:
        return contact.apparent_mass_kg
    if name == DAMPING:
        return contact.robot_damping
    return joint_gain_between(controller, gains[name], np.vstack(e6), q)


def coupled_force_loop_model(controller, contact: SlidingContact, timing: LoopTiming | None = None, *, normal,
                             tangent, q=None) -> CoupledLoopModel:
    """The force loop of ``controller`` in the plane (n, t) of a sliding contact (module
    docstring: (P2), the law along each axis in the structure (U), the contact's
    linearisation, the sensor on both axes, the break point).

    controller: one of :func:`coupled_schemes`; its Cartesian gains must act along n and t
        alone (a joint-space gain is taken with its coupling, ``E K_x Eᵀ``). The law along
        each axis is force_loops' (its ``_law_*``), so its reference r is x_d or f_d as there
        (HybridControl: f_d on a force axis, x_d on a position one).
    contact: Λ_nt, the robot's damping D_nt and the linearised contact (:class:`SlidingContact`).
    normal, tangent: (3,) unit vectors in W, orthogonal: the contact normal (into the
        environment) and the sliding direction; both within the controller's task rows.
    timing: the control period (None: continuous), the force sensor's delay and filter (on
        f_n and f_t alike), the actuators' lag and delay; default ``LoopTiming()``.
    q: (n,) the configuration [rad] at which a joint-space gain is seen in (n, t) (the one
        Λ_nt is taken at); default the controller model's home.

    Returns the normal loop as a :class:`ForceLoopModel` (input r_n; ``margins()`` applies;
    broken at f_m,n, or at u_n for a law that reads no force) and the closed loop in (n, t),
    inputs [r_n, r_t]. Raises ConfigError naming the class for a scheme not covered (and
    why, or listing the covered ones)."""
    refused = _refused()
    why = next((text for cls, text in refused.items() if isinstance(controller, cls)), None)
    if why is not None:
        raise ConfigError(f"controller: no coupled (n, t) force-loop model for {type(controller).__name__}: {why}")
    from ..control.observers import _KalmanForceLoop

    if isinstance(controller, _KalmanForceLoop):
        raise ConfigError(f"controller: no coupled (n, t) force-loop model for {type(controller).__name__}: it is a "
                          f"loop on one contact coordinate (Park & Khatib 2005, eqs 17-31) and carries no law along "
                          f"the tangent (MultiContactForceControl's frame task, which force_loops does not read)")
    covered = _covered()
    builder = covered.get(type(controller))
    if builder is None:
        builder = next((fn for cls, fn in covered.items() if isinstance(controller, cls)), None)
    if builder is None:
        raise ConfigError(f"controller: no coupled (n, t) force-loop model for {type(controller).__name__}; "
                          f"covered: {', '.join(coupled_schemes())}")
    if not isinstance(contact, SlidingContact):
        raise ConfigError(f"contact: expected a SlidingContact, got {type(contact).__name__}")
    if timing is None:
        timing = LoopTiming()
    if not isinstance(timing, LoopTiming):
        raise ConfigError(f"timing: expected a LoopTiming, got {type(timing).__name__}")
    n, t = _plane(normal, tangent)
    dt = timing.period_s
    lam = contact.apparent_mass_kg
    e6 = [np.concatenate([e, np.zeros(3)]) for e in (n, t)]
    axes = ("n", "t")
    laws = [_axis_law(builder, controller, e6[0], "normal", contact, dt, q),
            _axis_law(_builder_along(builder, controller, e6[1]), controller, e6[1], "tangent", contact, dt, q)]
    compensation = _compensation(controller, laws, lam)
    reads_force = any(law.reads_force for law in laws)
    if not laws[0].reads_force and reads_force:
        raise ConfigError("normal: the law reads no force along the normal while it does along the tangent; "
                          "expected a force-controlled normal")
    params = list(dict.fromkeys(p for law in laws for p in law.parameters))
    gains = {k: v for law in laws for k, v in law.gains.items()}
    blocks = []
    for law, a in zip(laws, axes):
        outs = [f"{p}_{a}" for p in law.parameters] + [f"rest_{a}"]
        sys = law.system
        if compensation is not None and law.reads_force:  # the compensation f_m taken out of rest
            D = sys.D.copy()
            D[-1, 1] -= 1.0
            sys = ct.ss(sys.A, sys.B, sys.C, D, sys.dt)
        if not reads_force:  # no f_m read on either axis: the sensor is out of the loop
            blocks.append(_named(_columns(sys, [0, 2, 3]), [f"r_{a}", f"x_{a}", f"v_{a}"], outs, f"law_{a}"))
        else:
            blocks.append(_named(sys, [f"r_{a}", f"fm_{a}", f"x_{a}", f"v_{a}"], outs, f"law_{a}"))
    # (U): u = Σ_p Θ_p [s_p,n; s_p,t] + [rest_n; rest_t] (+ HybridControl's compensation)
    mix_in, mix_cols = [], []
    for p in params:
        theta = _plane_gain(p, controller, gains, contact, e6, q)
        for j, (law, a) in enumerate(zip(laws, axes)):
            if p in law.parameters:
                mix_in.append(f"{p}_{a}")
                mix_cols.append(theta[:, j])
    for j, a in enumerate(axes):
        mix_in.append(f"rest_{a}")
        mix_cols.append(np.eye(2)[:, j])
    if compensation is not None:
        for j, a in enumerate(axes):
            mix_in.append(f"fm_{a}")
            mix_cols.append(compensation[:, j])
    mix = _named(_static(np.column_stack(mix_cols), dt), mix_in, ["u_n", "u_t"], "mix")
    plant = _named(_plant_plane(contact, timing), ["u_n", "u_t"], ["f_n", "f_t", "x_n", "x_t", "v_n", "v_t"], "plant")
    sensors = ([_named(_sensor(timing), [f"f_{a}"], [f"fm_{a}"], f"sensor_{a}") for a in axes] if reads_force
               else [])
    systems = [plant, *sensors, *blocks, mix]
    plane = ct.interconnect(systems, inplist=["r_n", "r_t"], outlist=["f_n", "f_t", "x_n", "x_t"])
    symbols = [law.input.split()[0] for law in laws]
    plane = ct.ss(plane.A, plane.B, plane.C, plane.D, plane.dt, inputs=[f"{symbols[0]},n", f"{symbols[1]},t"],
                  outputs=["f_n", "f_t", "x_n", "x_t"], name="plane")
    # open loop, the references held at zero: broken at f_m,n where the law reads it (a_n and
    # any compensation), or at the command u_n for a law that reads no force
    if reads_force:
        def rename(sig: str) -> str:
            return "fm_n_in" if sig == "fm_n" else sig

        open_blocks = [_named(_columns(b, [1, 2, 3]), [rename(x) for x in b.input_labels[1:]], b.output_labels,
                              b.name) for b in blocks]
        open_mix = _named(mix, [rename(x) for x in mix.input_labels], mix.output_labels, "mix")
        L = ct.interconnect([plant, *sensors, *open_blocks, open_mix], inplist=["fm_n_in"], outlist=["fm_n"])
    else:
        open_blocks = [_named(_columns(b, [1, 2]), b.input_labels[1:], b.output_labels, b.name) for b in blocks]
        open_mix = _named(mix, mix.input_labels, ["u_n_out", "u_t"], "mix")
        open_plant = _named(_rows_of(plant, [2, 3, 4, 5]), ["u_n_in", "u_t"], plant.output_labels[2:], "plant")
        L = ct.interconnect([open_plant, *open_blocks, open_mix], inplist=["u_n_in"], outlist=["u_n_out"])
    L = -ct.ss(L.A, L.B, L.C, L.D, L.dt)
    T = ct.ss(plane.A, plane.B[:, :1], plane.C[:1], plane.D[:1, :1], plane.dt)
    descriptions = [laws[0].description, laws[1].description.removesuffix("along n") + "along t"]
    D_nt = contact.robot_damping
    law_text = (f"{descriptions[0]}; {descriptions[1]}; in (n, t) of a sliding contact, "
                f"Λ_nt = {np.round(lam, 4).tolist()} kg, D_nt = {np.round(D_nt, 4).tolist()} N s/m, friction "
                f"κ = {contact.friction_gain:g}, g = {contact.friction_slope_N_s_per_m:g} N s/m; tangential loop "
                f"closed")
    W = np.linalg.inv(lam)
    axis = ContactAxis(float(1.0 / W[0, 0]), contact.stiffness_N_per_m, contact.damping_N_s_per_m,
                       float(D_nt[0, 0]))
    description = _describe(law_text, reads_force, axis, timing).replace("broken at the measured force f_m",
                                                                        "broken at the measured normal force f_m,n")
    description = description.replace("broken at the command u (no force is read)",
                                      "broken at the normal command u_n (no force is read)")
    return CoupledLoopModel(ForceLoopModel(L, T, laws[0].input, description), plane)


def coupled_impedance_model(controller, contact: SlidingContact, timing: LoopTiming | None = None, *, normal,
                            tangent) -> CoupledLoopModel:
    """:func:`coupled_force_loop_model` for an :class:`~forcecontrol.control.ImpedanceControl`
    (Siciliano & Villani 2000, eqs 41, 42; input x_d [m]); ConfigError for any other class."""
    from ..control import ImpedanceControl

    if not isinstance(controller, ImpedanceControl):
        raise ConfigError(f"controller: expected an ImpedanceControl, got {type(controller).__name__}")
    return coupled_force_loop_model(controller, contact, timing, normal=normal, tangent=tangent)


__all__ = ["CoupledLoopModel", "SlidingContact", "apparent_mass_in_plane", "coupled_force_loop_model",
           "coupled_impedance_model", "coupled_schemes", "robot_damping_in_plane", "sliding_linearisation"]

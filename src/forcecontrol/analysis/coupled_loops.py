"""The force loop in the plane (n, t) of a sliding contact of the schemes whose law, with an
exact model, is u = Λ a + f_m along both axes: the normal loop coupled with the tangential
one through friction and the robot's apparent mass.

Frame. n is the unit contact normal (into the environment, the way the robot pushes), t a
unit tangent of the contact plane along the sliding velocity (v_t > 0), both in W; the rows
``P = [nᵀ; tᵀ]`` take W's translational coordinates to (n, t). f = [f_n; f_t] [N] is the
force the robot exerts on the environment along (n, t) (the sensor's sign: the environment
pushes back with −f).

The robot. With the frame's translational Jacobian J_p (3 × n) and the joint inertia M, the
robot's apparent mass in (n, t) at a configuration q is the 2 × 2

    Λ_nt = (P J_p M⁻¹ J_pᵀ Pᵀ)⁻¹      (:func:`apparent_mass_in_plane`),

whose off-diagonal term is the coupling: a force along t accelerates the tip along n.
:class:`~forcecontrol.control.ImpedanceControl` (Siciliano & Villani 2000, eqs 41, 42,
exact model) commands ``τ = M α + C q̇ + F q̇ + g + Jᵀ h_m`` with ``α = J⁻¹(a − J̇ q̇)``, so
that in (n, t), with u = Λ_nt a + f_m the force it exerts through the torque,

    Λ_nt v̇ = u − f,       v̇ = a + Λ_nt⁻¹ (f_m − f),                                  (P2)
    a_i = K_M,i⁻¹ (K_P,i (x_d,i − x_i) − K_D,i v_i − f_m,i),    i ∈ {n, t}          (42)

(the gains acting along n and t alone, the robot's own damping compensated exactly). With
f_m = f (no delay, no filter, continuous time) the loop is the decoupled impedance (44) on
each axis; with a delayed, filtered f_m the residual Λ_nt⁻¹ (f_m − f) couples the axes.

The other schemes of :func:`coupled_schemes` command the same u = Λ_nt a + f_m with their own
a_i (a function of axis i's reference, f_m,i, x_i, v_i and the law's state):
InnerLoopImpedance (S&V 2000, eqs 49, 50), ForceRegulation and ParallelForcePosition with
dynamic compensation (eqs 64, 68; 73–76), DecoupledParallelControl (Chiaverini & Sciavicco
1988, eq. 13, whose M_d Λ̂⁻¹ f_m term is the compensation) and HybridControl with n and t
both force-controlled (its position subspace compensates no force, another structure). a_i
is read off the scalar law of :mod:`forcecontrol.analysis.force_loops` (its ``_law_*``,
``u = λ a + b v + f_m``): built at λ = 1 and 2 with b = 0, a = u₂ − u₁, and the rest
2u₁ − u₂ is checked to be f_m alone, so a law of another form (a static compensation) is
refused.

The contact. Along n a spring and damper, f_n = k δ + c δ̇. Along t the regularised Coulomb
law of :class:`~forcecontrol.environments.friction.Coulomb`: the robot exerts
``f_t = μ f_n v_t/|v_t|`` for |v_t| ≥ v_reg and the chord ``μ f_n v_t/v_reg`` below (the
force on the robot, −f_t, opposes the slip). Linearised about steady sliding at v_t = V,
f_n = F (:func:`sliding_linearisation`):

    δf_t = κ δf_n + g δv_t,
    κ = ∂f_t/∂f_n = μ,          g = ∂f_t/∂v_t = 0       (sliding, V ≥ v_reg),
    κ = μ V/v_reg,              g = μ F/v_reg           (in the band, V < v_reg).

A perturbation of the normal force enters the tangential axis through κ; the tangential
motion feeds back into f_n only through the arm (Λ_nt⁻¹'s off-diagonal on the tangential
residual f_m,t − f_t) and, with g ≠ 0, through the slip velocity.

Sensor, period, actuators: as :mod:`forcecontrol.analysis.force_loops` models them, on each
axis: the force sensor's first-order low-pass and its delay of d control periods on f_n
and f_t; the plant discretised with a zero-order hold at the control period; the actuators'
first-order lag and transport delay on u (both components).

Sliding at g = 0 the normal loop is the scalar loop of force_loops with the normal
apparent mass replaced by an effective one,

    1/Λ_eff = [Λ_nt⁻¹]_nn + κ [Λ_nt⁻¹]_nt,                                             (C)

since f_t − f_m,t = κ (f_n − f_m,n) (the same sensor on both axes) and the tangential
position and velocity do not reach f_n. The normal-only model takes 1/Λ_n = [Λ_nt⁻¹]_nn:
the relative error of its residual gain is κ [Λ_nt⁻¹]_nt/[Λ_nt⁻¹]_nn. (C) is not used to
build the model (the loop is assembled in (n, t) from (P2) and the contact); it is a check.

The open loop is broken at the measured normal force f_m,n where the law reads it (in a_n
and in the compensation of u at once), with the tangential loop closed inside and the
references (x_d or f_d) held: ``L = −(the return of f_m,n)``, so ``control.feedback(L, 1)`` has the
closed loop's characteristic polynomial and :func:`loop_margins` applies.

A law that integrates the tangential force error (ForceRegulation, ParallelForcePosition,
DecoupledParallelControl, HybridControl) meets no tangential stiffness on friction at g = 0:
that integrator is a closed-loop pole at z = 1 (s = 0) of ``plane`` that f_n does not see (a
perturbation of f_n changes the sliding for good), and ``normal.margins().stable`` may count
it as unstable although f_n's own loop is that of (C).

Not modelled: the configuration's drift while sliding (Λ_nt is taken at one q), rotation,
the rows out of the plane (n, t), stick (the linearisation holds while v_t stays on one
branch of the law), the unilateral contact, model errors, noise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np

from .._validation import positive
from ..errors import ConfigError
from .force_loops import (
    PADE_ORDER,
    ContactAxis,
    ForceLoopModel,
    LoopTiming,
    _builders,
    _columns,
    _delay_line,
    _describe,
    _named,
    _sensor,
    _six,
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
    """

    apparent_mass_kg: np.ndarray
    stiffness_N_per_m: float
    damping_N_s_per_m: float = 0.0
    friction_gain: float = 0.0
    friction_slope_N_s_per_m: float = 0.0

    def __post_init__(self) -> None:
        lam = np.asarray(self.apparent_mass_kg, dtype=float)
        if lam.shape != (2, 2) or not np.all(np.isfinite(lam)) or abs(lam[0, 1] - lam[1, 0]) > 1e-9 * np.max(np.abs(lam)):
            raise ConfigError(f"apparent_mass_kg: expected a symmetric (2, 2) matrix, got "
                              f"{np.asarray(self.apparent_mass_kg).tolist()}")
        if np.min(np.linalg.eigvalsh(lam)) <= 0.0:
            raise ConfigError(f"apparent_mass_kg: expected a positive definite matrix, got {lam.tolist()}")
        object.__setattr__(self, "apparent_mass_kg", lam)
        positive(self.stiffness_N_per_m, "stiffness_N_per_m")
        positive(self.damping_N_s_per_m, "damping_N_s_per_m", allow_zero=True)
        positive(self.friction_gain, "friction_gain", allow_zero=True)
        positive(self.friction_slope_N_s_per_m, "friction_slope_N_s_per_m", allow_zero=True)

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
    """(P2) with the linearised contact: states [x_n, x_t, v_n, v_t] (+ the lag's u_a),
    inputs u = [u_n, u_t] [N], outputs [f_n, f_t, x_n, x_t, v_n, v_t]; ZOH-discretised, with
    the actuators' delay on both inputs."""
    W = np.linalg.inv(contact.apparent_mass_kg)
    k, c = contact.stiffness_N_per_m, contact.damping_N_s_per_m
    kappa, g = contact.friction_gain, contact.friction_slope_N_s_per_m
    F = np.array([[k, 0.0, c, 0.0], [kappa * k, 0.0, kappa * c, g]])  # f = F [x; v]
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, :] = -W @ F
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


def _static(D: np.ndarray, dt: float | None) -> ct.StateSpace:
    rows, cols = D.shape
    return ct.ss(np.zeros((0, 0)), np.zeros((0, cols)), np.zeros((rows, 0)), D, dt if dt else 0)


def _covered() -> dict[type, Callable]:
    """The schemes whose law is u = Λ a + f_m along both axes, with force_loops' law builder."""
    from ..control import (
        DecoupledParallelControl,
        ForceRegulation,
        HybridControl,
        ImpedanceControl,
        InnerLoopImpedance,
        ParallelForcePosition,
    )

    builders = _builders()
    return {cls: builders[cls] for cls in (ImpedanceControl, InnerLoopImpedance, ForceRegulation,
                                           ParallelForcePosition, DecoupledParallelControl, HybridControl)}


def coupled_schemes() -> list[str]:
    """The class names :func:`coupled_force_loop_model` models."""
    return [cls.__name__ for cls in _covered()]


def _acceleration_law(builder, controller, e6: np.ndarray, field: str, contact: SlidingContact,
                      dt: float | None) -> tuple[ct.StateSpace, str, str]:
    """(the law's a along e, its input's label, its description) from force_loops' builder.

    The builder gives the scalar law ``u = λ a + b v + f_m`` for the apparent mass λ and robot
    damping b of a :class:`ContactAxis`; built at λ = 1 and λ = 2 with b = 0, a = u₂ − u₁ and
    2u₁ − u₂ must be f_m alone (checked: a law of another form, e.g. a static compensation, is
    refused). a is a system with inputs [r, f_m, x, v] along e."""
    laws = []
    for lam in (1.0, 2.0):
        try:
            laws.append(builder(controller, e6, ContactAxis(lam, contact.stiffness_N_per_m,
                                                            contact.damping_N_s_per_m), dt, None))
        except ConfigError as err:
            text = str(err)
            raise ConfigError(field + text[len("direction"):] if text.startswith("direction") else text) from None
    one, two = laws[0].system, laws[1].system
    a = ct.ss(one.A, one.B, two.C - one.C, two.D - one.D, one.dt)
    rest_C, rest_D = 2.0 * one.C - two.C, 2.0 * one.D - two.D
    scale = max(1.0, float(np.max(np.abs(two.D))))
    if (not np.allclose(one.A, two.A) or not np.allclose(one.B, two.B) or not laws[0].reads_force
            or np.max(np.abs(rest_C), initial=0.0) > 1e-9 * scale
            or np.max(np.abs(rest_D - np.array([[0.0, 1.0, 0.0, 0.0]]))) > 1e-9 * scale):
        raise ConfigError(f"controller: {type(controller).__name__} as configured ({laws[0].description}) does not "
                          f"command u = Λ a + f_m; coupled models: {', '.join(coupled_schemes())}")
    return a, laws[0].input, laws[0].description


def coupled_force_loop_model(controller, contact: SlidingContact, timing: LoopTiming | None = None, *, normal,
                             tangent) -> CoupledLoopModel:
    """The force loop of ``controller`` in the plane (n, t) of a sliding contact (module
    docstring: (P2), the law along each axis, the contact's linearisation, the sensor on both
    axes, the break at f_m,n).

    controller: one of :func:`coupled_schemes` whose law is u = Λ a + f_m (a dynamic
        compensation; HybridControl with n and t both force-controlled); its gains must act
        along n and t alone. The law along each axis is force_loops' (its ``_law_*``), so its
        reference r is x_d or f_d as there.
    contact: Λ_nt and the linearised contact (:class:`SlidingContact`).
    normal, tangent: (3,) unit vectors in W, orthogonal: the contact normal (into the
        environment) and the sliding direction; both within the controller's task rows.
    timing: the control period (None: continuous), the force sensor's delay and filter (on
        f_n and f_t alike), the actuators' lag and delay; default ``LoopTiming()``.

    Returns the normal loop as a :class:`ForceLoopModel` (input r_n; ``margins()`` applies)
    and the closed loop in (n, t), inputs [r_n, r_t]. Raises ConfigError naming the class for
    a scheme not covered (listing the covered ones)."""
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
    accel, descriptions = [], []
    for axis_name, field, e in (("n", "normal", n), ("t", "tangent", t)):
        a_sys, label, text = _acceleration_law(builder, controller, np.concatenate([e, np.zeros(3)]), field,
                                               contact, dt)
        accel.append(_named(a_sys, [f"r_{axis_name}", f"fm_{axis_name}", f"x_{axis_name}", f"v_{axis_name}"],
                            [f"a_{axis_name}"], f"law_{axis_name}"))
        descriptions.append(text if axis_name == "n" else text.removesuffix("along n") + "along t")
    # u = Λ_nt a + f_m (41 and its analogues): inputs [a_n, a_t, f_m,n, f_m,t]
    mix_in = ["a_n", "a_t", "fm_n", "fm_t"]
    mix_D = np.hstack([lam, np.eye(2)])
    plant = _named(_plant_plane(contact, timing), ["u_n", "u_t"], ["f_n", "f_t", "x_n", "x_t", "v_n", "v_t"], "plant")
    sensors = [_named(_sensor(timing), [f"f_{a}"], [f"fm_{a}"], f"sensor_{a}") for a in ("n", "t")]
    mix = _named(_static(mix_D, dt), mix_in, ["u_n", "u_t"], "mix")
    plane = ct.interconnect([plant, *sensors, *accel, mix], inplist=["r_n", "r_t"],
                            outlist=["f_n", "f_t", "x_n", "x_t"])
    symbol = label.split()[0]
    plane = ct.ss(plane.A, plane.B, plane.C, plane.D, plane.dt, inputs=[f"{symbol},n", f"{symbol},t"],
                  outputs=["f_n", "f_t", "x_n", "x_t"], name="plane")
    # open loop: r held at zero, broken at f_m,n where the law reads it (a_n and the compensation)
    law_n_open = _named(_columns(accel[0], [1, 2, 3]), ["fm_n_in", "x_n", "v_n"], ["a_n"], "law_n")
    law_t_open = _named(_columns(accel[1], [1, 2, 3]), ["fm_t", "x_t", "v_t"], ["a_t"], "law_t")
    mix_open = _named(mix, ["a_n", "a_t", "fm_n_in", "fm_t"], ["u_n", "u_t"], "mix")
    L = ct.interconnect([plant, *sensors, law_n_open, law_t_open, mix_open], inplist=["fm_n_in"], outlist=["fm_n"])
    L = -ct.ss(L.A, L.B, L.C, L.D, L.dt)
    T = ct.ss(plane.A, plane.B[:, :1], plane.C[:1], plane.D[:1, :1], plane.dt)
    law_text = (f"{descriptions[0]}; {descriptions[1]}; in (n, t) of a sliding contact with u = Λ_nt a + f_m, "
                f"Λ_nt = {np.round(lam, 4).tolist()} kg, friction κ = {contact.friction_gain:g}, "
                f"g = {contact.friction_slope_N_s_per_m:g} N s/m; tangential loop closed")
    axis = ContactAxis(float(1.0 / np.linalg.inv(lam)[0, 0]), contact.stiffness_N_per_m, contact.damping_N_s_per_m)
    description = _describe(law_text, True, axis, timing).replace("broken at the measured force f_m",
                                                                 "broken at the measured normal force f_m,n")
    return CoupledLoopModel(ForceLoopModel(L, T, label, description), plane)


def coupled_impedance_model(controller, contact: SlidingContact, timing: LoopTiming | None = None, *, normal,
                            tangent) -> CoupledLoopModel:
    """:func:`coupled_force_loop_model` for an :class:`~forcecontrol.control.ImpedanceControl`
    (Siciliano & Villani 2000, eqs 41, 42; input x_d [m]); ConfigError for any other class."""
    from ..control import ImpedanceControl

    if not isinstance(controller, ImpedanceControl):
        raise ConfigError(f"controller: expected an ImpedanceControl, got {type(controller).__name__}")
    return coupled_force_loop_model(controller, contact, timing, normal=normal, tangent=tangent)


__all__ = ["CoupledLoopModel", "SlidingContact", "apparent_mass_in_plane", "coupled_force_loop_model",
           "coupled_impedance_model", "coupled_schemes", "sliding_linearisation"]

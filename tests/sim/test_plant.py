"""The plant: rigid constraints and their multipliers, integrators, divergence, step choice."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from forcecontrol.control import Controller, JointInverseDynamics
from forcecontrol.environments import Coulomb, KelvinVoigt, PlaneConstraint, PlaneContact
from forcecontrol.errors import SimulationDiverged
from forcecontrol.profiles import Sine
from forcecontrol.robots import PlanarArm, ohkami_2link
from forcecontrol.sim import Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate
from forcecontrol.sim.simulate import _OMEGA_DT, choose_substeps


class ConstantTorque(Controller):
    def __init__(self, model, tau):
        super().__init__(model)
        self.tau = np.asarray(tau, dtype=float)

    def compute(self, t, obs, ref):
        return self.tau.copy()


def _on_wall_state(arm, x_wall):
    """A configuration with the tip on the wall x = x_wall (elbow up), and a velocity along it."""
    y = 1.2
    r = np.hypot(x_wall, y)
    c2 = (r * r - 2.0) / 2.0
    q2 = np.arccos(c2)
    q1 = np.arctan2(y, x_wall) - np.arctan2(np.sin(q2), 1 + np.cos(q2))
    q = np.array([q1, q2])
    J = arm.frame_state(q, np.zeros(2), "tip").J[:2]
    qd = np.linalg.solve(J, [0.0, 0.3])  # slide along the wall
    return q, qd


def test_constraint_multiplier_matches_closed_form():
    """λ = (A M⁻¹ Aᵀ)⁻¹ (−D J̇q̇ − γ − A M⁻¹ (τ − h)) on the constraint (Ohkami et al. 1996,
    eqs 15–26), written here from the closed-form arm, not from the plant."""
    arm = ohkami_2link()
    wall = PlaneConstraint("wall", "tip", normal=[1.0, 0.0, 0.0], motion=Sine(0.05, 0.5))
    plant = Plant(arm, constraints=[wall])
    plant.set_step(1e-3)
    t = 0.0  # s(0) = 0 and ṡ(0) ≠ 0: put the state on the constraint with Φ̇ = 0
    q, _ = _on_wall_state(arm, 0.0)
    s, sd, sdd = wall.motion(t)
    fs0 = arm.frame_state(q, np.zeros(2), "tip")
    qd = np.linalg.solve(fs0.J[:2], [sd, 0.2])
    tau = np.array([1.5, -0.7])
    ev = plant.evaluate(q, qd, t, tau)
    st = arm.state(q, qd, ["tip"])
    fs = st.frame("tip")
    A = fs.J[:1]
    Minv = np.linalg.inv(st.M)
    lam = np.linalg.solve(A @ Minv @ A.T, (sdd - fs.Jdqd[:1]) - A @ Minv @ (tau - st.tau_bias))
    np.testing.assert_allclose(ev.lam, lam, rtol=1e-10)
    # the acceleration keeps the constraint: ẍ_tip = s̈
    np.testing.assert_allclose(fs.J[0] @ ev.qdd + fs.Jdqd[0], sdd, atol=1e-9)
    # the robot exerts −Dᵀλ on the wall
    np.testing.assert_allclose(ev.constraint_wrenches[0, :3], [-lam[0], 0.0, 0.0], atol=1e-12)


def test_static_push_on_rigid_wall_is_reported_as_the_contact_force():
    arm = ohkami_2link()
    wall = PlaneConstraint("wall", "tip", normal=[1.0, 0.0, 0.0], point=[0.3, 0.0, 0.0])
    plant = Plant(arm, constraints=[wall])
    plant.set_step(1e-3)
    q, _ = _on_wall_state(arm, 0.3)
    J = arm.frame_state(q, np.zeros(2), "tip").J
    push = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the robot pushes 5 N into the wall
    ev = plant.evaluate(q, np.zeros(2), 0.0, J.T @ push)
    np.testing.assert_allclose(ev.constraint_wrenches[0], push, atol=1e-9)
    np.testing.assert_allclose(ev.qdd, 0.0, atol=1e-9)


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
def test_moving_constraint_holds_over_a_run(integrator):
    arm = ohkami_2link()
    wall = PlaneConstraint("wall", "tip", normal=[1.0, 0.0, 0.0], motion=Sine(0.05, 0.5))
    q0, _ = _on_wall_state(arm, 0.0)
    fs = arm.frame_state(q0, np.zeros(2), "tip")
    qd0 = np.linalg.solve(fs.J[:2], [wall.motion(0.0)[1], 0.0])
    setup = SimulationSetup(
        plant=Plant(arm, constraints=[wall]),
        controller=ConstantTorque(arm, [0.5, -0.2]),
        reference=ReferenceGenerator(ReferencePlan()),
        q0=q0,
        qd0=qd0,
        duration=2.0,
        integrator=integrator,
        substeps=2,
        log_frames=("tip",),
    )
    r = simulate(setup)
    assert np.max(np.abs(r["phi_wall"])) < 1e-5
    x = r["p_tip"][:, 0]
    np.testing.assert_allclose(x, 0.05 * np.sin(np.pi * r.t), atol=1e-5)


def test_rk4_free_motion_matches_an_accurate_ode_solution():
    arm = PlanarArm([0.6, 0.4], [1.0, 0.5], com=[0.3, 0.2], inertias=[0.03, 0.007], gravity=[0, -9.81, 0])
    q0, tau = np.array([0.3, -0.4]), np.array([0.2, 0.1])
    setup = SimulationSetup(
        plant=Plant(arm), controller=ConstantTorque(arm, tau), reference=ReferenceGenerator(ReferencePlan()),
        q0=q0, duration=0.5, integrator="rk4", substeps=1,
    )
    r = simulate(setup)

    def f(_t, x):
        st = arm.state(x[:2], x[2:])
        return np.concatenate([x[2:], np.linalg.solve(st.M, tau - st.tau_bias)])

    sol = solve_ivp(f, (0, r.t[-1]), np.concatenate([q0, np.zeros(2)]), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(r["q"][-1], sol.y[:2, -1], atol=1e-8)


def test_substeps_follow_the_stiffest_contact():
    arm = ohkami_2link()
    q0 = np.array([0.5, 1.0])
    p = arm.frame_state(q0, np.zeros(2), "tip").p
    soft = Plant(arm, [PlaneContact("w", "tip", [1, 0, 0], p, KelvinVoigt(1e3))])
    stiff = Plant(arm, [PlaneContact("w", "tip", [1, 0, 0], p, KelvinVoigt(1e7))])
    n_soft = choose_substeps(soft, q0, 1e-3, "semi-implicit-euler")
    n_stiff = choose_substeps(stiff, q0, 1e-3, "semi-implicit-euler")
    omega, _ = stiff.contact_frequency_bound(q0)
    assert n_soft == 1
    assert omega * 1e-3 / n_stiff <= _OMEGA_DT["semi-implicit-euler"] + 1e-12
    assert omega * 1e-3 / (n_stiff - 1) > _OMEGA_DT["semi-implicit-euler"], "and no more steps than needed"
    assert n_stiff > 10


def test_diverging_simulation_raises_naming_time_and_quantity():
    arm = ohkami_2link()
    q0 = np.array([0.5, 1.0])
    p = arm.frame_state(q0, np.zeros(2), "tip").p
    wall = PlaneContact("w", "tip", [1, 0, 0], p - [0.01, 0, 0], KelvinVoigt(1e8))
    setup = SimulationSetup(
        plant=Plant(arm, [wall]), controller=ConstantTorque(arm, [0.0, 0.0]),
        reference=ReferenceGenerator(ReferencePlan()), q0=q0, duration=1.0, substeps=1,
    )
    with pytest.raises(SimulationDiverged) as info:
        simulate(setup)
    assert info.value.time < 1.0
    assert "t = " in str(info.value)
    assert info.value.quantity.startswith(("qd", "contact force", "q"))


def test_non_finite_torque_is_refused():
    arm = ohkami_2link()
    setup = SimulationSetup(
        plant=Plant(arm), controller=ConstantTorque(arm, [np.nan, 0.0]),
        reference=ReferenceGenerator(ReferencePlan()), q0=[0.5, 1.0], duration=0.1,
    )
    r = simulate(setup)  # a safe stop: the run ends, with its cause
    assert r.stop is not None and r.stop["kind"] == "safety-stop" and r.stop["time"] == 0.0
    assert "non-finite torque at t = 0 s on joints [0]" in r.stop["cause"]


def test_joint_inverse_dynamics_tracks_exactly_with_exact_model():
    """Computed torque with an exact model: the error obeys ë + K_D ė + K_P e = 0."""
    arm = PlanarArm([0.6, 0.4], [1.0, 0.5], com=[0.3, 0.2], inertias=[0.03, 0.007], gravity=[0, -9.81, 0])
    K_P, K_D = 100.0, 20.0  # critically damped: e(t) = e0 (1 + 10 t) e^{−10 t}
    e0 = np.array([0.1, -0.05])
    q_d = np.array([0.4, 0.8])
    setup = SimulationSetup(
        plant=Plant(arm), controller=JointInverseDynamics(arm, K_P, K_D),
        reference=ReferenceGenerator(ReferencePlan(joint_origin=tuple(q_d))),
        q0=q_d - e0, duration=0.5, integrator="rk4", substeps=4, control_rate_hz=2000.0,
    )
    r = simulate(setup)
    expected = q_d - np.outer((1 + 10 * r.t) * np.exp(-10 * r.t), e0)
    np.testing.assert_allclose(r["q"], expected, atol=2e-4)


@pytest.mark.parametrize("law", ["kelvin-voigt", "hunt-crossley"])
@pytest.mark.parametrize("friction", [None, Coulomb(0.4, v_reg=1e-2)], ids=["frictionless", "coulomb"])
def test_auto_substeps_agree_with_four_times_as_many(law, friction):
    """The automatic physics step is converged enough: four times finer changes a contact
    transient with impacts (make and break) by under 1 % of its range in RMS. Its largest
    difference is small too (under 5 %) up to a shift of one control sample: Kelvin–Voigt
    jumps by d·δ̇ at impact, and the friction force drops within about a millisecond when
    sliding turns to stick; where such an event falls within a control period, a finer step
    can move it to the neighbouring sample. (With friction the automatic step is set by the
    normal law alone: the friction is taken implicitly.)"""
    from forcecontrol.control import PDGravity
    from forcecontrol.environments import HuntCrossley

    arm = ohkami_2link()
    q0 = np.array([-0.6, 1.6])
    p0 = arm.frame_state(q0, np.zeros(2), "tip").p
    normal_law = KelvinVoigt(3e4, 30.0) if law == "kelvin-voigt" else HuntCrossley(3e5, 3e3, 1.5, max_penetration=0.01)
    contact = PlaneContact("c", "tip", [1, 0, 0], p0 + [0.01, 0.0, 0.0], normal_law,
                           friction=friction, max_normal_force=100.0)

    def run(substeps):
        ctrl = PDGravity(ohkami_2link(), "tip", K_Pp=3000.0, K_D=20.0)
        plan = ReferencePlan(position_origin=tuple(p0), position_terms=(((0.03, 0.2, 0.0), Sine(1.0, 0.5)),))
        setup = SimulationSetup(plant=Plant(arm, [contact]), controller=ctrl, reference=ReferenceGenerator(plan),
                                q0=q0, duration=1.0, substeps=substeps)
        return simulate(setup)

    coarse = run("auto")
    fine = run(4 * coarse.metadata["substeps"])
    f_c, f_f = coarse["h_true_c"][:, :2], fine["h_true_c"][:, :2]
    span = np.ptp(f_f, axis=0).max()
    assert span > 5.0, "the contact is loaded and moving"
    assert np.sqrt(np.mean((f_c - f_f) ** 2)) < 0.01 * span
    shifted = np.min([np.abs(f_c[1:-1] - f_f[1 + s: len(f_f) - 1 + s]) for s in (-1, 0, 1)], axis=0)
    assert np.max(shifted) < 0.05 * span


@pytest.mark.parametrize("field, value, message", [("seed", -1, "sim.seed"), ("velocity_limit", float("nan"), "sim.velocity_limit"),
                                                   ("force_limit", 0.0, "sim.force_limit"), ("substeps", 0, "sim.substeps"),
                                                   ("integrator", "euler", "sim.integrator")])
def test_bad_simulation_settings_name_the_field(field, value, message):
    from forcecontrol.errors import ConfigError

    arm = ohkami_2link()
    setup = SimulationSetup(plant=Plant(arm), controller=ConstantTorque(arm, [0.0, 0.0]),
                            reference=ReferenceGenerator(ReferencePlan()), q0=[0.5, 1.0], duration=0.01)
    setattr(setup, field, value)
    with pytest.raises(ConfigError, match=message):
        simulate(setup)

"""The indirect-to-direct catalogue of Siciliano & Villani 2000: each steady-state equation
checked on the simulated closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control import (
    AdmittanceControl,
    ComplianceControl,
    ForceRegulation,
    ImpedanceWithoutForce,
    InnerLoopImpedance,
    ParallelForcePosition,
)
from forcecontrol.control.task_space import wrap_angle
from forcecontrol.environments import KelvinVoigt, LinearElasticContact, PlaneContact
from forcecontrol.profiles import Quintic
from forcecontrol.robots import chiaverini_2link, panda
from forcecontrol.control.safety import SafetyLayer
from forcecontrol.sim import ActuatorSpec, ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate
from forcecontrol.spatial import E_matrix, euler_rate_matrix, matrix_from_quat, matrix_to_euler, quaternion_error_full, rot_x, rot_z

Q0 = np.array([-0.6, 1.6])
PANDA_TCP = "panda_hand_tcp"


def _planar_wall_task(ctrl, plan_of, duration=2.5, stiffness=5000.0):
    arm = chiaverini_2link()
    p0 = arm.frame_state(Q0, np.zeros(2), "tip").p
    wall = PlaneContact("wall", "tip", normal=[1, 0, 0], point=p0 + [0.01, 0, 0], law=KelvinVoigt(stiffness, 20.0))
    return simulate(
        SimulationSetup(
            plant=Plant(arm, [wall]), controller=ctrl, reference=ReferenceGenerator(plan_of(p0)), q0=Q0,
            duration=duration, force_sensors=[ForceSensorSpec("ft", "tip")], log_frames=("tip",),
        )
    )


def _panda_spring_task(ctrl, R_d_of, duration=3.0, K=(0.0, 0.0, 3000.0), K_o=(3.0, 5.0, 4.0), offset=(0, 0, -0.01),
                       ideal_actuators=False):
    """The Panda against a linear spring; ``ideal_actuators``: no torque limits anywhere (a
    check of a law's equations at rest on a task that asks more than the Panda's torques)."""
    robot = panda()
    if ideal_actuators:
        ctrl.safety = SafetyLayer.disabled()
    fs = robot.frame_state(robot.q_home, np.zeros(7), PANDA_TCP)
    spring = LinearElasticContact("env", PANDA_TCP, K=np.diag(K), x_o=fs.p, K_o=np.diag(K_o), R_o=fs.R)
    plan = ReferencePlan(position_origin=tuple(fs.p + np.asarray(offset)), R0=tuple(map(tuple, R_d_of(fs.R))))
    r = simulate(
        SimulationSetup(
            plant=Plant(robot, [spring]), controller=ctrl, reference=ReferenceGenerator(plan), q0=robot.q_home,
            duration=duration, force_sensors=[ForceSensorSpec("ft", PANDA_TCP)], log_frames=(PANDA_TCP,),
            actuators=ActuatorSpec(tau_limits=None) if ideal_actuators else ActuatorSpec(),
        )
    )
    return r, np.array(plan.position_origin), R_d_of(fs.R)


def test_compliance_control_steady_state_eqs_34_to_36():
    K_Pp, K_Po = np.diag([800.0, 900.0, 1000.0]), np.diag([4.0, 5.0, 6.0])
    ctrl = ComplianceControl(panda(), PANDA_TCP, K_Pp=K_Pp, K_Po=K_Po, K_D=2.0)
    r, p_d, R_d = _panda_spring_task(ctrl, lambda R: R @ rot_z(0.25) @ rot_x(0.15), K=(1500.0, 2000.0, 3000.0),
                                     duration=4.0)
    h = r["h_true_env"][-1]
    assert np.max(np.abs(r["qd"][-1])) < 1e-6, "at rest: q̇ = 0, q̈ = 0 (eq. 33)"
    R_e = matrix_from_quat(r[f"quat_{PANDA_TCP}"][-1])
    phi_e = matrix_to_euler(R_e, "ZYX")
    np.testing.assert_allclose(K_Pp @ (p_d - r[f"p_{PANDA_TCP}"][-1]), h[:3], atol=1e-5)  # eq. 35
    phi_de = wrap_angle(matrix_to_euler(R_d, "ZYX") - phi_e)
    np.testing.assert_allclose(K_Po @ phi_de, euler_rate_matrix(phi_e, "ZYX").T @ h[3:], atol=1e-5)  # eq. 36
    assert np.linalg.norm(h[3:]) > 0.1 and np.linalg.norm(h[:3]) > 1.0


def test_impedance_without_force_has_the_coupled_apparent_inertia_of_eq_40():
    """Under a contact force the task acceleration is a − J B⁻¹ Jᵀ h (eq. 37, 38), i.e. the
    apparent inertia J⁻ᵀ B J⁻¹ (eq. 40), which couples the axes and depends on q."""
    arm = chiaverini_2link()
    ctrl = ImpedanceWithoutForce(arm, "tip", K_Pp=100.0, K_Dp=20.0)
    from forcecontrol.control.signals import Observation, Reference

    q, qd = Q0, np.array([0.3, -0.2])
    st = arm.state(q, qd, ["tip"])
    Lam = ctrl.apparent_inertia(st)
    J = st.frame("tip").J[:2]
    np.testing.assert_allclose(Lam, np.linalg.inv(J).T @ st.M @ np.linalg.inv(J), rtol=1e-12)
    assert abs(Lam[0, 1]) > 0.05 * abs(Lam[0, 0]), "the apparent inertia couples x and y"
    Lam2 = ctrl.apparent_inertia(arm.state(np.array([0.3, 1.0]), qd, ["tip"]))
    assert not np.allclose(Lam, Lam2, rtol=0.05), "and depends on the configuration"
    # closed loop at one instant: plant acceleration under the law and a contact force
    ref = Reference(p_d=st.frame("tip").p + [0.01, 0.02, 0])
    obs = Observation(0.0, q, qd)
    tau = ctrl.step(0.0, obs, ref)
    h = np.array([3.0, -2.0, 0.0, 0.0, 0.0, 0.0])
    qdd = np.linalg.solve(st.M, tau - st.tau_bias - st.frame("tip").J.T @ h)
    a_task = ctrl.task_acceleration(st.frame("tip"), ref, ctrl.K_P, ctrl.K_D)
    np.testing.assert_allclose(J @ qdd + st.frame("tip").Jdqd[:2], a_task - np.linalg.solve(Lam, h[:2]), atol=1e-9)


def test_inner_loop_impedance_rests_on_eq_49_and_the_quaternion_stiffness_of_eq_57():
    K_p, K_o = np.diag([600.0, 700.0, 800.0]), np.diag([2.0, 3.0, 4.0])
    ctrl = InnerLoopImpedance(panda(), PANDA_TCP, M_p=2.0, D_p=120.0, K_p=K_p, M_o=0.05, D_o=1.0, K_o=K_o,
                              null_stiffness=10.0, null_damping=5.0)
    # the stiff inner loop (2500 1/s²) turning the tool by 0.36 rad asks up to 9.5 kN m of the
    # Panda's 87 N m joints: a check of eqs 49 and 57 with ideal actuators
    r, p_d, R_d = _panda_spring_task(ctrl, lambda R: R @ rot_z(0.3) @ rot_x(0.2), ideal_actuators=True)
    h = r["h_true_env"][-1]
    p_c, R_c = r["ctrl.p_c"][-1], r["ctrl.R_c"][-1].reshape(3, 3)
    np.testing.assert_allclose(K_p @ (p_d - p_c), h[:3], atol=1e-3)  # eq. 49 at rest
    eta, eps = quaternion_error_full(R_c, R_d)
    np.testing.assert_allclose(2 * E_matrix(eta, eps).T @ K_o @ eps, R_c.T @ h[3:], atol=1e-4)  # eqs 56-57 at rest
    np.testing.assert_allclose(r[f"p_{PANDA_TCP}"][-1], p_c, atol=1e-5)  # the stiff inner loop: e = c
    assert np.linalg.norm(h[3:]) > 0.1


def test_admittance_rests_on_eq_49_with_the_servo_deflected_by_the_contact():
    ctrl = AdmittanceControl(chiaverini_2link(), "tip", M_p=1.0, D_p=60.0, K_p=500.0, K_Pj=3000.0, K_Dj=30.0)
    r = _planar_wall_task(ctrl, lambda p0: ReferencePlan(position_origin=tuple(p0 + [0.04, 0, 0])), duration=3.0)
    arm = chiaverini_2link()
    h = r["h_true_wall"][-1]
    p_d = r["p_d"][-1]
    np.testing.assert_allclose(500.0 * (p_d - r["ctrl.p_c"][-1])[:2], h[:2], atol=1e-3)  # eq. 49 at rest
    q, q_r = r["q"][-1], r["ctrl.q_r"][-1]
    J = arm.frame_state(q, np.zeros(2), "tip").J
    np.testing.assert_allclose(3000.0 * (q_r - q), J.T @ h, atol=2e-3)  # the servo's static deflection
    assert h[0] > 5.0


@pytest.mark.parametrize("compensation", ["static", "dynamic"])
def test_force_regulation_reaches_the_desired_force_eq_66(compensation):
    f_d = 10.0
    # force-loop rate (K_Ip / K_Pp) k_contact ≈ 10 1/s, well below the motion loop
    gains = dict(K_Pp=2000.0, K_Fp=0.0, K_Ip=10.0, K_D=10.0) if compensation == "static" else dict(
        K_Pp=400.0, K_Dp=40.0, K_Fp=0.0, K_Ip=0.8)
    ctrl = ForceRegulation(chiaverini_2link(), "tip", compensation=compensation, **gains)
    r = _planar_wall_task(ctrl, lambda p0: ReferencePlan(wrench_origin=(f_d, 0, 0, 0, 0, 0)), duration=3.0)
    f = r["h_true_wall"][:, 0]
    assert f[-1] == pytest.approx(f_d, rel=1e-3)  # eq. 66
    assert abs(r["h_true_wall"][-1, 1]) < 1e-9, "frictionless wall: no tangential force"


def test_moment_regulation_reaches_the_desired_moment_eq_67():
    mu_d = np.array([0.0, 0.0, 0.2])
    ctrl = ForceRegulation(panda(), PANDA_TCP, compensation="dynamic", K_Pp=400.0, K_Dp=40.0, K_Fp=0.0, K_Ip=1.3,
                           K_Po=400.0, K_Do=40.0, K_Fo=0.0, K_Io=1000.0, null_stiffness=10.0, null_damping=5.0)
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), PANDA_TCP)
    spring = LinearElasticContact("env", PANDA_TCP, K=np.diag([0, 0, 3000.0]), x_o=fs.p + [0, 0, 0.002],
                                  K_o=np.diag([0.0, 0.0, 4.0]), R_o=fs.R)
    f_d = np.array([0.0, 0.0, 5.0])
    plan = ReferencePlan(wrench_origin=tuple(np.concatenate([f_d, mu_d])))
    r = simulate(SimulationSetup(plant=Plant(robot, [spring]), controller=ctrl, reference=ReferenceGenerator(plan),
                                 q0=robot.q_home, duration=3.0, force_sensors=[ForceSensorSpec("ft", PANDA_TCP)]))
    h = r["h_true_env"][-1]
    np.testing.assert_allclose(h[2], f_d[2], rtol=1e-3)  # eq. 66 along the constrained z
    np.testing.assert_allclose(h[5], mu_d[2], rtol=1e-3)  # eq. 67 about the constrained z


@pytest.mark.parametrize("compensation", ["static", "dynamic"])
def test_parallel_control_regulates_force_and_tracks_the_free_direction(compensation):
    f_d = 10.0
    gains = dict(K_Pp=2000.0, K_D=10.0, K_Fp=0.0, K_Ip=10.0) if compensation == "static" else dict(
        K_Pp=400.0, K_Dp=40.0, K_Ap=0.05, K_Vp=2.0)

    def plan(p0):
        return ReferencePlan(position_origin=tuple(p0), position_terms=(((0.0, 0.05, 0.0), Quintic(1.0, 1.0)),),
                             wrench_origin=(f_d, 0, 0, 0, 0, 0))

    ctrl = ParallelForcePosition(chiaverini_2link(), "tip", compensation=compensation, **gains)
    r = _planar_wall_task(ctrl, plan, duration=4.0)
    assert r["h_true_wall"][-1, 0] == pytest.approx(f_d, rel=2e-3)  # force dominance along the normal
    assert r["p_tip"][-1, 1] == pytest.approx(r["p_d"][-1, 1], abs=1e-4)  # position along the wall


def test_admittance_with_a_velocity_servo_rests_on_eq_49():
    """At rest with a velocity servo, K_Dj q̇_r = Jᵀ h: the commanded joint velocity holds the
    contact, so the pose error left for the inverse kinematics is e = J K_Dj⁻¹ Jᵀ h / K_ik."""
    K_Dj, K_ik = 40.0, 50.0
    ctrl = AdmittanceControl(chiaverini_2link(), "tip", M_p=1.0, D_p=60.0, K_p=500.0, K_Dj=K_Dj, K_ik=K_ik,
                             servo="velocity")
    r = _planar_wall_task(ctrl, lambda p0: ReferencePlan(position_origin=tuple(p0 + [0.04, 0, 0])), duration=3.0)
    arm = chiaverini_2link()
    h, p_c = r["h_true_wall"][-1], r["ctrl.p_c"][-1]
    np.testing.assert_allclose(500.0 * (r["p_d"][-1] - p_c)[:2], h[:2], atol=1e-3)  # eq. 49 at rest
    J = arm.frame_state(r["q"][-1], np.zeros(2), "tip").J[:2]
    e = (p_c - r["p_tip"][-1])[:2]
    np.testing.assert_allclose(e, J @ (J.T @ h[:2]) / (K_Dj * K_ik), atol=1e-6)
    assert h[0] > 5.0


def test_variable_damping_is_zero_away_from_singularities_and_keeps_a_stretched_arm_finite():
    from forcecontrol.control import ResolvedAcceleration

    arm = chiaverini_2link()
    ctrl = ResolvedAcceleration(arm, "tip", K_Pp=100.0, K_Dp=20.0, damping=0.05, singular_region=0.05)
    J_ok = arm.frame_state(Q0, np.zeros(2), "tip").J[:2]
    J_bad = arm.frame_state(np.array([0.3, 1e-3]), np.zeros(2), "tip").J[:2]
    assert ctrl.damping_squared(J_ok @ J_ok.T) == 0.0
    assert 0.0 < ctrl.damping_squared(J_bad @ J_bad.T) <= 0.05**2
    # a target out of reach stretches the arm into the singularity: without damping the
    # commands blow up (the safety layer clips them at the arm's torque limit, step after
    # step), with it the torques stay bounded, nothing is clipped and the arm rests inside the
    # singular region
    p0 = arm.frame_state(Q0, np.zeros(2), "tip").p

    def run(controller):
        return simulate(SimulationSetup(plant=Plant(arm), controller=controller, q0=Q0, duration=2.0,
                                        reference=ReferenceGenerator(ReferencePlan(position_origin=tuple(1.5 * p0)))))

    undamped = run(ResolvedAcceleration(arm, "tip", K_Pp=100.0, K_Dp=20.0))
    assert np.max(np.abs(undamped["tau_cmd"])) == pytest.approx(np.max(arm.tau_limits))
    assert sum(undamped.metadata["safety"]["clipped_effort"]) > 50
    r = run(ctrl)
    assert sum(r.metadata["safety"]["clipped_effort"]) == 0
    J_end = arm.frame_state(r["q"][-1], np.zeros(2), "tip").J[:2]
    assert np.linalg.svd(J_end, compute_uv=False).min() < 0.05, "inside the singular region"
    assert np.max(np.abs(r["tau_cmd"])) < 100.0


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: InnerLoopImpedance(chiaverini_2link(), "tip", M_p=-1.0, D_p=1.0, K_p=1.0), "M_p"),
        (lambda: AdmittanceControl(chiaverini_2link(), "tip", M_p=1.0, D_p=1.0, K_p=1.0, K_Pj=[1.0, -2.0]), "K_Pj"),
        (lambda: AdmittanceControl(chiaverini_2link(), "tip", M_p=1.0, D_p=1.0, K_p=1.0, servo="torque"), "servo"),
        (lambda: ForceRegulation(chiaverini_2link(), "tip", K_Pp=1.0, K_Fp=-1.0, K_Ip=1.0), "K_Fp"),
        (lambda: ForceRegulation(chiaverini_2link(), "tip", K_Pp=1.0, K_Fp=0.0, K_Ip=1.0, compensation="x"), "compensation"),
        (lambda: ParallelForcePosition(chiaverini_2link(), "tip", K_Pp=1.0, K_Vp=0.0), "K_Vp"),
        (lambda: ComplianceControl(chiaverini_2link(), "tip", K_Pp=[[1.0, 2.0], [3.0, 4.0]], K_D=1.0), "K_Pp"),
    ],
)
def test_bad_gains_raise_naming_the_field(make, field):
    from forcecontrol.errors import ConfigError

    with pytest.raises(ConfigError, match=field):
        make()


@pytest.mark.parametrize("orientation", ["quaternion", "ZYX"])
def test_compliant_frame_follows_a_moving_desired_frame_without_contact(orientation):
    """With no wrench the impedance between d and c is at rest: c starts at d and must stay
    on it while d translates and rotates (exercises the ω_c × ω_dc and R_cᵀ terms)."""
    from forcecontrol.control.compliant_frame import CompliantFrame
    from forcecontrol.control.signals import Reference
    from forcecontrol.spatial import exp_so3, log_so3

    c = CompliantFrame(2.0, 100.0, 1000.0, 0.05, 1.0, 5.0, orientation)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    R0 = rot_x(0.4) @ rot_z(0.3)
    dt = 1e-4

    def ref(t):
        a, w, wd = 0.5 * np.sin(2 * t), np.cos(2 * t), -2 * np.sin(2 * t)  # angle, rate, acceleration
        p = np.array([0.1 * t, 0.05 * np.sin(t), 0.0])
        return Reference(p_d=p, v_d=np.array([0.1, 0.05 * np.cos(t), 0.0]), a_d=np.array([0.0, -0.05 * np.sin(t), 0.0]),
                         R_d=exp_so3(a * axis) @ R0, w_d=w * axis, wd_d=wd * axis)

    worst = 0.0
    for k in range(int(2.0 / dt)):
        t = k * dt
        c.advance(t, ref(t), np.zeros(6))
        r = ref(t)
        worst = max(worst, np.linalg.norm(log_so3(c.R @ r.R_d.T)), np.linalg.norm(c.p - r.p_d))
    assert worst < 3e-4  # first-order integration: about dt |ω_d| = 1e-4 rad at dt = 0.1 ms


def test_the_admittance_servos_default_gains_follow_each_joints_inertia():
    """Without K_Pj, K_Dj the servo is critically damped per joint at servo_bandwidth on its
    own inertia at the home pose; its static compliance along u is uᵀ J K_Pj⁻¹ Jᵀ u (on one
    axis 1/K_Pj, the velocity servo none)."""
    from forcecontrol.errors import ConfigError
    from forcecontrol.robots import LinearAxis

    arm = panda()
    ctrl = AdmittanceControl(arm, "panda_hand_tcp", M_p=2.0, D_p=200.0, K_p=1000.0, servo_bandwidth=40.0)
    M = arm.state(arm.q_home, np.zeros(7)).M
    np.testing.assert_allclose(np.diag(ctrl.K_Pj), 1600.0 * np.diag(M), rtol=1e-12)
    np.testing.assert_allclose(np.diag(ctrl.K_Dj), 80.0 * np.diag(M), rtol=1e-12)  # K_Dj T/M_jj = 0.08 at 1 kHz
    assert np.count_nonzero(ctrl.K_Pj - np.diag(np.diag(ctrl.K_Pj))) == 0
    given = AdmittanceControl(arm, "panda_hand_tcp", M_p=2.0, D_p=200.0, K_p=1000.0, K_Pj=500.0)
    np.testing.assert_array_equal(given.K_Pj, 500.0 * np.eye(7))
    axis = LinearAxis(0.5, 2.0, axis=(0.0, 0.0, -1.0))
    one = AdmittanceControl(axis, "tip", M_p=1.0, D_p=50.0, K_p=500.0, K_Pj=800.0, K_Dj=10.0)
    assert one.servo_compliance(np.zeros(1), (0.0, 0.0, -1.0)) == pytest.approx(1.0 / 800.0, rel=1e-12)
    assert one.servo_compliance(np.zeros(1), (1.0, 0.0, 0.0)) == 0.0
    velocity = AdmittanceControl(axis, "tip", M_p=1.0, D_p=50.0, K_p=500.0, K_Dj=10.0, servo="velocity")
    assert velocity.servo_compliance(np.zeros(1), (0.0, 0.0, -1.0)) == 0.0
    with pytest.raises(ConfigError, match="servo_bandwidth"):
        AdmittanceControl(axis, "tip", M_p=1.0, D_p=50.0, K_p=500.0, servo_bandwidth=0.0)


def test_the_admittance_servos_default_gains_read_the_inertia_at_servo_pose():
    """servo_pose moves where M_jj is read (the planar arm's shoulder is lighter with its elbow
    bent than stretched); a task file gives its start, so that the task's joint 1 is critically
    damped where it runs; a servo_pose of the wrong size is refused naming it."""
    from forcecontrol.errors import ConfigError
    from forcecontrol.task import TaskScenario

    task = TaskScenario(robot={"builtin": "planar-2link"}, controller={"kind": "AdmittanceControl"})
    ctrl = task.build().controller
    model = ctrl.model
    q0 = task.robot.start(model)
    assert not np.allclose(q0, model.q_home)
    for q, c in ((q0, ctrl), (model.q_home, AdmittanceControl(model, ctrl.frame, M_p=2.0, D_p=200.0, K_p=1000.0))):
        M = model.state(q, np.zeros(2)).M
        np.testing.assert_allclose(np.diag(c.K_Pj), 60.0**2 * np.diag(M), rtol=1e-12)
        np.testing.assert_allclose(np.diag(c.K_Dj), 120.0 * np.diag(M), rtol=1e-12)
    assert ctrl.K_Pj[0, 0] < 0.9 * model.state(model.q_home, np.zeros(2)).M[0, 0] * 3600.0
    with pytest.raises(ConfigError, match="servo_pose"):
        AdmittanceControl(model, ctrl.frame, M_p=2.0, D_p=200.0, K_p=1000.0, servo_pose=[0.0, 0.0, 0.0])

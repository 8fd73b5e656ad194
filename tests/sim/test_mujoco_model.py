"""The MuJoCo model against Pinocchio and against the Kelvin–Voigt law it must express.

Independent truth: Pinocchio's M, h and frame placements for the robot; the closed-form
static equilibrium of a press (f = k δ, δ measured from the pose); MuJoCo's own inverse
dynamics for the damping term.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from forcecontrol.environments.normal_laws import HuntCrossley, KelvinVoigt  # noqa: E402
from forcecontrol.environments.plane import PlaneContact  # noqa: E402
from forcecontrol.errors import ConfigError, ModelError  # noqa: E402
from forcecontrol.robots.builtin import chiaverini_2link, panda, puma560  # noqa: E402
from forcecontrol.robots.linear_axis import LinearAxis  # noqa: E402
from forcecontrol.robots.pinocchio_robot import PinocchioRobot  # noqa: E402
from forcecontrol.robots.planar import PlanarArm  # noqa: E402
from forcecontrol.sim.mujoco_model import (  # noqa: E402
    MujocoModel,
    MujocoPlane,
    kelvin_voigt_from_solref,
    solref_solimp,
)
from forcecontrol.sim.mujoco_robots import pinocchio_twin  # noqa: E402

DOWN = np.array([0.0, 0.0, -1.0])
#: a second Panda pose, elbow and wrist away from the home pose [rad]
PANDA_Q_OTHER = np.array([0.4, 0.1, -0.3, -1.9, 0.2, 2.0, 0.3])


@pytest.fixture(scope="module")
def robot():
    return panda()


def _model(robot, q, k, c=0.0, normal=DOWN, depth=0.0, mu=None, c_t=None, **kwargs):
    """A plane through the tool origin at q, shifted ``depth`` back against the normal."""
    p = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].p
    plane = MujocoPlane("table", normal, p - depth * np.asarray(normal), k, c, mu, c_t)
    return MujocoModel(robot, "ee", [plane], **kwargs)


# -- dynamics and kinematics against Pinocchio ---------------------------------------------------
@pytest.mark.parametrize("make, jd", [(panda, False), (puma560, True)])
def test_mass_matrix_and_bias_match_pinocchio(make, jd):
    r = make()
    mm = _model(r, r.q_home, 1e4, joint_damping=jd)
    rng = np.random.default_rng(17)
    for _ in range(5):
        q, qd = rng.uniform(-2.5, 2.5, r.nq), rng.uniform(-2.0, 2.0, r.nq)
        mm.set_state(q, qd)
        s = r.state(q, qd)
        np.testing.assert_allclose(mm.mass_matrix(), s.M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(mm.bias(), s.tau_bias, rtol=0, atol=1e-11 * max(1.0, np.abs(s.tau_bias).max()))


@pytest.mark.parametrize("arm", [
    PlanarArm([0.5, 0.4], [3.0, 2.0], name="point masses"),
    PlanarArm([0.5, 0.4, 0.3], [3.0, 2.0, 1.0], com=[0.2, 0.15, 0.1], inertias=[0.06, 0.03, 0.008],
              joint_damping=[0.5, 0.2, 0.1], gravity=(0.0, -9.81, 0.0), name="rods, vertical"),
    LinearAxis(0.15, 1.2),
    LinearAxis(2.0, 0.5, axis=(0.0, 0.6, 0.8), origin=(0.1, 0.2, 0.3), gravity=(0.0, 0.0, -9.81)),
], ids=["planar-2", "planar-3-gravity", "axis", "axis-tilted-gravity"])
def test_closed_form_robots_twin_gives_their_mass_matrix_and_bias(arm):
    """A PlanarArm's or a LinearAxis's URDF twin, compiled by MuJoCo: M(q), h(q, q̇) and the
    tip's position are the closed form's (M = Σ m_i J_ciᵀ J_ci + I_i j_i j_iᵀ; M = m,
    h = b q̇ − m gᵀ a) to 1e-10 at five random states (measured ≤ 2.3e-16; a point mass's
    link carries the twin's least inertia, 1e-12 kg m²)."""
    mm = MujocoModel(pinocchio_twin(arm), "tip", joint_damping=True)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, qd = rng.uniform(-0.9, 0.9, arm.nq), rng.uniform(-2.0, 2.0, arm.nq)
        mm.set_state(q, qd)
        s = arm.state(q, qd, ["tip"])
        np.testing.assert_allclose(mm.mass_matrix(), s.M, rtol=0, atol=1e-10)
        np.testing.assert_allclose(mm.bias(), s.tau_bias, rtol=0, atol=1e-10)
        np.testing.assert_allclose(mm.tool_pose()[0], s.frames["tip"].p, rtol=0, atol=1e-12)


def test_a_robot_without_a_urdf_twin_is_refused():
    with pytest.raises(ConfigError, match=r"^robot: expected a PinocchioRobot, a PlanarArm or a LinearAxis, got str"):
        pinocchio_twin("a robot")


def test_planar_arm_from_its_urdf_text():
    """The planar arm's exported URDF (text, not a file): M, h and the tool pose."""
    arm = chiaverini_2link()
    r = PinocchioRobot(arm.to_urdf(), gravity=(0.0, -9.81, 0.0))
    frame = "tip"
    mm = MujocoModel(r, frame)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        mm.set_state(q, qd)
        s = r.state(q, qd, [frame])
        np.testing.assert_allclose(mm.mass_matrix(), s.M, atol=1e-13)
        np.testing.assert_allclose(mm.bias(), s.tau_bias, atol=1e-12)
        np.testing.assert_allclose(mm.tool_pose()[0], s.frames[frame].p, atol=1e-14)


@pytest.mark.parametrize("make, frame", [(panda, "ee"), (panda, "panda_link8"), (puma560, "ee"), (puma560, "wrist")])
def test_tool_frame_pose_matches_pinocchio(make, frame):
    """Fixed URDF links are fused by MuJoCo; the site still sits at Pinocchio's frame."""
    r = make()
    mm = MujocoModel(r, frame)
    assert mm.model.nbody < len(r.frame_names)  # fused: fewer bodies than URDF links
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-2.5, 2.5, r.nq)
        mm.set_state(q, np.zeros(r.nq))
        fs = r.state(q, np.zeros(r.nq), [frame]).frames[frame]
        p, R = mm.tool_pose()
        np.testing.assert_allclose(p, fs.p, atol=1e-13)
        np.testing.assert_allclose(R, fs.R, atol=1e-13)


# -- the mapping ------------------------------------------------------------------------------------------
def test_mapping_round_trip_and_validation():
    solref, solimp = solref_solimp(1e4, 30.0, 0.4163, d=0.9)
    np.testing.assert_allclose(solref, [-416.3, -1.2489])  # the tuned numbers
    assert kelvin_voigt_from_solref(solref, solimp, 0.4163) == pytest.approx((1e4, 30.0))
    with pytest.raises(ConfigError, match="d: expected"):
        solref_solimp(1e4, 0.0, 0.4, d=1.0)
    with pytest.raises(ConfigError, match="direct form"):
        kelvin_voigt_from_solref([0.02, 1.0], solimp, 0.4)
    with pytest.raises(ConfigError, match="d_min = d_max"):
        kelvin_voigt_from_solref(solref, [0.9, 0.95, 0.001, 0.5, 2], 0.4)


def test_regulariser_uses_the_compiled_constant_not_the_pose(robot):
    """efc_R = (1 − d)/d · A with A = body_invweight0 (computed at qpos0) at any pose, and MuJoCo's
    K, B are S/d², D/d: the statements the mapping rests on."""
    for q in (robot.q_home, PANDA_Q_OTHER):
        mm = _model(robot, q, 1e4, 30.0, depth=1e-3)
        mm.set_state(q, np.zeros(robot.nq))
        assert mm.data.nefc == 1
        A, d = mm.contact_diag_approx("table"), mm.impedance
        assert mm.data.efc_R[0] == pytest.approx((1 - d) / d * A, rel=1e-12)
        solref = mm.model.pair_solref[0]
        K, B, imp = mm.data.efc_KBIP[0, :3]
        assert (K, B, imp) == pytest.approx((-solref[0] / d**2, -solref[1] / d, d), rel=1e-12)


def _press(robot, q0, k, force, T=3.0):
    """Hold the Panda against the plane with τ = h + J_Eᵀ F n + K_q (q0 − q) − D_q q̇ (all from
    MuJoCo) for T [s]; returns (MujocoModel, measured h, δ [m] and δ̇ [m/s] from Pinocchio at
    MuJoCo's q, q̇)."""
    mm = _model(robot, q0, k, 2.0 * np.sqrt(k * 4.0))
    m, d = mm.model, mm.data
    d.qpos[:] = q0
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(int(T / m.opt.timestep)):
        mujoco.mj_forward(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, mm.site_id)
        d.qfrc_applied[:] = d.qfrc_bias + jacp.T @ (force * DOWN) + 100.0 * (q0 - d.qpos) - 10.0 * d.qvel
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    fs = robot.state(np.array(d.qpos), np.array(d.qvel), ["ee"]).frames["ee"]
    delta = float(DOWN @ (fs.p - mm.planes[0].point))
    return mm, mm.contact_wrench(), delta, float(DOWN @ fs.v[:3])


@pytest.mark.parametrize("k", [1e4, 1e5])
@pytest.mark.parametrize("pose", ["home", "other"])
def test_static_press_gives_the_requested_stiffness(robot, k, pose):
    """A press of 10 N held for 3 s: f_n / δ = k within 1e-5 (measured ≤ 1e-7: the residual creep's c δ̇ and
    m_R δ̈), at two poses of different apparent mass
    (A is the model's constant, so the mapping does not depend on the pose)."""
    q0 = robot.q_home if pose == "home" else PANDA_Q_OTHER
    mm, h, delta, delta_dot = _press(robot, q0, k, force=10.0)
    f_n = float(DOWN @ h[:3])
    assert 9.0 < f_n < 11.0 and delta > 0
    assert f_n / delta == pytest.approx(k, rel=1e-5)
    np.testing.assert_allclose(h[:3], f_n * DOWN, atol=1e-9)


@pytest.mark.parametrize("k, c", [(1e4, 30.0), (1e5, 600.0)])
def test_damping_maps_to_a_velocity_proportional_force(robot, k, c):
    """The tool translating into the plane at δ̇ with no constraint acceleration (MuJoCo's
    inverse dynamics at q̈ = 0: the constraint acceleration is J q̈): f = k δ + c δ̇ to 1e-9."""
    q = PANDA_Q_OTHER
    depth = 1e-3
    mm = _model(robot, q, k, c, depth=depth)
    J = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].J
    for rate in (0.01, -0.005):
        qd = np.linalg.pinv(J) @ np.r_[rate * DOWN, np.zeros(3)]  # a pure translation along n
        mm.set_state(q, qd)
        mm.data.qacc[:] = 0.0
        mujoco.mj_inverse(mm.model, mm.data)
        f_n = float(DOWN @ mm.contact_wrench()[:3])
        assert f_n == pytest.approx(k * depth + c * rate, rel=1e-9)


def test_a_moving_plane_keeps_the_law_with_its_velocity_in_the_damping(robot):
    """A plane moving along its normal at ṡ = −0.02 m/s (toward the robot; a Ramp s(t)), the
    tool translating at nᵀṗ, MuJoCo's inverse dynamics at q̈ = 0: f = k (nᵀ(p − point) − s(t))
    + c (nᵀṗ − ṡ), the PlaneContact law, to 1e-9, at three times and tool speeds. Without the
    mocap body's shift (c/k) ṡ (eq. 5) the force would miss c ṡ = −0.6 N."""
    from forcecontrol.profiles import Ramp

    q, k, c, rate = PANDA_Q_OTHER, 1e4, 30.0, -0.02
    fs = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"]
    plane = MujocoPlane("table", DOWN, fs.p - 1e-3 * DOWN, k, c, motion=Ramp(rate=rate))
    mm = MujocoModel(robot, "ee", [plane])
    assert mm.contact_diag_approx("table") == pytest.approx(mm.model.body_invweight0[mm.body_id, 0])  # mocap: 0
    for t, v in ((0.05, 0.0), (0.1, 0.01), (0.2, -0.005)):
        qd = np.linalg.pinv(fs.J) @ np.r_[v * DOWN, np.zeros(3)]
        mm.set_time(t)
        mm.set_state(q, qd)
        mm.data.qacc[:] = 0.0
        mujoco.mj_inverse(mm.model, mm.data)
        delta = 1e-3 - rate * t
        assert mm.penetration("table") == pytest.approx(delta, abs=1e-15)
        assert float(DOWN @ mm.contact_wrench()[:3]) == pytest.approx(k * delta + c * (v - rate), rel=1e-9)


@pytest.mark.parametrize("d", [0.9, 0.01])
def test_soft_contact_adds_the_mass_m_R(robot, d):
    """In contact at rest, gravity compensated and no push, MuJoCo's forward dynamics give
    (1/(J M⁻¹ Jᵀ) + m_R) δ̈ = −k δ with m_R = d/((1 − d) A), to 1e-9: the Kelvin–Voigt contact's
    dynamics with an added mass (39 kg at d = 0.9 on the Panda, 0.04 kg at d = 0.01)."""
    q, k, depth = PANDA_Q_OTHER, 1e4, 1e-3
    mm = _model(robot, q, k, depth=depth, impedance=d)
    s = robot.state(q, np.zeros(robot.nq), ["ee"])
    J = s.frames["ee"].J[:3]
    A_t = DOWN @ J @ np.linalg.solve(s.M, J.T) @ DOWN
    mm.data.qfrc_applied[:] = s.tau_bias
    mm.set_state(q, np.zeros(robot.nq))
    delta_ddot = DOWN @ J @ mm.data.qacc
    m_R = mm.added_mass("table")
    assert m_R == pytest.approx(d / ((1 - d) * mm.contact_diag_approx("table")))
    assert delta_ddot == pytest.approx(-k * depth / (1 / A_t + m_R), rel=1e-9)
    f_n = DOWN @ mm.contact_wrench()[:3]
    assert f_n == pytest.approx(k * depth + m_R * delta_ddot, rel=1e-9)


def test_from_plane_contact_and_unsupported_laws():
    pc = PlaneContact("wall", "ee", DOWN, [0.3, 0.0, 0.4], KelvinVoigt(2e4, 50.0))
    mp = MujocoPlane.from_contact(pc)
    assert (mp.k, mp.c, mp.mu) == (2e4, 50.0, None)
    np.testing.assert_allclose(mp.normal, DOWN)
    with pytest.raises(ConfigError, match="wall.law"):
        MujocoPlane.from_contact(PlaneContact("wall", "ee", DOWN, [0, 0, 0], HuntCrossley(1e5, 0.2, 1.5)))


# -- the contact wrench ---------------------------------------------------------------------------------
def test_contact_wrench_sign_and_frame(robot):
    """A tilted plane, friction μ = 0.5, the tool sliding tangentially inside the cone: the force
    the robot exerts pushes INTO the environment (along n, k δ) and drags it along the sliding
    velocity (c_t v_t); the moment is about the tool origin, the contact point lying ρ − δ/2
    along n from it."""
    q = robot.q_home
    n = np.array([0.3, 0.0, -1.0]) / np.hypot(0.3, 1.0)
    depth, k = 1e-3, 1e4
    c_t = 1e3
    mm = _model(robot, q, k, 0.0, normal=n, depth=depth, mu=0.5, c_t=c_t)
    J = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].J
    t = np.cross(n, [0.0, 1.0, 0.0])
    t /= np.linalg.norm(t)
    v_t = 1e-3 * t
    mm.set_state(q, np.linalg.pinv(J) @ np.r_[v_t, np.zeros(3)])
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    h = mm.contact_wrench()
    f_n = float(n @ h[:3])
    f_t = h[:3] - f_n * n
    assert f_n == pytest.approx(k * depth, rel=1e-9)
    np.testing.assert_allclose(f_t, c_t * v_t, atol=1e-9 * f_n)  # 1 N < μ f_n = 5 N: inside the cone
    lever = (mm.tool_radius - depth / 2) * n
    np.testing.assert_allclose(h[3:], np.cross(lever, h[:3]), atol=1e-12)
    assert np.linalg.norm(h[3:]) > 0.0  # friction at the sphere's surface has a moment


def test_bad_inputs_name_their_field(robot):
    with pytest.raises(ConfigError, match="impedance"):
        MujocoModel(robot, "ee", impedance=1.0)
    with pytest.raises(ConfigError, match="ee"):
        MujocoModel(robot, "no_such_frame")
    with pytest.raises(ConfigError, match="distinct names"):
        MujocoModel(robot, "ee", [MujocoPlane("a", DOWN, [0, 0, 0], 1e4)] * 2)
    with pytest.raises(ConfigError, match="a.stick_damping"):
        MujocoPlane("a", DOWN, [0, 0, 0], 1e4, 0.0, mu=0.5)
    with pytest.raises(ConfigError, match="a.k"):
        MujocoPlane("a", DOWN, [0, 0, 0], -1.0)
    with pytest.raises(ConfigError, match="plane: expected one of"):
        MujocoModel(robot, "ee").plane_law("a")
    with pytest.raises(ModelError, match="scaled_inertia"):
        MujocoModel(robot.scaled_inertia(2.0), "ee")


@pytest.mark.parametrize("impratio, v", [(1.0, 0.01), (1.0, 0.1), (100.0, 0.1)])
def test_sliding_on_the_soft_elliptic_cone_raises_the_normal_force(robot, impratio, v):
    """Beyond the cone (c_t v > μ k δ), MuJoCo's inverse dynamics project (k δ, c_t v) onto the
    cone: f_n = (k δ + (μ/ι) c_t v)/(1 + μ²/ι), f_t = μ f_n, to 1e-9 (ι = impratio) — a normal
    force that grows with the sliding speed (12 N and 48 N for k δ = 10 N at ι = 1), which
    Coulomb's law does not have, and whose excess falls as 1/ι (10.40 N at ι = 100)."""
    q, k, depth, mu, c_t = robot.q_home, 1e4, 1e-3, 0.5, 1e3
    mm = _model(robot, q, k, depth=depth, mu=mu, c_t=c_t, impratio=impratio)
    J = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].J
    mm.set_state(q, np.linalg.pinv(J) @ np.r_[v, 0.0, 0.0, 0.0, 0.0, 0.0])
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    h = mm.contact_wrench()
    f_n = float(DOWN @ h[:3])
    assert f_n == pytest.approx((k * depth + mu / impratio * c_t * v) / (1 + mu**2 / impratio), rel=1e-9)
    assert h[0] == pytest.approx(mu * f_n, rel=1e-9)


@pytest.mark.parametrize("v", [0.005, 0.015, 0.05])
def test_the_stick_slope_mu_f_n_over_v_reg_is_the_projects_regularised_coulomb(robot, v):
    """With c_t = μ k δ / v_reg (what MujocoPlant sets each step) and the default impratio of
    a model with friction (100): inside the band (v < v_reg = 0.02 m/s) f_t = μ f_n v/v_reg and
    f_n = k δ, the project's Coulomb law, to 1e-9; beyond it f_t = μ f_n with f_n above k δ
    by (μ²/ι)(v/v_reg − 1) k δ/(1 + μ²/ι) (0.13 % at 2.5 v_reg), the closed form to 1e-9."""
    from forcecontrol.environments.friction import Coulomb

    q, k, depth, mu, v_reg = robot.q_home, 1e4, 1e-3, 0.3, 0.02
    mm = _model(robot, q, k, depth=depth, mu=mu, c_t=1.0)
    iota = mm.model.opt.impratio
    assert iota == 100.0
    mm.set_stick_damping("table", mu * k * depth / v_reg)
    J = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].J
    mm.set_state(q, np.linalg.pinv(J) @ np.r_[v, 0.0, 0.0, 0.0, 0.0, 0.0])
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    h = mm.contact_wrench()
    f_n = float(DOWN @ h[:3])
    if v < v_reg:
        assert f_n == pytest.approx(k * depth, rel=1e-9)
        ours = Coulomb(mu=mu, v_reg=v_reg).force(np.array([v, 0.0, 0.0]), k * depth)
        np.testing.assert_allclose(h[:3] - f_n * DOWN, ours, rtol=0, atol=1e-9)
    else:
        assert f_n == pytest.approx(k * depth * (1 + mu**2 / iota * v / v_reg) / (1 + mu**2 / iota), rel=1e-9)
        assert h[0] == pytest.approx(mu * f_n, rel=1e-9)


def test_mujocos_friction_acts_at_the_contact_point_so_a_turning_tool_slips(robot):
    """MuJoCo's friction acts at its contact point, (ρ − δ/2) n from the tool origin, so its
    slip velocity is ṗ + ω × (ρ − δ/2) n, where PlaneContact's v_t = P ṗ leaves the turn out.
    The tool turning at ω = 1 rad/s about x with ṗ = 0, 1 mm into the plane (f_n = 10 N), with
    the stick slope c_t = μ f_n/v_reg (μ = 0.3, v_reg = 0.02 m/s), inverse dynamics: F_t =
    c_t ω × (ρ − δ/2) n to 1e-9 N (0.225 N, 7.5 % of μ f_n; ours is 0)."""
    q, k, depth, mu, v_reg = robot.q_home, 1e4, 1e-3, 0.3, 0.02
    mm = _model(robot, q, k, depth=depth, mu=mu, c_t=1.0)
    c_t = mu * k * depth / v_reg
    mm.set_stick_damping("table", c_t)
    J = robot.state(q, np.zeros(robot.nq), ["ee"]).frames["ee"].J
    omega = np.array([1.0, 0.0, 0.0])
    mm.set_state(q, np.linalg.pinv(J) @ np.r_[0.0, 0.0, 0.0, omega])
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    h = mm.contact_wrench()
    f_n = float(DOWN @ h[:3])
    assert f_n == pytest.approx(k * depth, rel=1e-9)
    expected = c_t * np.cross(omega, (mm.tool_radius - depth / 2.0) * DOWN)
    assert np.linalg.norm(expected) > 0.2
    np.testing.assert_allclose(h[:3] - f_n * DOWN, expected, rtol=0, atol=1e-9)


# -- the wrist force/torque sensor from MuJoCo's site sensors ----------------------------------------
def _project_sensor_reading(robot, S, h_W, R_WS):
    """The project's sensor (sim.sensors.ForceSensor with the tool beyond panda_link8 read from
    the robot model): h in W from the contact wrench h_W about S's origin."""
    from forcecontrol.sensing.tool import tool_from_model
    from forcecontrol.sim.sensors import ForceSensor, ForceSensorSpec

    spec = ForceSensorSpec("ft", S, tool=tool_from_model(robot, "panda_link8", S))
    return ForceSensor(spec, 1e-3, np.random.default_rng(0), robot.gravity).measure(h_W, R_WS)


@pytest.mark.parametrize("q", [None, PANDA_Q_OTHER], ids=["home", "other"])
def test_site_sensor_at_rest_reads_the_tools_weight(robot, q):
    """In free space at rest (τ = h, so q̈ = 0), MuJoCo's force/torque site sensor at the
    TCP, on the hand beyond the flange panda_link8, converted to the project's convention
    (MujocoModel.ft_reading, then back to W), is the project's sensor's reading of the tool's
    weight (0.73 kg, its centre of mass from the model; eq. 1 of sensing.tool) to 1e-9 N and
    N m, at two orientations of the hand (measured 2e-15)."""
    from forcecontrol.sim.sensors import wrench_from_reading

    q = robot.q_home if q is None else q
    mm = MujocoModel(robot, "panda_hand_tcp", ft_mount="panda_link8")
    mm.data.qfrc_applied[:] = robot.state(q, np.zeros(robot.nq)).tau_bias
    mm.set_state(q, np.zeros(robot.nq))
    assert np.abs(mm.data.qacc).max() < 1e-9
    p_S, R_WS = mm.ft_pose()
    fs = robot.state(q, np.zeros(robot.nq), ["panda_hand_tcp"]).frames["panda_hand_tcp"]
    np.testing.assert_allclose(p_S, fs.p, atol=1e-12)
    np.testing.assert_allclose(R_WS, fs.R, atol=1e-12)
    ours = _project_sensor_reading(robot, "panda_hand_tcp", np.zeros(6), R_WS)
    assert np.linalg.norm(ours[:3]) == pytest.approx(0.73 * 9.81, rel=1e-12)
    np.testing.assert_allclose(wrench_from_reading(mm.ft_reading(), R_WS), ours, rtol=0, atol=1e-9)


@pytest.mark.parametrize("S", ["panda_link8", "panda_hand_tcp"])
def test_site_sensor_in_a_static_press_reads_the_contact_and_the_tool(robot, S):
    """The Panda held 2 s against a plane (10 N, k = 1e4 N/m; contact at the frame ``ee`` on
    the hand, the tool unfused): MuJoCo's site sensor at S (the flange or the TCP) is the
    project's sensor's reading of the contact wrench carried to S plus the tool's weight
    to 2e-4 N and N m (measured 4.4e-5: the tool's inertial load, 0.73 kg times the press's
    residual settling, which the project's sensor neglects); the contact still gives k."""
    from forcecontrol.sim.sensors import wrench_from_reading

    q0, k = PANDA_Q_OTHER, 1e4
    p = robot.state(q0, np.zeros(robot.nq), ["ee"]).frames["ee"].p
    mm = MujocoModel(robot, "ee", [MujocoPlane("table", DOWN, p, k, 400.0)], ft_mount="panda_link8", ft_frame=S)
    m, d = mm.model, mm.data
    d.qpos[:] = q0
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(2000):
        mujoco.mj_forward(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, mm.site_id)
        d.qfrc_applied[:] = d.qfrc_bias + jacp.T @ (10.0 * DOWN) + 100.0 * (q0 - d.qpos) - 10.0 * d.qvel
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    h = mm.contact_wrench("table")
    assert float(DOWN @ h[:3]) / mm.penetration("table") == pytest.approx(k, rel=1e-3)
    p_S, R_WS = mm.ft_pose()
    h_S = np.r_[h[:3], h[3:] + np.cross(mm.tool_pose()[0] - p_S, h[:3])]  # the moment about S's origin
    ours = _project_sensor_reading(robot, S, h_S, R_WS)
    assert np.linalg.norm(ours[:3] - h[:3]) == pytest.approx(0.73 * 9.81, rel=1e-12)  # the contact and the weight
    np.testing.assert_allclose(wrench_from_reading(mm.ft_reading(), R_WS), ours, rtol=0, atol=2e-4)


def test_site_sensor_needs_a_tool_beyond_the_mount(robot):
    with pytest.raises(ConfigError, match=r"^ft_mount: expected a link of robot"):
        MujocoModel(robot, "ee", ft_mount="flange")
    with pytest.raises(ConfigError, match=r"^tool_frame: expected a frame on the tool beyond ft_mount"):
        MujocoModel(robot, "panda_link6", ft_mount="panda_link8", ft_frame="panda_hand_tcp")
    with pytest.raises(ConfigError, match=r"^ft_frame: expected a frame on the tool beyond 'panda_link8'"):
        MujocoModel(robot, "ee", ft_mount="panda_link8", ft_frame="panda_link6")
    with pytest.raises(ConfigError, match=r"^ft_mount: this model has no force/torque sensor"):
        MujocoModel(robot, "ee").ft_reading()

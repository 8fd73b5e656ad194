"""The project's 6-D elastic environment (LinearElasticContact) on MuJoCo: its wrench from
MuJoCo's own kinematics, applied as an external wrench (sim.mujoco_elastic).

Independent truth: the law f = K (p − x_o), μ = K_o log(R R_oᵀ) evaluated at Pinocchio's pose
of the joints MuJoCo reached; the statics Jᵀ h = M ω² (q₀ − q) of a joint spring holding the arm
against it; the project's Plant integrating the same equations with the same scheme; why MuJoCo
has no constraint for it (one solref per weld, scaled per row by its diagApprox).
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from forcecontrol.environments import LinearElasticContact  # noqa: E402
from forcecontrol.errors import ConfigError  # noqa: E402
from forcecontrol.robots.builtin import panda  # noqa: E402
from forcecontrol.sim import Plant  # noqa: E402
from forcecontrol.sim.mujoco_plant import MujocoPlant  # noqa: E402
from forcecontrol.spatial import axis_angle_to_matrix, log_so3  # noqa: E402

TCP = "panda_hand_tcp"


@pytest.fixture(scope="module")
def robot():
    return panda()


def _rot(axis, angle):
    return axis_angle_to_matrix(np.asarray(axis, dtype=float) / np.linalg.norm(axis), angle)


def _environment(robot) -> LinearElasticContact:
    """An anisotropic, rank-deficient spring at the TCP, stretched at the home pose: K with
    eigenvalues (3000, 1000, 0) N/m about tilted axes, K_o with (20, 5, 0) N m/rad about others,
    its rest 6 mm off the TCP and turned 0.03 rad from it."""
    fs = robot.state(robot.q_home, np.zeros(robot.nq), [TCP]).frames[TCP]
    U, V = _rot([1, 2, 3], 0.7), _rot([-2, 1, 0.5], 1.1)
    K = U @ np.diag([3000.0, 1000.0, 0.0]) @ U.T
    K_o = V @ np.diag([20.0, 5.0, 0.0]) @ V.T
    return LinearElasticContact("spring", TCP, K=K, x_o=fs.p + np.array([0.004, -0.003, 0.0035]),
                                K_o=K_o, R_o=_rot([0.3, -1, 0.2], 0.03) @ fs.R)


def test_a_static_hold_against_an_anisotropic_spring_gives_our_plants_wrench_and_the_statics(robot):
    """The Panda held by a joint spring τ = h(q, q̇) + M(q) (ω² (q₀ − q) − 2 ω q̇) (ω = 30 rad/s,
    each plant's own M and h) against the spring of :func:`_environment`, 1.5 s at 1 ms on MujocoPlant
    and on the project's Plant, both semi-implicit Euler from the same state:

    - along the run MuJoCo's wrench is ours to 1e-9 N and N m (the same law on two independent
      kinematics and integrators; measured 3e-12);
    - at the end it is the law at Pinocchio's pose of MuJoCo's joints to 1e-12 (MuJoCo's site
      is Pinocchio's frame), f lies in R(K) and μ in R(K_o) (the null directions push nothing),
      and the statics Jᵀ h = M(q) ω² (q₀ − q) hold to 1e-6 N m (the residual settling, q̇ < 1e-6)."""
    env = _environment(robot)
    ours = Plant(robot, [env])
    mp = MujocoPlant(Plant(robot, [env]))
    dt, omega, q0 = 1e-3, 30.0, robot.q_home
    for p in (ours, mp):
        p.set_step(dt, "semi-implicit-euler")
        p.reset()
    states = [(q0.copy(), np.zeros(robot.nq)), (q0.copy(), np.zeros(robot.nq))]
    worst = 0.0
    for k in range(1500):
        h = []
        for i, p in enumerate((ours, mp)):
            q, qd = states[i]
            terms = p.terms(q, qd, k * dt)
            h.append(terms.wrenches[0])
            tau = terms.state.tau_bias + terms.state.M @ (omega**2 * (q0 - q) - 2.0 * omega * qd)
            states[i] = p.step("semi-implicit-euler", q, qd, k * dt, dt, tau)
        worst = max(worst, float(np.abs(h[0] - h[1]).max()))
    assert worst < 1e-9
    q, qd = states[1]
    assert np.abs(qd).max() < 1e-6
    h_mj = mp.terms(q, qd, 1.5).wrenches[0]
    fs = robot.state(q, qd, [TCP]).frames[TCP]
    law = np.r_[env.K @ (fs.p - env.x_o), env.K_o @ log_so3(fs.R @ env.R_o.T)]
    np.testing.assert_allclose(h_mj, law, rtol=0, atol=1e-12)
    assert np.linalg.norm(h_mj[:3]) > 1.0 and np.linalg.norm(h_mj[3:]) > 0.05  # a real press, both parts
    for M, part in ((env.K, h_mj[:3]), (env.K_o, h_mj[3:])):
        w, U = np.linalg.eigh(M)
        assert abs(float(U[:, 0] @ part)) < 1e-12 * np.linalg.norm(part) + 1e-15  # nothing along N(K)
    np.testing.assert_allclose(fs.J.T @ h_mj, robot.state(q, qd).M @ (omega**2 * (q0 - q)), rtol=0, atol=1e-6)


def test_the_wrist_site_sensor_feels_the_elastic_wrench(robot):
    """At a deflected pose held at rest (τ = h + Jᵀ h_env, MuJoCo's q̈ = 0 to 1e-9), MuJoCo's
    force/torque site sensor at the TCP beyond panda_link8 reads the project's sensor of the
    spring's wrench plus the tool's weight (0.73 kg) to 1e-9 N and N m: the wrench applied as
    xfrc_applied is an external force on the hand, which the cut feels."""
    from forcecontrol.sensing.tool import tool_from_model
    from forcecontrol.sim.sensors import ForceSensor, ForceSensorSpec, wrench_from_reading

    env = _environment(robot)
    mp = MujocoPlant(Plant(robot, [env]), ft_mount="panda_link8")
    q = robot.q_home + np.linspace(0.02, -0.03, robot.nq)
    terms = mp.terms(q, np.zeros(robot.nq), 0.0)
    h = terms.wrenches[0]
    assert np.linalg.norm(h[:3]) > 5.0
    J = terms.state.frames[TCP].J
    qdd, _ = mp.solve(terms, terms.state.tau_bias + J.T @ h)
    assert np.abs(qdd).max() < 1e-9
    _, R_WS = mp.model.ft_pose()
    spec = ForceSensorSpec("ft", TCP, tool=tool_from_model(robot, "panda_link8", TCP))
    project = ForceSensor(spec, 1e-3, np.random.default_rng(0), robot.gravity).measure(h, R_WS)
    np.testing.assert_allclose(wrench_from_reading(mp.ft_reading(), R_WS), project, rtol=0, atol=1e-9)


def test_rk4_with_an_elastic_contact_is_refused(robot):
    mp = MujocoPlant(Plant(robot, [_environment(robot)]))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express a LinearElasticContact \(spring\) "
                                          r"with sim\.integrator=rk4"):
        mp.set_step(1e-3, "rk4")


def test_a_weld_has_one_solref_for_its_six_rows_scaled_by_each_rows_diag_approx():
    """Why the spring is not a MuJoCo constraint: a weld's six rows share one solref, and each
    row's regulariser is R = (1 − d)/d · A_row with A_row the body's translational invweight0 on
    the position rows and its rotational one on the orientation rows, so its stiffness
    S/((1 − d) A_row) is one isotropic value per part (their ratio fixed by the body), never an
    anisotropic or rank-deficient K."""
    xml = """<mujoco><option gravity="0 0 0"/><worldbody><body name="b"><joint type="free"/>
    <geom type="box" size="0.1 0.2 0.05" mass="2"/></body></worldbody>
    <equality><weld body1="b" solref="-1000 -10" solimp="0.5 0.5 0.001 0.5 2"/></equality></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:3] = [0.01, 0.0, 0.0]
    mujoco.mj_forward(m, d)
    assert m.eq_solref.shape == (1, 2) and d.nefc == 6
    A = np.array(d.efc_diagA if hasattr(d, "efc_diagA") else d.efc_diagApprox)
    np.testing.assert_allclose(A[:3], m.body_invweight0[1, 0], rtol=1e-12)
    np.testing.assert_allclose(A[3:], m.body_invweight0[1, 1], rtol=1e-12)
    np.testing.assert_allclose(d.efc_R, (1 - 0.5) / 0.5 * A, rtol=1e-12)
    assert abs(A[3] / A[0] - 1.0) > 10.0  # the rotational rows' stiffness is another, not a free choice


# -- the rigid PlaneConstraint: a stiff tendon equality ---------------------------------------------
@pytest.mark.parametrize("F", [3.0, -3.0], ids=["pushing", "pulling"])
def test_a_plane_constraint_holds_both_ways_giving_its_stated_soft_give(F):
    """A 2 kg axis pushed along the plane's normal by a constant F, held by a PlaneConstraint
    (both signs: the constraint is bilateral): after 0.5 s at 1 ms MuJoCo's λ = −F to 1e-4 N and
    its violation Φ = F (1 − d) A timeconst² (the equality's steady give, 6e-8 m; A = 1/m) to
    1e-10 m. Measured: 5.8e-5 N and 1.3e-11 m, the rounding of the tendon's length L ≈ 1e6 m
    (ε L = 2e-10 m; with the anchor 1e3 m away the error is 5.7e-8 N)."""
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.robots.linear_axis import LinearAxis
    from forcecontrol.sim.mujoco_constraint import CONSTRAINT_IMPEDANCE, TIMECONST_STEPS

    n = np.array([0.0, 0.0, 1.0])
    axis = LinearAxis(2.0, 0.0, axis=n, gravity=(0.0, 0.0, 0.0))
    mp = MujocoPlant(Plant(axis, constraints=[PlaneConstraint("plate", "tip", n)]))
    dt = 1e-3
    mp.set_step(dt, "semi-implicit-euler")
    mp.reset()
    q, qd = np.zeros(1), np.zeros(1)
    for k in range(500):
        q, qd = mp.step("semi-implicit-euler", q, qd, k * dt, dt, np.array([F]))
    terms = mp.terms(q, qd, 0.5)
    _, lam = mp.solve(terms, np.array([F]))
    assert lam[0] == pytest.approx(-F, abs=1e-4)
    give = F * (1.0 - CONSTRAINT_IMPEDANCE) * 0.5 * (TIMECONST_STEPS * dt) ** 2
    assert terms.phi[0] == pytest.approx(give, abs=1e-10)
    assert mp.constraint_wrenches(terms, lam)[0, 2] == pytest.approx(F, abs=1e-4)  # what the axis exerts


def _axis_on_a_moving_plate(on_mujoco: bool, F: float = 3.0, dt: float = 1e-3, steps: int = 500) -> np.ndarray:
    """λ [N] along a run of a 2 kg axis pushed by F [N] against a PlaneConstraint plate moving
    as s(t) = 0.05 sin(π t) m, from Φ = 0 moving with the plate (q̇ = ṡ(0)), on our plant or
    on MuJoCo (semi-implicit Euler at dt [s])."""
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.profiles import Sine
    from forcecontrol.robots.linear_axis import LinearAxis

    n = np.array([0.0, 0.0, 1.0])
    axis = LinearAxis(2.0, 0.0, axis=n, gravity=(0.0, 0.0, 0.0))
    plant = Plant(axis, constraints=[PlaneConstraint("plate", "tip", n, motion=Sine(0.05, 0.5))])
    p = MujocoPlant(plant) if on_mujoco else plant
    p.set_step(dt, "semi-implicit-euler")
    p.reset()
    q, qd = np.zeros(1), np.array([0.05 * np.pi])
    lam = np.empty(steps)
    for k in range(steps):
        terms = p.terms(q, qd, k * dt)
        lam[k] = p.solve(terms, np.array([F]))[1][0]
        q, qd = p.step("semi-implicit-euler", q, qd, k * dt, dt, np.array([F]), first=terms)
    return lam


def test_a_moving_plane_constraint_gives_our_force_through_the_anchors_shift(monkeypatch):
    """The plate of :func:`_axis_on_a_moving_plate` (λ = m s̈ − F, from −3 N to −3.99 N), 0.5 s:
    MuJoCo's λ is ours to 2e-3 N after the first 5 ms (measured 1.7e-3 N at 5 ms, the start's
    transient, 2e-4 N from 20 ms). The anchor's shift s_M = s + 2 timeconst ṡ + d timeconst² s̈
    makes MuJoCo's reference the moving plane's; with the anchor at s itself (shift 0, the
    witness) MuJoCo's row sees the plate's motion as a violation and λ is 25 N off."""
    from forcecontrol.sim import mujoco_constraint as mc

    ours = _axis_on_a_moving_plate(False)
    assert np.ptp(ours) > 0.9  # the plate's acceleration is felt
    assert np.abs(_axis_on_a_moving_plate(True) - ours)[5:].max() < 2e-3

    def unshifted(self, t):
        for c, foot, (_, _, mocap) in zip(self.constraints, self._feet, self._ids):
            self.model.data.mocap_pos[mocap] = foot + (float(c.motion(float(t))[0]) - mc.ANCHOR_DISTANCE) * c.normal

    monkeypatch.setattr(mc.MujocoPlaneConstraints, "set_time", unshifted)
    assert np.abs(_axis_on_a_moving_plate(True) - ours)[5:].max() > 10.0


def test_ohkami_wall_on_mujoco_gives_our_constraint_force_less_the_soft_rows_share():
    """ohkami-2link-lqr's arm pressing its wall (λ0 = 6 N, the LQR bringing λ from 5.5 N; the fast
    design of its study, Q = diag(1e4, 1, 100), R = 1e-3, whose λ swings by several newtons on the
    way), 0.1 s on both plants. MuJoCo's own A of the tendon row, computed at the zero pose (the arm stretched
    along the wall's normal), is 0; the plant sets it to the row's mobility at the first state
    (0.688 1/kg). At the first sample, the arm at rest on the wall under the torque that holds
    5.5 N, MuJoCo's row gives d λ: short of ours by exactly 1 − d = 1 % (its regulariser's share,
    R/(A + R) with R = (1 − d)/d · A; to 1e-5), then within 0.5 % (measured 0.29 %); at the end
    Φ = −λ (1 − d) A timeconst², the row's give (1.66e-7 m at 6 N), to 5e-9 m (the plane's
    curvature over the tip's travel along it)."""
    from forcecontrol.scenarios import get_scenario
    from forcecontrol.sim.mujoco_plant import plant_for
    from forcecontrol.sim.simulate import simulate

    from forcecontrol.scenarios import apply_overrides

    fast = apply_overrides(get_scenario("ohkami-2link-lqr"), {"Q_y": 1e4, "Q_z": 100.0, "R": 1e-3})
    runs = []
    for choice in ("forcecontrol", "mujoco"):
        setup = fast.build()
        setup.duration = 0.1
        setup.plant = plant_for(setup.plant, choice)  # type: ignore[assignment]
        if choice == "mujoco":
            assert setup.plant.model.model.tendon_invweight0[0] == 0.0  # type: ignore[attr-defined]
        runs.append(simulate(setup))
        if choice == "mujoco":
            A = setup.plant._rigid.diag_approx(0)  # type: ignore[attr-defined]
            timeconst = setup.plant._rigid.timeconst  # type: ignore[attr-defined]
            assert 0.6 < A < 0.8
    lam = [-r["h_true_wall"][:, 0] for r in runs]
    assert np.abs(lam[0] - 6.0).max() > 2.0  # a transient, not a rest
    from forcecontrol.sim.mujoco_constraint import CONSTRAINT_IMPEDANCE

    rel = np.abs(lam[1] - lam[0]) / np.abs(lam[0])
    assert lam[1][0] == pytest.approx(CONSTRAINT_IMPEDANCE * lam[0][0], rel=1e-5)
    assert rel[1:].max() < 0.005
    give = (1.0 - CONSTRAINT_IMPEDANCE) * A * timeconst**2  # [m/N]
    assert runs[1]["phi_wall"][-1, 0] == pytest.approx(-give * lam[1][-1], abs=5e-9)


def _lqr_arm_on_mujoco(terms_first: bool, steps: int = 20, dt: float = 1e-3) -> np.ndarray:
    """(steps, 4) (q, q̇) of ohkami-2link-lqr's arm on MuJoCo from its start under its rest
    torque τ0, each step preceded by ``terms`` and ``solve``, except the first one when not
    ``terms_first``."""
    from forcecontrol.scenarios import get_scenario

    setup = get_scenario("ohkami-2link-lqr").build()
    mp = MujocoPlant(setup.plant)
    mp.set_step(dt, "semi-implicit-euler")
    mp.reset()
    q, qd, tau = setup.q0.copy(), setup.qd0.copy(), np.asarray(setup.tau0, dtype=float)
    out = np.empty((steps, 4))
    for k in range(steps):
        if terms_first or k > 0:
            mp.solve(mp.terms(q, qd, k * dt), tau)
        q, qd = mp.step("semi-implicit-euler", q, qd, k * dt, dt, tau)
        out[k] = np.r_[q, qd]
    return out


def test_a_step_before_any_terms_sets_the_constraints_first_state():
    """The constraint row's A and the anchor's foot are set at the run's first state by the
    first of ``terms`` and ``step`` after a reset: a run whose first call is ``step`` is the
    run whose first call is ``terms`` (to 1e-12; measured identical). Set only by ``terms``,
    the first step took MuJoCo's A = 0 of the zero pose (a hard row) and the second state's
    A and foot: 9e-5 off after one step."""
    np.testing.assert_allclose(_lqr_arm_on_mujoco(False), _lqr_arm_on_mujoco(True), rtol=0, atol=1e-12)


def test_a_plane_constraint_held_at_an_offset_does_not_move_and_runs_under_rk4():
    """A PlaneConstraint whose plate is held at s = 10 mm (``Hold(0.01)``) does not move: RK4
    is accepted (it is refused only for a plate in motion, below), and the 2 kg axis pushed by
    3 N stays on the plate at s, MuJoCo's λ = −F to 1e-4 N after 0.2 s and Φ the equality's
    steady give F (1 − d) A timeconst² to 1e-10 m (as on a plate at s = 0: above)."""
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.profiles import Hold
    from forcecontrol.robots.linear_axis import LinearAxis
    from forcecontrol.sim.mujoco_constraint import CONSTRAINT_IMPEDANCE, TIMECONST_STEPS

    n, F, dt = np.array([0.0, 0.0, 1.0]), 3.0, 1e-3
    axis = LinearAxis(2.0, 0.0, axis=n, gravity=(0.0, 0.0, 0.0))
    mp = MujocoPlant(Plant(axis, constraints=[PlaneConstraint("plate", "tip", n, motion=Hold(0.01))]))
    mp.set_step(dt, "rk4")
    mp.reset()
    q, qd = np.array([0.01]), np.zeros(1)
    for k in range(200):
        q, qd = mp.step("rk4", q, qd, k * dt, dt, np.array([F]))
    terms = mp.terms(q, qd, 0.2)
    _, lam = mp.solve(terms, np.array([F]))
    assert lam[0] == pytest.approx(-F, abs=1e-4)
    give = F * (1.0 - CONSTRAINT_IMPEDANCE) * 0.5 * (TIMECONST_STEPS * dt) ** 2
    assert terms.phi[0] == pytest.approx(give, abs=1e-10)


def test_plane_constraints_used_before_attach_say_what_to_call_first():
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.sim.mujoco_constraint import MujocoPlaneConstraints

    rigid = MujocoPlaneConstraints([PlaneConstraint("plate", "tip", [0.0, 0.0, 1.0])])
    with pytest.raises(RuntimeError, match=r"^MujocoPlaneConstraints\.set_time: call attach\(model, dt\) first"):
        rigid.set_time(0.0)
    with pytest.raises(RuntimeError, match=r"^MujocoPlaneConstraints\.multipliers: call attach"):
        rigid.multipliers()


def test_rk4_with_a_moving_plane_constraint_is_refused():
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.profiles import Sine
    from forcecontrol.robots.linear_axis import LinearAxis

    n = np.array([0.0, 0.0, 1.0])
    mp = MujocoPlant(Plant(LinearAxis(2.0, axis=n), constraints=[PlaneConstraint("plate", "tip", n, motion=Sine(0.01))]))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express a moving PlaneConstraint with "
                                          r"sim\.integrator=rk4"):
        mp.set_step(1e-3, "rk4")

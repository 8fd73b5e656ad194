"""MuJoCo behind ``simulate``: the MujocoPlant against the contact law it must express, against
the project's Plant in free motion, on the Panda demo, and its refusals.

Independent truth: the Kelvin–Voigt law (f_n/δ = k at rest), the project's Plant integrating
the same equations with the same scheme, the closed-form rest force of eq. 44 in series with
a contact of known stiffness (:func:`~forcecontrol.scenarios.demos.predicted_contact_force`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner

mujoco = pytest.importorskip("mujoco")

from forcecontrol.cli import main  # noqa: E402
from forcecontrol.environments import Coulomb, CoulombViscous, KelvinVoigt, PlaneContact  # noqa: E402
from forcecontrol.environments.normal_laws import HuntCrossley  # noqa: E402
from forcecontrol.errors import ConfigError  # noqa: E402
from forcecontrol.profiles import Ramp  # noqa: E402
from forcecontrol.robots.builtin import panda, puma560  # noqa: E402
from forcecontrol.scenarios import get_scenario  # noqa: E402
from forcecontrol.scenarios.demos import predicted_contact_force  # noqa: E402
from forcecontrol.sim import Plant  # noqa: E402
from forcecontrol.sensing.tool import ToolLoad, tool_from_model  # noqa: E402
from forcecontrol.sim.mujoco_model import MujocoModel, MujocoPlane  # noqa: E402
from forcecontrol.sim.mujoco_plant import MujocoPlant, plant_for, plant_metadata  # noqa: E402
from forcecontrol.sim.sensors import ForceSensorSpec  # noqa: E402
from forcecontrol.sim.simulate import simulate  # noqa: E402

TCP = "panda_hand_tcp"
DOWN = np.array([0.0, 0.0, -1.0])


@pytest.fixture(scope="module")
def robot():
    return panda()


def _table(robot, k, c=0.0, depth=0.0, **kwargs) -> PlaneContact:
    """A plane ``depth`` below the tool at the home pose (normal down, into the table)."""
    p = robot.frame_state(robot.q_home, np.zeros(robot.nq), TCP).p
    return PlaneContact("table", TCP, DOWN, p - depth * DOWN, KelvinVoigt(k, c), **kwargs)


# -- (1) a static press gives the contact's k ---------------------------------------------------------
@pytest.mark.parametrize("k", [1e4, 1e5])
def test_static_press_gives_the_contacts_stiffness(robot, k):
    """The Panda pushed down with 10 N by τ = g + J_vᵀ (10 N) n + K_q (q₀ − q) − D_q q̇ for 2 s
    on MujocoPlant: f_n/δ = k to 1e-6 (measured −2.8e-7 and −1.8e-9: c δ̇ of the residual
    creep), and f = (k δ + c δ̇) n, the project's PlaneContact law at MuJoCo's state, to 1e-7
    of f_n (measured 9e-9 and 1.5e-10)."""
    contact = _table(robot, k, 30.0)
    mp = MujocoPlant(Plant(robot, [contact]))
    dt = 1e-3
    mp.set_step(dt, "semi-implicit-euler")
    mp.reset()
    q, qd = robot.q_home.copy(), np.zeros(robot.nq)
    for i in range(2000):
        st = robot.state(q, qd, [TCP])
        tau = st.g + st.frames[TCP].J[:3].T @ (10.0 * DOWN) + 50.0 * (robot.q_home - q) - 5.0 * qd
        q, qd = mp.step("semi-implicit-euler", q, qd, i * dt, dt, tau)
    terms = mp.terms(q, qd, 2.0)
    fs = terms.state.frames[TCP]
    delta, _ = contact.penetration(fs.p, fs.v[:3], 2.0)
    f = terms.wrenches[0]
    f_n = float(f[:3] @ DOWN)
    assert 0.5e-4 < delta * (k / 1e4) < 2e-3  # pressed in: about 1 mm at 1e4 N/m
    assert f_n / delta == pytest.approx(k, rel=1e-6)
    np.testing.assert_allclose(f, contact.wrench(fs, 2.0), rtol=0, atol=1e-7 * f_n)


def _held_against(contact, mujoco_plant: bool, steps: int = 1000, dt: float = 1e-3):
    """The normal force [N] along a run of the Panda held at its home pose by
    τ = g + K_q (q₀ − q) − D_q q̇ with ``contact``, on the project's Plant or on MuJoCo."""
    robot = panda()
    plant = Plant(robot, [contact])
    if mujoco_plant:
        plant = MujocoPlant(plant)
    plant.set_step(dt, "semi-implicit-euler")
    plant.reset()
    q, qd = robot.q_home.copy(), np.zeros(robot.nq)
    force = np.empty(steps)
    for i in range(steps):
        terms = plant.terms(q, qd, i * dt)
        force[i] = terms.wrenches[0][:3] @ contact.normal
        tau = terms.state.g + 50.0 * (robot.q_home - q) - 5.0 * qd
        q, qd = plant.step("semi-implicit-euler", q, qd, i * dt, dt, tau)
    return force


def test_a_plane_moving_at_constant_velocity_presses_as_on_the_projects_plant(robot):
    """A plane through the tool at t = 0 moving into it at 2 cm/s (s(t) = −0.02 t: a Ramp
    against the normal; k = 1e4 N/m, c = 300 N s/m), the Panda held by a joint PD: the normal
    force on MuJoCo (the mocap plane, eq. 5 of MujocoModel.surface_shift) is the project's
    plant's to 1e-5 N over 0.5–1 s (measured 5.0e-7 N of the 1.7–3.3 N; the largest gap,
    6.9e-4 N, is at the first step, where MuJoCo's m_R δ̈ sees the torque zero), and to
    2e-3 N all along. Leaving out the shift (c/k) ṡ would be off by c ṡ = 6 N."""
    contact = _table(robot, 1e4, 300.0, motion=Ramp(rate=-0.02))  # against n = down: the table rises
    ours, theirs = _held_against(contact, False), _held_against(contact, True)
    assert 1.5 < ours[500] < ours[-1] < 3.5  # the force grows as the plane advances
    assert np.abs(theirs - ours)[500:].max() < 1e-5
    assert np.abs(theirs - ours).max() < 2e-3


def test_a_linear_axis_on_an_oscillating_surface_feels_the_projects_force():
    """ohkami-bode's testbed (a LinearAxis, J = 0.1535 kg, b = 16.78 N s/m, through its URDF
    twin) pushed with 20 N on a Kelvin–Voigt surface (k_e = 17 828 N/m, c = 5 N s/m) that
    oscillates along its normal, s(t) = −50 µm sin(600 t): over 0.2 s at 10 kHz the contact
    force (about 18.8 to 21.6 N) is the project's plant's to 1e-3 N (measured 2.5e-4 N after the first
    sample, 2.0e-3 N at it, where m_R δ̈ sees the torque zero). The residue is m_R nᵀẍ, the
    added mass (1e-4 J) on the axis's acceleration (MujocoModel.surface_shift)."""
    from forcecontrol.environments.normal_laws import KelvinVoigt as KV
    from forcecontrol.profiles import Sine
    from forcecontrol.robots.linear_axis import LinearAxis

    J, b, k_e = 0.15350247501735764, 16.782216830281687, 17828.4897
    surface = PlaneContact("surface", "tip", [1, 0, 0], [-20.0 / k_e, 0, 0], KV(k_e, 5.0),
                           motion=Sine(-5e-5, 600.0 / (2 * np.pi)))
    forces = []
    for on_mujoco in (False, True):
        plant = Plant(LinearAxis(J, b, compiled=False), [surface])  # no numba load for 1 dof
        plant = MujocoPlant(plant) if on_mujoco else plant
        dt = 1e-4
        plant.set_step(dt, "semi-implicit-euler")
        plant.reset()
        q, qd, f = np.zeros(1), np.zeros(1), np.empty(2000)
        for i in range(2000):
            f[i] = plant.terms(q, qd, i * dt).wrenches[0][0]
            q, qd = plant.step("semi-implicit-euler", q, qd, i * dt, dt, np.array([20.0]))
        forces.append(f)
    assert 18.0 < forces[0].min() and forces[0].max() < 22.0 and np.ptp(forces[0][1000:]) > 1.0
    assert np.abs(forces[1] - forces[0])[1:].max() < 1e-3
    assert np.abs(forces[1] - forces[0]).max() < 3e-3


# -- (2) free motion: the same joints as the project's plant ------------------------------------------
@pytest.mark.parametrize("make, integrator, atol", [(panda, "semi-implicit-euler", 1e-12), (panda, "rk4", 1e-12),
                                                     (puma560, "semi-implicit-euler", 1e-12)])
def test_open_loop_torques_give_the_same_joints_as_the_projects_plant(make, integrator, atol):
    """1 s at 1 ms under g(q) plus a seeded random torque sequence, joint stops off on both,
    no joint Coulomb friction: both plants integrate M q̈ + h = τ with the same scheme (the
    PUMA's joint viscous damping explicit in both); measured on the Panda 5.2e-14 rad (Euler)
    and 2.8e-14 rad (RK4) over a 5.1 rad swing, on the PUMA 1e-16 rad over 0.23 rad."""
    robot = make()
    ours = Plant(robot, joint_stops=False)
    theirs = MujocoPlant(Plant(robot, joint_stops=False))
    dt = 1e-3
    for p in (ours, theirs):
        p.set_step(dt, integrator)
        p.reset()
    rng = np.random.default_rng(17)
    q_a = q_b = robot.q_home.copy()
    qd_a = qd_b = np.zeros(robot.nq)
    swing = 0.0
    for i in range(1000):
        tau = robot.state(q_a, qd_a).g + rng.normal(0.0, 2.0, robot.nq)
        q_a, qd_a = ours.step(integrator, q_a, qd_a, i * dt, dt, tau)
        q_b, qd_b = theirs.step(integrator, q_b, qd_b, i * dt, dt, tau)
        swing = max(swing, float(np.abs(q_a - robot.q_home).max()))
    assert swing > 0.2  # the arm moved
    np.testing.assert_allclose(q_b, q_a, rtol=0, atol=atol)
    np.testing.assert_allclose(qd_b, qd_a, rtol=0, atol=100 * atol)


def test_a_joint_stop_acts_as_on_the_projects_plant(robot):
    """Joint 4 driven into its upper limit: MuJoCo's state is put back by the project's
    inelastic stop, the same q, q̇ and record as the project's plant."""
    ours, theirs = Plant(robot), MujocoPlant(Plant(robot))
    dt = 1e-3
    q0 = robot.q_home.copy()
    q0[3] = robot.q_limits[1][3] - 0.01
    qd0 = np.zeros(robot.nq)
    qd0[3] = 1.0  # toward the upper limit
    out = []
    for p in (ours, theirs):
        p.set_step(dt, "semi-implicit-euler")
        p.reset()
        q, qd = q0.copy(), qd0.copy()
        highest = -np.inf
        for i in range(50):
            q, qd = p.step("semi-implicit-euler", q, qd, i * dt, dt, np.zeros(robot.nq))
            highest = max(highest, q[3])
        out.append((q, qd, p.joint_limit_metadata(q[None, :]), highest))
    (qa, qda, ma, _), (qb, qdb, mb, highest) = out
    assert highest == robot.q_limits[1][3]  # reached, never passed
    assert mb["stop_engagements"][3] > 0 and mb["stop_engagements"] == ma["stop_engagements"]
    np.testing.assert_allclose(qb, qa, atol=1e-12)
    np.testing.assert_allclose(qdb, qda, atol=1e-10)


# -- (3) the demo on MuJoCo ---------------------------------------------------------------------------
def _demo(plant: str, duration: float = 1.5):
    sc = get_scenario("demo-impedance-panda")
    return dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, plant=plant, duration=duration))


def _rest_force(result, n) -> float:
    sel = result.t >= result.t[-1] - 0.5
    return float(np.mean(result["h_true_surface"][sel, :3] @ n))


def test_demo_on_mujoco_holds_its_claims_and_settles_at_the_projects_force():
    """demo-impedance-panda for 1.5 s on MuJoCo: its three claims hold; the settled force is
    the project's plant's to 1e-5 N (measured −5.7e-7 N over 1.0–1.5 s, the transient's
    residue; 4.6e-10 N over 2.5–3 s of the full run: the exact mapping makes the rest force
    k δ on both, MuJoCo's added mass m_R δ̈ vanishing at rest); the plant is recorded."""
    run_mj = _demo("mujoco").run()
    assert run_mj.passed, [c.as_dict() for c in run_mj.claims]
    meta = run_mj.result.metadata["plant"]
    assert meta["name"] == "mujoco" and meta["contacts"]["surface"]["k_N_per_m"] == 1e4
    ours = _demo("forcecontrol").simulate()
    n = DOWN
    f_mj, f_ours = _rest_force(run_mj.result, n), _rest_force(ours, n)
    assert f_mj == pytest.approx(f_ours, abs=1e-5)
    assert f_mj == pytest.approx(10.0, rel=2e-3)  # eq. 44


def test_the_planar_demo_runs_on_mujoco_through_the_arms_urdf_twin():
    """demo-impedance-planar (the 2-link arm, a PlanarArm) for 1 s on MuJoCo, which loads the
    arm's URDF twin: the rest force is the project's plant's to 1e-4 N (measured 7.7e-6 N of
    11.74 N over 0.7–1 s) and the force along the run to 0.01 N (measured 2.3e-3 N)."""
    sc = get_scenario("demo-impedance-planar")
    runs = [dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, plant=p, duration=1.0)).simulate()
            for p in ("forcecontrol", "mujoco")]
    assert runs[1].metadata["plant"]["name"] == "mujoco"
    assert runs[1].metadata["plant"]["robot_description"] == "the closed form's URDF twin"
    f = [r["h_true_surface"][:, :3] @ np.array(r.metadata["primary"]["normal"]) for r in runs]
    rest = [float(np.mean(x[runs[0].t >= 0.7])) for x in f]
    assert 11.0 < rest[0] < 12.5
    assert rest[1] == pytest.approx(rest[0], abs=1e-4)
    assert np.abs(f[1] - f[0]).max() < 0.01


def test_a_solref_written_in_n_per_m_is_the_issues_stiffer_contact():
    """The 10.96 N against 9.99 N explained: solref = (−1e4, −30) taken as if it were N/m is,
    by MuJoCo's law, a contact of k' = 1e4/((1 − d) A); the demo's target lies 11 mm past the
    surface, so the rest force is eq. 44 in series with k', which tends to 11 N as k' grows
    (here d = 0.9, the first try's: k' = 4.4e5 N/m, 10.97 N)."""
    sc = _demo("forcecontrol", duration=2.0)
    setup = sc.build()
    mp = MujocoPlant(setup.plant, impedance=0.9)
    pid = mp.model.pair_ids["surface"]
    mp.model.model.pair_solref[pid] = [-1e4, -30.0]
    k_wrong = 1e4 / ((1.0 - 0.9) * mp.model.contact_diag_approx("surface"))
    setup.plant = mp  # type: ignore[assignment]
    result = simulate(setup)
    _, _, _, _, n, x_s, p_target = sc.geometry()
    assert _rest_force(result, n) == pytest.approx(
        predicted_contact_force(sc.controller.K_Pp, k_wrong, n, p_target, x_s), rel=1e-3)
    assert _rest_force(result, n) > 10.9


# -- (4) what MuJoCo cannot express ---------------------------------------------------------------
def test_the_cli_refuses_what_mujoco_cannot_express_in_one_line_with_exit_2():
    """park-khatib-moving's link contact has a Stiction friction (μ_s > μ_d), not a Coulomb μ."""
    r = CliRunner().invoke(main, ["run", "park-khatib-moving", "--set", "sim.plant=mujoco"], catch_exceptions=False)
    assert r.exit_code == 2
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith("forcecontrol: error: sim.plant: mujoco cannot express link.friction: MuJoCo expresses a "
                           "pure Coulomb")


def test_joint_friction_is_refused_naming_sim_plant():
    sc = _demo("mujoco")
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, joint_friction=True))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express the joint Coulomb friction"):
        sc.run()


def test_an_unknown_plant_is_refused():
    with pytest.raises(ConfigError, match=r"plant: expected one of \['forcecontrol', 'mujoco'\], got 'drake'"):
        dataclasses.replace(get_scenario("demo-impedance-panda").sim, plant="drake")


def test_a_non_linear_surface_is_refused(robot):
    contact = _table(robot, 1e4)
    contact = PlaneContact("table", TCP, contact.normal, contact.point, HuntCrossley(1e5, 0.2, 1.5))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express table\.law: MuJoCo expresses "
                                          r"LinearSpring or KelvinVoigt"):
        MujocoPlant(Plant(robot, [contact]))


def test_a_moving_plane_with_rk4_is_refused(robot):
    """The mocap body holds its pose over a step; RK4's stages would need it at t + dt/2."""
    mp = MujocoPlant(Plant(robot, [_table(robot, 1e4, motion=Ramp(rate=0.01))]))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express a moving plane with sim\.integrator=rk4"):
        mp.set_step(1e-3, "rk4")


def test_a_plane_held_at_an_offset_is_at_rest_there_and_runs_under_rk4(robot):
    """A plane held 1 mm into the tool (``Hold(−0.001)`` along its normal −z) does not move: it
    is a static plane through point + s n (no mocap body), RK4 is accepted, and MuJoCo's
    contact distance at the home pose is −δ = −1 mm (PlaneContact's δ = nᵀ(p − point) − s), to
    1e-12 m."""
    from forcecontrol.profiles import Hold

    contact = _table(robot, 1e4, motion=Hold(-0.001))
    mp = MujocoPlant(Plant(robot, [contact]))
    assert mp.model.planes[0].motion is None
    mp.set_step(1e-3, "rk4")
    mp.reset()
    q = robot.q_home
    mp.terms(q, np.zeros(robot.nq), 0.0)
    fs = robot.frame_state(q, np.zeros(robot.nq), TCP)
    assert contact.penetration(fs.p, fs.v[:3], 0.0)[0] == pytest.approx(0.001, abs=1e-15)
    d = mp.model.data
    assert d.ncon == 1 and d.contact[0].includemargin == 0.0
    assert d.contact[0].dist == pytest.approx(-0.001, abs=1e-12)


def test_the_model_maps_a_pure_coulomb_mu_only():
    """MujocoPlane.from_contact: Coulomb → μ; a viscous term (CoulombViscous b > 0) refused."""
    plane = PlaneContact("t", TCP, DOWN, [0.0, 0.0, 0.0], KelvinVoigt(1e4, 30.0), friction=Coulomb(mu=0.3))
    assert MujocoPlane.from_contact(plane, stick_damping=500.0).mu == 0.3
    viscous = PlaneContact("t", TCP, DOWN, [0.0, 0.0, 0.0], KelvinVoigt(1e4), friction=CoulombViscous(mu=0.3, b=2.0))
    with pytest.raises(ConfigError, match=r"^t\.friction: MuJoCo expresses a pure Coulomb"):
        MujocoPlane.from_contact(viscous)


def test_contacts_at_three_frames_on_two_links_press_as_on_the_projects_plant():
    """park-khatib's contacts (the PUMA 560's link 3 pad and two tool points on the flange,
    three LinearSpring planes pre-loaded with f₀ = 5 N at its rest pose), held by its rest
    torque τ₀ = h + J_cᵀ f₀ for 0.05 s on both plants: each contact's normal force is f₀
    (k δ = f₀ by construction) to 1e-9 N on both (measured 1.7e-12 N on MuJoCo), each on its
    own frame's sphere, each mapped with its own pair's A. MuJoCo's first instant is left
    out: its terms there are under the zero torque of a fresh plant (m_R δ̈ ≈ 2e-3 N), the
    MujocoPlant.terms convention."""
    sc = get_scenario("park-khatib-static")
    setup = sc.build()
    robot = setup.plant.robot
    ours, mj = setup.plant, MujocoPlant(setup.plant)
    assert set(mj.model.contact_frames) == {"link3_pad", "tool_table", "tool_board"}
    for c in ours.contacts:
        assert mj.model.plane_law(c.name) == pytest.approx((c.law.k, 0.0), rel=1e-12, abs=1e-9)
    dt = 1e-3
    forces = {}
    for name, plant in (("ours", ours), ("mujoco", mj)):
        plant.set_step(dt, "semi-implicit-euler")
        plant.reset()
        q, qd = np.array(setup.q0, dtype=float), np.zeros(robot.nq)
        out = []
        for i in range(50):
            terms = plant.terms(q, qd, i * dt)
            out.append([w[:3] @ c.normal for w, c in zip(terms.wrenches, plant.contacts)])
            q, qd = plant.step("semi-implicit-euler", q, qd, i * dt, dt, setup.tau0)
        forces[name] = np.array(out)
    f0 = sc.initial_force_N
    np.testing.assert_allclose(forces["ours"], f0, rtol=0, atol=1e-9)
    # from the first step on, MuJoCo holds τ₀ too: each force f₀ (measured to 1.7e-12 N)
    np.testing.assert_allclose(forces["mujoco"][1:], f0, rtol=0, atol=1e-9)


def test_a_friction_law_other_than_coulomb_is_refused_naming_sim_plant(robot):
    """A viscous term (CoulombViscous b > 0): MuJoCo's cone expresses a Coulomb μ only."""
    contact = _table(robot, 1e4, 50.0, friction=CoulombViscous(mu=0.3, b=2.0))
    with pytest.raises(ConfigError, match=r"^sim\.plant: mujoco cannot express table\.friction: MuJoCo expresses "
                                          r"a pure Coulomb"):
        MujocoPlant(Plant(robot, [contact]))


def test_a_push_from_stick_to_slide_feels_the_projects_coulomb_friction(robot):
    """The Panda pressed with 10 N on a Kelvin–Voigt table (1e4 N/m, 300 N s/m) with Coulomb
    friction (μ = 0.3, v_reg = 0.02 m/s) and pushed along x by a force ramping to 6 N in
    0.4 s against a joint PD, for 0.8 s: the tool creeps in the regularised band, then slides
    past v_reg (0.025 m/s). On MuJoCo (c_t = μ f_n/v_reg set each step, impratio 100) the normal
    force is the project's plant's to 0.03 N (measured 0.015 N, 0.15 %: the cone's (μ²/ι)
    excess while sliding), the friction force to 0.01 N after 0.3 s (measured 5.8e-3 N;
    7.4e-2 N earlier, in the band's first touch), the tool's speed to 3e-4 m/s (1.4e-4)."""
    contact = _table(robot, 1e4, 300.0, friction=Coulomb(mu=0.3, v_reg=0.02))
    x = np.array([1.0, 0.0, 0.0])
    runs = []
    for on_mujoco in (False, True):
        plant = Plant(robot, [contact])
        plant = MujocoPlant(plant) if on_mujoco else plant
        dt = 1e-3
        plant.set_step(dt, "semi-implicit-euler")
        plant.reset()
        q, qd, out = robot.q_home.copy(), np.zeros(robot.nq), np.empty((800, 3))
        for i in range(800):
            terms = plant.terms(q, qd, i * dt)
            fs = terms.state.frames[TCP]
            out[i] = terms.wrenches[0][:3] @ DOWN, terms.wrenches[0][0], fs.v[0]
            push = min(i * dt / 0.4, 1.0) * 6.0
            tau = terms.state.g + fs.J[:3].T @ (10.0 * DOWN + push * x) + 20.0 * (robot.q_home - q) - 5.0 * qd
            q, qd = plant.step("semi-implicit-euler", q, qd, i * dt, dt, tau)
        runs.append(out)
    ours, theirs = runs
    assert ours[:, 2].max() > 0.02 > ours[100, 2] > 0.0  # in the band, then sliding
    assert 2.5 < ours[400, 1] < 3.1
    assert np.abs(theirs[:, 0] - ours[:, 0]).max() < 0.03
    assert np.abs(theirs[300:, 1] - ours[300:, 1]).max() < 0.01
    assert np.abs(theirs[:, 2] - ours[:, 2]).max() < 3e-4


def test_a_scenario_that_steps_its_own_model_is_refused():
    """murphey-actuator-array integrates its chip itself: sim.plant=mujoco would be ignored."""
    sc = get_scenario("murphey-actuator-array")
    with pytest.raises(ConfigError, match=r"^sim\.plant: murphey-actuator-array steps its own model"):
        dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, plant="mujoco")).run()


# -- (4) the wrist sensor read from MuJoCo's site sensors in simulate ---------------------------------
def _demo_with_tool(compensate: bool):
    sc = get_scenario("demo-impedance-panda")
    return dataclasses.replace(sc, ft_mount="panda_link8", ft_compensate_tool=compensate,
                               sim=dataclasses.replace(sc.sim, duration=1.5))


def _run_on(sc, plant: str):
    """The scenario's run on ``plant``, the sensors passed to plant_for (what Scenario.simulate
    does, with the force sensors), and its claims."""
    setup = sc.build()
    setup.plant = plant_for(setup.plant, plant, setup.force_sensors)
    setup.metadata["plant"] = plant_metadata(setup.plant)
    result = simulate(setup)
    return result, sc.claims(result, {})


@pytest.mark.parametrize("compensate", [True, False])
def test_the_demos_wrist_sensor_reads_mujocos_site_sensors_the_tools_inertial_load_included(compensate):
    """demo-impedance-panda with the sensor on the flange (ft_mount = panda_link8: the hand,
    0.73 kg, beyond it), 1.5 s, on both plants. The same seed gives both the same noise, so
    the part of the measured wrench the contact does not explain,
    e = (h_meas − h_true)_MuJoCo − (h_meas − h_true)_ours, is what MuJoCo's sensor adds to
    ours: the tool's inertial load m a_c (h is the wrench on the environment: +m a_c; tool
    compensation, when on, removes the same modelled weight on both). Regressed on the TCP's
    acceleration (second differences of the logged TCP, independent of either sensor; the
    centre of mass lies off the TCP, hence the error) it gives the tool's mass to 5 %
    (measured 0.727 and 0.713 kg); over the last 0.5 s the measured forces agree to 0.07 N,
    ForceSensor's stated neglect at rest (measured 0.035 N). The claims' statuses are the
    same (all reproduced with the tool compensated; all failing without, the 7.2 N tool
    weight read as contact force), and the run records where its F/T came from."""
    sc = _demo_with_tool(compensate)
    sc = dataclasses.replace(sc, ft_noise_std_N=0.05)
    ours, claims_ours = _run_on(sc, "forcecontrol")
    mj, claims_mj = _run_on(sc, "mujoco")
    assert [c.status for c in claims_mj] == [c.status for c in claims_ours]
    assert {c.status for c in claims_ours} == ({"reproduced"} if compensate else {"fails"})
    meta = mj.metadata["plant"]["force_sensor"]
    assert meta["name"] == "ft" and meta["mount"] == "panda_link8" and "site sensors" in meta["source"]
    tool_mass = tool_from_model(panda(), "panda_link8", TCP).mass_kg
    e = (mj["h_meas_ft"] - mj["h_true_surface"]) - (ours["h_meas_ft"] - ours["h_true_surface"])
    p, dt = mj[f"p_{TCP}"], mj.dt
    a = (p[2:] - 2.0 * p[1:-1] + p[:-2]) / dt**2  # at samples 1 .. T-2
    A, E = a.reshape(-1), e[1:-1, :3].reshape(-1)
    assert float(A @ E / (A @ A)) == pytest.approx(tool_mass, rel=0.05)
    late = mj.t >= mj.t[-1] - 0.5
    assert np.abs(mj["h_meas_ft"][late, :3] - ours["h_meas_ft"][late, :3]).max() < 0.07


def test_the_sensor_reads_the_state_of_the_control_instant_not_the_last_steps(robot):
    """After a step, MuJoCo's data holds the step's start; the plant's reading after
    terms(q₁, q̇₁) is that of a fresh MuJoCo model put at (q₁, q̇₁) under the held torque
    (to 1e-12), and differs from the stale one (the arm is moving, falling under a fraction of
    its gravity torque); the project's Plant has no such hook (the sensor bank sums contacts)."""
    spec = ForceSensorSpec("ft", TCP, tool=tool_from_model(robot, "panda_link8", TCP))
    table = _table(robot, 1e4, 30.0)
    mp = MujocoPlant.from_plant(Plant(robot, [table]), force_sensors=[spec])
    assert mp.model.ft_mount == "panda_link8" and mp.ft_sensor == "ft"
    dt = 1e-3
    mp.set_step(dt, "semi-implicit-euler")
    mp.reset()
    q, qd = robot.q_home.copy(), np.zeros(robot.nq)
    for i in range(20):
        terms = mp.terms(q, qd, i * dt)
        tau = 0.5 * terms.state.g
        q, qd = mp.step("semi-implicit-euler", q, qd, i * dt, dt, tau)
    stale = mp.ft_reading()
    with pytest.raises(ValueError, match="last terms"):
        mp.sensor_wrench(spec, terms)  # the data moved on with the step
    terms = mp.terms(q, qd, 20 * dt)
    reading = mp.sensor_wrench(spec, terms)
    fresh = MujocoModel(robot, TCP, [MujocoPlane.from_contact(table)], joint_damping=True, ft_mount="panda_link8")
    fresh.data.qfrc_applied[:] = tau
    fresh.set_state(q, qd)
    np.testing.assert_allclose(reading, fresh.ft_reading(), rtol=0, atol=1e-12)
    assert np.abs(reading - stale).max() > 1e-3
    assert mp.sensor_wrench(ForceSensorSpec("other", TCP), terms) is None
    assert not hasattr(Plant(robot, []), "sensor_wrench")


def test_a_sensor_tool_that_is_not_the_robots_load_is_refused(robot):
    spec = ForceSensorSpec("ft", TCP, tool=ToolLoad(1.0, (0.0, 0.0, 0.05)))
    with pytest.raises(ConfigError, match=r"sim\.plant: mujoco cannot express the tool of the force sensor 'ft'"):
        MujocoPlant.from_plant(Plant(robot, [_table(robot, 1e4, 30.0)]), force_sensors=[spec])


def test_a_sensor_that_does_not_feel_every_contact_on_its_tool_is_refused(robot):
    """MuJoCo's cut feels every contact on the tool; a sensor naming none of them (or a
    contact off the tool) would read another wrench than the project's: refused."""
    tool = tool_from_model(robot, "panda_link8", TCP)
    plant = Plant(robot, [_table(robot, 1e4, 30.0)])
    with pytest.raises(ConfigError, match=r"feeling the contacts \[\]: MuJoCo's site sensor beyond 'panda_link8' "
                                          r"feels those on the tool, \['table'\]"):
        MujocoPlant.from_plant(plant, force_sensors=[ForceSensorSpec("ft", TCP, contacts=(), tool=tool)])
    wall = PlaneContact("wall", "panda_link6", DOWN, robot.frame_state(robot.q_home, np.zeros(7), "panda_link6").p,
                        KelvinVoigt(1e4))
    with pytest.raises(ConfigError, match=r"feeling the contacts \['table', 'wall'\]"):
        MujocoPlant.from_plant(Plant(robot, [_table(robot, 1e4, 30.0), wall]),
                               force_sensors=[ForceSensorSpec("ft", TCP, contacts=("table", "wall"), tool=tool)])

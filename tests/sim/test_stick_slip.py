"""Stick and slip in the loop, against closed forms.

A block of mass m on a plane (a prismatic axis along x, pressed on the plane z = 0 by a
spring of constant normal force f_n) under a constant tangential load F:

- below breakaway the regularised law holds it at the creep ``v = v_reg F / (μ_s f_n)``
  (the chord balances the load), below the stated bound v_reg;
- above it the block slides, at ``a = (F − μ_d f_n) / m`` on a Coulomb sliding branch.
"""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control import Controller
from forcecontrol.environments import LinearSpring, PlaneContact, Stiction
from forcecontrol.environments.friction import RegularisedFriction, stiction
from forcecontrol.robots import LinearAxis
from forcecontrol.sim import Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate

M_BLOCK, F_N, K_N = 1.0, 10.0, 1e4  # [kg], [N], [N/m]
MU_D, MU_S, V_REG = 0.3, 0.5, 1e-3


class ConstantTorque(Controller):
    def __init__(self, model, tau):
        super().__init__(model)
        self.tau = np.asarray(tau, dtype=float)

    def compute(self, t, obs, ref):
        return self.tau.copy()


def _block_run(friction, load: float, duration: float = 0.1):
    block = LinearAxis(M_BLOCK, axis=(1.0, 0.0, 0.0))
    # normal −z into the plane; the plane sits F_N / K_N above the tip: constant f_n = F_N
    plane = PlaneContact("plane", "tip", normal=(0.0, 0.0, -1.0), point=(0.0, 0.0, F_N / K_N),
                         law=LinearSpring(K_N), friction=friction, max_normal_force=F_N)
    setup = SimulationSetup(plant=Plant(block, [plane]), controller=ConstantTorque(block, [load]),
                            reference=ReferenceGenerator(ReferencePlan()), q0=[0.0], duration=duration)
    return simulate(setup)


LAWS = {
    "set-valued stiction": RegularisedFriction(stiction(MU_D, MU_S), v_reg=V_REG),
    # the Stribeck curve, whose value at v_reg (0.4922 f_n) is below μ_s f_n
    "stribeck": Stiction(mu_s=MU_S, mu_d=MU_D, v_stribeck=5e-3, b=0.0, v_reg=V_REG),
}


@pytest.mark.parametrize("law", LAWS.values(), ids=LAWS.keys())
@pytest.mark.parametrize("load", [4.0, 0.99 * MU_S * F_N], ids=["between mu_d fn and mu_s fn", "just below mu_s fn"])
def test_a_load_below_the_static_limit_sticks(law, load):
    r = _block_run(law, load)
    f_n = -r["h_true_plane"][:, 2]  # along the plane's normal −z
    np.testing.assert_allclose(f_n, F_N, rtol=1e-12)  # the normal force is held constant
    creep = V_REG * load / (MU_S * F_N)  # the chord (v / v_reg) μ_s f_n balances the load
    v = r["qd"][:, 0]
    late = r.t > 0.02  # the creep settles in m v_reg / (μ_s f_n) = 0.2 ms
    np.testing.assert_allclose(v[late], creep, rtol=1e-6)
    assert np.all(np.abs(v) < V_REG), "the creep stays below the stated bound v_reg"
    # the friction force on the environment balances the load
    np.testing.assert_allclose(r["h_true_plane"][late, 0], load, rtol=1e-6)


@pytest.mark.parametrize("load", [1.01 * MU_S * F_N, 8.0], ids=["just above mu_s fn", "well above"])
def test_a_load_above_the_static_limit_breaks_away_and_slides(load):
    r = _block_run(LAWS["set-valued stiction"], load)
    v = r["qd"][:, 0]
    assert v[-1] > 100 * V_REG
    # on the Coulomb branch μ_d f_n the acceleration is constant: (F − μ_d f_n) / m; the
    # integrator is exact for a constant force, so the velocity is a straight line
    sliding = v > V_REG
    t = r.t[sliding]
    a = np.polyfit(t, v[sliding], 1)[0]
    assert a == pytest.approx((load - MU_D * F_N) / M_BLOCK, rel=1e-9)
    # it broke away at once: the creep speed for this load would exceed v_reg
    assert t[0] < 0.01


def test_the_stribeck_law_breaks_away_above_the_static_limit():
    r = _block_run(LAWS["stribeck"], 1.01 * MU_S * F_N)
    v = r["qd"][:, 0]
    assert v[-1] > 100 * V_REG
    # far above v_s = 5 mm/s the Stribeck term has died out: a = (F − μ_d f_n) / m
    fast = v > 20 * 5e-3  # (v / v_s)² > 400: e^{−400} ≈ 0
    a = np.polyfit(r.t[fast], v[fast], 1)[0]
    assert a == pytest.approx((1.01 * MU_S * F_N - MU_D * F_N) / M_BLOCK, rel=1e-9)


# -- joint Coulomb friction (Plant(joint_friction=True)) -----------------------------------
F_C, I_JOINT = 0.5, 0.02 + 2.0 * 0.2**2  # [N m]; izz + m r² [kg m²] of the link below
ONE_JOINT_URDF = """<robot name="one-joint">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.2 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="100" velocity="100"/>
    <dynamics damping="0" friction="0.5"/></joint>
</robot>"""


def _joint_run(load: float, integrator: str = "semi-implicit-euler", joint_friction: bool = True,
               duration: float = 0.5, qd0: float = 0.0, substeps="auto"):
    from forcecontrol.robots import PinocchioRobot

    robot = PinocchioRobot(ONE_JOINT_URDF)  # joint axis vertical: gravity exerts no torque
    setup = SimulationSetup(plant=Plant(robot, joint_friction=joint_friction), controller=ConstantTorque(robot, [load]),
                            reference=ReferenceGenerator(ReferencePlan()), q0=[0.0], qd0=[qd0], duration=duration,
                            integrator=integrator, substeps=substeps)
    return simulate(setup)


def test_the_urdf_joint_friction_is_read_and_kept_out_of_h():
    from forcecontrol.robots import PinocchioRobot

    robot = PinocchioRobot(ONE_JOINT_URDF)
    assert robot.joint_coulomb_friction.tolist() == [0.5]
    st = robot.state(np.zeros(1), np.array([0.3]))
    assert st.M[0, 0] == pytest.approx(I_JOINT, rel=1e-12)
    assert st.tau_bias[0] == pytest.approx(0.0, abs=1e-12), "no Coulomb term in the model's bias torques"


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
@pytest.mark.parametrize("load", [0.3, 0.49], ids=["below", "just below"])
def test_a_joint_below_its_coulomb_level_creeps(load, integrator):
    r = _joint_run(load, integrator, duration=0.05)
    qd = r["qd"][:, 0]
    creep = 1e-3 * load / F_C  # v_reg τ / f_c
    np.testing.assert_allclose(qd[r.t > 0.01], creep, rtol=1e-6)  # settles in I v_reg / f_c = 0.2 ms
    assert np.all(np.abs(qd) < 1e-3)
    assert r.metadata["joint_friction"]["applied"] is True
    assert r.metadata["joint_friction"]["coulomb_N_m"] == [0.5]


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
@pytest.mark.parametrize("load", [0.51, 1.5], ids=["just above", "well above"])
def test_a_joint_above_its_coulomb_level_slides(load, integrator):
    r = _joint_run(load, integrator, duration=0.12)
    qd = r["qd"][:, 0]
    sliding = qd > 1e-3
    assert sliding[-1] and r.t[sliding][0] < 0.05
    a = np.polyfit(r.t[sliding], qd[sliding], 1)[0]
    assert a == pytest.approx((load - F_C) / I_JOINT, rel=1e-6)


def test_a_sliding_joint_comes_to_rest_without_chatter():
    """Spinning at 1 rad/s with no load, the joint decelerates at f_c / I = 5 rad/s² and stops
    at t = 0.2 s; with semi-implicit Euler at 1 kHz one step changes q̇ by 5 mm/s, five times
    the band, yet the implicit friction neither overshoots nor chatters: in the band the
    regularised law decays q̇ at the rate f_c / (I v_reg) = 5000 1/s."""
    r = _joint_run(0.0, qd0=1.0, duration=0.4, substeps=1)
    qd = r["qd"][:, 0]
    moving = r.t < 0.19
    np.testing.assert_allclose(qd[moving], 1.0 - F_C / I_JOINT * r.t[moving], atol=1e-12)
    assert np.all(qd >= 0.0)
    assert np.all(qd[r.t > 0.21] < 1e-9)
    assert r["q"][-1, 0] == pytest.approx(1.0**2 / (2 * F_C / I_JOINT), abs=5e-3)  # v² / (2 a)


def test_without_joint_friction_the_load_accelerates_the_joint_and_the_metadata_says_so():
    r = _joint_run(0.3, joint_friction=False, duration=0.1)
    a = np.polyfit(r.t, r["qd"][:, 0], 1)[0]
    assert a == pytest.approx(0.3 / I_JOINT, rel=1e-9)
    meta = r.metadata["joint_friction"]
    assert meta["applied"] is False and meta["coulomb_N_m"] == [0.5] and "left out" in meta["note"]


class GravityPlus(Controller):
    """τ = g(q) + τ_extra: the model's gravity torque at the measured q plus a fixed load."""

    def __init__(self, model, extra):
        super().__init__(model)
        self.extra = np.asarray(extra, dtype=float)

    def compute(self, t, obs, ref):
        return self.model.state(obs.q, np.zeros(self.model.nq)).g + self.extra


def test_the_panda_held_against_gravity_creeps_joint_by_joint():
    """Coupled joints: the Panda with its URDF friction (0.15–0.64 N m), gravity compensated,
    and an extra load of ±half the Coulomb level on every joint. In the band the joints obey
    M q̈ + diag(f_c / v_reg) q̇ = τ_extra, whose steady state is q̇_i = v_reg τ_extra,i / f_c,i
    whatever M. Without the friction the same load accelerates the arm."""
    from forcecontrol.robots import panda

    robot = panda()
    f_c = robot.joint_coulomb_friction
    np.testing.assert_allclose(f_c, np.array([0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]) / 2,
                               rtol=1e-12)  # φ1 / 2 of Gaz et al. 2019 (docs/robot-models.md)
    extra = 0.5 * f_c * np.array([1, -1, 1, -1, 1, -1, 1])

    def run(joint_friction):
        setup = SimulationSetup(plant=Plant(robot, joint_friction=joint_friction), controller=GravityPlus(panda(), extra),
                                reference=ReferenceGenerator(ReferencePlan()), q0=robot.q_home, duration=0.1)
        return simulate(setup)

    r = run(True)
    creep = 1e-3 * extra / f_c
    np.testing.assert_allclose(r["qd"][r.t > 0.05], np.broadcast_to(creep, (int(np.sum(r.t > 0.05)), 7)), rtol=1e-4)
    free = run(False)
    assert np.max(np.abs(free["qd"][-1])) > 0.1


def test_a_scenario_applies_joint_friction_only_when_asked():
    from forcecontrol.scenarios import get_scenario
    from forcecontrol.scenarios.overrides import apply_overrides

    sc = apply_overrides(get_scenario("demo-impedance-panda"), {"sim.duration": 0.51})  # just past the settle window
    off = sc.simulate().metadata["joint_friction"]
    on = apply_overrides(sc, {"sim.joint_friction": True}).simulate().metadata["joint_friction"]
    assert off["applied"] is False and "left out" in off["note"]
    assert on["applied"] is True and on["integration"] == "implicit" and on["coulomb_N_m"] == off["coulomb_N_m"]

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

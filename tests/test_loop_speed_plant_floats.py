"""One plane on a robot of one joint, in Python floats: the plane's (Φ, ∂Φ/∂t, γ)
(:meth:`PlaneConstraint.row_scalars`), the one row's constraint wrench, the solve's τ − bias
and the semi-implicit Euler step give the numbers of the array paths they replace (the row's
dot product to round-off, being BLAS specific; the elementwise operations exactly), the hard
stops and a diverging run act as there."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments import KelvinVoigt, PlaneConstraint, PlaneContact
from forcecontrol.errors import SimulationDiverged
from forcecontrol.profiles import Hold, Sine
from forcecontrol.robots import LinearAxis
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.sim import Plant, simulate

ROUND_OFF = 1e-15  # relative to the magnitudes of the terms summed: a few roundings of 1.1e-16


def _axis_plant(normal=(1.0, 0.0, 0.0), motion=None) -> Plant:
    robot = LinearAxis(0.3, 2.0, axis=(1.0, 0.0, 0.0))
    return Plant(robot, constraints=[PlaneConstraint("plate", "tip", normal, motion=motion or Hold())])


def _array_paths(plant: Plant) -> Plant:
    """``plant`` forced onto the numpy paths of any number of joints."""
    plant._one_joint = plant._plane_one_joint = False
    return plant


def test_the_planes_scalars_are_its_evaluation():
    rng = np.random.default_rng(3)
    normals = [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.6, 0.8), (0.3, -0.2, 0.9)]
    for i in range(2000):
        rc = PlaneConstraint("w", "tip", normals[i % 4], point=rng.normal(size=3), motion=Sine(0.05, 0.5))
        p = rng.normal(size=3) * 10.0 ** rng.uniform(-4, 2, 3)
        pd, t = rng.normal(size=3), rng.uniform(0.0, 4.0)
        phi, phi_t, gamma = rc.row_scalars(p, pd, t)
        _, phi_a, phi_t_a, gamma_a = rc.evaluate(p, pd, t)
        assert type(phi) is type(phi_t) is type(gamma) is float
        assert phi_t == phi_t_a[0] and gamma == gamma_a[0]  # −ṡ, −s̈: the same negations
        # Φ = nᵀ (p − point) − s: round-off relative to the terms summed
        scale = float(np.abs(rc.normal) @ np.abs(p - rc.point)) + 0.05
        assert abs(phi - phi_a[0]) <= 4 * ROUND_OFF * scale


def test_a_subclass_of_the_plane_gets_the_scalars_of_its_own_evaluation():
    class Tilted(PlaneConstraint):
        def gamma(self, p, pd, t):  # a γ that reads ṗ: the scalars must be given it
            return np.array((float(pd[1]) + t,))

    rc = Tilted("w", "tip", (1.0, 0.0, 0.0), motion=Sine(0.05, 0.5))
    p, pd = np.array([0.1, 0.2, 0.3]), np.array([0.0, 4.0, 0.0])
    _, phi, phi_t, gamma = rc.evaluate(p, pd, 0.5)
    assert rc.row_scalars(p, pd, 0.5) == (phi[0], phi_t[0], gamma[0]) and gamma[0] == 4.5


def test_the_one_rows_constraint_wrench_is_the_general_one():
    rng = np.random.default_rng(4)
    fast = _axis_plant(normal=(0.6, 0.0, -0.8))
    slow = _array_paths(_axis_plant(normal=(0.6, 0.0, -0.8)))
    assert fast._plane_one_joint
    for _ in range(500):
        q, qd, t = rng.normal(size=1) * 0.1, rng.normal(size=1), rng.uniform(0.0, 2.0)
        terms = fast.terms(q, qd, t)
        lam = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-6, 6, 1)
        cw, cw_a = fast.constraint_wrenches(terms, lam), slow.constraint_wrenches(terms, lam)
        assert cw.shape == cw_a.shape == (1, 6)
        assert np.array_equal(cw, cw_a) and np.array_equal(np.signbit(cw), np.signbit(cw_a))  # one product each: exact, zeros' signs too
        np.testing.assert_array_equal(cw[0, :3], -fast.constraints[0].normal * lam[0])


def test_one_joints_solve_and_step_are_the_array_paths():
    rng = np.random.default_rng(5)
    fast = _axis_plant(motion=Sine(2e-3, 3.0))
    slow = _array_paths(_axis_plant(motion=Sine(2e-3, 3.0)))
    for plant in (fast, slow):
        plant.set_step(5e-4)
    for _ in range(500):
        q, qd, t = rng.normal(size=1) * 0.1, rng.normal(size=1), rng.uniform(0.0, 2.0)
        tau = rng.normal(size=1) * 10.0 ** rng.uniform(-3, 3)
        terms = fast.terms(q, qd, t)  # one Terms for both: the solve and the step alone differ
        for got, want in zip(fast.solve(terms, tau), slow.solve(terms, tau)):
            assert np.array_equal(got, want)
        for first in (terms, None):
            got_q, got_qd = fast.step("semi-implicit-euler", q, qd, t, 5e-4, tau, first)
            want_q, want_qd = slow.step("semi-implicit-euler", q, qd, t, 5e-4, tau, first)
            assert got_q.shape == got_qd.shape == (1,)
            assert np.array_equal(got_q, want_q) and np.array_equal(got_qd, want_qd)


def _axis_on_a_moving_plane() -> Plant:
    robot = LinearAxis(0.3, 2.0, axis=(0.0, 0.0, -1.0), q_limits=(-0.01, 0.01))
    return Plant(robot, [PlaneContact("plate", "tip", (0.0, 0.0, -1.0), (0.0, 0.0, -2e-3),
                                      KelvinVoigt(2e4, 30.0), motion=Sine(1e-3, 40.0))])


def test_one_joints_rk4_step_is_the_array_path():
    """RK4 on one joint, its stages combined in Python floats: bit for bit the (1,) arrays'
    step, in and out of contact, the hard stop's impulse included; a numpy float32 Δt (whose
    own precision rounds 0.5 Δt) takes the array path itself."""
    rng = np.random.default_rng(8)
    fast, slow = _axis_on_a_moving_plane(), _array_paths(_axis_on_a_moving_plane())
    for plant in (fast, slow):
        plant.set_step(2e-4, "rk4")
    in_contact = 0
    for _ in range(400):
        q, qd, t = rng.uniform(-0.011, 0.011, 1), rng.normal(size=1) * 0.3, rng.uniform(0.0, 2.0)
        tau = rng.normal(size=1) * 10.0 ** rng.uniform(-2, 2)
        in_contact += fast.contacts[0].evaluate(q * np.array([0.0, 0.0, -1.0]), qd * np.array([0.0, 0.0, -1.0]), t)[0] is not None
        for dt in (2e-4, np.float32(2e-4)):
            got, want = fast.step("rk4", q, qd, t, dt, tau), slow.step("rk4", q, qd, t, dt, tau)
            assert got[0].shape == got[1].shape == (1,)
            assert got[0].tolist() == want[0].tolist() and got[1].tolist() == want[1].tolist()
    assert 50 < in_contact < 350  # both sides of the plane were stepped
    assert fast.joint_limit_metadata(np.zeros((0, 1)))["stop_engagements"] == \
        slow.joint_limit_metadata(np.zeros((0, 1)))["stop_engagements"] != [0]


def test_one_joints_step_meets_the_hard_stop_as_the_array_path():
    """The free axis 0.1 mm before its stop at 10 mm, moving at 0.5 m/s: one step of 1 ms passes it."""
    fast = Plant(LinearAxis(0.3, 2.0, q_limits=(-0.01, 0.01)))
    slow = _array_paths(Plant(LinearAxis(0.3, 2.0, q_limits=(-0.01, 0.01))))
    for plant in (fast, slow):
        plant.set_step(1e-3)
    q, qd, tau = np.array([0.0099]), np.array([0.5]), np.array([0.0])
    got = fast.step("semi-implicit-euler", q, qd, 0.0, 1e-3, tau)
    want = slow.step("semi-implicit-euler", q, qd, 0.0, 1e-3, tau)
    assert got[0].tolist() == want[0].tolist() == [0.01] and got[1].tolist() == want[1].tolist() == [0.0]
    assert fast.joint_limit_metadata(np.zeros((0, 1)))["stop_engagements"] == [1]
    # a NaN passes the stops (the run's check names it), on both paths
    nan = fast.step("semi-implicit-euler", q, np.array([np.nan]), 0.0, 1e-3, tau)
    assert np.isnan(nan[0][0]) and np.isnan(nan[1][0])
    assert fast.joint_limit_metadata(np.zeros((0, 1)))["stop_engagements"] == [1]


def test_a_diverging_one_joint_run_names_the_time_and_the_quantity():
    """The one-link arm on the moving plate, with a velocity limit its first motion exceeds."""
    setup = get_scenario("ohkami-feedback-robustness").build()
    setup.duration, setup.velocity_limit = 0.05, 1e-9
    with pytest.raises(SimulationDiverged) as info:
        simulate(setup)
    assert info.value.quantity == "qd[0]" and 0.0 < info.value.time <= 0.05
    assert f"{setup.velocity_limit:g} rad/s" in str(info.value)


def test_one_joints_euler_step_takes_a_numpy_float32_dt_as_the_array_path_does():
    """dt as a numpy float32: the (1,) float64 arrays widen it, so does the float step."""
    fast, slow = Plant(LinearAxis(0.3, 2.0)), _array_paths(Plant(LinearAxis(0.3, 2.0)))
    q, qd, tau, dt = np.array([0.001234567891234]), np.array([0.1]), np.array([1.0]), np.float32(1e-3)
    for plant in (fast, slow):
        plant.set_step(1e-3)
    q1, qd1 = fast.step("semi-implicit-euler", q, qd, 0.0, dt, tau)
    q2, qd2 = slow.step("semi-implicit-euler", q, qd, 0.0, dt, tau)
    assert q1.dtype == qd1.dtype == np.float64
    assert q1.tolist() == q2.tolist() and qd1.tolist() == qd2.tolist()


def test_a_friction_law_without_a_band_is_refused_by_name():
    """A user's friction law whose band slope is None: the contact's linearisation refuses it
    with the ConfigError naming the fields (not a TypeError later, in the solve)."""
    from forcecontrol.environments import KelvinVoigt, PlaneContact
    from forcecontrol.environments.friction import Coulomb
    from forcecontrol.errors import ConfigError

    class NoBand(Coulomb):
        def band_slope(self, f_n):
            return None

    n = np.array([-0.8, 0.0, 0.6])
    wall = PlaneContact("wall", "tip", normal=n, point=(0.05, 0.0, 0.0), law=KelvinVoigt(2e4, 40.0),
                        friction=NoBand(mu=0.3, v_reg=1e-3))
    plant = Plant(LinearAxis(0.3, 2.0, axis=(1.0, 0.0, 0.0)), contacts=[wall])
    plant.set_step(1e-4)
    with pytest.raises(ConfigError, match="band_slope"):
        plant.step("semi-implicit-euler", np.array([0.01]), np.array([1e-5]), 0.0, 1e-4, np.array([0.0]))


def test_a_planes_normal_or_point_assigned_later_is_the_one_its_row_and_force_use():
    """The plane's cached row D (constraint) and floats and tangent projector (contact) follow a
    normal or point assigned after construction; the arrays in use are read-only."""
    from forcecontrol.environments import KelvinVoigt, PlaneContact

    rc = PlaneConstraint("plate", "tip", (1.0, 0.0, 0.0))
    rc.normal = (0.0, 0.0, 2.0)
    p, v = np.array([0.1, 0.2, 0.3]), np.zeros(3)
    D, phi, _, _ = rc.evaluate(p, v, 0.0)
    assert D.tolist() == [[0.0, 0.0, 1.0]] and phi.tolist() == [0.3] == [rc.row_scalars(p, v, 0.0)[0]]
    wall = PlaneContact("wall", "tip", normal=(1.0, 0.0, 0.0), point=(0.0, 0.0, 0.0), law=KelvinVoigt(1e3, 0.0))
    wall.normal, wall.point = (0.0, 0.0, -1.0), (0.0, 0.0, 0.5)
    assert wall.penetration(p, np.array([0.0, 0.0, 1.0]), 0.0) == (0.2, -1.0)  # −(0.3 − 0.5); −ż
    np.testing.assert_array_equal(wall._P_t, np.diag([1.0, 1.0, 0.0]))
    for a in (rc.normal, wall.normal, wall.point):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 1.0

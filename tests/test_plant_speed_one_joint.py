"""A robot of one joint: the plant's solve of ``M q̈ = rhs + Aᵀ λ``, ``A M⁻¹ Aᵀ λ = b − A M⁻¹ rhs``
in Python floats, and a PlaneConstraint's row ``A q̈ = b`` on it, give the general numpy/LAPACK
path's numbers (to round-off: the floats copy LAPACK's operations, so on the LAPACK the library
is built on they are the same bits, which is not asserted here, being BLAS specific), raise its
errors, and a constrained 1-DOF testbed runs as on the general path."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from forcecontrol._linalg import SingularMatrixError
from forcecontrol.control.constrained_link import DisturbanceFeedbackForceControl
from forcecontrol.environments import PlaneConstraint
from forcecontrol.profiles import Hold, Sine
from forcecontrol.robots import LinearAxis
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.sim import AccelerometerSpec, ForceSensorSpec, Plant, SimulationSetup, simulate
from forcecontrol.sim.plant import _constraint_rows, _plane_row_one_joint, _solve_one_joint
from forcecontrol.sim.trajectories import ReferenceGenerator, ReferencePlan

ROUND_OFF = 1e-15  # relative to the magnitudes of the terms summed: a few roundings of 1.1e-16


def _general(plant: Plant) -> Plant:
    """``plant`` forced onto the general numpy/LAPACK path."""
    plant._one_joint = plant._plane_one_joint = False
    return plant


def _axis_plant(normal=(1.0, 0.0, 0.0), motion=None) -> Plant:
    wall = PlaneConstraint("plate", "tip", normal, motion=motion or Hold())
    return Plant(LinearAxis(0.3, 2.0, axis=(1.0, 0.0, 0.0)), constraints=[wall])


def _systems(rng, count):
    """Random (rhs [N m], m [kg m²], A (1, 1) or None, b (1,) or None) over many magnitudes."""
    for i in range(count):
        rhs, m, a, b = rng.choice([-1.0, 1.0], 4) * 10.0 ** rng.uniform(-6, 6, 4)
        if i % 4 == 0:
            yield rhs, abs(m), None, None
        else:
            yield rhs, abs(m), np.array([[a]]), np.array([b])


def test_the_float_solve_is_the_general_solve_and_the_closed_form():
    general = _general(_axis_plant())
    for rhs, m, A, b in _systems(np.random.default_rng(1), 3000):
        qdd, lam = _solve_one_joint(rhs, m, A, b)
        qdd_g, lam_g = general._solve(SimpleNamespace(A=A, b=b), np.array([rhs]), np.array([[m]]))
        assert qdd.shape == qdd_g.shape == (1,) and lam.shape == lam_g.shape
        if A is None:
            assert lam.shape == (0,)
            assert abs(qdd[0] - qdd_g[0]) <= ROUND_OFF * abs(qdd_g[0])
            assert qdd[0] == pytest.approx(rhs / m, rel=1e-14)  # m q̈ = rhs
            continue
        a, b0 = A.item(), b.item()
        # λ = (b − a rhs/m) / (a²/m), q̈ = rhs/m + (a/m) λ: round-off relative to each sum's terms
        lam_scale = (abs(b0) + abs(a * rhs / m)) * m / (a * a)
        assert abs(lam[0] - lam_g[0]) <= ROUND_OFF * lam_scale
        qdd_scale = abs(rhs / m) + abs(a / m * lam_g[0])
        assert abs(qdd[0] - qdd_g[0]) <= ROUND_OFF * qdd_scale
        # the closed form of one joint on one row: A q̈ = b, then λ = (m q̈ − rhs) / a
        assert abs(qdd[0] - b0 / a) <= 1e-13 * qdd_scale
        assert abs(lam[0] - (m * b0 / a - rhs) / a) <= 1e-13 * lam_scale


@pytest.mark.parametrize("m", [0.0, -0.0, -2.0, -np.inf])
def test_a_non_positive_inertia_raises_as_the_general_solve(m):
    general = _general(_axis_plant())
    for A, b in ((None, None), (np.array([[0.5]]), np.array([1.0]))):
        with pytest.raises(SingularMatrixError) as fast:
            _solve_one_joint(1.0, m, A, b)
        with pytest.raises(SingularMatrixError) as slow:
            general._solve(SimpleNamespace(A=A, b=b), np.array([1.0]), np.array([[m]]))
        assert str(fast.value) == str(slow.value)
        assert str(fast.value).startswith("plant M(q): expected a symmetric positive definite matrix")


def test_a_constraint_that_does_not_hold_the_joint_raises_as_the_general_solve():
    """A plane whose normal is across the axis: A = D J_v = 0, A M⁻¹ Aᵀ = 0 is singular."""
    fast, slow = _axis_plant(normal=(0.0, 1.0, 0.0)), _general(_axis_plant(normal=(0.0, 1.0, 0.0)))
    q, qd = np.array([0.01]), np.array([0.2])
    errors = []
    for plant in (fast, slow):
        with pytest.raises(SingularMatrixError) as info:
            plant.solve(plant.terms(q, qd, 0.0), np.array([1.0]))
        errors.append(str(info.value))
    assert errors[0] == errors[1]
    assert errors[0].startswith("constraint matrix A M⁻¹ Aᵀ (constraint rows dependent or singular)")


def test_a_nan_inertia_gives_a_nan_acceleration_for_the_run_to_name():
    """As in the factorisation of the LAPACK the library is built on, NaN passes the positivity
    test: q̈ and λ are NaN, which the simulation reports (naming the time and the quantity)."""
    qdd, lam = _solve_one_joint(1.0, np.nan, np.array([[0.5]]), np.array([1.0]))
    assert np.isnan(qdd[0]) and np.isnan(lam[0])


def test_the_float_row_is_the_general_row():
    rng = np.random.default_rng(2)
    normals = [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.6, 0.8), (0.3, -0.2, 0.9)]
    for i in range(2000):
        rc = PlaneConstraint("w", "tip", normals[i % 4], point=rng.normal(size=3), motion=Sine(0.05, 0.5))
        x = rng.normal(size=18) * 10.0 ** rng.uniform(-4, 4, 18)
        x[rng.integers(0, 3, 18) == 0] = 0.0
        fs = SimpleNamespace(p=x[:3], v=x[3:9], J=x[9:15, None], Jdqd=np.concatenate([x[15:], x[:3]]))
        t, wb = rng.uniform(0.0, 4.0), [0.0, 200.0][i % 2]
        D, A, b, phi = _plane_row_one_joint(rc, fs, t, wb)
        D_g, A_g, b_g, phi_g = _constraint_rows(rc, fs, t, wb)
        assert A.shape == A_g.shape == (1, 1) and b.shape == b_g.shape == phi.shape == (1,)
        assert np.array_equal(D, D_g) and np.array_equal(phi, phi_g)
        n = rc.normal
        assert abs(A[0, 0] - A_g[0, 0]) <= ROUND_OFF * float(np.abs(n) @ np.abs(fs.J[:3, 0]))
        phid_terms = float(np.abs(n) @ np.abs(fs.v[:3])) + 0.05 * np.pi  # |D ṗ| + |ṡ| at most
        b_terms = (float(np.abs(n) @ np.abs(fs.Jdqd[:3])) + 0.05 * np.pi**2 + 2.0 * wb * phid_terms
                   + wb * wb * abs(phi_g[0]))
        assert abs(b[0] - b_g[0]) <= 4 * ROUND_OFF * b_terms


def _pressing_axis() -> SimulationSetup:
    """The linear axis held on a plate moving as 2 mm sin(2π 3 t), pressed by 20 N."""
    plant = _axis_plant(motion=Sine(2e-3, 3.0))
    ctrl = DisturbanceFeedbackForceControl(LinearAxis(0.3, 2.0), "tip", normal=[1, 0, 0], K_p=0.5, K_i=20.0)
    return SimulationSetup(plant=plant, controller=ctrl, q0=[0.0], duration=0.2, control_rate_hz=1000.0, substeps=2,
                           reference=ReferenceGenerator(ReferencePlan(wrench_origin=(20.0, 0, 0, 0, 0, 0))),
                           force_sensors=[ForceSensorSpec("ft", "tip", cutoff_hz=50.0)],
                           accelerometers=[AccelerometerSpec("acc", "tip")])


def _one_link_testbed() -> SimulationSetup:
    """ohkami-feedback-robustness: the 1-link arm on the moving plate, 0.2 s of it."""
    setup = get_scenario("ohkami-feedback-robustness").build()
    setup.duration = 0.2
    return setup


@pytest.mark.parametrize("make", [_pressing_axis, _one_link_testbed])
def test_a_constrained_one_joint_run_is_the_general_path_run(make):
    fast_setup, slow_setup = make(), make()
    assert fast_setup.plant._one_joint and fast_setup.plant._plane_one_joint
    _general(slow_setup.plant)
    fast, slow = simulate(fast_setup), simulate(slow_setup)
    assert list(fast.columns) == list(slow.columns)
    for name in fast.columns:
        x, y = np.asarray(fast[name], dtype=float), np.asarray(slow[name], dtype=float)
        scale = float(np.max(np.abs(y))) if y.size else 0.0
        np.testing.assert_allclose(x, y, rtol=0.0, atol=1e-12 * scale, err_msg=name)
    force = np.asarray(fast["h_true_plate"], dtype=float)
    assert np.ptp(np.linalg.norm(force, axis=1)) > 0.1  # the plate moves the constraint force: a run that tests something


def test_one_joint_forward_dynamics_is_the_cholesky_solve():
    """The free-motion q̈ = M⁻¹ (τ − h) of a robot of one joint (the base model's
    ``forward_dynamics`` on a one-link arm, the linear axis's ``forward_dynamics_at``) in
    floats: LAPACK's solve and the closed form (τ − h) / m, to round-off."""
    from forcecontrol._linalg import spd_solve
    from forcecontrol.robots import PlanarArm
    from forcecontrol.robots.base import RobotModel

    rng = np.random.default_rng(7)
    arm = PlanarArm([0.4], [1.3], com=[0.2], inertias=[0.01], joint_damping=[0.3])
    axis = LinearAxis(0.3, 2.0, axis=(0.0, 0.0, 1.0))
    for _ in range(200):
        q, qd, tau = rng.normal(size=1), rng.normal(size=1), rng.normal(size=1) * 10.0 ** rng.uniform(-6, 6)
        st = arm.state(q, qd)
        qdd = RobotModel.forward_dynamics(arm, st, tau)
        lapack = spd_solve(st.M, tau - st.tau_bias)
        np.testing.assert_allclose(qdd, lapack, rtol=ROUND_OFF, atol=0.0)
        np.testing.assert_allclose(qdd, (tau - st.tau_bias) / st.M[0, 0], rtol=4 * ROUND_OFF, atol=0.0)
        ast = axis.state(q, qd)
        np.testing.assert_allclose(axis.forward_dynamics_at(q, qd, tau), spd_solve(ast.M, tau - ast.tau_bias),
                                   rtol=ROUND_OFF, atol=0.0)
        np.testing.assert_allclose(axis.forward_dynamics_at(q, qd, tau), (tau - ast.tau_bias) / 0.3,
                                   rtol=4 * ROUND_OFF, atol=0.0)


def test_one_joint_forward_dynamics_refuses_a_torque_of_another_length():
    from forcecontrol.errors import ShapeError
    from forcecontrol.robots import PlanarArm
    from forcecontrol.robots.base import RobotModel

    axis = LinearAxis(0.3, 2.0)
    with pytest.raises(ShapeError, match=r"tau: expected .* shape \(1,\), got shape \(2,\)"):
        axis.forward_dynamics_at(np.zeros(1), np.zeros(1), np.ones(2))
    arm = PlanarArm([0.4], [1.3])
    with pytest.raises(ValueError):  # LAPACK's own shape error, as before the float path
        RobotModel.forward_dynamics(arm, arm.state(np.zeros(1), np.zeros(1)), np.ones(2))

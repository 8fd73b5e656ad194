"""The simulation loop's cheaper paths give the numbers of the paths they stand for, bit for
bit: a physics step on the frames against :meth:`Plant.solve` on :meth:`Plant.terms` (in
and out of a contact's friction, on a closed-form arm and on the axis), a constraint's
rows evaluated together against its four methods, a force sensor's rotation against the
concatenation it replaces, the axis's compiled state against its Python closed form (equal values)."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments import Coulomb, KelvinVoigt, PlaneConstraint, PlaneContact
from forcecontrol.environments.base import RigidConstraint
from forcecontrol.profiles import Sine
from forcecontrol.robots import LinearAxis, chiaverini_2link
from forcecontrol.sim import Plant
from forcecontrol.sim.sensors import reading_from_wrench, wrench_from_reading

DT = 1e-4


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _plant(robot, frame, q, normal, depth, friction=None):
    p = robot.frame_state(q, np.zeros(robot.nq), frame).p
    n = np.asarray(normal, dtype=float)
    contact = PlaneContact("surface", frame, normal=n, point=p - depth * n, law=KelvinVoigt(1e4, 50.0),
                           friction=friction)
    plant = Plant(robot, [contact])
    plant.set_step(DT, "semi-implicit-euler")
    plant.reset()
    return plant


def _cases():
    arm = chiaverini_2link()
    q2 = np.array([-0.6, 1.6])
    for depth in (-1e-3, 2e-3):  # apart, pressing
        yield f"2-link {depth:+g}", _plant(arm, "tip", q2, (1.0, 0.0, 0.0), depth), q2, np.array([0.4, -0.7])
    axis = LinearAxis(2.0, 3.0)
    q1 = np.array([0.01])
    for depth in (-1e-3, 2e-3):
        yield f"axis {depth:+g}", _plant(axis, "tip", q1, (1.0, 0.0, 0.0), depth), q1, np.array([0.05])


@pytest.mark.parametrize("name, plant, q, qd", list(_cases()), ids=lambda v: v if isinstance(v, str) else "")
def test_a_frictionless_step_on_the_frames_is_the_solve_on_the_terms(name, plant, q, qd):
    tau = np.linspace(1.0, 2.0, plant.robot.nq)
    reference = plant.solve(plant.terms(q, qd, 0.0), tau)[0]
    assert _same(plant._qdd(q, qd, 0.0, tau), reference)
    for a, b in zip(plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau), plant.step(
            "semi-implicit-euler", q, qd, 0.0, DT, tau, plant.terms(q, qd, 0.0))):
        assert _same(a, b)


def test_a_frictional_contact_goes_to_the_solve_and_the_next_step_starts_there():
    arm = chiaverini_2link()
    q, qd, tau = np.array([-0.6, 1.6]), np.array([0.3, 0.2]), np.array([1.0, -2.0])
    plant = _plant(arm, "tip", q, (1.0, 0.0, 0.0), 2e-3, friction=Coulomb(0.3, v_reg=0.02))
    assert plant.terms(q, qd, 0.0).friction  # pressing: the friction is in the solve
    reference = plant.solve(plant.terms(q, qd, 0.0), tau)[0]
    assert not plant._friction_last_step
    assert _same(plant._qdd(q, qd, 0.0, tau), reference)  # found on the frames, then solved
    assert plant._friction_last_step
    assert _same(plant._qdd(q, qd, 0.0, tau), reference)  # solved at once
    q_free = q + np.array([0.2, 0.0])  # the tip leaves the plane: no friction, the frames' path again
    assert not plant.terms(q_free, qd, 0.0).friction
    free = plant.solve(plant.terms(q_free, qd, 0.0), tau)[0]
    assert _same(plant._qdd(q_free, qd, 0.0, tau), free)
    assert not plant._friction_last_step
    assert _same(plant._qdd(q_free, qd, 0.0, tau), free)
    plant._friction_last_step = True
    plant.reset()
    assert not plant._friction_last_step


def test_a_plane_constraints_rows_together_are_its_four_methods():
    rc = PlaneConstraint("wall", "tip", normal=(0.6, 0.8, 0.0), point=(0.1, 0.2, 0.0), motion=Sine(0.05, 0.5))
    rng = np.random.default_rng(4)
    for _ in range(20):
        p, pd, t = rng.normal(0.0, 1.0, 3), rng.normal(0.0, 1.0, 3), float(rng.uniform(0.0, 3.0))
        together = rc.evaluate(p, pd, t)
        apart = (rc.D(p, t), rc.phi(p, t), rc.phi_t(p, t), rc.gamma(p, pd, t))
        assert all(_same(a, b) for a, b in zip(together, apart))


def test_the_default_evaluate_is_the_four_methods():
    class Sphere(RigidConstraint):  # |p| = 1: a constraint whose D depends on p
        name, frame, rows = "sphere", "tip", 1

        def phi(self, p, t):
            return np.array([p @ p - 1.0])

        def D(self, p, t):
            return 2.0 * p[None, :]

        def phi_t(self, p, t):
            return np.zeros(1)

        def gamma(self, p, pd, t):
            return np.array([2.0 * pd @ pd])

    p, pd = np.array([0.3, 0.4, 0.5]), np.array([1.0, -2.0, 0.5])
    D, phi, phi_t, gamma = Sphere().evaluate(p, pd, 0.0)
    assert _same(D, 2.0 * p[None, :]) and _same(phi, [p @ p - 1.0]) and _same(phi_t, np.zeros(1))
    assert _same(gamma, [2.0 * pd @ pd])


def test_a_sensors_rotation_is_the_concatenation_it_replaces():
    rng = np.random.default_rng(9)
    for k in range(50):
        a = rng.normal(size=3)
        a *= rng.uniform(0.0, 3.0) / np.linalg.norm(a)
        K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        R = np.eye(3) + np.sin(np.linalg.norm(a)) / np.linalg.norm(a) * K + \
            (1.0 - np.cos(np.linalg.norm(a))) / np.linalg.norm(a) ** 2 * K @ K
        h = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 3)
        if k % 5 == 0:
            h[[1, 4]] = (0.0, -0.0)  # zeros of both signs
        R_SW = R.T
        assert _same(reading_from_wrench(h, R), -np.concatenate((R_SW @ h[:3], R_SW @ h[3:])))
        assert _same(wrench_from_reading(h, R), -np.concatenate((R @ h[:3], R @ h[3:])))


def test_the_axis_state_is_its_own_read_only_copy_and_the_closed_form():
    spec = dict(mass=3.0, damping=4.0, axis=(0.0, 0.6, 0.8), origin=(0.1, -0.2, 0.3), gravity=(0.0, 0.0, -9.81))
    pytest.importorskip("numba")
    fast, plain = LinearAxis(**spec, compiled=True), LinearAxis(**spec, compiled=False)
    q, qd = np.array([0.12]), np.array([-0.4])
    st, ref = fast.state(q, qd, ("tip",)), plain.state(q, qd, ("tip",))
    for name in ("q", "qd", "M", "tau_bias", "g"):
        assert np.array_equal(getattr(st, name), getattr(ref, name)), name
    for x, y in zip(st.frame("tip"), ref.frame("tip")):  # equal values (the kernel's v = a q̇ keeps a zero's sign)
        assert np.array_equal(x, y)
    for a in (st.q, st.qd, st.M, st.tau_bias, st.g, *st.frame("tip")):
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0
    q += 1.0
    qd += 1.0
    assert st.q[0] == 0.12 and st.qd[0] == -0.4


def test_the_controllers_internals_are_assembled_row_by_row_zero_padded():
    from types import SimpleNamespace

    from forcecontrol.sim.run_log import RunLog

    plant = Plant(LinearAxis(2.0))
    log = RunLog(plant, 4, 1e-3, (), (), ())
    q = np.zeros(1)
    terms = plant.terms(q, q, 0.0)
    ref, obs = SimpleNamespace(p_d=np.zeros(3), h_d=np.zeros(6)), SimpleNamespace(wrenches={}, accelerations={})
    rows = [{"a": [1.0], "c": np.array([1.0, 2.0])},
            {"a": [2.0], "b": np.array([[1.0, 2.0], [3.0, 4.0]]), "c": np.array([3.0, 4.0])},
            {"a": [3.0, 4.0], "b": np.eye(2), "c": np.array([5.0, 6.0])},
            {"a": 5.0, "b": np.ones((2, 2)), "c": np.array([7.0, 8.0])}]
    for k, internals in enumerate(rows):
        log.record(k, q, q, q, q, ref, terms, np.zeros((0, 6)), obs, internals)
    result = log.result(None, {}, SimpleNamespace())
    assert np.array_equal(result["ctrl.a"], [[1.0, 0.0], [2.0, 0.0], [3.0, 4.0], [5.0, 0.0]])  # widened at row 2
    assert np.array_equal(result["ctrl.b"], [[0.0] * 4, [1.0, 2.0, 3.0, 4.0], [1.0, 0.0, 0.0, 1.0], [1.0] * 4])
    assert np.array_equal(result["ctrl.c"], [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]])
    assert result.columns["ctrl.b"].labels == ("0", "1", "2", "3")


def test_a_plane_constraint_subclass_keeps_its_own_methods():
    class Tilted(PlaneConstraint):  # Φ offset by 1 cm: evaluate must call the redefined phi
        def phi(self, p, t):
            return super().phi(p, t) + 0.01

    rc = Tilted("wall", "tip", normal=(0.0, 1.0, 0.0), point=(0.0, 0.0, 0.0), motion=Sine(0.05, 0.5))
    p, pd = np.array([0.1, 0.2, 0.3]), np.array([0.0, 1.0, 0.0])
    assert _same(rc.evaluate(p, pd, 0.3)[1], rc.phi(p, 0.3))


def test_the_lag_gain_follows_its_time_constant():
    import math

    from forcecontrol.sim.actuators import ActuatorSpec, Actuators

    act = Actuators(ActuatorSpec(lag_time_constant=0.01), 1, np.array([100.0]), 1e-3)
    act.reset(np.zeros(1))
    act.command(np.array([10.0]))
    act.advance(1e-3)
    act.T = 0.02  # changed between steps: the next step's gains are the new T's
    before = act.applied.copy()
    held = act.advance(1e-3)
    x = 1e-3 / 0.02
    assert act.applied[0] == pytest.approx(before[0] + (1.0 - math.exp(-x)) * (10.0 - before[0]), rel=1e-15)
    assert held[0] == pytest.approx(before[0] + (1.0 - (1.0 - math.exp(-x)) / x) * (10.0 - before[0]), rel=1e-12)

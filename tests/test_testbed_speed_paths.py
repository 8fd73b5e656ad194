"""The cheaper paths of the closed-form testbeds' control step give the floats of the paths
they replace, bit for bit (the signs of zeros included): the projection on a world-axis
normal, the sensor's rotation by the shared identity, the linear axis's state and its lean
physics step, the run log's internals written in place."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from forcecontrol.control.constrained_link import DisturbanceFeedbackForceControl
from forcecontrol.environments import LinearSpring, PlaneContact
from forcecontrol.errors import ShapeError
from forcecontrol.profiles import Sine
from forcecontrol.robots import LinearAxis
from forcecontrol.robots.state import IDENTITY_ROTATION
from forcecontrol.sim import Plant, SimulationSetup, simulate
from forcecontrol.sim.run_log import RunLog
from forcecontrol.sim.sensors import reading_from_wrench, wrench_from_reading
from forcecontrol.sim.trajectories import ReferenceGenerator, ReferencePlan


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _vectors(rng, size, count):
    """Random vectors over many magnitudes, with zeros of both signs."""
    for _ in range(count):
        x = rng.normal(size=size) * 10.0 ** rng.uniform(-200, 200, size)
        pick = rng.integers(0, 4, size)
        x[pick == 1], x[pick == 2] = 0.0, -0.0
        yield x


@pytest.mark.parametrize("normal", [(1, 0, 0), (0, 1, 0), (0, 0, -1), (0.0, 0.6, 0.8)])
def test_the_projection_on_the_normal_is_the_dot_product(normal):
    ctrl = DisturbanceFeedbackForceControl(LinearAxis(1.0, axis=normal), "tip", normal=normal, K_p=0.1, K_i=0.0)
    assert (ctrl._along_normal.axis is None) == (normal == (0.0, 0.6, 0.8))
    n = ctrl.normal
    for x in _vectors(np.random.default_rng(1), 6, 300):
        assert _same(ctrl._along_normal(x), float(n @ x[:3]))
        assert _same(ctrl._along_normal(x[:3]), float(n @ x[:3]))
    for bad in (np.array([np.inf, 1.0, 2.0]), np.array([1.0, np.nan, 0.0]), np.array([0.0, -np.inf, 3.0])):
        with np.errstate(invalid="ignore"):
            a, b = ctrl._along_normal(bad), float(n @ bad)
        assert a == b or (np.isnan(a) and np.isnan(b))


def test_the_rotation_by_the_shared_identity_is_the_products():
    I_fresh = np.eye(3)  # the same matrix, not the shared array: the products
    for h in _vectors(np.random.default_rng(2), 6, 500):
        assert _same(reading_from_wrench(h, IDENTITY_ROTATION), reading_from_wrench(h, I_fresh))
        assert _same(wrench_from_reading(h, IDENTITY_ROTATION), wrench_from_reading(h, I_fresh))
    with np.errstate(invalid="ignore"):
        bad = np.array([np.inf, 1.0, 2.0, 3.0, np.nan, 0.0])
        assert np.array_equal(wrench_from_reading(bad, IDENTITY_ROTATION), wrench_from_reading(bad, I_fresh),
                              equal_nan=True)
    assert not IDENTITY_ROTATION.flags.writeable


@pytest.mark.parametrize("compiled", [False, True])
def test_the_axis_state_is_the_closed_form(compiled):
    if compiled:
        pytest.importorskip("numba")
    axis = LinearAxis(3.0, 4.0, axis=(0.0, 0.6, 0.8), origin=(0.1, -0.2, 0.3), gravity=(0.0, 0.0, -9.81),
                      compiled=compiled)
    a, o = axis.axis, axis.origin
    g = -3.0 * float(axis.gravity @ a)
    for x in _vectors(np.random.default_rng(3), 2, 100):
        q, qd = x[:1] * 1e-198, x[1:] * 1e-198  # within a few orders of 1
        st = axis.state(q, qd, ("tip",))
        fs = st.frame("tip")
        assert _same(fs.p, o + q[0] * a) and _same(fs.v[:3], a * qd[0]) and _same(fs.v[3:], np.zeros(3))
        assert _same(fs.J[:3, 0], a) and _same(fs.J[3:], np.zeros((3, 1))) and _same(fs.R, np.eye(3))
        assert _same(fs.Jdqd, np.zeros(6))
        assert _same(st.M, [[3.0]]) and _same(st.g, [g]) and _same(st.tau_bias, 4.0 * qd + g)
        assert _same(st.q, q) and _same(st.qd, qd) and st.q is not q
        for arr in (st.q, st.qd, st.M, st.tau_bias, st.g, *fs):
            assert not arr.flags.writeable


def test_the_axis_lean_step_is_its_state():
    axis = LinearAxis(2.0, 0.5, axis=(0.0, 1.0, 0.0), gravity=(0.0, -9.81, 0.0))
    assert axis.lean_step
    for x in _vectors(np.random.default_rng(4), 3, 100):
        q, qd, tau = x[:1] * 1e-198, x[1:2] * 1e-198, x[2:] * 1e-198
        st = axis.state(q, qd, ("tip",), dynamics=False)
        assert all(_same(u, v) for u, v in zip(axis.step_frames(q, qd, ("tip",))["tip"], st.frame("tip")))
        assert _same(axis.forward_dynamics_at(q, qd, tau), axis.forward_dynamics(st, tau))
    with pytest.raises(ShapeError, match="q, qd: expected vectors of 1 entries"):
        axis.step_frames(np.zeros(2), np.zeros(2), ("tip",))
    with pytest.raises(ShapeError, match="q, qd: expected vectors of 1 entries"):
        axis.forward_dynamics_at(np.zeros(2), np.zeros(1), np.zeros(1))


class _StateStepAxis(LinearAxis):
    """The axis whose physics steps go through its full state (the path the lean one replaces)."""

    lean_step = False


def _pressing_run(robot_type):
    J, b, k = 0.3, 20.0, 1.8e4
    wall = PlaneContact("wall", "tip", [1, 0, 0], [-20.0 / k, 0, 0], LinearSpring(k), motion=Sine(1e-4, 30.0))
    ctrl = DisturbanceFeedbackForceControl(LinearAxis(J, b), "tip", normal=[1, 0, 0], K_p=0.5, K_i=20.0)
    setup = SimulationSetup(plant=Plant(robot_type(J, b), [wall]), controller=ctrl, q0=[0.0], duration=0.05,
                            reference=ReferenceGenerator(ReferencePlan(wrench_origin=(20.0, 0, 0, 0, 0, 0))),
                            control_rate_hz=1000.0, substeps=4)
    from forcecontrol.sim.sensors import AccelerometerSpec, ForceSensorSpec

    setup.force_sensors = [ForceSensorSpec("ft", "tip", cutoff_hz=50.0)]
    setup.accelerometers = [AccelerometerSpec("acc", "tip")]
    return simulate(setup)


def test_a_run_on_the_lean_step_is_the_run_on_the_state():
    lean, full = _pressing_run(LinearAxis), _pressing_run(_StateStepAxis)
    assert list(lean.columns) == list(full.columns)
    for name in lean.columns:
        assert _same(lean[name], full[name]), name
    assert np.ptp(lean["h_true_wall"][:, 0]) > 0.1  # the wall moves the force: a run that tests something


def test_the_internals_keep_their_order_and_rows_when_written_in_place():
    plant = Plant(LinearAxis(2.0))
    log = RunLog(plant, 4, 1e-3, (), (), ())
    q = np.zeros(1)
    terms = plant.terms(q, q, 0.0)
    ref, obs = SimpleNamespace(p_d=np.zeros(3), h_d=np.zeros(6)), SimpleNamespace(wrenches={}, accelerations={})
    rows = [{"dense": np.array([1.0, 2.0]), "ragged": np.array([1.0])},
            {"dense": np.array([3.0, 4.0]), "ragged": np.array([2.0, 3.0]), "late": np.array([7.0])},
            {"dense": np.array([5, 6]), "ragged": np.array([4.0]), "late": np.array([8.0])},
            {"dense": np.array([7.0, 8.0]), "ragged": np.array([5.0])}]
    for k, internals in enumerate(rows):
        log.record(k, q, q, q, q, ref, terms, np.zeros((0, 6)), obs, internals)
    result = log.result(None, {}, SimpleNamespace())
    assert [c for c in result.columns if c.startswith("ctrl.")] == ["ctrl.dense", "ctrl.ragged", "ctrl.late"]
    assert _same(result["ctrl.dense"], [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]])
    assert _same(result["ctrl.ragged"], [[1.0, 0.0], [2.0, 3.0], [4.0, 0.0], [5.0, 0.0]])
    assert _same(result["ctrl.late"], [[0.0], [7.0], [8.0], [0.0]])  # zeros before it and after


def test_the_law_reads_a_reference_or_reading_given_as_a_list():
    """A Reference's h_d (or a reading) given as a list is read as its floats, as the dot
    product read it: the same torque as for the arrays."""
    from forcecontrol.control.signals import Observation, Reference

    def torque(h_d, h):
        law = DisturbanceFeedbackForceControl(LinearAxis(1.0), "tip", normal=(1.0, 0.0, 0.0), K_p=0.1, K_i=0.0,
                                              nonlinear=False)
        obs = Observation(0.0, np.zeros(1), np.zeros(1), wrenches={"ft": h})
        law.reset(obs)
        return law.step(0.0, obs, Reference(h_d=h_d))

    arrays = torque(np.array([10.0, 0, 0, 0, 0, 0]), np.array([9.0, 0, 0, 0, 0, 0]))
    lists = torque([10.0, 0, 0, 0, 0, 0], [9.0, 0, 0, 0, 0, 0])
    assert _same(lists, arrays) and arrays[0] == 10.0 + 0.1 * 1.0

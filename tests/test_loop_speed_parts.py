"""The loop's cheaper paths for its sensors, actuators and log give the numbers of the
expressions they stand for, bit for bit: a force sensor's rotation by ``np.dot`` and by
``np.matmul`` in every memory layout, a one-joint lag step in floats and as arrays, the
unlimited saturation and the clip, an observation assembled field by field and by its
constructor, one joint's command limits, an explicit loop's torque on one joint."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from forcecontrol.control.signals import Observation
from forcecontrol.sim.actuators import ActuatorSpec, Actuators
from forcecontrol.sim.sensors import reading_from_wrench, wrench_from_reading


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _rotation(rng: np.random.Generator) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def _layouts(R: np.ndarray):
    """R in C order, in Fortran order, as a view with a row stride of 4 and with steps of 2
    (the last two outside the BLAS layouts of the fast product)."""
    big = np.zeros((4, 4))
    big[:3, :3] = R
    wide = np.zeros((6, 6))
    wide[::2, ::2] = R
    return R, np.asfortranarray(R), big[:3, :3], wide[::2, ::2]


def test_a_sensors_rotation_in_every_layout_is_the_matmul_concatenation():
    rng = np.random.default_rng(3)
    for k in range(40):
        R = _rotation(rng)
        h = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 3)
        if k % 4 == 0:
            h[[0, 5]] = (-0.0, 0.0)  # zeros of both signs
        strided = np.zeros(12)
        strided[::2] = h
        for M in _layouts(R):
            for w in (h, strided[::2]):  # in one block, and with a stride of two
                expected = -np.concatenate((np.matmul(M, w[:3]), np.matmul(M, w[3:])))
                assert _same(wrench_from_reading(w, M), expected)
                expected = -np.concatenate((np.matmul(M.T, w[:3]), np.matmul(M.T, w[3:])))
                assert _same(reading_from_wrench(w, M), expected)


def _lagged(n: int, limits, gain_T: float = 0.01):
    act = Actuators(ActuatorSpec(tau_limits=limits, lag_time_constant=gain_T), n, np.full(n, 5.0), 1e-3)
    act.reset(np.linspace(-1.0, 1.0, n))
    return act


@pytest.mark.parametrize("tau", [7.25, -0.0, 1e-300, -3.5e8])
def test_a_one_joint_lag_step_in_floats_is_the_array_expression(tau):
    """The one joint's lag in Python floats is the several joints' array expression, bit for
    bit: the held mean and the state at the step's end (a joint of a two-joint bank)."""
    one, two = _lagged(1, None), _lagged(2, None)
    one.reset(np.array([-1.0]))
    two.reset(np.array([-1.0, 0.5]))
    one.command(np.array([tau]))
    two.command(np.array([tau, 1.0]))
    for _ in range(5):
        held_one, held_two = one.advance(2.5e-4), two.advance(2.5e-4)
        assert _same(held_one, held_two[:1]) and _same(one.applied, two.applied[:1])


def test_an_unlimited_saturation_is_the_clip_and_the_target_is_the_actuators_own():
    tau = np.array([3.0, -0.0, -1e300, 0.0, 2.5])
    unlimited = Actuators(ActuatorSpec(tau_limits=None), 5, np.zeros(5), 1e-3)
    unlimited.reset()
    unlimited.command(tau)
    assert _same(unlimited.target, np.minimum(np.maximum(tau, -np.inf), np.inf))
    tau[0] = 99.0  # the caller's array changed afterwards: the target is not
    assert unlimited.target[0] == 3.0
    limited = Actuators(ActuatorSpec(tau_limits=[1.0, 1.0, 1.0, np.inf, 2.0]), 5, np.zeros(5), 1e-3)
    limited.reset()
    limited.command(tau)
    assert _same(limited.target, [1.0, -0.0, -1.0, 0.0, 2.0])


def test_an_observation_of_its_readings_is_the_constructors():
    q, qd = np.array([0.1, 0.2]), np.array([-0.3, 0.4])
    w, a = {"ft": np.arange(6.0)}, {"acc": np.ones(3)}
    fast, made = Observation.of_readings(0.5, q, qd, w, a), Observation(0.5, q, qd, w, a)
    assert fast == made and repr(fast) == repr(made)
    assert all(getattr(fast, f.name) is getattr(made, f.name) for f in dataclasses.fields(Observation))
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.t = 1.0  # type: ignore[misc]
    assert dataclasses.replace(fast, t=0.6).t == 0.6 and fast.wrench() is w["ft"]


def test_a_one_joint_command_takes_the_same_limits_as_each_joint_of_two():
    """The one-joint test of the effort and rate bounds against the joint-by-joint maps: a
    command at a limit passes as it is, one ulp beyond is clipped, on one joint as on two."""
    from forcecontrol.control.safety import SafetyLayer
    from forcecontrol.robots import PlanarArm

    def layer(n):
        arm = PlanarArm([0.5] * n, [1.0] * n, tau_limits=[10.0] * n, gravity=[0.0, 0.0, 0.0])
        return SafetyLayer(rate_limits=[8.0] * n).bind(arm)  # 8 N m/s × 0.125 s: 1 N m a step

    one, two = layer(1), layer(2)
    commands = [10.0, np.nextafter(10.0, 20.0), 9.0, 10.0, 8.0, np.nextafter(7.0, 0.0), -0.0, 1e-3]
    for k, x in enumerate(commands):
        t = k * 0.125
        tau1, tau2 = np.array([x]), np.array([x, 0.0])
        out1, out2 = one.limit(t, tau1), two.limit(t, tau2)
        assert _same(out1, out2[:1]) and (out1 is tau1) == (out2 is tau2)
        assert one.saturated == two.saturated
    assert one.report()["clipped_effort"] == two.report()["clipped_effort"][:1] == [1]
    # 10 → 10 (the first), 10⁺ → 10 (effort), 9 and 10 (a change of exactly 1 N m), then
    # 8, 7⁻, −0 and 0.001 each clipped to 1 N m below the last: 9, 8, 7, 6
    assert one.report()["clipped_rate"] == two.report()["clipped_rate"][:1] == [4]
    assert out1.tolist() == [6.0]


@pytest.mark.parametrize("normal", [(1, 0, 0), (0, -1, 0), (0, 0, 1), (0.0, 0.6, 0.8)])
def test_an_explicit_loops_torque_on_one_joint_is_the_array_product(normal):
    from types import SimpleNamespace

    from forcecontrol.control import ExplicitForceControl
    from forcecontrol.robots import LinearAxis

    ctrl = ExplicitForceControl(LinearAxis(2.0, 0.5), "tip", normal=normal, K_f=0.3)
    assert ctrl._float_torque == (normal != (0.0, 0.6, 0.8))
    n = ctrl.normal
    rng = np.random.default_rng(5)
    for k in range(300):
        J = rng.normal(size=(6, 1)) * 10.0 ** rng.uniform(-150, 150, (6, 1))
        J[rng.integers(0, 3, (6, 1)) == 1] = (0.0, -0.0)[k % 2]  # zeros of both signs
        g = np.array([(0.0, -0.0, rng.normal())[k % 3]])
        u = {0: 0.0, 1: -0.0}.get(k % 7, rng.normal() * 10.0 ** rng.uniform(-150, 150))
        st = SimpleNamespace(frames={"tip": SimpleNamespace(J=J)}, g=g)
        assert _same(ctrl._torque(st, u), J[:3].T @ (u * n) + g)


def test_an_explicit_loop_on_two_joints_keeps_the_array_product():
    from forcecontrol.control import ExplicitForceControl
    from forcecontrol.robots import PlanarArm

    ctrl = ExplicitForceControl(PlanarArm([0.5, 0.5], [1.0, 1.0]), "tip", normal=(1, 0, 0), K_f=0.3)
    assert not ctrl._float_torque
    q, qd = np.array([-0.6, 1.6]), np.zeros(2)
    obs = Observation(0.0, q, qd, {"ft": np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0])})
    from forcecontrol.control import Reference

    tau = ctrl.compute(0.0, obs, Reference(h_d=np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])))
    st = ctrl.model.state(q, qd, ("tip",))
    assert _same(tau, st.frames["tip"].J[:3].T @ (0.3 * 3.0 * ctrl.normal) + st.g)


@pytest.mark.parametrize("law", ["explicit", "disturbance feedback"])
def test_a_normal_assigned_after_construction_is_the_one_the_law_projects_on(law):
    """The projection on the normal is made from it once; a normal assigned later is
    validated and projected on, and the normal in use cannot be written in place."""
    from forcecontrol.control import DisturbanceFeedbackForceControl, ExplicitForceControl, Reference
    from forcecontrol.errors import ConfigError
    from forcecontrol.robots import LinearAxis

    axis = LinearAxis(2.0, 0.5, axis=(0.0, 0.0, 1.0))
    if law == "explicit":
        ctrl = ExplicitForceControl(axis, "tip", normal=(1, 0, 0), K_f=0.5)
    else:
        ctrl = DisturbanceFeedbackForceControl(axis, "tip", normal=(1, 0, 0), K_p=0.5, K_i=0.0, nonlinear=False)
    ctrl.normal = (0, 0, 1)
    obs = Observation(0.0, np.zeros(1), np.zeros(1), {"ft": np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])})
    ref = Reference(h_d=np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]))
    assert ctrl._along_normal(obs.wrench()) == 2.0 and ctrl._along_normal(ref.h_d) == 10.0
    if law == "explicit":  # u = K_f (10 − 2) N along z, the axis: τ = J_vᵀ (u n) + g(q) = u + g
        st = axis.state(np.zeros(1), np.zeros(1), ("tip",))
        assert ctrl.compute(0.0, obs, ref).tolist() == [0.5 * 8.0 + st.g.item()]
    with pytest.raises(ValueError, match="read-only"):
        ctrl.normal[0] = 1.0
    with pytest.raises(ConfigError, match="normal"):
        ctrl.normal = (0, 0, 0)

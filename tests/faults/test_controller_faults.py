"""The controller faults of issue 14: bad sensor readings, bad models, bad inputs, limits.

Each case names the fault and asserts the behaviour: which error (type and the field or
limit its message names), which stop, what the controller keeps. Controllers are driven
directly with Observation/Reference (fast), the windup case by a short simulation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.control import (
    ExplicitForceControl,
    ForceRegulation,
    ImpedanceControl,
    ParallelForcePosition,
    PDGravity,
    Reference,
    ResolvedAcceleration,
)
from forcecontrol.control.safety import MAX_BAD_SAMPLES, SENSOR_RANGE, SafetyLayer
from forcecontrol.control.signals import Observation
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.errors import ConfigError, ControllerError, NonFiniteCommand, SafetyStop, ShapeError
from forcecontrol.profiles import Step
from forcecontrol.robots import PlanarArm, panda, puma560
from forcecontrol.sim import ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate

DT = 1e-3
ARM = PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1 / 48, 1 / 48], name="fault arm")
Q0 = np.array([-0.6, 1.6])
TCP = "panda_hand_tcp"
F_D = np.array([10.0, 0, 0, 0, 0, 0])  # 10 N along x
NAN_READING = np.array([math.nan, 0, 0, 0, 0, 0])


def _obs(t, h, q=Q0, qd=None):
    return Observation(t, q, np.zeros(len(q)) if qd is None else qd, {"ft": np.asarray(h, dtype=float)})


def _force_regulation():
    return ForceRegulation(ARM, "tip", K_Pp=2000.0, K_Fp=0.0, K_Ip=10.0, K_D=10.0)


def _drive(ctrl, readings, ref=None, q=Q0):
    """Step ctrl through readings (one per period); the torques."""
    ref = Reference(h_d=F_D) if ref is None else ref
    ctrl.reset(_obs(0.0, readings[0], q))
    return [ctrl.step(k * DT, _obs(k * DT, h, q), ref) for k, h in enumerate(readings)]


# -- sensor faults ---------------------------------------------------------------------------
def test_nan_reading_is_rejected_and_the_integrator_skips_it():
    """ForceRegulation, f = 4 N against f_d = 10 N: ∫Δf gains 6 N × dt per good sample
    and nothing on the NaN sample (once NaN for ever before the guard)."""
    good = np.array([4.0, 0, 0, 0, 0, 0])
    clean = _force_regulation()
    _drive(clean, [good] * 10)
    faulty = _force_regulation()
    taus = _drive(faulty, [good] * 5 + [NAN_READING] + [good] * 4)
    assert all(np.all(np.isfinite(t)) for t in taus)
    assert faulty.safety.report()["rejected_samples"] == {"ft": 1}
    # the integral: 8 good increments against 9 in the clean run (the first step has dt = 0)
    gain = 6.0 * DT * 10.0 / 2000.0  # K_Ip ΔI / K_Pp: the move of p_c per good sample [m]
    assert faulty.internals["p_c"][0] == pytest.approx(clean.internals["p_c"][0] - gain, abs=1e-12)


def test_inf_reading_is_rejected_and_parallel_force_position_stays_finite():
    ctrl = ParallelForcePosition(ARM, "tip", compensation="static", K_Pp=2000.0, K_D=10.0, K_Ip=10.0)
    inf = np.array([0, math.inf, 0, 0, 0, 0])
    _drive(ctrl, [np.zeros(6)] * 3 + [inf] + [np.zeros(6)] * 3)
    assert np.all(np.isfinite(ctrl.internals["p_c"]))
    assert ctrl.safety.report()["rejected_samples"] == {"ft": 1}


def test_saturated_sensor_beyond_its_range_is_rejected_then_stops_after_the_limit_of_bad_samples():
    beyond = np.array([0, 0, 1.01 * SENSOR_RANGE[0], 0, 0, 0])
    ctrl = _force_regulation()
    with pytest.raises(SafetyStop, match=rf"sensor 'ft': {MAX_BAD_SAMPLES} consecutive bad wrench samples") as info:
        _drive(ctrl, [np.zeros(6)] + [beyond] * MAX_BAD_SAMPLES)
    assert info.value.time == pytest.approx(MAX_BAD_SAMPLES * DT)


def test_a_force_beyond_the_force_limit_is_a_safe_stop_naming_the_sensor_and_limit():
    ctrl = _force_regulation()
    ctrl.safety = SafetyLayer(force_limit=100.0)
    ramp = [np.array([50.0 * k, 0, 0, 0, 0, 0]) for k in range(4)]  # plausible: 50 N per ms
    with pytest.raises(SafetyStop, match=r"sensor 'ft' force 100 N beyond the force limit 100 N"):
        _drive(ctrl, ramp)


def _panda_parallel():
    robot = panda()
    ctrl = ParallelForcePosition(robot, TCP, K_Pp=400.0, K_Dp=40.0, K_Ap=0.05, K_Vp=2.0, K_Po=400.0, K_Do=40.0)
    fs = robot.frame_state(robot.q_home, np.zeros(7), TCP)
    ref = Reference(p_d=fs.p, R_d=fs.R, h_d=np.array([0, 0, 10.0, 0, 0, 0]))
    return robot, ctrl, ref


def test_a_10kN_1ms_spike_leaves_the_compliant_frame_put_and_the_torque_within_the_panda_limits():
    robot, ctrl, ref = _panda_parallel()
    pressing = np.array([0, 0, 10.0, 0, 0, 0])  # f = f_d: the compliant frame has no cause to move
    spike = np.array([0, 0, 1e4, 0, 0, 0])
    readings = [pressing] * 5 + [spike] + [pressing] * 5
    taus = _drive(ctrl, readings, ref, robot.q_home)
    assert ctrl.internals["p_c"].tolist() == [0.0, 0.0, 0.0]
    assert np.max(np.abs(taus) / robot.tau_limits) <= 1.0
    assert ctrl.safety.report()["rejected_samples"] == {"ft": 1}


def test_witness_without_the_guard_the_spike_throws_the_compliant_frame_and_the_torque():
    robot, ctrl, ref = _panda_parallel()
    ctrl.safety = SafetyLayer.disabled()
    readings = [np.array([0, 0, 10.0, 0, 0, 0])] * 5 + [np.array([0, 0, 1e4, 0, 0, 0])] + [np.array([0, 0, 10.0, 0, 0, 0])] * 5
    taus = _drive(ctrl, readings, ref, robot.q_home)
    assert np.linalg.norm(ctrl.internals["p_c"]) > 0.5  # metres away within 5 ms
    assert np.max(np.abs(taus) / robot.tau_limits) > 1.0


def test_a_spike_within_the_range_is_rejected_by_the_rate_bound():
    ctrl = _force_regulation()
    spike = np.array([4000.0, 0, 0, 0, 0, 0])  # < 6250 N, but 4 kN in 1 ms > 1000 N + 1e6 N/s × 1 ms
    _drive(ctrl, [np.zeros(6)] * 3 + [spike] + [np.zeros(6)] * 2)
    assert ctrl.safety.report()["rejected_samples"] == {"ft": 1}


def test_dropout_of_the_limit_of_bad_samples_is_a_safe_stop():
    ctrl = _force_regulation()
    with pytest.raises(SafetyStop, match=rf"sensor 'ft': {MAX_BAD_SAMPLES} consecutive bad wrench samples \(limit {MAX_BAD_SAMPLES}\)"):
        _drive(ctrl, [np.zeros(6)] * 3 + [NAN_READING] * MAX_BAD_SAMPLES)


def test_dropout_one_sample_short_of_the_limit_recovers():
    ctrl = _force_regulation()
    good = np.array([4.0, 0, 0, 0, 0, 0])
    taus = _drive(ctrl, [good] * 3 + [NAN_READING] * (MAX_BAD_SAMPLES - 1) + [good] * 30)
    assert all(np.all(np.isfinite(t)) for t in taus)
    report = ctrl.safety.report()
    assert report["rejected_total"] == MAX_BAD_SAMPLES - 1
    # held: p_c moved only on the 2 + 30 good samples after the first
    assert ctrl.internals["p_c"][0] - _p_c_start() == pytest.approx(32 * 6.0 * DT * 10.0 / 2000.0, abs=1e-12)


def _p_c_start():
    ctrl = _force_regulation()
    _drive(ctrl, [np.array([4.0, 0, 0, 0, 0, 0])])
    return ctrl.internals["p_c"][0]


def test_stale_readings_during_a_dropout_are_the_last_good_one():
    """A stateless law (impedance with force measurement) during a dropout commands what it
    commanded on the last good reading: the held reading is the last good one, not zero."""
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), TCP)
    ctrl = ImpedanceControl(robot, TCP, K_Mp=2.0, K_Dp=200.0, K_Pp=1000.0)
    ref = Reference(p_d=fs.p, R_d=fs.R)
    last_good = np.array([0, 0, 7.0, 0, 0.1, 0])
    taus = _drive(ctrl, [last_good, last_good, NAN_READING, NAN_READING], ref, robot.q_home)
    np.testing.assert_array_equal(taus[2], taus[1])
    np.testing.assert_array_equal(taus[3], taus[1])


# -- model faults ----------------------------------------------------------------------------
def test_nan_torque_from_the_model_is_a_safe_stop_naming_the_joints():
    class NaNGravity(PlanarArm):
        def state(self, q, qd, frames=()):
            st = super().state(q, qd, frames)
            return st._replace(tau_bias=st.tau_bias * math.nan, g=st.g)

    arm = NaNGravity([0.5, 0.5], [1.0, 1.0], name="nan arm")
    ctrl = ResolvedAcceleration(arm, "tip", K_Pp=100.0, K_Dp=20.0)
    with pytest.raises(NonFiniteCommand, match=r"non-finite torque at t = 0 s on joints \[0, 1\]") as info:
        _drive(ctrl, [np.zeros(6)], Reference(p_d=np.array([0.5, 0.5, 0.0])))
    assert isinstance(info.value, ControllerError)


def test_puma_wrist_singularity_does_not_command_a_billion_newton_metres():
    """q5 = 1e-9: J is singular to 1e-9; undamped resolved acceleration asks ~1e9 N m."""
    robot = puma560()
    q = np.array([0.0, 0.5, -0.5, 0.0, 1e-9, 0.0])
    fs = robot.frame_state(q, np.zeros(6), "ee")
    ctrl = ResolvedAcceleration(robot, "ee", K_Pp=100.0, K_Dp=20.0, K_Po=100.0, K_Do=20.0)
    c, s = math.cos(0.1), math.sin(0.1)
    ref = Reference(p_d=fs.p + [0.01, 0, 0], R_d=fs.R @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]))
    ctrl.reset(Observation(0.0, q, np.zeros(6)))
    with pytest.raises(SafetyStop, match=r"joint \d torque -?\d\.\d+e\+0[6-9] N m beyond the hard limit"):
        ctrl.step(0.0, Observation(0.0, q, np.zeros(6)), ref)


def test_panda_stretched_arm_singular_jacobian_is_a_controller_error_naming_the_matrix():
    robot = panda()
    q = np.zeros(7)  # upright and straight: J has rank 5
    fs = robot.frame_state(q, np.zeros(7), TCP)
    ctrl = ResolvedAcceleration(robot, TCP, K_Pp=100.0, K_Dp=20.0, K_Po=100.0, K_Do=20.0)
    ctrl.reset(Observation(0.0, q, np.zeros(7)))
    with pytest.raises(ControllerError, match=r"at t = 0 s, J Jᵀ: expected a symmetric positive definite"):
        ctrl.step(0.0, Observation(0.0, q, np.zeros(7)), Reference(p_d=fs.p + [0.01, 0, 0], R_d=fs.R))
    damped = ResolvedAcceleration(robot, TCP, K_Pp=100.0, K_Dp=20.0, K_Po=100.0, K_Do=20.0, damping=0.05)
    damped.reset(Observation(0.0, q, np.zeros(7)))
    tau = damped.step(0.0, Observation(0.0, q, np.zeros(7)), Reference(p_d=fs.p + [0.01, 0, 0], R_d=fs.R))
    assert np.all(np.abs(tau) <= robot.tau_limits)


@pytest.mark.parametrize("gain", ["K_Pp", "K_Ip", "K_D"])
def test_non_spd_gain_is_a_config_error_at_construction_naming_the_gain(gain):
    gains = {"K_Pp": 2000.0, "K_Fp": 0.0, "K_Ip": 10.0, "K_D": 10.0}
    gains[gain] = np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) if gain != "K_D" else -1.0
    with pytest.raises(ConfigError, match=gain):
        ForceRegulation(ARM, "tip", **gains)


# -- limits ----------------------------------------------------------------------------------
def test_torque_limit_clip_is_counted_in_the_report_and_the_internals():
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), TCP)
    ctrl = PDGravity(robot, TCP, K_Pp=5e3, K_D=1.0)  # 5e3 N/m × 5 cm: 250 N at the hand
    ref = Reference(p_d=fs.p + [0.05, 0, 0], R_d=fs.R)
    taus = _drive(ctrl, [np.zeros(6)] * 3, ref, robot.q_home)
    assert np.max(np.abs(taus) / robot.tau_limits) == pytest.approx(1.0)
    clipped = ctrl.safety.report()["clipped_effort"]
    assert sum(clipped) > 0 and all(c in (0, 3) for c in clipped)
    assert ctrl.internals["safety.clipped_effort"].tolist() == [float(c) for c in clipped]


def test_torque_rate_limit_of_1000_Nm_per_s_bounds_each_step_to_1_Nm():
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), TCP)
    ctrl = PDGravity(robot, TCP, K_Pp=500.0, K_D=1.0)
    ctrl.safety = SafetyLayer(rate_limits=[1000.0] * 7)  # libfranka's torque rate limit
    q = robot.q_home
    ctrl.reset(_obs(0.0, np.zeros(6), q))
    taus = [ctrl.step(0.0, _obs(0.0, np.zeros(6), q), Reference(p_d=fs.p, R_d=fs.R))]
    ref = Reference(p_d=fs.p + [0.05, 0, 0], R_d=fs.R)  # a 25 N step of the hand force
    taus += [ctrl.step(k * DT, _obs(k * DT, np.zeros(6), q), ref) for k in range(1, 6)]
    taus = np.array(taus)
    assert np.max(np.abs(np.diff(taus, axis=0))) <= 1000.0 * DT * (1 + 1e-12)
    assert sum(ctrl.safety.report()["clipped_rate"]) > 0


# -- bad inputs ------------------------------------------------------------------------------
def test_time_going_backwards_or_non_finite_is_a_config_error_naming_t():
    ctrl = _force_regulation()
    ctrl.reset(_obs(0.0, np.zeros(6)))
    ctrl.step(0.01, _obs(0.01, np.zeros(6)), Reference())
    with pytest.raises(ConfigError, match=r"^t: expected a finite time not before the previous step \(0\.01 s\), got 0\.005"):
        ctrl.step(0.005, _obs(0.005, np.zeros(6)), Reference())
    with pytest.raises(ConfigError, match="^t: .* got nan"):
        ctrl.step(math.nan, _obs(0.02, np.zeros(6)), Reference())


def test_reference_rotation_of_zeros_is_a_config_error_naming_R_d():
    ctrl = _force_regulation()
    ctrl.reset(_obs(0.0, np.zeros(6)))
    with pytest.raises(ConfigError, match=r"reference.R_d: expected a rotation matrix .* det = 0"):
        ctrl.step(0.0, _obs(0.0, np.zeros(6)), Reference(R_d=np.zeros((3, 3))))


def test_reference_nan_is_a_config_error_naming_the_field():
    ctrl = ImpedanceControl(ARM, "tip", K_Mp=1.0, K_Dp=100.0, K_Pp=500.0)
    ctrl.reset(_obs(0.0, np.zeros(6)))
    with pytest.raises(ConfigError, match=r"reference.p_d: expected finite values"):
        ctrl.step(0.0, _obs(0.0, np.zeros(6)), Reference(p_d=np.array([0.5, math.nan, 0.0])))


@pytest.mark.parametrize("make", [
    _force_regulation,
    lambda: ParallelForcePosition(ARM, "tip", compensation="static", K_Pp=2000.0, K_D=10.0, K_Ip=10.0),
    lambda: ExplicitForceControl(ARM, "tip", normal=[1, 0, 0], K_f=0.5, K_i=5.0),
], ids=["ForceRegulation", "ParallelForcePosition", "ExplicitForceControl"])
def test_a_nan_reference_is_refused_before_the_law_and_leaves_no_trace(make):
    """A reference with a NaN wrench is a ConfigError naming reference.h_d, raised before the
    law runs: its integrators never take the NaN, and the steps after it, with a good
    reference, give the torques of a twin never given the bad one (but for the skipped
    instant)."""
    good = np.array([4.0, 0, 0, 0, 0, 0])
    ref, bad = Reference(h_d=F_D), Reference(h_d=np.array([math.nan, 0, 0, 0, 0, 0]))
    faulty, twin = make(), make()
    for c in (faulty, twin):
        c.reset(_obs(0.0, good))
    for k in range(5):
        faulty.step(k * DT, _obs(k * DT, good), ref)
        twin.step(k * DT, _obs(k * DT, good), ref)
    with pytest.raises(ConfigError, match=r"reference.h_d: expected finite values"):
        faulty.step(5 * DT, _obs(5 * DT, good), bad)
    for k in range(6, 12):
        tau = faulty.step(k * DT, _obs(k * DT, good), ref)
        tau_twin = twin.step(k * DT, _obs(k * DT, good), ref)
        assert np.all(np.isfinite(tau))
    # the twin integrated one instant more (t = 5 dt, which the faulty one never stepped):
    # the same torques to within that one increment's share
    np.testing.assert_allclose(tau, tau_twin, rtol=0.05, atol=1e-9)


def test_a_nan_joint_reading_is_rejected_held_and_counted_then_stops_after_the_limit():
    """A NaN in q (or q̇) is a bad sample of the sensor "encoders": the law is handed the last
    finite q and q̇ (its torque that of the held reading, finite), its integrators skip the
    sample, the report counts it; max_bad_samples in a row stop naming observation.q."""
    good = np.array([4.0, 0, 0, 0, 0, 0])
    ref = Reference(h_d=F_D)
    ctrl, twin = _force_regulation(), _force_regulation()
    for c in (ctrl, twin):
        c.reset(_obs(0.0, good))
        c.step(0.0, _obs(0.0, good), ref)
    q_nan = np.array([math.nan, Q0[1]])
    tau = ctrl.step(DT, _obs(DT, good, q=q_nan), ref)
    assert np.all(np.isfinite(tau)) and ctrl.sample_ok is False
    assert ctrl.safety.report()["rejected_samples"] == {"encoders": 1}
    for k in range(2, 6):  # the faulty one skipped one increment of ∫Δf: behind by that alone
        tau = ctrl.step(k * DT, _obs(k * DT, good), ref)
        tau_twin = twin.step(k * DT, _obs(k * DT, good), ref)
    assert np.all(np.isfinite(tau)) and np.allclose(tau, tau_twin, rtol=0.05)
    qd_inf = np.array([0.0, math.inf])
    with pytest.raises(SafetyStop, match=r"sensor 'encoders': 20 consecutive bad joint samples .*observation.qd\[1\]"):
        for k in range(6, 6 + MAX_BAD_SAMPLES):
            ctrl.step(k * DT, _obs(k * DT, good, qd=qd_inf), ref)


def test_a_nan_joint_reading_at_reset_is_a_safety_stop_naming_the_entry():
    """At a reset there is no good joint reading to hold: a non-finite q stops at once, its
    entry named (an admittance law would otherwise start its reference q_r at NaN)."""
    from forcecontrol.control import AdmittanceControl

    ctrl = AdmittanceControl(ARM, "tip", M_p=2.0, D_p=200.0, K_p=1000.0)
    with pytest.raises(SafetyStop, match=r"sensor 'encoders' at reset: observation.q\[0\] = \[nan\] not finite"):
        ctrl.reset(_obs(0.0, np.zeros(6), q=np.array([math.nan, 1.6])))
    ctrl.reset(_obs(0.0, np.zeros(6)))  # a good reset after it: the law runs
    assert np.all(np.isfinite(ctrl.step(0.0, _obs(0.0, np.zeros(6)), Reference(p_d=np.array([0.5, 0.5, 0.0])))))


def test_wrong_shaped_reading_is_a_shape_error_naming_the_sensor():
    ctrl = _force_regulation()
    ctrl.reset(_obs(0.0, np.zeros(6)))
    with pytest.raises(ShapeError, match=r"observation.wrenches\['ft'\]: expected a \(6,\) wrench \[N, N m\], got shape \(3,\)"):
        ctrl.step(0.0, _obs(0.0, np.zeros(3)), Reference())


# -- windup ----------------------------------------------------------------------------------
WEAK = PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1 / 48, 1 / 48], gravity=[0, 0, 0],
                 tau_limits=[2.0, 2.0], name="weak arm")


def _windup_run(safety):
    """Press a stiff wall along x: f_d = 40 N (beyond what 2 N m per joint can push) until
    0.5 s, then 3 N. Returns (t, measured force)."""
    p0 = WEAK.frame_state(Q0, np.zeros(2), "tip").p
    wall = PlaneContact("wall", "tip", normal=[1, 0, 0], point=p0, law=KelvinVoigt(2e4, 50.0))
    ctrl = ExplicitForceControl(WEAK, "tip", normal=[1, 0, 0], K_f=0.5, K_i=40.0)
    ctrl.safety = safety
    plan = ReferencePlan(position_origin=tuple(p0), wrench_terms=(((1.0, 0, 0, 0, 0, 0), Step(after=3.0, before=40.0, at=0.5)),))
    r = simulate(SimulationSetup(plant=Plant(WEAK, [wall]), controller=ctrl, reference=ReferenceGenerator(plan),
                                 q0=Q0, duration=0.8, force_sensors=[ForceSensorSpec("ft", "tip")]))
    return r.t, r["h_meas_ft"][:, 0]


def test_integrator_windup_recovery_after_a_long_saturation():
    """After 0.5 s of saturation the force returns to its 3 N set point within 0.15 s and
    without a large overshoot; without the layer's anti-windup (the plant's actuators still
    clip the same limits) the wound-up integral holds the force at its saturated value."""
    t, f = _windup_run(SafetyLayer())
    after = t >= 0.65
    assert np.max(np.abs(f[after] - 3.0)) < 0.3
    t0, f0 = _windup_run(SafetyLayer.disabled())
    assert np.min(f0[(t0 >= 0.5) & (t0 < 0.65)]) > 2 * 3.0  # witness: still pressing at saturation


def _blocked_push(K_f, safety=None, steps=3000):
    """A pure-integral (K_f = 0) or PI explicit force loop on an arm blocked by a rigid wall,
    quasi-statically: the sensor reads the force the applied torque produces,
    f = J⁻ᵀ (τ − g). f_d = 300 N (beyond the 100 N m joints) for 1 s, then 5 N. The force
    at the end [N] and the layer's report."""
    arm = PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1 / 48, 1 / 48], tau_limits=[100.0, 100.0])
    ctrl = ExplicitForceControl(arm, "tip", normal=[1, 0, 0], K_f=K_f, K_i=5.0)
    if safety is not None:
        ctrl.safety = safety
    st = arm.state(Q0, np.zeros(2), ("tip",))
    J, g = st.frames["tip"].J[:2, :], st.g
    h = np.zeros(6)
    ctrl.reset(_obs(0.0, h))
    for k in range(steps):
        t = k * DT
        tau = ctrl.step(t, _obs(t, h), Reference(h_d=np.array([300.0 if t < 1.0 else 5.0, 0, 0, 0, 0, 0])))
        tau = np.clip(tau, -100.0, 100.0)  # the actuators' own limit
        f = np.linalg.solve(J.T, tau - g)
        h = np.array([f[0], f[1], 0, 0, 0, 0])
    return h[0], ctrl.safety.report()


@pytest.mark.parametrize("K_f", [0.0, 0.05])
def test_a_saturated_integral_unwinds_when_the_set_point_falls(K_f):
    """Conditional integration holds the integral while the command saturates, but lets it
    shrink (e · ∫e < 0): once f_d falls from 300 N to 5 N the pure-integral loop leaves the
    limit and settles at 5 N. Holding whatever the sign latched it at 237 N for ever."""
    f_end, report = _blocked_push(K_f)
    assert report["clipped_effort"][1] > 100  # it did saturate
    assert f_end == pytest.approx(5.0, abs=0.05)


def test_a_rate_limited_command_holds_the_integrators_too():
    """A command clipped by the rate limit is not the law's either: the integrators hold
    (the next step is marked saturated), so the PI does not wind up while the torque slews.
    The rate limit of 100 N m/s slews the set-point step 5 → 150 N over about a second; the
    force reaches 150 N without overshoot (it overshot to 188 N while the integral grew)."""
    arm = PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1 / 48, 1 / 48], tau_limits=[1e3, 1e3])
    ctrl = ExplicitForceControl(arm, "tip", normal=[1, 0, 0], K_f=0.5, K_i=20.0)
    ctrl.safety = SafetyLayer(rate_limits=[100.0, 100.0])
    st = arm.state(Q0, np.zeros(2), ("tip",))
    J, g = st.frames["tip"].J[:2, :], st.g
    h, peak = np.zeros(6), 0.0
    ctrl.reset(_obs(0.0, h))
    for k in range(3000):
        t = k * DT
        tau = ctrl.step(t, _obs(t, h), Reference(h_d=np.array([5.0 if t < 0.5 else 150.0, 0, 0, 0, 0, 0])))
        f = np.linalg.solve(J.T, tau - g)
        h = np.array([f[0], f[1], 0, 0, 0, 0])
        peak = max(peak, f[0])
    assert sum(ctrl.safety.report()["clipped_rate"]) > 100  # it did slew
    assert peak < 150.0 * 1.02 and h[0] == pytest.approx(150.0, rel=1e-3)


def test_an_accelerometer_reading_beyond_its_range_is_rejected_and_held():
    """One accelerometer sample of 1e3 m/s² (beyond 16 g) is rejected like a non-finite one:
    the law gets the last good reading, the count names the accelerometer; within the range
    a reading passes."""
    from forcecontrol.control import DisturbanceFeedbackForceControl
    from forcecontrol.control.safety import ACCELEROMETER_RANGE
    from forcecontrol.robots import LinearAxis

    ctrl = DisturbanceFeedbackForceControl(LinearAxis(0.15, 16.8, axis=(1.0, 0.0, 0.0)), "tip", normal=(1, 0, 0),
                                           K_p=0.2, K_i=50.0, nonlinear=True)
    q, qd = np.zeros(1), np.zeros(1)

    def obs(t, a):
        return Observation(t, q, qd, {"ft": np.array([10.0, 0, 0, 0, 0, 0])}, {"acc": np.array([a, 0.0, 0.0])})

    ref = Reference(h_d=np.array([10.0, 0, 0, 0, 0, 0]))
    ctrl.reset(obs(0.0, 0.1))
    good = ctrl.step(0.0, obs(0.0, 0.1), ref)
    spike = ctrl.step(DT, obs(DT, 1e3), ref)
    assert ctrl.sample_ok is False and ctrl.safety.report()["rejected_samples"] == {"accelerometer acc": 1}
    assert abs(spike[0] - good[0]) < 1e-6 * max(1.0, abs(good[0]))  # the held reading's torque
    ctrl.step(2 * DT, obs(2 * DT, 0.9 * ACCELEROMETER_RANGE), ref)
    assert ctrl.sample_ok is True


def test_the_held_joint_reading_is_the_guards_own_copy():
    """A caller that reuses its q buffer and writes a NaN into it: the guard holds the last
    finite reading it copied, not the caller's array (which now holds the NaN)."""
    ctrl = _force_regulation()
    q = Q0.copy()
    ctrl.reset(_obs(0.0, np.zeros(6), q=q))
    good = ctrl.step(0.0, _obs(0.0, np.zeros(6), q=q), Reference())
    q[0] = math.nan
    held = ctrl.step(DT, _obs(DT, np.zeros(6), q=q), Reference())
    assert ctrl.sample_ok is False and np.all(np.isfinite(held))
    np.testing.assert_allclose(held, good, rtol=1e-9, atol=1e-9)

"""The compiled one-axis force loop (forcecontrol.sim.axis_loop) against the reference loop,
sim.simulate: every column of the Result to round-off, the metadata equal, over the
structure's features (spring and rigid plane, explicit and disturbance-feedback laws, noise,
bias, low-pass, delays, lag, gravity, substeps, both integrators); the events it leaves to
the reference loop; and the scenarios that take it."""

from __future__ import annotations

import numpy as np
import pytest
from _compare import HalvingSafetyLayer, assert_same_result

from forcecontrol.control import ExplicitForceControl
from forcecontrol.control.constrained_link import DisturbanceFeedbackForceControl
from forcecontrol.control.safety import SafetyLayer
from forcecontrol.environments import LinearSpring, PlaneConstraint, PlaneContact
from forcecontrol.environments.normal_laws import KelvinVoigt
from forcecontrol.profiles import Sine
from forcecontrol.robots import LinearAxis, PlanarArm
from forcecontrol.robots.compiled import AVAILABLE
from forcecontrol._linalg import SingularMatrixError
from forcecontrol.errors import ShapeError, SimulationDiverged
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.sim import (AccelerometerSpec, ActuatorSpec, ForceSensorSpec, Plant, ReferenceGenerator,
                              ReferencePlan, SimulationSetup, simulate)
from forcecontrol.sim.axis_loop import AXIS_LOOP, axis_run, why_not
from forcecontrol.sim.batched import prepared_setup

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")

MASS, DAMPING, K = 0.1535, 16.8, 1.8e4  # [kg], [N s/m], [N/m]: about Ohkami et al.'s testbed (Table 3)
F_D = 20.0  # [N]


def _link(scale: float = 1.0, gravity=(0.0, 0.0, 0.0)) -> PlanarArm:
    """The 1-link testbed of Ohkami et al. (Table 3: 0.23 m, 0.0036 kg m² about the pivot), damped."""
    m = 3.0 * 0.0036 / 0.23**2 * scale
    return PlanarArm([0.23], [m], com=[0.115], inertias=[m * 0.23**2 / 12], joint_damping=0.002 * scale,
                     gravity=gravity)


def _setup(*, rigid=False, law="explicit", gains=None, normal=(1.0, 0.0, 0.0), integrator="semi-implicit-euler",
           substeps="auto", cutoff=None, delay=0, noise=0.0, bias=0.0, acc=None, lag=0.0, gravity=(0.0, 0.0, 0.0),
           model_scale=1.0, duration=0.3, rate=1000.0, seed=3, link=False, actuator_delay=0) -> SimulationSetup:
    """A one-joint force loop of the compiled loop's structure with the features asked for:
    the linear axis, or (``link``) one planar link pressing along y near q = 0."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    motion = Sine(0.002, 2.0)
    if link:
        robot, model = _link(1.0, gravity), _link(model_scale, gravity)
        q0 = float(np.arcsin(motion(0.0)[0] / 0.23)) if rigid else 0.0
    else:
        robot = LinearAxis(MASS, DAMPING, axis=n, gravity=gravity)
        model = LinearAxis(MASS * model_scale, DAMPING * model_scale, axis=n, gravity=gravity)
        q0 = motion(0.0)[0] if rigid else 0.0
    if rigid:
        plant = Plant(robot, constraints=[PlaneConstraint("plate", "tip", n, motion=motion)])
    else:
        k = K / 100.0 if link else K  # the link's tip is lighter than the axis
        plant = Plant(robot, [PlaneContact("plate", "tip", n, -F_D / 100.0 / k * n if link else -F_D / k * n,
                                           LinearSpring(k), motion=motion)])
    if law == "explicit":
        ctrl = ExplicitForceControl(model, "tip", normal=n, **(gains or {"K_f": 1.0, "K_i": 20.0, "K_d": 2e-4}))
    else:
        ctrl = DisturbanceFeedbackForceControl(model, "tip", normal=n, nonlinear=law == "feedback",
                                               **(gains or {"K_p": 1.0, "K_i": 30.0}))
    return SimulationSetup(
        plant=plant, controller=ctrl,
        reference=ReferenceGenerator(ReferencePlan(wrench_origin=tuple(F_D * n) + (0.0, 0.0, 0.0))),
        q0=[q0], tau0=[F_D] if rigid else None, duration=duration, control_rate_hz=rate, integrator=integrator,
        substeps=substeps, seed=seed,
        force_sensors=[ForceSensorSpec("ft", "tip", cutoff_hz=cutoff, delay_samples=delay, noise_std=noise, bias=bias)],
        accelerometers=[] if acc is None else [AccelerometerSpec("acc", "tip", cutoff_hz=acc[0], delay_samples=acc[1])],
        actuators=ActuatorSpec(tau_limits=None if lag else "model", lag_time_constant=lag, delay_samples=actuator_delay),
        log_frames=("tip",),
    )


def _assert_same(fast, ref) -> None:
    assert_same_result(fast, ref, AXIS_LOOP)


CASES = {
    "spring, PID, RK4, noisy filtered delayed sensor, lag": dict(
        integrator="rk4", substeps=2, cutoff=200.0, delay=3, noise=0.05, bias=0.2, lag=7.6e-4),
    "spring, PID, Euler, 10 kHz": dict(rate=10_000.0, duration=0.05, gains={"K_f": 2.0, "K_d": 5e-4}),
    "rigid, eq. 9, filtered delayed accelerometer, lag, gravity": dict(
        rigid=True, law="feedback", acc=(30.0, 2), delay=2, cutoff=50.0, lag=7.6e-4, gravity=(-9.81, 0.0, 0.0),
        model_scale=1.2),
    "rigid, PI through b_tau, accelerometer unread, 3 substeps": dict(
        rigid=True, law="linear", acc=(None, 0), substeps=3, gains={"K_p": 0.3, "K_i": 30.0}),
    "rigid, explicit PI": dict(rigid=True, gains={"K_f": 0.3, "K_i": 10.0}),
    "spring, PI through b_tau, a normal off the world's axes, gravity": dict(
        law="linear", acc=(30.0, 1), normal=(0.6, 0.8, 0.0), gravity=(0.0, -9.81, 0.0), gains={"K_p": 0.3, "K_i": 30.0}),
    "spring, explicit PID, a normal off the world's axes": dict(normal=(0.6, 0.8, 0.0), gravity=(0.0, -9.81, 0.0)),
    "link, rigid, eq. 9, delayed sensors and actuator (ohkami-feedback-robustness)": dict(
        link=True, rigid=True, law="feedback", normal=(0.0, 1.0, 0.0), acc=(None, 5), delay=5, actuator_delay=5,
        gains={"K_p": 0.3, "K_i": 2.0}, model_scale=1.2, duration=0.5),
    "link, rigid, eq. 9, filtered accelerometer, lag, gravity, noise": dict(
        link=True, rigid=True, law="feedback", normal=(0.0, 1.0, 0.0), acc=(30.0, 0), cutoff=100.0, lag=2e-3,
        gains={"K_p": 0.3, "K_i": 2.0}, gravity=(0.0, -9.81, 0.0), noise=0.01, bias=0.05, duration=0.5),
    "link, spring, explicit PI, RK4, a normal off the world's axes": dict(
        link=True, normal=(0.0, 0.8, 0.6), integrator="rk4", gains={"K_f": 0.3, "K_i": 5.0}, duration=0.5),
    "rigid, eq. 9, RK4, a normal off the world's axes, lag": dict(
        rigid=True, law="feedback", acc=(80.0, 0), integrator="rk4", normal=(0.0, 0.6, -0.8), noise=0.02, lag=7.6e-4,
        gains={"K_p": 0.3, "K_i": 30.0}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_compiled_loop_is_the_reference_loop(case):
    """Each feature of the structure: the compiled loop's Result is simulate's to round-off,
    and on the linear axis bit for bit (the same operations in the same order)."""
    kw = CASES[case]
    assert why_not(_setup(**kw)) is None
    fast, ref = axis_run(_setup(**kw)), simulate(_setup(**kw))
    _assert_same(fast, ref)
    if not kw.get("link"):
        for name, col in ref.columns.items():
            np.testing.assert_array_equal(fast.columns[name].values, col.values, err_msg=name)


def test_the_noise_is_the_force_sensors_stream():
    """Another seed gives other noise (the sensor's own stream, not a shared one), and the
    compiled loop draws it as the reference loop does."""
    kw = dict(noise=0.5, duration=0.6)  # beyond one block of the sensor's 256 draws
    a, b = axis_run(_setup(**kw, seed=1)), axis_run(_setup(**kw, seed=2))
    assert not np.array_equal(a["h_meas_ft"], b["h_meas_ft"])
    _assert_same(a, simulate(_setup(**kw, seed=1)))


def test_a_rejected_sample_or_a_clipped_command_is_left_to_the_reference_loop():
    """Events the compiled loop does not carry end it (None), and the run is the reference
    loop's, which reports them."""
    guarded = _setup()
    guarded.controller.safety = SafetyLayer(sensor_range=(15.0, 400.0), force_limit=1e4)  # F_d = 20 N beyond it
    assert axis_run(guarded) is None
    clipped = _setup()
    clipped.controller.safety = SafetyLayer(effort_limits=[5.0])  # the 20 N preload beyond it
    assert axis_run(clipped) is None
    clipped = _setup()
    clipped.controller.safety = SafetyLayer(effort_limits=[5.0])
    ref = simulate(clipped)
    assert ref.metadata["safety"]["clipped_effort"][0] > 0
    # a sensor range the run stays within: carried
    roomy = _setup()
    roomy.controller.safety = SafetyLayer(sensor_range=(500.0, 400.0), force_limit=1e4)
    _assert_same(axis_run(roomy), simulate(_with_safety(SafetyLayer(sensor_range=(500.0, 400.0), force_limit=1e4))))


def _with_safety(layer: SafetyLayer) -> SimulationSetup:
    setup = _setup()
    setup.controller.safety = layer
    return setup


def _stops_near():
    setup = _setup(duration=0.1)
    setup.plant = Plant(LinearAxis(MASS, DAMPING, q_limits=(-1e-4, 1e-4)), setup.plant.contacts)
    return setup


def _too_fast():
    setup = _setup(duration=0.1)
    setup.qd0 = [900.0]  # [m/s]: "auto" raises the substeps
    return setup


def _diverging():
    setup = _setup(duration=0.1)
    setup.velocity_limit = 1e-3
    return setup


def _accelerometer_beyond_range():
    setup = _setup(duration=0.1, acc=(None, 0), rigid=True, law="feedback", gains={"K_p": 0.3, "K_i": 30.0})
    setup.controller.safety = SafetyLayer(accelerometer_range=1e-3)
    return setup


def _force_stop():
    setup = _setup(duration=0.1)
    setup.contact_force_stop = 5.0  # [N], below the preload
    return setup


EVENTS = {
    "a joint at its hard stop": (_stops_near, lambda r: r.metadata["joint_limits"]["stop_engagements"][0] > 0),
    "a joint fast enough to raise the 'auto' substeps": (_too_fast, lambda r: r.metadata["substeps_max"] > r.metadata["substeps"]),
    "a divergence": (_diverging, None),
    "an acceleration beyond the accelerometer's range": (
        _accelerometer_beyond_range, lambda r: r.metadata["safety"]["rejected_total"] > 0),
    "a contact force beyond sim.contact_force_stop": (_force_stop, lambda r: r.stop is not None),
}


@pytest.mark.parametrize("event", list(EVENTS))
def test_every_event_of_the_reference_loop_is_left_to_it(event):
    """A run with an event the compiled loop does not model leaves it (None), and the
    reference loop then reports the event (or raises, for a divergence)."""
    make, reported = EVENTS[event]
    assert why_not(make()) is None  # carried: the run leaves the loop as it goes
    assert axis_run(make()) is None
    if reported is None:
        with pytest.raises(SimulationDiverged):
            simulate(make())
    else:
        assert reported(simulate(make()))


def test_a_set_up_the_reference_loop_refuses_is_refused_alike():
    """A start of the wrong size is the reference loop's ShapeError, naming the field; a rigid
    plane the link cannot press on (nᵀJ = 0) leaves the loop, and the reference loop names
    the singular constraint."""
    wrong = _setup()
    wrong.q0 = [0.0, 3.0]
    with pytest.raises(ShapeError, match="sim.q0"):
        axis_run(wrong)
    with pytest.raises(ShapeError, match="sim.q0"):
        simulate(wrong)

    def tangent():  # the link at q = 0 moves its tip along y: a plane of normal x holds nothing
        setup = _setup(link=True, rigid=True, law="explicit", normal=(0.0, 1.0, 0.0), duration=0.05)
        setup.plant = Plant(setup.plant.robot, constraints=[PlaneConstraint("plate", "tip", [1.0, 0.0, 0.0],
                                                                            point=[0.23, 0.0, 0.0])])
        setup.q0 = [0.0]
        return setup

    assert axis_run(tangent()) is None
    with pytest.raises(SingularMatrixError):
        simulate(tangent())


def test_a_structure_it_does_not_carry_is_named():
    """A set-up beyond the structure is refused with what it lacks (the reference loop runs it)."""
    kv = _setup()
    kv.plant.contacts[0].law = KelvinVoigt(K, 5.0)
    assert "spring plane" in why_not(kv)
    assert axis_run(kv) is None
    arm = prepared_setup(get_scenario("ohkami-2link-lqr"))
    assert "linear axis or one planar link" in why_not(arm)
    rate = _setup()
    rate.actuators = ActuatorSpec(rate_limit=[100.0])
    assert "rate limit" in why_not(rate)
    frames = _setup(link=True)
    frames.log_frames = ("tip", "link1")
    assert "logged frame" in why_not(frames)
    assert axis_run(frames) is None

    own = _setup()
    own.controller.safety = HalvingSafetyLayer()  # a layer of the user's own: its limit() is not the kernel's
    assert "plain SafetyLayer" in why_not(own)


SCENARIO_RUNS = {
    "ohkami-bode": {"sim.duration": 0.21},
    "ohkami-experiment": {"plate_start_s": 0.2, "sim.duration": 1.4},  # its witnesses' shortest run
    "ohkami-nonlinear-feedback": {"sim.duration": 2.5},
    "ohkami-feedback-robustness": {"sim.duration": 2.5},
}


@pytest.mark.parametrize("name", list(SCENARIO_RUNS))
def test_the_scenarios_take_the_compiled_loop(name):
    """The Ohkami testbed's scenarios (each companion too) take the compiled loop, their
    Results the reference loop's."""
    scenario = apply_overrides(get_scenario(name), SCENARIO_RUNS[name])
    for run in [scenario, *scenario.companions().values()]:
        _assert_same(run.simulate(), run.simulate(compiled_loop=False))

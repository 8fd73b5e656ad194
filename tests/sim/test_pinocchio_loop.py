"""The fused impedance loop of a Pinocchio robot (forcecontrol.sim.pinocchio_loop) against the
reference loop, sim.simulate: every column of the Result to round-off, the metadata equal,
over the structure's features (the Panda's press with its impact and the rate clip there, a
sensor with bias, noise, low-pass and delay, a moving plane, two contacts, several logged
frames, a model mass error, substeps, a start in motion, effort clips, a joint driven into
its hard stop); the set-ups it refuses as the reference loop does, the events it leaves to
the reference loop; and the scenario that takes it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _compare import HalvingSafetyLayer, assert_same_result

from forcecontrol.control.safety import SafetyLayer
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.environments.normal_laws import HuntCrossley, LinearSpring, NormalLaw
from forcecontrol.errors import ConfigError, ShapeError, SimulationDiverged
from forcecontrol.profiles import Sine
from forcecontrol.robots import panda
from forcecontrol.robots.compiled import AVAILABLE
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.sim import AccelerometerSpec, ActuatorSpec, Plant, simulate
from forcecontrol.sim.batched import prepared_setup
from forcecontrol.sim.pinocchio_loop import PINOCCHIO_LOOP, pinocchio_run, why_not

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")

# the approach, the impact at about 0.69 s (where the safety layer clips a joint's rate) and its transient
SHORT = {"sim.duration": 0.8}


def _setup(**overrides):
    return prepared_setup(apply_overrides(get_scenario("demo-impedance-panda"), {**SHORT, **overrides}))


def _sensor(setup):
    setup.force_sensors = [dataclasses.replace(setup.force_sensors[0], noise_std=0.2, bias=(0.3, -0.2, 0.5, 0.01, 0.0,
                                                                                            -0.02),
                                               delay_samples=2, cutoff_hz=80.0)]
    return setup


def _moving_plane(setup):
    """The table moving along its normal by 3 mm at 2 Hz, with a plain spring law."""
    table = setup.plant.contacts[0]
    setup.plant = Plant(setup.plant.robot, [PlaneContact(table.name, table.frame, normal=table.normal,
                                                         point=table.point, law=LinearSpring(8000.0),
                                                         motion=Sine(0.003, 2.0))])
    return setup


def _three_contacts(setup):
    """A second plane at the TCP, 1 mm below the table's plane (the sensor feels both), and a
    soft wall at the hand's origin, which the sensor at the TCP does not feel; the hand
    logged too."""
    robot, table = setup.plant.robot, setup.plant.contacts[0]
    p_hand = robot.frame_state(np.asarray(setup.q0, dtype=float), np.zeros(robot.nq), "panda_hand").p
    under = PlaneContact("under", table.frame, normal=table.normal, point=table.point + 0.001 * table.normal,
                         law=LinearSpring(3000.0))
    wall = PlaneContact("wall", "panda_hand", normal=(-1.0, 0.0, 0.0), point=p_hand + (0.004, 0.0, 0.0),
                        law=KelvinVoigt(300.0, 2.0))
    setup.plant = Plant(robot, [table, under, wall])
    setup.log_frames = (*setup.log_frames, "panda_hand")
    return setup


def _hunt_crossley_on_damped_joints(setup):
    """The table a Hunt–Crossley contact (n = 1.5, its damping vanishing with δ), the plant's
    joints viscously damped (the controller's model not): the net torque less F q̇."""
    table = setup.plant.contacts[0]
    robot = panda(joint_damping=[0.8, 0.8, 0.6, 0.6, 0.3, 0.3, 0.2])
    setup.plant = Plant(robot, [PlaneContact(table.name, table.frame, normal=table.normal, point=table.point,
                                             law=HuntCrossley(3e5, 2e4, 1.5))])
    return setup


def _named_twice(setup):
    """The sensor's contacts naming the table twice: it feels it twice, as the sensor bank sums it."""
    setup.force_sensors = [dataclasses.replace(setup.force_sensors[0], contacts=("surface", "surface"))]
    return setup


def _position_rows(setup):
    """The position rows alone (a redundant task: the posture term in the null space) by
    damped least squares, the law reading its sensor by name."""
    ctrl = setup.controller
    ctrl.damping, ctrl.sensor = 0.05, "ft"
    return setup


def _in_motion(setup):
    setup.qd0 = [0.05, -0.1, 0.02, 0.1, 0.0, -0.05, 0.2]
    setup.tau0 = [0.0, -1.0, 0.0, 0.5, 0.0, 0.2, 0.0]
    return setup


def _three_substeps(setup):
    setup.substeps = 3
    return setup


def _effort_clips(setup):
    """An effort limit of 2 N m on joint 6, whose command peaks at 2.4 N m: the safety layer
    clips it there."""
    setup.controller.safety = SafetyLayer(effort_limits=[87.0] * 4 + [12.0, 2.0, 12.0])
    return setup


def _joint_stop(setup):
    """Joint 7 started 0.5 mrad from its upper limit, turning into it at 5 rad/s: the plant's
    hard stop takes it back (fixed substeps, so that "auto" does not raise them)."""
    q0 = np.array(setup.q0, dtype=float)
    q0[6] = setup.plant.robot.q_limits[1][6] - 0.0005
    setup.q0, setup.qd0, setup.substeps = q0, [0.0] * 6 + [5.0], 2
    return setup


FEATURES = {
    "the press": ({}, None),
    "a noisy, biased, low-passed, delayed sensor": ({}, _sensor),
    "a moving spring plane": ({}, _moving_plane),
    "three contacts (two felt), two logged frames": ({}, _three_contacts),
    "a contact the sensor names twice": ({}, _named_twice),
    "a Hunt-Crossley plane, damped joints": ({}, _hunt_crossley_on_damped_joints),
    "position rows, damped least squares, the sensor by name": ({"task_rows": [0, 1, 2]}, _position_rows),
    "a model 50 % heavier": ({"model_mass_scale": 1.5}, None),
    "a start in motion": ({}, _in_motion),
    "three substeps": ({}, _three_substeps),
    "effort clips": ({}, _effort_clips),
    "a joint into its hard stop": ({}, _joint_stop),
}


@pytest.mark.parametrize("case", list(FEATURES))
def test_the_fused_loop_is_the_reference_loop(case):
    """Each feature of the structure: the fused loop's Result is simulate's to round-off."""
    overrides, change = FEATURES[case]

    def made():
        setup = _setup(**overrides)
        return change(setup) if change else setup

    assert why_not(made()) is None
    fast, ref = pinocchio_run(made()), simulate(made())
    assert_same_result(fast, ref, PINOCCHIO_LOOP)
    if case == "the press":  # the impact's rate clip is carried, and the contact was made
        assert ref.metadata["safety"]["clipped_rate"] != [0] * 7
        assert float(np.max(np.abs(ref["h_true_surface"][:, 2]))) > 5.0
    if case == "effort clips":
        assert sum(ref.metadata["safety"]["clipped_effort"]) > 0
    if case == "a joint into its hard stop":
        assert ref.metadata["joint_limits"]["stop_engagements"][6] > 0
    if case.startswith("three contacts"):  # each in contact at some instant, two at once
        touching = np.array([np.abs(ref[f"h_true_{c}"][:, :3]).max(axis=1) > 0 for c in ("surface", "under", "wall")])
        assert touching.any(axis=1).all() and (touching[0] & touching[1]).any()


def test_the_events_it_does_not_carry_are_left_to_the_reference_loop():
    """A rejected force sample, a safety stop at the force limit, a command beyond the hard
    limit, a contact force beyond the plant's hard bound, a divergence and more "auto"
    substeps end the fused loop (None); the reference loop reports each."""
    def made(change, **overrides):
        setup = _setup(**overrides)
        change(setup)
        return setup

    cases = {
        "bad wrench samples": lambda s: setattr(s.controller, "safety", SafetyLayer(sensor_range=(5.0, 400.0),
                                                                                     force_limit=1e4)),
        "beyond the force limit": lambda s: setattr(s.controller, "safety", SafetyLayer(force_limit=5.0)),
        "beyond the hard limit": lambda s: setattr(s.controller, "safety",  # gravity alone is beyond 0.02 N m
                                                   SafetyLayer(effort_limits=[0.01] * 7, hard_factor=2.0)),
        "sim.contact_force_stop": lambda s: setattr(s, "contact_force_stop", 5.0),
    }
    for cause, change in cases.items():
        assert pinocchio_run(made(change)) is None, cause
        ref = simulate(made(change))
        assert ref.stop["kind"] == "safety-stop" and cause in ref.stop["cause"], (cause, ref.stop)
    slow = lambda s: setattr(s, "velocity_limit", 0.05)  # noqa: E731 - the approach turns joints faster
    assert pinocchio_run(made(slow)) is None
    with pytest.raises(SimulationDiverged, match="qd"):
        simulate(made(slow))
    # "auto": two physics steps a millisecond take a joint up to 200 rad/s; at 300 rad/s it takes more
    spun = lambda s: setattr(s, "qd0", [0.0] * 6 + [300.0])  # noqa: E731
    assert pinocchio_run(made(spun)) is None
    assert simulate(made(spun)).metadata["substeps_max"] > 2
    below = lambda s: setattr(s, "qd0", [0.0] * 6 + [150.0])  # noqa: E731
    assert_same_result(pinocchio_run(made(below)), simulate(made(below)), PINOCCHIO_LOOP)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_set_up_the_reference_loop_refuses_is_refused_alike():
    """A set-up with faults is refused with the reference loop's first error (the same type
    and message, naming the field): a start of the wrong size, bad substeps, a torque scale
    that is no number, an unknown logged frame; a non-finite reference leaves the loop, and
    the reference loop names it."""
    def faulty(**fields):  # with an unknown logged frame besides: the first fault is the one named
        setup = _setup()
        setup.log_frames = ("no_such_frame",)
        for name, value in fields.items():
            setattr(setup, name, value)
        return setup

    # the reference loop checks the start, the substeps, the sensors, the actuators, the frames, then τ0
    for fields, error, match in (({"q0": [0.0] * 6}, ShapeError, "sim.q0"), ({"qd0": [0.0] * 6}, ShapeError, "sim.qd0"),
                                 ({"substeps": 0}, ConfigError, "sim.substeps"),
                                 ({"actuators": ActuatorSpec(torque_scale="x")}, ConfigError, "torque_scale"),
                                 ({"tau0": [0.0] * 8}, ConfigError, "no_such_frame"),
                                 ({}, ConfigError, "no_such_frame")):
        with pytest.raises(error, match=match) as ref:
            simulate(faulty(**fields))
        with pytest.raises(type(ref.value)) as fast:
            pinocchio_run(faulty(**fields))
        assert str(fast.value) == str(ref.value)
    late = _setup()
    late.tau0 = [0.0] * 8
    with pytest.raises(ShapeError, match="sim.tau0"):
        pinocchio_run(late)

    def non_finite():  # v_d = 1e308 · 2π · 2 cos(2πt) overflows to inf
        setup = _setup()
        plan = setup.reference.plan
        term = ((1e308, 0.0, 0.0), Sine(2.0, 1.0))
        setup.reference = type(setup.reference)(dataclasses.replace(plan, position_terms=(*plan.position_terms, term)))
        return setup

    assert pinocchio_run(non_finite()) is None
    with pytest.raises(ConfigError, match=r"reference\.v_d: expected finite values"):
        simulate(non_finite())


def test_a_structure_it_does_not_carry_is_named():
    """A set-up beyond the structure is refused with what it lacks (the reference loop runs it)."""
    assert "Pinocchio robot" in why_not(prepared_setup(get_scenario("demo-impedance-planar")))
    assert "frictionless planes" in why_not(prepared_setup(get_scenario("siciliano-parallel")))
    other = _setup()
    other.controller = prepared_setup(get_scenario("siciliano-parallel")).controller
    assert "impedance control" in why_not(other)
    euler = _setup()
    euler.controller.orientation = "ZYX"
    assert "Euler-angle" in why_not(euler)
    own = _setup()
    own.controller.safety = HalvingSafetyLayer()  # a layer of the user's own: its limit() is not the kernel's
    assert "plain SafetyLayer" in why_not(own)
    accelerometer = _setup()
    accelerometer.accelerometers = [AccelerometerSpec("acc", "panda_hand_tcp")]
    assert "one force sensor" in why_not(accelerometer)
    rk4 = _setup(**{"sim.integrator": "rk4"})
    assert "semi-implicit Euler" in why_not(rk4)
    lagged = _setup()
    lagged.actuators = dataclasses.replace(lagged.actuators, lag_time_constant=0.002)
    assert "lag" in why_not(lagged)
    own_law = _setup()
    own_law.plant.contacts[0].law = _CubicSpring()
    assert "normal law is not one of LinearSpring, KelvinVoigt, HuntCrossley" in why_not(own_law)


class _CubicSpring(NormalLaw):
    """A user's law, f_n = k δ³: not one the loop compiles."""

    def __call__(self, delta: float, delta_dot: float) -> float:
        return 1e9 * delta**3 if delta > 0.0 else 0.0

    def stiffness_bound(self) -> float:
        return 3e9 * 0.01**2


def test_a_contact_changed_after_a_run_is_the_one_it_runs():
    """The plant's compiled step, made by a first run, read again when a contact changes: a
    stiffer law, a moved plane and a moving one give the reference loop's Result; a law of
    the user's own, or the compiled step switched off, is named and left to the reference loop."""
    setup = _setup()
    pinocchio_run(setup)
    table = setup.plant.contacts[0]
    for change in (lambda: setattr(table, "law", KelvinVoigt(3 * table.law.k, table.law.d)),
                   lambda: setattr(table, "point", table.point + 0.004 * table.normal),
                   lambda: setattr(table, "motion", Sine(0.002, 3.0))):
        change()
        assert_same_result(pinocchio_run(setup), simulate(setup), PINOCCHIO_LOOP)
    table.law = _CubicSpring()
    assert "normal law is not one of" in why_not(setup) and pinocchio_run(setup) is None
    table.law = KelvinVoigt(1e4, 30.0)
    setup.plant.compiled_step = False
    assert "compiled step is switched off" in why_not(setup)


def test_the_demo_takes_the_fused_loop():
    """demo-impedance-panda's run by Scenario.simulate takes the fused loop, its Result the
    reference loop's; compiled_loop=False runs the reference loop."""
    scenario = apply_overrides(get_scenario("demo-impedance-panda"), SHORT)
    ref = scenario.simulate(compiled_loop=False)
    assert "simulator" not in ref.metadata
    assert_same_result(scenario.simulate(), ref, PINOCCHIO_LOOP)


def test_the_controller_holds_the_safety_counts_after_a_run():
    """After a fused run, as after the reference loop's, the controller's internals hold the
    safety layer's counts (its arrays, the run's totals)."""
    for run in (pinocchio_run, simulate):
        setup = _setup()
        result = run(setup)
        internals = setup.controller.internals
        assert internals["safety.clipped_rate"] is setup.controller.safety.clipped_rate
        assert internals["safety.clipped_rate"].tolist() == result.metadata["safety"]["clipped_rate"]


def test_a_users_urdf_takes_the_fused_loop():
    """The demo on a URDF of the user's (examples/robots/arm3.urdf: three joints about y, the
    task rows x, z, ry) takes the fused loop, its Result the reference loop's, in contact."""
    from pathlib import Path

    arm3 = str(Path(__file__).resolve().parents[2] / "examples" / "robots" / "arm3.urdf")
    scenario = apply_overrides(get_scenario("demo-impedance-panda"),
                               {"urdf": arm3, "frame": "tool", "q0": [0.6, 1.2, 0.6], "sim.duration": 1.2,
                                "approach_time_s": 0.4, "surface.offset_m": 0.02})
    assert why_not(prepared_setup(scenario)) is None
    ref = scenario.simulate(compiled_loop=False)
    assert np.max(np.abs(ref["h_true_surface"][:, 2])) > 5.0  # it presses on the table
    assert_same_result(scenario.simulate(), ref, PINOCCHIO_LOOP)


def _random_demo(seed: int):
    """demo-impedance-panda with its fields drawn at random (fixed seeds): the surface's
    normal (tilted up to 15° from straight down), offset, stiffness and damping, the
    impedance gains, the sensor's noise, bias and delay, the model's mass error, the task
    rows, the noise seed; a short approach, so that contact comes early."""
    rng = np.random.default_rng(seed)
    tilt = rng.normal(0.0, 1.0, 2)
    tilt *= np.radians(rng.uniform(0.0, 15.0)) / np.linalg.norm(tilt)
    normal = np.array([np.sin(tilt[0]), np.sin(tilt[1]), -1.0])
    fields = {
        "seed": int(rng.integers(0, 1000)), "sim.duration": 0.6, "approach_time_s": 0.2,
        "surface.normal": (normal / np.linalg.norm(normal)).tolist(), "surface.offset_m": float(rng.uniform(0.0, 0.02)),
        "surface.stiffness": float(rng.uniform(2e3, 3e4)), "surface.damping": float(rng.uniform(0.0, 80.0)),
        "controller.K_Pp": float(rng.uniform(300.0, 3000.0)), "controller.K_Dp": float(rng.uniform(60.0, 400.0)),
        "ft_noise_std_N": float(rng.uniform(0.0, 0.3)), "ft_bias_N": float(rng.uniform(-0.5, 0.5)),
        "ft_delay_s": 1e-3 * int(rng.integers(0, 3)), "model_mass_scale": float(rng.uniform(0.8, 1.25)),
        "task_rows": [[0, 1, 2, 3, 4, 5], [0, 1, 2], [0, 1, 2, 5]][int(rng.integers(0, 3))],
    }
    return apply_overrides(get_scenario("demo-impedance-panda"), fields)


@pytest.mark.parametrize("seed", range(6))
def test_random_demos_are_the_reference_loops(seed):
    """Drawn set-ups of the demo (_random_demo) take the fused loop, each Result the reference
    loop's: hard impacts (peaks of 17-93 N on these seeds), the safety layer clipping the
    command's rate tens of times on each."""
    scenario = _random_demo(seed)
    assert why_not(prepared_setup(scenario)) is None
    fast, ref = pinocchio_run(prepared_setup(scenario)), simulate(prepared_setup(scenario))
    assert_same_result(fast, ref, PINOCCHIO_LOOP)
    assert float(np.max(np.linalg.norm(ref["h_true_surface"][:, :3], axis=1))) > 10.0  # it pressed
    assert sum(ref.metadata["safety"]["clipped_rate"]) > 0

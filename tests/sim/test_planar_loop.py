"""The compiled loop of the 2-link planar arm (forcecontrol.sim.planar_loop) against the
reference loop, sim.simulate: every column of the Result to round-off, the metadata equal,
over the structure's features (parallel and hybrid control on a spring plane, a rigid moving
plane and an elastic environment, a sensor with bias, noise and delay, a damped contact, a
model mass error, substeps, gravity, joint damping, a start in motion, the stops off; the
constrained LQR through its scenario); the set-ups it refuses as the reference loop does, the
events it leaves to the reference loop; and the scenarios that take it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _compare import HalvingSafetyLayer, assert_same_result

from forcecontrol._linalg import SingularMatrixError
from forcecontrol.control.safety import SafetyLayer
from forcecontrol.environments import PlaneConstraint
from forcecontrol.environments.elastic import LinearElasticContact
from forcecontrol.environments.normal_laws import KelvinVoigt
from forcecontrol.errors import ShapeError
from forcecontrol.profiles import Sine
from forcecontrol.robots import PlanarArm
from forcecontrol.robots.compiled import AVAILABLE
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.sim import Plant, simulate
from forcecontrol.sim.batched import prepared_setup
from forcecontrol.sim.planar_loop import PLANAR_LOOP, planar_run, why_not

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")

SHORT = {"sim.duration": 1.3}  # the approach, the contact at about 1 s and its transient


def _assert_same(fast, ref, scales=None) -> None:
    assert_same_result(fast, ref, PLANAR_LOOP, scales)


def _setup(name: str = "chiaverini-event-ii", **overrides):
    return prepared_setup(apply_overrides(get_scenario(name), {**SHORT, **overrides}))


def _noisy_sensor(setup):
    setup.force_sensors = [dataclasses.replace(setup.force_sensors[0], noise_std=0.05, bias=0.3, delay_samples=2)]
    return setup


def _damped_contact(setup):
    setup.plant.contacts[0].law = KelvinVoigt(5000.0, 20.0)
    return setup


def _lighter_model(setup):
    model = setup.controller.model
    setup.controller.model = model.scaled_inertia(0.9)
    setup.controller.safety = SafetyLayer()  # bound to the new model
    return setup


def _two_substeps(setup):
    setup.substeps = 2
    return setup


def _rigid_plane(setup):
    """The wall made a rigid plane through the tool's start, moving by 2 mm at 1 Hz."""
    wall = setup.plant.contacts[0]
    p0 = setup.plant.robot.frame_state(np.asarray(setup.q0, dtype=float), np.zeros(2), "tip").p
    setup.plant = Plant(setup.plant.robot, constraints=[PlaneConstraint("wall", "tip", wall.normal, point=p0,
                                                                        motion=Sine(0.002, 1.0))])
    setup.tau0 = [0.1, 0.2]
    return setup


def _elastic(setup):
    """The wall made an elastic environment K = k n nᵀ through the plane's point (eq. 16)."""
    wall = setup.plant.contacts[0]
    setup.plant = Plant(setup.plant.robot, [LinearElasticContact("wall", "tip", 5000.0 * np.outer(wall.normal, wall.normal),
                                                                 wall.point)])
    return setup


def _heavy_damped_free(setup):
    """An arm under gravity in its plane with damped joints (the model too), its stops off,
    started in motion."""
    def arm():  # the scenario's arm (chiaverini_2link), damped and under gravity
        return PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[0.5**2 / 12] * 2, joint_damping=[0.3, 0.2],
                         gravity=(0.0, -9.81, 0.0))

    setup.plant = Plant(arm(), setup.plant.contacts, joint_stops=False)
    setup.controller.model = arm()
    setup.controller.safety = SafetyLayer()  # bound to the new model
    setup.qd0 = [0.05, -0.02]
    return setup


FEATURES = {
    "parallel, a rigid moving plane": ({}, _rigid_plane),
    "hybrid, a rigid moving plane": ({"scheme": "hybrid"}, _rigid_plane),
    "hybrid, an elastic environment": ({"scheme": "hybrid"}, _elastic),
    "parallel, gravity, joint damping, stops off, a start in motion": ({}, _heavy_damped_free),
    "parallel": ({}, None),
    "hybrid": ({"scheme": "hybrid"}, None),
    "parallel, a noisy, biased, delayed sensor": ({}, _noisy_sensor),
    "hybrid, a noisy, biased, delayed sensor": ({"scheme": "hybrid"}, _noisy_sensor),
    "parallel, a damped contact": ({}, _damped_contact),
    "hybrid, a model 10 % lighter": ({"scheme": "hybrid"}, _lighter_model),
    "parallel, two substeps": ({}, _two_substeps),
}


@pytest.mark.parametrize("case", list(FEATURES))
def test_the_compiled_loop_is_the_reference_loop(case):
    """Each feature of the structure: the compiled loop's Result is simulate's to round-off."""
    overrides, change = FEATURES[case]

    def made():
        setup = _setup(**overrides)
        return change(setup) if change else setup

    assert why_not(made()) is None
    _assert_same(planar_run(made()), simulate(made()))


def test_a_rejected_sample_or_a_clipped_command_is_left_to_the_reference_loop():
    """Events the compiled loop does not carry end it (None); the reference loop reports them."""
    guarded = _setup()
    guarded.controller.safety = SafetyLayer(sensor_range=(5.0, 400.0), force_limit=1e4)  # f_d = 10 N beyond it
    assert planar_run(guarded) is None
    clipped = _setup()
    clipped.controller.safety = SafetyLayer(effort_limits=[2.0, 2.0])  # the commands reach 3.6 N m
    assert planar_run(clipped) is None
    ref = _setup()
    ref.controller.safety = SafetyLayer(effort_limits=[2.0, 2.0])  # the commands reach 3.6 N m
    assert simulate(ref).metadata["safety"]["clipped_effort"] != [0, 0]


def test_a_set_up_the_reference_loop_refuses_is_refused_alike():
    """A start of the wrong size is the reference loop's ShapeError, naming the field; a rigid
    plane the tool cannot press on (nᵀJ = 0) leaves the loop, and the reference loop names the
    singular constraint."""
    wrong = _setup()
    wrong.tau0 = [0.0, 0.0, 0.0]
    with pytest.raises(ShapeError, match="sim.tau0"):
        planar_run(wrong)
    with pytest.raises(ShapeError, match="sim.tau0"):
        simulate(wrong)

    def out_of_plane():  # a plane of normal z: the planar arm moves nothing along it
        setup = prepared_setup(get_scenario("ohkami-2link-lqr"))
        setup.plant = Plant(setup.plant.robot, constraints=[PlaneConstraint("wall", "tip", [0.0, 0.0, 1.0])])
        return setup

    assert planar_run(out_of_plane()) is None
    with pytest.raises(SingularMatrixError):
        simulate(out_of_plane())


def test_a_structure_it_does_not_carry_is_named():
    """A set-up beyond the structure is refused with what it lacks (the reference loop runs it)."""
    drift = get_scenario("chiaverini-drift")
    assert "spring plane" in why_not(prepared_setup(drift.companions()["friction, inside the cone"]))
    assert "2-link planar arm" in why_not(prepared_setup(get_scenario("ohkami-bode")))
    lqr = prepared_setup(get_scenario("ohkami-2link-lqr"))
    lqr.force_sensors = [dataclasses.replace(lqr.force_sensors[0], cutoff_hz=50.0)]
    assert "unfiltered" in why_not(lqr)
    rk4 = _setup(**{"sim.integrator": "rk4"})
    assert "semi-implicit Euler" in why_not(rk4)

    own = _setup()
    own.controller.safety = HalvingSafetyLayer()  # a layer of the user's own: its limit() is not the kernel's
    assert "plain SafetyLayer" in why_not(own)


SCENARIO_RUNS = {
    "chiaverini-event-i": {"sim.duration": 1.3},
    "chiaverini-event-ii": {"sim.duration": 1.3},
    "chiaverini-event-iii": {"sim.duration": 1.3},
    "chiaverini-impact": {},
    "chiaverini-equilibrium": {"sim.duration": 1.0},
    "chiaverini-drift": {"sim.duration": 0.6},  # its friction companions run the reference loop
    "ohkami-2link-lqr": {},
}


def _scales(name: str, result) -> dict:
    """The LQR's columns of round-off: Φ against the arm's reach (1 m links), z = ∫(λ − λ0) dt
    against its integrand's scale over the run (the largest measured force times the duration)."""
    if name != "ohkami-2link-lqr":
        return {}
    return {"phi_wall": 1.0, "ctrl.force_integral": float(np.max(np.abs(result["h_meas_ft"]))) * result.t[-1]}


@pytest.mark.parametrize("name", list(SCENARIO_RUNS))
def test_the_scenarios_take_the_compiled_loop(name):
    """The Chiaverini scenarios' and ohkami-2link-lqr's runs take the compiled loop, their
    Results the reference loop's; the runs on a plane with friction take the reference loop."""
    scenario = apply_overrides(get_scenario(name), SCENARIO_RUNS[name])
    for run in [scenario, *scenario.companions().values()]:
        reason = why_not(prepared_setup(run))
        if reason is None:
            ref = run.simulate(compiled_loop=False)
            _assert_same(run.simulate(), ref, _scales(name, ref))
        else:  # chiaverini-drift's runs on a plane with Coulomb friction
            assert run.friction_mu > 0.0 and "spring plane" in reason
            assert "simulator" not in run.simulate().metadata

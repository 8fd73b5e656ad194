"""The plant's hard joint stops: an inelastic velocity constraint (sim/plant.py)."""

from __future__ import annotations

import numpy as np

from forcecontrol.control import Controller
from forcecontrol.robots import PlanarArm, panda
from forcecontrol.sim import Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate


class NoTorque(Controller):
    def compute(self, t, obs, ref):
        return np.zeros(self.model.nq)


def test_the_stop_impulse_acts_on_the_stopped_joint_only_and_takes_energy():
    """Joint 2 of a 2-link arm past its limit, moving outward: q₂ is put on the limit,
    q̇₂⁺ = 0, and the impulse M (q̇⁺ − q̇⁻) has no component on joint 1 (Newton's law with
    zero restitution through the inertia); the kinetic energy decreases."""
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8], com=[0.25, 0.2], inertias=[0.02, 0.01], q_limits=(-3.0, 1.0))
    plant = Plant(arm)
    q = np.array([0.3, 1.02])
    qd = np.array([0.7, 2.0])
    q_new, qd_new = plant._joint_stops(q, qd)
    np.testing.assert_allclose(q_new, [0.3, 1.0])
    assert qd_new[1] == 0.0
    M = arm.state(q_new, qd).M
    impulse = M @ (qd_new - qd)
    assert abs(impulse[0]) < 1e-12 and impulse[1] < 0.0
    assert 0.5 * qd_new @ M @ qd_new < 0.5 * qd @ M @ qd
    meta = plant.joint_limit_metadata(q_new[None, :])
    assert meta["stop_engagements"] == [0, 1] and np.isclose(meta["max_excursion"][1], 0.02)


def test_a_joint_moving_back_inside_is_only_put_on_its_limit():
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8], q_limits=(-3.0, 1.0))
    q_new, qd_new = Plant(arm)._joint_stops(np.array([0.3, 1.001]), np.array([0.7, -0.5]))
    np.testing.assert_allclose(q_new, [0.3, 1.0])
    np.testing.assert_array_equal(qd_new, [0.7, -0.5])


def test_a_panda_falling_onto_its_stops_stays_within_its_limits_and_never_gains_energy():
    robot = panda(joint_damping=0.0)
    setup = SimulationSetup(plant=Plant(robot), controller=NoTorque(robot), reference=ReferenceGenerator(ReferencePlan()),
                            q0=robot.q_home, duration=0.5)
    r = simulate(setup)
    lo, hi = robot.q_limits
    assert np.all(r["q"] >= lo - 1e-12) and np.all(r["q"] <= hi + 1e-12)
    jl = r.metadata["joint_limits"]
    assert jl["hit"] and sum(jl["stop_engagements"]) > 0
    E = np.array([robot.kinetic_energy(robot.state(q, qd)) + robot.potential_energy(q)
                  for q, qd in zip(r["q"][::10], r["qd"][::10])])
    assert np.max(E - E[0]) <= 1e-3 * np.ptp(E), "the stops only take energy (RK4's own error aside)"
    assert E[-1] < E[0] - 1.0, "the inelastic stops took energy"


def test_a_runs_joint_speeds_are_recorded_against_the_robots_limits():
    """The speed limits are recorded, not enforced: per joint the largest |q̇|, the control
    steps above the limit, and whether any joint went beyond it; a run's metadata has it,
    and `forcecontrol run` prints a note when it happened."""
    from click.testing import CliRunner

    from forcecontrol.sim.run_log import joint_speed_record

    qd = np.array([[0.5, -3.0], [1.5, 1.0], [-2.5, 0.1]])
    rec = joint_speed_record(np.array([2.0, 2.0]), qd)
    assert rec == {"limits": [2.0, 2.0], "max_speed": [2.5, 3.0], "steps_over": [1, 1], "exceeded": True}
    assert joint_speed_record(np.array([3.0, 3.5]), qd)["exceeded"] is False
    from forcecontrol.scenarios.base import get_scenario

    r = get_scenario("demo-impedance-planar").simulate()
    assert set(r.metadata["joint_speeds"]) == {"limits", "max_speed", "steps_over", "exceeded"}
    assert r.metadata["joint_speeds"]["exceeded"] is False
    # the note `forcecontrol run` prints, on a run whose record says a joint went beyond
    from types import SimpleNamespace

    import click

    from forcecontrol.cli import _print_run

    run = SimpleNamespace(overrides={}, stop=None, scenario=SimpleNamespace(name="x"),
                          counts={"reproduced": 0, "deviates": 0, "fails": 0}, claims=[],
                          result=SimpleNamespace(metadata={"joint_speeds": rec}))

    @click.command()
    def show():
        _print_run(run)

    out = CliRunner().invoke(show, [])
    assert "note: joint speeds beyond the robot's limits" in out.output
    assert "joint 1 2.5 against 2, joint 2 3 against 2" in out.output
    run.result.metadata["joint_speeds"] = joint_speed_record(np.array([3.0, 3.5]), qd)
    assert "note: joint speeds" not in CliRunner().invoke(show, []).output

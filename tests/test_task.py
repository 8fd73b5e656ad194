"""A user's task file: loaded section by section, run, its spec checked as claims; the
examples in examples/ run (shortened) and the rest force of the task obeys eq. 44."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.scenarios.demos import predicted_contact_force
from forcecontrol.task import TaskScenario, load_task, with_overrides

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: a run just past first contact and the ramp, per example: enough to exercise every part
SHORT = {"panda_press": 1.0, "own_urdf": 0.8, "polish_slide": 0.8, "insertion": 0.9, "press_box": 1.0}


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "task.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def test_every_example_is_tested() -> None:
    assert sorted(p.stem for p in EXAMPLES.glob("*.yaml")) == sorted(SHORT)


@pytest.mark.parametrize("name", sorted(SHORT))
def test_each_example_runs_into_contact_with_its_spec_as_claims(name: str) -> None:
    duration = SHORT[name]
    task = load_task(EXAMPLES / f"{name}.yaml", {"sim.duration": duration})
    run = task.run()
    m = run.result.metrics()
    assert m["first_contact_s"] is not None and m["first_contact_s"] < duration
    bounds = len(task.parsed_spec.bounds) * (1 + len(task.companions()))
    assert len(run.claims) == bounds and all(c.source == "user spec" for c in run.claims)
    assert run.overrides == {"sim.duration": duration} and all(c.overridden for c in run.claims)


@pytest.mark.parametrize("name", sorted(set(SHORT) - {"panda_press"}))
def test_each_example_meets_its_own_spec_over_its_whole_run(name: str) -> None:
    run = load_task(EXAMPLES / f"{name}.yaml").run()
    assert run.claims and all(c.status == "reproduced" for c in run.claims), [(c.name, c.value) for c in run.claims]


def test_the_panda_press_example_meets_its_spec_at_the_approach_speed_tune_finds() -> None:
    """The tuning example of docs/tasks.md: at its own 0.05 m/s the guarded approach hits the
    50 kN/m table hard enough to overshoot the 10 % bound; at 0.02 m/s every bound holds."""
    own = load_task(EXAMPLES / "panda_press.yaml").run()
    assert [c.name for c in own.claims if c.status != "reproduced"] == ["spec: force_overshoot < 0.10"]
    slow = load_task(EXAMPLES / "panda_press.yaml", {"motion.approach_speed_m_per_s": 0.02}).run()
    assert all(c.status == "reproduced" for c in slow.claims), [(c.name, c.value) for c in slow.claims]


def test_an_impedance_task_rests_at_the_force_of_eq_44() -> None:
    # quintic approach of the planar arm: the reference ends at the depth that springs in
    # series (K_P and k) give for f_d, so the rest force is f_d (eq. 44), whatever k
    for k in (5e3, 5e4):
        task = TaskScenario(robot={"builtin": "planar-2link", "q0": (-0.6, 1.6)},
                            contact={"stiffness": k, "normal": (1.0, 0.0, 0.0), "offset_m": 0.02},
                            controller={"kind": "ImpedanceControl",
                                        "gains": {"K_Mp": 1.0, "K_Dp": 150.0, "K_Pp": 1000.0, "null_stiffness": 0.0,
                                                  "null_damping": 0.0}},
                            motion={"approach_time_s": 0.4}, desired_force_N=6.0, sim={"duration": 1.0})
        r = task.simulate()
        f = r["h_true_surface"][r.t >= 0.8, 0].mean()
        n = np.array([1.0, 0.0, 0.0])
        depth = 6.0 * (1000.0 + k) / (1000.0 * k)  # f (K + k) / (K k)
        assert predicted_contact_force(1000.0, k, n, depth * n, np.zeros(3)) == pytest.approx(6.0)
        assert f == pytest.approx(6.0, rel=1e-4), k  # no noise: the transient's residue only


@pytest.mark.parametrize("f_c, delay", [(1.0, 1), (5.0, 3)])
def test_a_guarded_approach_rests_at_its_target_whatever_the_threshold(f_c: float, delay: int) -> None:
    # the surface is placed at contact from the tool's position and the force read there, so
    # the rest force is f_d within K k/(K + k) v (D T_s + c_n / k̂) (control.guarded), for a
    # low threshold and for one near the task force; counting the depth from where contact
    # was seen would put the threshold's force on top of f_d
    k, K, v, c_n, rate = 2e4, 1000.0, 0.02, 30.0, 1000.0
    task = TaskScenario(robot={"builtin": "planar-2link", "q0": (-0.6, 1.6)},
                        contact={"stiffness": k, "damping": c_n, "normal": (1.0, 0.0, 0.0), "offset_m": 0.01},
                        sensor={"delay_s": delay / rate},
                        controller={"kind": "ImpedanceControl",
                                    "gains": {"K_Mp": 1.0, "K_Dp": 150.0, "K_Pp": K, "null_stiffness": 0.0,
                                              "null_damping": 0.0}},
                        motion={"approach": "guarded", "approach_speed_m_per_s": v, "contact_force_N": f_c,
                                "ramp_time_s": 0.3},
                        desired_force_N=6.0, sim={"duration": 1.6})
    r = task.simulate()
    f = r["h_true_surface"][r.t >= 1.3, 0].mean()
    bound = K * k / (K + k) * v * (delay / rate + c_n / k)
    assert abs(f - 6.0) <= bound, (f, bound)
    # the depth is a set point (v_d = 0 along n in contact): the force rises to rest without
    # overshooting it (K_Dp v_d of the ramp, 150 × 1.875 d/T ≈ 6 N here with d = 6.3 mm, would be added)
    assert r["h_true_surface"][:, 0].max() <= 1.01 * f
    # the depth is a set point (v_d = 0 along n in contact): the force rises to rest without
    # overshooting it (K_Dp v_d of the ramp, 150 × 1.875 d/T ≈ 6 N here with d = 6.3 mm, would be added)
    assert r["h_true_surface"][:, 0].max() <= 1.01 * f


def test_a_stiffness_range_runs_both_ends_and_checks_the_spec_at_each() -> None:
    task = TaskScenario(contact={"stiffness": [1e4, 1e5]}, spec={"peak_force_N": "< 100"})
    assert sorted(task.companions()) == ["k = 10 kN/m", "k = 100 kN/m"]
    assert task._stiffness() == pytest.approx(np.sqrt(1e9))
    names = [c.name for c in task.parsed_spec.claims({"peak_force_N": 1.0}, "k = 1e4")]
    assert names == ["spec: peak_force_N < 100 (k = 1e4)"]


def test_the_parameters_record_every_gain_of_the_controller() -> None:
    data = TaskScenario().as_data()
    gains = data["controller"]["gains"]
    assert gains["K_Pp"] == 1000.0 and gains["K_Dp"] == 200.0 and "null_stiffness" in gains
    task = with_overrides(TaskScenario(), {"controller.gains.K_Dp": 300, "spec.peak_force_N": "< 20"})
    assert task.controller.gains.K_Dp == 300.0 and task.spec == {"peak_force_N": "< 20"}


@pytest.mark.parametrize("text, field", [
    ("robot: {urdf: nothing.urdf, frame: tool}\n", "robot.urdf"),
    ("robot: {builtin: ur5}\n", "robot.builtin"),
    ("contact: {stiffness: [1e5, 1e4]}\n", "contact.stiffness"),
    ("contact: {stifness: 1e4}\n", "contact.stifness"),
    ("controller: {kind: PIDControl}\n", "controller.kind"),
    ("controller: {kind: ImpedanceControl, gains: {K_Xp: 1}}\n", "controller.gains.K_Xp"),
    ("spec: {overshoot: '< 0.1'}\n", "spec.overshoot"),
    ("desired_force_N: -3\n", "desired_force_N"),
    ("motion: {approach: teleport}\n", "motion.approach"),
    ("contact: {stiffness: stiff}\n", "contact.stiffness"),
    ("robot: panda\n", "robot: expected a mapping"),
    ("controller: {kind: ImpedanceControl, gains: {K_Pp: soft}}\n", "controller.gains.K_Pp"),
    ("robot: {frame: nosuch}\n", "robot.frame"),
    ("sensor: {bias_N: [0.1, 0.2, 0.3]}\n", "sensor.bias_N"),
    ("sensor: {delay_s: 0.0015}\n", "sensor.delay_s"),
    ("sensor: {cutoff_hz: 5000}\n", "sensor.cutoff_hz: expected a cutoff below the control loop's Nyquist frequency 500 Hz"),
    ("robot: {q0: [0, 5, 0, -2, 0, 1.5, 0.7]}\n", r"robot.q0: expected each joint within its limits, got q0\[1\] = 5"),
    ("robot: {q0: [0, 0.1, 0]}\n", r"^robot.q0: expected"),
    ("robot: {task_rows: xyz}\n", "robot.task_rows"),
    ("spec: 'peak_force_N < 25'\n", "spec: expected a mapping"),
    ("motion: {slide_m: [0, 0, 0.1]}\n", "motion.slide_m"),
    ("motion: {approach: guarded, contact_force_N: 12}\n", "motion.contact_force_N"),
    ("sensor: {noise_std_N: 0.5}\nmotion: {approach: guarded, contact_force_N: 1}\n", "motion.contact_force_N"),
])
def test_a_bad_task_file_names_the_field(tmp_path: Path, text: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        load_task(_write(tmp_path, text))


def test_a_urdf_is_found_beside_its_task_file_and_needs_its_frame(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text((EXAMPLES / "robots" / "arm3.urdf").read_text(), encoding="utf-8")
    task = load_task(_write(tmp_path, "robot: {urdf: arm.urdf, frame: tool, q0: [0.6, 1.2, 0.6], task_rows: [0, 2, 4]}\n"))
    assert Path(task.robot.urdf) == tmp_path / "arm.urdf"
    assert task.build().plant.robot.nq == 3
    with pytest.raises(ConfigError, match="robot.frame"):
        load_task(_write(tmp_path, "robot: {urdf: arm.urdf}\n"))


def test_the_cli_runs_a_task_file_named_by_its_stem(tmp_path: Path) -> None:
    import json

    from click.testing import CliRunner

    from forcecontrol.cli import main

    r = CliRunner().invoke(main, ["run", str(EXAMPLES / "panda_press.yaml"), "--set", "sim.duration=0.8", "--json",
                                  "--out", str(tmp_path)])
    out = json.loads(r.stdout)
    assert out["scenario"] == "panda_press" and (tmp_path / "panda_press" / "summary.json").is_file()
    assert out["overrides"] == {"sim.duration": 0.8}
    assert {c["source"] for c in out["claims"]} == {"user spec"} and r.exit_code in (0, 1)
    assert r.exit_code == (0 if all(c["status"] != "fails" for c in out["claims"]) else 1)
    missing = CliRunner().invoke(main, ["run", str(tmp_path / "nosuch.yaml")])
    assert missing.exit_code == 2 and "task: expected a task file (YAML)" in missing.stderr
    bare = _write(tmp_path, "robot: {builtin: planar-2link}\nsim: {duration: 0.2}\n")
    unchecked = CliRunner().invoke(main, ["run", str(bare)])
    assert unchecked.exit_code == 0 and "note: nothing was checked (a task file without a spec:" in unchecked.stdout


def test_a_urdf_with_fewer_than_six_joints_controls_the_rows_its_joints_move_by_default():
    from dataclasses import replace

    task = load_task(EXAMPLES / "own_urdf.yaml")
    bare = replace(task, robot=replace(task.robot, task_rows=None))
    # arm3's joints all turn about y: the tool moves in x, z and turns about y
    assert bare._inner_controller("tool").rows == (0, 2, 4)


def test_a_force_bandwidth_is_designed_for_the_tasks_stiffness_estimate_unless_one_is_given():
    task = load_task(EXAMPLES / "polish_slide.yaml")  # parallel control, dynamic, on a 10 kN/m contact
    omega_b = 30.0  # [rad/s]
    designed = with_overrides(task, {"controller.gains.force_bandwidth": omega_b})
    ctrl = designed._inner_controller(designed.robot.tool_frame)
    # f/f_d = k̂/(K_Ap s² + K_Vp s + k̂) at ζ = 1 has its −3 dB point at ω_n √(√2 − 1), ω_n = √(k̂/K_Ap)
    K_Ap = 1.0e4 * (np.sqrt(2.0) - 1.0) / omega_b**2
    np.testing.assert_allclose(np.linalg.inv(ctrl.K_Ap_inv), K_Ap * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(ctrl.K_Vp, 2.0 * np.sqrt(1.0e4 * K_Ap) * np.eye(3), rtol=1e-12)
    own = with_overrides(designed, {"controller.gains.stiffness_estimate": 4.0e4})
    np.testing.assert_allclose(np.linalg.inv(own._inner_controller(own.robot.tool_frame).K_Ap_inv), 4 * K_Ap * np.eye(3),
                               rtol=1e-12)


def test_ideal_actuators_lift_the_limits_of_a_guarded_approachs_inner_law_too() -> None:
    # the guard and the law it wraps each have a safety layer; ideal actuators lift both
    from forcecontrol.control.guarded import GuardedApproach
    from forcecontrol.scenarios.base import lift_safety_limits

    controller = TaskScenario(motion={"approach": "guarded"}).build().controller  # the Panda
    assert isinstance(controller, GuardedApproach)
    assert np.all(np.isfinite(controller.inner.safety.effort_limits))  # the robot's, as built
    assert np.all(np.isfinite(controller.inner.safety.rate_limits))
    lift_safety_limits(controller)
    for layer in (controller.safety, controller.inner.safety):
        assert np.all(np.isinf(layer.effort_limits)) and np.all(np.isinf(layer.rate_limits))


def test_the_planar_built_ins_home_is_a_pose_its_tip_moves_from_and_a_singular_start_is_refused() -> None:
    """The planar arm's default start is its home, the elbow at a right angle (its zero pose
    is the stretched arm); a start where the tool cannot move along a task row, the stretched
    arm or a row the joints do not move, is refused naming robot.q0 and robot.task_rows."""
    from forcecontrol.task import BUILTIN_ROBOTS

    base = dict(contact={"stiffness": 2e4, "normal": (1.0, 0.0, 0.0), "offset_m": 0.02},
                controller={"kind": "ImpedanceControl", "gains": {"K_Mp": 1.0, "K_Dp": 150.0, "K_Pp": 1000.0}},
                motion={"approach_time_s": 0.4}, desired_force_N=6.0, sim={"duration": 0.6})
    task = TaskScenario(robot={"builtin": "planar-2link"}, **base)
    np.testing.assert_array_equal(task.build().q0, BUILTIN_ROBOTS["planar-2link"][3])
    assert task.simulate().metrics()["first_contact_s"] is not None
    for robot in ({"builtin": "planar-2link", "q0": (0.0, 0.0)},
                  {"builtin": "planar-2link", "q0": (-0.6, 1.6), "task_rows": (0, 2)}):
        with pytest.raises(ConfigError, match=r"^robot\.q0, robot\.task_rows: .*singular"):
            TaskScenario(robot=robot, **base).build()


def test_an_admittance_task_on_the_panda_rests_at_its_force_with_the_default_servo() -> None:
    """Admittance control at its defaults on the Panda: the joint servo (each joint critically
    damped on its own inertia) does not chatter, the torques stay within the effort limits,
    and the reference is placed for the compliant frame, the servo and the surface in series:
    the force rests within 2 % of f_d."""
    task = TaskScenario(robot={"builtin": "panda"},
                        contact={"stiffness": 2e4, "damping": 30.0, "offset_m": 0.01, "normal": (0.0, 0.0, -1.0)},
                        sensor={"noise_std_N": 0.0}, controller={"kind": "AdmittanceControl"}, desired_force_N=8.0,
                        motion={"approach": "guarded", "approach_speed_m_per_s": 0.03, "contact_force_N": 1.0,
                                "ramp_time_s": 0.4}, sim={"duration": 2.0})
    r = task.simulate()
    assert r.stop is None
    f = -r["h_true_surface"][:, 2]
    assert abs(f[r.t >= 1.8].mean() - 8.0) <= 0.02 * 8.0
    assert np.ptp(f[r.t >= 1.5]) < 0.1  # no limit cycle (it was 3-9 N at 20 Hz with one scalar servo gain)
    assert r.metadata["safety"]["clipped_effort"] == [0] * 7


def test_an_optional_field_is_overridden_by_any_value_the_file_could_give(tmp_path: Path) -> None:
    """A field None by default takes the value as given, whatever form the file gave it: a
    whole-number cutoff becomes 50.5 Hz, a list q0 another list, and None resets it; a value
    its section refuses is refused naming the path."""
    task = load_task(_write(tmp_path, "sensor: {cutoff_hz: 100}\nrobot: {q0: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]}\n"))
    assert with_overrides(task, {"sensor.cutoff_hz": 50.5}).sensor.cutoff_hz == 50.5
    assert with_overrides(task, {"sensor.cutoff_hz": None}).sensor.cutoff_hz is None
    q0 = [0.1, -0.3, 0, -2.2, 0, 2.0, 0.8]
    assert list(with_overrides(task, {"robot.q0": q0}).robot.q0) == q0
    with pytest.raises(ConfigError, match=r"sensor\.cutoff_hz: expected a number"):
        with_overrides(task, {"sensor.cutoff_hz": "abc"})


def test_an_admittance_task_on_the_planar_arm_rests_at_its_force() -> None:
    """The planar arm's joint servo is stiff enough only by half (its compliance is 42 % of
    the loop's): the depth's servo term read at the pose where the tool rests, f_d/k into the
    surface with its orientation held, brings the rest force within 0.5 % of f_d (read at
    the start it was 1.1 % short)."""
    task = TaskScenario(robot={"builtin": "planar-2link"},
                        contact={"stiffness": 2e4, "damping": 30.0, "offset_m": 0.02, "normal": (0.0, -1.0, 0.0)},
                        controller={"kind": "AdmittanceControl"}, desired_force_N=10.0,
                        motion={"approach": "quintic", "approach_time_s": 0.8, "ramp_time_s": 0.3},
                        sim={"duration": 4.0})
    r = task.simulate()
    f = -r["h_true_surface"][:, 1]  # along n = −y
    assert abs(f[r.t >= 3.5].mean() - 10.0) <= 0.005 * 10.0


def test_the_safety_section_sets_the_controllers_layer_and_a_tight_jump_keeps_a_spike_out() -> None:
    """safety.jump_N and force_rate_N_per_s become the guard's allowance, force_limit_N its
    stop; a bad value is refused naming the field. With the defaults one 1.5 kN sample
    passes the guard on a 10 N task; with jump_N = 50 N and 2e4 N/s it is rejected."""
    from forcecontrol.control import Observation, Reference

    task = TaskScenario(robot={"builtin": "planar-2link"}, safety={"force_limit_N": 60, "jump_N": 50,
                                                                   "force_rate_N_per_s": 2e4})
    layer = task.build().controller.safety
    assert (layer.force_limit, layer.jump_floor, layer.force_rate_limit) == (60.0, 50.0, 2e4)
    with pytest.raises(ConfigError, match=r"safety\.jump_N"):
        TaskScenario(safety={"jump_N": -1.0})

    def spike_rejected(t: TaskScenario) -> bool:
        ctrl = t.build().controller
        q = np.array(t.build().q0)
        h = np.array([0.0, -10.0, 0, 0, 0, 0])
        ctrl.reset(Observation(0.0, q, np.zeros(2), {"ft": h}))
        ctrl.step(0.0, Observation(0.0, q, np.zeros(2), {"ft": h}), Reference())
        ctrl.step(1e-3, Observation(1e-3, q, np.zeros(2), {"ft": h + np.array([0, -1500.0, 0, 0, 0, 0])}), Reference())
        return ctrl.safety.report()["rejected_total"] == 1

    base = TaskScenario(robot={"builtin": "planar-2link"})
    assert not spike_rejected(base)
    assert spike_rejected(with_overrides(base, {"safety.jump_N": 50.0, "safety.force_rate_N_per_s": 2e4}))

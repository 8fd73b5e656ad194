"""The gain design (forcecontrol.design) on loops whose best gains are known in closed form.

The loop of an integral force law on a contact of stiffness k, the force read one period
late: L(z) = a / (z (z − 1)), a = K k T. Its characteristic polynomial z² − z + a is Schur
stable for 0 < a < 1 (Jury), so GM = 1/a; |L(e^{jθ})| = a / (2 sin(θ/2)) is 1 at
θ_c = 2 arcsin(a/2), where the phase is −θ_c − (π/2 + θ_c/2), so PM = 90° − 1.5 θ_c [deg].
Over a range of k the tightest point is k_high, and the largest K meeting GM ≥ gm and
PM ≥ pm there is K* = min(1/gm, 2 sin(θ*/2)) / (k_high T), θ* = (90° − pm)/1.5; the
closed loop's bandwidth grows with a, so K* is the design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import pytest

from forcecontrol.analysis.linear_models import loop_margins
from forcecontrol.design import (DesignSettings, GainRange, Requirements, closed_loop_bandwidth, closed_loop_response,
                                 design_gains,
                                 parse_delay, parse_gain, parse_margins, parse_range)
from forcecontrol.errors import ConfigError

T = 1e-3  # [s]


@dataclass
class _Model:
    open_loop: object

    @property
    def closed_loop(self):
        return ct.feedback(self.open_loop, 1)

    def margins(self):
        return loop_margins(self.open_loop)


def integral_loop(gains, k):
    return _Model(ct.tf([gains["K_I"] * k * T], [1.0, -1.0, 0.0], T))


def best_gain(gm, pm, k_high):
    theta = math.radians((90.0 - pm) / 1.5)
    return min(1.0 / gm, 2.0 * math.sin(theta / 2.0)) / (k_high * T)


#: the compass search stops at a step of 0.005 in log10 K: 1.16 % below the bound at most
SEARCH_RESOLUTION = 10.0 ** 0.005 - 1.0
#: a coarser grid and check than the defaults (the search's resolution unchanged)
FAST = DesignSettings(grid=5, stiffness_points=5, check_points=15)


@pytest.mark.parametrize("gm, pm", [(2.0, 45.0), (1.5, 60.0)], ids=["gain-margin-binds", "phase-margin-binds"])
def test_the_design_is_the_largest_gain_meeting_the_margins_at_the_stiffest_contact(gm, pm):
    k_low, k_high = 1e3, 1e5
    d = design_gains(integral_loop, [GainRange("K_I", 1e-4, 1.0)], (k_low, k_high), Requirements(gm, pm, peak=math.inf),
                     settings=FAST)
    assert d.feasible
    K_star = best_gain(gm, pm, k_high)
    assert K_star * (1.0 - SEARCH_RESOLUTION) <= d.gains["K_I"] <= K_star
    assert d.worst_stiffness == pytest.approx(k_high, rel=1e-9)
    assert d.gain_margin >= gm and d.phase_margin_deg >= pm
    a = d.gains["K_I"] * k_high * T
    assert d.gain_margin == pytest.approx(1.0 / a, rel=1e-6)


def test_an_interior_worst_stiffness_is_found_by_the_dense_check_and_added_to_the_search():
    # a loop gain a = K T h(k) peaked inside the range (h(k_c) = k_c): a search set of only
    # the two ends sees a's value there, far below the peak; the check must find k_c
    k_c = 1e4

    def h(k):
        return k_c * math.exp(-math.log(k / k_c) ** 2)

    def peaked(gains, k):
        return _Model(ct.tf([gains["K_I"] * h(k) * T], [1.0, -1.0, 0.0], T))

    d = design_gains(peaked, [GainRange("K_I", 1e-4, 1.0)], (1e3, 1e5), Requirements(2.0, 0.0, peak=math.inf),
                     settings=DesignSettings(grid=5, stiffness_points=2, check_points=15))
    assert d.feasible and d.rounds >= 2
    assert d.worst_stiffness == pytest.approx(k_c, rel=1e-2)
    K_star = 0.5 / (k_c * T)
    assert K_star * (1.0 - SEARCH_RESOLUTION) * 0.999 <= d.gains["K_I"] <= K_star * 1.0001
    assert d.gain_margin >= 2.0 * 0.9999


def test_a_box_with_no_stable_point_is_reported_infeasible_with_its_best_attempt():
    k_high = 1e5
    K_unstable = 1.0 / (k_high * T)  # a = 1: marginal at k_high
    d = design_gains(integral_loop, [GainRange("K_I", 2 * K_unstable, 20 * K_unstable)], (1e3, k_high), settings=FAST)
    assert not d.feasible and d.gains is None
    assert d.best_infeasible is not None and d.best_infeasible["normalised_margin"] < 1.0


def test_a_gain_on_its_search_bound_is_noted():
    d = design_gains(integral_loop, [GainRange("K_I", 1e-6, 1e-3)], (1e3, 1e5), Requirements(peak=math.inf),
                     settings=FAST)
    assert d.feasible and d.gains["K_I"] == pytest.approx(1e-3)
    assert any("search bound" in n for n in d.notes)


def test_the_peak_bound_keeps_the_closed_loop_damped():
    # the same loop under mt = 1.3 alone: T = a/(z² − z + a) peaks where a ≥ ~0.2; the design
    # meets the bound and a larger gain would not
    d = design_gains(integral_loop, [GainRange("K_I", 1e-4, 1.0)], (1e3, 1e5), Requirements(1.0, 0.0, peak=1.3),
                     settings=FAST)
    assert d.feasible and max(p.peak for p in d.check) <= 1.3
    _, peak_above = closed_loop_response(integral_loop({"K_I": d.gains["K_I"] * 1.05}, 1e5).closed_loop)
    assert peak_above > 1.3


def test_the_bandwidth_and_peak_of_first_and_second_order_loops_are_their_closed_forms():
    assert closed_loop_bandwidth(ct.tf([5.0], [1.0, 5.0])) == pytest.approx(5.0, rel=2e-3)
    zeta, wn = 0.3, 10.0  # M_T = 1/(2ζ√(1 − ζ²)); ω_b = ω_n √(1 − 2ζ² + √(4ζ⁴ − 4ζ² + 2))
    bandwidth, peak = closed_loop_response(ct.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]))
    assert peak == pytest.approx(1.0 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-3)
    assert bandwidth == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2 + math.sqrt(4 * zeta**4 - 4 * zeta**2 + 2)),
                                      rel=2e-3)
    # discrete: the ZOH image of 1/(τs + 1) at T ≪ τ keeps its −3 dB point
    assert closed_loop_bandwidth(ct.c2d(ct.tf([20.0], [1.0, 20.0]), 1e-4)) == pytest.approx(20.0, rel=5e-3)


def test_the_options_parse_and_name_the_option_on_bad_input():
    assert parse_delay("2ms") == pytest.approx(0.002)
    assert parse_delay("500us") == pytest.approx(5e-4)
    assert parse_delay("0.003") == pytest.approx(0.003)
    r = parse_margins("gm=6dB,pm=30,mt=inf")
    assert r.peak == math.inf
    assert r.gain_margin == pytest.approx(10 ** (6 / 20)) and r.phase_margin_deg == 30.0
    assert parse_margins("pm=50").gain_margin == 2.0
    assert parse_range("1e3:1e5", "--stiffness") == (1e3, 1e5)
    g = parse_gain("K_Ap=0.5:50")
    assert (g.name, g.low, g.high) == ("K_Ap", 0.5, 50.0)
    for bad, call, word in [("2 fortnights", parse_delay, "--delay"), ("gm=2,zz=3", parse_margins, "--margins"),
                            ("1e5:1e3", lambda t: parse_range(t, "--stiffness"), "--stiffness"),
                            ("K_Ap", parse_gain, "--gain"), ("pm=95", parse_margins, "margins.pm"),
                            ("gm=0.5", parse_margins, "margins.gm")]:
        with pytest.raises(ConfigError, match=word.replace(".", r"\.")):
            call(bad)


# -- a task's design, verified in simulation ----------------------------------------------------

PLANAR_TASK = {
    "robot": {"builtin": "planar-2link", "q0": [-0.6, 1.6]},
    "contact": {"stiffness": [2.0e3, 2.0e4], "damping": 0.0, "offset_m": 0.02, "normal": [1, 0, 0]},
    "sensor": {"delay_s": 0.001},
    "controller": {"kind": "ImpedanceControl",
                   "gains": {"K_Mp": 1.0, "K_Dp": 150.0, "K_Pp": 1000.0, "null_stiffness": 0.0, "null_damping": 0.0}},
    "motion": {"approach_time_s": 0.4},
    "desired_force_N": 6.0,
    "sim": {"duration": 0.8},
}


@pytest.fixture(scope="module")
def planar_task_file(tmp_path_factory):
    import yaml

    path = tmp_path_factory.mktemp("design") / "planar.yaml"
    path.write_text(yaml.safe_dump(PLANAR_TASK), encoding="utf-8")
    return path


def test_a_tasks_design_keeps_its_margins_on_the_check_set_and_settles_at_both_ends_and_inside(planar_task_file):
    from forcecontrol.design import design_task
    from forcecontrol.task import load_task

    task = load_task(planar_task_file)
    r = design_task(task, settings=DesignSettings(grid=3, tolerance=0.05, stiffness_points=2, check_points=5))
    d = r.design
    assert d.feasible and set(d.gains) == {"K_Mp", "K_Dp"}
    req = d.requirements
    assert all(p.stable and p.gain_margin >= req.gain_margin and p.phase_margin_deg >= req.phase_margin_deg
               and p.peak <= req.peak for p in d.check)
    assert [run.stiffness for run in r.runs] == pytest.approx([2e3, math.sqrt(2e3 * 2e4), 2e4])
    assert r.verified, [run.as_dict() for run in r.runs]
    assert "K_Mp:" in r.snippet() and "kind: ImpedanceControl" in r.snippet()


def test_gains_the_model_calls_unstable_do_not_settle_in_simulation_and_stable_ones_do(planar_task_file):
    # K_D/K_M = 1.7e4 1/s against a 1 ms period: the discrete loop is unstable (model), and
    # the run must not settle; the task's own ratio (150 1/s) settles
    from forcecontrol.design import TaskLoop, verify
    from forcecontrol.task import load_task

    task = load_task(planar_task_file)
    loop = TaskLoop.of(task)
    unstable, stable = {"K_Mp": 0.03, "K_Dp": 500.0}, {"K_Mp": 0.3, "K_Dp": 55.0}
    assert not loop(unstable, 2e4).margins().stable and loop(stable, 2e4).margins().stable
    bad, good = verify(task, unstable, [2e4], loop.delay_s)[0], verify(task, stable, [2e4], loop.delay_s)[0]
    assert not bad.settled and good.settled


def test_the_design_command_prints_json_and_names_bad_input(planar_task_file):
    import json

    from click.testing import CliRunner

    from forcecontrol.cli import main

    runner = CliRunner()
    out = runner.invoke(main, ["design", str(planar_task_file), "--grid", "2", "--no-verify", "--json",
                               "--stiffness", "3e3", "--margins", "gm=2,pm=40"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert data["feasible"] and data["stiffness_range_N_per_m"] == [3e3, 3e3]
    assert data["required"]["phase_margin_deg"] == 40 and data["guaranteed"]["gain_margin"] >= 2
    for args, word in [(["--delay", "1.5ms"], "--delay"), (["--stiffness", "5e3:2e3"], "--stiffness"),
                       (["--gain", "K_Zz=1:2"], "--gain K_Zz")]:
        bad = runner.invoke(main, ["design", str(planar_task_file), "--no-verify", *args])
        assert bad.exit_code == 2 and word in bad.output, bad.output
    not_a_task = runner.invoke(main, ["design", "demo-impedance-planar"])
    assert not_a_task.exit_code == 2 and "task file" in not_a_task.output


def test_the_design_command_prints_each_runs_verdict_on_the_tasks_own_spec(tmp_path):
    """Beside each verification run's "steady at the end" the text output gives the task's
    spec, which the design does not search for: here a peak bound no run meets."""
    import yaml
    from click.testing import CliRunner

    from forcecontrol.cli import main

    path = tmp_path / "planar_spec.yaml"
    path.write_text(yaml.safe_dump({**PLANAR_TASK, "spec": {"peak_force_N": "< 0.1", "final_force_N": "4..8"}}),
                    encoding="utf-8")
    out = CliRunner().invoke(main, ["design", str(path), "--grid", "2"])
    lines = [line for line in out.output.splitlines() if "the task's spec" in line]
    assert len(lines) == 3, out.output
    assert all("1 of 2 hold; fails: peak_force_N < 0.1" in line for line in lines), out.output
    assert out.output.count("steady at the end") == 3


def test_a_noisy_sensor_does_not_fail_the_flat_force_test_of_a_stable_design(planar_task_file):
    """With 0.2 N of sensor noise the stable gains' force spreads beyond 2 % of f_d over the
    last 0.2 s (the loop holds the measured force, so the true one moves with the noise); the
    test allows 6 σ more, and still fails the unstable gains."""
    import numpy as np

    from forcecontrol.design import SETTLE_BAND, SETTLE_WINDOW_S, TaskLoop, verify
    from forcecontrol.task import load_task, with_overrides

    task = with_overrides(load_task(planar_task_file), {"sensor.noise_std_N": 0.2})
    loop = TaskLoop.of(task)
    good = verify(task, {"K_Mp": 0.3, "K_Dp": 55.0}, [2e4], loop.delay_s)[0]
    tail = good.f[good.t >= good.t[-1] - SETTLE_WINDOW_S]
    assert np.ptp(tail) > SETTLE_BAND * 6.0  # the noise alone would fail the 2 % band
    assert good.settled
    assert not verify(task, {"K_Mp": 0.03, "K_Dp": 500.0}, [2e4], loop.delay_s)[0].settled

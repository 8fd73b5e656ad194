"""Tuning: the ranking on hand-built rows (closed cases), the spec of a tuning, the best
point's margins against the Routh bound, the figure, and `forcecontrol tune` end to end on
a short planar task whose winner the physics names."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from forcecontrol.cli import main
from forcecontrol.errors import ConfigError
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.spec import Spec, parse_bound
from forcecontrol.sweep import Axis, SweepRow, load_scenario
from forcecontrol.tune import (
    ERROR,
    FAILS,
    MEETS,
    TuneResult,
    TuneRow,
    best_snippet,
    check_point,
    loop_margins_of,
    normalised_margin,
    rank_points,
    tune_figure,
    tune_spec,
)

# -- the margin and the ranking, closed cases -------------------------------------------------


@pytest.mark.parametrize("metric, text, measured, margin", [
    ("settling_time_s", "< 0.5", 0.25, 0.5),          # (0.5 - 0.25) / 0.5
    ("settling_time_s", "< 0.5", 0.5, 0.0),           # on the bound: holds, margin 0
    ("settling_time_s", "< 0.5", 0.6, -0.2),
    ("peak_force_N", ">= 5", 4.0, -0.2),              # (4 - 5) / 5
    ("peak_force_N", ">= 5", 7.5, 0.5),
    ("final_force_N", "9.8..10.2", 10.1, 0.5),        # min(0.3, 0.1) / 0.2
    ("final_force_N", "9.8..10.2", 10.0, 1.0),        # the centre
    ("final_force_N", "9.8..10.2", 10.4, -1.0),       # 0.2 beyond, over the half-width 0.2
    ("force_overshoot", "<= 0", 0.5, -0.5),           # a zero bound: in the metric's unit
])
def test_normalised_margin_is_the_fraction_of_the_bound_left(metric, text, measured, margin):
    b = parse_bound(metric, text)
    assert normalised_margin(b, measured) == pytest.approx(margin, abs=1e-12)
    # its sign is the spec's own verdict
    (claim,) = Spec((b,)).claims({_key(metric): measured})
    assert claim.holds == (normalised_margin(b, measured) >= 0.0)


def test_a_missing_or_non_finite_metric_is_infinitely_far():
    b = parse_bound("settling_time_s", "< 0.5")
    assert normalised_margin(b, None) == -math.inf
    assert normalised_margin(b, math.nan) == -math.inf


def test_a_run_that_never_touched_is_infinitely_far_on_every_bound_and_ranks_after_a_real_violation():
    """No first contact: its free-space peak of 0 N is no margin to a peak bound (as the spec's
    claims read it); it ranks after a point that touched and overshot."""
    spec = Spec.parse({"peak_force_N": "< 16"})
    untouched = SweepRow(0, {"x": 0}, metrics={"first_contact_s": None, "peak_force_N": 0.0})
    overshot = SweepRow(1, {"x": 1}, metrics={"first_contact_s": 0.5, "peak_force_N": 17.5})
    ranked = rank_points([untouched, overshot], spec)
    assert [p.index for p in ranked] == [1, 0]
    assert ranked[1].worst_violation == math.inf and ranked[1].checks[0].measured is None


def _key(metric: str) -> str:
    from forcecontrol.spec import SPEC_METRICS

    return SPEC_METRICS[metric][0]


def _row(k: int, settle: float | None, overshoot: float, error: str | None = None) -> SweepRow:
    return SweepRow(k, {"x": k}, metrics={"force_settling_time_s": settle, "force_overshoot": overshoot}, error=error)


SPEC = Spec.parse({"settling_time_s": "< 0.5", "force_overshoot": "< 0.1"})


def test_ranking_meets_first_by_maximin_then_fails_by_count_and_violation_then_errors():
    rows = [
        _row(0, 0.25, 0.05),   # margins 0.5, 0.5: score 0.5
        _row(1, 0.10, 0.08),   # 0.8, 0.2: score 0.2 (its overshoot is nearer its bound)
        _row(2, 0.60, 0.05),   # fails 1, violation 0.2
        _row(3, 0.90, 0.20),   # fails 2, worst violation max(0.8, 1.0) = 1.0
        _row(4, 0.55, 0.30),   # fails 2, worst violation max(0.1, 2.0) = 2.0
        _row(5, 0.10, 0.01, error="SafetyStop: at t = 0.3 s, effort limit"),
        _row(6, None, 0.05),   # never settled: fails 1, violation inf (but only one bound failed)
        _row(7, 0.25, 0.05),   # ties with 0: after it, by point order
    ]
    ranked = rank_points(rows, SPEC)
    assert [p.index for p in ranked] == [0, 7, 1, 2, 6, 3, 4, 5]
    assert [p.rank for p in ranked] == list(range(1, 9))
    by = {p.index: p for p in ranked}
    assert by[0].status == MEETS and by[0].score == pytest.approx(0.5)
    assert by[1].score == pytest.approx(0.2)
    assert by[2].status == FAILS and by[2].failed == 1 and by[2].worst_violation == pytest.approx(0.2)
    assert by[3].failed == 2 and by[3].worst_violation == pytest.approx(1.0)
    assert by[4].worst_violation == pytest.approx(2.0)
    assert by[6].worst_violation == math.inf and not by[6].checks[0].holds
    assert by[5].status == ERROR and by[5].score is None  # an error ranks last, whatever its metrics


def test_the_score_never_falls_as_a_metric_improves():
    # maximin is monotone: a smaller settling time (its good direction) never lowers the score
    settles = np.linspace(0.0, 0.5, 11)
    scores = [check_point(_row(0, s, 0.02), SPEC).score for s in settles]
    assert all(a >= b for a, b in zip(scores, scores[1:]))


def test_an_absolute_bound_judges_the_magnitude():
    spec = Spec.parse({"steady_state_error_N": "< 0.2"})
    p = check_point(SweepRow(0, {}, metrics={"force_steady_state_error_N": -0.3}), spec)
    assert p.status == FAILS and p.checks[0].measured == pytest.approx(0.3)
    assert p.checks[0].margin == pytest.approx(-0.5)


def test_a_stiffness_range_is_judged_at_its_worst_run():
    row = TuneRow(0, {}, metrics={"force_overshoot": 0.02}, runs={"k = 1e5 N/m": {"force_overshoot": 0.15},
                                                                     "k = 1e3 N/m": {"force_overshoot": 0.05}})
    p = check_point(row, Spec.parse({"force_overshoot": "< 0.1"}))
    assert p.status == FAILS
    assert p.checks[0].run == "k = 1e5 N/m" and p.checks[0].margin == pytest.approx(-0.5)


def test_no_bounds_cannot_rank():
    with pytest.raises(ConfigError, match="a spec is needed"):
        rank_points([_row(0, 0.1, 0.0)], Spec())


# -- the spec of a tuning ---------------------------------------------------------------------

PLANAR_TASK = {
    "robot": {"builtin": "planar-2link", "q0": [-0.6, 1.6]},
    "contact": {"stiffness": 1.0e4, "damping": 0.0, "offset_m": 0.02, "normal": [1, 0, 0]},
    "controller": {"kind": "ImpedanceControl",
                   "gains": {"K_Mp": 1.0, "K_Dp": 150.0, "K_Pp": 1000.0, "null_stiffness": 0.0, "null_damping": 0.0}},
    "motion": {"approach_time_s": 0.4},
    "desired_force_N": 6.0,
    "sim": {"duration": 0.7},
    "spec": {"settling_time_s": "< 0.2", "peak_force_N": "< 30"},
}


@pytest.fixture
def planar_task(tmp_path: Path) -> Path:
    path = tmp_path / "planar.yaml"
    path.write_text(yaml.safe_dump(PLANAR_TASK), encoding="utf-8")
    return path


def test_the_spec_is_the_tasks_with_each_option_replacing_or_adding_a_bound(planar_task):
    task = load_scenario(str(planar_task))
    spec = tune_spec(task, ["peak_force_N=< 12", "force_overshoot=<= 0.5"])
    assert spec.as_data() == {"settling_time_s": "< 0.2", "peak_force_N": "< 12", "force_overshoot": "<= 0.5"}


@pytest.mark.parametrize("option, fragment", [
    ("overshoot=< 0.1", "--spec overshoot: unknown metric"),
    ("force_overshoot=0.1", "--spec force_overshoot: expected a bound such as"),
    ("force_overshoot", "--spec: expected METRIC=BOUND"),
])
def test_a_bad_spec_option_names_itself(planar_task, option, fragment):
    with pytest.raises(ConfigError, match=fragment):
        tune_spec(load_scenario(str(planar_task)), [option])


def test_a_scenario_without_a_spec_needs_one():
    with pytest.raises(ConfigError, match="a spec is needed"):
        tune_spec(get_scenario("chiaverini-equilibrium"), [])


# -- margins ----------------------------------------------------------------------------------


def test_margins_of_the_parallel_loop_match_routh():
    # L = k (K_f s + K_i) / (s (M_d s² + K_v s + K_p)) (eq. 15): the closed loop
    # M_d s³ + K_v s² + (K_p + g K_f k) s + g K_i k is stable while
    # K_v (K_p + g K_f k) > M_d g K_i k, i.e. up to g = K_v K_p / (k (M_d K_i − K_v K_f)),
    # and L ∝ k, so it is stable on walls up to g k = K_v K_p / (M_d K_i − K_v K_f)
    sc = apply_overrides(get_scenario("chiaverini-equilibrium"), {"K_f": 0.2})
    M_d, K_p, K_v, K_f, K_i, k = sc.M_d, sc.K_p, sc.K_v, 0.2, sc.K_i, sc.wall_stiffness
    (entry,) = loop_margins_of(sc).values()
    g = K_v * K_p / (k * (M_d * K_i - K_v * K_f))
    assert entry["stable"] and entry["gain_margin"] == pytest.approx(g, rel=1e-6)
    assert entry["stiffness_field"] == "wall_stiffness"
    lo, hi = entry["stable_stiffness_N_per_m"]
    assert lo == 0.0 and hi == pytest.approx(K_v * K_p / (M_d * K_i - K_v * K_f), rel=1e-6)


def test_a_loop_not_proportional_to_the_stiffness_gets_no_stiffness_bound():
    # the hybrid loop's K_fh = K_f + K_p/k depends on k: L(2k) is not 2 L(k)
    margins = loop_margins_of(get_scenario("chiaverini-event-i"))
    parallel = next(v for label, v in margins.items() if label.startswith("parallel"))
    hybrid = next(v for label, v in margins.items() if label.startswith("hybrid"))
    assert "stable_stiffness_N_per_m" in parallel
    assert "not proportional to wall_stiffness" in hybrid["stiffness_bound"]


def test_a_tasks_margins_are_its_force_loops(planar_task):
    # the task's force loop along its normal (analysis.force_loops): one loop at its one stiffness
    margins = loop_margins_of(load_scenario(str(planar_task)))
    assert margins is not None and len(margins) == 1
    (entry,) = margins.values()
    assert entry["stable"] and entry["gain_margin"] > 1.0


# -- the snippet ------------------------------------------------------------------------------


def test_the_snippet_pasted_into_the_task_gives_the_best_point(planar_task, tmp_path):
    point = {"controller.gains.K_Pp": 3000.0, "controller.gains.K_Dp": 150.0, "contact.damping": 5.0}
    best = load_scenario(str(planar_task), point)
    snippet = yaml.safe_load(best_snippet(best, list(point), str(planar_task)))
    assert snippet["controller"]["gains"]["K_Dp"] == 150.0  # swept, shown though the file has it
    pasted = tmp_path / "pasted.yaml"
    pasted.write_text(yaml.safe_dump({**PLANAR_TASK, **snippet}), encoding="utf-8")
    again = load_scenario(str(pasted))
    assert {k: v for k, v in again.as_data().items() if k != "task"} == \
        {k: v for k, v in best.as_data().items() if k != "task"}


# -- the figure (hand-built rows: no simulation) ----------------------------------------------


@pytest.mark.parametrize("n_axes", [1, 2, 3])
def test_the_figure_is_drawn_for_one_two_and_more_axes(tmp_path, n_axes):
    axes = [Axis(f"a{i}", (1.0, 2.0)) for i in range(n_axes)]
    import itertools

    rows = [SweepRow(k, dict(zip([a.path for a in axes], combo)),
                     metrics={"force_settling_time_s": 0.1 * (k + 1), "force_overshoot": 0.02 * k})
            for k, combo in enumerate(itertools.product(*(a.values for a in axes)))]
    ranked = rank_points(rows, SPEC)
    result = TuneResult("t", "t", {}, axes, SPEC, ranked, None, "")
    path = tune_figure(result, tmp_path / "tune.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- the command, end to end ------------------------------------------------------------------


def _tune(*args: str):
    return CliRunner().invoke(main, ["tune", *args], catch_exceptions=False)


def test_tune_ranks_the_stiffer_better_damped_corner_first(planar_task, tmp_path):
    # Impedance with force measurement on a k = 10 kN/m wall (M = 1 kg): in contact
    # M ẍ + D ẋ + (K + k) x = …, whose oscillation decays as exp(−D t / 2M). At D = 20 N s/m
    # that is 10 /s: from an impact of several newtons (the tool arrives at ~0.1 m/s) the
    # force needs ln(A / 0.12 N) / 10 > 0.2 s to stay in the 2 % band of 6 N for any
    # A > 0.9 N, so both D = 20 points fail settling_time_s < 0.2. At D = 150 (ζ ≈ 0.7) the
    # transient dies in ~8M/D ≈ 0.05 s after the quintic reference stops at 0.4 s, and the
    # stiffer K needs less depth f (K + k)/(K k), so the tool meets the wall later in the
    # ramp and settles sooner after first contact: (K = 3000, D = 150) wins.
    out = tmp_path / "out"
    r = _tune(str(planar_task), "--grid", "controller.gains.K_Pp=1000:3000:2", "--values",
              "controller.gains.K_Dp=20,150", "--workers", "2", "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert set(data) >= {"task", "axes", "points", "spec", "meets_spec", "ranking", "best", "best_yaml", "margins",
                         "rows", "artifacts"}
    assert data["best"]["overrides"] == {"controller.gains.K_Pp": 3000.0, "controller.gains.K_Dp": 150}
    verdict = {(row["overrides"]["controller.gains.K_Pp"], row["overrides"]["controller.gains.K_Dp"]): row["meets_spec"]
               for row in data["rows"]}
    assert verdict == {(1000.0, 20): False, (3000.0, 20): False, (1000.0, 150): True, (3000.0, 150): True}
    assert data["meets_spec"] == 2 and len(data["margins"]) == 1  # the best point's force loop
    assert yaml.safe_load(data["best_yaml"])["controller"]["gains"]["K_Pp"] == 3000.0
    folder = out / "tune-planar"
    assert Path(data["artifacts"]["figure"]) == folder / "tune.png"
    assert (folder / "tune.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((folder / "tune.json").read_text())["best"]["index"] == data["best"]["index"]
    import pandas as pd

    table = pd.read_csv(folder / "tune.csv")
    assert list(table["rank"]) == [1, 2, 3, 4]
    assert table["settling_time_s [s]"].dtype.kind == "f" and table["peak_force_N [N]"].dtype.kind == "f"
    assert list(table["meets_spec"]) == [True, True, False, False]
    # nothing is overwritten: the same --out gets a new folder
    r2 = _tune(str(planar_task), "--values", "controller.gains.K_Dp=150", "--set", "sim.duration=0.6",
               "--out", str(out))
    assert r2.exit_code == 0, r2.output
    assert (out / "tune-planar-2" / "tune.csv").is_file()
    assert "margins: " in r2.stdout and "gain margin" in r2.stdout


def test_tune_exits_1_when_no_point_meets_the_spec(planar_task):
    # the force must reach the 6 N it settles at, so a peak below 5 N cannot be met
    r = _tune(str(planar_task), "--values", "controller.gains.K_Dp=150", "--set", "sim.duration=0.6",
              "--spec", "peak_force_N=< 5")
    assert r.exit_code == 1, r.output
    assert "0/1 points meet the spec" in r.stdout and "FAIL" in r.stdout


def test_tune_reports_the_margins_of_a_scenario_with_a_linear_model():
    r = _tune("chiaverini-equilibrium", "--values", "K_f=0.2", "--set", "sim.duration=0.3",
              "--spec", "peak_force_N=< 1000", "--json")
    data = json.loads(r.stdout)
    (entry,) = data["margins"].values()
    assert entry["gain_margin"] == pytest.approx(100.0 * 2500.0 / (5000.0 * (50.0 - 100.0 * 0.2)), rel=1e-6)
    assert yaml.safe_load(data["best_yaml"]) == {"sim": {"duration": 0.3}, "K_f": 0.2}  # the --set field too


@pytest.mark.parametrize("args, fragment", [
    (["--grid", "controller.gains.K_Pp=1000:3000:2", "--spec", "overshoot=< 0.1"], "--spec overshoot: unknown metric"),
    (["--grid", "controller.gains.K_Pp=1000:3000:2", "--spec", "force_overshoot=< x"], "--spec force_overshoot"),
    (["--grid", "controller.gains.K_Xx=1:2:2"], "controller.gains.K_Xx"),
    (["--values", "spec.peak_force_N=< 5,< 9"], "spec.peak_force_N: the spec ranks the points and is not swept"),
    (["--grid", "controller.gains.K_Pp=1000:3000:2", "--set", "controller.gains.K_Pp=5"], "both set"),
])
def test_tune_bad_input_is_one_line_and_exit_2(planar_task, args, fragment):
    r = _tune(str(planar_task), *args)
    assert r.exit_code == 2
    assert fragment in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_tune_a_scenario_without_a_spec_is_exit_2():
    r = _tune("chiaverini-equilibrium", "--values", "K_f=0.2,3")
    assert r.exit_code == 2 and "a spec is needed" in r.stderr


def test_tune_runs_a_batched_scenario_on_the_batched_path_with_the_scalar_rows():
    """A paper's scenario with the batched simulator (demo-impedance-planar) is tuned on the
    batched path, the fixed overrides with each point; its rows (overrides without the fixed
    ones, metrics, claims) are those of the scalar path point by point, and the path is said."""
    from functools import partial

    from forcecontrol.sweep import run_sweep
    from forcecontrol.tune import run_tune_point, tune

    fixed = {"sim.duration": 0.8}
    result = tune("demo-impedance-planar", grids=["controller.K_Pp=400:1200:3"], spec=["force_overshoot=< 0.5"],
                  fixed=fixed, workers=1)
    assert result.path == "batched" and result.as_dict()["path"] == "batched"
    rows = sorted((p.row for p in result.ranked), key=lambda r: r.index)
    scalar = run_sweep("demo-impedance-planar", [r.overrides for r in rows], workers=1,
                       runner=partial(run_tune_point, fixed))
    for a, b in zip(rows, scalar):
        assert a.overrides == b.overrides == {"controller.K_Pp": a.overrides["controller.K_Pp"]}
        assert (a.claims, a.error) == (b.claims, b.error)
        for k, v in b.metrics.items():
            assert a.metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-12, nan_ok=True), k


def test_the_snippet_holds_the_set_fields_as_well_as_the_swept_ones(planar_task):
    """A `--set` field outside the swept sections is part of the point as ranked: the snippet
    carries it (it was left out, and pasting the snippet lost it)."""
    from forcecontrol.tune import tune

    result = tune(str(planar_task), values=["controller.gains.K_Dp=150"], spec=["peak_force_N=< 1000"],
                  fixed={"sim.duration": 0.3, "contact.damping": 5.0}, workers=1)
    snippet = yaml.safe_load(result.snippet)
    assert snippet["controller"]["gains"]["K_Dp"] == 150.0
    assert snippet["sim"]["duration"] == 0.3 and snippet["contact"]["damping"] == 5.0

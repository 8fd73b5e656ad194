"""The sweep library: grid parsing and validation, point order, erroring points, backends."""

from __future__ import annotations

import csv
import io
import sys
import types

import numpy as np
import pytest

from forcecontrol.errors import ConfigError, UnknownNameError
from forcecontrol.scenarios.base import STOPPED_CLAIM, get_scenario
from forcecontrol.sweep import (
    MAX_POINTS,
    Axis,
    SweepRow,
    build_axes,
    grid_points,
    linspace_axis,
    parse_grid,
    parse_values,
    rows_to_csv,
    run_point,
    run_sweep,
    validate_points,
)

FAST = "demo-impedance-planar"


@pytest.fixture(scope="module")
def planar():
    return get_scenario(FAST)


# -- parsing and validation ----------------------------------------------------------------


def test_parse_grid_reads_path_start_stop_count():
    assert parse_grid("controller.K_Pp=200:800:4") == ("controller.K_Pp", 200, 800, 4)
    assert parse_grid("sim.duration = 1e-1:2.5:3") == ("sim.duration", 0.1, 2.5, 3)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("K=1:2", "expected a:b:n"),
        ("K1:2:3", "--grid: expected PATH=a:b:n"),
        ("=1:2:3", "--grid: expected PATH=a:b:n"),
        ("K=1:2:0", "expected a whole number n >= 1"),
        ("K=1:2:2.5", "expected a whole number n >= 1"),
        ("K=1:2:-3", "expected a whole number n >= 1"),
        ("K=3:2:4", "expected a <= b in a:b:n, got a = 3 > b = 2"),
        ("K=low:2:4", "expected a finite number for a"),
        ("K=1:.inf:4", "expected a finite number for b"),
        ("K=1:2:1", "one point (n = 1) needs a = b"),
    ],
)
def test_parse_grid_errors_name_the_option_and_what_was_given(text, fragment):
    with pytest.raises(ConfigError) as info:
        parse_grid(text)
    assert fragment in str(info.value)


def test_parse_values_parses_each_like_the_command_line():
    assert parse_values("frame=tip,hand") == ("frame", ("tip", "hand"))
    assert parse_values("seed=0, 3") == ("seed", (0, 3))
    # a list-valued field: the commas inside brackets are the list's
    assert parse_values("q0=[-0.6,1.6],[-0.5,1.5]") == ("q0", ([-0.6, 1.6], [-0.5, 1.5]))
    assert parse_values("surface.normal=[1,0,0],[0.9,0.1,0]")[1] == ([1, 0, 0], [0.9, 0.1, 0])
    with pytest.raises(ConfigError, match="comma-separated list"):
        parse_values("seed=0,,1")
    assert parse_values("flag=true,1") == ("flag", (True, 1))  # a bool and a number: two values
    for text, pair in (("seed=0,3,0", "'0' and '0'"), ("x=1, 1.0", "'1' and '1.0'"), ("frame=tip,hand,tip", "'tip' and 'tip'")):
        with pytest.raises(ConfigError, match=f"expected each value once, got {pair}"):
            parse_values(text)


def test_linspace_points_and_integer_fields():
    assert linspace_axis("x", 1.0, 2.0, 3, 0.5).values == (1.0, 1.5, 2.0)
    ints = linspace_axis("seed", 0, 6, 4, 0)
    assert ints.values == (0, 2, 4, 6) and all(type(v) is int for v in ints.values)
    with pytest.raises(ConfigError, match=r"seed: the field is a whole number, but 0:3:3 steps by 1.5"):
        linspace_axis("seed", 0, 3, 3, 0)
    # a float field keeps floats even for whole numbers
    assert all(type(v) is float for v in linspace_axis("x", 0, 2, 3, 1.0).values)


def test_build_axes_checks_paths_with_apply_overrides_wording(planar):
    with pytest.raises(UnknownNameError, match="controller.K_Px: no field 'K_Px' here; fields are"):
        build_axes(planar, ["controller.K_Px=1:2:2"])
    with pytest.raises(UnknownNameError, match="no field 'nothing'"):
        build_axes(planar, [], ["nothing=1,2"])
    with pytest.raises(ConfigError, match="seed: swept twice"):
        build_axes(planar, ["seed=0:1:2"], ["seed=3,4"])
    with pytest.raises(ConfigError, match="expected at least one --grid"):
        build_axes(planar, [], [])


def test_grid_points_is_the_cartesian_product_last_axis_fastest():
    axes = [Axis("a", (1, 2)), Axis("b", ("x", "y", "z"))]
    points = grid_points(axes)
    assert points == [{"a": 1, "b": "x"}, {"a": 1, "b": "y"}, {"a": 1, "b": "z"},
                      {"a": 2, "b": "x"}, {"a": 2, "b": "y"}, {"a": 2, "b": "z"}]


def test_grid_size_limit():
    axes = [Axis("a", tuple(range(101))), Axis("b", tuple(range(100)))]
    assert 101 * 100 > MAX_POINTS
    with pytest.raises(ConfigError, match=r"expected at most 10000 points, got 10100 \(101 x 100\)"):
        grid_points(axes)
    assert len(grid_points(axes[1:])) == 100


def test_a_bad_value_is_found_before_anything_runs(planar):
    points = grid_points([Axis("surface.stiffness", (1e4, 0.0))])
    with pytest.raises(ConfigError, match=r"point 1 \(surface.stiffness=0.0\): surface.stiffness: expected a finite positive"):
        validate_points(planar, points)


# -- running -------------------------------------------------------------------------------


def test_rows_come_back_in_point_order_and_equal_a_run_in_this_process():
    # the first point runs longest, so with two workers the second completes first
    points = [{"sim.duration": 1.6}, {"sim.duration": 0.7}, {"sim.duration": 0.8}]
    seen = []
    rows = run_sweep(FAST, points, workers=2, progress=seen.append)
    assert [r.index for r in rows] == [0, 1, 2]
    assert [r.overrides for r in rows] == points
    assert seen == pytest.approx([1 / 3, 2 / 3, 1.0])
    direct = run_point(FAST, 1, points[1])  # the same point, computed here (seeded: the same numbers)
    assert rows[1].metrics == direct.metrics
    assert rows[1].claims == direct.claims and len(direct.claims) == 3
    assert rows[0].metrics["force_final_N"] != rows[1].metrics["force_final_N"]


def test_an_erroring_point_is_reported_in_its_row_and_the_sweep_goes_on():
    # a 1e9 N/m surface at one physics step per control period blows up: the impedance law
    # asks a torque beyond the arm's hard limit and the safety layer stops the run
    points = [{"surface.stiffness": 1e4, "sim.substeps": 1}, {"surface.stiffness": 1e9, "sim.substeps": 1}]
    rows = run_sweep(FAST, points, workers=2)
    ok, bad = rows
    assert ok.error is None and ok.claims and ok.metrics
    assert bad.error.startswith("SafetyStop: at t = ") and "beyond the hard limit" in bad.error
    assert bad.claims == [(STOPPED_CLAIM, "fails")] and not bad.passed
    assert bad.as_dict()["error"] == bad.error and bad.as_dict()["overrides"] == points[1]


def test_workers_and_backend_are_validated():
    with pytest.raises(ConfigError, match="--workers: expected a whole number >= 1, got 0"):
        run_sweep(FAST, [{}], workers=0)
    with pytest.raises(ConfigError, match=r"--backend: expected one of \['local', 'dask'\], got 'mpi'"):
        run_sweep(FAST, [{}], backend="mpi")


def test_dask_backend_without_dask_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ConfigError, match=r"--backend dask: needs dask.distributed.*pip install \"dask\[distributed\]\""):
        run_sweep(FAST, [{}], backend="dask")


def test_dask_backend_orders_rows_whatever_the_completion_order(monkeypatch):
    """A stand-in for dask.distributed with its Client.submit / as_completed protocol,
    completing the futures in reverse order, running each in this process."""
    calls = {}

    class Future:
        def __init__(self, key, fn, args):
            self.key, self._fn, self._args = key, fn, args

        def result(self):
            if self._args[1] == 1:
                raise RuntimeError("worker lost")
            return self._fn(*self._args)

    class Client:
        def __init__(self, **kw):
            calls["client"] = kw

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, fn, *args, pure=True):
            calls.setdefault("pure", set()).add(pure)
            return Future(f"key-{args[1]}", fn, args)

    fake = types.ModuleType("dask.distributed")
    fake.Client = Client
    fake.as_completed = lambda futures: iter(reversed(list(futures)))
    dask = types.ModuleType("dask")
    dask.distributed = fake
    monkeypatch.setitem(sys.modules, "dask", dask)
    monkeypatch.setitem(sys.modules, "dask.distributed", fake)
    monkeypatch.setattr("forcecontrol.sweep.run_point", lambda name, k, p: SweepRow(k, dict(p), claims=[("c", "reproduced")]))
    points = [{"seed": 0}, {"seed": 1}, {"seed": 2}]
    rows = run_sweep(FAST, points, backend="dask", workers=5)
    assert [r.index for r in rows] == [0, 1, 2]
    assert [r.overrides for r in rows] == points
    assert rows[1].error == "RuntimeError: worker lost" and rows[0].passed and rows[2].passed
    assert calls["client"]["n_workers"] == 3  # capped by the number of points
    assert calls["pure"] == {False}


def test_csv_has_one_row_per_point_with_overrides_claims_error_and_metrics():
    rows = [SweepRow(0, {"K": 1.0}, {"m": 2.5, "inf": float("inf")}, [("a", "reproduced"), ("b", "fails"), ("c", "deviates")]),
            SweepRow(1, {"K": 2.0}, error="SimulationDiverged: at t = 1 s")]
    buf = io.StringIO()
    rows_to_csv(rows, buf)
    table = list(csv.DictReader(io.StringIO(buf.getvalue())))
    assert [r["index"] for r in table] == ["0", "1"]
    assert table[0]["K"] == "1.0" and table[0]["claims_held"] == "1" and table[0]["claims_total"] == "3"
    assert table[0]["passed"] == "False" and table[0]["error"] == "" and float(table[0]["m"]) == 2.5
    assert np.isinf(float(table[0]["inf"]))
    assert table[1]["error"] == "SimulationDiverged: at t = 1 s" and table[1]["m"] == ""


# -- nothing lost: rows as they complete, a dying worker, an interrupt ------------------------


def _quick_row(scenario_name, index, overrides):
    """A stand-in for run_point (no simulation); the point ``{"x": "die"}`` kills its worker
    process outright, as a segfault or the OOM killer would."""
    import os

    if overrides.get("x") == "die":
        os._exit(3)
    return SweepRow(index, dict(overrides), {"m": float(index)}, [("c", "reproduced")])


def test_a_worker_that_dies_fails_its_own_point_only_and_the_others_complete():
    points = [{"x": "a"}, {"x": "die"}, {"x": "b"}, {"x": "c"}, {"x": "d"}]
    seen = []
    rows = run_sweep(FAST, points, workers=2, runner=_quick_row, on_row=seen.append)
    assert [r.index for r in rows] == [0, 1, 2, 3, 4]
    assert rows[1].error.startswith("BrokenProcessPool: the worker process running this point died")
    assert not rows[1].passed and rows[1].overrides == {"x": "die"}
    for k in (0, 2, 3, 4):
        assert rows[k].error is None and rows[k].metrics == {"m": float(k)} and rows[k].passed
    assert sorted(r.index for r in seen) == [0, 1, 2, 3, 4]  # each row passed on once


def _dying_share(scenario_name, share):
    """A stand-in for run_batched_points: the share holding point 0 kills its worker."""
    import os

    if any(k == 0 for k, _ in share):
        os._exit(3)
    return [SweepRow(k, dict(p), {"m": float(k)}, [("c", "reproduced")]) for k, p in share], []


def test_a_batched_worker_that_dies_fails_its_share_and_the_sweep_goes_on(monkeypatch):
    """On the batched path a dead worker (killed, out of memory) fails its share's points,
    each row saying why; the sweep returns every row, none is lost to a traceback."""
    import forcecontrol.sweep as sweep_module

    monkeypatch.setattr(sweep_module, "run_batched_points", _dying_share)
    points = [{"controller.K_Pp": 500.0 + 100.0 * k} for k in range(4)]
    rows = run_sweep(FAST, points, workers=2)
    assert [r.index for r in rows] == [0, 1, 2, 3]
    for k in (0, 2):  # the dead worker's share (points are dealt out in turn)
        assert rows[k].error.startswith("BrokenProcessPool: the worker process running this point's share died")
    for r in rows:
        assert r.error is None or r.error.startswith("BrokenProcessPool")


def test_rows_are_written_as_they_complete_and_an_interrupt_keeps_them_marked_incomplete(tmp_path):
    from forcecontrol.sweep import SweepWriter

    writer = SweepWriter(tmp_path, {"scenario": FAST, "points": 6}, min_interval_s=0.0)
    assert strict_json((tmp_path / "sweep.json").read_text())["status"] == "running"
    seen = []

    def on_row(row):
        writer.add(row)
        seen.append(row.index)
        # written at once: the partial CSV holds every row finished so far
        with open(tmp_path / "sweep.partial.csv", newline="") as fh:
            assert sorted(int(r["index"]) for r in csv.DictReader(fh)) == sorted(seen)
        if len(seen) == 2:
            raise KeyboardInterrupt  # Ctrl-C in the main process, two points in

    with pytest.raises(KeyboardInterrupt):
        run_sweep(FAST, [{"x": str(k)} for k in range(6)], workers=1, runner=_quick_row, on_row=on_row)
    kept = writer.close(complete=False)
    assert not (tmp_path / "sweep.csv").exists()  # never a file that looks complete
    with open(tmp_path / "sweep.partial.csv", newline="") as fh:
        assert [int(r["index"]) for r in csv.DictReader(fh)] == sorted(seen)
    saved = strict_json((tmp_path / "sweep.json").read_text())
    assert saved == strict_json(__import__("json").dumps(kept))
    assert saved["complete"] is False and saved["status"] == "interrupted" and saved["finished"] == 2
    assert [r["index"] for r in saved["rows"]] == sorted(seen)
    assert saved["artifacts"]["partial_csv"].endswith("sweep.partial.csv")


def test_a_finished_sweep_has_its_csv_and_no_partial_file(tmp_path):
    from forcecontrol.sweep import SweepWriter

    writer = SweepWriter(tmp_path, {"scenario": FAST, "points": 3})
    for row in run_sweep(FAST, [{"x": "a"}, {"x": "b"}, {"x": "c"}], workers=2, runner=_quick_row, on_row=writer.add):
        assert row.error is None
    saved = writer.close(complete=True)
    assert saved["complete"] is True and saved["finished"] == 3
    assert not (tmp_path / "sweep.partial.csv").exists()
    with open(tmp_path / "sweep.csv", newline="") as fh:
        assert [r["index"] for r in csv.DictReader(fh)] == ["0", "1", "2"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.csv", "sweep.json"]  # no temporary left


def strict_json(text):
    import json

    def no_constant(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=no_constant)


def test_the_writer_spaces_its_writes_by_ten_times_their_cost_so_a_large_sweep_stays_linear(tmp_path, monkeypatch):
    """Each write rewrites every row; with a write that takes 0.2 s the next one waits 2 s,
    not the 0.5 s floor, so that rows arriving faster than the files can be rewritten do not
    make every row a rewrite (a 10,000-point sweep's files took longer than its runs)."""
    import forcecontrol.sweep as sweep_module
    from forcecontrol.sweep import SweepWriter

    clock = {"t": 0.0}
    monkeypatch.setattr("time.monotonic", lambda: clock["t"])
    writes = []
    real_write = sweep_module.SweepWriter._write

    def slow_write(self, status):
        writes.append(clock["t"])
        clock["t"] += 0.2  # each write costs 0.2 s
        return real_write(self, status)

    monkeypatch.setattr(sweep_module.SweepWriter, "_write", slow_write)
    writer = SweepWriter(tmp_path, {"scenario": FAST, "points": 100})
    for k in range(100):  # a row every 0.05 s
        clock["t"] += 0.05
        writer.add(SweepRow(k, {"x": k}, {"m": float(k)}, [("c", "reproduced")]))
    gaps = np.diff(writes[1:])
    assert gaps.size and np.all(gaps >= 2.0)  # ten times the write's 0.2 s
    writer.close(complete=True)
    with open(tmp_path / "sweep.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 100  # every row at the close

"""The sweep's batched path: its rows equal the scalar path's, the path it took is reported
with the reason when it is the scalar one, and a point that leaves the batched model is run
on the scalar path and named."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import forcecontrol.sim.batched as batched
from forcecontrol.sweep import load_scenario, run_sweep, sweep_path

NAME = "demo-impedance-planar"
SHORT = {"sim.duration": 0.6, "approach_time_s": 0.2}
POINTS = [{**SHORT, "controller.K_Pp": kp, "seed": seed} for kp, seed in ((600.0, 0), (1400.0, 4), (1400.0, 5))]


def _same_rows(a, b):
    assert [(r.index, r.overrides, r.claims, r.error) for r in a] == [(r.index, r.overrides, r.claims, r.error) for r in b]
    for x, y in zip(a, b):
        assert x.metrics.keys() == y.metrics.keys()
        for key, value in y.metrics.items():
            if isinstance(value, float):
                assert x.metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
            else:
                assert x.metrics[key] == value, key


def test_the_batched_rows_are_the_scalar_rows(monkeypatch):
    report: dict = {}
    rows = run_sweep(NAME, POINTS, workers=1, report=report)
    assert report == {"path": "batched", "scalar_points": []}
    scalar_report: dict = {}
    # each point alone on the reference loop (not Scenario.simulate's compiled one), in this process
    monkeypatch.setattr(batched, "compiled_run", lambda scenario, setup: None)
    scalar = run_sweep(NAME, POINTS, workers=1, batched=False, report=scalar_report)
    assert scalar_report == {"path": "scalar (batched=False)"}
    _same_rows(rows, scalar)
    assert all(r.claims for r in rows)


def test_the_path_says_why_it_is_scalar():
    assert sweep_path(NAME, POINTS) == (True, "batched")
    assert sweep_path(NAME, POINTS, backend="dask") == (False, "scalar (--backend dask runs each point alone)")
    ok, why = sweep_path(NAME, [{"sim.duration": 0.6}, {"sim.duration": 0.7}])
    assert not ok and why.startswith("scalar (sim.duration varies between points and is structure")
    ok, why = sweep_path("demo-impedance-panda", [{"seed": 0}, {"seed": 1}])
    assert (ok, why) == (False, "scalar (demo-impedance-panda has no batched simulator)")
    ok, why = sweep_path(NAME, [{"sim.integrator": "rk4", "seed": 0}, {"sim.integrator": "rk4", "seed": 1}])
    assert not ok and "semi-implicit Euler" in why
    # a task file is named by its own name (its class's is a property)
    ok, why = sweep_path("examples/panda_press.yaml", [{"seed": 0}, {"seed": 1}])
    assert (ok, why) == (False, "scalar (panda_press has no batched simulator)")
    task = load_scenario("examples/panda_press.yaml", {})
    assert batched.plan_batches([task]).reason == "panda_press has no batched simulator"


def test_a_point_that_leaves_the_batch_runs_on_the_scalar_path(monkeypatch):
    real = batched.simulate_batched

    def escaping(variants, progress=None, **kwargs):  # the batched model "loses" the batch's second variant
        out = real(variants, progress, **kwargs)
        if len(variants) > 1:  # not a point's own run (Scenario.simulate's compiled loop)
            out.results[1] = None
            out.escaped[1] = (0.25, "a test escape")
        return out

    monkeypatch.setattr(batched, "simulate_batched", escaping)
    report: dict = {}
    rows = run_sweep(NAME, POINTS[:2], workers=1, report=report)
    assert report["path"] == "batched"
    assert report["scalar_points"] == [{"index": 1, "reason": "left the batched model at t = 0.25 s: a test escape"}]
    assert [r.index for r in rows] == [0, 1] and all(r.error is None and len(r.claims) == 3 for r in rows)


def test_the_cli_prints_and_records_the_path(tmp_path):
    args = [sys.executable, "-m", "forcecontrol", "sweep", NAME, "--values", "sim.duration=0.6",
            "--values", "approach_time_s=0.2", "--values", "seed=0,1", "--workers", "1"]
    out = subprocess.run([*args, "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert out.returncode in (0, 1), out.stderr  # 1: a claim fails on so short a run, as the table shows
    assert "path: batched" in out.stdout
    summary = json.loads((tmp_path / f"sweep-{NAME}" / "sweep.json").read_text())
    assert summary["path"] == "batched" and summary["scalar_points"] == [] and summary["finished"] == 2
    assert all(row["error"] is None and row["claims_total"] == 3 for row in summary["rows"])

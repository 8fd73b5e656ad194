"""The command line: as a subprocess, and in process with click's CliRunner (compare, sweep, bode)."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import control
import pytest
from click.testing import CliRunner

from forcecontrol.analysis.linear_models import loop_margins
from forcecontrol.cli import _fmt, main
from forcecontrol.scenarios.base import get_scenario


def fc(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "forcecontrol", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def strict_json(text: str):
    """Parse JSON refusing NaN and Infinity, which strict parsers reject."""

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _long_floats(text: str) -> list[str]:
    """The floats of ``text`` written with more than 6 significant digits."""
    numbers = re.findall(r"(?<![\w.])-?\d+\.\d+(?:e-?\d+)?(?![\w.])", text)
    return [n for n in numbers if len(re.split("e", n.lstrip("-"))[0].replace(".", "").lstrip("0")) > 6]


def test_help():
    r = fc("--help")
    assert r.returncode == 0
    for cmd in ("list", "run", "reproduce"):
        assert cmd in r.stdout


def test_list_json():
    r = fc("list", "--json")
    assert r.returncode == 0
    out = strict_json(r.stdout)
    names = [s["name"] for s in out["scenarios"]]
    assert "demo-impedance-panda" in names
    from forcecontrol.control import CATALOGUE

    assert {c["name"] for c in out["controllers"]} == set(CATALOGUE)
    assert all(c["summary"] for c in out["controllers"])


def test_run_json_and_artifacts_never_overwritten(tmp_path):
    args = ("run", "demo-impedance-planar", "--set", "sim.duration=2.0", "--out", str(tmp_path), "--json")
    r = fc(*args)
    assert r.returncode == 0, r.stderr
    out = strict_json(r.stdout)
    assert out["scenario"] == "demo-impedance-planar"
    assert set(out) >= {"scenario", "metrics", "claims", "artifacts"}
    assert all(set(c) >= {"name", "status", "holds", "value", "expected", "source", "reason", "overridden"}
               for c in out["claims"])
    assert all(c["holds"] and c["status"] == "reproduced" for c in out["claims"])
    assert out["overrides"] == {"sim.duration": 2.0} and all(c["overridden"] for c in out["claims"])
    for key in ("npz", "csv", "figure", "summary", "report"):
        assert Path(out["artifacts"][key]).is_file(), key
    first = Path(out["artifacts"]["summary"]).read_text()
    r2 = fc(*args)
    out2 = strict_json(r2.stdout)
    assert Path(out2["artifacts"]["summary"]).parent != Path(out["artifacts"]["summary"]).parent
    assert Path(out["artifacts"]["summary"]).read_text() == first


def test_run_exits_1_when_a_claim_fails_and_prints_its_overrides():
    r = fc("run", "demo-impedance-planar", "--set", "sim.duration=0.6")
    assert r.returncode == 1
    assert "FAIL" in r.stdout
    default = get_scenario("demo-impedance-planar").sim.duration
    assert f"  overrides: sim.duration = 0.6 (default {default:g})" in r.stdout.splitlines()
    assert f"overridden: sim.duration {default:g} → 0.6)" in r.stdout.splitlines()[1]  # in the description
    assert not _long_floats(r.stdout)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("run", "nope"), "'nope' is not a scenario"),
        (("run", "demo-impedance-planar", "--set", "controller.K_Px=1"), "controller.K_Px: no field 'K_Px'"),
        (("run", "demo-impedance-planar", "--set", "controller.K_Pp=[1, 2]"), "K_Pp: expected a scalar, a diagonal of 3"),
        (("run", "demo-impedance-planar", "--set", "controller.K_Pp=-5"), "K_Pp: expected a (3, 3) positive definite"),
        (("run", "demo-impedance-planar", "--set", "frame=hand"), "frame: 'hand' is not a frame"),
        (("run", "demo-impedance-planar", "--set", "sim.duration=soon"), "sim.duration: expected a number"),
        (("run", "demo-impedance-planar", "--config", "missing.yaml"), "--config: expected a YAML file"),
        (("run", "demo-impedance-planar", "--set", "surface.stiffness=0"), "surface.stiffness: expected a finite positive"),
        (("run", "demo-impedance-planar", "--set", "surface.normal=[1, 0]"), "surface.normal: expected a vector of 3"),
        (("run", "demo-impedance-planar", "--set", "seed=-1"), "seed: expected a whole number >= 0"),
        (("run", "demo-impedance-planar", "--set", "controller.null_stiffness=.nan"), "controller.null_stiffness: expected a finite"),
        (("run", "demo-impedance-planar", "--set", "sim.duration=0.3"), "sim.duration: expected more than the 0.5 s settle window"),
        (("run", "demo-impedance-planar", "--set", "settle_window_s=0.1"), "settle_window_s: no field 'settle_window_s'"),
        (("run", "demo-impedance-planar", "--set", "sim.integrator=euler"), "sim.integrator: expected one of"),
    ],
)
def test_user_mistakes_get_one_line_and_exit_2(args, fragment):
    r = fc(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert fragment in lines[0]
    assert "Traceback" not in r.stderr


def test_malformed_urdf_is_a_user_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    code = (
        "import sys\n"
        "from forcecontrol.robots import PinocchioRobot\n"
        "from forcecontrol.errors import ModelError\n"
        "try:\n"
        f"    PinocchioRobot({str(bad)!r})\n"
        "except ModelError as e:\n"
        "    print(e); sys.exit(2)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stdout.startswith("urdf: could not parse the robot description")
    assert r.stderr == "", "the parser's own diagnostics are folded into the one message"


def test_reproduce_runs_the_names_given_in_order_and_refuses_unknown_ones(tmp_path):
    names = ["demo-impedance-planar", "chiaverini-equilibrium"]
    r = fc("reproduce", *names, "--jobs", "2", "--out", str(tmp_path), "--json")
    assert r.returncode == 0, r.stderr
    out = strict_json(r.stdout)
    assert [s["scenario"] for s in out["scenarios"]] == names
    assert out["counts"]["fails"] == 0 and sum(out["counts"].values()) == sum(len(s["claims"]) for s in out["scenarios"])
    assert [line.split("] ")[0] for line in r.stderr.splitlines() if line.startswith("[")] == ["[1/2", "[2/2"]
    text = Path(out["report"]).read_text()
    assert all(f"id='{name}'" in text for name in names)
    bad = fc("reproduce", "nope", "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "'nope' is not a scenario" in bad.stderr
    assert not (tmp_path / "x").exists()


def test_a_malformed_urdf_given_to_a_scenario_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    r = fc("run", "demo-impedance-panda", "--set", f"urdf={bad}")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "urdf: could not parse the robot description" in r.stderr


def test_unsettled_run_prints_strict_json_and_numbers_in_exponent_form(tmp_path):
    # in contact from 0.69 s (the approach reaches the wall), not settled by 0.8 s
    r = fc("run", "demo-impedance-planar", "--set", "sim.duration=0.8",
           "--set", "surface.stiffness=1e4", "--json")
    assert r.returncode == 1
    out = strict_json(r.stdout)
    assert out["parameters"]["surface"]["stiffness"] == 1e4
    assert out["metrics"]["force_settling_time_s"] is None  # never settled: inf, written as null


def test_an_output_folder_that_cannot_be_made_is_one_line_exit_2(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = fc("run", "demo-impedance-planar", "--out", str(blocker / "sub"))
    assert r.returncode == 2  # refused before the run, naming the path given and the file in its way
    assert len(r.stderr.strip().splitlines()) == 1 and f"--out: expected a directory, got '{blocker / 'sub'}'" in r.stderr
    assert blocker.read_text() == "x"


# -- compare, sweep, bode (in process, with click's CliRunner) ------------------------------


PLANAR = "demo-impedance-planar"


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def one_line_exit_2(result, fragment: str) -> None:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in result.stderr


def test_help_lists_the_new_commands():
    r = invoke("--help")
    for cmd in ("compare", "sweep", "bode"):
        assert cmd in r.stdout
    assert "NAME@LABEL" in invoke("compare", "--help").stdout


def test_compare_the_same_scenario_twice_with_labels_json_and_report(tmp_path):
    args = ("compare", f"{PLANAR}@soft", f"{PLANAR}@stiff", "--set", "stiff:surface.stiffness=1e5",
            "--set", "sim.duration=1.5", "--out", str(tmp_path), "--json")
    r = invoke(*args)
    assert r.exit_code == 0, r.stderr
    out = strict_json(r.stdout)
    soft, stiff = out["scenarios"]
    assert (soft["label"], stiff["label"]) == ("soft", "stiff")
    assert soft["scenario"] == stiff["scenario"] == PLANAR
    assert soft["parameters"]["sim"]["duration"] == stiff["parameters"]["sim"]["duration"] == 1.5  # unlabelled: both
    assert stiff["parameters"]["surface"]["stiffness"] == 1e5
    assert soft["parameters"]["surface"]["stiffness"] != 1e5
    assert soft["metrics"]["force_final_N"] != stiff["metrics"]["force_final_N"]
    # the description states the stiff wall, from its fields or as an override of its defaults
    assert "100 kN/m" in stiff["description"] or "surface.stiffness 1e4 → 1e5" in stiff["description"]
    assert "100 kN/m" not in soft["description"] and "surface.stiffness" not in soft["description"]
    report = Path(out["report"])
    assert report.is_file() and report.parent.name == "compare"
    text = report.read_text()
    ids = re.findall(r"\bid='([^']*)'", text)
    assert len(ids) == len(set(ids)) and {"soft", "stiff"} <= set(ids)
    assert re.findall(r"href='#([^']*)'", text) == ["soft", "stiff"]
    assert re.findall(r"<h2[^>]*>([^<]*)</h2>", text) == [f"soft — {PLANAR}", f"stiff — {PLANAR}"]
    assert "<tr class='overridden'><td><code>surface.stiffness</code></td><td>1e5</td><td>1e4</td></tr>" in text
    assert Path(soft["artifacts"]["summary"]).parent.name == "soft"
    first = report.read_text()
    r2 = invoke(*args)
    out2 = strict_json(r2.stdout)
    assert Path(out2["report"]).parent != report.parent  # a new folder, the old report untouched
    assert report.read_text() == first


def test_compare_takes_task_files_with_labelled_overrides(tmp_path):
    """A task file compared with itself under a labelled override, as a scenario would be."""
    task = Path(__file__).resolve().parents[1] / "examples" / "own_urdf.yaml"
    r = invoke("compare", f"{task}@base", f"{task}@stiff", "--set", "stiff:contact.stiffness=4e4",
               "--set", "sim.duration=0.8", "--json")
    assert r.exit_code in (0, 1), r.stderr
    base, stiff = strict_json(r.stdout)["scenarios"]
    assert base["scenario"] == stiff["scenario"] == "own_urdf"
    assert stiff["parameters"]["contact"]["stiffness"] == 4e4 != base["parameters"]["contact"]["stiffness"]
    assert base["metrics"]["peak_force_N"] != stiff["metrics"]["peak_force_N"]


def test_compare_prints_one_table_and_exits_1_when_a_claim_fails():
    r = invoke("compare", PLANAR, f"{PLANAR}@short", "--set", "sim.duration=1.5",
               "--set", "short:sim.duration=0.6")
    assert r.exit_code == 1
    lines = r.stdout.splitlines()
    assert lines[0].split() == [PLANAR, "short"]
    assert lines[2].split() == ["=", "sim.duration", "1.5", "0.6"]
    default = get_scenario(PLANAR).sim.duration
    assert any(line.startswith("  short: ") and f"overridden: sim.duration {default:g} → 0.6" in line for line in lines)
    assert not _long_floats(r.stdout)
    held = next(line for line in lines if line.startswith("claims reproduced/deviate/fail")).split()[-2:]
    assert held[0] == "3/0/0" and held[1].split("/")[2] != "0"
    assert any(line.startswith("force_final_N") for line in lines)
    assert any(line.startswith("  [FAIL] short:") for line in lines)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("compare", PLANAR, PLANAR), f"compare: '{PLANAR}' is named twice; give each a label"),
        (("compare", f"{PLANAR}@a", "--set", "b:seed=1"), "--set b:seed=1: 'b' is not a label of this comparison"),
        (("compare", f"{PLANAR}@a b"), "compare: expected NAME or NAME@LABEL"),
        (("compare", "nope@a"), "'nope' is not a scenario"),
        (("compare", f"{PLANAR}@a", "--set", "a:controller.K_Px=1"), "compare a: controller.K_Px: no field 'K_Px'"),
        # labels are folder names under DIR/compare: no '.', '..' or file names
        (("compare", f"{PLANAR}@.", f"{PLANAR}@b"), "compare: expected NAME or NAME@LABEL"),
        (("compare", f"{PLANAR}@..", f"{PLANAR}@b"), "compare: expected NAME or NAME@LABEL"),
        (("compare", f"{PLANAR}@report.html", f"{PLANAR}@b"), "compare: expected NAME or NAME@LABEL"),
    ],
)
def test_compare_mistakes_are_one_line_exit_2(args, fragment):
    one_line_exit_2(invoke(*args), fragment)


def test_sweep_json_rows_in_point_order_and_files_never_overwritten(tmp_path):
    args = ("sweep", PLANAR, "--grid", "sim.duration=1.5:1.7:2", "--values", "seed=0,1", "--workers", "2",
            "--out", str(tmp_path), "--json")
    r = invoke(*args)
    assert r.exit_code == 0, r.stderr
    out = strict_json(r.stdout)
    assert out["points"] == 4
    assert [row["overrides"] for row in out["rows"]] == [
        {"sim.duration": 1.5, "seed": 0}, {"sim.duration": 1.5, "seed": 1},
        {"sim.duration": 1.7, "seed": 0}, {"sim.duration": 1.7, "seed": 1}]
    assert [row["index"] for row in out["rows"]] == [0, 1, 2, 3]
    assert all(row["passed"] and row["error"] is None and row["claims_total"] == 3 for row in out["rows"])
    saved = strict_json(Path(out["artifacts"]["json"]).read_text())
    assert saved["rows"] == out["rows"]
    with open(out["artifacts"]["csv"], newline="") as fh:
        assert [row["index"] for row in csv.DictReader(fh)] == ["0", "1", "2", "3"]
    first = Path(out["artifacts"]["csv"]).read_text()
    out2 = strict_json(invoke(*args).stdout)
    assert Path(out2["artifacts"]["csv"]).parent != Path(out["artifacts"]["csv"]).parent
    assert Path(out["artifacts"]["csv"]).read_text() == first


def test_sweep_reports_an_erroring_point_in_its_row_and_exits_1():
    # a 1e9 N/m surface at one physics step per control period: the contact blows up and the
    # safety layer stops the run (the arm's 500 N m limit bounds a mere gain error)
    r = invoke("sweep", PLANAR, "--values", "surface.stiffness=1e4,1e9", "--values", "sim.substeps=1",
               "--values", "sim.duration=1.5")
    assert r.exit_code == 1
    rows = [line.split() for line in r.stdout.splitlines()]
    assert rows[0][:5] == ["#", "surface.stiffness", "sim.substeps", "sim.duration", "claims"]
    assert rows[1][0] == "0" and rows[1][4] == "3/3"
    assert rows[2][0] == "1" and rows[2][4] == "error"
    assert "  [ERROR] point 1: SafetyStop: at t = " in r.stdout
    assert f"{PLANAR}: 1/2 points with every claim holding" in r.stdout


def test_sweep_exits_1_when_a_claim_fails():
    r = invoke("sweep", PLANAR, "--values", "sim.duration=0.6", "--json")
    assert r.exit_code == 1
    (row,) = strict_json(r.stdout)["rows"]
    assert row["error"] is None and row["claims_held"] < row["claims_total"]


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("sweep", PLANAR), "sweep: expected at least one --grid PATH=a:b:n or --values"),
        (("sweep", PLANAR, "--grid", "seed=0:4:0"), "--grid seed: expected a whole number n >= 1"),
        (("sweep", PLANAR, "--grid", "sim.duration=2:1:3"), "expected a <= b in a:b:n, got a = 2 > b = 1"),
        (("sweep", PLANAR, "--grid", "controller.K_Px=1:2:2"), "controller.K_Px: no field 'K_Px'"),
        (("sweep", PLANAR, "--grid", "seed=0:3:3"), "--grid seed: the field is a whole number"),
        (("sweep", PLANAR, "--grid", "seed=0:19999:20000"), "--grid seed: expected at most 10000 points in a:b:n, got n = 20000"),
        # the product is checked too, and a huge n before anything is allocated
        (("sweep", PLANAR, "--grid", "seed=0:199:200", "--values", "sim.duration=" + ",".join(str(1 + i) for i in range(60))),
         "sweep: expected at most 10000 points, got 12000"),
        (("sweep", PLANAR, "--grid", "sim.duration=1:2:1000000000"), "expected at most 10000 points in a:b:n"),
        (("sweep", PLANAR, "--grid", "seed=0:1e9:10000"), "--grid seed: the field is a whole number, but 0:1000000000.0:10000 steps by 100010"),
        # a mistake found when the set-up is built (an unknown frame) is a user error too
        (("sweep", PLANAR, "--values", "frame=bogus"), "point 0 (frame='bogus'): frame: 'bogus' is not a frame"),
        (("sweep", PLANAR, "--values", "surface.stiffness=1e4,0"), "point 1 (surface.stiffness=0): surface.stiffness"),
        (("sweep", "nope", "--values", "seed=1"), "'nope' is not a scenario"),
    ],
)
def test_sweep_mistakes_are_one_line_exit_2(args, fragment):
    one_line_exit_2(invoke(*args), fragment)


def test_sweep_on_dask_without_dask_is_one_line_exit_2(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    one_line_exit_2(invoke("sweep", PLANAR, "--values", "seed=0", "--backend", "dask"),
                    'install it with `pip install "dask[distributed]"`')


def test_sweep_json_is_strict_on_a_real_stdout():
    # in contact from 0.69 s, not settled by 0.8 s: the settling time is inf
    r = fc("sweep", PLANAR, "--values", "sim.duration=0.8", "--json")
    assert r.returncode == 1
    (row,) = strict_json(r.stdout)["rows"]
    assert row["metrics"]["force_settling_time_s"] is None  # inf: null in strict JSON


def test_bode_prints_margins_and_writes_figure_and_json(tmp_path):
    r = invoke("bode", "chiaverini-event-i", "--out", str(tmp_path), "--json")
    assert r.exit_code == 0, r.stderr
    out = strict_json(r.stdout)
    names = [m["name"] for m in out["models"]]
    assert names == ["parallel force loop along the wall normal (eq. 15)",
                     "hybrid force loop along the wall normal, after the switch"]
    for m in out["models"]:
        assert m["gain_margin"] is None and m["phase_crossover_rad_per_s"] is None  # no phase crossover: inf, nan
        assert m["stable"] and m["phase_margin_deg"] > 0 and m["discrete_period_s"] is None
    assert Path(out["artifacts"]["figure"]).stat().st_size > 0
    assert strict_json(Path(out["artifacts"]["margins"]).read_text())["models"] == out["models"]
    text = invoke("bode", "park-khatib-static").stdout
    models = get_scenario("park-khatib-static").linear_models()
    for label, L in models.items():
        m = loop_margins(L)
        assert f"{label} (discrete, dt = 0.002 s):\n  gain margin  {_fmt(m.gain_margin_db)} dB (x{_fmt(m.gain_margin)})" in text
    assert text.count("closed loop  stable") == len(models)


def test_bode_of_a_scenario_without_linear_model_is_exit_2():
    rotational = "siciliano-euler-vs-quaternion"  # its loops are rotational: no force loop along a normal
    one_line_exit_2(invoke("bode", rotational), f"{rotational} has no linear model")
    one_line_exit_2(invoke("bode", "ohkami-bode", "--set", "K_f=-1"), "K_f: expected")
    r = invoke("bode", rotational, "--json")  # still JSON on stdout, with no loops and why
    one_line_exit_2(r, f"{rotational} has no linear model")
    assert strict_json(r.stdout) == {"scenario": rotational, "models": [], "artifacts": {},
                                     "error": f"{rotational} has no linear model"}


def test_bode_of_a_task_file_gives_its_force_loop(tmp_path):
    r = invoke("bode", str(Path(__file__).resolve().parents[1] / "examples" / "panda_press.yaml"), "--json")
    assert r.exit_code == 0, r.output
    data = strict_json(r.stdout)
    assert data["scenario"] == "panda_press" and len(data["models"]) == 1 and data["models"][0]["stable"]


def test_bode_tells_an_open_loop_unstable_loop_from_a_conditionally_stable_one(monkeypatch):
    """2/(s − 1): stable for gains above 1/2 because feedback stabilises the open loop's
    pole; 2(s + 1)²/s³: stable above 1/4 with every open-loop pole at s = 0 (Routh)."""
    s = control.tf("s")
    loops = {"unstable plant": 2 / (s - 1), "triple integrator": 2 * (s + 1) ** 2 / s ** 3}
    monkeypatch.setattr(type(get_scenario("chiaverini-event-i")), "linear_models", lambda self: loops)
    text = invoke("bode", "chiaverini-event-i").stdout
    first, second = text.split("triple integrator")
    assert "1 unstable pole(s)" in first and "lower gain   x0.5: unstable below this gain (the open loop is unstable" in first
    assert "conditionally stable" not in first
    assert "unstable pole" not in second and "lower gain   x0.25: unstable below this gain (conditionally stable)" in second


def test_bode_overrides_reach_the_model():
    out = strict_json(invoke("bode", "ohkami-experiment", "--set", "contact=compliant", "--set", "control=nonlinear",
                             "--json").stdout)
    (m,) = out["models"]
    assert m["name"] == "nonlinear force loop at the force error, compliant contact"
    assert m["stable"] is False  # the docstring's right-half-plane pole of eq. 9 on the compliant contact
    assert m["open_loop_unstable_poles"] == 2 and m["gain_margin"] is None and m["phase_margin_deg"] is None
    text = invoke("bode", "ohkami-experiment", "--set", "contact=compliant", "--set", "control=nonlinear").stdout
    assert "closed loop  UNSTABLE" in text and "no margins" in text and "gain margin" not in text


def test_bode_follows_the_loop_the_scenario_runs_and_prints_both_gain_bounds():
    text = invoke("bode", "park-khatib-static", "--set", "loop=state-feedback").stdout
    assert "plain state feedback force loop with its Kalman estimator" in text and "AOB" not in text
    text = invoke("bode", "park-khatib-static").stdout
    assert "lower gain   x" in text and "(conditionally stable)" in text


def test_bad_paths_sizes_and_configs_are_one_line_exit_2(tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"surface:\n  stiffness: 1e5 \xe9\n")
    cases = [
        (("run", PLANAR, "--config", str(folder)), "--config: expected a YAML file"),
        (("run", PLANAR, "--config", str(latin)), "--config: expected a UTF-8 text file"),
        (("run", PLANAR, "--out", str(a_file)), "--out: expected a directory"),
        (("run", PLANAR, "--set", "sim.duration=1e30"), "sim.duration: duration × control_rate_hz: expected at most"),
        (("run", PLANAR, "--set", "sim.control_rate_hz=1e300"), "sim.control_rate_hz: duration × control_rate_hz"),
        (("run", PLANAR, "--set", "sim.substeps=1000000000"), "sim.substeps: expected 'auto' or a whole number from 1"),
        (("run", "demo-impedance-panda", "--set", "q0=hello"), "q0: expected a vector of 7 numbers, got 'hello'"),
        (("compare", PLANAR, "--out", str(a_file)), "--out: expected a directory"),
        (("sweep", PLANAR, "--values", "seed=0,1", "--out", str(a_file)), "--out: expected a directory"),
        (("reproduce", PLANAR, "--out", str(a_file / "sub")), f"--out: expected a directory, got '{a_file / 'sub'}' "
                                                               f"(within '{a_file}', a file)"),
        (("run", PLANAR, "--out", str(a_file / "sub" / "deeper")), f"(within '{a_file}', a file)"),
    ]
    for args, fragment in cases:
        one_line_exit_2(invoke(*args), fragment)
    assert a_file.read_text() == "x"  # never written through


def test_yaml_numbers_are_read_as_set_reads_them_and_the_last_assignment_wins(tmp_path):
    from forcecontrol.cli import _build_scenario

    cfg = tmp_path / "o.yaml"
    cfg.write_text("surface:\n  stiffness: 1e5\n")
    assert _build_scenario(PLANAR, (), str(cfg)).surface.stiffness == 1e5
    sc = _build_scenario(PLANAR, ("controller.K_Pp=900", "controller={K_Pp: 800}", "controller.K_Pp=500"), None)
    assert float(sc.controller.K_Pp) == 500.0
    sc = _build_scenario(PLANAR, ("controller.K_Pp=500", "controller={K_Pp: 800}"), str(cfg))
    assert float(sc.controller.K_Pp) == 800.0 and sc.surface.stiffness == 1e5


def test_sweep_runs_a_task_file_each_point_with_its_gains():
    task = str(Path(__file__).resolve().parents[1] / "examples" / "panda_press.yaml")
    r = invoke("sweep", task, "--values", "controller.gains.K_Dp=150,300", "--values", "sim.duration=1.0",
               "--workers", "1", "--json")
    out = json.loads(r.output)
    assert [row["overrides"]["controller.gains.K_Dp"] for row in out["rows"]] == [150, 300]
    assert all(row["error"] is None and row["claims"] for row in out["rows"])
    # both reach the table; a different damping gain is a different run
    assert all(row["metrics"]["first_contact_s"] is not None for row in out["rows"])
    assert out["rows"][0]["metrics"]["peak_force_N"] != out["rows"][1]["metrics"]["peak_force_N"]


def test_list_marks_the_scenarios_with_a_linear_model_and_only_those():
    out = json.loads(invoke("list", "--json").output)
    for s in out["scenarios"]:
        assert s["linear_model"] == bool(get_scenario(s["name"]).linear_models()), s["name"]


def test_bode_prints_a_discrete_pole_just_outside_the_unit_circle_with_the_digits_that_show_it(tmp_path):
    """A 50 ms sensor delay on the Panda press: its largest closed-loop pole is at |z| ≈ 1.0004;
    four digits would print 1."""
    examples = Path(__file__).resolve().parents[1] / "examples"
    text = invoke("bode", str(examples / "panda_press.yaml"), "--set", "sensor.delay_s=0.05").stdout
    line = next(s for s in text.splitlines() if "UNSTABLE" in s)
    z = float(line.split("|z| max = ")[1].split(")")[0])
    assert 1.0 < z < 1.001, line

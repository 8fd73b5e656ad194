"""The HTML report and the text it shares with the terminal: numbers to a few significant
digits, each run's parameters with the overridden paths beside their defaults, sections of
one scenario under two labels kept apart, and descriptions no override contradicts."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

import pytest

from forcecontrol._format import MISSING, flatten, lookup, metric_text, metric_unit, number_text, si_text, value_text
from forcecontrol.claims import Claim
from forcecontrol.report import write_report
from forcecontrol.scenarios.base import Run, Scenario, get_scenario, scenario_classes
from forcecontrol.scenarios.overrides import apply_overrides

PLANAR = "demo-impedance-planar"


# -- numbers and values as text -------------------------------------------------------------


@pytest.mark.parametrize("x, text", [
    (0.2909324891202335, "0.2909"),
    (16.000000000001762, "16"),
    (0.6880000000000001, "0.688"),
    (1.1064694231929442e-05, "1.106e-5"),
    (1e5, "1e5"),
    (-0.0029952711221719512, "-0.002995"),
    (12345678.9, "1.235e7"),
    (7, "7"),
    (123456789, "123456789"),  # a whole number is exact: written whole
    (float("inf"), "∞"),
    (float("-inf"), "−∞"),
    (float("nan"), "NaN"),
    (True, "true"),
])
def test_number_text_has_four_significant_digits_and_a_short_exponent(x, text):
    assert number_text(x) == text


def test_value_text_writes_lists_and_dicts_element_by_element():
    value = {"measured": 9.99712345678912, "predicted": [10.000000000001, 1.0 / 3.0], "inner": {"k": 2.0 / 3.0}}
    assert value_text(value) == "measured: 9.997, predicted: [10, 0.3333], inner: {k: 0.6667}"
    assert value_text([[1.0, 0.0], [0.0, 2.5e-7]]) == "[[1, 0], [0, 2.5e-7]]"
    assert value_text(None) == "—" and value_text("auto") == "auto"


@pytest.mark.parametrize("x, unit, text", [
    (1e4, "N/m", "10 kN/m"), (1e5, "N/m", "100 kN/m"), (5e4, "N/m", "50 kN/m"), (15.0, "N", "15 N"),
    (0.002, "s", "2 ms"), (999.99, "N", "1 kN"), (0.0, "N", "0 N"), (-2.5e-6, "m", "-2.5 µm"),
])
def test_si_text_puts_a_prefix_on_the_unit(x, unit, text):
    assert si_text(x, unit) == text


def test_metric_units_come_from_the_names_and_overshoot_is_in_per_cent():
    assert [metric_unit(k) for k in ("force_final_N", "force_settling_time_s", "chatter_frequency_Hz",
                                     "position_error_unconstrained_rms_m", "mystery")] == ["N", "s", "Hz", "m", ""]
    assert metric_unit("force_overshoot") == "% of the desired force"
    assert metric_text("force_overshoot", 0.2909324891202335) == "29.09"


def test_flatten_and_lookup_address_nested_fields_by_dotted_path():
    data = {"seed": 0, "surface": {"stiffness": 1e4, "normal": [1.0, 0.0, 0.0]}, "empty": {}}
    assert flatten(data) == [("seed", 0), ("surface.stiffness", 1e4), ("surface.normal", [1.0, 0.0, 0.0]),
                             ("empty", {})]
    assert lookup(data, "surface.stiffness") == 1e4
    assert lookup(data, "surface.mass") is MISSING and lookup(data, "seed.x") is MISSING


# -- descriptions from fields ----------------------------------------------------------------


@dataclass(frozen=True)
class Wall:
    stiffness: float = 1e4


@dataclass(frozen=True)
class Templated(Scenario):
    """A scenario whose description is written from its fields."""

    name = "test-templated"
    summary = "presses 10 N on a 10 kN/m wall"
    summary_template = "presses {force_N:~N} on a {wall.stiffness:~N/m} wall"
    force_N: float = 10.0
    wall: Wall = field(default_factory=Wall)


@dataclass(frozen=True)
class Fixed(Scenario):
    """A scenario whose description is fixed text about its defaults."""

    name = "test-fixed"
    summary = "presses on a 10 kN/m wall"
    wall: Wall = field(default_factory=Wall)


def test_a_template_describes_the_overridden_fields_and_names_the_others():
    assert Templated().describe() == Templated.summary
    stiff = apply_overrides(Templated(), {"wall.stiffness": 1e5})
    assert stiff.describe() == "presses 10 N on a 100 kN/m wall"
    both = apply_overrides(Templated(), {"wall.stiffness": 2.5e4, "seed": 3})
    assert both.describe() == "presses 10 N on a 25 kN/m wall (also overridden: seed 0 → 3)"


def test_a_fixed_summary_is_qualified_by_the_overrides_it_does_not_state():
    assert Fixed().describe() == Fixed.summary
    stiff = apply_overrides(Fixed(), {"wall.stiffness": 1e5})
    assert stiff.describe() == "presses on a 10 kN/m wall (at the defaults; overridden: wall.stiffness 1e4 → 1e5)"
    assert stiff.override_defaults() == {"wall.stiffness": 1e4}


def test_every_registered_scenario_describes_its_defaults_as_its_summary():
    # a summary_template must read, at the defaults, as the summary that `list` shows
    for name, cls in scenario_classes().items():
        assert cls().describe() == cls.summary, name


# -- the HTML report -------------------------------------------------------------------------


class _Page(HTMLParser):
    """ids, links, h2 texts, the text of every cell (with its row's class) of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: list[str] = []
        self.links: list[str] = []
        self.h2: list[str] = []
        self.paragraphs: list[str] = []
        self.rows: list[tuple[str, list[str]]] = []
        self._tag: list[str] = []
        self._text = ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "a" and a.get("href", "").startswith("#"):
            self.links.append(a["href"][1:])
        if tag == "tr":
            self.rows.append((a.get("class") or "", []))
        if tag in ("td", "th", "h2", "p"):
            self._text = ""
        self._tag.append(tag)

    def handle_endtag(self, tag):
        if tag == "td":
            self.rows[-1][1].append(self._text.strip())
        elif tag == "h2":
            self.h2.append(self._text.strip())
        elif tag == "p":
            self.paragraphs.append(self._text.strip())
        if self._tag:
            self._tag.pop()

    def handle_data(self, data):
        self._text += data


@pytest.fixture(scope="module")
def planar_result():
    """A short run of the planar demo (in contact from about 0.69 s)."""
    return apply_overrides(get_scenario(PLANAR), {"sim.duration": 1.0}).simulate()


def _run(overrides: dict, result) -> Run:
    sc = apply_overrides(get_scenario(PLANAR), overrides)
    claims = [Claim.check("a value of many digits", True, {"measured": 9.99712345678912, "ratio": 2.0 / 3.0,
                                                             "trace": [1.0 / 7.0, 1e-7 / 3.0]},
                          "a test", source="test")]
    return Run(sc, result, claims, {}, sc.overridden_fields())


def _page(tmp_path: Path, runs, labels) -> _Page:
    path = write_report([(r, {}) for r in runs], tmp_path / "report.html", "t", labels=labels)
    page = _Page()
    page.feed(path.read_text())
    return page


_FLOAT = re.compile(r"(?<![\w.])-?(\d+\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def _significant_digits(number: str) -> int:
    mantissa = re.split("[eE]", number.lstrip("-"))[0]
    return len(mantissa.replace(".", "").lstrip("0"))


def test_two_labels_of_one_scenario_get_distinct_sections_ids_and_links(tmp_path, planar_result):
    soft = _run({"sim.duration": 1.0}, planar_result)
    stiff = _run({"sim.duration": 1.0, "surface.stiffness": 1e5}, planar_result)
    page = _page(tmp_path, [soft, stiff], ["soft", "stiff"])
    assert len(page.ids) == len(set(page.ids)) and {"soft", "stiff"} <= set(page.ids)
    assert page.links == ["soft", "stiff"] and set(page.links) <= set(page.ids)
    assert page.h2 == [f"soft — {PLANAR}", f"stiff — {PLANAR}"]
    # unlabelled (reproduce's report), the same scenario twice still gets two anchors
    (tmp_path / "twice").mkdir()
    twice = _page(tmp_path / "twice", [soft, stiff], None)
    assert len(set(twice.ids)) == len(twice.ids) == 2 and len(twice.links) == 2 and set(twice.links) == set(twice.ids)
    assert twice.h2 == [PLANAR, PLANAR]


def test_rendered_numbers_have_few_significant_digits(tmp_path, planar_result):
    run = _run({"sim.duration": 1.0, "surface.stiffness": 1e5}, planar_result)
    page = _page(tmp_path, [run], ["stiff"])
    cells = [text for _, row in page.rows for text in row]
    assert any("9.997" in c for c in cells) and any("0.6667" in c for c in cells)  # the claim, element-wise
    numbers = [m.group(0) for c in cells for m in _FLOAT.finditer(c) if "." in m.group(0) or "e" in m.group(0)]
    assert numbers, cells
    too_long = [n for n in numbers if _significant_digits(n) > 6]
    assert not too_long, too_long
    metrics = {row[0]: row[1:] for _, row in page.rows if row and row[0] in planar_result.metrics()}
    assert metrics["force_final_N"][1] == "N" and metrics["force_overshoot"][1] == "% of the desired force"


def test_the_parameters_mark_the_overridden_paths_beside_their_defaults(tmp_path, planar_result):
    run = _run({"sim.duration": 1.0, "surface.stiffness": 1e5}, planar_result)
    page = _page(tmp_path, [run], ["stiff"])
    default = get_scenario(PLANAR)
    rows = {row[0]: (cls, row[1:]) for cls, row in page.rows if row}
    every_path = [p for p, _ in flatten(run.scenario.as_data())]
    assert set(every_path) <= set(rows)
    cls, (value, shown_default) = rows["surface.stiffness"]
    assert cls == "overridden" and value.startswith("1e5") and "(overridden)" in value
    assert shown_default == number_text(default.surface.stiffness)
    assert rows["surface.damping"][0] == "" and rows["surface.damping"][1][1] == ""
    # the description is written from the fields: the overridden stiffness, never the default's
    description = page.paragraphs[1]
    assert "on a 100 kN/m wall" in description and "10 kN/m" not in description
    assert "sim.duration 3 → 1" in description  # a path the line does not read, with its default


def test_labels_must_match_the_runs(tmp_path, planar_result):
    with pytest.raises(ValueError, match="labels: expected one per run"):
        write_report([(_run({}, planar_result), {})], tmp_path / "r.html", labels=["a", "b"])


def test_each_companion_run_is_written_as_its_own_npz_and_reads_back(tmp_path):
    """A task over a stiffness range checks its spec on three runs: the main run's data is
    result.npz, each other run's companions/<label>.npz (named in summary.json's artifacts),
    the same arrays when read back; a companion that is another run's Result is not written
    twice."""
    import json

    import numpy as np

    from forcecontrol.report import write_run
    from forcecontrol.sim.result import Result
    from forcecontrol.task import TaskScenario

    task = TaskScenario(robot={"builtin": "planar-2link"}, contact={"stiffness": [5e3, 2e4], "offset_m": 0.01,
                                                                    "normal": (0.0, -1.0, 0.0)},
                        spec={"peak_force_N": "< 100"}, sim={"duration": 0.3})
    run = task.run()
    assert len(run.companions) == 2
    artifacts = write_run(run, tmp_path / "task")
    summary = json.loads((tmp_path / "task" / "summary.json").read_text())
    for name, r in run.companions.items():
        path = Path(artifacts[f"companion:{name}"])
        assert path.parent.name == "companions" and summary["artifacts"][f"companion:{name}"] == str(path)
        back = Result.from_npz(path)
        np.testing.assert_array_equal(back.t, r.t)
        np.testing.assert_array_equal(back["h_true_surface"], r["h_true_surface"])
    shared = Run(run.scenario, run.result, run.claims, {"same": run.result, "again": run.result}, {})
    shared_artifacts = write_run(shared, tmp_path / "shared")
    assert shared_artifacts["companion:same"].endswith("result.npz") and not (tmp_path / "shared" / "companions").exists()

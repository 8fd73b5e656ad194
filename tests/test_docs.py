"""The generated blocks of the documents (found, replaced in place, appended when missing), the
marked measured numbers (parsed, resolved, rewritten, named when stale), the quoted thresholds
(each the code's constant) and the study blocks (each registered). No simulation."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from forcecontrol.docs import (
    MarkerError,
    claims_block,
    document_pages,
    format_like,
    generated_block,
    measured_marks,
    quoted_value,
    replace_block,
    resolve,
    rewrite_measured,
    stale_measured,
    stale_thresholds,
    study_blocks,
    study_registry,
    threshold_quotes,
)


def test_blocks_are_replaced_in_place_and_appended_when_missing() -> None:
    text = "intro\n<!-- generated: k -->\nold\n<!-- end generated: k -->\noutro\n"
    new = replace_block(text, "k", "new")
    assert generated_block(new, "k") == "new" and new.startswith("intro\n") and new.endswith("outro\n")
    assert generated_block("no markers", "k") is None
    added = replace_block("# page\n", "k", "block", heading="Claims as measured")
    assert "## Claims as measured" in added and generated_block(added, "k") == "block"
    # a block with regex or backslash characters is kept as written
    assert generated_block(replace_block(text, "k", r"a \1 $0 (b)"), "k") == r"a \1 $0 (b)"


def test_claims_block_lists_status_value_and_reason() -> None:
    sc = {"scenario": "x", "claims": [
        {"name": "a", "status": "reproduced", "value": 1.5, "expected": "at most 2", "source": "S"},
        {"name": "b", "status": "deviates", "value": {"r": 1}, "expected": "at least 2", "source": "S",
         "reason": "why", "evidence": "docs/x.md"}]}
    block = claims_block(sc)
    assert "1 reproduced, 1 deviate (documented), 0 fail" in block
    assert "**deviates**: b" in block and "deviation: why (evidence: docs/x.md)" in block and "`1.5`" in block


# --- marked numbers, thresholds and studies (no simulation) ------------------------------------

ROOT = Path(__file__).resolve().parents[1]

REPORT = {"scenarios": [{"scenario": "s", "claims": [
    {"name": "the step settles at the designed time", "value": {"link": {"measured": 0.2164}, "board": 0.5}},
    {"name": "the gap grows", "value": [9.21, 11564.0, -0.004]},
    {"name": "the ratio", "value": 0.1927},
    {"name": "the ratio is large", "value": "text"}]}]}


def test_a_marked_number_is_found_with_its_unit_and_reference() -> None:
    text = "a\nsettles at 0.216 s<!-- measured: s / the step / link --> and 1.5 ×\n"
    (mark,) = measured_marks(text)
    assert (mark.line, mark.written, mark.ref) == (2, "0.216", "s / the step / link")
    assert text[mark.start:mark.end] == "0.216"
    # in a table cell, with a thousands separator, a minus sign
    marks = measured_marks("| 11 560<!-- measured: s / the gap / 1 --> | −0.004 N<!-- measured: s / the gap / 2 --> |")
    assert [m.written for m in marks] == ["11 560", "−0.004"]
    # a unit of several words
    assert [m.written for m in measured_marks("0.200 N s/m<!-- measured: s / the ratio -->")] == ["0.200"]


def test_a_marker_resolves_claim_prefixes_keys_indices_and_factors() -> None:
    assert resolve(REPORT, "s / the step / link") == 0.2164  # a dict's "measured"
    assert resolve(REPORT, "s / the step settles at the designed time / board") == 0.5
    assert resolve(REPORT, "s / the gap / 1") == 11564.0
    assert resolve(REPORT, "s / the ratio * 100") == pytest.approx(19.27)
    for bad in ("t / the ratio", "s / no such claim", "s / the / link", "s / the step / wrist",
                "s / the gap / 7", "s / the ratio is large", "s"):
        with pytest.raises(MarkerError):
            resolve(REPORT, bad)


def test_numbers_are_written_to_the_digits_written() -> None:
    assert format_like(0.2164, "0.216") == "0.216"
    assert format_like(0.2164, "0.2") == "0.2"
    assert format_like(0.7, "0.70") == "0.70"
    assert format_like(11564.0, "11 560") == "11 564"
    assert format_like(-0.004, "−0.004") == "−0.004" and format_like(-0.004, "-0.00") == "0.00"
    assert format_like(19.27, "19") == "19"
    assert format_like(8.86e-12, "9e-12") == "9e-12" and format_like(1.2e5, "1.0e5") == "1.2e5"


def test_marked_numbers_are_rewritten_and_stale_ones_named() -> None:
    text = ("x 0.300 s<!-- measured: s / the step / link --> y\n"
            "| 9.2<!-- measured: s / the gap / 0 --> | 19 %<!-- measured: s / the ratio * 100 --> |\n")
    new = rewrite_measured(text, REPORT)
    assert new == ("x 0.216 s<!-- measured: s / the step / link --> y\n"
                   "| 9.2<!-- measured: s / the gap / 0 --> | 19 %<!-- measured: s / the ratio * 100 --> |\n")
    assert stale_measured(new, REPORT) == []
    (problem,) = stale_measured(text, REPORT, "p.md")
    assert problem.startswith("p.md:1: 0.300 is stale, the run gives 0.216")
    (unknown,) = stale_measured("at 3.1 s<!-- measured: s / nothing -->", REPORT, "p.md")
    assert unknown.startswith("p.md:1:") and "nothing" in unknown
    (orphan,) = stale_measured("text\nno number <!-- measured: s / the ratio -->", REPORT, "p.md")
    assert orphan.startswith("p.md:2:")


def test_quoted_thresholds_are_read_with_their_units() -> None:
    text = ("| `A_BAND` | 2 % of the step | origin |\n|---|---|---|\n**T.** `B_S = 50 ms`; `C_MIN = 2 × B_S`.\n"
            "| claim | `D_RTOL` = 5 % (origin) | measured |\n")
    assert [(n, v) for _, n, v in threshold_quotes(text)] == [("A_BAND", "2 % of the step"), ("B_S", "50 ms"),
                                                              ("C_MIN", "2 × B_S"), ("D_RTOL", "5 %")]
    consts = {"B_S": 0.05}
    assert quoted_value("2 % of the step", consts.__getitem__) == pytest.approx(0.02)
    assert quoted_value("50 ms", consts.__getitem__) == pytest.approx(0.05)
    assert quoted_value("2 × B_S", consts.__getitem__) == pytest.approx(0.1)
    assert quoted_value("1 mrad, 1 mm", consts.__getitem__) == pytest.approx(0.001)
    assert quoted_value("10", consts.__getitem__) == 10


def test_every_threshold_the_scenario_pages_quote_is_the_codes() -> None:
    t = time.perf_counter()
    problems = stale_thresholds(ROOT)
    assert not problems, "\n".join(problems)
    assert time.perf_counter() - t < 60


def test_a_study_block_is_a_begin_and_its_end_marker() -> None:
    text = ("quoted: `<!-- generated: study:NAME -->`\n<!-- generated: study:a-b -->\n| x |\n"
            "<!-- end generated: study:a-b -->\n")
    assert study_blocks(text) == ["a-b"]


def test_every_study_block_has_a_registered_study_and_every_study_a_block() -> None:
    registry = study_registry()
    blocks = {name: page for page in document_pages(ROOT) if page.is_file()
              for name in study_blocks(page.read_text(encoding="utf-8"))}
    assert not set(blocks) - set(registry), f"study blocks with no registered study: {set(blocks) - set(registry)}"
    assert not set(registry) - set(blocks), f"studies with no block on any page: {set(registry) - set(blocks)}"


def test_the_cheap_studies_give_the_blocks_on_the_pages() -> None:
    """The studies without simulation are rerun here (the others by `--studies`, by hand)."""
    from forcecontrol.docs import STUDY_PREFIX

    registry = study_registry()
    for name in ("chiaverini-contact-poles",):
        (page,) = [p for p in document_pages(ROOT) if p.is_file() and name in study_blocks(p.read_text(encoding="utf-8"))]
        assert generated_block(page.read_text(encoding="utf-8"), STUDY_PREFIX + name) == registry[name]().strip(), (
            f"{page.name}: the study block {name} is stale: regenerate it with `python -m forcecontrol.docs --studies {name}`")


def test_every_scenario_page_says_which_of_its_numbers_are_checked() -> None:
    for page in sorted((ROOT / "docs" / "scenarios").glob("*.md")):
        text = page.read_text(encoding="utf-8")
        assert "tests/test_reproduce.py" in text and "`<!-- measured: ... -->`" in text, (
            f"{page.name}: say which numbers are marked (checked by tests/test_reproduce.py), generated or cited")


def test_a_report_of_some_scenarios_leaves_the_others_numbers_and_the_readme_table(tmp_path) -> None:
    """`reproduce NAME` then `python -m forcecontrol.docs`: the pages of NAME are rewritten,
    the numbers marked from other scenarios and the README's table of every scenario are not
    (the table rebuilt from one scenario lost every other row)."""
    from forcecontrol.docs import README_KEY, update

    text = "a 0.300 s<!-- measured: s / the step / link --> b 7.5 N<!-- measured: other / x / y -->\n"
    assert rewrite_measured(text, REPORT) == text.replace("0.300", "0.216")
    (tmp_path / "docs").mkdir()
    readme = tmp_path / "README.md"
    readme.write_text(replace_block("# p\n", README_KEY, "| every | row |") + text, encoding="utf-8")
    report = {"scenarios": [{"scenario": "s", "claims": [
        dict(c, status="reproduced", expected="", source="S") for c in REPORT["scenarios"][0]["claims"]]}]}
    update(report, tmp_path)
    after = readme.read_text(encoding="utf-8")
    assert generated_block(after, README_KEY) == "| every | row |"
    assert "0.216 s<!-- measured: s / the step / link -->" in after and "7.5 N<!-- measured: other / x / y -->" in after

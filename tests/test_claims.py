"""The claim constructors decide the status and write the expected text from one number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.claims import DEVIATES, FAILS, REPRODUCED, Claim, Witness, fmt, summarise, summary_text
from forcecontrol.scenarios import apply_overrides, get_scenario
from forcecontrol.scenarios.base import Run


def test_within_relative_and_absolute() -> None:
    assert Claim.within("c", 10.1, 10.0, rtol=0.02, source="s").holds
    c = Claim.within("c", 10.3, 10.0, rtol=0.02, source="s", unit="N")
    assert c.status == FAILS and c.expected.startswith("within 2 % of")
    assert Claim.within("c", 1e-4, 0.0, atol=1e-3, source="s").holds
    assert not Claim.within("c", 2e-3, 0.0, atol=1e-3, source="s").holds
    # vectors: 2-norm of the difference against the 2-norm of the prediction
    assert Claim.within("c", [3.0, 4.1], [3.0, 4.0], rtol=0.03, source="s").holds
    assert not Claim.within("c", [3.0, 4.2], [3.0, 4.0], rtol=0.03, source="s").holds


def test_within_threshold_is_the_text() -> None:
    """The expected text carries the same threshold the test used."""
    for rtol in (0.01, 0.05, 0.2):
        c = Claim.within("c", 1.0, 1.0, rtol=rtol, source="s")
        assert f"{rtol * 100:.3g} %" in c.expected


def test_non_finite_measurements_fail() -> None:
    assert not Claim.within("c", math.nan, 1.0, rtol=1.0, source="s").holds
    assert not Claim.at_most("c", math.nan, 1.0, source="s").holds
    assert not Claim.at_least("c", math.inf, 1.0, source="s").holds
    assert not Claim.ratio_at_least("c", 1.0, 0.0, ratio=2.0, source="s").holds


def test_within_needs_a_tolerance() -> None:
    with pytest.raises(ValueError):
        Claim.within("c", 1.0, 1.0, source="s")


def test_bounds_and_ratios() -> None:
    assert Claim.at_most("c", 0.5, 0.5, source="s").holds
    assert not Claim.at_most("c", 0.51, 0.5, source="s").holds
    assert Claim.at_least("c", 2.0, 2.0, source="s").holds
    assert not Claim.at_least("c", 1.99, 2.0, source="s").holds
    r = Claim.ratio_at_least("c", 25.8, 10.9, ratio=2.0, source="s", labels=("hybrid", "parallel"))
    assert r.holds and r.value["ratio"] == pytest.approx(2.367, rel=1e-3) and "hybrid / parallel" in r.expected
    assert not Claim.ratio_at_least("c", 19.0, 10.0, ratio=2.0, source="s").holds


def test_increasing() -> None:
    assert Claim.increasing("c", [1, 2, 3], source="s").holds
    assert not Claim.increasing("c", [1, 3, 2], source="s").holds
    assert not Claim.increasing("c", [1, 1.05], source="s", min_step=0.1).holds
    assert not Claim.increasing("c", [1], source="s").holds


def test_all_of_holds_only_when_every_part_does() -> None:
    a = Claim.at_most("a", 1.0, 2.0, source="s")
    b = Claim.at_least("b", 1.0, 2.0, source="s")
    assert Claim.all_of("ab", [a, a], source="s").holds
    both = Claim.all_of("ab", [a, b], source="s")
    assert both.status == FAILS and "a: " in both.expected and "b: " in both.expected


def test_deviation_status_and_staleness() -> None:
    paper = Claim.at_least("identical", 0.0, 1.0, source="paper")
    dev = Claim.deviation(paper, reason="the position loop pulls back by K_p d", evidence="docs/x.md")
    assert dev.status == DEVIATES and not dev.holds and not dev.failed
    assert dev.as_dict()["reason"].startswith("the position loop")
    # a registered deviation whose statement holds after all is reported as reproduced, and says so
    ok = Claim.deviation(Claim.at_least("identical", 2.0, 1.0, source="paper"), reason="r", evidence="e")
    assert ok.status == REPRODUCED and "registered_deviation" in ok.value


def test_a_deviation_needs_a_reason_and_statuses_are_checked() -> None:
    with pytest.raises(ValueError):
        Claim("c", DEVIATES, 1, "x", "s")
    with pytest.raises(ValueError):
        Claim("c", "holds", 1, "x", "s")
    with pytest.raises(ValueError):
        Witness("c", {}, why="")


def test_summaries() -> None:
    claims = [Claim("a", REPRODUCED, 1, "x", "s"), Claim("b", DEVIATES, 1, "x", "s", reason="r"),
              Claim("c", FAILS, 1, "x", "s")]
    counts = summarise(claims)
    assert counts == {REPRODUCED: 1, DEVIATES: 1, FAILS: 1}
    assert summary_text(counts) == "1 reproduced, 1 deviate (documented), 1 fail"


def test_a_run_with_deviations_only_passes() -> None:
    sc = get_scenario("demo-impedance-planar")
    ok = Claim("a", REPRODUCED, 1, "x", "s")
    dev = Claim("b", DEVIATES, 1, "x", "s", reason="r")
    bad = Claim("c", FAILS, 1, "x", "s")
    assert Run(sc, None, [ok, dev]).passed  # type: ignore[arg-type]
    assert not Run(sc, None, [ok, dev, bad]).passed  # type: ignore[arg-type]


def test_overridden_runs_mark_their_claims() -> None:
    sc = get_scenario("demo-impedance-planar")
    assert sc.overridden_fields() == {}
    changed = apply_overrides(sc, {"sim.duration": 1.0, "seed": 3})
    assert changed.overridden_fields() == {"sim.duration": 1.0, "seed": 3}
    run = changed.run()
    assert run.claims and all(c.overridden for c in run.claims)
    assert run.as_dict()["overrides"] == {"sim.duration": 1.0, "seed": 3}


def test_fmt_rounds_to_significant_digits() -> None:
    assert fmt(0.123456789) == 0.1235
    assert fmt({"a": [1.23456e-7, np.float64(2.0)], "b": True, "c": None}) == {"a": [1.235e-7, 2.0], "b": True,
                                                                                 "c": None}
    assert fmt(math.nan) is None and fmt(math.inf) == math.inf and fmt(3) == 3

"""A scenario builds its defaults once (``Scenario._defaults_once``), however many times a
run asks for its overrides and its description (the summary, the report, the JSON), and a
scenario made from it by an override counts its own."""

from __future__ import annotations

from forcecontrol.scenarios import get_scenario
from forcecontrol.scenarios.base import Scenario
from forcecontrol.scenarios.overrides import apply_overrides


def _count_defaults(monkeypatch, cls) -> list[int]:
    built = [0]
    defaults_data = cls.defaults_data

    def counted(self):
        built[0] += 1
        return defaults_data(self)

    monkeypatch.setattr(cls, "defaults_data", counted)
    return built


def test_a_runs_overrides_and_descriptions_build_the_defaults_once(monkeypatch):
    base = get_scenario("park-khatib-static")
    built = _count_defaults(monkeypatch, type(base))
    longer = apply_overrides(base, {"sim.duration": 5.0, "seed": 2})
    texts = [longer.describe() for _ in range(3)]  # the summary, the report, the JSON
    assert longer.overridden_fields() == {"seed": 2, "sim.duration": 5.0}
    assert longer.override_defaults() == {"seed": 0, "sim.duration": 4.1}
    assert built[0] == 1
    # a fixed summary (no template) qualified by the overrides, each from its default
    assert texts == [f"{type(base).summary} (at the defaults; overridden: seed 0 → 2, sim.duration 4.1 → 5)"] * 3


def test_a_scenario_made_by_an_override_counts_its_own_overrides():
    base = get_scenario("siciliano-force-regulation")
    assert base.overridden_fields() == {}  # its defaults now kept
    longer = apply_overrides(base, {"seed": 5})
    assert longer.overridden_fields() == {"seed": 5}
    assert base.overridden_fields() == {} and base.describe() == type(base).summary


def test_a_scenario_class_that_cannot_be_built_bare_has_no_overrides():
    class Bare(Scenario):
        name = "test-bare"
        summary = "needs a wall"

        def __init__(self, wall):  # no defaults: type(self)() fails
            object.__setattr__(self, "wall", wall)

    sc = Bare(1.0)
    assert sc.overridden_fields() == {} and sc.override_defaults() is None and sc.describe() == "needs a wall"

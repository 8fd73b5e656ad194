"""``reproduce --plant``: the claims of each scenario on two plants, side by side."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

from forcecontrol.claims import Claim
from forcecontrol.cli import main
from forcecontrol.errors import ConfigError
from forcecontrol.reproduce import PlantComparison, compare_plants


def _run(*statuses_values):
    claims = [Claim.check(name, ok, value, "x", source="test") for name, ok, value in statuses_values]
    return SimpleNamespace(claims=claims, stop=None)


def test_claims_agree_only_where_both_plants_give_the_same_status():
    ours = _run(("a", True, 1.0), ("b", True, 2.0), ("c", False, 3.0))
    theirs = _run(("a", True, 1.1), ("b", False, 9.0))  # b differs, c did not run there
    cmp = PlantComparison("s", ours, theirs)
    rows = {c["name"]: c for c in cmp.claims()}
    assert rows["a"]["agree"] and rows["a"]["value_theirs"] == 1.1
    assert not rows["b"]["agree"] and rows["b"]["theirs"] == "fails"
    assert not rows["c"]["agree"] and rows["c"]["theirs"] is None
    assert not cmp.agrees
    assert PlantComparison("s", ours, _run(("a", True, 0.0), ("b", True, 0.0), ("c", False, 0.0))).agrees


def test_a_scenario_the_other_plant_cannot_express_is_reported_with_its_reason():
    pytest.importorskip("mujoco")
    (cmp,) = compare_plants(["murphey-actuator-array"], "mujoco", jobs=1)
    assert cmp.theirs is None and "steps its own model" in cmp.refused
    assert cmp.claims() == [] and cmp.agrees and cmp.ours.claims


def test_the_plant_must_be_another_one():
    with pytest.raises(ConfigError, match="--plant: expected one of \\['mujoco'\\], got 'forcecontrol'"):
        compare_plants(["chiaverini-equilibrium"], "forcecontrol")


def test_cli_writes_the_comparison_and_exits_0_when_nothing_differs(tmp_path):
    pytest.importorskip("mujoco")
    r = CliRunner().invoke(main, ["reproduce", "chiaverini-equilibrium", "--plant", "mujoco", "--jobs", "1",
                                  "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["counts"] == {"claims_agree": 2, "claims_differ": 0, "scenarios_refused": 0}
    assert json.loads((tmp_path / "reproduce-mujoco" / "comparison.json").read_text())["plant"] == "mujoco"

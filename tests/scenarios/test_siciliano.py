"""Every Siciliano & Villani 2000 scenario, run from its own parameters: its claims hold."""

from __future__ import annotations

import pytest

from forcecontrol.scenarios import apply_overrides, get_scenario, scenario_names

NAMES = [n for n in scenario_names() if n.startswith("siciliano-")]


def test_the_catalogue_scenarios_are_registered():
    assert set(NAMES) == {
        "siciliano-compliance",
        "siciliano-impedance",
        "siciliano-euler-vs-quaternion",
        "siciliano-force-regulation",
        "siciliano-parallel",
        "siciliano-comparison",
    }


@pytest.mark.parametrize("name", NAMES)
def test_claims_hold(name):
    run = get_scenario(name).run()
    assert run.claims
    failed = [(c.name, c.value, c.expected) for c in run.claims if not c.holds]
    assert not failed, failed



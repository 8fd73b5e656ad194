"""Scenarios: registry, data, overrides, and each scenario's claims on a run."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from forcecontrol.errors import ConfigError, UnknownNameError
from forcecontrol.scenarios.base import get_scenario, scenario_names
from forcecontrol.scenarios.demos import desired_penetration, predicted_contact_force
from forcecontrol.scenarios.overrides import apply_overrides, load_yaml, parse_assignment


def test_registry_lists_the_demos():
    names = scenario_names()
    assert "demo-impedance-panda" in names and "demo-impedance-planar" in names
    with pytest.raises(UnknownNameError, match="'nope' is not a scenario"):
        get_scenario("nope")


def test_scenarios_are_frozen_data_that_serialise():
    sc = get_scenario("demo-impedance-panda")
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.seed = 3  # type: ignore[misc]
    data = sc.as_data()
    assert json.loads(json.dumps(data))["controller"]["K_Pp"] == 1000.0


def test_dotted_overrides_and_their_errors():
    sc = get_scenario("demo-impedance-planar")
    new = apply_overrides(sc, dict([parse_assignment("controller.K_Pp=800"), parse_assignment("sim.duration=1.0")]))
    assert new.controller.K_Pp == 800.0 and new.sim.duration == 1.0
    assert sc.controller.K_Pp == 1000.0, "the original is untouched"
    diag = apply_overrides(sc, {"controller.K_Pp": [800, 900, 1000]})
    assert diag.controller.K_Pp == (800, 900, 1000)
    with pytest.raises(UnknownNameError, match="controller.K_Px: no field 'K_Px'"):
        apply_overrides(sc, {"controller.K_Px": 1.0})
    with pytest.raises(ConfigError, match="sim.duration: expected a number"):
        apply_overrides(sc, {"sim.duration": "long"})
    with pytest.raises(ConfigError, match="seed: expected a whole number"):
        apply_overrides(sc, {"seed": 1.5})
    with pytest.raises(ConfigError, match="expected path=value"):
        parse_assignment("controller.K_Pp")


def test_yaml_overrides(tmp_path):
    f = tmp_path / "o.yaml"
    f.write_text("controller:\n  K_Pp: 700\nsettle_window_s: 0.1\nsim:\n  duration: 0.25\n")
    sc = apply_overrides(get_scenario("demo-impedance-planar"), load_yaml(f))
    assert sc.controller.K_Pp == 700.0 and sc.sim.duration == 0.25
    bad = tmp_path / "bad.yaml"
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_yaml(bad)


def test_impedance_prediction_is_the_static_solution():
    """K_P (p_d − p) = k n nᵀ (p − x_s) solved by hand for a diagonal K_P."""
    n = np.array([0.0, 0.0, -1.0])
    K_P, k = 1000.0, 10_000.0
    depth = desired_penetration(K_P, k, n, 10.0)
    assert depth == pytest.approx(10.0 * (K_P + k) / (K_P * k))
    assert predicted_contact_force(K_P, k, n, depth * n, np.zeros(3)) == pytest.approx(10.0)


@pytest.mark.parametrize("name", ["demo-impedance-planar", "demo-impedance-panda"])
def test_demo_claims_hold(name):
    run = get_scenario(name).run()
    assert run.claims, "a scenario states claims"
    for c in run.claims:
        assert c.holds, f"{c.name}: {c.value} (expected {c.expected})"
    m = run.result.metrics()
    assert m["force_final_N"] == pytest.approx(10.0, rel=0.02)


def test_demo_claims_fail_on_a_run_that_has_not_settled():
    """The claims can fail: a run stopped at 0.3 s, before the tool has even reached the
    surface, does not meet them."""
    sc = get_scenario("demo-impedance-planar")
    run = apply_overrides(sc, {"settle_window_s": 0.1, "sim.duration": 0.3}).run()  # not yet settled at 0.3 s
    assert not all(c.holds for c in run.claims)


def test_a_controller_model_with_mass_error():
    """The controller's model may differ from the plant's. In the horizontal plane the rest
    state of eq. 44 does not involve the inertia, so a 50 % mass error leaves the force; under
    gravity the model's gravity torque is wrong by 20 % and, without integral action, the
    impedance settles elsewhere: the claim fails, as it should."""
    planar = apply_overrides(get_scenario("demo-impedance-planar"), {"model_mass_scale": 1.5}).run()
    assert all(c.holds for c in planar.claims)
    heavy = apply_overrides(get_scenario("demo-impedance-panda"), {"model_mass_scale": 1.2}).run()
    force_claim = next(c for c in heavy.claims if c.name.startswith("steady-state force"))
    assert not force_claim.holds
    assert force_claim.value["relative_error"] > 0.1

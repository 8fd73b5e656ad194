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
    f.write_text("controller:\n  K_Pp: 700\nft_noise_std_N: 0.1\nsim:\n  duration: 0.75\n")
    sc = apply_overrides(get_scenario("demo-impedance-planar"), load_yaml(f))
    assert sc.controller.K_Pp == 700.0 and sc.sim.duration == 0.75 and sc.ft_noise_std_N == 0.1
    bad = tmp_path / "bad.yaml"
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_yaml(bad)


def test_a_yaml_key_given_twice_is_refused_naming_it_and_its_lines(tmp_path):
    """Plain YAML keeps the last of two equal keys silently; a task file's second value would
    replace its first unseen."""
    f = tmp_path / "twice.yaml"
    f.write_text("controller:\n  K_Pp: 700\n  K_Pp: 900\n")
    with pytest.raises(ConfigError, match=r"'K_Pp' is given twice \(lines 2 and 3\)"):
        load_yaml(f)
    f.write_text("sim: {duration: 1.0, duration: 2.0}\n")  # on one line, in a flow mapping
    with pytest.raises(ConfigError, match="'duration' is given twice"):
        load_yaml(f)
    f.write_text("controller:\n  K_Pp: 700\nsim:\n  K_Pp: 1\n")  # the same name in two mappings is two keys
    assert load_yaml(f) == {"controller.K_Pp": 700, "sim.K_Pp": 1}


def test_impedance_prediction_is_the_static_solution():
    """K_P (p_d − p) = k n nᵀ (p − x_s) solved by hand for a diagonal K_P."""
    n = np.array([0.0, 0.0, -1.0])
    K_P, k = 1000.0, 10_000.0
    depth = desired_penetration(K_P, k, n, 10.0)
    assert depth == pytest.approx(10.0 * (K_P + k) / (K_P * k))
    assert predicted_contact_force(K_P, k, n, depth * n, np.zeros(3)) == pytest.approx(10.0)


def test_a_run_shorter_than_the_settle_window_is_refused():
    with pytest.raises(ConfigError, match="sim.duration: expected more than the 0.5 s settle window"):
        apply_overrides(get_scenario("demo-impedance-planar"), {"sim.duration": 0.3})


def test_a_controller_model_with_mass_error_in_the_horizontal_plane():
    """The controller's model may differ from the plant's. In the horizontal plane the rest
    state of eq. 44 does not involve the inertia, so a 50 % mass error leaves the claims
    (under gravity it does not: the Panda's witness of eq. 44)."""
    planar = apply_overrides(get_scenario("demo-impedance-planar"), {"model_mass_scale": 1.5, "sim.duration": 2.0}).run()
    assert all(c.holds for c in planar.claims), [(c.name, c.value) for c in planar.claims if not c.holds]

"""Siciliano & Villani 2000: the registry, the closed forms behind the claims, and bad input.
The claims themselves run in tests/scenarios/test_witnesses.py (the witness base and each
witness)."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.scenarios import apply_overrides, get_scenario, scenario_names
from forcecontrol.scenarios.siciliano.claims import (
    compliance_rest,
    quaternion_series_rest,
)
from forcecontrol.spatial import axis_angle_to_matrix


def test_the_catalogue_scenarios_are_registered():
    assert {n for n in scenario_names() if n.startswith("siciliano-")} == {
        "siciliano-compliance",
        "siciliano-impedance",
        "siciliano-euler-vs-quaternion",
        "siciliano-force-regulation",
        "siciliano-parallel",
        "siciliano-comparison",
    }


def test_compliance_rest_is_springs_in_series():
    """Isotropic K_P against k n nᵀ, p_d at depth d along n: f = K k/(K + k) d n; a twist θ
    about the base z axis at an orientation where Tᵀ(φ) e_z = e_z (ZYX, zero pitch): the
    rotational springs in series, k_o (θ − δ) = K_z δ."""
    n = np.array([0.0, 0.0, -1.0])
    K, k, d = 1000.0, 5000.0, 0.02
    R_o = np.eye(3)
    R_d = axis_angle_to_matrix([0.0, 0.0, 1.0], 0.2)
    _, f, _, mu = compliance_rest(K, (4.0, 5.0, 6.0), k, n, 20.0, np.array([0.0, 0.0, 1.0]), d * n, np.zeros(3), R_d, R_o)
    np.testing.assert_allclose(f, K * k / (K + k) * d * n, rtol=1e-9)
    delta = 20.0 * 0.2 / (20.0 + 4.0)
    np.testing.assert_allclose(mu, [0.0, 0.0, 4.0 * delta], atol=1e-9)


def test_quaternion_series_rest_about_a_principal_axis():
    """About a principal axis u of K_o (stiffness K): 2Eᵀ K ε = K sin δ u, so the rest is
    |μ| = k (θ − δ) = K sin δ (eqs 57, 58 in series with the spring k)."""
    from scipy.optimize import brentq

    k, K, th = 20.0, 2.0, 0.4
    R_o = axis_angle_to_matrix([1.0, 0.0, 0.0], th)
    mu = quaternion_series_rest(np.diag([K, 4.0, 6.0]), k, np.eye(3), R_o)
    delta = brentq(lambda x: k * (th - x) - K * np.sin(x), 0.0, th)
    # the robot exerts on the spring μ = k log(R_c R_oᵀ): against the spring's rest, −x
    np.testing.assert_allclose(mu, [-k * (th - delta), 0.0, 0.0], atol=1e-8)


def test_a_scalar_stiffness_means_isotropic():
    sc = apply_overrides(get_scenario("siciliano-impedance"), {"stiffness": 50_000})
    env = sc.build().plant.contacts[0]
    np.testing.assert_allclose(env.K, 50_000 * np.eye(3))
    with pytest.raises(ConfigError, match="stiffness: expected a scalar, a diagonal of 3 entries"):
        apply_overrides(get_scenario("siciliano-impedance"), {"stiffness": [1.0, 2.0]})


def test_bad_choices_are_config_errors():
    with pytest.raises(ConfigError, match="orientation"):
        apply_overrides(get_scenario("siciliano-compliance"), {"orientation": "XYZ"})
    with pytest.raises(ConfigError, match="compensation"):
        apply_overrides(get_scenario("siciliano-parallel"), {"compensation": "none"})


def test_euler_vs_quaternion_needs_ideal_actuators_as_its_docstring_says():
    # the stiff inner loop through the Panda's 1000 N m/s torque-rate limit: the quaternion
    # run's commands escalate until the safety layer's hard limit stops it
    from dataclasses import replace as _replace

    from forcecontrol.scenarios.base import STOPPED_CLAIM

    sc = get_scenario("siciliano-euler-vs-quaternion")
    real = _replace(sc, orientation="quaternion", sim=_replace(sc.sim, ideal_actuators=False, duration=0.5))
    run = real.run()
    assert run.stop is not None and "beyond the hard limit" in run.stop["cause"]
    assert [c.name for c in run.claims] == [STOPPED_CLAIM]


def test_the_force_error_integral_of_a_first_order_rise_is_its_time_constant():
    """f = f_d (1 − e^{−r t}): ∫|f − f_d| dt / f_d = (1 − e^{−r T}) / r; a 2 % overshoot
    grazing a band changes it by little (no band in the measure)."""
    from forcecontrol.scenarios.siciliano.claims import force_error_integral

    r, T = 10.0, 3.0
    t = np.linspace(0.0, T, 30_001)
    f = 10.0 * (1.0 - np.exp(-r * t))
    assert force_error_integral(t, f, 10.0) == pytest.approx((1.0 - np.exp(-r * T)) / r, rel=1e-6)
    bump = f + 10.0 * 0.021 * np.exp(-((t - 0.4) / 0.05) ** 2)
    assert abs(force_error_integral(t, bump, 10.0) - force_error_integral(t, f, 10.0)) < 0.003
    with pytest.raises(ConfigError, match="target"):
        force_error_integral(t, f, 0.0)

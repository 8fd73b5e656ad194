"""Scenario murphey-actuator-array (Murphey 2006, §VII, Fig. 6): a short run's columns and
sampling, the claim metrics on constructed data, and validation. The full 20 s claims do
not hold in this model; the scenario is not registered (see its module docstring)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.reduction.array_control import lyapunov_control
from forcecontrol.scenarios.base import scenario_names
from forcecontrol.scenarios.murphey import MurpheyActuatorArray
from forcecontrol.sim.result import Column, Result


@pytest.fixture(scope="module")
def short_run():
    sc = MurpheyActuatorArray()
    sc = replace(sc, sim=replace(sc.sim, duration=2.0))
    return sc, sc.simulate()


def test_the_papers_numbers_and_not_registered():
    """Not registered while its claims do not hold (module docstring)."""
    assert "murphey-actuator-array" not in scenario_names()
    sc = MurpheyActuatorArray()
    assert (sc.mass, sc.inertia, sc.mu_s, sc.mu_d, sc.K) == (1.0, 5.0, 1.1, 1.0, 10.0)
    assert sc.q0 == (0.5, 2.0, math.pi) and sc.estimator_rate_hz == 10.0
    assert set(sc.companions()) == {"coulomb", "stiction"}
    assert replace(sc, friction="coulomb").companions() == {}


def test_short_run_columns_and_sampling(short_run):
    sc, r = short_run
    np.testing.assert_allclose(r["q"][0], sc.q0)
    assert r.t[-1] == pytest.approx(2.0) and r.dt == pytest.approx(sc.log_period_s)
    # σ̂ changes only at 10 Hz samples
    s = r.metadata["estimator_samples"]
    np.testing.assert_allclose(np.diff(s["t"]), 0.1, atol=1e-9)
    changes = r.t[1:][np.diff(r["sigma_hat"][:, 0]) != 0]
    assert np.all(np.abs(changes / 0.1 - np.round(changes / 0.1)) < 1e-6)
    # the logged command of actuator (1,1) is √2 ū(1,1)
    np.testing.assert_allclose(r["v_bar_actuator"][:, 0], math.sqrt(2) * r["u_bar"][:, 0])
    # normal forces carry the weight (four supports of the central cell, clamped centre)
    np.testing.assert_allclose(r["normal_forces"].sum(axis=1), sc.mass * sc.gravity, rtol=1e-12)
    # the actuators exert eq. 9: u = −K (v − v̄) on loaded contacts, at the end of each step
    loaded = r["normal_forces"][1:] > 0
    np.testing.assert_allclose(r["tau_applied"][1:][loaded], (-sc.K * (r["v_actuator"] - r["v_bar_actuator"]))[1:][loaded], atol=1e-9)
    # friction dissipates (eq. 2), and the pose error has come down from |q(0)| = 3.76
    assert np.all(np.diff(r["dissipation"][:, 0]) >= -1e-12)
    assert r["q_norm"][-1, 0] < r["q_norm"][0, 0]
    assert np.all(np.isfinite(r["q"]))


def test_claim_names_and_figure_on_the_short_run(short_run):
    sc, r = short_run
    claims = sc.claims(r, {})
    assert [c.name for c in claims] == ["all three runs reach the origin", "the responses are alike across friction laws",
                                        "σ̂ equals the true σ after finite time", "σ is estimated from θ sampled at 10 Hz"]
    figs = sc.figures(r, {})
    assert set(figs) == {"fig6"} and len(figs["fig6"].axes) >= 4
    import matplotlib.pyplot as plt

    plt.close(figs["fig6"])


def _synthetic(true, hat, dt=0.1):
    t = np.arange(len(true)) * dt
    cols = {"sigma_true": Column(np.asarray(true, float)[:, None], "1", ("sigma",))}
    return Result(t=t, columns=cols, metadata={"estimator_samples": {"t": t.tolist(), "sigma_hat": list(hat)}})


def test_sigma_scores_count_identified_intervals_and_agreement():
    """An interval of σ = 2 (10 samples) then σ = 0 (5) then σ = 4 (8). σ̂ lagging 2 samples
    identifies both (delay 3 allowed); lagging 4 misses the second's start window."""
    sc = MurpheyActuatorArray()
    true = [2] * 10 + [0] * 5 + [4] * 8
    lag2 = [1, 1] + [2] * 13 + [1, 1] + [4] * 6
    finite, agree = sc._sigma_scores(_synthetic(true, lag2))
    assert finite["intervals"] == 2 and finite["identified"] == 2
    assert agree["samples"] == (10 - 3) + (8 - 3) and agree["fraction"] == 1.0
    lag4 = [1] * 4 + [2] * 11 + [1] * 4 + [4] * 4
    finite, agree = sc._sigma_scores(_synthetic(true, lag4))
    assert finite["intervals"] == 2 and finite["identified"] == 0
    assert agree["fraction"] == pytest.approx((6 + 4) / 12)


def test_validation():
    with pytest.raises(ConfigError, match="friction: expected one of"):
        MurpheyActuatorArray(friction="dry")
    with pytest.raises(ConfigError, match="supports: expected one of"):
        MurpheyActuatorArray(supports="grid")
    with pytest.raises(ConfigError, match="mu_s"):
        MurpheyActuatorArray(mu_s=0.5)
    with pytest.raises(ConfigError, match="estimator_rate_hz"):
        MurpheyActuatorArray(estimator_rate_hz=30.0)
    with pytest.raises(ConfigError, match="log_period_s"):
        MurpheyActuatorArray(log_period_s=0.0015)
    assert np.all(np.isfinite(lyapunov_control([0.5, 2.0, math.pi], 1, 1.0, 5.0)))
    with pytest.raises(ConfigError, match="normal_load: expected one of"):
        MurpheyActuatorArray(normal_load="mass")
    with pytest.raises(ConfigError, match="unit_normal_force_N"):
        MurpheyActuatorArray(normal_load="unit", unit_normal_force_N=0.0)
    with pytest.raises(ConfigError, match="normal_load: 'unit' presses every actuator"):
        MurpheyActuatorArray(normal_load="unit", supports="lattice")


def test_unit_normal_load_presses_every_contact_equally_whatever_the_pose():
    """normal_load="unit": N_i is the fixed level at all four contacts, with or without the
    centre of mass in the central cell; the weight reading shares m g by pose."""
    sc = MurpheyActuatorArray(normal_load="unit", unit_normal_force_N=1.5)
    chip = sc.chip()
    for q in ([0.5, 2.0, math.pi], [0.0, 0.0, 0.0], [-0.7, 0.3, 1.0]):
        np.testing.assert_array_equal(chip.normal_forces(q), np.full(4, 1.5))
    weight = MurpheyActuatorArray().chip()
    N = weight.normal_forces([-0.7, 0.3, 1.0])
    assert N.sum() == pytest.approx(9.81) and np.ptp(N) > 1.0
    # and the simulation bounds the friction with it, and reaches the bound (sliding contacts)
    short = replace(sc, friction="coulomb", sim=replace(sc.sim, duration=0.5))
    r = short.simulate()
    f = np.abs(r["friction_lateral"])
    assert np.all(f <= sc.mu_d * 1.5 * (1 + 1e-9))
    assert f.max() == pytest.approx(sc.mu_d * 1.5, rel=1e-6)

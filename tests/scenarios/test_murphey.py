"""Scenario murphey-actuator-array (Murphey 2006, §VII, Fig. 6): a short run's columns and
sampling, the claim metrics on constructed data, and validation. The full 20 s claims do
runs in tests/scenarios/test_witnesses.py (docs/scenarios/murphey-actuator-array.md)."""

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
    sc = replace(sc, sim=replace(sc.sim, duration=1.0))
    return sc, sc.simulate()


def test_the_papers_numbers_and_the_regime():
    """The paper's m, J, K, μ, start and sampling (Fig. 6 caption, §VII), the load m g; at
    K = 10 eq. 9's dead band μ_s W/(4√2 K) is 0.19 m/s, and K = 1000 (the witnesses) removes it."""
    from forcecontrol.scenarios.murphey.claims import BAND_OFF

    assert "murphey-actuator-array" in scenario_names()
    sc = MurpheyActuatorArray()
    assert (sc.mass, sc.inertia, sc.K) == (1.0, 5.0, 10.0)
    assert (sc.mu_s, sc.mu_d, sc.rate) == (1.1, 1.0, 1.0)
    assert sc.load_N == pytest.approx(sc.mass * sc.gravity)
    assert sc.q0 == (0.5, 2.0, math.pi) and sc.estimator_rate_hz == 10.0
    assert sc.time_step_s <= sc.mass / sc.K / 20  # m/K = 0.1 s: at least 20 steps
    assert sc.mu_s * sc.load_N / (4 * math.sqrt(2) * sc.K) == pytest.approx(0.19, abs=0.005)
    assert sc.mu_s * sc.load_N / (4 * math.sqrt(2) * BAND_OFF["K"]) < 0.002
    assert set(sc.companions()) == {"coulomb", "stiction", "reduced coulomb_viscous", "reduced coulomb", "reduced stiction"}
    assert set(replace(sc, overlay_reduced=False).companions()) == {"coulomb", "stiction"}
    assert replace(sc, friction="coulomb").companions() == {}


def test_short_run_columns_and_sampling(short_run):
    sc, r = short_run
    np.testing.assert_allclose(r["q"][0], sc.q0)
    assert r.t[-1] == pytest.approx(1.0) and r.dt == pytest.approx(sc.log_period_s)
    # σ̂ changes only at 10 Hz samples
    s = r.metadata["estimator_samples"]
    np.testing.assert_allclose(np.diff(s["t"]), 0.1, atol=1e-9)
    changes = r.t[1:][np.diff(r["sigma_hat"][:, 0]) != 0]
    assert np.all(np.abs(changes / 0.1 - np.round(changes / 0.1)) < 1e-6)
    # the logged command of actuator (1,1) is √2 ū(1,1)
    np.testing.assert_allclose(r["v_bar_actuator"][:, 0], math.sqrt(2) * r["u_bar"][:, 0])
    # normal forces carry the weight (four supports of the central cell, clamped centre)
    np.testing.assert_allclose(r["normal_forces"].sum(axis=1), sc.load_N, rtol=1e-12)
    # the actuators exert eq. 9: u = −K (v − v̄) on loaded contacts, at the end of each step
    loaded = r["normal_forces"][1:] > 0
    np.testing.assert_allclose(r["tau_applied"][1:][loaded], (-sc.K * (r["v_actuator"] - r["v_bar_actuator"]))[1:][loaded], atol=1e-9)
    # friction dissipates (eq. 2), and the pose error has come down from |q(0)| = 3.76
    assert np.all(np.diff(r["dissipation"][:, 0]) >= -1e-12)
    assert r["q_norm"][-1, 0] < r["q_norm"][0, 0]
    assert np.all(np.isfinite(r["q"]))


def test_claim_names_and_figure_on_the_short_run(short_run):
    sc, r = short_run
    from forcecontrol.scenarios import murphey as mod

    claims = sc.claims(r, {})
    assert [c.name for c in claims] == [mod.CONVERGE, mod.FALL, mod.ALIKE, mod.TRACK, mod.SIGMA, mod.REACH]
    assert {w.claim for w in sc.witnesses} <= {c.name for c in claims}
    figs = sc.figures(r, {})
    assert set(figs) == {"fig6"} and len(figs["fig6"].axes) >= 4
    import matplotlib.pyplot as plt

    plt.close(figs["fig6"])


def test_sigma_agreement_counts_1_3_as_one_when_the_turning_input_is_below_the_floor():
    """σ = 1 and 3 differ only in the turning input's sign: with |ū(−1,1)| T below √E_0 / 2
    they are one state; above it they are not."""
    sc = MurpheyActuatorArray()
    n = 60
    t = np.arange(n) * 0.1
    for turn, expect in ((1e-3, 1.0), (0.5, 0.0)):
        cols = {"sigma_true": Column(np.full((n, 1), 1.0), "1", ("sigma",)),
                "u_bar": Column(np.tile([0.3, turn], (n, 1)), "m/s", ("a", "b"))}
        r = Result(t=t, columns=cols, metadata={"estimator_samples": {"t": t.tolist(), "sigma_hat": [3] * n}})
        a = sc._sigma_agreement(r)
        assert a["samples"] == int(np.sum(t >= 4.0)) and a["fraction"] == expect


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
        MurpheyActuatorArray(log_period_s=0.015)
    with pytest.raises(ConfigError, match="model: expected one of"):
        MurpheyActuatorArray(model="kinematic")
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
    weight = MurpheyActuatorArray().chip()  # the load W = 9.81 N, shared by pose
    N = weight.normal_forces([-0.7, 0.3, 1.0])
    assert N.sum() == pytest.approx(9.81) and np.ptp(N) > 1.0
    # and the simulation bounds the friction with it, and reaches the bound (sliding contacts)
    short = replace(sc, friction="coulomb", mass=1.0, inertia=5.0, K=10.0, time_step_s=0.001, log_period_s=0.01,
                    sim=replace(sc.sim, duration=0.5))
    r = short.simulate()
    f = np.abs(r["friction_lateral"])
    assert np.all(f <= sc.mu_d * 1.5 * (1 + 1e-9))
    assert f.max() == pytest.approx(sc.mu_d * 1.5, rel=1e-6)



def test_the_fall_claims_read_the_runs_last_third_not_its_last_instant():
    """A pose error that passes close to zero at the run's end after wandering away in the
    last third: the claims' measure is the largest |x| over the last third (t ≥ 8 s of 12 s)."""
    from forcecontrol.scenarios.murphey.claims import late_peak

    t = np.linspace(0.0, 12.0, 1201)
    x = np.where((t > 9.0) & (t < 11.0), -1.0, 0.01)  # away over 9-11 s, back at the end
    x[t < 8.0] = 50.0  # before the last third: not read
    assert late_peak(t, x) == 1.0
    assert late_peak(t, np.where(t < 8.0 - 1e-9, 5.0, 0.25)) == 0.25


def test_the_dead_band_is_per_law_and_the_reasons_are_computed_from_the_scenario():
    """μ_s W/(4√2 K) for stiction, μ_d W/(4√2 K) for Coulomb and Coulomb + viscous (their stick
    set is ±μ_d N); θ parks below band/k, k = λ/2. The reasons follow the scenario's numbers."""
    from forcecontrol.scenarios.murphey import claims as c

    sc = MurpheyActuatorArray()
    assert c.dead_band(sc, "coulomb") == pytest.approx(0.173, abs=5e-4)
    assert c.dead_band(sc, "coulomb_viscous") == pytest.approx(0.173, abs=5e-4)
    assert c.dead_band(sc, "stiction") == pytest.approx(0.191, abs=5e-4)
    why = c.reasons(sc, ["coulomb_viscous", "coulomb", "stiction"])
    assert "0.173, 0.173, 0.191 m/s" in why[c.CONVERGE] and "0.35, 0.35, 0.38 rad" in why[c.CONVERGE]
    stiff = c.reasons(replace(sc, K=1000.0), ["coulomb"])
    assert "0.002 m/s" in stiff[c.FALL] and "K = 1000" in stiff[c.FALL]


def test_stiction_is_fig_2c_coulomb_viscous_stiction():
    """Fig. 2(c): F_v v ± μ_d N sliding, the stick set ±μ_s N (the viscous part of Fig. 2(b))."""
    sc = MurpheyActuatorArray(friction="stiction")
    law = sc.friction_law()
    assert (law.mu, law.mu_s, law.F_v) == (sc.mu_d, sc.mu_s, sc.viscous_F_v)
    assert replace(sc, friction="coulomb").friction_law().F_v == 0.0


def test_tracking_reads_the_loaded_actuator_between_command_steps():
    """The tracking measure skips samples where actuator (1,1) is unloaded and the 3 lags
    m/(2K) after a command step; the median of the rest is the offset."""
    from forcecontrol.scenarios.murphey.claims import tracking_error

    sc = MurpheyActuatorArray()  # lag m/(2K) = 0.05 s: 0.15 s skipped after a step
    t = np.round(np.arange(0, 2.0, 0.01), 10)
    v_bar = np.where(t < 1.0, 1.0, -1.0)  # one step at t = 1 s
    v = v_bar - 0.25  # the friction offset
    v[(t >= 1.0) & (t < 1.15)] = 1.0  # the lag after the step: not read
    N = np.full(t.size, 2.45)
    N[t < 0.3] = 0.0  # unloaded, its velocity far off: not read
    v[t < 0.3] = 9.0

    def col(x):
        return Column(np.tile(x[:, None], (1, 4)), "m/s", ("a", "b", "c", "d"))

    r = Result(t=t, columns={"v_actuator": col(v), "v_bar_actuator": col(v_bar), "normal_forces": col(N)}, metadata={})
    e = tracking_error(sc, r)
    assert e["median"] == pytest.approx(0.25) and e["p90"] == pytest.approx(0.25)
    assert e["share_read"] == pytest.approx((t.size - 30 - 16) / t.size, abs=0.011)


def test_alike_is_the_envelopes_alone_and_its_witness_parts_the_laws():
    """"Qualitatively similar" is read from the |q|(t) envelopes alone (performing well is the
    |q| and strict-convergence claims'); its witness makes two laws far from the third, and
    expects the claim to fail."""
    from forcecontrol.scenarios.murphey import claims as c

    sc = MurpheyActuatorArray()
    t = np.arange(0.0, 12.0, 0.01)
    # a viscous contact at F_v = 3K slides at K/(K + F_v) = 1/4 of its command: |q| ∝ e^(−t/8)
    # against e^(−t/2), apart by 0.47 |q(0)| at the widest, beyond the quarter
    apart = float(np.max(np.exp(-t / 8) - np.exp(-t / 2)))
    assert apart == pytest.approx(0.47, abs=0.01) and apart > c.ALIKE_TOL
    (w,) = [w for w in c.WITNESSES if w.claim == c.ALIKE]
    assert w.expect == "fails" and w.overrides["viscous_F_v"] == 3 * sc.K
    # the claim on one law alone has no pair to part: its value carries no "performs well" part
    r = replace(sc, sim=replace(sc.sim, duration=0.2)).simulate()
    (alike,) = [cl for cl in sc.claims(r, {}) if cl.name == c.ALIKE]
    assert alike.status == "reproduced" and "performs well" not in str(alike.value)

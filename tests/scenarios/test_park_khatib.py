"""Park & Khatib 2005 scenarios on the PUMA 560 (§IV): the paper's numbers, the settling-time
measure against a closed form, the near-rigid margin against the simulated robot, the fields
validated, and a torque-scale error taken up by the AOB's p.

Each scenario's claims and their witnesses are run by tests/scenarios/test_witnesses.py
(the claims' statuses on the scenario's own run, and each witness's perturbation)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcecontrol.analysis.step_metrics import step_settling_time
from forcecontrol.control.safety import SafetyLayer
from forcecontrol.errors import ConfigError, SimulationDiverged
from forcecontrol.scenarios.base import get_scenario, scenario_names
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.scenarios.park_khatib import CONTACTS
from forcecontrol.scenarios.park_khatib.claims import NEAR_RIGID_FACTOR, STICTION_CLAIM
from forcecontrol.sim import simulate

NAMES = ("park-khatib-static", "park-khatib-moving", "park-khatib-nullspace")


def test_registered_with_the_papers_numbers():
    assert set(NAMES) <= set(scenario_names())
    sc = get_scenario("park-khatib-static")
    assert sc.sim.control_rate_hz == 500.0 and sc.delay_samples == 3 and sc.noise_window == 50
    assert sc.Q == 1e-3 and sc.P0 == 1e-3 and sc.settling_time_s == 0.23
    assert sc.stiffness_estimates_N_per_m == (6000.0, 6000.0, 3000.0)
    d = sc.design("board")
    assert d.k_s == 3000.0 and d.n_states == 6  # force, its rate, 3 delayed inputs, p (§IV-A)
    mv = get_scenario("park-khatib-moving")
    assert mv.step_force_N == 15.0 and mv.initial_force_N == 5.0  # "step commands from 5 to 15 N" (§IV-C)


def test_no_threshold_is_a_field():
    """Thresholds are constants of the claims (park_khatib.claims), not overridable fields."""
    removed = {"settling_tolerance", "coupling_exact_max", "recovered_band", "end_window_s", "friction_band_fraction",
               "first_stated_band", "rejected_after_s", "rejected_band_N", "state_feedback_ratio_min",
               "consistent_band", "disturbed_min"}
    for name in NAMES:
        fields = get_scenario(name).as_data()
        assert not removed & set(fields), name
        assert not [k for k in fields if "band" in k or "tolerance" in k], name


def test_step_settling_time_against_a_first_order_closed_form():
    """f = f_1 − Δ e^{−(t − t_s)/τ}: it enters the 2 % band for good at τ ln 50."""
    tau, t_s = 0.05, 0.1
    t = np.arange(0.0, 1.0, 1e-4)
    f = np.where(t < t_s, 5.0, 15.0 - 10.0 * np.exp(-(t - t_s) / tau))
    assert step_settling_time(t, f, t_s, 5.0, 15.0) == pytest.approx(tau * np.log(50.0), abs=2e-4)
    assert step_settling_time(t, f, t_s, 5.0, 15.0, t_end=0.4) == pytest.approx(tau * np.log(50.0), abs=2e-4)
    assert step_settling_time(t, f, t_s, 5.0, 15.0, t_end=0.29) == float("inf")  # not yet settled at 0.29 s
    assert step_settling_time(t, f, t_s, 5.0, 15.0, band=0.05) == pytest.approx(tau * np.log(20.0), abs=2e-4)
    with pytest.raises(ConfigError, match="f_after"):
        step_settling_time(t, f, t_s, 5.0, 5.0)
    with pytest.raises(ConfigError, match="band"):
        step_settling_time(t, f, t_s, 5.0, 15.0, band=0.0)


def test_the_near_rigid_margin_is_the_robots():
    """The claim's largest stable stiffness (gain margin × k̂ of the linear loop) holds on the
    simulated robot: the static run settles at 1.5 k̂ (inside 1.93 k̂) and diverges at 3 k̂,
    and the near-rigid contacts (10 k̂) are far beyond it."""
    sc = get_scenario("park-khatib-static")
    stable = sc.largest_stable_stiffness()
    for c in CONTACTS:
        assert 1.5 * sc.estimate(c) < stable[c] < 3.0 * sc.estimate(c) < NEAR_RIGID_FACTOR * sc.estimate(c)
    # the linear loop's instability, on an ideal robot (actuators and the controller's safety
    # layer unlimited): the PUMA's peak torques would hold it in a bounded oscillation at its
    # torque limits instead
    setup = apply_overrides(sc, {"stiffness_factor": (3.0, 3.0, 3.0)}).build()
    setup.actuators = replace(setup.actuators, tau_limits=None)
    setup.controller.safety = SafetyLayer.disabled()
    with pytest.raises(SimulationDiverged):
        simulate(setup)


def test_each_step_window_runs_to_the_next_step_and_the_last_to_the_runs_end():
    sc = get_scenario("park-khatib-static")
    assert sc.step_windows() == {"link": (0.1, 1.1), "table": (1.1, 2.1), "board": (2.1, sc.sim.duration)}
    assert sc.sim.duration - 2.1 == pytest.approx(2.0)
    short = replace(sc, stepped=("table",), sim=replace(sc.sim, duration=1.5))
    assert short.step_windows() == {"table": (0.1, 1.5)}


def test_the_boards_late_settling_is_measured_in_its_whole_window_on_another_seed():
    """With the mismatches the board's settling time depends on the sensor noise's seed
    (0.86-1.51 s over seeds 0-99): on seed 2 it settles after 1 s, which its window (to the
    run's end, 2 s) holds; the same run cut to a 1 s window for the board measures inf there
    and the claim fails (as it did for 23 of those seeds)."""
    name = "with the paper's mismatches the stepped contact settles later than designed"
    sc = replace(get_scenario("park-khatib-static"), seed=2)
    claim = next(c for c in sc.claims(sc.simulate(), {}) if c.name == name)
    assert claim.holds, claim.value
    assert 1.0 < claim.value["board"] < 2.0
    cut = replace(sc, sim=replace(sc.sim, duration=3.1))
    claim = next(c for c in cut.claims(cut.simulate(), {}) if c.name == name)
    assert not claim.holds and claim.value["board"] == float("inf")


@pytest.mark.parametrize("seed, ratio", [(1, 1.37), (2, 1.03)])
def test_the_stiction_claim_deviates_at_the_ends_of_its_quoted_seed_range(seed, ratio):
    """The stiction deviation's reason quotes the stiction's share over the sensor noise's
    seeds 0-39 (docs/scenarios/park-khatib-moving.md, the study park-khatib-moving-stiction-seeds):
    its ends, seed 1 (every contact lightly loaded along its surface when the turn begins) and
    seed 2, are the ratios quoted, and the claim deviates on both."""
    sc = replace(get_scenario("park-khatib-moving"), seed=seed)
    run = sc.run()
    claim = next(c for c in run.claims if c.name == STICTION_CLAIM)
    assert claim.status == "deviates", claim.value
    assert claim.value["ratio"] == pytest.approx(ratio, abs=0.005)
    assert "3-37 % over seeds 0-39" in claim.reason


@pytest.mark.parametrize("field, value, match", [
    ("loop", "pid", "loop"),
    ("projector", "orthogonal", "projector"),
    ("noise_variance_from", "median", "noise_variance_from"),
    ("stiffness_factor", (1.0, -1.0, 1.0), "stiffness_factor"),
    ("stiffness_estimates_N_per_m", (6000.0, 6000.0), "stiffness_estimates_N_per_m"),
    ("delay_samples", 1.5, "delay_samples"),
    ("K_2", -1.0, "K_2"),
    ("settling_time_s", 0.005, "settling_time"),
    ("friction_mu_s", 0.1, "friction_mu_s"),
    ("step_force_N", 5.0, "step_force_N"),
    ("step_spacing_s", 0.2, "step_spacing_s"),
    ("sim.duration", 1.0, "sim.duration"),
    ("table_normal", (0.0, 0.0, 0.0), "table_normal"),
    ("stepped", ("link", "link"), "stepped"),
    ("stepped", ("wall",), "stepped"),
    ("stepped", (), "stepped"),
])
def test_static_fields_are_validated(field, value, match):
    overrides = {field: value}
    if field == "friction_mu_s":
        overrides["friction_mu_d"] = 0.2
    with pytest.raises(ConfigError, match=match):
        apply_overrides(get_scenario("park-khatib-static"), overrides)


def test_moving_fields_are_validated():
    with pytest.raises(ConfigError, match="turn_start_s"):
        apply_overrides(get_scenario("park-khatib-moving"), {"turn_start_s": 0.2})
    with pytest.raises(ConfigError, match="sim.duration"):
        apply_overrides(get_scenario("park-khatib-moving"), {"sim.duration": 1.5})
    with pytest.raises(ConfigError, match="sim.duration"):
        apply_overrides(get_scenario("park-khatib-moving"), {"sim.duration": 2.15})  # no room for the last 100 ms
    for name in ("park-khatib-moving", "park-khatib-nullspace"):
        with pytest.raises(ConfigError, match="turn_angle_rad"):
            apply_overrides(get_scenario(name), {"turn_angle_rad": 0.0})


def _late_bias_N(sc, torque_scale):
    """Mean force error [N] of each contact over the last 0.2 s of the run with the joints
    delivering ``torque_scale`` × the commanded torque."""
    setup = sc.build()
    setup.actuators = replace(setup.actuators, torque_scale=torque_scale)
    r = simulate(setup)
    f, f_d = sc.forces(r), sc.set_points(r.t)
    late = r.t > r.t[-1] - 0.2
    return {c: float(np.mean(f[c][late] - f_d[c][late])) for c in CONTACTS}


def test_a_torque_scale_error_is_taken_to_zero_by_the_aob_and_not_by_plain_state_feedback():
    """§III-A: "it is not certain how accurately the input torque command is applied": a 20 %
    torque-scale error, a constant disturbance on each contact's unit mass (eq. 13's gravity
    and force feed-forward are scaled too). The input-error state p absorbs it; plain state
    feedback (same poles, same estimator) is left off by more than 5 N at 0.8. Exact model and
    stiffness; the paper's R_k."""
    exact = replace(get_scenario("park-khatib-static"), stiffness_factor=(1.0, 1.0, 1.0), model_inertia_scale=1.0)
    bias = _late_bias_N(exact, 0.8)
    assert max(abs(b) for b in bias.values()) < 0.02, bias  # sensor noise σ = 0.05 N
    plain = replace(exact, loop="state-feedback")
    assert min(abs(b) for b in _late_bias_N(plain, 0.8).values()) > 5.0


def test_the_stability_map_boundaries_are_the_exact_margins():
    """The map's upper and lower boundaries on each row (closed-loop poles over the grid,
    bisected) are k̂ times the gain margin and the gain reduction margin of the same loop at
    k̂ (analysis.linear_models.loop_margins, from the loop's polynomials: an independent
    computation), to the bisection's resolution; the upper one falls as the delay grows."""
    from forcecontrol.analysis.linear_models import loop_margins
    from forcecontrol.analysis.stability_map import BOUNDARY_BISECTIONS
    from forcecontrol.scenarios.park_khatib.figures import MAP_CONTACT, stability_map

    sc = get_scenario("park-khatib-static")
    m = stability_map(sc)
    k_hat = sc.estimate(MAP_CONTACT)
    cell = np.log(m.stiffness[1] / m.stiffness[0])
    for d in (0, 3, 5):
        margins = loop_margins(sc.force_loop(MAP_CONTACT, k_hat, delay_samples=d))
        assert np.log(m.boundary_at(d)) == pytest.approx(np.log(k_hat * margins.gain_margin),
                                                         abs=cell / 2 ** BOUNDARY_BISECTIONS)
        i = list(m.second).index(d)
        assert np.log(m.lower_boundary[i]) == pytest.approx(np.log(k_hat * margins.gain_reduction_margin),
                                                            abs=cell / 2 ** BOUNDARY_BISECTIONS)
    assert np.all(np.diff(m.boundary) < 0.0)
    assert np.log(m.operating_margins.gain_margin * sc.true_stiffness(MAP_CONTACT)) == pytest.approx(
        np.log(m.boundary_at(sc.delay_samples)), abs=cell / 2 ** BOUNDARY_BISECTIONS)


def test_the_stability_map_agrees_with_simulation():
    """At the points the figure marks (0.8 and 1.25 × the upper boundary on the one-sample
    row), the static scenario, the first contact stepped alone and the others exact, settles
    where the map says stable and its force oscillation grows where it says unstable (0.45 s;
    R_k from differences, which stays near the map's R = σ²; an ideal robot, as in
    test_the_near_rigid_margin_is_the_robots)."""
    from forcecontrol.analysis.stability_map import oscillation_growth
    from forcecontrol.scenarios.park_khatib.figures import MAP_CONTACT, map_check_points, stability_map

    sc = get_scenario("park-khatib-static")
    m = stability_map(sc)
    points = map_check_points(sc, m)
    assert [m.stable_at(pt.k, pt.p) for pt in points] == [True, False]
    for pt in points:
        run = apply_overrides(sc, {"delay_samples": int(pt.p), "stiffness_factor": (pt.k / sc.estimate(MAP_CONTACT), 1.0, 1.0),
                                   "stepped": (MAP_CONTACT,), "noise_variance_from": "differences",
                                   "step_spacing_s": 0.3, "sim.duration": 0.45})
        setup = run.build()
        setup.actuators = replace(setup.actuators, tau_limits=None)
        setup.controller.safety = SafetyLayer.disabled()
        try:
            r = simulate(setup)
            growth = oscillation_growth(r.t, run.forces(r)[MAP_CONTACT], run.first_step_s + 0.02)
        except SimulationDiverged:
            growth = float("inf")
        assert (growth < 1.0) == m.stable_at(pt.k, pt.p), (pt, growth)


def test_the_link_contacts_normal_is_the_planes_and_holds_a_faster_turn_consistent():
    """Dynamic consistency (eq. 10) has no speed limit: with the exact model a turn three times
    the paper's (0.9 rad in 0.8 s) keeps every force within the 1 % band. Link 3 turns by
    about 12° on the way; its contact's normal in the controller is the plane's own, fixed in
    W, as in the plant. With the normal fixed to the link instead (the controller's model then
    no longer the plant's) the link's force is 1.5 N off."""
    sc = replace(get_scenario("park-khatib-nullspace"), turn_angle_rad=0.9)
    geometry = sc.geometry()
    link_space = geometry["spaces"][0]
    assert link_space.expressed_in == "world"
    np.testing.assert_allclose(link_space.normals[0], geometry["normals"]["link"], rtol=0, atol=1e-15)
    peak = sc.measure(sc.simulate())["peak_error_N"]
    assert max(peak.values()) <= 0.01 * sc.initial_force_N, peak

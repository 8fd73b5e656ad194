"""Ohkami et al. 1996 scenarios: the analytic facts of Table 1 (API checks), the figures, the
eq. 9 stability verdicts against the simulator, and the parameters' validation. The claims
themselves and their witnesses run in tests/scenarios/test_witnesses.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcecontrol.analysis.disturbance import (
    low_frequency_slope_db_per_decade,
    ramp_steady_state_force_error,
)
from forcecontrol.control.safety import SafetyLayer
from forcecontrol.errors import ConfigError, SimulationDiverged
from forcecontrol.scenarios import apply_overrides, get_scenario
from forcecontrol.sim import simulate
from forcecontrol.scenarios.ohkami.claims import (
    EQ9_READINGS,
    RIGID_BAND_RAD_PER_S,
    bode_response,
    eq9_reading,
    eq9_reading_max_pole,
)

# --- ohkami-bode: Table 1 as formulas (§3) ---------------------------------------------------


@pytest.fixture(scope="module")
def bode():
    return get_scenario("ohkami-bode")


def test_table_1_dc_gain_is_zero_and_the_asymptote_is_k_e(bode):
    k_e = bode.testbed.k_e
    for label, _, _, tf in bode._all():
        assert abs(complex(tf(1e-7j))) <= 1e-6 * k_e, label
        assert abs(complex(tf(1e9j))) == pytest.approx(k_e, rel=1e-3), label


def test_table_1_low_frequency_slopes(bode):
    """+20 dB/decade for P and PD (type I), +40 for PI (type II: the extra zero at s = 0)."""
    for label, kind, _, tf in bode._all():
        assert low_frequency_slope_db_per_decade(tf) == pytest.approx(40.0 if kind == "PI" else 20.0, abs=0.5), label


def test_the_pd_resonant_peak_falls_as_k_d_rises(bode):
    w = np.logspace(0, 5, 4000)
    peaks = [np.max(np.abs(bode._tf("PD", K_f=bode.K_f, K_d=k)(1j * w))) for k in bode.K_d_values]
    assert bool(np.all(np.diff(peaks) < 0)), peaks


def test_the_ramp_by_the_final_value_theorem(bode):
    """PI (type II) leaves no steady force error to a ramp; P (type I) leaves b·rate/(1 + K_f)."""
    rate, tb = 0.01, bode.testbed
    assert ramp_steady_state_force_error(bode.table1("PI"), rate) == 0.0
    assert ramp_steady_state_force_error(bode.table1("P"), rate) == pytest.approx(tb.b * rate / (1 + bode.K_f), rel=1e-9)


def test_fig_1_the_tip_follows_the_surface_over_the_band_and_not_up_to_the_resonance(bode):
    def T(w):
        return 1.0 - bode.table1("P")(1j * w) / bode.testbed.k_e  # the tip's motion over the surface's

    band = np.logspace(*np.log10(RIGID_BAND_RAD_PER_S), 50)
    assert np.max(np.abs(np.abs(T(band)) - 1.0)) <= 0.01 and np.max(np.abs(np.angle(T(band)))) <= np.radians(1.0)
    near = np.logspace(1, np.log10(600.0), 50)
    assert np.max(np.abs(np.abs(T(near)) - 1.0)) > 0.1


def test_the_frequency_fit_recovers_a_known_response(bode):
    """bode_response on a synthetic force F = Σ |H| A sin(ωt + ∠H) + const returns H."""

    class Result:  # the two things bode_response reads: t and the contact force
        def __init__(self, t, columns):
            self.t, self._columns = t, columns

        def __getitem__(self, name):
            return self._columns[name]

    t = np.arange(0.0, bode.sim.duration, 1e-4)
    H = np.array([100.0 * np.exp(0.3j), 2e3 * np.exp(-1j), 5e4 * np.exp(2j), 2e4, 1.8e4 * np.exp(-0.1j)])
    F = 7.0 + sum(abs(h) * bode.amplitude_m * np.sin(w * t + np.angle(h)) for h, w in zip(H, bode.omegas_rad_per_s))
    r = Result(t, {"h_true_surface": np.column_stack([F, 0 * F, 0 * F, 0 * F, 0 * F, 0 * F])})
    assert np.allclose(bode_response(bode, r), H, rtol=1e-9)


def test_the_frequency_fit_takes_out_the_loops_transients(bode):
    """The same synthetic force plus the transients of a slow real mode (−6.7 rad/s, PI's
    integral) and a lightly damped pair (−25 ± 587j, P's contact mode sampled at 2 kHz): with
    the modes in the basis the fit returns H; without them the slow mode leaks into the lowest
    sine and the pair into the resonance's."""

    class Result:
        def __init__(self, t, columns):
            self.t, self._columns = t, columns

        def __getitem__(self, name):
            return self._columns[name]

    t = np.arange(0.0, bode.sim.duration, 1e-4)
    H = np.array([100.0 * np.exp(0.3j), 2e3 * np.exp(-1j), 5e4 * np.exp(2j), 2e4, 1.8e4 * np.exp(-0.1j)])
    modes = np.array([-6.7 + 0j, -25.0 + 587.0j, -25.0 - 587.0j, -5e4 + 0j])  # the last decayed at once
    F = 7.0 + sum(abs(h) * bode.amplitude_m * np.sin(w * t + np.angle(h)) for h, w in zip(H, bode.omegas_rad_per_s))
    F = F + 0.5 * np.exp(-6.7 * t) + 2.0 * np.exp(-25.0 * t) * np.cos(587.0 * t + 0.4)
    r = Result(t, {"h_true_surface": np.column_stack([F, 0 * F, 0 * F, 0 * F, 0 * F, 0 * F])})
    assert np.allclose(bode_response(bode, r, None, modes), H, rtol=1e-8)
    assert np.max(np.abs(bode_response(bode, r) - H) / np.abs(H)) > 0.01


def test_bode_figures_show_the_simulated_points():
    sc = apply_overrides(get_scenario("ohkami-bode"), {"sim.control_rate_hz": 1000.0})
    run = sc.run()
    figs = sc.figures(run.result, run.companions)
    assert set(figs) == {"bode_P", "bode_PI", "bode_PD", "tip_transfer", "stability_maps"}
    for kind in ("P", "PI", "PD"):
        markers = [line for line in figs[f"bode_{kind}"].axes[0].lines if line.get_marker() == "o"]
        assert len(markers) == 1 and len(markers[0].get_xdata()) == len(sc.omegas_rad_per_s), kind


# --- ohkami-2link-lqr --------------------------------------------------------------------------


def test_the_lqr_design_is_stable():
    _, design = get_scenario("ohkami-2link-lqr")._design
    # the exosystem's two modes sit at −1e-4 (the vanishing discount); all others well left
    real = np.sort(design["poles"].real)
    assert np.all(real[:-2] < -1.0) and np.allclose(real[-2:], -1e-4)


def test_the_lqr_design_is_on_the_constraint_and_does_not_depend_on_the_control_rate():
    """The design's state is the motion on the constraint (ξ = Tᵀ δq, ξ̇ = Tᵀ δq̇): its poles are
    the motion's 2(n − 1), z's and the exosystem's. Simulated, the moving wall's force error is
    the same at 1 and 2 kHz, and small. A
    design that took the plant's constraint stabilisation (ω_b = 0.2/Δt) for dynamics grew
    its gains with the rate squared and let the force error grow with it: 0.27 N at 1 kHz,
    6.8 N at 2 kHz."""
    from dataclasses import replace as _replace

    sc = get_scenario("ohkami-2link-lqr")
    _, design = sc._design
    K, T = design["K"], design["T"]
    assert K.shape == (2, 7) and T.shape == (2, 1) and design["poles"].shape == (5,)
    errors = []
    for rate in (1000.0, 2000.0):
        setup = _replace(sc, disturbance=True, sim=_replace(sc.sim, control_rate_hz=rate)).build()
        setup.duration = 3.0  # the scenario's own runs are 7 s (its claims read after 3 s)
        result = simulate(setup)
        late = result.t >= 2.0
        errors.append(float(np.max(np.abs(-result["h_true_wall"][late, 0] - sc.lam0))))
    assert max(errors) < 0.02 * sc.lam0, errors
    assert abs(errors[0] - errors[1]) < 0.2 * max(errors), errors


# --- ohkami-nonlinear-feedback (§4, eqs 8-10, Fig. 8) ------------------------------------------


def test_the_contact_force_model_of_eq_8_is_the_plants():
    """F = b_τ τ + ξ(q, q̇, s̈) (eqs 2–8) against the plant's constraint force, at random
    states on a moving plate."""
    from forcecontrol.control.constrained_link import DisturbanceFeedbackForceControl
    from forcecontrol.environments import PlaneConstraint
    from forcecontrol.profiles import Sine
    from forcecontrol.robots import ohkami_testbed
    from forcecontrol.sim import Plant

    n = np.array([0.0, 1.0, 0.0])
    motion = Sine(0.05, 1.0)
    ctrl = DisturbanceFeedbackForceControl(ohkami_testbed(), "tip", normal=n, K_p=0.3, K_i=2.0)
    plant = Plant(ohkami_testbed(), constraints=[PlaneConstraint("plate", "tip", n, motion=motion)])
    plant.set_step(1e-3)
    rng = np.random.default_rng(4)
    for t in rng.uniform(0.0, 1.0, 5):
        s, sd, sdd = motion(t)
        q = np.array([np.arcsin(s / 0.23)])
        qd = np.array([sd / (0.23 * np.cos(q[0]))])
        tau = rng.normal(0.0, 1.0, 1)
        F_plant = float(n @ plant.evaluate(q, qd, t, tau).constraint_wrenches[0, :3])
        b_tau, xi = ctrl.force_model(q, qd, sdd)
        assert b_tau * tau[0] + xi == pytest.approx(F_plant, rel=1e-9, abs=1e-12)


def test_fig_8_force_and_torque_of_both_laws():
    sc = apply_overrides(get_scenario("ohkami-nonlinear-feedback"), {"sim.duration": 2.1, "sim.control_rate_hz": 500.0})
    run = sc.run()
    fig = sc.figures(run.result, run.companions)["fig8"]
    force, torque = fig.axes
    assert len(force.lines) == 3 and len(torque.lines) == 2  # two laws (+ F_d) on each


# --- ohkami-experiment (§5, Fig. 10) -----------------------------------------------------------


@pytest.fixture(scope="module")
def experiment_run():
    sc = get_scenario("ohkami-experiment")
    return apply_overrides(sc, dict(type(sc).witness_base)).run()


def test_fig10_is_drawn(experiment_run):
    figs = experiment_run.scenario.figures(experiment_run.result, experiment_run.companions)
    assert set(figs) == {"fig10"} and len(figs["fig10"].axes) == 4


def test_the_experiment_claims_fail_on_the_wrong_runs(experiment_run):
    """Handed the literal K_i = 0.05 s⁻¹ run as "PI", the type-II claim fails; handed the
    filtered run as the unfiltered one, the degradation claim does; PI as eq. 9, the spikes'."""
    run, sc = experiment_run, experiment_run.scenario

    def claim(companions, words):
        return next(c for c in sc.claims(run.result, companions) if words in c.name)

    assert claim(dict(run.companions, PI=run.companions["PI, K_i per second"]), "type II").failed
    assert claim(dict(run.companions, nonlinear=run.companions["nonlinear, filtered accelerometer"]),
                 "gives much of that back").failed
    assert claim(dict(run.companions, nonlinear=run.companions["PI"]), "cuts the spikes").failed


def test_the_compliant_runs_follow_the_linear_loop_of_table_1(experiment_run):
    """The simulated compliant testbed (plant integration, sampled controller, lagged
    actuator, filtered sensor) against python-control's response of F/X_e to the same
    plate motion: after the start's transient the force errors agree to 2 % of their range
    (the 1 kHz sampled loop departs most from the continuous one at the 340 rad/s contact mode)."""
    import control as ct

    from forcecontrol.analysis.compliant_loop import compliant_disturbance_loop

    sc = experiment_run.scenario
    for name, K_i in (("P, compliant", 0.0), ("PI, compliant", sc.K_i_per_second)):
        r = experiment_run.companions[name]
        tf = compliant_disturbance_loop(sc.testbed, K_f=sc.K_f, K_i=K_i, force_cutoff_hz=sc.force_cutoff_hz)
        x_e = np.array([sc.plate_motion(t)[0] for t in r.t]) - sc.plate_motion(0.0)[0]
        F_lin = ct.forced_response(tf, r.t, x_e).outputs
        e_sim = r["h_true_plate"][:, 0] - sc.desired_force_N
        late = r.t >= sc.plate_start_s + 0.5
        assert np.max(np.abs(e_sim - F_lin)[late]) <= 0.02 * np.ptp(F_lin), name


#: the reading whose 1 kHz sampled loop is unstable although the continuous loop is stable (−14.6 rad/s)
SAMPLED_UNSTABLE = "link inertia 0.068 kg, no damping, unfiltered"


def _simulated_stable(sc) -> bool:
    """The simulator's verdict: the force stays within 1 N of F_d after the start (stable), or
    the run diverges or its force error grows tenfold from its start (unstable). The linear
    loop's verdict, so on an ideal robot: no torque limits in the actuators or the controller's
    safety layer (which would hold an unstable loop in a bounded oscillation at the limits),
    no joint stops (which would catch the arm away from the plate)."""
    setup = sc.build()
    setup.plant.joint_stops = False
    setup.actuators = replace(setup.actuators, tau_limits=None)
    setup.controller.safety = SafetyLayer.disabled()
    try:
        r = simulate(setup)
    except SimulationDiverged:
        return False
    e = np.abs(r["h_true_plate"][:, 0] - sc.desired_force_N)
    if np.max(e[r.t >= 0.1]) < 1.0:
        return True
    assert np.max(e[r.t >= 1.2]) > 10.0 * max(np.max(e[(r.t >= 0.1) & (r.t < 0.3)]), 1e-3), "neither verdict"
    return False


@pytest.mark.parametrize("rate", [500.0, 2000.0])
def test_k_i_per_sample_is_read_at_its_own_rate_not_the_simulations(rate):
    """K_i per sample is a gain on Σ e_k at K_i_sample_rate_hz (1 kHz): the PI the controller
    runs has the same integral gain per second at every simulated control rate, and a
    different reading rate changes it in proportion."""
    sc = get_scenario("ohkami-experiment")
    pi = replace(sc, control="PI")
    other = apply_overrides(pi, {"sim.control_rate_hz": rate})
    assert other.K_i_per_second == pi.K_i_per_second == pytest.approx(0.05 * 1000.0)
    assert other.build().controller.K_i == pi.build().controller.K_i
    assert apply_overrides(pi, {"K_i_sample_rate_hz": rate}).build().controller.K_i == pytest.approx(0.05 * rate)


@pytest.mark.parametrize("label, mass, cancel, cutoff, stable", EQ9_READINGS, ids=[r[0] for r in EQ9_READINGS])
def test_eq_9_on_the_compliant_contact_the_simulator_agrees_with_the_poles(label, mass, cancel, cutoff, stable):
    """Each reading's verdict from the continuous loop's poles is the 1 kHz simulator's, but
    for the unfiltered link reading: its margin (−14.6 rad/s) does not survive the 1 kHz
    sampling of the accelerometer feedback (the force error grows to the contact's
    separation), and it is stable again at 2 kHz (K_i the same per second)."""
    base = apply_overrides(get_scenario("ohkami-experiment"), {"plate_start_s": 0.2, "sim.duration": 1.4})
    sc = eq9_reading(base, mass, cancel, cutoff)
    assert (eq9_reading_max_pole(sc) < 0.0) == stable
    if label == SAMPLED_UNSTABLE:
        assert not _simulated_stable(sc)
        fast = apply_overrides(sc, {"sim.control_rate_hz": 2000.0})
        assert fast.K_i_per_second == sc.K_i_per_second
        assert _simulated_stable(fast)
    else:
        assert _simulated_stable(sc) == stable


@pytest.mark.parametrize("over, field", [
    ({"control": "PID"}, "control"),
    ({"contact": "soft"}, "contact"),
    ({"plate_blend_s": 1.5}, "plate_blend_s"),
    ({"plate_period_s": -2.0}, "plate_period_s"),
    ({"accelerometer_cutoff_hz": -5.0}, "accelerometer_cutoff_hz"),
    ({"model_error": -1.0}, "model_error"),
    ({"model_mass_kg": 0.0}, "model_mass_kg"),
    ({"K_i": -0.05}, "K_i"),
    ({"K_i_sample_rate_hz": 0.0}, "K_i_sample_rate_hz"),
    ({"K_f": 0.0}, "K_f"),
    ({"sim.duration": 1.0}, "sim.duration"),
])
def test_ohkami_experiment_parameters_are_validated(over, field):
    with pytest.raises(ConfigError, match=rf"^{field}\b"):
        apply_overrides(get_scenario("ohkami-experiment"), over)


@pytest.mark.parametrize("name, over, field", [
    ("ohkami-bode", {"control": "PID"}, "control"),
    ("ohkami-bode", {"omegas_rad_per_s": [10.0, -1.0]}, "omegas_rad_per_s"),
    ("ohkami-bode", {"sim.duration": 0.1}, "sim.duration"),
    ("ohkami-2link-lqr", {"sim.duration": 5.0}, "sim.duration"),
    ("ohkami-nonlinear-feedback", {"accelerometer_cutoff_hz": 0.0}, "accelerometer_cutoff_hz"),
    ("ohkami-nonlinear-feedback", {"sim.duration": 1.5}, "sim.duration"),
    ("ohkami-feedback-robustness", {"delays_ms": [5.0, 10.0]}, "delays_ms"),
    ("ohkami-feedback-robustness", {"inertia_scales": [0.0]}, "inertia_scales"),
    ("ohkami-experiment", {"runs": ["PID"]}, "runs"),
])
def test_other_ohkami_parameters_are_validated(name, over, field):
    with pytest.raises(ConfigError, match=rf"^{field}\b"):
        apply_overrides(get_scenario(name), over)


# --- ohkami-bode's stability maps ---------------------------------------------------------------


def test_the_k_f_map_boundary_is_the_routh_condition():
    """The K_f map (P with Table 3's actuator lag) against the Routh condition in closed form,
    (b + aJ)(ab + k_e) > aJ k_e (1 + K_f): the boundary on every row where it lies inside the
    grid, within the bisection's resolution, and every grid cell on its side; the ideal
    actuator's loop (Table 1's J s² + b s + k_e (1 + K_f)) stable everywhere on the grid."""
    from forcecontrol.analysis.stability_map import BOUNDARY_BISECTIONS, closed_loop_stable
    from forcecontrol.scenarios.ohkami.figures import routh_bound_stiffness, stability_maps

    sc = get_scenario("ohkami-bode")
    m = stability_maps(sc, ("K_f",))["K_f"]
    bound = routh_bound_stiffness(sc, m.second)
    inside = (bound > m.stiffness[0]) & (bound < m.stiffness[-1])
    assert inside.sum() >= 10
    cell = np.log(m.stiffness[1] / m.stiffness[0])
    np.testing.assert_allclose(np.log(m.boundary[inside]), np.log(bound[inside]), atol=cell / 2 ** BOUNDARY_BISECTIONS)
    tb = sc.testbed
    a, J, b = tb.actuator_pole, tb.J, tb.b
    K, P = np.meshgrid(m.stiffness, m.second)
    assert np.array_equal(m.stable, (b + a * J) * (a * b + K) > a * J * K * (1.0 + P))
    assert all(closed_loop_stable(sc.p_force_loop(k, K_f, actuator_lag=False))
               for k in m.stiffness[::7] for K_f in m.second[::5])
    assert not m.operating_margins.stable  # the scenario's K_f = 2 on k_e: unstable with the lag


def _ohkami_growth(sc, k_e: float, delay_samples: int, *, actuator_lag: bool) -> float:
    """oscillation_growth of the P loop's contact force, the scenario on a contact of stiffness
    k_e (J, b held) with the surface at rest, started 1 N off the P loop's equilibrium
    F = K_f F_d / (1 + K_f) with the actuators holding its torque; actuators unlimited and no
    safety layer; inf if it diverges."""
    from forcecontrol.analysis.stability_map import oscillation_growth

    run = apply_overrides(sc, {**sc.stiffness_overrides(k_e), "actuator_lag": actuator_lag, "surface_moves": False,
                               "sim.duration": 0.21})
    setup = run.build()
    F_d, K_f = run.preload_N, run.K_f
    F_eq = K_f * F_d / (1.0 + K_f)
    setup.q0 = np.array([(F_eq - F_d + 1.0) / k_e])  # the surface at rest is at −F_d/k_e: F = F_d + k_e x
    setup.tau0 = np.array([K_f * (F_d - F_eq)])
    setup.force_sensors = [replace(s, delay_samples=delay_samples) for s in setup.force_sensors]
    setup.actuators = replace(setup.actuators, tau_limits=None)
    setup.controller.safety = SafetyLayer.disabled()
    try:
        r = simulate(setup)
    except SimulationDiverged:
        return float("inf")
    return oscillation_growth(r.t, r["h_true_surface"][:, 0], 0.02)


@pytest.mark.parametrize("which", ["K_f", "delay"])
def test_the_stability_maps_agree_with_simulation(which):
    """At the points the figures mark (0.8 and 1.25 × the boundary stiffness on the K_f = 2 row
    of the actuator-lag map and the 3-sample row of the delay map), the simulated link (10 kHz,
    0.21 s) settles where the map says stable and its force oscillation grows where it says
    unstable."""
    from forcecontrol.scenarios.ohkami.figures import map_check_points, stability_maps

    sc = get_scenario("ohkami-bode")
    maps = stability_maps(sc, (which,))
    m = maps[which]
    points = map_check_points(sc, maps)[which]
    assert [m.stable_at(pt.k, pt.p) for pt in points] == [True, False]
    for pt in points:
        growth = _ohkami_growth(sc, pt.k, int(pt.p) if which == "delay" else 0, actuator_lag=which == "K_f")
        assert (growth < 1.0) == m.stable_at(pt.k, pt.p), (which, pt, growth)


def test_the_lqr_design_is_an_lqr_on_the_constraint_built_another_way():
    """An independent design of the same LQR: the arm's coordinates on the wall x = s taken as
    the tip's height y and s itself (q = IK(s, y), the 2-link arm's closed form), the
    constrained dynamics solved for (ÿ, λ) from M, τ_bias and J directly (not the plant's
    multiplier), linearised by central differences, the same cost and exosystem. Its gain on
    [δy, δẏ, z, s, ṡ] equals the design's K seen through δq = q_y δy + q_s s (and δq̇ likewise):
    the motion's and z's columns and the wall's (which an error in the disturbance's part of
    the linearisation would move), and so do the closed-loop poles."""
    import scipy.linalg as sla

    from forcecontrol.analysis.constrained import design_plane_constraint_lqr, planar_two_link_ik
    from forcecontrol.robots import ohkami_2link

    sc = get_scenario("ohkami-2link-lqr")
    arm, y0, lam0, w = ohkami_2link(), sc.y0, sc.lam0, 2 * np.pi * sc.wall_freq_hz
    weights, R = (sc.Q_y, sc.Q_lambda, sc.Q_z), sc.R
    design = design_plane_constraint_lqr(arm, "tip", planar_two_link_ik(1.0, 1.0, 0.0, y0), lam0, w,
                                         weights=weights, R=R)
    K, tau0 = design["K"], design["tau0"]

    def q_of(y, s):
        return planar_two_link_ik(1.0, 1.0, s, y)

    h = 1e-6

    def dq(y, s):  # ∂q/∂y, ∂q/∂s
        return (q_of(y + h, s) - q_of(y - h, s)) / (2 * h), (q_of(y, s + h) - q_of(y, s - h)) / (2 * h)

    def reduced(dy, dyd, s, sd, tau):  # (ÿ, λ) on the wall
        y = y0 + dy
        q_y, q_s = dq(y, s)
        qd = q_y * dyd + q_s * sd
        e = 1e-4  # the velocity's own rate along (ẏ, ṡ): d/dt (q_y ẏ + q_s ṡ) at fixed ÿ = s̈ = 0
        plus, minus = dq(y + e * dyd, s + e * sd), dq(y - e * dyd, s - e * sd)
        quad = ((plus[0] - minus[0]) * dyd + (plus[1] - minus[1]) * sd) / (2 * e)
        st = arm.state(q_of(y, s), qd, ["tip"])
        # M (q_y ÿ + q_s s̈ + the velocity terms) + τ_bias = τ + λ Jₓᵀ, λ the wall's multiplier
        A = np.column_stack([st.M @ q_y, -st.frame("tip").J[0]])
        rhs = tau - st.tau_bias - st.M @ (q_s * (-w * w * s) + quad)
        ydd, lam = np.linalg.solve(A, rhs)
        return np.array([ydd, lam])

    eps, base = 1e-6, dict(dy=0.0, dyd=0.0, s=0.0, sd=0.0)

    def column(key=None, du=None):
        a, b = dict(base), dict(base)
        ta, tb = tau0.copy(), tau0.copy()
        if key:
            a[key] += eps
            b[key] -= eps
        if du is not None:
            ta, tb = ta + eps * du, tb - eps * du
        return (reduced(**a, tau=ta) - reduced(**b, tau=tb)) / (2 * eps)

    keys = ("dy", "dyd", "s", "sd")
    cx = {k: column(k) for k in keys}
    cu = [column(du=np.eye(2)[i]) for i in range(2)]
    A, B = np.zeros((5, 5)), np.zeros((5, 2))  # X' = [δy, δẏ, z, s, ṡ]
    A[0, 1], A[3, 4], A[4, 3] = 1.0, 1.0, -w * w
    A[3:, 3:] -= 1e-4 * np.eye(2)  # the design's exosystem_damping
    for j, k in zip((0, 1, 3, 4), keys):
        A[1, j], A[2, j] = cx[k]
    for i in range(2):
        B[1, i], B[2, i] = cu[i]
    C, D = np.zeros((3, 5)), np.zeros((3, 2))  # outputs: δy, δλ, z
    C[0, 0], C[2, 2] = 1.0, 1.0
    C[1] = A[2]
    D[1] = B[2]
    Wm = np.diag(weights)
    Q, N, Rr = C.T @ Wm @ C, C.T @ Wm @ D, R * np.eye(2) + D.T @ Wm @ D
    L = sla.solve_continuous_are(A, B, Q, Rr, s=N)
    K_mine = np.linalg.solve(Rr, B.T @ L + N.T)
    q_y, q_s = dq(y0, 0.0)
    to_design = np.zeros((7, 5))  # [δq, δq̇, z, s, ṡ] of [δy, δẏ, z, s, ṡ]
    to_design[0:2, 0], to_design[0:2, 3], to_design[2:4, 1], to_design[2:4, 4] = q_y, q_s, q_y, q_s
    to_design[4, 2], to_design[5, 3], to_design[6, 4] = 1.0, 1.0, 1.0
    K_seen = K @ to_design
    np.testing.assert_allclose(K_seen[:, :3], K_mine[:, :3], rtol=1e-5, atol=1e-7 * np.abs(K_mine).max())
    np.testing.assert_allclose(K_seen[:, 3:], K_mine[:, 3:], rtol=1e-3, atol=1e-5 * np.abs(K_mine[:, 3:]).max())
    poles = np.sort_complex(np.linalg.eigvals(A - B @ K_seen))
    np.testing.assert_allclose(poles, np.sort_complex(design["poles"]), rtol=1e-5, atol=1e-8)


def test_the_robustness_runs_keep_the_accelerometer_filter():
    """ohkami-feedback-robustness rebuilds its sensors with their delay: the accelerometer's
    low-pass (a field it inherits) must survive that, at every delay (it was dropped, and a
    1 Hz filter changed nothing)."""
    sc = apply_overrides(get_scenario("ohkami-feedback-robustness"), {"accelerometer_cutoff_hz": 5.0})
    for run in (sc, *sc.companions().values()):
        (acc,) = run.build().accelerometers
        assert acc.cutoff_hz == 5.0
    (acc,) = get_scenario("ohkami-feedback-robustness").build().accelerometers
    assert acc.cutoff_hz is None


def test_a_model_inertia_error_adds_its_share_of_pure_pis_error():
    """ohkami-feedback-robustness's loop is linear in its disturbance: the force is
    F = b_τ τ + ξ with nothing between, the law gives (1 + K_p) e + K_i ∫e = ξ̂ − ξ, and a model
    off by δ leaves ξ̂ − ξ = δ ξ more than the exact one. So the error history with the model
    off by δ is the exact model's minus δ times pure PI's (whose ξ̂ is 0), but for δ times what
    the sampled estimate's own error ξ̂ − ξ gives, about |δ| times the exact model's error."""
    base = apply_overrides(get_scenario("ohkami-feedback-robustness"),
                           {"sim.control_rate_hz": 500.0, "sim.duration": 2.5, "delays_ms": [0.0],
                            "inertia_scales": [0.8, 1.2]})

    def error(sc) -> np.ndarray:
        r = simulate(sc.build())
        return r["h_true_plate"][r.t >= 1.0, 1] - sc.desired_force_N

    e_exact, e_pi = error(base), error(replace(base, nonlinear=False))
    rms_exact = float(np.sqrt(np.mean(e_exact ** 2)))
    for delta in (-0.2, 0.2):
        e = error(replace(base, inertia_scale=1.0 + delta))
        assert float(np.sqrt(np.mean(e ** 2))) > 5 * rms_exact  # the model error dominates the exact model's
        residual = float(np.sqrt(np.mean((e - (e_exact - delta * e_pi)) ** 2)))
        assert residual < 2.0 * abs(delta) * rms_exact, (delta, residual, rms_exact)
        wrong_sign = float(np.sqrt(np.mean((e - (e_exact + delta * e_pi)) ** 2)))
        assert wrong_sign > 10 * residual


def test_the_bode_runs_always_simulate_the_p_loops_resonance():
    """The PD-peak claim reads P over PD at the simulated frequency nearest the P loop's
    resonance √(k_e (1 + K_f)/J): one is always within the fit's resolution of it. At the
    defaults 600 rad/s is (the resonance 590 rad/s); at Fig. 4's K_f = 5 (835 rad/s) or a
    lighter link the resonance is added to the surface motion."""
    sc = get_scenario("ohkami-bode")
    assert sc.frequencies_rad_per_s == tuple(sorted(sc.omegas_rad_per_s))
    assert sc.p_resonance_rad_per_s == pytest.approx(590.3, abs=0.1)
    for overrides in ({"K_f": 5.0}, {"omega_n": 681.6}, {"omegas_rad_per_s": [20.0, 10000.0]}):
        s = apply_overrides(sc, overrides)
        w_r = s.p_resonance_rad_per_s
        assert w_r in s.frequencies_rad_per_s and len(s.frequencies_rad_per_s) == len(s.omegas_rad_per_s) + 1
        assert s.surface_motion.omegas_rad_per_s == s.frequencies_rad_per_s
        assert np.shape(s.sampled_table1("P")) == (len(s.frequencies_rad_per_s),)

"""Chiaverini & Sciavicco 1988 scenarios: their set-up, the measurements their claims use,
the hybrid scheme's planned switch and the figures. The claims themselves, on the shortened
runs, and every witness are run by tests/scenarios/test_witnesses.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcecontrol.control import HybridControl
from forcecontrol.errors import ConfigError
from forcecontrol.robots import chiaverini_2link
from forcecontrol.scenarios import apply_overrides, get_scenario
from forcecontrol.scenarios.chiaverini import claims as chi_claims


def test_hybrid_selection_switches_at_the_planned_instant():
    ctrl = HybridControl(chiaverini_2link(), "tip", M_d=1.0, K_p=100.0, K_v=20.0, K_ih=1.0, selection=(0, 1, 1),
                         switch_time=0.7, task_frame=np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    np.testing.assert_array_equal(ctrl.selection_at(0.69), np.eye(2))
    # task x (force) is the base y axis here: the base x axis is position controlled
    np.testing.assert_allclose(ctrl.selection_at(0.7), np.diag([1.0, 0.0]), atol=1e-15)
    with pytest.raises(ConfigError, match="selection"):
        HybridControl(chiaverini_2link(), "tip", M_d=1.0, K_p=1.0, K_v=1.0, K_ih=1.0, selection=(0.5, 1, 1), switch_time=0.0)


def test_the_hybrid_switches_late_by_the_delay_field():
    sc = apply_overrides(get_scenario("chiaverini-event-i"), {"scheme": "hybrid", "hybrid_switch_delay_s": 0.25})
    assert sc.build().controller.switch_time == pytest.approx(sc.line_time_s + 0.25)


def test_the_sensor_bias_lies_along_the_wall_normal():
    """The bias is given in the sensor frame as mounted at q0: rotated to W it is b n."""
    for name in ("chiaverini-equilibrium", "chiaverini-event-ii"):
        sc = apply_overrides(get_scenario(name), {"sensor_bias_N": 1.5})
        R = chiaverini_2link().frame_state(np.asarray(sc.q0), np.zeros(2), "tip").R
        bias = np.asarray(sc.sensor().bias, dtype=float)
        np.testing.assert_allclose(R @ bias[:3], 1.5 * sc.normal(), atol=1e-12)
        np.testing.assert_allclose(bias[3:], 0.0)


def test_the_gain_choice_puts_the_force_loop_above_the_arms_own_mobility():
    """K_f must exceed (M_d Λ⁻¹)_nn for the parallel force loop to resist an impact more
    than the hybrid arm's inertia (docs/scenarios/chiaverini-impact.md); computed here from
    the arm's model along the approach, not from a run."""
    sc = get_scenario("chiaverini-event-iii")
    arm, n = chiaverini_2link(), sc.normal()
    p0 = arm.frame_state(np.asarray(sc.q0), np.zeros(2), "tip").p
    # the tip's joint angles along the line (2-link inverse kinematics, elbow as at q0)
    l1, l2 = arm.lengths
    for s in np.linspace(0.0, sc.line_m, 5):
        x, y = (p0 + s * n)[:2]
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        q2 = np.arccos(c2)
        q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
        q = np.array([q1, q2])
        np.testing.assert_allclose(arm.frame_state(q, np.zeros(2), "tip").p[:2], (p0 + s * n)[:2], atol=1e-9)
        A = arm.state(q, np.zeros(2)).M
        J = arm.frame_state(q, np.zeros(2), "tip").J[:3]
        mobility = sc.M_d * n @ J @ np.linalg.solve(A, J.T) @ n
        assert 2.0 < mobility < sc.K_f, (s, mobility)


def test_the_impact_peak_is_the_largest_force_over_the_compression():
    t = np.linspace(0.0, 1.0, 11)
    f = np.array([0.0, 0.0, 0.0, 3.0, 5.0, 4.0, 6.0, 9.0, 12.0, 0.0, 0.0])
    # a rebound: the speed crosses zero at 0.5 s, its first local minimum below half of 0.4
    rebound = np.array([0.4, 0.4, 0.4, 0.4, 0.2, -0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert chi_claims.impact_peak(t, f, rebound) == (5.0, pytest.approx(0.4))
    # a push beyond the wall: the speed falls to the push's creep (minimum at 0.6 s), then the
    # force rises quasi-statically; a wiggle above half the contact speed is no end
    push = np.array([0.4, 0.4, 0.4, 0.4, 0.3, 0.31, 0.05, 0.06, 0.06, 0.06, 0.06])
    f_push = np.array([0.0, 0.0, 0.0, 3.0, 5.0, 5.5, 6.0, 9.0, 12.0, 15.0, 18.0])
    assert chi_claims.impact_peak(t, f_push, push) == (6.0, pytest.approx(0.6))
    assert chi_claims.impact_peak(t, np.zeros(11), rebound)[0] == 0.0
    rising = np.clip(t - 0.25, 0.0, None)
    assert chi_claims.impact_peak(t, rising, np.full(11, 0.4)) == (pytest.approx(0.75), pytest.approx(1.0))
    sc = get_scenario("chiaverini-event-iii")
    f[-1] = 20.0  # at t = T = 1 s, the switch: not before it
    assert chi_claims.pre_switch_peak(sc, t, f) == 12.0


def test_the_feed_forward_bound_of_event_i():
    """The two laws differ by (K_p/k) f_d(t): at low frequency a force difference
    K_p ḟ_d/(K_i k), with ḟ_d at most 15/8 f_d/τ for the quintic rise."""
    sc = get_scenario("chiaverini-event-i")
    assert chi_claims.feed_forward_bound(sc) == pytest.approx(2500.0 * 1.875 * 10.0 / 0.3 / (50.0 * 5000.0))


def _impact_ratios(sc) -> list[float]:
    comps = {k: c.simulate() for k, c in sc.companions(cruise=False).items()}
    rows = sorted(chi_claims.impact_rows(sc, comps), key=lambda r: r["impact_speed_m_per_s"])
    return [r["impact_peak_hybrid_N"] / r["impact_peak_parallel_N"] for r in rows]


def test_the_impact_ratio_is_a_constant_of_the_loops_while_the_impact_lies_in_the_cruise():
    """The premise of chiaverini-impact's deviation: with the wall met in the plan's cruise
    (6 cm short of the planned end) every force is proportional to the impact speed, and the
    hybrid/parallel ratio of the impact peaks is the same on the 1, 0.5 and 0.2 s plans (to 1 %,
    the sampling of the peaks); with the scenario's wall, 3.3 mm before the deceleration, it
    falls once the deceleration reaches the impact."""
    base = apply_overrides(get_scenario("chiaverini-impact"), {"sim.duration": 0.3, "after_switch_s": 0.05})
    cruise = _impact_ratios(replace(base, wall_shift_m=-0.06))
    assert max(cruise) / min(cruise) < 1.01, cruise
    scenario = _impact_ratios(base)
    assert scenario[0] > scenario[1] > scenario[2], scenario


@pytest.mark.parametrize("times", [(1.0, 0.5), (1.0, 1.0, 0.5), (1.0, 0.0, 0.5), (1.0, -0.5, 0.2)])
def test_impact_approach_times_are_validated(times):
    with pytest.raises(ConfigError, match="line_times_s"):
        apply_overrides(get_scenario("chiaverini-impact"), {"line_times_s": list(times)})


@pytest.mark.parametrize("name, overrides, field", [
    ("chiaverini-event-ii", {"wall_shift_m": 0.0}, "wall_shift_m"),
    ("chiaverini-event-ii", {"wall_shift_m": -0.01}, "wall_shift_m"),
    ("chiaverini-impact", {"wall_shift_m": 0.01}, "wall_shift_m"),
    ("chiaverini-event-i", {"hybrid_switch_delay_s": -0.1}, "hybrid_switch_delay_s"),
    ("chiaverini-drift", {"inside_tangential_N": -1.0}, "inside_tangential_N"),
    ("chiaverini-drift", {"cone_friction_mu": -0.1}, "cone_friction_mu"),
    ("chiaverini-equilibrium", {"sensor_bias_N": "x"}, "sensor_bias_N"),
])
def test_bad_set_ups_name_the_field(name, overrides, field):
    with pytest.raises(ConfigError, match=field):
        apply_overrides(get_scenario(name), overrides)


def test_drift_companions_follow_the_cone_fields():
    sc = get_scenario("chiaverini-drift")
    comps = sc.companions()
    assert set(comps) == {"friction, inside the cone", "friction, outside the cone"}
    inside, outside = comps["friction, inside the cone"], comps["friction, outside the cone"]
    assert inside.desired_tangential_force_N < inside.friction_mu * inside.desired_normal_force_N
    assert outside.desired_tangential_force_N > outside.friction_mu * outside.desired_normal_force_N
    assert set(replace(sc, outside_tangential_N=0.0).companions()) == {"friction, inside the cone"}
    assert replace(sc, cone_friction_mu=0.0).companions() == {}


def test_event_figures_show_both_schemes_on_shared_axes():
    sc = apply_overrides(get_scenario("chiaverini-event-iii"), {"sim.duration": 1.2})
    run = sc.run()
    figs = sc.figures(run.result, run.companions)
    fig = figs["fig9"]
    ax_v, ax_f = fig.axes
    assert ax_v.get_shared_x_axes().joined(ax_v, ax_f)
    for ax in (ax_v, ax_f):
        labels = [line.get_label() for line in ax.get_lines()]
        assert "parallel" in labels and "hybrid" in labels
    import matplotlib.pyplot as plt

    plt.close("all")


def _simulated_growth(sc, delay_samples: int, start: float) -> float:
    """The force oscillation's growth (analysis.stability_map.oscillation_growth) of the
    scenario run with a force-sensor delay, on an ideal arm (no effort limit, no safety layer:
    an unstable linear loop then shows as growth, not a limit cycle at the limits); inf if
    the simulation diverges."""
    from forcecontrol.analysis.stability_map import oscillation_growth
    from forcecontrol.control.safety import SafetyLayer
    from forcecontrol.errors import SimulationDiverged
    from forcecontrol.sim import simulate

    setup = sc.build()
    setup.force_sensors = [replace(s, delay_samples=delay_samples) for s in setup.force_sensors]
    setup.actuators = replace(setup.actuators, tau_limits=None)
    setup.controller.safety = SafetyLayer.disabled()
    try:
        r = simulate(setup)
    except SimulationDiverged:
        return float("inf")
    return oscillation_growth(r.t, r["h_true_wall"][:, :3] @ sc.normal(), start)


def test_the_k_i_map_boundary_is_the_routh_condition():
    """The K_i map's boundary (closed-loop poles, bisected) against eqs 18-19's Routh bound
    K_v (K_p + K_f k) = M_d K_i k solved for k, on every row where the bound lies inside the
    grid: within the bisection's resolution (2^-6 of a grid cell in log k)."""
    from forcecontrol.analysis.stability_map import BOUNDARY_BISECTIONS
    from forcecontrol.scenarios.chiaverini.figures import routh_bound_stiffness, stability_maps

    sc = get_scenario("chiaverini-equilibrium")
    m = stability_maps(sc, ("K_i",))["K_i"]
    bound = routh_bound_stiffness(sc, m.second)
    inside = (bound > m.stiffness[0]) & (bound < m.stiffness[-1])
    assert inside.sum() >= 8
    cell = np.log(m.stiffness[1] / m.stiffness[0])
    np.testing.assert_allclose(np.log(m.boundary[inside]), np.log(bound[inside]), atol=cell / 2 ** BOUNDARY_BISECTIONS)
    assert np.all(np.isnan(m.boundary[m.second * sc.M_d < sc.K_v * sc.K_f]))  # below K_v K_f / M_d: stable for every k
    # the grid itself: each cell on the Routh side it lies on
    K, P = np.meshgrid(m.stiffness, m.second)
    routh = sc.K_v * (sc.K_p + sc.K_f * K) > sc.M_d * P * K
    assert np.mean(m.stable == routh) == 1.0
    assert m.operating_margins.stable and m.operating_margins.gain_margin == np.inf  # eq. 15 at the scenario's gains


def test_the_delay_map_starts_at_the_sampled_loop_and_its_exact_margin():
    """Row d = 0 of the delay map is the zero-order-hold loop: its boundary is where the exact
    gain margin (analysis.linear_models.loop_margins, an independent computation) of that
    discrete loop reaches 1; the boundary falls as the delay grows."""
    from forcecontrol.analysis.linear_models import loop_margins
    from forcecontrol.analysis.stability_map import with_sensor_delay
    from forcecontrol.scenarios.chiaverini.figures import stability_maps

    sc = get_scenario("chiaverini-equilibrium")
    m = stability_maps(sc, ("delay",))["delay"]
    dt = 1.0 / sc.sim.control_rate_hz
    for d in (0, 3):
        k_b = m.boundary_at(d)
        below = loop_margins(with_sensor_delay(sc.force_loop_for_delay(0.97 * k_b), d, dt))
        above = loop_margins(with_sensor_delay(sc.force_loop_for_delay(1.03 * k_b), d, dt))
        assert below.stable and not above.stable
    assert np.all(np.diff(m.boundary[np.isfinite(m.boundary)]) < 0.0)
    assert m.operating_margins.stable


@pytest.mark.parametrize("which", ["K_i", "delay"])
def test_the_stability_maps_agree_with_simulation(which):
    """At the points the figures mark (0.8 and 1.25 × the boundary stiffness on one row of
    each map), the simulated scenario settles where the map says stable and its force
    oscillation grows where it says unstable (0.8 s runs on the K_i row, 0.4 s on the delay
    row; the growth ratio of the second half of the window after the approach to the first)."""
    from forcecontrol.scenarios.chiaverini.figures import map_check_points, stability_maps

    sc = get_scenario("chiaverini-equilibrium")
    maps = stability_maps(sc, (which,))
    m = maps[which]
    for pt in map_check_points(sc, maps)[which]:
        predicted = m.stable_at(pt.k, pt.p)
        overrides = {"wall_stiffness": pt.k, "sim.duration": 0.8 if which == "K_i" else 0.4}
        if which == "K_i":
            overrides["K_i"] = pt.p
        growth = _simulated_growth(apply_overrides(sc, overrides), int(pt.p) if which == "delay" else 0, 0.2)
        assert (growth < 1.0) == predicted, (which, pt, predicted, growth)
    assert [m.stable_at(pt.k, pt.p) for pt in map_check_points(sc, maps)[which]] == [True, False]

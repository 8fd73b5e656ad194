"""The gain design (forcecontrol.design) on loops whose best gains are known in closed form.

The loop of an integral force law on a contact of stiffness k, the force read one period
late: L(z) = a / (z (z − 1)), a = K k T. Its characteristic polynomial z² − z + a is Schur
stable for 0 < a < 1 (Jury), so GM = 1/a; |L(e^{jθ})| = a / (2 sin(θ/2)) is 1 at
θ_c = 2 arcsin(a/2), where the phase is −θ_c − (π/2 + θ_c/2), so PM = 90° − 1.5 θ_c [deg].
Over a range of k the tightest point is k_high, and the largest K meeting GM ≥ gm and
PM ≥ pm there is K* = min(1/gm, 2 sin(θ*/2)) / (k_high T), θ* = (90° − pm)/1.5; the
closed loop's bandwidth grows with a, so K* is the design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import pytest

from forcecontrol.analysis.linear_models import loop_margins
from forcecontrol.design import (DesignSettings, GainRange, Requirements, closed_loop_bandwidth, closed_loop_response,
                                 design_gains,
                                 parse_delay, parse_gain, parse_margins, parse_range)
from forcecontrol.errors import ConfigError

T = 1e-3  # [s]


@dataclass
class _Model:
    open_loop: object

    @property
    def closed_loop(self):
        return ct.feedback(self.open_loop, 1)

    def margins(self):
        return loop_margins(self.open_loop)


def integral_loop(gains, k):
    return _Model(ct.tf([gains["K_I"] * k * T], [1.0, -1.0, 0.0], T))


def best_gain(gm, pm, k_high):
    theta = math.radians((90.0 - pm) / 1.5)
    return min(1.0 / gm, 2.0 * math.sin(theta / 2.0)) / (k_high * T)


#: the compass search stops at a step of 0.005 in log10 K: 1.16 % below the bound at most
SEARCH_RESOLUTION = 10.0 ** 0.005 - 1.0
#: a coarser grid and check than the defaults (the search's resolution unchanged)
FAST = DesignSettings(grid=5, stiffness_points=5, check_points=15)


@pytest.mark.parametrize("gm, pm", [(2.0, 45.0), (1.5, 60.0)], ids=["gain-margin-binds", "phase-margin-binds"])
def test_the_design_is_the_largest_gain_meeting_the_margins_at_the_stiffest_contact(gm, pm):
    k_low, k_high = 1e3, 1e5
    d = design_gains(integral_loop, [GainRange("K_I", 1e-4, 1.0)], (k_low, k_high), Requirements(gm, pm, peak=math.inf),
                     settings=FAST)
    assert d.feasible
    K_star = best_gain(gm, pm, k_high)
    assert K_star * (1.0 - SEARCH_RESOLUTION) <= d.gains["K_I"] <= K_star
    assert d.worst_stiffness == pytest.approx(k_high, rel=1e-9)
    assert d.gain_margin >= gm and d.phase_margin_deg >= pm
    a = d.gains["K_I"] * k_high * T
    assert d.gain_margin == pytest.approx(1.0 / a, rel=1e-6)


def test_an_interior_worst_stiffness_is_found_by_the_dense_check_and_added_to_the_search():
    # a loop gain a = K T h(k) peaked inside the range (h(k_c) = k_c): a search set of only
    # the two ends sees a's value there, far below the peak; the check must find k_c
    k_c = 1e4

    def h(k):
        return k_c * math.exp(-math.log(k / k_c) ** 2)

    def peaked(gains, k):
        return _Model(ct.tf([gains["K_I"] * h(k) * T], [1.0, -1.0, 0.0], T))

    d = design_gains(peaked, [GainRange("K_I", 1e-4, 1.0)], (1e3, 1e5), Requirements(2.0, 0.0, peak=math.inf),
                     settings=DesignSettings(grid=5, stiffness_points=2, check_points=15))
    assert d.feasible and d.rounds >= 2
    assert d.worst_stiffness == pytest.approx(k_c, rel=1e-2)
    K_star = 0.5 / (k_c * T)
    assert K_star * (1.0 - SEARCH_RESOLUTION) * 0.999 <= d.gains["K_I"] <= K_star * 1.0001
    assert d.gain_margin >= 2.0 * 0.9999


def test_a_box_with_no_stable_point_is_reported_infeasible_with_its_best_attempt():
    k_high = 1e5
    K_unstable = 1.0 / (k_high * T)  # a = 1: marginal at k_high
    d = design_gains(integral_loop, [GainRange("K_I", 2 * K_unstable, 20 * K_unstable)], (1e3, k_high), settings=FAST)
    assert not d.feasible and d.gains is None
    assert d.best_infeasible is not None and d.best_infeasible["normalised_margin"] < 1.0


def test_a_gain_on_its_search_bound_is_noted():
    d = design_gains(integral_loop, [GainRange("K_I", 1e-6, 1e-3)], (1e3, 1e5), Requirements(peak=math.inf),
                     settings=FAST)
    assert d.feasible and d.gains["K_I"] == pytest.approx(1e-3)
    assert any("search bound" in n for n in d.notes)


def test_the_peak_bound_keeps_the_closed_loop_damped():
    # the same loop under mt = 1.3 alone: T = a/(z² − z + a) peaks where a ≥ ~0.2; the design
    # meets the bound and a larger gain would not
    d = design_gains(integral_loop, [GainRange("K_I", 1e-4, 1.0)], (1e3, 1e5), Requirements(1.0, 0.0, peak=1.3),
                     settings=FAST)
    assert d.feasible and max(p.peak for p in d.check) <= 1.3
    _, peak_above = closed_loop_response(integral_loop({"K_I": d.gains["K_I"] * 1.05}, 1e5).closed_loop)
    assert peak_above > 1.3


def test_the_bandwidth_and_peak_of_first_and_second_order_loops_are_their_closed_forms():
    assert closed_loop_bandwidth(ct.tf([5.0], [1.0, 5.0])) == pytest.approx(5.0, rel=2e-3)
    zeta, wn = 0.3, 10.0  # M_T = 1/(2ζ√(1 − ζ²)); ω_b = ω_n √(1 − 2ζ² + √(4ζ⁴ − 4ζ² + 2))
    bandwidth, peak = closed_loop_response(ct.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]))
    assert peak == pytest.approx(1.0 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-3)
    assert bandwidth == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2 + math.sqrt(4 * zeta**4 - 4 * zeta**2 + 2)),
                                      rel=2e-3)
    # discrete: the ZOH image of 1/(τs + 1) at T ≪ τ keeps its −3 dB point
    assert closed_loop_bandwidth(ct.c2d(ct.tf([20.0], [1.0, 20.0]), 1e-4)) == pytest.approx(20.0, rel=5e-3)


def test_the_options_parse_and_name_the_option_on_bad_input():
    assert parse_delay("2ms") == pytest.approx(0.002)
    assert parse_delay("500us") == pytest.approx(5e-4)
    assert parse_delay("0.003") == pytest.approx(0.003)
    r = parse_margins("gm=6dB,pm=30,mt=inf")
    assert r.peak == math.inf
    assert r.gain_margin == pytest.approx(10 ** (6 / 20)) and r.phase_margin_deg == 30.0
    assert parse_margins("pm=50").gain_margin == 2.0
    assert parse_range("1e3:1e5", "--stiffness") == (1e3, 1e5)
    g = parse_gain("K_Ap=0.5:50")
    assert (g.name, g.low, g.high) == ("K_Ap", 0.5, 50.0)
    for bad, call, word in [("2 fortnights", parse_delay, "--delay"), ("gm=2,zz=3", parse_margins, "--margins"),
                            ("1e5:1e3", lambda t: parse_range(t, "--stiffness"), "--stiffness"),
                            ("K_Ap", parse_gain, "--gain"), ("pm=95", parse_margins, "margins.pm"),
                            ("gm=0.5", parse_margins, "margins.gm")]:
        with pytest.raises(ConfigError, match=word.replace(".", r"\.")):
            call(bad)

"""The scenarios' linear models (``Scenario.linear_models``, analysis.linear_models) against
independent truth: textbook margins, the closed-loop transfer functions of
analysis.disturbance and analysis.parallel, and the poles Ackermann's formula placed."""

from __future__ import annotations

import math
from dataclasses import replace

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from forcecontrol.analysis.disturbance import disturbance_transfer_function
from forcecontrol.analysis.linear_models import (
    hybrid_force_open_loop,
    loop_margins,
    parallel_force_open_loop,
)
from forcecontrol.analysis.linear_models import testbed_force_open_loop as force_loop_of_testbed
from forcecontrol.analysis.parallel import hybrid_force_transfer_function, parallel_force_transfer_function
from forcecontrol.scenarios.base import get_scenario


def same_roots(a, b, rtol=1e-7):
    """The two sets of roots agree, compared as monic characteristic polynomials (well
    conditioned where repeated roots are not)."""
    pa, pb = np.real_if_close(np.poly(a)), np.real_if_close(np.poly(b))
    return pa.shape == pb.shape and np.allclose(pa, pb, rtol=rtol, atol=rtol * np.max(np.abs(pb)))


def test_margins_of_a_textbook_loop():
    """L = K/(s(s+1)(s+2)): phase −180° at ω² = 2, where |L| = K/6, so GM = 6/K; the gain
    crossover solves K = ω√(ω²+1)√(ω²+4), and PM = 90° − atan ω − atan(ω/2)."""
    s = ct.tf("s")
    for K in (0.5, 2.0, 4.0):
        m = loop_margins(K / (s * (s + 1) * (s + 2)))
        assert m.gain_margin == pytest.approx(6.0 / K, rel=1e-9)
        assert m.gain_margin_db == pytest.approx(20 * math.log10(6.0 / K), rel=1e-9)
        assert m.phase_crossover_rad_per_s == pytest.approx(math.sqrt(2.0), rel=1e-9)
        w = brentq(lambda x: x * math.sqrt(x * x + 1) * math.sqrt(x * x + 4) - K, 1e-6, 10.0, xtol=1e-14)
        assert m.gain_crossover_rad_per_s == pytest.approx(w, rel=1e-7)
        assert m.phase_margin_deg == pytest.approx(90 - math.degrees(math.atan(w) + math.atan(w / 2)), rel=1e-7)
        assert m.stable
    assert not loop_margins(7.0 / (s * (s + 1) * (s + 2))).stable  # beyond GM = 6/K


def test_margins_of_a_discrete_loop_crossing_at_the_nyquist_frequency():
    """L(z) = K/(z − 1): closed-loop pole 1 − K, on the unit circle at K = 2, i.e. GM = 2/K at
    z = −1 (ω = π/dt); |L| = 1 where 2 sin(θ/2) = K, with phase −90° − θ/2."""
    dt, K = 0.01, 0.5
    m = loop_margins(ct.tf([K], [1.0, -1.0], dt))
    assert m.gain_margin == pytest.approx(2.0 / K, rel=1e-12)
    assert m.phase_crossover_rad_per_s == pytest.approx(math.pi / dt, rel=1e-12)
    theta = 2 * math.asin(K / 2)
    assert m.gain_crossover_rad_per_s == pytest.approx(theta / dt, rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(90 - math.degrees(theta / 2), rel=1e-9)
    assert m.closed_loop_poles == pytest.approx([1 - K]) and m.stable


def test_ohkami_loops_have_the_poles_of_table_1():
    sc = get_scenario("ohkami-bode")
    tb = sc.testbed
    models = sc.linear_models()
    assert len(models) == len(sc._all()) == 11
    for label, kind, gains, _ in sc._all():
        L = models[f"force loop at the force error, {label}"]
        table_1 = disturbance_transfer_function(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **gains)
        assert same_roots(ct.poles(ct.feedback(L, 1)), ct.poles(table_1)), label
    # P: the closed loop F/F_d = K_f k_e / (J s² + b s + k_e (1 + K_f)), unit-stiffness form
    L = models["force loop at the force error, P, K_f = 2"]
    w = np.logspace(0, 4, 7)
    expected = 2.0 * tb.k_e / (tb.J * (1j * w) ** 2 + tb.b * 1j * w + 3.0 * tb.k_e)
    assert np.allclose(ct.feedback(L, 1)(1j * w), expected, rtol=1e-10)


def test_ohkami_experiment_loops_against_the_compliant_disturbance_loop():
    from forcecontrol.scenarios.ohkami import compliant_disturbance_loop

    base = get_scenario("ohkami-experiment")
    tb = base.testbed
    for control in ("P", "PI", "nonlinear"):
        sc = replace(base, contact="compliant", control=control)
        (L,) = sc.linear_models().values()
        nl = control == "nonlinear"
        reference = compliant_disturbance_loop(
            tb, K_f=sc.K_f, K_i=sc.K_i_per_second if control != "P" else 0.0, force_cutoff_hz=sc.force_cutoff_hz,
            model_mass=tb.J if nl else 0.0, model_damping=tb.b if nl else 0.0)
        assert same_roots(ct.poles(ct.feedback(L, 1)), ct.poles(reference), rtol=1e-6), control
        assert loop_margins(L).stable is (control != "nonlinear")
    # the kinematic contact's loop is the compliant one's limit k_e → ∞
    (L_kin,) = replace(base, control="PI").linear_models().values()
    stiff = force_loop_of_testbed(J=tb.J, b=tb.b, k_e=1e13, actuator_pole=tb.actuator_pole, K_f=base.K_f,
                                    K_i=base.K_i_per_second, force_cutoff_hz=base.force_cutoff_hz)
    w = np.logspace(-1, 3, 9)
    assert np.allclose(L_kin(1j * w), stiff(1j * w), rtol=1e-6)


def test_chiaverini_loops_close_to_the_transfer_functions_of_analysis_parallel():
    sc = get_scenario("chiaverini-event-i")
    models = sc.linear_models()
    g = dict(M_d=sc.M_d, K_p=sc.K_p, K_v=sc.K_v, K_f=sc.K_f, K_i=sc.K_i, k=sc.wall_stiffness)
    h = dict(M_d=sc.M_d, K_fh=sc.hybrid_K_f, K_ih=sc.K_i, K_vh=sc.K_v, k=sc.wall_stiffness)
    pairs = [(models["parallel force loop along the wall normal (eq. 15)"], parallel_force_transfer_function(**g)),
             (models["hybrid force loop along the wall normal, after the switch"], hybrid_force_transfer_function(**h))]
    w = np.logspace(-1, 4, 11)
    for L, closed in pairs:
        assert same_roots(ct.poles(ct.feedback(L, 1)), ct.poles(closed))
        assert np.allclose(ct.feedback(L, 1)(1j * w), closed(1j * w), rtol=1e-9)
    assert parallel_force_open_loop(**g)(1j * 3.0) == pytest.approx(pairs[0][0](1j * 3.0))
    assert hybrid_force_open_loop(**h)(1j * 3.0) == pytest.approx(pairs[1][0](1j * 3.0))


def test_park_khatib_loops_have_the_poles_ackermann_placed_and_their_margins():
    sc = get_scenario("park-khatib-static")
    models = sc.linear_models()
    assert len(models) == 6
    with_estimator = [k for k in models if "with its Kalman estimator" in k]
    assert [k.split(":")[0] for k in with_estimator] == ["link", "table", "board"]
    # the loops with the estimator are checked against the running loop in
    # tests/analysis/test_active_observer_loop.py; here the full-state feedback ones
    state_feedback = {k: v for k, v in models.items() if "full-state feedback" in k}
    for c, (label, L) in zip(("link", "table", "board"), state_feedback.items()):
        d = sc.design(c)
        assert label.startswith(f"{c}: full-state feedback") and L.dt == pytest.approx(d.dt)
        closed = ct.feedback(L, 1)
        assert same_roots(np.linalg.eigvals(closed.A), d.poles, rtol=1e-9)
        m = loop_margins(L)
        assert m.stable
        # the gain margin: the loop gain g at which a closed-loop pole reaches the unit circle
        radius = lambda g: np.max(np.abs(np.linalg.eigvals(d.Phi_r - g * np.outer(d.Gamma_r, d.L_r))))  # noqa: E731
        assert radius(m.gain_margin * (1 - 1e-6)) < 1.0 < radius(m.gain_margin * (1 + 1e-6))
        # the phase margin: L(e^{jωdt}) from the matrices, |L| = 1 and phase −180° + PM
        def L_of(w):
            z = np.exp(1j * w * d.dt)
            return d.L_r @ np.linalg.solve(z * np.eye(len(d.L_r)) - d.Phi_r, d.Gamma_r)

        w_c = brentq(lambda w: abs(L_of(w)) - 1.0, 0.5 * m.gain_crossover_rad_per_s, 2.0 * m.gain_crossover_rad_per_s,
                     xtol=1e-12)
        # python-control finds the crossing from the roots of a polynomial in z: here its
        # frequency is within 6e-7 of the bracketed root, its phase margin within 3e-6 deg
        assert m.gain_crossover_rad_per_s == pytest.approx(w_c, rel=1e-6)
        assert m.phase_margin_deg == pytest.approx(np.degrees(np.angle(L_of(w_c))) + 180.0, abs=1e-5)


def test_margins_of_a_conditionally_stable_loop():
    """L(s) = K (s + 1)² / s³: the closed loop s³ + K s² + 2K s + K is stable for K > 1/2
    (Routh), at any larger gain: no upper gain margin, a lower one of 1/(2K)."""
    s = ct.tf("s")
    for K in (2.0, 10.0):
        m = loop_margins(K * (s + 1) ** 2 / s ** 3)
        assert m.stable and m.open_loop_unstable_poles == 0
        assert math.isinf(m.gain_margin)
        assert m.gain_reduction_margin == pytest.approx(0.5 / K, rel=1e-9)


def test_margins_of_an_open_loop_unstable_loop():
    """L(s) = K/(s − 1): one unstable open-loop pole; the closed loop s − 1 + K is stable
    for K > 1, so the lower gain margin is 1/K; below it, or for K < 1, no margins."""
    m = loop_margins(ct.tf([2.0], [1.0, -1.0]))
    assert m.stable and m.open_loop_unstable_poles == 1
    assert m.gain_reduction_margin == pytest.approx(0.5, rel=1e-12) and math.isinf(m.gain_margin)
    m = loop_margins(ct.tf([0.5], [1.0, -1.0]))
    assert not m.stable and m.open_loop_unstable_poles == 1
    assert math.isnan(m.gain_margin) and math.isnan(m.phase_margin_deg) and math.isnan(m.gain_reduction_margin)


def test_park_khatib_loops_carry_the_model_inertia_mismatch():
    """With the controller's model 10 % heavier, eq. 13 realises ϑ̈ = Λ_c⁻¹ Λ̂_c f*: each
    contact's loop gain grows by the diagonal a_i of that matrix, between 1 (the rotors and
    the unscaled parts of M) and 1.1 (every inertia scaled), so the stable stiffness band
    shrinks by exactly a_i against the exact model's loop (the loop is a_i L)."""
    sc = get_scenario("park-khatib-static")
    exact = replace(sc, model_inertia_scale=1.0)
    assert exact.acceleration_gains() == {"link": 1.0, "table": 1.0, "board": 1.0}
    gains = sc.acceleration_gains()
    assert all(1.0 < a < 1.1 for a in gains.values())
    heavy = [m for label, m in zip(sc.linear_models(), map(loop_margins, sc.linear_models().values()))
             if "Kalman" in label]
    light = [m for label, m in zip(exact.linear_models(), map(loop_margins, exact.linear_models().values()))
             if "Kalman" in label]
    for a, mh, ml in zip(gains.values(), heavy, light):
        assert mh.gain_margin == pytest.approx(ml.gain_margin / a, rel=1e-7)
        assert mh.gain_reduction_margin == pytest.approx(ml.gain_reduction_margin / a, rel=1e-7)


def test_a_static_gain_without_a_timebase_is_read_as_continuous():
    """ct.tf([2], [1]) has dt None (python-control leaves a static gain's timebase open): its
    margins are a continuous loop's, a stable closed loop that no gain increase destabilises."""
    m = loop_margins(ct.tf([2.0], [1.0]))
    assert m.dt is None and m.stable and m.gain_margin == math.inf

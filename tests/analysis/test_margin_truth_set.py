"""``loop_margins`` against loops whose stable gain range is known in closed form (Routh,
Jury, the unit-circle crossings of a delay line), or derived independently here (Routh–
Hurwitz determinants in exact arithmetic; bisection of the closed-loop spectral radius), and
against a scan of the closed-loop poles of g L over 400 log-spaced gains.

Each case gives the stable range (g_low, g_high) of the gain g in ``1 + g L`` around g = 1:
``gain_reduction_margin`` = g_low (0: stable down to zero gain), ``gain_margin`` = g_high
(inf: none)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

from forcecontrol.analysis.linear_models import LoopMargins, loop_margins

s = ct.tf("s")
INF = math.inf


def closed_loop_poles(L: ct.LTI, g: float) -> np.ndarray:
    """Poles of 1 + g L = 0 from a state-space realisation: eig(A − g B (1 + g d)⁻¹ C)
    (independent of loop_margins, which works on polynomials)."""
    sys = ct.ss(L)
    A, B, C, d = sys.A, sys.B, sys.C, float(np.asarray(sys.D).ravel()[0])
    return np.linalg.eigvals(A - g * B @ C / (1.0 + g * d)) if A.size else np.zeros(0)


def stable_at(L: ct.LTI, g: float) -> bool:
    p = closed_loop_poles(L, g)
    return bool(np.all(np.abs(p) < 1.0)) if ct.isdtime(L, strict=True) else bool(np.all(p.real < 0.0))


def boundary_distance(L: ct.LTI, g: float) -> float:
    """Spectral abscissa (continuous) or radius − 1 (discrete) of the closed loop of g L."""
    p = closed_loop_poles(L, g)
    return float(np.max(np.abs(p)) - 1.0) if ct.isdtime(L, strict=True) else float(np.max(p.real))


def bisected_bounds(L: ct.LTI) -> tuple[float, float]:
    """The stable range around g = 1 by a scan of 400 log-spaced gains and a bisection of
    the closed-loop spectral abscissa/radius between the scan's last stable and first
    unstable gains (a truth for the loops without a closed form)."""
    gains = np.geomspace(1e-4, 1e4, 400)
    ok = np.array([stable_at(L, g) for g in gains])
    i = int(np.argmin(np.abs(np.log(gains))))
    assert ok[i], "the scan's gain nearest 1 should be stable"
    lo, hi = i, i
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < gains.size - 1 and ok[hi + 1]:
        hi += 1
    f = lambda g: boundary_distance(L, g)  # noqa: E731
    low = 0.0 if lo == 0 else brentq(f, gains[lo - 1], gains[lo], xtol=1e-14, rtol=1e-12)
    high = INF if hi == gains.size - 1 else brentq(f, gains[hi], gains[hi + 1], xtol=1e-14, rtol=1e-12)
    return low, high


def hurwitz_bounds(L: ct.TransferFunction) -> tuple[float, float]:
    """The stable range around g = 1 of the continuous loop L = N/D by Routh–Hurwitz, in exact
    rational arithmetic: p_g = D + g N is Hurwitz iff its leading coefficient and every
    Hurwitz determinant Δ_1..Δ_n are positive (a_0 > 0 normalised); its stability changes only
    at a real root of a_0(g), a_n(g) or Δ_(n−1)(g) (Orlando's formula: Δ_(n−1) vanishes iff two
    roots sum to zero), so those roots bound intervals decided at their midpoints."""
    g, x = sp.symbols("g x")
    num = [sp.Rational(float(c)) for c in np.atleast_1d(L.num[0][0])]
    den = [sp.Rational(float(c)) for c in np.atleast_1d(L.den[0][0])]
    p = sp.Poly(sp.Poly(den, x).as_expr() + g * sp.Poly(num, x).as_expr(), x)
    a = p.all_coeffs()  # a_0 (highest power) … a_n, each linear in g
    n = len(a) - 1

    def hurwitz(k: int):
        H = sp.zeros(k, k)
        for i in range(k):
            for j in range(k):
                idx = 2 * (j + 1) - (i + 1)
                H[i, j] = a[idx] if 0 <= idx <= n else 0
        return sp.expand(H.det())

    dets = [hurwitz(k) for k in range(1, n + 1)]
    critical = sp.expand(a[0] * a[n] * (dets[n - 2] if n >= 2 else 1))
    roots = sorted(float(sp.re(r)) for r in sp.Poly(critical, g).nroots(n=20, maxsteps=500)
                   if abs(sp.im(r)) < 1e-20 and sp.re(r) > 0)

    def hurwitz_stable(x: float) -> bool:
        x = sp.Rational(x)
        sign = 1 if a[0].subs(g, x) > 0 else -1
        return all(sign ** (k + 1) * dk.subs(g, x) > 0 for k, dk in enumerate(dets)) and sign * a[n].subs(g, x) > 0

    assert hurwitz_stable(1.0)
    above, below = [r for r in roots if r > 1.0], [r for r in roots if r < 1.0][::-1]
    high = INF
    for i, r in enumerate(above):
        if not hurwitz_stable(math.sqrt(r * above[i + 1]) if i + 1 < len(above) else 2.0 * r):
            high = r
            break
    low = 0.0
    for i, r in enumerate(below):
        if not hurwitz_stable(math.sqrt(r * below[i + 1]) if i + 1 < len(below) else 0.5 * r):
            low = r
            break
    return low, high


def zoh(G: ct.TransferFunction, dt: float) -> ct.StateSpace:
    return ct.c2d(ct.ss(G), dt, method="zoh")


@dataclass(frozen=True)
class Case:
    name: str
    L: ct.LTI
    low: float | str  # "hurwitz" / "bisect": the truth is computed independently below
    high: float | str
    phase_crossover: float | None = None  # [rad/s] of the gain margin, where known in closed form
    rtol: float = 1e-9


def _zoh_first_order(K: float, T: float) -> Case:
    # G = K/(s + 1): L(z) = K (1 − p)/(z − p), p = e^{−T}; closed-loop pole p − g K (1 − p) leaves
    # the unit circle at −1: g = (1 + p)/(K (1 − p)), at z = −1 (π/T)
    p = math.exp(-T)
    return Case(f"zoh K/(s+1), T={T}", zoh(K / (s + 1), T), 0.0, (1 + p) / (K * (1 - p)), math.pi / T)


def _zoh_integrator_lag(K: float, T: float) -> Case:
    # G = K/(s(s + 1)): L(z) = K (b1 z + b0)/((z − 1)(z − p)), b1 = T − 1 + p, b0 = 1 − p − T p,
    # p = e^{−T}. Jury on z² + a1 z + a0, a1 = −(1 + p) + g K b1, a0 = p + g K b0: a0 < 1 ⇔
    # g < (1 − p)/(K b0); 1 − a1 + a0 > 0 ⇔ g < 2 (1 + p)/(K (b1 − b0)); 1 + a1 + a0 = g K (b1 + b0) > 0
    p = math.exp(-T)
    b1, b0 = T - 1 + p, 1 - p - T * p
    bounds = [(1 - p) / (K * b0)] + ([2 * (1 + p) / (K * (b1 - b0))] if b1 > b0 else [])
    return Case(f"zoh K/(s(s+1)), T={T}", zoh(K / (s * (s + 1)), T), 0.0, min(bounds), rtol=1e-7)


def _delay(K: float, d: int, dt: float = 0.01) -> Case:
    # L = K z^−d: z^d + g K = 0, |z| = (g K)^(1/d): stable for g < 1/K; first crossing at
    # z = e^{jπ/d}
    return Case(f"delay {K} z^-{d}", ct.tf([K], [1.0] + [0.0] * d, dt), 0.0, 1.0 / K, math.pi / (d * dt))


def _integrator_delay(K: float, d: int, dt: float = 0.01) -> Case:
    # L = K/(z^d (z − 1)): on z = e^{jθ}, arg(z^d (z − 1)) = dθ + (π + θ)/2 = π at θ = π/(2d + 1),
    # where |z − 1| = 2 sin(θ/2) = g K
    theta = math.pi / (2 * d + 1)
    return Case(f"integrator K/(z^{d}(z-1))", ct.tf([K], np.polymul([1.0] + [0.0] * d, [1.0, -1.0]), dt),
                0.0, 2.0 * math.sin(theta / 2) / K, theta / dt)


LIGHTLY_DAMPED = 2.0 * 50.0 ** 2 / (s * (s ** 2 + 2 * 0.05 * 50.0 * s + 50.0 ** 2))
ISSUE_LOOP = 300 * (s + 1) ** 2 / (s ** 3 * (s + 10) ** 2)

CASES = [
    # -- continuous, first to third order, integrators -----------------------------------
    Case("2/(s+1)", 2 / (s + 1), 0.0, INF),  # s + 1 + 2g: stable for every g > 0
    Case("3/((s+1)(s+2))", 3 / ((s + 1) * (s + 2)), 0.0, INF),  # second order: every g > 0
    # s³ + 3s² + 2s + 2g: Routh 3·2 > 2g ⇔ g < 3, at ω² = 2
    Case("2/(s(s+1)(s+2))", 2 / (s * (s + 1) * (s + 2)), 0.0, 3.0, math.sqrt(2.0)),
    # (s + 1)³ + 2g: phase −180° at ω = √3, |L| = 2/8
    Case("2/(s+1)^3", 2 / (s + 1) ** 3, 0.0, 4.0, math.sqrt(3.0)),
    Case("5/(s(s+3))", 5 / (s * (s + 3)), 0.0, INF),  # s² + 3s + 5g
    Case("4(s+1)/s^2", 4 * (s + 1) / s ** 2, 0.0, INF),  # s² + 4g s + 4g
    # lag-filtered resonance: (s² + 2s + 100)(s + 20) + 400 g; Routh 22·140 > 2000 + 400g ⇔ g < 2.7, ω² = 140
    Case("0.2·100·20/((s²+2s+100)(s+20))", 400 / ((s ** 2 + 2 * s + 100) * (s + 20)), 0.0, 2.7, math.sqrt(140.0)),
    # -- conditionally stable ----------------------------------------------------------
    # s³ + 2g s² + 4g s + 2g: Routh 8g² > 2g ⇔ g > 1/4
    Case("2(s+1)^2/s^3", 2 * (s + 1) ** 2 / s ** 3, 0.25, INF),
    # the issue's loop in continuous time: s⁵ + 20s⁴ + 100s³ + 300g (s + 1)²
    Case("300(s+1)^2/(s^3(s+10)^2)", ISSUE_LOOP, "hurwitz", "hurwitz"),
    # -- biproper ------------------------------------------------------------------------
    # (1 − g/2) s + (1 + g/2): the root goes through s = ∞ at g = 2
    Case("0.5(1-s)/(1+s)", 0.5 * (1 - s) / (1 + s), 0.0, 2.0, INF),
    Case("2(s+1)/(s+3)", 2 * (s + 1) / (s + 3), 0.0, INF),  # (1 + 2g) s + 3 + 2g
    # (1 + g) s + 2g − 1: biproper, open-loop unstable: stable for g > 1/2
    Case("(s+2)/(s-1)", (s + 2) / (s - 1), 0.5, INF),
    # non-minimum phase: s² + (3 − g) s + 2 + g: g < 3, at ω² = 5
    Case("(1-s)/((s+1)(s+2))", (1 - s) / ((s + 1) * (s + 2)), 0.0, 3.0, math.sqrt(5.0)),
    # -- open-loop unstable --------------------------------------------------------------
    Case("2/(s-1)", 2 / (s - 1), 0.5, INF, rtol=1e-12),  # s − 1 + 2g
    # s³ + 4s² + s − 6 + 8g: 8g > 6 and 4 > 8g − 6: 0.75 < g < 1.25; at 1.25: (s² + 1)(s + 4)
    Case("8/((s-1)(s+2)(s+3))", 8 / ((s - 1) * (s + 2) * (s + 3)), 0.75, 1.25, 1.0),
    # -- delays (Padé), truths by Routh–Hurwitz ------------------------------------------
    Case("e^{-0.1s}/s, Padé 5", ct.tf(*ct.pade(0.1, 5)) / s, "hurwitz", "hurwitz"),
    Case("3 e^{-0.2s}/(s+1), Padé 3", 3 * ct.tf(*ct.pade(0.2, 3)) / (s + 1), "hurwitz", "hurwitz"),
    # -- discrete ------------------------------------------------------------------------
    # z − 1 + 0.5g: the pole 1 − 0.5g leaves at z = −1 for g = 4
    Case("0.5/(z-1)", ct.tf([0.5], [1.0, -1.0], 0.01), 0.0, 4.0, math.pi / 0.01),
    # z − 1.5 + g: −1 < 1.5 − g < 1 ⇔ 0.5 < g < 2.5
    Case("1/(z-1.5)", ct.tf([1.0], [1.0, -1.5], 0.01), 0.5, 2.5, math.pi / 0.01),
    *(_delay(0.3, d) for d in (1, 2, 3, 5)),
    *(_integrator_delay(0.1, d) for d in (1, 2)),
    *(_zoh_first_order(K, T) for K, T in ((2.0, 0.05), (2.0, 0.5), (0.5, 2.0))),
    *(_zoh_integrator_lag(1.0, T) for T in (0.01, 0.1, 1.0)),
    # the issue's loop with ZOH at 1 ms: stable for 0.2767 < g < 3.9838 (the issue's bounds)
    Case("zoh 300(s+1)^2/(s^3(s+10)^2), T=1 ms", zoh(ISSUE_LOOP, 0.001), "bisect", "bisect", rtol=1e-6),
    Case("zoh 300(s+1)^2/(s^3(s+10)^2), T=10 ms", zoh(ISSUE_LOOP, 0.01), "bisect", "bisect", rtol=1e-6),
    # a lightly damped (ζ = 0.05) resonance behind an integrator, ZOH at 5 ms
    Case("zoh lightly damped, T=5 ms", zoh(LIGHTLY_DAMPED, 0.005), "bisect", "bisect", rtol=1e-6),
    Case("zoh 2(s+1)^2/s^3, T=10 ms", zoh(2 * (s + 1) ** 2 / s ** 3, 0.01), "bisect", "bisect", rtol=1e-6),
]


_MARGINS: dict[str, LoopMargins] = {}


def margins_of(case: Case) -> LoopMargins:
    """loop_margins of the case's loop, computed once per process."""
    if case.name not in _MARGINS:
        _MARGINS[case.name] = loop_margins(case.L)
    return _MARGINS[case.name]


def _truth(case: Case) -> tuple[float, float]:
    low, high = case.low, case.high
    if "hurwitz" in (low, high):
        h = hurwitz_bounds(case.L)
        low, high = (h[0] if low == "hurwitz" else low), (h[1] if high == "hurwitz" else high)
    if "bisect" in (low, high):
        b = bisected_bounds(case.L)
        low, high = (b[0] if low == "bisect" else low), (b[1] if high == "bisect" else high)
    return float(low), float(high)


def test_the_truth_set_is_large_enough():
    assert len(CASES) >= 25


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_the_stable_gain_range_is_the_known_one(case):
    low, high = _truth(case)
    m = margins_of(case)
    assert m.stable
    assert m.gain_reduction_margin == pytest.approx(low, rel=case.rtol, abs=0.0)
    if math.isinf(high):
        assert math.isinf(m.gain_margin) and math.isinf(m.gain_margin_db)
    else:
        assert m.gain_margin == pytest.approx(high, rel=case.rtol)
        assert m.gain_margin_db == pytest.approx(20 * math.log10(high), rel=1e-6, abs=1e-9)
    if case.phase_crossover is not None:
        assert m.phase_crossover_rad_per_s == pytest.approx(case.phase_crossover, rel=1e-7)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_a_gain_scan_of_the_closed_loop_poles_agrees(case):
    """400 log-spaced gains over 1e-3..1e3: stable strictly inside the reported range, and the
    first scanned gain beyond either bound unstable."""
    m = margins_of(case)
    gains = np.geomspace(1e-3, 1e3, 400)
    inside = gains[(gains > m.gain_reduction_margin) & (gains < m.gain_margin)]
    assert all(stable_at(case.L, g) for g in inside)
    below, above = gains[gains < m.gain_reduction_margin], gains[gains > m.gain_margin]
    if below.size:
        assert not stable_at(case.L, below[-1])
    if above.size:
        assert not stable_at(case.L, above[0])


def _crossovers(L: ct.LTI) -> list[tuple[float, float]]:
    """(ω, PM) of every gain crossover, bracketed on a dense log grid and refined by brentq."""
    dt = L.dt if ct.isdtime(L, strict=True) else None
    top = math.pi / dt if dt else 1e4
    w = np.geomspace(1e-4, top, 4001)
    w = w[w <= top * (1 - 1e-12)] if dt else w

    def value(x: float) -> complex:
        return complex(np.asarray(L(np.exp(1j * x * dt) if dt else 1j * x)).ravel()[0])

    mag = np.abs(np.asarray(ct.frequency_response(L, w).complex).ravel()) - 1.0
    out = []
    for i in np.nonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0)[0]:
        wc = brentq(lambda x: abs(value(x)) - 1.0, w[i], w[i + 1], xtol=1e-14, rtol=1e-13)
        out.append((wc, float(180.0 - np.remainder(-np.degrees(np.angle(value(wc))), 360.0))))  # (−180, 180]
    return out


@pytest.mark.parametrize("case", [c for c in CASES if "Padé" not in c.name], ids=lambda c: c.name)
def test_the_phase_margin_is_the_smallest_at_a_gain_crossover(case):
    m = margins_of(case)
    found = _crossovers(case.L)
    if not found:
        assert math.isinf(m.phase_margin_deg) and math.isnan(m.gain_crossover_rad_per_s)
        return
    wc, pm = min(found, key=lambda c: abs(c[1]))
    assert m.gain_crossover_rad_per_s == pytest.approx(wc, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)


def test_phase_margins_in_closed_form():
    # 2/(s+1): |L| = 1 at ω = √3, phase −60°; 2/(s − 1): phase −120° there
    m = loop_margins(2 / (s + 1))
    assert m.gain_crossover_rad_per_s == pytest.approx(math.sqrt(3), rel=1e-12)
    assert m.phase_margin_deg == pytest.approx(120.0, rel=1e-12)
    m = loop_margins(2 / (s - 1))
    assert m.gain_crossover_rad_per_s == pytest.approx(math.sqrt(3), rel=1e-12)
    assert m.phase_margin_deg == pytest.approx(60.0, rel=1e-12)
    # |0.5 (1 − s)/(1 + s)| = 0.5 everywhere: no gain crossover
    m = loop_margins(0.5 * (1 - s) / (1 + s))
    assert math.isinf(m.phase_margin_deg) and math.isnan(m.gain_crossover_rad_per_s)


def test_a_gain_crossover_at_zero_frequency_has_the_margin_plus_180():
    """|L(0)| = 1 with L(0) = +1: a crossing at 0 rad/s where L's phase is 0, so 180° + 0
    wrapped into (−180°, 180°] is +180° (it was reported −180°, a negative margin for a
    stable loop). 1/(s + 1) (closed loop 1/(s + 2)) and its ZOH discretisation (L(z = 1) = 1)
    cross only there; so does explicit P force control with K_f = 1 broken at f_m, on a
    contact whose robot damping keeps |L| below 1 elsewhere: L = K_f k/(Λ s² + b s + k),
    L(0) = K_f (here b = 500 N s/m > √(2Λk) ≈ 141, so |L(jω)| < 1 for ω > 0)."""
    from forcecontrol.analysis.force_loops import ContactAxis, LoopTiming, force_loop_model
    from forcecontrol.control import ExplicitForceControl
    from forcecontrol.robots.builtin import ohkami_testbed

    loops = [1 / (s + 1), ct.c2d(1 / (s + 1), 1e-3, "zoh")]
    law = ExplicitForceControl(ohkami_testbed(), "tip", normal=[0, 1, 0], K_f=1.0)
    for timing in (LoopTiming(), LoopTiming(1e-3)):
        loops.append(force_loop_model(law, ContactAxis(1.0, 1e4, 0.0, 500.0), timing, direction=[0, 1, 0]).open_loop)
    for L in loops:
        m = loop_margins(L)
        assert m.stable
        assert abs(complex(np.asarray(L(1.0 if ct.isdtime(L, strict=True) else 0.0)).ravel()[0]) - 1.0) < 1e-9
        assert m.gain_crossover_rad_per_s == 0.0
        assert m.phase_margin_deg == 180.0


def test_a_stable_loop_broken_at_a_compensated_force_has_a_negative_phase_margin():
    """The negative margin is genuine where L(0) < 0: L = −a ω₀²/(s² + 2ζω₀ s + ω₀²), the shape
    of a loop broken at a force the law compensates (positive feedback a through the contact's
    resonance). Closed loop s² + 2ζω₀ s + (1 − a) ω₀²: stable for a < 1. The phase crossover is
    at 0 rad/s, GM = 1/a; |L| = 1 where (ω₀² − x)² + 4ζ²ω₀² x = a² ω₀⁴ (x = ω²), and there the
    margin is the phase of G = ω₀²/(s² + 2ζω₀ s + ω₀²) itself (L = −a G), negative: the smaller
    root x in magnitude of margin. With a = 0.8, ζ = 0.2, ω₀ = 100 rad/s (python-control's
    stability_margins gives the same −13.64° at 47.18 rad/s)."""
    a, zeta, w0 = 0.8, 0.2, 100.0
    L = -a * w0**2 / (s**2 + 2 * zeta * w0 * s + w0**2)
    roots = np.sqrt(np.roots([1.0, -2.0 * w0**2 + 4.0 * zeta**2 * w0**2, (1.0 - a**2) * w0**4]))

    def phase_of_G(w):
        return math.degrees(np.angle(w0**2 / ((1j * w) ** 2 + 2 * zeta * w0 * 1j * w + w0**2)))

    wc = min(roots, key=lambda w: abs(phase_of_G(w)))
    m = loop_margins(L)
    assert m.stable
    assert m.gain_margin == pytest.approx(1.0 / a, rel=1e-12) and m.phase_crossover_rad_per_s == 0.0
    assert m.gain_crossover_rad_per_s == pytest.approx(wc, rel=1e-10)
    assert m.phase_margin_deg == pytest.approx(phase_of_G(wc), abs=1e-9)
    assert -90.0 < m.phase_margin_deg < 0.0
    assert stable_at(L, 0.99 / a) and not stable_at(L, 1.01 / a)


def test_loops_unstable_at_unit_gain_have_no_margins():
    for L in (7 / (s * (s + 1) * (s + 2)), 1 / s ** 2, 1 / s ** 3, 0.5 / (s - 1), 2.5 * (1 - s) / (1 + s),
              ct.tf([1.0], [1.0, 0.0, 0.0], 0.01)):
        m = loop_margins(L)
        assert not m.stable
        assert math.isnan(m.gain_margin) and math.isnan(m.gain_reduction_margin) and math.isnan(m.phase_margin_deg)


def test_a_triple_pole_at_one_is_not_counted_unstable():
    """c2d of 2(s + 1)²/s³ as a transfer function: its triple pole at z = 1 comes out of the
    polynomial's roots spread by ~1e-5 about 1, one of them outside; none is unstable."""
    L = ct.c2d(2 * (s + 1) ** 2 / s ** 3, 0.01)
    assert np.max(np.abs(ct.poles(L))) > 1.0 + 1e-9  # the spread the count must see through
    assert loop_margins(L).open_loop_unstable_poles == 0
    assert loop_margins(ct.tf([1.0], np.poly([1.0, 1.0, 1.0, 1.2]), 0.01)).open_loop_unstable_poles == 1
    assert loop_margins(8 / ((s - 1) * (s + 2) * (s + 3))).open_loop_unstable_poles == 1


def test_a_warning_on_the_way_reaches_the_caller():
    """Nothing is silenced: a numerator whose leading coefficient vanishes against the next
    (1e-300 s + 1) makes scipy warn when the closed loop is formed, and the caller sees it."""
    from scipy.signal import BadCoefficients

    with pytest.warns(BadCoefficients, match="Badly conditioned"):
        m = loop_margins(ct.tf([1e-300, 1.0], [1.0, 2.0, 1.0]))
    assert m.stable and math.isinf(m.gain_margin)  # (s + 1)² + g: stable at every gain


@pytest.mark.parametrize("case", [c for c in CASES if c.name in ("2/(s(s+1)(s+2))", "8/((s-1)(s+2)(s+3))",
                                                                  "0.5/(z-1)")], ids=lambda c: c.name)
def test_a_crossing_the_root_finding_misses_is_caught_by_the_safeguard(case, monkeypatch):
    """With no boundary root found at all, the closed loop checked at gains inside the
    interval turns unstable, and the bounds are bisected on the closed-loop poles."""
    from forcecontrol.analysis import linear_models

    monkeypatch.setattr(linear_models, "_boundary_points", lambda P: np.zeros(0, dtype=complex))
    m = loop_margins(case.L)
    assert m.gain_reduction_margin == pytest.approx(case.low, rel=1e-9)
    assert m.gain_margin == pytest.approx(case.high, rel=1e-9)
    assert m.phase_crossover_rad_per_s == pytest.approx(case.phase_crossover, rel=1e-6)

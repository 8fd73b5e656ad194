"""The claims of the Chiaverini & Sciavicco 1988 scenarios: the measurements, the thresholds
(module constants, each with its origin) and the witnesses (the perturbations under which
each claim must fail). The readings, the measured numbers and the deviations' evidence are
in docs/scenarios/chiaverini-*.md."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, cast

import numpy as np

from ...claims import Claim, Witness, fmt
from ...sim.result import Result

if TYPE_CHECKING:  # pragma: no cover
    from .setup import (
        ChiaveriniDrift,
        ChiaveriniEquilibrium,
        ChiaveriniEventI,
        ChiaveriniEventII,
        ChiaveriniEventIII,
        ChiaveriniImpact,
    )

SOURCE = "Chiaverini & Sciavicco 1988"
DOCS = "docs/scenarios"

# -- thresholds -----------------------------------------------------------------------------
#: eq. 20's rest point: within 1 % of the distance |x_d − x_∞| position control alone would leave
REST_POINT_FRACTION = 0.01
#: eq. 21's rest force: within 1 % of |f_d|
REST_FORCE_RTOL = 0.01
#: the drift velocity (eq. 23) and the drift with friction: within 2 % (a steady drift of the
#: linear closed loop eq. 15: only the last transient's tail and the integrator's ZOH remain)
DRIFT_RTOL = 0.02
#: eq. 24 and the normal force during the drift: within 1 % of f_d,n / k and of f_d,n
DRIFT_NORMAL_RTOL = 0.01
#: the regularised Coulomb law's creep v = f_t / (μ f_n / v_reg + K_p / K_i): within 5 %
CREEP_RTOL = 0.05
#: steady values are measured as means over the last 0.2 s of the run [s]
TAIL_WINDOW_S = 0.2
#: the paper's "identical" (Figs 7, 8 at print resolution): force histories within 10 % of f_d ...
SAME_FORCE_FRACTION = 0.1
#: ... and normal speeds within 5 % of the peak approach speed
SAME_SPEED_FRACTION = 0.05
#: "settle at f_d": within 1 % of f_d over the last 0.2 s
FINAL_FORCE_FRACTION = 0.01
FINAL_WINDOW_S = 0.2
#: event (ii): the impulse deficit's slope in d, a rest-state identity (K_p/K_i): within 2 %
#: (what remains is the slow pole's unsettled tail at the end of the run)
IMPULSE_SLOPE_RTOL = 0.02
#: event (iii)'s "much higher": at least twice the parallel scheme's force
MUCH_HIGHER_RATIO = 2.0
#: event (iii)'s "reduces the contact force": the parallel impact peak at most the hybrid's
REDUCES_RATIO = 1.0
#: "this fact is emphasised when impact velocities are not negligible" (Fig. 10 against Fig. 9):
#: the reduction exists at the fastest plan (hybrid/parallel impact peaks at least REDUCES_RATIO)
#: and the hybrid/parallel ratio there is at least 10 % above the slowest plan's (the project's
#: reading: a change the force plots would show, the 10 % of f_d that reads their "identical",
#: SAME_FORCE_FRACTION)
EMPHASIS_RATIO = 1.1
#: the deviation's companion, "the same ratio at every impact speed" with the wall met in the
#: cruise: largest over smallest ratio at most 1.02. The two loops are linear at a fixed
#: configuration; the arm's mobility (M_d Λ⁻¹)_nn, which enters only the hybrid loop, falls by
#: 1.0 % over the 8.5 mm the fastest cruise impact penetrates (0.8 % of its contact stiffness
#: K_p + (M_d Λ⁻¹)_nn k); 2 % is about twice that. Set after the study was seen; it leaves out
#: the terms in the speed squared and the sampling, and holds only while the fastest plan's
#: deceleration stays clear of the impact
CRUISE_SPREAD = 1.02


# -- measurements ---------------------------------------------------------------------------
def tail_velocity(r: Result) -> np.ndarray:
    """The tip's mean velocity (3,) [m/s] in W over the last TAIL_WINDOW_S of the run."""
    sel = r.t >= r.t[-1] - TAIL_WINDOW_S
    v = np.gradient(r["p_tip"], r.t, axis=0)
    return v[sel].mean(axis=0)


def tail_mean(r: Result, column: str) -> np.ndarray:
    sel = r.t >= r.t[-1] - TAIL_WINDOW_S
    return r[column][sel].mean(axis=0)


def impact_peak(t: np.ndarray, f: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """The impact peak: the largest contact force f [N] over the impact's compression, and its
    time [s]; (0, nan) without contact. The compression runs from first contact (the first
    sample with f > 0) until the wall has taken the arm's approach speed v [m/s] along the
    normal: its first local minimum after contact below half its value there (just past the
    zero crossing where the arm rebounds, the force then falling; where a position loop keeps
    pushing toward a planned end beyond the wall, the speed falls to the creep of that push
    instead). What follows (the push's
    quasi-static force, the rebound, the switch) is not the impact's. Without such a minimum,
    the run's end."""
    on = np.flatnonzero(f > 0.0)
    if not on.size:
        return 0.0, float("nan")
    i0 = int(on[0])
    half = 0.5 * v[i0]
    end = len(f) - 1
    for j in range(i0 + 1, len(f) - 1):
        if v[j] < half and v[j] <= v[j - 1] and v[j] < v[j + 1]:
            end = j
            break
    k = i0 + int(np.argmax(f[i0:end + 1]))
    return float(f[k]), float(t[k])


def pre_switch_peak(sc, t: np.ndarray, f: np.ndarray) -> float:
    """The largest contact force [N] before the planned contact (the hybrid switch at T),
    the phase where the hybrid scheme is still position controlled along the normal."""
    m = t < sc.line_time_s
    return float(f[m].max()) if m.any() else 0.0


def _same(name: str, sc, hist_p, hist_h, source: str) -> Claim:
    """The paper's "identical" (event (i)'s measure): force and speed histories along the
    normal of the two schemes within SAME_FORCE_FRACTION f_d and SAME_SPEED_FRACTION of the
    peak approach speed."""
    (f_p, v_p), (f_h, v_h) = hist_p, hist_h
    f_d = sc.desired_normal_force_N
    v_peak = float(np.max(np.abs(v_p)))
    return Claim.all_of(name, [
        Claim.at_most("forces", float(np.max(np.abs(f_p - f_h))), SAME_FORCE_FRACTION * f_d, unit="N",
                      what=f"largest |f_parallel − f_hybrid|, {SAME_FORCE_FRACTION:.0%} of f_d:", source=source),
        Claim.at_most("speeds", float(np.max(np.abs(v_p - v_h))), SAME_SPEED_FRACTION * v_peak, unit="m/s",
                      what=f"largest |v_parallel − v_hybrid|, {SAME_SPEED_FRACTION:.0%} of the peak speed:", source=source),
    ], source=source)


def feed_forward_bound(sc) -> float:
    """The two laws in contact differ by the feed-forward (K_p/k) f_d(t) (module docs): the
    force difference it makes is K_p s/den(s) applied to f_d, at low frequency
    K_p ḟ_d/(K_i k). Its bound for the quintic rise (peak rate 15/8 f_d/τ) [N]."""
    rate = 1.875 * sc.desired_normal_force_N / sc.force_rise_s
    return sc.K_p * rate / (sc.K_i * sc.wall_stiffness)


# -- chiaverini-equilibrium ----------------------------------------------------------------
def equilibrium_claims(sc: ChiaveriniEquilibrium, result: Result, companions: dict[str, Result]) -> list[Claim]:
    _, _, _n, _t, x_o, x_d, f_d, K = sc.geometry()
    Kp = np.linalg.pinv(K)
    x_inf = Kp @ f_d + (np.eye(3) - Kp @ K) @ x_d + Kp @ K @ x_o
    x, f = tail_mean(result, "p_tip"), tail_mean(result, "h_true_wall")[:3]
    scale = float(np.linalg.norm(x_d - x_inf))
    return [
        Claim.within("the rest point is eq. 20 (Moore–Penrose form)", x[:2], x_inf[:2],
                     atol=REST_POINT_FRACTION * scale, unit="m",
                     of=f"eq. 20's x_∞ ({REST_POINT_FRACTION:.0%} of |x_d − x_∞| = {fmt(scale, 3)} m)",
                     source=f"{SOURCE}, eq. 20 (re-derived: only K⁺K x_o)"),
        Claim.within("the rest force is f_d, eq. 21", f[:2], f_d[:2], rtol=REST_FORCE_RTOL, unit="N",
                     source=f"{SOURCE}, eq. 21", details={"gains_inside_the_routh_bound": sc._stable()}),
    ]


EQUILIBRIUM_WITNESSES = (
    Witness("the rest point is eq. 20 (Moore–Penrose form)", {"desired_tangential_force_N": 2.0},
            "f_d ∉ R(K): no rest point exists, the end effector drifts along the wall (eq. 22)"),
    Witness("the rest force is f_d, eq. 21", {"sensor_bias_N": 1.0},
            "a 1 N force-sensor bias along the normal: the integral regulates the measured force to f_d, "
            "so the true contact force rests 1 N off it"),
)


# -- chiaverini-drift ------------------------------------------------------------------------
DRIFT_V = "the drift velocity is eq. 23, v = (K_i/K_p) P_N f_d"
DRIFT_LINE = "the drift line is eq. 24, ξ = x_o + K⁺ f_d + N(K)"
DRIFT_FN = "the normal force during the drift is f_d,n (eq. 21 in R(K))"
INSIDE = "friction, inside the cone: no drift, only the regularised law's creep"
OUTSIDE = "friction, outside the cone: drift at (K_i/K_p)(|f_d,t| − μ f_d,n)"


def drift_claims(sc: ChiaveriniDrift, result: Result, companions: dict[str, Result]) -> list[Claim]:
    _, _, n, t, x_o, _, f_d, _ = sc.geometry()
    k = sc.wall_stiffness
    ratio = sc.K_i / sc.K_p
    P_N = np.eye(3) - np.outer(n, n)  # the paper's wall: rank K = 1, N(K) the plane
    v = tail_velocity(result)
    v_pred = ratio * P_N @ f_d
    depth = float(n @ (tail_mean(result, "p_tip") - x_o))
    f_n = float(n @ tail_mean(result, "h_true_wall")[:3])
    claims = [
        Claim.within(DRIFT_V, v[:2], v_pred[:2], rtol=DRIFT_RTOL, unit="m/s", source=f"{SOURCE}, eq. 23 (re-derived)"),
        Claim.within(DRIFT_LINE, depth, float(n @ f_d) / k, rtol=DRIFT_NORMAL_RTOL, unit="m",
                     of="n·K⁺f_d = f_d,n / k (the tip's depth below the wall's rest plane)", source=f"{SOURCE}, eq. 24"),
        Claim.within(DRIFT_FN, f_n, float(n @ f_d), rtol=DRIFT_NORMAL_RTOL, unit="N",
                     source=f"{SOURCE}, eqs 21, 24", details={"true_contact_force": "h_true_wall"}),
    ]
    for label, r in companions.items():
        comp = cast("ChiaveriniDrift", sc.companions()[label])  # a copy of sc (dataclasses.replace)
        mu, fn, ft = comp.friction_mu, comp.desired_normal_force_N, comp.desired_tangential_force_N
        v_t = float(tail_velocity(r) @ t)
        cone = {"mu_f_n_N": mu * fn, "f_t_N": ft, "drift_without_friction_m_per_s": ratio * ft}
        if label.startswith("friction, inside"):
            creep = ft / (mu * fn / comp.friction_v_reg + sc.K_p / sc.K_i)
            claims.append(Claim.within(INSIDE, v_t, creep, rtol=CREEP_RTOL, unit="m/s",
                                       of="the creep f_t / (μ f_n / v_reg + K_p/K_i)",
                                       source=f"{SOURCE}, §4 (friction cone); regularised Coulomb law", details=cone))
        else:
            claims.append(Claim.within(OUTSIDE, v_t, ratio * (ft - mu * fn), rtol=DRIFT_RTOL, unit="m/s",
                                       source=f"{SOURCE}, eq. 23 with Coulomb friction (re-derived)", details=cone))
    return claims


DRIFT_WITNESSES = (
    Witness(DRIFT_V, {"wall_tangential_stiffness": 5000.0, "cone_friction_mu": 0.0},
            "a wall that also resists along itself (rank K = 2): f_d's tangential part is then in R(K) and the "
            "tip rests instead of drifting"),
    Witness(DRIFT_LINE, {"sensor_bias_N": 1.0, "cone_friction_mu": 0.0},
            "a 1 N force-sensor bias b along the normal: the integral regulates the measured force, so the true "
            "force is off f_d,n by b and the tip rides b/k off the depth f_d,n/k"),
    Witness(DRIFT_FN, {"sensor_bias_N": 1.0, "cone_friction_mu": 0.0},
            "a 1 N force-sensor bias along the normal: the integral regulates the measured force to f_d,n, the "
            "true one rests 1 N off it"),
    Witness(INSIDE, {"cone_friction_mu": 0.1, "outside_tangential_N": 0.0},
            "μ = 0.1: the 2 N load is outside the cone μ f_n = 1 N, the tip drifts at (K_i/K_p)(f_t − μ f_n)"),
    Witness(OUTSIDE, {"cone_friction_mu": 1.0, "inside_tangential_N": 0.0},
            "μ = 1: the 8 N load is inside the cone μ f_n = 10 N, the tip sticks (creeps)"),
)


# -- the case study: events (i)-(iii) and the impact (Figs 7-10) -----------------------------
SAME_I = "with the force rise slow against the integral (K_p max ḟ_d/(K_i k) ≪ f_d), parallel and hybrid give the same velocities and forces"
SETTLE_II = "both schemes settle at the desired force"
SLOPE_II = ("the schemes differ by the parallel position loop's pull K_p d: the parallel impulse deficit "
            "∫(f_hybrid − f_parallel) dt is K_p (d + f_d/k)/K_i, of slope K_p/K_i in d")
SAME_II = "parallel and hybrid are again identical (the paper's Fig. 8)"
HIGHER_III = "before the switch, hybrid reaches a much higher contact force than parallel (the stiff position loop pushing)"
IMPACT_III = "the parallel force loop (f_d = 0) reduces the impact force below the hybrid's"
FIG10_REDUCES = ("at a non-negligible impact velocity (Fig. 10) the parallel force loop keeps the impact force "
                 "below the hybrid's")
EMPHASISED = ("the parallel scheme's reduction of the impact force grows with the impact velocity: the "
              "hybrid/parallel impact-force ratio at least 1 at the fastest plan and growing (the paper's "
              "'emphasised', Fig. 10 against Fig. 9)")
CRUISE_SAME = ("with the wall met in the plan's cruise the hybrid/parallel impact-force ratio is the same at every "
               "impact velocity (the deviation's companion)")


def event_i_claims(sc: ChiaveriniEventI, result: Result, companions: dict[str, Result]) -> list[Claim]:
    hybrid = companions.get("hybrid")
    if hybrid is None:
        return []
    hp, hh = sc._histories(result), sc._histories(hybrid)
    c = _same(SAME_I, sc, hp, hh, source=f"{SOURCE}, case study, event (i), Fig. 7")
    return [replace(c, value={**c.value, "feed_forward_bound_N": fmt(feed_forward_bound(sc)),
                              "force_rise_s": sc.force_rise_s})]


EVENT_I_WITNESSES = (
    Witness(SAME_I, {"force_rise_s": 0.03},
            "a 30 ms force rise: the laws differ by the feed-forward (K_p/k) f_d(t), whose effect "
            "K_p ḟ_d/(K_i k) ≈ 6 N is no longer small against f_d"),
)


def event_ii_claims(sc: ChiaveriniEventII, result: Result, companions: dict[str, Result]) -> list[Claim]:
    if not {"hybrid", "parallel 2d", "hybrid 2d"} <= set(companions):
        return []
    src = f"{SOURCE}, case study, event (ii), Fig. 8"
    f_d, d = sc.desired_normal_force_N, sc.wall_shift_m
    (f_p, v_p), (f_h, v_h) = sc._histories(result), sc._histories(companions["hybrid"])
    f_p2, f_h2 = sc._histories(companions["parallel 2d"])[0], sc._histories(companions["hybrid 2d"])[0]
    late = result.t >= result.t[-1] - FINAL_WINDOW_S
    final = max(float(np.max(np.abs(f_p[late] - f_d))), float(np.max(np.abs(f_h[late] - f_d))))
    df, df2 = float(np.max(np.abs(f_p - f_h))), float(np.max(np.abs(f_p2 - f_h2)))
    J = float(np.trapezoid(f_h - f_p, result.t))
    J2 = float(np.trapezoid(f_h2 - f_p2, companions["parallel 2d"].t))
    k = sc.wall_stiffness
    paper = _same(SAME_II, sc, (f_p, v_p), (f_h, v_h), source=src)
    return [
        Claim.at_most(SETTLE_II, final, FINAL_FORCE_FRACTION * f_d, unit="N",
                      what=f"the largest |f − f_d| of either scheme over the last {FINAL_WINDOW_S:g} s", source=src),
        Claim.all_of(SLOPE_II, [
            Claim.within("impulse deficit at d", J, sc.K_p * (d + f_d / k) / sc.K_i, rtol=IMPULSE_SLOPE_RTOL, unit="N s",
                         of="K_p (d + f_d/k) / K_i", source=src),
            Claim.within("its slope in d", (J2 - J) / d, sc.K_p / sc.K_i, rtol=IMPULSE_SLOPE_RTOL, unit="N s/m",
                         of="K_p/K_i", source=src,
                         details={"d_m": d, "impulse_deficit_at_2d_N_s": J2, "max_force_difference_N": df,
                                  "at_2d_N": df2, "K_p_d_N": sc.K_p * d}),
        ], source=f"{src}; eqs 13, 15 at rest"),
        Claim.deviation(paper, reason=(
            "the paper reports the schemes 'again identical' with the wall d beyond the planned point; the laws "
            "(eqs 13 and the hybrid law) do not give it: after the planned end the parallel scheme keeps its "
            "position loop, which resists the approach beyond x_d and pulls back by K_p d in contact, while the "
            "hybrid one is in pure force control; the histories differ by about K_p d (the slope claim) and "
            "coincide only when K_p d ≪ f_d, a condition the paper does not state"),
            evidence=f"{DOCS}/chiaverini-event-ii.md#again-identical"),
    ]


EVENT_II_WITNESSES = (
    Witness(SETTLE_II, {"sensor_bias_N": 1.0},
            "a 1 N force-sensor bias along the normal: both integrals regulate the measured force, the true one "
            "settles 1 N off f_d"),
    Witness(SLOPE_II, {"hybrid_switch_delay_s": 10.0},
            "the hybrid selection switched too late (after the run): the hybrid stays position controlled at "
            "the planned end, short of the wall, and never exerts a force; the impulse balance of the two "
            "integrals at rest (I_hybrid = 0, I_parallel = K_p (d + f_d/k)/K_i) no longer applies"),
    Witness(SAME_II, {"wall_shift_m": 0.0001}, expect="reproduced",
            why="d = 0.1 mm, K_p d = 0.25 N ≪ f_d: the pull is negligible and the schemes coincide by event (i)'s "
                "measure, as the deviation's reason says"),
)


def event_iii_claims(sc: ChiaveriniEventIII, result: Result, companions: dict[str, Result]) -> list[Claim]:
    hybrid = companions.get("hybrid")
    if hybrid is None:
        return []
    src = f"{SOURCE}, case study, event (iii), Fig. 9"
    f_p, v_p = sc._histories(result)
    f_h, v_h = sc._histories(hybrid)
    imp_p, t_p = impact_peak(result.t, f_p, v_p)
    imp_h, t_h = impact_peak(hybrid.t, f_h, v_h)
    on = np.flatnonzero(f_p > 0.0)
    v_imp = float(v_p[on[0]]) if on.size else float("nan")
    return [
        Claim.ratio_at_least(HIGHER_III, pre_switch_peak(sc, hybrid.t, f_h), pre_switch_peak(sc, result.t, f_p),
                             ratio=MUCH_HIGHER_RATIO, labels=("hybrid_peak_before_switch_N", "parallel_peak_before_switch_N"),
                             source=src, details={"switch_s": sc.line_time_s}),
        Claim.ratio_at_least(IMPACT_III, imp_h, imp_p, ratio=REDUCES_RATIO,
                             labels=("hybrid_impact_peak_N", "parallel_impact_peak_N"), source=src,
                             details={"impact_speed_m_per_s": v_imp, "parallel_peak_s": t_p, "hybrid_peak_s": t_h,
                                      "K_f": sc.K_f, "M_d_Lambda_inv_nn": sc.arm_mobility_at_impact(result)}),
    ]


_WEAK_FORCE_LOOP = ("K_f = 1, below the arm's own (M_d Λ⁻¹)_nn ≈ 2.1 along the normal: the parallel force loop "
                    "resists penetration less than the hybrid arm's inertia does (without the f_e compensation)")

EVENT_III_WITNESSES = (
    Witness(HIGHER_III, {"wall_shift_m": 0.0},
            "the wall where planned: no contact before the switch, so no stiff position loop pushes into it"),
    Witness(IMPACT_III, {"K_f": 1.0}, _WEAK_FORCE_LOOP),
)


def impact_claims(sc: ChiaveriniImpact, result: Result, companions: dict[str, Result]) -> list[Claim]:
    """Fig. 10 at the fastest plan (the parallel impact peak below the hybrid's); the paper's
    "emphasised" read as the reduction existing at the fastest plan and the hybrid/parallel
    ratio of the impact peaks growing by EMPHASIS_RATIO from the slowest plan to the fastest (a
    deviation: docs/scenarios/chiaverini-impact.md); its companion, the ratio the same on every
    plan with the wall met in the cruise. The gap in N is not claimed: it grows with the impact
    speed for any two linear schemes."""
    rows = impact_rows(sc, companions)
    if not rows:
        return []
    rows.sort(key=lambda r: r["impact_speed_m_per_s"])
    fast = rows[-1]
    src = f"{SOURCE}, case study, event (iii) and Fig. 10"
    by_plan = {f"{r['line_time_s']:g}": r for r in rows}
    ratios = [r["impact_peak_hybrid_N"] / r["impact_peak_parallel_N"] for r in rows]
    # the trapezoid's deceleration covers the line's last accel_fraction/(2 (1 − accel_fraction)) = 1/6
    past = -sc.wall_shift_m - sc.line_m / 6.0
    decel = f"it starts {past * 1e3:.2g} mm past the wall" if past > 0 else "it has begun before the wall"
    paper = Claim.all_of(EMPHASISED, [
        Claim.ratio_at_least("a reduction at the fastest plan", fast["impact_peak_hybrid_N"],
                             fast["impact_peak_parallel_N"], ratio=REDUCES_RATIO, source=src,
                             labels=("hybrid_impact_peak_N", "parallel_impact_peak_N")),
        Claim.ratio_at_least("growing from the slowest plan", ratios[-1], ratios[0], ratio=EMPHASIS_RATIO, source=src,
                             labels=("fastest plan's hybrid/parallel impact peaks", "slowest plan's"),
                             details={"impact_speeds_m_per_s": [r["impact_speed_m_per_s"] for r in rows],
                                      "ratios_by_impact_speed": ratios, "gaps_N": [r["gap_N"] for r in rows]}),
    ], source=src)
    claims = [
        Claim.ratio_at_least(FIG10_REDUCES, fast["impact_peak_hybrid_N"], fast["impact_peak_parallel_N"],
                             ratio=REDUCES_RATIO, labels=("hybrid_impact_peak_N", "parallel_impact_peak_N"), source=src,
                             details={"impact_speed_m_per_s": fast["impact_speed_m_per_s"], "by_line_time_s": by_plan,
                                      "K_f": sc.K_f}),
        Claim.deviation(paper, reason=(
            "after event (iii) the paper writes that the force loop's reduction of the impact force 'is emphasised "
            "when impact velocities are not negligible (Fig. 10)'; in N the gap does grow, but only because both "
            "peaks scale with the impact speed (both closed loops are linear in contact, eq. 15 with f_e = K(x − x_o) "
            "and the hybrid's position loop on the arm's uncompensated mobility), which any pair of schemes "
            "shows. In ratio the reduction is not emphasised: while the impact lies in the plan's cruise the "
            "hybrid/parallel ratio of the peaks is a constant of the two loops, the same at every speed (the "
            "companion claim), near the ratio s of the two contact stiffnesses, (K_p + K_f k)/(K_p + (M_d Λ⁻¹)_nn k), "
            "that sets the position loop's push; on faster plans the deceleration "
            f"({decel}) reaches into the impact, takes away that push, and the ratio moves toward the free "
            "impact's, about √s. A reduction exists only where s > 1, and then √s < s: in this model the ratio "
            "cannot grow with the speed wherever there is a reduction to emphasise, neither in the cruise nor in "
            f"the deceleration (here {' / '.join(f'{x:.3g}' for x in ratios)} from the slowest plan to the "
            "fastest). It grows only in a narrow window where the impact meets the plan's acceleration: a wall "
            "at most about 5 mm from the line's start (2 mm: growth 1.36; 5 mm: 1.11; 8-15 mm: 0.97-1.01, though "
            "the acceleration covers 16.7 mm) with the fastest plan near 0.2 s (0.1 s: 1.004; 0.3 s: 1.04). There "
            "the hybrid peak comes about 47 ms after contact, once the acceleration is over: it is the position "
            "loop's push behind a reference still speeding up, and the impact speeds are lower (0.24 m/s at the "
            "fastest plan, against 0.67 m/s here). No condition tied to the impact velocity itself restores the "
            "paper's statement in this model; the witness (the wall 2 mm from the start) shows the window only"),
            evidence=f"{DOCS}/chiaverini-impact.md#emphasised"),
    ]
    cruise = impact_rows(sc, companions, cruise=True)
    if cruise:
        c_ratios = [r["impact_peak_hybrid_N"] / r["impact_peak_parallel_N"]
                    for r in sorted(cruise, key=lambda r: r["impact_speed_m_per_s"])]
        claims.append(Claim.at_most(
            CRUISE_SAME, max(c_ratios) / min(c_ratios), CRUISE_SPREAD, source=f"{src}; eq. 15 (linear in contact)",
            what=f"largest over smallest hybrid/parallel impact peaks, the wall {-sc.cruise_wall_shift_m * 1e3:g} mm "
                 "short of the planned end:",
            details={"impact_speeds_m_per_s": [r["impact_speed_m_per_s"] for r in
                                               sorted(cruise, key=lambda r: r["impact_speed_m_per_s"])],
                     "ratios_by_impact_speed": c_ratios}))
    return claims


def impact_rows(sc: ChiaveriniImpact, companions: dict[str, Result], *, cruise: bool = False) -> list[dict]:
    """Per approach time T: the impact speed and both schemes' impact peaks (over the impact's
    compression, :func:`impact_peak`) and peaks before the switch; ``cruise``: those of the
    runs with the wall met in the plan's cruise (``cruise_wall_shift_m``)."""
    rows = []
    for T in sc.line_times_s:
        key_p, key_h = sc.companion_key("parallel", T, cruise), sc.companion_key("hybrid", T, cruise)
        if key_p not in companions or key_h not in companions:
            return []
        comp = cast("ChiaveriniImpact", sc.companions()[key_p])  # a copy of sc (dataclasses.replace)
        f_p, v_p = comp._histories(companions[key_p])
        f_h, v_h = comp._histories(companions[key_h])
        t_p, t_h = companions[key_p].t, companions[key_h].t
        on = np.flatnonzero(f_p > 0.0)
        imp_p, imp_h = impact_peak(t_p, f_p, v_p)[0], impact_peak(t_h, f_h, v_h)[0]
        rows.append({"line_time_s": T, "impact_speed_m_per_s": float(v_p[on[0]]) if on.size else float("nan"),
                     "impact_peak_parallel_N": imp_p, "impact_peak_hybrid_N": imp_h, "gap_N": imp_h - imp_p,
                     "before_switch_parallel_N": pre_switch_peak(comp, t_p, f_p),
                     "before_switch_hybrid_N": pre_switch_peak(comp, t_h, f_h)})
    return rows


#: the deviation's witness's wall [m]: 2 mm from the line's start, met while the plan still
#: accelerates (the line's first sixth) on every plan
ACCELERATING_WALL_SHIFT_M = -0.098

IMPACT_WITNESSES = (
    Witness(FIG10_REDUCES, {"K_f": 1.0}, _WEAK_FORCE_LOOP + ": at the fastest plan too the parallel peak is the higher"),
    Witness(EMPHASISED, {"wall_shift_m": ACCELERATING_WALL_SHIFT_M}, expect="reproduced",
            why="the wall 2 mm from the line's start, met while the plan still accelerates: the hybrid's peak, "
                "some 47 ms after contact, is its position loop's push behind a reference still speeding up, and "
                "it grows over the plans 0.2-1 s, so the reduction exists and grows. A narrow window (the reason's "
                "map: a wall within about 5 mm of the start, the fastest plan near 0.2 s), not the paper's impact "
                "velocity: the cruise and the deceleration cannot give it"),
    Witness(CRUISE_SAME, {"cruise_wall_shift_m": -0.02},
            "the companion's wall where the scenario's is, 3.3 mm before the plan's deceleration: on the fastest "
            "plan the deceleration reaches the impact and takes away the push, and the ratio falls"),
)

"""The claims of the Chiaverini & Sciavicco 1988 scenarios, with their thresholds and witnesses."""

from __future__ import annotations

import numpy as np

from ...sim.result import Result
from ..base import Claim

SOURCE = "Chiaverini & Sciavicco 1988"


def equilibrium_claims(sc, result: Result, companions: dict[str, Result]):
    _, _, n, t, x_o, x_d, f_d, K = sc.geometry()
    Kp = np.linalg.pinv(K)
    x_inf = Kp @ f_d + (np.eye(3) - Kp @ K) @ x_d + Kp @ K @ x_o
    x, f = result["p_tip"][-1], result["h_true_wall"][-1, :3]
    ex = float(np.linalg.norm(x - x_inf) / np.linalg.norm(x_d - x_inf))  # relative to where position control would go
    ef = float(np.linalg.norm(f - f_d) / np.linalg.norm(f_d))
    return [
        Claim("the rest point is eq. 20 (Moore–Penrose form)", ex <= 0.01,
              {"x_m": x[:2].round(7).tolist(), "predicted_m": x_inf[:2].round(7).tolist(), "relative_error": ex},
              "within 1 % of |x_d − x_∞|", f"{SOURCE}, eq. 20"),
        Claim("the rest force is f_d, eq. 21", ef <= 0.01,
              {"f_N": f[:2].round(6).tolist(), "f_d_N": f_d[:2].round(6).tolist(), "relative_error": ef,
               "gains_inside_the_routh_bound": sc._stable()},
              "within 1 % of |f_d|", f"{SOURCE}, eq. 21"),
    ]


def drift_claims(sc, result: Result, companions: dict[str, Result]):
    _, _, n, t, _, _, f_d, _ = sc.geometry()
    ratio = sc.K_i / sc.K_p
    v = sc._tail_velocity(result)
    v_pred = ratio * (f_d - (f_d @ n) * n)
    err = float(np.linalg.norm(v - v_pred) / np.linalg.norm(v_pred))
    claims = [Claim("the drift velocity is eq. 23, v = (K_i/K_p) P_N f_d", err <= 0.02,
                    {"v_m_per_s": v[:2].round(7).tolist(), "predicted_m_per_s": v_pred[:2].round(7).tolist(), "relative_error": err},
                    "within 2 %", f"{SOURCE}, eq. 23 (re-derived)")]
    for name, r in companions.items():
        comp = sc.companions()[name]
        mu, f_n, f_t = comp.friction_mu, comp.desired_normal_force_N, comp.desired_tangential_force_N
        v_t = float(sc._tail_velocity(r) @ t)
        if f_t < mu * f_n:
            creep = f_t / (mu * f_n / comp.friction_v_reg + sc.K_p / sc.K_i)
            claims.append(Claim(f"{name}: no drift, only the regularised law's creep", abs(v_t - creep) <= 0.05 * creep,
                                {"v_along_wall_m_per_s": v_t, "creep_bound_m_per_s": creep,
                                 "drift_without_friction_m_per_s": ratio * f_t},
                                "the speed along the wall is the regularised Coulomb law's creep, within 5 %",
                                f"{SOURCE}, §4 (friction cone)"))
        else:
            v_pred_t = ratio * (f_t - mu * f_n)
            e = abs(v_t - v_pred_t) / v_pred_t
            claims.append(Claim(f"{name}: drift at (K_i/K_p)(|f_d,t| − μ f_d,n)", e <= 0.02,
                                {"v_along_wall_m_per_s": v_t, "predicted_m_per_s": v_pred_t, "relative_error": e},
                                "within 2 %", f"{SOURCE}, eq. 23 with friction (re-derived)"))
    return claims


def eventi_claims(sc, result: Result, companions: dict[str, Result]):
    hybrid = companions.get("hybrid")
    if hybrid is None:
        return []
    f_p, v_p = sc._histories(result)
    f_h, v_h = sc._histories(hybrid)
    df = float(np.max(np.abs(f_p - f_h)))
    dv = float(np.max(np.abs(v_p - v_h)))
    v_peak = float(np.max(np.abs(v_p)))
    f_d = sc.desired_normal_force_N
    return [Claim("parallel and hybrid give the same velocities and forces",
                  df <= sc.same_force_fraction * f_d and dv <= sc.same_speed_fraction * v_peak,
                  {"max_force_difference_N": round(df, 4), "max_speed_difference_m_per_s": round(dv, 5),
                   "peak_force_parallel_N": round(float(f_p.max()), 4), "peak_force_hybrid_N": round(float(f_h.max()), 4)},
                  f"force histories within {sc.same_force_fraction:.0%} of f_d and speeds within "
                  f"{sc.same_speed_fraction:.0%} of the peak approach speed", sc.source)]


def eventii_claims(sc, result: Result, companions: dict[str, Result]):
    if not {"hybrid", "parallel 2d", "hybrid 2d"} <= set(companions):
        return []
    f_d = sc.desired_normal_force_N
    f_p, v_p = sc._histories(result)
    f_h, v_h = sc._histories(companions["hybrid"])
    f_p2 = sc._histories(companions["parallel 2d"])[0]
    f_h2 = sc._histories(companions["hybrid 2d"])[0]
    late = result.t >= result.t[-1] - 0.2
    final = {"parallel_N": float(np.max(np.abs(f_p[late] - f_d))), "hybrid_N": float(np.max(np.abs(f_h[late] - f_d)))}
    df, df2 = float(np.max(np.abs(f_p - f_h))), float(np.max(np.abs(f_p2 - f_h2)))
    dv = float(np.max(np.abs(v_p - v_h)))
    v_peak = float(np.max(np.abs(v_p)))
    ratio = df2 / df
    paper_same = df <= sc.same_force_fraction * f_d and dv <= sc.same_speed_fraction * v_peak
    return [
        Claim("both schemes settle at the desired force", max(final.values()) <= sc.final_force_fraction * f_d,
              {"largest_final_error": {k: round(v, 5) for k, v in final.items()}},
              f"within {sc.final_force_fraction:.0%} of f_d over the last 0.2 s", sc.source),
        Claim("the schemes differ by the parallel position loop's pull K_p d: doubling d doubles the difference",
              abs(ratio - 2.0) <= sc.linearity_tolerance * 2.0,
              {"max_force_difference_N": round(df, 4), "at_2d_N": round(df2, 4), "ratio": round(ratio, 3),
               "K_p_d_N": round(sc.K_p * sc.wall_shift_m, 4), "max_speed_difference_m_per_s": round(dv, 5),
               "paper_identical_with_event_i_tolerances": paper_same},
              f"ratio 2 to within {sc.linearity_tolerance:.0%}", f"{sc.source}; eqs 13, 15"),
    ]


def eventiii_claims(sc, result: Result, companions: dict[str, Result]):
    hybrid = companions.get("hybrid")
    if hybrid is None:
        return []
    peak_p = float(sc._histories(result)[0].max())
    peak_h = float(sc._histories(hybrid)[0].max())
    return [Claim("hybrid reaches a much higher contact force than parallel", peak_h >= sc.much_higher_ratio * peak_p,
                  {"peak_force_parallel_N": round(peak_p, 4), "peak_force_hybrid_N": round(peak_h, 4),
                   "ratio": round(peak_h / peak_p, 3)},
                  f"the hybrid peak at least {sc.much_higher_ratio:g} × the parallel peak", sc.source)]


def impact_claims(sc, result: Result, companions: dict[str, Result]):
    if not companions:
        return []
    rows = []
    for d in sc.wall_nearer_m:
        f_p, v_p = sc._histories(companions[f"parallel {d * 1e3:g} mm"])
        f_h, _ = sc._histories(companions[f"hybrid {d * 1e3:g} mm"])
        touched = np.flatnonzero(f_p > 0.0)
        v_impact = float(v_p[touched[0]]) if touched.size else float("nan")
        rows.append((d, v_impact, float(f_p.max()), float(f_h.max())))
    speeds = [r[1] for r in rows]
    gaps = [r[3] - r[2] for r in rows]
    ordered = all(b > a for a, b in zip(speeds, speeds[1:]))
    growing = all(b > a for a, b in zip(gaps, gaps[1:]))
    return [Claim("the gap between the schemes grows as the wall is met earlier on the plan, at a higher impact speed "
                  "(and with more planned overshoot beyond it)", ordered and growing,
                  {"by_wall_nearer_mm": {f"{d * 1e3:g}": {"impact_speed_m_per_s": round(v, 4),
                                                           "peak_force_parallel_N": round(fp, 3),
                                                           "peak_force_hybrid_N": round(fh, 3),
                                                           "gap_N": round(fh - fp, 3)}
                                         for d, v, fp, fh in rows}},
                  "impact speeds increasing with the wall's distance and the hybrid − parallel peak-force "
                  "gap increasing strictly with them", sc.source)]

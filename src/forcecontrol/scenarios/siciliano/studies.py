"""Studies of the Siciliano & Villani scenarios: measured numbers the pages quote beside the
claims (design variants of force regulation), each a function returning a markdown table,
written into ``<!-- generated: study:NAME -->`` blocks by ``python -m forcecontrol.docs
--studies`` (:mod:`forcecontrol.docs`)."""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from .claims import SicilianoForceRegulation, SicilianoParallel, force_error_integral

ENHANCES = "dynamic compensation enhances the force transient (§4.1, after eq. 67)"

#: (what, loop_rate [1/s], proportional_time_s [s], inner_stiffness [1/s²], inner_damping [1/s])
FORCE_REGULATION_DESIGNS = (("PI (T_F = 0.05 s) at 10 1/s, inner loop 400 1/s², 40 1/s (the scenario's)", 10.0, 0.05, 400.0, 40.0),
                            ("pure I at 10 1/s, inner loop 400, 40", 10.0, 0.0, 400.0, 40.0),
                            ("pure I at 10 1/s, inner loop 2500, 100", 10.0, 0.0, 2500.0, 100.0),
                            ("PI at 10 1/s, inner loop 2500, 100", 10.0, 0.05, 2500.0, 100.0),
                            ("pure I at 30 1/s, inner loop 2500, 100 (the deviation's witness)", 30.0, 0.0, 2500.0, 100.0))
#: the static law's K_Pp [N/m] of the feedforward study: its share k/(K_Pp + k) of f_d from 91 % to
#: 9 % (50 000: the companion claim's witness)
FEEDFORWARD_K_PP = (500.0, 2000.0, 20000.0, 50000.0)


def force_regulation_designs() -> str:
    """The force error's integral ∫|Δf| dt / f_d (the enhancement claim's measure), with the
    2 % settling time and the overshoot, of the normal force under static and dynamic
    compensation, for the scenario's design and variants."""
    base = SicilianoForceRegulation()
    lines = ["| design | static ∫\\|Δf\\| dt / f_d (2 % settling, overshoot) | dynamic | static / dynamic |",
             "|---|---|---|---|"]
    for what, rate, T_F, K, D in FORCE_REGULATION_DESIGNS:
        run = replace(base, loop_rate=rate, proportional_time_s=T_F, inner_stiffness=K, inner_damping=D).run()
        v = next(c for c in run.claims if c.name == ENHANCES).value
        st, dy = v["static"], v["dynamic"]
        lines.append(f"| {what} | {st['force_error_integral_s']:.3g} s ({st['force_settling_s']:.3g} s, "
                     f"{st['force_overshoot']:.0%}) | {dy['force_error_integral_s']:.3g} s ({dy['force_settling_s']:.3g} s, "
                     f"{dy['force_overshoot']:.0%}) | {v['ratio']:.2f} |")
    return "\n".join(lines)


def force_regulation_feedforward() -> str:
    """The static law's force error integral against its feedforward share k/(K_Pp + k) of
    f_d (eq. 60), beside the quasi-static prediction (1 − k/(K_Pp + k))/r; the dynamic law's
    (no feedforward) is 1/r in that limit; the dynamic over the static integral is the
    companion claim's ratio."""
    base = SicilianoForceRegulation()
    k, r = base.stiffness, base.loop_rate
    dyn = replace(base, compensation="dynamic").simulate()
    dynamic = force_error_integral(dyn.t, -dyn["h_true_environment"][:, 2], base.desired_force_N)
    lines = ["| static K_Pp [N/m] | feedforward share k/(K_Pp + k) | quasi-static (1 − share)/r | measured ∫\\|Δf\\| dt / f_d "
             f"| dynamic ({dynamic:.3g} s) / static |",
             "|---|---|---|---|---|"]
    for K_Pp in FEEDFORWARD_K_PP:
        sc = replace(base, static_K_Pp=K_Pp)
        res = sc.simulate()
        f = -res["h_true_environment"][:, 2]
        share = k / (K_Pp + k)
        static = force_error_integral(res.t, f, sc.desired_force_N)
        lines.append(f"| {K_Pp:g} | {share:.0%} | {(1 - share) / r:.3g} s | {static:.3g} s | {dynamic / static:.3g} |")
    return "\n".join(lines)


#: the static parallel law's orientation stiffness [N m/rad]: the scenario's and ten times it
STATIC_K_PO = (40.0, 400.0)
#: the window after the slide over which the decay rates are fitted [s]
STATIC_DECAY_WINDOW_S = (2.5, 5.0)


def _decay_rate(t: np.ndarray, y: np.ndarray) -> float:
    """The rate a [1/s] of the least-squares fit y ≈ C e^{−a t} (on log y)."""
    slope = np.polyfit(t, np.log(y), 1)[0]
    return float(-slope)


def parallel_static_mode() -> str:
    """The static parallel law (eqs 70-72) on the frictionless table: after the slide, the
    orientation error and the normal force's error decay at one rate, which scales with the
    orientation stiffness K_Po: the force follows the arm's slowest mode, not its own
    designed rate (``loop_rate``)."""
    lines = ["| K_Po [N m/rad] | orientation error at 2.5 s | its decay rate | force error at 2.5 s | its decay rate |",
             "|---|---|---|---|---|"]
    t0, t1 = STATIC_DECAY_WINDOW_S
    for K_Po in STATIC_K_PO:
        sc = replace(SicilianoParallel(), compensation="static", friction_mu=0.0, static_K_Po=K_Po,
                     sim=replace(SicilianoParallel().sim, duration=t1))
        r = sc.simulate()
        keep = (r.t >= t0) & (r.t <= t1)
        quat = r["quat_panda_hand_tcp"]
        angle = 2.0 * np.arccos(np.clip(np.abs(quat @ quat[0]), 0.0, 1.0))  # from the start (R_d = R_0)
        f_err = np.abs(-r["h_true_table"][:, 2] - sc.desired_force_N)
        first = int(np.flatnonzero(keep)[0])
        lines.append(f"| {K_Po:g} | {np.degrees(angle[first]):.2g}° | {_decay_rate(r.t[keep], angle[keep]):.2g} 1/s "
                     f"| {f_err[first]:.2g} N | {_decay_rate(r.t[keep], f_err[keep]):.2g} 1/s |")
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"siciliano-force-regulation-designs": force_regulation_designs,
                                         "siciliano-force-regulation-feedforward": force_regulation_feedforward,
                                         "siciliano-parallel-static-mode": parallel_static_mode}

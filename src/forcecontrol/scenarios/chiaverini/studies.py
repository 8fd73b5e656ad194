"""Studies of the Chiaverini & Sciavicco scenarios: measured numbers the pages quote beside the
claims (the contact loop's poles over K_f, the impact sweep over K_f, the impact-peak ratio over the
plan's phase at impact), each a function returning
a markdown table, written into ``<!-- generated: study:NAME -->`` blocks by
``python -m forcecontrol.docs --studies`` (:mod:`forcecontrol.docs`)."""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from .claims import ACCELERATING_WALL_SHIFT_M, FIG10_REDUCES, impact_rows
from .setup import ChiaveriniEquilibrium, ChiaveriniImpact

#: the force gains of the studies: the former 1, the scenario's 3, and either side
K_F_VALUES = (1.0, 2.0, 3.0, 5.0)


def contact_poles() -> str:
    """The poles of the parallel loop along the wall normal in contact,
    M_d s³ + K_v s² + (K_p + K_f k) s + K_i k, for each K_f (the scenarios' other gains)."""
    sc = ChiaveriniEquilibrium()
    lines = ["| K_f | poles [1/s] |", "|---|---|"]
    for K_f in K_F_VALUES:
        roots = np.roots([sc.M_d, sc.K_v, sc.K_p + K_f * sc.wall_stiffness, sc.K_i * sc.wall_stiffness])
        text = ", ".join(f"{r.real:.3g}" if abs(r.imag) < 1e-9 else f"{r.real:.3g} ± {abs(r.imag):.3g}j"
                         for r in sorted(roots, key=lambda r: (r.real, -r.imag)) if r.imag >= -1e-9)
        lines.append(f"| {K_f:g}{' (the scenarios)' if K_f == sc.K_f else ''} | {text} |")
    return "\n".join(lines)


def impact_gains() -> str:
    """chiaverini-impact's claim value for each K_f: per plan (T = 1 / 0.5 / 0.2 s) the
    impact peaks of both schemes and their gap, and the largest forces before the switch."""
    base = ChiaveriniImpact()
    lines = ["| K_f | impact speeds [m/s] | gaps [N] | parallel impact peaks [N] | hybrid impact peaks [N] "
             "| hybrid/parallel impact peaks | gaps before the switch [N] | hybrid/parallel before the switch |",
             "|---|---|---|---|---|---|---|---|"]
    for K_f in K_F_VALUES:
        run = replace(base, K_f=K_f).run()
        by = next(c for c in run.claims if c.name == FIG10_REDUCES).value["by_line_time_s"]
        plans = list(by.values())

        def col(key: str, fmt: str = ".3g", plans: list = plans) -> str:
            return " / ".join(f"{p[key]:{fmt}}" for p in plans)

        impact = " / ".join(f"{p['impact_peak_hybrid_N'] / p['impact_peak_parallel_N']:.3g}" for p in plans)
        before = " / ".join(f"{p['before_switch_hybrid_N'] - p['before_switch_parallel_N']:.3g}" for p in plans)
        ratio = " / ".join(f"{p['before_switch_hybrid_N'] / p['before_switch_parallel_N']:.3g}" for p in plans)
        lines.append(f"| {K_f:g} | {col('impact_speed_m_per_s')} | {col('gap_N')} | {col('impact_peak_parallel_N')} "
                     f"| {col('impact_peak_hybrid_N')} | {impact} | {before} | {ratio} |")
    return "\n".join(lines)


#: the plans of the ratio study [s]: slower and faster than the scenario's 1 / 0.5 / 0.2 s
RATIO_LINE_TIMES_S = (2.0, 1.0, 0.5, 0.2, 0.1, 0.05)
#: the walls of the ratio study [m]: the scenario's (2 cm short of the planned end, 3.3 mm before
#: the deceleration), one met in the plan's cruise (6 cm short: 43 mm before the deceleration, the
#: companion claim's) and one met in the plan's acceleration (2 mm from the line's start, the
#: deviation's witness)
RATIO_WALL_SHIFTS_M = (-0.02, -0.06, ACCELERATING_WALL_SHIFT_M)


def impact_ratio_phase() -> str:
    """The hybrid/parallel ratio of the impact peaks against the impact speed, for the
    scenario's wall, a wall met in the plan's cruise and one met in its acceleration (the
    scenario's gains)."""
    lines = ["| wall short of the planned end | impact speeds [m/s] | hybrid/parallel impact peaks | gaps [N] |",
             "|---|---|---|---|"]
    for shift in RATIO_WALL_SHIFTS_M:
        sc = replace(ChiaveriniImpact(), wall_shift_m=shift, line_times_s=RATIO_LINE_TIMES_S)
        comps = {k: c.simulate() for k, c in sc.companions(cruise=False).items()}
        rows = sorted(impact_rows(sc, comps), key=lambda r: r["impact_speed_m_per_s"])
        speeds = " / ".join(f"{r['impact_speed_m_per_s']:.3g}" for r in rows)
        ratios = " / ".join(f"{r['impact_peak_hybrid_N'] / r['impact_peak_parallel_N']:.3g}" for r in rows)
        gaps = " / ".join(f"{r['gap_N']:.3g}" for r in rows)
        what = {ChiaveriniImpact().wall_shift_m: " (the scenario)", ChiaveriniImpact().cruise_wall_shift_m: " (the companion's)",
                ACCELERATING_WALL_SHIFT_M: " (the deviation's witness)"}.get(shift, "")
        lines.append(f"| {-shift * 1e3:g} mm{what} "
                     f"| {speeds} | {ratios} | {gaps} |")
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"chiaverini-contact-poles": contact_poles,
                                         "chiaverini-impact-gains": impact_gains,
                                         "chiaverini-impact-ratio-phase": impact_ratio_phase}

"""Figures of the Chiaverini & Sciavicco 1988 scenarios."""

from __future__ import annotations

import numpy as np

from ...sim.result import Result


def equilibrium_figures(sc, result: Result, companions: dict[str, Result]):
    """Stability of the parallel scheme and of hybrid control (same force gains) against
    the wall stiffness, 10² to 10⁶ N/m (analysis.parallel)."""
    from ...analysis.parallel import plot_stiffness_sweep, stiffness_sweep

    par = {"M_d": sc.M_d, "K_p": sc.K_p, "K_v": sc.K_v, "K_f": sc.K_f, "K_i": sc.K_i}
    hyb = {"M_d": sc.M_d, "K_fh": sc.hybrid_K_f, "K_ih": sc.K_i, "K_vh": sc.K_v}
    return {"stiffness_stability": plot_stiffness_sweep(stiffness_sweep(np.logspace(2, 6, 81), parallel=par, hybrid=hyb))}


def _velocity_force(sc, runs: dict, title: str):
    """Velocity and contact force along the wall normal, parallel and hybrid on shared
    axes (the paper's Figs 7–10 show each scheme's velocity and force)."""
    import matplotlib.pyplot as plt

    fig, (ax_v, ax_f) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.5))
    styles = {"parallel": {"color": "C0"}, "hybrid": {"color": "C3", "linestyle": "--"}}
    for scheme, r in runs.items():
        f, v = sc._histories(r)
        ax_v.plot(r.t, v, label=scheme, **styles[scheme])
        ax_f.plot(r.t, f, label=scheme, **styles[scheme])
    for ax in (ax_v, ax_f):
        ax.axvline(sc.line_time_s, color="0.6", linewidth=0.8, linestyle=":")
        ax.grid(True, alpha=0.3)
    ax_f.axhline(sc.desired_normal_force_N, color="0.4", linewidth=0.8, linestyle="-.", label="f_d")
    ax_v.set_ylabel("velocity along the normal [m/s]")
    ax_f.set_ylabel("contact force along the normal [N]")
    ax_f.set_xlabel("t [s]  (dotted: the planned contact, where hybrid switches)")
    ax_v.legend(loc="upper right")
    ax_f.legend(loc="upper right")
    ax_v.set_title(title)
    fig.tight_layout()
    return fig


_FIGURE = {"chiaverini-event-i": ("fig7", "event (i), perfectly planned (cf. Fig. 7)"),
           "chiaverini-event-ii": ("fig8", "event (ii), wall {d:g} mm farther than planned (cf. Fig. 8)"),
           "chiaverini-event-iii": ("fig9", "event (iii), wall {d:g} mm nearer than planned (cf. Fig. 9)")}


def event_figures(sc, result: Result, companions: dict[str, Result]) -> dict:
    """Figs 7–9: velocities and contact forces of both schemes on shared axes."""
    hybrid = companions.get("hybrid")
    if hybrid is None or sc.name not in _FIGURE:
        return {}
    key, title = _FIGURE[sc.name]
    return {key: _velocity_force(sc, {"parallel": result, "hybrid": hybrid},
                                 title.format(d=abs(sc.wall_shift_m) * 1e3))}


def impact_figures(sc, result: Result, companions: dict[str, Result]) -> dict:
    """Fig. 10: the fastest plan's velocities and contact forces, both schemes on shared
    axes; and the impact peaks of both schemes against the impact speed."""
    import matplotlib.pyplot as plt

    from .claims import impact_rows

    rows = impact_rows(sc, companions)
    if not rows:
        return {}
    T = min(sc.line_times_s)
    fast = sc.companions()[sc.companion_key("parallel", T)]
    fig10 = _velocity_force(fast, {"parallel": companions[sc.companion_key("parallel", T)],
                                   "hybrid": companions[sc.companion_key("hybrid", T)]},
                            f"event (iii) with impact velocity not negligible, line in {T:g} s (cf. Fig. 10)")
    rows = sorted(rows, key=lambda r: r["impact_speed_m_per_s"])
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    v = [r["impact_speed_m_per_s"] for r in rows]
    ax.plot(v, [r["impact_peak_parallel_N"] for r in rows], "o-", color="C0", label="parallel")
    ax.plot(v, [r["impact_peak_hybrid_N"] for r in rows], "s--", color="C3", label="hybrid")
    ax.set_xlabel("impact speed [m/s]")
    ax.set_ylabel("impact peak (first force maximum) [N]")
    ax.set_title(f"impact peaks, wall {abs(sc.wall_shift_m) * 1e3:g} mm nearer than planned, K_f = {sc.K_f:g}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return {"fig10": fig10, "impact_peaks": fig}

"""Figures of the Chiaverini & Sciavicco 1988 scenarios."""

from __future__ import annotations

import numpy as np

from ...analysis.plots import tight_layout
from ...sim.result import Result


def equilibrium_figures(sc, result: Result, companions: dict[str, Result]):
    """Stability of the parallel scheme and of hybrid control (same force gains) against
    the wall stiffness, 10² to 10⁶ N/m (analysis.parallel); the parallel loop's stability
    maps over stiffness × K_i and stiffness × sensor delay (:func:`stability_map_figures`)."""
    from ...analysis.parallel import plot_stiffness_sweep, stiffness_sweep

    par = {"M_d": sc.M_d, "K_p": sc.K_p, "K_v": sc.K_v, "K_f": sc.K_f, "K_i": sc.K_i}
    hyb = {"M_d": sc.M_d, "K_fh": sc.hybrid_K_f, "K_ih": sc.K_i, "K_vh": sc.K_v}
    return {"stiffness_stability": plot_stiffness_sweep(stiffness_sweep(np.logspace(2, 6, 81), parallel=par, hybrid=hyb)),
            **stability_map_figures(sc)}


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
    tight_layout(fig)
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
    ax.set_ylabel("impact peak (over the compression) [N]")
    ax.set_title(f"impact peaks, wall {abs(sc.wall_shift_m) * 1e3:g} mm nearer than planned, K_f = {sc.K_f:g}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    tight_layout(fig)
    return {"fig10": fig10, "impact_peaks": fig}


#: the rows of the maps whose boundary the simulation checks (tests/scenarios/test_chiaverini.py::
#: test_the_stability_maps_agree_with_simulation), on either side of it by these factors
MAP_CHECK_K_I = 2000.0  # [1/s] the K_i map's row: a high one, where the boundary is crossed steeply (the page says why)
MAP_CHECK_DELAY = 3  # [control periods] the delay map's row
MAP_CHECK_FACTORS = (0.8, 1.25)
MAP_CHECKS_BY = "tests/scenarios/test_chiaverini.py::test_the_stability_maps_agree_with_simulation"


def routh_bound_stiffness(sc, K_i):
    """The Routh condition of eqs 18–19 on the parallel loop's M_d s³ + K_v s² + (K_p + K_f k) s
    + K_i k, K_v (K_p + K_f k) > M_d K_i k, solved for the stiffness [N/m]: stable below
    ``K_v K_p / (M_d K_i − K_v K_f)`` when M_d K_i > K_v K_f, for every k otherwise (inf)."""
    K_i = np.asarray(K_i, dtype=float)
    excess = sc.M_d * K_i - sc.K_v * sc.K_f
    with np.errstate(divide="ignore"):
        return np.where(excess > 0.0, sc.K_v * sc.K_p / np.where(excess > 0.0, excess, 1.0), np.inf)


def stability_maps(sc, which: tuple[str, ...] = ("K_i", "delay")) -> dict:
    """The parallel loop's stability maps along the wall normal (:mod:`forcecontrol.analysis.stability_map`):

    - ``K_i``: wall stiffness × the integral gain K_i, on eq. 15's continuous loop
      (:func:`~forcecontrol.analysis.linear_models.parallel_force_open_loop`, the scenario's
      M_d, K_p, K_v, K_f), whose boundary is eqs 18–19's Routh condition; L is proportional
      to k, so each row is built once at the scenario's wall
      (:func:`~forcecontrol.analysis.stability_map.proportional_map`);
    - ``delay``: wall stiffness × a force-sensor delay of whole control periods, on the loop
      broken at the measured force (:meth:`~.setup._WallTask.force_loop_for_delay`, with the
      arm's own mobility at q0) discretised with a zero-order hold at the control period
      (:func:`~forcecontrol.analysis.stability_map.with_sensor_delay`)."""
    from ...analysis.linear_models import parallel_force_open_loop
    from ...analysis.stability_map import delay_map, proportional_map

    def L(k: float, K_i: float):
        return parallel_force_open_loop(M_d=sc.M_d, K_p=sc.K_p, K_v=sc.K_v, K_f=sc.K_f, K_i=K_i, k=k)

    out = {}
    if "K_i" in which:
        out["K_i"] = proportional_map(
            lambda K_i: L(sc.wall_stiffness, K_i), sc.wall_stiffness, np.geomspace(1e2, 1e6, 30), np.geomspace(20.0, 3000.0, 20), second_label="integral gain K_i [1/s]",
            operating_point=(sc.wall_stiffness, sc.K_i),
            description=f"eq. 15 along the normal, continuous time: M_d = {sc.M_d:g} kg, K_p = {sc.K_p:g} N/m, "
                        f"K_v = {sc.K_v:g} N s/m, K_f = {sc.K_f:g}")
    if "delay" in which:
        m = sc.arm_mobility()
        out["delay"] = delay_map(
            lambda k: sc.force_loop_for_delay(k, mobility=m), np.geomspace(1e3, 1e6, 30), range(16),
            1.0 / sc.sim.control_rate_hz, operating_point=(sc.wall_stiffness, 0),
            description=f"eq. 15 broken at the measured force, the arm's own (M_d Λ⁻¹)_nn = {m:.3g} at q0, "
                        f"zero-order hold at {1e3 / sc.sim.control_rate_hz:g} ms, delay z^-d; K_i = {sc.K_i:g} 1/s")
    return out


def map_check_points(sc, maps: dict) -> dict:
    """The points of each map checked in simulation: on the rows MAP_CHECK_K_I and
    MAP_CHECK_DELAY, MAP_CHECK_FACTORS times the boundary stiffness (the Routh bound on the
    K_i map, the map's own boundary on the delay map)."""
    from ...analysis.stability_map import MapPoint

    out = {}
    if "K_i" in maps:
        k_i = float(routh_bound_stiffness(sc, MAP_CHECK_K_I))
        out["K_i"] = [MapPoint(f * k_i, MAP_CHECK_K_I, None, MAP_CHECKS_BY) for f in MAP_CHECK_FACTORS if np.isfinite(k_i)]
    if "delay" in maps:
        k_d = maps["delay"].boundary_at(MAP_CHECK_DELAY)
        out["delay"] = [MapPoint(f * k_d, MAP_CHECK_DELAY, None, MAP_CHECKS_BY) for f in MAP_CHECK_FACTORS if np.isfinite(k_d)]
    return out


def stability_map_figures(sc) -> dict:
    """The two maps of :func:`stability_maps` as one figure (``stability_maps``), the Routh
    bound and the points the test checks in simulation marked."""
    from ...analysis.stability_map import MapPanel, plot_stability_maps

    maps = stability_maps(sc)
    points = map_check_points(sc, maps)
    caption = (f"Marked: the points {MAP_CHECKS_BY} simulates ({' and '.join(f'{f:g}' for f in MAP_CHECK_FACTORS)} × the "
               "boundary stiffness); it asserts the run settles (circle) or its force oscillation grows (cross).")
    return {"stability_maps": plot_stability_maps([
        MapPanel(maps["K_i"], "Parallel force loop: stability over wall stiffness × K_i (eqs 18-19)",
                 analytic=lambda K_i: routh_bound_stiffness(sc, K_i),
                 analytic_label="Routh, eqs 18-19: K_v (K_p + K_f k) = M_d K_i k", points=tuple(points["K_i"])),
        MapPanel(maps["delay"], "Parallel force loop: stability over wall stiffness × force-sensor delay",
                 points=tuple(points["delay"]))], caption=caption)}

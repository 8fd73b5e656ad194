"""The figures of the Ohkami et al. 1996 scenarios (one function per scenario, called by its
``figures`` method)."""

from __future__ import annotations

import numpy as np

from ...analysis.disturbance import sampled_disturbance_response
from ...analysis.plots import tight_layout
from ...sim.result import Result


def bode_figures(sc, result: Result, companions: dict[str, Result]) -> dict:
    """Figs 4–6: |F/D| of Table 1 for the paper's gains, with the simulated loops' points
    (markers) on the curve of their gains sampled at the control rate (dashed); Fig. 1: the tip's motion over the surface's under P;
    the P loop's stability maps (:func:`stability_map_figures`)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .claims import RIGID_BAND_RAD_PER_S, bode_response

    w = np.logspace(0, 5, 2000)
    simulated: dict[str, tuple[Result, Result | None]] = {"P": (result, None)}
    if {"PI", "PI, surface at rest", "PD"} <= set(companions):
        simulated.update(PI=(companions["PI"], companions["PI, surface at rest"]), PD=(companions["PD"], None))
    figs = {}
    for kind, title in (("P", "Fig. 4: P control"), ("PI", "Fig. 5: PI control, K_f = 2"), ("PD", "Fig. 6: PD control, K_f = 2")):
        fig, ax = plt.subplots(figsize=(7, 4))
        for label, k, _, tf in sc._all():
            if k == kind:
                ax.semilogx(w, 20 * np.log10(np.abs(tf(1j * w))), label=label)
        if kind in simulated:
            H = bode_response(sc, *simulated[kind], sc.sampled_poles(kind))
            g = ", ".join(f"{k} = {v:g}" for k, v in sc.gains(kind).items())
            tb = sc.testbed
            H_sampled = sampled_disturbance_response(kind, w, J=tb.J, b=tb.b, k_e=tb.k_e,
                                                     sample_time=1.0 / sc.sim.control_rate_hz, **sc.gains(kind))
            ax.semilogx(w, 20 * np.log10(np.abs(H_sampled)), "k--", lw=1,
                        label=f"{g}, sampled at {sc.sim.control_rate_hz:g} Hz")
            ax.semilogx(sc.frequencies_rad_per_s, 20 * np.log10(np.abs(H)), "ko", mfc="none", ms=8,
                        label=f"simulated loop ({g})")
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel("|F / D| [dB re 1 N/m]")
        ax.set_title(f"{title}: surface motion to contact force")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        tight_layout(fig)
        figs[f"bode_{kind}"] = fig
    fig, ax = plt.subplots(figsize=(7, 4))
    wt = np.logspace(-2, 4, 2000)
    T = 1.0 - sc.table1("P")(1j * wt) / sc.testbed.k_e
    ax.semilogx(wt, 20 * np.log10(np.abs(T)))
    ax.axvspan(*RIGID_BAND_RAD_PER_S, color="0.85", label="Fig. 1's band: the tip follows the surface")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("|tip / surface| [dB]")
    ax.set_title(f"Fig. 1: the tip follows the surface (P, K_f = {sc.K_f:g})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    tight_layout(fig)
    figs["tip_transfer"] = fig
    figs.update(stability_map_figures(sc))
    return figs


def experiment_figures(sc, result: Result, companions: dict[str, Result]) -> dict:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if not companions:
        return {}
    t = result.t
    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    for ax in axes[2:]:
        ax.sharey(axes[1])  # the three force histories on one scale
    axes[0].plot(t, [1e3 * sc.plate_motion(x)[0] for x in t])
    axes[0].set_ylabel("plate [mm]")
    axes[0].set_title("Fig. 10: contact plate motion and contact force")
    panels = ((axes[1], "P", result, None), (axes[2], "PI", companions["PI"], None),
              (axes[3], "nonlinear", companions["nonlinear"], companions["nonlinear, filtered accelerometer"]))
    for ax, label, r, filt in panels:
        ax.plot(r.t, r["h_true_plate"][:, 0], label=label)
        if filt is not None:
            ax.plot(filt.t, filt["h_true_plate"][:, 0], label=f"{label}, accelerometer at "
                    f"{sc.filtered_accelerometer_cutoff_hz:g} Hz", alpha=0.8)
        ax.axhline(sc.desired_force_N, color="k", lw=0.6, ls="--")
        ax.set_ylabel("force [N]")
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_title(f"P: K_f = {sc.K_f:g}", fontsize=9)
    axes[2].set_title(f"PI: K_f = {sc.K_f:g}, K_i = {sc.K_i:g} per sample", fontsize=9)
    axes[3].set_title("PI with nonlinear disturbance feedback (eq. 9)", fontsize=9)
    axes[3].set_xlabel("time [s]")
    tight_layout(fig)
    return {"fig10": fig}


def nonlinear_feedback_figures(sc, result: Result, companions: dict[str, Result]) -> dict:
    """Fig. 8: contact force (left) and torque (right) of pure PI and of PI with eq. 9, on shared axes."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    pi = companions.get("pure PI")
    if pi is None:
        return {}
    fig, (ax_f, ax_t) = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for r, label in ((pi, f"pure PI (K_p = {sc.K_p:g}, K_i = {sc.K_i:g})"), (result, "PI + nonlinear feedback (eq. 9)")):
        ax_f.plot(r.t, r["h_true_plate"][:, 1], label=label)
        ax_t.plot(r.t, r["tau_applied"][:, 0], label=label)
    ax_f.axhline(sc.desired_force_N, color="k", lw=0.6, ls="--")
    late = result.t >= 0.1  # past the start transient (the link starts at rest on the moving plate)
    for ax, key, col in ((ax_f, "h_true_plate", 1), (ax_t, "tau_applied", 0)):
        lo = min(float(np.min(r[key][late, col])) for r in (pi, result))
        hi = max(float(np.max(r[key][late, col])) for r in (pi, result))
        ax.set_ylim(lo - 0.2 * (hi - lo), hi + 0.4 * (hi - lo))
    ax_f.set_ylabel("contact force [N]")
    ax_t.set_ylabel("joint torque [N m]")
    for ax in (ax_f, ax_t):
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Fig. 8: plate motion {sc.amplitude_m:g} m at {sc.freq_hz:g} Hz")
    tight_layout(fig)
    return {"fig8": fig}


#: the rows of the maps whose boundary the simulation checks (tests/scenarios/test_ohkami.py::
#: test_the_stability_maps_agree_with_simulation), on either side of it by these factors
MAP_CHECK_K_F = 2.0  # [1] the K_f map's row: the scenario's gain
MAP_CHECK_DELAY = 3  # [control periods] the delay map's row
MAP_CHECK_FACTORS = (0.8, 1.25)
MAP_CHECKS_BY = "tests/scenarios/test_ohkami.py::test_the_stability_maps_agree_with_simulation"


def routh_bound_stiffness(sc, K_f):
    """The Routh condition of Table 1's P loop with Table 3's actuator a/(s + a): the
    characteristic polynomial J s³ + (b + aJ) s² + (ab + k_e) s + a k_e (1 + K_f) is stable
    iff (b + aJ)(ab + k_e) > a J k_e (1 + K_f), i.e. below ``k_e = a b (b + aJ) / (aJ K_f − b)``
    [N/m] when aJ K_f > b, for every k_e otherwise (inf). (Without the actuator the loop's
    J s² + b s + k_e (1 + K_f) is stable for every k_e and K_f > −1.)"""
    tb = sc.testbed
    a, J, b = tb.actuator_pole, tb.J, tb.b
    K_f = np.asarray(K_f, dtype=float)
    excess = a * J * K_f - b
    return np.where(excess > 0.0, a * b * (b + a * J) / np.where(excess > 0.0, excess, 1.0), np.inf)


def stability_maps(sc, which: tuple[str, ...] = ("K_f", "delay")) -> dict:
    """The P force loop's stability maps (:mod:`forcecontrol.analysis.stability_map`), the
    link's J and b held as the contact stiffness varies (:meth:`~.setup.OhkamiBode.p_force_loop`):

    - ``K_f``: stiffness × K_f with Table 3's actuator lag, continuous time: its boundary is
      the Routh condition :func:`routh_bound_stiffness`;
    - ``delay``: stiffness × a force-sensor delay of whole control periods, the scenario's
      simulated loop (ideal actuator, K_f) held at the control period, times z⁻ᵈ."""
    from ...analysis.stability_map import delay_map, gain_map

    tb = sc.testbed
    out = {}
    if "K_f" in which:
        out["K_f"] = gain_map(
            lambda k, K_f: sc.p_force_loop(k, K_f, actuator_lag=True), np.geomspace(1e3, 1e6, 30),
            np.geomspace(0.05, 20.0, 20), second_label="force gain K_f [1]", operating_point=(tb.k_e, sc.K_f),
            description=f"Table 1's P loop with Table 3's actuator a/(s + a), a = {tb.actuator_pole:g} rad/s, "
                        f"J = {tb.J:.4g} kg, b = {tb.b:.4g} N s/m; continuous time")
    if "delay" in which:
        out["delay"] = delay_map(
            lambda k: sc.p_force_loop(k, sc.K_f, actuator_lag=False), np.geomspace(1e3, 1e6, 30), range(13),
            1.0 / sc.sim.control_rate_hz, operating_point=(tb.k_e, 0),
            description=f"Table 1's P loop, K_f = {sc.K_f:g}, ideal actuator, J = {tb.J:.4g} kg, b = {tb.b:.4g} N s/m; "
                        f"zero-order hold at {1e3 / sc.sim.control_rate_hz:g} ms, delay z^-d")
    return out


def map_check_points(sc, maps: dict) -> dict:
    """The points of each map checked in simulation: MAP_CHECK_FACTORS times the boundary
    stiffness on row MAP_CHECK_K_F (the Routh bound) and row MAP_CHECK_DELAY (the map's)."""
    from ...analysis.stability_map import MapPoint

    out = {}
    if "K_f" in maps:
        k_f = float(routh_bound_stiffness(sc, MAP_CHECK_K_F))
        out["K_f"] = [MapPoint(f * k_f, MAP_CHECK_K_F, None, MAP_CHECKS_BY) for f in MAP_CHECK_FACTORS if np.isfinite(k_f)]
    if "delay" in maps:
        k_d = maps["delay"].boundary_at(MAP_CHECK_DELAY)
        out["delay"] = [MapPoint(f * k_d, MAP_CHECK_DELAY, None, MAP_CHECKS_BY) for f in MAP_CHECK_FACTORS if np.isfinite(k_d)]
    return out


def stability_map_figures(sc) -> dict:
    """The two maps of :func:`stability_maps` as one figure (``stability_maps``), with the
    Routh bound and the points the test checks in simulation."""
    from ...analysis.stability_map import MapPanel, plot_stability_maps

    maps = stability_maps(sc)
    points = map_check_points(sc, maps)
    caption = (f"Marked: the points {MAP_CHECKS_BY} simulates ({' and '.join(f'{f:g}' for f in MAP_CHECK_FACTORS)} × the "
               "boundary stiffness, from rest near equilibrium); it asserts the run settles (circle) or its force "
               "oscillation grows (cross).")
    return {"stability_maps": plot_stability_maps([
        MapPanel(maps["K_f"], "P force loop with the testbed's actuator lag: stability over contact stiffness × K_f",
                 analytic=lambda K_f: routh_bound_stiffness(sc, K_f),
                 analytic_label="Routh: (b + aJ)(ab + k) = aJk(1 + K_f)", points=tuple(points["K_f"]),
                 operating_label="the scenario's k_e and K_f\n(simulated with the ideal actuator)"),
        MapPanel(maps["delay"], f"P force loop (K_f = {sc.K_f:g}): stability over contact stiffness × force-sensor delay",
                 points=tuple(points["delay"]))], caption=caption)}

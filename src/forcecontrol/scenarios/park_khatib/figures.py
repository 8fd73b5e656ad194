"""The figures of the Park & Khatib 2005 scenarios."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...analysis.plots import tight_layout
from ...sim.result import Result
from ...spatial import log_so3, matrix_from_quat
from ._names import CONTACTS


def plot_forces(sc, runs: dict[str, Result], title: str):
    """The three contact forces against their set points, one panel per contact (the
    layout of Figs 5–10 (a)), every run overlaid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    labels = {"link": "1st contact (link 3)", "table": "2nd contact (table)", "board": "3rd contact (board)"}
    for label, r in runs.items():
        f = sc.forces(r)
        for ax, c in zip(axes, CONTACTS):
            ax.plot(r.t, f[c], lw=1.0, label=label)
    t = next(iter(runs.values())).t
    sp = sc.set_points(t)
    for ax, c in zip(axes, CONTACTS):
        ax.plot(t, sp[c], "k--", lw=0.8, label="desired")
        ax.set_ylabel(f"{labels[c]} [N]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    tight_layout(fig)
    return fig


def plot_estimates(sc, result: Result, title: str, joint4: bool = False):
    """Park & Khatib's Figs 6–10, one axis per contact: the measured force (a), the Kalman
    filter's estimate f̂ (b) and the desired force together, with the true contact force;
    with ``joint4``, a last axis with joint 4's angle (Figs 8–10 (c))."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(CONTACTS) + (1 if joint4 else 0)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.4 * n), sharex=True)
    t = result.t
    sp = sc.set_points(t)
    true = sc.forces(result)
    for ax, c in zip(axes, CONTACTS):
        ax.plot(t, result[f"ctrl.{c}.f"][:, 0], lw=0.6, color="0.6", label="measured (a)")
        ax.plot(t, true[c], lw=0.9, color="C0", label="true contact force")
        ax.plot(t, result[f"ctrl.{c}.f_hat"][:, 0], lw=1.1, color="C3", label="Kalman estimate f̂ (b)")
        ax.plot(t, sp[c], "k--", lw=0.8, label="desired")
        ax.set_ylabel(f"{_LABELS[c]} [N]")
        ax.grid(True, alpha=0.3)
    if joint4:
        ax = axes[-1]
        ax.plot(t, result["q"][:, 3] - result["q"][0, 3], color="C2", label="joint 4")
        axis = np.asarray(result.metadata["turn_axis"], dtype=float)
        quats = result["quat_link6"]
        R0 = matrix_from_quat(quats[0])
        turned = [float(log_so3(matrix_from_quat(qk) @ R0.T) @ axis) for qk in quats]
        ax.plot(t, turned, color="C4", label="end effector's turn about joint 4's axis")
        th = np.array([sc.turn()(ti)[0] for ti in t])
        ax.plot(t, th, "k--", lw=0.8, label="commanded end-effector turn")
        ax.set_ylabel("4th joint motion (c) [rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].legend(fontsize=7, loc="best", ncol=2)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    tight_layout(fig)
    return fig


_LABELS = {"link": "1st contact (link 3)", "table": "2nd contact (table)", "board": "3rd contact (board)"}


#: the map's row whose boundary the simulation checks (tests/scenarios/test_park_khatib.py::
#: test_the_stability_map_agrees_with_simulation), on either side of it by these factors
MAP_CHECK_DELAY = 1  # [control periods]; the scenario's 3 is checked by test_the_near_rigid_margin_is_the_robots
MAP_CHECK_FACTORS = (0.8, 1.25)
MAP_CHECKS_BY = "tests/scenarios/test_park_khatib.py::test_the_stability_map_agrees_with_simulation"
MAP_CONTACT = "link"
MAP_DELAYS = range(6)


def stability_map(sc):
    """The stability map of the first contact's force loop (:mod:`forcecontrol.analysis.stability_map`):
    the true contact stiffness × the delay T_d in control periods, the loop designed for the
    delay it meets (eqs 18–31 with d delay states) and for the stiffness estimate k̂, its Kalman
    gain at the limit for R = σ², on the robot's realised contact acceleration a
    (:meth:`~.setup._ParkKhatibTask.force_loop`). The loop is proportional to the true
    stiffness, so each row is built once at k̂ (:func:`~forcecontrol.analysis.stability_map.proportional_map`)."""
    from ...analysis.stability_map import proportional_map

    c = MAP_CONTACT
    k_hat, a = sc.estimate(c), sc.acceleration_gains()[c]
    return proportional_map(
        lambda d: sc.force_loop(c, k_hat, delay_samples=int(d), acceleration_gain=a), k_hat,
        np.geomspace(0.1 * k_hat, 10.0 * k_hat, 30), np.array([float(d) for d in MAP_DELAYS]),
        second_label=f"delay T_d [control periods of {1e3 * sc.dt:g} ms]",
        operating_point=(sc.true_stiffness(c), float(sc.delay_samples)), log_second=False,
        description=(f"{c} contact: the {'AOB' if sc.loop == 'aob' else 'state-feedback'} loop designed on k_s = {k_hat:g} N/m "
                     f"for {sc.settling_time_s:g} s and the delay it meets, Kalman gain at R = σ² = "
                     f"{sc.force_noise_std_N ** 2:g} N², contact acceleration x{a:.4g} (model inertia "
                     f"x{sc.model_inertia_scale:g}); discrete, {1e3 * sc.dt:g} ms"))


def map_check_points(sc, m) -> list:
    """The points checked in simulation: MAP_CHECK_FACTORS times the boundary on row MAP_CHECK_DELAY."""
    from ...analysis.stability_map import MapPoint

    k_b = m.boundary_at(MAP_CHECK_DELAY)
    return [MapPoint(f * k_b, MAP_CHECK_DELAY, None, MAP_CHECKS_BY) for f in MAP_CHECK_FACTORS if np.isfinite(k_b)]


def stability_map_figure(sc):
    """The map of :func:`stability_map` with the points the test checks in simulation."""
    from ...analysis.stability_map import plot_stability_map

    m = stability_map(sc)
    caption = (f"Marked: the points {MAP_CHECKS_BY} simulates ({' and '.join(f'{f:g}' for f in MAP_CHECK_FACTORS)} × the "
               "upper boundary, R_k from differences, so that R_k stays near σ²); it asserts the run settles (circle) or its "
               "force oscillation grows (cross). The scenario's own R_k, the sample variance, rises in transients and "
               "takes margin away.")
    return plot_stability_map(m, title=f"Active observer force loop ({MAP_CONTACT} contact): stability over true "
                                       "stiffness × delay", points=map_check_points(sc, m), caption=caption,
                              operating_label=f"the scenario ({sc.true_stiffness(MAP_CONTACT) / sc.estimate(MAP_CONTACT):g} k_s, "
                                              f"{sc.delay_samples} samples)")


class StaticFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        figs = {"stability_maps": stability_map_figure(self),
                "static_estimates": plot_estimates(
                    self, result, "Static contact, the paper's mismatches (Figs 5-7)"),
                "static_forces": plot_forces(self, {"paper's mismatches and R_k": result},
                                                  "Static contact: each force steps in turn (Figs 5-7)")}
        if companions:
            figs["static_forces_companions"] = plot_forces(self, companions, "Static contact: the companions "
                                                                            "(exact model; each mismatch alone)")
        return figs


class MovingFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        return {"moving_estimates": plot_estimates(
                    self, result, "Moving contact (Figs 8-10)",
                    joint4=True),
                "moving_forces": plot_forces(self, {"AOB": result, **companions},
                                                  "Moving contact: the true contact forces (Figs 8-10)")}


class NullSpaceFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        return {"nullspace_forces": plot_forces(self, {"N_0ᵀ (dynamic)": result, **companions},
                                                     "Null-space turn: dynamic vs kinematic projector")}

"""Figures of the Siciliano & Villani 2000 scenarios."""

from __future__ import annotations

import numpy as np

from ...analysis.metrics import normal_force
from ...analysis.plots import tight_layout
from ...sim.result import Result
from .setup import TCP


def comparison_figure(runs: dict[str, Result], f_d: float):
    """The four schemes on shared axes, as the paper's comparison shows them: the normal
    contact force against time (with f_d), and the position error along the table."""
    import matplotlib.pyplot as plt

    fig, (ax_f, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    n = np.array([0.0, 0.0, -1.0])
    for name, r in runs.items():
        ax_f.plot(r.t, normal_force(r["h_true_table"], n), label=name)
        ax_p.plot(r.t, 1e3 * np.linalg.norm((r["p_d"] - r[f"p_{TCP}"])[:, :2], axis=1), label=name)
    ax_f.axhline(f_d, color="k", lw=0.8, ls="--", label="f_d")
    ax_f.set_ylabel("normal force [N]")
    ax_p.set_ylabel("position error along the table [mm]")
    ax_p.set_xlabel("time [s]")
    ax_f.legend(loc="lower right")
    ax_f.set_title("siciliano-comparison: four schemes pressing 10 N on one table")
    tight_layout(fig)
    return fig

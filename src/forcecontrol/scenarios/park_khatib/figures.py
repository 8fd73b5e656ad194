"""The figures of the Park & Khatib 2005 scenarios."""

from __future__ import annotations

from typing import Any

from ...sim.result import Result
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
    fig.tight_layout()
    return fig


class StaticFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        figs = {"static_forces": self.plot_forces({"paper's mismatches and R_k": result},
                                                  "Static contact: each force steps in turn (Figs 5-7)")}
        if companions:
            figs["static_forces_companions"] = self.plot_forces(companions, "Static contact: exact model and R_k variants")
        return figs


class MovingFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        import matplotlib.pyplot as plt

        figs = {"moving_forces": self.plot_forces({"AOB": result, **companions},
                                                  "Moving contact: forces while joint 4 turns (Figs 8-10)")}
        fig, ax = plt.subplots(figsize=(7.5, 2.5))
        for label, r in {"AOB": result, **companions}.items():
            ax.plot(r.t, r["q"][:, 3], label=label)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("joint 4 [rad]")
        ax.set_title("4th joint motion (Figs 8-10 (c))")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        figs["joint4"] = fig
        return figs


class NullSpaceFigures:
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        return {"nullspace_forces": self.plot_forces({"N_0ᵀ (dynamic)": result, **companions},
                                                     "Null-space turn: dynamic vs kinematic projector")}

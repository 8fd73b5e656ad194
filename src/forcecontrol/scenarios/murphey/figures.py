"""Fig. 6 of Murphey 2006 for murphey-actuator-array: per friction law the xy path, θ(t),
σ(t) with σ̂(t), and actuator (1,1) against its command; the reduced model in grey."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...analysis.plots import tight_layout
from ...sim.result import Result
from .claims import runs_of

if TYPE_CHECKING:
    from .setup import MurpheyActuatorArray

_TITLES = {"coulomb_viscous": "viscous (Coulomb + viscous)", "coulomb": "Coulomb", "stiction": "stiction"}


def figures(self: "MurpheyActuatorArray", result: Result, companions: dict[str, Result]) -> dict[str, Any]:
    """Fig. 6: per friction law, the xy path, θ(t), σ(t) (true and estimated) and the
    actuator at (1, 1) tracking its command."""
    import matplotlib.pyplot as plt

    allruns = runs_of(self, result, companions)
    runs = {k: r for k, r in allruns.items() if not k.startswith("reduced")}
    fig, axes = plt.subplots(len(runs), 4, figsize=(15, 3.2 * len(runs)), squeeze=False)
    for row, (name, r) in zip(axes, runs.items()):
        q = r["q"]
        red = allruns.get(f"reduced {name}")
        if red is not None:
            row[0].plot(red["q"][:, 0], red["q"][:, 1], color="0.6", lw=1, label="reduced (Theorem 5.2)")
            row[1].plot(red.t, red["q"][:, 2], color="0.6", lw=1, label="reduced")
        row[0].plot(q[:, 0], q[:, 1], label="dynamic")
        if red is not None:
            row[0].legend(fontsize=7)
        row[0].plot([q[0, 0]], [q[0, 1]], "o", ms=4)
        row[0].plot([0.0], [0.0], "k+")
        row[0].set_xlabel("x [m]")
        row[0].set_ylabel(f"{_TITLES.get(name, name)}\ny [m]")
        row[0].set_aspect("equal", adjustable="datalim")
        row[1].plot(r.t, q[:, 2])
        row[1].set_ylabel("θ [rad]")
        row[2].step(r.t, r["sigma_true"][:, 0], where="post", label="true σ (0: not Table I)")
        row[2].step(r.t, r["sigma_hat"][:, 0], where="post", ls="--", label="σ̂ (θ at 10 Hz)")
        row[2].set_ylabel("σ")
        row[2].legend(fontsize=7, loc="upper right")
        row[3].plot(r.t, r["v_actuator"][:, 0], label="v (1,1)")
        row[3].plot(r.t, r["v_bar_actuator"][:, 0], "--", label="command √2 ū(1,1)")
        row[3].set_ylabel("[m/s]")
        row[3].legend(fontsize=7, loc="upper right")
        for ax in row[1:]:
            ax.set_xlabel("t [s]")
        for ax in row:
            ax.grid(True, alpha=0.3)
    fig.suptitle("Murphey 2006, Fig. 6: chip on an actuator array")
    tight_layout(fig)
    return {"fig6": fig}

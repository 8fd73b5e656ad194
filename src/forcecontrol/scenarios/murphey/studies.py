"""Studies of the Murphey scenario, run as overrides of the registered scenario (the paper's
m = 1, J = 5, K = 10) and reported from its claim values, written into
``<!-- generated: study:NAME -->`` blocks by ``python -m forcecontrol.docs --studies``
(:mod:`forcecontrol.docs`): the counterfactuals that separate the deviations' two causes (the
dead band narrowed with the loop stiffened, the singular lines avoided, both; a friction law
far from the others), the readings of the normal load the
paper does not give, and the sensitivity of every claim's status to the parameters (μ_s, μ_d,
W, m, J, F_v, λ, K, the clip, the start, the supports, the time step, the run's length)."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..overrides import apply_overrides
from .claims import ALIKE, BAND_OFF, CONVERGE, DIAGONAL, FALL, OFF_LINES, REACH, SIGMA, STIFF, TRACK, VISCOUS_FAR
from .setup import MurpheyActuatorArray

#: without the reduced overlay (the claims read the dynamic runs only)
BASE = {"overlay_reduced": False}
LAWS = ("coulomb_viscous", "coulomb", "stiction")
#: the chip is "at rest" when its translational speed is below 1 mm/s
REST_SPEED = 1e-3  # [m/s]

COUNTERFACTUALS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("registered (both causes)", {}),
    ("diagonal start (0.5, 0.5, 0): on x − y = 0, no other line crossed, band kept", dict(DIAGONAL)),
    ("start (0.5, 0.5, 0.3): on x − y = 0, θ inside the band", dict(OFF_LINES)),
    ("K = 1000: band 100x narrower, loop stiff, lines kept", dict(BAND_OFF)),
    ("K = 1000, start (0.5, 0.5, 0.3)", {**BAND_OFF, **OFF_LINES}),
    ("K = 1000, diagonal start: both removed (one-dimensional)", {**BAND_OFF, **DIAGONAL}),
    ("F_v = 30 N s/m = 3K: Coulomb + viscous and stiction far from Coulomb", dict(VISCOUS_FAR)),
    ("stiff loop K = 1000, m = 1e-3, J = 5e-3 (the earlier reading)", dict(STIFF)),
)
LOADS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("W = m g = 9.81 N (registered)", {}),
    ("W = 0.25 N", {"load_N": 0.25}),
    ("W = 1 N", {"load_N": 1.0}),
    ("W = 4 N", {"load_N": 4.0}),
    ("N_i = 1 N at every contact (normal_load = unit)", {"normal_load": "unit"}),
    ("W = 20 N", {"load_N": 20.0}),
    ("W = 40 N", {"load_N": 40.0}),
    ("W = 100 N", {"load_N": 100.0}),
)
PI = math.pi
#: the perturbations of the sensitivity study at the paper's gains
PERTURBATIONS: tuple[dict[str, Any], ...] = (
    {}, {"mu_s": 1.15}, {"mu_d": 0.9}, {"load_N": 8.83}, {"load_N": 10.79}, {"mass": 0.9}, {"mass": 1.1},
    {"inertia": 4.5}, {"inertia": 5.5}, {"viscous_F_v": 0.9}, {"viscous_F_v": 1.1}, {"rate": 0.9}, {"rate": 1.1},
    {"K": 9.0}, {"K": 11.0}, {"max_speed": 4.5}, {"max_speed": 5.5}, {"q0": (0.55, 2.0, PI)}, {"q0": (0.45, 1.8, PI)},
    {"q0": (0.5, 2.2, PI)}, {"supports": "lattice"}, {"time_step_s": 0.001}, {"time_step_s": 0.005},
    {"sim.duration": 16.0},
)
#: and with the band removed (the witnesses' condition K = 1000)
BAND_OFF_PERTURBATIONS: tuple[dict[str, Any], ...] = (
    {}, {"mu_s": 1.15}, {"mass": 0.9}, {"inertia": 5.5}, {"rate": 0.9}, {"rate": 1.1}, {"K": 900.0}, {"K": 1100.0},
    {"q0": (0.55, 2.0, PI)},
)
HEADER = ("| run | max \\|θ\\| last third [rad] | \\|q\\| ratio | \\|q\\|(t) apart / \\|q(0)\\| | tracking median [m/s] | "
          "σ̂ = σ (samples) | \\|q\\| after 12 s | time in Table I | at rest, t ≥ 8 s |\n"
          "|---|---|---|---|---|---|---|---|---|")


def _claim(run: Any, name: str) -> Any:
    return next(c for c in run.claims if c.name == name)


def _run(overrides: dict[str, Any]) -> Any:
    return apply_overrides(MurpheyActuatorArray(), {**BASE, **overrides}).run()


def _cells(run: Any) -> tuple[list[float], list[str], str]:
    """The row's numbers (worst law), the claims' statuses and the σ̂ cell's text."""
    th, fall, alike, track, sigma, reach = (_claim(run, n) for n in (CONVERGE, FALL, ALIKE, TRACK, SIGMA, REACH))
    sig = sigma.value
    worst = min(LAWS, key=lambda law: (sig[law]["samples"] >= 10, sig[law]["fraction"]))
    results = {run.result.metadata["friction"]: run.result, **run.companions}
    rest = []
    for law in LAWS:
        r = results[law]
        late = r.t >= 8.0
        rest.append(float(np.mean(np.linalg.norm(r["qd"][late, :2], axis=1) < REST_SPEED)))
    nums = [max(th.value[law] for law in LAWS), min(fall.value[law]["ratio"] for law in LAWS),
            alike.value["measured"], track.value["measured"], sig[worst]["fraction"],
            reach.value["measured"], min(sig[law]["time_in_table_I"] for law in LAWS), max(rest)]
    status = [c.status[0] for c in (th, fall, alike, track, sigma, reach)]
    return nums, status, f"{sig[worst]['fraction']:.2f} ({sig[worst]['samples']})"


def _row(label: str, nums: list[float], status: list[str], sigma_text: str) -> str:
    cells = [f"{nums[0]:.2f} ({status[0]})", f"{nums[1]:.1f} ({status[1]})", f"{nums[2]:.2f} ({status[2]})",
             f"{nums[3]:.3g} ({status[3]})", f"{sigma_text} ({status[4]})", f"{nums[5]:.2f} ({status[5]})",
             f"{nums[6]:.0%}", f"{nums[7]:.0%}"]
    return f"| {label} | " + " | ".join(cells) + " |"


def _table(rows: tuple[tuple[str, dict[str, Any]], ...]) -> str:
    lines = [HEADER]
    for label, ov in rows:
        lines.append(_row(label, *_cells(_run(ov))))
    return "\n".join(lines)


def counterfactuals() -> str:
    """Per counterfactual: each claim's value (worst law) and status (r reproduced, d deviates,
    f fails), the least time in a Table I state and the largest share of t ≥ 8 s at rest."""
    return _table(COUNTERFACTUALS)


def load_readings() -> str:
    """The same per reading of the normal load the paper does not give."""
    return _table(LOADS)


def _label(ov: dict[str, Any]) -> str:
    def value(v: Any) -> str:
        if isinstance(v, tuple):
            return "(" + ", ".join("π" if x == PI else f"{x:g}" for x in v) + ")"
        return f"{v:g}" if isinstance(v, float) else str(v)
    return ", ".join(f"{k} = {value(v)}" for k, v in ov.items()) or "as registered"


def sensitivity() -> str:
    """Per perturbation, at the paper's gains and with the band removed (K = 1000): each
    claim's value (worst law) and status; a last row per set gives the range over its rows."""
    lines = [HEADER]
    for prefix, extra, perturbations in (("paper", {}, PERTURBATIONS), ("K = 1000", BAND_OFF, BAND_OFF_PERTURBATIONS)):
        allnums, allstatus = [], []
        for ov in perturbations:
            nums, status, sigma_text = _cells(_run({**extra, **ov}))
            allnums.append(nums)
            allstatus.append(status)
            lines.append(_row(f"{prefix} {_label(ov)}", nums, status, sigma_text))
        lo, hi = np.min(allnums, axis=0), np.max(allnums, axis=0)
        seen = ["/".join(sorted({s[i] for s in allstatus})) for i in range(6)]
        fmt = (".2f", ".1f", ".2f", ".3g", ".2f", ".2f")
        cells = [f"{lo[i]:{fmt[i]}}–{hi[i]:{fmt[i]}} ({seen[i]})" for i in range(6)]
        cells += [f"{lo[6]:.0%}–{hi[6]:.0%}", f"{lo[7]:.0%}–{hi[7]:.0%}"]
        lines.append(f"| **{prefix}: range over the rows** | " + " | ".join(cells) + " |")
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"murphey-counterfactuals": counterfactuals,
                                         "murphey-load-readings": load_readings,
                                         "murphey-sensitivity": sensitivity}

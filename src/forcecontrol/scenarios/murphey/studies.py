"""Studies of the Murphey scenario, run as overrides of the registered scenario (the paper's
m = 1, J = 5, K = 10) and reported from its claim values, written into
``<!-- generated: study:NAME -->`` blocks by ``python -m forcecontrol.docs --studies``
(:mod:`forcecontrol.docs`): the other readings (the stiff loop K = 1000, m = 1e-3; a unit
normal force at each contact), and the sensitivity of every claim's status to ±10 % changes of
μ_s, λ and K, the time step and the run's length (the evidence of the deviations)."""

from __future__ import annotations

from typing import Any, Callable

from ..overrides import apply_overrides
from .claims import ALIKE, CONVERGE, FALL, REACH, SIGMA, STIFF, TRACK
from .setup import MurpheyActuatorArray

#: without the reduced overlay (the claims read the dynamic runs only)
BASE = {"overlay_reduced": False}
READINGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("stiff loop K = 1000, m = 1e-3", dict(STIFF)),
    ("unit normal force, paper's K", {"normal_load": "unit"}),
)
LAWS = ("coulomb_viscous", "coulomb", "stiction")
#: the perturbations of the sensitivity study, in the paper's reading and in the stiff one
PERTURBATIONS: tuple[dict[str, Any], ...] = (
    {}, {"mu_s": 1.15}, {"rate": 0.9}, {"rate": 1.1}, {"K": 9.0}, {"K": 11.0},
    {"time_step_s": 0.001}, {"time_step_s": 0.005}, {"sim.duration": 16.0},
)
STIFF_PERTURBATIONS: tuple[dict[str, Any], ...] = (
    {}, {"mu_s": 1.15}, {"rate": 0.9}, {"K": 900.0}, {"K": 1100.0}, {"time_step_s": 0.005}, {"time_step_s": 0.002},
)


def _claim(run: Any, name: str) -> Any:
    return next(c for c in run.claims if c.name == name)


def earlier_readings() -> str:
    """Per reading and friction law: max |q| after 12 s, the time in a Table I state and the
    fraction of 10 Hz samples with σ̂ = σ; per reading the largest pairwise distance / |q(0)|."""
    lines = ["| reading | law | max \\|q\\| after 12 s | time in a Table I state | σ̂ = σ on samples | "
             "largest pairwise distance / \\|q(0)\\| |", "|---|---|---|---|---|---|"]
    for what, extra in READINGS:
        run = apply_overrides(MurpheyActuatorArray(), {**BASE, **extra}).run()
        reach, sigma, alike = (_claim(run, n).value for n in (REACH, SIGMA, ALIKE))
        for law in LAWS:
            lines.append(f"| {what} | {law} | {reach[law]:.2f} | {sigma[law]['time_in_table_I']:.0%} "
                         f"| {sigma[law]['fraction']:.0%} | {alike['measured']:.2f} |")
    return "\n".join(lines)


def _row(label: str, run: Any) -> str:
    th, fall, alike, track, sigma, reach = (_claim(run, n) for n in (CONVERGE, FALL, ALIKE, TRACK, SIGMA, REACH))
    worst_th = max(th.value[law] for law in LAWS)
    worst_ratio = min(fall.value[law]["ratio"] for law in LAWS)
    cells = [f"{worst_th:.2f}", f"{worst_ratio:.1f}", f"{alike.value['measured']:.2f}", f"{track.value['measured']:.3g}",
             f"{sigma.value['measured']:.2f}", f"{reach.value['measured']:.2f}"]
    status = [c.status[0] for c in (th, fall, alike, track, sigma, reach)]
    return f"| {label} | " + " | ".join(f"{v} ({s})" for v, s in zip(cells, status)) + " |"


def sensitivity() -> str:
    """Per perturbation, in the paper's reading and in the stiff one: each claim's measured
    value (worst law) and status (r reproduced, d deviates, f fails)."""
    lines = ["| run | max \\|θ\\| last third [rad] | \\|q\\| ratio | pairwise / \\|q(0)\\| | tracking [m/s] | "
             "σ̂ = σ | \\|q\\| after 12 s |", "|---|---|---|---|---|---|---|"]
    for readings, extra in ((PERTURBATIONS, {}), (STIFF_PERTURBATIONS, STIFF)):
        for ov in readings:
            run = apply_overrides(MurpheyActuatorArray(), {**BASE, **extra, **ov}).run()
            what = ("stiff " if extra else "paper ") + (", ".join(f"{k} = {v:g}" for k, v in ov.items()) or "as registered")
            lines.append(_row(what, run))
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"murphey-earlier-readings": earlier_readings,
                                         "murphey-sensitivity": sensitivity}

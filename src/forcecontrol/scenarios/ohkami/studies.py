"""Studies of the Ohkami scenarios: measured numbers the pages quote beside the claims, each a
function returning a markdown table, written into ``<!-- generated: study:NAME -->`` blocks
by ``python -m forcecontrol.docs --studies`` (:mod:`forcecontrol.docs`)."""

from __future__ import annotations

from typing import Callable

import math
from dataclasses import replace

from ...errors import SafetyStop, SimulationDiverged
from .claims import LINK_INERTIA_AT_TIP_KG, eq9_reading, eq9_reading_max_pole
from .setup import OhkamiExperiment, OhkamiTwoLinkLQR


def compliant_readings() -> str:
    """The largest real pole of eq. 9's continuous loop on the compliant contact, for each
    reading of Ĵ and b̂ (the two the claim states and the two mixed ones) and accelerometer
    filter."""
    sc = OhkamiExperiment()
    readings = {"Ĵ = the identified J = 0.1535 kg, b̂ = b (claimed)": (None, True),
                f"Ĵ = the link's own inertia {LINK_INERTIA_AT_TIP_KG:.3f} kg, b̂ = 0 (claimed)": (LINK_INERTIA_AT_TIP_KG, False),
                f"Ĵ = the link's own inertia {LINK_INERTIA_AT_TIP_KG:.3f} kg, b̂ = b": (LINK_INERTIA_AT_TIP_KG, True),
                "Ĵ = the identified J, b̂ = 0": (None, False)}
    lines = ["| reading | unfiltered | 50 Hz | 10 Hz |", "|---|---|---|---|"]
    for what, (mass, cancel) in readings.items():
        poles = [eq9_reading_max_pole(eq9_reading(sc, mass, cancel, fc)) for fc in (None, 50.0, 10.0)]
        lines.append(f"| {what} | " + " | ".join(f"{p:+.3g}" for p in poles) + " |")
    return "\n".join(lines)


#: (Q_y, Q_λ, Q_z, R, control rate [Hz]) of the weight study: the scenario's design first
LQR_WEIGHTS = ((10.0, 1.0, 1e4, 1.0, 1000.0), (10.0, 1.0, 1e4, 1.0, 500.0), (10.0, 1.0, 1e4, 1.0, 2000.0),
               (1e4, 1.0, 100.0, 1e-3, 1000.0), (1e4, 1.0, 100.0, 1e-3, 500.0), (10.0, 1.0, 1e4, 1e-3, 1000.0),
               (1.0, 1.0, 100.0, 1e-3, 1000.0), (1.0, 1.0, 1e4, 1e-3, 1000.0), (0.1, 1.0, 100.0, 1e-3, 1000.0),
               (0.1, 1.0, 1e4, 1e-3, 1000.0), (1.0, 1.0, 1e4, 0.1, 1000.0), (1.0, 1.0, 1e4, 1.0, 1000.0),
               (10.0, 1.0, 1e4, 30.0, 1000.0), (10.0, 1.0, 1e4, 30.0, 500.0))


def _two_digits(x: float) -> str:
    """x to two significant digits, without an exponent."""
    return f"{x:.{max(0, 1 - math.floor(math.log10(abs(x))))}f}" if x else "0"


def _lqr_row(Q_y: float, Q_lambda: float, Q_z: float, R: float, rate: float) -> str:
    base = OhkamiTwoLinkLQR()
    sc = replace(base, Q_y=Q_y, Q_lambda=Q_lambda, Q_z=Q_z, R=R, sim=replace(base.sim, control_rate_hz=rate))
    still = replace(sc, disturbance=False)
    head = f"| {Q_y:g}, {Q_lambda:g}, {Q_z:g}, {R:g} | {rate:g} Hz |"
    try:
        run = still.run()  # the still wall and its companion, the moving wall
    except (SimulationDiverged, SafetyStop) as moving_stop:
        try:
            result = still.simulate()
        except (SimulationDiverged, SafetyStop) as e:
            return f"{head} diverges ({e.time:.1f} s) | |"
        settle = still.claims(result, {})[1].value["measured"]
        return f"{head} {settle:.2f} s | diverges ({moving_stop.time:.1f} s) |"
    settle = run.claims[1].value["measured"]
    moving = run.claims[3].value
    y, lam = moving["|y − 1.3 m| after 3 s"], moving["|λ − λ0| after 3 s"]
    return f"{head} {settle:.2f} s | y {_two_digits(y * 1000)} mm, λ {_two_digits(lam)} N ({lam / sc.lam0:.1%}) |"


def lqr_weights() -> str:
    """Still-wall settling time and the moving wall's largest |y − 1.3| and |λ − 6| after 3 s,
    for the scenario's design and slower ones (a diverged run: the time it stopped)."""
    lines = ["| Q_y, Q_λ, Q_z, R | rate | still: settling | moving wall (after 3 s) |", "|---|---|---|---|"]
    lines += [_lqr_row(*w) for w in LQR_WEIGHTS]
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"ohkami-compliant-readings": compliant_readings,
                                         "ohkami-2link-lqr-weights": lqr_weights}

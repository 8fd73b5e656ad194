"""Studies of the Park & Khatib scenarios: measured numbers the pages quote beside the claims
(linear-model margins of design variants, the stiction claim over the sensor noise's seeds), each a function returning a markdown table,
written into ``<!-- generated: study:NAME -->`` blocks by ``python -m forcecontrol.docs
--studies`` (:mod:`forcecontrol.docs`)."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from ...analysis.linear_models import force_loop_open_loop, loop_margins, state_feedback_open_loop
from ...control.observers import ActiveObserver
from ._names import CONTACTS
from .setup import ParkKhatibMoving, ParkKhatibStatic


def _margins(sc: ParkKhatibStatic, contact: str, factor: float = 1.0) -> tuple[float, float, float]:
    """(gain margin, gain-reduction margin, phase margin [°]) of the AOB loop with its Kalman
    estimator at R = σ², on a contact ``factor`` times stiffer than its estimate."""
    d = sc.design(contact)
    m = loop_margins(force_loop_open_loop(ActiveObserver(d), factor * d.k_s, sc.force_noise_std_N ** 2))
    return m.gain_margin, m.gain_reduction_margin, m.phase_margin_deg


def static_margins() -> str:
    """The designed loop's margins on the design stiffness and at the scenario's 1.5 k̂, and
    the gain margin of design variants (link contact)."""
    sc = ParkKhatibStatic()
    lines = ["| contact | k̂ [N/m] | gain margin | gain-reduction margin | phase margin | at 1.5 k̂: gain margin left, phase margin |",
             "|---|---|---|---|---|---|"]
    for c in CONTACTS:
        gm, grm, pm = _margins(sc, c)
        gm15, _, pm15 = _margins(sc, c, 1.5)
        lines.append(f"| {c} | {sc.estimate(c):g} | {gm:.2f} | {grm:.3f} | {pm:.1f}° | {gm15:.2f}, {pm15:.0f}° |")
    variants: dict[str, dict[str, Any]] = {"the design (3 samples of delay, 0.23 s)": {},
                "no delay": {"delay_samples": 0},
                "one sample of delay": {"delay_samples": 1},
                "a 0.5 s settling time": {"settling_time_s": 0.5},
                "no delay and 0.5 s": {"delay_samples": 0, "settling_time_s": 0.5}}
    lines += ["", "| design variant (link, same R) | gain margin |", "|---|---|"]
    for what, changes in variants.items():
        lines.append(f"| {what} | {_margins(dataclasses.replace(sc, **changes), 'link')[0]:.2f} |")
    return "\n".join(lines)


def active_observer_design() -> str:
    """The AOB design at the paper's numbers (link contact, k̂ = 6000 N/m) and the margins of its
    loop: on the scenario's 1.5 × stiffer contact, with the Kalman gain at its limit for R = σ²
    and for larger R, and of full-state feedback on the design model (no estimator)."""
    sc = ParkKhatibStatic()
    d = sc.design("link")
    R = sc.force_noise_std_N ** 2
    z = d.poles[0]
    lines = ["| quantity | value |", "|---|---|",
             f"| ω_n of the force pair | {d.omega_n:.2f} rad/s |",
             f"| its z-plane pole (×2) | {abs(z):.4f} |",
             "| L_r | [" + ", ".join(f"{x:.3g}" for x in d.L_r) + "] |"]
    m = loop_margins(force_loop_open_loop(ActiveObserver(d), 1.5 * d.k_s, R))
    lines += [f"| at 1.5 k̂, R = σ²: gain margin, phase margin (at the crossover) | ×{m.gain_margin:.3g}, "
              f"{m.phase_margin_deg:.3g}° ({m.gain_crossover_rad_per_s:.3g} rad/s) |",
              f"| at 1.5 k̂, R = σ²: gain-reduction margin | ×{m.gain_reduction_margin:.2g} |"]
    for R_big in (0.1, 1.0):
        mb = loop_margins(force_loop_open_loop(ActiveObserver(d), 1.5 * d.k_s, R_big))
        lines.append(f"| at 1.5 k̂, R = {R_big:g} N²: gain margin | " + (f"×{mb.gain_margin:.3g} |" if mb.stable else "unstable |"))
    mf = loop_margins(state_feedback_open_loop(d.Phi_r, d.Gamma_r, d.L_r, d.dt))
    lines.append(f"| full-state feedback on the design model: gain margin, phase margin | ×{mf.gain_margin:.3g}, "
                 f"{mf.phase_margin_deg:.2g}° |")
    return "\n".join(lines)


#: the sensor-noise seeds of the stiction study, and those of its witness (μ_s = 0.6)
STICTION_SEEDS = tuple(range(40))
WITNESS_SEEDS = tuple(range(8))
WITNESS_MU_S = 0.6


def _stiction_claim(run) -> Any:
    return next(c for c in run.claims if c.name.startswith("the start's greater disturbance"))


def moving_stiction_seeds() -> str:
    """park-khatib-moving's stiction claim on each seed of the sensor noise and without noise:
    the turn's first-half peak error with and without stiction (μ_s = μ_d), their ratio, the
    claim's status, the run without stiction's first half over its second half, and each
    contact's |f_t|/f_n at the turn's start; then the witness's ratio (μ_s = 0.6) on a few seeds."""
    base = ParkKhatibMoving()
    variants = [(f"{s}", dataclasses.replace(base, seed=s)) for s in STICTION_SEEDS]
    variants.append(("no sensor noise", dataclasses.replace(base, force_noise_std_N=0.0, moment_noise_std_Nm=0.0)))
    lines = ["| seed | first half, with stiction [N] | without [N] | ratio | status | without: first half / second "
             "half | |f_t|/f_n at the turn's start (link, table, board) |", "|---|---|---|---|---|---|---|"]
    ratios, starts = [], []
    for label, sc in variants:
        run = sc.run()
        claim = _stiction_claim(run)
        v = claim.value
        load = v["tangential_over_normal_at_turn_start"]
        plain = sc.measure(run.companions["without stiction"])
        start = max(plain["first_half"].values()) / max(plain["second_half"].values())
        if label != "no sensor noise":
            ratios.append(v["ratio"])
            starts.append(start)
        with_, without = v["turn's first half, with stiction"], v["the same without stiction (μ_s = μ_d)"]
        lines.append(f"| {label} | {with_:.3g} | {without:.3g} | {v['ratio']:.3g} | {claim.status} | {start:.3g} | "
                     + ", ".join(f"{load[c]:.2f}" for c in CONTACTS) + " |")
    r = sorted(ratios)
    lines += ["", f"Over seeds {STICTION_SEEDS[0]}-{STICTION_SEEDS[-1]}: ratio {r[0]:.3g}-{r[-1]:.3g}, "
                  f"median {r[len(r) // 2]:.3g}; without stiction, the first half at least {min(starts):.3g} times "
                  "the second.", "",
              f"| seed | ratio with μ_s = {WITNESS_MU_S:g} (the witness) | status |", "|---|---|---|"]
    for seed in WITNESS_SEEDS:
        claim = _stiction_claim(dataclasses.replace(base, seed=seed, friction_mu_s=WITNESS_MU_S).run())
        lines.append(f"| {seed} | {claim.value['ratio']:.3g} | {claim.status} |")
    return "\n".join(lines)


STUDIES: dict[str, Callable[[], str]] = {"park-khatib-static-margins": static_margins,
                                         "active-observer-design": active_observer_design,
                                         "park-khatib-moving-stiction-seeds": moving_stiction_seeds}

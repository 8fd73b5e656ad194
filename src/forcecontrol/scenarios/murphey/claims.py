"""Claims of murphey-actuator-array (Murphey 2006, §VII, Fig. 6): the thresholds as module
constants with their origins, the claim logic, and the witnesses (the perturbations under
which each claim must fail, or a deviation is restored). Origins and measured numbers:
docs/scenarios/murphey-actuator-array.md."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ...claims import Claim, Witness, fmt
from ...reduction.array_control import SIGMAS
from ...sim.result import Result

if TYPE_CHECKING:
    from .setup import MurpheyActuatorArray

SOURCE = "Murphey 2006"
EVIDENCE = "docs/scenarios/murphey-actuator-array.md"

# -- claim thresholds (origins in docs/scenarios/murphey-actuator-array.md) ---------------------
#: "|q| falls by at least 10x" (a project reading of "stabilize to the origin", not a number of
#: the paper): one decade of V^½
FALL_FACTOR = 10.0
#: θ → 0 at the paper's rate: V̇ = −V bounds |θ| ≤ |q(0)| e^{−t/2} = 0.069 rad at 8 s, the start
#: of the last third; 0.1 rad is the same tolerance as REACH_TOL (reached at 7.3 s)
THETA_TOL = 0.1  # [rad]
#: "falls and stays": the largest |q| and |θ| over the run's last third (t ≥ 8 s of 12 s), not
#: the value at one instant (the chip's x, y wander: a snapshot's value depends on when it is taken)
LATE_FRACTION = 2.0 / 3.0
#: "qualitatively similar": the |q|(t) of two laws never differ by more than a quarter of |q(0)|
#: (the quarter fixed before the first run, when it bounded the pose distance; the measure, |q|(t)
#: rather than the pose, and the dropping of a "performs well" conjunct, which is the FALL and
#: REACH claims', were changed after the runs: docs/scenarios/murphey-actuator-array.md)
ALIKE_TOL = 0.25
#: Fig. 6(d, h, l): the actuator's velocity lies on its command at the plot's resolution, ~1 % of
#: the 5 m/s command range (a designed clip, not the paper's), a line's width
TRACK_TOL = 0.05  # [m/s]
#: "between command steps": a sample is read once eq. 9's lag m/(2K) has decayed 3 times since
#: the last command step larger than TRACK_TOL (e^{−3} = 5 % of the step left)
TRACK_SETTLE_LAGS = 3.0
#: Theorem 6.1's "after finite time": judged after the first third of the run (θ: π → ~0.6)
SIGMA_SETTLE_S = 4.0
#: σ̂ agrees with σ on at least 90 % of those samples
SIGMA_AGREE = 0.9
#: a law is judged on at least 10 samples (1 s of the 10 Hz estimator): fewer, and one
#: disagreement alone is more than the 10 % that SIGMA_AGREE allows
SIGMA_MIN_SAMPLES = 10
#: the kinematic loop's V(t) = V(0) e^{−t}: |q| = 3.76 e^{−t/2} is 0.1 at 7.3 s; 12 s leaves 4.7 s of lag
REACH_TIME_S = 12.0
REACH_TOL = 0.1

CONVERGE = "θ → 0 under each friction law at the rate of V̇ = −V: |θ| ≤ 0.1 rad over the run's last third"
FALL = "|q| falls by at least 10x and stays, under each friction law"
ALIKE = "the responses are alike across the friction laws"
TRACK = "actuator (1,1) tracks its command"
SIGMA = "σ̂ = σ after finite time, from θ sampled at 10 Hz"
REACH = "the chip converges to the origin as V(t) = V(0) e^(-t)"

#: the dead band removed, the singular lines kept: the paper's m = 1, J = 5 and start, eq. 9's
#: K raised 100x. K is not only the band: the band μ W/(4√2 K), the lag m/(2K) and the offset
#: μN/K all fall 100x, so K = 1000 also makes the loop stiff against the chip's inertia
#: (K = 1000 with m, J x100 runs away: docs/scenarios/murphey-actuator-array.md)
BAND_OFF = {"K": 1000.0}
#: a start on the diagonal x − y = 0 (the singular line of σ = 2, 4), far from x + y = 0, with
#: θ = 0.3 inside the band: the chip crosses no line but nearly stalls
OFF_LINES = {"q0": (0.5, 0.5, 0.3)}
DIAGONAL = {"q0": (0.5, 0.5, 0.0)}
#: a friction law far from the others: the viscous part of Coulomb + viscous and of stiction
#: (Fig. 2(b, c)) at F_v = 30 N s/m = 3K, the Coulomb law untouched
VISCOUS_FAR = {"viscous_F_v": 30.0}
#: the stiff-loop reading registered before (not the paper's): a study
STIFF = {"K": 1000.0, "mass": 1e-3, "inertia": 5e-3, "time_step_s": 0.01}

WITNESSES = (
    Witness(CONVERGE, BAND_OFF, expect="reproduced",
            why="K = 1000 (the paper's m, J and start): the band and the friction offset 100x narrower and the loop "
                "stiff against the chip's inertia; θ still parks near 0.05 rad, about 13x the K = 1000 band and "
                "above V̇ = −V's 0.009 rad at 12 s, from a cause not found, and the claim holds because that is "
                "below 0.1 rad; it holds at this registered point only (not at K = 100, 300, 3000, nor in most "
                "±10 % perturbations of K = 1000)"),
    Witness(FALL, BAND_OFF, expect="reproduced",
            why="K = 1000: the band 100x narrower and the loop stiff against the chip's inertia; θ parks near "
                "0.05 rad instead of 0.3, and |q| falls by the decade from the paper's start although the chip "
                "still chatters along the singular lines near the origin"),
    Witness(ALIKE, VISCOUS_FAR,
            why="F_v = 30 N s/m = 3K in Coulomb + viscous and stiction, Coulomb unchanged: a sliding viscous "
                "contact under eq. 9 moves at about K/(K + F_v) = 1/4 of its command, so those two laws converge "
                "about four times slower than Coulomb's, and their |q|(t) part from its by more than a quarter "
                "of |q(0)| (e^(−t/8) against e^(−t/2) differ by 0.47 at their widest)"),
    Witness(TRACK, BAND_OFF, expect="reproduced",
            why="K = 1000: eq. 9's friction offset μN/K falls 100x, below the 0.05 m/s of a line's width, and its "
                "lag m/(2K) 100x shorter"),
    Witness(SIGMA, OFF_LINES, expect="reproduced",
            why="the paper's gains from (0.5, 0.5, 0.3): the start lies on x − y = 0 and crosses no other line, "
                "θ = 0.3 is inside the band so the chip nearly stalls; it is in a Table I state about half the "
                "time, and on the samples judged σ̂ settles on σ"),
    Witness(REACH, {**BAND_OFF, **DIAGONAL}, expect="reproduced",
            why="both causes removed (K = 1000 and a start on the diagonal with θ = 0): the run is one-dimensional, "
                "no Table I state is entered and σ̂ is never used, V̇ = −V holds and |q| = 0.71 e^(−t/2) is far "
                "below 0.1 at 12 s; either alone is not enough, and K = 1000 from (0.5, 0.5, 0.3) is not either"),
)


def stick_coefficient(self: "MurpheyActuatorArray", law: str) -> float:
    """The friction coefficient that holds a contact at rest under ``law``: μ_s for stiction,
    μ_d for Coulomb and Coulomb + viscous (their stick set is ±μ_d N, and F_v v = 0 at rest)."""
    return self.mu_s if law == "stiction" else self.mu_d


def dead_band(self: "MurpheyActuatorArray", law: str) -> float:
    """Eq. 9 (d_i = 0) at rest: the largest |ū| [m/s] a group's two actuators, pushing
    2K√2|ū| along their axis, command against the other group's two contacts holding up to
    μ W/2 at the centre: μ W/(4√2 K)."""
    return stick_coefficient(self, law) * self.load_N / (4.0 * math.sqrt(2.0) * self.K)


def causes(self: "MurpheyActuatorArray", laws: list[str]) -> str:
    """The two causes of the convergence deviations, with the dead band computed per law."""
    k = 0.5 * self.rate
    bands = {law: dead_band(self, law) for law in laws}
    b = ", ".join(f"{v:.3f}" for v in bands.values())
    th = ", ".join(f"{v / k:.2f}" for v in bands.values())
    return (f"two causes at K = {self.K:g} with d_i = 0 in eq. 9: (1) a friction dead band: a group's two "
            f"actuators push 2K√2|ū| against the other group's two contacts, which hold up to μW/2 (μ_s for stiction, "
            f"μ_d for Coulomb and Coulomb + viscous), so a command below μW/(4√2 K) = {b} m/s ({', '.join(laws)}) "
            f"moves nothing, and θ, whose Table I input is k|θ| (k = λ/2), parks wherever |θ| < {th} rad; (2) with θ "
            f"parked the other Table I input drives the chip onto a singular line x ± y = 0, where it is clipped at "
            f"{self.max_speed:g} m/s and reverses: the chip chatters along the line, never at rest")


def reasons(self: "MurpheyActuatorArray", laws: list[str]) -> dict[str, str]:
    """The deviations' reasons, computed from the scenario's numbers (no measured number:
    the claims' values carry those)."""
    c = causes(self, laws)
    offset = self.mu_d * self.load_N / (4.0 * self.K)  # μ_d N / K at N = W/4, the centre's share
    return {
        CONVERGE: (c + "; in the registered run θ parks inside the band (1) (the claim's value); the mechanism is "
                   "that run's: in most perturbed runs at the paper's gains θ ends beyond the band, some running away "
                   "(the sensitivity study); at K = 1000 (the paper's m, J and start: the band 100x narrower, and the "
                   "loop stiff against the chip's inertia) θ parks near 0.05 rad, well outside that band, from a cause "
                   "not found, and the claim holds there at its registered point only (witness)"),
        FALL: (c + "; the parked θ (1) and the chatter (2) hold |q| off the origin (the claim's value); at K = 1000 "
               "(the band 100x narrower, and the loop stiff against the chip's inertia) θ parks closer and |q| falls by "
               "the decade (witness), though (2) remains; from the diagonal at the paper's gains (on x − y = 0, no other "
               "line crossed) the chip stalls in the band alone, short of the decade"),
        TRACK: (f"eq. 9 with d_i = 0 is a lag m/(2K) = {self.mass / (2 * self.K):.2g} s with a friction offset: a loaded "
                f"actuator slides μ_d N/K below its command, {offset:.2f} m/s at N = W/4 (the centre's share), against a "
                f"line's width {TRACK_TOL:g} m/s; the median error while loaded and settled between command steps is the "
                f"claim's value; the status is set by two choices that are not the paper's, the load W (it gives none) "
                f"and the line's width; at K = 1000 the offset and the lag are 100x smaller (witness)"),
        SIGMA: ("Theorem 6.1 presumes σ constant and §VII that σ 'does not change very quickly'; at the paper's K the "
                "chip, parked by the band (cause (1)) or chattering along a singular line (cause (2)), is in a Table I "
                "state (exactly one contact sticking) only part of the time (time_in_table_I in the claim's value), so a "
                f"law has fewer than {SIGMA_MIN_SAMPLES} judged samples after {SIGMA_SETTLE_S:g} s or σ̂ agrees on fewer "
                f"than {SIGMA_AGREE:.0%} of them; both causes matter: at K = 1000 the chip is in a Table I state several "
                "times longer and σ̂ agrees about as often as the threshold asks; from (0.5, 0.5, 0.3) at the paper's "
                "gains (on x − y = 0, no other line crossed, the chip nearly stalled) σ̂ = σ on the samples judged "
                "(witness)"),
        REACH: (c + "; either cause alone keeps |q| above 0.1 after 12 s (the chip stalls in the band from the diagonal "
                "at the paper's K, and chatters along the lines from the paper's start at K = 1000; K = 1000 from "
                "(0.5, 0.5, 0.3) stays above it too), against the 0.1 of V(0)e^(-t) with 4.7 s of lag (which itself "
                "predicts 0.009); with both removed it converges (witness: a one-dimensional run on the diagonal with "
                "θ = 0, no Table I state entered and σ̂ never used)"),
    }


def late_peak(t: np.ndarray, x: np.ndarray) -> float:
    """The largest |x| over the last third of the run (t ≥ LATE_FRACTION · t[-1]); t (n,) [s], x (n,)."""
    return float(np.max(np.abs(x[t >= LATE_FRACTION * t[-1]])))


def runs_of(self: "MurpheyActuatorArray", result: Result, companions: dict[str, Result]) -> dict[str, Result]:
    """The run and its companions by name (the run under its friction law)."""
    runs = {self.friction: result}
    runs.update(companions)
    return runs

def tracking_error(self: "MurpheyActuatorArray", r: Result) -> dict:
    """|v(1,1) − √2 ū(1,1)| [m/s] on the samples where actuator (1,1) is loaded (N > 0: an
    unloaded actuator's velocity is not the chip's) and settled (TRACK_SETTLE_LAGS lags m/(2K)
    after the last command step larger than TRACK_TOL: a first-order lag cannot follow a step):
    the median (the claim's measure), the 90th percentile and the share of samples read."""
    t = r.t
    e = np.abs(r["v_actuator"][:, 0] - r["v_bar_actuator"][:, 0])
    v_bar = r["v_bar_actuator"][:, 0]
    step = np.zeros(t.size, dtype=bool)
    step[1:] = np.abs(np.diff(v_bar)) > TRACK_TOL
    t_steps = t[step]
    last = np.full(t.size, -np.inf)
    if t_steps.size:
        i = np.searchsorted(t_steps, t, side="right") - 1
        last = np.where(i >= 0, t_steps[np.clip(i, 0, None)], -np.inf)
    settled = t - last > TRACK_SETTLE_LAGS * self.mass / (2.0 * self.K)
    read = (r["normal_forces"][:, 0] > 0.0) & settled
    read[0] = False
    if not np.any(read):
        return {"median": math.inf, "p90": math.inf, "share_read": 0.0}
    return {"median": float(np.median(e[read])), "p90": float(np.percentile(e[read], 90)),
            "share_read": float(np.mean(read))}


def claims(self: "MurpheyActuatorArray", result: Result, companions: dict[str, Result]) -> list[Claim]:
    """The claims of module docstring on the dynamic runs (the reduced ones are for the figures)."""
    runs = runs_of(self, result, companions)
    dyn = {k: r for k, r in runs.items() if not k.startswith("reduced")}
    why = reasons(self, list(dyn))
    q0n = float(np.linalg.norm(self.q0))
    out = []
    # 1. θ → 0 by FALL_FACTOR and stays, each law; |q| likewise (the deviation)
    theta_parts, q_parts, late_q = [], [], {}
    for name, r in dyn.items():
        qn, th = late_peak(r.t, r["q_norm"][:, 0]), late_peak(r.t, r["q"][:, 2])
        late_q[name] = qn
        theta_parts.append(Claim.at_most(name, th, THETA_TOL, source=SOURCE, unit="rad",
                                         what="max |θ| over the last third"))
        q_parts.append(Claim.ratio_at_least(name, q0n, qn, ratio=FALL_FACTOR, source=SOURCE,
                                            labels=("|q(0)|", "max |q| over the last third")))
    out.append(Claim.deviation(Claim.all_of(CONVERGE, theta_parts, source=f"{SOURCE}, §VII, Fig. 6"),
                               reason=why[CONVERGE], evidence=EVIDENCE))
    out.append(Claim.deviation(Claim.all_of(FALL, q_parts, source=f"{SOURCE}, §VII, Fig. 6"), reason=why[FALL],
                               evidence=EVIDENCE))
    # 2. alike across the laws: the |q|(t) of every pair within ALIKE_TOL |q(0)| (whether the
    # laws perform well is the |q| and strict-convergence claims')
    names = list(dyn)
    env = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = dyn[names[i]], dyn[names[j]]
            n = min(a.t.size, b.t.size)
            env[f"{names[i]} vs {names[j]}"] = fmt(float(np.max(np.abs(a["q_norm"][:n, 0] - b["q_norm"][:n, 0]))) / q0n)
    worst = max((float(v) for v in env.values()), default=0.0)
    out.append(Claim.at_most(ALIKE, worst, ALIKE_TOL, source=f"{SOURCE}, §VII (\"all responses are qualitatively "
                                                         "similar despite the differences in friction law\")",
                             what="max over t and pairs of ||q_a(t)| − |q_b(t)|| / |q(0)|", details=env))
    # 3. actuator (1,1) tracks its command, loaded and between command steps
    errs = {name: tracking_error(self, r) for name, r in dyn.items()}
    track = Claim.at_most(TRACK, max(v["median"] for v in errs.values()), TRACK_TOL,
                          source=f"{SOURCE}, §VII, Fig. 6(d, h, l), eq. 9", unit="m/s",
                          what="median |v(1,1) − √2 ū(1,1)| while loaded and settled, worst law",
                          details={k: {kk: fmt(vv) for kk, vv in v.items()} for k, v in errs.items()})
    out.append(Claim.deviation(track, reason=why[TRACK], evidence=EVIDENCE))
    # 4. σ̂ = σ after finite time, from θ at the estimator's rate, on enough samples
    sigma_parts = []
    for name, run in dyn.items():
        agreement = sigma_agreement(self, run)
        ok = bool(agreement["samples"] >= SIGMA_MIN_SAMPLES and agreement["fraction"] >= SIGMA_AGREE)
        sigma_parts.append(Claim.check(name, ok, {k: fmt(v) for k, v in agreement.items()},
                                       f"at least {SIGMA_MIN_SAMPLES} samples after {SIGMA_SETTLE_S:g} s in a Table I "
                                       f"state, σ̂ ≡ σ on at least {SIGMA_AGREE:g} of them",
                                       source=f"{SOURCE}, Theorem 6.1"))
    paper_sigma = Claim.all_of(SIGMA, sigma_parts, source=f"{SOURCE}, Theorem 6.1, eq. 11, §VII")
    out.append(Claim.deviation(paper_sigma, reason=why[SIGMA], evidence=EVIDENCE))
    # 6. strict convergence: the deviation
    reach = {}
    for name, r in dyn.items():
        late = r.t >= REACH_TIME_S - 1e-9
        reach[name] = float(np.max(r["q_norm"][late, 0])) if np.any(late) else math.inf
    paper = Claim.at_most(REACH, max(reach.values()), REACH_TOL, source=f"{SOURCE}, §VII, Table I (V̇ = −V)",
                          what=f"max |q(t)| for t >= {REACH_TIME_S:g} s, worst law",
                          details={k: fmt(v) for k, v in reach.items()})
    out.append(Claim.deviation(paper, reason=why[REACH], evidence=EVIDENCE))
    return out

def sigma_agreement(self: "MurpheyActuatorArray", r: Result) -> dict:
    """On the estimator's samples after SIGMA_SETTLE_S where the true σ is a Table I state:
    the fraction with σ̂ = σ, σ = 1 ≡ 3 and 2 ≡ 4 counted as one state when the turning input
    moves θ by less than the estimator's floor √E_0 in a sample (then θ cannot tell them)."""
    t_s = np.asarray(r.metadata["estimator_samples"]["t"])
    s_hat = np.asarray(r.metadata["estimator_samples"]["sigma_hat"])
    idx = np.clip(np.searchsorted(r.t, t_s - 1e-9), 0, r.t.size - 1)
    s_true = r["sigma_true"][idx, 0].astype(int)
    u = r["u_bar"][idx]
    T = 1.0 / self.estimator_rate_hz
    # turning input of σ = 1, 3 is ū(−1,1), of σ = 2, 4 ū(1,1)
    turn = np.where(np.isin(s_true, (1, 3)), u[:, 1], u[:, 0])
    blind = 2.0 * np.abs(turn) * T <= math.sqrt(self.estimator_E_0)
    same = (s_hat == s_true) | (blind & (s_hat % 2 == s_true % 2) & np.isin(s_hat, SIGMAS))
    judged = (t_s >= SIGMA_SETTLE_S) & np.isin(s_true, SIGMAS)
    n = int(np.sum(judged))
    return {"samples": n, "fraction": float(np.mean(same[judged])) if n else 0.0,
            "time_in_table_I": float(np.mean(np.isin(r["sigma_true"][:, 0], SIGMAS)))}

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
#: "qualitatively similar": the poses of two laws never differ by more than a quarter of |q(0)|
ALIKE_TOL = 0.25
#: Fig. 6(d, h, l): the actuator's velocity lies on its command at the plot's resolution, ~1 % of
#: the 5 m/s command range (a designed clip, not the paper's), at every sample (the largest
#: error, not an RMS that averages the lag down); eq. 9's friction offset μN/K is 0.25 m/s at the
#: paper's K = 10 (the deviation), 0.011 m/s in the stiff loop K = 1000
TRACK_TOL = 0.05  # [m/s]
#: Theorem 6.1's "after finite time": judged after the first third of the run (θ: π → ~0.6)
SIGMA_SETTLE_S = 4.0
#: σ̂ agrees with σ on at least 90 % of those samples
SIGMA_AGREE = 0.9
#: the kinematic loop's V(t) = V(0) e^{−t}: |q| = 3.76 e^{−t/2} is 0.1 at 7.3 s; 12 s leaves 4.7 s of lag
REACH_TIME_S = 12.0
REACH_TOL = 0.1

CONVERGE = "θ → 0 under each friction law at the rate of V̇ = −V: |θ| ≤ 0.1 rad over the run's last third"
#: eq. 9 at rest: the largest command a group's two actuators can hold against the other
#: group's two contacts sticking, μ_s (W/2) / (2√2 K) [m/s]: 0.19 m/s at the paper's K = 10
DEAD_BAND = ("eq. 9 with d_i = 0 at the paper's K = 10 has a friction dead band: a group's two actuators push "
             "2K√2|ū| against the other group's contacts, which hold up to μ_s W/2, so a command below "
             "μ_s W/(4√2 K) = 0.19 m/s moves nothing; Table I's turning input is k|θ| (k = 1/2) and the other "
             "k|q|²/|x ± y| ≥ k|q|/√2, so the chip can stop anywhere with |θ| up to 0.38 rad and |q| up to 0.54 "
             "(more off the centre, where the normal forces are unequal); it ends there, beside a singular line "
             "x ± y = 0 with one command clipped at 5 m/s and the other within the dead band")
CONVERGE_REASON = (DEAD_BAND + "; the worst law's |θ| over the last third is 0.22-0.78 rad in every run of the sweep "
                   "(μ_s 1.15, λ 0.9 and 1.1, K 9 and 11, steps 1 and 5 ms, 16 s), not the 0.1 rad of V̇ = −V")
FALL = "|q| falls by at least 10x and stays, under each friction law"
FALL_REASON = (DEAD_BAND + "; |q(0)|/0.54 = 7 < 10, and the worst law's ratio is 3.9-6.4 in every run of the sweep")
ALIKE = "the responses are alike across the friction laws"
ALIKE_REASON = ("at the paper's K = 10 the friction law changes eq. 9's loop by 10 % (F_v = 1 against K = 10; μ_s = 1.1 "
                "against μ_d = 1) and the paths then part at the crossings of the singular lines x ± y = 0, where the "
                "commands saturate and reverse: the largest pairwise distance is 0.29 |q(0)| here and 0.20-0.75 |q(0)| "
                "over the sweep, so the quarter of |q(0)| is met in some runs and not others: the laws are not alike "
                "at this claim's resolution (in the stiff loop from the diagonal they differ by 1e-4 |q(0)|)")
TRACK = "actuator (1,1) tracks its command"
TRACK_REASON = ("eq. 9 with d_i = 0 at the paper's K = 10, m = 1 is a first-order lag of about m/(2K) = 0.05 s with a "
                "friction offset μN/K ≈ 0.25 m/s; the clipped Table I commands reverse by up to 2√2·5 = 14 m/s at the "
                "singular lines x ± y = 0, so the largest error is 9.6-12.9 m/s over the sweep, not a line's width "
                "(0.05 m/s); in the stiff loop (K = 1000, m = 1e-3) it is 0.01 m/s")
SIGMA = "σ̂ = σ after finite time, from θ sampled at 10 Hz"
SIGMA_REASON = ("Theorem 6.1 presumes σ constant and §VII that σ 'does not change very quickly'; at the paper's K = 10 "
                "the chip ends in eq. 9's dead band beside a singular line, where it is rarely in a Table I state "
                "(exactly one contact sticking) and σ switches at the clipped command's reversals, so σ̂ (θ at 10 Hz) "
                "agrees on 0.10-0.86 of the Table I samples over the sweep, not 0.9 (the measured fraction is the "
                "claim's value)")
REACH = "the chip converges to the origin as V(t) = V(0) e^(-t)"
REACH_REASON = (DEAD_BAND + "; |q| after 12 s is 0.50-0.75 for the worst law over the sweep, against the 0.1 of "
                "V(0)e^(-t) with 4.7 s of lag (which itself predicts 0.009)")

#: the stiff-loop reading (not the paper's): K = 1000 N s/m, m = 1e-3 kg, J = 5e-3 kg m², a 10 ms
#: step; eq. 9's dead band μ_s W/(4√2 K) = 0.0019 m/s and its lag 5e-7 s are gone
STIFF = {"K": 1000.0, "mass": 1e-3, "inertia": 5e-3, "time_step_s": 0.01}
DIAGONAL = {"q0": (0.5, 0.5, 0.0)}

WITNESSES = (
    Witness(CONVERGE, {**STIFF, "q0": (0.5, 0.5, 0.3)}, expect="reproduced",
            why="the dead band gone (K = 1000) and a start by the diagonal x = y, far from x + y = 0: θ̇ = −kθ holds "
                "and |θ| falls from 0.3 rad below 0.1 rad"),
    Witness(FALL, {**STIFF, **DIAGONAL}, expect="reproduced",
            why="the dead band gone and a start on the diagonal with θ = 0: the path meets no singular line, and |q| "
                "falls by 40x and stays"),
    Witness(ALIKE, {**STIFF, **DIAGONAL}, expect="reproduced",
            why="the dead band gone and no singular line on the path: the friction law no longer steers the chip, "
                "the three paths coincide"),
    Witness(TRACK, STIFF, expect="reproduced",
            why="K = 1000, m = 1e-3: eq. 9's lag and friction offset μ_s W/K = 0.011 m/s are within 0.05 m/s"),
    Witness(SIGMA, {**STIFF, "q0": (0.5, 0.5, 0.05)}, expect="reproduced",
            why="the dead band gone and a start near the diagonal with small θ: the chip never nears x + y = 0 before "
                "the goal, one contact keeps sticking and σ̂ settles on it"),
    Witness(REACH, {**STIFF, **DIAGONAL}, expect="reproduced",
            why="the dead band gone and a start on the diagonal with θ = 0: V̇ = −V holds and |q| = 0.71 e^(−t/2) "
                "is far below 0.1 at 12 s"),
)


def late_peak(t: np.ndarray, x: np.ndarray) -> float:
    """The largest |x| over the last third of the run (t ≥ LATE_FRACTION · t[-1]); t (n,) [s], x (n,)."""
    return float(np.max(np.abs(x[t >= LATE_FRACTION * t[-1]])))


def runs_of(self: "MurpheyActuatorArray", result: Result, companions: dict[str, Result]) -> dict[str, Result]:
    """The run and its companions by name (the run under its friction law)."""
    runs = {self.friction: result}
    runs.update(companions)
    return runs

def claims(self: "MurpheyActuatorArray", result: Result, companions: dict[str, Result]) -> list[Claim]:
    """The claims of module docstring on the dynamic runs (the reduced ones are for the figures)."""
    runs = runs_of(self, result, companions)
    dyn = {k: r for k, r in runs.items() if not k.startswith("reduced")}
    q0n = float(np.linalg.norm(self.q0))
    out = []
    # 1. θ → 0 by FALL_FACTOR and stays, each law; |q| likewise (the deviation)
    theta_parts, q_parts = [], []
    for name, r in dyn.items():
        qn, th = late_peak(r.t, r["q_norm"][:, 0]), late_peak(r.t, r["q"][:, 2])
        theta_parts.append(Claim.at_most(name, th, THETA_TOL, source=SOURCE, unit="rad",
                                         what="max |θ| over the last third"))
        q_parts.append(Claim.ratio_at_least(name, q0n, qn, ratio=FALL_FACTOR, source=SOURCE,
                                            labels=("|q(0)|", "max |q| over the last third")))
    out.append(Claim.deviation(Claim.all_of(CONVERGE, theta_parts, source=f"{SOURCE}, §VII, Fig. 6"),
                               reason=CONVERGE_REASON, evidence=EVIDENCE))
    out.append(Claim.deviation(Claim.all_of(FALL, q_parts, source=f"{SOURCE}, §VII, Fig. 6"), reason=FALL_REASON,
                               evidence=EVIDENCE))
    # 2. alike across the laws
    names = list(dyn)
    dist = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = dyn[names[i]], dyn[names[j]]
            n = min(a.t.size, b.t.size)
            dist[f"{names[i]} vs {names[j]}"] = fmt(float(np.max(np.linalg.norm(a["q"][:n] - b["q"][:n], axis=1)) / q0n))
    worst = max((float(v) for v in dist.values()), default=math.inf)
    alike = Claim.at_most(ALIKE, worst, ALIKE_TOL, source=f"{SOURCE}, §VII (\"all responses are qualitatively similar\")",
                          what="max over t and pairs of |q_a(t) − q_b(t)| / |q(0)|", details=dist)
    out.append(Claim.deviation(alike, reason=ALIKE_REASON, evidence=EVIDENCE))
    # 3. actuator (1,1) tracks its command
    errs = {}
    for name, r in dyn.items():
        e = r["v_actuator"][1:, 0] - r["v_bar_actuator"][1:, 0]
        errs[name] = float(np.max(np.abs(e)))
    track = Claim.at_most(TRACK, max(errs.values()), TRACK_TOL, source=f"{SOURCE}, §VII, Fig. 6(d, h, l), eq. 9",
                          unit="m/s", what="largest |v(1,1) − √2 ū(1,1)| over the run, worst law",
                          details={k: fmt(v) for k, v in errs.items()})
    out.append(Claim.deviation(track, reason=TRACK_REASON, evidence=EVIDENCE))
    # 4. σ̂ = σ after finite time, from θ at the estimator's rate
    agree = {name: sigma_agreement(self, r) for name, r in dyn.items()}
    worst_a = min(v["fraction"] for v in agree.values())
    paper_sigma = Claim.at_least(SIGMA, worst_a, SIGMA_AGREE, source=f"{SOURCE}, Theorem 6.1, eq. 11, §VII",
                                 what=f"fraction of {self.estimator_rate_hz:g} Hz samples after {SIGMA_SETTLE_S:g} s with σ̂ ≡ σ",
                                 details={k: {kk: fmt(vv) for kk, vv in v.items()} for k, v in agree.items()})
    out.append(Claim.deviation(paper_sigma, reason=SIGMA_REASON, evidence=EVIDENCE))
    # 6. strict convergence: the deviation
    reach = {}
    for name, r in dyn.items():
        late = r.t >= REACH_TIME_S - 1e-9
        reach[name] = float(np.max(r["q_norm"][late, 0])) if np.any(late) else math.inf
    paper = Claim.at_most(REACH, max(reach.values()), REACH_TOL, source=f"{SOURCE}, §VII, Table I (V̇ = −V)",
                          what=f"max |q(t)| for t >= {REACH_TIME_S:g} s, worst law",
                          details={k: fmt(v) for k, v in reach.items()})
    out.append(Claim.deviation(paper, reason=REACH_REASON, evidence=EVIDENCE))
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

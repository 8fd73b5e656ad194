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

# -- claim thresholds (origins in docs/scenarios/murphey-actuator-array.md) ---------------------
#: the issue's "|q| falls by at least 10x": one decade of V^½, θ likewise (π → π/10)
FALL_FACTOR = 10.0
#: "falls and stays": the largest |q| and |θ| over the run's last third (t ≥ 8 s of 12 s), not
#: the value at one instant (the chip's x, y wander: a snapshot's value depends on when it is taken)
LATE_FRACTION = 2.0 / 3.0
#: "qualitatively similar": the poses of two laws never differ by more than a quarter of |q(0)|
ALIKE_TOL = 0.25
#: Fig. 6(d, h, l): the actuator's velocity lies on its command at the plot's resolution, ~1 % of
#: the 5 m/s command range, at every sample (the largest error, not an RMS that averages the lag
#: down); eq. 9's steady error against all the friction, μ_s W / K = 0.011 m/s at K = 1000, is
#: within it, at K = 100 (0.11 m/s) and at the paper's K = 10 (1.1 m/s) it is not
TRACK_TOL = 0.05  # [m/s]
#: Theorem 6.1's "after finite time": judged after the first third of the run (θ: π → ~0.6)
SIGMA_SETTLE_S = 4.0
#: σ̂ agrees with σ on at least 90 % of those samples
SIGMA_AGREE = 0.9
#: the kinematic loop's V(t) = V(0) e^{−t}: |q| = 3.76 e^{−t/2} is 0.1 at 7.3 s; 12 s leaves 4.7 s of lag
REACH_TIME_S = 12.0
REACH_TOL = 0.1

CONVERGE = "θ → 0 under each friction law: |θ| falls by at least 10x and stays"
FALL = "|q| falls by at least 10x and stays, under each friction law"
FALL_REASON = ("the chip comes to within 0.1-0.6 of the origin and wanders there: near the origin the "
               "commands (K√2|ū| ~ μN) meet the friction's dead band, and its x, y cross the singular lines "
               "x ± y = 0, where the clipped commands push it about; θ stays small while |q| drifts, and how "
               "far it drifts depends on the time step and the run's length (the chip does not converge), so "
               "the worst law's |q| over the run's last third is above |q(0)|/10 (the measured ratio is the "
               "claim's value)")
ALIKE = "the responses are alike across the friction laws"
TRACK = "actuator (1,1) tracks its command"
SIGMA = "σ̂ = σ after finite time, from θ sampled at 10 Hz"
SIGMA_REASON = ("Theorem 6.1 presumes σ constant and §VII that σ 'does not change very quickly'; here the true σ "
                "changes about 100 times in 12 s (mean interval ~0.1 s, one 10 Hz sample), at every crossing "
                "of x ± y = 0 where the commands saturate and reverse, so σ̂ (θ at 10 Hz) agrees on far fewer samples "
                "than claimed (the measured fraction is the claim's value)")
REACH = "the chip converges to the origin as V(t) = V(0) e^(-t)"
REACH_REASON = ("Table I's laws are singular on x ± y = 0: near those lines the command saturates at "
                "max_speed and V̇ = −V fails; the chip is driven onto them, V stalls or grows there, and "
                "|q| after 12 s stays an order of magnitude above V(0)e^(-t)'s 3.76 e^(-6) = 0.009 (the measured "
                "|q| is the claim's value)")


WITNESSES = (
    Witness(CONVERGE, {"normal_load": "unit", "unit_normal_force_N": 2.45},
            why="equal normal forces: the friction moments about the centre cancel, no contact is a pivot, θ is uncontrolled"),
    Witness(FALL, {"q0": (0.5, 0.5, 0.0)}, expect="reproduced",
            why="a start on the diagonal x = y with θ = 0: the path meets no singular line, and |q| falls by 40x "
                "and stays"),
    Witness(ALIKE, {"viscous_F_v": 300.0},
            why="a viscous part of 300 N s/m, comparable to K, takes the viscous run's actuators off their commands"),
    Witness(TRACK, {"K": 100.0},
            why="K = 100: eq. 9's lag against the friction, up to μ_s W/K = 0.11 m/s, leaves the command's line"),
    Witness(TRACK, {"K": 10.0},
            why="the paper's K = 10: K|ū| ~ μN, friction dominates eq. 9 and the actuators lag by μN/K ~ 0.3 m/s"),
    Witness(SIGMA, {"q0": (0.5, 0.5, 0.05)}, expect="reproduced",
            why="a start near the diagonal x = y with small θ: the chip stays near it, never near x + y = 0 before "
                "the goal, the commands do not saturate, one contact keeps sticking and σ̂ settles on it"),
    Witness(REACH, {"q0": (0.5, 0.5, 0.0)}, expect="reproduced",
            why="a start on the diagonal x = y with θ = 0: the path never meets a singular line of the law in "
                "use, V̇ = −V holds and |q| = 0.71 e^(−t/2) is far below 0.1 at 12 s"),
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
    th0 = abs(float(self.q0[2]))
    out = []
    # 1. θ → 0 by FALL_FACTOR and stays, each law; |q| likewise (the deviation)
    theta_parts, q_parts = [], []
    for name, r in dyn.items():
        qn, th = late_peak(r.t, r["q_norm"][:, 0]), late_peak(r.t, r["q"][:, 2])
        theta_parts.append(Claim.ratio_at_least(name, th0, th, ratio=FALL_FACTOR, source=SOURCE,
                                                labels=("|θ(0)|", "max |θ| over the last third")))
        q_parts.append(Claim.ratio_at_least(name, q0n, qn, ratio=FALL_FACTOR, source=SOURCE,
                                            labels=("|q(0)|", "max |q| over the last third")))
    out.append(Claim.all_of(CONVERGE, theta_parts, source=f"{SOURCE}, §VII, Fig. 6"))
    out.append(Claim.deviation(Claim.all_of(FALL, q_parts, source=f"{SOURCE}, §VII, Fig. 6"), reason=FALL_REASON,
                               evidence="docs/scenarios/murphey-actuator-array.md"))
    # 2. alike across the laws
    names = list(dyn)
    dist = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = dyn[names[i]], dyn[names[j]]
            n = min(a.t.size, b.t.size)
            dist[f"{names[i]} vs {names[j]}"] = fmt(float(np.max(np.linalg.norm(a["q"][:n] - b["q"][:n], axis=1)) / q0n))
    worst = max((float(v) for v in dist.values()), default=math.inf)
    out.append(Claim.at_most(ALIKE, worst, ALIKE_TOL, source=f"{SOURCE}, §VII (\"all responses are qualitatively similar\")",
                             what="max over t and pairs of |q_a(t) − q_b(t)| / |q(0)|", details=dist))
    # 3. actuator (1,1) tracks its command
    errs = {}
    for name, r in dyn.items():
        e = r["v_actuator"][1:, 0] - r["v_bar_actuator"][1:, 0]
        errs[name] = float(np.max(np.abs(e)))
    out.append(Claim.at_most(TRACK, max(errs.values()), TRACK_TOL, source=f"{SOURCE}, §VII, Fig. 6(d, h, l), eq. 9",
                             unit="m/s", what="largest |v(1,1) − √2 ū(1,1)| over the run, worst law",
                             details={k: fmt(v) for k, v in errs.items()}))
    # 4. σ̂ = σ after finite time, from θ at the estimator's rate
    agree = {name: sigma_agreement(self, r) for name, r in dyn.items()}
    worst_a = min(v["fraction"] for v in agree.values())
    paper_sigma = Claim.at_least(SIGMA, worst_a, SIGMA_AGREE, source=f"{SOURCE}, Theorem 6.1, eq. 11, §VII",
                                 what=f"fraction of {self.estimator_rate_hz:g} Hz samples after {SIGMA_SETTLE_S:g} s with σ̂ ≡ σ",
                                 details={k: {kk: fmt(vv) for kk, vv in v.items()} for k, v in agree.items()})
    out.append(Claim.deviation(paper_sigma, reason=SIGMA_REASON, evidence="docs/scenarios/murphey-actuator-array.md"))
    # 6. strict convergence: the deviation
    reach = {}
    for name, r in dyn.items():
        late = r.t >= REACH_TIME_S - 1e-9
        reach[name] = float(np.max(r["q_norm"][late, 0])) if np.any(late) else math.inf
    paper = Claim.at_most(REACH, max(reach.values()), REACH_TOL, source=f"{SOURCE}, §VII, Table I (V̇ = −V)",
                          what=f"max |q(t)| for t >= {REACH_TIME_S:g} s, worst law",
                          details={k: fmt(v) for k, v in reach.items()})
    out.append(Claim.deviation(paper, reason=REACH_REASON, evidence="docs/scenarios/murphey-actuator-array.md"))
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

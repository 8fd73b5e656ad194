"""Murphey 2006, §VII, Fig. 6: a chip on an alternately orthogonal actuator array, driven to
the origin by the Table I laws on an estimate σ̂ of the contact state (eqs 10–11), the
velocity commands implemented by eq. 9, once each under viscous, Coulomb and stiction friction.

Not registered: none of its four claims holds in this model, under either reading of the
normal forces (below). Weight reading (measured, 20 s runs: |q| after
12 s is 0.48, 0.43 and 0.94 for viscous, Coulomb and stiction; the runs stall in the friction
dead band predicted below; the chip is in a Table I state only 14–51 % of the time, often
with two contacts of one group sticking, an over-constrained state Table I leaves out). It
runs from Python, ``MurpheyActuatorArray().run()``; see docs/murphey-actuator-array.md.

Paper's numbers: m = 1 kg, J = 5 kg m², μ_s = 1.1, μ_d = 1, K = 10 N s/m, start
(x, y, θ) = (0.5 m, 2 m, π rad), goal the origin, V̇ = −V, θ sensed at 10 Hz.

Chosen here (the paper gives none of these): the chip touches the four actuators of Table I
("the four actuators near the equilibrium dominate the motion"), fixed at (±1, ±1) m, whose
normal forces are the chip's weight (g = 9.81 m/s²) shared by the bilinear distribution of
the central cell, N_i = (m g / 4)(1 + x_i x̂)(1 + y_i ŷ), at the centre of mass (x̂, ŷ)
clamped into the cell (``supports="central"``; ``"lattice"`` instead lets the chip ride on
the periodic array, the four supports of the cell under its centre carrying it, see
docs/murphey-actuator-array.md); "viscous friction" is Fig. 2(b), Coulomb + viscous with
μ = μ_d and F_v = 1 N s/m (pure viscous friction never sticks, so no Table I state would
ever occur); the Table I law is evaluated at 100 Hz from the pose, σ̂ is updated at 10 Hz
from θ alone; commands clipped to |ū| ≤ 5 m/s; time step 1 ms (docs/murphey-actuator-array.md).

Claim thresholds, fixed from the kinematic closed loop before any dynamic run
------------------------------------------------------------------------------
In every σ the Table I law gives V̇ = −V for V = x² + y² + θ², so V(t) = V(0) e^{−t} and
|q(t)| = |q(0)| e^{−t/2}, |q(0)| = √(0.5² + 2² + π²) = 3.758 (|q| mixes m and rad as V does,
lengths in units of the 1 m half pitch). The kinematic loop is at |q| = 0.1 after
2 ln(37.58) = 7.3 s and at 0.009 after 12 s.

- reach: |q(t)| ≤ ``reach_tolerance`` = 0.1 for all t ≥ ``reach_time_s`` = 12 s, in each run.
  The 4.7 s margin (65 % of 7.3 s) is for the backstepping lag (m / 2K = 0.05 s per
  command change), the estimator's delay (a wrong σ̂ for up to 3 samples = 0.3 s at each of
  up to ten switches) and the commands' clipping near the singular lines x ± y = 0.
  Expected risk, stated before running: a proportional velocity loop against Coulomb
  friction has a dead band. Near the origin the chip turns only when 2K√2|ū_θ| = 2K√2 kθ
  exceeds the friction of the three slipping contacts, ~ μ_s (3/4) m g; with k = 1/2 that is
  |θ| ≳ 1.1 · 0.75 · 9.81 / (10 √2) = 0.57 rad. If the Coulomb and stiction runs stall near
  there, the claim fails for that reason, and it is reported, not re-thresholded.
- alike: max over t of |q_a(t) − q_b(t)| / |q(0)| over the three pairs of runs
  ≤ ``alike_tolerance`` = 0.25 (the paper: "all responses are qualitatively similar").
- σ̂ = σ after finite time (Theorem 6.1): every interval on which the true σ (one contact
  sticking, three slipping: Table I) stays constant for at least ``sigma_min_interval_s`` =
  0.5 s is identified by σ̂ within ``sigma_delay_s`` = 0.3 s (three samples at 10 Hz) of
  its start, and σ̂ then keeps it to the interval's end.
- σ from θ at 10 Hz: on the 10 Hz samples where the true σ is a Table I state, σ̂ = σ on at
  least ``sigma_agreement`` = 0.9 of them, counted after the first ``sigma_delay_s`` of each
  constant interval.

A second reading of the normal forces (``normal_load="unit"``), written before its first run
------------------------------------------------------------------------------------------------
The paper's friction laws (§IV-A, Fig. 2) are force levels, F_c sign(v) and c, not μ times a
normal force; §IV ignores potential energy "as is appropriate for many planar systems"; and
§VII gives μ_s = 1.1 and μ_d = 1 with no normal force. Read literally, each contact's friction
level is μ_d = 1 N (static 1.1 N): ``normal_load="unit"``, N_i = 1 N at each of the four
contacts, gravity not entering. The weight reading above (2.45 N a contact at the centre) was
run first and failed; this reading is run with the same thresholds. Prediction, from the
dead-band estimate above with 3 μ_s N_i = 3.3 N in place of μ_s (3/4) m g: the turning input
stalls for |θ| ≲ 3.3 / (10 √2) = 0.23 rad. The weight reading's runs stalled at |θ| = 0.15–0.32
where the estimate gave 0.57, so the estimate is pessimistic by about 2–4×: the Coulomb and
stiction runs are expected to stall near |q| ≈ 0.06–0.15, at the edge of the 0.1 tolerance.

Measured (20 s): the prediction was wrong in kind. With 1 N a contact no contact stays stuck:
all four slip 98.5 % (viscous) and 99.6 % (Coulomb, stiction) of the run, the chip is in a
Table I state 0–2 % of the time, and it slides about instead of stalling: max |q| after 12 s
is 3.11, 1.47 and 1.47, pairwise distance / |q(0)| up to 0.78. Table I's kinematics need one
contact to hold the chip sideways against the actuators' pushes, K |v̄ − v|, which reach tens
of newtons with |v̄| up to 5 m/s. Raising the equal normal force does not find a working
level either (Coulomb / stiction, N_i = 1, 2.45, 5, 10, 20 N): one contact sticking 0.4 →
43 % of the time, two or more 0 → 51 %, and max |q| after 12 s between 1.5 and 3.4 in every
case. Equal normal forces are the degenerate case of the weight reading's docs note (the
dissipation then has no unique minimiser); the weight reading's unequal forces came closer
(|q| → 0.4). What friction level and distribution Fig. 6 used is not recoverable from the
paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from .._validation import as_vector, positive
from ..environments.friction import SetValuedFriction, coulomb, coulomb_viscous, stiction
from ..errors import ConfigError
from ..reduction.actuator_array import ActuatorArray, ArrayTrajectory, SupportedChip, true_sigma
from ..reduction.array_control import SIGMAS, group_speed_scale, kinematic_fields, lyapunov_control
from ..reduction.sigma_estimator import SigmaEstimator
from ..sim.result import Column, Result
from .base import Claim, Scenario, SimSettings

SOURCE = "Murphey 2006"
FRICTIONS = ("coulomb_viscous", "coulomb", "stiction")
SUPPORTS = ("central", "lattice")
NORMAL_LOADS = ("weight", "unit")
_TITLES = {"coulomb_viscous": "viscous (Coulomb + viscous)", "coulomb": "Coulomb", "stiction": "stiction"}


@dataclass(frozen=True)
class MurpheyActuatorArray(Scenario):
    """The chip of Murphey 2006, §VII, from (0.5, 2, π) to the origin (module docstring).

    friction: the lateral law of this run, one of ``FRICTIONS``; the other two are its
    companions. Lengths [m], angles [rad], times [s]; ``q0`` (x, y, θ) in W."""

    name = "murphey-actuator-array"
    summary = "chip on an alternately orthogonal actuator array: Table I laws on an estimated σ, eq. 9, viscous / Coulomb / stiction friction"
    source = f"{SOURCE}, §VII, Table I, eqs 9-11, Fig. 6"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=20.0, control_rate_hz=100.0))
    friction: str = "coulomb_viscous"
    mass: float = 1.0
    inertia: float = 5.0
    mu_s: float = 1.1
    mu_d: float = 1.0
    viscous_F_v: float = 1.0  # [N s/m], the viscous part of Fig. 2(b)
    gravity: float = 9.81
    K: float = 10.0
    rate: float = 1.0  # λ of V̇ = −λV [1/s]
    max_speed: float = 5.0  # clip of |ū| [m/s]
    q0: tuple = (0.5, 2.0, math.pi)
    half_pitch: float = 1.0
    supports: str = "central"  # "central": the four actuators of Table I; "lattice": the periodic array
    normal_load: str = "weight"  # "weight": the contacts carry m g; "unit": each of the four presses with unit_normal_force_N
    unit_normal_force_N: float = 1.0  # [N], used only with normal_load="unit"
    lattice_cells: int = 3
    time_step_s: float = 1e-3
    log_period_s: float = 0.01
    estimator_rate_hz: float = 10.0
    estimator_gain: float = 0.5
    estimator_k_e: float = 0.5
    estimator_E_0: float = 1e-4
    sigma0: int = 1
    # claim thresholds (module docstring: derived from the kinematic closed loop)
    reach_tolerance: float = 0.1
    reach_time_s: float = 12.0
    alike_tolerance: float = 0.25
    sigma_min_interval_s: float = 0.5
    sigma_delay_s: float = 0.3
    sigma_agreement: float = 0.9

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.supports not in SUPPORTS:
            raise ConfigError(f"supports: expected one of {list(SUPPORTS)}, got {self.supports!r}")
        if self.normal_load not in NORMAL_LOADS:
            raise ConfigError(f"normal_load: expected one of {list(NORMAL_LOADS)}, got {self.normal_load!r}")
        positive(self.unit_normal_force_N, "unit_normal_force_N")
        if self.normal_load == "unit" and self.supports != "central":
            raise ConfigError(f"normal_load: 'unit' presses every actuator of the array, so it needs "
                              f"supports='central' (the four of Table I), got supports={self.supports!r}")
        if self.friction not in FRICTIONS:
            raise ConfigError(f"friction: expected one of {list(FRICTIONS)}, got {self.friction!r}")
        for name in ("mass", "inertia", "mu_d", "gravity", "K", "rate", "max_speed", "half_pitch", "time_step_s",
                     "log_period_s", "estimator_rate_hz", "reach_tolerance", "reach_time_s", "alike_tolerance",
                     "sigma_min_interval_s", "sigma_delay_s", "sigma_agreement"):
            positive(getattr(self, name), name)
        positive(self.viscous_F_v, "viscous_F_v", allow_zero=True)
        if not self.mu_s >= self.mu_d:
            raise ConfigError(f"mu_s: expected the static coefficient >= mu_d = {self.mu_d}, got {self.mu_s}")
        as_vector(self.q0, 3, "q0")
        if self.sigma0 not in SIGMAS:
            raise ConfigError(f"sigma0: expected one of {list(SIGMAS)}, got {self.sigma0!r}")
        if self.sigma_agreement > 1.0:
            raise ConfigError(f"sigma_agreement: expected a fraction <= 1, got {self.sigma_agreement}")
        for name, period in (("sim.control_rate_hz", 1.0 / self.sim.control_rate_hz),
                             ("estimator_rate_hz", 1.0 / self.estimator_rate_hz), ("log_period_s", self.log_period_s)):
            steps = period / self.time_step_s
            if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
                raise ConfigError(f"{name}: expected a period that is a whole number of time steps "
                                  f"({self.time_step_s} s), got {period} s")
        ratio = self.sim.control_rate_hz / self.estimator_rate_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f"estimator_rate_hz: expected a divisor of sim.control_rate_hz = {self.sim.control_rate_hz}, "
                              f"got {self.estimator_rate_hz}")

    # -- the model -------------------------------------------------------------------------
    def friction_law(self) -> SetValuedFriction:
        if self.friction == "coulomb":
            return coulomb(self.mu_d, name="lateral friction")
        if self.friction == "stiction":
            return stiction(self.mu_d, self.mu_s, name="lateral friction")
        return coulomb_viscous(self.mu_d, self.viscous_F_v, name="lateral friction")

    def array(self) -> ActuatorArray:
        if self.supports == "lattice":
            return ActuatorArray.alternating_lattice(self.lattice_cells, self.half_pitch)
        return ActuatorArray.murphey_2x2(self.half_pitch)

    def chip(self) -> SupportedChip:
        return SupportedChip(self.array(), self.mass, self.inertia, self.friction_law(), gravity=self.gravity,
                             K=self.K, half_pitch=self.half_pitch, clamp_to_supports=self.supports == "central",
                             normal_force=self.unit_normal_force_N if self.normal_load == "unit" else None)

    def companions(self) -> dict[str, Scenario]:
        if self.friction != FRICTIONS[0]:
            return {}
        return {f: replace(self, friction=f) for f in FRICTIONS[1:]}

    # -- the run ---------------------------------------------------------------------------
    def simulate(self, progress: Callable[[float], None] | None = None) -> Result:
        """The time-stepped chip under the σ̂-switched Table I law (module docstring), as a
        Result with the columns of Fig. 6."""
        chip = self.chip()
        S = group_speed_scale(chip.array)
        rows = {s: kinematic_fields(s)[2] for s in SIGMAS}
        T_est = 1.0 / self.estimator_rate_hz
        T_ctl = 1.0 / self.sim.control_rate_hz
        per_est = int(round(T_est / T_ctl))
        est = SigmaEstimator(rows, T_est, gain=self.estimator_gain, k_e=self.estimator_k_e, E_0=self.estimator_E_0,
                             sigma0=self.sigma0)
        log: dict[str, list] = {"t": [], "sigma_hat": [], "u_bar": [], "theta_sample": []}
        memo: dict[str, Any] = {"k": 0, "integral": np.zeros(2), "u": np.zeros(2), "sigma": self.sigma0}

        def command(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
            k = memo["k"]
            if k == 0:
                memo["sigma"] = est.reset(q[2], lyapunov_control(q, self.sigma0, self.rate, self.max_speed))
            elif k % per_est == 0:
                memo["sigma"] = est.update(q[2], memo["u"], integral=memo["integral"])
                memo["integral"] = np.zeros(2)
            if k % per_est == 0:
                log["t"].append(t)
                log["theta_sample"].append(q[2])
                log["sigma_hat"].append(memo["sigma"])
            u = lyapunov_control(q, memo["sigma"], self.rate, self.max_speed)
            memo["u"] = u
            memo["integral"] = memo["integral"] + T_ctl * u
            log["u_bar"].append(u)
            memo["k"] = k + 1
            if progress is not None:
                progress(min(1.0, t / self.sim.duration))
            return S @ u

        tr = chip.simulate(self.q0, (0.0, 0.0, 0.0), self.sim.duration, command, dt=self.time_step_s,
                           control_period=T_ctl, log_every=int(round(self.log_period_s / self.time_step_s)))
        return self._result(tr, chip, log, T_ctl)

    def _result(self, tr: ArrayTrajectory, chip: SupportedChip, log: dict, T_ctl: float) -> Result:
        t = tr.t
        t_est = np.asarray(log["t"])
        hold = np.clip(np.searchsorted(t_est, t + 1e-9, side="right") - 1, 0, None)
        sigma_hat = np.asarray(log["sigma_hat"])[hold]
        u_bar_all = np.asarray(log["u_bar"])
        k_ctl = np.clip(np.floor((t - 1e-9) / T_ctl).astype(int), 0, len(u_bar_all) - 1)
        u_bar = u_bar_all[k_ctl]
        S = group_speed_scale(chip.array)
        N = np.array([chip.normal_forces(q)[:4] for q in tr.q])
        sig = true_sigma(tr.modes[:, :4])
        cols = {
            "q": Column(tr.q, "m, m, rad", ("x", "y", "theta")),
            "qd": Column(tr.qd, "m/s, m/s, rad/s", ("xd", "yd", "omega")),
            "q_norm": Column(np.linalg.norm(tr.q, axis=1)[:, None], "1", ("|q|",)),
            "sigma_true": Column(sig[:, None].astype(float), "1", ("sigma",)),
            "sigma_hat": Column(sigma_hat[:, None].astype(float), "1", ("sigma_hat",)),
            "u_bar": Column(u_bar, "m/s", ("u(1,1)", "u(-1,1)")),
            "v_actuator": Column(tr.v[:, :4], "m/s", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "v_bar_actuator": Column(u_bar @ S[:4].T, "m/s", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "tau_applied": Column(tr.u[:, :4], "N", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "friction_lateral": Column(tr.f[:, :4], "N", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "normal_forces": Column(N, "N", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "modes": Column(tr.modes[:, :4].astype(float), "1", ("(1,1)", "(-1,1)", "(-1,-1)", "(1,-1)")),
            "work": Column(tr.work[:, None], "J", ("actuators",)),
            "dissipation": Column(tr.dissipation[:, None], "J", ("friction",)),
        }
        meta = {"scenario_name": self.name, "scenario": self.as_data(), "friction": self.friction,
                "log_frames": [], "estimator_samples": {"t": t_est.tolist(), "sigma_hat": list(map(int, log["sigma_hat"]))},
                "events": len(tr.events)}
        return Result(t=t, columns=cols, metadata=meta)

    # -- claims ----------------------------------------------------------------------------
    def _runs(self, result: Result, companions: dict[str, Result]) -> dict[str, Result]:
        runs = {self.friction: result}
        runs.update(companions)
        return runs

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        runs = self._runs(result, companions)
        q0n = float(np.linalg.norm(self.q0))
        out = []
        reach = {}
        for name, r in runs.items():
            late = r.t >= self.reach_time_s - 1e-9
            worst = float(np.max(r["q_norm"][late, 0])) if np.any(late) else math.inf
            reach[name] = {"max_q_norm_after": worst, "final_q": r["q"][-1].round(4).tolist()}
        out.append(Claim(
            "all three runs reach the origin", all(v["max_q_norm_after"] <= self.reach_tolerance for v in reach.values()),
            reach, f"|q| <= {self.reach_tolerance} for t >= {self.reach_time_s} s (kinematic loop: |q(0)| e^(-t/2))",
            f"{SOURCE}, §VII, Fig. 6"))
        names = list(runs)
        dist = {}
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                a, b = runs[names[i]], runs[names[j]]
                n = min(a.t.size, b.t.size)
                dist[f"{names[i]} vs {names[j]}"] = float(np.max(np.linalg.norm(a["q"][:n] - b["q"][:n], axis=1)) / q0n)
        out.append(Claim("the responses are alike across friction laws", len(dist) > 0 and max(dist.values()) <= self.alike_tolerance,
                         dist, f"max_t |q_a(t) - q_b(t)| / |q(0)| <= {self.alike_tolerance} for every pair",
                         f"{SOURCE}, §VII (\"all responses are qualitatively similar\")"))
        finite, agree = {}, {}
        for name, r in runs.items():
            finite[name], agree[name] = self._sigma_scores(r)
        out.append(Claim("σ̂ equals the true σ after finite time",
                         all(v["intervals"] > 0 and v["identified"] == v["intervals"] for v in finite.values()), finite,
                         f"every Table I interval >= {self.sigma_min_interval_s} s identified within {self.sigma_delay_s} s and kept",
                         f"{SOURCE}, Theorem 6.1, eq. 11"))
        out.append(Claim("σ is estimated from θ sampled at 10 Hz",
                         all(v["samples"] > 0 and v["fraction"] >= self.sigma_agreement for v in agree.values()), agree,
                         f"σ̂ = σ on >= {self.sigma_agreement:.0%} of the Table I samples ({self.estimator_rate_hz:g} Hz, θ only)",
                         f"{SOURCE}, §VII"))
        return out

    def _sigma_scores(self, r: Result) -> tuple[dict, dict]:
        """On the estimator's samples: the true σ's constant intervals, which are identified
        in time, and the agreement fraction (module docstring)."""
        t_s = np.asarray(r.metadata["estimator_samples"]["t"])
        s_hat = np.asarray(r.metadata["estimator_samples"]["sigma_hat"])
        idx = np.clip(np.searchsorted(r.t, t_s - 1e-9), 0, r.t.size - 1)
        s_true = r["sigma_true"][idx, 0].astype(int)
        T = 1.0 / self.estimator_rate_hz
        delay = int(round(self.sigma_delay_s / T))
        min_len = int(round(self.sigma_min_interval_s / T))
        intervals = identified = 0
        samples = hits = 0
        k = 0
        while k < s_true.size:
            j = k
            while j + 1 < s_true.size and s_true[j + 1] == s_true[k]:
                j += 1
            if s_true[k] in SIGMAS:
                judged = slice(k + delay, j + 1)
                samples += max(0, j + 1 - (k + delay))
                hits += int(np.sum(s_hat[judged] == s_true[k]))
                if j + 1 - k >= min_len:
                    intervals += 1
                    identified += int(np.all(s_hat[judged] == s_true[k]))
            k = j + 1
        in_table = float(np.mean(np.isin(s_true, SIGMAS))) if s_true.size else 0.0
        return ({"intervals": intervals, "identified": identified, "time_fraction_in_table_I": in_table},
                {"samples": samples, "fraction": hits / samples if samples else 0.0})

    # -- figures ---------------------------------------------------------------------------
    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        """Fig. 6: per friction law, the xy path, θ(t), σ(t) (true and estimated) and the
        actuator at (1, 1) tracking its command."""
        import matplotlib.pyplot as plt

        runs = self._runs(result, companions)
        fig, axes = plt.subplots(len(runs), 4, figsize=(15, 3.2 * len(runs)), squeeze=False)
        for row, (name, r) in zip(axes, runs.items()):
            q = r["q"]
            row[0].plot(q[:, 0], q[:, 1])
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
        fig.tight_layout()
        return {"fig6": fig}


__all__ = ["MurpheyActuatorArray", "FRICTIONS", "SUPPORTS", "NORMAL_LOADS"]

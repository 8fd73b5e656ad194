"""Murphey 2006, §VII, Fig. 6: a chip on an alternately orthogonal actuator array, driven to
the origin by the Table I laws on an estimate σ̂ of the contact state (eqs 10–11, θ at
10 Hz), the velocity commands implemented by eq. 9, u_i = −K(v_i − v̄_i) [N], under viscous
(Coulomb + viscous), Coulomb and stiction friction; and the same loop on the reduced model of
Theorem 5.2 (``reduction.reduced_chip``: the chip's velocity is the kinematic reduction of the
actuator velocities in the σ of least dissipation).

Set-up, the paper's (Fig. 6 caption): m = 1 kg, J = 5 kg m², μ_s = 1.1, μ_d = 1, K = 10 N s/m
in eq. 9 with d_i = 0 (d is the friction the controller cannot command, §IV, §VII); start
(0.5, 2, π), V̇ = −V (λ = 1); the laws of Fig. 2(a)-(c), stiction with the viscous part of 2(c).
Not in the paper: the normal load, read as the chip's weight m g = 9.81 N (no reading of it
changes a convergence status), shared bilinearly by the four contacts of Table I (N ≈ 2.45 N each at the
centre, the weights clamped to the central cell); commands clipped to 5 m/s; the law at
100 Hz; a 2 ms implicit step (m/K = 0.1 s is 50 steps). At these gains every convergence claim
deviates from two causes: eq. 9's friction dead band parks θ, and the singular lines x ± y = 0
of Table I, with the clip, keep the chip chattering. The reading, the thresholds' origins and
the measured numbers: docs/scenarios/murphey-actuator-array.md.
"""


from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, ClassVar

import numpy as np

from ..._validation import as_vector, positive
from ...claims import Claim
from ...environments.friction import SetValuedFriction, coulomb, coulomb_viscous, stiction
from ...errors import ConfigError
from ...reduction.actuator_array import ActuatorArray, ArrayTrajectory, SupportedChip, true_sigma
from ...reduction.array_control import SIGMAS, group_speed_scale, kinematic_fields, lyapunov_control
from ...reduction.reduced_chip import ReducedChip
from ...reduction.sigma_estimator import SigmaEstimator
from ...sim.result import Column, Result
from ..base import MAX_CONTROL_STEPS, Scenario, SimSettings, register
from . import claims as claims_mod
from . import figures as figures_mod
from .claims import SOURCE

FRICTIONS = ("coulomb_viscous", "coulomb", "stiction")
SUPPORTS = ("central", "lattice")
NORMAL_LOADS = ("weight", "unit")
MODELS = ("dynamic", "reduced")


#: the largest lattice the scenario builds (cells per side; the actuators grow as its square)
MAX_LATTICE_CELLS = 100


@register
@dataclass(frozen=True)
class MurpheyActuatorArray(Scenario):
    """The chip of Murphey 2006, §VII, from (0.5, 2, π) to the origin (module docstring).

    friction: the lateral law of this run, one of ``FRICTIONS``; the other two are its
    companions. Lengths [m], angles [rad], times [s]; ``q0`` (x, y, θ) in W."""

    name = "murphey-actuator-array"
    witness_base: ClassVar[dict] = {"overlay_reduced": False}
    witnesses: ClassVar[tuple] = claims_mod.WITNESSES
    summary = "chip on an alternately orthogonal actuator array: Table I laws on an estimated σ, eq. 9, viscous / Coulomb / stiction friction"
    source = f"{SOURCE}, §VII, Table I, eqs 9-11, Fig. 6"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=12.0, control_rate_hz=100.0))
    friction: str = "coulomb_viscous"
    model: str = "dynamic"  # "dynamic": the chip of eq. 3 under eq. 9; "reduced": the kinematic reduction (Theorem 5.2)
    mass: float = 1.0  # [kg] m = 1 (Fig. 6 caption)
    inertia: float = 5.0  # [kg m²] J = 5 (Fig. 6 caption)
    load_N: float = 9.81  # [N] total normal load: the weight m g of the m = 1 kg chip (the paper gives none)
    mu_s: float = 1.1
    mu_d: float = 1.0
    viscous_F_v: float = 1.0  # [N s/m], the viscous part of Fig. 2(b) and 2(c) (the paper gives none; designed)
    gravity: float = 9.81
    # the controller's gains: eq. 9's actuator loop and the Table I laws
    K: float = 10.0  # [N s/m] eq. 9's K = 10 (Fig. 6 caption)
    rate: float = 1.0  # λ of V̇ = −λV [1/s] (§VII: V̇ = −V, Fig. 6)
    max_speed: float = 5.0  # clip of |ū| [m/s] (designed here: the Fig. 6(d, h, l) command range)
    q0: tuple = (0.5, 2.0, math.pi)
    half_pitch: float = 1.0
    supports: str = "central"  # "central": the four actuators of Table I; "lattice": the periodic array
    normal_load: str = "weight"  # "weight": the contacts carry m g; "unit": each of the four presses with unit_normal_force_N
    unit_normal_force_N: float = 1.0  # [N], used only with normal_load="unit"
    lattice_cells: int = 3
    time_step_s: float = 0.002  # [s] implicit step of the dynamic chip: m/K = 0.1 s is 50 steps
    reduced_step_s: float = 0.001  # explicit midpoint step of the reduced model
    log_period_s: float = 0.01
    # the σ estimator of eqs 10-11: θ sampled at 10 Hz (§VII); gain ℓ, k_e and E_0 the paper
    # leaves open, designed here (reduction.sigma_estimator: ℓ = 0.5 halves an output error per
    # sample, k_e = 0.5 half the stability margin, E_0 = 1e-4 rad² a 0.01 rad noise floor on θ)
    estimator_rate_hz: float = 10.0  # [Hz]
    estimator_gain: float = 0.5  # ℓ [1]
    estimator_k_e: float = 0.5  # [1]
    estimator_E_0: float = 1e-4  # [rad²]
    sigma0: int = 1
    overlay_reduced: bool = True  # run the reduced model beside each law (companions, figures)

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
        if self.model not in MODELS:
            raise ConfigError(f"model: expected one of {list(MODELS)}, got {self.model!r}")
        if self.friction not in FRICTIONS:
            raise ConfigError(f"friction: expected one of {list(FRICTIONS)}, got {self.friction!r}")
        for name in ("mass", "inertia", "load_N", "mu_d", "gravity", "K", "rate", "max_speed", "half_pitch", "time_step_s", "reduced_step_s",
                     "log_period_s", "estimator_rate_hz"):
            positive(getattr(self, name), name)
        positive(self.viscous_F_v, "viscous_F_v", allow_zero=True)
        # the estimator's and the lattice's own checks name their parameters (estimator.gain,
        # array.cells), not these fields: checked here under the fields' names
        if not positive(self.estimator_gain, "estimator_gain") <= 1.0:
            raise ConfigError(f"estimator_gain: expected 0 < gain <= 1, got {self.estimator_gain!r}")
        if not positive(self.estimator_k_e, "estimator_k_e") < 1.0:
            raise ConfigError(f"estimator_k_e: expected 0 < k_e < 1, got {self.estimator_k_e!r}")
        positive(self.estimator_E_0, "estimator_E_0", allow_zero=True)
        for step_name in ("time_step_s", "reduced_step_s"):  # 1e-300 s passed every check below, then hung
            steps = self.sim.duration / getattr(self, step_name)
            if not steps <= MAX_CONTROL_STEPS:
                raise ConfigError(f"{step_name}: expected at most {MAX_CONTROL_STEPS:.0e} steps over sim.duration = "
                                  f"{self.sim.duration:g} s, got {getattr(self, step_name)!r} s ({steps:.3g} steps)")
        cells = self.lattice_cells
        if isinstance(cells, bool) or not isinstance(cells, int) or not 1 <= cells <= MAX_LATTICE_CELLS:
            raise ConfigError(f"lattice_cells: expected a whole number from 1 to {MAX_LATTICE_CELLS} (the array grows as "
                              f"its square), got {cells!r}")
        if not self.mu_s >= self.mu_d:
            raise ConfigError(f"mu_s: expected the static coefficient >= mu_d = {self.mu_d}, got {self.mu_s}")
        as_vector(self.q0, 3, "q0")
        if self.sigma0 not in SIGMAS:
            raise ConfigError(f"sigma0: expected one of {list(SIGMAS)}, got {self.sigma0!r}")
        for name, period in (("sim.control_rate_hz", 1.0 / self.sim.control_rate_hz),
                             ("estimator_rate_hz", 1.0 / self.estimator_rate_hz)):
            steps = period / self.time_step_s
            if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
                raise ConfigError(f"{name}: expected a period that is a whole number of time steps "
                                  f"({self.time_step_s} s), got {period} s")
        for name, period in (("log_period_s", self.log_period_s),
                             ("sim.control_rate_hz", 1.0 / self.sim.control_rate_hz)):
            for step_name in ("time_step_s", "reduced_step_s"):
                steps = period / getattr(self, step_name)
                if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
                    raise ConfigError(f"{name}: expected a period that is a whole number of {step_name} "
                                      f"({getattr(self, step_name)} s), got {period} s")
        ratio = self.sim.control_rate_hz / self.estimator_rate_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f"estimator_rate_hz: expected a divisor of sim.control_rate_hz = {self.sim.control_rate_hz}, "
                              f"got {self.estimator_rate_hz}")

    # -- the model -------------------------------------------------------------------------
    def friction_law(self) -> SetValuedFriction:
        if self.friction == "coulomb":
            return coulomb(self.mu_d, name="lateral friction")
        if self.friction == "stiction":
            # Fig. 2(c) is "Coulomb/viscous stiction": F_v v ± c sliding, the stick set widened by δc
            return stiction(self.mu_d, self.mu_s, self.viscous_F_v, name="lateral friction")
        return coulomb_viscous(self.mu_d, self.viscous_F_v, name="lateral friction")

    def array(self) -> ActuatorArray:
        if self.supports == "lattice":
            return ActuatorArray.alternating_lattice(self.lattice_cells, self.half_pitch)
        return ActuatorArray.murphey_2x2(self.half_pitch)

    def chip(self) -> SupportedChip:
        return SupportedChip(self.array(), self.mass, self.inertia, self.friction_law(), gravity=self.gravity,
                             K=self.K, half_pitch=self.half_pitch, clamp_to_supports=self.supports == "central",
                             normal_force=self.unit_normal_force_N if self.normal_load == "unit" else None,
                             load=self.load_N)

    def reduced_chip(self) -> ReducedChip:
        law = self.friction_law()
        return ReducedChip(ActuatorArray.murphey_2x2(self.half_pitch), self.chip().normal_forces, law.mu,
                           mu_s=law.mu_s, F_v=law.F_v)

    def companions(self) -> dict[str, Scenario]:
        if self.friction != FRICTIONS[0] or self.model != MODELS[0]:
            return {}
        out: dict[str, Scenario] = {f: replace(self, friction=f) for f in FRICTIONS[1:]}
        if self.overlay_reduced:
            out.update({f"reduced {f}": replace(self, friction=f, model="reduced") for f in FRICTIONS})
        return out

    # -- the run ---------------------------------------------------------------------------
    def simulate(self, progress: Callable[[float], None] | None = None, *, compiled_loop: bool = True) -> Result:
        """The time-stepped chip under the σ̂-switched Table I law (module docstring), as a
        Result with the columns of Fig. 6 (``compiled_loop`` has no use here: the chip is its
        own model). Values for which the chip's step has no finite
        solution (K = 1e300: the implicit step's matrix overflows) are a ConfigError naming
        the fields changed from their defaults."""
        try:
            with np.errstate(all="ignore"):
                return self._simulate(progress)
        except ConfigError:
            raise
        except (np.linalg.LinAlgError, ValueError, OverflowError, ZeroDivisionError) as exc:
            defaults = type(self)()
            changed = [f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self)
                       if f.init and f.name != "sim" and getattr(self, f.name) != getattr(defaults, f.name)]
            raise ConfigError(f"{', '.join(changed) or 'the defaults'}: the chip's time step has no finite solution "
                              f"with these values ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None

    def _simulate(self, progress: Callable[[float], None] | None) -> Result:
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

        def command(t: float, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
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

        log_every = int(round(self.log_period_s / self.time_step_s))
        if self.model == "reduced":
            red = self.reduced_chip()
            rt = red.simulate(self.q0, self.sim.duration, lambda t, q: np.linalg.lstsq(S, command(t, q, None), rcond=None)[0],
                              dt=self.reduced_step_s, control_period=T_ctl,
                              log_every=int(round(self.log_period_s / self.reduced_step_s)))
            modes = np.where(np.abs(rt.w) > 0.0, np.sign(rt.w), 0).astype(int)
            N = np.array([chip.normal_forces(q) for q in rt.q])
            modes = np.where(N > 0.0, modes, 2)
            zeros = np.zeros_like(rt.v)
            tr = ArrayTrajectory(t=rt.t, q=rt.q, qd=rt.qd, u=zeros, v=rt.v, w=rt.w, f=zeros, modes=modes,
                                 work=np.zeros(rt.t.size), dissipation=np.zeros(rt.t.size))
        else:
            tr = chip.simulate(self.q0, (0.0, 0.0, 0.0), self.sim.duration, command, dt=self.time_step_s,
                               control_period=T_ctl, log_every=log_every)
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

    # -- claims and figures (claims.py, figures.py) ------------------------------------------
    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.claims(self, result, companions)

    def _sigma_agreement(self, r: Result) -> dict:
        return claims_mod.sigma_agreement(self, r)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        return figures_mod.figures(self, result, companions)


__all__ = ["MurpheyActuatorArray", "FRICTIONS", "SUPPORTS", "NORMAL_LOADS", "MODELS"]

"""Scenarios of Ohkami, Matsunaga & Lakhani 1996, "Force control of kinematically
constrained manipulators in the presence of contact-point disturbances": §3, disturbance
rejection in the frequency domain (Table 1, Figs 1 and 4–6), on the testbed of Table 3;
§4, the kinematically constrained link and its disturbance feedback (eqs 8–10, Fig. 8);
§5, the experiment (Fig. 10); §6.4, the 2-link arm on a moving wall (Figs 12–13).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import control as ct
import numpy as np

from .._validation import positive
from ..analysis.disturbance import (
    KGF,
    ContactTestbed,
    disturbance_transfer_function,
    low_frequency_slope_db_per_decade,
    ramp_steady_state_force_error,
)
from ..analysis.constrained import design_plane_constraint_lqr, planar_two_link_ik
from ..analysis.linear_models import explicit_force_open_loop, testbed_force_open_loop
from ..control import ConstrainedLQR, ExplicitForceControl
from ..control.constrained_link import DisturbanceFeedbackForceControl
from ..environments import LinearSpring, PlaneConstraint, PlaneContact
from ..errors import ConfigError
from ..profiles import Hold, Ramp, RoundedTriangle, Sine
from ..robots import LinearAxis, ohkami_2link, ohkami_testbed
from ..sim import AccelerometerSpec, ActuatorSpec, ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup
from ..sim.result import Result
from .base import Claim, Scenario, SimSettings, register

SOURCE = "Ohkami, Matsunaga & Lakhani 1996"


@register
@dataclass(frozen=True)
class OhkamiBode(Scenario):
    """Disturbance rejection of P, PI and PD force control (Table 1) on the 1-link testbed
    (Table 3: ω_n = 340.8 rad/s, ζ = 0.1604, k_e = 1818 kgf/m; J = k_e/ω_n², b = 2ζω_nJ).

    The claims are checked on the transfer functions from surface motion toward the robot
    to contact force: DC gain 0, high-frequency asymptote k_e, low-frequency slope +20
    dB/decade (P, PD) and +40 (PI), a resonant peak that falls as K_d rises, and the ramp:
    zero steady force error under PI (type II), b·rate/(1 + K_f) under P (type I) — the
    latter also in the time domain, where the simulated run (P control, the main run) and
    its PI companion follow a surface ramping toward the link. Fig. 1: below the contact
    resonance the tip follows the surface, |T| ≈ 1 with no phase, over about 0.1–10 rad/s.
    Figures: the Bode magnitudes of Figs 4–6 and the tip-to-surface transfer of Fig. 1.
    """

    name = "ohkami-bode"
    summary = "disturbance transfer functions of P, PI, PD force control: DC 0, asymptote k_e, slopes, peaks, ramp (Table 1)"
    source = f"{SOURCE}, §3, Table 1, Figs 1 and 4-6"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0, control_rate_hz=10_000.0))
    omega_n: float = 340.8
    zeta: float = 0.1604
    k_e_kgf_per_m: float = 1818.0
    actuator_pole: float = 1320.0
    K_f_values: tuple = (0.5, 1.0, 2.0, 5.0)  # Fig. 4
    K_i_values: tuple = (1.0, 5.0, 20.0)  # Fig. 5, with K_f = 2.0
    K_d_values: tuple = (0.0, 2e-4, 5e-4, 1e-3)  # Fig. 6, with K_f = 2.0
    K_f: float = 2.0  # the proportional gain of the PI and PD plots and of the ramp runs
    K_i: float = 20.0  # the ramp run's integral gain
    ramp_rate: float = 0.01  # [m/s] the surface comes at the link
    preload_N: float = 20.0
    control: str = "P"  # the time-domain run: "P" (main) or "PI" (companion)
    rigid_band: tuple = (0.1, 10.0)  # [rad/s] Fig. 1's band where the tip follows the surface

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("omega_n", "zeta", "k_e_kgf_per_m", "actuator_pole", "K_f", "K_i", "ramp_rate", "preload_N"):
            positive(getattr(self, name), name)
        if self.control not in ("P", "PI"):
            raise ConfigError(f"control: expected 'P' or 'PI', got {self.control!r}")
        if len(self.K_d_values) < 2 or any(b <= a for a, b in zip(self.K_d_values, self.K_d_values[1:])):
            raise ConfigError(f"K_d_values: expected at least two increasing gains, got {list(self.K_d_values)}")

    @property
    def testbed(self) -> ContactTestbed:
        return ContactTestbed(self.omega_n, self.zeta, self.k_e_kgf_per_m * KGF, self.actuator_pole)

    def _tf(self, kind: str, **gains):
        tb = self.testbed
        return disturbance_transfer_function(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **gains)

    def companions(self) -> dict[str, Scenario]:
        return {"PI": replace(self, control="PI")} if self.control == "P" else {}

    def build(self) -> SimulationSetup:
        tb = self.testbed
        # the surface (rest position F_d/k_e behind the link) comes at it at ramp_rate: s(t) = −rate t
        wall = PlaneContact("surface", "tip", [1, 0, 0], [-self.preload_N / tb.k_e, 0, 0], LinearSpring(tb.k_e),
                            motion=Ramp(-self.ramp_rate, start=0.5))
        gains = dict(K_f=self.K_f, K_i=self.K_i if self.control == "PI" else 0.0)
        ctrl = ExplicitForceControl(LinearAxis(tb.J, tb.b), "tip", normal=[1, 0, 0], **gains)
        plan = ReferencePlan(wrench_origin=(self.preload_N, 0, 0, 0, 0, 0))
        return SimulationSetup(
            plant=Plant(LinearAxis(tb.J, tb.b), [wall]), controller=ctrl, reference=ReferenceGenerator(plan), q0=[0.0],
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")], seed=self.seed,
            log_frames=("tip",),
            metadata={"primary": {"contact": "surface", "normal": [1.0, 0.0, 0.0], "frame": "tip", "t_step": 0.0}},
        )

    def _all(self):
        """(label, kind, gains, transfer function) of every plotted case."""
        out = [(f"P, K_f = {k:g}", "P", {"K_f": k}) for k in self.K_f_values]
        out += [(f"PI, K_i = {k:g}", "PI", {"K_f": self.K_f, "K_i": k}) for k in self.K_i_values]
        out += [(f"PD, K_d = {k:g}", "PD", {"K_f": self.K_f, "K_d": k}) for k in self.K_d_values]
        return [(label, kind, g, self._tf(kind, **g)) for label, kind, g in out]

    def linear_models(self) -> dict[str, ct.LTI]:
        """The force loops of every plotted case (Figs 4–6), broken at the force error:
        ``L = k_e C / (J s² + b s + k_e)`` (:func:`~forcecontrol.analysis.linear_models.explicit_force_open_loop`),
        with the ideal actuator of Table 1 as in the claims and the simulated run; 1 + L = 0
        is the characteristic equation of each F/D."""
        tb = self.testbed
        return {f"force loop at the force error, {label}": explicit_force_open_loop(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **g)
                for label, kind, g, _ in self._all()}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        tb = self.testbed
        cases = self._all()
        dc = max(abs(complex(tf(1j * 1e-6))) for *_, tf in cases)
        hf = max(abs(abs(complex(tf(1j * 1e8))) / tb.k_e - 1.0) for *_, tf in cases)
        slopes = {label: round(low_frequency_slope_db_per_decade(tf), 3) for label, kind, _, tf in cases}
        expected_slope = {label: (40.0 if kind == "PI" else 20.0) for label, kind, _, _ in cases}
        slope_ok = all(abs(slopes[k] - expected_slope[k]) <= 0.5 for k in slopes)
        w = np.logspace(0, 5, 4000)
        peaks = [float(np.max(np.abs(self._tf("PD", K_f=self.K_f, K_d=k)(1j * w)))) for k in self.K_d_values]
        ramp_p = ramp_steady_state_force_error(self._tf("P", K_f=self.K_f), self.ramp_rate)
        ramp_pi = ramp_steady_state_force_error(self._tf("PI", K_f=self.K_f, K_i=self.K_i), self.ramp_rate)
        claims = [
            Claim("DC gain is zero", dc <= 1e-6 * tb.k_e, {"max_gain_at_1e-6_rad_per_s_N_per_m": dc},
                  "≤ 1e-6 k_e at 1e-6 rad/s for every controller and gain", f"{SOURCE}, §3"),
            Claim("high-frequency asymptote is k_e", hf <= 1e-3, {"max_relative_deviation_at_1e8_rad_per_s": hf},
                  "|F/D| → k_e within 0.1 % at 1e8 rad/s", f"{SOURCE}, §3"),
            Claim("low-frequency slope: +20 dB/decade for P and PD, +40 for PI", slope_ok, slopes,
                  "within 0.5 dB/decade", f"{SOURCE}, §3 and Figs 4-6"),
            Claim("the resonant peak falls as K_d rises", all(b < a for a, b in zip(peaks, peaks[1:])),
                  {"K_d": list(self.K_d_values), "peak_N_per_m": [round(p, 1) for p in peaks]},
                  "strictly decreasing peak magnitude", f"{SOURCE}, Fig. 6"),
            Claim("ramp: PI (type II) rejects it, P (type I) does not", ramp_pi == 0.0 and ramp_p > 0.0,
                  {"steady_force_error_P_N": ramp_p, "steady_force_error_PI_N": ramp_pi},
                  "final value theorem on F/D: PI 0, P b·rate/(1 + K_f)", f"{SOURCE}, §3"),
        ]
        # the same in the time domain, from the simulated runs: the force late in the ramp
        # against each controller's undisturbed rest force (P: K_f/(1 + K_f) F_d, its own
        # static error, which the disturbance analysis leaves out; PI: F_d)
        sel = result.t >= result.t[-1] - 0.2

        def deviation(r: Result, rest: float) -> float:
            return float(np.mean(r["h_true_surface"][sel, 0]) - rest)

        dev_p = deviation(result, self.K_f / (1.0 + self.K_f) * self.preload_N)
        claims.append(Claim("ramp in the time domain under P: the steady error is b·rate/(1 + K_f)",
                            abs(dev_p - ramp_p) <= 0.02 * ramp_p,
                            {"simulated_N": dev_p, "predicted_N": ramp_p}, "within 2 %", f"{SOURCE}, §3"))
        pi = companions.get("PI")
        if pi is not None:
            dev_pi = deviation(pi, self.preload_N)
            claims.append(Claim("ramp in the time domain under PI: no steady error", abs(dev_pi) <= 0.02 * ramp_p,
                                {"simulated_N": dev_pi, "P_error_N": ramp_p}, "within 2 % of the P error", f"{SOURCE}, §3"))
        lo, hi = self.rigid_band
        wb = np.logspace(np.log10(lo), np.log10(hi), 50)
        T = 1.0 - self._tf("P", K_f=self.K_f)(1j * wb) / tb.k_e  # the tip's motion over the surface's
        dev_mag = float(np.max(np.abs(np.abs(T) - 1.0)))
        dev_phase = float(np.degrees(np.max(np.abs(np.angle(T)))))
        claims.append(Claim("below the contact resonance the tip follows the surface", dev_mag <= 0.01 and dev_phase <= 1.0,
                            {"max_magnitude_deviation": dev_mag, "max_phase_deg": dev_phase, "band_rad_per_s": [lo, hi]},
                            "|T| within 1 % of 1 and its phase within 1° over the band", f"{SOURCE}, Fig. 1"))
        return claims

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        w = np.logspace(0, 5, 2000)
        figs = {}
        for kind, title in (("P", "Fig. 4: P control"), ("PI", "Fig. 5: PI control, K_f = 2"), ("PD", "Fig. 6: PD control, K_f = 2")):
            fig, ax = plt.subplots(figsize=(7, 4))
            for label, k, _, tf in self._all():
                if k == kind:
                    ax.semilogx(w, 20 * np.log10(np.abs(tf(1j * w))), label=label)
            ax.set_xlabel("frequency [rad/s]")
            ax.set_ylabel("|F / D| [dB re 1 N/m]")
            ax.set_title(f"{title}: surface motion to contact force")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            figs[f"bode_{kind}"] = fig
        fig, ax = plt.subplots(figsize=(7, 4))
        wt = np.logspace(-2, 4, 2000)
        T = 1.0 - self._tf("P", K_f=self.K_f)(1j * wt) / self.testbed.k_e
        ax.semilogx(wt, 20 * np.log10(np.abs(T)))
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel("|tip / surface| [dB]")
        ax.set_title(f"Fig. 1: the tip follows the surface (P, K_f = {self.K_f:g})")
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        figs["tip_transfer"] = fig
        return figs


@register
@dataclass(frozen=True)
class OhkamiTwoLinkLQR(Scenario):
    """§6.4 (Figs 12–13): a 2-link planar arm (1 m links, 1 kg point masses at the distal
    ends) keeps its tip on the wall Φ = x − s(t) = 0 while regulating the normal force λ and
    the tip's height y, by LQR on the linearised constrained dynamics augmented with
    z = ∫δλ and the wall's exosystem (eqs 27–51). Linearised at (x, y, λ) = (0, 1.3, 6);
    start at (0, 1.25, 5.5). Main run without wall motion; companion with
    Φ = x − 0.05 sin(πt) (0.05 m, 0.5 Hz). The weights Q (on y, δλ, z) and R are fields.
    """

    name = "ohkami-2link-lqr"
    summary = "2-link arm on a moving wall: LQR with force integral and exosystem regulates y and λ (Figs 12-13)"
    source = f"{SOURCE}, §6.4, Figs 12-13"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=7.0))
    y0: float = 1.3  # [m] the linearisation point's height
    lam0: float = 6.0  # [N] its multiplier
    y_start: float = 1.25
    lam_start: float = 5.5
    wall_amplitude_m: float = 0.05
    wall_freq_hz: float = 0.5
    disturbance: bool = False
    Q_y: float = 1e4
    Q_lambda: float = 1.0
    Q_z: float = 100.0
    R: float = 1e-3
    settle_time_s: float = 3.0
    force_time_s: float = 0.1

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("y0", "lam0", "y_start", "wall_amplitude_m", "wall_freq_hz", "Q_y", "Q_lambda", "Q_z", "R",
                     "settle_time_s", "force_time_s"):
            positive(getattr(self, name), name)
        if self.sim.duration < self.settle_time_s + 2.0 / self.wall_freq_hz:
            raise ConfigError(f"sim.duration: expected at least settle_time_s + two wall periods, got {self.sim.duration}")

    def companions(self) -> dict[str, Scenario]:
        return {} if self.disturbance else {"with the wall moving": replace(self, disturbance=True)}

    def _motion(self):
        return Sine(self.wall_amplitude_m, self.wall_freq_hz) if self.disturbance else Hold()

    @cached_property
    def _design(self):
        q0 = planar_two_link_ik(1.0, 1.0, 0.0, self.y0)
        omega = 2 * np.pi * self.wall_freq_hz
        design = design_plane_constraint_lqr(ohkami_2link(), "tip", q0, self.lam0, omega,
                                             weights=(self.Q_y, self.Q_lambda, self.Q_z), R=self.R,
                                             dt=1.0 / self.sim.control_rate_hz)
        return q0, design

    def build(self) -> SimulationSetup:
        arm = ohkami_2link()
        motion = self._motion()
        q0, design = self._design
        s, sd, _ = motion(0.0)
        q_start = planar_two_link_ik(1.0, 1.0, s, self.y_start)
        qd_start = np.linalg.solve(arm.frame_state(q_start, np.zeros(2), "tip").J[:2], [sd, 0.0])
        # the start's force: the actuators hold the rest torque of λ_start at the start pose
        st = arm.state(q_start, qd_start, ["tip"])
        tau_start = st.h - st.frame("tip").J[:1].T @ np.array([self.lam_start])
        ctrl = ConstrainedLQR(ohkami_2link(), "tip", q0=q0, tau0=design["tau0"], lam0=self.lam0, K=design["K"], motion=motion)
        wall = PlaneConstraint("wall", "tip", [1.0, 0.0, 0.0], motion=motion)
        return SimulationSetup(
            plant=Plant(arm, constraints=[wall]), controller=ctrl, reference=ReferenceGenerator(
                ReferencePlan(position_origin=(0.0, self.y0, 0.0), wrench_origin=(-self.lam0, 0, 0, 0, 0, 0))),
            q0=q_start, qd0=qd_start, tau0=tau_start, duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")],
            seed=self.seed, log_frames=("tip",),
            metadata={"primary": {"contact": "wall", "normal": [-1.0, 0.0, 0.0], "frame": "tip", "t_step": 0.0}},
        )

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        q0, _ = self._design
        lam = -result["h_true_wall"][:, 0]
        y = result["p_tip"][:, 1]
        late = result.t >= self.settle_time_s
        e_q = float(np.max(np.abs(result["q"][late] - q0)))
        e_l = float(np.max(np.abs(lam[late] - self.lam0)))
        e_y = float(np.max(np.abs(y[late] - self.y0)))
        k = int(round(self.force_time_s * self.sim.control_rate_hz))
        e_l_early = float(np.max(np.abs(lam[k:] - self.lam0)))
        claims = [
            Claim("without wall motion all errors converge within 3 s and y reaches 1.3 m",
                  e_q <= 1e-3 and e_l <= 0.01 * self.lam0 and e_y <= 1e-3,
                  {"max_joint_error_rad": e_q, "max_force_error_N": e_l, "max_y_error_m": e_y,
                   "pole_real_parts": np.sort(self._design[1]["poles"].real)[:4].round(2).tolist()},
                  "after 3 s: joints within 1 mrad, λ within 1 %, y within 1 mm", f"{SOURCE}, Fig. 13"),
            Claim("the force is regulated within 0.1 s", e_l_early <= 0.01 * self.lam0,
                  {"max_force_error_after_0.1_s_N": e_l_early, "start_error_N": float(abs(lam[0] - self.lam0))},
                  "λ within 1 % of λ0 from 0.1 s on", f"{SOURCE}, Fig. 13"),
        ]
        moving = companions.get("with the wall moving")
        if moving is not None:
            lam_m = -moving["h_true_wall"][:, 0]
            y_m = moving["p_tip"][:, 1]
            period = 1.0 / self.wall_freq_hz
            a = (moving.t >= self.settle_time_s) & (moving.t < self.settle_time_s + period)
            b = (moving.t >= self.settle_time_s + period) & (moving.t < self.settle_time_s + 2 * period)
            m = min(a.sum(), b.sum())
            periodic = float(np.max(np.abs(moving["q"][a][:m] - moving["q"][b][:m])))
            swing = float(np.ptp(moving["q"][a][:, 0]))
            late_m = moving.t >= self.settle_time_s
            claims += [
                Claim("with the wall moving the errors settle within 3 s into a steady fluctuation",
                      periodic <= 0.01 * swing,
                      {"period_to_period_joint_change_rad": periodic, "joint_1_swing_rad": swing},
                      "one wall period after 3 s repeats the previous within 1 % of the joint swing", f"{SOURCE}, Fig. 13"),
                Claim("y stays within 5 cm and the force error is small",
                      float(np.max(np.abs(y_m[late_m] - self.y0))) <= 0.05
                      and float(np.max(np.abs(lam_m[late_m] - self.lam0))) <= 0.05 * self.lam0,
                      {"max_y_error_m": float(np.max(np.abs(y_m[late_m] - self.y0))),
                       "max_force_error_N": float(np.max(np.abs(lam_m[late_m] - self.lam0)))},
                      "after 3 s: |y − 1.3| ≤ 5 cm and λ within 5 % of λ0 (\"no appreciable force error\")",
                      f"{SOURCE}, Fig. 13"),
            ]
        return claims


@register
@dataclass(frozen=True)
class OhkamiNonlinearFeedback(Scenario):
    """§4, Fig. 8: the 1-link testbed (link 0.23 m, 0.0036 kg m² about the pivot) presses on
    a plate that moves its tip by a 1 Hz sine of 0.05 m. Pure PI force control
    (K_p = 0.3, K_i = 2.0; the companion run) against the same PI with the disturbance
    feedback linearisation of eq. 9, which needs the tip acceleration (an accelerometer):
    the latter removes the disturbance-induced force error (eq. 10)."""

    name = "ohkami-nonlinear-feedback"
    summary = "a plate moves the link's tip: disturbance feedback linearisation cuts the force error of pure PI (Fig. 8)"
    source = f"{SOURCE}, §4, eqs 8-10, Fig. 8"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=4.0))
    amplitude_m: float = 0.05
    freq_hz: float = 1.0
    K_p: float = 0.3
    K_i: float = 2.0
    desired_force_N: float = 5.0
    nonlinear: bool = True
    improvement_min: float = 10.0  # "an order of magnitude"
    window_start_s: float = 2.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("amplitude_m", "freq_hz", "K_i", "desired_force_N"):
            positive(getattr(self, name), name)
        positive(self.K_p, "K_p", allow_zero=True)
        if not 0.0 <= self.window_start_s < self.sim.duration:
            raise ConfigError(f"window_start_s: expected a time inside the run, got {self.window_start_s}")

    def companions(self) -> dict[str, Scenario]:
        return {"pure PI": replace(self, nonlinear=False)} if self.nonlinear else {}

    def build(self) -> SimulationSetup:
        arm = ohkami_testbed()
        n = np.array([0.0, 1.0, 0.0])
        motion = Sine(self.amplitude_m, self.freq_hz)
        s, sd, _ = motion(0.0)
        l = float(arm.lengths[0])
        q0 = np.array([np.arcsin(s / l)])
        qd0 = np.array([sd / (l * np.cos(q0[0]))])
        ctrl = DisturbanceFeedbackForceControl(ohkami_testbed(), "tip", normal=n, K_p=self.K_p, K_i=self.K_i,
                                               nonlinear=self.nonlinear)
        return SimulationSetup(
            plant=Plant(arm, constraints=[PlaneConstraint("plate", "tip", n, motion=motion)]), controller=ctrl,
            reference=ReferenceGenerator(ReferencePlan(wrench_origin=tuple(np.concatenate([self.desired_force_N * n, np.zeros(3)])))),
            q0=q0, qd0=qd0, duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, seed=self.seed,
            force_sensors=[ForceSensorSpec("ft", "tip")], accelerometers=[AccelerometerSpec("acc", "tip")],
            log_frames=("tip",),
            metadata={"primary": {"contact": "plate", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def _rms_error(self, r: Result) -> float:
        late = r.t >= self.window_start_s
        return float(np.sqrt(np.mean((r["h_true_plate"][late, 1] - self.desired_force_N) ** 2)))

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        pi = companions.get("pure PI")
        if pi is None:
            return []
        e_nl, e_pi = self._rms_error(result), self._rms_error(pi)
        ratio = e_pi / max(e_nl, 1e-15)
        return [Claim("the feedback-linearised law cuts the disturbance-induced force error",
                      ratio >= self.improvement_min,
                      {"rms_force_error_pure_PI_N": e_pi, "rms_force_error_nonlinear_N": e_nl, "ratio": round(ratio, 2)},
                      f"at least {self.improvement_min:g} × smaller RMS force error than pure PI after "
                      f"{self.window_start_s:g} s", self.source)]


@register
@dataclass(frozen=True)
class OhkamiFeedbackRobustness(OhkamiNonlinearFeedback):
    """§4, Fig. 10's lesson: the disturbance feedback needs exact parameters and fresh
    signals. Sweeps a delay of the force sensor, the accelerometer and the actuator together
    (``delays_ms``) and an inertia error of the controller's model (``inertia_scales``), each
    against pure PI under the same delay. Measured here: the advantage shrinks monotonically
    with the delay, from 119× at 0 ms to 6.7× at 10 ms, and is lost (ratio ≈ 1) only near
    80 ms; a ±20 % inertia error alone brings it to about 5×. The paper's experiment lost it
    sooner, with filtered, noisy sensors and unmodelled actuator dynamics on top."""

    name = "ohkami-feedback-robustness"
    summary = "the disturbance feedback's advantage shrinks with sensor/actuator delay and model error; where it is lost"
    source = f"{SOURCE}, §4 and Fig. 10"

    delays_ms: tuple = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0, 80.0)
    inertia_scales: tuple = (0.8, 1.2)
    delay_ms: float = 0.0  # this run's delay
    inertia_scale: float = 1.0  # this run's model inertia factor
    lost_ratio: float = 1.1  # "lost": pure PI within 10 % of the feedback law

    def companions(self) -> dict[str, Scenario]:
        if self.delay_ms or self.inertia_scale != 1.0 or not self.nonlinear:
            return {}
        runs: dict[str, Scenario] = {}
        for d in self.delays_ms:
            for nl in (True, False):
                if d == 0.0 and nl:
                    continue
                runs[f"{'nonlinear' if nl else 'PI'} {d:g} ms"] = replace(self, delay_ms=d, nonlinear=nl)
        for k in self.inertia_scales:
            runs[f"nonlinear, inertia x{k:g}"] = replace(self, inertia_scale=k)
        return runs

    def build(self) -> SimulationSetup:
        setup = super().build()
        d = int(round(self.delay_ms * 1e-3 * self.sim.control_rate_hz))
        setup.force_sensors = [ForceSensorSpec("ft", "tip", delay_samples=d)]
        setup.accelerometers = [AccelerometerSpec("acc", "tip", delay_samples=d)]
        setup.actuators = ActuatorSpec(delay_samples=d)
        if self.inertia_scale != 1.0:
            setup.controller.model = setup.controller.model.scaled_inertia(self.inertia_scale)
        return setup

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        if not companions:
            return []
        ratios = {}
        for d in self.delays_ms:
            nl = result if d == 0.0 else companions[f"nonlinear {d:g} ms"]
            ratios[d] = self._rms_error(companions[f"PI {d:g} ms"]) / max(self._rms_error(nl), 1e-15)
        values = [ratios[d] for d in self.delays_ms]
        lost = [d for d in self.delays_ms if ratios[d] <= self.lost_ratio]
        model = {f"x{k:g}": self._rms_error(companions[f"nonlinear, inertia x{k:g}"]) for k in self.inertia_scales}
        pi0 = self._rms_error(companions["PI 0 ms"])
        return [
            Claim("the advantage shrinks with the delay", all(b < a for a, b in zip(values, values[1:])),
                  {"ratio_PI_over_nonlinear_by_delay_ms": {f"{d:g}": round(r, 3) for d, r in ratios.items()}},
                  "the RMS-error ratio falls strictly as the delay grows", self.source),
            Claim("and is lost beyond some delay", bool(lost),
                  {"first_delay_lost_ms": lost[0] if lost else None, "ratio_there": round(ratios[lost[0]], 3) if lost else None},
                  f"the ratio falls to ≤ {self.lost_ratio:g} within the swept delays", self.source),
            Claim("a model inertia error degrades the feedback", all(e > 5.0 * self._rms_error(result) for e in model.values()),
                  {"rms_force_error_by_inertia_scale_N": model, "exact_model_N": self._rms_error(result), "pure_PI_N": pi0},
                  "each inertia error gives at least 5 × the exact model's RMS force error", self.source),
        ]


def compliant_disturbance_loop(
    testbed: ContactTestbed,
    *,
    K_f: float,
    K_i: float = 0.0,
    force_cutoff_hz: float | None = None,
    model_mass: float = 0.0,
    model_damping: float = 0.0,
    accelerometer_cutoff_hz: float | None = None,
):
    """F/X_e, plate motion away from the link [m] to contact force [N], of the compliant
    testbed under ``τ = F_d + K_f e + K_i ∫e − ξ̂`` with ξ̂ from the link's OWN sensors,
    ``ξ̂ = −(b̂ ẋ + Ĵ a_m)``, as a python-control transfer function.

    Derivation (§3's model with eq. 9 added): ``P x = G_a τ − F`` with ``P = J s² + b s``,
    ``F = k_e (x − x_e)``, the actuator ``G_a = a/(s + a)``, the filtered force
    ``F_m = L_f F`` and the filtered tip acceleration ``a_m = L_a s² x``
    (``L = 1/(1 + s/2πf_c)``). With C = K_f + K_i/s and, in deviations, e = −F_m,
    ``τ = −C L_f F + N x`` where ``N = b̂ s + Ĵ L_a s²``; eliminating x,

        F/X_e = −k_e (P − G_a N) / (P − G_a N + k_e (1 + G_a C L_f)).

    Without the feedback (N = 0) and with G_a = L_f = 1 this is Table 1. The feedback
    subtracts G_a N from the link's own dynamics P in the numerator — the disturbance
    rejection §3 asks for — but also in the denominator: fed by the tip's own
    accelerometer and encoder, eq. 9 is positive feedback of the link's inertia and
    damping, which removes the damping of the contact mode.
    """
    tb = testbed
    s = ct.tf("s")
    P = tb.J * s * s + tb.b * s
    G_a = tb.actuator_pole / (s + tb.actuator_pole)
    C = K_f + (K_i / s if K_i > 0.0 else 0.0)

    def low_pass(fc):
        return 1.0 if fc is None else 1.0 / (1.0 + s / (2.0 * np.pi * fc))

    N = model_damping * s + model_mass * low_pass(accelerometer_cutoff_hz) * s * s
    inner = P - G_a * N
    return ct.minreal(-tb.k_e * inner / (inner + tb.k_e * (1.0 + G_a * C * low_pass(force_cutoff_hz))), verbose=False)


@register
@dataclass(frozen=True)
class OhkamiExperiment(Scenario):
    """§5, Fig. 10: the testbed's link holds a contact force while the plate drive moves
    the plate in a ramp-like way, under P (K_f = 0.2), PI (K_f = 0.2, K_i = 0.05) and the
    disturbance feedback linearisation of eq. 9; force sensor and accelerometer filtered.

    The testbed (Table 3 as read by :class:`ContactTestbed`): effective mass
    J = k_e/ω_n² = 0.1535 kg and damping b = 2ζω_nJ = 16.8 N s/m at the tip (a
    :class:`LinearAxis` along the plate normal: the §3 model, J ẍ + b ẋ = u − F),
    actuator lag at 1320 rad/s, force sensor low-passed at ``force_cutoff_hz`` (50 Hz),
    a 1 kHz control loop. The plate (chosen, plausible for the linear drive): a
    :class:`RoundedTriangle` of ±1 cm, period 2 s, turnarounds of 0.2 s — the "sinusoidal
    reference that comes out ramp-like": 21.3 mm/s ramps, 0.43 m/s² at the turnarounds.
    F_d = 10 N (about 1 kgf, inside the 0–5 kgf load cell).

    Two contacts. ``contact = "kinematic"`` (the main runs) holds the tip on the plate
    (§4's assumption; a :class:`PlaneConstraint`); ``"compliant"`` presses it on the plate
    through k_e = 1818 kgf/m (a :class:`PlaneContact`, the §3 model). At the plate's
    frequencies (≈ 3 rad/s, ≪ ω_n) they agree (Fig. 1): F/X_e of Table 1 tends, as
    k_e → ∞, to ``−s² (J s + b) / ((1 + K_f) s + K_i)`` (PI; K_i = 0 for P), the kinematic
    link's ``e = −ξ/(1 + K_f + K_i/s)`` with ``ξ = −(J ẍ_e + b ẋ_e)``.

    What the simulation shows, and why (the claims; measured values of the default run):

    - P: on the steady halves of the ramps the force error is the damping force
      b v/(1 + K_f) = 0.297 N (3 % of F_d), as the final value theorem on Table 1's P
      says (type I). It comes from the identified damping b, not from the compliance:
      on an undamped link the ramp error vanishes and P ≈ PI.
    - PI with K_i = 0.05 s⁻¹ read literally is P on these ramps (0.985 × P): type II
      decays the ramp error as exp(−K_i t/(1 + K_f)), a 24 s time constant against 0.8 s
      ramps; zero steady error is a limit the ramps never reach. Fig. 10's "PI performs
      better" needs an integral time well below a ramp: we read the paper's 0.05 as a
      gain on the sum of the sampled errors (K_i Σ e_k, as a digital controller writes
      it), i.e. 0.05 × 1 kHz = 50 s⁻¹ (``K_i_per_sample``; the paper gives no loop rate —
      1 kHz is our choice). Then PI removes the ramp error (to 1e-11 N) and leaves spikes
      at the turnarounds, where the speed reverses (0.133 N peak).
    - The nonlinear law (the controller's model: J and b; ξ̂ = −(b q̇ + J a_m)) cuts
      those spikes 49× on the kinematic contact (the residual, 2.7 mN, is the actuator
      lag, the force filter and the sampling); a 10 Hz accelerometer filter
      (``filtered_accelerometer_cutoff_hz``) leaves 14× (the advantage lost 3.5×), a
      +10 % error on J and b (``parameter_error``) 9.6× (lost 5.2×).
    - Below the contact resonance the compliant testbed gives the kinematic link's RMS
      force errors to 0.06 % (P) and 1.2 % (PI).
    - On the compliant contact eq. 9 is not meaningful: the tip accelerometer and encoder
      measure the link's own motion, so ξ̂ cancels the link's own inertia and damping —
      positive feedback that leaves the contact mode undamped. With the exact J and b
      the loop has a right-half-plane pole at every accelerometer cutoff (+211 rad/s
      unfiltered, +50 at 10 Hz, +27 at 1 Hz: :func:`compliant_disturbance_loop`), and
      the simulation diverges. The §4 law needs the plate's motion, which the tip
      measures only where the contact is kinematic; its results here are therefore the
      kinematic contact's.

    The plate starts at rest in the middle of a turnaround, so its acceleration steps
    there (the transient at ``plate_start_s``); every measurement window starts after it.
    """

    name = "ohkami-experiment"
    summary = "Fig. 10: P, PI and disturbance feedback on the testbed under ramp-like plate motion, filtered sensors"
    source = f"{SOURCE}, §5, Fig. 10 (with §3, Table 1 and §4, eq. 9)"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.5, control_rate_hz=1000.0))
    omega_n: float = 340.8
    zeta: float = 0.1604
    k_e_kgf_per_m: float = 1818.0
    actuator_pole: float = 1320.0
    desired_force_N: float = 10.0
    plate_amplitude_m: float = 0.01
    plate_period_s: float = 2.0
    plate_blend_s: float = 0.2
    plate_start_s: float = 0.5
    K_f: float = 0.2
    K_i: float = 0.05
    K_i_per_sample: bool = True  # K_i multiplies Σ e_k: K_i · control_rate_hz per second
    force_cutoff_hz: float = 50.0
    control: str = "P"  # this run: "P", "PI" or "nonlinear" (PI + eq. 9)
    contact: str = "kinematic"  # or "compliant"
    accelerometer_cutoff_hz: float | None = None  # this run's
    model_error: float = 0.0  # this run's relative error of the controller's J and b
    filtered_accelerometer_cutoff_hz: float = 10.0  # the filtered companion's
    parameter_error: float = 0.1  # the parameter-error companion's
    ramp_tolerance: float = 0.05  # P's ramp error against b v/(1 + K_f)
    type_ii_ratio_max: float = 0.1  # "zero steady-state error to a ramp": PI ≤ 10 % of P
    literal_ratio_min: float = 0.9  # K_i = 0.05 s⁻¹: PI within 10 % of P
    spike_reduction_min: float = 2.0  # "reducing the magnitude of the spikes": ≥ 2× below PI
    degradation_min: float = 2.0  # "significantly poorer": the advantage at least halved
    rigid_limit_tolerance: float = 0.05  # compliant against kinematic RMS error
    turnaround_margin_s: float = 0.05  # the spike window: the turnaround ± this

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("omega_n", "zeta", "k_e_kgf_per_m", "actuator_pole", "desired_force_N", "plate_amplitude_m",
                     "plate_period_s", "plate_blend_s", "K_f", "force_cutoff_hz", "filtered_accelerometer_cutoff_hz",
                     "parameter_error", "ramp_tolerance", "type_ii_ratio_max", "literal_ratio_min",
                     "spike_reduction_min", "degradation_min", "rigid_limit_tolerance", "turnaround_margin_s"):
            positive(getattr(self, name), name)
        positive(self.K_i, "K_i", allow_zero=True)
        positive(self.plate_start_s, "plate_start_s", allow_zero=True)
        if self.control not in ("P", "PI", "nonlinear"):
            raise ConfigError(f"control: expected 'P', 'PI' or 'nonlinear', got {self.control!r}")
        if self.contact not in ("kinematic", "compliant"):
            raise ConfigError(f"contact: expected 'kinematic' or 'compliant', got {self.contact!r}")
        if self.accelerometer_cutoff_hz is not None:
            positive(self.accelerometer_cutoff_hz, "accelerometer_cutoff_hz")
        if not -1.0 < self.model_error:
            raise ConfigError(f"model_error: expected a relative error > -1, got {self.model_error!r}")
        self.plate_motion  # validates plate_period_s against plate_blend_s
        if len(self._turnarounds()) < 1:
            raise ConfigError(f"sim.duration: expected at least one full turnaround after the start, got {self.sim.duration} s")

    @property
    def testbed(self) -> ContactTestbed:
        return ContactTestbed(self.omega_n, self.zeta, self.k_e_kgf_per_m * KGF, self.actuator_pole)

    @property
    def plate_motion(self) -> RoundedTriangle:
        """x_e(t): the plate's displacement away from the link [m]."""
        try:
            return RoundedTriangle(self.plate_amplitude_m, self.plate_period_s, self.plate_blend_s, start=self.plate_start_s)
        except ConfigError as exc:
            raise ConfigError(f"plate_blend_s: {exc}") from None

    @property
    def K_i_per_second(self) -> float:
        """The integral gain of ∫e dt [1/s]: K_i, or K_i · control rate when it multiplies Σ e_k."""
        return self.K_i * (self.sim.control_rate_hz if self.K_i_per_sample else 1.0)

    def companions(self) -> dict[str, Scenario]:
        if (self.control, self.contact, self.accelerometer_cutoff_hz, self.model_error) != ("P", "kinematic", None, 0.0):
            return {}
        nl = replace(self, control="nonlinear")
        return {
            "PI": replace(self, control="PI"),
            "PI, K_i per second": replace(self, control="PI", K_i_per_sample=False),
            "nonlinear": nl,
            "nonlinear, filtered accelerometer": replace(nl, accelerometer_cutoff_hz=self.filtered_accelerometer_cutoff_hz),
            "nonlinear, parameter error": replace(nl, model_error=self.parameter_error),
            "P, compliant": replace(self, contact="compliant"),
            "PI, compliant": replace(self, control="PI", contact="compliant"),
        }

    def build(self) -> SimulationSetup:
        tb = self.testbed
        n = np.array([1.0, 0.0, 0.0])
        motion = self.plate_motion
        if self.contact == "kinematic":
            plant = Plant(LinearAxis(tb.J, tb.b, axis=n), constraints=[PlaneConstraint("plate", "tip", n, motion=motion)])
        else:  # the plate's rest surface F_d/k_e behind the tip's rest position
            plate = PlaneContact("plate", "tip", n, -self.desired_force_N / tb.k_e * n, LinearSpring(tb.k_e), motion=motion)
            plant = Plant(LinearAxis(tb.J, tb.b, axis=n), [plate])
        k = 1.0 + self.model_error
        ctrl = DisturbanceFeedbackForceControl(
            LinearAxis(tb.J * k, tb.b * k, axis=n), "tip", normal=n, K_p=self.K_f,
            K_i=self.K_i_per_second if self.control != "P" else 0.0, nonlinear=self.control == "nonlinear")
        F_d = self.desired_force_N
        return SimulationSetup(
            plant=plant, controller=ctrl, reference=ReferenceGenerator(ReferencePlan(wrench_origin=(F_d, 0, 0, 0, 0, 0))),
            q0=[motion(0.0)[0]], tau0=[F_d], duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, seed=self.seed,
            force_sensors=[ForceSensorSpec("ft", "tip", cutoff_hz=self.force_cutoff_hz)],
            accelerometers=[AccelerometerSpec("acc", "tip", cutoff_hz=self.accelerometer_cutoff_hz)],
            actuators=ActuatorSpec(tau_limits=None, lag_time_constant=1.0 / tb.actuator_pole), log_frames=("tip",),
            metadata={"primary": {"contact": "plate", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def linear_models(self) -> dict[str, ct.LTI]:
        """This run's force loop, broken at the measured force error (actuator lag, force
        filter and, for ``control = "nonlinear"`` on the compliant contact, eq. 9's feedback
        from the tip's own sensors: :func:`~forcecontrol.analysis.linear_models.testbed_force_open_loop`).
        On the compliant contact 1 + L = 0 is the denominator of :func:`compliant_disturbance_loop`."""
        tb = self.testbed
        k = 1.0 + self.model_error
        nonlinear = self.control == "nonlinear"
        K_i = self.K_i_per_second if self.control != "P" else 0.0
        L = testbed_force_open_loop(
            J=tb.J, b=tb.b, k_e=tb.k_e if self.contact == "compliant" else None, actuator_pole=tb.actuator_pole,
            K_f=self.K_f, K_i=K_i, force_cutoff_hz=self.force_cutoff_hz,
            model_mass=tb.J * k if nonlinear else 0.0, model_damping=tb.b * k if nonlinear else 0.0,
            accelerometer_cutoff_hz=self.accelerometer_cutoff_hz)
        return {f"{self.control} force loop at the force error, {self.contact} contact": L}

    # -- measurements --------------------------------------------------------------------

    def _turnarounds(self) -> list[float]:
        """Centres of the turnarounds after the start whose spike window lies in the run [s]."""
        half, w = 0.5 * self.plate_period_s, 0.5 * self.plate_blend_s + self.turnaround_margin_s
        out, c = [], self.plate_start_s + half
        while c + w < self.sim.duration:
            out.append(c)
            c += half
        return out

    def _steady_ramps(self) -> list[tuple[float, float]]:
        """The second half of every ramp that ends inside the run [s]: (from, to)."""
        half, tb = 0.5 * self.plate_period_s, self.plate_blend_s
        out, c = [], self.plate_start_s
        while c + half - 0.5 * tb <= self.sim.duration:
            a, b = c + 0.5 * tb, c + half - 0.5 * tb
            out.append((0.5 * (a + b), b))
            c += half
        return out

    def force_error(self, r: Result) -> np.ndarray:
        """e = F_d − F [N], F the true contact force along the plate normal."""
        return self.desired_force_N - r["h_true_plate"][:, 0]

    def ramp_error(self, r: Result) -> float:
        """Mean |e| [N] over the steady halves of the ramps."""
        sel = np.zeros(r.t.size, dtype=bool)
        for a, b in self._steady_ramps():
            sel |= (r.t >= a) & (r.t < b)
        return float(np.mean(np.abs(self.force_error(r)[sel])))

    def spike(self, r: Result) -> float:
        """Peak |e| [N] within the turnarounds (± turnaround_margin_s), where |ẍ_e| is largest."""
        w = 0.5 * self.plate_blend_s + self.turnaround_margin_s
        sel = np.zeros(r.t.size, dtype=bool)
        for c in self._turnarounds():
            sel |= np.abs(r.t - c) <= w
        return float(np.max(np.abs(self.force_error(r)[sel])))

    def rms_error(self, r: Result) -> float:
        """RMS of e [N] from the first turnaround on."""
        late = r.t >= self._turnarounds()[0] - 0.5 * self.plate_period_s
        return float(np.sqrt(np.mean(self.force_error(r)[late] ** 2)))

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        needed = set(self.companions())
        if not needed or not needed <= set(companions):
            return []
        c = companions
        tb = self.testbed
        v = self.plate_motion.ramp_velocity
        predicted = abs(ramp_steady_state_force_error(disturbance_transfer_function(
            "P", J=tb.J, b=tb.b, k_e=tb.k_e, K_f=self.K_f, actuator_pole=tb.actuator_pole), v))
        e_p, e_pi, e_lit = self.ramp_error(result), self.ramp_error(c["PI"]), self.ramp_error(c["PI, K_i per second"])
        spikes = {k: self.spike(c[k]) for k in ("PI", "nonlinear", "nonlinear, filtered accelerometer",
                                                 "nonlinear, parameter error")}
        adv = {k: spikes["PI"] / max(spikes[k], 1e-15) for k in spikes if k != "PI"}
        loss = {k: adv["nonlinear"] / adv[k] for k in ("nonlinear, filtered accelerometer", "nonlinear, parameter error")}
        rigid = {
            "P": (self.rms_error(c["P, compliant"]), self.rms_error(result)),
            "PI": (self.rms_error(c["PI, compliant"]), self.rms_error(c["PI"])),
        }
        rigid_dev = {k: abs(a - b) / b for k, (a, b) in rigid.items()}
        ramp_s = 0.5 * self.plate_period_s - self.plate_blend_s
        integral_time = (1.0 + self.K_f) / self.K_i if self.K_i > 0 else float("inf")
        cutoffs = (None, 50.0, self.filtered_accelerometer_cutoff_hz, 1.0)
        poles = {("none" if fc is None else f"{fc:g} Hz"): float(np.max(compliant_disturbance_loop(
            tb, K_f=self.K_f, K_i=self.K_i_per_second, force_cutoff_hz=self.force_cutoff_hz, model_mass=tb.J,
            model_damping=tb.b, accelerometer_cutoff_hz=fc).poles().real)) for fc in cutoffs}
        src = self.source
        return [
            Claim("P leaves a force error on the ramps: the damping force b v/(1 + K_f) (type I)",
                  abs(e_p - predicted) <= self.ramp_tolerance * predicted,
                  {"ramp_error_P_N": e_p, "predicted_N": predicted, "ramp_speed_m_per_s": v,
                   "relative_to_F_d": e_p / self.desired_force_N},
                  f"within {self.ramp_tolerance:.0%} of the final value theorem on Table 1's P", f"{SOURCE}, §3 and Fig. 10"),
            Claim(f"PI, with K_i = {self.K_i:g} read {'per sample' if self.K_i_per_sample else 'per second'} "
                  f"({self.K_i_per_second:g} s⁻¹), removes the ramp error (type II), leaving the turnarounds",
                  e_pi <= self.type_ii_ratio_max * e_p,
                  {"ramp_error_PI_N": e_pi, "ramp_error_P_N": e_p, "ratio": e_pi / e_p,
                   "K_i_per_s": self.K_i_per_second, "integral_time_s": (1.0 + self.K_f) / self.K_i_per_second},
                  f"PI ≤ {self.type_ii_ratio_max:g} × P on the steady halves of the ramps, with K_i = "
                  f"{self.K_i:g} per sample at {self.sim.control_rate_hz:g} Hz", src),
            Claim("with K_i = 0.05 s⁻¹ read literally PI is P on these ramps: the integral time (1 + K_f)/K_i ≫ a ramp",
                  e_lit >= self.literal_ratio_min * e_p,
                  {"ramp_error_PI_literal_N": e_lit, "ramp_error_P_N": e_p, "ratio": e_lit / e_p,
                   "integral_time_s": integral_time, "ramp_duration_s": ramp_s},
                  f"PI ≥ {self.literal_ratio_min:g} × P on the ramps", f"{SOURCE}, §3 (type II is a steady state)"),
            Claim("the nonlinear law cuts the spikes where the acceleration is greatest",
                  adv["nonlinear"] >= self.spike_reduction_min,
                  {"turnaround_peak_error_N": spikes, "PI_over_nonlinear": adv["nonlinear"],
                   "peak_plate_acceleration_m_per_s2": self.plate_motion.peak_acceleration},
                  f"turnaround peak |e| at least {self.spike_reduction_min:g} × below PI's", src),
            Claim("a filtered accelerometer or a 10 % parameter error gives much of that back",
                  all(x >= self.degradation_min for x in loss.values()),
                  {"advantage_PI_over": adv, "advantage_lost_factor": loss,
                   "accelerometer_cutoff_hz": self.filtered_accelerometer_cutoff_hz, "parameter_error": self.parameter_error},
                  f"each cuts the unfiltered advantage by at least {self.degradation_min:g} ×", src),
            Claim("below the contact resonance the compliant testbed behaves as the kinematic link (P, PI)",
                  all(d <= self.rigid_limit_tolerance for d in rigid_dev.values()),
                  {"rms_error_compliant_vs_kinematic_N": rigid, "relative_difference": rigid_dev},
                  f"RMS force errors within {self.rigid_limit_tolerance:.0%}", f"{SOURCE}, §3 and Fig. 1"),
            Claim("on the compliant contact eq. 9 fed by the tip's own sensors is unstable (exact J and b)",
                  all(p > 0.0 for p in poles.values()),
                  {"max_real_pole_by_accelerometer_cutoff_rad_per_s": poles},
                  "a right-half-plane pole of F/X_e at every accelerometer cutoff", f"{SOURCE}, §4 (the kinematic assumption)"),
        ]

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        if not companions:
            return {}
        t = result.t
        fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
        axes[0].plot(t, [1e3 * self.plate_motion(x)[0] for x in t])
        axes[0].set_ylabel("plate [mm]")
        axes[0].set_title("Fig. 10: contact plate motion and contact force")
        panels = ((axes[1], "P", result, None), (axes[2], "PI", companions["PI"], None),
                  (axes[3], "nonlinear", companions["nonlinear"], companions["nonlinear, filtered accelerometer"]))
        for ax, label, r, filt in panels:
            ax.plot(r.t, r["h_true_plate"][:, 0], label=label)
            if filt is not None:
                ax.plot(filt.t, filt["h_true_plate"][:, 0], label=f"{label}, accelerometer at "
                        f"{self.filtered_accelerometer_cutoff_hz:g} Hz", alpha=0.8)
            ax.axhline(self.desired_force_N, color="k", lw=0.6, ls="--")
            ax.set_ylabel("force [N]")
            ax.legend(fontsize=8, loc="upper right")
        axes[1].set_title(f"P: K_f = {self.K_f:g}", fontsize=9)
        axes[2].set_title(f"PI: K_f = {self.K_f:g}, K_i = {self.K_i:g} per sample", fontsize=9)
        axes[3].set_title("PI with nonlinear disturbance feedback (eq. 9)", fontsize=9)
        axes[3].set_xlabel("time [s]")
        fig.tight_layout()
        return {"fig10": fig}

"""The claims of the Ohkami et al. 1996 scenarios (one function per scenario, called by its
``claims`` method), their thresholds and witnesses."""

from __future__ import annotations

import numpy as np

from ...analysis.disturbance import disturbance_transfer_function, low_frequency_slope_db_per_decade, ramp_steady_state_force_error
from ...analysis.compliant_loop import compliant_disturbance_loop
from ...sim.result import Result
from ..base import Claim

SOURCE = "Ohkami, Matsunaga & Lakhani 1996"


def bode_claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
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


def lqr_claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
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


def nonlinear_feedback_claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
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


def robustness_claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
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


def experiment_claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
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

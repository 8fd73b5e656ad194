"""The claims of the Park & Khatib 2005 scenarios, their thresholds and their witnesses."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...analysis.step_metrics import step_settling_time
from ...sim.result import Result
from ...spatial import matrix_from_quat
from ..base import Claim
from ._names import CONTACTS, SOURCE

END_WINDOW_S = 0.1  # park-khatib-moving compares the run's last 100 ms with the 100 ms before the turn


class StaticClaims:
    """park-khatib-static's measurements and claims."""

    def measure(self, result: Result) -> dict[str, dict[str, Any]]:
        """Per stepped contact: its settling time [s] (:func:`step_settling_time`, within its
        window) and, for each held contact, the peak deviation from its set point in the
        window [N] and the largest deviation over the window's last ``end_window_s`` [N]."""
        f = self.forces(result)
        t = result.t
        out: dict[str, dict[str, Any]] = {}
        f0, f1 = self.initial_force_N, self.step_force_N
        times = self.step_times()
        for c, ts in times.items():
            te = ts + self.step_spacing_s
            window = (t >= ts) & (t < te)
            end = window & (t >= te - self.end_window_s)
            held = {}
            for o in CONTACTS:
                if o == c:
                    continue
                target = f1 if times[o] < ts else f0
                held[o] = {"peak_deviation_N": float(np.max(np.abs(f[o][window] - target))),
                           "end_deviation_N": float(np.max(np.abs(f[o][end] - target)))}
            out[c] = {"settling_time_s": step_settling_time(t, f[c], ts, f0, f1, te), "held": held}
        return out

    def _measure_companion(self, name: str, result: Result) -> dict[str, dict[str, Any]]:
        return self.companions()[name].measure(result)

    @staticmethod
    def _settling(m: dict[str, dict[str, Any]]) -> dict[str, float]:
        return {c: round(v["settling_time_s"], 4) for c, v in m.items()}

    @staticmethod
    def _coupling(m: dict[str, dict[str, Any]]) -> dict[str, float]:
        return {f"{c} step → {o}": round(h["peak_deviation_N"], 3) for c, v in m.items() for o, h in v["held"].items()}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        step = abs(self.step_force_N - self.initial_force_N)
        ts = self.settling_time_s
        mis = self.measure(result)
        claims = []
        needed = ("exact", "exact, R_k from differences", "mismatched, R_k from differences")
        if all(k in companions for k in needed):
            m = {k: self._measure_companion(k, companions[k]) for k in needed}
            ex_d = m["exact, R_k from differences"]
            settle = self._settling(ex_d)
            coupling = max(self._coupling(ex_d).values())
            claims += [
                Claim("with an exact model and R_k from differences the stepped contact settles at the designed time",
                      all(abs(v - ts) <= self.settling_tolerance * ts for v in settle.values()),
                      {"settling_time_s": settle, "designed_s": ts,
                       "with_the_sample_variance_R_k_s": self._settling(m["exact"])},
                      f"each within {self.settling_tolerance:.0%} of {ts} s (2 % band of the step; R_k from differences)",
                      f"{SOURCE}, §IV-B"),
                Claim("with an exact model the held contacts are decoupled",
                      coupling <= self.coupling_exact_max * step,
                      {"peak_cross_coupling_N": round(coupling, 4),
                       "with_the_sample_variance_R_k_N": max(self._coupling(m["exact"]).values())},
                      f"held forces within {self.coupling_exact_max:.0%} of the {step:g} N step", f"{SOURCE}, eqs 13-15"),
            ]
            ex = m["exact"]
            later = {c: mis[c]["settling_time_s"] > ex[c]["settling_time_s"] for c in CONTACTS}
            extra = {"exact_model_s": self._settling(ex),
                     "mismatched_with_R_k_from_differences_s": self._settling(m["mismatched, R_k from differences"])}
        else:
            later, extra = None, {}
        settle_mis = self._settling(mis)
        peak = self._coupling(mis)
        end = max(h["end_deviation_N"] for v in mis.values() for h in v["held"].values())
        claims += [
            Claim("with the paper's mismatches and its sample-variance R_k the stepped contact settles later, but settles",
                  all(np.isfinite(v) for v in settle_mis.values()) and (later is None or all(later.values())),
                  {"settling_time_s": settle_mis, "later_than_exact": later, **extra,
                   "stiffness_factor": list(self.stiffness_factor), "model_inertia_scale": self.model_inertia_scale},
                  f"finite within the {self.step_spacing_s:g} s window, and longer than the exact model's (same R_k)",
                  f"{SOURCE}, §IV-B"),
            Claim("the other contacts are disturbed and recover",
                  max(peak.values()) > self.coupling_exact_max * step and end <= self.recovered_band * step,
                  {"peak_cross_coupling_N": peak, "largest_deviation_at_window_end_N": round(end, 4)},
                  f"a peak above {self.coupling_exact_max:.0%} of the step, back within {self.recovered_band:.0%} "
                  f"of it over the window's last {self.end_window_s * 1e3:g} ms", f"{SOURCE}, §IV-B"),
        ]
        return claims


class MovingClaims:
    """park-khatib-moving's measurements and claims."""

    def measure(self, result: Result) -> dict[str, Any]:
        """Peak force errors [N] over the turn (plus rejected_after_s), over its first 200 ms,
        after it, over the run's last 100 ms and over the 100 ms before the turn starts; the
        time after the turn's end [s] from which each force stays within ``rejected_band_N``
        (None: outside at the run's end); the joint-4 travel [rad]."""
        f = self.forces(result)
        t = result.t
        t_end = self.turn_start_s + self.turn_duration_s
        during = (t >= self.turn_start_s) & (t < t_end + self.rejected_after_s)
        start = (t >= self.turn_start_s) & (t < self.turn_start_s + 0.2)
        after = t >= t_end + self.rejected_after_s
        end = t >= t[-1] - END_WINDOW_S + 1e-9
        before = (t >= self.turn_start_s - END_WINDOW_S - 1e-9) & (t < self.turn_start_s)
        err = {c: np.abs(f[c] - self.step_force_N) for c in CONTACTS}

        def back_after(c: str) -> float | None:
            # the time after the turn's end [s] from which the force stays within
            # rejected_band_N; None if it is outside at the run's last sample
            out = (t >= t_end) & (err[c] > self.rejected_band_N)
            if out[-1]:
                return None
            return round(float(t[out].max() - t_end), 4) if np.any(out) else 0.0

        return {
            "back_within_rejected_band_after_the_turn_s": {c: back_after(c) for c in CONTACTS},
            "peak_error_during_turn_N": {c: round(float(err[c][during].max()), 4) for c in CONTACTS},
            "peak_error_first_200_ms_N": {c: round(float(err[c][start].max()), 4) for c in CONTACTS},
            "peak_error_after_N": {c: round(float(err[c][after].max()), 4) for c in CONTACTS},
            "peak_error_end_N": {c: round(float(err[c][end].max()), 4) for c in CONTACTS},
            "peak_error_before_turn_N": {c: round(float(err[c][before].max()), 4) for c in CONTACTS},
            "joint4_travel_rad": round(float(np.ptp(result["q"][:, 3])), 4),
        }

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        m = self.measure(result)
        turned = m["joint4_travel_rad"] >= 0.5 * self.turn_angle_rad
        peak = max(m["peak_error_during_turn_N"].values())
        claims = [
            Claim("the forces stay within the friction band through the motion", turned and peak <= self.band_N,
                  {"peak_error_N": m["peak_error_during_turn_N"], "band_N": round(self.band_N, 4),
                   "peak_over_band": round(peak / self.band_N, 4),
                   "peak_over_set_point": round(peak / self.step_force_N, 4),
                   "first_stated_band": self.first_stated_band,
                   "within_the_first_stated_band": bool(peak <= self.first_stated_band * self.step_force_N),
                   "joint4_travel_rad": m["joint4_travel_rad"]},
                  f"every force within ±{self.friction_band_fraction:g} μ_s f_d = ±{self.band_N:g} N (the static "
                  f"friction force) of {self.step_force_N:g} N from the turn's start to {self.rejected_after_s:g} s "
                  f"after its end, joint 4 turning at least half the commanded {self.turn_angle_rad:g} rad",
                  f"{SOURCE}, §IV-C, Figs 8-10"),
            Claim("the motion-start disturbance is rejected: after the motion the forces are back at their "
                  "level before it",
                  all(m["peak_error_before_turn_N"][c] <= self.band_N
                      and m["peak_error_end_N"][c] <= m["peak_error_before_turn_N"][c] + self.rejected_band_N
                      for c in CONTACTS),
                  {"peak_error_over_the_last_100_ms_N": m["peak_error_end_N"],
                   "peak_error_over_the_100_ms_before_the_turn_N": m["peak_error_before_turn_N"],
                   "peak_error_after_the_turn_N": m["peak_error_after_N"],
                   "back_within_rejected_band_after_the_turn_s": m["back_within_rejected_band_after_the_turn_s"],
                   "designed_settling_time_s": self.settling_time_s,
                   "peak_error_first_200_ms_N": m["peak_error_first_200_ms_N"]},
                  f"each force within the ±{self.band_N:g} N band over the 100 ms before the turn, and its largest "
                  f"error over the run's last 100 ms (from {self.sim.duration - END_WINDOW_S - self.turn_start_s - self.turn_duration_s:g} s "
                  f"after the turn) at most its largest error before the turn plus {self.rejected_band_N:g} N",
                  f"{SOURCE}, §IV-C"),
        ]
        sf = companions.get("state feedback")
        if sf is not None:
            ms = self.measure(sf)
            peak_sf = max(ms["peak_error_during_turn_N"].values())
            claims.append(Claim("the input-error estimate p is what holds them: plain state feedback does not",
                                peak_sf >= self.state_feedback_ratio_min * peak,
                                {"state_feedback_peak_error_N": ms["peak_error_during_turn_N"], "aob_peak_error_N": peak},
                                f"plain state feedback's peak error at least {self.state_feedback_ratio_min:g} × the AOB's",
                                f"{SOURCE}, §III-A"))
        return claims


class NullSpaceClaims:
    """park-khatib-nullspace's measurements and claims."""

    def measure(self, result: Result) -> dict[str, Any]:
        f = self.forces(result)
        R0 = matrix_from_quat(result["quat_link6"][0])
        R1 = matrix_from_quat(result["quat_link6"][-1])
        turned = float(np.arccos(np.clip((np.trace(R0.T @ R1) - 1.0) / 2.0, -1.0, 1.0)))
        return {"peak_error_N": {c: round(float(np.max(np.abs(f[c] - self.initial_force_N))), 4) for c in CONTACTS},
                "end_effector_turn_rad": round(turned, 4)}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        m = self.measure(result)
        f = self.initial_force_N
        claims = [Claim("null-space motion leaves the contact forces (dynamic consistency)",
                        m["end_effector_turn_rad"] >= 0.5 * self.turn_angle_rad
                        and max(m["peak_error_N"].values()) <= self.consistent_band * f,
                        m, f"every force within {self.consistent_band:.0%} of {f:g} N while the end effector turns "
                           f"at least half of {self.turn_angle_rad:g} rad", f"{SOURCE}, §II-B, eq. 10")]
        kin = companions.get("kinematic projector")
        if kin is not None:
            mk = self.measure(kin)
            claims.append(Claim("a kinematically consistent projector disturbs them",
                                max(mk["peak_error_N"].values()) >= self.disturbed_min * f,
                                {"kinematic": mk, "dynamic_peak_error_N": m["peak_error_N"]},
                                f"some force off by at least {self.disturbed_min:.0%} of {f:g} N", f"{SOURCE}, §II-B"))
        return claims

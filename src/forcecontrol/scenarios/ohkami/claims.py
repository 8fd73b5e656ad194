"""The claims of the Ohkami et al. 1996 scenarios (one function per scenario, called by its
``claims`` method), their thresholds and witnesses."""

from __future__ import annotations

import numpy as np

from ...analysis.compliant_loop import compliant_disturbance_loop
from ...analysis.disturbance import (
    disturbance_transfer_function,
    ramp_steady_state_force_error,
)
from ...claims import Witness, fmt
from ...sim.result import Result
from ..base import Claim

SOURCE = "Ohkami, Matsunaga & Lakhani 1996"


# --- ohkami-bode -----------------------------------------------------------------------------

#: the fit of the force's sinusoids starts here [s]: P's contact mode decays as e^(−ζ_cl ω_cl t)
#: = e^(−49 t) at K_f = 2 and 10 kHz (e^(−10) by 0.2 s); PI's slow preload mode is removed by
#: its run at rest; the loop's modes still present at the fit's start are in its basis
BODE_FIT_FROM_S = 0.2
#: a mode of the loop whose e^(Re s · t0) at the fit's start t0 is below e^(−25) (1e-11) is left
#: out of the fit's basis: it has decayed
BODE_MODE_DECAYED = -25.0
#: the simulated response against Table 1's F/D with the loop's sample and hold
#: (:func:`~forcecontrol.analysis.disturbance.sampled_disturbance_response`). Set at 5 % when
#: the 10 kHz loop's half-sample lag (ωT/2 = 0.03 rad at the 600 rad/s resonance) was taken
#: as the error's source; that lag moves F/D by 12 % at the resonance, and is now in the
#: prediction. What is left: the held command's aliases, which the plant passes as
#: k_e/(J ω²) ≈ 3e-5, and what the fit leaves of the loop's transients (their modes are in its
#: basis); the threshold is kept
BODE_RTOL = 0.05
#: "the high frequency asymptote is finite and equal to the contact stiffness k_e": the simulated
#: |F/D| at the highest simulated frequency (10^4 rad/s, the upper end of Figs 4-6) within this
#: of k_e, the claims' own tolerance on the response; Table 1's own approach there,
#: (1 + K_f) k_e/(J ω²), is 0.35 % at K_f = 2
BODE_ASYMPTOTE_RTOL = BODE_RTOL
#: "the damping helps to decrease the resonant gain": P's |F/D| over PD's at the P loop's
#: resonance at least this (lower by more than the claims' own tolerance on the response)
BODE_PD_PEAK_RATIO = 1.0 + BODE_RTOL
#: Fig. 1's band [rad/s] where the tip follows the surface (|T| ≈ 1, no phase): a fact of the paper
RIGID_BAND_RAD_PER_S = (0.1, 10.0)


def bode_response(sc, r: Result, rest: Result | None = None, modes=()) -> np.ndarray:
    """The simulated F/D [N/m, complex] at each of ``sc.frequencies_rad_per_s``: a least-squares fit
    of the true contact force (minus the run at rest ``rest``, if given), from BODE_FIT_FROM_S
    on, by a constant, a sine and a cosine per frequency, over the surface's D = A sin ωt, and
    the transients of the loop's modes ``modes`` (its poles s [rad/s], :meth:`OhkamiBode.
    sampled_poles`) not yet decayed at the fit's start t0 (Re s · t0 > BODE_MODE_DECAYED):
    e^{s(t − t0)} for a real one, its real and imaginary parts for a complex pair (listed once,
    Im s > 0). A linear loop's response to the sines is exactly these terms; without the modes
    a slow or lightly damped one leaks into the sines' coefficients."""
    t = r.t
    F = r["h_true_surface"][:, 0]
    if rest is not None:
        F = F - rest["h_true_surface"][:, 0]
    sel = t >= BODE_FIT_FROM_S
    ws = np.asarray(sc.frequencies_rad_per_s, dtype=float)
    cols = [np.ones(int(sel.sum()))]
    for w in ws:
        cols += [np.sin(w * t[sel]), np.cos(w * t[sel])]
    tau = t[sel] - BODE_FIT_FROM_S
    for p in np.asarray(modes, dtype=complex).ravel():
        if not p.real * BODE_FIT_FROM_S > BODE_MODE_DECAYED or p.imag < 0.0:
            continue
        e = np.exp(p.real * tau)
        cols += [e] if p.imag == 0.0 else [e * np.cos(p.imag * tau), e * np.sin(p.imag * tau)]
    c, *_ = np.linalg.lstsq(np.array(cols).T, F[sel], rcond=None)
    # F = a sin ωt + b cos ωt = Im((a + i b) e^{iωt}) for D = A sin ωt = Im(A e^{iωt})
    n = ws.size
    return (c[1:2 * n + 1:2] + 1j * c[2:2 * n + 2:2]) / sc.amplitude_m


def bode_claims(sc, result: Result, companions: dict[str, Result]) -> list[Claim]:
    """One claim per simulated loop: the main run's (``sc.control``) and the companions'."""
    runs: dict[str, tuple[Result, Result | None]] = {}
    if sc.control == "PI" or "PI" in companions:
        pi = result if sc.control == "PI" else companions["PI"]
        if "PI, surface at rest" in companions:
            runs["PI"] = (pi, companions["PI, surface at rest"])
    if sc.control in ("P", "PD"):
        runs[sc.control] = (result, None)
    if "PD" in companions:
        runs["PD"] = (companions["PD"], None)
    if not sc.surface_moves:
        return []
    ws = np.asarray(sc.frequencies_rad_per_s, dtype=float)
    claims = []
    simulated: dict[str, np.ndarray] = {}
    for kind in ("P", "PI", "PD"):
        if kind not in runs:
            continue
        r, rest = runs[kind]
        H_sim = simulated[kind] = bode_response(sc, r, rest, sc.sampled_poles(kind))
        H_tab = np.array([complex(sc.table1(kind)(1j * w)) for w in ws])
        H_sampled = sc.sampled_table1(kind)  # Table 1 with the loop's sample and hold
        err = np.abs(H_sim - H_sampled) / np.abs(H_sampled)
        g = ", ".join(f"{k} = {v:g}" for k, v in sc.gains(kind).items())
        claims.append(Claim.at_most(
            f"{kind} ({g}): the simulated loop's response to surface motion is Table 1's F/D",
            float(np.max(err)), BODE_RTOL, source=f"{SOURCE}, §3, Table 1 and Figs 4-6",
            what=f"max over the frequencies of |F/D simulated − Table 1 sampled at {sc.sim.control_rate_hz:g} Hz| / "
                 "|Table 1 sampled|",
            details={"omega_rad_per_s": ws, "magnitude_simulated_N_per_m": np.abs(H_sim),
                     "magnitude_table1_sampled_N_per_m": np.abs(H_sampled),
                     "magnitude_table1_N_per_m": np.abs(H_tab), "phase_simulated_deg": np.degrees(np.angle(H_sim)),
                     "phase_table1_sampled_deg": np.degrees(np.angle(H_sampled)),
                     "phase_table1_deg": np.degrees(np.angle(H_tab)), "relative_error": err,
                     "sampling_effect": np.abs(H_sampled - H_tab) / np.abs(H_tab)}))
    return claims + _bode_property_claims(sc, simulated)


def _bode_property_claims(sc, simulated: dict[str, np.ndarray]) -> list[Claim]:
    """The properties §3 reads off Figs 4-6, measured on the simulated responses
    ``simulated`` (kind → F/D [N/m] at ``sc.frequencies_rad_per_s``), not on Table 1's formula:

    - each loop's high-frequency asymptote is k_e, the robot decoupled from the surface:
      |F/D| at the highest simulated frequency within BODE_ASYMPTOTE_RTOL of k_e;
    - PD's damping lowers the resonant peak: P's |F/D| over PD's at the simulated frequency
      nearest the P loop's resonance √(k_e (1 + K_f)/J) (one is always near it:
      ``frequencies_rad_per_s``) at least BODE_PD_PEAK_RATIO."""
    tb = sc.testbed
    ws = np.asarray(sc.frequencies_rad_per_s, dtype=float)
    top = int(np.argmax(ws))
    src = f"{SOURCE}, §3, Figs 4-6"
    claims = []
    for kind, H in simulated.items():
        claims.append(Claim.within(
            _asymptote_claim(kind, ws[top]), float(np.abs(H[top])), tb.k_e, rtol=BODE_ASYMPTOTE_RTOL, unit="N/m",
            of="k_e", source=src,
            details={"omega_rad_per_s": float(ws[top]), "magnitude_over_k_e": float(np.abs(H[top]) / tb.k_e),
                     "table1_approach": float(tb.k_e * (1.0 + sc.K_f) / (tb.J * ws[top] ** 2))}))
    if "P" in simulated and "PD" in simulated:
        w_res = sc.p_resonance_rad_per_s
        i = int(np.argmin(np.abs(np.log(ws / w_res))))
        claims.append(Claim.ratio_at_least(
            _pd_peak_claim(ws[i]), float(np.abs(simulated["P"][i])), float(np.abs(simulated["PD"][i])),
            ratio=BODE_PD_PEAK_RATIO, source=src, labels=("P |F/D| [N/m]", "PD |F/D| [N/m]"),
            details={"omega_rad_per_s": float(ws[i]), "p_loop_resonance_rad_per_s": w_res}))
    return claims


def _asymptote_claim(kind: str, omega: float) -> str:
    return f"{kind}: the high-frequency asymptote of F/D is the contact stiffness k_e (simulated, at {omega:g} rad/s)"


def _pd_peak_claim(omega: float) -> str:
    return f"PD's damping lowers the resonant peak of F/D below P's (simulated, at {omega:g} rad/s)"


def _bode_claim(kind: str) -> str:
    g = {"P": "K_f = 2", "PI": "K_f = 2, K_i = 20", "PD": "K_f = 2, K_d = 0.0005"}[kind]
    return f"{kind} ({g}): the simulated loop's response to surface motion is Table 1's F/D"


BODE_WITNESSES = tuple(
    Witness(_bode_claim(kind), {"sim.integrator": "semi-implicit-euler"},
            "semi-implicit Euler at one physics step a sample (ω Δt = 0.06 at the 600 rad/s resonance) leads "
            "the response's phase by about the hold's half-sample lag: the simulated peak is then the continuous "
            "Table 1's, not the sampled loop's")
    for kind in ("P", "PI", "PD")) + (
    Witness(_bode_claim("PD"), {"actuator_lag": True, "control": "PD"},
            "the identified actuator pole at 1320 rad/s, absent from Table 1, adds 24° of lag at the 600 rad/s "
            "resonance and sharpens PD's peak (poles −4.7 ± 569j; P and PI at K_f = 2 become unstable, +18 ± 560j)"),
) + tuple(
    Witness(_asymptote_claim(kind, 1e4), {"omega_n": 5 * 340.8},
            "a link 25 times lighter (J = k_e/ω_n²): the loop's resonance moves to 2950 rad/s and at 10^4 rad/s the "
            "link still follows the surface in part, so |F/D| is not yet k_e (Table 1's approach "
            "(1 + K_f) k_e/(J ω²) is 9 %)")
    for kind in ("P", "PI", "PD")) + (
    Witness(_pd_peak_claim(600.0), {"K_d": 1e-6},
            "a derivative gain 500 times smaller: PD is P, and the peaks are equal"),
)


# --- ohkami-2link-lqr ------------------------------------------------------------------------

#: Fig. 13: "all the errors converge to zero within 2-3 seconds": the upper end [s]
LQR_SETTLE_S = 3.0
#: "taking less than a tenth of a second" [s]
LQR_FORCE_TIME_S = 0.1
#: "converged": joints within 1 mrad (3 % of the 32.5 mrad start error of joint 1), y within 1 mm
#: (2 % of its 5 cm), λ within 1 % of λ0 (0.06 N, an eighth of its 0.5 N start error)
LQR_BAND_Q_RAD, LQR_BAND_Y_M, LQR_BAND_LAMBDA = 1e-3, 1e-3, 0.01
#: a "steady-state fluctuation": one wall period repeats the one before within 1 % of the joint swing
LQR_PERIODIC_TOL = 0.01
#: "y settles to within 5 [cm]" [m]
LQR_Y_BAND_MOVING_M = 0.05
#: "no appreciable error in the contact force": within 5 % of λ0
LQR_LAMBDA_TOL_MOVING = 0.05


def _settling_time(t: np.ndarray, err: np.ndarray, band: float) -> float:
    """The last time [s] |err| exceeds band (t[0] if never): err (n,) or (n, k)."""
    bad = np.any(np.abs(np.reshape(err, (t.size, -1))) > band, axis=1)
    idx = np.nonzero(bad)[0]
    return float(t[idx[-1]]) if idx.size else float(t[0])


def lqr_claims(sc, result: Result, companions: dict[str, Result]) -> list[Claim]:
    q0, design = sc._design
    t = result.t
    lam = -result["h_true_wall"][:, 0]
    y = result["p_tip"][:, 1]
    settle = {"joints": _settling_time(t, result["q"] - q0, LQR_BAND_Q_RAD),
              "y": _settling_time(t, y - sc.y0, LQR_BAND_Y_M),
              "lambda": _settling_time(t, lam - sc.lam0, LQR_BAND_LAMBDA * sc.lam0)}
    src = f"{SOURCE}, §6.4 and Fig. 13"
    claims = [
        Claim.at_most("without wall motion the force is regulated in under 0.1 s", settle["lambda"], LQR_FORCE_TIME_S,
                      source=src, unit="s", what=f"the time λ last leaves {LQR_BAND_LAMBDA:.0%} of λ0",
                      details={"start_error_N": abs(lam[0] - sc.lam0)}),
        Claim.at_most("without wall motion all errors converge within 2-3 s and y reaches 1.3 m", max(settle.values()),
                      LQR_SETTLE_S, source=src, unit="s",
                      what=f"the last time a joint leaves {LQR_BAND_Q_RAD:g} rad, y {LQR_BAND_Y_M:g} m or λ "
                           f"{LQR_BAND_LAMBDA:.0%} of λ0",
                      details={"settling_time_s": settle, "weights_Q_y_Q_lambda_Q_z_R": [sc.Q_y, sc.Q_lambda, sc.Q_z, sc.R],
                               # the closed loop's poles but the exosystem's two (at −exosystem_damping), slowest first
                               "slowest_pole_real_parts": np.sort(design["poles"].real)[:-2][::-1]}),
    ]
    moving = companions.get("with the wall moving")
    if moving is not None:
        lam_m = -moving["h_true_wall"][:, 0]
        y_m = moving["p_tip"][:, 1]
        period = 1.0 / sc.wall_freq_hz
        tm = moving.t
        a = (tm >= LQR_SETTLE_S) & (tm < LQR_SETTLE_S + period)
        b = (tm >= LQR_SETTLE_S + period) & (tm < LQR_SETTLE_S + 2 * period)
        m = min(a.sum(), b.sum())
        change = float(np.max(np.abs(moving["q"][a][:m] - moving["q"][b][:m])))
        swing = float(np.ptp(moving["q"][a][:, 0]))
        late = tm >= LQR_SETTLE_S
        claims += [
            Claim.at_most("with the wall moving the errors are regulated within 2-3 s, then a steady fluctuation",
                          change / swing, LQR_PERIODIC_TOL, source=src,
                          what=f"the joints' change from one wall period after {LQR_SETTLE_S:g} s to the next, over "
                               "the joint-1 swing",
                          details={"period_to_period_change_rad": change, "joint_1_swing_rad": swing}),
            Claim.all_of("with the wall moving y stays within 5 cm and the force error is small", [
                Claim.at_most("|y − 1.3 m| after 3 s", float(np.max(np.abs(y_m[late] - sc.y0))), LQR_Y_BAND_MOVING_M,
                              source=src, unit="m"),
                Claim.at_most("|λ − λ0| after 3 s", float(np.max(np.abs(lam_m[late] - sc.lam0))),
                              LQR_LAMBDA_TOL_MOVING * sc.lam0, source=src, unit="N"),
            ], source=src),
        ]
    return claims


LQR_WITNESSES = (
    Witness("without wall motion the force is regulated in under 0.1 s", {"Q_z": 1e-6, "R": 10.0},
            "without weight on the force integral and with costly torque the force is left to the slow modes"),
    Witness("without wall motion all errors converge within 2-3 s and y reaches 1.3 m", {"Q_z": 100.0, "R": 10.0},
            "a hundredth of the weight on the force integral and torque ten times costlier: the slowest poles near "
            "−1.2, the joints settle in about 3.7 s"),
    Witness("with the wall moving the errors are regulated within 2-3 s, then a steady fluctuation",
            {"Q_y": 1.0, "Q_z": 100.0, "R": 100.0}, "a slower design (slowest poles near −0.8): its transient is "
            "still decaying after 3 s"),
    Witness("with the wall moving y stays within 5 cm and the force error is small", {"Q_z": 100.0, "R": 10.0},
            "little weight on the force integral and costly torque let the wall's motion through to the force (a "
            "controller blind to the wall's motion, exosystem_feedforward = False, is no witness: its feedback "
            "rejects the 0.5 Hz wall within the bands)"),
)


# --- ohkami-nonlinear-feedback and ohkami-feedback-robustness --------------------------------

#: the RMS force error is measured from here on [s]: PI's slow mode e^(−K_i t/(1 + K_p)) = e^(−1.5 t)
#: has fallen to 5 % of its start
NF_WINDOW_FROM_S = 2.0
#: eq. 9 "removes" the disturbance-induced force error: at least an order of magnitude below pure PI's
NF_IMPROVEMENT_MIN = 10.0
#: the advantage is "lost": pure PI's RMS error within 10 % of the feedback law's
LOST_RATIO = 1.1
#: "even small variations in parameter values ... significantly poorer performance": at least 2× the
#: exact model's RMS force error
INERTIA_DEGRADATION_MIN = 2.0

#: "larger actuator torques are required in order to cancel the inertial effects" (§7): eq. 9's
#: torque swing at least 10 % above pure PI's
NF_TORQUE_RATIO_MIN = 1.1

NF_CLAIM = "the feedback-linearised law cuts the disturbance-induced force error"
NF_TORQUE = "cancelling the inertial force takes a larger torque swing than pure PI"


def _torque_swing(r: Result) -> float:
    """Peak-to-peak joint torque [N m] from NF_WINDOW_FROM_S on."""
    return float(np.ptp(r["tau_applied"][r.t >= NF_WINDOW_FROM_S, 0]))


def nonlinear_feedback_claims(sc, result: Result, companions: dict[str, Result]) -> list[Claim]:
    pi = companions.get("pure PI")
    if pi is None:
        return []
    return [Claim.ratio_at_least(NF_CLAIM, sc._rms_error(pi), sc._rms_error(result), ratio=NF_IMPROVEMENT_MIN,
                                 labels=("pure PI's RMS force error [N]", "eq. 9's [N]"), source=sc.source,
                                 details={"window_from_s": NF_WINDOW_FROM_S}),
            Claim.ratio_at_least(NF_TORQUE, _torque_swing(result), _torque_swing(pi), ratio=NF_TORQUE_RATIO_MIN,
                                 labels=("eq. 9's torque swing [N m]", "pure PI's [N m]"), source=f"{SOURCE}, Fig. 8 and §7")]


NONLINEAR_FEEDBACK_WITNESSES: tuple[Witness, ...] = (
    Witness(NF_CLAIM, {"disturbance_feedback": False}, "without ξ̂ the law is pure PI"),
    Witness(NF_TORQUE, {"disturbance_feedback": False}, "without ξ̂ the law is pure PI: the same torque"),
    Witness(NF_CLAIM, {"accelerometer_cutoff_hz": 1.0},
            "an accelerometer filtered at the plate's 1 Hz: ξ̂ lags 45° and cancels 30 % of the inertial force"),
)

ROB_SHRINKS = "the advantage shrinks as the sensor and actuator delay grows"
ROB_LOST = "and is lost by the largest swept delay"
ROB_INERTIA = "a model inertia error degrades the feedback"


def robustness_claims(sc, result: Result, companions: dict[str, Result]) -> list[Claim]:
    """The delay claims when at least two delays are swept, the inertia claim when inertia
    scales are."""
    if not companions:
        return []
    delays = sorted(sc.delays_ms)
    ratios = {}
    for d in delays:
        nl = result if d == 0.0 else companions[f"nonlinear {d:g} ms"]
        ratios[d] = sc._rms_error(companions[f"PI {d:g} ms"]) / max(sc._rms_error(nl), 1e-15)
    claims = []
    if len(delays) >= 2:
        claims += [
            Claim.increasing(ROB_SHRINKS, [-ratios[d] for d in delays], source=sc.source,
                             what="minus the PI-over-eq.-9 RMS-error ratio, by delay,",
                             details={"ratio_by_delay_ms": {f"{d:g}": ratios[d] for d in delays}}),
            Claim.at_most(ROB_LOST, ratios[delays[-1]], LOST_RATIO, source=sc.source,
                          what=f"the ratio at {delays[-1]:g} ms", details={"delay_ms": delays[-1]}),
        ]
    if sc.inertia_scales:
        model = {f"x{k:g}": sc._rms_error(companions[f"nonlinear, inertia x{k:g}"]) for k in sc.inertia_scales}
        exact = sc._rms_error(result)
        pure_pi = sc._rms_error(companions["PI 0 ms"])
        claims.append(Claim.at_least(
            ROB_INERTIA, min(model.values()) / exact, INERTIA_DEGRADATION_MIN, source=sc.source,
            what="the smallest RMS force error with an inertia error over the exact model's",
            details={"rms_force_error_by_inertia_scale_N": model, "exact_model_N": exact, "pure_PI_N": pure_pi,
                     "inertia_scales": list(sc.inertia_scales),
                     # the loop's superposition: a model off by δ leaves δ ξ, rejected as pure PI rejects ξ
                     "over_abs_delta_times_pure_PI": {f"x{k:g}": model[f"x{k:g}"] / (abs(k - 1.0) * pure_pi)
                                                      if k != 1.0 else float("inf") for k in sc.inertia_scales}}))
    return claims


ROBUSTNESS_WITNESSES: tuple[Witness, ...] = (
    Witness(ROB_SHRINKS, {"disturbance_feedback": False, "inertia_scales": []},
            "without ξ̂ both laws are PI: the ratio is 1 at every delay and does not fall"),
    Witness(ROB_LOST, {"delays_ms": [0.0, 5.0, 10.0], "inertia_scales": []},
            "within 10 ms the feedback keeps a several-fold advantage: not lost"),
    Witness(ROB_INERTIA, {"inertia_scales": [0.999, 1.001], "delays_ms": [0.0]},
            "a model within 0.1 %: the residual inertial force is below the exact model's other errors"),
    Witness(ROB_INERTIA, {"accelerometer_cutoff_hz": 1.0, "delays_ms": [0.0]},
            "an accelerometer filtered at the plate's 1 Hz: ξ̂ lags 45° and leaves about 70 % of the inertial force "
            "with the exact model too, so a 20 % model error adds little to it"),
)


# --- ohkami-experiment -----------------------------------------------------------------------

#: the spike window: each turnaround ± (t_b/2 + this) [s]
TURNAROUND_MARGIN_S = 0.05
#: P's ramp error against the final value theorem on Table 1's P: the steady halves of 0.8 s
#: ramps still carry a little of the turnaround's transient: 5 %
RAMP_RTOL = 0.05
#: "P leaves a force error": P's ramp error at least 1 % of F_d (our reading of an error a plot
#: at F_d's scale shows; without it the prediction b v/(1 + K_f) may vanish with b and the two
#: ratios below compare errors that are not there)
RAMP_ERROR_MIN_OF_F_D = 0.01
#: "zero steady-state error to a ramp": PI at most 10 % of P's ramp error
TYPE_II_RATIO_MAX = 0.1
#: K_i read per second: "PI is P on these ramps": at least 90 % of P's ramp error
LITERAL_RATIO_MIN = 0.9
#: "succeeds in reducing the magnitude of the spikes": at least 2× below PI's
SPIKE_REDUCTION_MIN = 2.0
#: "significantly poorer performance": the advantage over PI at least halved
DEGRADATION_MIN = 2.0
#: Fig. 1 below the resonance: the compliant testbed's RMS force errors within 5 % of the kinematic link's
RIGID_LIMIT_RTOL = 0.05
#: Table 3's link: 0.0036 kg m² about the pivot, seen at the 0.23 m tip [kg]
LINK_INERTIA_AT_TIP_KG = 0.0036 / 0.23**2
#: the readings of eq. 9 on the compliant contact: (label, Ĵ [kg] or None for the identified J,
#: cancel b, accelerometer cutoff [Hz] or None) → the verdict the claim states (True: stable)
EQ9_READINGS = (
    ("whole identified J and b, unfiltered accelerometer", None, True, None, False),
    ("whole identified J and b, accelerometer at 50 Hz", None, True, 50.0, False),
    ("whole identified J and b, accelerometer at 10 Hz", None, True, 10.0, False),
    ("link inertia 0.068 kg, no damping, unfiltered", LINK_INERTIA_AT_TIP_KG, False, None, True),
    ("link inertia 0.068 kg, no damping, accelerometer at 10 Hz", LINK_INERTIA_AT_TIP_KG, False, 10.0, True),
    ("link inertia 0.068 kg, no damping, accelerometer at 50 Hz", LINK_INERTIA_AT_TIP_KG, False, 50.0, False),
)


def eq9_reading(sc, model_mass_kg, cancel_damping: bool, cutoff_hz):
    """The compliant experiment under eq. 9 with this reading of Ĵ, b̂ and the accelerometer filter."""
    from dataclasses import replace

    return replace(sc, control="nonlinear", contact="compliant", model_mass_kg=model_mass_kg,
                   cancel_damping=cancel_damping, accelerometer_cutoff_hz=cutoff_hz)


def eq9_reading_max_pole(sc) -> float:
    """The largest real part [rad/s] of the poles of F/X_e (:func:`compliant_disturbance_loop`) of
    the experiment ``sc`` (compliant contact, eq. 9 with sc's Ĵ, b̂ and accelerometer filter)."""
    J_hat, b_hat = sc.model
    tf = compliant_disturbance_loop(sc.testbed, K_f=sc.K_f, K_i=sc.K_i_per_second, force_cutoff_hz=sc.force_cutoff_hz,
                                    model_mass=J_hat, model_damping=b_hat, accelerometer_cutoff_hz=sc.accelerometer_cutoff_hz)
    return float(np.max(np.asarray(tf.poles()).real))


EXP_TYPE_II = "PI, with K_i read per sample (0.05 × 1 kHz), removes the ramp error (type II), leaving the turnarounds"
EXP_LITERAL = "with K_i read literally (0.05 s⁻¹) PI is P on these ramps: the integral time (1 + K_f)/K_i ≫ a ramp"


def experiment_claims(sc, result: Result, companions: dict[str, Result]) -> list[Claim]:
    """The claims whose runs are there (``sc.runs``): P's ramp error and the eq. 9 readings
    always, the others with their companions."""
    if (sc.control, sc.contact) != ("P", "kinematic"):
        return []
    c = companions
    tb = sc.testbed
    src = sc.source
    v = sc.plate_motion.ramp_velocity
    predicted = abs(ramp_steady_state_force_error(disturbance_transfer_function(
        "P", J=tb.J, b=tb.b, k_e=tb.k_e, K_f=sc.K_f, actuator_pole=tb.actuator_pole), v))
    e_p = sc.ramp_error(result)

    def p_error_is_there(source: str) -> Claim:
        return Claim.at_least("P's ramp error is there", e_p / sc.desired_force_N, RAMP_ERROR_MIN_OF_F_D, source=source,
                              what="P's mean |e| on the steady halves of the ramps over F_d",
                              details={"ramp_error_P_N": e_p})

    claims = [Claim.all_of(EXP_P_RAMP, [
        Claim.within("as predicted", e_p, predicted, rtol=RAMP_RTOL, unit="N", of="the final value theorem on Table 1's P",
                     source=f"{SOURCE}, §3", details={"ramp_speed_m_per_s": v}),
        p_error_is_there(f"{SOURCE}, Fig. 10"),
    ], source=f"{SOURCE}, §3 and Fig. 10")]
    if "PI" in c:
        e_pi = sc.ramp_error(c["PI"])
        claims.append(Claim.all_of(EXP_TYPE_II, [
            Claim.at_most("PI removes it", e_pi / e_p, TYPE_II_RATIO_MAX,
                          what="PI's over P's mean |e| on the steady halves of the ramps", source=src,
                          details={"ramp_error_PI_N": e_pi, "K_i": sc.K_i, "K_i_per_sample": sc.K_i_per_sample,
                                   "K_i_sample_rate_hz": sc.K_i_sample_rate_hz, "K_i_per_s": sc.K_i_per_second}),
            p_error_is_there(src),
        ], source=src))
    if "PI, K_i per second" in c:
        e_lit = sc.ramp_error(c["PI, K_i per second"])
        lit_src = f"{SOURCE}, §3 (type II is a steady state)"
        claims.append(Claim.all_of(EXP_LITERAL, [
            Claim.at_least("PI is P", e_lit / e_p, LITERAL_RATIO_MIN, what="PI's (K_i per second) over P's ramp error",
                           source=lit_src,
                           details={"K_i_per_s": sc.K_i, "ramp_duration_s": 0.5 * sc.plate_period_s - sc.plate_blend_s,
                                    "integral_time_s": (1.0 + sc.K_f) / sc.K_i if sc.K_i > 0 else float("inf")}),
            p_error_is_there(lit_src),
        ], source=lit_src))
    if {"PI", "nonlinear"} <= set(c):
        spikes = {k: sc.spike(c[k]) for k in EXPERIMENT_SPIKE_RUNS if k in c}
        adv = {k: spikes["PI"] / max(spikes[k], 1e-15) for k in spikes if k != "PI"}
        claims.append(Claim.ratio_at_least(
            EXP_SPIKES, spikes["PI"], spikes["nonlinear"], ratio=SPIKE_REDUCTION_MIN,
            labels=("PI's turnaround peak |e| [N]", "eq. 9's [N]"), source=src,
            details={"peak_plate_acceleration_m_per_s2": sc.plate_motion.peak_acceleration}))
        if {"nonlinear, filtered accelerometer", "nonlinear, parameter error"} <= set(c):
            claims.append(Claim.all_of(EXP_GIVES_BACK, [
                Claim.ratio_at_least(f"accelerometer at {sc.filtered_accelerometer_cutoff_hz:g} Hz", adv["nonlinear"],
                                     adv["nonlinear, filtered accelerometer"], ratio=DEGRADATION_MIN,
                                     labels=("advantage unfiltered", "advantage filtered"), source=src),
                Claim.ratio_at_least(f"Ĵ and b̂ {sc.parameter_error:+.0%}", adv["nonlinear"],
                                     adv["nonlinear, parameter error"], ratio=DEGRADATION_MIN,
                                     labels=("advantage exact", "advantage with the error"), source=src),
            ], source=src))
    if {"PI", "P, compliant", "PI, compliant"} <= set(c):
        rigid = {"P": (sc.rms_error(c["P, compliant"]), sc.rms_error(result)),
                 "PI": (sc.rms_error(c["PI, compliant"]), sc.rms_error(c["PI"]))}
        claims.append(Claim.all_of(EXP_RIGID, [
            Claim.within(f"{k}: RMS force error, compliant against kinematic", a, b, rtol=RIGID_LIMIT_RTOL, unit="N",
                         of="the kinematic link's", source=f"{SOURCE}, §3 and Fig. 1") for k, (a, b) in rigid.items()
        ], source=f"{SOURCE}, §3 and Fig. 1"))
    verdicts = []
    for label, mass, cancel, fc, stable in EQ9_READINGS:
        pole = eq9_reading_max_pole(eq9_reading(sc, mass, cancel, fc))
        verdicts.append(Claim.check(label, (pole < 0.0) == stable, {"max_real_pole_rad_per_s": fmt(pole)},
                                    "stable (every pole in the left half-plane)" if stable else
                                    "unstable (a right-half-plane pole)", source=src))
    claims.append(Claim.all_of(EXP_EQ9, verdicts, source=f"{SOURCE}, §4 (the kinematic assumption)"))
    return claims


EXPERIMENT_SPIKE_RUNS = ("PI", "nonlinear", "nonlinear, filtered accelerometer", "nonlinear, parameter error")
EXP_P_RAMP = "P leaves a force error on the ramps: the damping force b v/(1 + K_f) (type I)"
EXP_SPIKES = "the nonlinear law cuts the spikes where the acceleration is greatest"
EXP_GIVES_BACK = "a filtered accelerometer or a parameter error gives much of that back"
EXP_RIGID = "below the contact resonance the compliant testbed behaves as the kinematic link (P, PI)"
EXP_EQ9 = ("on the compliant contact eq. 9 fed by the tip's own sensors is stable or not by its reading "
           "(the continuous loop's poles)")

EXPERIMENT_WITNESSES = (
    Witness(EXP_P_RAMP, {"force_cutoff_hz": 0.2, "runs": []},
            "a 0.2 Hz load cell makes the P loop's time constant (0.66 s) that of a ramp: the steady halves are "
            "not steady"),
    Witness(EXP_P_RAMP, {"zeta": 1e-4, "runs": []},
            "a testbed without damping (ζ = 1e-4): b v/(1 + K_f) is as predicted, but there is no error to leave"),
    Witness(EXP_TYPE_II, {"zeta": 1e-4, "runs": ["PI"]},
            "without damping there is no ramp error for PI to remove"),
    Witness(EXP_TYPE_II, {"K_i_per_sample": False, "runs": ["PI"]},
            "K_i = 0.05 s⁻¹: an integral time of 24 s against 0.8 s ramps"),
    Witness(EXP_LITERAL, {"K_i": 0.5, "runs": ["PI, K_i per second"]},
            "K_i = 0.5 s⁻¹: an integral time of 2.4 s, no longer ≫ the 0.8 s ramps"),
    Witness(EXP_SPIKES, {"disturbance_feedback": False, "runs": ["PI", "nonlinear"]},
            "without ξ̂ the 'nonlinear' run is PI"),
    Witness(EXP_GIVES_BACK, {"filtered_accelerometer_cutoff_hz": 1000.0, "runs": list(EXPERIMENT_SPIKE_RUNS)},
            "a 1 kHz accelerometer filter is no filter at the turnarounds"),
    Witness(EXP_RIGID, {"omega_n": 20.0, "runs": ["PI", "P, compliant", "PI, compliant"]},
            "a contact resonance at 20 rad/s, inside the turnarounds' band: the contact is no longer rigid"),
    Witness(EXP_EQ9, {"zeta": 0.3, "runs": []},
            "a contact damped at ζ = 0.3 keeps the 50 Hz link reading stable (−31 rad/s)"),
)

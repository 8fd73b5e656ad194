"""The claims of the Park & Khatib 2005 scenarios, their thresholds and their witnesses.

Every threshold is a module constant with its origin; docs/scenarios/park-khatib-*.md give
the reading of the paper behind each claim and the measured numbers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np

from ...analysis.linear_models import force_loop_open_loop, loop_margins
from ...analysis.step_metrics import step_settling_time
from ...claims import Claim, Witness, fmt
from ...control import ActiveObserver, StateFeedbackLoop
from ...control.observers import SETTLING_BAND
from ...sim.result import Result
from ...spatial import log_so3, matrix_from_quat
from ._names import CONTACTS, PAPER_STIFFNESS_ESTIMATES_N_PER_M, SOURCE

if TYPE_CHECKING:  # pragma: no cover
    from ...control import ActiveObserverDesign
    from ..base import Scenario

# --- park-khatib-static -------------------------------------------------------------------
#: "the designed value (0.23 s)": a settling time within ±10 % of it is at the designed time
#: (the project's reading, stated before any run); beyond +10 % it is "longer" (§IV-B)
SETTLING_TOLERANCE = 0.10
#: decoupled: a held contact moving less than the 2 % settling band of the step (the
#: design's own criterion, control.observers.SETTLING_BAND) is not disturbed
COUPLING_BAND = SETTLING_BAND
#: recovered: a held contact back within the same 2 % band of the step ...
RECOVERED_BAND = SETTLING_BAND
#: ... over the last 50 ms of its step's window (25 samples at 500 Hz)
END_WINDOW_S = 0.05
#: "near rigid" contacts, "infinite at high contact forces" (§IV-A), read as ten times the
#: paper's low-force estimates 6000, 6000, 3000 N/m (a finite stand-in for "infinite")
NEAR_RIGID_FACTOR = 10.0

# --- park-khatib-moving -------------------------------------------------------------------
#: "maintained the contact forces" (§IV-C) read as within 10 % of the set point: the band
#: stated before the first run (the paper gives no number; Figs 8-10 are not in the scan)
MAINTAINED_BAND = 0.10
#: "greater disturbance ... when the contact started moving" (§IV-C): the largest error over
#: the turn's first half at least twice the largest over the 100 ms before the turn (a
#: disturbance that stands out of the level the step left) and larger than over its second half
START_OVER_BEFORE = 2.0
START_OVER_LATER = 1.0
#: "... due to the static friction of the contacts" (§IV-C): the largest error over the turn's
#: first half with the contacts' stiction at least 1.5 times the same run's without it
#: (μ_s = μ_d): our reading of "due to", stiction accounting for at least a third of the peak
STICTION_SHARE = 1.5
STICTION_CLAIM = "the start's greater disturbance is due to the contacts' static friction"
#: "rejecting the disturbances": after the motion each force back at its level before it,
#: to within the design's 2 % settling band of the set point
REJECTED_BAND = SETTLING_BAND
#: the windows compared: the 100 ms before the turn and the run's last 100 ms
MOVING_WINDOW_S = 0.1
#: the end effector turns by the commanded angle to within 10 % (the same reading as above)
TURN_TOLERANCE = 0.10

# --- park-khatib-nullspace ----------------------------------------------------------------
#: dynamically consistent (eq. 10): the null-space turn moves no force by more than 1 % of
#: its set point (the sensor noise, σ = 0.05 N, is 0.3 % of 15 N)
CONSISTENT_BAND = 0.01
#: the kinematic projector disturbs them: some force off by at least 10 % of its set point
DISTURBED_BAND = 0.10


def _loop_class(loop: str):
    return ActiveObserver if loop == "aob" else StateFeedbackLoop


# ==========================================================================================
class StaticClaims:
    """park-khatib-static's measurements and claims."""

    if TYPE_CHECKING:  # the scenario's fields and methods these claims read (setup.py)
        initial_force_N: float
        step_force_N: float
        settling_time_s: float
        loop: str
        force_noise_std_N: float
        stiffness_factor: tuple

        @staticmethod
        def forces(result: Result) -> dict[str, np.ndarray]: ...
        def step_times(self) -> dict[str, float]: ...
        def step_windows(self) -> dict[str, tuple[float, float]]: ...
        def estimate(self, contact: str) -> float: ...
        def design(self, contact: str, delay_samples: int | None = None) -> ActiveObserverDesign: ...
        def companions(self) -> dict[str, Scenario]: ...

    #: a shorter run: only the first contact (link 3) steps, in a 1 s window to the run's end
    #: (the run's claims are the default run's: the witnesses' own runs are a quarter as long)
    witness_base: ClassVar[dict[str, Any]] = {"stepped": ("link",), "sim.duration": 1.1}
    witnesses: ClassVar[tuple[Witness, ...]] = (
        Witness("with an exact model and R_k from differences the stepped contact settles at the designed time",
                {"force_noise_std_N": 0.5},
                "a sensor ten times noisier: R_k = σ² rises a hundredfold, the Kalman gain drops and the "
                "estimate, hence the step, lags the design's 0.23 s"),
        Witness("with an exact model the held contacts are decoupled",
                {"projector": "kinematic", "stepped": CONTACTS, "sim.duration": 3.1},
                "the kinematic projector I − J_c⁺J_c lets the posture and orientation torques accelerate the "
                "contact coordinates (eq. 10 needs N_0ᵀ); on the scenario's own schedule (every contact steps: "
                "the board's step moves the table 0.31 N, the link's alone 0.17 N)"),
        Witness("with the paper's mismatches the stepped contact settles later than designed",
                {"stiffness_factor": (1.0, 1.0, 1.0), "model_inertia_scale": 1.0},
                "without the mismatches the run is the exact model, which settles at (or before) the design"),
        Witness("the lateness comes from the stiffness mismatch meeting the sample-variance R_k, not from the "
                "cross-coupling", {"stiffness_factor": (1.0, 1.0, 1.0)},
                "with exact stiffnesses the 'stiffness mismatch alone' run has no mismatch and is not late"),
        Witness("with the paper's mismatches the other contacts are disturbed and recover",
                {"stiffness_factor": (1.0, 1.0, 1.0), "model_inertia_scale": 1.0},
                "with an exact model nothing couples the contacts: the held forces stay within 2 % of the step"),
        Witness("the force loops are stable on near-rigid contacts",
                {"stiffness_estimates_N_per_m": (60000.0, 60000.0, 30000.0)},
                "designed for the near-rigid stiffness it meets, the loop's gain ratio k/k̂ is 1, inside its "
                "gain margin (the documented reason: k/k̂ beyond 1.93 is beyond the margin)",
                expect="reproduced"),
    )

    def measure(self, result: Result) -> dict[str, dict[str, Any]]:
        """Per stepped contact: its settling time [s] (:func:`step_settling_time`, 2 % of the
        step, within its window) and, for each held contact, the peak deviation from its set
        point in the window [N] and the largest over the window's last END_WINDOW_S [N]."""
        f = self.forces(result)
        t = result.t
        out: dict[str, dict[str, Any]] = {}
        f0, f1 = self.initial_force_N, self.step_force_N
        times = self.step_times()
        for c, (ts, te) in self.step_windows().items():
            window = (t >= ts) & (t < te)
            end = window & (t >= te - END_WINDOW_S)
            held = {}
            for o in CONTACTS:
                if o == c:
                    continue
                target = f1 if o in times and times[o] < ts else f0
                held[o] = {"peak_deviation_N": float(np.max(np.abs(f[o][window] - target))),
                           "end_deviation_N": float(np.max(np.abs(f[o][end] - target)))}
            out[c] = {"settling_time_s": step_settling_time(t, f[c], ts, f0, f1, te, band=SETTLING_BAND),
                      "held": held}
        return out

    @staticmethod
    def _settling(m: dict[str, dict[str, Any]]) -> dict[str, float]:
        return {c: v["settling_time_s"] for c, v in m.items()}

    @staticmethod
    def _coupling(m: dict[str, dict[str, Any]]) -> dict[str, float]:
        return {f"{c} step → {o}": h["peak_deviation_N"] for c, v in m.items() for o, h in v["held"].items()}

    def largest_stable_stiffness(self) -> dict[str, float]:
        """Per contact, the largest true stiffness [N/m] at which the scenario's force loop
        (its Kalman estimator at the limit gain for R = σ²) is stable: its gain margin on
        the estimate k̂ times k̂ (the loop gain is proportional to the true stiffness)."""
        cls = _loop_class(self.loop)
        R = self.force_noise_std_N ** 2
        out = {}
        for c in CONTACTS:
            d = self.design(c)
            m = loop_margins(force_loop_open_loop(cls(d), d.k_s, R if R > 0 else d.noise_variance_min))
            out[c] = m.gain_margin * d.k_s if m.stable else 0.0
        return out

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        step = abs(self.step_force_N - self.initial_force_N)
        ts = self.settling_time_s
        late = ts * (1.0 + SETTLING_TOLERANCE)
        src = f"{SOURCE}, §IV-B"
        mis = self.measure(result)
        claims: list[Claim] = []
        others = self.companions()
        # the companions are copies of this scenario (dataclasses.replace)
        m = {k: cast("StaticClaims", others[k]).measure(r) for k, r in companions.items() if k in others}
        if "exact, R_k from differences" in m:
            ex = m["exact, R_k from differences"]
            settle = self._settling(ex)
            claims.append(Claim.all_of(
                "with an exact model and R_k from differences the stepped contact settles at the designed time",
                [Claim.within(c, v, ts, rtol=SETTLING_TOLERANCE, source=src, unit="s") for c, v in settle.items()],
                source=src))
            claims.append(Claim.at_most(
                "with an exact model the held contacts are decoupled", max(self._coupling(ex).values()),
                COUPLING_BAND * step, source=f"{SOURCE}, eqs 13-15", unit="N",
                what=f"every held force's peak deviation ({COUPLING_BAND:.0%} of the {step:g} N step)",
                details={"per_pair_N": self._coupling(ex)}))
        settle_mis = self._settling(mis)
        windows = {c: round(te - ts, 9) for c, (ts, te) in self.step_windows().items()}
        claims.append(Claim.all_of(
            "with the paper's mismatches the stepped contact settles later than designed",
            [Claim.at_least(c, v, late, source=src, unit="s",
                            what=f"later than {ts:g} s + {SETTLING_TOLERANCE:.0%}") for c, v in settle_mis.items()]
            # a settling time is measured within its step's window (inf while still outside the band
            # at the window's end): every one finite is every one below the longest window
            + [Claim.at_most("settles within its window", max(settle_mis.values()), max(windows.values()),
                             source=src, unit="s", what="the latest contact's settling time",
                             details={"windows_s": windows})],
            source=src))
        parts = {"stiffness mismatch alone": "late", "model-mass mismatch alone": "on time",
                 "both mismatches, R_k from differences": "on time"}
        if all(k in m for k in parts):
            cause = []
            for k, verdict in parts.items():
                worst = max(self._settling(m[k]).values())
                if verdict == "late":
                    cause.append(Claim.at_least(f"{k} (R_k {self._rk(k)}): late", worst, late, source=src, unit="s",
                                                what="the latest contact's settling time"))
                else:
                    cause.append(Claim.at_most(f"{k} (R_k {self._rk(k)}): on time", worst, late, source=src,
                                               unit="s", what="the latest contact's settling time",
                                               details={"peak_cross_coupling_N": max(self._coupling(m[k]).values())}))
            claims.append(Claim.all_of(
                "the lateness comes from the stiffness mismatch meeting the sample-variance R_k, not from the "
                "cross-coupling", cause, source=f"{src} (the paper names the cross-coupling)"))
        peak = max(self._coupling(mis).values())
        end = max(h["end_deviation_N"] for v in mis.values() for h in v["held"].values())
        claims.append(Claim.all_of("with the paper's mismatches the other contacts are disturbed and recover", [
            Claim.at_least("disturbed", peak, COUPLING_BAND * step, source=src, unit="N",
                           what=f"the largest held-force deviation (above {COUPLING_BAND:.0%} of the step)",
                           details={"per_pair_N": self._coupling(mis)}),
            Claim.at_most("recovered", end, RECOVERED_BAND * step, source=src, unit="N",
                          what=f"the largest held-force deviation over each window's last {END_WINDOW_S * 1e3:g} ms"),
        ], source=src))
        stable = self.largest_stable_stiffness()
        rigid = {c: NEAR_RIGID_FACTOR * k for c, k in zip(CONTACTS, PAPER_STIFFNESS_ESTIMATES_N_PER_M)}
        ratio = {c: stable[c] / rigid[c] for c in CONTACTS}
        worst_contact = min(ratio, key=ratio.__getitem__)  # every key is in ratio: as ratio.get
        paper = Claim.at_least(
            "the force loops are stable on near-rigid contacts", ratio[worst_contact], 1.0, source=f"{SOURCE}, §IV-A",
            what=f"the largest stable stiffness over {NEAR_RIGID_FACTOR:g} × the paper's low-force estimate (worst: {worst_contact})",
            details={"largest_stable_stiffness_N_per_m": stable, "near_rigid_N_per_m": rigid,
                     "largest_stable_over_estimate": {c: stable[c] / self.estimate(c) for c in CONTACTS}})
        over = {c: stable[c] / self.estimate(c) for c in CONTACTS}
        factor = max(self.stiffness_factor)
        claims.append(Claim.deviation(
            paper, reason=("§IV-A: the contacts were near rigid, their stiffness 'infinite at high contact forces', "
                           "with the Kalman filter designed on 6000, 6000, 3000 N/m. The designed AOB loop (3 samples "
                           f"of delay, 0.23 s) is stable only up to k/k̂ = {fmt(over['link'])} (link), "
                           f"{fmt(over['table'])} (table) and {fmt(over['board'])} (board): its gain margin on the "
                           f"estimate ({fmt(min(over.values()) / factor)} left at the scenario's {factor:g}×; the run "
                           "diverges at 3×: tests/scenarios/test_park_khatib.py::test_the_near_rigid_margin_is_the_robots). "
                           "The simulated robot is rigid; the paper's 'system stiffness' also holds the robot's and the "
                           "sensors' compliance in series, which bounds it on a rigid environment"),
            evidence="docs/scenarios/park-khatib-static.md#near-rigid-contacts"))
        return claims

    @staticmethod
    def _rk(name: str) -> str:
        return "from differences" if "differences" in name else "sample variance"


# ==========================================================================================
class MovingClaims:
    """park-khatib-moving's measurements and claims."""

    if TYPE_CHECKING:  # the scenario's fields and methods these claims read (setup.py)
        step_force_N: float
        turn_start_s: float
        turn_duration_s: float
        turn_angle_rad: float
        friction_mu_s: float
        friction_mu_d: float
        rejected_after_s: ClassVar[float]

        @staticmethod
        def forces(result: Result) -> dict[str, np.ndarray]: ...

    witness_base: ClassVar[dict[str, Any]] = {}
    _FRICTIONLESS: ClassVar[dict[str, float]] = {"friction_mu_d": 0.0, "friction_mu_s": 0.0}  # μ_d first: μ_s ≥ μ_d at each step
    witnesses: ClassVar[tuple[Witness, ...]] = (
        Witness("the forces are maintained through the motion", _FRICTIONLESS,
                "the documented reason is the friction disturbance at the motion's start: on frictionless "
                "contacts the forces stay within the band", expect="reproduced"),
        Witness("the motion's start disturbs the forces", _FRICTIONLESS,
                "without friction nothing resists the start of the sliding: the turn disturbs the forces no more "
                "than the step left them"),
        Witness(STICTION_CLAIM, {"friction_mu_s": 0.6}, expect="reproduced",
                why="a stiction three times the sliding friction: its breakaway is over 40 % of the start's "
                    "disturbance (the reading's threshold is a third)"),
        Witness("the disturbances are rejected: after the motion the forces are back at their level before it",
                {"loop": "state-feedback"},
                "without the input-error state p the loop has no integral action on the constant disturbances "
                "(the 10 % heavier model's gravity and feed-forward, the stuck friction): it loses the table"),
        Witness("the end effector turns by the commanded angle about joint 4's axis",
                {"orientation_K_P": 4.0, "orientation_K_D": 4.0},
                "an orientation servo of 2 rad/s (K_P = 4 1/s²) cannot overcome the sliding friction's torque "
                "about the axis: the turn stalls well short"),
    )

    def _windows(self, t: np.ndarray) -> dict[str, np.ndarray]:
        ts, te = self.turn_start_s, self.turn_start_s + self.turn_duration_s
        return {"before": (t >= ts - MOVING_WINDOW_S - 1e-9) & (t < ts),
                "motion": (t >= ts) & (t < te + self.rejected_after_s),
                "first_half": (t >= ts) & (t < ts + 0.5 * self.turn_duration_s),
                "second_half": (t >= ts + 0.5 * self.turn_duration_s) & (t < te),
                "end": t >= t[-1] - MOVING_WINDOW_S + 1e-9}

    def measure(self, result: Result) -> dict[str, Any]:
        """Peak force errors |f − f_d| [N] per contact and window: ``before`` (the 100 ms
        before the turn), ``motion`` (the turn and rejected_after_s after it), its
        ``first_half`` and ``second_half``, ``end`` (the run's last 100 ms); the time [s]
        after the turn's start of the peak over the motion; the end effector's turn about
        joint 4's axis [rad] and joint 4's own travel [rad] at the run's end; per contact the
        true tangential force over the normal one, |f_t|/f_n [1], at the turn's start (how near
        the stuck contact rides to its static limit μ_s)."""
        f = self.forces(result)
        t = result.t
        w = self._windows(t)
        err = {c: np.abs(f[c] - self.step_force_N) for c in CONTACTS}
        out: dict[str, Any] = {k: {c: float(err[c][sel].max()) if sel.any() else float("nan") for c in CONTACTS}
                               for k, sel in w.items()}
        tm = t[w["motion"]]
        out["peak_at_s"] = {c: float(tm[np.argmax(err[c][w["motion"]])] - self.turn_start_s) if tm.size else float("nan")
                            for c in CONTACTS}
        axis = np.asarray(result.metadata["turn_axis"], dtype=float)
        R0 = matrix_from_quat(result["quat_link6"][0])
        R1 = matrix_from_quat(result["quat_link6"][-1])
        out["end_effector_turn_rad"] = float(log_so3(R1 @ R0.T) @ axis)
        out["joint4_travel_rad"] = float(result["q"][-1, 3] - result["q"][0, 3])
        i = min(int(np.searchsorted(t, self.turn_start_s)), t.size - 1)
        load = {}
        for c in CONTACTS:
            n = np.asarray(result.metadata["normals"][c], dtype=float)
            h = result[f"h_true_{c}"][i, :3]
            f_n = float(h @ n)
            load[c] = float(np.linalg.norm(h - f_n * n) / f_n) if f_n > 0.0 else float("nan")
        out["tangential_over_normal_at_turn_start"] = load
        return out

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        m = self.measure(result)
        f_d = self.step_force_N
        src = f"{SOURCE}, §IV-C, Figs 8-10"
        worst = max(m["motion"], key=m["motion"].get)
        paper = Claim.at_most(
            "the forces are maintained through the motion", m["motion"][worst], MAINTAINED_BAND * f_d, source=src,
            unit="N", what=f"every force's largest error from the turn's start to {self.rejected_after_s:g} s after "
                           f"its end ({MAINTAINED_BAND:.0%} of {f_d:g} N; worst: {worst})",
            details={"peak_error_N": m["motion"], "peak_at_s_after_the_turn_start": m["peak_at_s"]})
        claims = [Claim.deviation(paper, reason=(
            "§IV-C: the controller 'maintained the contact forces while rejecting the disturbances' (no number; read "
            "as 10 % of f_d). The sliding's start exceeds it: the friction forces, tangential to the contacts, are "
            "outside the contact-space model of eq. 13, so they reach each unit-mass contact loop as an input "
            "disturbance (through Λ_c J_c A⁻¹ of the tangential forces, and, at the wrist, through the "
            "least-squares split of one sensor's wrench into the table and board forces, which reads the "
            "table's friction along y as board force); the AOB's p takes it up within its settling time. "
            "Frictionless, the start's disturbance is gone (the witness of 'the motion's start disturbs the "
            "forces')"),
            evidence="docs/scenarios/park-khatib-moving.md#the-forces-during-the-motion")]
        first, second, before = (max(m[k].values()) for k in ("first_half", "second_half", "before"))
        claims.append(Claim.all_of("the motion's start disturbs the forces", [
            Claim.ratio_at_least("above the level before the turn", first, before, ratio=START_OVER_BEFORE,
                                 source=src, labels=("turn's first half", "100 ms before the turn")),
            Claim.ratio_at_least("more than later in the motion", first, second, ratio=START_OVER_LATER, source=src,
                                 labels=("turn's first half", "turn's second half")),
        ], source=f"{SOURCE}, §IV-C"))
        plain = companions.get("without stiction")  # none where the contacts have no stiction: no claim
        if plain is not None:
            first_plain = max(self.measure(plain)["first_half"].values())
            load = m["tangential_over_normal_at_turn_start"]
            claims.append(Claim.deviation(Claim.ratio_at_least(
                STICTION_CLAIM, first, first_plain, ratio=STICTION_SHARE, source=f"{SOURCE}, §IV-C",
                labels=("turn's first half, with stiction", "the same without stiction (μ_s = μ_d)"),
                details={"tangential_over_normal_at_turn_start": load}), reason=(
                "§IV-C: 'when the contact started moving, greater disturbance was produced to contact forces due to "
                "the static friction of the contacts'. In our simulation the start's disturbance comes mostly from the "
                "sliding's onset itself: the friction forces rise from zero as the contacts start to slide, outside "
                "the contact-space model, and the loops meet them as a new input disturbance; the same run without "
                f"stiction (μ_s = μ_d = {self.friction_mu_d:g}) is disturbed at the start by at least 73 % as much on "
                "each of the sensor noise's seeds 0-39, and still more at the start than later in the motion. With "
                f"μ_s = {self.friction_mu_s:g} over μ_d = {self.friction_mu_d:g} the stiction adds "
                f"{(first / first_plain - 1.0) * 100:.0f} % to the start's peak here, and 3-37 % over seeds 0-39 "
                "(median 9 %; 16 % without sensor noise), never the 50 % of 'due to'. How much is set, sensitively, by "
                "the sensor noise through the loops and by the parameters; no simple cause of it was found: the stuck "
                "contacts' tangential load when the turn begins does not predict it (seeds 1 and 32 both start with "
                "every contact lightly loaded, |f_t|/f_n at most 0.13, and the stiction adds 37 % and 8 %; here "
                + ", ".join(f"{c} {v:.2f}" for c, v in load.items()) + "). A stiction three "
                "times the sliding friction (μ_s = 0.6) makes it over 40 % of the start's peak, 1.72-2.36 times the "
                "peak without stiction over seeds 0-7 (the witness)"),
                evidence="docs/scenarios/park-khatib-moving.md#stiction-over-seeds"))
        claims.append(Claim.all_of(
            "the disturbances are rejected: after the motion the forces are back at their level before it",
            [Claim.at_most(c, m["end"][c], m["before"][c] + REJECTED_BAND * f_d, source=f"{SOURCE}, §IV-C", unit="N",
                           what=f"the largest error over the run's last {MOVING_WINDOW_S * 1e3:g} ms, against the "
                                f"largest over the {MOVING_WINDOW_S * 1e3:g} ms before the turn "
                                f"({m['before'][c]:.3g} N) + {REJECTED_BAND:.0%} of {f_d:g} N")
             for c in CONTACTS], source=f"{SOURCE}, §IV-C"))
        claims.append(Claim.within(
            "the end effector turns by the commanded angle about joint 4's axis", m["end_effector_turn_rad"],
            self.turn_angle_rad, rtol=TURN_TOLERANCE, source=f"{SOURCE}, §IV-C, Figs 8-10 (c)", unit="rad",
            details={"joint4_travel_rad": m["joint4_travel_rad"]}))
        return claims


# ==========================================================================================
class NullSpaceClaims:
    """park-khatib-nullspace's measurements and claims."""

    if TYPE_CHECKING:  # the scenario's fields and methods these claims read (setup.py)
        initial_force_N: float
        turn_angle_rad: float
        turn_start_s: float
        turn_duration_s: float

        @staticmethod
        def forces(result: Result) -> dict[str, np.ndarray]: ...

    witness_base: ClassVar[dict[str, Any]] = {}
    witnesses: ClassVar[tuple[Witness, ...]] = (
        Witness("null-space motion leaves the contact forces (dynamic consistency)", {"projector": "kinematic"},
                "the kinematic projector I − J_c⁺J_c is not A⁻¹-orthogonal to the contact space: the motion's "
                "torques accelerate the contact coordinates"),
        Witness("a kinematically consistent projector disturbs them", {"turn_angle_rad": 1e-3},
                "a turn 300 times smaller has motion torques 300 times smaller: nothing for the kinematic "
                "projector to leak"),
    )

    def measure(self, result: Result) -> dict[str, Any]:
        """The peak force error [N] per contact over the run and over the turn alone, and the
        end effector's turn about joint 4's axis at the run's end [rad]."""
        f = self.forces(result)
        axis = np.asarray(result.metadata["turn_axis"], dtype=float)
        R0 = matrix_from_quat(result["quat_link6"][0])
        R1 = matrix_from_quat(result["quat_link6"][-1])
        t = result.t
        turn = (t >= self.turn_start_s) & (t <= self.turn_start_s + self.turn_duration_s)
        return {"peak_error_N": {c: float(np.max(np.abs(f[c] - self.initial_force_N))) for c in CONTACTS},
                "turn_peak_error_N": {c: float(np.max(np.abs(f[c][turn] - self.initial_force_N))) for c in CONTACTS},
                "end_effector_turn_rad": float(log_so3(R1 @ R0.T) @ axis)}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        m = self.measure(result)
        f = self.initial_force_N
        src = f"{SOURCE}, §II-B, eq. 10"
        still = companions.get("without the turn")
        if still is None:  # a run that is itself the still companion: against the set point
            moved = m["peak_error_N"]
        else:  # the motion's effect: each force against the same run's without the turn, sample by sample
            fs, fm = self.forces(still), self.forces(result)
            moved = {c: float(np.max(np.abs(fm[c] - fs[c]))) for c in CONTACTS}
        claims = [Claim.all_of("null-space motion leaves the contact forces (dynamic consistency)", [
            Claim.at_most("forces held", max(moved.values()), CONSISTENT_BAND * f, source=src, unit="N",
                          what=f"every force's largest difference from the run without the turn, over the run "
                               f"({CONSISTENT_BAND:.0%} of {f:g} N)",
                          details={"moved_by_the_turn_N": moved, "peak_error_N": m["peak_error_N"]}),
            Claim.within("the end effector turns by the commanded angle about joint 4's axis",
                         m["end_effector_turn_rad"], self.turn_angle_rad, rtol=TURN_TOLERANCE, source=src, unit="rad"),
        ], source=src)]
        kin = companions.get("kinematic projector")
        if kin is not None:
            mk = self.measure(kin)
            claims.append(Claim.at_least("a kinematically consistent projector disturbs them",
                                         max(mk["turn_peak_error_N"].values()), DISTURBED_BAND * f, source=f"{SOURCE}, §II-B",
                                         unit="N", what=f"some force's peak error during the turn ({DISTURBED_BAND:.0%} of "
                                                        f"{f:g} N)",
                                         details={"kinematic_N": mk["turn_peak_error_N"],
                                                  "dynamic_N": m["turn_peak_error_N"]}))
        return claims

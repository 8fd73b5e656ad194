"""Force-loop gain design over a range of contact stiffness and a sensor delay, with margins.

``forcecontrol design TASK --stiffness 1e3:1e5 --delay 2ms --margins gm=2,pm=45`` chooses the
gains of the task's force loop that maximise its bandwidth (or minimise its settling time)
while the loop keeps the required gain and phase margins at every stiffness of the range.

The problem. A set of free gains g = (g_1 … g_n), each searched on a box [low_i, high_i]
(log-spaced: gains are scale quantities); for each g and contact stiffness k the loop's
linear model (:func:`~forcecontrol.analysis.force_loops.force_loop_model`: the robot's
apparent mass along the normal, the contact, the sensor's delay and filter, the control
period, the actuator lag) gives the open loop L(g, k) and the closed loop T(g, k) = f/f_d.
With :func:`~forcecontrol.analysis.linear_models.loop_margins` (exact: from the loop's
polynomials),

    maximise    J(g) = min over k in [k_low, k_high] of ω_b(T(g, k))      (bandwidth)
    or minimise J(g) = max over k of t_s(T(g, k))                        (settling)
    subject to  T(g, k) stable, GM(g, k) ≥ gm, PM(g, k) ≥ pm and M_T(g, k) ≤ mt
                for every k in the range,

with ω_b the −3 dB frequency of T normalised by its static gain, M_T the peak of |T|
normalised the same way (:class:`Requirements`: without it a bandwidth search runs to a
lightly damped loop), t_s the 2 % settling time of T's step response. The worst case over a continuum of k is not a finite computation; it
is approached by an outer approximation:

1. The range is represented by a finite set K of stiffnesses (``stiffness_points``
   log-spaced points, both ends included).
2. A coarse log grid over the box (``grid`` points per gain) is evaluated on K; its best
   point starts a pattern search (compass moves on the log grid, halving the step when no
   neighbour improves, down to ``tolerance`` in log10 of each gain). Points are ordered
   feasible first (meeting every constraint on K), by the objective; infeasible ones by
   their smallest normalised margin, so that from an infeasible grid the search first
   climbs the margin, and once feasible never leaves the feasible set.
3. The result is checked on a dense set (``check_points`` log-spaced stiffnesses, then a
   bounded scalar minimisation of the normalised margin min(GM/gm, PM/pm, mt/M_T) between the
   dense points around its smallest value). If a constraint fails, every stiffness of the
   check where it does joins K and the search (2) is repeated from the grid, up to
   ``max_rounds`` times.

The reported margins are the smallest found in step 3 and ``worst_stiffness`` the k where
the normalised margin is smallest: they are guaranteed on that dense set and its
refinement, not over every real k (the margins are continuous in k away from a change in
the number of crossings, which the dense set resolves at its spacing).

The design is then verified in simulation (:func:`verify`): the task is run with the gains
at both ends of the range and at its geometric mean, at the delay; each run must complete
(no divergence, no safety stop) and settle at the desired force.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ._validation import positive
from .errors import ConfigError

#: what a loop function gives: the force loop's model at gains (name → value) and stiffness [N/m]
LoopFunction = Callable[[Mapping[str, float], float], Any]

OBJECTIVES = ("bandwidth", "settling")


@dataclass(frozen=True)
class Requirements:
    """What every stiffness of the range must keep: gain_margin [1] (≥ 1; 2 is 6 dB),
    phase_margin_deg [deg] (0 ≤ pm < 90), and peak [1], the largest resonance peak M_T of
    the closed loop normalised by its static gain (≥ 1; inf: no bound). Margins alone let a
    bandwidth search run to a lightly damped loop whose margins at the loop's break point
    stay large (an impedance with little damping: its resonance lies inside the loop, not at
    the break); M_T ≤ 1.5 (3.5 dB) lies in the range commonly recommended for the peak of a
    closed loop's complementary sensitivity (about 1.2 to 2)."""

    gain_margin: float = 2.0
    phase_margin_deg: float = 45.0
    peak: float = 1.5

    def __post_init__(self) -> None:
        gm, pm, mt = self.gain_margin, self.phase_margin_deg, self.peak
        if not isinstance(gm, (int, float)) or isinstance(gm, bool) or not math.isfinite(gm) or gm < 1.0:
            raise ConfigError(f"margins.gm: expected a gain margin >= 1 (a factor, 2 = 6 dB), got {gm!r}")
        if not isinstance(pm, (int, float)) or isinstance(pm, bool) or not math.isfinite(pm) or not 0.0 <= pm < 90.0:
            raise ConfigError(f"margins.pm: expected a phase margin in degrees in [0, 90), got {pm!r}")
        if not isinstance(mt, (int, float)) or isinstance(mt, bool) or math.isnan(mt) or mt < 1.0:
            raise ConfigError(f"margins.mt: expected a resonance peak >= 1 (a factor; inf: no bound), got {mt!r}")

    def normalised(self, gain_margin: float, phase_margin_deg: float, peak: float = 1.0) -> float:
        """min(GM/gm, PM/pm, mt/M_T) (a PM requirement of 0 counts as met at any PM ≥ 0):
        ≥ 1 where every requirement is met."""
        g = gain_margin / self.gain_margin
        if self.phase_margin_deg == 0.0:
            p = math.inf if phase_margin_deg >= 0.0 else -math.inf
        else:
            p = phase_margin_deg / self.phase_margin_deg
        m = self.peak / peak if math.isfinite(peak) and peak > 0 else -math.inf
        return min(g, p, m)


@dataclass(frozen=True)
class GainRange:
    """A free gain ``name`` (a keyword of the task's controller) searched on [low, high]
    (log-spaced; both > 0, in the gain's own unit)."""

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        positive(self.low, f"gains.{self.name}.low")
        positive(self.high, f"gains.{self.name}.high")
        if not self.low < self.high:
            raise ConfigError(f"gains.{self.name}: expected low < high, got {self.low!r}:{self.high!r}")


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_range(text: str, what: str) -> tuple[float, float]:
    """``"LOW:HIGH"`` → (low, high), both finite and > 0, low < high (a single value gives
    (v, v)); ``what`` names the option in errors."""
    parts = str(text).split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (1, 2) or not all(math.isfinite(v) and v > 0 for v in values):
        raise ConfigError(f"{what}: expected LOW:HIGH (two numbers > 0) or one number > 0, got {text!r}")
    low, high = values[0], values[-1]
    if high < low:
        raise ConfigError(f"{what}: expected LOW <= HIGH, got {text!r}")
    return low, high


_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}


#: the longest sensor delay a design takes [control periods]: each period is a state of the
#: loop's model (2 s at 1 kHz would be 2000, minutes per design)
MAX_DELAY_PERIODS = 200


def parse_delay(text: str) -> float:
    """``"2ms"``, ``"0.002"``, ``"0.002s"``, ``"500us"`` → seconds (≥ 0)."""
    m = re.fullmatch(rf"\s*({_NUMBER})\s*(s|ms|us|µs)?\s*", str(text))
    if not m:
        raise ConfigError(f"--delay: expected a delay such as 2ms, 0.002 or 0.002s, got {text!r}")
    value = float(m.group(1)) * _UNITS[m.group(2) or "s"]
    if not math.isfinite(value) or value < 0.0:
        raise ConfigError(f"--delay: expected a delay >= 0, got {text!r}")
    return value


def parse_margins(text: str) -> Requirements:
    """``"gm=2,pm=45,mt=1.3"`` (any may be left out: its default stays) →
    :class:`Requirements`. ``gm`` and ``mt`` may be given in dB with a ``dB`` suffix
    (``gm=6dB``); ``mt=inf`` lifts the peak bound."""
    values: dict[str, float] = {}
    for item in filter(None, (s.strip() for s in str(text).split(","))):
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        if not sep or key not in ("gm", "pm", "mt"):
            raise ConfigError(f"--margins: expected gm=FACTOR, pm=DEGREES and/or mt=PEAK separated by commas, got {text!r}")
        value = value.strip()
        scale_db = key in ("gm", "mt") and value.lower().endswith("db")
        try:
            number = float(value[:-2] if scale_db else value)
        except ValueError:
            raise ConfigError(f"--margins: {key}: expected a number, got {value!r}") from None
        values[key] = 10.0 ** (number / 20.0) if scale_db else number
    r = Requirements()
    return Requirements(gain_margin=values.get("gm", r.gain_margin), phase_margin_deg=values.get("pm", r.phase_margin_deg),
                        peak=values.get("mt", r.peak))


def parse_gain(text: str) -> GainRange:
    """``"NAME=LOW:HIGH"`` → :class:`GainRange`."""
    name, sep, rest = str(text).partition("=")
    name = name.strip()
    if not sep or not name.isidentifier():
        raise ConfigError(f"--gain: expected NAME=LOW:HIGH (a gain of the controller and its search range), got {text!r}")
    low, high = parse_range(rest, f"--gain {name}")
    return GainRange(name, low, high)


# -- the closed loop's figures of merit ------------------------------------------------------
def _frequencies(T: Any) -> np.ndarray:
    dt = T.dt if T.dt not in (None, 0, True) else None
    poles = np.abs(np.asarray(T.poles(), dtype=complex))
    if dt:
        top = math.pi / float(dt) * (1.0 - 1e-9)  # Nyquist, rounded inside
        return np.logspace(math.log10(top) - 6.0, math.log10(top), 1200)
    finite = poles[np.isfinite(poles) & (poles > 0)]
    hi = 100.0 * (finite.max() if finite.size else 1.0)
    return np.logspace(math.log10(hi) - 8.0, math.log10(hi), 1600)


def frequency_magnitude(T: Any, omega: np.ndarray) -> np.ndarray:
    """|T| at the frequencies omega [rad/s] (s = jω, or z = e^{jωT_s}), from a state-space
    realisation by one batched solve: ``C (xI − A)⁻¹ B + D``."""
    import control as ct

    sys = T if isinstance(T, ct.StateSpace) else ct.ss(T)
    A, B, C, D = (np.asarray(getattr(sys, m), dtype=float) for m in ("A", "B", "C", "D"))
    dt = sys.dt if sys.isdtime(strict=True) else None
    x = np.exp(1j * omega * float(dt)) if dt else 1j * omega
    if A.size == 0:
        return np.full(omega.shape, abs(float(D[0, 0])))
    n = A.shape[0]
    M = x[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
    solved = np.linalg.solve(M, np.broadcast_to(B[None, :, :].astype(complex), (x.size, n, 1)))
    H = (C[None, :, :] @ solved)[:, 0, 0] + D[0, 0]
    return np.abs(H)


def static_gain(T: Any) -> float:
    """|T(0)| (|T(1)| in discrete time)."""
    import control as ct

    return abs(complex(np.asarray(ct.evalfr(T, 1.0 if T.isdtime(strict=True) else 0.0)).reshape(-1)[0]))


def closed_loop_response(T: Any) -> tuple[float, float]:
    """(bandwidth [rad/s], peak [1]) of T normalised by its static gain T(0) (T(1) in
    discrete time), on a log grid (1200 points over 6 decades below Nyquist, or 1600 over 8
    decades below 100× the largest pole): the bandwidth the lowest ω where |T(jω)/T(0)|
    falls below 1/√2 (interpolated log-linearly; Nyquist where it never does in discrete
    time), the peak max |T(jω)/T(0)| (the resonance peak M_T; 1 for a response that never
    rises). (nan, nan) where T(0) = 0."""
    omega = _frequencies(T)
    static = static_gain(T)
    if not static > 0.0 or not math.isfinite(static):
        return math.nan, math.nan
    ratio = frequency_magnitude(T, omega) / static
    peak = float(max(1.0, np.max(ratio)))
    below = np.nonzero(ratio < 1.0 / math.sqrt(2.0))[0]
    if below.size == 0:
        return float(omega[-1]), peak
    i = int(below[0])
    if i == 0:
        return float(omega[0]), peak
    a, b = math.log10(ratio[i - 1]), math.log10(ratio[i])
    target = math.log10(1.0 / math.sqrt(2.0))
    w = (target - a) / (b - a) if b != a else 0.0
    lo, hi = math.log10(omega[i - 1]), math.log10(omega[i])
    return float(10.0 ** (lo + w * (hi - lo))), peak


def closed_loop_bandwidth(T: Any) -> float:
    """The −3 dB bandwidth [rad/s] of :func:`closed_loop_response`."""
    return closed_loop_response(T)[0]


def settling_time(T: Any, band: float = 0.02) -> float:
    """The 2 % settling time [s] of T's unit step response (normalised by its final value),
    from control.step_info; inf where the response does not settle within the horizon."""
    import control as ct

    info = ct.step_info(T, SettlingTimeThreshold=band)
    value = float(info["SettlingTime"])
    return value if math.isfinite(value) else math.inf


# -- one point of the search -----------------------------------------------------------------
@dataclass(frozen=True)
class StiffnessPoint:
    """The loop at one stiffness: stable (closed loop), gain_margin [1], phase_margin_deg
    [deg], bandwidth_rad_per_s, settling_time_s (nan where not computed)."""

    stiffness: float
    stable: bool
    gain_margin: float
    phase_margin_deg: float
    bandwidth_rad_per_s: float
    peak: float = math.nan
    settling_time_s: float = math.nan

    def normalised(self, requirements: Requirements) -> float:
        """:meth:`Requirements.normalised` here (−inf where the closed loop is unstable)."""
        return requirements.normalised(self.gain_margin, self.phase_margin_deg, self.peak) if self.stable else -math.inf

    def as_dict(self) -> dict[str, Any]:
        return {"stiffness_N_per_m": self.stiffness, "stable": self.stable, "gain_margin": self.gain_margin,
                "phase_margin_deg": self.phase_margin_deg, "bandwidth_rad_per_s": self.bandwidth_rad_per_s,
                "peak": self.peak, "settling_time_s": self.settling_time_s}


def evaluate_stiffness(loop_at: LoopFunction, gains: Mapping[str, float], k: float, objective: str) -> StiffnessPoint:
    """The loop's margins and figure of merit at gains and stiffness k [N/m]."""
    model = loop_at(gains, k)
    m = model.margins()
    if not m.stable:
        return StiffnessPoint(k, False, math.nan, math.nan, math.nan)
    bandwidth, peak = closed_loop_response(model.closed_loop)
    settle = settling_time(model.closed_loop) if objective == "settling" else math.nan
    return StiffnessPoint(k, True, float(m.gain_margin), float(m.phase_margin_deg), bandwidth, peak, settle)


@dataclass(frozen=True)
class Evaluation:
    """Gains evaluated on a set of stiffnesses: feasible when every point is stable and
    meets the margins; objective J (higher is better: the worst bandwidth, or minus the
    worst settling time); margin: the smallest normalised margin (< 1 where violated, −inf
    where unstable)."""

    gains: dict[str, float]
    points: tuple[StiffnessPoint, ...]
    feasible: bool
    objective: float
    margin: float


def evaluate(loop_at: LoopFunction, gains: Mapping[str, float], stiffnesses: Sequence[float],
             requirements: Requirements, objective: str = "bandwidth") -> Evaluation:
    """:class:`Evaluation` of ``gains`` on ``stiffnesses`` [N/m]."""
    points = []
    margin = math.inf
    for k in stiffnesses:
        p = evaluate_stiffness(loop_at, gains, k, objective)
        points.append(p)
        margin = min(margin, p.normalised(requirements))
        if margin < 1.0:
            break  # infeasible: the rest cannot make it feasible
    feasible = margin >= 1.0
    if not feasible:
        return Evaluation(dict(gains), tuple(points), False, -math.inf, margin)
    if objective == "bandwidth":
        value = min(p.bandwidth_rad_per_s for p in points)
    else:
        value = -max(p.settling_time_s for p in points)
    return Evaluation(dict(gains), tuple(points), True, float(value), margin)


# -- the search ------------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignSettings:
    """grid: points per gain of the coarse grid; tolerance: the pattern search's last step in
    log10 of a gain; stiffness_points: the stiffnesses the search evaluates on (log-spaced,
    ends included); check_points: the dense check's; max_rounds: how often a stiffness
    failing the check is added and the search repeated."""

    grid: int = 9
    tolerance: float = 0.005
    stiffness_points: int = 7
    check_points: int = 41
    max_rounds: int = 3

    def __post_init__(self) -> None:
        for name in ("grid", "stiffness_points", "check_points", "max_rounds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if name == "max_rounds" else 2):
                raise ConfigError(f"design.{name}: expected a whole number >= {1 if name == 'max_rounds' else 2}, got {v!r}")
        positive(self.tolerance, "design.tolerance")


@dataclass
class Design:
    """The design's outcome (module docstring): gains (name → value; None where nothing
    meets the margins on the search set), the margins guaranteed on the check set
    (gain_margin, phase_margin_deg: the smallest), worst_stiffness [N/m] (where the
    normalised margin is smallest), the objective's worst-case value (bandwidth_rad_per_s,
    settling_time_s), the largest closed-loop peak (peak), the check set's points (for the figure), and how many loop
    evaluations it took."""

    ranges: tuple[GainRange, ...]
    stiffness_range: tuple[float, float]
    requirements: Requirements
    objective: str
    gains: dict[str, float] | None
    gain_margin: float = math.nan
    phase_margin_deg: float = math.nan
    worst_stiffness: float = math.nan
    bandwidth_rad_per_s: float = math.nan
    settling_time_s: float = math.nan
    peak: float = math.nan
    check: tuple[StiffnessPoint, ...] = ()
    evaluations: int = 0
    rounds: int = 0
    best_infeasible: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return self.gains is not None

    def as_dict(self) -> dict[str, Any]:
        return {
            "feasible": self.feasible, "objective": self.objective, "gains": self.gains,
            "ranges": {r.name: [r.low, r.high] for r in self.ranges},
            "stiffness_range_N_per_m": list(self.stiffness_range),
            "required": {"gain_margin": self.requirements.gain_margin,
                         "phase_margin_deg": self.requirements.phase_margin_deg, "peak": self.requirements.peak},
            "guaranteed": {"gain_margin": self.gain_margin, "phase_margin_deg": self.phase_margin_deg, "peak": self.peak,
                           "worst_stiffness_N_per_m": self.worst_stiffness,
                           "bandwidth_rad_per_s": self.bandwidth_rad_per_s, "settling_time_s": self.settling_time_s},
            "check": [p.as_dict() for p in self.check], "evaluations": self.evaluations, "rounds": self.rounds,
            "best_infeasible": self.best_infeasible, "notes": list(self.notes),
        }


def log_points(low: float, high: float, n: int) -> list[float]:
    """n log-spaced values from low to high, ends exact (one value where low == high)."""
    if low == high:
        return [float(low)]
    values = list(np.logspace(math.log10(low), math.log10(high), n))
    values[0], values[-1] = float(low), float(high)
    return [float(v) for v in values]


class _Counter:
    def __init__(self, loop_at: LoopFunction) -> None:
        self.loop_at, self.count = loop_at, 0

    def __call__(self, gains: Mapping[str, float], k: float) -> Any:
        self.count += 1
        return self.loop_at(gains, k)


def _better(a: Evaluation, b: Evaluation | None) -> bool:
    """a improves on b: feasible over infeasible, then objective, then margin."""
    if b is None:
        return True
    if a.feasible != b.feasible:
        return a.feasible
    if a.feasible:
        return a.objective > b.objective + 1e-12 * abs(b.objective)
    return a.margin > b.margin


def _search(loop_at: LoopFunction, ranges: Sequence[GainRange], stiffnesses: Sequence[float],
            requirements: Requirements, objective: str, settings: DesignSettings) -> tuple[Evaluation | None, Evaluation | None]:
    """The coarse grid, then a compass search from its best feasible point: (best feasible,
    best infeasible by margin)."""
    lows = np.array([math.log10(r.low) for r in ranges])
    highs = np.array([math.log10(r.high) for r in ranges])
    axes = [np.linspace(lo, hi, settings.grid) for lo, hi in zip(lows, highs)]
    cache: dict[tuple, Evaluation] = {}

    def at(x: np.ndarray) -> Evaluation:
        x = np.clip(x, lows, highs)
        key = tuple(np.round(x, 9))
        if key not in cache:
            gains = {r.name: float(10.0 ** v) for r, v in zip(ranges, x)}
            cache[key] = evaluate(loop_at, gains, stiffnesses, requirements, objective)
        return cache[key]

    best: Evaluation | None = None  # feasible first, then by objective; infeasible by margin
    best_x = None
    for x in np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(ranges), -1).T:
        e = at(x)
        if _better(e, best):
            best, best_x = e, x
    assert best is not None and best_x is not None
    step = (highs - lows) / max(settings.grid - 1, 1)
    x = np.asarray(best_x, dtype=float)
    while np.max(step) > settings.tolerance:  # from an infeasible start it climbs the margin first
        moved = False
        for i in range(len(ranges)):
            for sign in (1.0, -1.0):
                y = x.copy()
                y[i] += sign * step[i]
                e = at(y)
                if _better(e, best):
                    best, x, moved = e, np.clip(y, lows, highs), True
        if not moved:
            step = step / 2.0
    return (best, None) if best.feasible else (None, best)


def _check(loop_at: LoopFunction, gains: Mapping[str, float], stiffness_range: tuple[float, float],
           requirements: Requirements, objective: str, settings: DesignSettings
           ) -> tuple[list[StiffnessPoint], float, float, list[float]]:
    """The dense check (module docstring, 3): the points, the worst normalised margin, the
    stiffness where it is (refined by a bounded minimisation between dense points), and every
    stiffness of the check where the margins are violated."""
    from scipy.optimize import minimize_scalar

    ks = log_points(*stiffness_range, settings.check_points)
    points = [evaluate_stiffness(loop_at, gains, k, objective) for k in ks]

    values = [p.normalised(requirements) for p in points]
    i = int(np.argmin(values))
    worst_k, worst = ks[i], values[i]
    if len(ks) > 1 and math.isfinite(worst):
        lo, hi = math.log10(ks[max(i - 1, 0)]), math.log10(ks[min(i + 1, len(ks) - 1)])

        def f(u: float) -> float:
            p = evaluate_stiffness(loop_at, gains, 10.0 ** u, objective)
            v = p.normalised(requirements)
            return v if math.isfinite(v) else -1e300

        r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
        if r.fun < worst:
            worst_k, worst = float(10.0 ** r.x), float(r.fun)
            points.append(evaluate_stiffness(loop_at, gains, worst_k, objective))
            points.sort(key=lambda p: p.stiffness)
    violated = sorted({p.stiffness for p in points if p.normalised(requirements) < 1.0} | ({worst_k} if worst < 1.0 else set()))
    return points, worst, worst_k, violated


def design_gains(loop_at: LoopFunction, ranges: Sequence[GainRange], stiffness_range: tuple[float, float],
                 requirements: Requirements = Requirements(), objective: str = "bandwidth",
                 settings: DesignSettings = DesignSettings()) -> Design:
    """The design of the module docstring. loop_at(gains, k) → a
    :class:`~forcecontrol.analysis.force_loops.ForceLoopModel` (``margins()``, ``closed_loop``)."""
    if objective not in OBJECTIVES:
        raise ConfigError(f"--objective: expected one of {list(OBJECTIVES)}, got {objective!r}")
    if not ranges:
        raise ConfigError("--gain: expected at least one free gain NAME=LOW:HIGH, got none")
    names = [r.name for r in ranges]
    if len(set(names)) != len(names):
        raise ConfigError(f"--gain: expected each gain once, got {names}")
    low, high = float(stiffness_range[0]), float(stiffness_range[1])
    positive(low, "--stiffness")
    if high < low:
        raise ConfigError(f"--stiffness: expected LOW <= HIGH, got {low!r}:{high!r}")
    counter = _Counter(loop_at)
    stiffnesses = log_points(low, high, settings.stiffness_points)
    result = Design(tuple(ranges), (low, high), requirements, objective, None)
    for round_ in range(1, settings.max_rounds + 1):
        result.rounds = round_
        best, best_infeasible = _search(counter, ranges, stiffnesses, requirements, objective, settings)
        if best is None:
            if best_infeasible is not None:
                result.best_infeasible = {"gains": best_infeasible.gains, "normalised_margin": best_infeasible.margin,
                                          "points": [p.as_dict() for p in best_infeasible.points]}
            result.notes.append("no point of the box keeps the margins at every stiffness of the search set")
            break
        points, worst, worst_k, violated = _check(counter, best.gains, (low, high), requirements, objective, settings)
        if worst >= 1.0:
            stable = [p for p in points if p.stable]
            result.gains = best.gains
            result.gain_margin = min(p.gain_margin for p in stable)
            result.phase_margin_deg = min(p.phase_margin_deg for p in stable)
            result.worst_stiffness = worst_k
            result.bandwidth_rad_per_s = min(p.bandwidth_rad_per_s for p in stable)
            result.peak = max(p.peak for p in stable)
            if objective == "settling":
                result.settling_time_s = max(p.settling_time_s for p in stable)
            result.check = tuple(points)
            break
        result.notes.append(f"round {round_}: the dense check found the margins violated at {len(violated)} "
                            f"stiffnesses (worst: k = {worst_k:.4g} N/m, normalised margin {worst:.3g}); they join the "
                            f"search set")
        stiffnesses = sorted(set(stiffnesses) | set(violated))
    else:
        result.notes.append(f"the dense check still failed after {settings.max_rounds} rounds")
    for r in ranges:
        if result.gains is not None:
            v = result.gains[r.name]
            if math.isclose(v, r.high, rel_tol=1e-6) or math.isclose(v, r.low, rel_tol=1e-6):
                result.notes.append(f"{r.name} = {v:.4g} lies on its search bound: widen --gain {r.name}=LOW:HIGH")
    result.evaluations = counter.count
    return result


# -- a task's force loop -----------------------------------------------------------------------
#: the gains each task controller's force loop is designed by, by default (the others keep the
#: task's values): the force loop's mass and damping (impedance, admittance, inner-loop
#: impedance), the stiffness and joint damping (compliance), the force law's K_Ap, K_Vp
#: (parallel control, dynamic compensation: f/f_d = k/(K_Ap s² + K_Vp s + k) ideally)
DESIGN_GAINS: dict[str, tuple[str, ...]] = {
    "ImpedanceControl": ("K_Mp", "K_Dp"),
    "ComplianceControl": ("K_Pp", "K_D"),
    "AdmittanceControl": ("M_p", "D_p"),
    "InnerLoopImpedance": ("M_p", "D_p"),
    "ParallelForcePosition": ("K_Ap", "K_Vp"),
}
#: the default search box of a free gain: its task value times these factors
DEFAULT_SPAN = (0.05, 20.0)


@dataclass
class TaskLoop:
    """A task's force loop as a function of its free gains and the contact stiffness, read
    off the task's own simulation set-up as ``TaskScenario.force_loop_model`` reads it
    (:func:`~forcecontrol.analysis.force_loops.setup_force_loop`: Λ_n and the robot's
    damping along the contact normal at q0, the contact's damping, the control period, the
    sensor's filter and delay, the actuators' lag and delay), at the sensor delay given (whole
    control periods); the controller built as the task builds it (its rows, its stiffness
    estimate) on one model of the robot."""

    task: Any
    delay_s: float
    axis: Any
    timing: Any
    normal: np.ndarray
    q0: np.ndarray
    model: Any
    frame: str
    rows: tuple[int, ...]
    _controllers: dict = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, task: Any, delay_s: float | None = None) -> "TaskLoop":
        """The loop of ``task`` at the sensor delay ``delay_s`` [s] (None: the task's own)."""
        from dataclasses import replace

        from .analysis.force_loops import setup_force_loop

        setup = task.build()
        frame = setup.metadata["primary"]["frame"]
        inner = task._inner_controller(frame)  # the law inside a guarded approach, the task's rows
        _, axis, timing, n, q0 = setup_force_loop(setup, controller=inner)
        assert timing.period_s is not None  # a simulation set-up's loop is discrete
        period = float(timing.period_s)
        delay = timing.sensor_delay_s if delay_s is None else float(delay_s)
        d = round(delay / period)
        if abs(d * period - delay) > 1e-9 * max(period, delay):
            raise ConfigError(f"--delay: expected a whole number of control periods ({period * 1e3:g} ms at "
                              f"{setup.control_rate_hz:g} Hz), got {delay * 1e3:g} ms")
        if d > MAX_DELAY_PERIODS:  # each period of delay is a state of the model, evaluated at every grid point
            raise ConfigError(f"--delay: expected at most {MAX_DELAY_PERIODS} control periods "
                              f"({MAX_DELAY_PERIODS * period * 1e3:g} ms at {setup.control_rate_hz:g} Hz), got {delay:g} s "
                              f"({d} periods; a number without a unit is read in seconds: 2ms for two milliseconds)")
        timing = replace(timing, sensor_delay_s=d * period)
        return cls(task, d * period, axis, timing, n, q0, inner.model, frame, tuple(inner.rows))

    def controller(self, gains: Mapping[str, float]) -> Any:
        """The task's controller with ``gains`` (name → scalar) replacing its own."""
        from .control import CATALOGUE
        from .task import _keyword_names

        key = tuple(sorted(gains.items()))
        cached = self._controllers.get(key)
        if cached is not None:
            return cached
        t = self.task
        kind = t.controller.kind
        arguments = {**t.controller.arguments(), **{k: float(v) for k, v in gains.items()}}
        if "stiffness_estimate" in _keyword_names(CATALOGUE[kind]) and arguments.get("stiffness_estimate") is None:
            arguments["stiffness_estimate"] = t.contact.estimate
        try:
            controller = CATALOGUE[kind](self.model, self.frame, task_rows=self.rows, **arguments)
        except (ConfigError, TypeError) as exc:
            raise ConfigError(f"controller.gains: {kind} with {dict(gains)}: {exc}") from None
        self._controllers.clear()  # the search moves on: one point's controller is enough
        self._controllers[key] = controller
        return controller

    def __call__(self, gains: Mapping[str, float], k: float) -> Any:
        from dataclasses import replace

        from .analysis.force_loops import force_loop_model

        axis = replace(self.axis, stiffness_N_per_m=float(k))
        return force_loop_model(self.controller(gains), axis, self.timing, direction=self.normal, q=self.q0)


def default_ranges(task: Any, given: Sequence[GainRange] = ()) -> tuple[GainRange, ...]:
    """The free gains: those given (``--gain``), else :data:`DESIGN_GAINS` of the task's
    controller on [0.05, 20] × its value in the task (a scalar; a vector or matrix gain
    must be given with --gain, which sets it as a scalar)."""
    from .control import CATALOGUE
    from .control.gains import gain_table
    from .task import _keyword_names

    kind = task.controller.kind
    if given:
        known = _keyword_names(CATALOGUE[kind])
        # the numeric gains its table lists (not the model, the frame, the sensor's name, ...)
        numeric = sorted(name for name, g in gain_table(CATALOGUE[kind]).items() if g.form and name in known)
        for r in given:
            if r.name not in numeric:
                raise ConfigError(f"--gain {r.name}: {kind} has no such gain; expected one of {numeric}")
        return tuple(given)
    if kind not in DESIGN_GAINS:
        raise ConfigError(f"controller.kind: no default free gains for {kind}; give them with --gain NAME=LOW:HIGH")
    arguments = task.controller.arguments()
    out = []
    for name in DESIGN_GAINS[kind]:
        value = arguments.get(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ConfigError(f"controller.gains.{name}: expected a scalar gain > 0 to search around, got {value!r}; "
                              f"give its range with --gain {name}=LOW:HIGH")
        out.append(GainRange(name, float(value) * DEFAULT_SPAN[0], float(value) * DEFAULT_SPAN[1]))
    return tuple(out)


# -- verification in simulation ----------------------------------------------------------------
#: a verified run's contact force varies by at most this fraction of the desired force over
#: the last SETTLE_WINDOW_S of the run (the metrics' 2 % band). Not the force's distance to
#: f_d: an indirect scheme's force is K_P k/(K_P + k) times the depth its reference was
#: placed at for the estimate, so it settles off f_d wherever k is not the estimate
SETTLE_BAND = 0.02
#: [s] the window over which a run must have settled
SETTLE_WINDOW_S = 0.2
#: the force's spread a sensor's noise of std σ adds to a steady run, in σ: a loop that holds
#: the measured force holds the true one within the noise (± 3 σ over the window's samples)
NOISE_SPREAD = 6.0


@dataclass(frozen=True)
class VerifiedRun:
    """The task run with the designed gains at one stiffness [N/m]: completed (no
    divergence, no safety stop), settled (in contact at the end, the force within
    :data:`SETTLE_BAND` of f_d, plus :data:`NOISE_SPREAD` times the sensor's noise std, peak to peak
    over the last :data:`SETTLE_WINDOW_S`), the
    metrics, the force record (t [s], f [N] along the normal) for the figure, and the error
    if any."""

    stiffness: float
    completed: bool
    settled: bool
    metrics: dict[str, Any]
    t: np.ndarray
    f: np.ndarray
    error: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"stiffness_N_per_m": self.stiffness, "completed": self.completed, "settled": self.settled,
                "metrics": self.metrics, "error": self.error}


def verification_stiffnesses(low: float, high: float) -> list[float]:
    """Both ends of the range and their geometric mean (one value where low == high)."""
    return sorted({low, math.sqrt(low * high), high})


def verify(task: Any, gains: Mapping[str, float], stiffnesses: Sequence[float], delay_s: float) -> list[VerifiedRun]:
    """The task run with ``gains`` at each stiffness [N/m] and the sensor delay ``delay_s``
    [s], its design estimate kept (an indirect scheme's depth does not follow the true k)."""
    from .analysis.metrics import normal_force
    from .errors import ForceControlError, SimulationDiverged
    from .task import with_overrides

    out = []
    for k in stiffnesses:
        overrides: dict[str, Any] = {f"controller.gains.{name}": float(v) for name, v in gains.items()}
        overrides.update({"contact.stiffness": float(k), "contact.stiffness_estimate": task.contact.estimate,
                          "sensor.delay_s": float(delay_s)})
        try:
            result = with_overrides(task, overrides).simulate()
        except (SimulationDiverged, ForceControlError) as exc:  # a divergence, a controller that fails
            if isinstance(exc, ConfigError):
                raise
            out.append(VerifiedRun(float(k), False, False, {}, np.zeros(0), np.zeros(0), str(exc)))
            continue
        metrics = result.metrics()
        primary = result.metadata["primary"]
        f = normal_force(result[f"h_true_{primary['contact']}"], np.asarray(primary["normal"]))
        target = float(primary["desired_force_N"])
        completed = result.stop is None
        tail = f[result.t >= result.t[-1] - SETTLE_WINDOW_S]
        band = SETTLE_BAND * abs(target) + NOISE_SPREAD * float(task.sensor.noise_std_N)
        settled = completed and bool(tail.size) and float(tail.min()) > 0.0 and float(tail.max() - tail.min()) <= band
        out.append(VerifiedRun(float(k), completed, bool(settled), metrics, result.t, f,
                               "" if completed else f"stopped: {result.stop}"))
    return out


# -- the figure --------------------------------------------------------------------------------
def design_figure(design: Design, loop_at: LoopFunction | None, runs: Sequence[VerifiedRun], path: Any,
                  title: str = "") -> Any:
    """Margins against stiffness (the check set; the required margins dashed; the worst
    stiffness marked), the model's closed-loop step responses at the ends of the range, and
    the verification's simulated force records."""
    import control as ct
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis.plots import tight_layout

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    stable = [p for p in design.check if p.stable]
    ks = [p.stiffness for p in stable]
    ax = axes[0, 0]
    ax.semilogx(ks, [20 * math.log10(p.gain_margin) if math.isfinite(p.gain_margin) else np.nan for p in stable],
                "o-", ms=3)
    ax.axhline(20 * math.log10(design.requirements.gain_margin), ls="--", color="k", lw=1, label="required")
    ax.set(xlabel="contact stiffness k [N/m]", ylabel="gain margin [dB]", title="gain margin against stiffness")
    ax = axes[0, 1]
    ax.semilogx(ks, [p.phase_margin_deg for p in stable], "o-", ms=3, color="C1")
    ax.axhline(design.requirements.phase_margin_deg, ls="--", color="k", lw=1, label="required")
    ax.set(xlabel="contact stiffness k [N/m]", ylabel="phase margin [deg]", title="phase margin against stiffness")
    for a in axes[0]:
        if math.isfinite(design.worst_stiffness):
            a.axvline(design.worst_stiffness, color="C3", lw=1, label=f"worst k = {design.worst_stiffness:.4g} N/m")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    ax = axes[1, 0]
    horizon = max((float(r.t[-1]) for r in runs if r.t.size), default=None)
    if loop_at is not None and design.gains is not None:
        for k in sorted(set(design.stiffness_range)):
            T = loop_at(design.gains, k).closed_loop
            response = ct.step_response(T, horizon)
            y = np.asarray(response.outputs).reshape(-1)
            final = float(np.real(np.asarray(ct.dcgain(T))))
            ax.plot(response.time, y / final if final else y, label=f"model, k = {k:.4g} N/m")
    ax.set(xlabel="t [s]", ylabel="f / f(∞)", title="model: closed-loop step response at the ends")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax = axes[1, 1]
    for r in runs:
        if r.t.size:
            ax.plot(r.t, r.f, label=f"k = {r.stiffness:.4g} N/m ({'settled' if r.settled else 'NOT settled'})")
    ax.set(xlabel="t [s]", ylabel="contact force along n [N]", title="simulation: the task with the design")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    tight_layout(fig)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- a task's design, end to end ---------------------------------------------------------------
@dataclass
class TaskDesign:
    """``forcecontrol design``'s outcome for a task: the design, the delay [s] it holds for,
    the verification runs, and the gains as a task file's controller section."""

    name: str
    kind: str
    delay_s: float
    design: Design
    runs: list[VerifiedRun]
    loop: TaskLoop

    @property
    def verified(self) -> bool:
        """Every verification run completed and settled (no runs: not verified)."""
        return bool(self.runs) and all(r.settled for r in self.runs)

    def snippet(self) -> str:
        """The controller section with the designed gains, YAML to paste into the task file."""
        import yaml

        from ._io import plain
        from .scenarios.base import _as_data
        from .task import ControllerSection

        section = self.loop.task.controller
        given, default = _as_data(section.gains), _as_data(ControllerSection(kind=section.kind).gains)
        gains = {k: v for k, v in given.items() if v is not None and v != default.get(k)}  # the task's own
        gains.update({k: float(f"{v:.4g}") for k, v in (self.design.gains or {}).items()})
        return yaml.safe_dump(plain({"controller": {"kind": self.kind, "gains": gains}}), default_flow_style=False,
                              sort_keys=False)

    def as_dict(self, artifacts: Mapping[str, str] | None = None) -> dict[str, Any]:
        return {"task": self.name, "controller": self.kind, "delay_s": self.delay_s, **self.design.as_dict(),
                "verified": self.verified, "verification": [r.as_dict() for r in self.runs],
                "snippet": self.snippet() if self.design.feasible else None, "artifacts": dict(artifacts or {})}


def design_task(task: Any, *, stiffness: tuple[float, float] | None = None, delay_s: float | None = None,
                requirements: Requirements = Requirements(), gains: Sequence[GainRange] = (),
                objective: str = "bandwidth", settings: DesignSettings = DesignSettings(),
                verify_runs: bool = True) -> TaskDesign:
    """The design of ``task``'s force loop (module docstring): over ``stiffness`` [N/m]
    (default: the task's contact range, or its one stiffness), at the sensor delay
    ``delay_s`` [s] (default: the task's), for ``requirements``, searching ``gains`` (default
    :func:`default_ranges`); verified in simulation at the ends of the range and its
    geometric mean unless ``verify_runs`` is False."""
    ks = task.contact.stiffness_range
    low, high = (ks[0], ks[-1]) if stiffness is None else (float(stiffness[0]), float(stiffness[1]))
    loop = TaskLoop.of(task, delay_s)
    ranges = default_ranges(task, gains)
    design = design_gains(loop, ranges, (low, high), requirements, objective, settings)
    runs = verify(task, design.gains, verification_stiffnesses(low, high), loop.delay_s) \
        if verify_runs and design.gains is not None else []
    return TaskDesign(task.name, task.controller.kind, loop.delay_s, design, runs, loop)


def write_outputs(result: TaskDesign, directory: Any) -> dict[str, str]:
    """design.json and design.png under ``directory`` (a fresh one: nothing overwritten)."""
    from pathlib import Path

    from ._io import to_json

    directory = Path(directory)
    figure = design_figure(result.design, result.loop if result.design.feasible else None, result.runs,
                           directory / "design.png", f"{result.name}: {result.kind}, delay {result.delay_s * 1e3:g} ms")
    artifacts = {"figure": str(figure), "json": str(directory / "design.json")}
    (directory / "design.json").write_text(to_json(result.as_dict(artifacts)) + "\n")
    return artifacts


__all__ = ["DEFAULT_SPAN", "DESIGN_GAINS", "Design", "DesignSettings", "TaskDesign", "design_task", "write_outputs", "Evaluation", "GainRange", "OBJECTIVES",
           "Requirements", "StiffnessPoint", "TaskLoop", "VerifiedRun", "closed_loop_bandwidth", "default_ranges",
           "design_figure", "design_gains", "evaluate", "log_points", "parse_delay", "parse_gain", "parse_margins",
           "parse_range", "settling_time", "verification_stiffnesses", "verify"]

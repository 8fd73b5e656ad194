"""The safety layer every controller's command passes through, and the sensor guard that
screens every reading before the control law sees it (see ``docs/safety.md``).

Per step of :meth:`Controller.step <forcecontrol.control.Controller.step>`:

1. **Sensor guard** (:meth:`SafetyLayer.screen`), before the law. A wrench reading h = [f; μ]
   (in W [N, N m]) is *rejected* when it is not finite, when ‖f‖ > ``sensor_range[0]`` or
   ‖μ‖ > ``sensor_range[1]`` (beyond what a sensor can report: implausible), or when it jumps
   from the last good reading g (taken at t_g) by more than the rate bound,

       ‖h − g‖ > jump_floor + force_rate_limit · (t − t_g).

   A rejected reading is replaced by the last good one (zeros before any good one) and the
   step is marked *bad*: ``controller.sample_ok`` is False and every integrator of the law
   skips the sample (its increment uses dt = 0). ``max_bad_samples`` consecutive bad samples
   of one sensor raise :class:`~forcecontrol.errors.SafetyStop` (libfranka stops after 20
   lost packets). An accepted reading whose force reaches the contact-force limit,
   ‖f‖ ≥ ``force_limit``, raises SafetyStop. Accelerometer readings that are not finite, or
   beyond ``accelerometer_range`` (‖a‖ > 16 g by default), are rejected and held likewise,
   and so are the joint readings q and q̇ (one sensor, ``"encoders"``: the last finite pair
   is handed to the law); at a reset they must be finite (there is nothing to hold yet: a
   SafetyStop naming the entries).
2. **Command limits** (:meth:`SafetyLayer.limit`), after the law. A non-finite torque, or one
   beyond the hard limit ``|τ_i| > H_i = min(hard_factor · τ_max,i, 1e5 N m)`` (1e5 N m where the
   model gives no effort limit: a command that no tuning explains, a singular model, a
   blown-up state), raises SafetyStop (a non-finite one as
   :class:`~forcecontrol.errors.NonFiniteCommand`, also a ControllerError). Otherwise the
   command is clipped to the effort limit ``|τ_i| ≤ τ_max,i`` and rate-limited against the
   previous command, ``|τ_i − τ_prev,i| ≤ τ̇_max,i · (t − t_prev)`` (not on the first step
   after a reset). Every clip is counted per joint and per kind.

A command clipped at the effort or rate limit marks the *next* step saturated
(``controller.saturated``): the integrating force loops hold their integrators then
(conditional integration, see each controller's docstring).

Defaults (sources in ``docs/safety.md``): effort and rate limits from the controller's own
model (``tau_limits``, ``tau_rate_limits`` when the model has them, else unlimited);
``hard_factor`` 100; ``sensor_range`` (6250 N, 400 N m), the largest calibrated range of an
ATI Omega160 (SI-2500-400); ``force_limit`` the sensor's force range; ``force_rate_limit``
1e6 N/s and ``jump_floor`` 1000 N; ``max_bad_samples`` 20.
"""

from __future__ import annotations

import dataclasses
import math
from operator import le as _le, sub as _sub
from typing import Any, Sequence

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError, NonFiniteCommand, SafetyStop, ShapeError

#: a command beyond this multiple of the effort limit is a hard breach (a safe stop); an
#: aggressive but sound tuning asks tens of times the limit from a large initial error (PD +
#: gravity on the Panda, 0.4 rad off: 42 x the wrist's 12 N m) and converges through the
#: actuators' saturation, a blown-up law asks orders of magnitude more
HARD_FACTOR = 100.0
#: the hard limit of a joint whose effort limit is not given [N m]: no joint of a serial
#: arm approaches it (the Panda's largest is 87 N m, a KUKA KR 1000 titan's ~1e4 N m)
ABSOLUTE_HARD_LIMIT = 1e5
#: (force [N], moment [N m]) range of the default sensor: ATI Omega160 SI-2500-400, its
#: largest calibrated axes (F_z 6250 N, T 400 N m)
SENSOR_RANGE = (6250.0, 400.0)
#: largest plausible change of a wrench reading [N/s] (a 0.5 m/s impact on 1e6 N/m is 5e5 N/s)
FORCE_RATE_LIMIT = 1e6
#: change of a wrench reading always accepted in one sample [N] (a damper's instant jump)
JUMP_FLOOR = 1000.0
#: the range of an accelerometer reading [m/s²]: ±16 g, the widest range of the common MEMS
#: accelerometers (e.g. Bosch BMA456, ST LIS3DH); a larger reading is rejected as a glitch
ACCELEROMETER_RANGE = 16.0 * 9.80665
#: consecutive bad samples of one sensor before a safe stop (libfranka: 20 lost packets)
MAX_BAD_SAMPLES = 20
#: orthonormality tolerance of a reference rotation R_d: max |RᵀR − I| and |det R − 1|
ROTATION_TOL = 1e-6

_INF = math.inf
_F64 = np.dtype(float)
#: the rate limit's bounds kept, one per control step seen (:meth:`SafetyLayer._rate_bound`)
_RATE_BOUNDS_KEPT = 16
_sqrt = math.sqrt
_I3_LIST = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def _limits(value: Any, n: int, field: str, model_value: Any) -> np.ndarray:
    if isinstance(value, str):
        if value != "model":
            raise ConfigError(f"{field}: expected 'model', None or (n,) positive limits, got {value!r}")
        value = model_value
    if value is None:
        return np.full(n, np.inf)
    lim = as_vector(value, n, field, allow_inf=True)
    if np.any(~(lim > 0)):
        raise ConfigError(f"{field}: expected positive limits, got {lim.tolist()}")
    return lim


class SafetyLayer:
    """Command limits and sensor guard of one controller (module docstring).

    Parameters
    ----------
    effort_limits: (n,) |τ| limits [N m]; ``"model"`` (default): the controller model's
        ``tau_limits``; None: unlimited.
    rate_limits: (n,) |τ̇| limits [N m/s]; ``"model"``: the model's ``tau_rate_limits``
        when it has them, else unlimited; None: unlimited.
    hard_factor: k > 1 of the hard limit k τ_max [–].
    force_limit: contact-force limit on ‖f‖ [N]; default the sensor's force range.
    sensor_range: (force [N], moment [N m]) range of the force sensors; readings beyond
        it are rejected.
    force_rate_limit: largest plausible rate of a reading [N/s]; jump_floor [N] the
        change always accepted (see the module docstring).
    max_bad_samples: N ≥ 1 consecutive bad samples of a sensor before a safe stop.
    accelerometer_range: ‖a‖ [m/s²] beyond which an accelerometer reading is rejected.
    enabled: False for :meth:`disabled` (no limits, no guard; a non-finite torque is
        still refused).
    """

    def __init__(
        self,
        *,
        effort_limits: str | float | Sequence[float] | None = "model",
        rate_limits: str | float | Sequence[float] | None = "model",
        hard_factor: float = HARD_FACTOR,
        force_limit: float | None = None,
        sensor_range: tuple[float, float] = SENSOR_RANGE,
        force_rate_limit: float = FORCE_RATE_LIMIT,
        jump_floor: float = JUMP_FLOOR,
        max_bad_samples: int = MAX_BAD_SAMPLES,
        accelerometer_range: float = ACCELEROMETER_RANGE,
        enabled: bool = True,
    ) -> None:
        self._effort_spec, self._rate_spec = effort_limits, rate_limits
        self.hard_factor = positive(hard_factor, "safety.hard_factor")
        if not self.hard_factor > 1.0:
            raise ConfigError(f"safety.hard_factor: expected a number > 1, got {hard_factor!r}")
        try:
            fr, mr = (float(x) for x in sensor_range)
        except (TypeError, ValueError):
            raise ConfigError(f"safety.sensor_range: expected (force [N], moment [N m]), got {sensor_range!r}") from None
        self.sensor_range = (positive(fr, "safety.sensor_range[0]"), positive(mr, "safety.sensor_range[1]"))
        self.force_limit = self.sensor_range[0] if force_limit is None else positive(force_limit, "safety.force_limit")
        self.force_rate_limit = positive(force_rate_limit, "safety.force_rate_limit")
        self.jump_floor = positive(jump_floor, "safety.jump_floor", allow_zero=True)
        if isinstance(max_bad_samples, bool) or not isinstance(max_bad_samples, (int, np.integer)) or max_bad_samples < 1:
            raise ConfigError(f"safety.max_bad_samples: expected an integer ≥ 1, got {max_bad_samples!r}")
        self.max_bad_samples = int(max_bad_samples)
        self.accelerometer_range = positive(accelerometer_range, "safety.accelerometer_range")
        self._ar2 = self.accelerometer_range ** 2
        self.enabled = bool(enabled)
        self.n = 0
        self.effort_limits = self.rate_limits = np.zeros(0)
        self._fr2, self._mr2, self._fl2 = fr * fr, mr * mr, self.force_limit ** 2
        self.reset()

    @classmethod
    def disabled(cls) -> "SafetyLayer":
        """A layer that limits nothing and screens nothing: the explicit way to turn the
        safety layer off (``report()`` says ``enabled: False``)."""
        return cls(effort_limits=None, rate_limits=None, enabled=False)

    # -- set-up ----------------------------------------------------------------------------
    def bind(self, model) -> "SafetyLayer":
        """Read the limits for ``model`` (the controller's own); returns self."""
        n = model.nq
        self.n = n
        self.effort_limits = _limits(self._effort_spec, n, "safety.effort_limits", model.tau_limits)
        self.rate_limits = _limits(self._rate_spec, n, "safety.rate_limits", getattr(model, "tau_rate_limits", None))
        self._L = self.effort_limits.tolist()
        self._R = self.rate_limits.tolist()
        self._H = [min(self.hard_factor * x, ABSOLUTE_HARD_LIMIT) if x < _INF else ABSOLUTE_HARD_LIMIT for x in self._L]
        # the fast test's bound B_i = min(τ_max,i, H_i): within it a command is neither
        # clipped nor a hard breach (H_i < τ_max,i for an effort limit above 1e5 N m)
        self._B = [min(x, h) for x, h in zip(self._L, self._H)]
        # τ̇_max,i dt for each step dt seen lately: t_k − t_{k−1} of t_k = k T takes a few values
        # a few ulps apart, so one kept bound would be formed anew about every other step
        self._rate_bounds: dict[float, list[float]] = {}
        self._rate = any(x < _INF for x in self._R)
        self._check = self.enabled
        self.reset()
        return self

    def reset(self) -> None:
        """Forget the previous command, the last good readings and the counts."""
        n = self.n
        self.clipped_effort = np.zeros(n)
        self.clipped_rate = np.zeros(n)
        self.rejected_count = np.zeros(1)
        self.rejected: dict[str, int] = {}
        self.integrator_holds = 0
        self.steps = 0
        self._prev: list[float] | None = None
        self._t_prev = -_INF
        self._good: dict[str, tuple[list[float], float, float]] = {}
        self._joints: tuple[Any, Any] | None = None  # the last finite (q, q̇) seen
        self._bad_run: dict[str, int] = {}
        self.saturated = False
        self.internals = {
            "safety.clipped_effort": self.clipped_effort,
            "safety.clipped_rate": self.clipped_rate,
            "safety.rejected": self.rejected_count,
        }

    # -- the sensor guard --------------------------------------------------------------------
    def screen(self, t: float, obs):
        """(observation, ok): the observation with every rejected reading replaced by the
        last good one, and whether every reading was good. Raises SafetyStop on a force
        beyond the force limit or on too many consecutive bad samples; ShapeError on a
        reading of the wrong shape."""
        bad: dict[str, np.ndarray] | None = None
        goods, fr2, mr2 = self._good, self._fr2, self._mr2
        try:  # the encoders: q and q̇ finite (NaN and ±inf propagate into the sum), cheaply
            joints_ok = math.isfinite(sum(obs.q.tolist()) + sum(obs.qd.tolist()))
        except (AttributeError, TypeError):
            joints_ok = False
        if not joints_ok:  # the exact test (another type, or finite entries whose sum overflowed)
            joints_ok = _joints_finite(obs)
        if joints_ok:  # copies: a caller may reuse its arrays for the next sample
            self._joints = (np.array(obs.q, dtype=float), np.array(obs.qd, dtype=float))
            if self._bad_run:
                self._bad_run.pop(_ENCODERS, None)
        else:
            if self._joints is None:  # never reset: no good reading to hold
                raise SafetyStop(t, f"sensor {_ENCODERS!r}: {_joint_fault(obs)}; no good joint reading to hold")
            self._reject(t, _ENCODERS, "joint", _joint_fault(obs), 0.0, 0.0)
        for name, w in obs.wrenches.items():
            try:  # a (6,) array of numbers, or the slow path that names the field
                v = w.tolist()
                a0, a1, a2, a3, a4, a5 = v
                f2 = a0 * a0 + a1 * a1 + a2 * a2
                m2 = a3 * a3 + a4 * a4 + a5 * a5
            except (AttributeError, ValueError, TypeError):
                v = _wrench_list(name, w)
                a0, a1, a2, a3, a4, a5 = v
                f2 = a0 * a0 + a1 * a1 + a2 * a2
                m2 = a3 * a3 + a4 * a4 + a5 * a5
            good = goods.get(name)
            ok = f2 <= fr2 and m2 <= mr2  # False for NaN and ±inf
            hn = 0.0
            if ok and good is not None:
                g, tg, gn = good
                allow = self.jump_floor + self.force_rate_limit * (t - tg)
                hn = _sqrt(f2 + m2)
                if hn + gn > allow:  # ‖h − g‖ ≤ ‖h‖ + ‖g‖: else the exact test
                    b0, b1, b2, b3, b4, b5 = g
                    d2 = ((a0 - b0) ** 2 + (a1 - b1) ** 2 + (a2 - b2) ** 2
                          + (a3 - b3) ** 2 + (a4 - b4) ** 2 + (a5 - b5) ** 2)
                    ok = d2 <= allow * allow
            if ok:
                if f2 >= self._fl2:
                    raise SafetyStop(t, f"sensor {name!r} force {_sqrt(f2):.6g} N beyond the force limit {self.force_limit:.6g} N")
                goods[name] = (v, t, hn if good is not None else _sqrt(f2 + m2))
                if self._bad_run:
                    self._bad_run.pop(name, None)
                continue
            if bad is None:
                bad = {}
            bad[name] = np.array(good[0]) if good is not None else np.zeros(6)
            self._reject(t, name, "wrench", v, f2, m2)
        accel_bad: dict[str, np.ndarray] | None = None
        accelerations = obs.accelerations
        for name, a in (accelerations.items() if accelerations else ()):
            if type(a) is not np.ndarray or a.dtype is not _F64 or a.shape != (3,):  # else asarray is a itself
                a = np.asarray(a, dtype=float)
                if a.shape != (3,):
                    raise ShapeError(f"observation.accelerations[{name!r}]: expected a (3,) acceleration [m/s²], got shape {a.shape}")
            key = f"accelerometer {name}"
            v = a.tolist()
            a2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
            if a2 <= self._ar2:  # False for NaN and ±inf
                goods[key] = (v, t, 0.0)
                if self._bad_run:
                    self._bad_run.pop(key, None)
                continue
            good = self._good.get(key)
            if accel_bad is None:
                accel_bad = {}
            accel_bad[name] = np.array(good[0]) if good is not None else np.zeros(3)
            self._reject(t, key, "acceleration", v if not math.isfinite(a2) else
                         f"|a| = {math.sqrt(a2):.6g} m/s² (range {self.accelerometer_range:.6g} m/s²)", 0.0, 0.0)
        if bad is None and accel_bad is None and joints_ok:
            return obs, True
        changes: dict[str, Any] = {}
        if not joints_ok:  # the last good q and q̇
            changes["q"], changes["qd"] = self._joints
        if bad is not None:
            changes["wrenches"] = {**obs.wrenches, **bad}
        if accel_bad is not None:
            changes["accelerations"] = {**obs.accelerations, **accel_bad}
        return dataclasses.replace(obs, **changes), False

    def _reject(self, t: float, name: str, kind: str, v: "list | str", f2: float, m2: float) -> None:
        self.rejected[name] = self.rejected.get(name, 0) + 1
        self.rejected_count[0] += 1
        run = self._bad_run.get(name, 0) + 1
        self._bad_run[name] = run
        if run >= self.max_bad_samples:
            last = v if isinstance(v, str) else _describe(v, f2, m2, self)
            raise SafetyStop(t, f"sensor {name!r}: {run} consecutive bad {kind} samples (limit {self.max_bad_samples}), last {last}")

    def sanitize(self, obs):
        """The observation with every non-finite or wrongly sized reading replaced by zeros,
        counting nothing (for ``reset``). Its joint readings must be finite: there is no good
        one to hold yet, and no zero stands for a joint position (SafetyStop naming the
        entry); they are then the last good ones."""
        if not _joints_finite(obs):
            raise SafetyStop(obs.t, f"sensor {_ENCODERS!r} at reset: {_joint_fault(obs)}; no good joint reading to hold")
        self._joints = (np.array(obs.q, dtype=float), np.array(obs.qd, dtype=float))
        w = {k: (v if np.shape(v) == (6,) and np.all(np.isfinite(v)) else np.zeros(6)) for k, v in obs.wrenches.items()}
        a = {k: (v if np.shape(v) == (3,) and np.all(np.isfinite(v)) else np.zeros(3)) for k, v in obs.accelerations.items()}
        return dataclasses.replace(obs, wrenches=w, accelerations=a)

    # -- command limits ----------------------------------------------------------------------
    def _rate_bound(self, dt: float) -> list[float]:
        """τ̇_max,i dt [N m] for each joint, kept for each of the last few dt [s] seen."""
        bound = self._rate_bounds.get(dt)
        if bound is None:
            if len(self._rate_bounds) >= _RATE_BOUNDS_KEPT:
                self._rate_bounds.clear()
            bound = self._rate_bounds[dt] = [r * dt if r < _INF else _INF for r in self._R]  # inf · 0 is NaN
        return bound

    def limit(self, t: float, tau: np.ndarray, who: str = "controller") -> np.ndarray:
        """The command after the hard check, the effort clip and the rate limit."""
        tl = tau.tolist()
        if self._check:
            prev = self._prev
            dt = t - self._t_prev
            # fast path, all in C (NaN fails every comparison): |τ_i| ≤ B_i with
            # B_i = min(τ_max,i, H_i), and |τ_i − τ_prev,i| ≤ τ̇_max,i dt; a command outside
            # takes the slow path below, which makes the same tests joint by joint. One joint:
            # the same two comparisons on its floats, without building the maps
            if len(tl) == 1 == self.n:
                x = tl[0]
                within = abs(x) <= self._B[0] and (prev is None or not self._rate or abs(x - prev[0]) <= (
                    self._rate_bounds.get(dt) or self._rate_bound(dt))[0])
            else:
                within = all(map(_le, map(abs, tl), self._B)) and (
                    prev is None or not self._rate or all(map(_le, map(abs, map(_sub, tl, prev)),
                                                              self._rate_bounds.get(dt) or self._rate_bound(dt))))
            if within:
                self._t_prev = t
                self.steps += 1
                self._prev = tl
                self.saturated = False
                return tau
        if not math.isfinite(sum(tl)):  # NaN or ±inf anywhere (or beyond 1e308)
            bad = np.flatnonzero(~np.isfinite(tau)).tolist()
            raise NonFiniteCommand(t, f"{who}: non-finite torque at t = {t:.6g} s on joints {bad}")
        self.steps += 1
        if not self._check:
            self.saturated = False
            return tau
        prev = self._prev
        dt = t - self._t_prev
        self._t_prev = t
        if prev is None:
            prev = tl
        out = list(tl)
        saturated = False
        first = self._prev is None
        for i, (x, p, L, R, H) in enumerate(zip(tl, prev, self._L, self._R, self._H)):
            if abs(x) > H:
                what = f"{self.hard_factor:g} x the effort limit {L:.6g} N m" if L < _INF else "the absolute limit for a joint without an effort limit"
                raise SafetyStop(t, f"{who}: joint {i} torque {x:.6g} N m beyond the hard limit {H:.6g} N m ({what})")
            if x > L or x < -L:
                x = L if x > 0 else -L
                self.clipped_effort[i] += 1
                saturated = True
            if not first:
                d = R * dt
                if x > p + d or x < p - d:
                    x = p + d if x > p else p - d
                    self.clipped_rate[i] += 1
                    saturated = True  # a rate clip holds the integrators too: the law's command is not applied
            out[i] = x
        self._prev = out
        self.saturated = saturated
        return np.array(out)

    # -- what happened ---------------------------------------------------------------------
    def report(self) -> dict:
        """Settings and counts, JSON-ready (None for an unlimited value)."""

        def lim(a: np.ndarray) -> list:
            return [None if not math.isfinite(x) else x for x in a.tolist()]

        return {
            "enabled": self.enabled,
            "effort_limits_Nm": lim(self.effort_limits),
            "rate_limits_Nm_per_s": lim(self.rate_limits),
            "hard_factor": self.hard_factor,
            "force_limit_N": self.force_limit,
            "sensor_range": list(self.sensor_range),
            "force_rate_limit_N_per_s": self.force_rate_limit,
            "jump_floor_N": self.jump_floor,
            "max_bad_samples": self.max_bad_samples,
            "accelerometer_range_m_per_s2": self.accelerometer_range,
            "steps": self.steps,
            "clipped_effort": [int(x) for x in self.clipped_effort],
            "clipped_rate": [int(x) for x in self.clipped_rate],
            "rejected_samples": dict(self.rejected),
            "rejected_total": int(self.rejected_count[0]),
            "integrator_holds": self.integrator_holds,
        }

    def __repr__(self) -> str:
        if not self.enabled:
            return "SafetyLayer.disabled()"
        return (f"SafetyLayer(effort_limits={self.effort_limits.tolist()}, rate_limits={self.rate_limits.tolist()}, "
                f"hard_factor={self.hard_factor}, force_limit={self.force_limit})")


def _wrench_list(name: str, w: Any) -> list:
    try:
        a = np.asarray(w, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"observation.wrenches[{name!r}]: expected a (6,) wrench [N, N m], got {w!r}") from None
    if a.shape != (6,):
        raise ShapeError(f"observation.wrenches[{name!r}]: expected a (6,) wrench [N, N m], got shape {a.shape}")
    return a.tolist()


#: the joint readings' name in the guard's counts and stops
_ENCODERS = "encoders"


def _joints_finite(obs) -> bool:
    """Whether every entry of ``obs.q`` and ``obs.qd`` is a finite number."""
    try:
        return bool(np.all(np.isfinite(np.asarray(obs.q, dtype=float))) and np.all(np.isfinite(np.asarray(obs.qd, dtype=float))))
    except (TypeError, ValueError):
        return False


def _joint_fault(obs) -> str:
    """Which joint readings of ``obs`` are not finite, by field and index."""
    parts = []
    for field in ("q", "qd"):
        value = getattr(obs, field)
        try:
            v = np.asarray(value, dtype=float).ravel()
        except (TypeError, ValueError):
            parts.append(f"observation.{field} = {value!r} not numbers")
            continue
        idx = np.flatnonzero(~np.isfinite(v)).tolist()
        if idx:
            parts.append(f"observation.{field}{idx} = {v[idx].tolist()} not finite")
    return ", ".join(parts)


def _describe(v: list, f2: float, m2: float, layer: SafetyLayer) -> str:
    if not math.isfinite(sum(v)):
        return f"reading non-finite {v}"
    if f2 or m2:
        return f"|f| = {math.sqrt(f2):.6g} N, |mu| = {math.sqrt(m2):.6g} N m (range {layer.sensor_range[0]:g} N, {layer.sensor_range[1]:g} N m; rate bound {layer.force_rate_limit:g} N/s)"
    return f"reading {v}"


def check_rotation(R: Any, field: str = "reference.R_d") -> None:
    """Raise ConfigError unless R is a (3, 3) rotation: max |RᵀR − I| ≤ ROTATION_TOL and
    |det R − 1| ≤ ROTATION_TOL (ShapeError for another shape)."""
    if type(R) is not np.ndarray or R.shape != (3, 3):
        if np.shape(R) != (3, 3):
            raise ShapeError(f"{field}: expected a (3, 3) rotation matrix, got shape {np.shape(R)}")
        R = np.asarray(R, dtype=float)
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = R.tolist()
    # the columns' Gram matrix RᵀR − I, six entries
    err = max(
        abs(a0 * a0 + b0 * b0 + c0 * c0 - 1.0), abs(a1 * a1 + b1 * b1 + c1 * c1 - 1.0), abs(a2 * a2 + b2 * b2 + c2 * c2 - 1.0),
        abs(a0 * a1 + b0 * b1 + c0 * c1), abs(a0 * a2 + b0 * b2 + c0 * c2), abs(a1 * a2 + b1 * b2 + c1 * c2),
    )
    if err != err:  # NaN
        err = _INF
    det = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    if not (err <= ROTATION_TOL and abs(det - 1.0) <= ROTATION_TOL):
        raise ConfigError(
            f"{field}: expected a rotation matrix (RᵀR = I and det R = +1 within {ROTATION_TOL:g}), "
            f"got max |RᵀR − I| = {err:.3g}, det = {det:.6g}"
        )


#: the finite-valued fields of a Reference, checked when a torque comes out non-finite
REFERENCE_FIELDS = ("p_d", "v_d", "a_d", "R_d", "w_d", "wd_d", "h_d", "hd_d", "q_d", "qd_d", "qdd_d")


def non_finite_reference_field(ref) -> str | None:
    """The first field of ``ref`` holding a non-finite value, or None."""
    for name in REFERENCE_FIELDS:
        v = getattr(ref, name, None)
        if v is not None and not np.all(np.isfinite(np.asarray(v, dtype=float))):
            return name
    return None


__all__ = [
    "FORCE_RATE_LIMIT",
    "ABSOLUTE_HARD_LIMIT",
    "HARD_FACTOR",
    "JUMP_FLOOR",
    "MAX_BAD_SAMPLES",
    "ACCELEROMETER_RANGE",
    "ROTATION_TOL",
    "SENSOR_RANGE",
    "SafetyLayer",
    "check_rotation",
    "non_finite_reference_field",
]

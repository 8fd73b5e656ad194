"""Scalar time profiles s(t) with their first and second derivatives.

One concept shared by the surface motions of :mod:`forcecontrol.environments` (the
contact-point disturbance of Ohkami et al. 1996) and the motion and wrench trajectories of
:mod:`forcecontrol.sim.trajectories`. Each profile is a frozen dataclass, so it can sit in a
scenario as data and be overridden by dotted path; calling it returns ``(s, ṡ, s̈)`` in the
unit of its own amplitude per second and per second squared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any, Tuple

import numpy as np

from ._validation import positive
from .errors import ConfigError

Sample = Tuple[float, float, float]


class Profile:
    """Base class: ``profile(t) -> (s, ṡ, s̈)``; t in seconds.

    Every numeric field must be finite; subclasses call ``super().__post_init__()``.
    """

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if isinstance(value, (int, float)) and not math.isfinite(value):
                raise ConfigError(f"{f.name}: expected a finite number, got {value!r}")

    def __call__(self, t: float) -> Sample:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class Hold(Profile):
    """s(t) = value."""

    value: float = 0.0

    def __call__(self, t: float) -> Sample:
        return (float(self.value), 0.0, 0.0)


@dataclass(frozen=True)
class Sine(Profile):
    """s(t) = offset + amplitude · sin(2π freq_hz (t − start) + phase_rad) for t ≥ start,
    held at its value at ``start`` before."""

    amplitude: float = 0.0
    freq_hz: float = 1.0
    phase_rad: float = 0.0
    offset: float = 0.0
    start: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.freq_hz, "freq_hz")

    def __call__(self, t: float) -> Sample:
        w = 2.0 * math.pi * self.freq_hz
        if t < self.start:
            return (self.offset + self.amplitude * math.sin(self.phase_rad), 0.0, 0.0)
        arg = w * (t - self.start) + self.phase_rad
        sin_arg = math.sin(arg)  # once for s and s̈ (the same float either time)
        return (
            self.offset + self.amplitude * sin_arg,
            self.amplitude * w * math.cos(arg),
            -self.amplitude * w * w * sin_arg,
        )


@dataclass(frozen=True)
class Ramp(Profile):
    """s(t) = offset + rate · max(0, t − start)."""

    rate: float = 0.0
    start: float = 0.0
    offset: float = 0.0

    def __call__(self, t: float) -> Sample:
        if t <= self.start:
            return (self.offset, 0.0, 0.0)
        return (self.offset + self.rate * (t - self.start), self.rate, 0.0)


@dataclass(frozen=True)
class Trapezoidal(Profile):
    """From ``offset`` to ``offset + distance`` in ``duration`` with a trapezoidal velocity:
    constant acceleration for ``accel_fraction · duration``, cruise, symmetric deceleration."""

    distance: float = 0.0
    duration: float = 1.0
    accel_fraction: float = 0.25
    start: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.duration, "duration")
        if not 0.0 < self.accel_fraction <= 0.5:
            raise ConfigError(f"accel_fraction: expected a number in (0, 0.5], got {self.accel_fraction!r}")

    def __call__(self, t: float) -> Sample:
        T, ta = self.duration, self.accel_fraction * self.duration
        v = self.distance / (T - ta)
        a = v / ta
        tau = t - self.start
        if tau <= 0.0:
            return (self.offset, 0.0, 0.0)
        if tau < ta:
            return (self.offset + 0.5 * a * tau * tau, a * tau, a)
        if tau <= T - ta:
            return (self.offset + 0.5 * a * ta * ta + v * (tau - ta), v, 0.0)
        if tau < T:
            r = T - tau
            return (self.offset + self.distance - 0.5 * a * r * r, a * r, -a)
        return (self.offset + self.distance, 0.0, 0.0)


@dataclass(frozen=True)
class Quintic(Profile):
    """From ``offset`` to ``offset + distance`` in ``duration`` with zero velocity and
    acceleration at both ends: s = d (10τ³ − 15τ⁴ + 6τ⁵), τ = (t − start)/duration."""

    distance: float = 0.0
    duration: float = 1.0
    start: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.duration, "duration")

    def __call__(self, t: float) -> Sample:
        T = self.duration
        tau = (t - self.start) / T
        if tau <= 0.0:
            return (self.offset, 0.0, 0.0)
        if tau >= 1.0:
            return (self.offset + self.distance, 0.0, 0.0)
        d = self.distance
        s = d * tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        sd = d * 30.0 * tau**2 * (1.0 - tau) ** 2 / T
        sdd = d * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (T * T)
        return (self.offset + s, sd, sdd)


@dataclass(frozen=True)
class Step(Profile):
    """``before`` until ``at``, then ``after``; with ``rise_time`` > 0 the step is a quintic
    blend over that time (so that ṡ and s̈ stay finite)."""

    after: float = 1.0
    at: float = 0.0
    before: float = 0.0
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.rise_time, "rise_time", allow_zero=True)

    def __call__(self, t: float) -> Sample:
        if self.rise_time > 0.0:
            return Quintic(self.after - self.before, self.rise_time, self.at, self.before)(t)
        return (float(self.after if t >= self.at else self.before), 0.0, 0.0)


@dataclass(frozen=True)
class Sampled(Profile):
    """A sampled profile through (times [s], values), interpolated by a cubic spline with
    zero end slopes and held constant outside the sampled interval."""

    times: Tuple[float, ...] = (0.0, 1.0)
    values: Tuple[float, ...] = (0.0, 0.0)
    _spline: Any = field(default=None, init=False, repr=False, compare=False)  # the CubicSpline

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.size < 2 or v.shape != t.shape:
            raise ConfigError(
                f"times, values: expected two sequences of the same length >= 2, got {t.shape} and {v.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ConfigError("times, values: expected finite numbers")
        if np.any(np.diff(t) <= 0):
            raise ConfigError("times: expected strictly increasing sample times")
        object.__setattr__(self, "_spline", CubicSpline(t, v, bc_type="clamped"))

    def __call__(self, t: float) -> Sample:
        t0, t1 = self.times[0], self.times[-1]
        sp = self._spline
        if t <= t0:
            return (float(self.values[0]), 0.0, 0.0)
        if t >= t1:
            return (float(self.values[-1]), 0.0, 0.0)
        return (float(sp(t)), float(sp(t, 1)), float(sp(t, 2)))


@dataclass(frozen=True)
class RoundedTriangle(Profile):
    """A periodic triangle wave between ``offset − amplitude`` and ``offset + amplitude``
    with rounded turnarounds: ramps at constant speed v joined by turnarounds of duration
    ``blend_time`` t_b whose acceleration is a raised-cosine pulse (the motion of a servo
    that can neither jump its speed nor its acceleration).

    On the rising half, u = (t − start) mod period ∈ [0, T/2), with a_pk = 4 v / t_b and
    the turnaround centred at u = 0:

        u ≤ t_b/2:   s̈ = (a_pk/2)(1 + cos(2πu/t_b)),
                     ṡ = (a_pk/2)(u + (t_b/2π) sin(2πu/t_b)),
                     s = −A + (a_pk/2)(u²/2 + (t_b/2π)² (1 − cos(2πu/t_b))),
        then the ramp ṡ = v up to u = T/2 − t_b/2, and the mirror image of the first
        piece about u = T/2 (the top turnaround);

    the falling half is the rising one mirrored about the offset. s, ṡ and s̈ are
    continuous from ``start`` on (s̈ steps from 0 to a_pk at ``start`` itself, where the rest
    before it meets the centre of a turnaround); each turnaround reverses the speed (∫s̈ = 2v over t_b) and the peak
    acceleration a_pk is reached at its centre. Matching the pieces gives
    ``v = 4A / (T − t_b + 4 t_b / π²)``.

    It rests at its lowest point ``offset − amplitude`` until ``start``, which is the
    centre of a turnaround; the turnarounds are centred at ``start + k · period / 2``.
    amplitude A [unit], period T [s], blend_time t_b [s] in (0, T/2] (T/2: no ramp left).
    """

    amplitude: float = 0.0
    period: float = 1.0
    blend_time: float = 0.1
    offset: float = 0.0
    start: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.period, "period")
        if not 0.0 < self.blend_time <= 0.5 * self.period:
            raise ConfigError(
                f"blend_time: expected a duration in (0, period / 2] = (0, {0.5 * self.period:g}] s, got {self.blend_time!r}"
            )

    @cached_property
    def _constants(self) -> tuple[float, float, float]:
        """(v, a_pk / 2, t_b / 2π) of every sample, formed once (the same floats each call)."""
        return self.ramp_velocity, 0.5 * self.peak_acceleration, self.blend_time / (2.0 * math.pi)

    @property
    def ramp_velocity(self) -> float:
        """v, the speed of the ramps [unit/s]."""
        tb = self.blend_time
        return 4.0 * self.amplitude / (self.period - tb + 4.0 * tb / math.pi**2)

    @property
    def peak_acceleration(self) -> float:
        """a_pk = 4 v / t_b, the acceleration at the centre of a turnaround [unit/s²]."""
        return 4.0 * self.ramp_velocity / self.blend_time

    def __call__(self, t: float) -> Sample:
        A, half, tb = self.amplitude, 0.5 * self.period, self.blend_time
        if t <= self.start:
            return (self.offset - A, 0.0, 0.0)
        v, k, c = self._constants
        u = math.fmod(t - self.start, self.period)
        sign = 1.0
        if u >= half:  # the falling half mirrors the rising one about the offset
            u -= half
            sign = -1.0
        if u <= 0.5 * tb:  # leaving the bottom turnaround
            x = u / c
            s, sd, sdd = -A + k * (0.5 * u * u + c * c * (1.0 - math.cos(x))), k * (u + c * math.sin(x)), k * (1.0 + math.cos(x))
        elif u < half - 0.5 * tb:  # the ramp
            s, sd, sdd = A - k * (0.125 * tb * tb + 2.0 * c * c) - v * (half - 0.5 * tb - u), v, 0.0
        else:  # entering the top turnaround
            w = half - u
            x = w / c
            s, sd, sdd = A - k * (0.5 * w * w + c * c * (1.0 - math.cos(x))), k * (w + c * math.sin(x)), -k * (1.0 + math.cos(x))
        return (self.offset + sign * s, sign * sd, sign * sdd)


__all__ = ["Profile", "Hold", "Sine", "Ramp", "Trapezoidal", "Quintic", "Step", "Sampled", "RoundedTriangle"]

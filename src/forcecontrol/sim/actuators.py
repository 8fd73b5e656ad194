"""Actuators between the controller's command and the torque the joints receive."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from .signal import DelayLine


@dataclass(frozen=True)
class ActuatorSpec:
    """Torque path: delay → torque scale → rate limit → saturation → first-order lag.

    tau_limits: (n,) |τ| limits [N m]; "model" takes the plant robot's, None for none.
    rate_limit: (n,) |τ̇| limits [N m/s]; None for none.
    delay_samples: transport delay in control samples.
    lag_time_constant: first-order lag T [s] (0: none), integrated exactly at the physics step: each
        step holds the lag's exact mean over it (its exact impulse), :meth:`Actuators.advance`.
    torque_scale: (n,) or scalar s > 0, the torque delivered per unit commanded (a torque-constant
        or gear-efficiency error: the joint applies s τ); 1 for none. Limits apply to s τ.
    """

    tau_limits: str | float | Sequence[float] | None = "model"
    rate_limit: float | Sequence[float] | None = None
    delay_samples: int = 0
    lag_time_constant: float = 0.0
    torque_scale: float | Sequence[float] = 1.0


class Actuators:
    def __init__(self, spec: ActuatorSpec, n: int, model_limits: np.ndarray, dt: float) -> None:
        if spec.tau_limits == "model":
            self.limits = np.asarray(model_limits, dtype=float).copy()
        elif spec.tau_limits is None:
            self.limits = np.full(n, np.inf)
        else:
            self.limits = as_vector(spec.tau_limits, n, "actuators.tau_limits", allow_inf=True)
        if np.any(self.limits <= 0):
            raise ConfigError(f"actuators.tau_limits: expected positive limits, got {self.limits.tolist()}")
        self.rate = None if spec.rate_limit is None else as_vector(spec.rate_limit, n, "actuators.rate_limit")
        if self.rate is not None and np.any(self.rate <= 0):
            raise ConfigError(f"actuators.rate_limit: expected positive limits, got {self.rate.tolist()}")
        self.T = positive(spec.lag_time_constant, "actuators.lag_time_constant", allow_zero=True)
        self.delay = DelayLine(spec.delay_samples, "actuators.delay_samples")
        self.scale = as_vector(spec.torque_scale, n, "actuators.torque_scale")
        if np.any(self.scale <= 0):
            raise ConfigError(f"actuators.torque_scale: expected positive factors, got {self.scale.tolist()}")
        self.dt = dt
        self.n = n
        self._low, self._high = -self.limits, self.limits.copy()  # the saturation's bounds [N m]
        # no effort limit on any joint: the saturation min(max(τ, −∞), ∞) is τ itself, bit for
        # bit (NaN included: np.maximum and np.minimum pass it on)
        self._unlimited = bool(np.all(self.limits == np.inf))
        self._scaled = bool(np.any(self.scale != 1.0))  # s τ is τ itself (to the bit) where every s is 1
        self.target = np.zeros(n)
        self.applied = np.zeros(n)
        self._lag_dt: tuple[float, float] | None = None  # the (physics step [s], T [s]) the lag's gain is for
        self._lag_gain = self._mean_gain = math.nan

    def reset(self, tau0: np.ndarray | None = None) -> None:
        """Start from τ0 (default zero): the delay line outputs τ0 until the first command
        has gone through it."""
        self.target = np.zeros(self.n) if tau0 is None else tau0.copy()
        self.delay.reset(self.target)
        self.applied = self.target.copy()

    def command(self, tau_cmd: np.ndarray) -> None:
        """Take a new command at a control instant."""
        tau = self.delay(tau_cmd)
        if self._scaled:
            tau = self.scale * tau
        if self.rate is not None:
            step = self.rate * self.dt
            tau = np.clip(tau, self.target - step, self.target + step)
        if self._unlimited:  # a copy: the target is the actuators' own, whatever the caller does with τ
            self.target = np.array(tau, dtype=float)
        else:  # clip(τ, −τ_max, τ_max) as min(max(τ, −τ_max), τ_max), what np.clip computes, without its wrappers
            self.target = np.minimum(np.maximum(tau, self._low), self._high)
        if self.T == 0.0:
            self.applied = self.target

    def lag_gains(self, dt_physics: float) -> tuple[float, float]:
        """(γ, β) of the lag T > 0 over a physics step of Δt [s] (:meth:`advance`): the state's
        gain γ = 1 − e^(−Δt/T) and the mean's β = 1 − (T/Δt)(1 − e^(−Δt/T)), β by its series
        where Δt/T ≤ 1e-4 (the difference would cancel)."""
        x = dt_physics / self.T
        gamma = -math.expm1(-x)  # 1 − e^(−x), accurate for small x
        beta = 1.0 - gamma / x if x > 1e-4 else x / 2.0 - x * x / 6.0 + x ** 3 / 24.0  # 1 − (1 − e^(−x))/x
        return gamma, beta

    def advance(self, dt_physics: float) -> np.ndarray:
        """The torque applied over the next physics step of Δt [s], held over it: the lag's
        exact mean over the step, and the lag advanced exactly to the step's end.

        The lag T τ̇_a = τ_t − τ_a towards the target τ_t [N m] (held between control
        instants) gives over the step τ_a(t + s) = τ_t + (τ_a − τ_t) e^(−s/T), whose mean is
        ``τ̄ = τ_a + β (τ_t − τ_a)`` with β = 1 − (T/Δt)(1 − e^(−Δt/T)), and at its end
        ``τ_a ← τ_a + γ (τ_t − τ_a)`` with γ = 1 − e^(−Δt/T). Holding τ̄ delivers the lag's
        exact impulse over every step, so that the timing of the actuator's torque does not
        depend on the physics step to first order. (Holding the end value, as until
        2026-12-18, put the torque half a physics step early: a phase lead of ω Δt/2, 45° at a
        500 Hz loop's Nyquist frequency with 2 steps a period, which made sampled loops
        beyond their stability boundary look stable.) β → Δt/(2T) as Δt/T → 0 (the end value
        taken half way), β → 1 as Δt/T → ∞ (the target at once).

        One joint's in Python floats, without array operations on one entry (a third of their
        cost, at every physics step); several joints' as arrays."""
        if self.T > 0.0:
            if (dt_physics, self.T) != self._lag_dt:  # the gains γ and β, formed once per (Δt, T)
                self._lag_dt = (dt_physics, self.T)
                self._lag_gain, self._mean_gain = self.lag_gains(dt_physics)
            gain, mean = self._lag_gain, self._mean_gain
            if self.n == 1:  # in Python floats
                a, target = self.applied.item(), self.target.item()
                held = np.array([a + mean * (target - a)])
                self.applied = np.array([a + gain * (target - a)])
            else:
                held = self.applied + mean * (self.target - self.applied)
                self.applied = self.applied + gain * (self.target - self.applied)
            return held
        return self.applied

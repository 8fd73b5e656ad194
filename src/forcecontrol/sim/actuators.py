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
    lag_time_constant: first-order lag T [s] (0: none), integrated exactly at the physics step.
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
        self._lag_gain = math.nan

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

    def advance(self, dt_physics: float) -> np.ndarray:
        """The torque applied over the next physics step: the lag advanced exactly,
        ``τ_a ← τ_a + γ (τ_t − τ_a)`` with γ = 1 − e^(−Δt/T) towards the target τ_t [N m].
        One joint's in Python floats, without three array operations on one entry (a third
        of their cost, at every physics step); several joints' as arrays (there a loop of
        floats costs about as much)."""
        if self.T > 0.0:
            if (dt_physics, self.T) != self._lag_dt:  # the lag's gain 1 − e^(−Δt/T), formed once per (Δt, T)
                self._lag_dt, self._lag_gain = (dt_physics, self.T), 1.0 - math.exp(-dt_physics / self.T)
            gain = self._lag_gain
            if self.n == 1:  # in Python floats: the same three IEEE operations, in the same order
                a = self.applied.item()
                self.applied = np.array([a + gain * (self.target.item() - a)])
            else:
                self.applied = self.applied + gain * (self.target - self.applied)
        return self.applied

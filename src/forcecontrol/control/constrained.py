"""Control of a manipulator under a rigid, moving constraint by LQR on the linearised
constrained dynamics augmented with the force integral and the disturbance's exosystem
(Ohkami, Matsunaga & Lakhani 1996, §6)."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector, unit_vector
from ..errors import ShapeError
from ..profiles import Profile
from ..robots.base import RobotModel
from .base import Controller, register_controller
from .gains import SCALAR, Gain
from .signals import Observation, Reference


@register_controller
class ConstrainedLQR(Controller):
    """``τ = τ0 − K [q − q0; q̇; z; s; ṡ]`` with z = ∫ (λ − λ0) dt (eqs 43–51).

    λ is read from the force sensor: the multiplier of the plane constraint, the force on
    the robot along the normal n, i.e. λ = −nᵀ f with f the measured force the robot exerts.
    The disturbance states (s, ṡ) come from the known motion of the constraint (the
    exosystem), given as a profile. Gains from
    :func:`~forcecontrol.analysis.constrained.design_plane_constraint_lqr`.

    Sensor faults and anti-windup (``docs/safety.md``): z advances by ``δt (λ − λ0)`` with
    ``δt = integration_step(dt, λ − λ0, z)``: dt, or 0 on a rejected sample and on a step that
    follows a command clipped at the effort or rate limit, unless the step shrinks z (clamping
    by conditional integration; the integral may unwind while the command saturates).
    """

    summary = "LQR on the linearised constrained dynamics with force integral and exosystem (Ohkami et al. 1996, §6)"
    GAINS = {
        "q0": Gain("rad (m for a prismatic joint)", "the operating point's joint position of the linearisation",
                   "(n,)"),
        "tau0": Gain("N m (N for a prismatic joint)", "the torque that holds the operating point", "(n,)"),
        "lam0": Gain("N", "λ0, the constraint force at the operating point (the set point of z = ∫ (λ − λ0) dt)",
                     SCALAR),
        "K": Gain("N m per unit of each state (rad, rad/s, N s, m, m/s)",
                  "state feedback on [q − q0; q̇; z; s; ṡ] (eqs 43-51), from "
                  "design_plane_constraint_lqr", "(n, 2n + 3)"),
        "motion": Gain("m (a Profile of time [s])", "the constraint's known motion s(t) along n (the exosystem)", ""),
        "normal": Gain("1", "the constraint's normal n in W, normalised", "(3,)"),
    }

    def __init__(self, model: RobotModel, frame: str, *, q0, tau0, lam0: float, K, motion: Profile,
                 normal=(1.0, 0.0, 0.0), sensor: str | None = None) -> None:
        super().__init__(model, (frame,))
        n = model.nq
        self.q0, self.tau0 = as_vector(q0, n, "q0"), as_vector(tau0, n, "tau0")
        self.lam0 = float(lam0)
        self.K = np.asarray(K, dtype=float)
        if self.K.shape != (n, 2 * n + 3):
            raise ShapeError(f"K: expected a ({n}, {2 * n + 3}) gain, got shape {self.K.shape}")
        self.motion = motion
        self.normal = unit_vector(normal, "normal")
        self.sensor = sensor
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        self._z = 0.0
        self._t_prev: float | None = None

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        lam = -float(self.normal @ obs.wrench(self.sensor)[:3])
        self._z += self.integration_step(dt, lam - self.lam0, self._z) * (lam - self.lam0)
        s, sd, _ = self.motion(t)
        X = np.concatenate([obs.q - self.q0, obs.qd, [self._z, s, sd]])
        self.internals = {"force_integral": np.array([self._z])}
        return self.tau0 - self.K @ X

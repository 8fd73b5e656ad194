"""Explicit force control along a contact normal: P, PI and PD on the force error
(Ohkami, Matsunaga & Lakhani 1996, §3, Table 1)."""

from __future__ import annotations

import numpy as np

from .._validation import positive, unit_vector
from ..robots.base import RobotModel
from .base import Controller, register_controller
from .gains import SCALAR, Gain
from .signals import Observation, Reference


@register_controller
class ExplicitForceControl(Controller):
    """``u = K_f e + K_i ∫ e dt + K_d ė``, e = F_d − F along the normal n, applied as the
    force u n at the frame: ``τ = Jᵀ [u n; 0] + g(q)`` (with the model's gravity).

    F is the measured force the robot exerts along n and F_d the desired one (n·f_d); ė is
    the backward difference of e over the control period. Internals: ``force_integral``.

    No force-loop bandwidth is offered: u acts through Jᵀ on the robot's own,
    configuration-dependent apparent mass along n, with no motion loop to shape it, so the
    loop on a contact of stiffness k̂ has no closed form free of the robot's inertia.

    Sensor faults and anti-windup (``docs/safety.md``): the integral advances by
    ``δt e`` with ``δt = integration_step(dt)``: dt, or 0 on a sample whose reading the sensor
    guard rejected and on a step that follows a command clipped at the effort limit (clamping
    by conditional integration). ė is 0 on the first step and on a repeated instant (dt = 0).
    """

    summary = "explicit P, PI or PD force control along a contact normal (Ohkami et al. 1996, Table 1)"
    GAINS = {
        "normal": Gain("1", "the contact normal n in W (normalised), along which the force is controlled", "(3,)"),
        "K_f": Gain("1", "proportional force gain: the force u [N] commanded per N of force error", SCALAR),
        "K_i": Gain("1/s", "integral force gain: u += K_i ∫ e dt", SCALAR),
        "K_d": Gain("s", "derivative force gain: u += K_d ė", SCALAR),
    }

    def __init__(self, model: RobotModel, frame: str, *, normal, K_f: float, K_i: float = 0.0, K_d: float = 0.0,
                 sensor: str | None = None) -> None:
        super().__init__(model, (frame,))
        self.frame = frame
        self.normal = unit_vector(normal, "normal")
        self.K_f = positive(K_f, "K_f", allow_zero=True)
        self.K_i = positive(K_i, "K_i", allow_zero=True)
        self.K_d = positive(K_d, "K_d", allow_zero=True)
        self.sensor = sensor
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        self._t_prev: float | None = None
        self._e_prev = 0.0
        self._integral = 0.0

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        n = self.normal
        e = float(n @ ref.h_d[:3] - n @ obs.wrench(self.sensor)[:3])
        if self._t_prev is None:
            dt, de = 0.0, 0.0
        else:
            dt = t - self._t_prev
            de = (e - self._e_prev) / dt if dt > 0.0 else 0.0
        self._t_prev, self._e_prev = t, e
        self._integral += self.integration_step(dt) * e
        self.internals = {"force_integral": np.array([self._integral])}
        u = self.K_f * e + self.K_i * self._integral + self.K_d * de
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        return st.frames[self.frame].J[:3].T @ (u * n) + st.g

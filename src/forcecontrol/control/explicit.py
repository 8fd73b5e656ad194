"""Explicit force control along a contact normal: P, PI and PD on the force error
(Ohkami, Matsunaga & Lakhani 1996, §3, Table 1)."""

from __future__ import annotations

import numpy as np

from .._validation import positive
from ..robots.base import RobotModel
from ..robots.state import RobotState
from .base import Controller, register_controller
from .gains import SCALAR, Gain
from .signals import Observation, ProjectsOnNormal, Reference


@register_controller
class ExplicitForceControl(ProjectsOnNormal, Controller):
    """``u = K_f e + K_i ∫ e dt + K_d ė``, e = F_d − F along the normal n, applied as the
    force u n at the frame: ``τ = Jᵀ [u n; 0] + g(q)`` (with the model's gravity).

    F is the measured force the robot exerts along n and F_d the desired one (n·f_d); ė is
    the backward difference of e over the control period. Internals: ``force_integral``.

    No force-loop bandwidth is offered: u acts through Jᵀ on the robot's own,
    configuration-dependent apparent mass along n, with no motion loop to shape it, so the
    loop on a contact of stiffness k̂ has no closed form free of the robot's inertia.

    Sensor faults and anti-windup (``docs/safety.md``): the integral advances by
    ``δt e`` with ``δt = integration_step(dt, e, ∫e)``: dt, or 0 on a sample whose reading the
    sensor guard rejected and on a step that follows a command clipped at the effort or rate
    limit, unless the step shrinks ∫e (clamping by conditional integration; the integral may
    unwind while the command saturates). ė is 0 on the first step and on a repeated instant (dt = 0).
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
        self.normal = normal  # validated, read-only, and its projection made (ProjectsOnNormal)
        self._one_joint = model.nq == 1
        self.K_f = positive(K_f, "K_f", allow_zero=True)
        self.K_i = positive(K_i, "K_i", allow_zero=True)
        self.K_d = positive(K_d, "K_d", allow_zero=True)
        self.sensor = sensor
        self._reset(None)

    @property
    def _float_torque(self) -> bool:
        """One joint and a normal along a world axis: τ in Python floats (:meth:`_torque`)."""
        return self._one_joint and self._along_normal.axis is not None

    def _reset(self, obs: Observation | None) -> None:
        self._t_prev: float | None = None
        self._e_prev = 0.0
        self._integral = 0.0

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        e = self._along_normal(ref.h_d) - self._along_normal(obs.wrench(self.sensor))
        if self._t_prev is None:
            dt, de = 0.0, 0.0
        else:
            dt = t - self._t_prev
            de = (e - self._e_prev) / dt if dt > 0.0 else 0.0
        self._t_prev, self._e_prev = t, e
        self._integral += self.integration_step(dt, e, self._integral) * e
        self.internals = {"force_integral": np.array([self._integral])}
        u = self.K_f * e + self.K_i * self._integral + self.K_d * de
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        return self._torque(st, u)

    def _torque(self, st: RobotState, u: float) -> np.ndarray:
        """τ = J_vᵀ (u n) + g(q) [N m], the floats of ``J[:3].T @ (u * n) + g``, for the force
        u [N] along n.

        One joint and a normal along a world axis, in Python floats: each u n_i is exact (u,
        −u or a zero), so J_vᵀ (u n), numpy's dot product of three added to 0.0, has one
        non-zero term J_k (u n_k) whatever its kernel's order or fusing; summed from +0.0 here
        it is the same float, without four array operations (tested bit for bit)."""
        J = st.frames[self.frame].J
        axis = self._along_normal.axis
        if self._float_torque and axis is not None:
            n0, n1, n2 = axis
            (j0,), (j1,), (j2,) = J.tolist()[:3]
            return np.array([(0.0 + j0 * (u * n0) + j1 * (u * n1) + j2 * (u * n2)) + st.g.item()])
        return J[:3].T @ (u * self.normal) + st.g

"""Impedance control with force measurement (Siciliano & Villani 2000, §3.2, eqs 41–45)."""

from __future__ import annotations

import numpy as np

from ..robots.base import RobotModel
from .signals import Observation, Reference
from .task_space import TaskSpaceController, block_gain
from .base import register_controller


@register_controller
class ImpedanceControl(TaskSpaceController):
    """Inverse dynamics impedance control with a force/torque measurement:

        τ = B(q) α + C(q, q̇) q̇ + F q̇ + g(q) + Jᵀ(q) h                      (41)
        α = J⁻¹ (a − J̇ q̇)                                                    (10)
        a_p = p̈_d + K_Mp⁻¹ (K_Dp ṗ_de + K_Pp p_de − f)                       (42)
        a_o = T(φ_e)(φ̈_d + K_Mo⁻¹(K_Do φ̇_de + K_Po φ_de − Tᵀ(φ_e) μ)) + Ṫ φ̇_e   (43, Euler)

    so that, with error-free measurement, the end effector is the linear decoupled impedance

        K_Mp p̈_de + K_Dp ṗ_de + K_Pp p_de = f                               (44)
        K_Mo φ̈_de + K_Do φ̇_de + K_Po φ_de = Tᵀ(φ_e) μ                      (45)

    With ``orientation="quaternion"`` the rotational rows use the quaternion error of eq. 22
    in place of the Euler angles, ``a_o = ω̇_d + K_Mo⁻¹(K_Do ω_de + K_Po R_e ε_de − μ)``; the
    rotational impedance that is geometrically consistent (eqs 56–59) belongs to the scheme
    with an inner motion loop.

    h = [f; μ] is the measured wrench the robot exerts on the environment, in W, read from
    the force sensor ``sensor`` (the only one if None). Gains: K_M [kg, kg m²], K_D [N s/m,
    N m s/rad], K_P [N/m, N m/rad], each a scalar, a diagonal or an SPD 3×3 matrix.
    """

    summary = "impedance control with force measurement (S&V 2000, eqs 41-45)"

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        K_Mp,
        K_Dp,
        K_Pp,
        K_Mo=1.0,
        K_Do=1.0,
        K_Po=1.0,
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, **task)
        self.K_M = block_gain(K_Mp, K_Mo, "K_M", self.rows)
        self.K_D = block_gain(K_Dp, K_Do, "K_D", self.rows)
        self.K_P = block_gain(K_Pp, K_Po, "K_P", self.rows)
        self.K_M_inv = np.linalg.inv(self.K_M)
        self.sensor = sensor

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        st = self.model.state(obs.q, obs.qd, self.frames)
        fs = st.frames[self.frame]
        h = obs.wrench(self.sensor)
        a = self.task_acceleration(fs, ref, self.K_P, self.K_D, self.K_M_inv, h)
        # eq. 41 compensates the whole measured wrench, on every row, whatever the task rows
        return st.M @ self.resolve(st, fs, a) + st.h + fs.J.T @ h


__all__ = ["ImpedanceControl"]

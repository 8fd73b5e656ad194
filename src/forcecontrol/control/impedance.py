"""Impedance control with force measurement (Siciliano & Villani 2000, §3.2, eqs 41–45)."""

from __future__ import annotations

import numpy as np

from ..robots.base import RobotModel
from .signals import Observation, Reference
from .task_space import TaskSpaceController, block_gain
from .base import register_controller
from .gains import MAT3, SCALAR, Gain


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
    the force sensor ``sensor`` (the only one if None).

    Tuning by damping ratio: ``damping_ratio_p`` = ζ_p in place of K_Dp gives every mode of
    eq. 44 on the task rows the damping ratio ζ_p,
    ``K_Dp = 2 ζ_p K_Mp^½ (K_Mp^-½ K_Pp K_Mp^-½)^½ K_Mp^½`` (``2 ζ_p √(K_Mp K_Pp)`` per row for
    diagonal gains; :meth:`TaskSpaceController.task_damping`); ``damping_ratio_o`` likewise
    for eq. 45 (with the quaternion error, the small-angle stiffness K_Po/2).
    """

    summary = "impedance control with force measurement (S&V 2000, eqs 41-45)"
    GAINS = {
        "K_Mp": Gain("kg", "translational apparent mass of the impedance (eq. 44)", MAT3),
        "K_Dp": Gain("N s/m", "translational damping of the impedance (eq. 44); None: set by damping_ratio_p", MAT3),
        "K_Pp": Gain("N/m", "translational stiffness of the impedance (eq. 44): the force per metre of p_de at rest",
                     MAT3),
        "K_Mo": Gain("kg m²", "rotational apparent inertia of the impedance (eq. 45)", MAT3),
        "K_Do": Gain("N m s/rad", "rotational damping of the impedance (eq. 45); None: set by damping_ratio_o, else 1",
                     MAT3, fallback=1.0),
        "K_Po": Gain("N m/rad", "rotational stiffness of the impedance: per rad of φ_de (Euler, eq. 45) or N m per unit "
                     "of ε (quaternion: small-angle stiffness K_Po/2 N m/rad)", MAT3),
        "damping_ratio_p": Gain("1", "ζ_p of every translational mode of eq. 44: sets K_Dp = 2 ζ_p √(K_Mp K_Pp) per row "
                                "(the modal form for matrices)", SCALAR, sets=("K_Dp",)),
        "damping_ratio_o": Gain("1", "ζ_o of every rotational mode of eq. 45 (small-angle for the quaternion error, "
                                "stiffness K_Po/2): sets K_Do", SCALAR, sets=("K_Do",)),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        K_Mp,
        K_Dp=None,
        K_Pp,
        K_Mo=1.0,
        K_Do=None,
        K_Po=1.0,
        damping_ratio_p: float | None = None,
        damping_ratio_o: float | None = None,
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, **task)
        self.K_M = block_gain(K_Mp, K_Mo, "K_M", self.rows)
        self.K_P = block_gain(K_Pp, K_Po, "K_P", self.rows)
        self.K_D = self.task_damping(K_Dp, K_Do, damping_ratio_p, damping_ratio_o, self.K_M, self.K_P)
        self.K_M_inv = np.linalg.inv(self.K_M)
        self.sensor = sensor

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        st = self.model.state(obs.q, obs.qd, self.frames)
        fs = st.frames[self.frame]
        h = obs.wrench(self.sensor)
        a = self.task_acceleration(fs, ref, self.K_P, self.K_D, self.K_M_inv, h)
        # eq. 41 compensates the whole measured wrench, on every row, whatever the task rows
        tau = st.M @ self.resolve(st, fs, a)
        tau += st.tau_bias
        tau += fs.J.T @ h
        return tau


__all__ = ["ImpedanceControl"]

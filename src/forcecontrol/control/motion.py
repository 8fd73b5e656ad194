"""Motion control: joint-space inverse dynamics, task-space inverse dynamics with resolved
acceleration, and PD control with gravity compensation (Siciliano & Villani 2000, §2)."""

from __future__ import annotations

import numpy as np

from .._validation import gain_matrix
from ..robots.base import RobotModel
from .._linalg import solve
from ..spatial import euler_rate_matrix, matrix_to_euler, quaternion_error_world
from ..errors import ControllerError
from .base import Controller, register_controller
from .gains import MAT3, MATN, SCALAR, Gain
from .signals import Observation, Reference
from .task_space import TaskSpaceController, block_gain, wrap_angle


@register_controller
class JointInverseDynamics(Controller):
    """Computed torque in joint space:
    ``τ = M(q) (q̈_d + K_D (q̇_d − q̇) + K_P (q_d − q)) + h(q, q̇)`` (eq. 7 with α chosen in
    joint space). Needs ``ref.q_d`` (q̇_d, q̈_d default to zero)."""

    summary = "joint-space inverse dynamics (computed torque)"
    GAINS = {
        "K_P": Gain("1/s²", "joint stiffness of the commanded acceleration (ω_n² of each joint's error mode)", MATN),
        "K_D": Gain("1/s", "joint damping of the commanded acceleration (2 ζ ω_n of each joint's error mode)", MATN),
    }

    def __init__(self, model: RobotModel, K_P, K_D) -> None:
        super().__init__(model)
        n = model.nq
        self.K_P = gain_matrix(K_P, n, "K_P")
        self.K_D = gain_matrix(K_D, n, "K_D")

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        if ref.q_d is None:
            raise ControllerError(f"{self.name}: needs a joint reference q_d (the plan has no joint_origin), at t = {t:.6g} s")
        st = self.model.control_state(obs.q, obs.qd)  # read at once, nothing kept
        q_d = ref.q_d
        qd_d = np.zeros_like(q_d) if ref.qd_d is None else ref.qd_d
        qdd_d = np.zeros_like(q_d) if ref.qdd_d is None else ref.qdd_d
        alpha = qdd_d + self.K_D @ (qd_d - st.qd) + self.K_P @ (q_d - st.q)
        return st.M @ alpha + st.tau_bias


@register_controller
class ResolvedAcceleration(TaskSpaceController):
    """Inverse dynamics with resolved acceleration (Siciliano & Villani 2000, eqs 7–10, 15,
    18 and 22):

        τ = B(q) α + C(q, q̇) q̇ + F q̇ + g(q),     α = J⁻¹ (a − J̇ q̇)
        a_p = p̈_d + K_Dp ṗ_de + K_Pp p_de
        a_o = ω̇_d + K_Do ω_de + K_Po R_e ε_de                         (quaternion, eq. 22)
        a_o = T(φ_e)(φ̈_d + K_Do φ̇_de + K_Po φ_de) + Ṫ(φ_e, φ̇_e) φ̇_e   (Euler, eq. 18)

    The closed loop on the task rows is ``ë + K_D ė + K_P e = 0`` (unit inertia): the
    damping ratio ζ_p sets ``K_Dp = 2 ζ_p K_Pp^½`` (``2 ζ_p √K_Pp`` per row), ζ_o likewise
    with the small-angle stiffness K_Po/2 of the quaternion error (K_Po with Euler angles;
    :meth:`TaskSpaceController.task_damping`). See :class:`TaskSpaceController` for the
    frame, task rows, orientation and redundancy.
    """

    summary = "task-space inverse dynamics with resolved acceleration, Euler or quaternion orientation (S&V 2000, eqs 7-23)"
    GAINS = {
        "K_Pp": Gain("1/s²", "translational stiffness of the commanded acceleration a_p (ω_n² of the position error)",
                     MAT3),
        "K_Dp": Gain("1/s", "translational damping of a_p (2 ζ ω_n); None: set by damping_ratio_p", MAT3),
        "K_Po": Gain("1/s²", "rotational stiffness of a_o, per rad of φ_de (Euler) or per unit of ε (quaternion: "
                     "small-angle ω_n² = K_Po/2)", MAT3),
        "K_Do": Gain("1/s", "rotational damping of a_o; None: set by damping_ratio_o, else 1", MAT3, fallback=1.0),
        "damping_ratio_p": Gain("1", "ζ_p of every translational mode: sets K_Dp = 2 ζ_p K_Pp^½", SCALAR, sets=("K_Dp",)),
        "damping_ratio_o": Gain("1", "ζ_o of every rotational mode (small-angle for the quaternion error): sets "
                                "K_Do = 2 ζ_o (K_Po/2)^½ (quaternion) or 2 ζ_o K_Po^½ (Euler)", SCALAR, sets=("K_Do",)),
    }

    def __init__(self, model: RobotModel, frame: str, *, K_Pp, K_Dp=None, K_Po=1.0, K_Do=None,
                 damping_ratio_p: float | None = None, damping_ratio_o: float | None = None, **task) -> None:
        super().__init__(model, frame, **task)
        self.K_P = block_gain(K_Pp, K_Po, "K_P", self.rows)
        self.K_D = self.task_damping(K_Dp, K_Do, damping_ratio_p, damping_ratio_o, np.eye(len(self.rows)), self.K_P)

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        fs = st.frames[self.frame]
        a = self.task_acceleration(fs, ref, self.K_P, self.K_D)
        return st.M @ self.resolve(st, fs, a) + st.tau_bias


@register_controller
class PDGravity(TaskSpaceController):
    """PD control with gravity compensation for regulation (Siciliano & Villani 2000,
    eqs 24–28):

        τ = Jᵀ(q) γ − K_D q̇ + g(q),   γ_p = K_Pp p_de,   γ_o = K_Po R_e ε_de   (eq. 28)

    or ``γ_o = T⁻ᵀ(φ_e) K_Po φ_de`` with Euler angles (eq. 27).

    No damping ratio is offered: the damping K_D is a joint damping and the closed loop's
    inertia is the robot's own, configuration-dependent ``Λ(q) = J⁻ᵀ B J⁻¹``, which no gain
    of the law sets; a ratio would hold at one configuration only.
    """

    summary = "PD control with gravity compensation (S&V 2000, eqs 24-28)"
    GAINS = {
        "K_Pp": Gain("N/m", "translational stiffness: the force γ_p = K_Pp p_de (eq. 26)", MAT3),
        "K_Po": Gain("N m/rad", "rotational stiffness: γ_o = K_Po R_e ε_de (eq. 28; N m per unit of ε, small-angle "
                     "stiffness K_Po/2 N m/rad) or T⁻ᵀ K_Po φ_de (Euler, eq. 27)", MAT3),
        "K_D": Gain("N m s/rad (N s/m on a prismatic joint)", "joint damping: the torque −K_D q̇ (eq. 24)", MATN),
    }

    def __init__(self, model: RobotModel, frame: str, *, K_Pp, K_Po=1.0, K_D, **task) -> None:
        super().__init__(model, frame, **task)
        self.K_Pp = gain_matrix(K_Pp, 3, "K_Pp")
        self.K_Po = gain_matrix(K_Po, 3, "K_Po")
        self.K_D = gain_matrix(K_D, model.nq, "K_D")

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        fs = st.frames[self.frame]
        gamma = np.zeros(6)
        gamma[:3] = self.K_Pp @ (ref.p_d - fs.p)  # eq. 26
        if self._rot and self.orientation == "quaternion":
            gamma[3:] = self.K_Po @ quaternion_error_world(fs.R, ref.R_d)  # eq. 28
        elif self._rot:
            phi_e = matrix_to_euler(fs.R, self.orientation)
            phi_de = wrap_angle(matrix_to_euler(ref.R_d, self.orientation) - phi_e)
            T_e = euler_rate_matrix(phi_e, self.orientation)
            gamma[3:] = solve(T_e.T, self.K_Po @ phi_de, "T(φ_e)")  # eq. 27
        i = self._idx
        return fs.J[i].T @ gamma[i] - self.K_D @ st.qd + st.g


__all__ = ["JointInverseDynamics", "ResolvedAcceleration", "PDGravity"]

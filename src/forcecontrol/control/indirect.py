"""Indirect force control: the contact force is controlled through the motion error
(Siciliano & Villani 2000, §3): compliance control, impedance control without force
measurement, impedance with an inner motion loop, and admittance control.

Impedance control with force measurement (eqs 41–45) is in :mod:`.impedance`.
"""

from __future__ import annotations

import numpy as np

from .._linalg import spd_solve
from .._validation import as_vector, gain_matrix, positive
from ..errors import ConfigError
from ..robots.base import RobotModel
from ..robots.state import RobotState
from ..spatial import euler_rate_matrix, matrix_to_euler, quaternion_error_world
from .compliant_frame import CompliantFrame
from .motion import PDGravity, ResolvedAcceleration
from .signals import Observation, Reference
from .task_space import TaskSpaceController, block_gain
from .base import register_controller
from .gains import MAT3, MATN, SCALAR, Gain, ratio_damping_matrix


#: the compliant frame's impedance (eqs 49, 56 / 52), shared by the two schemes that use it
_COMPLIANT_GAINS = {
    "M_p": Gain("kg", "translational mass of the compliant frame's impedance (eq. 49)", MAT3),
    "D_p": Gain("N s/m", "translational damping of the impedance (eq. 49); None: set by damping_ratio_p", MAT3),
    "K_p": Gain("N/m", "translational stiffness of the impedance (eq. 49): the force per metre of p_dc at rest", MAT3),
    "M_o": Gain("kg m²", "rotational inertia of the impedance (eq. 56 / 52)", MAT3),
    "D_o": Gain("N m s/rad", "rotational damping of the impedance (eq. 56 / 52); None: set by damping_ratio_o, else 1",
                MAT3, fallback=1.0),
    "K_o": Gain("N m/rad", "rotational stiffness of the impedance: per rad of φ_dc (Euler, eq. 52) or through "
                "K'_o = 2 Eᵀ K_o (quaternion, eq. 57), N m/rad at small angles", MAT3),
    "damping_ratio_p": Gain("1", "ζ_p of every translational mode of eq. 49: sets D_p = 2 ζ_p √(M_p K_p) per row "
                            "(the modal form for matrices)", SCALAR, sets=("D_p",)),
    "damping_ratio_o": Gain("1", "ζ_o of every rotational mode of eq. 56 / 52 (small-angle for the quaternion form): "
                            "sets D_o = 2 ζ_o √(M_o K_o) per row", SCALAR, sets=("D_o",)),
}


def _compliant_frame(M_p, D_p, K_p, M_o, D_o, K_o, zeta_p, zeta_o, orientation: str) -> CompliantFrame:
    """The compliant frame, its dampings as given or set by the damping ratios ζ_p, ζ_o
    (``D = 2 ζ M^½ (M^-½ K M^-½)^½ M^½``, :func:`~.gains.damping_from_ratio`). The rotational
    ratio holds at small angles for the quaternion impedance, whose stiffness K'_o ε (eq. 57)
    is K_o θ there, and exactly for the Euler one (eq. 52)."""
    D_p = ratio_damping_matrix(D_p, "D_p", zeta_p, "damping_ratio_p", gain_matrix(M_p, 3, "M_p"),
                               gain_matrix(K_p, 3, "K_p"), 3)
    D_o = ratio_damping_matrix(D_o, "D_o", zeta_o, "damping_ratio_o", gain_matrix(M_o, 3, "M_o"),
                               gain_matrix(K_o, 3, "K_o"), 3, fallback=1.0)
    return CompliantFrame(M_p, D_p, K_p, M_o, D_o, K_o, orientation)


@register_controller
class ComplianceControl(PDGravity):
    """Compliance control (Siciliano & Villani 2000, §3.1, eqs 30–36): PD control with
    gravity compensation (eq. 24) whose stiffness K_P acts as an active compliance. At
    steady state against a contact wrench h,

        x_de = K_P⁻¹ Hᵀ(φ_e) h,   H = diag(I, T(φ_e))                       (34)
        p_de = K_Pp⁻¹ f,   φ_de = K_Po⁻¹ Tᵀ(φ_e) μ                           (35), (36)

    with Euler angles (eq. 27); with the quaternion error (eq. 28) the rotational rest state
    is ``K_Po R_e ε_de = μ``. Parameters as :class:`PDGravity` (no damping ratio, for the
    reason given there); the default orientation error here is the paper's, Euler "ZYX".
    """

    summary = "compliance control, the active compliance of PD + gravity (S&V 2000, eqs 30-36)"

    def __init__(self, model: RobotModel, frame: str, *, K_Pp, K_Po=1.0, K_D, orientation: str = "ZYX", **task) -> None:
        super().__init__(model, frame, K_Pp=K_Pp, K_Po=K_Po, K_D=K_D, orientation=orientation, **task)


@register_controller
class ImpedanceWithoutForce(ResolvedAcceleration):
    """Inverse dynamics motion control used as impedance control without force
    measurement (Siciliano & Villani 2000, eqs 37–40): the law of
    :class:`ResolvedAcceleration`, whose closed loop under a contact wrench h is

        ẍ_de + K_D ẋ_de + K_P x_de = H⁻¹(φ_e) J B⁻¹ Jᵀ h                        (38)

    i.e. an impedance with the configuration-dependent, coupled apparent mass
    ``M = J⁻ᵀ B J⁻¹ H`` (eq. 40), see :meth:`apparent_inertia`.
    """

    summary = "impedance control without force measurement (S&V 2000, eqs 37-40)"

    def apparent_inertia(self, state: RobotState) -> np.ndarray:
        """The apparent mass of eq. 40 on the task rows.

        For a square task Jacobian ``J⁻ᵀ B J⁻¹ H`` (H = I on the position rows and with
        the quaternion error; H = diag(I, T(φ_e)) with Euler angles); for a redundant arm
        the operational-space inertia ``(J B⁻¹ Jᵀ)⁻¹`` takes the place of ``J⁻ᵀ B J⁻¹``.
        """
        fs = state.frames[self.frame]
        J = fs.J[self._idx]
        Lambda = np.linalg.inv(J @ spd_solve(state.M, J.T, "M(q)"))
        if self.orientation != "quaternion" and self._rot:
            H = np.eye(6)
            H[3:, 3:] = euler_rate_matrix(matrix_to_euler(fs.R, self.orientation), self.orientation)
            H = H[np.ix_(np.arange(6)[self._idx], np.arange(6)[self._idx])]
            return Lambda @ H
        return Lambda


@register_controller
class InnerLoopImpedance(TaskSpaceController):
    """Impedance control with an inner motion loop (Siciliano & Villani 2000, eqs 48–59).

    The compliant frame c follows the impedance between d and c driven by the measured
    wrench (eqs 49 and 56 or 52, see :class:`CompliantFrame`); a stiff inverse dynamics
    motion loop tracks c:

        a_p = p̈_c + K_Dp ṗ_ce + K_Pp p_ce                                    (50)
        a_o = ω̇_c + K_Do ω_ce + K_Po R_e ^eε_ce          (quaternion, eq. 59)
        a_o = T(φ_e)(φ̈_c + K_Do φ̇_ce + K_Po φ_ce) + Ṫ φ̇_e   (Euler, eq. 54)
        τ = B α + C q̇ + F q̇ + g + Jᵀ h,   α = J⁻¹ (a − J̇q̇)                    (41), (10)

    The gains (Gains section) are the impedance of the compliant frame (M_p, D_p, K_p, M_o,
    D_o, K_o, or a damping ratio in place of each damping) and the stiff inner motion loop
    (K_Pp, K_Dp, K_Po, K_Do); ``sensor`` is the force sensor to read (the only one if None).
    Internals: ``p_c``, ``v_c``, ``R_c`` (row-major), ``w_c``.
    """

    summary = "impedance with an inner motion loop and a compliant frame (S&V 2000, eqs 48-59)"
    GAINS = {
        **_COMPLIANT_GAINS,
        "K_Pp": Gain("1/s²", "stiffness of the inner motion loop tracking c (eq. 50; ω_n² of the position error)", MAT3),
        "K_Dp": Gain("1/s", "damping of the inner motion loop (eq. 50; 2 ζ ω_n)", MAT3),
        "K_Po": Gain("1/s²", "rotational stiffness of the inner loop, per unit of ε (quaternion, eq. 59: small-angle "
                     "ω_n² = K_Po/2) or per rad of φ_ce (Euler, eq. 54)", MAT3),
        "K_Do": Gain("1/s", "rotational damping of the inner loop (eqs 54, 59)", MAT3),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        M_p,
        D_p=None,
        K_p,
        M_o=1.0,
        D_o=None,
        K_o=1.0,
        damping_ratio_p: float | None = None,
        damping_ratio_o: float | None = None,
        K_Pp=2500.0,
        K_Dp=100.0,
        K_Po=2500.0,
        K_Do=100.0,
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, **task)
        self.compliant = _compliant_frame(M_p, D_p, K_p, M_o, D_o, K_o, damping_ratio_p, damping_ratio_o,
                                          self.orientation)
        self.K_P = block_gain(K_Pp, K_Po, "K_P", self.rows)
        self.K_D = block_gain(K_Dp, K_Do, "K_D", self.rows)
        self.sensor = sensor

    def _reset(self, obs: Observation) -> None:
        self.compliant.restart()

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        h = obs.wrench(self.sensor)
        c = self.compliant
        c.advance(t, ref, h, self.sample_ok)  # c holds still on a rejected sample
        self.internals = c.as_internals()
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        fs = st.frames[self.frame]
        a = self.task_acceleration(fs, c.reference(ref), self.K_P, self.K_D)
        # ndarray.dot: the BLAS product of @ on these whole arrays, with less overhead per call
        return st.M.dot(self.resolve(st, fs, a)) + st.tau_bias + fs.J.T.dot(h)


@register_controller
class AdmittanceControl(TaskSpaceController):
    """Admittance control: the compliant frame of eqs 49 and 56 (or 52), computed from the
    measured wrench, is handed to a stiff joint position loop, as on a robot that offers
    only a position interface.

        compliant frame c from the impedance between d and c       (eqs 49, 56 / 52)
        q̇_r = J⁺(q_r) (v_c + K_ik e(c, x(q_r))),  q_r ← q_r + T q̇_r  (closed-loop inverse kinematics)
        τ = K_Pj (q_r − q) + K_Dj (q̇_r − q̇) + g(q)                 (servo="position")

    with e = [p_c − p(q_r); R(q_r) ε] the pose error of the kinematic reference; or, on a
    robot with a velocity interface (servo="velocity"), the joint velocity command from the
    measured pose, ``q̇_r = J⁺(q) (v_c + K_ik e(c, x(q)))``, and ``τ = K_Dj (q̇_r − q̇) + g(q)``.
    The servo uses no force compensation and no inverse dynamics: only the gravity model.

    The gains (Gains section) are the admittance (the compliant frame's impedance, as
    :class:`InnerLoopImpedance`'s, a damping ratio in place of each damping), the joint
    servo's and the inverse kinematics'. The servo's gains, where not given, are set per joint
    from its own inertia at ``servo_pose`` (q [rad]; None: the model's home pose; a task gives
    its start), ``K_Pj = ω_j² M_jj``, ``K_Dj = 2 ω_j M_jj``
    (each joint critically damped at the bandwidth ω_j, ``servo_bandwidth``): one scalar for
    every joint would give the Panda's wrist, over a hundred times lighter than its shoulder, a
    damping K_Dj T/M_jj beyond the sampled loop's bound of 2 (at 50 N m s/rad and 1 kHz: 7.5).
    At rest the servo yields to a contact force f by its own compliance, ``J K_Pj⁻¹ Jᵀ f``,
    in series with the compliant frame's (:meth:`servo_compliance`).
    """

    summary = "admittance control: compliant frame fed to a stiff joint position servo"
    GAINS = {
        **_COMPLIANT_GAINS,
        "K_Pj": Gain("N m/rad (N/m on a prismatic joint)", "joint position servo stiffness: K_Pj (q_r − q); None: "
                     "ω_j² M_jj per joint at servo_pose (servo_bandwidth)", MATN),
        "K_Dj": Gain("N m s/rad (N s/m on a prismatic joint)", "joint servo damping: K_Dj (q̇_r − q̇); None: "
                     "2 ω_j M_jj per joint at servo_pose (servo_bandwidth)", MATN),
        "servo_bandwidth": Gain("rad/s", "ω_j of the joint servo where K_Pj or K_Dj is not given: each joint "
                                "critically damped on its own inertia at servo_pose", SCALAR),
        "servo_pose": Gain("rad", "q at which the servo's default gains read M_jj; None: the model's home pose "
                           "(a task file: its start, robot.q0)", "(n,)"),
        "K_ik": Gain("1/s", "closed-loop inverse kinematics gain: q̇_r = J⁺ (v_c + K_ik e)", SCALAR),
        "servo": Gain("—", "'position' (a stiff joint position loop) or 'velocity' (a joint velocity loop, "
                      "τ = K_Dj (q̇_r − q̇) + g)"),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        M_p,
        D_p=None,
        K_p,
        M_o=1.0,
        D_o=None,
        K_o=1.0,
        damping_ratio_p: float | None = None,
        damping_ratio_o: float | None = None,
        K_Pj=None,
        K_Dj=None,
        servo_bandwidth: float = 60.0,
        servo_pose=None,
        K_ik: float = 50.0,
        servo: str = "position",
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, **task)
        if servo not in ("position", "velocity"):
            raise ConfigError(f"servo: expected 'position' or 'velocity', got {servo!r}")
        self.servo = servo
        self.compliant = _compliant_frame(M_p, D_p, K_p, M_o, D_o, K_o, damping_ratio_p, damping_ratio_o,
                                          self.orientation)
        self.servo_bandwidth = positive(servo_bandwidth, "servo_bandwidth")
        if K_Pj is None or K_Dj is None:
            q_servo = model.q_home if servo_pose is None else as_vector(servo_pose, model.nq, "servo_pose")
            inertia = np.diag(model.state(q_servo, np.zeros(model.nq), dynamics=True).M).copy()
            w = self.servo_bandwidth
            K_Pj = np.diag(w * w * inertia) if K_Pj is None else K_Pj
            K_Dj = np.diag(2.0 * w * inertia) if K_Dj is None else K_Dj
        self.K_Pj = gain_matrix(K_Pj, model.nq, "K_Pj")
        self.K_Dj = gain_matrix(K_Dj, model.nq, "K_Dj")
        self.K_ik = positive(K_ik, "K_ik")
        self.sensor = sensor
        self._q_r = np.zeros(model.nq)
        self._qd_r = np.zeros(model.nq)

    def servo_compliance(self, q, direction) -> float:
        """The position servo's static compliance [m/N] along the unit ``direction`` (3,) in W
        at q [rad]: ``uᵀ J_p K_Pj⁻¹ J_pᵀ u``, how far the frame yields per newton of a contact
        force along u while q_r holds (the servo balances ``K_Pj (q_r − q) = −Jᵀ f``; gravity
        is compensated); 0 for the velocity servo, which has no position stiffness."""
        if self.servo != "position":
            return 0.0
        u = np.asarray(direction, dtype=float)
        J = self.model.state(np.asarray(q, dtype=float), np.zeros(self.model.nq), (self.frame,)).frames[self.frame].J[:3]
        g = J.T @ u
        return float(g @ np.linalg.solve(self.K_Pj, g))

    def _reset(self, obs: Observation) -> None:
        self.compliant.restart()
        self._q_r = np.array(obs.q, dtype=float)
        self._qd_r = np.zeros(self.model.nq)

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        h = obs.wrench(self.sensor)
        c = self.compliant
        dt = c.advance(t, ref, h, self.sample_ok)  # c holds still on a rejected sample
        # state(), not control_state(): the state at q_r below is a second call on the model,
        # which would overwrite a control state's g before the servo reads it
        st = self.model.state(obs.q, obs.qd, self.frames)
        # closed-loop inverse kinematics on the controller's own model: from the kinematic
        # reference q_r (position servo) or from the measured q (velocity servo)
        if self.servo == "velocity":
            kin = st.frames[self.frame]
            self._q_r = np.array(st.q)
        else:
            kin = self.model.state(self._q_r, self._qd_r, self.frames).frames[self.frame]
        e = np.zeros(6)
        e[:3] = c.p - kin.p
        e[3:] = quaternion_error_world(kin.R, c.R)
        v = np.concatenate([c.v, c.w])
        i = self._idx
        J = kin.J[i]
        JJt = J @ J.T
        lam2 = self.damping_squared(JJt)
        if lam2:
            JJt[np.diag_indices_from(JJt)] += lam2
        self._qd_r = J.T @ spd_solve(JJt, v[i] + self.K_ik * e[i], "J Jᵀ (inverse kinematics)")
        self._q_r = self._q_r + dt * self._qd_r
        self.internals = dict(c.as_internals(), q_r=self._q_r.copy())
        if self.servo == "velocity":
            return self.K_Dj @ (self._qd_r - st.qd) + st.g
        return self.K_Pj @ (self._q_r - st.q) + self.K_Dj @ (self._qd_r - st.qd) + st.g


__all__ = ["ComplianceControl", "ImpedanceWithoutForce", "InnerLoopImpedance", "AdmittanceControl"]

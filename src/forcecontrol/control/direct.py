"""Direct force control (Siciliano & Villani 2000, §4): force and moment regulation with
static or dynamic model-based compensation (eqs 60–69), and parallel force/position control,
static and dynamic (eqs 70–76), with moment/orientation parallel control (Fig. 6).

Errors: Δf = f_d − f, Δμ = μ_d − μ (eqs 62–63), from the measured wrench the robot exerts.

Every step's matrix–vector products are ``A.dot(x)``, the BLAS product (gemv) that ``A @ x``
calls for a whole C- or F-ordered A (a gain, M, J or their transposes), with less overhead
per call (tests/test_six_dof_speed_paths.py). Products on other views (the task rows' block
of J) keep ``@``: on a strided view ``@`` and ``dot`` can differ in the last bit; a negated
gain stays ``(−K) x`` (``(−K).dot(x)`` or ``−K @ x``), never ``−(K x)``, which can differ in the
sign of a zero.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from .._linalg import solve
from .._validation import gain_matrix, positive
from ..errors import ConfigError
from ..robots.base import RobotModel
from ..spatial import euler_rate_matrix, euler_rate_matrix_dot, exp_so3, matrix_to_euler
from ..spatial.orientation_errors import _quaternion_error_world
from ..spatial.skew import cross
from .signals import Observation, Reference
from .task_space import TaskSpaceController, wrap_angle
from .base import register_controller
from .gains import MAT3, MATN, SCALAR, Gain, gain_or_parameter


def _orientation_error(R_e: np.ndarray, R_r) -> np.ndarray:
    """(3,) R_e ε_re in W (eqs 22, 28): :func:`~forcecontrol.spatial.quaternion_error_world`'s
    kernel, for R_e of the model's kinematics and R_r a reference that ``Controller.step``
    has checked, or this law's product of one (the function's checks are for other callers;
    a non-finite entry gives a non-finite torque, which the torque check refuses)."""
    R = R_r if type(R_r) is np.ndarray else np.asarray(R_r, dtype=float)
    return np.array(_quaternion_error_world(R_e, R))


def _compensation(value: str) -> str:
    if value not in ("static", "dynamic"):
        raise ConfigError(f"compensation: expected 'static' or 'dynamic', got {value!r}")
    return value


def _diagonal(K: np.ndarray, field: str, why: str) -> np.ndarray:
    """The diagonal of a diagonal gain matrix, or a ConfigError naming the field."""
    if np.any(np.abs(K - np.diag(np.diag(K))) > 1e-12 * max(1.0, float(np.max(np.abs(K))))):
        raise ConfigError(f"{field}: expected a scalar or diagonal gain {why}, got {K.tolist()}")
    return np.diag(K).copy()


def _force_loop_design(parameter: str, compensation: str, frequency, stiffness, given: dict, sets: str):
    """Check a force-loop frequency's companions (``parameter`` its name): dynamic
    compensation, a stiffness estimate, none of the gains it sets given (``given``: name →
    value). (ω, k̂), or None when no frequency is given (a stiffness estimate is then unused,
    so that a task can state it before the frequency, override by override)."""
    if frequency is None:  # a stiffness estimate alone is a fact about the contact, unused
        return None
    for name, value in given.items():
        gain_or_parameter(value, name, frequency, parameter)
    if compensation != "dynamic":
        raise ConfigError(f"{parameter}: the closed form that sets {sets} holds for compensation='dynamic' only "
                          f"(the static law's loop goes through the robot's own inertia), got {compensation!r}")
    if stiffness is None:
        raise ConfigError(f"stiffness_estimate: {parameter} needs the contact's stiffness estimate k̂ [N/m], got None")
    return positive(frequency, parameter), positive(stiffness, "stiffness_estimate")


def crossover_integral_gain(omega_c: float, k_hat: float, K_P: float, K_D: float, K_F: float = 0.0) -> float:
    """K_I [1/(kg s)] that puts the crossover of the force loop of :class:`ForceRegulation`
    (dynamic compensation) at ω_c [rad/s] on a contact of stiffness k̂ [N/m], per axis:
    ``|L(jω_c)| = 1`` with ``L(s) = k̂ (K_F s + K_I) / (s (s² + K_D s + K_P))``, i.e.

        K_I = √( ω_c² ((K_P − ω_c²)² + (K_D ω_c)²) / k̂² − K_F² ω_c² ).
    """
    radicand = omega_c**2 * ((K_P - omega_c**2) ** 2 + (K_D * omega_c) ** 2) / k_hat**2 - (K_F * omega_c) ** 2
    if radicand <= 0.0:
        raise ConfigError(f"force_crossover: the proportional gain K_Fp = {K_F:g} alone puts the crossover above "
                          f"{omega_c:g} rad/s on k̂ = {k_hat:g} N/m; lower K_Fp or raise force_crossover")
    return float(np.sqrt(radicand))


def second_order_bandwidth_factor(zeta: float) -> float:
    """ω_b / ω_n of ``ω_n² / (s² + 2 ζ ω_n s + ω_n²)``, its −3 dB frequency over its natural
    frequency: ``√(1 − 2ζ² + √(4ζ⁴ − 4ζ² + 2))`` (1 at ζ = 1/√2, 0.644 at ζ = 1)."""
    return float(np.sqrt(1.0 - 2.0 * zeta**2 + np.sqrt(4.0 * zeta**4 - 4.0 * zeta**2 + 2.0)))


class _ForceLoop(TaskSpaceController):
    """Shared parts: the measured wrench, the control period, the force/moment errors."""

    sensor: str | None
    _t_prev: float | None

    def _period(self, t: float) -> float:
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        return dt

    def _reset(self, obs: Observation | None) -> None:
        self._t_prev = None
        self._started = False


@register_controller
class ForceRegulation(_ForceLoop):
    """Force and moment regulation through a compliant frame c set by a PI action on the
    force error (Siciliano & Villani 2000, eqs 60–69).

    The force loop (eqs 64, 65), with integrators started so that c starts at the end
    effector (p_c(0) = p_e(0), φ_c(0) = φ_e(0)):

        p_c = K_Pp⁻¹ (K_Fp Δf + K_Ip ∫Δf dt),    φ_c = K_Po⁻¹ (K_Fo Δμ_φ + K_Io ∫Δμ_φ dt)

    Reading of eq. 65: the moment error enters in Euler-angle coordinates,
    ``Δμ_φ = Tᵀ(φ_e) Δμ``. Eq. 61 balances, at rest, ``K_Po φ_ce = Tᵀ(φ_e)(μ − μ_d)``: the
    orientation loop acts on the generalised moment Tᵀμ, so the PI action must act on the
    same coordinates for every axis to close with the right sign (with Δμ itself, a moment
    about the base z axis would drive the roll angle φ_3, which for a tool pointing down
    does not turn about z at all, and the integrator would wind up). Where T = I the two
    readings coincide.

    ``compensation="static"`` (eqs 60, 61 with 24):

        γ_p = K_Pp p_ce + f_d,   γ_o = T⁻ᵀ(φ_e) K_Po φ_ce + μ_d,   τ = Jᵀ γ − K_D q̇ + g

    ``compensation="dynamic"`` (eqs 68, 69 with 41 and 10):

        a_p = −K_Dp ṗ_e + K_Pp p_ce,   a_o = T(φ_e)(−K_Do φ̇_e + K_Po φ_ce) + Ṫ φ̇_e,
        τ = B α + C q̇ + F q̇ + g + Jᵀ h

    At steady state f = f_d and μ = μ_d when the desired wrench has components only along
    the constrained directions (eqs 66, 67). The orientation error is Euler ("ZYX" by
    default, as in the paper); with "quaternion", φ_c is a rotation vector composing
    ``R_c = exp(φ_c − φ_c(0)) R_e(0)`` and the errors are R_e ε_ce.

    The units of the gains depend on the compensation (Gains section): K_Pp is a stiffness
    [N/m] in the static law and an acceleration gain [1/s²] in the dynamic one, and the force
    gains follow (K_Fp Δf is a force [N] in the static law, an acceleration [m/s²] in the
    dynamic one).

    Tuning by crossover (dynamic compensation): with an exact model and the measured wrench,
    eq. 41 cancels the dynamics and the contact wrench, so that along a constrained axis
    ``p̈_e = −K_Dp ṗ_e + K_Pp (p_c − p_e)``; on a contact ``f = k̂ (p_e − p_s)`` the force
    loop is then ``L(s) = k̂ (K_Fp s + K_Ip) / (s (s² + K_Dp s + K_Pp))`` and
    ``f/f_d = L/(1 + L)``. ``force_crossover`` = ω_c with ``stiffness_estimate`` = k̂ sets
    K_Ip so that ``|L(jω_c)| = 1``,

        K_Ip = √( ω_c² ((K_Pp − ω_c²)² + (K_Dp ω_c)²) / k̂² − K_Fp² ω_c² )

    (per axis; K_Pp, K_Dp, K_Fp scalar or diagonal, :func:`crossover_integral_gain`). Where
    the motion loop is fast (ω_c ≪ √K_Pp) ``L ≈ k̂ K_Ip / (K_Pp s)`` and the force follows
    f_d as a first-order lag of time constant 1/ω_c. The −3 dB bandwidth of f/f_d is ω_c
    only in that limit: the motion loop's phase lag at ω_c raises it (by about a quarter at
    ω_c = √K_Pp/10 with K_Dp = 2 √K_Pp), which is why the crossover, exact for any loop, is
    the parameter. Assumes the contact's damping, the sensor's delay and filter, and the
    model's errors negligible at ω_c. Not offered for the static law: there the loop goes
    through the robot's configuration-dependent inertia.

    Sensor faults and anti-windup (``docs/safety.md``): the integrals advance by
    ``ΔI = δt Δf`` with ``δt = integration_step(dt)``: dt, or 0 on a sample whose reading the
    sensor guard rejected and on a step that follows a command clipped at the effort limit
    (clamping by conditional integration: ``I_{k+1} = I_k`` while the command saturates), so
    that the integral, hence p_c and φ_c, stays where the last unsaturated good sample left it.
    """

    summary = "force and moment regulation, static or dynamic compensation (S&V 2000, eqs 60-69)"
    GAINS = {
        "compensation": Gain("—", "'static' (eqs 60, 61 with 24: PD + gravity) or 'dynamic' (eqs 68, 69 with 41: "
                             "inverse dynamics)"),
        "K_Pp": Gain.by_mode({"static": "N/m", "dynamic": "1/s²"}, "translational stiffness of the compliant frame: "
                             "γ_p = K_Pp p_ce (static) or a_p = K_Pp p_ce − K_Dp ṗ_e (dynamic)", form=MAT3),
        "K_Fp": Gain.by_mode({"static": "1", "dynamic": "1/kg"}, "proportional force gain: K_Pp p_c = K_Fp Δf + "
                             "K_Ip ∫Δf dt (eq. 64)", form=MAT3),
        "K_Ip": Gain.by_mode({"static": "1/s", "dynamic": "1/(kg s)"}, "integral force gain of eq. 64; dynamic: may "
                             "be set by force_crossover", form=MAT3),
        "K_Po": Gain.by_mode({"static": "N m/rad", "dynamic": "1/s²"}, "rotational stiffness of the compliant frame "
                             "(eqs 61, 69), per rad of φ_ce (Euler) or per unit of ε (quaternion: small-angle K_Po/2)",
                             form=MAT3),
        "K_Fo": Gain.by_mode({"static": "1", "dynamic": "1/(kg m²)"}, "proportional moment gain: K_Po φ_c = K_Fo Δμ_φ "
                             "+ K_Io ∫Δμ_φ dt (eq. 65)", form=MAT3),
        "K_Io": Gain.by_mode({"static": "1/s", "dynamic": "1/(kg m² s)"}, "integral moment gain of eq. 65", form=MAT3),
        "K_D": Gain("N m s/rad (N s/m on a prismatic joint)", "static only: joint damping −K_D q̇ (eq. 24); None: 1",
                    MATN, fallback=1.0),
        "K_Dp": Gain("1/s", "dynamic only: translational damping −K_Dp ṗ_e (eq. 68); None: 1", MAT3, fallback=1.0),
        "K_Do": Gain("1/s", "dynamic only: rotational damping (eq. 69)", MAT3),
        "force_crossover": Gain("rad/s", "dynamic only: the crossover ω_c (|L(jω_c)| = 1) of the force loop on a "
                                "contact of stiffness stiffness_estimate; sets K_Ip (closed form and assumptions in "
                                "the docstring)", SCALAR, sets=("K_Ip",)),
        "stiffness_estimate": Gain("N/m", "k̂, the contact stiffness that force_crossover is designed for (unused without it)",
                                   SCALAR),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        compensation: str = "static",
        K_Pp,
        K_Fp,
        K_Ip=None,
        K_Po=1.0,
        K_Fo=0.0,
        K_Io=1.0,
        K_D=None,
        K_Dp=None,
        K_Do=1.0,
        force_crossover: float | None = None,
        stiffness_estimate: float | None = None,
        orientation: str = "ZYX",
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, orientation=orientation, **task)
        self.compensation = _compensation(compensation)
        self.K_Pp, self.K_Po = gain_matrix(K_Pp, 3, "K_Pp"), gain_matrix(K_Po, 3, "K_Po")
        self.K_Fp = gain_matrix(K_Fp, 3, "K_Fp", allow_zero=True)
        design = _force_loop_design("force_crossover", compensation, force_crossover, stiffness_estimate,
                                    {"K_Ip": K_Ip}, "K_Ip")
        if design is not None:
            why = "with force_crossover (the closed form is per axis)"
            K_Ip = np.diag([
                crossover_integral_gain(design[0], design[1], kp, kd, kf)
                for kp, kd, kf in zip(_diagonal(self.K_Pp, "K_Pp", why),
                                      _diagonal(gain_matrix(1.0 if K_Dp is None else K_Dp, 3, "K_Dp"), "K_Dp", why),
                                      _diagonal(self.K_Fp, "K_Fp", why))
            ])
        elif K_Ip is None:
            raise ConfigError("K_Ip: expected an integral force gain, or force_crossover (dynamic), got neither")
        self.K_Ip = gain_matrix(K_Ip, 3, "K_Ip")
        self.K_Fo = gain_matrix(K_Fo, 3, "K_Fo", allow_zero=True)
        self.K_Io = gain_matrix(K_Io, 3, "K_Io")
        if compensation == "static":
            self.K_D = gain_matrix(1.0 if K_D is None else K_D, model.nq, "K_D")
        else:
            self.K_Dp = gain_matrix(1.0 if K_Dp is None else K_Dp, 3, "K_Dp")
            self.K_Do = gain_matrix(K_Do, 3, "K_Do")
        self.sensor = sensor
        self._reset(None)

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        dt = self._period(t)
        h = obs.wrench(self.sensor)
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        fs = st.frames[self.frame]
        dh = ref.h_d - h  # [Δf; Δμ] (eqs 62, 63)
        df, dmu = dh[:3], dh[3:]
        quat = self.orientation == "quaternion"
        phi_e = None if (quat or not self._rot) else matrix_to_euler(fs.R, self.orientation)
        # T(φ_e), once a step: the moment error's coordinates here, eq. 61 or 69 below
        T_e = None if phi_e is None else euler_rate_matrix(phi_e, self.orientation)
        if T_e is not None:  # the moment error in Euler-angle coordinates (see the docstring)
            dmu = T_e.T.dot(dmu)
        if not self._started:  # integrators start so that c coincides with e
            self._started = True
            self._If = np.linalg.solve(self.K_Ip, self.K_Pp @ fs.p - self.K_Fp @ df)
            self._R0 = fs.R.copy()
            phi0 = np.zeros(3) if phi_e is None else phi_e
            self._Io = np.linalg.solve(self.K_Io, self.K_Po @ phi0 - self.K_Fo @ dmu)
        di = self.integration_step(dt)  # 0 on a rejected sample or a saturated command
        self._If = self._If + di * df
        self._Io = self._Io + di * dmu
        # LAPACK's gesv, as np.linalg.solve calls it, without its Python-level checks
        p_c = solve(self.K_Pp, self.K_Fp.dot(df) + self.K_Ip.dot(self._If), "K_Pp")  # eq. 64
        phi_c = solve(self.K_Po, self.K_Fo.dot(dmu) + self.K_Io.dot(self._Io), "K_Po")  # eq. 65
        self.internals = {"p_c": p_c, "phi_c": phi_c}
        p_ce = p_c - fs.p
        i = self._idx
        if quat:
            o_ce = _orientation_error(fs.R, exp_so3(phi_c) @ self._R0)
        elif self._rot:
            o_ce = wrap_angle(phi_c - phi_e)
        else:
            o_ce = np.zeros(3)
        if self.compensation == "static":
            gamma = np.zeros(6)
            gamma[:3] = self.K_Pp.dot(p_ce) + ref.h_d[:3]  # eq. 60
            if quat:
                gamma[3:] = self.K_Po.dot(o_ce) + ref.h_d[3:]
            elif T_e is not None:  # Euler angles
                gamma[3:] = solve(T_e.T, self.K_Po.dot(o_ce), "T(φ_e)") + ref.h_d[3:]  # eq. 61
            return fs.J[i].T @ gamma[i] - self.K_D.dot(st.qd) + st.g  # eq. 24
        a = np.zeros(6)
        a[:3] = -self.K_Dp @ fs.v[:3] + self.K_Pp.dot(p_ce)  # eq. 68
        if quat:
            a[3:] = -self.K_Do @ fs.v[3:] + self.K_Po.dot(o_ce)
        elif T_e is not None:  # Euler angles: phi_e is set
            phi_e_set = cast(np.ndarray, phi_e)
            phid_e = solve(T_e, fs.v[3:], "T(φ_e)")
            a[3:] = T_e.dot((-self.K_Do).dot(phid_e) + self.K_Po.dot(o_ce)) + euler_rate_matrix_dot(phi_e_set, phid_e, self.orientation).dot(phid_e)  # eq. 69
        return st.M.dot(self.resolve(st, fs, a[i])) + st.tau_bias + fs.J.T.dot(h)  # eq. 41


@register_controller
class ParallelForcePosition(_ForceLoop):
    """Parallel force/position control (Siciliano & Villani 2000, eqs 70–76; Chiaverini &
    Sciavicco 1993): the compliant displacement p_c from the force loop is composed with the
    desired position, ``p_r = p_c + p_d`` (eq. 70).

    ``compensation="static"`` (eqs 64, 71, 72): ``p_c = K_Pp⁻¹ (K_Fp Δf + K_Ip ∫Δf dt)``,
    ``γ_p = K_Pp (p_r − p_e) + f_d``, ``τ = J_pᵀ γ_p + J_oᵀ γ_o − K_D q̇ + g``, with the
    orientation regulated by eq. 28, ``γ_o = K_Po R_e ε_de``, when the task has rotational
    rows.

    ``compensation="dynamic"`` (eqs 73–76 with 41):

        K_Ap p̈_c + K_Vp ṗ_c = Δf,   p_c(0) = ṗ_c(0) = 0                          (76)
        a_p = p̈_r + K_Dp (ṗ_r − ṗ_e) + K_Pp (p_r − p_e)                         (73)

    and, for the rotational rows, moment/orientation parallel control (Fig. 6): a compliant
    rotation R_c with angular velocity ω_c from ``K_Ao ω̇_c + K_Vo ω_c = Δμ``, R_c(0) = I,
    composed as ``R_r = R_c R_d``, ``ω_r = ω_c + R_c ω_d``, tracked by eq. 22:
    ``a_o = ω̇_r + K_Do (ω_r − ω_e) + K_Po R_e ε_er``. Without K_Ao the orientation is pure
    motion control (R_r = R_d). The integral action on the force (and moment) error takes
    f → f_d along the constrained directions while p_e → p_d along the free ones.

    The units of the gains depend on the compensation (Gains section): K_Pp is a stiffness
    [N/m] in the static law and an acceleration gain [1/s²] in the dynamic one; eq. 76's K_Ap
    is a mass [kg = N s²/m] and K_Vp a damping [N s/m].

    Tuning by bandwidth (dynamic compensation): with an exact model and the measured wrench,
    eq. 41 cancels the dynamics and the contact wrench, so that the motion error
    e = p_r − p_e obeys ``ë + K_Dp ė + K_Pp e = 0`` whatever the force: once its transient
    has decayed, p_e = p_r = p_c + p_d. On a contact ``f = k̂ (p_e − p_s)`` eq. 76 is then the
    mass–damper–spring ``K_Ap p̈_c + K_Vp ṗ_c + k̂ p_c = f_d − k̂ (p_d − p_s)``, and

        f / f_d = ω_n² / (s² + 2 ζ_f ω_n s + ω_n²),   ω_n = √(k̂ / K_Ap),   ζ_f = K_Vp / (2 √(k̂ K_Ap)).

    ``force_bandwidth`` = ω_b (the −3 dB frequency of f/f_d), ``force_damping_ratio`` = ζ_f
    (default 1: no overshoot) and ``stiffness_estimate`` = k̂ set
    ``K_Ap = k̂ β²/ω_b²`` and ``K_Vp = 2 ζ_f √(k̂ K_Ap)``, with ``β = ω_b/ω_n =
    √(1 − 2ζ_f² + √(4ζ_f⁴ − 4ζ_f² + 2))`` (:func:`second_order_bandwidth_factor`), isotropic.
    Assumes the contact's damping c (it adds to K_Vp: ζ_f grows by c/(2√(k̂ K_Ap))), the
    sensor's delay and filter, and the model's errors negligible, and the motion loop's
    transient decayed. Not offered for the static law (its loop goes through the robot's
    inertia).

    Sensor faults and anti-windup (``docs/safety.md``): the integral ∫Δf (static) and the
    compliant states (p_c, ṗ_c, R_c, ω_c of eq. 76 and Fig. 6, whose ṗ_c integrates Δf: eq.
    76 has no spring) advance by ``δt = integration_step(dt)``: dt, or 0 on a sample whose
    reading the sensor guard rejected and on a step that follows a command clipped at the
    effort limit (clamping by conditional integration: ``x_{k+1} = x_k`` while the command
    saturates). A rejected 10 kN spike thus leaves p_c where it was.
    """

    summary = "parallel force/position control, static or dynamic, with moment/orientation parallel control (S&V 2000, eqs 70-76, Fig. 6)"
    GAINS = {
        "compensation": Gain("—", "'static' (eqs 64, 71, 72: PD + gravity) or 'dynamic' (eqs 73-76 with 41: inverse "
                             "dynamics)"),
        "K_Pp": Gain.by_mode({"static": "N/m", "dynamic": "1/s²"}, "position stiffness: γ_p = K_Pp (p_r − p_e) + f_d "
                             "(static, eq. 71) or the K_Pp (p_r − p_e) of a_p (dynamic, eq. 73)", form=MAT3),
        "orientation": Gain("—", "'quaternion' only: parallel control uses the quaternion error (eq. 22)"),
        "K_Po": Gain.by_mode({"static": "N m/rad", "dynamic": "1/s²"}, "orientation stiffness on the quaternion error "
                             "(eqs 28, 22): per unit of ε, small-angle stiffness K_Po/2 per rad", form=MAT3),
        "K_Dp": Gain("1/s", "dynamic only: position damping K_Dp (ṗ_r − ṗ_e) of eq. 73", MAT3),
        "K_Do": Gain("1/s", "dynamic only: orientation damping K_Do (ω_r − ω_e)", MAT3),
        "K_D": Gain("N m s/rad (N s/m on a prismatic joint)", "static only: joint damping −K_D q̇ (eq. 72); None: 1",
                    MATN, fallback=1.0),
        "K_Fp": Gain("1", "static only: proportional force gain, K_Pp p_c = K_Fp Δf + K_Ip ∫Δf dt (eq. 64)", MAT3),
        "K_Ip": Gain("1/s", "static only: integral force gain of eq. 64", MAT3),
        "K_Ap": Gain("kg", "dynamic only: the compliant displacement's mass in K_Ap p̈_c + K_Vp ṗ_c = Δf (eq. 76); "
                     "None: 1, or set by force_bandwidth", MAT3, fallback=1.0),
        "K_Vp": Gain("N s/m", "dynamic only: its damping in eq. 76 (ṗ_c integrates Δf/K_Vp at low frequency); None: 1, "
                     "or set by force_bandwidth", MAT3, fallback=1.0),
        "K_Ao": Gain("kg m²", "dynamic only: the compliant rotation's inertia in K_Ao ω̇_c + K_Vo ω_c = Δμ (Fig. 6); "
                     "None: no moment loop (R_r = R_d)", MAT3),
        "K_Vo": Gain("N m s/rad", "dynamic only: its damping (Fig. 6)", MAT3),
        "force_bandwidth": Gain("rad/s", "dynamic only: the −3 dB bandwidth ω_b of f/f_d on a contact of stiffness "
                                "stiffness_estimate; sets K_Ap and K_Vp (closed form and assumptions in the docstring)",
                                SCALAR, sets=("K_Ap", "K_Vp")),
        "force_damping_ratio": Gain("1", "with force_bandwidth: the damping ratio ζ_f of f/f_d", SCALAR, fallback=1.0),
        "stiffness_estimate": Gain("N/m", "k̂, the contact stiffness that force_bandwidth is designed for (unused without it)",
                                   SCALAR),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        compensation: str = "dynamic",
        K_Pp,
        K_Po=1.0,
        K_Dp=1.0,
        K_Do=1.0,
        K_D=None,
        K_Fp=0.0,
        K_Ip=1.0,
        K_Ap=None,
        K_Vp=None,
        K_Ao=None,
        K_Vo=1.0,
        force_bandwidth: float | None = None,
        force_damping_ratio: float | None = None,
        stiffness_estimate: float | None = None,
        orientation: str = "quaternion",
        sensor: str | None = None,
        **task,
    ) -> None:
        if orientation != "quaternion":
            raise ConfigError(f"orientation: parallel control uses the quaternion error (eq. 22), got {orientation!r}")
        super().__init__(model, frame, orientation="quaternion", **task)
        self.compensation = _compensation(compensation)
        self.K_Pp, self.K_Po = gain_matrix(K_Pp, 3, "K_Pp"), gain_matrix(K_Po, 3, "K_Po")
        self.K_Dp, self.K_Do = gain_matrix(K_Dp, 3, "K_Dp"), gain_matrix(K_Do, 3, "K_Do")
        if compensation == "static":
            self.K_D = gain_matrix(1.0 if K_D is None else K_D, model.nq, "K_D")
            self.K_Fp = gain_matrix(K_Fp, 3, "K_Fp", allow_zero=True)
            self.K_Ip = gain_matrix(K_Ip, 3, "K_Ip")
        design = _force_loop_design("force_bandwidth", compensation, force_bandwidth, stiffness_estimate,
                                    {"K_Ap": K_Ap, "K_Vp": K_Vp}, "K_Ap and K_Vp")
        if design is None and force_damping_ratio is not None:
            raise ConfigError(f"force_damping_ratio: used only with force_bandwidth, got {force_damping_ratio!r} without it")
        if design is not None:
            omega_b, k_hat = design
            zeta_f = 1.0 if force_damping_ratio is None else positive(force_damping_ratio, "force_damping_ratio")
            K_Ap = k_hat * (second_order_bandwidth_factor(zeta_f) / omega_b) ** 2
            K_Vp = 2.0 * zeta_f * np.sqrt(k_hat * K_Ap)
        if compensation != "static":
            self.K_Ap_inv = np.linalg.inv(gain_matrix(1.0 if K_Ap is None else K_Ap, 3, "K_Ap"))
            self.K_Vp = gain_matrix(1.0 if K_Vp is None else K_Vp, 3, "K_Vp")
            self.K_Ao_inv = None if K_Ao is None else np.linalg.inv(gain_matrix(K_Ao, 3, "K_Ao"))
            self.K_Vo = gain_matrix(K_Vo, 3, "K_Vo")
        self.sensor = sensor
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        super()._reset(obs)
        self._If = np.zeros(3)
        self._pc, self._vc = np.zeros(3), np.zeros(3)
        self._Rc, self._wc = np.eye(3), np.zeros(3)

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        dt = self._period(t)
        h = obs.wrench(self.sensor)
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        fs = st.frames[self.frame]
        dh = ref.h_d - h  # [Δf; Δμ]
        df, dmu = dh[:3], dh[3:]
        i = self._idx
        dt = self.integration_step(dt)  # 0 on a rejected sample or a saturated command
        if self.compensation == "static":
            self._If = self._If + dt * df
            p_c = solve(self.K_Pp, self.K_Fp.dot(df) + self.K_Ip.dot(self._If), "K_Pp")  # eq. 64 (LAPACK's gesv)
            self.internals = {"p_c": p_c}
            gamma = np.zeros(6)
            gamma[:3] = self.K_Pp.dot(p_c + ref.p_d - fs.p) + ref.h_d[:3]  # eqs 70, 71
            if self._rot:
                gamma[3:] = self.K_Po.dot(_orientation_error(fs.R, ref.R_d))  # eq. 28
            return fs.J[i].T @ gamma[i] - self.K_D.dot(st.qd) + st.g  # eq. 72
        # eq. 76, semi-implicit Euler over the control period
        ac = self.K_Ap_inv.dot(df - self.K_Vp.dot(self._vc))
        self._vc = self._vc + dt * ac
        self._pc = self._pc + dt * self._vc
        p_r, v_r, a_r = self._pc + ref.p_d, self._vc + ref.v_d, ac + ref.a_d  # eqs 70, 74, 75
        a = np.zeros(6)
        a[:3] = a_r + self.K_Dp.dot(v_r - fs.v[:3]) + self.K_Pp.dot(p_r - fs.p)  # eq. 73
        internals = {"p_c": self._pc.copy(), "v_c": self._vc.copy()}
        if self._rot:
            R_r, w_r, wd_r = ref.R_d, ref.w_d, ref.wd_d
            if self.K_Ao_inv is not None:  # Fig. 6
                wdc = self.K_Ao_inv.dot(dmu - self.K_Vo.dot(self._wc))
                self._wc = self._wc + dt * wdc
                self._Rc = exp_so3(dt * self._wc) @ self._Rc
                Rw = self._Rc.dot(ref.w_d)
                R_r, w_r = self._Rc @ ref.R_d, self._wc + Rw
                wd_r = wdc + self._Rc.dot(ref.wd_d) + cross(self._wc, Rw)  # np.cross's products, without its axis handling
                internals.update(R_c=self._Rc.ravel().copy(), w_c=self._wc.copy())
            a[3:] = wd_r + self.K_Do.dot(w_r - fs.v[3:]) + self.K_Po.dot(_orientation_error(fs.R, R_r))  # eq. 22
        self.internals = internals
        return st.M.dot(self.resolve(st, fs, a[i])) + st.tau_bias + fs.J.T.dot(h)  # eq. 41


__all__ = ["ForceRegulation", "ParallelForcePosition"]

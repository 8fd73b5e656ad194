"""Linear models of every scheme's force loop along one contact normal n.

One plant, every law. Along the unit normal n (pointing into the environment, the way the
robot pushes) the robot is its apparent mass ``Λ_n = 1/(nᵀ J M⁻¹ Jᵀ n)`` [kg] at the
configuration (:func:`apparent_mass_along`), with the viscous damping b [N s/m] it has
along n, driven by the force u [N] that the commanded torque exerts along n (``τ = Jᵀ u n``)
through the actuators' first-order lag T [s], and pressed on an environment of stiffness
k [N/m] and damping c [N s/m]. In deviations from a rest point (x [m] the tip's position
along n, v = ẋ [m/s], f [N] the force the robot exerts along n):

    Λ_n v̇ = u_a − b v − f,    f = k x + c v,    T u̇_a + u_a = u   (u_a = u when T = 0)   (P)

The force sensor reports f_m, f low-passed by the first-order filter of cutoff f_c and
delayed by d control periods; the law reads f_m, x and v at the sample (and, for Ohkami's
disturbance feedback, the accelerometer's a_m) and commands u, which reaches the plant
after the actuators' delay.

Continuous time (``LoopTiming.period_s`` None): (P) as is; the filter
``1/(1 + s/(2π f_c))``; the delays as third-order Padé approximants.

Discrete time (period T_s): the plant (P) discretised with a zero-order hold
(``control.c2d(..., "zoh")``): the simulator holds the command over the period and
integrates the lag exactly (:mod:`forcecontrol.sim.actuators`). The sensor as
:class:`~forcecontrol.sim.signal.LowPass` and :class:`~forcecontrol.sim.signal.DelayLine`
run it at the control rate (:class:`~forcecontrol.sim.sensors.ForceSensor`: low-pass, then
delay): ``F(z) = α z/(z − (1 − α))``, ``α = 1 − e^{−2π f_c T_s}``, then ``z^{−d}``. The
laws as the controllers code them: integrals ``I_k = I_{k−1} + T_s e_k`` (the sample
counted at once), derivatives ``(e_k − e_{k−1})/T_s``, the compliant frames by
semi-implicit Euler (velocity first, then position).

The law of each scheme (:func:`force_loop_model` dispatches on the controller's type)
maps the reference r (f_d or x_d), f_m, x and v to u; it is derived in the docstring of its
builder below (``_law_*``) with the paper's equation numbers. Inverse-dynamics laws are
taken with an exact model (Λ̂_n = Λ_n, b̂ = b, the measured wrench compensated as
measured): what is left of the robot in their loop is the difference between the delayed,
filtered force they compensate and the true one, divided by Λ_n. The active observer
(Park & Khatib 2005) is modelled as :class:`~forcecontrol.control.MultiContactForceControl`
runs it, its compensation of the measured force (eq. 13) going through the actuators'
delay with the command (:func:`_active_observer_model`).

The open loop L is broken at the measured force f_m where the law reads it (every use of
it at once: the force error and any compensation of the contact force), or, for a law
that reads no force (compliance, impedance without force measurement), at the command u:
``L = −(the return of a signal injected there)``, so that ``control.feedback(L, 1)`` has
the closed loop's characteristic polynomial. The closed loop is the true contact force
over the reference, f/f_d [N/N] or f/x_d [N/m].

Not modelled: the rotational rows and the tangential directions (the normal is taken
decoupled: gains diagonal along n; an inverse-dynamics law with an exact model decouples
it exactly, a joint-space gain is projected on n at one configuration), friction, the
model's errors, the safety layer's limits and clipping, the unilateral contact (the models
hold while the contact stays closed), noise and quantisation.
"""

from __future__ import annotations

from contextvars import ContextVar
from dataclasses import dataclass, replace
from typing import Any, Callable

import control as ct
import numpy as np

from .._validation import positive
from ..errors import ConfigError
from .linear_models import LoopMargins, explicit_force_open_loop, loop_margins

#: order of the Padé approximant of a sensor delay in continuous time
PADE_ORDER = 3


@dataclass(frozen=True)
class ContactAxis:
    """The loop's plant along the contact normal n.

    apparent_mass_kg: Λ_n = 1/(nᵀ J M⁻¹ Jᵀ n) [kg] of the robot at its configuration
        (:func:`apparent_mass_along`), or the mass of a 1-DOF axis.
    stiffness_N_per_m: the environment's stiffness k [N/m] along n.
    damping_N_s_per_m: the environment's damping c [N s/m] (f = k x + c ẋ).
    robot_damping_N_s_per_m: the robot's own viscous damping b seen along n [N s/m] (0 if
        none).
    """

    apparent_mass_kg: float
    stiffness_N_per_m: float
    damping_N_s_per_m: float = 0.0
    robot_damping_N_s_per_m: float = 0.0

    def __post_init__(self) -> None:
        positive(self.apparent_mass_kg, "apparent_mass_kg")
        positive(self.stiffness_N_per_m, "stiffness_N_per_m")
        positive(self.damping_N_s_per_m, "damping_N_s_per_m", allow_zero=True)
        positive(self.robot_damping_N_s_per_m, "robot_damping_N_s_per_m", allow_zero=True)


@dataclass(frozen=True)
class LoopTiming:
    """The loop's timing.

    period_s: the control period T_s [s]; None: a continuous-time model.
    sensor_delay_s: the force sensor's delay [s] (a whole number of periods when period_s
        is given: ``ForceSensorSpec.delay_samples`` × T_s).
    filter_cutoff_hz: cutoff [Hz] of the first-order low-pass on the measured force, as
        the simulator's sensor applies it (``ForceSensorSpec.cutoff_hz``); None: none.
    actuator_time_constant_s: the actuators' first-order lag T [s]
        (``ActuatorSpec.lag_time_constant``); 0: none.
    accelerometer_delay_s, accelerometer_cutoff_hz: the same for the accelerometer that
        the disturbance feedback of Ohkami et al. reads (``AccelerometerSpec``; not used by
        the laws modelled so far).
    actuator_delay_s: the actuators' transport delay [s] (``ActuatorSpec.delay_samples`` ×
        T_s, whole periods in discrete time): the command reaches the plant this much later.
    """

    period_s: float | None = None
    sensor_delay_s: float = 0.0
    filter_cutoff_hz: float | None = None
    actuator_time_constant_s: float = 0.0
    accelerometer_delay_s: float = 0.0
    accelerometer_cutoff_hz: float | None = None
    actuator_delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.period_s is not None:
            positive(self.period_s, "period_s")
        positive(self.sensor_delay_s, "sensor_delay_s", allow_zero=True)
        positive(self.accelerometer_delay_s, "accelerometer_delay_s", allow_zero=True)
        if self.filter_cutoff_hz is not None:
            positive(self.filter_cutoff_hz, "filter_cutoff_hz")
        if self.accelerometer_cutoff_hz is not None:
            positive(self.accelerometer_cutoff_hz, "accelerometer_cutoff_hz")
        positive(self.actuator_time_constant_s, "actuator_time_constant_s", allow_zero=True)
        positive(self.actuator_delay_s, "actuator_delay_s", allow_zero=True)
        for field in ("sensor_delay_s", "accelerometer_delay_s", "actuator_delay_s"):
            self.delay_samples(field)

    def delay_samples(self, field: str = "sensor_delay_s") -> int:
        """The delay ``field`` in control periods (discrete time only; 0 in continuous time)."""
        delay = float(getattr(self, field))
        if self.period_s is None:
            return 0
        d = round(delay / self.period_s)
        if abs(d * self.period_s - delay) > 1e-9 * max(self.period_s, delay):
            raise ConfigError(f"{field}: expected a whole number of control periods ({self.period_s:g} s), got {delay!r}")
        return int(d)


@dataclass(frozen=True)
class ForceLoopModel:
    """A scheme's linear force loop along the normal.

    open_loop: L, broken where the measured force enters the law (or, for a law that reads
        none, at the command u); ``control.feedback(L, 1)`` has the closed loop's
        characteristic polynomial.
    closed_loop: the true contact force over the reference named by ``input``.
    input: the closed loop's input, "f_d [N]" or "x_d [m]" (the desired position along n).
    description: the scheme, its gains along n, the plant, the timing and the break point.
    """

    open_loop: ct.LTI
    closed_loop: ct.LTI
    input: str
    description: str

    def margins(self) -> LoopMargins:
        """:func:`~forcecontrol.analysis.linear_models.loop_margins` of the open loop."""
        return loop_margins(self.open_loop)


def apparent_mass_along(robot, q, n, frame: str) -> float:
    """Λ_n = 1/(nᵀ J M⁻¹ Jᵀ n) [kg]: the mass the robot presents along the unit direction n
    at frame ``frame``'s origin, at the configuration q [rad] (a Pinocchio robot or a
    closed-form arm: any :class:`~forcecontrol.robots.base.RobotModel`).

    n: (3,) a force direction in W (normalised here), or (6,) a wrench column [f; μ] in W
    (Λ_n then in kg for a force, kg m² for a moment). J is the frame's (6, n) Jacobian in W,
    M the joint-space inertia. Raises ConfigError when the robot cannot move along n there
    (nᵀ J = 0)."""
    q = np.asarray(q, dtype=float)
    st = robot.state(q, np.zeros(robot.nq), (frame,))
    J = st.frames[frame].J
    n6 = _six(n, "n")
    Jn = n6 @ J
    inv = float(Jn @ np.linalg.solve(st.M, Jn))
    if not inv > 1e-12 * max(1.0, float(np.max(np.abs(Jn))) ** 2):
        raise ConfigError(f"n: the robot cannot move frame {frame!r} along {np.round(n6, 6).tolist()} at q = "
                          f"{q.tolist()} (nᵀ J = 0)")
    return 1.0 / inv


def _six(n, field: str) -> np.ndarray:
    v = np.asarray(n, dtype=float).ravel()
    if v.shape == (3,):
        v = np.concatenate([v, np.zeros(3)])
    if v.shape != (6,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-12:
        raise ConfigError(f"{field}: expected a finite non-zero (3,) or (6,) direction, got {np.asarray(n).tolist()}")
    return v / np.linalg.norm(v)


# -- the law as a linear system: inputs w = [r, f_m, x, v], output u ---------------------------
R, FM, X, V, AM = range(5)


class _Affine:
    """Builds a linear law in state-space form from its update equations: every quantity is
    a row over [s; w] (s the law's state at the sample, w = [r, f_m, x, v] and, for a law
    that reads the accelerometer, a_m)."""

    def __init__(self, n_states: int, n_inputs: int = 4) -> None:
        self.ns, self.ni = n_states, n_inputs

    def state(self, i: int) -> np.ndarray:
        e = np.zeros(self.ns + self.ni)
        e[i] = 1.0
        return e

    def input(self, j: int) -> np.ndarray:
        e = np.zeros(self.ns + self.ni)
        e[self.ns + j] = 1.0
        return e

    def system(self, next_or_rate: list[np.ndarray], u: np.ndarray, dt: float | None) -> ct.StateSpace:
        """s_{k+1} (discrete) or ṡ (continuous) and u, each a row over [s; w]."""
        ns = self.ns
        if ns == 0:
            return ct.ss(np.zeros((0, 0)), np.zeros((0, self.ni)), np.zeros((1, 0)), u[None, :], dt if dt else 0)
        M = np.array(next_or_rate)
        return ct.ss(M[:, :ns], M[:, ns:], u[None, :ns], u[None, ns:], dt if dt else 0)


@dataclass(frozen=True)
class _Law:
    system: ct.StateSpace  # inputs [r, f_m, x, v] (+ a_m with uses_accelerometer) → u
    input: str
    reads_force: bool
    description: str
    uses_accelerometer: bool = False


def _integral(a: _Affine, i: int, e: np.ndarray, dt: float | None) -> tuple[np.ndarray, np.ndarray]:
    """(I_k, the state's next value or rate) of ``I = ∫ e dt`` held in state i: discrete as the
    controllers code it, ``I_k = I_{k−1} + T_s e_k`` (state s = I_{k−1}); continuous, İ = e."""
    if dt is None:
        return a.state(i), e
    I_k = a.state(i) + dt * e
    return I_k, I_k


def _second_order(a: _Affine, ip: int, iv: int, accel: np.ndarray, dt: float | None):
    """(p_k, v_k, next/rate rows) of ``p̈ = accel`` by semi-implicit Euler (the controllers'
    compliant frames: v_k = v_{k−1} + T_s a_k, p_k = p_{k−1} + T_s v_k, a_k from the state at
    k−1), or continuous ṗ = v, v̇ = accel."""
    if dt is None:
        return a.state(ip), a.state(iv), [a.state(iv), accel]
    v_k = a.state(iv) + dt * accel
    p_k = a.state(ip) + dt * v_k
    return p_k, v_k, [p_k, v_k]


# -- gains along the normal ----------------------------------------------------------------------
def _along(K, u: np.ndarray, field: str) -> float:
    """uᵀ K u of a gain matrix K on the coordinates of the unit vector u, checked to act along
    u alone (K u ∥ u): a gain that couples the normal with another row has no scalar loop."""
    K = np.atleast_2d(np.asarray(K, dtype=float))
    value = float(u @ K @ u)
    if np.linalg.norm(K @ u - value * u) > 1e-9 * max(1.0, float(np.max(np.abs(K)))):
        raise ConfigError(f"{field}: expected a gain acting along the normal alone (the normal an eigenvector), "
                          f"got {K.tolist()} along {np.round(u, 6).tolist()}")
    return value


#: a caller that reads how a law depends on its joint-space gains (the coupled loops of
#: :mod:`forcecontrol.analysis.coupled_loops`) sets this to a function (field, K) → the value
#: :func:`_joint_gain_along` returns for the gain named ``field`` in place of its projection
JOINT_GAIN_PROBE: ContextVar[Callable[[str, np.ndarray], float] | None] = ContextVar("JOINT_GAIN_PROBE",
                                                                                     default=None)


def _joint_gain_along(controller, K, n6: np.ndarray, q, field: str) -> float:
    """A joint-space gain K (torque per joint coordinate) seen along n at q: ``K_x = J⁺ᵀ K J⁺``
    on the task rows (J the frame's Jacobian there), ``uᵀ K_x u``. Exact for one joint; for an
    arm, the normal row of a coupled Cartesian gain at one configuration."""
    probe = JOINT_GAIN_PROBE.get()
    if probe is not None:
        return probe(field, np.atleast_2d(np.asarray(K, dtype=float)))
    directions = n6[None, :]
    K_x = joint_gain_between(controller, K, directions, q)
    return float(K_x[0, 0]) if K_x.size else 0.0


def joint_gain_between(controller, K, directions: np.ndarray, q) -> np.ndarray:
    """``E K_x Eᵀ`` [N/m, N s/m]: the joint-space gain K (torque per joint coordinate, (n, n))
    seen on the unit (6,) directions in W that are the rows of ``directions`` (m × 6), at the
    configuration q [rad] (default the controller model's home), ``K_x = J⁺ᵀ K J⁺`` on the
    controller's task rows (J the frame's Jacobian there). Its diagonal is
    :func:`_joint_gain_along` on each direction, its off-diagonal how the gain couples them."""
    model = controller.model
    q = model.q_home if q is None else np.asarray(q, dtype=float)
    J = model.state(q, np.zeros(model.nq), (controller.frame,)).frames[controller.frame].J
    rows = list(getattr(controller, "rows", range(6)))
    Jt = J[rows]
    P = np.linalg.pinv(Jt)
    K_x = P.T @ np.atleast_2d(np.asarray(K, dtype=float)) @ P
    E = np.atleast_2d(directions)[:, rows]
    if not K_x.size:
        return np.zeros((E.shape[0], E.shape[0]))
    return E @ K_x @ E.T


def _normal(controller, direction) -> np.ndarray:
    """The (6,) unit normal [n; 0] in W: ``direction``, or the controller's own normal, or its
    only position row, or z."""
    if direction is not None:
        n6 = _six(direction, "direction")
    elif getattr(controller, "normal", None) is not None:
        n6 = _six(controller.normal, "controller.normal")
    else:
        rows = [r for r in getattr(controller, "rows", (2,)) if r < 3]
        axis = rows[0] if len(rows) == 1 else 2
        n6 = np.zeros(6)
        n6[axis] = 1.0
    if np.linalg.norm(n6[3:]) > 1e-12:
        raise ConfigError(f"direction: expected a force direction (the moment part zero; the rotational loops are "
                          f"not modelled), got {n6.tolist()}")
    return n6


def _rows_vector(controller, n6: np.ndarray) -> np.ndarray:
    """n on the controller's task rows, which must contain it."""
    rows = list(controller.rows)
    u = n6[rows]
    if abs(np.linalg.norm(u) - 1.0) > 1e-9:
        raise ConfigError(f"direction: {n6[:3].tolist()} is not within the controller's task rows {rows}")
    return u


# -- the laws ---------------------------------------------------------------------------------------
def _law_impedance(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ImpedanceControl (Siciliano & Villani 2000, eqs 41, 42), along n with x_d held at rest:
    ``a = K_M⁻¹ (K_P (x_d − x) − K_D v − f_m)`` (42), ``u = Λ_n a + b v + f_m`` (41: the
    inverse dynamics and the measured force compensated), so that with f_m = f
    ``K_M ẍ + K_D ẋ + K_P (x − x_d) = −f`` (44). No state: the same law in continuous and
    discrete time. Input x_d [m]."""
    u = _rows_vector(c, n6)
    K_M, K_D, K_P = (_along(K, u, name) for K, name in ((c.K_M, "K_M"), (c.K_D, "K_D"), (c.K_P, "K_P")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(0)
    acc = (K_P * (a.input(R) - a.input(X)) - K_D * a.input(V) - a.input(FM)) / K_M
    out = lam * acc + b * a.input(V) + a.input(FM)
    return _Law(a.system([], out, dt), "x_d [m]", True,
                f"impedance control with force measurement (S&V 2000, eqs 41-44), K_M = {K_M:g} kg, "
                f"K_D = {K_D:g} N s/m, K_P = {K_P:g} N/m along n")


def _law_impedance_without_force(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ImpedanceWithoutForce (S&V 2000, eqs 37–40): the resolved acceleration law
    ``a = K_P (x_d − x) − K_D v``, ``u = Λ_n a + b v``: with the contact, ``ẍ + K_D ẋ +
    K_P (x − x_d) = −f/Λ_n`` (38, the apparent mass of eq. 40). It reads no force: the loop is
    closed by the contact itself and L is broken at the command u. Input x_d [m]."""
    u = _rows_vector(c, n6)
    K_D, K_P = (_along(K, u, name) for K, name in ((c.K_D, "K_D"), (c.K_P, "K_P")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(0)
    out = lam * (K_P * (a.input(R) - a.input(X)) - K_D * a.input(V)) + b * a.input(V)
    return _Law(a.system([], out, dt), "x_d [m]", False,
                f"impedance control without force measurement (S&V 2000, eqs 37-40), K_D = {K_D:g} 1/s, "
                f"K_P = {K_P:g} 1/s² along n")


def _law_compliance(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ComplianceControl / PDGravity (S&V 2000, eqs 24–26, 30–35): ``τ = Jᵀ K_Pp (p_d − p) −
    K_D q̇ + g``, along n ``u = K_P (x_d − x) − d v`` with d the joint damping K_D seen along n
    (:func:`_joint_gain_along`; exact for one joint). The robot's own inertia and damping stay
    in the loop; at rest f = K_P (x_d − x) (35). No force read: L broken at u. Input x_d."""
    K_P = _along(c.K_Pp, n6[:3], "K_Pp")
    d = _joint_gain_along(c, c.K_D, n6, q, "K_D")
    a = _Affine(0)
    out = K_P * (a.input(R) - a.input(X)) - d * a.input(V)
    return _Law(a.system([], out, dt), "x_d [m]", False,
                f"{type(c).__name__} (S&V 2000, eqs 24-35), K_Pp = {K_P:g} N/m, joint damping {d:g} N s/m along n")


def _compliant_frame_along(c, n6):
    cf = c.compliant
    u = n6[:3]
    M_p = 1.0 / _along(cf.M_p_inv, u, "M_p")
    return M_p, _along(cf.D_p, u, "D_p"), _along(cf.K_p, u, "K_p")


def _compliant_rows(a: _Affine, M_p, D_p, K_p, dt):
    """The compliant frame along n (S&V 2000, eq. 49 with x_d, ẋ_d held):
    ``a_c = −M_p⁻¹ (f_m + D_p v_c − K_p (x_d − p_c))``, states [p_c, v_c] = 0, 1."""
    accel = -(a.input(FM) + D_p * a.state(1) - K_p * (a.input(R) - a.state(0))) / M_p
    p_k, v_k, rows = _second_order(a, 0, 1, accel, dt)
    return accel, p_k, v_k, rows


def _law_inner_loop_impedance(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """InnerLoopImpedance (S&V 2000, eqs 49, 50, 41): the compliant frame
    ``M_p p̈_dc + D_p ṗ_dc + K_p p_dc = f_m`` (49, p_dc = x_d − p_c), integrated by the
    controller at the control rate (semi-implicit Euler), tracked by
    ``a = p̈_c + K_Dp (ṗ_c − v) + K_Pp (p_c − x)`` (50) with ``u = Λ_n a + b v + f_m`` (41).
    Input x_d [m]."""
    u = _rows_vector(c, n6)
    M_p, D_p, K_p = _compliant_frame_along(c, n6)
    K_Pp, K_Dp = _along(c.K_P, u, "K_Pp"), _along(c.K_D, u, "K_Dp")
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(2)
    accel, p_k, v_k, rows = _compliant_rows(a, M_p, D_p, K_p, dt)
    acc = accel + K_Dp * (v_k - a.input(V)) + K_Pp * (p_k - a.input(X))
    out = lam * acc + b * a.input(V) + a.input(FM)
    return _Law(a.system(rows, out, dt), "x_d [m]", True,
                f"impedance with an inner motion loop (S&V 2000, eqs 49, 50), M_p = {M_p:g} kg, D_p = {D_p:g} N s/m, "
                f"K_p = {K_p:g} N/m, inner K_Pp = {K_Pp:g} 1/s², K_Dp = {K_Dp:g} 1/s along n")


def _law_admittance(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """AdmittanceControl as coded: the compliant frame of eq. 49 (as for
    :func:`_law_inner_loop_impedance`), the closed-loop inverse kinematics
    ``q̇_r = v_c + K_ik (p_c − x_r)``, ``x_r ← x_r + T_s q̇_r`` (position servo; x_r the
    kinematic reference along n) and the joint servo ``u = k_P (x_r − x) + k_D (q̇_r − v)``
    (k_P, k_D the joint gains K_Pj, K_Dj seen along n), with gravity compensation only: the
    robot's inertia and damping stay in the loop. The velocity servo uses the measured
    position, ``q̇_r = v_c + K_ik (p_c − x)``, ``u = k_D (q̇_r − v)``. Input x_d [m]."""
    M_p, D_p, K_p = _compliant_frame_along(c, n6)
    k_P = _joint_gain_along(c, c.K_Pj, n6, q, "K_Pj")
    k_D = _joint_gain_along(c, c.K_Dj, n6, q, "K_Dj")
    K_ik = c.K_ik
    position = c.servo == "position"
    a = _Affine(3 if position else 2)
    _, p_k, v_k, rows = _compliant_rows(a, M_p, D_p, K_p, dt)
    if position:
        qd_r = v_k + K_ik * (p_k - a.state(2))
        if dt is None:
            x_r, rows = a.state(2), rows + [qd_r]
        else:
            x_r = a.state(2) + dt * qd_r
            rows = rows + [x_r]
        out = k_P * (x_r - a.input(X)) + k_D * (qd_r - a.input(V))
    else:
        qd_r = v_k + K_ik * (p_k - a.input(X))
        out = k_D * (qd_r - a.input(V))
    return _Law(a.system(rows, out, dt), "x_d [m]", True,
                f"admittance control ({c.servo} servo), M_p = {M_p:g} kg, D_p = {D_p:g} N s/m, K_p = {K_p:g} N/m, "
                f"K_ik = {K_ik:g} 1/s, joint servo {k_P:g} N/m, {k_D:g} N s/m along n")


def _law_force_regulation(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ForceRegulation (S&V 2000, eqs 60, 64, 68): e = f_d − f_m, the PI action
    ``K_Pp p_c = K_Fp e + K_Ip ∫e`` (64). Static compensation (60, 24):
    ``u = K_Pp (p_c − x) + f_d − d v`` (d the joint damping K_D along n); dynamic (68, 41):
    ``a = −K_Dp v + K_Pp (p_c − x)``, ``u = Λ_n a + b v + f_m``. Input f_d [N]."""
    u3 = n6[:3]
    K_Pp, K_Fp, K_Ip = (_along(K, u3, name) for K, name in ((c.K_Pp, "K_Pp"), (c.K_Fp, "K_Fp"), (c.K_Ip, "K_Ip")))
    a = _Affine(1)
    e = a.input(R) - a.input(FM)
    I_k, row = _integral(a, 0, e, dt)
    pull = K_Fp * e + K_Ip * I_k - K_Pp * a.input(X)  # K_Pp (p_c − x)
    if c.compensation == "static":
        d = _joint_gain_along(c, c.K_D, n6, q, "K_D")
        out = pull + a.input(R) - d * a.input(V)
        gains = f"K_Pp = {K_Pp:g} N/m, K_Fp = {K_Fp:g}, K_Ip = {K_Ip:g} 1/s, joint damping {d:g} N s/m"
    else:
        K_Dp = _along(c.K_Dp, u3, "K_Dp")
        lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
        out = lam * (pull - K_Dp * a.input(V)) + b * a.input(V) + a.input(FM)
        gains = f"K_Pp = {K_Pp:g} 1/s², K_Dp = {K_Dp:g} 1/s, K_Fp = {K_Fp:g} 1/kg, K_Ip = {K_Ip:g} 1/(kg s)"
    return _Law(a.system([row], out, dt), "f_d [N]", True,
                f"force regulation, {c.compensation} compensation (S&V 2000, eqs 60-69), {gains} along n")


def _law_parallel(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ParallelForcePosition (S&V 2000, eqs 70–76) with x_d held, e = f_d − f_m. Dynamic:
    ``K_Ap p̈_c + K_Vp ṗ_c = e`` (76, semi-implicit Euler as coded), ``p_r = p_c + x_d`` (70),
    ``a = p̈_c + K_Dp (ṗ_c − v) + K_Pp (p_c − x)`` (73), ``u = Λ_n a + b v + f_m`` (41).
    Static: ``K_Pp p_c = K_Fp e + K_Ip ∫e`` (64), ``u = K_Pp (p_c − x) + f_d − d v`` (71, 72).
    Input f_d [N]."""
    u3 = n6[:3]
    if c.compensation == "static":
        law = _law_force_regulation(c, n6, axis, dt, q)
        return replace(law, description="parallel force/position control, static (S&V 2000, eqs 64, 70-72), whose "
                       "force loop along n with x_d held is that of " + law.description)
    K_Ap = 1.0 / _along(c.K_Ap_inv, u3, "K_Ap")
    K_Vp, K_Dp, K_Pp = (_along(K, u3, name) for K, name in ((c.K_Vp, "K_Vp"), (c.K_Dp, "K_Dp"), (c.K_Pp, "K_Pp")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(2)
    accel = (a.input(R) - a.input(FM) - K_Vp * a.state(1)) / K_Ap
    p_k, v_k, rows = _second_order(a, 0, 1, accel, dt)
    acc = accel + K_Dp * (v_k - a.input(V)) + K_Pp * (p_k - a.input(X))
    out = lam * acc + b * a.input(V) + a.input(FM)
    return _Law(a.system(rows, out, dt), "f_d [N]", True,
                f"parallel force/position control, dynamic (S&V 2000, eqs 73-76), K_Ap = {K_Ap:g} kg, "
                f"K_Vp = {K_Vp:g} N s/m, K_Pp = {K_Pp:g} 1/s², K_Dp = {K_Dp:g} 1/s along n")


def _law_decoupled(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """DecoupledParallelControl (Chiaverini & Sciavicco 1988, eqs 9, 13) with x_d held:
    ``u_c = −K_v v − K_p x + M_d Λ̂⁻¹ f_m + K_f e + K_i ∫e`` (13), and eq. 9 exerts
    ``u = Λ_n M_d⁻¹ u_c + b v`` along n: with f_m = f, ``M_d ẍ + K_v ẋ + K_p x = K_f e_f +
    K_i ∫e_f`` (15). Input f_d [N]."""
    u = _rows_vector(c, n6)
    M_d, K_v, K_p, K_f, K_i = (_along(K, u, name) for K, name in
                               ((c.M_d, "M_d"), (c.K_v, "K_v"), (c.K_p, "K_p"), (c.K_f, "K_f"), (c.K_i, "K_i")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(1)
    e = a.input(R) - a.input(FM)
    I_k, row = _integral(a, 0, e, dt)
    u_c = -K_v * a.input(V) - K_p * a.input(X) + K_f * e + K_i * I_k
    out = lam / M_d * u_c + a.input(FM) + b * a.input(V)
    return _Law(a.system([row], out, dt), "f_d [N]", True,
                f"decoupled parallel control (Chiaverini & Sciavicco 1988, eq. 13), M_d = {M_d:g} kg, K_v = {K_v:g} "
                f"N s/m, K_p = {K_p:g} N/m, K_f = {K_f:g}, K_i = {K_i:g} 1/s along n")


def _law_hybrid(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """HybridControl's force subspace after the switch (Raibert & Craig 1981, as coded after
    Chiaverini & Sciavicco 1988): ``u_c = M_d Λ̂⁻¹ f_m + K_fh e + K_ih ∫e − K_vh v``, exerted
    as ``u = Λ_n M_d⁻¹ u_c + b v``: with f_m = f, ``M_d ẍ + K_vh ẋ = K_fh e_f + K_ih ∫e_f``.
    n must be a force-controlled axis (S_W n = 0). Input f_d [N]."""
    u = _rows_vector(c, n6)
    if np.linalg.norm(c.S_after @ u) > 1e-9:
        raise ConfigError(f"direction: {n6[:3].tolist()} is not a force-controlled axis of the hybrid scheme "
                          f"(selection after the switch {np.diag(c.S_after).tolist()})")
    M_d, K_fh, K_ih, K_vh = (_along(K, u, name) for K, name in
                             ((c.M_d, "M_d"), (c.K_fh, "K_fh"), (c.K_ih, "K_ih"), (c.K_vh, "K_vh")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(1)
    e = a.input(R) - a.input(FM)
    I_k, row = _integral(a, 0, e, dt)
    out = lam / M_d * (K_fh * e + K_ih * I_k - K_vh * a.input(V)) + a.input(FM) + b * a.input(V)
    return _Law(a.system([row], out, dt), "f_d [N]", True,
                f"hybrid control, force subspace after the switch, M_d = {M_d:g} kg, K_fh = {K_fh:g}, "
                f"K_ih = {K_ih:g} 1/s, K_vh = {K_vh:g} N s/m along n")


def _law_hybrid_position(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """HybridControl's position subspace after the switch (Chiaverini & Sciavicco 1988, eq. 11
    as coded), along a position-controlled axis e (S_W e = e) with x_d held:
    ``u_c = K_v ė_x + K_p e_x = K_p (x_d − x) − K_v v``, exerted as ``u = Λ_e M_d⁻¹ u_c + b v``
    (eq. 9): no force is read or compensated along e. Not a force loop on its own (not
    dispatched by :func:`force_loop_model`): the tangential law of the coupled (n, t) loop of
    :mod:`forcecontrol.analysis.coupled_loops`. Input x_d [m]."""
    u = _rows_vector(c, n6)
    if np.linalg.norm(c.S_after @ u - u) > 1e-9:
        raise ConfigError(f"direction: {n6[:3].tolist()} is not a position-controlled axis of the hybrid scheme "
                          f"(selection after the switch {np.diag(c.S_after).tolist()})")
    M_d, K_p, K_v = (_along(K, u, name) for K, name in ((c.M_d, "M_d"), (c.K_p, "K_p"), (c.K_v, "K_v")))
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    a = _Affine(0)
    out = lam / M_d * (K_p * (a.input(R) - a.input(X)) - K_v * a.input(V)) + b * a.input(V)
    return _Law(a.system([], out, dt), "x_d [m]", False,
                f"hybrid control, position subspace after the switch, M_d = {M_d:g} kg, K_p = {K_p:g} N/m, "
                f"K_v = {K_v:g} N s/m along n")


def _law_explicit(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """ExplicitForceControl (Ohkami, Matsunaga & Lakhani 1996, Table 1):
    ``u = K_f e + K_i ∫e + K_d ė``, e = f_d − f_m, exerted as u n (``τ = Jᵀ [u n; 0] + g``):
    the robot's inertia and damping stay in the loop. Discrete as coded: ``I_k = I_{k−1} +
    T_s e_k``, ``ė_k = (e_k − e_{k−1})/T_s``. Continuous time: built by
    :func:`~forcecontrol.analysis.linear_models.explicit_force_open_loop` (the derivative is
    improper alone). Input f_d [N]."""
    if not np.allclose(n6[:3], c.normal, atol=1e-9):
        raise ConfigError(f"direction: explicit force control acts along its normal {c.normal.tolist()}, "
                          f"got {n6[:3].tolist()}")
    if dt is None:
        raise _Continuous()
    a, rows, out = _discrete_pid(c.K_f, c.K_i, c.K_d, dt)
    return _Law(a.system(rows, out, dt), "f_d [N]", True, _explicit_description(c))


def _discrete_pid(K_P: float, K_I: float, K_D: float, dt: float, n_inputs: int = 4):
    """(builder, next-state rows, output row) of ``K_P e + K_I I_k + K_D (e_k − e_{k−1})/T_s``
    with e = r − f_m, ``I_k = I_{k−1} + T_s e_k``, as the explicit laws code it; a state only
    for a non-zero gain (a zero gain's state would be a pole at z = 1 the loop never sees)."""
    a = _Affine(int(K_I > 0.0) + int(K_D > 0.0), n_inputs)
    e = a.input(R) - a.input(FM)
    out, rows = K_P * e, list[np.ndarray]()
    if K_I > 0.0:
        I_k = a.state(len(rows)) + dt * e
        out = out + K_I * I_k
        rows.append(I_k)
    if K_D > 0.0:
        out = out + K_D * (e - a.state(len(rows))) / dt
        rows.append(e)
    return a, rows, out


def _law_disturbance_feedback(c, n6, axis: ContactAxis, dt, q) -> _Law:
    """DisturbanceFeedbackForceControl (Ohkami et al. 1996, eq. 9):
    ``τ = (F_d + K_p e + K_i ∫e + K_d ė − ξ̂)/b̂_τ``, b̂_τ = 1/J_n, so the force exerted along n
    is ``u = F_d + K_p e + K_i ∫e + K_d ė − ξ̂``, discrete as coded. With ``nonlinear`` the
    disturbance feedback ``−ξ̂ = (ĥ + M̂ s̈_m/J_n)/J_n`` from the accelerometer's s̈_m is, along
    n, ``b̂ v + Λ̂_n a_m`` with the controller's own model's Λ̂_n and b̂ at q (gravity and the
    velocity terms vanish in deviations at rest): an inner loop on the measured acceleration,
    positive feedback of gain Λ̂_n/Λ_n through the sensor and the actuator.
    Without it, PI(D) control with the feedforward F_d. Discrete time only. Input f_d [N]."""
    if not np.allclose(n6[:3], c.normal, atol=1e-9):
        raise ConfigError(f"direction: the law acts along its normal {c.normal.tolist()}, got {n6[:3].tolist()}")
    if dt is None:
        raise ConfigError("timing.period_s: the disturbance-feedback law is modelled in discrete time only, got None")
    a, rows, out = _discrete_pid(c.K_p, c.K_i, c.K_d, dt, n_inputs=5 if c.nonlinear else 4)
    out = out + a.input(R)
    if c.nonlinear:  # ξ̂ from the controller's own model of the link (its Λ̂_n, b̂ at q)
        qm = c.model.q_home if q is None else np.asarray(q, dtype=float)
        lam_hat = apparent_mass_along(c.model, qm, n6, c.frame)
        b_hat = robot_damping_along(c.model, qm, n6, c.frame)
        out = out + b_hat * a.input(V) + lam_hat * a.input(AM)
    what = "with the disturbance feedback ξ̂ from the accelerometer" if c.nonlinear else "without ξ̂"
    return _Law(a.system(rows, out, dt), "f_d [N]", True,
                f"PI(D) force control with the feedforward F_d, {what} (Ohkami et al. 1996, eq. 9), "
                f"K_p = {c.K_p:g}, K_i = {c.K_i:g} 1/s, K_d = {c.K_d:g} s", uses_accelerometer=c.nonlinear)


def _explicit_description(c) -> str:
    return (f"explicit force control (Ohkami et al. 1996, Table 1), K_f = {c.K_f:g}, K_i = {c.K_i:g} 1/s, "
            f"K_d = {c.K_d:g} s")


class _Continuous(Exception):
    """Raised by a law whose continuous-time model is built by a transfer function."""


# -- the plant, the sensor and the loop -----------------------------------------------------------
def _plant(axis: ContactAxis, timing: LoopTiming, acceleration: bool = False) -> ct.StateSpace:
    """(P) with input u [N] and outputs [f, x, v] (and the tip's acceleration a = v̇ [m/s²]
    with ``acceleration``); ZOH-discretised at the period, with the actuators' delay.

    The acceleration is read at the sample as the simulator's accelerometer reads it: from
    the torque being applied at t_k (:func:`~forcecontrol.sim.simulate.simulate`), the lag's
    state, or without a lag the command held over the period before (a state u_{k−1})."""
    lam, k, c, b = (axis.apparent_mass_kg, axis.stiffness_N_per_m, axis.damping_N_s_per_m,
                    axis.robot_damping_N_s_per_m)
    T = timing.actuator_time_constant_s
    if T > 0.0:
        A = np.array([[0.0, 1.0, 0.0], [-k / lam, -(b + c) / lam, 1.0 / lam], [0.0, 0.0, -1.0 / T]])
        B = np.array([[0.0], [0.0], [1.0 / T]])
        C = np.array([[k, c, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    else:
        A = np.array([[0.0, 1.0], [-k / lam, -(b + c) / lam]])
        B = np.array([[0.0], [1.0 / lam]])
        C = np.array([[k, c], [1.0, 0.0], [0.0, 1.0]])
    P = ct.ss(A, B, C, np.zeros((3, 1)))
    dt = timing.period_s
    if acceleration:
        if T > 0.0:
            a_row = np.array([[-k / lam, -(b + c) / lam, 1.0 / lam]])
            P = ct.ss(A, B, np.vstack([C, a_row]), np.zeros((4, 1)))
        elif dt is None:
            raise ConfigError("timing.actuator_time_constant_s: the continuous acceleration feedback with an ideal "
                              "actuator is an algebraic loop; give an actuator lag or a period")
    if dt is not None:
        P = ct.c2d(P, dt, "zoh")
        if acceleration and T == 0.0:  # a_k = (u_{k−1} − k x_k − (b + c) v_k)/Λ: a state holds u_{k−1}
            n = P.nstates
            A_d = np.zeros((n + 1, n + 1))
            A_d[:n, :n] = P.A
            B_d = np.vstack([P.B, [[1.0]]])
            C_d = np.zeros((4, n + 1))
            C_d[:3, :n] = P.C
            C_d[3, :n] = [-k / lam, -(b + c) / lam]
            C_d[3, n] = 1.0 / lam
            P = ct.ss(A_d, B_d, C_d, np.zeros((4, 1)), dt)
        d = timing.delay_samples("actuator_delay_s")
        if d:
            P = ct.series(_delay_line(d, dt), P)
    elif timing.actuator_delay_s > 0.0:
        P = ct.series(ct.ss(ct.tf(*ct.pade(timing.actuator_delay_s, PADE_ORDER))), P)
    return P


def _delay_line(d: int, dt: float) -> ct.StateSpace:
    """z^{−d}: y_k = x_{k−d}, as :class:`~forcecontrol.sim.signal.DelayLine` runs it."""
    A = np.eye(d, k=-1)
    B = np.zeros((d, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, d))
    C[0, -1] = 1.0
    return ct.ss(A, B, C, np.zeros((1, 1)), dt)


def _sensor(timing: LoopTiming, which: str = "force") -> ct.LTI:
    """f → f_m (or a → a_m for ``which="accelerometer"``): the low-pass then the delay, as
    :class:`~forcecontrol.sim.sensors.ForceSensor` (and ``Accelerometer``) runs them
    (discrete), or 1/(1 + s/2πf_c) and a Padé delay (continuous)."""
    dt = timing.period_s
    force = which == "force"
    fc = timing.filter_cutoff_hz if force else timing.accelerometer_cutoff_hz
    delay_field = "sensor_delay_s" if force else "accelerometer_delay_s"
    delay = float(getattr(timing, delay_field))
    if dt is None:
        S: Any = ct.tf([1.0], [1.0])
        if fc is not None:
            S = S * ct.tf([1.0], [1.0 / (2.0 * np.pi * fc), 1.0])
        if delay > 0.0:
            S = S * ct.tf(*ct.pade(delay, PADE_ORDER))
        return ct.ss(S)
    S = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)), dt)
    if fc is not None:
        alpha = 1.0 - np.exp(-2.0 * np.pi * fc * dt)
        beta = 1.0 - alpha
        # y_k = β y_{k−1} + α f_k, state y_{k−1}
        S = ct.ss([[beta]], [[alpha]], [[beta]], [[alpha]], dt)
    d = timing.delay_samples(delay_field)
    if d:
        S = ct.series(S, _delay_line(d, dt))
    return S


def _named(sys: ct.LTI, inputs: list[str], outputs: list[str], name: str) -> ct.StateSpace:
    s = ct.ss(sys)
    return ct.ss(s.A, s.B, s.C, s.D, s.dt, inputs=inputs, outputs=outputs, name=name)


def _columns(K: ct.StateSpace, keep: list[int]) -> ct.StateSpace:
    return ct.ss(K.A, K.B[:, keep], K.C, K.D[:, keep], K.dt)


def _rows(P: ct.StateSpace, keep: list[int]) -> ct.StateSpace:
    return ct.ss(P.A, P.B, P.C[keep], P.D[keep], P.dt)


def _assemble(law: _Law, axis: ContactAxis, timing: LoopTiming) -> tuple[ct.StateSpace, ct.StateSpace]:
    """(L, f/r) from the law, the plant (P) and the sensors, connected by signal name."""
    acc = law.uses_accelerometer
    P = _plant(axis, timing, acc)
    K = law.system
    names = ["r", "fm", "x", "v"] + (["am"] if acc else [])
    outputs = ["f", "x", "v"] + (["a"] if acc else [])
    sensors = []
    if law.reads_force:
        sensors.append(_named(_sensor(timing), ["f"], ["fm"], "sensor"))
    if acc:
        sensors.append(_named(_sensor(timing, "accelerometer"), ["a"], ["am"], "accelerometer"))
    read = [i for i, n in enumerate(names) if n != "fm" or law.reads_force]
    # closed loop: r → f
    K_closed = _named(_columns(K, read), [names[i] for i in read], ["u"], "law")
    T = ct.interconnect([_named(P, ["u"], outputs, "plant"), *sensors, K_closed], inplist=["r"], outlist=["f"])
    # open loop, r held at zero: broken at f_m where the law reads it, else at u
    keep = [i for i in read if i != R]
    if law.reads_force:
        K_open = _named(_columns(K, keep), ["fm_in" if names[i] == "fm" else names[i] for i in keep], ["u"], "law")
        L = ct.interconnect([_named(P, ["u"], outputs, "plant"), *sensors, K_open], inplist=["fm_in"], outlist=["fm"])
    else:
        used = [j for j, o in enumerate(outputs) if o != "f"]  # f feeds nothing without a force reading
        plant = _named(_rows(P, used), ["u_in"], [outputs[j] for j in used], "plant")
        K_open = _named(_columns(K, keep), [names[i] for i in keep], ["u"], "law")
        L = ct.interconnect([plant, *sensors, K_open], inplist=["u_in"], outlist=["u"])
    L = -ct.ss(L.A, L.B, L.C, L.D, L.dt)
    return L, ct.ss(T.A, T.B, T.C, T.D, T.dt)


def robot_damping_along(robot, q, n, frame: str) -> float:
    """The robot's joint viscous damping D (``robot.joint_damping``) seen along the unit
    direction n at frame ``frame``'s origin at q: ``nᵀ J⁺ᵀ D J⁺ n`` [N s/m] on the frame's
    translational Jacobian (exact for one joint; for an arm the normal row of the coupled
    Cartesian damping at that configuration)."""
    q = np.asarray(q, dtype=float)
    J = robot.state(q, np.zeros(robot.nq), (frame,)).frames[frame].J[:3]
    P = np.linalg.pinv(J)
    u = _six(n, "n")[:3]
    return float(u @ P.T @ np.diag(np.asarray(robot.joint_damping, dtype=float)) @ P @ u)


def setup_force_loop_model(setup, *, controller=None, contact: str | None = None, stiffness: float | None = None,
                           direction=None) -> ForceLoopModel:
    """:func:`force_loop_model` of a :class:`~forcecontrol.sim.SimulationSetup`, read off it
    by :func:`setup_force_loop` (the same arguments)."""
    ctrl, axis, timing, n, q0 = setup_force_loop(setup, controller=controller, contact=contact, stiffness=stiffness,
                                                 direction=direction)
    return force_loop_model(ctrl, axis, timing, direction=n, q=q0)


def setup_force_loop(setup, *, controller=None, contact: str | None = None, stiffness: float | None = None,
                     direction=None) -> tuple[Any, ContactAxis, LoopTiming, np.ndarray, np.ndarray]:
    """(controller, axis, timing, n, q0) of a :class:`~forcecontrol.sim.SimulationSetup`'s
    force loop, the arguments of :func:`force_loop_model`, read off the set-up:
    the controller (``controller`` in its place: a wrapper's inner law), the contact (by
    name; default the metadata's primary contact, else the first) and its normal (a
    PlaneContact's; a BoxContact's at the face, edge or corner nearest the contact frame at
    q0; a LinearElasticContact's stiffest direction) unless ``direction`` is
    given, its stiffness along n (``stiffness`` [N/m] in its place) and damping, Λ_n and the
    robot's damping along n at q0 (:func:`apparent_mass_along`, :func:`robot_damping_along`),
    the control period, the delay and filter of the force sensor the controller reads, and
    the actuators' lag and delay. Raises ConfigError for what the model does not take: a
    nonlinear contact law."""
    from ..environments import BoxContact, LinearElasticContact, PlaneContact
    from ..environments.normal_laws import KelvinVoigt, LinearSpring

    plant = setup.plant
    ctrl = setup.controller if controller is None else controller
    primary = (setup.metadata or {}).get("primary") or {}
    name = contact or primary.get("contact")
    contacts = {c.name: c for c in plant.contacts}
    if not contacts:
        raise ConfigError("setup.plant: expected a contact (a force loop needs one), got none")
    if name is not None and name not in contacts:
        raise ConfigError(f"contact: expected one of {sorted(contacts)}, got {name!r}")
    env = contacts[name] if name is not None else next(iter(contacts.values()))
    if isinstance(env, (PlaneContact, BoxContact)):
        law = env.law
        if isinstance(law, KelvinVoigt):
            k, c = law.k, law.d
        elif isinstance(law, LinearSpring):
            k, c = law.k, 0.0
        else:
            raise ConfigError(f"contact {env.name!r}: the linear model takes a LinearSpring or KelvinVoigt law, got "
                              f"{type(law).__name__}")
        if direction is not None:
            n = _six(direction, "direction")[:3]
        elif isinstance(env, BoxContact):  # the normal of the box's face (edge, corner) nearest the frame at q0
            p0 = plant.robot.state(np.asarray(setup.q0, dtype=float), np.zeros(plant.robot.nq), (env.frame,),
                                   dynamics=False).frames[env.frame].p
            n = env.depth_and_normal(p0)[1]
        else:
            n = env.normal
    elif isinstance(env, LinearElasticContact):
        w, V = np.linalg.eigh(env.K)
        n = V[:, -1] * np.sign(V[np.argmax(np.abs(V[:, -1])), -1]) if direction is None else \
            _six(direction, "direction")[:3]
        k, c = float(n @ env.K @ n), 0.0
    else:
        raise ConfigError(f"contact {env.name!r}: the linear model takes a PlaneContact, a BoxContact or a "
                          f"LinearElasticContact, got "
                          f"{type(env).__name__}")
    if direction is None and primary.get("normal") is not None:
        n = np.asarray(primary["normal"], dtype=float)
    if stiffness is not None:
        k = positive(stiffness, "stiffness")
    robot, q0 = plant.robot, np.asarray(setup.q0, dtype=float)
    axis = ContactAxis(apparent_mass_along(robot, q0, n, env.frame), k, c, robot_damping_along(robot, q0, n, env.frame))
    dt = 1.0 / setup.control_rate_hz
    sensors = {s.name: s for s in setup.force_sensors}
    wanted = getattr(ctrl, "sensor", None)
    spec = sensors.get(wanted) if wanted is not None else (next(iter(sensors.values())) if len(sensors) == 1 else None)
    if spec is None and sensors:
        raise ConfigError(f"setup.force_sensors: expected the one the controller reads, have {sorted(sensors)}")
    timing = LoopTiming(dt, 0.0 if spec is None else spec.delay_samples * dt, None if spec is None else spec.cutoff_hz,
                        setup.actuators.lag_time_constant, actuator_delay_s=setup.actuators.delay_samples * dt)
    return ctrl, axis, timing, np.asarray(n, dtype=float), q0


# -- dispatch ---------------------------------------------------------------------------------------
def _builders() -> dict[type, Callable]:
    from ..control import (
        AdmittanceControl,
        ComplianceControl,
        DecoupledParallelControl,
        DisturbanceFeedbackForceControl,
        ExplicitForceControl,
        ForceRegulation,
        HybridControl,
        ImpedanceControl,
        ImpedanceWithoutForce,
        InnerLoopImpedance,
        ParallelForcePosition,
        PDGravity,
    )

    return {
        ImpedanceControl: _law_impedance,
        ImpedanceWithoutForce: _law_impedance_without_force,
        ComplianceControl: _law_compliance,
        PDGravity: _law_compliance,
        InnerLoopImpedance: _law_inner_loop_impedance,
        AdmittanceControl: _law_admittance,
        ForceRegulation: _law_force_regulation,
        ParallelForcePosition: _law_parallel,
        DecoupledParallelControl: _law_decoupled,
        HybridControl: _law_hybrid,
        ExplicitForceControl: _law_explicit,
        DisturbanceFeedbackForceControl: _law_disturbance_feedback,
    }


def supported_schemes() -> list[str]:
    """The class names :func:`force_loop_model` models."""
    return [cls.__name__ for cls in _builders()] + ["ActiveObserver", "StateFeedbackLoop"]


def force_loop_model(controller, axis: ContactAxis, timing: LoopTiming = LoopTiming(), *, direction=None,
                     q=None) -> ForceLoopModel:
    """The linear force loop of ``controller`` along the contact normal (module docstring:
    the plant, the sensor, the discretisation, the break point).

    controller: a controller of :mod:`forcecontrol.control` (its gains are read along the
        normal; each must act along it alone), or an ActiveObserver / StateFeedbackLoop.
    axis: the plant along the normal (:class:`ContactAxis`).
    timing: the control period, the sensor's delay and filter, the actuator lag.
    direction: (3,) or (6,) unit normal in W (into the environment); default the
        controller's normal, or its only position row, or z.
    q: (n,) the configuration [rad] at which a joint-space gain (a joint damping, the joint
        servo of admittance control) is seen along the normal; default the model's home.

    Raises ConfigError naming the class for an unsupported controller (and listing the
    supported ones), or naming the gain that does not act along the normal alone.
    """
    from ..control.observers import _KalmanForceLoop

    if not isinstance(axis, ContactAxis):
        raise ConfigError(f"axis: expected a ContactAxis, got {type(axis).__name__}")
    if not isinstance(timing, LoopTiming):
        raise ConfigError(f"timing: expected a LoopTiming, got {type(timing).__name__}")
    if isinstance(controller, _KalmanForceLoop):
        return _active_observer_model(controller, axis, timing)
    builder = None
    for cls, fn in _builders().items():
        if type(controller) is cls:
            builder = fn
    if builder is None:
        for cls, fn in _builders().items():
            if isinstance(controller, cls):
                builder = fn
                break
    if builder is None:
        raise ConfigError(f"controller: no linear force-loop model for {type(controller).__name__}; supported: "
                          f"{', '.join(supported_schemes())}")
    n6 = _normal(controller, direction)
    dt = timing.period_s
    try:
        law = builder(controller, n6, axis, dt, q)
    except _Continuous:
        return _explicit_continuous(controller, axis, timing)
    L, T = _assemble(law, axis, timing)
    return ForceLoopModel(L, T, law.input, _describe(law.description, law.reads_force, axis, timing))


def _describe(law: str, reads_force: bool, axis: ContactAxis, timing: LoopTiming) -> str:
    where = "broken at the measured force f_m" if reads_force else "broken at the command u (no force is read)"
    plant = (f"Λ_n = {axis.apparent_mass_kg:g} kg, k = {axis.stiffness_N_per_m:g} N/m, c = {axis.damping_N_s_per_m:g} "
             f"N s/m, b = {axis.robot_damping_N_s_per_m:g} N s/m")
    if timing.period_s is None:
        time = "continuous time"
    else:
        time = f"discrete, T_s = {timing.period_s:g} s (ZOH)"
    sensing = (f"sensor delay {timing.sensor_delay_s:g} s, filter "
               f"{'none' if timing.filter_cutoff_hz is None else f'{timing.filter_cutoff_hz:g} Hz'}, "
               f"actuator lag {timing.actuator_time_constant_s:g} s, delay {timing.actuator_delay_s:g} s")
    return f"{law}; {plant}; {time}, {sensing}; {where}"


def _explicit_continuous(c, axis: ContactAxis, timing: LoopTiming) -> ForceLoopModel:
    """Continuous explicit P/PI/PD: L = explicit_force_open_loop(...) (with the contact's
    damping and the actuator lag) × the actuator delay × the sensor, and f/f_d = L_0/(1 + L)
    with L_0 the loop without the sensor."""
    kind = "PD" if c.K_d > 0.0 else ("PI" if c.K_i > 0.0 else "P")
    if c.K_d > 0.0 and c.K_i > 0.0:
        raise ConfigError("controller: the continuous PID loop is not modelled (give period_s for the discrete one)")
    T = timing.actuator_time_constant_s
    L0 = explicit_force_open_loop(kind, J=axis.apparent_mass_kg, b=axis.robot_damping_N_s_per_m,
                                  k_e=axis.stiffness_N_per_m, K_f=c.K_f, K_i=c.K_i, K_d=c.K_d,
                                  actuator_pole=None if T == 0.0 else 1.0 / T,
                                  contact_damping=axis.damping_N_s_per_m)
    if timing.actuator_delay_s > 0.0:
        L0 = L0 * ct.tf(*ct.pade(timing.actuator_delay_s, PADE_ORDER))
    S = ct.tf(_sensor(timing))
    L = ct.minreal(L0 * S, verbose=False)
    closed = ct.minreal(ct.feedback(L0, S), verbose=False)
    return ForceLoopModel(L, closed, "f_d [N]", _describe(_explicit_description(c), True, axis, timing))


def _active_observer_model(loop, axis: ContactAxis, timing: LoopTiming) -> ForceLoopModel:
    """The active observer (or plain state-feedback) loop of Park & Khatib 2005 (eqs 13,
    19–31) on the contact axis, as :class:`~forcecontrol.control.MultiContactForceControl`
    runs it: the Kalman loop maps the measured force y = f_m and f_d to the contact
    coordinate's acceleration f* (its Kalman gain at the limit for the design's smallest
    noise variance R, :meth:`~forcecontrol.control.observers.ActiveObserver.limit_compensator`;
    the reference r = L_1 f_d enters the estimator's prediction one period later, eqs 23–26),
    and eq. 13 exerts ``F_c = Λ_n f* + f_m`` (+ b v: the model's bias, exact) along n.

    The design's own model (:func:`~forcecontrol.analysis.linear_models.force_loop_open_loop`,
    ϑ̈ = f* delayed) leaves out that eq. 13's compensation of the measured force goes through
    the same actuator delay: with the delay, ``Λ_n ϑ̈ = Λ_n f*_{k−d} + f_{m,k−d} − f``, whose
    difference from the design's plant is ``(f_{m,k−d} − f)/Λ_n``. This model keeps it (and
    tends to the design's loop as Λ_n grows; tested). L is broken at f_m. The loop's period
    must be the design's."""
    d = loop.design
    if timing.period_s is None or abs(timing.period_s - d.dt) > 1e-12 * d.dt:
        raise ConfigError(f"timing.period_s: expected the design's period {d.dt:g} s, got {timing.period_s!r}")
    R_var = float(d.noise_variance_min)
    A, K, C, D = loop.limit_compensator(R_var)
    Kv = K.ravel()
    G = (np.eye(len(Kv)) - np.outer(Kv, loop._C)) @ loop._Gamma  # (I − K C_m) Γ: r_{k−1} in the prediction
    Lp = loop._L + loop._damping * loop._rate_row  # f* = −L' x̂_k + L_1 f_d (eqs 23, 24, 18)
    n = len(Kv)
    lam, b = axis.apparent_mass_kg, axis.robot_damping_N_s_per_m
    # states [x̂_{k−1}, r_{k−1}]; inputs [f_d, f_m, x, v]; output F_c along n
    Ac = np.zeros((n + 1, n + 1))
    Ac[:n, :n] = A
    Ac[:n, n] = G
    Bc = np.zeros((n + 1, 4))
    Bc[:n, FM] = Kv
    Bc[n, R] = d.L_1
    Cc = np.zeros((1, n + 1))
    Cc[0, :n] = -lam * (Lp @ A)
    Cc[0, n] = -lam * float(Lp @ G)
    Dc = np.zeros((1, 4))
    Dc[0, R] = lam * d.L_1
    Dc[0, FM] = -lam * float(Lp @ Kv) + 1.0
    Dc[0, V] = b
    law = _Law(ct.ss(Ac, Bc, Cc, Dc, d.dt), "f_d [N]", True,
               f"{type(loop).__name__} (Park & Khatib 2005, eqs 13, 19-31), designed for k̂_s = {d.k_s:g} N/m, "
               f"delay {d.delay_steps} period(s), settling {d.settling_time:g} s; Kalman gain at its limit for "
               f"R = {R_var:g} N²; F_c = Λ_n f* + f_m along n")
    L, T = _assemble(law, axis, timing)
    return ForceLoopModel(L, T, law.input, _describe(law.description, True, axis, timing))


__all__ = ["ContactAxis", "ForceLoopModel", "LoopTiming", "PADE_ORDER", "apparent_mass_along", "force_loop_model",
           "robot_damping_along", "setup_force_loop_model", "supported_schemes"]

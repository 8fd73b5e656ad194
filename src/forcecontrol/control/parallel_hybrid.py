"""Parallel against hybrid force/position control on a task-space decoupled manipulator
(Chiaverini & Sciavicco 1988).

Task-space dynamics ``Λ(x) ẍ + μ(x, ẋ) + p(x) = γ`` (eq. 3), ``Λ = J⁻ᵀ A J⁻¹`` (eq. 5).
Nonlinear decoupling (eq. 9), with the estimates drawn from the controller's own model:

    γ = Λ̂ M_d⁻¹ u + μ̂ + p̂

makes the end effector a mass M_d driven by u; in joint torques, with τ = Jᵀ γ,

    τ = Â J⁻¹ (M_d⁻¹ u − J̇ q̇) + b̂(q, q̇),       b = C q̇ + F q̇ + g,

and with a contact force f_e (the force the end effector exerts on the environment) the
closed loop is ``M_d ẍ = u − M_d Λ⁻¹ f_e``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .._linalg import spd_solve
from .._validation import as_matrix, gain_matrix, positive
from ..errors import ConfigError
from ..robots.base import RobotModel
from .signals import Observation, Reference
from .task_space import TaskSpaceController
from .base import register_controller
from .gains import MATROWS, SCALAR, Gain, ratio_damping_matrix


def _rows_gain(value, field: str, rows, *, allow_zero: bool = False) -> np.ndarray:
    """A 3×3 translational gain (scalar, diagonal or SPD), restricted to the task rows."""
    K = gain_matrix(value, 3, field, allow_zero=allow_zero)
    i = np.asarray(rows)
    return K[np.ix_(i, i)]


class _Decoupled(TaskSpaceController):
    """Task-space decoupling (eq. 9) on the position rows of a frame. In free motion the
    decoupled arm's position error obeys ``M_d ë_x + K_v ė_x + K_p e_x = 0`` (eq. 15 without
    force terms): ``damping_ratio`` = ζ in place of K_v gives each of its modes the damping
    ratio ζ, ``K_v = 2 ζ M_d^½ (M_d^-½ K_p M_d^-½)^½ M_d^½`` on the task rows (``2 ζ √(M_d K_p)``
    per row for diagonal gains; :func:`~.gains.damping_from_ratio`)."""

    GAINS = {
        "M_d": Gain("kg", "the desired (decoupled) mass of the end effector, eq. 9", MATROWS),
        "K_p": Gain("N/m", "position stiffness K_p e_x of u", MATROWS),
        "K_v": Gain("N s/m", "position damping K_v ė_x of u; None: set by damping_ratio", MATROWS),
        "damping_ratio": Gain("1", "ζ of every mode of the free-motion loop M_d ë_x + K_v ė_x + K_p e_x = 0: sets "
                              "K_v = 2 ζ √(M_d K_p) per row (the modal form for matrices)", SCALAR, sets=("K_v",)),
        "task_rows": Gain("—", "which position rows 0..2 are controlled; None: the model's default", "sequence of int"),
    }

    def __init__(self, model: RobotModel, frame: str, *, M_d, K_p, K_v=None, damping_ratio: float | None = None,
                 task_rows=None, **task) -> None:
        super().__init__(model, frame, task_rows=task_rows, **task)
        if any(r >= 3 for r in self.rows):
            raise ConfigError(f"task_rows: parallel and hybrid control act on position rows 0..2, got {self.rows}")
        self.M_d = _rows_gain(M_d, "M_d", self.rows)
        self.K_p = _rows_gain(K_p, "K_p", self.rows)
        if damping_ratio is None and K_v is not None:
            self.K_v = _rows_gain(K_v, "K_v", self.rows)
        else:
            self.K_v = ratio_damping_matrix(K_v, "K_v", damping_ratio, "damping_ratio", self.M_d, self.K_p,
                                            len(self.rows))
        self.M_d_inv = np.linalg.inv(self.M_d)
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        self._t_prev: float | None = None
        self._integral = np.zeros(len(self.rows))

    def _period(self, t: float) -> float:
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        return dt

    def _terms(self, obs: Observation, ref: Reference):
        """State, frame, task Jacobian, Λ̂⁻¹ = J Â⁻¹ Jᵀ, and the errors e, ė on the rows. The state
        is the model's control_state: for this step's :meth:`_torque` only, nothing kept."""
        st = self.model.control_state(obs.q, obs.qd, self.frames)
        fs = st.frames[self.frame]
        i = self._idx
        J = fs.J[i]
        Lambda_inv = J @ spd_solve(st.M, J.T, "A(q)")
        e = (ref.p_d - fs.p)[i]
        ed = (ref.v_d - fs.v[:3])[i]
        return st, fs, J, Lambda_inv, e, ed

    def _torque(self, st, fs, u: np.ndarray) -> np.ndarray:
        """eq. 9 in joint torques: τ = Â J⁻¹ (M_d⁻¹ u − J̇q̇) + b̂ (J⁻¹ → J^# when redundant)."""
        return st.M @ self.resolve(st, fs, self.M_d_inv @ u) + st.tau_bias


@register_controller
class DecoupledParallelControl(_Decoupled):
    """Parallel force/position control (Chiaverini & Sciavicco 1988, eq. 13):

        u = M_d ẍ_d + K_v ė_x + K_p e_x + M_d Λ̂⁻¹ f_e + γ(e_f),   γ(e_f) = K_f e_f + K_i ∫ e_f dt

    with e_x = x_d − x and e_f = f_d − f_e, so that the closed loop is (eq. 15)

        M_d ë_x + K_v ė_x + K_p e_x + K_f e_f + K_i ∫ e_f dt = 0.

    The integral on the force error makes force dominate: at rest e_f = 0 even with a
    position error. Against an elastic plane f_e = K (x − x_o) with rank K = 1 and
    f_d ∈ R(K), the rest point is x_∞ = K⁺ f_d + (I − K⁺K) x_d + K⁺K x_o (eq. 20 with the
    Moore–Penrose inverse; the part of x_o in N(K) does not appear), and f_∞ = f_d (eq. 21).

    Internals: ``force_integral``.

    Sensor faults and anti-windup (``docs/safety.md``): the force integral advances by
    ``δt e_f`` with ``δt = integration_step(dt, e_f, ∫e_f)``: dt, or 0 on a sample whose reading
    the sensor guard rejected and on a step that follows a command clipped at the effort or
    rate limit, unless the step shrinks the integral (clamping by conditional integration: the
    integral holds while the command saturates, but may unwind).
    """

    summary = "parallel force/position control on a task-space decoupled arm (Chiaverini & Sciavicco 1988, eq. 13)"
    GAINS = {
        "K_f": Gain("1", "proportional force gain of γ(e_f) (N of u per N of error)", MATROWS),
        "K_i": Gain("1/s", "integral force gain of γ(e_f)", MATROWS),
    }

    def __init__(self, model: RobotModel, frame: str, *, M_d, K_p, K_v=None, K_f=0.0, K_i, sensor: str | None = None,
                 **task) -> None:
        super().__init__(model, frame, M_d=M_d, K_p=K_p, K_v=K_v, **task)
        self.K_f = _rows_gain(K_f, "K_f", self.rows, allow_zero=True)
        self.K_i = _rows_gain(K_i, "K_i", self.rows)
        self.sensor = sensor

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        dt = self._period(t)
        st, fs, _, Lambda_inv, e, ed = self._terms(obs, ref)
        i = self._idx
        f_e = obs.wrench(self.sensor)[:3][i]
        e_f = ref.h_d[:3][i] - f_e
        self._integral = self._integral + self.integration_step(dt, e_f, self._integral) * e_f
        self.internals = {"force_integral": self._integral.copy()}
        u = (self.M_d @ ref.a_d[i] + self.K_v @ ed + self.K_p @ e + self.M_d @ (Lambda_inv @ f_e)
             + self.K_f @ e_f + self.K_i @ self._integral)
        return self._torque(st, fs, u)


@register_controller
class HybridControl(_Decoupled):
    """Hybrid position/force control (Raibert & Craig 1981) on the same decoupled arm, as
    compared by Chiaverini & Sciavicco 1988: a selection matrix S (1 for a position-controlled
    axis, 0 for a force-controlled one) in a task frame R_t, ``S_W = R_t S R_tᵀ``,

        u = S_W (M_d ẍ_d + K_v ė_x + K_p e_x)
          + (I − S_W)(M_d Λ̂⁻¹ f_e + K_fh e_f + K_ih ∫ e_f dt − K_vh ẋ)

    The position subspace is the resolved-acceleration loop of eq. 11 and uses no force
    measurement: a contact force acting on it enters as in eq. 12, ``M_d ẍ + M_d Λ⁻¹ f_e = u``,
    which is what the stiff position loop meets at an unplanned impact (event iii). The
    contact-force compensation M_d Λ̂⁻¹ f_e acts in the force subspace only, where the force
    loop then sees the closed loop of eq. 15 without its position terms. S_W commutes with an
    isotropic M_d, the case the paper's comparison assumes.

    The switching instant is part of the plan: before ``switch_time`` S = I (pure position
    control, as for the approach), from it on S = ``selection``; the force integral starts at
    the switch. Position gains as the parallel scheme's; K_fh, K_ih, K_vh the force loop's,
    chosen for a good impact.

    Sensor faults and anti-windup (``docs/safety.md``): the force integral advances by
    ``δt e_f`` with ``δt = integration_step(dt, e_f, ∫e_f)``: dt, or 0 on a sample whose reading
    the sensor guard rejected and on a step that follows a command clipped at the effort or
    rate limit, unless the step shrinks the integral (clamping by conditional integration: the
    integral holds while the command saturates, but may unwind).
    """

    summary = "hybrid position/force control with a planned switch of the selection matrix (Raibert & Craig 1981)"
    GAINS = {
        "K_fh": Gain("1", "proportional force gain of the force subspace", MATROWS),
        "K_ih": Gain("1/s", "integral force gain of the force subspace", MATROWS),
        "K_vh": Gain("N s/m", "velocity damping −K_vh ẋ of the force subspace", MATROWS),
        "selection": Gain("1", "diagonal of S in the task frame after the switch: 1 position-, 0 force-controlled",
                          "(3,)"),
        "switch_time": Gain("s", "the planned instant of contact, from which S = selection (before: S = I)", "scalar"),
        "task_frame": Gain("1", "R_t, the task frame's axes in W; None: the identity", "(3, 3)"),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        M_d,
        K_p,
        K_v=None,
        K_fh=0.0,
        K_ih,
        K_vh=0.0,
        selection: Sequence[float],
        switch_time: float,
        task_frame=None,
        sensor: str | None = None,
        **task,
    ) -> None:
        super().__init__(model, frame, M_d=M_d, K_p=K_p, K_v=K_v, **task)
        try:
            s = np.asarray(selection, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"selection: expected three entries, each 0 or 1, got {selection!r}") from None
        if s.shape != (3,) or not np.all((s == 0.0) | (s == 1.0)):
            raise ConfigError(f"selection: expected three entries, each 0 or 1, got {list(np.atleast_1d(s))}")
        R_t = np.eye(3) if task_frame is None else as_matrix(task_frame, (3, 3), "task_frame")
        if not np.allclose(R_t @ R_t.T, np.eye(3), atol=1e-9):
            raise ConfigError("task_frame: expected a rotation matrix")
        i = np.arange(3)[self._idx]
        self.S_after = (R_t @ np.diag(s) @ R_t.T)[np.ix_(i, i)]
        self.switch_time = positive(switch_time, "switch_time", allow_zero=True)
        self.K_fh = _rows_gain(K_fh, "K_fh", self.rows, allow_zero=True)
        self.K_ih = _rows_gain(K_ih, "K_ih", self.rows)
        self.K_vh = _rows_gain(K_vh, "K_vh", self.rows, allow_zero=True)
        self.sensor = sensor
        self._eye = np.eye(len(self.rows))

    def selection_at(self, t: float) -> np.ndarray:
        """S_W on the task rows at time t."""
        return self.S_after if t >= self.switch_time else self._eye

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        dt = self._period(t)
        st, fs, _, Lambda_inv, e, ed = self._terms(obs, ref)
        i = self._idx
        S = self.selection_at(t)
        F = self._eye - S
        f_e = obs.wrench(self.sensor)[:3][i]
        e_f = ref.h_d[:3][i] - f_e
        if t >= self.switch_time:
            e_F = F @ e_f
            self._integral = self._integral + self.integration_step(dt, e_F, self._integral) * e_F
        self.internals = {"force_integral": self._integral.copy(), "position_axes": np.diag(S).copy()}
        u_position = self.M_d @ ref.a_d[i] + self.K_v @ ed + self.K_p @ e
        u_force = self.K_fh @ e_f + self.K_ih @ self._integral - self.K_vh @ fs.v[:3][i]
        return self._torque(st, fs, S @ u_position + F @ (self.M_d @ (Lambda_inv @ f_e) + u_force))


__all__ = ["DecoupledParallelControl", "HybridControl"]

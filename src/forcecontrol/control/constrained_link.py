"""Force control of a kinematically constrained link whose contact point is moved by the
environment (Ohkami, Matsunaga & Lakhani 1996, §4, eqs 2–10).

A one-degree-of-freedom arm presses its tip on a plate that moves the tip along the plate's
normal n: ``nᵀ p(q) = s(t)``. With J_n = nᵀ J_v (1 × 1) and the contact force F that the
tip exerts on the plate along n, the moment balance ``M q̈ + h = τ − J_nᵀ F`` and the
constraint's second derivative ``J_n q̈ + nᵀ J̇ q̇ = s̈`` give (eqs 2–8)

    F = b_τ τ + ξ(q, q̇, s̈),   b_τ = 1 / J_n,   ξ = −[h + M (s̈ − nᵀ J̇q̇) / J_n] / J_n.

For the paper's link (inertia I about the pivot, tip at distance l, y = −l sin θ pressed
along y) this is ``F = −τ/(l cos θ) + ξ`` with ``ξ = −I (ÿ − l θ̇² sin θ)/(l cos θ)²`` (the
sign of each term follows the sign conventions of the plate normal): the force depends on
the torque AND on the inertial force that the disturbance imposes. The disturbance
feedback linearisation of eq. 9 chooses

    τ = [F_d + K_p e + K_i ∫ e dt + K_d ė − ξ̂] / b̂_τ,       e = F_d − F,

so that ``F = F_d + K_p e + K_i ∫e + K_d ė``, i.e. ``K_d ë + (1 + K_p) ė + K_i e = 0``
(eq. 10) whatever the plate does; it needs the plate's acceleration s̈ (an accelerometer at
the tip). ``nonlinear=False`` drops ξ̂: pure PI force control through b̂_τ.
"""

from __future__ import annotations

import numpy as np

from .._validation import positive
from ..errors import ConfigError
from ..robots.base import RobotModel
from ..robots.state import RobotState
from .base import Controller, register_controller
from .gains import SCALAR, Gain
from .signals import Observation, ProjectsOnNormal, Reference


@register_controller
class DisturbanceFeedbackForceControl(ProjectsOnNormal, Controller):
    """PI(D) force control of a constrained 1-DOF link with or without the nonlinear
    disturbance feedback of Ohkami et al. 1996, eq. 9 (module docstring).

    Parameters: the model (one joint), the tip frame, the gains (Gains section), the force
    sensor and accelerometer names (the only ones if None). Internals: ``force_integral``,
    ``xi``.

    Sensor faults and anti-windup (``docs/safety.md``): the integral advances by
    ``δt e`` with ``δt = integration_step(dt, e, ∫e)``: dt, or 0 on a sample whose reading the
    sensor guard rejected and on a step that follows a command clipped at the effort or rate
    limit, unless the step shrinks ∫e (clamping by conditional integration; the integral may
    unwind while the command saturates). ė is 0 on the first step and on a repeated instant (dt = 0).
    """

    summary = "force control of a constrained link with disturbance feedback linearisation (Ohkami et al. 1996, eq. 9)"
    GAINS = {
        "normal": Gain("1", "the plate normal n in W (the pushing direction), normalised", "(3,)"),
        "K_p": Gain("1", "proportional force gain of eq. 9 (N of force per N of error)", SCALAR),
        "K_i": Gain("1/s", "integral force gain of eq. 9", SCALAR),
        "K_d": Gain("s", "derivative force gain of eq. 9; eq. 10: K_d ë + (1 + K_p) ė + K_i e = 0", SCALAR),
        "nonlinear": Gain("—", "True: feed back the disturbance ξ̂ (eq. 9, needs the accelerometer); False: PI(D) "
                          "force control through b̂_τ only"),
    }

    def __init__(self, model: RobotModel, frame: str, *, normal, K_p: float, K_i: float, K_d: float = 0.0,
                 nonlinear: bool = True, sensor: str | None = None, accelerometer: str | None = None) -> None:
        if model.nq != 1:
            raise ConfigError(f"model: expected a one-joint link, got {model.nq} joints")
        super().__init__(model, (frame,))
        self.frame = frame
        self.normal = normal  # validated, read-only, and its projection made (ProjectsOnNormal)
        self.K_p = positive(K_p, "K_p", allow_zero=True)
        self.K_i = positive(K_i, "K_i", allow_zero=True)
        self.K_d = positive(K_d, "K_d", allow_zero=True)
        self.nonlinear = bool(nonlinear)
        self.sensor, self.accelerometer = sensor, accelerometer
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        self._t_prev: float | None = None
        self._e_prev = 0.0
        self._integral = 0.0

    def force_model(self, q, qd, s_dd: float) -> tuple[float, float]:
        """(b_τ, ξ) of F = b_τ τ + ξ at (q, q̇) for the plate acceleration s̈ [m/s²]."""
        st = self.model.state(q, qd, self.frames)
        J_n = self._pressing_jacobian(st)
        return 1.0 / J_n, self._disturbance(st, J_n, s_dd)

    def _pressing_jacobian(self, st: RobotState) -> float:
        """J_n = nᵀ J_v [m/rad], checked non-zero (the link can press along n)."""
        J_n = self._along_normal(st.frames[self.frame].J[:, 0])
        if abs(J_n) < 1e-9:
            raise ConfigError("normal: the link cannot press along it here (nᵀ J = 0)")
        return J_n

    def _disturbance(self, st: RobotState, J_n: float, s_dd: float) -> float:
        """ξ = −[h + M (s̈ − nᵀ J̇q̇) / J_n] / J_n [N] (eqs 2-8)."""
        qdd = (s_dd - self._along_normal(st.frames[self.frame].Jdqd)) / J_n
        return -(st.tau_bias.item() + st.M.item() * qdd) / J_n

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        F = self._along_normal(obs.wrench(self.sensor))
        F_d = self._along_normal(ref.h_d)
        e = F_d - F
        if self._t_prev is None:
            dt, de = 0.0, 0.0
        else:
            dt = t - self._t_prev
            de = (e - self._e_prev) / dt if dt > 0.0 else 0.0
        self._t_prev, self._e_prev = t, e
        self._integral += self.integration_step(dt, e, self._integral) * e
        st = self.model.control_state(obs.q, obs.qd, self.frames)  # read at once, nothing kept
        J_n = self._pressing_jacobian(st)
        b_tau = 1.0 / J_n  # (b_τ, ξ) as force_model; ξ only where it is fed back
        xi = self._disturbance(st, J_n, self._along_normal(obs.acceleration(self.accelerometer))) if self.nonlinear else 0.0
        self.internals = {"force_integral": np.array([self._integral]), "xi": np.array([xi])}
        return np.array([(F_d + self.K_p * e + self.K_i * self._integral + self.K_d * de - xi) / b_tau])

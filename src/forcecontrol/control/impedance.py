"""Impedance control with force measurement (Siciliano & Villani 2000, §3.2, eqs 41–45)."""

from __future__ import annotations

import functools
import math

import numpy as np

from .._linalg import SingularMatrixError
from ..errors import ConfigError, ShapeError
from ..robots.base import RobotModel
from ..robots.compiled import use_compiled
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

    ``controller.compiled = True`` computes the same law (eqs 41, 42, 10) compiled by numba
    (:func:`_law_kernel`): one call past Pinocchio's in place of the numpy path's two dozen
    small array operations, about 2.5 times cheaper per step on the Panda
    (``benchmarks/bench_control_step.py``). It is optional, not the default: its sums run
    in another order than numpy's BLAS calls, so its torques equal the numpy path's to
    1e-12 rather than bit for bit (and every reproduced result is defined on the numpy
    path); numba is the optional extra ``forcecontrol[fast]``, and a cold cache costs
    seconds of compilation on the first step. It takes the quaternion error (or position
    rows only) and a constant damping λ (``singular_region`` 0); the safety layer is the
    same on either path.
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
        self._compiled = False
        self._rows_array = np.array(self.rows, dtype=np.int64)
        self._params: tuple[tuple[float, float, float], np.ndarray] | None = None

    @property
    def compiled(self) -> bool:
        """Whether :meth:`compute` runs the numba kernel (True) or numpy (False, the default;
        see the class docstring)."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool) -> None:
        if not isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"compiled: expected True or False, got {value!r}")
        if value:
            self._check_compilable()
            use_compiled(True, "compiled")  # a ConfigError naming the extra without numba
            _compiled_law_kernel()
        self._compiled = bool(value)

    def _check_compilable(self) -> None:
        """The law's settings the compiled kernel computes (checked when ``compiled`` is set
        and at each compiled step: they are public attributes)."""
        if self._rot and self.orientation != "quaternion":
            raise ConfigError(f"compiled: the compiled law takes the quaternion orientation error, got "
                              f"orientation = {self.orientation!r} (set compiled = False)")
        if self.singular_region:
            raise ConfigError(f"compiled: the compiled law takes a constant damping, got singular_region = "
                              f"{self.singular_region:g} (set singular_region = 0 or compiled = False)")

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        if self._compiled:
            return self._compute_compiled(obs, ref)
        # the law reads its state at once and keeps nothing of it: the model's control_state
        # (PinocchioRobot's skips the copies and read-only flags of state())
        st = self.model.control_state(obs.q, obs.qd, self.frames)
        fs = st.frames[self.frame]
        h = obs.wrench(self.sensor)
        a = self.task_acceleration(fs, ref, self.K_P, self.K_D, self.K_M_inv, h)
        # eq. 41 compensates the whole measured wrench, on every row, whatever the task rows
        # (ndarray.dot: the BLAS product of @, with less overhead per call)
        tau = st.M.dot(self.resolve(st, fs, a))
        tau += st.tau_bias
        tau += fs.J.T.dot(h)
        return tau

    def _compute_compiled(self, obs: Observation, ref: Reference) -> np.ndarray:
        """:meth:`compute` by the numba kernel (``compiled = True``), on Pinocchio's own
        arrays where the model is a PinocchioRobot (``law_arrays``), else on its state."""
        self._check_compilable()
        model = self.model
        q, qd = model.check_q_qd(obs.q, obs.qd)
        arrays = model.law_arrays(q, qd, self.frame)
        if arrays is None:
            st = model.state(q, qd, self.frames)
            fs = st.frames[self.frame]
            H = np.eye(4)
            H[:3, :3], H[:3, 3] = fs.R, fs.p
            # the state's τ_bias as C q̇ + g with F = 0
            q, qd, M, nle, J, Jdqd, F = st.q, st.qd, st.M, st.tau_bias, fs.J, fs.Jdqd, np.zeros(model.nq)
        else:
            M, nle, F, H, J, Jdqd = arrays
        tau, status = _compiled_law_kernel()(
            q, qd, M, nle, F, H, J, Jdqd, _vector(obs.wrench(self.sensor), 6, "measured wrench"),
            _vector(ref.p_d, 3, "reference.p_d"), _vector(ref.v_d, 3, "reference.v_d"),
            _vector(ref.a_d, 3, "reference.a_d"), _rotation(ref.R_d), _vector(ref.w_d, 3, "reference.w_d"),
            _vector(ref.wd_d, 3, "reference.wd_d"), self._gain_block(self.K_P, self.K_D, self.K_M_inv),
            *self._kernel_params())
        if status:
            raise SingularMatrixError("task Jacobian: expected an invertible matrix (singular)" if status == 1 else
                                      "J Jᵀ: expected a symmetric positive definite matrix (Cholesky failed)")
        return tau

    def _kernel_params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The task rows, q_null and (K_n, D_n, λ², has-rotation-rows) for the kernel, kept
        for the values last read (they are public attributes: read every step)."""
        key = (self.null_stiffness, self.null_damping, self.damping)
        cached = self._params
        if cached is None or cached[0] != key:
            K_n, D_n, lam = key
            params = np.array([K_n, D_n, lam * lam, 1.0 if self._rot else 0.0])
            cached = self._params = (key, params)
        return self._rows_array, _vector(self.q_null, self.model.nq, "q_null"), cached[1]


# -- the compiled path (numba, optional: controller.compiled = True) ----------------------
def _law_kernel(q, qd, M, nle, damping, H, J, Jdqd, h, p_d, v_d, a_d, R_d, w_d, wd_d, G, rows, q_null,
                params):  # pragma: no cover - compiled by numba (tests/test_panda_speed_compiled.py)
    """Eqs 41, 42, 10 with the quaternion error (eq. 22), the law of
    :meth:`ImpedanceControl.compute` in loops for numba: (τ, 0), or (τ unset, 1) when the
    square task Jacobian is singular, (τ unset, 2) when J Jᵀ + λ² I is not positive definite.

    The state: q [rad], q̇ [rad/s] (n,), M (n, n) [kg m²], nle = C q̇ + g (n,) [N m] and the
    joint damping F (n,) [N m s/rad] (τ_bias = nle + F q̇), the frame's placement H (4, 4) in
    W [m], J (6, n) and J̇q̇ (6,) in W; h (6,) the measured wrench [N, N m] in W; the
    reference in W. ``G`` is the gain block of :meth:`TaskSpaceController._gain_block` on
    the task rows ``rows``; ``q_null`` (n,) the posture [rad]; ``params`` = (K_n [1/s²],
    D_n [1/s], λ², 1 if a rotational row is controlled else 0). Round-off differs from the
    numpy path (BLAS sums in another order): equal to 1e-12, not bit for bit.
    """
    n = qd.shape[0]
    k = rows.shape[0]
    K_n, D_n, lam2 = params[0], params[1], params[2]
    tau = np.empty(n)
    # the twist v = J q̇
    v = np.empty(6)
    for i in range(6):
        s = 0.0
        for j in range(n):
            s += J[i, j] * qd[j]
        v[i] = s
    # the pose error e = [p_d − p; R_e ε_de] (eq. 22: the vector part of the quaternion of
    # E = R_d R_eᵀ, η ≥ 0, by Shepperd's method), its rate ė and ẍ_d, all in W
    e = np.empty(6)
    ed = np.empty(6)
    xdd = np.empty(6)
    for i in range(3):
        e[i] = p_d[i] - H[i, 3]
        ed[i] = v_d[i] - v[i]
        ed[3 + i] = w_d[i] - v[3 + i]
        xdd[i] = a_d[i]
        xdd[3 + i] = wd_d[i]
    e[3] = e[4] = e[5] = 0.0
    if params[3] != 0.0:
        E = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                E[i, j] = R_d[i, 0] * H[j, 0] + R_d[i, 1] * H[j, 1] + R_d[i, 2] * H[j, 2]
        t = E[0, 0] + E[1, 1] + E[2, 2]
        if t >= E[0, 0] and t >= E[1, 1] and t >= E[2, 2]:
            w = 0.5 * math.sqrt(max(1.0 + t, 0.0))
            f = 0.25 / w
            x, y, z = (E[2, 1] - E[1, 2]) * f, (E[0, 2] - E[2, 0]) * f, (E[1, 0] - E[0, 1]) * f
        elif E[0, 0] >= E[1, 1] and E[0, 0] >= E[2, 2]:
            x = 0.5 * math.sqrt(max(1.0 + E[0, 0] - E[1, 1] - E[2, 2], 0.0))
            f = 0.25 / x
            w, y, z = (E[2, 1] - E[1, 2]) * f, (E[0, 1] + E[1, 0]) * f, (E[0, 2] + E[2, 0]) * f
        elif E[1, 1] >= E[2, 2]:
            y = 0.5 * math.sqrt(max(1.0 - E[0, 0] + E[1, 1] - E[2, 2], 0.0))
            f = 0.25 / y
            w, x, z = (E[0, 2] - E[2, 0]) * f, (E[0, 1] + E[1, 0]) * f, (E[1, 2] + E[2, 1]) * f
        else:
            z = 0.5 * math.sqrt(max(1.0 - E[0, 0] - E[1, 1] + E[2, 2], 0.0))
            f = 0.25 / z
            w, x, y = (E[1, 0] - E[0, 1]) * f, (E[0, 2] + E[2, 0]) * f, (E[1, 2] + E[2, 1]) * f
        nq = math.sqrt(w * w + x * x + y * y + z * z)
        if w < 0.0:
            nq = -nq
        e[3], e[4], e[5] = x / nq, y / nq, z / nq
    # a = ẍ_d + K_M⁻¹ (K_D ė + K_P e − h) = G [ė; e; h; ẍ_d] on the task rows (eq. 42), minus J̇q̇
    r = np.empty(k)
    Jr = np.empty((k, n))
    for i in range(k):
        s = 0.0
        for j in range(k):
            rj = rows[j]
            s += G[i, j] * ed[rj] + G[i, k + j] * e[rj] + G[i, 2 * k + j] * h[rj] + G[i, 3 * k + j] * xdd[rj]
        r[i] = s - Jdqd[rows[i]]
        for j in range(n):
            Jr[i, j] = J[rows[i], j]
    alpha = np.zeros(n)
    if n == k and lam2 == 0.0:
        # α = J⁻¹ (a − J̇q̇) (eq. 10), Gaussian elimination with partial pivoting
        A = Jr.copy()
        b = r.copy()
        for c in range(n):
            piv = c
            for i in range(c + 1, n):
                if abs(A[i, c]) > abs(A[piv, c]):
                    piv = i
            if A[piv, c] == 0.0:
                return tau, 1
            if piv != c:
                for j in range(n):
                    A[c, j], A[piv, j] = A[piv, j], A[c, j]
                b[c], b[piv] = b[piv], b[c]
            for i in range(c + 1, n):
                m = A[i, c] / A[c, c]
                for j in range(c, n):
                    A[i, j] -= m * A[c, j]
                b[i] -= m * b[c]
        for i in range(n - 1, -1, -1):
            s = b[i]
            for j in range(i + 1, n):
                s -= A[i, j] * alpha[j]
            alpha[i] = s / A[i, i]
    else:
        # α = J^# (a − J̇q̇) + (I − J^# J) q̈_0 with J^# = Jᵀ (J Jᵀ + λ² I)⁻¹ (eq. 10):
        # Cholesky of J Jᵀ + λ² I, the right-hand side a − J̇q̇ − J q̈_0
        q0dd = np.zeros(n)
        if n > k and (K_n != 0.0 or D_n != 0.0):
            for j in range(n):
                q0dd[j] = K_n * (q_null[j] - q[j]) - D_n * qd[j]
        L = np.zeros((k, k))
        for i in range(k):
            for j in range(i + 1):
                s = 0.0
                for c in range(n):
                    s += Jr[i, c] * Jr[j, c]
                if i == j:
                    s += lam2
                for c in range(j):
                    s -= L[i, c] * L[j, c]
                if i == j:
                    if s <= 0.0:  # (a NaN passes on: the safety layer names the non-finite torque)
                        return tau, 2
                    L[i, i] = math.sqrt(s)
                else:
                    L[i, j] = s / L[j, j]
        b = np.empty(k)
        for i in range(k):
            s = r[i]
            for c in range(n):
                s -= Jr[i, c] * q0dd[c]
            for c in range(i):
                s -= L[i, c] * b[c]
            b[i] = s / L[i, i]
        for i in range(k - 1, -1, -1):
            s = b[i]
            for c in range(i + 1, k):
                s -= L[c, i] * b[c]
            b[i] = s / L[i, i]
        for j in range(n):
            s = q0dd[j]
            for i in range(k):
                s += Jr[i, j] * b[i]
            alpha[j] = s
    # τ = M α + τ_bias + Jᵀ h (eq. 41)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += M[i, j] * alpha[j]
        s += nle[i] + damping[i] * qd[i]
        for c in range(6):
            s += J[c, i] * h[c]
        tau[i] = s
    return tau, 0


@functools.cache
def _compiled_law_kernel():
    """:func:`_law_kernel` compiled by numba (``cache=True``: once per machine), on first use:
    importing numba costs a fraction of a second that the numpy path should not pay.

    One signature, every array read-only of any layout, so that Pinocchio's arrays
    (column-major M and H, views) and a read-only state's are one compiled function,
    not one each."""
    from numba import njit, types

    def array(ndim: int, dtype=types.float64):
        return types.Array(dtype, ndim, "A", readonly=True)

    v, m = array(1), array(2)
    signature = types.Tuple((types.float64[::1], types.int64))(
        v, v, m, v, v, m, m, v, v, v, v, v, m, v, v, m, array(1, types.int64), v, v)
    return njit(signature, cache=True)(_law_kernel)


def _vector(x, n: int, field: str) -> np.ndarray:
    """x as an (n,) float array for the kernel (not copied when it is one; scalars broadcast,
    as the numpy path's; a wrong shape is a ShapeError naming ``field``)."""
    if type(x) is np.ndarray and x.shape == (n,) and x.dtype == np.float64:
        return x
    try:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (n,)))
    except ValueError:
        raise ShapeError(f"{field}: expected a ({n},) vector, got shape {np.shape(x)}") from None


def _rotation(R) -> np.ndarray:
    """R as a (3, 3) float array for the kernel (checked a rotation by Controller.step)."""
    if type(R) is np.ndarray and R.shape == (3, 3) and R.dtype == np.float64:
        return R
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ShapeError(f"reference.R_d: expected a (3, 3) rotation matrix, got shape {R.shape}")
    return R


__all__ = ["ImpedanceControl"]

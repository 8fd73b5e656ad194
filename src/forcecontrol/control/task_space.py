"""Pieces shared by task-space controllers: the task rows, the pose error, and the
resolved acceleration q̈ = J⁻¹ (a − J̇q̇) (Siciliano & Villani 2000, eq. 10)."""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from .._linalg import solve, spd_solve
from .._validation import as_vector, gain_matrix, positive
from ..errors import ConfigError
from ..robots.base import RobotModel
from ..robots.state import FrameState, RobotState
from ..spatial import (
    EULER_CONVENTIONS,
    euler_rate_matrix,
    euler_rate_matrix_dot,
    matrix_to_euler,
)
from ..spatial.orientation_errors import _quaternion_error_world
from .base import Controller
from .gains import SCALAR, Gain, damping_from_ratio, gain_or_parameter
from .signals import Reference

ORIENTATIONS = ("quaternion",) + tuple(EULER_CONVENTIONS)
_ZERO3 = [0.0, 0.0, 0.0]
_ZERO6 = [0.0] * 6


def _floats(x, n: int) -> list[float]:
    """x, an (n,) array (or anything that broadcasts to one), as a list of n floats."""
    if type(x) is np.ndarray and x.shape == (n,):
        return x.tolist()
    return np.broadcast_to(np.asarray(x, dtype=float), (n,)).tolist()


def block_gain(translational, rotational, field: str, rows: Sequence[int], *, allow_zero: bool = False) -> np.ndarray:
    """The (k, k) gain on the task rows from 3×3 translational and rotational blocks.

    Each block may be a scalar, a diagonal or a symmetric positive definite matrix; the
    blocks are validated whole before the task rows are selected.
    """
    K = np.zeros((6, 6))
    K[:3, :3] = gain_matrix(translational, 3, f"{field}p", allow_zero=allow_zero)
    K[3:, 3:] = gain_matrix(rotational, 3, f"{field}o", allow_zero=allow_zero)
    idx = np.asarray(rows)
    return K[np.ix_(idx, idx)]


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π) [rad]."""
    return (a + np.pi) % (2 * np.pi) - np.pi


class TaskSpaceController(Controller):
    """Base of controllers acting on one frame's pose.

    The frame, task rows, orientation error, inverse and null-space posture are set by the
    keywords of the Gains section (generated from ``GAINS``). The null-space posture term
    ``q̈_0 = K_n (q_null − q) − D_n q̇`` is a joint ACCELERATION, added to the resolved
    acceleration α through the null-space projector ``I − J^# J`` (eq. 10 for a redundant
    arm) and multiplied by the model's inertia with the rest of α: K_n is in 1/s² and D_n in
    1/s, whatever the joint's inertia (a stiffness K_n of 25/s² is a 5 rad/s posture mode).
    """

    GAINS = {
        "task_rows": Gain("—", "which rows of [p; orientation] are controlled (indices 0..5, x y z rx ry rz); "
                          "None: the model's default_task_rows (all six; x, y for a planar arm)", "sequence of int"),
        "orientation": Gain("—", "the orientation error: 'quaternion' (ε_de of eq. 21, in W as R_e ε_de, eq. 22; "
                            "ε = sin(θ/2) k, not an angle) or an Euler convention 'ZYX'/'ZYZ' (φ_d − φ_e, eqs 17-20)"),
        "damping": Gain("m on the position rows, 1 on the rotational rows (the units of J's entries)",
                        "λ of the damped least-squares inverse J^# = Jᵀ (J Jᵀ + λ² I)⁻¹; 0: the exact inverse "
                        "(pseudo-inverse when redundant)", SCALAR),
        "singular_region": Gain("as damping (a singular value of J)",
                                "ε > 0 makes the damping variable: λ² = damping² (1 − (σ_min/ε)²) where the smallest "
                                "singular value σ_min of J is below ε, 0 elsewhere; 0: constant damping", SCALAR),
        "null_stiffness": Gain("1/s²", "K_n of the null-space posture acceleration q̈_0 = K_n (q_null − q) − D_n q̇ "
                               "(a joint acceleration projected by I − J^# J, eq. 10; redundant task only)", SCALAR),
        "null_damping": Gain("1/s", "D_n of the null-space posture acceleration q̈_0 = K_n (q_null − q) − D_n q̇", SCALAR),
        "q_null": Gain("rad (m for a prismatic joint)", "the posture q_null of the null-space term; None: model.q_home",
                       "(n,)"),
    }

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        *,
        task_rows: Iterable[int] | None = None,
        orientation: str = "quaternion",
        damping: float = 0.0,
        singular_region: float = 0.0,
        null_stiffness: float = 0.0,
        null_damping: float = 0.0,
        q_null: Sequence[float] | None = None,
    ) -> None:
        super().__init__(model, (frame,))
        self.frame = frame
        rows = tuple(model.default_task_rows if task_rows is None else task_rows)
        if not rows or len(set(rows)) != len(rows) or any(r not in range(6) for r in rows):
            raise ConfigError(f"task_rows: expected distinct indices in 0..5, got {rows}")
        if len(rows) > model.nq:
            raise ConfigError(
                f"task_rows: {len(rows)} task rows {list(rows)} exceed the {model.nq} joints of robot {model.name!r}; "
                f"give task_rows, at most {model.nq} of the rows 0..5 (x, y, z, rx, ry, rz) that the robot moves "
                "(robot.task_rows in a task file, task_rows in a demo)"
            )
        self.rows = rows
        # a contiguous run of rows indexes by a slice (a view), any other set by an index array
        contiguous = rows == tuple(range(rows[0], rows[0] + len(rows)))
        self._idx = slice(rows[0], rows[0] + len(rows)) if contiguous else np.asarray(rows)
        self._rows_list = None if rows == (0, 1, 2, 3, 4, 5) else list(rows)
        self._gain_cache: tuple | None = None
        if orientation not in ORIENTATIONS:
            raise ConfigError(f"orientation: expected one of {list(ORIENTATIONS)}, got {orientation!r}")
        self.orientation = orientation
        self.damping = positive(damping, "damping", allow_zero=True)
        self.singular_region = positive(singular_region, "singular_region", allow_zero=True)
        if self.singular_region and not self.damping:
            raise ConfigError("singular_region: needs a damping > 0 to apply near singularities")
        self.redundant = model.nq > len(rows)
        self.null_stiffness = positive(null_stiffness, "null_stiffness", allow_zero=True)
        self.null_damping = positive(null_damping, "null_damping", allow_zero=True)
        self.q_null = model.q_home if q_null is None else q_null
        self._rot = any(r >= 3 for r in rows)
        if self._rot and orientation != "quaternion" and not {3, 4, 5} <= set(rows):
            raise ConfigError(
                f"task_rows: an Euler-angle orientation error needs all three rotational rows 3, 4, 5, got {rows}"
            )

    def task_damping(self, K_Dp, K_Do, zeta_p, zeta_o, K_M: np.ndarray, K_P: np.ndarray, field: str = "K_D", *,
                     fallback_o: float = 1.0) -> np.ndarray:
        """The (k, k) damping gain on the task rows: the blocks K_Dp, K_Do as given, or set by
        the damping ratios ζ_p (``damping_ratio_p``), ζ_o (``damping_ratio_o``) of the loop
        ``K_M ë + K_D ė + K_P e = 0`` on the task rows (K_M, K_P (k, k) on the task rows; the
        identity K_M for a motion loop): ``K_D = 2 ζ K_M^½ (K_M^-½ K_P K_M^-½)^½ K_M^½`` per
        block (:func:`~.gains.damping_from_ratio`), ``2 ζ √(m k)`` per row for diagonal gains.

        With the quaternion error the rotational stiffness acts on ε = sin(θ/2) k, a moment
        K_Po ε ≈ (K_Po/2) θ at small angles: ζ_o is the small-angle damping ratio, with K_Po/2
        as the stiffness. With Euler angles the rotational loop is linear in φ (eq. 45).
        K_Do left None (and no ζ_o) is ``fallback_o``; K_Dp left None needs ζ_p.
        """
        gain_or_parameter(K_Dp, f"{field}p", zeta_p, "damping_ratio_p")
        gain_or_parameter(K_Do, f"{field}o", zeta_o, "damping_ratio_o")
        if K_Dp is None and zeta_p is None:
            raise ConfigError(f"{field}p: expected a damping gain, or the damping ratio damping_ratio_p, got neither")
        K_D = block_gain(1.0 if K_Dp is None else K_Dp, fallback_o if K_Do is None else K_Do, field, self.rows)
        rows = np.asarray(self.rows)
        rot_scale = 0.5 if self.orientation == "quaternion" else 1.0
        for zeta, name, sel, scale in ((zeta_p, "damping_ratio_p", rows < 3, 1.0),
                                       (zeta_o, "damping_ratio_o", rows >= 3, rot_scale)):
            if zeta is None or not sel.any():
                continue
            ix = np.ix_(sel, sel)
            K_D[ix] = damping_from_ratio(K_M[ix], scale * K_P[ix], positive(zeta, name))
        return K_D

    # -- errors and the task-space acceleration --------------------------------------
    def task_acceleration(
        self,
        fs: FrameState,
        ref: Reference,
        K_P: np.ndarray,
        K_D: np.ndarray,
        K_M_inv: np.ndarray | None = None,
        h: np.ndarray | None = None,
    ) -> np.ndarray:
        """The commanded task acceleration a on the task rows.

        With the pose error e = [p_d − p_e; o_de] and its rate ė,

            y = ẍ_d + K_M⁻¹ (K_D ė + K_P e − h_eq),

        and a = y for the position rows and for the quaternion orientation error
        (o_de = R_e ε_de in W, ω-rates: eqs 15, 22, 42), or a_o = T(φ_e) y_o + Ṫ(φ_e, φ̇_e) φ̇_e
        with Euler angles (o_de = φ_d − φ_e, φ-rates: eqs 18, 43). ``h`` is the measured wrench
        the robot exerts [f; μ] in W; the equivalent moment is μ for the quaternion form
        and Tᵀ(φ_e) μ for the Euler form (eq. 43). Without K_M and h this is the motion law.

        Computed for the quaternion error (and position-only rows) as ``y = G [ė; e; h; ẍ_d]``,
        one product with the constant block G of :meth:`_gain_block`, the error terms formed
        in plain floats; the Euler form is :meth:`_euler_task_acceleration`. Both equal the
        law term by term to rounding (tests/control/test_impedance_law.py).
        """
        if self._rot and self.orientation != "quaternion":
            return self._euler_task_acceleration(fs, ref, K_P, K_D, K_M_inv, h)
        # position rows and the quaternion error (eqs 15, 22, 42) in plain floats: e, ė and
        # ẍ_d are 3-vectors and a quaternion, where numpy's per-call overhead is most of the cost
        p, v = fs.p.tolist(), fs.v.tolist()
        p_d, v_d, a_d = _floats(ref.p_d, 3), _floats(ref.v_d, 3), _floats(ref.a_d, 3)
        e = [p_d[0] - p[0], p_d[1] - p[1], p_d[2] - p[2]]
        ed = [v_d[0] - v[0], v_d[1] - v[1], v_d[2] - v[2]]
        if self._rot:
            R_d = ref.R_d if type(ref.R_d) is np.ndarray else np.asarray(ref.R_d, dtype=float)
            e += _quaternion_error_world(fs.R, R_d)  # R_e ε_de in W (eq. 22)
            w_d = _floats(ref.w_d, 3)
            ed += [w_d[0] - v[3], w_d[1] - v[4], w_d[2] - v[5]]
            y = a_d + _floats(ref.wd_d, 3)
        else:
            e += _ZERO3
            ed += _ZERO3
            y = a_d + _ZERO3
        hl = _ZERO6 if h is None else _floats(h, 6)
        rows = self._rows_list
        if rows is None:  # all six rows
            x = ed + e + hl + y
        else:
            x = [ed[r] for r in rows] + [e[r] for r in rows] + [hl[r] for r in rows] + [y[r] for r in rows]
        # y + K_M⁻¹ (K_D ė + K_P e − h) = [K_M⁻¹K_D, K_M⁻¹K_P, −K_M⁻¹, I] [ė; e; h; ẍ_d], one product
        # (ndarray.dot: the BLAS product of @, with less overhead per call)
        return self._gain_block(K_P, K_D, K_M_inv).dot(np.array(x))

    def _gain_block(self, K_P: np.ndarray, K_D: np.ndarray, K_M_inv: np.ndarray | None) -> np.ndarray:
        """The (k, 4k) block ``G = [K_M⁻¹ K_D, K_M⁻¹ K_P, −K_M⁻¹, I]`` of the law
        ``y = ẍ_d + K_M⁻¹ (K_D ė + K_P e − h) = G [ė; e; h; ẍ_d]`` (K_M⁻¹ = I when None).

        Kept for the gains last given (by identity); the gain arrays are made read-only
        when it is built, so that changing one in place raises instead of leaving G stale
        (assign a new gain matrix to change it).
        """
        cache = self._gain_cache
        if cache is not None and cache[0] is K_P and cache[1] is K_D and cache[2] is K_M_inv:
            return cache[3]
        k = len(self.rows)
        A = np.eye(k) if K_M_inv is None else K_M_inv
        G = np.hstack((A @ K_D, A @ K_P, -A, np.eye(k)))
        for K in (K_P, K_D, K_M_inv):
            if isinstance(K, np.ndarray):
                K.setflags(write=False)
        G.setflags(write=False)
        self._gain_cache = (K_P, K_D, K_M_inv, G)
        return G

    def _euler_task_acceleration(self, fs: FrameState, ref: Reference, K_P: np.ndarray, K_D: np.ndarray,
                                 K_M_inv: np.ndarray | None, h: np.ndarray | None) -> np.ndarray:
        """:meth:`task_acceleration` with the Euler-angle error (eqs 18, 43)."""
        e = np.empty(6)
        ed = np.empty(6)
        y = np.empty(6)
        e[:3] = ref.p_d - fs.p
        ed[:3] = ref.v_d - fs.v[:3]
        y[:3] = ref.a_d
        phi_e, phid_e, phi_d, phid_d, phidd_d, T_e, Td_e = self.euler_terms(fs, ref)
        e[3:] = phi_d - phi_e
        ed[3:] = phid_d - phid_e
        y[3:] = phidd_d
        i = self._idx
        # ndarray.dot: the BLAS product (gemv) of @ on these whole arrays, with less overhead per call
        drive = K_D.dot(ed[i]) + K_P.dot(e[i])
        if h is not None:
            h_eq = np.array(h, dtype=float)
            h_eq[3:] = T_e.T.dot(h_eq[3:])
            drive = drive - h_eq[i]
        y[i] = y[i] + (drive if K_M_inv is None else K_M_inv.dot(drive))
        y[3:] = T_e.dot(y[3:]) + Td_e.dot(phid_e)
        return y[i]

    def euler_terms(self, fs: FrameState, ref: Reference):
        """φ_e, φ̇_e = T(φ_e)⁻¹ ω_e, φ_d, φ̇_d = T(φ_d)⁻¹ ω_d, φ̈_d = T(φ_d)⁻¹ (ω̇_d − Ṫ(φ_d) φ̇_d),
        T(φ_e) and Ṫ(φ_e) (Siciliano & Villani 2000, eqs 17–20; ω = T(φ) φ̇)."""
        conv = self.orientation
        phi_e = matrix_to_euler(fs.R, conv)
        T_e = euler_rate_matrix(phi_e, conv)
        phid_e = solve(T_e, fs.v[3:], "T(φ_e) (Euler representation singularity)")
        phi_d = matrix_to_euler(ref.R_d, conv)
        # keep φ_d on the branch nearest φ_e so the error is the short way round
        phi_d = phi_e + wrap_angle(phi_d - phi_e)
        T_d = euler_rate_matrix(phi_d, conv)
        phid_d = solve(T_d, ref.w_d, "T(φ_d) (Euler representation singularity)")
        Td_d = euler_rate_matrix_dot(phi_d, phid_d, conv)
        phidd_d = solve(T_d, ref.wd_d - Td_d.dot(phid_d), "T(φ_d) (Euler representation singularity)")
        Td_e = euler_rate_matrix_dot(phi_e, phid_e, conv)
        return phi_e, phid_e, phi_d, phid_d, phidd_d, T_e, Td_e

    # -- resolved acceleration -----------------------------------------------------------
    @property
    def q_null(self) -> np.ndarray:
        """(n,) the posture of the null-space term [rad (m for a prismatic joint)], checked
        against the model's joints when given (ShapeError naming ``q_null``)."""
        return self._q_null

    @q_null.setter
    def q_null(self, value) -> None:
        self._q_null = as_vector(value, self.model.nq, "q_null")

    def damping_squared(self, JJt: np.ndarray) -> float:
        """λ² for J Jᵀ: constant, or variable inside the singular region (σ_min² is the
        smallest eigenvalue of J Jᵀ)."""
        if not self.damping:
            return 0.0
        lam2 = self.damping * self.damping
        if not self.singular_region:
            return lam2
        sigma2 = float(np.linalg.eigvalsh(JJt)[0])
        eps2 = self.singular_region * self.singular_region
        return lam2 * (1.0 - max(sigma2, 0.0) / eps2) if sigma2 < eps2 else 0.0

    def resolve(self, st: RobotState, fs: FrameState, a_task: np.ndarray) -> np.ndarray:
        """α = J^# (a − J̇q̇) + (I − J^# J) q̈_0 (eq. 10; pseudo-inverse and null-space term
        when redundant; damped least squares ``J^# = Jᵀ (J Jᵀ + λ² I)⁻¹`` with ``damping``
        λ > 0)."""
        if self._rows_list is None:  # all six rows: J and J̇q̇ as they are
            J, r = fs.J, a_task - fs.Jdqd
        else:
            i = self._idx
            J, r = fs.J[i], a_task - fs.Jdqd[i]
        if not self.redundant and self.damping == 0.0:
            return solve(J, r, "task Jacobian")
        # ndarray.dot in this method: the BLAS products of @ (J Jᵀ by syrk), cheaper per call
        JJt = J.dot(J.T)
        if self.damping:
            JJt.flat[::JJt.shape[0] + 1] += self.damping_squared(JJt)  # J Jᵀ + λ² I
        if self.redundant and (self.null_stiffness or self.null_damping):
            # q̈_0 = K_n (q_null − q) − D_n q̇
            q0dd = self.null_stiffness * (self.q_null - st.q) - self.null_damping * st.qd
            # (J Jᵀ + λ² I) [y_1, y_2] = [a − J̇q̇, J q̈_0]: one Cholesky, two right-hand sides
            # (the rows of a (2, k) array are the columns of its Fortran-ordered transpose)
            y = spd_solve(JJt, np.array((r, J.dot(q0dd))).T, "J Jᵀ")
            alpha = J.T.dot(y[:, 0] - y[:, 1])
            alpha += q0dd
            return alpha
        return J.T.dot(spd_solve(JJt, r, "J Jᵀ"))

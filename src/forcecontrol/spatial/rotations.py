"""Rotation matrices: elementary rotations, the SO(3) exponential and logarithm, checks.

A rotation ``R_AB`` is a (3, 3) float array whose columns are the unit vectors of frame
B's axes expressed in frame A; it maps coordinates in B to coordinates in A,
``x_A = R_AB @ x_B``, and composes as ``R_AC = R_AB @ R_BC``.

The exponential map is Rodrigues' formula ``R = exp(S(r)) = I + (sin θ/θ) S(r)
+ ((1 − cos θ)/θ²) S(r)²`` with θ = ‖r‖, the rotation by θ about the unit axis r/θ.
Functions here never use :mod:`scipy.spatial.transform` (they run inside a 1 kHz loop).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ConfigError
from ._checks import mat3, owned, rot, scalar, vec

__all__ = [
    "rot_x",
    "rot_y",
    "rot_z",
    "exp_so3",
    "log_so3",
    "axis_angle_to_matrix",
    "is_rotation",
    "check_rotation",
    "project_to_so3",
]

#: below this angle [rad] exp/log use Taylor series (relative error < 1e-24)
_SMALL_ANGLE = 1e-6


def rot_x(angle: float) -> np.ndarray:
    """Elementary rotation about the x axis.

    ``R_x(a) = [[1, 0, 0], [0, cos a, −sin a], [0, sin a, cos a]]``

    Parameters
    ----------
    angle: rotation angle a [rad], positive counter-clockwise about +x.

    Returns
    -------
    (3, 3) ``R_AB`` with frame B obtained by rotating frame A about its x axis.
    """
    a = scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Elementary rotation about the y axis.

    ``R_y(a) = [[cos a, 0, sin a], [0, 1, 0], [−sin a, 0, cos a]]``

    Parameters
    ----------
    angle: rotation angle a [rad], positive counter-clockwise about +y.

    Returns
    -------
    (3, 3) ``R_AB`` with frame B obtained by rotating frame A about its y axis.
    """
    a = scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Elementary rotation about the z axis.

    ``R_z(a) = [[cos a, −sin a, 0], [sin a, cos a, 0], [0, 0, 1]]``

    Parameters
    ----------
    angle: rotation angle a [rad], positive counter-clockwise about +z.

    Returns
    -------
    (3, 3) ``R_AB`` with frame B obtained by rotating frame A about its z axis.
    """
    a = scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# -- kernels (no validation; used by the other spatial modules) -------------------------
def _exp(x: float, y: float, z: float) -> np.ndarray:
    """Rodrigues' formula for the rotation vector (x, y, z)."""
    t2 = x * x + y * y + z * z
    if t2 < _SMALL_ANGLE * _SMALL_ANGLE:
        a = 1.0 - t2 / 6.0  # sin θ / θ
        b = 0.5 - t2 / 24.0  # (1 − cos θ) / θ²
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        h = math.sin(0.5 * t) / t
        b = 2.0 * h * h  # = (1 − cos θ)/θ², without the cancellation of 1 − cos θ
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    ax, ay, az = a * x, a * y, a * z
    return np.array(
        [
            [1.0 - b * (y * y + z * z), bxy - az, bxz + ay],
            [bxy + az, 1.0 - b * (x * x + z * z), byz - ax],
            [bxz - ay, byz + ax, 1.0 - b * (x * x + y * y)],
        ]
    )


def _log(R: np.ndarray) -> np.ndarray:
    """Rotation vector θ n of R, θ ∈ [0, π]; robust near 0 and near π."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    # sin θ · n from the skew part, cos θ from the trace
    vx, vy, vz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    theta = math.atan2(s, c)
    if theta < _SMALL_ANGLE:
        k = 1.0 + theta * theta / 6.0  # θ / sin θ
        return np.array([k * vx, k * vy, k * vz])
    if c > -0.5:  # θ < 2π/3: the skew part is well conditioned
        k = theta / s
        return np.array([k * vx, k * vy, k * vz])
    # θ ≥ 2π/3: sin θ → 0, take the axis from the symmetric part instead,
    # ½ (R + Rᵀ) − cos θ I = (1 − cos θ) n nᵀ, and its sign from the skew part.
    b00, b11, b22 = r00 - c, r11 - c, r22 - c
    b01, b02, b12 = 0.5 * (r01 + r10), 0.5 * (r02 + r20), 0.5 * (r12 + r21)
    if b00 >= b11 and b00 >= b22:
        nx, ny, nz = b00, b01, b02
    elif b11 >= b22:
        nx, ny, nz = b01, b11, b12
    else:
        nx, ny, nz = b02, b12, b22
    k = theta / math.sqrt(nx * nx + ny * ny + nz * nz)
    if nx * vx + ny * vy + nz * vz < 0.0:
        k = -k
    return np.array([k * nx, k * ny, k * nz])


def _axis_angle(x: float, y: float, z: float, angle: float) -> np.ndarray:
    """``cos a I + sin a S(n) + (1 − cos a) n nᵀ`` for a unit vector n = (x, y, z)."""
    c, s = math.cos(angle), math.sin(angle)
    h = math.sin(0.5 * angle)
    v = 2.0 * h * h  # 1 − cos a
    vxy, vxz, vyz = v * x * y, v * x * z, v * y * z
    return np.array(
        [
            [c + v * x * x, vxy - s * z, vxz + s * y],
            [vxy + s * z, c + v * y * y, vyz - s * x],
            [vxz - s * y, vyz + s * x, c + v * z * z],
        ]
    )


def _orthonormality(R: np.ndarray) -> tuple[float, float]:
    """(max |RᵀR − I|, det R), in plain floats (a few times faster than numpy for 3×3)."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = R.tolist()
    # columns u = (a0, b0, c0), v = (a1, b1, c1), w = (a2, b2, c2)
    uu = a0 * a0 + b0 * b0 + c0 * c0
    vv = a1 * a1 + b1 * b1 + c1 * c1
    ww = a2 * a2 + b2 * b2 + c2 * c2
    uv = a0 * a1 + b0 * b1 + c0 * c1
    uw = a0 * a2 + b0 * b2 + c0 * c2
    vw = a1 * a2 + b1 * b2 + c1 * c2
    err = max(abs(uu - 1.0), abs(vv - 1.0), abs(ww - 1.0), abs(uv), abs(uw), abs(vw))
    det = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return err, det


# -- public API ---------------------------------------------------------------------------
def exp_so3(rotvec: ArrayLike) -> np.ndarray:
    """The rotation matrix of a rotation vector (SO(3) exponential, Rodrigues' formula).

    ``R = I + (sin θ/θ) S(r) + ((1 − cos θ)/θ²) S(r)²``, θ = ‖r‖, with the coefficients
    replaced by their Taylor series ``1 − θ²/6`` and ``½ − θ²/24`` for θ < 1e-6 rad, so
    the result is exact to rounding at and near r = 0.

    Parameters
    ----------
    rotvec: (3,) rotation vector r = θ n [rad]: angle θ about the unit axis n, with n
        expressed in frame A (equivalently in B: R n = n). Any magnitude is allowed.

    Returns
    -------
    (3, 3) ``R_AB``, the rotation of frame B relative to frame A.
    """
    x, y, z = vec(rotvec, 3, "rotvec", "rotation vector").tolist()
    return _exp(x, y, z)


def log_so3(R: ArrayLike) -> np.ndarray:
    """The rotation vector of a rotation matrix (SO(3) logarithm), angle in [0, π].

    θ = atan2(‖w‖, (tr R − 1)/2) with w = vee(R − Rᵀ)/2 = sin θ · n. For θ < 2π/3 the
    axis is ``w / sin θ`` (θ/sin θ by its Taylor series below 1e-6 rad); for θ ≥ 2π/3,
    where sin θ → 0, the axis comes from the symmetric part
    ``(R + Rᵀ)/2 − cos θ I = (1 − cos θ) n nᵀ`` (its largest column) with the sign
    chosen so that n · w ≥ 0. At θ = π exactly both ±π n are valid; one is returned.

    ``exp_so3(log_so3(R)) == R`` to rounding for every rotation. The orthonormality of
    R is not checked (use :func:`check_rotation` on untrusted input).

    Parameters
    ----------
    R: (3, 3) rotation ``R_AB``.

    Returns
    -------
    (3,) rotation vector θ n [rad], θ = ‖θ n‖ ∈ [0, π], the axis n expressed in A
    (equivalently in B).
    """
    return _log(rot(R, "R"))


def axis_angle_to_matrix(axis: ArrayLike, angle: float) -> np.ndarray:
    """The rotation by ``angle`` about ``axis``.

    ``R = cos a I + sin a S(n) + (1 − cos a) n nᵀ``, n = axis/‖axis‖.

    Parameters
    ----------
    axis: (3,) rotation axis (normalised here; must be non-zero), expressed in frame A.
    angle: rotation angle a [rad], right-handed about the axis; any value.

    Returns
    -------
    (3, 3) ``R_AB``.
    """
    v = vec(axis, 3, "axis")
    norm = math.sqrt(float(v.dot(v)))  # np.linalg.norm's √(v·v), without its dispatch
    if norm < 1e-12:
        raise ConfigError(f"axis: expected a non-zero direction, got {v.tolist()}")
    x, y, z = (c / norm for c in v.tolist())  # the elementwise v / ‖v‖ in floats
    return _axis_angle(x, y, z, scalar(angle, "angle"))


def is_rotation(R: ArrayLike, tol: float = 1e-9) -> bool:
    """Whether R is a (3, 3) finite rotation matrix: ``max|RᵀR − I| ≤ tol`` and det R > 0.

    Never raises for a malformed ``R``; returns False instead.

    Parameters
    ----------
    R: candidate (3, 3) matrix.
    tol: tolerance on the entries of RᵀR − I (dimensionless).
    """
    try:
        arr = np.asarray(R, dtype=float)
    except (TypeError, ValueError):
        return False
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        return False
    err, det = _orthonormality(arr)
    return err <= tol and det > 0.0


def check_rotation(R: ArrayLike, name: str = "R", tol: float = 1e-6) -> np.ndarray:
    """``R`` as a float (3, 3) rotation matrix (a copy), or an error naming ``name``.

    Checks the shape, finiteness, orthonormality ``max|RᵀR − I| ≤ tol`` and that det R
    = +1 (not a reflection). The default tolerance is looser than :func:`is_rotation`'s
    so that hand-written rotations with a few decimals pass; use
    :func:`project_to_so3` to clean such a matrix up.

    Parameters
    ----------
    R: (3, 3) candidate rotation ``R_AB``.
    name: the argument's name, used in error messages.
    tol: tolerance on the entries of RᵀR − I.

    Raises
    ------
    ShapeError: R is not (3, 3).
    ConfigError: R is not finite, not orthonormal, or a reflection.
    """
    arr = rot(R, name)
    err, det = _orthonormality(arr)
    if not err <= tol:
        raise ConfigError(
            f"{name}: expected a rotation matrix (max |R^T R - I| <= {tol:g}), "
            f"got max |R^T R - I| = {err:.3g}"
        )
    if det <= 0.0:
        raise ConfigError(
            f"{name}: expected a rotation matrix with det = +1, got det = {det:.6g} "
            "(a reflection)"
        )
    return owned(arr, R)


def project_to_so3(R: ArrayLike) -> np.ndarray:
    """The rotation nearest to ``R`` in the Frobenius norm (orthogonal Procrustes).

    With the SVD ``R = U Σ Vᵀ``: ``R* = U diag(1, 1, det(U Vᵀ)) Vᵀ``. If det R > 0 this is
    the orthogonal factor of the polar decomposition R = R* P, P symmetric positive
    semidefinite; if det R < 0 the correction flips the weakest singular direction.

    Parameters
    ----------
    R: (3, 3) any finite matrix (e.g. a rotation that has drifted through integration,
        or one written with few decimals), mapping coordinates in B to A.

    Returns
    -------
    (3, 3) the rotation ``R*_AB``, det = +1.
    """
    m = mat3(R, "R")
    try:
        U, _, Vt = np.linalg.svd(m)
    except np.linalg.LinAlgError as exc:  # pragma: no cover - finite input converges
        raise ConfigError(f"R: cannot project onto SO(3): {exc}") from None
    d = 1.0 if np.linalg.det(U @ Vt) > 0.0 else -1.0
    U[:, 2] *= d
    return U @ Vt

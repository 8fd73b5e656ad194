"""Unit quaternions Q = (η, ε) = (w, x, y, z), scalar part first.

The quaternion of the rotation by θ about the unit axis n is
``Q = (cos θ/2, sin θ/2 · n)``; Q and −Q give the same rotation (double cover). Where
this package *forms* a quaternion from a matrix (:func:`quat_from_matrix`, the
orientation errors) it returns the representative with w ≥ 0, i.e. θ ∈ [0, π].

Products are Hamilton products, so that ``R(Q₁ ⊗ Q₂) = R(Q₁) R(Q₂)``: with
``Q_AB`` the quaternion of ``R_AB``, ``Q_AC = Q_AB ⊗ Q_BC``.

Note: :mod:`scipy.spatial.transform` orders quaternions scalar *last*; convert with
``Q[[1, 2, 3, 0]]`` (to scipy) and ``q[[3, 0, 1, 2]]`` (from scipy).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .._validation import unit_vector
from ..errors import ConfigError
from ._checks import quat, rot, scalar, unit_quat, vec

__all__ = [
    "quat_from_matrix",
    "matrix_from_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "quat_from_axis_angle",
    "slerp",
    "quat_positive",
]


# -- kernels (no validation; used by the other spatial modules) -------------------------
def _from_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    """Shepperd's method; returns a unit (w, x, y, z) with w ≥ 0."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    return _from_entries(r00, r01, r02, r10, r11, r12, r20, r21, r22)


def _from_entries(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
                  r20: float, r21: float, r22: float) -> tuple[float, float, float, float]:
    """Shepperd's method on the entries r_ij of a rotation matrix (plain floats); returns a
    unit (w, x, y, z) with w ≥ 0."""
    t = r00 + r11 + r22
    # pick the largest of 4w², 4x², 4y², 4z² (each ≥ 1 for the largest) to divide by
    if t >= r00 and t >= r11 and t >= r22:
        w = 0.5 * math.sqrt(max(1.0 + t, 0.0))
        f = 0.25 / w
        x, y, z = (r21 - r12) * f, (r02 - r20) * f, (r10 - r01) * f
    elif r00 >= r11 and r00 >= r22:
        x = 0.5 * math.sqrt(max(1.0 + r00 - r11 - r22, 0.0))
        f = 0.25 / x
        w, y, z = (r21 - r12) * f, (r01 + r10) * f, (r02 + r20) * f
    elif r11 >= r22:
        y = 0.5 * math.sqrt(max(1.0 - r00 + r11 - r22, 0.0))
        f = 0.25 / y
        w, x, z = (r02 - r20) * f, (r01 + r10) * f, (r12 + r21) * f
    else:
        z = 0.5 * math.sqrt(max(1.0 - r00 - r11 + r22, 0.0))
        f = 0.25 / z
        w, x, y = (r10 - r01) * f, (r02 + r20) * f, (r12 + r21) * f
    n = math.sqrt(w * w + x * x + y * y + z * z)  # 1 for an exact rotation
    if w < 0.0:
        n = -n
    return w / n, x / n, y / n, z / n


def _to_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """R(Q) for a non-zero Q; with s = 2/‖Q‖² this is R(Q/‖Q‖)."""
    s = 2.0 / (w * w + x * x + y * y + z * z)
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    return np.array(
        [
            [1.0 - yy - zz, xy - wz, xz + wy],
            [xy + wz, 1.0 - xx - zz, yz - wx],
            [xz - wy, yz + wx, 1.0 - xx - yy],
        ]
    )


def _multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.tolist()
    w2, x2, y2, z2 = b.tolist()
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


# -- public API ---------------------------------------------------------------------------
def quat_from_matrix(R: ArrayLike) -> np.ndarray:
    """The unit quaternion of a rotation matrix, by Shepperd's method, with w ≥ 0.

    Of ``4w² = 1 + tr R``, ``4x² = 1 + 2R₁₁ − tr R``, ``4y² = 1 + 2R₂₂ − tr R``,
    ``4z² = 1 + 2R₃₃ − tr R`` the largest (≥ 1) is square-rooted and the other three
    components follow from the off-diagonal sums and differences, e.g. for w:
    ``x = (R₃₂ − R₂₃)/4w, y = (R₁₃ − R₃₁)/4w, z = (R₂₁ − R₁₂)/4w`` (1-based indices).
    No division by a small number occurs, so the result is accurate for every
    rotation, including θ ≈ π (Shepperd 1978, J. Guidance and Control 1(3):223-224).
    The result is normalised, then its sign is flipped if needed so that w ≥ 0.

    Parameters
    ----------
    R: (3, 3) rotation ``R_AB`` (orthonormality is not checked).

    Returns
    -------
    (4,) unit quaternion ``Q_AB = (w, x, y, z)``, w ≥ 0; the vector part (x, y, z) is
    sin(θ/2) n with the axis n expressed in A (equivalently in B).
    """
    return np.array(_from_matrix(rot(R, "R")))


def matrix_from_quat(Q: ArrayLike) -> np.ndarray:
    """The rotation matrix of a quaternion.

    ``R = I + 2w S(ε) + 2 S(ε)²`` for a unit Q = (w, ε), computed with ``s = 2/‖Q‖²`` in
    place of 2 so that a not-quite-unit Q yields the rotation of Q/‖Q‖ (still exactly
    orthonormal to rounding). Q and −Q give the same matrix.

    Parameters
    ----------
    Q: (4,) quaternion ``Q_AB = (w, x, y, z)``, non-zero.

    Returns
    -------
    (3, 3) ``R_AB``.
    """
    q = quat(Q, "Q")
    w, x, y, z = q.tolist()
    if w * w + x * x + y * y + z * z < 1e-24:
        raise ConfigError(f"Q: expected a non-zero quaternion, got {q.tolist()}")
    return _to_matrix(w, x, y, z)


def quat_multiply(Q1: ArrayLike, Q2: ArrayLike) -> np.ndarray:
    """The Hamilton product Q₁ ⊗ Q₂.

    ``(w₁, ε₁) ⊗ (w₂, ε₂) = (w₁w₂ − ε₁·ε₂,  w₁ε₂ + w₂ε₁ + ε₁ × ε₂)``, so that
    ``matrix_from_quat(Q₁ ⊗ Q₂) == matrix_from_quat(Q₁) @ matrix_from_quat(Q₂)``.
    No normalisation and no sign change are applied.

    Parameters
    ----------
    Q1: (4,) quaternion, e.g. ``Q_AB``.
    Q2: (4,) quaternion, e.g. ``Q_BC``.

    Returns
    -------
    (4,) the product, e.g. ``Q_AC``.
    """
    return _multiply(quat(Q1, "Q1"), quat(Q2, "Q2"))


def quat_conjugate(Q: ArrayLike) -> np.ndarray:
    """The conjugate ``Q* = (w, −ε)``; for a unit Q it is the inverse: R(Q*) = R(Q)ᵀ.

    Parameters
    ----------
    Q: (4,) quaternion ``Q_AB = (w, x, y, z)``.

    Returns
    -------
    (4,) ``Q_BA = (w, −x, −y, −z)``.
    """
    w, x, y, z = quat(Q, "Q").tolist()
    return np.array([w, -x, -y, -z])


def quat_normalize(Q: ArrayLike) -> np.ndarray:
    """``Q / ‖Q‖``; the sign is kept (see :func:`quat_positive`).

    Parameters
    ----------
    Q: (4,) non-zero quaternion (w, x, y, z).

    Returns
    -------
    (4,) unit quaternion.

    Raises
    ------
    ConfigError: ‖Q‖ < 1e-12.
    """
    return unit_quat(Q, "Q")


def quat_from_axis_angle(axis: ArrayLike, angle: float) -> np.ndarray:
    """The quaternion of the rotation by ``angle`` about ``axis``: ``(cos a/2, sin a/2 n)``.

    The sign is not canonicalised: for |a| > π the result has w < 0 (pass it through
    :func:`quat_positive` if needed).

    Parameters
    ----------
    axis: (3,) rotation axis (normalised here; must be non-zero), expressed in frame A.
    angle: rotation angle a [rad], right-handed about the axis.

    Returns
    -------
    (4,) unit quaternion ``Q_AB``.
    """
    n = unit_vector(vec(axis, 3, "axis"), "axis")
    a = 0.5 * scalar(angle, "angle")
    s = math.sin(a)
    return np.array([math.cos(a), s * n[0], s * n[1], s * n[2]])


def slerp(Q0: ArrayLike, Q1: ArrayLike, s: float) -> np.ndarray:
    """Spherical linear interpolation along the shortest path.

    If Q₀ · Q₁ < 0, Q₁ is replaced by −Q₁ (same rotation) so that the interpolation
    turns by the relative angle θ ≤ π. With Ω = θ/2 the angle between the two unit
    4-vectors (computed as ``2 atan2(‖Q₀ − Q₁‖, ‖Q₀ + Q₁‖)``, accurate for all Ω):
    ``Q(s) = (sin((1 − s)Ω) Q₀ + sin(sΩ) Q₁) / sin Ω``, → ``(1 − s) Q₀ + s Q₁`` as Ω → 0,
    then normalised. The rotation R(Q(s)) = R₀ exp(s log(R₀ᵀR₁)) turns at a constant
    rate from R₀ (s = 0) to R₁ (s = 1).

    Parameters
    ----------
    Q0: (4,) start quaternion ``Q_AB₀`` (normalised here).
    Q1: (4,) end quaternion ``Q_AB₁`` (normalised here).
    s: interpolation parameter (dimensionless), 0 → Q0 and 1 → Q1 (or −Q1); values
        outside [0, 1] extrapolate along the same great circle.

    Returns
    -------
    (4,) unit quaternion; its sign follows Q0's hemisphere.
    """
    a0 = unit_quat(Q0, "Q0").tolist()
    a1 = unit_quat(Q1, "Q1").tolist()
    t = scalar(s, "s")
    if a0[0] * a1[0] + a0[1] * a1[1] + a0[2] * a1[2] + a0[3] * a1[3] < 0.0:
        a1 = [-c for c in a1]
    d2 = sum((u - v) * (u - v) for u, v in zip(a0, a1))
    s2 = sum((u + v) * (u + v) for u, v in zip(a0, a1))
    omega = 2.0 * math.atan2(math.sqrt(d2), math.sqrt(s2))
    if omega < 1e-6:
        a, b = 1.0 - t, t  # error O(Ω²) < 1e-12, then normalised
    else:
        so = math.sin(omega)
        a, b = math.sin((1.0 - t) * omega) / so, math.sin(t * omega) / so
    q = [a * u + b * v for u, v in zip(a0, a1)]
    n = math.sqrt(sum(c * c for c in q))
    return np.array([c / n for c in q])


def quat_positive(Q: ArrayLike) -> np.ndarray:
    """The representative of ±Q with a non-negative scalar part (w ≥ 0).

    ``Q`` if w ≥ 0, else ``−Q``; both describe the same rotation. The norm is unchanged.

    Parameters
    ----------
    Q: (4,) quaternion (w, x, y, z).

    Returns
    -------
    (4,) quaternion with w ≥ 0.
    """
    q = quat(Q, "Q")
    return -q if q[0] < 0.0 else q.copy()

"""The skew-symmetric (cross-product) matrix S(v) and its inverse, the "vee" map.

``S(a) b = a × b`` for all a, b ∈ ℝ³ (Siciliano & Villani 2000 write S(·) for this
operator). Both functions work in whatever frame their argument is expressed in.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._checks import mat3, vec

__all__ = ["skew", "unskew", "cross"]


def _skew(x: float, y: float, z: float) -> np.ndarray:
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def skew(v: ArrayLike) -> np.ndarray:
    """The skew-symmetric matrix S(v) with ``S(v) @ b == np.cross(v, b)``.

    ::

        S(v) = [[  0, -v_z,  v_y],
                [ v_z,   0, -v_x],
                [-v_y,  v_x,   0]]

    Parameters
    ----------
    v: (3,) any vector (e.g. an angular velocity [rad/s] or a lever arm [m]) in some
        frame A.

    Returns
    -------
    (3, 3) S(v), an operator on vectors expressed in the same frame A.
    """
    x, y, z = vec(v, 3, "v").tolist()
    return _skew(x, y, z)


def unskew(S: ArrayLike) -> np.ndarray:
    """The "vee" map: the vector s with ``S(s)`` equal to the skew part of ``S``.

    ``s = ½ [S₃₂ − S₂₃, S₁₃ − S₃₁, S₂₁ − S₁₂]`` (1-based indices), so
    ``unskew(skew(v)) == v`` exactly and, for a matrix that is skew-symmetric only up to
    rounding (e.g. ``Ṙ Rᵀ`` computed numerically), the symmetric residue is discarded.

    Parameters
    ----------
    S: (3, 3) a matrix expressed in some frame A, normally skew-symmetric.

    Returns
    -------
    (3,) the vector s, expressed in frame A.
    """
    m = mat3(S, "S")
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


#: (a × b)_i = a_{i+1} b_{i+2} − a_{i+2} b_{i+1}, indices mod 3: the rolled components
_NEXT = np.array([1, 2, 0])
_AFTER_NEXT = np.array([2, 0, 1])


#: up to this many rows, float64 operands are crossed in plain floats
_FLOAT_ROWS = 8
_F64 = np.dtype(np.float64)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis, for (3,) or (k, 3) arrays broadcast against each other (rows
    of vectors in one frame): ``np.cross`` without its axis handling, which dominates its cost
    at these sizes. Unchecked: for hot paths whose inputs are already validated arrays.

    The products and differences are np.cross's, ``[a₁b₂ − a₂b₁, a₂b₀ − a₀b₂, a₀b₁ − a₁b₀]``
    (the same bits): for float64 operands of at most ``_FLOAT_ROWS`` rows in plain floats
    (elementwise IEEE operations either way; numpy's per-call overhead is most of the cost
    of a few vectors), else on the rolled components, four ``take`` and three elementwise
    operations. The result is a new C-ordered float array of the broadcast shape."""
    if (type(a) is np.ndarray and type(b) is np.ndarray and a.dtype == _F64 and b.dtype == _F64
            and a.shape[-1:] == (3,) and b.shape[-1:] == (3,) and a.ndim <= 2 and b.ndim <= 2):
        rows = _float_cross_rows(a.tolist(), b.tolist(), a.ndim, b.ndim)
        if rows is not None:
            return np.array(rows)
    return a.take(_NEXT, -1) * b.take(_AFTER_NEXT, -1) - a.take(_AFTER_NEXT, -1) * b.take(_NEXT, -1)


def _float_cross_rows(a: list, b: list, a_ndim: int, b_ndim: int) -> list | None:
    """:func:`cross` of (3,) or (k, 3) operands given as nested lists: the (3,) result, the
    (k, 3) rows, or None when they do not broadcast or have more than ``_FLOAT_ROWS`` rows."""
    if a_ndim == 1 and b_ndim == 1:
        return _cross3(a, b)
    A = [a] if a_ndim == 1 else a
    B = [b] if b_ndim == 1 else b
    if not A or not B:  # no rows: numpy's (0, 3)
        return None
    if len(A) != len(B):
        if len(A) == 1:
            A = A * len(B)
        elif len(B) == 1:
            B = B * len(A)
        else:
            return None
    if len(A) > _FLOAT_ROWS:
        return None
    return [_cross3(u, v) for u, v in zip(A, B)]


def _cross3(a: list, b: list) -> list:
    a0, a1, a2 = a
    b0, b1, b2 = b
    return [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]

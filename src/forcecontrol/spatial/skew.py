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


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis, for (3,) or (k, 3) arrays broadcast against each other (rows
    of vectors in one frame): ``np.cross`` without its axis handling, which dominates its cost
    at these sizes. Unchecked: for hot paths whose inputs are already validated arrays.

    The products and differences are np.cross's, ``[a₁b₂ − a₂b₁, a₂b₀ − a₀b₂, a₀b₁ − a₁b₀]``
    (the same bits), computed on the rolled components: four ``take`` and three
    elementwise operations in all, about half the time of computing each component apart
    and stacking them."""
    return a.take(_NEXT, -1) * b.take(_AFTER_NEXT, -1) - a.take(_AFTER_NEXT, -1) * b.take(_NEXT, -1)

"""Small dense solves for the control and physics steps, with LAPACK called directly:
numpy.linalg's Python-level checks cost several times the solve itself at these sizes."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from .errors import ForceControlError


class SingularMatrixError(ForceControlError, np.linalg.LinAlgError):
    """A matrix that must be invertible (or positive definite) is not."""


def _not_spd(what: str, info: int) -> SingularMatrixError:
    return SingularMatrixError(f"{what}: expected a symmetric positive definite matrix (Cholesky failed, info = {info})")


def spd_solve(A: np.ndarray, b: np.ndarray, what: str = "matrix") -> np.ndarray:
    """x with A x = b for symmetric positive definite A (Cholesky, LAPACK dposv)."""
    _, x, info = lapack.dposv(A, b)
    if info != 0:
        raise _not_spd(what, info)
    return x


def spd_inverse_root(a: float, what: str = "matrix") -> float:
    """r = 1/√a for the 1×1 symmetric positive definite matrix [a]: :func:`spd_solve` of
    [a] x = b in Python floats is ``x = (b * r) * r``.

    That is dposv's arithmetic in OpenBLAS, the LAPACK numpy and scipy ship with: the
    Cholesky factor is l = √a, and each of its two triangular solves multiplies by 1/l (its
    kernels invert the diagonal once) rather than divide by l; (b / l) / l and b / a can
    differ from it in the last bit. On another LAPACK the last bit may differ (x then equals
    spd_solve's to round-off). As in OpenBLAS's factorisation, a ≤ 0 raises
    :func:`spd_solve`'s SingularMatrixError and a NaN passes (x is NaN)."""
    if a <= 0.0:
        raise _not_spd(what, 1)
    return 1.0 / math.sqrt(a)


def solve(A: np.ndarray, b: np.ndarray, what: str = "matrix") -> np.ndarray:
    """x with A x = b for a square invertible A (LU, LAPACK dgesv)."""
    _, _, x, info = lapack.dgesv(A, b)
    if info != 0:
        raise SingularMatrixError(f"{what}: expected an invertible matrix (LU failed, info = {info})")
    return x

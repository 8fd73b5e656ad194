"""Validation helpers shared by constructors: each raises with the field's name."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import ConfigError, ShapeError


def _float_array(value: Any, field: str, what: str) -> np.ndarray:
    """``value`` as a float array, or a ConfigError naming ``field`` (text, ragged lists)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected {what}, got {value!r}") from None


def as_vector(value: Any, size: int, field: str, *, allow_inf: bool = False) -> np.ndarray:
    """``value`` as a float vector of ``size`` entries; a scalar is broadcast.

    Entries must be finite, or not NaN where ``allow_inf`` (limits).
    """
    arr = _float_array(value, field, f"a vector of {size} numbers")
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise ShapeError(f"{field}: expected a vector of {size} entries, got shape {arr.shape}")
    if np.any(np.isnan(arr)) if allow_inf else not np.all(np.isfinite(arr)):
        raise ConfigError(f"{field}: expected finite values, got {arr.tolist()}")
    return arr.copy()


def as_matrix(value: Any, shape: tuple[int, int], field: str) -> np.ndarray:
    """``value`` as a finite float matrix of ``shape``."""
    arr = _float_array(value, field, f"a {shape} matrix of numbers")
    if arr.shape != shape:
        raise ShapeError(f"{field}: expected a {shape} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{field}: expected finite values, got {arr.tolist()}")
    return arr.copy()


def gain_matrix(value: Any, size: int, field: str, *, allow_zero: bool = False) -> np.ndarray:
    """A symmetric positive definite (or semidefinite, if ``allow_zero``) gain matrix.

    ``value`` may be a scalar (times identity), a vector (the diagonal) or a matrix.
    """
    arr = _float_array(value, field, f"a scalar, a diagonal of {size} numbers or a ({size}, {size}) matrix")
    if arr.ndim == 0:
        arr = float(arr) * np.eye(size)
    elif arr.ndim == 1:
        if arr.shape != (size,):
            raise ShapeError(
                f"{field}: expected a scalar, a diagonal of {size} entries or a "
                f"({size}, {size}) matrix, got shape {arr.shape}"
            )
        arr = np.diag(arr)
    if arr.shape != (size, size):
        raise ShapeError(
            f"{field}: expected a scalar, a diagonal of {size} entries or a "
            f"({size}, {size}) matrix, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        given = float(value) if np.ndim(value) == 0 else np.asarray(value, dtype=float).tolist()
        raise ConfigError(f"{field}: expected finite values, got {given}")
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12):
        raise ConfigError(f"{field}: expected a symmetric matrix, got {arr.tolist()}")
    eig = np.linalg.eigvalsh(arr)
    # a semidefinite matrix computed in floating point (k n nᵀ) may show eigenvalues of
    # −1e-16 · scale: accept those as zero
    tol = 1e-12 * max(1.0, float(np.max(np.abs(eig))))
    ok = np.all(eig >= -tol) if allow_zero else np.all(eig > 0.0)
    if not ok:
        kind = "positive semidefinite" if allow_zero else "positive definite"
        raise ConfigError(
            f"{field}: expected a ({size}, {size}) {kind} matrix, "
            f"got eigenvalues {np.round(eig, 6).tolist()}"
        )
    return arr.copy()


def positive(value: Any, field: str, *, allow_zero: bool = False) -> float:
    """A finite positive (or non-negative) float."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected a number, got {value!r}") from None
    if not np.isfinite(x) or (x < 0.0 if allow_zero else x <= 0.0):
        kind = "non-negative" if allow_zero else "positive"
        raise ConfigError(f"{field}: expected a finite {kind} number, got {value!r}")
    return x


def unit_vector(value: Any, field: str, size: int = 3) -> np.ndarray:
    """A non-zero vector, normalised."""
    v = as_vector(value, size, field)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise ConfigError(f"{field}: expected a non-zero direction, got {v.tolist()}")
    return v / n

"""Rigid, time-varying holonomic constraints solved by the plant with Lagrange multipliers."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector, unit_vector
from ..profiles import Hold, Profile
from .base import RigidConstraint


class PlaneConstraint(RigidConstraint):
    """The frame origin stays on a moving plane: ``Φ(p, t) = nᵀ (p − point) − s(t) = 0``.

    With ``D = nᵀ``, ``∂Φ/∂t = −ṡ`` and ``Φ̈ = nᵀ p̈ − s̈``, so γ = −s̈. The wall of Ohkami et al.
    1996, §6.4, ``Φ = x − 0.05 sin(πt)``, is ``normal = (1, 0, 0)``, ``point = 0`` and
    ``motion = Sine(0.05, 0.5 Hz)``.

    Parameters
    ----------
    name, frame: label and robot frame.
    normal: (3,) plane normal in W (normalised here); λ > 0 pushes the robot along +n.
    point: (3,) a point of the plane at rest [m] in W.
    motion: plane displacement s(t) along the normal [m].
    """

    def __init__(self, name: str, frame: str, normal, point=(0.0, 0.0, 0.0), motion: Profile | None = None) -> None:
        self.name = name
        self.frame = frame
        self.normal = normal  # validated and read-only, its row D made (the property's setter)
        self.point = as_vector(point, 3, f"{name}.point")
        self.motion = motion if motion is not None else Hold()

    @property
    def normal(self) -> np.ndarray:
        """(3,) the unit normal in W, read-only: assign a new one to change it (D follows)."""
        return self._normal

    @normal.setter
    def normal(self, value) -> None:
        n = unit_vector(value, f"{self.name}.normal")
        n.setflags(write=False)
        self._normal, self._D = n, n[None, :].copy()

    @property
    def rows(self) -> int:
        return 1

    def phi(self, p: np.ndarray, t: float) -> np.ndarray:
        # nᵀ (p − point) by ndarray.dot: the same BLAS ddot as ``@`` on two vectors (the same
        # float), at half its overhead
        return np.array((self.normal.dot(p - self.point) - self.motion(t)[0],))

    def D(self, p: np.ndarray, t: float) -> np.ndarray:
        return self._D

    def phi_t(self, p: np.ndarray, t: float) -> np.ndarray:
        return np.array((-self.motion(t)[1],))

    def gamma(self, p: np.ndarray, pd: np.ndarray, t: float) -> np.ndarray:
        return np.array((-self.motion(t)[2],))

    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(D, Φ, ∂Φ/∂t, γ) as the four methods give them, the motion s(t) evaluated once (a
        subclass that redefines any of the four gets them called, as the base class does)."""
        if type(self) is not PlaneConstraint:
            return super().evaluate(p, pd, t)
        s, sd, sdd = self.motion(t)
        return self._D, np.array((self.normal.dot(p - self.point) - s,)), np.array((-sd,)), np.array((-sdd,))

    def row_scalars(self, p: np.ndarray, pd: np.ndarray, t: float) -> tuple[float, float, float]:
        """(Φ [m], ∂Φ/∂t [m/s], γ [m/s²]) of :meth:`evaluate` for the frame origin at p (3,)
        [m] moving at ṗ = pd (3,) [m/s] in W, at time t [s], as Python floats (the plane has
        one row): for a caller that works in floats, without the three one-entry arrays.

        The same operations: Φ's dot product ``nᵀ (p − point)`` is summed
        ``0 + n₀x₀ + n₁x₁ + n₂x₂`` in this order, as ndarray.dot (BLAS ddot, without fused
        multiply-adds) sums three entries here; elsewhere the last bit may differ. A subclass
        gets the entries of its :meth:`evaluate`."""
        if type(self) is not PlaneConstraint:
            _, phi, phi_t, gamma = self.evaluate(p, pd, t)
            return float(phi[0]), float(phi_t[0]), float(gamma[0])
        s, sd, sdd = self.motion(t)
        x0, x1, x2 = p.tolist()
        n0, n1, n2 = self.normal.tolist()
        o0, o1, o2 = self.point.tolist()
        # the leading 0 is ddot's accumulator: a sum of −0 products is +0, as there
        return (0.0 + n0 * (x0 - o0) + n1 * (x1 - o1) + n2 * (x2 - o2)) - s, -sd, -sdd


__all__ = ["PlaneConstraint"]

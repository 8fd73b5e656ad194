"""A bilateral linearly elastic environment with a possibly rank-deficient stiffness."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector, gain_matrix
from ..robots.state import FrameState
from ..spatial import check_rotation, log_so3
from .base import Contact


class LinearElasticContact(Contact):
    """``f = K (p − x_o)``, ``μ = K_o · log(R R_oᵀ)`` at a robot frame (bilateral).

    The environment of Chiaverini & Sciavicco 1988 (eq. 16) and of the compliance analysis of
    Siciliano & Villani 2000 (§3.1): K is symmetric positive semidefinite and may be rank
    deficient (a plane: ``K = k n nᵀ``, rank 1), so the environment pushes back only in R(K).
    The rotational part uses the rotation vector of ``R R_oᵀ`` (in W), the small-angle
    elastic moment; K_o defaults to zero (no moment).

    Parameters
    ----------
    name, frame: label and robot frame.
    K: (3, 3) translational stiffness [N/m] in W, symmetric positive semidefinite.
    x_o: (3,) rest position of the environment [m] in W.
    K_o: (3, 3) rotational stiffness [N m/rad] in W, symmetric positive semidefinite.
    R_o: (3, 3) rest orientation of the environment in W.
    """

    def __init__(self, name: str, frame: str, K, x_o, K_o=None, R_o=None) -> None:
        self.name = name
        self.frame = frame
        self.K = gain_matrix(K, 3, f"{name}.K", allow_zero=True)
        self.x_o = as_vector(x_o, 3, f"{name}.x_o")
        self.K_o = gain_matrix(0.0 if K_o is None else K_o, 3, f"{name}.K_o", allow_zero=True)
        self.R_o = np.eye(3) if R_o is None else check_rotation(R_o, f"{name}.R_o")
        self._has_moment = bool(np.any(self.K_o))

    def wrench(self, fs: FrameState, t: float) -> np.ndarray:
        h = np.zeros(6)
        # ndarray.dot: the BLAS product (gemv) of @ on the whole K, K_o, with less overhead per call
        h[:3] = self.K.dot(fs.p - self.x_o)
        if self._has_moment:
            h[3:] = self.K_o.dot(log_so3(fs.R @ self.R_o.T))
        return h

    def stiffness_bound(self) -> float:
        return float(np.max(np.linalg.eigvalsh(self.K)))

    def rotational_stiffness_bound(self) -> float:
        return float(np.max(np.linalg.eigvalsh(self.K_o)))


__all__ = ["LinearElasticContact"]

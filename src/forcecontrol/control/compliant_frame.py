"""The compliant frame c of impedance control with an inner motion loop (Siciliano &
Villani 2000, §3.2, eqs 48–59), integrated at the control rate from the measured wrench.

Translational impedance between the desired frame d and c (eq. 49), with p_dc = p_d − p_c:

    M_p p̈_dc + D_p ṗ_dc + K_p p_dc = f

Rotational impedance, by unit quaternion (eqs 56–58), all in frame c, with (η_dc, ^cε_dc)
the quaternion of ^cR_d = R_cᵀ R_d and ^cω_dc = R_cᵀ (ω_d − ω_c):

    M_o ^cω̇_dc + D_o ^cω_dc + K'_o ^cε_dc = ^cμ,     K'_o = 2 Eᵀ(η_dc, ^cε_dc) K_o,
    E(η, ε) = η I − S(ε);

here ^cω̇_dc is the time derivative of ^cω_dc, so that, in W,
ω̇_c = ω̇_d − R_c ^cω̇_dc − ω_c × (ω_d − ω_c). Or by Euler angles (eqs 52–53), with
φ_dc = φ_d − φ_c:

    M_o φ̈_dc + D_o φ̇_dc + K_o φ_dc = Tᵀ(φ_c) μ.

Integration: semi-implicit Euler over the control period (velocities first, then the
position, and the rotation by the exponential map), from c = d at rest relative to d.
"""

from __future__ import annotations

import numpy as np

from .._linalg import solve
from .._validation import gain_matrix
from ..spatial import (
    E_matrix,
    euler_rate_matrix,
    euler_rate_matrix_dot,
    euler_to_matrix,
    exp_so3,
    matrix_to_euler,
    quaternion_error_full,
)
from ..spatial.skew import cross
from .signals import Reference


class CompliantFrame:
    """State and integration of the compliant frame.

    Parameters
    ----------
    M_p, D_p, K_p: (3, 3) translational impedance [kg, N s/m, N/m], SPD.
    M_o, D_o, K_o: (3, 3) rotational impedance [kg m², N m s/rad, N m/rad], SPD.
    orientation: "quaternion" (eqs 56–58) or an Euler convention (eq. 52).
    """

    # the state of c: None until reset(), which the first advance() runs (phi, phid: Euler
    # conventions only); typed as the arrays they hold once set
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    w: np.ndarray
    wd: np.ndarray
    phi: np.ndarray
    phid: np.ndarray

    def __init__(self, M_p, D_p, K_p, M_o, D_o, K_o, orientation: str = "quaternion") -> None:
        self.M_p_inv = np.linalg.inv(gain_matrix(M_p, 3, "M_p"))
        self.D_p, self.K_p = gain_matrix(D_p, 3, "D_p"), gain_matrix(K_p, 3, "K_p")
        self.M_o_inv = np.linalg.inv(gain_matrix(M_o, 3, "M_o"))
        self.D_o, self.K_o = gain_matrix(D_o, 3, "D_o"), gain_matrix(K_o, 3, "K_o")
        self.orientation = orientation
        self.t: float | None = None
        # unset until reset() (see the class annotations): None is not an array, hence the ignores
        self.p = self.v = self.a = None  # type: ignore[assignment]
        self.R = self.w = self.wd = None  # type: ignore[assignment]
        self.phi = self.phid = None  # type: ignore[assignment]

    def restart(self) -> None:
        """Forget the state: the next :meth:`advance` starts c at the desired frame."""
        self.t = None

    def advance(self, t: float, ref: Reference, h: np.ndarray, integrate: bool = True) -> float:
        """Bring c to time t [s] (starting it at d on the first call); returns the step.

        With ``integrate`` False (a sample the sensor guard rejected) c does not move: the
        step is taken with dt = 0 (its acceleration is evaluated, its velocity and pose kept).
        """
        if self.t is None:
            self.reset(ref)
            dt = 0.0
        else:
            dt = t - self.t
            self.step(dt if integrate else 0.0, ref, h)
        self.t = t
        return dt

    def reset(self, ref: Reference) -> None:
        """Start at the desired frame, with its velocity."""
        self.p, self.v, self.a = ref.p_d.copy(), ref.v_d.copy(), ref.a_d.copy()
        self.R, self.w, self.wd = ref.R_d.copy(), ref.w_d.copy(), ref.wd_d.copy()
        if self.orientation != "quaternion":
            self.phi = matrix_to_euler(ref.R_d, self.orientation)
            self.phid = solve(euler_rate_matrix(self.phi, self.orientation), ref.w_d, "T(φ_c)")

    def step(self, dt: float, ref: Reference, h: np.ndarray) -> None:
        """Advance c by dt [s] under the measured wrench h = [f; μ] (in W)."""
        # translation, eq. 49: p̈_c = p̈_d − M_p⁻¹ (f − D_p ṗ_dc − K_p p_dc)
        # (ndarray.dot here and below: the BLAS product (gemv) of @ on whole arrays, the gains,
        # R_c and T, with less overhead per call)
        p_dc, v_dc = ref.p_d - self.p, ref.v_d - self.v
        self.a = ref.a_d - self.M_p_inv.dot(h[:3] - self.D_p.dot(v_dc) - self.K_p.dot(p_dc))
        self.v = self.v + dt * self.a
        self.p = self.p + dt * self.v
        if self.orientation == "quaternion":
            self._rotate_quaternion(dt, ref, h[3:])
        else:
            self._rotate_euler(dt, ref, h[3:])

    def _rotate_quaternion(self, dt: float, ref: Reference, mu: np.ndarray) -> None:
        Rc = self.R
        eta, eps = quaternion_error_full(Rc, ref.R_d)
        K_o_prime = 2.0 * E_matrix(eta, eps).T @ self.K_o  # eq. 57
        w_dc = ref.w_d - self.w
        c_w_dc = Rc.T.dot(w_dc)
        c_wd_dc = self.M_o_inv.dot(Rc.T.dot(mu) - self.D_o.dot(c_w_dc) - K_o_prime.dot(eps))  # eq. 56
        self.wd = ref.wd_d - Rc.dot(c_wd_dc) - cross(self.w, w_dc)  # np.cross's products, without its axis handling
        self.w = self.w + dt * self.wd
        self.R = exp_so3(dt * self.w) @ Rc

    def _rotate_euler(self, dt: float, ref: Reference, mu: np.ndarray) -> None:
        conv = self.orientation
        phi_d = matrix_to_euler(ref.R_d, conv)
        phi_d = self.phi + (phi_d - self.phi + np.pi) % (2 * np.pi) - np.pi
        T_d = euler_rate_matrix(phi_d, conv)
        phid_d = solve(T_d, ref.w_d, "T(φ_d)")
        phidd_d = solve(T_d, ref.wd_d - euler_rate_matrix_dot(phi_d, phid_d, conv).dot(phid_d), "T(φ_d)")
        T_c = euler_rate_matrix(self.phi, conv)
        phidd_c = phidd_d - self.M_o_inv.dot(
            T_c.T.dot(mu) - self.D_o.dot(phid_d - self.phid) - self.K_o.dot(phi_d - self.phi)
        )  # eq. 52
        self.wd = T_c.dot(phidd_c) + euler_rate_matrix_dot(self.phi, self.phid, conv).dot(self.phid)
        self.phid = self.phid + dt * phidd_c
        self.phi = self.phi + dt * self.phid
        self.R = euler_to_matrix(self.phi, conv)
        self.w = euler_rate_matrix(self.phi, conv).dot(self.phid)

    def reference(self, ref: Reference) -> Reference:
        """The compliant frame as the motion reference of the inner loop."""
        return Reference(p_d=self.p, v_d=self.v, a_d=self.a, R_d=self.R, w_d=self.w, wd_d=self.wd, h_d=ref.h_d)

    def as_internals(self) -> dict[str, np.ndarray]:
        return {"p_c": self.p.copy(), "v_c": self.v.copy(), "R_c": self.R.ravel().copy(), "w_c": self.w.copy()}

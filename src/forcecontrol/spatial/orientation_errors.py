"""Orientation errors between the end-effector frame e and the desired frame d.

Siciliano & Villani 2000 ("Robot force control"), orientation error section
(eqs. 17-23): the error between ``R_e = R_We`` (current end-effector orientation in the
base frame W) and ``R_d = R_Wd`` (desired orientation in W) can be expressed by

* Euler angles, ``φ_de = φ_d − φ_e`` (:func:`euler_error`);
* the unit quaternion ``Q_de = (η, ε)`` of the mutual rotation
  ``R^e_d = R_eᵀ R_d`` (:func:`quaternion_error`, :func:`quaternion_error_full`);
  its vector part ε is expressed in frame e, ``R_e ε`` in W
  (:func:`quaternion_error_world`);
* the rotation vector (angle/axis) of ``R_d R_eᵀ`` in W (:func:`angle_axis_error`).

All vanish iff R_e = R_d. With θ ∈ [0, π] the angle and n the unit axis of the mutual
rotation, ``ε = sin(θ/2) n``, ``η = cos(θ/2) ≥ 0`` (the double cover is resolved
towards η ≥ 0, so the error always points along the shorter rotation), and the
rotation vector is ``θ n``; hence ``ε ≈ ½ θ n`` for small errors.

The quaternion propagation (S&V 2000, eqs. 57-58) is :func:`quat_propagation` with
:func:`E_matrix`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._checks import rot, scalar, vec
from .euler import _convention, _from_matrix as _euler_from_matrix, _wrap
from .quaternions import _from_entries as _quat_from_entries, _from_matrix as _quat_from_matrix
from .rotations import _log

__all__ = [
    "quaternion_error",
    "quaternion_error_full",
    "quaternion_error_world",
    "euler_error",
    "angle_axis_error",
    "E_matrix",
    "quat_propagation",
]


def quaternion_error_full(R_e: ArrayLike, R_d: ArrayLike) -> tuple[float, np.ndarray]:
    """The unit quaternion (η, ε) of the mutual rotation ``R^e_d = R_eᵀ R_d``, η ≥ 0.

    Equivalently, from the quaternions (η_e, ε_e) of R_e and (η_d, ε_d) of R_d,
    ``Q_de = Q_e* ⊗ Q_d``::

        η   = η_e η_d + ε_eᵀ ε_d
        ε   = η_e ε_d − η_d ε_e − S(ε_e) ε_d

    with the sign of both flipped if needed so that η ≥ 0 (S&V 2000, eqs. 20-23).

    Parameters
    ----------
    R_e: (3, 3) current end-effector orientation ``R_We`` (frame e in base frame W).
    R_d: (3, 3) desired orientation ``R_Wd``.

    Returns
    -------
    eta: scalar part η = cos(θ/2) ∈ [0, 1].
    eps: (3,) vector part ε = sin(θ/2) n, expressed in the end-effector frame e.
    """
    Re = rot(R_e, "R_e")
    Rd = rot(R_d, "R_d")
    w, x, y, z = _quat_from_matrix(Re.T @ Rd)
    return w, np.array([x, y, z])


def quaternion_error(R_e: ArrayLike, R_d: ArrayLike) -> np.ndarray:
    """The quaternion orientation error ε^e_de, expressed in the end-effector frame e.

    The vector part of the unit quaternion of ``R^e_d = R_eᵀ R_d`` with the scalar part
    taken ≥ 0 (see :func:`quaternion_error_full`; S&V 2000, eqs. 20-23):
    ``ε = sin(θ/2) n`` with θ ∈ [0, π] the angle and n the axis (in frame e) of the
    rotation that takes frame e onto frame d. ε = 0 iff R_e = R_d.

    Parameters
    ----------
    R_e: (3, 3) current end-effector orientation ``R_We``.
    R_d: (3, 3) desired orientation ``R_Wd``.

    Returns
    -------
    (3,) ε^e_de (dimensionless), in frame e.
    """
    return quaternion_error_full(R_e, R_d)[1]


def quaternion_error_world(R_e: ArrayLike, R_d: ArrayLike) -> np.ndarray:
    """The quaternion orientation error expressed in the base frame W: ``R_e ε^e_de``.

    Equals the vector part of the quaternion of ``R_d R_eᵀ`` (scalar part ≥ 0), i.e.
    ``η_e ε_d − η_d ε_e − S(ε_d) ε_e`` up to the double-cover sign; this is the form
    used with the geometric Jacobian in base-frame control laws (S&V 2000, eqs. 22
    and 28). Its derivative, with ω_e, ω_d the angular velocities of e and d in W, is
    ``ε̇_W = ½ (η I − S(ε_W)) (ω_d − ω_e) − S(ε_W) ω_e``, not the plain
    :func:`quat_propagation` form.

    Parameters
    ----------
    R_e: (3, 3) current end-effector orientation ``R_We``.
    R_d: (3, 3) desired orientation ``R_Wd``.

    Returns
    -------
    (3,) ε_W = R_e ε^e_de (dimensionless), in frame W.
    """
    return np.array(_quaternion_error_world(rot(R_e, "R_e"), rot(R_d, "R_d")))


def _quaternion_error_world(R_e: np.ndarray, R_d: np.ndarray) -> tuple[float, float, float]:
    """Kernel of :func:`quaternion_error_world` (no checks), in plain floats.

    ε_W is the vector part of the quaternion of ``E = R_d R_eᵀ`` (η ≥ 0), the same
    quaternion as that of ``R_eᵀ R_d`` with its vector part rotated into W (E = R_e (R_eᵀ R_d) R_eᵀ).
    With ``d_i`` the rows of R_d and ``c_j`` those of R_e, ``E_ij = d_i · c_j``: 27
    products in plain floats, a few times cheaper than the two 3×3 numpy products.
    """
    (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = R_e.tolist()
    (d00, d01, d02), (d10, d11, d12), (d20, d21, d22) = R_d.tolist()
    _, x, y, z = _quat_from_entries(
        d00 * c00 + d01 * c01 + d02 * c02, d00 * c10 + d01 * c11 + d02 * c12, d00 * c20 + d01 * c21 + d02 * c22,
        d10 * c00 + d11 * c01 + d12 * c02, d10 * c10 + d11 * c11 + d12 * c12, d10 * c20 + d11 * c21 + d12 * c22,
        d20 * c00 + d21 * c01 + d22 * c02, d20 * c10 + d21 * c11 + d22 * c12, d20 * c20 + d21 * c21 + d22 * c22,
    )
    return x, y, z


def euler_error(R_e: ArrayLike, R_d: ArrayLike, convention: str) -> np.ndarray:
    """The Euler-angle orientation error ``φ_de = φ_d − φ_e``, wrapped to (−π, π].

    φ_e and φ_d are the Euler angles of R_e and R_d from
    :func:`~.euler.matrix_to_euler` (S&V 2000, eq. 17). Each component of the
    difference is wrapped into (−π, π]. This is a difference of coordinates, not a
    geometric error: it relates to angular velocities through
    ``φ̇_de = T(φ_d)⁻¹ ω_d − T(φ_e)⁻¹ ω_e`` (:func:`~.euler.euler_rate_matrix`), and is
    ill-conditioned when either orientation is near a representation singularity.

    Parameters
    ----------
    R_e: (3, 3) current end-effector orientation ``R_We``.
    R_d: (3, 3) desired orientation ``R_Wd``.
    convention: ``"ZYZ"`` or ``"ZYX"``.

    Returns
    -------
    (3,) φ_d − φ_e [rad], componentwise in (−π, π].
    """
    zyz = _convention(convention) == "ZYZ"
    fe = _euler_from_matrix(rot(R_e, "R_e"), zyz)
    fd = _euler_from_matrix(rot(R_d, "R_d"), zyz)
    return np.array([_wrap(fd[0] - fe[0]), _wrap(fd[1] - fe[1]), _wrap(fd[2] - fe[2])])


def angle_axis_error(R_e: ArrayLike, R_d: ArrayLike) -> np.ndarray:
    """The angle/axis orientation error ``θ n = log(R_d R_eᵀ)``, in the base frame W.

    The rotation vector (:func:`~.rotations.log_so3`) of the mutual rotation expressed
    in W, ``R_d R_eᵀ = R_e R^e_d R_eᵀ``; θ ∈ [0, π]. It relates to the quaternion error
    exactly by ``quaternion_error_world = sin(θ/2)/θ · angle_axis_error``. At θ = π
    the sign of n is arbitrary.

    Parameters
    ----------
    R_e: (3, 3) current end-effector orientation ``R_We``.
    R_d: (3, 3) desired orientation ``R_Wd``.

    Returns
    -------
    (3,) θ n [rad], in frame W. (``R_eᵀ`` times it gives the same error in frame e.)
    """
    Re = rot(R_e, "R_e")
    Rd = rot(R_d, "R_d")
    return _log(Rd @ Re.T)


def E_matrix(eta: float, eps: ArrayLike) -> np.ndarray:
    """``E(η, ε) = η I − S(ε)``, the matrix of the quaternion propagation.

    ``ε̇ = ½ E(η, ε) ω`` (S&V 2000, eqs. 57-58); see :func:`quat_propagation` for the
    frame of ω.

    Parameters
    ----------
    eta: scalar part η of a unit quaternion.
    eps: (3,) vector part ε of the same quaternion.

    Returns
    -------
    (3, 3) E(η, ε).
    """
    h = scalar(eta, "eta")
    x, y, z = vec(eps, 3, "eps", "quaternion vector part").tolist()
    return np.array([[h, z, -y], [-z, h, x], [y, -x, h]])


def quat_propagation(eta: float, eps: ArrayLike, omega: ArrayLike) -> tuple[float, np.ndarray]:
    """The time derivative of a unit quaternion for a given angular velocity.

    ::

        η̇ = −½ εᵀ ω
        ε̇ =  ½ E(η, ε) ω = ½ (η ω − ε × ω)        (S&V 2000, eqs. 57-58)

    i.e. ``Q̇ = ½ (0, ω) ⊗ Q``. **Frame of ω**: for Q the quaternion of ``R_AB``, ω is
    the angular velocity of frame B relative to frame A *expressed in A*, the vector
    with ``Ṙ_AB = S(ω) R_AB`` — the frame in which ε = sin(θ/2) n is read as a vector
    of the rotating problem. For the error quaternion of
    :func:`quaternion_error_full` (A = e, B = d) this is
    ``ω = ω^e_de = R_eᵀ (ω_d − ω_e)``, with ω_e, ω_d the angular velocities of e and d
    in the base frame. (With a body-frame velocity ω_B, ``Ṙ_AB = R_AB S(ω_B)``, pass
    ``R_AB @ ω_B``; equivalently ε̇ = ½ (η I + S(ε)) ω_B.) The formulas are linear in
    Q, so they hold for either sign of the double cover.

    Parameters
    ----------
    eta: scalar part η of the unit quaternion ``Q_AB``.
    eps: (3,) vector part ε of ``Q_AB``.
    omega: (3,) angular velocity of B relative to A, expressed in A [rad/s].

    Returns
    -------
    etadot: η̇ [1/s].
    epsdot: (3,) ε̇ [1/s].
    """
    h = scalar(eta, "eta")
    ex, ey, ez = vec(eps, 3, "eps", "quaternion vector part").tolist()
    wx, wy, wz = vec(omega, 3, "omega", "angular velocity").tolist()
    etadot = -0.5 * (ex * wx + ey * wy + ez * wz)
    epsdot = 0.5 * np.array(
        [
            h * wx - (ey * wz - ez * wy),
            h * wy - (ez * wx - ex * wz),
            h * wz - (ex * wy - ey * wx),
        ]
    )
    return etadot, epsdot

"""Contact-point disturbance rejection of explicit force control (Ohkami, Matsunaga &
Lakhani 1996, §3, Table 1), as python-control transfer functions.

Model (Fig. 3): the link's contact point x [m] obeys ``J s² x + b s x = G_a(s) u − F``, the
contact force is ``F = k_e (x − x_e)`` and the surface moves. Sign convention: the robot
pushes along +x, F > 0 compresses the contact, and the disturbance D = −X_e is the surface's
displacement TOWARD the robot, so that a surface coming at the robot raises the force. The
force error is e = F_d − F; with F_d held, for the controllers u = C(s) e

    P:   C = K_f,   PI: C = K_f + K_i / s,   PD: C = K_f + K_d s,

    (J s² + b s) x = −(1 + G_a C) F  and  x = F / k_e − D  give

    F/D = k_e (J s² + b s) / (J s² + b s + k_e (1 + G_a(s) C(s))),

which for G_a = 1 is Table 1: P ``k_e (Js² + bs)/(Js² + bs + k_e(1 + K_f))``, PI
``k_e s (Js² + bs)/(Js³ + bs² + k_e(1 + K_f)s + k_e K_i)``, PD
``k_e (Js² + bs)/(Js² + (b + k_e K_d)s + k_e(1 + K_f))``. With an actuator pole a,
``G_a = a/(s + a)`` (the third-order model of Table 3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import positive
from ..errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct

KGF = 9.80665  # [N] per kilogram-force

KINDS = ("P", "PI", "PD")


@dataclass(frozen=True)
class ContactTestbed:
    """The 1-link testbed identified by Ohkami et al. 1996 (Table 3), read as: natural
    frequency ω_n [rad/s] and damping ratio ζ of the robot–environment poles
    (−54.7 ± 336.4j), contact stiffness k_e = 1818 kgf/m, actuator pole at −1320 rad/s, and
    the effective mass and damping ``J = k_e/ω_n²``, ``b = 2 ζ ω_n J``."""

    omega_n: float = 340.8
    zeta: float = 0.1604
    k_e: float = 1818.0 * KGF
    actuator_pole: float = 1320.0

    @property
    def J(self) -> float:
        """Effective mass at the contact point [kg]."""
        return self.k_e / self.omega_n**2

    @property
    def b(self) -> float:
        """Effective damping at the contact point [N s/m]."""
        return 2.0 * self.zeta * self.omega_n * self.J


OHKAMI_TESTBED = ContactTestbed()


def disturbance_transfer_function(
    kind: str,
    *,
    J: float,
    b: float,
    k_e: float,
    K_f: float,
    K_i: float = 0.0,
    K_d: float = 0.0,
    actuator_pole: float | None = None,
) -> ct.TransferFunction:
    """F/D, surface motion toward the robot [m] to contact force [N] (module docstring).

    kind: "P", "PI" or "PD"; J [kg], b [N s/m], k_e [N/m]; gains K_f [1], K_i [1/s],
    K_d [s]; actuator_pole a [rad/s] for G_a = a/(s + a), None for an ideal actuator.
    """
    import control as ct

    if kind not in KINDS:
        raise ConfigError(f"kind: expected one of {list(KINDS)}, got {kind!r}")
    J, k_e = positive(J, "J"), positive(k_e, "k_e")
    b = positive(b, "b", allow_zero=True)
    K_f = positive(K_f, "K_f", allow_zero=True)
    if kind == "PI":
        C_num, C_den = [K_f, positive(K_i, "K_i")], [1.0, 0.0]
    elif kind == "PD":
        C_num, C_den = [positive(K_d, "K_d", allow_zero=True), K_f], [1.0]
    else:
        C_num, C_den = [K_f], [1.0]
    if actuator_pole is None:
        G_num, G_den = [1.0], [1.0]
    else:
        a = positive(actuator_pole, "actuator_pole")
        G_num, G_den = [a], [1.0, a]
    # F/D = k_e P / (P + k_e (1 + G C)) with P = J s² + b s, G C = Gn Cn / (Gd Cd):
    # = k_e P Gd Cd / (P Gd Cd + k_e (Gd Cd + Gn Cn))
    P = np.array([J, b, 0.0])
    GdCd = np.polymul(G_den, C_den)
    GnCn = np.polymul(G_num, C_num)
    num = k_e * np.polymul(P, GdCd)
    den = np.polyadd(np.polymul(P, GdCd), k_e * np.polyadd(GdCd, GnCn))
    return ct.tf(num, den)


def sampled_disturbance_response(
    kind: str,
    omegas_rad_per_s,
    *,
    J: float,
    b: float,
    k_e: float,
    K_f: float,
    K_i: float = 0.0,
    K_d: float = 0.0,
    sample_time: float,
) -> np.ndarray:
    """F/D [N/m, complex] at each ω [rad/s] of Table 1's loop with the controller sampled
    every T = ``sample_time`` [s] and its command held (an ideal actuator): the response's
    fundamental at ω, the continuous loop of the module docstring with C(s) replaced by

        C_T(ω) = C_d(e^{jωT}) · H_0(jω),   H_0(jω) = (1 − e^{−jωT}) / (jωT),

    where C_d is the controller as :class:`~forcecontrol.control.ExplicitForceControl`
    computes it, the integral by the rectangle that includes the new sample and the
    derivative by the backward difference,

        C_d(z) = K_f + K_i T z/(z − 1) + K_d (z − 1)/(T z),

    and H_0 is the sampler (1/T) with the zero-order hold: a sinusoid e at ω sampled and held
    has, at ω, the component C_d(e^{jωT}) H_0(jω) e. The hold's e^{−jωT/2} is the loop's
    half-sample lag (sinc(ωT/2) its magnitude); the rectangle's T z/(z − 1) =
    (1/jω) e^{jωT/2} (ωT/2)/sin(ωT/2) leads 1/s by half a sample, and the difference lags
    s by half a sample.

    Derivation: F = k_e (x + D) and (J s² + b s) x = u − F with u = C_T e, e = F_d − F (F_d
    held): (J s² + b s)(F/k_e − D) = −(1 + C_T) F, so

        F/D = k_e (J s² + b s) / (J s² + b s + k_e (1 + C_T)),   s = jω,

    the physical reaction (the 1) acting continuously and the controller's part sampled.
    Left out are the other components of the held command, at ω + 2πm/T (m ≠ 0): the plant
    passes them as k_e/(J ω²) at those frequencies (about 3e-5 for the testbed at 10 kHz)
    and the sampler folds them back to ω; at T → 0 the response is Table 1's
    (:func:`disturbance_transfer_function`, to first order in T).

    kind: "P", "PI" or "PD" (the gains of the others are ignored as in
    :func:`disturbance_transfer_function`); J [kg], b [N s/m], k_e [N/m]; K_f [1],
    K_i [1/s], K_d [s]; sample_time T [s] > 0."""
    if kind not in KINDS:
        raise ConfigError(f"kind: expected one of {list(KINDS)}, got {kind!r}")
    J, k_e = positive(J, "J"), positive(k_e, "k_e")
    b = positive(b, "b", allow_zero=True)
    K_f = positive(K_f, "K_f", allow_zero=True)
    T = positive(sample_time, "sample_time")
    w = np.asarray(omegas_rad_per_s, dtype=float)
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise ConfigError(f"omegas_rad_per_s: expected positive finite frequencies [rad/s], got {np.ravel(w).tolist()}")
    s = 1j * w
    z = np.exp(s * T)
    C = np.full(w.shape, K_f, dtype=complex)
    if kind == "PI":
        C += positive(K_i, "K_i") * T * z / (z - 1.0)
    elif kind == "PD":
        C += positive(K_d, "K_d", allow_zero=True) * (z - 1.0) / (T * z)
    hold = (1.0 - 1.0 / z) / (s * T)
    P = J * s**2 + b * s
    return k_e * P / (P + k_e * (1.0 + C * hold))


def sampled_loop_poles(
    kind: str,
    *,
    J: float,
    b: float,
    k_e: float,
    K_f: float,
    K_i: float = 0.0,
    K_d: float = 0.0,
    sample_time: float,
) -> np.ndarray:
    """The closed-loop poles [rad/s, complex] of :func:`sampled_disturbance_response`'s loop,
    as continuous-time rates ``s = ln(z)/T`` of its discrete poles z (the modes ``e^{s t}`` of
    its transients, seen at the samples).

    The loop at the samples: the plant from the held command u to the force, the physical
    reaction included, ``G(s) = k_e / (J s² + b s + k_e)`` (from F = k_e (x + D) and
    (J s² + b s) x = u − F, with D = 0), discretised with the zero-order hold (python-control's
    ``c2d``), in feedback with the controller C_d(z) of :func:`sampled_disturbance_response`:
    the roots of ``1 + C_d(z) G_d(z) = 0``. At T → 0 they tend to the roots of Table 1's
    denominator. Arguments as there."""
    import control as ct

    if kind not in KINDS:
        raise ConfigError(f"kind: expected one of {list(KINDS)}, got {kind!r}")
    J, k_e = positive(J, "J"), positive(k_e, "k_e")
    b = positive(b, "b", allow_zero=True)
    K_f = positive(K_f, "K_f", allow_zero=True)
    T = positive(sample_time, "sample_time")
    G_d = ct.c2d(ct.tf([k_e], [J, b, k_e]), T, "zoh")
    z = ct.tf([1.0, 0.0], [1.0], T)
    C_d = K_f + 0.0 * z
    if kind == "PI":
        C_d = C_d + positive(K_i, "K_i") * T * z / (z - 1.0)
    elif kind == "PD":
        C_d = C_d + positive(K_d, "K_d", allow_zero=True) * (z - 1.0) / (T * z)
    poles = np.asarray(ct.feedback(C_d * G_d, 1).poles(), dtype=complex)
    poles = poles[np.abs(poles) > 1e-12]  # a pole at z = 0 (PD's 1/z, cancelled or not) is no mode
    return np.log(poles) / T


def low_frequency_slope_db_per_decade(tf: ct.TransferFunction, omega: float = 1e-2) -> float:
    """The magnitude's slope [dB/decade] at a low frequency, from one decade below it."""
    m1, m2 = (20 * np.log10(abs(complex(tf(1j * w)))) for w in (omega / 10.0, omega))
    return float(m2 - m1)


def ramp_steady_state_force_error(tf: ct.TransferFunction, rate: float = 1.0) -> float:
    """The steady force deviation [N] under a surface ramp of ``rate`` [m/s] toward the
    robot: by the final value theorem, ``lim_{s→0} s · F/D(s) · rate/s² = rate · lim F/D(s)/s``
    (0 for a type-II response, finite for type I)."""
    import control as ct

    num, den = (np.asarray(c, dtype=float) for c in ct.tfdata(tf)[0:2])
    num, den = num.ravel(), den.ravel()
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    # F/D(s)/s as s → 0: the lowest-order terms decide
    n0 = _lowest_order(num)
    d0 = _lowest_order(den)
    order = n0[0] - d0[0] - 1  # the power of s of F/D(s)/s near 0
    if order > 0:
        return 0.0
    if order < 0:
        return float("inf")
    return rate * n0[1] / d0[1]


def _lowest_order(poly: np.ndarray) -> tuple[int, float]:
    """(power, coefficient) of the lowest non-zero term of a polynomial (highest first)."""
    coeffs = poly[::-1]
    for k, c in enumerate(coeffs):
        if abs(c) > 0.0:
            return k, float(c)
    return 0, 0.0

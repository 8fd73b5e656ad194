"""Open force loops of the scenarios' linear models, and their stability margins.

Margins need the open loop L(s) (or L(z)), broken where the force error enters the
controller (or, for state feedback, at the plant input); the closed loops the papers give
are ``L / (1 + L)``. Each function below derives its L from the closed loop already in
:mod:`forcecontrol.analysis` (or from the discrete design model) and says so: the closed
loop formed from L by unity negative feedback has the same characteristic polynomial.

:func:`loop_margins` finds the gains at which a closed-loop pole meets the stability boundary
from the polynomials of L, and the closed loop's poles with ``control.feedback``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import positive
from ..errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct


def parallel_force_open_loop(*, M_d: float, K_p: float, K_v: float, K_f: float, K_i: float, k: float) -> ct.TransferFunction:
    """L(s) of parallel force/position control along the normal of an elastic plane
    (Chiaverini & Sciavicco 1988, eq. 15), broken at the force error e_f = f_d − f.

    M_d [kg], K_p [N/m], K_v [N s/m], K_f [1], K_i [1/s], plane stiffness k [N/m].

    Derivation. Eq. 15 along the normal with y_d held, in deviations:
    ``M_d ÿ + K_v ẏ + K_p y = K_f e_f + K_i ∫e_f``, and f = k y, so

        L(s) = F / E_f = k (K_f s + K_i) / (s (M_d s² + K_v s + K_p)).

    Unity feedback gives L/(1 + L) = k (K_f s + K_i) / (M_d s³ + K_v s² + (K_p + K_f k) s
    + K_i k), which is :func:`~forcecontrol.analysis.parallel.parallel_force_transfer_function`.
    Continuous time: the sampling of the controller is not in this model.
    """
    import control as ct

    M_d, K_p, K_v, K_i, k = (positive(v, n) for v, n in ((M_d, "M_d"), (K_p, "K_p"), (K_v, "K_v"), (K_i, "K_i"), (k, "k")))
    K_f = positive(K_f, "K_f", allow_zero=True)
    return ct.tf([k * K_f, k * K_i], [M_d, K_v, K_p, 0.0])


def hybrid_force_open_loop(*, M_d: float, K_fh: float, K_ih: float, K_vh: float, k: float) -> ct.TransferFunction:
    """L(s) of the hybrid scheme's force-controlled axis after the switch, on an elastic
    plane of stiffness k [N/m], broken at the force error.

    M_d [kg], K_fh [1], K_ih [1/s], K_vh [N s/m].

    Derivation. With the contact force compensated, ``M_d ẍ = K_fh e_f + K_ih ∫e_f − K_vh ẋ``
    and f = k x, so

        L(s) = k (K_fh s + K_ih) / (s² (M_d s + K_vh)),

    whose unity-feedback closed loop is
    :func:`~forcecontrol.analysis.parallel.hybrid_force_transfer_function`.
    """
    import control as ct

    M_d, K_ih, K_vh, k = (positive(v, n) for v, n in ((M_d, "M_d"), (K_ih, "K_ih"), (K_vh, "K_vh"), (k, "k")))
    K_fh = positive(K_fh, "K_fh", allow_zero=True)
    return ct.tf([k * K_fh, k * K_ih], [M_d, K_vh, 0.0, 0.0])


def explicit_force_open_loop(
    kind: str,
    *,
    J: float,
    b: float,
    k_e: float,
    K_f: float,
    K_i: float = 0.0,
    K_d: float = 0.0,
    actuator_pole: float | None = None,
    contact_damping: float = 0.0,
) -> ct.TransferFunction:
    """L(s) of explicit force control of a link on a compliant contact (Ohkami, Matsunaga &
    Lakhani 1996, §3, Table 1), broken at the force error e = F_d − F.

    kind: "P", "PI" or "PD"; J [kg], b [N s/m] the link's effective mass and damping at the
    contact; k_e [N/m] the contact stiffness; K_f [1], K_i [1/s], K_d [s]; actuator_pole a
    [rad/s] for G_a = a/(s + a), None for an ideal actuator; contact_damping c [N s/m] of a
    contact F = k_e X + c s X (0: Ohkami's elastic contact).

    Derivation. With the surface held, ``(J s² + b s) X = G_a C E − F`` and F = (k_e + c s) X
    give F = (k_e + c s) G_a C E / (J s² + (b + c) s + k_e), so

        L(s) = (k_e + c s) G_a(s) C(s) / (J s² + (b + c) s + k_e),   C = K_f, K_f + K_i/s, K_f + K_d s.

    1 + L = 0 is the characteristic equation of Table 1's F/D
    (:func:`~forcecontrol.analysis.disturbance.disturbance_transfer_function`): the same poles.
    """
    import control as ct

    if kind not in ("P", "PI", "PD"):
        raise ConfigError(f"kind: expected one of ['P', 'PI', 'PD'], got {kind!r}")
    J, k_e = positive(J, "J"), positive(k_e, "k_e")
    b = positive(b, "b", allow_zero=True)
    K_f = positive(K_f, "K_f", allow_zero=True)
    s = ct.tf("s")
    if kind == "PI":
        C = K_f + positive(K_i, "K_i") / s
    elif kind == "PD":
        C = K_f + positive(K_d, "K_d", allow_zero=True) * s
    else:
        C = ct.tf([K_f], [1.0])
    G_a = 1.0 if actuator_pole is None else positive(actuator_pole, "actuator_pole") / (s + actuator_pole)
    c = positive(contact_damping, "contact_damping", allow_zero=True)
    if c == 0.0:
        return ct.minreal(k_e * G_a * C / (J * s * s + b * s + k_e), verbose=False)
    return ct.minreal((k_e + c * s) * G_a * C / (J * s * s + (b + c) * s + k_e), verbose=False)


def testbed_force_open_loop(
    *,
    J: float,
    b: float,
    k_e: float | None,
    actuator_pole: float,
    K_f: float,
    K_i: float = 0.0,
    force_cutoff_hz: float | None = None,
    model_mass: float = 0.0,
    model_damping: float = 0.0,
    accelerometer_cutoff_hz: float | None = None,
) -> ct.TransferFunction:
    """L(s) of the force loop of Ohkami et al.'s testbed (1996, §§3–5) under
    ``τ = F_d + K_f e + K_i ∫e − ξ̂``, broken at the force error e = F_d − F_m.

    J [kg], b [N s/m]: the link at the contact; k_e [N/m] the contact stiffness, or None for
    the kinematic contact (the tip held on the plate); actuator_pole a [rad/s],
    G_a = a/(s + a); K_f [1], K_i [1/s]; force_cutoff_hz [Hz] of the force filter
    L_f = 1/(1 + s/2πf_c) (None: none); model_mass Ĵ [kg], model_damping b̂ [N s/m] and
    accelerometer_cutoff_hz [Hz] of eq. 9's ξ̂ = −(b̂ ẋ + Ĵ a_m) from the tip's own sensors
    (zeros: no feedback).

    Derivation. Compliant contact, with the plate held: ``P X = G_a (C E + N X) − F``,
    F = k_e X, ``N = b̂ s + Ĵ L_a s²``, P = J s² + b s, so

        L(s) = k_e G_a C L_f / (P − G_a N + k_e),

    and 1 + L = 0 is the denominator of ``scenarios.ohkami.compliant_disturbance_loop``
    (F/X_e). Kinematic contact: the tip moves with the plate, so with the plate held
    F = G_a τ and ``L(s) = G_a C L_f``, the limit of the compliant L as k_e → ∞ (ξ̂ then
    acts on the plate's motion only, outside the loop).
    """
    import control as ct

    J = positive(J, "J")
    b = positive(b, "b", allow_zero=True)
    a = positive(actuator_pole, "actuator_pole")
    K_f = positive(K_f, "K_f", allow_zero=True)
    K_i = positive(K_i, "K_i", allow_zero=True)
    s = ct.tf("s")
    G_a = a / (s + a)
    C = K_f + K_i / s if K_i > 0.0 else ct.tf([K_f], [1.0])

    def low_pass(fc):
        return 1.0 if fc is None else 1.0 / (1.0 + s / (2.0 * np.pi * positive(fc, "cutoff_hz")))

    if k_e is None:
        return ct.minreal(G_a * C * low_pass(force_cutoff_hz), verbose=False)
    k_e = positive(k_e, "k_e")
    N = positive(model_damping, "model_damping", allow_zero=True) * s + positive(
        model_mass, "model_mass", allow_zero=True) * low_pass(accelerometer_cutoff_hz) * s * s
    return ct.minreal(k_e * G_a * C * low_pass(force_cutoff_hz) / (J * s * s + b * s - G_a * N + k_e), verbose=False)


def state_feedback_open_loop(Phi: np.ndarray, Gamma: np.ndarray, L: np.ndarray, dt: float) -> ct.StateSpace:
    """L(z) of discrete full-state feedback ``u_k = r_k − L x_k`` on ``x_{k+1} = Φ x_k + Γ u_k``,
    broken at the plant input u [unit of u]: ``L(z) = L (zI − Φ)⁻¹ Γ``, period dt [s].

    1 + L(z) = det(zI − Φ + Γ L) / det(zI − Φ) (the matrix determinant lemma), so the unity
    feedback closed loop has the poles placed for Φ − Γ L. For the active observer
    (Park & Khatib 2005, eqs 19–24) Φ, Γ are the contact's model with the delay states
    ([f, ḟ, u_{k−1}, …, u_{k−d}], :func:`~forcecontrol.control.observers.contact_force_model`)
    and L = L_r; the input-error state p is not driven by u, so ``L_a (zI − Φ_a)⁻¹ Γ_a`` is
    the same loop.
    """
    import control as ct

    Phi = np.asarray(Phi, dtype=float)
    n = Phi.shape[0]
    if Phi.shape != (n, n):
        raise ConfigError(f"Phi: expected a square matrix, got shape {Phi.shape}")
    Gamma = np.asarray(Gamma, dtype=float).reshape(n, 1)
    K = np.asarray(L, dtype=float).reshape(1, n)
    return ct.ss(Phi, Gamma, K, np.zeros((1, 1)), positive(dt, "dt"))


def force_loop_open_loop(loop, k_true: float, R: float, acceleration_gain: float = 1.0) -> ct.StateSpace:
    """L(z) of a Kalman force loop as it runs (Park & Khatib 2005, eqs 19–31): an
    :class:`~forcecontrol.control.observers.ActiveObserver` or a
    :class:`~forcecontrol.control.observers.StateFeedbackLoop`, on a contact of stiffness
    ``k_true`` [N/m], with its Kalman gain at the limit for a constant noise variance R [N²],
    broken at the plant input f* [m/s²] (negative feedback: the closed loop is
    ``control.feedback(L, 1)``).

    The plant is the contact coordinate as the robot realises it, ϑ̈ = f* delayed by d
    periods and f = k_true ϑ: :func:`~forcecontrol.control.observers.contact_force_model` with
    k_true and no damping (the damping K_2 of eq. 18 is the controller's). The controller is
    ``loop.limit_compensator(R)``, y → f*. L(z) = −C(z) P(z). Unlike full-state feedback
    (:func:`state_feedback_open_loop`) it contains the estimator, whose dynamics take margin
    away. R is constant here; where R_k is estimated on-line these margins hold while R_k
    stays near R (they shrink as R grows).

    acceleration_gain a [1]: the contact acceleration the robot realises per unit of
    commanded f*, ϑ̈ = a f* (delayed): 1 with an exact model; with a model inertia Λ̂_c
    against the robot's Λ_c, eq. 13's ``F_c = Λ̂_c f* + …`` gives ϑ̈ = Λ_c⁻¹ Λ̂_c f*, and a is
    that matrix's diagonal entry for the contact. It multiplies the loop: L = −a C(z) P(z)
    (the same loop as on a contact a times stiffer).
    """
    import control as ct
    from ..control.observers import _KalmanForceLoop, contact_force_model

    if not isinstance(loop, _KalmanForceLoop):
        raise ConfigError(f"loop: expected an ActiveObserver or a StateFeedbackLoop, got {type(loop).__name__}")
    k_true = positive(k_true, "k_true")
    d = loop.design
    controller = ct.ss(*loop.limit_compensator(R), d.dt)
    Phi_p, Gamma_p, C_p = contact_force_model(k_true, 0.0, d.dt, d.delay_steps)
    plant = ct.ss(Phi_p, Gamma_p.reshape(-1, 1), C_p.reshape(1, -1), np.zeros((1, 1)), d.dt)
    return ct.series(plant, -positive(acceleration_gain, "acceleration_gain") * controller)


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of an open loop L and the poles of its unity-feedback closed loop.

    stable: every closed-loop pole in the open left half plane, or inside the unit circle;
    the margins below are defined only when it is (nan otherwise).
    gain_margin: the factor [1] by which |L| may grow before the closed loop is marginal
    (inf: it stays stable at any larger gain); gain_margin_db [dB];
    gain_reduction_margin: the factor [1] below which a smaller |L| makes the closed loop
    unstable (0: stable down to zero gain; > 0: conditionally stable, or an open-loop unstable L
    that needs at least this gain);
    phase_margin_deg [deg] (inf: no gain crossover); phase_crossover_rad_per_s (of
    gain_margin; inf where a root leaves through s = ∞, a biproper loop) and
    gain_crossover_rad_per_s [rad/s] (nan: none);
    open_loop_unstable_poles: poles of L itself outside the stability region (Bode's reading
    of the margins assumes none; these margins are read from where the closed-loop poles
    cross instead); closed_loop_poles (s plane [1/s], or z plane); dt: the period [s], None
    in continuous time.
    """

    gain_margin: float
    gain_margin_db: float
    gain_reduction_margin: float
    phase_margin_deg: float
    phase_crossover_rad_per_s: float
    gain_crossover_rad_per_s: float
    open_loop_unstable_poles: int
    closed_loop_poles: np.ndarray
    stable: bool
    dt: float | None

    def as_dict(self) -> dict:
        return {
            "stable": self.stable,
            "gain_margin": self.gain_margin,
            "gain_margin_db": self.gain_margin_db,
            "gain_reduction_margin": self.gain_reduction_margin,
            "phase_margin_deg": self.phase_margin_deg,
            "phase_crossover_rad_per_s": self.phase_crossover_rad_per_s,
            "gain_crossover_rad_per_s": self.gain_crossover_rad_per_s,
            "open_loop_unstable_poles": self.open_loop_unstable_poles,
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.closed_loop_poles],
            "discrete_period_s": self.dt,
        }


def _is_stable(poles: np.ndarray, dt: float | None) -> bool:
    return bool(np.all(np.abs(poles) < 1.0)) if dt is not None else bool(np.all(poles.real < 0.0))


def loop_margins(L: ct.LTI) -> LoopMargins:
    """Gain and phase margins of the SISO open loop L and the stability of its unity
    negative feedback closed loop ``control.feedback(L, 1)``, from the polynomials of
    L = N/D (no frequency grid).

    Method. The closed loop of g L (g > 0 a gain) has the characteristic polynomial
    ``p_g = D + g N``. Its roots move continuously with g, so its stability can change only
    at a gain where a root meets the stability boundary:

    - continuous time, a root s = jω (ω ≥ 0): ``g = −D(jω)/N(jω)`` real and positive, where
      ω is a real root of ``Im(D(jω) N(−jω)) = 0`` (the phase crossovers, ω = 0 among them);
      and a root through s = ∞, at ``g = −d_n/n_n`` when N and D have the same degree (the
      leading coefficient of p_g vanishes: a biproper loop such as (1 − s)/(1 + s));
    - discrete time, a root z = e^{jθ} (θ ∈ [0, π]): θ a root on the unit circle of
      ``zⁿ (D(z) N(1/z) − D(1/z) N(z))`` (n = max degree, so the product is a polynomial;
      z = ±1 among them), ``g = −D(z)/N(z)``.

    Between consecutive candidate gains the number of unstable closed-loop poles is
    constant; it is read from the poles of ``control.feedback(g L, 1)`` at the interval's
    geometric midpoint (or at twice the largest candidate, half the smallest). From g = 1
    the stable gains are followed outwards across every candidate until an interval is
    unstable: the gain margin is the first candidate above 1 beyond which the closed loop is
    unstable (inf: none), the gain reduction margin the last one below 1 (0: stable down to
    zero gain; for an open-loop unstable L the gain that feedback needs to stabilise it). A
    spurious candidate (rounding) only splits an interval. Loops with a delay go the same
    way once rational (a Padé approximant, or the delay line z^−d).

    Phase margin: at every gain crossover, the real roots ω of ``N(s)N(−s) − D(s)D(−s)`` on
    s = jω (or the unit-circle roots of ``zⁿ (N(z)N(1/z) − D(z)D(1/z))``), ω = 0 among them,
    the phase of L + 180° wrapped into (−180°, 180°] (+180° where L = +1, as at a crossing
    at 0 rad/s with L(0) = 1); the one smallest in magnitude is reported, with its crossover
    (inf: |L| never 1). A negative margin of a stable loop is genuine: L passes |L| = 1
    beyond −180°, and a phase lead of |PM| there (or a lag of 360° − |PM|) would put it on
    −1. It is what a loop broken at a measured force that the law also compensates shows:
    the compensation is positive feedback, L(0) < 0 (a phase crossover at 0 rad/s, the gain
    margin 1/|L(0)|), and L leaves the negative real axis inside the unit circle.

    Open-loop unstable poles are counted on clusters of poles (a multiple pole at the
    boundary, such as the triple integrator z = 1 of a discretised 1/s³, comes out of double
    precision spread over a ring of radius ~ε^{1/3}; its centroid is exact to rounding).
    """
    import control as ct

    if not isinstance(L, ct.LTI) or L.ninputs != 1 or L.noutputs != 1:
        raise ConfigError(f"L: expected a SISO python-control system, got {L!r}")
    coefficients = _coefficients(L)
    if not np.all(np.isfinite(coefficients)):
        raise NotAnalysable("L: expected finite coefficients, got a non-finite one (the model's parameters overflow)")
    nonzero = np.abs(coefficients[coefficients != 0.0])
    span = (f"its nonzero coefficients span {nonzero.min():.1e} to {nonzero.max():.1e}" if nonzero.size
            else "its coefficients are all zero")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with np.errstate(over="warn", invalid="ignore", divide="ignore"):
                margins = _loop_margins(L)
    except (np.linalg.LinAlgError, ValueError, OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        raise NotAnalysable(f"L: cannot be analysed in double precision ({span}): {type(exc).__name__}: "
                            f"{str(exc).splitlines()[0] if str(exc) else ''}".rstrip(": ")) from None
    overflow, shown = False, set()
    for w in caught:
        if issubclass(w.category, RuntimeWarning) and "overflow" in str(w.message):
            overflow = True
        elif (w.category, str(w.message)) not in shown:  # not ours to judge: shown, once per loop
            shown.add((w.category, str(w.message)))
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if overflow or not (np.all(np.isfinite(margins.closed_loop_poles))):
        raise NotAnalysable(f"L: cannot be analysed in double precision ({span}): the polynomials overflow")
    return margins


class NotAnalysable(ConfigError):
    """A loop whose margins double precision cannot resolve: coefficients that overflow, or
    a computation that overflows on the way (a gain near 1e150, say). The caller names the
    field that made it so."""


def _coefficients(L: ct.LTI) -> np.ndarray:
    """Every coefficient of L (numerator and denominator, or A, B, C, D) as one flat array."""
    import control as ct

    if isinstance(L, ct.TransferFunction):
        parts = [np.ravel(np.asarray(c, dtype=float)) for c in (L.num[0][0], L.den[0][0])]
    else:
        parts = [np.ravel(np.asarray(getattr(L, m), dtype=float)) for m in ("A", "B", "C", "D")]
    return np.concatenate(parts) if parts else np.zeros(0)


def _polynomials(L: ct.LTI, dt: float | None) -> tuple[np.ndarray, np.ndarray]:
    """(N, D), coefficients highest power first, in the variable x of the analysis: x = s in
    continuous time; in discrete time x = w of the bilinear map z = (1 + w)/(1 − w), which
    takes the unit circle onto the imaginary axis (z = e^{jθ} ↔ w = j tan(θ/2)) and the
    unit disc onto the left half plane, so both cases meet the boundary on x = jν.

    A continuous transfer function gives its own coefficients. Otherwise L = k Π(z − z_i) /
    Π(z − p_j) from its poles and zeros (``control.poles``, ``control.zeros``: eigenvalue
    problems) with k from L at one point away from them, and each factor maps as
    ``z − a → ((1 + a) w + (1 − a)) / (1 − w)``: the poles near z = 1 of a short period stay
    resolved, where the coefficients of a polynomial in z hold them only to rounding."""
    import control as ct

    if dt is None and isinstance(L, ct.TransferFunction):
        num = np.trim_zeros(np.atleast_1d(np.asarray(L.num[0][0], dtype=float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(L.den[0][0], dtype=float)), "f")
        return (num if num.size else np.zeros(1)) / den[0], den / den[0]
    poles = np.asarray(ct.poles(L), dtype=complex)
    zeros = np.asarray(ct.zeros(L), dtype=complex)
    zeros = zeros[np.isfinite(zeros)]
    if dt is None:
        def factor(a: complex) -> np.ndarray:
            return np.array([1.0, -a])
    else:
        def factor(a: complex) -> np.ndarray:
            return np.array([1.0 + a, 1.0 - a])

    def product(roots: np.ndarray) -> np.ndarray:
        out = np.ones(1, dtype=complex)
        for a in roots:
            out = np.polymul(out, factor(a))
        return out

    num, den = product(zeros), product(poles)
    if dt is not None and zeros.size < poles.size:  # (1 − w)^(n − m): the zeros of L at z = ∞ ↔ w = 1
        num = np.polymul(num, np.poly(np.ones(poles.size - zeros.size)) * (-1.0) ** (poles.size - zeros.size))
    # the gain k, from L at one point off the boundary: beyond every pole and zero in s; in z,
    # w = 0.5 + 0.9j (z ≈ −0.06 + 1.70j, outside the unit circle)
    radius = 1.0 + max([abs(r) for r in np.concatenate([poles, zeros])] + [0.0])
    x0 = 1.3 * radius * np.exp(0.7j) if dt is None else 0.5 + 0.9j
    point = x0 if dt is None else (1.0 + x0) / (1.0 - x0)
    value = complex(np.asarray(L(point)).ravel()[0])
    k = value * np.polyval(den, x0) / np.polyval(num, x0) if np.polyval(num, x0) != 0.0 else 0.0
    num, den = np.real(k * num), np.real(den)
    num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
    if num.size == 0:
        num = np.zeros(1)
    return num / den[0], den / den[0]


def _boundary_points(P: np.ndarray) -> np.ndarray:
    """The roots jν (ν ≥ 0) of P on the imaginary axis; a root within a rounding tolerance
    of it counts (one too many only splits an interval of gains)."""
    P = np.trim_zeros(P, "f")
    if P.size < 2 or not np.any(P):
        return np.zeros(0, dtype=complex)
    r = np.roots(P)
    r = r[np.isfinite(r)]
    near = np.abs(r.real) <= 1e-6 * np.maximum(1.0, np.abs(r))
    return 1j * np.abs(r[near].imag)


def _mirror(p: np.ndarray) -> np.ndarray:
    """p(−x) as coefficients."""
    return p * (-1.0) ** np.arange(p.size - 1, -1, -1)


def _loop_margins(L: ct.LTI) -> LoopMargins:
    import control as ct

    # continuous, or a timebase left unspecified (dt None: a static gain, read as continuous)
    dt = None if L.dt is None or ct.isctime(L, strict=True) else float(L.dt)
    poles = np.asarray(ct.poles(ct.feedback(L, 1)), dtype=complex)
    stable = _is_stable(poles, dt)
    n_unstable = _unstable_count(np.asarray(ct.poles(L), dtype=complex), dt)
    nan = float("nan")
    if not stable:
        return LoopMargins(nan, nan, nan, nan, nan, nan, n_unstable, poles, False, dt)
    N, D = _polynomials(L, dt)

    def frequency(nu: float) -> float:  # [rad/s] of the boundary point x = jν
        return nu if dt is None else 2.0 * math.atan(nu) / dt

    # candidate gains g > 0 where a closed-loop root is on the boundary, with its frequency
    points = np.concatenate([_boundary_points(np.polysub(np.polymul(D, _mirror(N)), np.polymul(_mirror(D), N))), [0j]])
    candidates: list[tuple[float, float]] = []
    for x in points:
        Nx, Dx = np.polyval(N, x), np.polyval(D, x)
        if abs(Nx) <= 1e-14 * abs(Dx) or Nx == 0.0:
            continue
        g = -Dx / Nx
        if g.real > 0.0 and abs(g.imag) <= 1e-6 * abs(g):
            candidates.append((float(g.real), frequency(float(x.imag))))
    if N.size == D.size and N[0] != 0.0 and -D[0] / N[0] > 0.0:  # a root through x = ∞ (z = −1)
        candidates.append((float(-D[0] / N[0]), float("inf") if dt is None else math.pi / dt))
    candidates.sort()

    # the closed loop of g L from one realisation (A, B, C, D) of L:
    # A_cl = A − B g (1 + g D)⁻¹ C, the matrix ``control.feedback(g * L, 1)`` forms
    realisation = L if isinstance(L, ct.StateSpace) else ct.ss(L)
    A, B, C, D_ = (np.asarray(getattr(realisation, m), dtype=float) for m in ("A", "B", "C", "D"))
    BC = B @ C

    def stable_at(g: float) -> bool:
        scale = 1.0 + g * float(D_[0, 0])
        if scale == 0.0:  # the loop's leading coefficient vanishes: a root at infinity
            return False
        return _is_stable(np.linalg.eigvals(A - (g / scale) * BC) if A.size else np.zeros(0, dtype=complex), dt)

    above = [c for c in candidates if c[0] > 1.0]
    below = [c for c in candidates if c[0] < 1.0][::-1]
    gm, wpc = float("inf"), nan
    for i, (g, _) in enumerate(above):
        beyond = math.sqrt(g * above[i + 1][0]) if i + 1 < len(above) else 2.0 * g
        if not stable_at(beyond):  # (of crossings at one gain, such as z^−d's, the lowest frequency)
            gm, wpc = g, min(x for y, x in above if abs(y - g) <= 1e-9 * g)
            break
    g_low = 0.0
    for i, (g, _) in enumerate(below):
        beyond = math.sqrt(g * below[i + 1][0]) if i + 1 < len(below) else 0.5 * g
        if not stable_at(beyond):
            g_low = g
            break
    # a safeguard, not the method: the closed loop at 24 gains inside the interval (within
    # 1e-6..1e6); an unstable one means a crossing the root finding missed (a boundary root
    # rounded off the axis), and the bound is then bisected on the closed-loop poles
    checks = np.geomspace(max(g_low, 1e-6), min(gm, 1e6), 26)[1:-1]
    for g in checks[checks > 1.0]:  # outwards from 1: the nearest unstable gain on each side
        if not stable_at(float(g)):
            gm = _bisect_boundary(stable_at, 1.0, float(g))
            wpc = _boundary_frequency(L, gm, dt)
            break
    for g in checks[checks < 1.0][::-1]:
        if not stable_at(float(g)):
            g_low = _bisect_boundary(stable_at, 1.0, float(g))
            break
    pm, wgc = float("inf"), nan  # the crossover of smallest |PM|
    for x in _boundary_points(np.polysub(np.polymul(N, _mirror(N)), np.polymul(D, _mirror(D)))):
        Nx, Dx = np.polyval(N, x), np.polyval(D, x)
        if Dx == 0.0 or abs(abs(Nx / Dx) - 1.0) > 1e-4:
            continue
        phase_margin = _wrapped_phase_margin(float(np.degrees(np.angle(Nx / Dx))))
        if abs(phase_margin) < abs(pm):
            pm, wgc = phase_margin, frequency(float(x.imag))
    gm_db = 20.0 * math.log10(gm) if math.isfinite(gm) else float("inf")
    return LoopMargins(gm, gm_db, g_low, pm, wpc, wgc, n_unstable, poles, True, dt)


def _wrapped_phase_margin(phase_deg: float) -> float:
    """180° + the phase of L [deg] wrapped into (−180°, 180°]: at a crossover where L = +1
    (phase 0, e.g. |L(0)| = 1 with L(0) > 0) the margin is +180°, not −180°. A negative
    margin is the phase *lead* at that crossover that would put L on −1 (a lag of 360° − |PM|
    would too): a genuine property of a stable loop whose L sits beyond −180° there, such as
    a loop broken where a measured force is both compared and compensated (L(0) < 0)."""
    pm = 180.0 - float(np.remainder(-phase_deg, 360.0))
    return 180.0 if pm <= -180.0 + 1e-9 else pm


def _bisect_boundary(stable_at, good: float, bad: float) -> float:
    """The gain between a stable ``good`` and an unstable ``bad`` where the closed loop turns
    unstable, by bisection on a log scale to rounding."""
    for _ in range(200):
        mid = math.sqrt(good * bad)
        if mid in (good, bad):
            break
        good, bad = (mid, bad) if stable_at(mid) else (good, mid)
    return bad


def _boundary_frequency(L: ct.LTI, g: float, dt: float | None) -> float:
    """[rad/s] of the closed-loop pole of g L nearest the stability boundary."""
    import control as ct

    p = np.asarray(ct.poles(ct.feedback(g * L, 1)), dtype=complex)
    if dt is None:
        return float(abs(p[np.argmax(p.real)].imag))
    return float(abs(np.angle(p[np.argmax(np.abs(p))])) / dt)


def _unstable_count(poles: np.ndarray, dt: float | None) -> int:
    """Poles strictly outside the stability region, a cluster of nearby poles (a multiple
    pole, spread by rounding) judged by its centroid."""
    left = list(poles)
    count = 0
    while left:
        p = left.pop(0)
        group = [p] + [q for q in left if abs(q - p) <= 1e-4 * max(1.0, abs(p))]
        left = [q for q in left if abs(q - p) > 1e-4 * max(1.0, abs(p))]
        c = complex(np.mean(group))
        outside = abs(c) > 1.0 + 1e-9 if dt is not None else c.real > 1e-9 * max(1.0, abs(c))
        count += len(group) if outside else 0
    return count


__all__ = [
    "LoopMargins",
    "NotAnalysable",
    "explicit_force_open_loop",
    "force_loop_open_loop",
    "hybrid_force_open_loop",
    "loop_margins",
    "parallel_force_open_loop",
    "state_feedback_open_loop",
    "testbed_force_open_loop",
]

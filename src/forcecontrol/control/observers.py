"""The Kalman active observer (AOB) of one contact force (Park & Khatib 2005, §III-A, eqs 16–31).

Plant. Each contact i of the operational-space controller is a unit mass along its normal,
``ϑ̈_c,i = f*_c,i`` (eq. 15, ϑ_c,i the displacement into the environment [m]), pressing a spring
``ḟ_c,i = k_s,i ϑ̇_c,i`` (eq. 16), so ``f̈ = k_s f*`` (eq. 17). The paper adds the velocity damping
K_2 (its footnote 3) and an input delay T_d = d·dt, giving the design plant from the AOB's
command u to the force (eq. 18)

    G(s) = k_s e^{−s T_d} / (s (s + K_2)).

The inner loop. The damping enters f* as ``f* = u − K_2 ϑ̇`` (f̈ = k_s u − K_2 ḟ, eq. 18 without
the delay). The loop sees forces only, so ϑ̇ is taken from its own state estimate through eq.
16, ``ϑ̇ = ḟ/k_s``; and since eq. 18 places the delay on u alone, the velocity used is the one
that will hold when this f* reaches the contact, d periods later, which the model predicts
from the estimate (the inputs still in the delay line are states):

    f*_k = u_k − (K_2 / k_s) ḟ̂_{k+d|k},      ḟ̂_{k+d|k} = e_ḟᵀ Φ_a^d x̂_{a,k}.

With f* held over each control period (the caller applies it at dt), the exact discrete plant
from u to f is then the zero-order-hold model of ϑ̈ = f* with the sampled damping, followed by
d samples of delay (this module's discretisation of eq. 18, eq. 19):

    z = [f; ḟ]:   z_{k+1} = A_c z_k + B u_{k−d},
    A_c = [[1, dt − K_2 dt²/2], [0, 1 − K_2 dt]],    B = k_s [dt²/2; dt],

i.e. A − B (K_2/k_s) e_ḟᵀ with (A, B) the hold equivalent of k_s/s². Its damping pole is
1 − K_2 dt where the hold equivalent of the continuous eq. 18 has e^{−K_2 dt} (the damping is
computed once per period, not continuously); the two agree to O((K_2 dt)²). With the delay
states w = [u_{k−1}, …, u_{k−d}], x_r = [z; w] (for d = 3: force, its derivative, three delayed
inputs, as in the paper's §IV-A).

AOB (eqs 20–24): ``x_a = [x_r; p]`` with the input error p (an additive error on u, a random
walk), ``Φ_a = [[Φ_r, Γ_r], [0, 1]]``, ``Γ_a = [Γ_r; 0]``, ``C_a = [C_r, 0]``; full state feedback
L_r by Ackermann's formula, ``u_k = r_k − L_a x̂_{a,k}``, ``L_a = [L_r, 1]``: the estimated input
error is cancelled at the input. ``r_k = L_1 f_d,k`` with L_1 the scaling of the paper's Fig. 3,
chosen for unit static gain of the nominal loop (L_1 = L_r[0] for this integrating plant).

Kalman estimator (eqs 25–31), at each sample k:

    x̂_{a,k|k−1} = Φ_{a,closed} x̂_{a,k−1} + Γ_a r_{k−1},    Φ_{a,closed} = [[Φ_r − Γ_r L_r, 0], [0, 1]]
    P_1k = Φ_a P_{k−1} Φ_aᵀ + Q
    K_k = P_1k C_aᵀ (C_a P_1k C_aᵀ + R_k)⁻¹
    x̂_{a,k} = x̂_{a,k|k−1} + K_k (y_k − C_a x̂_{a,k|k−1})
    P_k = P_1k − K_k C_a P_1k

(the prediction (26) is the model (20) under the input (23); eq. 23's ``x̂_{a,k}`` is read as the
estimate at the sample where u_{k−1} is computed, x̂_{a,k−1}, as eq. 26 requires). R_k, the
measurement-noise variance, is estimated on line as the sample variance of the last N force
measurements (the paper: N = 50), bounded below by a floor.

Plain state feedback (:class:`StateFeedbackLoop`) is the same loop without p: the Kalman
estimator on x_r alone and ``u_k = r_k − L_r x̂_{r,k}``, with the same poles.

Poles (the paper states the settling time, 0.23 s, not the poles): the two poles of the force
are those of a continuous second-order response ``ω_n² / (s² + 2ζω_n s + ω_n²)`` whose 2 %
settling time plus the delay T_d equals the designed settling time, mapped by z = e^{s dt}; the
d delay poles are placed at z = 0. The closed loop from r to f is then that second-order
response (with the hold zero of the plant) delayed by d samples.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .._validation import gain_matrix, positive
from ..errors import ConfigError, ControllerError

#: how R_k is computed from the window of measured forces (see ActiveObserverDesign)
NOISE_VARIANCE_SOURCES = ("samples", "differences")

#: the settling band of the designed settling time: |f − f_final| ≤ 2 % of the step
SETTLING_BAND = 0.02


def normalized_settling_time(damping_ratio: float, band: float = SETTLING_BAND) -> float:
    """ω_n t_s of the unit step response of ``ω_n² / (s² + 2ζω_n s + ω_n²)`` [–]: the last time
    it is outside ``1 ± band``.

    For ζ = 1 the response is 1 − (1 + x) e^{−x} (x = ω_n t), and ω_n t_s = 5.8339 at 2 %.
    """
    zeta = _damping_ratio(damping_ratio)
    band = float(band)
    if not 0.0 < band < 1.0:
        raise ConfigError(f"band: expected a number in (0, 1), got {band!r}")
    return _settling_time_of(zeta, band)


# every design of a loop asks for it (a scenario builds dozens, all at the same ζ): the scan
# below costs ~20 ms, so each (ζ, band) is computed once per process; the value is a float
@functools.lru_cache(maxsize=64)
def _settling_time_of(zeta: float, band: float) -> float:
    """:func:`normalized_settling_time` of validated arguments: the last grid point outside the
    band, then the crossing by Brent's method."""
    if zeta == 1.0:
        def error(x: float) -> float:
            return (1.0 + x) * math.exp(-x)
    else:
        wd = math.sqrt(1.0 - zeta * zeta)

        def error(x: float) -> float:  # |y − 1|, y the underdamped step response
            return abs(math.exp(-zeta * x) * (math.cos(wd * x) + zeta / wd * math.sin(wd * x)))

    # beyond the envelope's crossing, e^{−ζx} / √(1 − ζ²) = band, the response is settled
    if zeta == 1.0:
        x_max = 60.0
    else:
        x_max = (math.log(1.0 / band) - 0.5 * math.log(1.0 - zeta * zeta)) / zeta + 1.0
    grid = np.linspace(0.0, x_max, 20001)
    outside = np.array([error(x) > band for x in grid])
    last = int(np.flatnonzero(outside)[-1])
    return float(brentq(lambda x: error(x) - band, grid[last], grid[last + 1], xtol=1e-13))


def contact_force_model(k_s: float, K_2: float, dt: float, delay_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Φ_r, Γ_r, C_r) of eq. 19: the discretised eq. 18 with the delay as states.

    x_r = [f [N], ḟ [N/s], u_{k−1}, …, u_{k−d} [m/s²]]; u [m/s²] the AOB command; y = f [N].
    k_s: contact stiffness [N/m]; K_2: velocity damping [1/s]; dt: control period [s];
    delay_steps: d, the input delay in periods. See the module docstring for the damping's
    discretisation.
    """
    k_s = positive(k_s, "k_s")
    K_2 = positive(K_2, "K_2", allow_zero=True)
    dt = positive(dt, "dt")
    d = _delay_steps(delay_steps)
    A = np.array([[1.0, dt], [0.0, 1.0]])
    B = k_s * np.array([0.5 * dt * dt, dt])
    A_c = A - np.outer(B, [0.0, K_2 / k_s])
    n = 2 + d
    Phi = np.zeros((n, n))
    Phi[:2, :2] = A_c
    Gamma = np.zeros(n)
    if d == 0:
        Gamma[:2] = B
    else:
        Phi[:2, n - 1] = B  # the oldest input, u_{k−d}, drives the force
        Phi[3:, 2:n - 1] = np.eye(d - 1)  # the delay line shifts by one
        Gamma[2] = 1.0  # u_k enters the delay line
    C = np.zeros(n)
    C[0] = 1.0
    return Phi, Gamma, C


def augment_input_error(Phi_r: np.ndarray, Gamma_r: np.ndarray, C_r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Φ_a, Γ_a, C_a) of eqs 21–22: x_a = [x_r; p], p an additive input error (a random walk)."""
    n = Phi_r.shape[0]
    Phi_a = np.zeros((n + 1, n + 1))
    Phi_a[:n, :n] = Phi_r
    Phi_a[:n, n] = Gamma_r
    Phi_a[n, n] = 1.0
    return Phi_a, np.append(Gamma_r, 0.0), np.append(C_r, 0.0)


def settling_poles(settling_time: float, dt: float, delay_steps: int, damping_ratio: float = 1.0) -> np.ndarray:
    """(2 + d,) closed-loop poles in the z plane for a 2 % settling time [s] at period dt [s].

    ω_n = (ω_n t_s)(ζ) / (t_s − d dt) (see :func:`normalized_settling_time`); the force pair is
    e^{s dt}, s = ω_n (−ζ ± j √(1 − ζ²)); the d delay poles are at 0.
    """
    t_s = positive(settling_time, "settling_time")
    dt = positive(dt, "dt")
    d = _delay_steps(delay_steps)
    zeta = _damping_ratio(damping_ratio)
    t_free = t_s - d * dt
    if t_free < 5.0 * dt:
        raise ConfigError(
            f"settling_time: expected more than the delay plus 5 periods ({d * dt + 5 * dt:.6g} s), got {t_s!r}"
        )
    wn = normalized_settling_time(zeta) / t_free
    wd = wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))
    s = np.array([complex(-zeta * wn, wd), complex(-zeta * wn, -wd)])
    pair = np.exp(s * dt)
    pair = pair.real if wd == 0.0 else pair
    return np.concatenate([pair, np.zeros(d, dtype=pair.dtype)])


class ActiveObserverDesign:
    """The design of one contact's force loop (Park & Khatib 2005, eqs 18–31).

    Parameters
    ----------
    k_s: estimated contact stiffness k̂_s [N/m] (the paper: 6000, 6000 and 3000 N/m).
    K_2: velocity damping of the inner loop, f* = u − K_2 ϑ̇ [1/s] (eq. 18); 0 for none;
        K_2 dt < 1.
    dt: control period [s] (the paper: 1/500 s).
    delay_steps: input delay T_d in control periods, an integer ≥ 0 (the paper: 3).
    settling_time: designed 2 % settling time of a force step [s] (the paper: 0.23 s).
    damping_ratio: ζ of the force pole pair, in (0, 1] (1: a double real pole).
    Q: system noise covariance Q_k of the AOB's 2 + d + 1 states (eq. 30): a scalar (times I),
        the diagonal or the matrix; units of [f, ḟ, u…, p]² (the paper: 1e-3 I_6). The plain
        state-feedback loop uses its leading (2 + d)-block.
    P0: initial mean square error P_0 of the states, same forms (the paper: 1e-3 I_6).
    noise_window: N, the number of past force measurements whose sample variance is R_k [–]
        (the paper: 50).
    noise_variance_min: floor of R_k [N²], used until two samples are in (a constant force
        has zero sample variance).
    noise_variance_from: ``"samples"``: R_k is the sample variance of the last N measured
        forces (the paper's reading); it also counts the force's own motion, so R_k rises
        during a transient and the estimator then leans on its model. ``"differences"``: half
        the mean square of the last N − 1 first differences, Σ (y_j − y_{j−1})² / (2 (N − 1)),
        equal to σ² for white noise; a force changing at the rate ḟ adds only (ḟ dt)²/2.

    Attributes
    ----------
    Phi_r, Gamma_r, C_r; Phi_a, Gamma_a, C_a: the models of eqs 19 and 21–22.
    poles: (2 + d,) the designed poles (z plane); omega_n: the pair's natural frequency [rad/s].
    L_r: (2 + d,) the state feedback (Ackermann); L_a = [L_r, 1] (eq. 24); L_1: reference scale.
    predict_rate: (2 + d + 1,) e_ḟᵀ Φ_a^d, the row that predicts ḟ d periods ahead [–].
    """

    def __init__(
        self,
        k_s: float,
        K_2: float,
        dt: float,
        delay_steps: int,
        settling_time: float,
        *,
        damping_ratio: float = 1.0,
        Q: Any = 1e-3,
        P0: Any = 1e-3,
        noise_window: int = 50,
        noise_variance_min: float = 1e-6,
        noise_variance_from: str = "samples",
    ) -> None:
        self.k_s = positive(k_s, "k_s")
        self.K_2 = positive(K_2, "K_2", allow_zero=True)
        self.dt = positive(dt, "dt")
        if self.K_2 * self.dt >= 1.0:
            raise ConfigError(f"K_2: expected K_2 dt < 1 (a damping pole 1 − K_2 dt in (0, 1]), got K_2 = {K_2!r} at dt = {dt!r}")
        self.delay_steps = _delay_steps(delay_steps)
        self.settling_time = positive(settling_time, "settling_time")
        self.damping_ratio = _damping_ratio(damping_ratio)
        n_a = 3 + self.delay_steps
        self.Q = gain_matrix(Q, n_a, "Q", allow_zero=True)
        self.P0 = gain_matrix(P0, n_a, "P0", allow_zero=True)
        self.noise_window = _integer(noise_window, "noise_window", minimum=2)
        self.noise_variance_min = positive(noise_variance_min, "noise_variance_min")
        if noise_variance_from not in NOISE_VARIANCE_SOURCES:
            raise ConfigError(
                f"noise_variance_from: expected one of {list(NOISE_VARIANCE_SOURCES)}, got {noise_variance_from!r}"
            )
        self.noise_variance_from = noise_variance_from

        self.Phi_r, self.Gamma_r, self.C_r = contact_force_model(self.k_s, self.K_2, self.dt, self.delay_steps)
        self.Phi_a, self.Gamma_a, self.C_a = augment_input_error(self.Phi_r, self.Gamma_r, self.C_r)
        self.poles = settling_poles(self.settling_time, self.dt, self.delay_steps, self.damping_ratio)
        self.omega_n = normalized_settling_time(self.damping_ratio) / (self.settling_time - self.delay_steps * self.dt)
        import control  # python-control (with SciPy's signal module) only where a pole placement is made

        self.L_r = np.asarray(control.acker(self.Phi_r, self.Gamma_r[:, None], self.poles), dtype=float).ravel()
        self.L_a = np.append(self.L_r, 1.0)
        closed = self.Phi_r - np.outer(self.Gamma_r, self.L_r)
        dc = float(self.C_r @ np.linalg.solve(np.eye(n_a - 1) - closed, self.Gamma_r))
        self.L_1 = 1.0 / dc
        self.predict_rate = np.linalg.matrix_power(self.Phi_a, self.delay_steps)[1]

    @property
    def n_states(self) -> int:
        """Number of states of the AOB's x_a (2 + d + 1)."""
        return 3 + self.delay_steps

    def __repr__(self) -> str:
        return (
            f"ActiveObserverDesign(k_s={self.k_s!r}, K_2={self.K_2!r}, dt={self.dt!r}, "
            f"delay_steps={self.delay_steps!r}, settling_time={self.settling_time!r})"
        )


class _WindowVariance:
    """R_k from the last N force samples, updated in O(1) per sample: their sample variance
    (a sliding Welford update), or half the mean square of their N − 1 first differences.
    Recomputed from the window every ``_EXACT_EVERY`` samples, so rounding cannot drift."""

    _EXACT_EVERY = 1000

    def __init__(self, N: int, source: str) -> None:
        self.N, self.source = N, source
        self.values: deque[float] = deque()
        self.squares: deque[float] = deque()  # (y_k − y_{k−1})², differences mode
        self.mean = self.M2 = self.sum_squares = 0.0
        self.pushes = 0

    def push(self, y: float) -> float | None:
        """Add a sample [N]; the estimate [N²], or None with fewer than two samples."""
        v = self.values
        if self.source == "samples":
            if len(v) == self.N:
                old = v.popleft()
                mean = self.mean + (y - old) / self.N
                self.M2 += (y - old) * (y - mean + old - self.mean)
                self.mean = mean
            else:
                d = y - self.mean
                self.mean += d / (len(v) + 1)
                self.M2 += d * (y - self.mean)
            v.append(y)
        else:
            if v:
                sq = (y - v[-1]) ** 2
                self.squares.append(sq)
                self.sum_squares += sq
                if len(self.squares) == self.N:
                    self.sum_squares -= self.squares.popleft()
            v.append(y)
            if len(v) > self.N:
                v.popleft()
        self.pushes += 1
        if self.pushes % self._EXACT_EVERY == 0:
            arr = np.fromiter(v, float)
            self.mean = float(arr.mean())
            self.M2 = float(np.sum((arr - self.mean) ** 2))
            self.sum_squares = float(np.sum(np.fromiter(self.squares, float)))
        if len(v) < 2:
            return None
        if self.source == "samples":
            return max(self.M2, 0.0) / (len(v) - 1)
        return 0.5 * max(self.sum_squares, 0.0) / len(self.squares)


class _KalmanForceLoop:
    """The loop of eqs 23–31 on the AOB's model (``input_error``) or on x_r alone."""

    def __init__(self, design: ActiveObserverDesign, *, input_error: bool) -> None:
        if not isinstance(design, ActiveObserverDesign):
            raise ConfigError(f"design: expected an ActiveObserverDesign, got {type(design).__name__}")
        self.design = design
        self.input_error = bool(input_error)
        n = design.n_states if input_error else design.n_states - 1
        self._n = n
        if input_error:
            self._Phi, self._Gamma, self._C, self._L = design.Phi_a, design.Gamma_a, design.C_a, design.L_a
        else:
            self._Phi, self._Gamma, self._C, self._L = design.Phi_r, design.Gamma_r, design.C_r, design.L_r
        # eq. 27: with p, its row and column decouple (the input error is cancelled at the input)
        self._Phi_closed = self._Phi - np.outer(self._Gamma, self._L)
        if input_error:
            self._Phi_closed[:-1, -1] = 0.0
            self._Phi_closed[-1, -1] = 1.0
        # the measurement is the force, the first state (y = C x̂ with C = e_0, eq. 19):
        # :meth:`command` reads x̂[0] and the first column and row of P_1k for the products
        # with C
        if self._C[0] != 1.0 or np.any(self._C[1:]):
            raise ConfigError(f"design.{'C_a' if input_error else 'C_r'}: expected the force row e_0 (y = f), "
                              f"got {self._C.tolist()}")
        self._PhiT = self._Phi.T
        self._Q = design.Q[:n, :n]
        self._P0 = design.P0[:n, :n]
        self._rate_row = design.predict_rate[:n]
        self._damping = design.K_2 / design.k_s
        self.reset(0.0)

    def reset(self, f_measured: float) -> None:
        """Start at rest at the measured force f_measured [N]: x̂ = [f, 0, …, 0], P = P_0, and
        no input in the delay line (u = 0 before the first command)."""
        f = _finite(f_measured, "f_measured")
        self._x = np.zeros(self._n)
        self._x[0] = f
        self._P = self._P0.copy()
        self._r_prev = float(self._L @ self._x)  # so that the previous u = r − L x̂ was 0
        self._window = _WindowVariance(self.design.noise_window, self.design.noise_variance_from)
        self._R = self.design.noise_variance_min
        self._u = 0.0
        self._f_star = 0.0
        self._publish()

    def command(self, f_measured: float, f_desired: float) -> float:
        """f*_k [m/s²], the commanded acceleration of the contact coordinate, from the measured
        force y_k = f_measured [N] and the desired force f_desired [N] (positive pressing)."""
        y = float(f_measured)
        f_d = float(f_desired)
        if not (math.isfinite(y) and math.isfinite(f_d)):
            raise ControllerError(f"{type(self).__name__}: non-finite force input (f_measured = {y!r}, f_desired = {f_d!r})")
        self._R = self._noise_variance(y)

        # Kalman estimator (eqs 25–31); ndarray.dot in this method and in hold: the BLAS
        # products of @ (the same bits), at half its cost per call on these 6-vectors
        x_pred = self._Phi_closed.dot(self._x) + self._Gamma * self._r_prev  # eq. 26
        P1 = self._Phi.dot(self._P).dot(self._PhiT) + self._Q  # eq. 30
        # the products with C = e_0 read the first entries: "+ 0.0" is what BLAS's products
        # return for them (a zero accumulator plus 1·v_0 and exact zeros 0·v_j: v_0 itself,
        # a −0 turned +0), the same bits for finite entries (tests/test_law_speed_paths.py)
        PCt = P1[:, 0] + 0.0  # P_1k C_aᵀ
        K = PCt / ((float(PCt[0]) + 0.0) + self._R)  # eq. 29
        self._x = x_pred + K * (y - (float(x_pred[0]) + 0.0))  # eqs 25, 28
        P = P1 - K[:, None] * (P1[0] + 0.0)  # eq. 31, C P_1k (np.outer's very product, without its call)
        self._P = 0.5 * (P + P.T)
        self._K = K

        # control (eqs 23–24) and the inner damping of eq. 18
        r = self.design.L_1 * f_d
        u = r - float(self._L.dot(self._x))
        f_star = u - self._damping * float(self._rate_row.dot(self._x))
        if not math.isfinite(f_star):
            raise ControllerError(f"{type(self).__name__}: non-finite command f* from f_measured = {y!r}, f_desired = {f_d!r}")
        self._r_prev, self._u, self._f_star = r, u, f_star
        self._publish()
        return f_star

    def hold(self, f_desired: float) -> float:
        """f*_k [m/s²] for a sample without a usable measurement (rejected by the sensor
        guard) or while the command saturates: the time update of eq. 26 and eq. 30 only,
        no measurement update (K_k = 0: x̂_k = x̂_{k|k−1}, P_k = P_1k) and R_k's window
        unchanged. The input-error estimate p̂, a random walk, keeps its value: it cannot
        wind up while the loop cannot act (the AOB's anti-windup)."""
        f_d = float(f_desired)
        if not math.isfinite(f_d):
            raise ControllerError(f"{type(self).__name__}: non-finite force input (f_desired = {f_d!r})")
        self._x = self._Phi_closed.dot(self._x) + self._Gamma * self._r_prev  # eq. 26
        P = self._Phi.dot(self._P).dot(self._PhiT) + self._Q  # eq. 30
        self._P = 0.5 * (P + P.T)
        r = self.design.L_1 * f_d
        u = r - float(self._L.dot(self._x))
        f_star = u - self._damping * float(self._rate_row.dot(self._x))
        self._r_prev, self._u, self._f_star = r, u, f_star
        self._publish()
        return f_star

    def _noise_variance(self, y: float) -> float:
        """R_k [N²] from the last N measurements including y, floored (see ``noise_variance_from``)."""
        R = self._window.push(y)
        return self.design.noise_variance_min if R is None else max(R, self.design.noise_variance_min)

    def _publish(self) -> None:
        self.internals: dict[str, np.ndarray] = {
            "x_hat": self._x.copy(),
            "f_hat": np.array([self._x[0]]),
            "noise_variance": np.array([self._R]),
            "u": np.array([self._u]),
        }
        if self.input_error:
            self.internals["p_hat"] = np.array([self._x[-1]])

    @property
    def estimate(self) -> np.ndarray:
        """The current state estimate x̂ ([f, ḟ, u_{k−1}, …, u_{k−d}] and, for the AOB, p)."""
        return self._x.copy()

    @property
    def covariance(self) -> np.ndarray:
        """The current mean square error matrix P_k (eq. 31)."""
        return self._P.copy()

    @property
    def noise_variance(self) -> float:
        """The current measurement-noise variance estimate R_k [N²]."""
        return self._R

    def limit_compensator(self, R: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of this loop as a linear map from the measured force y [N] to f*
        [m/s²], regulating about its set point (r = 0), with the Kalman gain at its limit K
        for a constant noise variance R [N²]: in s_k = x̂_{k−1},

            s_{k+1} = A s_k + B y_k,   f*_k = C s_k + D y_k,
            A = (I − K C_m) Φ_closed,  B = K,  C = −L' A,  D = −L' K,

        from x̂_k = (I − K C_m) Φ_closed x̂_{k−1} + K y_k (eqs 25–28) and f*_k = −L' x̂_k with
        L' = L + (K_2/k_s) ρ (eqs 23–24 and the damping of eq. 18; ρ the row predicting ḟ);
        C_m the measurement row, Φ_closed the prediction matrix :meth:`command` uses. K is
        the stabilising solution of the filter's Riccati equation on (Φ, C_m, Q, R)
        (eqs 29–31 at their fixed point, ``scipy.linalg.solve_discrete_are``)."""
        from scipy.linalg import solve_discrete_are

        R = positive(R, "R")
        C_m = self._C.reshape(1, -1)
        P1 = solve_discrete_are(self._Phi.T, C_m.T, self._Q, np.array([[R]]))
        K = (P1 @ C_m.T / (float((C_m @ P1 @ C_m.T)[0, 0]) + R)).ravel()
        A = (np.eye(self._n) - np.outer(K, self._C)) @ self._Phi_closed
        L_prime = self._L + self._damping * self._rate_row
        return A, K.reshape(-1, 1), -(L_prime @ A).reshape(1, -1), np.array([[-float(L_prime @ K)]])


class ActiveObserver(_KalmanForceLoop):
    """The Kalman active observer force loop of one contact (Park & Khatib 2005, eqs 20–31).

    ``u_k = L_1 f_d − L_r x̂_r − p̂`` with the estimate of eqs 25–31 on x_a = [x_r; p], and
    ``f*_k = u_k − (K_2/k_s) ḟ̂_{k+d|k}`` (see the module docstring).

    Call :meth:`reset` with the first measured force [N], then :meth:`command` once per
    control period dt with the measured and desired forces [N] (the force the robot exerts
    along the contact normal, positive pressing); it returns f* [m/s²].

    ``internals``: ``x_hat`` (x̂_a: f [N], ḟ [N/s], delayed u [m/s²], p [m/s²]), ``f_hat``
    [N], ``p_hat`` [m/s²], ``noise_variance`` (R_k [N²]), ``u`` [m/s²].
    """

    def __init__(self, design: ActiveObserverDesign) -> None:
        super().__init__(design, input_error=True)


class StateFeedbackLoop(_KalmanForceLoop):
    """Plain state feedback with the same Kalman estimator and poles, without the input-error
    state p: ``u_k = L_1 f_d − L_r x̂_r``, ``f*_k = u_k − (K_2/k_s) ḟ̂_{k+d|k}``.

    Same calls as :class:`ActiveObserver`; ``internals`` without ``p_hat``.
    """

    def __init__(self, design: ActiveObserverDesign) -> None:
        super().__init__(design, input_error=False)


def _delay_steps(value: Any) -> int:
    return _integer(value, "delay_steps", minimum=0)


def _integer(value: Any, field: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{field}: expected an integer ≥ {minimum}, got {value!r}")
    if value < minimum:
        raise ConfigError(f"{field}: expected an integer ≥ {minimum}, got {value!r}")
    return int(value)


def _damping_ratio(value: Any) -> float:
    zeta = positive(value, "damping_ratio")
    if zeta > 1.0:
        raise ConfigError(f"damping_ratio: expected a number in (0, 1], got {value!r}")
    return zeta


def _finite(value: Any, field: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{field}: expected a finite number, got {value!r}")
    return x


__all__ = [
    "NOISE_VARIANCE_SOURCES",
    "SETTLING_BAND",
    "ActiveObserver",
    "ActiveObserverDesign",
    "StateFeedbackLoop",
    "augment_input_error",
    "contact_force_model",
    "normalized_settling_time",
    "settling_poles",
]

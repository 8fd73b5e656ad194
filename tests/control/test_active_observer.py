"""The Kalman active observer of Park & Khatib 2005 (eqs 18–31), each part against independent
truth: python-control's hold equivalent with a shift register for the model, the characteristic
polynomial for the poles, a unit-mass contact integrated exactly (matrix exponential) for the
closed loop, the fixed point of the linear loop with the limit Kalman gain (DARE) for steady
errors, a second implementation of the estimator written in another form, and numpy's
statistics for the noise variance."""

from __future__ import annotations

import statistics
from collections import deque

import control
import numpy as np
import pytest
import scipy.linalg as sla

from forcecontrol.control.observers import (
    ActiveObserver,
    ActiveObserverDesign,
    StateFeedbackLoop,
    contact_force_model,
    normalized_settling_time,
    settling_poles,
)
from forcecontrol.errors import ConfigError, ControllerError

DT = 1.0 / 500.0  # the paper's servo rate
DELAY = 3  # input delay [periods]
T_S = 0.23  # designed settling time [s]
K_2 = 20.0  # inner damping [1/s] (not given in the paper)


def _design(k_s: float = 6000.0, **kw) -> ActiveObserverDesign:
    args = dict(k_s=k_s, K_2=K_2, dt=DT, delay_steps=DELAY, settling_time=T_S)
    args.update(kw)
    return ActiveObserverDesign(**args)


class ContactTruth:
    """The decoupled contact coordinate, integrated exactly over each period:

        ϑ̈ = a_θ ϑ + g f*(t − d dt) + b,      f = k ϑ,

    f* held over each period and delayed by a shift register; g is an input scale, b a
    constant acceleration disturbance [m/s²], a_θ [1/s²] a spring-like term (a torque-scale
    error on eq. 13's contact-force compensation)."""

    def __init__(self, k: float, f0: float, *, delay: int = DELAY, gain: float = 1.0, bias: float = 0.0,
                 a_theta: float = 0.0, theta_dot0: float = 0.0, dt: float = DT) -> None:
        self.k = k
        self.theta, self.theta_dot = f0 / k, theta_dot0
        self.queue = deque([0.0] * delay)
        self.gain, self.bias = gain, bias
        M = np.array([[0.0, 1.0, 0.0], [a_theta, 0.0, 1.0], [0.0, 0.0, 0.0]])
        self.E = sla.expm(M * dt)

    @property
    def force(self) -> float:
        return self.k * self.theta

    @property
    def force_rate(self) -> float:
        return self.k * self.theta_dot

    def advance(self, f_star: float) -> None:
        self.queue.append(f_star)
        applied = self.queue.popleft()
        s = self.E @ np.array([self.theta, self.theta_dot, self.gain * applied + self.bias])
        self.theta, self.theta_dot = float(s[0]), float(s[1])


def _run(loop, truth: ContactTruth, f_desired, steps: int, noise=None):
    """Closed loop: measure, command, advance. Returns (t, f, f_hat) arrays."""
    loop.reset(truth.force if noise is None else truth.force + noise[0])
    f, f_hat = np.empty(steps), np.empty(steps)
    for k in range(steps):
        y = truth.force + (0.0 if noise is None else noise[k])
        f[k] = truth.force
        f_star = loop.command(y, f_desired(k * DT))
        f_hat[k] = loop.internals["f_hat"][0]
        truth.advance(f_star)
    return np.arange(steps) * DT, f, f_hat


def _settling_time(t, f, t_step, f_final, step_size):
    outside = np.flatnonzero((np.abs(f - f_final) > 0.02 * abs(step_size)) & (t >= t_step))
    return t[outside[-1] + 1] - t_step


# ---------------------------------------------------------------------------------------------
# the model (eqs 18–22)


def _reference_model(k_s: float, K_2: float, dt: float, d: int) -> control.TransferFunction:
    """Hold equivalent of the unit mass ϑ̈ = f* (outputs f = k_s ϑ, ḟ = k_s ϑ̇), the sampled
    damping f* = u − (K_2/k_s) ḟ closed around it, then z^{−d}."""
    mass = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[k_s, 0.0], [0.0, k_s]], [[0.0], [0.0]])
    held = control.c2d(mass, dt, method="zoh")
    damped = control.feedback(held, control.ss([], [], [], [[0.0, K_2 / k_s]], dt))
    force = control.ss2tf(damped[0, 0])
    delay = control.tf([1.0], [1.0] + [0.0] * d, dt)
    return control.series(delay, force) if d else force


@pytest.mark.parametrize("k_s, K_2, d", [(6000.0, 20.0, 3), (3000.0, 0.0, 3), (6000.0, 35.0, 0), (3000.0, 10.0, 1)])
def test_model_equals_hold_equivalent_with_shift_register(k_s, K_2, d):
    Phi, Gamma, C = contact_force_model(k_s, K_2, DT, d)
    ours = control.ss(Phi, Gamma[:, None], C[None, :], [[0.0]], DT)
    ref = _reference_model(k_s, K_2, DT, d)
    n = 300
    for response in (control.step_response, control.impulse_response):
        a = response(ours, T=np.arange(n) * DT).outputs
        b = response(ref, T=np.arange(n) * DT).outputs
        assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))
    u = np.random.default_rng(0).normal(size=n)
    a = control.forced_response(ours, T=np.arange(n) * DT, U=u).outputs
    b = control.forced_response(ref, T=np.arange(n) * DT, U=u).outputs
    assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))
    # the delay: the first d + 1 samples of the impulse response are zero (u_k reaches f_{k+d+1})
    h = control.impulse_response(ours, T=np.arange(n) * DT).outputs
    assert np.all(h[: d + 1] == 0.0) and h[d + 1] > 0.0


def test_augmented_model_input_error_is_an_input_step():
    """x_a = [x_r; p] (eqs 21–22): a constant p acts as the same step added to u."""
    design = _design()
    ref = _reference_model(design.k_s, design.K_2, DT, DELAY)
    n, p0 = 250, 0.37
    u = np.random.default_rng(1).normal(size=n)
    x = np.zeros(design.n_states)
    x[-1] = p0
    y = np.empty(n)
    for k in range(n):
        y[k] = design.C_a @ x
        x = design.Phi_a @ x + design.Gamma_a * u[k]
    b = control.forced_response(ref, T=np.arange(n) * DT, U=u + p0).outputs
    assert np.max(np.abs(y - b)) <= 1e-10 * np.max(np.abs(b))
    assert design.n_states == 6  # force, its derivative, 3 delayed inputs, p (§IV-A)


def test_sampled_damping_converges_to_the_continuous_eq_18_at_first_order():
    """The hold model with the damping computed once per period differs from the hold
    equivalent of the continuous eq. 18 by a first-order term in dt: halving dt halves it."""

    def gap(dt: float) -> float:
        d = 0
        Phi, Gamma, C = contact_force_model(6000.0, 20.0, dt, d)
        ours = control.ss(Phi, Gamma[:, None], C[None, :], [[0.0]], dt)
        cont = control.c2d(control.tf([6000.0], [1.0, 20.0, 0.0]), dt, method="zoh")
        T = np.arange(int(round(0.5 / dt))) * dt
        a, b = control.step_response(ours, T=T).outputs, control.step_response(cont, T=T).outputs
        return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))

    g1, g2 = gap(DT), gap(DT / 2)
    assert g1 < 0.03  # 2 % of the response at the paper's rate
    assert g1 / g2 == pytest.approx(2.0, rel=0.05)


# ---------------------------------------------------------------------------------------------
# the poles and the feedback (eqs 23–24)


def test_normalized_settling_time_against_python_control():
    for zeta in (1.0, 0.8, 0.5):
        sys = control.tf([1.0], [1.0, 2.0 * zeta, 1.0])
        info = control.step_info(sys, T=np.linspace(0.0, 30.0, 60001), SettlingTimeThreshold=0.02)
        assert normalized_settling_time(zeta) == pytest.approx(info["SettlingTime"], abs=1e-3)


@pytest.mark.parametrize("k_s", [6000.0, 3000.0])
@pytest.mark.parametrize("zeta", [1.0, 0.7])
def test_closed_loop_poles_are_the_designed_ones(k_s, zeta):
    design = _design(k_s, damping_ratio=zeta)
    closed = design.Phi_r - np.outer(design.Gamma_r, design.L_r)
    # characteristic polynomials (eigenvalues of repeated poles are ill-conditioned)
    assert np.allclose(np.poly(closed), np.poly(design.poles).real, rtol=0.0, atol=1e-12)
    wn = normalized_settling_time(zeta) / (T_S - DELAY * DT)
    s = wn * np.array([-zeta + 1j * np.sqrt(1 - zeta**2), -zeta - 1j * np.sqrt(1 - zeta**2)])
    assert np.allclose(np.sort_complex(design.poles[:2].astype(complex)), np.sort_complex(np.exp(s * DT)), atol=1e-14)
    assert np.all(design.poles[2:] == 0.0)
    assert design.L_1 == pytest.approx(design.L_r[0], rel=1e-12)  # unit static gain, integrating plant


def _limit_kalman_gain(Phi, C, Q, R):
    """K of eqs 29–31 at convergence: P_1 from the discrete algebraic Riccati equation."""
    P1 = sla.solve_discrete_are(Phi.T, C[:, None], Q, np.array([[R]]))
    return P1 @ C / (C @ P1 @ C + R)


def test_separation_estimator_and_feedback_poles():
    """Plant x_r and the AOB's x̂_a in one loop (eqs 20–28 with the limit Kalman gain): its
    poles are the designed ones and those of the estimator, (I − K C_a) Φ_a."""
    design = _design()
    Phi_r, G, C = design.Phi_r, design.Gamma_r, design.C_r
    Pa, Ca, La = design.Phi_a, design.C_a, design.L_a
    K = _limit_kalman_gain(Pa, Ca, design.Q, 1e-4)
    Phi_closed = Pa - np.outer(design.Gamma_a, La)
    Phi_closed[:-1, -1], Phi_closed[-1, -1] = 0.0, 1.0
    IKC = np.eye(6) - np.outer(K, Ca)
    A = np.block([
        [Phi_r, -np.outer(G, La)],
        [np.outer(K, C @ Phi_r), IKC @ Phi_closed - np.outer(K, C @ G) @ La[None, :]],
    ])
    expected = np.polymul(np.poly(design.poles).real, np.poly(IKC @ Pa))
    assert np.allclose(np.poly(A), expected, rtol=0.0, atol=1e-10)


# ---------------------------------------------------------------------------------------------
# the run-time loop (eqs 25–31) against a second implementation


def _reference_loop(design, y, f_d, *, input_error: bool):
    """The AOB written in the open-loop prediction form x̂⁻ = Φ x̂ + Γ u_{k−1} (equal to eq. 26
    with the applied input), the Joseph form of eq. 31 and statistics.variance for R_k."""
    n = design.n_states if input_error else design.n_states - 1
    Phi = design.Phi_a[:n, :n] if input_error else design.Phi_r
    Gam = design.Gamma_a[:n] if input_error else design.Gamma_r
    C = design.C_a[:n] if input_error else design.C_r
    L = design.L_a if input_error else design.L_r
    x = np.zeros(n)
    x[0] = y[0]
    P = design.P0[:n, :n].copy()
    u_prev, window, out = 0.0, [], []
    for yk, fdk in zip(y, f_d):
        window = (window + [yk])[-design.noise_window:]
        R = max(statistics.variance(window), design.noise_variance_min) if len(window) > 1 else design.noise_variance_min
        x = Phi @ x + Gam * u_prev
        P1 = Phi @ P @ Phi.T + design.Q[:n, :n]
        S = C @ P1 @ C + R
        K = P1 @ C / S
        x = x + K * (yk - C @ x)
        IKC = np.eye(n) - np.outer(K, C)
        P = IKC @ P1 @ IKC.T + R * np.outer(K, K)
        u = design.L_1 * fdk - L @ x
        rate = np.linalg.matrix_power(Phi, design.delay_steps)[1] @ x
        out.append(u - design.K_2 / design.k_s * rate)
        u_prev = u
    return np.array(out)


@pytest.mark.parametrize("cls, input_error", [(ActiveObserver, True), (StateFeedbackLoop, False)])
def test_loop_equals_reference_implementation(cls, input_error):
    design = _design()
    rng = np.random.default_rng(2)
    n = 400
    y = 5.0 + np.cumsum(rng.normal(scale=0.05, size=n))
    f_d = np.where(np.arange(n) < 100, 5.0, 15.0)
    loop = cls(design)
    loop.reset(y[0])
    ours = np.array([loop.command(yk, fdk) for yk, fdk in zip(y, f_d)])
    ref = _reference_loop(design, y, f_d, input_error=input_error)
    assert np.max(np.abs(ours - ref)) <= 1e-9 * np.max(np.abs(ref))


# ---------------------------------------------------------------------------------------------
# closed loop on the contact


@pytest.mark.parametrize("cls", [ActiveObserver, StateFeedbackLoop])
@pytest.mark.parametrize("k_s", [6000.0, 3000.0])
def test_step_settles_at_the_designed_time(cls, k_s):
    """The paper's step 5 → 15 N with an exact model: 2 % settling within 10 % of 0.23 s."""
    t_step = 0.1
    truth = ContactTruth(k_s, 5.0)
    t, f, _ = _run(cls(_design(k_s)), truth, lambda t: 5.0 if t < t_step else 15.0, 400)
    ts = _settling_time(t, f, t_step, 15.0, 10.0)
    assert ts == pytest.approx(T_S, rel=0.10)
    assert abs(f[-1] - 15.0) < 1e-6 * 15.0


def test_kalman_estimate_converges_with_exact_model():
    """Wrong initial estimate (the contact is moving at reset): x̂_a → the true state."""
    design = _design()
    truth = ContactTruth(6000.0, 8.0, theta_dot0=2e-3)  # ḟ(0) = 12 N/s, the loop believes 0
    loop = ActiveObserver(design)
    loop.reset(truth.force)
    u_hist, x0_err = [], None
    for k in range(1000):
        f_star = loop.command(truth.force, 10.0)
        u_hist.append(loop.internals["u"][0])
        if k == 0:
            x0_err = abs(loop.estimate[1] - truth.force_rate)
        if k < 999:
            truth.advance(f_star)
    x = loop.estimate
    true_state = np.array([truth.force, truth.force_rate, *u_hist[::-1][:DELAY], 0.0])
    assert x0_err > 5.0
    assert np.max(np.abs(x - true_state)) < 1e-8
    assert abs(truth.force - 10.0) < 1e-8


def _steady_state(design, *, input_error: bool, f_d: float, gain: float, bias: float, a_theta_over_k: float, R: float):
    """The fixed point of the linear loop with the limit Kalman gain: unknowns x̂, y with
    x̂ = (I − K C)(Φ x̂ + Γ u) + K y,  u = L_1 f_d − L x̂  (the estimator at rest), and the
    contact at rest, a_θ y/k + g (u − (K_2/k_s) e_ḟᵀΦ^d x̂) + b = 0."""
    n = design.n_states if input_error else design.n_states - 1
    Phi = design.Phi_a if input_error else design.Phi_r
    Gam = design.Gamma_a if input_error else design.Gamma_r
    C = design.C_a if input_error else design.C_r
    L = design.L_a if input_error else design.L_r
    K = _limit_kalman_gain(Phi, C, design.Q[:n, :n], R)
    IKC = np.eye(n) - np.outer(K, C)
    rate = design.predict_rate[:n]
    c = design.K_2 / design.k_s
    r = design.L_1 * f_d
    # x̂ − IKC Φ x̂ + IKC Γ L x̂ − K y = IKC Γ r
    A = np.zeros((n + 1, n + 1))
    rhs = np.zeros(n + 1)
    A[:n, :n] = np.eye(n) - IKC @ Phi + np.outer(IKC @ Gam, L)
    A[:n, n] = -K
    rhs[:n] = IKC @ Gam * r
    # g (r − L x̂ − c rate x̂) + a y + b = 0
    A[n, :n] = -gain * (L + c * rate)
    A[n, n] = a_theta_over_k
    rhs[n] = -gain * r - bias
    sol = np.linalg.solve(A, rhs)
    return sol[n]


CASES = {
    "stiffness 0.8": dict(k_true=0.8 * 6000.0),
    "stiffness 1.2": dict(k_true=1.2 * 6000.0),
    "input scale 0.8": dict(gain=0.8),
    "input scale 1.2": dict(gain=1.2),
}


@pytest.mark.parametrize("case", list(CASES))
def test_gain_error_steady_force_error_vanishes_for_both(case):
    """A pure gain error (k_s or the input scale, ±20 %): eq. 18's integrator already makes the
    steady error zero for plain state feedback as well (the closed-form fixed point gives 0:
    at rest u = 0, so the estimate is exact and L_r[0] f = L_1 f_d)."""
    kw = CASES[case]
    k_true, gain = kw.get("k_true", 6000.0), kw.get("gain", 1.0)
    design = _design()
    for cls, aug in ((ActiveObserver, True), (StateFeedbackLoop, False)):
        truth = ContactTruth(k_true, 5.0, gain=gain)
        _, f, _ = _run(cls(design), truth, lambda t: 15.0, 2000)
        closed_form = _steady_state(design, input_error=aug, f_d=15.0, gain=gain * k_true / 6000.0, bias=0.0,
                                    a_theta_over_k=0.0, R=design.noise_variance_min)
        assert closed_form == pytest.approx(15.0, rel=1e-12)
        assert abs(f[-1] - 15.0) < 1e-6 * 15.0


@pytest.mark.parametrize("bias", [0.05, -0.05])
def test_input_disturbance_aob_removes_the_error_state_feedback_does_not(bias):
    """A constant acceleration disturbance b [m/s²] on the contact coordinate: the AOB's p
    absorbs it; plain state feedback settles at the fixed point of its linear loop (closed
    form with the limit Kalman gain at the floor R), here 3.83 N off for b = 0.05 m/s²."""
    k = 6000.0
    design = _design(k)
    errors = {}
    for cls, aug in ((ActiveObserver, True), (StateFeedbackLoop, False)):
        truth = ContactTruth(k, 5.0, bias=bias)
        _, f, _ = _run(cls(design), truth, lambda t: 15.0, 2500)
        predicted = _steady_state(design, input_error=aug, f_d=15.0, gain=1.0, bias=bias,
                                  a_theta_over_k=0.0, R=design.noise_variance_min)
        assert f[-1] == pytest.approx(predicted, rel=1e-6), cls.__name__
        errors[cls.__name__] = f[-1] - 15.0
    assert abs(errors["ActiveObserver"]) < 1e-6 * 15.0
    assert abs(errors["StateFeedbackLoop"]) > 1.0  # N
    assert np.sign(errors["StateFeedbackLoop"]) == np.sign(bias)


def test_large_disturbance_state_feedback_runs_away_with_the_sample_variance():
    """b = 0.5 m/s²: with R_k the sample variance of the raw forces, the drifting force raises
    R_k, the estimator leans on its biased model and plain state feedback runs away; with the
    first-difference variance (blind to the drift) it settles at the linear loop's fixed
    point (53.3 N for 15 N). The AOB holds 15 N with both."""
    k, bias = 6000.0, 0.5
    outcomes = {}
    for source in ("samples", "differences"):
        design = _design(k, noise_variance_from=source)
        for cls, _aug in ((ActiveObserver, True), (StateFeedbackLoop, False)):
            _, f, _ = _run(cls(design), ContactTruth(k, 5.0, bias=bias), lambda t: 15.0, 2500)
            outcomes[source, cls.__name__] = f[-1]
    predicted = _steady_state(_design(k), input_error=False, f_d=15.0, gain=1.0, bias=bias, a_theta_over_k=0.0,
                              R=1e-6)
    assert abs(outcomes["samples", "StateFeedbackLoop"] - 15.0) > 1000.0
    assert outcomes["differences", "StateFeedbackLoop"] == pytest.approx(predicted, rel=1e-6)
    for source in ("samples", "differences"):
        assert abs(outcomes[source, "ActiveObserver"] - 15.0) < 1e-6 * 15.0


def test_stiffness_mismatch_the_sample_variance_sustains_an_oscillation_the_differences_do_not():
    """Contact 1.5 times stiffer than the design's 6000 N/m, 0.05 N noise, a 5 → 15 N step.
    With R_k from first differences the AOB settles at the designed 0.23 s (within 10 %).
    With the sample variance it never settles: the loop's larger gain starts an oscillation,
    the window counts the oscillation as noise (R_k ~ 1 N², σ² = 0.0025 N²), the Kalman gain
    falls, the estimator stops correcting its wrong model and the oscillation is sustained."""
    k_design, k_true = 6000.0, 9000.0
    noise = np.random.default_rng(3).normal(scale=0.05, size=2500)
    t_step = 0.1
    out = {}
    for source in ("samples", "differences"):
        loop = ActiveObserver(_design(k_design, noise_variance_from=source))
        t, f, _ = _run(loop, ContactTruth(k_true, 5.0), lambda tt: 15.0 if tt >= t_step else 5.0, 2500, noise=noise)
        out[source] = (t, f, loop.noise_variance)
    t, f, R = out["differences"]
    assert abs(_settling_time(t, f, t_step, 15.0, 10.0) - T_S) <= 0.1 * T_S
    assert R < 0.01
    t, f, R = out["samples"]
    late = t >= t[-1] - 1.0
    assert np.max(np.abs(f[late] - 15.0)) > 1.0 and R > 0.1


# ---------------------------------------------------------------------------------------------
# measurement-noise variance


def test_noise_variance_is_the_sample_variance_of_the_window_and_converges():
    design = _design()
    sigma = 0.08
    y = 10.0 + np.random.default_rng(3).normal(scale=sigma, size=6000)
    loop = ActiveObserver(design)
    loop.reset(y[0])
    R = np.empty(y.size)
    for k, yk in enumerate(y):
        loop.command(yk, 10.0)  # open loop: the measurements do not depend on the commands
        R[k] = loop.noise_variance
        if k >= 1:
            expected = max(statistics.variance(y[max(0, k - 49): k + 1]), design.noise_variance_min)
            assert R[k] == pytest.approx(expected, rel=1e-12)
    assert R[0] == design.noise_variance_min
    assert np.mean(R[50:]) == pytest.approx(sigma**2, rel=0.05)


def test_difference_noise_variance_converges_and_ignores_a_slow_ramp():
    design = _design(noise_variance_from="differences")
    sigma = 0.08
    k = np.arange(6000)
    y = 10.0 + 20.0 * DT * k + np.random.default_rng(5).normal(scale=sigma, size=k.size)  # a 20 N/s ramp
    loop = ActiveObserver(design)
    loop.reset(y[0])
    R = np.empty(y.size)
    for i, yi in enumerate(y):
        loop.command(yi, 10.0)
        R[i] = loop.noise_variance
    w = y[-50:]
    assert R[-1] == pytest.approx(0.5 * np.mean(np.diff(w) ** 2), rel=1e-12)
    # E[(Δy)²]/2 = σ² + (ḟ dt)²/2 for white noise on a ramp of rate ḟ; the sample variance of
    # the window would add the ramp's own spread, (ḟ dt)² (N² − 1)/12 = 3.4e-3 N²
    assert np.mean(R[50:]) == pytest.approx(sigma**2 + 0.5 * (20.0 * DT) ** 2, rel=0.05)
    assert np.var(w, ddof=1) > 1.3 * sigma**2


def test_noise_variance_floor_on_constant_force():
    design = _design(noise_variance_min=1e-5)
    loop = ActiveObserver(design)
    loop.reset(3.0)
    for _ in range(60):
        loop.command(3.0, 3.0)
    assert loop.noise_variance == 1e-5


def test_closed_loop_with_noise_estimate_is_better_than_measurement():
    design = _design()
    sigma = 0.1
    noise = np.random.default_rng(4).normal(scale=sigma, size=3000)
    truth = ContactTruth(6000.0, 10.0)
    _, f, f_hat = _run(ActiveObserver(design), truth, lambda t: 10.0, 3000, noise=noise)
    est_err = np.std(f_hat[500:] - f[500:])
    assert est_err < 0.7 * sigma
    assert np.all(np.isfinite(f)) and abs(np.mean(f[500:]) - 10.0) < 0.05


# ---------------------------------------------------------------------------------------------
# interface and validation


def test_internals_and_reset_reproducibility():
    design = _design()
    loop = ActiveObserver(design)
    runs = []
    for _ in range(2):
        truth = ContactTruth(6000.0, 5.0)
        _, f, _ = _run(loop, truth, lambda t: 12.0, 200)
        runs.append(f)
    assert np.array_equal(runs[0], runs[1])
    assert set(loop.internals) == {"x_hat", "f_hat", "p_hat", "noise_variance", "u"}
    assert loop.internals["x_hat"].shape == (6,)
    assert set(StateFeedbackLoop(design).internals) == {"x_hat", "f_hat", "noise_variance", "u"}


def test_non_finite_measurement_raises():
    loop = ActiveObserver(_design())
    loop.reset(1.0)
    with pytest.raises(ControllerError, match="non-finite"):
        loop.command(float("nan"), 1.0)
    with pytest.raises(ConfigError, match="f_measured"):
        loop.reset(float("inf"))


BAD = [
    ("k_s", dict(k_s=0.0)),
    ("K_2", dict(K_2=-1.0)),
    ("K_2", dict(K_2=600.0)),
    ("dt", dict(dt=0.0)),
    ("delay_steps", dict(delay_steps=-1)),
    ("delay_steps", dict(delay_steps=2.5)),
    ("delay_steps", dict(delay_steps=True)),
    ("settling_time", dict(settling_time=0.01)),
    ("settling_time", dict(settling_time=-1.0)),
    ("damping_ratio", dict(damping_ratio=1.5)),
    ("damping_ratio", dict(damping_ratio=0.0)),
    ("Q", dict(Q=-1e-3)),
    ("Q", dict(Q=np.eye(5))),
    ("P0", dict(P0=np.triu(np.ones((6, 6))))),
    ("noise_window", dict(noise_window=1)),
    ("noise_window", dict(noise_window=50.0)),
    ("noise_variance_min", dict(noise_variance_min=0.0)),
    ("noise_variance_from", dict(noise_variance_from="innovations")),
]


@pytest.mark.parametrize("field, kw", BAD, ids=[f"{f}-{i}" for i, (f, _) in enumerate(BAD)])
def test_bad_design_arguments_raise_config_error_naming_the_field(field, kw):
    with pytest.raises(ConfigError, match=rf"^{field}:"):
        _design(**kw)


def test_bad_loop_argument():
    with pytest.raises(ConfigError, match="^design:"):
        ActiveObserver({"k_s": 6000.0})
    with pytest.raises(ConfigError, match="^settling_time:"):
        settling_poles(0.005, DT, DELAY)


@pytest.mark.parametrize("source", ["samples", "differences"])
def test_the_sliding_noise_variance_equals_the_window_formula_over_a_long_run(source):
    """R_k updated in O(1) equals the direct formula on the last 50 samples at every step of
    a long seeded run about 15 N (σ = 0.05 N, with steps), to 1e-9 relative."""
    from forcecontrol.control.observers import _WindowVariance

    rng = np.random.default_rng(11)
    y = 15.0 + 0.05 * rng.standard_normal(3000) + np.repeat([0.0, 10.0, -3.0], 1000)
    w = _WindowVariance(50, source)
    for k, yk in enumerate(y):
        got = w.push(float(yk))
        window = y[max(0, k - 49): k + 1]
        if window.size < 2:
            assert got is None
            continue
        want = np.var(window, ddof=1) if source == "samples" else 0.5 * np.mean(np.diff(window) ** 2)
        assert got == pytest.approx(want, rel=1e-9), k

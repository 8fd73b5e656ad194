"""The Kalman force loops as linear systems (analysis.linear_models.force_loop_open_loop)
against the loops as they run (control.observers.ActiveObserver and StateFeedbackLoop): the
open loop's pulse response, the stability boundary and the margins."""

from __future__ import annotations

from collections import deque

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from forcecontrol.analysis.linear_models import force_loop_open_loop, loop_margins
from forcecontrol.control.observers import ActiveObserver, ActiveObserverDesign, StateFeedbackLoop

DT, DELAY, K_S, R = 0.002, 3, 6000.0, 0.05 ** 2


def _design() -> ActiveObserverDesign:
    # the noise-variance floor at R: with forces far smaller than the noise, R_k = R exactly
    return ActiveObserverDesign(K_S, 20.0, DT, DELAY, 0.23, Q=1e-3, P0=1e-3, noise_variance_min=R,
                                noise_variance_from="differences")


class Contact:
    """ϑ̈ = a f*(t − d dt) held over each period, f = k ϑ, integrated exactly (a: the
    acceleration the robot realises per unit of f*, 1 with an exact model)."""

    def __init__(self, k: float, a: float = 1.0) -> None:
        self.k, self.a, self.theta, self.theta_dot = k, a, 0.0, 0.0
        self.queue = deque([0.0] * DELAY)

    @property
    def force(self) -> float:
        return self.k * self.theta

    def advance(self, f_star: float) -> None:
        self.queue.append(f_star)
        a = self.a * self.queue.popleft()
        self.theta += DT * self.theta_dot + 0.5 * DT * DT * a
        self.theta_dot += DT * a


def _converged_loop(cls=ActiveObserver):
    """The loop at rest until its Kalman gain has converged (P from P0 to the Riccati limit)."""
    loop = cls(_design())
    loop.reset(0.0)
    for _ in range(3000):
        loop.command(0.0, 0.0)
    return loop


@pytest.mark.parametrize("cls", [ActiveObserver, StateFeedbackLoop])
def test_the_kalman_gain_converges_to_the_riccati_limit(cls):
    loop = _converged_loop(cls)
    A, B, _, _ = loop.limit_compensator(R)
    np.testing.assert_allclose(loop._K, B.ravel(), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("cls", [ActiveObserver, StateFeedbackLoop])
@pytest.mark.parametrize("stiffness_factor, acceleration_gain", [(1.0, 1.0), (1.5, 1.0), (1.5, 1.031)])
def test_open_loop_pulse_response_equals_the_loop_as_it_runs(stiffness_factor, acceleration_gain, cls):
    """Break the running loop at the plant input: a pulse ε of f* into the contact, its force
    into the loop's command, and −(its output)/ε is L's pulse response (on a robot that
    realises a f*, with the model's a)."""
    k = K_S * stiffness_factor
    loop, plant = _converged_loop(cls), Contact(k, acceleration_gain)
    eps, n = 1e-6, 400
    measured = np.empty(n)
    for i in range(n):
        measured[i] = -loop.command(plant.force, 0.0) / eps
        plant.advance(eps if i == 0 else 0.0)
    L = force_loop_open_loop(cls(loop.design), k, R, acceleration_gain)
    A, B, C, D = (np.asarray(m) for m in (L.A, L.B, L.C, L.D))
    x, model = np.zeros(A.shape[0]), np.empty(n)
    for i in range(n):
        u = 1.0 if i == 0 else 0.0
        model[i] = float((C @ x)[0] + D[0, 0] * u)
        x = A @ x + B[:, 0] * u
    np.testing.assert_allclose(measured, model, rtol=1e-6, atol=1e-9 * np.max(np.abs(model)))
    assert np.max(np.abs(model)) > 0.0


def _growth(k: float, samples: int = 4000) -> float:
    """|f| over the last 200 samples against the first 200 after a small perturbation of the
    running closed loop on a contact of stiffness k."""
    loop, plant = _converged_loop(), Contact(k)
    plant.theta = 1e-6 / k
    f = np.empty(samples)
    for i in range(f.size):
        f[i] = plant.force
        plant.advance(loop.command(plant.force, 0.0))
    return np.max(np.abs(f[-200:])) / np.max(np.abs(f[:200]))


def test_the_gain_margin_is_the_running_loops_stability_boundary():
    """At the scenario's 1.5 × stiffer contact the gain margins g_low < 1 < g say the loop is
    stable for stiffnesses between 1.5 g_low and 1.5 g times the design's: the running loop
    decays 3 % inside either bound and grows 3 % outside it."""
    k_true = 1.5 * K_S
    m = loop_margins(force_loop_open_loop(ActiveObserver(_design()), k_true, R))
    assert m.stable and 1.0 < m.gain_margin < 2.0
    assert _growth(0.97 * m.gain_margin * k_true) < 1e-2
    assert _growth(1.03 * m.gain_margin * k_true) > 1e2
    # conditionally stable: a softer contact destabilises it too
    assert 0.0 < m.gain_reduction_margin < 1.0
    # (the critical mode grows or decays slowly there: 40 s of the running loop)
    assert _growth(0.97 * m.gain_reduction_margin * k_true, 20000) > 1e2
    assert _growth(1.03 * m.gain_reduction_margin * k_true, 20000) < 1e-2
    # and the margins are where a closed-loop pole of g L reaches the unit circle
    L = force_loop_open_loop(ActiveObserver(_design()), k_true, R)
    radius = lambda g: np.max(np.abs(ct.poles(ct.feedback(g * L, 1))))  # noqa: E731
    assert radius(m.gain_margin * (1 - 1e-3)) < 1.0 < radius(m.gain_margin * (1 + 1e-3))
    assert radius(m.gain_reduction_margin * (1 + 1e-3)) < 1.0 < radius(m.gain_reduction_margin * (1 - 1e-3))


def test_the_phase_margin_is_read_at_the_gain_crossover():
    L = force_loop_open_loop(ActiveObserver(_design()), 1.5 * K_S, R)
    m = loop_margins(L)
    mag = lambda w: abs(complex(L(np.exp(1j * w * DT)))) - 1.0  # noqa: E731
    w_c = brentq(mag, 0.5 * m.gain_crossover_rad_per_s, 1.5 * m.gain_crossover_rad_per_s, xtol=1e-10)
    assert m.gain_crossover_rad_per_s == pytest.approx(w_c, rel=1e-4)
    pm = np.degrees(np.angle(complex(L(np.exp(1j * w_c * DT))))) + 180.0
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-2)
    assert 0.0 < m.phase_margin_deg < 45.0  # the estimator takes most of state feedback's 87°

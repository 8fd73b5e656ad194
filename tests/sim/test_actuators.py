"""Actuators: saturation, rate limit per control step, delay, first-order lag, torque scale."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.sim.actuators import Actuators, ActuatorSpec

EPS = np.finfo(float).eps
MODEL = np.array([10.0, 20.0, 5.0])


def act(dt: float = 1e-3, **kw) -> Actuators:
    return Actuators(ActuatorSpec(**kw), 3, MODEL, dt)


def test_saturation_model_limits() -> None:
    a = act()
    a.command(np.array([100.0, -100.0, 3.0]))
    assert np.array_equal(a.advance(1e-4), [10.0, -20.0, 3.0])


def test_saturation_explicit_and_none() -> None:
    a = act(tau_limits=[1.0, 2.0, np.inf])
    a.command(np.array([-5.0, 5.0, 1e9]))
    assert np.array_equal(a.advance(1e-4), [-1.0, 2.0, 1e9])
    a = act(tau_limits=4.0)  # scalar broadcasts
    a.command(np.array([-5.0, 5.0, 3.0]))
    assert np.array_equal(a.advance(1e-4), [-4.0, 4.0, 3.0])
    a = act(tau_limits=None)
    a.command(np.array([-1e6, 1e6, 0.0]))
    assert np.array_equal(a.advance(1e-4), [-1e6, 1e6, 0.0])


def test_rate_limit_per_control_step() -> None:
    dt, rate = 2e-3, np.array([50.0, 100.0, 1000.0])  # max change per step: 0.1, 0.2, 2 N m
    a = act(dt=dt, tau_limits=None, rate_limit=rate)
    cmd = np.array([1.0, -1.0, 3.0])
    outs = []
    for _ in range(12):
        a.command(cmd)
        outs.append(a.advance(dt).copy())
    outs = np.array(outs)
    k = np.arange(1, 13)[:, None]
    expect = np.sign(cmd) * np.minimum(k * rate * dt, np.abs(cmd))
    assert outs == pytest.approx(expect, abs=1e-12)
    # step-to-step changes never exceed rate·dt
    assert np.all(np.abs(np.diff(np.vstack([np.zeros(3), outs]), axis=0)) <= rate * dt * (1 + 1e-12))
    # a reversal is also rate-limited
    a.command(-cmd)
    assert a.advance(dt) == pytest.approx(cmd - np.sign(cmd) * rate * dt, abs=1e-12)


def test_rate_limit_then_saturation() -> None:
    a = act(dt=0.01, tau_limits=[0.25, 20.0, 5.0], rate_limit=10.0)  # 0.1 per step
    for k in range(1, 6):
        a.command(np.array([1.0, 1.0, 1.0]))
        out = a.advance(0.01)
        assert out[0] == pytest.approx(min(0.1 * k, 0.25), abs=1e-12)
        assert out[1] == pytest.approx(min(0.1 * k, 1.0), abs=1e-12)


@pytest.mark.parametrize("d", [0, 1, 4])
def test_delay_in_control_samples(d: int) -> None:
    a = act(tau_limits=None, delay_samples=d)
    cmds = [np.array([k + 1.0, -(k + 1.0), 0.5 * k]) for k in range(10)]
    for k, c in enumerate(cmds):
        a.command(c)
        assert np.array_equal(a.advance(1e-4), cmds[max(k - d, 0)])


@pytest.mark.parametrize("T", [0.005, 0.05])
def test_first_order_lag_step_response(T: float) -> None:
    a = act(tau_limits=None, lag_time_constant=T)
    target = np.array([2.0, -1.0, 0.5])
    a.command(target)
    rng = np.random.default_rng(0)
    t = 0.0
    for k in range(300):
        # any sequence of physics steps: the exact solution depends only on elapsed time; the
        # torque held over a step is the exact solution's mean over it
        h = rng.uniform(1e-5, 5e-4)
        held = a.advance(h)
        mean = target * (1.0 - (T / h) * (math.exp(-t / T) - math.exp(-(t + h) / T)))  # (1/h) ∫ over the step
        t += h
        assert a.applied == pytest.approx(target * (1 - math.exp(-t / T)), abs=(k + 10) * 4 * EPS * 2.0)
        assert held == pytest.approx(mean, rel=1e-9, abs=(k + 10) * 4 * EPS * 2.0)
    # a second command starts from the current value
    y0 = a.applied.copy()
    a.command(np.zeros(3))
    held = a.advance(T)
    assert a.applied == pytest.approx(y0 * math.exp(-1.0), rel=1e-12)
    assert held == pytest.approx(y0 * (1.0 - math.exp(-1.0)), rel=1e-12)  # the mean of y0 e^(−s/T) over [0, T]


def test_torque_scale_applies_before_the_limits() -> None:
    """The joint delivers s τ; the limits are those of the delivered torque."""
    a = act(torque_scale=[0.8, 1.2, 2.0])
    a.command(np.array([5.0, 10.0, 4.0]))
    np.testing.assert_allclose(a.advance(1e-4), [4.0, 12.0, 5.0], rtol=0, atol=1e-15)


def test_reset_sets_initial_torque() -> None:
    a = act(tau_limits=None, lag_time_constant=0.01, delay_samples=2)
    a.command(np.ones(3))
    a.advance(0.1)
    tau0 = np.array([0.5, -0.5, 1.5])
    a.reset(tau0)
    assert np.array_equal(a.advance(0.0), tau0)
    a.reset()
    assert np.array_equal(a.advance(0.01), np.zeros(3))


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(tau_limits=[1.0, 0.0, 1.0]), "actuators.tau_limits"),
        (dict(tau_limits=[1.0, 2.0]), "actuators.tau_limits"),
        (dict(rate_limit=-1.0), "actuators.rate_limit"),
        (dict(lag_time_constant=-0.1), "actuators.lag_time_constant"),
        (dict(delay_samples=-1), "actuators.delay_samples"),
        (dict(delay_samples=0.5), "actuators.delay_samples"),
        (dict(torque_scale=0.0), "actuators.torque_scale"),
        (dict(torque_scale=[1.0, -1.0, 1.0]), "actuators.torque_scale"),
    ],
)
def test_bad_parameters_raise(kw, field) -> None:
    with pytest.raises(ConfigError, match=field):
        act(**kw)


@pytest.mark.parametrize("scale", [1.0, (0.9, 1.0, 1.1)])
def test_saturation_is_np_clip_of_the_scaled_command_to_the_bit(scale):
    """The saturated target is np.clip(s τ, −τ_max, τ_max) bit for bit, zeros' signs and a
    NaN (which the controller refuses before it gets here) passed through."""
    a = act(torque_scale=scale)
    s = np.broadcast_to(np.asarray(scale, dtype=float), 3)
    for tau in ([12.0, -25.0, 4.0], [-0.0, 0.0, -5.0000001], [3.0, np.nan, -1e300]):
        a.command(np.array(tau))
        want = np.clip(s * np.array(tau), -MODEL, MODEL)
        assert np.array_equal(a.target, want, equal_nan=True)
        assert np.array_equal(np.signbit(a.target), np.signbit(want))


@pytest.mark.parametrize("substeps", [1, 2, 8])
def test_a_lagged_torque_delivers_its_exact_impulse_whatever_the_physics_step(substeps: int) -> None:
    """A free 2 kg axis pushed by a 1 N step through a 2 ms lag: its velocity at every control
    instant is the exact (1/m)(t − T(1 − e^(−t/T))) to round-off, at 1, 2 or 8 physics steps a
    period (the torque held over each is the lag's mean over it). Holding the step's end value
    put the torque half a step early: 2.7 % too fast at one step, 1.4 % at two."""
    from forcecontrol.control import Reference
    from forcecontrol.control.base import Controller
    from forcecontrol.robots import LinearAxis
    from forcecontrol.sim import Plant, SimulationSetup, simulate

    class Push(Controller):
        def compute(self, t, obs, ref):
            return np.array([1.0])

    m, T = 2.0, 2e-3
    setup = SimulationSetup(plant=Plant(LinearAxis(m, 0.0, axis=(1.0, 0.0, 0.0))),
                            controller=Push(LinearAxis(m, 0.0, axis=(1.0, 0.0, 0.0))), reference=lambda t: Reference(),
                            q0=[0.0], duration=0.02, control_rate_hz=1000.0, integrator="semi-implicit-euler",
                            substeps=substeps, actuators=ActuatorSpec(lag_time_constant=T, tau_limits=None))
    r = simulate(setup)
    v_exact = (r.t - T * (1.0 - np.exp(-r.t / T))) / m
    np.testing.assert_allclose(r["qd"][:, 0], v_exact, rtol=1e-12, atol=1e-15)

"""Sensors: frame conversion, bias, delay, low-pass, saturation, noise, encoders.

Truth: explicit rotations written by hand (90° about z), the exact step response of a
first-order filter, and sampling statistics of Gaussian noise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from forcecontrol.errors import ConfigError
from forcecontrol.sim.sensors import (
    Accelerometer,
    AccelerometerSpec,
    Encoders,
    EncoderSpec,
    ForceSensor,
    ForceSensorSpec,
    reading_from_wrench,
    wrench_from_reading,
)
from forcecontrol.sim.signal import DelayLine, LowPass

EPS = np.finfo(float).eps
# R_WS for S rotated by +90° about z: S's x axis is W's y axis, S's y axis is W's −x axis
RZ90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def rotations(seed: int, n: int) -> np.ndarray:
    return Rotation.random(n, random_state=np.random.default_rng(seed)).as_matrix()


def sensor(dt: float = 1e-3, seed: int = 0, **kw) -> ForceSensor:
    return ForceSensor(ForceSensorSpec(name="ft", frame="tool", **kw), dt, np.random.default_rng(seed))


def test_reading_by_hand() -> None:
    # robot pushes +x_W (1 N) with a +z_W moment (2 N m); the sensor feels −h = −x_W,
    # and x_W = −y_S (S is turned +90° about z), so the reading is +1 N along y_S
    h = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 2.0])
    r = reading_from_wrench(h, RZ90)
    assert r == pytest.approx([0.0, 1.0, 0.0, 0.0, 0.0, -2.0], abs=1e-15)
    assert wrench_from_reading(r, RZ90) == pytest.approx(h, abs=1e-15)


def test_reading_and_wrench_are_inverse_for_random_rotations() -> None:
    rng = np.random.default_rng(1)
    for R in rotations(2, 50):
        h = rng.normal(size=6) * 10
        r = reading_from_wrench(h, R)
        # −Rᵀ h per 3-block; norms preserved
        assert np.linalg.norm(r[:3]) == pytest.approx(np.linalg.norm(h[:3]), rel=1e-14)
        assert r[:3] == pytest.approx(-np.linalg.solve(R, h[:3]), abs=1e-12)
        assert wrench_from_reading(r, R) == pytest.approx(h, abs=1e-13 * np.linalg.norm(h))
        assert reading_from_wrench(wrench_from_reading(h, R), R) == pytest.approx(h, abs=1e-13 * np.linalg.norm(h))


def test_noiseless_sensor_returns_true_wrench_for_any_rotation() -> None:
    rng = np.random.default_rng(3)
    fs = sensor()
    for R in rotations(4, 50):
        h = rng.normal(size=6) * 50
        # R Rᵀ h: rounding only, a few eps of |h|
        assert fs.measure(h, R) == pytest.approx(h, abs=8 * EPS * np.linalg.norm(h))


def test_bias_is_in_sensor_frame() -> None:
    bias = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    fs = sensor(bias=bias)
    # the reading gains +bias in S; the reported h = −R_WS (reading) changes by −R_WS bias
    m = fs.measure(np.zeros(6), RZ90)
    assert m == pytest.approx([2.0, -1.0, -3.0, 0.2, -0.1, -0.3], abs=1e-15)
    for R in rotations(5, 10):
        h = np.arange(6.0)
        m = fs.measure(h, R)
        assert m[:3] == pytest.approx(h[:3] - R @ bias[:3], abs=1e-12)
        assert m[3:] == pytest.approx(h[3:] - R @ bias[3:], abs=1e-12)


@pytest.mark.parametrize("d", [0, 1, 3, 7])
def test_delay_by_exactly_d_samples(d: int) -> None:
    fs = sensor(delay_samples=d)
    R = rotations(6, 1)[0]
    inputs = [np.full(6, float(k + 1)) * np.array([1, -2, 3, -4, 5, -6]) for k in range(20)]
    outs = [fs.measure(h, R) for h in inputs]
    for k, out in enumerate(outs):
        expect = inputs[max(k - d, 0)]  # before d samples the first sample is repeated
        assert out == pytest.approx(expect, abs=1e-12 * np.linalg.norm(expect))
    # after reset the line refills with the next first sample
    fs.reset()
    assert fs.measure(inputs[5], R) == pytest.approx(inputs[5], abs=1e-12 * np.linalg.norm(inputs[5]))


@pytest.mark.parametrize("fc, dt", [(5.0, 1e-3), (50.0, 2e-3), (0.3, 0.01)])
def test_lowpass_step_response_is_exact_exponential(fc: float, dt: float) -> None:
    fs = sensor(dt=dt, cutoff_hz=fc)
    R = rotations(7, 1)[0]
    h1 = np.array([3.0, -1.0, 2.0, 0.5, -0.25, 0.1])
    assert fs.measure(np.zeros(6), R) == pytest.approx(np.zeros(6), abs=0)  # k = 0: at rest
    for k in range(1, 400):
        y = fs.measure(h1, R)
        gain = 1.0 - math.exp(-2 * math.pi * fc * k * dt)  # continuous step response at t = k dt
        # the recursion accumulates ~k rounding errors of |h|
        assert y == pytest.approx(gain * h1, abs=(k + 10) * 4 * EPS * np.linalg.norm(h1)), k


def test_lowpass_block_directly() -> None:
    lp = LowPass(10.0, 1e-3, "f")
    assert lp.alpha == pytest.approx(1 - math.exp(-2 * math.pi * 10.0 * 1e-3), rel=1e-15)
    assert lp(np.array([2.0]))[0] == 2.0  # starts at the first sample (no start-up transient)
    y = lp(np.array([0.0]))[0]
    assert y == pytest.approx(2.0 * math.exp(-2 * math.pi * 10.0 * 1e-3), rel=1e-14)
    assert LowPass(None, 1e-3, "f")(np.array([5.0]))[0] == 5.0
    with pytest.raises(ConfigError, match="lp.cut"):
        LowPass(0.0, 1e-3, "lp.cut")


def test_delay_line_validation() -> None:
    with pytest.raises(ConfigError, match="x.delay"):
        DelayLine(-1, "x.delay")
    with pytest.raises(ConfigError, match="x.delay"):
        DelayLine(1.5, "x.delay")


def test_saturation_clips_in_sensor_frame() -> None:
    sat = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    fs = sensor(saturation=sat)
    # h = 100 N along x_W: reading = −Rᵀ h = +100 along y_S → clipped to 2 (the y_S range,
    # not the x range 1) → h = −R (0, 2, 0) = 2 along x_W
    m = fs.measure(np.array([100.0, 0, 0, 0, 0, 0]), RZ90)
    assert m == pytest.approx([2.0, 0, 0, 0, 0, 0], abs=1e-15)
    m = fs.measure(np.array([0.0, -100.0, 0, 0, 0, 50.0]), RZ90)
    # Rᵀ(0, −100, 0) = (−100, 0, 0), so the reading is (100, 0, 0) → clipped to the x_S
    # range 1 → h = −R(1, 0, 0) = (0, −1, 0); moment: reading −50 about z → −6 → h_z = 6
    assert m == pytest.approx([0.0, -1.0, 0, 0, 0, 6.0], abs=1e-15)
    # random rotations: the clipped reading never exceeds the ranges in S
    rng = np.random.default_rng(8)
    for R in rotations(9, 30):
        h = rng.normal(size=6) * 20
        r = reading_from_wrench(fs.measure(h, R), R)
        assert np.all(np.abs(r) <= sat * (1 + 1e-12))
        expect = np.clip(reading_from_wrench(h, R), -sat, sat)
        assert r == pytest.approx(expect, abs=1e-12 * 20 * 6)


def test_noise_std_in_sensor_frame_and_reproducible() -> None:
    std = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    R = rotations(10, 1)[0]
    h = np.array([10.0, -5.0, 3.0, 1.0, 0.5, -0.5])
    N = 20000
    fs = sensor(seed=42, noise_std=std)
    r_true = reading_from_wrench(h, R)
    noise_S = np.array([reading_from_wrench(fs.measure(h, R), R) - r_true for _ in range(N)])
    # sample std of N Gaussian draws: s/σ − 1 has std ≈ 1/sqrt(2(N−1)) = 0.005; allow 5 of those
    ratio = noise_S.std(axis=0, ddof=1) / std
    assert np.all(np.abs(ratio - 1) < 5 / math.sqrt(2 * (N - 1))), ratio
    # mean: std σ/√N; allow 5 of those
    assert np.all(np.abs(noise_S.mean(axis=0)) < 5 * std / math.sqrt(N))
    # channels independent in S: correlation ~ N(0, 1/√N)
    corr = np.corrcoef(noise_S.T)
    assert np.all(np.abs(corr - np.eye(6)) < 5 / math.sqrt(N))
    # the same seed gives the same sequence; another seed another one
    a, b, c = sensor(seed=7, noise_std=std), sensor(seed=7, noise_std=std), sensor(seed=8, noise_std=std)
    sa = [a.measure(h, R) for _ in range(5)]
    sb = [b.measure(h, R) for _ in range(5)]
    sc = [c.measure(h, R) for _ in range(5)]
    assert all(np.array_equal(x, y) for x, y in zip(sa, sb))
    assert not any(np.allclose(x, y) for x, y in zip(sa, sc))


def test_force_sensor_validation() -> None:
    with pytest.raises(ConfigError, match="sensors.ft.noise_std"):
        sensor(noise_std=-1.0)
    with pytest.raises(ConfigError, match="sensors.ft.saturation"):
        sensor(saturation=0.0)
    with pytest.raises(ConfigError, match="sensors.ft.delay_samples"):
        sensor(delay_samples=-2)
    with pytest.raises(ConfigError, match="sensors.ft.cutoff_hz"):
        sensor(cutoff_hz=-5.0)
    with pytest.raises(ConfigError, match="sensors.ft.bias"):
        sensor(bias=[1.0, 2.0])


def test_encoder_quantization() -> None:
    res = 2 * math.pi / 4096
    enc = Encoders(EncoderSpec(resolution_rad=res), np.random.default_rng(0))
    rng = np.random.default_rng(12)
    for _ in range(50):
        q = rng.uniform(-3, 3, 7)
        qd = rng.normal(size=7)
        qm, qdm = enc.measure(q, qd)
        steps = qm / res
        assert np.all(np.abs(steps - np.round(steps)) < 1e-9)  # on the grid
        assert np.all(np.abs(qm - q) <= res / 2 * (1 + 1e-9))  # nearest grid point
        assert np.array_equal(qdm, qd)  # velocity untouched without velocity noise
    # values exactly on the grid are returned unchanged; just below half a step rounds down
    q = np.array([0.0, 5 * res, -3 * res, 0.49 * res, 0.51 * res])
    qm, _ = enc.measure(q, np.zeros(5))
    assert qm == pytest.approx([0.0, 5 * res, -3 * res, 0.0, res], abs=1e-15)


def test_encoder_noise_std() -> None:
    enc = Encoders(EncoderSpec(noise_std_rad=1e-3, velocity_noise_std=0.02), np.random.default_rng(9))
    q, qd = np.zeros(4), np.ones(4)
    draws = [enc.measure(q, qd) for _ in range(5000)]
    eq = np.array([d[0] for d in draws]).ravel()
    ev = np.array([d[1] for d in draws]).ravel() - 1.0
    n = eq.size
    assert abs(eq.std(ddof=1) / 1e-3 - 1) < 5 / math.sqrt(2 * (n - 1))
    assert abs(ev.std(ddof=1) / 0.02 - 1) < 5 / math.sqrt(2 * (n - 1))
    with pytest.raises(ConfigError, match="encoders.resolution_rad"):
        EncoderSpec(resolution_rad=-1.0)


def test_accelerometer_delay_and_noise() -> None:
    acc = Accelerometer(AccelerometerSpec("imu", "tool", delay_samples=2), 1e-3, np.random.default_rng(0))
    seq = [np.array([k, -k, 2 * k], float) for k in range(6)]
    out = [acc.measure(a) for a in seq]
    for k, o in enumerate(out):
        assert np.array_equal(o, seq[max(k - 2, 0)])
    acc = Accelerometer(AccelerometerSpec("imu", "tool", noise_std=0.5), 1e-3, np.random.default_rng(1))
    e = np.array([acc.measure(np.zeros(3)) for _ in range(10000)]).ravel()
    assert abs(e.std(ddof=1) / 0.5 - 1) < 5 / math.sqrt(2 * (e.size - 1))


def test_conversions_are_the_per_block_products_negated_to_the_bit() -> None:
    """reading_from_wrench is −(Rᵀ f), −(Rᵀ m) and wrench_from_reading −(R f), −(R m),
    block by block, bit for bit (zeros' signs included)."""
    rng = np.random.default_rng(4)
    for R in rotations(5, 200):
        h = rng.normal(size=6) * rng.choice([1e-3, 1.0, 1e3])
        h[rng.random(6) < 0.3] = rng.choice([0.0, -0.0])
        for got, want in ((reading_from_wrench(h, R), np.concatenate((-(R.T @ h[:3]), -(R.T @ h[3:])))),
                          (wrench_from_reading(h, R), np.concatenate((-(R @ h[:3]), -(R @ h[3:]))))):
            assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))


def test_noise_is_one_draw_of_six_per_reading_to_the_bit() -> None:
    """The sensor's noise, drawn many readings at a time, is the stream of one standard
    normal draw of six per reading from the sensor's generator, over more readings than
    one batch holds."""
    noise = np.array([0.05, 0.1, 0.2, 0.0, 0.01, 0.02])
    s = sensor(seed=7, noise_std=noise)
    rng = np.random.default_rng(7)
    h = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
    for _ in range(600):
        want = wrench_from_reading(reading_from_wrench(h, RZ90) + 0.0 + rng.normal(0.0, 1.0, 6) * noise, RZ90)
        got = s.measure(h, RZ90)
        assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))

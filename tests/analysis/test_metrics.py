"""Metrics on synthetic signals whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.analysis.metrics import (
    normal_force,
    overshoot,
    peak_abs,
    rms_error,
    settling_time,
    steady_state_error,
    unconstrained_position_error,
)
from forcecontrol.errors import ConfigError


@pytest.mark.parametrize("T, dt", [(0.05, 1e-3), (0.3, 1e-3), (1.0, 7e-3)])
@pytest.mark.parametrize("band", [0.02, 0.05])
def test_settling_time_first_order(T: float, dt: float, band: float) -> None:
    # |1 − exp(−t/T) − 1| = exp(−t/T) <= band  ⇔  t >= T ln(1/band)
    t = np.arange(0.0, 10 * T, dt)
    y = 1.0 - np.exp(-t / T)
    ts = settling_time(t, y, 1.0, band)
    exact = T * math.log(1.0 / band)
    assert exact - 1e-12 <= ts <= exact + dt * (1 + 1e-9)  # the first sample at or after it


def test_settling_time_negative_target_and_t_start() -> None:
    T, dt, t0 = 0.2, 1e-3, 0.5
    t = np.arange(0.0, 3.0, dt)
    y = np.where(t < t0, 0.0, -3.0 * (1.0 - np.exp(-(t - t0) / T)))
    ts = settling_time(t, y, -3.0, 0.02, t_start=t0)
    exact = T * math.log(50.0)  # measured from t_start
    assert exact - 1e-12 <= ts <= exact + dt * (1 + 1e-9)


def test_settling_time_edge_cases() -> None:
    t = np.linspace(0.0, 1.0, 101)
    assert settling_time(t, np.ones_like(t), 1.0) == 0.0  # always inside
    assert settling_time(t, t, 2.0) == math.inf  # outside at the last sample
    y = np.ones_like(t)
    y[40] = 1.5  # one excursion at t = 0.4: settled from the next sample, t = 0.41
    assert settling_time(t, y, 1.0) == pytest.approx(0.41, abs=1e-12)
    # inside the band edge: |y − target| = band·|target| exactly is inside
    assert settling_time(t, np.full_like(t, 1.5), 1.0, band=0.5) == 0.0
    with pytest.raises(ConfigError, match="target"):
        settling_time(t, y, 0.0)
    with pytest.raises(ConfigError, match="t_start"):
        settling_time(t, y, 1.0, t_start=2.0)


def second_order_step(t: np.ndarray, zeta: float, wn: float) -> np.ndarray:
    wd = wn * math.sqrt(1 - zeta**2)
    return 1.0 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
def test_overshoot_second_order(zeta: float) -> None:
    wn = 20.0
    tp = math.pi / (wn * math.sqrt(1 - zeta**2))  # time of the first (largest) peak
    t = np.linspace(0.0, 4 * tp, 4001)  # t[1000] = tp to rounding
    y = second_order_step(t, zeta, wn)
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    # y'(tp) = 0, so the rounding of t[1000] changes y by ~ y''·δt² ≈ 0: only float rounding
    assert overshoot(y, 1.0) == pytest.approx(expected, abs=1e-12)
    # a step down from 2 to −1 scaled by the same shape has the same relative overshoot
    assert overshoot(2.0 - 3.0 * y, -1.0, initial=2.0) == pytest.approx(expected, abs=1e-12)


def test_overshoot_none_and_errors() -> None:
    t = np.linspace(0, 1, 1001)
    assert overshoot(1.0 - np.exp(-t / 0.1), 1.0) == 0.0
    assert overshoot(np.array([0.0, 0.5, 1.2, 1.0]), 1.0) == pytest.approx(0.2, abs=1e-15)
    with pytest.raises(ConfigError, match="target"):
        overshoot(t, 1.0, initial=1.0)


def test_steady_state_error() -> None:
    t = np.linspace(0.0, 2.0, 2001)
    y = np.where(t >= 1.5, 3.05, 100.0)  # constant over the last 0.5 s
    assert steady_state_error(t, y, 3.0, window=0.1) == pytest.approx(0.05, abs=1e-12)
    assert steady_state_error(t, y, 3.0, window=0.4) == pytest.approx(0.05, abs=1e-12)
    # linear in the window: the mean is the value at its middle, 1.95 → 0.05, up to the
    # half-sample ambiguity of whether the sample at t[-1] − window is included
    y = 3.0 + (t - 1.9)
    assert steady_state_error(t, y, 3.0, window=0.1) == pytest.approx(0.05, abs=0.5e-3 + 1e-12)


def test_rms_error() -> None:
    # N samples per period, whole periods, no end point: mean of sin² is exactly 1/2
    n, periods, A, c = 64, 5, 0.3, 0.1
    k = np.arange(n * periods)
    target = np.linspace(-1.0, 1.0, k.size)
    y = target + c + A * np.sin(2 * math.pi * k / n)
    assert rms_error(y, target) == pytest.approx(math.sqrt(c * c + A * A / 2), rel=1e-13)
    assert rms_error(np.full(10, 2.0), 5.0) == pytest.approx(3.0, rel=1e-15)


def test_unconstrained_position_error() -> None:
    rng = np.random.default_rng(3)
    n_raw = np.array([0.0, -3.0, 4.0])
    n = n_raw / 5.0
    t1 = np.array([1.0, 0.0, 0.0])
    t2 = np.cross(n, t1)
    a, b1, b2 = rng.normal(size=(3, 50))
    p = rng.normal(size=(50, 3))
    p_d = p + np.outer(a, n) + np.outer(b1, t1) + np.outer(b2, t2)
    e = unconstrained_position_error(p, p_d, n_raw)
    assert e.shape == (50,)
    assert e == pytest.approx(np.hypot(b1, b2), abs=1e-14)
    # an error purely along the normal is invisible
    assert np.all(unconstrained_position_error(p, p + np.outer(a, n), n) <= 1e-15)


def test_normal_force_and_peak_abs() -> None:
    h = np.array([[0.0, 3.0, 4.0, 9.0, 9.0, 9.0], [1.0, -6.0, -8.0, 0.0, 0.0, 0.0]])
    assert normal_force(h, (0.0, 0.6, 0.8) * np.array(10.0)) == pytest.approx([5.0, -10.0], abs=1e-14)
    assert peak_abs(np.array([0.5, -3.0, 2.0])) == 3.0


# -- the standard metrics of a run: its force channel, counted from first contact ----------
from forcecontrol.analysis.metrics import (  # noqa: E402
    CONTACT_FRACTION,
    ForceChannel,
    chatter,
    default_channel,
    first_contact_time,
    standard_metrics,
)
from forcecontrol.sim.result import Column, Result  # noqa: E402


def _press(t_contact: float, T: float, f_d: float, dt: float = 1e-3, duration: float = 2.0,
           h_d: float | None = None) -> Result:
    """A run whose contact force along −z rises as f_d (1 − e^{−(t − t_contact)/T}) after a free
    approach; the reference wrench is h_d along −z (default f_d)."""
    t = np.arange(0.0, duration, dt)
    f = np.where(t < t_contact, 0.0, f_d * (1.0 - np.exp(-(t - t_contact) / T)))
    h = np.zeros((t.size, 6))
    h[:, 2] = -f
    hd = np.zeros((t.size, 6))
    hd[:, 2] = -(f_d if h_d is None else h_d)
    labels = ("fx", "fy", "fz", "mx", "my", "mz")
    return Result(t=t, columns={"h_true_table": Column(h, "N, N m", labels), "h_d": Column(hd, "N, N m", labels)},
                  metadata={})


def test_timings_count_from_first_contact_not_from_the_start() -> None:
    t_c, T, f_d = 0.4, 0.05, 10.0
    m = standard_metrics(_press(t_c, T, f_d))  # no channel given: the only contact, along its force
    # contact is made at f = CONTACT_FRACTION f_d: t − t_c = T ln(1 / (1 − CONTACT_FRACTION))
    made = t_c + T * math.log(1.0 / (1.0 - CONTACT_FRACTION))
    assert m["first_contact_s"] == pytest.approx(made, abs=1.01e-3)
    # within 2 % from t − t_c = T ln 50 on; counted from contact
    assert m["force_settling_time_s"] == pytest.approx(t_c + T * math.log(50.0) - made, abs=2.01e-3)
    # the RMS error in regulation, from the first entry into the 2 % band (s0 = T ln 50 after
    # t_c) to the end s1: RMS² = f_d² T (e^{−2 s0/T} − e^{−2 s1/T}) / (2 (s1 − s0)); sampled
    # finely so that the sum is the integral to well within 1 %
    fine = standard_metrics(_press(t_c, T, f_d, dt=1e-5))
    s0, s1 = T * math.log(50.0), 2.0 - t_c
    exact = f_d * math.sqrt(T * (math.exp(-2 * s0 / T) - math.exp(-2 * s1 / T)) / (2 * (s1 - s0)))
    assert fine["force_rms_error_N"] == pytest.approx(exact, rel=1e-2)
    assert m["force_overshoot"] == 0.0 and m["peak_force_N"] == pytest.approx(f_d, rel=1e-9)
    assert m["force_desired_N"] == f_d and abs(m["force_steady_state_error_N"]) < 1e-9


def test_the_rms_error_starts_where_a_fast_rise_passes_the_target_even_between_band_samples() -> None:
    """A force that steps from 9 N over the 2 % band of 10 N to 11 N in one sample, then
    decays to 10 N: the RMS error counts from the sample past the target, not from the
    decay's later entry into the band (which moves with the overshoot: the metric jumped
    100-fold between neighbouring gains)."""
    t = np.arange(0.0, 2.0, 1e-3)
    f = np.where(t < 0.5, 0.0, np.where(t < 1.0, 9.0, 10.0 + np.exp(-(t - 1.0) / 0.1)))
    h = np.zeros((t.size, 6))
    h[:, 2] = -f
    hd = np.zeros((t.size, 6))
    hd[:, 2] = -10.0
    labels = ("fx", "fy", "fz", "mx", "my", "mz")
    r = Result(t=t, columns={"h_true_table": Column(h, "N, N m", labels), "h_d": Column(hd, "N, N m", labels)},
               metadata={})
    past = t >= 1.0
    assert standard_metrics(r)["force_rms_error_N"] == pytest.approx(float(np.sqrt(np.mean((f[past] - 10.0) ** 2))),
                                                                    rel=1e-12)


def test_the_default_channel_is_the_only_contact_along_its_force() -> None:
    chan = default_channel(_press(0.1, 0.05, 5.0))
    assert chan is not None and chan.contact == "table"
    assert chan.normal == pytest.approx((0.0, 0.0, -1.0))
    empty = Result(t=np.arange(0.0, 1.0, 1e-3), columns={}, metadata={})
    assert default_channel(empty) is None and standard_metrics(empty) == {}


def test_an_indirect_schemes_target_is_given_by_the_channel_not_by_h_d() -> None:
    run = _press(0.2, 0.05, 10.0, h_d=0.0)  # impedance control: the reference wrench is zero
    without = standard_metrics(run)
    assert "force_desired_N" not in without and "force_rms_error_N" not in without
    given = standard_metrics(run, ForceChannel("table", (0.0, 0.0, -2.0), desired_force_N=10.0))
    assert given["force_desired_N"] == 10.0 and abs(given["force_steady_state_error_N"]) < 1e-9


@pytest.mark.parametrize("tone_hz", [80.0, 83.3, 131.0])  # on a bin (2 Hz bins) and between
def test_chatter_reads_the_frequency_and_amplitude_of_an_oscillation(tone_hz: float) -> None:
    t = np.arange(0.0, 0.5, 1e-3)
    f_hz, a = chatter(t, 10.0 + 0.3 * np.sin(2 * math.pi * tone_hz * t + 0.4))
    assert f_hz == pytest.approx(tone_hz, abs=2.0) and a == pytest.approx(0.3, rel=0.01)


def test_a_drift_or_a_settling_tail_is_not_chatter() -> None:
    t = np.arange(0.0, 0.5, 1e-3)
    assert chatter(t, 10.0 + t)[1] < 1e-9  # a ramp: removed with the trend
    assert chatter(t, 10.0 + 0.5 * np.exp(-t / 0.1))[1] < 0.01  # a tail: below CHATTER_MIN_HZ


def test_first_contact_and_the_channel_reject_what_they_cannot_use() -> None:
    t = np.linspace(0.0, 1.0, 11)
    assert first_contact_time(t, np.zeros(11), 10.0) is None
    with pytest.raises(ConfigError, match="normal"):
        ForceChannel("table", (0.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="desired_force_N"):
        ForceChannel("table", (0.0, 0.0, 1.0), desired_force_N=math.nan)
    with pytest.raises(ConfigError, match="primary"):
        ForceChannel.of({"contact": "table"})

"""analysis.stability_map: the grid's stability criterion against loop_margins, the delay
and its zero-order hold against closed forms, the boundary's resolution, the growth measure."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg

from forcecontrol.analysis.linear_models import loop_margins
from forcecontrol.analysis.stability_map import (
    BOUNDARY_BISECTIONS,
    MapPoint,
    _expm,
    closed_loop_stable,
    delay_map,
    gain_map,
    oscillation_growth,
    plot_stability_map,
    with_sensor_delay,
)
from forcecontrol.errors import ConfigError

s = ct.tf("s")
LOOPS = [
    2.0 / (s + 1.0),
    20.0 / (s * (s + 1.0) * (s + 2.0)),  # unstable: 1 + L has a root pair in the right half plane
    3.0 / (s * (s + 1.0) * (s + 2.0)),
    0.5 * (1 - s) / (1 + s),  # biproper
    2.1 * (1 - s) / (1 + s),
    300 * (s + 1) ** 2 / (s ** 3 * (s + 10) ** 2),  # conditionally stable
    ct.c2d(ct.tf([1.0], [1.0, 0.2, 1.0]), 0.1) * 0.5,
    ct.ss(ct.c2d(ct.tf([4.0], [1.0, 0.2, 1.0]), 0.1)),
    ct.tf([0.9], [1.0, 0.0, 0.0], 0.01),  # 0.9 z⁻²
    ct.tf([1.1], [1.0, 0.0, 0.0], 0.01),
]


@pytest.mark.parametrize("L", LOOPS)
def test_the_grid_criterion_is_loop_margins_stable(L):
    assert closed_loop_stable(L) == loop_margins(L).stable


def test_the_delay_line_is_z_to_the_minus_d():
    """0.9 z⁻ᵈ and 1.1 z⁻ᵈ: z^d + g = 0 has |z| = g^(1/d): stable iff g < 1, for every d; the
    state-space delay gives the transfer function g z⁻ᵈ."""
    for d in (1, 2, 5):
        assert closed_loop_stable(ct.tf([0.9], [1.0], 0.01), d)
        assert not closed_loop_stable(ct.tf([1.1], [1.0], 0.01), d)
        H = ct.tf(with_sensor_delay(ct.tf([0.9], [1.0], 0.01), d))
        z = 0.3 + 1.2j
        assert complex(np.asarray(H(z)).ravel()[0]) == pytest.approx(0.9 * z ** -d, rel=1e-12)


def test_the_zero_order_hold_against_the_first_order_lag_in_closed_form():
    """L = k/(s + a) held at T: Φ = e^{−aT}, Γ = (1 − Φ)/a. Without delay 1 + L(z) = 0 at
    z = Φ − kΓ: stable below k = (1 + Φ)/Γ; with one sample z² − Φz + kΓ: below k = 1/Γ
    (Jury). The delay map's boundary rows against both."""
    a, T = 50.0, 0.01
    Phi = math.exp(-a * T)
    Gamma = (1.0 - Phi) / a
    m = delay_map(lambda k: ct.tf([k], [1.0, a]), np.geomspace(10.0, 1e4, 30), [0, 1], T, operating_point=(100.0, 1))
    cell = math.log(m.stiffness[1] / m.stiffness[0])
    assert math.log(m.boundary_at(0)) == pytest.approx(math.log((1.0 + Phi) / Gamma), abs=cell / 2 ** BOUNDARY_BISECTIONS)
    assert math.log(m.boundary_at(1)) == pytest.approx(math.log(1.0 / Gamma), abs=cell / 2 ** BOUNDARY_BISECTIONS)
    assert m.operating_margins.gain_margin == pytest.approx(1.0 / Gamma / 100.0, rel=1e-6)
    assert _expm(np.array([[-a * T]]))[0, 0] == pytest.approx(Phi, rel=1e-14)
    M = np.array([[0.0, 1.0], [-4e4, -30.0]]) * 1e-3
    np.testing.assert_allclose(_expm(M), scipy.linalg.expm(M), rtol=1e-12, atol=1e-15)


def test_a_gain_map_of_a_routh_bound():
    """L = g k / (s (s + 1)(s + 2)): 1 + L = s³ + 3s² + 2s + g k, stable iff g k < 6; the
    boundary along each row is k = 6/g, to the bisection's resolution."""
    m = gain_map(lambda k, g: g * k / (s * (s + 1.0) * (s + 2.0)), np.geomspace(0.1, 100.0, 25),
                 np.geomspace(0.1, 10.0, 7), second_label="g", operating_point=(1.0, 1.0))
    cell = math.log(m.stiffness[1] / m.stiffness[0])
    inside = (6.0 / m.second > m.stiffness[0]) & (6.0 / m.second < m.stiffness[-1])
    np.testing.assert_allclose(np.log(m.boundary[inside]), np.log(6.0 / m.second[inside]),
                               atol=cell / 2 ** BOUNDARY_BISECTIONS)
    assert m.operating_margins.gain_margin == pytest.approx(6.0, rel=1e-6)
    fig = plot_stability_map(m, title="test", analytic=lambda g: 6.0 / g, points=[MapPoint(1.0, 1.0, True),
                                                                              MapPoint(10.0, 1.0, None, "a test")])
    assert fig.axes[0].get_xscale() == "log"
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_oscillation_growth_reads_the_envelope():
    t = np.linspace(0.0, 2.0, 2001)
    assert oscillation_growth(t, 5.0 + np.exp(-1.0 * t) * np.sin(60 * t), 0.2) == pytest.approx(math.exp(-0.9), rel=0.05)
    assert oscillation_growth(t, 5.0 + t + np.exp(1.0 * t) * np.sin(60 * t), 0.2) == pytest.approx(math.exp(0.9), rel=0.05)


@pytest.mark.parametrize("call, field", [
    (lambda: closed_loop_stable(ct.tf([1.0], [1.0, 1.0]), 2), "dt"),
    (lambda: closed_loop_stable(ct.tf([1.0], [1.0, 1.0]), -1, 0.01), "delay_samples"),
    (lambda: closed_loop_stable(ct.tf([1.0], [1.0, 1.0]), 1.5, 0.01), "delay_samples"),
    (lambda: gain_map(lambda k, g: ct.tf([k], [1.0, 1.0]), [1.0], [1.0], second_label="g"), "stiffness"),
    (lambda: gain_map(lambda k, g: ct.tf([k], [1.0, 1.0]), [1.0, 2.0], [2.0, 1.0], second_label="g"), "second"),
    (lambda: oscillation_growth(np.arange(5.0), np.arange(4.0), 0.0), "signal"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ConfigError, match=field):
        call()

"""Ohkami et al. 1996, Table 1: disturbance transfer functions against their closed forms
and the properties the paper reports."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from forcecontrol.analysis.disturbance import (
    OHKAMI_TESTBED as TB,
    disturbance_transfer_function,
    low_frequency_slope_db_per_decade,
    ramp_steady_state_force_error,
    sampled_disturbance_response,
    sampled_loop_poles,
)
from forcecontrol.errors import ConfigError

P = dict(J=TB.J, b=TB.b, k_e=TB.k_e)


def test_testbed_reading():
    assert TB.k_e == pytest.approx(1818 * 9.80665)
    assert np.sqrt(TB.k_e / TB.J) == pytest.approx(340.8)
    assert TB.b / (2 * np.sqrt(TB.k_e * TB.J)) == pytest.approx(0.1604)


@pytest.mark.parametrize("kind, gains, table1", [
    ("P", dict(K_f=2.0), lambda s, J, b, k, K_f, **_: k * (J * s**2 + b * s) / (J * s**2 + b * s + k * (1 + K_f))),
    ("PI", dict(K_f=2.0, K_i=5.0),
     lambda s, J, b, k, K_f, K_i, **_: k * s * (J * s**2 + b * s) / (J * s**3 + b * s**2 + k * (1 + K_f) * s + k * K_i)),
    ("PD", dict(K_f=2.0, K_d=1e-3),
     lambda s, J, b, k, K_f, K_d, **_: k * (J * s**2 + b * s) / (J * s**2 + (b + k * K_d) * s + k * (1 + K_f))),
])
def test_equals_table_1(kind, gains, table1):
    tf = disturbance_transfer_function(kind, **P, **gains)
    for w in np.logspace(-1, 5, 25):
        s = 1j * w
        assert complex(tf(s)) == pytest.approx(table1(s, TB.J, TB.b, TB.k_e, **gains), rel=1e-9)


@pytest.mark.parametrize("kind, gains, slope", [("P", dict(K_f=2.0), 20.0), ("PD", dict(K_f=2.0, K_d=1e-3), 20.0),
                                                ("PI", dict(K_f=2.0, K_i=5.0), 40.0)])
def test_reported_properties(kind, gains, slope):
    tf = disturbance_transfer_function(kind, **P, **gains)
    assert abs(ct.dcgain(tf)) < 1e-12  # DC gain zero
    assert abs(complex(tf(1e7j))) == pytest.approx(TB.k_e, rel=1e-3)  # high-frequency asymptote k_e
    assert low_frequency_slope_db_per_decade(tf) == pytest.approx(slope, abs=0.1)


def test_derivative_lowers_the_resonant_peak_and_pi_rejects_ramps():
    w = np.logspace(1, 4, 2000)
    peaks = [np.max(np.abs(disturbance_transfer_function("PD", **P, K_f=2.0, K_d=K_d)(1j * w))) for K_d in (0.0, 5e-4, 2e-3)]
    assert peaks[0] > peaks[1] > peaks[2]
    p = disturbance_transfer_function("P", **P, K_f=2.0)
    pi = disturbance_transfer_function("PI", **P, K_f=2.0, K_i=5.0)
    assert ramp_steady_state_force_error(p, 0.01) == pytest.approx(TB.b * 0.01 / 3.0)  # b·rate/(1 + K_f)
    assert ramp_steady_state_force_error(pi, 0.01) == 0.0
    # the same in the time domain: the force's response to a 1 cm/s ramp, over 10 s (the PI's
    # slow pole is near −K_i/(1 + K_f) = −1.7 1/s)
    t = np.linspace(0.0, 10.0, 40001)
    f_p = ct.forced_response(p, T=t, U=0.01 * t).outputs
    f_pi = ct.forced_response(pi, T=t, U=0.01 * t).outputs
    assert f_p[-1] == pytest.approx(TB.b * 0.01 / 3.0, rel=1e-3)
    assert abs(f_pi[-1]) < 1e-3 * abs(f_p[-1])


def test_actuator_pole_adds_the_third_order_and_bad_input_names_the_field():
    tf3 = disturbance_transfer_function("P", **P, K_f=0.2, actuator_pole=1320.0)
    assert len(ct.poles(tf3)) == 3
    with pytest.raises(ConfigError, match="kind"):
        disturbance_transfer_function("PID", **P, K_f=1.0)
    with pytest.raises(ConfigError, match="K_i"):
        disturbance_transfer_function("PI", **P, K_f=1.0, K_i=0.0)


def _sampled_loop_by_matrix_exponential(kind: str, gains: dict, w: float, T: float, duration: float,
                                        fit_from: float, points: int = 4) -> complex:
    """F/D at ω of the sampled loop, by an independent route: the link and a surface
    D = sin ωt as one linear system x' = A x + B u (x, ẋ, D, Ḋ) stepped exactly over each
    hold interval (its matrix exponential), the controller's samples as ExplicitForceControl
    makes them (F_d = 0), F = k_e (x + D) at ``points`` instants per interval, and its
    fundamental fitted by least squares from ``fit_from`` on."""
    from scipy.linalg import expm

    J, b, k = TB.J, TB.b, TB.k_e
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-k / J, -b / J, -k / J, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -w**2, 0.0]])
    Bu = np.array([0.0, 1.0 / J, 0.0, 0.0])
    h = T / points
    M = expm(np.block([[A, Bu[:, None]], [np.zeros((1, 5))]]) * h)
    Ad, Bd = M[:4, :4], M[:4, 4]
    x = np.array([0.0, 0.0, 0.0, w])  # D = sin ωt
    K_f, K_i, K_d = gains.get("K_f", 0.0), gains.get("K_i", 0.0), gains.get("K_d", 0.0)
    integral, e_prev, first = 0.0, 0.0, True
    ts, Fs = [], []
    for n in range(int(round(duration / T))):
        e = -k * (x[0] + x[2])
        de = 0.0 if first else (e - e_prev) / T
        integral += (0.0 if first else T) * e
        first, e_prev = False, e
        u = K_f * e + (K_i * integral if kind == "PI" else 0.0) + (K_d * de if kind == "PD" else 0.0)
        for m in range(points):
            ts.append(n * T + m * h)
            Fs.append(k * (x[0] + x[2]))
            x = Ad @ x + Bd * u
    t, F = np.array(ts), np.array(Fs)
    sel = t >= fit_from
    c, *_ = np.linalg.lstsq(np.column_stack((np.ones(sel.sum()), np.sin(w * t[sel]), np.cos(w * t[sel]))), F[sel],
                            rcond=None)
    return complex(c[1], c[2])  # F = a sin ωt + b cos ωt = Im((a + i b) e^{iωt}) for D = Im(e^{iωt})


@pytest.mark.parametrize("kind, gains", [("P", dict(K_f=2.0)), ("PI", dict(K_f=2.0, K_i=20.0)),
                                         ("PD", dict(K_f=2.0, K_d=5e-4))])
def test_the_sampled_response_is_the_sampled_loop_stepped_exactly(kind, gains):
    """At the resonance (600 rad/s) and below it, the closed form of the sampled loop agrees
    with the loop stepped by its matrix exponential to 1e-3, while the sampling moves F/D
    away from Table 1's continuous one by more than 5 % at the resonance (10 kHz)."""
    T = 1e-4
    for w in (200.0, 600.0):
        ref = _sampled_loop_by_matrix_exponential(kind, gains, w, T, duration=2.5, fit_from=2.0)
        (closed_form,) = sampled_disturbance_response(kind, [w], **P, **gains, sample_time=T)
        assert abs(closed_form - ref) <= 1e-3 * abs(ref), (w, closed_form, ref)
    continuous = complex(disturbance_transfer_function(kind, **P, **gains)(600j))
    assert abs(closed_form - continuous) > 0.05 * abs(continuous)


def test_the_sampled_response_tends_to_table_1_at_first_order_in_the_sample_time():
    gains = dict(K_f=2.0, K_i=20.0)
    w = np.array([20.0, 600.0, 2000.0])
    table1 = np.array([complex(disturbance_transfer_function("PI", **P, **gains)(1j * x)) for x in w])
    errs = [np.max(np.abs(sampled_disturbance_response("PI", w, **P, **gains, sample_time=T) - table1) / np.abs(table1))
            for T in (1e-5, 5e-6, 2.5e-6)]
    assert 1.8 < errs[0] / errs[1] < 2.2 and 1.8 < errs[1] / errs[2] < 2.2
    assert errs[2] < 5e-3


@pytest.mark.parametrize("kwargs, field", [
    (dict(kind="PID"), "kind"), (dict(sample_time=0.0), "sample_time"), (dict(omegas_rad_per_s=[0.0]), "omegas_rad_per_s"),
    (dict(omegas_rad_per_s=[]), "omegas_rad_per_s"), (dict(omegas_rad_per_s=[np.nan]), "omegas_rad_per_s"),
    (dict(J=-1.0), "J"),
])
def test_the_sampled_response_refuses_bad_input(kwargs, field):
    args = dict(kind="P", omegas_rad_per_s=[100.0], **P, K_f=2.0, sample_time=1e-4)
    args.update(kwargs)
    kind = args.pop("kind")
    with pytest.raises(ConfigError, match=field):
        sampled_disturbance_response(kind, **args)


def _sampled_loop_matrix(kind: str, gains: dict, T: float) -> np.ndarray:
    """The sampled loop from one sample to the next (D = 0), by the independent route above:
    the link's matrix exponential over a hold, the controller's samples as ExplicitForceControl
    makes them. State [x, ẋ, c] with c the integral before the sample (PI) or the last error (PD)."""
    from scipy.linalg import expm

    J, b, k = TB.J, TB.b, TB.k_e
    A = np.array([[0.0, 1.0], [-k / J, -b / J]])
    M = expm(np.block([[A, np.array([[0.0], [1.0 / J]])], [np.zeros((1, 3))]]) * T)
    Ad, Bd = M[:2, :2], M[:2, 2]
    e_of_x = np.array([-k, 0.0])  # e = −F = −k x (F_d = 0, D = 0)
    K_f = gains["K_f"]
    if kind == "P":
        return Ad + np.outer(Bd, K_f * e_of_x)
    Phi = np.zeros((3, 3))
    if kind == "PI":  # I_k = c + T e_k, u = K_f e + K_i I_k, c' = I_k
        K_i = gains["K_i"]
        u_x, u_c = (K_f + K_i * T) * e_of_x, K_i
        Phi[2, :2], Phi[2, 2] = T * e_of_x, 1.0
    else:  # de = (e − c)/T, u = K_f e + K_d de, c' = e
        K_d = gains["K_d"]
        u_x, u_c = (K_f + K_d / T) * e_of_x, -K_d / T
        Phi[2, :2] = e_of_x
    Phi[:2, :2] = Ad + np.outer(Bd, u_x)
    Phi[:2, 2] = Bd * u_c
    return Phi


@pytest.mark.parametrize("kind, gains", [("P", dict(K_f=2.0)), ("PI", dict(K_f=2.0, K_i=20.0)),
                                         ("PD", dict(K_f=2.0, K_d=5e-4))])
@pytest.mark.parametrize("T", [1e-4, 5e-4, 1e-3])
def test_the_sampled_loops_poles_are_the_loop_stepped_exactly(kind, gains, T):
    """e^{sT} of each pole is an eigenvalue of the sampled loop stepped by its matrix exponential
    (at 1 kHz P and PI at K_f = 2 are unstable: a pole in the right half-plane, as the stepped loop)."""
    poles = sampled_loop_poles(kind, **P, **gains, sample_time=T)
    eig = np.linalg.eigvals(_sampled_loop_matrix(kind, gains, T))
    eig = eig[np.abs(eig) > 1e-12]
    assert poles.size == eig.size
    for z in np.exp(poles * T):
        assert np.min(np.abs(eig - z)) <= 1e-9 * max(1.0, abs(z)), (z, eig)
    if T == 1e-3 and kind != "PD":
        assert np.max(poles.real) > 0.0


def test_the_sampled_loops_poles_tend_to_table_1s():
    gains = dict(K_f=2.0, K_i=20.0)
    cont = np.sort_complex(np.asarray(disturbance_transfer_function("PI", **P, **gains).poles(), dtype=complex))
    errs = [np.max(np.abs(np.sort_complex(sampled_loop_poles("PI", **P, **gains, sample_time=T)) - cont))
            for T in (1e-5, 5e-6)]
    assert 1.8 < errs[0] / errs[1] < 2.2 and errs[1] < 5e-4 * np.max(np.abs(cont))  # first order in T


def test_the_sampled_loops_poles_refuse_bad_input():
    with pytest.raises(ConfigError, match="kind"):
        sampled_loop_poles("PID", **P, K_f=2.0, sample_time=1e-4)
    with pytest.raises(ConfigError, match="sample_time"):
        sampled_loop_poles("P", **P, K_f=2.0, sample_time=0.0)

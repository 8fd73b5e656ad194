"""ReferenceGenerator: position, orientation and wrench references.

Truth: finite differences of p_d, h_d and R_d with Taylor-remainder bounds; R_d rebuilt here
by Rodrigues' formula; the straight line's end points.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from forcecontrol.control.signals import Reference
from forcecontrol.errors import ConfigError
from forcecontrol.profiles import Quintic, Ramp, Sine
from forcecontrol.sim.trajectories import ReferenceGenerator, ReferencePlan

EPS = np.finfo(float).eps

A = np.array([0.4, -0.1, 0.3])
B = np.array([0.6, 0.2, 0.25])
T = 1.2
SINE_DIR = np.array([0.0, 0.01, 0.02])
F = 1.5  # Hz
R0 = Rotation.from_rotvec([0.3, -0.5, 0.9]).as_matrix()
U = np.array([1.0, 2.0, -2.0]) / 3.0


def skew(w) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def rodrigues(axis, angle) -> np.ndarray:
    K = skew(axis)
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def theta(t):
    """Angle about U of the plan below: 2·Quintic(0.5, 1.0) − Sine(0.2, 1 Hz), by hand."""
    tau = min(max(t / 1.0, 0.0), 1.0)
    q = 0.5 * tau**3 * (10 - 15 * tau + 6 * tau * tau)
    return 2 * q - 0.2 * math.sin(2 * math.pi * t)


def plan() -> ReferencePlan:
    return ReferencePlan(
        position_origin=tuple(A),
        position_terms=((tuple(B - A), Quintic(1.0, T)), (tuple(SINE_DIR), Sine(1.0, F))),
        R0=tuple(map(tuple, R0)),
        orientation_terms=((tuple(2 * U), Quintic(0.5, 1.0)), (tuple(-U), Sine(0.2, 1.0))),
        wrench_origin=(0.0, 0.0, -5.0, 0.0, 0.0, 0.0),
        wrench_terms=(((0.0, 0.0, -1.0, 0.1, 0.0, 0.0), Sine(2.0, 0.5)),),
    )


def test_straight_line_end_points() -> None:
    g = ReferenceGenerator(ReferencePlan(position_origin=tuple(A), position_terms=((tuple(B - A), Quintic(1.0, T)),)))
    r0, r1, rm = g(0.0), g(T), g(T / 2)
    assert r0.p_d == pytest.approx(A, abs=1e-15) and np.all(r0.v_d == 0)
    assert r1.p_d == pytest.approx(B, abs=1e-15) and np.all(r1.v_d == 0) and np.all(r1.a_d == 0)
    assert rm.p_d == pytest.approx((A + B) / 2, abs=1e-15)
    assert rm.v_d == pytest.approx((B - A) * 15 / (8 * T), rel=1e-14)
    # defaults: identity orientation, zero angular motion and wrench
    assert np.array_equal(rm.R_d, np.eye(3)) and np.all(rm.w_d == 0) and np.all(rm.h_d == 0)
    assert rm.q_d is None


def test_position_and_wrench_derivatives_by_finite_differences() -> None:
    g = ReferenceGenerator(plan())
    d = np.linalg.norm(B - A)
    w = 2 * math.pi * F
    # |p'''| <= 60 d/T³ + |SINE_DIR| w³, |p''''| <= 360 d/T⁴ + |SINE_DIR| w⁴
    M3 = 60 * d / T**3 + np.linalg.norm(SINE_DIR) * w**3
    M4 = 360 * d / T**4 + np.linalg.norm(SINE_DIR) * w**4
    h1, h2 = 1e-5, 1e-4
    e = 16 * EPS  # rounding of one evaluation, |p| < 1
    rng = np.random.default_rng(0)
    ts = rng.uniform(0.0, 2.0, 300)
    ts = ts[(np.abs(ts) > 3 * h2) & (np.abs(ts - T) > 3 * h2)][:150]  # not across the quintic's ends
    for t in ts:
        r = g(t)
        v_fd = (g(t + h1).p_d - g(t - h1).p_d) / (2 * h1)
        a_fd = (g(t + h2).p_d - 2 * r.p_d + g(t - h2).p_d) / h2**2
        assert r.v_d == pytest.approx(v_fd, abs=M3 * h1**2 / 6 + e / h1)
        assert r.a_d == pytest.approx(a_fd, abs=M4 * h2**2 / 12 + 4 * e / h2**2)
        # wrench: |h'''| <= 2·|dir| (π)³ with dir norm ~1.005
        hd_fd = (g(t + h1).h_d - g(t - h1).h_d) / (2 * h1)
        assert r.hd_d == pytest.approx(hd_fd, abs=2 * 1.01 * math.pi**3 * h1**2 / 6 + 16 * EPS * 8 / h1)


def test_orientation_about_one_axis() -> None:
    g = ReferenceGenerator(plan())
    h = 1e-5
    # angle derivative bounds (quintic 0.5 scaled by 2, sine 0.2 at 1 Hz):
    # |θ'| <= 1.875 + 0.2·2π, |θ''| <= 5.78 + 0.2(2π)², |θ'''| <= 60 + 0.2(2π)³
    d1, d2, d3 = 1.875 + 0.4 * math.pi, 5.78 + 0.2 * (2 * math.pi) ** 2, 60 + 0.2 * (2 * math.pi) ** 3
    M3 = d3 + 3 * d1 * d2 + d1**3  # bound on each entry of R''' (|skew(U)^k| <= 1)
    for t in np.linspace(0.013, 1.9, 60):
        r = g(t)
        th = theta(t)
        # R_d = exp(θ U) R0, independently rebuilt
        assert r.R_d == pytest.approx(rodrigues(U, th) @ R0, abs=1e-14)
        # ω = U θ̇, from the central difference of θ(t) (here: of the hand-written θ)
        th_dot = (theta(t + h) - theta(t - h)) / (2 * h)
        assert r.w_d == pytest.approx(U * th_dot, abs=d3 * h**2 / 6 + 8 * EPS / h)
        assert np.linalg.norm(np.cross(r.w_d, U)) <= 1e-14 * (1 + np.linalg.norm(r.w_d))
        # Ṙ = S(ω) R, by a central difference of R_d itself
        Rdot = (g(t + h).R_d - g(t - h).R_d) / (2 * h)
        assert Rdot == pytest.approx(skew(r.w_d) @ r.R_d, abs=M3 * h**2 / 6 + 16 * EPS / h)
        # angular acceleration: FD of ω
        wd_fd = (g(t + h).w_d - g(t - h).w_d) / (2 * h)
        # |θ''''| <= 360 + 0.2 (2π)⁴ on each piece
        M4 = 360 + 0.2 * (2 * math.pi) ** 4
        assert r.wd_d == pytest.approx(wd_fd, abs=M4 * h**2 / 6 + 16 * EPS * d1 / h)


def test_R0_is_held_without_orientation_terms() -> None:
    g = ReferenceGenerator(ReferencePlan(R0=tuple(map(tuple, R0))))
    assert np.array_equal(g(3.0).R_d, R0)


def test_orientation_terms_about_different_axes_raise() -> None:
    with pytest.raises(ConfigError, match="orientation_terms"):
        ReferenceGenerator(
            ReferencePlan(orientation_terms=(((1.0, 0.0, 0.0), Ramp(1.0)), ((0.0, 1.0, 0.0), Ramp(1.0))))
        )
    with pytest.raises(ConfigError, match="orientation_terms"):
        ReferenceGenerator(
            ReferencePlan(orientation_terms=(((1.0, 0.0, 0.0), Ramp(1.0)), ((1.0, 1e-3, 0.0), Ramp(1.0))))
        )
    # parallel and anti-parallel axes of any length are one axis
    ReferenceGenerator(
        ReferencePlan(orientation_terms=(((0.0, 0.0, 2.0), Ramp(1.0)), ((0.0, 0.0, -0.5), Sine(0.1))))
    )


@pytest.mark.parametrize(
    "bad",
    [
        2.0 * np.eye(3),
        np.diag([1.0, 1.0, -1.0]),  # a reflection
        np.eye(2),
        np.ones((3, 4)),
        np.array([[1.0, 1e-6, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        np.full((3, 3), np.nan),
    ],
    ids=["scaled", "reflection", "2x2", "3x4", "skewed", "nan"],
)
def test_bad_R0_raises(bad) -> None:
    with pytest.raises(ConfigError, match="R0"):
        ReferenceGenerator(ReferencePlan(R0=bad))


def test_bad_terms_raise() -> None:
    with pytest.raises(ConfigError, match=r"reference.position.terms\[0\]"):
        ReferenceGenerator(ReferencePlan(position_terms=(((1.0, 0.0, 0.0), 3.0),)))
    with pytest.raises(ConfigError, match=r"reference.position.terms\[0\]"):
        ReferenceGenerator(ReferencePlan(position_terms=((1.0, 0.0, 0.0),)))
    with pytest.raises(ConfigError, match=r"reference.wrench.terms\[0\] direction"):
        ReferenceGenerator(ReferencePlan(wrench_terms=(((1.0, 0.0, 0.0), Ramp(1.0)),)))
    with pytest.raises(ConfigError, match="joint_terms"):
        ReferenceGenerator(ReferencePlan(joint_terms=(((1.0,), Ramp(1.0)),)))


def test_joint_reference() -> None:
    g = ReferenceGenerator(ReferencePlan(joint_origin=(0.1, -0.2), joint_terms=(((1.0, 2.0), Ramp(0.5, start=1.0)),)))
    r = g(3.0)
    assert r.q_d == pytest.approx([0.1 + 1.0, -0.2 + 2.0], abs=1e-15)
    assert r.qd_d == pytest.approx([0.5, 1.0], abs=1e-15)
    assert np.all(r.qdd_d == 0)


def test_sum_of_terms_is_the_term_by_term_sum_to_the_bit():
    """Each of p_d, v_d, a_d (and h_d) is origin + Σ d_i s_i(t), accumulated in the order of
    the terms, as a loop over the terms written here gives it, zeros' signs included; a plan
    without wrench terms gives its origin and zeros, read-only."""
    plan = ReferencePlan(position_origin=A, position_terms=((B - A, Quintic(1.0, T)), (SINE_DIR, Sine(1.0, F)),
                                                            (-SINE_DIR, Ramp(0.7, start=0.1))),
                         wrench_origin=(0.0, 0.0, -10.0, 0.0, 0.0, 0.0))
    gen = ReferenceGenerator(plan)
    for t in (0.0, 0.05, 0.37, T, 2.5):
        x, xd, xdd = A.copy(), np.zeros(3), np.zeros(3)
        for d, prof in plan.position_terms:
            s, sd, sdd = prof(t)
            x += np.asarray(d) * s
            xd += np.asarray(d) * sd
            xdd += np.asarray(d) * sdd
        ref = gen(t)
        for got, want in ((ref.p_d, x), (ref.v_d, xd), (ref.a_d, xdd)):
            assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
        assert np.array_equal(ref.h_d, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]) and not np.any(np.signbit(ref.hd_d))
        assert not ref.h_d.flags.writeable and not ref.hd_d.flags.writeable


def test_samples_are_the_references_one_by_one_to_the_bit():
    """ReferenceGenerator.samples(times) is [gen(t) for t in times], every field bit for bit,
    with position, orientation, wrench and joint terms (and with none)."""
    plan = ReferencePlan(position_origin=A, position_terms=((B - A, Quintic(1.0, T)), (SINE_DIR, Sine(1.0, F))),
                         R0=R0, orientation_terms=((U, Quintic(0.4, T)), (2.0 * U, Sine(0.1, F))),
                         wrench_origin=(0.0, 0.0, -10.0, 0.0, 0.0, 0.0),
                         wrench_terms=(((0.0, 0.0, -2.0, 0.0, 0.1, 0.0), Ramp(1.0, start=0.2)),),
                         joint_origin=(0.1, -0.2), joint_terms=(((1.0, -0.5), Sine(0.3, F)),))
    times = [k * 1e-3 for k in range(0, 1500, 7)]
    for gen in (ReferenceGenerator(plan), ReferenceGenerator(ReferencePlan(position_origin=A))):
        for got, want in zip(gen.samples(times), [gen(t) for t in times], strict=True):
            for name in Reference.__slots__:
                a, b = getattr(got, name), getattr(want, name)
                assert (a is None and b is None) or (np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def test_arrays_are_the_samples_to_the_bit():
    """ReferenceGenerator.arrays(times) holds samples(times), field by field and row by row,
    bit for bit, with position, orientation, wrench and joint terms (and with none: no joint
    reference, every row the constant)."""
    plan = ReferencePlan(position_origin=A, position_terms=((B - A, Quintic(1.0, T)), (SINE_DIR, Sine(1.0, F))),
                         R0=R0, orientation_terms=((U, Quintic(0.4, T)),),
                         wrench_origin=(0.0, 0.0, -10.0, 0.0, 0.0, 0.0),
                         wrench_terms=(((0.0, 0.0, -2.0, 0.0, 0.1, 0.0), Ramp(1.0, start=0.2)),),
                         joint_origin=(0.1, -0.2), joint_terms=(((1.0, -0.5), Sine(0.3, F)),))
    times = [k * 1e-3 for k in range(0, 1500, 7)]
    for gen in (ReferenceGenerator(plan), ReferenceGenerator(ReferencePlan(position_origin=A, R0=R0))):
        arrays, refs = gen.arrays(times), gen.samples(times)
        fields = [f for f in Reference.__slots__ if getattr(refs[0], f) is not None]
        assert sorted(arrays) == sorted(fields)
        for name in fields:
            want = np.array([getattr(r, name) for r in refs])
            got = arrays[name]
            assert got.shape == want.shape and got.dtype == np.float64, name
            assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want)), name

"""PlaneContact with the three normal laws, a moving surface and friction.

Truth: the force laws written out by hand (f = k δ, k δ + d δ̇, k δⁿ + λ δⁿ δ̇) with δ and δ̇
computed here from the geometry, and the sinusoidal surface motion written with math.sin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.environments import (
    Coulomb,
    HuntCrossley,
    KelvinVoigt,
    LinearSpring,
    PlaneContact,
    Stiction,
    Viscous,
)
from forcecontrol.errors import ConfigError
from forcecontrol.profiles import Sine
from forcecontrol.robots.state import FrameState


def frame(p, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), R=None) -> FrameState:
    return FrameState(
        p=np.array(p, dtype=float),
        R=np.eye(3) if R is None else np.array(R, dtype=float),
        J=np.zeros((6, 1)),
        Jdqd=np.zeros(6),
        v=np.concatenate([np.asarray(v, float), np.asarray(w, float)]),
    )


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


# a tilted plane, its normal given unnormalised on purpose
N_RAW = np.array([1.0, -2.0, -2.0])
N = N_RAW / 3.0
POINT = np.array([0.1, 0.2, 0.5])
T1, T2 = tangent_basis(N)


def at(delta: float, u1: float = 0.0, u2: float = 0.0) -> np.ndarray:
    """A point at penetration delta (along N) with tangential offsets u1, u2."""
    return POINT + delta * N + u1 * T1 + u2 * T2


def test_linear_spring_force_by_hand() -> None:
    k = 2500.0
    c = PlaneContact("c", "tool", N_RAW, POINT, LinearSpring(k))
    for delta in (1e-6, 0.003, 0.02):
        h = c.wrench(frame(at(delta, 0.3, -0.7), v=0.1 * N + 0.2 * T1), 0.0)
        assert h[:3] == pytest.approx(k * delta * N, rel=1e-12, abs=1e-12)
        assert np.all(h[3:] == 0.0)
        # the force is along the unit normal, pushing INTO the environment
        assert float(h[:3] @ N) == pytest.approx(k * delta, rel=1e-12)
        assert np.linalg.norm(np.cross(h[:3], N)) <= 1e-12 * np.linalg.norm(h[:3])


def test_kelvin_voigt_force_by_hand() -> None:
    k, d = 4000.0, 30.0
    c = PlaneContact("c", "tool", N_RAW, POINT, KelvinVoigt(k, d))
    delta = 0.004
    for rate in (0.5, 0.0, -0.2):  # k δ + d δ̇ = 16 + 30 rate > 0 for all three
        h = c.wrench(frame(at(delta, 0.2), v=rate * N + 0.3 * T2), 1.0)
        assert float(h[:3] @ N) == pytest.approx(k * delta + d * rate, rel=1e-12)
        assert np.linalg.norm(h[:3] - (h[:3] @ N) * N) <= 1e-12 * abs(h[:3] @ N)


def test_hunt_crossley_force_by_hand() -> None:
    k, lam, n = 1e6, 2.0, 1.5
    c = PlaneContact("c", "tool", N_RAW, POINT, HuntCrossley(k, lam, n))
    delta, rate = 0.004, 0.3
    dn = 0.004 * math.sqrt(0.004)  # δ^1.5
    h = c.wrench(frame(at(delta), v=rate * N), 0.0)
    assert float(h[:3] @ N) == pytest.approx(k * dn + lam * dn * rate, rel=1e-12)
    assert h[:3] == pytest.approx((k * dn + lam * dn * rate) * N, rel=1e-12)


@pytest.mark.parametrize(
    "law", [LinearSpring(1e4), KelvinVoigt(1e4, 50.0), HuntCrossley(1e6, 5.0, 1.5)], ids=["spring", "kv", "hc"]
)
def test_zero_out_of_contact(law) -> None:
    c = PlaneContact("c", "tool", N_RAW, POINT, law, friction=Coulomb(0.5))
    for v in (np.zeros(3), 0.3 * N + 0.4 * T1, -2.0 * N - T2):
        for delta in (-0.05, -1e-9):
            h = c.wrench(frame(at(delta, 0.1, 0.1), v=v), 0.0)
            assert np.all(h == 0.0), (delta, v, h)
        # exactly on the surface (δ = 0 with no rounding): still no force
        assert np.all(c.wrench(frame(POINT, v=v), 0.0) == 0.0)


@pytest.mark.parametrize(
    "law", [KelvinVoigt(1e4, 50.0), HuntCrossley(1e6, 50.0, 1.5)], ids=["kv", "hc"]
)
def test_never_pulls_on_fast_separation(law) -> None:
    # KV: k δ + d δ̇ = 10 − 50·1 < 0 → 0.  HC: δⁿ (k + λ δ̇) = δⁿ (1e6 − 50·1e5) < 0 → 0.
    rate = -1.0 if isinstance(law, KelvinVoigt) else -1e5
    c = PlaneContact("c", "tool", N_RAW, POINT, law, friction=Coulomb(0.5))
    h = c.wrench(frame(at(0.001), v=rate * N + 0.5 * T1), 0.0)
    assert np.all(h == 0.0), h  # no normal force and hence no friction either
    assert law(0.001, rate) == 0.0


def test_random_geometry_force_along_unit_normal() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        n_raw = rng.normal(size=3) * rng.uniform(0.1, 10.0)
        n = n_raw / np.linalg.norm(n_raw)
        point = rng.normal(size=3)
        k, dmp = rng.uniform(1e2, 1e5), rng.uniform(0.0, 100.0)
        c = PlaneContact("c", "f", n_raw, point, KelvinVoigt(k, dmp))
        t1, t2 = tangent_basis(n)
        delta = rng.uniform(1e-4, 1e-2)
        rate = rng.uniform(-0.5, 0.5) * k * delta / max(dmp, 1e-9) * 0.9  # keeps k δ + d δ̇ > 0
        p = point + delta * n + rng.normal() * t1 + rng.normal() * t2
        v = rate * n + rng.normal() * t1 + rng.normal() * t2
        h = c.wrench(frame(p, v=v, w=rng.normal(size=3)), rng.uniform(0, 10))
        expect = (k * delta + dmp * rate) * n
        assert h[:3] == pytest.approx(expect, rel=1e-9, abs=1e-9 * k * delta)
        assert np.all(h[3:] == 0.0)


def test_moving_surface_shifts_penetration_and_rate() -> None:
    A, f = 0.01, 2.0
    k, d = 5000.0, 20.0
    c = PlaneContact("c", "tool", N_RAW, POINT, KelvinVoigt(k, d), motion=Sine(A, f))
    depth, vn = 0.015, 0.05  # n·(p − point), n·ṗ
    p = at(depth, 0.4, -0.1)
    v = vn * N + 0.2 * T1
    for t in np.linspace(0.0, 1.0, 41):
        s = A * math.sin(2 * math.pi * f * t)
        sd = A * 2 * math.pi * f * math.cos(2 * math.pi * f * t)
        delta, rate = c.penetration(p, v, t)
        assert delta == pytest.approx(depth - s, abs=1e-15)
        assert rate == pytest.approx(vn - sd, abs=1e-14)
        assert c.surface_point(t) == pytest.approx(POINT + s * N, abs=1e-15)
        fn = k * (depth - s) + d * (vn - sd)
        h = c.wrench(frame(p, v=v), t)
        assert float(h[:3] @ N) == pytest.approx(max(fn, 0.0), rel=1e-10, abs=1e-12)


def test_surface_moving_away_releases_contact() -> None:
    # the surface recedes by s = 0.01 at t = 1/8 s (sin(π/2) = 1); a point at depth 0.005
    # is then out of contact
    c = PlaneContact("c", "tool", N_RAW, POINT, LinearSpring(1e4), motion=Sine(0.01, 2.0))
    fs = frame(at(0.005))
    assert np.all(c.wrench(fs, 0.125) == 0.0)
    assert float(c.wrench(fs, 0.0)[:3] @ N) == pytest.approx(1e4 * 0.005, rel=1e-12)


@pytest.mark.parametrize("speed", [0.05, 2e-4])  # above and below v_reg = 1e-3
def test_friction_along_sliding_velocity(speed: float) -> None:
    k, d, mu, v_reg = 1e4, 40.0, 0.4, 1e-3
    c = PlaneContact("c", "tool", N_RAW, POINT, KelvinVoigt(k, d), friction=Coulomb(mu, v_reg))
    delta, vn = 0.002, 0.1
    u = (0.6 * T1 - 0.8 * T2)  # unit tangential direction
    v = vn * N + speed * u
    h = c.wrench(frame(at(delta), v=v), 0.0)
    fn = k * delta + d * vn
    ft = h[:3] - (h[:3] @ N) * N
    assert float(h[:3] @ N) == pytest.approx(fn, rel=1e-12)
    expected_mag = mu * fn * (1.0 if speed >= v_reg else speed / v_reg)
    assert ft == pytest.approx(expected_mag * u, rel=1e-10, abs=1e-12)
    # the robot's force on the environment points along its own sliding velocity
    assert float(ft @ u) > 0


def test_pure_normal_velocity_gives_no_friction() -> None:
    c = PlaneContact("c", "tool", N_RAW, POINT, LinearSpring(1e4), friction=Viscous(100.0))
    h = c.wrench(frame(at(0.002), v=0.7 * N), 0.0)
    assert np.linalg.norm(h[:3] - (h[:3] @ N) * N) <= 1e-12 * np.linalg.norm(h[:3])


def test_plane_contact_with_stiction_dissipative() -> None:
    rng = np.random.default_rng(3)
    c = PlaneContact("c", "tool", N_RAW, POINT, LinearSpring(1e4), friction=Stiction(0.6, 0.4, 0.01, 2.0, 1e-4))
    for _ in range(100):
        v = rng.normal(size=3) * 10 ** rng.uniform(-6, 0)
        h = c.wrench(frame(at(0.003), v=v), 0.0)
        ft = h[:3] - (h[:3] @ N) * N
        vt = v - (v @ N) * N
        assert float(ft @ vt) >= 0.0


def test_stiffness_bounds() -> None:
    assert PlaneContact("c", "f", N, POINT, LinearSpring(123.0)).stiffness_bound() == 123.0
    kv = PlaneContact("c", "f", N, POINT, KelvinVoigt(123.0, 4.5))
    assert kv.stiffness_bound() == 123.0 and kv.damping_bound() == 4.5
    # HC: local stiffness ∂f/∂δ at max_penetration, by a central difference
    law = HuntCrossley(1e6, 3.0, 1.5, max_penetration=0.01)
    hstep = 1e-7
    fd = (law(0.01 + hstep, 0.0) - law(0.01 - hstep, 0.0)) / (2 * hstep)
    # truncation h²/6 |f'''| with f''' = k n (n−1)(n−2) δ^(n−3): ~ 1e6·0.375·1e3 → 6e-6
    assert law.stiffness_bound() == pytest.approx(fd, abs=1e-5)
    assert law.damping_bound() == pytest.approx(3.0 * 0.01**1.5, rel=1e-14)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: LinearSpring(0.0), "LinearSpring.k"),
        (lambda: LinearSpring(-1.0), "LinearSpring.k"),
        (lambda: KelvinVoigt(1.0, -0.1), "KelvinVoigt.d"),
        (lambda: HuntCrossley(1.0, n=0.5), "HuntCrossley.n: expected an exponent >= 1"),
        (lambda: HuntCrossley(1.0, max_penetration=0.0), "max_penetration"),
        (lambda: HuntCrossley(1.0, n=np.inf), "HuntCrossley.n: expected a finite positive number"),
        (lambda: PlaneContact("wall", "f", (0, 0, 0), POINT, LinearSpring(1.0)), "wall.normal"),
        (lambda: PlaneContact("wall", "f", N, (0, 0), LinearSpring(1.0)), "wall.point"),
        (lambda: PlaneContact("wall", "f", N, POINT, 1000.0), "wall.law"),
        (lambda: PlaneContact("wall", "f", N, POINT, LinearSpring(1.0), friction=0.3), "wall.friction"),
    ],
)
def test_bad_parameters_raise(make, field) -> None:
    with pytest.raises(ConfigError, match=field):
        make()


def test_a_laws_parameters_are_kept_as_floats() -> None:
    """Parameters given as numpy float32 are kept as Python floats: the force in double
    precision (float32 times a float stays float32 in numpy 2)."""
    law = KelvinVoigt(np.float32(1e4), np.float32(33.3))
    assert type(law.k) is float and type(law.d) is float
    assert law(1.234567e-3, 0.1) == 1e4 * 1.234567e-3 + float(np.float32(33.3)) * 0.1
    hc = HuntCrossley(np.float32(1e5), np.float32(2.0), np.float32(1.5), np.float32(0.02))
    assert all(type(getattr(hc, f)) is float for f in ("k", "lam", "n", "max_penetration"))
    assert type(LinearSpring(np.float32(5.0)).k) is float

"""The implicit friction step's linearisation with G formed on first read
(``FrictionLinearisation.G``): the matrix the eager ``P G_law P`` gives, bit for bit, and a
step that starts a contact in its band never forms it."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.environments.friction import RegularisedFriction, SetValuedFriction
from forcecontrol.robots import panda
from forcecontrol.sim import Plant

FRAME = "panda_hand_tcp"
DT = 1e-4


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def _plane(point, friction) -> PlaneContact:
    return PlaneContact("table", FRAME, normal=(0.0, 0.0, -1.0), point=point, law=KelvinVoigt(1e4, 50.0),
                        friction=friction)


def test_the_lazy_G_is_the_eager_product():
    rng = np.random.default_rng(11)
    law = RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)
    c = PlaneContact("plane", "tip", normal=(0.3, -0.2, -0.9), point=(0.1, 0.2, 0.3), law=KelvinVoigt(2e4, 80.0),
                     friction=law)
    P = np.eye(3) - np.outer(c.normal, c.normal)
    for speed in (0.0, 2e-4, 5e-2, 1.0):  # zero, in the band, sliding
        for _ in range(5):
            pd = speed * rng.normal(0, 1.0, 3)
            pd[rng.integers(3)] = -0.0
            f_n = float(rng.uniform(1.0, 50.0))
            lin = c._tangent_linearisation(P, pd, f_n)
            v_t = P @ pd
            assert _same(lin.v_t, v_t) and _same(lin.F, law.force(v_t, f_n))
            assert _same(lin.G, P @ law.jacobian(v_t, f_n) @ P)
            assert lin.G is lin.G  # formed once


def test_a_step_in_the_band_does_not_form_G_and_a_sliding_one_does():
    robot = panda()
    q, qd = robot.q_home, np.zeros(7)
    p = robot.frame_state(q, qd, FRAME).p
    tau = np.zeros(7)
    law = RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)
    plant = Plant(robot, [_plane(p - 2e-3 * np.array([0.0, 0.0, -1.0]), law)])
    plant.set_step(DT, "semi-implicit-euler")
    at_rest = plant.terms(q, qd, 0.0)
    (_, lin), = at_rest.friction
    plant.solve(at_rest, tau)
    assert "G" not in vars(lin)  # at rest: in the band
    J = robot.frame_state(q, qd, FRAME).J
    qd_sliding = np.linalg.lstsq(J[:3], np.array([0.05, 0.0, 0.0]), rcond=None)[0]
    sliding = plant.terms(q, qd_sliding, 0.0)
    (_, lin), = sliding.friction
    plant.solve(sliding, tau)
    assert "G" in vars(lin)


def test_the_terms_on_origins_are_the_terms_on_frames():
    """The implicit friction step's terms on the frame origins (``Plant._terms_at_origins``)
    against :meth:`Plant.terms` on whole frame states: the same wrenches, reaction torques,
    friction rows and linearisations, M and τ_bias, and the same q̈ bit for bit, sliding and
    in the band, with and without the joint friction taken implicitly."""
    rng = np.random.default_rng(12)
    law = RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)
    for joint_friction in (False, True):
        robot = panda(coulomb_friction=[0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0]) if joint_friction else panda()
        q = robot.q_home + rng.normal(0, 0.05, 7)
        p = robot.frame_state(q, np.zeros(7), FRAME).p
        plant = Plant(robot, [_plane(p + np.array([0.0, 0.0, 2e-3]), law)], joint_friction=joint_friction)
        plant.set_step(DT, "semi-implicit-euler")
        assert plant._origins_only
        for scale in (0.0, 1e-4, 0.3):
            qd = scale * rng.normal(0, 1.0, 7)
            qd[1] = -0.0
            tau = rng.normal(0, 2.0, 7)
            fast, slow = plant._terms_at_origins(q, qd, 0.0), plant.terms(q, qd, 0.0)
            assert _same(fast.wrenches, slow.wrenches) and _same(fast.external, slow.external)
            assert len(fast.friction) == len(slow.friction) == 1
            (Jf, lf), (Js, ls) = fast.friction[0], slow.friction[0]
            assert _same(Jf, Js)
            for a, b in zip((lf.P_t, lf.v_t, lf.F, lf.G, lf.band_slope, lf.band_edge),
                            (ls.P_t, ls.v_t, ls.F, ls.G, ls.band_slope, ls.band_edge)):
                assert _same(a, b)
            assert _same(fast.state.M, slow.state.M) and _same(fast.state.tau_bias, slow.state.tau_bias)
            assert _same(plant.solve(fast, tau)[0], plant.solve(slow, tau)[0])


def _jacobian_as_before(law, v_t, f_n):
    """FrictionLaw.jacobian as it was written with np.outer and np.eye (the replaced code)."""
    f_n = max(f_n, 0.0)
    speed = float(np.sqrt(float(v_t @ v_t)))
    phi = law.coefficient(speed, f_n)
    h = 1e-7 * speed
    slope = max((law.coefficient(speed + h, f_n) - law.coefficient(max(speed - h, 0.0), f_n)) / (2.0 * h), 0.0)
    u = v_t / speed
    uu = np.outer(u, u)
    return (phi / speed) * (np.eye(3) - uu) + slope * uu


def test_the_law_jacobian_is_the_one_of_np_outer():
    rng = np.random.default_rng(13)
    law = RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)
    for speed in (2e-4, 5e-2, 1.0):
        for _ in range(10):
            v_t = speed * rng.normal(0, 1.0, 3)
            v_t[rng.integers(3)] = float(rng.choice([0.0, -0.0]))
            f_n = float(rng.uniform(0.0, 50.0))
            assert _same(law.jacobian(v_t, f_n), _jacobian_as_before(law, v_t, f_n))


def test_a_linearisation_is_made_as_before_or_with_its_jacobian_function():
    """The fields' order (P_t, v_t, F, G, band_slope, band_edge), positional or by keyword,
    as before G could be left to a function; G None needs the function."""
    from forcecontrol.environments.base import FrictionLinearisation
    from forcecontrol.errors import ConfigError

    P, v, F, G = np.eye(3), np.zeros(3), np.zeros(3), 2.0 * np.eye(3)
    for lin in (FrictionLinearisation(P, v, F, G, 2.0, 1e-3),
                FrictionLinearisation(P_t=P, v_t=v, F=F, G=G, band_slope=2.0, band_edge=1e-3)):
        assert lin.G is G and lin.band_slope == 2.0 and lin.band_edge == 1e-3
    lazy = FrictionLinearisation(P, v, F, None, 2.0, 1e-3, jacobian=lambda: 3.0 * G)
    assert np.array_equal(lazy.G, 3.0 * G) and lazy.band_slope == 2.0
    with pytest.raises(ConfigError, match="FrictionLinearisation.G: expected a"):
        FrictionLinearisation(P, v, F, None, 2.0, 1e-3)
    with pytest.raises(ConfigError, match="expected band_slope"):
        FrictionLinearisation(P, v, F, G)

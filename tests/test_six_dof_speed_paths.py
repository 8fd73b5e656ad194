"""The cheaper paths of the force-control laws and the contacts, each against the expression
it replaced, bit for bit: ``A.dot(x)`` for ``A @ x`` on whole C- and F-ordered arrays and
their transposes (the laws' gains, M, J, R_c, T), the quaternion error's kernel on a law's
own rotations (``direct._orientation_error``), and the friction linearisation made from
the law (``FrictionLinearisation.of_law``)."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control.direct import _orientation_error
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.environments.base import FrictionLinearisation
from forcecontrol.environments.friction import Coulomb, RegularisedFriction, SetValuedFriction
from forcecontrol.spatial import exp_so3, quaternion_error_world


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


@pytest.mark.parametrize("shape", [(3, 3), (6, 7), (7, 7), (6, 6), (3, 7)])
def test_dot_is_matmul_on_whole_arrays(shape):
    rng = np.random.default_rng(16)
    for _ in range(300):
        A = rng.normal(0.0, 1.0, shape) * 10.0 ** rng.uniform(-3, 3)
        x = rng.normal(0.0, 1.0, shape[1]) * 10.0 ** rng.uniform(-3, 3)
        y = rng.normal(0.0, 1.0, shape[0])
        x[rng.integers(shape[1])] = -0.0
        for M in (A, np.asfortranarray(A)):
            assert _same(M.dot(x), M @ x)
            assert _same(M.T.dot(y), M.T @ y)
            assert _same(M.dot(x[: shape[1]]), M @ x[: shape[1]])  # a contiguous slice of a vector


def test_the_orientation_error_is_quaternion_error_world():
    rng = np.random.default_rng(17)
    H = np.eye(4)
    for angle in (0.0, 1e-9, 0.3, 2.0, np.pi - 1e-9):
        for _ in range(20):
            axis = rng.normal(0.0, 1.0, 3)
            H[:3, :3] = exp_so3(rng.normal(0.0, 1.5, 3))
            R_e = H[:3, :3]  # a strided view, as the model's frame rotation is
            R_r = exp_so3(angle * axis / np.linalg.norm(axis)) @ R_e
            assert _same(_orientation_error(R_e, R_r), quaternion_error_world(R_e, R_r))
            assert _same(_orientation_error(R_e, R_r.tolist()), quaternion_error_world(R_e, R_r))


@pytest.mark.parametrize("law", [RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3), Coulomb(mu=0.4, v_reg=2e-2)])
def test_the_linearisation_of_the_law_is_the_checked_one(law):
    rng = np.random.default_rng(18)
    c = PlaneContact("plane", "tip", normal=(0.3, -0.2, -0.9), point=(0.1, 0.2, 0.3), law=KelvinVoigt(2e4, 80.0),
                     friction=law)
    P = np.eye(3) - np.outer(c.normal, c.normal)
    for speed in (0.0, 2e-4, 5e-2, 1.0):  # zero, in the band, sliding
        pd = speed * rng.normal(0.0, 1.0, 3)
        f_n = float(rng.uniform(1.0, 50.0))
        lin = c._tangent_linearisation(P, pd, f_n)
        # the constructor with its checks, on the expressions of @
        v_t = P @ pd
        ref = FrictionLinearisation(P, v_t, law.force(v_t, f_n), None, law.band_slope(f_n), law.band_edge,
                                    jacobian=lambda v_t=v_t: P @ law.jacobian(v_t, f_n) @ P)
        assert type(lin) is FrictionLinearisation
        for field in ("P_t", "v_t", "F", "G"):
            assert _same(getattr(lin, field), getattr(ref, field)), field
        assert lin.band_slope == ref.band_slope and lin.band_edge == ref.band_edge

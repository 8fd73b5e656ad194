"""The shortcuts taken for speed give the numbers of the paths they stand for, bit for bit:
the reduced chip's plain-float normal forces, the contact spaces' normal space and offsets
taken together, and the settling time computed once per damping ratio."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.control.observers import normalized_settling_time
from forcecontrol.control.operational import ContactSpace
from forcecontrol.environments.friction import coulomb, coulomb_viscous, stiction
from forcecontrol.errors import ConfigError
from forcecontrol.reduction.actuator_array import ActuatorArray, SupportedChip
from forcecontrol.reduction.reduced_chip import ReducedChip
from forcecontrol.spatial import axis_angle_to_matrix

POSES = [(0.0, 0.0, 0.0), (0.3, -0.2, 0.4), (-0.9, 0.7, 1.0), (1.6, -2.5, -0.3)]  # the last outside the supports


def _same(a, b) -> bool:
    """Equal values and equal signs of zero."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))


@pytest.mark.parametrize("clamp", [True, False])
@pytest.mark.parametrize("fixed", [None, 2.0])
def test_normal_force_list_is_normal_forces(clamp, fixed):
    chip = SupportedChip(ActuatorArray.murphey_2x2(), 1.0, 0.1, coulomb(0.5), clamp_to_supports=clamp,
                         normal_force=fixed)
    assert chip.has_float_normal_forces
    for x, y, theta in POSES:
        assert _same(chip.normal_force_list(x, y), chip.normal_forces(np.array([x, y, theta])))


def test_normal_force_list_of_a_lattice_is_normal_forces():
    """More supports than the plain-float path takes: the list is the array's."""
    chip = SupportedChip(ActuatorArray.alternating_lattice(3, 1.0), 1.0, 0.1, coulomb(0.5))
    assert not chip.has_float_normal_forces
    for x, y, theta in POSES:
        assert _same(chip.normal_force_list(x, y), chip.normal_forces(np.array([x, y, theta])))


@pytest.mark.parametrize("law", [coulomb(0.8), stiction(0.8, 1.2), coulomb_viscous(0.8, 0.5)])
def test_the_reduced_chip_reads_a_supported_chips_forces_as_through_any_callable(law):
    chip = SupportedChip(ActuatorArray.murphey_2x2(), 1.0, 0.1, law, clamp_to_supports=True)
    fast = ReducedChip(ActuatorArray.murphey_2x2(), chip.normal_forces, law.mu, mu_s=law.mu_s, F_v=law.F_v)
    plain = ReducedChip(ActuatorArray.murphey_2x2(), lambda q: chip.normal_forces(q), law.mu, mu_s=law.mu_s, F_v=law.F_v)
    assert fast._normal_force_list is not None and plain._normal_force_list is None
    for q in POSES:
        for u in ((0.4, -0.7), (-0.2, 0.05)):
            for stuck in (0, 1, 3):
                a, b = fast.velocity(q, u, stuck), plain.velocity(q, u, stuck)
                assert _same(a[0], b[0]) and a[1] == b[1] and _same(a[2], b[2])


SPACES = [
    ContactSpace("a", ("n",), ((1.0, 0.0, 0.0),), expressed_in="frame"),
    ContactSpace("b", ("t", "u"), ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0)), offsets=((0.0, 0.0, 0.1), (0.0, 0.06, 0.05))),
    ContactSpace("c", ("v",), ((0.0, 1.0, 0.0),), expressed_in="frame", offsets=((0.2, 0.0, 0.05),)),
    ContactSpace("d", ("w",), ((0.0, 0.0, 1.0),)),
]


@pytest.mark.parametrize("space", SPACES, ids=lambda s: s.frame)
def test_normal_space_and_offsets_are_the_two_methods(space):
    R = axis_angle_to_matrix(np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25), 0.7)
    N, r_W = space.normal_space_and_offsets(R)
    assert _same(N, space.normal_space(R))
    if space.offsets is None:
        assert r_W is None and not np.any(space.offsets_in_world(R))
    else:
        assert _same(r_W, space.offsets_in_world(R))


def test_the_settling_time_is_checked_on_every_call_and_computed_once():
    first = normalized_settling_time(1.0)
    assert first == pytest.approx(5.8339, abs=5e-5)  # ζ = 1: 1 − (1 + x) e^(−x) at 2 %
    assert normalized_settling_time(1.0) == first
    # the bound (1 + x) e^(−x) = band at the value, by the closed form of the critically damped response
    assert (1.0 + first) * math.exp(-first) == pytest.approx(0.02, rel=1e-9)
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ConfigError, match="band"):
            normalized_settling_time(1.0, bad)
    with pytest.raises(ConfigError, match="damping_ratio"):
        normalized_settling_time(1.5)

"""SensorBank: a force sensor that feels one contact at its own frame reads it without the
sum over its sources, and gives what that sum gives (zero plus the wrench), bit for bit."""

from __future__ import annotations

import numpy as np

from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.robots import chiaverini_2link
from forcecontrol.sim import EncoderSpec, ForceSensorSpec, Plant
from forcecontrol.sim.sensor_bank import SensorBank


def test_one_contact_at_the_sensor_frame_reads_as_the_sum_of_its_sources():
    robot = chiaverini_2link()
    q, qd = np.array([-0.6, 1.6]), np.array([0.3, -0.2])
    n = np.array([1.0, 0.0, 0.0])
    p = robot.frame_state(q, qd, "tip").p
    spec = ForceSensorSpec("ft", "tip", noise_std=(0.05, 0.05, 0.0, 0.0, 0.0, 0.01))
    for depth in (-1e-3, 0.0, 2e-3):  # apart, touching, pressing
        plant = Plant(robot, [PlaneContact("wall", "tip", normal=n, point=p - depth * n, law=KelvinVoigt(1e4, 30.0))])
        banks = [SensorBank(plant, EncoderSpec(), [spec], (), 1e-3, 5) for _ in range(2)]
        assert banks[0]._plans[0][4] == 0  # the one-contact reading is the one under test
        banks[1]._plans = tuple(plan[:4] + (None,) for plan in banks[1]._plans)  # the sum over the sources
        terms = plant.terms(q, qd, 0.0, ("tip",))
        assert (depth > 0.0) == bool(np.any(terms.wrenches[0] != 0.0))
        for _ in range(3):
            a, b = (bank.measure(0.0, q, qd, terms, np.zeros((0, 6)), None).wrenches["ft"] for bank in banks)
            assert np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))

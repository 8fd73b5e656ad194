"""Every robot model states finite limits: position, velocity, effort, torque rate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.robots import BUILTIN_ROBOTS, LinearAxis, PinocchioRobot, PlanarArm, RobotModel, panda, puma560


def _models():
    return [f() for f in BUILTIN_ROBOTS.values()] + [LinearAxis(1.0)]


@pytest.mark.parametrize("robot", _models(), ids=lambda r: r.name)
def test_every_limit_is_finite_and_positive(robot):
    lo, hi = robot.q_limits
    for v in (lo, hi, robot.tau_limits, robot.qd_limits, robot.tau_rate_limits):
        assert v.shape == (robot.nq,) and np.all(np.isfinite(v))
    assert np.all(lo < hi)
    for v in (robot.tau_limits, robot.qd_limits, robot.tau_rate_limits):
        assert np.all(v > 0)
    assert np.all(robot.q_home >= lo) and np.all(robot.q_home <= hi)


def test_panda_limits_are_the_datasheet_and_libfranka_values():
    p = panda()
    np.testing.assert_allclose(p.tau_limits, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(p.qd_limits, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(p.tau_rate_limits, [1000.0] * 7)
    np.testing.assert_allclose(p.q_limits[1][3], -0.0698)
    # a mass-scaled copy keeps them
    np.testing.assert_allclose(p.scaled_inertia(1.5).tau_rate_limits, [1000.0] * 7)


def test_puma_limits_are_the_published_peak_torques():
    r = puma560()
    np.testing.assert_allclose(r.tau_limits, [97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    np.testing.assert_allclose(r.qd_limits, [math.pi] * 6)
    np.testing.assert_allclose(r.tau_rate_limits, np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3]) / 2e-3)


def test_planar_defaults_and_the_urdf_carries_them():
    arm = PlanarArm([0.5, 0.5], [1.0, 1.0])
    np.testing.assert_allclose(arm.q_limits[0], [-math.pi] * 2)
    np.testing.assert_allclose(arm.tau_limits, [500.0] * 2)
    pin_arm = PinocchioRobot(arm.to_urdf())
    np.testing.assert_allclose(pin_arm.q_limits[1], arm.q_limits[1])
    np.testing.assert_allclose(pin_arm.tau_limits, arm.tau_limits)
    np.testing.assert_allclose(pin_arm.qd_limits, arm.qd_limits)


@pytest.mark.parametrize("kw, field", [
    (dict(tau_limits=np.inf), "tau_limits"),
    (dict(tau_limits=0.0), "tau_limits"),
    (dict(qd_limits=-1.0), "qd_limits"),
    (dict(tau_rate_limits=np.nan), "tau_rate_limits"),
    (dict(q_limits=(1.0, -1.0)), "q_limits"),
    (dict(q_limits=(-np.inf, np.inf)), "q_limits"),
])
def test_an_infinite_or_inverted_limit_is_refused(kw, field):
    with pytest.raises(ConfigError, match=field):
        PlanarArm([0.5, 0.5], [1.0, 1.0], **kw)


def test_a_model_without_limits_cannot_be_instantiated():
    class NoLimits(RobotModel):  # states no limits: abstract
        nq, name = 1, "x"
        frame_names = ()
        joint_damping = np.zeros(1)
        gravity = np.zeros(3)

        def state(self, q, qd, frames=()):
            raise NotImplementedError

        def scaled_inertia(self, factor):
            return self

        def potential_energy(self, q):
            return 0.0

    with pytest.raises(TypeError, match="q_limits"):
        NoLimits()


def test_a_home_pose_outside_the_joint_limits_is_refused_naming_the_joint():
    """An explicit q_home is checked against the limits as the default is clipped to them."""
    with pytest.raises(ConfigError, match=r"q_home: expected each joint within its limits, got q_home\[0\] = 5 outside"):
        panda(q_home=[5.0] * 7)
    home = panda().q_home
    np.testing.assert_array_equal(panda(q_home=home).q_home, home)

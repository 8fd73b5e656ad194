"""Newton inverse kinematics: it reaches a pose the forward kinematics gives, and refuses
one out of reach."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.robots import panda
from forcecontrol.robots.ik import solve_pose


def test_solve_pose_reaches_a_forward_kinematics_pose():
    robot = panda()
    q_target = robot.q_home + np.array([0.1, -0.2, 0.15, 0.2, -0.1, 0.1, 0.3])
    fs = robot.frame_state(q_target, np.zeros(7), "panda_hand_tcp")
    q = solve_pose(robot, robot.q_home, "panda_hand_tcp", fs.p, fs.R)
    got = robot.frame_state(q, np.zeros(7), "panda_hand_tcp")
    np.testing.assert_allclose(got.p, fs.p, atol=1e-9)
    np.testing.assert_allclose(got.R, fs.R, atol=1e-9)


def test_solve_pose_refuses_a_pose_out_of_reach():
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), "panda_hand_tcp")
    with pytest.raises(ConfigError, match="not reached"):
        solve_pose(robot, robot.q_home, "panda_hand_tcp", fs.p + np.array([5.0, 0.0, 0.0]), fs.R)

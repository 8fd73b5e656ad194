"""PinocchioRobot on the built-in URDFs: finite differences, frames on any link, armature,
energy, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from forcecontrol.errors import ConfigError, ModelError, UnknownNameError
from forcecontrol.robots import PinocchioRobot, panda, puma560
from forcecontrol.robots.builtin import PUMA560_ARMATURE, urdf_path


def _fd(robot, q, qd, frame, eps=1e-6):
    n = robot.nq
    J = np.zeros((6, n))
    R0 = robot.frame_state(q, qd, frame).R
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = eps
        fp, fm = robot.frame_state(q + dq, qd, frame), robot.frame_state(q - dq, qd, frame)
        J[:3, j] = (fp.p - fm.p) / (2 * eps)
        W = (fp.R - fm.R) / (2 * eps) @ R0.T
        J[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
    Jdqd = (robot.frame_state(q + eps * qd, qd, frame).J - robot.frame_state(q - eps * qd, qd, frame).J) / (2 * eps) @ qd
    return J, Jdqd


@pytest.mark.parametrize("make, frames", [(panda, ("panda_link4", "panda_hand_tcp")), (puma560, ("link3", "wrist", "ee"))])
def test_jacobian_and_drift_equal_finite_differences(make, frames):
    robot = make()
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = robot.q_home + rng.normal(0, 0.3, robot.nq)
        qd = rng.normal(0, 1.0, robot.nq)
        for f in frames:
            J_fd, Jdqd_fd = _fd(robot, q, qd, f)
            fs = robot.frame_state(q, qd, f)
            np.testing.assert_allclose(fs.J, J_fd, atol=1e-7)
            np.testing.assert_allclose(fs.Jdqd, Jdqd_fd, atol=1e-6)


def test_a_control_point_anywhere_on_link_3_of_the_puma():
    robot = puma560(extra_frames={"elbow_pad": ("link3", (0.1, 0.05, 0.2))})
    q = robot.q_home + 0.2
    base = robot.frame_state(q, np.zeros(6), "link3")
    pad = robot.frame_state(q, np.zeros(6), "elbow_pad")
    np.testing.assert_allclose(pad.p, base.p + base.R @ [0.1, 0.05, 0.2], atol=1e-12)
    assert np.all(pad.J[:, 3:] == 0.0), "a point on link 3 does not move with joints 4–6"
    J_fd, _ = _fd(robot, q, np.zeros(6), "elbow_pad")
    np.testing.assert_allclose(pad.J, J_fd, atol=1e-7)


def test_armature_adds_to_the_mass_matrix_diagonal():
    q = puma560().q_home
    with_rotors = puma560().state(q, np.zeros(6)).M
    without = puma560(armature=0.0).state(q, np.zeros(6)).M
    np.testing.assert_allclose(np.diag(with_rotors - without), PUMA560_ARMATURE, atol=1e-12)
    np.testing.assert_allclose(with_rotors - without - np.diag(PUMA560_ARMATURE), 0.0, atol=1e-12)


def test_placeholder_effort_limits_need_explicit_values():
    """The PUMA URDF's effort 1e6 is a placeholder: a bare load refuses it, naming the joint;
    puma560() gives the published peak torques."""
    with pytest.raises(ModelError, match="joint1.*effort = 1e\\+06"):
        PinocchioRobot(urdf_path("puma560"))
    np.testing.assert_allclose(puma560().tau_limits, [97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    np.testing.assert_allclose(panda().tau_limits, [87, 87, 87, 87, 12, 12, 12])


def test_panda_free_motion_conserves_energy():
    robot = panda(joint_damping=0.0)

    def f(_t, x):
        st = robot.state(x[:7], x[7:])
        return np.concatenate([x[7:], robot.forward_dynamics(st, np.zeros(7))])

    x0 = np.concatenate([robot.q_home, 0.5 * np.ones(7)])
    sol = solve_ivp(f, (0.0, 0.5), x0, rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 0.5, 11))
    E = [robot.kinetic_energy(robot.state(x[:7], x[7:])) + robot.potential_energy(x[:7]) for x in sol.y.T]
    assert np.ptp(E) < 1e-7 * max(1.0, abs(E[0]))


def test_errors_name_what_is_wrong(tmp_path):
    with pytest.raises(UnknownNameError, match="'hand' is not a frame of robot 'panda'"):
        panda().state(panda().q_home, np.zeros(7), ["hand"])
    with pytest.raises(ConfigError, match="parent frame 'link9'"):
        puma560(extra_frames={"x": ("link9", (0, 0, 0))})
    with pytest.raises(ConfigError, match="joint_damping: expected a vector of 7"):
        panda(joint_damping=[1.0, 2.0])
    with pytest.raises(ConfigError, match="coulomb_friction: expected non-negative"):
        panda(coulomb_friction=-0.1)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    with pytest.raises(ModelError, match="^urdf: could not parse the robot description"):
        PinocchioRobot(bad)
    with pytest.raises(ModelError, match="no such file"):
        PinocchioRobot(tmp_path / "missing.urdf")
    assert urdf_path("panda").is_file()


@pytest.mark.parametrize("make", [panda, lambda: __import__("forcecontrol.robots", fromlist=["x"]).chiaverini_2link()])
def test_scaled_inertia_models_a_mass_error(make):
    robot = make()
    wrong = robot.scaled_inertia(1.2)
    q = robot.q_home + 0.3
    qd = np.full(robot.nq, 0.4)
    a, b = robot.state(q, qd), wrong.state(q, qd)
    arm = getattr(robot, "model", None)
    rotor = np.diag(arm.armature) if arm is not None else 0.0
    np.testing.assert_allclose(b.M - rotor, 1.2 * (a.M - rotor), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.g, 1.2 * a.g, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.tau_bias - robot.joint_damping * qd, 1.2 * (a.tau_bias - robot.joint_damping * qd), rtol=1e-10, atol=1e-12)
    with pytest.raises(ConfigError, match="mass scale"):
        robot.scaled_inertia(0.0)


def test_joint_coulomb_friction_comes_from_the_urdf_and_stays_out_of_h():
    """<dynamics friction> as published: the PUMA's [CA94] values scaled to the link side,
    written out here from docs/robot-models.md; an override replaces them; a copy with an
    inertia error keeps them; h carries only the viscous term."""
    np.testing.assert_allclose(puma560().joint_coulomb_friction, [25.984, 10.620, 6.3642, 1.0683, 0.85445, 0.55444],
                               rtol=1e-12)
    assert panda(coulomb_friction=0.0).joint_coulomb_friction.tolist() == [0.0] * 7
    robot = puma560()
    np.testing.assert_array_equal(robot.scaled_inertia(1.1).joint_coulomb_friction, robot.joint_coulomb_friction)
    q, qd = robot.q_home, np.full(6, 0.3)
    without = puma560(coulomb_friction=0.0).state(q, qd).tau_bias
    np.testing.assert_array_equal(robot.state(q, qd).tau_bias, without)

"""The control step's state without snapshots (``PinocchioRobot.control_state``): the same
numbers, bit for bit, as ``PinocchioRobot.state``, and the impedance law on it the same
torque as on a kept state."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from forcecontrol.control import ImpedanceControl, Reference
from forcecontrol.control.signals import Observation
from forcecontrol.robots import panda, puma560

FRAMES = ("panda_hand_tcp", "panda_link4")


def _panda_cases(count: int = 5):
    rng = np.random.default_rng(16)
    lo, hi = panda().q_limits
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.normal(0.0, 1.0, 7)


@pytest.mark.parametrize("robot", [panda(), puma560(), panda(armature=0.05, joint_damping=0.0)],
                         ids=["panda", "puma560", "panda-undamped-armature"])
def test_the_inertia_is_exactly_symmetric(robot):
    # control_state reads M through its transpose view: only the same bits if M = Mᵀ exactly
    rng = np.random.default_rng(5)
    lo, hi = robot.q_limits
    for _ in range(50):
        q, qd = rng.uniform(lo, hi), rng.normal(0.0, 2.0, robot.nq)
        pin.computeAllTerms(robot.model, robot.data, q, qd)
        assert np.array_equal(robot.data.M, robot.data.M.T)


@pytest.mark.parametrize("robot", [panda(), panda(joint_damping=0.0)], ids=["damped", "undamped"])
def test_the_control_state_is_the_state(robot):
    for q, qd in _panda_cases():
        kept = robot.state(q, qd, FRAMES)
        now = robot.control_state(q, qd, FRAMES)
        for name in ("q", "qd", "M", "tau_bias", "g"):
            a, b = getattr(kept, name), getattr(now, name)
            assert a.shape == b.shape and np.array_equal(a, b), name
        assert now.M.flags.c_contiguous  # the layout of the kept copy (the same BLAS kernel)
        assert list(now.frames) == list(FRAMES)
        for name in FRAMES:
            for a, b in zip(kept.frames[name], now.frames[name]):
                assert np.array_equal(a, b)
        # the state of a second call is still the first's: its own arrays
        M = kept.M.copy()
        robot.state(q + 0.1, qd, FRAMES)
        assert np.array_equal(kept.M, M)


def test_the_control_state_refuses_a_wrong_shape():
    with pytest.raises(ValueError, match="q, qd: expected vectors of 7 entries"):
        panda().control_state(np.zeros(6), np.zeros(7))


def test_the_impedance_law_on_the_control_state_is_the_law_on_a_kept_state():
    robot = panda()
    ctrl = ImpedanceControl(robot, "panda_hand_tcp", K_Mp=2.0, K_Dp=200.0, K_Pp=1000.0, K_Mo=0.2, K_Do=8.0, K_Po=40.0,
                            null_stiffness=25.0, null_damping=10.0)
    for q, qd in _panda_cases():
        fs = robot.frame_state(q, qd, "panda_hand_tcp")
        ref = Reference(p_d=fs.p + 0.01, R_d=fs.R, v_d=np.array([0.1, 0.0, -0.05]))
        h = np.array([1.0, -2.0, 10.0, 0.1, 0.0, -0.2])
        obs = Observation(0.0, q, qd, {"ft": h})
        tau = ctrl.compute(0.0, obs, ref)
        # eq. 41 on robot.state (the kept snapshot), in the law's order of operations
        st = robot.state(q, qd, ctrl.frames)
        kept_fs = st.frames["panda_hand_tcp"]
        a = ctrl.task_acceleration(kept_fs, ref, ctrl.K_P, ctrl.K_D, ctrl.K_M_inv, h)
        expected = st.M @ ctrl.resolve(st, kept_fs, a)
        expected += st.tau_bias
        expected += kept_fs.J.T @ h
        assert np.array_equal(tau, expected)

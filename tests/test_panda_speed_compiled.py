"""The impedance law compiled by numba (``ImpedanceControl.compiled = True``): the numpy
path's torque to 1e-12 on every branch of eq. 10 (redundant with the null-space term, damped
least squares, the square inverse), the same errors, and its choice checked."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control import ImpedanceControl, Reference
from forcecontrol.control.signals import Observation
from forcecontrol.errors import ConfigError, ControllerError, ShapeError
from forcecontrol.robots import PlanarArm, panda, puma560
from forcecontrol.spatial import matrix_from_quat

pytest.importorskip("numba")

GAINS = dict(K_Mp=2.0, K_Dp=200.0, K_Pp=1000.0, K_Mo=0.2, K_Do=8.0, K_Po=40.0)
TOL = 1e-12


def _cases():
    yield "panda-null-space", panda(), "panda_hand_tcp", dict(null_stiffness=25.0, null_damping=10.0)
    yield "panda-position-rows-damped", panda(), "panda_hand_tcp", dict(task_rows=(0, 1, 2), damping=0.05)
    yield "panda-undamped-joints", panda(joint_damping=0.0), "panda_hand_tcp", dict(task_rows=(0, 1, 2, 5))
    yield "puma-square", puma560(), "ee", {}
    yield "planar-state", _planar(), "tip", dict(K_Mo=1.0, K_Po=1.0)


def _planar() -> PlanarArm:
    # the Python state (compiled=False): the law's kernel on a read-only state, no other kernel
    return PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1.0 / 48] * 2, compiled=False)


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_the_compiled_law_is_the_numpy_law(case):
    _, robot, frame, task = case
    ctrl = ImpedanceControl(robot, frame, **{**GAINS, **task})
    rng = np.random.default_rng(12)
    lo, hi = robot.q_limits
    for _ in range(6):
        q = np.clip(robot.q_home + rng.normal(0.0, 0.3, robot.nq), lo, hi)
        qd = rng.normal(0.0, 0.5, robot.nq)
        fs = robot.frame_state(q, qd, frame)
        # a desired frame off the current one in position and orientation, moving
        Q = rng.normal(0.0, 1.0, 4) * [1.0, 0.2, 0.2, 0.2] + [3.0, 0.0, 0.0, 0.0]
        ref = Reference(p_d=fs.p + rng.normal(0.0, 0.02, 3), R_d=matrix_from_quat(Q / np.linalg.norm(Q)) @ fs.R,
                        v_d=rng.normal(0.0, 0.1, 3), a_d=rng.normal(0.0, 0.5, 3), w_d=rng.normal(0.0, 0.2, 3),
                        wd_d=rng.normal(0.0, 0.5, 3))
        obs = Observation(0.0, q, qd, {"ft": rng.normal(0.0, 5.0, 6)})
        ctrl.compiled = False
        tau_numpy = ctrl.compute(0.0, obs, ref)
        ctrl.compiled = True
        tau = ctrl.compute(0.0, obs, ref)
        scale = max(1.0, float(np.max(np.abs(tau_numpy))))
        assert np.max(np.abs(tau - tau_numpy)) <= TOL * scale
        assert not np.array_equal(ctrl.compute(0.0, obs, Reference(p_d=ref.p_d + 0.01, R_d=ref.R_d)), tau)


def test_a_singular_square_jacobian_stops_both_paths_alike():
    robot = _planar()
    q = np.zeros(2)  # stretched out along x: J's x row is exactly zero
    ctrl = ImpedanceControl(robot, "tip", **GAINS)
    fs = robot.frame_state(q, np.zeros(2), "tip")
    obs, ref = Observation(0.0, q, np.zeros(2), {"ft": np.zeros(6)}), Reference(p_d=fs.p, R_d=fs.R)
    for compiled in (False, True):
        ctrl.compiled = compiled
        ctrl.reset(obs)
        with pytest.raises(ControllerError, match="task Jacobian: expected an invertible matrix"):
            ctrl.step(0.0, obs, ref)


def test_the_choice_is_checked():
    robot = panda()
    ctrl = ImpedanceControl(robot, "panda_hand_tcp", **GAINS)
    assert ctrl.compiled is False  # the numpy path unless asked
    with pytest.raises(ConfigError, match="compiled: expected True or False, got 'yes'"):
        ctrl.compiled = "yes"  # type: ignore[assignment]
    euler = ImpedanceControl(robot, "panda_hand_tcp", orientation="ZYX", **GAINS)
    with pytest.raises(ConfigError, match="compiled: the compiled law takes the quaternion orientation error"):
        euler.compiled = True
    variable = ImpedanceControl(robot, "panda_hand_tcp", damping=0.1, singular_region=0.05, **GAINS)
    with pytest.raises(ConfigError, match="compiled: the compiled law takes a constant damping"):
        variable.compiled = True
    ctrl.compiled = True
    q = robot.q_home
    obs = Observation(0.0, q, np.zeros(7), {"ft": np.zeros(6)})
    with pytest.raises(ShapeError, match=r"\(3,\) vector"):
        ctrl.compute(0.0, obs, Reference(p_d=np.zeros(4)))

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
    yield "panda-null-space-damped", panda(), "panda_hand_tcp", dict(null_stiffness=25.0, null_damping=10.0,
                                                                      damping=0.05)
    yield "puma-square", puma560(), "ee", {}
    yield "puma-square-damped", puma560(), "ee", dict(damping=0.05)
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
    with pytest.raises(ShapeError, match=r"reference.p_d: expected a \(3,\) vector"):
        ctrl.compute(0.0, obs, Reference(p_d=np.zeros(4)))
    # the settings are public attributes: changed after compiled = True, the step refuses them
    ref = Reference(p_d=robot.frame_state(q, np.zeros(7), "panda_hand_tcp").p)
    ctrl.orientation = "ZYX"
    with pytest.raises(ConfigError, match="compiled: the compiled law takes the quaternion orientation error"):
        ctrl.compute(0.0, obs, ref)
    ctrl.orientation, ctrl.damping, ctrl.singular_region = "quaternion", 0.1, 0.05
    with pytest.raises(ConfigError, match="compiled: the compiled law takes a constant damping"):
        ctrl.compute(0.0, obs, ref)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_each_branch_of_the_quaternion_extraction(axis):
    """E = R_d R_eᵀ turned by 179° about x, y or z: the trace is not E's largest diagonal
    entry, so Shepperd's method takes the x, y or z branch (the random cases take w)."""
    robot = panda()
    ctrl = ImpedanceControl(robot, "panda_hand_tcp", **GAINS)
    q, qd = robot.q_home, np.zeros(7)
    fs = robot.frame_state(q, qd, "panda_hand_tcp")
    half = np.deg2rad(179.0) / 2.0
    Q = np.array([np.cos(half), 0.0, 0.0, 0.0])
    Q[1 + axis] = np.sin(half)
    Q[1 + (axis + 1) % 3] = 0.05  # off the principal axis: every entry of the error is nonzero
    ref = Reference(p_d=fs.p, R_d=matrix_from_quat(Q / np.linalg.norm(Q)) @ fs.R)
    obs = Observation(0.0, q, qd, {"ft": np.zeros(6)})
    tau_numpy = ctrl.compute(0.0, obs, ref)
    ctrl.compiled = True
    tau = ctrl.compute(0.0, obs, ref)
    assert np.max(np.abs(tau - tau_numpy)) <= TOL * max(1.0, float(np.max(np.abs(tau_numpy))))


def test_a_subclass_that_redefines_state_is_read_on_both_paths():
    """A model error or a fault injected by redefining state() (here a bias torque off by 1 N m)
    reaches the law: the fast arrays of PinocchioRobot would bypass it."""
    base = panda()

    class Biased(type(base)):  # type: ignore[misc]
        def state(self, q, qd, frames=(), *, dynamics=True):
            st = super().state(q, qd, frames, dynamics=dynamics)
            return st._replace(tau_bias=st.tau_bias + 1.0, g=st.g)

    robot = panda()
    robot.__class__ = Biased  # panda() builds a PinocchioRobot: the same robot, state() redefined
    q, qd = robot.q_home, np.zeros(7)
    ref = Reference(p_d=base.frame_state(q, qd, "panda_hand_tcp").p)
    obs = Observation(0.0, q, qd, {"ft": np.zeros(6)})
    tau_true = ImpedanceControl(base, "panda_hand_tcp", **GAINS).compute(0.0, obs, ref)
    biased = ImpedanceControl(robot, "panda_hand_tcp", **GAINS)
    for compiled in (False, True):
        biased.compiled = compiled
        assert np.allclose(biased.compute(0.0, obs, ref) - tau_true, 1.0, rtol=0.0, atol=1e-9)


def test_a_nan_state_is_a_non_finite_torque_on_both_paths():
    from forcecontrol.errors import NonFiniteCommand

    robot = panda()
    ctrl = ImpedanceControl(robot, "panda_hand_tcp", **GAINS)
    q = robot.q_home.copy()
    obs0 = Observation(0.0, q, np.zeros(7), {"ft": np.zeros(6)})
    ref = Reference(p_d=robot.frame_state(q, np.zeros(7), "panda_hand_tcp").p)
    q_bad = q.copy()
    q_bad[3] = np.nan
    from forcecontrol.control.safety import SafetyLayer

    for compiled in (False, True):  # the guard holds the last finite joint reading: a finite torque, q's
        ctrl.compiled = compiled
        ctrl.safety = SafetyLayer()
        ctrl.reset(obs0)
        held = ctrl.step(0.0, Observation(0.0, q_bad, np.zeros(7), {"ft": np.zeros(6)}), ref)
        assert ctrl.sample_ok is False and np.all(np.isfinite(held))
        ctrl.reset(obs0)
        np.testing.assert_allclose(held, ctrl.step(0.0, obs0, ref), rtol=0, atol=1e-12)
    for compiled in (False, True):  # without the guard the law's own torque is refused
        ctrl.compiled = compiled
        ctrl.safety = SafetyLayer.disabled()
        ctrl.reset(obs0)
        with pytest.raises(NonFiniteCommand):
            ctrl.step(0.0, Observation(0.0, q_bad, np.zeros(7), {"ft": np.zeros(6)}), ref)

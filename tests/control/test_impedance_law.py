"""ImpedanceControl on the Panda against an independent, straightforward computation of its
law (Siciliano & Villani 2000, eqs 10, 41-43): numpy on raw Pinocchio calls, explicit
inverses in place of Cholesky, scipy's quaternion in place of Shepperd's method, over random
states, for the quaternion and Euler orientation errors, the redundant null-space term on and
off, damped least squares on and off, all six rows and a subset."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from forcecontrol.control import ImpedanceControl, Reference
from forcecontrol.control.signals import Observation
from forcecontrol.errors import ShapeError
from forcecontrol.robots import panda
from forcecontrol.spatial import euler_rate_matrix, euler_rate_matrix_dot, matrix_to_euler

FRAME = "panda_hand_tcp"
#: full (non-diagonal) translational blocks, so that a gain's off-diagonal terms count
GAINS = dict(K_Mp=np.diag([2.0, 3.0, 4.0]), K_Dp=[[200.0, 5.0, 0.0], [5.0, 180.0, 0.0], [0.0, 0.0, 150.0]],
             K_Pp=[[1000.0, 10.0, 0.0], [10.0, 900.0, 0.0], [0.0, 0.0, 800.0]], K_Mo=0.2, K_Do=8.0, K_Po=40.0)
NULL = dict(null_stiffness=25.0, null_damping=10.0)
#: |τ − τ_ref| ≤ RTOL max |τ_ref|: the two computations differ by rounding only
RTOL = 1e-12


@pytest.fixture(scope="module")
def robot():
    return panda()


def _block(Kp, Ko, rows):
    K = np.zeros((6, 6))
    K[:3, :3] = np.broadcast_to(Kp, (3, 3)) if np.ndim(Kp) == 2 else np.asarray(Kp) * np.eye(3)
    K[3:, 3:] = np.asarray(Ko) * np.eye(3)
    return K[np.ix_(rows, rows)]


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def reference_torque(robot, q, qd, h, ref, *, orientation, rows, damping, null):
    """τ of eqs 41-43 and 10, written out step by step."""
    model, data = robot.model, robot.data
    fid = robot.frame_id(FRAME)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    pin.computeAllTerms(model, data, q, qd)
    oMf = pin.updateFramePlacement(model, data, fid)
    J = pin.getFrameJacobian(model, data, fid, lwa).copy()
    Jdqd = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector.copy()
    M, nle = data.M.copy(), data.nle.copy()
    p_e, R_e = oMf.translation.copy(), oMf.rotation.copy()
    v = J @ qd
    K_M = _block(GAINS["K_Mp"], GAINS["K_Mo"], list(range(6)))
    K_D = _block(GAINS["K_Dp"], GAINS["K_Do"], list(range(6)))
    K_P = _block(GAINS["K_Pp"], GAINS["K_Po"], list(range(6)))
    e, ed, y, h_eq = np.zeros(6), np.zeros(6), np.zeros(6), h.copy()
    e[:3], ed[:3], y[:3] = ref.p_d - p_e, ref.v_d - v[:3], ref.a_d
    if orientation == "quaternion":
        x, y_, z, w = Rotation.from_matrix(ref.R_d @ R_e.T).as_quat()
        e[3:] = np.sign(w) * np.array([x, y_, z]) if w != 0 else [x, y_, z]  # the η ≥ 0 representative
        ed[3:], y[3:] = ref.w_d - v[3:], ref.wd_d
    else:
        phi_e = matrix_to_euler(R_e, orientation)
        phi_d = phi_e + _wrap(matrix_to_euler(ref.R_d, orientation) - phi_e)
        T_e, T_d = euler_rate_matrix(phi_e, orientation), euler_rate_matrix(phi_d, orientation)
        phid_e = np.linalg.inv(T_e) @ v[3:]
        phid_d = np.linalg.inv(T_d) @ ref.w_d
        phidd_d = np.linalg.inv(T_d) @ (ref.wd_d - euler_rate_matrix_dot(phi_d, phid_d, orientation) @ phid_d)
        e[3:], ed[3:], y[3:] = phi_d - phi_e, phid_d - phid_e, phidd_d
        h_eq[3:] = T_e.T @ h[3:]
    ix = np.ix_(rows, rows)
    y_task = y[rows] + np.linalg.inv(K_M[ix]) @ (K_D[ix] @ ed[rows] + K_P[ix] @ e[rows] - h_eq[rows])
    if orientation != "quaternion":
        y[rows] = y_task
        y[3:] = T_e @ y[3:] + euler_rate_matrix_dot(phi_e, phid_e, orientation) @ phid_e
        y_task = y[rows]
    J_t = J[rows]
    r = y_task - Jdqd[rows]
    if len(rows) == robot.nq and not damping:
        alpha = np.linalg.inv(J_t) @ r
    else:
        J_pinv = J_t.T @ np.linalg.inv(J_t @ J_t.T + damping**2 * np.eye(len(rows)))
        alpha = J_pinv @ r
        if null:
            q0dd = NULL["null_stiffness"] * (robot.q_home - q) - NULL["null_damping"] * qd
            alpha = alpha + (np.eye(robot.nq) - J_pinv @ J_t) @ q0dd
    return M @ alpha + nle + robot.joint_damping * qd + J.T @ h


CASES = [
    (orientation, rows, damping, null)
    for orientation in ("quaternion", "ZYX", "ZYZ")
    for rows in ((0, 1, 2, 3, 4, 5), (0, 1, 2), (0, 2, 4))
    for damping in (0.0, 0.05)
    for null in (False, True)
    if orientation == "quaternion" or rows != (0, 2, 4)  # an Euler error needs all three rotational rows
]


@pytest.mark.parametrize("orientation, rows, damping, null", CASES)
def test_the_torque_is_the_law_computed_independently(robot, orientation, rows, damping, null):
    ctrl = ImpedanceControl(robot, FRAME, orientation=orientation, task_rows=rows, damping=damping,
                            **(NULL if null else {}), **GAINS)
    rng = np.random.default_rng(CASES.index((orientation, rows, damping, null)))
    for _ in range(8):
        q = robot.q_home + rng.normal(0.0, 0.3, robot.nq)
        qd = rng.normal(0.0, 0.5, robot.nq)
        # the desired pose of another random configuration: errors of tens of degrees
        R_d = robot.frame_state(q + rng.normal(0.0, 0.4, robot.nq), qd, FRAME).R.copy()
        ref = Reference(p_d=robot.frame_state(q, qd, FRAME).p + rng.normal(0.0, 0.05, 3), R_d=R_d,
                        v_d=rng.normal(0.0, 0.1, 3), a_d=rng.normal(0.0, 0.5, 3),
                        w_d=rng.normal(0.0, 0.1, 3), wd_d=rng.normal(0.0, 0.5, 3))
        h = rng.normal(0.0, 10.0, 6)
        obs = Observation(0.0, q, qd, {"ft": h})
        tau = ctrl.compute(0.0, obs, ref)
        tau_ref = reference_torque(robot, q, qd, h, ref, orientation=orientation, rows=list(rows),
                                   damping=damping, null=null)
        assert np.max(np.abs(tau - tau_ref)) <= RTOL * np.max(np.abs(tau_ref))


def test_a_gain_changed_in_place_raises_rather_than_going_stale(robot):
    ctrl = ImpedanceControl(robot, FRAME, **GAINS)
    q, qd = robot.q_home, np.zeros(robot.nq)
    obs = Observation(0.0, q, qd, {"ft": np.zeros(6)})
    ctrl.compute(0.0, obs, Reference(p_d=robot.frame_state(q, qd, FRAME).p))
    with pytest.raises(ValueError, match="read-only"):
        ctrl.K_P[0, 0] = 1.0


def test_a_posture_is_checked_against_the_joints_when_given(robot):
    """q_null, given to the constructor or assigned later, is an (n,) posture: another size
    is a ShapeError naming it at once, not a broadcast error when the null-space term first
    reads it (or none, where no term reads it)."""
    with pytest.raises(ShapeError, match="q_null"):
        ImpedanceControl(robot, FRAME, **GAINS, q_null=np.zeros(3))
    ctrl = ImpedanceControl(robot, FRAME, **GAINS)
    np.testing.assert_array_equal(ctrl.q_null, robot.q_home)
    with pytest.raises(ShapeError, match=r"q_null: expected a vector of 7 entries, got shape \(3,\)"):
        ctrl.q_null = np.zeros(3)
    ctrl.q_null = [0.1] * 7
    assert ctrl.q_null.shape == (7,) and ctrl.q_null.dtype == np.float64

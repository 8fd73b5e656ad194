"""The control laws' cheaper paths against the numpy expressions they stand for, bit for bit
(the signs of zeros included): the Kalman force loop's products with the measurement row
C = e_0, the pseudo-inverse of the null-space task, and the frame task's drive in plain floats."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control.multi_contact import pseudo_inverse
from forcecontrol.control.observers import ActiveObserver, ActiveObserverDesign, StateFeedbackLoop
from forcecontrol.errors import ConfigError


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def _design() -> ActiveObserverDesign:
    return ActiveObserverDesign(k_s=6000.0, K_2=20.0, dt=1.0 / 500.0, delay_steps=3, settling_time=0.23)


def _command_with_C(loop, x, P, r_prev, y, R, f_d):
    """Eqs 25-31 and 23-24 with the products with C as BLAS computes them."""
    C = loop._C
    x_pred = loop._Phi_closed @ x + loop._Gamma * r_prev
    P1 = loop._Phi @ P @ loop._Phi.T + loop._Q
    PCt = P1 @ C
    K = PCt / (float(C @ PCt) + R)
    x = x_pred + K * (y - float(C @ x_pred))
    P = P1 - K[:, None] * (C @ P1)
    u = loop.design.L_1 * f_d - float(loop._L @ x)
    return x, 0.5 * (P + P.T), u - loop._damping * float(loop._rate_row @ x)


@pytest.mark.parametrize("cls", [ActiveObserver, StateFeedbackLoop])
def test_the_first_entries_are_the_products_with_the_measurement_row(cls):
    # at rest on a zero force the estimate and covariance hold exact zeros of both signs
    # (the delay line's), where a product with C and a plain read differ by a −0
    rng = np.random.default_rng(16)
    loop = cls(_design())
    loop.reset(0.0)
    forces = np.concatenate([np.zeros(30), -np.zeros(10), rng.normal(0.0, 0.5, 60), np.zeros(20)])
    for k, y in enumerate(forces):
        x, P, r_prev = loop._x.copy(), loop._P.copy(), loop._r_prev
        f_d = 0.0 if k < 50 else 5.0
        f_star = loop.command(float(y), f_d)
        x_ref, P_ref, f_star_ref = _command_with_C(loop, x, P, r_prev, float(y), loop._R, f_d)
        assert _same(loop._x, x_ref) and _same(loop._P, P_ref) and _same(f_star, f_star_ref), k


@pytest.mark.parametrize("cls", [ActiveObserver, StateFeedbackLoop])
def test_negative_zeros_read_as_the_products_with_the_measurement_row_read_them(cls):
    # a run keeps P_1k free of −0 (Q's zeros are +0) and x̂'s −0 rare: inject them, in x̂
    # (with a negative r_{k−1}: Γ_0 r = −0), in P and in the entries of Q
    rng = np.random.default_rng(19)
    for k in range(200):
        loop = cls(_design())
        loop.reset(0.0)
        n = loop._x.size
        x = rng.normal(size=n) * (rng.random(n) < 0.5)
        x[rng.random(n) < 0.5] *= -1.0
        A = rng.normal(size=(n, n)) * (rng.random((n, n)) < 0.3)
        P = A @ A.T * (-1.0 if k % 2 else 1.0)
        loop._x, loop._P, loop._r_prev = x, P, -float(rng.random())
        loop._Q = -np.zeros((n, n)) if k % 3 else loop._Q
        x0, P0, r_prev, y = x.copy(), P.copy(), loop._r_prev, -0.0 if k % 4 else float(rng.normal())
        f_star = loop.command(y, 0.0)
        x_ref, P_ref, f_star_ref = _command_with_C(loop, x0, P0, r_prev, y, loop._R, 0.0)
        assert _same(loop._x, x_ref) and _same(loop._P, P_ref) and _same(f_star, f_star_ref), k


def test_a_measurement_row_other_than_the_force_is_refused():
    design = _design()
    design.C_r = np.ones_like(design.C_r)
    with pytest.raises(ConfigError, match="C_r"):
        StateFeedbackLoop(design)


def _pinv_cases():
    rng = np.random.default_rng(17)
    for k in range(400):
        rows = 1 + k % 3
        a = rng.normal(size=(rows, 6)) * 10.0 ** rng.integers(-4, 4)
        if k % 4 == 1 and rows > 1:  # dependent rows: a singular value below the cutoff
            a[-1] = 2.0 * a[0] + 1e-9 * rng.normal(size=6)
        if k % 4 == 2:  # zero columns, −0 entries
            a[:, rng.integers(0, 6, 2)] = 0.0
            a[0, rng.integers(0, 6)] = -0.0
        if k % 50 == 3:
            a[:] = 0.0
        yield a


def test_the_pseudo_inverse_is_numpys():
    for a in _pinv_cases():
        assert _same(pseudo_inverse(a, 1e-6), np.linalg.pinv(a, rcond=1e-6))


def test_the_frame_task_drive_is_the_numpy_expression():
    from forcecontrol.control import FrameTask, MultiContactForceControl
    from forcecontrol.control.signals import Reference
    from forcecontrol.scenarios import get_scenario
    from forcecontrol.spatial import axis_angle_to_matrix, quaternion_error_world

    setup = get_scenario("park-khatib-static").build()
    ctrl: MultiContactForceControl = setup.controller
    rng = np.random.default_rng(18)
    task = ctrl.frame_task
    assert isinstance(task, FrameTask)
    for k in range(50):
        q = setup.q0 + rng.normal(0.0, 0.05, 6)
        st = ctrl.model.control_state(q, rng.normal(0.0, 0.3, 6), ctrl.frames)
        fs = st.frames[task.frame]
        zero = -np.zeros(3) if k % 2 else np.zeros(3)
        ref = Reference(p_d=fs.p + rng.normal(0.0, 0.01, 3), v_d=zero, a_d=rng.normal(0.0, 1.0, 3),
                        R_d=axis_angle_to_matrix(rng.normal(size=3), 0.1) @ fs.R, w_d=rng.normal(0.0, 0.2, 3),
                        wd_d=zero)
        J_t, r_t = ctrl._frame_task_terms(st, ref)
        v_d, a_d = np.concatenate([ref.v_d, ref.w_d]), np.concatenate([ref.a_d, ref.wd_d])
        e = np.concatenate([ref.p_d - fs.p, quaternion_error_world(fs.R, ref.R_d)])
        S = task.selection(fs.R)
        a_t = S @ (a_d + task.K_D * (v_d - fs.v) + task.K_P * e)
        assert _same(J_t, S @ fs.J) and _same(r_t, a_t - S @ fs.Jdqd)


def test_the_float_cross_product_is_numpys():
    from forcecontrol.spatial.skew import cross

    rng = np.random.default_rng(20)
    shapes = [((3,), (3,)), ((1, 3), (3,)), ((3,), (2, 3)), ((2, 3), (2, 3)), ((1, 3), (4, 3)), ((4, 3), (1, 3)),
              ((12, 3), (3,)), ((0, 3), (3,))]
    for k in range(800):
        sa, sb = shapes[k % len(shapes)]
        a = rng.normal(size=sa) * 10.0 ** rng.integers(-150, 150, size=sa)
        b = rng.normal(size=sb) * 10.0 ** rng.integers(-150, 150, size=sb)
        if k % 3 == 0:
            a[rng.random(sa) < 0.3] = -0.0
            b[rng.random(sb) < 0.3] = -0.0
        if k % 7 == 0:
            b[rng.random(sb) < 0.2] = np.inf
        if k % 5 == 0 and a.ndim == 2:
            a = np.asfortranarray(a)  # a column slice of a wrench matrix, N[:3].T
        with np.errstate(all="ignore"):
            got, expected = cross(a, b), np.cross(a, b)
        assert _same(np.nan_to_num(got, nan=7.0), np.nan_to_num(expected, nan=7.0)) and got.flags.c_contiguous


def test_the_rotation_axis_is_normalised_as_np_linalg_norm_does():
    from forcecontrol.spatial.rotations import _axis_angle, axis_angle_to_matrix

    rng = np.random.default_rng(21)
    for k in range(300):
        axis = rng.normal(size=3) * 10.0 ** rng.integers(-10, 150, size=3)
        axis[rng.random(3) < 0.2] = -0.0
        if not np.any(axis):
            axis[1] = 3.0
        angle = float(rng.normal()) if k % 4 else (0.0, -0.0, np.pi)[k % 3]
        expected = _axis_angle(*(axis / np.linalg.norm(axis)).tolist(), angle)
        assert _same(axis_angle_to_matrix(axis, angle), expected)


def test_the_park_khatib_reference_keeps_its_arrays_only_while_their_numbers_hold():
    from forcecontrol.scenarios import get_scenario

    scenario = get_scenario("park-khatib-moving")
    kept = scenario.build().reference
    for t in (0.0, 0.0, 1.0, 1.3, 1.3, 1.0, 2.0):  # the turn moves from 0.8 s to 1.8 s
        a = kept(t)
        b = scenario.build().reference(t)  # made at its first call
        for name in ("R_d", "w_d", "wd_d", "h_d"):
            assert _same(getattr(a, name), getattr(b, name)), (t, name)
            assert not getattr(a, name).flags.writeable

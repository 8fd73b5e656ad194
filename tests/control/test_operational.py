"""Operational-space machinery of Park & Khatib 2005 (eqs 1–12), against independent truth:
explicit-inverse formulas, Pinocchio's articulated-body forward dynamics (which never forms A
or its inverse), finite differences, and the Jacobian of a frame placed at a contact point."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcecontrol.control.operational import (
    ContactSpace,
    DependentContactsError,
    check_contact_spaces,
    contact_jacobian,
    contact_names,
    contact_space_dynamics,
    kinematic_null_space_projector,
    point_contact_column,
)
from forcecontrol.errors import ConfigError
from forcecontrol.robots import PlanarArm, puma560
from forcecontrol.spatial import rot_x, rot_z

#: a contact point on PUMA link 3 (the paper's first contact) and two tool points beyond the
#: flange, where the tool meets the table and the board
PUMA = puma560(extra_frames={"link3_pad": ("link3", (0.2, 0.0, 0.05)), "tool_table": ("ee", (0.0, 0.0, 0.1)),
                             "tool_board": ("ee", (0.05, 0.0, 0.08))})
#: the paper's stack: a normal to link 3 (in its own frame) and, at the wrist point of the end
#: effector, the table (vertical) and the board (horizontal) normals in W. The wrist centre
#: carried by link 6 is the origin of frame ``link6``; the model's ``wrist`` frame is the same
#: point carried by link 3, whose Jacobian ignores joints 4–6.
PUMA_SPACES = (
    ContactSpace("link3_pad", ("link",), ((1.0, 0.0, 0.0),), expressed_in="frame"),
    ContactSpace("link6", ("table", "board"), ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0))),
)


def _offset_in(frame, point):
    s = PUMA.state(PUMA.q_home, np.zeros(6), (frame, point))
    return tuple(s.frame(frame).R.T @ (s.frame(point).p - s.frame(frame).p))


#: the same with the end-effector contacts at the tool points, away from the wrist centre,
#: and the link-3 contact point off the link3 frame
PUMA_SPACES_OFFSET = (
    ContactSpace("link3", ("link",), ((1.0, 0.0, 0.0),), expressed_in="frame", offsets=((0.2, 0.0, 0.05),)),
    ContactSpace("link6", ("table", "board"), ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0)),
                 offsets=(_offset_in("link6", "tool_table"), _offset_in("link6", "tool_board"))),
)
ARM = PlanarArm([0.5, 0.4, 0.3], [2.0, 1.5, 1.0], com=[0.25, 0.2, 0.15], inertias=[0.04, 0.02, 0.0075],
                joint_damping=[0.3, 0.2, 0.1], gravity=(0.0, -9.81, 0.0), extra_frames={"pad": (2, (0.2, 0.0))})
ARM_SPACES = (
    ContactSpace("pad", ("pad",), ((0.0, -1.0, 0.0),), expressed_in="frame"),
    ContactSpace("tip", ("wall",), ((1.0, 0.0, 0.0),)),
)
CASES = {"puma560": (PUMA, PUMA_SPACES), "puma560 offsets": (PUMA, PUMA_SPACES_OFFSET), "planar": (ARM, ARM_SPACES)}


def _configurations(robot, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield robot.q_home + rng.normal(0.0, 0.4, robot.nq) + (0.0 if robot.nq == 6 else np.array([0.4, 0.9, 0.8])), \
            rng.normal(0.0, 1.0, robot.nq)


def _frames(spaces):
    return tuple(s.frame for s in spaces)


def _forward_dynamics(robot, q, qd, tau):
    """q̈ of free motion by an algorithm that never forms A: Pinocchio's ABA for the PUMA
    (its armature included, joint friction F q̇ subtracted), LU on M for the planar arm."""
    if robot is PUMA:
        return pin.aba(robot.model, robot.model.createData(), q, qd, tau - robot.joint_damping * qd)
    st_ = robot.state(q, qd)
    return np.linalg.solve(st_.M, tau - st_.tau_bias)


@pytest.mark.parametrize("case", CASES)
def test_dynamically_consistent_inverse_and_projector(case):
    """J_c J̄_c = I, N_0ᵀ J_cᵀ = 0, and J̄_c from Cholesky equals the explicit-inverse formula
    A⁻¹ J_cᵀ (J_c A⁻¹ J_cᵀ)⁻¹ (eqs 8–10)."""
    robot, spaces = CASES[case]
    for q, qd in _configurations(robot, 10, seed=1):
        s = robot.state(q, qd, _frames(spaces))
        J_c, Jdqd_c = contact_jacobian(spaces, s)
        d = contact_space_dynamics(s, J_c, Jdqd_c)
        m = J_c.shape[0]
        np.testing.assert_allclose(J_c @ d.Jbar_c, np.eye(m), atol=1e-9)
        np.testing.assert_allclose(d.N0T @ J_c.T, 0.0, atol=1e-9)
        A_inv = np.linalg.inv(s.M)
        Lambda_explicit = np.linalg.inv(J_c @ A_inv @ J_c.T)
        Jbar_explicit = A_inv @ J_c.T @ Lambda_explicit
        scale = np.abs(Jbar_explicit).max()
        np.testing.assert_allclose(d.Jbar_c, Jbar_explicit, atol=1e-9 * scale)
        np.testing.assert_allclose(d.Lambda_c, Lambda_explicit, atol=1e-9 * np.abs(Lambda_explicit).max())
        np.testing.assert_allclose(d.N0T, np.eye(robot.nq) - J_c.T @ Jbar_explicit.T, atol=1e-9 * max(1.0, scale))
        # N_0ᵀ is a projector: idempotent
        np.testing.assert_allclose(d.N0T @ d.N0T, d.N0T, atol=1e-9)


@pytest.mark.parametrize("case", CASES)
def test_contact_space_inertia_is_the_response_of_the_forward_dynamics(case):
    """Λ_c⁻¹ = ∂ϑ̇_c/∂F_c (eq. 8): a contact-space force F applied as Γ = J_cᵀ F changes the
    contact accelerations by Λ_c⁻¹ F; the columns, from the articulated-body algorithm."""
    robot, spaces = CASES[case]
    for q, qd in _configurations(robot, 5, seed=2):
        s = robot.state(q, qd, _frames(spaces))
        J_c, Jdqd_c = contact_jacobian(spaces, s)
        d = contact_space_dynamics(s, J_c, Jdqd_c)
        base = J_c @ _forward_dynamics(robot, q, qd, np.zeros(robot.nq))
        m = J_c.shape[0]
        response = np.column_stack([J_c @ _forward_dynamics(robot, q, qd, J_c.T @ e) - base for e in np.eye(m)])
        np.testing.assert_allclose(np.linalg.inv(d.Lambda_c), response, atol=1e-9 * np.abs(response).max())


@pytest.mark.parametrize("case", CASES)
def test_equation_7_holds_under_the_forward_dynamics(case):
    """Λ_c ϑ̇_c + μ_c + p_c = F_c (eq. 7, free motion) for Γ = J_cᵀ F_c + N_0ᵀ Γ_0 (eq. 6),
    with ϑ̇_c = J_c q̈ + J̇_c q̇ from the forward dynamics: checks μ_c (eq. 11) and p_c (eq. 12);
    and a null-space torque N_0ᵀ Γ_0 leaves ϑ̇_c unchanged while the kinematic projector's
    (I − J_c⁺ J_c) Γ_0 does not."""
    robot, spaces = CASES[case]
    rng = np.random.default_rng(3)
    ratios = []
    for q, qd in _configurations(robot, 8, seed=3):
        s = robot.state(q, qd, _frames(spaces))
        J_c, Jdqd_c = contact_jacobian(spaces, s)
        d = contact_space_dynamics(s, J_c, Jdqd_c)
        F_c = rng.normal(0.0, 20.0, J_c.shape[0])
        Gamma_0 = rng.normal(0.0, 20.0, robot.nq)

        def theta_dot(tau):
            return J_c @ _forward_dynamics(robot, q, qd, tau) + Jdqd_c

        a_without = theta_dot(J_c.T @ F_c)
        a_with = theta_dot(J_c.T @ F_c + d.N0T @ Gamma_0)
        np.testing.assert_allclose(d.Lambda_c @ a_with + d.mu_c + d.p_c, F_c, atol=1e-8 * max(1.0, np.abs(F_c).max()))
        np.testing.assert_allclose(a_with, a_without, atol=1e-9 * max(1.0, np.abs(a_without).max()))
        N_kin = kinematic_null_space_projector(J_c)
        np.testing.assert_allclose(N_kin @ J_c.T, 0.0, atol=1e-10)  # kinematically it is a null-space projector
        # worst case over Γ_0: operator norms of Γ_0 ↦ Δϑ̇_c, relative to the unprojected map
        unprojected = np.column_stack([theta_dot(J_c.T @ F_c + e) - a_without for e in np.eye(robot.nq)])
        kinematic = np.column_stack([theta_dot(J_c.T @ F_c + N_kin.T @ e) - a_without for e in np.eye(robot.nq)])
        dynamic = np.column_stack([theta_dot(J_c.T @ F_c + d.N0T @ e) - a_without for e in np.eye(robot.nq)])
        ratios.append((np.linalg.norm(dynamic, 2) / np.linalg.norm(unprojected, 2),
                       np.linalg.norm(kinematic, 2) / np.linalg.norm(unprojected, 2)))
    dynamic_ratio, kinematic_ratio = np.array(ratios).T
    assert dynamic_ratio.max() < 1e-9  # rounding only
    # the kinematic projector leaves a share of Γ_0's effect on ϑ̇_c (small on the PUMA,
    # whose rotor inertias make A nearly diagonal, but far from rounding)
    assert kinematic_ratio.min() > 1e-3, kinematic_ratio


@pytest.mark.parametrize("case", CASES)
def test_contact_jacobian_drift_equals_finite_differences(case):
    """J̇_c q̇ = d/dt (J_c(q) q̇) along q(t) = q + t q̇ (central differences), including the
    rotation of normals fixed in a link frame; and J_c = ∂ϑ/∂q̇ rows N_cᵀ J."""
    robot, spaces = CASES[case]
    frames = _frames(spaces)
    eps = 1e-6
    if case == "puma560 offsets":  # the rows are those of frames placed at the contact points
        s = robot.state(*next(_configurations(robot, 1, seed=9)), frames + ("link3_pad", "tool_table", "tool_board"))
        J_c, _ = contact_jacobian(spaces, s)
        n_link = s.frame("link3").R[:, 0]
        np.testing.assert_allclose(J_c[0], n_link @ s.frame("link3_pad").J[:3], atol=1e-12)
        np.testing.assert_allclose(J_c[1], -s.frame("tool_table").J[2], atol=1e-12)
        np.testing.assert_allclose(J_c[2], s.frame("tool_board").J[0], atol=1e-12)
    for q, qd in _configurations(robot, 4, seed=4):
        J_c, Jdqd_c = contact_jacobian(spaces, robot.state(q, qd, frames))
        Jp, _ = contact_jacobian(spaces, robot.state(q + eps * qd, qd, frames))
        Jm, _ = contact_jacobian(spaces, robot.state(q - eps * qd, qd, frames))
        np.testing.assert_allclose(Jdqd_c, (Jp - Jm) @ qd / (2 * eps), atol=1e-6 * max(1.0, np.abs(Jdqd_c).max()))


def test_contact_jacobian_rows_are_the_normal_velocities_of_the_contact_points():
    """Eq. 3 with N_c = [n; r × n] (a contact point at r from the wrist centre): the row equals nᵀ
    times the linear Jacobian of a frame placed at that point, and J_c q̇ equals the rate of
    change of nᵀ p of that point by finite differences."""
    q = PUMA.q_home + np.array([0.2, -0.1, 0.3, 0.4, -0.3, 0.5])
    qd = np.random.default_rng(5).normal(0, 1, 6)
    s = PUMA.state(q, qd, ("link6", "tool_table", "tool_board"))
    fw = s.frame("link6")
    n_table, n_board = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    cols = [point_contact_column(n, s.frame(f).p - fw.p) for n, f in ((n_table, "tool_table"), (n_board, "tool_board"))]
    space = ContactSpace("link6", ("table", "board"), tuple(map(tuple, cols)))
    J_c, _ = contact_jacobian([space], s)
    np.testing.assert_allclose(J_c[0], n_table @ s.frame("tool_table").J[:3], atol=1e-12)
    np.testing.assert_allclose(J_c[1], n_board @ s.frame("tool_board").J[:3], atol=1e-12)
    eps = 1e-6
    p = lambda qq, f: PUMA.frame_state(qq, qd, f).p  # noqa: E731
    rate = (n_board @ (p(q + eps * qd, "tool_board") - p(q - eps * qd, "tool_board"))) / (2 * eps)
    assert J_c[1] @ qd == pytest.approx(rate, abs=1e-7)


def test_normals_fixed_in_the_frame_turn_with_it():
    space = ContactSpace("pad", ("a", "b"), ((1.0, 0.0, 0.0), (0.0, 0.0, 2.0)), expressed_in="frame")
    R = rot_z(0.3) @ rot_x(-0.7)
    N = space.normal_space(R)
    np.testing.assert_allclose(N[:3], R @ np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]), atol=1e-15)
    np.testing.assert_allclose(N[3:], 0.0)
    np.testing.assert_allclose(N.T @ space.free_motion_space(R), 0.0, atol=1e-12)


_direction = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=6, max_size=6).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(st.lists(_direction, min_size=1, max_size=5))
def test_free_motion_space_is_the_reciprocal_complement(directions):
    """Eqs 1–2: T_t is 6 × (6 − r), N_cᵀ T_t = 0 and [N_c T_t] spans the six dimensions, for
    any independent set of normals (dependent sets are refused, naming the contact)."""
    N = np.array(directions).T
    names = tuple(f"c{i}" for i in range(N.shape[1]))
    sigma_min = np.linalg.svd(N, compute_uv=False)[-1]
    if sigma_min < 1e-12:  # dependent to rounding
        with pytest.raises(ConfigError, match="depends on the ones before it"):
            ContactSpace("f", names, tuple(map(tuple, N.T)))
        return
    if sigma_min < 1e-6:  # nearly dependent: refusing or accepting are both fine
        return
    space = ContactSpace("f", names, tuple(map(tuple, N.T)))
    T = space.free_motion_space(np.eye(3))
    assert T.shape == (6, 6 - N.shape[1])
    np.testing.assert_allclose(space.normal_space(np.eye(3)).T @ T, 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(np.column_stack([N, T])) == 6


def test_non_orthogonal_free_motion_space_raises_naming_the_contact():
    T_ok = ((1, 0, 0, 0, 0, 0), (0, 1, 0, 0, 0, 0), (0, 0, 0, 1, 0, 0), (0, 0, 0, 0, 1, 0), (0, 0, 0, 0, 0, 1))
    ContactSpace("tip", ("floor",), ((0.0, 0.0, 1.0),), free_motion=T_ok)  # reciprocal: accepted
    T_bad = ((1, 0, 0.2, 0, 0, 0),) + T_ok[1:]
    with pytest.raises(ConfigError, match=r"'floor'.*orthogonal"):
        ContactSpace("tip", ("floor",), ((0.0, 0.0, 1.0),), free_motion=T_bad)
    with pytest.raises(ConfigError, match="'floor'"):
        ContactSpace("tip", ("floor",), ((0.0, 0.0, 1.0),), free_motion=T_ok[:4])


def test_dependent_normals_on_one_link_raise_naming_the_contact():
    with pytest.raises(ConfigError, match="'b' depends on the ones before it"):
        ContactSpace("tip", ("a", "b"), ((0.0, 0.0, 1.0), (0.0, 0.0, -3.0)))
    with pytest.raises(ConfigError, match="names"):
        ContactSpace("tip", ("a", "a"), ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0)))
    with pytest.raises(ConfigError, match="expressed_in"):
        ContactSpace("tip", ("a",), ((0.0, 0.0, 1.0),), expressed_in="base")
    with pytest.raises(ConfigError, match="repeated"):
        check_contact_spaces([ContactSpace("tip", ("a",), ((1, 0, 0),)), ContactSpace("pad", ("a",), ((1, 0, 0),))])


def test_dependent_stack_raises_config_error_naming_the_contact():
    """Three contact rows on a 2-joint arm cannot be independent; two links pressing along
    the same normal at the same point are dependent; a contact the arm cannot push on (the
    normal along the stretched arm at q = 0) has a vanishing row."""
    arm = PlanarArm([0.5, 0.5], [1.0, 1.0], extra_frames={"tip2": (2, (0.5, 0.0))})
    q, qd = np.array([0.3, 0.8]), np.zeros(2)
    spaces = [ContactSpace("tip", ("x", "y"), ((1, 0, 0), (0, 1, 0))), ContactSpace("link1", ("elbow",), ((1, 0, 0),))]
    s = arm.state(q, qd, ("tip", "link1", "tip2"))
    J_c, Jdqd_c = contact_jacobian(spaces, s)
    with pytest.raises(ConfigError, match="'elbow'.*depends on those of \\['x', 'y'\\]"):
        contact_space_dynamics(s, J_c, Jdqd_c, contact_names(spaces))
    twin = [ContactSpace("tip", ("x",), ((1, 0, 0),)), ContactSpace("tip2", ("x again",), ((1, 0, 0),))]
    J_c, Jdqd_c = contact_jacobian(twin, s)
    with pytest.raises(DependentContactsError, match="'x again'"):
        contact_space_dynamics(s, J_c, Jdqd_c, contact_names(twin))
    stretched = arm.state(np.zeros(2), qd, ("tip",))
    along = [ContactSpace("tip", ("axial",), ((1, 0, 0),))]
    J_c, Jdqd_c = contact_jacobian(along, stretched)
    with pytest.raises(ConfigError, match="'axial'.*vanishes"):
        contact_space_dynamics(stretched, J_c, Jdqd_c, contact_names(along))

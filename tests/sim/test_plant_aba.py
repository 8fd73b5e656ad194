"""The plant's unconstrained step on the articulated-body algorithm: the same q̈ and the
same step, to round-off, as the inertia solve ``M q̈ = τ − h − Σ J_iᵀ h_i`` it replaces, in
contact, on the Panda and on a planar arm; M is not formed on that path."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments import Coulomb, KelvinVoigt, PlaneConstraint, PlaneContact
from forcecontrol.robots import PinocchioRobot, chiaverini_2link, panda
from forcecontrol.sim import Plant

DT = 1e-4


def _pressing(robot, frame, q, qd, normal, depth=2e-3, **contact):
    """A plane of normal n (into it) that the frame's origin has entered by ``depth``."""
    p = robot.frame_state(q, qd, frame).p
    n = np.asarray(normal, dtype=float)
    return PlaneContact("surface", frame, normal=n, point=p - depth * n, law=KelvinVoigt(1e4, 50.0), **contact)


def _reference_step(robot, contact, q, qd, tau, t=0.0):
    """q̈ from the inertia solve with the state's own M and h, and the semi-implicit Euler step."""
    st = robot.state(q, qd, (contact.frame,))
    fs = st.frame(contact.frame)
    w = contact.wrench(fs, t)
    qdd = np.linalg.solve(st.M, tau - st.tau_bias - fs.J.T @ w)
    qd_new = qd + DT * qdd
    return qdd, q + DT * qd_new, qd_new, w


def _cases():
    rng = np.random.default_rng(11)
    robot = panda()
    q = robot.q_home + rng.normal(0, 0.05, 7)
    yield "panda", robot, "panda_hand_tcp", q, rng.normal(0, 0.3, 7), (0.0, 0.0, -1.0), rng.normal(0, 3.0, 7)
    arm = chiaverini_2link()
    q2, qd2 = np.array([-0.6, 1.6]), np.array([0.4, -0.7])
    # the closed-form arm (inertia solve) and the same arm in Pinocchio (ABA)
    yield "planar", arm, "tip", q2, qd2, (1.0, 0.0, 0.0), np.array([2.0, -1.0])
    yield "planar-urdf", PinocchioRobot(arm.to_urdf()), "tip", q2, qd2, (1.0, 0.0, 0.0), np.array([2.0, -1.0])


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_a_contact_step_equals_the_inertia_solve(case):
    _, robot, frame, q, qd, normal, tau = case
    contact = _pressing(robot, frame, q, qd, normal)
    plant = Plant(robot, [contact])
    plant.set_step(DT)
    qdd_ref, q_ref, qd_ref, w = _reference_step(robot, contact, q, qd, tau)
    assert np.linalg.norm(w[:3]) > 10.0  # in contact: the step carries the contact's torque
    terms = plant.terms(q, qd, 0.0)
    qdd, lam = plant.solve(terms, tau)
    scale = max(1.0, float(np.abs(qdd_ref).max()))
    np.testing.assert_allclose(qdd, qdd_ref, rtol=0, atol=1e-10 * scale)
    assert lam.shape == (0,)
    if isinstance(robot, PinocchioRobot):
        assert terms.state.computed() == ()  # the ABA: neither M nor h was formed
    q_new, qd_new = plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau)
    np.testing.assert_allclose(qd_new, qd_ref, rtol=0, atol=1e-10 * DT * scale)
    np.testing.assert_allclose(q_new, q_ref, rtol=0, atol=1e-10 * DT * DT * scale)


def test_the_closed_form_arm_and_its_urdf_take_the_same_contact_step():
    """ABA on Pinocchio's arm against the inertia solve on the closed forms (no shared code)."""
    arm = chiaverini_2link()
    urdf_arm = PinocchioRobot(arm.to_urdf())
    q, qd, tau = np.array([-0.6, 1.6]), np.array([0.4, -0.7]), np.array([2.0, -1.0])
    steps = []
    for robot in (arm, urdf_arm):
        plant = Plant(robot, [_pressing(arm, "tip", q, qd, (1.0, 0.0, 0.0))])
        plant.set_step(DT)
        x = (q, qd)
        for k in range(20):
            x = plant.step("semi-implicit-euler", x[0], x[1], k * DT, DT, tau)
        steps.append(x)
    np.testing.assert_allclose(steps[0][0], steps[1][0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(steps[0][1], steps[1][1], rtol=0, atol=1e-9)


def test_implicit_friction_and_constraints_keep_the_inertia_solve():
    """Friction in contact (taken implicitly) and a rigid constraint need M: the solve forms it."""
    robot = panda()
    rng = np.random.default_rng(12)
    q, qd = robot.q_home + rng.normal(0, 0.05, 7), np.zeros(7)
    qd[0] = 0.3  # the tool slides
    sliding = Plant(robot, [_pressing(robot, "panda_hand_tcp", q, qd, (0.0, 0.0, -1.0), friction=Coulomb(0.5))])
    sliding.set_step(DT)
    terms = sliding.terms(q, qd, 0.0)
    assert terms.friction  # the implicit friction applies
    sliding.solve(terms, np.zeros(7))
    assert "M" in terms.state.computed()
    p = robot.frame_state(q, qd, "panda_hand_tcp").p
    constrained = Plant(robot, constraints=[PlaneConstraint("wall", "panda_hand_tcp", normal=[0.0, 0.0, 1.0], point=p)])
    constrained.set_step(DT)
    terms = constrained.terms(q, qd, 0.0)
    qdd, lam = constrained.solve(terms, np.zeros(7))
    assert lam.shape == (1,) and "M" in terms.state.computed()
    fs = terms.state.frame("panda_hand_tcp")
    assert abs(fs.J[2] @ qdd + fs.Jdqd[2]) < 1e-8  # the constraint's acceleration row holds


@pytest.mark.parametrize("integrator, joint_friction, friction", [
    ("semi-implicit-euler", False, None),
    ("rk4", True, None),  # the joint friction applied explicitly
    ("semi-implicit-euler", True, None),  # the joint friction taken implicitly: the general path
    ("semi-implicit-euler", False, Coulomb(0.5)),  # the contact's friction in the solve: the general path
])
def test_a_step_without_terms_is_the_step_on_the_terms(integrator, joint_friction, friction):
    """The physics step on the frames alone (no state, no terms: Plant._qdd) gives the same
    numbers, bit for bit, as the solve on the plant's terms it stands for, in contact."""
    robot = panda()
    rng = np.random.default_rng(13)
    q, qd, tau = robot.q_home + rng.normal(0, 0.05, 7), rng.normal(0, 0.3, 7), rng.normal(0, 3.0, 7)
    plant = Plant(robot, [_pressing(robot, "panda_hand_tcp", q, qd, (0.0, 0.0, -1.0), friction=friction)],
                  joint_friction=joint_friction)
    plant.set_step(DT, integrator)
    terms = plant.terms(q, qd, 0.0)
    assert np.linalg.norm(terms.wrenches[0, :3]) > 10.0  # in contact
    assert np.array_equal(plant._qdd(q, qd, 0.0, tau), plant.solve(terms, tau)[0])
    if integrator == "semi-implicit-euler":  # the step on the frames alone, and on the terms given
        x_lean, x_terms = plant.step(integrator, q, qd, 0.0, DT, tau), plant.step(integrator, q, qd, 0.0, DT, tau, terms)
        assert np.array_equal(x_lean[0], x_terms[0]) and np.array_equal(x_lean[1], x_terms[1])

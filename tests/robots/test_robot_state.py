"""RobotState computed on demand: M, h, g on first read equal to their eager values and to
independent computations, read-only, immune to later calls on the same model; Pinocchio's
forward dynamics (ABA) equal to M⁻¹(τ − h); the Pinocchio behaviour the code relies on."""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from forcecontrol.robots import PinocchioRobot, chiaverini_2link, panda, puma560
from forcecontrol.errors import ShapeError, UnknownNameError
from forcecontrol.robots.state import RobotState

TCP = "panda_hand_tcp"


def _config(robot, seed):
    rng = np.random.default_rng(seed)
    return robot.q_home + rng.normal(0, 0.3, robot.nq), rng.normal(0, 1.0, robot.nq)


def _rnea_terms(robot, q, qd):
    """M column by column and h, g from the recursive Newton–Euler algorithm alone (an
    algorithm the state does not use): M e_j = RNEA(q, 0, e_j) − g, h = RNEA(q, q̇, 0) + F q̇."""
    m, d = robot.model, robot.model.createData()
    g = pin.rnea(m, d, q, np.zeros(robot.nq), np.zeros(robot.nq)).copy()
    M = np.column_stack([pin.rnea(m, d, q, np.zeros(robot.nq), e) - g for e in np.eye(robot.nq)])
    h = pin.rnea(m, d, q, qd, np.zeros(robot.nq)) + robot.joint_damping * qd
    return M, h, g


@pytest.mark.parametrize("make", [panda, puma560])
def test_lazy_and_eager_terms_equal_newton_euler(make):
    robot = make()
    for seed in range(3):
        q, qd = _config(robot, seed)
        M, h, g = _rnea_terms(robot, q, qd)
        frames = (robot.frame_names[-1],)
        eager = robot.state(q, qd, frames)
        lazy = robot.state(q, qd, frames, dynamics=False)
        assert eager.computed() == ("M", "tau_bias", "g") and lazy.computed() == ()
        for st in (eager, lazy):
            scale = max(1.0, np.abs(M).max())
            np.testing.assert_allclose(st.M, M, rtol=0, atol=1e-12 * scale)
            np.testing.assert_allclose(st.tau_bias, h, rtol=0, atol=1e-12 * max(1.0, np.abs(h).max()))
            np.testing.assert_allclose(st.g, g, rtol=0, atol=1e-12 * max(1.0, np.abs(g).max()))
        assert lazy.computed() == ("M", "tau_bias", "g")
        for a, b in zip(eager.frame(frames[0]), lazy.frame(frames[0])):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)


def test_only_what_is_read_is_computed():
    robot = panda()
    q, qd = _config(robot, 1)
    st = robot.state(q, qd, (TCP,), dynamics=False)
    assert st.computed() == ()
    _ = st.g
    assert st.computed() == ("g",)
    _ = st.M
    assert st.computed() == ("M", "g")
    assert st.M is st.M  # computed once, then kept


def test_a_lazy_term_belongs_to_its_own_state_not_to_the_latest_call():
    """The model's scratch data is shared by all its states: a term read late must still
    be the one at the state's own (q, q̇), whatever was computed since."""
    robot = panda()
    q1, qd1 = _config(robot, 2)
    q2, qd2 = _config(robot, 3)
    first = robot.state(q1, qd1, (TCP,), dynamics=False)
    second = robot.state(q2, qd2, (TCP,))
    _ = second.M, second.tau_bias  # the scratch data now holds (q2, q̇2)
    M1, h1, g1 = _rnea_terms(robot, q1, qd1)
    np.testing.assert_allclose(first.M, M1, rtol=0, atol=1e-12 * np.abs(M1).max())
    np.testing.assert_allclose(first.tau_bias, h1, rtol=0, atol=1e-12 * np.abs(h1).max())
    np.testing.assert_allclose(first.g, g1, rtol=0, atol=1e-12 * np.abs(g1).max())
    assert not np.allclose(first.M, second.M)
    # and the caller's arrays changed afterwards do not move the state
    q = q1.copy()
    st = robot.state(q, qd1, dynamics=False)
    q += 0.5
    np.testing.assert_allclose(st.M, M1, rtol=0, atol=1e-12 * np.abs(M1).max())


@pytest.mark.parametrize("make", [panda, chiaverini_2link])
@pytest.mark.parametrize("dynamics", [True, False])
def test_every_array_of_a_state_is_read_only(make, dynamics):
    robot = make()
    q, qd = _config(robot, 4)
    frame = robot.frame_names[-1]
    st = robot.state(q, qd, (frame,), dynamics=dynamics)
    fs = st.frame(frame)
    for a in (st.q, st.qd, st.M, st.tau_bias, st.g, fs.p, fs.R, fs.J, fs.Jdqd, fs.v):
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0
    with pytest.raises(TypeError):
        st.frames[frame] = fs  # type: ignore[index]
    for field in ("q", "qd", "M", "tau_bias", "g", "frames"):
        with pytest.raises(AttributeError):
            setattr(st, field, None)


def test_a_state_without_a_term_or_its_function_is_refused():
    z = np.zeros(2)
    with pytest.raises(TypeError, match="M is neither given nor computable"):
        RobotState(z, z, None, z, z)
    st = RobotState(z, z, np.eye(2), z, z)._replace(tau_bias=np.ones(2))
    np.testing.assert_array_equal(st.tau_bias, np.ones(2))


@pytest.mark.parametrize("make", [panda, puma560])
def test_aba_forward_dynamics_equals_the_inertia_solve(make):
    robot = make()
    rng = np.random.default_rng(7)
    for seed in range(3):
        q, qd = _config(robot, seed)
        tau = rng.normal(0, 5.0, robot.nq)
        st = robot.state(q, qd, dynamics=False)
        qdd = robot.forward_dynamics(st, tau)
        assert st.computed() == ()  # neither M nor h formed
        M, h, _ = _rnea_terms(robot, q, qd)
        expected = np.linalg.solve(M, tau - h)
        np.testing.assert_allclose(qdd, expected, rtol=0, atol=1e-10 * max(1.0, np.abs(expected).max()))


def test_viscous_joint_friction_enters_the_aba_and_h_alike():
    robot = PinocchioRobot(chiaverini_2link().to_urdf(), joint_damping=[0.7, 0.3])
    q, qd = np.array([0.3, -0.8]), np.array([1.5, -2.0])
    st = robot.state(q, qd)
    tau = np.array([1.0, -0.5])
    np.testing.assert_allclose(robot.forward_dynamics(st, tau), np.linalg.solve(st.M, tau - st.tau_bias), rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.tau_bias - robot._bias_at(q, np.zeros(2)), [0.7 * 1.5, -0.3 * 2.0] + _coriolis(robot, q, qd),
                               rtol=0, atol=1e-12)


def _coriolis(robot, q, qd):
    m, d = robot.model, robot.model.createData()
    return pin.rnea(m, d, q, qd, np.zeros(2)) - pin.rnea(m, d, q, np.zeros(2), np.zeros(2))


def test_pinocchio_fills_both_triangles_of_M_as_the_version_floor_says():
    """The state takes Pinocchio's M as it is, unsymmetrised: ``crba`` and
    ``computeAllTerms`` must fill the lower triangle too (Pinocchio ≥ the floor declared
    in pyproject.toml; earlier releases fill only the upper one)."""
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    floor = re.search(r'^\s*"pin>=([\d.]+)",$', pyproject.read_text(encoding="utf-8"), re.MULTILINE)
    assert floor is not None, "pyproject.toml: no pin>= floor among the dependencies"
    assert tuple(int(x) for x in floor.group(1).split(".")[:2]) >= (4, 1)
    installed = tuple(int(x) for x in pin.__version__.split(".")[:2])
    assert installed >= tuple(int(x) for x in floor.group(1).split(".")[:2])
    robot = panda()
    q, qd = _config(robot, 5)
    M = pin.crba(robot.model, robot.model.createData(), q)
    d = robot.model.createData()
    pin.computeAllTerms(robot.model, d, q, qd)
    for A in (M, d.M):
        assert np.abs(np.tril(A, -1)).max() > 1e-3  # the lower triangle is filled, not left zero
        np.testing.assert_array_equal(A, A.T)


@pytest.mark.parametrize("make", [panda, chiaverini_2link])
def test_a_model_pickles_with_its_lazy_terms(make):
    """Robots travel to worker processes (reproduce --jobs): the copy computes the same state."""
    robot = make()
    copy = pickle.loads(pickle.dumps(robot))
    q, qd = _config(robot, 6)
    frame = robot.frame_names[-1]
    a, b = robot.state(q, qd, (frame,), dynamics=False), copy.state(q, qd, (frame,), dynamics=False)
    for name in ("M", "tau_bias", "g"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.frame(frame).J, b.frame(frame).J)


def test_eager_states_taken_in_sequence_keep_their_own_values():
    """Pinocchio writes M, C q̇ + g and g into the same buffers at every call: a state made
    from them must hold its own copies, and its frames their own arrays, so that the next
    state (at another configuration) leaves the first one as it was."""
    robot = panda()
    q1, qd1 = _config(robot, 5)
    q2, qd2 = _config(robot, 6)
    first = robot.state(q1, qd1, (TCP,))
    kept = {k: np.array(getattr(first, k)) for k in ("q", "qd", "M", "tau_bias", "g")}
    kept_frame = [np.array(a) for a in first.frame(TCP)]
    second = robot.state(q2, qd2, (TCP,))
    robot.state(q2 + 0.1, qd2, [TCP])  # and a third, the frames given as a list
    for k, v in kept.items():
        assert np.array_equal(getattr(first, k), v), k
    for a, b in zip(first.frame(TCP), kept_frame):
        assert np.array_equal(a, b)
    # each is the state of its own configuration: Newton–Euler, and a fresh Pinocchio data
    for st, q, qd in ((first, q1, qd1), (second, q2, qd2)):
        M, h, g = _rnea_terms(robot, q, qd)
        np.testing.assert_allclose(st.M, M, rtol=0, atol=1e-12 * np.abs(M).max())
        np.testing.assert_allclose(st.tau_bias, h, rtol=0, atol=1e-12 * np.abs(h).max())
        np.testing.assert_allclose(st.g, g, rtol=0, atol=1e-12 * np.abs(g).max())
        m, d = robot.model, robot.model.createData()
        fid = robot.frame_id(TCP)
        pin.forwardKinematics(m, d, q)
        pin.computeJointJacobians(m, d, q)
        placement = pin.updateFramePlacement(m, d, fid)
        J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        fs = st.frame(TCP)
        np.testing.assert_allclose(fs.p, placement.translation, rtol=0, atol=1e-14)
        np.testing.assert_allclose(fs.R, placement.rotation, rtol=0, atol=1e-14)
        np.testing.assert_allclose(fs.J, J, rtol=0, atol=1e-14)
        np.testing.assert_allclose(fs.v, J @ qd, rtol=0, atol=1e-13)


def test_a_state_asked_with_unknown_frames_or_wrong_shapes_is_refused_every_time():
    """The frames tuple last checked is remembered: another tuple, or a list, is checked anew."""
    robot = panda()
    q, qd = _config(robot, 7)
    robot.state(q, qd, (TCP,))
    frames = [TCP]
    robot.state(q, qd, frames)
    frames.append("no_such_frame")
    for bad in (frames, (TCP, "no_such_frame")):
        with pytest.raises(UnknownNameError, match="no_such_frame"):
            robot.state(q, qd, bad)
    with pytest.raises(ShapeError, match=r"q, qd: expected vectors of 7 entries"):
        robot.state(q[:6], qd, (TCP,))

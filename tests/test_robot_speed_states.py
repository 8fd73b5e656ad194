"""The closed-form states' fast paths: the compiled planar kernel's one signature of
read-only arrays of any layout (q and q̇ read where they lie, copied into the state's own
buffer), the frames' plan that stands for their check, and ``check_q_qd``'s test for
float vectors, each against the general path it shortcuts."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.errors import ShapeError, UnknownNameError
from forcecontrol.robots import LinearAxis, PlanarArm

pytest.importorskip("numba")

FIELDS = ("q", "qd", "M", "tau_bias", "g")


def _same(a, b) -> bool:
    """Equal bit for bit (a zero's sign and NaNs included), shapes equal."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _states_same(a, b, frames) -> bool:
    return (all(_same(getattr(a, f), getattr(b, f)) for f in FIELDS)
            and all(_same(x, y) for f in frames for x, y in zip(a.frame(f), b.frame(f))))


class _Vector(np.ndarray):
    """An ndarray subclass (what ``np.asarray`` turns into a plain array)."""


def _layouts(x: np.ndarray):
    """x as a fresh vector, read-only, a strided view, unaligned, big-endian, a subclass and a list."""
    ro = x.copy()
    ro.setflags(write=False)
    strided = np.repeat(x, 2)[::2]
    unaligned = np.frombuffer(b"\0" + x.tobytes(), dtype=np.float64, offset=1)
    return [x.copy(), ro, strided, unaligned, x.astype(">f8"), x.copy().view(_Vector), x.tolist()]


def test_every_layout_of_q_gives_the_same_compiled_state_by_one_compiled_function():
    from forcecontrol.robots.compiled import kernels

    arm = PlanarArm([0.5, 0.4, 0.3], [1.0, 2.0, 0.5], com=[0.2, 0.2, 0.1], inertias=[0.1, 0.05, 0.01],
                    joint_damping=0.2, gravity=(1.0, -9.81, 0.0), extra_frames={"pad": (2, (0.1, 0.05))},
                    compiled=True)
    plain = PlanarArm(**{**arm._init_args, "compiled": False})
    frames = ("tip", "pad", "link1")
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd = rng.uniform(-3.0, 3.0, 3), rng.normal(0.0, 3.0, 3)
        ref = arm.state(q, qd, frames)
        for qx, qdx in zip(_layouts(q), _layouts(qd)):
            st = arm.state(qx, qdx, frames)
            assert _states_same(st, ref, frames)
            assert st.q is not qx and not st.q.flags.writeable and not st.qd.flags.writeable
        # and the Python path, the reference of the closed forms, to round-off
        py = plain.state(q, qd, frames)
        for f in FIELDS:
            np.testing.assert_allclose(getattr(ref, f), getattr(py, f), rtol=0, atol=1e-12)
    assert len(kernels().planar_state.signatures) == 1


def test_the_state_owns_its_q_even_when_read_where_it_lies():
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0], compiled=True)
    big = np.array([0.3, 9.0, 0.4, 9.0, 0.1, 9.0, -0.2, 9.0])
    q, qd = big[0:4:2], big[4:8:2]  # strided views of one array the caller goes on writing
    st = arm.state(q, qd, ("tip",))
    big[:] = 0.0
    assert st.q.tolist() == [0.3, 0.4] and st.qd.tolist() == [0.1, -0.2]


def test_the_frames_are_checked_before_a_plan_stands_for_them():
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0], compiled=True)
    q = np.zeros(2)
    arm.state(q, q, ("tip",))
    for frames in (("hand",), ("tip", "hand"), ["hand"], iter(["hand"])):
        with pytest.raises(UnknownNameError, match="'hand' is not a frame"):
            arm.state(q, q, frames)
    assert _states_same(arm.state(q, q, ["tip"]), arm.state(q, q, ("tip",)), ("tip",))
    assert list(arm.state(q, q, iter(["link1", "tip"])).frames) == ["link1", "tip"]


@pytest.mark.parametrize("robot", [PlanarArm([1.0, 1.0], [1.0, 1.0], compiled=False), LinearAxis(2.0, 0.5)],
                         ids=["planar", "axis"])
def test_check_q_qd_returns_float_vectors_as_they_are_and_converts_the_rest(robot):
    n = robot.nq
    q, qd = np.linspace(0.1, 0.2, n), np.linspace(-0.3, 0.3, n)
    a, b = robot.check_q_qd(q, qd)
    assert a is q and b is qd
    for qx, qdx in zip(_layouts(q), _layouts(qd)):
        a, b = robot.check_q_qd(qx, qdx)
        assert _same(a, q) and _same(b, qd) and type(a) is np.ndarray and type(b) is np.ndarray
    a, _ = robot.check_q_qd(np.arange(n), qd)  # integers: converted
    assert a.dtype == np.float64 and a.tolist() == list(range(n))
    for bad_q, bad_qd in ((np.zeros(n + 1), qd), (q, np.zeros((1, n))), (q.reshape(1, n).view(_Vector), qd)):
        with pytest.raises(ShapeError, match=f"q, qd: expected vectors of {n} entries"):
            robot.check_q_qd(bad_q, bad_qd)

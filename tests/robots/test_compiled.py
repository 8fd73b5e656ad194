"""The compiled state kernels (numba, the extra ``fast``) equal the Python path to 1e-12,
field by field, on planar arms of 1 to 5 links and on the linear axis."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.robots import LinearAxis, PlanarArm
from forcecontrol.robots import compiled as compiled_mod

pytest.importorskip("numba")

TOL = 1e-12


def _arms():
    yield dict(lengths=[0.7], masses=[2.0], com=[0.35], inertias=[0.08], gravity=(0.0, -9.81, 0.0))
    yield dict(lengths=[1.0, 1.0], masses=[1.0, 1.0])  # the papers' point-mass arm
    yield dict(lengths=[0.5, 0.4, 0.3], masses=[1.0, 2.0, 0.5], com=[0.2, 0.2, 0.1], inertias=[0.1, 0.05, 0.01],
               joint_damping=[0.1, 0.2, 0.3], gravity=(1.0, -9.81, 0.0), extra_frames={"pad": (2, (0.1, 0.05))})
    yield dict(lengths=[0.3] * 5, masses=[0.5, 0.4, 0.3, 0.2, 0.1], com=[0.15] * 5, inertias=[0.01] * 5,
               joint_damping=0.05, gravity=(0.0, -9.81, 0.0), extra_frames={"mid": (3, (0.0, -0.02))})


def _assert_states_equal(a, b, frames):
    for name in ("q", "qd", "M", "tau_bias", "g"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape
        np.testing.assert_allclose(x, y, rtol=0, atol=TOL * max(1.0, float(np.abs(y).max())), err_msg=name)
    for f in frames:
        for field, x, y in zip(("p", "R", "J", "Jdqd", "v"), a.frame(f), b.frame(f)):
            assert x.shape == y.shape, (f, field)
            np.testing.assert_allclose(x, y, rtol=0, atol=TOL * max(1.0, float(np.abs(y).max())), err_msg=f"{f}.{field}")


@pytest.mark.parametrize("spec", list(_arms()), ids=lambda s: f"{len(s['lengths'])}-link")
def test_the_planar_kernel_equals_the_python_closed_forms(spec):
    fast, plain = PlanarArm(**spec, compiled=True), PlanarArm(**spec, compiled=False)
    rng = np.random.default_rng(len(spec["lengths"]))
    frames = fast.frame_names
    for _ in range(20):
        q, qd = rng.uniform(-3.0, 3.0, fast.nq), rng.normal(0.0, 3.0, fast.nq)
        _assert_states_equal(fast.state(q, qd, frames), plain.state(q, qd, frames), frames)
        _assert_states_equal(fast.state(q, qd), plain.state(q, qd), ())
        _assert_states_equal(fast.state(q, qd, frames[::-1][:1]), plain.state(q, qd, frames[::-1][:1]), frames[::-1][:1])


def test_a_compiled_state_is_read_only_and_its_own():
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0], compiled=True)
    q, qd = np.array([0.3, 0.4]), np.array([0.1, -0.2])
    st = arm.state(q, qd, ("tip", "link1"))
    for a in (st.q, st.qd, st.M, st.tau_bias, st.g, *st.frame("tip"), *st.frame("link1")):
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0
    p = st.frame("tip").p.copy()
    q += 1.0
    arm.state(q, qd, ("tip",))
    np.testing.assert_array_equal(st.frame("tip").p, p)


def test_the_scaled_copy_keeps_the_choice_of_path():
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0], compiled=False)
    assert arm.scaled_inertia(2.0)._compiled is False
    assert LinearAxis(2.0, compiled=False).scaled_inertia(2.0)._compiled is False


def test_the_axis_kernel_equals_the_python_path():
    spec = dict(mass=3.0, damping=4.0, axis=(0.0, 0.6, 0.8), origin=(0.1, -0.2, 0.3), gravity=(0.0, 0.0, -9.81))
    fast, plain = LinearAxis(**spec, compiled=True), LinearAxis(**spec, compiled=False)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd = rng.normal(0.0, 0.5, 1), rng.normal(0.0, 1.0, 1)
        _assert_states_equal(fast.state(q, qd, ("tip",)), plain.state(q, qd, ("tip",)), ("tip",))


def test_the_choice_of_path_is_checked(monkeypatch):
    with pytest.raises(ConfigError, match="compiled: expected True, False or None, got 'yes'"):
        PlanarArm([1.0], [1.0], compiled="yes")  # type: ignore[arg-type]
    monkeypatch.setattr(compiled_mod, "AVAILABLE", False)
    with pytest.raises(ConfigError, match=r"compiled: True needs numba.*forcecontrol\[fast\]"):
        PlanarArm([1.0], [1.0], compiled=True)
    assert PlanarArm([1.0], [1.0])._compiled is False  # the default without numba: the Python path


@pytest.mark.parametrize("make", [lambda: PlanarArm(lengths=[1.0, 1.0], masses=[1.0, 1.0], compiled=True),
                                  lambda: LinearAxis(mass=2.0, damping=0.5, compiled=True)],
                         ids=["planar", "axis"])
def test_a_compiled_model_pickles_and_copies_without_its_kernel(make):
    """The pickled state leaves numba's dispatcher out (unpickled, numba compiles one afresh,
    past its cache); the copy looks the kernel up again on first use and gives the same state,
    bit for bit, and a process that only unpickles the model never imports numba."""
    import copy
    import pickle
    import subprocess
    import sys

    robot = make()
    data = pickle.dumps(robot)
    assert b"numba" not in data
    q = np.linspace(0.3, 0.7, robot.nq)
    qd = np.linspace(-0.2, 0.4, robot.nq)
    for twin in (pickle.loads(data), copy.deepcopy(robot), copy.copy(robot)):
        assert "_kernel" not in vars(twin)
        a, b = robot.state(q, qd, robot.frame_names), twin.state(q, qd, robot.frame_names)
        _assert_states_equal(a, b, robot.frame_names)
        for f in robot.frame_names:
            np.testing.assert_array_equal(a.frame(f).J, b.frame(f).J)
        np.testing.assert_array_equal(a.M, b.M)
        assert twin._kernel is robot._kernel  # the one dispatcher, looked up by name
    code = ("import pickle, sys; m = pickle.loads(sys.stdin.buffer.read()); "
            "assert m._compiled and 'numba' not in sys.modules, sorted(k for k in sys.modules if 'numba' in k)")
    subprocess.run([sys.executable, "-c", code], input=data, check=True)


def test_a_model_without_its_kernel_says_which_attribute_is_missing():
    robot = PlanarArm(lengths=[1.0], masses=[1.0], compiled=False)
    assert not hasattr(robot, "_kernel")
    with pytest.raises(AttributeError, match="'PlanarArm' object has no attribute '_kernel'"):
        robot._kernel
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        robot.nothing

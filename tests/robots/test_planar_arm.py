"""PlanarArm against Pinocchio on the same arm, against finite differences, and energy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from forcecontrol.errors import ConfigError, ShapeError, UnknownNameError
from forcecontrol.robots import PinocchioRobot, PlanarArm

ARMS = {
    "1-link rod": dict(lengths=[0.23], masses=[0.2], com=[0.115], inertias=[0.2 * 0.23**2 / 12]),
    "2-link point masses": dict(lengths=[1.0, 1.0], masses=[1.0, 1.0]),
    "3-link rods, friction, gravity": dict(
        lengths=[0.6, 0.5, 0.3],
        masses=[2.0, 1.5, 0.5],
        com=[0.3, 0.2, 0.1],
        inertias=[0.06, 0.03, 0.004],
        joint_damping=[0.1, 0.2, 0.05],
        gravity=[0.0, -9.81, 0.0],
        extra_frames={"pad": (2, (0.1, 0.05)), "mid1": (1, (0.3, 0.0))},
    ),
}


def _pair(spec):
    arm = PlanarArm(**spec)
    pin_arm = PinocchioRobot(arm.to_urdf(), gravity=spec.get("gravity", (0.0, 0.0, 0.0)))
    return arm, pin_arm


@pytest.mark.parametrize("name", ARMS)
def test_planar_arm_equals_pinocchio(name):
    arm, pin_arm = _pair(ARMS[name])
    rng = np.random.default_rng(1)
    frames = arm.frame_names
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        qd = rng.normal(0.0, 2.0, arm.nq)
        a = arm.state(q, qd, frames)
        b = pin_arm.state(q, qd, frames)
        np.testing.assert_allclose(a.M, b.M, atol=1e-9)
        np.testing.assert_allclose(a.tau_bias, b.tau_bias, atol=1e-9)
        np.testing.assert_allclose(a.g, b.g, atol=1e-9)
        for f in frames:
            fa, fb = a.frame(f), b.frame(f)
            np.testing.assert_allclose(fa.p, fb.p, atol=1e-9)
            np.testing.assert_allclose(fa.R, fb.R, atol=1e-9)
            np.testing.assert_allclose(fa.J, fb.J, atol=1e-9)
            np.testing.assert_allclose(fa.Jdqd, fb.Jdqd, atol=1e-9)
        assert arm.potential_energy(q) == pytest.approx(pin_arm.potential_energy(q), abs=1e-9)


def _fd_jacobian_and_drift(robot, q, qd, frame, eps=1e-6):
    """Central differences: J from positions/rotations, J̇q̇ from J(q ± ε q̇)."""
    n = robot.nq
    J = np.zeros((6, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = eps
        fp = robot.frame_state(q + dq, qd, frame)
        fm = robot.frame_state(q - dq, qd, frame)
        J[:3, j] = (fp.p - fm.p) / (2 * eps)
        dR = (fp.R - fm.R) / (2 * eps)
        W = dR @ robot.frame_state(q, qd, frame).R.T
        J[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
    # d/dt (J q̇) at q̈ = 0: directional derivative of J along q̇, times q̇.
    Jp = robot.frame_state(q + eps * qd, qd, frame).J
    Jm = robot.frame_state(q - eps * qd, qd, frame).J
    Jdqd = (Jp - Jm) / (2 * eps) @ qd
    return J, Jdqd


@pytest.mark.parametrize("name", ARMS)
def test_jacobians_and_drift_equal_finite_differences(name):
    arm, pin_arm = _pair(ARMS[name])
    rng = np.random.default_rng(2)
    for robot in (arm, pin_arm):
        for _ in range(3):
            q = rng.uniform(-np.pi, np.pi, arm.nq)
            qd = rng.normal(0.0, 1.5, arm.nq)
            for f in robot.frame_names if robot is arm else ("tip",):
                J_fd, Jdqd_fd = _fd_jacobian_and_drift(robot, q, qd, f)
                fs = robot.frame_state(q, qd, f)
                np.testing.assert_allclose(fs.J, J_fd, atol=1e-7)
                np.testing.assert_allclose(fs.Jdqd, Jdqd_fd, atol=1e-6)
                np.testing.assert_allclose(fs.v, fs.J @ qd, atol=1e-12)


def test_coriolis_is_christoffel_form_of_mass_matrix():
    """h − g − Fq̇ = Ṁq̇ − ½ ∂(q̇ᵀMq̇)/∂q, both by finite differences of M."""
    arm = PlanarArm(**ARMS["3-link rods, friction, gravity"])
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=3), rng.normal(size=3)
    eps = 1e-6
    s = arm.state(q, qd)
    Mdot = (arm.state(q + eps * qd, qd).M - arm.state(q - eps * qd, qd).M) / (2 * eps)
    dKdq = np.array(
        [
            (qd @ arm.state(q + eps * e, qd).M @ qd - qd @ arm.state(q - eps * e, qd).M @ qd) / (2 * eps)
            for e in np.eye(3)
        ]
    )
    expected = Mdot @ qd - 0.5 * dKdq
    np.testing.assert_allclose(s.tau_bias - s.g - arm.joint_damping * qd, expected, atol=1e-7)


@pytest.mark.parametrize("name", ARMS)
def test_free_motion_conserves_energy(name):
    spec = dict(ARMS[name])
    spec.pop("joint_damping", None)
    arm = PlanarArm(**spec)

    def f(_t, x):
        q, qd = x[: arm.nq], x[arm.nq :]
        return np.concatenate([qd, arm.forward_dynamics(arm.state(q, qd), np.zeros(arm.nq))])

    rng = np.random.default_rng(4)
    x0 = np.concatenate([rng.uniform(-1, 1, arm.nq), rng.normal(0, 1, arm.nq)])
    sol = solve_ivp(f, (0.0, 2.0), x0, rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 2, 21))

    def energy(x):
        q, qd = x[: arm.nq], x[arm.nq :]
        return arm.kinetic_energy(arm.state(q, qd)) + arm.potential_energy(q)

    E = np.array([energy(x) for x in sol.y.T])
    scale = max(1.0, abs(E[0]))
    assert np.max(np.abs(E - E[0])) < 1e-7 * scale


def test_state_is_read_only():
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0])
    s = arm.state(np.zeros(2), np.zeros(2), ["tip"])
    with pytest.raises(ValueError):
        s.M[0, 0] = 3.0
    with pytest.raises(ValueError):
        s.frame("tip").J[0, 0] = 3.0
    with pytest.raises(TypeError):
        s.frames["other"] = None  # type: ignore[index]


def test_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="lengths"):
        PlanarArm([1.0, -1.0], [1.0, 1.0])
    with pytest.raises(ShapeError, match="masses"):
        PlanarArm([1.0, 1.0], [1.0])
    with pytest.raises(ConfigError, match="extra_frames"):
        PlanarArm([1.0], [1.0], extra_frames={"x": (3, (0.0, 0.0))})
    with pytest.raises(ConfigError, match=r"masses\[1\], com\[1\], inertias\[1\]: expected the last link to have an inertia"):
        PlanarArm([1.0, 1.0], [1.0, 0.0])  # a massless last link: M(q) singular at every pose
    assert PlanarArm([1.0, 1.0], [1.0, 0.0], inertias=[0.0, 0.01]).nq == 2  # its own inertia suffices
    arm = PlanarArm([1.0, 1.0], [1.0, 1.0])
    with pytest.raises(UnknownNameError, match="'hand'.*known frames"):
        arm.state(np.zeros(2), np.zeros(2), ["hand"])
    with pytest.raises(ShapeError, match="q, qd"):
        arm.state(np.zeros(3), np.zeros(2))

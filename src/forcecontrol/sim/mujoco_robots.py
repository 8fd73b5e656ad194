"""The URDF twin of a closed-form robot, so that MuJoCo can load it.

MuJoCo loads a robot from a description file; the project's closed-form robots, the planar
arms (:class:`~forcecontrol.robots.PlanarArm`) and the linear axis
(:class:`~forcecontrol.robots.LinearAxis`), have none. :func:`pinocchio_twin` writes one from
the robot's own parameters and loads it as a :class:`~forcecontrol.robots.PinocchioRobot`
(which :class:`~forcecontrol.sim.mujoco_model.MujocoModel` compiles), with the same joints,
frames, gravity, joint damping and limits:

- a planar arm: :meth:`PlanarArm.to_urdf` — revolute joints about z_W at the links' proximal
  ends (origin (l_{i−1}, 0, 0) in the previous link), link i's mass m_i at (c_i, 0, 0) with
  the inertia I_i about z (at least :data:`POINT_MASS_INERTIA`: MuJoCo needs a positive
  one), each frame a fixed link at its (x, y) offset on its link. Its
  M(q) = Σ m_i J_ciᵀ J_ci + I_i j_i j_iᵀ and h are the closed form's (the x/y inertias the
  URDF carries do not enter a motion about z); the gravity's z component, which the closed
  form ignores (it acts on the base), is dropped.
- a linear axis: one prismatic joint along ``axis`` at ``origin``, a body of mass ``mass``
  on it (its rotational inertia, which a slide never excites, 1e-9 kg m²) and the frame
  ``tip`` on it with the world's orientation: M = m, τ_bias = b q̇ − m gᵀ axis.

The twin's M and τ_bias are checked against the closed form at a few states when it is made
(:data:`TWIN_TOLERANCE`); a mismatch is a ModelError, never a silent approximation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigError, ModelError

if TYPE_CHECKING:  # pragma: no cover
    from ..robots.base import RobotModel
    from ..robots.linear_axis import LinearAxis
    from ..robots.pinocchio_robot import PinocchioRobot

#: the largest difference allowed between the twin's M, τ_bias and the closed form's, relative to
#: their size (measured: 1e-15 to 1e-13 on the project's arms and axes)
TWIN_TOLERANCE = 1e-10
#: the least inertia I_i [kg m²] of a planar arm's link in its twin: MuJoCo refuses a moving
#: body without a positive inertia, so a point mass (I_i = 0) gets this one, which changes
#: M by at most n · 1e-12 kg m²
POINT_MASS_INERTIA = 1e-12
#: the rotational inertia of a linear axis's slider [kg m²]: a slide never turns it, but a
#: URDF body with mass needs one
SLIDER_INERTIA = 1e-9


def _num(x: float) -> str:
    return repr(float(x))


def linear_axis_urdf(axis: "LinearAxis") -> str:
    """A URDF of ``axis`` (module docstring): the joint ``axis`` (prismatic), the body
    ``slider`` and the fixed link ``tip``."""
    lo, hi = axis.q_limits
    a, o = axis.axis, axis.origin
    return "\n".join([
        '<robot name="linear_axis">',
        '  <link name="base"/>',
        '  <link name="slider">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <mass value="{_num(axis.mass)}"/>',
        f'      <inertia ixx="{SLIDER_INERTIA}" ixy="0" ixz="0" iyy="{SLIDER_INERTIA}" iyz="0" izz="{SLIDER_INERTIA}"/>',
        "    </inertial>",
        "  </link>",
        '  <joint name="axis" type="prismatic">',
        '    <parent link="base"/>',
        '    <child link="slider"/>',
        f'    <origin xyz="{_num(o[0])} {_num(o[1])} {_num(o[2])}" rpy="0 0 0"/>',
        f'    <axis xyz="{_num(a[0])} {_num(a[1])} {_num(a[2])}"/>',
        f'    <limit lower="{_num(lo[0])}" upper="{_num(hi[0])}" effort="{_num(axis.tau_limits[0])}" '
        f'velocity="{_num(axis.qd_limits[0])}"/>',
        f'    <dynamics damping="{_num(axis.joint_damping[0])}" friction="0"/>',
        "  </joint>",
        '  <link name="tip"/>',
        '  <joint name="tip_fixed" type="fixed">',
        '    <parent link="slider"/>',
        '    <child link="tip"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
        "</robot>",
    ]) + "\n"


def pinocchio_twin(robot: "RobotModel") -> "PinocchioRobot":
    """The PinocchioRobot of a closed-form ``robot`` (module docstring): ``robot`` itself if
    it is one, else the twin of a PlanarArm or a LinearAxis, checked against it (M and h at
    four states to :data:`TWIN_TOLERANCE`, every frame's position to 1e-12 m). ConfigError
    for another robot, ModelError for a twin that does not match."""
    from ..robots.linear_axis import LinearAxis
    from ..robots.pinocchio_robot import PinocchioRobot
    from ..robots.planar import PlanarArm

    if isinstance(robot, PinocchioRobot):
        return robot
    if isinstance(robot, PlanarArm):
        floored = np.maximum(robot.inertias, POINT_MASS_INERTIA)
        urdf = PlanarArm(**{**robot._init_args, "inertias": floored}).to_urdf()
        g = robot.gravity.copy()
        g[2] = 0.0
    elif isinstance(robot, LinearAxis):
        urdf = linear_axis_urdf(robot)
        g = robot.gravity
    else:
        raise ConfigError(f"robot: expected a PinocchioRobot, a PlanarArm or a LinearAxis, got {type(robot).__name__}")
    lo, hi = robot.q_limits
    twin = PinocchioRobot(urdf, name=robot.name, joint_damping=robot.joint_damping.tolist(),
                          coulomb_friction=robot.joint_coulomb_friction.tolist(), armature=0.0,
                          gravity=tuple(float(x) for x in g), q_home=np.clip(np.zeros(robot.nq), lo, hi).tolist(),
                          tau_limits=robot.tau_limits.tolist(), qd_limits=robot.qd_limits.tolist(),
                          tau_rate_limits=robot.tau_rate_limits.tolist())
    _check_twin(robot, twin)
    return twin


def _check_twin(robot: "RobotModel", twin: "PinocchioRobot") -> None:
    frames = tuple(robot.frame_names)
    missing = [f for f in frames if f not in twin.frame_names]
    if missing:
        raise ModelError(f"robot: the URDF twin of {robot.name!r} lacks the frames {missing}")
    lo, hi = robot.q_limits
    rng = np.random.default_rng(0)
    for _ in range(4):
        q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        qd = rng.uniform(-1.0, 1.0, robot.nq)
        a, b = robot.state(q, qd, frames), twin.state(q, qd, frames)
        for name, x, y in (("M", a.M, b.M), ("tau_bias", a.tau_bias, b.tau_bias)):
            err = float(np.abs(x - y).max())
            if not err <= TWIN_TOLERANCE * max(1.0, float(np.abs(x).max())):
                raise ModelError(f"robot: the URDF twin's {name} differs from {robot.name!r}'s by {err:.3g}")
        for f in frames:
            err = float(np.abs(a.frames[f].p - b.frames[f].p).max())
            if not err <= 1e-12:
                raise ModelError(f"robot: the URDF twin's frame {f!r} lies {err:.3g} m from {robot.name!r}'s")


__all__ = ["POINT_MASS_INERTIA", "SLIDER_INERTIA", "TWIN_TOLERANCE", "linear_axis_urdf", "pinocchio_twin"]

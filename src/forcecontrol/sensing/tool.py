"""A tool's load on a wrist force/torque sensor: its weight, seen in the sensor frame.

Sign convention (that of :mod:`forcecontrol.sim.sensors`): a sensor reads the wrench that
what lies beyond it (tool, environment) exerts on it, in its own frame S, with the moment
about S's origin. A tool of mass m with its centre of mass at c (in S) hanging on the
sensor adds

    r_tool = [m g_S;  c × (m g_S)],    g_S = R_WSᵀ g_W                          (1)

with g_W the gravity acceleration in the world frame W and R_WS the sensor's orientation.

:func:`tool_from_model` reads a tool's load from a robot model: the links rigidly fixed
beyond the link the sensor is mounted on (for the Panda, the hand beyond the flange
``panda_link8``), their mass and centre of mass as the model carries them, so that the
weight the sensor feels is the weight the plant's dynamics already hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_vector
from ..errors import ConfigError
from ..spatial import check_rotation

if TYPE_CHECKING:  # pragma: no cover
    from ..robots.base import RobotModel


@dataclass(frozen=True)
class ToolLoad:
    """mass_kg: the tool's mass m ≥ 0 [kg]; com_S: (3,) its centre of mass c in the sensor
    frame S [m]."""

    mass_kg: float = 0.0
    com_S: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        m = self.mass_kg
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not (math.isfinite(m) and m >= 0.0):
            raise ConfigError(f"mass_kg: expected a finite mass >= 0 [kg], got {m!r}")
        object.__setattr__(self, "mass_kg", float(m))
        object.__setattr__(self, "com_S", tuple(float(x) for x in as_vector(self.com_S, 3, "com_S")))

    def reading(self, R_WS: np.ndarray, g_W: np.ndarray) -> np.ndarray:
        """(6,) the tool's contribution r_tool (eq. 1) to the reading, in S [N, N m].

        R_WS: (3, 3) the sensor's orientation in W; g_W: (3,) gravity in W [m/s²]."""
        f = self.mass_kg * (check_rotation(R_WS, "R_WS").T @ as_vector(g_W, 3, "g_W"))
        return np.concatenate([f, np.cross(np.asarray(self.com_S), f)])


def tool_from_model(robot: "RobotModel", mount: str, frame: str, field: str = "mount") -> ToolLoad:
    """The load of what lies beyond the link ``mount`` of ``robot`` (the sensor's physical cut:
    the links fixed to it, directly or through other fixed links), with its centre of mass
    in the frame ``frame`` (the sensor frame S, which may sit anywhere on that rigid body,
    e.g. at the tool centre point).

    Mass and centre of mass are the model's own link inertias (``m = Σ m_i``,
    ``c = Σ m_i c_i / m``, each ``c_i`` carried into S), so the tool is no extra body: the plant
    carries exactly this mass. A robot whose model does not give its links (not a URDF
    model), a mount that is not a link, a moving joint beyond the mount (the tool would not
    be rigid) or a ``frame`` on another body is refused with a ConfigError naming ``field``.
    """
    model = getattr(robot, "model", None)
    if model is None or not hasattr(model, "frames"):
        raise ConfigError(f"{field}: the robot model {robot.name!r} does not give its links' inertias "
                          f"(a URDF model does); got {type(robot).__name__}")
    names = [f.name for f in model.frames]
    bodies = [f.name for f in model.frames if str(f.type) == "BODY"]
    if mount not in bodies:
        raise ConfigError(f"{field}: expected a link of robot {robot.name!r} ({', '.join(bodies)}), got {mount!r}")
    if frame not in names:
        raise ConfigError(f"{field}: the sensor frame {frame!r} is not a frame of robot {robot.name!r}")
    i_mount = names.index(mount)
    joint = model.frames[i_mount].parentJoint

    def beyond(i: int) -> bool:
        while i != 0:
            if i == i_mount:
                return True
            i = model.frames[i].parentFrame
        return False

    m, first_moment = 0.0, np.zeros(3)  # in the frame of the mount's joint
    for i, f in enumerate(model.frames):
        if i == i_mount or not beyond(i):
            continue
        if f.parentJoint != joint:
            raise ConfigError(f"{field}: expected only fixed links beyond {mount!r} (a rigid tool), got the moving "
                              f"joint {model.names[f.parentJoint]!r}")
        if str(f.type) == "FIXED_JOINT" and f.inertia.mass > 0.0:  # the link it fixes, its inertia in f's frame
            m += float(f.inertia.mass)
            first_moment += float(f.inertia.mass) * f.placement.act(np.asarray(f.inertia.lever))
    S = model.frames[names.index(frame)]
    if S.parentJoint != joint:
        raise ConfigError(f"{field}: expected the sensor frame {frame!r} on the body of {mount!r}, got a frame on "
                          f"joint {model.names[S.parentJoint]!r}")
    com = S.placement.actInv(first_moment / m) if m > 0.0 else np.zeros(3)
    return ToolLoad(m, (float(com[0]), float(com[1]), float(com[2])))


__all__ = ["ToolLoad", "tool_from_model"]

"""Which rows of a frame's task ``[p; orientation]`` a robot can serve: all six for a robot
with six joints or more, the rows its joints move for one with fewer."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .base import RobotModel

#: the rows of ``[ṗ; ω]`` by index
ROW_NAMES = ("x", "y", "z", "rx", "ry", "rz")
#: a row of the tool's Jacobian below this fraction of its largest entry, at every sampled
#: configuration, is a direction the joints do not move (:func:`moved_task_rows`)
UNMOVED_ROW_RTOL = 1e-9


def moved_task_rows(robot: RobotModel, frame: str, q0: np.ndarray) -> tuple[int, ...]:
    """The rows of ``[ṗ; ω]`` (0..5 = x, y, z, rx, ry, rz, in W) that the joints move at
    ``frame``: those where the frame's Jacobian is not zero at ``q0`` [rad] or at three
    configurations spread over the joint ranges (a joint without limits: q0 ± π). A planar
    arm's out-of-plane rows are zero at every configuration; a row that is zero only at q0
    is a singularity, not a missing freedom."""
    lower, upper = (np.asarray(b, dtype=float) for b in robot.q_limits)
    lower = np.where(np.isfinite(lower), lower, q0 - np.pi)
    upper = np.where(np.isfinite(upper), upper, q0 + np.pi)
    reach = np.zeros(6)
    for q in (q0, *(lower + f * (upper - lower) for f in (0.2, 0.45, 0.7))):
        J = robot.frame_state(q, np.zeros(robot.nq), frame).J
        reach = np.maximum(reach, np.max(np.abs(J), axis=1))
    return tuple(int(i) for i in np.flatnonzero(reach > UNMOVED_ROW_RTOL * np.max(reach)))


def default_task_rows(robot: RobotModel, frame: str, q0: np.ndarray, field: str = "task_rows") -> tuple[int, ...]:
    """The task rows to control at ``frame`` when none are given: the model's own
    (``default_task_rows``) when it has a joint for each, else the rows its joints move
    (:func:`moved_task_rows`) when they are no more than its joints; otherwise a
    ConfigError naming ``field`` that lists the moved rows and suggests a choice."""
    rows = tuple(robot.default_task_rows)
    if len(rows) <= robot.nq:
        return rows
    moved = moved_task_rows(robot, frame, q0)
    if len(moved) <= robot.nq:
        return moved
    raise ConfigError(f"{field}: robot {robot.name!r} has {robot.nq} joints, which move {len(moved)} rows of the task "
                      f"({', '.join(ROW_NAMES[r] for r in moved)}) at {frame!r}; give {field}, the rows of "
                      f"[p; orientation] to control (0..5 = x, y, z, rx, ry, rz), at most one per joint, "
                      f"e.g. {field}={list(moved[:robot.nq])}")


__all__ = ["ROW_NAMES", "UNMOVED_ROW_RTOL", "default_task_rows", "moved_task_rows"]

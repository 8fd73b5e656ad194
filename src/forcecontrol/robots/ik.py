"""Inverse kinematics by damped Newton steps on the pose error.

Used to start a scenario at a given tool pose; not a controller.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..spatial import quaternion_error_world
from .base import RobotModel


def solve_pose(robot: RobotModel, q0: np.ndarray, frame: str, p: np.ndarray, R: np.ndarray, *,
               iterations: int = 50, damping: float = 1e-9, tol: float = 1e-12) -> np.ndarray:
    """Joint angles [rad] placing ``frame`` at position ``p`` [m] and orientation ``R`` (both
    in the base frame), by damped least-squares Newton steps from ``q0``:

        e = [p − p_e(q); 2 ε]   (ε the vector part of the quaternion of R R_e(q)ᵀ: the error in W)
        q ← q + Jᵀ (J Jᵀ + λ I)⁻¹ e

    Raises ConfigError if the error has not fallen below 1e-8 after ``iterations`` steps
    (an unreachable or singular pose)."""
    q = np.array(q0, dtype=float)
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    err = np.inf
    for _ in range(iterations):
        fs = robot.frame_state(q, np.zeros(robot.nq), frame)
        e = np.concatenate([p - fs.p, 2.0 * quaternion_error_world(fs.R, R)])
        err = float(np.linalg.norm(e))
        if err < tol:
            break
        J = fs.J
        q = q + J.T @ np.linalg.solve(J @ J.T + damping * np.eye(J.shape[0]), e)
    if err > 1e-8:
        raise ConfigError(f"solve_pose: the pose of {frame!r} is not reached from q0 (error {err:.3g} after "
                          f"{iterations} steps)")
    return q


__all__ = ["solve_pose"]

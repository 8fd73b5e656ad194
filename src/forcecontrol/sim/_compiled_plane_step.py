"""The plant's physics step on frictionless plane contacts, its arithmetic compiled (numba,
the optional extra ``forcecontrol[fast]``; imported only where it is installed).

It is :class:`~forcecontrol.sim.Plant`'s lean semi-implicit Euler step
(``Plant._euler_at_origins``) for a :class:`~forcecontrol.robots.PinocchioRobot` whose
contacts are frictionless :class:`~forcecontrol.environments.PlaneContact` (fixed or moving)
of the library's normal laws (:data:`NORMAL_LAWS`): Pinocchio's calls in Python (the joint
Jacobians at q, each contact frame's origin and Jacobian, the articulated-body algorithm),
the rest compiled (:mod:`._plane_kernel`: the penetrations, the normal forces, Σ J_iᵀ h_i,
τ − Σ J_iᵀ h_i − F q̇, the Euler update and the hard stops' test); the hard stops themselves
are the plant's (``Plant._joint_stops``). The compiled sums run in another order than
numpy's BLAS products: the step is the Python step's to round-off (tests). The fused loop
of :mod:`.pinocchio_loop` steps on the same object.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..environments.normal_laws import HuntCrossley, KelvinVoigt, LinearSpring
from . import _plane_kernel as kern

if TYPE_CHECKING:  # pragma: no cover
    from .plant import Plant

#: the normal laws whose forces are computed compiled (:func:`._plane_kernel.normal_force`'s codes)
NORMAL_LAWS = (LinearSpring, KelvinVoigt, HuntCrossley)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_joint_jacobians, _frame_placement, _frame_jacobian, _aba = (pin.computeJointJacobians, pin.updateFramePlacement,
                                                            pin.getFrameJacobian, pin.aba)
_step_torque, _euler_update = kern.step_torque, kern.euler_update


def why_not(plant: "Plant") -> str | None:
    """What the compiled step lacks for ``plant`` (None: it carries it)."""
    from ..environments.plane import PlaneContact
    from ..robots.pinocchio_robot import PinocchioRobot

    if type(plant.robot) is not PinocchioRobot or plant._origin_ids is None:
        return "the robot is not a Pinocchio robot whose contacts read their frames' origins"
    if plant.constraints:
        return "the plant has a rigid constraint"
    contacts: Any = plant.contacts  # PlaneContacts, once checked
    if not all(type(c) is PlaneContact and c.friction is None for c in contacts):
        return "the contacts are not frictionless planes"
    if not all(type(c.law) in NORMAL_LAWS for c in contacts):
        return "a contact's normal law is not one of " + ", ".join(law.__name__ for law in NORMAL_LAWS)
    return None


class CompiledPlaneStep:
    """The compiled physics step of ``plant`` (:func:`why_not` None), with its work arrays:
    P (o, 3) [m] and JS (o, 6, n) the contact frames' origins and Jacobians in W, W (m, 6)
    [N, N m] the contacts' wrenches, R (n,) [N m] their reaction, ``tau_net`` (n,) [N m] the
    torque of the articulated-body algorithm, S (m, 2) the planes' offsets and rates, as
    the last call left them. The contacts' parameters are read when it is made and again
    whenever one of them has changed (:meth:`ready`)."""

    def __init__(self, plant: "Plant") -> None:
        self._plant = plant
        self._ids: tuple[int, ...] = plant._origin_ids or ()  # the contacts' frames, by id
        n, m, o = plant.robot.nq, len(plant.contacts), len(self._ids)
        self.shape = (n,)  #: the shape of q, q̇ and τ
        self.P, self.JS = np.zeros((o, 3)), np.zeros((o, 6, n))
        self.W, self.R, self.tau_net = np.zeros((m, 6)), np.zeros(n), np.zeros(n)
        self._undamped = np.zeros(n)
        self._read()

    def _read(self) -> None:
        """The contacts' rows (:func:`._plane_kernel.contact_reaction`'s ``planes``), the fixed
        planes' offsets, the moving planes' profiles, and what they were read from."""
        contacts: Any = self._plant.contacts  # PlaneContacts (why_not)
        rows = []
        for c, (_, oi) in zip(contacts, self._plant._contact_origins):
            law = c.law
            code = NORMAL_LAWS.index(type(law))
            a, b, e = law.k, getattr(law, ("", "d", "lam")[code], 0.0), getattr(law, "n", 1.0)
            rows.append([*c._n, *c._c, code, a, b, e, oi])
        self.planes = np.array(rows, dtype=float).reshape(len(contacts), 11)
        self.S = np.array([[0.0 if c._rest is None else c._rest, 0.0] for c in contacts]).reshape(len(contacts), 2)
        self.moving = tuple((i, c._motion) for i, c in enumerate(contacts) if c._rest is None)
        self._keys = tuple((c.law, c.friction, c._n, c._c, c._motion) for c in contacts)

    def ready(self) -> bool:
        """Whether the step carries the plant's contacts as they are now: True where none has
        changed since they were read, or where the changed ones are still carried (they are
        read again); False where one no longer is (the plant then takes its Python step)."""
        contacts: Any = self._plant.contacts
        for c, (law, friction, normal, point, motion) in zip(contacts, self._keys):
            if c.law is not law or c.friction is not friction or c._n is not normal or c._c is not point \
                    or c._motion is not motion:
                if why_not(self._plant) is not None:
                    return False
                self._read()
                return True
        return True

    def frames(self, model: Any, data: Any, q: np.ndarray) -> None:
        """P and JS at q [rad]: the joint Jacobians at q, then each frame's placement and
        Jacobian (``PinocchioRobot.step_origins_by_id``'s calls, in its order)."""
        P, JS = self.P, self.JS
        _joint_jacobians(model, data, q)
        for oi, fid in enumerate(self._ids):
            P[oi] = _frame_placement(model, data, fid).translation
            JS[oi] = _frame_jacobian(model, data, fid, _LWA)

    def damping(self, robot: Any) -> np.ndarray:
        """The robot's joint damping F [N m s/rad] as its forward dynamics applies it (zeros
        where it is not damped)."""
        return robot._damping if robot._damped else self._undamped

    def offsets(self, t: float) -> None:
        """S at t [s] for the moving planes (s, ṡ of their profiles)."""
        S = self.S
        for i, motion in self.moving:
            S[i, 0], S[i, 1], _ = motion(t)

    def step(self, q: np.ndarray, qd: np.ndarray, t: float, dt: float, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The semi-implicit Euler step from (q [rad], q̇ [rad/s], t [s]) over Δt [s] under τ
        [N m] (float vectors of n entries, checked by the caller): new arrays (q', q̇')."""
        plant = self._plant
        robot: Any = plant.robot  # a PinocchioRobot (why_not)
        model, data = robot.model, robot.data
        P, JS, tau_net = self.P, self.JS, self.tau_net
        _joint_jacobians(model, data, q)  # frames(), inline
        for oi, fid in enumerate(self._ids):
            P[oi] = _frame_placement(model, data, fid).translation
            JS[oi] = _frame_jacobian(model, data, fid, _LWA)
        if self.moving:
            self.offsets(t)
        _step_torque(P, JS, qd, self.planes, self.S, self.W, self.R, tau, self.damping(robot), tau_net)
        q_new, qd_new = q.copy(), qd.copy()
        if _euler_update(q_new, qd_new, _aba(model, data, q, qd, tau_net), dt, plant._q_lo, plant._q_hi,
                         plant.joint_stops, math.inf) == -1.0:
            return plant._joint_stops(q_new, qd_new)
        return q_new, qd_new


def plane_step(plant: "Plant") -> CompiledPlaneStep | None:
    """The compiled step of ``plant`` where it carries it (:func:`why_not`), else None."""
    return CompiledPlaneStep(plant) if why_not(plant) is None else None


__all__ = ["NORMAL_LAWS", "CompiledPlaneStep", "plane_step", "why_not"]

"""The project's bilateral 6-D elastic environment on MuJoCo: its wrench from MuJoCo's own
kinematics of the contact site, applied as an external wrench on the site's body.

:class:`~forcecontrol.environments.LinearElasticContact` is the spring

    f = K (p − x_o),     μ = K_o log(R R_oᵀ)           (Chiaverini & Sciavicco 1988, eq. 16)

at a robot frame (p [m], R in W; K, K_o symmetric positive semidefinite, possibly rank
deficient, in W), the wrench h = [f; μ] the robot exerts on the environment. MuJoCo cannot
express it as one of its constraints (docs/mujoco.md, "The 6-D elastic environment"): a weld
has one solref for its six rows, each row's stiffness scaled by that row's diagApprox (the
body's translational invweight0 on the three position rows, its rotational one on the three
orientation rows), so it gives one isotropic translational and one isotropic rotational
stiffness in a ratio the model fixes; a contact is unilateral, with one normal row.

So it is applied as a force MuJoCo does not solve for, computed from MuJoCo's state:

- the pose (p, R) is MuJoCo's site at the contact frame, ``site_xpos`` and ``site_xmat``
  after MuJoCo's own forward kinematics (``mj_kinematics``, or ``mj_step1`` in a step), the
  twist J q̇ from ``mj_jacSite``; the law is the contact's own ``wrench`` method, evaluated
  on that state (the one thing the two plants share);
- the force on the robot, −h, is written to ``xfrc_applied`` of the site's body (force, and
  the moment carried from the site to the body's centre of mass ``xipos``, where MuJoCo
  applies it): MuJoCo maps it to the joints with its own Jacobian (``mj_xfrcAccumulate``),
  and, being an external force on the body, it enters ``cfrc_ext`` and so what MuJoCo's
  force/torque site sensors measure across a cut (``qfrc_applied`` would move the joints the
  same way but a wrist sensor would not feel it, and a passive callback is one global hook for
  every model of the process and would need the same: qfrc_passive is not felt either);
- explicitly, from the state at the start of each step, held over the step: the penalty
  contact of the project's Plant under semi-implicit Euler, which MuJoCo's Euler is. RK4's
  stages would need the wrench at their own states, which a force held over ``mj_step`` is
  not: RK4 is refused with such a contact (:class:`~forcecontrol.sim.mujoco_plant.MujocoPlant`).

MuJoCo's dynamics, kinematics and integrator are then independent of the project's; only the
law's formula is shared.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..robots.state import FrameState

if TYPE_CHECKING:  # pragma: no cover
    from ..environments.elastic import LinearElasticContact
    from .mujoco_model import MujocoModel


class MujocoElasticWrenches:
    """The wrenches of ``contacts`` at MuJoCo's current kinematics, applied to MuJoCo.

    Parameters
    ----------
    model: the MujocoModel; it must have a site at each contact's frame
        (``MujocoModel(..., site_frames=)``).
    contacts: the LinearElasticContacts (or any Contact whose ``wrench`` reads a FrameState's
        p, R and v only: J̇q̇ is not given, NaN).

    Attributes
    ----------
    site_ids, body_ids: per contact, the MuJoCo site at its frame and the body carrying it.
    last: (c, 6) the wrenches h [N, N m] the robot exerts, in W, about each frame's origin, of
        the last :meth:`apply`.
    """

    def __init__(self, model: "MujocoModel", contacts: Sequence["LinearElasticContact"]) -> None:
        mj = model._mj
        self.model = model
        self.contacts = tuple(contacts)
        self.site_ids = [mj.mj_name2id(model.model, mj.mjtObj.mjOBJ_SITE, c.frame) for c in self.contacts]
        for c, sid in zip(self.contacts, self.site_ids):
            if sid < 0:
                raise ValueError(f"MujocoElasticWrenches: the model has no site at {c.frame!r} (site_frames=)")
        self.body_ids = [int(model.model.site_bodyid[s]) for s in self.site_ids]
        self.last = np.zeros((len(self.contacts), 6))
        self._jac = np.zeros((3, model.model.nv)), np.zeros((3, model.model.nv))
        self._nan6 = np.full(6, np.nan)

    def frame_state(self, i: int) -> FrameState:
        """The contact frame of contact i from MuJoCo's current kinematics: p = ``site_xpos``
        [m], R = ``site_xmat``, J = [jacp; jacr] of ``mj_jacSite`` (6, n) in W at the site,
        v = J q̇ [m/s, rad/s] from MuJoCo's ``qvel``; J̇q̇ is not computed (NaN)."""
        mj, m, d = self.model._mj, self.model.model, self.model.data
        sid = self.site_ids[i]
        jacp, jacr = self._jac
        mj.mj_jacSite(m, d, jacp, jacr, sid)
        J = np.vstack((jacp, jacr))
        return FrameState(np.array(d.site_xpos[sid]), np.array(d.site_xmat[sid]).reshape(3, 3), J, self._nan6,
                          J @ np.asarray(d.qvel))

    def apply(self, t: float) -> np.ndarray:
        """Each contact's wrench h_i at time t [s] from MuJoCo's current kinematics (positions
        of ``mj_kinematics`` or ``mj_step1``, and ``mj_comPos`` for the Jacobian), written to
        ``xfrc_applied`` as the force −f_i on the robot and the moment −μ_i + (p_i − c_b) × (−f_i)
        about the body's centre of mass c_b = ``xipos`` (several contacts on one body add);
        returns the (c, 6) wrenches h [N, N m] in W about each frame's origin (:attr:`last`)."""
        d = self.model.data
        for b in set(self.body_ids):
            d.xfrc_applied[b] = 0.0
        for i, c in enumerate(self.contacts):
            fs = self.frame_state(i)
            h = c.wrench(fs, t)
            self.last[i] = h
            b = self.body_ids[i]
            arm = fs.p - np.asarray(d.xipos[b])
            d.xfrc_applied[b, :3] -= h[:3]
            d.xfrc_applied[b, 3:] -= h[3:] + np.cross(arm, h[:3])
        return self.last.copy()

    def clear(self) -> None:
        """No external wrench on the contacts' bodies."""
        for b in set(self.body_ids):
            self.model.data.xfrc_applied[b] = 0.0

    def on_subtree(self, root_body: str) -> tuple[str, ...]:
        """The names of the contacts whose body lies in the subtree of ``root_body`` (those a
        site force/torque sensor beyond that body feels: MuJoCo's ``cfrc_ext`` of the bodies
        beyond the cut)."""
        mj, m = self.model._mj, self.model.model
        root = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, root_body)
        out = []
        for c, b in zip(self.contacts, self.body_ids):
            while b not in (0, root):
                b = int(m.body_parentid[b])
            if b == root:
                out.append(c.name)
        return tuple(out)

    def metadata(self) -> dict[str, Any]:
        """Per contact, what it is on MuJoCo, for a Result."""
        m = self.model.model
        out: dict[str, Any] = {}
        for c, b in zip(self.contacts, self.body_ids):
            out[c.name] = {
                "law": f"{type(c).__name__}.wrench at MuJoCo's site pose (site_xpos, site_xmat; twist from mj_jacSite)",
                "applied": f"xfrc_applied on body {self.model._mj.mj_id2name(m, self.model._mj.mjtObj.mjOBJ_BODY, b)!r}, "
                           "from the state at each step's start, held over the step (explicit)",
            }
        return out


__all__ = ["MujocoElasticWrenches"]

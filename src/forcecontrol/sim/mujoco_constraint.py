"""The project's rigid plane constraint on MuJoCo: a stiff, bilateral tendon equality.

:class:`~forcecontrol.environments.PlaneConstraint` keeps a frame origin p on a moving plane,
Φ = nᵀ(p − point) − s(t) = 0, bilaterally: the force on the robot is n λ, λ of either sign,
solved exactly by the project's Plant (Lagrange multipliers, Baumgarte drift correction).
MuJoCo's constraints are soft, and it has no point-on-plane equality (``connect`` fixes a
point, ``weld`` a pose). A contact pair is not one either: MuJoCo activates a contact exactly
where its spring is at rest (dist < margin, reference on dist − margin: measured), so two
facing contacts leave, on a moving plane whose velocity must be put into the geometry (below),
a band of 2 timeconst |ṡ| where the side that would pull is off (1.3 mm on
ohkami-nonlinear-feedback's plate: MuJoCo's force fell to 0 against our 5 N).

So each constraint is a **tendon equality**: a spatial tendon from the frame's site to an
anchor site on a mocap body D = :data:`ANCHOR_DISTANCE` behind the plane along −n, held at
length D. Its length L = |p − a| = D + Φ + |y|²/(2D) + O(|y|⁴/D³) (y the offset along the
plane from the anchor's foot, the frame's place at the run's start): the plane, to
|y|²/(2D) = 5e-7 m at |y| = 1 m of travel along it. An equality is
bilateral and always active. Its soft law, in MuJoCo's own terms with
solref = (timeconst, 1), timeconst = :data:`TIMECONST_STEPS` · dt, and a constant impedance
d = :data:`CONSTRAINT_IMPEDANCE`:

    a + B ṙ + K d r = −R f,   K = 1/(d² timeconst²),  B = 2/(d timeconst),  R = (1 − d)/d · A,

r = L − D, a = r̈ without J̇q̇, A the row's diagApprox: a critically damped violation at
1/timeconst, which under a steady force f gives way by f R/(K d) = f (1 − d) A timeconst².

The anchor is a mocap body, whose motion MuJoCo's row does not see (ṙ and a are the robot's
alone). It is put at ``foot + (s_M(t) − D) n``, the foot the frame's projection on the plane
at the run's first state, with

    s_M(t) = s(t) + 2 timeconst ṡ(t) + d timeconst² s̈(t)

(B/(K d) = 2 timeconst, 1/(K d) = d timeconst²), so that K d r + B ṙ + a is the relative
K d Φ + B (nᵀṗ − ṡ) + (nᵀp̈ − s̈): the reference is the moving plane's, as the project's
∂Φ/∂t = −ṡ and γ = −s̈ make it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..environments.constraint import PlaneConstraint
    from .mujoco_model import MujocoModel

#: MuJoCo's timeconst of a constraint, in physics steps (MuJoCo's guidance: at least 2)
TIMECONST_STEPS = 2.0
#: the constant impedance d of a constraint: its steady give is (1 − d) A timeconst² per newton
CONSTRAINT_IMPEDANCE = 0.99
#: how far behind the plane the tendon's anchor lies [m]: the plane's curvature error |y|²/(2D)
ANCHOR_DISTANCE = 1e6


class MujocoPlaneConstraints:
    """The PlaneConstraints of a plant as stiff tendon equalities (module docstring).

    Build the :class:`~forcecontrol.sim.mujoco_model.MujocoModel` with ``site_frames`` the
    constraints' frames and ``extend=`` :meth:`extend`, then :meth:`attach` it.

    Attributes
    ----------
    timeconst: MuJoCo's timeconst [s] of the equalities (:meth:`set_step`).
    """

    def __init__(self, constraints: Sequence["PlaneConstraint"]) -> None:
        self.constraints = tuple(constraints)
        self.timeconst = 0.0
        self.impedance = CONSTRAINT_IMPEDANCE
        self.model: "MujocoModel | None" = None
        #: where each anchor's line meets the plane at rest [m] in W (:meth:`first_state`)
        self._feet = [np.array(c.point, dtype=float) for c in self.constraints]

    def _attached(self, method: str) -> "MujocoModel":
        """The model :meth:`attach` gave; RuntimeError naming ``method`` before it."""
        if self.model is None:
            raise RuntimeError(f"MujocoPlaneConstraints.{method}: call attach(model, dt) first, with the "
                               "MujocoModel built with extend=")
        return self.model

    def moving(self) -> bool:
        """Whether a constraint's plane moves (its anchor is then moved before each step): any
        motion but a :class:`~forcecontrol.profiles.Hold`, which holds the plane at its value
        (zero or not) for all t."""
        from ..profiles import Hold

        return any(not isinstance(c.motion, Hold) for c in self.constraints)

    def extend(self, spec: Any) -> None:
        """Add to the MjSpec, per constraint: a mocap body ``<name>_anchor`` with its site,
        the spatial tendon ``<name>`` from the frame's site to it and the equality ``<name>``
        on that tendon."""
        import mujoco

        for c in self.constraints:
            body = spec.worldbody.add_body(name=f"{c.name}_anchor", mocap=True,
                                           pos=c.point + (float(c.motion(0.0)[0]) - ANCHOR_DISTANCE) * c.normal)
            body.add_site(name=f"{c.name}_anchor")
            tendon = spec.add_tendon(name=c.name)
            tendon.wrap_site(c.frame)
            tendon.wrap_site(f"{c.name}_anchor")
            spec.add_equality(name=c.name, type=mujoco.mjtEq.mjEQ_TENDON, name1=c.name)

    def attach(self, model: "MujocoModel", dt: float) -> None:
        """Use ``model`` (built with :meth:`extend`), its equalities stiff for the step dt [s]."""
        mj, m = model._mj, model.model
        self.model = model
        self._ids = []
        for c in self.constraints:
            eq = mj.mj_name2id(m, mj.mjtObj.mjOBJ_EQUALITY, c.name)
            ten = mj.mj_name2id(m, mj.mjtObj.mjOBJ_TENDON, c.name)
            body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, f"{c.name}_anchor")
            # MuJoCo holds L − L0 = data[0], L0 the length at qpos0 with the anchor where it was built
            m.eq_data[eq, :5] = [ANCHOR_DISTANCE - float(m.tendon_length0[ten]), 0.0, 0.0, 0.0, 0.0]
            self._ids.append((eq, ten, int(m.body_mocapid[body])))
        self.set_step(dt)

    def first_state(self, t: float) -> None:
        """At the first state of a run (MuJoCo's current one, after a forward pass; t [s]):

        - each anchor's foot is put at the frame's projection on the plane, so that the
          plane's curvature |y|²/(2D) counts from where the run starts (from the plane's
          ``point`` it was 8.5e-7 m at ohkami-2link-lqr's start, 0.3 N through K d / A);
        - each row's A [1/kg], the tendon's ``tendon_invweight0``, is set to its mobility
          ℓ M⁻¹ ℓᵀ (ℓ = ``ten_J``, the length's gradient) there, a constant of the run as a
          contact's is of the model. MuJoCo's own value, computed at qpos0, is 0 where the zero
          pose cannot move the frame along n (the 2-link arm stretched along the wall's
          normal): R then is MuJoCo's floor 1e-15, a hard row that turns the rounding of L
          (ε D = 2e-10 m) into kN of force.

        :class:`~forcecontrol.sim.mujoco_plant.MujocoPlant` calls it from its first ``terms``
        after a reset, then runs the forward pass again."""
        m = self._attached("first_state")
        mm, d = m.model, m.data
        for i, c in enumerate(self.constraints):
            p = np.array(d.site_xpos[m._frame_ids[c.frame][0]])
            self._feet[i] = p - c.normal * float(c.normal @ (p - c.point))
        self.set_time(t)
        M = np.zeros((mm.nv, mm.nv))
        try:  # MuJoCo >= 4: mj_fullM(m, d, dst)
            m._mj.mj_fullM(mm, d, M)
        except TypeError:  # MuJoCo 3: mj_fullM(m, dst, qM)
            m._mj.mj_fullM(mm, M, d.qM)
        for _, ten, _ in self._ids:
            ell = self._length_gradient(ten)
            mm.tendon_invweight0[ten] = float(ell @ np.linalg.solve(M, ell))

    def _length_gradient(self, ten: int) -> np.ndarray:
        """(n,) ∂L/∂q of tendon ``ten`` at MuJoCo's last forward pass (``ten_J``, dense, or
        MuJoCo's sparse rows when it stores them so)."""
        m = self._attached("_length_gradient")
        mm, d = m.model, m.data
        J = np.array(d.ten_J).reshape(-1)
        if J.size == mm.ntendon * mm.nv:
            return J.reshape(mm.ntendon, mm.nv)[ten].copy()
        ell = np.zeros(mm.nv)  # sparse: row ``ten`` from its start and column indices
        adr, nnz = int(d.ten_J_rowadr[ten]), int(d.ten_J_rownnz[ten])
        ell[np.array(d.ten_J_colind[adr:adr + nnz], dtype=int)] = J[adr:adr + nnz]
        return ell

    def set_step(self, dt: float) -> None:
        """solref = (TIMECONST_STEPS · dt, 1) and solimp = (d, d, 1e-3, 0.5, 2) on every equality."""
        m = self._attached("set_step")
        self.timeconst = TIMECONST_STEPS * float(dt)
        for eq, _, _ in self._ids:
            m.model.eq_solref[eq] = [self.timeconst, 1.0]
            m.model.eq_solimp[eq] = [self.impedance, self.impedance, 1e-3, 0.5, 2.0]
        self.set_time(m.time)

    def set_time(self, t: float) -> None:
        """Each anchor at foot + (s_M(t) − D) n (module docstring; the foot on the plane at
        rest, :meth:`first_state`)."""
        m = self._attached("set_time")
        tc, d = self.timeconst, self.impedance
        for c, foot, (_, _, mocap) in zip(self.constraints, self._feet, self._ids):
            s, sd, sdd = c.motion(float(t))
            s_M = float(s) + 2.0 * tc * float(sd) + d * tc * tc * float(sdd)
            m.data.mocap_pos[mocap] = foot + (s_M - ANCHOR_DISTANCE) * c.normal

    def multipliers(self) -> np.ndarray:
        """(m,) λ [N] of each constraint at MuJoCo's last forward pass: the force on the robot
        along +n, f nᵀ(p − a)/L with f the equality row's ``efc_force`` (its force along the
        tendon's length, on the robot)."""
        m = self._attached("multipliers")
        d = m.data
        lam = np.zeros(len(self.constraints))
        rows = {int(d.efc_id[i]): i for i in range(d.nefc) if int(d.efc_type[i]) == int(m._mj.mjtConstraint.mjCNSTR_EQUALITY)}
        for i, (c, (eq, _, mocap)) in enumerate(zip(self.constraints, self._ids)):
            if eq not in rows:
                continue
            sid = m._frame_ids[c.frame][0]
            u = np.array(d.site_xpos[sid]) - np.array(d.mocap_pos[mocap])
            lam[i] = float(d.efc_force[rows[eq]]) * float(c.normal @ u) / float(np.linalg.norm(u))
        return lam

    def violations(self, t: float) -> np.ndarray:
        """(m,) Φ = nᵀ(p − point) − s(t) [m] at MuJoCo's site of each constraint's frame."""
        m = self._attached("violations")
        return np.array([c.phi(np.array(m.data.site_xpos[m._frame_ids[c.frame][0]]), t)[0] for c in self.constraints])

    def diag_approx(self, i: int) -> float:
        """A [1/kg] of constraint i's row: the tendon's ``tendon_invweight0``."""
        return float(self._attached("diag_approx").model.tendon_invweight0[self._ids[i][1]])

    def metadata(self) -> dict[str, Any]:
        """Per constraint, how it is built on MuJoCo, for a Result."""
        m = self._attached("metadata")
        out: dict[str, Any] = {}
        for i, (c, (eq, _, _)) in enumerate(zip(self.constraints, self._ids)):
            out[c.name] = {
                "built": f"a tendon equality to a mocap anchor {ANCHOR_DISTANCE:g} m behind the plane (bilateral)",
                "solref": m.model.eq_solref[eq].tolist(), "solimp": m.model.eq_solimp[eq].tolist(),
                "diag_approx_per_kg": self.diag_approx(i),
                "steady_give_m_per_N": (1.0 - self.impedance) * self.diag_approx(i) * self.timeconst**2,
            }
        return out


__all__ = ["ANCHOR_DISTANCE", "CONSTRAINT_IMPEDANCE", "TIMECONST_STEPS", "MujocoPlaneConstraints"]

"""MuJoCo as the true robot behind ``simulate``: the plant interface of :class:`~forcecontrol.sim.Plant`
with MuJoCo's dynamics, contact and integrator.

A :class:`MujocoPlant` replaces a :class:`~forcecontrol.sim.Plant` that a scenario built
(``sim.plant = "mujoco"``; :meth:`MujocoPlant.from_plant`). It holds two descriptions of the
same robot:

- the project's robot (a :class:`~forcecontrol.robots.PinocchioRobot`, a
  :class:`~forcecontrol.robots.PlanarArm` or a :class:`~forcecontrol.robots.LinearAxis`), for
  the kinematics the sensors, the log and the controller's observation need (frame poses,
  Jacobians, M and h reported in :class:`~forcecontrol.sim.plant.Terms`);
- a :class:`~forcecontrol.sim.mujoco_model.MujocoModel` compiled from the robot's URDF (a
  closed-form robot's URDF twin, :mod:`~forcecontrol.sim.mujoco_robots`), which is the truth:
  the joint state evolves by MuJoCo's equations

      M(q) q̈ + c(q, q̇) = τ + Jᵀ f_c,    f_c = MuJoCo's soft contact,

  and the contact wrench logged and sensed is the one MuJoCo's solver found.

The contact law (docs/mujoco.md, :mod:`~forcecontrol.sim.mujoco_model`): each compliant
plane's normal law f_n = k δ + c δ̇ is mapped exactly onto solref/solimp, so that MuJoCo
gives ``f_n = k δ + c δ̇ + m_R δ̈`` with m_R = d/((1 − d) A) the added mass of its soft
constraint (0.4 g on the Panda at the default d = 1e-4). A moving plane rides a mocap body
placed at s(t) + (c/k) ṡ(t), so that the plane's velocity enters δ̇
(:meth:`~forcecontrol.sim.mujoco_model.MujocoModel.surface_shift`). A Coulomb
friction (μ, regularised below v_reg) is MuJoCo's soft elliptic cone with impratio ι = 100
and a stick slope c_t = μ f_n / v_reg set before each step from the normal law at the step's
state: inside the band F_t = μ f_n |v_t|/v_reg, the project's chord, and beyond it |F_t| = μ f_n
with f_n = (k δ + (μ/ι) c_t |v_t|)/(1 + μ²/ι), an excess over k δ of (μ²/ι)(|v_t|/v_reg − 1)
k δ/(1 + μ²/ι) while sliding (0.13 % at μ = 0.3, 2.5 v_reg; docs/mujoco.md). Joint position limits
are the project's inelastic stops (:class:`~forcecontrol.sim.Plant`), applied to MuJoCo's
state after each step; MuJoCo's own soft limits are off.

The integrator: ``"semi-implicit-euler"`` runs MuJoCo's ``Euler`` (q̇ first, then q with the
new q̇: the same scheme as the project's; MuJoCo's implicit joint damping in it is disabled,
``mjDSBL_EULERDAMP``, so that the damping is explicit as in ours), and ``"rk4"`` MuJoCo's
``RK4``. Euler is preferred to ``implicitfast`` so that, the scheme being the same, a
difference between the two plants is one of the model (contact, constraint solver), not of
the integrator: an open-loop torque sequence gives the same joints to 5e-14 rad over 1 s on
the Panda, 1e-16 on the PUMA 560 with its joint damping (tests/sim/test_mujoco_plant.py).

A :class:`~forcecontrol.environments.LinearElasticContact` (a 6-D spring MuJoCo has no
constraint for) is applied as an external wrench from MuJoCo's own kinematics of the contact
site, explicit over each step (:mod:`~forcecontrol.sim.mujoco_elastic`). A rigid
:class:`~forcecontrol.environments.PlaneConstraint` is a stiff, bilateral tendon equality to a
mocap anchor far behind the plane, solref (2 dt, 1), impedance 0.99
(:mod:`~forcecontrol.sim.mujoco_constraint`): MuJoCo's constraint is soft, and gives way by
(1 − d) A timeconst² per newton.

What MuJoCo does not express is refused with a ConfigError naming ``sim.plant``, never
approximated: rigid constraints other than PlaneConstraint, the project's joint Coulomb
friction (``sim.joint_friction``), robots other than a PinocchioRobot, a PlanarArm or a
LinearAxis, plane and box contact laws other than LinearSpring and KelvinVoigt, contacts other
than planes, boxes and LinearElasticContact, a moving plane or a LinearElasticContact under
RK4, friction laws other than Coulomb, a BoxContact without a sphere (ρ = 0) or boxes of
different radii. Contacts may be at several frames (on several links): each frame has its
own sphere.

A wrist force/torque sensor with a tool (``ForceSensorSpec.tool``, passed in
``force_sensors``) is MuJoCo's force and torque site sensors beyond the link that carries the
tool: ``simulate``'s sensor bank takes its raw reading (:meth:`MujocoPlant.sensor_wrench`: the
tool's weight and inertial load included, at the control instant's state) and runs the rest of
the sensor's chain on it, so that the F/T is MuJoCo's, not the project's sensor model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .._validation import as_vector
from ..errors import ConfigError
from .mujoco_constraint import MujocoPlaneConstraints
from .mujoco_elastic import MujocoElasticWrenches
from .mujoco_model import DEFAULT_IMPEDANCE, DEFAULT_TOOL_RADIUS, MujocoBox, MujocoModel, MujocoPlane
from .mujoco_robots import pinocchio_twin
from .plant import INTEGRATORS, Plant, PlantInterface, Terms

if TYPE_CHECKING:  # pragma: no cover
    from ..robots.base import RobotModel
    from .sensors import ForceSensorSpec

#: the ``sim.plant`` choices: the project's own plant and MuJoCo
PLANT_CHOICES = ("forcecontrol", "mujoco")

_NO_LAMBDA = np.zeros(0)
_NO_LAMBDA.flags.writeable = False


def _refuse(what: str) -> ConfigError:
    return ConfigError(f"sim.plant: mujoco cannot express {what}; use sim.plant=forcecontrol")


class MujocoPlant:
    """The plant interface of :class:`~forcecontrol.sim.Plant` on MuJoCo (module docstring).

    Build it with :meth:`from_plant` from the Plant a scenario made; that Plant keeps the
    contacts (names, frames, laws), the joint stops and their record.

    Parameters
    ----------
    plant: the project's Plant it replaces: its robot (a PinocchioRobot loaded from a URDF, or a
        PlanarArm or LinearAxis, loaded through its URDF twin),
        its compliant plane contacts and boxes (at one frame or several: each frame touches
        through its own sphere; a BoxContact's radius ρ > 0 is the spheres' radius, a box
        geom pairs with it: :class:`~forcecontrol.sim.mujoco_model.MujocoBox`),
        LinearElasticContacts and PlaneConstraints, no joint friction.
    impedance: MuJoCo's constant solimp d of every contact, in (0, 1) (the added mass m_R
        grows with it: :data:`~forcecontrol.sim.mujoco_model.DEFAULT_IMPEDANCE`).
    ft_mount, ft_frame: a wrist force/torque sensor, MuJoCo's site sensors at the frame
        ``ft_frame`` (default the tool frame) on the tool beyond the link ``ft_mount``
        (:class:`~forcecontrol.sim.mujoco_model.MujocoModel`); read by :meth:`ft_reading`.
        None: no sensor (the tool's fixed links are then fused into their parent), unless
        ``force_sensors`` has one with a tool.
    force_sensors: the run's :class:`~forcecontrol.sim.sensors.ForceSensorSpec` list. The one
        whose ``tool`` is set (a wrist sensor fixed to a link, the tool the links beyond it)
        is built as MuJoCo's site sensors at its frame, beyond the link whose
        :func:`~forcecontrol.sensing.tool.tool_from_model` load is its tool (the mount is
        found from the tool: the spec names no link), and ``simulate``'s sensor bank reads its
        raw wrench from MuJoCo (:meth:`sensor_wrench`). At most one (one site is built); not
        with ``ft_mount``.

    Attributes
    ----------
    robot, contacts, constraints, frames: as the Plant's.
    model: the MujocoModel; its ``data`` holds MuJoCo's state, the truth of the run.
    """

    def __init__(self, plant: Plant, *, impedance: float = DEFAULT_IMPEDANCE, ft_mount: str | None = None,
                 ft_frame: str | None = None, force_sensors: Sequence["ForceSensorSpec"] = ()) -> None:
        from ..environments.box import BoxContact
        from ..environments.elastic import LinearElasticContact
        from ..environments.plane import PlaneContact
        from ..robots.linear_axis import LinearAxis
        from ..robots.pinocchio_robot import PinocchioRobot
        from ..robots.planar import PlanarArm

        if not isinstance(plant, Plant):
            raise ConfigError(f"plant: expected the project's Plant to replace, got {type(plant).__name__}")
        robot = plant.robot
        if not isinstance(robot, (PinocchioRobot, PlanarArm, LinearAxis)):
            raise _refuse(f"the robot {robot.name!r} ({type(robot).__name__}): it needs a robot loaded from a URDF "
                          "(PinocchioRobot) or one whose URDF it writes (PlanarArm, LinearAxis)")
        from ..environments.constraint import PlaneConstraint

        for rc in plant.constraints:
            if not isinstance(rc, PlaneConstraint):
                raise _refuse(f"the rigid constraint {rc.name!r} ({type(rc).__name__}): only PlaneConstraint is built "
                              "(as a stiff tendon equality)")
        if plant.joint_friction:
            raise _refuse("the joint Coulomb friction (sim.joint_friction=true): MuJoCo's frictionloss is another law "
                          "than the project's regularised one")
        for contact in plant.contacts:
            if not isinstance(contact, (PlaneContact, BoxContact, LinearElasticContact)):
                raise _refuse(f"the contact {contact.name!r} ({type(contact).__name__}): plane and box contacts and "
                              "LinearElasticContact are built")
        elastic = [c for c in plant.contacts if isinstance(c, LinearElasticContact)]
        frames = list(dict.fromkeys(c.frame for c in plant.contacts))
        planes = []
        plane_contacts = [c for c in plant.contacts if isinstance(c, PlaneContact)]
        for c in plane_contacts:
            try:
                planes.append(MujocoPlane.from_contact(c))
            except ConfigError as exc:
                raise _refuse(str(exc)) from None
        box_contacts, boxes = _boxes(plant.contacts)
        self._plant = plant
        self.robot: "RobotModel" = robot
        self.contacts = plant.contacts
        self.constraints = plant.constraints
        self.frames = plant.frames
        self.tool_frame = frames[0] if frames else robot.frame_names[-1]
        self.urdf_robot = pinocchio_twin(robot)  # the robot itself, or the twin of a closed form
        #: the name of the force sensor read from MuJoCo's site sensors (:meth:`sensor_wrench`), or None
        self.ft_sensor: str | None = None
        with_tool = [s for s in force_sensors if s.tool is not None]
        if with_tool:
            if ft_mount is not None:
                raise ConfigError("ft_mount: give either ft_mount or a force sensor with a tool, not both")
            if len(with_tool) > 1:
                raise _refuse(f"several force sensors with a tool ({', '.join(s.name for s in with_tool)}): one "
                              "wrist sensor is built from its site sensors")
            ft_mount, ft_frame = _tool_mount(robot, with_tool[0]), with_tool[0].frame
            self.ft_sensor = with_tool[0].name
        #: the PlaneConstraints, as stiff tendon equalities (mujoco_constraint)
        self._plane_constraints = [rc for rc in plant.constraints if isinstance(rc, PlaneConstraint)]  # all (above)
        self._rigid = MujocoPlaneConstraints(self._plane_constraints) if plant.constraints else None
        self.model = MujocoModel(self.urdf_robot, self.tool_frame, planes, impedance=impedance,
                                 joint_damping=True, ft_mount=ft_mount, ft_frame=ft_frame,
                                 plane_frames={c.name: c.frame for c in (*plane_contacts, *box_contacts)},
                                 boxes=boxes, tool_radius=boxes[0].radius if boxes else DEFAULT_TOOL_RADIUS,
                                 site_frames=[c.frame for c in elastic] + [c.frame for c in self._plane_constraints],
                                 extend=None if self._rigid is None else self._rigid.extend)
        if self._rigid is not None:
            self._rigid.attach(self.model, float(self.model.model.opt.timestep))
        #: the LinearElasticContacts, applied as MuJoCo external wrenches (mujoco_elastic)
        self._elastic = MujocoElasticWrenches(self.model, elastic) if elastic else None
        #: the project's Plant of those contacts alone: their step bound is the same law's
        self._elastic_plant = Plant(robot, elastic) if elastic else None
        self._elastic_index = [plant.contacts.index(c) for c in elastic]
        if with_tool:  # MuJoCo's cut feels every contact on the tool, the project's sensor those it names
            sensor = with_tool[0]
            chosen = set(sensor.contacts) if sensor.contacts is not None else \
                {c.name for c in plant.contacts if c.frame == sensor.frame}
            felt = set(self.model.ft_felt_planes())
            if self._rigid is not None and self.model.ft_root is not None:  # an equality acts on its site's body
                felt |= {rc.name for rc in self._plane_constraints
                         if _site_on_subtree(self.model, rc.frame, self.model.ft_root)}
            if self._elastic is not None and self.model.ft_root is not None:
                felt |= set(self._elastic.on_subtree(self.model.ft_root))
            if chosen != felt:
                raise _refuse(f"the force sensor {sensor.name!r} feeling the contacts {sorted(chosen)}: MuJoCo's site "
                              f"sensor beyond {ft_mount!r} feels those on the tool, {sorted(felt)}")
        self._tau = np.zeros(robot.nq)  # the torque of the last solve or step [N m]
        self._integrator = "semi-implicit-euler"
        # the contacts with a regularised Coulomb friction: their stick slope follows f_n
        pairs: list[tuple[Any, Any]] = [*zip(plane_contacts, planes), *zip(box_contacts, boxes)]
        self._friction = [(c, p) for c, p in pairs if p.mu is not None and p.v_reg is not None]
        self._terms: Terms | None = None  # the Terms of the last terms(): MuJoCo's data is at its state
        self._fresh = True  # no terms() or step() since the last reset: the run's first state is next

    @classmethod
    def from_plant(cls, plant: Plant, *, impedance: float = DEFAULT_IMPEDANCE,
                   force_sensors: Sequence["ForceSensorSpec"] = ()) -> "MujocoPlant":
        """The MuJoCo plant of the Plant a scenario built, with the wrist sensor of
        ``force_sensors`` that carries a tool (class docstring); ConfigError naming
        ``sim.plant`` for what MuJoCo does not express."""
        return cls(plant, impedance=impedance, force_sensors=force_sensors)

    # -- the plant interface -------------------------------------------------------------
    @property
    def joint_friction(self) -> bool:
        """Always False: the joint Coulomb friction is refused (module docstring)."""
        return False

    @joint_friction.setter
    def joint_friction(self, on: bool) -> None:
        if on:
            raise _refuse("the joint Coulomb friction (sim.joint_friction=true)")

    def set_step(self, dt_physics: float, integrator: str = "semi-implicit-euler") -> None:
        """MuJoCo's timestep [s] and integrator (module docstring) for the coming steps."""
        if integrator not in INTEGRATORS:
            raise ConfigError(f"sim.integrator: expected one of {list(INTEGRATORS)}, got {integrator!r}")
        mj = self.model._mj
        opt = self.model.model.opt
        if integrator == "rk4" and any(p.motion is not None for p in self.model.planes):
            raise _refuse("a moving plane with sim.integrator=rk4: its mocap body stays where it is during a step, "
                          "where RK4's stages need it at t + dt/2 and t + dt")
        if integrator == "rk4" and self._rigid is not None and self._rigid.moving():
            raise _refuse("a moving PlaneConstraint with sim.integrator=rk4: its mocap anchor stays where it is during "
                          "a step, where RK4's stages need it at t + dt/2 and t + dt")
        if integrator == "rk4" and self._elastic is not None:
            raise _refuse(f"a LinearElasticContact ({', '.join(c.name for c in self._elastic.contacts)}) with "
                          "sim.integrator=rk4: its wrench is applied from the state at the step's start and held over "
                          "the step, where RK4's stages need it at their own states")
        opt.timestep = float(dt_physics)
        if self._rigid is not None:
            self._rigid.set_step(dt_physics)
        opt.integrator = (mj.mjtIntegrator.mjINT_EULER if integrator == "semi-implicit-euler"
                          else mj.mjtIntegrator.mjINT_RK4)
        opt.disableflags |= mj.mjtDisableBit.mjDSBL_EULERDAMP  # joint damping explicit, as ours
        self._integrator = integrator
        self._plant.set_step(dt_physics, integrator)

    def reset(self) -> None:
        """A fresh MuJoCo state (its solver's warm start cleared), zero torque, the stops'
        record cleared."""
        self._plant.reset()
        self.model._mj.mj_resetData(self.model.model, self.model.data)
        self._set_time(0.0)
        self._tau = np.zeros(self.robot.nq)
        self._fresh = True

    def terms(self, q: np.ndarray, qd: np.ndarray, t: float, frames: Sequence[str] = ()) -> Terms:
        """The frames' kinematics (Pinocchio) and the contact wrenches MuJoCo finds at
        (q [rad], q̇ [rad/s]) under the torque last applied (MuJoCo's contact force
        depends on q̈ through m_R δ̈; at the first instant that torque is zero).

        ``wrenches[i]``: the wrench the robot exerts on contact i, in W, about the contact
        frame's origin [N, N m]; ``bias``: h + Σ Jᵀ h_i [N m] (reported, not used: MuJoCo
        solves its own dynamics); ``phi``: each PlaneConstraint's violation Φ [m] at MuJoCo's
        site (no rows A, b: MuJoCo solves its own constraint). The first call after a reset
        (of this and :meth:`step`) sets the constraints' row A to its mobility there and their
        anchors' feet (:meth:`~forcecontrol.sim.mujoco_constraint.MujocoPlaneConstraints.first_state`)."""
        st = self.robot.state(q, qd, self.frames if not frames else dict.fromkeys(self.frames + tuple(frames)))
        self._set_time(t)
        self._set_stick(st, t)
        self._forward(st.q, st.qd, self._tau)
        if self._first_state(t):
            self._forward(st.q, st.qd, self._tau)
        wrenches = np.zeros((len(self.contacts), 6))
        if self._elastic is not None:
            wrenches[self._elastic_index] = self._elastic.last
        bias = st.tau_bias.copy()
        for i, c in enumerate(self.contacts):
            if i not in self._elastic_index:
                wrenches[i] = self.model.contact_wrench(c.name)
            bias += st.frames[c.frame].J.T @ wrenches[i]
        if self._rigid is None:
            self._terms = Terms(st, wrenches, bias, None, None, None, np.zeros(0), ())
        else:  # the rows' violations at MuJoCo's site (A, b: MuJoCo solves its own constraint)
            self._terms = Terms(st, wrenches, bias, None, None, [rc.normal[None, :] for rc in self._plane_constraints],
                                self._rigid.violations(t), ())
        return self._terms

    def solve(self, terms: Terms, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ [rad/s²], λ [N]) MuJoCo's forward dynamics at the state of ``terms`` under τ [N m];
        λ (m,) each PlaneConstraint's force on the robot along +n from its equality row
        (empty without constraints)."""
        self._tau = as_vector(tau, self.robot.nq, "tau").copy()
        self._forward(terms.state.q, terms.state.qd, self._tau)
        lam = self._rigid.multipliers() if self._rigid is not None else _NO_LAMBDA
        return np.array(self.model.data.qacc), lam

    def ft_reading(self) -> np.ndarray:
        """(6,) the wrist sensor's reading [N, N m] at the state of the last :meth:`terms`,
        :meth:`solve` or :meth:`step`, in the project's convention (the wrench the tool exerts on
        the sensor, in its frame S: :meth:`MujocoModel.ft_reading`); ConfigError without
        ``ft_mount``. ``simulate``'s sensor bank reads it through :meth:`sensor_wrench` for a
        sensor built from ``force_sensors`` (docs/mujoco.md)."""
        return self.model.ft_reading()

    def sensor_wrench(self, spec: "ForceSensorSpec", terms: Terms) -> np.ndarray | None:
        """(6,) the raw reading r_S [N, N m] of the force sensor ``spec`` at the state of
        ``terms`` (the control instant the controller sees): MuJoCo's site sensors
        (:meth:`ft_reading`), the wrench the tool exerts on the sensor in S, about S's origin,
        its weight, its inertial load and the contacts on it included, under the torque being
        applied. None for a sensor not built from MuJoCo's (:attr:`ft_sensor`): the sensor bank
        then sums the contacts and the modelled tool itself (the optional hook of
        :class:`~forcecontrol.sim.plant.PlantInterface`).

        ``terms`` must be those of the last :meth:`terms` call (MuJoCo's data, after
        :meth:`terms` and :meth:`solve` at that state under the held torque, is there; after a
        :meth:`step` it would hold the step's start); ValueError otherwise."""
        if spec.name != self.ft_sensor:
            return None
        d = self.model.data
        if terms is not self._terms or not (np.array_equal(d.qpos, terms.state.q)
                                            and np.array_equal(d.qvel, terms.state.qd)):
            raise ValueError("sensor_wrench: expected the Terms of the plant's last terms() call, with MuJoCo's "
                             "state still there")
        return self.model.ft_reading()

    def constraint_wrenches(self, terms: Terms, lam: np.ndarray) -> np.ndarray:
        """(k, 6) the wrench the robot exerts at each PlaneConstraint, ``[−n λ; 0]`` in W, λ from
        :meth:`solve` (MuJoCo's two contact pairs of the constraint)."""
        cw = np.zeros((len(self.constraints), 6))
        for i, rc in enumerate(self._plane_constraints):
            cw[i, :3] = -rc.normal * lam[i]
        return cw

    def step(self, integrator: str, q, qd, t: float, dt: float, tau, first: Terms | None = None):
        """Advance (q [rad], q̇ [rad/s]) by dt [s] under τ [N m] held over the step: one
        ``mj_step`` with τ as ``qfrc_applied``, MuJoCo's integrator for ``integrator``,
        then the joint stops (class docstring). ``first`` is not needed (MuJoCo computes its
        own forward pass). The first call after a reset, if no :meth:`terms` came before it,
        sets the constraints' row A and anchors' feet at (q, q̇), as :meth:`terms` would."""
        if integrator != self._integrator or dt != self.model.model.opt.timestep:
            self.set_step(dt, integrator)
        mj, m, d = self.model._mj, self.model.model, self.model.data
        d.qpos[:] = q
        d.qvel[:] = qd
        d.qfrc_applied[:] = tau
        self._tau = np.array(tau, dtype=float)
        self._set_time(t)
        if self._rigid is not None and self._fresh:  # a step before any terms(): the run's first state is here
            self._forward(np.asarray(q, dtype=float), np.asarray(qd, dtype=float), self._tau)
            self._first_state(t)
        if self._friction:
            self._set_stick(self.robot.state(q, qd, self.frames, dynamics=False), t)
        if self._elastic is None:
            mj.mj_step(m, d)
        else:  # Euler (RK4 is refused): the elastic wrench at MuJoCo's kinematics of the step's start
            mj.mj_step1(m, d)
            self._elastic.apply(t)
            mj.mj_step2(m, d)
        q_new, qd_new = np.array(d.qpos), np.array(d.qvel)
        if self._plant.joint_stops:
            lo, hi = self.robot.q_limits
            if np.any(q_new < lo) or np.any(q_new > hi):
                q_new, qd_new = self._plant._joint_stops(q_new, qd_new)
                d.qpos[:] = q_new
                d.qvel[:] = qd_new
        return q_new, qd_new

    def contact_frequency_bound(self, q: np.ndarray) -> tuple[float, float]:
        """(ω [rad/s], c/m [1/s]) of the stiffest contact as :meth:`Plant.contact_frequency_bound`
        (factor 2 of margin), on the apparent mass along the stiffest direction plus MuJoCo's
        added mass m_R: ω = √(2 k / (m + m_R)), rate 2 c / (m + m_R) with c the contact's
        damping bound, the friction's steepest slope μ f_max / v_reg included (MuJoCo's stick
        is a viscous row explicit in the velocity, where our plant takes friction implicitly)."""
        if not self.contacts:
            return 0.0, 0.0
        st = self.robot.state(q, np.zeros(self.robot.nq), self.frames)
        Minv = np.linalg.inv(st.M)
        omega, rate = 0.0, 0.0
        if self._elastic_plant is not None:  # the same explicit law as in the Plant: the same bound
            omega, rate = self._elastic_plant.contact_frequency_bound(q)
        for c in self.contacts:
            if c.name not in self.model.pair_ids:
                continue
            Jv = st.frames[c.frame].J[:3]
            m_app = 1.0 / float(np.max(np.linalg.eigvalsh(Jv @ Minv @ Jv.T)))
            mass = m_app + self.model.added_mass(c.name)
            omega = max(omega, float(np.sqrt(2.0 * c.stiffness_bound() / mass)))
            rate = max(rate, 2.0 * c.damping_bound() / mass)
        return omega, rate

    def joint_rate_bound(self, q: np.ndarray) -> float:
        """The joints' damping rate [1/s] as :meth:`Plant.joint_rate_bound` (the same step
        as the project's plant; MuJoCo's Euler takes the damping implicitly and would not
        need it)."""
        return self._plant.joint_rate_bound(q)

    def joint_friction_metadata(self) -> dict:
        """The joint friction record of a Result: not applied (refused when asked)."""
        out = {"applied": False, "coulomb_N_m": np.asarray(self.robot.joint_coulomb_friction, dtype=float).tolist()}
        if np.any(out["coulomb_N_m"]):
            out["note"] = "the robot's joint Coulomb friction is left out of the MuJoCo plant (frictionloss 0)"
        return out

    def joint_limit_metadata(self, q_log: np.ndarray) -> dict:
        """The joint limits' record (the project's stops, :meth:`Plant.joint_limit_metadata`)."""
        return self._plant.joint_limit_metadata(q_log)

    def metadata(self) -> dict:
        """What this plant is, for a Result: MuJoCo's version, the integrator, the robot's
        description, and per contact the law asked, the solref/solimp that express it, A, m_R,
        whether it moves and its friction."""
        mm, mj = self.model, self.model._mj
        contacts = {}
        for p in mm.surfaces:
            pid = mm.pair_ids[p.name]
            entry: dict[str, Any] = {
                "k_N_per_m": p.k, "c_N_s_per_m": p.c,
                "solref": mm.model.pair_solref[pid].tolist(), "solimp": mm.model.pair_solimp[pid].tolist(),
                "diag_approx_per_kg": mm.contact_diag_approx(p.name), "added_mass_kg": mm.added_mass(p.name),
                "moving": p.motion is not None,
            }
            if p.mu is not None:
                entry.update(mu=p.mu, v_reg_m_per_s=p.v_reg, impratio=float(mm.model.opt.impratio),
                             stick_damping="mu f_n / v_reg, set each step" if p.v_reg is not None else p.stick_damping)
            contacts[p.name] = entry
        if self._elastic is not None:
            contacts.update(self._elastic.metadata())
        return {
            "name": "mujoco",
            "mujoco": mj.__version__,
            "integrator": {"semi-implicit-euler": "MuJoCo Euler (semi-implicit; joint damping explicit: mjDSBL_EULERDAMP)",
                           "rk4": "MuJoCo RK4"},
            "robot_description": "the URDF" if self.urdf_robot is self.robot else "the closed form's URDF twin",
            "tool_frame": self.tool_frame,
            "tool_radius_m": mm.tool_radius,
            "impedance_d": mm.impedance,
            "contacts": contacts,
            "force_sensor": None if self.model.ft_mount is None else {
                "name": self.ft_sensor, "mount": self.model.ft_mount, "frame": self.model.ft_frame,
                "source": ("MuJoCo's force and torque site sensors (the tool's weight and inertial load included), "
                           "then the sensor bank's noise, bias, saturation, filter, delay and processing")
                if self.ft_sensor is not None else "MuJoCo's site sensors, read by ft_reading() only"},
            "constraints": {} if self._rigid is None else self._rigid.metadata(),
            "joint_limits": "the project's inelastic stops after each MuJoCo step (MuJoCo's limits off)",
        }

    # -- helpers --------------------------------------------------------------------------
    def _set_time(self, t: float) -> None:
        """The moving planes (contacts and constraints) at time t [s]."""
        self.model.set_time(t)
        if self._rigid is not None:
            self._rigid.set_time(t)

    def _first_state(self, t: float) -> bool:
        """On the first :meth:`terms` or :meth:`step` after a reset (MuJoCo's data after a forward
        pass at the run's first state, t [s]): the constraints' row A and anchors' feet there
        (:meth:`~forcecontrol.sim.mujoco_constraint.MujocoPlaneConstraints.first_state`). Whether
        they were set (the caller then runs the forward pass again)."""
        fresh, self._fresh = self._fresh, False
        if self._rigid is None or not fresh:
            return False
        self._rigid.first_state(t)
        return True

    def _set_stick(self, st: Any, t: float) -> None:
        """Each friction contact's stick slope c_t = μ f_n / v_reg [N s/m], f_n = max(0,
        f(δ, δ̇)) the normal law at the state ``st`` (the project's regularised Coulomb force
        μ f_n |v_t|/v_reg below v_reg, which MuJoCo's cone then caps at μ f_n)."""
        for c, p in self._friction:
            fs = st.frames[c.frame]
            delta, delta_dot = c.penetration(fs.p, fs.v[:3], t)
            f_n = max(0.0, float(c.law(delta, delta_dot))) if delta > 0.0 else 0.0
            mu, v_reg = p.mu or 0.0, p.v_reg or 1.0  # both set for the contacts of _friction
            self.model.set_stick_damping(p.name, mu * f_n / v_reg)

    def _forward(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> None:
        """mj_forward at (q, q̇) under τ, the elastic contacts' wrenches from MuJoCo's
        kinematics there (at the model's time)."""
        mj, m, d = self.model._mj, self.model.model, self.model.data
        d.qpos[:] = q
        d.qvel[:] = qd
        d.qfrc_applied[:] = tau
        if self._elastic is not None:
            mj.mj_kinematics(m, d)
            mj.mj_comPos(m, d)
            self._elastic.apply(self.model.time)
        mj.mj_forward(m, d)


def _boxes(contacts: Sequence[Any]) -> tuple[list[Any], list[MujocoBox]]:
    """(the BoxContacts among ``contacts``, their MujocoBoxes): each a box geom paired with the
    tool sphere of the contact's radius ρ, which must be the same for every box (one sphere
    radius per model); ConfigError naming ``sim.plant`` for what MuJoCo cannot express."""
    from ..environments.box import BoxContact

    box_contacts = [c for c in contacts if isinstance(c, BoxContact)]
    boxes = []
    for c in box_contacts:
        try:
            boxes.append(MujocoBox.from_contact(c))
        except ConfigError as exc:
            raise _refuse(str(exc)) from None
    radii = sorted({b.radius for b in boxes})
    if len(radii) > 1:
        raise _refuse(f"boxes touched by spheres of different radii {radii} m: the model has one tool sphere radius")
    return box_contacts, boxes


def plant_for(plant: PlantInterface, choice: str, force_sensors: Sequence["ForceSensorSpec"] = ()) -> PlantInterface:
    """The plant ``sim.plant`` asks for: ``plant`` itself for "forcecontrol", its
    :class:`MujocoPlant` for "mujoco" (built from a project :class:`Plant`, with the wrist
    sensor of ``force_sensors`` that carries a tool read from MuJoCo's site sensors);
    ConfigError for another choice. Both have the interface ``simulate`` calls
    (:class:`PlantInterface`)."""
    if choice == "forcecontrol":
        return plant
    if choice == "mujoco":
        if not isinstance(plant, Plant):
            raise ConfigError(f"sim.plant: mujoco is built from the project's Plant, got a {type(plant).__name__}")
        return MujocoPlant.from_plant(plant, force_sensors=force_sensors)
    raise ConfigError(f"sim.plant: expected one of {list(PLANT_CHOICES)}, got {choice!r}")


def _tool_mount(robot: "RobotModel", spec: "ForceSensorSpec") -> str:
    """The link a sensor with a tool is fixed to: of the links on the rigid body of its frame,
    the outermost whose :func:`~forcecontrol.sensing.tool.tool_from_model` load is the spec's
    tool (mass to 1e-12 kg, centre of mass to 1e-12 m; links in between carry no mass, so
    any of them gives the same cut). ConfigError naming ``sim.plant`` when none is: the tool
    is then not the mass the robot carries beyond a link, and MuJoCo cannot feel it."""
    from ..sensing.tool import tool_from_model

    assert spec.tool is not None
    model = getattr(robot, "model", None)
    mount = None
    if model is not None and hasattr(model, "frames") and spec.frame in [f.name for f in model.frames]:
        names = [f.name for f in model.frames]
        joint = model.frames[names.index(spec.frame)].parentJoint
        for f in model.frames:
            if str(f.type) != "BODY" or f.parentJoint != joint:
                continue
            try:
                load = tool_from_model(robot, f.name, spec.frame)
            except ConfigError:
                continue
            if abs(load.mass_kg - spec.tool.mass_kg) <= 1e-12 and \
                    np.allclose(load.com_S, spec.tool.com_S, rtol=0.0, atol=1e-12):
                mount = f.name
    if mount is None:
        raise _refuse(f"the tool of the force sensor {spec.name!r} ({spec.tool.mass_kg:g} kg): it is not the load "
                      f"of the links beyond a link of the robot at {spec.frame!r} (tool_from_model)")
    return mount


def _site_on_subtree(model: MujocoModel, frame: str, root_body: str) -> bool:
    """Whether the site at ``frame`` lies on a body of the subtree of ``root_body`` (what a site
    sensor beyond that body feels)."""
    mj, m = model._mj, model.model
    root = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, root_body)
    b = int(m.site_bodyid[model._frame_ids[frame][0]])
    while b not in (0, root):
        b = int(m.body_parentid[b])
    return b == root


def plant_metadata(plant: PlantInterface) -> dict:
    """What the plant of a run is, for its Result: :meth:`MujocoPlant.metadata`, or
    ``{"name": "forcecontrol"}`` for the project's Plant."""
    if isinstance(plant, MujocoPlant):
        return plant.metadata()
    return {"name": "forcecontrol"}


__all__ = ["PLANT_CHOICES", "MujocoPlant", "plant_for", "plant_metadata"]

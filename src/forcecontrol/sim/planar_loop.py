"""A compiled closed loop for the 2-link planar arm's force control: parallel and hybrid
force/position control on the task-space decoupled arm (Chiaverini & Sciavicco 1988) and the
constrained LQR (Ohkami et al. 1996, §6); a scenario's run in one compiled call where its
set-up has this structure, the Result that :func:`~forcecontrol.sim.simulate` gives to
round-off.

The structure: a 2-link :class:`~forcecontrol.robots.PlanarArm` whose tool, on link 2, meets
a fixed frictionless spring plane (:class:`~forcecontrol.environments.PlaneContact` with a
:class:`~forcecontrol.environments.LinearSpring` or
:class:`~forcecontrol.environments.KelvinVoigt` law, at rest), an elastic environment
without moments (:class:`~forcecontrol.environments.LinearElasticContact`,
``f = K (p − x_o)``, eq. 16) or a rigid plane moving along its normal
(:class:`~forcecontrol.environments.PlaneConstraint`, Baumgarte-stabilised as the plant
holds it); a force sensor at the tool (bias, noise, delay);
:class:`~forcecontrol.control.DecoupledParallelControl` (eq. 13) or
:class:`~forcecontrol.control.HybridControl` on the task rows x, y of a model that differs
from the plant in its masses at most, or :class:`~forcecontrol.control.ConstrainedLQR`
(eqs 43–51), each with its safety layer; actuators with an effort limit; semi-implicit
Euler. ``chiaverini-event-i``, ``-ii``, ``-iii``, ``chiaverini-impact``,
``chiaverini-equilibrium``, ``chiaverini-drift`` without friction and ``ohkami-2link-lqr``
have it.

What the compiled loop does not carry — a sample the sensor guard rejects, a command the
safety layer clips, a safety stop, a hard joint stop, more ``"auto"`` substeps, a divergence
— ends it, and :func:`planar_run` returns None: the caller then runs
:func:`~forcecontrol.sim.simulate`, the reference, which reports those events as it always
does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ._loop_parts import (finish, force_sensor_noise, need, reason_not_carried, reference_rows, run_if_carried,
                          safety_columns)
from .result import Column, Result

if TYPE_CHECKING:  # pragma: no cover
    from .simulate import SimulationSetup

#: ``metadata["simulator"]`` of a Result that :func:`planar_run` produced
PLANAR_LOOP = "the compiled closed loop of forcecontrol.sim.planar_loop (equal to simulate's to round-off)"


def planar_run(setup: "SimulationSetup") -> Result | None:
    """The run of ``setup`` (a scenario's prepared set-up) through the compiled loop when
    numba is installed and the set-up has the structure of the module docstring, its Result
    saying so (``metadata["simulator"]``); None otherwise, or where the run leaves the
    structure (the reference loop then runs it)."""
    return run_if_carried(_plan, _run, setup)


def why_not(setup: "SimulationSetup") -> str | None:
    """What the compiled loop lacks for ``setup`` (None: it carries it)."""
    return reason_not_carried(_plan, setup)


def _plan(setup: "SimulationSetup") -> dict[str, Any]:
    """The loop's parameters read off ``setup``, each checked to be of the structure."""
    from .._validation import as_vector
    from ..control.constrained import ConstrainedLQR
    from ..control.safety import SafetyLayer
    from ..control.parallel_hybrid import DecoupledParallelControl, HybridControl
    from ..environments.constraint import PlaneConstraint
    from ..environments.elastic import LinearElasticContact
    from ..environments.normal_laws import KelvinVoigt, LinearSpring
    from ..environments.plane import PlaneContact
    from ..profiles import Hold
    from ..robots.planar import PlanarArm
    from .actuators import Actuators
    from .plant import Plant
    from .sensors import EncoderSpec, ForceSensor
    from .simulate import _OMEGA_DT, _check_run, _SubstepSchedule
    from .trajectories import ReferenceGenerator

    plant: Any = setup.plant
    ctrl: Any = setup.controller
    need(type(plant) is Plant and type(plant.robot) is PlanarArm and plant.robot.nq == 2,
         "the plant is not a 2-link planar arm")
    robot: PlanarArm = plant.robot
    need(not plant.joint_friction, "the plant applies joint friction")
    need(len(plant.contacts) + len(plant.constraints) == 1, "the plant has not exactly one contact or constraint")
    contact: Any = (list(plant.contacts) + list(plant.constraints))[0]
    plane = (type(contact) is PlaneContact and type(contact.law) in (LinearSpring, KelvinVoigt)
             and contact.friction is None and type(contact.motion) is Hold and contact.motion.value == 0.0)
    need(plane or (type(contact) is LinearElasticContact and not contact._has_moment)
         or type(contact) is PlaneConstraint, "the contact is not a fixed frictionless spring plane, an elastic "
         "environment without moments or a rigid plane")
    kind = type(ctrl)
    need(kind in (DecoupledParallelControl, HybridControl, ConstrainedLQR) and type(ctrl.model) is PlanarArm,
         "the controller is not parallel or hybrid control or the constrained LQR on a planar model")
    model: PlanarArm = ctrl.model
    if kind is not ConstrainedLQR:
        need(tuple(ctrl.rows) == (0, 1) and not ctrl.redundant and ctrl.damping == 0.0,
             "the task rows are not x, y of a non-redundant arm without damped least squares")
    frame = ctrl.frame if kind is not ConstrainedLQR else ctrl.frames[0]
    link, _ = robot._frames_list.get(frame, (None, None))
    need(link == 1 and contact.frame == frame and tuple(setup.log_frames) == (frame,),
         "the contact, the controller and the log are not at one frame of link 2")
    kin = lambda arm: (arm.lengths.tolist(), arm.com.tolist(), arm.joint_damping.tolist(),  # noqa: E731
                       arm.gravity.tolist(), arm._frames_list[frame])
    need(model.nq == 2 and kin(model) == kin(robot), "the controller's model differs from the plant's in more than "
         "its masses")
    need(type(ctrl.safety) is SafetyLayer and ctrl.safety.enabled,
         "the controller's safety layer is not a plain SafetyLayer, enabled")
    need(type(setup.reference) is ReferenceGenerator, "the reference is not a ReferenceGenerator")
    need(setup.encoders == EncoderSpec() and not setup.accelerometers and len(setup.force_sensors) == 1,
         "the sensors are not ideal encoders and one force sensor")
    fspec = setup.force_sensors[0]
    need(fspec.frame == frame and fspec.contacts in (None, (contact.name,)) and fspec.cutoff_hz is None
         and fspec.saturation is None and fspec.tool is None and fspec.processing is None
         and ctrl.sensor in (None, fspec.name), "the force sensor is not an unfiltered, plain sensor at the contact")
    act = setup.actuators
    need(act.rate_limit is None and act.delay_samples == 0 and act.lag_time_constant == 0.0
         and bool(np.all(np.asarray(act.torque_scale, dtype=float) == 1.0)),
         "the actuators have a rate limit, a delay, a lag or a torque scale")
    integrator, dt, steps = _check_run(setup)
    need(integrator == "semi-implicit-euler", f"sim.integrator: {integrator}; the loop steps semi-implicit Euler")
    # the start as the reference loop reads it (a ShapeError naming the field for a wrong size)
    q0 = as_vector(setup.q0, 2, "sim.q0")
    qd0 = np.zeros(2) if setup.qd0 is None else as_vector(setup.qd0, 2, "sim.qd0")
    tau0 = np.zeros(2) if setup.tau0 is None else as_vector(setup.tau0, 2, "sim.tau0")
    schedule = _SubstepSchedule(plant, q0, dt, integrator, setup.substeps)
    sensor = ForceSensor(fspec, dt, np.random.default_rng(0))  # validates the spec: its bias and noise
    actuators = Actuators(act, 2, robot.tau_limits, dt)  # validates the spec: its limits
    law = 0 if kind is DecoupledParallelControl else 1 if kind is HybridControl else 2
    return {"contact": contact, "frame": frame, "law": law, "rigid": type(contact) is PlaneConstraint, "model": model,
            "fspec": fspec, "sensor": sensor,
            "qd0": qd0,
            "integrator": integrator, "dt": dt, "steps": steps, "q0": q0, "schedule": schedule,
            "omega_dt": _OMEGA_DT[integrator], "limits": actuators.limits.copy(),
            "tau0": tau0}


def _run(setup: "SimulationSetup", plan: dict[str, Any]) -> Result | None:
    from . import _planar_loop_kernel as kern

    plant: Any = setup.plant
    ctrl: Any = setup.controller
    robot, model, contact, sensor, schedule = plant.robot, plan["model"], plan["contact"], plan["sensor"], plan["schedule"]
    steps, dt = plan["steps"], plan["dt"]
    rows = reference_rows(setup, steps, dt)
    if rows is None:
        return None  # a non-finite reference: the reference loop refuses it by name
    p_d, v_d, a_d, h_d = rows
    Z = force_sensor_noise(setup, sensor, steps)
    _, (rx, ry) = robot._frames_list[plan["frame"]]
    arm = np.array([robot._lengths[0], robot._com[0], robot._com[1], *robot._damping_list, robot._gx, robot._gy, rx, ry])
    masses = np.array([*robot._masses, *robot._inertias])
    model_masses = np.array([*model._masses, *model._inertias])
    times = [k * dt + j * schedule.dt_phys for k in range(steps) for j in range(schedule.base)]
    S = np.zeros((steps, schedule.base, 3))
    if plan["rigid"]:  # the plane's (s, ṡ, s̈) at each physics step's start, as the reference loop samples it
        contact_p = np.array([0.0, 0.0, *contact.normal, 0.0, 0.0, 0.0, 2.0, *np.zeros(9), *contact.point])
        S = np.array([contact.motion(t) for t in times], dtype=float).reshape(steps, schedule.base, 3)
    elif hasattr(contact, "law"):  # the spring plane (_plan)
        law = contact.law
        contact_p = np.array([float(law.k), float(getattr(law, "d", 0.0)), *contact.normal, contact.point[0],
                              contact.point[1], 0.0 - contact.point[2], 0.0, *np.zeros(9), *np.zeros(3)])
    else:  # the elastic environment
        contact_p = np.array([0.0] * 8 + [1.0, *contact.K.reshape(-1), *contact.x_o])
    zeros = np.zeros((2, 2))
    lqr = np.zeros((2, 12))
    CM = np.zeros((steps, 3))
    if plan["law"] == 1:
        gains = np.array([ctrl.M_d, ctrl.M_d_inv, ctrl.K_p, ctrl.K_v, ctrl.K_fh, ctrl.K_ih, ctrl.K_vh, ctrl.S_after])
        law_p = np.array([1.0, ctrl.switch_time])
    elif plan["law"] == 0:
        gains = np.array([ctrl.M_d, ctrl.M_d_inv, ctrl.K_p, ctrl.K_v, ctrl.K_f, ctrl.K_i, zeros, zeros])
        law_p = np.array([0.0, 0.0])
    else:  # the constrained LQR: its K, operating point, λ0, normal and exosystem
        gains = np.array([zeros] * 8)
        law_p = np.array([2.0, 0.0])
        lqr[:, :7] = ctrl.K
        lqr[0, 7:9], lqr[0, 9:11], lqr[0, 11] = ctrl.q0, ctrl.tau0, ctrl.lam0
        lqr[1, 7:10] = ctrl.normal
        CM = np.array([ctrl.motion(k * dt) for k in range(steps)], dtype=float).reshape(steps, 3)
    sensor_p = np.array([sensor.delay.samples, 1.0 if len(Z) else 0.0, *sensor.bias, *sensor.noise])
    s = ctrl.safety
    safety_p = np.array([s._fr2, s._mr2, s._fl2, s.jump_floor, s.force_rate_limit, s._B[0], s._B[1], s._R[0], s._R[1],
                         1.0 if s._rate else 0.0])
    lo, hi = (robot.q_limits if plant.joint_stops else (np.full(2, -math.inf), np.full(2, math.inf)))
    fstop = math.inf if setup.contact_force_stop is None else float(setup.contact_force_stop)
    limits = np.array([*plan["limits"], *lo, *hi, float(setup.velocity_limit), float(setup.force_limit), fstop])
    nsub = schedule.base
    speed_cap = (nsub + 1e-9) * plan["omega_dt"] / dt if schedule.auto else math.inf
    sim_p = np.array([dt, schedule.dt_phys, nsub, speed_cap])
    Q, QD, TC, TA, P, CS, INT, AX = (np.zeros((steps, 2)) for _ in range(8))
    HT, HM, PHI = np.zeros((steps, 3)), np.zeros((steps, 6)), np.zeros(steps)
    out = np.zeros(2, dtype=np.int64)
    with np.errstate(all="ignore"):
        kern.run_planar(arm, masses, model_masses, contact_p, law_p, gains, lqr, sensor_p, Z, S, CM,
                        np.ascontiguousarray(p_d), np.ascontiguousarray(v_d), np.ascontiguousarray(a_d),
                        np.ascontiguousarray(h_d), safety_p, limits, sim_p, plan["q0"].copy(), plan["qd0"].copy(),
                        plan["tau0"].copy(), Q, QD, TC, TA, P, CS, HT, PHI, HM, INT, AX, out)
    if int(out[1]) != 0:
        return None
    return _result(setup, plan, Q, QD, TC, TA, p_d, h_d, P, CS, HT, PHI, HM, INT, AX)


def _result(setup: "SimulationSetup", plan: dict[str, Any], Q, QD, TC, TA, p_d, h_d, P, CS, HT, PHI, HM, INT,
            AX) -> Result:
    """The run's Result: the columns, units and metadata that :class:`~.run_log.RunLog`
    gives the reference loop's."""
    from .batched import _quat_planar
    from .run_log import _columns

    steps = len(Q)
    frame, contact = plan["frame"], plan["contact"]
    p = np.zeros((steps, 3))
    p[:, :2] = P
    h_true = np.zeros((steps, 6))
    h_true[:, :3] = HT
    log = {"q": Q, "qd": QD, "tau_cmd": TC, "tau_applied": TA, "p_d": p_d, "h_d": h_d, f"p_{frame}": p,
           f"quat_{frame}": _quat_planar(CS[:, 0], CS[:, 1]), f"h_true_{contact.name}": h_true}
    if plan["rigid"]:
        log[f"phi_{contact.name}"] = PHI.reshape(steps, 1)
    log[f"h_meas_{plan['fspec'].name}"] = HM
    cols = _columns(log, 2)
    if plan["law"] == 2:  # the LQR's z = ∫(λ − λ0) dt
        cols["ctrl.force_integral"] = Column(INT[:, :1].copy(), "", ("0",))
    else:
        cols["ctrl.force_integral"] = Column(INT, "", ("0", "1"))
    if plan["law"] == 1:
        cols["ctrl.position_axes"] = Column(AX, "", ("0", "1"))
    cols.update(safety_columns(2, steps))
    return finish(setup, plan["schedule"], plan["integrator"], cols, plan["dt"], PLANAR_LOOP)


__all__ = ["PLANAR_LOOP", "planar_run", "why_not"]

"""A fused closed loop for impedance control of a Pinocchio robot in contact: a scenario's run
in one loop over lean calls where its set-up has this structure, the Result that
:func:`~forcecontrol.sim.simulate` gives to round-off.

The structure is the press of ``demo-impedance-panda`` on any robot Pinocchio loads (the
built-in Panda, or a URDF of a user's): a :class:`~forcecontrol.robots.PinocchioRobot`
whose contacts each read their frame's origin alone (frictionless
:class:`~forcecontrol.environments.PlaneContact`, fixed or moving, of one of the library's
normal laws, ``_compiled_plane_step.NORMAL_LAWS``), no rigid constraint and no joint friction (viscous joint
damping is carried); :class:`~forcecontrol.control.ImpedanceControl` (eqs 41, 42, 10; the
quaternion error or position rows, a constant damping) on a model of the same kind, with
its safety layer (its effort and rate clips carried and counted); ideal encoders and one
force sensor at a contact's frame (bias, noise, low-pass, delay); actuators with an effort
limit; the plant's hard joint stops; semi-implicit Euler.

Only Pinocchio's own calls stay in Python: at each control instant the plant's frames (the
contacts' origins and Jacobians, the sensor's and the logged frames' placements) and the
controller's model (:meth:`PinocchioRobot.law_arrays
<forcecontrol.robots.PinocchioRobot.law_arrays>`), and at each physics step the frames'
origins and Jacobians and the articulated-body algorithm. What lies between is compiled
(:mod:`._pinocchio_kernel`): at the instant, one call for the contacts' wrenches and another
for the force checks, the sensor, the sensor guard, the law (the law of
``ImpedanceControl.compiled``), the safety layer, the actuators' clip, the log's row and the
first physics step's net torque; at each physics step the contacts' reaction and net torque,
then the Euler update with the hard stops' test and the state's check. These are the
operations of :meth:`Plant.step <forcecontrol.sim.Plant.step>` for this structure
(``Plant._euler_at_origins``), the first physics step on the contacts evaluated at t_k, as
the reference loop's; the hard stops themselves are the plant's (``Plant._joint_stops``).
The compiled products sum in another order than numpy's BLAS calls: the Results agree to
round-off (tests: every column to 1e-9 of its scale).

What the loop does not carry — a sample the sensor guard rejects, a safety stop, a hard or
non-finite command, a singular task Jacobian, more ``"auto"`` substeps, a contact force
beyond a bound, a divergence — ends it, and :func:`pinocchio_run` returns None: the caller
then runs :func:`~forcecontrol.sim.simulate`, the reference, which reports those events as
it always does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ._loop_parts import finish, force_sensor_noise, need, reason_not_carried, reference_arrays, run_if_carried
from .result import Column, Result

if TYPE_CHECKING:  # pragma: no cover
    from .simulate import SimulationSetup

#: ``metadata["simulator"]`` of a Result that :func:`pinocchio_run` produced
PINOCCHIO_LOOP = "the fused closed loop of forcecontrol.sim.pinocchio_loop (equal to simulate's to round-off)"


def pinocchio_run(setup: "SimulationSetup") -> Result | None:
    """The run of ``setup`` (a scenario's prepared set-up) through the fused loop when numba
    is installed and the set-up has the structure of the module docstring, its Result saying
    so (``metadata["simulator"]``); None otherwise, or where the run leaves the structure
    (the reference loop then runs it)."""
    return run_if_carried(_plan, _run, setup)


def why_not(setup: "SimulationSetup") -> str | None:
    """What the fused loop lacks for ``setup`` (None: it carries it)."""
    return reason_not_carried(_plan, setup)


def _plan(setup: "SimulationSetup") -> dict[str, Any]:
    """The loop's parameters read off ``setup``, each checked to be of the structure."""
    from .._validation import as_vector
    from ..control.impedance import ImpedanceControl
    from ..control.safety import SafetyLayer
    from ..environments.plane import PlaneContact
    from ..robots.pinocchio_robot import PinocchioRobot
    from .actuators import Actuators
    from .plant import Plant
    from .sensors import EncoderSpec, ForceSensor
    from .run_log import logged_columns
    from .simulate import MEMORY_BUDGET_BYTES, _check_run, _SubstepSchedule
    from .trajectories import ReferenceGenerator

    plant: Any = setup.plant
    ctrl: Any = setup.controller
    need(type(plant) is Plant and type(plant.robot) is PinocchioRobot, "the plant is not a Pinocchio robot")
    robot: PinocchioRobot = plant.robot
    need(not plant.constraints and not plant.joint_friction, "the plant has a rigid constraint or joint friction")
    need(bool(plant.contacts) and all(type(c) is PlaneContact and c.friction is None for c in plant.contacts),
         "the contacts are not frictionless planes")
    need(plant._origin_ids is not None and plant._origins_only,
         "the plant does not step its contacts on their frames' origins")
    from ._compiled_plane_step import why_not as plane_step_lacks

    lacks = plane_step_lacks(plant)  # of the contacts as they are now
    need(lacks is None, str(lacks))
    need(plant.compiled_step, "the plant's compiled step is switched off (plant.compiled_step)")
    plane = plant.plane_step()  # the plant's compiled step, made once: its contacts read again if changed
    need(plane is not None and plane.ready(), "the plant's compiled step does not carry its contacts")
    need(type(ctrl) is ImpedanceControl and type(ctrl.model) is PinocchioRobot and ctrl.model.nq == robot.nq,
         "the controller is not impedance control on a Pinocchio model of the plant's joints")
    need(not (ctrl._rot and ctrl.orientation != "quaternion") and not ctrl.singular_region,
         "the law takes an Euler-angle orientation error or a damping that varies near singularities")
    need(type(ctrl.safety) is SafetyLayer and ctrl.safety.enabled,
         "the controller's safety layer is not a plain SafetyLayer, enabled")
    need(type(setup.reference) is ReferenceGenerator, "the reference is not a ReferenceGenerator")
    need(setup.encoders == EncoderSpec() and not setup.accelerometers and len(setup.force_sensors) == 1,
         "the sensors are not ideal encoders and one force sensor")
    fspec = setup.force_sensors[0]
    at_sensor = tuple(c.name for c in plant.contacts if c.frame == fspec.frame)
    need(bool(at_sensor) and (fspec.contacts is None or set(fspec.contacts) <= set(at_sensor))
         and fspec.saturation is None and fspec.tool is None and fspec.processing is None
         and ctrl.sensor in (None, fspec.name), "the force sensor is not a plain sensor at a contact's frame")
    felt = at_sensor if fspec.contacts is None else tuple(fspec.contacts)
    act = setup.actuators
    need(act.rate_limit is None and act.delay_samples == 0 and act.lag_time_constant == 0.0,
         "the actuators have a rate limit, a delay or a lag")
    # the fields, checked in the reference loop's order (the first error the same, naming its field)
    integrator, dt, steps = _check_run(setup)
    need(integrator == "semi-implicit-euler", f"sim.integrator: {integrator}; the loop steps semi-implicit Euler")
    n = robot.nq
    q0 = as_vector(setup.q0, n, "sim.q0")
    qd0 = np.zeros(n) if setup.qd0 is None else as_vector(setup.qd0, n, "sim.qd0")
    schedule = _SubstepSchedule(plant, q0, dt, integrator, setup.substeps)
    sensor = ForceSensor(fspec, dt, np.random.default_rng(0))  # validates the spec: its bias, noise, filter, delay
    actuators = Actuators(act, n, robot.tau_limits, dt)  # validates the spec: its limits and scale
    need(not actuators._scaled, "the actuators have a torque scale")
    log_frames = robot.check_frames(tuple(setup.log_frames))  # a ConfigError naming an unknown frame
    tau0 = np.zeros(n) if setup.tau0 is None else as_vector(setup.tau0, n, "sim.tau0")
    # what the loop holds beyond the logs (which the reference loop sizes against the budget): the
    # reference at every instant (36 floats, 3n more for a joint reference), the sensor's noise and
    # filtered readings (12), the logged frames' placements (16 each), the contacts' wrenches (6 each)
    columns = logged_columns(plant, n, log_frames, 1, 0, ctrl.internals)
    extra = 36 + 3 * n + 12 + 16 * len(log_frames) + 6 * len(plant.contacts)
    need(steps * (columns + extra) * 8.0 <= MEMORY_BUDGET_BYTES,
         "the run's arrays beyond its logs would pass the memory budget (sim.simulate.MEMORY_BUDGET_BYTES)")
    return {"fspec": fspec, "sensor": sensor, "felt": felt, "log_frames": log_frames, "integrator": integrator,
            "dt": dt, "steps": steps, "q0": q0, "qd0": qd0, "tau0": tau0, "schedule": schedule,
            "limits": actuators.limits.copy(), "plane": plane}


def _safety_params(safety: Any, n: int) -> np.ndarray:
    """The kernel's array of the safety layer (``control_instant``'s ``safety``)."""
    return np.array([safety._fr2, safety._mr2, safety._fl2, safety.jump_floor, safety.force_rate_limit,
                     1.0 if safety._rate else 0.0, *safety._B, *safety._L, *safety._H, *safety._R], dtype=float)


def _run(setup: "SimulationSetup", plan: dict[str, Any]) -> Result | None:
    import pinocchio as pin

    from ..control.safety import check_rotation
    from ..errors import ConfigError, SimulationDiverged
    from . import _pinocchio_kernel as kern
    from . import _plane_kernel as pk
    from .simulate import _check_state

    plant: Any = setup.plant
    ctrl: Any = setup.controller
    robot, model = plant.robot, ctrl.model
    sensor, schedule = plan["sensor"], plan["schedule"]
    steps, dt, n = plan["steps"], plan["dt"], robot.nq
    ref = reference_arrays(setup, steps, dt)
    if ref is None:
        return None  # a non-finite reference: the reference loop refuses it by name
    try:
        R_rows = ref["R_d"].reshape(steps, 9)
        changed = np.ones(steps, dtype=bool)  # each orientation where it starts (Controller.step checks each new one)
        changed[1:] = np.any(R_rows[1:] != R_rows[:-1], axis=1)
        for R in R_rows[changed]:
            check_rotation(R.reshape(3, 3))
    except ConfigError:
        return None  # not a rotation: the reference loop refuses it by name
    Z = force_sensor_noise(setup, sensor, steps)
    noisy = len(Z) > 0
    if not noisy:
        Z = np.zeros((1, 6))
    sensor_p = np.array([sensor.lowpass.alpha, sensor.delay.samples, 1.0 if noisy else 0.0, *sensor.bias,
                         *sensor.noise])
    contacts = plant.contacts
    feel = np.array([float(plan["felt"].count(c.name)) for c in contacts])  # a contact named twice is felt twice
    pin_model, pin_data = robot.model, robot.data
    sensor_fid = robot.frame_id(plan["fspec"].frame)
    log_fids = tuple(robot.frame_id(f) for f in plan["log_frames"])
    G = ctrl._gain_block(ctrl.K_P, ctrl.K_D, ctrl.K_M_inv)
    rows, q_null, law_params = ctrl._kernel_params()
    ctrl_frame = ctrl.frame
    safety_p = _safety_params(ctrl.safety, n)
    fstop = math.inf if setup.contact_force_stop is None else float(setup.contact_force_stop)
    limits = np.array([float(setup.force_limit), fstop, *plan["limits"]])
    nsub, dt_phys = schedule.base, schedule.dt_phys
    vmax = float(setup.velocity_limit)
    m = len(contacts)
    FILT = np.zeros((steps, 6))
    guard, prev, clips = np.zeros(9), np.zeros(2 + n), np.zeros((2, n))
    Q, QD, TC, TA, CE, CR = (np.zeros((steps, n)) for _ in range(6))
    HM, HT = np.zeros((steps, 6)), np.zeros((steps, m, 6))
    LH = np.zeros((len(log_fids), steps, 4, 4))
    P_D, V_D, A_D, R_D, W_D, WD_D = (np.ascontiguousarray(ref[k]) for k in ("p_d", "v_d", "a_d", "R_d", "w_d",
                                                                              "wd_d"))
    q, qd = plan["q0"].copy(), plan["qd0"].copy()
    tau_applied = plan["tau0"].copy()
    plant.reset()
    ctrl.safety.reset()
    # the plant's compiled step and its arrays: the contacts' frames' origins and Jacobians
    # (P, JS), the planes' offsets and rates (S), the contacts' wrenches W, their reaction R and
    # the net torque of the articulated-body algorithm
    plane = plan["plane"]
    frames, offsets, moving = plane.frames, plane.offsets, bool(plane.moving)
    P, JS, S, W, R, tau_net, planes = plane.P, plane.JS, plane.S, plane.W, plane.R, plane.tau_net, plane.planes
    plant_damping, lo, hi, stops = plane.damping(robot), plant._q_lo, plant._q_hi, plant.joint_stops
    update_placement, aba = pin.updateFramePlacement, pin.aba
    law_arrays, instant, joint_stops = model.law_arrays, kern.control_instant, plant._joint_stops
    reaction, step_torque, euler = pk.contact_reaction, pk.step_torque, pk.euler_update
    speed = max(map(abs, qd.tolist()))
    base_speed = -1.0  # the fastest joint speed at which "auto" kept the base substeps (their number is monotone in it)
    with np.errstate(all="ignore"):
        for k in range(steps):
            if speed > base_speed:
                schedule.update_for_speed(speed)  # the reference loop's test
                if schedule.n != nsub:  # "auto" raises the substeps: the reference loop runs the set-up
                    return None
                base_speed = speed
            t = k * dt
            # the plant at t_k: its frames' origins and Jacobians, the contacts' wrenches and their
            # reaction, the frames' placements
            frames(pin_model, pin_data, q)
            if moving:
                offsets(t)
            reacting = reaction(P, JS, qd, planes, S, W, R)
            H_S = update_placement(pin_model, pin_data, sensor_fid).homogeneous
            for li, fid in enumerate(log_fids):
                LH[li, k] = H_S if fid == sensor_fid else update_placement(pin_model, pin_data, fid).homogeneous
            M, nle, F, H, J, Jdqd = law_arrays(q, qd, ctrl_frame)
            code = instant(k, t, q, qd, W, feel, H_S, M, nle, F, H, J, Jdqd, P_D, V_D, A_D, R_D, W_D, WD_D, G, rows,
                           q_null, law_params, sensor_p, Z, FILT, guard, safety_p, prev, clips, tau_applied, TC, TA,
                           Q, QD, HM, HT, CE, CR, limits, R, reacting, plant_damping, tau_net)
            if code:
                return None
            # the physics steps (the plant's compiled step, τ held over them, the Euler update in
            # place), the first on the contacts at t_k
            for j in range(nsub):
                if j:
                    frames(pin_model, pin_data, q)
                    if moving:
                        offsets(t + j * dt_phys)
                    step_torque(P, JS, qd, planes, S, W, R, tau_applied, plant_damping, tau_net)
                checked = euler(q, qd, aba(pin_model, pin_data, q, qd, tau_net), dt_phys, lo, hi, stops, vmax)
                if checked == -1.0:  # past a hard stop
                    q, qd = joint_stops(q, qd)
            if checked >= 0.0:
                speed = checked
            else:
                try:
                    speed = _check_state(t + dt, q, qd, vmax)
                except SimulationDiverged:  # the reference loop raises it, naming the quantity
                    return None
    return _result(setup, plan, Q, QD, TC, TA, ref, LH, HT, HM, CE, CR, clips)


def _result(setup: "SimulationSetup", plan: dict[str, Any], Q, QD, TC, TA, ref, LH, HT, HM, CE, CR,
            clips) -> Result:
    """The run's Result: the columns, units and metadata that :class:`~.run_log.RunLog`
    gives the reference loop's."""
    from .run_log import _columns, _quats_from_matrices

    steps, n = Q.shape
    log: dict[str, np.ndarray] = {"q": Q, "qd": QD, "tau_cmd": TC, "tau_applied": TA, "p_d": ref["p_d"],
                                  "h_d": ref["h_d"]}
    for li, f in enumerate(plan["log_frames"]):
        log[f"p_{f}"] = np.ascontiguousarray(LH[li, :, :3, 3])
        log[f"quat_{f}"] = _quats_from_matrices(np.ascontiguousarray(LH[li, :, :3, :3]))
    for i, c in enumerate(setup.plant.contacts):
        log[f"h_true_{c.name}"] = np.ascontiguousarray(HT[:, i])
    log[f"h_meas_{plan['fspec'].name}"] = HM
    cols = _columns(log, n)
    labels = tuple(str(i) for i in range(n))
    cols["ctrl.safety.clipped_effort"] = Column(CE, "", labels)
    cols["ctrl.safety.clipped_rate"] = Column(CR, "", labels)
    cols["ctrl.safety.rejected"] = Column(np.zeros((steps, 1)), "", ("0",))
    return finish(setup, plan["schedule"], plan["integrator"], cols, plan["dt"], PINOCCHIO_LOOP,
                  clipped=(clips[0], clips[1]))


__all__ = ["PINOCCHIO_LOOP", "pinocchio_run", "why_not"]

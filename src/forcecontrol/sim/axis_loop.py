"""A compiled closed loop for the one-joint force loops: a scenario's run in one compiled
call where its set-up has this structure, the Result that :func:`~forcecontrol.sim.simulate`
gives to round-off.

The structure is the testbed of Ohkami, Matsunaga & Lakhani 1996 (§§3–5): a
:class:`~forcecontrol.robots.LinearAxis` (``J ẍ + b ẋ = u − F``) or one planar link
(:class:`~forcecontrol.robots.PlanarArm` with one joint, its ``tip`` on the link) whose tip
meets a plane that moves along its normal, either a spring (:class:`~forcecontrol.environments.PlaneContact`
with a :class:`~forcecontrol.environments.LinearSpring` law, ``F = k δ``) or a rigid plane
(:class:`~forcecontrol.environments.PlaneConstraint`, the tip held on it by a Lagrange
multiplier with Baumgarte's stabilisation); a force sensor at the tip (bias, noise,
low-pass, delay) and at most one accelerometer there (low-pass, delay); explicit force
control (:class:`~forcecontrol.control.ExplicitForceControl`, Table 1: P, PI, PD) or the
disturbance feedback of eq. 9
(:class:`~forcecontrol.control.constrained_link.DisturbanceFeedbackForceControl`) on a model
of either kind, each with its safety layer; actuators with a delay, an effort limit and a
first-order lag; semi-implicit Euler or RK4, a fixed number of physics steps per control
step. ``ohkami-bode``, ``ohkami-experiment``, ``ohkami-nonlinear-feedback`` and
``ohkami-feedback-robustness`` have it. On the linear axis the loop's Results equal the
reference loop's bit for bit; on the link they differ in the last bits, where the reference
loop rotates the sensor's readings by BLAS products.

What the compiled loop does not carry — a sample the sensor guard rejects, a command the
safety layer clips, a safety stop, a hard joint stop, more ``"auto"`` substeps, a divergence
— ends it, and :func:`axis_run` returns None: the caller then runs
:func:`~forcecontrol.sim.simulate`, the reference, which reports those events as it always
does. The plane's motion and the reference are sampled here, in Python, at the times the
reference loop samples them (every physics step's stages), so that any profile is carried.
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

#: ``metadata["simulator"]`` of a Result that :func:`axis_run` produced
AXIS_LOOP = "the compiled closed loop of forcecontrol.sim.axis_loop (equal to simulate's to round-off)"


def axis_run(setup: "SimulationSetup") -> Result | None:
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
    from ..control.constrained_link import DisturbanceFeedbackForceControl
    from ..control.explicit import ExplicitForceControl
    from ..control.safety import SafetyLayer
    from ..environments.constraint import PlaneConstraint
    from ..environments.normal_laws import LinearSpring
    from ..environments.plane import PlaneContact
    from .plant import Plant
    from .sensors import EncoderSpec, ForceSensor, ForceSensorSpec
    from .signal import DelayLine, LowPass
    from .simulate import _OMEGA_DT, _check_run, _SubstepSchedule
    from .trajectories import ReferenceGenerator

    plant = setup.plant
    ctrl: Any = setup.controller
    need(type(plant) is Plant and _one_joint(plant.robot), "the plant is not a linear axis or one planar link")
    robot: Any = plant.robot
    need(not plant.joint_friction, "the plant applies joint friction")
    planes = list(plant.contacts) + list(plant.constraints)
    need(len(planes) == 1, "the plant has not exactly one contact or constraint")
    plane: Any = planes[0]
    if plant.contacts:
        need(type(plane) is PlaneContact and type(plane.law) is LinearSpring and plane.friction is None,
              "the contact is not a frictionless spring plane")
    else:
        need(type(plane) is PlaneConstraint, "the constraint is not a plane")
    need(plane.frame == "tip", "the plane is not at the tip")
    kind = type(ctrl)
    need(kind in (ExplicitForceControl, DisturbanceFeedbackForceControl) and _one_joint(ctrl.model)
          and ctrl.frame == "tip", "the controller is not explicit or disturbance-feedback force control at the tip "
          "of a linear-axis or one-link model")
    model: Any = ctrl.model
    need(type(ctrl.safety) is SafetyLayer and ctrl.safety.enabled,
         "the controller's safety layer is not a plain SafetyLayer, enabled")
    need(type(setup.reference) is ReferenceGenerator, "the reference is not a ReferenceGenerator")
    need(setup.encoders == EncoderSpec(), "the encoders are not ideal")
    need(len(setup.force_sensors) == 1 and len(setup.accelerometers) <= 1,
          "the sensors are not one force sensor and at most one accelerometer")
    fspec: ForceSensorSpec = setup.force_sensors[0]
    need(fspec.frame == "tip" and fspec.contacts in (None, (plane.name,)) and fspec.saturation is None
          and fspec.tool is None and fspec.processing is None and ctrl.sensor in (None, fspec.name),
          "the force sensor is not a plain sensor at the tip")
    aspec = setup.accelerometers[0] if setup.accelerometers else None
    if kind is DisturbanceFeedbackForceControl and ctrl.nonlinear:
        need(aspec is not None and ctrl.accelerometer in (None, aspec.name), "the law reads no accelerometer")
    if aspec is not None:
        need(aspec.frame == "tip" and aspec.noise_std == 0.0, "the accelerometer is not a noiseless one at the tip")
    act = setup.actuators
    need(act.rate_limit is None and bool(np.all(np.asarray(act.torque_scale) == 1.0)),
          "the actuators have a rate limit or a torque scale")
    integrator, dt, steps = _check_run(setup)
    need(all(f == "tip" for f in setup.log_frames), "a logged frame other than the tip")
    # the start as the reference loop reads it (a ShapeError naming the field for a wrong size)
    q0 = as_vector(setup.q0, 1, "sim.q0").item()
    qd0 = 0.0 if setup.qd0 is None else as_vector(setup.qd0, 1, "sim.qd0").item()
    tau0 = 0.0 if setup.tau0 is None else as_vector(setup.tau0, 1, "sim.tau0").item()
    schedule = _SubstepSchedule(plant, np.array([q0]), dt, integrator, setup.substeps)
    sensor = ForceSensor(fspec, dt, np.random.default_rng(0))  # validates the spec: its bias and noise
    alpha_a, delay_a = 1.0, 0
    if aspec is not None:
        alpha_a = LowPass(aspec.cutoff_hz, dt, f"sensors.{aspec.name}.cutoff_hz").alpha
        delay_a = DelayLine(aspec.delay_samples, f"sensors.{aspec.name}.delay_samples").samples
    from .actuators import Actuators

    actuators = Actuators(act, 1, robot.tau_limits, dt)  # validates the spec: its limit and lag
    gamma, beta = actuators.lag_gains(schedule.dt_phys) if actuators.T > 0.0 else (0.0, 0.0)
    return {"plane": plane, "rigid": not plant.contacts, "explicit": kind is ExplicitForceControl, "model": model,
            "fspec": fspec, "aspec": aspec, "sensor": sensor, "alpha_a": alpha_a, "delay_a": delay_a,
            "integrator": integrator, "dt": dt, "steps": steps, "q0": q0, "qd0": qd0, "tau0": tau0,
            "schedule": schedule, "omega_dt": _OMEGA_DT[integrator], "limit": float(actuators.limits[0]),
            "lag": (actuators.T > 0.0, gamma, beta), "delay_u": actuators.delay.samples}


def _one_joint(robot: Any) -> bool:
    """Whether ``robot`` is a linear axis or a planar arm of one link with its ``tip`` on it."""
    from ..robots.linear_axis import LinearAxis
    from ..robots.planar import PlanarArm

    if type(robot) is LinearAxis:
        return True
    return type(robot) is PlanarArm and robot.nq == 1 and robot._frames_list.get("tip", (None,))[0] == 0


def _robot_params(robot: Any, stops: bool) -> np.ndarray:
    """The kernel's array of a one-joint robot (:func:`._axis_kernel._kin`), its joint range
    (±inf where the plant does not stop the joint there)."""
    from ..robots.linear_axis import LinearAxis

    lo, hi = (float(robot.q_limits[0][0]), float(robot.q_limits[1][0])) if stops else (-math.inf, math.inf)
    if type(robot) is LinearAxis:
        return np.array([0.0, 1.0 / math.sqrt(robot.mass), robot._damping_float, robot._g_float, *robot.axis,
                         *robot.origin, lo, hi, robot.mass])
    _, (rx, ry) = robot._frames_list["tip"]
    return np.array([1.0, robot._lengths[0], robot._masses[0], robot._com[0], robot._inertias[0],
                     robot._damping_list[0], robot._gx, robot._gy, rx, ry, lo, hi, 0.0])


def _stage_times(steps: int, dt: float, dt_phys: float, substeps: int, rk4: bool) -> np.ndarray:
    """(T, n, stages) the times [s] at which the reference loop evaluates the plant in each
    physics step j of each control step k: its start t_k + j Δt (t_k = k dt) and, for RK4,
    its midpoint and its end (``Plant._rk4_one_joint``: t + Δt/2, t + Δt)."""
    out = np.empty((steps, substeps, 3 if rk4 else 1))
    half = 0.5 * dt_phys
    for k in range(steps):
        t = k * dt
        for j in range(substeps):
            start = t + j * dt_phys
            out[k, j, 0] = start
            if rk4:
                out[k, j, 1], out[k, j, 2] = start + half, start + dt_phys
    return out


def _run(setup: "SimulationSetup", plan: dict[str, Any]) -> Result | None:
    from . import _axis_kernel as kern

    plant: Any = setup.plant  # a Plant (_plan)
    ctrl: Any = setup.controller
    robot: Any = plant.robot
    plane, model, sensor, schedule = plan["plane"], plan["model"], plan["sensor"], plan["schedule"]
    steps, dt, integrator = plan["steps"], plan["dt"], plan["integrator"]
    rk4 = integrator == "rk4"
    nsub, dt_phys = schedule.base, schedule.dt_phys
    # the plane's (s, ṡ, s̈) at every stage, each as the reference loop samples it (one call per time)
    times = _stage_times(steps, dt, dt_phys, nsub, rk4)
    motion = plane.motion
    S = np.array([motion(t) for t in times.reshape(-1).tolist()], dtype=float).reshape(times.shape + (3,))
    rows = reference_rows(setup, steps, dt)
    if rows is None:
        return None  # a non-finite reference: the reference loop refuses it by name
    p_d, _, _, h_d = rows
    Z = force_sensor_noise(setup, sensor, steps)
    noisy = len(Z) > 0
    robot_p = _robot_params(robot, plant.joint_stops)
    model_p = _robot_params(model, False)
    k_spring = float(plane.law.k) if not plan["rigid"] else 0.0
    contact_p = np.array([1.0 if plan["rigid"] else 0.0, *plane.normal, *plane.point, k_spring])
    if plan["explicit"]:
        gains = (ctrl.K_f, ctrl.K_i, ctrl.K_d, 0.0)
    else:
        gains = (ctrl.K_p, ctrl.K_i, ctrl.K_d, 1.0 if ctrl.nonlinear else 0.0)
    ctrl_p = np.array([0.0 if plan["explicit"] else 1.0, *ctrl.normal, *gains])
    aspec = plan["aspec"]
    sensor_p = np.array([sensor.lowpass.alpha, sensor.delay.samples, 1.0 if noisy else 0.0, *sensor.bias, *sensor.noise,
                         0.0 if aspec is None else 1.0, plan["alpha_a"], plan["delay_a"]])
    s = ctrl.safety
    safety_p = np.array([s._fr2, s._mr2, s._fl2, s.jump_floor, s.force_rate_limit, s._ar2, s._B[0], s._R[0],
                         1.0 if s._rate else 0.0])
    lagged, gamma, beta = plan["lag"]
    act_p = np.array([plan["limit"], 1.0 if lagged else 0.0, gamma, beta, plan["delay_u"]])
    fstop = math.inf if setup.contact_force_stop is None else float(setup.contact_force_stop)
    sim_p = np.array([dt, dt_phys, nsub, 1.0 if rk4 else 0.0, float(setup.velocity_limit), float(setup.force_limit),
                      fstop, plan["omega_dt"], schedule.base, 1.0 if schedule.auto else 0.0])
    Q, QD, TC, TA, PHI, INT, XI = (np.zeros(steps) for _ in range(7))
    P, AM, CS = np.zeros((steps, 3)), np.zeros((steps, 3)), np.zeros((steps, 2))
    HT, HM = np.zeros((steps, 6)), np.zeros((steps, 6))
    out = np.zeros(2, dtype=np.int64)
    with np.errstate(all="ignore"):
        kern.run_axis(robot_p, model_p, contact_p, ctrl_p, sensor_p, Z, S, h_d, safety_p, act_p, sim_p, plan["q0"],
                      plan["qd0"], plan["tau0"], Q, QD, TC, TA, P, CS, HT, PHI, HM, AM, INT, XI, out)
    if int(out[1]) != 0:
        return None
    return _result(setup, plan, Q, QD, TC, TA, p_d, h_d, P, CS, HT, PHI, HM, AM, INT, XI)


def _result(setup: "SimulationSetup", plan: dict[str, Any], Q, QD, TC, TA, p_d, h_d, P, CS, HT, PHI, HM, AM, INT,
            XI) -> Result:
    """The run's Result: the columns, units and metadata that :class:`~.run_log.RunLog`
    gives the reference loop's."""
    from .run_log import _columns, _quats_from_matrices

    steps = len(Q)
    col = lambda x: x.reshape(steps, 1)  # noqa: E731
    log: dict[str, np.ndarray] = {"q": col(Q), "qd": col(QD), "tau_cmd": col(TC), "tau_applied": col(TA),
                                  "p_d": p_d, "h_d": h_d}
    for f in setup.log_frames:  # the tip alone (_plan)
        log[f"p_{f}"] = P
        R = np.zeros((steps, 3, 3))  # the rotation about z of the tip: the identity on a linear axis
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = CS[:, 0], -CS[:, 1], CS[:, 1], CS[:, 0], 1.0
        log[f"quat_{f}"] = _quats_from_matrices(R)
    plane = plan["plane"]
    log[f"h_true_{plane.name}"] = HT
    if plan["rigid"]:
        log[f"phi_{plane.name}"] = col(PHI)
    log[f"h_meas_{plan['fspec'].name}"] = HM
    if plan["aspec"] is not None:
        log[f"a_meas_{plan['aspec'].name}"] = AM
    cols = _columns(log, 1)
    cols["ctrl.force_integral"] = Column(col(INT), "", ("0",))
    if not plan["explicit"]:
        cols["ctrl.xi"] = Column(col(XI), "", ("0",))
    cols.update(safety_columns(1, steps))
    return finish(setup, plan["schedule"], plan["integrator"], cols, plan["dt"], AXIS_LOOP)


__all__ = ["AXIS_LOOP", "axis_run", "why_not"]

"""The simulation loop: sensors → reference → controller → actuators at the control rate,
plant integration at an integer multiple of it."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from .._validation import as_vector, positive
from ..control.base import Controller
from ..control.signals import Reference
from ..environments.base import Contact, RigidConstraint
from ..errors import ConfigError, SafetyStop, SimulationDiverged
from .actuators import Actuators, ActuatorSpec
from .plant import INTEGRATORS, PlantInterface, Terms
from .result import Result
from .run_log import RunLog, logged_columns
from .sensor_bank import SensorBank
from .sensors import AccelerometerSpec, EncoderSpec, ForceSensorSpec
from .trajectories import ReferenceGenerator

#: target ω·dt of the fastest contact mode, per integrator: well inside stability (2 for
#: semi-implicit Euler, 2.8 for RK4), and small enough that a contact transient agrees with a
#: four times finer run to a few per cent of its range (tests/sim/test_plant.py). The same
#: target bounds the angle a joint turns in one physics step, |q̇| dt (the dynamics'
#: trigonometric terms oscillate at |q̇| rad/s).
_OMEGA_DT = {"semi-implicit-euler": 0.1, "rk4": 0.3}
#: the choices of ``sim.integrator``; "auto" is resolved by :func:`choose_integrator`
INTEGRATOR_CHOICES = ("auto",) + INTEGRATORS
_MAX_SUBSTEPS = 1000
#: control instants whose references are sampled at once (ReferenceGenerator.samples)
_REFERENCE_CHUNK = 256
_NO_CONSTRAINTS = np.zeros((0, 6))
#: the most memory the logs of one run may take [bytes]: control steps × logged columns × 8
#: bytes, sized before anything is allocated (writing the CSV of a run of this size takes
#: about as much again)
MEMORY_BUDGET_BYTES = 2 * 1024**3


@dataclass
class SimulationSetup:
    """Everything a run needs, built by a scenario.

    plant: the true robot and its environment.
    controller: the controller (with its own model).
    reference: t → :class:`Reference`.
    q0, qd0: (n,) initial joint state [rad, rad/s].
    tau0: (n,) torque the actuators apply at t = 0, before the first command [N m]; default
        zero (for a rigid constraint it sets the initial multiplier).
    duration: simulated time [s].
    control_rate_hz: controller rate [Hz].
    integrator: "semi-implicit-euler", "rk4" or "auto" (:func:`choose_integrator`: RK4 in
        free motion, semi-implicit Euler with contacts, constraints or joint friction).
    substeps: physics steps per control step, or "auto" (:func:`choose_substeps` at the
        start, from the stiffest contact and the joints' damping; then, every control step,
        at least enough that no joint turns more than the integrator's ω·dt target in one
        physics step).
    encoders, force_sensors, accelerometers, actuators: sensor and actuator models.
    seed: seeds every noise source.
    log_frames: frames whose position and orientation are logged.
    velocity_limit: |q̇| [rad/s] beyond which the run is declared diverged.
    force_limit: |f| [N] of a contact beyond which the run is declared diverged.
    contact_force_stop: |f| [N] of a contact beyond which the run ends with a safety stop
        (a hard bound of the plant, the robot's collision reflex), or None for none.
    metadata: carried into the Result.
    """

    plant: PlantInterface
    controller: Controller
    reference: Callable[[float], Reference]
    q0: Sequence[float] | np.ndarray
    qd0: Sequence[float] | np.ndarray | None = None
    tau0: Sequence[float] | np.ndarray | None = None
    duration: float = 1.0
    control_rate_hz: float = 1000.0
    integrator: str = "auto"
    substeps: int | str = "auto"
    encoders: EncoderSpec = field(default_factory=EncoderSpec)
    force_sensors: Sequence[ForceSensorSpec] = ()
    accelerometers: Sequence[AccelerometerSpec] = ()
    actuators: ActuatorSpec = field(default_factory=ActuatorSpec)
    seed: int = 0
    log_frames: Sequence[str] = ()
    velocity_limit: float = 1e3
    force_limit: float = 1e7
    contact_force_stop: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)


def choose_integrator(plant: PlantInterface) -> str:
    """The integrator ``"auto"`` stands for: RK4 for a robot in free motion (no contact, no
    rigid constraint, no joint friction), semi-implicit Euler otherwise.

    Free motion gives the step no bound, and semi-implicit Euler's energy error is first
    order in it and grows with the speed: a Panda falling from its home pose under gravity
    (no torque, no damping) gains up to 14 J of its 87 J within 5 s at 1 kHz, still 0.4 %
    with 64 physics steps per control step; RK4 at one step keeps it within 4e-7
    (tests/sim/test_free_motion.py). With contacts the step is bounded by the contact modes,
    where semi-implicit Euler is stable up to ω·dt = 2 and costs one evaluation per step
    (RK4 four); with joint friction semi-implicit Euler takes the stiff friction band
    implicitly (:class:`Plant`), which RK4 cannot."""
    if plant.contacts or plant.constraints or plant.joint_friction:
        return "semi-implicit-euler"
    return "rk4"


def _velocity_substeps(speed: float, dt: float, integrator: str) -> int:
    """Physics steps per control period dt [s] so that a joint turning at ``speed`` [rad/s]
    turns at most the integrator's ω·dt target in one step."""
    return int(math.ceil(speed * dt / _OMEGA_DT[integrator] - 1e-9))


def choose_substeps(plant: PlantInterface, q0: np.ndarray, dt: float, integrator: str) -> int:
    """Physics steps per control step so that ω_max · dt_phys ≤ target and every damping
    rate c/m · dt_phys ≤ 0.5: the contacts' modes and damping
    (:meth:`Plant.contact_frequency_bound`) and the joints' own damping, with the joint
    friction's band when it is integrated explicitly (:meth:`Plant.joint_rate_bound`)."""
    plant.set_step(dt, integrator)  # tells the plant how its joint friction is integrated
    omega, rate = plant.contact_frequency_bound(q0)
    joint_rate = plant.joint_rate_bound(q0)
    need = int(math.ceil(max(omega * dt / _OMEGA_DT[integrator], rate * dt / 0.5, joint_rate * dt / 0.5, 1.0) - 1e-9))
    if need > _MAX_SUBSTEPS:
        raise ConfigError(
            f"sim.substeps: the stiffest contact (ω ≈ {omega:.3g} rad/s, damping rate {rate:.3g} 1/s) and the "
            f"joints (damping rate {joint_rate:.3g} 1/s) need {need} physics steps per control period of {dt:g} s, "
            f"more than {_MAX_SUBSTEPS}; raise sim.control_rate_hz, soften the contact, integrate joint friction "
            "with semi-implicit Euler, or set sim.substeps explicitly"
        )
    return need


class _SubstepSchedule:
    """Physics steps per control step: the base number (given, or :func:`choose_substeps`),
    raised with ``"auto"`` at each control step so that no joint turns more than the
    integrator's ω·dt target in one physics step."""

    def __init__(self, plant: PlantInterface, q0: np.ndarray, dt: float, integrator: str, substeps: int | str) -> None:
        self.auto = substeps == "auto"
        #: what "auto" would take here (None: more than the most it takes), kept beside a
        #: fixed number so that a run whose contacts needed more steps says so
        self.needed: int | None
        if self.auto:
            base = self.needed = choose_substeps(plant, q0, dt, integrator)
        elif isinstance(substeps, int) and not isinstance(substeps, bool) and substeps >= 1:
            base = substeps
            try:
                self.needed = choose_substeps(plant, q0, dt, integrator)
            except ConfigError:
                self.needed = None
        else:
            raise ConfigError(f"sim.substeps: expected 'auto' or a whole number >= 1, got {substeps!r}")
        self.plant, self.dt, self.integrator = plant, dt, integrator
        self.base = self.n = self.most = base
        self.dt_phys = dt / base
        plant.set_step(self.dt_phys, integrator)

    def update(self, qd: np.ndarray) -> None:
        """Re-plan for the joint speeds q̇ [rad/s] at the start of a control step."""
        if self.auto:
            self.update_for_speed(max(map(abs, qd.tolist())))

    def update_for_speed(self, speed: float) -> None:
        """Re-plan for the fastest joint speed max |q̇_i| [rad/s] at the start of a control step."""
        if not self.auto:
            return
        need = max(self.base, min(_velocity_substeps(speed, self.dt, self.integrator), _MAX_SUBSTEPS))
        if need != self.n:
            self.n, self.dt_phys = need, self.dt / need
            self.plant.set_step(self.dt_phys, self.integrator)
            self.most = max(self.most, need)


def simulate(setup: SimulationSetup, progress: Callable[[float], None] | None = None) -> Result:
    """Run ``setup`` and return its :class:`Result`.

    Every control step: the plant's torque-independent terms at (q, q̇, t), the constraint
    wrenches (and q̈, for accelerometers and constraints), the checks of the forces, the
    sensors' readings, the reference, the controller's command, the log's row; then the
    actuators and the physics over the substeps.

    A :class:`~forcecontrol.errors.SafetyStop` raised by the controller's step (or by the
    plant's contact-force bound, ``setup.contact_force_stop``) ends the run: the Result
    holds the control instants before the stop and ``result.stop = {"time", "cause",
    "kind": "safety-stop"}`` (None for a complete run). Raises :class:`SimulationDiverged`
    naming the time and the quantity when a state or a force leaves its finite, plausible
    range, with ``.partial``, the Result up to the event (``stop["kind"] == "diverged"``);
    the controller raises if its torque is not finite. A controller with a ``safety``
    attribute has its ``safety.report()`` in ``result.metadata["safety"]``; the joint
    limits' record is in ``result.metadata["joint_limits"]`` (:class:`Plant`).

    The run's logs are sized before anything is allocated; beyond
    :data:`MEMORY_BUDGET_BYTES` it is refused (ConfigError naming sim.duration and
    sim.control_rate_hz). ``progress(fraction)`` is called about a hundred times.
    """
    plant, ctrl = setup.plant, setup.controller
    integrator, dt, steps = _check_run(setup)
    q = as_vector(setup.q0, plant.robot.nq, "sim.q0")
    qd = np.zeros(plant.robot.nq) if setup.qd0 is None else as_vector(setup.qd0, plant.robot.nq, "sim.qd0")
    schedule = _SubstepSchedule(plant, q, dt, integrator, setup.substeps)
    plant.reset()
    sensors = SensorBank(plant, setup.encoders, setup.force_sensors, setup.accelerometers, dt, setup.seed)
    actuators = Actuators(setup.actuators, plant.robot.nq, plant.robot.tau_limits, dt)
    frames = plant.robot.check_frames(dict.fromkeys(sensors.frames + list(setup.log_frames)))
    log = RunLog(plant, steps, dt, setup.log_frames, [s.name for s in setup.force_sensors],
                 [s.name for s in setup.accelerometers])
    tau_applied = np.zeros(plant.robot.nq) if setup.tau0 is None else as_vector(setup.tau0, plant.robot.nq, "sim.tau0")
    actuators.reset(tau_applied)
    need_accelerations = sensors.needs_accelerations or bool(plant.constraints)
    force_stop = math.inf if setup.contact_force_stop is None else setup.contact_force_stop
    report_every = max(1, steps // 100)
    stop: dict[str, Any] | None = None
    speed = max(map(abs, qd.tolist()))  # max |q̇_i| [rad/s], then _check_state's at each step's end
    # a ReferenceGenerator (not a subclass) is sampled _REFERENCE_CHUNK control instants at a time (the same
    # references, bit for bit); any other reference is called at each instant
    generator = setup.reference if type(setup.reference) is ReferenceGenerator else None
    refs: list[Reference] = []
    try:
        for k in range(steps):
            t = k * dt
            schedule.update_for_speed(speed)
            terms = plant.terms(q, qd, t, frames)
            qdd, cw = _accelerations(plant, terms, tau_applied) if need_accelerations else (None, _NO_CONSTRAINTS)
            _check_forces(t, terms.wrenches, cw, setup.force_limit, force_stop, plant)
            obs = sensors.measure(t, q, qd, terms, cw, qdd)
            if k == 0:
                ctrl.reset(obs)
            if generator is not None:
                if k % _REFERENCE_CHUNK == 0:
                    refs = generator.samples([j * dt for j in range(k, min(k + _REFERENCE_CHUNK, steps))])
                ref = refs[k % _REFERENCE_CHUNK]
            else:
                ref = setup.reference(t)
            tau_cmd = ctrl.step(t, obs, ref)
            log.record(k, q, qd, tau_cmd, tau_applied, ref, terms, cw, obs, ctrl.internals)
            actuators.command(tau_cmd)
            first: Terms | None = terms  # the first physics step reuses the terms at t_k
            for j in range(schedule.n):
                tau_applied = actuators.advance(schedule.dt_phys)
                q, qd = plant.step(integrator, q, qd, t + j * schedule.dt_phys, schedule.dt_phys, tau_applied, first)
                first = None
            speed = _check_state(t + dt, q, qd, setup.velocity_limit)
            if progress is not None and (k % report_every == 0 or k == steps - 1):
                progress((k + 1) / steps)
    except SafetyStop as exc:  # the controller's (or the plant's) safe stop ends the run
        stop = {"time": exc.time, "cause": exc.cause, "kind": "safety-stop"}
    except SimulationDiverged as exc:
        exc.partial = log.result({"time": exc.time, "cause": exc.cause, "kind": "diverged"},
                                 _metadata(setup, schedule, integrator), ctrl)
        raise
    return log.result(stop, _metadata(setup, schedule, integrator), ctrl)


def _accelerations(plant: PlantInterface, terms: Terms, tau_applied: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q̈ [rad/s²] at t_k under the torque being applied, and the constraint wrenches
    (m, 6) in W from the multipliers λ of that solve (for accelerometers and constraints)."""
    qdd, lam = plant.solve(terms, tau_applied)
    return qdd, plant.constraint_wrenches(terms, lam)


def _check_run(setup: SimulationSetup) -> tuple[str, float, int]:
    """The integrator, the control period [s] and the number of control steps of
    ``setup``, each field validated, and the run's logs sized against the memory budget."""
    plant = setup.plant
    if setup.integrator not in INTEGRATOR_CHOICES:
        raise ConfigError(f"sim.integrator: expected one of {list(INTEGRATOR_CHOICES)}, got {setup.integrator!r}")
    integrator = choose_integrator(plant) if setup.integrator == "auto" else setup.integrator
    rate = positive(setup.control_rate_hz, "sim.control_rate_hz")
    duration = positive(setup.duration, "sim.duration")
    if not isinstance(setup.seed, (int, np.integer)) or isinstance(setup.seed, bool) or setup.seed < 0:
        raise ConfigError(f"sim.seed: expected a whole number >= 0, got {setup.seed!r}")
    positive(setup.velocity_limit, "sim.velocity_limit")
    positive(setup.force_limit, "sim.force_limit")
    if setup.contact_force_stop is not None:
        positive(setup.contact_force_stop, "sim.contact_force_stop")
    dt = 1.0 / rate
    columns = logged_columns(plant, plant.robot.nq, setup.log_frames, len(tuple(setup.force_sensors)),
                             len(tuple(setup.accelerometers)), setup.controller.internals)
    size = duration * rate * columns * 8.0  # [bytes], as a float: sized before any integer is made of it
    if not size <= MEMORY_BUDGET_BYTES:
        raise ConfigError(
            f"sim.duration, sim.control_rate_hz: {duration:g} s at {rate:g} Hz is {duration * rate:.3g} control steps × "
            f"{columns} logged columns × 8 bytes = {_bytes(size)}, beyond the memory budget of "
            f"{_bytes(MEMORY_BUDGET_BYTES)} (forcecontrol.sim.simulate.MEMORY_BUDGET_BYTES); shorten sim.duration "
            "or lower sim.control_rate_hz"
        )
    steps = int(round(duration * rate))
    if steps < 1:
        raise ConfigError(f"sim.duration: expected at least one control period ({dt} s), got {duration}")
    return integrator, dt, steps


def _metadata(setup: SimulationSetup, schedule: _SubstepSchedule, integrator: str) -> dict[str, Any]:
    """The run's metadata: the setup's own, then how it was integrated and what ran."""
    plant = setup.plant
    meta = dict(setup.metadata)
    meta.update(
        {
            "control_rate_hz": float(setup.control_rate_hz),
            "substeps": schedule.base,
            "substeps_max": schedule.most,
            # the number "auto" takes for the contacts' and joints' modes (None: beyond its most)
            "substeps_needed": schedule.needed,
            "integrator": integrator,
            "integrator_requested": setup.integrator,
            "seed": setup.seed,
            "controller": setup.controller.name,
            "robot": plant.robot.name,
            "contacts": [c.name for c in plant.contacts] + [c.name for c in plant.constraints],
            "joint_friction": plant.joint_friction_metadata(),
            "force_sensors": [s.name for s in setup.force_sensors],
            "log_frames": list(setup.log_frames),
            "versions": _versions(),
        }
    )
    return meta


def _bytes(size: float) -> str:
    if not math.isfinite(size):
        return f"{size:g} B"
    for unit, scale in (("TB", 1024**4), ("GB", 1024**3), ("MB", 1024**2), ("kB", 1024)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size:g} B"


def _check_state(t: float, q: np.ndarray, qd: np.ndarray, vmax: float) -> float:
    """The fastest joint speed max |q̇_i| [rad/s], once q and q̇ are checked finite and every
    |q̇_i| within ``vmax`` [rad/s] (else :class:`SimulationDiverged` naming the quantity)."""
    speeds = qd.tolist()
    speed = max(map(abs, speeds))
    if math.isfinite(sum(q.tolist())) and math.isfinite(sum(speeds)) and speed <= vmax:
        return speed  # the common case, cheaply
    if not np.all(np.isfinite(q)):
        raise SimulationDiverged(t, "q", "non-finite joint position")
    if not np.all(np.isfinite(qd)):
        raise SimulationDiverged(t, "qd", "non-finite joint velocity")
    big = np.abs(qd) > vmax
    if np.any(big):
        j = int(np.flatnonzero(big)[0])
        raise SimulationDiverged(t, f"qd[{j}]", f"|q̇| = {abs(qd[j]):.3g} rad/s exceeds {vmax:g} rad/s")
    return speed  # finite entries whose sum overflowed


def _check_forces(t: float, wrenches: np.ndarray, cw: np.ndarray, fmax: float, fstop: float, plant: PlantInterface) -> None:
    """Every contact's and constraint's wrench finite and below ``fmax`` [N] (else the run
    diverged), then below the hard bound ``fstop`` [N] (else a safety stop)."""
    bound = _force_bound(wrenches, cw, plant)
    if not bound < fmax:  # a contact may be non-finite or above fmax: checked one by one
        _check_finite(t, wrenches, cw, fmax, plant)
    if fstop < math.inf and not bound < fstop:
        _check_force_stop(t, wrenches, cw, fstop, plant)


#: |f| ≤ √3 max_j |f_j| for a 3-vector, with room for the rounding of the norm
_NORM_OF_3 = math.sqrt(3.0) * (1.0 + 1e-12)


def _force_bound(wrenches: np.ndarray, cw: np.ndarray, plant: PlantInterface) -> float:
    """An upper bound [N] on every contact's and constraint's force magnitude |f|, NaN when
    a wrench is not finite: where it is below a limit, no contact can be above it, and the
    checks one by one (which name the contact) are skipped."""
    worst = 0.0
    for arr, objs in ((wrenches, plant.contacts), (cw, plant.constraints)):
        if len(objs):
            if type(arr) is not np.ndarray or arr.ndim != 2 or arr.shape[0] < len(objs) or arr.shape[1] != 6:
                return math.nan  # not one wrench per object: the checks one by one decide
            for f0, f1, f2, m0, m1, m2 in arr[: len(objs)].tolist():
                # a sum of the six that is not finite: a NaN or an infinity among them (or a
                # sum beyond 1e308), where the checks one by one decide
                if not math.isfinite(f0 + f1 + f2 + m0 + m1 + m2):
                    return math.nan
                worst = max(worst, abs(f0), abs(f1), abs(f2))
    return _NORM_OF_3 * worst


def _check_force_stop(t: float, wrenches: np.ndarray, cw: np.ndarray, fstop: float, plant: PlantInterface) -> None:
    """A SafetyStop when a contact's force exceeds the plant's hard bound ``fstop`` [N]."""
    pairs: tuple[tuple[np.ndarray, Sequence[Contact | RigidConstraint]], ...] = (
        (wrenches, plant.contacts), (cw, plant.constraints))
    for arr, objs in pairs:
        for i, c in enumerate(objs):
            mag = float(np.linalg.norm(arr[i][:3]))
            if mag > fstop:
                raise SafetyStop(t, f"contact force {c.name} |f| = {mag:.3g} N beyond the hard bound "
                                    f"{fstop:g} N (sim.contact_force_stop)")


def _check_finite(t: float, wrenches: np.ndarray, cw: np.ndarray, fmax: float, plant: PlantInterface) -> None:
    pairs: tuple[tuple[np.ndarray, Sequence[Contact | RigidConstraint]], ...] = (
        (wrenches, plant.contacts), (cw, plant.constraints))
    for arr, objs in pairs:
        for i, c in enumerate(objs):
            f = arr[i]
            if not np.all(np.isfinite(f)):
                raise SimulationDiverged(t, f"contact force {c.name}", "non-finite")
            mag = float(np.linalg.norm(f[:3]))
            if mag > fmax:
                raise SimulationDiverged(t, f"contact force {c.name}", f"|f| = {mag:.3g} N exceeds {fmax:g} N")


#: (key in metadata["versions"], module, its distribution's name on the package index)
_VERSIONED = (("scipy", "scipy", "scipy"), ("pinocchio", "pinocchio", "pin"), ("control", "control", "control"))


def _versions() -> dict[str, str]:
    """The versions of forcecontrol and the libraries a run's numbers depend on.

    A library already imported gives its ``__version__``; else its installed distribution's
    metadata does (the same string), without importing it: python-control and Pinocchio
    cost a second or more to import, which a run on a closed-form robot would pay for the
    string alone. A library found neither way is imported (and says why it cannot be)."""
    from importlib import import_module, metadata

    from .. import __version__

    out = {"forcecontrol": __version__, "numpy": np.__version__}
    for key, module, distribution in _VERSIONED:
        if module in sys.modules:
            out[key] = sys.modules[module].__version__
            continue
        try:
            out[key] = metadata.version(distribution)
        except metadata.PackageNotFoundError:  # installed otherwise (e.g. from source)
            out[key] = import_module(module).__version__
    return out

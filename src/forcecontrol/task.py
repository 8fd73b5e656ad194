"""A user's task as data: the robot, the contact, the sensors, the controller, the motion
and the spec, in one YAML file (``forcecontrol run my_task.yaml``) or in Python.

A task file holds any subset of the fields of :class:`TaskScenario`; every value not given
keeps its default, and every field can then be overridden by dotted path like a scenario's
(``--set contact.stiffness=5e4``, ``--set controller.gains.K_Dp=300``)::

    robot: {builtin: panda}                 # or {urdf: my_arm.urdf, frame: tool0, q0: [...]}
    contact: {stiffness: 50000, offset_m: 0.05, normal: [0, 0, -1]}
    sensor: {delay_s: 0.002, noise_std_N: 0.2}
    controller: {kind: ImpedanceControl, gains: {K_Pp: 1000, K_Dp: 200}}
    desired_force_N: 15
    motion: {approach: guarded, approach_speed_m_per_s: 0.02}
    safety: {force_limit_N: 60, jump_N: 50, force_rate_N_per_s: 2.0e4}
    spec: {force_overshoot: "< 0.10", settling_time_s: "< 0.5", peak_force_N: "< 25"}

The surface is a Kelvin–Voigt plane ``contact.offset_m`` ahead of the tool's start point
along ``contact.normal`` (pointing into the surface), or, with ``contact.shape: box``, the
face of a block there (:class:`~forcecontrol.environments.BoxContact`, touched by a tool
sphere of radius ``contact.tool_radius_m``), its centre moved along the surface by
``contact.box_center_offset_m`` so that edges lie where the task wants them. ``contact.stiffness`` may be a range
``[low, high]``: the run is then made at the geometric mean and at both ends, and the spec
is checked at each. The spec (:mod:`forcecontrol.spec`) is the task's claims.

Controllers: the indirect schemes (:data:`INDIRECT`: the force comes from a stiffness and a
reference placed beyond the surface, at the depth eq. 44's springs in series give) and the
direct ones (:data:`DIRECT`: the reference wrench is the desired force, the reference
position the surface point). Their gains are the controllers' own constructor arguments,
with the defaults of :data:`DEFAULT_GAINS` (tuned for the Panda).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ._format import si_text
from ._validation import as_vector, positive, unit_vector
from .claims import Claim
from .control import CATALOGUE, AdmittanceControl, Controller
from .control.guarded import GuardedApproach
from .control.safety import SafetyLayer
from .environments import BoxContact, Contact, Coulomb, KelvinVoigt, PlaneContact
from .errors import ConfigError
from .profiles import Quintic
from .robots import PinocchioRobot, chiaverini_2link, panda
from .robots.base import RobotModel
from .robots.task_rows import default_task_rows
from .scenarios.base import Scenario, SimSettings
from .scenarios.demos import desired_penetration
from .scenarios.overrides import _coerce, apply_overrides, load_yaml
from .sensing import FTProcessing, tool_from_model
from .sim import ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup
from .sim.result import Result
from .spec import Spec

#: built-in robots: name → (factory, tool frame, task rows or None for all six, home pose
#: [rad] or None for the model's own): the planar arm's zero pose is the stretched arm, where
#: its tip cannot move along the arm; its home is the elbow at a right angle
BUILTIN_ROBOTS: dict[str, tuple[Callable[[], RobotModel], str, tuple[int, ...] | None, tuple[float, ...] | None]] = {
    "panda": (panda, "panda_hand_tcp", None, None),
    "planar-2link": (chiaverini_2link, "tip", (0, 1), (-math.pi / 4, math.pi / 2)),
}

#: indirect schemes: controller → the name of its translational stiffness gain [N/m]
INDIRECT = {"ImpedanceControl": "K_Pp", "ComplianceControl": "K_Pp", "AdmittanceControl": "K_p",
            "InnerLoopImpedance": "K_p"}
#: direct schemes (the reference wrench is the desired force)
DIRECT = ("ParallelForcePosition",)

#: defaults of the gains a controller's constructor leaves required, for the Panda (the
#: demo's impedance, the Siciliano scenarios' parallel control at a 10 kN/m estimate)
DEFAULT_GAINS: dict[str, dict[str, Any]] = {
    "ImpedanceControl": dict(K_Mp=2.0, K_Dp=200.0, K_Pp=1000.0, K_Mo=0.2, K_Do=8.0, K_Po=40.0,
                             null_stiffness=25.0, null_damping=10.0),
    "ComplianceControl": dict(K_Pp=1000.0, K_Po=40.0, K_D=10.0),
    "AdmittanceControl": dict(M_p=2.0, D_p=200.0, K_p=1000.0, M_o=0.2, D_o=8.0, K_o=40.0),
    "InnerLoopImpedance": dict(M_p=2.0, D_p=200.0, K_p=1000.0, M_o=0.2, D_o=8.0, K_o=40.0,
                               null_stiffness=25.0, null_damping=10.0),
    "ParallelForcePosition": dict(compensation="dynamic", K_Pp=400.0, K_Dp=40.0, K_Po=400.0, K_Do=40.0,
                                  K_Ap=20.0, K_Vp=1000.0, null_stiffness=10.0, null_damping=5.0),
}
#: constructor arguments that are not gains (set by the task itself)
_NOT_GAINS = ("self", "model", "frame", "task_rows", "sensor")


def gains_class(kind: str) -> type:
    """A frozen dataclass of the keyword arguments of controller ``kind`` (its gains, options
    and physical tuning parameters), with the controller's defaults overlaid by
    :data:`DEFAULT_GAINS`: one field per gain, so that each can be set by dotted path and is
    recorded in the run's parameters. Each field's metadata holds the gain's ``unit`` and
    ``meaning`` from the controller's gain table (:mod:`forcecontrol.control.gains`).

    A physical parameter (``damping_ratio_p``, ``force_bandwidth``, ...) replaces the gains it
    sets, the later assignment winning: set by an override, it drops those gains' defaults
    and the values the task file gave them (scalars); given at the same level as one of them
    (both in the file's gains, or both by overrides) it is a ConfigError naming both."""
    if kind not in INDIRECT and kind not in DIRECT:
        raise ConfigError(f"controller.kind: expected one of {sorted([*INDIRECT, *DIRECT])}, got {kind!r}")
    cached = _GAINS_CLASSES.get(kind)
    if cached is not None:
        return cached
    from .control.gains import YieldingGain, gain_table

    def yielding(value: Any) -> Any:
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        return YieldingGain(value) if number and not isinstance(value, YieldingGain) else value

    def clash(gain: str, parameter: str, value: Any, setting: Any) -> ConfigError:
        return ConfigError(f"give controller.gains.{gain} or the physical parameter controller.gains.{parameter} "
                           f"that sets it, not both (got {gain}={value!r}, {parameter}={setting!r})")

    cls = CATALOGUE[kind]
    table = gain_table(cls)
    defaults = DEFAULT_GAINS.get(kind, {})
    setters = {name: g.sets for name, g in table.items() if g.sets}  # physical parameter → the gains it sets
    settable = {gain for sets in setters.values() for gain in sets}
    fields = []
    for p in _keyword_parameters(cls):
        if p.name in _NOT_GAINS:
            continue
        default = defaults.get(p.name, None if p.default is inspect.Parameter.empty else p.default)
        entry = table.get(p.name)
        metadata = {} if entry is None else {"unit": entry.unit, "meaning": entry.meaning}
        fields.append((p.name, Any, field(default=yielding(default) if p.name in settable else default,
                                          metadata=metadata)))
    names = {name for name, _, _ in fields}

    def __post_init__(self) -> None:
        for parameter, sets in setters.items():
            setting = getattr(self, parameter)
            if setting is None:
                continue
            for gain in sets:
                value = getattr(self, gain)
                if isinstance(value, YieldingGain):  # an earlier assignment yields to the parameter
                    object.__setattr__(self, gain, None)
                elif value is not None:
                    raise clash(gain, parameter, value, setting)

    made = dataclasses.make_dataclass(f"{kind}Gains", fields, frozen=True, namespace={"__post_init__": __post_init__})
    generated_init = vars(made)["__init__"]

    def __init__(self, **given: Any) -> None:
        if set(given) != names:  # built from the task file's mapping (dataclasses.replace passes every field)
            for parameter, sets in setters.items():
                for gain in sets:
                    if given.get(parameter) is not None and given.get(gain) is not None:
                        raise clash(gain, parameter, given[gain], given[parameter])
            given = {k: yielding(v) if k in settable else v for k, v in given.items()}
        generated_init(self, **given)

    made.__init__ = __init__  # type: ignore[misc]
    _GAINS_CLASSES[kind] = made
    return made


_GAINS_CLASSES: dict[str, type] = {}


def _keyword_names(cls: type) -> set[str]:
    """The names of the keyword arguments ``cls`` accepts (:func:`_keyword_parameters`)."""
    return {p.name for p in _keyword_parameters(cls)}


def _keyword_parameters(cls: type) -> list[inspect.Parameter]:
    """The keyword parameters of ``cls.__init__`` and, through ``**task``, of the
    task-space base class's (task_rows, orientation, null-space gains, ...)."""
    out: dict[str, inspect.Parameter] = {}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        params = inspect.signature(init).parameters.values()
        for p in params:
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name not in out:
                out[p.name] = p
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return list(out.values())


@dataclass(frozen=True)
class RobotSection:
    """builtin: a name of :data:`BUILTIN_ROBOTS`, or "" with ``urdf``; urdf: a URDF file of
    any number of joints; frame: the tool frame (default: the built-in's); q0 [rad]: the start
    (default: the built-in's home pose, :data:`BUILTIN_ROBOTS`, or the robot's own: the URDF's
    zero pose clipped to its limits; :meth:`start`); task_rows:
    the rows of the task controlled (default: the built-in's; for a URDF all six, or the rows
    its joints move when it has fewer than six joints: :func:`~forcecontrol.robots.task_rows.default_task_rows`)."""

    builtin: str = "panda"
    urdf: str = ""
    frame: str = ""
    q0: Any = None
    task_rows: Any = None

    def __post_init__(self) -> None:
        rows = self.task_rows
        if rows is not None and (not isinstance(rows, (list, tuple)) or not rows
                                 or not all(isinstance(r, int) and not isinstance(r, bool) and 0 <= r < 6 for r in rows)):
            raise ConfigError(f"robot.task_rows: expected a list of distinct rows 0..5 (x, y, z, rx, ry, rz), got {rows!r}")
        if self.urdf:
            if not Path(self.urdf).is_file():
                raise ConfigError(f"robot.urdf: expected a URDF file, got {self.urdf!r} (no such file)")
            if not self.frame:
                raise ConfigError("robot.frame: a URDF robot needs its tool frame named")
        elif self.builtin not in BUILTIN_ROBOTS:
            raise ConfigError(f"robot.builtin: expected one of {sorted(BUILTIN_ROBOTS)} (or a urdf), got {self.builtin!r}")

    def model(self) -> RobotModel:
        """A fresh model of the robot (the plant's and the controller's are separate)."""
        if self.urdf:
            return PinocchioRobot(self.urdf)
        return BUILTIN_ROBOTS[self.builtin][0]()

    @property
    def tool_frame(self) -> str:
        return self.frame or BUILTIN_ROBOTS[self.builtin][1]

    @property
    def rows(self) -> tuple[int, ...] | None:
        if self.task_rows is not None:
            return tuple(int(r) for r in self.task_rows)
        return None if self.urdf else BUILTIN_ROBOTS[self.builtin][2]

    def start(self, model: RobotModel) -> np.ndarray:
        """q0 [rad]: the given one (checked: ``robot.q0`` in the error), else the built-in's
        home pose, else the model's (a URDF's zero pose clipped to its limits)."""
        if self.q0 is not None:
            q0 = as_vector(self.q0, model.nq, "robot.q0")
            lower, upper = model.q_limits
            outside = np.flatnonzero((q0 < lower) | (q0 > upper))
            if outside.size:
                j = int(outside[0])
                raise ConfigError(f"robot.q0: expected each joint within its limits, got q0[{j}] = {q0[j]:.6g} rad "
                                  f"outside [{lower[j]:.6g}, {upper[j]:.6g}] rad (the robot model's limits)")
            return q0
        home = None if self.urdf else BUILTIN_ROBOTS[self.builtin][3]
        return model.q_home if home is None else np.array(home, dtype=float)


@dataclass(frozen=True)
class ContactSection:
    """A Kelvin–Voigt plane: normal (3,) into the surface [1]; offset_m [m] from the tool's
    start point along it; stiffness [N/m] or [low, high]; damping [N s/m]; Coulomb friction
    friction_mu [1] (0: none), regularised below friction_v_reg [m/s]. stiffness_estimate
    [N/m]: what the user knows of the stiffness, from which an indirect scheme's depth is
    placed (default: the stiffness, or the geometric mean of its range); the surface itself
    has ``stiffness``.

    shape: "plane" or "box". A box (:class:`~forcecontrol.environments.BoxContact`, the same
    law and friction) has half extents box_half_extents_m (3,) [m] along its axes, its +z
    face the one the tool meets, facing it: z_B = −normal (x_B, y_B the shortest rotation
    of W's axes that takes z to −normal: W's own for a normal of (0, 0, −1)); that face lies
    where the plane would (the tool's sphere of radius tool_radius_m [m] touching it when the
    tool origin reaches the plane: over the face, δ is the plane's), and the box's centre is
    box_center_offset_m (3,) [m, in W, along the surface] from the point under the tool's
    start. tool_radius_m matters only near the box's edges and corners."""

    normal: tuple = (0.0, 0.0, -1.0)
    offset_m: float = 0.05
    stiffness: Any = 10_000.0
    damping: float = 30.0
    friction_mu: float = 0.0
    friction_v_reg: float = 0.02
    stiffness_estimate: Any = None
    shape: str = "plane"
    box_half_extents_m: tuple = (0.05, 0.05, 0.05)
    box_center_offset_m: tuple = (0.0, 0.0, 0.0)
    tool_radius_m: float = 0.002

    def __post_init__(self) -> None:
        n = unit_vector(self.normal, "contact.normal")
        if self.shape not in ("plane", "box"):
            raise ConfigError(f"contact.shape: expected 'plane' or 'box', got {self.shape!r}")
        h = as_vector(self.box_half_extents_m, 3, "contact.box_half_extents_m")
        if not np.all(h > 0.0):
            raise ConfigError(f"contact.box_half_extents_m: expected three positive half lengths [m], got {h.tolist()}")
        along = float(as_vector(self.box_center_offset_m, 3, "contact.box_center_offset_m") @ n)
        if abs(along) > 1e-9:
            raise ConfigError(f"contact.box_center_offset_m: expected an offset along the surface (normal to "
                              f"{tuple(n.tolist())}), got {along:.3g} m along the normal")
        positive(self.tool_radius_m, "contact.tool_radius_m", allow_zero=True)
        if self.stiffness_estimate is not None:
            positive(self.stiffness_estimate, "contact.stiffness_estimate")
        positive(self.offset_m, "contact.offset_m", allow_zero=True)
        for k in self.stiffness_range:
            positive(k, "contact.stiffness")
        positive(self.damping, "contact.damping", allow_zero=True)
        positive(self.friction_mu, "contact.friction_mu", allow_zero=True)
        positive(self.friction_v_reg, "contact.friction_v_reg")

    @property
    def estimate(self) -> float:
        """The stiffness [N/m] the task is designed for (the class docstring)."""
        if self.stiffness_estimate is not None:
            return float(self.stiffness_estimate)
        ks = self.stiffness_range
        return ks[0] if len(ks) == 1 else float(np.sqrt(ks[0] * ks[1]))

    @property
    def stiffness_range(self) -> tuple[float, ...]:
        """(k,) or (low, high) [N/m]."""
        k = self.stiffness
        if isinstance(k, (list, tuple)):
            if len(k) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in k) or not k[0] < k[1]:
                raise ConfigError(f"contact.stiffness: expected a stiffness [N/m] or a range [low, high] with low < high, "
                                  f"got {k!r}")
            return (float(k[0]), float(k[1]))
        if not isinstance(k, (int, float)) or isinstance(k, bool):
            raise ConfigError(f"contact.stiffness: expected a stiffness [N/m] or a range [low, high], got {k!r}")
        return (float(k),)


@dataclass(frozen=True)
class SensorSection:
    """The wrist force sensor: noise_std_N [N] (white, per axis), bias_N [N] (per force
    axis, in the sensor frame), delay_s [s] (whole control periods), cutoff_hz
    [Hz] (first-order low-pass; None: none), range_N [N] (saturation; None: none).

    Its tool and its software (docs/sensing.md): mount, the link the sensor is fixed to
    (the Panda's flange ``panda_link8``; "": none), makes it feel the weight of the links
    beyond, read from the robot model (the plant carries that mass), its reading still
    expressed at the tool frame; tare_samples, the bias tared over this many first samples
    in free space (0: no tare); compensate_tool, the tool's weight removed with the robot
    model's mass and centre of mass (needs mount)."""

    noise_std_N: float = 0.0
    bias_N: float = 0.0
    delay_s: float = 0.0
    cutoff_hz: Any = None
    range_N: Any = None
    mount: str = ""
    tare_samples: int = 0
    compensate_tool: bool = False

    def __post_init__(self) -> None:
        positive(self.noise_std_N, "sensor.noise_std_N", allow_zero=True)
        b = self.bias_N
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not np.isfinite(b):
            raise ConfigError(f"sensor.bias_N: expected a finite force [N] (the same on each force axis), got {b!r}")
        positive(self.delay_s, "sensor.delay_s", allow_zero=True)
        if self.cutoff_hz is not None:
            positive(self.cutoff_hz, "sensor.cutoff_hz")
        if self.range_N is not None:
            positive(self.range_N, "sensor.range_N")
        if not isinstance(self.mount, str):
            raise ConfigError(f"sensor.mount: expected the name of a link of the robot, or \"\", got {self.mount!r}")
        n = self.tare_samples
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ConfigError(f"sensor.tare_samples: expected a whole number of samples >= 0, got {n!r}")
        if not isinstance(self.compensate_tool, bool):
            raise ConfigError(f"sensor.compensate_tool: expected true or false, got {self.compensate_tool!r}")
        if self.compensate_tool and not self.mount:
            raise ConfigError("sensor.compensate_tool: expected a tool to compensate: set sensor.mount (the link the "
                              "sensor is fixed to, e.g. panda_link8), got sensor.mount = \"\"")


@dataclass(frozen=True)
class ControllerSection:
    """kind: a controller of :data:`INDIRECT` or :data:`DIRECT`; gains: its constructor's
    keyword arguments (a mapping, or the dataclass of :func:`gains_class`). Changing the
    kind of a section resets its gains to the new kind's defaults."""

    kind: str = "ImpedanceControl"
    gains: Any = None

    def __post_init__(self) -> None:
        cls = gains_class(self.kind)
        given = self.gains
        if isinstance(given, cls):
            return
        if given is None:
            values: dict[str, Any] = {}
        elif dataclasses.is_dataclass(given) and not isinstance(given, type):
            values = {}  # the gains of another kind: a new kind starts from its own defaults
        elif isinstance(given, dict):
            values = dict(given)
        else:
            raise ConfigError(f"controller.gains: expected a mapping of gain: value, got {given!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"controller.gains.{unknown[0]}: {self.kind} has no such argument; "
                              f"its gains are {sorted(known)}")
        object.__setattr__(self, "gains", cls(**values))

    def arguments(self) -> dict[str, Any]:
        """The gains as constructor keyword arguments (tuples as lists of floats)."""
        out = {}
        for f in dataclasses.fields(self.gains):
            value = getattr(self.gains, f.name)
            if value is None:
                continue
            out[f.name] = np.asarray(value, dtype=float) if isinstance(value, tuple) else value
        return out


@dataclass(frozen=True)
class SafetySection:
    """The controller's safety layer (docs/safety.md), for the task's forces: force_limit_N
    [N], the measured contact force that stops the run (a SafetyStop; None: the sensor's
    range, 6250 N); jump_N [N] and force_rate_N_per_s [N/s], the sensor guard's allowance
    for a change of the reading between samples, ``jump_N + force_rate_N_per_s (t − t_g)``
    (None: 1000 N and 1e6 N/s, set for impacts on stiff surfaces: on a 10 N task a single
    sample of 1.5 kN passes them; a few times the task's largest change per sample keeps
    such a glitch out of the loop)."""

    force_limit_N: Any = None
    jump_N: Any = None
    force_rate_N_per_s: Any = None

    def __post_init__(self) -> None:
        if self.force_limit_N is not None:
            positive(self.force_limit_N, "safety.force_limit_N")
        if self.jump_N is not None:
            positive(self.jump_N, "safety.jump_N", allow_zero=True)
        if self.force_rate_N_per_s is not None:
            positive(self.force_rate_N_per_s, "safety.force_rate_N_per_s")

    def layer(self) -> SafetyLayer:
        """The SafetyLayer of these settings (the defaults where None)."""
        from .control.safety import FORCE_RATE_LIMIT, JUMP_FLOOR

        return SafetyLayer(force_limit=None if self.force_limit_N is None else float(self.force_limit_N),
                           jump_floor=JUMP_FLOOR if self.jump_N is None else float(self.jump_N),
                           force_rate_limit=FORCE_RATE_LIMIT if self.force_rate_N_per_s is None
                           else float(self.force_rate_N_per_s))


@dataclass(frozen=True)
class MotionSection:
    """approach: "quintic" (the reference moves to its target in approach_time_s, the
    desired wrench rising over the last ramp_time_s of it) or "guarded"
    (:class:`~forcecontrol.control.guarded.GuardedApproach`: approach_speed_m_per_s [m/s]
    until contact_force_N [N] is measured, then the target over ramp_time_s [s]);
    slide_m (3,) [m]: a move along the surface after contact, over slide_time_s [s],
    starting at slide_start_s [s] (None: when the approach and the ramp are done, for the
    quintic approach; a guarded approach needs it given)."""

    approach: str = "quintic"
    approach_time_s: float = 1.0
    approach_speed_m_per_s: float = 0.02
    contact_force_N: float = 1.0
    ramp_time_s: float = 0.3
    slide_m: tuple = (0.0, 0.0, 0.0)
    slide_time_s: float = 1.0
    slide_start_s: Any = None

    def __post_init__(self) -> None:
        if self.approach not in ("quintic", "guarded"):
            raise ConfigError(f"motion.approach: expected 'quintic' or 'guarded', got {self.approach!r}")
        for name in ("approach_time_s", "approach_speed_m_per_s", "contact_force_N", "ramp_time_s", "slide_time_s"):
            positive(getattr(self, name), f"motion.{name}")
        as_vector(self.slide_m, 3, "motion.slide_m")
        if self.slide_start_s is not None:
            positive(self.slide_start_s, "motion.slide_start_s", allow_zero=True)
        elif self.approach == "guarded" and any(self.slide_m):
            raise ConfigError("motion.slide_start_s: a guarded approach's slide needs its start time [s] given")


@dataclass(frozen=True)
class TaskScenario(Scenario):
    """A user's contact task (module docstring). ``task`` is its name (a task file's stem);
    ``desired_force_N`` the force to hold along the normal [N]; ``spec`` the user's checks
    (:class:`~forcecontrol.spec.Spec`), which are the task's claims."""

    task: str = "task"
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    robot: RobotSection = field(default_factory=RobotSection)
    contact: ContactSection = field(default_factory=ContactSection)
    sensor: SensorSection = field(default_factory=SensorSection)
    controller: ControllerSection = field(default_factory=ControllerSection)
    motion: MotionSection = field(default_factory=MotionSection)
    safety: SafetySection = field(default_factory=SafetySection)
    desired_force_N: float = 10.0
    spec: Any = None
    #: the task as loaded (its file's values), against which overrides are reported
    _baseline: Any = None

    summary = "a user's contact task"
    source = "user task"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # sections given as mappings (Python users, YAML)
            value = getattr(self, f.name)
            if isinstance(value, dict) and f.name != "spec" and callable(f.default_factory):
                object.__setattr__(self, f.name, _build(f.default_factory(), value, f.name + "."))
        super().__post_init__()
        positive(self.desired_force_N, "desired_force_N")
        if self.sim.plant == "mujoco" and self.contact.shape == "box" and not self.contact.tool_radius_m > 0.0:
            # MujocoPlant would refuse the BoxContact's radius; name the task's own field
            raise ConfigError(f"contact.tool_radius_m: expected a radius > 0 [m] with sim.plant=mujoco (MuJoCo touches "
                              f"a box with the tool's sphere), got {self.contact.tool_radius_m}")
        self.parsed_spec  # noqa: B018 - validates the spec now
        self._check_motion()
        self._inner_controller(self._tool_frame(self.robot.model()))  # the gains, checked at load

    @property
    def name(self) -> str:  # type: ignore[override]  # a task is named by its file, not by a class
        return self.task

    @cached_property
    def parsed_spec(self) -> Spec:
        return Spec.parse(self.spec, "spec")

    def defaults_data(self) -> dict[str, Any]:
        """The task as loaded (its file's values), from which its overrides are counted; a
        task built in Python without a file counts none."""
        return self.as_data() if self._baseline is None else self._baseline

    # -- the set-up ------------------------------------------------------------------------
    def _stiffness(self) -> float:
        ks = self.contact.stiffness_range
        return ks[0] if len(ks) == 1 else float(np.sqrt(ks[0] * ks[1]))

    def companions(self) -> dict[str, Scenario]:
        ks = self.contact.stiffness_range
        if len(ks) == 1:
            return {}
        # the design (the indirect schemes' depth) stays the estimate's: only the surface changes
        return {_stiffness_label(k): replace(self, contact=replace(self.contact, stiffness=k,
                                                                stiffness_estimate=self.contact.estimate))
                for k in ks}

    def _inner_controller(self, frame: str) -> Controller:
        """The task's controller on its own model of the robot, errors naming the field."""
        kind = self.controller.kind
        try:
            model = self.robot.model()
            rows = self.robot.rows
            if rows is None:  # a URDF's: the rows its joints move where it has fewer than six
                rows = default_task_rows(model, frame, self.robot.start(model), "robot.task_rows")
            arguments = self.controller.arguments()
            if "stiffness_estimate" in _keyword_names(CATALOGUE[kind]) and arguments.get("stiffness_estimate") is None:
                arguments["stiffness_estimate"] = self.contact.estimate  # a force loop designed for the task's contact
            if kind == "AdmittanceControl" and arguments.get("servo_pose") is None:
                arguments["servo_pose"] = self.robot.start(model)  # the servo's default gains on the start's inertia
            return CATALOGUE[kind](model, frame, task_rows=rows, **arguments)
        except TypeError as exc:  # a required gain left out
            raise ConfigError(f"controller.gains: {kind}: {exc}") from None
        except ConfigError as exc:
            message = str(exc)
            if message.startswith("robot."):  # the robot section's own (robot.q0): named already
                raise
            where = "robot." if message.startswith(("task_rows", "frame")) else "controller.gains."
            raise ConfigError(where + message) from None

    def _tool_frame(self, robot: RobotModel) -> str:
        frame = self.robot.tool_frame
        try:
            robot.check_frames((frame,))
        except ConfigError as exc:
            raise ConfigError(f"robot.frame: {exc}") from None
        return frame

    def _check_start(self, J: np.ndarray, q0: np.ndarray, frame: str) -> None:
        """The tool must move along every task row at q0: a ConfigError naming robot.q0 (and
        robot.task_rows) where the rows of its Jacobian J (6, n) lose rank there (a stretched
        arm, a row its joints cannot move), rather than a singular task matrix in the run."""
        rows = self.robot.rows
        Jt = J if rows is None else J[list(rows)]
        if Jt.shape[0] > Jt.shape[1]:
            return  # more rows than joints: the default rows of a URDF of fewer joints are checked there
        sigma = np.linalg.svd(Jt, compute_uv=False)
        scale = max(float(np.abs(J).max()), 1e-12)
        if sigma.size and not sigma[-1] > 1e-6 * scale:
            raise ConfigError(
                f"robot.q0, robot.task_rows: expected a start where frame {frame!r} can move along every task row "
                f"{list(rows) if rows is not None else list(range(6))} (x, y, z, rx, ry, rz), got q0 = "
                f"{np.round(q0, 6).tolist()} where the rows' Jacobian is singular (smallest singular value "
                f"{sigma[-1]:.3g}: a stretched arm, or a row its joints cannot move); give another robot.q0 or "
                "robot.task_rows")

    def _check_motion(self) -> None:
        """The checks that need two sections together."""
        rate = float(self.sim.control_rate_hz)
        cutoff = self.sensor.cutoff_hz
        if cutoff is not None and not float(cutoff) < 0.5 * rate:  # the filter runs once a control period
            raise ConfigError(f"sensor.cutoff_hz: expected a cutoff below the control loop's Nyquist frequency "
                              f"{0.5 * rate:g} Hz (sim.control_rate_hz = {rate:g}), got {cutoff:g} Hz")
        periods = self.sensor.delay_s * rate
        if abs(periods - round(periods)) > 1e-6:  # the sensor is read once a control period
            raise ConfigError(f"sensor.delay_s: expected a whole number of control periods ({1e3 / rate:g} ms each at "
                              f"sim.control_rate_hz = {rate:g}), got {self.sensor.delay_s:g} s ({periods:.4g} periods)")
        m, n = self.motion, unit_vector(self.contact.normal, "contact.normal")
        along = float(np.asarray(m.slide_m, dtype=float) @ n)
        if abs(along) > 1e-9:
            raise ConfigError(f"motion.slide_m: expected a move along the surface (normal to {tuple(n.tolist())}), "
                              f"got {along:.3g} m along the normal")
        if m.approach == "guarded":
            if not m.contact_force_N < self.desired_force_N:
                raise ConfigError(f"motion.contact_force_N: expected a threshold below desired_force_N = "
                                  f"{self.desired_force_N:g} N, got {m.contact_force_N:g}")
            floor = 3.0 * self.sensor.noise_std_N + abs(self.sensor.bias_N)
            if not m.contact_force_N > floor:
                raise ConfigError(f"motion.contact_force_N: expected a threshold above the sensor's noise and bias "
                                  f"(3 × noise_std_N + |bias_N| = {floor:.3g} N), got {m.contact_force_N:g}")

    def build(self) -> SimulationSetup:
        robot = self.robot.model()
        frame = self._tool_frame(robot)
        q0 = self.robot.start(robot)
        fs = robot.frame_state(q0, np.zeros(robot.nq), frame)
        self._check_start(fs.J, q0, frame)
        n = unit_vector(self.contact.normal, "contact.normal")
        k = self._stiffness()
        x_s = fs.p + self.contact.offset_m * n
        c = self.contact
        contact = _surface(c, frame, n, x_s, k)
        args = self.controller.arguments()
        kind = self.controller.kind
        depth = 0.0
        if kind in INDIRECT:
            stiffness_gain = args.get(INDIRECT[kind])
            if stiffness_gain is None:
                raise ConfigError(f"controller.gains.{INDIRECT[kind]}: {kind} needs its stiffness [N/m]")
            depth = desired_penetration(stiffness_gain, c.estimate, n, self.desired_force_N)
        inner = self._inner_controller(frame)
        if isinstance(inner, AdmittanceControl):  # its joint servo yields too, in series: J K_Pj⁻¹ Jᵀ,
            # read where the tool rests, pressed f_d / k into the surface (not at the start: the
            # planar arm's compliance there is 2 % off, its force 1 % short)
            q_rest = _pose_reaching(robot, frame, q0, x_s + self.desired_force_N / c.estimate * n, inner.rows)
            depth += self.desired_force_N * inner.servo_compliance(q_rest, n)
        rate = self.sim.control_rate_hz
        ss = self.sensor
        tool = tool_from_model(robot, ss.mount, frame, "sensor.mount") if ss.mount else None
        if ss.tare_samples and not ss.tare_samples < self.sim.duration * rate:
            raise ConfigError(f"sensor.tare_samples: expected fewer samples than the run's "
                              f"{self.sim.duration * rate:g} control steps, got {ss.tare_samples}")
        processing = FTProcessing(tare_samples=ss.tare_samples, tool=tool if ss.compensate_tool else None) \
            if ss.tare_samples or ss.compensate_tool else None
        sensor = ForceSensorSpec("ft", frame, noise_std=(ss.noise_std_N,) * 3 + (0.0,) * 3,
                                 bias=(ss.bias_N,) * 3 + (0.0,) * 3,
                                 delay_samples=int(round(ss.delay_s * rate)), cutoff_hz=ss.cutoff_hz,
                                 saturation=None if ss.range_N is None else
                                 (float(ss.range_N),) * 3 + (1e9,) * 3, tool=tool, processing=processing)
        m = self.motion
        wrench = np.concatenate([self.desired_force_N * n, np.zeros(3)]) if kind in DIRECT else np.zeros(6)
        slide = np.asarray(m.slide_m, dtype=float)
        slide = slide - (slide @ n) * n  # along the surface only
        if m.approach == "quintic":
            ready = m.approach_time_s
            target = x_s + depth * n - fs.p
            terms: tuple = ((tuple(target), Quintic(1.0, m.approach_time_s)),)
            wrench_terms: tuple = ((tuple(wrench), Quintic(1.0, m.ramp_time_s, max(0.0, ready - m.ramp_time_s))),) \
                if wrench.any() else ()
            origin_wrench = np.zeros(6)
            controller = inner
        else:
            terms, wrench_terms, origin_wrench = (), (), wrench
            controller = GuardedApproach(inner, n, speed_m_per_s=m.approach_speed_m_per_s,
                                         contact_force_N=m.contact_force_N, ramp_time_s=m.ramp_time_s, depth_m=depth,
                                         stiffness_estimate_N_per_m=c.estimate, max_travel_m=max(2.0 * c.offset_m, 0.05) + depth, sensor="ft")
        controller.safety = self.safety.layer()  # the outer controller's: a guarded approach's law runs under it
        if slide.any():
            start = float(m.slide_start_s) if m.slide_start_s is not None else m.approach_time_s  # quintic: ready
            terms = terms + ((tuple(slide), Quintic(1.0, m.slide_time_s, start)),)
        plan = ReferencePlan(position_origin=tuple(fs.p), position_terms=terms, R0=tuple(map(tuple, fs.R)),
                             wrench_origin=tuple(origin_wrench), wrench_terms=wrench_terms)
        return SimulationSetup(
            plant=Plant(robot, [contact]), controller=controller, reference=ReferenceGenerator(plan), q0=tuple(q0),
            duration=self.sim.duration, control_rate_hz=rate, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[sensor], seed=self.seed, log_frames=(frame,),
            metadata={"primary": {"contact": "surface", "normal": n.tolist(), "frame": frame,
                                  "desired_force_N": self.desired_force_N},
                      "stiffness_N_per_m": k},
        )

    # -- linear models ---------------------------------------------------------------------
    def force_loop_model(self, stiffness: float | None = None):
        """The task's force loop along ``contact.normal`` at the contact stiffness
        ``stiffness`` [N/m] (default: the surface's, the geometric mean of a range), a
        :class:`~forcecontrol.analysis.force_loops.ForceLoopModel`: the task's controller (the
        law inside a guarded approach), designed as the task designs it (for
        ``contact.stiffness_estimate``), Λ_n at q0, the contact's damping, the sensor's delay
        and filter, the control period (:func:`~forcecontrol.analysis.force_loops.setup_force_loop_model`)."""
        from .analysis.force_loops import setup_force_loop_model

        setup = self._face_plane(self.build())
        frame = setup.plant.contacts[0].frame
        return setup_force_loop_model(setup, controller=self._inner_controller(frame), stiffness=stiffness)

    def _face_plane(self, setup: SimulationSetup) -> SimulationSetup:
        """``setup`` with a box surface replaced by its face's plane (over the face's interior
        the box's law is that plane's: BoxContact's module docstring), for the linear models."""
        contact = setup.plant.contacts[0]
        if not isinstance(contact, BoxContact):
            return setup
        n = unit_vector(self.contact.normal, "contact.normal")
        face = contact.center - (contact.half_extents[2] + contact.radius) * n  # the plane's x_s
        plane = PlaneContact(contact.name, contact.frame, n, face, contact.law, friction=contact.friction)
        return replace(setup, plant=Plant(setup.plant.robot, [plane]))

    def force_loop_models(self) -> dict[str, Any]:
        """label → :meth:`force_loop_model` at the surface's stiffness, or at both ends of a
        range and at its estimate."""
        ks = self.contact.stiffness_range
        points = list(ks) if len(ks) == 1 else [ks[0], self.contact.estimate, ks[1]]
        out: dict[str, Any] = {}
        for k in dict.fromkeys(float(k) for k in points):
            out[_stiffness_label(k)] = self.force_loop_model(k)
        return out

    def linear_models(self) -> dict[str, Any]:
        """The open loops of :meth:`force_loop_models`, for ``forcecontrol bode``."""
        models = self.force_loop_models()
        single = len(models) == 1  # then named without its stiffness, the same name at any stiffness

        def name(label: str, m: Any) -> str:
            where = "the surface's stiffness" if single else label
            return (f"{self.controller.kind} force loop along the contact normal at {where} (Λ_n at q0), "
                    f"{m.description.rsplit('; ', 1)[-1]}")

        return {name(label, m): m.open_loop for label, m in models.items()}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        spec = self.parsed_spec
        claims = spec.claims(result.metrics(), _stiffness_label(self._stiffness()) if companions else "")
        for label, r in companions.items():
            claims += spec.claims(r.metrics(), label)
        return claims


def _surface(c: ContactSection, frame: str, n: np.ndarray, x_s: np.ndarray, k: float) -> Contact:
    """The task's surface "surface" (:class:`ContactSection`): the Kelvin–Voigt plane through
    x_s [m, W] with normal n, or the box whose +z face lies there (the tool sphere's
    radius ρ deeper, so that over the face δ = nᵀ(p − x_s) as on the plane)."""
    law = KelvinVoigt(k, c.damping)
    friction = Coulomb(mu=c.friction_mu, v_reg=c.friction_v_reg) if c.friction_mu else None
    if c.shape == "plane":
        return PlaneContact("surface", frame, normal=n, point=x_s, law=law, friction=friction)
    h = as_vector(c.box_half_extents_m, 3, "contact.box_half_extents_m")
    R_WB = _rotation_z_to(-n)  # z_B = −n: the box's +z face meets the tool
    centre = x_s + (c.tool_radius_m + h[2]) * n + as_vector(c.box_center_offset_m, 3, "contact.box_center_offset_m")
    return BoxContact("surface", frame, centre, h, law, R_WB=R_WB, radius=c.tool_radius_m, friction=friction)


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """(3, 3) the shortest rotation taking +z to the unit vector ``axis`` (a half turn about x
    for −z)."""
    from .spatial import axis_angle_to_matrix, rot_x

    z = np.array([0.0, 0.0, 1.0])
    v, cos = np.cross(z, axis), float(z @ axis)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if cos > 0 else rot_x(np.pi)
    return axis_angle_to_matrix(v / np.linalg.norm(v), float(np.arccos(np.clip(cos, -1.0, 1.0))))


def _stiffness_label(k: float) -> str:
    """The name of a run of a stiffness range at ``k`` [N/m], e.g. "k = 63.25 kN/m"."""
    return f"k = {si_text(k, 'N/m')}"


def _pose_reaching(model: RobotModel, frame: str, q0: np.ndarray, p_target: np.ndarray, rows: Sequence[int],
                   iterations: int = 50) -> np.ndarray:
    """A joint pose [rad] near ``q0`` whose ``frame`` origin is at ``p_target`` (3,) [m] in W
    with the frame's orientation at q0 kept, on the task's ``rows`` (of x, y, z, rx, ry, rz):
    the rest pose of a task-space law that holds its orientation. Damped least squares from
    q0 (q ← q + J_rᵀ (J_r J_rᵀ + λ² I)⁻¹ e_r, e = [p_target − p; log(R_0 Rᵀ)], λ = 1e-3;
    the smallest joint motion in the arm's redundant directions); the last iterate if it has
    not converged to 1e-9 within ``iterations``."""
    from .spatial import log_so3

    q = np.array(q0, dtype=float)
    zero = np.zeros(model.nq)
    R0 = model.frame_state(q, zero, frame).R
    idx = list(rows)
    for _ in range(iterations):
        fs = model.frame_state(q, zero, frame)
        e = np.concatenate([p_target - fs.p, log_so3(R0 @ fs.R.T)])[idx]
        if float(e @ e) < 1e-18:
            break
        J = fs.J[idx]
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(len(idx)), e)
    return q


def load_task(path: str | Path, overrides: dict[str, Any] | None = None) -> TaskScenario:
    """The task of a YAML file (module docstring), named by the file's stem, with
    ``overrides`` (dotted path → value) applied after it. Each section of the file is set
    as a whole (so that, e.g., a URDF and its frame are checked together). A URDF named by a
    relative path is found relative to the task file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"task: expected a task file (YAML), got {str(p)!r} ({'a directory' if p.is_dir() else 'no such file'})")
    try:
        values = load_yaml(p)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("--config:", "task:", 1)) from None
    urdf = values.get("robot.urdf")
    if isinstance(urdf, str) and urdf and not Path(urdf).is_absolute():
        values["robot.urdf"] = str((p.parent / urdf).resolve())
    if "spec" in values and values["spec"] is not None:
        raise ConfigError(f"spec: expected a mapping of metric: bound, got {values['spec']!r}")
    spec = {k[len("spec."):]: v for k, v in values.items() if k.startswith("spec.")}
    nested: dict[str, Any] = {}
    for key, value in values.items():
        if key.startswith("spec.") or key == "spec":
            continue
        *heads, leaf = key.split(".")
        node = nested
        for h in heads:
            node = node.setdefault(h, {})
        node[leaf] = value
    task = _build(TaskScenario(task=p.stem), nested, "")
    if spec:
        task = replace(task, spec=spec)
    task = replace(task, _baseline=task.as_data())
    return with_overrides(task, overrides) if overrides else task


def _build(obj: Any, values: dict[str, Any], prefix: str) -> Any:
    """``obj`` (a frozen dataclass) with the fields of ``values`` set at once: nested
    sections built the same way, leaves coerced as overrides are (controller gains are a
    mapping, checked by :class:`ControllerSection`)."""
    fields = {f.name for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_")}
    changes: dict[str, Any] = {}
    for name, value in values.items():
        path = f"{prefix}{name}"
        if name not in fields:
            raise ConfigError(f"{path}: no such field; expected one of {sorted(fields)}")
        current = getattr(obj, name)
        if dataclasses.is_dataclass(current) and not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping of its fields {sorted(f.name for f in dataclasses.fields(current))}, "
                              f"got {value!r}")
        if isinstance(obj, ControllerSection) and name == "gains":
            changes[name] = value
        elif dataclasses.is_dataclass(current) and isinstance(value, dict):
            changes[name] = _build(current, value, path + ".")
        else:
            changes[name] = _coerce(current, value, path) if current is not None else value
    try:
        return replace(obj, **changes)
    except ConfigError as exc:
        message = str(exc)
        raise ConfigError(message if "." in message.split(":", 1)[0] or not prefix else f"{prefix}{message}") from None


def with_overrides(task: TaskScenario, overrides: dict[str, Any]) -> TaskScenario:
    """``task`` with dotted-path overrides applied; ``spec.<metric>`` paths set the spec's
    bounds (the spec is a mapping, not fields)."""
    spec = {k[len("spec."):]: v for k, v in overrides.items() if k.startswith("spec.")}
    rest = {k: v for k, v in overrides.items() if not k.startswith("spec.") and k != "spec"}
    if "spec" in overrides:
        given = overrides["spec"]
        if given is not None and not isinstance(given, dict):
            raise ConfigError(f"spec: expected a mapping of metric: bound, got {given!r}")
        spec = {**(given or {}), **spec}
    task = apply_overrides(task, rest)
    if spec:
        task = replace(task, spec={**(task.spec or {}), **spec})
    return task


def is_task_file(name: str) -> bool:
    """Whether a command-line NAME is a task file (a path ending .yaml or .yml)."""
    return name.endswith((".yaml", ".yml"))


__all__ = ["BUILTIN_ROBOTS", "DEFAULT_GAINS", "DIRECT", "INDIRECT", "TaskScenario", "gains_class", "is_task_file",
           "load_task", "with_overrides"]

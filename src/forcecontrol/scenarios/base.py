"""Scenarios as data: frozen, seeded dataclasses that build a simulation and state claims.

A scenario class is registered by name (:func:`register`); its fields hold every number of
the experiment, so that any of them can be overridden by dotted path
(:func:`~forcecontrol.scenarios.overrides.apply_overrides`). ``build()`` turns the data
into a :class:`~forcecontrol.sim.SimulationSetup`; ``claims(result)`` checks the results the
source reports on the simulated Result.
"""

from __future__ import annotations

import dataclasses
import string
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable, ClassVar

from .._format import lookup, si_text, value_text
from .._validation import positive
from ..claims import Claim, Witness, summarise
from ..errors import ConfigError, SimulationDiverged, UnknownNameError
from ..sim.mujoco_plant import PLANT_CHOICES
from ..sim.simulate import INTEGRATOR_CHOICES
from ..sim.result import Result
from ..sim.simulate import SimulationSetup, simulate

if TYPE_CHECKING:  # pragma: no cover
    import control


#: the most physics steps per control step, explicit or "auto" (the bound of sim.simulate)
MAX_SUBSTEPS = 1000
#: the most control steps of one run (about 10⁷ rows of the logged columns; a 10⁴ s run at 1 kHz)
MAX_CONTROL_STEPS = 10_000_000


@dataclass(frozen=True)
class SimSettings:
    """duration [s], control_rate_hz [Hz], integrator ("auto": semi-implicit Euler for the
    contact tasks, RK4 in free motion; see :func:`~forcecontrol.sim.simulate.choose_integrator`),
    substeps ("auto" or a number of physics steps per control step, at most
    :data:`MAX_SUBSTEPS`), joint_friction (apply the robot's joint Coulomb friction in the
    plant: see :class:`~forcecontrol.sim.Plant`; off, as the papers' models assume
    frictionless joints; recorded in the Result's metadata either way), ideal_actuators
    (lift the robot's effort and torque-rate limits, in the actuators and in the controller's
    safety layer, whose sensor guard and hard limit stay: for a scenario that checks a law on
    a robot model, not the robot's capabilities; recorded in the metadata). A run has at most
    :data:`MAX_CONTROL_STEPS` control steps (duration × control_rate_hz), refused before
    anything is allocated. plant: the true robot, "forcecontrol" (the project's
    :class:`~forcecontrol.sim.Plant`) or "mujoco" (:class:`~forcecontrol.sim.mujoco_plant.MujocoPlant`,
    built from the scenario's Plant; a ConfigError naming sim.plant for what MuJoCo cannot
    express; docs/mujoco.md)."""

    duration: float = 1.0
    control_rate_hz: float = 1000.0
    integrator: str = "auto"
    substeps: Any = "auto"
    joint_friction: bool = False
    ideal_actuators: bool = False
    plant: str = "forcecontrol"

    def __post_init__(self) -> None:
        positive(self.duration, "duration")
        positive(self.control_rate_hz, "control_rate_hz")
        if self.integrator not in INTEGRATOR_CHOICES:
            raise ConfigError(f"integrator: expected one of {list(INTEGRATOR_CHOICES)}, got {self.integrator!r}")
        if self.substeps != "auto" and not (
            isinstance(self.substeps, int) and not isinstance(self.substeps, bool) and 1 <= self.substeps <= MAX_SUBSTEPS
        ):
            raise ConfigError(f"substeps: expected 'auto' or a whole number from 1 to {MAX_SUBSTEPS}, got {self.substeps!r}")
        steps = self.duration * self.control_rate_hz
        if not steps <= MAX_CONTROL_STEPS:
            raise ConfigError(f"duration × control_rate_hz: expected at most {MAX_CONTROL_STEPS:.0e} control steps, "
                              f"got {self.duration:g} s × {self.control_rate_hz:g} Hz = {steps:.3g}")
        if not isinstance(self.joint_friction, bool):
            raise ConfigError(f"joint_friction: expected true or false, got {self.joint_friction!r}")
        if not isinstance(self.ideal_actuators, bool):
            raise ConfigError(f"ideal_actuators: expected true or false, got {self.ideal_actuators!r}")
        if self.plant not in PLANT_CHOICES:
            raise ConfigError(f"plant: expected one of {list(PLANT_CHOICES)}, got {self.plant!r}")


@dataclass(frozen=True)
class Scenario:
    """Base class of every scenario. Subclasses are frozen dataclasses that add their
    fields and implement :meth:`build` and :meth:`claims`."""

    name: ClassVar[str] = ""
    #: one line on the scenario at its defaults (``forcecontrol list``); :meth:`describe` is
    #: the line true of an instance
    summary: ClassVar[str] = ""
    #: the summary written from the fields, for :meth:`describe`: ``str.format`` fields name
    #: dotted paths (``{surface.stiffness}``); a bare number is written to 4 significant
    #: digits, ``:~UNIT`` with an SI prefix (``{surface.stiffness:~N/m}`` → ``100 kN/m``),
    #: any other spec as ``format`` does. At the defaults it must read as ``summary``.
    summary_template: ClassVar[str] = ""
    source: ClassVar[str] = ""
    #: perturbations under which each claim must fail (tests/scenarios/test_witnesses.py)
    witnesses: ClassVar[tuple[Witness, ...]] = ()
    #: overrides (e.g. a shorter run) applied under every witness and, alone, to the run
    #: against which each witness is contrasted: there every claim keeps its own status
    witness_base: ClassVar[dict[str, Any]] = {}

    seed: int = 0
    sim: SimSettings = field(default_factory=SimSettings)

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(f"seed: expected a whole number >= 0, got {self.seed!r}")

    def build(self) -> SimulationSetup:  # pragma: no cover - abstract
        raise NotImplementedError

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        """The source's results checked on the Result (and the companions' Results)."""
        return []

    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        """Figures beyond the standard one (name → matplotlib Figure), for the report."""
        return {}

    def companions(self) -> dict[str, "Scenario"]:
        """Other runs the claims compare against (variants of this scenario): name →
        scenario. Their Results are passed to :meth:`claims`."""
        return {}

    def linear_models(self) -> dict[str, "control.LTI"]:
        """The open loops L(s) or L(z) (python-control systems) whose stability margins mean
        something for this scenario: name (saying which loop, where it is broken and at
        which gains) → L, each such that ``control.feedback(L, 1)`` is the closed loop.
        Empty when the scenario has no linear model."""
        return {}

    def as_data(self) -> dict[str, Any]:
        """The scenario's fields as plain data (for metadata and JSON)."""
        return _as_data(self)

    def describe(self) -> str:
        """One line on this instance that no override contradicts: :attr:`summary_template`
        written from the fields where the class has one, else :attr:`summary`, which states
        the defaults. The overridden paths the line does not name are appended with their
        defaults, ``"… (at the defaults; overridden: surface.stiffness 1e4 → 1e5)"`` (``"also
        overridden"`` after a template)."""
        own = self.field_description()
        if own is not None:
            text, named = own
        elif self.summary_template:
            text, named = describe_fields(self.summary_template, self), template_paths(self.summary_template)
        else:
            text, named = self.summary, []
        rest = {p: v for p, v in self.overridden_fields().items() if not _names_path(named, p)}
        if not rest:
            return text
        defaults = self.override_defaults() or {}
        changes = ", ".join(f"{p} {value_text(defaults[p])} → {value_text(v)}" if p in defaults else
                            f"{p} = {value_text(v)}" for p, v in rest.items())
        from_fields = own is not None or bool(self.summary_template)
        return f"{text} ({'also overridden' if from_fields else 'at the defaults; overridden'}: {changes})"

    def field_description(self) -> tuple[str, list[str]] | None:
        """A one-line description written from this instance's fields by code (for a line a
        :attr:`summary_template` cannot express) and the dotted paths it reads; None (the
        default) to use the template or the summary."""
        return None

    def defaults_data(self) -> dict[str, Any] | None:
        """The data the overrides are measured from (:meth:`overridden_fields`): the class's
        defaults as :meth:`as_data`; None for a class that cannot be built bare. A scenario
        whose overrides count from another baseline (a task file's values) returns that."""
        try:
            return type(self)().as_data()
        except Exception:  # noqa: BLE001 - a scenario class that cannot be built bare
            return None

    @cached_property
    def _defaults_once(self) -> dict[str, Any] | None:
        """:meth:`defaults_data`, computed on first use and kept (read, never changed): a
        run asks for its overrides and describes itself in the summary, the report and the
        JSON, and each would otherwise build the default scenario again (Park–Khatib's
        designs included). A frozen scenario's defaults do not change; a scenario made by
        ``dataclasses.replace`` computes its own."""
        return self.defaults_data()

    def override_defaults(self) -> dict[str, Any] | None:
        """The default of each overridden path (path → value; :data:`~forcecontrol._format.MISSING`
        where the defaults have no such path), or None when the defaults are not known: no
        :meth:`defaults_data`, or one from which the overrides do not follow (a scenario
        that counts them from elsewhere without saying from what)."""
        defaults = self._defaults_once
        overrides = self.overridden_fields()
        if defaults is None or dict(_differences(defaults, self.as_data())).keys() != overrides.keys():
            return None
        return {p: lookup(defaults, p) for p in overrides}

    def simulate(self, progress: Callable[[float], None] | None = None, *, compiled_loop: bool = True) -> Result:
        """Build and simulate this scenario alone.

        ``compiled_loop``: where numba is installed and the built set-up has the structure
        of a compiled closed loop, run it there — the batched simulator's planar impedance
        loop (:func:`~forcecontrol.sim.batched.compiled_run`), the one-joint force loop
        (:func:`~forcecontrol.sim.axis_loop.axis_run`), the 2-link arm's parallel, hybrid
        and constrained LQR control (:func:`~forcecontrol.sim.planar_loop.planar_run`) or
        impedance control of a Pinocchio robot in contact
        (:func:`~forcecontrol.sim.pinocchio_loop.pinocchio_run`): the same Result to
        round-off, its
        ``metadata["simulator"]`` saying which loop ran; False, any other set-up, or a run
        that leaves the loop's structure runs :func:`~forcecontrol.sim.simulate`, the
        reference loop."""
        setup = self.build()
        if self.sim.joint_friction:
            setup.plant.joint_friction = True
        if self.sim.ideal_actuators:
            setup.actuators = dataclasses.replace(setup.actuators, tau_limits=None)
            lift_safety_limits(setup.controller)
        if self.sim.plant != "forcecontrol":  # after joint_friction: MuJoCo refuses it by name
            from ..sim.mujoco_plant import plant_for, plant_metadata

            setup.plant = plant_for(setup.plant, self.sim.plant, setup.force_sensors)  # a wrist sensor: MuJoCo's site
            setup.metadata["plant"] = plant_metadata(setup.plant)
        setup.metadata["ideal_actuators"] = self.sim.ideal_actuators
        setup.metadata.setdefault("scenario_name", self.name)
        setup.metadata["scenario"] = self.as_data()
        if compiled_loop and self.sim.plant == "forcecontrol":
            from ..sim.axis_loop import axis_run
            from ..sim.batched import compiled_run
            from ..sim.pinocchio_loop import pinocchio_run
            from ..sim.planar_loop import planar_run

            fast = compiled_run(self, setup)
            if fast is None:
                fast = axis_run(setup)
            if fast is None:
                fast = planar_run(setup)
            if fast is None:
                fast = pinocchio_run(setup)
            if fast is not None:
                if progress is not None:
                    progress(1.0)
                return fast
        return simulate(setup, progress)

    def run(self, progress: Callable[[float], None] | None = None) -> "Run":
        """Simulate this scenario and its companions, and check the claims.

        A run that ends early (a safety stop, :attr:`Result.stop`) is not checked: its claims
        are not evaluated (a claim measured on a truncated record would say nothing about the
        source's statement); the Run holds one failing claim instead, that the run completes
        (:func:`stopped_claim`), so that counts and reports show it; ``Run.stop`` says why
        and when, and ``Run.passed`` is False. When the scenario's own run stops, its companions are not
        run. A companion that stops ends the Run the same way, its stop naming it
        (``stop["run"]``). A divergence raises :class:`SimulationDiverged` as ever, with
        ``.partial`` (the Result up to the event) and ``.run``, the stopped Run to write.
        A companion equal to the scenario or to an earlier companion (the same class and
        fields, :meth:`as_data`) is not simulated again: it is given that run's Result.
        """
        if self.sim.plant != "forcecontrol" and type(self).simulate is not Scenario.simulate:
            raise ConfigError(f"sim.plant: {self.name} steps its own model, not a robot plant; expected "
                              f"sim.plant=forcecontrol, got {self.sim.plant!r}")
        others = self.companions()
        share = 1.0 / (1 + len(others))

        def part(k: int):
            if progress is None:
                return None
            return lambda fraction: progress(share * (k + fraction))

        overrides = self.overridden_fields()
        try:
            result = self.simulate(part(0))
        except SimulationDiverged as exc:
            partial = getattr(exc, "partial", None)
            if partial is not None:
                exc.run = Run(self, partial, [stopped_claim(partial.stop)], {}, overrides,  # type: ignore[attr-defined]
                              stop=partial.stop)
            raise
        if result.stop is not None:
            return Run(self, result, [stopped_claim(result.stop)], {}, overrides, stop=result.stop)
        companions: dict[str, Result] = {}
        simulated: list[tuple[type, dict[str, Any], Result]] = [(type(self), self.as_data(), result)]
        for k, (name, sc) in enumerate(others.items()):
            data = sc.as_data()  # a companion equal to a run already made (same class, same fields) is that run
            same = next((r for cls, d, r in simulated if cls is type(sc) and d == data), None)
            if same is not None:
                companions[name] = same
                report = part(k + 1)
                if report is not None:
                    report(1.0)
                continue
            try:
                companions[name] = sc.simulate(part(k + 1))
            except SimulationDiverged as exc:
                partial = getattr(exc, "partial", None)
                if partial is not None:
                    companions[name] = partial
                    stop = dict(partial.stop or {}, run=name)
                    exc.run = Run(self, result, [stopped_claim(stop)], companions, overrides,  # type: ignore[attr-defined]
                                  stop=stop)
                raise
            stopped = companions[name].stop
            if stopped is not None:
                stop = dict(stopped, run=name)
                return Run(self, result, [stopped_claim(stop)], companions, overrides, stop=stop)
            simulated.append((type(sc), data, companions[name]))
        claims = self.claims(result, companions)
        if overrides:
            claims = [dataclasses.replace(c, overridden=True) for c in claims]
        return Run(self, result, claims, companions, overrides)

    def overridden_fields(self) -> dict[str, Any]:
        """The dotted paths whose values differ from the scenario's defaults (path → value):
        the claims of such a run are not measured on the scenario's own condition."""
        default = self._defaults_once
        return {} if default is None else dict(_differences(default, self.as_data()))


def has_linear_model(cls: type) -> bool:
    """Whether the scenario class gives linear models of its loops (overrides
    :meth:`Scenario.linear_models`), for ``forcecontrol bode``."""
    return getattr(cls, "linear_models", None) is not Scenario.linear_models


#: the claim a stopped run holds instead of its own
def lift_safety_limits(controller: Any) -> None:
    """``sim.ideal_actuators``: the controller's safety layer without effort or torque-rate
    limits, and so the layer of every law it wraps (a guarded approach's inner law has its
    own, which would otherwise still clip and rate-limit the torque)."""
    from ..control.safety import SafetyLayer

    while controller is not None:
        controller.safety = SafetyLayer(effort_limits=None, rate_limits=None)
        controller = getattr(controller, "inner", None)


STOPPED_CLAIM = "the run completes: no safety stop and no divergence"


def stopped_claim(stop: dict[str, Any] | None) -> Claim:
    """The failing claim of a run that ended early (its own claims are not evaluated)."""
    stop = dict(stop or {})
    return Claim.check(STOPPED_CLAIM, False, stop, "the run (and its companions) to the end, so that the claims "
                       "can be measured", source="forcecontrol")


@dataclass
class Run:
    """A scenario's simulated Result with its checked claims.

    stop: None for a complete run; else the event that ended it early, ``{"time" [s],
    "cause", "kind": "safety-stop" | "diverged"}`` (plus ``"run"``, the companion's name,
    when a companion stopped). A stopped run's claims are not evaluated: it lists only the
    failing :func:`stopped_claim`.
    """

    scenario: Scenario
    result: Result
    claims: list[Claim]
    companions: dict[str, Result] = field(default_factory=dict)
    overrides: dict[str, Any] = field(default_factory=dict)
    stop: dict[str, Any] | None = None

    @property
    def stopped(self) -> bool:
        """Whether the run ended early (safety stop or divergence)."""
        return self.stop is not None

    @property
    def passed(self) -> bool:
        """The run is complete and no claim fails (reproduced or documented deviations
        only). A stopped run never passes."""
        return self.stop is None and not any(c.failed for c in self.claims)

    @property
    def counts(self) -> dict[str, int]:
        """Claims per status."""
        return summarise(self.claims)

    def as_dict(self, artifacts: dict[str, str] | None = None) -> dict[str, Any]:
        """The ``--json`` object: scenario, its description (:meth:`Scenario.describe`),
        parameters, metrics, claims, the stop (None when the run is complete; a stopped
        run's claims are not evaluated), artifacts."""
        return {
            "scenario": self.scenario.name,
            "description": self.scenario.describe(),
            "parameters": self.scenario.as_data(),
            "metrics": self.result.metrics(),
            "companions": {name: r.metrics() for name, r in self.companions.items()},
            "overrides": dict(self.overrides),
            "stop": None if self.stop is None else dict(self.stop),
            "counts": self.counts,
            "claims": [c.as_dict() for c in self.claims],
            "artifacts": dict(artifacts or {}),
        }


class _FieldFormatter(string.Formatter):
    """``str.format`` over a scenario's fields: numbers to 4 significant digits by default,
    ``:~UNIT`` with an SI prefix."""

    def format_field(self, value: Any, format_spec: str) -> str:
        if format_spec.startswith("~"):
            return si_text(value, format_spec[1:])
        if not format_spec:
            return value_text(value)
        return super().format_field(value, format_spec)


def describe_fields(template: str, scenario: "Scenario") -> str:
    """``template`` (:attr:`Scenario.summary_template`) written from the scenario's fields."""
    fields = {f.name: getattr(scenario, f.name) for f in dataclasses.fields(scenario)}
    return _FieldFormatter().vformat(template, (), fields)


def template_paths(template: str) -> list[str]:
    """The dotted paths a template names (``{surface.stiffness:~N/m}`` → ``surface.stiffness``)."""
    return [name.split("[")[0] for _, name, _, _ in string.Formatter().parse(template) if name]


def _names_path(named: list[str], path: str) -> bool:
    """Whether one of the template's paths is ``path``, inside it, or contains it."""
    return any(n == path or n.startswith(path + ".") or path.startswith(n + ".") for n in named)


def _differences(default: Any, actual: Any, prefix: str = ""):
    """(dotted path, actual value) where ``actual`` differs from ``default``."""
    if isinstance(default, dict) and isinstance(actual, dict):
        for key in dict.fromkeys([*default, *actual]):
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in default or key not in actual:
                yield path, actual.get(key)
            else:
                yield from _differences(default[key], actual[key], path)
    elif default != actual:
        yield prefix, actual


def _as_data(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        if not isinstance(obj, Scenario) and type(obj).__module__.startswith("forcecontrol.profiles"):
            out["type"] = type(obj).__name__
        for f in dataclasses.fields(obj):
            if f.name.startswith("_"):
                continue
            out[f.name] = _as_data(getattr(obj, f.name))
        return out
    if isinstance(obj, (list, tuple)):
        return [_as_data(x) for x in obj]
    if isinstance(obj, float) and obj != obj:  # NaN
        return None
    return obj


_REGISTRY: dict[str, type[Scenario]] = {}


def register(cls: type[Scenario]) -> type[Scenario]:
    """Class decorator: make a scenario available by its ``name``."""
    if not cls.name:
        raise TypeError(f"{cls.__name__}: a registered scenario needs a name")
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise TypeError(f"scenario name {cls.name!r} is registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def scenario_names() -> list[str]:
    _load_all()
    return sorted(_REGISTRY)


def get_scenario(name: str) -> Scenario:
    """A fresh instance of the scenario ``name`` with its default parameters."""
    _load_all()
    try:
        return _REGISTRY[name]()
    except KeyError:
        raise UnknownNameError(f"scenario: {name!r} is not a scenario; known scenarios are {sorted(_REGISTRY)}") from None


def scenario_classes() -> dict[str, type[Scenario]]:
    _load_all()
    return dict(_REGISTRY)


def _load_all() -> None:
    """Import every module and subpackage of :mod:`forcecontrol.scenarios`: each registers
    its scenarios on import (:func:`register`), so a new scenario needs only its own file."""
    import importlib
    import pkgutil

    from .. import scenarios

    for info in pkgutil.iter_modules(scenarios.__path__):
        importlib.import_module(f"{scenarios.__name__}.{info.name}")

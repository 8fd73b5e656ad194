"""Scenarios as data: frozen, seeded dataclasses that build a simulation and state claims.

A scenario class is registered by name (:func:`register`); its fields hold every number of
the experiment, so that any of them can be overridden by dotted path
(:func:`~forcecontrol.scenarios.overrides.apply_overrides`). ``build()`` turns the data
into a :class:`~forcecontrol.sim.SimulationSetup`; ``claims(result)`` checks the results the
source reports on the simulated Result.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, ClassVar

from .._validation import positive
from ..errors import ConfigError, UnknownNameError
from ..sim.simulate import INTEGRATOR_CHOICES
from ..sim.result import Result
from ..sim.simulate import SimulationSetup, simulate

if TYPE_CHECKING:  # pragma: no cover
    import control


@dataclass(frozen=True)
class Claim:
    """A named predicate over a Result: what was measured, what was expected, and where the
    expectation comes from (paper, equation or figure)."""

    name: str
    holds: bool
    value: Any
    expected: str
    source: str

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "holds": bool(self.holds),
            "value": self.value,
            "expected": self.expected,
            "source": self.source,
        }


@dataclass(frozen=True)
class SimSettings:
    """duration [s], control_rate_hz [Hz], integrator ("auto": semi-implicit Euler for the
    contact tasks, RK4 in free motion; see :func:`~forcecontrol.sim.simulate.choose_integrator`),
    substeps ("auto" or a number), joint_friction (apply the robot's joint Coulomb friction in the plant: see
    :class:`~forcecontrol.sim.Plant`; off, as the papers' models assume frictionless joints;
    recorded in the Result's metadata either way)."""

    duration: float = 1.0
    control_rate_hz: float = 1000.0
    integrator: str = "auto"
    substeps: Any = "auto"
    joint_friction: bool = False

    def __post_init__(self) -> None:
        positive(self.duration, "duration")
        positive(self.control_rate_hz, "control_rate_hz")
        if self.integrator not in INTEGRATOR_CHOICES:
            raise ConfigError(f"integrator: expected one of {list(INTEGRATOR_CHOICES)}, got {self.integrator!r}")
        if self.substeps != "auto" and not (
            isinstance(self.substeps, int) and not isinstance(self.substeps, bool) and self.substeps >= 1
        ):
            raise ConfigError(f"substeps: expected 'auto' or a whole number >= 1, got {self.substeps!r}")
        if not isinstance(self.joint_friction, bool):
            raise ConfigError(f"joint_friction: expected true or false, got {self.joint_friction!r}")


@dataclass(frozen=True)
class Scenario:
    """Base class of every scenario. Subclasses are frozen dataclasses that add their
    fields and implement :meth:`build` and :meth:`claims`."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    source: ClassVar[str] = ""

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

    def simulate(self, progress: Callable[[float], None] | None = None) -> Result:
        """Build and simulate this scenario alone."""
        setup = self.build()
        if self.sim.joint_friction:
            setup.plant.joint_friction = True
        setup.metadata.setdefault("scenario_name", self.name)
        setup.metadata["scenario"] = self.as_data()
        return simulate(setup, progress)

    def run(self, progress: Callable[[float], None] | None = None) -> "Run":
        """Simulate this scenario and its companions, and check the claims."""
        others = self.companions()
        share = 1.0 / (1 + len(others))

        def part(k: int):
            if progress is None:
                return None
            return lambda fraction: progress(share * (k + fraction))

        result = self.simulate(part(0))
        companions = {name: sc.simulate(part(k + 1)) for k, (name, sc) in enumerate(others.items())}
        return Run(self, result, self.claims(result, companions), companions)


@dataclass
class Run:
    """A scenario's simulated Result with its checked claims."""

    scenario: Scenario
    result: Result
    claims: list[Claim]
    companions: dict[str, Result] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.holds for c in self.claims)

    def as_dict(self, artifacts: dict[str, str] | None = None) -> dict[str, Any]:
        """The ``--json`` object: scenario, metrics, claims, artifacts."""
        return {
            "scenario": self.scenario.name,
            "parameters": self.scenario.as_data(),
            "metrics": self.result.metrics(),
            "companions": {name: r.metrics() for name, r in self.companions.items()},
            "claims": [c.as_dict() for c in self.claims],
            "artifacts": dict(artifacts or {}),
        }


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
    from . import chiaverini, demos, ohkami, park_khatib, siciliano  # noqa: F401  (registers on import)

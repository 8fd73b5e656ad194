"""A user's specification: bounds on a run's force metrics, checked as claims.

A spec is what a practitioner demands of a force loop before deploying it, written as a
mapping from a metric to a bound::

    spec:
      force_overshoot: "< 0.10"        # fraction of the desired force
      settling_time_s: "< 0.5"         # from first contact, 2 % band
      steady_state_error_N: "< 0.2"    # |mean error| over the last 0.1 s
      peak_force_N: "< 25"

Each entry becomes a :class:`~forcecontrol.claims.Claim` on the metrics of
:func:`forcecontrol.analysis.metrics.standard_metrics`, reported and setting the exit code
as the papers' claims do. A bound is ``< x``, ``<= x``, ``> x``, ``>= x`` or a range
``a..b`` (quoted in YAML, where ``>`` and ``<`` would otherwise start other syntax); ``<``
and ``<=`` are the same test on measured floats (so are ``>`` and ``>=``).
A metric the run does not have (a force that never settles, a run that never touches) fails
its check, with the reason in the claim's value.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

from .claims import Claim
from .errors import ConfigError

#: the metrics a spec may bound: spec name → (key of standard_metrics, unit, what it is,
#: whether the bound applies to the absolute value)
SPEC_METRICS: dict[str, tuple[str, str, str, bool]] = {
    "force_overshoot": ("force_overshoot", "", "force overshoot, a fraction of the desired force", False),
    "settling_time_s": ("force_settling_time_s", "s", "force settling time (2 % band) from first contact", False),
    "steady_state_error_N": ("force_steady_state_error_N", "N", "|steady-state force error| (last 0.1 s)", True),
    "rms_error_N": ("force_rms_error_N", "N", "RMS force error in regulation, from the force's first entry into its 2 % band or past its target (a bounce after it counts)", False),
    "peak_force_N": ("peak_force_N", "N", "peak contact force", False),
    "final_force_N": ("force_final_N", "N", "contact force at the end of the run", False),
    "first_contact_s": ("first_contact_s", "s", "time of first contact", False),
    "chatter_amplitude_N": ("chatter_amplitude_N", "N", "largest force oscillation in the last 0.5 s of contact", False),
    "position_error_max_m": ("position_error_unconstrained_max_m", "m",
                             "largest position error along the free directions in contact", False),
}

def never_touched(metrics: Mapping[str, Any]) -> bool:
    """Whether ``metrics`` (standard_metrics') are a run that never touched its surface (its
    first contact None): then it has no force metric for a spec (its peak, final force and
    errors are free space's, and a peak of 0 N is below every upper bound)."""
    return "first_contact_s" in metrics and metrics["first_contact_s"] is None


#: the source named by a spec's claims
SOURCE = "user spec"

_BOUND = re.compile(r"^\s*(<=|>=|<|>)\s*(\S+)\s*$")
_RANGE = re.compile(r"^\s*(\S+?)\s*\.\.\s*(\S+)\s*$")


@dataclass(frozen=True)
class Bound:
    """One check: ``metric`` (a key of :data:`SPEC_METRICS`) ≤ ``upper`` and/or ≥ ``lower``."""

    metric: str
    lower: float | None = None
    upper: float | None = None
    #: the bound as the user wrote it (e.g. "< 0.10"), kept for reports
    written: str = ""

    def __post_init__(self) -> None:
        if self.lower is None and self.upper is None:
            raise ConfigError(f"spec.{self.metric}: expected a lower or an upper bound, got neither")

    def text(self) -> str:
        if self.written:
            return self.written
        if self.lower is not None and self.upper is not None:
            return f"{self.lower:g}..{self.upper:g}"
        return f"<= {self.upper:g}" if self.upper is not None else f">= {self.lower:g}"


def _number(text: str, field: str, given: Any) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ConfigError(f"{field}: expected a bound such as '< 0.1', '>= 5' or '9.8..10.2', got {given!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{field}: expected a finite bound, got {given!r}")
    return x


def parse_bound(metric: str, value: Any, field: str = "spec") -> Bound:
    """The :class:`Bound` of ``metric`` from its text (``"< 0.1"``, ``">= 5"``,
    ``"9.8..10.2"``); a bare number is refused (it does not say which side is good)."""
    where = f"{field}.{metric}"
    if metric not in SPEC_METRICS:
        raise ConfigError(f"{where}: unknown metric; expected one of {sorted(SPEC_METRICS)}")
    text = str(value)
    m = _BOUND.match(text)
    if m:
        op, x = m.group(1), _number(m.group(2), where, value)
        written = f"{op} {m.group(2)}"
        return Bound(metric, upper=x, written=written) if op.startswith("<") else Bound(metric, lower=x, written=written)
    m = _RANGE.match(text)
    if m:
        a, b = _number(m.group(1), where, value), _number(m.group(2), where, value)
        if not a <= b:
            raise ConfigError(f"{where}: expected a range low..high with low <= high, got {value!r}")
        return Bound(metric, lower=a, upper=b, written=f"{m.group(1)}..{m.group(2)}")
    raise ConfigError(f"{where}: expected a bound such as '< 0.1', '>= 5' or '9.8..10.2', got {value!r}")


@dataclass(frozen=True)
class Spec:
    """A user's checks on a run: a tuple of :class:`Bound`."""

    bounds: tuple[Bound, ...] = ()

    @classmethod
    def parse(cls, mapping: Mapping[str, Any] | None, field: str = "spec") -> "Spec":
        """A spec from ``{metric: bound text}`` (None or {} for none)."""
        if mapping is None:
            return cls()
        if not isinstance(mapping, Mapping):
            raise ConfigError(f"{field}: expected a mapping of metric: bound, got {mapping!r}")
        return cls(tuple(parse_bound(str(k), v, field) for k, v in mapping.items()))

    def as_data(self) -> dict[str, str]:
        return {b.metric: b.text() for b in self.bounds}

    def claims(self, metrics: Mapping[str, Any], label: str = "") -> list[Claim]:
        """One claim per bound on ``metrics`` (from standard_metrics); ``label`` (e.g. "at
        k = 1e5 N/m") is appended to each claim's name."""
        out = []
        untouched = never_touched(metrics)
        for b in self.bounds:
            key, unit, what, absolute = SPEC_METRICS[b.metric]
            name = f"spec: {b.metric} {b.text()}" + (f" ({label})" if label else "")
            measured = None if untouched else metrics.get(key)
            if measured is None:
                why = "the run never touched" if untouched else {
                    "force_settling_time_s": "the force never settled in its band"}.get(key, "no contact, or no desired force")
                out.append(Claim.check(name, False, {"missing": f"the run has no {key}: {why}"},
                                       f"{what} {b.text()}", source=SOURCE))
                continue
            m = abs(float(measured)) if absolute else float(measured)
            lo, hi = b.lower, b.upper
            if lo is not None and hi is not None:
                out.append(Claim.all_of(name, [
                    Claim.at_least("low", m, lo, unit=unit, what=what, source=SOURCE),
                    Claim.at_most("high", m, hi, unit=unit, what=what, source=SOURCE)], source=SOURCE))
            elif hi is not None:
                out.append(Claim.at_most(name, m, hi, unit=unit, what=what, source=SOURCE))
            elif lo is not None:
                out.append(Claim.at_least(name, m, lo, unit=unit, what=what, source=SOURCE))
        return out


__all__ = ["Bound", "SPEC_METRICS", "Spec", "never_touched", "parse_bound"]

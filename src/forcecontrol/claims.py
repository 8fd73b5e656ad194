"""Claims: a paper's statement (or a user's spec) measured on a run.

A claim has one of three statuses:

``reproduced``
    the measured value meets the statement, as the statement is made;
``fails``
    it does not, and nothing documents why (a bug until shown otherwise);
``deviates``
    it does not, and a registered, documented reason says why (the paper's statement,
    what is measured, and the evidence). A deviation is a result, not a failure: a run
    whose only non-reproductions are deviations passes.

A claim checks itself: the constructors (:meth:`Claim.within`, :meth:`Claim.at_most`,
:meth:`Claim.at_least`, :meth:`Claim.ratio_at_least`, :meth:`Claim.increasing`,
:meth:`Claim.all_of`, :meth:`Claim.deviation`) compute the status and write the
``expected`` text from the same numbers, so that the text cannot drift from the test.
Thresholds are constants of the claim (module constants beside the claim, each with its
origin), never fields of a scenario that ``--set`` could loosen; a run of a scenario with
overrides marks its claims ``overridden``.

A witness (:class:`Witness`) is a named perturbation of a scenario under which the physics
says a claim must fail (or, for a deviation, a condition under which the documented reason
says the paper's statement is restored). The tests run every witness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

REPRODUCED = "reproduced"
FAILS = "fails"
DEVIATES = "deviates"
STATUSES = (REPRODUCED, FAILS, DEVIATES)


def fmt(x: Any, digits: int = 4) -> Any:
    """A number (or nested list/dict of numbers) rounded to ``digits`` significant digits,
    for the value a claim reports; booleans, strings and None unchanged."""
    if isinstance(x, (bool, np.bool_)) or x is None or isinstance(x, str):
        return bool(x) if isinstance(x, np.bool_) else x
    if isinstance(x, Mapping):
        return {k: fmt(v, digits) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return fmt(x.tolist(), digits)
    if isinstance(x, (list, tuple)):
        return [fmt(v, digits) for v in x]
    if isinstance(x, (int, np.integer)):
        return int(x)
    v = float(x)
    if v != v:
        return None
    if not math.isfinite(v) or v == 0.0:
        return v
    return float(f"{v:.{digits}g}")


def _num(x: float) -> str:
    """A threshold as text: 3 significant digits, no trailing noise."""
    return f"{float(x):.3g}"


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


@dataclass(frozen=True)
class Claim:
    """One statement measured on a run.

    ``value`` is what was measured (a number or a small dict, JSON-ready); ``expected`` the
    statement's test, written by the constructor from the threshold it used; ``source`` the
    paper, equation or figure (or ``"spec"``); ``reason`` (deviations only) the paper's
    statement, what is measured and why they differ, with ``evidence`` naming where the
    derivation or measurement is documented; ``overridden`` marks a claim measured on a
    scenario whose fields were overridden (not the scenario's own condition)."""

    name: str
    status: str
    value: Any
    expected: str
    source: str
    reason: str | None = None
    evidence: str | None = None
    overridden: bool = False

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"claim status: expected one of {STATUSES}, got {self.status!r}")
        if self.status == DEVIATES and not self.reason:
            raise ValueError(f"claim {self.name!r}: a deviation needs its reason")

    # --- status -------------------------------------------------------------------------
    @property
    def holds(self) -> bool:
        """True when the statement is reproduced."""
        return self.status == REPRODUCED

    @property
    def failed(self) -> bool:
        """True when the statement is neither reproduced nor a documented deviation."""
        return self.status == FAILS

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "status": self.status,
            "holds": self.holds,
            "value": self.value,
            "expected": self.expected,
            "source": self.source,
            "reason": self.reason,
            "evidence": self.evidence,
            "overridden": self.overridden,
        }

    # --- constructors -------------------------------------------------------------------
    @staticmethod
    def _status(ok: bool) -> str:
        return REPRODUCED if bool(ok) else FAILS

    @classmethod
    def check(cls, name: str, ok: bool, value: Any, expected: str, *, source: str) -> "Claim":
        """A claim from a predicate computed by the caller. Prefer the specific constructors;
        use this where the test is not a comparison of numbers (e.g. a stability verdict),
        and write ``expected`` from the same constants the predicate uses."""
        return cls(name, cls._status(ok), value, expected, source)

    @classmethod
    def within(cls, name: str, measured: Any, predicted: Any, *, source: str, rtol: float = 0.0, atol: float = 0.0,
               unit: str = "", of: str | None = None, details: Mapping[str, Any] | None = None) -> "Claim":
        """Holds when |measured − predicted| ≤ atol + rtol |predicted| (2-norms for vectors).

        ``of`` names the predicted quantity in the text ("the impedance prediction");
        ``details`` adds measured context to the value."""
        if rtol < 0 or atol < 0 or (rtol == 0 and atol == 0):
            raise ValueError(f"claim {name!r}: expected rtol >= 0 and atol >= 0, not both zero; got {rtol}, {atol}")
        m, p = np.asarray(measured, dtype=float), np.asarray(predicted, dtype=float)
        err = float(np.linalg.norm(m - p))
        scale = float(np.linalg.norm(p))
        tol = atol + rtol * scale
        ok = bool(np.all(np.isfinite(m))) and err <= tol
        parts = []
        if rtol:
            parts.append(f"{rtol * 100:.3g} %")
        if atol:
            parts.append(f"{_num(atol)}{_unit(unit)}")
        what = of if of is not None else f"{fmt(p.tolist())}{_unit(unit)}"
        expected = f"within {' + '.join(parts)} of {what}"
        value = {"measured": fmt(m.tolist()), "predicted": fmt(p.tolist()), "error": fmt(err)}
        if scale > 0:
            value["relative_error"] = fmt(err / scale)
        if details:
            value.update(fmt(dict(details)))
        return cls(name, cls._status(ok), value, expected, source)

    @classmethod
    def at_most(cls, name: str, measured: float, bound: float, *, source: str, unit: str = "",
                what: str = "", details: Mapping[str, Any] | None = None) -> "Claim":
        """Holds when measured ≤ bound."""
        m = float(measured)
        ok = math.isfinite(m) and m <= bound
        expected = f"{what + ' ' if what else ''}at most {_num(bound)}{_unit(unit)}"
        return cls(name, cls._status(ok), _value(m, details), expected, source)

    @classmethod
    def at_least(cls, name: str, measured: float, bound: float, *, source: str, unit: str = "",
                 what: str = "", details: Mapping[str, Any] | None = None) -> "Claim":
        """Holds when measured ≥ bound."""
        m = float(measured)
        ok = math.isfinite(m) and m >= bound
        expected = f"{what + ' ' if what else ''}at least {_num(bound)}{_unit(unit)}"
        return cls(name, cls._status(ok), _value(m, details), expected, source)

    @classmethod
    def ratio_at_least(cls, name: str, a: float, b: float, *, ratio: float, source: str,
                       labels: tuple[str, str] = ("a", "b"), details: Mapping[str, Any] | None = None) -> "Claim":
        """Holds when a / b ≥ ratio (b > 0)."""
        a, b = float(a), float(b)
        r = a / b if b > 0 else math.inf if a > 0 else math.nan
        ok = b > 0 and math.isfinite(r) and r >= ratio
        value = {labels[0]: fmt(a), labels[1]: fmt(b), "ratio": fmt(r)}
        if details:
            value.update(fmt(dict(details)))
        return cls(name, cls._status(ok), value, f"{labels[0]} / {labels[1]} at least {_num(ratio)}", source)

    @classmethod
    def increasing(cls, name: str, values: Sequence[float], *, source: str, what: str = "the values",
                   min_step: float = 0.0, details: Mapping[str, Any] | None = None) -> "Claim":
        """Holds when each value exceeds the one before by more than ``min_step``."""
        v = [float(x) for x in values]
        steps = np.diff(v)
        ok = len(v) >= 2 and bool(np.all(np.isfinite(v))) and bool(np.all(steps > min_step))
        value: dict[str, Any] = {"values": fmt(v)}
        if details:
            value.update(fmt(dict(details)))
        step = f" by more than {_num(min_step)} each" if min_step else ""
        return cls(name, cls._status(ok), value, f"{what} increasing strictly{step}", source)

    @classmethod
    def all_of(cls, name: str, parts: Iterable["Claim"], *, source: str) -> "Claim":
        """One claim made of several checks: holds when every part holds."""
        parts = list(parts)
        if not parts:
            raise ValueError(f"claim {name!r}: all_of needs at least one part")
        ok = all(p.holds for p in parts)
        value = {p.name: p.value for p in parts}
        expected = "; ".join(f"{p.name}: {p.expected}" for p in parts)
        return cls(name, cls._status(ok), value, expected, source)

    @classmethod
    def deviation(cls, paper: "Claim", *, reason: str, evidence: str) -> "Claim":
        """The paper's statement, measured as the paper states it (``paper``, a claim built
        with the constructors above), registered as a documented deviation.

        If the statement is not reproduced, the status is ``deviates`` and ``reason`` (the
        paper's statement, what we measure, why) is reported with ``evidence`` (where the
        derivation or the measured sweep is documented). If it is reproduced after all, the
        claim is ``reproduced`` and the registered reason is kept in its value's
        ``registered_deviation``, so that a stale deviation is seen."""
        if paper.status == REPRODUCED:
            value = paper.value if isinstance(paper.value, dict) else {"measured": paper.value}
            return replace(paper, value={**value, "registered_deviation": "reproduced after all: " + reason})
        return replace(paper, status=DEVIATES, reason=reason, evidence=evidence)


def _value(m: float, details: Mapping[str, Any] | None) -> Any:
    if not details:
        return fmt(m)
    return {"measured": fmt(m), **fmt(dict(details))}


@dataclass(frozen=True)
class Witness:
    """A perturbation of a scenario under which the physics says ``claim`` must come out with
    status ``expect`` (``"fails"`` for an ordinary claim; for a deviation, ``"reproduced"``
    under the condition its reason names).

    ``overrides`` are dotted-path overrides (as ``--set``) that make the perturbation, and
    may also shorten the run; ``why`` says in a sentence why the claim must then fail."""

    claim: str
    overrides: Mapping[str, Any]
    why: str
    expect: str = FAILS

    def __post_init__(self) -> None:
        if self.expect not in STATUSES:
            raise ValueError(f"witness of {self.claim!r}: expect must be one of {STATUSES}, got {self.expect!r}")
        if not self.why:
            raise ValueError(f"witness of {self.claim!r}: say why the claim must fail")


def summarise(claims: Iterable[Claim]) -> dict[str, int]:
    """Counts per status: {"reproduced": n, "deviates": n, "fails": n}."""
    counts = {REPRODUCED: 0, DEVIATES: 0, FAILS: 0}
    for c in claims:
        counts[c.status] += 1
    return counts


def summary_text(counts: Mapping[str, int]) -> str:
    """"61 reproduced, 5 deviate (documented), 0 fail"."""
    return (f"{counts.get(REPRODUCED, 0)} reproduced, {counts.get(DEVIATES, 0)} deviate (documented), "
            f"{counts.get(FAILS, 0)} fail")

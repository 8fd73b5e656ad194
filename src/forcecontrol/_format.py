"""Numbers and values as text for a reader: the HTML report, the terminal, descriptions.

Floats are written to :data:`SIGNIFICANT_DIGITS` significant digits with a short exponent
(``1.106e-5``, ``1e5``), never as the 16 digits of their binary value; whole numbers as they
are; lists and dicts element by element. JSON output keeps the full values (:mod:`._io`).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

#: significant digits of a float written for a reader
SIGNIFICANT_DIGITS = 4

#: unit of a metric, by the ending of its name (analysis.metrics names its metrics so)
_UNIT_SUFFIXES = (("_m_per_s", "m/s"), ("_rad_per_s", "rad/s"), ("_Nm", "N m"), ("_Hz", "Hz"), ("_N", "N"),
                  ("_s", "s"), ("_m", "m"), ("_rad", "rad"), ("_deg", "deg"), ("_dB", "dB"))
#: metrics that are a fraction of a reference, and what of
_FRACTIONS = {"force_overshoot": "of the desired force"}

_SI_PREFIXES = {-12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}


def number_text(x: Any, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A number for a reader: a whole number as it is, a float to ``digits`` significant
    digits (``0.2909``, ``1.106e-5``, ``1e5``), ∞ and NaN by name."""
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    v = float(x)
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    text = f"{v:.{digits}g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent)}"
    return text


def value_text(x: Any, digits: int = SIGNIFICANT_DIGITS) -> str:
    """Any plain value for a reader: numbers by :func:`number_text`, a list as
    ``[a, b, c]``, a dict as ``key: value, key: value`` (nested dicts in braces), None as
    ``—`` (not defined), a string as it is."""
    return _value(x, digits, top=True)


def _value(x: Any, digits: int, top: bool) -> str:
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if isinstance(x, (bool, int, float, np.bool_, np.integer, np.floating)):
        return number_text(x, digits)
    if isinstance(x, np.ndarray):
        return _value(x.tolist(), digits, top)
    if isinstance(x, Mapping):
        inner = ", ".join(f"{k}: {_value(v, digits, False)}" for k, v in x.items())
        return inner if top else "{" + inner + "}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v, digits, False) for v in x) + "]"
    return str(x)


def si_text(x: float, unit: str, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A quantity with an SI prefix on its unit: ``si_text(1e5, "N/m")`` → ``100 kN/m``,
    ``si_text(0.002, "s")`` → ``2 ms``."""
    v = float(x)
    if v == 0.0 or not math.isfinite(v):
        return f"{number_text(v, digits)} {unit}"
    exponent = 3 * math.floor(math.log10(abs(v)) / 3)
    exponent = min(max(exponent, min(_SI_PREFIXES)), max(_SI_PREFIXES))
    mantissa = float(f"{v / 10.0 ** exponent:.{digits}g}")
    if abs(mantissa) >= 1000.0 and exponent + 3 in _SI_PREFIXES:  # 999.99 k rounded up to 1000 k
        mantissa, exponent = mantissa / 1000.0, exponent + 3
    return f"{number_text(mantissa, digits)} {_SI_PREFIXES[exponent]}{unit}"


def metric_unit(name: str) -> str:
    """The unit of a metric named by analysis.metrics' convention (``force_final_N`` → N,
    ``force_settling_time_s`` → s), ``""`` when its name gives none."""
    if name in _FRACTIONS:
        return "% " + _FRACTIONS[name]
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def metric_text(name: str, value: Any, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A metric's value in its unit (a fraction in per cent)."""
    if name in _FRACTIONS and isinstance(value, (int, float)) and not isinstance(value, bool):
        return number_text(100.0 * float(value), digits)
    return value_text(value, digits)


def flatten(data: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted path, value) of every leaf of nested dicts, in order; lists are leaves (the
    overrides address them whole)."""
    if isinstance(data, Mapping) and data:
        out: list[tuple[str, Any]] = []
        for key, value in data.items():
            out += flatten(value, f"{prefix}.{key}" if prefix else str(key))
        return out
    return [(prefix, data)]


class Missing:
    """The value at a path the data do not have."""

    def __repr__(self) -> str:
        return "(absent)"


MISSING = Missing()


def lookup(data: Any, path: str) -> Any:
    """The value at the dotted ``path`` of nested dicts, :data:`MISSING` where there is none."""
    node = data
    for key in path.split(".") if path else []:
        if not isinstance(node, Mapping) or key not in node:
            return MISSING
        node = node[key]
    return node

"""The gain table of a controller: every constructor keyword with its unit and meaning.

Each controller class declares ``GAINS``, a mapping keyword → :class:`Gain`; the table of a
class is the merge of its own and its bases' (:func:`gain_table`, the subclass's entry
winning), so that the task-space base class documents ``task_rows``, ``damping``, the
null-space gains, ... once for every task-space controller. The table is the one source of
the units: registration appends it to the class docstring as a "Gains" section
(:func:`gains_section`), ``forcecontrol list --json`` lists it, and ``docs/controllers.md``
is checked against it by a test.

Units are those of the law as coded. ``1`` is a dimensionless number, ``—`` a choice or an
object (no unit). A gain whose unit depends on a mode (direct force control's static or
dynamic compensation) gives one unit per mode. With the quaternion orientation error
``ε = sin(θ/2) k`` (Siciliano & Villani 2000, eq. 22, the vector part of the error
quaternion, not an angle) a rotational stiffness K multiplying ε gives the moment K ε ≈
(K/2) θ for a small rotation θ about k: its small-angle stiffness is K/2 per radian. The
compliant frame's quaternion impedance (eq. 57, K'_o = 2 Eᵀ K_o) restores the factor, so
there K_o is N m/rad at small angles.

This module also holds the physical tuning parameters' conversions: a damping ratio into
a damping gain (:func:`damping_from_ratio`), with the rule that a gain and the parameter
that sets it are never both given (:func:`gain_or_parameter`).
"""

from __future__ import annotations

import inspect
import textwrap
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .._validation import gain_matrix, positive
from ..errors import ConfigError

#: constructor keywords that are plumbing, not gains: the model, the controlled frame(s),
#: the names of the sensors read (listed here, and only here, by the gain-table test)
PLUMBING = ("model", "frame", "sensor", "sensors", "accelerometer")

#: the forms a matrix gain may take
MAT3 = "scalar, (3,) diagonal or SPD (3, 3)"
MATN = "scalar, (n,) diagonal or SPD (n, n) in joint space"
MATROWS = "scalar, (3,) diagonal or SPD (3, 3), restricted to the task rows"
SCALAR = "scalar"

#: the reported default of a keyword without one
REQUIRED = "required"


@dataclass(frozen=True)
class Gain:
    """One constructor keyword of a controller.

    unit: the SI unit of the value as the law uses it ("1": dimensionless; "—": a choice or
        an object); with ``modes``, a summary of the per-mode units.
    meaning: what the value is, in the law's symbols, with the equation.
    form: the shapes accepted (``MAT3``, ``MATN``, ``SCALAR``, ...); "" for a non-numeric option.
    modes: mode → unit where the unit depends on a mode of the controller.
    fallback: the value used when the keyword is left None (the signature's default is then
        None because a physical parameter may set it instead); reported as the default.
    sets: for a physical parameter, the gains it computes (never given together with it).
    """

    unit: str
    meaning: str
    form: str = ""
    modes: Mapping[str, str] | None = None
    fallback: Any = None
    sets: tuple[str, ...] = field(default=())

    @classmethod
    def by_mode(cls, modes: Mapping[str, str], meaning: str, **kw: Any) -> "Gain":
        """A gain whose unit depends on the controller's mode (mode → unit)."""
        unit = "; ".join(f"{m}: {u}" for m, u in modes.items())
        return cls(unit, meaning, modes=dict(modes), **kw)


def constructor_keywords(cls: type) -> dict[str, inspect.Parameter]:
    """The keyword parameters of ``cls.__init__`` and, through ``**task``, of its bases'
    (in the order the constructors list them, the subclass's first)."""
    out: dict[str, inspect.Parameter] = {}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        params = list(inspect.signature(init).parameters.values())[1:]  # not self
        for p in params:
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name not in out:
                out[p.name] = p
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return out


def gain_table(cls: type) -> dict[str, Gain]:
    """keyword → :class:`Gain` of a controller class: the ``GAINS`` of its bases then its
    own, a subclass's entry replacing its base's; keywords the constructor does not take
    (an entry of a base that the subclass fixes) are left out. In constructor order."""
    merged: dict[str, Gain] = {}
    for klass in reversed(cls.__mro__):
        merged.update(klass.__dict__.get("GAINS", {}))
    keywords = constructor_keywords(cls)
    return {name: merged[name] for name in keywords if name in merged}


def default_of(cls: type, name: str) -> Any:
    """The default of keyword ``name``: the constructor's, the entry's fallback where the
    constructor's is None, or :data:`REQUIRED`."""
    p = constructor_keywords(cls)[name]
    if p.default is inspect.Parameter.empty:
        return REQUIRED
    if p.default is None:
        table = gain_table(cls)
        entry = table.get(name)
        if entry is not None and entry.fallback is not None:
            return entry.fallback
        setters = [param for param, e in table.items() if name in e.sets]
        if setters:
            return f"{REQUIRED} unless {' or '.join(setters)}"
    return p.default


def _json_safe(value: Any) -> Any:
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_json_safe(v) for v in np.asarray(value, dtype=object).tolist()]
    return repr(value)


def gain_rows(cls: type) -> list[dict[str, Any]]:
    """The table as JSON-safe rows {name, unit, meaning, default, form[, modes][, sets]}."""
    rows = []
    for name, g in gain_table(cls).items():
        row: dict[str, Any] = {"name": name, "unit": g.unit, "meaning": g.meaning,
                               "default": _json_safe(default_of(cls, name)), "form": g.form}
        if g.modes:
            row["modes"] = dict(g.modes)
        if g.sets:
            row["sets"] = list(g.sets)
        rows.append(row)
    return rows


def gains_section(cls: type) -> str:
    """The "Gains" section of the class docstring, generated from the table."""
    lines = ["Gains", "-----"]
    for row in gain_rows(cls):
        default = row["default"]
        shown = default if isinstance(default, str) and default.startswith(REQUIRED) else f"default {default!r}"
        form = f"; {row['form']}" if row["form"] else ""
        lines.append(f"{row['name']} [{row['unit']}] ({shown}{form})")
        lines.append(textwrap.fill(row["meaning"], 92, initial_indent="    ", subsequent_indent="    "))
    return "\n".join(lines)


def document_gains(cls: type) -> None:
    """Append the generated Gains section to ``cls.__doc__`` (once)."""
    doc = inspect.cleandoc(cls.__dict__.get("__doc__") or "")
    if "\nGains\n-----\n" in doc:
        return
    cls.__doc__ = f"{doc}\n\n{gains_section(cls)}\n"


class YieldingGain(float):
    """A gain's value that yields to a physical parameter set later: a task's gains
    (``forcecontrol.task.gains_class``) hold their defaults and the task file's values as
    YieldingGain, so that ``--set controller.gains.damping_ratio_p=0.9`` drops the K_Dp of the
    defaults or of the file instead of clashing with it. Behaves as the float it holds; an
    override's value is never one."""

    __slots__ = ()


def catalogue_markdown() -> str:
    """``docs/controllers.md``: every registered controller's gain table, generated from the
    tables (a test checks the page against this)."""
    from .base import registered_controllers

    out = [
        "# Controllers and their gains",
        "",
        "Generated from each controller's gain table (`GAINS`, `forcecontrol/control/gains.py`): the",
        "same table gives the \"Gains\" section of each class docstring and `forcecontrol list --json`",
        "(`forcecontrol list CONTROLLER` prints one). A test fails when this page is stale; regenerate",
        "it with `python -c \"from forcecontrol.control.gains import catalogue_markdown as m; print(m(), end='')\"",
        "> docs/controllers.md`.",
        "",
        "Units are SI, those of the law as coded: `1` is a dimensionless number, `—` a choice or an",
        "object. Where the unit depends on a mode (direct force control's static or dynamic",
        "compensation) each mode's unit is given. A rotational stiffness that multiplies the",
        "quaternion error ε = sin(θ/2) k (S&V 2000, eq. 22) acts as half its value per radian at",
        "small angles; the compliant frame's quaternion impedance (eq. 57) restores the factor.",
        "The null-space posture gains are joint accelerations [1/s², 1/s], not torques.",
        "",
        "Physical tuning parameters (a damping ratio, a force-loop bandwidth or crossover) set the",
        "gains listed in their \"sets\" column; a gain and the parameter that sets it are never both",
        "given (a ConfigError names both). The closed forms and their assumptions are in each",
        "class docstring.",
        "",
        "Not gains (plumbing, not listed): " + ", ".join(f"`{p}`" for p in PLUMBING) + ".",
    ]
    for name, cls in registered_controllers().items():
        summary = getattr(cls, "summary", "") or name
        out += ["", f"## {name}", "", f"{summary}. Module `{cls.__module__}`.", "",
                "| keyword | unit | default | meaning | sets |", "|---|---|---|---|---|"]
        for row in gain_rows(cls):
            cells = [f"`{row['name']}`", row["unit"], f"`{row['default']!r}`" if not isinstance(row["default"], str)
                     or not row["default"].startswith(REQUIRED) else row["default"],
                     row["meaning"] + (f" ({row['form']})" if row["form"] else ""), ", ".join(row.get("sets", []))]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(out) + "\n"


# -- physical parameters -------------------------------------------------------------------
def _sym_sqrt(A: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def damping_from_ratio(M: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """The damping D that gives every mode of ``M ë + D ė + K e = 0`` the damping ratio ζ.

    With L = M^½ (symmetric) and z = L e the loop is ``z̈ + L⁻¹ D L⁻¹ ż + A z = 0``,
    A = L⁻¹ K L⁻¹; ``L⁻¹ D L⁻¹ = 2 ζ A^½`` commutes with A, so that each eigenvector of A,
    of eigenvalue ω², is a mode ``z̈ + 2 ζ ω ż + ω² z = 0``:

        D = 2 ζ M^½ (M^-½ K M^-½)^½ M^½,

    which is ``2 ζ √(m k)`` per row for diagonal M and K (and ``2 ζ √k`` for M = I).
    M, K: (k, k) SPD; ζ > 0.
    """
    L = _sym_sqrt(M)
    L_inv = np.linalg.inv(L)
    D = 2.0 * zeta * L @ _sym_sqrt(L_inv @ K @ L_inv) @ L
    return 0.5 * (D + D.T)


def gain_or_parameter(gain: Any, gain_name: str, parameter: Any, parameter_name: str) -> None:
    """A ConfigError naming both when a gain and the physical parameter that sets it are
    both given (not None)."""
    if gain is not None and parameter is not None:
        raise ConfigError(
            f"{gain_name}, {parameter_name}: give the gain {gain_name} or the physical parameter "
            f"{parameter_name} that sets it, not both (got {gain_name}={gain!r}, {parameter_name}={parameter!r})"
        )


def ratio_damping_matrix(D: Any, D_name: str, zeta: Any, zeta_name: str, M: np.ndarray, K: np.ndarray,
                         size: int, fallback: Any = None) -> np.ndarray:
    """The (size, size) damping gain: D as given, or :func:`damping_from_ratio` of M, K and
    ζ, or ``fallback`` when neither is given (a ConfigError naming both when there is none,
    or when both are given)."""
    gain_or_parameter(D, D_name, zeta, zeta_name)
    if zeta is not None:
        return damping_from_ratio(M, K, positive(zeta, zeta_name))
    if D is None:
        if fallback is None:
            raise ConfigError(f"{D_name}: expected a damping gain, or the damping ratio {zeta_name}, got neither")
        D = fallback
    return gain_matrix(D, size, D_name)


__all__ = ["Gain", "YieldingGain", "PLUMBING", "REQUIRED", "constructor_keywords", "damping_from_ratio", "gain_or_parameter",
           "gain_rows", "gain_table", "gains_section", "ratio_damping_matrix"]


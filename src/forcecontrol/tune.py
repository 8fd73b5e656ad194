"""Tuning: a sweep of a task (or a scenario) over a grid of gains, ranked by a spec.

``forcecontrol tune TASK --grid PATH=a:b:n --spec METRIC=BOUND`` runs the task at every
point of the grid (:mod:`forcecontrol.sweep`), checks each point against the spec
(:mod:`forcecontrol.spec`: the task's own ``spec:`` section, each ``--spec`` adding or
replacing one bound) and ranks the points.

The normalised margin of a measured value m to one bound (``BOUND`` in
:data:`~forcecontrol.spec.SPEC_METRICS`' units, m taken as |m| where the spec bounds the
absolute value) is

- an upper bound u:  (u − m) / s(u),
- a lower bound l:   (m − l) / s(l),   with s(x) = |x|, or 1 (the metric's unit) where x = 0,
- a range a..b:      min(m − a, b − m) / ((b − a)/2)   (s(a) where a = b),

so it is positive inside the bound, 0 on it and negative outside, in fractions of the bound
(of the half-width for a range), and it grows as the metric moves in its good direction:
down for an upper bound, up for a lower one, toward the centre for a range. A metric the
run lacks (a force that never settles, a run that never touches), or a non-finite one, has
margin −∞. For a task with a stiffness range (``contact.stiffness: [low, high]``) each
bound's margin is the smallest over the runs (the geometric mean and both ends), so a point
meets the spec only if it does at every stiffness, as the task's claims demand.

Ranking (:func:`rank_points`), best first:

1. the points that meet every bound, by their **score**, the smallest normalised margin to
   any bound (maximin: the point that stays farthest inside its tightest bound; higher is
   better, and the score never falls as any metric moves in its good direction);
2. then the points that fail, by the number of bounds failed (fewer first), then by the
   size of the worst violation (the largest −margin; smaller first);
3. then the points that raised or stopped early (a safety stop, a divergence), with their
   error.

Ties keep the point order (the last axis varies fastest). ``forcecontrol tune`` exits 0 if
at least one point meets the spec, 1 if none does, 2 on bad input.

The best point's gains are given as a YAML snippet to paste into the task file (each
section touched by the grid, whole, with the fields that differ from their defaults) and its
loop margins where the scenario has a linear model of its loops
(:meth:`~forcecontrol.scenarios.base.Scenario.linear_models`,
:func:`~forcecontrol.analysis.linear_models.loop_margins`): gain and phase margins, and,
where the open loop L is proportional to the environment's stiffness k (checked: L at 2k is
2L at k), the stiffness range the loop stays stable in, [g_low k, g k] for the gain margin g
and the gain reduction margin g_low.
"""

from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .errors import ConfigError
from .spec import SPEC_METRICS, Bound, Spec, never_touched, parse_bound
from .sweep import Axis, SweepRow, build_axes, grid_points, load_scenario, run_sweep, stop_error, validate_points

#: ranking tiers
MEETS, FAILS, ERROR = "meets", "fails", "error"

#: field paths tried, in order, as the environment stiffness [N/m] of a scenario's loops
STIFFNESS_FIELDS = ("contact.stiffness", "wall_stiffness", "surface.stiffness")

#: the label of the task's own run among its per-stiffness runs
MAIN_RUN = "run"


def _scale(x: float) -> float:
    return abs(x) if x != 0.0 else 1.0


def measured_value(bound: Bound, metrics: Mapping[str, Any]) -> float | None:
    """The value of ``bound``'s metric in ``metrics`` (standard_metrics' keys), absolute
    where the spec bounds the absolute value; None if the run has none, and for every metric
    of a run that never touched (:func:`~forcecontrol.spec.never_touched`: as the spec's
    claims read it)."""
    if never_touched(metrics):
        return None
    key, _, _, absolute = SPEC_METRICS[bound.metric]
    m = metrics.get(key)
    if m is None or isinstance(m, bool):
        return None
    m = float(m)
    return abs(m) if absolute else m


def normalised_margin(bound: Bound, measured: float | None) -> float:
    """The normalised margin of ``measured`` to ``bound`` (module docstring): > 0 inside,
    0 on the bound, < 0 outside, −∞ for a missing or non-finite value."""
    if measured is None or not math.isfinite(measured):
        return -math.inf
    lo, hi, m = bound.lower, bound.upper, float(measured)
    if lo is not None and hi is not None:
        half = 0.5 * (hi - lo)
        return min(m - lo, hi - m) / (half if half > 0.0 else _scale(lo))
    if hi is not None:
        return (hi - m) / _scale(hi)
    low = float(lo) if lo is not None else -math.inf  # Bound refuses neither
    return (m - low) / _scale(low)


@dataclass(frozen=True)
class BoundCheck:
    """One bound at one point: the measured value (at the run where the margin is
    smallest, ``run``), whether the bound holds (the spec's own claim) and the normalised
    margin."""

    metric: str
    bound: str
    measured: float | None
    holds: bool
    margin: float
    run: str = MAIN_RUN

    def as_dict(self) -> dict[str, Any]:
        return {"metric": self.metric, "bound": self.bound, "measured": self.measured, "holds": self.holds,
                "margin": self.margin if math.isfinite(self.margin) else None, "run": self.run}


@dataclass(frozen=True)
class RankedPoint:
    """A point of the tuning, checked: ``status`` (:data:`MEETS`, :data:`FAILS` or
    :data:`ERROR`), its checks (one per bound, in the spec's order), ``score`` (the smallest
    margin; None for an error), the number of bounds failed and the worst violation (the
    largest −margin, 0 if none fails), and ``rank`` (1 = best)."""

    row: SweepRow
    status: str
    checks: tuple[BoundCheck, ...]
    score: float | None
    failed: int
    worst_violation: float
    rank: int = 0

    @property
    def index(self) -> int:
        return self.row.index

    @property
    def overrides(self) -> dict[str, Any]:
        return self.row.overrides

    def as_dict(self) -> dict[str, Any]:
        def num(x: float | None) -> float | None:
            return x if x is not None and math.isfinite(x) else None

        return {"rank": self.rank, "index": self.index, "overrides": dict(self.overrides), "status": self.status,
                "meets_spec": self.status == MEETS, "score": num(self.score), "bounds_failed": self.failed,
                "worst_violation": num(self.worst_violation) if self.status == FAILS else None,
                "checks": [c.as_dict() for c in self.checks], "error": self.row.error,
                "metrics": dict(self.row.metrics)}


@dataclass
class TuneRow(SweepRow):
    """A sweep row that also keeps the metrics of a task's other runs (a stiffness range's
    ends): run label → metrics."""

    runs: dict[str, dict[str, Any]] = field(default_factory=dict)


def _runs(row: SweepRow) -> dict[str, Mapping[str, Any]]:
    return {MAIN_RUN: row.metrics, **getattr(row, "runs", {})}


def check_point(row: SweepRow, spec: Spec) -> RankedPoint:
    """``row`` checked against ``spec`` (unranked)."""
    if row.error is not None:
        return RankedPoint(row, ERROR, (), None, len(spec.bounds), math.inf)
    checks = []
    for b in spec.bounds:
        per_run = []
        for label, metrics in _runs(row).items():
            m = measured_value(b, metrics)
            (claim,) = Spec((b,)).claims(metrics)  # holds as `forcecontrol run` would judge it
            per_run.append((normalised_margin(b, m), claim.holds, m, label))
        margin, _, m, label = min(per_run, key=lambda x: x[0])
        checks.append(BoundCheck(b.metric, b.text(), m, all(h for _, h, _, _ in per_run), margin, label))
    failed = sum(not c.holds for c in checks)
    score = min((c.margin for c in checks), default=math.inf)
    worst = max((-c.margin for c in checks if not c.holds), default=0.0)
    return RankedPoint(row, MEETS if failed == 0 else FAILS, tuple(checks), score, failed, worst)


def _order(p: RankedPoint) -> tuple:
    if p.status == MEETS:
        return (0, -(p.score if p.score is not None else -math.inf), 0.0, p.index)
    if p.status == FAILS:
        return (1, p.failed, p.worst_violation, p.index)
    return (2, 0, 0.0, p.index)


def rank_points(rows: Sequence[SweepRow], spec: Spec) -> list[RankedPoint]:
    """The rows checked against ``spec`` and ranked (module docstring), best first, each
    with its rank (1 = best)."""
    if not spec.bounds:
        raise ConfigError("tune: a spec is needed to rank the points; give one in the task file's spec: section "
                          "or with --spec METRIC=BOUND (e.g. --spec settling_time_s='< 0.5')")
    checked = sorted((check_point(r, spec) for r in rows), key=_order)
    return [dataclasses.replace(p, rank=k) for k, p in enumerate(checked, 1)]


def parse_spec_option(text: str) -> Bound:
    """``"METRIC=BOUND"`` (``--spec force_overshoot='< 0.1'``) → its :class:`Bound`."""
    if "=" not in text:
        raise ConfigError(f"--spec: expected METRIC=BOUND, e.g. settling_time_s='< 0.5', got {text!r}")
    metric, bound = (s.strip() for s in text.split("=", 1))
    try:
        return parse_bound(metric, bound, "--spec")
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("--spec.", "--spec ", 1)) from None


def tune_spec(scenario: Any, options: Sequence[str] = ()) -> Spec:
    """The spec of a tuning: the scenario's own (a task's ``spec:`` section; none for a
    paper's scenario), each ``--spec METRIC=BOUND`` of ``options`` replacing the bound of
    its metric in place or, if the spec has none, added at the end."""
    own = getattr(scenario, "parsed_spec", None)
    bounds: list[Bound] = list(own.bounds) if isinstance(own, Spec) else []
    for text in options:
        b = parse_spec_option(text)
        at = [k for k, old in enumerate(bounds) if old.metric == b.metric]
        if at:
            bounds[at[0]] = b
        else:
            bounds.append(b)
    if not bounds:
        name = getattr(scenario, "name", "the scenario")
        raise ConfigError(f"tune {name}: a spec is needed to rank the points; it has no spec: section, so give one "
                          f"with --spec METRIC=BOUND (e.g. --spec settling_time_s='< 0.5'; metrics: "
                          f"{sorted(SPEC_METRICS)})")
    return Spec(tuple(bounds))


def run_tune_point(fixed: Mapping[str, Any], source: str, index: int, overrides: Mapping[str, Any]) -> TuneRow:
    """Run one point (in a worker): ``source`` (a scenario name or a task file) with the
    fixed overrides then the point's; a task's other runs (a stiffness range's ends) are
    kept in ``runs``. Any exception becomes the row's error."""
    row = TuneRow(index, dict(overrides))
    try:
        scenario = load_scenario(source, {**fixed, **overrides})
        run = scenario.run()
        row.metrics = run.result.metrics()
        if getattr(scenario, "parsed_spec", None) is not None:  # a task: its companions are its other stiffnesses
            row.runs = {label: r.metrics() for label, r in run.companions.items()}
        row.claims = [(c.name, c.status) for c in run.claims]
        row.error = stop_error(run.stop)
    except Exception as exc:  # a point's failure is data: the tuning goes on
        row.error = f"{type(exc).__name__}: {exc}"
    return row


@dataclass
class TuneResult:
    """A finished tuning: the source, the fixed overrides, the axes, the spec, the ranked
    points (best first), the best point's margins (None: no linear model) and snippet."""

    source: str
    name: str
    fixed: dict[str, Any]
    axes: list[Axis]
    spec: Spec
    ranked: list[RankedPoint]
    margins: dict[str, Any] | None
    snippet: str
    #: how the points ran: "batched" or "scalar (reason)" (:func:`~forcecontrol.sweep.sweep_path`)
    path: str = "scalar"

    @property
    def best(self) -> RankedPoint:
        return self.ranked[0]

    @property
    def feasible(self) -> int:
        return sum(p.status == MEETS for p in self.ranked)

    def as_dict(self, artifacts: Mapping[str, str] | None = None) -> dict[str, Any]:
        return {"task": self.source, "name": self.name, "fixed": dict(self.fixed),
                "axes": {ax.path: list(ax.values) for ax in self.axes}, "points": len(self.ranked),
                "spec": self.spec.as_data(), "meets_spec": self.feasible,
                "ranking": "meeting every bound first, by score (the smallest normalised margin to a bound, higher "
                           "is better); then failing, by bounds failed, then worst violation; then errors",
                "best": self.best.as_dict(), "best_yaml": self.snippet, "margins": self.margins, "path": self.path,
                "rows": [p.as_dict() for p in self.ranked], "artifacts": dict(artifacts or {})}


def tune(source: str, grids: Sequence[str] = (), values: Sequence[str] = (), spec: Sequence[str] = (),
         fixed: Mapping[str, Any] | None = None, *, workers: int | None = None, backend: str = "local",
         progress: Callable[[float], None] | None = None) -> TuneResult:
    """Tune ``source`` (a scenario name or a task file): validate everything, run every
    point of the grid (``grids``: ``PATH=a:b:n``, ``values``: ``PATH=v1,...``) with the
    ``fixed`` overrides (``--set``), rank the points by the spec (the task's own with the
    ``--spec METRIC=BOUND`` texts of ``spec``) and give the best point's snippet and margins."""
    fixed = dict(fixed or {})
    base = load_scenario(source, fixed)
    the_spec = tune_spec(base, spec)
    for text in (*grids, *values):
        if text.split("=", 1)[0].strip().split(".")[0] == "spec":
            raise ConfigError(f"{text.split('=', 1)[0].strip()}: the spec ranks the points and is not swept; "
                              f"give its bounds with --spec METRIC=BOUND")
    axes = build_axes(base, grids, values)
    both = sorted(set(fixed) & {ax.path for ax in axes})
    if both:
        raise ConfigError(f"{both[0]}: both set (--set) and swept; give it one of --set, --grid or --values")
    points = grid_points(axes)
    validate_points(base, points)
    report: dict[str, Any] = {}
    if getattr(base, "parsed_spec", None) is None:
        # a paper's scenario: its rows are the sweep's, each point with the fixed overrides, so the
        # batched simulator runs them where it applies; the rows keep the point's own overrides
        rows = run_sweep(source, [{**fixed, **p} for p in points], backend=backend, workers=workers,
                         progress=progress, report=report)
        rows = [dataclasses.replace(r, overrides=dict(p)) for r, p in zip(rows, points)]
    else:  # a task: its other runs (a stiffness range's ends) are ranked too
        rows = run_sweep(source, points, backend=backend, workers=workers, progress=progress,
                         runner=partial(run_tune_point, fixed), report=report)
    ranked = rank_points(rows, the_spec)
    best = ranked[0]
    margins = None
    snippet = ""
    if best.status != ERROR:
        scenario = load_scenario(source, {**fixed, **best.overrides})
        margins = loop_margins_of(scenario)
        # the point as ranked: the --set fields with the swept ones (a --set field outside the swept
        # sections was left out, and pasting the snippet lost it)
        snippet = best_snippet(scenario, [*fixed, *(ax.path for ax in axes)], task=source)
    return TuneResult(source, str(base.name), fixed, list(axes), the_spec, ranked, margins, snippet,
                      path=str(report.get("path", "scalar")))


# -- the best point: margins and snippet ------------------------------------------------------

def loop_margins_of(scenario: Any) -> dict[str, Any] | None:
    """The margins of every linear loop of ``scenario`` (label → ``LoopMargins.as_dict()``
    plus ``stiffness_field``, ``stiffness_N_per_m`` and ``stable_stiffness_N_per_m`` where
    L is proportional to the environment's stiffness, else a ``stiffness_bound`` saying
    why there is none; a loop that cannot be analysed: ``error``); None when the scenario
    has no linear model."""
    from .analysis.linear_models import NotAnalysable, loop_margins

    models = scenario.linear_models()
    if not models:
        return None
    out: dict[str, Any] = {}
    for label, L in models.items():
        try:
            m = loop_margins(L)
        except NotAnalysable as exc:
            out[label] = {"error": str(exc)}
            continue
        entry = m.as_dict()
        entry.update(_stiffness_range(scenario, label, L, m))
        out[label] = entry
    return out


def _stiffness_range(scenario: Any, label: str, L: Any, m: Any) -> dict[str, Any]:
    """The environment stiffnesses [N/m] over which the loop ``label`` stays stable, where
    its L is proportional to the stiffness field (L(2k) = 2 L(k) at five frequencies)."""
    import control

    from .scenarios.overrides import apply_overrides
    from .sweep import field_value

    for path in STIFFNESS_FIELDS:
        try:
            k = field_value(scenario, path)
        except ConfigError:
            continue
        if isinstance(k, bool) or not isinstance(k, (int, float)) or not k > 0:
            continue
        try:
            L2 = apply_overrides(scenario, {path: 2.0 * float(k)}).linear_models().get(label)
        except Exception:  # noqa: BLE001 - a loop not defined at 2k: no bound from it
            L2 = None
        if L2 is None:
            return {"stiffness_bound": f"the loop is not defined at 2 {path}"}
        w = np.logspace(-1, 3, 5)
        H1 = np.asarray(control.frequency_response(L, w).complex).ravel()
        H2 = np.asarray(control.frequency_response(L2, w).complex).ravel()
        if not np.allclose(H2, 2.0 * H1, rtol=1e-9, atol=0.0):
            return {"stiffness_bound": f"L is not proportional to {path}: no stiffness bound from the gain margin"}
        if not m.stable:
            return {"stiffness_bound": "the closed loop is unstable at this stiffness"}
        return {"stiffness_field": path, "stiffness_N_per_m": float(k),
                "stable_stiffness_N_per_m": [float(k) * m.gain_reduction_margin,
                                             float(k) * m.gain_margin if math.isfinite(m.gain_margin) else None]}
    return {"stiffness_bound": f"no environment stiffness field ({', '.join(STIFFNESS_FIELDS)})"}


def _diff(data: Any, default: Any) -> Any:
    """The parts of ``data`` (plain data) that differ from ``default``."""
    if isinstance(data, dict) and isinstance(default, dict):
        out = {}
        for k, v in data.items():
            if k not in default:
                out[k] = v
            elif v != default[k]:
                out[k] = _diff(v, default[k])
        return out
    return data


def _field_default(obj: Any, name: str) -> Any:
    """The default of the dataclass field ``name`` of ``obj`` (the task's, not its type's)."""
    f = {f.name: f for f in dataclasses.fields(obj)}[name]
    return f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default


def best_snippet(scenario: Any, paths: Sequence[str], task: str) -> str:
    """YAML of the best point: for a task file, each top-level section a swept path lies in,
    whole (its swept fields and those that differ from their defaults; a controller with its
    kind), to replace that section of the file; for a scenario, the swept paths as a ``--config``
    file of overrides."""
    import yaml

    from ._io import plain
    from .scenarios.base import _as_data
    from .sweep import field_value
    from .task import ControllerSection, is_task_file

    data: dict[str, Any] = {}
    if is_task_file(task):
        for head in dict.fromkeys(p.split(".")[0] for p in paths):
            value = getattr(scenario, head)
            if dataclasses.is_dataclass(value) and not isinstance(value, type):
                default: Any = _field_default(scenario, head)
                if isinstance(value, ControllerSection):  # its gains' defaults are its kind's
                    default = ControllerSection(kind=value.kind)
                section = _diff(_as_data(value), _as_data(default))
                if isinstance(value, ControllerSection):
                    section = {"kind": value.kind, **section}
                for path in paths:  # the swept fields always, even where they equal the default
                    *heads, leaf = path.split(".")
                    if heads and heads[0] == head:
                        node = section
                        for h in heads[1:]:
                            node = node.setdefault(h, {})
                        node[leaf] = _as_data(field_value(scenario, path))
                data[head] = section
            else:
                data[head] = _as_data(value)
    else:
        for path in paths:
            node = data
            *heads, leaf = path.split(".")
            for h in heads:
                node = node.setdefault(h, {})
            node[leaf] = _as_data(field_value(scenario, path))
    return yaml.safe_dump(plain(data), default_flow_style=False, sort_keys=False)


# -- files ------------------------------------------------------------------------------------

def unit_header(metric: str) -> str:
    """The CSV column of a spec metric: ``name [unit]`` (``[1]`` for a ratio)."""
    return f"{metric} [{SPEC_METRICS[metric][1] or '1'}]"


def tune_csv(result: TuneResult, fh) -> None:
    """Every point, ranked, under one header row: rank, index, the swept paths, meets_spec,
    bounds_failed, score [1], then per bound its measured value (``name [unit]``) and
    whether it holds, then the error."""
    import csv

    from .sweep import _csv_value

    paths = [ax.path for ax in result.axes]
    w = csv.writer(fh)
    bounds = result.spec.bounds
    w.writerow(["rank", "index", *paths, "meets_spec", "bounds_failed", "score [1]",
                *(c for b in bounds for c in (unit_header(b.metric), f"{b.metric} {b.text()}")), "error"])
    for p in result.ranked:
        cells: list[Any] = []
        for k in range(len(bounds)):
            c = p.checks[k] if p.checks else None
            cells += ["" if c is None or c.measured is None else c.measured, "" if c is None else c.holds]
        score = "" if p.score is None or not math.isfinite(p.score) else p.score
        w.writerow([p.rank, p.index, *(_csv_value(p.overrides.get(x, "")) for x in paths), p.status == MEETS,
                    p.failed, score, *cells, p.row.error or ""])


def write_outputs(result: TuneResult, directory: Path) -> dict[str, str]:
    """tune.csv, tune.json and tune.png in ``directory`` (a new directory: nothing is
    overwritten)."""
    from ._io import atomic_new, to_json

    artifacts = {"csv": str(directory / "tune.csv"), "json": str(directory / "tune.json"),
                 "figure": str(directory / "tune.png")}
    buf = io.StringIO(newline="")
    tune_csv(result, buf)
    with atomic_new(artifacts["csv"], "x", encoding="utf-8", newline="") as fh:
        fh.write(buf.getvalue())
    tune_figure(result, Path(artifacts["figure"]))
    with atomic_new(artifacts["json"], "x", encoding="utf-8") as fh:
        fh.write(to_json(result.as_dict(artifacts), indent=2))
    return artifacts


# -- the figure -------------------------------------------------------------------------------

def _numeric(values: Sequence[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _grid_value(result: TuneResult, metric_index: int) -> dict[tuple, tuple[float, bool]]:
    """point (its axis values) → (measured value, holds) of the spec's bound ``metric_index``."""
    out = {}
    for p in result.ranked:
        key = tuple(p.overrides[ax.path] for ax in result.axes)
        if p.status == ERROR:
            out[key] = (math.nan, False)
        else:
            c = p.checks[metric_index]
            out[key] = (math.nan if c.measured is None else c.measured, c.holds)
    return out


def _bound_lines(ax: Any, b: Bound, horizontal: bool = True) -> None:
    for x in (b.lower, b.upper):
        if x is not None:
            (ax.axhline if horizontal else ax.axvline)(x, color="k", lw=0.8, ls="--", label=f"bound {b.text()}")


def tune_figure(result: TuneResult, path: Path) -> Path:
    """Each spec metric over the grid. One axis: the metric against the axis's values, the
    bound as a dashed line, the points meeting the bound filled, the best point starred.
    Two axes: one heat map per metric, the cells failing the bound hatched (blank where the
    run has no value, or raised), the best point starred. More: each metric against each axis with the other axes at the best point's
    values (said in the title)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .analysis.plots import save_figure, tight_layout

    axes, bounds = result.axes, result.spec.bounds
    best_key = tuple(result.best.overrides[ax.path] for ax in axes)
    nb = len(bounds)
    if len(axes) == 2:
        fig, grid = plt.subplots(1, nb, figsize=(4.6 * nb, 4.0), squeeze=False)
        a0, a1 = axes
        for j, b in enumerate(bounds):
            values = _grid_value(result, j)
            Z = np.array([[values[(u, v)][0] for u in a0.values] for v in a1.values], dtype=float)
            ok = np.array([[values[(u, v)][1] for u in a0.values] for v in a1.values], dtype=bool)
            ax = grid[0, j]
            mesh = ax.pcolormesh(np.arange(len(a0.values) + 1) - 0.5, np.arange(len(a1.values) + 1) - 0.5,
                                 np.ma.masked_invalid(Z), cmap="viridis", shading="flat")
            fig.colorbar(mesh, ax=ax, label=unit_header(b.metric))
            for (r, c) in zip(*np.nonzero(~ok)):  # white hatching on a value, grey on a blank (no value)
                ax.add_patch(matplotlib.patches.Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, hatch="///",
                                                          edgecolor="w" if np.isfinite(Z[r, c]) else "0.5", lw=0))
            bi, bj = a0.values.index(best_key[0]), a1.values.index(best_key[1])
            ax.plot([bi], [bj], marker="*", ms=16, color="r", mec="k", label="best")
            ax.set_xticks(range(len(a0.values)), [f"{v:.4g}" if _numeric([v]) else str(v) for v in a0.values])
            ax.set_yticks(range(len(a1.values)), [f"{v:.4g}" if _numeric([v]) else str(v) for v in a1.values])
            ax.set_xlabel(a0.path)
            ax.set_ylabel(a1.path)
            ax.set_title(f"{b.metric} {b.text()} (hatched: fails; blank: no value)", fontsize=9)
        title = f"{result.name}: spec metrics over the grid"
    else:
        fixed = len(axes) > 2
        fig, grid = plt.subplots(nb, len(axes), figsize=(4.4 * len(axes), 3.0 * nb), squeeze=False)
        for j, b in enumerate(bounds):
            values = _grid_value(result, j)
            for i, axis in enumerate(axes):
                ax = grid[j, i]
                keys = [tuple(v if a == i else best_key[a] for a in range(len(axes))) for v in axis.values]
                xs = list(axis.values) if _numeric(axis.values) else list(range(len(axis.values)))
                ys = [values[k][0] for k in keys]
                oks = [values[k][1] for k in keys]
                ax.plot(xs, ys, color="0.5", lw=0.8)
                ax.plot([x for x, o in zip(xs, oks) if o], [y for y, o in zip(ys, oks) if o], "o", color="tab:green",
                        label="meets the bound")
                ax.plot([x for x, o in zip(xs, oks) if not o], [y for y, o in zip(ys, oks) if not o], "x",
                        color="tab:red", label="fails it")
                bx = xs[list(axis.values).index(best_key[i])]
                ax.plot([bx], [values[best_key][0]], marker="*", ms=14, color="gold", mec="k", ls="", label="best")
                _bound_lines(ax, b)
                if not _numeric(axis.values):
                    ax.set_xticks(xs, [str(v) for v in axis.values])
                ax.set_xlabel(axis.path)
                ax.set_ylabel(unit_header(b.metric))
                ax.grid(True, alpha=0.3)
            grid[j, 0].legend(fontsize=6)
        title = f"{result.name}: spec metrics over the grid" + (
            "; each axis with the others at the best point's values" if fixed else "")
    fig.suptitle(title, fontsize=10)
    tight_layout(fig)
    save_figure(fig, path)
    return path


__all__ = ["BoundCheck", "ERROR", "FAILS", "MEETS", "RankedPoint", "STIFFNESS_FIELDS", "TuneResult", "TuneRow",
           "best_snippet", "check_point", "loop_margins_of", "measured_value", "normalised_margin",
           "parse_spec_option", "rank_points", "run_tune_point", "tune", "tune_csv", "tune_figure", "tune_spec",
           "write_outputs"]

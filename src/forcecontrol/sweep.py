"""Sweeps: one scenario run at every point of a Cartesian grid of overrides, in separate
processes (``concurrent.futures``) or on a Dask cluster. Where the points are structurally
identical variants of a scenario with a batched simulator (demo-impedance-planar), they are
stepped together (:mod:`forcecontrol.sim.batched`, :func:`sweep_path`), with the same rows.

A grid axis is a dotted field path with its values: ``PATH=a:b:n`` (n points from a to b,
``numpy.linspace``) or ``PATH=v1,v2,...``. Every point is validated before anything runs
(the path must be a field, the value must fit it: :func:`~forcecontrol.scenarios.overrides.apply_overrides`).
A point that raises while running (a diverging simulation, a controller error) does not stop
the sweep: its row carries the error. Rows come back in point order whatever the order of
completion.

What is finished is kept: :class:`SweepWriter` writes the rows as they complete (to
``sweep.partial.csv``, with ``sweep.json`` marked ``"complete": false``; at most every half
second, or ten times a write's own time where that is longer, so that a row finished just
before a kill may not be there; ``sweep.csv`` appears only when every point has finished,
and an interrupt writes every finished row), a worker process that dies fails its own
point only (:func:`run_sweep`), on the batched path the points of its share (the other
shares' rows are kept).
"""

from __future__ import annotations

import dataclasses
import io
import itertools
import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ._workers import one_thread_each, worker_pool
from .claims import FAILS, REPRODUCED
from .errors import ConfigError, ModelError, UnknownNameError
from .scenarios.overrides import apply_overrides, parse_value

#: the largest number of points a sweep accepts
MAX_POINTS = 10_000

BACKENDS = ("local", "dask")


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: a dotted field path and its values, in order."""

    path: str
    values: tuple


def parse_grid(text: str) -> tuple[str, float, float, int]:
    """``"PATH=a:b:n"`` → (path, a, b, n): n ≥ 1 points from a to b, a ≤ b (n = 1: a alone,
    which needs a = b)."""
    path, raw = _split(text, "--grid", "PATH=a:b:n")
    parts = raw.split(":")
    if len(parts) != 3:
        raise ConfigError(f"--grid {path}: expected a:b:n (start, stop, number of points), got {raw!r}")
    a, b, n = (parse_value(p) for p in parts)
    for name, v in (("a", a), ("b", b)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"--grid {path}: expected a finite number for {name} in a:b:n, got {v!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"--grid {path}: expected a whole number n >= 1 of points in a:b:n, got {parts[2].strip()!r}")
    if n > MAX_POINTS:
        raise ConfigError(f"--grid {path}: expected at most {MAX_POINTS} points in a:b:n, got n = {n}")
    if a > b:
        raise ConfigError(f"--grid {path}: expected a <= b in a:b:n, got a = {a!r} > b = {b!r}")
    if n == 1 and a != b:
        raise ConfigError(f"--grid {path}: one point (n = 1) needs a = b, got {a!r} and {b!r}")
    return path, a, b, n


def parse_values(text: str) -> tuple[str, tuple]:
    """``"PATH=v1,v2,..."`` → (path, values), each parsed as on the command line (numbers,
    true/false, strings, lists in brackets: ``q0=[-0.6,1.6],[-0.5,1.5]``), each value once (a value given twice, e.g. ``seed=0,0`` or
    ``x=1,1.0``, would run the same point twice: refused)."""
    path, raw = _split(text, "--values", "PATH=v1,v2,...")
    items = _top_level_items(raw)
    if not raw.strip() or any(not p.strip() for p in items):
        raise ConfigError(f"--values {path}: expected a comma-separated list of values, got {raw!r}")
    values = tuple(parse_value(p) for p in items)
    first: dict = {}  # a value's key → the index it was first given at
    for i, v in enumerate(values):
        key = _value_key(v)
        j = first.setdefault(key, i)
        if j != i:
            raise ConfigError(f"--values {path}: expected each value once, got {items[j].strip()!r} and "
                              f"{items[i].strip()!r} (the same value) in {raw!r}")
    return path, values


def _top_level_items(raw: str) -> list[str]:
    """``raw`` split at its commas outside brackets: ``"[0.5,1.2],[0.6,1.2]"`` → two lists
    (a list-valued field: a start pose, a normal), ``"1,2"`` → two numbers."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(raw):
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(raw[start:i])
            start = i + 1
    items.append(raw[start:])
    return items


def _value_key(v: Any) -> tuple:
    """What makes two parsed values the same point: a number by its value (1 and 1.0 alike),
    a bool apart from the numbers, anything else by its type and value (its repr where it
    cannot be hashed)."""
    if isinstance(v, bool):
        return ("bool", v)
    if isinstance(v, (int, float)):
        return ("number", v)  # 1 == 1.0 and hash(1) == hash(1.0): one key
    try:
        hash(v)
    except TypeError:
        return (type(v).__name__, repr(v))
    return (type(v).__name__, v)


def _split(text: str, option: str, form: str) -> tuple[str, str]:
    if "=" not in text:
        raise ConfigError(f"{option}: expected {form}, got {text!r}")
    path, raw = text.split("=", 1)
    path = path.strip()
    if not path:
        raise ConfigError(f"{option}: expected {form}, got {text!r}")
    return path, raw


def field_value(obj: Any, path: str) -> Any:
    """The current value of the dotted ``path`` in the dataclass ``obj``; an unknown path
    raises :func:`apply_overrides`' error, which names it and the fields there are."""
    value = obj
    for part in path.split("."):
        names = {f.name for f in dataclasses.fields(value) if f.init and not f.name.startswith("_")} \
            if dataclasses.is_dataclass(value) else set()
        if part not in names:
            apply_overrides(obj, {path: None})  # raises, naming the path
            raise UnknownNameError(f"{path}: not a field")  # pragma: no cover - apply_overrides raised
        value = getattr(value, part)
    return value


def linspace_axis(path: str, a: float, b: float, n: int, current: Any) -> Axis:
    """The n points from a to b; whole numbers where the field at ``path`` (its value
    ``current``) is an integer, which needs every point whole."""
    values = np.linspace(float(a), float(b), n)
    if isinstance(current, (int, np.integer)) and not isinstance(current, bool):
        if not np.allclose(values, np.round(values), rtol=0.0, atol=1e-9):
            step = (float(b) - float(a)) / (n - 1) if n > 1 else 0.0
            raise ConfigError(f"--grid {path}: the field is a whole number, but {a}:{b}:{n} steps by {step:g}; "
                              f"choose n so that (b - a)/(n - 1) is whole")
        return Axis(path, tuple(int(round(v)) for v in values))
    return Axis(path, tuple(float(v) for v in values))


def build_axes(scenario: Any, grids: Sequence[str] = (), values: Sequence[str] = ()) -> list[Axis]:
    """The axes of ``--grid`` and ``--values`` texts on the scenario ``scenario``, in the
    order given (grids first): each path checked to be a field, none named twice."""
    axes = []
    for text in grids:
        path, a, b, n = parse_grid(text)
        axes.append(linspace_axis(path, a, b, n, field_value(scenario, path)))
    for text in values:
        path, vals = parse_values(text)
        field_value(scenario, path)
        axes.append(Axis(path, vals))
    if not axes:
        raise ConfigError("sweep: expected at least one --grid PATH=a:b:n or --values PATH=v1,v2,...")
    seen = set()
    for ax in axes:
        if ax.path in seen:
            raise ConfigError(f"{ax.path}: swept twice; give each field one --grid or --values")
        seen.add(ax.path)
    return axes


def grid_points(axes: Sequence[Axis], *, max_points: int = MAX_POINTS) -> list[dict[str, Any]]:
    """The Cartesian product of the axes as override mappings, the last axis varying fastest."""
    if not axes:
        raise ConfigError("sweep: expected at least one axis")
    size = math.prod(len(ax.values) for ax in axes)
    if size > max_points:
        raise ConfigError(f"sweep: expected at most {max_points} points, got {size} "
                          f"({' x '.join(str(len(ax.values)) for ax in axes)})")
    paths = [ax.path for ax in axes]
    return [dict(zip(paths, combo)) for combo in itertools.product(*(ax.values for ax in axes))]


def validate_points(scenario: Any, points: Sequence[Mapping[str, Any]]) -> None:
    """Make every point's scenario and its simulation set-up (``build()``: models and
    contacts, no simulation; milliseconds), so that a bad value, e.g. an unknown frame, is a
    user error naming the point and the field before anything runs."""
    for k, point in enumerate(points):
        try:
            apply_overrides(scenario, point).build()
        except (ConfigError, ModelError) as exc:
            raise ConfigError(f"point {k} ({_describe(point)}): {exc}") from None


def _describe(point: Mapping[str, Any]) -> str:
    return ", ".join(f"{p}={v!r}" for p, v in point.items())


@dataclass
class SweepRow:
    """One point of a sweep: its index, its overrides, the run's metrics and claims (name,
    status: reproduced, deviates or fails), and the error (``"Type: message"``) if running
    it raised or a safe stop ended it (``"SafetyStop: at t = … s, cause"``: a stopped run
    has no claims), else None."""

    index: int
    overrides: dict[str, Any]
    metrics: dict[str, Any] = field(default_factory=dict)
    claims: list[tuple[str, str]] = field(default_factory=list)
    error: str | None = None

    @property
    def claims_held(self) -> int:
        """Claims reproduced."""
        return sum(status == REPRODUCED for _, status in self.claims)

    @property
    def passed(self) -> bool:
        """No error and no failing claim."""
        return self.error is None and not any(status == FAILS for _, status in self.claims)

    def as_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "overrides": dict(self.overrides),
            "metrics": dict(self.metrics),
            "claims": [{"name": n, "status": st, "holds": st == REPRODUCED} for n, st in self.claims],
            "claims_held": self.claims_held,
            "claims_total": len(self.claims),
            "passed": self.passed,
            "error": self.error,
        }


def load_scenario(source: str, overrides: Mapping[str, Any] | None = None) -> Any:
    """The scenario registered as ``source``, or the task of the file ``source`` (a name
    ending .yaml or .yml: :func:`forcecontrol.task.load_task`), with ``overrides`` (dotted
    path → value) applied."""
    from .scenarios.base import get_scenario
    from .task import is_task_file, load_task

    if is_task_file(source):
        return load_task(source, dict(overrides) if overrides else None)
    return apply_overrides(get_scenario(source), overrides or {})


def stop_error(stop: Mapping[str, Any] | None) -> str | None:
    """A row's error for a run that ended early (``Run.stop``), None for one that did not."""
    if stop is None:
        return None
    if stop.get("kind") == "safety-stop":
        return f"SafetyStop: at t = {stop['time']:.6g} s, {stop['cause']}"
    return f"{stop.get('kind', 'stopped')}: at t = {stop['time']:.6g} s, {stop.get('cause', '')}"


def run_point(scenario_name: str, index: int, overrides: Mapping[str, Any]) -> SweepRow:
    """Run one point (in a worker): the scenario (or task file, :func:`load_scenario`) with
    its overrides, claims checked. Any exception becomes the row's error."""
    row = SweepRow(index, dict(overrides))
    try:
        run = load_scenario(scenario_name, overrides).run()
        row.metrics = run.result.metrics()
        row.claims = [(c.name, c.status) for c in run.claims]
        row.error = stop_error(run.stop)
    except Exception as exc:  # a point's failure is data: the sweep goes on
        row.error = f"{type(exc).__name__}: {exc}"
    return row


def sweep_path(scenario_name: str, points: Sequence[Mapping[str, Any]], *, backend: str = "local",
               runner: Callable | None = None) -> tuple[bool, str]:
    """Whether the sweep runs on the batched path (:mod:`forcecontrol.sim.batched`), and
    ``"batched"`` or ``"scalar (reason)"``.

    Batched: the local backend with the default runner, a scenario whose class has the
    batched simulator (its ``batched_variant()`` hook), points that differ only in the
    fields of :data:`~forcecontrol.sim.batched.VARIABLE_FIELDS`, and a first point the
    batched simulator carries. Each point is checked again where it runs (a point that
    leaves the batched model is run on the scalar path, and said so)."""
    from .sim.batched import plan_batches

    if backend != "local":
        return False, f"scalar (--backend {backend} runs each point alone)"
    if runner not in (None, run_point):
        return False, "scalar (a runner of its own)"
    if not points:
        return False, "scalar (no points)"
    try:
        first = load_scenario(scenario_name, points[0])
    except Exception as exc:  # noqa: BLE001 - the scalar path reports the point's error
        return False, f"scalar (point 0: {type(exc).__name__}: {exc})"
    if getattr(type(first), "batched_variant", None) is None:
        return False, f"scalar ({_label(first)} has no batched simulator)"
    try:
        plan = plan_batches([first], [dict(p) for p in points])  # the varying fields; point 0 as a variant
    except Exception as exc:  # noqa: BLE001 - the scalar path reports the point's error
        return False, f"scalar (point 0: {type(exc).__name__}: {exc})"
    if not plan.batched:
        return False, f"scalar ({plan.reason})"
    return True, "batched"


def run_batched_points(scenario_name: str, items: Sequence[tuple[int, Mapping[str, Any]]]) -> tuple[list[SweepRow], list[dict]]:
    """Run the points ``items`` ((index, overrides), in a worker) on the batched path: rows
    as :func:`run_point` gives them, and a note (index, reason) for each point run on the
    scalar path instead (a point the batch plan refuses, or one that leaves the batched
    model: a rejected sensor sample, a safety stop, a joint stop, a divergence)."""
    from .sim.batched import batch_claims, plan_batches, simulate_batched

    rows: dict[int, SweepRow] = {}
    notes: list[dict] = []
    base = load_scenario(scenario_name)
    built: list[tuple[int, dict, Any]] = []
    for k, point in items:
        try:
            built.append((k, dict(point), apply_overrides(base, point)))
        except Exception as exc:  # noqa: BLE001 - a point's failure is data
            rows[k] = SweepRow(k, dict(point), error=f"{type(exc).__name__}: {exc}")

    def scalar(pos: int, reason: str) -> None:
        k, point, _ = built[pos]
        rows[k] = run_point(scenario_name, k, point)
        notes.append({"index": k, "reason": reason})

    try:
        plan = plan_batches([sc for _, _, sc in built], [p for _, p, _ in built])
    except Exception as exc:  # noqa: BLE001 - a point the plan cannot build: the scalar path says why
        plan = None
        reason = f"{type(exc).__name__}: {exc}"
    if plan is None or not plan.batched:
        for pos in range(len(built)):
            scalar(pos, reason if plan is None else str(plan.reason))
        return [rows[k] for k in sorted(rows)], notes
    for batch in plan.batches:
        variants = [plan.variants[pos] for pos in batch]
        try:
            outcome = simulate_batched(variants)
            kept = [i for i, r in enumerate(outcome.results) if r is not None]
            results = [r for r in outcome.results if r is not None]
            claims, why = batch_claims([variants[i] for i in kept], results)
        except Exception as exc:  # noqa: BLE001 - the scalar path is the reference
            for pos in batch:
                scalar(pos, f"the batched run raised {type(exc).__name__}: {exc}")
            continue
        for i, res, cl in zip(kept, results, claims):
            k, point, _ = built[batch[i]]
            rows[k] = SweepRow(k, point, metrics=res.metrics(), claims=[(c.name, c.status) for c in cl])
        if why is not None:
            notes.append({"index": built[batch[0]][0], "reason": why})
        for i, (t, reason) in sorted(outcome.escaped.items()):
            scalar(batch[i], f"left the batched model at t = {t:.6g} s: {reason}")
    return [rows[k] for k in sorted(rows)], notes


def _run_batched(scenario_name: str, points: list[dict], n: int, finish: Callable[[SweepRow], None],
                 report: dict | None) -> None:
    """The points on the batched path, in ``n`` interleaved shares (one process each when
    n > 1), each row passed to ``finish``; the points run on the scalar path are listed in
    ``report["scalar_points"]``."""
    items = list(enumerate(points))
    shares = [items[i::n] for i in range(n)] if n > 1 else [items]
    shares = [sh for sh in shares if sh]
    notes: list[dict] = []
    if len(shares) == 1:
        with one_thread_each():  # a worker's numbers (_workers)
            rows, notes = run_batched_points(scenario_name, shares[0])
        for row in rows:
            finish(row)
    else:
        pool = worker_pool(len(shares))
        try:
            futures = {pool.submit(run_batched_points, scenario_name, sh): sh for sh in shares}
            for fut in as_completed(futures):
                try:
                    rows, share_notes = fut.result()
                except BrokenProcessPool as exc:  # a worker died (killed, out of memory): its share's points fail
                    rows, share_notes = [SweepRow(k, p, error=f"BrokenProcessPool: the worker process running this "
                                                               f"point's share died ({exc})") for k, p in futures[fut]], []
                notes += share_notes
                for row in rows:
                    finish(row)
        except BaseException:
            _stop(pool)
            raise
        pool.shutdown(wait=True)
    if report is not None:
        report["scalar_points"] = sorted(notes, key=lambda x: x["index"])


def run_sweep(
    scenario_name: str,
    points: Sequence[Mapping[str, Any]],
    *,
    backend: str = "local",
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    on_row: Callable[[SweepRow], None] | None = None,
    runner: Callable[[str, int, Mapping[str, Any]], SweepRow] = run_point,
    batched: bool = True,
    report: dict | None = None,
) -> list[SweepRow]:
    """Run every point of ``points`` (override mappings) of the scenario ``scenario_name``.

    backend: ``"local"`` (``ProcessPoolExecutor``) or ``"dask"`` (``dask.distributed``,
    a local cluster of ``workers`` processes); workers: default ``os.cpu_count()``, capped by
    the number of points; progress: called with the fraction done in [0, 1]; on_row: called
    with each row as it completes (in the order of completion), e.g. to write it at once;
    runner: the function a worker calls, ``runner(scenario_name, index, overrides) -> SweepRow``
    (a module-level function, for pickling; :func:`run_point` by default); batched: run on
    the batched simulator where :func:`sweep_path` says it applies (False: always the
    scalar path); report: a dict given ``"path"`` (``"batched"`` or ``"scalar (reason)"``)
    before anything runs and, on the batched path, ``"scalar_points"`` (the index and the
    reason of each point run on the scalar path after all). Returns one row per point, in
    point order.

    The batched path splits the points in ``workers`` shares, one process each, each share
    stepped in batches of structurally identical variants; its rows equal the scalar
    path's (tests/test_sweep.py).

    A worker process that dies (killed, out of memory, a crash in native code) breaks the
    local pool, and ``concurrent.futures`` then fails every point not finished: those
    points are run again, each alone in a fresh single-worker pool (``workers`` of them at
    a time), so that only the point whose own worker dies is marked failed (its error:
    ``BrokenProcessPool: ...``) and every other point completes. A KeyboardInterrupt stops
    the sweep: the pending points are cancelled, the workers end, and the interrupt is
    raised again (the rows already passed to ``on_row`` are kept by the caller).
    """
    if backend not in BACKENDS:
        raise ConfigError(f"--backend: expected one of {list(BACKENDS)}, got {backend!r}")
    point_list: list[dict[str, Any]] = [dict(p) for p in points]
    if not point_list:
        return []
    n = _workers(workers, len(point_list))
    use_batched, path = sweep_path(scenario_name, point_list, backend=backend, runner=runner) if batched \
        else (False, "scalar (batched=False)")
    if report is not None:
        report["path"] = path
    if backend == "dask":
        return _run_dask(scenario_name, point_list, n, progress, on_row, runner)
    rows: list[SweepRow | None] = [None] * len(point_list)
    state = {"done": 0}

    def finish(row: SweepRow) -> None:
        rows[row.index] = row
        state["done"] += 1
        if on_row is not None:
            on_row(row)
        if progress is not None:
            progress(state["done"] / len(point_list))

    if use_batched:
        _run_batched(scenario_name, point_list, n, finish, report)
        return [r for r in rows if r is not None]

    broken: list[int] = []
    pool = worker_pool(n)
    try:
        futures = {pool.submit(runner, scenario_name, k, p): k for k, p in enumerate(point_list)}
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                row = fut.result()
            except BrokenProcessPool:  # a worker died: every unfinished point is failed with it
                broken.append(k)
                continue
            finish(_own_row(row, k, point_list[k]))
    except BaseException:  # KeyboardInterrupt: end the workers, keep nothing running
        _stop(pool)
        raise
    pool.shutdown(wait=True)
    if broken:
        _run_isolated(scenario_name, point_list, sorted(broken), n, runner, finish)
    return [r for r in rows if r is not None]


def _own_row(row: Any, k: int, point: dict) -> SweepRow:
    """The worker's row, or an error row if the runner returned something else."""
    if isinstance(row, SweepRow) and row.index == k:
        return row
    return SweepRow(k, point, error=f"TypeError: the point's runner returned {type(row).__name__}, not its SweepRow")


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the worker processes now."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # CPython's executor keeps them here
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        try:
            proc.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass


def _run_isolated(scenario_name: str, points: list[dict], indices: list[int], n: int,
                  runner: Callable, finish: Callable[[SweepRow], None]) -> None:
    """Run each point of ``indices`` alone in its own single-worker pool, ``n`` at a time:
    a worker that dies fails its own point only."""
    from concurrent.futures import ThreadPoolExecutor

    def one(k: int) -> SweepRow:
        with worker_pool(1) as solo:
            try:
                return _own_row(solo.submit(runner, scenario_name, k, points[k]).result(), k, points[k])
            except BrokenProcessPool as exc:
                return SweepRow(k, points[k], error=f"BrokenProcessPool: the worker process running this point "
                                                   f"died ({exc})")

    threads = ThreadPoolExecutor(max_workers=n)
    try:
        for fut in as_completed([threads.submit(one, k) for k in indices]):
            finish(fut.result())
    finally:
        threads.shutdown(wait=True, cancel_futures=True)


def _workers(workers: int | None, n_points: int) -> int:
    if workers is None:
        return max(1, min(os.cpu_count() or 1, n_points))
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"--workers: expected a whole number >= 1, got {workers!r}")
    return min(workers, n_points)


def _run_dask(scenario_name: str, points: list[dict], n: int, progress, on_row, runner) -> list[SweepRow]:
    try:
        from dask import distributed
    except ImportError:
        raise ConfigError("--backend dask: needs dask.distributed, which is not installed; "
                          "install it with `pip install \"dask[distributed]\"` or use --backend local") from None
    rows: list[SweepRow | None] = [None] * len(points)
    with distributed.Client(n_workers=n, threads_per_worker=1, processes=True) as client:
        futures = [client.submit(runner, scenario_name, k, p, pure=False) for k, p in enumerate(points)]
        index = {f.key: k for k, f in enumerate(futures)}
        for done, fut in enumerate(distributed.as_completed(futures), 1):
            k = index[fut.key]
            try:
                row = fut.result()
            except Exception as exc:  # a lost worker: the point's error
                row = SweepRow(k, points[k], error=f"{type(exc).__name__}: {exc}")
            rows[k] = row
            if on_row is not None:
                on_row(row)
            if progress is not None:
                progress(done / len(points))
    return [r for r in rows if r is not None]


class SweepWriter:
    """The files of a sweep in ``directory``, kept up to date as rows complete, so that an
    interrupted or killed sweep keeps its finished rows.

    While the sweep runs, the finished rows (in point order) are in ``sweep.partial.csv``
    and ``sweep.json`` says ``"complete": false`` with ``"status": "running"`` and the count
    ``"finished"``; both are rewritten atomically (a temporary sibling, then ``os.replace``)
    as rows complete, at most every ``min_interval_s`` seconds, or ten times a write's own
    time where that is longer (:meth:`add`), and on :meth:`close`.
    :meth:`close` with ``complete=True`` writes ``sweep.csv`` and removes the partial file;
    with ``complete=False`` (an interrupt) the partial file stays and ``sweep.json`` says
    ``"status": "interrupted"``. A ``sweep.csv`` exists only for a sweep that finished.
    """

    def __init__(self, directory: str | os.PathLike, summary: Mapping[str, Any], *, min_interval_s: float = 0.5):
        from pathlib import Path

        self.directory = Path(directory)
        self.summary = dict(summary)
        self.min_interval_s = float(min_interval_s)
        self.rows: dict[int, SweepRow] = {}
        self._last = -math.inf
        self._interval = self.min_interval_s  # [s] between two writes while running (add)
        self.paths = {"csv": self.directory / "sweep.csv", "partial_csv": self.directory / "sweep.partial.csv",
                      "json": self.directory / "sweep.json"}
        self._write("running")

    def add(self, row: SweepRow) -> None:
        """Keep a completed row; write the files if the interval since the last write has
        passed: ``min_interval_s``, or ten times the last write's own time where that is
        longer (each write rewrites every row: a fixed interval made a sweep of thousands of
        points rewrite its files at every row, its time growing with the square of the rows;
        so the files cost at most about a tenth of the run, and a row finished since the last
        write reaches them at the next one, or at :meth:`close`). ``min_interval_s`` = 0
        writes every row at once."""
        import time

        self.rows[row.index] = row
        now = time.monotonic()
        if now - self._last >= self._interval:
            self._write("running")
            done = time.monotonic()
            if self.min_interval_s > 0.0:  # 0: every row at once, whatever it costs
                self._interval = max(self.min_interval_s, 10.0 * (done - now))
            self._last = done

    def close(self, complete: bool) -> dict[str, Any]:
        """Write the final files; returns the summary written to ``sweep.json``."""
        return self._write("complete" if complete else "interrupted")

    def artifacts(self, status: str) -> dict[str, str]:
        keys = ("csv", "json") if status == "complete" else ("partial_csv", "json")
        return {k: str(self.paths[k]) for k in keys}

    def _write(self, status: str) -> dict[str, Any]:
        from ._io import to_json

        rows = [self.rows[k] for k in sorted(self.rows)]
        complete = status == "complete"
        csv_path = self.paths["csv" if complete else "partial_csv"]
        buf = io.StringIO(newline="")
        rows_to_csv(rows, buf)
        _atomic_write(csv_path, buf.getvalue())
        summary = {**self.summary, "complete": complete, "status": status, "finished": len(rows),
                   "rows": [r.as_dict() for r in rows], "artifacts": self.artifacts(status)}
        _atomic_write(self.paths["json"], to_json(summary, indent=2))
        if complete and self.paths["partial_csv"].exists():
            self.paths["partial_csv"].unlink()
        return summary


def _atomic_write(path: Any, text: str) -> None:
    """``path`` replaced by ``text`` at once: written to a temporary sibling, then renamed."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


#: metrics shown in the sweep table, the first present of these
TABLE_METRICS = ("force_final_N", "force_rms_error_N", "force_settling_time_s", "force_overshoot", "peak_force_N")


def table_metrics(rows: Sequence[SweepRow], count: int = 3) -> list[str]:
    """The metric names of the table: the first ``count`` of :data:`TABLE_METRICS` that some
    row has, else the first of the rows' own."""
    present = {k for r in rows for k in r.metrics}
    chosen = [k for k in TABLE_METRICS if k in present][:count]
    if not chosen:
        for r in rows:
            chosen = list(r.metrics)[:count]
            if chosen:
                break
    return chosen


def rows_to_csv(rows: Sequence[SweepRow], fh) -> None:
    """Write rows as CSV: index, one column per swept path, claims held and total, passed,
    error, then every metric (empty where a row has none; non-finite values as inf/nan)."""
    import csv

    paths = list(dict.fromkeys(p for r in rows for p in r.overrides))
    metrics = list(dict.fromkeys(m for r in rows for m in r.metrics))
    w = csv.writer(fh)
    w.writerow(["index", *paths, "claims_held", "claims_total", "passed", "error", *metrics])
    for r in rows:
        w.writerow([r.index, *(r.overrides.get(p, "") for p in paths), r.claims_held, len(r.claims), r.passed,
                    r.error or "", *(_csv_value(r.metrics.get(m, "")) for m in metrics)])


def _csv_value(v: Any) -> Any:
    if isinstance(v, (list, tuple, dict)):
        from ._io import to_json

        return to_json(v)
    return v



def _label(scenario) -> str:
    """A scenario's name for a message: its ``name`` (a task's is its file's, read on the
    instance: a property of its class), else its class's."""
    name = getattr(scenario, "name", None)
    return name if isinstance(name, str) and name else type(scenario).__name__

__all__ = [
    "Axis",
    "BACKENDS",
    "MAX_POINTS",
    "SweepRow",
    "SweepWriter",
    "build_axes",
    "grid_points",
    "linspace_axis",
    "load_scenario",
    "parse_grid",
    "parse_values",
    "rows_to_csv",
    "run_batched_points",
    "run_point",
    "run_sweep",
    "stop_error",
    "sweep_path",
    "table_metrics",
    "validate_points",
]

"""Reproduce the papers: run registered scenarios (in parallel processes), write each run's
artifacts, and return the runs in the order asked for.

Each scenario runs in its own worker process with its defaults; its artifacts are written by
the worker into a fresh directory under ``root``. The scenarios are handed to the workers
longest first (by their measured cost, :data:`_EXPECTED_SECONDS`); the runs come back
(pickled) in the order of ``names`` whatever order they ran and finished in.

:func:`compare_plants` runs each scenario on the project's plant and on another
(``sim.plant=mujoco``) and compares them claim by claim.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from ._workers import one_thread_each, worker_pool
from .errors import ConfigError
from .scenarios.base import Run, get_scenario, scenario_names


def _one(name: str, directory: str) -> tuple[Run, dict[str, str]]:
    from .report import write_run

    start, cpu = time.perf_counter(), time.process_time()
    run = get_scenario(name).run()
    run.result.metadata["wall_time_s"] = round(time.perf_counter() - start, 3)  # the run, its companions, claims
    run.result.metadata["cpu_time_s"] = round(time.process_time() - cpu, 3)  # the same, this process's CPU
    return run, write_run(run, Path(directory))


#: measured seconds of one scenario's run and artifacts (a worker's, in `reproduce --jobs 2`), used only to hand
#: the longest to the workers first (longest-processing-time scheduling: the last to finish is
#: then a short one); a scenario not listed counts as :data:`_TYPICAL_SECONDS`. Stale figures
#: change the order of the work, never its results or the order of the output.
_EXPECTED_SECONDS = {
    "park-khatib-static": 4.7, "ohkami-experiment": 4.6, "ohkami-feedback-robustness": 4.4, "siciliano-parallel": 3.8,
    "ohkami-bode": 3.6, "siciliano-comparison": 3.0, "siciliano-impedance": 2.7, "murphey-actuator-array": 2.7,
    "chiaverini-event-ii": 2.6, "park-khatib-moving": 2.6, "ohkami-2link-lqr": 2.5, "siciliano-force-regulation": 2.2,
    "siciliano-euler-vs-quaternion": 2.1, "chiaverini-equilibrium": 2.0, "siciliano-compliance": 2.0,
    "chiaverini-impact": 1.8, "chiaverini-event-i": 1.6, "park-khatib-nullspace": 1.5, "chiaverini-event-iii": 1.5,
    "ohkami-nonlinear-feedback": 1.5, "chiaverini-drift": 1.4, "demo-impedance-panda": 1.1,
    "demo-impedance-planar": 0.4,
}
_TYPICAL_SECONDS = 2.0


#: modules nearly every scenario's run, claims or artifacts import (python-control for the
#: linear models, matplotlib for the figures, pyarrow for result.parquet): imported once by
#: :func:`_share_imports` before the workers are forked, rather than once by each worker
_SHARED_MODULES = ("control", "matplotlib.pyplot", "pyarrow.parquet")


def _share_imports(context: Any) -> None:
    """Import :data:`_SHARED_MODULES` in this process when the workers are forked from it
    (``context``'s start method is "fork"), so that they inherit them; a module that is not
    installed is skipped (the run that needs it says so). Other start methods re-import in
    each worker anyway: nothing is done."""
    import importlib

    if context.get_start_method() != "fork":
        return
    for module in _SHARED_MODULES:  # pyplot chooses no backend on import: each figure's code does
        try:
            importlib.import_module(module)
        except ImportError:
            pass


def _longest_first(names: Sequence[str]) -> list[str]:
    """``names`` in the order to hand them to the workers: expected longest first, ties in
    the order given (a stable sort)."""
    return sorted(names, key=lambda n: -_EXPECTED_SECONDS.get(n, _TYPICAL_SECONDS))


def _check_names(names: Sequence[str] | None, jobs: int | None) -> list[str]:
    """The scenarios asked for (default: every registered one), each known and named once,
    and ``jobs`` checked."""
    all_names = scenario_names()
    names = list(all_names if not names else names)
    unknown = [n for n in names if n not in all_names]
    if unknown:
        raise ConfigError(f"reproduce: {unknown[0]!r} is not a scenario; known scenarios are {all_names}")
    if len(set(names)) != len(names):
        raise ConfigError(f"reproduce: a scenario is named twice in {names}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ConfigError(f"--jobs: expected a whole number >= 1, got {jobs!r}")
    return names


def reproduce(
    names: Sequence[str] | None,
    out: Path,
    *,
    jobs: int | None = None,
    on_done: Callable[[int, int, Run], None] | None = None,
) -> tuple[Path, list[tuple[Run, dict[str, str]]]]:
    """Run the scenarios ``names`` (default: every registered one) with their defaults.

    out: the parent directory; once the arguments are checked, a new ``out/reproduce`` (or a
    numbered sibling) is made and each run writes into a new ``<that>/<name>``. jobs: worker
    processes (default: the number of cores, at most the number of scenarios; 1 runs in this
    process). on_done(k, n, run) is called as each run completes (k = 1..n). Returns that
    directory and (run, artifacts) per name, in the order of ``names``."""
    from .report import fresh_dir

    names = _check_names(names, jobs)
    n_jobs = min(jobs or os.cpu_count() or 1, len(names)) if names else 1
    root = fresh_dir(Path(out) / "reproduce")
    dirs = {name: str(fresh_dir(root / name)) for name in names}
    done: dict[str, tuple[Run, dict[str, str]]] = {}
    if n_jobs <= 1:
        with one_thread_each():  # a worker's numbers (_workers)
            for k, name in enumerate(names, 1):
                done[name] = _one(name, dirs[name])
                if on_done is not None:
                    on_done(k, len(names), done[name][0])
    else:
        context = multiprocessing.get_context()
        _share_imports(context)
        with worker_pool(n_jobs, context) as pool:
            futures = {pool.submit(_one, name, dirs[name]): name for name in _longest_first(names)}
            for k, fut in enumerate(as_completed(futures), 1):
                name = futures[fut]
                done[name] = fut.result()
                if on_done is not None:
                    on_done(k, len(names), done[name][0])
    return root, [done[name] for name in names]


@dataclass
class PlantComparison:
    """One scenario on the project's plant and on another (``sim.plant``).

    scenario: its name. ours: its run on the project's plant. theirs: its run on the other
    plant, or None when that plant cannot express the scenario (``refused`` says why).
    """

    scenario: str
    ours: Run
    theirs: Run | None
    refused: str | None = None

    def claims(self) -> list[dict[str, Any]]:
        """Per claim: its name, status and value on each plant, and whether the statuses agree."""
        if self.theirs is None:
            return []
        theirs = {c.name: c for c in self.theirs.claims}
        out = []
        for c in self.ours.claims:
            other = theirs.get(c.name)
            out.append({"name": c.name, "ours": c.status, "theirs": None if other is None else other.status,
                        "value_ours": c.value, "value_theirs": None if other is None else other.value,
                        "agree": other is not None and other.status == c.status})
        return out

    @property
    def agrees(self) -> bool:
        """Every claim has the same status on both plants (a refused scenario agrees: it ran on one)."""
        return all(c["agree"] for c in self.claims())

    def as_dict(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "refused": self.refused, "claims": self.claims(),
                "stop_theirs": None if self.theirs is None or self.theirs.stop is None else dict(self.theirs.stop)}


def _pair(name: str, plant: str) -> PlantComparison:
    from .scenarios.overrides import apply_overrides

    ours = get_scenario(name).run()
    try:
        other = apply_overrides(get_scenario(name), {"sim.plant": plant})
        theirs = other.run()
    except ConfigError as exc:  # the other plant cannot express this scenario: the reason, verbatim
        return PlantComparison(name, ours, None, str(exc))
    return PlantComparison(name, ours, theirs)


def compare_plants(
    names: Sequence[str] | None,
    plant: str,
    *,
    jobs: int | None = None,
    on_done: Callable[[int, int, PlantComparison], None] | None = None,
) -> list[PlantComparison]:
    """Run the scenarios ``names`` (default: every registered one) with their defaults on
    the project's plant and on ``plant`` (``sim.plant``, e.g. "mujoco"), in ``jobs`` worker
    processes, and compare them claim by claim. A scenario the other plant cannot express
    is reported with the reason it gives. Returns one comparison per name, in order."""
    from .sim.mujoco_plant import PLANT_CHOICES

    if plant not in PLANT_CHOICES or plant == "forcecontrol":
        raise ConfigError(f"--plant: expected one of {[p for p in PLANT_CHOICES if p != 'forcecontrol']}, got {plant!r}")
    names = _check_names(names, jobs)
    n_jobs = min(jobs or os.cpu_count() or 1, len(names)) if names else 1
    done: dict[str, PlantComparison] = {}
    if n_jobs <= 1:
        with one_thread_each():
            for k, name in enumerate(names, 1):
                done[name] = _pair(name, plant)
                if on_done is not None:
                    on_done(k, len(names), done[name])
    else:
        with worker_pool(n_jobs) as pool:
            futures = {pool.submit(_pair, name, plant): name for name in _longest_first(names)}
            for k, fut in enumerate(as_completed(futures), 1):
                done[futures[fut]] = fut.result()
                if on_done is not None:
                    on_done(k, len(names), done[futures[fut]])
    return [done[name] for name in names]

"""Reproduce the papers: run registered scenarios (in parallel processes), write each run's
artifacts, and return the runs in the order asked for.

Each scenario runs in its own worker process with its defaults; its artifacts are written by
the worker into a fresh directory under ``root``; the runs come back (pickled) in the order
of ``names`` whatever order they finish in.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Sequence

from .errors import ConfigError
from .scenarios.base import Run, get_scenario, scenario_names


def _one(name: str, directory: str) -> tuple[Run, dict[str, str]]:
    from .report import write_run

    run = get_scenario(name).run()
    return run, write_run(run, Path(directory))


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

    all_names = scenario_names()
    names = list(all_names if not names else names)
    unknown = [n for n in names if n not in all_names]
    if unknown:
        raise ConfigError(f"reproduce: {unknown[0]!r} is not a scenario; known scenarios are {all_names}")
    if len(set(names)) != len(names):
        raise ConfigError(f"reproduce: a scenario is named twice in {names}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ConfigError(f"--jobs: expected a whole number >= 1, got {jobs!r}")
    n_jobs = min(jobs or os.cpu_count() or 1, len(names)) if names else 1
    root = fresh_dir(Path(out) / "reproduce")
    dirs = {name: str(fresh_dir(root / name)) for name in names}
    done: dict[str, tuple[Run, dict[str, str]]] = {}
    if n_jobs <= 1:
        for k, name in enumerate(names, 1):
            done[name] = _one(name, dirs[name])
            if on_done is not None:
                on_done(k, len(names), done[name][0])
    else:
        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            futures = {pool.submit(_one, name, dirs[name]): name for name in names}
            for k, fut in enumerate(as_completed(futures), 1):
                name = futures[fut]
                done[name] = fut.result()
                if on_done is not None:
                    on_done(k, len(names), done[name][0])
    return root, [done[name] for name in names]

"""`forcecontrol reproduce` as a user runs it: the command's wall time and where it goes.

Runs ``python -m forcecontrol.cli reproduce --jobs N --json --out TMP`` as a subprocess and
prints its wall time, the CPU time of it and its workers, each scenario's own time (the run,
its companions and claims: wall from the command's progress lines, CPU from its
``summary.json``, ``metadata.cpu_time_s``), their sums, and what is beyond them (the
interpreter's start and imports, the artifacts and figures each worker writes, the report,
the wait for the last scenario). The start-up is also measured alone: a fresh interpreter
that imports the command and registers every scenario. Other work on the machine inflates
the wall times; the CPU times are the figures to compare between runs.

With ``--artifacts NAME ...`` it runs those scenarios in this process instead and splits
what writing each run's directory costs (CPU): result.npz, result.csv, result.parquet, the
standard figure, the scenario's figures (made, then saved) and summary.json's text; with
``--repeat N`` each is written N times and the least CPU kept (other work on the machine
only ever adds time: the minimum is the figure to compare between code versions).

With ``--against SRC`` it runs this code's ``reproduce`` and that of another source tree
(``SRC``, the ``src`` directory of a checkout of other code, first on ``PYTHONPATH``) in
turn, ``--pairs`` times, and prints each pair's wall and CPU times and their ratio: the
machine's speed changes between hours, and only runs made in turn compare. The other code
gets ``--jobs`` only when ``--against-jobs`` is given (code older than the option takes none
and runs its scenarios one after the other); each run's claims are counted, so that a pair
whose runs disagree is seen.

    python benchmarks/bench_reproduce.py [--jobs 2] [--top 12]
    python benchmarks/bench_reproduce.py --artifacts ohkami-bode siciliano-parallel [--repeat 3]
    git worktree add --detach ../old REV
    python benchmarks/bench_reproduce.py --jobs 2 --against ../old/src [--against-jobs 2] [--pairs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

LINE = re.compile(r"^\[(\d+)/(\d+)\] (\S+): .*\(([\d.]+) s\)$")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def startup_seconds() -> float:
    """A fresh interpreter importing the command line and registering every scenario [s]."""
    code = "import forcecontrol.cli; from forcecontrol.scenarios.base import scenario_names; scenario_names()"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--top", type=int, default=12, help="scenarios to list, longest first")
    ap.add_argument("--artifacts", nargs="+", metavar="NAME", help="split the artifacts' CPU of these scenarios")
    ap.add_argument("--repeat", type=int, default=1, help="with --artifacts: writes of each file, the least CPU kept")
    ap.add_argument("--against", metavar="SRC", help="another checkout's src directory, run in turn with this code")
    ap.add_argument("--against-jobs", type=int, default=None, help="with --against: the other code's --jobs (default: none given)")
    ap.add_argument("--pairs", type=int, default=2, help="with --against: runs of each, in turn")
    args = ap.parse_args()
    if args.repeat < 1:
        sys.exit(f"--repeat: expected a whole number of at least 1, got {args.repeat}")
    if args.artifacts:
        artifacts(args.artifacts, args.repeat)
        return
    if args.against is not None:
        against(args.jobs, args.against, args.against_jobs, args.pairs)
        return
    env = {**os.environ, "MPLBACKEND": "Agg"}
    start = startup_seconds()
    with tempfile.TemporaryDirectory() as out:
        cpu0, t0 = _children_cpu(), time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "forcecontrol.cli", "reproduce", "--jobs", str(args.jobs),
                            "--out", out, "--json"], capture_output=True, text=True, env=env)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
        if r.returncode not in (0, 1):
            sys.exit(f"reproduce failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
        report = json.loads(r.stdout)
        cpus = {s["scenario"]: _run_cpu(s["artifacts"].get("summary")) for s in report["scenarios"]}
    counts = report["counts"]
    times = {m.group(3): float(m.group(4)) for m in map(LINE.match, r.stderr.splitlines()) if m}
    total, total_cpu = sum(times.values()), sum(c for c in cpus.values() if c is not None)
    print(f"forcecontrol reproduce --jobs {args.jobs}: {wall:.1f} s wall, {cpu:.1f} s CPU "
          f"({counts['reproduced']} reproduced, {counts['deviates']} deviate, {counts['fails']} fail)")
    print(f"  scenarios' own time (run, companions, claims): {total:.1f} s wall in all, {total / args.jobs:.1f} s "
          f"over {args.jobs} workers, beyond it: {wall - total / args.jobs:.1f} s; {total_cpu:.1f} s CPU in all, "
          f"beyond it (start-up, artifacts and figures, report): {cpu - total_cpu:.1f} s CPU")
    print(f"  start-up alone (interpreter, imports, every scenario registered): {start:.1f} s")
    print(f"  {'scenario':36s} {'wall':>8s} {'CPU':>8s}")
    for name, s in sorted(times.items(), key=lambda kv: -kv[1])[: args.top]:
        c = cpus.get(name)
        print(f"  {name:36s} {s:6.1f} s {'—' if c is None else f'{c:6.1f} s':>8s}")


def _timed_reproduce(pythonpath: str | None, jobs: int | None) -> tuple[float, float, dict]:
    """(wall [s], CPU of it and its workers [s], the claims' counts) of one ``reproduce`` of
    the code first on ``pythonpath`` (None: this installation's), with ``--jobs`` if given."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if pythonpath is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (pythonpath, env.get("PYTHONPATH"))))
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "forcecontrol.cli", "reproduce", "--out", out]
        if jobs is not None:
            cmd += ["--jobs", str(jobs)]
        cpu0, t0 = _children_cpu(), time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if r.returncode not in (0, 1):
        sys.exit(f"reproduce ({pythonpath or 'this code'}) failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
    counts = re.search(r"claims: (\d+) reproduced, (\d+) deviate.*?, (\d+) fail", r.stdout + r.stderr)
    return wall, cpu, ({} if counts is None else dict(zip(("reproduced", "deviate", "fail"), map(int, counts.groups()))))


def against(jobs: int, src: str, other_jobs: int | None, pairs: int) -> None:
    """This code's ``reproduce --jobs jobs`` and the code at ``src``'s, in turn, ``pairs`` times."""
    if pairs < 1:
        sys.exit(f"--pairs: expected a whole number of at least 1, got {pairs}")
    if not os.path.isfile(os.path.join(src, "forcecontrol", "cli.py")):
        sys.exit(f"--against: expected a source directory holding forcecontrol/cli.py, got {src!r}")
    src = os.path.abspath(src)
    other = "" if other_jobs is None else f" --jobs {other_jobs}"
    print(f"forcecontrol reproduce --jobs {jobs} (this code) and reproduce{other} ({src}), in turn")
    ratios = []
    for i in range(pairs):
        ours, theirs = _timed_reproduce(None, jobs), _timed_reproduce(src, other_jobs)
        ratios.append(ours[0] / theirs[0])
        print(f"  pair {i + 1}: {ours[0]:.1f} s wall, {ours[1]:.1f} s CPU {ours[2]} against {theirs[0]:.1f} s wall, "
              f"{theirs[1]:.1f} s CPU {theirs[2]}: {ratios[-1]:.3f}x")
    print(f"  wall ratio: {min(ratios):.3f}-{max(ratios):.3f}x over {pairs} pairs")


def artifacts(names: list[str], repeat: int = 1) -> None:
    """Per scenario, the CPU seconds of each file its run's directory gets, as report.write_run
    writes them (the run itself is not counted): the least of ``repeat`` writes."""
    import matplotlib

    matplotlib.use("Agg")
    from forcecontrol._io import to_json
    from forcecontrol.analysis.plots import drawn_at_png_dpi, save_figure
    from forcecontrol.scenarios.base import get_scenario

    parts = ("npz", "csv", "parquet", "figure", "figures made", "saved", "summary")
    print(f"  {'scenario':32s}" + "".join(f"{p:>14s}" for p in parts) + f"{'all':>9s}")
    totals = dict.fromkeys(parts, 0.0)
    with tempfile.TemporaryDirectory() as out:
        for name in names:
            run, cpu = get_scenario(name).run(), {}

            def timed(part, write):
                start = time.process_time()
                value = write()
                cpu[part] = min(cpu.get(part, float("inf")), time.process_time() - start)
                return value

            for attempt in range(repeat):  # each write into a folder of its own: the writers never overwrite
                folder = os.path.join(out, name, str(attempt))
                os.makedirs(folder)
                timed("npz", lambda: run.result.to_npz(os.path.join(folder, "result.npz")))
                timed("csv", lambda: run.result.to_csv(os.path.join(folder, "result.csv")))
                timed("parquet", lambda: run.result.to_parquet(os.path.join(folder, "result.parquet")))
                with drawn_at_png_dpi():
                    timed("figure", lambda: run.result.plot(os.path.join(folder, "figure.png")))
                    figs = timed("figures made", lambda: run.scenario.figures(run.result, run.companions))
                    timed("saved", lambda: [save_figure(f, os.path.join(folder, f"{k}.png")) for k, f in figs.items()])
                timed("summary", lambda: to_json(run.as_dict({}), indent=2))
            for part in parts:
                totals[part] += cpu[part]
            print(f"  {name:32s}" + "".join(f"{cpu[p]:12.2f} s" for p in parts) + f"{sum(cpu.values()):7.2f} s")
    print(f"  {'all':32s}" + "".join(f"{totals[p]:12.2f} s" for p in parts) + f"{sum(totals.values()):7.2f} s")


def _run_cpu(summary: str | None) -> float | None:
    """The CPU seconds of a scenario's run, companions and claims from its summary.json."""
    if summary is None or not os.path.exists(summary):
        return None
    with open(summary, encoding="utf-8") as fh:
        value = json.load(fh).get("metadata", {}).get("cpu_time_s")
    return None if value is None else float(value)


if __name__ == "__main__":
    main()

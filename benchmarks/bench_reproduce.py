"""`forcecontrol reproduce` as a user runs it: the command's wall time and where it goes.

Runs ``python -m forcecontrol.cli reproduce --jobs N --json --out TMP`` as a subprocess and
prints its wall time, the CPU time of it and its workers, each scenario's own time (the run
and its companions, from the command's progress lines), their sum over N workers, and what
is beyond that sum (the interpreter's start and imports, the artifacts and figures each
worker writes, the report, the wait for the last scenario). The start-up is also measured
alone: a fresh interpreter that imports the command and registers every scenario.

    python benchmarks/bench_reproduce.py [--jobs 2] [--top 12]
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
    args = ap.parse_args()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    start = startup_seconds()
    with tempfile.TemporaryDirectory() as out:
        cpu0, t0 = _children_cpu(), time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "forcecontrol.cli", "reproduce", "--jobs", str(args.jobs),
                            "--out", out, "--json"], capture_output=True, text=True, env=env)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if r.returncode not in (0, 1):
        sys.exit(f"reproduce failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
    counts = json.loads(r.stdout)["counts"]
    times = {m.group(3): float(m.group(4)) for m in map(LINE.match, r.stderr.splitlines()) if m}
    total = sum(times.values())
    print(f"forcecontrol reproduce --jobs {args.jobs}: {wall:.1f} s wall, {cpu:.1f} s CPU "
          f"({counts['reproduced']} reproduced, {counts['deviates']} deviate, {counts['fails']} fail)")
    print(f"  scenarios' own time: {total:.1f} s in all, {total / args.jobs:.1f} s over {args.jobs} workers; "
          f"beyond it: {wall - total / args.jobs:.1f} s")
    print(f"  start-up alone (interpreter, imports, every scenario registered): {start:.1f} s")
    for name, s in sorted(times.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"  {name:36s} {s:6.1f} s")


if __name__ == "__main__":
    main()

"""A sweep of demo-impedance-planar, claims included: the scalar path against the batched one.

The batched path runs every point (``--points``, default 1000: K_Pp x surface stiffness x
seed) as ``forcecontrol sweep`` runs it, in ``--workers`` processes. The scalar path runs a
subset (``--scalar-subset`` points spread over the grid, one process, one after the other) and
is EXTRAPOLATED to all the points: its time per point x points / workers (the pool of the
scalar sweep divides the work evenly; its start-up is not counted, in its favour). The
scalar rows of the subset are compared with the batched rows of the same points: claims
equal, and the largest relative difference of a metric. The subset runs twice: each point
alone as ``forcecontrol sweep`` runs a point it cannot batch (``run_point``: the scenario's
own run, which takes the compiled loop of ``sim.batched`` for this set-up), then on the
reference loop, ``simulate``'s (what a point of any set-up outside the compiled loop's
structure runs); the batched rows are compared with the reference loop's.

    python benchmarks/bench_sweep.py [--points 1000] [--scalar-subset 8] [--workers 2]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from forcecontrol.sweep import run_point, run_sweep

NAME = "demo-impedance-planar"


def grid(points: int) -> list[dict]:
    """``points`` overrides (exactly that many): K_Pp x surface.stiffness x seed, about
    evenly, the grid cut after its first ``points`` points where it has more."""
    seeds = 10 if points >= 100 else 1
    side = max(1, int(round(math.sqrt(points / seeds))))
    kp = np.linspace(500.0, 2000.0, side)
    ks = np.linspace(5e3, 2e4, max(1, math.ceil(points / (seeds * side))))
    out = [{"controller.K_Pp": float(a), "surface.stiffness": float(b), "seed": s} for a in kp for b in ks
           for s in range(seeds)]
    return out[:points]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--scalar-subset", type=int, default=8)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    if args.points < 1:
        raise SystemExit(f"--points: expected a whole number of at least 1, got {args.points}")
    points = grid(args.points)
    n = len(points)
    report: dict = {}
    t0 = time.perf_counter()
    rows = run_sweep(NAME, points, workers=args.workers, report=report)
    t_batched = time.perf_counter() - t0
    subset = sorted({int(i) for i in np.linspace(0, n - 1, min(args.scalar_subset, n))})
    run_point(NAME, subset[0], points[subset[0]])  # its imports and kernels loaded, as in a worker
    t0 = time.perf_counter()
    for i in subset:
        run_point(NAME, i, points[i])
    t_compiled_point = (time.perf_counter() - t0) / len(subset)
    t_compiled = t_compiled_point * n / args.workers
    # the scalar reference: each point alone on the reference loop (not Scenario.simulate's
    # compiled one, which is the batched loop for a single variant)
    import forcecontrol.sim.batched as batched

    batched.compiled_run = lambda scenario, setup: None
    t0 = time.perf_counter()
    scalar = [run_point(NAME, i, points[i]) for i in subset]
    t_scalar_point = (time.perf_counter() - t0) / len(subset)
    t_scalar = t_scalar_point * n / args.workers
    same_claims = all(rows[i].claims == s.claims and rows[i].error == s.error for i, s in zip(subset, scalar))
    worst = max((abs(rows[i].metrics[k] - v) / max(abs(v), 1e-300) for i, s in zip(subset, scalar)
                 for k, v in s.metrics.items() if isinstance(v, float) and v != 0.0), default=0.0)
    print(f"{NAME}: {n} points, {args.workers} workers, claims and metrics included")
    print(f"  path: {report['path']}; points re-run on the scalar path: {len(report.get('scalar_points', []))}")
    print(f"  batched, all {n} points:               {t_batched:8.1f} s")
    print(f"  each point alone, compiled loop, {len(subset)} points measured: {t_compiled_point:6.3f} s a point on one "
          f"core, extrapolated to {n} points on {args.workers} workers: {t_compiled:8.1f} s")
    print(f"  each point alone, reference loop, {len(subset)} points measured: {t_scalar_point:6.2f} s a point on one "
          f"core, extrapolated to {n} points on {args.workers} workers: {t_scalar:8.1f} s")
    print(f"  speed-up of the batched path: {t_compiled / t_batched:.1f}x the points alone on the compiled loop, "
          f"{t_scalar / t_batched:.1f}x on the reference loop")
    print(f"  the subset's rows: claims {'equal' if same_claims else 'DIFFERENT'}, largest relative metric "
          f"difference {worst:.2g}")
    print(f"  points with every claim holding: {sum(r.passed for r in rows)}/{n}")


if __name__ == "__main__":
    main()

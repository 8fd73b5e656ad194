"""Timing several candidates side by side in one process: the candidates take turns, a
batch of calls each per round, so that a change of load on the machine (other processes,
frequency scaling) falls on all of them alike; each figure is the median of its per-call
times over all rounds. Report ratios of these medians, not absolute times."""

from __future__ import annotations

import time
from typing import Callable, Mapping

import numpy as np


def interleaved_medians(candidates: Mapping[str, Callable[[], object]], rounds: int = 40, batch: int = 250,
                        warmup: int = 200) -> dict[str, dict[str, float]]:
    """name → {"median_us", "p99_us"} of one call of each candidate, interleaved by rounds."""
    for fn in candidates.values():
        for _ in range(warmup):
            fn()
    clock = time.perf_counter_ns
    samples: dict[str, list[np.ndarray]] = {name: [] for name in candidates}
    for _ in range(rounds):
        for name, fn in candidates.items():
            t = np.empty(batch)
            for i in range(batch):
                t0 = clock()
                fn()
                t[i] = clock() - t0
            samples[name].append(t)
    out = {}
    for name, parts in samples.items():
        us = np.concatenate(parts) / 1e3
        out[name] = {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99))}
    return out

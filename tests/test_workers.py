"""The worker processes of reproduce and sweep run one native thread per pool (BLAS,
OpenMP), whether forked or spawned: _workers.py says why; the calling process's limits are
restored after a block run as a worker's. Each test first gives the calling process two
threads (``make test`` starts it with one), so that a missing limit shows."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from forcecontrol._workers import one_thread_each, worker_pool

_METHODS = [m for m in ("fork", "spawn") if m in multiprocessing.get_all_start_methods()]


def _threads() -> dict[str, int]:
    """Each loaded native thread pool's number of threads in this process (numpy and scipy
    loaded)."""
    import scipy.linalg

    np.ones(1).dot(np.ones(1))
    scipy.linalg.solve(np.eye(2), np.ones(2))
    return {info["filepath"]: info["num_threads"] for info in threadpool_info()}


@pytest.mark.parametrize("method", _METHODS)
def test_a_worker_runs_one_thread_per_native_pool_and_a_plain_one_does_not(method, monkeypatch):
    """A spawned worker loads its libraries itself, under the parent's variables: they ask
    for two threads, so that only the worker's own limit can make them one."""
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(name, "2")
    context = multiprocessing.get_context(method)
    with threadpool_limits(limits=2):
        with ProcessPoolExecutor(1, mp_context=context) as pool:
            plain = pool.submit(_threads).result()
        with worker_pool(1, context) as pool:
            limited = pool.submit(_threads).result()
    assert 2 in plain.values(), plain  # the control: without the limit, two threads
    assert limited and set(limited.values()) == {1}, limited


def test_a_block_run_as_a_worker_is_limited_and_the_limits_restored_after():
    with threadpool_limits(limits=2):
        before = _threads()
        assert 2 in before.values(), before
        with one_thread_each():
            assert set(_threads().values()) == {1}
        assert _threads() == before

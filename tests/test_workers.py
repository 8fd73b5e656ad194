"""The worker processes of reproduce and sweep run one native thread per pool (BLAS,
OpenMP): _workers.py says why; the calling process's limits are restored after a block run
as a worker's."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_info

from forcecontrol._workers import one_thread_each, worker_pool


def _threads() -> dict[str, int]:
    """Each loaded native thread pool's number of threads in this process (numpy loaded)."""
    np.ones(1).dot(np.ones(1))
    return {info["filepath"]: info["num_threads"] for info in threadpool_info()}


def test_a_worker_runs_one_thread_per_native_pool():
    with worker_pool(1) as pool:
        threads = pool.submit(_threads).result()
    assert threads and set(threads.values()) == {1}, threads


def test_a_block_run_as_a_worker_is_limited_and_the_limits_restored_after():
    before = _threads()
    with one_thread_each():
        assert set(_threads().values()) == {1}
    assert _threads() == before


def test_without_the_limit_a_forked_worker_has_its_parents_threads():
    """The control of the first test: a plain pool's worker, forked from a parent of two
    BLAS threads, has two (so the first test sees the limit, not a default)."""
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing

    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=2), ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        threads = pool.submit(_threads).result()
    with threadpool_limits(limits=2), worker_pool(1, multiprocessing.get_context("fork")) as pool:
        limited = pool.submit(_threads).result()
    assert 2 in threads.values(), threads
    assert set(limited.values()) == {1}, limited

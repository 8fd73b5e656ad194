"""The worker processes of ``reproduce`` and ``sweep`` (private): one core each, so one
thread each for the native thread pools (OpenBLAS's, OpenMP's).

OpenBLAS (numpy's and scipy's) splits a large enough product (a gain design's matrices, a
time response over thousands of samples) over every core of the machine, then keeps its
helper threads spinning for about 0.1 s in case another such call follows. In a pool of one
worker per core, that spinning runs on the core another worker computes on: over
``forcecontrol reproduce --jobs 2`` a few seconds of CPU, taken from the other worker (a
single run shows it as CPU time above its wall time: 3.0 s of CPU in 2.7 s for
ohkami-2link-lqr, 2.8 s in 2.4 s for siciliano-impedance). Limited to one thread, the
products of the scenarios give the same numbers (every result of ``forcecontrol reproduce``
compared equal, bit for bit, to a run with OpenBLAS's default threads); and a worker's
numbers cannot depend on how many cores the machine has, which a product split along a
long sum would make them do.

A worker sets the thread variables for the libraries it loads later and limits those it has
loaded (a forked worker inherits its parent's numpy and scipy; a spawned one loads numpy in
its initializer); :func:`one_thread_each` limits a block of the calling process and restores
its limits after. Dask's workers (``sweep --backend dask``) are started by its nanny with
``OPENBLAS_NUM_THREADS=1`` and ``OMP_NUM_THREADS=1`` already (dask.distributed's default
``nanny.pre-spawn-environ``).
"""

from __future__ import annotations

import contextlib
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Iterator

#: the limits set in this worker process by :func:`_limit_this_worker` (kept: dropping the
#: object does not undo them, but it is what restores them where that is wanted)
_LIMITS: list[Any] = []


#: the variables that set a native thread pool's size where a library is loaded after them
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _limit_this_worker() -> None:
    """A pool's initializer: one thread for every native thread pool of this process, those
    loaded already (a forked worker's: its parent's numpy and scipy) and those loaded later
    (a spawned worker loads numpy here, then its tasks load the rest)."""
    os.environ.update(dict.fromkeys(_THREAD_VARIABLES, "1"))
    import numpy  # noqa: F401 - loaded under the variables: its OpenBLAS starts with one thread
    from threadpoolctl import threadpool_limits

    _LIMITS.append(threadpool_limits(limits=1))


def worker_pool(max_workers: int, mp_context: Any = None) -> ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``max_workers`` processes, each limited to one native
    thread per pool (the module docstring says why). threadpoolctl is imported here first,
    so that a broken install fails here, by name, not in every worker as a dead pool."""
    import threadpoolctl  # noqa: F401

    return ProcessPoolExecutor(max_workers=max_workers, mp_context=mp_context, initializer=_limit_this_worker)


@contextlib.contextmanager
def one_thread_each() -> Iterator[None]:
    """Within: this process's native thread pools limited to one thread, as a worker's are
    (so that work run in the calling process gives a worker's numbers); restored on exit.
    It limits the libraries loaded when it is entered (numpy's and scipy's OpenBLAS are,
    wherever a scenario has been made)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield

"""The Dask backend of ``sweep`` on a real ``dask.distributed`` local cluster (worker
processes, the scheduler's own protocol), against the local process pool."""

from __future__ import annotations

import pytest

pytest.importorskip("dask.distributed")

from forcecontrol.sweep import run_sweep  # noqa: E402

FAST = "demo-impedance-planar"


def test_dask_local_cluster_gives_the_rows_of_the_local_backend_in_point_order():
    points = [{"sim.duration": 0.7, "controller.K_Pp": k} for k in (800.0, 1600.0)]
    on_dask = run_sweep(FAST, points, backend="dask", workers=2)
    local = run_sweep(FAST, points, backend="local", workers=1)
    assert [r.index for r in on_dask] == [0, 1]
    assert [r.overrides for r in on_dask] == points
    for d, loc in zip(on_dask, local):
        assert d.error is None, d.error
        assert d.claims == loc.claims
        # the same simulation in another process (the local backend may take the batched path,
        # equal to the scalar one to round-off: tests/sim/test_batched.py)
        assert d.metrics.keys() == loc.metrics.keys()
        for key, value in loc.metrics.items():
            if isinstance(value, float):
                assert d.metrics[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key
            else:
                assert d.metrics[key] == value, key

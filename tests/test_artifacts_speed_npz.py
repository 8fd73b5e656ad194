"""result.npz is written at a faster zlib level than numpy's savez_compressed (sim/result.py,
_write_npz): numpy reads it as the archive savez_compressed writes, every array bit for bit."""

from __future__ import annotations

import io

import numpy as np

from forcecontrol.sim.result import Column, Result, _write_npz


def test_numpy_reads_the_archive_as_savez_compressed_s_array_for_array():
    rng = np.random.default_rng(3)
    arrays = {"t": np.linspace(0.0, 1.0, 11), "q": rng.standard_normal((11, 3)),
              "bits": rng.integers(0, 2**64, size=(11, 2), dtype=np.uint64).view(np.float64),  # NaNs with payloads
              "flag": np.array([True, False] * 5 + [True]), "ctrl.link.f_hat": np.full((11, 1), -0.0),
              "__meta__": np.array('{"units": {}}')}
    ours, numpys = io.BytesIO(), io.BytesIO()
    _write_npz(ours, arrays)
    np.savez_compressed(numpys, **arrays)
    with np.load(io.BytesIO(ours.getvalue()), allow_pickle=False) as a, np.load(io.BytesIO(numpys.getvalue()), allow_pickle=False) as b:
        assert a.files == b.files == list(arrays)
        for name in arrays:
            assert a[name].dtype == b[name].dtype and a[name].shape == b[name].shape
            assert a[name].tobytes() == b[name].tobytes(), name


def test_a_result_comes_back_from_its_npz_whole(tmp_path):
    t = np.array([0.0, 0.5, 1.0])
    result = Result(t=t, columns={"q": Column(np.array([[0.1, np.nan], [-0.0, 1e-300], [np.inf, 2.0]]), "rad", ("1", "2"))},
                    metadata={"seed": 4, "scenario_name": "x"}, stop={"time": 1.0, "cause": "c", "kind": "diverged"})
    back = Result.from_npz(result.to_npz(tmp_path / "r.npz"))
    assert back.t.tobytes() == t.tobytes() and back["q"].tobytes() == result["q"].tobytes()
    assert back.unit("q") == "rad" and back.columns["q"].labels == ("1", "2")
    assert back.metadata == result.metadata and back.stop == result.stop

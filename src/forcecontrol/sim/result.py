"""The outcome of a simulation: time series with units, and metadata.

Columns are named and carry a unit and per-component labels, e.g. ``q`` (rad), ``tau_cmd``
(N m), ``p_<frame>`` (m), ``quat_<frame>`` (scalar first), ``h_true_<contact>`` and
``h_meas_<sensor>`` (N, N m; the wrench the robot exerts, in W), ``h_d`` and ``p_d``,
``ctrl.<internal>``.
"""

from __future__ import annotations

import csv
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._io import open_new, plain, to_json
from ..errors import ConfigError, UnknownNameError


@dataclass(frozen=True)
class Column:
    """values: (T, k) samples; unit: SI unit; labels: (k,) component names."""

    values: np.ndarray
    unit: str
    labels: tuple[str, ...]


@dataclass
class Result:
    """Time series of one simulation.

    t: (T,) sample times [s]; columns: name → :class:`Column`; metadata: the scenario as
    data, seed, package versions, the plan of the run; stop: None for a complete run, else
    the event that ended it, ``{"time": [s], "cause": one line, "kind": "safety-stop" or
    "diverged"}``: the Result then holds the control instants before the event only.
    """

    t: np.ndarray
    columns: dict[str, Column]
    metadata: dict[str, Any] = field(default_factory=dict)
    stop: dict[str, Any] | None = None

    @property
    def stopped(self) -> bool:
        """Whether the run ended before its duration (a safety stop or a divergence)."""
        return self.stop is not None

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name].values
        except KeyError:
            raise UnknownNameError(f"column: {name!r} is not in this result; columns are {sorted(self.columns)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def unit(self, name: str) -> str:
        return self.columns[name].unit

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0

    # -- metrics and plots -------------------------------------------------------------
    def metrics(self) -> dict[str, float]:
        """The standard metrics of the run's primary force channel (see analysis.metrics).
        A stopped run's metrics are those of its data up to the event; none when it has
        fewer than two samples or they are not defined on so short a record."""
        from ..analysis.metrics import standard_metrics

        if self.stop is None:
            return standard_metrics(self)
        if self.t.size < 2:
            return {}
        try:
            return standard_metrics(self)
        except (ValueError, IndexError, ArithmeticError):  # a metric undefined on a truncated record
            return {}

    def plot(self, path: str | Path | None = None):
        """The standard figure: force against desired, position against desired, torques."""
        from ..analysis.plots import plot_result

        return plot_result(self, path)

    # -- files -------------------------------------------------------------------------
    def _flat(self) -> tuple[list[str], np.ndarray]:
        names = ["t"]
        blocks = [self.t[:, None]]
        for name, col in self.columns.items():
            names += [f"{name}[{lab}]" for lab in col.labels]
            blocks.append(col.values.reshape(len(self.t), -1))
        return names, np.hstack(blocks)

    def to_csv(self, path: str | Path) -> Path:
        """One column per component under one header row, ``name[label] [unit]`` (``t [s]``;
        the unit left out where a column has none), so that ``pandas.read_csv`` reads every
        column as numbers as it is."""
        path = Path(path)
        names, data = self._flat()
        units = ["s"] + [col.unit for col in self.columns.values() for _ in col.labels]
        header = [f"{n} [{u}]" if u else n for n, u in zip(names, units)]
        with open_new(path, "x", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            if data.dtype.kind == "f" and data.dtype.itemsize <= 8:  # doubles and narrower: their reprs as doubles
                _write_float_rows(fh, data)
            else:  # pragma: no cover - every column of a simulation is real
                w.writerows(data.tolist())
        return path

    def to_npz(self, path: str | Path) -> Path:
        path = Path(path)
        arrays: dict[str, np.ndarray] = {"t": self.t}
        arrays.update({name: col.values for name, col in self.columns.items()})
        meta = {
            "units": {n: c.unit for n, c in self.columns.items()},
            "labels": {n: list(c.labels) for n, c in self.columns.items()},
            "metadata": self.metadata,
            "stop": self.stop,
        }
        with open_new(path, "xb") as fh:
            _write_npz(fh, {**arrays, "__meta__": np.array(to_json(meta))})
        return path

    @classmethod
    def from_npz(cls, path: str | Path) -> "Result":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["__meta__"]))
            cols = {
                n: Column(z[n], meta["units"][n], tuple(meta["labels"][n])) for n in meta["units"]
            }
            return cls(t=z["t"], columns=cols, metadata=meta["metadata"], stop=meta.get("stop"))

    def to_parquet(self, path: str | Path) -> Path:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ConfigError(
                "to_parquet: needs pyarrow; install the extra with `pip install forcecontrol[parquet]`"
            ) from None
        path = Path(path)
        names, data = self._flat()
        units = ["s"] + [col.unit for col in self.columns.values() for _ in col.labels]
        # each column an Arrow float64 array on a contiguous copy of its values: the table
        # pa.table({name: data[:, i]}) makes, the same file byte for byte, without pyarrow's
        # check of each column for a pandas object, which imports pandas (≈ 0.35 s) unasked
        columns = np.ascontiguousarray(data.T, dtype=np.float64)
        table = pa.Table.from_arrays(
            [pa.Array.from_buffers(pa.float64(), len(col), [None, pa.py_buffer(col)]) for col in columns], names=names)
        meta = {b"forcecontrol": to_json({"units": dict(zip(names, units)), "metadata": self.metadata}).encode()}
        with open_new(path, "xb") as fh:
            pq.write_table(table.replace_schema_metadata(meta), fh)
        return path

    def summary(self, claims: Sequence[Any] = ()) -> dict[str, Any]:
        """A JSON-ready summary: metrics, claims, metadata and the stop (None when the
        run is complete)."""
        return {
            "metrics": self.metrics(),
            "claims": [c.as_dict() for c in claims],
            "stop": plain(self.stop),
            "metadata": plain(self.metadata),
        }


#: rows of result.csv formatted and written at a time by :func:`_write_float_rows`
_CSV_ROWS_PER_WRITE = 2000


def _write_float_rows(fh, data: np.ndarray) -> None:
    """The rows of the real array ``data`` (T, n) to ``fh`` as ``csv.writer`` writes them,
    byte for byte, in about 60 % of its time: csv.writer writes a float as its
    ``repr`` (the shortest digits that read back to the same double: ``nan``, ``inf``,
    ``-0.0``, ``1e-05`` included), never quoted (no repr holds a comma, quote or line
    break), fields joined by "," and each row ended by "\\r\\n"; here those strings are
    joined directly, a block of rows per write. A column whose doubles are one value, bit
    for bit (about 40 % of the columns of a run: references, unused axes), is formatted
    once."""
    values = np.ascontiguousarray(data, dtype=np.float64)
    if not values.size:  # no rows, or rows of no field (each an empty line)
        fh.write("\r\n" * values.shape[0])
        return
    bits = values.view(np.uint64)
    first = values[0].tolist()
    constant = [repr(first[j]) if same else None for j, same in enumerate((bits == bits[0]).all(axis=0).tolist())]
    for start in range(0, values.shape[0], _CSV_ROWS_PER_WRITE):
        block = values[start:start + _CSV_ROWS_PER_WRITE]
        rows = block.shape[0]
        columns = [[text] * rows if text is not None else list(map(repr, block[:, j].tolist()))
                   for j, text in enumerate(constant)]
        fh.write("".join([",".join(row) + "\r\n" for row in zip(*columns)]))


#: zlib's level for result.npz (numpy's savez_compressed uses 6): on the runs of
#: ``forcecontrol reproduce`` level 1 writes them in 56 % of the time for files 1 % larger
#: (their doubles hardly compress at any level)
_NPZ_COMPRESS_LEVEL = 1


def _write_npz(fh, arrays: dict[str, np.ndarray]) -> None:
    """``arrays`` to ``fh`` as the archive ``numpy.savez_compressed`` writes (a deflated zip
    of one ``<name>.npy`` per array, read by ``numpy.load``), at :data:`_NPZ_COMPRESS_LEVEL`."""
    with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=_NPZ_COMPRESS_LEVEL) as archive:
        for name, values in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(values), allow_pickle=False)

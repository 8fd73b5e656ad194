"""result.csv is written without csv.writer's per-field work (sim/result.py, _write_float_rows),
byte for byte as csv.writer writes it: checked here against the csv module itself on the
floats whose text is the least regular."""

from __future__ import annotations

import csv
import io
import sys

import numpy as np

from forcecontrol.sim.result import Column, Result, _write_float_rows

#: doubles whose shortest repr takes each of its forms: signed zeros, the non-finite, the
#: subnormal, exponents on both sides of the switch to scientific notation (1e-05, 1e+16)
AWKWARD = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, 2.2250738585072014e-308, 1e-05, 0.0001, 0.1, 1 / 3,
           -2.5e-07, 123456789.0, 9999999999999998.0, 1e16, 1.7976931348623157e308, -1e300, 0.30000000000000004]


def _csv_module(rows: np.ndarray) -> str:
    fh = io.StringIO(newline="")
    csv.writer(fh).writerows(rows.tolist())
    return fh.getvalue()


def _written(rows: np.ndarray) -> str:
    fh = io.StringIO(newline="")
    _write_float_rows(fh, rows)
    return fh.getvalue()


def test_the_rows_are_the_csv_modules_bytes_for_awkward_and_random_doubles():
    rng = np.random.default_rng(7)
    awkward = np.array(AWKWARD).reshape(-1, 3)
    bits = rng.integers(0, 2**64, size=(400, 5), dtype=np.uint64).view(np.float64)  # any double, NaNs included
    scaled = rng.standard_normal((300, 7)) * 10.0 ** rng.integers(-12, 12, size=(300, 7))
    for rows in (awkward, bits, scaled, np.zeros((0, 4)), np.array([[1.5]])):
        assert _written(rows) == _csv_module(rows)


def test_more_rows_than_one_write_holds_come_out_whole_and_in_order(monkeypatch):
    monkeypatch.setattr(sys.modules[_write_float_rows.__module__], "_CSV_ROWS_PER_WRITE", 3)
    rows = np.arange(40.0).reshape(10, 4) / 7.0
    assert _written(rows) == _csv_module(rows)


def test_to_csv_is_the_header_then_the_csv_modules_rows(tmp_path):
    t = np.array([0.0, 0.001, 0.002])
    result = Result(t=t, columns={"q": Column(np.array([[0.1, -0.0], [np.nan, 1e-05], [np.inf, 1e16]]), "rad", ("1", "2")),
                                  "flag": Column(np.array([1.0, 0.0, 1.0]), "", ("on",))})
    expected = io.StringIO(newline="")
    writer = csv.writer(expected)
    writer.writerow(["t [s]", "q[1] [rad]", "q[2] [rad]", "flag[on]"])
    writer.writerows(np.column_stack([t, result["q"], result["flag"]]).tolist())
    path = result.to_csv(tmp_path / "r.csv")
    assert path.read_bytes() == expected.getvalue().encode()


def test_columns_of_one_value_are_written_as_every_other_column():
    """A column of one double, bit for bit, is formatted once: signed zeros, NaN and a
    column whose values differ only in the sign of zero or in a NaN's payload included."""
    quiet, payload = np.float64(np.nan), np.array([0x7FF8000000000001], dtype=np.uint64).view(np.float64)[0]
    columns = [np.full(5, -0.0), np.full(5, 0.0), np.array([0.0, -0.0, 0.0, 0.0, 0.0]), np.full(5, np.nan),
               np.array([quiet, payload, quiet, quiet, quiet]), np.full(5, 1e-05), np.arange(5.0) / 3.0,
               np.full(5, -np.inf)]
    rows = np.column_stack(columns)
    assert _written(rows) == _csv_module(rows)
    assert _written(rows[:1]) == _csv_module(rows[:1])
    assert _written(np.zeros((3, 0))) == _csv_module(np.zeros((3, 0))) == "\r\n" * 3

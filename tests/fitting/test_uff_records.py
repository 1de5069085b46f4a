"""Splitting and parsing dataset 58 records, where pyuff alone mishandles them."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
import pyuff

from fitting import MeasurementError
from fitting.uff_records import is_uff, uff_records
from tests.fitting.uff_files import pyuff_record, write_pyuff

F = np.geomspace(0.1, 10.0, 50)
H = 1.0 / (1.0 - (F / 1.3) ** 2 + 0.4j * F / 1.3)


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize("even", [False, True])
@pytest.mark.parametrize("complex_data", [False, True])
@pytest.mark.parametrize("double", [False, True])
def test_every_layout_pyuff_writes_is_read(
    tmp_path: Path, binary: bool, even: bool, complex_data: bool, double: bool
) -> None:
    x = np.linspace(0.1, 10.0, 50) if even else F
    values = H if complex_data else np.abs(H)
    record = pyuff_record(values, x, even=even, binary=binary, double=double)
    raw = write_pyuff(tmp_path / "f.uff", record, double=double)
    assert is_uff(raw)
    (got,) = uff_records(raw)
    assert got.func_type == 4 and got.node("rsp") == (2, 3) and got.node("ref") == (1, 3)
    tol = 1e-10 if double or binary else 1e-5  # ASCII single precision: E13.5
    np.testing.assert_allclose(got.data, values, rtol=tol, atol=tol)
    np.testing.assert_allclose(got.x, x, rtol=1e-5)
    if binary and not double:  # pyuff writes doubles there and cannot read its own file
        assert len(pyuff.UFF(str(tmp_path / "f.uff")).read_sets(0)["data"]) != x.size


def _binary_file(values: np.ndarray, tail: bytes) -> bytes:
    """A 58b file of real values on an even abscissa, its payload followed by ``tail``."""
    head = [
        b"    -1",
        b"    58b     1     2          11" + b"%12d" % (8 * values.size) + b"     0     0",
        b"NONE", b"NONE", b"NONE", b"NONE", b"NONE",
        b"    4         1    1         0 NONE               2   3 NONE               1   3",
        b"         4%10d         1  1.00000E-01  1.00000E-01  0.00000E+00" % values.size,
        b"        18    0    0    0 NONE                 Hz                  ",
        b"         8    0    0    0 NONE                 m                   ",
        b"         8    0    0    0 NONE                 m                   ",
        b"         0    0    0    0 NONE                 NONE                ",
    ]  # fmt: skip
    return b"\n".join(head) + b"\n" + struct.pack(f"<{values.size}d", *values) + tail


@pytest.mark.parametrize("tail", [b"\n    -1\n", b"    -1\n", b"\r\n\r\n    -1\r\n", b"    -1"])
def test_a_58b_payload_is_taken_whole_whatever_follows_it(tail: bytes) -> None:
    trap = np.frombuffer(b"    -1\n\x00", dtype="<f8")[0]  # the delimiter inside the payload
    values = np.array([1.0, 2.0, trap, 4.0, 5.0])
    (got,) = uff_records(_binary_file(values, tail))
    np.testing.assert_array_equal(got.data, values)
    np.testing.assert_allclose(got.x, 0.1 + 0.1 * np.arange(5))


def test_pyuff_alone_cuts_such_a_record_short_without_an_error(tmp_path: Path) -> None:
    trap = np.frombuffer(b"    -1\n\x00", dtype="<f8")[0]
    path = tmp_path / "trap.uff"
    path.write_bytes(_binary_file(np.array([1.0, 2.0, trap, 4.0, 5.0]), b"\n    -1\n"))
    assert list(pyuff.UFF(str(path)).read_sets(0)["data"]) == [1.0, 2.0]


def test_a_58b_record_cut_short_is_refused_naming_it() -> None:
    data = _binary_file(np.arange(1.0, 6.0), b"")[:-12]
    with pytest.raises(MeasurementError, match=r"record 0: its values need 40 bytes"):
        uff_records(data)


def test_fortran_d_exponents_are_read(tmp_path: Path) -> None:
    raw = write_pyuff(tmp_path / "f.uff", pyuff_record(np.abs(H), F))
    fortran = raw.replace(b"e-", b"D-").replace(b"e+", b"D+")
    assert fortran != raw
    (got,) = uff_records(fortran)
    np.testing.assert_allclose(got.data, np.abs(H), rtol=1e-10)


def test_other_datasets_are_skipped_and_none_is_an_error(tmp_path: Path) -> None:
    units = b"    -1\n   164\n         1  SI - mks (Newton)  2\n    -1\n"
    raw = units + write_pyuff(tmp_path / "f.uff", pyuff_record(H, F))
    (got,) = uff_records(raw)
    assert got.index == 0
    with pytest.raises(MeasurementError, match="holds no dataset 58"):
        uff_records(units)
    assert not is_uff(b"frequency,magnitude\n1,2\n")


def test_every_record_of_a_multi_record_58b_file_is_read(tmp_path: Path) -> None:
    records = [pyuff_record(H * (k + 1), F, binary=True, rsp=(k + 2, 3)) for k in range(3)]
    got = uff_records(write_pyuff(tmp_path / "three.uff", *records))
    assert [r.node("rsp") for r in got] == [(2, 3), (3, 3), (4, 3)]
    for k, record in enumerate(got):
        np.testing.assert_allclose(record.data, H * (k + 1), rtol=1e-12)


def test_delimiters_padded_with_blanks_to_80_columns() -> None:
    pad = b" " * 74
    one = _binary_file(np.arange(1.0, 6.0), b"\n    -1" + pad + b"\n")
    two = one.replace(b"    -1\n", b"    -1" + pad + b"\n", 1) + one
    got = uff_records(two)
    assert len(got) == 2
    np.testing.assert_array_equal(got[1].data, np.arange(1.0, 6.0))

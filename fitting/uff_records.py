"""Internal: the dataset 58 records of a Universal File Format file, split and parsed.

A file is split into records here, not by ``pyuff``, which mishandles 58b
files from commercial software and from itself:

* it finds records by searching the whole file for the ``    -1`` delimiter,
  which a binary payload can hold by chance: the record is then cut short
  without an error (2 of 5 values read, in the tests);
* it reads a payload as the lines after the header, up to the delimiter
  (its ``fix_58b`` rewrites files whose closing delimiter sits on its own
  line, which commercial software writes);
* its own writer puts a byte count in the first line that is wrong for complex
  or unevenly spaced data (400 for 50 complex points with their frequencies,
  1200 bytes), writes doubles under a single-precision data type (which it
  then cannot read back), and, in ``mode="overwrite"``, truncates the file
  after the header.

Here a 58b payload starts after its header and is taken to the closing
delimiter past the bytes its layout needs (precision, points and spacing of
record 7), and is decoded with numpy; pyuff parses every record's header, and
the data of the ASCII records, from a copy of the file in which each record is
cut out whole. Fortran ``D`` exponents (``1.0D+00``), which pyuff cannot
parse, are read as ``E``.
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from model.errors import MeasurementError

__all__ = ["UffRecord", "is_uff", "uff_records"]

FloatArray = npt.NDArray[np.float64]

_DELIMITER = b"-1"
#: A closing delimiter: ``    -1`` ending its line, perhaps padded with blanks.
_CLOSING = re.compile(rb"    -1 *(?=\r|\n|\Z)")
_D_EXPONENT = re.compile(rb"(?<=[0-9.])[dD](?=[+-]?[0-9])")


def is_uff(head: bytes) -> bool:
    """Whether bytes start a Universal File Format file: a ``-1`` line, then a dataset number."""
    lines = [line.strip() for line in head[:512].splitlines() if line.strip()]
    return (
        len(lines) >= 2
        and lines[0] == _DELIMITER
        and re.fullmatch(rb"[0-9]{1,6}[bB]?(\s.*)?", lines[1]) is not None
    )


@dataclass(frozen=True)
class UffRecord:
    """One dataset 58 record: its header fields (pyuff's names) and its values."""

    index: int
    header: dict[str, Any]
    x: FloatArray
    data: npt.NDArray[Any]

    @property
    def func_type(self) -> int:
        """The function type (1 time response, 4 FRF, 5 transmissibility, 6 coherence...)."""
        return int(self.header["func_type"])

    def node(self, which: str) -> tuple[int, int]:
        """``(node, direction)`` of the ``"rsp"`` (response) or ``"ref"`` (reference)."""
        return int(self.header[f"{which}_node"]), int(self.header[f"{which}_dir"])

    def label(self, field: str) -> str:
        """A text field of the header, blank for ``NONE``."""
        text = str(self.header.get(field, "")).strip()
        return "" if text.upper() == "NONE" else text


@dataclass
class _Block:
    index: int
    kind: int
    text: bytes  # the record as ASCII lines: the whole record, or the header of a 58b
    payload: bytes | None  # the values of a 58b record


def _lines(data: bytes) -> list[tuple[int, int]]:
    """(start, end) offsets of each line of ``data``, line breaks excluded."""
    out, start = [], 0
    for m in re.finditer(rb"\r\n|\n|\r", data):
        out.append((start, m.start()))
        start = m.end()
    if start < len(data):
        out.append((start, len(data)))
    return out


def _int_fields(line: bytes, widths: tuple[int, ...], what: str, index: int) -> list[int]:
    """Integer fields of fixed ``widths`` at the start of ``line``."""
    out, at = [], 0
    try:
        for w in widths:
            out.append(int(line[at : at + w]))
            at += w
    except ValueError as exc:
        raise MeasurementError(
            f"record {index}: its {what} line {line.decode('latin-1').rstrip()!r} does not "
            f"hold {len(widths)} whole numbers in columns of {widths}",
            column=f"record {index}",
        ) from exc
    return out


def _payload(data: bytes, lines: list[tuple[int, int]], i: int, index: int) -> tuple[bytes, int]:
    """The values of the 58b record whose delimiter is line ``i``, and the offset past them.

    The payload starts after the ASCII header (the count of the record's first line) and
    holds at least the bytes its layout needs (record 7: precision, points, spacing); it
    ends at the closing delimiter after them, whatever line breaks come between (the byte
    count of the first line is not trusted: pyuff itself writes it wrong for complex data).
    """
    (n_header,) = _int_fields(data[slice(*lines[i + 1])][19:], (12,), "58b", index)
    if i + 1 + n_header >= len(lines) or n_header < 11:
        raise MeasurementError(
            f"record {index}: the 58b header of {n_header} lines is cut short",
            column=f"record {index}",
        )
    ord_type, n, spacing = _int_fields(data[slice(*lines[i + 8])], (10, 10, 10), "data form", index)
    per_point = (2 if ord_type in (5, 6) else 1) + (0 if spacing == 1 else 1)
    needed = n * per_point * (4 if ord_type in (2, 5) else 8)
    head_end = lines[i + 1 + n_header][1]
    start = head_end + (2 if data[head_end : head_end + 2] == b"\r\n" else 1)
    closing = _CLOSING.search(data, start + needed)
    end = len(data) if closing is None else closing.start()
    payload = data[start:end]
    if len(payload) < needed:
        raise MeasurementError(
            f"record {index}: its values need {needed} bytes ({n} points) but the file holds "
            f"{len(payload)}",
            column=f"record {index}",
        )
    return payload, end


def _blocks(data: bytes) -> list[_Block]:
    """Every record of a file, a 58b payload taken by the size its layout needs."""
    lines, i = _lines(data), 0
    blocks: list[_Block] = []
    while i < len(lines):  # a record's index counts the dataset 58 records before it
        if data[slice(*lines[i])].strip() != _DELIMITER or i + 1 >= len(lines):
            i += 1
            continue
        kind_line = data[slice(*lines[i + 1])]
        index = sum(b.kind == 58 for b in blocks)
        try:
            kind = int(kind_line[:6])
        except ValueError:
            i += 1
            continue
        if kind == 58 and kind_line[6:7] in (b"b", b"B"):
            payload, past = _payload(data, lines, i, index)
            (n_header,) = _int_fields(kind_line[19:], (12,), "58b", index)
            text = b"    -1\n" + data[lines[i + 1][0] : lines[i + 1 + n_header][1]] + b"\n"
            blocks.append(_Block(index, kind, text, payload))
            # past the line that holds the closing delimiter (pyuff writes it after the
            # payload on the same line)
            i = next((k for k, (_, e) in enumerate(lines) if e > past), len(lines)) + 1
            continue
        end = next(
            (k for k in range(i + 1, len(lines)) if data[slice(*lines[k])].strip() == _DELIMITER),
            len(lines),
        )
        body = b"    -1\n" + data[lines[i + 1][0] : lines[end - 1][1]] + b"\n"  # canonical
        blocks.append(_Block(index, kind, _D_EXPONENT.sub(b"E", body), None))
        i = end + 1
    return blocks


def _decode_payload(header: dict[str, Any], payload: bytes) -> tuple[FloatArray, Any]:
    """The abscissa and ordinate of a 58b payload, by the header's precision and layout.

    Single precision announced but twice the bytes present are doubles: pyuff writes
    every 58b payload in double precision whatever the record says."""
    order = "<" if int(header.get("byte_ordering", 1)) == 1 else ">"
    kind = int(header["ord_data_type"])
    is_complex = kind in (5, 6)
    n = int(header["num_pts"])
    even = int(header["abscissa_spacing"]) == 1
    per_point = (2 if is_complex else 1) + (0 if even else 1)
    single = kind in (2, 5) and len(payload) < 2 * n * per_point * 4
    values = np.frombuffer(payload, dtype=order + ("f4" if single else "f8"), count=n * per_point)
    values = values.astype(np.float64).reshape(n, per_point)
    if even:
        x = float(header["abscissa_min"]) + np.arange(n) * float(header["abscissa_inc"])
    else:
        x, values = values[:, 0], values[:, 1:]
    data = values[:, 0] + 1j * values[:, 1] if is_complex else values[:, 0]
    return np.asarray(x, dtype=np.float64), data


def uff_records(data: bytes) -> list[UffRecord]:
    """The dataset 58 records of a file (others skipped), read with pyuff.

    Raises
    ------
    MeasurementError
        Naming the record (``record 2``) that cannot be read, or when the file
        holds no dataset 58.
    """
    import pyuff  # imported here: only UFF files need it

    blocks = [b for b in _blocks(data) if b.kind == 58]
    if not blocks:
        raise MeasurementError("the UFF file holds no dataset 58 (function at nodal DOF)")
    fd, path = tempfile.mkstemp(suffix=".uff")
    try:
        with os.fdopen(fd, "wb") as fh:
            for block in blocks:
                fh.write(block.text + b"    -1\n")
        uff = pyuff.UFF(path)
        return [_record(uff, k, block) for k, block in enumerate(blocks)]
    finally:
        os.unlink(path)


def _record(uff: Any, k: int, block: _Block) -> UffRecord:
    """Record ``k`` of the copy pyuff reads: its header, and its values from pyuff or the
    58b payload."""
    try:
        dset = uff.read_sets(k, header_only=block.payload is not None)
        if block.payload is not None:
            x, values = _decode_payload(dset, block.payload)
        else:
            x, values = np.asarray(dset["x"], dtype=np.float64), np.asarray(dset["data"])
    except MeasurementError as exc:
        raise MeasurementError(f"record {k}: {exc}", column=f"record {k}") from exc
    except Exception as exc:  # pyuff raises bare Exceptions; say which record
        raise MeasurementError(
            f"record {k}: cannot be read as dataset 58 ({exc})",
            column=f"record {k}",
        ) from exc
    n = int(dset.get("num_pts", x.size))
    if x.size != n or values.size != n:
        raise MeasurementError(
            f"record {k}: the header announces {n} points but {values.size} values were read",
            column=f"record {k}",
        )
    return UffRecord(k, dset, x, values)

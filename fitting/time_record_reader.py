"""Time records of the bogie and the body as CSV, read into arrays.

A time-record file is CSV as :mod:`fitting.csv_reader` reads it (encoding,
comments, delimiter, decimal comma, header units), with the columns

=========  =====================================  =====================================
column     header names                           units
=========  =====================================  =====================================
time       ``time``, ``t``                        ``s`` (default), ``ms``
bogie      ``bogie``, ``input``, ``z0``           displacement ``m``, ``mm``; velocity
                                                  ``m/s``; acceleration ``m/s^2``, ``g``
body       ``body``, ``output``, ``z``            as for bogie; none: the bogie's unit
=========  =====================================  =====================================

The time column may be left out when the sample rate is given. Both signals
must be the same quantity (displacement, velocity or acceleration): their
ratio is the transmissibility; units of one quantity are converted (mm to m).
A file is taken for time records when its header names a bogie or a body
column (:func:`is_time_records`), whatever its name.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

# the CSV layer of the transmissibility reader, shared: one reading of files and headers
from fitting.csv_reader import (
    _decode,
    _load,
    _number,
    _parse_header,
    _read_file,
    _split_table,
    _Table,
)
from model.errors import MeasurementError

__all__ = [
    "SIGNAL_UNITS",
    "TIME_UNITS",
    "TimeRecords",
    "is_time_records",
    "read_time_records",
    "signal_unit",
]

FloatArray = npt.NDArray[np.float64]

#: Header names (as compared: lower case, no spaces, ``_`` or ``-``) of each column.
_NAMES = {"time": ("time", "t"), "bogie": ("bogie", "input", "z0"), "body": ("body", "output", "z")}
#: Signal unit as written -> (quantity, factor to its SI unit).
SIGNAL_UNITS: dict[str, tuple[str, float]] = {
    "m": ("displacement", 1.0),
    "mm": ("displacement", 1e-3),
    "m/s": ("velocity", 1.0),
    "mm/s": ("velocity", 1e-3),
    "m/s^2": ("acceleration", 1.0),
    "m/s2": ("acceleration", 1.0),
    "m/s²": ("acceleration", 1.0),
    "g": ("acceleration", 9.80665),
}
#: Time unit as written (lower case) -> factor to seconds.
TIME_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3}


def signal_unit(unit: str) -> tuple[str, float] | None:
    """``(quantity, factor to SI)`` of a signal unit as written (``mm``, ``m s-2``,
    ``m/s**2``, ``g``), or None when it is not one of :data:`SIGNAL_UNITS`."""
    compact = unit.replace(" ", "").lower().replace("s-2", "s^2").replace("**", "^")
    return SIGNAL_UNITS.get(compact)


@dataclass(frozen=True)
class TimeRecords:
    """Bogie and body records read from a file.

    Attributes
    ----------
    time_s : ndarray or None
        Sample times [s], or None when the file has no time column.
    bogie, body : ndarray
        The signals, in the SI unit of their quantity (or as written, unitless).
    quantity : str
        ``displacement``, ``velocity``, ``acceleration`` or ``unknown`` (no units).
    notes : tuple of str
        Conversions made on the way in.
    sha256 : str
        Hash of the file's bytes.
    rows : ndarray or None
        The file line of each sample (from 1), for errors that name a sample.
    headers : dict of str to str
        Each role's column header as written.
    """

    time_s: FloatArray | None
    bogie: FloatArray
    body: FloatArray
    quantity: str
    notes: tuple[str, ...]
    sha256: str
    rows: FloatArray | None = None
    headers: dict[str, str] = field(default_factory=dict)


def _roles(names: list[str]) -> dict[str, tuple[int, str | None]]:
    """Column index and unit of each role the header names."""
    found: dict[str, tuple[int, str | None]] = {}
    for i, name in enumerate(names):
        key, unit = _parse_header(name)
        for role, aliases in _NAMES.items():
            if key in aliases:
                if role in found:
                    raise MeasurementError(f"two columns are {role} columns", column=name)
                found[role] = (i, unit)
    return found


#: Characters of a file read to tell time records from a transmissibility.
_SNIFF = 8192


def _head(data: str | bytes) -> str:
    """The first :data:`_SNIFF` characters of CSV text or bytes, decoded as the reader does."""
    if isinstance(data, str):
        return data[:_SNIFF]
    return _decode(bytes(data[:_SNIFF]))[0]


def is_time_records(source: str | bytes | os.PathLike[str]) -> bool:
    """Whether a CSV source holds time records: its header names a bogie or a body column.

    Only the head of the source is decoded and split; a file that cannot be read is an
    error (``MeasurementError``), not a "no".
    """
    data = _read_file(source) if isinstance(source, os.PathLike) else source
    try:
        head = _head(data)
        table = _split_table(head[: head.rfind("\n") + 1] or head, single_line_text=False)
        # either signal named: a file meant as time records (the reader then names the other)
        return table.names is not None and bool({"bogie", "body"} & set(_roles(table.names)))
    except MeasurementError:  # not CSV, or no data rows in the first lines: not ours to say
        return False


def _signal_unit(unit: str | None, column: str, line: int | None) -> tuple[str, float]:
    if unit is None:
        return "unknown", 1.0
    reading = signal_unit(unit)
    if reading is None:
        raise MeasurementError(
            f"unknown unit {unit!r} for a signal; accepted: {', '.join(SIGNAL_UNITS)}",
            row=line, column=column,
        )  # fmt: skip
    return reading


def read_time_records(source: str | bytes | os.PathLike[str]) -> TimeRecords:
    """Read bogie and body records (and their times) from CSV.

    Raises
    ------
    MeasurementError
        A column missing, a unit unknown, the two signals of different
        quantities, a cell that is not a number (naming its row and column).
    """
    raw, text, notes = _load(source)
    table = _split_table(text, single_line_text=False)
    if table.names is None:
        raise MeasurementError("time records need a header: time, bogie, body", row=1)
    roles = _roles(table.names)
    for role in ("bogie", "body"):
        if role not in roles:
            raise MeasurementError(f"the header lacks a {role} column", row=table.header_line)
    units = {r: _signal_unit(roles[r][1], table.names[roles[r][0]], table.header_line)
             for r in ("bogie", "body")}  # fmt: skip
    if units["body"][0] == "unknown" and units["bogie"][0] != "unknown":
        units["body"] = units["bogie"]
    quantities = {q for q, _ in units.values()}
    if len(quantities) > 1:
        raise MeasurementError(
            f"the bogie is a {units['bogie'][0]} and the body a {units['body'][0]}: give both "
            "signals as the same quantity (their ratio is the transmissibility)",
            row=table.header_line, column=table.names[roles["body"][0]],
        )  # fmt: skip
    values = _columns(table, {r: i for r, (i, _) in roles.items()}, table.delimiter in (";", "\t"))
    time = None
    if "time" in roles:
        unit = roles["time"][1]
        factor = TIME_UNITS.get((unit or "s").lower())
        if factor is None:
            column = table.names[roles["time"][0]]
            raise MeasurementError(
                f"unknown time unit {unit!r}; accepted: s, ms", row=table.header_line, column=column
            )
        time = values["time"] * factor
    return TimeRecords(
        time_s=time,
        bogie=values["bogie"] * units["bogie"][1],
        body=values["body"] * units["body"][1],
        quantity=units["bogie"][0],
        notes=(*notes, *table.notes),
        sha256=hashlib.sha256(raw).hexdigest(),
        rows=np.array([line for line, _ in table.rows], dtype=np.float64),
        headers={r: table.names[i] for r, (i, _) in roles.items()},
    )


def _columns(table: _Table, index: dict[str, int], decimal_comma: bool) -> dict[str, FloatArray]:
    """The columns' numbers, a cell that is not one refused by row and column."""
    names = table.names or []
    out = {role: np.empty(len(table.rows)) for role in index}
    for k, (line, cells) in enumerate(table.rows):
        for role, i in index.items():
            cell = cells[i].strip() if i < len(cells) else ""
            value = _number(cell, decimal_comma)
            if value is None or not np.isfinite(value):
                raise MeasurementError(f"cannot read {cell!r} as a number", row=line,
                                       column=names[i])  # fmt: skip
            out[role][k] = value
    return out

"""Reading a measured transmissibility from CSV, as test rigs and spreadsheets write it.

:func:`read_csv` turns a CSV file (a path, its bytes, or its text) into a
:class:`~fitting.measurement.Measurement`. This docstring is the reference of
the accepted format.

File
----
* Encoding: UTF-8, with or without a byte-order mark (BOM), or UTF-16 with a
  BOM (Excel's "Unicode text"). A file that is not valid UTF-8 is read as
  Windows-1252, with a note.
* Line ends: LF, CRLF or CR.
* A line whose first non-blank character is ``#`` is a comment, anywhere in
  the file, also before the header. Blank lines, and lines of delimiters only
  (``,,,``), are skipped.
* An optional first line ``sep=;`` (as Excel writes it) names the delimiter.
* Workbooks (``.xlsx``, ``.xls``) are refused: save the sheet as CSV.
* Line numbers in error messages count every line of the file from 1,
  comments and blank lines included.

Delimiter and numbers
---------------------
The delimiter is detected from the first line that is not a comment: a tab if
that line holds one, else ``;``, else ``,``, else runs of spaces. Cells may be
quoted with ``"``; spaces around a cell are ignored, and so are empty cells
after the last column (``1,2,3,,``, or a header ending in a delimiter). A cell
may not span lines. In a file separated by spaces, a header name may hold no
space except before its unit in brackets (``Phase (deg)``) or around the slash
of ``f / Hz``; quote other names (``"Phase lag (deg)"``).

Numbers are written ``1.5``, ``-2``, ``.5`` or ``1.5e-3``. With ``;`` or tab as
the delimiter a decimal comma (``1,5``) is read as well. Thousands separators,
empty cells, ``NaN`` and ``inf`` are errors.

Header
------
The first row that is not a comment names the columns. A unit goes in
parentheses or brackets (``Frequency (Hz)``, ``f [Hz]``), after a spaced slash
(``f / Hz``), or as a suffix (``freq_hz``, ``mag_db``, ``phase_deg``). Names and
units are matched ignoring case, spaces, ``_`` and ``-``. A row of units right
below the header (``Hz, -, deg``) is read as well.

=================  =========================================  =================================
quantity           header names                               units
=================  =========================================  =================================
frequency          ``frequency``, ``freq``, ``f``             ``Hz`` (default), ``kHz``,
                                                              ``rad/s``
angular frequency  ``omega``, ``ω``, ``w``                    ``rad/s`` (default; divided by
                                                              2 pi to give Hz), ``Hz``
magnitude          ``magnitude``, ``mag``, ``|H|``,           none or ``-``: ``|H|``;
                   ``abs(H)``, ``transmissibility``, ``H``,   ``dB``: ``20 log10 |H|``
                   ``amplitude``, ``gain``
phase              ``phase``, ``arg(H)``                      ``deg`` (``°``, ``degrees``) or
                                                              ``rad``: required
real part          ``Re``, ``real``, ``Re(H)``                none or ``-``
imaginary part     ``Im``, ``imag``, ``Im(H)``                none or ``-``
coherence          ``coherence``, ``coh``, ``gamma2``,        none or ``-``; in [0, 1]
                   ``γ²``
averages           ``averages``, ``navg``, ``avg``            none; number of averages
sigma              ``sigma``, ``σ``                           none; std. dev. of ``ln|H|``
sigma_phase        ``sigma_phase``                            ``rad`` (default) or ``deg``
=================  =========================================  =================================

A frequency column and either a magnitude column or both a real-part and an
imaginary-part column are required; the rest is optional. A phase column
without a unit is an error, as a guess between degrees and radians would be
silent when wrong. Columns with other names are not read (a note lists them).
Two columns for the same quantity (``Magnitude`` and ``|H|``, ``f`` and
``omega``, ``|H|`` and ``Re``/``Im``) are an error: drop one, or choose with
``columns``.

Conventions: ``H`` is the transmissibility car body over bogie; ``dB`` means
``20 log10 |H|``; the phase follows ``exp(j omega t)``, so a lag is negative,
and is unwrapped when read. ``sigma`` is the standard deviation of ``ln|H|``
(0.01 is 1 %); ``sigma_phase`` that of the phase. Rows need not be sorted by
frequency (they are sorted, with a note), but a frequency may occur only once.
See :class:`~fitting.measurement.Measurement` for how coherence, averages and
sigma weight the fit.

Choosing the columns
--------------------
``columns`` maps roles to columns and replaces the guessing: only the mapped
columns are read. The roles are ``frequency_hz``, ``frequency_rad_s``,
``magnitude``, ``magnitude_db``, ``phase_deg``, ``phase_rad``, ``real``, ``imag``,
``coherence``, ``sigma``, ``sigma_phase`` and ``averages``; a column is named by
its header as written (case-insensitive) or by its 0-based index as a string
(``"0"``). A unit in a mapped header must agree with the role (a ``kHz``
header mapped to ``frequency_hz`` is converted; a ``dB`` header mapped to
``magnitude`` is an error).

A file whose first row is all numbers has no header; it is read only with
``columns`` giving indices::

    # bench 3, sweep 12
    0.50;1,021;-0,8
    0.55;1,027;-0,9
    ...

    read_csv(path, columns={"frequency_hz": "0", "magnitude": "1", "phase_deg": "2"})

Example
-------
::

    # air spring 7, 4.2 bar, 16 averages
    Frequency (Hz),|H| [dB],Phase (deg),Coherence
    0.50,0.18,-0.7,0.998
    0.55,0.22,-0.8,0.998
    ...

Errors
------
Every problem raises :class:`~model.errors.MeasurementError` saying what is
wrong and where: ``row`` is the line number in the file, ``column`` the header
as written (or the index for a file without a header).
"""

from __future__ import annotations

import codecs
import csv
import dataclasses
import hashlib
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.measurement import MAX_POINTS, Measurement
from fitting.points import check_point_count
from model.errors import MeasurementError, OptionError

__all__ = ["ROLES", "STIFFNESS_ROLES", "read_csv"]

FloatArray = npt.NDArray[np.float64]

#: The roles a column can have, as keys of the ``columns`` argument of :func:`read_csv`.
ROLES: tuple[str, ...] = (
    "frequency_hz",
    "frequency_rad_s",
    "magnitude",
    "magnitude_db",
    "phase_deg",
    "phase_rad",
    "real",
    "imag",
    "coherence",
    "sigma",
    "sigma_phase",
    "averages",
    "dynamic_stiffness_n_per_m",
    "storage_stiffness_n_per_m",
    "loss_angle_deg",
)
#: The roles of a dynamic stiffness (:meth:`Measurement.from_stiffness`).
STIFFNESS_ROLES = ("dynamic_stiffness_n_per_m", "storage_stiffness_n_per_m", "loss_angle_deg")

# What each role gives, for "two columns give the same ..." messages.
_QUANTITY_OF_ROLE: dict[str, str] = {
    "frequency_hz": "frequency",
    "frequency_rad_s": "frequency",
    "magnitude": "magnitude",
    "magnitude_db": "magnitude",
    "phase_deg": "phase",
    "phase_rad": "phase",
    "real": "real part",
    "imag": "imaginary part",
    "coherence": "coherence",
    "sigma": "sigma",
    "sigma_phase": "sigma_phase",
    "averages": "averages",
    # a stiffness column gives what a magnitude would, its loss angle what a phase would
    "dynamic_stiffness_n_per_m": "magnitude",
    "storage_stiffness_n_per_m": "magnitude",
    "loss_angle_deg": "phase",
}

# Header name (lower case, without spaces, "_" and "-") -> quantity.
_NAMES: dict[str, str] = {
    name: quantity
    for quantity, names in {
        "frequency": ("frequency", "freq", "f"),
        "angular frequency": ("omega", "ω", "w", "angularfrequency"),
        "magnitude": (
            "magnitude",
            "mag",
            "mag(h)",
            "|h|",
            "abs(h)",
            "transmissibility",
            "h",
            "amplitude",
            "gain",
        ),
        "phase": ("phase", "arg(h)", "angle(h)"),
        "real part": ("re", "real", "re(h)", "real(h)"),
        "imaginary part": ("im", "imag", "imaginary", "im(h)", "imag(h)"),
        "coherence": ("coherence", "coh", "gamma2", "gamma^2", "gamma²", "γ2", "γ^2", "γ²"),
        "sigma": ("sigma", "σ"),
        "sigma_phase": ("sigmaphase", "σphase"),
        "averages": ("averages", "avg", "navg", "naverages", "numberofaverages"),
        "dynamic stiffness": ("dynamicstiffness", "|k|", "|k*|", "kdyn", "abs(k)"),
        "storage stiffness": ("storagestiffness", "k'", "re(k)"),
        "loss angle": ("lossangle", "delta", "δ", "arg(k)"),
    }.items()
    for name in names
}

# Unit as written (lower case, without spaces) -> canonical unit; "1" is dimensionless.
_UNITS: dict[str, str] = {
    "hz": "Hz",
    "khz": "kHz",
    "rad/s": "rad/s",
    "rads": "rad/s",
    "rad/sec": "rad/s",
    "rads^-1": "rad/s",
    "db": "dB",
    "deg": "deg",
    "degree": "deg",
    "degrees": "deg",
    "°": "deg",
    "rad": "rad",
    "radian": "rad",
    "radians": "rad",
    "-": "1",
    "1": "1",
    "": "1",
    "lin": "1",
    "linear": "1",
    "n/m": "N/m",
    "kn/m": "kN/m",
    "n/mm": "kN/m",
    "mn/m": "MN/m",
}

# Unit suffixes of names like freq_hz or mag_db, longest first.
_SUFFIXES: tuple[str, ...] = ("rad/s", "rads", "khz", "deg", "rad", "hz", "db")

_DIMENSIONLESS: dict[str | None, float] = {None: 1.0, "1": 1.0}

# Quantity -> {canonical unit (None: no unit) -> (role, factor to the role's unit)}.
_READINGS: dict[str, dict[str | None, tuple[str, float]]] = {
    "frequency": {
        None: ("frequency_hz", 1.0),
        "Hz": ("frequency_hz", 1.0),
        "kHz": ("frequency_hz", 1e3),
        "rad/s": ("frequency_rad_s", 1.0),
    },
    "angular frequency": {
        None: ("frequency_rad_s", 1.0),
        "rad/s": ("frequency_rad_s", 1.0),
        "Hz": ("frequency_hz", 1.0),
        "kHz": ("frequency_hz", 1e3),
    },
    "magnitude": {None: ("magnitude", 1.0), "1": ("magnitude", 1.0), "dB": ("magnitude_db", 1.0)},
    "phase": {"deg": ("phase_deg", 1.0), "rad": ("phase_rad", 1.0)},
    "sigma_phase": {
        None: ("sigma_phase", 1.0),
        "rad": ("sigma_phase", 1.0),
        "deg": ("sigma_phase", math.pi / 180.0),
    },
    **{
        quantity: {None: (role, 1.0), "N/m": (role, 1.0), "kN/m": (role, 1e3), "MN/m": (role, 1e6)}
        for quantity, role in (
            ("dynamic stiffness", "dynamic_stiffness_n_per_m"),
            ("storage stiffness", "storage_stiffness_n_per_m"),
        )
    },
    "loss angle": {"deg": ("loss_angle_deg", 1.0), "rad": ("loss_angle_deg", 180.0 / math.pi)},
    **{
        quantity: {unit: (role, 1.0) for unit in _DIMENSIONLESS}
        for quantity, role in (
            ("real part", "real"),
            ("imaginary part", "imag"),
            ("coherence", "coherence"),
            ("sigma", "sigma"),
            ("averages", "averages"),
        )
    },
}


def _role_units() -> dict[str, dict[str, float]]:
    """Role -> {canonical unit a mapped header may carry -> factor to the role's unit}."""
    units: dict[str, dict[str, float]] = {role: {} for role in ROLES}
    for readings in _READINGS.values():
        for unit, (role, factor) in readings.items():
            if unit is not None:
                units[role][unit] = factor
    return units


_ROLE_UNITS = _role_units()
# The unit a role's values are converted to, for notes.
_ROLE_UNIT_NAME = {
    "frequency_hz": "Hz",
    "sigma_phase": "rad",
    "loss_angle_deg": "deg",
    "dynamic_stiffness_n_per_m": "N/m",
    "storage_stiffness_n_per_m": "N/m",
}

_NUMBER = re.compile(
    r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:nan|inf|infinity)", re.IGNORECASE
)
_BRACKET_UNIT = re.compile(r"(.*?)\s*[(\[]([^()\[\]]*)[)\]]\s*")
_SLASH_UNIT = re.compile(r"(.+?)\s+/\s+(.+)")
_BRACKETED = re.compile(r"[(\[][^()\[\]]*[)\]]")
_TOKEN = re.compile(r'"[^"]*"|\S+')
_QUOTED = re.compile(r'"[^"]*"')
_SEP_LINE = re.compile(r"\s*sep=(.)\s*", re.IGNORECASE)
_INDEX = re.compile(r"[0-9]+")


@dataclass(frozen=True)
class _Column:
    """A column that is read: its role, position, name for messages, and unit factor."""

    role: str
    index: int
    name: str
    factor: float = 1.0


@dataclass
class _Table:
    """The cells of a CSV file, split but not yet interpreted."""

    names: list[str] | None
    units: list[str] | None
    header_line: int | None
    width: int
    rows: list[tuple[int, list[str]]]
    delimiter: str | None
    notes: list[str]


def _in_units(
    by_role: Mapping[str, _Column], values: Mapping[str, FloatArray], notes: list[str]
) -> dict[str, Any]:
    """The columns' values in the units of :meth:`Measurement.from_arrays`, by argument name;
    each conversion is added to ``notes``."""
    kwargs: dict[str, Any] = {}
    for role, column in by_role.items():
        data = values[role] * column.factor
        if role == "frequency_rad_s":
            kwargs["frequency_hz"] = data / (2.0 * math.pi)
            notes.append("angular frequencies [rad/s] were divided by 2 pi to give Hz")
        else:
            kwargs[role] = data
            if column.factor != 1.0:
                unit = _ROLE_UNIT_NAME.get(role, role)
                notes.append(f"column {column.name!r} was converted to {unit}")
    return kwargs


def read_csv(
    source: str | bytes | os.PathLike[str],
    *,
    columns: Mapping[str, str] | None = None,
    averages: float | None = None,
    min_points: int = 10,
    max_points: int = MAX_POINTS,
    quantity: str | None = None,
) -> Measurement:
    """Read a measured transmissibility (or dynamic stiffness) from CSV (the format: the
    module docstring).

    Parameters
    ----------
    source : str, bytes or os.PathLike
        The CSV text (``str``), its raw bytes, or the path of the file.
    columns : mapping of str to str, optional
        Role -> column, replacing the guessing from the header. Roles are
        :data:`ROLES`; a column is a header name as written (case-insensitive)
        or a 0-based index as a string (``"0"``). Required for a file without
        a header row.
    averages : float, optional
        Number of averages behind a coherence column [-], for a file without
        an ``averages`` column.
    min_points, max_points : int
        Fewest and most points accepted (more rows are refused unread).
    quantity : {"transmissibility", "dynamic_stiffness"}, optional
        What the columns hold, when they do not say (Re and Im of ``K`` [N/m]).

    Returns
    -------
    Measurement
        Frequencies in Hz, sorted; ``sha256`` is the hash of the raw bytes (of
        the UTF-8 encoding for a ``str``); ``source_rows`` the line numbers.

    Raises
    ------
    MeasurementError
        If the file cannot be read or its content is not a valid measurement;
        ``row`` is the line number in the file and ``column`` the header as written.
    """
    raw, text, notes = _load(source)
    single_line = isinstance(source, str) and "\n" not in source and "\r" not in source
    table = _split_table(text, single_line_text=single_line)
    notes += table.notes
    selected = _guess_columns(table) if columns is None else _map_columns(table, columns)
    if averages is not None and any(c.role == "averages" for c in selected):
        raise MeasurementError(
            "averages given both as a column and as an argument; give one",
            column=next(c.name for c in selected if c.role == "averages"),
        )
    check_point_count(len(table.rows), max_points, row=_line(table, max_points), column=None)
    values = _read_values(table, selected)
    by_role = {c.role: c for c in selected}

    kwargs = _in_units(by_role, values, notes)
    if averages is not None:
        kwargs["averages"] = averages
    rows = [line for line, _ in table.rows]
    build = _builder(by_role, quantity)
    try:
        measurement = build(
            min_points=min_points,
            max_points=max_points,
            rows=rows,
            shown=_cell_as_written(table, by_role),
            sha256=hashlib.sha256(raw).hexdigest(),
            **kwargs,
        )
    except MeasurementError as exc:
        raise MeasurementError(
            exc.reason, row=exc.row, column=_header_of_field(exc.column, by_role)
        ) from exc
    if table.names is not None:
        used = {c.index for c in selected}
        unused = [n for i, n in enumerate(table.names) if n and i not in used]
        if unused:
            notes.append(f"columns not read: {_listing(unused)}")
    return dataclasses.replace(measurement, notes=measurement.notes + tuple(notes))


# --- bytes to text ---------------------------------------------------------------------------


def _load(source: str | bytes | os.PathLike[str]) -> tuple[bytes, str, list[str]]:
    """Raw bytes, text and notes of a source."""
    if isinstance(source, str):
        text = source.removeprefix("\ufeff")
        if "\x00" in text:
            raise MeasurementError("the text contains NUL characters: it is not CSV")
        return source.encode("utf-8", errors="surrogatepass"), text, []
    if isinstance(source, bytes | bytearray | memoryview):
        raw = bytes(source)
    elif isinstance(source, os.PathLike):
        raw = _read_file(source)
    else:
        raise MeasurementError(
            f"cannot read CSV from an object of type {type(source).__name__}: give the text "
            "(str), its bytes, or a path (pathlib.Path)"
        )
    text, notes = _decode(raw)
    return raw, text, notes


def _read_file(path: os.PathLike[str]) -> bytes:
    """The content of a file, with the usual failures as MeasurementError."""
    name = os.fsdecode(path)
    try:
        with open(path, "rb") as handle:
            return handle.read()
    except FileNotFoundError as exc:
        raise MeasurementError(f"file not found: {name}") from exc
    except IsADirectoryError as exc:
        raise MeasurementError(f"{name} is a directory, not a file") from exc
    except PermissionError as exc:
        raise MeasurementError(f"permission denied: {name}") from exc
    except OSError as exc:
        raise MeasurementError(f"cannot read {name}: {exc.strerror or exc}") from exc


def _decode(raw: bytes) -> tuple[str, list[str]]:
    """Text of the raw bytes of a CSV file, and notes on the encoding."""
    if raw.startswith(b"PK\x03\x04"):
        raise MeasurementError(
            "this is a zip archive such as an Excel workbook (.xlsx), not CSV; "
            "save the sheet as CSV"
        )
    if raw.startswith(b"\xd0\xcf\x11\xe0"):
        raise MeasurementError("this is an Excel workbook (.xls), not CSV; save the sheet as CSV")
    notes: list[str] = []
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        try:
            text = raw.decode("utf-16")
        except UnicodeDecodeError as exc:
            raise MeasurementError(f"the file starts like UTF-16 but is not: {exc}") from exc
    else:
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError:
            try:
                text = raw.decode("cp1252")
                notes.append("the file is not UTF-8; it was read as Windows-1252")
            except UnicodeDecodeError:
                text = raw.decode("latin-1")
                notes.append("the file is not UTF-8; it was read as Latin-1")
    if "\x00" in text:
        raise MeasurementError("the file contains NUL bytes: it is not a CSV text file")
    return text, notes


# --- text to cells ---------------------------------------------------------------------------


def _split_table(text: str, *, single_line_text: bool) -> _Table:
    """Split the text into header, units row and data rows of cells."""
    content = [
        (number, line)
        for number, line in enumerate(re.split(r"\r\n|\r|\n", text), start=1)
        if line.strip() and not line.lstrip().startswith(("#", '"#'))
    ]
    if not content:
        if text.strip():
            raise MeasurementError("the file holds only comments and blank lines: no data")
        raise MeasurementError("the file is empty")
    sep = _SEP_LINE.fullmatch(content[0][1])
    delimiter: str | None
    if sep:
        delimiter = None if sep[1] == " " else sep[1]
        content = content[1:]
        if not content:
            raise MeasurementError("the file holds only a sep= line: no data")
    else:
        delimiter = _detect_delimiter(content[0][1])
    decimal_comma = delimiter in (";", "\t")

    rows: list[tuple[int, list[str]]] = []
    for number, line in content:
        cells = _split_line(line, delimiter, number)
        if any(cells):
            rows.append((number, cells))
    if not rows:
        raise MeasurementError("the file holds only comments and empty rows: no data")

    first_line, first = rows[0]
    first = _trim(first)
    notes: list[str] = []
    names: list[str] | None = None
    units: list[str] | None = None
    header_line: int | None = None
    if all(_number(c, decimal_comma) is not None for c in first):
        width = len(first)
    else:
        names = _merge_unit_tokens(first) if delimiter is None else first
        header_line = first_line
        width = len(names)
        rows = rows[1:]
        if rows and _is_units_row(rows[0][1], decimal_comma):
            units_line, unit_cells = rows[0]
            units = [c.strip("()[] ") for c in unit_cells]
            rows = rows[1:]
            notes.append(f"units were read from the row below the header (line {units_line})")
        if not rows:
            hint = (
                "; read_csv takes CSV text for a str: pass a pathlib.Path to read a file"
                if single_line_text
                else ""
            )
            raise MeasurementError(
                f"no data rows after the header on line {header_line}{hint}", row=header_line
            )
    return _Table(
        names=names,
        units=units,
        header_line=header_line,
        width=width,
        rows=rows,
        delimiter=delimiter,
        notes=notes,
    )


def _detect_delimiter(line: str) -> str | None:
    """Tab, ``;`` or ``,``, whichever the line holds first in that order; else None (spaces)."""
    bare = _QUOTED.sub("", line)
    for delimiter in ("\t", ";", ","):
        if delimiter in bare:
            return delimiter
    return None


def _split_line(line: str, delimiter: str | None, number: int) -> list[str]:
    """Cells of one line, stripped of spaces and quotes."""
    if delimiter is None:
        return [
            t[1:-1] if len(t) >= 2 and t[0] == t[-1] == '"' else t for t in _TOKEN.findall(line)
        ]
    try:
        cells = next(csv.reader([line], delimiter=delimiter))
    except csv.Error as exc:
        raise MeasurementError(f"cannot split the line into cells: {exc}", row=number) from exc
    return [c.strip() for c in cells]


def _trim(cells: list[str]) -> list[str]:
    """The cells without the empty ones at the end."""
    end = len(cells)
    while end and not cells[end - 1]:
        end -= 1
    return cells[:end]


def _merge_unit_tokens(tokens: list[str]) -> list[str]:
    """Join space-separated header tokens such as ``Phase`` ``(deg)`` into one name."""
    names: list[str] = []
    for token in tokens:
        if names and (_BRACKETED.fullmatch(token) or names[-1].endswith(" /")):
            names[-1] += " " + token
        elif names and token == "/":
            names[-1] += " /"
        else:
            names.append(token)
    return names


def _is_units_row(cells: list[str], decimal_comma: bool) -> bool:
    """Whether every filled cell is a unit (``Hz``, ``[-]``, ``deg``) and none a number."""
    filled = [c for c in cells if c]
    return bool(filled) and all(
        _number(c, decimal_comma) is None and _compact(c.strip("()[] ")) in _UNITS for c in filled
    )


def _number(text: str, decimal_comma: bool) -> float | None:
    """The number a cell holds (NaN and infinity included), or None."""
    if decimal_comma and text.count(",") == 1 and "." not in text:
        text = text.replace(",", ".")
    if _NUMBER.fullmatch(text) is None:
        return None
    return float(text)


# --- header to columns -----------------------------------------------------------------------


def _key(text: str) -> str:
    """A header name as compared: lower case, without spaces, ``_`` and ``-``."""
    return re.sub(r"[\s_\-]+", "", text.casefold())


def _compact(text: str) -> str:
    """A unit, or a header named in columns, as compared: lower case, without spaces."""
    return re.sub(r"\s+", "", text.casefold())


def _parse_header(name: str) -> tuple[str, str | None]:
    """Split a header cell into its name key and its unit as written (None: no unit)."""
    key = _key(name)
    if key in _NAMES:
        return key, None
    match = _BRACKET_UNIT.fullmatch(name.strip()) or _SLASH_UNIT.fullmatch(name.strip())
    if match:
        return _key(match[1]), match[2].strip().strip("()[]").strip()
    for suffix in _SUFFIXES:
        if key.endswith(suffix) and key[: -len(suffix)] in _NAMES:
            return key[: -len(suffix)], suffix
    return key, None


def _header_unit(name: str, extra: str | None, line: int | None) -> tuple[str, str | None]:
    """Name key and unit of a header cell, with the unit from a units row if any."""
    key, unit = _parse_header(name)
    if extra:
        if unit is None:
            unit = extra
        elif _UNITS.get(_compact(unit)) != _UNITS.get(_compact(extra)):
            raise MeasurementError(
                f"the header says {unit!r} but the units row says {extra!r}",
                row=line,
                column=name,
            )
    return key, unit


def _classify(name: str, extra: str | None, line: int | None) -> tuple[str, float] | None:
    """Role and unit factor of a header cell, or None if it names nothing known."""
    key, unit = _header_unit(name, extra, line)
    quantity = _NAMES.get(key)
    if quantity is None:
        return None
    readings = _READINGS[quantity]
    canonical = None if unit is None else _UNITS.get(_compact(unit))
    if unit is not None and canonical is None:
        raise MeasurementError(
            f"unknown unit {unit!r} for a {quantity} column; {_accepted(readings)}",
            row=line,
            column=name,
        )
    if canonical not in readings:
        if quantity in ("phase", "loss angle") and unit is None:
            what = quantity.capitalize()
            raise MeasurementError(
                f"{quantity} without a unit: write {what} (deg) or {what} (rad)",
                row=line,
                column=name,
            )
        raise MeasurementError(
            f"a {quantity} column cannot be in {unit!r}; {_accepted(readings)}",
            row=line,
            column=name,
        )
    return readings[canonical]


def _accepted(readings: Mapping[str | None, object]) -> str:
    """The units a quantity may have, in words."""
    shown = ["no unit" if u is None else "-" if u == "1" else u for u in readings]
    return "accepted: " + ", ".join(shown)


def _guess_columns(table: _Table) -> list[_Column]:
    """The columns to read, from the header names."""
    if table.names is None:
        first = table.rows[0][0]
        raise MeasurementError(
            f"the file has no header row (line {first} is all numbers); name the columns "
            "with columns=, e.g. {'frequency_hz': '0', 'magnitude': '1', 'phase_deg': '2'}",
            row=first,
        )
    selected: list[_Column] = []
    for index, name in enumerate(table.names):
        if not name:
            continue
        extra = table.units[index] if table.units and index < len(table.units) else None
        found = _classify(name, extra, table.header_line)
        if found is not None:
            role, factor = found
            selected.append(_Column(role, index, name, factor))
    _check_roles(
        selected,
        table.header_line,
        f"the header on line {table.header_line} has {_listing(table.names)}",
    )
    return selected


def _map_columns(table: _Table, columns: Mapping[str, str]) -> list[_Column]:
    """The columns to read, from an explicit role -> column mapping."""
    unknown = [role for role in columns if role not in ROLES]
    if unknown:
        raise MeasurementError(
            f"unknown role {_listing(unknown)} in columns; the roles are {', '.join(ROLES)}",
            column=str(unknown[0]),
        )
    selected: list[_Column] = []
    taken: dict[int, str] = {}
    for role, reference in columns.items():
        index = _resolve(table, role, reference)
        if index in taken:
            raise MeasurementError(
                f"columns maps both {taken[index]} and {role} to the same column",
                column=str(reference),
            )
        taken[index] = role
        if table.names is None:
            selected.append(_Column(role, index, str(reference).strip()))
            continue
        name = table.names[index]
        extra = table.units[index] if table.units and index < len(table.units) else None
        _, unit = _header_unit(name, extra, table.header_line)
        canonical = None if unit is None else _UNITS.get(_compact(unit))
        factor = 1.0
        if canonical is not None:
            if canonical not in _ROLE_UNITS[role]:
                raise MeasurementError(
                    f"the header gives the unit {unit!r}, which does not fit the role {role} "
                    "it is mapped to in columns",
                    row=table.header_line,
                    column=name,
                )
            factor = _ROLE_UNITS[role][canonical]
        selected.append(_Column(role, index, name or str(reference).strip(), factor))
    _check_roles(selected, table.header_line, None)
    return selected


def _resolve(table: _Table, role: str, reference: object) -> int:
    """The index of the column a ``columns`` entry names."""
    if isinstance(reference, bool) or not isinstance(reference, str | int):
        raise MeasurementError(
            f"columns[{role!r}] must be a header name or a column index as a string, "
            f"got {reference!r}",
            column=role,
        )
    text = str(reference).strip()
    if table.names is not None:
        hits = [i for i, n in enumerate(table.names) if n and _compact(n) == _compact(text)]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise MeasurementError(
                f"the header names {text!r} more than once (columns {hits[0]} and {hits[1]})",
                row=table.header_line,
                column=text,
            )
    if _INDEX.fullmatch(text):
        index = int(text)
        if index >= table.width:
            raise MeasurementError(
                f"column index {index} (for {role}) is out of range: the file has "
                f"{table.width} columns, 0 to {table.width - 1}",
                column=text,
            )
        return index
    if table.names is None:
        raise MeasurementError(
            f"the file has no header row, so columns must give 0-based column indices as "
            f"strings ('0', '1', ...), not {text!r}",
            column=text,
        )
    raise MeasurementError(
        f"no column {text!r} (for {role}); the header on line {table.header_line} has "
        f"{_listing(table.names)}",
        row=table.header_line,
        column=text,
    )


def _check_roles(selected: Sequence[_Column], line: int | None, found: str | None) -> None:
    """Raise unless the columns give one frequency and one way to the magnitude.

    ``found`` lists the header for guessed columns; None for columns mapped explicitly.
    """
    choose = "map only one in columns" if found is None else "keep one, or choose with columns="
    by_quantity: dict[str, list[_Column]] = {}
    for column in selected:
        by_quantity.setdefault(_QUANTITY_OF_ROLE[column.role], []).append(column)

    def clash(group: Sequence[_Column], quantity: str) -> MeasurementError:
        names = [c.name for c in group]
        verb = "both give" if len(names) == 2 else "all give"
        return MeasurementError(
            f"columns {_listing(names)} {verb} the {quantity}; {choose}",
            row=line,
            column=names[-1],
        )

    for quantity, group in by_quantity.items():
        if len(group) > 1:
            raise clash(group, quantity)
    one = {q: group[0] for q, group in by_quantity.items()}
    if "frequency" not in one:
        advice = (
            "columns must map frequency_hz or frequency_rad_s"
            if found is None
            else f"{found}; name it Frequency (Hz), f [Hz], freq or omega (rad/s), "
            "or choose it with columns="
        )
        raise MeasurementError(f"no frequency column: {advice}", row=line)
    real, imag = one.get("real part"), one.get("imaginary part")
    if real is not None and imag is None:
        raise MeasurementError(
            "a real-part column needs an imaginary-part column (Re and Im)",
            row=line,
            column=real.name,
        )
    if imag is not None and real is None:
        raise MeasurementError(
            "an imaginary-part column needs a real-part column (Re and Im)",
            row=line,
            column=imag.name,
        )
    magnitude, phase = one.get("magnitude"), one.get("phase")
    if real is not None and imag is not None:
        if magnitude is not None:
            raise clash([magnitude, real, imag], "magnitude")
        if phase is not None:
            raise clash([real, imag, phase], "phase")
    elif magnitude is None:
        advice = (
            "columns must map magnitude, magnitude_db, or real and imag"
            if found is None
            else f"{found}; name it Magnitude, |H| or Magnitude (dB), or give Re and Im"
        )
        raise MeasurementError(
            f"no magnitude column (nor real and imaginary parts): {advice}", row=line
        )


# --- cells to numbers ------------------------------------------------------------------------


def _read_values(table: _Table, selected: Sequence[_Column]) -> dict[str, FloatArray]:
    """The numbers of the selected columns, one array per role, in file order."""
    n = len(table.rows)
    decimal_comma = table.delimiter in (";", "\t")
    width = table.width
    values = {c.role: np.empty(n, dtype=np.float64) for c in selected}
    for k, (line, cells) in enumerate(table.rows):
        if len(cells) != width:
            if len(cells) > width and not any(cells[width:]):
                cells = cells[:width]
            else:
                raise _count_error(table, line, cells)
        for column in selected:
            text = cells[column.index]
            if not text:
                raise MeasurementError(
                    "empty cell: the value is missing", row=line, column=column.name
                )
            value = _number(text, decimal_comma)
            if value is None:
                hint = ""
                if "," in text and not decimal_comma:
                    hint = " (a decimal comma is read only with ';' or tab as the delimiter)"
                raise MeasurementError(
                    f"cannot read {text!r} as a number{hint}", row=line, column=column.name
                )
            if not math.isfinite(value):
                raise MeasurementError(
                    f"{text!r} is not a finite number; NaN and infinity are not allowed",
                    row=line,
                    column=column.name,
                )
            values[column.role][k] = value
    return values


def _builder(by_role: Mapping[str, _Column], quantity: str | None) -> Callable[..., Measurement]:
    """``Measurement.from_stiffness`` for stiffness columns or when ``quantity`` says so,
    else ``from_arrays``; a quantity the columns contradict is refused."""
    stiffness = [c.name for role, c in by_role.items() if role in STIFFNESS_ROLES]
    if quantity not in (None, "transmissibility", "dynamic_stiffness"):
        raise OptionError(
            "quantity", f"choose transmissibility or dynamic_stiffness, got {quantity!r}"
        )
    if quantity == "transmissibility" and stiffness:
        raise MeasurementError(
            "the column is of a dynamic stiffness, but quantity is transmissibility",
            column=stiffness[0],
        )
    if stiffness or quantity == "dynamic_stiffness":
        return Measurement.from_stiffness
    return Measurement.from_arrays


def _count_error(table: _Table, line: int, cells: list[str]) -> MeasurementError:
    """The error for a row with too few or too many cells."""
    if table.names is not None:
        expected = f"the header on line {table.header_line} has {table.width} columns"
    else:
        expected = f"the first row (line {table.rows[0][0]}) has {table.width} cells"
    message = f"{len(cells)} cells, but {expected}"
    column = None
    if len(cells) < table.width:
        column = table.names[len(cells)] if table.names is not None else str(len(cells))
        message += f"; the row ends before column {column!r}"
    elif table.delimiter == ",":
        message += " (a decimal comma needs ';' or tab as the delimiter)"
    return MeasurementError(message, row=line, column=column or None)


def _cell_as_written(
    table: _Table, by_role: Mapping[str, _Column]
) -> Callable[[str, int], str | None]:
    """The cell behind the value of a field of Measurement.from_arrays at a point, quoted."""

    def shown(field: str, k: int) -> str | None:
        roles = ("frequency_hz", "frequency_rad_s") if field == "frequency_hz" else (field,)
        column = next((by_role[r] for r in roles if r in by_role), None)
        return None if column is None else repr(table.rows[k][1][column.index])

    return shown


def _line(table: _Table, k: int) -> int | None:
    """The file line of data row ``k`` (0-based), if the table has it."""
    return table.rows[k][0] if k < len(table.rows) else None


def _header_of_field(field: str | None, by_role: Mapping[str, _Column]) -> str | None:
    """The header that holds a field named in an error of Measurement.from_arrays."""
    names = {role: c.name for role, c in by_role.items()}
    for role in ("frequency_hz", "frequency_rad_s"):
        if role in names:
            names["frequency_hz"] = names[role]
    for role in ("phase_deg", "phase_rad"):
        if role in names:
            names["phase"] = names[role]
    if "real" in names and "imag" in names:
        names["real/imag"] = f"{names['real']}/{names['imag']}"
    return names.get(field or "", field)


def _listing(items: Iterable[object]) -> str:
    """Quoted items joined with commas and a final 'and'."""
    quoted = [repr(str(i)) for i in items]
    if len(quoted) <= 1:
        return "".join(quoted) or "no columns"
    return ", ".join(quoted[:-1]) + " and " + quoted[-1]

"""Universal File Format dataset 58 (and 58b) files as measurements.

A file may hold several records (:mod:`fitting.uff_records` splits and parses
them). The measurement is

* a ratio record: function type 5 (transmissibility) or 4 (frequency response
  function) of one motion over the same motion, complex or real (a modulus),
  with a coherence record (type 6) of the same response and reference as its
  coherence column; or
* a pair of time responses (type 1) of the bogie and the body, turned into a
  transmissibility by :func:`fitting.spectral.estimate_transmissibility`.

Which records: :class:`UffSelection` picks by ``record`` (its index among the
file's dataset 58 records, from 0) or by ``response`` and ``reference``
(``NODE`` or ``NODE:DIR``, the direction a number or ``+Z``-style). Without a
selection the file must leave one choice; otherwise the error lists the
records found (index, type, nodes and directions, points). A pair of time
responses is told apart by the selection (``response`` the body,
``reference`` the bogie) or by their names (``bogie``, ``input``, ``z0`` and
``body``, ``output``, ``z``, as in CSV headers).

Units come from each record's axis records: the abscissa in Hz (or rad/s,
divided by 2 pi; seconds for time responses); the ordinate and its
denominator by their unit labels (``m``, ``mm``, ``m/s``, ``m/s^2``, ``g``,
:data:`fitting.time_record_reader.SIGNAL_UNITS`) or specific data types
(8 displacement, 11 velocity, 12 acceleration). Two quantities that differ
(acceleration over displacement), a force, or a unit not known are refused
naming the record.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from fitting.measurement import MAX_POINTS, Measurement
from fitting.spectral import SpectralOptions, estimate_transmissibility
from fitting.time_record_reader import SIGNAL_UNITS, TIME_UNITS, signal_unit
from fitting.uff_records import UffRecord, uff_records
from model.errors import MeasurementError, OptionError

__all__ = ["FUNCTION_TYPES", "UffSelection", "read_uff"]

FloatArray = npt.NDArray[np.float64]

#: The function types read, by number.
FUNCTION_TYPES = {1: "time response", 4: "frequency response", 5: "transmissibility",
                  6: "coherence"}  # fmt: skip
#: Specific data type -> quantity, for the ordinate and its denominator.
_SPECIFIC = {8: "displacement", 11: "velocity", 12: "acceleration", 9: "force", 13: "force"}
_DIRECTIONS = {"x": 1, "y": 2, "z": 3, "rx": 4, "ry": 5, "rz": 6}
_BOGIE_NAMES, _BODY_NAMES = ("bogie", "input", "z0"), ("body", "output", "z")


@dataclass(frozen=True)
class UffSelection:
    """Which records of a UFF file make the measurement.

    Attributes
    ----------
    record : int or None
        Index of the ratio record among the file's dataset 58 records (from 0).
    response, reference : str or None
        ``NODE`` or ``NODE:DIR`` of the response (the body) and the reference
        (the bogie); ``DIR`` a number (3) or a signed axis (``+Z``, ``-X``).
    """

    record: int | None = None
    response: str | None = None
    reference: str | None = None

    def __post_init__(self) -> None:
        if self.record is not None and (isinstance(self.record, bool) or self.record < 0):
            raise OptionError("record", f"must be a record index from 0, got {self.record!r}")
        for name in ("response", "reference"):
            value = getattr(self, name)
            if value is not None:
                _node_spec(name, value)

    def given(self) -> list[str]:
        """The names of the fields given."""
        return [n for n in ("record", "response", "reference") if getattr(self, n) is not None]


def _node_spec(name: str, text: str) -> tuple[int, int | None]:
    """``(node, direction or None)`` of ``NODE`` or ``NODE:DIR``."""
    m = re.fullmatch(r"\s*(\d+)\s*(?::\s*([+-]?)\s*(\d|r?[xyz])\s*)?", str(text), re.IGNORECASE)
    if m is None:
        raise OptionError(name, f"give NODE or NODE:DIR (2:+Z, 2:3), got {text!r}")
    if m.group(3) is None:
        return int(m.group(1)), None
    axis = m.group(3).lower()
    direction = int(axis) if axis.isdigit() else _DIRECTIONS[axis]
    return int(m.group(1)), -direction if m.group(2) == "-" else direction


def _dof(node: int, direction: int) -> str:
    names = {v: k.upper() for k, v in _DIRECTIONS.items()}
    axis = names.get(abs(direction))
    return (
        f"{node}:{direction}" if axis is None else f"{node}:{'-' if direction < 0 else '+'}{axis}"
    )


def _listing(records: Sequence[UffRecord]) -> str:
    """One line per record: index, type, response and reference, points."""
    return "; ".join(
        f"record {r.index}: type {r.func_type} ({FUNCTION_TYPES.get(r.func_type, 'other')}), "
        f"response {_dof(*r.node('rsp'))}, reference {_dof(*r.node('ref'))}, {r.x.size} points"
        + (f", {r.label('id1')!r}" if r.label("id1") else "")
        for r in records
    )


def _matches(record: UffRecord, which: str, spec: str | None) -> bool:
    if spec is None:
        return True
    node, direction = _node_spec("response" if which == "rsp" else "reference", spec)
    got_node, got_dir = record.node(which)
    return got_node == node and (direction is None or got_dir == direction)


def _selected(records: list[UffRecord], selection: UffSelection) -> list[UffRecord]:
    """The records the selection leaves (all of them without one)."""
    if selection.record is not None:
        if selection.record >= len(records):
            raise OptionError(
                "record", f"the file has {len(records)} records (0 to {len(records) - 1}): "
                f"{_listing(records)}",
            )  # fmt: skip
        return [records[selection.record]]
    return [
        r
        for r in records
        if _matches(r, "rsp", selection.response) and _matches(r, "ref", selection.reference)
    ]


def read_uff(
    data: bytes,
    selection: UffSelection | None = None,
    spectral: SpectralOptions | None = None,
    max_points: int = MAX_POINTS,
    averages: float | None = None,
) -> Measurement:
    """The measurement of a UFF file: one ratio record, or a pair of time responses.

    Parameters
    ----------
    data : bytes
        The file's content.
    selection : UffSelection, optional
        Which records (see the module docstring).
    spectral : SpectralOptions, optional
        For time responses: segment, overlap and estimator (the sample rate
        comes from the records).
    max_points : int
        Most frequency points accepted.
    averages : float, optional
        The number of averages behind a coherence record [-] (a record does not
        say); refused for time responses, which give their own.

    Raises
    ------
    MeasurementError
        Naming the record that cannot be read or used, or listing the records
        when the choice is ambiguous or there is none.
    OptionError
        A selection or option that does not fit the file.
    """
    selection = selection or UffSelection()
    records = uff_records(data)
    ratios = [r for r in _selected(records, selection) if r.func_type in (4, 5)]
    times = [r for r in records if r.func_type == 1 and selection.record is None]
    sha = hashlib.sha256(data).hexdigest()
    if len(ratios) == 1:
        if spectral is not None and spectral.given():
            raise OptionError(spectral.given()[0], "is for time responses; this record is a ratio")
        coherence = _coherence_of(ratios[0], records)
        measured = _from_ratio(ratios[0], coherence, max_points, averages)
        return replace(measured, sha256=sha)
    if len(ratios) > 1:
        raise MeasurementError(
            f"the file holds {len(ratios)} ratio records: choose one with record, or response "
            f"and reference. {_listing(records)}"
        )
    if times:
        if averages is not None:
            raise OptionError("averages", "is for a coherence record; time responses give theirs")
        bogie, body = _time_pair(times, selection, records)
        return replace(_from_time_pair(bogie, body, spectral, max_points), sha256=sha)
    raise MeasurementError(
        "no transmissibility (type 5), frequency response (type 4) or pair of time responses "
        f"(type 1) {'matches the selection' if selection.given() else 'found'}: "
        f"{_listing(records)}"
    )


def _unit(record: UffRecord, axis: str) -> tuple[str | None, float]:
    """``(quantity or None, factor to SI)`` of the ordinate (``"ordinate"``) or its
    denominator (``"orddenom"``), from its unit label, else its specific data type."""
    label = record.label(f"{axis}_axis_units_lab")
    specific = _SPECIFIC.get(int(record.header.get(f"{axis}_spec_data_type", 0) or 0))
    if label.lower() in ("n", "kn"):
        return "force", 1000.0 if label.lower() == "kn" else 1.0
    reading = signal_unit(label) if label else None
    if reading is not None:
        return reading
    if label and label not in ("-", "1"):
        what = "ordinate" if axis == "ordinate" else "ordinate denominator"
        raise MeasurementError(
            f"record {record.index}: the {what} unit {label!r} is not known; known: "
            f"{', '.join(SIGNAL_UNITS)}",
            column=f"record {record.index}",
        )
    return specific, 1.0


def _ratio_factor(record: UffRecord) -> tuple[float, list[str]]:
    """The factor that makes the record's ratio dimensionless, and notes; refuses a ratio
    of two quantities or of a force."""
    (num, f_num), (den, f_den) = _unit(record, "ordinate"), _unit(record, "orddenom")
    where = f"record {record.index}"
    if "force" in (num, den):
        raise MeasurementError(
            f"{where}: a ratio with a force ({num or '?'} over {den or '?'}) is not a "
            "transmissibility; give the body's motion over the bogie's",
            column=where,
        )
    if num is not None and den is not None and num != den:
        raise MeasurementError(
            f"{where}: the ratio is {num} over {den}; a transmissibility is one motion over "
            "the same motion: give both as the same quantity",
            column=where,
        )
    notes = []
    if num is None and den is None:
        notes.append(f"{where}: no units given; read as a dimensionless ratio")
    if f_num != f_den:
        notes.append(f"{where}: the ratio was scaled by {f_num / f_den:g} to SI units")
    return f_num / f_den, notes


def _frequency_hz(record: UffRecord) -> tuple[FloatArray, list[str]]:
    """The abscissa in Hz; refuses one that is not a frequency."""
    label = record.label("abscissa_axis_units_lab").lower().replace(" ", "")
    specific = int(record.header.get("abscissa_spec_data_type", 0) or 0)
    if label in ("rad/s", "rad/sec"):
        return record.x / (2.0 * math.pi), [f"record {record.index}: rad/s divided by 2 pi"]
    if label in ("", "hz", "khz") and specific in (0, 1, 18):
        return record.x * (1e3 if label == "khz" else 1.0), []
    raise MeasurementError(
        f"record {record.index}: the abscissa is not a frequency in Hz (unit "
        f"{label or 'none'!r}, specific data type {specific})",
        column=f"record {record.index}",
    )


def _coherence_of(ratio: UffRecord, records: list[UffRecord]) -> UffRecord | None:
    """The coherence record of the ratio's response and reference, if there is one."""
    same = [r for r in records if r.func_type == 6 and r.node("rsp") == ratio.node("rsp")
            and r.node("ref") == ratio.node("ref")]  # fmt: skip
    if len(same) > 1:
        raise MeasurementError(
            f"records {', '.join(str(r.index) for r in same)} are all coherences of the "
            f"response and reference of record {ratio.index}; keep one",
            column=f"record {same[1].index}",
        )
    pick = same[0] if same else None
    if pick is not None and (pick.x.size != ratio.x.size or not np.allclose(pick.x, ratio.x)):
        raise MeasurementError(
            f"record {pick.index}: the coherence has other frequencies than record {ratio.index}",
            column=f"record {pick.index}",
        )
    return pick


def _from_ratio(
    record: UffRecord, coherence: UffRecord | None, max_points: int, averages: float | None
) -> Measurement:
    """The measurement of a ratio record, with its coherence record."""
    f, notes = _frequency_hz(record)
    factor, unit_notes = _ratio_factor(record)
    values = np.asarray(record.data) * factor
    if f.size and f[0] == 0.0:  # an analyser's DC line: no transmissibility there
        f, values = f[1:], values[1:]
        notes.append(f"record {record.index}: the 0 Hz line was left out")
        if coherence is not None:
            coherence = replace(coherence, x=coherence.x[1:], data=np.asarray(coherence.data)[1:])
    kind = FUNCTION_TYPES[record.func_type]
    read = [f"UFF record {record.index} ({kind}, response {_dof(*record.node('rsp'))}, "
            f"reference {_dof(*record.node('ref'))}) read"]  # fmt: skip
    coh = None if coherence is None else np.real(np.asarray(coherence.data))
    if coherence is not None:
        read.append(f"coherence from UFF record {coherence.index}")
    try:
        if np.iscomplexobj(values):
            m = Measurement.from_arrays(f, real=values.real, imag=values.imag, coherence=coh,
                                        averages=averages, max_points=max_points)  # fmt: skip
        else:
            m = Measurement.from_arrays(f, magnitude=values, coherence=coh, averages=averages,
                                        max_points=max_points)  # fmt: skip
    except MeasurementError as exc:  # named by the record that holds the values
        index = coherence.index if exc.column == "coherence" and coherence else record.index
        raise MeasurementError(
            f"record {index}: {exc}", column=f"record {index}", index=exc.index
        ) from exc
    return replace(m, notes=(*read, *notes, *unit_notes, *m.notes))


def _named(record: UffRecord, names: tuple[str, ...]) -> bool:
    words = re.split(r"[^a-z0-9]+", " ".join(
        record.label(k).lower() for k in ("id1", "id2", "rsp_ent_name")))  # fmt: skip
    return any(name in words for name in names)


def _time_pair(
    times: list[UffRecord], selection: UffSelection, records: list[UffRecord]
) -> tuple[UffRecord, UffRecord]:
    """The bogie's and the body's time responses."""
    if selection.response is not None or selection.reference is not None:
        if selection.response is None or selection.reference is None:
            missing = "response" if selection.response is None else "reference"
            raise OptionError(
                missing, "give both response (the body) and reference (the bogie) to pick a "
                f"pair of time responses. {_listing(records)}",
            )  # fmt: skip
        body = [r for r in times if _matches(r, "rsp", selection.response)]
        bogie = [r for r in times if _matches(r, "rsp", selection.reference)]
    else:  # a name of the bogie wins: "bogie z" is the bogie's
        bogie = [r for r in times if _named(r, _BOGIE_NAMES)]
        body = [r for r in times if _named(r, _BODY_NAMES) and r not in bogie]
    if len(body) == 1 and len(bogie) == 1 and body[0] is not bogie[0]:
        return bogie[0], body[0]
    raise MeasurementError(
        "cannot tell the bogie's and the body's time responses apart: give response (the "
        "body's NODE:DIR) and reference (the bogie's), or name them bogie and body in ID "
        f"line 1. {_listing(records)}"
    )


def _seconds(record: UffRecord) -> float:
    """The factor of a time response's abscissa unit to seconds (s, ms; none: s)."""
    label = record.label("abscissa_axis_units_lab").lower().replace(" ", "")
    factor = TIME_UNITS.get(label or "s")
    if factor is None:
        raise MeasurementError(
            f"record {record.index}: the time unit {label!r} is not known; known: "
            f"{', '.join(TIME_UNITS)}",
            column=f"record {record.index}",
        )
    return factor


def _from_time_pair(
    bogie: UffRecord, body: UffRecord, spectral: SpectralOptions | None, max_points: int
) -> Measurement:
    """The transmissibility of a pair of time responses."""
    spectral = spectral or SpectralOptions()
    if spectral.sample_rate_hz is not None:
        raise OptionError("sample_rate_hz", "the time responses give their own sample rate")
    signals = []
    for record in (bogie, body):
        quantity, factor = _unit(record, "ordinate")
        step = float(record.header.get("abscissa_inc", 0.0) or 0.0) * _seconds(record)
        if int(record.header.get("abscissa_spacing", 0)) != 1 or step <= 0:
            raise MeasurementError(
                f"record {record.index}: a time response must be evenly sampled",
                column=f"record {record.index}",
            )
        signals.append((quantity, factor, step, np.real(np.asarray(record.data))))
    (q0, f0, dt0, x0), (q1, f1, dt1, x1) = signals
    starts = [float(r.header.get("abscissa_min", 0.0) or 0.0) * _seconds(r) for r in (bogie, body)]
    if not math.isclose(*starts, abs_tol=1e-3 * dt0):
        raise MeasurementError(
            f"records {bogie.index} and {body.index}: the time responses start at different "
            f"times ({starts[0]:g} and {starts[1]:g} s); give records of the same samples"
        )
    if q0 != q1 or not math.isclose(dt0, dt1, rel_tol=1e-6) or x0.size != x1.size:
        raise MeasurementError(
            f"records {bogie.index} and {body.index}: the bogie's and the body's time "
            f"responses differ in quantity ({q0} and {q1}), step ({dt0:g} and {dt1:g} s) or "
            f"length ({x0.size} and {x1.size})"
        )
    m = estimate_transmissibility(
        x0 * f0, x1 * f1, sample_rate_hz=1.0 / dt0, segment_s=spectral.segment_s,
        overlap=spectral.overlap, estimator=spectral.estimator, max_points=max_points,
    )  # fmt: skip
    read = (f"time responses of {q0 or 'unknown quantity'}: bogie UFF record {bogie.index}, "
            f"body record {body.index}, {x0.size} samples at {1.0 / dt0:g} Hz")  # fmt: skip
    return replace(m, notes=(read, *m.notes))

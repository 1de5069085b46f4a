"""One entry point for a measurement, whatever form it arrives in.

:func:`read_measurement` accepts

* a :class:`~fitting.measurement.Measurement`: returned as it is;
* a path (``pathlib.Path`` or another ``os.PathLike``): a CSV file, of a
  transmissibility or of time records (``time, bogie, body``), or a UFF
  dataset 58 file;
* ``bytes``: the content of a CSV file;
* a ``str``: CSV text if it holds a line break, else the path of a CSV file;
* a mapping of arrays, as the JSON API sends them: the keys are those of
  :data:`MAPPING_KEYS`, ``frequency_hz`` is required, and the rest follows
  :meth:`~fitting.measurement.Measurement.from_arrays`::

      {"frequency_hz": [0.5, 0.6, ...],
       "magnitude": [1.02, 1.03, ...],      # or "magnitude_db", or "real" and "imag"
       "phase_deg": [-0.8, -1.0, ...],      # or "phase_rad"; optional
       "coherence": [0.99, 0.99, ...],      # optional, with "averages": 16
       "sigma": 0.01}                       # optional, instead of coherence

  or a dynamic stiffness (``"quantity": "dynamic_stiffness"``, told by its fields too):
  ``dynamic_stiffness_n_per_m`` or ``storage_stiffness_n_per_m`` with
  ``loss_angle_deg``, or ``real`` and ``imag`` [N/m]
  (:meth:`~fitting.measurement.Measurement.from_stiffness`).

The CSV format is described in :mod:`fitting.csv_reader`. Every failure is a
:class:`~model.errors.MeasurementError`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeAlias

from fitting.csv_reader import STIFFNESS_ROLES, _read_file, read_csv
from fitting.measurement import MAX_POINTS, Measurement
from fitting.spectral import SpectralOptions, estimate_transmissibility
from fitting.time_record_reader import is_time_records, read_time_records
from fitting.uff_reader import UffSelection, read_uff
from fitting.uff_records import is_uff, uff_records
from model.errors import MeasurementError, OptionError

__all__ = [
    "MAPPING_KEYS",
    "QUANTITIES",
    "MeasurementSource",
    "holds_time_records",
    "read_measurement",
]

#: What :func:`read_measurement` accepts.
MeasurementSource: TypeAlias = Measurement | str | bytes | os.PathLike[str] | Mapping[str, Any]

#: The keys a mapping of arrays may have (the fields of the JSON API).
MAPPING_KEYS: tuple[str, ...] = (
    "frequency_hz",
    "magnitude",
    "magnitude_db",
    "real",
    "imag",
    "phase_deg",
    "phase_rad",
    "coherence",
    "averages",
    "sigma",
    "sigma_phase",
    "quantity",
    *STIFFNESS_ROLES,
)
#: What a mapping's ``quantity`` may be.
QUANTITIES = ("transmissibility", "dynamic_stiffness")


def read_measurement(
    source: MeasurementSource,
    *,
    columns: Mapping[str, str] | None = None,
    averages: float | None = None,
    min_points: int = 10,
    max_points: int = MAX_POINTS,
    spectral: SpectralOptions | None = None,
    uff: UffSelection | None = None,
    quantity: str | None = None,
) -> Measurement:
    """Read a measured transmissibility from a file, CSV text or bytes, or arrays.

    A CSV source of time records of the bogie and the body
    (:mod:`fitting.time_record_reader`, told by its header) is turned into a
    transmissibility by :func:`~fitting.spectral.estimate_transmissibility`.
    A Universal File Format source (dataset 58 or 58b, told by its first
    lines) is read by :func:`fitting.uff_reader.read_uff`.

    Parameters
    ----------
    source : Measurement, os.PathLike, bytes, str or mapping
        A measurement (returned as it is, the other arguments unused); the
        path of a CSV file; the bytes of a CSV file; a ``str``, which is CSV
        text when it holds a line break and a path otherwise; or a mapping of
        arrays with the keys :data:`MAPPING_KEYS` (frequencies in Hz,
        magnitude [-] or [dB], phase [deg] or [rad], coherence [-], averages
        [-], sigma [-], sigma_phase [rad]).
    columns : mapping of str to str, optional
        For CSV only: role -> column, see :func:`fitting.csv_reader.read_csv`.
    averages : float, optional
        Number of averages behind the coherence [-], when the source does not
        give it.
    min_points : int
        Fewest frequency points accepted.
    max_points : int
        Most frequency points accepted (a measurement given as it is is not
        checked again).
    spectral : SpectralOptions, optional
        For time records: the sample rate (without a time column), segment,
        overlap and estimator. Refused for a transmissibility.
    uff : UffSelection, optional
        For a UFF file: which records (:mod:`fitting.uff_reader`). Refused for CSV.
    quantity : {"transmissibility", "dynamic_stiffness"}, optional
        What a CSV file or a mapping holds, when its columns do not say (real and
        imaginary parts of a dynamic stiffness); refused for UFF and time records.

    Returns
    -------
    Measurement

    Raises
    ------
    MeasurementError
        If the source cannot be read (``file not found: ...``), has an unknown
        key or form, or does not hold a valid measurement.
    """
    if isinstance(source, Measurement):
        return source
    if isinstance(source, str) and not source.strip():
        raise MeasurementError("empty source: give CSV text or the path of a CSV file")
    if isinstance(source, str | bytes | os.PathLike):
        if isinstance(source, str) and "\n" not in source and "\r" not in source:
            source = Path(source)
        if isinstance(source, os.PathLike):  # read once: sniffed, then parsed
            source = _read_file(source)
        options = _FileOptions(columns, averages, spectral, uff, quantity)
        return _from_file(source, options, limits=(min_points, max_points))
    if isinstance(source, Mapping):
        if columns is not None:
            raise MeasurementError("columns applies to CSV only, not to a mapping of arrays")
        if quantity is not None:
            source = _with_quantity(source, quantity)
        return _from_mapping(source, averages=averages, limits=(min_points, max_points))
    raise MeasurementError(
        f"cannot read a measurement from an object of type {type(source).__name__}: give a "
        "path, CSV text or bytes, a mapping of arrays, or a Measurement"
    )


def holds_time_records(content: bytes) -> bool:
    """Whether a file's content is time records: CSV of the bogie and the body, or UFF with
    time responses (function type 1). Where one set of time-record options applies to
    several files (a load campaign), it applies to these."""
    if is_uff(content):
        try:
            return any(r.func_type == 1 for r in uff_records(content))
        except MeasurementError:
            return False  # its reading says what is wrong
    return is_time_records(content)


@dataclass(frozen=True)
class _FileOptions:
    """What :func:`read_measurement` was told about a file, each for one kind of file."""

    columns: Mapping[str, str] | None
    averages: float | None
    spectral: SpectralOptions | None
    uff: UffSelection | None
    quantity: str | None = None


def _from_file(source: str | bytes, o: _FileOptions, limits: tuple[int, int]) -> Measurement:
    """The measurement of a file's content: UFF, time records or a transmissibility as CSV,
    told by the content; an option for another kind of file is refused."""
    raw = source.encode("latin-1", errors="replace") if isinstance(source, str) else source
    if o.quantity is not None and (is_uff(raw) or is_time_records(source)):
        raise OptionError("quantity", "is for CSV columns; this file says what it holds")
    if is_uff(raw):
        if o.columns is not None:
            raise OptionError("columns", "is for CSV; a UFF record names its own columns")
        return read_uff(raw, o.uff, o.spectral, max_points=limits[1], averages=o.averages)
    if o.uff is not None and o.uff.given():
        raise OptionError(o.uff.given()[0], "is for UFF files; this file is CSV")
    if is_time_records(source):
        for name, given in (("columns", o.columns), ("averages", o.averages)):
            if given is not None:
                raise OptionError(
                    name, "is for a transmissibility; time records give their own averages"
                )
        return _from_time_records(source, o.spectral or SpectralOptions(), limits[1])
    if o.spectral is not None and o.spectral.given():
        name = o.spectral.given()[0]
        raise OptionError(name, "is for time records; this file holds a transmissibility")
    return read_csv(
        source, columns=o.columns, averages=o.averages, min_points=limits[0],
        max_points=limits[1], quantity=o.quantity,
    )  # fmt: skip


def _with_quantity(arrays: Mapping[str, Any], quantity: str) -> dict[str, Any]:
    """The arrays with ``quantity`` added; one they already give otherwise is refused."""
    if arrays.get("quantity") not in (None, quantity):
        raise MeasurementError(
            f"quantity given both in the arrays ({arrays['quantity']!r}) and as an argument "
            f"({quantity!r}); give one",
            column="quantity",
        )
    return {**arrays, "quantity": quantity}


def _from_time_records(
    source: str | bytes | os.PathLike[str], spectral: SpectralOptions, max_points: int
) -> Measurement:
    """The transmissibility estimated from a CSV file of time records."""
    records = read_time_records(source)
    if records.time_s is not None and spectral.sample_rate_hz is not None:
        raise OptionError(
            "sample_rate_hz", "the file has a time column, which gives the rate: leave it out"
        )
    if records.time_s is None and spectral.sample_rate_hz is None:
        raise MeasurementError(
            "time records without a time column: give the sample rate (sample_rate_hz)",
            column="time",
        )
    try:
        m = estimate_transmissibility(
            records.bogie, records.body, time_s=records.time_s,
            sample_rate_hz=spectral.sample_rate_hz, segment_s=spectral.segment_s,
            overlap=spectral.overlap, estimator=spectral.estimator, max_points=max_points,
        )  # fmt: skip
    except MeasurementError as exc:  # a sample named by its index: name its file line
        if exc.index is None or records.rows is None or exc.index >= records.rows.size:
            raise
        column = records.headers.get(str(exc.column), exc.column)
        raise MeasurementError(exc.reason, row=int(records.rows[exc.index]), column=column) from exc
    read = f"time records of {records.quantity} ({records.bogie.size} samples) read"
    return replace(m, notes=(read, *records.notes, *m.notes), sha256=records.sha256)


def _from_mapping(
    arrays: Mapping[Any, Any], *, averages: float | None, limits: tuple[int, int]
) -> Measurement:
    """Validate the keys of a mapping of arrays and build the measurement."""
    unknown = [key for key in arrays if key not in MAPPING_KEYS]
    if unknown:
        raise MeasurementError(
            f"unknown key {unknown[0]!r}; the keys are {', '.join(MAPPING_KEYS)}",
            column=str(unknown[0]),
        )
    if arrays.get("frequency_hz") is None:
        raise MeasurementError("frequency_hz is required", column="frequency_hz")
    kwargs: dict[str, Any] = {k: v for k, v in arrays.items() if v is not None}
    build = _builder(kwargs)
    if averages is not None:
        if kwargs.get("averages") is not None:
            raise MeasurementError(
                "averages given both in the arrays and as an argument; give one",
                column="averages",
            )
        kwargs["averages"] = averages
    return build(min_points=limits[0], max_points=limits[1], **kwargs)


def _builder(kwargs: dict[str, Any]) -> Callable[..., Measurement]:
    """``Measurement.from_arrays``, or ``from_stiffness`` for a dynamic stiffness (told by
    ``quantity`` or its fields); ``quantity`` is taken out of ``kwargs``."""
    quantity = kwargs.pop("quantity", None)
    if quantity is not None and quantity not in QUANTITIES:
        raise MeasurementError(
            f"quantity must be one of {', '.join(QUANTITIES)}, got {quantity!r}", column="quantity"
        )
    stiffness = [k for k in STIFFNESS_ROLES if k in kwargs]
    if quantity == "transmissibility" and stiffness:
        raise MeasurementError(
            f"{stiffness[0]} is a field of a dynamic stiffness, not of a transmissibility",
            column=stiffness[0],
        )
    if quantity != "dynamic_stiffness" and not stiffness:
        return Measurement.from_arrays
    of_h = [k for k in ("magnitude", "magnitude_db", "phase_deg", "phase_rad") if k in kwargs]
    if of_h:
        raise MeasurementError(
            f"{of_h[0]} is a field of a transmissibility; a dynamic stiffness takes "
            f"{', '.join(STIFFNESS_ROLES)} or real and imag [N/m]",
            column=of_h[0],
        )
    return Measurement.from_stiffness

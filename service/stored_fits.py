"""Stored measurements and fits as jobs: how their bytes are read, what is kept of them.

A stored measurement keeps the bytes as uploaded (a file, or the canonical
JSON of arrays) with how they are read (:func:`reading_of`: columns,
averages, quantity, time-record and UFF options), so that a fit made from it
later reads exactly what the upload read. :func:`summarize` and
:func:`answer_json` run in a worker process: the first parses an upload and
keeps its arrays, the second identifies from a stored measurement (its
:class:`~service.fits.FitJob` made by :func:`job_for`) and gives the result's
JSON.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import orjson

from fitting import FitOptions, Measurement, read_measurement
from fitting.reading import holds_time_records
from fitting.spectral import SpectralOptions
from fitting.uff_reader import UffSelection
from service import fits, load_case_fits
from service.formats import Representation, encode

__all__ = [
    "JSON_MEDIA_TYPE",
    "answer_json",
    "answer_load_cases_json",
    "arrays_content",
    "job_for",
    "load_case_job",
    "present",
    "reading_of",
    "request_digest",
    "summarize",
    "summarize_case",
]

#: The media type of a measurement given as JSON arrays.
JSON_MEDIA_TYPE = "application/json"


def reading_of(
    *,
    columns: Mapping[str, str] | None = None,
    averages: float | None = None,
    quantity: str | None = None,
    spectral: SpectralOptions | None = None,
    uff: UffSelection | None = None,
) -> dict[str, Any]:
    """How an upload's bytes are read, as JSON (only what differs from the defaults)."""
    reading: dict[str, Any] = {"columns": dict(columns) if columns else None,
                               "averages": averages, "quantity": quantity}  # fmt: skip
    if spectral is not None and spectral != SpectralOptions():
        reading["spectral"] = dataclasses.asdict(spectral)
    if uff is not None and uff != UffSelection():
        reading["uff"] = dataclasses.asdict(uff)
    return {k: v for k, v in reading.items() if v is not None}


def arrays_content(arrays: Mapping[str, Any]) -> bytes:
    """The canonical bytes of JSON arrays (sorted keys), whose SHA-256 identifies them."""
    return orjson.dumps(dict(arrays), option=orjson.OPT_SORT_KEYS)


def request_digest(request: Mapping[str, Any]) -> str:
    """SHA-256 of a fit request's canonical JSON, to tell a retry from a new request."""
    try:
        canonical = orjson.dumps(dict(request), option=orjson.OPT_SORT_KEYS)
    except TypeError:  # an integer past 64 bits, which orjson does not write
        canonical = json.dumps(dict(request), sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(canonical).hexdigest()


def _read(content: bytes, media_type: str, reading: Mapping[str, Any], max_points: int) -> Any:
    if media_type == JSON_MEDIA_TYPE:
        arrays = json.loads(content)
        return fits.read_body_measurement(arrays, field="measurement", max_points=max_points)
    return read_measurement(
        content,
        columns=reading.get("columns"),
        averages=reading.get("averages"),
        quantity=reading.get("quantity"),
        spectral=SpectralOptions(**reading["spectral"]) if "spectral" in reading else None,
        uff=UffSelection(**reading["uff"]) if "uff" in reading else None,
        max_points=max_points,
    )


def _arrays(measurement: Measurement) -> dict[str, Any]:
    """The parsed arrays kept with a measurement (phase in degrees)."""

    def listed(a: Any) -> list[float] | None:
        return None if a is None else np.asarray(a, dtype=np.float64).tolist()

    phase = measurement.phase_rad
    return {
        "frequency_hz": listed(measurement.frequency_hz),
        "magnitude": listed(measurement.magnitude),
        "phase_deg": None if phase is None else listed(np.degrees(phase)),
        "coherence": listed(measurement.coherence),
        "sigma_log_magnitude": listed(measurement.sigma_log_magnitude),
    }


def summarize(
    content: bytes, media_type: str, reading: Mapping[str, Any], max_points: int
) -> dict[str, Any]:
    """Run in a worker: parse an upload and keep its arrays.

    Raises
    ------
    MeasurementError
        If the bytes cannot be read as a measurement (naming the row and
        column, or the body field of JSON arrays).
    """
    measurement = _read(content, media_type, reading, max_points)
    return {
        "n_points": measurement.n_points,
        "quantity": measurement.quantity,
        "has_phase": measurement.has_phase,
        "notes": list(measurement.notes),
        "arrays": _arrays(measurement),
    }


def summarize_case(
    content: bytes, media_type: str, spectral: SpectralOptions | None, max_points: int
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run in a worker: how one uploaded load case is read (the time-record options only for
    a file of time records), and its summary (:func:`summarize`)."""
    reading = reading_of(spectral=spectral if holds_time_records(content) else None)
    return reading, summarize(content, media_type, reading, max_points)


def job_for(
    measurement: Mapping[str, Any],
    *,
    mass: float,
    stiffness: float,
    options: FitOptions,
    max_points: int,
) -> fits.FitJob:
    """The identification of a stored measurement (a row with its ``content``)."""
    reading = measurement["reading"]
    source: Any = measurement["content"]
    if measurement["media_type"] == JSON_MEDIA_TYPE:
        source = json.loads(source)
    return fits.FitJob(
        source=source,
        mass=mass,
        stiffness=stiffness,
        options=options,
        columns=reading.get("columns"),
        averages=reading.get("averages"),
        max_points=max_points,
        spectral=SpectralOptions(**reading["spectral"]) if "spectral" in reading else None,
        uff=UffSelection(**reading["uff"]) if "uff" in reading else None,
        quantity=reading.get("quantity"),
    )


def load_case_job(
    body: Mapping[str, Any], measurements: Sequence[Mapping[str, Any]], max_points: int
) -> load_case_fits.LoadCaseJob:
    """The load-case fit of a stored request whose cases name stored measurements (rows with
    their ``content``, in the order of ``body["cases"]``), read as they were uploaded.

    Every such case came as a file part of ``POST /v1/fits/load-cases/upload`` and keeps
    its file's name (``file``), which a read error names."""
    sources = []
    for case, kept in zip(body["cases"], measurements, strict=True):
        sources.append(load_case_fits.CaseSource(kept["content"], case["mass"],
                                                 case["gauge_pressure_pa"], case["label"],
                                                 case["file"]))  # fmt: skip
    job = load_case_fits.job_from_setup(sources, body, max_points)
    if body.get("spectral") is None:
        return job
    return dataclasses.replace(job, spectral=SpectralOptions(**body["spectral"]))


def answer_load_cases_json(job: load_case_fits.LoadCaseJob) -> dict[str, Any]:
    """Run in a worker: fit the load cases and give the result as the JSON of
    ``/v1/identify/load-cases``."""
    body, _ = load_case_fits.answer(job, Representation.JSON)
    result: dict[str, Any] = orjson.loads(body)
    return result


def answer_json(job: fits.FitJob) -> dict[str, Any]:
    """Run in a worker: identify and give the result as the JSON of ``/v1/identify``."""
    body, _ = fits.answer(job, Representation.JSON)
    result: dict[str, Any] = orjson.loads(body)
    return result


def present(
    measurement: Mapping[str, Any],
    fit: Mapping[str, Any],
    representation: Representation,
    max_points: int,
) -> tuple[bytes, str]:
    """Run in a worker: a succeeded fit in ``representation`` (CSV, a plot, UFF 58), as
    ``/v1/identify`` answers it, from its stored result and its measurement re-read."""
    request = fit["request"]
    job = job_for(measurement, mass=request["mass"], stiffness=request["stiffness"],
                  options=FitOptions(**fit["options"]), max_points=max_points)  # fmt: skip
    done = fits.Fit(fits.read_job_measurement(job), fit["result"], job.mass, job.stiffness)
    return encode(representation, done)

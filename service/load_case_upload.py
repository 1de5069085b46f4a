"""The multipart form of ``POST /v1/identify/load-cases/upload``, read into a job.

The form holds repeated ``file`` parts (measurement files) and a ``cases``
field: CSV rows ``file, mass, gauge_pressure_pa, label`` under a header (the
manifest of ``airspring fit-cases``) or a JSON array of such objects. Each row
is matched to a part by file name (a path in the row is reduced to its last
component). Optional fields: ``ambient_pressure_pa``, repeated ``bounds``
(``NAME=LOW:HIGH``), ``fixed`` (``NAME=VALUE``), ``sharing`` (``NAME=MODE``)
and ``options`` (a JSON object). Every error names the form
field, and for ``cases`` the row and the column.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from pydantic import ValidationError

from fitting.options import split_assignment
from fitting.spectral import SpectralOptions
from model import MeasurementError
from service.errors import field_error, validation_error
from service.fits import options_from_form
from service.load_case_fits import CaseSource, LoadCaseJob, job_from_setup
from service.load_case_manifest import ManifestRow, manifest_rows
from service.load_case_schemas import MAX_LOAD_CASES, LoadCaseRowsIn, LoadCasesSetup

__all__ = ["ASSIGNMENTS", "base_name", "job_from_form"]


def _json_rows(text: str) -> list[ManifestRow]:
    try:
        rows = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise field_error(("cases",), f"is not a JSON array of cases: {exc}") from None
    body = {"cases": rows}
    try:
        checked = LoadCaseRowsIn.model_validate(body)
    except ValidationError as exc:
        raise validation_error(exc, body) from None
    return [
        ManifestRow(i, r.file, r.mass, r.gauge_pressure_pa, r.label)
        for i, r in enumerate(checked.cases)
    ]


def _rows(text: str) -> tuple[list[ManifestRow], bool]:
    """The form's case rows, and whether they came as JSON (else CSV)."""
    if text.lstrip().startswith("["):
        return _json_rows(text), True
    try:
        return manifest_rows(text), False
    except MeasurementError as exc:
        raise field_error(("cases",), str(exc)) from None


def base_name(name: str) -> str:
    """A file part's name without any folder a client sent with it (``dir/tare.csv`` is
    ``tare.csv``): the name cases rows and media types are matched by."""
    return re.split(r"[\\/]", name)[-1]


def _matched(
    files: Sequence[tuple[str | None, bytes]], rows: list[ManifestRow], from_json: bool
) -> list[CaseSource]:
    """Each row with its file part; refused naming the field: a name missing or repeated."""
    parts: dict[str, bytes] = {}
    for name, content in files:
        if not name:
            raise field_error(("file",), "a file part has no file name: give each file its name")
        if base_name(name) in parts:
            raise field_error(("file",), f"two file parts are named {base_name(name)!r}")
        parts[base_name(name)] = content
    used, out = set(), []
    for i, row in enumerate(rows):
        name = base_name(row.file)
        if name not in parts or name in used:
            where = ("cases", i, "file") if from_json else ("cases",)
            line = "" if from_json else f"row {row.line}, column 'file': "
            why = (
                f"no uploaded file is named {name!r}; uploaded: {', '.join(parts)}"
                if name not in parts
                else f"{name!r} is named by an earlier row: one row per file"
            )
            raise field_error(where, line + why)
        used.add(name)
        out.append(CaseSource(parts[name], row.mass, row.gauge_pressure_pa, row.label, name))
    unused = [n for n in parts if n not in used]
    if unused:
        raise field_error(("file",), f"{', '.join(unused)} not listed in cases: add a row for it")
    return out


#: The repeated ``NAME=...`` form fields, with the form of their value.
ASSIGNMENTS = {"fixed": "NAME=VALUE", "bounds": "NAME=LOW:HIGH", "sharing": "NAME=MODE"}


def _setup(
    ambient: float | None, assignments: Mapping[str, Sequence[str]], options: str | None
) -> LoadCasesSetup:
    body: dict[str, Any] = {} if ambient is None else {"ambient_pressure_pa": ambient}
    for key, grammar in ASSIGNMENTS.items():
        body[key] = {}
        for text in assignments.get(key, ()):
            try:
                name, value = split_assignment(text, grammar)
            except ValueError as exc:
                raise field_error((key,), str(exc)) from None
            body[key][name] = value.split(":", 1) if key == "bounds" else value
    if options is not None and options.strip():
        body["options"] = options_from_form(options)
    try:
        return LoadCasesSetup.model_validate(body)
    except ValidationError as exc:
        raise validation_error(exc, body) from None


def job_from_form(
    files: Sequence[tuple[str | None, bytes]],
    cases: str,
    *,
    ambient_pressure_pa: float | None,
    assignments: Mapping[str, Sequence[str]],
    options: str | None,
    max_points: int,
    spectral: SpectralOptions | None = None,
) -> LoadCaseJob:
    """The job of an upload: the files matched to the case rows, the setup checked.

    ``assignments`` holds the repeated fields of :data:`ASSIGNMENTS` as sent; ``spectral``
    applies to the files of time records.

    Raises
    ------
    model.RequestFieldError
        Naming the form field (``cases``, ``file``, ``bounds.area_slope_m``,
        ``options.max_starts``), and for CSV rows the row and the column.
    """
    rows, from_json = _rows(cases)
    if len(rows) > MAX_LOAD_CASES:
        raise field_error(("cases",), f"{len(rows)} cases; at most {MAX_LOAD_CASES} are accepted")
    sources = _matched(files, rows, from_json)
    setup = _setup(ambient_pressure_pa, assignments, options)
    return replace(job_from_setup(sources, setup.model_dump(), max_points), spectral=spectral)

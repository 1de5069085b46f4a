"""Request and response bodies of the stored resources: ``/v1/measurements``, ``/v1/fits``."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from fitting.options import split_assignment
from service.errors import field_error
from service.load_case_schemas import LoadCasesRequest, LoadCasesResponse
from service.option_schemas import FitSetup
from service.schema_types import Positive, StrictModel
from service.schemas import EXAMPLE_MEASUREMENT, IdentifyResponse, MeasurementIn, Problem

__all__ = [
    "LABEL_KEY",
    "MAX_LABELS",
    "BatchOut",
    "BatchSummary",
    "BatchSummaryItem",
    "FitCreate",
    "FitKind",
    "FitList",
    "FitOut",
    "FitStatus",
    "Labels",
    "LoadCaseFitCreate",
    "MeasurementArrays",
    "MeasurementCreate",
    "MeasurementList",
    "MeasurementOut",
    "check_labels",
    "labels_from_form",
    "labels_from_query",
]

#: What a label key may be: letters, digits and ``_ . : -``, 1 to 64 of them.
LABEL_KEY = re.compile(r"[A-Za-z0-9_.:-]{1,64}")
#: Most labels on one resource, and the longest value [characters].
MAX_LABELS = 32
MAX_LABEL_VALUE = 256

FitStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]


def labels_from_form(items: list[str] | None) -> dict[str, str]:
    """The ``labels`` field of a multipart upload: one JSON object, or ``KEY=VALUE`` items.

    Raises
    ------
    model.RequestFieldError
        Naming ``labels``.
    """
    if not items:
        return {}
    try:
        if len(items) == 1 and items[0].lstrip().startswith("{"):
            found = json.loads(items[0])
            if not isinstance(found, dict) or not all(isinstance(v, str) for v in found.values()):
                raise ValueError('give {"key": "value", ...} with text values')
        else:
            found = dict(split_assignment(item, "KEY=VALUE") for item in items)
        return check_labels(found)
    except (ValueError, RecursionError) as exc:
        raise field_error(("labels",), str(exc)) from None


def labels_from_query(params: Mapping[str, str]) -> dict[str, str]:
    """The label filters of a listing: every ``label.KEY=VALUE`` query parameter.

    Raises
    ------
    model.RequestFieldError
        Naming the parameter.
    """
    found = {k.removeprefix("label."): v for k, v in params.items() if k.startswith("label.")}
    try:
        return check_labels(found)
    except ValueError as exc:
        raise field_error(("query", "label"), str(exc)) from None


def check_labels(labels: dict[str, str]) -> dict[str, str]:
    """The labels if every key and value is allowed.

    Raises
    ------
    ValueError
        Naming the key that is not.
    """
    if len(labels) > MAX_LABELS:
        raise ValueError(f"at most {MAX_LABELS} labels, got {len(labels)}")
    for key, value in labels.items():
        if not LABEL_KEY.fullmatch(key):
            raise ValueError(f"label key {key!r}: use 1-64 letters, digits or _ . : -")
        if len(value) > MAX_LABEL_VALUE:
            raise ValueError(f"label {key!r}: at most {MAX_LABEL_VALUE} characters")
        if not value.isprintable():
            raise ValueError(f"label {key!r}: its value holds a control character")
    return labels


Labels = Annotated[
    dict[str, str],
    AfterValidator(check_labels),
    Field(
        description="Free tags, found again by GET ?label.KEY=VALUE: `specimen`, `load_case`, "
        f"`rig` or any key of 1-64 letters, digits, _ . : - ({MAX_LABELS} at most, values up "
        f"to {MAX_LABEL_VALUE} characters).",
        examples=[{"specimen": "AS-1042", "load_case": "tare", "rig": "R2"}],
    ),
]


class MeasurementCreate(StrictModel):
    """A measurement to keep, as JSON arrays, with its labels."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [{"measurement": EXAMPLE_MEASUREMENT,
                          "labels": {"specimen": "AS-1042", "load_case": "tare"}}]
        },
    )  # fmt: skip

    measurement: MeasurementIn
    labels: Labels = Field(default_factory=dict)


class MeasurementArrays(BaseModel):
    """The measurement as it was read: sorted, the phase unwrapped."""

    frequency_hz: list[float]
    magnitude: list[float] = Field(description="|H| [-], or |K| [N/m] of a dynamic stiffness.")
    phase_deg: list[float] | None = None
    coherence: list[float] | None = None
    sigma_log_magnitude: list[float] | None = None


class MeasurementOut(BaseModel):
    """A stored measurement: what was uploaded, how it was read, and its labels."""

    id: str
    sha256: str = Field(description="SHA-256 of the bytes as uploaded (of the canonical JSON "
                        "of arrays).")  # fmt: skip
    location: str = Field(description="Its URL path.")
    created_at: datetime
    filename: str | None
    media_type: str = Field(description="The type of the stored bytes.")
    labels: dict[str, str]
    reading: dict[str, Any] = Field(description="How the bytes are read (columns, time "
                                    "records, UFF records), as given with the upload.")  # fmt: skip
    n_points: int
    quantity: str
    has_phase: bool
    notes: list[str]
    arrays: MeasurementArrays | None = Field(
        default=None, description="The parsed arrays (not in a listing)."
    )


class MeasurementList(BaseModel):
    """A page of stored measurements, newest first."""

    items: list[MeasurementOut]
    next_cursor: str | None = Field(description="Pass as `cursor` for the next page.")


class FitCreate(FitSetup):
    """A fit to run in the background: a stored measurement or one given here, the mass and
    stiffness, how to fit (the fields of POST /v1/identify), and labels."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"measurement_id": "0f6c1d0c3a9b4e0e8f5d2a7b9c1e4f60", "mass": 9600.0,
                 "stiffness": 1.2e6, "labels": {"specimen": "AS-1042", "load_case": "tare"}},
                {"measurement": EXAMPLE_MEASUREMENT, "mass": 9600.0, "stiffness": 1.2e6,
                 "options": {"intervals": "wald"}},
            ]
        },
    )  # fmt: skip

    measurement_id: str | None = Field(default=None, description="A stored measurement.")
    measurement: MeasurementIn | None = Field(
        default=None, description="Or the measurement itself (kept as a stored measurement)."
    )
    mass: Positive = Field(description="Quarter-car body mass m [kg].")
    stiffness: Positive = Field(description="Air-spring stiffness k [N/m].")
    labels: Labels = Field(default_factory=dict)

    @model_validator(mode="after")
    def _one_measurement(self) -> FitCreate:
        if (self.measurement_id is None) == (self.measurement is None):
            raise ValueError("give exactly one of measurement_id and measurement")
        return self


class LoadCaseFitCreate(StrictModel):
    """A load-case fit to run in the background: the body of POST /v1/identify/load-cases,
    and labels."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{"load_cases": LoadCasesRequest.model_json_schema()[
            "examples"][0], "labels": {"specimen": "AS-1042"}}]},
    )  # fmt: skip

    load_cases: LoadCasesRequest
    labels: Labels = Field(default_factory=dict)


FitKind = Literal["identify", "load_cases"]


class FitOut(BaseModel):
    """A stored fit: its state, what it was asked, and its result or error."""

    id: str
    kind: FitKind = Field(description="An identification, or a load-case fit of the constants.")
    status: FitStatus
    location: str
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    measurement_id: str | None
    labels: dict[str, str]
    request: dict[str, Any] = Field(
        description="As sent: an identification's mass, stiffness and fields; a load-case "
        "fit's {kind, load_cases}, each case with its arrays or, uploaded, its file, "
        "measurement_id, mass, gauge_pressure_pa and label."
    )
    options: dict[str, Any] = Field(description="The options in force (service limits applied).")
    version: str = Field(description="The airspring-id version that accepted it.")
    attempts: int = Field(description="Times it was started (a lost worker starts it again).")
    elapsed_s: float | None = Field(description="Its time in a worker, when finished [s].")
    progress: dict[str, Any] | None = Field(description="How far a running fit has come.")
    result: IdentifyResponse | LoadCasesResponse | None = Field(
        default=None,
        description="The identification, as POST /v1/identify answers it (a load-case fit: "
        "as POST /v1/identify/load-cases).",
    )
    error: Problem | None = Field(default=None, description="Why it failed (problem details).")


class FitList(BaseModel):
    """A page of stored fits, newest first (without their results)."""

    items: list[FitOut]
    next_cursor: str | None = Field(description="Pass as `cursor` for the next page.")


class BatchOut(BaseModel):
    """A stored batch: how many of its fits are in each state."""

    id: str
    location: str
    summary_location: str = Field(description="Its summary: JSON, or CSV with Accept: text/csv.")
    created_at: datetime
    labels: dict[str, str]
    total: int = Field(description="Its files, one fit each.")
    counts: dict[str, int] = Field(
        description="Fits in each state (queued, running, succeeded, failed, cancelled)."
    )
    done: int = Field(description="Fits finished (succeeded, failed or cancelled).")
    progress: float = Field(description="done / total [-].")


class BatchSummaryItem(BaseModel):
    """One file of a batch and what its fit found."""

    file: str
    status: FitStatus
    fit_id: str
    measurement_id: str | None
    parameters: dict[str, dict[str, Any]] | None = Field(
        description="The reported solution: each parameter's value and 95% interval."
    )
    rmse_db: float | None
    warnings: int | None = Field(description="How many warnings the result carries.")
    error: Problem | None


class BatchSummary(BaseModel):
    """A batch, one item a file, in the order sent."""

    batch_id: str
    items: list[BatchSummaryItem]

"""Typed dependencies of the routes: settings, the worker pool, representation, and the form
fields of uploads that say how to read a file (time-record options, UFF records).

The ones many ``/v1`` requests resolve (settings, representation) are
``async``: FastAPI runs a plain ``def`` dependency in the thread pool, a hop
that costs more than the work of a small prediction. The API key is checked
by ``service.middleware.ApiKeyMiddleware``, before any route or dependency runs.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from fastapi import Depends, Form, Header, Query, Request
from fastapi.security.utils import get_authorization_scheme_param

from fitting.options import option_specs
from fitting.spectral import DEFAULT_OVERLAP, MAX_OVERLAP, SpectralOptions
from fitting.uff_reader import UffSelection
from service.config import Settings, resolve_settings
from service.dispatcher import Dispatcher
from service.fits import columns_from_form, setup_from_form
from service.formats import (
    CURVE_REPRESENTATIONS,
    TRANSMISSIBILITY_REPRESENTATIONS,
    Representation,
    negotiate,
)
from service.metrics import Metrics
from service.pool import WorkerPool
from service.schemas import FitSetup
from service.store.access import Store
from service.store_schemas import labels_from_form
from service.stored_fits import reading_of

__all__ = [
    "CurveRepresentationDep",
    "DispatcherDep",
    "FileReading",
    "FileReadingDep",
    "FitRepresentationDep",
    "FitSetupFormDep",
    "IdempotencyKeyHeader",
    "LabelsFormDep",
    "MetricsDep",
    "OwnerDep",
    "PoolDep",
    "SettingsDep",
    "SpectralFormDep",
    "StoreDep",
    "UffFormDep",
    "curve_representation",
    "fit_representation",
    "fit_setup_form",
    "get_metrics",
    "get_pool",
    "labels_form",
    "owner_of",
    "served_settings",
    "spectral_form",
    "uff_form",
]


#: The ``Idempotency-Key`` header of a POST that makes a resource (a fit, a batch).
IdempotencyKeyHeader = Annotated[
    str | None,
    Header(
        max_length=255,
        description="A retry of the same request under the same key gets what the first "
        "made (200 or 202 as then); another request under it is a 422.",
    ),
]


async def served_settings(request: Request) -> Settings:
    """The settings of the app serving ``request`` (:func:`~service.config.resolve_settings`)."""
    return resolve_settings(request.app)


SettingsDep = Annotated[Settings, Depends(served_settings)]


def get_pool(request: Request) -> WorkerPool:
    """The app's worker pool, created in its lifespan."""
    pool = getattr(request.app.state, "pool", None)
    if not isinstance(pool, WorkerPool):
        raise RuntimeError("the worker pool is created in the app lifespan, which has not run")
    return pool


PoolDep = Annotated[WorkerPool, Depends(get_pool)]


def get_store(request: Request) -> Store:
    """The app's store (opened and upgraded in the lifespan)."""
    store = request.app.state.store
    assert isinstance(store, Store)
    return store


StoreDep = Annotated[Store, Depends(get_store)]


def get_dispatcher(request: Request) -> Dispatcher:
    """The app's runner of stored fits."""
    dispatcher = request.app.state.dispatcher
    assert isinstance(dispatcher, Dispatcher)
    return dispatcher


DispatcherDep = Annotated[Dispatcher, Depends(get_dispatcher)]


async def owner_of(request: Request, settings: SettingsDep) -> str:
    """Whose stored resources a request sees: the SHA-256 of its API key (checked by the
    middleware), or ``""`` when the service has no keys."""
    if not settings.auth_enabled:
        return ""
    _, token = get_authorization_scheme_param(request.headers.get("authorization"))
    return hashlib.sha256(token.encode()).hexdigest()


OwnerDep = Annotated[str, Depends(owner_of)]


def get_metrics(request: Request) -> Metrics:
    """The app's metrics (``service.metrics``)."""
    metrics: Metrics = request.app.state.metrics
    return metrics


MetricsDep = Annotated[Metrics, Depends(get_metrics)]


async def curve_representation(request: Request) -> Representation:
    """JSON, CSV, PNG or SVG, as the ``Accept`` header asks (JSON by default)."""
    return negotiate(request.headers.get("accept"), CURVE_REPRESENTATIONS)


CurveRepresentationDep = Annotated[Representation, Depends(curve_representation)]


def fit_representation(
    request: Request,
    plot: Annotated[
        Literal["png", "svg"] | None,
        Query(
            description="Answer with the fit-versus-data plot in this format, whatever the "
            "Accept header says (the same as Accept: image/png or image/svg+xml)."
        ),
    ] = None,
) -> Representation:
    """The plot when ``?plot=`` asks for one, else what ``Accept`` asks for (JSON by default;
    UFF 58 of the model curve)."""
    if plot is not None:
        return Representation.PNG if plot == "png" else Representation.SVG
    return negotiate(request.headers.get("accept"), TRANSMISSIBILITY_REPRESENTATIONS)


FitRepresentationDep = Annotated[Representation, Depends(fit_representation)]


def spectral_form(
    sample_rate_hz: Annotated[
        float | None,
        Form(
            gt=0,
            allow_inf_nan=False,
            description="Time records without a time column: samples per second [Hz].",
        ),
    ] = None,
    segment_s: Annotated[
        float | None,
        Form(
            gt=0,
            allow_inf_nan=False,
            description="Time records: Welch segment length [s] (default: 8 to 15 per record).",
        ),
    ] = None,
    overlap: Annotated[
        float,
        Form(ge=0, le=MAX_OVERLAP, description="Time records: overlap of the segments [-]."),
    ] = DEFAULT_OVERLAP,
    estimator: Annotated[
        Literal["H1", "H2"], Form(description="Time records: H1 (default) or H2.")
    ] = "H1",
) -> SpectralOptions:
    """The form fields of an upload of time records (:class:`fitting.spectral.SpectralOptions`)."""
    return SpectralOptions(sample_rate_hz, segment_s, overlap, estimator)


def uff_form(
    record: Annotated[
        int | None,
        Form(ge=0, description="UFF files: the ratio record to fit, by index from 0."),
    ] = None,
    response: Annotated[
        str | None,
        Form(description="UFF files: NODE or NODE:DIR of the response (the body), e.g. 2:+Z."),
    ] = None,
    reference: Annotated[
        str | None,
        Form(description="UFF files: NODE or NODE:DIR of the reference (the bogie), e.g. 1:+Z."),
    ] = None,
) -> UffSelection:
    """The form fields that pick the records of a UFF file (``fitting.uff_reader``)."""
    return UffSelection(record, response, reference)


SpectralFormDep = Annotated[SpectralOptions, Depends(spectral_form)]
UffFormDep = Annotated[UffSelection, Depends(uff_form)]


@dataclass(frozen=True, slots=True)
class FileReading:
    """How an uploaded file is read: the form fields beside the ``file`` of an upload."""

    columns: dict[str, str] | None
    averages: float | None
    quantity: str | None
    spectral: SpectralOptions
    uff: UffSelection

    def as_dict(self) -> dict[str, Any]:
        """As JSON, kept with a stored measurement (only what differs from the defaults)."""
        return reading_of(columns=self.columns, averages=self.averages, quantity=self.quantity,
                          spectral=self.spectral, uff=self.uff)  # fmt: skip


def file_reading(
    spectral: SpectralFormDep,
    uff: UffFormDep,
    columns: Annotated[
        list[str] | None,
        Form(
            description="Which column holds what, instead of guessing from the header: "
            'a JSON object {"role": "header"} or repeated ROLE=HEADER fields (a header as '
            "written, or a 0-based index)."
        ),
    ] = None,
    averages: Annotated[
        float | None,
        Form(ge=1, allow_inf_nan=False, description="Averages behind a coherence column [-]."),
    ] = None,
    quantity: Annotated[
        Literal["transmissibility", "dynamic_stiffness"] | None,
        Form(
            description="What a CSV file holds when its columns do not say: dynamic_stiffness "
            "reads Re and Im columns as K [N/m] (stiffness and loss-angle columns say it)."
        ),
    ] = None,
) -> FileReading:
    """The reading fields of an upload (columns, averages, quantity, time records, UFF)."""
    return FileReading(columns_from_form(columns), averages, quantity, spectral, uff)


FileReadingDep = Annotated[FileReading, Depends(file_reading)]


def _option_text(name: str) -> str:
    """The description of the form field of option ``name``: its grammar, then its meaning."""
    spec, _ = option_specs()[name]
    return f"{spec.metavar}, repeated for each parameter: {spec.description}"


async def fit_setup_form(
    fixed: Annotated[list[str] | None, Form(description=_option_text("fixed"))] = None,
    bounds: Annotated[list[str] | None, Form(description=_option_text("bounds"))] = None,
    options: Annotated[
        str | None,
        Form(description="How to fit, as a JSON object (the options of POST /v1/identify)."),
    ] = None,
) -> FitSetup:
    """The fit's fields of an upload (``fixed``, ``bounds``, ``options``), checked; every
    refusal names its field (``fixed.alpha``, ``options.max_starts``)."""
    return setup_from_form(fixed or [], bounds or [], options)


#: The fixed values, bounds and options of an identification's upload.
FitSetupFormDep = Annotated[FitSetup, Depends(fit_setup_form)]


async def labels_form(
    labels: Annotated[
        list[str] | None,
        Form(description='Labels: a JSON object {"specimen": "S1"} or repeated KEY=VALUE.'),
    ] = None,
) -> dict[str, str]:
    """The ``labels`` field of an upload (:func:`service.store_schemas.labels_from_form`)."""
    return labels_from_form(labels)


#: The labels of an upload, a map of tags.
LabelsFormDep = Annotated[dict[str, str], Depends(labels_form)]

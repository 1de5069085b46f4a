"""Typed dependencies of the routes: settings, the worker pool, representation, and the form
fields of uploads that say how to read a file (time-record options, UFF records).

The ones many ``/v1`` requests resolve (settings, representation) are
``async``: FastAPI runs a plain ``def`` dependency in the thread pool, a hop
that costs more than the work of a small prediction. The API key is checked
by ``service.middleware.ApiKeyMiddleware``, before any route or dependency runs.
"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import Depends, Form, Query, Request

from fitting.spectral import DEFAULT_OVERLAP, MAX_OVERLAP, SpectralOptions
from fitting.uff_reader import UffSelection
from service.config import Settings, resolve_settings
from service.formats import (
    CURVE_REPRESENTATIONS,
    TRANSMISSIBILITY_REPRESENTATIONS,
    Representation,
    negotiate,
)
from service.metrics import Metrics
from service.pool import WorkerPool

__all__ = [
    "CurveRepresentationDep",
    "FitRepresentationDep",
    "MetricsDep",
    "PoolDep",
    "SettingsDep",
    "SpectralFormDep",
    "UffFormDep",
    "curve_representation",
    "fit_representation",
    "get_metrics",
    "get_pool",
    "served_settings",
    "spectral_form",
    "uff_form",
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

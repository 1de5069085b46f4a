"""Typed dependencies of the routes: settings, the worker pool, representation.

The ones many ``/v1`` requests resolve (settings, representation) are
``async``: FastAPI runs a plain ``def`` dependency in the thread pool, a hop
that costs more than the work of a small prediction. The API key is checked
by ``service.middleware.ApiKeyMiddleware``, before any route or dependency runs.
"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import Depends, Query, Request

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
    "curve_representation",
    "fit_representation",
    "get_metrics",
    "get_pool",
    "served_settings",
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

"""Typed dependencies of the routes: settings, the worker pool, API keys, representation.

The ones every ``/v1`` request resolves (settings, API key, representation) are
``async``: FastAPI runs a plain ``def`` dependency in the thread pool, a hop
that costs more than the work of a small prediction.
"""

from __future__ import annotations

import hmac
from typing import Annotated, Literal

from fastapi import Depends, Query, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from service.config import Settings, resolve_settings
from service.errors import AuthenticationError
from service.formats import CURVE_REPRESENTATIONS, Representation, negotiate
from service.pool import WorkerPool

__all__ = [
    "CurveRepresentationDep",
    "FitRepresentationDep",
    "PoolDep",
    "SettingsDep",
    "bearer_credentials",
    "check_api_key",
    "curve_representation",
    "fit_representation",
    "get_pool",
    "require_api_key",
    "served_settings",
]


async def served_settings(request: Request) -> Settings:
    """The settings of the app serving ``request`` (``get_settings`` or its override)."""
    return resolve_settings(request.app)


SettingsDep = Annotated[Settings, Depends(served_settings)]

_bearer = HTTPBearer(
    auto_error=False,
    description="One of the keys in AIRSPRING_API_KEYS (needed only when that is set).",
)


def get_pool(request: Request) -> WorkerPool:
    """The app's worker pool, created in its lifespan."""
    pool = getattr(request.app.state, "pool", None)
    if not isinstance(pool, WorkerPool):
        raise RuntimeError("the worker pool is created in the app lifespan, which has not run")
    return pool


PoolDep = Annotated[WorkerPool, Depends(get_pool)]


async def require_api_key(
    request: Request,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> None:
    """Refuse the request unless it carries ``Authorization: Bearer <key>`` of a known key.

    Open when no keys are configured. Every key is compared, in constant time.
    The settings are read directly (:func:`~service.config.resolve_settings`),
    not through a dependency: this runs on every ``/v1`` request.
    """
    check_api_key(resolve_settings(request.app), credentials)


def check_api_key(settings: Settings, credentials: HTTPAuthorizationCredentials | None) -> None:
    """The check of :func:`require_api_key`, for a route that reads its own headers.

    Raises
    ------
    AuthenticationError
        If keys are configured and ``credentials`` carry none of them.
    """
    if not settings.auth_enabled:
        return
    if credentials is None:
        raise AuthenticationError("this API needs an 'Authorization: Bearer <key>' header")
    given = credentials.credentials.encode()
    matched = False
    for key in settings.api_keys:
        matched |= hmac.compare_digest(given, key.get_secret_value().encode())
    if not matched:
        raise AuthenticationError("the API key is not valid")


async def bearer_credentials(request: Request) -> HTTPAuthorizationCredentials | None:
    """The ``Authorization: Bearer`` credentials of ``request``, as the API's scheme reads them."""
    return await _bearer(request)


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
    """The plot when ``?plot=`` asks for one, else what ``Accept`` asks for (JSON by default)."""
    if plot is not None:
        return Representation.PNG if plot == "png" else Representation.SVG
    return negotiate(request.headers.get("accept"), CURVE_REPRESENTATIONS)


FitRepresentationDep = Annotated[Representation, Depends(fit_representation)]

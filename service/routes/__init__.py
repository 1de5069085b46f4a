"""The routers of the HTTP API, one per resource, collected here.

``/healthz``, ``/readyz`` and the web page at ``/`` are open; everything under ``/v1``
needs an API key when keys are configured (checked by
``service.middleware.ApiKeyMiddleware``, declared in the schema by the app). A new
resource adds its module and one line to :data:`included`.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from service.errors import problem_responses
from service.routes import (
    air_spring,
    batches,
    fit_jobs,
    health,
    identify,
    load_case_jobs,
    load_cases,
    measurements,
    metrics,
    model,
    predict,
    problems,
    ready,
    sweep,
    web,
)

__all__ = ["KEYED_PREFIX", "included"]

#: The prefix of the routes that need an API key when keys are configured.
KEYED_PREFIX = "/v1"

_KEYED_RESPONSES = problem_responses(401, 500)

#: Every router of the app with the arguments of its ``include_router``, in the order of
#: the docs. Each is included in the app itself, not through a ``/v1`` router: FastAPI
#: walks nested routers on every request to match a path.
included: tuple[tuple[APIRouter, dict[str, Any]], ...] = (
    (health.router, {}),
    (ready.router, {}),
    (metrics.router, {}),
    *(
        (router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES})
        for router in (model.router, predict.router, sweep.router, air_spring.router)
    ),
    (load_cases.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (identify.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (measurements.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (fit_jobs.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (load_case_jobs.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (batches.router, {"prefix": KEYED_PREFIX, "responses": _KEYED_RESPONSES}),
    (problems.router, {}),
    (web.router, {}),
)

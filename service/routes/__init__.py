"""The routers of the HTTP API, one per resource, collected here.

``/healthz`` and ``/readyz`` are open; everything under ``/v1`` needs an API key when keys are
configured. A new resource adds its module and one line to :data:`api_router`.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends

from service.deps import require_api_key
from service.errors import problem_responses
from service.routes import air_spring, health, identify, model, predict, ready, sweep

__all__ = ["api_router", "routers"]

api_router = APIRouter(
    prefix="/v1",
    dependencies=[Depends(require_api_key)],
    responses=problem_responses(401, 500),
)
api_router.include_router(model.router)
api_router.include_router(predict.router)
api_router.include_router(sweep.router)
api_router.include_router(air_spring.router)
api_router.include_router(identify.router)

#: Every router of the app, in the order of the docs.
routers: tuple[APIRouter, ...] = (health.router, ready.router, api_router)

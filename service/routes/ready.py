"""``GET /readyz``: readiness, open to all: 200 only while the worker pool takes work."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from service.deps import PoolDep
from service.errors import problem_responses
from service.routes._summary import SummaryRoute
from service.schemas import Readiness

__all__ = ["router"]

router = APIRouter(
    prefix="/readyz",
    tags=["health"],
    responses=problem_responses(500),
    route_class=SummaryRoute,
)


@router.get(
    "",
    response_model=Readiness,
    responses={503: {"model": Readiness, "description": "A worker is being replaced."}},
)
async def ready(pool: PoolDep) -> JSONResponse:
    """Report whether identifications are taken now (503 while a worker is replaced)."""
    stats = pool.stats()
    body = Readiness(
        status="ready" if stats.ready else "not ready",
        workers=stats.workers,
        busy=stats.busy,
        queued=stats.queued,
        restarts=stats.restarts,
    )
    return JSONResponse(body.model_dump(), status_code=200 if stats.ready else 503)

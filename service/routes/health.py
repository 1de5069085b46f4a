"""``GET /healthz``: liveness, open to all, never waiting for fits."""

from __future__ import annotations

from fastapi import APIRouter

from model import __version__
from service.errors import problem_responses
from service.routes._summary import SummaryRoute
from service.schemas import Health

__all__ = ["router"]

router = APIRouter(
    prefix="/healthz",
    tags=["health"],
    responses=problem_responses(500),
    route_class=SummaryRoute,
)


@router.get("", response_model=Health)
async def health() -> Health:
    """Report that the service is up, with its version."""
    return Health(version=__version__)

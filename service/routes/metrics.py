"""``GET /metrics``: the service's metrics in Prometheus' text format (``service.metrics``)."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response

from service.config import resolve_settings
from service.errors import problem_responses
from service.metrics import CONTENT_TYPE, Metrics
from service.middleware import check_api_key
from service.routes._summary import SummaryRoute

__all__ = ["router"]

router = APIRouter(
    prefix="/metrics",
    tags=["metrics"],
    responses=problem_responses(401, 500),
    route_class=SummaryRoute,
)


@router.get(
    "",
    response_class=Response,
    responses={200: {"description": "Every metric.", "content": {CONTENT_TYPE: {}}}},
)
async def metrics(request: Request) -> Response:
    """Report requests, identification durations and the worker pool, for Prometheus."""
    settings = resolve_settings(request.app)
    if settings.metrics_need_key:
        check_api_key(settings, request.headers.get("authorization"))
    recorded: Metrics = request.app.state.metrics
    return Response(recorded.exposition(), media_type=CONTENT_TYPE)

"""``GET /metrics``: the service's metrics in Prometheus' text format (``service.metrics``)."""

from __future__ import annotations

from fastapi import APIRouter, Response

from service.deps import MetricsDep
from service.errors import problem_responses
from service.metrics import CONTENT_TYPE
from service.routes._summary import SummaryRoute

__all__ = ["METRICS_PATH", "router"]

#: Where the metrics are; keyed when ``AIRSPRING_METRICS_NEED_KEY`` is set (``service.app``).
METRICS_PATH = "/metrics"

router = APIRouter(
    prefix=METRICS_PATH,
    tags=["metrics"],
    responses=problem_responses(401, 500),
    route_class=SummaryRoute,
)


@router.get(
    "",
    response_class=Response,
    responses={200: {"description": "Every metric.", "content": {CONTENT_TYPE: {}}}},
)
async def metrics(recorded: MetricsDep) -> Response:
    """Report requests, identification durations and the worker pool, for Prometheus."""
    return Response(recorded.exposition(), media_type=CONTENT_TYPE)

"""``POST /v1/identify/load-cases``: the constants of one air spring from its load cases."""

from __future__ import annotations

from fastapi import APIRouter, Response

from service import load_case_fits
from service.deps import MetricsDep, PoolDep, SettingsDep
from service.errors import problem_responses
from service.load_case_schemas import LoadCasesRequest, LoadCasesResponse
from service.routes._summary import SummaryRoute

__all__ = ["router"]

router = APIRouter(prefix="/identify/load-cases", tags=["identify"], route_class=SummaryRoute)


@router.post("", response_model=LoadCasesResponse, responses=problem_responses(400, 413, 422, 503))
async def identify_load_cases(
    body: LoadCasesRequest, settings: SettingsDep, pool: PoolDep, metrics: MetricsDep
) -> Response:
    """Identify the six constants of an air spring from load cases at different pressures."""
    run = pool.run(
        load_case_fits.answer,
        body.model_dump(mode="json"),
        settings.max_points,
        budget_s=settings.fit_time_budget_s,
    )
    return Response(await metrics.timed_fit(run), media_type="application/json")

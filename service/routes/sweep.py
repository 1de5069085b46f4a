"""``POST /v1/sweep``: one parameter over several values (the paper's Figs. 3-8)."""

from __future__ import annotations

from fastapi import APIRouter, Response
from pydantic import BaseModel

from service import results
from service.deps import CurveRepresentationDep, SettingsDep
from service.errors import problem_responses
from service.formats import CURVE_REPRESENTATIONS, openapi_content, respond
from service.routes._summary import SummaryRoute
from service.schemas import SweepRequest, SweepResponse

__all__ = ["router"]

router = APIRouter(prefix="/sweep", tags=["sweep"], route_class=SummaryRoute)


@router.post(
    "",
    response_model=SweepResponse,
    responses={
        200: {
            "description": "k_e/k and the |H_z| curves, as JSON, CSV or a plot.",
            "content": openapi_content(CURVE_REPRESENTATIONS),
        },
        **problem_responses(400, 406, 413, 422),
    },
)
def sweep(
    body: SweepRequest, settings: SettingsDep, representation: CurveRepresentationDep
) -> BaseModel | Response:
    """Sweep one parameter: k_e/k, natural frequency and the |H_z| curves per value."""
    result = results.sweep(body, max_points=settings.max_points)
    return respond(representation, result)

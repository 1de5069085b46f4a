"""``POST /v1/predict``: the transmissibility or dynamic stiffness of one suspension."""

from __future__ import annotations

from fastapi import APIRouter, Response
from pydantic import BaseModel

from service import results
from service.deps import CurveRepresentationDep, SettingsDep
from service.errors import problem_responses
from service.formats import CURVE_REPRESENTATIONS, openapi_content, respond
from service.routes._summary import SummaryRoute
from service.schemas import PredictRequest, PredictResponse

__all__ = ["router"]

router = APIRouter(prefix="/predict", tags=["predict"], route_class=SummaryRoute)


@router.post(
    "",
    response_model=PredictResponse,
    responses={
        200: {
            "description": "The curve and the derived figures, as JSON, CSV or a Bode plot.",
            "content": openapi_content(CURVE_REPRESENTATIONS),
        },
        **problem_responses(400, 406, 413, 422),
    },
)
def predict(
    body: PredictRequest, settings: SettingsDep, representation: CurveRepresentationDep
) -> BaseModel | Response:
    """Evaluate H_z (or the dynamic stiffness) and the derived figures of one suspension."""
    result = results.predict(body, max_points=settings.max_points)
    return respond(representation, result)

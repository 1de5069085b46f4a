"""``POST /v1/air-spring``: air-spring data to model parameters and back, eq. (1)-(4)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body

from service import results
from service.errors import problem_responses
from service.routes._summary import SummaryRoute
from service.schemas import (
    AirSpringDataResponse,
    AirSpringModelResponse,
    AirSpringRequest,
    AirSpringResponse,
    AirSpringToDataRequest,
    AirSpringToModelRequest,
)

__all__ = ["router"]

router = APIRouter(prefix="/air-spring", tags=["air spring"], route_class=SummaryRoute)


def _examples() -> dict[str, dict[str, object]]:
    found: dict[str, dict[str, object]] = {}
    for model in (AirSpringToModelRequest, AirSpringToDataRequest):
        extra = model.model_config.get("json_schema_extra")
        assert isinstance(extra, dict) and isinstance(extra["examples"], list)
        example = extra["examples"][0]
        assert isinstance(example, dict)
        found[str(example["direction"])] = {"summary": model.__doc__, "value": example}
    return found


@router.post("", response_model=AirSpringResponse, responses=problem_responses(400, 413, 422))
def air_spring(
    body: Annotated[AirSpringRequest, Body(openapi_examples=_examples())],
) -> AirSpringModelResponse | AirSpringDataResponse:
    """Map air-spring data to k, alpha, beta1, beta2 ("to_model") or back ("to_air_spring")."""
    return results.air_spring(body)

"""``POST /v1/air-spring``: air-spring data to model parameters and back, eq. (1)-(4)."""

from __future__ import annotations

from typing import Annotated, Any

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


def _responses() -> dict[int | str, dict[str, Any]]:
    """The problem answers of the route; the 422 says what the model refuses."""
    responses = problem_responses(400, 413, 422)
    responses[422] = {
        **responses[422],
        "description": (
            "Invalid request (`/problems/invalid-request`), or a value the mapping refuses "
            "(`/problems/invalid-parameter`): not positive (`beta1` and `area_slope_m` may be "
            "zero or negative), or so extreme that a result is not a finite number, positive "
            "where it must be (a gauge pressure of 1e300 Pa in a bag of 1e-20 m^3 overflows "
            "the stiffness). `field` names the input that drives it out of range."
        ),
    }
    return responses


@router.post("", response_model=AirSpringResponse, responses=_responses())
def air_spring(
    body: Annotated[AirSpringRequest, Body(openapi_examples=_examples())],
) -> AirSpringModelResponse | AirSpringDataResponse:
    """Map air-spring data to k, alpha, beta1, beta2 ("to_model") or back ("to_air_spring")."""
    return results.air_spring(body)

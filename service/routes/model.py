"""``GET /v1/model``: the parameters of the model and its equations."""

from __future__ import annotations

from fastapi import APIRouter

from service.catalog import model_info
from service.routes._summary import SummaryRoute
from service.schemas import ModelInfo

__all__ = ["router"]

router = APIRouter(prefix="/model", tags=["model"], route_class=SummaryRoute)


@router.get("", response_model=ModelInfo)
async def describe_model() -> ModelInfo:
    """Describe the parameters (units, defaults, bounds) and the equations evaluated."""
    return model_info()

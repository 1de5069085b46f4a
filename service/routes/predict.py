"""``POST /v1/predict``: the transmissibility or dynamic stiffness of one suspension.

The hot path of the service, kept lean: the route is ``async``, so a curve of up
to :data:`INLINE_POINTS` frequencies is computed and encoded on the event loop
(a fraction of a millisecond, less than a hop to the thread pool costs), and its
JSON is written by orjson straight from the arrays
(:meth:`~service.results.Prediction.to_json_bytes`), without validating a
response object: ``response_model`` only documents the body. The settings and
the representation are read in the route rather than through dependencies
(FastAPI spends tens of microseconds on each dependency), and the API key by
middleware; so a body that is invalid is reported (422) before an ``Accept``
header that is not (406). Longer
curves, CSV and plots are made in the thread pool, so that they never hold up
other requests.

The body is read by :func:`service.body.json_body`: a body that pydantic's
JSON parser validates at once skips FastAPI's generic body handling, and every
other is handled as FastAPI handles a body parameter, with the same errors.
The body's schema is declared through ``openapi_extra``.
"""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel

from service import results
from service.body import json_body, json_body_openapi
from service.config import resolve_settings
from service.errors import problem_responses
from service.formats import (
    TRANSMISSIBILITY_REPRESENTATIONS,
    Representation,
    json_response,
    negotiate,
    openapi_content,
    respond,
)
from service.routes._summary import SummaryRoute
from service.schemas import PredictRequest, PredictResponse

__all__ = ["INLINE_POINTS", "router"]

#: Most frequencies of a JSON answer computed on the event loop (well under 1 ms of work).
INLINE_POINTS = 2000

router = APIRouter(prefix="/predict", tags=["predict"], route_class=SummaryRoute)


def _answer(
    body: PredictRequest, max_points: int, representation: Representation
) -> BaseModel | Response:
    """Compute the curve and encode it in ``representation``."""
    result = results.predict(body, max_points=max_points)
    if representation is Representation.JSON:
        return json_response(result.to_json_bytes())
    return respond(representation, result)


@router.post(
    "",
    response_model=PredictResponse,
    responses={
        200: {
            "description": "The curve and the derived figures, as JSON, CSV or a Bode plot; "
            "a transmissibility also as UFF 58 (Accept: application/x-uff).",
            "content": openapi_content(TRANSMISSIBILITY_REPRESENTATIONS),
        },
        **problem_responses(400, 406, 413, 422),
    },
    openapi_extra=json_body_openapi(PredictRequest),
)
async def predict(request: Request) -> BaseModel | Response:
    """Evaluate H_z (or the dynamic stiffness) and the derived figures of one suspension."""
    body = await json_body(request, PredictRequest)
    settings = resolve_settings(request.app)
    representation = negotiate(request.headers.get("accept"), TRANSMISSIBILITY_REPRESENTATIONS)
    count, _ = body.frequency_count()
    if representation is Representation.JSON and count <= INLINE_POINTS:
        return _answer(body, settings.max_points, representation)
    return await run_in_threadpool(_answer, body, settings.max_points, representation)

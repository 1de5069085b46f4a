"""``POST /v1/predict``: the transmissibility or dynamic stiffness of one suspension.

The hot path of the service, kept lean: the route is ``async``, so a curve of up
to :data:`INLINE_POINTS` frequencies is computed and encoded on the event loop
(a fraction of a millisecond, less than a hop to the thread pool costs), and its
JSON is written by orjson straight from the arrays
(:meth:`~service.results.Prediction.to_json_bytes`), without validating a
response object: ``response_model`` only documents the body. The settings and
the representation are read in the route rather than through dependencies
(FastAPI spends tens of microseconds on each dependency); so a body that is
invalid is reported (422) before an ``Accept`` header that is not (406). Longer
curves, CSV and plots are made in the thread pool, so that they never hold up
other requests.

A plain JSON request (``Content-Type: application/json``, a body that
validates) skips FastAPI's body parsing and dependency solving
(:mod:`service.routes._fast`): its body is validated by pydantic's JSON parser
in one pass and its API key checked by the function the ``/v1`` dependency
uses. Every other request, and so every error but a missing key, takes
FastAPI's path.
"""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel, ValidationError

from service import results
from service.config import resolve_settings
from service.deps import bearer_credentials, check_api_key, require_api_key
from service.errors import problem_responses
from service.formats import (
    CURVE_REPRESENTATIONS,
    Representation,
    json_response,
    negotiate,
    openapi_content,
    respond,
)
from service.routes._fast import is_plain_json, with_fast_path
from service.schemas import PredictRequest, PredictResponse

__all__ = ["INLINE_POINTS", "router"]

#: Most frequencies of a JSON answer computed on the event loop (well under 1 ms of work).
INLINE_POINTS = 2000


async def _fast(request: Request) -> Response | None:
    """The answer to a plain JSON request, or None (FastAPI's path then answers)."""
    if not is_plain_json(request.headers.get("content-type")):
        return None
    check_api_key(resolve_settings(request.app), await bearer_credentials(request))
    try:
        body = PredictRequest.model_validate_json(await request.body())
    except ValidationError:
        return None  # FastAPI's path names the error as it names every other
    answer = await predict(body, request)
    return answer if isinstance(answer, Response) else None


router = APIRouter(
    prefix="/predict",
    tags=["predict"],
    route_class=with_fast_path(_fast, handles=[require_api_key]),
)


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
            "description": "The curve and the derived figures, as JSON, CSV or a Bode plot.",
            "content": openapi_content(CURVE_REPRESENTATIONS),
        },
        **problem_responses(400, 406, 413, 422),
    },
)
async def predict(body: PredictRequest, request: Request) -> BaseModel | Response:
    """Evaluate H_z (or the dynamic stiffness) and the derived figures of one suspension."""
    settings = resolve_settings(request.app)
    representation = negotiate(request.headers.get("accept"), CURVE_REPRESENTATIONS)
    count, _ = body.frequency_count()
    if representation is Representation.JSON and count <= INLINE_POINTS:
        return _answer(body, settings.max_points, representation)
    return await run_in_threadpool(_answer, body, settings.max_points, representation)

"""``GET /problems/{name}``: the documentation behind each problem+json ``type``.

Every error the service sends with a ``type`` of ``/problems/NAME`` (see
:data:`service.errors.PROBLEM_TYPES`) links here, so that the URI resolves
(RFC 9457, section 3.1.1): a short HTML page by default, the same facts as JSON
when the ``Accept`` header prefers ``application/json``. Open to all, like
``/healthz`` and ``/docs``: documentation needs no API key.
"""

from __future__ import annotations

import html
import re

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException

from service.errors import PROBLEM_TYPES, NotAcceptableError, ProblemType, problem_responses
from service.formats import _media_ranges, _quality
from service.routes._summary import SummaryRoute

__all__ = ["ProblemTypeInfo", "router"]

_HTML = "text/html"
_JSON = "application/json"
#: What the route offers, the default first.
_OFFERED = (_HTML, _JSON)


class ProblemTypeInfo(BaseModel):
    """What a problem type means and how to fix it (the JSON form of its page)."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "type": "/problems/busy",
                    "title": "Busy",
                    "status": 503,
                    "meaning": "Every worker process is running an identification ...",
                    "fix": "Retry after the number of seconds in the Retry-After header ...",
                }
            ]
        }
    )

    type: str = Field(description="The problem type URI, as in the `type` of a problem.")
    title: str = Field(description="The `title` of every problem of this type.")
    status: int = Field(description="The HTTP status code it is sent with.")
    meaning: str = Field(description="What it means, and which members locate the problem.")
    fix: str = Field(description="What to do about it.")

    @classmethod
    def of(cls, kind: ProblemType) -> ProblemTypeInfo:
        """The description of ``kind``."""
        return cls(
            type=kind.uri, title=kind.title, status=kind.status, meaning=kind.meaning, fix=kind.fix
        )


def _media_type(accept: str | None) -> str:
    """HTML or JSON, as the ``Accept`` header asks (HTML when it does not say).

    Of the offers with the highest q, the one named most specifically wins,
    then HTML.

    Raises
    ------
    NotAcceptableError
        If the header admits neither (406).
    """
    if accept is None or not accept.strip():
        return _HTML
    ranges = _media_ranges(accept)
    if not ranges:
        return _HTML
    # The rule of service.formats.negotiate, for two media types that are no Representation.
    scored = [(*_quality(offer, ranges), -i, offer) for i, offer in enumerate(_OFFERED)]
    q, _, _, best = max(scored)
    if q <= 0:
        raise NotAcceptableError(_OFFERED)
    return best


def _code(text: str) -> str:
    """``text`` escaped as HTML, its backquoted spans set in ``<code>``."""
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(text))


def _page(kind: ProblemType) -> str:
    """The HTML page of ``kind``."""
    title = html.escape(kind.title)
    every = ", ".join(
        f'<a href="{html.escape(t.uri)}">{html.escape(t.name)}</a>' for t in PROBLEM_TYPES.values()
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title} - airspring-id problem type</title>
</head>
<body>
<h1>{title}</h1>
<p>Problem type <code>{html.escape(kind.uri)}</code>, sent with HTTP status
<strong>{kind.status}</strong> as <code>application/problem+json</code> (RFC 9457).</p>
<h2>What it means</h2>
<p>{_code(kind.meaning)}</p>
<h2>How to fix it</h2>
<p>{_code(kind.fix)}</p>
<p>Every problem type: {every}. The API: <a href="/docs">/docs</a>.</p>
</body>
</html>
"""


router = APIRouter(
    prefix="/problems",
    tags=["problems"],
    responses=problem_responses(500),
    route_class=SummaryRoute,
)


# Declared by hand and read from the path, not as a typed parameter: a string path segment
# cannot fail validation, and a typed one would make FastAPI declare a 422 it never sends.
_NAME = {
    "name": "name",
    "in": "path",
    "required": True,
    "description": "The last segment of a problem's `type`, e.g. `invalid-measurement`.",
    "schema": {"type": "string"},
    "example": "invalid-measurement",
}


@router.get(
    "/{name}",
    response_model=ProblemTypeInfo,
    openapi_extra={"parameters": [_NAME]},
    responses={
        200: {
            "description": "The problem type's page (HTML), or with `Accept: application/json`"
            " its description.",
            "content": {_HTML: {"schema": {"type": "string"}}},
        },
        **problem_responses(404, 406),
    },
)
async def describe_problem(request: Request) -> Response:
    """Describe one problem type: its title, status, meaning and fix."""
    name = str(request.path_params["name"])
    kind = PROBLEM_TYPES.get(name)
    if kind is None:
        raise HTTPException(
            404,
            f"no problem type {name!r}; the types are {', '.join(PROBLEM_TYPES)}",
        )
    if _media_type(request.headers.get("accept")) == _JSON:
        return JSONResponse(ProblemTypeInfo.of(kind).model_dump())
    return HTMLResponse(_page(kind))

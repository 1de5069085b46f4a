"""A JSON request body read and validated in one pass, with FastAPI's own errors.

A route that takes the ``Request`` and calls :func:`json_body` skips FastAPI's
generic body handling (``json.loads``, then validation of the Python objects)
and lets pydantic's JSON parser validate the raw bytes in one pass. Every
request is treated as FastAPI treats a body parameter, with the same errors:

- a ``Content-Type`` of ``application/json`` or ``application/*+json`` is
  read as JSON; any other, or none, is not JSON, and the body is then not a
  valid object (422);
- an empty body is a missing body (422, ``Field required``);
- JSON that does not parse is 422 at its position (``JSON decode error``),
  bytes that are not UTF-8 are 400;
- a body that does not validate is 422 with pydantic's errors under ``body``.

Only a body that pydantic's JSON parser validates at once takes the fast way;
any other is decoded by ``json.loads`` and validated again, as FastAPI does,
so that what it accepts (``NaN``, say, for a field to refuse by name) and the
errors it gives are FastAPI's.

:func:`json_body_openapi` declares the body in the schema, since FastAPI
cannot see it in the route's signature.
"""

from __future__ import annotations

import email.message
import json
from typing import Any, TypeVar

from fastapi import HTTPException, Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError

__all__ = ["DECLARED_BODIES", "is_json", "json_body", "json_body_openapi"]

M = TypeVar("M", bound=BaseModel)


def is_json(content_type: str | None) -> bool:
    """Whether FastAPI reads a body with this ``Content-Type`` as JSON (none: not JSON)."""
    if not content_type:
        return False
    message = email.message.Message()
    message["content-type"] = content_type
    if message.get_content_maintype() != "application":
        return False
    subtype = message.get_content_subtype()
    return subtype == "json" or subtype.endswith("+json")


async def json_body(request: Request, model: type[M]) -> M:
    """The request's body validated as ``model``.

    Raises
    ------
    fastapi.exceptions.RequestValidationError
        A body that is missing, not JSON, malformed or invalid (422).
    fastapi.HTTPException
        A body that is not UTF-8 (400).
    """
    raw = await request.body()
    if not raw:
        raise _invalid([{"type": "missing", "loc": ("body",), "msg": "Field required"}], None)
    if not is_json(request.headers.get("content-type")):
        text = raw.decode("utf-8", "replace")
        message = "Input should be a valid dictionary or object to extract fields from"
        raise _invalid([{"type": "model_attributes_type", "loc": ("body",), "msg": message}], text)
    try:
        return model.model_validate_json(raw)
    except ValidationError:
        pass  # then FastAPI's way, for FastAPI's errors: json.loads, then validation
    decoded = _decoded(raw)
    try:
        return model.model_validate(decoded, from_attributes=True)  # as FastAPI validates
    except ValidationError as exc:
        errors = [{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False)]
        raise _invalid(errors, decoded) from None


def _decoded(raw: bytes) -> Any:
    """``json.loads`` of the body, with the errors FastAPI gives when it fails."""
    try:
        return json.loads(raw)
    except UnicodeDecodeError:
        raise HTTPException(400, "There was an error parsing the body") from None
    except RecursionError:  # arrays nested thousands deep: no request body of ours
        raise _invalid([_json_error(0, "nested too deeply")], None) from None
    except json.JSONDecodeError as exc:
        raise _invalid([_json_error(exc.pos, exc.msg)], None) from None


def _json_error(position: int, message: str) -> dict[str, Any]:
    """A body that is not JSON, as FastAPI reports it."""
    return {
        "type": "json_invalid",
        "loc": ("body", position),
        "msg": "JSON decode error",
        "input": {},
        "ctx": {"error": message},
    }


def _invalid(errors: list[dict[str, Any]], body: Any) -> RequestValidationError:
    return RequestValidationError(errors, body=body)


#: Every model declared by :func:`json_body_openapi`, by schema name.
DECLARED_BODIES: dict[str, type[BaseModel]] = {}


def json_body_openapi(model: type[BaseModel]) -> dict[str, Any]:
    """``openapi_extra`` of a route whose body is ``model`` as JSON (required).

    The model is kept in :data:`DECLARED_BODIES`, whose schemas the app adds to
    the components that this refers to.
    """
    DECLARED_BODIES[model.__name__] = model
    schema = {"$ref": f"#/components/schemas/{model.__name__}"}
    return {"requestBody": {"content": {"application/json": {"schema": schema}}, "required": True}}

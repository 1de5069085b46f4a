"""Every error response of the service, as RFC 9457 problem+json, in one place.

Routes raise; the handlers registered by :func:`install_handlers` answer. Each
``/problems/...`` type is one :class:`ProblemType` of :data:`PROBLEM_TYPES`,
the one home of the type: the exceptions it answers, its status, title and
extension members, its page at ``GET /problems/{name}``
(:mod:`service.routes.problems`), its OpenAPI description and the table in
``docs/operations.md`` (checked by a test) all come from it. The rest are
``about:blank`` with their own handler::

    AuthenticationError       401  + WWW-Authenticate
    NotAcceptableError        406  + accepted
    ContentTooLarge           413  + max_bytes
    HTTPException             its status (400 an unparsable body, 404, 405)
    any other exception       500  logged, no traceback in the body, + request_id

The body is always ``type, title, status, detail`` and the extension members,
with ``Content-Type: application/problem+json``.
"""

from __future__ import annotations

import http
import logging
from collections.abc import Awaitable, Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from starlette.exceptions import HTTPException

from model.errors import (
    AirspringError,
    IdentificationError,
    MeasurementError,
    NotIdentifiableError,
    ParameterError,
    RequestFieldError,
)
from service.pool import JobTimeoutError, PoolFullError, WorkerLostError
from service.store.errors import (
    IdempotencyConflictError,
    NotFoundError,
    QueuedPerKeyError,
    StateConflictError,
    StoreUnavailableError,
)
from service.watchers import WatchersPerKeyError

__all__ = [
    "PROBLEM_MEDIA_TYPE",
    "PROBLEM_TYPES",
    "AuthenticationError",
    "BodyMeasurementError",
    "ContentTooLarge",
    "NotAcceptableError",
    "ProblemResponse",
    "ProblemType",
    "RequestTimeoutError",
    "TooManyConnectionsError",
    "authentication_response",
    "content_too_large_response",
    "field_error",
    "install_handlers",
    "problem_body",
    "problem_of",
    "problem_response",
    "problem_responses",
    "typed_problem_response",
    "validation_error",
]

PROBLEM_MEDIA_TYPE = "application/problem+json"

_log = logging.getLogger("service.errors")


@dataclass(frozen=True, slots=True)
class ProblemType:
    """One problem type of the service, documented at its ``type`` URI.

    Attributes
    ----------
    name : str
        Last segment of the URI (``"invalid-measurement"``).
    title : str
        The ``title`` of every problem of this type.
    status : int
        The HTTP status it is sent with.
    meaning : str
        What it means, and which extension members locate the problem.
    fix : str
        What to do about it.
    raised_by : tuple of exception classes
        The exceptions answered with this type (their subclasses too, unless a
        subclass has a type of its own).
    answer : callable
        ``exception -> (detail, extension members)`` of the problem body.
    retry : bool
        Whether the answer has a ``Retry-After`` header (the exception's
        ``retry_after_s``).
    """

    name: str
    title: str
    status: int
    meaning: str
    fix: str
    raised_by: tuple[type[Exception], ...]
    answer: Callable[[Any], tuple[str, dict[str, Any]]] = field(default=lambda exc: (str(exc), {}))
    retry: bool = False

    @property
    def uri(self) -> str:
        """The ``type`` member: a path of this service (``/problems/NAME``)."""
        return f"/problems/{self.name}"


class AuthenticationError(Exception):
    """The request lacks a valid API key (401)."""


class RequestTimeoutError(Exception):
    """A request's headers or body did not arrive in time (408; ``service.connections``)."""


class TooManyConnectionsError(Exception):
    """A request on a connection above the cap (503; ``service.connections``)."""

    retry_after_s = 1


class BodyMeasurementError(MeasurementError):
    """A :class:`MeasurementError` located in the JSON request body.

    Parameters
    ----------
    message : str
        What is wrong.
    field : str
        Dotted path of the offending field (``"measurement.magnitude"``).
    index : int or None
        0-based index in that field's list, when known.
    """

    def __init__(self, message: str, *, field: str, index: int | None = None) -> None:
        self.field = field
        super().__init__(f"{field}: {message}", index=index)
        self.reason = message

    def __reduce__(self) -> tuple[object, ...]:
        return (_rebuild_body_measurement_error, (self.reason, self.field, self.index))


def _rebuild_body_measurement_error(
    message: str, field: str, index: int | None
) -> BodyMeasurementError:
    """Unpickle a :class:`BodyMeasurementError` (it crosses from the worker processes)."""
    return BodyMeasurementError(message, field=field, index=index)


class NotAcceptableError(Exception):
    """The ``Accept`` header admits none of the representations a route offers (406)."""

    def __init__(self, offered: Sequence[str]) -> None:
        self.offered = list(offered)
        super().__init__(f"this resource is available as {', '.join(self.offered)}")


class ContentTooLarge(HTTPException):
    """The request body is larger than ``max_bytes`` (413).

    An :class:`HTTPException` so that FastAPI passes it on unchanged when it is
    raised while a route reads its body.
    """

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        super().__init__(413, f"the request body exceeds the limit of {max_bytes} bytes")


class ProblemResponse(JSONResponse):
    """A JSON response with the media type of RFC 9457."""

    media_type = PROBLEM_MEDIA_TYPE


def problem_response(
    status: int,
    detail: str,
    *,
    title: str | None = None,
    type_: str = "about:blank",
    headers: Mapping[str, str] | None = None,
    **extensions: Any,
) -> ProblemResponse:
    """The problem+json response of one error."""
    body = problem_body(status, detail, title=title, type_=type_, **extensions)
    return ProblemResponse(body, status_code=status, headers=dict(headers or {}))


def problem_body(
    status: int,
    detail: str,
    *,
    title: str | None = None,
    type_: str = "about:blank",
    **extensions: Any,
) -> dict[str, Any]:
    """The problem+json body of one error (the only place bodies are built)."""
    body: dict[str, Any] = {
        "type": type_,
        "title": title or http.HTTPStatus(status).phrase,
        "status": status,
        "detail": detail,
    }
    body.update({k: v for k, v in extensions.items() if v is not None})
    return body


def problem_of(exc: Exception) -> dict[str, Any]:
    """The problem body the service answers ``exc`` with, for a stored fit's ``error``:
    that of its problem type (the nearest class in its MRO that has one), else a 500
    whose detail names only the exception's class (the traceback is logged)."""
    for cls in type(exc).__mro__:
        for kind in PROBLEM_TYPES.values():
            if cls in kind.raised_by:
                detail, members = kind.answer(exc)
                return problem_body(
                    kind.status, detail, title=kind.title, type_=kind.uri, **members
                )
    _log.error("stored fit failed", exc_info=exc)
    return problem_body(500, f"the fit failed unexpectedly ({type(exc).__name__}); it is logged")


def typed_problem_response(
    name: str,
    detail: str,
    *,
    headers: Mapping[str, str] | None = None,
    **extensions: Any,
) -> ProblemResponse:
    """The problem+json response of a problem of type ``PROBLEM_TYPES[name]``.

    Its status, title and type come from :data:`PROBLEM_TYPES`; see
    :func:`problem_response` for the rest.
    """
    kind = PROBLEM_TYPES[name]
    return problem_response(
        kind.status, detail, title=kind.title, type_=kind.uri, headers=headers, **extensions
    )


def content_too_large_response(exc: ContentTooLarge) -> ProblemResponse:
    """The 413 answer, for the handler and for the middleware that rejects early."""
    # RFC 9110 names 413 "Content Too Large" (Python 3.11 still says "Request Entity ...").
    return problem_response(
        413, str(exc.detail), title="Content Too Large", max_bytes=exc.max_bytes
    )


def field_error(loc: Sequence[str | int], message: str) -> RequestFieldError:
    """The error of one request field, for checks that need the settings.

    Parameters
    ----------
    loc : sequence of str or int
        Path of the field in the request, e.g. ``("grid", "points")``.
    message : str
        What is wrong.
    """
    return RequestFieldError([(tuple(loc), message)])


def validation_error(exc: ValidationError, body: Any) -> RequestFieldError:
    """A pydantic error of a part of the request validated by hand (multipart fields), as
    the error of those request fields.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The error of validating ``body``.
    body : Any
        What was validated, for naming the fields.
    """
    return RequestFieldError([_pydantic_entry(e) for e in exc.errors()], body=body)


def _pydantic_entry(err: Mapping[str, Any]) -> tuple[tuple[str | int, ...], str]:
    """(path, message) of one pydantic error: the message without pydantic's prefix, and
    the path of the discriminator itself for a tagged union's error."""
    message = str(err.get("msg", "is invalid")).removeprefix("Value error, ")
    loc = tuple(err.get("loc", ()))
    if err.get("type") in ("union_tag_invalid", "union_tag_not_found"):
        # The error is about the discriminator field, not the whole object.
        loc = (*loc, str(err.get("ctx", {}).get("discriminator", "")).strip("'"))
    return loc, message


def _field_path(loc: Sequence[Any], body: Any) -> str | None:
    """Dotted path of an error location inside the request body.

    Drops the leading ``body`` and the entries pydantic adds that are not keys
    of the input (the tag of a discriminated union, ``[key]`` for a bad key of
    a mapping); keeps the last entry, which may name a missing field.
    """
    if not loc or loc[0] != "body":
        return ".".join(str(p) for p in loc) or None
    path: list[str] = []
    current = body
    rest = [part for part in loc[1:] if part != "[key]"]
    for i, part in enumerate(rest):
        last = i == len(rest) - 1
        in_mapping = isinstance(current, Mapping) and part in current
        in_list = isinstance(current, list) and isinstance(part, int) and 0 <= part < len(current)
        if in_mapping or in_list:
            current = current[part]
        elif not last and current is not None:
            continue
        else:
            current = None
        path.append(str(part))
    return ".".join(path) or None


def _validation(exc: RequestValidationError) -> tuple[str, dict[str, Any]]:
    found: list[tuple[str | None, str]] = []
    for err in exc.errors():
        if err.get("type") == "json_invalid":
            message = str(err.get("msg", "is invalid"))
            position = err.get("loc", ("body", "?"))[-1]
            reason = err.get("ctx", {}).get("error", "malformed JSON")
            found.append((None, f"{message} at position {position}: {reason}"))
        else:
            loc, message = _pydantic_entry(err)
            found.append((_field_path(loc, exc.body), message))
    return _invalid_request(found)


def _request_field(exc: RequestFieldError) -> tuple[str, dict[str, Any]]:
    return _invalid_request(
        [(_field_path(("body", *path), exc.body), message) for path, message in exc.errors]
    )


def _invalid_request(found: Sequence[tuple[str | None, str]]) -> tuple[str, dict[str, Any]]:
    """Detail and members of a request that does not follow the schema, from (field, message)."""
    field_, message = found[0] if found else (None, "the request is invalid")
    detail = f"{field_}: {message}" if field_ else message
    if len(found) > 1:
        detail += f" (and {len(found) - 1} more)"
    return detail, {"field": field_, "errors": [{"field": f, "message": m} for f, m in found]}


def _request_error(exc: RequestValidationError | RequestFieldError) -> tuple[str, dict[str, Any]]:
    return _validation(exc) if isinstance(exc, RequestValidationError) else _request_field(exc)


def _parameter(exc: ParameterError) -> tuple[str, dict[str, Any]]:
    return str(exc), {"field": exc.field}


def _measurement(exc: MeasurementError) -> tuple[str, dict[str, Any]]:
    if isinstance(exc, BodyMeasurementError):
        return str(exc), {"field": exc.field, "index": exc.index}
    return str(exc), {"row": exc.row, "column": exc.column, "file": exc.file}


def authentication_response(exc: AuthenticationError) -> ProblemResponse:
    """The 401 answer, for the handler and for the middleware that checks the keys."""
    return problem_response(401, str(exc), headers={"WWW-Authenticate": "Bearer"})


async def _authentication(request: Request, exc: Exception) -> ProblemResponse:
    assert isinstance(exc, AuthenticationError)
    return authentication_response(exc)


async def _not_acceptable(request: Request, exc: Exception) -> ProblemResponse:
    assert isinstance(exc, NotAcceptableError)
    return problem_response(406, str(exc), accepted=exc.offered)


async def _too_large(request: Request, exc: Exception) -> ProblemResponse:
    assert isinstance(exc, ContentTooLarge)
    return content_too_large_response(exc)


#: Every ``/problems/...`` type, by name, in the order of the docs: the one home of each
#: (its handler, its page at ``/problems/NAME`` and its OpenAPI description derive from it).
PROBLEM_TYPES: Mapping[str, ProblemType] = {
    t.name: t
    for t in (
        ProblemType(
            name="invalid-request",
            title="Invalid request",
            status=422,
            meaning=(
                "The request does not follow the API schema: a field is missing, has the wrong "
                "type or lies outside its range, the JSON is malformed, or a limit of this "
                "service is exceeded (AIRSPRING_MAX_POINTS for a prediction or a sweep). `field` "
                "names the first offending field as a dotted path (`options.max_starts`, "
                "`measurement.magnitude.3`); `errors` lists every one with its message."
            ),
            fix=(
                "Correct the named fields and send the request again. The schema of every "
                "request body, with examples, is at /docs and /openapi.json."
            ),
            raised_by=(RequestValidationError, RequestFieldError),
            answer=_request_error,
        ),
        ProblemType(
            name="invalid-parameter",
            title="Invalid parameter",
            status=422,
            meaning=(
                "A suspension parameter, the mass or an air-spring quantity is not a number, "
                "not finite, or outside its physical range (a volume ratio alpha that is not "
                "positive, a high-frequency stiffness 1 + beta1 that is not), or a value fixed "
                "for an identification is not physical; or air-spring quantities so extreme "
                "that a result of eq. (1)-(4) is not a finite number (a gauge pressure of "
                "1e300 Pa in a bag of 1e-20 m^3 overflows the stiffness). `field` names it "
                "(`parameters.alpha`, `fixed.beta2`, `gauge_pressure_pa`)."
            ),
            fix=(
                "Give the named parameter a value in its range, in the unit its field names "
                "(`_pa` in Pa, `_m3` in m^3); GET /v1/model lists every parameter with its "
                "unit, default and bounds."
            ),
            raised_by=(ParameterError,),
            answer=_parameter,
        ),
        ProblemType(
            name="invalid-measurement",
            title="Invalid measurement",
            status=422,
            meaning=(
                "The measurement cannot be read or used: a CSV file that cannot be parsed, a "
                "value that is not a number, not finite or not positive, a duplicate "
                "frequency, lists of different lengths, or too few or too many points. For an "
                "upload `row` (the file line, counting from 1) and `column` (as written in the "
                "header) locate it, and `file` names the file of a load-case upload; for "
                "JSON arrays `field` (`measurement.magnitude`) and "
                "`index` (0-based in that list)."
            ),
            fix=(
                "Correct the value or line named in `detail`. The README's CSV format section "
                "lists the column names, units and number formats that are understood; a "
                "`columns` mapping names the columns of a file the guessing cannot read."
            ),
            raised_by=(MeasurementError,),
            answer=_measurement,
        ),
        ProblemType(
            name="not-identifiable",
            title="Not identifiable",
            status=422,
            meaning=(
                "The identification asks for what no measurement of the transmissibility can "
                "tell: for example the stiffness together with all five dimensionless "
                "parameters, of which one combination leaves H unchanged."
            ),
            fix=(
                "Add knowledge from outside the measurement, as `detail` says: fix a "
                "parameter (`fixed`), or give a prior (`options.priors`) on the stiffness or "
                "on one of the parameters."
            ),
            raised_by=(NotIdentifiableError,),
        ),
        ProblemType(
            name="identification-failed",
            title="Identification failed",
            status=422,
            meaning=(
                "The identification cannot be carried out as requested: every parameter is "
                "fixed, an option is inconsistent (a bound whose low end is not below its "
                "high end, a parameter both fixed and given a prior), or the model overflows "
                "for these inputs during the fit."
            ),
            fix=(
                "Change what `detail` names. When the model overflows, check the units "
                "(frequencies in Hz, mass in kg, stiffness in N/m) and that fixed values, "
                "bounds, priors and sigma are of a sensible order."
            ),
            raised_by=(IdentificationError,),
        ),
        ProblemType(
            name="invalid-input",
            title="Invalid input",
            status=422,
            meaning=(
                "The model or the identification refused an input that is none of the "
                "more specific types: a parameter, a measurement, an identification."
            ),
            fix="Correct the input that `detail` describes.",
            raised_by=(AirspringError,),
        ),
        ProblemType(
            name="busy",
            title="Busy",
            status=503,
            meaning=(
                "Every worker process is running an identification and the queue of waiting "
                "ones is full (AIRSPRING_WORKERS, AIRSPRING_MAX_QUEUED_FITS). Nothing was "
                "computed; the request may be sent again unchanged."
            ),
            fix=(
                "Retry after the number of seconds in the Retry-After header. If it happens "
                "often, the operator can raise AIRSPRING_WORKERS or AIRSPRING_MAX_QUEUED_FITS."
            ),
            raised_by=(PoolFullError,),
            retry=True,
        ),
        ProblemType(
            name="worker-lost",
            title="Worker lost",
            status=503,
            meaning=(
                "The worker process running this identification died before it answered "
                "(killed by the operating system, out of memory, or a crash in compiled "
                "code). It has been replaced and the service takes work again; other "
                "requests were not affected."
            ),
            fix=(
                "Send the request again after Retry-After seconds. If the same request loses "
                "its worker again, it may need more memory than the worker has: report it "
                "with the request_id."
            ),
            raised_by=(WorkerLostError,),
            retry=True,
        ),
        ProblemType(
            name="fit-timeout",
            title="Fit timeout",
            status=503,
            meaning=(
                "The identification was still running AIRSPRING_FIT_GRACE_S seconds after its "
                "time budget (`options.time_budget_s`, at most AIRSPRING_FIT_TIME_BUDGET_S), "
                "so its worker process was stopped and replaced. A fit checks its budget "
                "itself; this happens only when it cannot (a stall in compiled code)."
            ),
            fix=(
                "The same request will likely stall again: send fewer points, a narrower "
                "`options.band_hz` or a smaller `options.max_starts`, and report it with the "
                "request_id."
            ),
            raised_by=(JobTimeoutError,),
            retry=True,
        ),
        ProblemType(
            name="not-found",
            title="Not found",
            status=404,
            meaning=(
                "No stored measurement or fit has this id for this API key: it never existed, "
                "was deleted (or removed after AIRSPRING_RETENTION_DAYS), or belongs to another "
                "key, whose resources are never shown. `resource` names the kind, `id` the id."
            ),
            fix="Check the id against GET /v1/measurements or GET /v1/fits with the same key.",
            raised_by=(NotFoundError,),
            answer=lambda exc: (str(exc), {"resource": exc.kind, "id": exc.resource_id}),
        ),
        ProblemType(
            name="state-conflict",
            title="State conflict",
            status=409,
            meaning=(
                "The stored fit is not in a state that allows this: only a finished fit "
                "(succeeded, failed, cancelled) can be deleted, and only a queued or running "
                "one cancelled."
            ),
            fix="Cancel a fit before deleting it; a finished fit needs no cancelling.",
            raised_by=(StateConflictError,),
        ),
        ProblemType(
            name="idempotency-key-reused",
            title="Idempotency key reused",
            status=422,
            meaning=(
                "The Idempotency-Key of this POST was sent before by this API key with a "
                "different request. A retry with the same key and the same request gets the "
                "fit of the first."
            ),
            fix="Send a new request under a new Idempotency-Key.",
            raised_by=(IdempotencyConflictError,),
            answer=lambda exc: (str(exc), {"idempotency_key": exc.key}),
        ),
        ProblemType(
            name="too-many-queued",
            title="Too many queued",
            status=429,
            meaning=(
                "This API key has as many stored fits queued as it may "
                "(AIRSPRING_MAX_QUEUED_PER_KEY); nothing was queued. Other keys are not "
                "affected."
            ),
            fix=(
                "Retry after the number of seconds in the Retry-After header, or wait for the "
                "queued fits (GET /v1/fits?status=queued)."
            ),
            raised_by=(QueuedPerKeyError,),
            answer=lambda exc: (str(exc), {"limit": exc.limit}),
            retry=True,
        ),
        ProblemType(
            name="too-many-watchers",
            title="Too many watchers",
            status=429,
            meaning=(
                "This API key already holds as many event streams (GET /v1/fits/{id}/events) "
                "and Prefer: wait requests open as it may (AIRSPRING_MAX_WATCHERS_PER_KEY); "
                "nothing was opened. Other keys are not affected."
            ),
            fix=(
                "Close a stream the client no longer reads, or read the fit with "
                "GET /v1/fits/{id}; retry after the number of seconds in Retry-After."
            ),
            raised_by=(WatchersPerKeyError,),
            answer=lambda exc: (str(exc), {"limit": exc.limit}),
            retry=True,
        ),
        ProblemType(
            name="store-unavailable",
            title="Store unavailable",
            status=503,
            meaning=(
                "The database of stored measurements and fits (AIRSPRING_DATABASE_URL) did not "
                "answer or refused the operation; nothing was stored. Routes that keep nothing "
                "(/v1/predict, /v1/identify) still work."
            ),
            fix=(
                "Retry after Retry-After seconds. The operator checks that the database server "
                "runs and is reachable with the configured URL."
            ),
            raised_by=(StoreUnavailableError,),
            retry=True,
        ),
        ProblemType(
            name="request-timeout",
            title="Request timeout",
            status=408,
            meaning=(
                "The request's headers did not arrive within AIRSPRING_HEADER_TIMEOUT_S seconds "
                "of the connection opening, or its body within AIRSPRING_BODY_TIMEOUT_S seconds "
                "of the headers: the client stalled or its link is too slow for the body. The "
                "connection is closed."
            ),
            fix=(
                "Send the request again over a steady link. The body deadline is sized for the "
                "largest upload (AIRSPRING_MAX_UPLOAD_BYTES) at about 1.4 Mbit/s; an operator "
                "whose rigs upload more slowly raises AIRSPRING_BODY_TIMEOUT_S."
            ),
            raised_by=(RequestTimeoutError,),
        ),
        ProblemType(
            name="too-many-connections",
            title="Too many connections",
            status=503,
            meaning=(
                "The server holds as many client connections as it allows "
                "(AIRSPRING_MAX_CONNECTIONS); this one was refused without reading its body. "
                "/healthz and /readyz are still answered on such a connection."
            ),
            fix=(
                "Retry after the number of seconds in the Retry-After header, and close "
                "connections that are not in use."
            ),
            raised_by=(TooManyConnectionsError,),
            retry=True,
        ),
    )
}


_HTTP_DETAIL = {
    404: "no resource at this path; see /docs for the API",
    405: "this path does not accept that method; see the Allow header",
}


async def _http(request: Request, exc: Exception) -> ProblemResponse:
    assert isinstance(exc, HTTPException)
    phrase = http.HTTPStatus(exc.status_code).phrase
    detail = (
        str(exc.detail)
        if exc.detail and exc.detail != phrase
        else _HTTP_DETAIL.get(exc.status_code, phrase)
    )
    return problem_response(exc.status_code, detail, headers=exc.headers)


async def _unexpected(request: Request, exc: Exception) -> ProblemResponse:
    request_id = getattr(request.state, "request_id", None)
    _log.error(
        "unhandled exception",
        exc_info=exc,
        extra={"fields": {"request_id": request_id, "path": request.url.path}},
    )
    headers = {"X-Request-ID": request_id} if request_id else None
    return problem_response(
        500,
        "the server failed to handle this request; it has been logged",
        headers=headers,
        request_id=request_id,
    )


#: What an answer of a status without a problem type of its own means (``about:blank``).
_DESCRIPTIONS = {
    400: "The body cannot be parsed at all (not UTF-8, or a broken multipart form).",
    401: "Missing or unknown API key (only when AIRSPRING_API_KEYS is set).",
    404: "Nothing at this path: no such resource.",
    406: "The Accept header admits none of the representations offered.",
    409: "The resource is not in a state that allows this.",
    413: "The request body is larger than AIRSPRING_MAX_UPLOAD_BYTES.",
    500: "The server failed; the problem carries a request_id to report.",
}


def _description(status: int) -> str:
    """The OpenAPI description of a status: its problem types, or what it means."""
    kinds = [k for k in PROBLEM_TYPES.values() if k.status == status]
    if not kinds:
        return _DESCRIPTIONS.get(status, http.HTTPStatus(status).phrase)
    listed = "; ".join(f"{k.title} ({k.uri})" for k in kinds)
    return f"A problem of one of these types, each documented at its URI: {listed}."


def problem_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries declaring problem+json bodies for ``statuses``."""
    schema = {"schema": {"$ref": "#/components/schemas/Problem"}}
    responses: dict[int | str, dict[str, Any]] = {}
    for status in statuses:
        entry: dict[str, Any] = {
            "description": _description(status),
            "content": {PROBLEM_MEDIA_TYPE: schema},
        }
        if status == 401:
            entry["headers"] = {"WWW-Authenticate": {"schema": {"type": "string"}}}
        if status in (429, 503):
            entry["headers"] = {"Retry-After": {"schema": {"type": "integer"}}}
        responses[status] = entry
    return responses


def _typed_handler(
    kind: ProblemType,
) -> Callable[[Request, Exception], Awaitable[ProblemResponse]]:
    """The exception handler that answers with a problem of type ``kind``."""

    async def handle(request: Request, exc: Exception) -> ProblemResponse:
        detail, members = kind.answer(exc)
        retry = {"Retry-After": str(getattr(exc, "retry_after_s", 1))} if kind.retry else None
        return typed_problem_response(kind.name, detail, headers=retry, **members)

    return handle


def install_handlers(app: FastAPI) -> None:
    """Register the handler of every error kind on ``app``."""
    for kind in PROBLEM_TYPES.values():
        for exception in kind.raised_by:
            app.add_exception_handler(exception, _typed_handler(kind))
    app.add_exception_handler(AuthenticationError, _authentication)
    app.add_exception_handler(NotAcceptableError, _not_acceptable)
    app.add_exception_handler(ContentTooLarge, _too_large)
    app.add_exception_handler(HTTPException, _http)
    app.add_exception_handler(Exception, _unexpected)

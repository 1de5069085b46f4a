"""ASGI middleware: request IDs with one JSON log line per request, and the body size limit.

Both are plain ASGI (no ``BaseHTTPMiddleware``), so they stream: the size limit
counts the body as it arrives and refuses it with 413 as soon as it is too
large, whether or not the client sent a ``Content-Length``.
"""

from __future__ import annotations

import logging
import re
import time
import uuid
from collections.abc import Callable

from starlette.datastructures import Headers, MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.errors import ContentTooLarge, content_too_large_response

__all__ = ["REQUEST_ID_HEADER", "BodySizeLimitMiddleware", "RequestContextMiddleware"]

REQUEST_ID_HEADER = "X-Request-ID"

_VALID_ID = re.compile(r"[A-Za-z0-9._:-]{1,128}")
_access = logging.getLogger("service.access")


class RequestContextMiddleware:
    """Give each request an ID and log one line when it ends.

    The ID is the client's ``X-Request-ID`` when that is 1-128 characters of
    ``A-Z a-z 0-9 . _ : -``, else a new UUID; it is echoed in the response and
    kept in ``request.state.request_id``. The log line (logger
    ``service.access``) holds method, path, status, duration_ms and request_id;
    never headers or the query string, so never an API key.
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        incoming = Headers(scope=scope).get(REQUEST_ID_HEADER)
        request_id = incoming if incoming and _VALID_ID.fullmatch(incoming) else uuid.uuid4().hex
        scope.setdefault("state", {})["request_id"] = request_id
        status = 500
        start = time.perf_counter()

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                MutableHeaders(scope=message)[REQUEST_ID_HEADER] = request_id
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        finally:
            _access.info(
                "request",
                extra={
                    "fields": {
                        "method": scope["method"],
                        "path": scope["path"],
                        "status": status,
                        "duration_ms": round((time.perf_counter() - start) * 1000.0, 3),
                        "request_id": request_id,
                    }
                },
            )


class BodySizeLimitMiddleware:
    """Refuse request bodies larger than a limit with 413 problem+json.

    Parameters
    ----------
    app : ASGIApp
        The application.
    max_bytes : callable
        Returns the limit [bytes]; asked per request, so that it follows the
        settings (and their test overrides).
    """

    def __init__(self, app: ASGIApp, max_bytes: Callable[[], int]) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.max_bytes()
        declared = Headers(scope=scope).get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            # Refuse before reading a byte of the body.
            await content_too_large_response(ContentTooLarge(limit))(scope, receive, send)
            return
        received = 0
        started = False

        async def receive_within_limit() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise ContentTooLarge(limit)
            return message

        async def send_tracking(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, receive_within_limit, send_tracking)
        except ContentTooLarge as exc:
            # Normally the exception handler answers; this catches a body read
            # outside its reach (e.g. by another middleware).
            if started:
                raise
            await content_too_large_response(exc)(scope, receive, send)

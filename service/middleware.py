"""ASGI middleware: request IDs and access logs, API keys, and the body size limit.

All are plain ASGI (no ``BaseHTTPMiddleware``), so they stream: the key check
refuses a request with 401 before a byte of its body is read, and the size
limit counts the body as it arrives and refuses it with 413 as soon as it is
too large, whether or not the client sent a ``Content-Length``.
"""

from __future__ import annotations

import hmac
import logging
import re
import time
import uuid
from collections.abc import Callable

from fastapi.security.utils import get_authorization_scheme_param
from starlette.datastructures import Headers, MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.config import Settings
from service.errors import (
    AuthenticationError,
    ContentTooLarge,
    authentication_response,
    content_too_large_response,
)
from service.logs import REQUEST_ID
from service.metrics import Metrics

__all__ = [
    "BEARER_SCHEME",
    "REQUEST_ID_HEADER",
    "ApiKeyMiddleware",
    "BodySizeLimitMiddleware",
    "RequestContextMiddleware",
    "check_api_key",
    "route_path",
]

REQUEST_ID_HEADER = "X-Request-ID"

_VALID_ID = re.compile(r"[A-Za-z0-9._:-]{1,128}")
_access = logging.getLogger("service.access")


class RequestContextMiddleware:
    """Give each request an ID and log one line when it ends.

    The ID is the client's ``X-Request-ID`` when that is 1-128 characters of
    ``A-Z a-z 0-9 . _ : -``, else a new UUID; it is echoed in the response and
    kept in ``request.state.request_id`` and on every log line made while the
    request is handled. The access line (logger ``service.access``) holds
    method, path, status, duration_ms and request_id; never headers or the
    query string, so never an API key. Each request is counted in ``metrics``
    under its route's path template.
    """

    def __init__(self, app: ASGIApp, metrics: Metrics) -> None:
        self.app = app
        self.metrics = metrics

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        incoming = Headers(scope=scope).get(REQUEST_ID_HEADER)
        request_id = incoming if incoming and _VALID_ID.fullmatch(incoming) else uuid.uuid4().hex
        scope.setdefault("state", {})["request_id"] = request_id
        token = REQUEST_ID.set(request_id)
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
            seconds = time.perf_counter() - start
            method = scope["method"] if scope["method"] in _METHODS else "OTHER"
            self.metrics.count_request(method, _route_template(scope), status)
            _access.info(
                "request",
                extra={
                    "fields": {
                        "method": scope["method"],
                        "path": scope["path"],
                        "status": status,
                        "duration_ms": round(seconds * 1000.0, 3),
                        "request_id": request_id,
                    }
                },
            )
            REQUEST_ID.reset(token)


#: Methods counted under their name; any other is counted as ``OTHER``.
_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})


def route_path(scope: Scope) -> str:
    """The path the app routes on: the request's path less the ``root_path`` it is served at."""
    path: str = scope["path"]
    root: str = scope.get("root_path", "")
    return path[len(root) :] if root and path.startswith(root) else path


def _route_template(scope: Scope) -> str:
    """The route's path template (``/problems/{name}``), or ``unmatched`` when none answered.

    The route's own template gives the last segments; the request's path, the
    prefixes it was included under.
    """
    route = scope.get("route")
    template = getattr(route, "path_format", None)
    if not isinstance(template, str):
        return "unmatched"
    own = template.split("/")[1:]
    parts = route_path(scope).split("/")
    return "/".join(parts[: max(1, len(parts) - len(own))] + own)


class BodySizeLimitMiddleware:
    """Refuse request bodies larger than a limit with 413 problem+json.

    Parameters
    ----------
    app : ASGIApp
        The application.
    max_bytes : callable
        ``max_bytes(path)``: the limit [bytes] of a path (less the root path);
        asked per request, so that it follows the settings (and their test
        overrides).
    """

    def __init__(self, app: ASGIApp, max_bytes: Callable[[str], int]) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.max_bytes(route_path(scope))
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


#: The OpenAPI security scheme of the keys (the app declares it on every keyed route).
BEARER_SCHEME = {
    "type": "http",
    "scheme": "bearer",
    "description": "One of the keys in AIRSPRING_API_KEYS (needed only when that is set).",
}


def check_api_key(settings: Settings, authorization: str | None) -> None:
    """Refuse a request unless its ``Authorization`` header is ``Bearer <key>`` of a known key.

    Open when no keys are configured. Every key is compared, in constant time.
    :class:`ApiKeyMiddleware` calls this for every request to a keyed path.

    Raises
    ------
    AuthenticationError
        If keys are configured and ``authorization`` carries none of them.
    """
    if not settings.auth_enabled:
        return
    scheme, token = get_authorization_scheme_param(authorization)
    if not (authorization and token) or scheme.lower() != "bearer":
        raise AuthenticationError("this API needs an 'Authorization: Bearer <key>' header")
    given = token.encode()
    matched = False
    for key in settings.api_keys:
        matched |= hmac.compare_digest(given, key.get_secret_value().encode())
    if not matched:
        raise AuthenticationError("the API key is not valid")


class ApiKeyMiddleware:
    """Refuse requests to keyed paths without a known API key, with 401 problem+json.

    Parameters
    ----------
    app : ASGIApp
        The application.
    settings : callable
        Returns the settings whose ``api_keys`` are checked; asked per request.
    needs_key : callable
        ``(path, settings) -> bool``: whether a path (less the root path) needs a
        key; every other path is open.
    """

    def __init__(
        self,
        app: ASGIApp,
        settings: Callable[[], Settings],
        needs_key: Callable[[str, Settings], bool],
    ) -> None:
        self.app = app
        self.settings = settings
        self.needs_key = needs_key

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        settings = self.settings()
        if self.needs_key(route_path(scope), settings):
            try:
                check_api_key(settings, Headers(scope=scope).get("authorization"))
            except AuthenticationError as exc:
                await authentication_response(exc)(scope, receive, send)
                return
        await self.app(scope, receive, send)

"""Slow and stalled clients: deadlines for a request's headers and body, and a connection cap.

Nothing in front of the service is assumed, so the server itself bounds what a
client can hold:

* **Headers** must arrive within ``AIRSPRING_HEADER_TIMEOUT_S`` of the
  connection opening (or of the request's first byte on a kept-alive
  connection), and **the body** within ``AIRSPRING_BODY_TIMEOUT_S`` of the
  headers; past either :class:`GuardedHttpProtocol` answers ``408`` (when no
  response has started) and closes the connection. The application then sees
  the client gone, and whatever it still sends is dropped. The deadlines run
  only while the server waits for the client: not while an earlier pipelined
  request is answered. A client that does not read its answers (the server's
  writing paused) has the body deadline to drain them, then it is closed.
* **Connections** beyond ``AIRSPRING_MAX_CONNECTIONS`` get ``503`` with
  ``Retry-After`` (:class:`ConnectionCapMiddleware`) for every path but
  ``/healthz`` and ``/readyz``, which have :data:`HEALTH_ROOM` connections of
  their own above the cap; past that uvicorn's own ``limit_concurrency``
  answers ``503``.

A timer is armed only while a request is incomplete at the end of a read, so a
request that arrives in one piece costs none. The protocol is uvicorn's
httptools protocol with its connection and parser callbacks extended; uvicorn
takes the class through its ``http`` setting.
"""

from __future__ import annotations

import asyncio
import http

from starlette.types import ASGIApp, Receive, Scope, Send
from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from service.errors import ProblemResponse, TooManyConnectionsError, typed_problem_response

__all__ = [
    "HEALTH_PATHS",
    "HEALTH_ROOM",
    "OVER_CAP",
    "ConnectionCapMiddleware",
    "GuardedHttpProtocol",
    "guarded_protocol",
]

#: Paths answered on a connection above the cap (liveness and readiness probes).
HEALTH_PATHS = frozenset({"/healthz", "/readyz"})
#: Connections above the cap that probes may still use, before uvicorn refuses all.
HEALTH_ROOM = 64
#: Scope key the protocol sets on the requests of a connection above the cap.
OVER_CAP = "airspring.over_connection_cap"


def _raw(response: ProblemResponse) -> bytes:
    """``response`` as HTTP/1.1 bytes, for a connection that never reached the ASGI app."""
    status = http.HTTPStatus(response.status_code)
    lines = [f"HTTP/1.1 {status.value} {status.phrase}".encode()]
    lines += [name + b": " + value for name, value in response.raw_headers]
    return b"\r\n".join([*lines, b"connection: close", b"", response.body])


class GuardedHttpProtocol(HttpToolsProtocol):
    """uvicorn's HTTP protocol with deadlines for headers and body and a connection cap.

    The settings are class attributes; :func:`guarded_protocol` makes the
    class for a service's settings.
    """

    header_timeout_s: float = 10.0
    body_timeout_s: float = 30.0
    max_connections: int | None = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        cap = self.max_connections
        self._over_cap = cap is not None and len(self.connections) > cap
        self._waiting_for: str | None = "headers"  # what the current request still lacks
        self._timer: asyncio.TimerHandle | None = None
        self._write_timer: asyncio.TimerHandle | None = None
        self._arm()  # a connection that sends nothing is closed at the header deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        if self._write_timer is not None:
            self._write_timer.cancel()
        super().connection_lost(exc)

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self._waiting_for is not None and self._timer is None:
            self._arm()

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._waiting_for = "headers"

    def on_headers_complete(self) -> None:
        self._disarm()
        self._waiting_for = "body"
        if self._over_cap:
            self.scope[OVER_CAP] = True  # type: ignore[literal-required]
        super().on_headers_complete()

    def on_message_complete(self) -> None:
        self._disarm()
        self._waiting_for = None
        super().on_message_complete()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if self._waiting_for is not None and self._timer is None:
            self._arm()  # a pipelined request, held while the one before it was answered

    def pause_writing(self) -> None:
        super().pause_writing()
        # a client that does not read its answers holds the connection: it gets the body
        # deadline to drain them, then the connection is aborted (a close would wait for
        # the unread data to be sent)
        if self._write_timer is None:
            self._write_timer = self.loop.call_later(self.body_timeout_s, self.transport.abort)

    def resume_writing(self) -> None:
        super().resume_writing()
        if self._write_timer is not None:
            self._write_timer.cancel()
            self._write_timer = None

    def _answering_earlier(self) -> bool:
        """Whether an earlier request on this connection is still being answered."""
        cycle = self.cycle
        return cycle is not None and not cycle.response_complete and self._waiting_for == "headers"

    def _arm(self) -> None:
        if self.transport.is_closing() or self.flow.read_paused or self._answering_earlier():
            return  # the server, not the client, is what the request waits for
        timeout = self.header_timeout_s if self._waiting_for == "headers" else self.body_timeout_s
        self._timer = self.loop.call_later(timeout, self._late, self._waiting_for, timeout)

    def _disarm(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _late(self, part: str | None, timeout: float) -> None:
        self._timer = None
        if self.transport.is_closing():
            return
        current = self._waiting_for == "body" and self.cycle is not None
        if not (current and self.cycle.response_started):
            detail = f"the request's {part} did not arrive within {timeout:g} s"
            self.transport.write(_raw(typed_problem_response("request-timeout", detail)))
        self.transport.close()


def guarded_protocol(
    *, header_timeout_s: float, body_timeout_s: float, max_connections: int | None
) -> type[GuardedHttpProtocol]:
    """The protocol class of a service, for uvicorn's ``http`` setting."""
    attributes = {
        "header_timeout_s": header_timeout_s,
        "body_timeout_s": body_timeout_s,
        "max_connections": max_connections,
    }
    return type("AirspringHttpProtocol", (GuardedHttpProtocol,), attributes)


class ConnectionCapMiddleware:
    """Refuse the requests of a connection above the cap with ``503`` and ``Retry-After``,
    but the health probes (the protocol marks those requests, :data:`OVER_CAP`)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope.get(OVER_CAP) and scope["path"] not in HEALTH_PATHS:
            detail = "the server holds as many connections as it allows (AIRSPRING_MAX_CONNECTIONS)"
            headers = {"retry-after": str(TooManyConnectionsError.retry_after_s)}
            response = typed_problem_response(
                "too-many-connections", detail, headers={**headers, "connection": "close"}
            )
            await response(scope, receive, send)
            return
        await self.app(scope, receive, send)

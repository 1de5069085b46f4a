"""Internal: a route with a fast path for plain requests and FastAPI's own path for the rest.

FastAPI spends a good part of a small request in its generic machinery: the
body is decoded by ``json.loads``, then validated, then the dependencies of the
route and of its routers are solved one by one. For the service's hot route a
*fast path* does the same work directly (pydantic's JSON parser validates the
raw body in one pass) and returns the response; it returns ``None`` for
anything it does not handle, a request that is not plain JSON or a body that
does not validate, and FastAPI's path then answers, so every error is exactly
the one FastAPI gives. The route, and so the OpenAPI schema, is declared as
usual.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable, Coroutine
from typing import Any

from fastapi import Request, Response

from service.routes._summary import SummaryRoute

__all__ = ["FastPath", "is_plain_json", "with_fast_path"]

#: A fast path: the response, or None to let FastAPI's path answer.
FastPath = Callable[[Request], Awaitable[Response | None]]


def is_plain_json(content_type: str | None) -> bool:
    """Whether a ``Content-Type`` is ``application/json`` (any parameters, any case)."""
    if content_type is None:
        return False
    return content_type.partition(";")[0].strip().lower() == "application/json"


def with_fast_path(fast: FastPath) -> type[SummaryRoute]:
    """A route class whose requests try ``fast`` first.

    The request object is shared, so a body that ``fast`` has read is not read
    again (Starlette keeps it).
    """

    class FastPathRoute(SummaryRoute):
        def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
            standard = super().get_route_handler()

            async def handler(request: Request) -> Response:
                answer = await fast(request)
                return answer if answer is not None else await standard(request)

            return handler

    return FastPathRoute

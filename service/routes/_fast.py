"""Internal: a route with a fast path for plain requests and FastAPI's own path for the rest.

FastAPI spends a good part of a small request in its generic machinery: the
body is decoded by ``json.loads``, then validated, then the dependencies of the
route and of its routers are solved one by one. For the service's hot route a
*fast path* does the same work directly (pydantic's JSON parser validates the
raw body in one pass) and returns the response; it returns ``None`` for
anything it does not handle, a request that is not plain JSON or a body that
does not validate, and FastAPI's path then answers, so every error is exactly
the one FastAPI gives, except that a missing API key is reported before a
body that does not parse (FastAPI parses the body first). The route, and so
the OpenAPI schema, is declared as usual.

A fast path must do what the route's dependencies do. :func:`with_fast_path`
names the dependencies it stands in for; a route that has any other (one added
to a router later, say) keeps FastAPI's path only, and so does every request
while the app overrides a dependency other than the settings
(``app.dependency_overrides`` is then true, see
:class:`service.config.DependencyOverrides`).
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable, Coroutine, Iterable
from typing import Any

import fastapi.routing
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


def _dependency_calls(route: Any) -> set[Any] | None:
    """The top-level dependencies of ``route`` as included in the app, or None if unknown.

    An included route's router dependencies live in FastAPI's effective route
    context while it builds the handler (a private name). Without that context
    for this route they are unknown, and the route keeps FastAPI's path.
    """
    context_var = getattr(fastapi.routing, "_effective_route_context_var", None)
    if context_var is None:
        return None
    context = context_var.get()
    if context is None or getattr(context, "original_route", None) is not route:
        # not built as an included route: the router's dependencies cannot be seen here
        return None
    return {dependency.call for dependency in context.dependant.dependencies}


def with_fast_path(fast: FastPath, handles: Iterable[Callable[..., Any]]) -> type[SummaryRoute]:
    """A route class whose requests try ``fast`` first.

    Parameters
    ----------
    fast : FastPath
        The fast path.
    handles : iterable of callables
        The dependencies whose work ``fast`` does itself. A route with any
        other dependency gets FastAPI's path only.

    The request object is shared, so a body that ``fast`` has read is not read
    again (Starlette keeps it).
    """
    handled = set(handles)

    class FastPathRoute(SummaryRoute):
        def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
            standard = super().get_route_handler()
            calls = _dependency_calls(self)
            if calls is None or not calls <= handled:
                return standard

            async def handler(request: Request) -> Response:
                answer = None if request.app.dependency_overrides else await fast(request)
                return answer if answer is not None else await standard(request)

            return handler

    return FastPathRoute

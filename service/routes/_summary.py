"""Internal: the route class that makes a route's one-line docstring its OpenAPI summary."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from fastapi.routing import APIRoute

__all__ = ["SummaryRoute"]


class SummaryRoute(APIRoute):
    """An :class:`APIRoute` summarised by its endpoint's docstring (not its function name)."""

    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        doc = inspect.getdoc(endpoint)
        if doc and kwargs.get("summary") is None:
            kwargs["summary"] = doc.splitlines()[0]
        super().__init__(path, endpoint, **kwargs)

"""The store as the routes use it: an engine whose calls run off the event loop."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from anyio import to_thread
from sqlalchemy import Engine

from service.store.errors import reachable

__all__ = ["Store"]

R = TypeVar("R")


class Store:
    """The engine of the service's store, with :meth:`call` for async code.

    Parameters
    ----------
    engine : Engine
        On a store whose schema is up to date (:func:`service.store.upgrade`).
    """

    def __init__(self, engine: Engine) -> None:
        self.engine = engine

    async def call(self, operation: Callable[..., R], *args: Any, **kwargs: Any) -> R:
        """``operation(engine, *args, **kwargs)`` in a worker thread.

        Raises
        ------
        StoreUnavailableError
            If the database cannot be reached or refuses the connection.
        """
        return await to_thread.run_sync(lambda: self.sync(operation, *args, **kwargs))

    def sync(self, operation: Callable[..., R], *args: Any, **kwargs: Any) -> R:
        """``operation(engine, *args, **kwargs)`` here, its database failures translated."""
        with reachable():
            return operation(self.engine, *args, **kwargs)

    def dispose(self) -> None:
        """Close the engine's connections."""
        self.engine.dispose()

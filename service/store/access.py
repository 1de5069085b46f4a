"""The store as the routes use it: an engine whose calls run off the event loop."""

from __future__ import annotations

import threading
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
        #: calls running in threads now: a cancelled await leaves its thread running
        self._active = 0
        self._idle = threading.Condition()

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
        with self._idle:
            self._active += 1
        try:
            with reachable():
                return operation(self.engine, *args, **kwargs)
        finally:
            with self._idle:
                self._active -= 1
                self._idle.notify_all()

    def dispose(self, wait_s: float = 10.0) -> None:
        """Close the engine's connections, once the calls still running in threads have
        given theirs back (``wait_s`` at most): a connection given back to a disposed
        engine would never be closed."""
        with self._idle:
            self._idle.wait_for(lambda: self._active == 0, timeout=wait_s)
        self.engine.dispose()

"""The clients that follow stored fits, counted per API key.

``GET /v1/fits/{id}/events`` holds a connection for as long as its fit runs
(up to an hour), and ``POST /v1/fits`` with ``Prefer: wait=N`` for up to N
seconds. The connection cap (``AIRSPRING_MAX_CONNECTIONS``) bounds them all
together; this bounds each API key's share (``AIRSPRING_MAX_WATCHERS_PER_KEY``),
so one client that opens streams in a loop cannot take every connection from
the others. One more is refused with 429 and ``Retry-After``.
"""

from __future__ import annotations

import contextlib
import threading
from collections import Counter
from collections.abc import Callable, Iterator

__all__ = ["Watchers", "WatchersPerKeyError"]


class WatchersPerKeyError(Exception):
    """The API key already follows as many fits as it may (429, ``Retry-After``).

    Parameters
    ----------
    limit : int
        ``AIRSPRING_MAX_WATCHERS_PER_KEY``.
    """

    retry_after_s = 5

    def __init__(self, limit: int) -> None:
        self.limit = limit
        super().__init__(
            f"this API key follows {limit} fits at once (event streams and POST /v1/fits with "
            "Prefer: wait), as many as it may (AIRSPRING_MAX_WATCHERS_PER_KEY): close one, or "
            "read the fit with GET /v1/fits/{id}"
        )


class Watchers:
    """How many streams and waits each API key has open, under a limit per key.

    Counted under a lock: a stream dropped before it started is given back by the
    garbage collector, which may run in any thread.
    """

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self._open: Counter[str] = Counter()
        self._lock = threading.Lock()

    def open(self, owner: str) -> int:
        """How many ``owner`` has open."""
        return self._open[owner]

    def acquire(self, owner: str) -> Callable[[], None]:
        """Count one more for ``owner``; the function that releases it (once, however often
        it is called).

        Raises
        ------
        WatchersPerKeyError
            ``owner`` has ``limit`` open already.
        """
        with self._lock:
            if self._open[owner] >= self.limit:
                raise WatchersPerKeyError(self.limit)
            self._open[owner] += 1
        released = False

        def release() -> None:
            nonlocal released
            with self._lock:
                if not released:
                    released = True
                    self._open[owner] -= 1
                    if self._open[owner] <= 0:
                        del self._open[owner]

        return release

    @contextlib.contextmanager
    def held(self, owner: str) -> Iterator[None]:
        """One more for ``owner`` while the block runs."""
        release = self.acquire(owner)
        try:
            yield
        finally:
            release()

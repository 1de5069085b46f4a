"""A process pool for CPU-bound jobs (identifications), with a bounded queue.

The app creates one :class:`WorkerPool` in its lifespan (``app.state.pool``,
served to routes by ``service.deps.PoolDep``). A route awaits a job with::

    result = await pool.run(fitting.identify, measurement, options)

At most ``workers`` jobs run at once and at most ``max_queued`` more wait; one
more is refused at once with :class:`PoolFullError`, which the service answers
with 503 and a ``Retry-After`` header. Jobs run in processes started by
``forkserver`` (``spawn`` where that is missing), so the function and its
arguments must be picklable (a module-level function, plain data). The workers
run at a lower scheduling priority than the server (``nice`` +10), so that a
full pool does not slow the answers of the event loop.
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, ParamSpec, TypeVar

__all__ = ["WORKER_NICENESS", "PoolFullError", "WorkerPool"]

P = ParamSpec("P")
R = TypeVar("R")


class PoolFullError(RuntimeError):
    """Every worker is busy and the queue is full; try again after ``retry_after_s``.

    Parameters
    ----------
    capacity : int
        Jobs the pool holds at once (running plus queued).
    retry_after_s : int
        Seconds after which a retry is likely to find room.
    """

    def __init__(self, capacity: int, retry_after_s: int) -> None:
        self.capacity = capacity
        self.retry_after_s = retry_after_s
        super().__init__(
            f"all {capacity} places for CPU-bound jobs are taken; retry in {retry_after_s} s"
        )


def _call(fn: Callable[..., R], args: tuple[Any, ...], kwargs: dict[str, Any]) -> R:
    """Run one job in a worker (a module-level function, so that it pickles)."""
    return fn(*args, **kwargs)


#: How much lower than the server the workers run (``nice`` increment).
WORKER_NICENESS = 10


def _lower_priority() -> None:
    """Run a worker below the server, so that the event loop keeps answering while fits
    take every core (``/healthz`` stays fast under a full pool)."""
    with contextlib.suppress(OSError):
        os.nice(WORKER_NICENESS)


def _context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


class WorkerPool:
    """Processes for CPU-bound jobs, refusing work beyond a bounded queue.

    Parameters
    ----------
    workers : int
        Processes (jobs that run at once), at least 1.
    max_queued : int
        Jobs that may wait for a free process, at least 0.
    retry_after_s : int
        What :class:`PoolFullError` tells a refused caller to wait [s].
    """

    def __init__(self, workers: int, max_queued: int, retry_after_s: int) -> None:
        if workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        if max_queued < 0:
            raise ValueError(f"max_queued must be at least 0, got {max_queued}")
        self.workers = workers
        self.max_queued = max_queued
        self.retry_after_s = max(1, retry_after_s)
        self._executor = ProcessPoolExecutor(
            max_workers=workers, mp_context=_context(), initializer=_lower_priority
        )
        self._lock = threading.Lock()
        self._in_flight = 0
        self._closed = False

    @property
    def capacity(self) -> int:
        """Jobs held at once: running plus queued."""
        return self.workers + self.max_queued

    @property
    def pending(self) -> int:
        """Jobs submitted and not yet finished (running or queued)."""
        with self._lock:
            return self._in_flight

    def submit(self, fn: Callable[P, R], /, *args: P.args, **kwargs: P.kwargs) -> Future[R]:
        """Start ``fn(*args, **kwargs)`` in a worker, or refuse at once.

        Raises
        ------
        PoolFullError
            If ``capacity`` jobs are already pending.
        RuntimeError
            If the pool has been shut down.
        """
        with self._lock:
            if self._closed:
                raise RuntimeError("the worker pool has been shut down")
            if self._in_flight >= self.capacity:
                raise PoolFullError(self.capacity, self.retry_after_s)
            self._in_flight += 1
        try:
            future = self._executor.submit(_call, fn, args, kwargs)
        except BaseException:
            self._release()
            raise
        future.add_done_callback(lambda _: self._release())
        return future

    async def run(self, fn: Callable[P, R], /, *args: P.args, **kwargs: P.kwargs) -> R:
        """Run ``fn(*args, **kwargs)`` in a worker and await its result.

        The job's exceptions are raised here. Cancelling the await does not stop
        a job that has started; its place is freed when it ends.
        """
        return await asyncio.wrap_future(self.submit(fn, *args, **kwargs))

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop accepting jobs, drop queued ones and stop the processes."""
        with self._lock:
            self._closed = True
        self._executor.shutdown(wait=wait, cancel_futures=True)

    def _release(self) -> None:
        with self._lock:
            self._in_flight -= 1

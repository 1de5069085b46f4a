"""A pool of worker processes for CPU-bound jobs (identifications) that heals itself.

The app creates one :class:`WorkerPool` in its lifespan (``app.state.pool``,
served to routes by ``service.deps.PoolDep``). A route awaits a job with::

    result = await pool.run(fitting.identify, measurement, options, budget_s=10.0)

Each of the ``workers`` slots owns one process and runs one job at a time in
it, so the pool always knows which job runs where:

- At most ``workers`` jobs run at once and at most ``max_queued`` more wait;
  one more is refused at once with :class:`PoolFullError` (503, ``Retry-After``).
- A worker that dies (killed, out of memory, a crash in compiled code) fails
  only the job it was running, with :class:`WorkerLostError`; its slot starts
  a new process at once and takes the next job. Queued jobs are never lost:
  they wait in the pool, not in a process.
- A job still running ``grace_s`` after its budget has its process killed and
  replaced, and fails with :class:`JobTimeoutError`.
- :attr:`WorkerPool.ready` is false while a slot replaces its process, or once
  the pool is shut down.

Processes are started by ``forkserver`` (``spawn`` where that is missing), the
first time a slot has a job, so the function and its arguments must be
picklable (a module-level function, plain data). The workers run at a lower
scheduling priority than the server (``nice`` +10), so that a full pool does
not slow the answers of the event loop.
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import os
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any, TypeVar

__all__ = [
    "WORKER_NICENESS",
    "JobStoppedError",
    "JobTimeoutError",
    "PoolFullError",
    "PoolStats",
    "WorkerLostError",
    "WorkerPool",
]

R = TypeVar("R")

#: How much lower than the server the workers run (``nice`` increment).
WORKER_NICENESS = 10
#: How often an idle slot checks that its process is alive [s].
_IDLE_CHECK_S = 0.5
#: How long a new worker may take to start and run the initializer [s] (a compile: ~10 s).
_START_LIMIT_S = 120.0
#: How often a busy slot checks whether its job was stopped [s].
_STOP_CHECK_S = 0.1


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


class WorkerLostError(RuntimeError):
    """The worker process running the job died; the job's result is lost.

    Parameters
    ----------
    exitcode : int or None
        The process's exit code (negative: the signal that ended it).
    retry_after_s : int
        Seconds after which a new worker is expected to take the job again.
    """

    def __init__(self, exitcode: int | None, retry_after_s: int) -> None:
        self.exitcode = exitcode
        self.retry_after_s = retry_after_s
        how = f"signal {-exitcode}" if exitcode is not None and exitcode < 0 else f"{exitcode}"
        super().__init__(
            f"the worker process running this job died (exit {how}); it has been replaced, "
            f"retry in {retry_after_s} s"
        )


class JobTimeoutError(RuntimeError):
    """The job ran past its budget plus the grace period; its worker was killed.

    Parameters
    ----------
    limit_s : float
        The budget plus the grace period the job was given [s].
    retry_after_s : int
        Seconds after which the replaced worker is expected to take jobs.
    """

    def __init__(self, limit_s: float, retry_after_s: int) -> None:
        self.limit_s = limit_s
        self.retry_after_s = retry_after_s
        super().__init__(
            f"the job was still running after {limit_s:g} s (its time budget plus the grace "
            "period), so its worker process was stopped and replaced"
        )


class JobStoppedError(RuntimeError):
    """The job was stopped while it ran (:meth:`WorkerPool.stop`); its worker was killed."""

    def __init__(self) -> None:
        super().__init__("the job was stopped while it ran; its worker process was replaced")


@dataclass(frozen=True, slots=True)
class PoolStats:
    """A snapshot of the pool, for readiness and metrics.

    Attributes
    ----------
    workers : int
        Slots (jobs that run at once).
    busy : int
        Slots running a job now.
    queued : int
        Jobs waiting for a free slot.
    restarts : int
        Worker processes replaced since the pool started (lost or killed).
    ready : bool
        Whether the pool takes jobs now (see :attr:`WorkerPool.ready`).
    """

    workers: int
    busy: int
    queued: int
    restarts: int
    ready: bool


@dataclass(eq=False)
class _Job:
    """One job: the call, how long it may run once started [s], the future of its result."""

    fn: Callable[..., Any]
    args: tuple[Any, ...]
    kwargs: dict[str, Any]
    limit_s: float | None
    future: Future[Any] = field(default_factory=Future)
    #: set to stop the job: its worker is killed and replaced (:meth:`WorkerPool.stop`)
    stopped: threading.Event = field(default_factory=threading.Event)


def _context() -> multiprocessing.context.ForkServerContext | multiprocessing.context.SpawnContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("forkserver")
    return multiprocessing.get_context("spawn")


def _serve(conn: Connection, initializer: Callable[[], object] | None) -> None:
    """A worker: run ``initializer``, say ``ready``, then run each ``(fn, args, kwargs)``
    received and send back its outcome."""
    with contextlib.suppress(OSError):
        os.nice(WORKER_NICENESS)
    if initializer is not None:
        try:
            initializer()
        except BaseException as exc:  # the slot reports the worker as lost
            conn.send(f"the worker's start-up failed: {exc!r}")
            return
    conn.send("ready")
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        fn, args, kwargs = message
        try:
            outcome: tuple[bool, Any] = (True, fn(*args, **kwargs))
        except BaseException as exc:  # every failure goes back to the caller
            outcome = (False, exc)
        try:
            conn.send(outcome)
        except Exception as exc:  # a result or exception that does not pickle
            conn.send((False, RuntimeError(f"the job's outcome cannot be sent back: {exc!r}")))


class _Slot:
    """One worker process and the thread that feeds it jobs from the pool's queue."""

    def __init__(self, pool: WorkerPool, index: int) -> None:
        self._pool = pool
        self._process: multiprocessing.process.BaseProcess | None = None
        self._conn: Connection | None = None
        self.busy = False
        self.replacing = False
        self.thread = threading.Thread(
            target=self._loop, name=f"airspring-worker-{index}", daemon=True
        )
        self.thread.start()

    @property
    def alive(self) -> bool:
        """Whether the slot's process runs (or has not been started yet)."""
        process = self._process
        return process is None or not wait([process.sentinel], timeout=0)

    def _loop(self) -> None:
        """Take jobs until told to stop; nothing a job or a process does ends this loop."""
        while True:
            try:
                job = self._pool._jobs.get(timeout=_IDLE_CHECK_S)
            except queue.Empty:
                if not self.alive:  # died while idle: have a process ready for the next job
                    with contextlib.suppress(WorkerLostError):  # tried again at the next tick
                        self._replace()
                continue
            if job is None:
                self._stop()
                return
            if not job.future.set_running_or_notify_cancel():
                continue  # cancelled while queued
            self.busy = True
            try:
                self._run(job)
            except Exception as exc:  # a process that would not start, say: the job fails
                if not job.future.done():
                    job.future.set_exception(exc)
            finally:
                self.busy = False

    def _start(self) -> None:
        """A new process, once it has run the pool's initializer and said it is ready.

        Raises
        ------
        WorkerLostError
            If it dies, fails or says nothing within :data:`_START_LIMIT_S`.
        """
        context = _context()
        parent, child = context.Pipe()
        process = context.Process(target=_serve, args=(child, self._pool.initializer), daemon=True)
        process.start()
        child.close()
        said = None
        if wait([parent, process.sentinel], timeout=_START_LIMIT_S) and parent.poll():
            with contextlib.suppress(EOFError, OSError):
                said = parent.recv()
        if said != "ready":
            if not wait([process.sentinel], timeout=0):
                process.kill()
            process.join(timeout=10)
            parent.close()
            raise WorkerLostError(process.exitcode, self._pool.retry_lost_s)
        self._process, self._conn = process, parent

    def _replace(self) -> None:
        self.replacing = True
        try:
            self._stop(kill=True)
            self._pool._count_restart()
            self._start()
        finally:
            self.replacing = False

    def _stop(self, *, kill: bool = False) -> None:
        process, conn = self._process, self._conn
        self._process = self._conn = None
        if process is None or conn is None:
            return
        if kill and not wait([process.sentinel], timeout=0):
            process.kill()  # not once it has exited: its pid may be another process's now
        else:
            with contextlib.suppress(OSError):
                conn.send(None)
        process.join(timeout=10)
        if process.exitcode is None:
            process.kill()
            process.join(timeout=10)
        conn.close()

    def _run(self, job: _Job) -> None:
        """Run ``job`` in this slot's process and settle its future, whatever happens.

        A process found dead before it took the job is replaced and the job
        handed to the new one, once.
        """
        for _ in range(2):
            if self._process is None:
                self._start()
            elif not self.alive:
                self._replace()
            process, conn = self._process, self._conn
            assert process is not None and conn is not None
            try:
                conn.send((job.fn, job.args, job.kwargs))
            except OSError:  # the process died before it read the job
                self._replace()
                continue
            except Exception as exc:  # arguments that do not pickle
                job.future.set_exception(exc)
                return
            self._settle(job, process, conn)
            return
        job.future.set_exception(WorkerLostError(None, self._pool.retry_lost_s))

    def _settle(
        self, job: _Job, process: multiprocessing.process.BaseProcess, conn: Connection
    ) -> None:
        """Wait for the outcome of the job sent to ``process``, its death, its time limit,
        or its stop (checked every :data:`_STOP_CHECK_S`)."""
        ready = self._wait(job, process, conn)
        if job.stopped.is_set() and conn not in ready:
            job.future.set_exception(JobStoppedError())
            self._replace()
            return
        if conn in ready:
            try:
                ok, value = conn.recv()
            except (EOFError, OSError):
                pass  # died while answering: lost, below
            except Exception as exc:  # an outcome that does not unpickle here
                job.future.set_exception(RuntimeError(f"the job's outcome cannot be read: {exc!r}"))
                return
            else:
                if ok:
                    job.future.set_result(value)
                else:
                    job.future.set_exception(value)
                return
        retry = self._pool.retry_lost_s
        if ready:
            process.join(timeout=10)
            job.future.set_exception(WorkerLostError(process.exitcode, retry))
        else:
            assert job.limit_s is not None  # only a limited wait ends with nothing ready
            job.future.set_exception(JobTimeoutError(job.limit_s, retry))
        self._replace()

    @staticmethod
    def _wait(
        job: _Job, process: multiprocessing.process.BaseProcess, conn: Connection
    ) -> list[Any]:
        """Which of the job's answer and its process's death are ready: wait for either,
        the job's stop or its time limit (then nothing is)."""
        deadline = None if job.limit_s is None else time.monotonic() + job.limit_s
        while True:
            timeout = _STOP_CHECK_S
            if deadline is not None:
                timeout = min(timeout, deadline - time.monotonic())
            ready = wait([conn, process.sentinel], timeout=max(0.0, timeout))
            if ready or job.stopped.is_set():
                return list(ready)
            if deadline is not None and time.monotonic() >= deadline:
                return []


class WorkerPool:
    """Worker processes for CPU-bound jobs, refusing work beyond a bounded queue.

    Parameters
    ----------
    workers : int
        Processes (jobs that run at once), at least 1.
    max_queued : int
        Jobs that may wait for a free process, at least 0.
    retry_after_s : int
        What :class:`PoolFullError` tells a refused caller to wait [s].
    budget_s : float, optional
        A job's time budget when :meth:`submit` is given none [s]; None: no limit.
    grace_s : float
        How long past its budget a job may run before its worker is killed [s].
    initializer : callable, optional
        Run by each new worker before it takes a job (a module-level function):
        what it costs is not counted against any job's time limit.
    """

    #: What a caller whose worker was lost or killed is told to wait [s]: a new one starts at once.
    retry_lost_s = 1

    def __init__(
        self,
        workers: int,
        max_queued: int,
        retry_after_s: int,
        *,
        budget_s: float | None = None,
        grace_s: float = 5.0,
        initializer: Callable[[], object] | None = None,
    ) -> None:
        if workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        if max_queued < 0:
            raise ValueError(f"max_queued must be at least 0, got {max_queued}")
        self.workers = workers
        self.max_queued = max_queued
        self.retry_after_s = max(1, retry_after_s)
        self.budget_s = budget_s
        self.grace_s = grace_s
        self.initializer = initializer
        self._jobs: queue.Queue[_Job | None] = queue.Queue()
        self._lock = threading.Lock()
        self._in_flight = 0
        #: the job of each future not yet settled (to stop it)
        self._submitted: dict[Future[Any], _Job] = {}
        self._restarts = 0
        self._closed = False
        self._slots = [_Slot(self, i) for i in range(workers)]

    @property
    def capacity(self) -> int:
        """Jobs held at once: running plus queued."""
        return self.workers + self.max_queued

    @property
    def pending(self) -> int:
        """Jobs submitted and not yet finished (running or queued)."""
        with self._lock:
            return self._in_flight

    @property
    def ready(self) -> bool:
        """Whether jobs are taken now: not shut down, and no slot without a live process."""
        return not self._closed and all(s.alive and not s.replacing for s in self._slots)

    def stats(self) -> PoolStats:
        """Workers, busy ones, queued jobs, restarts and readiness, now."""
        busy = sum(s.busy for s in self._slots)
        with self._lock:
            queued, restarts = max(0, self._in_flight - busy), self._restarts
        return PoolStats(self.workers, busy, queued, restarts, self.ready)

    def submit(
        self, fn: Callable[..., R], /, *args: Any, budget_s: float | None = None, **kwargs: Any
    ) -> Future[R]:
        """Queue ``fn(*args, **kwargs)`` for a worker, or refuse at once.

        ``budget_s`` is how long the job should take [s] (the pool's ``budget_s``
        when None); past it plus ``grace_s`` its worker is killed.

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
        budget = self.budget_s if budget_s is None else budget_s
        limit = float("inf") if budget is None else budget + self.grace_s
        job = _Job(fn, args, kwargs, None if limit == float("inf") else limit)
        with self._lock:
            self._submitted[job.future] = job
        job.future.add_done_callback(self._release)  # settled or cancelled: once
        self._jobs.put(job)
        return job.future

    def stop(self, future: Future[Any]) -> None:
        """Stop the job of ``future``: cancelled if it waits, its worker killed (and
        replaced) if it runs, its future then failing with :class:`JobStoppedError`."""
        if future.cancel():
            return
        with self._lock:
            job = self._submitted.get(future)
        if job is not None:
            job.stopped.set()

    async def run(
        self,
        fn: Callable[..., R],
        /,
        *args: Any,
        budget_s: float | None = None,
        stop_on_cancel: bool = False,
        **kwargs: Any,
    ) -> R:
        """Run ``fn(*args, **kwargs)`` in a worker and await its result.

        The job's exceptions are raised here, and :class:`WorkerLostError` or
        :class:`JobTimeoutError` when its worker is lost. Cancelling the await
        stops the job with ``stop_on_cancel`` (:meth:`stop`); otherwise a job
        that has started runs on, and its place is freed when it ends.
        """
        future = self.submit(fn, *args, budget_s=budget_s, **kwargs)
        try:
            return await asyncio.wrap_future(future)  # a cancel here cancels it if queued
        except asyncio.CancelledError:
            if stop_on_cancel:
                self.stop(future)
            raise

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop accepting jobs, drop queued ones and stop the processes.

        A running job finishes first; with ``wait`` this returns once every
        process has exited.
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
        while True:
            try:
                job = self._jobs.get_nowait()
            except queue.Empty:
                break
            if job is not None:
                job.future.cancel()
        for _ in self._slots:
            self._jobs.put(None)
        if wait:
            for slot in self._slots:
                slot.thread.join()

    def _release(self, future: Future[Any]) -> None:
        with self._lock:
            self._in_flight -= 1
            self._submitted.pop(future, None)

    def _count_restart(self) -> None:
        with self._lock:
            self._restarts += 1

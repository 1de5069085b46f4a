"""The replica's runner of stored fits: it takes queued fits from the store and runs them
in the worker pool.

The store is the source of truth: a fit is ``queued`` until a replica claims
it under a lease (:func:`service.store.fits.claim_fits`), which the replica
renews while the fit runs. A fit whose worker process dies is put back in the
queue until it has been tried ``AIRSPRING_FIT_ATTEMPTS`` times, then failed
with the reason; a fit whose replica dies keeps its lease until it runs out,
and then another replica (or this one, restarted) recovers it
(:func:`~service.store.fits.recover`). Nothing accepted is lost, and no fit is
left ``running``. A fit the replica no longer holds (cancelled, or taken by another
replica after its lease lapsed) has its run stopped at the dispatcher's next pass
(within ``poll_s``, 0.5 s); one whose lease lapsed and that waits in the queue is
taken back.

:class:`Changes` wakes the requests of this replica that wait for a fit
(``Prefer: wait``, the event stream) when it changes here; fits run by other
replicas are seen by polling.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import logging
import math
import os
import socket
import time
import uuid
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
from typing import Any

from fitting import FitOptions
from service import load_case_fits
from service.errors import problem_of
from service.executors import Executor
from service.pool import PoolFullError, WorkerLostError
from service.progress import StoredProgress
from service.store.access import Store
from service.store.errors import NotFoundError, StoreUnavailableError
from service.store.fits import (
    claim_fits,
    finish_fit,
    held_fits,
    recover,
    release_fit,
    renew_leases,
    take_back,
)
from service.store.measurements import MEASUREMENT, get_measurement
from service.store.retention import purge
from service.stored_fits import answer_json, answer_load_cases_json, job_for, load_case_job
from service.watchers import Watchers

__all__ = ["Changes", "Dispatcher"]

_log = logging.getLogger("service.dispatcher")
#: How often finished rows past the retention are purged [s].
_PURGE_EVERY_S = 3600.0
#: How long a stopping dispatcher waits for its loop's pass to end [s].
_LOOP_STOP_S = 30.0


class Changes:
    """Waiters on stored fits of this replica, woken when one changes."""

    def __init__(self) -> None:
        self._waiting: dict[str, set[asyncio.Event]] = {}

    def notify(self, fit_id: str) -> None:
        """Wake everyone waiting on ``fit_id``."""
        for event in self._waiting.get(fit_id, ()):
            event.set()

    async def wait(self, fit_id: str, timeout_s: float) -> None:
        """Return when ``fit_id`` changes here, or after ``timeout_s``."""
        event = asyncio.Event()
        self._waiting.setdefault(fit_id, set()).add(event)
        try:
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(timeout_s):  # not wait_for: see Dispatcher.stop
                    await event.wait()
        finally:
            waiting = self._waiting[fit_id]
            waiting.discard(event)
            if not waiting:
                del self._waiting[fit_id]


class Dispatcher:
    """Claims queued fits and runs them on ``executor``, as many at once as it has workers.

    Parameters
    ----------
    store : Store
        The service's store.
    executor : Executor
        Where the fits run: the replica's worker pool (shared with the synchronous
        routes) or a Dask cluster (:mod:`service.executors`).
    lease_s : float
        How long a claim holds without renewal [s] (``AIRSPRING_FIT_LEASE_S``).
    attempts : int
        Starts of a fit before a lost worker fails it (``AIRSPRING_FIT_ATTEMPTS``).
    max_points : int
        Most points a stored measurement is read with.
    budget_s : float
        The time budget of a load-case fit [s] (``AIRSPRING_FIT_TIME_BUDGET_S``).
    retention_days : float, optional
        Purge finished rows older than this, once an hour (``AIRSPRING_RETENTION_DAYS``).
    poll_s : float
        How often the store is asked for queued fits when nothing wakes it [s].
    max_watchers_per_key : int
        Streams and waits on fits one API key may hold open (``AIRSPRING_MAX_WATCHERS_PER_KEY``).
    """

    def __init__(
        self,
        store: Store,
        executor: Executor,
        *,
        lease_s: float,
        attempts: int,
        max_points: int,
        budget_s: float = 10.0,
        retention_days: float | None = None,
        poll_s: float = 0.5,
        max_watchers_per_key: int = 100,
    ) -> None:
        self.store = store
        self.executor = executor
        self.lease_s = lease_s
        self.attempts = attempts
        self.max_points = max_points
        self.budget_s = budget_s
        self.poll_s = poll_s
        self.retention_days = retention_days
        self.worker = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
        self.changes = Changes()
        self.watchers = Watchers(max_watchers_per_key)
        self._wake = asyncio.Event()
        self._running: dict[str, asyncio.Task[None]] = {}
        #: the fits whose computation runs now (between their claim and their outcome)
        self._in_run: set[str] = set()
        self._loop_task: asyncio.Task[None] | None = None
        self._stopping = False
        self._url = store.engine.url.render_as_string(hide_password=False)

    def start(self) -> None:
        """Begin taking fits (in the running event loop)."""
        self._loop_task = asyncio.create_task(self._loop(), name="airspring-dispatcher")

    def wake(self) -> None:
        """Look for queued fits now (a fit was queued here)."""
        self._wake.set()

    async def stop(self, timeout_s: float) -> None:
        """Take no more fits; wait ``timeout_s`` for the running ones, then put the rest
        back in the queue for the next replica."""
        self._stopping = True
        if self._loop_task is not None:
            # Python 3.11's asyncio.wait_for drops a cancel that arrives as what it awaits
            # completes (a wake): hence asyncio.timeout in the loop, which also ends its
            # pass once stopping, and a bounded wait here
            self._loop_task.cancel()
            done, _ = await asyncio.wait([self._loop_task], timeout=_LOOP_STOP_S)
            if not done:  # a store call that does not return: stop without it
                _log.warning("the dispatcher's loop did not stop", extra={"fields": {
                    "waited_s": _LOOP_STOP_S}})  # fmt: skip
        if self._running:
            await asyncio.wait(list(self._running.values()), timeout=timeout_s)
        for fit_id, task in list(self._running.items()):
            if not task.done():
                task.cancel()
                await self._quietly(release_fit, fit_id, self.worker, counted=False)

    async def _loop(self) -> None:
        checked = renewed = 0.0
        purged = -math.inf
        while not self._stopping:
            self._wake.clear()  # before the work: a wake during it is not lost
            try:
                t = time.monotonic()
                if t - renewed > self.lease_s / 3:  # first: nothing else may delay it
                    renewed = t
                    await self.store.call(renew_leases, self.worker, list(self._running),
                                          self.lease_s)  # fmt: skip
                if t - checked > self.lease_s / 4:
                    checked = t
                    requeued, failed = await self.store.call(recover, self.attempts)
                    if requeued or failed:
                        _log.warning("recovered stored fits", extra={"fields": {
                            "requeued": requeued, "failed": failed}})  # fmt: skip
                if self.retention_days is not None and t - purged > _PURGE_EVERY_S:
                    purged = t
                    await self._purge(self.retention_days)
                self._forget_finished()
                if self._running:  # before the claim, which would count a lapsed one again
                    await self._stop_lost()
                room = await self._room()
                claimed = await self.store.call(
                    claim_fits, self.worker, room, self.lease_s, with_measurements=True
                )
                for row in claimed:
                    task = self._running.get(row["id"])
                    if task is not None and not task.done() and not task.cancelling():
                        # its lease lapsed (the store away too long) and it came back to
                        # this replica, whose task still runs it: that task's outcome holds
                        continue
                    self._running[row["id"]] = asyncio.create_task(self._run(row))
            except Exception:
                _log.exception("the dispatcher's store call failed; retrying")
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(self.poll_s):
                    await self._wake.wait()

    async def _purge(self, days: float) -> None:
        before = datetime.now(UTC) - timedelta(days=days)
        gone = await self.store.call(purge, before)
        if any(gone.values()):
            _log.info("purged rows past the retention", extra={"fields": gone})

    async def _stop_lost(self) -> None:
        """Stop the runs of fits this replica no longer holds: cancelled by a client, or
        taken by another replica after their lease lapsed (their outcome would not be
        written; the pool kills their workers). One whose lease lapsed and that waits in
        the queue is taken back, and runs on."""
        ids = list(self._running)
        kept = await self.store.call(held_fits, self.worker, ids)
        # back in the queue after a lapse while still computing here, and not yet taken by
        # another replica: take them back (not a fit its own task has just released)
        lapsed = [i for i in ids if i not in kept and i in self._in_run
                  and not self._running[i].cancelling()]  # fmt: skip
        if lapsed:
            kept |= await self.store.call(take_back, self.worker, lapsed, self.lease_s)
        for fit_id, task in list(self._running.items()):
            if fit_id not in kept and not task.done():
                _log.info("stopped a fit no longer held here", extra={"fields": {
                    "fit_id": fit_id}})  # fmt: skip
                task.cancel()

    def _forget_finished(self) -> None:
        for fit_id in [i for i, task in self._running.items() if task.done()]:
            del self._running[fit_id]

    async def _room(self) -> int:
        """Fits to claim now: the executor's free workers (none once stopping)."""
        return 0 if self._stopping else await self.executor.room(len(self._running))

    async def _run(self, row: dict[str, Any]) -> None:
        fit_id = row["id"]
        self.changes.notify(fit_id)
        try:
            await self._outcome(row)
        except Exception:
            _log.exception("a stored fit's outcome could not be written", extra={"fields": {
                "fit_id": fit_id}})  # fmt: skip
        finally:
            self.changes.notify(fit_id)
            self.wake()

    async def _job(self, row: dict[str, Any]) -> tuple[Callable[..., Any], Any, float]:
        """What to run for a stored fit: the function, its job, and its budget [s]."""
        request = row["request"]
        progress = StoredProgress(self._url, row["id"], self.worker)
        if request.get("kind") == "load_cases":
            job, budget = load_case_fits.with_budget(await self._load_case_job(row), self.budget_s)
            return answer_load_cases_json, dataclasses.replace(job, progress=progress), budget
        measurement = row.pop("measurement", None)  # read with the claim
        if measurement is None:  # deleted since the fit was made (its id then cleared)
            named = row["measurement_id"] or request.get("measurement_id") or ""
            raise NotFoundError(MEASUREMENT, named)
        options = FitOptions(**row["options"])
        fit = job_for(measurement, mass=request["mass"], stiffness=request["stiffness"],
                      options=options, max_points=self.max_points)  # fmt: skip
        return answer_json, dataclasses.replace(fit, progress=progress), options.time_budget_s

    async def _load_case_job(self, row: dict[str, Any]) -> load_case_fits.LoadCaseJob:
        """A stored load-case fit's job: its cases' arrays, or the measurements they name."""
        body = row["request"]["load_cases"]
        if all("measurement" in case for case in body["cases"]):
            return load_case_fits.job_from_body(body, self.max_points)
        owner, ids = row["owner"], [case["measurement_id"] for case in body["cases"]]
        kept = [await self.store.call(get_measurement, owner, i, content=True) for i in ids]
        return load_case_job(body, kept, self.max_points)

    async def _outcome(self, row: dict[str, Any]) -> None:
        fit_id = row["id"]
        started = time.perf_counter()
        try:
            function, job, budget = await self._job(row)
            self._in_run.add(fit_id)
            try:
                result = await self.executor.run(function, job, budget_s=budget)
            finally:
                self._in_run.discard(fit_id)
        except (PoolFullError, StoreUnavailableError):  # no room, or the store away: later
            await self._quietly(release_fit, fit_id, self.worker, counted=False)
            return
        except WorkerLostError as exc:
            if row["attempts"] < self.attempts:
                await self.store.call(release_fit, fit_id, self.worker, counted=True)
                return
            await self._finish(fit_id, error=problem_of(exc), started=started)
            return
        except Exception as exc:  # a refusal of the measurement or the fit, stored as such
            await self._finish(fit_id, error=problem_of(exc), started=started)
            return
        await self._finish(fit_id, result=result, started=started)

    async def _finish(self, fit_id: str, *, started: float, **outcome: Any) -> None:
        elapsed = time.perf_counter() - started
        args = (finish_fit, fit_id, self.worker)
        if await self.store.call(*args, elapsed_s=elapsed, **outcome):
            return
        # its lease lapsed as it ended: written if no other replica has taken it since
        if await self.store.call(take_back, self.worker, [fit_id], self.lease_s):
            await self.store.call(*args, elapsed_s=elapsed, **outcome)

    async def _quietly(self, operation: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        try:
            await self.store.call(operation, *args, **kwargs)
        except Exception:
            _log.exception("a store call failed while stopping")

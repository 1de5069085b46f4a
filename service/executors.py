"""Where stored fits run: this replica's worker pool, or a Dask distributed cluster.

``AIRSPRING_EXECUTOR=local`` (the default) runs them in the replica's own
:class:`~service.pool.WorkerPool`, shared with ``/v1/identify``;
``AIRSPRING_EXECUTOR=dask://HOST:PORT`` submits them to the scheduler of a
Dask cluster, whose workers need this package installed (the same version) and,
for the progress of a fit, the store's database within reach. Either way the
dispatcher claims no more fits than the executor has free workers
(:meth:`room`; on Dask, the threads less every task the scheduler holds, so
replicas sharing a cluster do not over-fill it), and a batch reaches Dask a
chunk at a time, never as thousands of tasks at once.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any, Protocol, TypeVar

from service.pool import JobTimeoutError, WorkerLostError, WorkerPool

__all__ = ["DaskExecutor", "Executor", "PoolExecutor", "executor_address", "open_executor"]

R = TypeVar("R")


class Executor(Protocol):
    """What the dispatcher runs stored fits on."""

    async def room(self, running: int) -> int:
        """How many more fits to start now, ``running`` being those this replica started."""
        ...

    async def run(self, fn: Callable[..., R], /, *args: Any, budget_s: float) -> R:
        """``fn(*args)`` on a worker; raises :class:`~service.pool.WorkerLostError` when its
        worker dies and :class:`~service.pool.JobTimeoutError` past budget and grace.
        Cancelling the await stops the job as far as the executor can."""
        ...

    async def close(self) -> None:
        """Let go of the workers."""
        ...


class PoolExecutor:
    """The replica's own worker pool."""

    def __init__(self, pool: WorkerPool) -> None:
        self.pool = pool

    async def room(self, running: int) -> int:
        """Free workers of the pool, less the fits started here and still running."""
        return max(0, min(self.pool.workers - running, self.pool.capacity - self.pool.pending))

    async def run(self, fn: Callable[..., R], /, *args: Any, budget_s: float) -> R:
        """In the pool (its own grace and healing); cancelled, the job is stopped."""
        return await self.pool.run(fn, *args, budget_s=budget_s, stop_on_cancel=True)

    async def close(self) -> None:
        """Nothing: the app shuts the pool down."""


def _tasks_held(dask_scheduler: Any) -> int:
    """Run on the Dask scheduler: how many tasks it holds (queued, running, or done and
    not yet released)."""
    return len(dask_scheduler.tasks)


def executor_address(setting: str) -> str | None:
    """The Dask scheduler address of an ``AIRSPRING_EXECUTOR`` value (None: ``local``).

    Raises
    ------
    ValueError
        If it is neither ``local`` nor ``dask://HOST:PORT``.
    """
    if setting == "local":
        return None
    scheme, sep, rest = setting.partition("://")
    if scheme not in ("dask", "tcp") or not sep or ":" not in rest:
        raise ValueError(f"use local or dask://HOST:PORT, got {setting!r}")
    return f"tcp://{rest}"


class DaskExecutor:
    """The workers of a Dask distributed cluster.

    Parameters
    ----------
    client : distributed.Client
        An asynchronous client of the cluster's scheduler.
    grace_s : float
        How long past its budget a fit is waited for before it is given up [s].
    """

    def __init__(self, client: Any, grace_s: float) -> None:
        self.client = client
        self.grace_s = grace_s

    async def room(self, running: int) -> int:
        """The cluster's worker threads, less the tasks its scheduler holds now (of every
        replica and client: several replicas sharing a cluster do not over-fill it)."""
        threads = int(self.client.scheduler_info().get("total_threads", 0))
        held = await self.client.run_on_scheduler(_tasks_held)
        return max(0, threads - max(int(held), running))

    async def run(self, fn: Callable[..., R], /, *args: Any, budget_s: float) -> R:
        """As a Dask task; a task whose worker died is a lost worker; cancelled, the task
        is released (Dask cannot interrupt one that runs)."""
        from distributed import KilledWorker

        future = self.client.submit(fn, *args, pure=False)
        limit = budget_s + self.grace_s
        try:
            async with asyncio.timeout(limit):  # not wait_for, which can drop a cancel
                result: R = await future
        except asyncio.CancelledError:
            # the cluster lets the task go (a running one finishes in its thread, unread)
            await future.cancel()
            raise
        except TimeoutError:
            await future.cancel()
            raise JobTimeoutError(limit, 1) from None
        except KilledWorker:
            raise WorkerLostError(None, 1) from None
        return result

    async def close(self) -> None:
        """Close the client (the cluster runs on)."""
        await self.client.close()


async def open_executor(setting: str, pool: WorkerPool, grace_s: float) -> Executor:
    """The executor ``AIRSPRING_EXECUTOR`` names, connected."""
    address = executor_address(setting)
    if address is None:
        return PoolExecutor(pool)
    from distributed import Client

    client = await Client(address, asynchronous=True, timeout=30)  # type: ignore[no-untyped-call]
    return DaskExecutor(client, grace_s)

"""The dispatcher of stored fits: it stops when asked, whatever it was doing."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator

import pytest

from service.dispatcher import Dispatcher
from service.executors import PoolExecutor
from service.pool import WorkerPool
from service.store import open_store, upgrade
from service.store.access import Store
from tests.service.stored import store_url

__all__ = ["store_url"]  # fixture


@pytest.fixture
def store(store_url: str) -> Iterator[Store]:
    """The test's store, its schema in place."""
    kept = Store(open_store(store_url))
    kept.sync(upgrade)
    yield kept
    kept.dispose()


async def _stop_as_woken(store: Store, pool: WorkerPool) -> None:
    """Start a dispatcher, let it reach its wait for work, wake it and stop it in the
    very next turn of the event loop (as a fit ending during a shutdown does)."""
    dispatcher = Dispatcher(store, PoolExecutor(pool), lease_s=30.0, attempts=2,
                            max_points=1000, poll_s=30.0)  # fmt: skip
    dispatcher.start()
    await asyncio.sleep(0.5)  # its first pass over the store is done: it waits
    dispatcher.wake()
    await asyncio.sleep(0)  # the wake is delivered, not yet seen by the loop
    stopping = asyncio.create_task(dispatcher.stop(timeout_s=1.0))
    done, _ = await asyncio.wait([stopping], timeout=10.0)  # not cancelled past it
    assert done, "the dispatcher did not stop"


def test_a_dispatcher_woken_as_it_is_stopped_stops(store: Store) -> None:
    # Python 3.11's asyncio.wait_for drops a cancel that arrives as its awaitable ends:
    # a loop waiting on it ran on, and a shutdown waited for it forever
    pool = WorkerPool(workers=1, max_queued=1, retry_after_s=1)
    try:
        for _ in range(3):
            asyncio.run(_stop_as_woken(store, pool))
    finally:
        pool.shutdown(wait=True)

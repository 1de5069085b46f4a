"""The worker pool: jobs run in processes, a full queue is refused with 503."""

from __future__ import annotations

import asyncio
import math
import os
import time
from collections.abc import Callable, Iterator

import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from model import ParameterError, SuspensionParameters
from service.app import create_app
from service.config import Settings
from service.deps import PoolDep
from service.pool import PoolFullError, WorkerPool
from tests.service.problem import assert_problem


@pytest.fixture
def pool() -> Iterator[WorkerPool]:
    p = WorkerPool(workers=1, max_queued=1, retry_after_s=3)
    yield p
    p.shutdown()


def test_job_runs_in_another_process(pool: WorkerPool) -> None:
    assert pool.submit(os.getpid).result(timeout=30) != os.getpid()


def test_run_awaits_the_result(pool: WorkerPool) -> None:
    assert asyncio.run(pool.run(math.factorial, 20)) == math.factorial(20)


def test_domain_errors_come_back_whole(pool: WorkerPool) -> None:
    with pytest.raises(ParameterError) as info:
        pool.submit(SuspensionParameters, alpha=-1.0).result(timeout=30)
    assert info.value.field == "alpha"
    assert str(info.value) == "alpha: must be positive, got -1.0"


def test_more_than_workers_plus_queue_is_refused(pool: WorkerPool) -> None:
    assert pool.capacity == 2
    first = pool.submit(time.sleep, 0.3)
    second = pool.submit(time.sleep, 0.3)
    assert pool.pending == 2
    with pytest.raises(PoolFullError) as info:
        pool.submit(time.sleep, 0.3)
    assert info.value.retry_after_s == 3
    first.result(timeout=30)
    second.result(timeout=30)
    deadline = time.monotonic() + 10
    while pool.pending and time.monotonic() < deadline:
        time.sleep(0.01)
    assert pool.pending == 0
    assert pool.submit(abs, -2).result(timeout=30) == 2


def test_shut_down_pool_refuses_jobs() -> None:
    p = WorkerPool(workers=1, max_queued=0, retry_after_s=1)
    p.shutdown()
    with pytest.raises(RuntimeError, match="shut down"):
        p.submit(abs, 1)


@pytest.mark.parametrize(("workers", "queued"), [(0, 1), (1, -1)])
def test_sizes_are_checked(workers: int, queued: int) -> None:
    with pytest.raises(ValueError):
        WorkerPool(workers=workers, max_queued=queued, retry_after_s=1)


def _app_with_a_job_route(**settings: object) -> TestClient:
    app = create_app(Settings(**settings))  # type: ignore[arg-type]
    router = APIRouter()

    @router.post("/v1/job")
    async def job(pool: PoolDep) -> dict[str, int]:
        return {"result": await pool.run(abs, -7)}

    app.include_router(router)
    return TestClient(app)


def test_lifespan_sizes_the_pool_from_the_settings() -> None:
    with _app_with_a_job_route(workers=2, max_queued_fits=3) as client:
        pool = client.app.state.pool  # type: ignore[attr-defined]
        assert (pool.workers, pool.max_queued) == (2, 3)
        assert client.post("/v1/job").json() == {"result": 7}
    assert not hasattr(client.app.state, "pool")  # type: ignore[attr-defined]


def test_full_pool_is_503_with_retry_after() -> None:
    with _app_with_a_job_route(workers=1, max_queued_fits=0, fit_time_budget_s=2.5) as client:
        busy = client.app.state.pool.submit(time.sleep, 0.5)  # type: ignore[attr-defined]
        r = client.post("/v1/job")
        assert_problem(r, 503, type="/problems/busy", title="Busy")
        assert r.headers["retry-after"] == "3"
        busy.result(timeout=30)
        deadline = time.monotonic() + 10
        while client.app.state.pool.pending and time.monotonic() < deadline:  # type: ignore[attr-defined]
            time.sleep(0.01)
        assert client.post("/v1/job").json() == {"result": 7}


def test_pool_dependency_needs_the_lifespan(make_client: Callable[..., TestClient]) -> None:
    app = create_app(Settings(workers=1))
    router = APIRouter()

    @router.get("/v1/pool")
    def uses_pool(pool: PoolDep) -> None:
        return None

    app.include_router(router)
    client = TestClient(app, raise_server_exceptions=False)  # no lifespan: no pool
    assert_problem(client.get("/v1/pool"), 500)

"""The worker pool: jobs run in processes, a full queue is refused, a lost worker is replaced."""

from __future__ import annotations

import asyncio
import math
import os
import signal
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from model import ParameterError, SuspensionParameters
from service.app import create_app
from service.config import Settings
from service.deps import PoolDep
from service.pool import (
    JobStoppedError,
    JobTimeoutError,
    PoolFullError,
    WorkerLostError,
    WorkerPool,
)
from tests.service.problem import assert_problem
from tests.service.waiting import wait_for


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


def test_a_killed_worker_fails_only_its_job_and_is_replaced(tmp_path: Path) -> None:
    p = WorkerPool(workers=1, max_queued=2, retry_after_s=3)
    try:
        first_pid = p.submit(os.getpid).result(timeout=30)
        running = p.submit(_sleep_then_pid, 30.0, str(tmp_path / "running"))
        queued = p.submit(abs, -3)
        wait_for((tmp_path / "running").exists)  # the worker has the job: it runs
        os.kill(first_pid, signal.SIGKILL)
        with pytest.raises(WorkerLostError) as info:
            running.result(timeout=30)
        assert info.value.exitcode == -signal.SIGKILL
        assert "signal 9" in str(info.value)
        assert queued.result(timeout=30) == 3, "a queued job runs on the new worker"
        assert p.submit(os.getpid).result(timeout=30) != first_pid
        assert p.stats().restarts == 1 and p.ready
    finally:
        p.shutdown()


def test_a_worker_killed_while_idle_is_replaced_before_the_next_job() -> None:
    p = WorkerPool(workers=1, max_queued=0, retry_after_s=3)
    try:
        first_pid = p.submit(os.getpid).result(timeout=30)
        os.kill(first_pid, signal.SIGKILL)
        wait_for(lambda: p.stats().restarts == 1 and p.ready)
        assert p.submit(os.getpid).result(timeout=30) not in (first_pid, os.getpid())
    finally:
        p.shutdown()


def test_a_job_past_its_budget_and_grace_is_killed() -> None:
    p = WorkerPool(workers=1, max_queued=1, retry_after_s=3, budget_s=30.0, grace_s=0.3)
    try:
        stalled = p.submit(time.sleep, 60, budget_s=0.2)
        started = time.monotonic()
        with pytest.raises(JobTimeoutError, match=r"after 0\.5 s"):
            stalled.result(timeout=30)
        assert time.monotonic() - started < 5
        assert p.submit(abs, -4).result(timeout=30) == 4
        assert p.stats().restarts == 1
    finally:
        p.shutdown()


def test_a_stopped_job_has_its_worker_replaced_and_a_queued_one_never_runs(
    tmp_path: Path,
) -> None:
    p = WorkerPool(workers=1, max_queued=2, retry_after_s=3)
    try:
        running = p.submit(_sleep_then_pid, 30.0, str(tmp_path / "running"))
        waiting = p.submit(_sleep_then_pid, 0.0, str(tmp_path / "waiting"))
        after = p.submit(abs, -5)
        wait_for((tmp_path / "running").exists)
        p.stop(waiting)
        stopped_at = time.monotonic()
        p.stop(running)
        with pytest.raises(JobStoppedError):
            running.result(timeout=30)
        assert time.monotonic() - stopped_at < 5  # not the 30 s of its sleep
        assert waiting.cancelled()
        assert after.result(timeout=30) == 5
        assert not (tmp_path / "waiting").exists()
        assert p.stats().restarts == 1 and p.pending == 0
    finally:
        p.shutdown()


def test_a_cancelled_await_stops_its_job_only_when_asked(tmp_path: Path) -> None:
    p = WorkerPool(workers=2, max_queued=0, retry_after_s=3)

    async def cancel_after_start(stop: bool, name: str) -> None:
        task = asyncio.ensure_future(
            p.run(_sleep_then_pid, 2.0, str(tmp_path / name), stop_on_cancel=stop)
        )
        while not (tmp_path / name).exists():
            await asyncio.sleep(0.01)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task

    try:
        asyncio.run(cancel_after_start(True, "stopped"))
        wait_for(lambda: p.pending == 0, 2.0)  # its worker killed at once
        asyncio.run(cancel_after_start(False, "kept"))
        assert p.pending == 1  # runs on to its end
        wait_for(lambda: p.pending == 0, 10.0)
        assert p.stats().restarts == 1
    finally:
        p.shutdown()


def test_other_workers_keep_their_jobs_when_one_dies(tmp_path: Path) -> None:
    p = WorkerPool(workers=2, max_queued=0, retry_after_s=3)
    try:
        slow = p.submit(_sleep_then_pid, 1.0, str(tmp_path / "slow"))
        victim = p.submit(_sleep_then_pid, 30.0, str(tmp_path / "victim"))
        wait_for(lambda: (tmp_path / "victim").exists() and (tmp_path / "slow").exists())
        os.kill(int((tmp_path / "victim").read_text()), signal.SIGKILL)
        with pytest.raises(WorkerLostError):
            victim.result(timeout=30)
        assert slow.result(timeout=30) == int((tmp_path / "slow").read_text())
    finally:
        p.shutdown()


def _sleep_then_pid(seconds: float, pid_file: str | None = None) -> int:
    """Sleep in a worker; write its pid to ``pid_file`` first, return it at the end."""
    if pid_file is not None:
        Path(pid_file + ".tmp").write_text(str(os.getpid()))
        Path(pid_file + ".tmp").rename(pid_file)
    time.sleep(seconds)
    return os.getpid()


def _app_with_a_sleep_route(**settings: object) -> TestClient:
    app = create_app(Settings(**settings))  # type: ignore[arg-type]
    router = APIRouter()

    @router.post("/v1/sleep")
    async def sleep(
        pool: PoolDep, seconds: float, budget_s: float = 10.0, pid_file: str | None = None
    ) -> dict[str, int]:
        return {"pid": await pool.run(_sleep_then_pid, seconds, pid_file, budget_s=budget_s)}

    app.include_router(router)
    return TestClient(app)


def test_a_lost_worker_is_a_503_of_its_own_and_the_next_request_succeeds(
    tmp_path: Path,
) -> None:
    with _app_with_a_sleep_route(workers=1, max_queued_fits=1) as client:
        pid = client.post("/v1/sleep", params={"seconds": 0}).json()["pid"]
        assert client.get("/readyz").json()["status"] == "ready"
        started = tmp_path / "started"
        with ThreadPoolExecutor(1) as threads:
            query = {"seconds": 30, "pid_file": str(started)}
            answer = threads.submit(client.post, "/v1/sleep", params=query)
            wait_for(lambda: started.exists() and client.get("/readyz").json()["busy"] == 1)
            os.kill(pid, signal.SIGKILL)
            lost = answer.result(timeout=30)
        assert_problem(lost, 503, type="/problems/worker-lost", title="Worker lost")
        assert lost.headers["retry-after"] == "1"
        assert client.post("/v1/sleep", params={"seconds": 0}).json()["pid"] != pid
        ready = client.get("/readyz").json()
        assert ready["status"] == "ready" and ready["restarts"] == 1


def test_a_fit_past_its_budget_and_grace_is_a_503_that_says_so() -> None:
    with _app_with_a_sleep_route(workers=1, fit_grace_s=0.2) as client:
        r = client.post("/v1/sleep", params={"seconds": 30, "budget_s": 0.1})
        assert_problem(r, 503, type="/problems/fit-timeout", title="Fit timeout")
        assert "stopped and replaced" in r.json()["detail"]
        assert client.post("/v1/sleep", params={"seconds": 0}).status_code == 200


def test_readiness_is_503_once_the_pool_is_shut_down() -> None:
    with _app_with_a_sleep_route(workers=1) as client:
        assert client.get("/readyz").status_code == 200
        client.app.state.pool.shutdown()  # type: ignore[attr-defined]
        r = client.get("/readyz")
        assert r.status_code == 503 and r.json()["status"] == "not ready"


class _UnpicklableError(Exception):
    """An exception whose constructor does not round-trip through pickle."""

    def __init__(self, a: int, b: int) -> None:
        super().__init__(f"{a} and {b}")


def _raise_unpicklable() -> None:
    raise _UnpicklableError(1, 2)


def _fail_to_start() -> None:
    raise RuntimeError("no kernels today")


def test_an_outcome_that_does_not_unpickle_fails_its_job_not_the_pool(pool: WorkerPool) -> None:
    with pytest.raises(RuntimeError, match="cannot be read"):
        pool.submit(_raise_unpicklable).result(timeout=30)
    assert pool.submit(abs, -5).result(timeout=30) == 5, "the slot goes on"


def test_a_worker_that_cannot_start_is_a_lost_worker_and_the_slot_goes_on() -> None:
    p = WorkerPool(workers=1, max_queued=1, retry_after_s=3, initializer=_fail_to_start)
    try:
        with pytest.raises(WorkerLostError):
            p.submit(abs, -1).result(timeout=60)
        with pytest.raises(WorkerLostError):
            p.submit(abs, -1).result(timeout=60)
        assert p.pending == 0
    finally:
        p.shutdown()


def test_the_initializer_runs_before_the_first_job_off_its_time_limit() -> None:
    p = WorkerPool(workers=1, max_queued=0, retry_after_s=3, grace_s=0.2, initializer=_slow_start)
    try:
        assert p.submit(abs, -6, budget_s=0.1).result(timeout=60) == 6
    finally:
        p.shutdown()


def _slow_start() -> None:
    time.sleep(1.0)  # longer than the job's budget plus grace

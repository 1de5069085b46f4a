"""Stored fits on a Dask distributed cluster (a real ``LocalCluster`` of worker processes)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from distributed import LocalCluster
from fastapi.testclient import TestClient

from service.config import Settings
from service.executors import executor_address
from tests.service.stored import MASS, QUICK, STIFFNESS, slow_measurement, upload_example


@pytest.fixture(scope="module")
def cluster() -> Iterator[LocalCluster]:
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as running:
        yield running


def test_a_stored_fit_runs_on_the_dask_cluster(
    cluster: LocalCluster, make_client: Callable[..., TestClient]
) -> None:
    address = cluster.scheduler_address.removeprefix("tcp://")
    client = make_client(executor=f"dask://{address}", max_queued_fits=4)
    measurement = upload_example(client).json()["id"]
    body: dict[str, Any] = {"measurement_id": measurement, "mass": MASS, "stiffness": STIFFNESS,
                            "options": QUICK}  # fmt: skip
    fits = [client.post("/v1/fits", json=body | {"labels": {"n": str(i)}},
                        headers={"Prefer": "wait=120"}).json() for i in range(3)]  # fmt: skip
    assert [f["status"] for f in fits] == ["succeeded"] * 3, fits
    assert "answer_json" in cluster.scheduler.task_prefixes  # type: ignore[attr-defined]


def test_a_dask_worker_writes_the_progress_of_a_longer_fit(
    cluster: LocalCluster, make_client: Callable[..., TestClient]
) -> None:
    address = cluster.scheduler_address.removeprefix("tcp://")
    client = make_client(executor=f"dask://{address}", max_upload_bytes=10 * 1024 * 1024,
                         max_points=400_000)  # fmt: skip
    files = {"file": ("big.csv", slow_measurement(), "text/csv")}
    form = {"mass": str(MASS), "stiffness": str(STIFFNESS)}
    fit = client.post("/v1/fits", files=files, data=form, headers={"Prefer": "wait=120"}).json()
    assert fit["status"] == "succeeded", fit
    assert fit["progress"]["stage"] == "diagnosis"


@pytest.mark.parametrize("setting", ["dask:/h:1", "http://h:1", "dask://nohost", "remote"])
def test_an_executor_that_is_neither_local_nor_dask_is_refused(setting: str) -> None:
    with pytest.raises(ValueError, match="local or dask://HOST:PORT"):
        executor_address(setting)
    with pytest.raises(ValueError, match="executor"):
        Settings(executor=setting)

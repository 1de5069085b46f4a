"""Helpers of the tests of the stored resources: a client on each backend, waiting."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from model import SuspensionParameters, transmissibility
from tests.service.databases import BACKENDS, fresh_database

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "measurement.csv"
MASS, STIFFNESS = 9600.0, 1.2e6
#: Fast options: Wald intervals, few starts.
QUICK = {"intervals": "wald", "max_starts": 32}


@pytest.fixture(params=BACKENDS)
def store_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """An empty store of each backend."""
    with fresh_database(request.param, tmp_path) as url:
        yield url


@pytest.fixture
def stored_client(
    store_url: str, make_client: Callable[..., TestClient]
) -> Callable[..., TestClient]:
    """Clients of apps on the test's store (settings overridable); they stop before the
    store is removed."""

    def make(**overrides: Any) -> TestClient:
        return make_client(**{"database_url": store_url, "workers": 1, "max_queued_fits": 4,
                              **overrides})  # fmt: skip

    return make


def upload_example(client: TestClient, **data: Any) -> Any:
    """POST examples/measurement.csv to /v1/measurements."""
    files = {"file": ("measurement.csv", EXAMPLE.read_bytes(), "text/csv")}
    return client.post("/v1/measurements", files=files, data=data)


def wait_final(client: TestClient, location: str, timeout_s: float = 60.0) -> dict[str, Any]:
    """The stored fit at ``location`` once it is final."""
    deadline = time.monotonic() + timeout_s
    while True:
        body: dict[str, Any] = client.get(location).json()
        if body["status"] in ("succeeded", "failed", "cancelled"):
            return body
        assert time.monotonic() < deadline, body
        time.sleep(0.05)


def slow_measurement(points: int = 400_000) -> bytes:
    """A magnitude-only CSV of ``points`` points with 1 % noise: 400 000 take about 2 s to
    read and 0.5 s to fit here, its stages 0.47 s apart (past ``QUIET_S``); 100 000 about
    0.6 s to read and 0.16 s to fit."""
    f = np.geomspace(0.05, 20, points)
    h = transmissibility(SuspensionParameters(mass=MASS, stiffness=STIFFNESS), f)
    rng = np.random.default_rng(3)
    mag = np.abs(h) * np.exp(0.01 * rng.standard_normal(points))
    rows = "\n".join(f"{a:.8g},{b:.8g}" for a, b in zip(f, mag, strict=True))
    return f"frequency_hz,magnitude\n{rows}\n".encode()

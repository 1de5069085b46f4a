"""Stored fits across real servers: two replicas on one PostgreSQL, and the event stream
read by a real HTTP client."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import httpx
import pytest
from sqlalchemy import create_engine, select

from service.store.tables import fits
from tests.service.databases import fresh_database
from tests.service.server import SERVER_KEY, running_server
from tests.service.stored import EXAMPLE, MASS, STIFFNESS

QUICKEST = {"intervals": "wald", "max_starts": 8, "diagnose": False}
HEADERS = {"Authorization": f"Bearer {SERVER_KEY}"}


@pytest.fixture
def postgres_url(tmp_path: Path) -> Iterator[str]:
    with fresh_database("postgresql", tmp_path) as url:
        yield url


def _measurement(url: str) -> str:
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    answer = httpx.post(f"{url}/v1/measurements", files=files, headers=HEADERS, timeout=30)
    assert answer.status_code == 201, answer.text
    measurement_id: str = answer.json()["id"]
    return measurement_id


def test_two_replicas_on_one_postgresql_run_each_of_100_fits_once(
    postgres_url: str, tmp_path: Path
) -> None:
    settings = {"AIRSPRING_DATABASE_URL": postgres_url, "AIRSPRING_MAX_UPLOAD_BYTES": "1048576"}
    with ExitStack() as stack:
        replicas = [
            stack.enter_context(running_server(tmp_path / f"replica-{i}.log", settings))
            for i in range(2)
        ]
        measurement = _measurement(replicas[0].url)
        body = {"measurement_id": measurement, "mass": MASS, "stiffness": STIFFNESS,
                "options": QUICKEST}  # fmt: skip
        locations = []
        for i in range(100):
            url = replicas[i % 2].url
            answer = httpx.post(f"{url}/v1/fits", json=body, headers=HEADERS, timeout=30)
            assert answer.status_code == 202, answer.text
            locations.append(answer.headers["location"])
        deadline = time.monotonic() + 300
        with httpx.Client(base_url=replicas[1].url, headers=HEADERS, timeout=30) as client:
            for location in locations:
                while (status := client.get(location).json()["status"]) in ("queued", "running"):
                    assert time.monotonic() < deadline
                    time.sleep(0.05)
                assert status == "succeeded"
    engine = create_engine(postgres_url)
    with engine.connect() as connection:
        rows = connection.execute(select(fits.c.attempts, fits.c.worker)).all()
    engine.dispose()
    assert len(rows) == 100
    assert {attempts for attempts, _ in rows} == {1}
    assert len({worker for _, worker in rows}) == 2  # both replicas ran fits


def test_the_event_stream_is_read_by_a_real_client_until_the_fit_is_done(
    tmp_path: Path,
) -> None:
    with running_server(tmp_path / "server.log", {"AIRSPRING_MAX_UPLOAD_BYTES": "1048576"}) as s:
        measurement = _measurement(s.url)
        body = {"measurement_id": measurement, "mass": MASS, "stiffness": STIFFNESS}
        answer = httpx.post(f"{s.url}/v1/fits", json=body, headers=HEADERS, timeout=30)
        location = answer.headers["location"]
        events = []
        with httpx.stream("GET", f"{s.url}{location}/events", headers=HEADERS, timeout=60) as r:
            assert r.status_code == 200
            assert r.headers["content-type"].startswith("text/event-stream")
            for line in r.iter_lines():
                if line.startswith("data: "):
                    events.append(json.loads(line.removeprefix("data: ")))
        assert events[-1]["status"] == "succeeded"
        assert [e["status"] for e in events].count("succeeded") == 1
        unauthorised = httpx.get(f"{s.url}{location}/events", timeout=30)
        assert unauthorised.status_code == 401

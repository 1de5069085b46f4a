"""Event streams and Prefer: wait, counted per API key (service.watchers)."""

from __future__ import annotations

import time
from pathlib import Path

import httpx
import pytest

from service.watchers import Watchers, WatchersPerKeyError
from tests.service.server import SERVER_KEY, running_server
from tests.service.stored import EXAMPLE, MASS, STIFFNESS

HEADERS = {"Authorization": f"Bearer {SERVER_KEY}"}


def test_each_key_has_its_own_share_and_a_release_counts_once() -> None:
    watchers = Watchers(2)
    first, _ = watchers.acquire("a"), watchers.acquire("a")
    with pytest.raises(WatchersPerKeyError, match="AIRSPRING_MAX_WATCHERS_PER_KEY"):
        watchers.acquire("a")
    with watchers.held("b"):  # another key is not affected
        assert watchers.open("b") == 1
    first()
    first()  # a second call gives nothing back twice
    assert watchers.open("a") == 1
    watchers.acquire("a")
    assert watchers.open("a") == 2 and watchers.open("b") == 0


def test_a_key_past_its_share_of_streams_gets_429_before_anything_is_stored(
    tmp_path: Path,
) -> None:
    settings = {"AIRSPRING_RUN_FITS": "false", "AIRSPRING_MAX_WATCHERS_PER_KEY": "1",
                "AIRSPRING_MAX_UPLOAD_BYTES": "1048576"}  # fmt: skip
    with (
        running_server(tmp_path / "server.log", settings) as s,
        httpx.Client(base_url=s.url, headers=HEADERS, timeout=30) as client,
    ):
        files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
        measurement = client.post("/v1/measurements", files=files).json()["id"]
        body = {"measurement_id": measurement, "mass": MASS, "stiffness": STIFFNESS}
        location = client.post("/v1/fits", json=body).headers["location"]
        with client.stream("GET", f"{location}/events") as stream:
            assert stream.status_code == 200
            lines = stream.iter_lines()  # kept: an iterator dropped closes the stream
            assert next(lines).startswith("id: 1")  # the fit stays queued
            second = client.get(f"{location}/events")
            assert second.status_code == 429 and second.headers["retry-after"] == "5"
            assert second.json()["type"].endswith("/problems/too-many-watchers")
            waited = client.post("/v1/fits", json=body, headers={"Prefer": "wait=5"})
            assert waited.status_code == 429
            assert client.get("/v1/fits").json()["items"].__len__() == 1  # nothing queued
            assert client.post("/v1/fits", json=body).status_code == 202  # no wait: no watcher
        deadline = time.monotonic() + 10  # the closed stream gives its place back
        while (answer := client.post("/v1/fits", json=body, headers={"Prefer": "wait=0.1"}))\
                .status_code == 429:  # fmt: skip
            assert time.monotonic() < deadline
            time.sleep(0.1)
        assert answer.status_code == 202 and answer.headers["preference-applied"] == "wait=0.1"

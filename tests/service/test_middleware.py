"""Request IDs, the JSON access log and the body size limit."""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.config import Settings
from tests.service.problem import assert_problem


class _Records(logging.Handler):
    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(self.format(record))


@pytest.fixture
def access_log() -> Iterator[_Records]:
    from service.logs import JsonFormatter

    handler = _Records()
    handler.setFormatter(JsonFormatter())
    logger = logging.getLogger("service.access")
    logger.addHandler(handler)
    yield handler
    logger.removeHandler(handler)


def test_request_id_is_echoed(client: TestClient) -> None:
    r = client.get("/healthz", headers={"X-Request-ID": "abc-123.x_y:z"})
    assert r.headers["x-request-id"] == "abc-123.x_y:z"


@pytest.mark.parametrize("given", [None, "", "has space", "x" * 129, "na\xefve".encode("latin-1")])
def test_request_id_is_generated_when_missing_or_unusable(
    client: TestClient, given: str | bytes | None
) -> None:
    headers = {"X-Request-ID": given} if given is not None else {}
    rid = client.get("/healthz", headers=headers).headers["x-request-id"]
    assert len(rid) == 32 and int(rid, 16) >= 0
    assert rid != client.get("/healthz", headers=headers).headers["x-request-id"]


def test_error_answers_carry_the_request_id_too(client: TestClient) -> None:
    assert client.get("/missing", headers={"X-Request-ID": "r-404"}).headers["x-request-id"] == (
        "r-404"
    )
    r = client.post("/v1/predict", json={"mass": -1}, headers={"X-Request-ID": "r-422"})
    assert r.headers["x-request-id"] == "r-422"


def test_one_json_line_per_request_without_keys(
    keyed_client: TestClient, access_log: _Records
) -> None:
    keyed_client.post(
        "/v1/predict?token=key-one",
        json={"grid": {"points": 3}},
        headers={"Authorization": "Bearer key-one", "X-Request-ID": "log-test"},
    )
    assert len(access_log.lines) == 1
    line = access_log.lines[0]
    entry = json.loads(line)
    assert entry["message"] == "request"
    assert entry["method"] == "POST"
    assert entry["path"] == "/v1/predict"
    assert entry["status"] == 200
    assert entry["request_id"] == "log-test"
    assert isinstance(entry["duration_ms"], float) and entry["duration_ms"] >= 0
    assert "key-one" not in line


def test_refused_requests_are_logged_with_their_status(
    keyed_client: TestClient, access_log: _Records
) -> None:
    keyed_client.get("/v1/model", headers={"Authorization": "Bearer not-a-key"})
    entry = json.loads(access_log.lines[-1])
    assert entry["status"] == 401
    assert "not-a-key" not in access_log.lines[-1]


def test_body_with_content_length_over_the_limit_is_413(
    make_client: Callable[..., TestClient],
) -> None:
    client = make_client(max_upload_bytes=1000)
    body = b'{"frequency_hz": [' + b"1.0," * 400 + b"1.0]}"
    r = client.post(
        "/v1/predict",
        content=body,
        headers={"Content-Type": "application/json", "X-Request-ID": "big"},
    )
    assert_problem(r, 413, title="Content Too Large", max_bytes=1000)
    assert r.headers["x-request-id"] == "big"
    small = client.post("/v1/predict", json={"grid": {"points": 3}})
    assert small.status_code == 200


def test_chunked_body_over_the_limit_is_413(make_client: Callable[..., TestClient]) -> None:
    client = make_client(max_upload_bytes=1000)

    def chunks() -> Iterator[bytes]:
        yield b'{"frequency_hz": ['
        for _ in range(100):
            yield b"1.0, 1.0, 1.0, 1.0,"
        yield b"1.0]}"

    r = client.post("/v1/predict", content=chunks(), headers={"Content-Type": "application/json"})
    assert_problem(r, 413, max_bytes=1000)


def test_default_limit_is_five_mebibytes(client: TestClient) -> None:
    body = b" " * (5 * 1024 * 1024 + 1)
    r = client.post("/v1/predict", content=body, headers={"Content-Type": "application/json"})
    assert_problem(r, 413, max_bytes=5 * 1024 * 1024)


def test_limit_follows_the_settings_of_the_app() -> None:
    app = create_app(Settings(max_upload_bytes=10, workers=1))
    with TestClient(app) as client:
        r = client.post("/v1/predict", json={"mass": 9600.0, "stiffness": 1.2e6})
    assert_problem(r, 413, max_bytes=10)


def _scope(headers: list[tuple[bytes, bytes]]) -> dict[str, Any]:
    return {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": "POST",
        "scheme": "http",
        "path": "/v1/predict",
        "raw_path": b"/v1/predict",
        "root_path": "",
        "query_string": b"",
        "headers": headers,
        "server": ("testserver", 80),
        "client": ("testclient", 50000),
    }


def test_streamed_body_is_refused_before_it_has_all_been_read() -> None:
    """A chunked upload stops being read once it passes the limit."""
    app = create_app(Settings(max_upload_bytes=2500, workers=1))
    chunk = b" " * 1000
    total = 50
    served = 0
    sent: list[dict[str, Any]] = []

    async def receive() -> dict[str, Any]:
        nonlocal served
        served += 1
        return {"type": "http.request", "body": chunk, "more_body": served < total}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    asyncio.run(app(_scope([(b"content-type", b"application/json")]), receive, send))
    start = next(m for m in sent if m["type"] == "http.response.start")
    assert start["status"] == 413
    assert (b"content-type", b"application/problem+json") in start["headers"]
    assert served == 3


def test_declared_length_is_refused_without_reading_the_body() -> None:
    app = create_app(Settings(max_upload_bytes=2500, workers=1))
    served = 0
    sent: list[dict[str, Any]] = []

    async def receive() -> dict[str, Any]:
        nonlocal served
        served += 1
        return {"type": "http.request", "body": b" " * 10_000, "more_body": False}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    headers = [(b"content-type", b"application/json"), (b"content-length", b"10000")]
    asyncio.run(app(_scope(headers), receive, send))
    assert sent[0]["status"] == 413
    assert served == 0

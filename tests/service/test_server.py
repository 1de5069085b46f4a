"""The real server: `airspring serve` in a subprocess, spoken to over a socket."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx

from tests.service.server import SERVER_MAX_UPLOAD, Server

ROOT = Path(__file__).resolve().parents[2]


def test_health_is_open(server: Server) -> None:
    r = httpx.get(f"{server.url}/healthz", timeout=10)
    assert r.status_code == 200 and r.json()["status"] == "ok"


def test_predict_over_a_socket(server: Server) -> None:
    r = httpx.post(
        f"{server.url}/v1/predict",
        json={"parameters": {"alpha": 0.6}, "grid": {"points": 25}},
        headers={**server.headers(), "X-Request-ID": "socket-1"},
        timeout=30,
    )
    assert r.status_code == 200
    assert r.headers["x-request-id"] == "socket-1"
    assert len(r.json()["magnitude"]) == 25
    assert r.json()["derived"]["peak_transmissibility"] > 5


def test_key_is_needed_over_a_socket(server: Server) -> None:
    r = httpx.post(f"{server.url}/v1/predict", json={}, timeout=10)
    assert r.status_code == 401
    assert r.headers["content-type"] == "application/problem+json"


def test_chunked_upload_over_the_limit_is_413(server: Server) -> None:
    def chunks() -> Iterator[bytes]:
        for _ in range(3 * SERVER_MAX_UPLOAD // 1024):
            yield b" " * 1024

    r = httpx.post(
        f"{server.url}/v1/predict",
        content=chunks(),
        headers={**server.headers(), "Content-Type": "application/json"},
        timeout=30,
    )
    assert r.status_code == 413
    assert r.json()["max_bytes"] == SERVER_MAX_UPLOAD


def test_access_log_is_json_without_the_key(server: Server) -> None:
    httpx.get(f"{server.url}/v1/model", headers=server.headers(), timeout=10)
    text = server.log.read_text()
    assert '"path": "/v1/model"' in text
    assert server.key not in text


def test_docker_healthcheck_command_works(server: Server) -> None:
    dockerfile = (ROOT / "Dockerfile").read_text()
    match = re.search(r'CMD \["python", "-c", "(.+)"\]', dockerfile.split("HEALTHCHECK", 1)[1])
    assert match
    code = match.group(1).replace("127.0.0.1:8000", f"127.0.0.1:{server.port}")
    done = subprocess.run([sys.executable, "-c", code], timeout=30, check=False)
    assert done.returncode == 0

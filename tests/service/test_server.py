"""The real server: `airspring serve` in a subprocess, spoken to over a socket."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from tests.service.server import (
    SERVER_MAX_UPLOAD,
    Server,
    airspring_command,
    free_port,
    running_server,
)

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
    # The line is written as the response ends, so it may land just after the client has it.
    deadline = time.monotonic() + 5

    def model_lines(text: str) -> list[dict[str, object]]:
        lines = [json.loads(line) for line in text.splitlines() if line.startswith("{")]
        return [entry for entry in lines if entry.get("path") == "/v1/model"]

    while not model_lines(text := server.log.read_text()):
        assert time.monotonic() < deadline, text[-2000:]
        time.sleep(0.05)
    (entry,) = model_lines(text)
    assert entry["logger"] == "service.access" and entry["status"] == 200
    assert server.key not in text


def test_docker_healthcheck_command_works(server: Server) -> None:
    dockerfile = (ROOT / "Dockerfile").read_text()
    match = re.search(r'CMD \["python", "-c", "(.+)"\]', dockerfile.split("HEALTHCHECK", 1)[1])
    assert match
    code = match.group(1)
    env = {**os.environ, "AIRSPRING_PORT": str(server.port)}
    done = subprocess.run([sys.executable, "-c", code], timeout=30, check=False, env=env)
    assert done.returncode == 0
    env["AIRSPRING_PORT"] = str(free_port())
    nobody = subprocess.run(
        [sys.executable, "-c", code], timeout=30, check=False, env=env, capture_output=True
    )
    assert nobody.returncode != 0, "the health check fails where nothing listens"


def _descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found: set[int] = set()
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_stopping_the_server_stops_its_workers(tmp_path: Path) -> None:
    with running_server(tmp_path / "server.log", {"AIRSPRING_WORKERS": "2"}) as server:
        r = httpx.post(
            f"{server.url}/v1/identify/upload",
            files={"file": ("m.csv", (ROOT / "examples" / "measurement.csv").read_bytes())},
            data={"mass": "9600", "stiffness": "1.2e6"},
            headers=server.headers(),
            timeout=60,
        )
        assert r.status_code == 200
        workers = _descendants(server.pid)
        assert workers  # the forkserver and at least one worker
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(Path(f"/proc/{p}").exists() for p in workers):
        time.sleep(0.1)
    left = [p for p in workers if Path(f"/proc/{p}").exists()]
    assert not left, f"processes left running after SIGTERM: {left}"


def _workers_of(server_pid: int) -> set[int]:
    """The worker processes of a server: the children of its forkserver (itself a child)."""
    children = _descendants(server_pid)
    return {pid for pid in children if _parent(pid) in children}


def _parent(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except OSError:
        return None


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_killing_the_worker_of_a_fit_is_a_503_and_the_service_heals(tmp_path: Path) -> None:
    """SIGKILL the worker mid-identification: a 503 worker-lost, then fits succeed again."""
    big = subprocess.run(
        [*airspring_command(), "example", "--points", "400000"],
        capture_output=True,
        check=True,
    ).stdout
    settings = {"AIRSPRING_MAX_UPLOAD_BYTES": str(16 * 1024 * 1024),
                "AIRSPRING_MAX_POINTS": "400000"}  # fmt: skip
    with running_server(tmp_path / "server.log", settings) as server:

        def identify(data: bytes) -> httpx.Response:
            return httpx.post(
                f"{server.url}/v1/identify/upload",
                files={"file": ("m.csv", data)},
                data={"mass": "9600", "stiffness": "1.2e6"},
                headers=server.headers(),
                timeout=120,
            )

        small = (ROOT / "examples" / "measurement.csv").read_bytes()
        assert identify(small).status_code == 200  # a warm worker reads the next job at once
        with ThreadPoolExecutor(1) as threads:
            answer = threads.submit(identify, big)
            deadline = time.monotonic() + 30
            while httpx.get(f"{server.url}/readyz").json()["busy"] == 0:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            time.sleep(0.5)  # into reading and fitting (about 6 s), past the hand-over of the job
            for pid in _workers_of(server.pid):
                os.kill(pid, signal.SIGKILL)
            lost = answer.result(timeout=120)
        assert lost.status_code == 503, lost.text[:300]
        assert lost.json()["type"] == "/problems/worker-lost"
        assert lost.headers["retry-after"] == "1"
        assert identify(small).status_code == 200
        ready = httpx.get(f"{server.url}/readyz")
        assert ready.status_code == 200 and ready.json()["restarts"] == 1


def test_behind_a_proxy_under_a_prefix_the_page_calls_the_api_under_it(tmp_path: Path) -> None:
    """The proxy strips /airspring; the page and the docs must still name it."""
    settings = {"AIRSPRING_ROOT_PATH": "/airspring/", "AIRSPRING_API_KEYS": ""}
    with running_server(tmp_path / "server.log", settings) as running:
        page = httpx.get(f"{running.url}/", timeout=10)
        assert '<base href="/airspring/">' in page.text
        assert httpx.get(f"{running.url}/static/app.js", timeout=10).status_code == 200
        schema = httpx.get(f"{running.url}/openapi.json", timeout=10).json()
        assert schema["servers"] == [{"url": "/airspring"}]
        assert httpx.post(f"{running.url}/v1/predict", json={}, timeout=10).status_code == 200

"""Slow and stalled clients against a real server, over real sockets."""

from __future__ import annotations

import json
import socket
import statistics
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.service.server import SERVER_KEY, Server, running_server

ROOT = Path(__file__).resolve().parents[2]
STALLED_UPLOAD = (
    b"POST /v1/identify/upload HTTP/1.1\r\nHost: test\r\n"
    b"Authorization: Bearer " + SERVER_KEY.encode() + b"\r\n"
    b"Content-Type: multipart/form-data; boundary=xyz\r\nContent-Length: 60000\r\n\r\n"
    b"--xyz\r\n"
)


def _connect(server: Server, timeout: float = 15.0) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", server.port))
    s.settimeout(timeout)
    return s


def _until_closed(s: socket.socket) -> tuple[bytes, float]:
    """Everything the server sends until it closes the connection, and how long that took."""
    t0, out = time.monotonic(), b""
    while chunk := s.recv(65536):
        out += chunk
    return out, time.monotonic() - t0


def _problem(response: bytes) -> tuple[int, dict[str, str], dict[str, object]]:
    head, _, body = response.partition(b"\r\n\r\n")
    status_line, *header_lines = head.decode().split("\r\n")
    headers = dict(line.lower().split(": ", 1) for line in header_lines)
    return int(status_line.split()[1]), headers, json.loads(body)


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    settings = {
        "AIRSPRING_HEADER_TIMEOUT_S": "2",
        "AIRSPRING_BODY_TIMEOUT_S": "3",
        "AIRSPRING_MAX_CONNECTIONS": "4",
    }
    with running_server(tmp_path_factory.mktemp("guarded") / "server.log", settings) as s:
        yield s


def test_stalled_headers_get_408_and_the_connection_is_closed(guarded: Server) -> None:
    with _connect(guarded) as s:
        s.sendall(b"POST /v1/identify/upload HTTP/1.1\r\nHost: test\r\n")
        response, took = _until_closed(s)
    assert 1.5 < took < 2 + 5
    status, headers, problem = _problem(response)
    assert status == 408 and headers["connection"] == "close"
    assert headers["content-type"] == "application/problem+json"
    assert problem["type"] == "/problems/request-timeout"
    assert "headers" in str(problem["detail"])


def test_a_connection_that_sends_nothing_is_closed_too(guarded: Server) -> None:
    with _connect(guarded) as s:
        response, took = _until_closed(s)
    assert took < 2 + 5 and response.startswith(b"HTTP/1.1 408")


def test_a_stalled_body_gets_408_problem_and_the_connection_is_closed(guarded: Server) -> None:
    with _connect(guarded) as s:
        s.sendall(STALLED_UPLOAD)
        response, took = _until_closed(s)
    assert 2.5 < took < 3 + 5
    status, headers, problem = _problem(response)
    assert status == 408 and headers["connection"] == "close"
    assert problem["type"] == "/problems/request-timeout"
    assert "body" in str(problem["detail"])


def test_past_the_cap_requests_get_503_with_retry_after_but_health_is_answered(
    guarded: Server,
) -> None:
    held = [_connect(guarded) for _ in range(4)]
    try:
        for s in held:
            s.sendall(STALLED_UPLOAD)
        time.sleep(0.3)
        with _connect(guarded) as s:
            s.sendall(b"GET /v1/model HTTP/1.1\r\nHost: test\r\n\r\n")
            status, headers, problem = _problem(_until_closed(s)[0])
        assert status == 503 and headers["retry-after"] == "1"
        assert problem["type"] == "/problems/too-many-connections"
        for path in ("/healthz", "/readyz"):
            with _connect(guarded) as s:
                s.sendall(
                    f"GET {path} HTTP/1.1\r\nHost: test\r\nConnection: close\r\n\r\n".encode()
                )
                assert _until_closed(s)[0].startswith(b"HTTP/1.1 200"), path
        for s in held:  # the stalled ones end at the body deadline; then there is room again
            assert _until_closed(s)[0].startswith(b"HTTP/1.1 408")
    finally:
        for s in held:
            s.close()
    assert httpx.get(f"{guarded.url}/v1/model", headers=guarded.headers()).status_code == 200


def _padded_csv(size: int) -> bytes:
    """The example measurement, padded with comment lines to ``size`` bytes."""
    data = (ROOT / "examples" / "measurement.csv").read_bytes()
    line = b"# " + b"x" * 125 + b"\n"
    return line * ((size - len(data)) // len(line)) + data


def test_a_slow_but_steady_upload_of_5_mib_over_20_s_succeeds(tmp_path: Path) -> None:
    csv = _padded_csv(5 * 1024 * 1024)
    fields = (
        b'--xyz\r\nContent-Disposition: form-data; name="mass"\r\n\r\n9600\r\n'
        b'--xyz\r\nContent-Disposition: form-data; name="stiffness"\r\n\r\n1.2e6\r\n'
        b'--xyz\r\nContent-Disposition: form-data; name="options"\r\n\r\n{"max_starts": 32}\r\n'
        b'--xyz\r\nContent-Disposition: form-data; name="file"; filename="m.csv"\r\n'
        b"Content-Type: text/csv\r\n\r\n"
    )
    body = fields + csv + b"\r\n--xyz--\r\n"
    head = (
        b"POST /v1/identify/upload HTTP/1.1\r\nHost: test\r\nConnection: close\r\n"
        b"Authorization: Bearer " + SERVER_KEY.encode() + b"\r\n"
        b"Content-Type: multipart/form-data; boundary=xyz\r\n"
        b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n"
    )
    settings = {"AIRSPRING_MAX_UPLOAD_BYTES": str(6 * 1024 * 1024)}  # the body timeout: 30 s
    with (
        running_server(tmp_path / "server.log", settings) as server,
        _connect(server, timeout=60) as s,
    ):
        s.sendall(head)
        pieces = 200
        step = -(-len(body) // pieces)
        t0 = time.monotonic()
        for k in range(pieces):
            s.sendall(body[k * step : (k + 1) * step])
            time.sleep(max(0.0, t0 + 20.0 * (k + 1) / pieces - time.monotonic()))
        assert time.monotonic() - t0 >= 19.5
        status, _, result = _problem(_until_closed(s)[0])
    assert status == 200, result
    assert set(result["parameters"]) == {"alpha", "beta1", "beta2", "xi1", "xi2"}  # type: ignore[arg-type]


def test_with_800_stalled_uploads_health_stays_fast_and_a_fit_succeeds(tmp_path: Path) -> None:
    settings = {"AIRSPRING_BODY_TIMEOUT_S": "120"}  # they stay stalled while we probe
    with running_server(tmp_path / "server.log", settings) as server:
        stalled = [_connect(server) for _ in range(800)]
        for s in stalled:
            s.sendall(STALLED_UPLOAD)
        time.sleep(1.0)
        took = []
        with httpx.Client(base_url=server.url) as client:
            for _ in range(200):
                t0 = time.perf_counter()
                assert client.get("/healthz").status_code == 200
                took.append(time.perf_counter() - t0)
            upload = {"file": ("m.csv", (ROOT / "examples" / "measurement.csv").read_bytes())}
            fit = client.post(
                "/v1/identify/upload",
                data={"mass": "9600", "stiffness": "1.2e6", "options": '{"max_starts": 32}'},
                files=upload,
                headers=server.headers(),
                timeout=60,
            )
        still_open = sum(_is_open(s) for s in stalled)
        for s in stalled:
            s.close()
    p99 = statistics.quantiles(took, n=100)[98]
    assert p99 < 0.050, f"healthz p99 {p99 * 1000:.1f} ms"
    assert fit.status_code == 200, fit.text
    assert still_open == 800  # held, as their deadline is 120 s: the probes had to share


def _is_open(s: socket.socket) -> bool:
    s.setblocking(False)
    try:
        return s.recv(1) != b""
    except BlockingIOError:
        return True
    finally:
        s.setblocking(True)


def test_a_stalled_second_request_on_a_kept_alive_connection_gets_408(guarded: Server) -> None:
    with _connect(guarded) as s:
        s.sendall(b"GET /healthz HTTP/1.1\r\nHost: test\r\n\r\n")
        first = s.recv(65536)
        assert first.startswith(b"HTTP/1.1 200")
        s.sendall(b"GET /healthz HTTP/1.1\r\nHost: te")
        response, took = _until_closed(s)
    assert took < 2 + 5 and b"HTTP/1.1 408 Request Timeout" in response, response[:100]


def test_a_client_that_does_not_read_its_answers_is_closed(guarded: Server) -> None:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before the window is agreed
        s.settimeout(30)
        s.connect(("127.0.0.1", guarded.port))
        s.sendall(b"GET /openapi.json HTTP/1.1\r\nHost: test\r\n\r\n" * 300)
        time.sleep(3 + 3)  # the body deadline (3 s) to drain, and some
        t0 = time.monotonic()
        try:
            while s.recv(1 << 20):
                pass
        except ConnectionResetError:
            pass
        assert time.monotonic() - t0 < 5  # closed by the server, not still answering
    assert httpx.get(f"{guarded.url}/v1/model", headers=guarded.headers()).status_code == 200

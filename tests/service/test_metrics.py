"""GET /metrics: requests by route and status, identification durations, the pool."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from service.logs import REQUEST_ID, JsonFormatter
from tests.service.problem import assert_problem

ROOT = Path(__file__).resolve().parents[2]


Samples = dict[tuple[str, frozenset[tuple[str, str]]], float]


def _samples(client: TestClient) -> Samples:
    r = client.get("/metrics")
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/plain; version=0.0.4")
    return {
        (s.name, frozenset(s.labels.items())): s.value
        for family in text_string_to_metric_families(r.text)
        for s in family.samples
    }


def _count(
    samples: dict[tuple[str, frozenset[tuple[str, str]]], float], name: str, **labels: str
) -> float:
    return samples.get((name, frozenset(labels.items())), 0.0)


def test_requests_are_counted_by_route_template_and_status(client: TestClient) -> None:
    client.post("/v1/predict", json={})
    client.post("/v1/predict", json={"mass": -1})
    client.get("/problems/busy")
    client.get("/problems/problems")  # a value that is also a segment of the template
    client.get("/no/such/path")
    samples = _samples(client)
    name = "airspring_http_requests_total"
    assert _count(samples, name, method="POST", route="/v1/predict", status="200") == 1
    assert _count(samples, name, method="POST", route="/v1/predict", status="422") == 1
    assert _count(samples, name, method="GET", route="/problems/{name}", status="200") == 1
    assert _count(samples, name, method="GET", route="/problems/{name}", status="404") == 1
    assert _count(samples, name, method="GET", route="unmatched", status="404") == 1


def test_a_too_large_body_is_counted_as_413(make_client: Callable[..., TestClient]) -> None:
    small = make_client(max_upload_bytes=10)
    assert_problem(small.post("/v1/predict", json={"mass": 9600.0, "stiffness": 1.2e6}), 413)
    samples = _samples(small)
    assert (
        sum(
            v
            for (n, labels), v in samples.items()
            if n == "airspring_http_requests_total" and ("status", "413") in labels
        )
        == 1
    )


def test_identifications_are_timed_in_the_server_and_the_pool_is_shown(
    client: TestClient,
) -> None:
    upload = {"file": ("m.csv", (ROOT / "examples" / "measurement.csv").read_bytes())}
    form = {"mass": "9600", "stiffness": "1.2e6", "options": '{"intervals": "wald"}'}
    assert client.post("/v1/identify/upload", files=upload, data=form).status_code == 200
    samples = _samples(client)
    fits = "airspring_identification_duration_seconds"
    assert _count(samples, f"{fits}_count", outcome="ok") == 1
    assert 0 < _count(samples, f"{fits}_sum", outcome="ok") < 60
    assert _count(samples, "airspring_pool_workers") == 1
    deadline = time.monotonic() + 10  # the slot marks itself idle just after it answers
    while _count(samples, "airspring_pool_busy_workers") and time.monotonic() < deadline:
        samples = _samples(client)
    assert _count(samples, "airspring_pool_busy_workers") == 0
    assert _count(samples, "airspring_pool_queued_jobs") == 0
    assert _count(samples, "airspring_pool_restarts_total") == 0
    assert _count(samples, "airspring_pool_ready") == 1


def test_a_request_refused_before_routing_is_unmatched(
    make_client: Callable[..., TestClient],
) -> None:
    keyed = make_client(api_keys="key-one")
    assert_problem(keyed.get("/v1/model"), 401)
    samples = _samples(keyed)
    name = "airspring_http_requests_total"
    assert _count(samples, name, method="GET", route="unmatched", status="401") == 1


def test_metrics_are_open_unless_a_setting_asks_for_a_key(
    make_client: Callable[..., TestClient],
) -> None:
    keyed = make_client(api_keys="key-one")
    assert keyed.get("/metrics").status_code == 200
    closed = make_client(api_keys="key-one", metrics_need_key=True)
    assert_problem(closed.get("/metrics"), 401)
    assert closed.get("/metrics", headers={"Authorization": "Bearer key-one"}).status_code == 200


def test_every_log_line_during_a_request_carries_its_id() -> None:
    record = logging.LogRecord("service.x", logging.WARNING, __file__, 1, "inside", None, None)
    token = REQUEST_ID.set("abc123")
    try:
        inside = JsonFormatter().format(record)
    finally:
        REQUEST_ID.reset(token)
    assert '"request_id":"abc123"' in inside
    assert "request_id" not in JsonFormatter().format(record)

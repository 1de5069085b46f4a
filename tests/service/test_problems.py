"""GET /problems/{name}: every problem type the service sends resolves to its documentation."""

from __future__ import annotations

import html
from collections.abc import Iterator

import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from model import (
    AirspringError,
    IdentificationError,
    MeasurementError,
    NotIdentifiableError,
    ParameterError,
    RequestFieldError,
)
from service.app import create_app
from service.errors import (
    PROBLEM_TYPES,
    BodyMeasurementError,
    RequestTimeoutError,
    TooManyConnectionsError,
)
from service.pool import JobTimeoutError, PoolFullError, WorkerLostError
from service.store import (
    IdempotencyConflictError,
    NotFoundError,
    QueuedPerKeyError,
    StateConflictError,
    StoreUnavailableError,
)
from service.watchers import WatchersPerKeyError
from tests.service.conftest import settings_for
from tests.service.problem import assert_problem

#: One instance of every exception a handler answers with a ``/problems/...`` type.
RAISED: list[Exception] = [
    ParameterError("alpha", "must be positive, got -1"),
    MeasurementError("cannot read 'x' as a number", row=13, column="mag"),
    BodyMeasurementError("|H| must be positive", field="measurement.magnitude", index=7),
    NotIdentifiableError("stiffness cannot be estimated"),
    IdentificationError("every parameter is fixed"),
    AirspringError("something else"),
    PoolFullError(capacity=2, retry_after_s=10),
    WorkerLostError(exitcode=-9, retry_after_s=1),
    JobTimeoutError(limit_s=15.0, retry_after_s=1),
    RequestFieldError([(("grid", "points"), "too many")]),
    RequestTimeoutError("the request's body did not arrive within 30 s"),
    TooManyConnectionsError("the server holds as many connections as it allows"),
    NotFoundError("fit", "0123"),
    StateConflictError("the fit is running; cancel it before deleting it"),
    IdempotencyConflictError("rig-7"),
    QueuedPerKeyError(limit=5, retry_after_s=10),
    WatchersPerKeyError(limit=100),
    StoreUnavailableError("the store did not answer: connection refused"),
]


@pytest.fixture(scope="module")
def raising_client() -> Iterator[TestClient]:
    """An app with keys whose ``/raise/{i}`` raises ``RAISED[i]``: every handler's answer."""
    app = create_app(settings_for(api_keys="secret"))
    router = APIRouter()

    @router.get("/raise/{i}")
    def raise_it(i: int) -> None:
        raise RAISED[i]

    app.include_router(router)
    with TestClient(app, raise_server_exceptions=False) as client:
        yield client


def _emitted_types(client: TestClient) -> dict[str, tuple[str, int]]:
    """``type -> (title, status)`` of the problems the service answers with, as sent."""
    answers = [client.get(f"/raise/{i}") for i in range(len(RAISED))]
    malformed = {"Authorization": "Bearer secret", "Content-Type": "application/json"}
    answers.append(client.post("/v1/predict", content=b"{", headers=malformed))
    found: dict[str, tuple[str, int]] = {}
    for r in answers:
        body = r.json()
        assert r.headers["content-type"].startswith("application/problem+json"), r.text
        found[body["type"]] = (body["title"], body["status"])
    return found


def test_every_type_the_service_sends_is_documented(raising_client: TestClient) -> None:
    emitted = _emitted_types(raising_client)
    assert "/problems/invalid-request" in emitted  # the request validation above
    assert set(emitted) == {t.uri for t in PROBLEM_TYPES.values()}
    for uri, (title, status) in emitted.items():
        page = raising_client.get(uri)  # no API key: the docs are open
        assert page.status_code == 200, (uri, page.text)
        assert page.headers["content-type"].startswith("text/html")
        assert f"<h1>{html.escape(title)}</h1>" in page.text
        assert f"<strong>{status}</strong>" in page.text
        described = raising_client.get(uri, headers={"Accept": "application/json"})
        assert described.status_code == 200
        assert described.headers["content-type"].startswith("application/json")
        body = described.json()
        assert (body["type"], body["title"], body["status"]) == (uri, title, status)
        assert body["meaning"] and body["fix"]


@pytest.mark.parametrize("name", sorted(PROBLEM_TYPES))
def test_each_page_says_what_it_means_and_how_to_fix_it(client: TestClient, name: str) -> None:
    kind = PROBLEM_TYPES[name]
    page = client.get(f"/problems/{name}").text
    # backquoted spans become <code>; the rest of the text is there as written
    for text in (kind.meaning, kind.fix):
        plain = html.escape(text.split("`")[0].strip())
        assert plain and plain in page
    assert page.count("<code>") >= 2 + kind.meaning.count("`") // 2 + kind.fix.count("`") // 2
    for other in PROBLEM_TYPES.values():
        assert f'<a href="{other.uri}">' in page


@pytest.mark.parametrize(
    ("accept", "media_type"),
    [
        (None, "text/html"),
        ("*/*", "text/html"),
        ("text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8", "text/html"),
        ("application/json", "application/json"),
        ("application/*", "application/json"),
        ("text/html;q=0.5, application/json", "application/json"),
        ("application/json;q=0.5, */*", "text/html"),
    ],
)
def test_html_unless_json_is_preferred(
    client: TestClient, accept: str | None, media_type: str
) -> None:
    headers = {} if accept is None else {"Accept": accept}
    r = client.get("/problems/busy", headers=headers)
    assert r.status_code == 200
    assert r.headers["content-type"].startswith(media_type)


def test_neither_html_nor_json_is_406(client: TestClient) -> None:
    r = client.get("/problems/busy", headers={"Accept": "image/png"})
    assert_problem(r, 406, accepted=["text/html", "application/json"])


@pytest.mark.parametrize("name", ["nothing", "Busy", "invalid_request", "busy.json"])
def test_an_unknown_type_is_404_problem_json(client: TestClient, name: str) -> None:
    body = assert_problem(client.get(f"/problems/{name}"), 404, type="about:blank")
    assert repr(name) in body["detail"] and "invalid-measurement" in body["detail"]


def test_the_route_is_in_the_schema_with_its_answers(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    op = spec["paths"]["/problems/{name}"]["get"]
    assert "security" not in op
    assert set(op["responses"]) == {"200", "404", "406", "500"}
    ok = op["responses"]["200"]["content"]
    assert ok["application/json"]["schema"] == {"$ref": "#/components/schemas/ProblemTypeInfo"}
    assert ok["text/html"]["schema"] == {"type": "string"}
    (parameter,) = op["parameters"]
    assert (parameter["name"], parameter["in"], parameter["required"]) == ("name", "path", True)
    info = spec["components"]["schemas"]["ProblemTypeInfo"]
    assert set(info["required"]) == {"type", "title", "status", "meaning", "fix"}


def test_the_operations_docs_list_every_type_as_the_registry_has_it() -> None:
    import re
    from pathlib import Path

    docs = (Path(__file__).resolve().parents[2] / "docs" / "operations.md").read_text()
    rows = re.findall(r"^\| `(/problems/[\w-]+)` \| (\d+) \| ([^|]+) \| ([^|]+) \|$", docs, re.M)
    assert [(uri, int(status), title.strip()) for uri, status, title, _ in rows] == [
        (k.uri, k.status, k.title) for k in PROBLEM_TYPES.values()
    ]
    for (_, _, _, answers), kind in zip(rows, PROBLEM_TYPES.values(), strict=True):
        assert re.findall(r"`(\w+)`", answers) == [c.__name__ for c in kind.raised_by]

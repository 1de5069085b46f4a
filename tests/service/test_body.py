"""A body read by ``json_body`` gets exactly the answer of a FastAPI body parameter."""

from __future__ import annotations

import pytest
from fastapi import FastAPI, Request
from fastapi.testclient import TestClient

from service.body import is_json, json_body
from service.errors import install_handlers
from service.schemas import PredictRequest
from tests.service.problem import assert_problem


def _twin_routes() -> TestClient:
    """One app, one route with FastAPI's body parameter and one that reads it itself."""
    app = FastAPI()
    install_handlers(app)

    @app.post("/standard")
    async def standard(body: PredictRequest) -> dict[str, object]:
        return body.model_dump(mode="json")

    @app.post("/own")
    async def own(request: Request) -> dict[str, object]:
        return (await json_body(request, PredictRequest)).model_dump(mode="json")

    return TestClient(app)


REQUESTS = [
    (b"{}", "application/json"),
    (b'{"mass": 12000, "parameters": {"alpha": 2}}', "application/json; charset=utf-8"),
    (b'{"mass": 12000}', None),
    (b'{"mass": 12000}', "application/vnd.test+json"),
    (b'{"mass": 12000}', "text/plain"),
    (b"", "application/json"),
    (b'{"mass": ', "application/json"),
    (b"[1, 2]", "application/json"),
    (b'{"parameters": {"alpha": NaN}}', "application/json"),
    (b'{"parameters": {"alpha": -1}, "grid": {"points": 1}}', "application/json"),
    (b'{"grid": {"start_hz": 1e300}}', "application/json"),
    (b'{"frequency_hz": "many"}', "application/json"),
    (b"\xff\xfe{", "application/json"),
]


@pytest.mark.parametrize(("content", "content_type"), REQUESTS)
def test_the_answer_is_fastapis(content: bytes, content_type: str | None) -> None:
    client = _twin_routes()
    headers = {} if content_type is None else {"Content-Type": content_type}
    standard = client.post("/standard", content=content, headers=headers)
    own = client.post("/own", content=content, headers=headers)
    assert own.status_code == standard.status_code
    assert own.json() == standard.json()


def test_json_media_types_are_fastapis() -> None:
    assert is_json("application/json") and is_json("application/ld+json")
    assert not is_json(None) and not is_json("text/plain") and not is_json("application/xml")


def test_a_body_nested_too_deeply_is_a_422_not_a_500(client: TestClient) -> None:
    r = client.post("/v1/predict", content="[" * 5000, headers={"content-type": "application/json"})
    problem = assert_problem(r, 422)
    assert "nested too deeply" in problem["detail"]

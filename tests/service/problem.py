"""The check every error answer of the service must pass."""

from __future__ import annotations

from typing import Any

import httpx

from service.schemas import Problem


def assert_problem(response: httpx.Response, status: int, **fields: Any) -> dict[str, Any]:
    """Check an RFC 9457 answer: status, media type, members; return its body."""
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = response.json()
    assert body["status"] == status
    assert isinstance(body["title"], str) and body["title"]
    assert isinstance(body["detail"], str) and body["detail"]
    assert isinstance(body["type"], str)
    assert "Traceback" not in response.text
    Problem.model_validate(body)  # only the members the OpenAPI schema declares
    for key, value in fields.items():
        assert body.get(key) == value, (key, body)
    return body

"""GET /v1/fits/{id} as CSV, a plot or UFF 58: what /v1/identify/upload gives, from the store."""

from __future__ import annotations

import json
from collections.abc import Callable

from fastapi.testclient import TestClient

from tests.service.problem import assert_problem
from tests.service.stored import (
    EXAMPLE,
    MASS,
    QUICK,
    STIFFNESS,
    slow_measurement,
    store_url,
    stored_client,
    upload_example,
)

__all__ = ["store_url", "stored_client"]  # fixtures

FORM = {"mass": str(MASS), "stiffness": str(STIFFNESS), "options": json.dumps(QUICK)}


def _waited_fit(client: TestClient, measurement_id: str) -> str:
    body = {"measurement_id": measurement_id, "mass": MASS, "stiffness": STIFFNESS,
            "options": QUICK}  # fmt: skip
    answer = client.post("/v1/fits", json=body, headers={"Prefer": "wait=60"})
    assert answer.status_code == 201, answer.text
    return str(answer.json()["location"])


def test_a_succeeded_fit_is_given_as_identify_gives_it(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    location = _waited_fit(client, upload_example(client).json()["id"])
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    for accept in ("text/csv", "application/x-uff"):
        stored = client.get(location, headers={"accept": accept})
        direct = client.post("/v1/identify/upload", files=files, data=FORM,
                             headers={"accept": accept})  # fmt: skip
        assert stored.status_code == 200, stored.text
        assert stored.headers["content-type"].startswith(accept)
        # the same rows; the CSV's comments differ in the elapsed time, UFF's in its stamp
        assert _rows(stored.text) == _rows(direct.text)
    png = client.get(location, params={"plot": "png"})
    assert png.headers["content-type"] == "image/png" and png.content.startswith(b"\x89PNG")
    svg = client.get(location, headers={"accept": "image/svg+xml"})
    assert svg.text.lstrip().startswith("<?xml") and "<svg" in svg.text


def _rows(text: str) -> list[str]:
    """The lines of a CSV but its comments, or of a UFF file but its time stamp."""
    return [line for line in text.splitlines() if not line.startswith("#") and ":" not in line]


def test_a_fit_without_a_result_or_its_measurement_has_json_only(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False)  # nothing runs: the fit stays queued
    files = {"file": ("slow.csv", slow_measurement(200), "text/csv")}
    queued = client.post("/v1/fits", files=files, data=FORM).json()
    problem = assert_problem(client.get(queued["location"], headers={"accept": "text/csv"}), 409)
    assert "queued" in problem["detail"]
    assert client.get(queued["location"]).json()["status"] == "queued"


def test_a_fit_whose_measurement_was_deleted_says_so(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    measurement = upload_example(client).json()
    location = _waited_fit(client, measurement["id"])
    assert client.delete(measurement["location"]).status_code == 204
    problem = assert_problem(client.get(location, headers={"accept": "text/csv"}), 409)
    assert "deleted" in problem["detail"]

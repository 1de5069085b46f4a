"""Every error is one problem+json answer: HTTP errors, domain errors, the unexpected."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable

import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from model import IdentificationError, MeasurementError, NotIdentifiableError
from model.errors import AirspringError
from service.app import create_app
from service.config import Settings
from tests.service.problem import assert_problem


def test_unknown_path_is_404(client: TestClient) -> None:
    assert_problem(client.get("/v2/nothing"), 404, type="about:blank", title="Not Found")


def test_wrong_method_is_405_with_allow(client: TestClient) -> None:
    r = client.get("/v1/predict")
    assert_problem(r, 405, title="Method Not Allowed")
    assert r.headers["allow"] == "POST"


def _app_raising(exc: Exception) -> TestClient:
    app = create_app(Settings(workers=1))
    router = APIRouter()

    @router.get("/v1/raise")
    def raise_it() -> None:
        raise exc

    app.include_router(router)
    return TestClient(app, raise_server_exceptions=False)


@pytest.mark.parametrize(
    ("exc", "type_", "extra"),
    [
        (
            MeasurementError("magnitude must be positive", row=12, column="Magnitude [-]"),
            "/problems/invalid-measurement",
            {"row": 12, "column": "Magnitude [-]"},
        ),
        (NotIdentifiableError("xi1 and xi2 trade off"), "/problems/not-identifiable", {}),
        (IdentificationError("no start converged"), "/problems/identification-failed", {}),
        (AirspringError("something else"), "/problems/invalid-input", {}),
    ],
)
def test_domain_errors_map_to_422(exc: Exception, type_: str, extra: dict[str, object]) -> None:
    with _app_raising(exc) as client:
        body = assert_problem(client.get("/v1/raise"), 422, type=type_, **extra)
    assert body["detail"] == str(exc)


def test_csv_problem_without_location_omits_row_and_column() -> None:
    with _app_raising(MeasurementError("no rows")) as client:
        body = assert_problem(client.get("/v1/raise"), 422)
    assert "row" not in body and "column" not in body


def test_unexpected_error_is_500_without_details_and_logged(
    caplog: pytest.LogCaptureFixture,
) -> None:
    handler = logging.Handler()
    seen: list[logging.LogRecord] = []
    handler.emit = seen.append  # type: ignore[method-assign]
    logger = logging.getLogger("service.errors")
    logger.addHandler(handler)
    try:
        with _app_raising(RuntimeError("secret internals")) as client:
            r = client.get("/v1/raise", headers={"X-Request-ID": "boom-1"})
    finally:
        logger.removeHandler(handler)
    body = assert_problem(r, 500, type="about:blank", title="Internal Server Error")
    assert "secret internals" not in r.text
    assert body["request_id"] == "boom-1"
    assert r.headers["x-request-id"] == "boom-1"
    (record,) = seen
    assert record.exc_info is not None and record.exc_info[0] is RuntimeError
    from service.logs import JsonFormatter

    logged = json.loads(JsonFormatter().format(record))
    assert logged["request_id"] == "boom-1"
    assert "secret internals" in logged["exception"]


def test_every_problem_lists_only_set_members(
    make_client: Callable[..., TestClient],
) -> None:
    body = make_client().get("/nowhere").json()
    assert set(body) == {"type", "title", "status", "detail"}

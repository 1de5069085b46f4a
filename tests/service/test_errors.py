"""Every error is one problem+json answer: HTTP errors, domain errors, the unexpected."""

from __future__ import annotations

import json
import logging
import pickle
from collections.abc import Callable

import numpy as np
import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from model import IdentificationError, MeasurementError, NotIdentifiableError
from model.errors import AirspringError
from service import fits
from service.app import create_app
from service.config import Settings
from service.errors import BodyMeasurementError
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


def test_body_measurement_error_survives_pickling_with_its_index() -> None:
    e = BodyMeasurementError("|H| must be positive", field="measurement.magnitude", index=7)
    copy = pickle.loads(pickle.dumps(e))
    assert type(copy) is BodyMeasurementError and isinstance(copy, MeasurementError)
    assert (copy.field, copy.index, copy.reason, str(copy)) == (
        "measurement.magnitude",
        7,
        "|H| must be positive",
        "measurement.magnitude: |H| must be positive",
    )
    assert copy.row is None and copy.column is None


def test_array_problems_take_the_index_from_the_error_not_its_message(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def refuse(source: object, **kwargs: object) -> None:
        raise MeasurementError("is odd", column="magnitude", index=5)

    monkeypatch.setattr(fits, "read_measurement", refuse)
    with pytest.raises(BodyMeasurementError) as info:
        fits.run(fits.FitJob(source={"frequency_hz": [1.0]}, mass=1.0, stiffness=1.0))
    assert (info.value.field, info.value.index, info.value.reason) == (
        "measurement.magnitude",
        5,
        "is odd",
    )


def test_a_non_finite_array_value_is_answered_with_its_field_and_index() -> None:
    f = np.geomspace(0.1, 10.0, 20)
    magnitude = np.where(np.arange(20) == 3, np.nan, 1.0)
    job = fits.FitJob(source={"frequency_hz": f, "magnitude": magnitude}, mass=1.0, stiffness=1.0)
    with pytest.raises(BodyMeasurementError) as info:
        fits.run(job)
    assert (info.value.field, info.value.index) == ("measurement.magnitude", 3)
    with _app_raising(info.value) as client:
        body = assert_problem(
            client.get("/v1/raise"),
            422,
            type="/problems/invalid-measurement",
            field="measurement.magnitude",
            index=3,
        )
    assert "row" not in body and "column" not in body

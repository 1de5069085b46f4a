"""UFF 58 over HTTP: uploads read, records picked by form fields, answers written as UFF."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from fitting import read_measurement
from fitting.uff_reader import read_uff
from fitting.uff_records import uff_records
from fitting.uff_writer import write_uff
from model import SuspensionParameters, transmissibility
from service.app import create_app
from tests.service.conftest import settings_for
from tests.service.problem import assert_problem

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "measurement.csv"
QUICK = {"intervals": "wald", "max_starts": 32}
UFF = "application/x-uff"


@pytest.fixture(scope="module")
def fit_client() -> Iterator[TestClient]:
    app = create_app(settings_for(workers=1, max_queued_fits=4, fit_time_budget_s=5.0))
    with TestClient(app) as client:
        yield client


def _upload(client: TestClient, content: bytes, name: str = "m.uff", **form: str) -> object:
    data = {"mass": "9600", "stiffness": "1.2e6", "options": json.dumps(QUICK), **form}
    return client.post(
        "/v1/identify/upload", files={"file": (name, content, UFF)}, data=data,
        headers={"Accept": form.pop("accept", "application/json")},
    )  # fmt: skip


def _example_uff() -> bytes:
    m = read_measurement(EXAMPLE)
    return write_uff(m.frequency_hz, m.complex_values)


def test_an_uploaded_uff_file_is_fitted_as_its_csv(fit_client: TestClient) -> None:
    as_uff = _upload(fit_client, _example_uff(), name="whatever.csv")  # told by content
    assert as_uff.status_code == 200, as_uff.text
    as_csv = _upload(fit_client, EXAMPLE.read_bytes(), name="m.csv")
    got, want = as_uff.json()["parameters"], as_csv.json()["parameters"]
    for name in want:
        assert got[name]["value"] == pytest.approx(want[name]["value"], rel=1e-5)
    assert as_uff.json()["notes"][0].startswith("UFF record 0 (transmissibility")


def test_records_are_picked_by_form_fields_or_listed(fit_client: TestClient) -> None:
    two = _example_uff() + write_uff([1.0, 2.0, 3.0], [1, 1, 1], description="other")
    r = _upload(fit_client, two)
    body = assert_problem(r, 422)
    assert "2 ratio records" in body["detail"] and "record 1: type 5" in body["detail"]
    assert _upload(fit_client, two, record="0").status_code == 200
    bad = _upload(fit_client, two, record="2")
    assert assert_problem(bad, 422)["field"] == "record"
    node = _upload(fit_client, two, response="body")
    assert assert_problem(node, 422)["field"] == "response"


def test_the_fit_answers_as_uff_of_its_model(fit_client: TestClient) -> None:
    r = fit_client.post(
        "/v1/identify/upload",
        files={"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")},
        data={"mass": "9600", "stiffness": "1.2e6", "options": json.dumps(QUICK)},
        headers={"Accept": UFF},
    )
    assert r.status_code == 200 and r.headers["content-type"] == UFF
    (record,) = uff_records(r.content)
    assert record.func_type == 5 and record.label("id1").startswith("H_z model fitted: alpha=")
    model = read_uff(r.content)
    data = read_measurement(EXAMPLE)
    assert model.n_points == data.n_points
    assert np.sqrt(np.mean(np.log(model.magnitude / data.magnitude) ** 2)) < 0.02


def test_a_prediction_as_uff(client: TestClient) -> None:
    body = {"grid": {"points": 50}, "parameters": {"alpha": 0.8}}
    r = client.post("/v1/predict", json=body, headers={"Accept": UFF})
    assert r.status_code == 200 and r.headers["content-type"] == UFF
    m = read_uff(r.content)
    truth = transmissibility(SuspensionParameters(alpha=0.8), m.frequency_hz)
    np.testing.assert_allclose(m.complex_values, truth, rtol=1e-6)  # 8 digits of f
    stiffness = client.post(
        "/v1/predict", json={"quantity": "dynamic_stiffness"}, headers={"Accept": UFF}
    )
    assert assert_problem(stiffness, 406)["accepted"][0] == "application/json"

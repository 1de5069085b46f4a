"""POST /v1/predict: curves, derived figures, representations and errors."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from model import SuspensionParameters, derived_figures, dynamic_stiffness, transmissibility
from model.load_constants import CONSTANT_NAMES
from service.load_case_example import nominal_constants
from service.routes import predict as predict_route
from service.schemas import PredictRequest
from tests.service.problem import assert_problem

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_defaults_give_the_nominal_set_on_the_default_grid(client: TestClient) -> None:
    r = client.post("/v1/predict", json={})
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/json"
    body = r.json()
    nominal = SuspensionParameters()
    f = np.geomspace(0.1, 10.0, 200)
    np.testing.assert_allclose(body["frequency_hz"], f, rtol=1e-15)
    h = transmissibility(nominal, f)
    np.testing.assert_allclose(body["magnitude"], np.abs(h), rtol=1e-12)
    np.testing.assert_allclose(body["magnitude_db"], 20 * np.log10(np.abs(h)), rtol=1e-12)
    np.testing.assert_allclose(body["phase_deg"], np.degrees(np.unwrap(np.angle(h))), atol=1e-9)
    assert body["quantity"] == "transmissibility"
    assert body["parameters"] == nominal.dimensionless()
    assert body["mass"] == 9600.0 and body["stiffness"] == 1.2e6
    expected = derived_figures(nominal).as_dict()
    assert body["derived"].keys() == expected.keys()
    for name, value in expected.items():
        assert body["derived"][name] == pytest.approx(value, rel=1e-9)


def test_given_parameters_and_frequencies_are_used_and_echoed(client: TestClient) -> None:
    body = {
        "parameters": {"alpha": 1.0, "xi1": 0.25},
        "mass": 12000.0,
        "frequency_hz": [0.0, 0.5, 1.2, 30.0],
    }
    out = client.post("/v1/predict", json=body).json()
    p = SuspensionParameters(alpha=1.0, xi1=0.25, mass=12000.0)
    assert out["parameters"] == p.dimensionless()
    assert out["mass"] == 12000.0 and out["stiffness"] == p.stiffness
    np.testing.assert_allclose(out["magnitude"], np.abs(transmissibility(p, body["frequency_hz"])))
    assert out["magnitude"][0] == pytest.approx(1.0)


def test_phase_is_unwrapped_past_minus_180_degrees(client: TestClient) -> None:
    grid = {"start_hz": 0.1, "stop_hz": 200.0, "points": 400}
    phase = np.asarray(client.post("/v1/predict", json={"grid": grid}).json()["phase_deg"])
    assert np.all(np.abs(np.diff(phase)) < 90)
    assert phase[0] == pytest.approx(0.0, abs=1.0)
    assert phase[-1] < -170


def test_linear_grid_from_zero(client: TestClient) -> None:
    grid = {"start_hz": 0.0, "stop_hz": 5.0, "points": 11, "spacing": "linear"}
    out = client.post("/v1/predict", json={"grid": grid}).json()
    assert out["frequency_hz"] == pytest.approx(np.linspace(0, 5, 11).tolist())


def test_dynamic_stiffness(client: TestClient) -> None:
    f = [0.0, 0.5, 2.0, 50.0]
    r = client.post("/v1/predict", json={"quantity": "dynamic_stiffness", "frequency_hz": f})
    out = r.json()
    assert out["quantity"] == "dynamic_stiffness"
    k = dynamic_stiffness(SuspensionParameters(), f)
    np.testing.assert_allclose(out["real"], k.real, rtol=1e-12)
    np.testing.assert_allclose(out["imag"], k.imag, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out["dynamic_stiffness_n_per_m"], np.abs(k), rtol=1e-12)
    np.testing.assert_allclose(out["loss_angle_deg"], np.degrees(np.angle(k)), atol=1e-12)
    assert out["dynamic_stiffness_n_per_m"][0] == pytest.approx(
        out["derived"]["equivalent_stiffness"], rel=1e-12
    )
    assert "magnitude" not in out


def test_csv_has_derived_values_as_comment_lines(client: TestClient) -> None:
    r = client.post("/v1/predict", json={"grid": {"points": 20}}, headers={"Accept": "text/csv"})
    assert r.status_code == 200
    assert r.headers["content-type"] == "text/csv; charset=utf-8"
    lines = r.text.splitlines()
    comments = [line[2:] for line in lines if line.startswith("# ")]
    values = dict(line.split(" = ") for line in comments)
    expected = derived_figures(SuspensionParameters()).as_dict()
    for name, value in expected.items():
        assert float(values[name]) == pytest.approx(value, rel=1e-9)
    assert float(values["alpha"]) == 0.6
    header = lines[len(comments)]
    assert header == "frequency_hz,magnitude,magnitude_db,phase_deg"
    data = np.loadtxt(lines[len(comments) + 1 :], delimiter=",")
    assert data.shape == (20, 4)
    np.testing.assert_allclose(data[:, 0], np.geomspace(0.1, 10, 20), rtol=1e-15)


def test_dynamic_stiffness_csv_columns(client: TestClient) -> None:
    r = client.post(
        "/v1/predict",
        json={"quantity": "dynamic_stiffness", "frequency_hz": [1.0, 2.0]},
        headers={"Accept": "text/csv"},
    )
    rows = [line for line in r.text.splitlines() if not line.startswith("#")]
    assert rows[0] == "frequency_hz,dynamic_stiffness_n_per_m,loss_angle_deg,real,imag"
    assert len(rows) == 3


@pytest.mark.parametrize("quantity", ["transmissibility", "dynamic_stiffness"])
def test_png_plot(client: TestClient, quantity: str) -> None:
    body = {"quantity": quantity, "grid": {"points": 30}}
    r = client.post("/v1/predict", json=body, headers={"Accept": "image/png"})
    assert r.status_code == 200
    assert r.headers["content-type"] == "image/png"
    assert r.content.startswith(PNG_MAGIC)


def test_svg_plot_of_a_grid_from_zero(client: TestClient) -> None:
    grid = {"start_hz": 0.0, "stop_hz": 5.0, "points": 30, "spacing": "linear"}
    r = client.post("/v1/predict", json={"grid": grid}, headers={"Accept": "image/svg+xml"})
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(r.content)
    assert root.tag == "{http://www.w3.org/2000/svg}svg"


@pytest.mark.parametrize(
    ("accept", "media"),
    [
        ("*/*", "application/json"),
        ("text/csv;q=0.5, application/json", "application/json"),
        ("application/json;q=0.1, text/csv", "text/csv"),
        ("image/*", "image/png"),
        ("text/html, image/svg+xml;q=0.9", "image/svg+xml"),
    ],
)
def test_accept_header_chooses_the_representation(
    client: TestClient, accept: str, media: str
) -> None:
    r = client.post("/v1/predict", json={"grid": {"points": 5}}, headers={"Accept": accept})
    assert r.status_code == 200
    assert r.headers["content-type"].split(";")[0] == media


def test_unacceptable_media_type_is_406(client: TestClient) -> None:
    r = client.post("/v1/predict", json={}, headers={"Accept": "application/xml"})
    body = assert_problem(r, 406)
    assert body["accepted"] == [
        "application/json",
        "text/csv",
        "image/png",
        "image/svg+xml",
        "application/x-uff",
    ]


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"parameters": {"alpha": -1.0}}, "parameters.alpha"),
        ({"parameters": {"xi2": 0.0}}, "parameters.xi2"),
        ({"parameters": {"beta1": -0.5}}, "parameters.beta1"),
        ({"mass": -9600.0}, "mass"),
        ({"stiffness": 0}, "stiffness"),
    ],
)
def test_unphysical_parameter_is_422_naming_the_field(
    client: TestClient, body: dict[str, object], field: str
) -> None:
    problem = assert_problem(
        client.post("/v1/predict", json=body),
        422,
        field=field,
        type="/problems/invalid-parameter",
    )
    assert problem["detail"].startswith(f"{field}: ")


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"parameters": {"alhpa": 1.0}}, "parameters.alhpa"),
        ({"parameters": {"alpha": "big"}}, "parameters.alpha"),
        ({"frequency_hz": [1.0, -2.0]}, "frequency_hz.1"),
        ({"frequency_hz": []}, "frequency_hz"),
        ({"grid": {"start_hz": 2.0, "stop_hz": 1.0}}, "grid.stop_hz"),
        ({"grid": {"start_hz": 0.0}}, "grid.spacing"),
        ({"grid": {"points": 1}}, "grid.points"),
        ({"grid": {"spacing": "cubic"}}, "grid.spacing"),
        ({"frequency_hz": [1.0], "grid": {}}, "grid"),
        ({"quantity": "force"}, "quantity"),
    ],
)
def test_invalid_request_is_422_naming_the_field(
    client: TestClient, body: dict[str, object], field: str
) -> None:
    problem = assert_problem(
        client.post("/v1/predict", json=body), 422, field=field, type="/problems/invalid-request"
    )
    assert problem["errors"][0]["field"] == field


def test_non_finite_values_are_refused(client: TestClient) -> None:
    r = client.post(
        "/v1/predict",
        content=b'{"parameters": {"alpha": NaN}}',
        headers={"Content-Type": "application/json"},
    )
    assert_problem(r, 422, field="parameters.alpha")


@pytest.mark.parametrize("content_type", ["application/json", "application/x+json"])
def test_a_start_above_the_default_stop_is_422(client: TestClient, content_type: str) -> None:
    r = client.post(
        "/v1/predict",
        content=b'{"grid": {"start_hz": 1e300}}',
        headers={"Content-Type": content_type},
    )
    problem = assert_problem(r, 422, field="grid.stop_hz")
    assert "above start_hz" in problem["detail"]


def test_malformed_json_is_422(client: TestClient) -> None:
    r = client.post(
        "/v1/predict", content=b'{"mass": ', headers={"Content-Type": "application/json"}
    )
    problem = assert_problem(r, 422)
    assert "JSON" in problem["detail"]


def test_too_many_grid_points_is_422(client: TestClient) -> None:
    r = client.post("/v1/predict", json={"grid": {"points": 100_001}})
    problem = assert_problem(r, 422, field="grid.points")
    assert "100000" in problem["detail"]


def test_point_limit_follows_the_settings(make_client: Callable[..., TestClient]) -> None:
    small = make_client(max_points=10)
    assert small.post("/v1/predict", json={"grid": {"points": 10}}).status_code == 200
    r = small.post("/v1/predict", json={"frequency_hz": [float(i) for i in range(11)]})
    assert_problem(r, 422, field="frequency_hz")


def test_peak_agrees_with_the_curve(client: TestClient) -> None:
    grid = {"start_hz": 1.0, "stop_hz": 1.4, "points": 4001, "spacing": "linear"}
    out = client.post("/v1/predict", json={"grid": grid}).json()
    assert max(out["magnitude"]) == pytest.approx(out["derived"]["peak_transmissibility"], 1e-6)
    i = int(np.argmax(out["magnitude"]))
    assert math.isclose(
        out["frequency_hz"][i], out["derived"]["resonance_frequency_hz"], rel_tol=1e-3
    )


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"frequency_hz": [1.0, 1e300]}, "frequency_hz"),
        ({"grid": {"start_hz": 1e154, "stop_hz": 1e155}}, "grid"),
        ({"stiffness": 1e-300}, "grid"),
        ({"mass": 5e-324}, "grid"),
    ],
)
def test_inputs_too_extreme_for_floats_are_refused(
    client: TestClient, body: dict[str, object], field: str
) -> None:
    problem = assert_problem(client.post("/v1/predict", json=body), 422, field=field)
    assert "not finite" in problem["detail"]


def test_a_body_that_is_not_utf8_is_400(client: TestClient) -> None:
    r = client.post(
        "/v1/predict", content=b"\xff\xfe{", headers={"Content-Type": "application/json"}
    )
    assert_problem(r, 400, title="Bad Request")


# --- the body read in one pass ---------------------------------------------------------------


@pytest.mark.parametrize("quantity", ["transmissibility", "dynamic_stiffness"])
@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"frequency_hz": [0.0, 0.3, 1.1, 7.0]},
        {"parameters": {"alpha": 2.0, "beta1": -0.2, "xi2": 1e-3}, "mass": 12000.0},
        {"grid": {"start_hz": 0.01, "stop_hz": 100.0, "points": 3000, "spacing": "log"}},
        {
            "constants": nominal_constants().as_dict(),
            "mass": 8000.0,
            "gauge_pressure_pa": 3e5,
            "constants_uncertainty": {
                "stderr": {n: 0.05 * abs(v) for n, v in nominal_constants().as_dict().items()},
                "correlation": {"names": list(CONSTANT_NAMES), "matrix": np.eye(6).tolist()},
            },
        },
    ],
    ids=[
        "defaults",
        "given frequencies",
        "given parameters",
        "a curve for the thread pool",
        "constants with their band",
    ],
)
def test_fast_json_is_the_validated_response_byte_for_byte(
    client: TestClient, quantity: str, extra: dict[str, object]
) -> None:
    import json

    from service import results
    from service.schemas import PredictRequest

    body = {"quantity": quantity, **extra}
    r = client.post("/v1/predict", json=body)
    assert r.status_code == 200
    prediction = results.predict(PredictRequest.model_validate(body))
    slow = prediction.to_json().model_dump(mode="json", exclude_none=True)
    assert json.loads(prediction.to_json_bytes()) == slow
    assert r.json() == slow


def test_the_settings_of_the_app_are_on_its_state_not_in_overrides() -> None:
    from service.app import create_app
    from service.config import Settings, resolve_settings

    settings = Settings(max_points=300)
    app = create_app(settings)
    assert resolve_settings(app) is settings and app.state.settings is settings
    assert not app.dependency_overrides
    with TestClient(app) as c:
        grid = {"start_hz": 0.1, "stop_hz": 10.0, "points": 301, "spacing": "log"}
        assert_problem(c.post("/v1/predict", json={"grid": grid}), 422)


def test_figures_beyond_float_range_are_a_422_not_a_500(client: TestClient) -> None:
    body = {"parameters": {"xi1": 1e-200, "xi2": 1e-200}}
    problem = assert_problem(client.post("/v1/predict", json=body), 422)
    assert "not finite" in problem["detail"]


@pytest.mark.parametrize(
    "body",
    [
        {},
        {"frequency_hz": [0.5, 1.0, 2.0], "quantity": "dynamic_stiffness"},
        {"parameters": {"alpha": 2.0}, "grid": {"points": 50, "spacing": "linear"}},
    ],
)
def test_json_bodies_are_parsed_once_by_pydantic(
    client: TestClient, body: dict[str, object], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Any JSON media type is validated from the raw bytes in one pass, with one answer."""
    parsed: list[bytes] = []

    class Counted(PredictRequest):
        @classmethod
        def model_validate_json(cls, data: str | bytes | bytearray, **kw: Any) -> Any:
            parsed.append(bytes(data, "utf-8") if isinstance(data, str) else bytes(data))
            return PredictRequest.model_validate_json(data, **kw)

    monkeypatch.setattr(predict_route, "PredictRequest", Counted)
    raw = json.dumps(body).encode()
    plain = client.post("/v1/predict", content=raw, headers={"Content-Type": "application/json"})
    other = client.post("/v1/predict", content=raw, headers={"Content-Type": "application/x+json"})
    assert parsed == [raw, raw]
    assert plain.status_code == other.status_code == 200
    assert plain.content == other.content
    assert plain.headers["content-type"] == other.headers["content-type"]


def test_invalid_bodies_get_one_answer_whatever_the_json_media_type(client: TestClient) -> None:
    raw = b'{"parameters": {"alpha": -1}, "grid": {"points": 1}}'
    for content_type in ("application/json", "application/x+json"):
        r = client.post("/v1/predict", content=raw, headers={"Content-Type": content_type})
        assert_problem(r, 422, type="/problems/invalid-request")
    fast, standard = (
        client.post("/v1/predict", content=raw, headers={"Content-Type": t}).json()
        for t in ("application/json", "application/x+json")
    )
    assert fast == standard

"""The OpenAPI document declares every answer; the docs work offline."""

from __future__ import annotations

import re
from types import ModuleType
from typing import Any

import pytest
from fastapi.routing import APIRoute
from fastapi.testclient import TestClient
from pydantic import BaseModel

from fitting import FitOptions
from service.app import create_app
from service.load_case_schemas import LoadCasesRequest
from service.routes import (
    air_spring,
    batches,
    fit_jobs,
    health,
    identify,
    load_cases,
    measurements,
    model,
    predict,
    problems,
    sweep,
)
from service.schemas import (
    AirSpringToDataRequest,
    AirSpringToModelRequest,
    IdentifyRequest,
    PredictRequest,
    SweepRequest,
)
from service.store_schemas import MeasurementCreate

PROBLEM_REF = {"$ref": "#/components/schemas/Problem"}
LOAD_CASES = ("/v1/identify/load-cases", "/v1/identify/load-cases/upload")
FITS = ("/v1/identify", "/v1/identify/upload", *LOAD_CASES)
CURVES = ("/v1/predict", "/v1/sweep", *FITS)
POOLED = FITS


@pytest.fixture(scope="module")
def spec() -> dict[str, Any]:
    with TestClient(create_app()) as client:
        body: dict[str, Any] = client.get("/openapi.json").json()
    return body


def _operations(spec: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    return [(p, m, op) for p, ops in spec["paths"].items() for m, op in ops.items()]


def test_paths_and_methods(spec: dict[str, Any]) -> None:
    found = {(p, m) for p, m, _ in _operations(spec)}
    assert found == {
        ("/healthz", "get"),
        ("/readyz", "get"),
        ("/metrics", "get"),
        ("/problems/{name}", "get"),
        ("/v1/model", "get"),
        ("/v1/predict", "post"),
        ("/v1/sweep", "post"),
        ("/v1/air-spring", "post"),
        ("/v1/identify", "post"),
        ("/v1/identify/upload", "post"),
        ("/v1/identify/load-cases", "post"),
        ("/v1/identify/load-cases/upload", "post"),
        ("/v1/measurements", "post"),
        ("/v1/measurements", "get"),
        ("/v1/measurements/{measurement_id}", "get"),
        ("/v1/measurements/{measurement_id}", "delete"),
        ("/v1/fits", "post"),
        ("/v1/fits/load-cases", "post"),
        ("/v1/fits/load-cases/upload", "post"),
        ("/v1/fits", "get"),
        ("/v1/fits/{fit_id}", "get"),
        ("/v1/fits/{fit_id}", "delete"),
        ("/v1/fits/{fit_id}/cancel", "post"),
        ("/v1/fits/{fit_id}/events", "get"),
        ("/v1/batches", "post"),
        ("/v1/batches/{batch_id}", "get"),
        ("/v1/batches/{batch_id}/retry", "post"),
        ("/v1/batches/{batch_id}/summary", "get"),
    }


#: The answers of the stored resources, beyond 401, 422 and 500 (every one's).
STORED = {
    ("/v1/measurements", "post"): {"200", "201", "400", "413", "503"},
    ("/v1/measurements", "get"): {"200"},
    ("/v1/measurements/{measurement_id}", "get"): {"200", "404", "406"},
    ("/v1/measurements/{measurement_id}", "delete"): {"204", "404"},
    ("/v1/fits", "post"): {"201", "202", "400", "404", "413", "429", "503"},
    ("/v1/fits/load-cases", "post"): {"201", "202", "400", "413", "429", "503"},
    ("/v1/fits/load-cases/upload", "post"): {"201", "202", "400", "413", "429", "503"},
    ("/v1/fits", "get"): {"200"},
    ("/v1/fits/{fit_id}", "get"): {"200", "404", "406", "409", "503"},
    ("/v1/fits/{fit_id}", "delete"): {"204", "404", "409"},
    ("/v1/fits/{fit_id}/cancel", "post"): {"200", "404", "409"},
    ("/v1/fits/{fit_id}/events", "get"): {"200", "404"},
    ("/v1/batches", "post"): {"202", "400", "413", "429", "503"},
    ("/v1/batches/{batch_id}", "get"): {"200", "404"},
    ("/v1/batches/{batch_id}/retry", "post"): {"200", "404", "429"},
    ("/v1/batches/{batch_id}/summary", "get"): {"200", "404", "406"},
}


def test_the_stored_resources_declare_their_answers(spec: dict[str, Any]) -> None:
    for (path, method), statuses in STORED.items():
        responses = spec["paths"][path][method]["responses"]
        assert set(responses) == statuses | {"401", "422", "500"}, (path, method)
        for status, response in responses.items():
            if int(status) >= 400:
                assert response["content"] == {"application/problem+json": {"schema": PROBLEM_REF}}
    assert "Retry-After" in spec["paths"]["/v1/fits"]["post"]["responses"]["429"]["headers"]


def test_error_answers_are_problem_json(spec: dict[str, Any]) -> None:
    assert "Problem" in spec["components"]["schemas"]
    for path, method, op in _operations(spec):
        if (path, method) in STORED:
            continue
        expected = {"200", "500"}
        if path.startswith("/v1/") or path == "/metrics":
            expected |= {"401"}
        if method == "post":
            expected |= {"400", "413", "422"}
        if path in CURVES:
            expected |= {"406"}
        if path in POOLED:
            expected |= {"503"}
        if path == "/problems/{name}":
            expected |= {"404", "406"}
        if path == "/readyz":
            expected |= {"503"}  # not ready: the same Readiness document, not a problem
            readiness = op["responses"]["503"]["content"]["application/json"]["schema"]
            assert readiness == {"$ref": "#/components/schemas/Readiness"}
        assert set(op["responses"]) == expected, (path, method)
        for status, response in op["responses"].items():
            if status != "200" and (path, status) != ("/readyz", "503"):
                assert response["content"] == {"application/problem+json": {"schema": PROBLEM_REF}}
    unauthorized = spec["paths"]["/v1/model"]["get"]["responses"]["401"]
    assert "WWW-Authenticate" in unauthorized["headers"]
    for path in POOLED:
        busy = spec["paths"][path]["post"]["responses"]["503"]
        assert "Retry-After" in busy["headers"]


def test_curve_routes_declare_csv_and_images(spec: dict[str, Any]) -> None:
    for path in CURVES:
        content = spec["paths"][path]["post"]["responses"]["200"]["content"]
        offered = {"application/json", "text/csv", "image/png", "image/svg+xml"}
        if path != "/v1/sweep":  # a transmissibility, also as UFF 58
            offered.add("application/x-uff")
        assert set(content) == offered


@pytest.mark.parametrize(
    "module",
    [
        health,
        problems,
        model,
        predict,
        sweep,
        air_spring,
        identify,
        load_cases,
        measurements,
        fit_jobs,
        batches,
    ],
)
def test_summaries_are_the_one_line_docstrings(spec: dict[str, Any], module: ModuleType) -> None:
    assert module.router.routes
    for route in module.router.routes:
        assert isinstance(route, APIRoute)
        doc = (route.endpoint.__doc__ or "").strip()
        assert doc and "\n" not in doc
        path = route.path if module in (health, problems) else "/v1" + route.path
        (method,) = route.methods
        assert spec["paths"][path][method.lower()]["summary"] == doc


def test_one_tag_per_resource(spec: dict[str, Any]) -> None:
    tags = {path: op["tags"] for path, _, op in _operations(spec)}
    assert tags == {
        "/healthz": ["health"],
        "/readyz": ["health"],
        "/metrics": ["metrics"],
        "/problems/{name}": ["problems"],
        "/v1/model": ["model"],
        "/v1/predict": ["predict"],
        "/v1/sweep": ["sweep"],
        "/v1/air-spring": ["air spring"],
        "/v1/identify": ["identify"],
        "/v1/identify/upload": ["identify"],
        "/v1/identify/load-cases": ["identify"],
        "/v1/identify/load-cases/upload": ["identify"],
        "/v1/measurements": ["measurements"],
        "/v1/measurements/{measurement_id}": ["measurements"],
        "/v1/fits": ["fits"],
        "/v1/fits/load-cases": ["fits"],
        "/v1/fits/load-cases/upload": ["fits"],
        "/v1/fits/{fit_id}": ["fits"],
        "/v1/fits/{fit_id}/cancel": ["fits"],
        "/v1/fits/{fit_id}/events": ["fits"],
        "/v1/batches": ["batches"],
        "/v1/batches/{batch_id}": ["batches"],
        "/v1/batches/{batch_id}/retry": ["batches"],
        "/v1/batches/{batch_id}/summary": ["batches"],
    }


def test_every_request_body_has_an_example(spec: dict[str, Any]) -> None:
    schemas = spec["components"]["schemas"]
    for path, method, op in _operations(spec):
        if method != "post" or path.endswith("/upload") or "requestBody" not in op:
            continue  # an upload, or a POST without a body (/v1/fits/{fit_id}/cancel)
        if "application/json" not in op["requestBody"]["content"]:
            assert path == "/v1/batches"  # files only
            continue
        content = op["requestBody"]["content"]["application/json"]
        schema = content["schema"]
        refs = [s["$ref"] for s in schema.get("oneOf", [schema])]
        for ref in refs:
            name = ref.rsplit("/", 1)[-1]
            assert schemas[name].get("examples"), (path, name)


REQUEST_MODELS: list[tuple[str, type[BaseModel]]] = [
    ("/v1/predict", PredictRequest),
    ("/v1/sweep", SweepRequest),
    ("/v1/air-spring", AirSpringToModelRequest),
    ("/v1/air-spring", AirSpringToDataRequest),
    ("/v1/identify", IdentifyRequest),
    ("/v1/identify/load-cases", LoadCasesRequest),
    ("/v1/measurements", MeasurementCreate),
]


@pytest.mark.parametrize(("path", "model"), REQUEST_MODELS)
def test_every_example_is_accepted(client: TestClient, path: str, model: type[BaseModel]) -> None:
    extra = model.model_config.get("json_schema_extra")
    assert isinstance(extra, dict)
    for example in extra["examples"]:  # type: ignore[union-attr]
        r = client.post(path, json=example)
        assert r.status_code in (200, 201), (example, r.text)


def test_upload_form_fields_are_documented(spec: dict[str, Any]) -> None:
    body = spec["paths"]["/v1/identify/upload"]["post"]["requestBody"]
    (media,) = body["content"]
    assert media == "multipart/form-data"
    ref = body["content"][media]["schema"]["$ref"].rsplit("/", 1)[-1]
    form = spec["components"]["schemas"][ref]
    assert set(form["required"]) == {"file", "mass", "stiffness"}
    fields = {"file", "mass", "stiffness", "fixed", "bounds", "columns", "averages", "options",
              "sample_rate_hz", "segment_s", "overlap", "estimator", "record", "response",
              "reference", "quantity"}  # fmt: skip
    assert set(form["properties"]) == fields
    for name, prop in form["properties"].items():
        assert prop.get("description"), name


def test_fit_options_are_documented_with_an_example(spec: dict[str, Any]) -> None:
    options = spec["components"]["schemas"]["FitOptionsIn"]
    assert options["examples"]
    every_other_option = set(FitOptions.__dataclass_fields__) - {"fixed", "bounds"}
    assert set(options["properties"]) == every_other_option
    for name, prop in options["properties"].items():
        assert prop.get("description"), name
    request = spec["components"]["schemas"]["IdentifyRequest"]
    assert set(request["required"]) == {"measurement", "mass", "stiffness"}


def test_docs_are_served_without_a_cdn(client: TestClient) -> None:
    page = client.get("/docs")
    assert page.status_code == 200
    assert page.headers["content-type"].startswith("text/html")
    sources = re.findall(r'(?:src|href)="([^"]+)"', page.text)
    assert sources and not [s for s in sources if s.startswith(("http:", "https:", "//"))]
    js = [s for s in sources if s.endswith("swagger-ui-bundle.js")]
    css = [s for s in sources if s.endswith(".css")]
    assert js and css
    for asset in js + css:
        r = client.get(asset)
        assert r.status_code == 200 and len(r.content) > 10_000
    assert "/openapi.json" in page.text


def test_operation_ids_are_short_snake_case_names(spec: dict[str, Any]) -> None:
    ids = {(path, method): op["operationId"] for path, method, op in _operations(spec)}
    assert ids == {
        ("/healthz", "get"): "health",
        ("/readyz", "get"): "ready",
        ("/metrics", "get"): "metrics",
        ("/problems/{name}", "get"): "describe_problem",
        ("/v1/model", "get"): "describe_model",
        ("/v1/predict", "post"): "predict",
        ("/v1/sweep", "post"): "sweep",
        ("/v1/air-spring", "post"): "air_spring",
        ("/v1/identify", "post"): "identify",
        ("/v1/identify/upload", "post"): "identify_upload",
        ("/v1/identify/load-cases", "post"): "identify_load_cases",
        ("/v1/identify/load-cases/upload", "post"): "identify_load_cases_upload",
        ("/v1/measurements", "post"): "create_measurement",
        ("/v1/measurements", "get"): "list_measurements",
        ("/v1/measurements/{measurement_id}", "get"): "get_measurement",
        ("/v1/measurements/{measurement_id}", "delete"): "delete_measurement",
        ("/v1/fits", "post"): "create_fit",
        ("/v1/fits/load-cases", "post"): "create_load_case_fit",
        ("/v1/fits/load-cases/upload", "post"): "create_load_case_fit_upload",
        ("/v1/fits", "get"): "list_fits",
        ("/v1/fits/{fit_id}", "get"): "get_fit",
        ("/v1/fits/{fit_id}", "delete"): "delete_fit",
        ("/v1/fits/{fit_id}/cancel", "post"): "cancel_fit",
        ("/v1/fits/{fit_id}/events", "get"): "fit_events",
        ("/v1/batches", "post"): "create_batch",
        ("/v1/batches/{batch_id}", "get"): "get_batch",
        ("/v1/batches/{batch_id}/retry", "post"): "retry_batch",
        ("/v1/batches/{batch_id}/summary", "get"): "batch_summary",
    }


def test_the_multipart_body_has_a_name_of_its_own(spec: dict[str, Any]) -> None:
    schemas = spec["components"]["schemas"]
    assert not [name for name in schemas if name.startswith("Body_")]
    form = schemas["IdentifyUploadForm"]
    assert form["title"] == "IdentifyUploadForm"
    assert {"file", "mass", "stiffness"} <= set(form["required"])
    body = spec["paths"]["/v1/identify/upload"]["post"]["requestBody"]["content"]
    assert body["multipart/form-data"]["schema"] == {
        "$ref": "#/components/schemas/IdentifyUploadForm"
    }
    cases = schemas["LoadCasesUploadForm"]
    assert {"file", "cases"} <= set(cases["required"])
    body = spec["paths"]["/v1/identify/load-cases/upload"]["post"]["requestBody"]["content"]
    assert body["multipart/form-data"]["schema"] == {
        "$ref": "#/components/schemas/LoadCasesUploadForm"
    }
    stored = schemas["LoadCaseFitUploadForm"]
    assert {"file", "cases"} <= set(stored["required"]) and "labels" in stored["properties"]
    assert set(cases["properties"]) | {"labels"} == set(stored["properties"])

"""POST /v1/identify/load-cases: the constants of one air spring from its load cases."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from model import SuspensionParameters, transmissibility
from model.load_constants import CONSTANT_NAMES, constants_from_parameters, parameters_at_load
from tests.service.problem import assert_problem

F = np.geomspace(0.1, 10.0, 120)
TRUTH = constants_from_parameters(
    SuspensionParameters(mass=9600.0, stiffness=1.2e6), gauge_pressure_pa=4e5
)


def _case(mass: float, gauge_pa: float, label: str) -> dict[str, Any]:
    h = transmissibility(parameters_at_load(TRUTH, mass=mass, gauge_pressure_pa=gauge_pa), F)
    measurement = {
        "frequency_hz": F.tolist(),
        "magnitude": np.abs(h).tolist(),
        "phase_deg": np.degrees(np.angle(h)).tolist(),
    }
    return {"measurement": measurement, "mass": mass, "gauge_pressure_pa": gauge_pa,
            "label": label}  # fmt: skip


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    return make_client(workers=1)


def test_two_loads_give_the_constants_and_each_k(client: TestClient) -> None:
    body = {"cases": [_case(9600.0, 4e5, "laden"), _case(6000.0, 2.5e5, "tare")],
            "options": {"max_starts": 128}}  # fmt: skip
    r = client.post("/v1/identify/load-cases", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    for name in CONSTANT_NAMES:
        assert out["constants"][name]["value"] == pytest.approx(getattr(TRUTH, name), rel=1e-5)
    assert [c["label"] for c in out["cases"]] == ["laden", "tare"]
    assert out["cases"][0]["stiffness"]["value"] == pytest.approx(1.2e6, rel=1e-5)
    assert out["provenance"]["intervals"] == "profile"


def test_one_pressure_is_422_not_identifiable(client: TestClient) -> None:
    r = client.post("/v1/identify/load-cases", json={"cases": [_case(9600.0, 4e5, "laden")]})
    problem = assert_problem(r, 422, type="/problems/not-identifiable")
    assert "another gauge pressure" in problem["detail"]


def test_a_bad_value_names_the_case_and_field(client: TestClient) -> None:
    second = _case(6000.0, 2.5e5, "tare")
    second["measurement"]["magnitude"][3] = -1.0
    r = client.post("/v1/identify/load-cases", json={"cases": [_case(9600.0, 4e5, "a"), second]})
    problem = assert_problem(r, 422, type="/problems/invalid-measurement")
    assert problem["field"] == "cases.1.measurement.magnitude" and problem["index"] == 3


def test_a_schema_error_names_the_case(client: TestClient) -> None:
    bad = _case(6000.0, 2.5e5, "tare") | {"mass": -5}
    r = client.post("/v1/identify/load-cases", json={"cases": [_case(9600.0, 4e5, "a"), bad]})
    problem = assert_problem(r, 422, type="/problems/invalid-request")
    assert problem["field"] == "cases.1.mass"


def test_points_of_all_cases_count_against_the_cap(make_client: Callable[..., TestClient]) -> None:
    client = make_client(workers=1, max_points=200)
    body = {"cases": [_case(9600.0, 4e5, "a"), _case(6000.0, 2.5e5, "b")]}
    problem = assert_problem(client.post("/v1/identify/load-cases", json=body), 422)
    assert problem["field"].startswith("cases.1.measurement")


def test_the_time_budget_is_the_services_at_most(client: TestClient) -> None:
    cases = [_case(9600.0, 4e5, "laden"), _case(6000.0, 2.5e5, "tare")]
    body = {"cases": cases, "options": {"max_starts": 64}}
    out = client.post("/v1/identify/load-cases", json=body).json()
    assert out["converged"] and out["provenance"]["time_budget_s"] == 10.0  # the setting's
    body["options"] |= {"time_budget_s": 3600}
    assert (
        client.post("/v1/identify/load-cases", json=body).json()["provenance"]["time_budget_s"]
        == 10.0
    )  # lowered to it
    body["options"] |= {"time_budget_s": 1e-3}
    short = client.post("/v1/identify/load-cases", json=body).json()
    assert not short["converged"] and "time budget" in short["warnings"][0]
    body["options"] |= {"time_budget_s": 0}
    r = client.post("/v1/identify/load-cases", json=body)
    assert_problem(r, 422)
    assert "options.time_budget_s" in r.text


def test_a_prior_on_a_constant_is_applied_and_one_on_a_fixed_constant_is_named(
    client: TestClient,
) -> None:
    cases = [_case(9600.0, 4e5, "laden"), _case(6000.0, 2.5e5, "tare")]
    slope = TRUTH.area_slope_m
    priors = {"area_slope_m": [slope, 0.01 * slope]}
    body = {"cases": cases, "options": {"max_starts": 64, "intervals": "wald", "priors": priors}}
    out = client.post("/v1/identify/load-cases", json=body).json()
    assert out["statistics"]["n_priors"] == 1
    assert out["provenance"]["priors"] == {"area_slope_m": [slope, 0.01 * slope]}
    assert out["constants"]["area_slope_m"]["value"] == pytest.approx(slope, rel=1e-6)
    body["fixed"] = {"area_slope_m": slope}
    problem = assert_problem(client.post("/v1/identify/load-cases", json=body), 422)
    assert problem["field"] == "options.priors.area_slope_m" and "fixed" in problem["detail"]
    body.pop("fixed")
    body["options"]["priors"] = {"area_slope_m": [slope, -1.0]}
    problem = assert_problem(client.post("/v1/identify/load-cases", json=body), 422)
    assert problem["field"].startswith("options.priors.area_slope_m")

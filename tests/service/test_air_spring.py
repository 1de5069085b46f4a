"""POST /v1/air-spring: the physical mapping of eq. (1)-(4), both ways."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from model import AirSpringData, air_spring_data_from_model, model_from_air_spring
from tests.service.problem import assert_problem

DATA = {
    "effective_area_m2": 0.25,
    "gauge_pressure_pa": 5e5,
    "bag_volume_m3": 0.1,
    "reservoir_volume_m3": 0.2,
    "rubber_stiffness_n_per_m": 4e6,
    "area_slope_m": 0.05,
}


def test_to_model_is_the_model_mapping(client: TestClient) -> None:
    out = client.post("/v1/air-spring", json={"direction": "to_model", **DATA}).json()
    expected = model_from_air_spring(AirSpringData(**DATA)).as_dict()
    assert out == {"direction": "to_model", **expected}
    assert set(out) == {
        "direction",
        "stiffness",
        "alpha",
        "beta1",
        "beta2",
        "k_aux",
        "k1",
        "supported_mass_kg",
    }


def test_ambient_pressure_and_index_are_used(client: TestClient) -> None:
    given = {**DATA, "ambient_pressure_pa": 0.9e5, "polytropic_index": 1.0}
    out = client.post("/v1/air-spring", json={"direction": "to_model", **given}).json()
    assert out["stiffness"] == pytest.approx(0.25**2 * (5e5 + 0.9e5) * 1.0 / 0.1)


def test_round_trip(client: TestClient) -> None:
    forward = client.post("/v1/air-spring", json={"direction": "to_model", **DATA}).json()
    back = client.post(
        "/v1/air-spring",
        json={
            "direction": "to_air_spring",
            **{k: forward[k] for k in ("stiffness", "alpha", "beta1", "beta2")},
            "effective_area_m2": DATA["effective_area_m2"],
            "gauge_pressure_pa": DATA["gauge_pressure_pa"],
        },
    ).json()
    assert back["direction"] == "to_air_spring"
    for name in ("bag_volume_m3", "reservoir_volume_m3", "rubber_stiffness_n_per_m"):
        assert back[name] == pytest.approx(DATA[name], rel=1e-12)
    assert back["area_slope_m"] == pytest.approx(DATA["area_slope_m"], rel=1e-12)
    expected = air_spring_data_from_model(
        stiffness=forward["stiffness"],
        alpha=forward["alpha"],
        beta1=forward["beta1"],
        beta2=forward["beta2"],
        effective_area_m2=0.25,
        gauge_pressure_pa=5e5,
    )
    assert back == {"direction": "to_air_spring", **expected.as_dict()}


@pytest.mark.parametrize(
    ("body", "field", "kind"),
    [
        ({"direction": "to_model", **DATA, "bag_volume_m3": -0.1}, "bag_volume_m3", "parameter"),
        ({"direction": "to_model", **DATA, "gauge_pressure_pa": 0}, "gauge_pressure_pa", None),
        (
            {"direction": "to_model", **{k: v for k, v in DATA.items() if k != "bag_volume_m3"}},
            "bag_volume_m3",
            "request",
        ),
        ({"direction": "to_model", **DATA, "colour": "red"}, "colour", "request"),
        ({"direction": "sideways", **DATA}, "direction", "request"),
        ({**DATA}, "direction", "request"),
        (
            {
                "direction": "to_air_spring",
                "stiffness": 1.2e6,
                "alpha": -0.6,
                "beta1": 0.1,
                "beta2": 4.0,
                "effective_area_m2": 0.25,
                "gauge_pressure_pa": 5e5,
            },
            "alpha",
            "parameter",
        ),
    ],
)
def test_invalid_input_is_422_naming_the_field(
    client: TestClient, body: dict[str, object], field: str, kind: str | None
) -> None:
    problem = assert_problem(client.post("/v1/air-spring", json=body), 422, field=field)
    if kind:
        assert problem["type"] == f"/problems/invalid-{kind}"


def test_schema_says_which_pressure_each_term_uses(client: TestClient) -> None:
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    for name in ("AirSpringToModelRequest", "AirSpringToDataRequest"):
        text = schemas[name]["properties"]["gauge_pressure_pa"]["description"]
        assert "gauge pressure" in text and "absolute pressure" in text


# The body schemathesis found: k and k_aux overflowed to inf, which the JSON sent as null.
OVERFLOWING = {
    "direction": "to_model",
    "effective_area_m2": 1e40,
    "gauge_pressure_pa": 8e229,
    "bag_volume_m3": 5e-20,
    "reservoir_volume_m3": 5e-20,
    "rubber_stiffness_n_per_m": 4e6,
}


def test_overflowing_stiffness_is_422_naming_the_field(client: TestClient) -> None:
    r = client.post("/v1/air-spring", json=OVERFLOWING)
    problem = assert_problem(r, 422, type="/problems/invalid-parameter", field="gauge_pressure_pa")
    assert "null" not in r.text
    detail = problem["detail"]
    assert detail.startswith("gauge_pressure_pa: the stiffness k = A_ef^2 p n / V overflows")
    assert "gauge pressure 8e+229 Pa" in detail and "bag volume 5e-20 m^3" in detail
    assert "non-finite" in detail


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"direction": "to_model", **DATA, "reservoir_volume_m3": 1e-310}, "reservoir_volume_m3"),
        ({"direction": "to_model", **DATA, "effective_area_m2": 1e-200}, "effective_area_m2"),
        ({"direction": "to_model", **DATA, "area_slope_m": -1e305}, "area_slope_m"),
        (
            {
                "direction": "to_air_spring",
                "stiffness": 1.2e6,
                "alpha": 1e-310,
                "beta1": 0.1,
                "beta2": 4.0,
                "effective_area_m2": 0.25,
                "gauge_pressure_pa": 5e5,
            },
            "alpha",
        ),
        (
            {
                "direction": "to_air_spring",
                "stiffness": 1.2e6,
                "alpha": 0.6,
                "beta1": 1e305,
                "beta2": 4.0,
                "effective_area_m2": 0.25,
                "gauge_pressure_pa": 5e5,
            },
            "beta1",
        ),
    ],
)
def test_results_that_are_not_finite_are_422_never_null(
    client: TestClient, body: dict[str, object], field: str
) -> None:
    r = client.post("/v1/air-spring", json=body)
    assert_problem(r, 422, type="/problems/invalid-parameter", field=field)


def test_schema_declares_finite_positive_results(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    schemas = spec["components"]["schemas"]
    for name, signed in (
        ("AirSpringModelResponse", {"beta1", "k1"}),
        ("AirSpringDataResponse", {"area_slope_m"}),
    ):
        for field, prop in schemas[name]["properties"].items():
            if field != "direction":
                assert (prop.get("exclusiveMinimum") == 0) == (field not in signed), (name, field)
    responses = spec["paths"]["/v1/air-spring"]["post"]["responses"]
    assert "not a finite number" in responses["422"]["description"]

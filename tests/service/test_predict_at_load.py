"""POST /v1/predict and airspring predict with the air spring's constants at a load."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from fitting.load_case_band import Z95, curve_band
from model import ParameterError, transmissibility
from model.load_constants import CONSTANT_NAMES, parameters_at_load
from service.cli import app
from service.load_case_example import nominal_constants
from tests.service.problem import assert_problem

CONSTANTS = nominal_constants().as_dict()
AT_LOAD = {"constants": CONSTANTS, "mass": 8000.0, "gauge_pressure_pa": 3.3e5}
UNCERTAINTY = {
    "stderr": {n: 0.05 * abs(v) for n, v in CONSTANTS.items()},
    "correlation": {"names": list(CONSTANT_NAMES), "matrix": np.eye(6).tolist()},
}
runner = CliRunner()


def test_constants_at_a_load_give_the_model_of_that_load(client: TestClient) -> None:
    out = client.post("/v1/predict", json=AT_LOAD).json()
    params = parameters_at_load(nominal_constants(), mass=8000.0, gauge_pressure_pa=3.3e5)
    assert out["stiffness"] == pytest.approx(params.stiffness, rel=1e-12)
    assert out["parameters"] == pytest.approx(params.dimensionless(), rel=1e-12)
    h = transmissibility(params, out["frequency_hz"])
    np.testing.assert_allclose(out["magnitude"], np.abs(h), rtol=1e-12)
    assert "magnitude_db_low" not in out  # no uncertainty given, no band


def test_with_their_uncertainty_the_answer_carries_the_95_band(client: TestClient) -> None:
    out = client.post("/v1/predict", json={**AT_LOAD, "constants_uncertainty": UNCERTAINTY})
    body = out.json()
    cov = np.diag([0.05**2] * 6)
    sd_mod, sd_arg = curve_band(
        nominal_constants(), cov, mass=8000.0, gauge_pressure_pa=3.3e5,
        frequency_hz=body["frequency_hz"],
    )  # fmt: skip
    db = np.asarray(body["magnitude_db"])
    np.testing.assert_allclose(
        np.asarray(body["magnitude_db_high"]) - db, 20 * np.log10(np.e) * Z95 * sd_mod, rtol=1e-9
    )
    np.testing.assert_allclose(
        db - np.asarray(body["magnitude_db_low"]), 20 * np.log10(np.e) * Z95 * sd_mod, rtol=1e-9
    )
    np.testing.assert_allclose(
        np.asarray(body["phase_deg_high"]) - body["phase_deg"], np.degrees(Z95 * sd_arg), rtol=1e-9
    )
    csv = client.post(
        "/v1/predict",
        json={**AT_LOAD, "constants_uncertainty": UNCERTAINTY},
        headers={"accept": "text/csv"},
    ).text
    header = next(line for line in csv.splitlines() if not line.startswith("#"))
    assert header.endswith("magnitude_db_low,magnitude_db_high,phase_deg_low,phase_deg_high")
    stiffness = client.post(
        "/v1/predict",
        json={**AT_LOAD, "constants_uncertainty": UNCERTAINTY, "quantity": "dynamic_stiffness"},
    ).json()
    assert np.all(
        np.asarray(stiffness["dynamic_stiffness_n_per_m_low"])
        < np.asarray(stiffness["dynamic_stiffness_n_per_m_high"])
    )


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ({**AT_LOAD, "stiffness": 1e6}, "constants", "not both: stiffness given too"),
        ({**AT_LOAD, "parameters": {"alpha": 1.0}}, "constants", "not both: parameters"),
        ({"constants": CONSTANTS, "mass": 8000.0}, "gauge_pressure_pa", "required"),
        ({"gauge_pressure_pa": 3e5}, "gauge_pressure_pa", "with constants only"),
        ({"constants_uncertainty": UNCERTAINTY}, "constants_uncertainty", "with constants only"),
        (
            {**AT_LOAD, "constants": {**CONSTANTS, "area_slope_m": -50.0}},
            "constants",
            "at this load",
        ),
        (
            {**AT_LOAD, "constants_uncertainty": {**UNCERTAINTY, "correlation": {
                "names": list(CONSTANT_NAMES), "matrix": (-np.eye(6)).tolist()}}},
            "constants_uncertainty.correlation.matrix",
            "ones on its diagonal",
        ),
        (
            {**AT_LOAD, "constants": {**CONSTANTS, "area_slope_m": 0.0},
             "constants_uncertainty": UNCERTAINTY},
            "constants_uncertainty.stderr.area_slope_m",
            "is 0: its relative error",
        ),
        (
            {**AT_LOAD, "constants_uncertainty": {**UNCERTAINTY, "stderr": {
                n: 1e300 for n in CONSTANT_NAMES}}},
            "constants_uncertainty.stderr",
            "not finite",
        ),
        (
            {**AT_LOAD, "sharing": {"rubber_stiffness_n_per_m": "proportional_to_pressure"}},
            "sharing.rubber_stiffness_n_per_m",
            "no value at a load",
        ),
    ],
)  # fmt: skip
def test_a_conflict_or_a_missing_load_is_a_422_naming_the_field(
    client: TestClient, body: dict[str, Any], field: str, words: str
) -> None:
    problem = assert_problem(client.post("/v1/predict", json=body), 422, field=field)
    assert words in problem["detail"]


def test_a_pressure_scaled_orifice_damping_is_scaled_at_the_load(client: TestClient) -> None:
    scaled = {"orifice_damping_n_s_per_m": "proportional_to_pressure"}
    out = client.post("/v1/predict", json={**AT_LOAD, "sharing": scaled}).json()
    plain = client.post("/v1/predict", json=AT_LOAD).json()
    ratio = (3.3e5 + 101325.0) / 101325.0
    assert out["parameters"]["xi1"] == pytest.approx(plain["parameters"]["xi1"] * ratio)
    per_case = {"rubber_stiffness_n_per_m": "per_case"}
    assert_problem(client.post("/v1/predict", json={**AT_LOAD, "sharing": per_case}), 422)


def test_a_constant_missing_is_named(client: TestClient) -> None:
    constants = {k: v for k, v in CONSTANTS.items() if k != "rubber_stiffness_n_per_m"}
    body = {**AT_LOAD, "constants": constants}
    assert_problem(
        client.post("/v1/predict", json=body), 422, field="constants.rubber_stiffness_n_per_m"
    )


@pytest.fixture(scope="module")
def fitted_campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("campaign")
    assert runner.invoke(app, ["example", "--cases", str(folder)]).exit_code == 0
    done = runner.invoke(app, ["fit-cases", str(folder / "manifest.csv"), "--json"])
    assert done.exit_code == 0, done.output
    (folder / "result.json").write_text(done.stdout)
    return folder


def test_cli_predicts_from_a_load_case_result_with_its_band(fitted_campaign: Path) -> None:
    result = fitted_campaign / "result.json"
    args = ["predict", "--constants", str(result), "--mass", "8000", "--pressure", "3.3e5"]
    out = json.loads(runner.invoke(app, args).stdout)
    truth = parameters_at_load(nominal_constants(), mass=8000.0, gauge_pressure_pa=3.3e5)
    h = np.abs(transmissibility(truth, out["frequency_hz"]))
    db = 20 * np.log10(h)
    inside = (np.asarray(out["magnitude_db_low"]) <= db) & (db <= out["magnitude_db_high"])
    assert inside.mean() > 0.8  # the band of a good fit holds the true curve
    plain = runner.invoke(app, [*args[:2], str(fitted_campaign / "truth.json"), *args[3:]])
    assert plain.exit_code == 0 and "magnitude_db_low" not in json.loads(plain.stdout)
    assert json.loads(plain.stdout)["stiffness"] == pytest.approx(truth.stiffness)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--mass", "8000"], "error: --constants: needs --mass and --pressure (the load)"),
        (["--mass", "8000", "--pressure", "3e5", "--stiffness", "1e6"], "not both"),
    ],
)
def test_cli_refuses_a_partial_load_in_one_line(
    fitted_campaign: Path, extra: list[str], message: str
) -> None:
    truth = str(fitted_campaign / "truth.json")
    done = runner.invoke(app, ["predict", "--constants", truth, *extra])
    assert done.exit_code == 1
    assert message in done.stderr and "Traceback" not in done.output


def test_a_result_file_carries_its_ambient_pressure_and_sharing(tmp_path: Path) -> None:
    from service.constants_file import read_constants_file

    result = {
        "constants": {n: {"value": v, "stderr": None} for n, v in CONSTANTS.items()},
        "provenance": {"ambient_pressure_pa": 80000.0,
                       "sharing": {"orifice_damping_n_s_per_m": "proportional_to_pressure"}},
    }  # fmt: skip
    path = tmp_path / "result.json"
    path.write_text(json.dumps(result))
    body = read_constants_file(path)
    assert body["ambient_pressure_pa"] == 80000.0
    assert body["sharing"] == {"orifice_damping_n_s_per_m": "proportional_to_pressure"}
    assert "constants_uncertainty" not in body  # no correlation block: no band
    path.write_text(json.dumps({"constants": {n: {"stderr": 1} for n in CONSTANTS}}))
    with pytest.raises(ParameterError, match="has no 'value'"):
        read_constants_file(path)
    path.write_text(json.dumps({**result, "provenance": "odd"}))
    assert "sharing" not in read_constants_file(path)


@pytest.mark.parametrize(
    "load",
    [
        {"mass": 5e-324, "gauge_pressure_pa": 1.0},  # k and its damping underflow
        {"ambient_pressure_pa": 5e-324, "gauge_pressure_pa": 0.5},
    ],
)
def test_constants_too_extreme_for_floats_are_a_422_not_a_500(
    client: TestClient, load: dict[str, float]
) -> None:
    constants = dict.fromkeys(CONSTANT_NAMES, 1.0) | {
        "area_slope_m": 0.0,
        "bag_stiffness_per_pa_m": 5e-324,
    }
    r = client.post("/v1/predict", json={"constants": constants, **load})
    problem = assert_problem(r, 422)
    assert problem["field"] == "constants"
    assert "too extreme for floating-point arithmetic" in problem["detail"]

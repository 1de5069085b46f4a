"""POST /v1/predict with an identification's uncertainty: the 95 % band of its curve."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from fitting.curve_band import Z95, log_covariance, parameter_band
from model import DIMENSIONLESS_NAMES, SuspensionParameters
from tests.service.problem import assert_problem

EXAMPLE = Path(__file__).parents[2] / "examples" / "measurement.csv"


@pytest.fixture
def fitted(client: TestClient) -> dict[str, Any]:
    with EXAMPLE.open("rb") as f:
        r = client.post(
            "/v1/identify/upload",
            files={"file": ("m.csv", f)},
            data={"mass": "9600", "stiffness": "1.2e6"},
        )
    assert r.status_code == 200, r.text
    return dict(r.json())


def _uncertainty(result: dict[str, Any]) -> dict[str, Any]:
    """What a client copies from an identification's JSON."""
    free = result["correlation"]["names"]
    stderr = {n: result["parameters"][n]["stderr"] for n in free}
    return {"stderr": stderr, "correlation": result["correlation"]}


def test_an_identifications_uncertainty_gives_the_band_of_its_curve(
    client: TestClient, fitted: dict[str, Any]
) -> None:
    values = {n: p["value"] for n, p in fitted["parameters"].items()}
    body = {
        "parameters": values,
        "mass": 9600.0,
        "stiffness": 1.2e6,
        "parameters_uncertainty": _uncertainty(fitted),
    }
    out = client.post("/v1/predict", json=body).json()
    names, corr = fitted["correlation"]["names"], fitted["correlation"]["matrix"]
    stderr = _uncertainty(fitted)["stderr"]
    cov = log_covariance(values, stderr, names, corr, order=DIMENSIONLESS_NAMES)
    params = SuspensionParameters(**values, mass=9600.0, stiffness=1.2e6)
    sd_mod, sd_arg = parameter_band(params, cov, frequency_hz=out["frequency_hz"])
    db = np.asarray(out["magnitude_db"])
    half_db = 20 * np.log10(np.e) * Z95 * sd_mod
    np.testing.assert_allclose(np.asarray(out["magnitude_db_high"]) - db, half_db, rtol=1e-9)
    np.testing.assert_allclose(db - np.asarray(out["magnitude_db_low"]), half_db, rtol=1e-9)
    half_deg = np.degrees(Z95 * sd_arg)
    np.testing.assert_allclose(np.asarray(out["phase_deg_high"]) - out["phase_deg"], half_deg)
    # about 1 % noise on 200 points: the model curve is known to a fraction of a dB
    assert 0.005 < half_db.max() < 0.5


def test_the_band_comes_with_parameters_not_constants(
    client: TestClient, fitted: dict[str, Any]
) -> None:
    body = {
        "constants": {
            "bag_stiffness_per_pa_m": 2.4,
            "reservoir_stiffness_per_pa_m": 1.4,
            "area_slope_m": 0.25,
            "orifice_damping_n_s_per_m": 4.3e4,
            "rubber_stiffness_n_per_m": 4.7e6,
            "rubber_damping_n_s_per_m": 6.1e4,
        },
        "gauge_pressure_pa": 4e5,
        "mass": 9600.0,
        "parameters_uncertainty": _uncertainty(fitted),
    }
    assert_problem(client.post("/v1/predict", json=body), 422, field="parameters_uncertainty")
    both = {**body, "constants_uncertainty": {
        "stderr": {"area_slope_m": 0.01},
        "correlation": {"names": ["area_slope_m"], "matrix": [[1.0]]},
    }}  # fmt: skip
    problem = assert_problem(client.post("/v1/predict", json=both), 422,
                             field="parameters_uncertainty")  # fmt: skip
    assert "not both" in problem["detail"]


def test_an_unbounded_stderr_is_a_422_naming_it(client: TestClient) -> None:
    body = {
        "parameters_uncertainty": {
            "stderr": {"alpha": 0.1},
            "correlation": {"names": ["alpha", "xi1"], "matrix": [[1.0, 0.2], [0.2, 1.0]]},
        }
    }
    problem = assert_problem(
        client.post("/v1/predict", json=body), 422, field="parameters_uncertainty.stderr.xi1"
    )
    assert "finite standard error" in problem["detail"]

"""POST /v1/sweep: the paper's Figs. 3-8 as JSON, CSV and plots."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np
import pytest
from fastapi.testclient import TestClient

from model import SuspensionParameters, stiffness_sweep, transmissibility_sweep
from tests.service.problem import assert_problem


def test_values_give_the_model_sweeps(client: TestClient) -> None:
    out = client.post("/v1/sweep", json={"parameter": "alpha", "values": [0.3, 0.6, 1.0]}).json()
    f = np.geomspace(0.1, 10.0, 200)
    stiff = stiffness_sweep("alpha", [0.3, 0.6, 1.0])
    curves = transmissibility_sweep("alpha", [0.3, 0.6, 1.0], f)
    assert out["parameter"] == "alpha"
    assert out["values"] == [0.3, 0.6, 1.0]
    np.testing.assert_allclose(out["stiffness_ratio"], stiff.stiffness_ratio, rtol=1e-14)
    np.testing.assert_allclose(out["natural_frequency_hz"], stiff.natural_frequency_hz)
    np.testing.assert_allclose(out["frequency_hz"], f)
    assert len(out["curves"]) == 3
    for curve, value, h, res, peak in zip(
        out["curves"],
        curves.values,
        curves.transmissibility,
        curves.resonance_frequency_hz,
        curves.peak_transmissibility,
        strict=True,
    ):
        assert curve["value"] == value
        np.testing.assert_allclose(curve["magnitude"], np.abs(h), rtol=1e-12)
        assert curve["resonance_frequency_hz"] == pytest.approx(res, rel=1e-9)
        assert curve["peak_transmissibility"] == pytest.approx(peak, rel=1e-9)
    # Fig. 6: a larger alpha gives a higher resonance and a higher peak.
    peaks = [c["peak_transmissibility"] for c in out["curves"]]
    assert peaks == sorted(peaks)
    assert out["base"]["parameters"] == SuspensionParameters().dimensionless()


def test_range_base_and_frequencies(client: TestClient) -> None:
    body = {
        "parameter": "beta2",
        "start": 2.0,
        "stop": 8.0,
        "steps": 4,
        "base": {"parameters": {"xi1": 0.25}, "mass": 10000.0},
        "frequency_hz": [0.5, 1.0, 2.0],
    }
    out = client.post("/v1/sweep", json=body).json()
    assert out["values"] == pytest.approx([2.0, 4.0, 6.0, 8.0])
    base = SuspensionParameters(xi1=0.25, mass=10000.0)
    expected = transmissibility_sweep("beta2", out["values"], [0.5, 1.0, 2.0], base)
    np.testing.assert_allclose(
        [c["magnitude"] for c in out["curves"]], np.abs(expected.transmissibility)
    )
    assert out["base"]["mass"] == 10000.0 and out["base"]["parameters"]["xi1"] == 0.25


def test_range_defaults_to_five_steps(client: TestClient) -> None:
    out = client.post("/v1/sweep", json={"parameter": "xi1", "start": 0.1, "stop": 0.5}).json()
    assert len(out["values"]) == 5


@pytest.mark.parametrize("view", ["stiffness", "transmissibility"])
def test_plots(client: TestClient, view: str) -> None:
    body = {"parameter": "beta1", "values": [0.05, 0.1, 0.2], "plot": view, "grid": {"points": 40}}
    png = client.post("/v1/sweep", json=body, headers={"Accept": "image/png"})
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    assert png.content.startswith(b"\x89PNG\r\n\x1a\n")
    svg = client.post("/v1/sweep", json=body, headers={"Accept": "image/svg+xml"})
    assert ET.fromstring(svg.content).tag == "{http://www.w3.org/2000/svg}svg"


def test_stiffness_csv_is_one_row_per_value(client: TestClient) -> None:
    body = {"parameter": "alpha", "start": 0.1, "stop": 2.0, "steps": 39, "plot": "stiffness"}
    r = client.post("/v1/sweep", json=body, headers={"Accept": "text/csv"})
    assert r.headers["content-type"] == "text/csv; charset=utf-8"
    lines = r.text.splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert "# parameter = alpha" in comments
    assert "# beta1 = 0.1" in comments
    rows = lines[len(comments) :]
    assert rows[0] == (
        "alpha,stiffness_ratio,natural_frequency_hz,resonance_frequency_hz,peak_transmissibility"
    )
    data = np.loadtxt(rows[1:], delimiter=",")
    assert data.shape == (39, 5)
    # Fig. 3: a smaller alpha (a larger reservoir) lowers k_e.
    assert np.all(np.diff(data[:, 1]) > 0)


def test_transmissibility_csv_is_one_column_per_value(client: TestClient) -> None:
    body = {"parameter": "beta2", "values": [2.0, 8.0], "grid": {"points": 7}}
    r = client.post("/v1/sweep", json=body, headers={"Accept": "text/csv"})
    lines = r.text.splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert any(c.startswith("# beta2 = 2.0: stiffness_ratio = ") for c in comments)
    assert lines[len(comments)] == "frequency_hz,beta2=2.0,beta2=8.0"
    assert np.loadtxt(lines[len(comments) + 1 :], delimiter=",").shape == (7, 3)


@pytest.mark.parametrize(
    ("body", "field", "kind"),
    [
        ({"parameter": "mass", "values": [1.0]}, "parameter", "invalid-request"),
        ({"parameter": "alpha"}, None, "invalid-request"),
        ({"parameter": "alpha", "values": [1.0], "start": 0.1}, None, "invalid-request"),
        ({"parameter": "alpha", "values": []}, "values", "invalid-request"),
        ({"parameter": "alpha", "values": [0.5] * 201}, "values", "invalid-request"),
        ({"parameter": "alpha", "start": 0.1, "stop": 1, "steps": 201}, "steps", "invalid-request"),
        ({"parameter": "alpha", "values": [0.3, -0.6]}, "values.1", "invalid-parameter"),
        ({"parameter": "alpha", "start": -1.0, "stop": 1.0}, "start", "invalid-parameter"),
        ({"parameter": "xi2", "start": 1.0, "stop": 0.0}, "stop", "invalid-parameter"),
        (
            {"parameter": "beta1", "values": [0.1], "base": {"parameters": {"alpha": 0}}},
            "base.parameters.alpha",
            "invalid-parameter",
        ),
        ({"parameter": "beta1", "values": [0.1], "base": {"mass": -1}}, "base.mass", None),
        ({"parameter": "alpha", "values": [1.0], "plot": "bode"}, "plot", "invalid-request"),
    ],
)
def test_invalid_sweeps_are_422(
    client: TestClient, body: dict[str, object], field: str | None, kind: str | None
) -> None:
    problem = assert_problem(client.post("/v1/sweep", json=body), 422)
    assert problem.get("field") == field
    if kind:
        assert problem["type"] == f"/problems/{kind}"


def test_values_times_points_is_bounded(make_client: Callable[..., TestClient]) -> None:
    client = make_client(max_points=1000)
    ok = {"parameter": "alpha", "values": [0.5] * 5, "grid": {"points": 200}}
    assert client.post("/v1/sweep", json=ok).status_code == 200
    too_many = {"parameter": "alpha", "values": [0.5] * 6, "grid": {"points": 200}}
    problem = assert_problem(client.post("/v1/sweep", json=too_many), 422, field="grid.points")
    assert "1200 points" in problem["detail"]


def test_a_base_too_extreme_for_floats_is_refused(client: TestClient) -> None:
    body = {"parameter": "alpha", "values": [1.0], "base": {"mass": 5e-324}}
    problem = assert_problem(client.post("/v1/sweep", json=body), 422, field="grid")
    body = {"parameter": "alpha", "values": [1.0], "frequency_hz": [1.0, 1e300]}
    assert_problem(client.post("/v1/sweep", json=body), 422, field="frequency_hz")
    assert "not finite" in problem["detail"]

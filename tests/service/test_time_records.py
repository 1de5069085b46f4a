"""Time records through the upload route and the command line (airspring fit, airspring frf)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from service.cli import app
from tests.fitting.test_time_record_reader import _csv, _signals
from tests.service.problem import assert_problem

runner = CliRunner()


@pytest.fixture(scope="module")
def bare_records(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Bogie and body at 50 Hz, no time column."""
    bogie, body = _signals(180.0)
    path = tmp_path_factory.mktemp("records") / "bare.csv"
    path.write_text(
        _csv("input [m],output [m]", [[a, b] for a, b in zip(bogie, body, strict=True)])
    )
    return path


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    return make_client(workers=1)


def _upload(client: TestClient, path: Path, **form: str) -> object:
    files = {"file": (path.name, path.read_bytes(), "text/csv")}
    data = {"mass": "9600", "stiffness": "1.2e6", "options": '{"intervals": "wald"}'} | form
    return client.post("/v1/identify/upload", files=files, data=data)


def test_the_upload_route_takes_time_records_with_their_rate(
    client: TestClient, bare_records: Path
) -> None:
    r = _upload(client, bare_records, sample_rate_hz="50", segment_s="20.48")
    assert r.status_code == 200, r.text  # type: ignore[attr-defined]
    out = r.json()  # type: ignore[attr-defined]
    for name, truth in {"alpha": 0.6, "beta1": 0.1, "beta2": 4.0, "xi1": 0.2, "xi2": 0.3}.items():
        low, high = out["parameters"][name]["ci95"]
        assert low <= truth <= high, name
    assert any("effective averages" in note for note in out["notes"])


@pytest.mark.parametrize(
    ("form", "field"),
    [({}, None), ({"sample_rate_hz": "50", "overlap": "1.2"}, "overlap"),
     ({"sample_rate_hz": "50", "estimator": "H9"}, "estimator")],
)  # fmt: skip
def test_a_missing_rate_or_a_bad_option_is_a_422_naming_it(
    client: TestClient, bare_records: Path, form: dict[str, str], field: str | None
) -> None:
    problem = assert_problem(_upload(client, bare_records, **form), 422)  # type: ignore[arg-type]
    if field is None:
        assert "give the sample rate" in problem["detail"]
    else:
        assert problem["field"] == field


def test_frf_writes_an_estimate_that_reads_back_to_the_same_fit(
    bare_records: Path, tmp_path: Path
) -> None:
    out = tmp_path / "estimate.csv"
    done = runner.invoke(app, ["frf", str(bare_records), "--sample-rate", "50", "-o", str(out)])
    assert done.exit_code == 0, done.output
    header = next(line for line in out.read_text().splitlines() if not line.startswith("#"))
    assert header == "frequency_hz,magnitude,phase_deg,coherence,averages"
    args = ["--mass", "9600", "--stiffness", "1.2e6", "--intervals", "wald", "--json"]
    from_estimate = json.loads(runner.invoke(app, ["fit", str(out), *args]).stdout)
    direct = runner.invoke(app, ["fit", str(bare_records), "--sample-rate", "50", *args])
    assert direct.exit_code == 0, direct.output
    from_records = json.loads(direct.stdout)
    for name, estimate in from_records["parameters"].items():
        assert from_estimate["parameters"][name]["value"] == pytest.approx(estimate["value"])
    np.testing.assert_allclose(
        from_estimate["statistics"]["chi2"], from_records["statistics"]["chi2"], rtol=1e-9
    )


def test_frf_refuses_a_transmissibility_in_one_line() -> None:
    done = runner.invoke(app, ["frf", "examples/measurement.csv"])
    assert done.exit_code == 1
    assert done.stderr.startswith("error: FILE holds no time records")

"""POST /v1/identify (arrays) and /v1/identify/upload (CSV): results, options, errors, formats."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient

from fitting import FitOptions, identify, read_measurement
from model import SuspensionParameters, transmissibility
from service.app import create_app
from service.schemas import IdentifyResponse
from tests.service.conftest import settings_for
from tests.service.problem import assert_problem
from tests.service.server import SERVER_MAX_UPLOAD, Server

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "measurement.csv"
MASS, STIFFNESS = 9600.0, 1.2e6
#: Fast options for most tests: Wald intervals, few starts.
QUICK = {"intervals": "wald", "max_starts": 32}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TWIN_WARNING = "2 parameter sets fit the data equally well"


@pytest.fixture(scope="module")
def fit_client() -> Iterator[TestClient]:
    """One app for the module (one worker process to start), a 5 s fit budget."""
    app = create_app(settings_for(workers=1, max_queued_fits=4, fit_time_budget_s=5.0))
    with TestClient(app) as client:
        yield client


def _arrays() -> dict[str, list[float]]:
    m = read_measurement(EXAMPLE)
    assert m.phase_rad is not None
    return {
        "frequency_hz": m.frequency_hz.tolist(),
        "magnitude": m.magnitude.tolist(),
        "phase_rad": m.phase_rad.tolist(),
    }


def _body(**extra: Any) -> dict[str, Any]:
    body: dict[str, Any] = {"measurement": _arrays(), "mass": MASS, "stiffness": STIFFNESS}
    body["options"] = dict(QUICK)
    body.update(extra)
    return body


def _upload(
    client: TestClient,
    *,
    content: bytes | None = None,
    data: dict[str, Any] | None = None,
    **kwargs: Any,
) -> Any:
    form: dict[str, Any] = {"mass": "9600", "stiffness": "1.2e6", "options": json.dumps(QUICK)}
    form.update(data or {})
    form = {k: v for k, v in form.items() if v is not None}
    file = EXAMPLE.read_bytes() if content is None else content
    return client.post(
        "/v1/identify/upload",
        files={"file": ("measurement.csv", file, "text/csv")},
        data=form,
        **kwargs,
    )


def _close(a: Any, b: Any, path: str = "") -> None:
    """JSON values equal up to the last bits of floats (another process may round apart)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            if key != "elapsed_s":
                _close(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}.{i}")
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-7, abs=1e-9), path
    else:
        assert a == b, path


# --- the JSON route --------------------------------------------------------------------


def test_json_result_is_the_fit_result_json(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify", json=_body())
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    local = identify(
        read_measurement(_arrays()),
        mass=MASS,
        stiffness=STIFFNESS,
        options=FitOptions(time_budget_s=5.0, **QUICK),  # type: ignore[arg-type]
    )
    _close(r.json(), local.to_dict())
    IdentifyResponse.model_validate(r.json())


def test_json_result_reports_the_twin(fit_client: TestClient) -> None:
    out = fit_client.post("/v1/identify", json=_body()).json()
    assert set(out["parameters"]) == {"alpha", "beta1", "beta2", "xi1", "xi2"}
    for p in out["parameters"].values():
        low, high = p["ci95"]
        assert low < p["value"] < high and p["identifiable"]
    assert out["parameters"]["alpha"]["value"] == pytest.approx(0.6, rel=0.2)
    assert out["parameters"]["beta2"]["value"] == pytest.approx(4.0, rel=0.2)
    (twin,) = out["alternatives"]
    assert twin["reason"].startswith("twin")
    assert twin["parameters"]["alpha"]["value"] == pytest.approx(3.2, rel=0.2)
    assert any(w.startswith(TWIN_WARNING) for w in out["warnings"])
    assert out["converged"] is True
    assert out["provenance"]["mass"] == MASS and out["provenance"]["stiffness"] == STIFFNESS


@pytest.mark.parametrize("missing", ["mass", "stiffness"])
def test_mass_and_stiffness_are_required(fit_client: TestClient, missing: str) -> None:
    body = _body()
    del body[missing]
    assert_problem(fit_client.post("/v1/identify", json=body), 422, field=missing)


@pytest.mark.parametrize(("name", "value"), [("mass", 0), ("stiffness", -1e6), ("mass", "x")])
def test_mass_and_stiffness_must_be_positive_numbers(
    fit_client: TestClient, name: str, value: Any
) -> None:
    assert_problem(fit_client.post("/v1/identify", json=_body(**{name: value})), 422, field=name)


def test_measurement_error_names_field_and_index(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"]["magnitude"][7] = -0.5
    r = fit_client.post("/v1/identify", json=body)
    problem = assert_problem(
        r, 422, type="/problems/invalid-measurement", field="measurement.magnitude", index=7
    )
    assert "positive" in problem["detail"]
    assert "row" not in problem and "column" not in problem


def test_measurement_lengths_must_agree(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"]["phase_rad"] = body["measurement"]["phase_rad"][:-1]
    problem = assert_problem(
        fit_client.post("/v1/identify", json=body), 422, field="measurement.phase_rad"
    )
    assert "199 values" in problem["detail"]


def test_measurement_needs_exactly_one_magnitude(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"]["magnitude_db"] = [0.0] * 200
    assert_problem(fit_client.post("/v1/identify", json=body), 422, field="measurement.magnitude")


def test_measurement_non_finite_value_is_refused_with_its_index(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"]["magnitude"][3] = math.nan
    r = fit_client.post(
        "/v1/identify",
        content=json.dumps(body),  # allow_nan: NaN goes out as a bare token
        headers={"Content-Type": "application/json"},
    )
    assert_problem(r, 422, field="measurement.magnitude.3")


def test_measurement_unknown_key_is_refused(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"]["mag"] = [1.0]
    assert_problem(fit_client.post("/v1/identify", json=body), 422, field="measurement.mag")


def test_too_few_points(fit_client: TestClient) -> None:
    body = _body()
    body["measurement"] = {k: v[:4] for k, v in body["measurement"].items()}
    assert_problem(
        fit_client.post("/v1/identify", json=body), 422, type="/problems/invalid-measurement"
    )


def test_more_points_than_the_settings_allow(make_client: Callable[..., TestClient]) -> None:
    client = make_client(max_points=150)
    problem = assert_problem(
        client.post("/v1/identify", json=_body()), 422, field="measurement.frequency_hz"
    )
    assert "at most 150" in problem["detail"]


def test_estimating_stiffness_is_refused_in_words(fit_client: TestClient) -> None:
    body = _body(options={**QUICK, "estimate_stiffness": True})
    problem = assert_problem(
        fit_client.post("/v1/identify", json=body),
        422,
        type="/problems/not-identifiable",
        title="Not identifiable",
    )
    detail = problem["detail"]
    assert detail.startswith("stiffness cannot be estimated together with the other")
    assert "five free numbers, not six" in detail
    assert "prior on stiffness" in detail and "fix one of" in detail


def test_stiffness_is_estimated_with_a_prior(fit_client: TestClient) -> None:
    options = {**QUICK, "estimate_stiffness": True, "priors": {"stiffness": [1.2e6, 1e5]}}
    out = fit_client.post("/v1/identify", json=_body(options=options)).json()
    assert out["parameters"]["stiffness"]["value"] == pytest.approx(1.2e6, rel=0.2)
    assert out["provenance"]["options"]["priors"] == {"stiffness": [1.2e6, 1e5]}


def test_fixed_and_bounds_reach_the_fit(fit_client: TestClient) -> None:
    body = _body(fixed={"beta2": 4.0}, bounds={"alpha": [0.1, 2.0]})
    out = fit_client.post("/v1/identify", json=body).json()
    beta2 = out["parameters"]["beta2"]
    assert beta2 == {
        "value": 4.0,
        "stderr": None,
        "ci95": [None, None],
        "fixed": True,
        "identifiable": True,
        "ci95_within_bounds": [None, None],
    }
    assert out["alternatives"] == []
    assert any("beta2 is fixed" in w for w in out["warnings"])
    used = out["provenance"]["options"]
    assert used["fixed"] == {"beta2": 4.0} and used["bounds"] == {"alpha": [0.1, 2.0]}


def test_every_option_reaches_the_fit(fit_client: TestClient) -> None:
    options = {
        "priors": {"xi2": [0.3, 0.1]},
        "band_hz": [0.2, 8.0],
        "weighting": False,
        "robust": True,
        "estimate_stiffness": False,
        "intervals": "wald",
        "max_starts": 20,
        "max_nfev": 50_000,
        "time_budget_s": 4.0,
        "seed": 7,
        "diagnose": False,
    }
    out = fit_client.post("/v1/identify", json=_body(options=options)).json()
    used = out["provenance"]["options"]
    assert used == {**options, "fixed": {}, "bounds": {}, "priors": {"xi2": [0.3, 0.1]}}
    assert out["n_starts"] == 20
    f = np.asarray(out["residuals"]["frequency_hz"])
    assert f.min() >= 0.2 and f.max() <= 8.0 and out["statistics"]["n_points"] == f.size


def test_time_budget_defaults_to_and_is_capped_by_the_setting(fit_client: TestClient) -> None:
    for given, used in [(None, 5.0), (100.0, 5.0), (2.5, 2.5)]:
        options = dict(QUICK) if given is None else {**QUICK, "time_budget_s": given}
        out = fit_client.post("/v1/identify", json=_body(options=options)).json()
        assert out["provenance"]["options"]["time_budget_s"] == used


def test_a_budget_too_short_says_not_converged(fit_client: TestClient) -> None:
    options = {"time_budget_s": 1e-4}
    out = fit_client.post("/v1/identify", json=_body(options=options)).json()
    assert out["converged"] is False
    assert out["message"].startswith("not converged")


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ({"fixed": {"gamma": 1.0}}, "fixed.gamma"),
        ({"fixed": {"alpha": "x"}}, "fixed.alpha"),
        ({"bounds": {"alpha": [2.0, 1.0]}}, "bounds.alpha"),
        ({"bounds": {"xi1": [-1.0, 1.0]}}, "bounds.xi1"),
        ({"bounds": {"stiffness": [1e5, 1e7]}}, "bounds.stiffness"),
        ({"options": {"max_starts": 0}}, "options.max_starts"),
        ({"options": {"intervals": "bootstrap"}}, "options.intervals"),
        ({"options": {"band_hz": [5.0, 1.0]}}, "options.band_hz"),
        ({"options": {"priors": {"xi1": [0.2, 0.0]}}}, "options.priors.xi1"),
        ({"options": {"priors": {"stiffness": [1e6, 1e5]}}}, "options.priors.stiffness"),
        ({"options": {"time_budget_s": 0}}, "options.time_budget_s"),
        ({"options": {"speed": "max"}}, "options.speed"),
        ({"fixed": {"xi2": 0.3}, "options": {"priors": {"xi2": [0.3, 0.1]}}}, "options.priors.xi2"),
    ],
)
def test_invalid_options_name_the_field(
    fit_client: TestClient, extra: dict[str, Any], field: str
) -> None:
    assert_problem(fit_client.post("/v1/identify", json=_body(**extra)), 422, field=field)


def test_unphysical_fixed_value_names_the_field(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify", json=_body(fixed={"alpha": -1.0}))
    problem = assert_problem(r, 422, type="/problems/invalid-parameter", field="fixed.alpha")
    assert problem["detail"] == "fixed.alpha: must be positive, got -1.0"


def test_a_band_far_from_resonance_is_a_unit_error_not_a_fit(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify", json=_body(mass=1e300))
    problem = assert_problem(r, 422, type="/problems/invalid-parameter", field="stiffness")
    assert "Check the units" in problem["detail"]


# --- representations -------------------------------------------------------------------


def test_csv_has_solutions_and_residuals(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify", json=_body(), headers={"Accept": "text/csv"})
    assert r.status_code == 200
    assert r.headers["content-type"] == "text/csv; charset=utf-8"
    lines = r.text.splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert any(line.startswith("# solution 1 reported: alpha = ") for line in comments)
    assert any(line.startswith("# solution 2 twin: alpha = ") for line in comments)
    assert any(line.startswith(f"# warning: {TWIN_WARNING}") for line in comments)
    header = lines[len(comments)].split(",")
    assert header == [
        "frequency_hz", "magnitude", "phase_deg", "model_magnitude_1", "model_phase_deg_1",
        "model_magnitude_2", "model_phase_deg_2", "residual_log_magnitude", "residual_phase_rad",
    ]  # fmt: skip
    table = np.loadtxt(lines[len(comments) + 1 :], delimiter=",")
    assert table.shape == (200, len(header))
    # the twins' curves coincide; the residual is the measured over the model
    np.testing.assert_allclose(table[:, 3], table[:, 5], rtol=1e-9)
    np.testing.assert_allclose(table[:, 7], np.log(table[:, 1] / table[:, 3]), atol=1e-9)


@pytest.mark.parametrize(
    ("headers", "query", "kind"),
    [
        ({"Accept": "image/png"}, "", "png"),
        ({"Accept": "image/svg+xml"}, "", "svg"),
        ({}, "?plot=png", "png"),
        ({"Accept": "text/csv"}, "?plot=svg", "svg"),
    ],
)
def test_plot_by_accept_or_query(
    fit_client: TestClient, headers: dict[str, str], query: str, kind: str
) -> None:
    r = fit_client.post(f"/v1/identify{query}", json=_body(), headers=headers)
    assert r.status_code == 200, r.text
    if kind == "png":
        assert r.headers["content-type"] == "image/png"
        assert r.content.startswith(PNG_MAGIC)
    else:
        assert r.headers["content-type"] == "image/svg+xml"
        root = ET.fromstring(r.content)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        text = r.text
        assert "1 reported" in text and "2 twin" in text  # a legend entry per solution
        assert "frequency [Hz]" in text and "|H| [dB]" in text and "residual" in text


def test_unacceptable_accept_and_bad_plot(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify", json=_body(), headers={"Accept": "application/xml"})
    assert_problem(r, 406)
    assert_problem(fit_client.post("/v1/identify?plot=pdf", json=_body()), 422, field="query.plot")


# --- the pool --------------------------------------------------------------------------


def test_full_pool_is_503_with_retry_after(make_client: Callable[..., TestClient]) -> None:
    client = make_client(max_queued_fits=0, fit_time_budget_s=2.0)
    pool = client.app.state.pool  # type: ignore[attr-defined]
    busy = pool.submit(time.sleep, 1.0)
    try:
        r = client.post("/v1/identify", json=_body())
        assert_problem(r, 503, type="/problems/busy")
        assert r.headers["retry-after"] == "2"
        assert_problem(_upload(client), 503, type="/problems/busy")
    finally:
        busy.result(timeout=30)


def test_fits_need_a_key_when_keys_are_set(make_client: Callable[..., TestClient]) -> None:
    client = make_client(api_keys="key-one")
    assert_problem(client.post("/v1/identify", json=_body()), 401)
    assert_problem(_upload(client), 401)
    ok = client.post("/v1/identify", json=_body(), headers={"Authorization": "Bearer key-one"})
    assert ok.status_code == 200


# --- the upload route ------------------------------------------------------------------


def test_upload_gives_the_same_parameters_as_the_arrays(fit_client: TestClient) -> None:
    uploaded = _upload(fit_client)
    assert uploaded.status_code == 200, uploaded.text
    up = uploaded.json()
    arrays = fit_client.post("/v1/identify", json=_body()).json()
    _close(up["parameters"], arrays["parameters"])
    _close(up["alternatives"], arrays["alternatives"])
    assert up["provenance"]["input_sha256"] == read_measurement(EXAMPLE).sha256


def test_upload_with_defaults_only_needs_file_mass_and_stiffness(fit_client: TestClient) -> None:
    r = _upload(fit_client, data={"options": None})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["provenance"]["options"]["intervals"] == "profile"
    assert out["provenance"]["options"]["max_starts"] == FitOptions().max_starts
    assert any(w.startswith(TWIN_WARNING) for w in out["warnings"])


def test_upload_fields_reach_the_fit(fit_client: TestClient) -> None:
    data = {
        "fixed": ["beta2=4", "xi2=0.3"],
        "bounds": ["alpha=0.1:2", "xi1=0.01:1"],
        "options": json.dumps({"intervals": "wald", "max_starts": 16, "seed": 2}),
    }
    out = _upload(fit_client, data=data).json()
    used = out["provenance"]["options"]
    assert used["fixed"] == {"beta2": 4.0, "xi2": 0.3}
    assert used["bounds"] == {"alpha": [0.1, 2.0], "xi1": [0.01, 1.0]}
    assert (used["max_starts"], used["seed"]) == (16, 2)


CUSTOM = (
    "# exported by a rig\n"
    "f;gain;coh;n\n"
    + "".join(
        f"{f:.6g};{g:.6g};0.99;{n}\n".replace(".", ",")
        for f, g, n in zip(
            np.geomspace(0.2, 5.0, 30),
            np.abs(1 / (1 - (np.geomspace(0.2, 5.0, 30) / 1.2) ** 2 + 0.3j)),
            [20] * 30,
            strict=True,
        )
    )
).encode()


@pytest.mark.parametrize(
    "columns",
    [
        [json.dumps({"frequency_hz": "f", "magnitude": "gain", "coherence": "coh"})],
        ["frequency_hz=f", "magnitude=gain", "coherence=coh"],
        ["frequency_hz=0", "magnitude=1", "coherence=2"],
    ],
)
def test_upload_column_mapping_and_averages(fit_client: TestClient, columns: list[str]) -> None:
    r = _upload(fit_client, content=CUSTOM, data={"columns": columns, "averages": "20"})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["statistics"]["noise_estimated"] is False
    assert out["statistics"]["n_points"] == 30
    assert not any("averages" in n and "assumed" in n for n in out["notes"])


def test_upload_without_averages_notes_the_assumption(fit_client: TestClient) -> None:
    columns = ["frequency_hz=f", "magnitude=gain", "coherence=coh"]
    out = _upload(fit_client, content=CUSTOM, data={"columns": columns}).json()
    assert any("16 assumed" in n for n in out["notes"])


@pytest.mark.parametrize(
    ("content", "row", "column"),
    [
        (b"f,mag\n" + b"".join(b"%d,1.0\n" % i for i in range(1, 12)) + b"12,x\n", 13, "mag"),
        (b"# a comment\nf,mag\n0.5,1.0\n0.6,-1.0\n", 4, "mag"),
    ],
)
def test_upload_bad_csv_names_row_and_column(
    fit_client: TestClient, content: bytes, row: int, column: str
) -> None:
    r = _upload(fit_client, content=content)
    assert_problem(r, 422, type="/problems/invalid-measurement", row=row, column=column)


def test_upload_csv_without_frequency(fit_client: TestClient) -> None:
    problem = assert_problem(_upload(fit_client, content=b"a,b\n1,2\n"), 422)
    assert "frequency" in problem["detail"]


@pytest.mark.parametrize("missing", ["mass", "stiffness"])
def test_upload_mass_and_stiffness_are_required(fit_client: TestClient, missing: str) -> None:
    assert_problem(_upload(fit_client, data={missing: None}), 422, field=missing)


def test_upload_file_is_required(fit_client: TestClient) -> None:
    r = fit_client.post("/v1/identify/upload", data={"mass": "9600", "stiffness": "1.2e6"})
    assert_problem(r, 422, field="file")


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"fixed": "alpha"}, "fixed"),
        ({"fixed": "alpha=big"}, "fixed.alpha"),
        ({"fixed": "gamma=1"}, "fixed.gamma"),
        ({"bounds": "alpha=1"}, "bounds.alpha"),
        ({"bounds": "alpha=2:1"}, "bounds.alpha"),
        ({"options": "{not json"}, "options"),
        ({"options": "[1, 2]"}, "options"),
        ({"options": '{"max_starts": -1}'}, "options.max_starts"),
        ({"columns": "{nope"}, "columns"),
        ({"columns": "frequency_hz"}, "columns"),
        ({"averages": "0"}, "averages"),
        ({"mass": "heavy"}, "mass"),
        ({"stiffness": "nan"}, "stiffness"),
    ],
)
def test_upload_invalid_fields_are_named(
    fit_client: TestClient, data: dict[str, Any], field: str
) -> None:
    assert_problem(_upload(fit_client, data=data), 422, field=field)


def test_upload_unknown_column_role(fit_client: TestClient) -> None:
    r = _upload(fit_client, data={"columns": ["speed=f"]})
    assert_problem(r, 422, type="/problems/invalid-measurement")


def test_upload_plot_and_csv(fit_client: TestClient) -> None:
    png = _upload(fit_client, params={"plot": "png"})
    assert png.headers["content-type"] == "image/png" and png.content.startswith(PNG_MAGIC)
    csv = _upload(fit_client, headers={"Accept": "text/csv"})
    assert csv.headers["content-type"].startswith("text/csv")
    assert "frequency_hz,magnitude,phase_deg,model_magnitude_1" in csv.text


def test_upload_over_the_limit_is_413_with_content_length(
    make_client: Callable[..., TestClient],
) -> None:
    client = make_client(max_upload_bytes=4000)
    r = _upload(client)
    assert int(r.request.headers["content-length"]) > 4000
    assert_problem(r, 413, title="Content Too Large", max_bytes=4000)


def test_upload_over_the_limit_is_413_without_content_length(
    make_client: Callable[..., TestClient],
) -> None:
    client = make_client(max_upload_bytes=4000)
    boundary = "airspring-test-boundary"
    head = (
        f'--{boundary}\r\nContent-Disposition: form-data; name="mass"\r\n\r\n9600\r\n'
        f'--{boundary}\r\nContent-Disposition: form-data; name="stiffness"\r\n\r\n1.2e6\r\n'
        f'--{boundary}\r\nContent-Disposition: form-data; name="file"; filename="m.csv"\r\n'
        "Content-Type: text/csv\r\n\r\n"
    ).encode()

    def chunks() -> Iterator[bytes]:
        yield head
        data = EXAMPLE.read_bytes()
        for i in range(0, len(data), 512):
            yield data[i : i + 512]
        yield f"\r\n--{boundary}--\r\n".encode()

    r = client.post(
        "/v1/identify/upload",
        content=chunks(),
        headers={"Content-Type": f"multipart/form-data; boundary={boundary}"},
    )
    assert "content-length" not in r.request.headers
    assert_problem(r, 413, max_bytes=4000)


# --- over a socket ---------------------------------------------------------------------

CURL = shutil.which("curl")


def _post_file(server: Server, path: Path, *extra: str) -> tuple[int, bytes]:
    """POST the file with curl (as the README does) or, without curl, httpx: status, body."""
    url = f"{server.url}/v1/identify/upload"
    if CURL:
        done = subprocess.run(
            [CURL, "-sS", "-o", "-", "-w", "\n%{http_code}", "-F", f"file=@{path}",
             "-F", "mass=9600", "-F", "stiffness=1.2e6", *extra,
             "-H", f"Authorization: Bearer {server.key}", url],
            capture_output=True, timeout=120, check=True,
        )  # fmt: skip
        body, _, status = done.stdout.rpartition(b"\n")
        return int(status), body
    query = {k: v for k, _, v in (e.partition("=") for e in extra if "plot=" in e)}
    r = httpx.post(
        url,
        files={"file": (path.name, path.read_bytes(), "text/csv")},
        data={"mass": "9600", "stiffness": "1.2e6"},
        params=query,
        headers=server.headers(),
        timeout=120,
    )
    return r.status_code, r.content


def test_curl_upload_just_works(server: Server) -> None:
    status, body = _post_file(server, EXAMPLE)
    assert status == 200, body
    out = json.loads(body)
    assert set(out["parameters"]) == {"alpha", "beta1", "beta2", "xi1", "xi2"}
    assert out["parameters"]["alpha"]["ci95"][0] < 0.6 < out["parameters"]["alpha"]["ci95"][1]
    assert any(w.startswith(TWIN_WARNING) for w in out["warnings"])


def test_curl_upload_plot(server: Server, tmp_path: Path) -> None:
    if CURL:
        target = tmp_path / "fit.svg"
        done = subprocess.run(
            [CURL, "-sS", "-f", "-o", str(target), "-F", f"file=@{EXAMPLE}", "-F", "mass=9600",
             "-F", "stiffness=1.2e6", "-F", "options={\"intervals\": \"wald\"}",
             "-H", f"Authorization: Bearer {server.key}",
             f"{server.url}/v1/identify/upload?plot=svg"],
            capture_output=True, timeout=120, check=False,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        svg = target.read_bytes()
    else:
        status, svg = _post_file(server, EXAMPLE, "plot=svg")
        assert status == 200
    assert ET.fromstring(svg).tag == "{http://www.w3.org/2000/svg}svg"


def test_upload_over_the_limit_over_a_socket(server: Server, tmp_path: Path) -> None:
    big = tmp_path / "big.csv"
    text = EXAMPLE.read_text()
    big.write_text(text + "".join(f"# padding line {i}\n" for i in range(4000)))
    assert big.stat().st_size > SERVER_MAX_UPLOAD
    status, body = _post_file(server, big)
    assert status == 413
    assert json.loads(body)["max_bytes"] == SERVER_MAX_UPLOAD

    def chunks() -> Iterator[bytes]:
        yield b'--b0undary\r\nContent-Disposition: form-data; name="file"; filename="x.csv"\r\n'
        yield b"\r\n"
        for _ in range(2 * SERVER_MAX_UPLOAD // 1024):
            yield b"# " + b"x" * 1021 + b"\n"

    r = httpx.post(
        f"{server.url}/v1/identify/upload",
        content=chunks(),
        headers={**server.headers(), "Content-Type": "multipart/form-data; boundary=b0undary"},
        timeout=60,
    )
    assert r.status_code == 413
    assert "content-length" not in r.request.headers


def test_each_alternative_carries_its_own_warnings_in_json_and_csv(
    fit_client: TestClient,
) -> None:
    # soft truth, magnitude only: the twin has open intervals of its own
    f = np.geomspace(0.1, 10.0, 200)
    soft = SuspensionParameters(alpha=0.3, beta1=0.05, beta2=8.0, xi1=0.1, xi2=0.15)
    mag = np.abs(transmissibility(soft, f)) * np.exp(
        np.random.default_rng(20_000).normal(0.0, 0.01, f.size)
    )
    body = {
        "measurement": {"frequency_hz": f.tolist(), "magnitude": mag.tolist()},
        "mass": MASS,
        "stiffness": STIFFNESS,
    }
    out = fit_client.post("/v1/identify", json=body).json()
    twin = next(a for a in out["alternatives"] if a["reason"].startswith("twin"))
    assert any("has its corner frequency" in w for w in twin["warnings"])
    csv = fit_client.post("/v1/identify", json=body, headers={"Accept": "text/csv"}).text
    said = [line for line in csv.splitlines() if line.startswith("# warning (solution 2): ")]
    first = out["alternatives"][0]["warnings"]
    assert said and [line[len("# warning (solution 2): ") :] for line in said] == first


def test_a_conjugate_phase_upload_is_diagnosed_in_the_answer(fit_client: TestClient) -> None:
    lines = EXAMPLE.read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line and line[0].isalpha())
    rows = [line.split(",") for line in lines[head + 1 :] if line.strip()]
    flipped = [lines[head], *(",".join([*r[:2], str(-float(r[2]))]) for r in rows)]
    r = _upload(fit_client, content="\n".join(flipped).encode())
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["diagnosis"]["cause"] == "conjugate_phase"
    assert out["diagnosis"]["statistics"]["rmse_db"] < out["diagnosis"]["as_given"]["rmse_db"]
    assert any(w.startswith("likely cause (conjugate_phase)") for w in out["warnings"])
    assert _upload(fit_client).json()["diagnosis"] is None


def test_a_dynamic_stiffness_is_identified_as_json_and_as_an_upload(
    fit_client: TestClient,
) -> None:
    from model import dynamic_stiffness

    f = np.geomspace(0.1, 10.0, 120)
    k = dynamic_stiffness(SuspensionParameters(), f)
    measurement = {"frequency_hz": f.tolist(), "real": k.real.tolist(), "imag": k.imag.tolist(),
                   "quantity": "dynamic_stiffness"}  # fmt: skip
    r = fit_client.post("/v1/identify", json=_body(measurement=measurement))
    assert r.status_code == 200, r.text
    fitted = r.json()
    assert any(n.startswith("dynamic stiffness converted") for n in fitted["notes"])
    nominal = SuspensionParameters().dimensionless()
    solutions = [fitted["parameters"], *(a["parameters"] for a in fitted["alternatives"])]
    assert any(
        all(abs(s[n]["value"] / v - 1) < 1e-4 for n, v in nominal.items()) for s in solutions
    )
    rows = ["frequency [Hz],dynamic stiffness [kN/m],loss angle [deg]"]
    rows += [f"{a:.12g},{abs(b) / 1e3:.12g},{np.degrees(np.angle(b)):.12g}"
             for a, b in zip(f, k, strict=True)]  # fmt: skip
    up = _upload(fit_client, content="\n".join(rows).encode())
    assert up.status_code == 200, up.text
    uploaded = [up.json()["parameters"], *(a["parameters"] for a in up.json()["alternatives"])]
    assert any(all(abs(s[n]["value"] / v - 1) < 1e-4 for n, v in nominal.items()) for s in uploaded)
    bad = dict(measurement, magnitude=[1.0] * f.size)
    problem = assert_problem(fit_client.post("/v1/identify", json=_body(measurement=bad)), 422)
    assert problem["field"] == "measurement.magnitude"

"""POST /v1/identify/load-cases/upload, and the CSV and plot answers of both load-case routes."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from model.load_constants import CONSTANT_NAMES
from service.load_case_example import write_campaign
from tests.service.problem import assert_problem

NAMES = ("tare.csv", "half.csv", "laden.csv")
WALD = json.dumps({"intervals": "wald", "max_starts": 128})


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign")).parent


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    return make_client(workers=1)


def _files(folder: Path, names: tuple[str, ...] = NAMES) -> list[tuple[str, Any]]:
    return [("file", (n, (folder / n).read_bytes(), "text/csv")) for n in names]


def _post(client: TestClient, folder: Path, **form: Any) -> Any:
    data = {"cases": (folder / "manifest.csv").read_text(), "options": WALD} | form
    files = form.pop("files", None) or _files(folder)
    data.pop("files", None)
    return client.post("/v1/identify/load-cases/upload", files=files, data=data)


def test_files_and_a_manifest_give_the_constants(client: TestClient, campaign: Path) -> None:
    r = _post(client, campaign)
    assert r.status_code == 200, r.text
    out = r.json()
    truth = json.loads((campaign / "truth.json").read_text())
    for name in CONSTANT_NAMES:
        low, high = out["constants"][name]["ci95"]
        assert low <= truth[name] <= high, name
    assert [c["label"] for c in out["cases"]] == ["tare", "half", "laden"]


def test_the_cases_may_come_as_a_file_part(client: TestClient, campaign: Path) -> None:
    manifest = ("file", ("manifest.csv", (campaign / "manifest.csv").read_bytes(), "text/csv"))
    r = client.post(
        "/v1/identify/load-cases/upload",
        files=[*_files(campaign), ("cases", manifest[1])],
        data={"options": WALD},
    )
    assert r.status_code == 200, r.text
    latin = ("cases", ("m.csv", "file,mass,gauge_pressure_pa,label\nt\u00e4re.csv,1,2,x\n"
                       .encode("latin-1"), "text/csv"))  # fmt: skip
    r = client.post("/v1/identify/load-cases/upload", files=[*_files(campaign), latin])
    assert_problem(r, 422, field="cases")


def test_json_rows_are_matched_by_file_name_in_any_order(
    client: TestClient, campaign: Path
) -> None:
    rows = [{"file": "data/laden.csv", "mass": 9600, "gauge_pressure_pa": 4e5, "label": "L"},
            {"file": "tare.csv", "mass": 6000, "gauge_pressure_pa": 2.5e5},
            {"file": "C:\\rig\\half.csv", "mass": 7800, "gauge_pressure_pa": 3.25e5}]  # fmt: skip
    r = _post(client, campaign, cases=json.dumps(rows))
    assert r.status_code == 200, r.text
    cases = r.json()["cases"]
    assert [(c["label"], c["mass"]) for c in cases] == [("L", 9600), ("", 6000), ("", 7800)]


def test_csv_answer_has_the_constants_and_a_block_per_case(
    client: TestClient, campaign: Path
) -> None:
    r = _post(client, campaign, files=None)
    json_answer = r.json()
    text = client.post(
        "/v1/identify/load-cases/upload",
        files=_files(campaign),
        data={"cases": (campaign / "manifest.csv").read_text(), "options": WALD},
        headers={"accept": "text/csv"},
    ).text
    comments = [line for line in text.splitlines() if line.startswith("#")]
    for name in CONSTANT_NAMES:
        value = json_answer["constants"][name]["value"]
        assert f"# constant {name} = {value!r}" in "\n".join(comments)
    rows = list(csv.DictReader(line for line in io.StringIO(text) if not line.startswith("#")))
    assert [r["case"] for r in rows] == ["tare"] * 200 + ["half"] * 200 + ["laden"] * 200
    laden = json_answer["cases"][2]["residuals"]["log_magnitude"]
    assert [float(r["residual_log_magnitude"]) for r in rows[400:]] == laden


@pytest.mark.parametrize(("accept", "magic"), [("image/png", b"\x89PNG"), ("image/svg+xml", b"<")])
def test_the_plot_of_every_case(
    client: TestClient, campaign: Path, accept: str, magic: bytes
) -> None:
    r = client.post(
        "/v1/identify/load-cases/upload",
        files=_files(campaign),
        data={"cases": (campaign / "manifest.csv").read_text(), "options": WALD},
        headers={"accept": accept},
    )
    assert r.status_code == 200 and r.headers["content-type"] == accept
    assert r.content.lstrip().startswith(magic)
    if accept == "image/svg+xml":
        assert r.text.count("laden") >= 1 and "rubber_stiffness_n_per_m" in r.text


@pytest.mark.parametrize(
    ("form", "field", "words"),
    [
        ({"files": "two"}, "cases", "row 4, column 'file': no uploaded file is named 'laden.csv'"),
        ({"cases": "file,mass,gauge_pressure_pa,label\ntare.csv,x,2.5e5,t\n"}, "cases",
         "row 2, column 'mass': 'x' is not a number"),
        ({"cases": "file,mass,label\ntare.csv,6000,t\n"}, "cases", "lacks gauge_pressure_pa"),
        ({"cases": '[{"file": "tare.csv", "mass": -1, "gauge_pressure_pa": 2.5e5}]'},
         "cases.0.mass", "greater than 0"),
        ({"cases": '[{"file": "tare.csv", "mass": 1, "gauge_pressure_pa": 2.5e5, "m": 1}]'},
         "cases.0.m", "Extra inputs"),
        ({"cases": "[nope"}, "cases", "not a JSON array"),
        ({"cases": "file,mass,gauge_pressure_pa\ntare.csv,6000,2.5e5\nhalf.csv,7800,3.25e5\n"},
         "file", "laden.csv not listed in cases"),
        ({"bounds": "area_slope_m=1:0.5"}, "bounds.area_slope_m", "low < high"),
        ({"bounds": "volume=1:2"}, "bounds.volume", ""),
        ({"options": '{"max_starts": 0}'}, "options.max_starts", ""),
        ({"options": "[" * 5000}, "options", "JSON object"),
        ({"cases": "[" * 5000}, "cases", "not a JSON array"),
        ({"cases": "file,mass,gauge_pressure_pa\n" + "x" * 200_000 + ",1,2\n"}, "cases",
         "not CSV that can be read"),
        ({"cases": "file,mass,gauge_pressure_pa\ntare.csv,6000,2.5e5\nhalf.csv,7800,3.25e5\n"
                   "laden.csv,9600,4e5\ntare.csv,6000,2.5e5\n"}, "cases",
         "row 5, column 'file': 'tare.csv' is named by an earlier row"),
    ],
)  # fmt: skip
def test_a_bad_form_names_its_field_row_and_column(
    client: TestClient, campaign: Path, form: dict[str, Any], field: str, words: str
) -> None:
    if form.get("files") == "two":
        form = {"files": _files(campaign, NAMES[:2])}
    problem = assert_problem(_post(client, campaign, **form), 422, field=field)
    assert words in problem["detail"]


def test_a_bad_file_is_named_with_its_row(client: TestClient, campaign: Path) -> None:
    files = [("file", ("tare.csv", b"frequency_hz,magnitude\n1,2\n2,x\n", "text/csv")),
             *_files(campaign, NAMES[1:])]  # fmt: skip
    problem = assert_problem(_post(client, campaign, files=files), 422)
    assert problem["detail"] == "tare.csv, row 3, column 'magnitude': cannot read 'x' as a number"
    assert (problem["file"], problem["row"], problem["column"]) == ("tare.csv", 3, "magnitude")


def test_fixed_values_and_sharing_modes_come_as_repeated_fields(
    client: TestClient, campaign: Path
) -> None:
    r = client.post(
        "/v1/identify/load-cases/upload",
        files=_files(campaign),
        data={
            "cases": (campaign / "manifest.csv").read_text(), "options": WALD,
            "fixed": ["area_slope_m=0.3"],
            "sharing": ["orifice_damping_n_s_per_m=proportional_to_pressure",
                        "rubber_stiffness_n_per_m=per_case"],
        },
    )  # fmt: skip
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["constants"]["area_slope_m"]["fixed"] is True
    assert "rubber_stiffness_n_per_m" in out["cases"][0]["constants"]
    assert out["provenance"]["sharing"]["orifice_damping_n_s_per_m"] == "proportional_to_pressure"
    bad = _post(client, campaign, sharing="area_slope_m=proportional_to_pressure")
    problem = assert_problem(bad, 422)
    assert "sharing.area_slope_m" in problem["detail"]


def test_the_json_route_answers_csv_too(client: TestClient, campaign: Path) -> None:
    from service.load_case_manifest import read_manifest, request_body

    body = request_body(read_manifest(campaign / "manifest.csv"))
    body["options"] = json.loads(WALD)
    r = client.post("/v1/identify/load-cases", json=body, headers={"accept": "text/csv"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    assert r.text.startswith("# message = identified the 6 constants from 3 load cases")


def test_a_case_of_time_records_is_read_with_the_time_record_fields(
    client: TestClient, campaign: Path, tmp_path: Path
) -> None:
    from model.load_constants import parameters_at_load
    from service.load_case_example import CAMPAIGN, nominal_constants
    from service.time_record_example import write_records

    mass, pressure = CAMPAIGN["laden"]
    laden = parameters_at_load(nominal_constants(), mass=mass, gauge_pressure_pa=pressure)
    timed = write_records(tmp_path / "timed.csv", laden, seed=3).read_text().splitlines()
    bare = [",".join(line.split(",")[1:]) for line in timed if not line.startswith("#")]
    bare[0] = "input [m],output [m]"  # no time column: the rate is a form field
    files = [*_files(campaign, NAMES[:2]), ("file", ("laden.csv", "\n".join(bare), "text/csv"))]
    r = _post(client, campaign, files=files, sample_rate_hz="50", segment_s="20.48")
    assert r.status_code == 200, r.text
    truth = json.loads((campaign / "truth.json").read_text())
    for name in CONSTANT_NAMES:
        low, high = r.json()["constants"][name]["ci95"]
        assert low <= truth[name] <= high, name
    missing = assert_problem(_post(client, campaign, files=files), 422)
    assert missing["detail"].startswith("laden.csv, column 'time': time records without a time")

"""``POST /v1/fits/load-cases/upload``: a campaign's files kept as measurements, its fit queued."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from service.load_case_example import write_campaign
from tests.service.problem import assert_problem
from tests.service.stored import store_url, stored_client, wait_final

__all__ = ["store_url", "stored_client"]  # fixtures

NAMES = ("tare.csv", "half.csv", "laden.csv")
WALD = json.dumps({"intervals": "wald", "max_starts": 64})


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign")).parent


def _form(folder: Path, **extra: Any) -> dict[str, Any]:
    files = [("file", (n, (folder / n).read_bytes(), "text/csv")) for n in NAMES]
    data = {"cases": (folder / "manifest.csv").read_text(), "options": WALD} | extra
    return {"files": files, "data": data}


def test_an_uploaded_campaign_is_kept_and_fitted_as_the_direct_upload_fits_it(
    stored_client: Callable[..., TestClient], campaign: Path
) -> None:
    client = stored_client()
    direct = client.post("/v1/identify/load-cases/upload", **_form(campaign)).json()
    answer = client.post(
        "/v1/fits/load-cases/upload", **_form(campaign, labels="specimen=AS-7"),
        headers={"Prefer": "wait=120", "Idempotency-Key": "campaign-1"},
    )  # fmt: skip
    assert answer.status_code == 201, answer.text
    fit = answer.json()
    assert fit["kind"] == "load_cases" and fit["status"] == "succeeded"
    assert fit["labels"] == {"specimen": "AS-7"}
    for name, estimate in direct["constants"].items():
        assert fit["result"]["constants"][name]["value"] == estimate["value"]
    # each file kept with its case's label, found again by the specimen
    kept = client.get("/v1/measurements", params={"label.specimen": "AS-7"}).json()["items"]
    assert sorted(m["labels"]["load_case"] for m in kept) == ["half", "laden", "tare"]
    raw = client.get(f"/v1/measurements/{kept[0]['id']}", headers={"Accept": "text/csv"})
    assert raw.content == (campaign / kept[0]["filename"]).read_bytes()
    # a retry under the same key is the same fit, and stores nothing more
    again = client.post("/v1/fits/load-cases/upload", **_form(campaign, labels="specimen=AS-7"),
                        headers={"Idempotency-Key": "campaign-1"})  # fmt: skip
    assert again.json()["id"] == fit["id"]
    assert len(client.get("/v1/fits").json()["items"]) == 1
    assert len(client.get("/v1/measurements").json()["items"]) == 3


def test_a_part_named_with_its_folder_keeps_its_media_type(
    stored_client: Callable[..., TestClient], campaign: Path
) -> None:
    client = stored_client()
    form = _form(campaign)
    form["files"] = [("file", (f"rig/{n}", c, t)) for _, (n, c, t) in form["files"]]
    answer = client.post("/v1/fits/load-cases/upload", **form, headers={"Prefer": "wait=120"})
    assert answer.status_code == 201, answer.text
    kept = client.get("/v1/measurements").json()["items"]
    assert sorted(m["filename"] for m in kept) == sorted(NAMES)
    assert {m["media_type"] for m in kept} == {"text/csv"}


def test_a_bad_form_is_refused_naming_its_field_before_anything_is_kept(
    stored_client: Callable[..., TestClient], campaign: Path
) -> None:
    client = stored_client(run_fits=False)
    form = _form(campaign)
    form["files"] = form["files"][:2]  # laden.csv listed but not sent
    r = client.post("/v1/fits/load-cases/upload", **form)
    assert_problem(r, 422, field="cases")
    assert "laden.csv" in r.json()["detail"]
    r = client.post("/v1/fits/load-cases/upload", **_form(campaign, options='{"seed": -1}'))
    assert_problem(r, 422, field="options.seed")
    assert client.get("/v1/measurements").json()["items"] == []
    assert client.get("/v1/fits").json()["items"] == []


def test_an_unreadable_file_or_a_full_queue_is_refused_before_any_file_is_kept(
    stored_client: Callable[..., TestClient], campaign: Path
) -> None:
    client = stored_client(run_fits=False, max_queued_per_key=1)
    form = _form(campaign)
    broken = (campaign / "half.csv").read_bytes().replace(b"\n0.", b"\nx.", 1)
    form["files"][1] = ("file", ("half.csv", broken, "text/csv"))
    r = client.post("/v1/fits/load-cases/upload", **form)
    assert_problem(r, 422, file="half.csv")
    assert client.get("/v1/measurements").json()["items"] == []
    assert client.post("/v1/fits/load-cases/upload", **_form(campaign)).status_code == 202
    kept = len(client.get("/v1/measurements").json()["items"])
    again = client.post("/v1/fits/load-cases/upload", **_form(campaign, labels="rig=R9"))
    assert_problem(again, 429)  # the one queued fit the key may have
    assert len(client.get("/v1/measurements").json()["items"]) == kept == 3


def test_a_fit_whose_measurement_was_deleted_fails_saying_so(
    stored_client: Callable[..., TestClient], campaign: Path
) -> None:
    client = stored_client(run_fits=False)
    queued = client.post("/v1/fits/load-cases/upload", **_form(campaign))
    assert queued.status_code == 202, queued.text
    (first, *_) = client.get("/v1/measurements").json()["items"]
    assert client.delete(f"/v1/measurements/{first['id']}").status_code == 204
    client = stored_client()  # a replica that runs the queued fit
    failed = wait_final(client, queued.headers["location"])
    assert failed["status"] == "failed"
    assert failed["error"]["status"] == 404 and first["id"] in failed["error"]["detail"]


def test_a_case_of_time_records_is_kept_with_the_time_record_fields(
    stored_client: Callable[..., TestClient], campaign: Path, tmp_path: Path
) -> None:
    from model.load_constants import parameters_at_load
    from service.load_case_example import CAMPAIGN, nominal_constants
    from service.time_record_example import write_records

    client = stored_client()
    mass, pressure = CAMPAIGN["laden"]
    laden = parameters_at_load(nominal_constants(), mass=mass, gauge_pressure_pa=pressure)
    timed = write_records(tmp_path / "timed.csv", laden, seed=3).read_text().splitlines()
    bare = [",".join(line.split(",")[1:]) for line in timed if not line.startswith("#")]
    bare[0] = "input [m],output [m]"  # no time column: the rate is a form field
    form = _form(campaign, sample_rate_hz="50", segment_s="20.48")
    form["files"][2] = ("file", ("laden.csv", "\n".join(bare).encode(), "text/csv"))
    direct = client.post("/v1/identify/load-cases/upload", **form).json()
    fit = client.post("/v1/fits/load-cases/upload", **form,
                      headers={"Prefer": "wait=120"}).json()  # fmt: skip
    assert fit["status"] == "succeeded", fit
    for name, estimate in direct["constants"].items():
        assert fit["result"]["constants"][name]["value"] == estimate["value"]
    assert fit["request"]["load_cases"]["spectral"]["sample_rate_hz"] == 50.0
    readings = {m["filename"]: m["reading"] for m in client.get("/v1/measurements").json()["items"]}
    assert readings["laden.csv"]["spectral"]["segment_s"] == 20.48
    assert "spectral" not in readings["half.csv"]  # a transmissibility: read as it is

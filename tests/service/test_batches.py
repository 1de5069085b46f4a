"""``/v1/batches``: many files fitted with common fields and a manifest, summarised."""

from __future__ import annotations

import csv
import io
import json
import time
import zipfile
from collections.abc import Callable
from typing import Any

import pytest
from fastapi.testclient import TestClient

from service.pool import WorkerLostError
from service.routes import batches as batches_route
from tests.service.problem import assert_problem
from tests.service.stored import EXAMPLE, MASS, QUICK, STIFFNESS, store_url, stored_client

__all__ = ["store_url", "stored_client"]  # fixtures

GOOD = EXAMPLE.read_bytes()
OTHER = GOOD.replace(b"\n0.1,", b"\n0.1000001,", 1)  # other bytes, another measurement
BAD = GOOD.replace(b"\n0.2", b"\nx0.2", 1)
COMMON = {"mass": str(MASS), "stiffness": str(STIFFNESS), "options": json.dumps(QUICK)}


def _done(client: TestClient, location: str, timeout_s: float = 120) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while (batch := client.get(location).json())["done"] < batch["total"]:
        assert time.monotonic() < deadline, batch
        time.sleep(0.1)
    return batch


def test_a_batch_fits_every_file_and_keeps_a_bad_one_as_failed(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    files = [("file", ("a.csv", GOOD, "text/csv")), ("file", ("b.csv", BAD, "text/csv")),
             ("file", ("c.csv", OTHER, "text/csv"))]  # fmt: skip
    accepted = client.post("/v1/batches", files=files, data={**COMMON, "labels": "rig=R2"})
    assert accepted.status_code == 202, accepted.text
    assert accepted.headers["location"] == accepted.json()["location"]
    batch = _done(client, accepted.headers["location"])
    assert batch["total"] == 3 and batch["progress"] == 1.0
    assert batch["counts"]["succeeded"] == 2 and batch["counts"]["failed"] == 1
    summary = client.get(batch["summary_location"]).json()
    assert [i["file"] for i in summary["items"]] == ["a.csv", "b.csv", "c.csv"]
    bad = summary["items"][1]
    assert bad["status"] == "failed" and bad["measurement_id"] is None
    assert bad["error"]["type"] == "/problems/invalid-measurement"
    assert bad["error"]["file"] == "b.csv" and bad["error"]["row"] is not None
    good = summary["items"][0]
    fit = client.get(f"/v1/fits/{good['fit_id']}").json()
    assert fit["labels"] == {"rig": "R2"} and fit["options"]["intervals"] == "wald"
    assert good["parameters"]["alpha"]["value"] == fit["result"]["parameters"]["alpha"]["value"]
    table = client.get(batch["summary_location"], headers={"Accept": "text/csv"}).text
    rows = list(csv.DictReader(line for line in io.StringIO(table) if not line.startswith("#")))
    assert [r["status"] for r in rows] == ["succeeded", "failed", "succeeded"]
    assert (
        float(rows[0]["alpha_ci95_low"])
        < float(rows[0]["alpha"])
        < float(rows[0]["alpha_ci95_high"])
    )


def test_a_zip_with_a_manifest_gives_each_file_its_own_values(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    packed = io.BytesIO()
    with zipfile.ZipFile(packed, "w") as archive:
        archive.writestr("run/tare.csv", GOOD)
        archive.writestr("run/laden.csv", OTHER)
    manifest = (f"file,mass,stiffness,specimen,load_case\ntare.csv,{MASS},{STIFFNESS},AS-1,tare\n"
                f"run/laden.csv,12000,,AS-1,laden\n")  # fmt: skip
    files = [("file", ("runs.zip", packed.getvalue(), "application/zip")),
             ("manifest", ("manifest.csv", manifest.encode(), "text/csv"))]  # fmt: skip
    data = {"stiffness": "1.3e6", "options": json.dumps(QUICK)}
    batch = _done(client, client.post("/v1/batches", files=files, data=data).json()["location"])
    items = client.get(batch["summary_location"]).json()["items"]
    fits = {i["file"]: client.get(f"/v1/fits/{i['fit_id']}").json() for i in items}
    assert fits["run/tare.csv"]["request"]["mass"] == MASS
    assert fits["run/tare.csv"]["request"]["stiffness"] == STIFFNESS
    assert fits["run/laden.csv"]["request"]["mass"] == 12000
    assert fits["run/laden.csv"]["request"]["stiffness"] == 1.3e6
    assert fits["run/laden.csv"]["labels"] == {"specimen": "AS-1", "load_case": "laden"}
    assert (
        client.get("/v1/fits", params={"label.load_case": "tare"}).json()["items"][0]["id"]
        == fits["run/tare.csv"]["id"]
    )


def test_a_manifest_or_fields_that_do_not_fit_the_files_are_refused_by_name(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    one = [("file", ("a.csv", GOOD, "text/csv"))]
    manifest = [("manifest", ("m.csv", b"file,mass\nzzz.csv,1\n", "text/csv"))]
    refused = client.post("/v1/batches", files=one + manifest, data=COMMON)
    assert_problem(refused, 422, row=2, column="file", file="manifest")
    no_mass = client.post("/v1/batches", files=one, data={"stiffness": "1e6"})
    assert_problem(no_mass, 422, field="mass")
    twice = client.post("/v1/batches", files=one + one, data=COMMON)
    assert_problem(twice, 422, file="a.csv")
    assert client.get("/v1/fits").json()["items"] == []


def test_failed_fits_of_a_batch_are_run_again_on_retry(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    fixed = ["alpha=0.6", "beta1=0.1", "beta2=4", "xi1=0.2", "xi2=0.3"]  # nothing left to fit
    files = [("file", ("a.csv", GOOD, "text/csv"))]
    location = client.post("/v1/batches", files=files, data={**COMMON, "fixed": fixed}).json()[
        "location"
    ]
    first = _done(client, location)
    assert first["counts"]["failed"] == 1
    (item,) = client.get(first["summary_location"]).json()["items"]
    before = client.get(f"/v1/fits/{item['fit_id']}").json()["finished_at"]
    retried = client.post(f"{location}/retry")
    assert retried.status_code == 200 and retried.json()["done"] == 0
    again = _done(client, location)
    assert again["counts"]["failed"] == 1
    assert client.get(f"/v1/fits/{item['fit_id']}").json()["finished_at"] != before


def test_a_batch_has_its_own_size_limit_and_the_queue_cap(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(max_upload_bytes=1000, max_batch_bytes=100_000, run_fits=False,
                           max_queued_per_key=2)  # fmt: skip
    three = [("file", (f"{i}.csv", GOOD + b"\n" * i, "text/csv")) for i in range(3)]
    assert_problem(client.post("/v1/batches", files=three, data=COMMON), 429, limit=2)
    two = three[:2]
    assert client.post("/v1/batches", files=two, data=COMMON).status_code == 202
    big = [("file", ("big.csv", GOOD * 20, "text/csv"))]
    assert_problem(client.post("/v1/batches", files=big, data=COMMON), 413, max_bytes=100_000)
    small_route = client.post("/v1/fits", files=two[:1], data=COMMON)
    assert_problem(small_route, 413, max_bytes=1000)


def test_a_zip_member_that_cannot_be_unpacked_is_a_failed_fit_naming_it(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    packed = io.BytesIO()
    with zipfile.ZipFile(packed, "w") as archive:
        archive.writestr("good.csv", GOOD)
        archive.writestr("broken.csv", OTHER)
    damaged = packed.getvalue()
    at = damaged.rindex(OTHER[200:240])  # a byte of broken.csv's data: its CRC fails
    damaged = damaged[:at] + bytes([damaged[at] ^ 1]) + damaged[at + 1 :]
    files = [("file", ("runs.zip", damaged, "application/zip"))]
    batch = _done(client, client.post("/v1/batches", files=files, data=COMMON).json()["location"])
    items = {i["file"]: i for i in client.get(batch["summary_location"]).json()["items"]}
    assert items["good.csv"]["status"] == "succeeded"
    assert items["broken.csv"]["status"] == "failed"
    assert "broken.csv" in items["broken.csv"]["error"]["detail"]


def test_a_file_that_breaks_its_reader_is_its_own_failed_fit_not_the_batchs(
    stored_client: Callable[..., TestClient], monkeypatch: pytest.MonkeyPatch
) -> None:
    keep = batches_route.keep_measurement

    async def breaking(*args: Any, **kwargs: Any) -> Any:
        if kwargs["filename"] == "b.csv":
            raise WorkerLostError(-9, 1)  # killed while it read this file
        return await keep(*args, **kwargs)

    monkeypatch.setattr(batches_route, "keep_measurement", breaking)
    client = stored_client()
    files = [("file", ("a.csv", GOOD, "text/csv")), ("file", ("b.csv", OTHER, "text/csv"))]
    accepted = client.post("/v1/batches", files=files, data=COMMON)
    assert accepted.status_code == 202, accepted.text
    batch = _done(client, accepted.headers["location"])
    assert batch["counts"]["succeeded"] == 1 and batch["counts"]["failed"] == 1
    (_, broken) = client.get(batch["summary_location"]).json()["items"]
    assert broken["error"]["type"] == "/problems/worker-lost"
    assert broken["error"]["file"] == "b.csv"


def test_a_retried_batch_with_its_idempotency_key_is_the_same_batch(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False)
    files = [("file", ("a.csv", GOOD, "text/csv")), ("file", ("c.csv", OTHER, "text/csv"))]
    key = {"Idempotency-Key": "campaign-7"}
    first = client.post("/v1/batches", files=files, data=COMMON, headers=key)
    again = client.post("/v1/batches", files=files, data=COMMON, headers=key)
    assert first.status_code == again.status_code == 202, again.text
    assert again.json()["id"] == first.json()["id"]
    assert again.headers["location"] == first.headers["location"]
    assert len(client.get("/v1/fits", params={"limit": 100}).json()["items"]) == 2
    other = [("file", ("a.csv", GOOD, "text/csv"))]
    reused = client.post("/v1/batches", files=other, data=COMMON, headers=key)
    assert_problem(reused, 422, type="/problems/idempotency-key-reused")
    unkeyed = client.post("/v1/batches", files=files, data=COMMON)
    assert unkeyed.json()["id"] != first.json()["id"]  # no key: a new batch each time


def test_a_retry_that_would_pass_the_queue_cap_is_429_and_queues_nothing(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    fixed = ["alpha=0.6", "beta1=0.1", "beta2=4", "xi1=0.2", "xi2=0.3"]  # nothing left to fit
    files = [("file", ("a.csv", GOOD, "text/csv")), ("file", ("c.csv", OTHER, "text/csv"))]
    accepted = client.post("/v1/batches", files=files, data={**COMMON, "fixed": fixed})
    location = accepted.json()["location"]
    assert _done(client, location)["counts"]["failed"] == 2
    capped = stored_client(max_queued_per_key=1, run_fits=False)
    refused = capped.post(f"{location}/retry")
    assert_problem(refused, 429, type="/problems/too-many-queued")
    assert capped.get(location).json()["counts"]["failed"] == 2


def test_a_fit_deleted_from_a_batch_is_no_longer_waited_for(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False)
    files = [("file", ("a.csv", GOOD, "text/csv")), ("file", ("c.csv", OTHER, "text/csv"))]
    batch = client.post("/v1/batches", files=files, data=COMMON).json()
    (first, _) = client.get(batch["summary_location"]).json()["items"]
    assert client.post(f"/v1/fits/{first['fit_id']}/cancel").status_code == 200
    assert client.delete(f"/v1/fits/{first['fit_id']}").status_code == 204
    now = client.get(batch["location"]).json()
    assert now["total"] == 2 and now["done"] == 1 and now["counts"]["queued"] == 1

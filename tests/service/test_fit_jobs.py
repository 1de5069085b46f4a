"""``/v1/fits``: queued, run in the background, kept, retried once, cancelled, listed."""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Callable
from datetime import UTC, datetime, timedelta, timezone
from typing import Any

import numpy as np
from fastapi.testclient import TestClient
from sqlalchemy import update

from model import SuspensionParameters, transmissibility
from service.load_case_example import CAMPAIGN, case_arrays, nominal_constants
from service.load_case_schemas import LoadCasesRequest
from service.progress import QUIET_S
from service.store import open_store
from service.store.tables import fits
from tests.service.problem import assert_problem
from tests.service.stored import (
    EXAMPLE,
    MASS,
    QUICK,
    STIFFNESS,
    slow_measurement,
    store_url,
    stored_client,
    upload_example,
    wait_final,
)
from tests.service.waiting import wait_for

__all__ = ["store_url", "stored_client"]  # fixtures


def _fit(measurement_id: str, **extra: Any) -> dict[str, Any]:
    body = {"measurement_id": measurement_id, "mass": MASS, "stiffness": STIFFNESS,
            "options": dict(QUICK)}  # fmt: skip
    body.update(extra)
    return body


def test_a_fit_waited_for_answers_201_with_the_result_of_identify(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    measurement = upload_example(client).json()["id"]
    answer = client.post("/v1/fits", json=_fit(measurement, labels={"specimen": "S1"}),
                         headers={"Prefer": "wait=60"})  # fmt: skip
    assert answer.status_code == 201, answer.text
    assert answer.headers["preference-applied"] == "wait=60"
    fit = answer.json()
    assert fit["status"] == "succeeded" and fit["attempts"] == 1
    assert answer.headers["location"] == fit["location"] == f"/v1/fits/{fit['id']}"
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    form = {"mass": str(MASS), "stiffness": str(STIFFNESS), "options": json.dumps(QUICK)}
    direct = client.post("/v1/identify/upload", files=files, data=form).json()
    for name, estimate in direct["parameters"].items():
        assert fit["result"]["parameters"][name]["value"] == estimate["value"]
    assert fit["options"]["intervals"] == "wald" and fit["labels"] == {"specimen": "S1"}
    assert fit["result"]["provenance"]["options"] == fit["options"]
    assert fit["progress"] is None  # done within QUIET_S: no stage written


def test_a_longer_fit_reports_its_stages(stored_client: Callable[..., TestClient]) -> None:
    client = stored_client(max_upload_bytes=10 * 1024 * 1024, max_points=400_000)
    files = {"file": ("big.csv", slow_measurement(), "text/csv")}
    form = {"mass": str(MASS), "stiffness": str(STIFFNESS)}
    fit = client.post("/v1/fits", files=files, data=form, headers={"Prefer": "wait=120"}).json()
    assert fit["status"] == "succeeded" and fit["elapsed_s"] > QUIET_S
    assert fit["progress"]["stage"] == "diagnosis"
    assert fit["progress"]["starts_done"] == fit["result"]["n_starts"] > 0
    assert fit["progress"]["intervals_done"] == 1 + len(fit["result"]["alternatives"])


def test_a_fit_is_accepted_at_once_and_found_again_when_done(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    form = {"mass": str(MASS), "stiffness": str(STIFFNESS), "options": json.dumps(QUICK),
            "labels": "rig=R2"}  # fmt: skip
    accepted = client.post("/v1/fits", files=files, data=form)
    assert accepted.status_code == 202, accepted.text
    assert accepted.json()["status"] in ("queued", "running")
    done = wait_final(client, accepted.headers["location"])
    assert done["status"] == "succeeded" and done["measurement_id"] is not None
    assert client.get(f"/v1/measurements/{done['measurement_id']}").json()["labels"] == {
        "rig": "R2"
    }


def test_a_fit_of_json_arrays_keeps_them_as_a_measurement(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    f = np.geomspace(0.1, 10, 60)
    h = transmissibility(SuspensionParameters(mass=MASS, stiffness=STIFFNESS), f)
    arrays = {"frequency_hz": f.tolist(), "magnitude": np.abs(h).tolist(),
              "phase_rad": np.unwrap(np.angle(h)).tolist()}  # fmt: skip
    body = {"measurement": arrays, "mass": MASS, "stiffness": STIFFNESS, "options": QUICK}
    fit = client.post("/v1/fits", json=body, headers={"Prefer": "wait=60"}).json()
    assert fit["status"] == "succeeded"
    assert (
        abs(fit["result"]["parameters"]["alpha"]["value"] - 0.6) < 1e-3
        or (fit["result"]["alternatives"])
    )
    assert client.get(f"/v1/measurements/{fit['measurement_id']}").status_code == 200


def test_a_refused_fit_is_stored_failed_with_its_problem(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    measurement = upload_example(client).json()["id"]
    fixed = {"alpha": 0.6, "beta1": 0.1, "beta2": 4.0, "xi1": 0.2, "xi2": 0.3}
    fit = client.post("/v1/fits", json=_fit(measurement, fixed=fixed),
                      headers={"Prefer": "wait=60"}).json()  # fmt: skip
    assert fit["status"] == "failed" and fit["result"] is None
    assert fit["error"]["type"] == "/problems/identification-failed"
    assert "fixed" in fit["error"]["detail"]


def test_bad_requests_are_refused_before_anything_is_queued(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    assert_problem(client.post("/v1/fits", json=_fit("nope")), 404, resource="measurement")
    assert_problem(client.post("/v1/fits", json={"mass": 1, "stiffness": 1}), 422)
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    assert_problem(client.post("/v1/fits", files=files, data={"mass": "1"}), 422,
                   field="stiffness")  # fmt: skip
    measurement = upload_example(client).json()["id"]
    bad = client.post("/v1/fits", json=_fit(measurement, options={"intervals": "guess"}))
    assert_problem(bad, 422, field="options.intervals")
    assert client.get("/v1/fits").json()["items"] == []


def test_a_retry_with_its_idempotency_key_gets_the_same_fit(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    measurement = upload_example(client).json()["id"]
    key = {"Idempotency-Key": "rig-7-run-12"}
    first = client.post("/v1/fits", json=_fit(measurement), headers=key)
    again = client.post("/v1/fits", json=_fit(measurement), headers=key)
    assert first.status_code == again.status_code == 202
    assert again.json()["id"] == first.json()["id"]
    other = client.post("/v1/fits", json=_fit(measurement, labels={"x": "y"}), headers=key)
    assert_problem(other, 422, type="/problems/idempotency-key-reused",
                   idempotency_key="rig-7-run-12")  # fmt: skip
    assert len(client.get("/v1/fits").json()["items"]) == 1


def test_queued_fits_per_key_are_capped_with_429(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False, max_queued_per_key=2)
    measurement = upload_example(client).json()["id"]
    for _ in range(2):
        assert client.post("/v1/fits", json=_fit(measurement)).status_code == 202
    refused = client.post("/v1/fits", json=_fit(measurement))
    assert_problem(refused, 429, type="/problems/too-many-queued", limit=2)
    assert int(refused.headers["retry-after"]) > 0


def test_a_queued_fit_is_cancelled_and_only_a_finished_one_deleted(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False)
    measurement = upload_example(client).json()["id"]
    location = client.post("/v1/fits", json=_fit(measurement)).headers["location"]
    assert_problem(client.delete(location), 409, type="/problems/state-conflict")
    cancelled = client.post(f"{location}/cancel")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    assert client.post(f"{location}/cancel").json()["status"] == "cancelled"  # again: the same
    assert client.delete(location).status_code == 204
    assert_problem(client.get(location), 404, resource="fit")


def test_fits_are_listed_by_state_label_and_time(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(run_fits=False)
    measurement = upload_example(client).json()["id"]
    a = client.post("/v1/fits", json=_fit(measurement, labels={"load_case": "tare"})).json()
    b = client.post("/v1/fits", json=_fit(measurement, labels={"load_case": "laden"})).json()
    client.post(f"{a['location']}/cancel")

    def ids(**params: Any) -> list[str]:
        answer = client.get("/v1/fits", params=params)
        assert answer.status_code == 200, answer.text
        return [f["id"] for f in answer.json()["items"]]

    assert ids() == [b["id"], a["id"]]
    assert ids(status="cancelled") == [a["id"]]
    assert ids(status=["queued", "cancelled"]) == [b["id"], a["id"]]
    assert ids(**{"label.load_case": "laden"}) == [b["id"]]
    assert ids(created_after=b["created_at"]) == [b["id"]]
    later = datetime.fromisoformat(b["created_at"]).astimezone(timezone(timedelta(hours=5)))
    assert ids(created_after=later.isoformat()) == [b["id"]]  # an offset, as given
    assert ids(created_before=later.isoformat()) == [a["id"]]
    assert ids(created_before=b["created_at"]) == [a["id"]]
    page = client.get("/v1/fits", params={"limit": 1}).json()
    assert page["items"][0]["result"] is None and page["next_cursor"]
    assert ids(limit=1, cursor=page["next_cursor"]) == [a["id"]]


def test_a_fit_accepted_before_a_restart_is_run_after_it(
    stored_client: Callable[..., TestClient],
) -> None:
    before = stored_client(run_fits=False)
    measurement = upload_example(before).json()["id"]
    location = before.post("/v1/fits", json=_fit(measurement)).headers["location"]
    before.__exit__(None, None, None)  # the first server stops, its fit still queued
    after = stored_client()
    assert wait_final(after, location)["status"] == "succeeded"


def test_a_queued_fit_whose_measurement_is_deleted_fails_as_not_found(
    stored_client: Callable[..., TestClient],
) -> None:
    before = stored_client(run_fits=False)
    measurement = upload_example(before).json()["id"]
    location = before.post("/v1/fits", json=_fit(measurement)).headers["location"]
    assert before.delete(f"/v1/measurements/{measurement}").status_code == 204
    before.__exit__(None, None, None)
    fit = wait_final(stored_client(), location)
    assert fit["status"] == "failed" and fit["error"]["type"].endswith("/not-found")
    assert measurement in fit["error"]["detail"]


def _slow_fit_running(client: TestClient) -> str:
    """Queue a fit of 400 000 points (a few seconds) and wait until a worker computes it;
    its location."""
    pool = client.app.state.pool  # type: ignore[attr-defined]
    files = {"file": ("big.csv", slow_measurement(), "text/csv")}
    form = {"mass": str(MASS), "stiffness": str(STIFFNESS)}
    posted = client.post("/v1/fits", files=files, data=form)
    assert posted.status_code == 202, posted.text
    location: str = posted.headers["location"]
    wait_for(
        lambda: client.get(location).json()["status"] == "running" and pool.stats().busy > 0,
        seconds=60.0,
    )
    return location


def test_a_fit_whose_worker_is_killed_is_run_again(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(max_upload_bytes=10 * 1024 * 1024, max_points=400_000)
    pool = client.app.state.pool  # type: ignore[attr-defined]
    worker_pid = pool.submit(os.getpid).result(timeout=60)
    location = _slow_fit_running(client)
    time.sleep(0.5)  # well inside its reading and fit (about 4 s), past the hand-over
    assert pool.stats().busy == 1
    os.kill(worker_pid, signal.SIGKILL)
    done = wait_final(client, location, timeout_s=120)
    assert done["status"] == "succeeded" and done["attempts"] == 2, done


def test_a_fit_whose_lease_lapsed_while_it_ran_here_is_not_run_twice(
    stored_client: Callable[..., TestClient], store_url: str
) -> None:
    client = stored_client(max_upload_bytes=10 * 1024 * 1024, max_points=400_000, workers=2,
                           fit_lease_s=2.0)  # fmt: skip
    pool = client.app.state.pool  # type: ignore[attr-defined]
    location = _slow_fit_running(client)
    deadline = time.monotonic() + 60
    # the lease lapses while the fit runs (as when the store is away longer than it):
    # the replica's own recovery puts it back in the queue, and its free worker may take it
    engine = open_store(store_url)
    with engine.begin() as connection:
        connection.execute(update(fits).values(lease_until=datetime.now(UTC) - timedelta(1)))
    engine.dispose()
    busiest = 0
    while client.get(location).json()["status"] not in ("succeeded", "failed"):
        busiest = max(busiest, pool.stats().busy)
        assert time.monotonic() < deadline + 60
        time.sleep(0.02)
    done = client.get(location).json()
    assert done["status"] == "succeeded" and busiest == 1, (done, busiest)


def test_cancelling_a_running_fit_stops_its_worker(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(max_upload_bytes=10 * 1024 * 1024, max_points=400_000)
    pool = client.app.state.pool  # type: ignore[attr-defined]
    location = _slow_fit_running(client)
    assert client.post(f"{location}/cancel").json()["status"] == "cancelled"
    cancelled_at = time.monotonic()
    while pool.pending:
        # stopped within about a second, not after the 3 s or so its fit has left
        assert time.monotonic() - cancelled_at < 2.5
        time.sleep(0.02)
    wait_for(lambda: pool.stats().restarts == 1, seconds=30.0)  # its worker killed and replaced
    assert client.get(location).json()["status"] == "cancelled"


def test_a_load_case_fit_is_a_stored_fit_too(stored_client: Callable[..., TestClient]) -> None:
    client = stored_client()
    (example, *_) = LoadCasesRequest.model_json_schema()["examples"]
    example = example | {"options": {"intervals": "wald", "max_starts": 64}}
    direct = client.post("/v1/identify/load-cases", json=example).json()
    body = {"load_cases": example, "labels": {"specimen": "AS-1"}}
    answer = client.post("/v1/fits/load-cases", json=body, headers={"Prefer": "wait=120"})
    assert answer.status_code == 201, answer.text
    fit = answer.json()
    assert fit["kind"] == "load_cases" and fit["status"] == "succeeded"
    for name, estimate in direct["constants"].items():
        assert fit["result"]["constants"][name]["value"] == estimate["value"]
    listed = client.get("/v1/fits", params={"label.specimen": "AS-1"}).json()["items"]
    assert [f["kind"] for f in listed] == ["load_cases"]
    bad = client.post("/v1/fits/load-cases", json={"load_cases": {"cases": []}})
    assert_problem(bad, 422, type="/problems/invalid-request")


def test_a_longer_load_case_fit_reports_its_intervals_as_they_are_done(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    f = np.geomspace(0.1, 10.0, 3000)  # dense: the fit takes longer than QUIET_S
    cases = [
        {"measurement": case_arrays(nominal_constants(), m, p, f), "mass": m,
         "gauge_pressure_pa": p, "label": label}
        for label, (m, p) in CAMPAIGN.items()
    ]  # fmt: skip
    body = {"load_cases": {"cases": cases, "options": {"intervals": "profile"}}}
    fit = client.post("/v1/fits/load-cases", json=body, headers={"Prefer": "wait=120"}).json()
    assert fit["status"] == "succeeded", fit
    n = fit["result"]["statistics"]["n_free"]
    assert fit["progress"] == {"stage": "intervals", "starts_done": 512, "intervals_total": n,
                               "intervals_done": n}  # fmt: skip


def test_a_seed_past_64_bits_is_a_422_not_a_500(stored_client: Callable[..., TestClient]) -> None:
    client = stored_client(run_fits=False)
    measurement = upload_example(client).json()["id"]
    body = _fit(measurement, options={**QUICK, "seed": 2**64})
    assert_problem(client.post("/v1/fits", json=body), 422, field="options.seed")
    (example, *_) = LoadCasesRequest.model_json_schema()["examples"]
    cases = {**example, "options": {"seed": 2**64}}
    bad = client.post("/v1/fits/load-cases", json={"load_cases": cases})
    assert_problem(bad, 422, field="load_cases.options.seed")

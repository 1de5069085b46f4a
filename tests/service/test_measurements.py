"""``/v1/measurements``: kept once per key and bytes, read back as uploaded, found by label."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from fastapi.testclient import TestClient

from fitting import read_measurement
from tests.service.problem import assert_problem
from tests.service.stored import EXAMPLE, store_url, stored_client, upload_example

__all__ = ["store_url", "stored_client"]  # fixtures


def test_an_upload_is_kept_and_the_same_bytes_again_find_it(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    first = upload_example(client, labels=["specimen=AS-1", "rig=R2"])
    assert first.status_code == 201
    body = first.json()
    assert first.headers["location"] == body["location"] == f"/v1/measurements/{body['id']}"
    assert body["labels"] == {"specimen": "AS-1", "rig": "R2"}
    assert body["n_points"] == 200 and body["has_phase"] and body["filename"] == "measurement.csv"
    again = upload_example(client)
    assert again.status_code == 200 and again.json()["id"] == body["id"]


def test_a_measurement_is_read_back_as_parsed_arrays_and_as_the_file(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    location = upload_example(client).headers["location"]
    arrays = client.get(location).json()["arrays"]
    m = read_measurement(EXAMPLE)
    assert arrays["frequency_hz"] == m.frequency_hz.tolist()
    assert arrays["magnitude"] == m.magnitude.tolist()
    raw = client.get(location, headers={"Accept": "text/csv"})
    assert raw.content == EXAMPLE.read_bytes()
    assert 'filename="measurement.csv"' in raw.headers["content-disposition"]


def test_json_arrays_are_kept_and_given_back_as_csv(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    arrays = {"frequency_hz": [0.5 + 0.1 * i for i in range(12)], "magnitude": [1.0] * 12}
    made = client.post("/v1/measurements", json={"measurement": arrays, "labels": {"a": "b"}})
    assert made.status_code == 201, made.text
    assert made.json()["media_type"] == "application/json"
    csv = client.get(made.headers["location"], headers={"Accept": "text/csv"}).text
    assert csv.splitlines()[1] == "frequency_hz,magnitude"
    same = client.post("/v1/measurements", json={"measurement": arrays})
    assert same.status_code == 200 and same.json()["id"] == made.json()["id"]


def test_measurements_are_listed_by_label_a_page_at_a_time(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    made = []
    for i in range(5):
        arrays = {"frequency_hz": [1.0 + j for j in range(10)], "magnitude": [1.0 + i] * 10}
        specimen = "S1" if i % 2 == 0 else "S2"
        body = {"measurement": arrays, "labels": {"specimen": specimen}}
        made.append((specimen, client.post("/v1/measurements", json=body).json()["id"]))
    wanted = [i for s, i in reversed(made) if s == "S1"]
    first = client.get("/v1/measurements", params={"label.specimen": "S1", "limit": 2}).json()
    cursor = first["next_cursor"]
    params = {"label.specimen": "S1", "limit": 2, "cursor": cursor}
    rest = client.get("/v1/measurements", params=params).json()
    assert [m["id"] for m in first["items"] + rest["items"]] == wanted
    assert rest["next_cursor"] is None and rest["items"][0]["arrays"] is None
    assert_problem(client.get("/v1/measurements", params={"cursor": "junk"}), 422,
                   field="query.cursor")  # fmt: skip


def test_a_deleted_measurement_is_gone(stored_client: Callable[..., TestClient]) -> None:
    client = stored_client()
    location = upload_example(client).headers["location"]
    assert client.delete(location).status_code == 204
    assert_problem(client.get(location), 404, resource="measurement")
    assert_problem(client.delete(location), 404)


def test_a_file_that_cannot_be_read_is_refused_at_upload_naming_the_line(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    bad = EXAMPLE.read_bytes().replace(b"\n0.2", b"\nx0.2", 1)
    answer = client.post("/v1/measurements", files={"file": ("bad.csv", bad, "text/csv")})
    body = assert_problem(answer, 422, type="/problems/invalid-measurement")
    assert body["row"] is not None and body["column"] is not None
    assert client.get("/v1/measurements").json()["items"] == []


@pytest.mark.parametrize(
    ("data", "field"),
    [({"labels": ["bad key=1"]}, "labels"), ({"labels": ['{"a": 1}']}, "labels")],
)
def test_bad_labels_are_refused_by_name(
    stored_client: Callable[..., TestClient], data: dict[str, list[str]], field: str
) -> None:
    assert_problem(upload_example(stored_client(), **data), 422, field=field)


def test_a_post_without_a_file_or_json_names_the_file(
    stored_client: Callable[..., TestClient],
) -> None:
    answer = stored_client().post("/v1/measurements", data={"labels": "a=b"})
    assert_problem(answer, 422, field="file")


def test_another_key_never_learns_that_a_measurement_exists(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client(api_keys="key-one,key-two")
    one, two = ({"Authorization": f"Bearer key-{k}"} for k in ("one", "two"))
    files = {"file": ("m.csv", EXAMPLE.read_bytes(), "text/csv")}
    mine = client.post("/v1/measurements", files=files, headers=one)
    assert mine.status_code == 201
    assert_problem(client.get(mine.headers["location"], headers=two), 404)
    theirs = client.post("/v1/measurements", files=files, headers=two)
    assert theirs.status_code == 201 and theirs.json()["id"] != mine.json()["id"]
    assert [m["id"] for m in client.get("/v1/measurements", headers=two).json()["items"]] == [
        theirs.json()["id"]
    ]
    assert client.get("/v1/measurements").status_code == 401


def test_a_csv_sent_as_json_is_kept_as_a_file_and_read_as_one(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    files = {"file": ("m.json", EXAMPLE.read_bytes(), "application/json")}
    made = client.post("/v1/measurements", files=files)
    assert made.status_code == 201, made.text
    assert made.json()["media_type"] == "application/octet-stream"
    assert client.get(made.headers["location"]).json()["n_points"] == 200


def test_the_same_bytes_read_another_way_are_another_measurement(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    first = upload_example(client).json()
    columns = ["frequency_hz=Frequency (Hz)", "magnitude=Magnitude [-]"]
    other = upload_example(client, columns=columns)
    assert other.status_code == 201 and other.json()["id"] != first["id"]
    assert not other.json()["has_phase"]
    assert upload_example(client, columns=columns).json()["id"] == other.json()["id"]


def test_a_label_with_a_control_character_is_refused_on_every_backend(
    stored_client: Callable[..., TestClient],
) -> None:
    client = stored_client()
    assert_problem(upload_example(client, labels=["specimen=a\x00b"]), 422, field="labels")
    listed = client.get("/v1/measurements", params={"label.specimen": "a\x00b"})
    assert_problem(listed, 422, field="query.label")

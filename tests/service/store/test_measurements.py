"""Stored measurements: once per key and bytes, private to their key, found by label."""

from __future__ import annotations

import hashlib
from typing import Any

import pytest
from sqlalchemy import Engine

from service.store import NotFoundError
from service.store.measurements import (
    add_measurement,
    delete_measurement,
    get_measurement,
    list_measurements,
)


def _add(engine: Engine, owner: str, content: bytes, **labels: str) -> tuple[dict[str, Any], bool]:
    return add_measurement(
        engine, owner, content=content, media_type="text/csv", filename="m.csv",
        reading={}, summary={"n_points": 3}, labels=labels,
    )  # fmt: skip


def test_the_same_bytes_from_the_same_key_are_one_measurement(engine: Engine) -> None:
    first, created = _add(engine, "key-a", b"1,2\n", specimen="S1")
    again, created_again = _add(engine, "key-a", b"1,2\n", specimen="other")
    assert created and not created_again
    assert again["id"] == first["id"] and again["labels"] == {"specimen": "S1"}
    assert first["sha256"] == hashlib.sha256(b"1,2\n").hexdigest()


def test_another_key_never_sees_a_measurement(engine: Engine) -> None:
    mine, _ = _add(engine, "key-a", b"1,2\n")
    theirs, created = _add(engine, "key-b", b"1,2\n")
    assert created and theirs["id"] != mine["id"]
    with pytest.raises(NotFoundError):
        get_measurement(engine, "key-b", mine["id"])
    with pytest.raises(NotFoundError):
        delete_measurement(engine, "key-b", mine["id"])
    assert get_measurement(engine, "key-a", mine["id"], content=True)["content"] == b"1,2\n"


def test_labels_filter_and_pages_follow_each_other_newest_first(engine: Engine) -> None:
    made = [_add(engine, "k", f"{i}\n".encode(), specimen="S1" if i % 2 else "S2", rig="R")[0]
            for i in range(7)]  # fmt: skip
    odd = [m["id"] for m in made if m["labels"]["specimen"] == "S1"][::-1]
    seen: list[str] = []
    cursor = None
    while True:
        page = list_measurements(engine, "k", labels={"specimen": "S1", "rig": "R"}, limit=2,
                                 cursor=cursor)  # fmt: skip
        seen += [r["id"] for r in page.rows]
        assert all("content" not in r for r in page.rows)
        if page.next_cursor is None:
            break
        cursor = page.next_cursor
    assert seen == odd
    assert list_measurements(engine, "k", labels={"specimen": "none"}, limit=5).rows == []


def test_a_deleted_measurement_is_gone_and_its_labels_with_it(engine: Engine) -> None:
    row, _ = _add(engine, "k", b"x\n", specimen="S1")
    delete_measurement(engine, "k", row["id"])
    with pytest.raises(NotFoundError):
        get_measurement(engine, "k", row["id"])
    assert list_measurements(engine, "k", labels={"specimen": "S1"}, limit=5).rows == []
    again, created = _add(engine, "k", b"x\n")
    assert created and again["id"] != row["id"]

"""Stored fits: queued once per idempotency key, claimed by one worker, finished once."""

from __future__ import annotations

import threading
import time
from datetime import UTC, datetime, timedelta
from typing import Any

import pytest
from sqlalchemy import Engine, create_engine, func, select, text, update
from sqlalchemy.engine import make_url
from sqlalchemy.pool import NullPool

import service.store.fits as fits_store
from service.store import (
    IdempotencyConflictError,
    NotFoundError,
    QueuedPerKeyError,
    StateConflictError,
    open_store,
    upgrade,
)
from service.store.fits import (
    cancel_fit,
    claim_fits,
    create_fit,
    delete_fit,
    finish_fit,
    get_fit,
    held_fits,
    list_fits,
    queued_in,
    recover,
    take_back,
)
from service.store.measurements import add_measurement, delete_measurement, get_measurement
from service.store.tables import fits


def _create(engine: Engine, owner: str = "k", **extra: Any) -> tuple[dict[str, Any], bool]:
    given: dict[str, Any] = {
        "request": {"mass": 1.0}, "request_sha256": "r" * 64, "options": {},
        "labels": {}, "measurement_id": None, "version": "0.1.0",
    }  # fmt: skip
    given.update(extra)
    return create_fit(engine, owner, **given)


def test_a_retried_request_with_its_idempotency_key_gets_the_same_fit(engine: Engine) -> None:
    first, created = _create(engine, idempotency_key="abc")
    again, created_again = _create(engine, idempotency_key="abc")
    assert created and not created_again and again["id"] == first["id"]
    with pytest.raises(IdempotencyConflictError, match="abc"):
        _create(engine, idempotency_key="abc", request_sha256="s" * 64)
    other, created_other = _create(engine, owner="another", idempotency_key="abc")
    assert created_other and other["id"] != first["id"]


def test_queued_fits_per_key_are_capped(engine: Engine) -> None:
    for _ in range(3):
        _create(engine, max_queued=3)
    with pytest.raises(QueuedPerKeyError) as caught:
        _create(engine, max_queued=3)
    assert caught.value.limit == 3
    _create(engine, owner="another", max_queued=3)


def test_requests_at_once_cannot_pass_the_cap_together(engine: Engine) -> None:
    start = threading.Barrier(8)
    outcomes: list[str] = []

    def post() -> None:
        start.wait()
        try:
            _create(engine, max_queued=3)
            outcomes.append("queued")
        except QueuedPerKeyError:
            outcomes.append("refused")

    threads = [threading.Thread(target=post) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(outcomes) == ["queued"] * 3 + ["refused"] * 5
    assert len(list_fits(engine, "k", limit=100).rows) == 3


def test_leases_are_timed_by_the_database_servers_clock(
    engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    if engine.dialect.name == "sqlite":
        pytest.skip("a SQLite store's replicas share one machine, and its clock")
    fit, _ = _create(engine)
    # a replica whose clock runs an hour ahead of the server's
    ahead = datetime.now(UTC) + timedelta(hours=1)
    monkeypatch.setattr(fits_store, "now", lambda: ahead)
    (row,) = claim_fits(engine, "w", 1, lease_s=60)
    assert recover(engine, max_attempts=2) == (0, 0)  # its lease has a minute to run
    assert get_fit(engine, "k", fit["id"])["status"] == "running"
    with engine.connect() as connection:
        server_now = connection.execute(select(func.now())).scalar_one()
    assert abs((row["lease_until"] - server_now).total_seconds() - 60) < 5


def test_concurrent_workers_claim_every_fit_exactly_once(engine: Engine) -> None:
    made = {_create(engine)[0]["id"] for _ in range(40)}
    claimed: list[str] = []
    lock = threading.Lock()

    def work(name: str) -> None:
        while True:
            rows = claim_fits(engine, name, 3, lease_s=60)
            if not rows:
                return
            with lock:
                claimed.extend(r["id"] for r in rows)
            for r in rows:
                assert finish_fit(engine, r["id"], name, result={"ok": True}, elapsed_s=0.0)

    threads = [threading.Thread(target=work, args=(f"w{i}",)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(claimed) == sorted(made)
    assert {r["status"] for r in list_fits(engine, "k", limit=100).rows} == {"succeeded"}


def test_claims_take_the_oldest_first_and_lease_them(engine: Engine) -> None:
    ids = [_create(engine)[0]["id"] for _ in range(3)]
    (row,) = claim_fits(engine, "w", 1, lease_s=30)
    assert row["id"] == ids[0] and row["status"] == "running" and row["attempts"] == 1
    # (the lease on the database server's clock, the start on the replica's)
    assert (row["lease_until"] - row["started_at"]).total_seconds() == pytest.approx(30, abs=1)


def test_a_fit_whose_lease_ran_out_is_run_again_then_failed_with_the_reason(
    engine: Engine,
) -> None:
    fit, _ = _create(engine)
    for attempt in (1, 2):
        (row,) = claim_fits(engine, f"w{attempt}", 1, lease_s=0.01)
        assert row["attempts"] == attempt
        time.sleep(0.05)
        assert recover(engine, max_attempts=2) == ((1, 0) if attempt == 1 else (0, 1))
    row = get_fit(engine, "k", fit["id"])
    assert row["status"] == "failed" and "2 times" in row["error"]["detail"]
    assert not finish_fit(engine, fit["id"], "w2", result={"late": True})


def test_a_worker_takes_back_a_fit_whose_lease_lapsed_unless_another_has_it(
    engine: Engine,
) -> None:
    mine, _ = _create(engine)
    theirs, _ = _create(engine)
    claim_fits(engine, "w", 2, lease_s=0.01)
    time.sleep(0.05)
    assert recover(engine, max_attempts=2) == (2, 0)
    assert held_fits(engine, "w", [mine["id"], theirs["id"]]) == set()
    (row,) = claim_fits(engine, "other", 1, lease_s=60)
    assert row["id"] == mine["id"]  # the oldest
    assert take_back(engine, "w", [mine["id"], theirs["id"]], lease_s=60) == {theirs["id"]}
    assert held_fits(engine, "w", [mine["id"], theirs["id"]]) == {theirs["id"]}
    again = get_fit(engine, "k", theirs["id"])
    assert again["status"] == "running" and again["attempts"] == 1  # not counted twice
    assert finish_fit(engine, theirs["id"], "w", result={"ok": True})


def test_a_cancelled_running_fit_keeps_no_late_result(engine: Engine) -> None:
    fit, _ = _create(engine)
    claim_fits(engine, "w", 1, lease_s=60)
    assert cancel_fit(engine, "k", fit["id"])["status"] == "cancelled"
    assert not finish_fit(engine, fit["id"], "w", result={"late": True})
    assert get_fit(engine, "k", fit["id"])["result"] is None
    with pytest.raises(StateConflictError):
        done, _ = _create(engine)
        claim_fits(engine, "w", 1, lease_s=60)
        finish_fit(engine, done["id"], "w", result={})
        cancel_fit(engine, "k", done["id"])


def test_only_a_finished_fit_can_be_deleted(engine: Engine) -> None:
    fit, _ = _create(engine, labels={"specimen": "S1"})
    with pytest.raises(StateConflictError, match="queued"):
        delete_fit(engine, "k", fit["id"])
    with pytest.raises(NotFoundError):
        delete_fit(engine, "another", fit["id"])
    cancel_fit(engine, "k", fit["id"])
    delete_fit(engine, "k", fit["id"])
    with pytest.raises(NotFoundError):
        get_fit(engine, "k", fit["id"])


def test_fits_are_listed_by_state_label_and_time(engine: Engine) -> None:
    a, _ = _create(engine, labels={"specimen": "S1"})
    b, _ = _create(engine, labels={"specimen": "S2"})
    with engine.begin() as connection:
        connection.execute(update(fits).where(fits.c.id == a["id"]).values(status="failed"))
    assert [r["id"] for r in list_fits(engine, "k", status=["failed"]).rows] == [a["id"]]
    assert [r["id"] for r in list_fits(engine, "k", labels={"specimen": "S2"}).rows] == [b["id"]]
    after = list_fits(engine, "k", created_after=b["created_at"]).rows
    assert [r["id"] for r in after] == [b["id"]]
    assert list_fits(engine, "another").rows == []


def test_a_capped_fits_labels_are_indexed_with_it_and_a_refused_ones_are_not(
    engine: Engine,
) -> None:
    kept, _ = _create(engine, labels={"specimen": "S1", "rig": "R2"}, max_queued=1)
    with pytest.raises(QueuedPerKeyError):
        _create(engine, labels={"specimen": "S1"}, max_queued=1)
    for tags in ({"specimen": "S1"}, {"rig": "R2"}, {"specimen": "S1", "rig": "R2"}):
        assert [r["id"] for r in list_fits(engine, "k", labels=tags).rows] == [kept["id"]]
    assert list_fits(engine, "k", labels={"rig": "R1"}).rows == []


def test_a_fit_of_a_measurement_deleted_meanwhile_is_not_found(engine: Engine) -> None:
    """The route reads the measurement, then makes the fit: a delete between the two."""
    if engine.dialect.name == "sqlite":
        pytest.skip("SQLite does not enforce the foreign key: the fit fails when it runs")
    with pytest.raises(NotFoundError, match="no-such-measurement"):
        _create(engine, measurement_id="no-such-measurement")


def test_claims_take_turns_between_keys_so_a_long_queue_does_not_starve_another(
    engine: Engine,
) -> None:
    long_queue = [_create(engine, owner="lab-a")[0]["id"] for _ in range(4)]
    (one, _) = _create(engine, owner="lab-b")
    first = [r["id"] for r in claim_fits(engine, "w1", 2, 60.0)]
    assert first == [long_queue[0], one["id"]]  # each key's oldest, oldest first
    rest = [r["id"] for r in claim_fits(engine, "w1", 10, 60.0)]
    assert rest == long_queue[1:]


def test_a_claim_reads_each_fits_measurement_with_it(engine: Engine) -> None:
    def keep(owner: str, content: bytes) -> str:
        row, _ = add_measurement(engine, owner, content=content, media_type="text/csv",
                                 filename="m.csv", reading={}, summary={"arrays": {"f": [1.0]}},
                                 labels={})  # fmt: skip
        return str(row["id"])

    mine, gone = keep("k", b"f,m\n1,2\n"), keep("k", b"f,m\n3,4\n")
    of_mine = _create(engine, measurement_id=mine)[0]["id"]
    of_gone = _create(engine, measurement_id=gone)[0]["id"]
    of_none = _create(engine)[0]["id"]
    delete_measurement(engine, "k", gone)
    claimed = {r["id"]: r for r in claim_fits(engine, "w", 5, 60.0, with_measurements=True)}
    assert set(claimed) == {of_mine, of_gone, of_none}
    assert claimed[of_mine]["measurement"] == get_measurement(engine, "k", mine, content=True)
    assert claimed[of_mine]["measurement"]["content"] == b"f,m\n1,2\n"
    assert claimed[of_mine]["status"] == "running" and "measurement__id" not in claimed[of_mine]
    assert claimed[of_gone]["measurement"] is None and claimed[of_none]["measurement"] is None


def test_a_claim_reads_only_the_measurement_of_the_fits_owner(engine: Engine) -> None:
    theirs, _ = add_measurement(engine, "other", content=b"f,m\n1,2\n", media_type="text/csv",
                                filename="m.csv", reading={}, summary={}, labels={})  # fmt: skip
    # (a route never makes such a fit: it reads the measurement as the key's first)
    _create(engine, measurement_id=theirs["id"])
    (row,) = claim_fits(engine, "w", 1, 60.0, with_measurements=True)
    assert row["measurement"] is None


def test_a_claim_whose_measurements_cannot_be_read_leaves_its_fits_queued(
    engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    if engine.dialect.name == "postgresql":
        pytest.skip("PostgreSQL claims and reads in one statement: it fails or commits whole")

    def broken(*_: Any) -> None:
        raise OSError("disk read error")

    made = _create(engine)[0]["id"]
    monkeypatch.setattr(fits_store, "_read_measurements", broken)
    with pytest.raises(OSError, match="disk read error"):
        claim_fits(engine, "w", 1, 60.0, with_measurements=True)
    fit = get_fit(engine, "k", made)
    assert fit["status"] == "queued" and fit["attempts"] == 0 and fit["worker"] is None


def test_the_cap_holds_on_a_server_whose_default_is_repeatable_read(store_url: str) -> None:
    """A REPEATABLE READ transaction would count on a snapshot from before the lock."""
    if not store_url.startswith("postgresql"):
        pytest.skip("SQLite has one writer at a time")
    name = make_url(store_url).database
    admin = create_engine(store_url, isolation_level="AUTOCOMMIT", poolclass=NullPool)
    with admin.connect() as connection:
        connection.execute(text(f"ALTER DATABASE \"{name}\" SET default_transaction_isolation "
                                "TO 'repeatable read'"))  # fmt: skip
    with admin.connect() as connection:  # a new session takes the database's default
        assert connection.execute(text("SHOW transaction_isolation")).scalar() == "repeatable read"
    admin.dispose()
    engine = open_store(store_url)
    try:
        upgrade(engine)
        with engine.connect() as connection:
            isolation = connection.execute(text("SHOW transaction_isolation")).scalar()
        assert isolation == "read committed"
        test_requests_at_once_cannot_pass_the_cap_together(engine)
    finally:
        engine.dispose()


def test_the_functions_count_is_the_count_the_cap_is_on(engine: Engine) -> None:
    if engine.dialect.name != "postgresql":
        pytest.skip("the function is PostgreSQL's")
    for _ in range(3):
        _create(engine)
    (claimed,) = claim_fits(engine, "w", 1, 60.0)
    finish_fit(engine, claimed["id"], "w", result={}, elapsed_s=0.0)
    _create(engine, owner="another")
    with engine.connect() as connection:
        counted = connection.execute(select(func.airspring_queued_after_lock("k", 1))).scalar_one()
        assert counted == queued_in(connection, "k") == 2


def test_a_retry_racing_its_first_request_for_the_last_place_gets_that_fit(
    engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    first, _ = _create(engine, idempotency_key="abc", max_queued=1)
    looked = fits_store._by_key
    calls: list[str] = []

    def not_yet_committed(*args: Any) -> Any:  # the retry looked before the first committed
        calls.append("looked")
        return None if len(calls) == 1 else looked(*args)

    monkeypatch.setattr(fits_store, "_by_key", not_yet_committed)
    again, created = _create(engine, idempotency_key="abc", max_queued=1)
    assert not created and again["id"] == first["id"] and calls == ["looked", "looked"]
    with pytest.raises(QueuedPerKeyError):  # another request is refused as before
        _create(engine, idempotency_key="xyz", max_queued=1)

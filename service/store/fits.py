"""Stored fits: jobs queued, claimed by one worker under a lease, and finished once.

A fit is ``queued`` when created; :func:`claim_fits` moves the oldest to
``running`` for one worker with a lease (on PostgreSQL ``FOR UPDATE SKIP
LOCKED``, so replicas never take the same fit; on SQLite the update itself is
the lock), which the worker renews (:func:`renew_leases`) while it runs.
:func:`finish_fit` writes the outcome only while the worker still holds the
fit, so a fit cancelled or recovered meanwhile is not overwritten.
:func:`recover` puts a fit whose lease ran out (its worker or replica died)
back in the queue, or fails it with the reason once it has been tried
``max_attempts`` times.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime, timedelta
from typing import Any

from sqlalchemy import (
    BigInteger,
    Connection,
    Engine,
    Integer,
    Interval,
    Select,
    and_,
    bindparam,
    delete,
    false,
    func,
    insert,
    literal,
    null,
    select,
    text,
    true,
    update,
)
from sqlalchemy.exc import IntegrityError

from service.store.errors import (
    NotFoundError,
    QueuedPerKeyError,
    StateConflictError,
)
from service.store.rows import (
    Page,
    as_dict,
    autocommit,
    by_idempotency_key,
    drop_labels,
    new_id,
    now,
    page_of,
    save_labels,
    with_labels,
)
from service.store.tables import fits, labels, measurements

__all__ = [
    "FINAL_STATES",
    "FIT",
    "cancel_fit",
    "check_room",
    "claim_fits",
    "create_fit",
    "delete_fit",
    "finish_fit",
    "fit_row",
    "get_fit",
    "held_fits",
    "hold_queue",
    "lease_clock",
    "list_fits",
    "queued_count",
    "queued_in",
    "recover",
    "release_fit",
    "renew_leases",
    "set_progress",
    "take_back",
]

FIT = "fit"
FINAL_STATES = ("succeeded", "failed", "cancelled")

# The statements of the steps every fit takes, built once: a statement built anew for
# each call costs its construction and its cache key, a third of a step's time in Python
# (bench/bench_store.py); these are compiled once and then found in the engine's cache.
_INSERT = insert(fits)


def _queued_of(owner: Any) -> Select[int]:
    """How many fits ``owner`` (a bound parameter) has queued: the count the cap is on."""
    return select(func.count()).where(fits.c.owner == owner, fits.c.status == "queued")


_QUEUED_IN = _queued_of(bindparam("owner"))


def _insert_if_room(room: Any) -> Any:
    """One fit's row (its values ``new_<column>``), inserted only if ``room`` holds;
    returns its id and labels."""
    row = select(*(bindparam(f"new_{c.name}", type_=c.type) for c in fits.c)).where(room)
    return insert(fits).from_select(list(fits.c), row).returning(fits.c.id, fits.c.labels)


def _labelled(insert_fit: Any) -> Any:
    """The insert of a fit with its labels indexed in the same statement (PostgreSQL: a
    data-modifying ``WITH`` reading them from the new row's ``labels``)."""
    new_fit = insert_fit.cte("new_fit")
    tag = func.json_each_text(new_fit.c.labels).table_valued("key", "value").alias("tag")
    tagged = select(literal(FIT), new_fit.c.id, tag.c.key, tag.c.value)
    columns = [labels.c.resource, labels.c.resource_id, labels.c.key, labels.c.value]
    index = insert(labels).from_select(columns, tagged.join_from(new_fit, tag, true()))
    return select(new_fit.c.id).add_cte(index.cte("indexed"))


#: On PostgreSQL, a new fit's insert and its labels' in one statement (:func:`_insert_fit`),
#: with the cap on its owner's queued fits (``True``) or without: the function of migration
#: 0005 takes the owner's advisory lock ``queue_key``, then counts on a snapshot taken after
#: it, so the statement needs no transaction of its own.
_INSERT_LABELLED = {
    True: _labelled(_insert_if_room(
        func.airspring_queued_after_lock(
            bindparam("new_owner"), bindparam("queue_key", type_=BigInteger)
        ) < bindparam("max_queued", type_=Integer)
    )),
    False: _labelled(_insert_if_room(true())),
}  # fmt: skip
#: On SQLite, a new fit's insert if its owner has room, in a transaction that holds the
#: owner's queue (:func:`hold_queue`).
_SQLITE_INSERT_IF_ROOM = _insert_if_room(
    _queued_of(bindparam("new_owner")).scalar_subquery() < bindparam("max_queued")
)
_FIT = select(fits).where(fits.c.id == bindparam("fit_id"))
_OWNERS_FIT = _FIT.where(fits.c.owner == bindparam("owner"))
_FINISH = (
    update(fits)
    .where(fits.c.id == bindparam("fit_id"), fits.c.worker == bindparam("held_by"))
    .where(fits.c.status == "running")
    .values(status=bindparam("status"), result=bindparam("result"), error=bindparam("error"),
            finished_at=bindparam("finished_at"), elapsed_s=bindparam("elapsed_s"),
            lease_until=None)
)  # fmt: skip


def create_fit(
    engine: Engine,
    owner: str,
    *,
    request: Mapping[str, Any],
    request_sha256: str,
    options: Mapping[str, Any],
    labels: Mapping[str, str],
    measurement_id: str | None,
    version: str,
    idempotency_key: str | None = None,
    max_queued: int | None = None,
    retry_after_s: int = 10,
) -> tuple[dict[str, Any], bool]:
    """Queue a fit, or return the one made before under the same ``Idempotency-Key``.

    Returns
    -------
    row : dict
        The fit.
    created : bool
        False when ``idempotency_key`` found the fit of an earlier, identical request.

    Raises
    ------
    IdempotencyConflictError
        If the key was used before with a different request.
    QueuedPerKeyError
        If the owner already has ``max_queued`` fits queued.
    """
    if idempotency_key is not None:
        earlier = _by_key(engine, owner, idempotency_key, request_sha256)
        if earlier is not None:
            return earlier, False
    row = fit_row(owner, request=request, request_sha256=request_sha256, options=options,
                  labels=labels, measurement_id=measurement_id, version=version,
                  idempotency_key=idempotency_key)  # fmt: skip
    try:
        _insert_fit(engine, row, max_queued, retry_after_s)
    except (QueuedPerKeyError, IntegrityError) as exc:
        # a concurrent retry under the same key: its fit broke the key's uniqueness, or
        # took the queue's last place; else (an IntegrityError) the measurement may be gone
        earlier = None if idempotency_key is None else _by_key(
            engine, owner, idempotency_key, request_sha256
        )  # fmt: skip
        if earlier is not None:
            return earlier, False
        gone = isinstance(exc, IntegrityError) and measurement_id is not None
        if gone and not _exists(engine, str(measurement_id)):
            raise NotFoundError("measurement", str(measurement_id)) from None
        raise
    return row, True


def _insert_fit(
    engine: Engine, row: Mapping[str, Any], max_queued: int | None, retry_after_s: int
) -> None:
    """Insert a new fit's row and index its labels, unless its owner has ``max_queued``
    queued already (counted with the owner's queue held, as :func:`check_room` holds it).

    On PostgreSQL one statement, committed on its own (:data:`_INSERT_LABELLED`): the
    lock, the count, the insert and the labels in one round trip, where a transaction
    took four. On SQLite a transaction: the queue held, the count and the insert, the
    labels.

    Raises
    ------
    QueuedPerKeyError
        If the owner's queue is full.
    """
    values = {f"new_{k}": v for k, v in row.items()}
    if engine.dialect.name == "postgresql":
        if max_queued is not None:
            values |= {"max_queued": max_queued, "queue_key": _queue_key(row["owner"])}
        with autocommit(engine) as connection:
            inserted = connection.execute(_INSERT_LABELLED[max_queued is not None], values)
            if inserted.first() is None:
                raise QueuedPerKeyError(max_queued or 0, retry_after_s)
        return
    with engine.begin() as connection:
        if max_queued is None:
            connection.execute(_INSERT, row)
        else:
            hold_queue(connection, row["owner"])
            values["max_queued"] = max_queued
            if connection.execute(_SQLITE_INSERT_IF_ROOM, values).first() is None:
                raise QueuedPerKeyError(max_queued, retry_after_s)
        save_labels(connection, FIT, row["id"], row["labels"])


def _exists(engine: Engine, measurement_id: str) -> bool:
    query = select(measurements.c.id).where(measurements.c.id == measurement_id)
    with autocommit(engine) as connection:
        return connection.execute(query).first() is not None


def fit_row(
    owner: str,
    *,
    request: Mapping[str, Any],
    request_sha256: str,
    options: Mapping[str, Any],
    labels: Mapping[str, str],
    measurement_id: str | None,
    version: str,
    **more: Any,
) -> dict[str, Any]:
    """A new fit's row, ``queued`` unless ``more`` says otherwise (``status``, ``error``,
    ``finished_at``, ``batch_id``, ``source``, ``idempotency_key``). Every row has the
    same keys, so that many are inserted in one statement."""
    return {
        "id": new_id(), "owner": owner, "status": "queued", "created_at": now(),
        "measurement_id": measurement_id, "request": dict(request),
        "request_sha256": request_sha256, "options": dict(options), "labels": dict(labels),
        "version": version, "attempts": 0, "error": None,
        "finished_at": None, "idempotency_key": None, "batch_id": None, "source": None,
        "started_at": None, "result": None, "progress": None, "elapsed_s": None,
        "lease_until": None, "worker": None, **more,
    }  # fmt: skip


def _by_key(engine: Engine, owner: str, key: str, request_sha256: str) -> dict[str, Any] | None:
    return by_idempotency_key(engine, fits, owner, key, request_sha256)


_QUEUE_LOCK = text("SELECT pg_advisory_xact_lock(:key)")
_NO_CHANGE = update(fits).where(false()).values(status=fits.c.status)


def _queue_key(owner: str) -> int:
    """The owner's advisory lock on PostgreSQL (64 bits of a digest of its name)."""
    digest = hashlib.sha256(f"airspring-queue:{owner}".encode()).digest()
    return int.from_bytes(digest[:8], "big", signed=True)


def queued_in(connection: Connection, owner: str) -> int:
    """How many fits the owner has queued, read on ``connection``."""
    return int(connection.execute(_QUEUED_IN, {"owner": owner}).scalar_one())


def hold_queue(connection: Connection, owner: str) -> None:
    """Hold the owner's queue until the transaction ends: on PostgreSQL an advisory lock
    of the owner's, on SQLite the database's write lock (taken by a write that changes
    nothing); another request of the owner's that holds it waits."""
    if connection.dialect.name == "postgresql":
        connection.execute(_QUEUE_LOCK, {"key": _queue_key(owner)})
    else:
        connection.execute(_NO_CHANGE)


def check_room(
    connection: Connection, owner: str, adding: int, max_queued: int | None, retry_after_s: int
) -> None:
    """Refuse ``adding`` more queued fits that would take the owner past ``max_queued``.

    The owner's queue is held for the rest of the transaction first
    (:func:`hold_queue`), so that two requests at once cannot both pass the count and
    then both insert.

    Raises
    ------
    QueuedPerKeyError
        If they would.
    """
    if max_queued is None or adding <= 0:
        return
    hold_queue(connection, owner)
    if queued_in(connection, owner) + adding > max_queued:
        raise QueuedPerKeyError(max_queued, retry_after_s)


def queued_count(engine: Engine, owner: str) -> int:
    """How many fits the owner has queued."""
    with autocommit(engine) as connection:
        return queued_in(connection, owner)


def get_fit(engine: Engine, owner: str | None, fit_id: str) -> dict[str, Any]:
    """The fit ``fit_id`` of ``owner`` (None: of any owner, for the workers).

    Raises
    ------
    NotFoundError
        If there is no such fit for the owner.
    """
    query = _FIT if owner is None else _OWNERS_FIT
    with autocommit(engine) as connection:
        found = connection.execute(query, {"fit_id": fit_id, "owner": owner}).first()
    if found is None:
        raise NotFoundError(FIT, fit_id)
    return as_dict(found)


def list_fits(
    engine: Engine,
    owner: str,
    *,
    status: Sequence[str] = (),
    labels: Mapping[str, str] | None = None,
    created_after: datetime | None = None,
    created_before: datetime | None = None,
    limit: int = 50,
    cursor: str | None = None,
) -> Page:
    """The owner's fits, newest first, narrowed by state, labels and creation time
    (without their results: ``result`` is None)."""
    listed = [c for c in fits.c if c.name != "result"]
    query: Select[Any] = select(*listed, null().label("result")).where(fits.c.owner == owner)
    if status:
        query = query.where(fits.c.status.in_(status))
    if created_after is not None:
        query = query.where(fits.c.created_at >= _in_utc(created_after))
    if created_before is not None:
        query = query.where(fits.c.created_at < _in_utc(created_before))
    query = with_labels(query, fits, FIT, labels or {})
    with autocommit(engine) as connection:
        return page_of(connection, query, fits, limit, cursor)


def _in_utc(moment: datetime) -> datetime:
    """A time to compare with stored ones (UTC; SQLite compares the text, offset dropped);
    one without a zone is taken as UTC."""
    return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)


def _fair_turns() -> Select[tuple[str]]:
    """The ids of ``:n`` queued fits taken in turns between the API keys: each key's oldest
    first, then each key's second oldest, and so on (oldest first within a turn), so that
    one key's thousand queued fits do not keep another key's one waiting."""
    turn = func.row_number().over(
        partition_by=fits.c.owner, order_by=(fits.c.created_at, fits.c.id)
    )
    queued = select(fits.c.id, fits.c.created_at, turn.label("turn"))
    ranked = queued.where(fits.c.status == "queued").subquery()
    order = (ranked.c.turn, ranked.c.created_at, ranked.c.id)
    return select(ranked.c.id).order_by(*order).limit(bindparam("n", type_=Integer))


def _claim(dialect: str) -> Any:
    """The claim's statement on ``dialect``, built once (:func:`claim_fits`); its
    parameters ``n``, ``worker``, ``started_at`` and the lease: ``lease`` (an interval
    from the server's clock) on PostgreSQL, ``lease_until`` on SQLite (:func:`lease_clock`)."""
    chosen: Any = _fair_turns().scalar_subquery()
    if dialect == "postgresql":
        locked = (
            select(fits.c.id)
            .where(fits.c.id.in_(chosen), fits.c.status == "queued")
            .with_for_update(skip_locked=True)
            .cte("chosen")
            .prefix_with("MATERIALIZED")
        )
        chosen = select(locked.c.id)
        lease_until: Any = func.now() + bindparam("lease", type_=Interval())
    else:
        lease_until = bindparam("lease_until")
    claim = update(fits).values(
        status="running", started_at=bindparam("started_at"), worker=bindparam("worker"),
        attempts=fits.c.attempts + 1, lease_until=lease_until,
    )  # fmt: skip
    return claim.where(fits.c.id.in_(chosen), fits.c.status == "queued").returning(*fits.c)


#: The claim of each dialect: the statement is built once and its compiled form cached
#: (building it took a third of a claim's time, ``bench/bench_store.py``).
_CLAIMS = {name: _claim(name) for name in ("postgresql", "sqlite")}


#: Prefix of the measurement's columns in a claim that reads the claimed fits' measurements.
_OF_MEASUREMENT = "measurement__"


def _claim_reading_measurements() -> Any:
    """PostgreSQL: the claim (:data:`_CLAIMS`) and each claimed fit's measurement (its
    owner's, with bytes and arrays) in one statement: the claim's ``UPDATE`` in a ``WITH``,
    joined to the measurements."""
    claimed = _CLAIMS["postgresql"].cte("claimed")
    m = measurements
    kept = and_(m.c.id == claimed.c.measurement_id, m.c.owner == claimed.c.owner)
    read = (c.label(_OF_MEASUREMENT + c.name) for c in m.c)
    return select(*claimed.c, *read).select_from(claimed.outerjoin(m, kept))


_CLAIM_READING = _claim_reading_measurements()
_MEASUREMENTS_OF = select(measurements).where(
    measurements.c.id.in_(bindparam("ids", expanding=True))
)


def claim_fits(
    engine: Engine, worker: str, n: int, lease_s: float, *, with_measurements: bool = False
) -> list[dict[str, Any]]:
    """Take up to ``n`` queued fits for ``worker`` (in turns between the API keys,
    :func:`_fair_turns`), leased for ``lease_s``.

    One statement, committed on its own: an update of the chosen fits still queued, which
    on PostgreSQL locks them first with ``FOR UPDATE SKIP LOCKED`` (a concurrent claim
    passes over them; it may leave this one fewer than ``n``), in a materialized ``WITH``
    (inlined, the planner may run the locking for every queued fit: quadratic in the queue);
    SQLite has one writer at a time.

    With ``with_measurements`` each fit carries ``measurement``: the measurement it
    names, as :func:`service.store.measurements.get_measurement` gives it with its
    content, or None when there is none of its owner's (none named, or deleted since). On
    PostgreSQL the same statement reads them; on SQLite one more, in the claim's
    transaction (a read that fails leaves the fits queued, not claimed by nobody).
    """
    if n <= 0:
        return []
    started, lease = now(), timedelta(seconds=lease_s)
    values = {"n": n, "worker": worker, "started_at": started, "lease": lease,
              "lease_until": started + lease}  # fmt: skip
    dialect = engine.dialect.name
    if with_measurements and dialect == "postgresql":
        with autocommit(engine) as connection:
            found = connection.execute(_CLAIM_READING, values)
            rows = [_with_its_measurement(r) for r in found]
    elif with_measurements:
        with engine.begin() as connection:
            rows = [as_dict(r) for r in connection.execute(_CLAIMS[dialect], values)]
            _read_measurements(connection, rows)
    else:
        with autocommit(engine) as connection:
            rows = [as_dict(r) for r in connection.execute(_CLAIMS[dialect], values)]
    return sorted(rows, key=lambda r: (r["created_at"], r["id"]))


def _with_its_measurement(found: Any) -> dict[str, Any]:
    """A claimed fit's row of :data:`_CLAIM_READING`, its measurement's columns apart."""
    row, measurement = {}, {}
    for key, value in as_dict(found).items():
        if key.startswith(_OF_MEASUREMENT):
            measurement[key[len(_OF_MEASUREMENT) :]] = value
        else:
            row[key] = value
    row["measurement"] = measurement if measurement["id"] is not None else None
    return row


def _read_measurements(connection: Connection, rows: list[dict[str, Any]]) -> None:
    """Give each claimed fit of ``rows`` its owner's measurement (or None), in one read."""
    ids = sorted({r["measurement_id"] for r in rows if r["measurement_id"] is not None})
    found = connection.execute(_MEASUREMENTS_OF, {"ids": ids}).all() if ids else []
    kept = {(m.id, m.owner): as_dict(m) for m in found}
    for row in rows:
        row["measurement"] = kept.get((row["measurement_id"], row["owner"]))


def lease_clock(connection: Connection) -> Any:
    """The clock leases are timed by: the database server's on PostgreSQL (replicas on
    other machines may disagree about the time; the one server does not), this
    machine's on SQLite (whose replicas share its file, so its clock)."""
    if connection.dialect.name == "postgresql":
        return func.now()
    return now()


def renew_leases(engine: Engine, worker: str, fit_ids: Sequence[str], lease_s: float) -> None:
    """Extend the leases of the fits ``worker`` runs."""
    if fit_ids:
        with engine.begin() as connection:
            _without_waiting_for_the_disk(connection)
            connection.execute(
                update(fits)
                .where(fits.c.id.in_(fit_ids), fits.c.worker == worker)
                .where(fits.c.status == "running")
                .values(lease_until=lease_clock(connection) + timedelta(seconds=lease_s))
            )


def held_fits(engine: Engine, worker: str, fit_ids: Sequence[str]) -> set[str]:
    """Which of ``fit_ids`` ``worker`` still runs (the others were cancelled, or their
    lease lapsed and another worker took them)."""
    if not fit_ids:
        return set()
    query = select(fits.c.id).where(
        fits.c.id.in_(fit_ids), fits.c.worker == worker, fits.c.status == "running"
    )
    with autocommit(engine) as connection:
        return set(connection.execute(query).scalars())


def take_back(engine: Engine, worker: str, fit_ids: Sequence[str], lease_s: float) -> set[str]:
    """Lease again to ``worker`` those of ``fit_ids`` that are queued: fits it still runs
    whose lease lapsed and were put back in the queue, not yet taken by another worker
    (the attempt is not counted again). Returns the ids taken back."""
    if not fit_ids:
        return set()
    with engine.begin() as connection:
        taken = connection.execute(
            update(fits)
            .where(fits.c.id.in_(fit_ids), fits.c.status == "queued")
            .values(status="running", worker=worker,
                    lease_until=lease_clock(connection) + timedelta(seconds=lease_s))
            .returning(fits.c.id)
        )  # fmt: skip
        return set(taken.scalars())


def set_progress(engine: Engine, fit_id: str, worker: str, progress: Mapping[str, Any]) -> None:
    """Record how far the running fit has come (on PostgreSQL without waiting for the
    disk: a progress lost in a crash is of no consequence)."""
    with engine.begin() as connection:
        _without_waiting_for_the_disk(connection)
        connection.execute(
            update(fits)
            .where(fits.c.id == fit_id, fits.c.worker == worker, fits.c.status == "running")
            .values(progress=dict(progress))
        )


def _without_waiting_for_the_disk(connection: Connection) -> None:
    """On PostgreSQL, this transaction commits without waiting for its log to reach the
    disk (consistent, but possibly lost in a crash of the server)."""
    if connection.dialect.name == "postgresql":
        connection.execute(text("SET LOCAL synchronous_commit TO OFF"))


def finish_fit(
    engine: Engine,
    fit_id: str,
    worker: str,
    *,
    result: Mapping[str, Any] | None = None,
    error: Mapping[str, Any] | None = None,
    elapsed_s: float | None = None,
) -> bool:
    """Write the outcome of a running fit: ``succeeded`` with ``result`` or ``failed``
    with ``error`` (a problem body). False when the worker no longer holds it."""
    values = {
        "fit_id": fit_id, "held_by": worker, "status": "succeeded" if error is None else "failed",
        "result": None if result is None else dict(result),
        "error": None if error is None else dict(error),
        "finished_at": now(), "elapsed_s": elapsed_s,
    }  # fmt: skip
    with autocommit(engine) as connection:  # one statement
        done = connection.execute(_FINISH, values)
    return done.rowcount == 1


def release_fit(engine: Engine, fit_id: str, worker: str, *, counted: bool) -> bool:
    """Put a fit the worker holds back in the queue (its worker was lost, or the pool
    had no room); ``counted`` keeps the attempt. False when the worker no longer holds it."""
    attempts = fits.c.attempts if counted else fits.c.attempts - 1
    with engine.begin() as connection:
        done = connection.execute(
            update(fits)
            .where(fits.c.id == fit_id, fits.c.worker == worker, fits.c.status == "running")
            .values(
                status="queued",
                worker=None,
                lease_until=None,
                started_at=None,
                attempts=attempts,
                progress=None,
            )
        )
    return done.rowcount == 1


def recover(engine: Engine, max_attempts: int) -> tuple[int, int]:
    """Requeue running fits whose lease ran out; fail those tried ``max_attempts`` times.

    Returns
    -------
    requeued, failed : int
    """
    t = now()
    error = {
        "type": "/problems/worker-lost",
        "title": "Worker lost",
        "status": 503,
        "detail": f"the fit's worker stopped before it answered, {max_attempts} times (a "
        "replica restarted or was killed, or the fit needs more memory than a worker has)",
    }
    with engine.begin() as connection:
        expired = (fits.c.status == "running", fits.c.lease_until < lease_clock(connection))
        failed = connection.execute(
            update(fits)
            .where(*expired, fits.c.attempts >= max_attempts)
            .values(status="failed", error=error, finished_at=t, lease_until=None)
        ).rowcount
        requeued = connection.execute(
            update(fits)
            .where(*expired)
            .values(status="queued", worker=None, lease_until=None, started_at=None)
        ).rowcount
    return requeued, failed


def cancel_fit(engine: Engine, owner: str, fit_id: str) -> dict[str, Any]:
    """Cancel a queued or running fit (a running fit's outcome is then discarded).

    Raises
    ------
    NotFoundError
        If there is no such fit for the owner.
    StateConflictError
        If it has already succeeded or failed.
    """
    with engine.begin() as connection:
        connection.execute(
            update(fits)
            .where(fits.c.id == fit_id, fits.c.owner == owner)
            .where(fits.c.status.in_(("queued", "running")))
            .values(status="cancelled", finished_at=now(), lease_until=None)
        )
    row = get_fit(engine, owner, fit_id)
    if row["status"] != "cancelled":
        raise StateConflictError(f"the fit has {row['status']}; only a queued or running fit "
                                 "can be cancelled")  # fmt: skip
    return row


def delete_fit(engine: Engine, owner: str, fit_id: str) -> None:
    """Remove a finished fit.

    Raises
    ------
    NotFoundError
        If there is no such fit for the owner.
    StateConflictError
        If it is queued or running (cancel it first).
    """
    with engine.begin() as connection:
        gone = connection.execute(
            delete(fits).where(
                fits.c.id == fit_id, fits.c.owner == owner, fits.c.status.in_(FINAL_STATES)
            )
        ).rowcount
        if gone:
            drop_labels(connection, FIT, fit_id)
            return
    row = get_fit(engine, owner, fit_id)  # NotFoundError when there is none
    raise StateConflictError(f"the fit is {row['status']}; cancel it before deleting it")

"""Stored batches: many fits made by one request, counted and summarised together."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sqlalchemy import Engine, func, insert, select, update
from sqlalchemy.exc import IntegrityError

from service.store.errors import NotFoundError
from service.store.fits import FIT, check_room, hold_queue
from service.store.rows import as_dict, autocommit, by_idempotency_key, new_id, now, save_labels
from service.store.tables import FIT_STATES, batches, fits, measurements

__all__ = [
    "BATCH",
    "batch_by_key",
    "batch_counts",
    "batch_fits",
    "create_batch",
    "get_batch",
    "retry_failed",
]

BATCH = "batch"


def create_batch(
    engine: Engine,
    owner: str,
    *,
    labels: Mapping[str, str],
    request: Mapping[str, Any],
    fit_rows: Sequence[dict[str, Any]],
    max_queued: int | None = None,
    retry_after_s: int = 10,
    idempotency_key: str | None = None,
    request_sha256: str | None = None,
) -> tuple[dict[str, Any], bool]:
    """Keep a batch and its fits (rows of :func:`service.store.fits.fit_row`) at once, or
    return the one made before under the same ``Idempotency-Key``.

    Returns
    -------
    batch : dict
        The batch.
    created : bool
        False when ``idempotency_key`` found the batch of an earlier, identical request
        (``request_sha256``); ``fit_rows`` are then not kept.

    Raises
    ------
    IdempotencyConflictError
        If the key was used before with a different request.
    QueuedPerKeyError
        If its queued fits would take the owner past ``max_queued``.
    """
    if idempotency_key is not None:
        earlier = batch_by_key(engine, owner, idempotency_key, request_sha256)
        if earlier is not None:
            return earlier, False
    queued = sum(1 for r in fit_rows if r["status"] == "queued")
    batch = {"id": new_id(), "owner": owner, "created_at": now(), "labels": dict(labels),
             "request": dict(request), "total": len(fit_rows),
             "idempotency_key": idempotency_key, "request_sha256": request_sha256}  # fmt: skip
    try:
        with engine.begin() as connection:
            check_room(connection, owner, queued, max_queued, retry_after_s)
            connection.execute(insert(batches), batch)
            if fit_rows:
                connection.execute(insert(fits), [{**r, "batch_id": batch["id"]} for r in fit_rows])
            for r in fit_rows:
                save_labels(connection, FIT, r["id"], r["labels"])
    except IntegrityError:  # the same key from a concurrent retry
        earlier = None if idempotency_key is None else batch_by_key(
            engine, owner, idempotency_key, request_sha256
        )  # fmt: skip
        if earlier is None:
            raise
        return earlier, False
    return batch, True


def batch_by_key(
    engine: Engine, owner: str, key: str, request_sha256: str | None
) -> dict[str, Any] | None:
    """The owner's batch made under ``Idempotency-Key`` ``key``, if any.

    Raises
    ------
    IdempotencyConflictError
        If it was made by a different request.
    """
    return by_idempotency_key(engine, batches, owner, key, request_sha256)


def get_batch(engine: Engine, owner: str, batch_id: str) -> dict[str, Any]:
    """The owner's batch ``batch_id``.

    Raises
    ------
    NotFoundError
        If the owner has none of that id.
    """
    query = select(batches).where(batches.c.id == batch_id, batches.c.owner == owner)
    with autocommit(engine) as connection:
        found = connection.execute(query).first()
    if found is None:
        raise NotFoundError(BATCH, batch_id)
    return as_dict(found)


def batch_counts(engine: Engine, batch_id: str) -> dict[str, int]:
    """How many of the batch's fits are in each state."""
    query = (
        select(fits.c.status, func.count())
        .where(fits.c.batch_id == batch_id)
        .group_by(fits.c.status)
    )
    with autocommit(engine) as connection:
        found: dict[str, int] = {s: n for s, n in connection.execute(query)}
    return {state: int(found.get(state, 0)) for state in FIT_STATES}


def batch_fits(engine: Engine, batch_id: str) -> list[dict[str, Any]]:
    """The batch's fits, in the order of its files, each with its measurement's
    ``sha256`` (None for a file that could not be read)."""
    query = (
        select(fits, measurements.c.sha256)
        .outerjoin(measurements, fits.c.measurement_id == measurements.c.id)
        .where(fits.c.batch_id == batch_id)
        .order_by(fits.c.created_at, fits.c.id)
    )
    with autocommit(engine) as connection:
        return [as_dict(r) for r in connection.execute(query)]


def retry_failed(
    engine: Engine,
    owner: str,
    batch_id: str,
    *,
    max_queued: int | None = None,
    retry_after_s: int = 10,
) -> int:
    """Queue the batch's failed fits again (those whose file was read); how many.

    Raises
    ------
    NotFoundError
        If the owner has no batch of that id.
    QueuedPerKeyError
        If they would take the owner past ``max_queued`` queued fits (none is queued).
    """
    get_batch(engine, owner, batch_id)
    again = (
        fits.c.batch_id == batch_id,
        fits.c.status == "failed",
        fits.c.measurement_id.is_not(None),
    )
    with engine.begin() as connection:
        if max_queued is not None:
            hold_queue(connection, owner)  # before the count, so it stays true
            waiting = connection.execute(select(func.count()).where(*again)).scalar_one()
            check_room(connection, owner, int(waiting), max_queued, retry_after_s)
        reset = {"status": "queued", "error": None, "finished_at": None, "started_at": None,
                 "attempts": 0, "worker": None, "progress": None, "elapsed_s": None}  # fmt: skip
        return int(connection.execute(update(fits).where(*again).values(**reset)).rowcount)

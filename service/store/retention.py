"""Forgetting old rows: ``AIRSPRING_RETENTION_DAYS``."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from typing import Any

from sqlalchemy import Connection, Engine, Select, delete, exists, select, update

from service.store.fits import FINAL_STATES
from service.store.tables import batches, fits, labels, measurements

__all__ = ["CHUNK", "purge"]


#: Rows removed a transaction: a long purge never holds the store for long (SQLite
#: locks the whole file while it writes).
CHUNK = 500


def purge(engine: Engine, before: datetime) -> dict[str, int]:
    """Remove what was finished or made before ``before``: finished fits, measurements no
    queued or running fit still needs (by its ``measurement_id``, or as a case of a
    load-case fit), and batches left without fits; :data:`CHUNK` rows a transaction.

    Returns
    -------
    dict
        How many ``fits``, ``measurements`` and ``batches`` were removed.
    """
    old_fits = select(fits.c.id).where(fits.c.status.in_(FINAL_STATES), fits.c.finished_at < before)
    needed = exists().where(
        fits.c.measurement_id == measurements.c.id, fits.c.status.in_(("queued", "running"))
    )
    old_measurements = select(measurements.c.id).where(measurements.c.created_at < before, ~needed)

    def unneeded(connection: Connection) -> Select[Any]:
        return old_measurements.where(measurements.c.id.not_in(_named_by_cases(connection)))

    gone = {
        "fits": _purge_chunks(engine, "fit", lambda _: old_fits),
        "measurements": _purge_chunks(engine, "measurement", unneeded),
    }
    with engine.begin() as connection:
        empty = ~exists().where(fits.c.batch_id == batches.c.id)
        gone["batches"] = connection.execute(
            delete(batches).where(batches.c.created_at < before, empty)
        ).rowcount
    return gone


def _named_by_cases(connection: Connection) -> set[str]:
    """The measurements that the cases of queued or running load-case fits name (in their
    request, not in ``measurement_id``)."""
    waiting = select(fits.c.request).where(
        fits.c.status.in_(("queued", "running")), fits.c.measurement_id.is_(None)
    )
    return {
        case["measurement_id"]
        for (request,) in connection.execute(waiting)
        if request.get("kind") == "load_cases"
        for case in request["load_cases"]["cases"]
        if "measurement_id" in case
    }


def _purge_chunks(
    engine: Engine, resource: str, query_on: Callable[[Connection], Select[Any]]
) -> int:
    """Remove the rows the query ``query_on(connection)`` selects, :data:`CHUNK` a
    transaction (each chunk chosen again in its own transaction, so that a row needed
    meanwhile stays)."""
    removed = 0
    while True:
        with engine.begin() as connection:
            ids = list(connection.execute(query_on(connection).limit(CHUNK)).scalars())
            _remove(connection, resource, ids)
        removed += len(ids)
        if len(ids) < CHUNK:
            return removed


def _remove(connection: Connection, resource: str, ids: list[str]) -> None:
    """Delete rows and their labels; fits keep their results when their measurement goes."""
    if not ids:
        return
    table = fits if resource == "fit" else measurements
    owned = (labels.c.resource == resource, labels.c.resource_id.in_(ids))
    connection.execute(delete(labels).where(*owned))
    if resource == "measurement":
        made = fits.c.measurement_id.in_(ids)
        connection.execute(update(fits).where(made).values(measurement_id=None))
    connection.execute(delete(table).where(table.c.id.in_(ids)))

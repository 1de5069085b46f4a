"""Stored measurements: an upload's bytes, kept once per API key and SHA-256."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from typing import Any

import orjson
from sqlalchemy import Engine, bindparam, delete, insert, select
from sqlalchemy.exc import IntegrityError

from service.store.errors import NotFoundError
from service.store.rows import (
    Page,
    as_dict,
    autocommit,
    drop_labels,
    new_id,
    now,
    page_of,
    save_labels,
    with_labels,
)
from service.store.tables import fits, measurements

__all__ = [
    "MEASUREMENT",
    "add_measurement",
    "delete_measurement",
    "get_measurement",
    "list_measurements",
]

#: The ``resource`` of a measurement's labels.
MEASUREMENT = "measurement"
#: Every column but the raw bytes and the arrays (a listing does not read them).
_LISTED = [c for c in measurements.c if c.name not in ("content", "arrays")]
_MINE = (measurements.c.id == bindparam("id"), measurements.c.owner == bindparam("owner"))
# built once: a fit's worker reads its measurement for every fit (service.store.fits)
_WITH_CONTENT = select(measurements).where(*_MINE)
_WITHOUT_CONTENT = select(*_LISTED).where(*_MINE)


def add_measurement(
    engine: Engine,
    owner: str,
    *,
    content: bytes,
    media_type: str,
    filename: str | None,
    reading: Mapping[str, Any],
    summary: Mapping[str, Any],
    labels: Mapping[str, str],
) -> tuple[dict[str, Any], bool]:
    """Keep a measurement, or find the owner's with the same bytes read the same way.

    ``summary`` holds the parsed ``arrays`` (kept in a column of their own).

    Returns
    -------
    row : dict
        The stored measurement (without its bytes and arrays).
    created : bool
        False when the owner had stored these bytes with this reading before (the
        row is then the earlier one, its labels unchanged).
    """
    digest = hashlib.sha256(content).hexdigest()
    read = hashlib.sha256(orjson.dumps(dict(reading), option=orjson.OPT_SORT_KEYS)).hexdigest()
    found = _by_digest(engine, owner, digest, read)
    if found is not None:
        return found, False
    summary = dict(summary)
    arrays = summary.pop("arrays", {})
    measurement_id = new_id()
    row: dict[str, Any] = {
        "id": measurement_id, "owner": owner, "sha256": digest, "created_at": now(),
        "filename": filename, "media_type": media_type, "content": content,
        "reading": dict(reading), "reading_sha256": read, "summary": summary,
        "arrays": arrays, "labels": dict(labels),
    }  # fmt: skip
    try:
        with engine.begin() as connection:
            connection.execute(insert(measurements), row)
            save_labels(connection, MEASUREMENT, measurement_id, labels)
    except IntegrityError:  # the same bytes stored by a concurrent request
        found = _by_digest(engine, owner, digest, read)
        if found is None:
            raise
        return found, False
    del row["content"], row["arrays"]
    return row, True


def _by_digest(engine: Engine, owner: str, digest: str, read: str) -> dict[str, Any] | None:
    query = select(*_LISTED).where(
        measurements.c.owner == owner,
        measurements.c.sha256 == digest,
        measurements.c.reading_sha256 == read,
    )
    with autocommit(engine) as connection:
        found = connection.execute(query).first()
    return None if found is None else as_dict(found)


def get_measurement(
    engine: Engine, owner: str, measurement_id: str, *, content: bool = False
) -> dict[str, Any]:
    """The owner's measurement ``measurement_id`` (with its bytes and arrays if ``content``).

    Raises
    ------
    NotFoundError
        If the owner has none of that id.
    """
    query = _WITH_CONTENT if content else _WITHOUT_CONTENT
    with autocommit(engine) as connection:
        found = connection.execute(query, {"id": measurement_id, "owner": owner}).first()
    if found is None:
        raise NotFoundError(MEASUREMENT, measurement_id)
    return as_dict(found)


def list_measurements(
    engine: Engine,
    owner: str,
    *,
    labels: Mapping[str, str],
    limit: int,
    cursor: str | None = None,
) -> Page:
    """The owner's measurements carrying every label of ``labels``, newest first."""
    query = with_labels(
        select(*_LISTED).where(measurements.c.owner == owner), measurements, MEASUREMENT, labels
    )
    with autocommit(engine) as connection:
        return page_of(connection, query, measurements, limit, cursor)


def delete_measurement(engine: Engine, owner: str, measurement_id: str) -> None:
    """Remove the owner's measurement; fits made from it keep their results.

    Raises
    ------
    NotFoundError
        If the owner has none of that id.
    """
    with engine.begin() as connection:
        gone = connection.execute(
            delete(measurements).where(
                measurements.c.id == measurement_id, measurements.c.owner == owner
            )
        )
        if gone.rowcount == 0:
            raise NotFoundError(MEASUREMENT, measurement_id)
        drop_labels(connection, MEASUREMENT, measurement_id)
        # SQLite enforces ON DELETE SET NULL only with its foreign keys on; say it here too
        connection.execute(
            fits.update().where(fits.c.measurement_id == measurement_id).values(measurement_id=None)
        )

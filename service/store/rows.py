"""What the store's operations share: ids, times, labels and pages of rows."""

from __future__ import annotations

import base64
import binascii
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import Connection, Engine, Select, Table, and_, delete, exists, insert, or_, select

from service.store.errors import IdempotencyConflictError
from service.store.tables import labels

__all__ = [
    "Page",
    "as_dict",
    "autocommit",
    "by_idempotency_key",
    "decode_cursor",
    "drop_labels",
    "new_id",
    "now",
    "page_of",
    "save_labels",
    "utc",
    "with_labels",
]


def new_id() -> str:
    """A new resource id: 32 hex digits, random."""
    return uuid.uuid4().hex


def now() -> datetime:
    """The time now, in UTC."""
    return datetime.now(UTC)


def utc(value: datetime | None) -> datetime | None:
    """A stored time in UTC (SQLite gives it back without its zone)."""
    if value is None:
        return None
    return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def autocommit(engine: Engine) -> Connection:
    """A connection on which each statement commits on its own, for a read or a write of one
    statement: on PostgreSQL it saves the round trips of ``BEGIN`` and of the ``COMMIT`` or
    ``ROLLBACK`` after it (two of the three a read would take)."""
    return engine.connect().execution_options(isolation_level="AUTOCOMMIT")


def as_dict(row: Any) -> dict[str, Any]:
    """A result row as a dict, its times in UTC (SQLite gives them back without their zone)."""
    return {k: utc(v) if isinstance(v, datetime) else v for k, v in row._mapping.items()}


def by_idempotency_key(
    engine: Engine, table: Table, owner: str, key: str, request_sha256: str | None
) -> dict[str, Any] | None:
    """The owner's row of ``table`` (fits, batches) made under ``Idempotency-Key`` ``key``,
    if any.

    Raises
    ------
    IdempotencyConflictError
        If it was made by a different request (another ``request_sha256``).
    """
    query = select(table).where(table.c.owner == owner, table.c.idempotency_key == key)
    with autocommit(engine) as connection:
        found = connection.execute(query).first()
    if found is None:
        return None
    if found.request_sha256 != request_sha256:
        raise IdempotencyConflictError(key)
    return as_dict(found)


def save_labels(
    connection: Connection, resource: str, resource_id: str, tags: Mapping[str, str]
) -> None:
    """Index the labels of a new row."""
    if tags:
        rows = [
            {"resource": resource, "resource_id": resource_id, "key": k, "value": v}
            for k, v in tags.items()
        ]
        connection.execute(_INSERT_LABELS, rows)


_INSERT_LABELS = insert(labels)  # built once, as every step of a fit (service.store.fits)


def drop_labels(connection: Connection, resource: str, resource_id: str) -> None:
    """Remove the index entries of a deleted row."""
    connection.execute(
        delete(labels).where(labels.c.resource == resource, labels.c.resource_id == resource_id)
    )


def with_labels(
    query: Select[Any], table: Table, resource: str, tags: Mapping[str, str]
) -> Select[Any]:
    """``query`` narrowed to rows carrying every label of ``tags``."""
    for key, value in tags.items():
        query = query.where(
            exists().where(
                labels.c.resource == resource,
                labels.c.resource_id == table.c.id,
                labels.c.key == key,
                labels.c.value == value,
            )
        )
    return query


@dataclass(frozen=True, slots=True)
class Page:
    """Rows newest first, and the cursor of the next page (None: the last)."""

    rows: Sequence[Mapping[str, Any]]
    next_cursor: str | None


def _encode_cursor(created_at: datetime, row_id: str) -> str:
    raw = f"{utc(created_at).isoformat()}|{row_id}".encode()  # type: ignore[union-attr]
    return base64.urlsafe_b64encode(raw).decode().rstrip("=")


def decode_cursor(cursor: str) -> tuple[datetime, str]:
    """The position a cursor marks.

    Raises
    ------
    ValueError
        If it is not a cursor this store gave out.
    """
    try:
        raw = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)).decode()
        created, row_id = raw.split("|")
        return datetime.fromisoformat(created), row_id
    except (ValueError, binascii.Error, UnicodeDecodeError):
        raise ValueError("not a cursor of this list; pass next_cursor as given") from None


def page_of(
    connection: Connection, query: Select[Any], table: Table, limit: int, cursor: str | None
) -> Page:
    """One page of ``query``: ``limit`` rows, newest first, after ``cursor``."""
    if cursor is not None:
        created, row_id = decode_cursor(cursor)
        query = query.where(
            or_(
                table.c.created_at < created,
                and_(table.c.created_at == created, table.c.id < row_id),
            )
        )
    query = query.order_by(table.c.created_at.desc(), table.c.id.desc()).limit(limit + 1)
    rows = [as_dict(r) for r in connection.execute(query)]
    more = len(rows) > limit
    rows = rows[:limit]
    following = _encode_cursor(rows[-1]["created_at"], rows[-1]["id"]) if more else None
    return Page(rows, following)

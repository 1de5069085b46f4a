"""The store's tables (SQLAlchemy Core), as the latest migration leaves them.

The migrations in ``service/store/migrations/versions`` build these; a test
checks that upgrading an empty database gives exactly this schema.

- ``measurements``: an upload's raw bytes, their SHA-256, how they are read
  (one row per owner, bytes and reading), a summary and the parsed arrays.
- ``fits``: one identification job: what was asked, the options in force, its
  state and lease, the result or the error.
- ``batches``: many fits made by one request, with what they share; each of
  its fits names it (``batch_id``) and its file (``source``).
- ``labels``: free ``key = value`` tags of a measurement or a fit, indexed for
  filtering (the row's own ``labels`` column returns them).
"""

from __future__ import annotations

from sqlalchemy import (
    JSON,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
)

__all__ = ["FIT_STATES", "batches", "fits", "labels", "measurements", "metadata"]

#: Every state of a fit; the last three are final.
FIT_STATES = ("queued", "running", "succeeded", "failed", "cancelled")

metadata = MetaData(
    naming_convention={
        "ix": "ix_%(table_name)s_%(column_0_N_name)s",
        "uq": "uq_%(table_name)s_%(column_0_N_name)s",
        "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
        "pk": "pk_%(table_name)s",
    }
)

_ID = 32  # uuid4 hex
_DIGEST = 64  # SHA-256 hex

measurements = Table(
    "measurements",
    metadata,
    Column("id", String(_ID), primary_key=True),
    Column("owner", String(_DIGEST), nullable=False),
    Column("sha256", String(_DIGEST), nullable=False),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("filename", Text),
    Column("media_type", String(255), nullable=False),
    Column("content", LargeBinary, nullable=False),
    Column("reading", JSON, nullable=False),
    Column("reading_sha256", String(_DIGEST), nullable=False),
    Column("summary", JSON, nullable=False),
    Column("arrays", JSON, nullable=False),
    Column("labels", JSON, nullable=False),
    UniqueConstraint("owner", "sha256", "reading_sha256"),
    Index(None, "owner", "created_at"),
)

labels = Table(
    "labels",
    metadata,
    Column("resource", String(16), primary_key=True),
    Column("resource_id", String(_ID), primary_key=True),
    Column("key", String(64), primary_key=True),
    Column("value", String(256), nullable=False),
    Index(None, "resource", "key", "value"),
)

fits = Table(
    "fits",
    metadata,
    Column("id", String(_ID), primary_key=True),
    Column("owner", String(_DIGEST), nullable=False),
    Column("status", String(16), nullable=False),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("started_at", DateTime(timezone=True)),
    Column("finished_at", DateTime(timezone=True)),
    Column("measurement_id", String(_ID), ForeignKey("measurements.id", ondelete="SET NULL")),
    Column("request", JSON, nullable=False),
    Column("request_sha256", String(_DIGEST), nullable=False),
    Column("options", JSON, nullable=False),
    Column("labels", JSON, nullable=False),
    Column("idempotency_key", String(255)),
    Column("result", JSON),
    Column("error", JSON),
    Column("progress", JSON),
    Column("version", String(32), nullable=False),
    Column("elapsed_s", Float),
    Column("attempts", Integer, nullable=False, default=0),
    Column("lease_until", DateTime(timezone=True)),
    Column("worker", String(128)),
    Column("batch_id", String(_ID), index=True),
    Column("source", Text),
    UniqueConstraint("owner", "idempotency_key"),
    Index(None, "status", "created_at"),
    Index(None, "owner", "created_at"),
)

batches = Table(
    "batches",
    metadata,
    Column("id", String(_ID), primary_key=True),
    Column("owner", String(_DIGEST), nullable=False),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("labels", JSON, nullable=False),
    Column("request", JSON, nullable=False),
    Column("total", Integer, nullable=False),
    Column("idempotency_key", String(255)),
    Column("request_sha256", String(_DIGEST)),
    Index(None, "owner", "created_at"),
    UniqueConstraint("owner", "idempotency_key"),
)

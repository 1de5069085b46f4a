"""The service's store: measurements, fits and their labels, in SQLite or PostgreSQL.

SQLAlchemy Core over the tables of :mod:`service.store.tables`, whose schema
the Alembic migrations of ``service/store/migrations`` build and upgrade
(:func:`~service.store.database.upgrade`, at start-up under a lock, or
``airspring db upgrade``). :mod:`service.store.measurements` and
:mod:`service.store.fits` hold the operations; every one takes an
:class:`~sqlalchemy.engine.Engine` and the ``owner`` (a digest of the API key,
``""`` without keys), so that one key never sees another's rows.
"""

from __future__ import annotations

from service.store.database import database_url, open_store, upgrade
from service.store.errors import (
    IdempotencyConflictError,
    NotFoundError,
    QueuedPerKeyError,
    StateConflictError,
    StoreError,
    StoreUnavailableError,
)

__all__ = [
    "IdempotencyConflictError",
    "NotFoundError",
    "QueuedPerKeyError",
    "StateConflictError",
    "StoreError",
    "StoreUnavailableError",
    "database_url",
    "open_store",
    "upgrade",
]

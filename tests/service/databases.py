"""Fresh stores for tests: a SQLite file, or a new database on the machine's PostgreSQL.

The PostgreSQL server is the real one (127.0.0.1:5432, trust authentication;
``AIRSPRING_TEST_POSTGRES`` overrides the URL of its ``test`` database). Each
test gets a database of its own, created from there and dropped after. Where
no server answers, the PostgreSQL tests are skipped, except under CI, where they
fail.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError

__all__ = ["BACKENDS", "fresh_database"]

#: The backends every store test runs on.
BACKENDS = ("sqlite", "postgresql")

_ADMIN = os.environ.get(
    "AIRSPRING_TEST_POSTGRES", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)


@contextmanager
def fresh_database(backend: str, folder: Path) -> Iterator[str]:
    """The URL of an empty store of ``backend``, removed afterwards."""
    if backend == "sqlite":
        yield f"sqlite:///{folder / 'store.db'}"
        return
    admin = create_engine(_ADMIN, isolation_level="AUTOCOMMIT")
    name = f"airspring_{uuid.uuid4().hex[:16]}"
    try:
        with admin.connect() as connection:
            connection.execute(text(f'CREATE DATABASE "{name}"'))
    except OperationalError as exc:
        admin.dispose()
        if os.environ.get("CI"):
            raise
        pytest.skip(f"no PostgreSQL server at {_ADMIN}: {exc.orig}")
    try:
        yield make_url(_ADMIN).set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as connection:
            connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()

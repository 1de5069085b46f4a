"""Where the store lives and how its schema is brought up to date.

:func:`database_url` is ``AIRSPRING_DATABASE_URL`` when set
(``postgresql+psycopg://user@host:5432/db`` or ``sqlite:///path``), else a
SQLite file in the user's data folder, so that a fresh machine serves with no
database server. :func:`open_store` makes the engine; :func:`upgrade` runs the
Alembic migrations under a lock (PostgreSQL: a transaction-level advisory lock,
the whole upgrade in one transaction; SQLite: a lock file beside the
database), so that replicas starting together upgrade once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import platformdirs
from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from alembic.util import CommandError
from filelock import FileLock
from sqlalchemy import Engine, create_engine, event, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError
from sqlalchemy.pool import ConnectionPoolEntry

from service.store.errors import StoreError, reachable

__all__ = ["current_revision", "database_url", "head_revision", "open_store", "upgrade"]

#: The advisory lock key of the migrations on PostgreSQL (any constant of this service).
_MIGRATION_LOCK = 0x61697273  # "airs"
_MIGRATIONS = Path(__file__).parent / "migrations"


def database_url(configured: str | None) -> str:
    """The store's URL: ``configured`` (``AIRSPRING_DATABASE_URL``), else SQLite in the
    user's data folder (created)."""
    if configured:
        return configured
    folder = Path(platformdirs.user_data_dir("airspring-id", appauthor=False))
    folder.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{folder / 'airspring.db'}"


def _sqlite_pragmas(dbapi_connection: Any, entry: ConnectionPoolEntry) -> None:
    """Foreign keys enforced, a write-ahead log (readers do not block the writer), and a
    wait for the writer's lock instead of an error. A commit is durable once the log is
    checkpointed: a power cut may lose the last commits, never corrupt the file."""
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")  # with WAL: consistent, a commit costs no fsync
    cursor.execute("PRAGMA busy_timeout=30000")
    cursor.close()


#: libpq options of every PostgreSQL session of the store: its transactions READ COMMITTED
#: whatever the server's default. The cap on queued fits counts on a snapshot taken after
#: the owner's lock (migration 0005, ``service.store.fits.check_room``); a REPEATABLE READ
#: transaction counts on one taken before it, and requests at once pass the cap together.
_READ_COMMITTED = r"-c default_transaction_isolation=read\ committed"


def open_store(url: str) -> Engine:
    """The engine of the store at ``url``.

    Raises
    ------
    StoreError
        If the URL cannot be parsed, names no supported database, or (SQLite) names
        no file.
    """
    try:
        parsed = make_url(url)
    except ArgumentError as exc:
        raise StoreError(f"AIRSPRING_DATABASE_URL cannot be parsed: {exc}") from None
    backend = parsed.get_backend_name()
    if backend == "sqlite":
        if parsed.database in (None, "", ":memory:"):
            raise StoreError("a SQLite store needs a file: sqlite:///path/to/airspring.db")
        Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(parsed, connect_args={"timeout": 30})
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    if backend == "postgresql":
        # no ping before each use (it cost 0.3 ms a call, bench/bench_store.py): a connection
        # the server dropped fails one call with 503 store-unavailable and is replaced
        given = parsed.query.get("options")
        options = " ".join(o for o in (given, _READ_COMMITTED) if isinstance(o, str))
        return create_engine(parsed.difference_update_query(["options"]), pool_size=10,
                             max_overflow=10, connect_args={"options": options})  # fmt: skip
    raise StoreError(
        f"AIRSPRING_DATABASE_URL names a {backend!r} database; use sqlite:///PATH or "
        "postgresql+psycopg://USER@HOST:PORT/DB"
    )


def _config() -> Config:
    config = Config()
    config.set_main_option("script_location", str(_MIGRATIONS))
    return config


def head_revision() -> str:
    """The revision of the schema this code expects."""
    head = ScriptDirectory.from_config(_config()).get_current_head()
    assert head is not None
    return head


def current_revision(engine: Engine) -> str | None:
    """The revision of the schema in the store (None: empty)."""
    with reachable(), engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Bring the store's schema to ``revision`` (the code's by default), rows kept.

    Raises
    ------
    StoreError
        If the store's schema is newer than this code knows (a later version
        upgraded it), or the database cannot be reached.
    """
    config = _config()
    try:
        with reachable():
            _upgrade(engine, config, revision)
    except CommandError as exc:
        raise StoreError(
            f"the store's schema cannot be upgraded by this version: {exc} (a newer version "
            "of airspring-id may have upgraded it)"
        ) from None


def _upgrade(engine: Engine, config: Config, revision: str) -> None:
    """The upgrade under its lock: PostgreSQL's advisory lock, or a file beside SQLite's."""
    if engine.dialect.name == "postgresql":
        with engine.connect() as connection:
            connection.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": _MIGRATION_LOCK})
            config.attributes["connection"] = connection
            command.upgrade(config, revision)
            connection.commit()
    else:
        lock = FileLock(f"{engine.url.database}.lock", timeout=120)
        with lock, engine.begin() as connection:
            config.attributes["connection"] = connection
            command.upgrade(config, revision)

"""The store's schema: built by the migrations, upgraded with rows kept, once at a time."""

from __future__ import annotations

import multiprocessing
from datetime import UTC, datetime
from pathlib import Path

import pytest
from sqlalchemy import Engine, MetaData, insert, inspect, select, text

from service.store import StoreError, database_url, open_store, upgrade
from service.store.database import current_revision, head_revision
from service.store.tables import measurements, metadata


def test_an_empty_store_is_upgraded_to_the_tables_of_the_code(store_url: str) -> None:
    engine = open_store(store_url)
    assert current_revision(engine) is None
    upgrade(engine)
    assert current_revision(engine) == head_revision()
    found = inspect(engine)
    for table in metadata.sorted_tables:
        columns = {c["name"] for c in found.get_columns(table.name)}
        assert columns == {c.name for c in table.columns}, table.name
    engine.dispose()


def test_a_store_of_an_older_schema_is_upgraded_without_losing_rows(store_url: str) -> None:
    engine = open_store(store_url)
    upgrade(engine, "0001")
    created = datetime(2026, 1, 1, tzinfo=UTC)
    row = {"id": "a" * 32, "owner": "", "sha256": "b" * 64, "created_at": created,
           "filename": "old.csv", "media_type": "text/csv", "content": b"f,m\n",
           "reading": {}, "reading_sha256": "c" * 64, "summary": {}, "arrays": {},
           "labels": {"specimen": "S1"}}  # fmt: skip
    with engine.begin() as connection:
        old = MetaData()
        old.reflect(connection)
        connection.execute(insert(old.tables["measurements"]), row)
        assert "fits" not in old.tables
    upgrade(engine)
    with engine.connect() as connection:
        kept = connection.execute(select(measurements)).one()
    assert kept.filename == "old.csv" and kept.content == b"f,m\n"
    assert kept.labels == {"specimen": "S1"}
    assert "fits" in inspect(engine).get_table_names()
    engine.dispose()


def _upgrade_in_a_process(url: str) -> None:
    upgrade(open_store(url))


def test_replicas_starting_together_upgrade_once(store_url: str) -> None:
    context = multiprocessing.get_context("spawn")
    processes = [context.Process(target=_upgrade_in_a_process, args=(store_url,)) for _ in range(4)]
    for p in processes:
        p.start()
    for p in processes:
        p.join(60)
    assert [p.exitcode for p in processes] == [0] * 4
    engine = open_store(store_url)
    with engine.connect() as connection:
        versions = connection.execute(text("SELECT version_num FROM alembic_version")).all()
    assert versions == [(head_revision(),)]
    engine.dispose()


def test_a_schema_newer_than_the_code_is_refused_by_name(engine: Engine) -> None:
    with engine.begin() as connection:
        connection.execute(text("UPDATE alembic_version SET version_num = '9999'"))
    with pytest.raises(StoreError, match="newer version"):
        upgrade(engine)


def test_the_default_store_is_sqlite_in_the_user_data_folder(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    url = database_url(None)
    assert url == f"sqlite:///{tmp_path / 'airspring-id' / 'airspring.db'}"
    assert (tmp_path / "airspring-id").is_dir()
    assert database_url("postgresql+psycopg://u@h/db") == "postgresql+psycopg://u@h/db"


@pytest.mark.parametrize(
    ("url", "message"),
    [
        ("not a url", "cannot be parsed"),
        ("mysql://u@h/db", "'mysql' database"),
        ("sqlite://", "needs a file"),
    ],
)
def test_an_unusable_url_is_refused_with_what_to_write(url: str, message: str) -> None:
    with pytest.raises(StoreError, match=message):
        open_store(url)

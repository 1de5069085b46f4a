"""A fresh store of each backend for every test, its schema upgraded."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import Engine

from service.store import open_store, upgrade
from tests.service.databases import BACKENDS, fresh_database


@pytest.fixture(params=BACKENDS)
def store_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """The URL of an empty store (no schema yet)."""
    with fresh_database(request.param, tmp_path) as url:
        yield url


@pytest.fixture
def engine(store_url: str) -> Iterator[Engine]:
    """An engine on a fresh store at the code's schema."""
    engine = open_store(store_url)
    upgrade(engine)
    yield engine
    engine.dispose()

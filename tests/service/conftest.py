"""Fixtures of the service tests: apps and clients in process, and one real server."""

from __future__ import annotations

import tempfile
import uuid
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.config import Settings, get_settings
from tests.service.server import Server, running_server


@pytest.fixture(autouse=True)
def _fresh_settings_cache() -> Iterator[None]:
    """Each test reads the environment anew."""
    get_settings.cache_clear()
    yield
    get_settings.cache_clear()


#: Where the apps of the tests keep their stores: a SQLite file each, unless overridden.
_STORES = Path(tempfile.mkdtemp(prefix="airspring-test-stores-"))


def settings_for(**overrides: Any) -> Settings:
    """Test settings: one worker, no keys and a new SQLite store unless overridden."""
    store = f"sqlite:///{_STORES / uuid.uuid4().hex}.db"
    values: dict[str, Any] = {"workers": 1, "max_queued_fits": 1, "api_keys": "",
                              "database_url": store}  # fmt: skip
    values.update(overrides)
    return Settings(**values)


@pytest.fixture
def make_client() -> Iterator[Callable[..., TestClient]]:
    """A factory of started clients (lifespan run) for settings overrides."""
    with ExitStack() as stack:

        def make(*, raise_server_exceptions: bool = True, **overrides: Any) -> TestClient:
            app = create_app(settings_for(**overrides))
            client = TestClient(app, raise_server_exceptions=raise_server_exceptions)
            return stack.enter_context(client)

        yield make


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    """A client of an app with the default limits and no API keys."""
    return make_client()


@pytest.fixture
def keyed_client(make_client: Callable[..., TestClient]) -> TestClient:
    """A client of an app with two API keys."""
    return make_client(api_keys="key-one,key-two")


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """``airspring serve`` on a free port, with an API key and a 64 KiB body limit."""
    with running_server(tmp_path_factory.mktemp("server") / "server.log") as running:
        yield running

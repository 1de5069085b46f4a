"""Fixtures of the service tests: apps and clients in process, and one real server."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import ExitStack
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


def settings_for(**overrides: Any) -> Settings:
    """Test settings: one worker and no keys unless overridden."""
    values: dict[str, Any] = {"workers": 1, "max_queued_fits": 1, "api_keys": ""}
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

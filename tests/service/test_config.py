"""Settings from AIRSPRING_* variables, validated at start-up."""

from __future__ import annotations

import os

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from service.app import create_app
from service.config import Settings, get_settings


@pytest.fixture(autouse=True)
def _clean_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in list(os.environ):
        if name.startswith("AIRSPRING_"):
            monkeypatch.delenv(name)


def test_defaults() -> None:
    s = Settings()
    assert s.max_upload_bytes == 5 * 1024 * 1024
    assert s.max_points == 100_000
    assert s.fit_time_budget_s == 10.0
    assert s.workers == (os.cpu_count() or 1)
    assert s.max_queued_fits == 8
    assert s.api_keys == [] and not s.auth_enabled
    assert s.log_level == "INFO"


def test_environment_is_read(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AIRSPRING_MAX_POINTS", "500")
    monkeypatch.setenv("AIRSPRING_WORKERS", "3")
    monkeypatch.setenv("AIRSPRING_API_KEYS", " alpha-key , beta-key,, ")
    monkeypatch.setenv("AIRSPRING_LOG_LEVEL", "debug")
    monkeypatch.setenv("AIRSPRING_FIT_TIME_BUDGET_S", "2.5")
    s = Settings()
    assert (s.max_points, s.workers, s.fit_time_budget_s) == (500, 3, 2.5)
    assert [k.get_secret_value() for k in s.api_keys] == ["alpha-key", "beta-key"]
    assert s.auth_enabled
    assert s.log_level == "DEBUG"


def test_keys_never_show_in_repr(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AIRSPRING_API_KEYS", "very-secret")
    s = Settings()
    assert "very-secret" not in repr(s) and "very-secret" not in str(s.model_dump())


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("AIRSPRING_MAX_POINTS", "0"),
        ("AIRSPRING_WORKERS", "none"),
        ("AIRSPRING_MAX_UPLOAD_BYTES", "-1"),
        ("AIRSPRING_FIT_TIME_BUDGET_S", "0"),
        ("AIRSPRING_MAX_QUEUED_FITS", "-1"),
        ("AIRSPRING_LOG_LEVEL", "loud"),
    ],
)
def test_invalid_values_are_refused(monkeypatch: pytest.MonkeyPatch, name: str, value: str) -> None:
    monkeypatch.setenv(name, value)
    with pytest.raises(ValidationError):
        Settings()


def test_get_settings_is_cached() -> None:
    assert get_settings() is get_settings()


def test_app_validates_the_settings_at_start(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AIRSPRING_MAX_POINTS", "-5")
    app = create_app()
    with pytest.raises(ValidationError), TestClient(app):
        pass


def test_the_settings_of_create_app_reach_the_routes() -> None:
    app = create_app(Settings(max_points=3, workers=1))
    assert not app.dependency_overrides, "no override: FastAPI's slow path never runs"
    with TestClient(app) as client:
        r = client.post("/v1/predict", json={"grid": {"points": 4}})
    assert r.status_code == 422

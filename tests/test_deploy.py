"""``deploy/compose.yaml``, checked part by part without a Docker engine: its settings are
the service's, its commands run, its addresses agree."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from service.config import Settings
from service.executors import executor_address

ROOT = Path(__file__).resolve().parents[1]
COMPOSE = yaml.safe_load((ROOT / "deploy" / "compose.yaml").read_text())
SERVICES: dict[str, Any] = COMPOSE["services"]
BIN = Path(sys.executable).parent


def _substituted(value: str) -> str:
    """``${NAME:-default}`` and ``${NAME:?message}`` as compose fills them in for a test."""
    return re.sub(r"\$\{(\w+)(?::-([^}]*)|:\?[^}]*)?\}", lambda m: m.group(2) or "test", value)


def test_the_replicas_settings_are_the_services_own_and_valid() -> None:
    environment = {k: _substituted(str(v)) for k, v in SERVICES["airspring"]["environment"].items()}
    names = {k.removeprefix("AIRSPRING_").lower() for k in environment}
    assert names <= set(Settings.model_fields), names - set(Settings.model_fields)
    settings = Settings(**{k.removeprefix("AIRSPRING_").lower(): v for k, v in environment.items()})
    assert settings.database_url and settings.database_url.startswith("postgresql+psycopg://")
    assert executor_address(settings.executor) == "tcp://dask-scheduler:8786"


def test_the_workers_reach_the_scheduler_and_the_store_the_replicas_use() -> None:
    scheduler = SERVICES["dask-scheduler"]["entrypoint"]
    worker = SERVICES["dask-worker"]["entrypoint"]
    port = scheduler[scheduler.index("--port") + 1]
    assert f"tcp://dask-scheduler:{port}" in worker
    assert (SERVICES["dask-worker"]["environment"]["AIRSPRING_DATABASE_URL"]
            == SERVICES["airspring"]["environment"]["AIRSPRING_DATABASE_URL"])  # fmt: skip
    url = _substituted(SERVICES["airspring"]["environment"]["AIRSPRING_DATABASE_URL"])
    postgres = SERVICES["postgres"]["environment"]
    assert f"{postgres['POSTGRES_USER']}:" in url and url.endswith(f"/{postgres['POSTGRES_DB']}")


@pytest.mark.parametrize("service", ["dask-scheduler", "dask-worker", "airspring"])
def test_every_command_is_one_this_environment_runs(service: str) -> None:
    spec = SERVICES[service]
    argv = spec.get("entrypoint") or ["airspring", *spec["command"]]
    done = subprocess.run(
        [str(BIN / argv[0]), *argv[1:], "--help"],
        capture_output=True, text=True, timeout=120, env={**os.environ, "NO_COLOR": "1"},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]


def test_every_image_is_this_projects_but_the_database() -> None:
    images = {name: spec["image"] for name, spec in SERVICES.items()}
    assert images.pop("postgres").startswith("postgres:")
    assert set(images.values()) == {"airspring-id"}


def test_the_dask_services_do_not_inherit_the_images_http_health_check() -> None:
    for name in ("dask-scheduler", "dask-worker"):
        assert SERVICES[name]["healthcheck"] == {"disable": True}

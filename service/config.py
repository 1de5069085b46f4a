"""Settings of the service, read from ``AIRSPRING_*`` environment variables.

One class, validated when the service starts. An app serves the settings given
to ``service.app.create_app(settings)`` (a test builds its own app with its own),
else those of the environment, read once by :func:`get_settings`; routes take
them through ``service.deps.SettingsDep``, middleware and the lifespan through
:func:`resolve_settings`.
"""

from __future__ import annotations

import os
from functools import lru_cache
from typing import Annotated, Any, Literal

from fastapi import FastAPI
from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from fitting.measurement import MAX_POINTS
from service.executors import executor_address

__all__ = ["LogLevel", "Settings", "get_settings", "resolve_settings"]

LogLevel = Literal["DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL"]


class Settings(BaseSettings):
    """Limits, workers and keys of the airspring service.

    Every field is read from the environment variable of its name in capitals
    with the prefix ``AIRSPRING_`` (``AIRSPRING_MAX_POINTS=50000``).
    """

    model_config = SettingsConfigDict(env_prefix="AIRSPRING_", frozen=True, extra="ignore")

    max_upload_bytes: int = Field(
        default=5 * 1024 * 1024, ge=1, description="Largest request body accepted [bytes]."
    )
    max_batch_bytes: int = Field(
        default=200 * 1024 * 1024,
        ge=1,
        description="Largest body of POST /v1/batches [bytes] (its files are spooled to disk, "
        "not held in memory).",
    )
    max_points: int = Field(
        default=MAX_POINTS,
        ge=1,
        description="Most frequency points a request may ask for (values x points for sweeps).",
    )
    body_timeout_s: float = Field(
        default=30.0,
        gt=0,
        le=3600,
        description="Deadline for a request's whole body, from its headers [s]: 30 s carry "
        "the largest upload (5 MiB) at about 1.4 Mbit/s.",
    )
    header_timeout_s: float = Field(
        default=10.0,
        gt=0,
        le=3600,
        description="Deadline for a request's headers, from the connection opening (or the "
        "request's first byte on a kept-alive connection) [s].",
    )
    max_connections: int = Field(
        default=1000,
        ge=1,
        description="Client connections held at once; past it a request gets 503 with "
        "Retry-After, but /healthz and /readyz, which have 64 more of their own.",
    )
    fit_time_budget_s: float = Field(
        default=10.0, gt=0, description="Wall-clock budget of one identification [s]."
    )
    fit_grace_s: float = Field(
        default=5.0,
        gt=0,
        description="How long past its time budget an identification may run before its "
        "worker process is killed and replaced [s].",
    )
    workers: int = Field(
        default_factory=lambda: os.cpu_count() or 1,
        ge=1,
        description="Processes in the pool for CPU-bound work (identifications).",
    )
    max_queued_fits: int = Field(
        default=8,
        ge=0,
        description="Jobs that may wait for a free worker; one more is refused with 503.",
    )
    api_keys: Annotated[list[SecretStr], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated API keys; empty means no authentication.",
    )
    metrics_need_key: bool = Field(
        default=False,
        description="Whether GET /metrics needs an API key like /v1 (default: open like /healthz).",
    )
    log_level: LogLevel = Field(default="INFO", description="Level of the service's logs.")
    database_url: str | None = Field(
        default=None,
        description="The store of measurements and fits: postgresql+psycopg://USER@HOST:PORT/DB "
        "or sqlite:///PATH; unset, a SQLite file in the user's data folder.",
    )
    max_queued_per_key: int = Field(
        default=1000,
        ge=1,
        description="Stored fits (POST /v1/fits, batches) one API key may have queued at once; "
        "one more is refused with 429.",
    )
    max_watchers_per_key: int = Field(
        default=100,
        ge=1,
        description="Event streams (GET /v1/fits/{id}/events) and Prefer: wait requests one "
        "API key may hold open at once; one more is refused with 429.",
    )
    executor: str = Field(
        default="local",
        description="Where stored fits run: local (this replica's worker processes) or "
        "dask://HOST:PORT (the workers of a Dask distributed scheduler).",
    )
    run_fits: bool = Field(
        default=True,
        description="Whether this replica runs queued stored fits; false: it only accepts "
        "and answers them (another replica on the same database runs them).",
    )
    retention_days: float | None = Field(
        default=None,
        gt=0,
        description="Days a finished fit, a measurement no fit waits for and an emptied batch "
        "are kept; unset, they are kept until deleted.",
    )
    fit_lease_s: float = Field(
        default=60.0,
        gt=0,
        description="How long a replica holds a stored fit it runs without renewing its lease "
        "[s]; a fit whose lease runs out (its replica died) is run again.",
    )
    fit_attempts: int = Field(
        default=2,
        ge=1,
        description="How many times a stored fit is started before it fails because its "
        "worker was lost each time.",
    )

    @field_validator("api_keys", mode="before")
    @classmethod
    def _split_keys(cls, value: Any) -> Any:
        if isinstance(value, str):
            return [key.strip() for key in value.split(",") if key.strip()]
        return value

    @field_validator("executor")
    @classmethod
    def _known_executor(cls, value: str) -> str:
        executor_address(value)
        return value

    @field_validator("log_level", mode="before")
    @classmethod
    def _upper_level(cls, value: Any) -> Any:
        return value.upper() if isinstance(value, str) else value

    @property
    def auth_enabled(self) -> bool:
        """Whether ``/v1/`` routes need an API key."""
        return bool(self.api_keys)


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """The settings from the environment, read once (for an app given none)."""
    return Settings()


def resolve_settings(app: FastAPI) -> Settings:
    """The settings ``app`` serves: those given to ``create_app`` (``app.state.settings``),
    else the environment's, read once."""
    settings = getattr(app.state, "settings", None)
    return settings if isinstance(settings, Settings) else get_settings()

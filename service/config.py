"""Settings of the service, read from ``AIRSPRING_*`` environment variables.

One class, validated when the service starts, served to routes through the
cached :func:`get_settings` dependency (tests override it with
``app.dependency_overrides[get_settings]``). Middleware and the lifespan, which
are not routes, read it through :func:`resolve_settings`, which honours the
same override.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import lru_cache
from typing import Annotated, Any, Literal

from fastapi import FastAPI
from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

__all__ = ["DependencyOverrides", "LogLevel", "Settings", "get_settings", "resolve_settings"]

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
    max_points: int = Field(
        default=100_000,
        ge=1,
        description="Most frequency points a request may ask for (values x points for sweeps).",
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
    log_level: LogLevel = Field(default="INFO", description="Level of the service's logs.")

    @field_validator("api_keys", mode="before")
    @classmethod
    def _split_keys(cls, value: Any) -> Any:
        if isinstance(value, str):
            return [key.strip() for key in value.split(",") if key.strip()]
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
    """The settings from the environment, read once.

    Routes take them through ``service.deps.SettingsDep``, which honours an
    override of this function, never ``Depends(get_settings)`` (see
    :class:`DependencyOverrides`).
    """
    return Settings()


class DependencyOverrides(dict[Callable[..., Any], Callable[..., Any]]):
    """``app.dependency_overrides``, false for FastAPI while it only overrides :func:`get_settings`.

    While any override is set, FastAPI analyses every dependency of a route
    again on every request (signatures, string annotations), about 0.4 ms per
    ``/v1`` request here. No route asks for :func:`get_settings` through
    ``Depends``: routes take ``service.deps.SettingsDep``, which reads the
    override itself through :func:`resolve_settings`. So an override of
    :func:`get_settings` alone needs none of FastAPI's work; any other override
    makes the mapping true and FastAPI applies every override as usual.
    """

    def __bool__(self) -> bool:
        return any(key is not get_settings for key in self)


def resolve_settings(app: FastAPI) -> Settings:
    """The settings ``app`` serves to its routes, honouring a dependency override."""
    provider: Callable[[], Settings] = app.dependency_overrides.get(get_settings, get_settings)
    return provider()

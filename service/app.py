"""The FastAPI application: ``service.app:app``, or :func:`create_app` for a configured one."""

from __future__ import annotations

import math
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.routing import APIRoute
from fastapi_offline import FastAPIOffline

from model import __version__
from service.config import DependencyOverrides, Settings, get_settings, resolve_settings
from service.errors import install_handlers
from service.logs import configure_logging
from service.middleware import BodySizeLimitMiddleware, RequestContextMiddleware
from service.pool import WorkerPool
from service.routes import problems, routers
from service.schemas import Problem

__all__ = ["app", "create_app"]

_DESCRIPTION = """\
Transmissibility, dynamic stiffness, parameter sweeps and the physical mapping
of a railway air-spring suspension (air bag, reservoir behind an orifice,
rubber spring; see `GET /v1/model`).

Curves come as JSON by default, as CSV with `Accept: text/csv`, or as a plot
with `Accept: image/png` or `image/svg+xml`. Errors are RFC 9457
`application/problem+json`. When the service has API keys, `/v1/` routes need
`Authorization: Bearer <key>`.
"""


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Validate the settings, set up logging and own the worker pool."""
    settings = resolve_settings(app)
    configure_logging(settings.log_level)
    pool = WorkerPool(
        workers=settings.workers,
        max_queued=settings.max_queued_fits,
        retry_after_s=math.ceil(settings.fit_time_budget_s),
        budget_s=settings.fit_time_budget_s,
        grace_s=settings.fit_grace_s,
    )
    app.state.pool = pool
    try:
        yield
    finally:
        # Wait for the workers to exit: uvicorn ends by re-raising the SIGTERM it caught,
        # which skips the interpreter's exit handlers, so workers not joined here would be
        # left running as orphans. A running fit finishes first (within its time budget).
        pool.shutdown(wait=True)
        del app.state.pool


#: Names of the schemas FastAPI makes for multipart bodies (``Body_`` + operation id).
_FORM_SCHEMAS = {"Body_identify_upload": "IdentifyUploadForm"}


def _operation_id(route: APIRoute) -> str:
    """The OpenAPI operation id of a route: its function's name (``identify_upload``)."""
    return route.name


def _with_problem_schema(app: FastAPI) -> Callable[[], dict[str, Any]]:
    """``app.openapi`` with the Problem schema that error responses refer to, and the
    multipart bodies under names a generated client can use (:data:`_FORM_SCHEMAS`)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        fresh = app.openapi_schema is None
        schema = generate()
        if fresh:
            problem = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            components.update(problem.pop("$defs", {}))
            components["Problem"] = problem
            _rename_schemas(schema, _FORM_SCHEMAS)
        return schema

    return openapi


def _rename_schemas(schema: dict[str, Any], names: dict[str, str]) -> None:
    """Rename component schemas in place, with every ``$ref`` to them."""
    components = schema["components"]["schemas"]
    for old, new in names.items():
        if old in components:
            components[new] = {**components.pop(old), "title": new}
    refs = {f"#/components/schemas/{o}": f"#/components/schemas/{n}" for o, n in names.items()}

    def visit(node: Any) -> None:
        if isinstance(node, dict):
            if node.get("$ref") in refs:
                node["$ref"] = refs[node["$ref"]]
            for value in node.values():
                visit(value)
        elif isinstance(node, list):
            for value in node:
                visit(value)

    visit(schema)


def create_app(settings: Settings | None = None) -> FastAPI:
    """A new application.

    Parameters
    ----------
    settings : Settings, optional
        Serve these instead of the environment's (installed as the override of
        :func:`~service.config.get_settings`).
    """
    app = FastAPIOffline(
        title="airspring-id",
        version=__version__,
        description=_DESCRIPTION,
        lifespan=_lifespan,
        generate_unique_id_function=_operation_id,
    )
    app.dependency_overrides = DependencyOverrides()
    if settings is not None:
        app.dependency_overrides[get_settings] = lambda: settings
    install_handlers(app)
    for router in (*routers, problems.router):
        app.include_router(router)
    # Added last = outermost: the request ID wraps the size limit's 413 too.
    app.add_middleware(
        BodySizeLimitMiddleware, max_bytes=lambda: resolve_settings(app).max_upload_bytes
    )
    app.add_middleware(RequestContextMiddleware)
    app.openapi = _with_problem_schema(app)  # type: ignore[method-assign]
    return app


app = create_app()

"""The FastAPI application: ``service.app:app``, or :func:`create_app` for a configured one."""

from __future__ import annotations

import math
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.routing import APIRoute
from fastapi_offline import FastAPIOffline
from pydantic import BaseModel

from model import __version__
from service.body import DECLARED_BODIES
from service.config import Settings, resolve_settings
from service.connections import ConnectionCapMiddleware
from service.dispatcher import Dispatcher
from service.errors import install_handlers
from service.executors import open_executor
from service.fits import warm_up
from service.logs import configure_logging
from service.metrics import Metrics
from service.middleware import (
    BEARER_SCHEME,
    ApiKeyMiddleware,
    BodySizeLimitMiddleware,
    RequestContextMiddleware,
)
from service.pool import PoolStats, WorkerPool
from service.routes import KEYED_PREFIX, included, web
from service.routes.metrics import METRICS_PATH
from service.schemas import Problem
from service.store import database_url, open_store, upgrade
from service.store.access import Store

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
    app.state.settings = settings
    configure_logging(settings.log_level)
    store = _opened_store(settings)  # first: a store that cannot be opened starts nothing
    app.state.store = store
    pool = WorkerPool(
        workers=settings.workers,
        max_queued=settings.max_queued_fits,
        retry_after_s=math.ceil(settings.fit_time_budget_s),
        budget_s=settings.fit_time_budget_s,
        grace_s=settings.fit_grace_s,
        initializer=warm_up,
    )
    app.state.pool = pool
    try:
        executor = await open_executor(settings.executor, pool, settings.fit_grace_s)
    except BaseException:  # a Dask scheduler that does not answer
        pool.shutdown(wait=True)
        store.dispose()
        raise
    dispatcher = Dispatcher(
        store,
        executor,
        lease_s=settings.fit_lease_s,
        attempts=settings.fit_attempts,
        max_points=settings.max_points,
        budget_s=settings.fit_time_budget_s,
        retention_days=settings.retention_days,
        max_watchers_per_key=settings.max_watchers_per_key,
    )
    if settings.run_fits:
        dispatcher.start()
    app.state.dispatcher = dispatcher
    try:
        yield
    finally:
        # Running stored fits finish (within their budget) or go back to the queue.
        await dispatcher.stop(timeout_s=settings.fit_time_budget_s + settings.fit_grace_s)
        await executor.close()
        # Wait for the workers to exit: uvicorn ends by re-raising the SIGTERM it caught,
        # which skips the interpreter's exit handlers, so workers not joined here would be
        # left running as orphans. A running fit finishes first (within its time budget).
        pool.shutdown(wait=True)
        store.dispose()
        del app.state.pool, app.state.store, app.state.dispatcher


def _opened_store(settings: Settings) -> Store:
    """The store of ``AIRSPRING_DATABASE_URL`` (default: SQLite in the user's data folder),
    its schema upgraded (once across replicas starting together)."""
    store = Store(open_store(database_url(settings.database_url)))
    store.sync(upgrade)
    return store


#: Paths that need an API key when keys are configured.
KEYED = KEYED_PREFIX + "/"
#: Names of the schemas FastAPI makes for multipart bodies (``Body_`` + operation id).
_FORM_SCHEMAS = {
    "Body_identify_upload": "IdentifyUploadForm",
    "Body_identify_load_cases_upload": "LoadCasesUploadForm",
    "Body_create_measurement": "MeasurementUploadForm",
    "Body_create_fit": "FitUploadForm",
    "Body_create_load_case_fit_upload": "LoadCaseFitUploadForm",
    "Body_create_batch": "BatchUploadForm",
}


def _needs_key(path: str, settings: Settings) -> bool:
    """Whether a path needs an API key (when keys are configured): ``/v1/``, and the
    metrics when ``AIRSPRING_METRICS_NEED_KEY`` says so."""
    return path.startswith(KEYED) or (settings.metrics_need_key and path == METRICS_PATH)


def _body_limit(settings: Settings, path: str) -> int:
    """The largest body a path takes: AIRSPRING_MAX_BATCH_BYTES for a batch, else
    AIRSPRING_MAX_UPLOAD_BYTES."""
    batch = path == f"{KEYED_PREFIX}/batches"
    return settings.max_batch_bytes if batch else settings.max_upload_bytes


def _operation_id(route: APIRoute) -> str:
    """The OpenAPI operation id of a route: its function's name (``identify_upload``)."""
    return route.name


def _pool_stats(app: FastAPI) -> PoolStats | None:
    pool = getattr(app.state, "pool", None)
    return pool.stats() if isinstance(pool, WorkerPool) else None


def _with_problem_schema(app: FastAPI) -> Callable[[], dict[str, Any]]:
    """``app.openapi`` with the schemas that the routes refer to but FastAPI cannot see (the
    Problem of error responses, the bodies a route reads itself), and the multipart
    bodies under names a generated client can use (:data:`_FORM_SCHEMAS`)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        fresh = app.openapi_schema is None
        schema = generate()
        if fresh:
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            models: dict[str, type[BaseModel]] = {"Problem": Problem, **DECLARED_BODIES}
            for name, model in models.items():
                found = model.model_json_schema(ref_template="#/components/schemas/{model}")
                for sub, sub_schema in found.pop("$defs", {}).items():
                    components.setdefault(sub, sub_schema)
                components[name] = found
            _rename_schemas(schema, _FORM_SCHEMAS)
            _declare_keys(schema)
        return schema

    return openapi


def _declare_keys(schema: dict[str, Any]) -> None:
    """The bearer scheme, and every operation under :data:`KEYED` that needs it."""
    schema["components"].setdefault("securitySchemes", {})["HTTPBearer"] = BEARER_SCHEME
    for path, operations in schema["paths"].items():
        if path.startswith(KEYED):
            for operation in operations.values():
                operation["security"] = [{"HTTPBearer": []}]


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
        Serve these instead of the environment's, read when the app starts
        (kept on ``app.state.settings``).
    """
    app = FastAPIOffline(
        title="airspring-id",
        version=__version__,
        description=_DESCRIPTION,
        lifespan=_lifespan,
        generate_unique_id_function=_operation_id,
    )
    if settings is not None:
        app.state.settings = settings
    install_handlers(app)
    for router, arguments in included:
        app.include_router(router, **arguments)
    app.mount(web.STATIC_PATH, web.assets(), name="static")
    # Added last = outermost: the request ID wraps the 401, 408, 413 and 503 too, and the
    # key is checked before a byte of the body is read.
    app.add_middleware(
        BodySizeLimitMiddleware, max_bytes=lambda path: _body_limit(resolve_settings(app), path)
    )
    app.add_middleware(
        ApiKeyMiddleware, settings=lambda: resolve_settings(app), needs_key=_needs_key
    )
    app.add_middleware(ConnectionCapMiddleware)
    app.state.metrics = Metrics(lambda: _pool_stats(app))
    app.add_middleware(RequestContextMiddleware, metrics=app.state.metrics)
    app.openapi = _with_problem_schema(app)  # type: ignore[method-assign]
    return app


app = create_app()

"""``POST /v1/fits/load-cases`` (JSON) and ``/upload`` (files): load-case fits kept as jobs.

The JSON body is that of ``POST /v1/identify/load-cases`` with ``labels``; the
upload is the form of ``/v1/identify/load-cases/upload`` with ``labels``, and
each of its files is kept as a measurement (labelled, and with its case's
``load_case`` label) that the stored fit names. Either queues the fit in the
store like ``POST /v1/fits``: 202 with ``Location``, or 201 with the result
under ``Prefer: wait=N``; ``Idempotency-Key`` finds a retried request's fit.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from fastapi import APIRouter, Response

from fitting.reading import holds_time_records
from fitting.spectral import SpectralOptions
from model import __version__
from service.deps import (
    DispatcherDep,
    IdempotencyKeyHeader,
    LabelsFormDep,
    OwnerDep,
    PoolDep,
    SettingsDep,
    StoreDep,
)
from service.load_case_fits import CaseSource, LoadCaseJob, setup_of
from service.routes._summary import SummaryRoute
from service.routes.fit_jobs import PATH, POST_RESPONSES, WaitDep, created
from service.routes.load_case_form import LoadCaseFormDep
from service.routes.measurements import keep_measurement
from service.store import fits as stored
from service.store_schemas import FitOut, LoadCaseFitCreate
from service.stored_fits import reading_of, request_digest

__all__ = ["router"]

router = APIRouter(prefix=PATH, tags=["fits"], route_class=SummaryRoute)

_RESPONSES = {k: v for k, v in POST_RESPONSES.items() if k != 404}


async def _queued(
    asked: dict[str, Any],
    labels: dict[str, str],
    owner: str,
    deps: tuple[StoreDep, DispatcherDep, SettingsDep],
    idempotency_key: str | None,
    wait_s: float | None,
) -> Response:
    """Store the load-case fit ``asked`` (``{"kind": "load_cases", "load_cases": ...}``)
    queued, and answer as ``POST /v1/fits`` does."""
    store, dispatcher, settings = deps
    row, _ = await store.call(
        stored.create_fit, owner, request=asked,
        request_sha256=request_digest({**asked, "labels": labels}),
        options=asked["load_cases"]["options"], labels=labels, measurement_id=None,
        version=__version__, idempotency_key=idempotency_key,
        max_queued=settings.max_queued_per_key,
    )  # fmt: skip
    dispatcher.wake()
    return await created(row, dispatcher, store, wait_s)


@router.post("/load-cases", status_code=202, response_model=FitOut, responses=_RESPONSES)
async def create_load_case_fit(
    body: LoadCaseFitCreate,
    owner: OwnerDep,
    store: StoreDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    idempotency_key: IdempotencyKeyHeader = None,
    wait_s: WaitDep = None,
) -> Response:
    """Queue a load-case fit of an air spring's constants (the body of /v1/identify/load-cases)."""
    asked = {"kind": "load_cases", "load_cases": body.load_cases.model_dump(mode="json")}
    deps = (store, dispatcher, settings)
    return await _queued(asked, body.labels, owner, deps, idempotency_key, wait_s)


@router.post("/load-cases/upload", status_code=202, response_model=FitOut, responses=_RESPONSES)
async def create_load_case_fit_upload(
    form: LoadCaseFormDep,
    owner: OwnerDep,
    store: StoreDep,
    pool: PoolDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    tags: LabelsFormDep,
    idempotency_key: IdempotencyKeyHeader = None,
    wait_s: WaitDep = None,
) -> Response:
    """Queue a load-case fit of uploaded files, each kept as a measurement (multipart)."""
    job = form.job(settings.max_points)  # the form checked before anything is kept
    cases = []
    for case in job.cases:
        kept = await _kept(case, job, form.media_types, tags, (store, pool, settings, owner))
        loads = {"mass": case.mass, "gauge_pressure_pa": case.gauge_pressure_pa}
        cases.append({"measurement_id": kept["id"], **loads, "label": case.label})
    body: dict[str, Any] = setup_of(job) | {"cases": cases}
    if job.spectral is not None and job.spectral != SpectralOptions():
        body["spectral"] = dataclasses.asdict(job.spectral)
    asked = {"kind": "load_cases", "load_cases": body}
    deps = (store, dispatcher, settings)
    return await _queued(asked, tags, owner, deps, idempotency_key, wait_s)


async def _kept(
    case: CaseSource,
    job: LoadCaseJob,
    media_types: dict[str, str],
    tags: dict[str, str],
    deps: tuple[StoreDep, PoolDep, SettingsDep, str],
) -> dict[str, Any]:
    """The measurement of one uploaded case, kept (or the owner's same bytes found)."""
    store, pool, settings, owner = deps
    assert isinstance(case.source, bytes)  # a form's case is a file part
    reading = reading_of(spectral=job.spectral if holds_time_records(case.source) else None)
    labels = tags | ({"load_case": case.label} if case.label else {})
    row, _ = await keep_measurement(
        store, pool, settings, owner, content=case.source,
        media_type=media_types.get(case.where, "application/octet-stream"),
        filename=case.where, reading=reading, labels=labels,
    )  # fmt: skip
    return row

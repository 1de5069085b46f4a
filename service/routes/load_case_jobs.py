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
import hashlib
from typing import Any

from fastapi import APIRouter, Response

from fitting.spectral import SpectralOptions
from model import MeasurementError, __version__
from service.deps import (
    DispatcherDep,
    IdempotencyKeyHeader,
    LabelsFormDep,
    OwnerDep,
    PoolDep,
    SettingsDep,
    StoreDep,
)
from service.errors import field_error
from service.load_case_fits import CaseSource, LoadCaseJob, in_file, setup_of
from service.routes._summary import SummaryRoute
from service.routes.fit_jobs import PATH, POST_RESPONSES, WaitDep, created
from service.routes.load_case_form import LoadCaseFormDep
from service.store import fits as stored
from service.store.errors import QueuedPerKeyError
from service.store.measurements import add_measurement
from service.store.rows import by_idempotency_key
from service.store.tables import fits
from service.store_schemas import FitOut, LoadCaseFitCreate, check_labels
from service.stored_fits import request_digest, summarize_case

__all__ = ["router"]

router = APIRouter(prefix=PATH, tags=["fits"], route_class=SummaryRoute)

_RESPONSES = {k: v for k, v in POST_RESPONSES.items() if k != 404}


async def _queued(
    asked: dict[str, Any],
    labels: dict[str, str],
    owner: str,
    deps: tuple[StoreDep, DispatcherDep, SettingsDep],
    key: tuple[str | None, str | None],
    wait_s: float | None,
) -> Response:
    """Store the load-case fit ``asked`` (``{"kind": "load_cases", "load_cases": ...}``)
    queued, under its ``Idempotency-Key`` and the digest of its request (None: of
    ``asked`` and ``labels``), and answer as ``POST /v1/fits`` does."""
    store, dispatcher, settings = deps
    idempotency_key, digest = key
    row, _ = await store.call(
        stored.create_fit, owner, request=asked,
        request_sha256=digest or request_digest({**asked, "labels": labels}),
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
    return await _queued(asked, body.labels, owner, deps, (idempotency_key, None), wait_s)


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
    job = form.job(settings.max_points)
    body = _stored_body(job)
    digest = request_digest({"load_cases": body, "labels": tags, "sha256": [
        hashlib.sha256(_content(c)).hexdigest() for c in job.cases]})  # fmt: skip
    if idempotency_key is not None:  # a retry finds its fit before anything is read or kept
        earlier = await store.call(by_idempotency_key, fits, owner, idempotency_key, digest)
        if earlier is not None:
            return await created(earlier, dispatcher, store, wait_s)
    if await store.call(stored.queued_count, owner) >= settings.max_queued_per_key:
        raise QueuedPerKeyError(settings.max_queued_per_key, 10)
    labels = [_case_labels(tags, case) for case in job.cases]
    read = [await _read(case, job, form.media_types, (pool, settings)) for case in job.cases]
    for case, stored_case, (media_type, reading, summary), case_tags in zip(
        job.cases, body["cases"], read, labels, strict=True
    ):  # every file read before any is kept
        kept, _ = await store.call(
            add_measurement, owner, content=_content(case), media_type=media_type,
            filename=case.where, reading=reading, summary=summary, labels=case_tags,
        )  # fmt: skip
        stored_case["measurement_id"] = kept["id"]
    asked = {"kind": "load_cases", "load_cases": body}
    deps = (store, dispatcher, settings)
    return await _queued(asked, tags, owner, deps, (idempotency_key, digest), wait_s)


def _stored_body(job: LoadCaseJob) -> dict[str, Any]:
    """The stored request of an upload: its setup, each case's file name, load and label
    (its ``measurement_id`` added once kept), and the time-record options if not the
    defaults."""
    cases = [
        {"file": c.where, "mass": c.mass, "gauge_pressure_pa": c.gauge_pressure_pa,
         "label": c.label}
        for c in job.cases
    ]  # fmt: skip
    body: dict[str, Any] = setup_of(job) | {"cases": cases}
    if job.spectral is not None and job.spectral != SpectralOptions():
        body["spectral"] = dataclasses.asdict(job.spectral)
    return body


def _content(case: CaseSource) -> bytes:
    assert isinstance(case.source, bytes)  # a form's case is a file part
    return case.source


def _case_labels(tags: dict[str, str], case: CaseSource) -> dict[str, str]:
    """A case's measurement's labels: the fit's and its ``load_case``, checked."""
    merged = tags | ({"load_case": case.label} if case.label else {})
    try:
        return check_labels(merged)
    except ValueError as exc:
        raise field_error(("labels",), f"with the load_case of {case.where}: {exc}") from None


async def _read(
    case: CaseSource,
    job: LoadCaseJob,
    media_types: dict[str, str],
    deps: tuple[PoolDep, SettingsDep],
) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """One case's file read in the worker pool: its media type, reading and summary; a
    file that cannot be read is refused naming it."""
    pool, settings = deps
    media_type = media_types.get(case.where, "application/octet-stream")
    try:
        reading, summary = await pool.run(
            summarize_case, _content(case), media_type, job.spectral, settings.max_points,
            budget_s=settings.fit_time_budget_s,
        )  # fmt: skip
    except MeasurementError as exc:
        raise in_file(exc, case.where) from exc
    return media_type, reading, summary

"""``/v1/batches``: many measurement files fitted with common fields, as one resource.

Each file becomes a stored measurement and a stored fit of the batch, run by
the dispatcher like any other (:mod:`service.routes.fit_jobs`); a file that
cannot be read is a failed fit with its problem, not a refused batch. A
manifest gives each file its own mass, stiffness and labels.
"""

from __future__ import annotations

import asyncio
import hashlib
from dataclasses import dataclass
from pathlib import PurePosixPath
from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Request, Response, UploadFile
from fastapi.responses import JSONResponse

from model import MeasurementError, __version__
from service import fits
from service.batch_files import BatchFile, expanded
from service.batch_manifest import BatchEntry, batch_manifest
from service.batch_summary import summary_csv, summary_row
from service.deps import (
    DispatcherDep,
    FileReadingDep,
    FitSetupFormDep,
    IdempotencyKeyHeader,
    LabelsFormDep,
    OwnerDep,
    PoolDep,
    SettingsDep,
    StoreDep,
)
from service.errors import field_error, problem_of, problem_responses
from service.formats import negotiate_media
from service.option_schemas import SETUP_OPTIONS
from service.pool import PoolFullError
from service.routes._summary import SummaryRoute
from service.routes.measurements import file_media_type, keep_measurement
from service.store import batches as stored
from service.store.errors import QueuedPerKeyError, StoreError
from service.store.fits import fit_row, queued_count
from service.store.rows import now
from service.store_schemas import BatchOut, BatchSummary, BatchSummaryItem
from service.stored_fits import request_digest

__all__ = ["router"]

PATH = "/batches"
router = APIRouter(prefix=PATH, tags=["batches"], route_class=SummaryRoute)


async def _batch_out(store: StoreDep, batch: dict[str, Any]) -> BatchOut:
    counts = await store.call(stored.batch_counts, batch["id"])
    # done: no longer pending (a fit deleted from the batch counts as done, not as waiting)
    done = batch["total"] - counts["queued"] - counts["running"]
    location = f"/v1{PATH}/{batch['id']}"
    return BatchOut(
        id=batch["id"], location=location, summary_location=f"{location}/summary",
        created_at=batch["created_at"], labels=batch["labels"], total=batch["total"],
        counts=counts, done=done, progress=done / batch["total"] if batch["total"] else 1.0,
    )  # fmt: skip


def _entries(text: str | None, files: list[BatchFile]) -> dict[str, BatchEntry]:
    """The manifest's entries by file name sent (or by base name); every one must be sent."""
    if text is None:
        return {}
    entries = batch_manifest(text)
    names = {f.name for f in files} | {PurePosixPath(f.name).name for f in files}
    for entry in entries:
        if entry.file not in names:
            raise MeasurementError(f"{entry.file!r} is not among the files sent", row=entry.line,
                                   column="file", file="manifest")  # fmt: skip
    return {e.file: e for e in entries}


@dataclass(frozen=True)
class _Planned:
    """One file of a batch with the mass, stiffness and labels of its fit."""

    file: BatchFile
    mass: float
    stiffness: float
    labels: dict[str, str]


def _planned(files: list[BatchFile], entries: dict[str, BatchEntry], mass: float | None,
             stiffness: float | None, labels: dict[str, str]) -> list[_Planned]:  # fmt: skip
    """Each file with its manifest entry's values, else the common ones.

    Raises
    ------
    model.RequestFieldError
        Naming ``mass`` or ``stiffness`` when a file has neither.
    """
    out = []
    for file in files:
        entry = entries.get(file.name) or entries.get(PurePosixPath(file.name).name)
        m = entry.mass if entry and entry.mass is not None else mass
        k = entry.stiffness if entry and entry.stiffness is not None else stiffness
        for name, value in (("mass", m), ("stiffness", k)):
            if value is None:
                raise field_error((name,), f"no {name} for {file.name!r}: give the field or "
                                  "a manifest column")  # fmt: skip
        assert m is not None and k is not None
        out.append(_Planned(file, m, k, {**labels, **(entry.labels if entry else {})}))
    return out


@dataclass(frozen=True)
class _Shared:
    """What every fit of a batch shares."""

    owner: str
    common: dict[str, Any]
    options: dict[str, Any]
    reading: dict[str, Any]


async def _fit_row(p: _Planned, shared: _Shared, store: StoreDep, pool: PoolDep,
                   settings: SettingsDep) -> dict[str, Any]:  # fmt: skip
    """Keep a file as a measurement and make its fit (failed, with the problem, when the
    file cannot be read)."""
    measurement_id: str | None = None
    more: dict[str, Any] = {"source": p.file.name}
    try:
        kept, _ = await keep_measurement(
            store, pool, settings, shared.owner, content=p.file.load(),
            media_type=p.file.media_type, filename=PurePosixPath(p.file.name).name,
            reading=shared.reading, labels=p.labels,
        )  # fmt: skip
        measurement_id = kept["id"]
    except (StoreError, PoolFullError):
        raise  # the service's state, not the file's: the whole request is answered so
    except Exception as exc:  # a file that cannot be read, or breaks its reader, is its fit's
        error = problem_of(exc) | {"file": p.file.name}
        more |= {"status": "failed", "error": error, "finished_at": now()}
    asked = {**shared.common, "mass": p.mass, "stiffness": p.stiffness,
             "measurement_id": measurement_id}  # fmt: skip
    digest = request_digest({**asked, "labels": p.labels})
    return fit_row(shared.owner, request=asked, request_sha256=digest, options=shared.options,
                   labels=p.labels, measurement_id=measurement_id, version=__version__,
                   **more)  # fmt: skip


async def _fit_rows(plan: list[_Planned], shared: _Shared, store: StoreDep, pool: PoolDep,
                    settings: SettingsDep) -> list[dict[str, Any]]:  # fmt: skip
    """The fits of the files, read as many at a time as the pool has workers."""
    rows: list[dict[str, Any]] = []
    for start in range(0, len(plan), pool.workers):
        chunk = plan[start : start + pool.workers]
        rows += await asyncio.gather(*(_fit_row(p, shared, store, pool, settings) for p in chunk))
    return rows


_POST_RESPONSES: dict[int | str, dict[str, Any]] = {
    202: {"description": "Accepted: the batch, its fits queued; Location names it.",
          "model": BatchOut},
    **problem_responses(400, 413, 422, 429, 503),
}  # fmt: skip


@router.post("", status_code=202, response_model=BatchOut, responses=_POST_RESPONSES)
async def create_batch(
    owner: OwnerDep,
    store: StoreDep,
    pool: PoolDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    reading: FileReadingDep,
    setup: FitSetupFormDep,
    tags: LabelsFormDep,
    file: Annotated[
        list[UploadFile],
        File(
            description="The measurement files (repeated), "
            "or one zip of them; every format of /v1/identify/upload."
        ),
    ],
    manifest: Annotated[
        UploadFile | None,
        File(description="CSV: file, mass, stiffness and label columns, one row per file."),
    ] = None,
    mass: Annotated[
        float | None,
        Form(
            gt=0,
            allow_inf_nan=False,
            description="Body mass m [kg] of the files the manifest gives none.",
        ),
    ] = None,
    stiffness: Annotated[
        float | None, Form(gt=0, allow_inf_nan=False, description="Stiffness k [N/m], as mass.")
    ] = None,
    idempotency_key: IdempotencyKeyHeader = None,
) -> Response:
    """Fit many files with common fields (and a manifest's own values): one fit each."""
    forced = fits.fit_options(setup, time_budget_cap_s=settings.fit_time_budget_s)
    parts = [(f.filename or f"file-{i}", file_media_type(f.content_type), f.file)
             for i, f in enumerate(file)]  # fmt: skip
    files = expanded(parts, settings.max_batch_bytes)
    text = None if manifest is None else (await manifest.read()).decode("utf-8", "replace")
    plan = _planned(files, _entries(text, files), mass, stiffness, tags)
    given = setup.model_dump(include={*SETUP_OPTIONS, "options"}, exclude_none=True)
    common = {"mass": mass, "stiffness": stiffness, **given}
    digest = None
    if idempotency_key is not None:  # a retry finds its batch before anything is kept
        digest = _digest(plan, common, tags, reading.as_dict())
        earlier = await store.call(stored.batch_by_key, owner, idempotency_key, digest)
        if earlier is not None:
            return await _accepted(store, earlier)
    queued = await store.call(queued_count, owner)  # refused before anything is kept
    if queued + len(plan) > settings.max_queued_per_key:
        raise QueuedPerKeyError(settings.max_queued_per_key, 10)
    shared = _Shared(owner, common, forced.as_dict(), reading.as_dict())
    rows = await _fit_rows(plan, shared, store, pool, settings)
    batch, _ = await store.call(
        stored.create_batch, owner, labels=tags, request=common, fit_rows=rows,
        max_queued=settings.max_queued_per_key, idempotency_key=idempotency_key,
        request_sha256=digest,
    )  # fmt: skip
    dispatcher.wake()
    return await _accepted(store, batch)


def _digest(plan: list[_Planned], common: dict[str, Any], tags: dict[str, str],
            reading: dict[str, Any]) -> str:  # fmt: skip
    """The digest of a batch request: every file's name, bytes, mass, stiffness and labels,
    with the common fields, labels and reading options."""
    files = hashlib.sha256()
    for p in plan:
        files.update(hashlib.sha256(p.file.load()).digest())
    planned = [(p.file.name, p.mass, p.stiffness, p.labels) for p in plan]
    return request_digest({"files": files.hexdigest(), "planned": planned, "common": common,
                           "labels": tags, "reading": reading})  # fmt: skip


async def _accepted(store: StoreDep, batch: dict[str, Any]) -> JSONResponse:
    """202 with the batch and its Location."""
    out = await _batch_out(store, batch)
    return JSONResponse(out.model_dump(mode="json"), status_code=202,
                        headers={"Location": out.location})  # fmt: skip


@router.get("/{batch_id}", response_model=BatchOut, responses=problem_responses(404, 422))
async def get_batch(batch_id: str, owner: OwnerDep, store: StoreDep) -> BatchOut:
    """A batch: its fits counted by state, and how far it has come."""
    return await _batch_out(store, await store.call(stored.get_batch, owner, batch_id))


@router.post(
    "/{batch_id}/retry", response_model=BatchOut, responses=problem_responses(404, 422, 429)
)
async def retry_batch(
    batch_id: str, owner: OwnerDep, store: StoreDep, dispatcher: DispatcherDep,
    settings: SettingsDep,
) -> BatchOut:  # fmt: skip
    """Queue the batch's failed fits again (those whose file could be read)."""
    await store.call(stored.retry_failed, owner, batch_id,
                     max_queued=settings.max_queued_per_key)  # fmt: skip
    dispatcher.wake()
    return await _batch_out(store, await store.call(stored.get_batch, owner, batch_id))


def _item(row: dict[str, Any]) -> BatchSummaryItem:
    result = row["result"] or {}
    parameters = {name: {"value": p["value"], "ci95": p["ci95"]}
                  for name, p in result.get("parameters", {}).items()} or None  # fmt: skip
    return BatchSummaryItem(
        file=row["source"] or "", status=row["status"], fit_id=row["id"],
        measurement_id=row["measurement_id"], parameters=parameters,
        rmse_db=result.get("statistics", {}).get("rmse_db"),
        warnings=len(result["warnings"]) if result else None, error=row["error"],
    )  # fmt: skip


@router.get(
    "/{batch_id}/summary",
    response_model=BatchSummary,
    responses={200: {"content": {"text/csv": {}}}, **problem_responses(404, 406, 422)},
)
async def batch_summary(batch_id: str, request: Request, owner: OwnerDep, store: StoreDep) -> Any:
    """One row a file: the five with their intervals, RMS residual, warnings, state."""
    chosen = negotiate_media(request.headers.get("accept"), ["application/json", "text/csv"])
    await store.call(stored.get_batch, owner, batch_id)
    rows = await store.call(stored.batch_fits, batch_id)
    if chosen == "text/csv":
        table = [summary_row(r["source"] or "", r["status"], sha256=r["sha256"],
                             options=r["options"], result=r["result"], error=r["error"],
                             fit_id=r["id"]) for r in rows]  # fmt: skip
        text = summary_csv(table, f"batch {batch_id}")
        return Response(text, media_type="text/csv; charset=utf-8")
    return BatchSummary(batch_id=batch_id, items=[_item(r) for r in rows])

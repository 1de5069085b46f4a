"""``/v1/measurements``: measurements kept in the store, once per API key and bytes.

An upload is read in the worker pool when it arrives (a file that cannot be
read is refused then, naming the row and column), and kept as uploaded, with
how it was read, so that a fit made from it later reads the same.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Query, Request, Response, UploadFile

from service.body import is_json, json_body, json_body_openapi
from service.deps import FileReadingDep, LabelsFormDep, OwnerDep, PoolDep, SettingsDep, StoreDep
from service.errors import field_error, problem_responses
from service.formats import csv_text, negotiate_media
from service.routes._summary import SummaryRoute
from service.store import measurements as stored
from service.store_schemas import (
    MeasurementCreate,
    MeasurementList,
    MeasurementOut,
    labels_from_query,
)
from service.stored_fits import JSON_MEDIA_TYPE, arrays_content, summarize

__all__ = ["PATH", "file_media_type", "keep_measurement", "measurement_out", "router", "uploaded"]

PATH = "/measurements"
router = APIRouter(prefix=PATH, tags=["measurements"], route_class=SummaryRoute)

#: Most measurements a page lists.
MAX_PAGE = 500


def measurement_out(row: dict[str, Any], *, arrays: bool) -> MeasurementOut:
    """The resource of a stored row (its parsed arrays only if ``arrays``)."""
    summary = row["summary"]
    return MeasurementOut(
        id=row["id"], sha256=row["sha256"], location=f"/v1{PATH}/{row['id']}",
        created_at=row["created_at"], filename=row["filename"], media_type=row["media_type"],
        labels=row["labels"], reading=row["reading"], n_points=summary["n_points"],
        quantity=summary["quantity"], has_phase=summary["has_phase"], notes=summary["notes"],
        arrays=row["arrays"] if arrays else None,
    )  # fmt: skip


async def keep_measurement(
    store: StoreDep,
    pool: PoolDep,
    settings: SettingsDep,
    owner: str,
    *,
    content: bytes,
    media_type: str,
    filename: str | None,
    reading: dict[str, Any],
    labels: dict[str, str],
) -> tuple[dict[str, Any], bool]:
    """Read the bytes in the worker pool, then keep them (or find the owner's same bytes).

    Raises
    ------
    MeasurementError
        If they cannot be read as a measurement.
    """
    summary = await pool.run(summarize, content, media_type, reading, settings.max_points,
                             budget_s=settings.fit_time_budget_s)  # fmt: skip
    return await store.call(
        stored.add_measurement, owner, content=content, media_type=media_type, filename=filename,
        reading=reading, summary=summary, labels=labels,
    )  # fmt: skip


async def uploaded(file: UploadFile) -> tuple[bytes, str, str | None]:
    """The bytes, media type and name of an uploaded file."""
    return await file.read(), file_media_type(file.content_type), file.filename


def file_media_type(claimed: str | None) -> str:
    """The media type kept for an uploaded file: as the client said, unless it says JSON
    (the type of measurements given as arrays; an upload is read as CSV or UFF) or is
    too long or not printable ASCII."""
    if not claimed or is_json(claimed) or len(claimed) > 127 or not claimed.isprintable():
        return "application/octet-stream"
    return claimed if claimed.isascii() else "application/octet-stream"


_CREATED: dict[int | str, dict[str, Any]] = {
    201: {"description": "Kept: the new measurement.", "model": MeasurementOut},
    200: {
        "description": "These bytes were kept before by this key: that measurement.",
        "model": MeasurementOut,
    },
    **problem_responses(400, 413, 422, 503),
}


@router.post(
    "",
    status_code=201,
    response_model=MeasurementOut,
    responses=_CREATED,
    openapi_extra=json_body_openapi(MeasurementCreate),
)
async def create_measurement(
    request: Request,
    response: Response,
    owner: OwnerDep,
    store: StoreDep,
    pool: PoolDep,
    settings: SettingsDep,
    reading: FileReadingDep,
    form_labels: LabelsFormDep,
    file: Annotated[
        UploadFile | None,
        File(description="The measurement file: every format of /v1/identify/upload."),
    ] = None,
) -> MeasurementOut:
    """Keep a measurement: a file (multipart) or JSON arrays, with labels."""
    if file is not None:
        content, media_type, filename = await uploaded(file)
        given, tags = reading.as_dict(), form_labels
    elif is_json(request.headers.get("content-type")):
        body = await json_body(request, MeasurementCreate)
        content = arrays_content(body.measurement.model_dump(exclude_none=True))
        media_type, filename, given, tags = JSON_MEDIA_TYPE, None, {}, body.labels
    else:
        raise field_error(("file",), "send a multipart form with a file, or JSON arrays")
    row, created = await keep_measurement(
        store, pool, settings, owner, content=content, media_type=media_type,
        filename=filename, reading=given, labels=tags,
    )  # fmt: skip
    out = measurement_out(row, arrays=False)
    response.status_code = 201 if created else 200
    response.headers["Location"] = out.location
    return out


@router.get("", response_model=MeasurementList, responses=problem_responses(422))
async def list_measurements(
    request: Request,
    owner: OwnerDep,
    store: StoreDep,
    limit: Annotated[int, Query(ge=1, le=MAX_PAGE, description="Most items on the page.")] = 50,
    cursor: Annotated[str | None, Query(description="`next_cursor` of the page before.")] = None,
) -> MeasurementList:
    """List this key's measurements, newest first; filter by `label.KEY=VALUE` parameters."""
    tags = labels_from_query(request.query_params)
    page = await _page(store, owner, tags, limit, cursor)
    items = [measurement_out(r, arrays=False) for r in page.rows]
    return MeasurementList(items=items, next_cursor=page.next_cursor)


async def _page(
    store: StoreDep, owner: str, tags: dict[str, str], limit: int, cursor: str | None
) -> Any:
    try:
        return await store.call(
            stored.list_measurements, owner, labels=tags, limit=limit, cursor=cursor
        )
    except ValueError as exc:
        raise field_error(("query", "cursor"), str(exc)) from None


@router.get(
    "/{measurement_id}",
    response_model=MeasurementOut,
    responses={
        200: {"content": {"text/csv": {}, "application/octet-stream": {}}},
        **problem_responses(404, 406, 422),
    },
)
async def get_measurement(
    measurement_id: str, request: Request, owner: OwnerDep, store: StoreDep
) -> Any:
    """A measurement with its parsed arrays, or the file as uploaded (Accept: text/csv)."""
    row = await store.call(stored.get_measurement, owner, measurement_id, content=True)
    offered = ["application/json", row["media_type"], "text/csv"]
    chosen = negotiate_media(request.headers.get("accept"), list(dict.fromkeys(offered)))
    if chosen == "application/json" and row["media_type"] != JSON_MEDIA_TYPE:
        return measurement_out(row, arrays=True)
    if chosen == "text/csv" and row["media_type"] == JSON_MEDIA_TYPE:
        arrays = {k: v for k, v in row["arrays"].items() if v is not None}
        return Response(csv_text([f"measurement {row['id']}"], arrays), media_type="text/csv")
    if chosen == "application/json":
        return measurement_out(row, arrays=True)
    name = row["filename"] or f"{row['id']}"
    headers = {"Content-Disposition": f'attachment; filename="{_ascii(name)}"'}
    return Response(row["content"], media_type=row["media_type"], headers=headers)


def _ascii(name: str) -> str:
    return "".join(c if 32 <= ord(c) < 127 and c not in '"\\' else "_" for c in name)


@router.delete("/{measurement_id}", status_code=204, responses=problem_responses(404, 422))
async def delete_measurement(measurement_id: str, owner: OwnerDep, store: StoreDep) -> Response:
    """Remove a measurement (the fits made from it keep their results)."""
    await store.call(stored.delete_measurement, owner, measurement_id)
    return Response(status_code=204)

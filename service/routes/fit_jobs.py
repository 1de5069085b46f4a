"""``/v1/fits``: identifications run in the background, kept in the store.

``POST /v1/fits`` queues a fit (202, ``Location``); with ``Prefer: wait=N``
it answers 201 with the result when the fit is done within N seconds. The
replica's dispatcher (:mod:`service.dispatcher`) runs it in the worker pool.
"""

from __future__ import annotations

import asyncio
import re
from collections.abc import AsyncIterator, Mapping
from datetime import datetime
from typing import Annotated, Any

from fastapi import APIRouter, Depends, File, Form, Header, Query, Request, Response, UploadFile
from fastapi.responses import JSONResponse

from model import __version__
from service import fits, stored_fits
from service.body import is_json, json_body, json_body_openapi
from service.deps import (
    DispatcherDep,
    FileReadingDep,
    FitRepresentationDep,
    FitSetupFormDep,
    IdempotencyKeyHeader,
    LabelsFormDep,
    OwnerDep,
    PoolDep,
    SettingsDep,
    StoreDep,
)
from service.errors import NotAcceptableError, field_error, problem_responses
from service.formats import TRANSMISSIBILITY_REPRESENTATIONS, Representation, openapi_content
from service.option_schemas import SETUP_OPTIONS, FitSetup
from service.routes._summary import SummaryRoute
from service.routes.fit_events import fit_events
from service.routes.measurements import keep_measurement, uploaded
from service.store import fits as stored
from service.store.errors import NotFoundError, StateConflictError
from service.store.fits import FINAL_STATES
from service.store.measurements import get_measurement
from service.store_schemas import (
    FitCreate,
    FitList,
    FitOut,
    FitStatus,
    labels_from_query,
)
from service.stored_fits import JSON_MEDIA_TYPE, arrays_content, request_digest

__all__ = ["MAX_WAIT_S", "POST_RESPONSES", "WaitDep", "created", "fit_out", "router"]

PATH = "/fits"
router = APIRouter(prefix=PATH, tags=["fits"], route_class=SummaryRoute)

#: The longest ``Prefer: wait`` honoured [s].
MAX_WAIT_S = 300.0
_WAIT = re.compile(r"(?:^|[,;\s])wait\s*=\s*(\d+(?:\.\d+)?)", re.IGNORECASE)


def fit_out(row: Mapping[str, Any], *, result: bool = True) -> FitOut:
    """The resource of a stored fit (its result only if ``result``)."""
    keep = {k: row[k] for k in FitOut.model_fields if k in row and k not in ("result",)}
    kind = row["request"].get("kind", "identify")
    return FitOut(**keep, kind=kind, location=f"/v1{PATH}/{row['id']}",
                  result=row["result"] if result else None)  # fmt: skip


def _wait_s(prefer: str | None) -> float | None:
    """The ``wait`` preference of a ``Prefer`` header [s] (RFC 7240), capped."""
    found = _WAIT.search(prefer or "")
    return None if found is None else min(float(found.group(1)), MAX_WAIT_S)


async def _prefer_wait(
    owner: OwnerDep,
    dispatcher: DispatcherDep,
    prefer: Annotated[
        str | None,
        Header(
            description="wait=N: answer 201 with the result "
            f"if done within N s (at most {MAX_WAIT_S:g})."
        ),
    ] = None,
) -> AsyncIterator[float | None]:
    """The wait asked for [s], holding one of the key's watcher places while the request
    runs: past the key's share, a 429 before anything is stored."""
    wait_s = _wait_s(prefer)
    if wait_s is None:
        yield None
        return
    with dispatcher.watchers.held(owner):
        yield wait_s


#: ``Prefer: wait=N`` of a POST [s], or None.
WaitDep = Annotated[float | None, Depends(_prefer_wait)]


async def _settled(dispatcher: DispatcherDep, store: StoreDep, row: dict[str, Any],
                   wait_s: float) -> dict[str, Any]:  # fmt: skip
    """The fit once it is final, or as it is after ``wait_s``."""
    loop_time = asyncio.get_running_loop().time
    deadline = loop_time() + wait_s
    while row["status"] not in FINAL_STATES and (left := deadline - loop_time()) > 0:
        await dispatcher.changes.wait(row["id"], min(left, 0.5))
        row = await store.call(stored.get_fit, row["owner"], row["id"])
    return row


POST_RESPONSES: dict[int | str, dict[str, Any]] = {
    202: {"description": "Queued (or, under a known Idempotency-Key, the fit made before); "
          "Location names it.", "model": FitOut},
    201: {"description": "With Prefer: wait=N, done within N s: the fit with its result."},
    **problem_responses(400, 404, 413, 422, 429, 503),
}  # fmt: skip


@router.post(
    "",
    status_code=202,
    response_model=FitOut,
    responses=POST_RESPONSES,
    openapi_extra=json_body_openapi(FitCreate),
)
async def create_fit(
    request: Request,
    owner: OwnerDep,
    store: StoreDep,
    pool: PoolDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    reading: FileReadingDep,
    form_setup: FitSetupFormDep,
    form_labels: LabelsFormDep,
    file: Annotated[
        UploadFile | None, File(description="A measurement file, as for /v1/identify/upload.")
    ] = None,
    mass: Annotated[
        float | None,
        Form(gt=0, allow_inf_nan=False, description="With a file: body mass m [kg]; required."),
    ] = None,
    stiffness: Annotated[
        float | None,
        Form(gt=0, allow_inf_nan=False, description="With a file: stiffness k [N/m]; required."),
    ] = None,
    idempotency_key: IdempotencyKeyHeader = None,
    wait_s: WaitDep = None,
) -> Response:
    """Queue an identification: a stored measurement, JSON arrays or a file (multipart)."""
    setup: FitSetup
    if file is not None:
        if mass is None or stiffness is None:
            raise field_error(("mass" if mass is None else "stiffness",), "Field required")
        setup, tags = form_setup, form_labels
        content, media_type, filename = await uploaded(file)
        measurement, _ = await keep_measurement(
            store, pool, settings, owner, content=content, media_type=media_type,
            filename=filename, reading=reading.as_dict(), labels=tags,
        )  # fmt: skip
    elif is_json(request.headers.get("content-type")):
        body = await json_body(request, FitCreate)
        setup, mass, stiffness, tags = body, body.mass, body.stiffness, body.labels
        measurement = await _measurement_of(body, store, pool, settings, owner)
    else:
        raise field_error(("file",), "send JSON (measurement_id or measurement) or a file")
    forced = fits.fit_options(setup, time_budget_cap_s=settings.fit_time_budget_s)
    given = setup.model_dump(include={*SETUP_OPTIONS, "options"}, exclude_none=True)
    asked = {"mass": mass, "stiffness": stiffness, "measurement_id": measurement["id"], **given}
    digest = request_digest({**asked, "labels": tags})
    row, _ = await store.call(
        stored.create_fit, owner, request=asked, request_sha256=digest,
        options=forced.as_dict(), labels=tags, measurement_id=measurement["id"],
        version=__version__, idempotency_key=idempotency_key,
        max_queued=settings.max_queued_per_key,
    )  # fmt: skip
    dispatcher.wake()
    return await created(row, dispatcher, store, wait_s)


async def _measurement_of(setup: FitCreate, store: StoreDep, pool: PoolDep,
                          settings: SettingsDep, owner: str) -> dict[str, Any]:  # fmt: skip
    """The stored measurement a JSON request names, or the one it gives, kept."""
    if setup.measurement_id is not None:
        return await store.call(get_measurement, owner, setup.measurement_id)
    assert setup.measurement is not None
    content = arrays_content(setup.measurement.model_dump(exclude_none=True))
    row, _ = await keep_measurement(
        store, pool, settings, owner, content=content, media_type=JSON_MEDIA_TYPE,
        filename=None, reading={}, labels=setup.labels,
    )  # fmt: skip
    return row


async def created(row: dict[str, Any], dispatcher: DispatcherDep, store: StoreDep,
                  wait_s: float | None) -> Response:  # fmt: skip
    """The answer to a POST that queued ``row``: 202, or 201 with the result when it was
    waited for and is done."""
    headers = {"Location": f"/v1{PATH}/{row['id']}"}
    if wait_s is not None:
        row = await _settled(dispatcher, store, row, wait_s)
        headers["Preference-Applied"] = f"wait={wait_s:g}"
    status = 201 if wait_s is not None and row["status"] in FINAL_STATES else 202
    body = fit_out(row).model_dump(mode="json")
    return JSONResponse(body, status_code=status, headers=headers)


@router.get("", response_model=FitList, responses=problem_responses(422))
async def list_fits(
    request: Request,
    owner: OwnerDep,
    store: StoreDep,
    status: Annotated[list[FitStatus] | None, Query(description="Only these states.")] = None,
    created_after: Annotated[datetime | None, Query(description="Created at or after.")] = None,
    created_before: Annotated[datetime | None, Query(description="Created before.")] = None,
    limit: Annotated[int, Query(ge=1, le=500, description="Most items on the page.")] = 50,
    cursor: Annotated[str | None, Query(description="`next_cursor` of the page before.")] = None,
) -> FitList:
    """List this key's fits, newest first (without results); filter by `label.KEY=VALUE`."""
    tags = labels_from_query(request.query_params)
    try:
        page = await store.call(
            stored.list_fits, owner, status=status or (), labels=tags, created_after=created_after,
            created_before=created_before, limit=limit, cursor=cursor,
        )  # fmt: skip
    except ValueError as exc:
        raise field_error(("query", "cursor"), str(exc)) from None
    return FitList(items=[fit_out(r, result=False) for r in page.rows],
                   next_cursor=page.next_cursor)  # fmt: skip


_GET_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "The fit; or, once it has succeeded, its result as /v1/identify/upload "
        "gives it with the same Accept header or ?plot= (CSV, PNG, SVG, UFF 58), made from "
        "the stored result and its measurement.",
        "content": openapi_content(TRANSMISSIBILITY_REPRESENTATIONS),
    },
    **problem_responses(404, 406, 409, 422, 503),
}


@router.get("/{fit_id}", response_model=FitOut, responses=_GET_RESPONSES)
async def get_fit(
    fit_id: str,
    owner: OwnerDep,
    store: StoreDep,
    representation: FitRepresentationDep,
    pool: PoolDep,
    settings: SettingsDep,
) -> FitOut | Response:
    """A fit: its state, and its result when it has succeeded or its error when it failed."""
    row = await store.call(stored.get_fit, owner, fit_id)
    if representation is Representation.JSON:
        return fit_out(row)
    if row["request"].get("kind", "identify") != "identify":
        raise NotAcceptableError([Representation.JSON.value])
    if row["status"] != "succeeded":
        raise StateConflictError(
            f"fit {fit_id} is {row['status']}: only a succeeded fit has a result to give as "
            f"{representation.value}"
        )
    try:
        measurement = await store.call(
            get_measurement, owner, row["measurement_id"] or "", content=True
        )
    except NotFoundError:
        raise StateConflictError(
            f"the measurement of fit {fit_id} has been deleted: the fit is kept as JSON only"
        ) from None
    run = pool.run(
        stored_fits.present, measurement, row, representation, settings.max_points,
        budget_s=settings.fit_time_budget_s,
    )  # fmt: skip
    body, media_type = await run
    return Response(body, media_type=media_type)


@router.post("/{fit_id}/cancel", response_model=FitOut, responses=problem_responses(404, 409, 422))
async def cancel_fit(
    fit_id: str, owner: OwnerDep, store: StoreDep, dispatcher: DispatcherDep
) -> FitOut:
    """Cancel a queued or running fit (a running one is stopped, its result discarded)."""
    row = await store.call(stored.cancel_fit, owner, fit_id)
    dispatcher.changes.notify(fit_id)
    dispatcher.wake()  # its run here, if any, is stopped at the dispatcher's next pass
    return fit_out(row)


@router.delete("/{fit_id}", status_code=204, responses=problem_responses(404, 409, 422))
async def delete_fit(fit_id: str, owner: OwnerDep, store: StoreDep) -> Response:
    """Remove a finished fit."""
    await store.call(stored.delete_fit, owner, fit_id)
    return Response(status_code=204)


router.add_api_route(
    "/{fit_id}/events",
    fit_events,
    methods=["GET"],
    response_class=Response,
    responses={200: {"content": {"text/event-stream": {}}}, **problem_responses(404, 422)},
)

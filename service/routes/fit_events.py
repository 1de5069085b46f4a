"""``GET /v1/fits/{id}/events``: a stored fit's progress as Server-Sent Events.

One ``status`` event each time the fit's state, attempt or progress changes
(``{"id", "status", "attempts", "progress"}``), the first at once; after the
final one (succeeded, failed, cancelled) the stream ends. A comment line
every :data:`HEARTBEAT_S` keeps proxies from closing a quiet stream. The route
is under ``/v1``, so it needs the API key like every other: a browser reads
it with ``fetch`` (``EventSource`` cannot send the header).
"""

from __future__ import annotations

import asyncio
import json
import weakref
from collections.abc import AsyncIterator, Callable
from typing import Any

from fastapi import Request
from fastapi.responses import StreamingResponse

from service.deps import DispatcherDep, OwnerDep, StoreDep
from service.store.errors import NotFoundError
from service.store.fits import FINAL_STATES, get_fit

__all__ = ["HEARTBEAT_S", "MAX_STREAM_S", "fit_events"]

#: Seconds between keep-alive comments of a quiet stream.
HEARTBEAT_S = 15.0
#: The longest a stream stays open [s]; a client reconnects to follow a fit further.
MAX_STREAM_S = 3600.0
#: How often the store is read for changes made by another replica [s].
_POLL_S = 0.5


def _event(number: int, row: dict[str, Any]) -> str:
    data = {k: row[k] for k in ("id", "status", "attempts", "progress")}
    return f"id: {number}\nevent: status\ndata: {json.dumps(data)}\n\n"


async def _events(
    request: Request, row: dict[str, Any], store: StoreDep, dispatcher: DispatcherDep
) -> AsyncIterator[str]:
    loop = asyncio.get_running_loop()
    started = quiet_since = loop.time()
    number, last = 1, None
    while True:
        seen = (row["status"], row["attempts"], row["progress"])
        if seen != last:
            yield _event(number, row)
            number, last, quiet_since = number + 1, seen, loop.time()
        if row["status"] in FINAL_STATES or loop.time() - started > MAX_STREAM_S:
            return
        if loop.time() - quiet_since > HEARTBEAT_S:
            yield ": keep-alive\n\n"
            quiet_since = loop.time()
        if await request.is_disconnected():
            return
        await dispatcher.changes.wait(row["id"], _POLL_S)
        try:
            row = await store.call(get_fit, row["owner"], row["id"])
        except NotFoundError:  # deleted meanwhile (or purged): the stream ends
            return


async def fit_events(
    fit_id: str, request: Request, owner: OwnerDep, store: StoreDep, dispatcher: DispatcherDep
) -> StreamingResponse:
    """Follow a fit: its state and progress as Server-Sent Events, until it is final."""
    row = await store.call(get_fit, owner, fit_id)  # a 404 before the stream starts
    release = dispatcher.watchers.acquire(owner)  # a 429 past the key's share
    stream = _released(_events(request, row, store, dispatcher), release)
    # a stream never started (the client gone before its first byte) gives it back too
    weakref.finalize(stream, release)
    return StreamingResponse(
        stream,
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )


async def _released(events: AsyncIterator[str], release: Callable[[], None]) -> AsyncIterator[str]:
    """The events, giving back the stream's place among the key's watchers when they end,
    however they end (the fit final, the client gone, the server stopping)."""
    try:
        async for event in events:
            yield event
    finally:
        release()

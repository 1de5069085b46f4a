"""``airspring batch --url``: the batch sent to a running service, followed to its end."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import time
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from service.cli_batch import Entry

__all__ = ["run_there"]

#: How often the batch is asked how far it has come [s].
_POLL_S = 0.5


def _manifest(entries: list[Entry]) -> str:
    """A manifest giving each file its own mass, stiffness and labels."""
    keys = sorted({k for e in entries for k in e.labels})
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["file", "mass", "stiffness", *keys])
    for e in entries:
        writer.writerow(
            [e.name, repr(e.mass), repr(e.stiffness), *(e.labels.get(k, "") for k in keys)]
        )
    return out.getvalue()


def _idempotency_key(entries: list[Entry], options: dict[str, Any]) -> str:
    """The same key for the same files, values and options: a run sent again (after an
    interruption) follows the batch the first one made instead of making another."""
    digest = hashlib.sha256(json.dumps(options, sort_keys=True).encode())
    for e in entries:
        digest.update(json.dumps([e.name, e.sha256, e.mass, e.stiffness, e.labels],
                                 sort_keys=True).encode())  # fmt: skip
    return f"airspring-batch-{digest.hexdigest()}"


def _rows(table: bytes, entries: list[Entry], options: dict[str, Any]) -> dict[str, Any]:
    """The summary's rows by file name; a file whose fit was deleted on the service meanwhile
    is a failed row saying so."""
    from service.batch_summary import summary_row

    lines = (line for line in io.StringIO(table.decode()) if not line.startswith("#"))
    rows = {row["file"]: row for row in csv.DictReader(lines)}
    gone = {"detail": "its fit was deleted on the service before the batch ended"}
    for e in entries:
        if e.name not in rows:
            rows[e.name] = summary_row(e.name, "failed", sha256=e.sha256, options=options,
                                       result=None, error=gone)  # fmt: skip
    return rows


def run_there(
    url: str, key: str | None, entries: list[Entry], options: dict[str, Any]
) -> dict[str, dict[str, Any]]:
    """The summary rows of the entries, fitted by the service at ``url``, by file name."""
    import httpx
    from rich.progress import Progress

    from service.cli import _content, _headers

    files: list[tuple[str, tuple[str, bytes, str]]] = [
        ("file", (e.name, e.path.read_bytes(), "application/octet-stream")) for e in entries
    ]
    files.append(("manifest", ("manifest.csv", _manifest(entries).encode(), "text/csv")))
    base = url.rstrip("/")
    with httpx.Client(base_url=base, timeout=300.0) as client:
        headers = {**_headers("application/json", key),
                   "Idempotency-Key": _idempotency_key(entries, options)}  # fmt: skip
        answer = client.post("/v1/batches", files=files, data={"options": json.dumps(options)},
                             headers=headers)  # fmt: skip
        batch = json.loads(_content(answer))
        asking = _headers("application/json", key)
        with Progress(transient=True) as bar:
            task = bar.add_task("fitting", total=batch["total"])
            while batch["done"] < batch["total"]:
                time.sleep(_POLL_S)
                batch = json.loads(_content(client.get(batch["location"], headers=asking)))
                bar.update(task, completed=batch["done"])
        table = _content(client.get(batch["summary_location"], headers=_headers("text/csv", key)))
    return _rows(table, entries, options)

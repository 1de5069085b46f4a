"""``airspring batch --url``: the batch sent to a running service, followed to its end."""

from __future__ import annotations

import csv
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
        answer = client.post("/v1/batches", files=files, data={"options": json.dumps(options)},
                             headers=_headers("application/json", key))  # fmt: skip
        batch = json.loads(_content(answer))
        asking = _headers("application/json", key)
        with Progress(transient=True) as bar:
            task = bar.add_task("fitting", total=batch["total"])
            while batch["done"] < batch["total"]:
                time.sleep(_POLL_S)
                batch = json.loads(_content(client.get(batch["location"], headers=asking)))
                bar.update(task, completed=batch["done"])
        table = _content(client.get(batch["summary_location"], headers=_headers("text/csv", key)))
    lines = (line for line in io.StringIO(table.decode()) if not line.startswith("#"))
    return {row["file"]: row for row in csv.DictReader(lines)}

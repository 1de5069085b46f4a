"""``airspring batch``: many measurement files fitted here (a process pool) or by a service.

The files are given as paths or folders with a common ``--mass`` and
``--stiffness``, or by a manifest (``file, mass, stiffness`` and label
columns; paths relative to the manifest). The summary (one row a file, the
columns of :mod:`service.batch_summary`) is written to ``-o``; ``--resume``
reads it back and skips every file it holds a succeeded fit of with the same
bytes and options.
"""

from __future__ import annotations

import csv
import hashlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

__all__ = ["SAVE_EVERY_S", "Entry", "batch_command", "batch_entries"]

#: How often a local batch writes the summary of what it has done so far [s].
SAVE_EVERY_S = 2.0


@dataclass(frozen=True)
class Entry:
    """One file of a batch, with the mass [kg], stiffness [N/m] and labels of its fit."""

    path: Path
    name: str
    mass: float
    stiffness: float
    labels: dict[str, str]

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.path.read_bytes()).hexdigest()


def _files(paths: list[Path]) -> Iterator[Path]:
    for path in paths:
        if path.is_dir():
            yield from sorted(p for p in path.rglob("*") if p.is_file()
                              and not any(part.startswith(".") for part in p.parts))  # fmt: skip
        else:
            yield path


def batch_entries(
    paths: list[Path], manifest: Path | None, mass: float | None, stiffness: float | None
) -> list[Entry]:
    """The files of a batch: the manifest's rows, else every file of ``paths``.

    Raises
    ------
    model.MeasurementError
        A manifest row that cannot be used, a file that is not there, a file with
        no mass or stiffness.
    """
    from model import MeasurementError
    from service.batch_manifest import batch_manifest

    rows: list[tuple[Path, str, float | None, float | None, dict[str, str]]] = []
    if manifest is not None:
        for e in batch_manifest(manifest.read_text(encoding="utf-8-sig")):
            rows.append((manifest.parent / e.file, e.file, e.mass, e.stiffness, e.labels))
    else:
        rows = [(p, str(p), None, None, {}) for p in _files(paths)]
    out = []
    for path, name, m, k, tags in rows:
        if not path.is_file():
            raise MeasurementError(f"no file {path}")
        m, k = m if m is not None else mass, k if k is not None else stiffness
        if m is None or k is None:
            raise MeasurementError(f"no {'mass' if m is None else 'stiffness'} for {name}: give "
                                   "--mass/--stiffness or a manifest column")  # fmt: skip
        out.append(Entry(path, name, m, k, tags))
    if not out:
        raise MeasurementError("no files to fit: give files, folders or --manifest")
    return out


def _done_before(output: Path) -> dict[tuple[str, str], dict[str, str]]:
    """The succeeded rows of an earlier summary, by file digest and options digest."""
    if not output.is_file():
        return {}
    with output.open(newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {(r["sha256"], r["options_sha256"]): r for r in rows if r["status"] == "succeeded"}


def _fit_one(entry: Entry, options: dict[str, Any]) -> dict[str, Any]:
    """Run in a worker process: one file's summary row."""
    from fitting import FitOptions
    from model import AirspringError
    from service import fits
    from service.batch_summary import summary_row

    in_force = FitOptions(**options)
    try:
        done = fits.run(fits.FitJob(entry.path, entry.mass, entry.stiffness, in_force))
    except AirspringError as exc:
        return summary_row(entry.name, "failed", sha256=entry.sha256, options=in_force.as_dict(),
                           result=None, error={"detail": str(exc)})  # fmt: skip
    except Exception as exc:  # one file's failure is its row, never the batch's end
        detail = f"the fit failed unexpectedly: {type(exc).__name__}: {exc}"
        return summary_row(entry.name, "failed", sha256=entry.sha256, options=in_force.as_dict(),
                           result=None, error={"detail": detail})  # fmt: skip
    return summary_row(entry.name, "succeeded", sha256=entry.sha256, options=in_force.as_dict(),
                       result=dict(done.report), error=None)  # fmt: skip


def _run_here(
    todo: list[Entry], options: dict[str, Any], workers: int, save: Callable[[dict[str, Any]], None]
) -> dict[str, dict[str, Any]]:
    """Fit the entries in a process pool, with a progress bar on standard error; ``save``
    the rows done so far every :data:`SAVE_EVERY_S`, so that a run stopped half way can
    be resumed."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from rich.progress import Progress

    rows: dict[str, dict[str, Any]] = {}
    saved = time.monotonic()
    context = multiprocessing.get_context("forkserver")
    with (
        ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool,
        Progress(transient=True) as bar,
    ):
        task = bar.add_task("fitting", total=len(todo))
        futures = {pool.submit(_fit_one, e, options): e for e in todo}
        for future in as_completed(futures):
            rows[futures[future].name] = future.result()
            bar.advance(task)
            if time.monotonic() - saved > SAVE_EVERY_S:
                save(rows)
                saved = time.monotonic()
    return rows


def batch_command(
    paths: Annotated[
        list[Path] | None, typer.Argument(help="Measurement files or folders.", show_default=False)
    ] = None,
    mass: Annotated[
        float | None,
        typer.Option(
            help="Body mass m [kg] of every file (a manifest's column wins).",
            show_default=False,
        ),
    ] = None,
    stiffness: Annotated[
        float | None,
        typer.Option(help="Stiffness k [N/m], as --mass.", show_default=False),
    ] = None,
    manifest: Annotated[
        Path | None,
        typer.Option(
            help="CSV: file, mass, stiffness and label columns (paths relative to it).",
            show_default=False,
        ),
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="The summary CSV.")] = Path(
        "summary.csv"
    ),
    resume: Annotated[
        bool,
        typer.Option(help="Skip the files -o holds a succeeded fit of (same bytes, same options)."),
    ] = False,
    workers: Annotated[
        int | None, typer.Option(min=1, help="Processes (default: the CPUs).", show_default=False)
    ] = None,
    options_json: Annotated[
        str | None,
        typer.Option(
            "--options",
            help="How to fit: the JSON object of POST /v1/identify's options.",
            show_default=False,
        ),
    ] = None,
    url: Annotated[
        str | None,
        typer.Option(
            help="Send the batch to a running service instead of fitting here.", show_default=False
        ),
    ] = None,
    api_key: Annotated[
        str | None,
        typer.Option(envvar="AIRSPRING_API_KEY", help="API key for --url.", show_default=False),
    ] = None,
) -> None:
    """Fit many files (paths, folders or --manifest): a summary CSV, one row a file."""
    from service.batch_summary import options_digest, summary_csv
    from service.cli import reported
    from service.cli_batch_remote import run_there

    with reported():
        entries = batch_entries(paths or [], manifest, mass, stiffness)
        options = _options(options_json)
        before = _done_before(output) if resume else {}
        digest = options_digest(_in_force(options))
        kept = {e.name: before[(e.sha256, digest)] for e in entries if (e.sha256, digest) in before}
        todo = [e for e in entries if e.name not in kept]
        title = f"airspring batch of {len(entries)} files"

        def save(fresh: dict[str, dict[str, Any]]) -> None:
            rows = [kept.get(e.name) or fresh[e.name] for e in entries
                    if e.name in kept or e.name in fresh]  # fmt: skip
            output.write_text(summary_csv(rows, title))

        if url is None:
            count = workers or os.cpu_count() or 1
            fresh = _run_here(todo, options, count, save) if todo else {}
        else:
            fresh = run_there(url, api_key, todo, options) if todo else {}
        rows = [kept.get(e.name) or fresh[e.name] for e in entries]
        save(fresh)
    failed = sum(1 for r in rows if r["status"] != "succeeded")
    typer.echo(f"wrote {output}: {len(rows) - failed} succeeded, {failed} failed, "
               f"{len(kept)} kept from before", err=True)  # fmt: skip


def _options(text: str | None) -> dict[str, Any]:
    import json

    from model import OptionError

    if not text:
        return {}
    try:
        found = json.loads(text)
    except ValueError as exc:
        raise OptionError("options", f"must be a JSON object: {exc}") from None
    if not isinstance(found, dict):
        raise OptionError("options", "must be a JSON object")
    return found


def _in_force(options: dict[str, Any]) -> dict[str, Any]:
    from fitting import FitOptions

    return FitOptions(**options).as_dict()

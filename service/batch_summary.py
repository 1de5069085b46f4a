"""The summary of a batch, one row a file: the same columns from the service and the CLI.

``airspring batch --resume`` reads a summary back to skip the files it holds a
succeeded fit of (the same ``sha256`` of the file's bytes and ``options_sha256``
of the options in force), so both write :data:`SUMMARY_COLUMNS`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping
from typing import Any

import orjson

from service.formats import csv_text

__all__ = ["PARAMETERS", "SUMMARY_COLUMNS", "options_digest", "summary_csv", "summary_row"]

PARAMETERS = ("alpha", "beta1", "beta2", "xi1", "xi2")
SUMMARY_COLUMNS = (
    "file", "sha256", "options_sha256", "status", "fit_id",
    *(f"{p}{s}" for p in PARAMETERS for s in ("", "_ci95_low", "_ci95_high")),
    "rmse_db", "warnings", "error",
)  # fmt: skip


def options_digest(options: Mapping[str, Any]) -> str:
    """SHA-256 of the options in force (:meth:`fitting.FitOptions.as_dict`), canonical JSON."""
    return hashlib.sha256(orjson.dumps(dict(options), option=orjson.OPT_SORT_KEYS)).hexdigest()


def summary_row(
    file: str,
    status: str,
    *,
    sha256: str | None,
    options: Mapping[str, Any],
    result: Mapping[str, Any] | None,
    error: Mapping[str, Any] | None,
    fit_id: str = "",
) -> dict[str, Any]:
    """One file's row: the reported solution's five with their 95 % intervals, the RMS
    residual [dB], the number of warnings, or the error's detail."""
    row: dict[str, Any] = {"file": file, "sha256": sha256 or "",
                           "options_sha256": options_digest(options), "status": status,
                           "fit_id": fit_id, "error": (error or {}).get("detail", "")}  # fmt: skip
    parameters = (result or {}).get("parameters", {})
    for name in PARAMETERS:
        p = parameters.get(name)
        low, high = p["ci95"] if p else ("", "")
        row |= {name: p["value"] if p else "", f"{name}_ci95_low": low,
                f"{name}_ci95_high": high}  # fmt: skip
    row["rmse_db"] = result["statistics"]["rmse_db"] if result else ""
    row["warnings"] = len(result["warnings"]) if result else ""
    return row


def summary_csv(rows: Iterable[Mapping[str, Any]], title: str) -> str:
    """The rows as CSV under one ``#`` line."""
    listed = list(rows)
    columns = {c: ["" if r[c] is None else r[c] for r in listed] for c in SUMMARY_COLUMNS}
    return csv_text([title], columns)

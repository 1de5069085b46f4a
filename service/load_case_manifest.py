"""The manifest of a load campaign (``airspring fit-cases``), and the text report of its fit.

A manifest is CSV with a header row naming the columns ``file``, ``mass``,
``gauge_pressure_pa`` and ``label`` (in any order; ``label`` may be empty),
one row per load case; a ``file`` is a measurement CSV, its path relative to
the manifest. Every error names the manifest's line and column.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fitting import LoadCase, read_measurement
from fitting.reading import holds_time_records
from fitting.spectral import SpectralOptions
from model import MeasurementError

__all__ = [
    "COLUMNS",
    "ManifestRow",
    "manifest_rows",
    "manifest_table",
    "positive_cell",
    "read_manifest",
    "report_text",
    "request_body",
]

#: The columns of a manifest.
COLUMNS = ("file", "mass", "gauge_pressure_pa", "label")


@dataclass(frozen=True)
class ManifestRow:
    """One load case of a manifest: its line (1-based, the header is line 1) and cells."""

    line: int
    file: str
    mass: float
    gauge_pressure_pa: float
    label: str


def manifest_table(text: str, required: tuple[str, ...]) -> list[tuple[int, dict[str, str]]]:
    """The rows of a manifest's CSV text, each its line and cells by (lower-case) column.

    Blank rows are skipped.

    Raises
    ------
    MeasurementError
        Naming the line: text that is not CSV, no header, a column named twice, or
        one of ``required`` missing.
    """
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:  # a field beyond the csv module's limit, a NUL byte
        raise MeasurementError(f"the manifest is not CSV that can be read: {exc}") from None
    if not rows:
        raise MeasurementError(f"the manifest is empty: give a header {', '.join(required)}")
    header = [h.strip().lower() for h in rows[0]]
    repeated = sorted({h for h in header if h and header.count(h) > 1})
    if repeated:
        raise MeasurementError(f"the header names {', '.join(repeated)} twice", row=1)
    missing = [c for c in required if c not in header]
    if missing:
        raise MeasurementError(f"the header lacks {', '.join(missing)}", row=1)
    return [
        (line, dict(zip(header, (cell.strip() for cell in row), strict=False)))
        for line, row in enumerate(rows[1:], start=2)
        if any(cell.strip() for cell in row)
    ]


def positive_cell(text: str, line: int, column: str) -> float:
    """A manifest cell that must be a positive number.

    Raises
    ------
    MeasurementError
        Naming the line and column.
    """
    try:
        value = float(text)
    except ValueError:
        raise MeasurementError(f"{text!r} is not a number", row=line, column=column) from None
    if not (math.isfinite(value) and value > 0):
        raise MeasurementError(f"must be positive, got {text!r}", row=line, column=column)
    return value


def manifest_rows(text: str) -> list[ManifestRow]:
    """The rows of a manifest's CSV text (``file, mass, gauge_pressure_pa, label``).

    Raises
    ------
    MeasurementError
        Naming the line and the column: a header without a column, a repeated
        column, a mass or pressure that is not a positive number.
    """
    out = []
    for line, cells in manifest_table(text, COLUMNS[:3]):
        if not cells.get("file"):
            raise MeasurementError("no file named", row=line, column="file")
        mass = positive_cell(cells.get("mass", ""), line, "mass")
        pressure = positive_cell(cells.get("gauge_pressure_pa", ""), line, "gauge_pressure_pa")
        out.append(ManifestRow(line, cells["file"], mass, pressure, cells.get("label", "")))
    if not out:
        raise MeasurementError("the manifest lists no load case: give one row per case", row=2)
    return out


def read_manifest(path: Path, spectral: SpectralOptions | None = None) -> list[LoadCase]:
    """The load cases a manifest lists, their measurements read (paths relative to it;
    ``spectral`` for the files of time records).

    Raises
    ------
    MeasurementError
        Naming the manifest's line and column, or the measurement file's own error.
    """
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise MeasurementError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise MeasurementError(f"{path} is not UTF-8 text: save the manifest as UTF-8") from exc
    cases = []
    for row in manifest_rows(text):
        try:
            content = (path.parent / row.file).read_bytes()
        except OSError as exc:
            raise MeasurementError(f"{row.file}: cannot read it: {exc.strerror or exc}",
                                   row=row.line, column="file") from exc  # fmt: skip
        try:
            timed = spectral if holds_time_records(content) else None
            measurement = read_measurement(content, spectral=timed)
        except MeasurementError as exc:
            raise MeasurementError(f"{row.file}: {exc}", row=row.line, column="file") from exc
        cases.append(LoadCase(measurement, row.mass, row.gauge_pressure_pa, row.label))
    return cases


def request_body(cases: list[LoadCase]) -> dict[str, Any]:
    """The JSON body of ``POST /v1/identify/load-cases`` for these cases."""

    def arrays(case: LoadCase) -> dict[str, Any]:
        m = case.measurement
        out: dict[str, Any] = {
            "frequency_hz": m.frequency_hz.tolist(),
            "magnitude": m.magnitude.tolist(),
        }
        if m.phase_rad is not None:
            out["phase_rad"] = m.phase_rad.tolist()
        # the weights as read here (a coherence already turned into sigma with its averages)
        if m.sigma_log_magnitude is not None:
            out["sigma"] = m.sigma_log_magnitude.tolist()
        if m.sigma_phase is not None:
            out["sigma_phase"] = m.sigma_phase.tolist()
        return out

    def case_body(c: LoadCase) -> dict[str, Any]:
        return {
            "measurement": arrays(c),
            "mass": c.mass,
            "gauge_pressure_pa": c.gauge_pressure_pa,
            "label": c.label,
        }

    return {"cases": [case_body(c) for c in cases]}


def _interval(est: dict[str, Any]) -> str:
    if est.get("fixed"):
        return "(fixed)"
    low, high = est["ci95"]
    show = [("-" if v is None else f"{v:.4g}") for v in (low, high)]
    return f"[{show[0]}, {show[1]}]"


def report_text(result: dict[str, Any]) -> str:
    """The constants and each case's ``k``, with intervals, and the warnings, as a table."""
    lines = [result["message"], "", "constants"]
    lines += [
        f"  {name:30} {est['value']:<12.5g} {'' if est.get('fixed') else '95% '}{_interval(est)}"
        for name, est in result["constants"].items()
    ]
    lines += ["", "load cases"]
    for case in result["cases"]:
        k, name = case["stiffness"], case["label"] or "-"
        load = f"m {case['mass']:<8g} kg  p_g {case['gauge_pressure_pa']:<9g} Pa"
        lines.append(f"  {name:12} {load}  k {k['value']:<10.5g} N/m 95% {_interval(k)}")
        lines += [
            f"  {'':12} {own:30} {est['value']:<12.5g} 95% {_interval(est)}"
            for own, est in case.get("constants", {}).items()
        ]
    lines += ["", *(f"warning: {w}" for w in result["warnings"])]
    return "\n".join(lines).rstrip() + "\n"

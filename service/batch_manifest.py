"""The manifest of a batch (``POST /v1/batches``, ``airspring batch --manifest``).

CSV with a header naming ``file`` and, optionally, ``mass`` [kg] and
``stiffness`` [N/m]; every other column is a label (``specimen``, ``rig``,
any key), its cell the value (an empty cell: no label). One row per file; a
``file`` is its name as sent (or its path relative to the manifest, for the
CLI). Every error names the manifest's line and column.
"""

from __future__ import annotations

from dataclasses import dataclass

from model import MeasurementError
from service.load_case_manifest import manifest_table, positive_cell
from service.store_schemas import check_labels

__all__ = ["COLUMNS", "BatchEntry", "batch_manifest"]

#: The columns of a batch manifest that are not labels.
COLUMNS = ("file", "mass", "stiffness")


@dataclass(frozen=True)
class BatchEntry:
    """One file of a batch manifest: its line (the header is line 1) and its cells."""

    line: int
    file: str
    mass: float | None
    stiffness: float | None
    labels: dict[str, str]


def _optional(cells: dict[str, str], column: str, line: int) -> float | None:
    text = cells.get(column, "")
    return positive_cell(text, line, column) if text else None


def batch_manifest(text: str) -> list[BatchEntry]:
    """The entries of a batch manifest's CSV text.

    Raises
    ------
    MeasurementError
        Naming the line and column: no ``file`` column or cell, a file named twice,
        a mass or stiffness that is not a positive number, a label key or value
        that is not allowed.
    """
    out: list[BatchEntry] = []
    seen: dict[str, int] = {}
    for line, cells in manifest_table(text, ("file",)):
        name = cells.get("file", "")
        if not name:
            raise MeasurementError("no file named", row=line, column="file")
        if name in seen:
            raise MeasurementError(f"{name!r} is named on line {seen[name]} too", row=line,
                                   column="file")  # fmt: skip
        seen[name] = line
        tags = {k: v for k, v in cells.items() if k not in COLUMNS and k and v}
        try:
            check_labels(tags)
        except ValueError as exc:
            raise MeasurementError(str(exc), row=line) from None
        mass, stiffness = _optional(cells, "mass", line), _optional(cells, "stiffness", line)
        out.append(BatchEntry(line, name, mass, stiffness, tags))
    if not out:
        raise MeasurementError("the manifest lists no file: give one row per file", row=2)
    return out

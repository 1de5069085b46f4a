"""Internal: the checks of a measurement's arrays, each in one place.

:meth:`fitting.Measurement.from_arrays` builds a measurement through a
:class:`Points`; every reader (CSV, mapping of arrays) ends there, so each
rule on the values (positive frequencies and magnitudes, coherence in [0, 1],
distinct frequencies, the point cap) is checked once. An error names the field
and the point: its source row when the reader gave the rows, else its index
(the CSV reader turns a field into its column as written).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from model.errors import MeasurementError

FloatArray = npt.NDArray[np.float64]


def as_array(name: str, values: Any) -> FloatArray:
    """``values`` as a one-dimensional float array of finite numbers."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeasurementError(f"must be a list of numbers ({exc})", column=name) from exc
    if arr.ndim != 1:
        raise MeasurementError("must be a one-dimensional list of numbers", column=name)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise MeasurementError(
            f"value at index {bad[0]} is {float(arr[bad[0]])}; NaN and infinity are not allowed",
            column=name,
            index=int(bad[0]),
        )
    return arr


def check_point_count(
    n: int, max_points: int, *, row: int | None = None, column: str | None = "frequency_hz"
) -> None:
    """Refuse more than ``max_points`` points (``row``: the source line of the first too many;
    ``column`` the field named, None for a whole file)."""
    if n > max_points:
        raise MeasurementError(
            f"{n} points; at most {max_points} are accepted", row=row, column=column
        )


class Points:
    """The frequencies of a measurement being built, and where each point came from."""

    def __init__(
        self,
        frequency_hz: Any,
        rows: Any,
        max_points: int,
        shown: Callable[[str, int], str | None] | None = None,
    ) -> None:
        self.shown = shown
        self.f = as_array("frequency_hz", frequency_hz)
        self.n = self.f.size
        if self.n == 0:
            raise MeasurementError("no points", column="frequency_hz")
        self.rows = None if rows is None else np.asarray(rows, dtype=np.float64)
        check_point_count(self.n, max_points, row=self.row_of(max_points))
        self.refuse(self.f <= 0, "frequency_hz", "frequency must be positive", self.f)

    def row_of(self, i: int) -> int | None:
        """The source row of point ``i``, when the reader gave the rows."""
        return None if self.rows is None or i >= self.n else int(self.rows[i])

    def where(self, i: int) -> dict[str, Any]:
        """The location of point ``i``: its source row when known, else its index."""
        return {"index": i} if self.rows is None else {"row": self.row_of(i)}

    def at(self, i: int) -> str:
        """`` at index i`` for a message, when no source row says where."""
        return "" if self.rows is not None else f" at index {i}"

    def show(self, column: str, i: int, value: float, unit: str = "") -> str:
        """How the value of ``column`` at point ``i`` is quoted: as the source wrote it when
        the reader says (a CSV cell), else the number."""
        written = None if self.shown is None else self.shown(column, i)
        return written if written is not None else f"{value:g}{unit}"

    def refuse(self, bad: npt.NDArray[np.bool_], column: str, what: str, values: Any) -> None:
        """Raise for the first point where ``bad`` holds: ``what``, got the value."""
        found = np.flatnonzero(bad)
        if found.size:
            i = int(found[0])
            got = self.show(column, i, float(values[i]))
            raise MeasurementError(f"{what}, got {got}{self.at(i)}", column=column, **self.where(i))

    def values(self, name: str, given: Any) -> FloatArray | None:
        """One value per point (a scalar is repeated), or None when not given."""
        if given is None:
            return None
        if np.asarray(given, dtype=object).ndim == 0:
            return np.full(self.n, as_array(name, [given])[0])
        arr = as_array(name, given)
        if arr.size != self.n:
            raise MeasurementError(
                f"has {arr.size} values but frequency_hz has {self.n}", column=name
            )
        return arr


#: Added to the refusal of a magnitude column whose values look like decibels.
DB_HINT = (
    "; these look like dB: head the column `magnitude [dB]` (JSON: magnitude_db, CLI "
    "--columns magnitude_db=HEADER)"
)
#: A phase in radians beyond this many radians is likely in degrees (or a long delay).
PHASE_RAD_SUSPECT = 50.0


def looks_like_db(values: FloatArray) -> bool:
    """Whether a magnitude with values at or below zero reads as a transmissibility in dB:
    some negative, all between -200 and 60, and the median between -60 and 20."""
    finite = values[np.isfinite(values)]
    if finite.size == 0 or not -200.0 <= finite.min() < 0:
        return False
    return bool(finite.max() <= 60.0 and -60.0 <= np.median(finite) <= 20.0)


def phase_unit_note(phase_rad: FloatArray | None) -> list[str]:
    """A note when a phase given in radians (as given, before unwrapping) reaches hundreds:
    likely degrees. Not an error: an unwrapped phase or a delay can pass 2 pi legitimately."""
    if phase_rad is None or phase_rad.size == 0:
        return []
    reach = float(np.max(np.abs(phase_rad)))
    if reach <= PHASE_RAD_SUSPECT:
        return []
    return [
        f"the phase reaches {reach:.4g} rad ({reach / (2 * np.pi):.0f} turns): if it was "
        "given in degrees as radians, head the column `phase [deg]` (JSON: phase_deg); a long "
        "delay or an unwrapped phase can pass 2 pi legitimately"
    ]


def modulus_and_phase(
    points: Points,
    *,
    magnitude: Any,
    magnitude_db: Any,
    real: Any,
    imag: Any,
    phase_deg: Any,
    phase_rad: Any,
) -> tuple[FloatArray, FloatArray | None]:
    """``|H|`` [-] and the phase [rad] (None without one), from whichever form was given."""
    given = [k for k, v in (("magnitude", magnitude), ("magnitude_db", magnitude_db),
                            ("real", real)) if v is not None]  # fmt: skip
    if (real is None) != (imag is None):
        raise MeasurementError("real and imag must be given together", column="real/imag")
    if len(given) != 1:
        got = f" (got {', '.join(given)})" if given else ""
        raise MeasurementError(
            f"give exactly one of magnitude, magnitude_db, or real with imag{got}",
            column="magnitude",
        )
    if phase_deg is not None and phase_rad is not None:
        raise MeasurementError("give phase_deg or phase_rad, not both", column="phase")
    if real is not None:
        if phase_deg is not None or phase_rad is not None:
            raise MeasurementError(
                "real/imag already carry the phase; do not give a phase too", column="phase"
            )
        re, im = points.values("real", real), points.values("imag", imag)
        assert re is not None and im is not None
        mag, name = np.hypot(re, im), "real/imag"
        points.refuse(mag <= 0, name, "|H| must be positive", mag)
        return mag, np.arctan2(im, re)
    if magnitude_db is not None:
        mag, name = 10.0 ** (_given(points, "magnitude_db", magnitude_db) / 20.0), "magnitude_db"
    else:
        mag, name = _given(points, "magnitude", magnitude), "magnitude"
    hint = DB_HINT if name == "magnitude" and looks_like_db(mag) else ""
    points.refuse(mag <= 0, name, "|H| must be positive" + hint, mag)
    if phase_deg is not None:
        return mag, np.radians(_given(points, "phase_deg", phase_deg))
    return mag, points.values("phase_rad", phase_rad)


def stiffness_and_loss_angle(
    points: Points, *, dynamic: Any, storage: Any, loss_angle_deg: Any, real: Any, imag: Any
) -> tuple[FloatArray, FloatArray]:
    """``|K|`` [N/m] and the loss angle [rad] of a dynamic stiffness, from whichever form was
    given: modulus or storage stiffness with the loss angle, or real and imaginary parts."""
    forms = {"dynamic_stiffness_n_per_m": dynamic, "storage_stiffness_n_per_m": storage,
             "real": real}  # fmt: skip
    given = [k for k, v in forms.items() if v is not None]
    if len(given) != 1 or (real is None) != (imag is None):
        raise MeasurementError(
            "give exactly one of dynamic_stiffness_n_per_m or storage_stiffness_n_per_m (with "
            "loss_angle_deg), or real with imag [N/m]"
            + (f" (got {', '.join(given)})" if given else ""),
            column="dynamic_stiffness_n_per_m",
        )
    if real is not None:
        if loss_angle_deg is not None:
            raise MeasurementError(
                "real/imag already carry the loss angle", column="loss_angle_deg"
            )
        re, im = _given(points, "real", real), _given(points, "imag", imag)
        mag = np.hypot(re, im)
        points.refuse(mag <= 0, "real/imag", "|K| must be positive", mag)
        return mag, np.arctan2(im, re)
    if loss_angle_deg is None:
        raise MeasurementError(
            "a dynamic stiffness needs its loss angle (loss_angle_deg): the modulus alone does "
            "not give the transmissibility",
            column="loss_angle_deg",
        )
    delta = _given(points, "loss_angle_deg", loss_angle_deg)
    points.refuse(np.abs(delta) >= 90, "loss_angle_deg", "a loss angle lies within +-90 deg", delta)
    if dynamic is not None:
        mag = _given(points, "dynamic_stiffness_n_per_m", dynamic)
        points.refuse(mag <= 0, "dynamic_stiffness_n_per_m", "|K| must be positive", mag)
    else:
        storage_values = _given(points, "storage_stiffness_n_per_m", storage)
        points.refuse(storage_values <= 0, "storage_stiffness_n_per_m",
                      "the storage stiffness must be positive", storage_values)  # fmt: skip
        mag = storage_values / np.cos(np.radians(delta))
    return mag, np.radians(delta)


def _given(points: Points, name: str, values: Any) -> FloatArray:
    arr = points.values(name, values)
    assert arr is not None
    return arr


def increasing_order(points: Points, min_points: int) -> tuple[npt.NDArray[np.intp], list[str]]:
    """The order that sorts the frequencies, with a note when it moves points.

    Refuses a repeated frequency (naming both points) and fewer than ``min_points``.
    """
    f = points.f
    order = np.argsort(f, kind="stable")
    notes = []
    if np.any(order != np.arange(points.n)):
        notes.append("frequencies were not in increasing order; the points were sorted")
    dup = np.flatnonzero(np.diff(f[order]) == 0)
    if dup.size:
        first, second = int(order[dup[0]]), int(order[dup[0] + 1])
        also = f"index {first}" if points.rows is None else f"row {points.row_of(first)}"
        shown = points.show("frequency_hz", second, float(f[second]), " Hz")
        raise MeasurementError(
            f"duplicate frequency {shown}{points.at(second)}: {also} has it too",
            column="frequency_hz",
            **points.where(second),
        )
    if points.n < min_points:
        raise MeasurementError(
            f"{points.n} points; at least {min_points} are needed (twice the free parameters)",
            column="frequency_hz",
        )
    return order, notes


def unwrapped(phase: FloatArray | None) -> FloatArray | None:
    """The sorted phase unwrapped, its low-frequency end brought near 0 (H(0) = 1): an
    offset of 2 pi is no error."""
    if phase is None:
        return None
    phase = np.unwrap(phase)
    return np.asarray(phase - 2 * np.pi * np.round(phase[0] / (2 * np.pi)))

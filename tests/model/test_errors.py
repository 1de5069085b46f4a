"""The exception hierarchy: locations of a MeasurementError and pickling across processes."""

from __future__ import annotations

import pickle

import pytest

from model import MeasurementError
from model.errors import AirspringError, _rebuild_measurement_error


def test_measurement_error_has_no_index_unless_given() -> None:
    e = MeasurementError("bad cell", row=4, column="f [Hz]")
    assert e.index is None
    assert isinstance(e, AirspringError) and isinstance(e, ValueError)


def test_measurement_error_keeps_its_index_out_of_the_message() -> None:
    e = MeasurementError("|H| must be positive, got -0.5 at index 7", column="magnitude", index=7)
    assert (e.index, e.row, e.column) == (7, None, "magnitude")
    assert e.reason == "|H| must be positive, got -0.5 at index 7"
    assert str(e) == "column 'magnitude': |H| must be positive, got -0.5 at index 7"


def test_index_is_keyword_only() -> None:
    with pytest.raises(TypeError):
        MeasurementError("bad", None, None, 3)  # type: ignore[misc]


@pytest.mark.parametrize(
    "error",
    [
        MeasurementError("bad cell", row=4, column="f [Hz]"),
        MeasurementError("value at index 0 is nan", column="sigma", index=0),
        MeasurementError("duplicate frequency 2 Hz at index 12", column="frequency_hz", index=12),
        MeasurementError("no rows"),
    ],
    ids=["row-and-column", "index-0", "index-12", "nowhere"],
)
def test_measurement_error_survives_pickling(error: MeasurementError) -> None:
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is MeasurementError
    assert (copy.reason, copy.row, copy.column, copy.index) == (
        error.reason,
        error.row,
        error.column,
        error.index,
    )
    assert str(copy) == str(error)


def test_a_pickle_made_before_the_index_still_loads() -> None:
    # What __reduce__ gave before `index` existed: (message, row, column).
    e = _rebuild_measurement_error("bad cell", 4, "f [Hz]")
    assert (e.row, e.column, e.index, str(e)) == (
        4,
        "f [Hz]",
        None,
        "row 4, column 'f [Hz]': bad cell",
    )

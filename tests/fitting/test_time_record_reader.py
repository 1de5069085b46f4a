"""Time records as CSV: columns, units, and read_measurement turning them into H."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from fitting import read_measurement
from fitting.spectral import SpectralOptions
from fitting.time_record_reader import is_time_records, read_time_records
from model import SuspensionParameters, transmissibility
from model.errors import MeasurementError, OptionError
from model.time_response import body_response

NOMINAL = SuspensionParameters()


def _signals(seconds: float = 120.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(4)
    n = int(seconds * 3200)
    bogie = signal.sosfilt(signal.butter(8, 12.0, fs=3200.0, output="sos"),
                           rng.standard_normal(n)) * 1e-2  # fmt: skip
    body = body_response(NOMINAL, bogie, 3200.0)
    return bogie[::64], body[::64] + 1e-3 * np.std(body) * rng.standard_normal(n // 64)


def _csv(header: str, rows: list[list[float]], sep: str = ",", comma: bool = False) -> str:
    def cell(v: float) -> str:
        text = f"{v:.8g}"
        return text.replace(".", ",") if comma else text

    return "\n".join([header, *(sep.join(cell(v) for v in row) for row in rows)]) + "\n"


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bogie, body = _signals()
    t = np.arange(bogie.size) / 50.0
    path = tmp_path_factory.mktemp("records") / "rig.csv"
    rows = [[a, 1e3 * b, 1e3 * c] for a, b, c in zip(t, bogie, body, strict=True)]
    path.write_text("# exported by the rig\n" + _csv("Time [s],Bogie [mm],Body [mm]", rows))
    return path


def test_a_file_of_time_records_is_read_as_its_transmissibility(records: Path) -> None:
    assert is_time_records(records) and not is_time_records(Path("examples/measurement.csv"))
    m = read_measurement(records)
    assert m.notes[0] == "time records of displacement (6000 samples) read"
    error = np.log(transmissibility(NOMINAL, m.frequency_hz) / m.complex_values)
    inside = np.abs(error.real) <= 1.96 * m.sigma_log_magnitude
    assert inside.mean() > 0.85
    # 6000 samples in 22 segments of 512 overlapping by half: 20.9 effective averages
    assert m.averages is not None and m.averages[0] == pytest.approx(20.89, abs=0.01)


def test_units_of_one_quantity_are_converted_and_a_decimal_comma_is_read() -> None:
    rows = [[0.001 * k, 2.0 * k] for k in range(20)]
    text = _csv("input [m/s^2];output [g]", rows, sep=";", comma=True)
    read = read_time_records(text)
    assert read.time_s is None and read.quantity == "acceleration"
    np.testing.assert_allclose(read.body, 9.80665 * np.array([r[1] for r in rows]))


@pytest.mark.parametrize(
    ("header", "words", "column"),
    [
        ("time [s],bogie [mm],body [m/s^2]", "same quantity", "body [m/s^2]"),
        ("time [s],bogie [furlong],body", "unknown unit 'furlong'", "bogie [furlong]"),
        ("time [h],bogie,body", "unknown time unit 'h'", "time [h]"),
    ],
)
def test_a_header_that_does_not_make_sense_is_named(header: str, words: str, column: str) -> None:
    with pytest.raises(MeasurementError, match=words) as caught:
        read_time_records(_csv(header, [[0.0, 1.0, 2.0], [0.1, 1.0, 2.0]]))
    assert caught.value.column == column and caught.value.row == 1


def test_a_bad_cell_is_named_by_row_and_column() -> None:
    text = "time,bogie,body\n0,1,2\n0.1,x,2\n"
    with pytest.raises(MeasurementError) as caught:
        read_time_records(text)
    assert (caught.value.row, caught.value.column) == (3, "bogie")


def test_the_sample_rate_is_needed_without_a_time_column_and_refused_with_one(
    records: Path, tmp_path: Path
) -> None:
    bogie, body = _signals(60.0)
    bare = tmp_path / "bare.csv"
    bare.write_text(_csv("bogie,body", [[a, b] for a, b in zip(bogie, body, strict=True)]))
    with pytest.raises(MeasurementError, match="give the sample rate"):
        read_measurement(bare)
    m = read_measurement(bare, spectral=SpectralOptions(sample_rate_hz=50.0, segment_s=10.0))
    assert m.frequency_hz[0] == pytest.approx(0.4)  # the fourth bin of 0.1 Hz
    with pytest.raises(OptionError, match="has a time column"):
        read_measurement(records, spectral=SpectralOptions(sample_rate_hz=50.0))
    with pytest.raises(OptionError, match="time records give their own averages"):
        read_measurement(records, averages=16)
    half = tmp_path / "half.csv"
    half.write_text("time,bogie\n0,1\n0.1,2\n")
    with pytest.raises(MeasurementError, match="lacks a body column"):
        read_measurement(half)
    with pytest.raises(OptionError, match="is for time records") as caught:
        read_measurement(Path("examples/measurement.csv"), spectral=SpectralOptions(overlap=0.25))
    assert caught.value.field == "overlap"

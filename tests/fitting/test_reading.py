"""One entry point for a measurement: files, CSV text and bytes, arrays."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fitting.measurement import Measurement
from fitting.reading import MAPPING_KEYS, read_measurement
from model import MeasurementError, SuspensionParameters, transmissibility

F = np.geomspace(0.3, 20.0, 24)
H = transmissibility(SuspensionParameters(), F)
MAG = np.abs(H)
PHASE_DEG = np.degrees(np.angle(H))
N = F.size


def csv_text(newline: str = "\n") -> str:
    rows = ["f [Hz],|H|,Phase (deg)"]
    rows += [f"{F[i]:.15g},{MAG[i]:.15g},{PHASE_DEG[i]:.15g}" for i in range(N)]
    return newline.join(rows) + newline


def assert_points(m: Measurement, *, phase: bool = True) -> None:
    np.testing.assert_allclose(m.frequency_hz, F, rtol=1e-12)
    np.testing.assert_allclose(m.magnitude, MAG, rtol=1e-12)
    if phase:
        assert m.phase_rad is not None
        np.testing.assert_allclose(m.phase_rad, np.angle(H), rtol=0, atol=1e-12)
    else:
        assert m.phase_rad is None


def error(source: Any, **kwargs: Any) -> MeasurementError:
    with pytest.raises(MeasurementError) as info:
        read_measurement(source, **kwargs)
    return info.value


def test_measurement_is_returned_as_is() -> None:
    m = Measurement.from_arrays(F, magnitude=MAG)
    assert read_measurement(m) is m


def test_path(tmp_path: Path) -> None:
    path = tmp_path / "sweep.csv"
    path.write_text(csv_text("\r\n"), encoding="utf-8")
    m = read_measurement(path)
    assert_points(m)
    assert m.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


def test_str_without_line_break_is_a_path(tmp_path: Path) -> None:
    path = tmp_path / "sweep.csv"
    path.write_text(csv_text(), encoding="utf-8")
    assert_points(read_measurement(str(path)))


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_str_with_line_break_is_csv_text(newline: str) -> None:
    assert_points(read_measurement(csv_text(newline)))


def test_bytes_are_csv_content() -> None:
    raw = b"\xef\xbb\xbf" + csv_text("\r\n").encode()
    m = read_measurement(raw)
    assert_points(m)
    assert m.sha256 == hashlib.sha256(raw).hexdigest()


@pytest.mark.parametrize("kind", [Path, str])
def test_missing_file(tmp_path: Path, kind: type) -> None:
    path = tmp_path / "absent.csv"
    exc = error(kind(path))
    assert str(exc) == f"file not found: {path}"


def test_empty_str_is_an_error() -> None:
    assert "empty" in str(error("  "))


def test_columns_are_passed_on_to_the_csv_reader() -> None:
    text = csv_text().replace("f [Hz],|H|,Phase (deg)", "a,b,c")
    m = read_measurement(text, columns={"frequency_hz": "a", "magnitude": "b"})
    assert_points(m, phase=False)


def test_averages_are_passed_on_to_the_csv_reader() -> None:
    rows = ["f [Hz],|H|,coherence"] + [f"{F[i]:.15g},{MAG[i]:.15g},0.9" for i in range(N)]
    m = read_measurement("\n".join(rows), averages=4)
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, np.sqrt(0.1 / (2 * 4 * 0.9)))


def test_min_points_is_passed_on_to_the_csv_reader() -> None:
    assert "at least 30" in str(error(csv_text(), min_points=30))
    assert read_measurement(csv_text(), min_points=24).n_points == 24


def test_mapping_with_magnitude_and_phase_deg() -> None:
    m = read_measurement(
        {"frequency_hz": F.tolist(), "magnitude": MAG.tolist(), "phase_deg": PHASE_DEG.tolist()}
    )
    assert_points(m)


def test_mapping_with_magnitude_db_and_phase_rad() -> None:
    m = read_measurement(
        {"frequency_hz": F, "magnitude_db": 20 * np.log10(MAG), "phase_rad": np.angle(H)}
    )
    assert_points(m)


def test_mapping_with_real_and_imag() -> None:
    assert_points(read_measurement({"frequency_hz": F, "real": H.real, "imag": H.imag}))


def test_mapping_with_coherence_and_averages() -> None:
    m = read_measurement(
        {"frequency_hz": F, "magnitude": MAG, "coherence": [0.95] * N, "averages": 8}
    )
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, np.sqrt(0.05 / (2 * 8 * 0.95)))


def test_mapping_with_averages_argument() -> None:
    m = read_measurement({"frequency_hz": F, "magnitude": MAG, "coherence": 0.95}, averages=2)
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, np.sqrt(0.05 / (2 * 2 * 0.95)))


def test_mapping_and_argument_both_giving_averages_is_an_error() -> None:
    exc = error({"frequency_hz": F, "magnitude": MAG, "coherence": 0.95, "averages": 8}, averages=2)
    assert exc.column == "averages"


def test_mapping_with_sigma_and_sigma_phase() -> None:
    m = read_measurement(
        {
            "frequency_hz": F,
            "magnitude": MAG,
            "phase_deg": PHASE_DEG,
            "sigma": 0.02,
            "sigma_phase": 0.05,
        }
    )
    assert m.sigma_log_magnitude is not None and m.sigma_phase is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, 0.02)
    np.testing.assert_allclose(m.sigma_phase, 0.05)


def test_mapping_keys() -> None:
    assert set(MAPPING_KEYS) == {
        "frequency_hz",
        "magnitude",
        "magnitude_db",
        "real",
        "imag",
        "phase_deg",
        "phase_rad",
        "coherence",
        "averages",
        "sigma",
        "sigma_phase",
        "quantity",
        "dynamic_stiffness_n_per_m",
        "storage_stiffness_n_per_m",
        "loss_angle_deg",
    }


def test_a_mapping_of_a_dynamic_stiffness_is_told_by_its_quantity_or_fields() -> None:
    k = 1e6 * (1.0 + 0.1j) * np.ones(len(F))
    by_parts = read_measurement(
        {"frequency_hz": F, "real": k.real, "imag": k.imag, "quantity": "dynamic_stiffness"}
    )
    by_fields = read_measurement(
        {"frequency_hz": F, "dynamic_stiffness_n_per_m": np.abs(k),
         "loss_angle_deg": np.degrees(np.angle(k))}
    )  # fmt: skip
    for m in (by_parts, by_fields):
        assert m.quantity == "dynamic_stiffness"
        np.testing.assert_allclose(m.complex_values, k)
    assert error({"frequency_hz": F, "magnitude": MAG, "quantity": "dynamic_stiffness"}).column == (
        "magnitude"
    )
    assert error({"frequency_hz": F, "quantity": "force", "magnitude": MAG}).column == "quantity"


@pytest.mark.parametrize("key", ["freq", "phase", "rows", "sha256", "min_points"])
def test_mapping_with_an_unknown_key_names_it(key: str) -> None:
    exc = error({"frequency_hz": F, "magnitude": MAG, key: 1})
    assert exc.column == key
    assert repr(key) in str(exc) and "frequency_hz" in str(exc)


def test_mapping_without_frequency() -> None:
    exc = error({"magnitude": MAG})
    assert exc.column == "frequency_hz"
    assert "required" in str(exc)


def test_mapping_errors_come_from_the_validation() -> None:
    exc = error({"frequency_hz": F, "magnitude": np.r_[MAG[:-1], -1.0]})
    assert exc.column == "magnitude"
    assert "positive" in str(exc)
    assert "at least 30" in str(error({"frequency_hz": F, "magnitude": MAG}, min_points=30))


def test_columns_with_a_mapping_is_an_error() -> None:
    exc = error({"frequency_hz": F, "magnitude": MAG}, columns={"frequency_hz": "0"})
    assert "CSV only" in str(exc)


@pytest.mark.parametrize("source", [None, 3.5, [1.0, 2.0], ("a", "b"), bytearray(b"f,|H|\n")])
def test_other_sources_are_refused(source: object) -> None:
    exc = error(source)
    assert type(source).__name__ in str(exc)


def test_a_time_record_error_names_the_file_line_of_the_sample(tmp_path: Path) -> None:
    t = np.arange(2000) / 50.0
    t[700] = t[699]  # a repeated time stamp: line 702 (the header is line 1)
    lines = ["# a comment line", "time [s],bogie [m],body [m]"]
    lines += [f"{a:.6f},{np.sin(a):.9g},{np.cos(a):.9g}" for a in t]
    path = tmp_path / "records.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MeasurementError) as err:
        read_measurement(path)
    assert err.value.row == 703 and err.value.column == "time [s]"
    assert str(err.value).startswith("row 703, column 'time [s]': the samples are not evenly")

"""Reading measured transmissibility from CSV as rigs and spreadsheets write it."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from fitting.csv_reader import ROLES, read_csv
from fitting.measurement import DEFAULT_AVERAGES, Measurement
from model import MeasurementError, SuspensionParameters, transmissibility

F = np.geomspace(0.3, 20.0, 24)
H = transmissibility(SuspensionParameters(), F)
MAG = np.abs(H)
DB = 20.0 * np.log10(MAG)
PHASE_RAD = np.angle(H)
PHASE_DEG = np.degrees(PHASE_RAD)
N = F.size

Column = npt.ArrayLike


def number(value: float, decimal_comma: bool = False) -> str:
    text = f"{value:.15g}"
    return text.replace(".", ",") if decimal_comma else text


def lines(
    header: Sequence[str] | None,
    columns: Sequence[Column],
    *,
    delimiter: str = ",",
    decimal_comma: bool = False,
    row_end: str = "",
) -> list[str]:
    """Header line (if any) and one line per point, without line ends."""
    arrays = [np.broadcast_to(np.asarray(c, dtype=np.float64), (N,)) for c in columns]
    out = [] if header is None else [delimiter.join(header)]
    for i in range(N):
        out.append(delimiter.join(number(a[i], decimal_comma) for a in arrays) + row_end)
    return out


def text(
    header: Sequence[str] | None, columns: Sequence[Column], *, newline: str = "\n", **kwargs: Any
) -> str:
    """The file as text, each line ended by ``newline``."""
    return newline.join(lines(header, columns, **kwargs)) + newline


def basic() -> list[str]:
    """A good file: header on line 1, points on lines 2 to 25."""
    return lines(["f [Hz]", "|H|", "Phase (deg)"], [F, MAG, PHASE_DEG])


def with_cell(rows: list[str], line: int, index: int, value: str, delimiter: str = ",") -> str:
    """The file with cell ``index`` of the 1-based ``line`` replaced."""
    rows = list(rows)
    cells = rows[line - 1].split(delimiter)
    cells[index] = value
    rows[line - 1] = delimiter.join(cells)
    return "\n".join(rows) + "\n"


def error(source: str | bytes | Path, **kwargs: Any) -> MeasurementError:
    with pytest.raises(MeasurementError) as info:
        read_csv(source, **kwargs)
    return info.value


def assert_points(m: Measurement, *, phase: bool = True) -> None:
    np.testing.assert_allclose(m.frequency_hz, F, rtol=1e-12)
    np.testing.assert_allclose(m.magnitude, MAG, rtol=1e-12)
    if phase:
        assert m.phase_rad is not None
        np.testing.assert_allclose(m.phase_rad, PHASE_RAD, rtol=0, atol=1e-12)
    else:
        assert m.phase_rad is None


def assert_where(exc: MeasurementError, row: int | None, column: str | None) -> None:
    assert exc.row == row
    assert exc.column == column
    where = ", ".join(
        ([f"row {row}"] if row is not None else [])
        + ([f"column {column!r}"] if column is not None else [])
    )
    if where:
        assert str(exc).startswith(where + ": ")
    else:
        assert str(exc) == exc.reason


# --- header names ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("header", "scale"),
    [
        ("Frequency (Hz)", 1.0),
        ("f [Hz]", 1.0),
        ("freq_hz", 1.0),
        ("freq", 1.0),
        ("frequency", 1.0),
        ("f", 1.0),
        ("FREQUENCY [HZ]", 1.0),
        ("Freq Hz", 1.0),
        ("f / Hz", 1.0),
        ("Frequency (kHz)", 1e-3),
        ("freq_khz", 1e-3),
    ],
)
def test_frequency_header_variants(header: str, scale: float) -> None:
    m = read_csv(text([header, "|H|", "Phase (deg)"], [F * scale, MAG, PHASE_DEG]))
    assert_points(m)


def test_khz_is_noted() -> None:
    m = read_csv(text(["f [kHz]", "|H|"], [F / 1000, MAG]))
    assert any("'f [kHz]'" in note and "Hz" in note for note in m.notes)


@pytest.mark.parametrize(
    "header", ["omega (rad/s)", "w [rad/s]", "omega_rad_s", "Omega", "ω", "f [rad/s]"]
)
def test_angular_frequency_is_converted_to_hz(header: str) -> None:
    m = read_csv(text([header, "|H|", "Phase (deg)"], [2 * np.pi * F, MAG, PHASE_DEG]))
    assert_points(m)
    assert any("2 pi" in note for note in m.notes)


@pytest.mark.parametrize(
    "header",
    [
        "Magnitude",
        "|H|",
        "mag",
        "Transmissibility [-]",
        "H",
        "amplitude",
        "gain",
        "abs(H)",
        "Magnitude (-)",
        "MAGNITUDE",
    ],
)
def test_linear_magnitude_header_variants(header: str) -> None:
    assert_points(read_csv(text(["f [Hz]", header], [F, MAG])), phase=False)


@pytest.mark.parametrize("header", ["Magnitude (dB)", "mag_db", "|H| [dB]", "Gain dB", "H / dB"])
def test_magnitude_in_db_is_20_log10(header: str) -> None:
    assert_points(read_csv(text(["f [Hz]", header], [F, DB])), phase=False)


@pytest.mark.parametrize(
    ("header", "values"),
    [
        ("Phase (deg)", PHASE_DEG),
        ("phase [rad]", PHASE_RAD),
        ("phase_deg", PHASE_DEG),
        ("phase_rad", PHASE_RAD),
        ("Phase [°]", PHASE_DEG),
        ("Phase (degrees)", PHASE_DEG),
        ("arg(H) [rad]", PHASE_RAD),
    ],
)
def test_phase_header_variants(header: str, values: npt.NDArray[np.float64]) -> None:
    assert_points(read_csv(text(["f [Hz]", "|H|", header], [F, MAG, values])))


def test_phase_written_past_180_deg_is_unwrapped() -> None:
    wrapped = np.where(F > 5.0, PHASE_DEG + 360.0, PHASE_DEG)
    m = read_csv(text(["f [Hz]", "|H|", "Phase (deg)"], [F, MAG, wrapped]))
    assert_points(m)


@pytest.mark.parametrize(
    ("re", "im"), [("Re", "Im"), ("real", "imag"), ("Re(H)", "Im(H)"), ("RE (H)", "Im(H) [-]")]
)
def test_real_and_imaginary_part(re: str, im: str) -> None:
    assert_points(read_csv(text(["f [Hz]", re, im], [F, H.real, H.imag])))


@pytest.mark.parametrize("header", ["Coherence", "coh", "gamma2", "γ²", "Coherence [-]"])
def test_coherence_header_variants(header: str) -> None:
    coh = np.linspace(0.9, 0.999, N)
    m = read_csv(text(["f [Hz]", "|H|", "Phase (deg)", header], [F, MAG, PHASE_DEG, coh]))
    assert_points(m)
    assert m.coherence is not None
    np.testing.assert_allclose(m.coherence, coh)
    expected = np.sqrt((1 - coh) / (2 * DEFAULT_AVERAGES * coh))
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, expected)
    assert any(f"{DEFAULT_AVERAGES} assumed" in note for note in m.notes)


def test_averages_column_sets_the_weights() -> None:
    m = read_csv(
        text(["f [Hz]", "|H|", "coherence", "Averages"], [F, MAG, 0.98, 64]),
    )
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, math.sqrt(0.02 / (2 * 64 * 0.98)))
    assert not any("assumed" in note for note in m.notes)


def test_averages_argument_sets_the_weights() -> None:
    m = read_csv(text(["f [Hz]", "|H|", "coherence"], [F, MAG, 0.98]), averages=4)
    assert m.sigma_log_magnitude is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, math.sqrt(0.02 / (2 * 4 * 0.98)))


def test_averages_as_column_and_argument_is_an_error() -> None:
    exc = error(text(["f [Hz]", "|H|", "coh", "navg"], [F, MAG, 0.98, 8]), averages=4)
    assert_where(exc, None, "navg")
    assert "both" in str(exc)


def test_sigma_column_gives_magnitude_and_phase_weights() -> None:
    m = read_csv(text(["f [Hz]", "|H|", "Phase (deg)", "sigma"], [F, MAG, PHASE_DEG, 0.02]))
    assert m.sigma_log_magnitude is not None and m.sigma_phase is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, 0.02)
    np.testing.assert_allclose(m.sigma_phase, 0.02)


@pytest.mark.parametrize(
    ("header", "value", "expected"),
    [
        ("sigma_phase", 0.03, 0.03),
        ("sigma_phase (rad)", 0.03, 0.03),
        ("sigma_phase (deg)", 2.0, math.radians(2.0)),
        ("Sigma Phase [deg]", 2.0, math.radians(2.0)),
    ],
)
def test_sigma_phase_in_rad_or_deg(header: str, value: float, expected: float) -> None:
    m = read_csv(
        text(["f [Hz]", "|H|", "Phase (deg)", "sigma", header], [F, MAG, PHASE_DEG, 0.01, value])
    )
    assert m.sigma_phase is not None
    np.testing.assert_allclose(m.sigma_phase, expected)


def test_units_row_below_the_header() -> None:
    rows = lines(["Frequency", "Magnitude", "Phase"], [F, DB, PHASE_RAD])
    rows.insert(1, "Hz,dB,rad")
    m = read_csv("\n".join(rows))
    assert_points(m)
    np.testing.assert_array_equal(m.source_rows, np.arange(3, N + 3))
    assert any("units" in note and "line 2" in note for note in m.notes)


def test_bracketed_units_row_with_an_empty_cell() -> None:
    rows = lines(["Frequency", "Magnitude", "Phase"], [F, MAG, PHASE_DEG], delimiter=";")
    rows.insert(1, "[Hz];;[deg]")
    assert_points(read_csv("\n".join(rows)))


def test_units_row_disagreeing_with_the_header_is_an_error() -> None:
    rows = lines(["f [Hz]", "|H|"], [F, MAG])
    rows.insert(1, "kHz,-")
    assert_where(error("\n".join(rows)), 1, "f [Hz]")


def test_other_columns_are_not_read_and_noted() -> None:
    temperature = np.full(N, 21.5)
    m = read_csv(
        text(["Index", "f [Hz]", "Temperature (°C)", "|H|"], [np.arange(N), F, temperature, MAG])
    )
    assert_points(m, phase=False)
    assert any("'Index'" in n and "'Temperature (°C)'" in n for n in m.notes)


def test_unnamed_column_is_not_read() -> None:
    rows = lines(["f [Hz]", "", "|H|"], [F, -1.0, MAG])
    assert_points(read_csv("\n".join(rows)), phase=False)


# --- delimiters, numbers, file structure --------------------------------------------------------


@pytest.mark.parametrize("delimiter", [",", ";", "\t"])
def test_delimiters(delimiter: str) -> None:
    source = text(
        ["Frequency (Hz)", "|H| [dB]", "Phase (deg)"], [F, DB, PHASE_DEG], delimiter=delimiter
    )
    assert_points(read_csv(source))


def test_space_aligned_columns_with_units_after_a_space() -> None:
    rows = [f"{'Frequency (Hz)':>20}  {'|H| [dB]':>20}  {'Phase (deg)':>20}"]
    rows += [f"{F[i]:>20.15g}  {DB[i]:>20.15g}  {PHASE_DEG[i]:>20.15g}" for i in range(N)]
    assert_points(read_csv("\n".join(rows)))


def test_quoted_names_in_a_space_separated_file() -> None:
    rows = ['"Frequency (Hz)" "|H| [dB]"  "Phase (deg)"']
    rows += [f"{F[i]:.15g} {DB[i]:.15g} {PHASE_DEG[i]:.15g}" for i in range(N)]
    assert_points(read_csv("\n".join(rows)))


@pytest.mark.parametrize("delimiter", [", ", " ; ", "\t "])
def test_spaces_around_cells(delimiter: str) -> None:
    source = text(["f [Hz]", "|H|", "Phase (deg)"], [F, MAG, PHASE_DEG], delimiter=delimiter)
    assert_points(read_csv(source))


def test_tab_and_spaces_mixed_in_a_whitespace_file() -> None:
    rows = ["f [Hz] |H| phase_rad"]
    rows += [f"{F[i]:.15g}\t {MAG[i]:.15g}   {PHASE_RAD[i]:.15g}" for i in range(N)]
    # the header decides: it holds no tab, so runs of any whitespace separate
    assert_points(read_csv("\n".join(rows)))


@pytest.mark.parametrize("delimiter", [";", "\t"])
def test_decimal_comma(delimiter: str) -> None:
    source = text(
        ["f [Hz]", "|H|", "Phase (deg)"],
        [F, MAG, PHASE_DEG],
        delimiter=delimiter,
        decimal_comma=True,
    )
    assert "," in source
    assert_points(read_csv(source))


def test_decimal_point_and_comma_mixed_in_a_semicolon_file() -> None:
    rows = lines(["f [Hz]", "|H|"], [F, MAG], delimiter=";")
    rows[1] = rows[1].replace(".", ",")
    assert_points(read_csv("\n".join(rows)), phase=False)


def test_decimal_comma_in_a_space_separated_file_is_not_read() -> None:
    rows = lines(["f", "|H|"], [F, MAG], delimiter=" ")
    rows[3] = rows[3].replace(".", ",")
    exc = error("\n".join(rows))
    assert_where(exc, 4, "f")
    assert "';' or tab" in str(exc)


def test_utf8_bom() -> None:
    raw = b"\xef\xbb\xbf" + text(["Frequency (Hz)", "|H|"], [F, MAG]).encode()
    assert_points(read_csv(raw), phase=False)
    assert_points(read_csv("\ufeff" + raw[3:].decode()), phase=False)


def test_utf16_with_bom_as_excel_unicode_text() -> None:
    raw = text(["Frequency (Hz)", "Phase [°]", "|H|"], [F, PHASE_DEG, MAG], delimiter="\t")
    assert_points(read_csv(raw.encode("utf-16")))


def test_windows_1252_file_is_read_with_a_note() -> None:
    headers = ["f [Hz]", "|H|", "Phase [°]", "Rig – Temperature"]
    raw = text(headers, [F, MAG, PHASE_DEG, 20.0]).encode("cp1252")
    with pytest.raises(UnicodeDecodeError):
        raw.decode("utf-8")
    m = read_csv(raw)
    assert_points(m)
    assert any("Windows-1252" in note for note in m.notes)
    assert any("'Rig – Temperature'" in note for note in m.notes)


@pytest.mark.parametrize("newline", ["\r\n", "\r", "\n"])
def test_line_ends(newline: str) -> None:
    m = read_csv(text(["f [Hz]", "|H|", "Phase (deg)"], [F, MAG, PHASE_DEG], newline=newline))
    assert_points(m)
    np.testing.assert_array_equal(m.source_rows, np.arange(2, N + 2))


def test_comments_blank_lines_and_empty_rows_keep_line_numbers() -> None:
    rows = basic()
    rows[5:5] = ["# gain changed here", "", "   ", ",,,"]
    rows[0:0] = ["# rig 4, air spring 7", "# 16 averages", ""]
    rows.append("# end")
    raw = "\r\n".join(rows).encode()
    m = read_csv(raw)
    assert_points(m)
    expected = list(range(5, 9)) + list(range(13, N + 9))
    np.testing.assert_array_equal(m.source_rows, expected)


def test_indented_and_quoted_comment_lines() -> None:
    rows = basic()
    rows.insert(0, "   # indented")
    rows.insert(4, '"# quoted by a spreadsheet",,')
    assert_points(read_csv("\n".join(rows)))


def test_trailing_empty_columns() -> None:
    source = text(["f [Hz]", "|H|", "Phase (deg)", ""], [F, MAG, PHASE_DEG], row_end=",,")
    assert source.splitlines()[0].endswith(",")
    assert source.splitlines()[1].endswith(",,")
    assert_points(read_csv(source))


def test_header_with_more_trailing_delimiters_than_the_rows() -> None:
    source = text(["f [Hz]", "|H|", "", "", ""], [F, MAG])
    assert_points(read_csv(source), phase=False)


def test_quoted_cells() -> None:
    rows = ['"Frequency (Hz)","|H| [dB]","Phase (deg)"']
    rows += [f'"{F[i]:.15g}","{DB[i]:.15g}",{PHASE_DEG[i]:.15g}' for i in range(N)]
    assert_points(read_csv("\n".join(rows)))


def test_excel_sep_line() -> None:
    rows = lines(["f [Hz]", "|H|"], [F, MAG], delimiter=";", decimal_comma=True)
    rows.insert(0, "sep=;")
    m = read_csv("\n".join(rows))
    assert_points(m, phase=False)
    np.testing.assert_array_equal(m.source_rows, np.arange(3, N + 3))


def test_unsorted_rows_are_sorted_with_a_note() -> None:
    rows = basic()
    source = "\n".join([rows[0], *reversed(rows[1:])])
    m = read_csv(source)
    assert_points(m)
    np.testing.assert_array_equal(m.source_rows, np.arange(N + 1, 1, -1))
    assert any("sorted" in note for note in m.notes)


def test_sources_str_bytes_and_path(tmp_path: Path) -> None:
    source = "\n".join(basic())
    path = tmp_path / "sweep.csv"
    path.write_bytes(source.encode())
    for given in (source, source.encode(), path):
        m = read_csv(given)
        assert_points(m)
        assert m.sha256 == hashlib.sha256(source.encode()).hexdigest()


def test_sha256_is_of_the_raw_bytes() -> None:
    raw = ("\r\n".join(basic()) + "\r\n").encode()
    assert read_csv(raw).sha256 == hashlib.sha256(raw).hexdigest()
    assert read_csv(raw.replace(b"\r\n", b"\n")).sha256 != hashlib.sha256(raw).hexdigest()


# --- explicit columns ------------------------------------------------------------------------


def test_roles() -> None:
    assert set(ROLES) == {
        "frequency_hz",
        "frequency_rad_s",
        "magnitude",
        "magnitude_db",
        "phase_deg",
        "phase_rad",
        "real",
        "imag",
        "coherence",
        "sigma",
        "sigma_phase",
        "averages",
        "dynamic_stiffness_n_per_m",
        "storage_stiffness_n_per_m",
        "loss_angle_deg",
    }


def test_columns_by_header_resolve_an_ambiguity() -> None:
    source = text(["f [Hz]", "Magnitude", "|H|"], [F, 2 * MAG, MAG])
    m = read_csv(source, columns={"frequency_hz": "F [HZ]", "magnitude": "|h|"})
    assert_points(m, phase=False)
    assert any("'Magnitude'" in note for note in m.notes)


def test_columns_by_index_in_a_file_with_header() -> None:
    source = text(["x", "y", "z"], [PHASE_DEG, F, MAG])
    m = read_csv(source, columns={"frequency_hz": "1", "magnitude": " 2 ", "phase_deg": "0"})
    assert_points(m)


def test_columns_give_the_unit_of_a_phase_without_one() -> None:
    source = text(["f [Hz]", "|H|", "Phase"], [F, MAG, PHASE_RAD])
    columns = {"frequency_hz": "f [Hz]", "magnitude": "|H|", "phase_rad": "phase"}
    assert_points(read_csv(source, columns=columns))


def test_columns_mapped_header_in_khz_is_converted() -> None:
    source = text(["f [kHz]", "gain"], [F / 1000, MAG])
    m = read_csv(source, columns={"frequency_hz": "f [kHz]", "magnitude": "gain"})
    assert_points(m, phase=False)


def test_columns_mapped_header_with_a_contradicting_unit_is_an_error() -> None:
    source = text(["f [Hz]", "Magnitude (dB)"], [F, DB])
    exc = error(source, columns={"frequency_hz": "f [Hz]", "magnitude": "Magnitude (dB)"})
    assert_where(exc, 1, "Magnitude (dB)")
    assert "'dB'" in str(exc) and "magnitude" in str(exc)


def test_columns_replace_the_guessing() -> None:
    # the unit-less Phase column would be an error if the header were guessed
    source = text(["f [Hz]", "|H|", "Phase"], [F, MAG, PHASE_RAD])
    with pytest.raises(MeasurementError, match="phase without a unit"):
        read_csv(source)
    m = read_csv(source, columns={"frequency_hz": "0", "magnitude": "1"})
    assert_points(m, phase=False)


@pytest.mark.parametrize(
    ("delimiter", "decimal_comma"), [(";", True), ("\t", True), (",", False), (" ", False)]
)
def test_headerless_file_with_columns(delimiter: str, decimal_comma: bool) -> None:
    rows = lines(None, [F, MAG, PHASE_DEG], delimiter=delimiter, decimal_comma=decimal_comma)
    rows.insert(0, "# bench 3, sweep 12")
    m = read_csv("\n".join(rows), columns={"frequency_hz": "0", "magnitude": "1", "phase_deg": "2"})
    assert_points(m)
    np.testing.assert_array_equal(m.source_rows, np.arange(2, N + 2))


def test_headerless_file_without_columns_is_an_error() -> None:
    rows = ["# no header", *lines(None, [F, MAG])]
    exc = error("\n".join(rows))
    assert_where(exc, 2, None)
    assert "no header row" in str(exc) and "columns" in str(exc)


def test_headerless_file_with_header_names_in_columns_is_an_error() -> None:
    exc = error(text(None, [F, MAG]), columns={"frequency_hz": "0", "magnitude": "Magnitude"})
    assert_where(exc, None, "Magnitude")
    assert "no header row" in str(exc) and "indices" in str(exc)


def test_headerless_row_with_a_missing_cell() -> None:
    rows = lines(None, [F, MAG, PHASE_DEG])
    rows[5] = ",".join(rows[5].split(",")[:2])
    exc = error("\n".join(rows), columns={"frequency_hz": "0", "magnitude": "1"})
    assert_where(exc, 6, "2")
    assert "2 cells" in str(exc) and "3 cells" in str(exc)


def test_unknown_role_in_columns_is_named() -> None:
    exc = error("\n".join(basic()), columns={"frequency": "f [Hz]", "magnitude": "|H|"})
    assert_where(exc, None, "frequency")
    assert "unknown role 'frequency'" in str(exc)
    assert "frequency_hz" in str(exc)


def test_header_missing_from_the_file_is_named() -> None:
    exc = error("\n".join(basic()), columns={"frequency_hz": "Frequency", "magnitude": "|H|"})
    assert_where(exc, 1, "Frequency")
    assert "'f [Hz]'" in str(exc) and "'Phase (deg)'" in str(exc)


def test_column_index_out_of_range() -> None:
    exc = error("\n".join(basic()), columns={"frequency_hz": "0", "magnitude": "3"})
    assert_where(exc, None, "3")
    assert "out of range" in str(exc) and "3 columns" in str(exc)


def test_one_column_for_two_roles_is_an_error() -> None:
    exc = error("\n".join(basic()), columns={"frequency_hz": "0", "magnitude": "|H|", "sigma": "1"})
    assert "magnitude" in str(exc) and "sigma" in str(exc)


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        ({"magnitude": "y"}, "frequency_hz or frequency_rad_s"),
        ({"frequency_hz": "x", "phase_deg": "z"}, "magnitude, magnitude_db, or real and imag"),
        ({"frequency_hz": "0", "frequency_rad_s": "1", "magnitude": "2"}, "both give"),
        ({"frequency_hz": "0", "real": "1"}, "imaginary-part column"),
    ],
)
def test_columns_must_give_frequency_and_magnitude(
    columns: Mapping[str, str], message: str
) -> None:
    exc = error(text(["x", "y", "z"], [F, MAG, PHASE_DEG]), columns=columns)
    assert message in str(exc)


# --- errors in the header --------------------------------------------------------------------


def test_no_frequency_column_lists_the_headers() -> None:
    rows = ["# comment", *lines(["Time [s]", "|H|"], [F, MAG])]
    exc = error("\n".join(rows))
    assert_where(exc, 2, None)
    assert "no frequency column" in str(exc)
    assert "'Time [s]'" in str(exc) and "'|H|'" in str(exc)


def test_no_magnitude_column_lists_the_headers() -> None:
    exc = error(text(["f [Hz]", "Phase (deg)", "Modulus"], [F, PHASE_DEG, MAG]))
    assert_where(exc, 1, None)
    assert "no magnitude column" in str(exc) and "'Modulus'" in str(exc)


@pytest.mark.parametrize(
    ("headers", "named"),
    [
        (["f [Hz]", "Magnitude", "|H|"], ["Magnitude", "|H|"]),
        (["f", "omega (rad/s)", "|H|"], ["f", "omega (rad/s)"]),
        (["f [Hz]", "Magnitude", "Magnitude (dB)"], ["Magnitude", "Magnitude (dB)"]),
        (["f [Hz]", "|H|", "Phase (deg)", "phase_rad"], ["Phase (deg)", "phase_rad"]),
        (["f [Hz]", "|H|", "coherence", "coh"], ["coherence", "coh"]),
        (["f [Hz]", "|H|", "Re", "Im"], ["|H|", "Re", "Im"]),
        (["f [Hz]", "Re", "Im", "Phase (deg)"], ["Re", "Im", "Phase (deg)"]),
    ],
)
def test_two_columns_for_one_quantity_are_named(headers: list[str], named: list[str]) -> None:
    exc = error(text(headers, [F] * len(headers)))
    assert exc.row == 1
    assert exc.column == named[-1]
    for name in named:
        assert repr(name) in str(exc)
    assert "columns=" in str(exc)


def test_real_part_without_imaginary_part() -> None:
    exc = error(text(["f [Hz]", "Re(H)"], [F, H.real]))
    assert_where(exc, 1, "Re(H)")
    assert "imaginary" in str(exc)


def test_phase_without_a_unit() -> None:
    rows = ["# sweep", *lines(["f [Hz]", "|H|", "Phase"], [F, MAG, PHASE_DEG])]
    exc = error("\n".join(rows))
    assert_where(exc, 2, "Phase")
    assert exc.reason == "phase without a unit: write Phase (deg) or Phase (rad)"


@pytest.mark.parametrize(
    ("headers", "unit"),
    [
        (["|H|", "f [rpm]"], "'rpm'"),
        (["|H|", "f [MHz]"], "'MHz'"),
        (["f [Hz]", "Magnitude (%)"], "'%'"),
        (["f [Hz]", "|H|", "Phase (Hz)"], "'Hz'"),
        (["f [Hz]", "|H|", "Coherence [dB]"], "'dB'"),
    ],
)
def test_unknown_or_unfitting_unit(headers: list[str], unit: str) -> None:
    exc = error(text(headers, [F] * len(headers)))
    assert_where(exc, 1, headers[-1])
    assert unit in str(exc) and "accepted" in str(exc)


# --- errors in the data ----------------------------------------------------------------------


@pytest.mark.parametrize("cell", ["abc", "#N/A", "1.2.3", "1 000", "1,5", "0x10", "1_0"])
def test_non_numeric_cell(cell: str) -> None:
    exc = error(with_cell(basic(), 7, 1, f'"{cell}"' if "," in cell else cell))
    assert_where(exc, 7, "|H|")
    assert repr(cell) in str(exc)


@pytest.mark.parametrize("cell", ["nan", "NaN", "inf", "-inf", "Infinity"])
def test_nan_and_infinity(cell: str) -> None:
    exc = error(with_cell(basic(), 9, 2, cell))
    assert_where(exc, 9, "Phase (deg)")
    assert repr(cell) in str(exc) and "NaN and infinity" in str(exc)


def test_empty_cell() -> None:
    exc = error(with_cell(basic(), 4, 1, ""))
    assert_where(exc, 4, "|H|")
    assert "missing" in str(exc)


def test_row_with_too_few_cells() -> None:
    rows = basic()
    rows[10] = ",".join(rows[10].split(",")[:2])
    exc = error("\n".join(rows))
    assert_where(exc, 11, "Phase (deg)")
    assert "2 cells" in str(exc) and "3 columns" in str(exc)


def test_row_with_too_many_cells_hints_at_decimal_commas() -> None:
    rows = basic()
    rows[12] = rows[12].replace(".", ",")
    exc = error("\n".join(rows))
    assert_where(exc, 13, None)
    assert "3 columns" in str(exc) and "decimal comma" in str(exc)


@pytest.mark.parametrize("cell", ["0", "-0.5", "0.0"])
def test_magnitude_must_be_positive(cell: str) -> None:
    exc = error(with_cell(basic(), 5, 1, cell))
    assert_where(exc, 5, "|H|")
    assert repr(cell) in str(exc) and "positive" in str(exc)


def test_real_and_imaginary_part_both_zero() -> None:
    rows = lines(["f [Hz]", "Re", "Im"], [F, H.real, H.imag])
    source = with_cell(with_cell(rows, 3, 1, "0").splitlines(), 3, 2, "0")
    exc = error(source)
    assert_where(exc, 3, "Re/Im")
    assert "positive" in str(exc)


@pytest.mark.parametrize("cell", ["0", "-1.5"])
def test_frequency_must_be_positive(cell: str) -> None:
    exc = error(with_cell(basic(), 8, 0, cell))
    assert_where(exc, 8, "f [Hz]")
    assert repr(cell) in str(exc) and "positive" in str(exc)


def test_duplicate_frequency_names_both_rows() -> None:
    rows = basic()
    exc = error(with_cell(rows, 12, 0, rows[5].split(",")[0]))
    assert_where(exc, 12, "f [Hz]")
    assert "duplicate frequency" in str(exc) and "row 6 has it too" in str(exc)


def test_duplicate_frequency_after_conversion_from_khz() -> None:
    rows = lines(["f [kHz]", "|H|"], [F / 1000, MAG])
    exc = error(with_cell(rows, 20, 0, rows[2].split(",")[0]))
    assert_where(exc, 20, "f [kHz]")


def test_fewer_points_than_min_points() -> None:
    rows = basic()[:6]
    exc = error("\n".join(rows))
    assert_where(exc, None, "f [Hz]")
    assert "5 points" in str(exc) and "at least 10" in str(exc)
    assert read_csv("\n".join(rows), min_points=5).n_points == 5
    assert "at least 30" in str(error("\n".join(basic()), min_points=30))


@pytest.mark.parametrize("cell", ["1.2", "-0.1", "1,2"])
def test_coherence_outside_0_1(cell: str) -> None:
    rows = lines(["f [Hz]", "|H|", "Coherence"], [F, MAG, 0.99], delimiter=";")
    exc = error(with_cell(rows, 15, 2, cell, delimiter=";"))
    assert_where(exc, 15, "Coherence")
    assert repr(cell) in str(exc) and "[0, 1]" in str(exc)


def test_coherence_zero_names_the_header() -> None:
    rows = lines(["f [Hz]", "|H|", "Coherence"], [F, MAG, 0.99])
    exc = error(with_cell(rows, 16, 2, "0"))
    assert_where(exc, 16, "Coherence")
    assert "no information" in str(exc)


def test_sigma_not_positive_names_the_header() -> None:
    rows = lines(["f [Hz]", "|H|", "Sigma"], [F, MAG, 0.01])
    exc = error(with_cell(rows, 3, 2, "0"))
    assert_where(exc, 3, "Sigma")


def test_sigma_and_coherence_together_name_the_header() -> None:
    exc = error(text(["f [Hz]", "|H|", "Sigma", "coh"], [F, MAG, 0.01, 0.9]))
    assert_where(exc, None, "Sigma")
    assert "not both" in str(exc)


def test_too_many_points() -> None:
    exc = error("\n".join(basic()), max_points=20)
    assert_where(exc, 22, None)
    assert "at most 20" in str(exc)


# --- errors in the file as a whole ---------------------------------------------------------------


@pytest.mark.parametrize("source", ["", b"", "\n\n  \r\n", b"\xef\xbb\xbf"])
def test_empty_file(source: str | bytes) -> None:
    exc = error(source)
    assert_where(exc, None, None)
    assert "empty" in str(exc)


@pytest.mark.parametrize("source", ["# only\n# comments\n", "# c\n\n,,,\n,,\n"])
def test_only_comments(source: str) -> None:
    exc = error(source)
    assert "only comments" in str(exc)


def test_header_without_data() -> None:
    exc = error("# sweep\nf [Hz],|H|,Phase (deg)\n# nothing measured\n")
    assert_where(exc, 2, None)
    assert "no data rows" in str(exc)


def test_path_given_as_str_is_read_as_text_with_a_hint() -> None:
    exc = error("measurements/sweep.csv")
    assert "pathlib.Path" in str(exc)


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.csv"
    exc = error(path)
    assert str(exc) == f"file not found: {path}"


def test_directory_instead_of_file(tmp_path: Path) -> None:
    assert "directory" in str(error(tmp_path))


@pytest.mark.parametrize(
    ("raw", "word"),
    [
        (b"PK\x03\x04\x14\x00\x06\x00rest of a workbook", "xlsx"),
        (b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1rest", "xls"),
        (b"f,|H|\n1,\x002\n", "NUL"),
    ],
)
def test_binary_files_are_refused(raw: bytes, word: str) -> None:
    assert word in str(error(raw))


def test_every_error_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="empty"):
        read_csv("")

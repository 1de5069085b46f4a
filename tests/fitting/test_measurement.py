"""Measurement.from_arrays: validation and the noise model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fitting import DEFAULT_AVERAGES, Measurement, MeasurementError

F = np.geomspace(0.1, 10.0, 20)
MAG = np.linspace(1.0, 0.1, 20)


def test_magnitude_db_and_phase_degrees_are_converted() -> None:
    m = Measurement.from_arrays(
        F, magnitude_db=20 * np.log10(MAG), phase_deg=-np.linspace(0, 170, 20)
    )
    np.testing.assert_allclose(m.magnitude, MAG)
    np.testing.assert_allclose(m.phase_rad, -np.radians(np.linspace(0, 170, 20)))
    assert m.has_phase and not m.noise_known


def test_real_and_imaginary_parts_give_magnitude_and_unwrapped_phase() -> None:
    phase = -np.linspace(0.0, 3.5, 20)  # passes -180 degrees: must be unwrapped
    h = MAG * np.exp(1j * phase)
    m = Measurement.from_arrays(F, real=h.real, imag=h.imag)
    np.testing.assert_allclose(m.magnitude, MAG)
    assert m.phase_rad is not None
    np.testing.assert_allclose(m.phase_rad, phase, atol=1e-12)


def test_unsorted_frequencies_are_sorted_with_a_note() -> None:
    order = np.arange(20)[::-1]
    m = Measurement.from_arrays(F[order], magnitude=MAG[order])
    np.testing.assert_array_equal(m.frequency_hz, F)
    np.testing.assert_array_equal(m.magnitude, MAG)
    assert any("sorted" in n for n in m.notes)


def test_coherence_becomes_the_h1_standard_error() -> None:
    coh = np.full(20, 0.9)
    m = Measurement.from_arrays(
        F, magnitude=MAG, phase_rad=np.zeros(20), coherence=coh, averages=25
    )
    expected = math.sqrt((1 - 0.9) / (2 * 25 * 0.9))
    assert m.sigma_log_magnitude is not None and m.sigma_phase is not None
    np.testing.assert_allclose(m.sigma_log_magnitude, expected)
    np.testing.assert_allclose(m.sigma_phase, expected)
    default = Measurement.from_arrays(F, magnitude=MAG, coherence=coh)
    assert default.sigma_log_magnitude is not None
    np.testing.assert_allclose(
        default.sigma_log_magnitude, math.sqrt(0.1 / (2 * DEFAULT_AVERAGES * 0.9))
    )
    assert any(str(DEFAULT_AVERAGES) in n for n in default.notes)


def test_sigma_gives_the_phase_sigma_too_unless_given() -> None:
    m = Measurement.from_arrays(F, magnitude=MAG, phase_rad=np.zeros(20), sigma=0.02)
    assert m.sigma_phase is not None
    np.testing.assert_allclose(m.sigma_phase, 0.02)
    m2 = Measurement.from_arrays(
        F, magnitude=MAG, phase_rad=np.zeros(20), sigma=0.02, sigma_phase=0.01
    )
    assert m2.sigma_phase is not None
    np.testing.assert_allclose(m2.sigma_phase, 0.01)


@pytest.mark.parametrize(
    ("kwargs", "column", "text"),
    [
        ({"magnitude": -MAG}, "magnitude", "must be positive"),
        ({"magnitude": np.where(np.arange(20) == 3, np.nan, MAG)}, "magnitude", "index 3"),
        ({"magnitude": MAG, "coherence": np.full(20, 1.2)}, "coherence", "[0, 1]"),
        ({"magnitude": MAG, "sigma": np.zeros(20)}, "sigma", "positive"),
        ({"magnitude": MAG[:5]}, "magnitude", "has 5 values"),
        ({}, "magnitude", "exactly one of"),
        ({"magnitude": MAG, "magnitude_db": MAG}, "magnitude", "exactly one of"),
        ({"magnitude": MAG, "phase_deg": MAG, "phase_rad": MAG}, "phase", "not both"),
        ({"magnitude": MAG, "sigma_phase": 0.1}, "sigma_phase", "without a phase"),
    ],
)
def test_bad_arrays_name_the_field(kwargs: dict[str, object], column: str, text: str) -> None:
    with pytest.raises(MeasurementError) as info:
        Measurement.from_arrays(F, **kwargs)  # type: ignore[arg-type]
    assert info.value.column == column
    assert text in str(info.value)


def test_bad_frequencies_are_refused() -> None:
    with pytest.raises(MeasurementError, match="positive"):
        Measurement.from_arrays(np.concatenate([[0.0], F[1:]]), magnitude=MAG)
    dup = F.copy()
    dup[5] = dup[4]
    with pytest.raises(MeasurementError, match="duplicate frequency"):
        Measurement.from_arrays(dup, magnitude=MAG)
    with pytest.raises(MeasurementError, match="at least 10"):
        Measurement.from_arrays(F[:6], magnitude=MAG[:6])


def test_rows_are_reported_when_known() -> None:
    with pytest.raises(MeasurementError) as info:
        Measurement.from_arrays(F, magnitude=-MAG, rows=np.arange(20) + 3)
    assert info.value.row == 3
    assert str(info.value).startswith("row 3, column 'magnitude'")


def test_band_selection() -> None:
    m = Measurement.from_arrays(F, magnitude=MAG).within(0.5, 2.0)
    assert np.all((m.frequency_hz >= 0.5) & (m.frequency_hz <= 2.0))


@pytest.mark.parametrize(
    ("frequency", "kwargs", "column", "index"),
    [
        (F, {"magnitude": np.where(np.arange(20) == 3, np.nan, MAG)}, "magnitude", 3),
        (
            F,
            {"magnitude": MAG, "phase_deg": np.where(np.arange(20) == 11, np.inf, 0.0)},
            "phase_deg",
            11,
        ),
        (F, {"magnitude": np.where(np.arange(20) == 7, -0.5, MAG)}, "magnitude", 7),
        (
            F,
            {"magnitude_db": MAG, "coherence": np.where(np.arange(20) == 5, 0.0, 0.9)},
            "coherence",
            5,
        ),
        (np.where(np.arange(20) == 0, -1.0, F), {"magnitude": MAG}, "frequency_hz", 0),
        # the second of two equal frequencies, counted in the input's order (not sorted)
        (
            np.where(np.arange(20) == 9, F[::-1][4], F[::-1]),
            {"magnitude": MAG},
            "frequency_hz",
            9,
        ),
    ],
    ids=[
        "nan-magnitude",
        "inf-phase",
        "negative-magnitude",
        "zero-coherence",
        "bad-frequency",
        "duplicate",
    ],
)
def test_bad_array_values_carry_their_index(
    frequency: np.ndarray, kwargs: dict[str, object], column: str, index: int
) -> None:
    with pytest.raises(MeasurementError) as info:
        Measurement.from_arrays(frequency, **kwargs)  # type: ignore[arg-type]
    assert (info.value.column, info.value.index, info.value.row) == (column, index, None)
    assert f"index {index}" in str(info.value)


def test_errors_without_a_point_have_no_index() -> None:
    with pytest.raises(MeasurementError) as info:
        Measurement.from_arrays(F, magnitude=MAG[:5])
    assert info.value.index is None


def test_rows_replace_the_index_when_known() -> None:
    with pytest.raises(MeasurementError) as info:
        Measurement.from_arrays(
            F, magnitude=np.where(np.arange(20) == 4, -1.0, MAG), rows=np.arange(20) + 3
        )
    assert (info.value.row, info.value.index) == (7, None)
    assert "index" not in str(info.value)


def test_a_magnitude_in_db_is_refused_with_the_hint_to_head_it_db() -> None:
    from model import SuspensionParameters, transmissibility

    f = np.geomspace(0.1, 10.0, 50)
    db = 20 * np.log10(np.abs(transmissibility(SuspensionParameters(), f)))
    with pytest.raises(
        MeasurementError, match=r"these look like dB: head the column `magnitude \[dB\]`"
    ):
        Measurement.from_arrays(f, magnitude=db)
    with pytest.raises(MeasurementError) as caught:  # negative, but not dB-like: no hint
        Measurement.from_arrays(f, magnitude=np.r_[-5000.0, np.ones(49)])
    assert "dB" not in str(caught.value)


def test_a_phase_in_rad_reaching_hundreds_gets_a_note_naming_degrees() -> None:
    from model import SuspensionParameters, transmissibility

    f = np.geomspace(0.1, 10.0, 50)
    h = transmissibility(SuspensionParameters(), f)
    as_rad = Measurement.from_arrays(f, magnitude=np.abs(h), phase_rad=np.degrees(np.angle(h)))
    assert any("if it was given in degrees as radians" in n for n in as_rad.notes)
    right = Measurement.from_arrays(f, magnitude=np.abs(h), phase_deg=np.degrees(np.angle(h)))
    assert not any("degrees as radians" in n for n in right.notes)

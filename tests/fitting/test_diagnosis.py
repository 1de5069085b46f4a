"""The diagnosis of a misfit: each common mistake named, the fix said, the data untouched."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fitting import FitResult, identify, read_measurement
from fitting.diagnosis import MISTAKES
from model import SuspensionParameters, transmissibility

F = np.geomspace(0.1, 10.0, 200)
TRUTH = SuspensionParameters()  # the nominal suspension: all five well determined
MASS, K = 9600.0, 1.2e6


def _csv(
    f_values: np.ndarray,
    magnitude: np.ndarray,
    phase: np.ndarray | None,
    heads: tuple[str, str, str] = ("frequency [Hz]", "magnitude", "phase [deg]"),
) -> str:
    cols = [f_values, magnitude] + ([] if phase is None else [phase])
    rows = [", ".join(f"{v:.10g}" for v in row) for row in zip(*cols, strict=True)]
    return "\n".join([", ".join(heads[: len(cols)]), *rows]) + "\n"


def _data(seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """|H| and the phase [deg] of TRUTH at F, with 1 % and 0.5 deg noise."""
    rng = np.random.default_rng(seed)
    h = transmissibility(TRUTH, F)
    mag = np.abs(h) * np.exp(rng.normal(0.0, 0.01, F.size))
    return mag, np.degrees(np.unwrap(np.angle(h))) + rng.normal(0.0, 0.5, F.size)


def _fit(text: str) -> FitResult:
    return identify(read_measurement(text), mass=MASS, stiffness=K)


def _mistaken(cause: str) -> str:
    mag, deg = _data()
    omega2 = (2 * math.pi * F) ** 2
    return {
        "conjugate_phase": lambda: _csv(F, mag, -deg),
        "phase_degrees_as_radians": lambda: _csv(
            F, mag, deg, ("frequency [Hz]", "magnitude", "phase [rad]")
        ),
        "phase_radians_as_degrees": lambda: _csv(F, mag, np.radians(deg)),
        "frequency_rad_per_s_as_hz": lambda: _csv(2 * math.pi * F, mag, deg),
        "frequency_hz_as_rad_per_s": lambda: _csv(
            F, mag, deg, ("frequency [rad/s]", "magnitude", "phase [deg]")
        ),
        "time_delay": lambda: _csv(F, mag, deg - 360.0 * F * 0.015),
        "acceleration_over_displacement": lambda: _csv(F, mag * omega2, deg + 180.0),
        "displacement_over_acceleration": lambda: _csv(F, mag / omega2, deg - 180.0),
    }[cause]()


@pytest.mark.parametrize(
    "cause", [m.cause for m in MISTAKES if m.cause != "magnitude_db_as_linear"]
)
def test_each_mistake_is_named_with_its_fit_and_fix(cause: str) -> None:
    r = _fit(_mistaken(cause))
    assert r.diagnosis is not None, r.warnings
    assert r.diagnosis["cause"] == cause
    if cause != "time_delay":  # a fitted delay leaves the five loosely pinned (the next test)
        mag, deg = _data()  # the corrected fit is the fit of the data written right
        right = identify(
            read_measurement(_csv(F, mag, deg)), mass=MASS, stiffness=K, intervals="wald"
        )
        assert r.diagnosis["parameters"] == pytest.approx(right.values(), rel=0.02)
    assert r.diagnosis["statistics"]["rmse_db"] < 0.15 < r.diagnosis["as_given"]["rmse_db"]
    said = [w for w in r.warnings if w.startswith(f"likely cause ({cause})")]
    assert said and "To fix it:" in said[0]
    before = r.warnings[: r.warnings.index(said[0])]  # right after the misfit it explains
    assert before and all("residuals" in w or "chi-square" in w for w in before)


def test_the_delay_is_measured() -> None:
    r = _fit(_mistaken("time_delay"))
    assert r.diagnosis is not None
    assert r.diagnosis["found"]["delay_s"] == pytest.approx(0.015, rel=0.05)
    assert "delay_s = 0.015" in r.warnings[1]


def test_db_read_as_linear_is_named_on_a_band_below_isolation() -> None:
    f = np.geomspace(0.1, 1.2, 120)  # |H| > 1 throughout: every dB value is positive
    mag = np.abs(transmissibility(TRUTH, f)) * np.exp(
        np.random.default_rng(2).normal(0.0, 0.002, f.size)
    )
    r = _fit(_csv(f, 20 * np.log10(mag), None))
    assert r.diagnosis is not None and r.diagnosis["cause"] == "magnitude_db_as_linear"
    assert "magnitude [dB]" in r.diagnosis["fix"]


def test_the_result_is_the_fit_of_the_data_as_given() -> None:
    text = _mistaken("conjugate_phase")
    r = _fit(text)
    plain = identify(read_measurement(text), mass=MASS, stiffness=K, diagnose=False)
    assert plain.diagnosis is None
    assert r.values() == plain.values()
    assert r.statistics == plain.statistics
    assert r.warnings[0] == plain.warnings[0]
    assert r.to_dict()["diagnosis"]["cause"] == "conjugate_phase"


def test_clean_data_get_no_diagnosis() -> None:
    mag, deg = _data(seed=5)
    r = _fit(_csv(F, mag, deg))
    assert r.diagnosis is None
    assert r.to_dict()["diagnosis"] is None
    assert not any(w.startswith("likely cause") for w in r.warnings)


def test_a_misfit_no_mistake_explains_is_left_unnamed() -> None:
    mag, deg = _data(seed=6)
    r = _fit(_csv(F, mag * F**0.3, deg))  # a magnitude rising with frequency: no mistake
    assert any("structured" in w for w in r.warnings)
    assert r.diagnosis is None

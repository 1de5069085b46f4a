"""Plain-words adequacy checks."""

from __future__ import annotations

import numpy as np

from fitting.adequacy import (
    chi2_warning,
    misfit_warnings,
    noise_ratio_warning,
    phase_warning,
    runs_test,
    runs_warning,
)


def test_random_signs_pass_the_runs_test() -> None:
    r = np.random.default_rng(0).normal(size=400)
    assert abs(runs_test(r)) < 3
    assert runs_warning(r) is None


def test_a_smooth_residual_fails_the_runs_test() -> None:
    r = np.sin(np.linspace(0, 6, 200))
    assert runs_test(r) < -3
    warning = runs_warning(r)
    assert warning is not None and "structured" in warning


def test_reduced_chi_square_warning() -> None:
    assert chi2_warning(1.05, 395) is None
    warning = chi2_warning(3.0, 395)
    assert warning is not None and "3.00" in warning


def _stats(estimated: bool, noise_sd: float = 0.01, phase_sd: float | None = 0.0087) -> dict:
    return {"noise_estimated": estimated, "noise_sd": noise_sd, "phase_noise_sd_rad": phase_sd,
            "chi2_reduced": 1.0, "n_residuals": 400, "n_free": 5}  # fmt: skip


def test_a_scrambled_phase_is_a_misfit_though_its_residuals_look_random() -> None:
    rng = np.random.default_rng(1)
    mag, phase = rng.normal(0, 0.01, 200), rng.uniform(-np.pi, np.pi, 200)
    assert runs_warning(phase) is None
    (said,) = misfit_warnings(_stats(True, phase_sd=1.8), (mag, phase))
    assert said.startswith("the phase residuals are 10") and "sign convention" in said
    assert phase_warning(rng.normal(0, np.radians(5), 200)) is None


def test_phase_residuals_far_above_the_magnitude_ones_are_a_misfit() -> None:
    rng = np.random.default_rng(2)
    mag, phase = rng.normal(0, 0.01, 200), rng.normal(0, 0.08, 200)
    (said,) = misfit_warnings(_stats(True, phase_sd=0.08), (mag, phase))
    assert "8 times those of ln|H|" in said
    assert misfit_warnings(_stats(True, phase_sd=0.02), (mag, phase / 4)) == []
    # a degree of phase noise beside 0.3 % in the magnitude is no misfit: below the floor
    assert noise_ratio_warning(0.003, np.radians(1.0)) is None
    # with the noise known the chi-square speaks instead
    assert misfit_warnings(_stats(False, phase_sd=0.08), (mag, phase)) == []
    assert noise_ratio_warning(0.01, None) is None

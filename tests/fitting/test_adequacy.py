"""Plain-words adequacy checks."""

from __future__ import annotations

import numpy as np

from fitting.adequacy import chi2_warning, runs_test, runs_warning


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

"""Bins of adjacent points: the rises of the sum of squares kept, the search's optimum unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fitting import binning, identify
from fitting.binning import binned
from tests.fitting.test_dense_profiles import MASS, K, _measurement, _problem


@pytest.mark.parametrize("complex_data", [False, True])
def test_bins_keep_the_rise_of_the_sum_of_squares_of_every_point(complex_data: bool) -> None:
    p, u, best = _problem(_measurement(8000, complex_data))
    bins = binned(p, 400)
    assert bins.n_points == 400 and p.n_points == 8000
    # points where the sum of squares of every point has risen by about 1 to 20
    steps = np.random.default_rng(0).normal(size=(8, p.n_free)) * 0.02
    rise_all = p.cost(u + steps) - best
    rise_bins = bins.cost(u + steps) - bins.cost(u[None, :])[0]
    assert np.all(rise_all > 0.5)
    np.testing.assert_allclose(rise_bins, rise_all, rtol=0.05, atol=0.2)


def test_few_points_are_not_binned() -> None:
    p, _, _ = _problem(_measurement(300, False))
    assert binned(p, 400) is p


@pytest.mark.parametrize("complex_data", [False, True])
def test_a_dense_search_ends_at_the_optimum_of_every_point(
    complex_data: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    m = _measurement(6000, complex_data, seed=11)
    made: list[int] = []
    make = binning.binned

    def counted(problem: Any, n_bins: int | None = None) -> Any:
        made.append(problem.n_points)
        return make(problem, n_bins)

    monkeypatch.setattr(binning, "binned", counted)
    binned_run = identify(m, mass=MASS, stiffness=K, intervals="wald")
    assert made and all(n == 6000 for n in made)  # the search ran on bins
    monkeypatch.setattr(binning, "BIN_ABOVE", 10**9)
    every = identify(m, mass=MASS, stiffness=K, intervals="wald")
    assert binned_run.statistics["chi2"] == pytest.approx(every.statistics["chi2"], rel=1e-6)
    assert len(binned_run.alternatives) == len(every.alternatives)
    for name, est in every.parameters.items():
        # the same point, to a hundredth of its standard error (the valley is flat along it)
        assert est.stderr is not None
        assert abs(binned_run.parameters[name].value - est.value) <= 0.01 * est.stderr

"""Bins of adjacent points: the rises of the sum of squares kept, the search's optimum unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fitting import FitOptions, Measurement, binning, identify
from fitting.binning import binned
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt
from model import SuspensionParameters, transmissibility
from tests.fitting.test_dense_profiles import MASS, K, _measurement, _problem


@pytest.mark.parametrize("complex_data", [False, True])
def test_bins_keep_the_rise_of_the_sum_of_squares_of_every_point(complex_data: bool) -> None:
    p, u, best = _problem(_measurement(8000, complex_data))
    bins = binned(p, 400)
    assert bins.n_points == 800 and p.n_points == 8000  # two nodes a bin
    # points where the sum of squares of every point has risen by about 1 to 20
    steps = np.random.default_rng(0).normal(size=(8, p.n_free)) * 0.02
    rise_all = p.cost(u + steps) - best
    rise_bins = bins.cost(u + steps) - bins.cost(u[None, :])[0]
    assert np.all(rise_all > 0.5)
    np.testing.assert_allclose(rise_bins, rise_all, rtol=0.002, atol=0.02)


def test_bins_keep_the_rises_along_the_valleys_of_a_sharp_resonance() -> None:
    """Light damping: the model's slope across a bin is large near the resonance. One node
    at each bin's mean moved these rises by up to 20 chi-square (``bench_dense.py
    --bin-error``); the two nodes keep them within a few tenths."""
    truth = SuspensionParameters(alpha=1.5, beta1=0.36, beta2=10.2, xi1=0.098, xi2=0.123)
    f = np.geomspace(0.1, 10.0, 10_000)
    rng = np.random.default_rng(101)
    mag = np.abs(transmissibility(truth, f)) * np.exp(rng.normal(0.0, 0.01, f.size))
    p = Problem(Measurement.from_arrays(f, magnitude=mag), mass=MASS, stiffness=K,
                options=FitOptions(), noise_scale=0.01)  # fmt: skip
    u0 = p.to_internal(truth.dimensionless())
    U, c, _ = batched_levenberg_marquardt(
        p, u0[None, :], Budget(10**6, 60), max_iter=400, tol=1e-14
    )
    u, best = U[0], float(c[0])
    # each coordinate held either side of the optimum, the others fitted to every point
    held = [(i, t) for i in range(p.n_free) for t in (-0.2, 0.2)]
    U0 = np.array([u + t * np.eye(p.n_free)[i] for i, t in held])
    mask = np.zeros(U0.shape, dtype=bool)
    mask[np.arange(len(held)), [i for i, _ in held]] = True
    V, cost, conv = batched_levenberg_marquardt(
        p, U0, Budget(10**7, 60), fixed_mask=mask, max_iter=400, atol=1e-6
    )
    assert conv.all()
    rise_all = cost - best
    assert np.all(rise_all > -1e-6) and rise_all.max() > 3.0
    bins = binned(p)
    rise_bins = bins.cost(V) - bins.cost(u[None, :])[0]
    np.testing.assert_allclose(rise_bins, rise_all, rtol=0.005, atol=0.3)


def test_phase_weighted_apart_from_the_magnitude_keeps_the_rises_on_nodes_of_its_own() -> None:
    """``sigma`` and ``sigma_phase`` not proportional: each quantity has its own nodes."""
    f = np.geomspace(0.1, 10.0, 8000)
    rng = np.random.default_rng(5)
    h = transmissibility(SuspensionParameters(), f)
    sigma = rng.uniform(0.005, 0.02, f.size)
    sigma_phase = rng.uniform(0.005, 0.02, f.size)
    m = Measurement.from_arrays(
        f, magnitude=np.abs(h) * np.exp(rng.normal(0.0, sigma)),
        phase_rad=np.angle(h) + rng.normal(0.0, sigma_phase),
        sigma=sigma, sigma_phase=sigma_phase,
    )  # fmt: skip
    p = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    u0 = p.to_internal(SuspensionParameters().dimensionless())
    U, c, _ = batched_levenberg_marquardt(p, u0[None, :], Budget(10**6, 60), tol=1e-12)
    u, best = U[0], float(c[0])
    bins = binned(p, 400)
    assert bins.n_points == 1600  # four points a bin: two magnitude nodes, two phase nodes
    steps = np.random.default_rng(0).normal(size=(8, p.n_free)) * 0.02
    rise_all = p.cost(u + steps) - best
    rise_bins = bins.cost(u + steps) - bins.cost(u[None, :])[0]
    assert np.all(rise_all > 0.5)
    np.testing.assert_allclose(rise_bins, rise_all, rtol=0.002, atol=0.05)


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

"""Dense measurements averaged in bins of adjacent frequencies, for the search and profiles.

Where a measurement has many more points than its transmissibility has
features, adjacent points carry nearly the same model value: a bin of them
can be replaced by its weighted mean at its weighted mean log-frequency, with
the bin's total weight. For a model constant across each bin this leaves every
rise of the weighted sum of squares unchanged (the within-bin scatter is a
constant); for one linear across a bin, terms in its slope remain (the slope's
square times the spread of the frequencies, and its product with the data's
covariance with them), small where the bins are narrow against the features.
So the profile likelihood traced on the bins has nearly the intervals of all
points, at a fraction of the cost. Nearly is not enough for a reported
interval: :mod:`fitting.dense_profiles` polishes each end on every point, and
:func:`fitting.search.global_search` converges its minima on every point.
"""

from __future__ import annotations

import copy

import numpy as np
import numpy.typing as npt

from fitting.problem import Problem

__all__ = ["BIN_ABOVE", "N_BINS", "binned"]

FloatArray = npt.NDArray[np.float64]

#: Points above which the search and the profiles run on bins.
BIN_ABOVE = 2000
#: Bins they run on.
N_BINS = 400


def _bin_mean(values: FloatArray, weight2: FloatArray, edges: npt.NDArray[np.intp]) -> FloatArray:
    """Weighted mean of ``values`` over each bin ``edges[b]:edges[b+1]`` (weights squared)."""
    num = np.add.reduceat(values * weight2, edges[:-1])
    return np.asarray(num / np.add.reduceat(weight2, edges[:-1]), dtype=np.float64)


def binned(problem: Problem, n_bins: int | None = None) -> Problem:
    """The same problem on at most ``n_bins`` bins of adjacent points.

    Parameters
    ----------
    problem : Problem
        The problem on every point (its weights include the noise level).
    n_bins : int, optional
        Bins at most (default :data:`N_BINS`); each holds the same number of
        points, give or take one.

    Returns
    -------
    Problem
        The problem itself where it has no more points than ``n_bins``;
        otherwise a copy whose points are the bins: log-magnitude and
        (unwrapped) phase averaged with the squared weights, frequency the
        weighted geometric mean, weight the root of the summed squared
        weights (magnitude and phase apart).
    """
    n = problem.n_points
    n_bins = N_BINS if n_bins is None else n_bins
    if n <= n_bins:
        return problem
    edges = np.unique(np.round(np.linspace(0, n, n_bins + 1)).astype(np.intp))
    w2 = problem.w_mag**2
    out = copy.copy(problem)
    log_f = _bin_mean(np.log(problem.frequency_hz), w2, edges)
    out.frequency_hz = np.exp(log_f)
    out.log_magnitude = _bin_mean(problem.log_magnitude, w2, edges)
    out.w_mag = np.sqrt(np.add.reduceat(w2, edges[:-1]))
    out._lam = out.frequency_hz * (problem._lam[0] / problem.frequency_hz[0])
    if problem.phase is not None and problem.w_phase is not None:
        p2 = problem.w_phase**2
        out.phase = _bin_mean(np.unwrap(problem.phase), p2, edges)
        out.w_phase = np.sqrt(np.add.reduceat(p2, edges[:-1]))
        out._h_meas = np.exp(out.log_magnitude + 1j * out.phase)
    out.relative_weights = np.sqrt(np.add.reduceat(problem.relative_weights**2, edges[:-1]))
    out.n_points = edges.size - 1
    out.n_data = out.n_points if out.phase is None else 2 * out.n_points
    out.n_residuals = out.n_data + len(problem.priors)
    out.data = out._pack()
    return out

"""Dense measurements reduced to two nodes per bin of adjacent frequencies, for the
search and profiles.

Where a measurement has many more points than its transmissibility has
features, the model varies little across a bin of adjacent points. Within a
bin write ``x = ln f`` and take the squared weights ``w^2`` as a distribution
of mean ``x_b``, standard deviation ``s_b`` and total ``W``. For a model
``m`` linear in ``x`` across the bin, the weighted sum of squares of the bin's
points,

.. math::

    \\sum_t w_t^2 (m(x_t) - y_t)^2 = W (m_b - \\bar y)^2 + W (m' s_b - c_b / s_b)^2
    + \\text{const},

(``m_b = m(x_b)``, ``c_b`` the weighted covariance of ``x`` and the data
``y``), is that of two nodes at ``x_b -+ s_b``, each of weight ``W / 2``, with
the data ``\\bar y -+ c_b / s_b`` there (the bin's regression line at the
nodes). So every rise of the sum of squares is kept up to the model's
curvature across a bin (fourth moments of ``x``), where one node at the
bin's mean (the model constant across the bin) loses the slope's terms
``W m'^2 s_b^2 - 2 W m' c_b``: near a sharp resonance of a random truth that
moves a rise by up to 20 chi-square at 10 000 points and 400 bins, and by up
to 47 at 100 000, against at most 0.25 for the two nodes
(``docs/benchmarks.md``, dense measurements). Magnitude and (unwrapped)
phase rows are reduced alike; where their weights are not proportional
within a bin (``sigma`` and ``sigma_phase`` given apart), each has its own
nodes.

Nearly is not enough for a reported interval: :mod:`fitting.dense_profiles`
polishes each end on every point, and :func:`fitting.search.global_search`
converges its minima on every point.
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
#: Bins they run on (two nodes each).
N_BINS = 400


class _Bins:
    """The bins ``edges[b]:edges[b+1]`` of ``x = ln f`` weighted by ``w2``, and their nodes."""

    def __init__(self, log_f: FloatArray, w2: FloatArray, edges: npt.NDArray[np.intp]) -> None:
        self.starts, self.w2 = edges[:-1], w2
        self.of_point = np.repeat(np.arange(edges.size - 1), np.diff(edges))
        self.weight = self.total(w2)
        self.mean = self.total(w2 * log_f) / self.weight
        self.dx = log_f - self.mean[self.of_point]
        self.sd = np.sqrt(self.total(w2 * self.dx**2) / self.weight)

    def total(self, values: FloatArray) -> FloatArray:
        return np.asarray(np.add.reduceat(values, self.starts), dtype=np.float64)

    def frequencies(self) -> FloatArray:
        """The two nodes of each bin [Hz]."""
        return np.exp(_pairs(self.mean - self.sd, self.mean + self.sd))

    def nodes(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The data at the two nodes of each bin (regression on ``x``), and their weight."""
        mean = self.total(self.w2 * y) / self.weight
        cov = self.total(self.w2 * self.dx * (y - mean[self.of_point])) / self.weight
        safe = np.where(self.sd > 0, self.sd, 1.0)
        half = np.where(self.sd > 0, cov / safe, 0.0)
        return _pairs(mean - half, mean + half), np.repeat(np.sqrt(self.weight / 2.0), 2)


def _pairs(low: FloatArray, high: FloatArray) -> FloatArray:
    """``low[0], high[0], low[1], high[1], ...``"""
    return np.asarray(np.stack([low, high], axis=1).ravel(), dtype=np.float64)


def binned(problem: Problem, n_bins: int | None = None) -> Problem:
    """The same problem on two nodes in each of at most ``n_bins`` bins of adjacent points.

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
        The problem itself where it has no more points than ``2 n_bins``;
        otherwise a copy whose points are each bin's two nodes (this module's
        description): frequencies ``exp(x_b -+ s_b)``, log-magnitude and
        (unwrapped) phase on the bin's weighted regression line there, weights
        the root of half the bin's summed squared weights. Where the phase's
        weights are not proportional to the magnitude's within a bin, its nodes
        differ: then each bin has four points, the magnitude's two (phase weight
        0) and the phase's two (magnitude weight 0).
    """
    n = problem.n_points
    n_bins = N_BINS if n_bins is None else n_bins
    if n <= 2 * n_bins:
        return problem
    edges = np.unique(np.round(np.linspace(0, n, n_bins + 1)).astype(np.intp))
    log_f = np.log(problem.frequency_hz)
    mag = _Bins(log_f, problem.w_mag**2, edges)
    f, (y, w) = mag.frequencies(), mag.nodes(problem.log_magnitude)
    rel = np.repeat(np.sqrt(mag.total(problem.relative_weights**2) / 2.0), 2)
    if problem.phase is None or problem.w_phase is None:
        return _on_nodes(problem, f, y, w, None, None, rel)
    ph = _Bins(log_f, problem.w_phase**2, edges)
    f_p, (p, w_p) = ph.frequencies(), ph.nodes(np.unwrap(problem.phase))
    if np.allclose(f_p, f, rtol=1e-9, atol=0.0):
        return _on_nodes(problem, f, y, w, p, w_p, rel)
    zero = np.zeros_like(w)
    return _on_nodes(problem, np.concatenate([f, f_p]), np.concatenate([y, y]),
                     np.concatenate([w, zero]), np.concatenate([p, p]),
                     np.concatenate([zero, w_p]), np.concatenate([rel, rel]))  # fmt: skip


def _on_nodes(
    problem: Problem,
    f: FloatArray,
    log_magnitude: FloatArray,
    w_mag: FloatArray,
    phase: FloatArray | None,
    w_phase: FloatArray | None,
    relative_weights: FloatArray,
) -> Problem:
    """A copy of ``problem`` whose points are the nodes ``f`` [Hz] with these data."""
    out = copy.copy(problem)
    out.frequency_hz, out.log_magnitude, out.w_mag = f, log_magnitude, w_mag
    out._lam = f * (problem._lam[0] / problem.frequency_hz[0])
    out.phase, out.w_phase = phase, w_phase
    out._h_meas = None if phase is None else np.exp(log_magnitude + 1j * phase)
    out.relative_weights = relative_weights
    out.n_points = f.size
    out.n_data = out.n_points if phase is None else 2 * out.n_points
    out.n_residuals = out.n_data + len(problem.priors)
    out.data = out._pack()
    return out

"""Global search: quasi-random starts in internal coordinates, then batched Levenberg-Marquardt.

The starts are a scrambled Sobol sequence (seeded, so deterministic) over the
box of bounds in internal (log) coordinates. All starts are scored in one
compiled model call; the best ones are polished by a Levenberg-Marquardt
iteration (:func:`fitting.kernels.levenberg_marquardt`), each candidate on its
own. Bounds are kept by projection.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.stats import qmc

from fitting import binning, kernels
from fitting.problem import Problem

__all__ = ["Budget", "SearchResult", "batched_levenberg_marquardt", "global_search", "sobol_starts"]

FloatArray = npt.NDArray[np.float64]


class Budget:
    """Counts model evaluations and wall time against their limits."""

    def __init__(self, max_nfev: int, time_budget_s: float, *, start: float | None = None) -> None:
        self.max_nfev = max_nfev
        # the clock starts now, or at ``start`` (of time.perf_counter): the caller's own start
        self.start = time.perf_counter() if start is None else start
        self.time_budget_s = time_budget_s
        self.nfev = 0
        self.exhausted: str | None = None

    def spend(self, n: int) -> None:
        """Count ``n`` evaluations."""
        self.nfev += n

    def left(self, now: float | None = None) -> bool:
        """Whether both budgets allow more work (at time ``now``, of time.perf_counter, if
        given); records which one ran out."""
        if self.nfev >= self.max_nfev:
            self.exhausted = f"the evaluation budget ({self.max_nfev}) was used up"
            return False
        return not self.out_of_time(now)

    def out_of_time(self, now: float | None = None) -> bool:
        """Whether the time budget has run out (by time ``now``, if given); records it."""
        # the time spent, as a caller reports it (``now - start``), against the budget
        if (time.perf_counter() if now is None else now) - self.start > self.time_budget_s:
            self.exhausted = f"the time budget ({self.time_budget_s:g} s) ran out"
            return True
        return False


@functools.lru_cache(maxsize=32)
def _unit_sobol(d: int, m: int, seed: int) -> FloatArray:
    """``2^m`` scrambled Sobol points in the unit cube (read-only: shared by every caller)."""
    pts = np.asarray(qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(m), dtype=np.float64)
    pts.setflags(write=False)
    return pts


#: Largest base-2 size of a cached set of Sobol points (1024 points, 48 kB): the
#: default 384 starts are cached, a request for 100 000 is not kept.
_CACHED_SOBOL_M = 10


def sobol_starts(problem: Problem, n: int, seed: int) -> FloatArray:
    """``n`` scrambled Sobol points in the box of bounds (internal coordinates)."""
    m = int(np.ceil(np.log2(max(n, 2))))
    make = _unit_sobol if m <= _CACHED_SOBOL_M else _unit_sobol.__wrapped__
    pts = make(problem.n_free, m, seed)[:n]
    return np.asarray(problem.lower + pts * (problem.upper - problem.lower), dtype=np.float64)


def batched_levenberg_marquardt(
    problem: Problem,
    U0: FloatArray,
    budget: Budget,
    *,
    fixed_mask: npt.NDArray[np.bool_] | None = None,
    max_iter: int = 60,
    tol: float = 1e-9,
    atol: float = 0.0,
    geodesic: bool = True,
    mu0: float = 1e-3,
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Minimise every candidate's sum of squares at once.

    Parameters
    ----------
    problem : Problem
        Residuals and Jacobian.
    U0 : ndarray, shape (K, n_free)
        Starting points (internal coordinates).
    budget : Budget
        Evaluation and time limits; the loop stops when they run out.
    fixed_mask : ndarray of bool, shape (K, n_free), optional
        Coordinates each candidate must keep (profile likelihood).
    max_iter : int
        Iterations at most.
    tol : float
        Relative decrease of the cost below which a candidate has converged.
    atol : float
        Absolute decrease of the cost below which a candidate has converged
        (useful when costs are in chi-square units).
    geodesic : bool
        Add geodesic acceleration (one more residual evaluation per iteration),
        which follows the long curved valleys of this model in far fewer steps.
    mu0 : float
        Initial damping, relative to the largest diagonal of ``J^T J`` seen:
        small for starts already near a minimum (nearly Gauss-Newton steps).

    Returns
    -------
    U : ndarray, shape (K, n_free)
        Final points.
    cost : ndarray, shape (K,)
        Their sums of squared residuals.
    converged : ndarray of bool, shape (K,)
        Which candidates met the tolerance.
    """
    state = _LMState.start(problem.clip(np.asarray(U0, dtype=np.float64)), fixed_mask, mu0)
    # iterations per compiled call: about _CHUNK_WORK residual values, so that the time
    # budget is checked every few tens of milliseconds whatever the data size
    per_iter = state.U.shape[0] * problem.n_residuals * (2 if geodesic else 1)
    chunk = int(min(max(_CHUNK_WORK // max(per_iter, 1), 1), max_iter))
    while True:
        within = budget.left()
        if not within and state.evaluated.all():
            break
        st = state
        # with the budget spent, a call only evaluates the costs still unknown
        room = max(budget.max_nfev - budget.nfev, 0) if within else 0
        nfev = kernels.levenberg_marquardt(
            st.U, st.cost, st.mu, st.nu, st.dmax, st.converged, st.iterations, st.evaluated,
            st.free, problem.data, int(problem.n_residuals), problem.lower, problem.upper,
            int(max_iter), chunk, float(tol), float(atol), bool(geodesic), room,
        )  # fmt: skip
        budget.spend(int(nfev))
        if not within or not ((~state.converged) & (state.iterations < max_iter)).any():
            budget.left()  # a deadline passed during the last call counts too
            break
    return state.U, state.cost, state.converged


@dataclass
class _LMState:
    """The per-candidate state of the compiled Levenberg-Marquardt loop, in its argument order."""

    U: FloatArray  # points (K, d), updated in place
    cost: FloatArray  # sums of squares (K,), NaN until evaluated
    mu: FloatArray  # damping (K,)
    nu: FloatArray  # damping growth (K,)
    dmax: FloatArray  # largest diagonal of J^T J seen (K, d)
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    evaluated: npt.NDArray[np.bool_]
    free: npt.NDArray[np.bool_]  # coordinates each candidate may move (K, d)

    @classmethod
    def start(cls, U: FloatArray, fixed_mask: npt.NDArray[np.bool_] | None, mu0: float) -> _LMState:
        k, d = U.shape
        free = np.ones((k, d), dtype=bool) if fixed_mask is None else ~np.asarray(fixed_mask)
        # (np.empty and fill: np.full costs more than the fill itself at these sizes)
        cost, mu, nu, dmax = np.empty(k), np.empty(k), np.empty(k), np.empty((k, d))
        cost.fill(np.nan)
        mu.fill(float(mu0))
        nu.fill(2.0)
        dmax.fill(1e-12)
        return cls(
            U=np.ascontiguousarray(U),
            cost=cost,
            mu=mu,
            nu=nu,
            dmax=dmax,
            converged=np.zeros(k, dtype=bool),
            iterations=np.zeros(k, dtype=np.int64),
            evaluated=np.zeros(k, dtype=bool),
            free=np.ascontiguousarray(free),
        )


#: Residual values computed per compiled call of the Levenberg-Marquardt loop, about.
_CHUNK_WORK = 2_000_000


@dataclass(frozen=True)
class SearchResult:
    """Polished candidates of the global search, best first."""

    U: FloatArray
    cost: FloatArray
    converged: npt.NDArray[np.bool_]
    n_starts: int


def global_search(
    problem: Problem,
    *,
    n_starts: int,
    seed: int,
    budget: Budget,
    n_polish: int = 24,
    n_final: int = 6,
) -> SearchResult:
    """Score quasi-random starts, polish the best, and converge the most promising.

    Stage 1 scores ``n_starts`` Sobol points in one vectorised call; stage 2
    runs a few batched Levenberg-Marquardt iterations on the best
    ``n_polish``; stage 3 converges the best ``n_final`` distinct ones fully.
    Returns the stage-3 candidates sorted by cost, so that distinct local
    minima (twins among them) can be reported.

    Above :data:`fitting.binning.BIN_ABOVE` points the three stages run on
    bins of adjacent points (:func:`fitting.binning.binned`), their minima
    are converged on the bins, and the distinct ones then on every point: the
    minima are those of every point, the bins only bring the search near them
    (to a few tenths of a chi-square, so a few iterations on every point do).
    """
    if problem.n_points <= binning.BIN_ABOVE:
        return _search(problem, n_starts, seed, budget, n_polish, n_final)
    bins = binning.binned(problem)
    near = _search(bins, n_starts, seed, budget, n_polish, n_final)
    # the bins' minima are every point's to a few tenths of a chi-square: converged there
    # (cheap), the distinct ones take a few iterations on every point
    U, cost, _ = batched_levenberg_marquardt(bins, near.U, budget, max_iter=_BINS_ITER, tol=1e-10)
    U = U[_distinct(U, cost, 0.01)]
    U, cost, conv = batched_levenberg_marquardt(problem, U, budget, max_iter=135, tol=1e-7)
    keep = _distinct(U, cost, 0.01)
    return SearchResult(U=U[keep], cost=cost[keep], converged=conv[keep], n_starts=near.n_starts)


#: Iterations that converge the search's minima on the bins, at most.
_BINS_ITER = 1000


def _distinct(U: FloatArray, cost: FloatArray, apart: float) -> list[int]:
    """Rows of ``U``, best cost first, each more than ``apart`` from every one kept."""
    keep: list[int] = []
    for j in np.argsort(cost, kind="stable"):
        if all(np.max(np.abs(U[j] - U[q])) > apart for q in keep):
            keep.append(int(j))
    return keep


def _search(
    problem: Problem, n_starts: int, seed: int, budget: Budget, n_polish: int, n_final: int
) -> SearchResult:
    """The three stages of :func:`global_search` on ``problem``'s points."""
    starts = sobol_starts(problem, n_starts, seed)
    # the rough stages only look for basins: a third of the frequencies is enough there
    rough = problem.coarse()
    costs = np.empty(starts.shape[0])
    chunk = 256
    used = 0
    for i in range(0, starts.shape[0], chunk):
        if i > 0 and not budget.left():
            break
        block = starts[i : i + chunk]
        costs[i : i + block.shape[0]] = rough.cost(block)
        budget.spend(block.shape[0])
        used = i + block.shape[0]
    starts, costs = starts[:used], costs[:used]
    costs = np.where(np.isfinite(costs), costs, np.inf)
    order = np.argsort(costs, kind="stable")[: min(n_polish, used)]
    U, cost, _ = batched_levenberg_marquardt(rough, starts[order], budget, max_iter=12)
    o = np.argsort(cost, kind="stable")
    keep: list[int] = []
    for j in o:
        if all(np.max(np.abs(U[j] - U[q])) > 0.05 for q in keep):
            keep.append(int(j))
        if len(keep) == n_final:
            break
    U, cost, conv = batched_levenberg_marquardt(problem, U[keep], budget, max_iter=15, tol=1e-7)
    # candidates far above the best cannot become solutions the data fail to reject
    # (that needs a rise below chi2 = 3.84, a fraction of a percent of the cost): drop them,
    # and the ones that have slid onto a better candidate, then converge the rest fully
    o = np.argsort(cost, kind="stable")
    live: list[int] = []
    # (the absolute floor, 1e-5 rms in the residuals, keeps the minima of noise-free data:
    # there the best cost is about zero and every other candidate is far above it in ratio)
    floor = 1e-10 * problem.n_residuals
    for j in o:
        if cost[j] > 1.3 * cost[o[0]] + floor:
            break
        if all(np.max(np.abs(U[j] - U[q])) > 0.01 for q in live):
            live.append(int(j))
    U, cost, conv = U[live], cost[live], conv[live]
    todo = ~conv
    if todo.any():
        U2, c2, v2 = batched_levenberg_marquardt(problem, U[todo], budget, max_iter=135, tol=1e-7)
        U[todo], cost[todo], conv[todo] = U2, c2, v2
    o = np.argsort(cost, kind="stable")
    return SearchResult(U=U[o], cost=cost[o], converged=conv[o], n_starts=used)

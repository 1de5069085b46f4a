"""Global search: quasi-random starts in internal coordinates, then batched Levenberg-Marquardt.

The starts are a scrambled Sobol sequence (seeded, so deterministic) over the
box of bounds in internal (log) coordinates. All starts are scored in one
vectorised model call; the best ones are polished together by a
Levenberg-Marquardt iteration that solves every candidate's normal equations
in one batched call. Bounds are kept by projection.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.stats import qmc

from fitting.problem import Problem

__all__ = ["Budget", "SearchResult", "batched_levenberg_marquardt", "global_search", "sobol_starts"]

FloatArray = npt.NDArray[np.float64]


class Budget:
    """Counts model evaluations and wall time against their limits."""

    def __init__(self, max_nfev: int, time_budget_s: float) -> None:
        self.max_nfev = max_nfev
        self.deadline = time.perf_counter() + time_budget_s
        self.time_budget_s = time_budget_s
        self.nfev = 0
        self.exhausted: str | None = None

    def spend(self, n: int) -> None:
        """Count ``n`` evaluations."""
        self.nfev += n

    def left(self) -> bool:
        """Whether both budgets allow more work; records which one ran out."""
        if self.nfev >= self.max_nfev:
            self.exhausted = f"the evaluation budget ({self.max_nfev}) was used up"
            return False
        if time.perf_counter() > self.deadline:
            self.exhausted = f"the time budget ({self.time_budget_s:g} s) ran out"
            return False
        return True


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
    U = problem.clip(np.array(U0, dtype=np.float64))
    k, d = U.shape
    free = np.ones((k, d), dtype=bool) if fixed_mask is None else ~fixed_mask
    mu = np.full(k, mu0)
    nu = np.full(k, 2.0)
    converged = np.zeros(k, dtype=bool)
    r, J = problem.residuals_and_jacobian(U)
    budget.spend(k)
    cost = np.einsum("ij,ij->i", r, r)
    # normal equations of every candidate, refreshed only when it moves
    JtJ = J.transpose(0, 2, 1) @ J
    Jtr = np.matmul(r[:, None, :], J)[:, 0]
    eye = np.eye(d)
    eye_b = eye.astype(bool)
    dmax = np.full((k, d), 1e-12)
    for _ in range(max_iter):
        active = ~converged
        if not active.any() or not budget.left():
            break
        every = bool(active.all())
        idx = np.arange(k) if every else np.flatnonzero(active)
        Ji = J if every else J[idx]
        ri = r if every else r[idx]
        Ui = U[idx]
        # coordinates on a bound whose gradient pushes outward stay there this iteration
        # (an active set): the step then runs along the face instead of into the bound
        g_full = Jtr[idx]
        at_lower = (Ui <= problem.lower + 1e-12) & (g_full > 0)
        at_upper = (Ui >= problem.upper - 1e-12) & (g_full < 0)
        movable = free[idx] & ~at_lower & ~at_upper
        A = JtJ[idx] * (movable[:, :, None] & movable[:, None, :])
        g = g_full * movable
        diag = np.einsum("kii->ki", A)
        dmax[idx] = np.maximum(dmax[idx], diag)
        scale = dmax[idx]
        pinned = (~movable)[:, :, None] & eye_b
        # fixed coordinates: identity rows, zero gradient, so their step is 0
        lhs = np.where(pinned, 1.0, A + (mu[idx][:, None] * scale)[:, :, None] * eye)
        gn_lhs = np.where(pinned, 1.0, A + (1e-12 * scale)[:, :, None] * eye)
        n_i = idx.size
        try:
            both = np.linalg.solve(
                np.concatenate([lhs, gn_lhs]), np.concatenate([g, g])[:, :, None]
            )[:, :, 0]
            step = -both[:n_i]
            newton = np.einsum("ki,ki->k", g, both[n_i:])
        except np.linalg.LinAlgError:
            step = -np.einsum("kij,kj->ki", np.linalg.pinv(lhs), g)
            newton = np.full(n_i, np.inf)
        # the Gauss-Newton decrement g^T A^-1 g: what a full step could still gain
        at_min = newton <= np.maximum(atol, tol * cost[idx])
        converged[idx[at_min]] = True
        step = step * movable
        if geodesic:
            # geodesic acceleration: a second-order correction that follows curved valleys,
            # from the directional second derivative of the residuals along the step
            h = 0.1
            raw = Ui + h * step
            probe = problem.clip(raw)
            r_h = problem.residuals(probe)
            budget.spend(n_i)
            jv = (Ji @ step[:, :, None])[:, :, 0]
            rvv = (2.0 / h) * ((r_h - ri) / h - jv)
            jt_rvv = np.matmul(rvv[:, None, :], Ji)[:, 0] * movable
            try:
                accel = -np.linalg.solve(lhs, jt_rvv[:, :, None])[:, :, 0] * movable
            except np.linalg.LinAlgError:
                accel = np.zeros_like(step)
            v_norm = np.sqrt(np.einsum("ki,ki->k", scale * step, step))
            a_norm = np.sqrt(np.einsum("ki,ki->k", scale * accel, accel))
            inside = np.all(probe == raw, axis=1)
            use = inside & np.isfinite(a_norm) & (a_norm <= 0.75 * v_norm)
            step = step + 0.5 * np.where(use[:, None], accel, 0.0)
        trial = problem.clip(Ui + step)
        r_t, J_t = problem.residuals_and_jacobian(trial)
        budget.spend(n_i)
        cost_t = np.einsum("ij,ij->i", r_t, r_t)
        better = np.isfinite(cost_t) & (cost_t < cost[idx])
        # gain ratio: actual over predicted decrease of the quadratic model
        pred = -2.0 * np.einsum("ki,ki->k", step, g) - np.einsum("ki,kij,kj->k", step, A, step)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            rho = (cost[idx] - cost_t) / np.maximum(pred, 1e-300)
        moved = np.max(np.abs(trial - Ui), axis=1)
        acc = idx[better]
        if acc.size:
            J_acc, r_acc = J_t[better], r_t[better]
            U[acc] = trial[better]
            r[acc] = r_acc
            J[acc] = J_acc
            cost[acc] = cost_t[better]
            JtJ[acc] = J_acc.transpose(0, 2, 1) @ J_acc
            Jtr[acc] = np.matmul(r_acc[:, None, :], J_acc)[:, 0]
        rho_acc = np.clip(rho[better], 0.0, 1.0)
        mu[acc] = np.maximum(
            mu[acc] * np.maximum(1.0 / 3.0, 1.0 - (2.0 * rho_acc - 1.0) ** 3), 1e-15
        )
        nu[acc] = 2.0
        rej = idx[~better]
        mu[rej] = mu[rej] * nu[rej]
        nu[rej] = nu[rej] * 2.0
        done = (moved < 1e-13) | (mu[idx] > 1e14)
        converged[idx[done]] = True
    return U, cost, converged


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
    """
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
    for j in o:
        if cost[j] > 1.3 * cost[o[0]]:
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

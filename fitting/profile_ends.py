"""Profile-interval ends polished directly, by Venzon-Moolgavkar Newton steps.

An end of the profile interval of coordinate ``i`` is a point ``theta`` where
the sum of squares has risen from the optimum's by the threshold and is
stationary in every other coordinate:

.. math::

    S(\\theta) = S_{min} + \\Delta, \\qquad \\partial S / \\partial \\theta_j = 0
    \\quad (j \\neq i).

Each step (Venzon and Moolgavkar, Appl. Statist. 37, 1988) makes the other
coordinates follow ``theta_i`` to first order, ``d lambda = a + b d psi``
from the linearised stationarity, puts that into the quadratic model of
``S`` (Gauss-Newton Hessian ``2 J^T J``) and solves the quadratic in
``d psi`` for the target, taking the root on the chain's side nearest the
current point. Every chain (coordinate and side) is stepped in one batched
model call.

Started far from the end on this model's curved valleys, the steps often
fail (measured: from the Wald end, 27 of 250 chains of ten random truths
settled). Started from an end traced on the binned data
(:mod:`fitting.dense_profiles`) they settle in a few steps where the bins'
valley is that of every point (:mod:`fitting.binning`); with one node per bin
it was not, and on random truths at 10 000 points 17 of 25 profiles gave up
(``bench/bench_dense.py``). They still give up where the profile is nearly
flat at the threshold: a step to the target there moves the held coordinate
far out of the valley. A second polish starts from the valley floor of every
point, and the ends that still give up are traced on every point.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fitting.problem import Problem
from fitting.search import Budget

__all__ = ["polish_ends"]

FloatArray = npt.NDArray[np.float64]

#: Newton steps per chain, at most.
MAX_ITER = 10
#: Distance from the target [chi-square] within which an end has settled.
COST_TOL = 0.01
#: Gauss-Newton decrement of the other coordinates [chi-square] below which they are stationary.
DECREMENT_TOL = 1e-4
#: Largest move of one step in any internal coordinate (log scale: a factor e).
MAX_STEP = 1.0
#: Distance [internal units] within which a coordinate sits on its bound.
_AT_BOUND = 1e-6
#: Residual values per Jacobian made at once (with 5 parameters, 20 MB).
_CHUNK_RESIDUALS = 500_000


def _quadratic_step(
    g: FloatArray,
    H: FloatArray,
    i: npt.NDArray[np.intp],
    lam: npt.NDArray[np.intp],
    rest: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per chain: ``a``, ``b`` of ``d lambda = a + b d psi`` and the coefficients of
    ``S(d psi) - target = c2 d psi^2 + c1 d psi + c0``; ``rest`` is ``S - target``."""
    k = np.arange(g.shape[0])
    ii = i.astype(np.intp)
    g_l = np.take_along_axis(g, lam, axis=1)
    H_ll = H[k[:, None, None], lam[:, :, None], lam[:, None, :]]
    H_lp = H[k[:, None], lam, ii[:, None]]
    rhs = -np.stack([g_l, H_lp], axis=2)
    sol = np.linalg.solve(H_ll, rhs)
    a, b = sol[:, :, 0], sol[:, :, 1]
    Ha = np.einsum("kij,kj->ki", H_ll, a)
    c0 = rest + np.einsum("ki,ki->k", g_l, a) + 0.5 * np.einsum("ki,ki->k", a, Ha)
    c1 = g[k, ii] + np.einsum("ki,ki->k", g_l, b) + np.einsum("ki,ki->k", H_lp, a)
    c1 = c1 + np.einsum("ki,ki->k", Ha, b)
    Hb = np.einsum("kij,kj->ki", H_ll, b)
    c2 = 0.5 * (H[k, ii, ii] + 2.0 * np.einsum("ki,ki->k", H_lp, b) + np.einsum("ki,ki->k", b, Hb))
    f = np.float64
    return (
        np.asarray(a, f),
        np.asarray(b, f),
        np.asarray(c0, f),
        np.asarray(c1, f),
        np.asarray(c2, f),
    )


def _root(
    c0: FloatArray, c1: FloatArray, c2: FloatArray, side: FloatArray, pos: FloatArray
) -> FloatArray:
    """The step ``d psi`` to the target on the chain's side nearest the current offset
    ``pos``; the vertex where the model does not reach the target."""
    disc = c1 * c1 - 4.0 * c2 * c0
    safe_c2 = np.where(np.abs(c2) > 1e-300, c2, 1e-300)
    vertex = -c1 / (2.0 * safe_c2)
    sq = np.sqrt(np.maximum(disc, 0.0))
    r1, r2 = (-c1 - sq) / (2.0 * safe_c2), (-c1 + sq) / (2.0 * safe_c2)
    # a root that would put the chain on the other side of the optimum is not its end
    ok1, ok2 = side * (pos + r1) > 0, side * (pos + r2) > 0
    pick = np.where(ok1 & ok2, np.where(np.abs(r1) <= np.abs(r2), r1, r2), np.where(ok1, r1, r2))
    return np.where(disc >= 0.0, pick, vertex)


def _normal_equations(problem: Problem, T: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Sum of squares, gradient ``2 J^T r`` and Gauss-Newton Hessian ``2 J^T J`` at each
    point, the Jacobians made a few at a time (about :data:`_CHUNK_RESIDUALS` values)."""
    k, d = T.shape
    cost, g, H = np.empty(k), np.empty((k, d)), np.empty((k, d, d))
    step = max(1, _CHUNK_RESIDUALS // max(problem.n_residuals, 1))
    for s in range(0, k, step):
        r, J = problem.residuals_and_jacobian(T[s : s + step])
        Jt = J.transpose(0, 2, 1)
        cost[s : s + step] = np.sum(r * r, axis=1)
        g[s : s + step] = 2.0 * np.matmul(Jt, r[:, :, None])[:, :, 0]
        H[s : s + step] = 2.0 * np.matmul(Jt, J)
    return cost, g, H


def _held(
    problem: Problem, T: FloatArray, g: FloatArray, idx: npt.NDArray[np.intp]
) -> npt.NDArray[np.bool_]:
    """The coordinates each chain keeps on their bound: on it at the start, with the
    gradient of the sum of squares pushing outward (an active set, as in the search)."""
    at_lower = (T - problem.lower <= _AT_BOUND) & (g > 0.0)
    at_upper = (problem.upper - T <= _AT_BOUND) & (g < 0.0)
    held = at_lower | at_upper
    held[np.arange(T.shape[0]), idx] = False
    return np.asarray(held)


def _holding(
    g: FloatArray, H: FloatArray, held: npt.NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray]:
    """Gradient and Hessian with the held coordinates taken out (a unit row and column)."""
    g = np.where(held, 0.0, g)
    keep = ~held
    H = H * keep[:, :, None] * keep[:, None, :]
    k, d = held.shape
    H[np.arange(k)[:, None], np.arange(d)[None, :], np.arange(d)[None, :]] += held
    return g, H


def polish_ends(
    problem: Problem,
    u: FloatArray,
    chains: list[tuple[int, int]],
    starts: FloatArray,
    target: float,
    budget: Budget,
) -> list[FloatArray | None]:
    """The end of each chain ``(coordinate, side)`` where the sum of squares is ``target``.

    Parameters
    ----------
    problem : Problem
        The weighted least-squares problem (costs in chi-square units); two or
        more free coordinates.
    u : ndarray
        The optimum (internal coordinates): the side of each chain is taken
        from it.
    chains : list of (int, int)
        Coordinate and side (-1 low, +1 high) of each end sought.
    starts : ndarray, shape (K, n_free)
        A start near each end.
    target : float
        The sum of squares [chi-square] at the ends.
    budget : Budget
        Evaluation and time limits; each step of each chain is one evaluation.

    Returns
    -------
    list of ndarray or None
        One per chain: the end (internal coordinates), or None where the
        steps left the box, crossed to the other side or did not settle.
    """
    k, d = starts.shape
    idx = np.array([i for i, _ in chains], dtype=np.intp)
    side = np.array([s for _, s in chains], dtype=np.float64)
    lam = np.array([[j for j in range(d) if j != i] for i in idx], dtype=np.intp).reshape(k, d - 1)
    T = np.array(starts, dtype=np.float64)
    alive = np.full(k, d >= 2)
    out: list[FloatArray | None] = [None] * k
    held: npt.NDArray[np.bool_] | None = None
    for _ in range(MAX_ITER + 1):
        alive &= np.all((problem.lower <= T) & (problem.upper >= T), axis=1)
        act = np.flatnonzero(alive)
        if act.size == 0 or not budget.left():
            break
        cost, g, H = _normal_equations(problem, T[act])
        budget.spend(int(act.size))
        if held is None:  # the active set of the starts, kept (each step is checked below)
            held = np.zeros((k, d), dtype=bool)
            held[act] = _held(problem, T[act], g, idx[act])
        # a held coordinate whose gradient turned inward is no longer at its minimum
        kkt = ~np.any(held[act] & ~_held(problem, T[act], g, idx[act]), axis=1)
        g, H = _holding(g, H, held[act])
        rest = cost - target
        with np.errstate(all="ignore"):
            try:
                a, b, c0, c1, c2 = _quadratic_step(g, H, idx[act], lam[act], rest)
            except np.linalg.LinAlgError:
                break
            decrement = -0.5 * np.einsum("ki,ki->k", np.take_along_axis(g, lam[act], axis=1), a)
            pos = T[act, idx[act]] - u[idx[act]]
            settled = (np.abs(rest) <= COST_TOL) & (decrement <= DECREMENT_TOL) & kkt
            for n in np.flatnonzero(settled & (side[act] * pos > 0)):
                out[int(act[n])] = T[act[n]].copy()
            alive[act[settled]] = False
            dpsi = _root(c0, c1, c2, side[act], pos)
            step = np.zeros((act.size, d))
            step[np.arange(act.size), idx[act]] = dpsi
            np.put_along_axis(step, lam[act], a + b * dpsi[:, None], axis=1)
            big = np.max(np.abs(step), axis=1)
            step *= np.minimum(1.0, MAX_STEP / np.maximum(big, 1e-300))[:, None]
        moving = ~settled & np.all(np.isfinite(step), axis=1)
        alive[act[~moving]] = False
        T[act[moving]] += step[moving]
    return out

"""Levenberg-Marquardt on many starting points at once, for problems given as callables.

:func:`fitting.search.batched_levenberg_marquardt` runs compiled on one
:class:`~fitting.problem.Problem`; this one runs in numpy on any problem whose
residuals and Jacobian come for a batch of points at once (the joint problem
of a load campaign, :mod:`fitting.load_case_problem`), so that one call of the
model serves every start of an iteration. Bounds are kept by projection: a
coordinate on its bound whose gradient points outward is held for the step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fitting.search import Budget

__all__ = ["Evaluate", "LMResult", "minimise"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
#: Residuals ``(K, m)`` and Jacobian ``(K, m, d)`` of ``K`` points ``(K, d)``.
Evaluate = Callable[[FloatArray], tuple[FloatArray, FloatArray]]

#: A sum of squares below this is zero (noise-free data): nothing is left to reduce.
_ZERO = 1e-28
#: Relative length of the probe step of the geodesic correction.
_H = 0.1
#: Damping beyond which a candidate cannot be improved any further.
_MU_MAX = 1e12


@dataclass
class LMResult:
    """Where the starts ended.

    Attributes
    ----------
    x : ndarray, shape (K, d)
        The final points.
    cost : ndarray, shape (K,)
        Their sums of squared residuals (not halved).
    converged : ndarray of bool, shape (K,)
        Which met the tolerance (or found no lower point however short the step).
    nfev : int
        Evaluations of the residuals, one point each.
    stopped : int
        Starts the time budget stopped before they converged (0 when it lasted).
    """

    x: FloatArray
    cost: FloatArray
    converged: BoolArray
    nfev: int
    stopped: int = 0


@np.errstate(over="ignore", invalid="ignore")  # a step out of the model's range: rejected
def minimise(
    evaluate: Evaluate,
    residuals: Callable[[FloatArray], FloatArray],
    x0: FloatArray,
    bounds: tuple[FloatArray, FloatArray],
    budget: Budget,
    *,
    max_iter: int = 200,
    rtol: float = 1e-10,
    mu0: float = 1e-3,
) -> LMResult:
    """Minimise the sum of squared residuals from every row of ``x0`` at once.

    Parameters
    ----------
    evaluate : callable
        Residuals and Jacobian of a batch of points.
    residuals : callable
        Residuals of a batch of points, shape ``(K, m)``.
    x0 : ndarray, shape (K, d)
        Starting points (moved inside the bounds).
    bounds : (ndarray, ndarray)
        Lower and upper bound of each coordinate, shape ``(d,)``.
    budget : Budget
        Time limit: past it, every start stops where it is (not converged).
    max_iter : int
        Iterations at most.
    rtol : float
        A start has converged when a full Gauss-Newton step could lower its sum
        of squares by less than this fraction.
    mu0 : float
        Initial damping, relative to the largest diagonal of ``J^T J`` seen.

    Returns
    -------
    LMResult
        A start whose first sum of squares is not finite stays where it is, not converged.
    """
    lower, upper = bounds
    x = np.clip(np.array(x0, dtype=np.float64), lower, upper)
    r, J = evaluate(x)
    cost = np.sum(r * r, axis=1)
    g, H = _normal(r, J)
    k, zero = x.shape[0], cost <= _ZERO
    state = _State(
        x, cost, r, J, g, H, np.full(k, mu0), np.full(k, 2.0),
        np.diagonal(H, axis1=1, axis2=2).copy(), zero, zero | ~np.isfinite(cost),
    )  # fmt: skip
    nfev, stopped = k, 0
    for _ in range(max_iter):
        todo = np.flatnonzero(~state.done)
        if todo.size and not budget.left():
            stopped = todo.size
        if todo.size == 0 or stopped:
            break
        nfev += _iterate(state, todo, evaluate, residuals, bounds, rtol)
    return LMResult(state.x, state.cost, state.converged, nfev, stopped)


@dataclass
class _State:
    x: FloatArray  # points (K, d)
    cost: FloatArray  # sums of squares (K,)
    r: FloatArray  # residuals (K, m)
    J: FloatArray  # Jacobians (K, m, d)
    g: FloatArray  # J^T r (K, d)
    H: FloatArray  # J^T J (K, d, d)
    mu: FloatArray  # damping (K,)
    nu: FloatArray  # its growth after a rejected step (K,)
    scale: FloatArray  # largest diagonal of J^T J seen (K, d)
    converged: BoolArray  # met the tolerance, or no step decreases the cost any more (K,)
    done: BoolArray  # stopped (K,)


def _normal(r: FloatArray, J: FloatArray) -> tuple[FloatArray, FloatArray]:
    Jt = J.transpose(0, 2, 1)
    return (Jt @ r[:, :, None])[:, :, 0], Jt @ J


def _iterate(
    s: _State,
    todo: npt.NDArray[np.intp],
    evaluate: Evaluate,
    residuals: Callable[[FloatArray], FloatArray],
    bounds: tuple[FloatArray, FloatArray],
    rtol: float,
) -> int:
    """One damped Gauss-Newton step of the starts ``todo``, with geodesic acceleration;
    the evaluations spent."""
    lower, upper = bounds
    x, g, H = s.x[todo], s.g[todo], s.H[todo]
    span = 1e-12 * (upper - lower)
    free = ~(((x <= lower + span) & (g > 0)) | ((x >= upper - span) & (g < 0)))
    pair = free[:, :, None] & free[:, None, :]
    eye = _diag(np.ones_like(x))
    scale = _diag(np.maximum(s.scale[todo], 1e-300))
    damped = np.where(pair, H + s.mu[todo, None, None] * scale, eye)
    gf = np.where(free, g, 0.0)
    step = -_solve(damped, gf)
    # the Gauss-Newton decrement g^T H^-1 g: what a full step could still gain
    decrement = np.einsum("kd,kd->k", gf, _solve(np.where(pair, H + 1e-12 * scale, eye), gf))
    nfev = todo.size
    step = step + 0.5 * _acceleration(s, todo, step, free, damped, residuals, bounds)
    nfev += todo.size
    trial = np.clip(x + step, lower, upper)
    r_trial = residuals(trial)
    new_cost = np.sum(r_trial * r_trial, axis=1)
    taken = trial - x
    curvature = np.einsum("kd,kde,ke->k", taken, H, taken)
    predicted = -(2.0 * np.einsum("kd,kd->k", g, taken) + curvature)
    gain = s.cost[todo] - new_cost
    accept = np.isfinite(new_cost) & (gain > 0)
    rho = np.clip(gain / np.maximum(predicted, 1e-300), 0.0, 1.0)
    mu, nu = s.mu[todo], s.nu[todo]
    s.mu[todo] = np.where(accept, np.maximum(mu * np.maximum(1 / 3, 1 - (2 * rho - 1) ** 3), 1e-15),
                          mu * nu)  # fmt: skip
    s.nu[todo] = np.where(accept, 2.0, 2.0 * nu)
    moved = todo[accept]
    if moved.size:
        s.x[moved], s.cost[moved] = trial[accept], new_cost[accept]
        r, J = evaluate(s.x[moved])
        s.r[moved], s.J[moved] = r, J
        s.g[moved], s.H[moved] = _normal(r, J)
        s.scale[moved] = np.maximum(s.scale[moved], np.diagonal(s.H[moved], axis1=1, axis2=2))
        nfev += moved.size
    # converged: a full step could gain almost nothing, or no lower point is found however
    # short the step (not when the trials leave the model's range: that is no minimum)
    stuck = s.mu[todo] > _MU_MAX
    small = (decrement <= rtol * s.cost[todo]) | (s.cost[todo] <= _ZERO)
    s.converged[todo] |= small | (stuck & np.isfinite(new_cost))
    s.done[todo] |= small | stuck
    return nfev


def _acceleration(
    s: _State,
    todo: npt.NDArray[np.intp],
    step: FloatArray,
    free: BoolArray,
    damped: FloatArray,
    residuals: Callable[[FloatArray], FloatArray],
    bounds: tuple[FloatArray, FloatArray],
) -> FloatArray:
    """The geodesic correction of each step (zero where it is too large to trust, or where
    the probe leaves the box): the second directional derivative of the residuals along
    the step, by finite differences, through the damped normal equations."""
    x = s.x[todo]
    raw = x + _H * step
    probe = np.clip(raw, *bounds)
    r_h = residuals(probe)
    r0, J = s.r[todo], s.J[todo]
    jv = (J @ step[:, :, None])[:, :, 0]
    rvv = (2.0 / _H) * ((r_h - r0) / _H - jv)
    jt_rvv = np.where(free, (J.transpose(0, 2, 1) @ rvv[:, :, None])[:, :, 0], 0.0)
    accel = np.where(free, -_solve(damped, jt_rvv), 0.0)
    weight = s.scale[todo]
    size = np.sqrt(np.sum(weight * accel**2, axis=1))
    ok = np.all(probe == raw, axis=1) & np.isfinite(size)
    ok &= size <= 0.75 * np.sqrt(np.sum(weight * step**2, axis=1))
    return np.where(ok[:, None], accel, 0.0)


def _solve(A: FloatArray, b: FloatArray) -> FloatArray:
    """Solutions of the systems ``A x = b``, shape ``(K, d)`` (least squares where singular)."""
    try:
        return np.asarray(np.linalg.solve(A, b[:, :, None])[:, :, 0], dtype=np.float64)
    except np.linalg.LinAlgError:
        return np.stack([np.linalg.lstsq(a, v, rcond=None)[0] for a, v in zip(A, b, strict=True)])


def _diag(v: FloatArray) -> FloatArray:
    """Diagonal matrices ``(K, d, d)`` of the rows of ``v``."""
    out = np.zeros((*v.shape, v.shape[-1]))
    idx = np.arange(v.shape[-1])
    out[:, idx, idx] = v
    return out

"""The global search of a load-case fit: a Sobol scan of the box, the best starts
converged together, the best of them finished.

The scan scores ``starts`` quasi-random points of the log-box with the compiled
model, a chunk at a time (memory bounded whatever the starts and points). The
best :data:`POLISHED` are converged at once by :func:`fitting.batched_lm.minimise`
(one call of the model serves every start of an iteration), and the lowest
finished by ``scipy.optimize.least_squares`` (trust-region reflective), whose
result the fit reports. The other distinct minima that converged are kept:
the fit reports those that fit equally well as alternatives.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ParamSpec, TypeVar

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares
from scipy.stats import qmc

from fitting.batched_lm import minimise
from fitting.load_case_problem import JointProblem
from fitting.search import Budget
from model.errors import IdentificationError

__all__ = ["OUT_OF_RANGE", "POLISHED", "Searched", "finish", "in_range", "out_of_range", "search"]

FloatArray = npt.NDArray[np.float64]
P = ParamSpec("P")
R = TypeVar("R")

#: Starts scored per compiled call.
_CHUNK = 256
#: Starts converged by Levenberg-Marquardt.
POLISHED = 8
#: Iterations of the batched Levenberg-Marquardt at most.
_MAX_ITER = 60
#: Two minima closer than this in every log-value are one.
SAME = 0.02


@dataclass
class Searched:
    """What the search found.

    Attributes
    ----------
    fit : scipy.optimize.OptimizeResult
        The best minimum, finished by ``least_squares`` (``x``, ``cost`` = half
        the sum of squares, ``success``, ``message``).
    nfev : int
        Evaluations of the model, one candidate at every point of every case each.
    stopped, scored : int
        Starts the time budget stopped before they converged, and starts scored
        (fewer than asked once the budget ran out).
    minima : list of (ndarray, float)
        The other distinct converged minima and their sums of squares, best first.
    """

    fit: Any
    nfev: int
    stopped: int
    scored: int
    minima: list[tuple[FloatArray, float]] = field(default_factory=list)


#: What the model or the solvers raise where the values leave the model's range.
OUT_OF_RANGE = (ValueError, ArithmeticError, np.linalg.LinAlgError)


def out_of_range(exc: BaseException) -> IdentificationError:
    """The error to raise for ``exc`` (one of :data:`OUT_OF_RANGE`): inputs of absurd units."""
    return IdentificationError(
        "the model cannot be evaluated for these load cases: it overflows during the fit "
        f"({exc}); check the units (mass in kg, pressures in Pa, frequencies in Hz), the "
        "bounds and the priors"
    )


def in_range(fn: Callable[P, R]) -> Callable[P, R]:
    """``fn`` with the errors of :data:`OUT_OF_RANGE` raised as :func:`out_of_range` says."""

    @functools.wraps(fn)
    def checked(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return fn(*args, **kwargs)
        except OUT_OF_RANGE as exc:
            raise out_of_range(exc) from exc

    return checked


@in_range
def search(
    joint: JointProblem,
    bounds: tuple[FloatArray, FloatArray],
    starts: int,
    seed: int,
    budget: Budget,
) -> Searched:
    """Sobol starts over the box scored, the best converged, while the budget lasts.

    Parameters
    ----------
    joint : JointProblem
        The residuals of the cases.
    bounds : (ndarray, ndarray)
        The log-box of the estimated values.
    starts, seed : int
        Sobol points scored, and their seed.
    budget : Budget
        Time limit: at least one chunk of starts is scored, and the best start is
        finished by ``least_squares`` whatever the budget (up to 300 evaluations).

    Returns
    -------
    Searched

    Raises
    ------
    IdentificationError
        The model overflows on the way (inputs of absurd units).
    """
    lower, upper = bounds
    sobol = qmc.Sobol(d=lower.size, scramble=True, seed=seed).random(starts)
    phis = lower + sobol * (upper - lower)
    scored: list[FloatArray] = []
    for k in range(0, starts, _CHUNK):
        if scored and not budget.left():
            break
        scored.append(joint.costs(phis[k : k + _CHUNK]))
    costs = np.concatenate(scored)
    best = np.argsort(costs)[: min(POLISHED, costs.size)]
    lm = minimise(joint.evaluate, joint.residual_batch, phis[best], bounds, budget,
                  max_iter=_MAX_ITER)  # fmt: skip
    order = np.argsort(lm.cost)
    if not np.isfinite(lm.cost[order[0]]):
        raise ValueError("the residuals are not finite at any start")
    fit = finish(joint, lm.x[order[0]], bounds)
    minima: list[tuple[FloatArray, float]] = []
    for i in order[1:]:
        x, seen = lm.x[i], [fit.x, *(m for m, _ in minima)]
        if lm.converged[i] and all(np.max(np.abs(x - y)) > SAME for y in seen):
            minima.append((x.copy(), float(lm.cost[i])))
    return Searched(fit, costs.size + lm.nfev + int(fit.nfev), lm.stopped, costs.size, minima)


def finish(joint: JointProblem, phi: FloatArray, bounds: tuple[FloatArray, FloatArray]) -> Any:
    """A minimum converged to the end by ``least_squares`` (a few steps from the batch's)."""
    return least_squares(
        joint.residuals, phi, jac=joint.jacobian, bounds=bounds,
        method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=300,
    )  # fmt: skip

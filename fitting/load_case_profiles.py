"""Profile-likelihood intervals of the constants of a load-case fit.

For each constant the sum of squares is minimised over the other five with
that constant held, stepping outward from the optimum (steps of its Wald
standard error, doubling) until the minimum has risen by the 95 % threshold or
the bound is reached; the crossing is then found by Brent's method on the
profile. An end that the bound reaches first is open (None): the data do not
close it within the bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq, least_squares

from fitting.search import Budget
from fitting.uncertainty import CHI2_95

__all__ = ["OutOfTimeError", "profile_interval"]

FloatArray = npt.NDArray[np.float64]

#: Outward steps before giving up on an end, in doublings of the Wald standard error.
_MAX_STEPS = 12


class OutOfTimeError(Exception):
    """The time budget ran out while a profile was traced."""


class _Profile:
    """The profile of coordinate ``i`` of a least-squares problem in ``theta``."""

    def __init__(
        self,
        residuals: Callable[[FloatArray], FloatArray],
        jacobian: Callable[[FloatArray], FloatArray],
        theta: FloatArray,
        i: int,
        bounds: tuple[FloatArray, FloatArray],
        budget: Budget | None = None,
    ) -> None:
        self.residuals, self.jacobian, self.i = residuals, jacobian, i
        self.budget = budget
        self.others = [j for j in range(theta.size) if j != i]
        self.lower, self.upper = bounds[0][self.others], bounds[1][self.others]
        self.theta = theta
        self.nfev = 0

    def _full(self, x: float, rest: FloatArray) -> FloatArray:
        theta = np.empty(self.theta.size)
        theta[self.i], theta[self.others] = x, rest
        return theta

    def minimum(self, x: float, start: FloatArray) -> tuple[float, FloatArray]:
        """The least sum of squares with coordinate ``i`` at ``x``, and where it is.

        Raises :class:`OutOfTimeError` once the budget is spent."""
        if self.budget is not None and not self.budget.left():
            raise OutOfTimeError
        fit = least_squares(
            lambda rest: self.residuals(self._full(x, rest)),
            np.clip(start, self.lower, self.upper),
            jac=lambda rest: self.jacobian(self._full(x, rest))[:, self.others],
            bounds=(self.lower, self.upper),
            method="trf", x_scale="jac", xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=200,
        )  # fmt: skip
        self.nfev += int(fit.nfev)
        return float(2.0 * fit.cost), np.asarray(fit.x, dtype=np.float64)


def profile_interval(
    residuals: Callable[[FloatArray], FloatArray],
    jacobian: Callable[[FloatArray], FloatArray],
    theta: FloatArray,
    i: int,
    *,
    best: float,
    scale: float,
    se: float,
    bounds: tuple[FloatArray, FloatArray],
    budget: Budget | None = None,
) -> tuple[tuple[float | None, float | None], int]:
    """The 95 % profile interval of coordinate ``i`` (None where the bound comes first).

    Parameters
    ----------
    residuals, jacobian : callable
        Of the full coordinate vector ``theta``.
    theta : ndarray
        The optimum.
    i : int
        The coordinate profiled.
    best : float
        Sum of squares at the optimum.
    scale : float
        Noise variance the sum of squares is in units of (1 for known weights).
    se : float
        Wald standard error of coordinate ``i``: the first step.
    bounds : (ndarray, ndarray)
        Bounds of every coordinate.
    budget : Budget, optional
        Time limit: :class:`OutOfTimeError` is raised once it is spent.

    Returns
    -------
    ((low, high), nfev)
        The interval in ``theta``'s coordinate and the evaluations spent.
    """
    profile = _Profile(residuals, jacobian, theta, i, bounds, budget)
    threshold = CHI2_95 * scale
    ends: list[float | None] = []
    step0 = se if math.isfinite(se) and se > 0 else 0.1
    for side, limit in ((-1.0, bounds[0][i]), (1.0, bounds[1][i])):
        ends.append(_end(profile, side, limit, best, threshold, step0))
    return (ends[0], ends[1]), profile.nfev


def _end(
    profile: _Profile, side: float, limit: float, best: float, threshold: float, step0: float
) -> float | None:
    """Where the profile rises by ``threshold`` on one side, or None at the bound."""
    x0 = float(profile.theta[profile.i])
    inner, start, step = x0, profile.theta[profile.others], step0
    for _ in range(_MAX_STEPS):
        x = x0 + side * step
        if (x - limit) * side >= 0:
            x = limit
        cost, at = profile.minimum(x, start)
        if cost - best >= threshold:
            outer = x
            break
        if x == limit:
            return None
        inner, start, step = x, at, 2.0 * step
    else:
        return None

    def rise(y: float) -> float:
        return profile.minimum(y, start)[0] - best - threshold

    return float(brentq(rise, inner, outer, xtol=1e-4)) if inner != outer else outer

"""Which parameter sets fit equally well, and in which order to report them.

Two kinds of solutions are indistinguishable from the best:

* its **twin** (:func:`model.twin_values`): the two Kelvin-Voigt elements
  swapped, exactly the same ``H`` at every frequency. It is admissible when it
  is physical, lies inside the bounds and agrees with every fixed parameter; a
  prior may make it worse.
* other **local minima** of the search whose sum of squares is within
  ``chi2_{1, 0.95} = 3.841`` of the best (the data cannot reject them at 95 %).

Ranking rule (documented in ``docs/fitting.md``): physical plausibility first,
one point each for a rubber safety spring stiffer than the air spring
(``beta2 > 1``) and a reservoir larger than the bag (``alpha < 1``); then the
lower sum of squares; then the smaller ``alpha``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fitting.problem import Problem
from model import twin_values

__all__ = ["SAME_SOLUTION", "plausibility", "rank_key", "same_solution", "twin_point"]

FloatArray = npt.NDArray[np.float64]

#: Candidates closer than this in every internal coordinate are the same solution.
SAME_SOLUTION = 0.02


def same_solution(u: FloatArray, v: FloatArray) -> bool:
    """Whether internal points ``u`` and ``v`` are one solution (:data:`SAME_SOLUTION`); a
    point with a coordinate that is not a number counts as the same solution (no new one)."""
    return not bool(np.max(np.abs(u - v)) > SAME_SOLUTION)


def plausibility(values: dict[str, float]) -> int:
    """Points of physical plausibility (0-2) of a parameter set."""
    return int(values["beta2"] > 1.0) + int(values["alpha"] < 1.0)


def rank_key(values: dict[str, float], cost: float) -> tuple[int, float, float]:
    """Sort key: most plausible first, then lower cost, then smaller alpha."""
    return (-plausibility(values), round(cost, 9), values["alpha"])


def twin_point(problem: Problem, u: FloatArray) -> tuple[FloatArray | None, str]:
    """The twin of ``u`` in internal coordinates, or None with the reason.

    Returns
    -------
    u_twin : ndarray or None
        Internal coordinates of the twin when admissible.
    reason : str
        Why there is no admissible twin (empty when there is one).
    """
    v = problem.value_dict(u)
    a, b1, b2, x1, x2 = twin_values(v["alpha"], v["beta1"], v["beta2"], v["xi1"], v["xi2"])
    tw = {"alpha": a, "beta1": b1, "beta2": b2, "xi1": x1, "xi2": x2, "stiffness": v["stiffness"]}
    desc = ", ".join(f"{k}={tw[k]:.4g}" for k in ("alpha", "beta1", "beta2", "xi1", "xi2"))
    if a <= 0:
        return None, (
            "no twin: beta2 <= beta1 (1 + beta1), so swapping the two elements gives alpha <= 0"
        )
    for name, fixed in problem.fixed.items():
        if not np.isclose(tw[name], fixed, rtol=1e-9, atol=0.0):
            return None, (
                f"the twin ({desc}) is excluded because {name} is fixed at {fixed:g}; "
                "fixing it is what resolves the twins"
            )
    for i, name in enumerate(problem.free):
        x = tw[name]
        lo = np.exp(problem.lower[i]) if problem.is_log[i] else problem.lower[i]
        hi = np.exp(problem.upper[i]) if problem.is_log[i] else problem.upper[i]
        if not lo <= x <= hi:
            return None, (
                f"the twin ({desc}) has exactly the same transmissibility but lies outside "
                f"the bounds ({name} = {x:.4g} not in [{lo:g}, {hi:g}]), so it is not reported; "
                "widen the bounds if it may be the true set"
            )
    return problem.to_internal(tw), ""

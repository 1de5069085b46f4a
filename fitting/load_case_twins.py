"""The closed-form twins of a load-case fit, where its layout lets a case take one alone.

One measurement has two parameter sets with exactly the same ``H``
(:mod:`model.twins`): the twin keeps ``beta1`` and ``k`` and moves ``alpha,
beta2, xi1, xi2``. In a load campaign the shared constants tie the cases
together and the twin of one case is not a solution. Where the reservoir, the
orifice and the rubber spring are all fitted per case (:mod:`fitting.load_case_layout`)
nothing ties them, and each case may take its twin or not: every combination
fits exactly as well. The search may find some of them; these are all of them.
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from fitting.load_case_problem import A, JointProblem
from model.twins import twin_values

__all__ = ["twin_points"]

FloatArray = npt.NDArray[np.float64]

#: Points returned at most (one case's twin, then two cases', ...).
MAX_TWINS = 8
_A_INV = np.linalg.inv(A)


def _case_twin(joint: JointProblem, phi: FloatArray, c: int) -> dict[int, float] | None:
    """The entries of ``phi`` of case ``c``'s own that give its twin, or None where the twin
    is not physical or would move a constant the case shares."""
    u = joint.case_coordinates(phi, c)
    alpha, beta1, beta2, xi1, xi2 = twin_values(*np.exp(u[:5]))
    if alpha <= 0:
        return None
    u_twin = np.append(np.log([alpha, beta1, beta2, xi1, xi2]), u[5])
    theta_twin = _A_INV @ (u_twin - (joint.offsets[c] - A @ joint.plan.offsets[c]))
    own = [k for k, (_, case) in enumerate(joint.plan.names) if case == c]
    x = phi.copy()
    for k in own:  # an entry of the case's own is its log-constant, one to one
        x[k] = theta_twin[int(np.argmax(joint.plan.maps[c][:, k]))]
    if np.max(np.abs(joint.case_log_constants(x, c) - theta_twin)) > 1e-9:
        return None  # the twin moves a shared or fixed constant
    return {k: float(x[k]) for k in own}


def twin_points(
    joint: JointProblem, phi: FloatArray, bounds: tuple[FloatArray, FloatArray]
) -> list[FloatArray]:
    """The points, inside the bounds, where some cases take their twin and the others keep
    ``phi``'s values (at most :data:`MAX_TWINS`; none when the layout shares what the twin
    moves)."""
    singles = [t for c in range(len(joint.cases)) if (t := _case_twin(joint, phi, c))]
    out: list[FloatArray] = []
    for size in range(1, len(singles) + 1):
        for combo in itertools.combinations(singles, size):
            x = phi.copy()
            for entries in combo:
                for k, value in entries.items():
                    x[k] = value
            if np.all((x >= bounds[0]) & (x <= bounds[1])):
                out.append(x)
            if len(out) >= MAX_TWINS:
                return out
    return out

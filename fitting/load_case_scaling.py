"""The second stage of a load-case fit: residuals in units of the noise, priors added.

The search runs on the residuals as measured (or weighted, when every case has
its standard deviations). Without weights the noise of the magnitude and of
the phase are then estimated apart from the best fit's residuals (their sizes
differ in general: a rig's phase is often the noisier), the rows divided by
them, the priors' rows added, and the minima the search found converged again
in these units, with the closed-form twins where the layout lets a case take
its own (:mod:`fitting.load_case_twins`). The sum of squares is then a
chi-square: the alternatives are the distinct minima within
:data:`fitting.uncertainty.CHI2_95` of the best.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.load_case_problem import JointProblem
from fitting.load_case_search import SAME, Searched, finish, in_range
from fitting.load_case_twins import twin_points
from fitting.search import Budget
from fitting.statistics import noise_level
from fitting.uncertainty import CHI2_95

__all__ = ["Scaled", "noise_levels", "rescale"]

FloatArray = npt.NDArray[np.float64]


@dataclass
class Scaled:
    """The problem in chi-square units, its best fit and the alternatives.

    Attributes
    ----------
    joint : JointProblem
        Rows in units of the noise, the priors' rows added.
    fit : scipy.optimize.OptimizeResult
        The best minimum (``cost`` is half its chi-square).
    alternatives : list of (ndarray, float, str)
        Other distinct minima, their chi-squares (within ``CHI2_95`` of the best) and
        why they are there (``"local minimum"``, ``"twin"``).
    noise : (float, float or None)
        The noise of the magnitude [ln] and of the phase [rad] the rows are divided
        by (1 and None with weights).
    estimated : bool
        Whether the noise was estimated from the residuals.
    nfev : int
        Evaluations spent here.
    skipped : bool
        Whether the time budget left minima unconverged (alternatives not looked for).
    """

    joint: JointProblem
    fit: Any
    alternatives: list[tuple[FloatArray, float, str]]
    noise: tuple[float, float | None]
    estimated: bool
    nfev: int
    skipped: bool = False


def noise_levels(joint: JointProblem, phi: FloatArray) -> tuple[float, float | None]:
    """The noise of the magnitude rows and of the phase rows of every case at ``phi``.

    Parameters
    ----------
    joint : JointProblem
        Its rows as fitted (with the relative weights a dynamic-stiffness case carries).
    phi : ndarray
        The best fit.

    Returns
    -------
    (float, float or None)
        The standard deviation of the magnitude rows [ln] and of the phase rows [rad]
        (None without phase), each with the degrees of freedom shared out in proportion
        to its rows (:func:`fitting.statistics.noise_level`).
    """
    mags, phases = [], []
    for c, pr in enumerate(joint.problems):
        rows = pr.residuals(joint.case_coordinates(phi[None, :], c))[0]
        mags.append(rows[: pr.n_points])
        if pr.w_phase is not None:
            phases.append(rows[pr.n_points : 2 * pr.n_points])
    parts = [np.concatenate(mags)] + ([np.concatenate(phases)] if phases else [])
    share = max(joint.n_data - joint.n_free, 1) / joint.n_data
    levels = [noise_level(x, max(share * x.size, 1.0), False) for x in parts]
    return levels[0], (levels[1] if len(levels) > 1 else None)


@in_range
def rescale(
    joint: JointProblem,
    found: Searched,
    priors: Mapping[str, tuple[float, float]],
    bounds: tuple[FloatArray, FloatArray],
    budget: Budget,
) -> Scaled:
    """The problem in chi-square units with its priors, and its minima converged again.

    Parameters
    ----------
    joint : JointProblem
        The problem the search ran on.
    found : Searched
        Its best fit and other minima.
    priors : mapping of str to (float, float)
        Checked priors on constants (:func:`fitting.load_case_layout.check_priors`).
    bounds : (ndarray, ndarray)
        The log-box.
    budget : Budget
        Time limit: once spent, only the best is converged again (the alternatives are
        then not looked for, and ``Scaled.skipped`` says so).

    Returns
    -------
    Scaled

    Raises
    ------
    IdentificationError
        The sum of squares cannot be evaluated in these units (a prior or a noise level
        of absurd size).

    Notes
    -----
    A minimum of the search (or a closed-form twin) is converged again only where its
    chi-square, before, is within twice the threshold of the best's: the rescaling
    moves a minimum by far less than that, a prior by no more than its own rows.
    """
    estimated = not joint.weighted
    noise = noise_levels(joint, found.fit.x) if estimated else (1.0, None)
    scaled = joint.rescaled(noise, priors)
    points = [(found.fit.x, "local minimum"), *((x, "local minimum") for x, _ in found.minima)]
    points += [(x, "twin") for x in twin_points(joint, found.fit.x, bounds)]
    with np.errstate(over="ignore", invalid="ignore"):
        chi2 = scaled.costs(np.array([x for x, _ in points]))
    if not np.isfinite(chi2[0]):
        raise ValueError("the sum of squares in units of the noise, priors added, is not finite")
    near = [p for p, c in zip(points, chi2, strict=True) if c - chi2[0] < 2 * CHI2_95]
    fits: list[tuple[Any, str]] = []
    skipped = False
    for x, reason in near:
        if fits and not budget.left():
            skipped = True
            break
        fits.append((finish(scaled, x, bounds), reason))
    nfev = len(points) + sum(int(f.nfev) for f, _ in fits)
    fits.sort(key=lambda item: float(item[0].cost))
    return Scaled(scaled, fits[0][0], _alternatives(fits), noise, estimated, nfev, skipped)


def _alternatives(fits: list[tuple[Any, str]]) -> list[tuple[FloatArray, float, str]]:
    """The fits after the first that are distinct and within the threshold of it."""
    best = fits[0][0]
    out: list[tuple[FloatArray, float, str]] = []
    for f, reason in fits[1:]:
        distinct = all(np.max(np.abs(f.x - y)) > SAME for y in [best.x, *(x for x, _, _ in out)])
        if distinct and 2.0 * (f.cost - best.cost) < CHI2_95:
            out.append((np.asarray(f.x, dtype=np.float64), float(2.0 * f.cost), reason))
    return out

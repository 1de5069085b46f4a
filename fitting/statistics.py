"""The statistics and the report of a fit: residual sizes, chi-square, information criteria.

What :func:`fitting.identify` reports of its solutions besides the parameters:
:func:`fit_statistics` (the ``statistics`` of a result), :func:`fit_report`
(lmfit's report text) and :func:`noise_level` (the noise estimated from the
residuals when the measurement carries no weights).
"""

from __future__ import annotations

import math
from typing import Any

import lmfit
import numpy as np
import numpy.typing as npt

from fitting.problem import Problem
from fitting.result import Solution
from fitting.uncertainty import to_value

__all__ = ["fit_report", "fit_statistics", "noise_level", "value_bounds"]

FloatArray = npt.NDArray[np.float64]


def noise_level(r: FloatArray, dof: float, robust: bool) -> float:
    """Standard deviation of residuals ``r`` with ``dof`` degrees of freedom (MAD if robust)."""
    if robust:
        mad = float(np.median(np.abs(r - np.median(r))))
        scale = 1.4826 * mad * math.sqrt(r.size / dof)
    else:
        scale = math.sqrt(float(np.sum(r**2)) / dof)
    return max(scale, 1e-12)


def fit_statistics(
    problem: Problem,
    u: FloatArray,
    noise_sd: float,
    estimated: bool,
    phase_noise_sd: float | None = None,
) -> dict[str, Any]:
    """The fit statistics of a solution ``u``: residual sizes, chi-square, information criteria.

    With the noise ``estimated`` from the residuals the chi-square is the sum of squared
    scaled residuals, and AIC and BIC take the Gaussian likelihood of unknown variance.
    """
    mag, ph = problem.data_residual_parts(u)
    n = problem.measurement.n_points
    k = problem.n_free
    db = 20.0 / math.log(10.0)
    rmse_db = float(np.sqrt(np.mean((db * mag) ** 2)))
    y_db = db * problem.log_magnitude
    ss_tot = float(np.sum((y_db - y_db.mean()) ** 2))
    r2 = 1.0 - float(np.sum((db * mag) ** 2)) / ss_tot if ss_tot > 0 else 0.0
    if estimated:  # in the relative weights, when the data have them
        w = problem.relative_weights
        chi2 = float(np.sum((mag * w) ** 2) + (0.0 if ph is None else np.sum((ph * w) ** 2)))
    else:
        w = problem.w_mag * problem.noise_scale
        chi2 = float(np.sum((mag * w) ** 2))
        if ph is not None:
            assert problem.w_phase is not None
            chi2 += float(np.sum((ph * problem.w_phase * problem.phase_noise_scale) ** 2))
    n_data = problem.n_data
    dof = max(n_data - k, 1)
    if estimated:
        aic = n_data * math.log(max(chi2, 1e-300) / n_data) + 2 * k
        bic = n_data * math.log(max(chi2, 1e-300) / n_data) + k * math.log(n_data)
    else:
        aic = chi2 + 2 * k
        bic = chi2 + k * math.log(n_data)
    return {
        "n_points": n,
        "n_residuals": n_data,
        "n_free": k,
        "rmse_db": rmse_db,
        "r_squared": r2,
        "chi2": chi2,
        "chi2_reduced": chi2 / dof,
        "aic": aic,
        "bic": bic,
        "noise_sd": noise_sd,
        "phase_noise_sd_rad": phase_noise_sd,
        "noise_estimated": estimated,
    }


def value_bounds(problem: Problem) -> dict[str, tuple[float, float]]:
    """The bounds of each free parameter, in values (not internal coordinates)."""
    return {
        name: (to_value(problem, i, problem.lower[i]), to_value(problem, i, problem.upper[i]))
        for i, name in enumerate(problem.free)
    }


def fit_report(
    bounds: dict[str, tuple[float, float]],
    top: Solution,
    stats: dict[str, Any],
    method: str,
    nfev: int,
) -> str:
    """lmfit's report of the top solution: bounds (``value_bounds``), fixed values,
    errors, correlations."""
    params = lmfit.Parameters()
    for name, est in top.parameters.items():
        if est.fixed:
            params.add(name, value=est.value, vary=False)
            continue
        lo, hi = bounds[name]
        params.add(name, value=est.value, min=lo, max=hi)
        params[name].stderr = est.stderr
    names, matrix = top.correlation_names, top.correlation
    for i, a in enumerate(names):
        params[a].correl = {b: matrix[i][j] for j, b in enumerate(names) if j != i}
    head = "\n".join(
        [
            "[[Fit Statistics]]",
            f"    # fitting method   = {method}",
            f"    # function evals   = {nfev}",
            f"    # data points      = {stats['n_residuals']}",
            f"    # variables        = {stats['n_free']}",
            f"    chi-square         = {stats['chi2']:.8g}",
            f"    reduced chi-square = {stats['chi2_reduced']:.8g}",
            f"    Akaike info crit   = {stats['aic']:.8g}",
            f"    Bayesian info crit = {stats['bic']:.8g}",
        ]
    )
    return head + "\n" + str(lmfit.fit_report(params))

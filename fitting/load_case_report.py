"""What a load-case fit reports: estimates, each case at its load, warnings, statistics."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.adequacy import runs_warning
from fitting.load_case_problem import JointProblem, LoadCase
from fitting.result import ParameterEstimate
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load

__all__ = [
    "G",
    "alternative",
    "area",
    "case_report",
    "constant_estimates",
    "estimates",
    "fit_warnings",
    "fixed_estimate",
    "information_inverse",
]

FloatArray = npt.NDArray[np.float64]
Ends = tuple[float | None, float | None]

#: Standard gravity [m/s^2], for the effective area ``m g / p_g``.
G = 9.80665
#: A relative spread of ``m g / p_g`` over the cases above which they do not share one area.
_AREA_SPREAD = 0.05
#: A case whose RMS residual is this many times the other cases' (their median) does not fit.
_CASE_MISFIT = 2.0
_CASE_PARAMETERS = ("alpha", "beta1", "beta2", "xi1", "xi2", "stiffness")


def estimates(
    theta: FloatArray, cov: FloatArray, profiles: list[Ends] | None = None
) -> list[ParameterEstimate]:
    """Estimates of log-coded quantities ``theta``: standard errors from ``cov``; 95 %
    intervals from the ``profiles`` (log ends, None where open) or else Wald's."""
    out = []
    for i in range(theta.size):
        se = float(math.sqrt(cov[i, i])) if np.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.inf
        value = float(math.exp(theta[i]))
        if profiles is not None:
            low, high = profiles[i]
            ci = (None if low is None else math.exp(low), None if high is None else math.exp(high))
            bounded = None not in ci
        else:
            bounded = math.isfinite(se) and se < math.log(100.0) / 1.96
            half = 1.96 * se
            ci = (value * math.exp(-half), value * math.exp(half)) if bounded else (None, None)
        out.append(ParameterEstimate(
            value=value, stderr=value * se if math.isfinite(se) else None, ci95=ci,
            fixed=False, identifiable=bounded,
        ))  # fmt: skip
    return out


def fixed_estimate(value: float) -> ParameterEstimate:
    """The estimate of a quantity held at ``value``."""
    return ParameterEstimate(value=value, stderr=None, ci95=(None, None), fixed=True,
                             identifiable=True)  # fmt: skip


def constant_estimates(
    joint: JointProblem, phi_estimates: list[ParameterEstimate]
) -> dict[str, ParameterEstimate]:
    """The constants of the air spring: the shared (or pressure-scaled) ones and the fixed,
    in :data:`CONSTANT_NAMES` order; a constant fitted per case is in each case's report."""
    plan, out = joint.plan, {}
    for name in CONSTANT_NAMES:
        if name in plan.fixed:
            out[name] = fixed_estimate(plan.fixed[name])
        elif plan.sharing[name] != "per_case":
            k = plan.index(name, 0)
            assert k is not None
            out[name] = phi_estimates[k]
    return out


def _stiffness(
    joint: JointProblem, phi: FloatArray, cov: FloatArray, c: int, profiles: list[Ends] | None
) -> ParameterEstimate:
    """``k`` of case ``c``: the bag constant times the absolute pressure, with its interval."""
    u = joint.case_coordinates(phi, c)
    kb = joint.plan.index("bag_stiffness_per_pa_m", c)
    if kb is None:
        return fixed_estimate(float(math.exp(u[5])))
    shift = u[5] - phi[kb]  # ln p
    ends = None
    if profiles is not None:
        low, high = profiles[kb]
        ends = [(None if low is None else low + shift, None if high is None else high + shift)]
    return estimates(u[5:], np.array([[cov[kb, kb]]]), ends)[0]


def information_inverse(J: FloatArray) -> FloatArray:
    """``(J^T J)^-1``: the covariance of rows in units of the noise (infinite if singular)."""
    try:
        return np.asarray(np.linalg.inv(J.T @ J), dtype=np.float64)
    except np.linalg.LinAlgError:
        return np.full((J.shape[1], J.shape[1]), np.inf)


def _case_estimates(
    joint: JointProblem, phi: FloatArray, cov: FloatArray, c: int, profiles: list[Ends] | None
) -> dict[str, ParameterEstimate]:
    """The five of case ``c`` (Wald, by the delta method) and its ``k``."""
    G_c = joint.maps[c]
    est = dict(
        zip(_CASE_PARAMETERS, estimates(joint.case_coordinates(phi, c), G_c @ cov @ G_c.T),
            strict=True)
    )  # fmt: skip
    est["stiffness"] = _stiffness(joint, phi, cov, c, profiles)
    return est


def alternative(
    joint: JointProblem,
    phi: FloatArray,
    cov: FloatArray,
    chi2: tuple[float, float],
    reason: str,
) -> dict[str, Any]:
    """Another solution that fits as well as the best: its constants and each case's k and
    five, with Wald intervals, its chi-square and the best's (``chi2``), and why it is
    there (``"local minimum"``, ``"twin"``)."""
    phi_estimates = estimates(phi, cov)
    cases = []
    for c, case in enumerate(joint.cases):
        est = _case_estimates(joint, phi, cov, c, None)
        cases.append({
            "label": case.label,
            "stiffness": est.pop("stiffness").to_dict(),
            "parameters": {k: v.to_dict() for k, v in est.items()},
        })  # fmt: skip
    return {
        "constants": {k: v.to_dict() for k, v in constant_estimates(joint, phi_estimates).items()},
        "cases": cases,
        "statistics": {"chi2": chi2[0], "delta_chi2": chi2[0] - chi2[1]},
        "reason": reason,
    }


def case_report(
    joint: JointProblem,
    phi: FloatArray,
    cov: FloatArray,
    c: int,
    profiles: list[Ends] | None,
    phi_estimates: list[ParameterEstimate],
) -> dict[str, Any]:
    """One case at its load: k and the five with their intervals, figures, residual sizes.

    ``k``'s interval is the bag constant's (its profile, when given); the five's
    are Wald's (delta method). A constant fitted per case is reported here.
    """
    case = joint.cases[c]
    est = _case_estimates(joint, phi, cov, c, profiles)
    params = parameters_at_load(
        AirSpringConstants(*np.exp(joint.case_log_constants(phi, c))), mass=case.mass,
        gauge_pressure_pa=case.gauge_pressure_pa, ambient_pressure_pa=joint.ambient_pa,
    )  # fmt: skip
    mag, ph = joint.case_residuals(phi, c)
    dimensional = params.to_dimensional().as_dict()
    dimensional.pop("mass")
    rms_db = float(np.sqrt(np.mean((20.0 / math.log(10.0) * mag) ** 2)))
    report = {
        "label": case.label,
        "mass": case.mass,
        "gauge_pressure_pa": case.gauge_pressure_pa,
        "stiffness": est.pop("stiffness").to_dict(),
        "parameters": {k: v.to_dict() for k, v in est.items()},
        "dimensional": dimensional,
        "statistics": {"n_points": case.measurement.n_points, "rmse_db": rms_db},
        "residuals": {
            "frequency_hz": case.measurement.frequency_hz.tolist(),
            "log_magnitude": mag.tolist(),
            "phase_rad": None if ph is None else ph.tolist(),
        },
    }
    own = [(n, k) for k, (n, d) in enumerate(joint.plan.names) if d == c]
    if own:
        report["constants"] = {n: phi_estimates[k].to_dict() for n, k in own}
    return report


def fit_warnings(joint: JointProblem, phi: FloatArray, loads: dict[str, float]) -> list[str]:
    """Cases that do not fit the shared constants, and loads that do not share one area."""
    out = []
    mean_sq = [np.mean(np.square(np.concatenate([r for r in joint.case_residuals(phi, c)
                                                  if r is not None])))
               for c in range(len(joint.cases))]  # fmt: skip
    for c, case in enumerate(joint.cases):
        name = case.label or f"case {c + 1}"
        typical = float(np.median([m for k, m in enumerate(mean_sq) if k != c]))
        if typical > 0 and mean_sq[c] > _CASE_MISFIT**2 * typical:
            out.append(
                f"{name} does not fit the shared constants: its residuals are "
                f"{math.sqrt(mean_sq[c] / typical):.1f} times the others' (a wrong mass or "
                "pressure, another air spring, or a change between the measurements)"
            )
        mag, _ = joint.case_residuals(phi, c)
        structured = runs_warning(mag) if mean_sq[c] > 1e-18 else None  # not round-off
        if structured:
            out.append(f"{name}: {structured}")
    if loads["spread"] > _AREA_SPREAD:
        out.append(
            f"the loads imply effective areas m g / p_g from {loads['min']:.4g} to "
            f"{loads['max']:.4g} m^2 ({100 * loads['spread']:.0f} % apart): the cases do not "
            "share one effective area, or a mass or a pressure is wrong"
        )
    return out


def area(cases: list[LoadCase]) -> dict[str, float]:
    """The effective area ``m g / p_g`` of the cases [m^2]: mean, min, max, relative spread."""
    areas = [c.mass * G / c.gauge_pressure_pa for c in cases]
    mean = float(np.mean(areas))
    return {
        "value": mean,
        "min": min(areas),
        "max": max(areas),
        "spread": (max(areas) - min(areas)) / mean,
    }

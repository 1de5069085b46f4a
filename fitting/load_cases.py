"""Identification of an air spring's six constants from several load cases at once.

One measurement leaves ``k`` to be given and the twin open. Load cases of the
same air spring at different gauge pressures share six constants
(:mod:`model.load_constants`), and with two pressures or more these pin every
case's ``k`` and tell the twin from the truth: the twin of a case would need a
rubber spring that changes with the pressure.

In log-constants ``theta`` each case's internal coordinates of
:class:`~fitting.problem.Problem` (``ln alpha, ln beta1, ln beta2, ln xi1,
ln xi2, ln k``) are affine, ``u = A theta + b_case``: the joint residuals are
the cases' residuals stacked, their Jacobian the cases' Jacobians times ``A``.
The search is a seeded Sobol scan of the constants' box scored by the compiled
model, the best polished by ``scipy.optimize.least_squares``; intervals are
Wald intervals in log-constants (this version: no profile likelihood yet).
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares
from scipy.stats import qmc

from fitting.adequacy import runs_warning
from fitting.load_case_band import log_covariance
from fitting.load_case_profiles import profile_interval
from fitting.measurement import Measurement
from fitting.options import FitOptions, IntervalMethod
from fitting.problem import Problem
from fitting.result import ParameterEstimate
from model import __version__
from model.errors import (
    IdentificationError,
    NotIdentifiableError,
    OptionError,
    ParameterError,
)
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load
from model.physical import STANDARD_ATMOSPHERE_PA

__all__ = [
    "CONSTANT_BOUNDS",
    "LoadCase",
    "LoadCaseResult",
    "identify_load_cases",
]

FloatArray = npt.NDArray[np.float64]

#: Standard gravity [m/s^2], for the effective area ``m g / p_g``.
G = 9.80665

#: Default bounds of the constants, wide around railway air springs (an effective area
#: of 0.1-0.6 m^2, bag and reservoir of 10-500 l, rubber springs of 0.1-100 MN/m).
CONSTANT_BOUNDS: dict[str, tuple[float, float]] = {
    "bag_stiffness_per_pa_m": (0.01, 100.0),
    "reservoir_stiffness_per_pa_m": (0.001, 100.0),
    "area_slope_m": (1e-4, 10.0),
    "orifice_damping_n_s_per_m": (10.0, 1e7),
    "rubber_stiffness_n_per_m": (1e4, 1e9),
    "rubber_damping_n_s_per_m": (10.0, 1e7),
}

#: ``u = A theta + b``: rows ln alpha, ln beta1, ln beta2, ln xi1, ln xi2, ln k; columns the
#: log-constants in :data:`model.load_constants.CONSTANT_NAMES` order.
_A = np.array(
    [
        [-1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [-0.5, 0.0, 0.0, 1.0, 0.0, 0.0],
        [-0.5, 0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
)
#: Case parameters far beyond any bound the single fit would use: the joint fit bounds
#: the constants, not the cases.
_WIDE = {n: (1e-12, 1e12) for n in ("alpha", "beta1", "beta2", "xi1", "xi2")}
#: A relative spread of ``m g / p_g`` over the cases above which they do not share one area.
_AREA_SPREAD = 0.05
#: A case whose RMS residual is this many times the other cases' (their median) does not fit.
_CASE_MISFIT = 2.0


@dataclass(frozen=True)
class LoadCase:
    """One measurement of the air spring at one load.

    Parameters
    ----------
    measurement : Measurement
        Its transmissibility.
    mass : float
        Body mass m [kg] carried at this load.
    gauge_pressure_pa : float
        Gauge pressure p_g of the bag at this load [Pa].
    label : str
        A name for the case in results and warnings (``"tare"``, ``"laden"``).
    """

    measurement: Measurement
    mass: float
    gauge_pressure_pa: float
    label: str = ""


@dataclass
class LoadCaseResult:
    """The constants, each case at its load, and how well they fit (:meth:`to_dict`)."""

    constants: dict[str, ParameterEstimate]
    effective_area_m2: dict[str, float]
    cases: list[dict[str, Any]]
    statistics: dict[str, Any]
    correlation: dict[str, Any]
    warnings: list[str]
    converged: bool
    message: str
    nfev: int
    elapsed_s: float
    provenance: dict[str, Any]
    alternatives: list[dict[str, Any]] = field(default_factory=list)

    def values(self) -> AirSpringConstants:
        """The estimated constants."""
        return AirSpringConstants(**{k: v.value for k, v in self.constants.items()})

    def log_covariance(self) -> FloatArray:
        """Covariance of the log-constants (:data:`CONSTANT_NAMES` order), for
        :func:`fitting.load_case_band.curve_band`: the 95 % band at any load.

        Raises
        ------
        ParameterError
            A constant whose standard error is not finite (the band is unbounded).
        """
        return log_covariance(
            {k: v.value for k, v in self.constants.items()},
            {k: v.stderr for k, v in self.constants.items()},
            self.correlation["names"],
            self.correlation["matrix"],
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "constants": {k: v.to_dict() for k, v in self.constants.items()},
            "effective_area_m2": self.effective_area_m2,
            "cases": self.cases,
            "alternatives": self.alternatives,
            "statistics": self.statistics,
            "correlation": self.correlation,
            "warnings": self.warnings,
            "converged": self.converged,
            "message": self.message,
            "nfev": self.nfev,
            "elapsed_s": self.elapsed_s,
            "provenance": self.provenance,
        }


class _Joint:
    """The cases' residuals as functions of the log-constants ``theta``."""

    def __init__(self, cases: list[LoadCase], ambient_pa: float, weighting: bool) -> None:
        self.cases = cases
        self.ambient_pa = ambient_pa
        # the cases' residuals share one noise level: weights only when every case has them
        weighting = weighting and all(c.measurement.noise_known for c in cases)
        self.problems: list[Problem] = []
        self.offsets: list[FloatArray] = []
        for case in cases:
            p = case.gauge_pressure_pa + ambient_pa
            log_damping = -0.5 * math.log(case.mass) - math.log(2.0) - 0.5 * math.log(p)
            self.offsets.append(
                np.array([0.0, math.log(case.gauge_pressure_pa / p), -math.log(p),
                          log_damping, log_damping, math.log(p)])
            )  # fmt: skip
            # the stiffness given is a scale for the nondimensional frequency only: it is
            # estimated, as every case's k is, from the constants
            options = FitOptions(
                estimate_stiffness=True,
                bounds={**_WIDE, "stiffness": (1.0, 1e15)},
                weighting=weighting,
            )
            self.problems.append(
                Problem(case.measurement, mass=case.mass, stiffness=1e6, options=options)
            )
        self.weighted = all(pr.weighted for pr in self.problems)
        self.n_data = sum(pr.n_data for pr in self.problems)

    def case_coordinates(self, theta: FloatArray, c: int) -> FloatArray:
        """Internal coordinates of case ``c`` for log-constants ``theta`` (K, 6) or (6,)."""
        return np.asarray(theta @ _A.T + self.offsets[c], dtype=np.float64)

    def costs(self, thetas: FloatArray) -> FloatArray:
        """Sum of squared residuals of every candidate, shape ``(K,)`` (no priors are set)."""
        total = np.zeros(thetas.shape[0])
        for c, pr in enumerate(self.problems):
            total += pr.cost(self.case_coordinates(thetas, c))
        return total

    def residuals(self, theta: FloatArray) -> FloatArray:
        parts = []
        for c, pr in enumerate(self.problems):
            r = pr.residuals(self.case_coordinates(theta, c)[None, :])[0]
            parts.append(r[: pr.n_data])
        return np.concatenate(parts)

    def jacobian(self, theta: FloatArray) -> FloatArray:
        parts = []
        for c, pr in enumerate(self.problems):
            _, J = pr.residuals_and_jacobian(self.case_coordinates(theta, c)[None, :])
            parts.append(J[0][: pr.n_data] @ _A)
        return np.vstack(parts)

    def case_residuals(self, theta: FloatArray, c: int) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of case ``c``: ln|H| and phase [rad]."""
        return self.problems[c].data_residual_parts(self.case_coordinates(theta, c))


#: Loads beyond these are unit errors, not air springs: mass [kg] and pressures [Pa].
_LIMITS = {"mass": 1e7, "gauge_pressure_pa": 1e8, "ambient_pressure_pa": 1e7}


def _positive(where: str, value: Any, limit: float) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(where, f"must be a number, got {value!r}")
    if not (math.isfinite(float(value)) and 0 < float(value) <= limit):
        raise ParameterError(where, f"must be positive and at most {limit:g}, got {value!r}")


def _check_cases(cases: list[LoadCase], ambient_pa: float) -> None:
    """Refuse what cannot pin the constants: fewer than two pressures, bad loads."""
    if not cases:
        raise IdentificationError("no load cases given")
    _positive("ambient_pressure_pa", ambient_pa, _LIMITS["ambient_pressure_pa"])
    for i, case in enumerate(cases):
        for name in ("mass", "gauge_pressure_pa"):
            _positive(f"cases.{i}.{name}", getattr(case, name), _LIMITS[name])
    pressures = {round(c.gauge_pressure_pa + ambient_pa, 6) for c in cases}
    if len(pressures) < 2:
        raise NotIdentifiableError(
            f"{len(cases)} load case(s) at one gauge pressure cannot pin the constants: at one "
            "pressure the transmissibility fixes five numbers, not six, and leaves k and the "
            "twin open. Add a measurement at another load (another gauge pressure), e.g. tare "
            "and laden; the further apart the pressures, the tighter the constants"
        )


def _search(joint: _Joint, lower: FloatArray, upper: FloatArray, starts: int, seed: int) -> Any:
    """Sobol starts over the box scored at once, the best polished; the best fit found.

    An overflow of the model on the way (inputs of absurd units) is an IdentificationError.
    """
    try:
        return _scan_and_polish(joint, lower, upper, starts, seed)
    except (ValueError, ArithmeticError) as exc:
        raise IdentificationError(
            "the model cannot be evaluated for these load cases: it overflows during the fit "
            f"({exc}); check the units (mass in kg, pressures in Pa, frequencies in Hz) and the "
            "bounds"
        ) from exc


def _check_options(intervals: str, max_starts: int) -> None:
    if intervals not in ("profile", "wald"):
        raise OptionError("intervals", f"choose from profile, wald; got {intervals!r}")
    if isinstance(max_starts, bool) or not isinstance(max_starts, int) or not max_starts >= 1:
        raise OptionError("max_starts", f"a whole number >= 1, got {max_starts!r}")


def _scan_and_polish(
    joint: _Joint, lower: FloatArray, upper: FloatArray, starts: int, seed: int
) -> Any:
    sobol = qmc.Sobol(d=6, scramble=True, seed=seed).random(starts)
    thetas = lower + sobol * (upper - lower)
    # scored a chunk at a time: memory bounded whatever the starts and points
    costs = np.concatenate([joint.costs(thetas[k : k + _CHUNK]) for k in range(0, starts, _CHUNK)])
    best, nfev = None, starts
    for i in np.argsort(costs)[:_POLISHED]:
        fit = least_squares(
            joint.residuals, thetas[i], jac=joint.jacobian, bounds=(lower, upper),
            method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=300,
        )  # fmt: skip
        nfev += int(fit.nfev)
        if best is None or fit.cost < best.cost:
            best = fit
    return best, nfev


#: Starts scored per compiled call.
_CHUNK = 256
#: Starts polished by least squares.
_POLISHED = 8


def _estimates(
    theta: FloatArray,
    cov: FloatArray,
    names: tuple[str, ...] = CONSTANT_NAMES,
    profiles: list[tuple[float | None, float | None]] | None = None,
) -> dict[str, ParameterEstimate]:
    """Estimates of log-coded quantities ``theta``: standard errors from ``cov``; 95 %
    intervals from the ``profiles`` (log ends, None where open) or else Wald's."""
    out = {}
    for i, name in enumerate(names):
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
        out[name] = ParameterEstimate(
            value=value, stderr=value * se if math.isfinite(se) else None, ci95=ci,
            fixed=False, identifiable=bounded,
        )  # fmt: skip
    return out


def _case_report(
    joint: _Joint,
    theta: FloatArray,
    cov: FloatArray,
    c: int,
    bag_profile: tuple[float | None, float | None] | None,
) -> dict[str, Any]:
    """One case at its load: k and the five with their intervals, figures, residual sizes.

    ``k`` is the bag constant times the absolute pressure: its interval is the bag
    constant's (its profile, when given); the five's are Wald's (delta method).
    """
    case = joint.cases[c]
    u = joint.case_coordinates(theta, c)
    names = ("alpha", "beta1", "beta2", "xi1", "xi2", "stiffness")
    est = _estimates(u, _A @ cov @ _A.T, names)
    if bag_profile is not None:
        shift = u[5] - theta[0]  # ln p
        low, high = bag_profile
        ends = (None if low is None else low + shift, None if high is None else high + shift)
        k_cov = np.array([[cov[0, 0]]])
        est["stiffness"] = _estimates(u[5:], k_cov, ("stiffness",), [ends])["stiffness"]
    params = parameters_at_load(
        AirSpringConstants(*np.exp(theta)), mass=case.mass,
        gauge_pressure_pa=case.gauge_pressure_pa, ambient_pressure_pa=joint.ambient_pa,
    )  # fmt: skip
    mag, ph = joint.case_residuals(theta, c)
    dimensional = params.to_dimensional().as_dict()
    dimensional.pop("mass")
    rms_db = float(np.sqrt(np.mean((20.0 / math.log(10.0) * mag) ** 2)))
    return {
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


def _warnings(joint: _Joint, theta: FloatArray, area: dict[str, float]) -> list[str]:
    """Cases that do not fit the shared constants, and loads that do not share one area."""
    out = []
    mean_sq = [np.mean(np.square(np.concatenate([r for r in joint.case_residuals(theta, c)
                                                  if r is not None])))
               for c in range(len(joint.cases))]  # fmt: skip
    for c, case in enumerate(joint.cases):
        name = case.label or f"case {c}"
        typical = float(np.median([m for k, m in enumerate(mean_sq) if k != c]))
        if typical > 0 and mean_sq[c] > _CASE_MISFIT**2 * typical:
            out.append(
                f"{name} does not fit the shared constants: its residuals are "
                f"{math.sqrt(mean_sq[c] / typical):.1f} times the others' (a wrong mass or "
                "pressure, another air spring, or a change between the measurements)"
            )
        mag, _ = joint.case_residuals(theta, c)
        structured = runs_warning(mag) if mean_sq[c] > 1e-18 else None  # not round-off
        if structured:
            out.append(f"{name}: {structured}")
    if area["spread"] > _AREA_SPREAD:
        out.append(
            f"the loads imply effective areas m g / p_g from {area['min']:.4g} to "
            f"{area['max']:.4g} m^2 ({100 * area['spread']:.0f} % apart): the cases do not "
            "share one effective area, or a mass or a pressure is wrong"
        )
    return out


def _area(cases: list[LoadCase]) -> dict[str, float]:
    areas = [c.mass * G / c.gauge_pressure_pa for c in cases]
    mean = float(np.mean(areas))
    return {
        "value": mean,
        "min": min(areas),
        "max": max(areas),
        "spread": (max(areas) - min(areas)) / mean,
    }


def identify_load_cases(
    cases: list[LoadCase],
    *,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
    bounds: dict[str, tuple[float, float]] | None = None,
    weighting: bool = True,
    intervals: IntervalMethod = "profile",
    max_starts: int = 512,
    seed: int = 0,
) -> LoadCaseResult:
    """Estimate the six constants of an air spring from load cases at different pressures.

    Parameters
    ----------
    cases : list of LoadCase
        Measurements of one air spring, at two gauge pressures or more.
    ambient_pressure_pa : float
        p_atm [Pa].
    bounds : mapping of str to (float, float), optional
        Positive bounds replacing :data:`CONSTANT_BOUNDS` for some constants.
    weighting : bool
        Use the measurements' sigma or coherence as weights (only when all have them).
    intervals : {"profile", "wald"}
        95 % intervals of the constants and each case's ``k``: profile likelihood or Wald.
    max_starts, seed : int
        Sobol starts of the search, and their seed.

    Returns
    -------
    LoadCaseResult
    Raises
    ------
    NotIdentifiableError
        Fewer than two distinct pressures (one case, or all at one load).
    ParameterError
        A case's mass or pressure that is not positive (``cases.1.mass``).
    OptionError, IdentificationError
        A bound or option refused; a model overflowing for these inputs.
    """
    t0 = time.perf_counter()
    _check_cases(cases, ambient_pressure_pa)
    if intervals not in ("profile", "wald"):
        raise OptionError("intervals", f"choose from profile, wald; got {intervals!r}")
    if isinstance(max_starts, bool) or not isinstance(max_starts, int) or not max_starts >= 1:
        raise OptionError("max_starts", f"a whole number >= 1, got {max_starts!r}")
    box = _box(bounds or {})
    lower = np.log([box[n][0] for n in CONSTANT_NAMES])
    upper = np.log([box[n][1] for n in CONSTANT_NAMES])
    joint = _Joint(cases, ambient_pressure_pa, weighting)
    fit, nfev = _search(joint, lower, upper, max_starts, seed)
    theta = fit.x
    chi2, noise_sd, cov, singular = _covariance(joint, theta, float(2.0 * fit.cost))
    se = np.sqrt(np.diag(cov))
    profiles, spent = (
        _profiles(joint, theta, chi2, noise_sd**2, se, (lower, upper))
        if intervals == "profile"
        else (None, 0)
    )
    nfev, area = nfev + spent, _area(cases)
    constants = _estimates(theta, cov, profiles=profiles)
    warnings = _warnings(joint, theta, area) + _on_bound(theta, lower, upper)
    warnings += _undetermined(constants)
    message = f"identified the 6 constants from {len(cases)} load cases ({joint.n_data} residuals)"
    return LoadCaseResult(
        constants=constants,
        effective_area_m2={"value": area["value"], "min": area["min"], "max": area["max"]},
        cases=[
            _case_report(joint, theta, cov, c, None if profiles is None else profiles[0])
            for c in range(len(cases))
        ],
        statistics=_statistics(joint, chi2, noise_sd, singular),
        correlation={"names": list(CONSTANT_NAMES), "matrix": (cov / np.outer(se, se)).tolist()},
        warnings=warnings,
        converged=bool(fit.success),
        message=message if fit.success else f"not converged: {fit.message}",
        nfev=nfev,
        elapsed_s=time.perf_counter() - t0,
        provenance=_provenance(cases, ambient_pressure_pa, box, max_starts, seed)
        | {"intervals": intervals},
    )


def _undetermined(constants: dict[str, ParameterEstimate]) -> list[str]:
    return [
        f"{name} is not determined by the data: its 95% interval is open (it reaches its "
        "bound); measure at pressures further apart, add a load case, or measure with phase"
        for name, est in constants.items()
        if None in est.ci95
    ]


def _box(bounds: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """The bounds in force: the defaults, some replaced; refused naming the bound."""
    for name, pair in bounds.items():
        if name not in CONSTANT_BOUNDS:
            raise OptionError(
                f"bounds.{name}", f"not a constant; choose from {', '.join(CONSTANT_NAMES)}"
            )
        low, high = (float(v) for v in pair)
        if not (0 < low < high and math.isfinite(high)):
            raise OptionError(f"bounds.{name}", f"give 0 < low < high, got [{low:g}, {high:g}]")
    return {**CONSTANT_BOUNDS, **{k: (float(v[0]), float(v[1])) for k, v in bounds.items()}}


def _on_bound(theta: FloatArray, lower: FloatArray, upper: FloatArray) -> list[str]:
    return [
        f"{n} sits on its bound: widen it if the physics allows"
        for i, n in enumerate(CONSTANT_NAMES)
        if min(theta[i] - lower[i], upper[i] - theta[i]) < 1e-6
    ]


def _covariance(
    joint: _Joint, theta: FloatArray, chi2: float
) -> tuple[float, float, FloatArray, FloatArray]:
    """The sum of squares, the noise level (estimated without weights), the covariance of
    the log-constants and the singular values of the Jacobian; refused when the
    information has a zero direction."""
    J = joint.jacobian(theta)
    noise_sd = 1.0 if joint.weighted else math.sqrt(chi2 / max(joint.n_data - 6, 1))
    singular = np.asarray(np.linalg.svd(J, compute_uv=False), dtype=np.float64)
    if singular[-1] <= 1e-9 * singular[0]:
        raise NotIdentifiableError(
            "the load cases do not pin the constants (the information has a zero direction): "
            "measure at pressures further apart, over a wider band or with phase"
        )
    cov = np.asarray(np.linalg.inv(J.T @ J) * noise_sd**2, dtype=np.float64)
    return chi2, noise_sd, cov, singular


def _profiles(
    joint: _Joint,
    theta: FloatArray,
    best: float,
    scale: float,
    se: FloatArray,
    bounds: tuple[FloatArray, FloatArray],
) -> tuple[list[tuple[float | None, float | None]], int]:
    """The profile interval of every constant (log ends), and the evaluations spent."""
    out, nfev = [], 0
    for i in range(len(CONSTANT_NAMES)):
        try:
            ends, spent = profile_interval(
                joint.residuals, joint.jacobian, theta, i, best=best, scale=scale,
                se=float(se[i]), bounds=bounds,
            )  # fmt: skip
        except (ValueError, ArithmeticError):
            ends, spent = (None, None), 0  # the profile left the model's range: not bounded
        out.append(ends)
        nfev += spent
    return out, nfev


def _statistics(
    joint: _Joint, chi2: float, noise_sd: float, singular: FloatArray
) -> dict[str, Any]:
    return {
        "chi2": chi2 / noise_sd**2,
        "n_residuals": joint.n_data,
        "n_free": 6,
        "noise_sd": noise_sd,
        "noise_estimated": not joint.weighted,
        "smallest_singular_value_ratio": float(singular[-1] / singular[0]),
    }


def _provenance(
    cases: list[LoadCase],
    ambient_pa: float,
    box: dict[str, tuple[float, float]],
    max_starts: int,
    seed: int,
) -> dict[str, Any]:
    return {
        "version": __version__,
        "inputs_sha256": [c.measurement.sha256 for c in cases],
        "ambient_pressure_pa": ambient_pa,
        "bounds": {k: list(v) for k, v in box.items()},
        "max_starts": max_starts,
        "seed": seed,
        "intervals": "wald",
    }

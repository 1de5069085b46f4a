"""Identification of an air spring's six constants from several load cases at once.

One measurement leaves ``k`` to be given and the twin open. Load cases of the
same air spring at different gauge pressures share six constants
(:mod:`model.load_constants`), and with two pressures or more these pin every
case's ``k`` and tell the twin from the truth: the twin of a case would need a
rubber spring that changes with the pressure.

A constant may instead be fixed, fitted per case, or (the orifice damping)
scaled with the absolute pressure (:mod:`fitting.load_case_layout`). The joint
problem (:mod:`fitting.load_case_problem`) is searched by a seeded Sobol scan
of the box scored by the compiled model, the best starts converged together
(:mod:`fitting.load_case_search`); the intervals are profile-likelihood
(:mod:`fitting.load_case_profiles`) or Wald intervals in the log-values.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.load_case_band import log_covariance
from fitting.load_case_layout import Layout, check_priors, layout
from fitting.load_case_problem import JointProblem, LoadCase
from fitting.load_case_profiles import OutOfTimeError, profile_interval
from fitting.load_case_report import (
    G,
    alternative,
    area,
    case_report,
    constant_estimates,
    estimates,
    fit_warnings,
    information_inverse,
)
from fitting.load_case_scaling import Scaled, rescale
from fitting.load_case_search import POLISHED, search
from fitting.options import IntervalMethod, option_specs
from fitting.result import ParameterEstimate
from fitting.search import Budget
from fitting.stiffness_data import as_transmissibility
from fitting.uncertainty import CHI2_95
from model import __version__
from model.errors import (
    IdentificationError,
    NotIdentifiableError,
    OptionError,
    ParameterError,
)
from model.load_constants import CONSTANT_NAMES, AirSpringConstants
from model.physical import STANDARD_ATMOSPHERE_PA

__all__ = [
    "CONSTANT_BOUNDS",
    "G",
    "LoadCase",
    "LoadCaseResult",
    "identify_load_cases",
]

FloatArray = npt.NDArray[np.float64]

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
        """The estimated constants (a pressure-scaled orifice damping at zero gauge pressure).

        Raises
        ------
        ParameterError
            A constant fitted per case: the air spring has no one value of it.
        """
        per_case = [n for n in CONSTANT_NAMES if n not in self.constants]
        if per_case:
            raise ParameterError(
                f"sharing.{per_case[0]}", "was fitted per case: each case has its own value"
            )
        return AirSpringConstants(**{k: v.value for k, v in self.constants.items()})

    @property
    def sharing(self) -> dict[str, str]:
        """The sharing mode of each constant (:mod:`fitting.load_case_layout`)."""
        return dict(self.provenance["sharing"])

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


#: Loads beyond these are unit errors, not air springs: mass [kg] and pressures [Pa].
_LIMITS = {"mass": 1e7, "gauge_pressure_pa": 1e8, "ambient_pressure_pa": 1e7}


def _positive(where: str, value: Any, limit: float) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(where, f"must be a number, got {value!r}")
    if not (math.isfinite(float(value)) and 0 < float(value) <= limit):
        raise ParameterError(where, f"must be positive and at most {limit:g}, got {value!r}")


def _check_cases(cases: list[LoadCase], ambient_pa: float) -> None:
    """Refuse what cannot pin the constants: fewer than two pressures, bad loads.

    At one pressure even a constant fixed leaves the twin of that load open.
    """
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


def _check_options(intervals: str, max_starts: int, time_budget_s: float | None) -> None:
    if intervals not in ("profile", "wald"):
        raise OptionError("intervals", f"choose from profile, wald; got {intervals!r}")
    if isinstance(max_starts, bool) or not isinstance(max_starts, int) or not max_starts >= 1:
        raise OptionError("max_starts", f"a whole number >= 1, got {max_starts!r}")
    if time_budget_s is not None:
        option_specs()["time_budget_s"][0].check_number("time_budget_s", time_budget_s)


def _within_budget(
    fields: dict[str, Any],
    budget: Budget,
    searched: tuple[int, int, bool],
    starts: int,
    skipped: list[str],
    now: float,
) -> dict[str, Any]:
    """The fields, told what the time budget left undone (if it left anything) and whether
    it ran out by ``now`` (of time.perf_counter), the time the result reports as its end."""
    (stopped, scored, unsought), undone = searched, []
    if scored < starts:
        undone.append(f"the search scored {scored} of its {starts} starts")
    if stopped:
        best = min(POLISHED, scored)
        undone.append(f"{stopped} of the search's {best} best starts stopped before converging")
    if unsought:
        undone.append("the other minima were not converged again (alternatives not sought)")
    if skipped:
        undone.append(f"the intervals of {', '.join(skipped)} were not profiled (open)")
    if not undone and budget.out_of_time(now):
        undone.append("while the result was made")
    if not undone:
        return fields
    note = f"{budget.exhausted}: {'; '.join(undone)}"
    return fields | {
        "warnings": [note, *fields["warnings"]],
        "converged": False,
        "message": f"not converged: {note}",
    }


def identify_load_cases(
    cases: list[LoadCase],
    *,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    sharing: Mapping[str, str] | None = None,
    priors: Mapping[str, tuple[float, float]] | None = None,
    weighting: bool = True,
    intervals: IntervalMethod = "profile",
    max_starts: int = 512,
    seed: int = 0,
    time_budget_s: float | None = None,
    progress: Callable[[Mapping[str, Any]], None] | None = None,
) -> LoadCaseResult:
    """Estimate the six constants of an air spring from load cases at different pressures.

    Parameters
    ----------
    cases : list of LoadCase
        Measurements of one air spring, at two gauge pressures or more: each a
        transmissibility or a dynamic stiffness (fitted through ``H = K / (K - m
        omega^2)`` with the case's mass, :mod:`fitting.stiffness_data`).
    ambient_pressure_pa : float
        p_atm [Pa].
    fixed : mapping of str to float, optional
        Constants held at a value (their units).
    bounds : mapping of str to (float, float), optional
        Positive bounds replacing :data:`CONSTANT_BOUNDS` for some constants.
    sharing : mapping of str to str, optional
        ``"shared"`` (default), ``"per_case"``, or for the orifice damping
        ``"proportional_to_pressure"`` (:mod:`fitting.load_case_layout`).
    priors : mapping of str to (float, float), optional
        Gaussian priors ``(mean, standard deviation)`` on constants, in their units
        (on ``c1_0`` for a pressure-scaled orifice damping; on each case's value for
        a constant fitted per case).
    weighting : bool
        Use the measurements' sigma or coherence as weights (only when all have them);
        otherwise the noise of the magnitude and of the phase are estimated apart.
    intervals : {"profile", "wald"}
        95 % intervals of the constants and each case's ``k``: profile likelihood or Wald.
    max_starts, seed : int
        Sobol starts of the search, and their seed.
    time_budget_s : float, optional
        Wall-time budget [s] (the rule of ``FitOptions.time_budget_s``; None:
        no limit): past it the search scores and iterates no further start, no
        other minimum is converged again and no further interval is profiled
        (those left are open), and the result says ``converged: false`` with a
        warning naming what was left undone.
    progress : callable, optional
        Called as each stage begins, as for :func:`fitting.identify`:
        ``{"stage": "search"}``, then ``{"stage": "intervals", "starts_done",
        "intervals_done", "intervals_total"}`` before the intervals and as each is done.

    Returns
    -------
    LoadCaseResult

    Raises
    ------
    NotIdentifiableError
        Fewer than two distinct pressures, or data that leave a combination of the
        estimated values free.
    ParameterError
        A case's mass or pressure that is not positive (``cases.1.mass``), a fixed
        value that is not (``fixed.area_slope_m``).
    OptionError, IdentificationError
        A bound, mode or option refused; a model overflowing for these inputs.
    """
    t0 = time.perf_counter()
    _check_cases(cases, ambient_pressure_pa)
    cases = [replace(c, measurement=as_transmissibility(c.measurement, c.mass)) for c in cases]
    _check_options(intervals, max_starts, time_budget_s)
    budget = Budget(2**62, math.inf if time_budget_s is None else float(time_budget_s), start=t0)
    box = _box(bounds or {})
    joint = _joint(cases, ambient_pressure_pa, weighting, sharing or {}, fixed or {})
    plan = joint.plan
    checked_priors = check_priors(priors or {}, plan)
    log_box = (
        np.log([box[n][0] for n, _ in plan.names]),
        np.log([box[n][1] for n, _ in plan.names]),
    )
    tell = progress or (lambda stage: None)
    tell({"stage": "search"})
    found = search(joint, log_box, max_starts, seed, budget)
    scaled = rescale(joint, found, checked_priors, log_box, budget)
    stage = {"stage": "intervals", "starts_done": found.scored, "intervals_total": joint.n_free}
    fields, spent, skipped = _appraise(
        scaled, intervals, log_box, budget, lambda done: tell(stage | {"intervals_done": done})
    )
    now = time.perf_counter()  # one time for the last look at the budget and the elapsed time
    return LoadCaseResult(
        **_within_budget(fields, budget, (found.stopped, found.scored, scaled.skipped),
                         max_starts, [_labels(plan)[i] for i in skipped], now),
        nfev=found.nfev + scaled.nfev + spent,
        elapsed_s=now - t0,
        provenance=_provenance(cases, ambient_pressure_pa, box, plan, max_starts, seed)
        | {"intervals": intervals, "time_budget_s": time_budget_s, "priors": {
            k: list(v) for k, v in checked_priors.items()}},
    )  # fmt: skip


def _appraise(
    scaled: Scaled,
    intervals: str,
    log_box: tuple[FloatArray, FloatArray],
    budget: Budget,
    done: Callable[[int], None],
) -> tuple[dict[str, Any], int, list[int]]:
    """The fields of the best fit and its alternatives, the evaluations the profiles spent,
    and the values the budget left unprofiled; ``done`` is told how many intervals are
    done, before the first and as each is."""
    joint, fit = scaled.joint, scaled.fit
    chi2 = float(2.0 * fit.cost)
    cov, singular = _covariance(joint, fit.x)
    done(0 if intervals == "profile" else joint.n_free)  # Wald's come at once
    profiles, spent, skipped = (
        _profiles(joint, fit.x, (chi2, np.sqrt(np.diag(cov))), log_box, budget, done)
        if intervals == "profile"
        else (None, 0, [])
    )
    fields = _fields(joint, fit, cov, profiles, log_box, (chi2, scaled, singular))
    fields["alternatives"] = [
        alternative(joint, x, information_inverse(joint.jacobian(x)), (c, chi2), reason)
        for x, c, reason in scaled.alternatives
    ]
    if scaled.alternatives:
        fields["warnings"].append(
            f"{len(scaled.alternatives)} other solution(s) fit the data as well (chi-square "
            f"within {CHI2_95:.2f} of the best): see alternatives; fix a constant, add a prior "
            "or a load case at another pressure to tell them apart"
        )
    return fields, spent, skipped


def _joint(
    cases: list[LoadCase],
    ambient_pa: float,
    weighting: bool,
    sharing: Mapping[str, str],
    fixed: Mapping[str, float],
) -> JointProblem:
    """The joint problem of the cases, its values laid out by sharing mode."""
    ratios = [math.log((c.gauge_pressure_pa + ambient_pa) / ambient_pa) for c in cases]
    return JointProblem(cases, ambient_pa, weighting, layout(len(cases), ratios, sharing, fixed))


def _fields(
    joint: JointProblem,
    fit: Any,
    cov: FloatArray,
    profiles: list[tuple[float | None, float | None]] | None,
    box: tuple[FloatArray, FloatArray],
    stats: tuple[float, Scaled, FloatArray],
) -> dict[str, Any]:
    """The fields of the :class:`LoadCaseResult` that the optimum ``fit.x`` gives."""
    phi, n_cases = fit.x, len(joint.cases)
    phi_estimates = estimates(phi, cov, profiles)
    loads = area(joint.cases)
    warnings = fit_warnings(joint, phi, loads) + _on_bound(joint.plan, phi, *box)
    warnings += _undetermined(joint.plan, phi_estimates)
    message = _message(joint.plan, n_cases, joint.n_data)
    return {
        "constants": constant_estimates(joint, phi_estimates),
        "effective_area_m2": {k: loads[k] for k in ("value", "min", "max")},
        "cases": [case_report(joint, phi, cov, c, profiles, phi_estimates) for c in range(n_cases)],
        "statistics": _statistics(joint, *stats),
        "correlation": _correlation(joint.plan, cov),
        "warnings": warnings,
        "converged": bool(fit.success),
        "message": message if fit.success else f"not converged: {fit.message}",
    }


def _message(plan: Layout, n_cases: int, n_data: int) -> str:
    per_case = sorted({n for n, c in plan.names if c is not None})
    held = [f"{len(plan.fixed)} fixed"] if plan.fixed else []
    held += [f"{', '.join(per_case)} per case"] if per_case else []
    what = f"the {6 - len(plan.fixed)} constants" if not per_case else f"{len(plan.names)} values"
    extra = f"; {'; '.join(held)}" if held else ""
    return f"identified {what} from {n_cases} load cases ({n_data} residuals{extra})"


def _labels(plan: Layout) -> list[str]:
    """The name of each estimated value: the constant, and ``.c`` for case ``c``'s own."""
    return [n if c is None else f"{n}.{c}" for n, c in plan.names]


def _correlation(plan: Layout, cov: FloatArray) -> dict[str, Any]:
    se = np.sqrt(np.diag(cov))
    return {"names": _labels(plan), "matrix": (cov / np.outer(se, se)).tolist()}


def _undetermined(plan: Layout, phi_estimates: list[ParameterEstimate]) -> list[str]:
    return [
        f"{name} is not determined by the data: its 95% interval is open (it reaches its "
        "bound); measure at pressures further apart, add a load case, or measure with phase"
        for name, est in zip(_labels(plan), phi_estimates, strict=True)
        if None in est.ci95
    ]


def _box(bounds: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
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


def _on_bound(plan: Layout, phi: FloatArray, lower: FloatArray, upper: FloatArray) -> list[str]:
    return [
        f"{n} sits on its bound: widen it if the physics allows"
        for i, n in enumerate(_labels(plan))
        if min(phi[i] - lower[i], upper[i] - phi[i]) < 1e-6
    ]


def _covariance(joint: JointProblem, phi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The covariance of the log-values (rows in units of the noise) and the singular values
    of the Jacobian; refused when the information has a zero direction."""
    J = joint.jacobian(phi)
    singular = np.asarray(np.linalg.svd(J, compute_uv=False), dtype=np.float64)
    if singular[-1] <= 1e-9 * singular[0]:
        raise NotIdentifiableError(
            "the load cases do not pin the constants (the information has a zero direction): "
            "measure at pressures further apart, over a wider band or with phase, or fix a "
            "constant, share one fitted per case, or give a prior (options.priors)"
        )
    return information_inverse(J), singular


def _profiles(
    joint: JointProblem,
    phi: FloatArray,
    at: tuple[float, FloatArray],
    bounds: tuple[FloatArray, FloatArray],
    budget: Budget,
    done: Callable[[int], None],
) -> tuple[list[tuple[float | None, float | None]], int, list[int]]:
    """The profile interval of every estimated value (log ends) from the best's chi-square
    and standard errors ``at``, the evaluations spent, and the values left unprofiled (open)
    when the budget ran out; ``done`` is told the count as each ends."""
    best, se = at
    out: list[tuple[float | None, float | None]] = []
    nfev, skipped = 0, []
    for i in range(phi.size):
        try:
            ends, spent = profile_interval(
                joint.residuals, joint.jacobian, phi, i, best=best, scale=1.0,
                se=float(se[i]), bounds=bounds, budget=budget,
            )  # fmt: skip
        except OutOfTimeError:
            ends, spent = (None, None), 0
            skipped.append(i)
        except (ValueError, ArithmeticError):
            ends, spent = (None, None), 0  # the profile left the model's range: not bounded
        out.append(ends)
        nfev += spent
        done(i + 1)
    return out, nfev, skipped


def _statistics(
    joint: JointProblem, chi2: float, scaled: Scaled, singular: FloatArray
) -> dict[str, Any]:
    return {
        "chi2": chi2,
        "n_residuals": joint.n_data,
        "n_priors": joint.n_priors,
        "n_free": joint.n_free,
        "noise_sd": scaled.noise[0],
        "phase_noise_sd_rad": scaled.noise[1],
        "noise_estimated": scaled.estimated,
        "smallest_singular_value_ratio": float(singular[-1] / singular[0]),
    }


def _provenance(
    cases: list[LoadCase],
    ambient_pa: float,
    box: dict[str, tuple[float, float]],
    plan: Layout,
    max_starts: int,
    seed: int,
) -> dict[str, Any]:
    return {
        "version": __version__,
        "inputs_sha256": [c.measurement.sha256 for c in cases],
        "ambient_pressure_pa": ambient_pa,
        "bounds": {k: list(v) for k, v in box.items()},
        "fixed": dict(plan.fixed),
        "sharing": dict(plan.sharing),
        "max_starts": max_starts,
        "seed": seed,
    }

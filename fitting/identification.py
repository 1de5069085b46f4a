"""Identification of ``alpha, beta1, beta2, xi1, xi2`` (and optionally ``k``) from a measurement.

The procedure, in order:

1. Cut the measurement to the band; check there are at least twice as many
   points as free parameters.
2. When ``k`` is to be estimated too, refuse unless the Fisher information of
   all free parameters has full rank (a prior on ``stiffness`` or one of the
   five fixed is what pins the missing combination).
3. Global search (:mod:`fitting.search`): seeded Sobol starts in log-parameter
   space, the best polished together by batched Levenberg-Marquardt. Without
   known noise the noise level is estimated from the best fit and the weights
   rescaled, so that priors and intervals are in the right units.
4. When the search has not converged the best candidate, more compiled
   Levenberg-Marquardt iterations; for the robust (soft-L1) loss, or when those
   do not converge either, a final fit with lmfit (``least_squares``, analytic
   Jacobian). The fit report is lmfit's, from the final parameters.
5. Solutions the data cannot tell apart (:mod:`fitting.solutions`): the twin,
   other minima within ``chi2_{1,0.95}``; ranked by physical plausibility.
6. Uncertainty of every solution (:mod:`fitting.uncertainty`), beta1's interval
   shared between twins (:mod:`fitting.twin_intervals`), identifiability
   flags, adequacy checks, and plain-words warnings.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import lmfit
import numpy as np
import numpy.typing as npt

from fitting import kernels
from fitting.adequacy import misfit_warnings
from fitting.advice import (
    Advice,
    Severity,
    correlation_clusters,
    equal_fits_warning,
    not_converged_remedy,
    not_converged_warning,
    ordered,
)
from fitting.appraisal import Appraisal, Profiled
from fitting.diagnosis import diagnose
from fitting.measurement import Measurement
from fitting.options import FitOptions
from fitting.problem import Problem
from fitting.result import FitResult, Solution
from fitting.search import Budget, batched_levenberg_marquardt, global_search
from fitting.solutions import rank_key, same_solution, twin_point
from fitting.statistics import fit_report, fit_statistics, noise_level, value_bounds
from fitting.stiffness_data import as_transmissibility
from fitting.twin_intervals import share_twin_intervals
from fitting.uncertainty import CHI2_95, curvature
from model import DIMENSIONLESS_NAMES, SuspensionParameters, __version__, derived_figures
from model.errors import IdentificationError, MeasurementError, NotIdentifiableError, ParameterError

__all__ = ["identify"]

FloatArray = npt.NDArray[np.float64]

#: Most alternatives reported.
_MAX_ALTERNATIVES = 4


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(name, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(name, f"must be positive and finite, got {value!r}")
    return v


def _options(options: FitOptions | None, overrides: Mapping[str, Any]) -> FitOptions:
    if options is not None and overrides:
        raise IdentificationError(
            "give either options=FitOptions(...) or keyword options, not both"
        )
    if options is not None:
        return options
    known = set(FitOptions.__dataclass_fields__)
    for key in overrides:
        if key not in known:
            raise IdentificationError(
                f"{key!r} is not an option; choose from {', '.join(sorted(known))}"
            )
    return FitOptions(**dict(overrides))


#: The band must reach within this factor of the natural frequency sqrt(k/m)/(2 pi).
_BAND_REACH = 1e3
#: Frequency ratios beyond this (either way) are taken as a unit error.
_RATIO_LIMIT = 1e8


def _check_band(frequency_hz: FloatArray, mass: float, stiffness: float) -> None:
    """Refuse a band that says nothing about the suspension for this mass and stiffness.

    Far below ``f0 = sqrt(k/m) / (2 pi)`` the transmissibility is 1, far above it is
    ``-(1 + beta1) (f0/f)^2``: a band that lies wholly beyond a factor of 1000 either
    way carries no information on the five parameters, and it is almost always a unit
    error in the mass, the stiffness or the frequency.
    """
    f0 = math.sqrt(stiffness) / math.sqrt(mass) / (2.0 * math.pi)
    if not (math.isfinite(f0) and f0 > 0.0):
        lo = hi = math.inf
    else:
        lo, hi = float(frequency_hz[0]) / f0, float(frequency_hz[-1]) / f0
    if lo > _BAND_REACH or hi < 1.0 / _BAND_REACH or lo < 1 / _RATIO_LIMIT or hi > _RATIO_LIMIT:
        raise ParameterError(
            "stiffness",
            f"mass {mass:g} kg and stiffness {stiffness:g} N/m put the natural frequency "
            f"sqrt(k/m)/(2 pi) at {f0:.4g} Hz, but the measured band is {frequency_hz[0]:.4g}-"
            f"{frequency_hz[-1]:.4g} Hz ({lo:.3g} to {hi:.3g} times it): the data must "
            f"reach within a factor of {_BAND_REACH:g} of it (and no further than "
            f"{_RATIO_LIMIT:g} away) to say anything about the suspension. Check the units: "
            "mass in kg, stiffness in N/m, frequency in Hz",
        )


def _check_stiffness_identifiable(problem: Problem) -> None:
    """Refuse a request to estimate k unless the information has full rank."""
    probe = {**SuspensionParameters().dimensionless(), "stiffness": problem.stiffness}
    u = problem.clip(problem.to_internal(probe))
    curv = curvature(problem, u)
    if curv.rank < problem.n_free:
        direction = curv.null_directions[0]
        parts = ", ".join(
            f"{name} {c:+.2f}"
            for name, c in zip(problem.free, direction, strict=True)
            if abs(c) > 0.01
        )
        raise NotIdentifiableError(
            "stiffness cannot be estimated together with the other free parameters: for a known "
            "mass the transmissibility fixes the dynamic stiffness k*K(omega) in N/m, which has "
            "five free numbers, not six, so one combination of the parameters "
            f"(log-parameter direction: {parts}) leaves H unchanged. Give a prior on stiffness "
            "(a mean and standard deviation in N/m) or fix one of alpha, beta1, beta2, xi1, xi2."
        )


#: Evaluations of the final lmfit fit, at most (and no more than the budget has left): the
#: robust loss's fits of 30 random truths converged in 26 with 200, 28 with 1000.
_FINAL_FIT_NFEV = 1000


def _lmfit_polish(
    problem: Problem, u0: FloatArray, robust: bool, budget: Budget
) -> tuple[FloatArray, bool, str]:
    """Final fit with lmfit ``least_squares``; returns the point, success and message.

    It takes at most :data:`_FINAL_FIT_NFEV` evaluations, and no more than the budget
    has left; it is stopped when the time budget runs out (at 100 000 points an
    evaluation with its Jacobian takes some 50 ms: it ran 10.7 s past a spent budget
    there), and a stopped fit returns the best point it evaluated.
    """
    room = budget.max_nfev - budget.nfev
    if not budget.left():
        return u0.copy(), False, f"{budget.exhausted} before the final fit"
    params = _lmfit_parameters(problem, u0)
    best = _BestSeen(u0.copy(), robust)

    def internal(pars: lmfit.Parameters) -> FloatArray:
        theta = np.array([pars[n].value for n in problem.free], dtype=np.float64)
        logged = np.log(np.where(problem.is_log, theta, 1.0))
        return np.asarray(np.where(problem.is_log, logged, theta), dtype=np.float64)

    def residual(pars: lmfit.Parameters) -> FloatArray:
        if budget.out_of_time():
            raise _OutOfTimeError
        budget.spend(1)
        u = internal(pars)
        return best.seen(u, np.asarray(problem.residuals(u[None, :])[0], dtype=np.float64))

    def jacobian(pars: lmfit.Parameters) -> FloatArray:
        if budget.out_of_time():
            raise _OutOfTimeError
        u = internal(pars)
        _, J = problem.residuals_and_jacobian(u[None, :])
        theta = np.where(problem.is_log, np.exp(u), 1.0)
        return np.asarray(J[0] / theta, dtype=np.float64)

    mini = lmfit.Minimizer(residual, params)
    with warnings.catch_warnings():
        # lmfit's own standard errors may hit a singular covariance; ours come later
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            out = mini.least_squares(
                jac=jacobian,
                loss="soft_l1" if robust else "linear",
                f_scale=1.0,
                x_scale="jac",
                ftol=1e-12,
                xtol=1e-12,
                gtol=1e-12,
                max_nfev=min(_FINAL_FIT_NFEV, room),
            )
        except _OutOfTimeError:  # raised through lmfit and scipy by the functions above
            return best.u, False, f"{budget.exhausted} during the final fit"
    if out.aborted:  # its max_nfev: lmfit's params are then its last point
        if room >= _FINAL_FIT_NFEV:  # its own cap, not the budget's
            return best.u, False, f"it stopped at its cap of {_FINAL_FIT_NFEV} evaluations"
        return best.u, False, str(out.message)
    return internal(out.params), bool(out.success), str(out.message)


def _lmfit_parameters(problem: Problem, u0: FloatArray) -> lmfit.Parameters:
    """The free parameters at ``u0`` (physical values) within their bounds."""
    params = lmfit.Parameters()
    for i, name in enumerate(problem.free):
        lo, hi = problem.lower[i], problem.upper[i]
        x = float(np.clip(u0[i], lo, hi))
        if problem.is_log[i]:
            params.add(name, value=math.exp(x), min=math.exp(lo), max=math.exp(hi))
        else:
            params.add(name, value=x, min=lo, max=hi)
    return params


class _OutOfTimeError(Exception):
    """The time budget ran out during the final fit."""


@dataclass
class _BestSeen:
    """The lowest point a fit has evaluated, by its loss (``soft_l1`` when robust)."""

    u: FloatArray
    robust: bool
    loss: float = math.inf

    def seen(self, u: FloatArray, r: FloatArray) -> FloatArray:
        """Keep ``u`` if its residuals ``r`` are the lowest yet; returns ``r``."""
        z = r * r
        loss = float(np.sum(2.0 * (np.sqrt(1.0 + z) - 1.0) if self.robust else z))
        if loss < self.loss:
            self.u, self.loss = u.copy(), loss
        return r


# --- the stages of an identification, and what passes between them ---------------------


@dataclass
class _Setup:
    """Checked inputs: the measurement cut to the band, the options, the budget."""

    measurement: Measurement
    data: Measurement
    mass: float
    stiffness: float
    options: FitOptions
    budget: Budget
    unit: Problem  # with the measurement's own weights (or unit weights)


@dataclass
class _Found:
    """The candidates of the global search, best first, on the problem in its final weights."""

    problem: Problem
    U: FloatArray
    cost: FloatArray
    converged: npt.NDArray[np.bool_]
    n_starts: int
    noise_sd: float
    phase_noise_sd: float | None
    estimated: bool  # the noise estimated from the residuals (no weights in the data)


@dataclass
class _Candidate:
    """A solution to appraise: internal coordinates, chi-square, why it is reported."""

    u: FloatArray
    cost: float
    reason: str


@dataclass
class _Appraised:
    """A solution with its uncertainty, where it ended (a profile may move it), and its notes."""

    solution: Solution
    u: FloatArray
    cost: float
    notes: list[str]


def _set_up(
    measurement: Measurement,
    mass: float,
    stiffness: float,
    options: FitOptions | None,
    option_values: Mapping[str, Any],
    started: float,
) -> _Setup:
    """Check the inputs and cut the measurement to the band (steps 1 and 2); the time
    budget counts from ``started`` (of time.perf_counter)."""
    mass = _positive("mass", mass)
    stiffness = _positive("stiffness", stiffness)
    opts = _options(options, option_values)
    measurement = as_transmissibility(measurement, mass)  # a dynamic stiffness: its H
    data = measurement.within(*opts.band_hz)
    n_free = sum(1 for n in DIMENSIONLESS_NAMES if n not in opts.fixed) + int(
        opts.estimate_stiffness
    )
    if n_free == 0:
        raise IdentificationError("every parameter is fixed: nothing to identify")
    if data.n_points < 2 * n_free:
        raise MeasurementError(
            f"{data.n_points} points in the band {list(opts.band_hz)} Hz; at least "
            f"{2 * n_free} (twice the {n_free} free parameters) are needed",
            column="frequency_hz",
        )
    _check_band(data.frequency_hz, mass, stiffness)
    budget = Budget(opts.max_nfev, opts.time_budget_s, start=started)
    unit = Problem(data, mass=mass, stiffness=stiffness, options=opts)
    if opts.estimate_stiffness:
        _check_stiffness_identifiable(unit)
    return _Setup(measurement, data, mass, stiffness, opts, budget, unit)


def _search(s: _Setup) -> _Found:
    """The global search (step 3); without weights in the data, the noise level from the
    residuals of the best fit and the candidates re-converged in the rescaled weights."""
    opts, unit = s.options, s.unit
    search = global_search(unit, n_starts=opts.max_starts, seed=opts.seed, budget=s.budget)
    phase_noise_sd: float | None = None
    if unit.weighted:
        problem = unit
        U, cost, conv = search.U, search.cost, search.converged
        assert s.data.sigma_log_magnitude is not None
        noise_sd = float(np.sqrt(np.mean(s.data.sigma_log_magnitude**2)))
        if problem.w_phase is not None:
            phase_noise_sd = float(np.sqrt(np.mean((1.0 / problem.w_phase) ** 2)))
    else:
        # the magnitude and the phase rows apart (their noise differs in general); the
        # relative weight of the rows changes, so a few iterations from where they are
        r = unit.residuals(search.U[:1])[0][: unit.n_data]
        n = unit.n_points
        parts = [r[:n]] if unit.phase is None else [r[:n], r[n:]]
        dof = max(unit.n_data - unit.n_free, 1) / len(parts)
        scales = [noise_level(x, dof, opts.robust) for x in parts]
        noise_sd = scales[0]
        phase_noise_sd = scales[1] if len(scales) > 1 else None
        problem = Problem(
            s.data, mass=s.mass, stiffness=s.stiffness, options=opts,
            noise_scale=noise_sd, phase_noise_scale=phase_noise_sd,
        )  # fmt: skip
        if problem.priors or phase_noise_sd is not None:
            U, cost, conv = batched_levenberg_marquardt(
                problem, search.U, s.budget, tol=1e-7, mu0=1e-6
            )
        else:
            U, cost, conv = search.U, search.cost / noise_sd**2, search.converged
    order = np.argsort(cost, kind="stable")
    return _Found(
        problem, U[order], cost[order], conv[order], search.n_starts, noise_sd,
        phase_noise_sd, estimated=not unit.weighted,
    )  # fmt: skip


def _appraisal(s: _Setup, found: _Found) -> Appraisal:
    """The appraisal of the solutions, told whether the search ran out of budget."""
    appraisal = Appraisal(found.problem, s.options, s.budget)
    if s.budget.exhausted:
        appraisal.converged = False
        appraisal.messages.append(f"{s.budget.exhausted} during the global search")
    return appraisal


#: Iterations the best candidate gets beyond the search's when it has not converged there
#: (to the kernel's convergence test at a tolerance of 1e-10 of the cost), before lmfit's
#: ``least_squares`` is tried.
_MORE_ITERATIONS = 400


def _polish(found: _Found, appraisal: Appraisal) -> tuple[_Candidate, str]:
    """The best candidate finished (step 4), and the method: where the search has not
    converged it, more compiled iterations, then lmfit if those do not converge either;
    for the robust loss, which the search approximates by least squares, lmfit."""
    problem, opts, budget = found.problem, appraisal.options, appraisal.budget
    u_best, best_cost = found.U[0], float(found.cost[0])
    method = "global search + batched Levenberg-Marquardt (analytic Jacobian)"
    if found.converged[0] and not opts.robust:
        return _Candidate(u_best, best_cost, ""), method
    if not opts.robust:
        # a long valley: more compiled iterations first (a millisecond or two, where
        # lmfit's 200 evaluations in Python took some 90 ms, bench_fitting.py --polish-cost)
        U, cost, conv = batched_levenberg_marquardt(
            problem, found.U[:1], budget, max_iter=_MORE_ITERATIONS, tol=1e-10
        )
        method += ", then more Levenberg-Marquardt iterations"
        if cost[0] <= best_cost:
            u_best, best_cost = U[0], float(cost[0])
        if conv[0]:
            return _Candidate(u_best, best_cost, ""), method
    u_p, ok, lm_message = _lmfit_polish(problem, u_best, opts.robust, budget)
    cost_p = float(problem.cost(u_p[None, :])[0])
    method += ", then lmfit least_squares" + (" (soft_l1 loss)" if opts.robust else "")
    if opts.robust or cost_p <= best_cost:
        u_best, best_cost = u_p, cost_p
    # least squares: a search that converged, or a point no worse, stands; the robust
    # loss has only lmfit's own verdict (the search minimised least squares)
    if not ok and (opts.robust or not (found.converged[0] or cost_p <= found.cost[0])):
        appraisal.converged = False
        appraisal.messages.append(f"the final fit did not converge: {lm_message}")
    return _Candidate(u_best, best_cost, ""), method


def _candidates(found: _Found, best: _Candidate) -> tuple[list[_Candidate], str | None]:
    """The best, its twin, and other minima within the 95 % threshold (step 5); and why the
    twin is not among them, when it is not."""
    problem = found.problem
    out = [best]
    twin_u, twin_reason = twin_point(problem, best.u)
    twin_note: str | None = twin_reason or None
    if twin_u is not None:
        tc = float(problem.cost(twin_u[None, :])[0])
        if tc - best.cost < CHI2_95:
            out.append(_Candidate(twin_u, tc, "twin"))
        else:
            twin_note = (
                f"the twin has exactly the same transmissibility but the priors raise its "
                f"chi-square by {tc - best.cost:.2f}, so it is not reported"
            )
    for u_c, c_c, ok_c in zip(found.U[1:], found.cost[1:], found.converged[1:], strict=True):
        if c_c - best.cost >= CHI2_95 or len(out) > _MAX_ALTERNATIVES:
            break
        if ok_c and not any(same_solution(u_c, q.u) for q in out):
            out.append(_Candidate(u_c, float(c_c), "local minimum"))
    return out, twin_note


def _appraise(appraisal: Appraisal, candidates: list[_Candidate]) -> list[_Appraised]:
    """Each candidate's uncertainty (step 6), ranked by plausibility; each solution once, as a
    profile that found a better point moved its solution, maybe onto another candidate; the
    twins' beta1 intervals shared (profile intervals)."""
    problem = appraisal.problem
    profiled, rejected = _ranked(problem, [(c, appraisal.profile(c.u, c.cost)) for c in candidates])
    for c, rise in rejected:
        appraisal.messages.append(
            f"a {c.reason} is not reported: a profile moved another solution lower, and "
            f"its chi-square is {rise:.2f} above that one's"
        )
    distinct: list[tuple[_Candidate, Profiled]] = []
    for c, p in profiled:
        if not any(same_solution(p.u, q.u) for _, q in distinct):
            distinct.append((c, p))
    shared = [p for _, p in distinct]
    if appraisal.options.intervals == "profile":
        shared = share_twin_intervals(problem, shared)
    appraised = []
    for (c, _), p in zip(distinct, shared, strict=True):
        solution, u_final, notes = appraisal.solution(p, c.reason)
        appraised.append(_Appraised(solution, u_final, p.cost, notes))
    return appraised


def _ranked(
    problem: Problem, profiled: list[tuple[_Candidate, Profiled]]
) -> tuple[list[tuple[_Candidate, Profiled]], list[tuple[_Candidate, float]]]:
    """The profiled candidates the data do not reject, most plausible first, by where each
    profile left it; and those rejected, with their rise above the lowest: one that moved
    lower may leave another more than the 95 % threshold above it. (A cost that is not a
    number rejects nothing and is not rejected.)"""
    lowest = min((p.cost for _, p in profiled if math.isfinite(p.cost)), default=math.nan)
    kept = [(c, p) for c, p in profiled if not p.cost - lowest >= CHI2_95]
    rejected = [(c, p.cost - lowest) for c, p in profiled if p.cost - lowest >= CHI2_95]
    kept.sort(key=lambda cp: rank_key(problem.value_dict(cp[1].u), cp[1].cost))
    return kept, rejected


def _alternatives(found: _Found, solutions: list[_Appraised]) -> list[Solution]:
    """The solutions after the reported one, each with why it is reported."""
    problem = found.problem
    lowest = min(a.cost for a in solutions)
    top_twin, _ = twin_point(problem, solutions[0].u)
    out = []
    for a in solutions[1:]:
        if top_twin is not None and np.isfinite(a.u).all() and same_solution(a.u, top_twin):
            reason = (
                "twin of the reported solution: the two Kelvin-Voigt elements swapped, exactly "
                "the same transmissibility at every frequency, so no measurement of H can tell "
                "them apart"
            )
        else:
            reason = (
                f"another local minimum; its chi-square is higher by {a.cost - lowest:.2f}, "
                "which the data cannot reject at the 95% level"
            )
        chi2 = fit_statistics(problem, a.u, found.noise_sd, found.estimated)["chi2"]
        out.append(
            dataclasses.replace(
                a.solution,
                statistics={"chi2": chi2, "delta_chi2": a.cost - lowest},
                reason=reason,
                warnings=a.notes,
            )
        )
    return out


def _assessed(
    found: _Found, solutions: list[_Appraised], twin_note: str | None
) -> tuple[dict[str, Any], tuple[FloatArray, FloatArray | None], list[Advice]]:
    """The statistics, the residuals and the warnings of the top solution."""
    top = solutions[0]
    stats = fit_statistics(
        found.problem, top.u, found.noise_sd, found.estimated, found.phase_noise_sd
    )
    residuals = found.problem.data_residual_parts(top.u)
    advice = _advice(found, solutions, twin_note, stats, residuals)
    return stats, residuals, advice


def _advice(
    found: _Found,
    solutions: list[_Appraised],
    twin_note: str | None,
    stats: Mapping[str, Any],
    residuals: tuple[FloatArray, FloatArray | None],
) -> list[Advice]:
    """Everything the data cannot tell, and whether the model describes them."""
    top = solutions[0]
    advice: list[Advice] = []
    if len(solutions) > 1:
        advice.append(equal_fits_warning(len(solutions)))
    elif twin_note:
        advice.append(Advice(Severity.UNDETERMINED, twin_note))
    advice.extend(Advice(Severity.UNDETERMINED, note) for note in top.notes)
    names = top.solution.correlation_names
    advice.extend(correlation_clusters(names, top.solution.correlation) if names else [])
    misfit = misfit_warnings(stats, residuals)
    advice.extend(Advice(Severity.MODEL_MISFIT, w) for w in misfit)
    return advice


def _message(
    appraisal: Appraisal, found: _Found, n_points: int, n_alternatives: int, now: float
) -> str:
    """What happened, in words a person can act on; the budget checked once more first, at
    ``now`` (of time.perf_counter), the time the result reports as its end."""
    appraisal.budget.left(now)  # the deadline holds for everything, not only the iterations
    if appraisal.budget.exhausted and appraisal.converged:
        appraisal.converged = False
        appraisal.messages.append(f"{appraisal.budget.exhausted} while computing intervals")
    said = "; ".join(dict.fromkeys(appraisal.messages))
    if not appraisal.converged:
        return (
            f"not converged: {said}. The result is the best found so far and may not be the "
            f"global optimum; {not_converged_remedy(appraisal.budget.exhausted is not None)}"
        )
    message = f"identified {found.problem.n_free} parameters from {n_points} points" + (
        f"; {n_alternatives} alternative(s) fit equally well" if n_alternatives else ""
    )
    return message + (f" ({said})" if appraisal.messages else "")


def _figures(found: _Found, u: FloatArray, mass: float) -> tuple[dict[str, Any], dict[str, Any]]:
    """The derived figures and the dimensional elements of solution ``u``."""
    params = SuspensionParameters(**found.problem.value_dict(u), mass=mass)
    dimensional = params.to_dimensional().as_dict()
    dimensional.pop("mass")
    return derived_figures(params).as_dict(), dimensional


def identify(
    measurement: Measurement,
    *,
    mass: float,
    stiffness: float,
    options: FitOptions | None = None,
    progress: Callable[[Mapping[str, Any]], None] | None = None,
    **option_values: Any,
) -> FitResult:
    """Estimate ``alpha, beta1, beta2, xi1, xi2`` from a measured transmissibility.

    Parameters
    ----------
    measurement : Measurement
        Measured ``H_z``, or a dynamic stiffness fitted as its ``H``
        (:mod:`fitting.stiffness_data`).
    mass : float
        Quarter-car body mass ``m`` [kg]. Required: the result depends on it.
    stiffness : float
        Air-spring stiffness ``k`` [N/m]. Required; with
        ``estimate_stiffness=True`` it is the centre of the default bounds
        ``[k/10, 10 k]``.
    options : FitOptions, optional
        All other options; or as keywords (``fixed=``, ...), see :class:`FitOptions`.
    progress : callable, optional
        Called as each stage begins with ``{"stage": "search" | "intervals" |
        "diagnosis", "starts_done", "intervals_done"}`` (the counts once known).

    Returns
    -------
    FitResult
        The top-ranked solution, the alternatives the data cannot tell from it,
        uncertainties, statistics, warnings and provenance.

    Raises
    ------
    MeasurementError
        Too few points in the band.
    NotIdentifiableError
        ``estimate_stiffness`` with all five free and no prior on ``stiffness``.
    OptionError
        An invalid option (an :class:`IdentificationError`).
    ParameterError
        A non-positive mass or stiffness, or a band that lies wholly beyond a
        factor of 1000 from the natural frequency ``sqrt(k/m) / (2 pi)`` (a
        unit error, almost always).
    """
    kernels.compile_all()  # once per process, and never on the fit's time budget
    t0 = time.perf_counter()
    s = _set_up(measurement, mass, stiffness, options, option_values, t0)
    tell = progress or (lambda stage: None)
    tell({"stage": "search"})
    found = _search(s)
    tell({"stage": "intervals", "starts_done": found.n_starts})
    appraisal = _appraisal(s, found)
    best, method = _polish(found, appraisal)
    candidates, twin_note = _candidates(found, best)
    solutions = _appraise(appraisal, candidates)
    tell({"stage": "diagnosis", "starts_done": found.n_starts, "intervals_done": len(solutions)})
    result, advice = _result(s, found, appraisal, solutions, twin_note, method, t0)
    stiffness_data = measurement.quantity != "transmissibility"
    deadline = t0 + s.options.time_budget_s
    return _diagnosed(s, result, advice, stiffness_data=stiffness_data, deadline=deadline)


def _result(
    s: _Setup,
    found: _Found,
    appraisal: Appraisal,
    solutions: list[_Appraised],
    twin_note: str | None,
    method: str,
    t0: float,
) -> tuple[FitResult, list[Advice]]:
    """The result of the appraised solutions, and the advice it carries."""
    alternatives = _alternatives(found, solutions)
    top = solutions[0]
    stats, residuals, advice = _assessed(found, solutions, twin_note)
    derived, dimensional = _figures(found, top.u, s.mass)
    residuals_of, provenance = _residuals_dict(s.data, residuals), _provenance(s)
    # one time for the last look at the budget and the elapsed time: a result that reports
    # more than its budget always says it ran out
    now = time.perf_counter()
    message = _message(appraisal, found, s.data.n_points, len(alternatives), now)
    if not appraisal.converged:  # after the message, which checks the budget once more
        spent = appraisal.budget.exhausted is not None
        advice.append(not_converged_warning(appraisal.messages, budget_spent=spent))
    result = FitResult(
        parameters=top.solution.parameters,
        alternatives=alternatives,
        statistics=stats,
        derived=derived,
        dimensional=dimensional,
        correlation={"names": top.solution.correlation_names, "matrix": top.solution.correlation},
        residuals=residuals_of,
        warnings=ordered(advice),
        converged=appraisal.converged,
        message=message,
        provenance=provenance,
        nfev=s.budget.nfev,
        n_starts=found.n_starts,
        elapsed_s=now - t0,
        notes=list(s.data.notes),
        report_of=functools.partial(
            fit_report,
            value_bounds(found.problem),
            top.solution,
            dict(stats),
            method,
            s.budget.nfev,
        ),
    )
    return result, advice


def _diagnosed(
    s: _Setup, result: FitResult, advice: list[Advice], *, stiffness_data: bool, deadline: float
) -> FitResult:
    """``result`` with the diagnosis of its misfit (:mod:`fitting.diagnosis`), when it has
    one, the option asks for it and one is found. The fits of the corrected data take Wald
    intervals and what is left of the fit's own time budget (``deadline``, of
    ``time.perf_counter``): a fit that used it up gets no diagnosis, and neither does one
    whose diagnosis ran past it (its elapsed time then stays within the budget, as its
    ``converged`` says). The mistakes tried are
    those of a transmissibility's columns: a dynamic stiffness (``stiffness_data``) gets none.
    """
    misfit = any(a.severity is Severity.MODEL_MISFIT for a in advice)
    if not (misfit and s.options.diagnose) or stiffness_data:
        return result
    started = time.perf_counter()

    def fit(corrected: Measurement, scale: float) -> FitResult:
        low, high = s.options.band_hz
        opts = dataclasses.replace(
            s.options, intervals="wald", diagnose=False,
            band_hz=(None if low is None else low * scale, None if high is None else high * scale),
            time_budget_s=max(deadline - time.perf_counter(), 1e-3),
        )  # fmt: skip
        return identify(corrected, mass=s.mass, stiffness=s.stiffness, options=opts)

    found = diagnose(s.measurement, result, fit, _adequate, lambda: deadline - time.perf_counter())
    elapsed_s = result.elapsed_s + time.perf_counter() - started
    if found is None or elapsed_s > s.options.time_budget_s:
        return result  # a diagnosis only within the budget: one past it is not reported
    return dataclasses.replace(
        result,
        diagnosis=found.to_dict(),
        warnings=ordered([*advice, Advice(Severity.MODEL_MISFIT, found.warning())]),
        elapsed_s=elapsed_s,
    )


def _adequate(result: FitResult) -> bool:
    """Whether a fit converged and shows no misfit."""
    res = result.residuals
    misfit = misfit_warnings(result.statistics, (res["log_magnitude"], res["phase_rad"]))
    return result.converged and not misfit


def _residuals_dict(
    data: Measurement, residuals: tuple[FloatArray, FloatArray | None]
) -> dict[str, Any]:
    mag_res, ph_res = residuals
    return {
        "frequency_hz": data.frequency_hz.tolist(),
        "log_magnitude": mag_res.tolist(),
        "phase_rad": None if ph_res is None else ph_res.tolist(),
    }


def _provenance(s: _Setup) -> dict[str, Any]:
    return {
        "version": __version__,
        "input_sha256": s.measurement.sha256,
        "options": s.options.as_dict(),
        "seed": s.options.seed,
        "mass": s.mass,
        "stiffness": s.stiffness,
    }

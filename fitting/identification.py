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
4. For the robust (soft-L1) loss, or when the search has not converged, a
   final fit of the best candidate with lmfit (``least_squares``, analytic
   Jacobian). The fit report is lmfit's, from the final parameters.
5. Solutions the data cannot tell apart (:mod:`fitting.solutions`): the twin,
   other minima within ``chi2_{1,0.95}``; ranked by physical plausibility.
6. Uncertainty of every solution (:mod:`fitting.uncertainty`), identifiability
   flags, adequacy checks, and plain-words warnings.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from typing import Any

import lmfit
import numpy as np
import numpy.typing as npt

from fitting import kernels
from fitting.adequacy import chi2_warning, runs_warning
from fitting.advice import (
    Advice,
    Severity,
    correlation_clusters,
    equal_fits_warning,
    not_converged_warning,
    ordered,
)
from fitting.measurement import Measurement
from fitting.options import FitOptions
from fitting.problem import Problem
from fitting.result import FitResult, ParameterEstimate, Solution
from fitting.search import Budget, batched_levenberg_marquardt, global_search
from fitting.solutions import plausibility, rank_key, twin_point
from fitting.uncertainty import CHI2_95, Curvature, curvature, profile_intervals, wald_intervals
from model import (
    DIMENSIONLESS_NAMES,
    SuspensionParameters,
    __version__,
    derived_figures,
    element_separation,
)
from model.errors import IdentificationError, MeasurementError, NotIdentifiableError, ParameterError

__all__ = ["identify"]

FloatArray = npt.NDArray[np.float64]

#: Candidates closer than this in every internal coordinate are the same solution.
_SAME = 0.02
#: Distance [internal coordinates] within which a solution counts as on a bound.
_ON_BOUND = 1e-9
#: Element separation (log ratio of springs and of dampers) below which the elements
#: are too alike to tell apart.
_MERGE = math.log(1.5)
#: Factor beyond the measured band at which an element's corner frequency leaves it
#: acting as a plain spring (above) or a plain damper (below) within the band.
_CORNER_MARGIN = 3.0


def structural_ambiguity(
    values: dict[str, float], mass: float, frequency_hz: FloatArray
) -> list[tuple[tuple[str, ...], str]]:
    """Parameters a solution's structure leaves undetermined, with the reason in words.

    In units of ``k`` the suspension is a spring ``c`` in series with the
    Kelvin-Voigt elements ``(c a0, 2 c^2 xi1)`` and ``(beta2, 2 xi2)``. Each
    element has a corner frequency ``f = (p / q) omega0 / (2 pi)``. Outside the
    measured band the element is a plain spring (corner above) or a plain damper
    (corner below) there, and other parameter sets of equal fit exist along
    families that no local analysis follows. Two elements with springs and
    dampers within a factor of 1.5 of each other are hard to tell apart for the
    same reason (at equality the twins merge).
    """
    c = 1.0 + values["beta1"]
    p1 = c * (c * (1.0 + values["alpha"]) - 1.0)
    q1 = 2.0 * c * c * values["xi1"]
    p2, q2 = values["beta2"], 2.0 * values["xi2"]
    to_hz = math.sqrt(values["stiffness"] / mass) / (2.0 * math.pi)
    f_lo, f_hi = float(frequency_hz[0]), float(frequency_hz[-1])
    out: list[tuple[tuple[str, ...], str]] = []
    everything = ("alpha", "beta1", "beta2", "xi1", "xi2")
    for label, p, q, spring in (
        ("orifice (reservoir) element", p1, q1, "alpha"),
        ("rubber spring element", p2, q2, "beta2"),
    ):
        corner = p / q * to_hz
        if corner > _CORNER_MARGIN * f_hi:
            out.append(
                (
                    everything,
                    f"the {label} has its corner frequency at {corner:.3g} Hz, above the measured "
                    f"band ({f_lo:g}-{f_hi:g} Hz): there it acts as a plain spring, which trades "
                    "with the other springs, so none of the five parameters is determined on its "
                    "own (only the static stiffness and the other element are); measure to "
                    "higher frequency or fix parameters from other knowledge",
                )
            )
        elif corner < f_lo / _CORNER_MARGIN:
            out.append(
                (
                    (spring,),
                    f"the {label} has its corner frequency at {corner:.3g} Hz, below the measured "
                    f"band ({f_lo:g}-{f_hi:g} Hz): there it acts as a plain damper, so {spring} "
                    "is not determined; measure to lower frequency",
                )
            )
    params = SuspensionParameters(
        **{n: values[n] for n in DIMENSIONLESS_NAMES}, mass=mass, stiffness=values["stiffness"]
    )
    if element_separation(params) < _MERGE:
        out.append(
            (
                ("alpha", "beta2", "xi1", "xi2"),
                "the two Kelvin-Voigt elements nearly coincide (beta2 close to c*a0 and xi2 "
                "close to c^2*xi1, within a factor of 1.5): the twins merge, alpha, beta2, "
                "xi1 and xi2 are not even locally identifiable here, and their errors are "
                "not to be trusted",
            )
        )
    return out


#: Correlation with an unbounded parameter above which a parameter is not identifiable.
_LOCKSTEP = 0.9995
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


def _noise_level(r: FloatArray, dof: float, robust: bool) -> float:
    """Standard deviation of residuals ``r`` with ``dof`` degrees of freedom (MAD if robust)."""
    if robust:
        mad = float(np.median(np.abs(r - np.median(r))))
        scale = 1.4826 * mad * math.sqrt(r.size / dof)
    else:
        scale = math.sqrt(float(np.sum(r**2)) / dof)
    return max(scale, 1e-12)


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


def _lmfit_polish(
    problem: Problem, u0: FloatArray, robust: bool, budget: Budget
) -> tuple[FloatArray, bool, str]:
    """Final fit with lmfit ``least_squares``; returns the point, success and message.

    It takes at most 200 evaluations, and no more than the budget has left.
    """
    room = budget.max_nfev - budget.nfev
    if room <= 0:
        return u0.copy(), False, "the evaluation budget was used up before the final fit"
    params = lmfit.Parameters()
    for i, name in enumerate(problem.free):
        lo, hi = problem.lower[i], problem.upper[i]
        x = float(np.clip(u0[i], lo, hi))
        if problem.is_log[i]:
            params.add(name, value=math.exp(x), min=math.exp(lo), max=math.exp(hi))
        else:
            params.add(name, value=x, min=lo, max=hi)

    def internal(pars: lmfit.Parameters) -> FloatArray:
        theta = np.array([pars[n].value for n in problem.free], dtype=np.float64)
        logged = np.log(np.where(problem.is_log, theta, 1.0))
        return np.asarray(np.where(problem.is_log, logged, theta), dtype=np.float64)

    def residual(pars: lmfit.Parameters) -> FloatArray:
        budget.spend(1)
        return np.asarray(problem.residuals(internal(pars)[None, :])[0], dtype=np.float64)

    def jacobian(pars: lmfit.Parameters) -> FloatArray:
        u = internal(pars)
        _, J = problem.residuals_and_jacobian(u[None, :])
        theta = np.where(problem.is_log, np.exp(u), 1.0)
        return np.asarray(J[0] / theta, dtype=np.float64)

    mini = lmfit.Minimizer(residual, params)
    with warnings.catch_warnings():
        # lmfit's own standard errors may hit a singular covariance; ours come later
        warnings.simplefilter("ignore", RuntimeWarning)
        out = mini.least_squares(
            jac=jacobian,
            loss="soft_l1" if robust else "linear",
            f_scale=1.0,
            x_scale="jac",
            ftol=1e-12,
            xtol=1e-12,
            gtol=1e-12,
            max_nfev=min(200, room),
        )
    return internal(out.params), bool(out.success), str(out.message)


def _report(problem: Problem, top: Solution, stats: dict[str, Any], method: str, nfev: int) -> str:
    """lmfit's report of the top solution: bounds, fixed values, errors, correlations."""
    params = lmfit.Parameters()
    for name, est in top.parameters.items():
        if est.fixed:
            params.add(name, value=est.value, vary=False)
            continue
        i = problem.free.index(name)
        lo, hi = problem.lower[i], problem.upper[i]
        if problem.is_log[i]:
            lo, hi = math.exp(lo), math.exp(hi)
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


def _estimates(
    problem: Problem,
    u: FloatArray,
    curv: Curvature,
    intervals: list[tuple[float | None, float | None]],
    flags: dict[str, bool],
    within: list[tuple[float | None, float | None]] | None = None,
) -> dict[str, ParameterEstimate]:
    values = problem.value_dict(u)
    out: dict[str, ParameterEstimate] = {}
    for name in DIMENSIONLESS_NAMES:
        if name in problem.fixed:
            out[name] = ParameterEstimate(
                value=problem.fixed[name],
                stderr=None,
                ci95=(None, None),
                fixed=True,
                identifiable=True,
            )
    for i, name in enumerate(problem.free):
        se_u = float(curv.se_internal[i])
        theta = values[name]
        se = theta * se_u if problem.is_log[i] else se_u
        out[name] = ParameterEstimate(
            value=theta,
            stderr=se if math.isfinite(se) else None,
            ci95=intervals[i],
            fixed=False,
            identifiable=flags[name],
            ci95_within_bounds=intervals[i] if within is None else within[i],
        )
    order = [*DIMENSIONLESS_NAMES, "stiffness"]
    return {k: out[k] for k in order if k in out}


def _statistics(
    problem: Problem,
    u: FloatArray,
    noise_sd: float,
    estimated: bool,
    phase_noise_sd: float | None = None,
) -> dict[str, Any]:
    mag, ph = problem.data_residual_parts(u)
    n = problem.measurement.n_points
    k = problem.n_free
    db = 20.0 / math.log(10.0)
    rmse_db = float(np.sqrt(np.mean((db * mag) ** 2)))
    y_db = db * problem.log_magnitude
    ss_tot = float(np.sum((y_db - y_db.mean()) ** 2))
    r2 = 1.0 - float(np.sum((db * mag) ** 2)) / ss_tot if ss_tot > 0 else 0.0
    if estimated:
        chi2 = float(np.sum(mag**2) + (0.0 if ph is None else np.sum(ph**2)))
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


class _Run:
    """State of one identification (keeps :func:`identify` readable)."""

    def __init__(self, problem: Problem, options: FitOptions, budget: Budget) -> None:
        self.problem = problem
        self.options = options
        self.budget = budget
        self.warnings: list[str] = []
        self.converged = True
        self.messages: list[str] = []
        #: parameters whose interval the structure of the solution leaves open
        self.unbounded: set[str] = set()
        #: per free parameter (low, high): the parameters whose bounds set that end
        self.limited_by: list[tuple[tuple[str, ...], tuple[str, ...]]] = []

    def uncertainty(
        self, u: FloatArray, cost: float
    ) -> tuple[FloatArray, float, Curvature, list[tuple[float | None, float | None]]]:
        p = self.problem
        curv = curvature(p, u)
        self.limited_by = [((), ())] * p.n_free
        if self.options.intervals == "wald":
            return u, cost, curv, wald_intervals(p, u, curv)
        outcome = profile_intervals(p, u, cost, curv, self.budget, reprofile_if_better=True)
        if outcome.better_point is not None:
            # the profile found a lower point: move there and profile again, once
            U, c, _ = batched_levenberg_marquardt(p, outcome.better_point[None, :], self.budget)
            u, cost = U[0], float(c[0])
            curv = curvature(p, u)
            outcome = profile_intervals(p, u, cost, curv, self.budget)
            self.messages.append("the profile likelihood found a better optimum; moved there")
        self.limited_by = outcome.limited_by
        return u, cost, curv, outcome.intervals

    def flags(
        self, u: FloatArray, curv: Curvature, intervals: list[tuple[float | None, float | None]]
    ) -> tuple[dict[str, bool], list[str]]:
        """Which free parameters the data determine, and the notes that say why not.

        The steps, in the order of their notes: open or wide intervals, a rank
        deficient Fisher information, parameters in lockstep with an unbounded
        one, parameters on a bound, and the band's structural limits.
        """
        p = self.problem
        flags = {name: True for name in p.free}
        # where the band cannot resolve the solution's structure, that is the reason an
        # interval is open, whatever bounds its profile ran into
        structural = structural_ambiguity(p.value_dict(u), p.mass, p.frequency_hz)
        structural_names = {n for group, _ in structural for n in group}
        notes = self._interval_notes(intervals, flags, structural_names)
        notes += self._rank_notes(curv, flags)
        notes += self._lockstep_notes(curv, intervals, flags, structural_names)
        notes += self._on_bound_notes(u)
        for group, text in structural:
            hit = [n for n in group if n in p.free]
            if hit:
                for n in hit:
                    flags[n] = False
                    self.unbounded.add(n)
                notes.append(text)
        return flags, notes

    def _interval_notes(
        self,
        intervals: list[tuple[float | None, float | None]],
        flags: dict[str, bool],
        structural_names: set[str],
    ) -> list[str]:
        """A note for each interval open on a side (its parameter flagged) or over 10x wide."""
        notes = []
        for i, name in enumerate(self.problem.free):
            lo, hi = intervals[i]
            if name in structural_names:
                continue  # its interval is opened below, with the structural reason
            if lo is None or hi is None:
                flags[name] = False
                notes.append(self._open_note(i, name, lo, hi))
            elif lo > 0 and hi / lo > 10.0:
                notes.append(
                    f"{name} is poorly determined: its 95% interval [{lo:.3g}, {hi:.3g}] spans "
                    f"a factor of {hi / lo:.0f}"
                )
        return notes

    def _open_note(self, i: int, name: str, lo: float | None, hi: float | None) -> str:
        """Why the interval of free parameter ``i`` is open, in words."""
        p = self.problem
        side = (
            "below"
            if lo is None and hi is not None
            else "above"
            if hi is None and lo is not None
            else "on either side"
        )
        lo_b = math.exp(p.lower[i]) if p.is_log[i] else p.lower[i]
        hi_b = math.exp(p.upper[i]) if p.is_log[i] else p.upper[i]
        limited = self.limited_by[i] if self.limited_by else ((), ())
        # an open side either reaches the parameter's own bound or is closed only by
        # other parameters' bounds (one more fit showed it, see the notes below)
        sides = [
            (word, bool(by))
            for end, by, word in ((lo, limited[0], "below"), (hi, limited[1], "above"))
            if end is None
        ]
        own = {"below": lo_b, "above": hi_b}
        if not any(by for _, by in sides):
            reach = (
                f"it reaches the bounds [{lo_b:g}, {hi_b:g}]"
                if len(sides) == 2
                else f"it reaches its bound {own[sides[0][0]]:g}"
            )
        else:
            texts = [
                "only other parameters' bounds close it, see below"
                if by
                else f"it reaches its bound {own[word]:g}"
                for word, by in sides
            ]
            reach = (
                texts[0]
                if len(sides) == 1
                else "; ".join(f"{w}: {t}" for (w, _), t in zip(sides, texts, strict=True))
            )
        return (
            f"{name} is not determined by the data: its 95% interval is open {side} "
            f"({reach}); fix it, give it a prior, "
            "or measure over a wider band / with phase"
        )

    def _rank_notes(self, curv: Curvature, flags: dict[str, bool]) -> list[str]:
        """The note of a rank-deficient Fisher information; its null directions flagged."""
        p = self.problem
        if curv.rank >= p.n_free:
            return []
        moved = np.any(np.abs(curv.null_directions) > 1e-3, axis=0)
        names = [n for n, m in zip(p.free, moved, strict=True) if m]
        for n in names:
            flags[n] = False
        return [
            "the Fisher information is rank deficient: the data do not determine "
            + ", ".join(names)
            + " separately"
        ]

    def _lockstep_notes(
        self,
        curv: Curvature,
        intervals: list[tuple[float | None, float | None]],
        flags: dict[str, bool],
        structural_names: set[str],
    ) -> list[str]:
        """A parameter that moves in lockstep with one the data do not bound is not bounded
        in truth either, whatever its local profile says: flagged, with a note."""
        p = self.problem
        cov = curv.covariance
        se = np.sqrt(np.abs(np.diag(cov)))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(se, se)
        loose = [j for j, n in enumerate(p.free) if None in intervals[j]]
        notes = []
        for i, name in enumerate(p.free):
            if not flags[name] or name in structural_names:
                continue
            partners = [
                (abs(corr[i, j]), p.free[j])
                for j in loose
                if j != i and np.isfinite(corr[i, j]) and abs(corr[i, j]) >= _LOCKSTEP
            ]
            if partners:
                r_max, partner = max(partners)
                flags[name] = False
                notes.append(
                    f"{name} is not determined on its own: it moves in lockstep with {partner} "
                    f"(|r| = {r_max:.4f}), which the data do not bound"
                )
        return notes

    def _on_bound_notes(self, u: FloatArray) -> list[str]:
        """A note for each parameter that sits on one of its bounds."""
        p = self.problem
        on_bound = [
            (name, float(np.exp(b)) if p.is_log[i] else float(b))
            for i, name in enumerate(p.free)
            for b in (p.lower[i], p.upper[i])
            if abs(u[i] - b) <= _ON_BOUND
        ]
        return [
            f"{name} sits on its bound ({b:g}): the data would take it further, so the "
            "estimates and intervals of the others hold given that bound; widen it if the "
            "physics allows"
            for name, b in on_bound
        ]

    def _bound_set_notes(self, within: list[tuple[float | None, float | None]]) -> list[str]:
        """Plain words for every interval end that another parameter's bound sets."""
        p = self.problem
        notes = []
        for i, name in enumerate(p.free):
            for side, names in enumerate(self.limited_by[i]):
                end = within[i][side]
                if not names or end is None:
                    continue
                bounds = []
                for n in names:
                    k = p.free.index(n)
                    lo, hi = p.lower[k], p.upper[k]
                    if p.is_log[k]:
                        lo, hi = math.exp(lo), math.exp(hi)
                    bounds.append(f"{n} in [{lo:g}, {hi:g}]")
                notes.append(
                    f"the {'lower' if side == 0 else 'upper'} end of {name}'s 95% interval "
                    f"({end:.3g}) is set by the bounds {', '.join(bounds)}, not by the data "
                    "alone: with those bounds ten times wider the interval reaches at least a "
                    "quarter further out, so ci95 leaves that end open (ci95_within_bounds "
                    "keeps it); if those bounds are physical limits, use the end within them"
                )
        return notes

    def solution(
        self, u: FloatArray, cost: float, reason: str
    ) -> tuple[Solution, FloatArray, list[str]]:
        p = self.problem
        u, cost, curv, within = self.uncertainty(u, cost)
        self.unbounded = set()
        # an end that another parameter's bound sets is not one the data set: open it,
        # and say which bound it is (the interval within the bounds is kept apart)
        intervals: list[tuple[float | None, float | None]] = [
            (None if lim[0] else iv[0], None if lim[1] else iv[1])
            for iv, lim in zip(within, self.limited_by, strict=True)
        ]
        flags, notes = self.flags(u, curv, intervals)
        # where an element is invisible in the band or the two nearly coincide, other
        # branches of equal fit exist that a local profile cannot reach: say "not bounded"

        def opened(
            ivs: list[tuple[float | None, float | None]],
        ) -> list[tuple[float | None, float | None]]:
            return [
                (None, None) if name in self.unbounded else iv
                for name, iv in zip(p.free, ivs, strict=True)
            ]

        intervals, within = opened(intervals), opened(within)
        notes.extend(self._bound_set_notes(within))
        est = _estimates(p, u, curv, intervals, flags, within)
        cov = curv.covariance
        se = np.sqrt(np.abs(np.diag(cov)))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(se, se)
        corr = np.where(np.isfinite(corr), corr, 0.0)
        for i in range(p.n_free):
            corr[i, i] = 1.0
        values = {k: v.value for k, v in est.items()}
        stats = {"chi2": cost, "delta_chi2": 0.0}
        sol = Solution(
            parameters=est,
            statistics=stats,
            reason=reason,
            plausibility=plausibility(values),
            correlation_names=list(p.free),
            correlation=corr.tolist(),
        )
        return sol, u, notes


def identify(
    measurement: Measurement,
    *,
    mass: float,
    stiffness: float,
    options: FitOptions | None = None,
    **option_values: Any,
) -> FitResult:
    """Estimate ``alpha, beta1, beta2, xi1, xi2`` from a measured transmissibility.

    Parameters
    ----------
    measurement : Measurement
        Measured ``H_z`` (see :func:`fitting.read_measurement`).
    mass : float
        Quarter-car body mass ``m`` [kg]. Required: the result depends on it.
    stiffness : float
        Air-spring stiffness ``k`` [N/m]. Required; with
        ``estimate_stiffness=True`` it is the centre of the default bounds
        ``[k/10, 10 k]``.
    options : FitOptions, optional
        All other options; or give them as keywords (``fixed=``, ``bounds=``,
        ``priors=``, ``band_hz=``, ``weighting=``, ``robust=``,
        ``estimate_stiffness=``, ``intervals=``, ``max_starts=``,
        ``max_nfev=``, ``time_budget_s=``, ``seed=``), see :class:`FitOptions`.

    Returns
    -------
    FitResult
        The top-ranked solution, the alternatives the data cannot tell from
        it, uncertainties, statistics, warnings and provenance.

    Raises
    ------
    MeasurementError
        Too few points in the band.
    NotIdentifiableError
        ``estimate_stiffness`` without a prior on ``stiffness`` and with all
        five parameters free.
    IdentificationError
        An invalid option.
    ParameterError
        A non-positive mass or stiffness, or a band that lies wholly beyond a
        factor of 1000 from the natural frequency ``sqrt(k/m) / (2 pi)`` (a
        unit error, almost always).
    """
    kernels.compile_all()  # once per process, and never on the fit's time budget
    t0 = time.perf_counter()
    mass = _positive("mass", mass)
    stiffness = _positive("stiffness", stiffness)
    opts = _options(options, option_values)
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
    budget = Budget(opts.max_nfev, opts.time_budget_s)
    unit = Problem(data, mass=mass, stiffness=stiffness, options=opts)
    if opts.estimate_stiffness:
        _check_stiffness_identifiable(unit)

    search = global_search(unit, n_starts=opts.max_starts, seed=opts.seed, budget=budget)
    estimated = not unit.weighted
    phase_noise_sd: float | None = None
    if estimated:
        # the noise level from the residuals of the best fit, for the magnitude and the
        # phase rows apart (their noise differs in general); then the weights are
        # rescaled and the candidates re-converged, since the relative weight of the
        # rows has changed (a few iterations from where they are)
        r = unit.residuals(search.U[:1])[0][: unit.n_data]
        n = unit.n_points
        parts = [r[:n]] if unit.phase is None else [r[:n], r[n:]]
        dof = max(unit.n_data - unit.n_free, 1) / len(parts)
        scales = [_noise_level(x, dof, opts.robust) for x in parts]
        scale = scales[0]
        phase_noise_sd = scales[1] if len(scales) > 1 else None
        problem = Problem(
            data,
            mass=mass,
            stiffness=stiffness,
            options=opts,
            noise_scale=scale,
            phase_noise_scale=phase_noise_sd,
        )
        if problem.priors or phase_noise_sd is not None:
            U, cost, conv = batched_levenberg_marquardt(
                problem, search.U, budget, tol=1e-7, mu0=1e-6
            )
        else:
            U, cost, conv = search.U, search.cost / scale**2, search.converged
        noise_sd = scale
    else:
        problem = unit
        U, cost, conv = search.U, search.cost, search.converged
        assert data.sigma_log_magnitude is not None
        noise_sd = float(np.sqrt(np.mean(data.sigma_log_magnitude**2)))
        if problem.w_phase is not None:
            phase_noise_sd = float(np.sqrt(np.mean((1.0 / problem.w_phase) ** 2)))
    order = np.argsort(cost, kind="stable")
    U, cost, conv = U[order], cost[order], conv[order]
    run = _Run(problem, opts, budget)
    if budget.exhausted:
        run.converged = False
        run.messages.append(f"{budget.exhausted} during the global search")

    # the batched search has converged the best candidate already; lmfit's least_squares
    # finishes what it has not, and fits the robust (soft-L1) loss, which the search
    # approximates by least squares
    u_best, best_cost = U[0], float(cost[0])
    method = "global search + batched Levenberg-Marquardt (analytic Jacobian)"
    if opts.robust or not conv[0]:
        u_p, ok, lm_message = _lmfit_polish(problem, U[0], opts.robust, budget)
        cost_p = float(problem.cost(u_p[None, :])[0])
        method += ", then lmfit least_squares" + (" (soft_l1 loss)" if opts.robust else "")
        if opts.robust or cost_p <= best_cost:
            u_best, best_cost = u_p, cost_p
        if not ok and not (conv[0] or cost_p <= cost[0]):
            run.converged = False
            run.messages.append(f"the final fit did not converge: {lm_message}")

    # candidate solutions: the best, its twin, other minima within the 95 % threshold
    points: list[tuple[FloatArray, float, str]] = [(u_best, best_cost, "")]
    twin_u, twin_reason = twin_point(problem, u_best)
    twin_note: str | None = twin_reason or None
    if twin_u is not None:
        tc = float(problem.cost(twin_u[None, :])[0])
        if tc - best_cost < CHI2_95:
            points.append((twin_u, tc, "twin"))
        else:
            twin_note = (
                f"the twin has exactly the same transmissibility but the priors raise its "
                f"chi-square by {tc - best_cost:.2f}, so it is not reported"
            )
    for u_c, c_c, ok_c in zip(U[1:], cost[1:], conv[1:], strict=True):
        if c_c - best_cost >= CHI2_95 or len(points) > _MAX_ALTERNATIVES:
            break
        if ok_c and all(np.max(np.abs(u_c - q)) > _SAME for q, _, _ in points):
            points.append((u_c, float(c_c), "local minimum"))
    solutions: list[tuple[Solution, FloatArray, float, list[str]]] = []
    for u_s, c_s, reason in points:
        sol, u_final, notes = run.solution(u_s, c_s, reason)
        solutions.append((sol, u_final, c_s, notes))
    solutions.sort(key=lambda t: rank_key(t[0].values(), t[2]))
    # a profile that found a better point moved its solution there, which may be where
    # another candidate already was: report each solution once
    distinct: list[tuple[Solution, FloatArray, float, list[str]]] = []
    for t in solutions:
        if all(np.max(np.abs(t[1] - q[1])) > _SAME for q in distinct):
            distinct.append(t)
    solutions = distinct
    top, u_top, _, top_notes = solutions[0]
    lowest = min(t[2] for t in solutions)
    top_twin, _ = twin_point(problem, u_top)
    alternatives = []
    for sol, u_alt, c, alt_notes in solutions[1:]:
        if top_twin is not None and np.max(np.abs(u_alt - top_twin)) <= _SAME:
            reason = (
                "twin of the reported solution: the two Kelvin-Voigt elements swapped, exactly "
                "the same transmissibility at every frequency, so no measurement of H can tell "
                "them apart"
            )
        else:
            reason = (
                f"another local minimum; its chi-square is higher by {c - lowest:.2f}, which "
                "the data cannot reject at the 95% level"
            )
        alt_chi2 = _statistics(problem, u_alt, noise_sd, estimated)["chi2"]
        alternatives.append(
            Solution(
                parameters=sol.parameters,
                statistics={"chi2": alt_chi2, "delta_chi2": c - lowest},
                reason=reason,
                plausibility=sol.plausibility,
                correlation_names=sol.correlation_names,
                correlation=sol.correlation,
                warnings=alt_notes,
            )
        )

    advice: list[Advice] = []
    if alternatives:
        advice.append(equal_fits_warning(len(solutions)))
    elif twin_note:
        advice.append(Advice(Severity.UNDETERMINED, twin_note))
    advice.extend(Advice(Severity.UNDETERMINED, note) for note in top_notes)
    names = top.correlation_names
    advice.extend(correlation_clusters(names, top.correlation) if names else [])
    stats = _statistics(problem, u_top, noise_sd, estimated, phase_noise_sd)
    if not estimated:
        w = chi2_warning(stats["chi2_reduced"], problem.n_data - problem.n_free)
        if w:
            advice.append(Advice(Severity.MODEL_MISFIT, w))
    mag_res, ph_res = problem.data_residual_parts(u_top)
    # a misfit shows in whichever rows weigh less: test the magnitude and the phase apart
    w = runs_warning(mag_res) or (None if ph_res is None else runs_warning(ph_res, "phase "))
    if w:
        advice.append(Advice(Severity.MODEL_MISFIT, w))
    values = problem.value_dict(u_top)
    params = SuspensionParameters(**values, mass=mass)
    derived = derived_figures(params).as_dict()
    dimensional = params.to_dimensional().as_dict()
    dimensional.pop("mass")
    budget.left()  # the deadline holds for everything above, not only the iterations
    if budget.exhausted and run.converged:
        run.converged = False
        run.messages.append(f"{budget.exhausted} while computing intervals")
    if run.converged:
        message = f"identified {problem.n_free} parameters from {data.n_points} points" + (
            f"; {len(alternatives)} alternative(s) fit equally well" if alternatives else ""
        )
    else:
        message = (
            "not converged: "
            + "; ".join(dict.fromkeys(run.messages))
            + ". The result is the best found so far and may not be the global optimum; "
            "raise time_budget_s or max_nfev"
        )
    if run.converged and run.messages:
        message += " (" + "; ".join(dict.fromkeys(run.messages)) + ")"
    if not run.converged:
        advice.append(not_converged_warning(run.messages))
    return FitResult(
        parameters=top.parameters,
        alternatives=alternatives,
        statistics=stats,
        derived=derived,
        dimensional=dimensional,
        correlation={"names": names, "matrix": top.correlation},
        residuals={
            "frequency_hz": data.frequency_hz.tolist(),
            "log_magnitude": mag_res.tolist(),
            "phase_rad": None if ph_res is None else ph_res.tolist(),
        },
        warnings=ordered(advice),
        converged=run.converged,
        message=message,
        provenance={
            "version": __version__,
            "input_sha256": measurement.sha256,
            "options": opts.as_dict(),
            "seed": opts.seed,
            "mass": mass,
            "stiffness": stiffness,
        },
        nfev=budget.nfev,
        n_starts=search.n_starts,
        elapsed_s=time.perf_counter() - t0,
        notes=list(data.notes),
        report=_report(problem, top, stats, method, budget.nfev),
    )

"""The appraisal of a solution: its uncertainty, what the data determine, and why not.

For each candidate solution of :func:`fitting.identify`, an :class:`Appraisal`
computes the 95 % intervals (profile likelihood or Wald,
:mod:`fitting.uncertainty`), flags the parameters the data do not determine
(open intervals, a rank-deficient information, lockstep with an unbounded
parameter, bounds, and the structural limits of the band from
:func:`structural_ambiguity`) and says why in plain words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fitting.dense_profiles import profile_intervals
from fitting.options import FitOptions
from fitting.problem import Problem
from fitting.result import ParameterEstimate, Solution
from fitting.search import Budget, batched_levenberg_marquardt
from fitting.solutions import plausibility, same_solution
from fitting.uncertainty import BETTER_BY, Curvature, curvature, wald_intervals
from model import DIMENSIONLESS_NAMES, SuspensionParameters, element_separation
from model.series import series_elements

__all__ = ["Appraisal", "Profiled", "estimates", "structural_ambiguity"]

FloatArray = npt.NDArray[np.float64]

#: Distance [internal coordinates] within which a solution counts as on a bound.
_ON_BOUND = 1e-9
#: Element separation (log ratio of springs and of dampers) below which the elements
#: are too alike to tell apart.
_MERGE = math.log(1.5)
#: Factor beyond the measured band at which an element's corner frequency leaves it
#: acting as a plain spring (above) or a plain damper (below) within the band.
_CORNER_MARGIN = 3.0


#: Correlation with an unbounded parameter above which a parameter is not identifiable.
_LOCKSTEP = 0.9995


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
    _, p1, q1, p2, q2 = series_elements(*(values[n] for n in DIMENSIONLESS_NAMES))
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


def estimates(
    problem: Problem,
    u: FloatArray,
    curv: Curvature,
    intervals: list[tuple[float | None, float | None]],
    flags: dict[str, bool],
    within: list[tuple[float | None, float | None]] | None = None,
) -> dict[str, ParameterEstimate]:
    """The estimate of each parameter at ``u``: value, standard error, 95 % interval, flags."""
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


#: The ends of each free parameter's 95 % interval (None: open).
Intervals = list[tuple[float | None, float | None]]
#: Per free parameter and side (low, high): the other parameters whose bounds set that end.
LimitedBy = list[tuple[tuple[str, ...], tuple[str, ...]]]


@dataclass(frozen=True)
class Profiled:
    """A candidate's uncertainty, before it is reported (:meth:`Appraisal.profile`).

    Attributes
    ----------
    u : ndarray
        Where the candidate ended (internal coordinates; a profile may move it,
        maybe onto a solution profiled before, whose point this then is).
    cost : float
        Its sum of squares [chi-square] (that solution's, where it moved onto one).
    curvature : Curvature
        The local picture there.
    within : list of (float or None, float or None)
        The 95 % intervals within the bounds.
    limited_by : list
        Per free parameter (low, high): the parameters whose bounds set that end.
    notes : tuple of (str, str)
        What changed the intervals after profiling (:mod:`fitting.twin_intervals`):
        the parameter, and the words.
    """

    u: FloatArray
    cost: float
    curvature: Curvature
    within: Intervals
    limited_by: LimitedBy
    notes: tuple[tuple[str, str], ...] = ()


class Appraisal:
    """The appraisal of each candidate solution of one identification: its uncertainty, which
    parameters the data determine, and why not; and whether the run converged."""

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
        #: the candidates profiled so far (:meth:`profile`)
        self.profiled: list[Profiled] = []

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
            # the profile found a lower point: move there and profile again, once, unless
            # that is a solution profiled already
            U, c, _ = batched_levenberg_marquardt(p, outcome.better_point[None, :], self.budget)
            u, cost = U[0], float(c[0])
            self.messages.append("the profile likelihood found a better optimum; moved there")
            known = self._profiled_at(u, cost)
            if known is not None:
                self.limited_by = list(known.limited_by)
                return known.u, known.cost, known.curvature, known.within
            curv = curvature(p, u)
            outcome = profile_intervals(p, u, cost, curv, self.budget)
        self.limited_by = outcome.limited_by
        return u, cost, curv, outcome.intervals

    def _profiled_at(self, u: FloatArray, cost: float) -> Profiled | None:
        """The solution profiled before that ``u`` is (the candidates of one long valley move
        onto the same optimum), the nearest; None where there is none, or where ``u`` is
        lower than it by more than :data:`BETTER_BY` (a better optimum of its own)."""
        same = [q for q in self.profiled if same_solution(q.u, u)]
        if not same:
            return None
        known = min(same, key=lambda q: float(np.max(np.abs(q.u - u))))
        return known if cost >= known.cost - BETTER_BY else None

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

    def profile(self, u: FloatArray, cost: float) -> Profiled:
        """The uncertainty of the candidate at ``u`` (step one of its appraisal); one whose
        profile moves it onto a solution profiled before gets that solution's."""
        u, cost, curv, within = self.uncertainty(u, cost)
        profiled = Profiled(u, cost, curv, within, list(self.limited_by))
        self.profiled.append(profiled)
        return profiled

    def solution(self, profiled: Profiled, reason: str) -> tuple[Solution, FloatArray, list[str]]:
        """The candidate reported: which parameters the data determine, and its notes."""
        p = self.problem
        u, cost, curv, within = profiled.u, profiled.cost, profiled.curvature, profiled.within
        self.limited_by = list(profiled.limited_by)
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
        notes.extend(text for name, text in profiled.notes if name not in self.unbounded)
        est = estimates(p, u, curv, intervals, flags, within)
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

"""Standard errors, correlations and 95 % intervals.

* The Fisher information is ``J^T J`` of the weighted residuals in internal
  (log-parameter) coordinates; its pseudo-inverse is the covariance of the
  log-parameters. Standard errors of the values follow by the delta method,
  ``se(theta) = theta se(ln theta)``.
* Wald intervals are ``exp(ln theta +- 1.96 se(ln theta))``: quick, and right
  where the likelihood is close to quadratic in the log-parameters.
* Profile-likelihood intervals (the default) are honest where the likelihood
  has long curved valleys: for each parameter, the others are re-optimised on
  a grid of fixed values on each side, and the interval ends where the minimum
  sum of squares has risen by ``chi2_{1, 0.95} = 3.841``. All grid points of all
  parameters are optimised together in one batched call. An end that does not
  rise that far before the bound is None.
* An end where the valley has run another parameter onto its bound may be set
  by that bound rather than by the data. It is tested by one more fit with
  the other bounds ten times wider, a quarter further out: if the profile is
  still below the threshold there, the end is reported as set by those bounds
  (``ProfileOutcome.limited_by``).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Collection
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from fitting.problem import Problem
from fitting.profile_crossing import crossing, crossings, root_slope, settled
from fitting.search import Budget, batched_levenberg_marquardt

__all__ = [
    "BETTER_BY",
    "CHI2_95",
    "Curvature",
    "ProfileLikelihood",
    "ProfileOutcome",
    "curvature",
    "profile_intervals",
    "to_value",
    "wald_intervals",
]

FloatArray = npt.NDArray[np.float64]

#: 95 % quantile of the chi-square distribution with one degree of freedom.
CHI2_95 = 3.841458820694124
_Z95 = 1.959963984540054

#: A profile point lower than the optimum by more than this [chi-square] is a better optimum.
BETTER_BY = 0.01

#: Relative singular value below which the information is taken as rank deficient.
RANK_TOLERANCE = 1e-7


@dataclass(frozen=True)
class Curvature:
    """The local picture at a solution.

    Attributes
    ----------
    covariance : ndarray
        Covariance of the internal coordinates (pseudo-inverse of the information).
    se_internal : ndarray
        Standard errors of the internal coordinates (inf where not determined).
    rank : int
        Numerical rank of the column-scaled Jacobian.
    singular_values : ndarray
        Its singular values relative to the largest.
    null_directions : ndarray
        Unit vectors (rows) spanning the directions the data do not determine.
    """

    covariance: FloatArray
    se_internal: FloatArray
    rank: int
    singular_values: FloatArray
    null_directions: FloatArray


def curvature(problem: Problem, u: FloatArray) -> Curvature:
    """Fisher information, covariance and rank at internal point ``u``."""
    _, J = problem.residuals_and_jacobian(u[None, :])
    jac = J[0]
    norms = np.linalg.norm(jac, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    _, s, vt = np.linalg.svd(jac / safe, full_matrices=False)
    rel = s / s[0] if s.size and s[0] > 0 else np.zeros_like(s)
    rank = int(np.sum(rel > RANK_TOLERANCE))
    null = vt[rank:] if rank < vt.shape[0] else np.zeros((0, jac.shape[1]))
    info = jac.T @ jac
    if rank == jac.shape[1]:
        cov = np.linalg.inv(info)
    else:
        cov = np.linalg.pinv(info, rcond=RANK_TOLERANCE**2)
    var = np.diag(cov).copy()
    if rank < jac.shape[1]:
        # a direction the data do not determine: every coordinate it moves is unbounded
        moved = np.any(np.abs(null) > 1e-6, axis=0)
        var[moved] = np.inf
    se = np.sqrt(np.maximum(var, 0.0))
    return Curvature(
        covariance=cov, se_internal=se, rank=rank, singular_values=rel, null_directions=null
    )


def to_value(problem: Problem, i: int, x: float) -> float:
    return float(np.exp(x)) if problem.is_log[i] else float(x)


def wald_intervals(
    problem: Problem, u: FloatArray, curv: Curvature
) -> list[tuple[float | None, float | None]]:
    """95 % intervals from the curvature, symmetric in internal coordinates.

    An end beyond the bound is None (the data do not bound it there).
    """
    out: list[tuple[float | None, float | None]] = []
    for i in range(problem.n_free):
        se = curv.se_internal[i]
        if not np.isfinite(se):
            out.append((None, None))
            continue
        lo, hi = u[i] - _Z95 * se, u[i] + _Z95 * se
        out.append(
            (
                None if lo < problem.lower[i] else to_value(problem, i, lo),
                None if hi > problem.upper[i] else to_value(problem, i, hi),
            )
        )
    return out


@dataclass(frozen=True)
class ProfileOutcome:
    """Intervals and what the profiling found on the way."""

    intervals: list[tuple[float | None, float | None]]
    better_point: FloatArray | None
    #: per free parameter and side (low, high): the other parameters whose bounds set
    #: that end (empty where the data set it, or the end is open)
    limited_by: list[tuple[tuple[str, ...], tuple[str, ...]]] = field(default_factory=list)


#: Rise [chi-square] within which a bracketing point is taken as the interval end.
_END_TOL = 0.25
#: Constrained fits spent narrowing one end's bracket, at most.
_MAX_REFINE = 4

#: Grid of each profile, in standard errors from the optimum.
_OFFSETS = np.array([1.0, 2.1, 3.2, 5.0, 8.0, 13.0, 20.0])


def profile_intervals(
    problem: Problem,
    u: FloatArray,
    best_cost: float,
    curv: Curvature,
    budget: Budget,
    *,
    threshold: float = CHI2_95,
    reprofile_if_better: bool = False,
) -> ProfileOutcome:
    """95 % intervals from the profile likelihood.

    Each profile is traced outward from the optimum by continuation: every
    grid point starts from the solution at the previous one, extrapolated
    along the valley. All profiles (every parameter, both sides) advance
    together in batched calls and stop once they pass the threshold or reach
    the bound. The bracket around the threshold is then narrowed by a few more
    constrained fits (interpolating the signed root of the rise through the two
    points' values and slopes, :mod:`fitting.profile_crossing`, or halving the
    bracket where its outer point is far past the threshold) until one of its
    points is within 0.25 of the threshold, or the interpolation through the slopes
    and the chord agree within 0.5 % (once the outer point has been fitted again
    from the inner one); the end is interpolated in the final bracket the same
    way. Every fit is started twice, from the
    warm start and from the previous point with only the held coordinate
    moved, and keeps the lower minimum: near a bound the valley can hold a
    second, higher constrained minimum that one start alone may fall into.

    Parameters
    ----------
    problem : Problem
        The weighted least-squares problem (costs in chi-square units).
    u : ndarray
        The solution (internal coordinates).
    best_cost : float
        Its sum of squared residuals.
    curv : Curvature
        Local picture at ``u`` (sets the grid spacing and first warm starts).
    budget : Budget
        Evaluation and time limits.
    threshold : float
        Rise of the sum of squares that ends the interval (3.841 for 95 %).
    reprofile_if_better : bool
        The caller profiles again from a better point if one is found: the
        ends are then not tested for other parameters' bounds (the second
        profile's are).

    Returns
    -------
    ProfileOutcome
        One ``(low, high)`` per free parameter (None where unbounded) and, if
        the profiling met a point better than ``u``, that point.
    """
    profiles = ProfileLikelihood(problem, u, best_cost, curv, budget, threshold=threshold)
    profiles.trace_all()
    return profiles.outcome(reprofile_if_better=reprofile_if_better)


#: A constrained fit to run: chain, offset of the held coordinate, warm start, near point
#: and the near point's offset.
_Job = tuple[int, float, FloatArray, FloatArray, float]
#: What a chain asks for: the job without its chain.
_Ask = tuple[float, FloatArray, FloatArray, float]
#: A point of a profile: offset of the held coordinate, rise of the cost, the point, and the
#: slope of the rise's signed root there (:mod:`fitting.profile_crossing`; NaN: unknown,
#: None: not computed yet, :meth:`ProfileLikelihood.fill_slopes`).
_Point = tuple[float, float, FloatArray, float | None]


class ProfileLikelihood:
    """The profiles of every free parameter at a solution, traced outward on both sides.

    One *chain* per parameter and side. :meth:`trace_all` advances every chain
    together, a round of batched constrained fits at a time (:meth:`next_jobs`,
    :meth:`solve`, :meth:`record`), until each has passed the threshold close
    enough or reached its bound; :meth:`outcome` reads the interval ends off
    the traces. :func:`profile_intervals` describes the method.

    Parameters
    ----------
    problem, u, best_cost, curv, budget, threshold
        As for :func:`profile_intervals`.
    max_refine : int
        Constrained fits spent narrowing one end's bracket, at most.
    settle : bool
        Stop narrowing a bracket whose end the points' slopes settle
        (:func:`fitting.profile_crossing.settled`); off where a bracket point, not
        the interpolated end, is what the caller takes on (the bins of
        :mod:`fitting.dense_profiles`).
    """

    def __init__(
        self,
        problem: Problem,
        u: FloatArray,
        best_cost: float,
        curv: Curvature,
        budget: Budget,
        *,
        threshold: float = CHI2_95,
        max_refine: int = _MAX_REFINE,
        settle: bool = True,
    ) -> None:
        if not threshold > 0.0:
            raise ValueError(f"the threshold of a profile must be positive, not {threshold}")
        self.problem, self.u, self.best_cost = problem, u, best_cost
        self.budget, self.threshold, self.max_refine = budget, threshold, max_refine
        self.settle = settle
        self.cov = curv.covariance
        d = problem.n_free
        span = problem.upper - problem.lower
        se = np.where(np.isfinite(curv.se_internal), curv.se_internal, span / 8.0)
        se = np.clip(se, 1e-6, span / 2.0)
        self.chains = [(i, side) for i in range(d) for side in (-1, 1)]
        #: per chain, the coordinate it holds and its side, as arrays
        self.held = np.array([i for i, _ in self.chains], dtype=np.int64)
        self.side = np.array([side for _, side in self.chains], dtype=np.float64)
        #: per chain, its grid of offsets [internal units], the last one at the bound
        self.grids: list[list[float]] = []
        for i, side in self.chains:
            room = (u[i] - problem.lower[i]) if side < 0 else (problem.upper[i] - u[i])
            offs = _OFFSETS * se[i]
            offs = np.append(offs[offs < room], room) if room > 1e-12 else np.zeros(0)
            self.grids.append(offs.tolist())
        #: per chain, its points in increasing offset; at an optimum off every bound the
        #: signed root of the rise grows as one over the standard error (on a bound the
        #: profile holds other coordinates there, or rises linearly: unknown)
        interior = not _on_bound(problem, u).any()
        slope0 = [1.0 / s if interior and 0.0 < s < np.inf else math.nan for s in curv.se_internal]
        self.trace: list[list[_Point]] = [[(0.0, 0.0, u.copy(), slope0[i])] for i, _ in self.chains]
        self.alive = [len(g) > 0 for g in self.grids]
        self.refinements = [0] * len(self.chains)
        self.checked: list[float | None] = [None] * len(self.chains)
        #: per chain and offset, the offset of the point whose plain shift started the
        #: fit kept there, where fitting it again from that point would only repeat it
        #: (None where it would not)
        self.started_from: dict[tuple[int, float], float | None] = {}
        #: a point better than ``u`` met on the way, and its cost
        self.better: FloatArray | None = None
        self.better_cost = best_cost

    def direction(self, i: int) -> FloatArray:
        """How the other coordinates follow coordinate ``i`` along the valley (locally)."""
        cov = self.cov
        if np.isfinite(cov[i, i]) and cov[i, i] > 0:
            return np.asarray(cov[:, i] / cov[i, i], dtype=np.float64)
        e = np.zeros(self.problem.n_free)
        e[i] = 1.0
        return e

    def bracket(self, pts: list[_Point]) -> int | None:
        """Index of the first point past the threshold (its predecessor brackets it)."""
        for j, (_, rise, _, _) in enumerate(pts):
            if j > 0 and rise >= self.threshold:
                return j
        return None

    def crossing(self, inner: _Point, outer: _Point) -> float:
        """The offset between two points where the rise reaches the threshold
        (:func:`fitting.profile_crossing.crossing`; slopes not computed count as unknown)."""
        (o0, d0, _, m0), (o1, d1, _, m1) = inner, outer
        return crossing(o0, d0, m0, o1, d1, m1, self.threshold)

    def next_jobs(self, c: int) -> list[_Ask]:
        """The next constrained fits of chain ``c`` (offset, warm start, near point and
        its offset)."""
        pts = self.trace[c]
        j = self.bracket(pts)
        return self._extend(c) if j is None else self._narrow(c, j)

    def _extend(self, c: int) -> list[_Ask]:
        """The next grid point outward, started by extrapolating along the valley."""
        i, side = self.chains[c]
        pts = self.trace[c]
        o = next((g for g in self.grids[c] if g > pts[-1][0] + 1e-12), None)
        if o is None:
            return []  # reached the bound below the threshold: open
        if len(pts) >= 2:
            (o1, _, w1, _), (o0, _, w0, _) = pts[-1], pts[-2]
            return [(o, w1 + (w1 - w0) * (o - o1) / max(o1 - o0, 1e-12), w1, o1)]
        return [(o, self.u + self.direction(i) * side * o, self.u, 0.0)]

    def _narrow(self, c: int, j: int) -> list[_Ask]:
        """A fit inside the bracket ending at point ``j``, until an end is close to the
        threshold or settled (:func:`fitting.profile_crossing.settled`); and once, before
        an end is taken as settled, the outer point fitted again from the inner one
        (unless its fit was started from there already, which that would only repeat)."""
        threshold = self.threshold
        (o0, d0, w0, m0), (o1, d1, w1, m1) = self.trace[c][j - 1], self.trace[c][j]
        if (
            self.refinements[c] >= self.max_refine
            or min(abs(d0 - threshold), d1 - threshold) <= _END_TOL
        ):
            return []
        settle = False
        if d1 > 4.0 * threshold:
            # far past the threshold the root is far from linear, or the fit there left
            # the valley: halve the bracket
            o = 0.5 * (o0 + o1)
        else:
            cubic, chord = crossings(o0, d0, m0, o1, d1, m1, threshold)
            settle = self.settle and settled(cubic, chord)
            o = chord if cubic is None else cubic
            o = min(max(o, o0 + 0.05 * (o1 - o0)), o1 - 0.05 * (o1 - o0))
        if not math.isfinite(o):
            return []  # a rise that is not a number (a failed fit) has no root to narrow to
        out: list[_Ask] = []
        if not settle:
            self.refinements[c] += 1
            out.append((o, w0 + (w1 - w0) * (o - o0) / max(o1 - o0, 1e-12), w0, o0))
        if self.checked[c] != o0:
            # the outer point may sit in a higher constrained minimum that its starts fell
            # into: fit it again from the inner point, and keep the lower
            self.checked[c] = o0
            if self.started_from.get((c, o1)) != o0:
                out.append((o1, w0, w0, o0))
        return out

    def solve(
        self, jobs: list[_Job]
    ) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """Constrained minima: chain ``c`` with its coordinate held at offset ``o``.

        Each job ``(c, o, warm, near, near's offset)`` is started twice (once when the two
        starts coincide): from ``warm`` (extrapolated along the valley) and
        from ``near`` (a profile point) with only the held coordinate moved.
        Where the optimum sits on a bound the curvature's direction can point
        out of the valley, and the plain shift is what finds it; the lower of
        the two minima is kept.

        Returns the minima, their costs, per job whether a fit from its
        near point would only repeat what was kept (every start is
        deterministic, so it would, unless the near start's fit was lower
        (kept), or converged, or too far up for the slow re-run below), and
        whether the slope of the rise there may be computed (:meth:`fill_slopes`).
        """
        problem, u, n_jobs = self.problem, self.u, len(jobs)
        U0 = np.array([job[2] for job in jobs] + [job[3] for job in jobs])
        chain = np.array([job[0] for job in jobs] * 2)
        offset = np.array([job[1] for job in jobs] * 2)
        # each start holds its chain's coordinate at the job's offset
        held, every = self.held[chain], np.arange(2 * n_jobs)
        mask = np.zeros((2 * n_jobs, problem.n_free), dtype=bool)
        mask[every, held] = True
        U0[every, held] = u[held] + self.side[chain] * offset
        U0 = problem.clip(U0)
        # a second start equal to the first (the re-fit of a bracket's outer point) would
        # only repeat its fit: the candidates of one batched call do not interact
        distinct = np.nonzero((U0[n_jobs:] != U0[:n_jobs]).any(axis=1))[0]
        rows = np.concatenate([np.arange(n_jobs), n_jobs + distinct])
        # warm-started constrained fits take a few nearly Gauss-Newton steps: the geodesic
        # correction's extra evaluation per step costs more than it saves there (a sixth of
        # an identification), while the slow re-runs below, along long valleys, keep it
        U, cost, conv = batched_levenberg_marquardt(
            problem, U0[rows], self.budget, fixed_mask=mask[rows], max_iter=40, atol=1e-4,
            geodesic=False,
        )  # fmt: skip
        # keep the lower of each job's two fits
        U_2, cost_2, conv_2 = U[n_jobs:], cost[n_jobs:], conv[n_jobs:]
        U, cost, conv, mask = U[:n_jobs], cost[:n_jobs], conv[:n_jobs], mask[:n_jobs]
        second = cost_2 < cost[distinct]
        swap = distinct[second]
        U[swap], cost[swap], conv[swap] = U_2[second], cost_2[second], conv_2[second]
        # a fit stopped early overstates the rise; give the slow ones (long valleys) more time
        slow_limit = self.best_cost + 4.0 * self.threshold
        slow = np.nonzero(~conv & (cost < slow_limit))[0]
        repeatable = np.ones(n_jobs, dtype=bool)
        repeatable[distinct] = second | conv_2 | ~(cost_2 < slow_limit)
        if slow.size and self.budget.left():
            U_s, cost_s, conv_s = batched_levenberg_marquardt(
                problem, U[slow], self.budget, fixed_mask=mask[slow], max_iter=400, atol=1e-4
            )
            U[slow], cost[slow], conv[slow] = U_s, cost_s, conv_s
        # a slope is computed later, where the point brackets an end (fill_slopes), and only
        # for a converged fit
        return U, cost, repeatable, conv

    def fill_slopes(self, chains: Collection[int]) -> None:
        """The slopes not computed yet of the two points bracketing each of ``chains``'
        ends: the derivative of the rise along the chain at a constrained minimum is the
        gradient of the sum of squares in the held coordinate (the others are stationary
        there), in one batched call; NaN once the budget is spent."""
        wanted = []
        for c in chains:
            j = self.bracket(self.trace[c])
            if j is not None:
                wanted += [(c, k) for k in (j - 1, j) if self.trace[c][k][3] is None]
        if not wanted:
            return
        rows = np.array([c for c, _ in wanted])
        grad = np.full(len(wanted), np.nan)
        if self.budget.left():
            U = np.array([self.trace[c][k][2] for c, k in wanted])
            grad = self.side[rows] * self.problem.gradient_along(U, self.held[rows])
            self.budget.spend(len(wanted))
        for (c, k), g in zip(wanted, grad, strict=True):
            o, rise, w, _ = self.trace[c][k]
            self.trace[c][k] = (o, rise, w, root_slope(rise, float(g)))

    def record(
        self,
        jobs: list[_Job],
        U: FloatArray,
        cost: FloatArray,
        repeatable: npt.NDArray[np.bool_],
        sloped: npt.NDArray[np.bool_],
    ) -> None:
        """Put each fit in its chain (a re-fit of a point keeps the lower), with where it was
        started from and whether its slope may be computed (:meth:`solve`); keep a better
        point."""
        for k, (c, o, _, _, near_offset) in enumerate(jobs):
            rise = float(cost[k] - self.best_cost)
            trace = self.trace[c]
            at = bisect.bisect_left([p[0] for p in trace], o)
            same = at < len(trace) and trace[at][0] == o
            if not same or rise < trace[at][1]:  # else the point's fit stays
                slope = None if sloped[k] else math.nan
                trace[at : at + same] = [(o, rise, U[k].copy(), slope)]
                self.started_from[(c, o)] = near_offset if repeatable[k] else None
            if cost[k] < self.better_cost - BETTER_BY:
                self.better_cost = float(cost[k])
                self.better = U[k].copy()

    def trace_all(self, chains: Collection[tuple[int, int]] | None = None) -> None:
        """Advance every chain (or only ``chains``, as ``(coordinate, side)``: the others
        stay where they are, for good), a round of batched fits at a time, within the
        budget."""
        if chains is not None:
            self.alive = [a and ch in chains for a, ch in zip(self.alive, self.chains, strict=True)]
        while any(self.alive) and self.budget.left():
            self.fill_slopes([c for c, a in enumerate(self.alive) if a])
            jobs: list[_Job] = []
            for c in range(len(self.chains)):
                new = self.next_jobs(c) if self.alive[c] else []
                if not new:
                    self.alive[c] = False
                for job in new:
                    jobs.append((c, *job))
            if not jobs:
                break
            self.record(jobs, *self.solve(jobs))

    def end_offset(self, c: int) -> float | None:
        """Chain ``c``'s end: the offset [internal units] where its rise reaches the
        threshold, interpolated in its bracket (None: open, no bracket)."""
        self.fill_slopes([c])
        pts = self.trace[c]
        j = self.bracket(pts)
        return None if j is None else self.crossing(pts[j - 1], pts[j])

    def outcome(self, *, reprofile_if_better: bool = False) -> ProfileOutcome:
        """The interval ends read off the traces, and which other bounds set them."""
        problem, u = self.problem, self.u
        self.fill_slopes(range(len(self.chains)))
        ends: list[list[float | None]] = [[None, None] for _ in range(problem.n_free)]
        ended: list[tuple[int, int, float, FloatArray, FloatArray]] = []
        for c, (i, side) in enumerate(self.chains):
            pts = self.trace[c]
            j = self.bracket(pts)
            if j is None:
                continue  # never rose far enough before the bound: open
            off = self.crossing(pts[j - 1], pts[j])
            ends[i][0 if side < 0 else 1] = to_value(problem, i, u[i] + side * off)
            ended.append((i, side, off, pts[j - 1][2], pts[j][2]))
        suspects = _suspect_ends(problem, u, ended)
        # a better point that the caller will profile afresh: test the ends of that profile only
        limits = (
            {}
            if self.better is not None and reprofile_if_better
            else _bound_limited_ends(
                problem, u, self.best_cost, suspects, self.budget, self.threshold
            )
        )
        return ProfileOutcome(
            intervals=[(e[0], e[1]) for e in ends],
            better_point=self.better,
            limited_by=[
                (limits.get((i, -1), ()), limits.get((i, 1), ())) for i in range(problem.n_free)
            ],
        )


#: Distance [internal units] within which a coordinate sits on its bound.
_AT_BOUND = 1e-6
#: How far a bound is widened to test whether it sets an interval end: tenfold (log
#: coordinates only).
_WIDEN_LOG = float(np.log(10.0))
#: An end is set by a bound if, with the bound widened, it would move out by more than
#: this fraction of its distance from the optimum (internal coordinates).
_MOVES = 0.25


def _on_bound(problem: Problem, q: FloatArray) -> npt.NDArray[np.bool_]:
    return np.asarray((q - problem.lower <= _AT_BOUND) | (problem.upper - q <= _AT_BOUND))


def _suspect_ends(
    problem: Problem, u: FloatArray, ended: list[tuple[int, int, float, FloatArray, FloatArray]]
) -> list[tuple[int, int, float, FloatArray]]:
    """The ends, of ``(coordinate, side, offset, inner point, outer point)``, where either
    point of the bracket has a coordinate other than the one held on a bound that it is
    not on at the optimum ``u``: ``(coordinate, side, offset, outer point)`` each."""
    if not ended:
        return []
    hit = _on_bound(problem, np.array([e[3] for e in ended] + [e[4] for e in ended]))
    hit &= ~_on_bound(problem, u)
    hit = hit[: len(ended)] | hit[len(ended) :]
    hit[np.arange(len(ended)), [e[0] for e in ended]] = False
    suspect = np.any(hit, axis=1).tolist()
    return [(i, side, off, q1) for (i, side, off, _, q1), h in zip(ended, suspect, strict=True)
            if h]  # fmt: skip


def _bound_limited_ends(
    problem: Problem,
    u: FloatArray,
    best_cost: float,
    suspects: list[tuple[int, int, float, FloatArray]],
    budget: Budget,
    threshold: float,
) -> dict[tuple[int, int], tuple[str, ...]]:
    """Which interval ends the bounds of other parameters set, rather than the data.

    An end is suspect where the valley ran another parameter onto a bound it
    was not on at the optimum. The profile is then fitted once more, a quarter
    further out than the end (internal coordinates: log scale for every
    default bound), with the bounds of the other log coordinates ten times
    wider (those active at the optimum stay, so the optimum stays too),
    starting from the outer bracketing point. Where the parameter's own bound
    is nearer than that, the end cannot move so far and is left to the data.
    If the rise there is below the threshold, the end would move out by more
    than a quarter with the bounds widened: the data alone do not close the
    interval there, the bounds of the parameters that the fit moves beyond
    them do.

    Returns ``{(i, side): names}`` for the ends so set.
    """
    if not suspects or not budget.left():
        return {}
    # only the bounds of log coordinates are widened (every default bound is one): a
    # linear beta1 may be near -1, where the model stops being physical
    widen = np.where(problem.is_log & ~_on_bound(problem, u), _WIDEN_LOG, 0.0)
    relaxed = problem.with_bounds(problem.lower - widen, problem.upper + widen)
    # the test point, a quarter further out; where the parameter's own bound comes first
    # the end cannot move that far, and the data set it
    room = [
        (u[i] - problem.lower[i]) if side < 0 else (problem.upper[i] - u[i])
        for i, side, _, _ in suspects
    ]
    suspects = [s for s, r in zip(suspects, room, strict=True) if (1.0 + _MOVES) * s[2] <= r]
    if not suspects:
        return {}
    U0 = np.array([q for _, _, _, q in suspects])
    mask = np.zeros(U0.shape, dtype=bool)
    for k, (i, side, off, _) in enumerate(suspects):
        mask[k, i] = True
        U0[k, i] = u[i] + side * (1.0 + _MOVES) * off
    U, cost, _ = batched_levenberg_marquardt(
        relaxed, U0, budget, fixed_mask=mask, max_iter=400, atol=1e-4
    )
    out: dict[tuple[int, int], tuple[str, ...]] = {}
    for k, (i, side, _, _) in enumerate(suspects):
        if cost[k] - best_cost >= threshold:
            continue
        beyond = (U[k] < problem.lower - _AT_BOUND) | (U[k] > problem.upper + _AT_BOUND)
        names = tuple(problem.free[m] for m in np.flatnonzero(beyond) if m != i)
        if names:
            out[(i, side)] = names
    return out

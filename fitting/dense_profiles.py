"""Profile intervals of dense measurements: traced on bins, polished on every point.

A measurement of many thousands of points costs the profile likelihood's
hundreds of constrained fits in proportion to its points. Above
:data:`fitting.binning.BIN_ABOVE` points the profiles are traced on
:data:`fitting.binning.N_BINS` bins of adjacent points
(:func:`fitting.binning.binned`), from the bins' own optimum
next to the reported one, each bracket narrowed by up to
:data:`MAX_REFINE_BINS` fits (they are cheap there); then each end is polished on every point by
Venzon-Moolgavkar steps (:func:`fitting.profile_ends.polish_ends`), to the
sum of squares of all points at the threshold, and each end the bins leave
open is checked by one constrained fit of all points at the bound. An end
whose steps give up is polished again from its start moved onto the floor of
every point's valley (the held coordinate kept, the others fitted to every
point); one that gives up again is traced on every point from the optimum,
alone (the chains of a profile do not interact but through the budget, so it
ends where profiling every point would put it, open or closed). Where the rest
disagrees (an open end closes, the bins, the floor or those traces find a
better optimum), every point is profiled as before: the bins set the cost,
never the intervals. A better point the bins' traces meet is first converged
on every point: where it is better there too, it goes to a caller that moves
there and profiles again (``reprofile_if_better``, as a profile of every point
reports one). Which ends the bounds of other parameters set
(``ProfileOutcome.limited_by``) is judged on the bins, but for an end that
stays open on every point: no bound is said to set it (as when every point is
profiled, where only closed ends are tested).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fitting import binning
from fitting.problem import Problem
from fitting.profile_ends import polish_ends
from fitting.search import Budget, batched_levenberg_marquardt
from fitting.uncertainty import (
    BETTER_BY,
    CHI2_95,
    Curvature,
    ProfileLikelihood,
    ProfileOutcome,
    curvature,
    to_value,
)
from fitting.uncertainty import profile_intervals as profile_every_point

__all__ = ["MAX_REFINE_BINS", "profile_intervals"]

#: Constrained fits spent narrowing one end's bracket on the bins, at most: there they
#: are cheap, and a polish started near the threshold settles where one started at the
#: optimum (a bracket's inner point after too few) gives up.
MAX_REFINE_BINS = 16

FloatArray = npt.NDArray[np.float64]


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
    """95 % profile intervals, as :func:`fitting.uncertainty.profile_intervals`.

    Above :data:`fitting.binning.BIN_ABOVE` points, traced on bins and
    polished on every point (this module's description); otherwise, and wherever that
    disagrees, traced on every point.
    """
    if problem.n_points > binning.BIN_ABOVE and problem.n_free >= 2:
        outcome = _binned_then_polished(
            problem, u, best_cost, curv, budget, threshold, reprofile_if_better
        )
        if outcome is not None:
            return outcome
    return profile_every_point(
        problem, u, best_cost, curv, budget,
        threshold=threshold, reprofile_if_better=reprofile_if_better,
    )  # fmt: skip


def _binned_then_polished(
    problem: Problem,
    u: FloatArray,
    best_cost: float,
    curv: Curvature,
    budget: Budget,
    threshold: float,
    reprofile_if_better: bool,
) -> ProfileOutcome | None:
    """The intervals traced on bins and polished on every point (the ends whose polish
    gives up traced on every point); None where they disagree. A better point the bins
    meet is handed to a caller that profiles again from it (``reprofile_if_better``)
    where every point finds it better too (:func:`_better_here`)."""
    bins = binning.binned(problem)
    U, c, _ = batched_levenberg_marquardt(bins, u[None, :], budget, tol=1e-10)
    ub, cost_b = U[0], float(c[0])
    # (not settled by the slopes: the polish starts from a bracket point, so it is narrowed)
    traced = ProfileLikelihood(bins, ub, cost_b, curvature(bins, ub), budget, threshold=threshold,
                               max_refine=MAX_REFINE_BINS, settle=False)  # fmt: skip
    traced.trace_all()
    if traced.better is not None and reprofile_if_better and budget.left():
        return _better_here(problem, traced.better, best_cost, budget)
    if traced.better is not None or not budget.left():
        return None
    # which ends other parameters' bounds set: judged on the bins (a widened-bounds fit
    # a quarter further out; its verdict is coarse by design, the bins do for it)
    found = traced.outcome()
    closed: list[tuple[int, int]] = []
    starts: list[FloatArray] = []
    open_ends: list[tuple[int, FloatArray]] = []
    for n, (i, side) in enumerate(traced.chains):
        pts = traced.trace[n]
        j = traced.bracket(pts)
        if j is None:
            if pts[-1][0] > 0:
                open_ends.append((i, pts[-1][2]))
            continue
        # from the bracket's point nearer the threshold: a minimum of the other
        # coordinates (a point interpolated between two far apart leaves a curved valley)
        closed.append((i, side))
        starts.append(min(pts[j - 1 : j + 1], key=lambda p: abs(p[1] - threshold))[2])
    ends = _polished(problem, u, closed, starts, best_cost, threshold, budget)
    if ends is None or not _still_open(problem, best_cost, open_ends, budget, threshold):
        return None
    intervals: list[list[float | None]] = [[None, None] for _ in range(problem.n_free)]
    for (i, side), e in zip(closed, ends, strict=True):
        if e is not None:
            intervals[i][0 if side < 0 else 1] = to_value(problem, i, float(e[i]))
    gave_up = [chain for chain, e in zip(closed, ends, strict=True) if e is None]
    opened = _traced_here(problem, u, best_cost, curv, budget, threshold, gave_up, intervals)
    if opened is None:
        return None
    # an end open on every point that the bins closed: no other bound sets it (as when
    # every point is profiled, where only closed ends are tested for that)
    limited_by = [
        (() if (i, -1) in opened else lo, () if (i, 1) in opened else hi)
        for i, (lo, hi) in enumerate(found.limited_by)
    ]
    return ProfileOutcome(
        intervals=[(lo, hi) for lo, hi in intervals],
        better_point=None,
        limited_by=limited_by,
    )


def _better_here(
    problem: Problem, q: FloatArray, best_cost: float, budget: Budget
) -> ProfileOutcome | None:
    """The better point ``q`` the bins met, converged on every point, as the outcome's
    ``better_point`` (its intervals are not read); None where every point does not find
    it better than the optimum (then every point is profiled)."""
    U, cost, _ = batched_levenberg_marquardt(problem, q[None, :], budget, tol=1e-10)
    if not cost[0] < best_cost - BETTER_BY:
        return None
    d = problem.n_free
    return ProfileOutcome(
        intervals=[(None, None)] * d, better_point=U[0], limited_by=[((), ())] * d
    )


def _still_open(
    problem: Problem,
    best_cost: float,
    open_ends: list[tuple[int, FloatArray]],
    budget: Budget,
    threshold: float,
) -> bool:
    """Whether every point, fitted at each open end's bound, stays below the threshold."""
    if not open_ends:
        return True
    U0 = np.array([q for _, q in open_ends])
    mask = np.zeros(U0.shape, dtype=bool)
    for k, (i, _) in enumerate(open_ends):
        mask[k, i] = True
    _, cost, _ = batched_levenberg_marquardt(
        problem, U0, budget, fixed_mask=mask, max_iter=400, atol=1e-4
    )
    return bool(np.all(cost - best_cost < threshold))


def _traced_here(
    problem: Problem,
    u: FloatArray,
    best_cost: float,
    curv: Curvature,
    budget: Budget,
    threshold: float,
    chains: list[tuple[int, int]],
    intervals: list[list[float | None]],
) -> list[tuple[int, int]] | None:
    """Trace ``chains`` (coordinate, side) on every point from ``u`` and put their ends in
    ``intervals``, as profiling every point would (its chains do not interact but through
    the budget; where the budget runs out, what was traced is kept, as there). Returns
    the chains that stayed open, or None where the traces met a better optimum (then
    every point is profiled from it)."""
    if not chains:
        return []
    profiles = ProfileLikelihood(problem, u, best_cost, curv, budget, threshold=threshold)
    profiles.trace_all(chains)
    if profiles.better is not None:
        return None
    opened: list[tuple[int, int]] = []
    for c, (i, side) in enumerate(profiles.chains):
        if (i, side) in chains:
            off = profiles.end_offset(c)
            if off is None:
                opened.append((i, side))
            end = None if off is None else to_value(problem, i, float(u[i] + side * off))
            intervals[i][0 if side < 0 else 1] = end
    return opened


def _polished(
    problem: Problem,
    u: FloatArray,
    chains: list[tuple[int, int]],
    starts: list[FloatArray],
    best_cost: float,
    threshold: float,
    budget: Budget,
) -> list[FloatArray | None] | None:
    """Each chain's end polished on every point from its start; where that gives up, again
    from the start moved onto the floor of every point's valley (:func:`_on_floor`).
    None where that floor lies below the optimum (a better optimum: profile every point)."""
    target = best_cost + threshold
    ends = polish_ends(problem, u, chains, np.array(starts).reshape(len(starts), problem.n_free),
                       target, budget)  # fmt: skip
    again = [n for n, e in enumerate(ends) if e is None]
    if again and budget.left():
        retried = [chains[n] for n in again]
        floor, cost = _on_floor(problem, retried, [starts[n] for n in again], budget)
        if np.any(cost < best_cost - BETTER_BY):
            return None
        for n, e in zip(again, polish_ends(problem, u, retried, floor, target, budget),
                        strict=True):  # fmt: skip
            ends[n] = e
    return ends


def _on_floor(
    problem: Problem, chains: list[tuple[int, int]], starts: list[FloatArray], budget: Budget
) -> tuple[FloatArray, FloatArray]:
    """The starts moved onto the floor of every point's valley: each chain's held
    coordinate kept, the others fitted to every point (the bins' valley may lie a few
    tenths of a chi-square beside it, :mod:`fitting.binning`); and their costs."""
    U0 = np.array(starts).reshape(len(starts), problem.n_free)
    mask = np.zeros(U0.shape, dtype=bool)
    mask[np.arange(len(chains)), [i for i, _ in chains]] = True
    U, cost, _ = batched_levenberg_marquardt(problem, U0, budget, fixed_mask=mask, max_iter=40,
                                             atol=1e-4, geodesic=False)  # fmt: skip
    return U, cost

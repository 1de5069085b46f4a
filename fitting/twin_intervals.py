"""The intervals a solution and its twin share.

The twin map (:mod:`model.twins`) keeps ``beta1`` (and ``k``) as they are,
so the profile likelihood of ``beta1`` is one function of ``beta1`` for both
sets: its value at ``beta1 = b`` is the lowest sum of squares over every
parameter set in the bounds with that ``beta1``. Each solution's profile
traces that minimum along its own valley only, and the two valleys are not
alike within the bounds: the box is not symmetric under the map, and past
some ``beta1`` one of the two sets stops being physical (``alpha' <= 0``)
while the other goes on. There each trace rises for a reason the data do not
give, and the two would report different intervals for one parameter of one
transmissibility. Measured (``python bench/bench_twin_intervals.py``, 40 random
truths of the fitting benchmark, both kinds of data): before this sharing, 8 of
54 twin pairs reported beta1 ends more than 1 % apart, up to a factor 2.8; at
truth 8 (magnitude-only) beta1 <= 0.39 against <= 0.91, where beta1 = 0.6 fits
within a rise of 0.73 as the second set.

So both solutions report the union of the two intervals, end by end: an end
is the one of the twin that reaches further (open where either is), with that
twin's record of which bounds set it.
"""

from __future__ import annotations

import numpy as np

from fitting.appraisal import Intervals, LimitedBy, Profiled
from fitting.problem import Problem
from fitting.solutions import twin_point
from model import TWIN_INVARIANT

__all__ = ["share_twin_intervals"]

_SIDES = ("lower", "upper")


def share_twin_intervals(problem: Problem, profiled: list[Profiled], same: float) -> list[Profiled]:
    """The candidates, each twin pair with the intervals of ``beta1`` (and ``k``) shared.

    Parameters
    ----------
    problem : Problem
        The weighted least-squares problem of the candidates.
    profiled : list of Profiled
        The candidates' uncertainties.
    same : float
        Largest difference of internal coordinates between a candidate and the
        twin of another for the two to be a pair.

    Returns
    -------
    list of Profiled
        In the same order; where a pair's intervals differed, each one's
        notes say which end it takes from its twin.
    """
    out = list(profiled)
    shared = [i for i, name in enumerate(problem.free) if name in TWIN_INVARIANT]
    if not shared:
        return out
    paired: set[int] = set()
    for a, p in enumerate(out):
        tw, _ = twin_point(problem, p.u)
        if tw is None or a in paired:
            continue
        for b in range(a + 1, len(out)):
            if b not in paired and np.max(np.abs(out[b].u - tw)) <= same:
                out[a], out[b] = (
                    _union(problem, shared, out[a], out[b]),
                    _union(problem, shared, out[b], out[a]),
                )
                paired |= {a, b}
                break
    return out


def _further(a: float | None, b: float | None, side: int) -> float | None:
    """The end that reaches further on ``side`` (0 low, 1 high); open if either is."""
    if a is None or b is None:
        return None
    return min(a, b) if side == 0 else max(a, b)


def _moved(mine: float | None, end: float | None) -> bool:
    """Whether the union's end differs from this set's own by more than rounding."""
    if mine is None or end is None:
        return mine is not end
    return abs(end - mine) > 1e-6 * max(abs(mine), 1e-12)


def _record(
    mine: tuple[str, ...],
    theirs: tuple[str, ...],
    own_end: float | None,
    twin_end: float | None,
    end: float | None,
) -> tuple[str, ...]:
    """Which bounds set the union's end: those of the set it comes from (where both sets
    end there, only bounds that set both). A data-set end of one twin beyond the other's
    cut-short end is set by the data: at the nominal truth with alpha >= 0.5, the set whose
    valley alpha's bound cut short reaches the twin's end, and no further, once that bound
    is widened (``tests/fitting/test_uncertainty.py``)."""
    if end is None:
        return ()
    if not _moved(own_end, twin_end):
        return tuple(sorted(set(mine) & set(theirs)))
    return theirs if _moved(own_end, end) else mine


def _union(problem: Problem, shared: list[int], own: Profiled, twin: Profiled) -> Profiled:
    """``own`` with each shared interval the union of its and the twin's, end by end.

    Both readings of an end are united apart: the end within the bounds, and
    whether the data alone set it (``ci95`` opens an end that other parameters'
    bounds set; the union is open there if either twin's is).
    """
    within: Intervals = list(own.within)
    limited: LimitedBy = list(own.limited_by)
    notes = list(own.notes)
    for i in shared:
        ends, by = list(within[i]), list(limited[i])
        for side in (0, 1):
            mine, theirs = own.within[i][side], twin.within[i][side]
            ends[side] = _further(mine, theirs, side)
            by[side] = _record(own.limited_by[i][side], twin.limited_by[i][side], mine, theirs,
                               ends[side])  # fmt: skip
            what = []
            if _moved(mine, ends[side]):
                shown = "open" if ends[side] is None else f"{ends[side]:.4g}"
                what.append(f"within the bounds it is {shown} (this set's own profile: {mine:.4g})")
            if own.limited_by[i][side] and not by[side]:
                what.append("the data set it (the bounds set only this set's own end)")
            if what:
                notes.append(_SHARED_NOTE.format(side=_SIDES[side], name=problem.free[i])
                             + "; ".join(what))  # fmt: skip
        within[i], limited[i] = (ends[0], ends[1]), (by[0], by[1])
    return Profiled(own.u, own.cost, own.curvature, within, limited, tuple(notes))


_SHARED_NOTE = (
    "the {side} end of {name}'s 95% interval is the union of this set's and the twin's "
    "(the twin has the same {name} and exactly the same transmissibility, so one profile "
    "likelihood holds both; within the bounds one set's valley can be cut short where the "
    "other's goes on): "
)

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

So both solutions report, at each end, the end of the twin that reaches
further (open where either is), with that twin's record of which bounds set
it. Only twins of equal sum of squares share: a prior on a parameter the swap
changes makes the twin worse, and then the two profiles are not one function.
Two ends within :data:`SAME_END` of each other are one end: the profiles
place an end only to within a few 1e-4.
"""

from __future__ import annotations

import numpy as np

from fitting.appraisal import Intervals, LimitedBy, Profiled
from fitting.problem import Problem
from fitting.solutions import twin_point
from model import TWIN_INVARIANT

__all__ = ["SAME_END", "share_twin_intervals"]

#: Relative distance within which two interval ends are one end.
SAME_END = 1e-3
#: Relative difference of the sums of squares within which two twins fit equally well.
_SAME_COST = 1e-9

_SIDES = ("lower", "upper")


def share_twin_intervals(problem: Problem, profiled: list[Profiled], same: float) -> list[Profiled]:
    """The candidates, each twin pair with the intervals of ``beta1`` (and ``k``) shared.

    Parameters
    ----------
    problem : Problem
        The weighted least-squares problem of the candidates.
    profiled : list of Profiled
        The candidates' uncertainties, each solution once.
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
    paired: set[int] = set()
    for a, p in enumerate(out):
        tw, _ = twin_point(problem, p.u) if shared and a not in paired else (None, "")
        if tw is None:
            continue
        for b in range(a + 1, len(out)):
            q = out[b]
            if b in paired or np.max(np.abs(q.u - tw)) > same or not _equal_cost(p, q):
                continue
            out[a], out[b] = _union(problem, shared, p, q), _union(problem, shared, q, p)
            paired |= {a, b}
            break
    return out


def _equal_cost(p: Profiled, q: Profiled) -> bool:
    return abs(p.cost - q.cost) <= _SAME_COST * max(abs(p.cost), abs(q.cost), 1.0)


def _moved(mine: float | None, end: float | None) -> bool:
    """Whether two ends differ by more than :data:`SAME_END` (relative), or in openness."""
    if mine is None or end is None:
        return mine is not end
    return abs(end - mine) > SAME_END * max(abs(mine), 1e-12)


def _further(a: float | None, b: float | None, side: int) -> float | None:
    """The end that reaches further on ``side`` (0 low, 1 high); open if either is."""
    if a is None or b is None:
        return None
    return min(a, b) if side == 0 else max(a, b)


def _record(
    mine: tuple[str, ...],
    theirs: tuple[str, ...],
    own_end: float | None,
    twin_end: float | None,
    end: float | None,
) -> tuple[str, ...]:
    """Which bounds set the shared end: those of the set it comes from.

    Where both sets end there, it is set by the data if it is for either set,
    else by the bounds of both. A data-set end of one twin beyond the other's
    cut-short end is set by the data: at the nominal truth with alpha >= 0.5,
    the set whose valley alpha's bound cut short reaches the twin's end, and no
    further, once that bound is widened (``tests/fitting/test_uncertainty.py``).
    """
    if end is None:
        return ()
    if not _moved(own_end, twin_end):
        return tuple(sorted({*mine, *theirs})) if mine and theirs else ()
    return theirs if _moved(own_end, end) else mine


def _union(problem: Problem, shared: list[int], own: Profiled, twin: Profiled) -> Profiled:
    """``own`` with each shared end the further of its own and the twin's, with the
    record of the set it comes from (:func:`_record`), and a note where it changed."""
    within: Intervals = list(own.within)
    limited: LimitedBy = list(own.limited_by)
    notes = list(own.notes)
    for i in shared:
        name = problem.free[i]
        ends, by = list(within[i]), list(limited[i])
        for side in (0, 1):
            mine, theirs = own.within[i][side], twin.within[i][side]
            mine_by = own.limited_by[i][side]
            ends[side] = _further(mine, theirs, side)
            by[side] = _record(mine_by, twin.limited_by[i][side], mine, theirs, ends[side])
            note = _note(name, side, mine, ends[side], mine_by, by[side])
            if note:
                notes.append((name, note))
        within[i], limited[i] = (ends[0], ends[1]), (by[0], by[1])
    return Profiled(own.u, own.cost, own.curvature, within, limited, tuple(notes))


def _note(
    name: str,
    side: int,
    mine: float | None,
    end: float | None,
    mine_by: tuple[str, ...],
    by: tuple[str, ...],
) -> str:
    """What the twin changed at one end of ``name``'s interval, in words (empty: nothing)."""
    what = []
    if _moved(mine, end):
        shown = "open" if end is None else f"{end:.4g}"
        what.append(f"within the bounds it is {shown}, where this set's own profile ends at "
                    f"{mine:.4g}")  # fmt: skip
    if mine_by and not by and end is not None:
        what.append(
            f"the data set it: the bounds of {', '.join(mine_by)} cut only this set's own "
            "valley short"
        )
    if not what:
        return ""
    return (
        f"the {_SIDES[side]} end of {name}'s 95% interval is the further of this set's and "
        f"the twin's (the twin has the same {name} and exactly the same transmissibility, so "
        "one profile likelihood holds both; within the bounds one set's valley can be cut "
        "short where the other's goes on): " + "; ".join(what)
    )

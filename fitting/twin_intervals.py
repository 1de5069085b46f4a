"""The intervals that solutions of equal fit share: beta1's, between twins.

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

The same holds for any solutions that fit equally well with the same value of
such a parameter: every point a profile traces is a parameter set in the
bounds, so each end that one of them reaches is one the data do not reject.
Where the two elements nearly coincide the equal fits form a continuum
(random truth 17 of the same benchmark, complex: four solutions at the same
chi-square and beta1 = 0.13036, whose own profiles ended at 1.08 and 1.81).

So every solution of such a group reports, at each end of that parameter's
interval, the end that reaches furthest (open where any is), with the record
of the solution it comes from (which bounds set it). Only solutions of equal
sum of squares share: a prior on a parameter the swap changes makes the twin
worse, and then the profiles are measured from different minima. Two ends (or
values) within :data:`SAME_END` of each other are one: the profiles place an
end only to within a few 1e-4.
"""

from __future__ import annotations

from fitting.appraisal import Intervals, LimitedBy, Profiled
from fitting.problem import Problem
from model import TWIN_INVARIANT

__all__ = ["SAME_END", "share_twin_intervals"]

#: Relative distance within which two interval ends, or two values, are one.
SAME_END = 1e-3
#: Relative difference of the sums of squares within which two solutions fit equally well.
_SAME_COST = 1e-9

_SIDES = ("lower", "upper")


def share_twin_intervals(problem: Problem, profiled: list[Profiled]) -> list[Profiled]:
    """The candidates, the intervals of ``beta1`` (and ``k``) shared within each group
    of equal fit and equal value (a solution and its twin, at least).

    Parameters
    ----------
    problem : Problem
        The weighted least-squares problem of the candidates.
    profiled : list of Profiled
        The candidates' uncertainties, each solution once.

    Returns
    -------
    list of Profiled
        In the same order; where a group's intervals differed, each member's
        notes say which end it takes from the others.
    """
    out = list(profiled)
    for i, name in enumerate(problem.free):
        if name not in TWIN_INVARIANT:
            continue
        for group in _groups(problem, out, i):
            members = [out[k] for k in group]
            for k in group:
                out[k] = _shared(name, i, out[k], members)
    return out


def _groups(problem: Problem, profiled: list[Profiled], i: int) -> list[list[int]]:
    """The groups (two or more) of equal cost and equal value of free parameter ``i``."""
    values = [problem.value_dict(p.u)[problem.free[i]] for p in profiled]
    groups: list[list[int]] = []
    for k, p in enumerate(profiled):
        for g in groups:
            q = profiled[g[0]]
            if _equal_cost(p, q) and not _moved(values[g[0]], values[k]):
                g.append(k)
                break
        else:
            groups.append([k])
    return [g for g in groups if len(g) > 1]


def _equal_cost(p: Profiled, q: Profiled) -> bool:
    return abs(p.cost - q.cost) <= _SAME_COST * max(abs(p.cost), abs(q.cost), 1.0)


def _moved(mine: float | None, end: float | None) -> bool:
    """Whether two ends differ by more than :data:`SAME_END` (relative), or in openness."""
    if mine is None or end is None:
        return mine is not end
    return abs(end - mine) > SAME_END * max(abs(mine), 1e-12)


def _furthest(ends: list[float | None], side: int) -> float | None:
    """The end that reaches furthest on ``side`` (0 low, 1 high); open if any is."""
    if any(e is None for e in ends):
        return None
    finite = [e for e in ends if e is not None]
    return min(finite) if side == 0 else max(finite)


def _record(
    records: list[tuple[str, ...]], ends: list[float | None], end: float | None
) -> tuple[str, ...]:
    """Which bounds set the shared ``end``: those of the solutions that end there.

    It is set by the data if it is for any of them, else by the bounds of all.
    A data-set end of one solution beyond another's cut-short end is set by the
    data: at the nominal truth with alpha >= 0.5, the set whose valley alpha's
    bound cut short reaches its twin's end, and no further, once that bound is
    widened (``tests/fitting/test_uncertainty.py``).
    """
    if end is None:
        return ()
    there = [r for r, e in zip(records, ends, strict=True) if not _moved(e, end)]
    if any(not r for r in there):
        return ()
    return tuple(sorted({n for r in there for n in r}))


def _shared(name: str, i: int, own: Profiled, group: list[Profiled]) -> Profiled:
    """``own`` with free parameter ``i``'s ends the furthest of the group's, each with its
    record (:func:`_record`), and a note where one changed."""
    within: Intervals = list(own.within)
    limited: LimitedBy = list(own.limited_by)
    notes = list(own.notes)
    ends: list[float | None] = []
    by: list[tuple[str, ...]] = []
    for side in (0, 1):
        all_ends = [p.within[i][side] for p in group]
        ends.append(_furthest(all_ends, side))
        by.append(_record([p.limited_by[i][side] for p in group], all_ends, ends[side]))
        note = _note(name, side, own.within[i][side], ends[side], own.limited_by[i][side], by[side])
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
    """What the others changed at one end of ``name``'s interval, in words (empty: nothing)."""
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
        f"the {_SIDES[side]} end of {name}'s 95% interval is the furthest of the sets that fit "
        f"equally well with the same {name} (this one, its twin: exactly the same "
        "transmissibility, so one profile likelihood holds them all; within the bounds one "
        "set's valley can be cut short where another's goes on): " + "; ".join(what)
    )

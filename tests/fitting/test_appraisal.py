"""The appraisal of candidate solutions: what a candidate's profile moving it costs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fitting.appraisal import Appraisal
from fitting.problem import Problem
from fitting.search import Budget
from fitting.uncertainty import curvature
from tests.fitting.conftest import BETA2_FIXED as OPTIONS
from tests.fitting.conftest import MakeMeasurement, beta2_fixed_optimum


def _off_optimum(problem: Problem, u: np.ndarray) -> tuple[np.ndarray, float]:
    """A point 1.5 standard errors off the optimum ``u`` in alpha, the others not refitted
    (in the valley, above its floor), and its cost."""
    v = u.copy()
    v[0] += 1.5 * curvature(problem, u).se_internal[0]
    return v, float(problem.cost(v[None, :])[0])


def test_a_candidate_moved_onto_a_solution_profiled_before_takes_its_uncertainty(
    make_measurement: MakeMeasurement,
) -> None:
    """Candidates of one long valley move onto the same optimum: it is profiled once, and
    what the second gets is what profiling it again would give."""
    problem, u, cost = beta2_fixed_optimum(make_measurement)
    v, cost_v = _off_optimum(problem, u)
    budget = Budget(10**7, 60.0)
    appraisal = Appraisal(problem, OPTIONS, budget)
    first = appraisal.profile(u, cost)
    profiling = budget.nfev
    moved = appraisal.profile(v, cost_v)
    assert appraisal.messages[-1].startswith("the profile likelihood found a better optimum")
    assert moved.u is first.u and moved.within == first.within
    assert moved.limited_by == first.limited_by
    spent = budget.nfev - profiling
    fresh = Budget(10**7, 60.0)
    alone = Appraisal(problem, OPTIONS, fresh).profile(v, cost_v)
    # without that solution profiled before, the moved candidate is profiled again
    assert fresh.nfev - spent > 0.5 * profiling
    assert np.max(np.abs(alone.u - u)) < 1e-4
    for (lo, hi), (lo_a, hi_a) in zip(first.within, alone.within, strict=True):
        assert lo_a == pytest.approx(lo, rel=1e-3) and hi_a == pytest.approx(hi, rel=1e-3)


@pytest.mark.parametrize("apart", ["farther than the rule", "lower by more than 0.01"])
def test_a_candidate_moved_beside_a_solution_profiled_before_is_profiled_afresh(
    make_measurement: MakeMeasurement, apart: str
) -> None:
    """What a moved candidate takes must be the same solution: not one 0.05 away in a
    coordinate, nor one whose sum of squares is higher than the candidate's new point."""
    problem, u, cost = beta2_fixed_optimum(make_measurement)
    v, cost_v = _off_optimum(problem, u)
    first = Appraisal(problem, OPTIONS, Budget(10**7, 60.0)).profile(u, cost)
    elsewhere = (
        dataclasses.replace(first, u=first.u + np.array([0.05, 0.0, 0.0, 0.0]))
        if apart == "farther than the rule"
        else dataclasses.replace(first, cost=first.cost + 1.0)
    )
    appraisal = Appraisal(problem, OPTIONS, Budget(10**7, 60.0))
    appraisal.profiled.append(elsewhere)
    moved = appraisal.profile(v, cost_v)
    assert appraisal.messages[-1].startswith("the profile likelihood found a better optimum")
    assert moved.u is not elsewhere.u and moved.within is not elsewhere.within
    assert np.max(np.abs(moved.u - u)) < 1e-4  # profiled afresh at the optimum

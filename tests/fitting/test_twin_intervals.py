from __future__ import annotations

import numpy as np

from fitting import FitOptions, identify
from fitting.appraisal import Profiled
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt
from fitting.solutions import twin_point
from fitting.twin_intervals import share_twin_intervals
from fitting.uncertainty import CHI2_95, curvature
from model import SuspensionParameters
from tests.fitting.conftest import MakeMeasurement

MASS, K = 9600.0, 1.2e6
#: Random truth 8 of the fitting benchmark (seed 99): its magnitude-only data (seed 50 008)
#: gave beta1 <= 0.39 for one twin and <= 0.91 for the other before the two were shared.
TRUTH_8 = SuspensionParameters(
    alpha=0.5819992484710331, beta1=0.0427898767656078, beta2=7.850352566522245,
    xi1=0.27798759775826004, xi2=0.5014030225608136,
)  # fmt: skip


def _rise_at_beta1(problem: Problem, start: np.ndarray, beta1: float) -> float:
    """The lowest rise of the sum of squares with beta1 held, fitted from ``start``."""
    i = problem.free.index("beta1")
    u0 = start.copy()[None, :]
    u0[0, i] = np.log(beta1)
    mask = np.zeros(u0.shape, dtype=bool)
    mask[0, i] = True
    _, cost, _ = batched_levenberg_marquardt(
        problem, problem.clip(u0), Budget(10**6, 60.0), fixed_mask=mask, max_iter=2000, atol=1e-8
    )
    return float(cost[0])


def test_twins_report_one_beta1_interval_that_holds_every_set_that_fits(
    make_measurement: MakeMeasurement,
) -> None:
    m = make_measurement(TRUTH_8, noise=0.01, complex_data=False, seed=50_008)
    result = identify(m, mass=MASS, stiffness=K)
    twin = next(a for a in result.alternatives if a.reason.startswith("twin"))
    top, other = result.parameters["beta1"], twin.parameters["beta1"]
    assert top.ci95 == other.ci95
    assert top.ci95_within_bounds == other.ci95_within_bounds
    hi = top.ci95[1]
    assert hi is not None and hi > 0.6
    # beta1 = 0.6 lies inside the shared interval and beyond where the reported set's own
    # profile ended: a set within the bounds fits there within the threshold
    problem = Problem(
        m, mass=MASS, stiffness=K, options=FitOptions(),
        noise_scale=result.statistics["noise_sd"],
    )  # fmt: skip
    best = problem.cost(problem.to_internal(result.values())[None, :])[0]
    u_twin = problem.to_internal({k: v.value for k, v in twin.parameters.items()})
    assert _rise_at_beta1(problem, u_twin, 0.6) - best < CHI2_95
    notes = [w for w in result.warnings if "the furthest of the sets that fit equally well" in w]
    assert len(notes) == 1 and "upper end of beta1" in notes[0]


def _profiled(
    problem: Problem,
    u: np.ndarray,
    beta1: tuple[float | None, float | None],
    limited: tuple[tuple[str, ...], tuple[str, ...]] = ((), ()),
    cost: float = 0.0,
) -> Profiled:
    i = problem.free.index("beta1")
    within: list[tuple[float | None, float | None]] = [(0.1, 1.0)] * problem.n_free
    within[i] = beta1
    limits: list[tuple[tuple[str, ...], tuple[str, ...]]] = [((), ())] * problem.n_free
    limits[i] = limited
    return Profiled(u, cost, curvature(problem, u), within, limits)


def _pair(make_measurement: MakeMeasurement) -> tuple[Problem, np.ndarray, np.ndarray, int]:
    problem = Problem(make_measurement(), mass=MASS, stiffness=K, options=FitOptions())
    u = problem.to_internal(SuspensionParameters().dimensionless())
    u_twin, _ = twin_point(problem, u)
    assert u_twin is not None
    return problem, u, u_twin, problem.free.index("beta1")


def _texts(p: Profiled) -> list[str]:
    return [text for _, text in p.notes]


def test_each_end_is_the_one_that_reaches_further_with_its_bounds_record(
    make_measurement: MakeMeasurement,
) -> None:
    problem, u, u_twin, i = _pair(make_measurement)
    far = problem.to_internal(SuspensionParameters(alpha=2.0, beta1=0.2).dimensionless())
    # one set's upper end is cut short by alpha's bound, the twin's data-set end is further:
    # the data set the shared end
    a = _profiled(problem, u, (0.05, 0.2), ((), ("alpha",)))
    b = _profiled(problem, u_twin, (None, 0.3))
    c = _profiled(problem, far, (0.07, 0.25))
    out = share_twin_intervals(problem, [a, b, c])
    assert out[0].within[i] == (None, 0.3) and out[1].within[i] == (None, 0.3)
    assert out[0].limited_by[i] == ((), ()) and out[1].limited_by[i] == ((), ())
    assert [t.split(" end of")[0] for t in _texts(out[0])] == ["the lower", "the upper"]
    assert "the data set it: the bounds of alpha cut only this set's" in _texts(out[0])[1]
    assert out[1].notes == ()
    # the other parameters, and a candidate of equal fit with another beta1, are left alone
    assert out[0].within[0] == (0.1, 1.0) and out[2] is c
    # where the further end is one that other bounds set, both report it so (ci95 opens it)
    a = _profiled(problem, u, (0.05, 0.4), ((), ("xi2",)))
    b = _profiled(problem, u_twin, (0.05, 0.3))
    out = share_twin_intervals(problem, [b, a])
    assert [p.within[i] for p in out] == [(0.05, 0.4)] * 2
    assert [p.limited_by[i] for p in out] == [((), ("xi2",))] * 2


def test_one_end_of_both_twins_is_set_by_the_bounds_that_set_both(
    make_measurement: MakeMeasurement,
) -> None:
    problem, u, u_twin, i = _pair(make_measurement)
    # the same end (to within the profiles' precision), cut by other bounds in each set
    a = _profiled(problem, u, (0.05, 0.4), ((), ("alpha",)))
    b = _profiled(problem, u_twin, (0.05, 0.4000001), ((), ("xi2",)))
    out = share_twin_intervals(problem, [a, b])
    assert [p.limited_by[i][1] for p in out] == [("alpha", "xi2")] * 2
    assert all(p.notes == () for p in out)
    # set by the data in one of them: set by the data
    b = _profiled(problem, u_twin, (0.05, 0.4000001))
    out = share_twin_intervals(problem, [a, b])
    assert [p.limited_by[i][1] for p in out] == [()] * 2


def test_an_open_end_of_the_twin_opens_both_without_calling_it_data_set(
    make_measurement: MakeMeasurement,
) -> None:
    problem, u, u_twin, i = _pair(make_measurement)
    a = _profiled(problem, u, (0.05, 0.4), ((), ("alpha",)))
    b = _profiled(problem, u_twin, (0.05, None))
    out = share_twin_intervals(problem, [a, b])
    assert [p.within[i] for p in out] == [(0.05, None)] * 2
    assert _texts(out[0]) and "within the bounds it is open" in _texts(out[0])[0]
    assert "the data set it" not in _texts(out[0])[0]


def test_twins_that_do_not_fit_equally_well_keep_their_own_intervals(
    make_measurement: MakeMeasurement,
) -> None:
    # a prior on a parameter the swap changes makes the twin worse: two profiles, two
    # likelihoods
    problem, u, u_twin, _ = _pair(make_measurement)
    a = _profiled(problem, u, (0.05, 0.2), cost=10.0)
    b = _profiled(problem, u_twin, (None, 0.3), cost=10.06)
    assert share_twin_intervals(problem, [a, b]) == [a, b]


def test_every_set_of_equal_fit_and_equal_beta1_shares_its_interval(
    make_measurement: MakeMeasurement,
) -> None:
    # where the elements nearly coincide the equal fits form a continuum: three sets (not
    # twins of each other) with the same beta1 and chi-square
    problem, u, u_twin, i = _pair(make_measurement)
    other = problem.to_internal(SuspensionParameters(alpha=2.0).dimensionless())
    group = [
        _profiled(problem, u, (0.05, 1.08), cost=5.0),
        _profiled(problem, other, (0.06, 1.81), cost=5.0 + 1e-12),
        _profiled(problem, u_twin, (0.05, 1.8100001), ((), ("xi2",)), cost=5.0),
    ]
    out = share_twin_intervals(problem, group)
    assert [p.within[i] for p in out] == [(0.05, 1.8100001)] * 3
    # the furthest end is the data's for one of the two sets that reach it
    assert [p.limited_by[i] for p in out] == [((), ())] * 3
    assert [len(p.notes) for p in out] == [1, 1, 1]
    assert "the data set it: the bounds of xi2" in _texts(out[2])[0]

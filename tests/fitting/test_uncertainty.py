"""Intervals: the profile likelihood against brute force, Wald in the quadratic limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from fitting import FitOptions, identify
from fitting.problem import Problem
from model import DIMENSIONLESS_NAMES
from tests.fitting.conftest import SOFT, MakeMeasurement, beta2_fixed_optimum


def constrained_rise(problem: Problem, u_best: np.ndarray, i: int, x: float) -> float:
    """Rise of the minimum sum of squares with coordinate i held at x (scipy, tight)."""
    idx = [k for k in range(problem.n_free) if k != i]

    def res(v: np.ndarray) -> np.ndarray:
        u = u_best.copy()
        u[idx] = v
        u[i] = x
        return problem.residuals(u[None, :])[0]

    fit = least_squares(res, u_best[idx], method="lm", xtol=1e-14, ftol=1e-14)
    best = float(problem.cost(u_best[None, :])[0])
    return 2.0 * float(fit.cost) - best


def test_profile_interval_ends_are_where_the_constrained_minimum_rises_by_3_84(
    make_measurement: MakeMeasurement,
) -> None:
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=11, sigma=0.01)
    result = identify(m, mass=9600, stiffness=1.2e6, fixed={"beta2": 4.0})
    problem = Problem(m, mass=9600, stiffness=1.2e6, options=FitOptions(fixed={"beta2": 4.0}))
    u = problem.to_internal(result.values())
    for i, name in enumerate(problem.free):
        for end in result.parameters[name].ci95:
            assert end is not None
            rise = constrained_rise(problem, u, i, math.log(end))
            assert abs(rise - 3.841) < 0.1, (name, end, rise)


def test_wald_and_profile_agree_where_the_likelihood_is_nearly_quadratic(
    make_measurement: MakeMeasurement,
) -> None:
    m = make_measurement(noise=0.001, phase_noise_deg=0.05, seed=3, sigma=0.001)
    prof = identify(m, mass=9600, stiffness=1.2e6, fixed={"beta2": 4.0})
    wald = identify(m, mass=9600, stiffness=1.2e6, fixed={"beta2": 4.0}, intervals="wald")
    for name in DIMENSIONLESS_NAMES:
        if name == "beta2":
            continue
        (plo, phi), (wlo, whi) = prof.parameters[name].ci95, wald.parameters[name].ci95
        assert None not in (plo, phi, wlo, whi)
        assert abs(math.log(plo / wlo)) < 0.02 and abs(math.log(phi / whi)) < 0.02, name


def test_open_interval_when_the_data_do_not_bound_a_parameter(
    make_measurement: MakeMeasurement,
) -> None:
    # magnitude only, a narrow band around resonance: the damping split is not determined
    f = np.geomspace(0.8, 1.6, 40)
    m = make_measurement(noise=0.01, complex_data=False, seed=1, frequency_hz=f)
    result = identify(m, mass=9600, stiffness=1.2e6)
    open_params = [n for n, p in result.parameters.items() if None in p.ci95]
    assert open_params
    for n in open_params:
        assert not result.parameters[n].identifiable
        # named in a warning of its own, or covered by the band's structural warning
        assert any(
            w.startswith(n) or "none of the five" in w or f"so {n} is not determined" in w
            for w in result.warnings
        )
    assert result.correlation["names"] == list(DIMENSIONLESS_NAMES)
    matrix = np.array(result.correlation["matrix"])
    np.testing.assert_allclose(matrix, matrix.T, atol=1e-12)


def test_an_end_that_another_parameters_bound_sets_is_open_and_named(
    make_measurement: MakeMeasurement,
) -> None:
    # alpha's lower bound just below the estimate: xi1's profile pushes alpha onto it
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=1, sigma=0.01)
    tight = identify(m, mass=9600, stiffness=1.2e6, bounds={"alpha": [0.5, 20.0]})
    wide = identify(m, mass=9600, stiffness=1.2e6, bounds={"alpha": [0.05, 20.0]})
    xi1 = tight.parameters["xi1"]
    low, high = xi1.ci95_within_bounds
    assert low is not None and high is not None
    assert xi1.ci95 == (None, high) and not xi1.identifiable
    assert any(
        w.startswith(
            f"the lower end of xi1's 95% interval ({low:.3g}) is set by the bounds "
            "alpha in [0.5, 20], not by the data"
        )
        for w in tight.warnings
    )
    # what the warning claims: with alpha's bound ten times wider the end moves out, by
    # more than a quarter of its distance from the estimate (log scale)
    free_low = wide.parameters["xi1"].ci95[0]
    assert free_low is not None
    assert math.log(xi1.value / free_low) > 1.25 * math.log(xi1.value / low)
    # beta1's profile meets alpha's bound too, but its twin (alpha near 3.2) reaches the
    # end the data set, and both twins report that end (fitting/twin_intervals.py)
    np.testing.assert_allclose(
        tight.parameters["beta1"].ci95, wide.parameters["beta1"].ci95, rtol=1e-6
    )
    # and where the data set every end, the two intervals are the same
    for name, p in wide.parameters.items():
        assert p.ci95 == p.ci95_within_bounds, name
    assert not any("is set by the bounds" in w for w in wide.warnings)
    assert tight.to_dict()["parameters"]["xi1"]["ci95_within_bounds"] == [low, high]


def test_no_bound_set_warning_where_the_band_leaves_the_structure_open(
    make_measurement: MakeMeasurement,
) -> None:
    # the band stops below the rubber spring's corner: every interval is opened for that
    # reason, and no warning blames another parameter's bound for an end it does not report
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=1, sigma=0.01)
    result = identify(
        m, mass=9600, stiffness=1.2e6, bounds={"alpha": [0.5, 20.0]}, band_hz=(0.1, 3.5)
    )
    assert any("corner frequency" in w for w in result.warnings)
    for name, p in result.parameters.items():
        assert p.ci95 == p.ci95_within_bounds == (None, None), name
    for warnings in [result.warnings] + [a.warnings for a in result.alternatives]:
        assert any("none of the five parameters is determined" in w for w in warnings)
        assert not any("is set by the bounds" in w for w in warnings)
        assert not any("is not determined by the data: its 95% interval" in w for w in warnings)


def test_an_end_next_to_its_own_bound_is_left_to_the_data(
    make_measurement: MakeMeasurement,
) -> None:
    # soft truth, magnitude only: xi1's lower end (about 0.0011) lies within a quarter of
    # its own bound (0.001), so it cannot move a quarter further out, whatever alpha's bound
    m = make_measurement(SOFT, noise=0.01, complex_data=False, seed=20_008)
    result = identify(m, mass=9600, stiffness=1.2e6)
    for est in [result.parameters] + [a.parameters for a in result.alternatives]:
        low = est["xi1"].ci95_within_bounds[0]
        if low is not None and math.log(est["xi1"].value / low) * 0.25 > math.log(low / 0.001):
            assert est["xi1"].ci95[0] == low


# --- the steps of the profile likelihood, one by one ---------------------------------------


def test_each_chain_starts_one_grid_step_out_along_the_valley(
    make_measurement: MakeMeasurement,
) -> None:
    from fitting.search import Budget
    from fitting.uncertainty import ProfileLikelihood, curvature

    problem, u, cost = beta2_fixed_optimum(make_measurement)
    curv = curvature(problem, u)
    profiles = ProfileLikelihood(problem, u, cost, curv, Budget(10_000, 10.0))
    assert len(profiles.chains) == 2 * problem.n_free
    for c, (i, side) in enumerate(profiles.chains):
        ((offset, warm, near, near_offset),) = profiles.next_jobs(c)
        assert offset == profiles.grids[c][0] > 0
        assert np.array_equal(near, u) and near_offset == 0.0
        # the warm start moves the others as the covariance says they follow coordinate i
        assert np.allclose(warm, u + profiles.direction(i) * side * offset)
        assert warm[i] == u[i] + side * offset


def test_a_profile_needs_a_positive_threshold(make_measurement: MakeMeasurement) -> None:
    from fitting.search import Budget
    from fitting.uncertainty import ProfileLikelihood, curvature

    problem, u, cost = beta2_fixed_optimum(make_measurement)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="threshold of a profile must be positive"):
            ProfileLikelihood(problem, u, cost, curvature(problem, u), Budget(10, 1.0),
                              threshold=bad)  # fmt: skip


def test_bracket_and_interpolation_find_the_threshold() -> None:
    from fitting.uncertainty import ProfileLikelihood

    profiles = ProfileLikelihood.__new__(ProfileLikelihood)
    profiles.threshold = 4.0
    point, nan = np.zeros(1), math.nan
    assert profiles.bracket([(0.0, 0.0, point, nan), (1.0, 1.0, point, nan)]) is None
    three = [(0.0, 0.0, point, 1.0), (1.0, 1.0, point, 1.0), (2.0, 9.0, point, 1.0)]
    assert profiles.bracket(three) == 2
    # the signed root of a quadratic rise is linear in the offset: exact, with its slopes
    # (1 here) or without
    assert abs(profiles.crossing((1.0, 1.0, point, 1.0), (3.0, 9.0, point, 1.0)) - 2.0) < 1e-9
    assert profiles.crossing((1.0, 1.0, point, nan), (3.0, 9.0, point, nan)) == 2.0


def test_traced_profiles_end_close_to_the_threshold_and_match_profile_intervals(
    make_measurement: MakeMeasurement,
) -> None:
    from fitting.profile_crossing import crossings, settled
    from fitting.search import Budget
    from fitting.uncertainty import CHI2_95, ProfileLikelihood, curvature, profile_intervals

    problem, u, cost = beta2_fixed_optimum(make_measurement)
    curv = curvature(problem, u)
    profiles = ProfileLikelihood(problem, u, cost, curv, Budget(100_000, 10.0))
    profiles.trace_all()
    assert not any(profiles.alive)
    for c in range(len(profiles.chains)):
        j = profiles.bracket(profiles.trace[c])
        assert j is not None
        (o0, inner, _, m0), (o1, outer, _, m1) = profiles.trace[c][j - 1], profiles.trace[c][j]
        assert inner < CHI2_95 <= outer
        # within 0.25 of the threshold, or settled by the points' slopes
        near = min(abs(inner - CHI2_95), outer - CHI2_95) <= 0.25
        assert near or settled(*crossings(o0, inner, m0, o1, outer, m1, CHI2_95))
        # each slope is that of the signed root there: positive, near the chord's
        assert m0 is not None and m1 is not None
        secant = (math.sqrt(outer) - math.sqrt(inner)) / (o1 - o0)
        assert 0.5 * secant < m0 < 2.0 * secant and 0.5 * secant < m1 < 2.0 * secant
    outcome = profiles.outcome()
    again = profile_intervals(problem, u, cost, curv, Budget(100_000, 10.0))
    assert outcome.intervals == again.intervals
    assert outcome.better_point is None


class _Forgetful(dict[tuple[int, float], float]):
    """A record of where fits were started from that keeps nothing."""

    def __setitem__(self, key: tuple[int, float], value: float) -> None:
        pass


def _traced(
    problem: Problem, u: np.ndarray, cost: float, variant: str
) -> tuple[object, int, list[list[tuple[float, float]]]]:
    """Intervals, evaluations and trace of the profiles: as built (``kept``), with every
    refit made (``every``), or with every refit taken for a repeat (``all repeat``)."""
    from fitting.search import Budget
    from fitting.uncertainty import ProfileLikelihood, curvature

    budget = Budget(10**7, 60.0)
    profiles = ProfileLikelihood(problem, u, cost, curvature(problem, u), budget)
    if variant == "every":
        profiles.started_from = _Forgetful()
    elif variant == "all repeat":
        solve = profiles.solve

        def every_one_a_repeat(jobs: list) -> tuple:  # type: ignore[type-arg]
            U, c, repeatable, slopes = solve(jobs)
            return U, c, np.ones_like(repeatable), slopes

        profiles.solve = every_one_a_repeat  # type: ignore[method-assign]
    profiles.trace_all()
    trace = [[(p[0], p[1]) for p in t] for t in profiles.trace]
    return profiles.outcome().intervals, budget.nfev, trace


def test_a_refit_that_would_repeat_a_fit_is_left_out_and_changes_no_end(
    make_measurement: MakeMeasurement,
) -> None:
    """The outer point of a bracket is fitted again from the inner one, unless its own fit
    was started there: every start is deterministic, so that fit would only be repeated."""
    problem, u, cost = beta2_fixed_optimum(make_measurement)
    kept, nfev, trace = _traced(problem, u, cost, "kept")
    every, nfev_every, trace_every = _traced(problem, u, cost, "every")
    assert kept == every and trace == trace_every
    assert nfev < nfev_every


def test_a_refit_is_made_where_the_near_start_could_still_go_lower() -> None:
    """The exception: where the near start's fit was the higher one and stopped short (a
    slow re-run could still lower it), the refit is no repeat and is made. At this
    measurement taking every refit for a repeat changes the trace."""
    from fitting import Measurement
    from fitting.search import Budget, global_search
    from model import SuspensionParameters, transmissibility

    f = np.geomspace(0.1, 10.0, 200)
    rng = np.random.default_rng(1)
    magnitude = np.abs(transmissibility(SuspensionParameters(), f))
    m = Measurement.from_arrays(
        f, magnitude=magnitude * np.exp(rng.normal(0.0, 0.01, f.size)), sigma=0.01
    )
    problem = Problem(m, mass=9600, stiffness=1.2e6, options=FitOptions())
    found = global_search(problem, n_starts=128, seed=0, budget=Budget(10**7, 60.0))
    u, cost = found.U[0], float(found.cost[0])
    kept, _, trace = _traced(problem, u, cost, "kept")
    every, _, trace_every = _traced(problem, u, cost, "every")
    _, _, trace_all_repeat = _traced(problem, u, cost, "all repeat")
    assert kept == every and trace == trace_every
    assert trace_all_repeat != trace_every


def _ends(problem: Problem, u: np.ndarray, cost: float, **kw: object) -> list[float]:
    """Every finite interval end (log values) of the profiles at ``u``."""
    from fitting.search import Budget
    from fitting.uncertainty import ProfileLikelihood, curvature

    profiles = ProfileLikelihood(problem, u, cost, curvature(problem, u), Budget(10**7, 60.0),
                                 **kw)  # type: ignore[arg-type]  # fmt: skip
    profiles.trace_all()
    return [math.log(e) for iv in profiles.outcome().intervals for e in iv if e is not None]


def test_ends_interpolated_with_the_slopes_are_closer_to_the_exact_ones_than_the_chord(
    make_measurement: MakeMeasurement, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fitting.uncertainty as uncertainty

    problem, u, cost = beta2_fixed_optimum(make_measurement)
    ends = np.array(_ends(problem, u, cost))
    # the chord only, as before the slopes: no slope is ever known
    monkeypatch.setattr(uncertainty.ProfileLikelihood, "fill_slopes", lambda self, chains: None)
    chord = np.array(_ends(problem, u, cost))
    # the reference: the chord, every bracket narrowed to 0.02 of the threshold
    monkeypatch.setattr(uncertainty, "_END_TOL", 0.02)
    exact = np.array(_ends(problem, u, cost, max_refine=12))
    assert ends.size == exact.size == chord.size == 8
    err, err_chord = np.abs(ends - exact), np.abs(chord - exact)
    # (here by a factor of 12 at the worst end)
    assert err.max() < 0.25 * err_chord.max()
    assert err.sum() < 0.25 * err_chord.sum()


def test_the_slope_at_the_optimum_is_one_over_the_standard_error_off_the_bounds(
    make_measurement: MakeMeasurement,
) -> None:
    from fitting.search import Budget
    from fitting.uncertainty import ProfileLikelihood, curvature

    problem, u, cost = beta2_fixed_optimum(make_measurement)
    curv = curvature(problem, u)
    profiles = ProfileLikelihood(problem, u, cost, curv, Budget(10, 1.0))
    for c, (i, _) in enumerate(profiles.chains):
        assert profiles.trace[c][0][3] == pytest.approx(1.0 / curv.se_internal[i])
    # with a coordinate on its bound the profile holds it there: the slope is not known
    on = u.copy()
    on[1] = problem.lower[1]
    profiles = ProfileLikelihood(problem, on, cost, curvature(problem, on), Budget(10, 1.0))
    assert all(math.isnan(t[0][3]) for t in profiles.trace)  # type: ignore[arg-type]


def test_a_settled_end_waits_for_the_refit_of_its_outer_point() -> None:
    from fitting.uncertainty import ProfileLikelihood

    profiles = ProfileLikelihood.__new__(ProfileLikelihood)
    profiles.threshold, profiles.max_refine, profiles.settle = 4.0, 4, True
    point = np.zeros(1)
    # a straight signed root (s = o): the slopes settle the end at 2 at once
    profiles.trace = [[(0.0, 0.0, point, 1.0), (1.0, 1.0, point, 1.0), (3.0, 9.0, point, 1.0)]]
    profiles.refinements, profiles.checked, profiles.started_from = [0], [None], {}
    # first the outer point once more from the inner one, and no narrowing fit
    assert [job[0] for job in profiles.next_jobs(0)] == [3.0]
    assert profiles.refinements == [0]
    assert profiles.next_jobs(0) == []
    # not settled (the bins): the narrowing fit at the crossing too
    profiles.settle, profiles.checked = False, [None]
    assert [job[0] for job in profiles.next_jobs(0)] == [pytest.approx(2.0), 3.0]

"""Identification: recovery, twins, options, refusals, budgets, determinism."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from fitting import (
    FitOptions,
    FitResult,
    IdentificationError,
    NotIdentifiableError,
    identify,
    read_measurement,
)
from fitting.appraisal import Appraisal, Profiled
from fitting.identification import _appraise, _Candidate, _lmfit_polish, _ranked
from fitting.problem import Problem
from fitting.search import Budget
from fitting.solutions import plausibility
from fitting.uncertainty import curvature
from model import ParameterError, SuspensionParameters, twin
from tests.fitting.conftest import SOFT, MakeMeasurement

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "measurement.csv"

NOMINAL = SuspensionParameters()
NAMES = ("alpha", "beta1", "beta2", "xi1", "xi2")


def close_to(values: dict[str, float], truth: SuspensionParameters, rel: float) -> bool:
    return all(abs(values[n] / getattr(truth, n) - 1) <= rel for n in NAMES)


@pytest.mark.parametrize("complex_data", [True, False])
def test_noise_free_data_recover_both_twins_exactly(
    make_measurement: MakeMeasurement, complex_data: bool
) -> None:
    result = identify(make_measurement(complex_data=complex_data), mass=9600, stiffness=1.2e6)
    other = twin(NOMINAL)
    assert other is not None
    sols = result.solutions()
    assert len(sols) == 2
    assert close_to(sols[0], NOMINAL, 1e-6)  # the plausible one is ranked first
    assert close_to(sols[1], other, 1e-6)
    assert "twin" in result.alternatives[0].reason
    assert any("fit the data equally well" in w for w in result.warnings)
    assert result.converged


@pytest.mark.parametrize("complex_data", [True, False])
def test_noisy_truth_lies_within_the_reported_intervals(
    make_measurement: MakeMeasurement, complex_data: bool
) -> None:
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, complex_data=complex_data, seed=4)
    result = identify(m, mass=9600, stiffness=1.2e6)
    for name in NAMES:
        est = result.parameters[name]
        lo, hi = est.ci95
        truth = getattr(NOMINAL, name)
        assert (lo is None or lo <= truth) and (hi is None or truth <= hi), (name, est)
        assert est.stderr is not None and est.stderr > 0


def test_result_json_follows_the_contract(make_measurement: MakeMeasurement) -> None:
    result = identify(make_measurement(noise=0.01, seed=1), mass=9600, stiffness=1.2e6)
    d = result.to_dict()
    text = json.dumps(d, allow_nan=False)  # strict JSON
    assert "NaN" not in text and "Infinity" not in text
    assert set(d["parameters"]) == set(NAMES)
    for p in d["parameters"].values():
        assert set(p) >= {"value", "stderr", "ci95", "fixed", "identifiable"}
    assert set(d["statistics"]) >= {
        "n_points",
        "n_free",
        "rmse_db",
        "r_squared",
        "chi2",
        "chi2_reduced",
        "aic",
        "bic",
    }
    assert set(d["derived"]) == {
        "equivalent_stiffness",
        "natural_frequency_hz",
        "resonance_frequency_hz",
        "peak_transmissibility",
        "isolation_frequency_hz",
    }
    assert set(d["dimensional"]) == {"k", "k_aux", "k1", "k2", "c1", "c2"}
    assert d["correlation"]["names"] == list(NAMES)
    assert len(d["residuals"]["log_magnitude"]) == 200
    assert set(d["provenance"]) >= {"version", "input_sha256", "options", "seed"}
    alt = d["alternatives"][0]
    assert set(alt) >= {"parameters", "statistics", "reason"}


def test_fixing_beta2_resolves_the_twins(make_measurement: MakeMeasurement) -> None:
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, fixed={"beta2": 4})
    assert result.alternatives == []
    b2 = result.parameters["beta2"]
    assert b2.fixed and b2.value == 4 and b2.stderr is None
    assert any("beta2 is fixed" in w for w in result.warnings)
    assert result.statistics["n_free"] == 4


def test_bounds_that_exclude_the_twin_say_so(make_measurement: MakeMeasurement) -> None:
    result = identify(
        make_measurement(noise=0.005), mass=9600, stiffness=1.2e6, bounds={"alpha": [0.05, 2.0]}
    )
    assert result.alternatives == []
    assert any("outside the bounds" in w for w in result.warnings)
    assert result.parameters["alpha"].value < 2.0


def test_a_prior_on_beta2_penalises_the_twin(make_measurement: MakeMeasurement) -> None:
    result = identify(
        make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, priors={"beta2": [4.0, 0.2]}
    )
    assert result.alternatives == []
    assert any("priors raise its chi-square" in w for w in result.warnings)
    assert result.parameters["beta2"].value == pytest.approx(4.0, rel=0.1)


def test_estimating_stiffness_with_all_five_free_is_refused(
    make_measurement: MakeMeasurement,
) -> None:
    with pytest.raises(NotIdentifiableError, match="five free numbers"):
        identify(make_measurement(), mass=9600, stiffness=1.2e6, estimate_stiffness=True)


@pytest.mark.parametrize(
    "extra", [{"fixed": {"beta1": 0.1}}, {"priors": {"stiffness": [1.2e6, 1e4]}}]
)
def test_stiffness_is_estimated_when_the_missing_combination_is_pinned(
    make_measurement: MakeMeasurement, extra: dict[str, dict[str, object]]
) -> None:
    result = identify(
        make_measurement(), mass=9600, stiffness=1.0e6, estimate_stiffness=True, **extra
    )
    assert result.parameters["stiffness"].value == pytest.approx(1.2e6, rel=1e-4)
    assert result.parameters["alpha"].value == pytest.approx(0.6, rel=1e-3)


def test_same_input_gives_the_same_output(make_measurement: MakeMeasurement) -> None:
    m = make_measurement(noise=0.01, seed=9)
    a = identify(m, mass=9600, stiffness=1.2e6).to_dict()
    b = identify(m, mass=9600, stiffness=1.2e6).to_dict()
    for d in (a, b):
        d.pop("elapsed_s")
    assert a == b


def test_a_tiny_budget_gives_a_result_marked_not_converged(
    make_measurement: MakeMeasurement,
) -> None:
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, max_nfev=50)
    assert not result.converged
    assert "not converged" in result.message and "budget" in result.message
    assert result.nfev < 2000  # it stopped, it did not run on


def test_the_time_budget_is_respected(make_measurement: MakeMeasurement) -> None:
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, time_budget_s=1e-3)
    assert not result.converged
    assert "time budget" in result.message


class _SteppedClock:
    """``time.perf_counter`` standing still until its ``jump_at``-th reading, from which
    on it reads ``jump`` seconds later: the deadline passes at that one moment."""

    def __init__(self, jump_at: float, jump: float) -> None:
        self.jump_at, self.jump, self.readings = jump_at, jump, 0

    def __call__(self) -> float:
        self.readings += 1
        return 1000.0 + (self.jump if self.readings >= self.jump_at else 0.0)


@pytest.mark.parametrize("intervals", ["wald", "profile"])
def test_a_fit_that_overruns_its_time_budget_says_so(
    make_measurement: MakeMeasurement, monkeypatch: pytest.MonkeyPatch, intervals: str
) -> None:
    """However short the run past the deadline, and whenever it passes: a result that
    reports more time than its budget says it ran out, one that reports less converged.

    The clock is the test's: it stands still, then jumps past the deadline at one of
    its readings, in turn each one an identification makes (a spread of them and the
    last ones with profile intervals).
    """
    m = make_measurement(noise=0.01)
    budget_s = 0.5

    def run(clock: _SteppedClock) -> FitResult:
        monkeypatch.setattr(time, "perf_counter", clock)
        try:  # (no diagnosis: its own fits' readings would only make the test longer)
            return identify(m, mass=9600, stiffness=1.2e6, time_budget_s=budget_s,
                            intervals=intervals, diagnose=False)  # fmt: skip
        finally:
            monkeypatch.undo()

    still = _SteppedClock(math.inf, 0.0)
    assert run(still).converged
    # every reading of a Wald identification; of a profile's, a spread and the last ones
    n = still.readings
    jumps = range(1, n + 2) if intervals == "wald" else sorted(
        {int(k) for k in np.linspace(1, n, 30)} | set(range(max(n - 10, 1), n + 2))
    )  # fmt: skip
    overran = []
    for jump_at in jumps:
        result = run(_SteppedClock(jump_at, 2.0 * budget_s))
        overran.append(result.elapsed_s > budget_s)
        if overran[-1]:
            assert not result.converged, jump_at
            assert "time budget" in result.message, jump_at
        else:
            assert result.converged, jump_at
    assert any(overran) and not all(overran)  # the deadline passed within and after the run


def test_a_bound_on_the_degenerate_beta1_of_minus_one_is_fitted(
    make_measurement: MakeMeasurement,
) -> None:
    """At beta1 = -1 the series spring vanishes (1/c is infinite): a rejected step, no crash."""
    result = identify(make_measurement(), mass=9600, stiffness=1.2e6, bounds={"beta1": (-1.0, 5.0)})
    assert result.converged
    assert any(close_to(s, NOMINAL, 1e-6) for s in result.solutions())


def test_a_solution_on_a_bound_says_so(make_measurement: MakeMeasurement) -> None:
    result = identify(
        make_measurement(noise=0.01, seed=4),
        mass=9600,
        stiffness=1.2e6,
        bounds={"beta1": (0.15, 5.0)},  # the truth, 0.1, lies below
    )
    assert result.parameters["beta1"].value == pytest.approx(0.15, rel=1e-9)
    assert any(w.startswith("beta1 sits on its bound (0.15)") for w in result.warnings)
    free = identify(make_measurement(noise=0.01, seed=4), mass=9600, stiffness=1.2e6)
    assert not any("sits on its bound" in w for w in free.warnings)


def test_band_limits_the_points(make_measurement: MakeMeasurement) -> None:
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, band_hz=(0.5, 5.0))
    assert result.statistics["n_points"] == int(
        np.sum((FREQ_ := np.geomspace(0.1, 10, 200)) >= 0.5) - np.sum(FREQ_ > 5.0)
    )


def test_bad_options_and_inputs_are_refused(make_measurement: MakeMeasurement) -> None:
    m = make_measurement()
    with pytest.raises(ParameterError, match="mass"):
        identify(m, mass=-1, stiffness=1.2e6)
    with pytest.raises(IdentificationError, match="gamma"):
        identify(m, mass=9600, stiffness=1.2e6, fixed={"gamma": 1.0})
    with pytest.raises(IdentificationError, match=r"bounds\.alpha"):
        identify(m, mass=9600, stiffness=1.2e6, bounds={"alpha": [2.0, 1.0]})
    with pytest.raises(IdentificationError, match="not an option"):
        identify(m, mass=9600, stiffness=1.2e6, colour="red")
    with pytest.raises(Exception, match="at least 10"):
        identify(m, mass=9600, stiffness=1.2e6, band_hz=(1.0, 1.05))


@pytest.mark.parametrize(
    ("mass", "stiffness"),
    [(9600, 1.2e18), (1e9, 1.2), (1e300, 1.2e6), (9600, 1e-300)],
    ids=["resonance far above", "resonance far below", "absurd mass", "absurd stiffness"],
)
def test_a_band_far_from_resonance_is_called_a_unit_error(
    make_measurement: MakeMeasurement, mass: float, stiffness: float
) -> None:
    m = make_measurement(noise=0.01)
    with pytest.raises(ParameterError, match="Check the units") as info:
        identify(m, mass=mass, stiffness=stiffness, intervals="wald")
    assert info.value.field == "stiffness"
    assert "natural frequency" in str(info.value)


def test_merged_elements_are_reported_as_not_identifiable(
    make_measurement: MakeMeasurement,
) -> None:
    c = 1.1
    a0 = c * 1.6 - 1
    merged = NOMINAL.with_values(beta2=c * a0, xi2=c * c * NOMINAL.xi1)
    result = identify(make_measurement(merged, noise=0.005, seed=2), mass=9600, stiffness=1.2e6)
    # two equal elements in series act as one: only beta1 and one element are determined
    for name in ("alpha", "beta2", "xi1", "xi2"):
        assert not result.parameters[name].identifiable, name
        assert any(name in w and "not" in w for w in result.warnings), name
    assert result.parameters["beta1"].identifiable


def test_a_second_resonance_is_flagged_as_model_misfit(make_measurement: MakeMeasurement) -> None:
    m = make_measurement(noise=0.002, seed=3)
    f = m.frequency_hz
    bump = 1 + 0.3 / (1 + ((f - 6.0) / 0.3) ** 2)  # something the model cannot produce
    from fitting import Measurement

    bad = Measurement.from_arrays(f, magnitude=m.magnitude * bump, phase_rad=m.phase_rad)
    result = identify(bad, mass=9600, stiffness=1.2e6)
    assert any("residuals are structured" in w for w in result.warnings)


def test_understated_noise_is_flagged(make_measurement: MakeMeasurement) -> None:
    m = make_measurement(noise=0.02, phase_noise_deg=1.0, seed=5, sigma=0.002)
    result = identify(m, mass=9600, stiffness=1.2e6, intervals="wald")
    assert any("reduced chi-square" in w for w in result.warnings)
    assert not result.statistics["noise_estimated"]


def test_robust_loss_resists_outliers(make_measurement: MakeMeasurement) -> None:
    from fitting import Measurement

    m = make_measurement(noise=0.005, phase_noise_deg=0.3, seed=6)
    # glitches spoil magnitude and phase together (with the phase clean, the fit would
    # lean on it and down-weight the spoiled magnitude by its estimated noise alone)
    mag, phase = m.magnitude.copy(), m.phase_rad.copy()
    mag[[20, 80, 140]] *= 3.0
    phase[[20, 80, 140]] += 0.5
    spoiled = Measurement.from_arrays(m.frequency_hz, magnitude=mag, phase_rad=phase)
    plain = identify(spoiled, mass=9600, stiffness=1.2e6, intervals="wald", fixed={"beta2": 4})
    robust = identify(
        spoiled, mass=9600, stiffness=1.2e6, intervals="wald", fixed={"beta2": 4}, robust=True
    )

    def err(r: FitResult) -> float:
        return max(abs(np.log(r.parameters[n].value / getattr(NOMINAL, n))) for n in NAMES)

    assert err(robust) < err(plain)


def test_report_is_lmfits(make_measurement: MakeMeasurement) -> None:
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, intervals="wald")
    assert "[[Fit Statistics]]" in result.report


def test_structural_ambiguity_names_what_the_band_cannot_separate() -> None:
    from fitting.appraisal import structural_ambiguity

    f = np.geomspace(0.1, 10.0, 200)
    nominal = {**NOMINAL.dimensionless(), "stiffness": 1.2e6}
    assert structural_ambiguity(nominal, 9600.0, f) == []
    # a stiff, lightly damped rubber spring: its corner (48 Hz) is far above the band
    soft = {**nominal, "alpha": 0.3, "beta1": 0.05, "beta2": 8.0, "xi1": 0.1, "xi2": 0.15}
    [(names, text)] = structural_ambiguity(soft, 9600.0, f)
    assert set(names) == set(NAMES) and "above the measured band" in text
    c, a0 = 1.1, 1.1 * 1.6 - 1
    merged = {**nominal, "beta2": c * a0 * 1.2, "xi2": c * c * 0.2 * 0.9}
    groups = structural_ambiguity(merged, 9600.0, f)
    assert any(set(g) == {"alpha", "beta2", "xi1", "xi2"} for g, _ in groups)


def test_invisible_element_leaves_every_interval_open(make_measurement: MakeMeasurement) -> None:
    soft = NOMINAL.with_values(alpha=0.3, beta1=0.05, beta2=8.0, xi1=0.1, xi2=0.15)
    result = identify(
        make_measurement(soft, noise=0.01, phase_noise_deg=0.5, seed=3), mass=9600, stiffness=1.2e6
    )
    for name in NAMES:
        assert not result.parameters[name].identifiable
        assert result.parameters[name].ci95 == (None, None)
    assert any("corner frequency" in w for w in result.warnings)


def test_every_alternative_says_what_the_data_cannot_tell_about_it(
    make_measurement: MakeMeasurement,
) -> None:
    m = make_measurement(SOFT, noise=0.01, complex_data=False, seed=20_000)
    result = identify(m, mass=9600, stiffness=1.2e6)
    assert result.alternatives
    for alt in result.alternatives:
        for name, p in alt.parameters.items():
            if not p.identifiable:
                said = [w for w in alt.warnings if name in w or "none of the five" in w]
                assert said, (name, alt.warnings)
    twin = next(a for a in result.alternatives if a.reason.startswith("twin"))
    assert twin.warnings and twin.warnings != result.warnings
    assert result.to_dict()["alternatives"][0]["warnings"] == result.alternatives[0].warnings


def test_a_solution_moved_by_its_profile_is_reported_once() -> None:
    # with the robust loss the profile of the example finds a better point and moves the
    # solution there, next to another candidate: the result lists each solution once
    m = read_measurement(EXAMPLE)
    result = identify(m, mass=9600, stiffness=1.2e6, robust=True)
    sets = [np.log(list(v.values())) for v in result.solutions()]
    for i in range(len(sets)):
        for j in range(i):
            assert np.max(np.abs(sets[i] - sets[j])) > 0.02
    assert result.message.count("moved there") <= 1


class _LapsingBudget(Budget):
    """A budget whose time runs out after ``checks`` looks at the clock (as a dense fit's
    does in the middle of its final fit)."""

    def __init__(self, checks: int, max_nfev: int = 10**6) -> None:
        super().__init__(max_nfev=max_nfev, time_budget_s=3600.0)
        self.checks = checks

    def out_of_time(self, now: float | None = None) -> bool:
        self.checks -= 1
        if self.checks < 0:
            self.exhausted = f"the time budget ({self.time_budget_s:g} s) ran out"
            return True
        return super().out_of_time(now)


def _final_fit_problem(make_measurement: MakeMeasurement) -> tuple[Problem, np.ndarray]:
    problem = Problem(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6,
                      options=FitOptions())  # fmt: skip
    return problem, problem.to_internal(SuspensionParameters(alpha=1.0, beta1=0.2).dimensionless())


def _cost(problem: Problem, u: np.ndarray) -> float:
    return float(problem.cost(u[None, :])[0])


@pytest.mark.parametrize("checks", [3, 4, 5, 9])
@pytest.mark.parametrize("max_nfev", [4, 10**6])
def test_the_final_fit_stops_when_the_time_budget_runs_out(
    make_measurement: MakeMeasurement, checks: int, max_nfev: int
) -> None:
    # it ran 10.7 s past a spent 10 s budget at 100 000 points before it was stopped
    problem, start = _final_fit_problem(make_measurement)
    budget = _LapsingBudget(checks, max_nfev)
    u, ok, message = _lmfit_polish(problem, start, False, budget)
    assert not ok
    assert message in ("the time budget (3600 s) ran out during the final fit",
                       "Fit aborted: number of function evaluations > 4")  # fmt: skip
    assert budget.nfev <= min(checks, max_nfev + 1)  # not one evaluation past the clock
    assert _cost(problem, u) <= _cost(problem, start)  # the best point it saw


@pytest.mark.parametrize("robust", [False, True])
def test_the_final_fit_within_few_evaluations_returns_its_best_point(
    make_measurement: MakeMeasurement, robust: bool
) -> None:
    problem, start = _final_fit_problem(make_measurement)
    u, ok, message = _lmfit_polish(problem, start, robust, Budget(max_nfev=6, time_budget_s=60))
    assert not ok and "function evaluations" in message
    if not robust:
        assert _cost(problem, u) <= _cost(problem, start)


def test_the_final_fit_is_not_started_once_the_time_budget_is_spent(
    make_measurement: MakeMeasurement,
) -> None:
    problem, start = _final_fit_problem(make_measurement)
    spent = _LapsingBudget(checks=0)
    u, ok, message = _lmfit_polish(problem, start, False, spent)
    assert (ok, message) == (False, "the time budget (3600 s) ran out before the final fit")
    assert spent.nfev == 0 and np.array_equal(u, start)


def test_a_robust_fit_whose_final_fit_is_cut_short_is_not_converged(
    make_measurement: MakeMeasurement, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the search minimises least squares: its convergence says nothing of the robust loss
    import fitting.identification as identification

    monkeypatch.setattr(identification, "_FINAL_FIT_NFEV", 3)
    result = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, robust=True,
                      intervals="wald")  # fmt: skip
    assert not result.converged
    assert "the final fit did not converge: it stopped at its cap of 3 evaluations" in (
        result.message
    )
    # its own cap, which no option raises: raising the budget is not the advice
    assert "raising it would not help" in result.message
    assert "raise time_budget_s" not in result.message
    warned = [w for w in result.warnings if "did not converge" in w]
    assert warned and "raise time_budget_s" not in warned[0]
    spent = identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, robust=True,
                     intervals="wald", max_nfev=400)  # fmt: skip
    assert not spent.converged and "raise time_budget_s or max_nfev" in spent.message
    monkeypatch.setattr(identification, "_FINAL_FIT_NFEV", 1000)
    assert identify(make_measurement(noise=0.01), mass=9600, stiffness=1.2e6, robust=True,
                    intervals="wald").converged  # fmt: skip


#: Random truths of the benchmark (its seeds 50 044 and 50 075) where a profile moves a
#: candidate onto a lower point: before, its delta_chi2 was that of where it started.
MOVED = [
    (
        SuspensionParameters(
            alpha=1.260424068480915, beta1=0.05443501203335954, beta2=1.5183027626416152,
            xi1=0.09538390031221215, xi2=0.11660600874121753,
        ),
        False,
        50_044,
    ),
    (
        SuspensionParameters(
            alpha=0.8516837406059172, beta1=0.11492674420876281, beta2=19.720853400818424,
            xi1=0.5006120953680844, xi2=0.11381276718817748,
        ),
        True,
        50_075,
    ),
]  # fmt: skip


@pytest.mark.parametrize(("truth", "complex_data", "seed"), MOVED)
def test_each_solution_is_ranked_and_reported_by_where_its_profile_left_it(
    make_measurement: MakeMeasurement, truth: SuspensionParameters, complex_data: bool, seed: int
) -> None:
    # with the noise given, chi2 is the cost: delta_chi2 is each one's chi2 above the lowest
    m = make_measurement(
        truth, noise=0.01, phase_noise_deg=0.5, complex_data=complex_data, seed=seed, sigma=0.01
    )
    r = identify(m, mass=9600, stiffness=1.2e6)
    assert "moved there" in r.message and r.alternatives
    lowest = min([r.statistics["chi2"]] + [a.statistics["chi2"] for a in r.alternatives])
    top_plausibility = plausibility({n: e.value for n, e in r.parameters.items()})
    for a in r.alternatives:
        assert a.statistics["delta_chi2"] == pytest.approx(a.statistics["chi2"] - lowest, abs=1e-6)
        # as plausible as the reported one: not a better fit than it
        if a.plausibility == top_plausibility:
            assert a.statistics["chi2"] >= r.statistics["chi2"] - 1e-6


def _nominal_with(problem: Problem, xi1: float) -> np.ndarray:
    """The nominal point with another xi1 (as plausible): internal coordinates."""
    return problem.to_internal({"alpha": 0.6, "beta1": 0.1, "beta2": 4.0, "xi1": xi1, "xi2": 0.3})


def _left_at(problem: Problem, u: np.ndarray, cost: float) -> Profiled:
    """A profile that left its candidate at ``u`` with chi-square ``cost`` (intervals open)."""
    return Profiled(u, cost, curvature(problem, u), [(None, None)] * 5, [((), ())] * 5)


def test_candidates_are_kept_and_ranked_by_the_chi2_their_profiles_end_at(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(), mass=9600, stiffness=1.2e6, options=FitOptions())
    us = [_nominal_with(problem, xi1) for xi1 in (0.2, 0.25, 0.3)]  # ranked by chi-square
    # (candidate's chi-square, where its profile left it)
    costs = [(200.0, 195.0), (199.5, 199.5), (196.0, 196.0)]
    profiled = [
        (_Candidate(u, before, "local minimum"), _left_at(problem, u, after))
        for u, (before, after) in zip(us, costs, strict=True)
    ]
    kept, _ = _ranked(problem, profiled)
    # the first moved 5 lower: the second is now 4.5 above it, rejected at the 95 % level
    assert [p.cost for _, p in kept] == [195.0, 196.0]


def test_a_cost_that_is_not_a_number_rejects_no_candidate(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(), mass=9600, stiffness=1.2e6, options=FitOptions())
    u = _nominal_with(problem, 0.2)
    profiled = [
        (_Candidate(u, cost, "local minimum"), _left_at(problem, u, cost))
        for cost in (math.nan, 200.0, 210.0)
    ]
    # the lowest finite one sets the threshold: 210 is rejected, nothing else
    kept, _ = _ranked(problem, profiled)
    assert len(kept) == 2 and 200.0 in [p.cost for _, p in kept]


def test_a_candidate_rejected_after_a_move_is_said_not_to_be_reported(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(), mass=9600, stiffness=1.2e6, options=FitOptions())
    us = [_nominal_with(problem, xi1) for xi1 in (0.2, 0.25)]
    ends = {id(u): cost for u, cost in zip(us, (195.0, 199.5), strict=True)}
    appraisal = Appraisal(problem, FitOptions(intervals="wald"), Budget(10_000, 10.0))

    def moved(u: np.ndarray, cost: float) -> Profiled:
        # the first candidate's profile moved it 5 lower; the second stays
        return _left_at(problem, u, ends[id(u)])

    appraisal.profile = moved  # type: ignore[method-assign]
    solutions = _appraise(appraisal, [_Candidate(us[0], 200.0, "local minimum"),
                                      _Candidate(us[1], 199.5, "twin")])  # fmt: skip
    assert [a.cost for a in solutions] == [195.0]
    assert any("a twin is not reported" in text and "4.50 above" in text
               for text in appraisal.messages)  # fmt: skip

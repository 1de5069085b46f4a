"""Load cases of one air spring identified together into its six constants."""

from __future__ import annotations

import contextlib
import json

import numpy as np
import pytest

from fitting import Measurement
from fitting.load_cases import LoadCase, identify_load_cases
from model import SuspensionParameters, transmissibility, twin
from model.errors import NotIdentifiableError, OptionError, ParameterError
from model.load_constants import (
    CONSTANT_NAMES,
    AirSpringConstants,
    constants_from_parameters,
    parameters_at_load,
)

F = np.geomspace(0.1, 10.0, 200)
TRUTH = constants_from_parameters(
    SuspensionParameters(mass=9600.0, stiffness=1.2e6), gauge_pressure_pa=4e5
)


def _case(
    mass: float, gauge_pa: float, *, noise: float = 0.0, seed: int = 0, label: str = ""
) -> LoadCase:
    rng = np.random.default_rng(seed)
    h = transmissibility(parameters_at_load(TRUTH, mass=mass, gauge_pressure_pa=gauge_pa), F)
    magnitude = np.abs(h) * np.exp(noise * rng.standard_normal(F.size))
    phase = np.angle(h) + (np.radians(0.5) if noise else 0.0) * rng.standard_normal(F.size)
    return LoadCase(Measurement.from_arrays(F, magnitude=magnitude, phase_rad=phase), mass,
                    gauge_pa, label)  # fmt: skip


def test_two_pressures_pin_every_constant_and_each_k_exactly_on_noise_free_data() -> None:
    result = identify_load_cases([_case(9600.0, 4e5), _case(6000.0, 2.5e5)])
    assert result.converged
    for name in CONSTANT_NAMES:
        assert result.constants[name].value == pytest.approx(getattr(TRUTH, name), rel=1e-6)
    # each case's k, which one measurement cannot give, and the truth rather than its twin
    laden = parameters_at_load(TRUTH, mass=9600.0, gauge_pressure_pa=4e5)
    assert result.cases[0]["stiffness"]["value"] == pytest.approx(1.2e6, rel=1e-6)
    its_twin = twin(laden)
    assert abs(result.cases[0]["parameters"]["beta2"]["value"] - laden.beta2) < 1e-5
    assert abs(its_twin.beta2 - laden.beta2) > 0.1  # the twin is elsewhere
    assert result.warnings == []


def test_the_stages_are_told_as_the_fit_reaches_them() -> None:
    cases = [_case(9600.0, 4e5, noise=0.01, seed=1), _case(6000.0, 2.5e5, noise=0.01, seed=2)]
    stages: list[dict[str, object]] = []
    result = identify_load_cases(cases, max_starts=64, progress=stages.append)
    n = result.statistics["n_free"]  # the values estimated: here the six constants
    assert n == 6
    assert stages[0] == {"stage": "search"}
    told = [s["intervals_done"] for s in stages[1:]]
    assert told == list(range(n + 1))  # before the first interval, then as each is done
    assert all(s["starts_done"] == 64 and s["intervals_total"] == n for s in stages[1:])
    wald: list[dict[str, object]] = []
    identify_load_cases(cases, max_starts=64, intervals="wald", progress=wald.append)
    assert [s.get("intervals_done") for s in wald] == [None, n]


def test_noisy_campaign_holds_the_truth_in_its_intervals() -> None:
    cases = [
        _case(9600.0, 4e5, noise=0.01, seed=1, label="laden"),
        _case(7800.0, 3.25e5, noise=0.01, seed=2, label="half"),
        _case(6000.0, 2.5e5, noise=0.01, seed=3, label="tare"),
    ]
    result = identify_load_cases(cases)
    for name in CONSTANT_NAMES:
        low, high = result.constants[name].ci95
        assert low is not None and high is not None
        assert low <= getattr(TRUTH, name) <= high, name
    assert result.statistics["noise_estimated"]
    assert result.statistics["noise_sd"] == pytest.approx(0.01, rel=0.2)
    assert [c["label"] for c in result.cases] == ["laden", "half", "tare"]
    assert result.effective_area_m2["value"] == pytest.approx(9600.0 * 9.80665 / 4e5)
    json.dumps(result.to_dict())  # JSON-ready
    assert isinstance(result.values(), AirSpringConstants)


def test_one_pressure_is_refused_saying_what_to_add() -> None:
    with pytest.raises(NotIdentifiableError, match="another gauge pressure"):
        identify_load_cases([_case(9600.0, 4e5)])
    with pytest.raises(NotIdentifiableError, match="one gauge pressure"):
        identify_load_cases([_case(9600.0, 4e5), _case(9600.0, 4e5, noise=0.01)])


def test_a_bad_load_names_the_case_and_field() -> None:
    with pytest.raises(ParameterError) as info:
        identify_load_cases([_case(9600.0, 4e5), LoadCase(_case(6000, 2.5e5).measurement, -1, 2e5)])
    assert info.value.field == "cases.1.mass"


def test_a_case_with_a_wrong_mass_is_named() -> None:
    cases = [
        _case(9600.0, 4e5, noise=0.01, seed=1, label="laden"),
        _case(6000.0, 2.5e5, noise=0.01, seed=2, label="tare"),
        _case(7800.0, 3.25e5, noise=0.01, seed=3, label="half"),
    ]
    wrong = LoadCase(cases[2].measurement, 7800.0 * 1.4, 3.25e5, "half")
    result = identify_load_cases([cases[0], cases[1], wrong])
    assert any("effective areas" in w for w in result.warnings)
    assert any(w.startswith("half") for w in result.warnings), result.warnings


def test_profile_ends_are_where_the_constrained_minimum_rises_by_3_84() -> None:
    from scipy.optimize import least_squares

    from fitting.load_case_problem import JointProblem

    cases = [_case(9600.0, 4e5, noise=0.01, seed=4), _case(6000.0, 2.5e5, noise=0.01, seed=5)]
    result = identify_load_cases(cases)
    # the rows in units of the noise the fit estimated, the magnitude's and the phase's apart
    noise = (result.statistics["noise_sd"], result.statistics["phase_noise_sd_rad"])
    joint = JointProblem(cases, 101325.0, weighting=True, noise=noise)
    theta = np.log([result.constants[n].value for n in CONSTANT_NAMES])
    best = float(np.sum(joint.residuals(theta) ** 2))
    scale = 1.0
    for i in (2, 4):  # area slope and rubber stiffness, the loosest and a tight one
        for end in result.constants[CONSTANT_NAMES[i]].ci95:
            assert end is not None
            others = [j for j in range(6) if j != i]

            def held(
                rest: np.ndarray, x: float = float(np.log(end)), i: int = i, o: list[int] = others
            ) -> np.ndarray:
                full = theta.copy()
                full[i], full[o] = x, rest
                return joint.residuals(full)

            fit = least_squares(held, theta[others], method="lm", xtol=1e-14, ftol=1e-14)
            rise = (2.0 * fit.cost - best) / scale
            assert abs(rise - 3.841) < 0.05, (CONSTANT_NAMES[i], end, rise)
    wald = identify_load_cases(cases, intervals="wald")
    assert wald.provenance["intervals"] == "wald"
    for name in CONSTANT_NAMES:  # nearly quadratic here: the two agree to a few per cent
        (pl, ph), (wl, wh) = result.constants[name].ci95, wald.constants[name].ci95
        assert abs(np.log(pl / wl)) < 0.05 and abs(np.log(ph / wh)) < 0.05, name


def test_bounds_that_are_not_an_interval_are_refused_naming_them() -> None:
    from model.errors import OptionError

    cases = [_case(9600.0, 4e5), _case(6000.0, 2.5e5)]
    for bounds in ({"area_slope_m": (1.0, 1.0)}, {"area_slope_m": (0.0, 1.0)}, {"nope": (1, 2)}):
        with pytest.raises(OptionError) as info:
            identify_load_cases(cases, bounds=bounds)
        assert info.value.field == f"bounds.{next(iter(bounds))}"


def test_absurd_inputs_are_refused_naming_them_not_a_traceback() -> None:
    from model.errors import IdentificationError, OptionError

    good = [_case(9600.0, 4e5), _case(6000.0, 2.5e5)]
    with pytest.raises(ParameterError, match=r"cases\.0\.mass"):
        identify_load_cases([LoadCase(good[0].measurement, 1e200, 4e5), good[1]])
    with pytest.raises(ParameterError, match="ambient_pressure_pa"):
        identify_load_cases(good, ambient_pressure_pa=-5e5)
    with pytest.raises(OptionError, match="max_starts"):
        identify_load_cases(good, max_starts=0)
    with pytest.raises(OptionError, match="intervals"):
        identify_load_cases(good, intervals="bogus")  # type: ignore[arg-type]
    with contextlib.suppress(IdentificationError):  # refused in words, or fitted: not a crash
        identify_load_cases(good, bounds={"rubber_stiffness_n_per_m": (1e-300, 1e300)})
    assert identify_load_cases(
        [LoadCase(good[0].measurement, np.float32(9600.0), 4e5), good[1]], intervals="wald"
    ).converged


def test_cases_with_and_without_weights_share_one_noise_level() -> None:
    noisy = [_case(9600.0, 4e5, noise=0.01, seed=7), _case(6000.0, 2.5e5, noise=0.01, seed=8)]
    m = noisy[0].measurement
    weighted = Measurement.from_arrays(
        m.frequency_hz, magnitude=m.magnitude, phase_rad=m.phase_rad, sigma=0.01
    )
    mixed = identify_load_cases([LoadCase(weighted, 9600.0, 4e5), noisy[1]], intervals="wald")
    plain = identify_load_cases(noisy, intervals="wald")
    assert mixed.statistics["noise_estimated"]
    assert mixed.statistics["noise_sd"] == pytest.approx(plain.statistics["noise_sd"], rel=1e-6)


def test_with_two_cases_a_wrong_mass_is_named() -> None:
    laden = _case(9600.0, 4e5, noise=0.01, seed=1, label="laden")
    tare = _case(6000.0, 2.5e5, noise=0.01, seed=2, label="tare")
    wrong = LoadCase(tare.measurement, 6000.0 * 1.4, 2.5e5, "tare")
    result = identify_load_cases([laden, wrong], intervals="wald")
    assert any("effective areas" in w for w in result.warnings), result.warnings


def test_a_spent_time_budget_says_what_was_left_undone() -> None:
    cases = [_case(9600.0, 4e5, noise=0.01, seed=1), _case(6000.0, 2.5e5, noise=0.01, seed=3)]
    full = identify_load_cases(cases, max_starts=64)
    assert full.converged and full.provenance["time_budget_s"] is None  # no limit
    short = identify_load_cases(cases, max_starts=64, time_budget_s=1e-3)
    assert not short.converged
    assert short.warnings[0].startswith("the time budget (0.001 s) ran out")
    assert "of the search's 8 best starts stopped before converging" in short.warnings[0]
    assert "were not profiled (open)" in short.warnings[0]
    assert short.message.startswith("not converged: the time budget")
    # the estimate is still there, its intervals open where they were not profiled
    assert short.constants["bag_stiffness_per_pa_m"].value > 0
    assert short.constants["bag_stiffness_per_pa_m"].ci95 == (None, None)


def test_a_result_that_reports_more_time_than_its_budget_says_it_ran_out() -> None:
    """Budgets around the fit's own time: the deadline is looked at when the time reported
    is taken, however little was left to do after the last interval."""
    cases = [_case(9600.0, 4e5, noise=0.01, seed=1), _case(6000.0, 2.5e5, noise=0.01, seed=3)]
    full = identify_load_cases(cases, max_starts=64, intervals="wald")
    for share in (0.9, 0.97, 1.0, 1.03, 1.1):
        budget = full.elapsed_s * share
        result = identify_load_cases(cases, max_starts=64, intervals="wald", time_budget_s=budget)
        if result.elapsed_s > budget:
            assert not result.converged, (share, result.elapsed_s, budget)
            assert result.warnings[0].startswith(f"the time budget ({budget:g} s) ran out")


@pytest.mark.parametrize("budget", [0.0, -1.0, 1e9, float("nan")])
def test_a_time_budget_out_of_range_is_refused_naming_it(budget: float) -> None:
    with pytest.raises(OptionError, match="time_budget_s"):
        identify_load_cases([_case(9600.0, 4e5), _case(6000.0, 2.5e5)], time_budget_s=budget)

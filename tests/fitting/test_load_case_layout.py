"""Load-case fits with constants fixed, fitted per case or scaled with the pressure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fitting import Measurement
from fitting.load_case_band import curve_band
from fitting.load_cases import LoadCase, identify_load_cases
from model import transmissibility
from model.errors import OptionError, ParameterError
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load
from service.load_case_example import CAMPAIGN, nominal_constants

F = np.geomspace(0.1, 10.0, 150)
TRUTH = nominal_constants()
P_ATM = 101325.0


def _case(constants: AirSpringConstants, label: str, *, noise: float = 0.0) -> LoadCase:
    mass, gauge = CAMPAIGN[label]
    rng = np.random.default_rng(list(CAMPAIGN).index(label))
    h = transmissibility(parameters_at_load(constants, mass=mass, gauge_pressure_pa=gauge), F)
    magnitude = np.abs(h) * np.exp(noise * rng.standard_normal(F.size))
    phase = np.angle(h) + noise * rng.standard_normal(F.size)
    m = Measurement.from_arrays(F, magnitude=magnitude, phase_rad=phase)
    return LoadCase(m, mass, gauge, label)


def _with(**changes: float) -> AirSpringConstants:
    return AirSpringConstants(**{**TRUTH.as_dict(), **changes})


def test_a_fixed_constant_is_held_and_the_others_found() -> None:
    cases = [_case(TRUTH, label) for label in CAMPAIGN]
    result = identify_load_cases(
        cases, fixed={"area_slope_m": TRUTH.area_slope_m}, intervals="wald", max_starts=128
    )
    held = result.constants["area_slope_m"]
    assert held.fixed and held.value == TRUTH.area_slope_m and held.stderr is None
    for name in CONSTANT_NAMES:
        assert result.constants[name].value == pytest.approx(getattr(TRUTH, name), rel=1e-6)
    assert result.statistics["n_free"] == 5 and "area_slope_m" not in result.correlation["names"]
    assert result.provenance["fixed"] == {"area_slope_m": TRUTH.area_slope_m}
    assert "1 fixed" in result.message
    # the band at a new load takes the fixed constant as exact
    cov = result.log_covariance()
    assert np.all(cov[2] == 0) and np.all(np.diag(cov)[[0, 1, 3, 4, 5]] > 0)


def test_a_rubber_spring_that_stiffens_with_the_load_is_found_per_case() -> None:
    """The truth's k2 grows 30 % from tare to laden; shared, the cases do not fit."""
    k2 = {"tare": 4.0e6, "half": 4.6e6, "laden": 5.2e6}
    cases = [_case(_with(rubber_stiffness_n_per_m=k2[label]), label, noise=0.002)
             for label in CAMPAIGN]  # fmt: skip
    shared = identify_load_cases(cases, intervals="wald", max_starts=256)
    assert any("does not fit" in w or "structured" in w for w in shared.warnings)
    result = identify_load_cases(
        cases, sharing={"rubber_stiffness_n_per_m": "per_case"}, max_starts=256
    )
    assert "rubber_stiffness_n_per_m" not in result.constants
    for case in result.cases:
        estimate = case["constants"]["rubber_stiffness_n_per_m"]
        low, high = estimate["ci95"]
        assert low <= k2[case["label"]] <= high
        assert estimate["value"] == pytest.approx(k2[case["label"]], rel=0.02)
    for name in ("bag_stiffness_per_pa_m", "orifice_damping_n_s_per_m"):
        assert result.constants[name].value == pytest.approx(getattr(TRUTH, name), rel=0.01)
    assert result.correlation["names"][4:7] == [f"rubber_stiffness_n_per_m.{c}" for c in range(3)]
    # the noise the shared fit leaves is twice the data's; per case, it is the data's (0.002)
    assert shared.statistics["noise_sd"] > 1.8 * result.statistics["noise_sd"]
    assert result.statistics["noise_sd"] == pytest.approx(0.002, rel=0.1)
    with pytest.raises(ParameterError, match="per case"):
        result.values()


def test_an_orifice_damping_proportional_to_pressure_gives_it_at_any_load() -> None:
    """c1 = c1_0 p / p_atm: the fit finds c1_0, and the prediction scales it."""
    c1_0 = TRUTH.orifice_damping_n_s_per_m * P_ATM / (4e5 + P_ATM)
    scaled = {"orifice_damping_n_s_per_m": "proportional_to_pressure"}
    cases = []
    for label in CAMPAIGN:
        p = CAMPAIGN[label][1] + P_ATM
        cases.append(_case(_with(orifice_damping_n_s_per_m=c1_0 * p / P_ATM), label))
    result = identify_load_cases(cases, sharing=scaled, intervals="wald", max_starts=256)
    assert result.constants["orifice_damping_n_s_per_m"].value == pytest.approx(c1_0, rel=1e-6)
    assert result.sharing["orifice_damping_n_s_per_m"] == "proportional_to_pressure"
    laden_xi1 = result.cases[2]["parameters"]["xi1"]["value"]
    assert laden_xi1 == pytest.approx(0.2, rel=1e-6)  # the nominal suspension at 4 bar
    new = {"mass": 8600.0, "gauge_pressure_pa": 3.6e5}
    truth_at = parameters_at_load(
        _with(orifice_damping_n_s_per_m=c1_0 * (3.6e5 + P_ATM) / P_ATM), **new
    )
    fitted_at = parameters_at_load(result.values(), sharing=scaled, **new)
    assert fitted_at.xi1 == pytest.approx(truth_at.xi1, rel=1e-6)
    sd, _ = curve_band(result.values(), result.log_covariance(), frequency_hz=F, sharing=scaled,
                       **new)  # fmt: skip
    assert np.all(np.isfinite(sd))


@pytest.mark.parametrize(
    ("kwargs", "error", "field"),
    [
        ({"sharing": {"area_slope_m": "proportional_to_pressure"}}, OptionError,
         "sharing.area_slope_m"),
        ({"sharing": {"area_slope_m": "sometimes"}}, OptionError, "sharing.area_slope_m"),
        ({"sharing": {"volume": "shared"}}, OptionError, "sharing.volume"),
        ({"fixed": {"volume": 1.0}}, OptionError, "fixed.volume"),
        ({"fixed": {"area_slope_m": -0.1}}, ParameterError, "fixed.area_slope_m"),
        ({"fixed": {"area_slope_m": 0.3}, "sharing": {"area_slope_m": "per_case"}}, OptionError,
         "fixed.area_slope_m"),
        ({"fixed": {n: 1.0 for n in CONSTANT_NAMES}}, OptionError, "fixed"),
    ],
)  # fmt: skip
def test_a_mode_or_fixed_value_refused_names_it(
    kwargs: dict[str, dict[str, object]], error: type[Exception], field: str
) -> None:
    cases = [_case(TRUTH, "tare"), _case(TRUTH, "laden")]
    with pytest.raises(error) as caught:
        identify_load_cases(cases, max_starts=8, **kwargs)  # type: ignore[arg-type]
    assert caught.value.field == field  # type: ignore[attr-defined]


def test_a_per_case_constant_has_no_value_at_a_new_load() -> None:
    with pytest.raises(ParameterError) as caught:
        parameters_at_load(TRUTH, mass=9600.0, gauge_pressure_pa=4e5,
                           sharing={"rubber_stiffness_n_per_m": "per_case"})  # fmt: skip
    assert caught.value.field == "sharing.rubber_stiffness_n_per_m"
    unscaled = parameters_at_load(TRUTH, mass=9600.0, gauge_pressure_pa=4e5)
    mode = {"orifice_damping_n_s_per_m": "proportional_to_pressure"}
    scaled = parameters_at_load(TRUTH, mass=9600.0, gauge_pressure_pa=4e5, sharing=mode)
    assert scaled.xi1 == pytest.approx(unscaled.xi1 * (4e5 + P_ATM) / P_ATM)
    assert math.isclose(scaled.xi2, unscaled.xi2)

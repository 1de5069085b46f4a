"""The second stage of a load-case fit: noise apart, priors, alternatives."""

from __future__ import annotations

import numpy as np
import pytest

from fitting import Measurement
from fitting.load_cases import LoadCase, identify_load_cases
from model import SuspensionParameters, dynamic_stiffness, transmissibility, twin
from model.errors import OptionError
from model.load_constants import constants_from_parameters, parameters_at_load

F = np.geomspace(0.1, 10.0, 200)
TRUTH = constants_from_parameters(
    SuspensionParameters(mass=9600.0, stiffness=1.2e6), gauge_pressure_pa=4e5
)
LOADS = [(9600.0, 4e5, "laden"), (6000.0, 2.5e5, "tare")]


def _cases(noise: float = 0.01, phase_deg: float = 0.5, seed: int = 0) -> list[LoadCase]:
    rng = np.random.default_rng(seed)
    out = []
    for mass, gauge, label in LOADS:
        h = transmissibility(parameters_at_load(TRUTH, mass=mass, gauge_pressure_pa=gauge), F)
        magnitude = np.abs(h) * np.exp(noise * rng.standard_normal(F.size))
        phase = np.angle(h) + np.radians(phase_deg) * rng.standard_normal(F.size)
        m = Measurement.from_arrays(F, magnitude=magnitude, phase_rad=phase)
        out.append(LoadCase(m, mass, gauge, label))
    return out


def test_the_noise_of_magnitude_and_phase_is_estimated_apart() -> None:
    result = identify_load_cases(_cases(noise=0.01, phase_deg=3.0), intervals="wald")
    stats = result.statistics
    assert stats["noise_estimated"]
    assert stats["noise_sd"] == pytest.approx(0.01, rel=0.1)
    assert stats["phase_noise_sd_rad"] == pytest.approx(np.radians(3.0), rel=0.1)
    # in units of those noise levels the chi-square is about its degrees of freedom (a
    # little below: the fit in the new units lowers it from where the noise was estimated)
    assert stats["chi2"] == pytest.approx(stats["n_residuals"] - stats["n_free"], rel=0.03)


def test_magnitude_only_cases_have_no_phase_noise() -> None:
    cases = [
        LoadCase(Measurement.from_arrays(F, magnitude=c.measurement.magnitude), c.mass,
                 c.gauge_pressure_pa, c.label)
        for c in _cases()
    ]  # fmt: skip
    stats = identify_load_cases(cases, intervals="wald").statistics
    assert stats["phase_noise_sd_rad"] is None
    assert stats["noise_sd"] == pytest.approx(0.01, rel=0.1)


def test_a_prior_pins_the_loosest_constant_to_its_data_sheet() -> None:
    name = "area_slope_m"
    plain = identify_load_cases(_cases(noise=0.03, seed=4), intervals="wald")
    truth = getattr(TRUTH, name)
    tight = identify_load_cases(
        _cases(noise=0.03, seed=4), intervals="wald", priors={name: (truth, 0.01 * truth)}
    )
    assert tight.statistics["n_priors"] == 1
    assert tight.provenance["priors"] == {name: [truth, 0.01 * truth]}
    assert tight.constants[name].stderr < 0.5 * plain.constants[name].stderr
    assert abs(tight.constants[name].value / truth - 1) < 0.02
    # a prior far from the data moves the estimate toward its mean, within its width
    pulled = identify_load_cases(
        _cases(noise=0.03, seed=4), intervals="wald", priors={name: (1.3 * truth, 1e-4 * truth)}
    )
    assert pulled.constants[name].value == pytest.approx(1.3 * truth, rel=1e-3)


def test_a_prior_that_cannot_act_is_refused_naming_it() -> None:
    cases = _cases()
    with pytest.raises(OptionError, match=r"priors\.area_slope_m.*fixed"):
        identify_load_cases(
            cases, fixed={"area_slope_m": 0.1}, priors={"area_slope_m": (0.1, 0.01)}
        )
    with pytest.raises(OptionError, match=r"priors: 'bogus' is not a parameter"):
        identify_load_cases(cases, priors={"bogus": (1.0, 1.0)})
    with pytest.raises(OptionError, match=r"priors\.rubber_damping_n_s_per_m.*positive"):
        identify_load_cases(cases, priors={"rubber_damping_n_s_per_m": (1e4, 0.0)})


def test_each_cases_twin_is_an_alternative_when_the_constants_it_moves_are_per_case() -> None:
    # with reservoir, orifice and rubber fitted per case, nothing ties one case's twin to
    # the other's: four solutions fit exactly as well, and all four are reported
    own = ("reservoir_stiffness_per_pa_m", "orifice_damping_n_s_per_m",
           "rubber_stiffness_n_per_m", "rubber_damping_n_s_per_m")  # fmt: skip
    sharing = dict.fromkeys(own, "per_case")
    result = identify_load_cases(_cases(seed=1), sharing=sharing, intervals="wald")
    assert len(result.alternatives) == 3
    assert any("3 other solution(s) fit the data as well" in w for w in result.warnings)
    betas = {
        tuple(round(c["parameters"]["beta2"]["value"], 1) for c in s["cases"])
        for s in [{"cases": result.cases}, *result.alternatives]
    }
    assert len(betas) == 4
    for c, (mass, gauge, _) in enumerate(LOADS):
        truth = parameters_at_load(TRUTH, mass=mass, gauge_pressure_pa=gauge)
        its_twin = twin(truth)
        assert its_twin is not None
        got = {b[c] for b in betas}
        assert min(abs(b - truth.beta2) for b in got) < 0.1 * truth.beta2
        assert min(abs(b - its_twin.beta2) for b in got) < 0.1 * its_twin.beta2
    for alt in result.alternatives:
        assert abs(alt["statistics"]["delta_chi2"]) < 1e-6
        assert alt["reason"] in ("local minimum", "twin")  # found by the search, or closed form
        assert set(alt["cases"][0]) == {"label", "stiffness", "parameters"}


def test_the_shared_campaign_has_no_alternative() -> None:
    result = identify_load_cases(_cases(seed=2), intervals="wald")
    assert result.alternatives == [] and result.warnings == []


def test_dynamic_stiffness_cases_are_in_units_of_their_own_noise() -> None:
    # 1 % noise on K: through H = K / (K - m w^2) its rows carry the weight 1/|1 - H|, and
    # the noise is that of those rows, so the chi-square is about its degrees of freedom
    rng = np.random.default_rng(3)
    cases = []
    for mass, gauge, label in LOADS:
        k = dynamic_stiffness(parameters_at_load(TRUTH, mass=mass, gauge_pressure_pa=gauge), F)
        k = k * np.exp(0.01 * rng.standard_normal(F.size) + 0.01j * rng.standard_normal(F.size))
        m = Measurement.from_stiffness(F, real=k.real, imag=k.imag)
        cases.append(LoadCase(m, mass, gauge, label))
    stats = identify_load_cases(cases, intervals="wald").statistics
    assert stats["noise_sd"] == pytest.approx(0.01, rel=0.15)
    assert stats["phase_noise_sd_rad"] == pytest.approx(0.01, rel=0.15)
    assert stats["chi2"] == pytest.approx(stats["n_residuals"] - stats["n_free"], rel=0.05)

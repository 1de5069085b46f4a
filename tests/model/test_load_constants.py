"""The constants of an air spring against eq. (1)-(4) of model.physical, load by load."""

from __future__ import annotations

import math

import pytest

from model import AirSpringData, SuspensionParameters, model_from_air_spring
from model.errors import ParameterError
from model.load_constants import (
    AirSpringConstants,
    constants_from_parameters,
    parameters_at_load,
)

GEOMETRY = {
    "effective_area_m2": 0.25,
    "bag_volume_m3": 0.05,
    "reservoir_volume_m3": 0.08,
    "rubber_stiffness_n_per_m": 4.8e6,
    "area_slope_m": 0.3,
    "polytropic_index": 1.4,
}
C1, C2 = 4.3e4, 6.4e4


def _constants(geometry: dict[str, float]) -> AirSpringConstants:
    a2n = geometry["effective_area_m2"] ** 2 * geometry["polytropic_index"]
    return AirSpringConstants(
        bag_stiffness_per_pa_m=a2n / geometry["bag_volume_m3"],
        reservoir_stiffness_per_pa_m=a2n / geometry["reservoir_volume_m3"],
        area_slope_m=geometry["area_slope_m"],
        orifice_damping_n_s_per_m=C1,
        rubber_stiffness_n_per_m=geometry["rubber_stiffness_n_per_m"],
        rubber_damping_n_s_per_m=C2,
    )


@pytest.mark.parametrize("gauge_bar", [2.0, 4.0, 6.5])
@pytest.mark.parametrize("ambient_pa", [101325.0, 90000.0])
def test_each_load_gives_what_eq_1_to_4_give_for_its_pressure(
    gauge_bar: float, ambient_pa: float
) -> None:
    p_g = gauge_bar * 1e5
    data = AirSpringData(gauge_pressure_pa=p_g, ambient_pressure_pa=ambient_pa, **GEOMETRY)
    physical = model_from_air_spring(data)
    mass = physical.supported_mass_kg  # the levelling valve: p_g A_ef = m g
    at_load = parameters_at_load(
        _constants(GEOMETRY), mass=mass, gauge_pressure_pa=p_g, ambient_pressure_pa=ambient_pa
    )
    for name in ("stiffness", "alpha", "beta1", "beta2"):
        assert getattr(at_load, name) == pytest.approx(getattr(physical, name), rel=1e-12), name
    omega = math.sqrt(physical.stiffness * mass)
    assert at_load.xi1 == pytest.approx(C1 / (2 * omega), rel=1e-12)
    assert at_load.xi2 == pytest.approx(C2 / (2 * omega), rel=1e-12)


def test_the_constants_of_one_load_give_it_back() -> None:
    params = SuspensionParameters(mass=9600.0, stiffness=1.2e6)
    constants = constants_from_parameters(params, gauge_pressure_pa=4e5)
    back = parameters_at_load(constants, mass=9600.0, gauge_pressure_pa=4e5)
    for name in ("alpha", "beta1", "beta2", "xi1", "xi2", "mass", "stiffness"):
        assert getattr(back, name) == pytest.approx(getattr(params, name), rel=1e-12), name


def test_a_heavier_load_at_a_higher_pressure_stiffens_the_bag_and_lowers_the_ratios() -> None:
    constants = constants_from_parameters(SuspensionParameters(), gauge_pressure_pa=4e5)
    light = parameters_at_load(constants, mass=6000.0, gauge_pressure_pa=2.5e5)
    laden = parameters_at_load(constants, mass=9600.0, gauge_pressure_pa=4e5)
    assert laden.stiffness > light.stiffness
    assert laden.alpha == light.alpha  # the volume ratio does not depend on the load
    assert laden.beta2 < light.beta2 and laden.xi1 < light.xi1


@pytest.mark.parametrize(
    ("field", "value"),
    [("bag_stiffness_per_pa_m", 0.0), ("rubber_damping_n_s_per_m", -1.0),
     ("area_slope_m", float("nan"))],
)  # fmt: skip
def test_unphysical_constants_are_refused_naming_them(field: str, value: float) -> None:
    values = _constants(GEOMETRY).as_dict() | {field: value}
    with pytest.raises(ParameterError) as info:
        AirSpringConstants(**values)
    assert info.value.field == field


def test_a_load_without_pressure_is_refused() -> None:
    with pytest.raises(ParameterError, match="gauge_pressure_pa"):
        parameters_at_load(_constants(GEOMETRY), mass=9600.0, gauge_pressure_pa=0.0)

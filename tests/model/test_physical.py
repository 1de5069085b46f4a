"""Physical mapping of eq. (1)-(4)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from model import (
    STANDARD_ATMOSPHERE_PA,
    AirSpringData,
    ParameterError,
    air_spring_data_from_model,
    model_from_air_spring,
)
from tests.strategies import log_uniform


def test_gas_law_term_uses_absolute_and_area_term_gauge_pressure() -> None:
    d = AirSpringData(
        effective_area_m2=0.2,
        gauge_pressure_pa=4e5,
        bag_volume_m3=0.05,
        reservoir_volume_m3=0.1,
        rubber_stiffness_n_per_m=5e6,
        area_slope_m=0.05,
        polytropic_index=1.3,
    )
    m = model_from_air_spring(d)
    p_abs = 4e5 + STANDARD_ATMOSPHERE_PA
    assert m.stiffness == pytest.approx(0.2**2 * p_abs * 1.3 / 0.05)
    assert m.k_aux == pytest.approx(0.2**2 * p_abs * 1.3 / 0.1)
    assert m.alpha == pytest.approx(0.5)
    assert m.k_aux == pytest.approx(m.alpha * m.stiffness)  # eq. (4)
    assert m.k1 == pytest.approx(4e5 * 0.05)  # gauge pressure
    assert m.beta1 == pytest.approx(m.k1 / m.stiffness)
    assert m.beta2 == pytest.approx(5e6 / m.stiffness)
    assert m.supported_mass_kg == pytest.approx(4e5 * 0.2 / 9.80665)


@given(
    log_uniform(0.05, 1.0),
    log_uniform(1e5, 1e6),
    log_uniform(0.01, 1.0),
    log_uniform(0.01, 1.0),
    log_uniform(1e5, 1e8),
    st.floats(-0.1, 0.3),
    st.floats(1.0, 1.4),
)
def test_round_trip(
    area: float, pg: float, v: float, vaux: float, k2: float, slope: float, n: float
) -> None:
    d = AirSpringData(area, pg, v, vaux, k2, slope, n)
    m = model_from_air_spring(d)
    back = air_spring_data_from_model(
        stiffness=m.stiffness,
        alpha=m.alpha,
        beta1=m.beta1,
        beta2=m.beta2,
        effective_area_m2=area,
        gauge_pressure_pa=pg,
        polytropic_index=n,
    )
    for name, value in d.as_dict().items():
        assert getattr(back, name) == pytest.approx(value, rel=1e-10, abs=1e-15)


def test_reservoir_volume_implied_by_alpha() -> None:
    d = air_spring_data_from_model(
        stiffness=1.2e6,
        alpha=0.6,
        beta1=0.1,
        beta2=4.0,
        effective_area_m2=0.25,
        gauge_pressure_pa=5e5,
    )
    assert d.reservoir_volume_m3 == pytest.approx(d.bag_volume_m3 / 0.6)


@pytest.mark.parametrize("field", ["effective_area_m2", "gauge_pressure_pa", "bag_volume_m3"])
def test_bad_data_names_the_field(field: str) -> None:
    values = dict(
        effective_area_m2=0.2,
        gauge_pressure_pa=4e5,
        bag_volume_m3=0.05,
        reservoir_volume_m3=0.1,
        rubber_stiffness_n_per_m=5e6,
    )
    values[field] = -1.0
    with pytest.raises(ParameterError, match=field):
        AirSpringData(**values)

"""Physical mapping of eq. (1)-(4)."""

from __future__ import annotations

import math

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


NOMINAL = {
    "effective_area_m2": 0.25,
    "gauge_pressure_pa": 5e5,
    "bag_volume_m3": 0.1,
    "reservoir_volume_m3": 0.2,
    "rubber_stiffness_n_per_m": 4e6,
    "area_slope_m": 0.05,
}


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        # The schemathesis case: k and k_aux overflow to inf (null in the JSON).
        (
            {"effective_area_m2": 1e40, "gauge_pressure_pa": 8e229, "bag_volume_m3": 5e-20},
            "gauge_pressure_pa",
            ["stiffness k = A_ef^2 p n / V overflows", "gauge pressure 8e+229 Pa", "5e-20 m^3"],
        ),
        (
            {"gauge_pressure_pa": 1e300, "bag_volume_m3": 1e-20},
            "gauge_pressure_pa",
            ["stiffness k", "overflows", "non-finite value (inf N/m)", "bag volume 1e-20 m^3"],
        ),
        (
            {"reservoir_volume_m3": 1e-310},
            "reservoir_volume_m3",
            ["reservoir stiffness k_aux", "overflows", "reservoir volume 1e-310 m^3"],
        ),
        (
            {"effective_area_m2": 1e-200},
            "effective_area_m2",
            ["stiffness k", "underflows", "gives 0 N/m, not a positive number"],
        ),
        (
            {"effective_area_m2": 1e-150, "reservoir_volume_m3": 1e300},
            "reservoir_volume_m3",
            ["reservoir stiffness k_aux", "underflows"],
        ),
        (
            {"bag_volume_m3": 1e300, "reservoir_volume_m3": 1e-300},
            "bag_volume_m3",
            ["volume ratio alpha = V / V_aux overflows"],
        ),
        (
            {"area_slope_m": 1e305},
            "area_slope_m",
            ["effective-area stiffness k1", "overflows", "area slope dA_ef/dz 1e+305 m"],
        ),
        (
            {"area_slope_m": -1e305},
            "area_slope_m",
            ["effective-area stiffness k1", "overflows", "(-inf N/m)"],
        ),
        (
            {"rubber_stiffness_n_per_m": 1e300, "effective_area_m2": 1e-10},
            "rubber_stiffness_n_per_m",
            ["beta2 = k2 / k overflows"],
        ),
        (
            {"effective_area_m2": 1e-160, "area_slope_m": 1e10},
            "effective_area_m2",
            ["beta1 = k1 / k overflows"],
        ),
        (
            {"gauge_pressure_pa": 1e-320, "effective_area_m2": 1e-10},
            "gauge_pressure_pa",
            ["supported mass p_g A_ef / g underflows", "gives 0 kg"],
        ),
    ],
)
def test_results_that_are_not_finite_name_the_input(
    changes: dict[str, float], field: str, words: list[str]
) -> None:
    data = AirSpringData(**{**NOMINAL, **changes})
    with pytest.raises(ParameterError) as caught:
        model_from_air_spring(data)
    assert caught.value.field == field
    assert str(caught.value).startswith(f"{field}: the ")
    for text in words:
        assert text in caught.value.reason


NOMINAL_MODEL = {
    "stiffness": 1.2e6,
    "alpha": 0.6,
    "beta1": 0.1,
    "beta2": 4.0,
    "effective_area_m2": 0.25,
    "gauge_pressure_pa": 5e5,
}


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"alpha": 1e-310}, "alpha", ["reservoir volume V_aux = V / alpha overflows"]),
        ({"stiffness": 1e-310}, "stiffness", ["bag volume V = A_ef^2 p n / k overflows"]),
        ({"stiffness": 1e300, "beta2": 1e10}, "stiffness", ["rubber stiffness k2 = beta2 k"]),
        ({"beta2": 1e-300, "stiffness": 1e-30}, "beta2", ["rubber stiffness", "underflows"]),
        ({"beta1": 1e305}, "beta1", ["area slope dA_ef/dz = beta1 k / p_g overflows"]),
        (
            {"effective_area_m2": 1e-200, "gauge_pressure_pa": 1e308, "ambient_pressure_pa": 1e308},
            "effective_area_m2",
            ["bag volume", "is not a number", "gives NaN"],
        ),
    ],
)
def test_model_to_data_refuses_results_that_are_not_finite(
    changes: dict[str, float], field: str, words: list[str]
) -> None:
    with pytest.raises(ParameterError) as caught:
        air_spring_data_from_model(**{**NOMINAL_MODEL, **changes})
    assert caught.value.field == field
    for text in words:
        assert text in caught.value.reason


# Any positive (or for the slope and beta1, any) finite float, subnormals included.
positive = st.floats(min_value=0.0, exclude_min=True, allow_infinity=False)
finite = st.floats(allow_nan=False, allow_infinity=False)


@given(positive, positive, positive, positive, positive, finite, positive, positive)
def test_data_to_model_gives_finite_results_or_names_a_field(
    area: float, pg: float, v: float, vaux: float, k2: float, slope: float, n: float, patm: float
) -> None:
    data = AirSpringData(area, pg, v, vaux, k2, slope, n, patm)
    try:
        m = model_from_air_spring(data)
    except ParameterError as exc:
        assert exc.field in data.as_dict()
        return
    values = m.as_dict()
    assert all(math.isfinite(value) for value in values.values()), values
    assert all(values[name] > 0 for name in values if name not in ("beta1", "k1")), values


@given(positive, positive, finite, positive, positive, positive, positive, positive)
def test_model_to_data_gives_finite_results_or_names_a_field(
    k: float, alpha: float, beta1: float, beta2: float, area: float, pg: float, n: float, pa: float
) -> None:
    given_values = {
        "stiffness": k,
        "alpha": alpha,
        "beta1": beta1,
        "beta2": beta2,
        "effective_area_m2": area,
        "gauge_pressure_pa": pg,
        "polytropic_index": n,
        "ambient_pressure_pa": pa,
    }
    try:
        d = air_spring_data_from_model(**given_values)
    except ParameterError as exc:
        assert exc.field in given_values
        return
    values = d.as_dict()
    assert all(math.isfinite(value) for value in values.values()), values
    assert all(values[name] > 0 for name in values if name != "area_slope_m"), values

"""Parameter containers: defaults, validation, conversions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given

from model import DimensionalParameters, ParameterArrays, ParameterError, SuspensionParameters
from tests.strategies import suspension_parameters


def test_defaults_are_the_papers_nominal_set() -> None:
    p = SuspensionParameters()
    assert (p.alpha, p.beta1, p.beta2, p.xi1, p.xi2) == (0.6, 0.1, 4.0, 0.2, 0.3)
    assert (p.mass, p.stiffness) == (9600.0, 1.2e6)


def test_parameters_are_immutable() -> None:
    p = SuspensionParameters()
    with pytest.raises(AttributeError):
        p.alpha = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field", ["alpha", "beta2", "xi1", "xi2", "mass", "stiffness"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_values_are_refused_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=field) as info:
        SuspensionParameters(**{field: value})
    assert info.value.field == field
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("field", ["alpha", "beta1", "beta2", "xi1", "xi2", "mass", "stiffness"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_refused(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=f"{field}: must be finite"):
        SuspensionParameters(**{field: value})


def test_non_numbers_are_refused() -> None:
    with pytest.raises(ParameterError, match="alpha: must be a real number"):
        SuspensionParameters(alpha="0.6")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="beta1"):
        SuspensionParameters(beta1=True)


def test_zero_and_negative_beta1_are_allowed_while_stiffness_stays_positive() -> None:
    assert SuspensionParameters(beta1=0.0).beta1 == 0.0
    assert SuspensionParameters(alpha=0.6, beta1=-0.3).beta1 == -0.3  # static 0.075 > 0
    with pytest.raises(ParameterError, match="beta1: static stiffness"):
        SuspensionParameters(alpha=0.6, beta1=-0.4)  # static -0.025


@given(suspension_parameters())
def test_dimensional_round_trip(p: SuspensionParameters) -> None:
    back = SuspensionParameters.from_dimensional(p.to_dimensional())
    for name, value in p.as_dict().items():
        assert getattr(back, name) == pytest.approx(value, rel=1e-12)


def test_dimensional_values_follow_the_papers_definitions() -> None:
    d = SuspensionParameters().to_dimensional()
    root = 2 * math.sqrt(1.2e6 * 9600)
    assert d == DimensionalParameters(
        k=1.2e6, k_aux=0.72e6, k1=0.12e6, k2=4.8e6, c1=0.2 * root, c2=0.3 * root, mass=9600.0
    )


def test_parameter_arrays_validate_element_by_element() -> None:
    with pytest.raises(ParameterError, match="xi1: must be positive everywhere"):
        ParameterArrays.from_base(xi1=np.array([0.1, -0.1]))
    with pytest.raises(ParameterError, match="alpha: must be finite"):
        ParameterArrays.from_base(alpha=np.array([0.1, np.nan]))
    with pytest.raises(ParameterError, match="do not broadcast"):
        ParameterArrays.from_base(alpha=np.ones(3), xi1=np.ones(4) * 0.2)
    with pytest.raises(ParameterError, match="gamma"):
        ParameterArrays.from_base(gamma=np.ones(3))


def test_parameter_arrays_item_gives_back_the_set() -> None:
    batch = ParameterArrays.from_base(alpha=np.array([[0.2], [0.9]]))
    assert batch.item((1, 0)) == SuspensionParameters(alpha=0.9)


def test_errors_survive_pickling_across_processes() -> None:
    import pickle

    from model import MeasurementError

    e = pickle.loads(pickle.dumps(ParameterError("alpha", "must be positive")))
    assert isinstance(e, ParameterError) and e.field == "alpha" and e.reason == "must be positive"
    assert str(e) == "alpha: must be positive"
    m = pickle.loads(pickle.dumps(MeasurementError("bad cell", row=4, column="f [Hz]")))
    assert (m.row, m.column, m.reason, str(m)) == (4, "f [Hz]", "bad cell", str(m))
    assert str(m).startswith("row 4, column 'f [Hz]'")

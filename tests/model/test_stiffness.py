"""Equivalent and dynamic stiffness."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from model import (
    ParameterArrays,
    SuspensionParameters,
    dynamic_stiffness,
    equivalent_stiffness,
    equivalent_stiffness_ratio,
)
from tests.model.reference import direct_dynamic_stiffness
from tests.strategies import suspension_parameters


def test_equivalent_stiffness_of_the_nominal_set() -> None:
    # eq. (11) by hand: 4 * (0.1 + 0.375) / (0.1 + 4 + 0.375) = 1.9 / 4.475
    assert equivalent_stiffness(SuspensionParameters()) == pytest.approx(1.2e6 * 1.9 / 4.475)


@given(suspension_parameters())
def test_equivalent_stiffness_is_the_static_limit_of_the_dynamic_stiffness(
    p: SuspensionParameters,
) -> None:
    k0 = dynamic_stiffness(p, [0.0])[0]
    assert k0.imag == 0.0
    assert k0.real == pytest.approx(equivalent_stiffness(p), rel=1e-12)


@given(suspension_parameters())
def test_dynamic_stiffness_matches_force_from_eq5(p: SuspensionParameters) -> None:
    f = np.geomspace(0.05, 50.0, 9)
    ref = direct_dynamic_stiffness(p, f)
    got = dynamic_stiffness(p, f)
    assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-10


def test_dynamic_stiffness_hardens_with_frequency_and_has_a_positive_loss_angle() -> None:
    p = SuspensionParameters()
    kd = dynamic_stiffness(p, np.geomspace(0.1, 100, 50))
    assert np.all(np.diff(np.abs(kd)) > 0)
    assert np.all(np.angle(kd) > 0)
    # orifice and rubber damper lock: k (1 + beta1) remains
    assert abs(dynamic_stiffness(p, [1e6])[0]) == pytest.approx(1.2e6 * 1.1, rel=1e-3)


def test_scalar_functions_broadcast_over_parameter_arrays() -> None:
    batch = ParameterArrays.from_base(beta2=np.array([2.0, 4.0, 8.0]))
    ratios = equivalent_stiffness_ratio(batch)
    assert ratios.shape == (3,)
    assert ratios[1] == pytest.approx(equivalent_stiffness_ratio(SuspensionParameters()))
    assert isinstance(equivalent_stiffness(SuspensionParameters()), float)

"""The twin parameter set: same H, swapped Kelvin-Voigt elements."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from model import (
    SuspensionParameters,
    element_separation,
    equivalent_stiffness,
    transmissibility,
    twin,
)
from tests.strategies import twinnable_parameters


def test_twin_of_the_nominal_set() -> None:
    t = twin(SuspensionParameters())
    assert t is not None
    assert (t.alpha, t.beta1, t.beta2, t.xi1, t.xi2) == pytest.approx(
        (3.2148760, 0.1, 0.836, 0.2479339, 0.242), rel=1e-6
    )


@given(twinnable_parameters())
def test_twins_have_the_same_transmissibility_everywhere(p: SuspensionParameters) -> None:
    t = twin(p)
    assert t is not None
    f = np.geomspace(0.01, 100, 60)
    np.testing.assert_allclose(transmissibility(t, f), transmissibility(p, f), rtol=1e-11)
    assert equivalent_stiffness(t) == pytest.approx(equivalent_stiffness(p), rel=1e-12)


@given(twinnable_parameters())
def test_twin_of_the_twin_is_the_original(p: SuspensionParameters) -> None:
    t = twin(p)
    assert t is not None
    back = twin(t)
    assert back is not None
    for name, value in p.dimensionless().items():
        assert getattr(back, name) == pytest.approx(value, rel=1e-9)


def test_no_physical_twin_when_the_rubber_spring_is_too_soft() -> None:
    # beta2 <= beta1 (1 + beta1) gives alpha' <= 0
    assert twin(SuspensionParameters(beta1=1.0, beta2=1.9)) is None
    assert twin(SuspensionParameters(beta1=1.0, beta2=2.1)) is not None


def test_element_separation_vanishes_where_twins_merge() -> None:
    p = SuspensionParameters()
    t = twin(p)
    assert t is not None
    assert element_separation(p) == pytest.approx(element_separation(t))
    c, a0 = 1.1, 1.1 * 1.6 - 1
    merged = p.with_values(beta2=c * a0, xi2=c * c * p.xi1)
    assert element_separation(merged) == pytest.approx(0.0, abs=1e-12)

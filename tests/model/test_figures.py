"""Resonance, peak, isolation and natural frequency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given

from model import (
    ParameterArrays,
    SuspensionParameters,
    derived_figures,
    isolation_frequency,
    natural_frequency,
    peak_transmissibility,
    resonance_frequency,
    transmissibility,
)
from tests.strategies import suspension_parameters


@given(suspension_parameters())
def test_resonance_is_the_exact_maximum(p: SuspensionParameters) -> None:
    fr = resonance_frequency(p)
    peak = peak_transmissibility(p)
    assert abs(transmissibility(p, [fr])[0]) == pytest.approx(peak, rel=1e-12)
    # nothing on a fine grid beats the refined peak
    f = np.geomspace(fr / 30, fr * 30, 20001)
    assert np.max(np.abs(transmissibility(p, f))) <= peak * (1 + 1e-12)
    # and it is a stationary point
    h = 1e-5 * fr
    left, right = np.abs(transmissibility(p, [fr - h, fr + h]))
    assert left <= peak and right <= peak


@given(suspension_parameters())
def test_isolation_frequency_is_where_the_modulus_falls_through_one(
    p: SuspensionParameters,
) -> None:
    fi = isolation_frequency(p)
    assert fi > resonance_frequency(p)
    assert abs(transmissibility(p, [fi])[0]) == pytest.approx(1.0, abs=1e-9)
    assert abs(transmissibility(p, [fi * 1.01])[0]) < 1.0


def test_single_degree_of_freedom_limit_isolates_at_root_two() -> None:
    # nearly rigid rubber spring and a nearly locked orifice: an undamped spring (1 + beta1) k
    p = SuspensionParameters(beta1=0.1, beta2=1e8, xi1=1e4, xi2=1.0)
    fn = math.sqrt(1.1 * p.stiffness / p.mass) / (2 * math.pi)
    assert isolation_frequency(p) == pytest.approx(math.sqrt(2) * fn, rel=1e-3)


def test_natural_frequency_uses_the_equivalent_stiffness() -> None:
    p = SuspensionParameters()
    ke = 1.2e6 * 1.9 / 4.475
    assert natural_frequency(p) == pytest.approx(math.sqrt(ke / 9600) / (2 * math.pi))


def test_derived_figures_of_the_nominal_set() -> None:
    d = derived_figures(SuspensionParameters()).as_dict()
    assert set(d) == {
        "equivalent_stiffness",
        "natural_frequency_hz",
        "resonance_frequency_hz",
        "peak_transmissibility",
        "isolation_frequency_hz",
    }
    assert d["resonance_frequency_hz"] == pytest.approx(1.16809, rel=1e-5)
    assert d["peak_transmissibility"] == pytest.approx(5.29816, rel=1e-5)


def test_figures_broadcast_over_parameter_arrays() -> None:
    sets = [SuspensionParameters(alpha=a) for a in (0.3, 0.6, 1.0)]
    batch = ParameterArrays.from_sets(sets)
    got = resonance_frequency(batch)
    assert got.shape == (3, 1)
    for i, s in enumerate(sets):
        assert got[i, 0] == pytest.approx(resonance_frequency(s), rel=1e-12)

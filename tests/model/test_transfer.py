"""Transmissibility against an independent derivation, and its limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model import (
    ParameterArrays,
    SuspensionParameters,
    state_space,
    transmissibility,
    transmissibility_eq8,
    transmissibility_modulus,
    unwrapped_phase,
)
from tests.model.reference import direct_transmissibility
from tests.strategies import suspension_parameters

FREQS = np.geomspace(0.01, 100.0, 25)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.abs(b)))


@given(suspension_parameters())
def test_closed_form_matches_direct_solution_of_eq5(p: SuspensionParameters) -> None:
    assert rel(transmissibility(p, FREQS), direct_transmissibility(p, FREQS)) <= 1e-10


@given(suspension_parameters())
def test_state_space_frequency_response_matches_direct_solution(p: SuspensionParameters) -> None:
    h_ss = state_space(p).frequency_response(FREQS)[0]
    assert rel(h_ss, direct_transmissibility(p, FREQS)) <= 1e-9


@given(suspension_parameters())
def test_printed_eq8_agrees_with_derived_form(p: SuspensionParameters) -> None:
    assert rel(transmissibility_eq8(p, FREQS), transmissibility(p, FREQS)) <= 1e-8


@given(suspension_parameters())
def test_printed_eq9_modulus_agrees_with_derived_form(p: SuspensionParameters) -> None:
    got = transmissibility_modulus(p, FREQS)
    assert rel(got, np.abs(transmissibility(p, FREQS))) <= 1e-8


@given(suspension_parameters())
def test_unit_transmissibility_at_zero_frequency(p: SuspensionParameters) -> None:
    assert transmissibility(p, [0.0])[0] == pytest.approx(1.0, abs=1e-15)


@given(suspension_parameters())
def test_high_frequency_decay_is_that_of_the_locked_air_spring(p: SuspensionParameters) -> None:
    # Dampers lock at high frequency: K -> c = 1 + beta1 and H -> -c / lambda^2 (-40 dB/decade),
    # far above both elements' corner ratios p/q (a lightly damped element locks late)
    c = 1.0 + p.beta1
    corners = (c * (c * (1 + p.alpha) - 1) / (2 * c * c * p.xi1), p.beta2 / (2 * p.xi2))
    lam = np.array([1e3, 1e4]) * max(10.0, *corners)
    f = lam * np.sqrt(p.stiffness / p.mass) / (2 * np.pi)
    h = transmissibility(p, f)
    assert h[1] * lam[1] ** 2 == pytest.approx(-c, rel=2e-2)
    slope = np.log10(abs(h[1]) / abs(h[0]))
    assert slope == pytest.approx(-2.0, abs=0.02)


def test_phase_lags_at_resonance_and_tends_to_minus_180_degrees() -> None:
    p = SuspensionParameters()
    h = transmissibility(p, [0.5, 1.2, 5000.0])
    phase = np.degrees(np.angle(h))
    assert phase[0] < 0 and phase[1] < 0
    assert phase[2] == pytest.approx(-180.0, abs=0.5)


def test_stiff_rubber_spring_recovers_the_model_without_it() -> None:
    p = SuspensionParameters()
    lam = 2 * np.pi * FREQS / np.sqrt(p.stiffness / p.mass)
    g = p.alpha + 2j * p.xi1 * lam
    k_air = p.beta1 + g / (1 + g)  # k in series with (alpha k || c1), parallel to k1
    h_no_rubber = k_air / (k_air - lam**2)
    stiff = p.with_values(beta2=1e9)
    assert rel(transmissibility(stiff, FREQS), h_no_rubber) <= 1e-7


def test_batch_of_parameter_sets_broadcasts_against_frequencies() -> None:
    sets = [SuspensionParameters(alpha=a, xi2=x) for a, x in [(0.3, 0.2), (1.0, 0.5), (5.0, 0.1)]]
    batch = ParameterArrays.from_sets(sets)
    h = transmissibility(batch, FREQS)
    assert h.shape == (3, FREQS.size)
    for i, s in enumerate(sets):
        np.testing.assert_array_equal(h[i], transmissibility(s, FREQS))


@settings(max_examples=20)
@given(st.integers(1, 40), st.integers(1, 30))
def test_batch_shapes(n: int, m: int) -> None:
    batch = ParameterArrays.from_base(alpha=np.linspace(0.1, 3, n)[:, None])
    assert transmissibility(batch, np.linspace(0.1, 10, m)).shape == (n, m)


def test_blocked_evaluation_of_large_arrays_equals_small_evaluations() -> None:
    p = SuspensionParameters()
    f = np.geomspace(0.01, 100.0, 100_001)
    big = transmissibility(p, f)
    np.testing.assert_array_equal(big[::1000], transmissibility(p, f[::1000]))
    alphas = np.geomspace(0.05, 20, 3000)[:, None]
    batch = ParameterArrays.from_base(alpha=alphas)
    f50 = np.geomspace(0.1, 10, 50)
    h = transmissibility(batch, f50)
    for i in (0, 1234, 2999):
        np.testing.assert_array_equal(
            h[i], transmissibility(SuspensionParameters(alpha=alphas[i, 0]), f50)
        )


@given(
    st.lists(st.floats(-50.0, 50.0, allow_nan=False), min_size=0, max_size=40),
    st.floats(0.1, 10.0),
)
def test_unwrapped_phase_equals_numpy_unwrap(phase: list[float], radius: float) -> None:
    h = radius * np.exp(1j * np.asarray(phase, dtype=np.float64))
    np.testing.assert_allclose(
        unwrapped_phase(h), np.unwrap(np.angle(h)), rtol=0, atol=1e-9 * (1 + len(phase))
    )


def test_unwrapped_phase_of_a_batch_and_of_the_transmissibility() -> None:
    f = np.geomspace(0.1, 100.0, 300)
    sets = [SuspensionParameters(xi1=0.05, xi2=0.05), SuspensionParameters()]
    batch = transmissibility(ParameterArrays.from_sets(sets), f)
    phase = unwrapped_phase(batch)
    assert phase.shape == (2, 300)
    np.testing.assert_allclose(phase, np.unwrap(np.angle(batch)), rtol=0, atol=1e-12)
    assert np.all(np.abs(np.diff(phase)) < np.pi)


def test_a_scalar_frequency_gives_a_scalar() -> None:
    h = transmissibility(SuspensionParameters(), 1.0)
    assert np.shape(h) == ()
    assert h == transmissibility(SuspensionParameters(), [1.0])[0]

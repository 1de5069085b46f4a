"""Each trend the paper states in its results (Figs. 3-8), as stated and no more."""

from __future__ import annotations

import numpy as np

from model import stiffness_sweep, transmissibility_sweep

F = np.geomspace(0.05, 10.0, 1500)  # the band the paper's figures show (nominal f0 = 1.78 Hz)


def test_fig3_smaller_alpha_lowers_equivalent_stiffness() -> None:
    sweep = stiffness_sweep("alpha", np.linspace(0.1, 2.0, 40))
    assert np.all(np.diff(sweep.stiffness_ratio) > 0)


def test_fig4_larger_beta1_raises_equivalent_stiffness() -> None:
    sweep = stiffness_sweep("beta1", np.linspace(0.0, 0.5, 40))
    assert np.all(np.diff(sweep.stiffness_ratio) > 0)


def test_fig5_beta2_raises_equivalent_stiffness_only_a_little_in_its_usual_range() -> None:
    values = np.linspace(2.0, 10.0, 41)
    ke = stiffness_sweep("beta2", values).stiffness_ratio
    assert np.all(np.diff(ke) > 0)
    elasticity_beta2 = np.gradient(np.log(ke), np.log(values))
    alpha = stiffness_sweep("alpha", 0.6 * np.array([0.99, 1.01])).stiffness_ratio
    elasticity_alpha = np.log(alpha[1] / alpha[0]) / np.log(1.01 / 0.99)
    assert np.all(elasticity_beta2 < 0.25)
    assert np.all(elasticity_beta2 < elasticity_alpha / 2)


def test_fig6_larger_alpha_gives_higher_natural_frequency_and_higher_peak() -> None:
    sweep = transmissibility_sweep("alpha", [0.3, 0.6, 1.0], F)
    assert np.all(np.diff(sweep.resonance_frequency_hz) > 0)
    assert np.all(np.diff(sweep.peak_transmissibility) > 0)
    # "slightly": the resonance moves by less than the volume ratio does
    ratio = sweep.resonance_frequency_hz[-1] / sweep.resonance_frequency_hz[0]
    assert ratio < 1.0 / 0.3


def test_fig7_larger_beta1_stiffens_attenuates_below_and_amplifies_at_and_above() -> None:
    sweep = transmissibility_sweep("beta1", [0.05, 0.1, 0.2], F)
    mag = np.abs(sweep.transmissibility)
    fr = sweep.resonance_frequency_hz
    assert np.all(np.diff(fr) > 0)
    for i in range(2):
        below = 0.9 * fr[i] > F
        at_and_above = fr[i + 1] <= F
        assert np.all(mag[i + 1, below] < mag[i, below])
        assert np.all(mag[i + 1, at_and_above] > mag[i, at_and_above])


def test_fig8_stiffer_rubber_spring_raises_resonance_slightly_and_trades_low_for_high() -> None:
    sweep = transmissibility_sweep("beta2", [2.0, 8.0], F)
    mag = np.abs(sweep.transmissibility)
    fr = sweep.resonance_frequency_hz
    assert 1.0 < fr[1] / fr[0] < 1.15
    below = 0.9 * fr[0] > F
    above = 1.1 * fr[1] < F
    assert np.all(mag[1, below] < mag[0, below])
    assert np.all(mag[1, above] > mag[0, above])


def test_peak_against_beta2_is_not_monotonic() -> None:
    peaks = transmissibility_sweep("beta2", np.geomspace(0.5, 20.0, 30), F).peak_transmissibility
    d = np.diff(peaks)
    assert np.any(d > 0) and np.any(d < 0)

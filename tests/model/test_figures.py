"""Resonance, peak, isolation and natural frequency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model import (
    ParameterArrays,
    SuspensionParameters,
    derived_figures,
    equivalent_stiffness,
    figures,
    isolation_frequency,
    natural_frequency,
    peak_transmissibility,
    resonance_frequency,
    transmissibility,
)
from tests.model.reference import exact_crossing, exact_resonance
from tests.strategies import log_uniform, suspension_parameters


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


# --- the closed-form search against brute force and 40-digit references ------------------


def _random_sets(seed: int, n: int) -> list[SuspensionParameters]:
    """Parameter sets over the fitting bounds: half with a negative ``beta1``, a quarter
    with heavy damping (``xi`` up to 100)."""
    rng = np.random.default_rng(seed)

    def log_uniform(lo: float, hi: float) -> float:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))

    sets = []
    for i in range(n):
        alpha = log_uniform(0.05, 20.0)
        floor = -alpha / (1.0 + alpha)
        beta1 = 0.9 * floor * float(rng.uniform()) if i % 2 else log_uniform(0.001, 5.0)
        xi_top = 100.0 if i % 4 == 3 else 5.0
        sets.append(
            SuspensionParameters(
                alpha=alpha,
                beta1=beta1,
                beta2=log_uniform(0.1, 100.0),
                xi1=log_uniform(0.001, xi_top),
                xi2=log_uniform(0.001, xi_top),
                mass=log_uniform(1000.0, 50000.0),
                stiffness=log_uniform(1e5, 1e7),
            )
        )
    return sets


#: Ill-conditioned quintics, where the eigenvalues of the companion matrix misplace the
#: peak (a nearly rigid rubber spring) or lose it (also a static stiffness of 1e-11 k),
#: so that the logarithmic safety grid has to find it; with the relative accuracy of the
#: resonance and isolation frequencies. The second peak exceeds 1 by 4e-10 only: so flat
#: that no search in double precision places it, or the crossing of 1, better than ~1e-5.
_EXTREME = [
    (
        SuspensionParameters(
            alpha=0.00407181192159741,
            beta1=9.7837986724998e-06,
            beta2=65015174.51400369,
            xi1=0.19610963291981673,
            xi2=1.7200616849240674e-05,
        ),
        1e-12,
    ),
    (
        SuspensionParameters(
            alpha=0.001955655131342112,
            beta1=-0.0019518380024196188,
            beta2=13872540.799669847,
            xi1=0.06751658490373856,
            xi2=1.7842716863785306e-05,
        ),
        1e-4,
    ),
]


def _top_hz(p: SuspensionParameters) -> float:
    """Above ``sqrt(2 (1 + beta1)) omega0`` the model cannot have ``|H| > 1`` [Hz]."""
    return math.sqrt(2.0 * (1.0 + p.beta1)) * p.natural_circular_frequency / (2 * math.pi)


def _brute_force_peak(p: SuspensionParameters, lo_hz: float) -> tuple[float, float, float]:
    """Largest ``|H|`` on 20 001 log-spaced frequencies up to the bound, and that maximum
    zoomed in three times (2 001 points around the best each time): ``(grid max, f, |H|)``."""
    f = np.geomspace(lo_hz, 1.01 * _top_hz(p), 20001)
    h = np.abs(transmissibility(p, f))
    grid_max = float(h.max())
    for _ in range(3):
        i = int(np.argmax(h))
        f = np.geomspace(f[max(i - 2, 0)], f[min(i + 2, f.size - 1)], 2001)
        h = np.abs(transmissibility(p, f))
    i = int(np.argmax(h))
    return grid_max, float(f[i]), float(h[i])


def _brute_force_crossing(p: SuspensionParameters, above_hz: float) -> float:
    """First frequency above ``above_hz`` where ``|H|`` falls through 1: the first of
    20 001 log-spaced points with ``|H| < 1``, then bisection with its predecessor [Hz]."""
    f = np.geomspace(above_hz, 1.01 * _top_hz(p), 20001)
    h = np.abs(transmissibility(p, f))
    j = int(np.argmax(h < 1.0))
    lo, hi = float(f[j - 1]), float(f[j])
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if abs(transmissibility(p, [mid])[0]) > 1.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _check_against_brute_force(p: SuspensionParameters) -> None:
    fr, peak, fi = resonance_frequency(p), peak_transmissibility(p), isolation_frequency(p)
    assert peak > 1.0 and 0.0 < fr < fi
    grid_max, f_best, h_best = _brute_force_peak(p, fr / 100.0)
    assert grid_max <= peak * (1 + 1e-12)
    assert h_best == pytest.approx(peak, rel=1e-12)
    # the maximum of |H| is flat: brute force locates it only to ~sqrt(eps / curvature)
    assert f_best == pytest.approx(fr, rel=1e-6)
    assert fi == pytest.approx(_brute_force_crossing(p, fr), rel=1e-12)


def test_agrees_with_a_brute_force_search_on_many_random_sets() -> None:
    for p in _random_sets(seed=20261212, n=300):
        _check_against_brute_force(p)


@pytest.mark.parametrize(("p", "rtol"), _EXTREME)
def test_ill_conditioned_sets_are_found_by_the_safety_grid(
    p: SuspensionParameters, rtol: float
) -> None:
    s = figures._series(p.alpha, p.beta1, p.beta2, p.xi1, p.xi2)
    _, accurate = figures._roots(figures._stationary_polynomial(s))
    assert not accurate  # so the grid, not the eigenvalues alone, decides
    fr, peak, fi = resonance_frequency(p), peak_transmissibility(p), isolation_frequency(p)
    grid_max, _, h_best = _brute_force_peak(p, fr / 100.0)
    assert grid_max <= peak * (1 + 1e-12)
    assert h_best == pytest.approx(peak, rel=1e-12)
    exact_fr, exact_peak = exact_resonance(p, fr)
    assert fr == pytest.approx(exact_fr, rel=rtol)
    assert peak == pytest.approx(exact_peak, rel=1e-12)
    assert fi == pytest.approx(exact_crossing(p, fi), rel=rtol)
    assert fi == pytest.approx(_brute_force_crossing(p, fr), rel=rtol)


@st.composite
def _heavily_damped(draw: st.DrawFn) -> SuspensionParameters:
    """Damping ratios up to 1e4, with any sign of ``beta1``: peaks that are low and broad."""
    p = draw(suspension_parameters())
    return p.with_values(xi1=draw(log_uniform(0.1, 1e4)), xi2=draw(log_uniform(0.1, 1e4)))


@settings(max_examples=40)
@given(st.one_of(suspension_parameters(), _heavily_damped()))
def test_figures_are_exact_to_40_digit_references(p: SuspensionParameters) -> None:
    fr, peak, fi = resonance_frequency(p), peak_transmissibility(p), isolation_frequency(p)
    # a peak above 1 and a crossing of 1 above it always exist (see model/figures.py)
    assert peak > 1.0 and 0.0 < fr < fi
    exact_fr, exact_peak = exact_resonance(p, fr)
    assert fr == pytest.approx(exact_fr, rel=1e-10)
    assert peak == pytest.approx(exact_peak, rel=1e-13)
    assert fi == pytest.approx(exact_crossing(p, fi), rel=1e-12)
    # it is the global maximum and the first crossing
    f = np.geomspace(fr / 100.0, 1.01 * _top_hz(p), 20001)
    h = np.abs(transmissibility(p, f))
    assert h.max() <= peak * (1 + 1e-12)
    between = (f > fr * (1 + 1e-9)) & (f < fi * (1 - 1e-9))
    assert np.all(h[between] > 1.0)


def test_every_figure_broadcasts_like_the_scalar_calls() -> None:
    batch = ParameterArrays.from_base(
        alpha=np.array([[0.3], [2.0]]), xi1=np.array([0.05, 0.2, 3.0]), beta1=-0.1
    )
    for fun in (resonance_frequency, peak_transmissibility, isolation_frequency):
        got = fun(batch)
        assert got.shape == (2, 3)
        for index in np.ndindex(2, 3):
            assert got[index] == fun(batch.item(index))
    # k_e does not depend on xi1: the broadcast shape of alpha, beta1, beta2
    natural = natural_frequency(batch)
    assert natural.shape == (2, 1)
    for index in np.ndindex(2, 3):
        assert natural[index[0], 0] == natural_frequency(batch.item(index))


def test_derived_figures_repeat_the_single_functions() -> None:
    p = SuspensionParameters(alpha=1.3, beta1=-0.2, xi2=0.05)
    d = derived_figures(p)
    assert d.equivalent_stiffness == equivalent_stiffness(p)
    assert d.natural_frequency_hz == natural_frequency(p)
    assert d.resonance_frequency_hz == pytest.approx(resonance_frequency(p), rel=1e-15)
    assert d.peak_transmissibility == peak_transmissibility(p)
    assert d.isolation_frequency_hz == pytest.approx(isolation_frequency(p), rel=1e-15)


@pytest.mark.parametrize(
    "extreme",
    [{"xi1": 1e-200, "xi2": 1e-200}, {"beta1": 1e40}],
    ids=["damping of 1e-200", "beta1 of 1e40"],
)
def test_figures_beyond_float_range_are_nan_not_an_exception(extreme: dict[str, float]) -> None:
    figures = derived_figures(SuspensionParameters().with_values(**extreme)).as_dict()
    assert math.isnan(figures["resonance_frequency_hz"])
    assert math.isnan(figures["peak_transmissibility"])

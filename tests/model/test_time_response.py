"""State-space realisation and time responses."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, signal

from model import (
    ParameterError,
    SuspensionParameters,
    simulate,
    sine_response,
    state_space,
    step_response,
    transmissibility,
)
from tests.model.reference import direct_solution


def test_realisation_is_strictly_proper_for_the_body_and_stable() -> None:
    ss = state_space(SuspensionParameters())
    assert ss.D[0, 0] == 0.0
    assert np.all(np.linalg.eigvals(ss.A).real < 0)


def test_node_outputs_match_the_direct_solution() -> None:
    p = SuspensionParameters()
    f = np.array([0.3, 1.2, 7.0])
    resp = state_space(p).frequency_response(f)
    for i, fi in enumerate(f):
        z, z1, z2, _ = direct_solution(p, fi)
        np.testing.assert_allclose(resp[:, i], [z, z1, z2], rtol=1e-10)


def test_steady_sine_response_has_the_amplitude_and_phase_of_h() -> None:
    p = SuspensionParameters()
    f = 1.2
    r = sine_response(p, f, amplitude_m=0.01, cycles=60, samples_per_cycle=200)
    tail = r.time_s > r.time_s[-1] - 10 / f  # last 10 cycles: transients have died out
    t, y = r.time_s[tail], r.body_m[tail]
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    (a, b), *_ = np.linalg.lstsq(basis, y, rcond=None)
    measured = (a + 1j * b) / 0.01  # z = Im(H e^{jwt}) * amplitude => a + jb = H * amplitude
    h = transmissibility(p, [f])[0]
    assert measured == pytest.approx(h, rel=1e-4)


def test_step_response_settles_at_the_step() -> None:
    r = step_response(SuspensionParameters(), duration_s=30.0, samples=6001, amplitude_m=0.02)
    assert r.body_m[-1] == pytest.approx(0.02, rel=1e-4)
    assert np.max(r.body_m) > 0.02  # underdamped: it overshoots
    assert r.force_n[-1] == pytest.approx(0.0, abs=1e-3)


def test_simulation_agrees_with_scipy_lsim() -> None:
    p = SuspensionParameters(alpha=1.3, xi1=0.4)
    t = np.linspace(0.0, 4.0, 1601)
    u = 0.01 * np.sin(7 * t) * np.exp(-t)
    ours = simulate(p, t, u)
    ss = state_space(p)
    _, y, _ = signal.lsim((ss.A, ss.B, ss.C, ss.D), u, t, interp=True)
    np.testing.assert_allclose(ours.body_m, y[:, 0], atol=1e-10)


def test_irregular_record_agrees_with_an_ode_solver() -> None:
    p = SuspensionParameters(alpha=1.3, xi1=0.4)
    rng = np.random.default_rng(3)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.002, 0.01, 400))])
    u = 0.01 * np.sin(7 * t)
    ours = simulate(p, t, u)
    ss = state_space(p)

    def rhs(time: float, x: np.ndarray) -> np.ndarray:
        return ss.A @ x + ss.B[:, 0] * np.interp(time, t, u)

    sol = integrate.solve_ivp(
        rhs, (0, t[-1]), np.zeros(4), t_eval=t, rtol=1e-10, atol=1e-13, max_step=0.002
    )
    np.testing.assert_allclose(ours.body_m, sol.y[0], atol=1e-8)


def test_bad_records_are_refused() -> None:
    p = SuspensionParameters()
    with pytest.raises(ParameterError, match="time_s: sample times must increase"):
        simulate(p, [0.0, 0.0, 1.0], [0, 0, 0])
    with pytest.raises(ParameterError, match="bogie_m: has shape"):
        simulate(p, [0.0, 1.0], [0.0])
    with pytest.raises(ParameterError, match="NaN"):
        simulate(p, [0.0, 1.0], [0.0, np.nan])


def test_body_response_of_a_long_record_is_the_simulation() -> None:
    """The sections of ``body_response`` against the step-by-step ``simulate``."""
    from model.time_response import body_response

    params = SuspensionParameters(alpha=1.2, xi2=0.5)
    rate = 3200.0
    rng = np.random.default_rng(9)
    bogie = signal.sosfilt(signal.butter(4, 12.0, fs=rate, output="sos"),
                           rng.standard_normal(4000))  # fmt: skip
    exact = simulate(params, np.arange(bogie.size) / rate, bogie).body_m
    fast = body_response(params, bogie, rate)
    np.testing.assert_allclose(fast, exact, rtol=0, atol=1e-5 * np.max(np.abs(exact)))
    with pytest.raises(ParameterError, match="sample_rate_hz"):
        body_response(params, bogie, 0.0)
    with pytest.raises(ParameterError, match="NaN"):
        body_response(params, np.r_[bogie, np.nan], rate)

"""Fixtures of the fitting tests: synthetic measurements with known truth."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from fitting import FitOptions, Measurement
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt
from model import SuspensionParameters, transmissibility

FREQ = np.geomspace(0.1, 10.0, 200)
#: The soft truth of the benchmark: long flat valleys, beta1 often on its bound.
SOFT = SuspensionParameters(alpha=0.3, beta1=0.05, beta2=8.0, xi1=0.1, xi2=0.15)
MakeMeasurement = Callable[..., Measurement]


@pytest.fixture
def make_measurement() -> MakeMeasurement:
    """Build a measurement of ``truth`` with log-normal magnitude and normal phase noise."""

    def make(
        truth: SuspensionParameters | None = None,
        *,
        noise: float = 0.0,
        phase_noise_deg: float = 0.0,
        complex_data: bool = True,
        seed: int = 0,
        sigma: float | None = None,
        frequency_hz: np.ndarray = FREQ,
    ) -> Measurement:
        p = SuspensionParameters() if truth is None else truth
        rng = np.random.default_rng(seed)
        h = transmissibility(p, frequency_hz)
        mag = np.abs(h) * np.exp(rng.normal(0.0, noise, frequency_hz.size)) if noise else np.abs(h)
        phase = None
        if complex_data:
            phase = np.angle(h) + (
                rng.normal(0.0, np.radians(phase_noise_deg), frequency_hz.size)
                if phase_noise_deg
                else 0.0
            )
        return Measurement.from_arrays(
            frequency_hz,
            magnitude=mag,
            phase_rad=phase,
            sigma=sigma,
            sigma_phase=None if sigma is None or not complex_data else np.radians(phase_noise_deg),
        )

    return make


#: Options of :func:`beta2_fixed_optimum`.
BETA2_FIXED = FitOptions(fixed={"beta2": 4.0})


def beta2_fixed_optimum(make_measurement: MakeMeasurement) -> tuple[Problem, np.ndarray, float]:
    """A weighted complex measurement of the nominal truth (1 % and 0.5 deg noise, seed 11),
    its problem with beta2 fixed at 4, the optimum (internal coordinates) and its cost."""
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=11, sigma=0.01)
    problem = Problem(m, mass=9600, stiffness=1.2e6, options=BETA2_FIXED)
    truth = problem.to_internal({"alpha": 0.6, "beta1": 0.1, "xi1": 0.2, "xi2": 0.3})
    U, cost, _ = batched_levenberg_marquardt(problem, truth[None, :], Budget(10_000, 10.0))
    return problem, U[0], float(cost[0])

"""Fixtures of the fitting tests: synthetic measurements with known truth."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from fitting import Measurement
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

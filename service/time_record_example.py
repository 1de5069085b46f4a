"""Synthetic time records of a suspension on a random track: ``airspring example --records``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import signal

from model import SuspensionParameters
from model.time_response import body_response

__all__ = ["write_records"]

#: Simulated this much finer than recorded: the simulation holds its input linear between
#: samples, an error of about (f / rate)^2 in |H|.
_OVERSAMPLE = 64


def write_records(
    path: Path,
    params: SuspensionParameters,
    *,
    duration_s: float = 300.0,
    sample_rate_hz: float = 50.0,
    noise: float = 0.002,
    seed: int = 0,
) -> Path:
    """Write ``time [s], bogie [m], body [m]`` of ``params`` driven by a random bogie.

    The bogie displacement is white noise through an 8th-order Butterworth
    low-pass at a quarter of ``sample_rate_hz`` (10 mm standard deviation
    before the filter); the body is ``model.time_response.body_response`` at
    64 times the rate, both then recorded at ``sample_rate_hz``; white noise of
    ``noise`` times the body's standard deviation is added to the body record.
    """
    rng = np.random.default_rng(seed)
    fine = sample_rate_hz * _OVERSAMPLE
    n = round(duration_s * fine)
    low_pass = signal.butter(8, sample_rate_hz / 4.0, fs=fine, output="sos")
    bogie = signal.sosfilt(low_pass, rng.standard_normal(n)) * 1e-2
    body = body_response(params, bogie, fine)
    bogie, body = bogie[::_OVERSAMPLE], body[::_OVERSAMPLE]
    body = body + noise * np.std(body) * rng.standard_normal(body.size)
    true = ", ".join(f"{k} = {v:g}" for k, v in params.dimensionless().items())
    lines = [
        "# synthetic time records of the bogie and the body, written by airspring example",
        f"# true parameters: {true}; mass = {params.mass:g} kg, stiffness = "
        f"{params.stiffness:g} N/m",
        f"# {duration_s:g} s at {sample_rate_hz:g} Hz; body noise {noise:g} of its standard "
        f"deviation; numpy default_rng({seed})",
        "time [s],bogie [m],body [m]",
    ]
    t = np.arange(bogie.size) / sample_rate_hz
    lines += [f"{a:.6f},{b:.8g},{c:.8g}" for a, b, c in zip(t, bogie, body, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path

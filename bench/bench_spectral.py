"""Transmissibility from time records: coverage of the stated errors, and speed.

Usage: python bench/bench_spectral.py [--seeds 40]
       (make bench runs it with the defaults)

1. Coverage: the nominal suspension driven by a random bogie displacement
   (white noise through an 8th-order Butterworth low-pass at 12 Hz), its body
   response from ``model.time_response.body_response`` at 3200 Hz (the
   simulation holds the input linear between samples: an error of about
   (f / rate)^2 in |H|, so it runs far finer than the record), both recorded
   at 50 Hz for 300 s, white noise of 0.2 % of the body's standard deviation
   added to the body record. ``fitting.estimate_transmissibility`` with its
   defaults (H1, Hann, 8 segments overlapping by half). Reported: the share of
   (seed, frequency) pairs where the true ln|H| and phase lie within the
   stated 95 % error bars (1.96 sd), overall and by band, with the binomial
   half-width counted over the seeds.
2. Speed: 10 minutes of two channels at 1 kHz (600 000 samples each), the
   median of 5 estimates with the defaults.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from scipy import signal

from fitting.spectral import estimate_transmissibility
from model import SuspensionParameters, transmissibility
from model.time_response import body_response

NOMINAL = SuspensionParameters()
SIM_RATE, DECIMATE, DURATION_S, NOISE = 3200.0, 64, 300.0, 0.002
BANDS = ((0.0, 1.0), (1.0, 2.0), (2.0, 5.0), (5.0, 10.0), (10.0, 25.0))


def _records(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = int(DURATION_S * SIM_RATE)
    low_pass = signal.butter(8, 12.0, fs=SIM_RATE, output="sos")
    bogie = signal.sosfilt(low_pass, rng.standard_normal(n)) * 1e-2
    body = body_response(NOMINAL, bogie, SIM_RATE)
    bogie, body = bogie[::DECIMATE], body[::DECIMATE]
    return bogie, body + NOISE * np.std(body) * rng.standard_normal(body.size)


def coverage(seeds: int) -> None:
    f_all, mag, phase = [], [], []
    for seed in range(seeds):
        m = estimate_transmissibility(*_records(seed), sample_rate_hz=SIM_RATE / DECIMATE)
        error = np.log(transmissibility(NOMINAL, m.frequency_hz) / m.complex_values)
        f_all.append(m.frequency_hz)
        mag.append(np.abs(error.real) <= 1.96 * m.sigma_log_magnitude)
        phase.append(np.abs(error.imag) <= 1.96 * m.sigma_phase)
    f, mag_in, phase_in = np.concatenate(f_all), np.concatenate(mag), np.concatenate(phase)
    half = 100 * 1.96 * math.sqrt(0.95 * 0.05 / seeds)
    print(f"## coverage of the stated 95 % errors ({seeds} seeds, {f.size} points; binomial "
          f"half-width over seeds +-{half:.1f} points)")  # fmt: skip
    print(
        f"all frequencies: ln|H| {100 * mag_in.mean():.1f} %, phase {100 * phase_in.mean():.1f} %"
    )
    for low, high in BANDS:
        sel = (f >= low) & (f < high)
        mag_share, phase_share = 100 * mag_in[sel].mean(), 100 * phase_in[sel].mean()
        print(f"  {low:4.1f}-{high:4.1f} Hz ({sel.sum():5d} points): ln|H| {mag_share:5.1f} %, "
              f"phase {phase_share:5.1f} %")  # fmt: skip


def speed() -> None:
    rng = np.random.default_rng(0)
    n = 600_000
    bogie = signal.sosfilt(signal.butter(8, 20.0, fs=1000.0, output="sos"), rng.standard_normal(n))
    body = body_response(NOMINAL, bogie, 1000.0) + 1e-4 * rng.standard_normal(n)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        m = estimate_transmissibility(bogie, body, sample_rate_hz=1000.0)
        times.append(time.perf_counter() - t0)
    median_ms = 1e3 * statistics.median(times)
    print(f"\n## speed: 10 min of two channels at 1 kHz ({n} samples each): median "
          f"{median_ms:.0f} ms of 5 (target <= 500 ms); {m.n_points} points")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=40)
    args = parser.parse_args()
    coverage(args.seeds)
    speed()


if __name__ == "__main__":
    main()

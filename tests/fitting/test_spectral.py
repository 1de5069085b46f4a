"""The transmissibility estimated from time records, against the model's own time response."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from fitting import identify
from fitting.spectral import effective_averages, estimate_transmissibility
from model import SuspensionParameters, transmissibility
from model.errors import MeasurementError, OptionError
from model.names import DIMENSIONLESS_NAMES
from model.time_response import body_response

NOMINAL = SuspensionParameters()
#: Simulated at 3200 Hz, recorded at 50 Hz: the simulation holds its input linear between
#: samples (an error of (f / rate)^2 in |H|), so it runs far finer than the record, with
#: the input kept below 12 Hz (no aliasing at 50 Hz).
SIM_RATE, DECIMATE = 3200.0, 64


def _records(seed: int, duration_s: float = 300.0, noise: float = 0.002) -> tuple:
    rng = np.random.default_rng(seed)
    n = int(duration_s * SIM_RATE)
    bogie = signal.sosfilt(signal.butter(8, 12.0, fs=SIM_RATE, output="sos"),
                           rng.standard_normal(n)) * 1e-2  # fmt: skip
    body = body_response(NOMINAL, bogie, SIM_RATE)
    bogie, body = bogie[::DECIMATE], body[::DECIMATE]
    return bogie, body + noise * np.std(body) * rng.standard_normal(body.size)


@pytest.fixture(scope="module")
def estimates() -> list:
    return [
        estimate_transmissibility(*_records(seed), sample_rate_hz=SIM_RATE / DECIMATE)
        for seed in range(4)
    ]


def test_the_stated_errors_hold_the_true_transmissibility_at_their_rate(estimates: list) -> None:
    inside_mag, inside_phase = [], []
    for m in estimates:
        error = np.log(transmissibility(NOMINAL, m.frequency_hz) / m.complex_values)
        inside_mag.append(np.abs(error.real) <= 1.96 * m.sigma_log_magnitude)
        inside_phase.append(np.abs(error.imag) <= 1.96 * m.sigma_phase)
    # the benchmark measures the rate over more seeds (docs/benchmarks.md); here a wide band
    assert 0.88 <= np.mean(np.concatenate(inside_mag)) <= 0.99
    assert 0.88 <= np.mean(np.concatenate(inside_phase)) <= 0.99
    notes = estimates[0].notes
    assert "26.6 effective averages" in notes[0] and "every second bin from 0.1953" in notes[1]


def test_identification_from_time_records_holds_the_truth(estimates: list) -> None:
    result = identify(estimates[0], mass=NOMINAL.mass, stiffness=NOMINAL.stiffness)
    for name in DIMENSIONLESS_NAMES:
        low, high = result.parameters[name].ci95
        assert low <= getattr(NOMINAL, name) <= high, name


def test_a_delay_is_a_negative_phase_in_the_exp_j_omega_t_convention() -> None:
    """The body a pure delay of the bogie: H = exp(-j omega tau), not its conjugate."""
    rng = np.random.default_rng(3)
    x = rng.standard_normal(20_000)
    delay = 5  # samples at 100 Hz: 50 ms
    m = estimate_transmissibility(x[delay:], x[:-delay], sample_rate_hz=100.0)
    expected = -2 * np.pi * m.frequency_hz * 0.05
    np.testing.assert_allclose(m.phase_rad, expected, atol=0.02)
    np.testing.assert_allclose(m.magnitude, 1.0, atol=0.02)


def test_h2_is_unbiased_by_noise_on_the_bogie_signal_where_h1_is_not() -> None:
    bogie, body = _records(7, duration_s=120.0, noise=0.0)
    noisy = bogie + 0.5 * np.std(bogie) * np.random.default_rng(8).standard_normal(bogie.size)
    h1 = estimate_transmissibility(noisy, body, sample_rate_hz=50.0)
    h2 = estimate_transmissibility(noisy, body, sample_rate_hz=50.0, estimator="H2")
    low = (h1.frequency_hz > 0.3) & (h1.frequency_hz < 3.0)
    truth = np.abs(transmissibility(NOMINAL, h1.frequency_hz[low]))
    assert np.median(h1.magnitude[low] / truth) < 0.95  # biased low by the noise power
    assert np.median(h2.magnitude[low] / truth) == pytest.approx(1.0, abs=0.03)


def test_time_column_or_sample_rate_give_the_same_estimate() -> None:
    bogie, body = _records(2, duration_s=60.0)
    by_rate = estimate_transmissibility(bogie, body, sample_rate_hz=50.0, segment_s=10.0)
    t = np.arange(bogie.size) / 50.0
    by_time = estimate_transmissibility(bogie, body, time_s=t, segment_s=10.0)
    np.testing.assert_allclose(by_rate.magnitude, by_time.magnitude, rtol=1e-12)
    # resolution 1 / 10 s; every second bin kept
    assert by_rate.frequency_hz[1] - by_rate.frequency_hz[0] == pytest.approx(0.2)


def test_effective_averages_are_the_variance_of_welch_estimates_of_white_noise() -> None:
    """Independent check: the spread of 2000 Welch estimates of white noise's spectrum."""
    rng = np.random.default_rng(11)
    noise = rng.standard_normal((2000, 17 * 128))
    _, psd = signal.welch(noise, nperseg=256, noverlap=128, window="hann", axis=-1)
    bins = psd[:, 20:100]  # away from 0 and Nyquist
    measured = 1.0 / np.mean(np.var(bins, axis=0) / np.mean(bins, axis=0) ** 2)
    predicted = effective_averages(signal.get_window("hann", 256), 128, 16)
    assert measured == pytest.approx(predicted, rel=0.03)
    assert predicted == pytest.approx(16 / (1 + 2 * (15 / 16) / 36), rel=1e-9)  # rho = 1/6
    assert effective_averages(signal.get_window("hann", 256), 256, 10) == 10


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"body": np.ones(999)}, MeasurementError, "999 body samples for 1000"),
        ({"bogie": np.r_[np.ones(10), np.nan, np.ones(989)]}, MeasurementError, "sample 10"),
        ({"time_s": np.r_[np.arange(500), np.arange(500) + 502.0] / 100.0,
          "sample_rate_hz": None}, MeasurementError, "not evenly spaced"),
        ({"time_s": np.arange(1000) / 100.0}, OptionError, "one of the two"),
        ({"segment_s": 0.05}, OptionError, "16 samples"),
        ({"segment_s": float("nan")}, OptionError, "give 16 samples up to"),
        ({"sample_rate_hz": 1e308, "segment_s": 10.0}, OptionError, "give 16 samples up to"),
        ({"overlap": 0.95}, OptionError, "overlap <= 0.9"),
        ({"bogie": np.ones(100), "body": np.ones(100)}, MeasurementError, "too few"),
        ({"time_s": [0.0], "sample_rate_hz": None, "bogie": [1.0], "body": [1.0],
          "segment_s": 1.0}, MeasurementError, "finite and increase"),
        ({"overlap": 1.0}, OptionError, "overlap <= 0.9"),
        ({"estimator": "H3"}, OptionError, "H1, H2"),
    ],
)  # fmt: skip
def test_bad_records_and_options_say_what_is_wrong(
    kwargs: dict, error: type[Exception], words: str
) -> None:
    rng = np.random.default_rng(0)
    args = {"bogie": rng.standard_normal(1000), "body": rng.standard_normal(1000),
            "sample_rate_hz": 100.0} | kwargs  # fmt: skip
    with pytest.raises(error, match=words):
        estimate_transmissibility(args.pop("bogie"), args.pop("body"), **args)


def test_times_rounded_as_written_are_evenly_spaced_all_the_same() -> None:
    x = np.random.default_rng(2).standard_normal(3000)
    t = np.round(np.arange(3000) / 3000.0, 4)  # 3 kHz written with 4 decimals
    m = estimate_transmissibility(x, x, time_s=t)
    assert m.frequency_hz[1] - m.frequency_hz[0] == pytest.approx(2 * 3000.0 / 256, rel=1e-3)


def test_unrelated_records_are_refused_saying_to_check_the_channels() -> None:
    rng = np.random.default_rng(1)
    with pytest.raises(MeasurementError, match="check the channels"):
        estimate_transmissibility(
            rng.standard_normal(4000), rng.standard_normal(4000), sample_rate_hz=100.0
        )

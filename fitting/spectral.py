"""The transmissibility estimated from time records of the bogie and the body.

Welch's method (:func:`scipy.signal.csd` and :func:`scipy.signal.welch`):
the records are cut into segments of ``segment_s`` overlapping by
``overlap``, each tapered by a Hann window; the auto- and cross-spectra are
averaged over the segments. With ``x`` the bogie and ``y`` the body record and
scipy's ``Pxy = E[conj(X) Y]``,

* H1 = Pxy / Pxx (the default: unbiased by noise on the body signal),
* H2 = Pyy / Pyx (unbiased by noise on the bogie signal),

both in this project's ``exp(j omega t)`` convention (a lag is a negative
phase), and the coherence ``gamma^2 = |Pxy|^2 / (Pxx Pyy)``. The random error
of either estimate (Bendat & Piersol, Random Data, eq. 9.90) is
``sd(ln|H|) = sd(phase) = sqrt((1 - gamma^2) / (2 n gamma^2))`` with ``n`` the
number of averages: here the effective number, smaller than the segments'
count when they overlap (Welch's variance ratio for the window, computed from
its correlation at the segment shifts). That noise model is the one of
:class:`~fitting.measurement.Measurement` for a coherence column, so the
estimate is a measurement that :func:`~fitting.identify` weights as it is.

The estimate keeps every second frequency bin (neighbours of a Hann-windowed
estimate are correlated, 0.44; every second bin 0.03), from bin 4
(``4 / segment_s`` Hz; the lowest bins of a Hann window leak the mean and the
drift) to the last where the coherence reaches ``min_coherence``, and says so
in its notes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy import signal

from fitting.measurement import MAX_POINTS, Measurement
from model.errors import MeasurementError, OptionError

__all__ = [
    "DEFAULT_MIN_COHERENCE",
    "DEFAULT_OVERLAP",
    "MAX_OVERLAP",
    "MAX_SAMPLES",
    "SpectralOptions",
    "default_segment_samples",
    "effective_averages",
    "estimate_transmissibility",
]

FloatArray = npt.NDArray[np.float64]

#: Overlap of neighbouring segments [-] (Hann, 50 %: Welch's usual choice).
DEFAULT_OVERLAP = 0.5
#: Coherence below which the highest frequencies are left out [-].
DEFAULT_MIN_COHERENCE = 0.5
#: Most samples per record (two hours at 1 kHz).
MAX_SAMPLES = 7_200_000
#: Largest overlap of neighbouring segments [-]: beyond, more segments add no averages
#: and cost time and memory in proportion.
MAX_OVERLAP = 0.9
#: The default segment cuts the record into at least this many (8-15 segments of a
#: power of two of samples; 15-29 at 50 % overlap).
_DEFAULT_SEGMENTS = 8
#: Fewest samples of a record (8 segments of 16).
_MIN_RECORD = 128
#: Lowest bin kept: below, the window's main lobe reaches the mean and the drift.
_FIRST_BIN = 4
#: Bins kept: every second. Neighbouring bins of a Hann-windowed estimate are correlated
#: (0.44: the window's squared spectrum at one bin over its value at none, squared), every
#: second one nearly not (0.03); the fit takes its points as independent.
_BIN_STEP = 2


@dataclass(frozen=True)
class SpectralOptions:
    """How time records become a transmissibility (:func:`estimate_transmissibility`).

    Attributes
    ----------
    sample_rate_hz : float, optional
        Samples per second [Hz], for records without a time column.
    segment_s : float, optional
        Segment length [s]; default: a power of two of samples, 8 to 15 per record.
    overlap : float
        Overlap of neighbouring segments [-], default 0.5, at most 0.9.
    estimator : {"H1", "H2"}
        The estimator, default H1.
    """

    sample_rate_hz: float | None = None
    segment_s: float | None = None
    overlap: float = DEFAULT_OVERLAP
    estimator: Literal["H1", "H2"] = "H1"

    def given(self) -> list[str]:
        """The options set to other than their defaults, by name."""
        return [k for k, v in vars(self).items() if v != getattr(SpectralOptions, k, None)]


def _rate(time_s: npt.ArrayLike | None, sample_rate_hz: float | None, n: int) -> float:
    """The sample rate given, or that of evenly spaced sample times [Hz]."""
    if (time_s is None) == (sample_rate_hz is None):
        raise OptionError("sample_rate_hz", "give time_s or sample_rate_hz, one of the two")
    if sample_rate_hz is not None:
        rate = float(sample_rate_hz)
        if not (math.isfinite(rate) and rate > 0):
            raise OptionError("sample_rate_hz", f"must be positive, got {sample_rate_hz!r}")
        return rate
    t = np.asarray(time_s, dtype=np.float64)
    if t.shape != (n,):
        raise MeasurementError(f"{t.size} times for {n} samples", column="time")
    if n < 2 or not np.all(np.isfinite(t)) or not t[-1] > t[0]:
        raise MeasurementError("the times must be finite and increase", column="time")
    dt = (t[-1] - t[0]) / (n - 1)
    # times as written (rounded to a few decimals) stray from the grid by less than a step
    off = np.abs(t - (t[0] + dt * np.arange(n))) > 0.25 * dt
    if np.any(off):
        k = int(np.argmax(off))
        raise MeasurementError(
            f"the samples are not evenly spaced: sample {k} at {t[k]:.6g} s, {dt:.6g} s steps "
            "from the first put it elsewhere; resample the record, or give sample_rate_hz",
            column="time", index=k,
        )  # fmt: skip
    return float(1.0 / dt)


def _signal(name: str, values: npt.ArrayLike) -> FloatArray:
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1:
        raise MeasurementError("give a one-dimensional record", column=name)
    if x.size > MAX_SAMPLES:
        raise MeasurementError(f"{x.size} samples; at most {MAX_SAMPLES}", column=name)
    bad = ~np.isfinite(x)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise MeasurementError(f"sample {k} is not finite", column=name, index=k)
    return x


def default_segment_samples(n: int) -> int:
    """Samples per segment by default: the largest power of two that cuts ``n`` samples
    into at least 8 segments."""
    return 1 << max((n // _DEFAULT_SEGMENTS).bit_length() - 1, 0)


def effective_averages(window: FloatArray, step: int, segments: int) -> float:
    """The number of independent averages that ``segments`` overlapping segments give.

    Welch's variance ratio: ``n_eff = K / (1 + 2 sum_m (1 - m/K) rho(m step)^2)``, with
    ``rho(s) = sum w_t w_{t+s} / sum w_t^2`` the window's correlation at a shift ``s``.
    """
    w = np.asarray(window, dtype=np.float64)
    total = 0.0
    for m in range(1, segments):
        shift = m * step
        if shift >= w.size:
            break
        rho = float(np.dot(w[:-shift], w[shift:]) / np.dot(w, w))
        total += (1.0 - m / segments) * rho**2
    return segments / (1.0 + 2.0 * total)


def _segment(segment_s: float | None, rate: float, n: int) -> int:
    """Samples per segment: the default for ``n`` samples, or ``segment_s`` at ``rate``."""
    if segment_s is None:
        if n < _MIN_RECORD:
            raise MeasurementError(
                f"the records hold {n} samples: too few to estimate a transmissibility (at "
                f"least {_MIN_RECORD}); record longer"
            )
        return default_segment_samples(n)
    samples = float(segment_s) * rate
    if not (math.isfinite(samples) and 16 <= samples <= n):
        raise OptionError(
            "segment_s",
            f"{segment_s!r} s is {samples:.6g} samples at {rate:.6g} Hz; give 16 samples up to "
            f"the record's {n}",
        )
    return round(samples)


def _check_options(overlap: float, estimator: str, min_coh: float) -> None:
    if not (0.0 <= overlap <= MAX_OVERLAP):
        raise OptionError(
            "overlap", f"give 0 <= overlap <= {MAX_OVERLAP:g} (more averages nothing more), "
            f"got {overlap!r}"
        )  # fmt: skip
    if estimator not in ("H1", "H2"):
        raise OptionError("estimator", f"choose from H1, H2; got {estimator!r}")
    if not (0.0 <= min_coh < 1.0):
        raise OptionError("min_coherence", f"give 0 <= min_coherence < 1, got {min_coh!r}")


def estimate_transmissibility(
    bogie: npt.ArrayLike,
    body: npt.ArrayLike,
    *,
    time_s: npt.ArrayLike | None = None,
    sample_rate_hz: float | None = None,
    segment_s: float | None = None,
    overlap: float = DEFAULT_OVERLAP,
    estimator: Literal["H1", "H2"] = "H1",
    min_coherence: float = DEFAULT_MIN_COHERENCE,
    max_points: int = MAX_POINTS,
) -> Measurement:
    """The transmissibility body/bogie of two time records, with its coherence and errors.

    Parameters
    ----------
    bogie, body : array_like
        The records: the same quantity (displacement, velocity or acceleration)
        in the same unit [any].
    time_s : array_like, optional
        Sample times [s], evenly spaced; or give ``sample_rate_hz``.
    sample_rate_hz : float, optional
        Samples per second [Hz].
    segment_s : float, optional
        Length of a segment [s] (resolution ``1 / segment_s`` Hz). Default: the
        largest power of two of samples that cuts the record into at least 8
        segments (8 to 15 of them).
    overlap : float
        Overlap of neighbouring segments [-], default 0.5, at most 0.9.
    estimator : {"H1", "H2"}
        H1 (default; noise on the body signal) or H2 (noise on the bogie signal).
    min_coherence : float
        The highest frequencies kept are those up to the last where the
        coherence reaches it [-], default 0.5.
    max_points : int
        Most frequencies the estimate may hold.

    Returns
    -------
    Measurement
        Frequencies [Hz], modulus and phase, coherence and the standard
        deviations it implies with the effective number of averages; the notes
        say the segments, the averages and the band kept.

    Raises
    ------
    MeasurementError
        Records of unequal length, not finite, too long, or unevenly sampled
        (naming the column and sample).
    OptionError
        A segment, overlap, estimator or coherence threshold refused.
    """
    x, y = _signal("bogie", bogie), _signal("body", body)
    if x.size != y.size:
        raise MeasurementError(f"{y.size} body samples for {x.size} bogie samples", column="body")
    rate = _rate(time_s, sample_rate_hz, x.size)
    segment = _segment(segment_s, rate, x.size)
    _check_options(overlap, estimator, min_coherence)
    spectra = _spectra(x, y, rate, segment, overlap)
    return _measurement(spectra, segment / rate, estimator, min_coherence, max_points)


@dataclass(frozen=True)
class _Spectra:
    f: FloatArray
    pxx: FloatArray
    pyy: FloatArray
    pxy: npt.NDArray[np.complex128]
    averages: float
    segments: int


def _spectra(x: FloatArray, y: FloatArray, rate: float, segment: int, overlap: float) -> _Spectra:
    step = segment - round(overlap * segment)
    step = max(step, 1)
    kwargs = {"fs": rate, "window": "hann", "nperseg": segment, "noverlap": segment - step,
              "detrend": "constant"}  # fmt: skip
    f, pxx = signal.welch(x, **kwargs)
    _, pyy = signal.welch(y, **kwargs)
    _, pxy = signal.csd(x, y, **kwargs)
    segments = 1 + (x.size - segment) // step
    n_eff = effective_averages(signal.get_window("hann", segment), step, segments)
    return _Spectra(f, pxx, pyy, pxy, n_eff, segments)


def _measurement(
    s: _Spectra, segment_s: float, estimator: str, min_coherence: float, max_points: int
) -> Measurement:
    with np.errstate(divide="ignore", invalid="ignore"):
        h = s.pxy / s.pxx if estimator == "H1" else s.pyy / np.conj(s.pxy)
        coherence = np.abs(s.pxy) ** 2 / (s.pxx * s.pyy)
    usable = np.isfinite(h) & (np.abs(h) > 0) & np.isfinite(coherence) & (coherence > 0)
    high = np.flatnonzero(usable & (coherence >= min_coherence))
    if high.size == 0 or high[-1] < _FIRST_BIN:
        raise MeasurementError(
            f"the coherence never reaches {min_coherence:g} above {_FIRST_BIN / segment_s:.3g} "
            "Hz: the records are not related by a transmissibility (or are noise); check the "
            "channels and their order (bogie, then body)"
        )
    keep = np.arange(_FIRST_BIN, high[-1] + 1, _BIN_STEP)
    keep = keep[usable[keep]]
    notes = (
        f"estimated ({estimator}, Welch, Hann) from {s.segments} segments of {segment_s:.6g} s: "
        f"{s.averages:.1f} effective averages, resolution {1 / segment_s:.4g} Hz",
        f"kept every second bin from {s.f[keep[0]]:.4g} to {s.f[keep[-1]]:.4g} Hz: from "
        f"{_FIRST_BIN} / segment to the last frequency where the coherence reaches "
        f"{min_coherence:g}",
    )
    m = Measurement.from_arrays(
        s.f[keep], real=h[keep].real, imag=h[keep].imag,
        coherence=np.minimum(coherence[keep], 1.0), averages=s.averages, max_points=max_points,
    )  # fmt: skip
    return replace(m, notes=(*notes, *m.notes))

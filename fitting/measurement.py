"""A measured transmissibility and its noise model.

A :class:`Measurement` holds frequencies [Hz] (sorted, distinct, positive), the
modulus of ``H`` and, for complex data, its phase [rad] (``exp(j omega t)``
convention, unwrapped), with the standard deviations that weight the fit.

Noise model (all standard deviations are of the *logarithm* of ``H``):

* ``sigma`` given: the standard deviation of ``ln|H|`` (a relative magnitude
  error: 0.01 is 1 %), per point. The phase standard deviation [rad] is
  ``sigma_phase`` when given, else equal to ``sigma`` (for small circular
  complex noise the errors of ``ln|H|`` and of the phase are equal).
* ``coherence`` ``gamma^2`` given, with ``n`` averages: the standard random error
  of an H1 estimate (Bendat & Piersol),
  ``sd(ln|H|) = sd(phase) = sqrt((1 - gamma^2) / (2 n gamma^2))``.
  ``n`` comes from an ``averages`` column or argument; the default is
  :data:`DEFAULT_AVERAGES`, and a note says it was assumed. A coherence of 1
  gives a floor of :data:`MIN_SIGMA`.
* neither: all points weigh the same and the noise level is estimated from
  the residuals of the fit; standard errors scale with it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from model.errors import MeasurementError

__all__ = ["DEFAULT_AVERAGES", "MAX_POINTS", "MIN_SIGMA", "Measurement"]

FloatArray = npt.NDArray[np.float64]

#: Number of averages assumed for a coherence column without one.
DEFAULT_AVERAGES = 16
#: Smallest standard deviation of ``ln|H|`` a weight may imply.
MIN_SIGMA = 1e-4
#: Largest number of frequency points a measurement may have.
MAX_POINTS = 100_000


def _array(name: str, values: Any) -> FloatArray:
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeasurementError(f"must be a list of numbers ({exc})", column=name) from exc
    if arr.ndim != 1:
        raise MeasurementError("must be a one-dimensional list of numbers", column=name)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise MeasurementError(
            f"value at index {bad[0]} is {float(arr[bad[0]])}; NaN and infinity are not allowed",
            column=name,
            index=int(bad[0]),
        )
    return arr


@dataclass(frozen=True)
class Measurement:
    """A measured transmissibility ``H_z`` (car body over bogie displacement).

    Build it with :meth:`from_arrays` or :func:`fitting.read_measurement`,
    which validate; the fields are then consistent.

    Attributes
    ----------
    frequency_hz : ndarray
        Frequencies [Hz], strictly increasing, positive.
    magnitude : ndarray
        ``|H|`` [-], positive.
    phase_rad : ndarray or None
        Unwrapped phase of ``H`` [rad] (a lag is negative); None for
        magnitude-only data.
    sigma_log_magnitude : ndarray or None
        Standard deviation of ``ln|H|`` per point [-]; None when unknown.
    sigma_phase : ndarray or None
        Standard deviation of the phase per point [rad]; None when unknown or
        when there is no phase.
    coherence : ndarray or None
        Coherence ``gamma^2`` [-], if it was given.
    notes : tuple of str
        What was done to the data on the way in (sorting, assumed averages).
    sha256 : str
        Hash of the source bytes (or of the arrays), for provenance.
    """

    frequency_hz: FloatArray
    magnitude: FloatArray
    phase_rad: FloatArray | None = None
    sigma_log_magnitude: FloatArray | None = None
    sigma_phase: FloatArray | None = None
    coherence: FloatArray | None = None
    notes: tuple[str, ...] = ()
    sha256: str = ""
    source_rows: FloatArray | None = field(default=None, repr=False)

    @property
    def n_points(self) -> int:
        """Number of frequency points."""
        return int(self.frequency_hz.size)

    @property
    def has_phase(self) -> bool:
        """Whether the measurement is complex (magnitude and phase)."""
        return self.phase_rad is not None

    @property
    def noise_known(self) -> bool:
        """Whether standard deviations were given (sigma or coherence)."""
        return self.sigma_log_magnitude is not None

    @property
    def complex_values(self) -> npt.NDArray[np.complex128]:
        """``H`` as complex numbers (phase 0 for magnitude-only data)."""
        phase = self.phase_rad if self.phase_rad is not None else np.zeros_like(self.magnitude)
        return np.asarray(self.magnitude * np.exp(1j * phase), dtype=np.complex128)

    @classmethod
    def from_arrays(
        cls,
        frequency_hz: npt.ArrayLike,
        *,
        magnitude: npt.ArrayLike | None = None,
        magnitude_db: npt.ArrayLike | None = None,
        real: npt.ArrayLike | None = None,
        imag: npt.ArrayLike | None = None,
        phase_deg: npt.ArrayLike | None = None,
        phase_rad: npt.ArrayLike | None = None,
        coherence: npt.ArrayLike | None = None,
        averages: npt.ArrayLike | float | None = None,
        sigma: npt.ArrayLike | float | None = None,
        sigma_phase: npt.ArrayLike | float | None = None,
        min_points: int = 10,
        rows: npt.ArrayLike | None = None,
        sha256: str | None = None,
    ) -> Measurement:
        """Validate arrays and build a measurement.

        Parameters
        ----------
        frequency_hz : array_like
            Frequencies [Hz], positive and distinct; unsorted input is sorted
            (with a note).
        magnitude, magnitude_db : array_like, optional
            ``|H|`` [-] or ``20 log10 |H|`` [dB]; exactly one of these, or
            ``real`` with ``imag``.
        real, imag : array_like, optional
            Real and imaginary part of ``H`` [-].
        phase_deg, phase_rad : array_like, optional
            Phase of ``H`` [deg] or [rad] (a lag is negative); unwrapped here.
        coherence : array_like, optional
            Coherence ``gamma^2`` in [0, 1] [-].
        averages : array_like or float, optional
            Number of averages behind the coherence (default
            :data:`DEFAULT_AVERAGES`).
        sigma : array_like or float, optional
            Standard deviation of ``ln|H|`` [-].
        sigma_phase : array_like or float, optional
            Standard deviation of the phase [rad].
        min_points : int
            Fewest points accepted (the fitting asks for twice its free
            parameters).
        rows : array_like, optional
            Source line number of each point, for error messages.
        sha256 : str, optional
            Hash of the source; computed from the arrays when omitted.

        Raises
        ------
        MeasurementError
            Naming the field (and the row, when known) and what is wrong.
        """
        f = _array("frequency_hz", frequency_hz)
        n = f.size
        if n == 0:
            raise MeasurementError("no points", column="frequency_hz")
        row_numbers = None if rows is None else np.asarray(rows, dtype=np.float64)

        def where(i: int) -> dict[str, Any]:
            """The location of point ``i``: its source row when known, else its index."""
            if row_numbers is not None:
                return {"row": int(row_numbers[i])}
            return {"index": i}

        def at(i: int) -> str:
            return "" if row_numbers is not None else f" at index {i}"

        def refuse(
            bad_mask: npt.NDArray[np.bool_], column: str, what: str, values: FloatArray
        ) -> None:
            """Raise for the first point where ``bad_mask`` holds: ``what``, got the value."""
            bad = np.flatnonzero(bad_mask)
            if bad.size:
                i = int(bad[0])
                raise MeasurementError(
                    f"{what}, got {float(values[i]):g}{at(i)}", column=column, **where(i)
                )

        if n > MAX_POINTS:
            raise MeasurementError(
                f"{n} points; at most {MAX_POINTS} are accepted", column="frequency_hz"
            )

        def same_length(name: str, arr: FloatArray) -> FloatArray:
            if arr.size != n:
                raise MeasurementError(
                    f"has {arr.size} values but frequency_hz has {n}", column=name
                )
            return arr

        def maybe(name: str, values: Any) -> FloatArray | None:
            if values is None:
                return None
            arr = np.asarray(values, dtype=object)
            if arr.ndim == 0:
                return same_length(name, np.full(n, _array(name, [values])[0]))
            return same_length(name, _array(name, values))

        refuse(f <= 0, "frequency_hz", "frequency must be positive", f)

        given = [
            k
            for k, v in (("magnitude", magnitude), ("magnitude_db", magnitude_db), ("real", real))
            if v is not None
        ]
        if (real is None) != (imag is None):
            raise MeasurementError("real and imag must be given together", column="real/imag")
        if len(given) != 1:
            raise MeasurementError(
                "give exactly one of magnitude, magnitude_db, or real with imag"
                + (f" (got {', '.join(given)})" if given else ""),
                column="magnitude",
            )
        phase: FloatArray | None = None
        if phase_deg is not None and phase_rad is not None:
            raise MeasurementError("give phase_deg or phase_rad, not both", column="phase")
        if real is not None:
            if phase_deg is not None or phase_rad is not None:
                raise MeasurementError(
                    "real/imag already carry the phase; do not give a phase too", column="phase"
                )
            re = maybe("real", real)
            im = maybe("imag", imag)
            assert re is not None and im is not None
            mag = np.hypot(re, im)
            name = "real/imag"
            raw_phase = np.arctan2(im, re)
            phase = raw_phase
        elif magnitude_db is not None:
            db = maybe("magnitude_db", magnitude_db)
            assert db is not None
            mag = 10.0 ** (db / 20.0)
            name = "magnitude_db"
        else:
            m = maybe("magnitude", magnitude)
            assert m is not None
            mag = m
            name = "magnitude"
        refuse(mag <= 0, name, "|H| must be positive", mag)
        if phase_deg is not None:
            ph = maybe("phase_deg", phase_deg)
            assert ph is not None
            phase = np.radians(ph)
        elif phase_rad is not None:
            phase = maybe("phase_rad", phase_rad)

        coh = maybe("coherence", coherence)
        if coh is not None:
            refuse((coh < 0) | (coh > 1), "coherence", "coherence must lie in [0, 1]", coh)
            bad = np.flatnonzero(coh == 0)
            if bad.size:
                i = int(bad[0])
                raise MeasurementError(
                    f"coherence is 0{at(i)}: the point carries no information; remove it",
                    column="coherence",
                    **where(i),
                )
        sig = maybe("sigma", sigma)
        if sig is not None:
            refuse(sig <= 0, "sigma", "sigma must be positive", sig)
        sig_ph = maybe("sigma_phase", sigma_phase)
        if sig_ph is not None:
            if phase is None:
                raise MeasurementError("sigma_phase given without a phase", column="sigma_phase")
            refuse(sig_ph <= 0, "sigma_phase", "sigma_phase must be positive", sig_ph)
        if sig is not None and coh is not None:
            raise MeasurementError(
                "give sigma or coherence, not both: each defines the weights", column="sigma"
            )
        notes: list[str] = []
        if coh is not None:
            if averages is None:
                navg = np.full(n, float(DEFAULT_AVERAGES))
                notes.append(
                    f"coherence given without the number of averages; {DEFAULT_AVERAGES} assumed"
                )
            else:
                navg_arr = maybe("averages", averages)
                assert navg_arr is not None
                navg = navg_arr
                refuse(navg < 1, "averages", "averages must be at least 1", navg)
            sig = np.maximum(np.sqrt((1.0 - coh) / (2.0 * navg * coh)), MIN_SIGMA)
            if phase is not None:
                sig_ph = sig.copy()
        elif averages is not None:
            notes.append("averages given without coherence; ignored")
        if sig is not None and phase is not None and sig_ph is None:
            sig_ph = sig.copy()

        order = np.argsort(f, kind="stable")
        if np.any(order != np.arange(n)):
            notes.append("frequencies were not in increasing order; the points were sorted")

        def sort(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else np.ascontiguousarray(a[order])

        f_sorted = f[order]
        dup = np.flatnonzero(np.diff(f_sorted) == 0)
        if dup.size:
            i = int(order[dup[0] + 1])
            raise MeasurementError(
                f"duplicate frequency {float(f_sorted[dup[0]]):g} Hz{at(i)}",
                column="frequency_hz",
                **where(i),
            )
        if n < min_points:
            raise MeasurementError(
                f"{n} points; at least {min_points} are needed (twice the free parameters)",
                column="frequency_hz",
            )
        phase_sorted = sort(phase)
        if phase_sorted is not None:
            phase_sorted = np.unwrap(phase_sorted)
            # bring the low-frequency end near 0 (H(0) = 1), as a phase offset of 2 pi is no error
            phase_sorted = phase_sorted - 2 * np.pi * np.round(phase_sorted[0] / (2 * np.pi))
        if sha256 is None:
            h = hashlib.sha256()
            for a in (f, mag, phase, sig, sig_ph, coh):
                if a is not None:
                    h.update(np.ascontiguousarray(a).tobytes())
            sha256 = h.hexdigest()
        return cls(
            frequency_hz=np.ascontiguousarray(f_sorted),
            magnitude=np.ascontiguousarray(mag[order]),
            phase_rad=phase_sorted,
            sigma_log_magnitude=sort(sig),
            sigma_phase=sort(sig_ph),
            coherence=sort(coh),
            notes=tuple(notes),
            sha256=sha256,
            source_rows=sort(row_numbers),
        )

    def within(self, low_hz: float | None, high_hz: float | None) -> Measurement:
        """The points with ``low_hz <= f <= high_hz`` [Hz]."""
        lo = -np.inf if low_hz is None else low_hz
        hi = np.inf if high_hz is None else high_hz
        keep = (self.frequency_hz >= lo) & (self.frequency_hz <= hi)

        def cut(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else a[keep]

        return Measurement(
            frequency_hz=self.frequency_hz[keep],
            magnitude=self.magnitude[keep],
            phase_rad=cut(self.phase_rad),
            sigma_log_magnitude=cut(self.sigma_log_magnitude),
            sigma_phase=cut(self.sigma_phase),
            coherence=cut(self.coherence),
            notes=self.notes,
            sha256=self.sha256,
            source_rows=cut(self.source_rows),
        )

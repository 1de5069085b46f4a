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
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.points import (
    Points,
    increasing_order,
    modulus_and_phase,
    phase_unit_note,
    stiffness_and_loss_angle,
    unwrapped,
)
from model.errors import MeasurementError

__all__ = ["DEFAULT_AVERAGES", "MAX_POINTS", "MIN_SIGMA", "Measurement"]

FloatArray = npt.NDArray[np.float64]

#: Number of averages assumed for a coherence column without one.
DEFAULT_AVERAGES = 16
#: Smallest standard deviation of ``ln|H|`` a weight may imply.
MIN_SIGMA = 1e-4
#: Largest number of frequency points a measurement may have.
MAX_POINTS = 100_000


def _weights(
    points: Points,
    phase: FloatArray | None,
    *,
    coherence: Any,
    averages: Any,
    sigma: Any,
    sigma_phase: Any,
) -> tuple[FloatArray | None, FloatArray | None, FloatArray | None, FloatArray | None, list[str]]:
    """The standard deviations of ``ln|H|`` and of the phase (the noise model of the module
    docstring), the coherence, the averages behind it, and notes."""
    coh = points.values("coherence", coherence)
    if coh is not None:
        points.refuse((coh < 0) | (coh > 1), "coherence", "coherence must lie in [0, 1]", coh)
        points.refuse(coh == 0, "coherence", "coherence is 0: the point carries no information; "
                      "remove it", coh)  # fmt: skip
    sig = points.values("sigma", sigma)
    if sig is not None:
        points.refuse(sig <= 0, "sigma", "sigma must be positive", sig)
    sig_ph = points.values("sigma_phase", sigma_phase)
    if sig_ph is not None:
        if phase is None:
            raise MeasurementError("sigma_phase given without a phase", column="sigma_phase")
        points.refuse(sig_ph <= 0, "sigma_phase", "sigma_phase must be positive", sig_ph)
    if sig is not None and coh is not None:
        raise MeasurementError(
            "give sigma or coherence, not both: each defines the weights", column="sigma"
        )
    notes, navg = [], None
    if coh is not None:
        navg = points.values("averages", averages)
        if navg is None:
            navg = np.full(points.n, float(DEFAULT_AVERAGES))
            notes.append(
                f"coherence given without the number of averages; {DEFAULT_AVERAGES} assumed"
            )
        points.refuse(navg < 1, "averages", "averages must be at least 1", navg)
        sig = np.maximum(np.sqrt((1.0 - coh) / (2.0 * navg * coh)), MIN_SIGMA)
        sig_ph = None
    elif averages is not None:
        notes.append("averages given without coherence; ignored")
    if sig is not None and phase is not None and sig_ph is None:
        sig_ph = sig.copy()
    return sig, sig_ph, coh, navg, notes


def _hash_of(*arrays: FloatArray | None) -> str:
    """SHA-256 of the arrays given, in order (those that are None skipped)."""
    h = hashlib.sha256()
    for a in arrays:
        if a is not None:
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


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
    averages : ndarray or None
        The number of averages behind the coherence, per point [-] (None
        without a coherence).
    notes : tuple of str
        What was done to the data on the way in (sorting, assumed averages).
    sha256 : str
        Hash of the source bytes (or of the arrays), for provenance.
    quantity : str
        ``"transmissibility"`` (``H_z``), or ``"dynamic_stiffness"`` (built by
        :meth:`from_stiffness`): then ``magnitude`` is ``|K|`` [N/m] and
        ``phase_rad`` its loss angle, and the sigmas are of ``ln|K|`` and it.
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
    averages: FloatArray | None = field(default=None, repr=False)
    #: the phase [rad] as it was given, sorted but not unwrapped (None: as ``phase_rad``)
    phase_as_read: FloatArray | None = field(default=None, repr=False)
    quantity: str = "transmissibility"
    #: standard deviations of ``ln|H|`` known only up to a common factor, which the fit
    #: estimates (a dynamic stiffness without weights, converted to ``H``)
    relative_sigma: FloatArray | None = field(default=None, repr=False)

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
        max_points: int = MAX_POINTS,
        rows: npt.ArrayLike | None = None,
        shown: Callable[[str, int], str | None] | None = None,
        sha256: str | None = None,
    ) -> Measurement:
        """Validate arrays and build a measurement.

        Parameters
        ----------
        frequency_hz : array_like
            Frequencies [Hz], positive and distinct; unsorted input is sorted
            (with a note).
        magnitude, magnitude_db, real, imag : array_like, optional
            ``|H|`` [-], ``20 log10 |H|`` [dB], or ``Re H`` with ``Im H`` [-]: one form.
        phase_deg, phase_rad : array_like, optional
            Phase of ``H`` [deg] or [rad] (a lag is negative); unwrapped here.
        coherence, averages : array_like, optional
            Coherence ``gamma^2`` in [0, 1] [-], and the averages behind it
            (default :data:`DEFAULT_AVERAGES`).
        sigma, sigma_phase : array_like or float, optional
            Standard deviation of ``ln|H|`` [-] and of the phase [rad].
        min_points, max_points : int
            Fewest and most points accepted (default 10 and :data:`MAX_POINTS`).
        rows : array_like, optional
            Source line number of each point, for error messages.
        shown : callable, optional
            ``shown(field, index)``: a value as its source wrote it (a CSV
            cell), quoted in error messages instead of the number.
        sha256 : str, optional
            Hash of the source; computed from the arrays when omitted.

        Raises
        ------
        MeasurementError
            Naming the field, the row when known (else the index), and what is wrong.
        """
        points = Points(frequency_hz, rows, max_points, shown)
        mag, phase = modulus_and_phase(
            points, magnitude=magnitude, magnitude_db=magnitude_db, real=real, imag=imag,
            phase_deg=phase_deg, phase_rad=phase_rad,
        )  # fmt: skip
        suspect = phase_unit_note(None if phase_rad is None else phase)
        weights = {"coherence": coherence, "averages": averages, "sigma": sigma,
                   "sigma_phase": sigma_phase}  # fmt: skip
        return cls._assembled(points, mag, phase, weights, min_points, sha256, suspect)

    @classmethod
    def from_stiffness(
        cls,
        frequency_hz: npt.ArrayLike,
        *,
        dynamic_stiffness_n_per_m: npt.ArrayLike | None = None,
        storage_stiffness_n_per_m: npt.ArrayLike | None = None,
        loss_angle_deg: npt.ArrayLike | None = None,
        real: npt.ArrayLike | None = None,
        imag: npt.ArrayLike | None = None,
        min_points: int = 10,
        max_points: int = MAX_POINTS,
        rows: npt.ArrayLike | None = None,
        shown: Callable[[str, int], str | None] | None = None,
        sha256: str | None = None,
        **weights: Any,
    ) -> Measurement:
        """Validate a measured dynamic stiffness ``K = F / (z0 - z)`` and build a measurement.

        The suspension alone on a component rig (:func:`model.dynamic_stiffness`):
        its modulus [N/m] and loss angle [deg] (positive: the force leads), its
        storage stiffness ``Re K`` [N/m] and loss angle, or ``Re K`` and ``Im K``
        [N/m]. The loss angle is required: a modulus alone does not give ``H``.
        ``weights`` are those of :meth:`from_arrays` (``sigma`` of ``ln|K|``,
        ``sigma_phase`` of the loss angle [rad], ``coherence``, ``averages``); the
        other parameters are as there. :func:`fitting.identify` fits it through
        ``H = K / (K - m omega^2)`` (:mod:`fitting.stiffness_data`).

        Raises
        ------
        MeasurementError
            Naming the field, the row when known (else the index), and what is wrong.
        """
        points = Points(frequency_hz, rows, max_points, shown)
        mag, phase = stiffness_and_loss_angle(
            points, dynamic=dynamic_stiffness_n_per_m, storage=storage_stiffness_n_per_m,
            loss_angle_deg=loss_angle_deg, real=real, imag=imag,
        )  # fmt: skip
        unknown = sorted(set(weights) - {"coherence", "averages", "sigma", "sigma_phase"})
        if unknown:
            raise MeasurementError(f"{unknown[0]} is not a field of a dynamic stiffness",
                                   column=unknown[0])  # fmt: skip
        given = {k: weights.get(k) for k in ("coherence", "averages", "sigma", "sigma_phase")}
        measured = cls._assembled(points, mag, phase, given, min_points, sha256, [])
        return replace(measured, quantity="dynamic_stiffness")

    @classmethod
    def _assembled(
        cls,
        points: Points,
        mag: FloatArray,
        phase: FloatArray | None,
        weights: dict[str, Any],
        min_points: int,
        sha256: str | None,
        suspect: list[str],
    ) -> Measurement:
        """The measurement of checked values, its weights checked and its points sorted."""
        sig, sig_ph, coh, navg, notes = _weights(points, phase, **weights)
        order, sorting = increasing_order(points, min_points)
        if sha256 is None:
            sha256 = _hash_of(points.f, mag, phase, sig, sig_ph, coh)

        def sort(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else np.ascontiguousarray(a[order])

        return cls(
            frequency_hz=np.ascontiguousarray(points.f[order]),
            magnitude=np.ascontiguousarray(mag[order]),
            phase_rad=unwrapped(sort(phase)),
            sigma_log_magnitude=sort(sig),
            sigma_phase=sort(sig_ph),
            coherence=sort(coh),
            notes=(*suspect, *notes, *sorting),
            sha256=sha256,
            source_rows=sort(points.rows),
            averages=sort(navg),
            phase_as_read=sort(phase),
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
            averages=cut(self.averages),
            phase_as_read=cut(self.phase_as_read),
            quantity=self.quantity,
            relative_sigma=cut(self.relative_sigma),
        )

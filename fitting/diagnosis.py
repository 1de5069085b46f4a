"""What went wrong with data the model does not describe: the common mistakes, each tried.

When an identification finds that the model does not describe the data
(structured residuals, a reduced chi-square far above 1), :func:`diagnose`
undoes each mistake of :data:`MISTAKES` in turn on a copy of the data, fits
the copy, and names the mistake whose fit is both adequate (no misfit left)
and far better than the fit of the data as given (chi-square at most
:data:`IMPROVEMENT` of it). The result of the identification stays the fit
of the data as given: a diagnosis never changes the data silently, it says
what the likely cause is, what the corrected fit gives, and which header or
option fixes it.

The mistakes (the ``cause`` of a diagnosis, a contract):

===================================  ==========================================
``conjugate_phase``                  the phase in the exp(-j omega t) convention
``phase_degrees_as_radians``         degrees in a column read as radians
``phase_radians_as_degrees``         radians in a column read as degrees
``frequency_rad_per_s_as_hz``        angular frequencies read as Hz
``frequency_hz_as_rad_per_s``        Hz read as angular frequencies
``time_delay``                       a pure delay in the phase (its size fitted)
``acceleration_over_displacement``   body acceleration over bogie displacement
``displacement_over_acceleration``   body displacement over bogie acceleration
``magnitude_db_as_linear``           dB values read as a linear magnitude
===================================  ==========================================

A unit of the phase is undone on the phase as read, before it was unwrapped.
Mixed quantities are undone in SI units (m/s^2 over m).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting.measurement import Measurement
from fitting.points import unwrapped
from fitting.result import FitResult, json_safe
from model import SuspensionParameters, transmissibility
from model.errors import AirspringError

__all__ = ["IMPROVEMENT", "MISTAKES", "Diagnosis", "Mistake", "diagnose"]

FloatArray = npt.NDArray[np.float64]

#: A fit of the corrected data names a cause when its chi-square is at most this
#: fraction of the chi-square of the data as given.
IMPROVEMENT = 0.25

#: The largest value read as dB [dB] when a magnitude is tried as dB.
MAX_DB = 60.0

#: ``fit(measurement, scale)``: the identification of a corrected copy of the data, its
#: frequencies ``scale`` times those given (the band option scaled with them).
Fit = Callable[[Measurement, float], FitResult]


@dataclass(frozen=True)
class Mistake:
    """One common mistake: how to undo it, what it is called, how to fix it at the source.

    ``undo(measurement, fit)`` returns the corrected data, the factor its frequencies
    were scaled by, and what the undoing found (the ``delay_s``), or None when the
    mistake cannot apply (no phase).
    """

    cause: str
    likely: str
    fix: str
    undo: Callable[[Measurement, Fit], tuple[Measurement, float, dict[str, float]] | None]
    needs_phase: bool = True


def _with_phase(m: Measurement, phase: FloatArray, magnitude: FloatArray | None = None) -> Any:
    """``m`` with another phase [rad] (unwrapped again, its start near 0) and magnitude."""
    mag = m.magnitude if magnitude is None else magnitude
    return replace(m, phase_rad=unwrapped(phase), phase_as_read=None, magnitude=mag)


def _phase_read(m: Measurement) -> FloatArray:
    """The phase [rad] as read, before it was unwrapped (a unit mistake is undone there)."""
    assert m.phase_rad is not None
    return m.phase_rad if m.phase_as_read is None else m.phase_as_read


def _scaled_frequency(factor: float) -> Callable[[Measurement, Fit], Any]:
    def undo(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]]:
        return replace(m, frequency_hz=m.frequency_hz * factor), factor, {}

    return undo


def _phase_times(factor: float) -> Callable[[Measurement, Fit], Any]:
    def undo(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]]:
        return _with_phase(m, _phase_read(m) * factor), 1.0, {}

    return undo


def _times_omega_squared(power: int) -> Callable[[Measurement, Fit], Any]:
    """Undo a ratio that is ``H (-omega^2)^-power`` [SI]: multiply it by ``(-omega^2)^power``."""

    def undo(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]]:
        omega2 = (2.0 * math.pi * m.frequency_hz) ** 2
        mag = m.magnitude * omega2**power
        phase = None if m.phase_rad is None else m.phase_rad + power * math.pi
        if phase is None:
            return replace(m, magnitude=mag), 1.0, {}
        return _with_phase(m, phase, mag), 1.0, {}

    return undo


def _conjugate(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]]:
    assert m.phase_rad is not None
    return _with_phase(m, -m.phase_rad), 1.0, {}


def _from_db(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]] | None:
    if m.magnitude.max() > MAX_DB:  # no transmissibility reaches that
        return None
    return replace(m, magnitude=10.0 ** (m.magnitude / 20.0)), 1.0, {}


def _delay(m: Measurement, fit: Fit) -> tuple[Measurement, float, dict[str, float]]:
    """The delay from the phase left over by a fit of the magnitude alone (which a delay
    does not touch), refined once by the phase left over by the complex fit with it undone:
    each a least-squares slope against omega, weighted as the phase is."""
    assert m.phase_rad is not None
    magnitude_only = fit(replace(m, phase_rad=None, sigma_phase=None, phase_as_read=None), 1.0)
    f_fit = np.asarray(magnitude_only.residuals["frequency_hz"])  # the points in the band
    keep = np.isin(m.frequency_hz, f_fit)
    omega = 2.0 * math.pi * f_fit
    w = np.ones_like(omega) if m.sigma_phase is None else 1.0 / m.sigma_phase[keep] ** 2
    left = m.phase_rad[keep] - _model_phase(magnitude_only, f_fit)
    left -= 2.0 * math.pi * np.round(np.median(left) / (2.0 * math.pi))
    delay = _lag(omega, left, w)
    again = fit(_with_phase(m, m.phase_rad + 2.0 * math.pi * m.frequency_hz * delay), 1.0)
    delay += _lag(omega, np.asarray(again.residuals["phase_rad"]), w)
    undone = _with_phase(m, m.phase_rad + 2.0 * math.pi * m.frequency_hz * delay)
    return undone, 1.0, {"delay_s": delay}


def _lag(omega: FloatArray, phase_left: FloatArray, w: FloatArray) -> float:
    """The delay [s] whose phase ``-omega delay`` best fits ``phase_left`` [rad]."""
    return float(-np.sum(w * omega * phase_left) / np.sum(w * omega**2))


def _model_phase(result: FitResult, frequency_hz: FloatArray) -> FloatArray:
    """The unwrapped phase [rad] of the top solution of ``result`` at ``frequency_hz``."""
    values = result.values()
    stiffness = values.pop("stiffness", result.provenance["stiffness"])
    params = SuspensionParameters(**values, mass=result.provenance["mass"], stiffness=stiffness)
    h = transmissibility(params, frequency_hz)
    return np.unwrap(np.angle(h))


#: Every mistake tried, in the order they are reported when two fit as well.
MISTAKES: tuple[Mistake, ...] = (
    Mistake(
        "conjugate_phase",
        "the phase is in the other sign convention (exp(-j omega t): a lag counted positive)",
        "negate the phase column: this service counts a lag negative (exp(j omega t))",
        _conjugate,
    ),
    Mistake(
        "phase_degrees_as_radians",
        "the phase is in degrees but was read as radians",
        "head the column `phase [deg]` (JSON: phase_deg)",
        _phase_times(math.pi / 180.0),
    ),
    Mistake(
        "phase_radians_as_degrees",
        "the phase is in radians but was read as degrees",
        "head the column `phase [rad]` (JSON: phase_rad)",
        _phase_times(180.0 / math.pi),
    ),
    Mistake(
        "frequency_rad_per_s_as_hz",
        "the frequencies are angular [rad/s] but were read as Hz",
        "head the column `frequency [rad/s]` (or `omega`), which is divided by 2 pi",
        _scaled_frequency(1.0 / (2.0 * math.pi)),
        needs_phase=False,
    ),
    Mistake(
        "frequency_hz_as_rad_per_s",
        "the frequencies are in Hz but were read as angular frequencies [rad/s]",
        "head the column `frequency [Hz]`",
        _scaled_frequency(2.0 * math.pi),
        needs_phase=False,
    ),
    Mistake(
        "time_delay",
        "the phase carries a pure time delay (a lag growing with frequency, the magnitude "
        "untouched), from the acquisition or a filter; a delay estimated from the data "
        "leaves the parameters loosely determined",
        "remove the delay at the source (align the channels), add 360 f delay_s degrees to "
        "the phase, or fit the magnitude alone (leave the phase out)",
        _delay,
    ),
    Mistake(
        "acceleration_over_displacement",
        "the ratio is the body's acceleration over the bogie's displacement",
        "give both signals as the same quantity, or divide the ratio by -(2 pi f)^2",
        _times_omega_squared(-1),
        needs_phase=False,
    ),
    Mistake(
        "displacement_over_acceleration",
        "the ratio is the body's displacement over the bogie's acceleration",
        "give both signals as the same quantity, or multiply the ratio by -(2 pi f)^2",
        _times_omega_squared(1),
        needs_phase=False,
    ),
    Mistake(
        "magnitude_db_as_linear",
        "the magnitude is in dB but was read as a linear ratio",
        "head the column `magnitude [dB]` (JSON: magnitude_db)",
        _from_db,
        needs_phase=False,
    ),
)


@dataclass(frozen=True)
class Diagnosis:
    """The mistake that explains a misfit, and the fit of the data with it undone.

    Attributes
    ----------
    cause : str
        One of the causes of :data:`MISTAKES`.
    likely_cause, fix : str
        The mistake and how to fix it at the source, in plain words.
    statistics : dict
        ``rmse_db``, ``chi2``, ``chi2_reduced`` of the corrected fit.
    as_given : dict
        The same of the fit of the data as given.
    parameters : dict of str to float
        The corrected fit's top solution.
    found : dict of str to float
        What undoing the mistake measured (``delay_s`` [s] for a delay).
    tried : list of dict
        Each mistake tried: ``cause``, ``chi2``, ``adequate``.
    """

    cause: str
    likely_cause: str
    fix: str
    statistics: dict[str, float]
    as_given: dict[str, float]
    parameters: dict[str, float]
    found: dict[str, float]
    tried: list[dict[str, Any]]

    def warning(self) -> str:
        """The plain-words warning that names the cause, its fit and the fix."""
        extra = "".join(f", {k} = {v:.4g}" for k, v in self.found.items())
        values = ", ".join(f"{k} = {v:.4g}" for k, v in self.parameters.items())
        return (
            f"likely cause ({self.cause}): {self.likely_cause}. With it undone the model fits "
            f"with rmse {self.statistics['rmse_db']:.3g} dB (as given: "
            f"{self.as_given['rmse_db']:.3g} dB){extra}: {values}. To fix it: {self.fix}. "
            "The result above is the fit of the data as given"
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (the ``diagnosis`` of a result)."""
        out: dict[str, Any] = json_safe(
            {
                "cause": self.cause,
                "likely_cause": self.likely_cause,
                "fix": self.fix,
                "statistics": self.statistics,
                "as_given": self.as_given,
                "parameters": self.parameters,
                "found": self.found,
                "tried": self.tried,
            }
        )
        return out


def _summary(stats: Mapping[str, Any]) -> dict[str, float]:
    return {k: float(stats[k]) for k in ("rmse_db", "chi2", "chi2_reduced")}


def diagnose(
    measurement: Measurement,
    as_given: FitResult,
    fit: Fit,
    is_adequate: Callable[[FitResult], bool],
    time_left: Callable[[], float] = lambda: math.inf,
) -> Diagnosis | None:
    """The mistake that explains a misfit of ``as_given``, or None when none does.

    Parameters
    ----------
    measurement : Measurement
        The data as given (all points; the fit applies the band).
    as_given : FitResult
        Their fit, which the model does not describe.
    fit : callable
        ``fit(corrected, scale)``: the identification of corrected data (see :data:`Fit`).
    is_adequate : callable
        Whether a fit leaves no misfit.
    time_left : callable
        The time left [s]; a mistake is tried only while it is at least what the
        last try took (the fit of the data as given, first).
    """
    chi2_given = float(as_given.statistics["chi2"])
    tried: list[dict[str, Any]] = []
    best: tuple[float, Mistake, FitResult, dict[str, float]] | None = None
    cost = float(as_given.elapsed_s)  # of one more try, first guessed from the fit's own
    for mistake in MISTAKES:
        if time_left() < cost:
            break
        if mistake.needs_phase and not measurement.has_phase:
            continue
        started, undone = time.perf_counter(), None
        try:
            undone = mistake.undo(measurement, fit)
            if undone is None:
                continue
            corrected, scale, found = undone
            result = fit(corrected, scale)
        except AirspringError:  # the corrected data are out of the model's reach
            continue
        finally:
            if undone is not None:  # a fit was tried: what the next may take
                cost = time.perf_counter() - started
        chi2, adequate = float(result.statistics["chi2"]), is_adequate(result)
        tried.append({"cause": mistake.cause, "chi2": chi2, "adequate": adequate})
        if adequate and chi2 <= IMPROVEMENT * chi2_given and (best is None or chi2 < best[0]):
            best = (chi2, mistake, result, found)
    if best is None:
        return None
    _, mistake, result, found = best
    return Diagnosis(
        cause=mistake.cause,
        likely_cause=mistake.likely,
        fix=mistake.fix,
        statistics=_summary(result.statistics),
        as_given=_summary(as_given.statistics),
        parameters=result.values(),
        found=found,
        tried=tried,
    )

"""Derived figures of the frequency response: resonance, peak, isolation, natural frequency.

The resonance and the isolation frequency are located exactly: a logarithmic
grid brackets them, then golden-section search (peak of ``|H|``) and bisection
(``|H| = 1``) refine each bracket to about 1e-12 relative in frequency. All of it
is vectorised over :class:`~model.ParameterArrays`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import overload

import numpy as np

from model._fields import FloatArray, ParameterLike, arrays
from model.parameters import ParameterArrays, SuspensionParameters
from model.stiffness import equivalent_stiffness, equivalent_stiffness_ratio
from model.transfer import normalized_compliance

__all__ = [
    "DerivedFigures",
    "derived_figures",
    "isolation_frequency",
    "natural_frequency",
    "peak_transmissibility",
    "resonance_frequency",
]

_GRID = np.geomspace(1e-3, 1e3, 1201)
_INVPHI = (np.sqrt(5.0) - 1.0) / 2.0


def _h2(log_lam: FloatArray, p: tuple[FloatArray, ...]) -> FloatArray:
    """``|H|^2`` at ``lambda = exp(log_lam)``."""
    lam = np.exp(log_lam)
    yr, yi = normalized_compliance(lam, *p)
    l2 = lam * lam
    return np.asarray(1.0 / ((1.0 - l2 * yr) ** 2 + (l2 * yi) ** 2), dtype=np.float64)


def _dimensionless(params: ParameterLike) -> tuple[FloatArray, ...]:
    alpha, beta1, beta2, xi1, xi2, _, _ = arrays(params)
    shape = np.broadcast_shapes(alpha.shape, beta1.shape, beta2.shape, xi1.shape, xi2.shape)
    return tuple(np.broadcast_to(v, shape)[..., None] for v in (alpha, beta1, beta2, xi1, xi2))


def _omega0(params: ParameterLike) -> FloatArray:
    _, _, _, _, _, m, k = arrays(params)
    return np.asarray(np.sqrt(k / m), dtype=np.float64)


def _peak(params: ParameterLike) -> tuple[FloatArray, FloatArray]:
    """Frequency ratio of the peak of ``|H|`` and the peak value."""
    p = _dimensionless(params)
    g = np.log(_GRID)
    h2 = _h2(g, p)
    i = np.clip(np.argmax(h2, axis=-1), 1, g.size - 2)
    lo = g[i - 1][..., None]
    hi = g[i + 1][..., None]
    x1 = hi - _INVPHI * (hi - lo)
    x2 = lo + _INVPHI * (hi - lo)
    f1, f2 = _h2(x1, p), _h2(x2, p)
    for _ in range(56):
        right = f2 > f1  # maximum lies in [x1, hi]
        lo = np.where(right, x1, lo)
        hi = np.where(right, hi, x2)
        x1n = hi - _INVPHI * (hi - lo)
        x2n = lo + _INVPHI * (hi - lo)
        x1, x2 = x1n, x2n
        f1, f2 = _h2(x1, p), _h2(x2, p)
    x = 0.5 * (lo + hi)
    lam = np.asarray(np.exp(x[..., 0]), dtype=np.float64)
    return lam, np.asarray(np.sqrt(_h2(x, p)[..., 0]), dtype=np.float64)


def _isolation(params: ParameterLike, lam_peak: FloatArray | None = None) -> FloatArray:
    """Frequency ratio above the peak where ``|H|`` falls through 1."""
    p = _dimensionless(params)
    if lam_peak is None:
        lam_peak, _ = _peak(params)
    g = np.log(_GRID)
    h2 = _h2(g, p)
    above = g > np.log(lam_peak)[..., None]
    below_one = (h2 < 1.0) & above
    j = np.argmax(below_one, axis=-1)
    lo = g[np.maximum(j - 1, 0)][..., None]
    lo = np.maximum(lo, np.log(lam_peak)[..., None])
    hi = g[j][..., None]
    for _ in range(56):
        mid = 0.5 * (lo + hi)
        over = _h2(mid, p) > 1.0
        lo = np.where(over, mid, lo)
        hi = np.where(over, hi, mid)
    return np.asarray(np.exp(0.5 * (lo + hi))[..., 0], dtype=np.float64)


def _out(params: SuspensionParameters | ParameterArrays, value: FloatArray) -> float | FloatArray:
    return float(value) if isinstance(params, SuspensionParameters) else value


@overload
def resonance_frequency(params: SuspensionParameters) -> float: ...
@overload
def resonance_frequency(params: ParameterArrays) -> FloatArray: ...
def resonance_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Frequency of the maximum of ``|H_z|`` [Hz], refined to ~1e-12 relative.

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Resonance frequency [Hz].
    """
    lam, _ = _peak(params)
    return _out(params, lam * _omega0(params) / (2.0 * np.pi))


@overload
def peak_transmissibility(params: SuspensionParameters) -> float: ...
@overload
def peak_transmissibility(params: ParameterArrays) -> FloatArray: ...
def peak_transmissibility(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Maximum of ``|H_z|`` over frequency [-].

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Peak transmissibility [-] (always > 1 for this model).
    """
    _, peak = _peak(params)
    return _out(params, peak)


@overload
def isolation_frequency(params: SuspensionParameters) -> float: ...
@overload
def isolation_frequency(params: ParameterArrays) -> FloatArray: ...
def isolation_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Frequency above resonance where ``|H_z|`` falls through 1 [Hz].

    Above it the suspension isolates the body (``|H_z| < 1``).

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Isolation (cross-over) frequency [Hz].
    """
    return _out(params, _isolation(params) * _omega0(params) / (2.0 * np.pi))


@overload
def natural_frequency(params: SuspensionParameters) -> float: ...
@overload
def natural_frequency(params: ParameterArrays) -> FloatArray: ...
def natural_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Undamped natural frequency on the static stiffness, ``sqrt(k_e/m) / (2 pi)`` [Hz].

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Natural frequency [Hz].
    """
    ratio = np.asarray(equivalent_stiffness_ratio(params))
    return _out(params, np.sqrt(ratio) * _omega0(params) / (2.0 * np.pi))


@dataclass(frozen=True, slots=True)
class DerivedFigures:
    """The figures an engineer reads off a transmissibility curve.

    Attributes
    ----------
    equivalent_stiffness : float
        Static stiffness ``k_e``, eq. (11) [N/m].
    natural_frequency_hz : float
        ``sqrt(k_e/m) / (2 pi)`` [Hz].
    resonance_frequency_hz : float
        Frequency of the peak of ``|H_z|`` [Hz].
    peak_transmissibility : float
        ``max |H_z|`` [-].
    isolation_frequency_hz : float
        Frequency above resonance where ``|H_z|`` falls through 1 [Hz].
    """

    equivalent_stiffness: float
    natural_frequency_hz: float
    resonance_frequency_hz: float
    peak_transmissibility: float
    isolation_frequency_hz: float

    def as_dict(self) -> dict[str, float]:
        """The figures as a dict (the names of the JSON contract)."""
        return {k: float(v) for k, v in asdict(self).items()}


def derived_figures(params: SuspensionParameters) -> DerivedFigures:
    """All derived figures of one suspension.

    Parameters
    ----------
    params : SuspensionParameters
        The suspension.

    Returns
    -------
    DerivedFigures
        Equivalent stiffness [N/m] and the characteristic frequencies [Hz].
    """
    lam, peak = _peak(params)
    to_hz = params.natural_circular_frequency / (2.0 * np.pi)
    return DerivedFigures(
        equivalent_stiffness=equivalent_stiffness(params),
        natural_frequency_hz=natural_frequency(params),
        resonance_frequency_hz=float(lam) * to_hz,
        peak_transmissibility=float(peak),
        isolation_frequency_hz=float(_isolation(params, lam)) * to_hz,
    )

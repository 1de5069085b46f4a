"""Parameter sweeps behind the paper's Figs. 3-8.

One parameter varies over given values, the others stay at a base set (by
default the nominal set). Everything is evaluated in one vectorised call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from model._fields import FloatArray
from model.errors import ParameterError
from model.figures import natural_frequency, peak_transmissibility, resonance_frequency
from model.parameters import DIMENSIONLESS_NAMES, ParameterArrays, SuspensionParameters
from model.stiffness import equivalent_stiffness_ratio
from model.transfer import transmissibility

__all__ = [
    "PAPER_FIGURES",
    "StiffnessSweep",
    "TransmissibilitySweep",
    "stiffness_sweep",
    "transmissibility_sweep",
]

#: The paper's figures: (figure, parameter, kind, values).
PAPER_FIGURES: tuple[tuple[int, str, str, tuple[float, ...]], ...] = (
    (3, "alpha", "stiffness", tuple(np.round(np.linspace(0.1, 2.0, 39), 6))),
    (4, "beta1", "stiffness", tuple(np.round(np.linspace(0.0, 0.5, 51), 6))),
    (5, "beta2", "stiffness", tuple(np.round(np.linspace(1.0, 10.0, 46), 6))),
    (6, "alpha", "transmissibility", (0.3, 0.6, 1.0)),
    (7, "beta1", "transmissibility", (0.05, 0.1, 0.2)),
    (8, "beta2", "transmissibility", (2.0, 8.0)),
)


def _batch(name: str, values: npt.ArrayLike, base: SuspensionParameters | None) -> ParameterArrays:
    if name not in DIMENSIONLESS_NAMES:
        raise ParameterError(
            "parameter", f"{name!r} cannot be swept; choose one of {', '.join(DIMENSIONLESS_NAMES)}"
        )
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size == 0:
        raise ParameterError("values", "need a non-empty one-dimensional list of values")
    return ParameterArrays.from_base(base, **{name: v[:, None]})


def _column(values: FloatArray, batch: ParameterArrays) -> FloatArray:
    """The swept axis of a per-parameter-set array, as a fresh 1-D array."""
    return np.array(np.broadcast_to(values, batch.shape)[:, 0], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class StiffnessSweep:
    """``k_e / k`` against one parameter (Figs. 3-5).

    Attributes
    ----------
    parameter : str
        The swept parameter.
    values : ndarray
        Its values [-].
    stiffness_ratio : ndarray
        ``k_e / k`` at each value [-].
    natural_frequency_hz : ndarray
        ``sqrt(k_e/m) / (2 pi)`` at each value [Hz].
    """

    parameter: str
    values: FloatArray
    stiffness_ratio: FloatArray
    natural_frequency_hz: FloatArray


@dataclass(frozen=True, slots=True)
class TransmissibilitySweep:
    """``|H_z|`` curves for several values of one parameter (Figs. 6-8).

    Attributes
    ----------
    parameter : str
        The swept parameter.
    values : ndarray
        Its values, shape ``(n,)`` [-].
    frequency_hz : ndarray
        Frequencies, shape ``(m,)`` [Hz].
    transmissibility : ndarray of complex
        ``H_z``, shape ``(n, m)`` [-].
    resonance_frequency_hz, peak_transmissibility : ndarray
        Exact resonance [Hz] and peak ``|H_z|`` [-] of each curve.
    """

    parameter: str
    values: FloatArray
    frequency_hz: FloatArray
    transmissibility: npt.NDArray[np.complex128]
    resonance_frequency_hz: FloatArray
    peak_transmissibility: FloatArray


def stiffness_sweep(
    parameter: str, values: npt.ArrayLike, base: SuspensionParameters | None = None
) -> StiffnessSweep:
    """``k_e / k`` as one parameter varies, the others at ``base`` (Figs. 3-5).

    Parameters
    ----------
    parameter : str
        One of ``alpha, beta1, beta2, xi1, xi2``.
    values : array_like
        Values of that parameter [-].
    base : SuspensionParameters, optional
        The other values (default: the paper's nominal set).

    Returns
    -------
    StiffnessSweep
    """
    batch = _batch(parameter, values, base)
    return StiffnessSweep(
        parameter=parameter,
        values=np.asarray(values, dtype=np.float64),
        stiffness_ratio=_column(equivalent_stiffness_ratio(batch), batch),
        natural_frequency_hz=_column(natural_frequency(batch), batch),
    )


def transmissibility_sweep(
    parameter: str,
    values: npt.ArrayLike,
    frequency_hz: npt.ArrayLike,
    base: SuspensionParameters | None = None,
) -> TransmissibilitySweep:
    """``H_z`` curves as one parameter varies, the others at ``base`` (Figs. 6-8).

    Parameters
    ----------
    parameter : str
        One of ``alpha, beta1, beta2, xi1, xi2``.
    values : array_like
        Values of that parameter [-].
    frequency_hz : array_like
        Frequencies [Hz], one-dimensional.
    base : SuspensionParameters, optional
        The other values (default: the paper's nominal set).

    Returns
    -------
    TransmissibilitySweep
    """
    batch = _batch(parameter, values, base)
    f = np.asarray(frequency_hz, dtype=np.float64)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ParameterError("frequency_hz", "needs a non-empty list of finite frequencies >= 0")
    h = transmissibility(batch, f)
    return TransmissibilitySweep(
        parameter=parameter,
        values=np.asarray(values, dtype=np.float64),
        frequency_hz=f,
        transmissibility=h,
        resonance_frequency_hz=np.array(
            np.broadcast_to(resonance_frequency(batch), batch.shape)[:, 0]
        ),
        peak_transmissibility=np.array(
            np.broadcast_to(peak_transmissibility(batch), batch.shape)[:, 0]
        ),
    )

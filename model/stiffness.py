"""Equivalent (static) and dynamic stiffness of the suspension, eq. (11)."""

from __future__ import annotations

from typing import overload

import numpy as np
import numpy.typing as npt

from model._fields import ComplexArray, FloatArray, ParameterLike, arrays, frequency_ratio
from model.parameters import ParameterArrays, SuspensionParameters
from model.transfer import normalized_stiffness

__all__ = ["dynamic_stiffness", "equivalent_stiffness", "equivalent_stiffness_ratio"]


def _ratio(params: ParameterLike) -> FloatArray:
    alpha, beta1, beta2, _, _, _, _ = arrays(params)
    air = beta1 + alpha / (1.0 + alpha)
    return np.asarray(beta2 * air / (air + beta2), dtype=np.float64)


@overload
def equivalent_stiffness_ratio(params: SuspensionParameters) -> float: ...
@overload
def equivalent_stiffness_ratio(params: ParameterArrays) -> FloatArray: ...
def equivalent_stiffness_ratio(
    params: SuspensionParameters | ParameterArrays,
) -> float | FloatArray:
    """``k_e / k``, the static stiffness in units of the air-spring stiffness, eq. (11) [-].

    .. math:: \\frac{k_e}{k} = \\frac{\\beta_2 (\\beta_1 + \\alpha/(1+\\alpha))}
                                      {\\beta_1 + \\beta_2 + \\alpha/(1+\\alpha)}

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension (arrays broadcast).

    Returns
    -------
    float or ndarray
        ``k_e / k`` [-]; a float for a :class:`SuspensionParameters`.
    """
    r = _ratio(params)
    return float(r) if isinstance(params, SuspensionParameters) else r


@overload
def equivalent_stiffness(params: SuspensionParameters) -> float: ...
@overload
def equivalent_stiffness(params: ParameterArrays) -> FloatArray: ...
def equivalent_stiffness(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Equivalent static stiffness ``k_e`` of the suspension, eq. (11) [N/m].

    The air spring (bag and reservoir with the orifice open, plus the
    effective-area stiffness) in series with the rubber spring.

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension (arrays broadcast).

    Returns
    -------
    float or ndarray
        ``k_e`` [N/m]; a float for a :class:`SuspensionParameters`.

    Examples
    --------
    >>> from model import SuspensionParameters, equivalent_stiffness
    >>> round(equivalent_stiffness(SuspensionParameters()))
    509497
    """
    r = _ratio(params) * np.asarray(params.stiffness, dtype=np.float64)
    return float(r) if isinstance(params, SuspensionParameters) else r


def dynamic_stiffness(params: ParameterLike, frequency_hz: npt.ArrayLike) -> ComplexArray:
    """Complex dynamic stiffness between bogie and body, ``F / (z0 - z)`` [N/m].

    This is what a test rig measures when it drives one end of the suspension
    and holds the other: ``k * K(j lambda)``. Its modulus is the dynamic
    stiffness, its argument the loss angle (positive: force leads displacement).

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension (arrays broadcast against ``frequency_hz``).
    frequency_hz : array_like
        Frequency [Hz].

    Returns
    -------
    ndarray of complex
        Dynamic stiffness [N/m]; at 0 Hz it equals :func:`equivalent_stiffness`.
    """
    alpha, beta1, beta2, xi1, xi2, _, k = arrays(params)
    lam = frequency_ratio(params, frequency_hz)
    return np.asarray(k * normalized_stiffness(lam, alpha, beta1, beta2, xi1, xi2))

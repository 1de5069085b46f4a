"""The 95 % band of the model curve at a load, from the constants and their covariance.

A load-case fit gives the six constants with the covariance of their logarithms
(:meth:`fitting.load_cases.LoadCaseResult.log_covariance`). At any load (mass,
gauge pressure) the curve is a function of the log-constants, and its band is
the delta method's of :mod:`fitting.curve_band`. This is a Wald band: where the
profile intervals of the constants are much wider than their Wald intervals
(``docs/load-cases.md``), the band is too narrow in the same proportion.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import numpy as np
import numpy.typing as npt

from fitting.curve_band import Z95, curve_of, delta_band
from fitting.curve_band import log_covariance as generic_log_covariance
from model.errors import ParameterError
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load
from model.physical import STANDARD_ATMOSPHERE_PA

__all__ = ["Z95", "curve_band", "log_covariance"]

FloatArray = npt.NDArray[np.float64]


def log_covariance(
    constants: Mapping[str, float],
    stderr: Mapping[str, float | None],
    names: list[str],
    correlation: list[list[float]],
) -> FloatArray:
    """The covariance of the log-constants, in :data:`CONSTANT_NAMES` order.

    Parameters
    ----------
    constants, stderr : mapping of str to float
        Each constant's value and standard error (the units of the constant).
    names, correlation : list
        The correlation matrix of the estimated log-constants and the order of
        its rows; a constant not named (a fixed one) is taken as exact.

    Raises
    ------
    ParameterError
        A missing or infinite standard error, a name that is not a constant (or
        a constant fitted per case), or a correlation matrix that is not
        symmetric positive semi-definite (the field is named:
        ``stderr.area_slope_m``, ``correlation.matrix``).
    """
    for name in names:
        if "." in name:
            raise ParameterError(
                "correlation.names", f"{name!r} was fitted per case: it has no value at a new load"
            )
    return generic_log_covariance(constants, stderr, names, correlation, order=CONSTANT_NAMES)


def _curve(
    theta: FloatArray,
    signs: FloatArray,
    load: tuple[float, float, float, Mapping[str, str] | None],
    f: FloatArray,
    quantity: Literal["transmissibility", "dynamic_stiffness"],
) -> npt.NDArray[np.complex128]:
    constants = AirSpringConstants(*(signs * np.exp(theta)))
    params = parameters_at_load(
        constants, mass=load[0], gauge_pressure_pa=load[1], ambient_pressure_pa=load[2],
        sharing=load[3],
    )  # fmt: skip
    return curve_of(quantity)(params, f)


def curve_band(
    constants: AirSpringConstants,
    covariance: FloatArray,
    *,
    mass: float,
    gauge_pressure_pa: float,
    frequency_hz: npt.ArrayLike,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
    quantity: Literal["transmissibility", "dynamic_stiffness"] = "transmissibility",
    sharing: Mapping[str, str] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Standard deviations of ``ln |V|`` and of ``arg V`` [rad] at each frequency.

    Parameters
    ----------
    constants : AirSpringConstants
        The air spring.
    covariance : ndarray, shape (6, 6)
        Covariance of the log-constants (:func:`log_covariance`).
    mass, gauge_pressure_pa, ambient_pressure_pa : float
        The load: body mass [kg] and the pressures [Pa].
    frequency_hz : array_like
        Frequencies [Hz].
    quantity : {"transmissibility", "dynamic_stiffness"}
        Which curve ``V``.
    sharing : mapping of str to str, optional
        The constants' modes (:func:`model.load_constants.parameters_at_load`).

    Returns
    -------
    sd_log_modulus, sd_phase_rad : ndarray
        The 95 % band is ``|V| exp(+-Z95 sd_log_modulus)`` and ``arg V +- Z95 sd_phase``.
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    values = np.array([getattr(constants, n) for n in CONSTANT_NAMES])
    signs = np.where(values < 0, -1.0, 1.0)
    load = (mass, gauge_pressure_pa, ambient_pressure_pa, sharing)
    return delta_band(
        lambda theta: _curve(theta, signs, load, f, quantity), np.log(np.abs(values)), covariance
    )

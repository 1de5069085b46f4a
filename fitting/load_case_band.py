"""The 95 % band of the model curve at a load, from the constants and their covariance.

A load-case fit gives the six constants with the covariance of their logarithms
(:meth:`fitting.load_cases.LoadCaseResult.log_covariance`). At any load (mass,
gauge pressure) the curve ``V`` (the transmissibility or the dynamic stiffness)
is a function of the log-constants ``theta``; to first order (the delta method)
``ln V`` varies by ``g . d theta`` with ``g = d ln V / d theta``, so

    var(ln |V|) = Re(g)^T C Re(g),    var(arg V) = Im(g)^T C Im(g),

and the band is ``ln |V| +- 1.96 sd`` (the modulus) and ``arg V +- 1.96 sd`` (the
phase). ``g`` is taken by central differences of ``ln(V(theta + h e_i) / V(theta -
h e_i)) / 2h``, a ratio whose argument never wraps. This is a Wald band: where the
profile intervals of the constants are much wider than their Wald intervals
(``docs/load-cases.md``), the band is too narrow in the same proportion.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

import numpy as np
import numpy.typing as npt

from model.errors import ParameterError
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load
from model.physical import STANDARD_ATMOSPHERE_PA
from model.stiffness import dynamic_stiffness
from model.transfer import transmissibility

__all__ = ["Z95", "curve_band", "log_covariance"]

FloatArray = npt.NDArray[np.float64]

#: The two-sided 95 % quantile of the normal distribution.
Z95 = 1.959963984540054
#: Step in the log-constants of the central differences.
_STEP = 1e-6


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
        if name not in CONSTANT_NAMES or names.count(name) > 1:
            why = ("was fitted per case: it has no value at a new load" if "." in name
                   else f"give each of {list(CONSTANT_NAMES)} once at most")  # fmt: skip
            raise ParameterError("correlation.names", f"{name!r} {why}")
    n = len(names)
    if len(correlation) != n or any(len(row) != n for row in correlation):
        raise ParameterError("correlation.matrix", f"give a {n} x {n} matrix, one row per name")
    R = np.asarray(correlation, dtype=np.float64).reshape(n, n)
    if not np.all(np.isfinite(R)):
        raise ParameterError("correlation.matrix", "give a matrix of finite numbers")
    if not np.allclose(np.diag(R), 1.0, atol=1e-6) or np.any(np.abs(R) > 1.0 + 1e-9):
        raise ParameterError(
            "correlation.matrix", "a correlation matrix has ones on its diagonal and no entry "
            "beyond +-1"
        )  # fmt: skip
    if not np.allclose(R, R.T, atol=1e-9) or (n and np.linalg.eigvalsh(R)[0] < -1e-8):
        raise ParameterError("correlation.matrix", "must be symmetric positive semi-definite")
    sd = np.empty(n)
    for i, name in enumerate(names):
        se = stderr.get(name)
        if se is None or not math.isfinite(se) or se < 0:
            raise ParameterError(
                f"stderr.{name}",
                f"must be a finite standard error, got {se!r}: the band is unbounded",
            )
        value = abs(float(constants[name]))
        if value == 0:
            raise ParameterError(
                f"stderr.{name}", "the constant is 0: its relative error, and so the band, is "
                "undefined"
            )  # fmt: skip
        sd[i] = se / value
    rows = [CONSTANT_NAMES.index(name) for name in names]
    out = np.zeros((6, 6))
    out[np.ix_(rows, rows)] = R * np.outer(sd, sd)
    return out


def _curve(
    theta: FloatArray,
    signs: FloatArray,
    load: tuple[float, float, float, Mapping[str, str] | None],
    f: FloatArray,
    quantity: str,
) -> npt.NDArray[np.complex128]:
    constants = AirSpringConstants(*(signs * np.exp(theta)))
    params = parameters_at_load(
        constants, mass=load[0], gauge_pressure_pa=load[1], ambient_pressure_pa=load[2],
        sharing=load[3],
    )  # fmt: skip
    if quantity == "transmissibility":
        return transmissibility(params, f)
    return dynamic_stiffness(params, f)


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
    theta = np.log(np.abs(values))
    load = (mass, gauge_pressure_pa, ambient_pressure_pa, sharing)
    g = np.empty((6, f.size), dtype=np.complex128)
    for i in range(6):
        step = np.zeros(6)
        step[i] = _STEP
        ratio = _curve(theta + step, signs, load, f, quantity) / _curve(
            theta - step, signs, load, f, quantity
        )
        g[i] = np.log(ratio) / (2.0 * _STEP)
    C = np.asarray(covariance, dtype=np.float64)
    var_mod = np.einsum("if,ij,jf->f", g.real, C, g.real)
    var_arg = np.einsum("if,ij,jf->f", g.imag, C, g.imag)
    return np.sqrt(np.maximum(var_mod, 0.0)), np.sqrt(np.maximum(var_arg, 0.0))

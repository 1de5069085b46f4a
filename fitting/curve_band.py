"""The 95 % band of a model curve from the covariance of the log-parameters it depends on.

A curve ``V`` (the transmissibility or the dynamic stiffness) is a function of a
vector ``theta`` of log-parameters (the five of one suspension, or the six
constants of an air spring). To first order (the delta method) ``ln V`` varies
by ``g . d theta`` with ``g = d ln V / d theta``, so

    var(ln |V|) = Re(g)^T C Re(g),    var(arg V) = Im(g)^T C Im(g),

and the band is ``ln |V| +- 1.96 sd`` (the modulus) and ``arg V +- 1.96 sd`` (the
phase). ``g`` is taken by central differences of ``ln(V(theta + h e_i) / V(theta -
h e_i)) / 2h``, a ratio whose argument never wraps. This is a Wald band: where the
profile intervals are much wider than the Wald intervals, the band is too narrow
in the same proportion.

A correlation is the same for the parameters and for their logarithms (to first
order ``d ln p = dp / p``, a scaling of each row), so the covariance of the
log-parameters is ``R_ij se_i se_j / (|p_i| |p_j|)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt

from model.errors import ParameterError
from model.names import DIMENSIONLESS_NAMES
from model.parameters import SuspensionParameters
from model.stiffness import dynamic_stiffness
from model.transfer import transmissibility

__all__ = ["Z95", "delta_band", "log_covariance", "parameter_band"]

FloatArray = npt.NDArray[np.float64]
Quantity = Literal["transmissibility", "dynamic_stiffness"]

#: The two-sided 95 % quantile of the normal distribution.
Z95 = 1.959963984540054
#: Step in the log-parameters of the central differences.
_STEP = 1e-6


def _check_correlation(names: Sequence[str], correlation: list[list[float]]) -> FloatArray:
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
    return R


def log_covariance(
    values: Mapping[str, float],
    stderr: Mapping[str, float | None],
    names: Sequence[str],
    correlation: list[list[float]],
    *,
    order: Sequence[str],
) -> FloatArray:
    """The covariance of the log-parameters, in ``order``.

    Parameters
    ----------
    values, stderr : mapping of str to float
        Each parameter's value and standard error (the units of the parameter).
    names, correlation : sequence
        The correlation matrix of the estimated parameters and the order of its
        rows; a parameter of ``order`` not named (a fixed one) is taken as exact.
    order : sequence of str
        Every parameter the curve depends on, in the order of the covariance.

    Raises
    ------
    ParameterError
        A missing or infinite standard error, a name not in ``order`` or named
        twice, or a correlation matrix that is not symmetric positive
        semi-definite (the field is named: ``stderr.xi1``, ``correlation.matrix``).
    """
    for name in names:
        if name not in order or list(names).count(name) > 1:
            raise ParameterError(
                "correlation.names", f"{name!r}: give each of {list(order)} once at most"
            )
    R = _check_correlation(names, correlation)
    sd = np.empty(len(names))
    for i, name in enumerate(names):
        se = stderr.get(name)
        if se is None or not math.isfinite(se) or se < 0:
            raise ParameterError(
                f"stderr.{name}",
                f"must be a finite standard error, got {se!r}: the band is unbounded",
            )
        value = abs(float(values[name]))
        if value == 0:
            raise ParameterError(
                f"stderr.{name}",
                "the value is 0: its relative error, and so the band, is undefined",
            )
        sd[i] = se / value
    rows = [list(order).index(name) for name in names]
    out = np.zeros((len(order), len(order)))
    out[np.ix_(rows, rows)] = R * np.outer(sd, sd)
    return out


def delta_band(
    curve: Callable[[FloatArray], npt.NDArray[np.complex128]],
    theta: FloatArray,
    covariance: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Standard deviations of ``ln |V|`` and of ``arg V`` [rad] at each frequency.

    Parameters
    ----------
    curve : callable
        ``V(theta)``: the complex curve at the frequencies of the band.
    theta : ndarray, shape (n,)
        The log-parameters at which the band is taken.
    covariance : ndarray, shape (n, n)
        Their covariance.

    Returns
    -------
    sd_log_modulus, sd_phase_rad : ndarray
        The 95 % band is ``|V| exp(+-Z95 sd_log_modulus)`` and ``arg V +- Z95 sd_phase``.
    """
    rows = []
    for i in range(theta.size):
        step = np.zeros(theta.size)
        step[i] = _STEP
        rows.append(np.log(curve(theta + step) / curve(theta - step)) / (2.0 * _STEP))
    g = np.array(rows)
    C = np.asarray(covariance, dtype=np.float64)
    var_mod = np.einsum("if,ij,jf->f", g.real, C, g.real)
    var_arg = np.einsum("if,ij,jf->f", g.imag, C, g.imag)
    return np.sqrt(np.maximum(var_mod, 0.0)), np.sqrt(np.maximum(var_arg, 0.0))


def curve_of(
    quantity: Quantity,
) -> Callable[[SuspensionParameters, FloatArray], npt.NDArray[np.complex128]]:
    """The model function of a curve: :func:`model.transmissibility` or
    :func:`model.dynamic_stiffness`."""
    return transmissibility if quantity == "transmissibility" else dynamic_stiffness


def parameter_band(
    params: SuspensionParameters,
    covariance: FloatArray,
    *,
    frequency_hz: npt.ArrayLike,
    quantity: Quantity = "transmissibility",
) -> tuple[FloatArray, FloatArray]:
    """The band of one suspension's curve from the covariance of its five log-parameters.

    Parameters
    ----------
    params : SuspensionParameters
        The suspension (an identification's reported solution, say).
    covariance : ndarray, shape (5, 5)
        Covariance of ``ln alpha, ln |beta1|, ln beta2, ln xi1, ln xi2``
        (:func:`log_covariance` with ``order=DIMENSIONLESS_NAMES``); mass and
        stiffness are taken as exact.
    frequency_hz : array_like
        Frequencies [Hz].
    quantity : {"transmissibility", "dynamic_stiffness"}
        Which curve.

    Returns
    -------
    sd_log_modulus, sd_phase_rad : ndarray
        As :func:`delta_band`.
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    values = np.array([getattr(params, n) for n in DIMENSIONLESS_NAMES])
    signs = np.where(values < 0, -1.0, 1.0)
    model = curve_of(quantity)

    def curve(theta: FloatArray) -> npt.NDArray[np.complex128]:
        five = dict(zip(DIMENSIONLESS_NAMES, signs * np.exp(theta), strict=True))
        return model(SuspensionParameters(**five, mass=params.mass, stiffness=params.stiffness), f)

    return delta_band(curve, np.log(np.abs(values)), covariance)

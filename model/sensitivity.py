"""Analytic derivatives of ``ln H_z`` with respect to the parameters.

With ``Y = 1/K`` the compliance in units of ``1/k`` (see :mod:`model.transfer`),
``ln H = -ln(1 - lambda^2 Y)``, hence ``d ln H / d theta = lambda^2 H dY/d theta``
with, for ``D1 = c a0 + 2 c^2 xi1 s`` and ``D2 = beta2 + 2 xi2 s``:

.. math::

    \\partial_\\alpha Y = -c^2/D_1^2,\\quad
    \\partial_{\\beta_1} Y = -1/c^2 - (2c(1+\\alpha) - 1 + 4 c \\xi_1 s)/D_1^2,\\quad
    \\partial_{\\beta_2} Y = -1/D_2^2,\\quad
    \\partial_{\\xi_1} Y = -2 c^2 s / D_1^2,\\quad
    \\partial_{\\xi_2} Y = -2 s / D_2^2.

For ``k`` (at fixed mass and fixed dimensionless parameters) only ``lambda``
moves: ``d ln lambda / d ln k = -1/2``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from model._fields import ComplexArray, ParameterLike, arrays, frequency_ratio
from model.series import series_elements

__all__ = ["SENSITIVITY_NAMES", "log_transmissibility_gradient"]

#: Order of the rows returned by :func:`log_transmissibility_gradient`.
SENSITIVITY_NAMES: tuple[str, ...] = ("alpha", "beta1", "beta2", "xi1", "xi2", "ln_stiffness")


def log_transmissibility_gradient(
    params: ParameterLike, frequency_hz: npt.ArrayLike
) -> tuple[ComplexArray, ComplexArray]:
    """``ln H_z`` and its derivatives with respect to the parameters.

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension; array fields broadcast against ``frequency_hz``.
    frequency_hz : array_like
        Frequency [Hz].

    Returns
    -------
    log_h : ndarray of complex
        ``ln H_z`` (real part ``ln |H|``, imaginary part the phase [rad]).
    gradient : ndarray of complex
        Shape ``(6,) + log_h.shape``: ``d ln H / d alpha, beta1, beta2, xi1, xi2``
        [per unit of each] and ``d ln H / d ln k`` [-], in :data:`SENSITIVITY_NAMES` order.
    """
    alpha, beta1, beta2, xi1, xi2, _, _ = arrays(params)
    lam = frequency_ratio(params, frequency_hz)
    c, p1, q1, _, q2 = series_elements(alpha, beta1, beta2, xi1, xi2)
    shape = np.broadcast_shapes(lam.shape, p1.shape, q1.shape, beta2.shape, q2.shape)
    d1 = np.empty(shape, dtype=np.complex128)
    d1.real = p1
    d1.imag = q1 * lam
    d2 = np.empty(shape, dtype=np.complex128)
    d2.real = beta2
    d2.imag = q2 * lam
    inv1 = 1.0 / d1
    inv2 = 1.0 / d2
    y = inv1 + inv2
    y += 1.0 / c
    l2 = lam * lam
    den = 1.0 - l2 * y
    h = 1.0 / den
    log_h = np.log(h)
    factor = l2 * h
    a1 = inv1 * inv1
    a1 *= factor
    a2 = inv2 * inv2
    a2 *= factor
    ja1 = 1j * lam * a1  # s * A1
    ja2 = 1j * lam * a2
    gradient = np.empty((6, *shape), dtype=np.complex128)
    np.multiply(-(c * c), a1, out=gradient[0])
    gradient[1] = -factor / (c * c) - (2.0 * c * (1.0 + alpha) - 1.0) * a1 - 4.0 * c * xi1 * ja1
    np.negative(a2, out=gradient[2])
    np.multiply(-2.0 * c * c, ja1, out=gradient[3])
    np.multiply(-2.0, ja2, out=gradient[4])
    # d ln H / d ln k = -(lambda/2) d ln H / d lambda = -factor Y + (j lambda / 2)(q1 A1 + q2 A2)
    gradient[5] = -factor * y + 0.5 * (q1 * ja1 + q2 * ja2)
    return np.asarray(log_h, dtype=np.complex128), gradient

"""Transmissibility of the air-spring suspension, eq. (6)-(10).

In units of the air-spring stiffness ``k`` and with ``s = j*lambda``, the
suspension between bogie and body is a spring ``c = 1 + beta1`` in series with
two Kelvin-Voigt elements (a spring parallel to a damper):

.. math::

    \\frac{1}{K(s)} = \\frac{1}{c} + \\frac{1}{c a_0 + 2 c^2 \\xi_1 s}
                     + \\frac{1}{\\beta_2 + 2 \\xi_2 s},
    \\qquad a_0 = c (1 + \\alpha) - 1,

and the body over bogie displacement is ``H = K / (K + s^2)``. This form is an
exact rewriting of eq. (8) (see ``docs/model.md``); it is evaluated here in real
arithmetic, which is faster and better conditioned than the products of eq. (8).
The printed forms eq. (8) and eq. (9)-(10) are kept as cross-checks.

All functions broadcast: parameters given as :class:`~model.ParameterArrays`
of shape ``(N, 1)`` and frequencies of shape ``(M,)`` give results of shape
``(N, M)``. The time convention is ``exp(j omega t)``: a phase lag is negative.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from model._fields import ComplexArray, FloatArray, ParameterLike, arrays, frequency_ratio
from model.series import series_elements

__all__ = [
    "normalized_compliance",
    "normalized_stiffness",
    "normalized_transmissibility",
    "transmissibility",
    "transmissibility_eq8",
    "transmissibility_modulus",
    "unwrapped_phase",
]


_Value = FloatArray | np.float64


def normalized_compliance(
    lam: npt.ArrayLike,
    alpha: npt.ArrayLike,
    beta1: npt.ArrayLike,
    beta2: npt.ArrayLike,
    xi1: npt.ArrayLike,
    xi2: npt.ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Real and imaginary part of ``1/K``, the compliance in units of ``1/k``.

    Parameters
    ----------
    lam : array_like
        Frequency ratio ``omega / omega0`` [-].
    alpha, beta1, beta2, xi1, xi2 : array_like
        Dimensionless suspension parameters [-].

    Returns
    -------
    (ndarray, ndarray)
        ``Re(1/K)`` and ``Im(1/K)`` [-], broadcast over all inputs.
    """
    lam_a = np.asarray(lam, dtype=np.float64)
    c, p1, q1, p2, q2 = series_elements(
        np.asarray(alpha, np.float64),
        np.asarray(beta1, np.float64),
        np.asarray(beta2, np.float64),
        np.asarray(xi1, np.float64),
        np.asarray(xi2, np.float64),
    )
    w1 = q1 * lam_a
    w2 = q2 * lam_a
    d1 = p1 * p1 + w1 * w1
    d2 = p2 * p2 + w2 * w2
    real = 1.0 / c + p1 / d1 + p2 / d2
    imag = -(w1 / d1 + w2 / d2)
    return np.asarray(real, np.float64), np.asarray(imag, np.float64)


def normalized_stiffness(
    lam: npt.ArrayLike,
    alpha: npt.ArrayLike,
    beta1: npt.ArrayLike,
    beta2: npt.ArrayLike,
    xi1: npt.ArrayLike,
    xi2: npt.ArrayLike,
) -> ComplexArray:
    """Complex stiffness ``K`` of the whole suspension in units of ``k`` [-].

    Parameters are as in :func:`normalized_compliance`.
    """
    yr, yi = normalized_compliance(lam, alpha, beta1, beta2, xi1, xi2)
    d = yr * yr + yi * yi
    out = np.empty(np.shape(d), dtype=np.complex128)
    out.real = yr / d
    out.imag = -yi / d
    return out


#: Elements per block of the blocked evaluation: small enough to stay in cache.
_BLOCK = 8192


def normalized_transmissibility(
    lam: npt.ArrayLike,
    alpha: npt.ArrayLike,
    beta1: npt.ArrayLike,
    beta2: npt.ArrayLike,
    xi1: npt.ArrayLike,
    xi2: npt.ArrayLike,
) -> ComplexArray:
    """``H = z / z0 = 1 / (1 - lambda^2 / K)`` as a function of the frequency ratio [-].

    Parameters are as in :func:`normalized_compliance`. Evaluated in real
    arithmetic with in-place operations, block by block along the last axis
    so that the temporaries stay in cache: this is the hot path of the fitting.
    """
    lam_a = np.asarray(lam, dtype=np.float64)
    args = [np.asarray(v, np.float64) for v in (alpha, beta1, beta2, xi1, xi2)]
    shape = np.broadcast_shapes(lam_a.shape, *(a.shape for a in args))
    if not shape:
        # everything scalar: evaluate as one element (the in-place operations need arrays)
        return normalized_transmissibility(lam_a.reshape(1), *args).reshape(())
    size = int(np.prod(shape))
    if size <= 4 * _BLOCK:
        if all(a.ndim == 0 for a in args):
            # one set (the common case): its constants as numpy scalars, nothing to broadcast
            return _transmissibility_block(lam_a, *(a[()] for a in args))
        return _transmissibility_block(lam_a, *args)
    out = np.empty(shape, dtype=np.complex128)
    # Blocks along the first axis; arrays that do not extend along it are passed whole.
    step = max(1, _BLOCK // max(1, size // shape[0]))
    for start in range(0, shape[0], step):
        sl = slice(start, start + step)
        parts = [
            a[sl] if a.ndim == len(shape) and a.shape[0] == shape[0] else a for a in (lam_a, *args)
        ]
        out[sl] = _transmissibility_block(*parts)
    return out


def _transmissibility_block(
    lam_a: FloatArray,
    alpha: _Value,
    beta1: _Value,
    beta2: _Value,
    xi1: _Value,
    xi2: _Value,
) -> ComplexArray:
    """:func:`normalized_transmissibility` on one block of float arrays (or numpy scalars).

    Scalar parameters (one set) skip the broadcasting of ``lambda``; the
    operations, and so the results to the last bit, are the same.
    """
    c, p1, q1, p2, q2 = series_elements(alpha, beta1, beta2, xi1, xi2)
    # (c depends only on beta1, which p1 and q1 depend on too)
    if all(isinstance(v, np.float64) for v in (p1, q1, p2, q2)):  # one set: no broadcasting
        shape: tuple[int, ...] = lam_a.shape
        lam_b = lam_a
    else:
        shape = np.broadcast_shapes(lam_a.shape, c.shape, p1.shape, q1.shape, p2.shape, q2.shape)
        lam_b = np.broadcast_to(lam_a, shape)
    w1 = np.multiply(q1, lam_b)
    inv1 = np.multiply(w1, w1)
    inv1 += p1 * p1
    np.reciprocal(inv1, out=inv1)
    w2 = np.multiply(q2, lam_b)
    inv2 = np.multiply(w2, w2)
    inv2 += p2 * p2
    np.reciprocal(inv2, out=inv2)
    # Y = 1/K = yr - j yi
    yr = np.multiply(p1, inv1)
    yr += p2 * inv2
    yr += 1.0 / c
    w1 *= inv1
    w2 *= inv2
    w1 += w2
    yi = w1
    l2 = np.multiply(lam_b, lam_b)
    # 1 - lambda^2 Y = dr + j di
    yr *= l2
    dr = np.subtract(1.0, yr, out=yr)
    yi *= l2
    di = yi
    den = np.multiply(dr, dr)
    den += di * di
    np.reciprocal(den, out=den)
    out = np.empty(shape, dtype=np.complex128)
    np.multiply(dr, den, out=out.real)
    np.multiply(di, den, out=out.imag)
    np.negative(out.imag, out=out.imag)
    return out


def transmissibility(params: ParameterLike, frequency_hz: npt.ArrayLike) -> ComplexArray:
    """Complex transmissibility ``H_z = z / z0``, car body over bogie displacement, eq. (6).

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension; array fields broadcast against ``frequency_hz``.
    frequency_hz : array_like
        Excitation frequency ``f`` [Hz]; ``omega = 2 pi f``.

    Returns
    -------
    ndarray of complex
        ``H_z`` [-] (``exp(j omega t)`` convention: a lag has negative phase).

    Examples
    --------
    >>> from model import SuspensionParameters, transmissibility
    >>> abs(transmissibility(SuspensionParameters(), [0.0])[0])
    1.0
    """
    alpha, beta1, beta2, xi1, xi2, _, _ = arrays(params)
    lam = frequency_ratio(params, frequency_hz)
    return normalized_transmissibility(lam, alpha, beta1, beta2, xi1, xi2)


def transmissibility_eq8(params: ParameterLike, frequency_hz: npt.ArrayLike) -> ComplexArray:
    """``H_z = A / (B - C)`` with ``A, B, C`` exactly as printed in eq. (8) [-].

    Kept as an independent cross-check of :func:`transmissibility`; slower and
    less well conditioned. Parameters as in :func:`transmissibility`.
    """
    a, b1, b2, x1, x2, _, _ = arrays(params)
    lam = frequency_ratio(params, frequency_hz)
    j = 1j
    A = (b2 + 2 * j * lam * x2) * (a + b1 * (1 + a) + 2 * j * lam * x1 * (1 + b1))
    B = ((1 + b1 - lam**2) * (1 + a + 2 * j * lam * x1) - 1) * (
        b1 * (a + 2 * j * lam * x1) + a + b1 + b2 + 2 * j * lam * (x1 + x2)
    )
    C = (b1 + (a + 2 * j * lam * x1) * (1 + b1 - lam**2)) * (
        b1 * (1 + a + 2 * j * lam * x1) + a + 2 * j * lam * x1
    )
    return np.asarray(A / (B - C), dtype=np.complex128)


def transmissibility_modulus(params: ParameterLike, frequency_hz: npt.ArrayLike) -> FloatArray:
    """``|H_z| = sqrt(A' / (B' + C'))`` with ``A', B', C'`` as printed in eq. (9)-(10) [-].

    Kept as an independent cross-check of ``abs(transmissibility(...))``.
    Parameters as in :func:`transmissibility`.
    """
    a, b1, b2, x1, x2, _, _ = arrays(params)
    lam = frequency_ratio(params, frequency_hz)
    l2 = lam * lam
    Ap = (b2 * (a + b1 * (1 + a)) - 4 * l2 * x1 * x2 * (1 + b1)) ** 2 + 4 * l2 * (
        (1 + b1) * (b2 * x1 + a * x2) + b1 * x2
    ) ** 2
    Bp = (
        (1 + b1 - l2) * (a + (1 + a) * (b1 + b2) - 4 * l2 * x1 * x2)
        - b2
        - (1 + b1) * (a + b1 * (1 + a))
    ) ** 2
    Cp = (
        4
        * l2
        * (x1 * (b2 * (1 + b1 - l2) - l2 * (b1 + 1)) + x2 * ((1 + a) * (1 + b1 - l2) - 1)) ** 2
    )
    return np.asarray(np.sqrt(Ap / (Bp + Cp)), dtype=np.float64)


def unwrapped_phase(values: npt.ArrayLike) -> FloatArray:
    """Phase of complex ``values`` [rad], unwrapped along the last axis.

    Each step between neighbours is brought into ``[-pi, pi]`` by a whole
    number of turns, as ``numpy.unwrap(numpy.angle(values))`` does, in a few
    array operations (numpy's version costs several times more on the short
    curves of a request). The two agree to rounding (a few 1e-15 rad: whole
    turns are subtracted here, numpy adds its own correction) except for a
    step of exactly an odd multiple of pi beyond one turn, where rounding to
    the even turn decides.
    """
    phase = np.asarray(np.angle(np.asarray(values)), dtype=np.float64)
    if phase.shape[-1] < 2:
        return phase
    turns = np.rint(np.diff(phase, axis=-1) * (0.5 / np.pi))
    if not turns.any():
        return phase
    out = phase.copy()
    out[..., 1:] -= (2.0 * np.pi) * np.cumsum(turns, axis=-1)
    return out

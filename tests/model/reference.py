"""An independent derivation of the model: eq. (5) solved directly.

The equations of motion (5) are written in physical units and solved as a
3x3 complex linear system at each frequency, in 40-digit arithmetic so the
reference is exact to far below the tolerances of the tests. Nothing here
uses the closed forms of the package.
"""

from __future__ import annotations

import math
from typing import Any

import mpmath
import numpy as np

from model import SuspensionParameters


def _direct_mp(p: SuspensionParameters, frequency_hz: mpmath.mpf) -> tuple[mpmath.mpc, ...]:
    """``(z, z1, z2) / z0`` and the force through the rubber spring, in the working precision."""
    m = mpmath.mpf(p.mass)
    k = mpmath.mpf(p.stiffness)
    ka = p.alpha * k
    k1 = p.beta1 * k
    k2 = p.beta2 * k
    root = 2 * mpmath.sqrt(k * m)
    c1 = p.xi1 * root
    c2 = p.xi2 * root
    w = 2 * mpmath.pi * mpmath.mpf(frequency_hz)
    j = mpmath.mpc(0, 1)
    # eq. (5) with z = Z exp(j w t): unknowns (Z, Z1, Z2), input Z0 = 1
    a = mpmath.matrix(
        [
            [k + k1 - m * w**2, -k, -k1],
            [-k, k + ka + j * w * c1, -(ka + j * w * c1)],
            [-k1, -(ka + j * w * c1), k1 + ka + j * w * c1 + k2 + j * w * c2],
        ]
    )
    rhs = mpmath.matrix([0, 0, k2 + j * w * c2])
    z, z1, z2 = mpmath.lu_solve(a, rhs)
    force = (k2 + j * w * c2) * (1 - z2)  # force through the rubber spring
    return z, z1, z2, force


def direct_solution(p: SuspensionParameters, frequency_hz: float) -> tuple[complex, ...]:
    """``(z, z1, z2) / z0`` and the transmitted force per unit ``z0`` at one frequency."""
    with mpmath.workdps(40):
        return tuple(complex(v) for v in _direct_mp(p, mpmath.mpf(frequency_hz)))


def exact_resonance(
    p: SuspensionParameters, guess_hz: float, rtol: float = 1e-3
) -> tuple[float, float]:
    """The stationary point of ``|z/z0|`` within ``rtol`` of ``guess_hz`` [Hz], and ``|z/z0|``.

    ``d|z/z0|^2/df = 0`` solved at 40 digits in the bracket ``guess_hz (1 -+ rtol)``
    (Illinois method), the derivative taken numerically in that precision; an
    error when the slope does not change sign in the bracket.
    """
    with mpmath.workdps(40):

        def slope(f: mpmath.mpf) -> mpmath.mpf:
            return mpmath.diff(lambda v: abs(_direct_mp(p, v)[0]) ** 2, f)

        f = _bracketed(slope, mpmath.mpf(guess_hz), rtol)
        return float(f), float(abs(_direct_mp(p, f)[0]))


def exact_crossing(p: SuspensionParameters, guess_hz: float, rtol: float = 1e-3) -> float:
    """The frequency within ``rtol`` of ``guess_hz`` where ``|z/z0| = 1`` [Hz], at 40 digits."""
    with mpmath.workdps(40):
        return float(_bracketed(lambda v: abs(_direct_mp(p, v)[0]) ** 2 - 1, guess_hz, rtol))


def _bracketed(fun: Any, guess: Any, rtol: float) -> mpmath.mpf:
    lo, hi = guess * (1 - mpmath.mpf(rtol)), guess * (1 + mpmath.mpf(rtol))
    if fun(lo) * fun(hi) > 0:
        raise ValueError(f"no sign change within {rtol} of {float(guess)!r}")
    return mpmath.findroot(fun, (lo, hi), solver="illinois", tol=mpmath.mpf(10) ** -32)


def direct_transmissibility(p: SuspensionParameters, frequency_hz: np.ndarray) -> np.ndarray:
    """``z / z0`` from eq. (5) at each frequency."""
    return np.array([direct_solution(p, float(f))[0] for f in frequency_hz])


def direct_dynamic_stiffness(p: SuspensionParameters, frequency_hz: np.ndarray) -> np.ndarray:
    """Force on the body per relative displacement ``z0 - z``, from eq. (5)."""
    out = []
    for f in frequency_hz:
        z, _, _, force = direct_solution(p, float(f))
        out.append(force / (1 - z))
    return np.array(out)


def float_direct_transmissibility(p: SuspensionParameters, frequency_hz: np.ndarray) -> np.ndarray:
    """The obvious implementation: a float64 ``numpy.linalg.solve`` per frequency."""
    d = p.to_dimensional()
    out = np.empty(len(frequency_hz), dtype=complex)
    for i, f in enumerate(frequency_hz):
        w = 2 * math.pi * f
        g = d.k_aux + 1j * w * d.c1
        a = np.array(
            [
                [d.k + d.k1 - d.mass * w * w, -d.k, -d.k1],
                [-d.k, d.k + g, -g],
                [-d.k1, -g, d.k1 + g + d.k2 + 1j * w * d.c2],
            ]
        )
        out[i] = np.linalg.solve(a, np.array([0, 0, d.k2 + 1j * w * d.c2]))[0]
    return out

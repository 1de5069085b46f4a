"""An independent derivation of the model: eq. (5) solved directly.

The equations of motion (5) are written in physical units and solved as a
3x3 complex linear system at each frequency, in 40-digit arithmetic so the
reference is exact to far below the tolerances of the tests. Nothing here
uses the closed forms of the package.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

from model import SuspensionParameters


def direct_solution(p: SuspensionParameters, frequency_hz: float) -> tuple[complex, ...]:
    """``(z, z1, z2) / z0`` and the transmitted force per unit ``z0`` at one frequency."""
    with mpmath.workdps(40):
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
        return complex(z), complex(z1), complex(z2), complex(force)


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

"""The naive identification a user writes from the paper: the frozen speed baseline.

Nothing here imports the project. The model is coded directly from the
paper's eq. (6) and (8) (the dimensionless A, B, C of eq. (7)) with complex
numpy; the fit is ``lmfit.minimize`` with its default method (``leastsq``,
numerical Jacobian), the five parameters bounded to [1e-4, 100] and started at
the paper's nominal values, and the residual is ``ln|H_model| - ln|H_measured|``
whatever the data hold (magnitude only).

Frozen: ``bench_fitting.py --speed`` compares the identification's time with
this one's on the same measurements in the same run. Do not tune it.
"""

from __future__ import annotations

import lmfit
import numpy as np
import numpy.typing as npt

NAMES = ("alpha", "beta1", "beta2", "xi1", "xi2")
NOMINAL = {"alpha": 0.6, "beta1": 0.1, "beta2": 4.0, "xi1": 0.2, "xi2": 0.3}
LOWER, UPPER = 1e-4, 100.0


def transmissibility(
    p: dict[str, float], frequency_hz: npt.NDArray[np.float64], mass: float, stiffness: float
) -> npt.NDArray[np.complex128]:
    """``H_z = A / (B - C)`` of eq. (6) with ``A, B, C`` as printed in eq. (8)."""
    a, b1, b2, x1, x2 = (p[n] for n in NAMES)
    lam = 2 * np.pi * frequency_hz / np.sqrt(stiffness / mass)
    j = 1j
    A = (b2 + 2 * j * lam * x2) * (a + b1 * (1 + a) + 2 * j * lam * x1 * (1 + b1))
    B = ((1 + b1 - lam**2) * (1 + a + 2 * j * lam * x1) - 1) * (
        b1 * (a + 2 * j * lam * x1) + a + b1 + b2 + 2 * j * lam * (x1 + x2)
    )
    C = (b1 + (a + 2 * j * lam * x1) * (1 + b1 - lam**2)) * (
        b1 * (1 + a + 2 * j * lam * x1) + a + 2 * j * lam * x1
    )
    return np.asarray(A / (B - C))


def fit(
    frequency_hz: npt.NDArray[np.float64],
    magnitude: npt.NDArray[np.float64],
    mass: float,
    stiffness: float,
) -> dict[str, float]:
    """The five parameters by one ``lmfit.minimize`` from the nominal values."""
    params = lmfit.Parameters()
    for name in NAMES:
        params.add(name, value=NOMINAL[name], min=LOWER, max=UPPER)
    log_measured = np.log(magnitude)

    def residual(p: lmfit.Parameters) -> npt.NDArray[np.float64]:
        values = {n: p[n].value for n in NAMES}
        h = transmissibility(values, frequency_hz, mass, stiffness)
        return np.asarray(np.log(np.abs(h)) - log_measured)

    out = lmfit.minimize(residual, params)
    return {n: float(out.params[n].value) for n in NAMES}

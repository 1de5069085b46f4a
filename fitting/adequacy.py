"""Does the model describe the data? Plain-words checks of a fit.

* **Reduced chi-square** with known noise (sigma or coherence given): a value
  far above 1 (beyond ``1 + 4 sqrt(2/dof)`` and above 1.5) means the model or
  the stated noise is wrong.
* **Runs test** (Wald-Wolfowitz) on the signs of the log-magnitude residuals,
  and of the phase residuals apart:
  far fewer runs than chance (z < -3) means structured residuals, that is,
  the model misses a feature of the data (another resonance, a nonlinearity,
  a wrong band).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = ["chi2_warning", "runs_test", "runs_warning"]


def runs_test(residuals: npt.ArrayLike) -> float:
    """z-score of the number of sign runs (negative: fewer runs than chance)."""
    r = np.asarray(residuals, dtype=float)
    signs = r[r != 0] > 0
    n1 = int(signs.sum())
    n2 = int(signs.size - n1)
    if n1 == 0 or n2 == 0:
        return -math.inf if signs.size > 10 else 0.0
    runs = 1 + int(np.count_nonzero(signs[1:] != signs[:-1]))
    n = n1 + n2
    mean = 2.0 * n1 * n2 / n + 1.0
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n * n * (n - 1.0))
    return float((runs - mean) / math.sqrt(var)) if var > 0 else 0.0


def runs_warning(residuals: npt.ArrayLike, label: str = "") -> str | None:
    """A warning when the residuals are structured, else None.

    ``label`` names which residuals (``"phase "``, say) in the message.
    """
    z = runs_test(residuals)
    if z < -3.0:
        return (
            f"the {label}residuals are structured (runs test z = {z:.1f}): the model does not "
            "describe "
            "the data over this band; look at the residual plot for a second resonance, "
            "a nonlinearity or a band the model does not cover"
        )
    return None


def chi2_warning(chi2_reduced: float, dof: int) -> str | None:
    """A warning when the reduced chi-square with known noise is far above 1."""
    if dof <= 0:
        return None
    limit = max(1.5, 1.0 + 4.0 * math.sqrt(2.0 / dof))
    if chi2_reduced > limit:
        return (
            f"reduced chi-square is {chi2_reduced:.2f} with the given noise (expected about 1): "
            "the model does not describe the data within the stated uncertainty, or the "
            "noise is understated"
        )
    return None

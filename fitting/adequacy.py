"""Does the model describe the data? Plain-words checks of a fit.

* **Reduced chi-square** with known noise (sigma or coherence given): a value
  far above 1 (beyond ``1 + 4 sqrt(2/dof)`` and above 1.5) means the model or
  the stated noise is wrong.
* **Runs test** (Wald-Wolfowitz) on the signs of the log-magnitude residuals,
  and of the phase residuals apart:
  far fewer runs than chance (z < -3) means structured residuals, that is,
  the model misses a feature of the data (another resonance, a nonlinearity,
  a wrong band).
* **Phase against magnitude**, with the noise estimated: phase residuals
  [rad] more than :data:`NOISE_RATIO_LIMIT` times the log-magnitude ones and
  above :data:`PHASE_NOISE_FLOOR_DEG`; measurement noise makes the two about
  equal (Bendat & Piersol), so the phase carries something the model does not
  (a delay, say).
* **Phase residuals**, with the noise estimated, of more than
  :data:`PHASE_RMS_LIMIT_DEG` RMS: the phase does not follow the model at all,
  though its residuals may look random (a phase in degrees read as radians and
  unwrapped is scrambled so) and weigh too little to show otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "NOISE_RATIO_LIMIT",
    "PHASE_NOISE_FLOOR_DEG",
    "PHASE_RMS_LIMIT_DEG",
    "chi2_warning",
    "misfit_warnings",
    "noise_ratio_warning",
    "phase_warning",
    "runs_test",
    "runs_warning",
]

#: RMS phase residual [deg] beyond which the phase does not follow the model.
PHASE_RMS_LIMIT_DEG = 20.0
#: Ratio of the phase [rad] to the log-magnitude [-] residuals, both estimated, beyond
#: which the phase does not follow the model (noise makes them about equal).
NOISE_RATIO_LIMIT = 3.0
#: ... and the phase residuals [deg RMS] beyond which that ratio counts.
PHASE_NOISE_FLOOR_DEG = 3.0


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


def phase_warning(phase_residuals: npt.ArrayLike) -> str | None:
    """A warning when the phase residuals [rad] exceed :data:`PHASE_RMS_LIMIT_DEG` RMS."""
    rms = math.degrees(float(np.sqrt(np.mean(np.square(np.asarray(phase_residuals, float))))))
    if rms > PHASE_RMS_LIMIT_DEG:
        return (
            f"the phase residuals are {rms:.0f} deg RMS: the measured phase does not follow "
            "the model; check its unit and sign convention"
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


def noise_ratio_warning(noise_sd: float, phase_noise_sd: float | None) -> str | None:
    """A warning when the phase residuals [rad] are far larger than the log-magnitude
    residuals [-], both estimated, and larger than :data:`PHASE_NOISE_FLOOR_DEG`:
    measurement noise makes them about equal, and a phase rounded to whole degrees
    or a phase noise of a degree is no misfit."""
    if phase_noise_sd is None or phase_noise_sd <= NOISE_RATIO_LIMIT * noise_sd:
        return None
    if math.degrees(phase_noise_sd) <= PHASE_NOISE_FLOOR_DEG:
        return None
    return (
        f"the phase residuals ({math.degrees(phase_noise_sd):.2g} deg RMS) are "
        f"{phase_noise_sd / noise_sd:.0f} times those of ln|H| ({noise_sd:.2g}); measurement "
        "noise makes them about equal, so the phase does not follow the model (a delay, its "
        "sign or its unit)"
    )


def misfit_warnings(
    statistics: Mapping[str, Any], residuals: tuple[npt.ArrayLike, npt.ArrayLike | None]
) -> list[str]:
    """Every sign that the model does not describe the data, in plain words.

    ``statistics`` are those of :func:`fitting.statistics.fit_statistics`. The
    chi-square test needs the noise known; with it estimated, the phase and the
    log-magnitude residuals are compared instead. The runs test looks at the
    log-magnitude residuals and, when it passes, at the phase residuals apart (a
    misfit shows in whichever rows weigh less).
    """
    mag, phase = residuals
    # with the noise known the chi-square speaks: a low coherence legitimately leaves
    # large (unweighted) phase residuals
    estimated = statistics["noise_estimated"]
    scrambled = None if phase is None or not estimated else phase_warning(phase)
    if not estimated:
        dof = int(statistics["n_residuals"]) - int(statistics["n_free"])
        found = [chi2_warning(statistics["chi2_reduced"], dof)]
    elif scrambled is None:  # the stronger statement of the two, when both hold
        found = [noise_ratio_warning(statistics["noise_sd"], statistics["phase_noise_sd_rad"])]
    else:
        found = []
    found.append(runs_warning(mag) or (None if phase is None else runs_warning(phase, "phase ")))
    return [w for w in (*found, scrambled) if w]

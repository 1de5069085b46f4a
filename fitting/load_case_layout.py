"""Which numbers a load-case fit estimates: the constants shared, per case, scaled or fixed.

Each constant of :mod:`model.load_constants` takes one sharing mode:

``"shared"`` (the default)
    One value for every case.
``"per_case"``
    A value of its own in each case (a rubber spring that stiffens with the
    load, a damper that changed between the measurements): one estimate per case.
``"proportional_to_pressure"`` (the orifice damping only)
    ``c1 = c1_0 * p / p_atm`` with ``p = p_g + p_atm`` the absolute pressure:
    the damping of the air flow grows with its density. ``c1_0``, the value at
    zero gauge pressure, is estimated.

A constant may be fixed instead (held at a given value, in any mode but
``per_case``). The estimated log-values form a vector ``phi``; each case's
log-constants are affine in it, ``theta_c = M_c phi + t_c``, and so are its
internal coordinates ``u_c = A theta_c + b_c`` (:mod:`fitting.load_cases`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from fitting.options import Option, check_pairs
from model.errors import OptionError, ParameterError
from model.load_constants import CONSTANT_NAMES, SHARING_MODES, mode_allowed

__all__ = ["PRIORS", "Layout", "Sharing", "check_priors", "layout"]

FloatArray = npt.NDArray[np.float64]

#: A mode of :data:`model.load_constants.SHARING_MODES`.
Sharing = Literal["shared", "per_case", "proportional_to_pressure"]


@dataclass(frozen=True)
class Layout:
    """The estimated log-values ``phi`` and how each case's log-constants follow from them.

    Attributes
    ----------
    names : list of (str, int or None)
        Each entry of ``phi``: its constant and its case (None when shared).
    maps : list of ndarray, shape (6, n)
        ``M_c`` of each case.
    offsets : list of ndarray, shape (6,)
        ``t_c`` of each case: the fixed log-values and the pressure scaling.
    sharing : dict of str to str
        The mode of each constant.
    fixed : dict of str to float
        The constants held, at their values.
    """

    names: list[tuple[str, int | None]]
    maps: list[FloatArray]
    offsets: list[FloatArray]
    sharing: dict[str, Sharing]
    fixed: dict[str, float]

    def index(self, name: str, case: int) -> int | None:
        """The entry of ``phi`` that gives ``name`` in ``case`` (None when fixed)."""
        for k, (n, c) in enumerate(self.names):
            if n == name and c in (None, case):
                return k
        return None


def _check(sharing: Mapping[str, str], fixed: Mapping[str, float]) -> None:
    for name, mode in sharing.items():
        if name not in CONSTANT_NAMES:
            raise OptionError(f"sharing.{name}", f"not a constant; choose from {CONSTANT_NAMES}")
        if not mode_allowed(name, mode):
            modes = [m for m in SHARING_MODES if mode_allowed(name, m)]
            raise OptionError(f"sharing.{name}", f"choose from {', '.join(modes)}; got {mode!r}")
    for name, value in fixed.items():
        if name not in CONSTANT_NAMES:
            raise OptionError(f"fixed.{name}", f"not a constant; choose from {CONSTANT_NAMES}")
        if sharing.get(name) == "per_case":
            raise OptionError(f"fixed.{name}", "a constant fitted per case cannot be fixed")
        v = float(value)
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"fixed.{name}", f"must be positive and finite, got {value!r}")
    if len(fixed) == len(CONSTANT_NAMES):
        raise OptionError("fixed", "every constant is fixed: leave at least one to estimate")


#: The priors option of a load-case fit: a Gaussian prior on a constant, in its unit.
PRIORS = Option(
    description="A Gaussian prior [mean, standard deviation] on a constant, in its unit.",
    flag="--prior",
    grammar="ranges",
    metavar="NAME=MEAN:SD",
    names=CONSTANT_NAMES,
    pair=("mean", "standard deviation"),
)


def check_priors(
    priors: Mapping[str, tuple[float, float]], plan: Layout
) -> dict[str, tuple[float, float]]:
    """The priors ``(mean, sd)`` on constants, checked as :func:`fitting.options.check_pairs`
    checks those of a single fit, and besides: on an estimated constant, with a positive
    mean (the constants are positive).

    Raises
    ------
    OptionError
        Naming the prior (``priors.area_slope_m``) and what is wrong.
    """
    out = check_pairs("priors", PRIORS, priors)
    for name, (mean, _) in out.items():
        if name in plan.fixed:
            raise OptionError(
                f"priors.{name}", "the constant is fixed: a prior on it has no effect"
            )
        if not mean > 0:
            raise OptionError(f"priors.{name}", f"the mean must be positive, got {mean:g}")
    return out


def layout(
    n_cases: int,
    log_pressure_ratios: list[float],
    sharing: Mapping[str, str],
    fixed: Mapping[str, float],
) -> Layout:
    """The layout of a fit of ``n_cases`` cases.

    Parameters
    ----------
    n_cases : int
        The number of load cases.
    log_pressure_ratios : list of float
        ``ln(p_c / p_atm)`` of each case (absolute over ambient pressure).
    sharing, fixed : mapping
        Modes by constant (default ``"shared"``) and values held.

    Raises
    ------
    OptionError, ParameterError
        An unknown constant or mode, a fixed per-case constant, a value not positive.
    """
    _check(sharing, fixed)
    modes: dict[str, Sharing] = {n: sharing.get(n, "shared") for n in CONSTANT_NAMES}  # type: ignore[misc]
    names: list[tuple[str, int | None]] = []
    for n in CONSTANT_NAMES:
        if n in fixed:
            continue
        names += [(n, c) for c in range(n_cases)] if modes[n] == "per_case" else [(n, None)]
    maps, offsets = [], []
    for c in range(n_cases):
        M, t = np.zeros((6, len(names))), np.zeros(6)
        for j, n in enumerate(CONSTANT_NAMES):
            if n in fixed:
                t[j] = math.log(float(fixed[n]))
            else:
                M[j, next(k for k, (m, d) in enumerate(names) if m == n and d in (None, c))] = 1.0
            if modes[n] == "proportional_to_pressure":
                t[j] += log_pressure_ratios[c]
        maps.append(M)
        offsets.append(t)
    return Layout(names, maps, offsets, modes, {k: float(v) for k, v in fixed.items()})

"""Options of an identification, validated in one place.

Every option here is reachable from the service (``options`` in the JSON body)
and from the CLI (flags of ``airspring fit``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from model.errors import IdentificationError, ParameterError
from model.parameters import DIMENSIONLESS_NAMES

__all__ = [
    "DEFAULT_BOUNDS",
    "STIFFNESS_RANGE_FACTOR",
    "FitOptions",
]

#: Default bounds of the five parameters [-].
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "alpha": (0.05, 20.0),
    "beta1": (0.001, 5.0),
    "beta2": (0.1, 100.0),
    "xi1": (0.001, 5.0),
    "xi2": (0.001, 5.0),
}

#: When ``k`` is estimated, its default bounds are ``[k/F, k*F]`` around the given value.
STIFFNESS_RANGE_FACTOR = 10.0

ALL_NAMES: tuple[str, ...] = (*DIMENSIONLESS_NAMES, "stiffness")


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise IdentificationError(f"{where}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise IdentificationError(f"{where}: must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class FitOptions:
    """Everything that shapes an identification besides the data, mass and stiffness.

    Parameters
    ----------
    fixed : mapping of str to float
        Parameters held at a value (any of ``alpha, beta1, beta2, xi1, xi2``) [-].
    bounds : mapping of str to (float, float)
        Bounds replacing :data:`DEFAULT_BOUNDS` for some parameters [-]; for
        ``stiffness`` [N/m] when it is estimated.
    priors : mapping of str to (float, float)
        Gaussian priors ``(mean, standard deviation)`` on parameters, in the
        parameter's own unit (``stiffness`` in N/m).
    band_hz : (float or None, float or None)
        Only points with ``low <= f <= high`` [Hz] are fitted.
    weighting : bool
        Use the measurement's standard deviations (sigma or coherence) as
        weights; when off, or when the measurement has none, all points weigh
        the same and the noise is estimated from the residuals.
    robust : bool
        Soft-L1 loss in the final fit, so a few outliers do not pull it.
    estimate_stiffness : bool
        Estimate ``k`` as well. Refused unless the Fisher information has full
        rank, which needs a prior on ``stiffness`` or one of the five fixed.
    intervals : {"profile", "wald"}
        95 % intervals from the profile likelihood (default, honest in curved
        valleys) or from the curvature in log-parameter space (faster).
    max_starts : int
        Quasi-random starting points of the global search.
    max_nfev : int
        Largest number of model evaluations (one parameter set at all
        frequencies counts one).
    time_budget_s : float
        Wall-time budget [s]; past it the result is marked not converged.
    seed : int
        Seed of the quasi-random starts: the same input gives the same output.
    """

    fixed: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    priors: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    band_hz: tuple[float | None, float | None] = (None, None)
    weighting: bool = True
    robust: bool = False
    estimate_stiffness: bool = False
    intervals: Literal["profile", "wald"] = "profile"
    max_starts: int = 384
    max_nfev: int = 200_000
    time_budget_s: float = 10.0
    seed: int = 0

    def __post_init__(self) -> None:
        fixed = {}
        for name, value in dict(self.fixed).items():
            if name not in DIMENSIONLESS_NAMES:
                choices = ", ".join(DIMENSIONLESS_NAMES)
                raise IdentificationError(
                    f"fixed: {name!r} is not a parameter; choose from {choices}"
                )
            fixed[name] = _number(f"fixed.{name}", value)
            if name != "beta1" and fixed[name] <= 0:
                raise ParameterError(f"fixed.{name}", f"must be positive, got {fixed[name]!r}")
        bounds = {}
        for name, pair in dict(self.bounds).items():
            if name not in ALL_NAMES:
                raise IdentificationError(
                    f"bounds: {name!r} is not a parameter; choose from {', '.join(ALL_NAMES)}"
                )
            try:
                lo, hi = pair
            except (TypeError, ValueError) as exc:
                raise IdentificationError(f"bounds.{name}: give [low, high]") from exc
            lo_f, hi_f = _number(f"bounds.{name}", lo), _number(f"bounds.{name}", hi)
            if not lo_f < hi_f:
                raise IdentificationError(f"bounds.{name}: low {lo_f} must be below high {hi_f}")
            if name != "beta1" and lo_f <= 0:
                raise IdentificationError(f"bounds.{name}: must be positive, got low {lo_f}")
            bounds[name] = (lo_f, hi_f)
        priors = {}
        for name, pair in dict(self.priors).items():
            if name not in ALL_NAMES:
                raise IdentificationError(
                    f"priors: {name!r} is not a parameter; choose from {', '.join(ALL_NAMES)}"
                )
            try:
                mean, sd = pair
            except (TypeError, ValueError) as exc:
                raise IdentificationError(
                    f"priors.{name}: give [mean, standard deviation]"
                ) from exc
            mean_f, sd_f = _number(f"priors.{name}", mean), _number(f"priors.{name}", sd)
            if sd_f <= 0:
                raise IdentificationError(f"priors.{name}: standard deviation must be positive")
            priors[name] = (mean_f, sd_f)
        for name in fixed:
            if name in priors:
                raise IdentificationError(f"{name} is both fixed and given a prior; choose one")
        try:
            band_lo, band_hi = self.band_hz
        except (TypeError, ValueError) as exc:
            raise IdentificationError("band_hz: give [low, high] in Hz (null for open)") from exc
        lo_v = None if band_lo is None else _number("band_hz", band_lo)
        hi_v = None if band_hi is None else _number("band_hz", band_hi)
        if lo_v is not None and hi_v is not None and not lo_v < hi_v:
            raise IdentificationError(f"band_hz: low {lo_v} must be below high {hi_v}")
        if self.intervals not in ("profile", "wald"):
            raise IdentificationError(f"intervals: 'profile' or 'wald', got {self.intervals!r}")
        if not (isinstance(self.max_starts, int) and 1 <= self.max_starts <= 100_000):
            raise IdentificationError("max_starts: a whole number from 1 to 100000")
        if not (isinstance(self.max_nfev, int) and 10 <= self.max_nfev <= 10_000_000):
            raise IdentificationError("max_nfev: a whole number from 10 to 10000000")
        budget = _number("time_budget_s", self.time_budget_s)
        if not 0 < budget <= 3600:
            raise IdentificationError("time_budget_s: must lie in (0, 3600] seconds")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise IdentificationError("seed: a whole number >= 0")
        if "stiffness" in bounds and not self.estimate_stiffness:
            raise IdentificationError("bounds.stiffness is given but estimate_stiffness is off")
        if "stiffness" in priors and not self.estimate_stiffness:
            raise IdentificationError("priors.stiffness is given but estimate_stiffness is off")
        object.__setattr__(self, "fixed", fixed)
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "priors", priors)
        object.__setattr__(self, "band_hz", (lo_v, hi_v))
        object.__setattr__(self, "time_budget_s", budget)

    def bounds_of(self, name: str, stiffness: float) -> tuple[float, float]:
        """The bounds in force for ``name``."""
        if name in self.bounds:
            return self.bounds[name]
        if name == "stiffness":
            return stiffness / STIFFNESS_RANGE_FACTOR, stiffness * STIFFNESS_RANGE_FACTOR
        return DEFAULT_BOUNDS[name]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form, for the provenance of a result."""
        return {
            "fixed": dict(self.fixed),
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "priors": {k: list(v) for k, v in self.priors.items()},
            "band_hz": list(self.band_hz),
            "weighting": self.weighting,
            "robust": self.robust,
            "estimate_stiffness": self.estimate_stiffness,
            "intervals": self.intervals,
            "max_starts": self.max_starts,
            "max_nfev": self.max_nfev,
            "time_budget_s": self.time_budget_s,
            "seed": self.seed,
        }

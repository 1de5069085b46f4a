"""Structured results of an identification and their JSON form (a contract)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

__all__ = ["FitResult", "ParameterEstimate", "Solution", "json_safe"]


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (strict JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalar
        return json_safe(value.item())
    return value


@dataclass(frozen=True)
class ParameterEstimate:
    """One parameter of one solution.

    Attributes
    ----------
    value : float
        Estimate [-] (``stiffness`` in N/m).
    stderr : float or None
        Standard error from the Fisher information (delta method from the
        log-parameter space); None for a fixed parameter.
    ci95 : (float or None, float or None)
        95 % interval; an end the data do not bound within the bounds is None.
    fixed : bool
        Held at its value.
    identifiable : bool
        Whether the data determine it (bounded interval, full-rank information).
    ci95_within_bounds : (float or None, float or None)
        The profile interval with the bounds of the other parameters taken as
        known: equal to ``ci95`` (its default) except where an end is set by
        another parameter's bound rather than by the data (``ci95`` leaves such
        an end None, with a warning naming the bound).
    """

    value: float
    stderr: float | None
    ci95: tuple[float | None, float | None]
    fixed: bool
    identifiable: bool
    ci95_within_bounds: tuple[float | None, float | None] | None = None

    def __post_init__(self) -> None:
        if self.ci95_within_bounds is None:
            object.__setattr__(self, "ci95_within_bounds", tuple(self.ci95))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form ``{"value", "stderr", "ci95", "fixed", "identifiable", ...}``."""
        out: dict[str, Any] = json_safe(
            {
                "value": self.value,
                "stderr": self.stderr,
                "ci95": list(self.ci95),
                "fixed": self.fixed,
                "identifiable": self.identifiable,
                "ci95_within_bounds": list(self.ci95_within_bounds or self.ci95),
            }
        )
        return out


@dataclass(frozen=True)
class Solution:
    """A parameter set that fits the data, with its uncertainty."""

    parameters: dict[str, ParameterEstimate]
    statistics: dict[str, Any]
    reason: str
    plausibility: int
    correlation_names: list[str] = field(default_factory=list)
    correlation: list[list[float]] = field(default_factory=list)
    #: what the data cannot tell about this solution's own parameters, in plain words
    warnings: list[str] = field(default_factory=list)

    def values(self) -> dict[str, float]:
        """Parameter values by name."""
        return {k: p.value for k, p in self.parameters.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON form of an alternative: parameters, statistics, reason, its warnings."""
        out: dict[str, Any] = json_safe(
            {
                "parameters": {k: p.to_dict() for k, p in self.parameters.items()},
                "statistics": self.statistics,
                "reason": self.reason,
                "plausibility": self.plausibility,
                "warnings": list(self.warnings),
            }
        )
        return out


@dataclass(frozen=True)
class FitResult:
    """Result of :func:`fitting.identify`, shaped like scipy's ``OptimizeResult``.

    Attributes
    ----------
    parameters : dict of str to ParameterEstimate
        The top-ranked solution (``alpha, beta1, beta2, xi1, xi2``, and
        ``stiffness`` when estimated).
    alternatives : list of Solution
        Other solutions inside the bounds that the data cannot distinguish
        from the best (the twin among them), ranked by the same rule.
    statistics : dict
        ``n_points, n_free, rmse_db, r_squared, chi2, chi2_reduced, aic, bic``
        and more (``noise_sd``, ``noise_estimated``).
    derived : dict
        ``equivalent_stiffness`` [N/m], ``natural_frequency_hz``,
        ``resonance_frequency_hz``, ``peak_transmissibility``,
        ``isolation_frequency_hz`` of the top solution.
    dimensional : dict
        ``k, k_aux, k1, k2`` [N/m] and ``c1, c2`` [N s/m].
    correlation : dict
        ``names`` and ``matrix``: correlations of the free log-parameters.
    residuals : dict
        ``frequency_hz``, ``log_magnitude`` (``ln|H_meas| - ln|H_model|``),
        ``phase_rad`` (None for magnitude-only data).
    warnings : list of str
        Everything the data cannot tell, in plain words.
    converged : bool
        Whether the search and the final fit finished within their budgets.
    message : str
        What happened, in words a person can act on.
    provenance : dict
        ``version``, ``input_sha256``, ``options``, ``seed``.
    nfev : int
        Model evaluations (one parameter set at all frequencies counts one).
    n_starts : int
        Starting points of the global search.
    elapsed_s : float
        Wall time [s].
    report : str
        lmfit's fit report of the final fit of the top solution, made when
        first read (from ``report_of``; it costs about a tenth of a fit with
        Wald intervals).
    report_of : callable or None
        Makes ``report``.
    diagnosis : dict or None
        When the model does not describe the data and a common mistake
        explains it (:mod:`fitting.diagnosis`): ``cause``, ``likely_cause``,
        ``fix``, the corrected fit's ``statistics`` and ``parameters``, the
        fit ``as_given``, what was ``found`` (``delay_s``), and every mistake
        ``tried``. None otherwise. The other fields are the fit of the data as
        given.
    """

    parameters: dict[str, ParameterEstimate]
    alternatives: list[Solution]
    statistics: dict[str, Any]
    derived: dict[str, float]
    dimensional: dict[str, float]
    correlation: dict[str, Any]
    residuals: dict[str, Any]
    warnings: list[str]
    converged: bool
    message: str
    provenance: dict[str, Any]
    nfev: int = 0
    n_starts: int = 0
    elapsed_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    report_of: Callable[[], str] | None = field(default=None, repr=False, compare=False)
    diagnosis: dict[str, Any] | None = None

    @cached_property
    def report(self) -> str:
        """lmfit's fit report of the final fit of the top solution ("" if none)."""
        return "" if self.report_of is None else self.report_of()

    def values(self) -> dict[str, float]:
        """Values of the top solution by name."""
        return {k: p.value for k, p in self.parameters.items()}

    def solutions(self) -> list[dict[str, float]]:
        """Values of every reported solution, top first."""
        return [self.values(), *(a.values() for a in self.alternatives)]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (strict: no NaN or infinity anywhere)."""
        out: dict[str, Any] = json_safe(
            {
                "parameters": {k: p.to_dict() for k, p in self.parameters.items()},
                "alternatives": [a.to_dict() for a in self.alternatives],
                "statistics": self.statistics,
                "derived": self.derived,
                "dimensional": self.dimensional,
                "correlation": self.correlation,
                "residuals": self.residuals,
                "warnings": list(self.warnings),
                "notes": list(self.notes),
                "converged": self.converged,
                "message": self.message,
                "nfev": self.nfev,
                "n_starts": self.n_starts,
                "elapsed_s": self.elapsed_s,
                "provenance": self.provenance,
                "diagnosis": self.diagnosis,
            }
        )
        return out

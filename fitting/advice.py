"""The warnings of an identification, in plain words and in order of importance.

Each warning has a :class:`Severity`; :func:`ordered` sorts them so that what
matters most comes first, in this order:

1. the model does not describe the data (structured residuals, a reduced
   chi-square far above 1): every number below it is then in doubt;
2. the budget ran out or the fit did not converge;
3. what the data cannot determine (twins and other equal fits, open or wide
   intervals, parameters on their bounds);
4. the rest (strongly correlated parameters, reported once per cluster).

Within one severity the warnings keep the order they were made in.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt

__all__ = [
    "HIGH_CORRELATION",
    "Advice",
    "Severity",
    "correlation_clusters",
    "equal_fits_warning",
    "not_converged_remedy",
    "not_converged_warning",
    "ordered",
]

#: |r| above which two parameters are reported as strongly correlated.
HIGH_CORRELATION = 0.99


class Severity(IntEnum):
    """How much a warning matters; lower comes first."""

    MODEL_MISFIT = 0
    CONVERGENCE = 1
    UNDETERMINED = 2
    OTHER = 3


@dataclass(frozen=True, slots=True)
class Advice:
    """One warning and its severity."""

    severity: Severity
    text: str


def ordered(advice: Iterable[Advice]) -> list[str]:
    """The texts, most severe first, each once, otherwise in the order given."""
    ranked = sorted(advice, key=lambda a: a.severity)  # stable: keeps the order within one
    return list(dict.fromkeys(a.text for a in ranked))


def correlation_clusters(
    names: Sequence[str], corr: npt.ArrayLike, threshold: float = HIGH_CORRELATION
) -> list[Advice]:
    """One warning per group of parameters joined by correlations above ``threshold``.

    Two parameters are in one group when a chain of pairs with ``|r| > threshold``
    links them; each group gets one warning naming its members (in the order of
    ``names``): a pair with its ``r``, a larger group with the largest ``|r|``
    within it. The full matrix stays in the result's ``correlation``.
    """
    signed = np.asarray(corr, dtype=float)
    linked = (np.abs(signed) > threshold) & ~np.eye(len(names), dtype=bool)
    seen: set[int] = set()
    found = []
    for start in range(len(names)):
        if start in seen or not linked[start].any():
            continue
        group, todo = {start}, [start]
        while todo:
            for j in np.flatnonzero(linked[todo.pop()]):
                if int(j) not in group:
                    group.add(int(j))
                    todo.append(int(j))
        seen |= group
        found.append(Advice(Severity.OTHER, _cluster_text(names, signed, sorted(group))))
    return found


def _cluster_text(names: Sequence[str], corr: npt.NDArray[np.float64], members: list[int]) -> str:
    if len(members) == 2:
        i, j = members
        return (
            f"{names[i]} and {names[j]} are strongly correlated (r = {corr[i, j]:+.3f}): "
            "the data determine a combination of them better than either"
        )
    r_max = max(abs(corr[i, j]) for i in members for j in members if i != j)
    return (
        f"{_and([names[i] for i in members])} are strongly correlated (|r| up to {r_max:.3f}): "
        "the data determine fewer combinations than parameters"
    )


def equal_fits_warning(count: int) -> Advice:
    """The warning that ``count`` parameter sets fit equally well (twins, other minima)."""
    return Advice(
        Severity.UNDETERMINED,
        f"{count} parameter sets fit the data equally well (see alternatives); "
        "the reported one is ranked first by physical plausibility (rubber spring stiffer "
        "than the air spring, reservoir larger than the bag). Fix or bound alpha, beta2, xi1 "
        "or xi2 from other knowledge to choose; beta1 cannot, both twins share it",
    )


def not_converged_remedy(budget_spent: bool) -> str:
    """What to do about a fit that did not converge: a larger budget if it ran out;
    otherwise (the final fit stopped at its own cap, which no option raises) nothing to
    raise."""
    if budget_spent:
        return "raise time_budget_s or max_nfev"
    return "the budget was not spent, so raising it would not help"


def not_converged_warning(reasons: Iterable[str], *, budget_spent: bool) -> Advice:
    """The warning of a fit that stopped before it converged, with the reasons."""
    return Advice(
        Severity.CONVERGENCE,
        "the fit did not converge ("
        + "; ".join(dict.fromkeys(reasons))
        + "): the result is the best found so far; "
        + not_converged_remedy(budget_spent),
    )


def _and(words: Sequence[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]

"""Warnings in order of importance, correlations once per cluster."""

from __future__ import annotations

import numpy as np

from fitting import Measurement, identify
from fitting.advice import Advice, Severity, correlation_clusters, ordered
from model import SuspensionParameters, transmissibility

NAMES = ["alpha", "beta1", "beta2", "xi1", "xi2"]


def test_the_most_severe_come_first_and_each_once() -> None:
    advice = [
        Advice(Severity.OTHER, "correlated"),
        Advice(Severity.UNDETERMINED, "twins"),
        Advice(Severity.MODEL_MISFIT, "structured"),
        Advice(Severity.CONVERGENCE, "budget"),
        Advice(Severity.UNDETERMINED, "open interval"),
        Advice(Severity.OTHER, "correlated"),
    ]
    assert ordered(advice) == ["structured", "budget", "twins", "open interval", "correlated"]


def test_a_chain_of_correlations_is_one_cluster_with_its_largest_r() -> None:
    corr = np.eye(5)
    for (i, j), r in {(0, 1): -0.995, (1, 3): 0.9991, (2, 4): 0.993, (0, 2): 0.5}.items():
        corr[i, j] = corr[j, i] = r
    texts = [a.text for a in correlation_clusters(NAMES, corr)]
    assert texts == [
        "alpha, beta1 and xi1 are strongly correlated (|r| up to 0.999): the data determine "
        "fewer combinations than parameters",
        "beta2 and xi2 are strongly correlated (r = +0.993): the data determine a combination "
        "of them better than either",
    ]


def test_no_cluster_below_the_threshold() -> None:
    corr = np.full((5, 5), 0.98)
    assert correlation_clusters(NAMES, corr) == []


def test_on_data_the_model_cannot_describe_that_warning_leads() -> None:
    """A second resonance the model lacks: the structured residuals come first."""
    f = np.geomspace(0.1, 10.0, 200)
    h = transmissibility(SuspensionParameters(), f)
    bump = 1.0 + 0.3 * np.exp(-0.5 * (np.log(f / 4.0) / 0.08) ** 2)
    data = Measurement.from_arrays(f, magnitude=np.abs(h) * bump, phase_deg=np.degrees(np.angle(h)))
    result = identify(data, mass=9600, stiffness=1.2e6, intervals="wald")
    assert result.warnings[0].startswith("the residuals are structured"), result.warnings
    correlated = [w for w in result.warnings if "strongly correlated" in w]
    assert len(correlated) <= 2, "once per cluster, not once per pair"
    assert all(result.warnings.index(w) > 0 for w in correlated)

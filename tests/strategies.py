"""Hypothesis strategies shared by the tests."""

from __future__ import annotations

import math

from hypothesis import strategies as st

from model import SuspensionParameters


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log space between ``lo`` and ``hi``."""
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def suspension_parameters(draw: st.DrawFn, *, negative_beta1: bool = True) -> SuspensionParameters:
    """Physical parameter sets over the fitting layer's default bounds."""
    alpha = draw(log_uniform(0.05, 20.0))
    if negative_beta1 and draw(st.booleans()):
        floor = -alpha / (1.0 + alpha)
        beta1 = draw(st.floats(0.9 * floor, 0.0))
    else:
        beta1 = draw(log_uniform(0.001, 5.0))
    return SuspensionParameters(
        alpha=alpha,
        beta1=beta1,
        beta2=draw(log_uniform(0.1, 100.0)),
        xi1=draw(log_uniform(0.001, 5.0)),
        xi2=draw(log_uniform(0.001, 5.0)),
        mass=draw(log_uniform(1000.0, 50000.0)),
        stiffness=draw(log_uniform(1e5, 1e7)),
    )


@st.composite
def twinnable_parameters(draw: st.DrawFn) -> SuspensionParameters:
    """Parameter sets whose twin is physical (``beta2 > beta1 (1 + beta1)``)."""
    p = draw(suspension_parameters(negative_beta1=False))
    floor = p.beta1 * (1.0 + p.beta1)
    if p.beta2 <= 1.01 * floor:
        p = p.with_values(beta2=floor * draw(st.floats(1.05, 20.0)))
    return p

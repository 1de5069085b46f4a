"""Analytic derivatives against central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given

from model import SuspensionParameters, log_transmissibility_gradient, transmissibility
from tests.strategies import suspension_parameters


@given(suspension_parameters(negative_beta1=False))
@example(  # a light damping that a relative step resolved only to round-off
    SuspensionParameters(
        alpha=4.4816890703380645,
        beta1=0.36787944117144233,
        beta2=54.598150033144236,
        xi1=1.0,
        xi2=0.0011708796207911744,
        mass=1096.6331584284585,
        stiffness=162754.79141900392,
    )
)
def test_gradient_matches_central_differences(p: SuspensionParameters) -> None:
    f = np.geomspace(0.05, 20.0, 15)
    log_h, grad = log_transmissibility_gradient(p, f)
    np.testing.assert_allclose(log_h, np.log(transmissibility(p, f)), rtol=1e-12, atol=1e-12)
    # steps in log scale: a relative step of a tiny value (xi2 = 1e-3) leaves round-off
    # of ln H over a step of 1e-9 otherwise
    eps = 1e-5
    for row, name in enumerate(["alpha", "beta1", "beta2", "xi1", "xi2", "stiffness"]):
        v = getattr(p, name)
        up = np.log(transmissibility(p.with_values(**{name: v * np.exp(eps)}), f))
        dn = np.log(transmissibility(p.with_values(**{name: v * np.exp(-eps)}), f))
        fd = (up - dn) / (2 * eps)
        scale = 1.0 if name == "stiffness" else v  # the stiffness row is d/d ln k already
        np.testing.assert_allclose(
            grad[row] * scale, fd, rtol=1e-4, atol=1e-9 + 1e-6 * np.max(np.abs(fd))
        )

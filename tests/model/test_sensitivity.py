"""Analytic derivatives against central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import given

from model import SuspensionParameters, log_transmissibility_gradient, transmissibility
from tests.strategies import suspension_parameters


@given(suspension_parameters(negative_beta1=False))
def test_gradient_matches_central_differences(p: SuspensionParameters) -> None:
    f = np.geomspace(0.05, 20.0, 15)
    log_h, grad = log_transmissibility_gradient(p, f)
    np.testing.assert_allclose(log_h, np.log(transmissibility(p, f)), rtol=1e-12, atol=1e-12)
    names = ["alpha", "beta1", "beta2", "xi1", "xi2"]
    for row, name in enumerate(names):
        v = getattr(p, name)
        h = 1e-6 * v
        up = np.log(transmissibility(p.with_values(**{name: v + h}), f))
        dn = np.log(transmissibility(p.with_values(**{name: v - h}), f))
        fd = (up - dn) / (2 * h)
        np.testing.assert_allclose(grad[row], fd, rtol=1e-4, atol=1e-7 + 1e-6 * np.max(np.abs(fd)))
    eps = 1e-6
    up = np.log(transmissibility(p.with_values(stiffness=p.stiffness * np.exp(eps)), f))
    dn = np.log(transmissibility(p.with_values(stiffness=p.stiffness * np.exp(-eps)), f))
    fd = (up - dn) / (2 * eps)
    np.testing.assert_allclose(grad[5], fd, rtol=1e-4, atol=1e-7 + 1e-6 * np.max(np.abs(fd)))

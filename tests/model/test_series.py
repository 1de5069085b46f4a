"""The series form of the suspension, the one home of ``c = 1 + beta1`` and its elements."""

from __future__ import annotations

import numpy as np
from hypothesis import given

from model import SuspensionParameters, transmissibility
from model.series import series_elements
from tests.strategies import suspension_parameters


@given(suspension_parameters())
def test_the_series_form_gives_the_transmissibility_of_eq_6(p: SuspensionParameters) -> None:
    """1/H = 1 - lambda^2 (1/c + 1/(p1 + q1 s) + 1/(p2 + q2 s)), s = j lambda."""
    c, p1, q1, p2, q2 = series_elements(p.alpha, p.beta1, p.beta2, p.xi1, p.xi2)
    lam = np.geomspace(0.05, 20.0, 50)
    s = 1j * lam
    expected = 1.0 / (1.0 - lam**2 * (1.0 / c + 1.0 / (p1 + q1 * s) + 1.0 / (p2 + q2 * s)))
    f = lam * np.sqrt(p.stiffness / p.mass) / (2 * np.pi)
    np.testing.assert_allclose(transmissibility(p, f), expected, rtol=1e-9)


def test_arrays_and_floats_give_the_same_elements() -> None:
    values = (np.array([0.6, 2.0]), np.array([0.1, -0.2]), np.array([4.0, 1.0]))
    damping = (np.array([0.2, 0.05]), np.array([0.3, 0.4]))
    batch = series_elements(*values, *damping)
    for i in range(2):
        one = series_elements(*(float(v[i]) for v in (*values, *damping)))
        assert tuple(float(x[i]) for x in batch) == tuple(one)

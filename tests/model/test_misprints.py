"""The misprint found in the paper's eq. (7), shown against eq. (5) solved directly."""

from __future__ import annotations

import numpy as np
import pytest

from model import SuspensionParameters, transmissibility
from tests.model.reference import direct_transmissibility


def eq7(p: SuspensionParameters, f: float, *, as_printed: bool) -> complex:
    """``A / (B - C)`` of eq. (7) in physical units."""
    d = p.to_dimensional()
    k, ka, k1, k2, c1, c2, m = d.k, d.k_aux, d.k1, d.k2, d.c1, d.c2, d.mass
    w = 2 * np.pi * f
    j = 1j
    a = k * (k2 + j * w * c2) * (k * (ka + j * w * c1) + k1 * (k + ka + j * w * c1))
    b = ((k + k1 - m * w**2) * (k + ka + j * w * c1) - k**2) * (
        k1 * (ka + j * w * c1) + k * (ka + k1 + k2 + j * w * c1 + j * w * c2)
    )
    first = k1 * k1 if as_printed else k * k1
    c = (first + (ka + j * w * c1) * (k + k1 - m * w**2)) * (
        k1 * (k + ka + j * w * c1) + k * (ka + j * w * c1)
    )
    return complex(a / (b - c))


@pytest.mark.parametrize("f", [0.3, 1.2, 4.0])
def test_eq7_needs_k_k1_where_k1_k1_is_printed(f: float) -> None:
    p = SuspensionParameters()
    truth = direct_transmissibility(p, np.array([f]))[0]
    assert eq7(p, f, as_printed=False) == pytest.approx(truth, rel=1e-12)
    assert eq7(p, f, as_printed=False) == pytest.approx(transmissibility(p, [f])[0], rel=1e-12)
    assert abs(eq7(p, f, as_printed=True) - truth) > 1e-3 * abs(truth)

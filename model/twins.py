"""The two parameter sets that give the same transmissibility.

In units of ``k`` the suspension is a spring ``c = 1 + beta1`` in series with
the Kelvin-Voigt elements ``(c a0, 2 c^2 xi1)`` and ``(beta2, 2 xi2)``, with
``a0 = c (1 + alpha) - 1``. Series elements commute, so swapping the two
elements leaves ``H`` unchanged at every frequency:

.. math::

    \\beta_1' = \\beta_1,\\quad \\beta_2' = c a_0,\\quad \\xi_2' = c^2 \\xi_1,\\quad
    \\alpha' = \\frac{\\beta_2 + c}{c^2} - 1,\\quad \\xi_1' = \\frac{\\xi_2}{c^2}.

The twin is physical (``alpha' > 0``) only when ``beta2 > beta1 (1 + beta1)``.
"""

from __future__ import annotations

import math

from model.parameters import SuspensionParameters
from model.series import series_elements

__all__ = ["TWIN_INVARIANT", "element_separation", "twin", "twin_values"]

#: The parameters the swap leaves as they are: ``beta1`` (the spring ``c`` in series with
#: both elements) and the air-spring stiffness ``k`` (the unit of the others).
TWIN_INVARIANT = ("beta1", "stiffness")


def twin_values(
    alpha: float, beta1: float, beta2: float, xi1: float, xi2: float
) -> tuple[float, float, float, float, float]:
    """The swapped parameter values, physical or not.

    Parameters
    ----------
    alpha, beta1, beta2, xi1, xi2 : float
        Dimensionless parameters [-].

    Returns
    -------
    tuple of float
        ``(alpha', beta1', beta2', xi1', xi2')`` [-]; ``alpha'`` may be <= 0.
    """
    c, p1, _, _, _ = series_elements(alpha, beta1, beta2, xi1, xi2)
    return ((beta2 + c) / (c * c) - 1.0, beta1, p1, xi2 / (c * c), c * c * xi1)


def twin(params: SuspensionParameters) -> SuspensionParameters | None:
    """The other parameter set with exactly the same ``H_z`` and ``k_e``, or None.

    Parameters
    ----------
    params : SuspensionParameters
        A suspension.

    Returns
    -------
    SuspensionParameters or None
        The twin (same mass and stiffness), or None when it is not physical
        (``beta2 <= beta1 (1 + beta1)`` gives ``alpha' <= 0``).

    Examples
    --------
    >>> t = twin(SuspensionParameters())
    >>> round(t.alpha, 3), round(t.beta2, 3), round(t.xi1, 3), round(t.xi2, 3)
    (3.215, 0.836, 0.248, 0.242)
    """
    a, b1, b2, x1, x2 = twin_values(
        params.alpha, params.beta1, params.beta2, params.xi1, params.xi2
    )
    if a <= 0:
        return None
    return params.with_values(alpha=a, beta1=b1, beta2=b2, xi1=x1, xi2=x2)


def element_separation(params: SuspensionParameters) -> float:
    """How far the two Kelvin-Voigt elements are from coinciding [-].

    Where ``beta2 = c a0`` and ``xi2 = c^2 xi1`` the twins merge and the five
    parameters are not even locally identifiable. This returns
    ``max(|ln(beta2 / (c a0))|, |ln(xi2 / (c^2 xi1))|)``: 0 on that surface.
    """
    e = series_elements(params.alpha, params.beta1, params.beta2, params.xi1, params.xi2)
    return max(abs(math.log(e.p2 / e.p1)), abs(math.log(e.q2 / e.q1)))

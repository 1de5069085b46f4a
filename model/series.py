"""The suspension in series form, the one home of its formula.

In units of ``k`` the suspension between bogie and body is a spring
``c = 1 + beta1`` in series with two Kelvin-Voigt elements, each a spring
``p_i`` and a damper rate ``q_i`` (impedance ``p_i + q_i s`` with
``s = j lambda``):

.. math::

    c = 1 + \\beta_1, \\quad p_1 = c\\,(c\\,(1 + \\alpha) - 1), \\quad q_1 = 2 c^2 \\xi_1,
    \\quad p_2 = \\beta_2, \\quad q_2 = 2 \\xi_2

(``docs/model.md`` derives it from eq. (5)). The transmissibility, the derived
figures, the sensitivities and the twins are written in these terms;
``fitting/kernels.py`` keeps a compiled copy, tested equal to this one.
"""

from __future__ import annotations

from typing import Generic, NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt

__all__ = ["SeriesElements", "series_elements"]

V = TypeVar("V", float, np.float64, npt.NDArray[np.float64], npt.NDArray[np.float64] | np.float64)


class SeriesElements(NamedTuple, Generic[V]):
    """The series spring ``c`` and the two Kelvin-Voigt elements ``p_i + q_i s`` [-]."""

    c: V
    p1: V
    q1: V
    p2: V
    q2: V


def series_elements(alpha: V, beta1: V, beta2: V, xi1: V, xi2: V) -> SeriesElements[V]:
    """The series form of a dimensionless parameter set (floats or arrays that broadcast).

    Parameters
    ----------
    alpha, beta1, beta2, xi1, xi2 : float or ndarray
        Dimensionless suspension parameters [-].

    Returns
    -------
    SeriesElements
        ``c, p1, q1, p2, q2`` [-].
    """
    c = 1.0 + beta1
    return SeriesElements(c, c * (c * (1.0 + alpha) - 1.0), 2.0 * c * c * xi1, beta2, 2.0 * xi2)

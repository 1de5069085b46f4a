"""The least-squares problem of a load-case fit: every case's residuals in one vector.

In log-constants ``theta_c`` each case's internal coordinates of
:class:`~fitting.problem.Problem` (``ln alpha, ln beta1, ln beta2, ln xi1,
ln xi2, ln k``) are affine, ``u_c = A theta_c + b_c``, and ``theta_c = M_c phi +
t_c`` in the estimated log-values ``phi`` (:mod:`fitting.load_case_layout`):
the joint residuals are the cases' residuals stacked, their Jacobian the
cases' Jacobians times ``A M_c``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fitting.load_case_layout import Layout, layout
from fitting.measurement import Measurement
from fitting.options import FitOptions
from fitting.problem import Problem

__all__ = ["A", "JointProblem", "LoadCase"]

FloatArray = npt.NDArray[np.float64]

#: ``u = A theta + b``: rows ln alpha, ln beta1, ln beta2, ln xi1, ln xi2, ln k; columns the
#: log-constants in :data:`model.load_constants.CONSTANT_NAMES` order.
A = np.array(
    [
        [-1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [-0.5, 0.0, 0.0, 1.0, 0.0, 0.0],
        [-0.5, 0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
)
#: Case parameters far beyond any bound the single fit would use: the joint fit bounds
#: the constants, not the cases.
_WIDE = {n: (1e-12, 1e12) for n in ("alpha", "beta1", "beta2", "xi1", "xi2")}


@dataclass(frozen=True)
class LoadCase:
    """One measurement of the air spring at one load.

    Parameters
    ----------
    measurement : Measurement
        Its transmissibility.
    mass : float
        Body mass m [kg] carried at this load.
    gauge_pressure_pa : float
        Gauge pressure p_g of the bag at this load [Pa].
    label : str
        A name for the case in results and warnings (``"tare"``, ``"laden"``).
    """

    measurement: Measurement
    mass: float
    gauge_pressure_pa: float
    label: str = ""


def _offset(case: LoadCase, ambient_pa: float) -> FloatArray:
    """``b_c``: the pressures and the mass of a case in its internal coordinates."""
    p = case.gauge_pressure_pa + ambient_pa
    log_damping = -0.5 * math.log(case.mass) - math.log(2.0) - 0.5 * math.log(p)
    return np.array([0.0, math.log(case.gauge_pressure_pa / p), -math.log(p),
                     log_damping, log_damping, math.log(p)])  # fmt: skip


class JointProblem:
    """The cases' residuals as functions of the estimated log-values ``phi``.

    Parameters
    ----------
    cases : list of LoadCase
        The load cases.
    ambient_pa : float
        p_atm [Pa].
    weighting : bool
        Weight by sigma or coherence: only when every case has them (the cases'
        residuals share one noise level otherwise).
    plan : Layout, optional
        What ``phi`` holds; by default the six constants, all shared.
    """

    def __init__(
        self,
        cases: list[LoadCase],
        ambient_pa: float,
        weighting: bool,
        plan: Layout | None = None,
    ) -> None:
        self.cases, self.ambient_pa = cases, ambient_pa
        ratios = [math.log((c.gauge_pressure_pa + ambient_pa) / ambient_pa) for c in cases]
        self.plan = plan or layout(len(cases), ratios, {}, {})
        weighting = weighting and all(c.measurement.noise_known for c in cases)
        # the stiffness given is a scale for the nondimensional frequency only: it is
        # estimated, as every case's k is, from the constants
        options = FitOptions(
            estimate_stiffness=True, bounds={**_WIDE, "stiffness": (1.0, 1e15)}, weighting=weighting
        )
        self.problems = [
            Problem(c.measurement, mass=c.mass, stiffness=1e6, options=options) for c in cases
        ]
        self.maps = [A @ M for M in self.plan.maps]
        self.offsets = [
            A @ t + _offset(c, ambient_pa) for t, c in zip(self.plan.offsets, cases, strict=True)
        ]
        self.weighted = all(pr.weighted for pr in self.problems)
        self.n_data = sum(pr.n_data for pr in self.problems)
        self.n_free = len(self.plan.names)

    def case_log_constants(self, phi: FloatArray, c: int) -> FloatArray:
        """The log-constants ``theta_c`` of case ``c`` (its own c1 when scaled)."""
        return np.asarray(phi @ self.plan.maps[c].T + self.plan.offsets[c], dtype=np.float64)

    def case_coordinates(self, phi: FloatArray, c: int) -> FloatArray:
        """Internal coordinates of case ``c`` for ``phi`` of shape (K, n) or (n,)."""
        return np.asarray(phi @ self.maps[c].T + self.offsets[c], dtype=np.float64)

    def costs(self, phis: FloatArray) -> FloatArray:
        """Sum of squared residuals of every candidate, shape ``(K,)`` (no priors are set)."""
        total = np.zeros(phis.shape[0])
        for c, pr in enumerate(self.problems):
            total += pr.cost(self.case_coordinates(phis, c))
        return total

    def residuals(self, phi: FloatArray) -> FloatArray:
        parts = []
        for c, pr in enumerate(self.problems):
            r = pr.residuals(self.case_coordinates(phi, c)[None, :])[0]
            parts.append(r[: pr.n_data])
        return np.concatenate(parts)

    def jacobian(self, phi: FloatArray) -> FloatArray:
        parts = []
        for c, pr in enumerate(self.problems):
            _, J = pr.residuals_and_jacobian(self.case_coordinates(phi, c)[None, :])
            parts.append(J[0][: pr.n_data] @ self.maps[c])
        return np.vstack(parts)

    def case_residuals(self, phi: FloatArray, c: int) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of case ``c``: ln|H| and phase [rad]."""
        return self.problems[c].data_residual_parts(self.case_coordinates(phi, c))

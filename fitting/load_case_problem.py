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
from collections.abc import Mapping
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


@dataclass(frozen=True)
class _PriorRows:
    """Gaussian priors on estimated values: ``(exp(phi_j) - mean) / sd`` for each entry."""

    index: npt.NDArray[np.intp]
    mean: FloatArray
    sd: FloatArray
    n: int

    def residuals(self, phis: FloatArray) -> FloatArray:
        return (np.exp(phis[:, self.index]) - self.mean) / self.sd

    def jacobian(self, phis: FloatArray) -> FloatArray:
        J = np.zeros((phis.shape[0], self.index.size, self.n))
        rows = np.arange(self.index.size)
        J[:, rows, self.index] = np.exp(phis[:, self.index]) / self.sd
        return J


def _prior_rows(plan: Layout, priors: Mapping[str, tuple[float, float]]) -> _PriorRows:
    """The rows of the priors: one for each estimated value of the constant (each case's own
    for a constant fitted per case; ``c1_0`` for a pressure-scaled orifice damping)."""
    rows = [(k, *priors[n]) for k, (n, _) in enumerate(plan.names) if n in priors]
    index = np.array([r[0] for r in rows], dtype=np.intp)
    mean = np.array([r[1] for r in rows], dtype=np.float64)
    sd = np.array([r[2] for r in rows], dtype=np.float64)
    return _PriorRows(index, mean, sd, len(plan.names))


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
    noise : (float, float or None)
        Noise levels the magnitude and the phase rows are divided by (the phase's
        the magnitude's when None): 1 for residuals in the data's units.
    priors : mapping of str to (float, float), optional
        Gaussian priors ``(mean, sd)`` on constants, in their units: rows added to
        the residuals (checked by :func:`fitting.load_case_layout.check_priors`).
    """

    def __init__(
        self,
        cases: list[LoadCase],
        ambient_pa: float,
        weighting: bool,
        plan: Layout | None = None,
        *,
        noise: tuple[float, float | None] = (1.0, None),
        priors: Mapping[str, tuple[float, float]] | None = None,
    ) -> None:
        self.cases, self.ambient_pa = cases, ambient_pa
        ratios = [math.log((c.gauge_pressure_pa + ambient_pa) / ambient_pa) for c in cases]
        self.plan = plan or layout(len(cases), ratios, {}, {})
        self.weighting = weighting
        weighting = weighting and all(c.measurement.noise_known for c in cases)
        # the stiffness given is a scale for the nondimensional frequency only: it is
        # estimated, as every case's k is, from the constants
        options = FitOptions(
            estimate_stiffness=True, bounds={**_WIDE, "stiffness": (1.0, 1e15)}, weighting=weighting
        )
        self.noise = noise
        self.problems = [
            Problem(c.measurement, mass=c.mass, stiffness=1e6, options=options,
                    noise_scale=noise[0], phase_noise_scale=noise[1])
            for c in cases
        ]  # fmt: skip
        self.maps = [A @ M for M in self.plan.maps]
        self.offsets = [
            A @ t + _offset(c, ambient_pa) for t, c in zip(self.plan.offsets, cases, strict=True)
        ]
        self.weighted = all(pr.weighted for pr in self.problems)
        self.n_data = sum(pr.n_data for pr in self.problems)
        self.n_free = len(self.plan.names)
        self.priors = dict(priors or {})
        self._prior = _prior_rows(self.plan, self.priors)
        self.n_priors = int(self._prior.index.size)

    def rescaled(
        self, noise: tuple[float, float | None], priors: Mapping[str, tuple[float, float]]
    ) -> JointProblem:
        """The same problem with its data rows in units of the noise (magnitude, phase) and
        the priors' rows added: its sum of squares is a chi-square."""
        return JointProblem(
            self.cases, self.ambient_pa, self.weighting, self.plan, noise=noise, priors=priors
        )

    def case_log_constants(self, phi: FloatArray, c: int) -> FloatArray:
        """The log-constants ``theta_c`` of case ``c`` (its own c1 when scaled)."""
        return np.asarray(phi @ self.plan.maps[c].T + self.plan.offsets[c], dtype=np.float64)

    def case_coordinates(self, phi: FloatArray, c: int) -> FloatArray:
        """Internal coordinates of case ``c`` for ``phi`` of shape (K, n) or (n,)."""
        return np.asarray(phi @ self.maps[c].T + self.offsets[c], dtype=np.float64)

    def costs(self, phis: FloatArray) -> FloatArray:
        """Sum of squared residuals (the priors' rows too) of every candidate, shape ``(K,)``."""
        total = np.sum(self._prior.residuals(phis) ** 2, axis=1)
        for c, pr in enumerate(self.problems):
            total += pr.cost(self.case_coordinates(phis, c))
        return np.asarray(total, dtype=np.float64)

    def residual_batch(self, phis: FloatArray) -> FloatArray:
        """Residuals ``(K, n_data + n_priors)`` of ``K`` candidates, the priors' last."""
        parts = [pr.residuals(self.case_coordinates(phis, c))[:, : pr.n_data]
                 for c, pr in enumerate(self.problems)]  # fmt: skip
        return np.concatenate([*parts, self._prior.residuals(phis)], axis=1)

    def evaluate(self, phis: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Residuals ``(K, n_data + n_priors)`` and Jacobian ``(K, n_data + n_priors, n)``."""
        rs, Js = [], []
        for c, pr in enumerate(self.problems):
            r, J = pr.residuals_and_jacobian(self.case_coordinates(phis, c))
            rs.append(r[:, : pr.n_data])
            Js.append(J[:, : pr.n_data] @ self.maps[c])
        rs.append(self._prior.residuals(phis))
        Js.append(self._prior.jacobian(phis))
        return np.concatenate(rs, axis=1), np.concatenate(Js, axis=1)

    def residuals(self, phi: FloatArray) -> FloatArray:
        return np.asarray(self.residual_batch(phi[None, :])[0], dtype=np.float64)

    def jacobian(self, phi: FloatArray) -> FloatArray:
        return np.asarray(self.evaluate(phi[None, :])[1][0], dtype=np.float64)

    def case_residuals(self, phi: FloatArray, c: int) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of case ``c``: ln|H| and phase [rad]."""
        return self.problems[c].data_residual_parts(self.case_coordinates(phi, c))

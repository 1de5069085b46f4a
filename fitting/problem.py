"""The least-squares problem of an identification, evaluated for many candidates at once.

Residuals are the weighted complex log-ratio of model and measurement,

.. math::

    r_{|H|} = w_m (\\ln|H_{model}| - \\ln|H_{meas}|),\\qquad
    r_\\varphi = w_\\varphi\\, \\mathrm{wrap}(\\varphi_{model} - \\varphi_{meas}),

(the phase rows only for complex data), followed by one row
``(theta - mean) / sd`` per Gaussian prior. Free parameters are handled in
internal coordinates ``u``: ``u = ln(theta)`` for positive bounds (every
default), ``u = theta`` for a ``beta1`` whose lower bound is not positive.
Candidates are the rows of an array ``U`` of shape ``(K, n_free)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fitting.measurement import Measurement
from fitting.options import FitOptions
from model import log_transmissibility_gradient, normalized_transmissibility
from model.parameters import DIMENSIONLESS_NAMES

__all__ = ["Problem"]

FloatArray = npt.NDArray[np.float64]

_GRAD_ROW = {name: i for i, name in enumerate((*DIMENSIONLESS_NAMES, "stiffness"))}


@dataclass(frozen=True)
class _Values:
    """Parameter arrays without validation (the optimiser keeps them in bounds)."""

    alpha: FloatArray
    beta1: FloatArray
    beta2: FloatArray
    xi1: FloatArray
    xi2: FloatArray
    mass: FloatArray
    stiffness: FloatArray


class Problem:
    """Residuals and Jacobian of one identification.

    Parameters
    ----------
    measurement : Measurement
        The data (already cut to the band).
    mass : float
        Body mass [kg].
    stiffness : float
        Air-spring stiffness ``k`` [N/m]: fixed, or the centre of its bounds
        when estimated.
    options : FitOptions
        Fixed parameters, bounds, priors, weighting.
    noise_scale : float
        Divides every data residual: 1 when the measurement's standard
        deviations are used, the estimated noise level otherwise.
    """

    def __init__(
        self,
        measurement: Measurement,
        *,
        mass: float,
        stiffness: float,
        options: FitOptions,
        noise_scale: float = 1.0,
    ) -> None:
        self.measurement = measurement
        self.mass = float(mass)
        self.stiffness = float(stiffness)
        self.options = options
        self.noise_scale = float(noise_scale)
        names = [n for n in DIMENSIONLESS_NAMES if n not in options.fixed]
        if options.estimate_stiffness:
            names.append("stiffness")
        self.free: tuple[str, ...] = tuple(names)
        self.fixed: dict[str, float] = dict(options.fixed)
        lo, hi, log = [], [], []
        for name in self.free:
            b = options.bounds_of(name, self.stiffness)
            is_log = b[0] > 0
            log.append(is_log)
            lo.append(np.log(b[0]) if is_log else b[0])
            hi.append(np.log(b[1]) if is_log else b[1])
        self.lower = np.array(lo, dtype=np.float64)
        self.upper = np.array(hi, dtype=np.float64)
        self.is_log = np.array(log, dtype=bool)
        self.frequency_hz = measurement.frequency_hz
        self.log_magnitude = np.log(measurement.magnitude)
        self.phase = measurement.phase_rad
        use_sigma = options.weighting and measurement.noise_known
        self.weighted = use_sigma
        n = measurement.n_points
        if use_sigma:
            assert measurement.sigma_log_magnitude is not None
            w_m = 1.0 / measurement.sigma_log_magnitude
            w_p = None if measurement.sigma_phase is None else 1.0 / measurement.sigma_phase
        else:
            w_m = np.ones(n)
            w_p = None if self.phase is None else np.ones(n)
        self.w_mag = w_m / self.noise_scale
        self.w_phase = (
            None if self.phase is None else (w_p if w_p is not None else w_m) / (self.noise_scale)
        )
        self.priors = [(k, m, s) for k, (m, s) in options.priors.items()]
        self.n_data = n if self.phase is None else 2 * n
        self.n_residuals = self.n_data + len(self.priors)

    # -- coordinates ---------------------------------------------------------------
    @property
    def n_free(self) -> int:
        """Number of free parameters."""
        return len(self.free)

    def to_internal(self, values: dict[str, float]) -> FloatArray:
        """Internal coordinates of a parameter dict (free parameters only)."""
        u = np.array([values[n] for n in self.free], dtype=np.float64)
        return np.where(self.is_log, np.log(np.where(self.is_log, u, 1.0)), u)

    def values(self, U: FloatArray) -> dict[str, FloatArray]:
        """Parameter values, shape ``(K,)`` each, for internal coordinates ``U`` (K, n_free)."""
        theta = np.where(self.is_log, np.exp(U), U)
        out: dict[str, FloatArray] = {}
        k = U.shape[0]
        for name in DIMENSIONLESS_NAMES:
            if name in self.fixed:
                out[name] = np.full(k, self.fixed[name])
        for i, name in enumerate(self.free):
            out[name] = theta[:, i]
        if "stiffness" not in out:
            out["stiffness"] = np.full(k, self.stiffness)
        return out

    def value_dict(self, u: FloatArray) -> dict[str, float]:
        """All six parameter values (five and ``stiffness``) of one candidate."""
        v = self.values(u[None, :])
        return {name: float(v[name][0]) for name in (*DIMENSIONLESS_NAMES, "stiffness")}

    def clip(self, U: FloatArray) -> FloatArray:
        """``U`` moved inside the bounds."""
        return np.clip(U, self.lower, self.upper)

    def _batch(self, U: FloatArray) -> _Values:
        v = self.values(U)
        col = {k: a[:, None] for k, a in v.items()}
        return _Values(
            alpha=col["alpha"],
            beta1=col["beta1"],
            beta2=col["beta2"],
            xi1=col["xi1"],
            xi2=col["xi2"],
            mass=np.array([[self.mass]]),
            stiffness=col["stiffness"],
        )

    # -- residuals -----------------------------------------------------------------
    def _data_residuals(self, log_h: npt.NDArray[np.complex128]) -> FloatArray:
        r_m = (log_h.real - self.log_magnitude) * self.w_mag
        if self.phase is None:
            return np.asarray(r_m, dtype=np.float64)
        assert self.w_phase is not None
        d = log_h.imag - self.phase
        d = (d + np.pi) % (2.0 * np.pi) - np.pi
        return np.concatenate([r_m, d * self.w_phase], axis=-1)

    def _prior_residuals(self, U: FloatArray) -> FloatArray:
        if not self.priors:
            return np.zeros((U.shape[0], 0))
        v = self.values(U)
        return np.stack([(v[name] - m) / s for name, m, s in self.priors], axis=-1)

    def log_model(self, U: FloatArray) -> npt.NDArray[np.complex128]:
        """``ln H_model`` of each candidate at each frequency, shape ``(K, n_points)``."""
        b = self._batch(U)
        lam = 2.0 * np.pi * self.frequency_hz / np.sqrt(b.stiffness / b.mass)
        h = normalized_transmissibility(lam, b.alpha, b.beta1, b.beta2, b.xi1, b.xi2)
        return np.asarray(np.log(h), dtype=np.complex128)

    def residuals(self, U: FloatArray) -> FloatArray:
        """Residual vectors, shape ``(K, n_residuals)``."""
        r = self._data_residuals(self.log_model(U))
        return np.concatenate([r, self._prior_residuals(U)], axis=-1)

    def cost(self, U: FloatArray) -> FloatArray:
        """Sum of squared residuals of each candidate, shape ``(K,)``."""
        r = self.residuals(U)
        return np.asarray(np.einsum("ij,ij->i", r, r), dtype=np.float64)

    def residuals_and_jacobian(self, U: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Residuals ``(K, R)`` and their Jacobian in internal coordinates ``(K, R, n_free)``."""
        b = self._batch(U)
        log_h, grad = log_transmissibility_gradient(b, self.frequency_hz)
        r = np.concatenate([self._data_residuals(log_h), self._prior_residuals(U)], axis=-1)
        theta = np.where(self.is_log, np.exp(U), U)
        jac = np.empty((U.shape[0], self.n_residuals, self.n_free))
        n = self.measurement.n_points
        for i, name in enumerate(self.free):
            g = grad[_GRAD_ROW[name]]
            # d/du: theta for log coordinates; ln k row is already per unit ln k
            if name == "stiffness":
                scale = np.ones(U.shape[0]) if self.is_log[i] else 1.0 / theta[:, i]
            else:
                scale = theta[:, i] if self.is_log[i] else np.ones(U.shape[0])
            jac[:, :n, i] = g.real * self.w_mag * scale[:, None]
            if self.phase is not None:
                assert self.w_phase is not None
                jac[:, n : 2 * n, i] = g.imag * self.w_phase * scale[:, None]
            for j, (pname, _, s) in enumerate(self.priors):
                dprior = (theta[:, i] if self.is_log[i] else 1.0) / s if pname == name else 0.0
                jac[:, self.n_data + j, i] = dprior
        return r, jac

    def data_residual_parts(self, u: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of one candidate: ``ln|H_meas| - ln|H_model|`` and phase [rad]."""
        log_h = self.log_model(u[None, :])[0]
        mag = self.log_magnitude - log_h.real
        if self.phase is None:
            return mag, None
        d = self.phase - log_h.imag
        return mag, (d + np.pi) % (2.0 * np.pi) - np.pi

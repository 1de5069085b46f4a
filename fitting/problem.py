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

import copy
from typing import Any

import numpy as np
import numpy.typing as npt

from fitting import kernels
from fitting.measurement import Measurement
from fitting.options import FitOptions
from model.parameters import DIMENSIONLESS_NAMES

__all__ = ["Problem"]

FloatArray = npt.NDArray[np.float64]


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
        deviations are used, the estimated noise level otherwise (of
        ``ln|H|`` [-]).
    phase_noise_scale : float, optional
        Divides the phase residuals instead, when the phase noise level
        [rad] is estimated apart from the magnitude's.
    """

    def __init__(
        self,
        measurement: Measurement,
        *,
        mass: float,
        stiffness: float,
        options: FitOptions,
        noise_scale: float = 1.0,
        phase_noise_scale: float | None = None,
    ) -> None:
        self.measurement = measurement
        self.mass = float(mass)
        self.stiffness = float(stiffness)
        self.options = options
        self.noise_scale = float(noise_scale)
        self.phase_noise_scale = float(
            noise_scale if phase_noise_scale is None else phase_noise_scale
        )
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
        else:  # equal weights, or relative ones (a converted dynamic stiffness)
            rel = measurement.relative_sigma
            w_m = np.ones(n) if rel is None else 1.0 / rel
            w_p = None if self.phase is None else w_m
        #: the weights of the data rows when the noise level is estimated, for statistics
        self.relative_weights = w_m if not use_sigma else np.ones(n)
        self.w_mag = w_m / self.noise_scale
        self.w_phase = (
            None
            if self.phase is None
            else (w_p if w_p is not None else w_m) / self.phase_noise_scale
        )
        self.priors = [(k, m, s) for k, (m, s) in options.priors.items()]
        self.n_points = n
        self.n_data = n if self.phase is None else 2 * n
        self.n_residuals = self.n_data + len(self.priors)
        self._lam = 2.0 * np.pi * self.frequency_hz / np.sqrt(self.stiffness / self.mass)
        self._h_meas = None if self.phase is None else np.exp(self.log_magnitude + 1j * self.phase)
        self.data = self._pack()

    def _pack(self) -> tuple[Any, ...]:
        """This problem's constants as the tuple of :mod:`fitting.kernels`."""
        full = np.array([self.fixed.get(name, 1.0) for name in DIMENSIONLESS_NAMES])
        to_full = [
            -1 if name == "stiffness" else DIMENSIONLESS_NAMES.index(name) for name in self.free
        ]
        prior_col = [self.free.index(n) if n in self.free else -1 for n, _, _ in self.priors]
        const = {**self.fixed, "stiffness": self.stiffness}
        return kernels.pack(
            lam=self._lam,
            log_magnitude=self.log_magnitude,
            w_mag=self.w_mag,
            h_meas=self._h_meas,
            w_phase=self.w_phase,
            full=full,
            to_full=np.array(to_full, dtype=np.int64),
            is_log=self.is_log,
            k_col=self.free.index("stiffness") if "stiffness" in self.free else -1,
            k_ref=self.stiffness,
            prior_col=np.array(prior_col, dtype=np.int64),
            prior_const=np.array([const.get(n, np.nan) for n, _, _ in self.priors]),
            prior_mean=np.array([m for _, m, _ in self.priors], dtype=np.float64),
            prior_sd=np.array([sd for _, _, sd in self.priors], dtype=np.float64),
        )

    def coarse(self, n_max: int = 64) -> Problem:
        """The same problem on at most ``n_max`` of the frequencies, spread evenly by index.

        For the rough stages of the global search, where only the basin matters:
        each evaluation costs a fraction of the full one. Both band ends are kept.
        """
        n = self.n_points
        if n <= n_max:
            return self
        keep = np.unique(np.round(np.linspace(0, n - 1, n_max)).astype(int))
        out = copy.copy(self)
        out.frequency_hz = self.frequency_hz[keep]
        out.log_magnitude = self.log_magnitude[keep]
        out.phase = None if self.phase is None else self.phase[keep]
        out.w_mag = self.w_mag[keep]
        out.w_phase = None if self.w_phase is None else self.w_phase[keep]
        out._lam = self._lam[keep]
        out._h_meas = None if self._h_meas is None else self._h_meas[keep]
        out.n_points = keep.size
        out.n_data = keep.size if self.phase is None else 2 * keep.size
        out.n_residuals = out.n_data + len(self.priors)
        out.data = out._pack()
        return out

    def with_bounds(self, lower: FloatArray, upper: FloatArray) -> Problem:
        """The same problem with other bounds (internal coordinates, one per free parameter)."""
        out = copy.copy(self)
        out.lower = np.array(lower, dtype=np.float64)
        out.upper = np.array(upper, dtype=np.float64)
        return out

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
        # np.minimum(np.maximum()) is np.clip's result (NaN stays NaN) at a fraction of
        # its call overhead, which dominates on the few candidates of a profile's round
        return np.minimum(np.maximum(U, self.lower), self.upper)

    # -- residuals -----------------------------------------------------------------
    def _candidates(self, U: FloatArray) -> FloatArray:
        U = np.ascontiguousarray(U, dtype=np.float64)
        if U.ndim != 2 or U.shape[1] != self.n_free:
            raise ValueError(f"candidates must have shape (K, {self.n_free}), not {U.shape}")
        return U

    def residuals(self, U: FloatArray) -> FloatArray:
        """Residual vectors, shape ``(K, n_residuals)``."""
        r, _ = kernels.evaluate_batch(self._candidates(U), self.data, self.n_residuals, False)
        return np.asarray(r, dtype=np.float64)

    def cost(self, U: FloatArray) -> FloatArray:
        """Sum of squared residuals of each candidate, shape ``(K,)``."""
        return np.asarray(
            kernels.cost_batch(self._candidates(U), self.data, self.n_residuals),
            dtype=np.float64,
        )

    def residuals_and_jacobian(self, U: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Residuals ``(K, R)`` and their Jacobian in internal coordinates ``(K, R, n_free)``."""
        r, Jt = kernels.evaluate_batch(self._candidates(U), self.data, self.n_residuals, True)
        # the kernel writes each column contiguously; J is a view of that
        return np.asarray(r, dtype=np.float64), np.asarray(Jt, dtype=np.float64).transpose(0, 2, 1)

    def gradient_along(self, U: FloatArray, coordinate: npt.NDArray[np.int64]) -> FloatArray:
        """Per candidate ``U[c]``, the derivative of its sum of squares in internal coordinate
        ``coordinate[c]``, shape ``(K,)``."""
        index = np.ascontiguousarray(coordinate, dtype=np.int64)
        if index.shape != (U.shape[0],) or (
            index.size and not 0 <= index.min() <= index.max() < self.n_free
        ):
            raise ValueError(
                f"one coordinate of 0..{self.n_free - 1} per candidate, not {coordinate}"
            )
        g = kernels.gradient_along(self._candidates(U), index, self.data, self.n_residuals)
        return np.asarray(g, dtype=np.float64)

    def data_residual_parts(self, u: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of one candidate: ``ln|H_meas| - ln|H_model|`` and phase [rad]."""
        r = self.residuals(u[None, :])[0]
        n = self.n_points
        mag = -r[:n] / self.w_mag
        if self.w_phase is None:
            return mag, None
        return mag, -r[n : 2 * n] / self.w_phase

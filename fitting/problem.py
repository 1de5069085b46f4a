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

import numpy as np
import numpy.typing as npt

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
        else:
            w_m = np.ones(n)
            w_p = None if self.phase is None else np.ones(n)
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
        # constants of the fused evaluation (:meth:`_evaluate`)
        self._full = np.array([self.fixed.get(name, 1.0) for name in DIMENSIONLESS_NAMES])
        self._to_full = [
            (i, DIMENSIONLESS_NAMES.index(name))
            for i, name in enumerate(self.free)
            if name != "stiffness"
        ]
        self._k_col = self.free.index("stiffness") if "stiffness" in self.free else None
        self._lam = 2.0 * np.pi * self.frequency_hz / np.sqrt(self.stiffness / self.mass)
        self._h_meas = None if self.phase is None else np.exp(self.log_magnitude + 1j * self.phase)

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
        return np.clip(U, self.lower, self.upper)

    # -- residuals -----------------------------------------------------------------
    def _prior_residuals(self, U: FloatArray) -> FloatArray:
        if not self.priors:
            return np.zeros((U.shape[0], 0))
        v = self.values(U)
        return np.stack([(v[name] - m) / s for name, m, s in self.priors], axis=-1)

    def _evaluate(self, U: FloatArray, jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        """Residuals and (optionally) their Jacobian, fused in one pass.

        With ``D1 = c a0 + 2 c^2 xi1 s``, ``D2 = beta2 + 2 xi2 s``, ``s = j lambda``,
        ``Y = 1/c + 1/D1 + 1/D2`` and ``den = 1 - lambda^2 Y``, the log-ratio is
        ``ln(H_model / H_meas) = -ln(den H_meas)`` (its imaginary part is the
        phase difference already wrapped to ``(-pi, pi]``). Every derivative
        ``d ln H / d theta = lambda^2 H dY/d theta`` (see
        :mod:`model.sensitivity`) is a combination, with per-candidate
        coefficients, of six arrays: ``F = lambda^2 H``, ``F/D1^2``,
        ``s F/D1^2``, ``F/D2^2``, ``s F/D2^2`` and ``F Y``; the Jacobian is one
        batched product of those with the coefficient matrix.
        """
        k = U.shape[0]
        theta = np.where(self.is_log, np.exp(U), U)
        full = np.empty((k, 5))
        full[:] = self._full
        for i, j in self._to_full:
            full[:, j] = theta[:, i]
        alpha, beta1, beta2, xi1, xi2 = (full[:, j, None] for j in range(5))
        if self._k_col is None:
            lam: FloatArray = self._lam
        else:
            lam = self._lam * np.sqrt(self.stiffness / theta[:, self._k_col, None])
        l2 = lam * lam
        c = 1.0 + beta1
        p1 = c * (c * (1.0 + alpha) - 1.0)
        q1 = 2.0 * c * c * xi1
        q2 = 2.0 * xi2
        # real arithmetic throughout: 1/D = (p - j w) m with m = 1/(p^2 + w^2)
        w1 = q1 * lam
        w2 = q2 * lam
        m1 = 1.0 / (p1 * p1 + w1 * w1)
        m2 = 1.0 / (beta2 * beta2 + w2 * w2)
        i1r, i1i = p1 * m1, -w1 * m1
        i2r, i2i = beta2 * m2, -w2 * m2
        yr = i1r + i2r
        yr += 1.0 / c
        yi = i1i + i2i
        dr = 1.0 - l2 * yr
        di = -l2 * yi
        mod2 = dr * dr + di * di
        n = self.n_points
        r = np.empty((k, self.n_residuals))
        rm = r[:, :n]
        np.log(mod2, out=rm)
        rm *= -0.5
        rm -= self.log_magnitude
        rm *= self.w_mag
        if self._h_meas is not None:
            assert self.w_phase is not None
            # arg(den H_meas) is minus the phase residual, wrapped to (-pi, pi]
            hr, hi = self._h_meas.real, self._h_meas.imag
            rp = r[:, n : 2 * n]
            np.arctan2(dr * hi + di * hr, dr * hr - di * hi, out=rp)
            rp *= -self.w_phase
        if self.priors:
            r[:, self.n_data :] = self._prior_residuals(U)
        if not jacobian:
            return r, None
        # F = lambda^2 / den, G = F / D^2
        inv_mod = l2 / mod2
        fr, fi = dr * inv_mod, -di * inv_mod
        s1r, s1i = i1r * i1r - i1i * i1i, 2.0 * i1r * i1i
        s2r, s2i = i2r * i2r - i2i * i2i, 2.0 * i2r * i2i
        g1r, g1i = fr * s1r - fi * s1i, fr * s1i + fi * s1r
        g2r, g2i = fr * s2r - fi * s2i, fr * s2i + fi * s2r
        basis = np.zeros((k, 6, self.n_residuals))
        for col, (re, im) in enumerate(
            (
                (fr, fi),
                (g1r, g1i),
                (-lam * g1i, lam * g1r),
                (g2r, g2i),
                (-lam * g2i, lam * g2r),
                (fr * yr - fi * yi, fr * yi + fi * yr),
            )
        ):
            np.multiply(re, self.w_mag, out=basis[:, col, :n])
            if self._h_meas is not None:
                assert self.w_phase is not None
                np.multiply(im, self.w_phase, out=basis[:, col, n : 2 * n])
        coef = np.zeros((k, 6, self.n_free))
        one = np.ones(k)
        a, x1 = alpha[:, 0], xi1[:, 0]
        cc = c[:, 0]
        for i, name in enumerate(self.free):
            if name == "alpha":
                coef[:, 1, i] = -cc * cc
            elif name == "beta1":
                coef[:, 0, i] = -1.0 / (cc * cc)
                coef[:, 1, i] = -(2.0 * cc * (1.0 + a) - 1.0)
                coef[:, 2, i] = -4.0 * cc * x1
            elif name == "beta2":
                coef[:, 3, i] = -one
            elif name == "xi1":
                coef[:, 2, i] = -2.0 * cc * cc
            elif name == "xi2":
                coef[:, 4, i] = -2.0 * one
            else:  # ln k: only lambda moves, d ln lambda / d ln k = -1/2
                coef[:, 5, i] = -one
                coef[:, 2, i] = 0.5 * q1[:, 0]
                coef[:, 4, i] = 0.5 * q2[:, 0]
            # d/du: theta for log coordinates; the ln k column is already per unit ln k
            if name == "stiffness":
                if not self.is_log[i]:
                    coef[:, :, i] /= theta[:, i, None]
            elif self.is_log[i]:
                coef[:, :, i] *= theta[:, i, None]
        # (K, n_free, R) in memory, returned as its (K, R, n_free) view: no copy
        jac = (coef.transpose(0, 2, 1) @ basis).transpose(0, 2, 1)
        for j, (pname, _, sd) in enumerate(self.priors):
            if pname in self.free:
                i = self.free.index(pname)
                jac[:, self.n_data + j, i] = (theta[:, i] if self.is_log[i] else 1.0) / sd
        return r, jac

    def residuals(self, U: FloatArray) -> FloatArray:
        """Residual vectors, shape ``(K, n_residuals)``."""
        return self._evaluate(U, jacobian=False)[0]

    def cost(self, U: FloatArray) -> FloatArray:
        """Sum of squared residuals of each candidate, shape ``(K,)``."""
        r = self.residuals(U)
        return np.asarray(np.einsum("ij,ij->i", r, r), dtype=np.float64)

    def residuals_and_jacobian(self, U: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Residuals ``(K, R)`` and their Jacobian in internal coordinates ``(K, R, n_free)``."""
        r, jac = self._evaluate(U, jacobian=True)
        assert jac is not None
        return r, jac

    def data_residual_parts(self, u: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Unweighted residuals of one candidate: ``ln|H_meas| - ln|H_model|`` and phase [rad]."""
        r = self.residuals(u[None, :])[0]
        n = self.n_points
        mag = -r[:n] / self.w_mag
        if self.w_phase is None:
            return mag, None
        return mag, -r[n : 2 * n] / self.w_phase

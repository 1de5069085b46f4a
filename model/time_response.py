"""State-space realisation of the equations of motion, eq. (5), and time responses.

The nodes ``z1`` (between bag and orifice) and ``z2`` (between air spring and
rubber spring) are massless with dampers, so each is a first-order state. With
the bogie displacement ``z0`` as input its velocity enters through ``c2``; to
keep the realisation proper the node states are taken relative to the bogie:

.. math::

    x = [z,\\ \\dot z,\\ e_1 = z_1 - z_0,\\ e_2 = z_2 - z_0]^T,\\qquad u = z_0,\\qquad y = z.

Adding the second and third lines of eq. (5) gives
``c2 de2/dt = -[k (e1 + u - z) + k1 (e2 + u - z) + k2 e2]``, and the second line
gives ``c1 (de1/dt - de2/dt) = -[k (e1 + u - z) + alpha k (e1 - e2)]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.linalg import expm

from model._fields import ComplexArray, FloatArray
from model.errors import ParameterError
from model.parameters import SuspensionParameters

__all__ = [
    "StateSpace",
    "TimeResponse",
    "body_response",
    "simulate",
    "sine_response",
    "state_space",
    "step_response",
]

#: Largest number of samples one simulation may take.
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True, slots=True)
class StateSpace:
    """Continuous-time realisation ``dx/dt = A x + B u``, ``y = C x + D u``.

    Attributes
    ----------
    A, B, C, D : ndarray
        System matrices; states ``[z, dz/dt, z1 - z0, z2 - z0]`` [m, m/s, m, m],
        input ``z0`` [m], outputs ``[z, z1, z2]`` [m].
    state_names, output_names : tuple of str
        Labels of the states and outputs.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    state_names: tuple[str, ...] = ("z", "z_dot", "z1_rel", "z2_rel")
    output_names: tuple[str, ...] = ("z", "z1", "z2")

    def frequency_response(self, frequency_hz: npt.ArrayLike) -> ComplexArray:
        """``C (j omega I - A)^-1 B + D`` for each output, shape ``(3, n)`` [-]."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=np.float64))
        out = np.empty((self.C.shape[0], f.size), dtype=np.complex128)
        eye = np.eye(self.A.shape[0])
        for i, w in enumerate(2.0 * np.pi * f):
            x = np.linalg.solve(1j * w * eye - self.A, self.B[:, 0])
            out[:, i] = self.C @ x + self.D[:, 0]
        return out


def state_space(params: SuspensionParameters) -> StateSpace:
    """The state-space realisation of eq. (5).

    Parameters
    ----------
    params : SuspensionParameters
        The suspension (``xi1, xi2 > 0``, so both nodes are first-order).

    Returns
    -------
    StateSpace
        Matrices in SI units; output ``z`` is the car body displacement [m].
    """
    d = params.to_dimensional()
    k, ka, k1, k2, c1, c2, m = d.k, d.k_aux, d.k1, d.k2, d.c1, d.c2, d.mass
    # de2/dt = -(k (e1 + u - z) + k1 (e2 + u - z) + k2 e2) / c2
    r2 = np.array([(k + k1) / c2, 0.0, -k / c2, -(k1 + k2) / c2])
    u2 = -(k + k1) / c2
    # de1/dt = de2/dt - (k (e1 + u - z) + ka (e1 - e2)) / c1
    r1 = r2 + np.array([k / c1, 0.0, -(k + ka) / c1, ka / c1])
    u1 = u2 - k / c1
    # m dv/dt = k (e1 + u - z) + k1 (e2 + u - z)
    rv = np.array([-(k + k1) / m, 0.0, k / m, k1 / m])
    uv = (k + k1) / m
    A = np.array([[0.0, 1.0, 0.0, 0.0], rv, r1, r2])
    B = np.array([[0.0], [uv], [u1], [u2]])
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    D = np.array([[0.0], [1.0], [1.0]])
    return StateSpace(A=A, B=B, C=C, D=D)


@dataclass(frozen=True, slots=True)
class TimeResponse:
    """Body and node displacements for a bogie displacement record.

    Attributes
    ----------
    time_s : ndarray
        Sample times [s].
    bogie_m : ndarray
        Input bogie displacement ``z0`` [m].
    body_m : ndarray
        Car body displacement ``z`` [m].
    node1_m, node2_m : ndarray
        Displacements of the massless nodes ``z1``, ``z2`` [m].
    force_n : ndarray
        Force of the suspension on the body, ``-m d2z/dt2`` sign convention
        ``F = k (z1 - z) + k1 (z2 - z)`` [N].
    """

    time_s: FloatArray
    bogie_m: FloatArray
    body_m: FloatArray
    node1_m: FloatArray
    node2_m: FloatArray
    force_n: FloatArray


def simulate(
    params: SuspensionParameters, time_s: npt.ArrayLike, bogie_m: npt.ArrayLike
) -> TimeResponse:
    """Body response to a bogie displacement record, starting from rest.

    The input is taken as piecewise linear between samples (exact for such an
    input), so a measured record may be passed as it is.

    Parameters
    ----------
    params : SuspensionParameters
        The suspension.
    time_s : array_like
        Strictly increasing sample times [s], at most 1e6 samples.
    bogie_m : array_like
        Bogie displacement ``z0`` at those times [m].

    Returns
    -------
    TimeResponse
        Displacements [m] and suspension force [N] at ``time_s``.

    Raises
    ------
    ParameterError
        If the record is empty, too long, not finite, of unequal lengths or
        its times do not increase.
    """
    t = np.asarray(time_s, dtype=np.float64)
    u = np.asarray(bogie_m, dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError("time_s", "needs a one-dimensional record of at least 2 samples")
    if t.size > MAX_SAMPLES:
        raise ParameterError("time_s", f"at most {MAX_SAMPLES} samples, got {t.size}")
    if u.shape != t.shape:
        raise ParameterError("bogie_m", f"has shape {u.shape}, time_s has {t.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
        raise ParameterError("bogie_m", "record contains NaN or infinity")
    if not np.all(np.diff(t) > 0):
        raise ParameterError("time_s", "sample times must increase strictly")
    ss = state_space(params)
    x = np.zeros((t.size, 4))
    # Exact first-order-hold discretisation, step by step (handles uneven sampling).
    steps = np.diff(t)
    n = 4
    cache: dict[float, tuple[FloatArray, FloatArray, FloatArray]] = {}
    for i, h in enumerate(steps):
        key = float(h)
        if key not in cache:
            big = np.zeros((n + 2, n + 2))
            big[:n, :n] = ss.A * h
            big[:n, n : n + 1] = ss.B * h
            big[n, n + 1] = 1.0
            e = expm(big)
            cache[key] = (e[:n, :n], e[:n, n], e[:n, n + 1])
        phi, gam0, gam1 = cache[key]
        du = u[i + 1] - u[i]
        x[i + 1] = phi @ x[i] + gam0 * u[i] + gam1 * du
    y = x @ ss.C.T + u[:, None] * ss.D[:, 0]
    d = params.to_dimensional()
    force = d.k * (y[:, 1] - y[:, 0]) + d.k1 * (y[:, 2] - y[:, 0])
    return TimeResponse(
        time_s=t, bogie_m=u, body_m=y[:, 0], node1_m=y[:, 1], node2_m=y[:, 2], force_n=force
    )


#: Most samples :func:`body_response` takes (ten hours at 1 kHz).
MAX_FILTERED_SAMPLES = 36_000_000


def body_response(
    params: SuspensionParameters, bogie_m: npt.ArrayLike, sample_rate_hz: float
) -> FloatArray:
    """Body displacement for an evenly sampled bogie record, starting from rest.

    The same response as :func:`simulate` (the input linear between samples,
    the state space discretised exactly with a first-order hold), computed as
    second-order sections by :func:`scipy.signal.sosfilt`: for long records.
    The sections agree with :func:`simulate` to about 1e-6 of the largest
    value at 3 kHz (poles near 1 cost digits).

    Parameters
    ----------
    params : SuspensionParameters
        The suspension.
    bogie_m : array_like
        Bogie displacement ``z0`` [m], one sample every ``1 / sample_rate_hz`` s.
    sample_rate_hz : float
        Samples per second [Hz].

    Raises
    ------
    ParameterError
        An empty, too long or not finite record, or a rate that is not positive.
    """
    from scipy import signal

    u = np.asarray(bogie_m, dtype=np.float64)
    if u.ndim != 1 or u.size < 2 or u.size > MAX_FILTERED_SAMPLES:
        raise ParameterError(
            "bogie_m", f"needs a one-dimensional record of 2 to {MAX_FILTERED_SAMPLES} samples"
        )
    if not np.all(np.isfinite(u)):
        raise ParameterError("bogie_m", "record contains NaN or infinity")
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ParameterError("sample_rate_hz", f"must be positive, got {sample_rate_hz!r}")
    ss = state_space(params)
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(
        (ss.A, ss.B, ss.C[:1], ss.D[:1]), 1.0 / sample_rate_hz, method="foh"
    )
    sections = signal.zpk2sos(*signal.ss2zpk(Ad, Bd, Cd, Dd))
    return np.asarray(signal.sosfilt(sections, u), dtype=np.float64)


def step_response(
    params: SuspensionParameters,
    duration_s: float = 5.0,
    samples: int = 2001,
    amplitude_m: float = 0.01,
) -> TimeResponse:
    """Response to a bogie step of ``amplitude_m`` [m] over ``duration_s`` [s].

    The step rises linearly over the first sample interval (the record is
    piecewise linear), so make ``samples`` large enough for that to be short.
    """
    if not duration_s > 0:
        raise ParameterError("duration_s", f"must be positive, got {duration_s!r}")
    t = np.linspace(0.0, duration_s, samples)
    u = np.full_like(t, amplitude_m)
    u[0] = 0.0
    return simulate(params, t, u)


def sine_response(
    params: SuspensionParameters,
    frequency_hz: float,
    *,
    amplitude_m: float = 0.01,
    cycles: float = 40.0,
    samples_per_cycle: int = 64,
) -> TimeResponse:
    """Response to a bogie sine ``amplitude_m sin(2 pi f t)`` [m] over ``cycles`` periods."""
    if not frequency_hz > 0:
        raise ParameterError("frequency_hz", f"must be positive, got {frequency_hz!r}")
    n = int(cycles * samples_per_cycle) + 1
    t = np.linspace(0.0, cycles / frequency_hz, n)
    return simulate(params, t, amplitude_m * np.sin(2.0 * np.pi * frequency_hz * t))

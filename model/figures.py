"""Derived figures of the frequency response: resonance, peak, isolation, natural frequency.

The resonance and the isolation frequency are located exactly, from the closed
form of ``|H|^2``. With ``x = lambda^2`` the model gives

.. math::

    G(x) = \\frac{1}{|H|^2} = (1 - x Y_r)^2 + x^3 u^2,
    \\qquad Y_r = \\frac{1}{c} + \\sum_i \\frac{p_i}{p_i^2 + q_i^2 x},
    \\qquad u = \\sum_i \\frac{q_i}{p_i^2 + q_i^2 x},

(``c, p_i, q_i`` as in :mod:`model.transfer`), a ratio of polynomials in ``x``:
``G = 1 + x E(x) / A(x)`` with ``A`` of degree 2 and ``E`` of degree 3. The
stationary points of ``|H|`` are the roots of the quintic
``Q = (x E)' A - x E A'``, the eigenvalues of its companion matrix, each refined
by Newton's method on ``G'`` with the analytic ``G''``; the one with the
largest ``|H|`` is the peak. Where the eigenvalues are not all accurate (a
Newton step on ``Q`` would move one by more than 1e-8 of its modulus: an
ill-conditioned quintic, at extreme parameters), a logarithmic grid of ``G``
over every ``x`` where ``|H| > 1`` is possible proposes a candidate too. The
isolation frequency is the first ``x`` above the peak where ``G`` reaches 1:
the stationary points (and the grid) bracket it, ``G`` being monotone between
stationary points, and Newton's method safeguarded by bisection solves
``G = 1`` in the bracket. Over the parameter ranges of the fitting both are
exact to ~1e-14 relative in frequency; at extreme parameters to ~1e-10, and a
peak that exceeds 1 by only ~1e-10 is flat to rounding: its frequency, and
the crossing of 1, to ~1e-5.

Two bounds make the search finite: ``Re(1/K) >= 1/c`` gives ``|1 - x/K| >= x/c - 1``,
so ``|H| <= 1`` for every ``x >= 2c``; and ``|H|^2 = 1 + 2 x / K(0) + O(x^2)``
rises from 1 at ``x = 0``. So the peak always exists and exceeds 1, and ``|H|``
always falls through 1 above it, below ``lambda = sqrt(2 c)``.

One parameter set is computed in Python floats (some 50 microseconds);
:class:`~model.ParameterArrays` are computed set by set with the same code.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import NamedTuple, overload

import numpy as np

from model._fields import FloatArray, arrays
from model.parameters import ParameterArrays, SuspensionParameters
from model.series import SeriesElements, series_elements
from model.stiffness import equivalent_stiffness_ratio

__all__ = [
    "DerivedFigures",
    "derived_figures",
    "isolation_frequency",
    "natural_frequency",
    "peak_transmissibility",
    "resonance_frequency",
]

_EPS = float(np.finfo(np.float64).eps)
_TINY = float(np.finfo(np.float64).tiny)
_TWO_PI = 2.0 * math.pi
#: Grid points per decade of ``x = lambda^2`` in the safety grid (about 5 % apart in frequency).
_GRID_PER_DECADE = 24
#: Fewest points of the safety grid.
_GRID_MIN_POINTS = 48
#: Most iterations of a Newton refinement (they converge in a few; bisection needs ~60).
_MAX_ITERATIONS = 100
#: A Newton step below this fraction of ``x`` ends the iteration: converging
#: quadratically, it has left an error below rounding.
_CONVERGED = 1e-9
#: The companion matrix of a quintic less its first row (ones below the diagonal).
_SHIFTS = {5: np.eye(5, k=-1)}


_Series = SeriesElements[float]


class _Ratios(NamedTuple):
    """Frequency ratios of the peak and of the isolation, and the peak value [-]."""

    resonance: float
    peak: float
    isolation: float


def _series(alpha: float, beta1: float, beta2: float, xi1: float, xi2: float) -> _Series:
    """The series form of one dimensionless parameter set (see ``model.series``)."""
    return series_elements(alpha, beta1, beta2, xi1, xi2)


def _g(x: float, s: _Series) -> tuple[float, float, float]:
    """``G = 1/|H|^2`` at ``x = lambda^2`` and its first two derivatives in ``x``."""
    r1 = 1.0 / (s.p1 * s.p1 + s.q1 * s.q1 * x)
    r2 = 1.0 / (s.p2 * s.p2 + s.q2 * s.q2 * x)
    t1 = s.q1 * s.q1 * r1
    t2 = s.q2 * s.q2 * r2
    yr = 1.0 / s.c + s.p1 * r1 + s.p2 * r2
    yr1 = -(s.p1 * r1 * t1 + s.p2 * r2 * t2)
    yr2 = 2.0 * (s.p1 * r1 * t1 * t1 + s.p2 * r2 * t2 * t2)
    u = s.q1 * r1 + s.q2 * r2
    u1 = -(s.q1 * r1 * t1 + s.q2 * r2 * t2)
    u2 = 2.0 * (s.q1 * r1 * t1 * t1 + s.q2 * r2 * t2 * t2)
    w = 1.0 - x * yr
    w1 = -(yr + x * yr1)
    w2 = -(2.0 * yr1 + x * yr2)
    x2 = x * x
    g = w * w + x2 * x * u * u
    g1 = 2.0 * w * w1 + 3.0 * x2 * u * u + 2.0 * x2 * x * u * u1
    g2 = 2.0 * (w1 * w1 + w * w2) + 6.0 * x * u * u + 12.0 * x2 * u * u1
    g2 += 2.0 * x2 * x * (u1 * u1 + u * u2)
    return g, g1, g2


def _g_grid(x: FloatArray, s: _Series) -> FloatArray:
    """``G`` at many ``x`` at once (the formula of :func:`_g`, vectorised)."""
    r1 = 1.0 / (s.p1 * s.p1 + s.q1 * s.q1 * x)
    r2 = 1.0 / (s.p2 * s.p2 + s.q2 * s.q2 * x)
    w = 1.0 - x * (1.0 / s.c + s.p1 * r1 + s.p2 * r2)
    u = s.q1 * r1 + s.q2 * r2
    return np.asarray(w * w + x * x * x * u * u, dtype=np.float64)


def _polymul(a: Sequence[float], b: Sequence[float]) -> list[float]:
    """Product of two polynomials given by ascending coefficients."""
    out = [0.0] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] += ai * bj
    return out


def _stationary_polynomial(s: _Series) -> list[float]:
    """Ascending coefficients of the quintic ``Q`` whose roots are the stationary points.

    ``H = D(s) / N(s)`` with ``D = c (p1 + q1 s)(p2 + q2 s)`` and ``N = D + s^2 D / K``;
    at ``s = j lambda``, ``|D|^2 = A(x)`` and ``|N|^2 = A(x) + x E(x)``. The
    stationary points of ``G = 1 + x E / A`` are the roots of ``(x E)' A - x E A'``.
    """
    c, p1, q1, p2, q2 = s
    a, b, d = p1 * p2, p1 * q2 + p2 * q1, q1 * q2
    n0, n1, cd = c * a, c * b, c * d
    low = a + c * (p1 + p2)  # n2 - cd, formed without cancellation
    n2, n3, n4 = cd + low, b + c * (q1 + q2), d
    big_a = [n0 * n0, n1 * n1 - 2.0 * n0 * cd, cd * cd]
    e = [-2.0 * n0 * low, low * (n2 + cd) + 2.0 * n0 * n4 - 2.0 * n1 * n3]
    e += [n3 * n3 - 2.0 * n2 * n4, n4 * n4]
    xe = [0.0, *e]
    dxe = [k * v for k, v in enumerate(xe)][1:]
    da = [big_a[1], 2.0 * big_a[2]]
    left, right = _polymul(dxe, big_a), _polymul(xe, da)
    return [lv - rv for lv, rv in zip(left, right, strict=True)]


def _newton_correction(ascending: Sequence[float], z: complex) -> complex:
    """The Newton step ``Q(z) / Q'(z)`` of a polynomial at a complex point (Horner)."""
    q = 0j
    dq = 0j
    for v in reversed(ascending):
        dq = dq * z + q
        q = q * z + v
    return q / dq if dq != 0 else complex(math.inf)


def _roots(ascending: Sequence[float]) -> tuple[list[float], bool]:
    """The positive real roots of a polynomial, and whether all its roots are accurate.

    The roots are the eigenvalues of the companion matrix; each one counts as
    accurate when Newton's method on the polynomial would move it by less than
    1e-8 of its modulus. Roots with an imaginary part below 1e-6 of their
    modulus count as real (a double root may split into such a pair). No roots
    and ``False`` when the coefficients overflow.
    """
    lead = ascending[-1]
    if lead == 0.0 or not all(math.isfinite(v) for v in ascending):
        return [], False
    n = len(ascending) - 1
    companion = _SHIFTS[n].copy() if n in _SHIFTS else np.eye(n, k=-1)
    companion[0] = [-v / lead for v in reversed(ascending[:-1])]
    try:
        roots = [complex(z) for z in np.linalg.eigvals(companion).tolist()]
    except np.linalg.LinAlgError:
        return [], False
    accurate = all(abs(_newton_correction(ascending, z)) <= 1e-8 * abs(z) for z in roots)
    positive = [z.real for z in roots if z.real > 0 and abs(z.imag) <= 1e-6 * abs(z)]
    return positive, accurate


def _root_lower_bound(ascending: Sequence[float]) -> float:
    """A positive lower bound on the modulus of every root (Fujiwara's bound, reversed)."""
    q0 = abs(ascending[0])
    if q0 == 0.0:
        return _TINY
    scale = max(math.pow(abs(v) / q0, 1.0 / k) for k, v in enumerate(ascending) if k > 0)
    return max(0.5 / scale, _TINY) if scale > 0.0 else _TINY


def _newton(x: float, s: _Series) -> float:
    """Refine a stationary point of ``G`` near ``x`` by Newton's method on ``G'``.

    Steps are limited to a factor of 2 in ``x``; stops where ``G''`` vanishes or
    the step is not finite.
    """
    for _ in range(_MAX_ITERATIONS):
        _, g1, g2 = _g(x, s)
        if g2 == 0.0 or not math.isfinite(g1 / g2):
            break
        new = min(max(x - g1 / g2, 0.5 * x), 2.0 * x)
        if abs(new - x) <= _CONVERGED * x:
            return new
        x = new
    return x


def _bracketed_root(
    fun: Callable[[float], tuple[float, float]], lo: float, hi: float, guess: float
) -> float:
    """Root of ``fun`` in ``[lo, hi]`` with ``f(lo) < 0 <= f(hi)``, ``0 < lo < hi``.

    ``fun`` returns ``(f, f')``. Newton's method from ``guess`` (the middle of
    ``log x`` when it is outside the bracket), with a bisection of ``log x``
    whenever a step would leave the bracket.
    """
    x = guess if lo < guess < hi else math.sqrt(lo * hi)
    for _ in range(_MAX_ITERATIONS):
        f, df = fun(x)
        if f == 0.0:
            return x
        if f < 0.0:
            lo = x
        else:
            hi = x
        new = x - f / df if df != 0.0 else math.nan
        if lo < new < hi:
            if abs(new - x) <= _CONVERGED * x:
                return new
        else:
            new = math.sqrt(lo * hi)
        if hi - lo <= 2.0 * _EPS * hi:
            return new
        x = new
    return x


def _grid(s: _Series, ascending: Sequence[float]) -> list[tuple[float, float]]:
    """``(x, G)`` on a logarithmic grid from below every stationary point up to ``2 c``."""
    top = 2.0 * s.c
    bottom = min(_root_lower_bound(ascending), 0.5 * top)
    points = max(_GRID_MIN_POINTS, math.ceil(math.log10(top / bottom) * _GRID_PER_DECADE) + 1)
    step = math.log(top / bottom) / (points - 1)
    x = bottom * np.exp(np.arange(points) * step)
    return list(zip(x.tolist(), _g_grid(x, s).tolist(), strict=True))


def _from_grid(s: _Series, grid: list[tuple[float, float]]) -> float:
    """The stationary point at the grid's least ``G``, refined inside its grid bracket."""
    i = min(range(len(grid)), key=lambda k: grid[k][1])
    i = min(max(i, 1), len(grid) - 2)
    lo, hi = grid[i - 1][0], grid[i + 1][0]
    if _g(lo, s)[1] < 0.0 < _g(hi, s)[1]:
        return _bracketed_root(lambda v: _g(v, s)[1:], lo, hi, grid[i][0])
    return _newton(grid[i][0], s)


def _peak(
    s: _Series, stationary: list[float], grid: list[tuple[float, float]]
) -> tuple[float, float]:
    """``x = lambda^2`` of the global maximum of ``|H|`` (the least ``G``), and ``G`` there.

    The best of the refined stationary points; when the grid finds a lower
    ``G`` than all of them (or there are none), its refined minimum competes too.
    """
    candidates = [(_g(v, s)[0], v) for v in stationary]
    if grid and (not candidates or min(g for _, g in grid) < min(candidates)[0]):
        found = _from_grid(s, grid)
        candidates.append((_g(found, s)[0], found))
    g, x = min(candidates)
    return x, g


def _isolation(
    s: _Series, peak: float, stationary: list[float], grid: list[tuple[float, float]]
) -> float:
    """``x = lambda^2`` where ``G`` first reaches 1 above the peak.

    The stationary points (and the grid points, when there is a grid) above the
    peak, in order, bracket it: ``G`` is monotone between consecutive stationary
    points. ``4 c`` closes the last bracket: ``G >= (x/c - 1)^2 = 9`` there.
    """
    points = [(v, _g(v, s)[0]) for v in stationary if v > peak]
    points += [(v, g) for v, g in grid if v > peak]
    points.append((4.0 * s.c, 9.0))
    lo = peak
    for x, g in sorted(points):
        if g >= 1.0:
            return _bracketed_root(lambda v: _g_minus_one(v, s), lo, x, 2.0 * peak)
        lo = x
    return lo


def _g_minus_one(x: float, s: _Series) -> tuple[float, float]:
    """``G - 1`` and ``G'`` at ``x``: zero where ``|H| = 1``."""
    g, g1, _ = _g(x, s)
    return g - 1.0, g1


def _ratios(alpha: float, beta1: float, beta2: float, xi1: float, xi2: float) -> _Ratios:
    """Resonance and isolation frequency ratios and the peak of one dimensionless set.

    The safety grid is evaluated only when some root of the quintic is not
    accurate (an ill-conditioned polynomial: extreme parameters) or none is
    positive (which an accurate quintic cannot have: ``Q(0) < 0 < Q(inf)``).
    """
    try:
        s = _series(alpha, beta1, beta2, xi1, xi2)
        ascending = _stationary_polynomial(s)
        roots, accurate = _roots(ascending)
        stationary = [_newton(r, s) for r in roots]
        grid = [] if accurate and stationary else _grid(s, ascending)
        peak, g = _peak(s, stationary, grid)
        iso = _isolation(s, peak, stationary, grid)
        return _Ratios(math.sqrt(peak), 1.0 / math.sqrt(g), math.sqrt(iso))
    except (ZeroDivisionError, OverflowError, ValueError):
        # parameters so extreme (damping of 1e-200, beta1 of 1e40) that the quintic's
        # coefficients or G at the peak leave the range of a float: the figures are not
        # representable, and NaN says so (callers refuse non-finite figures)
        return _Ratios(math.nan, math.nan, math.nan)


def _batch_ratios(params: ParameterArrays) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_ratios` of every set, over the broadcast shape of the five dimensionless fields."""
    alpha, beta1, beta2, xi1, xi2, _, _ = arrays(params)
    columns = np.broadcast_arrays(alpha, beta1, beta2, xi1, xi2)
    shape = columns[0].shape
    rows = [_ratios(*v) for v in zip(*(c.ravel().tolist() for c in columns), strict=True)]
    out = np.array(rows, dtype=np.float64).reshape((*shape, 3))
    return out[..., 0], out[..., 1], out[..., 2]


def _scalar_ratios(p: SuspensionParameters) -> _Ratios:
    return _ratios(p.alpha, p.beta1, p.beta2, p.xi1, p.xi2)


def _static_ratio(p: SuspensionParameters) -> float:
    """:func:`~model.equivalent_stiffness_ratio` of one set in floats, the same operations."""
    air = p.beta1 + p.alpha / (1.0 + p.alpha)
    return p.beta2 * air / (air + p.beta2)


def _omega0(params: ParameterArrays) -> FloatArray:
    """``omega0 = sqrt(k/m)`` of every set [rad/s]."""
    _, _, _, _, _, m, k = arrays(params)
    return np.asarray(np.sqrt(k / m), dtype=np.float64)


@overload
def resonance_frequency(params: SuspensionParameters) -> float: ...
@overload
def resonance_frequency(params: ParameterArrays) -> FloatArray: ...
def resonance_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Frequency of the maximum of ``|H_z|`` [Hz], exact to ~1e-14 relative.

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Resonance frequency [Hz].
    """
    if isinstance(params, SuspensionParameters):
        return _scalar_ratios(params).resonance * params.natural_circular_frequency / _TWO_PI
    return np.asarray(_batch_ratios(params)[0] * _omega0(params) / _TWO_PI, dtype=np.float64)


@overload
def peak_transmissibility(params: SuspensionParameters) -> float: ...
@overload
def peak_transmissibility(params: ParameterArrays) -> FloatArray: ...
def peak_transmissibility(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Maximum of ``|H_z|`` over frequency [-].

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Peak transmissibility [-] (always > 1 for this model).
    """
    if isinstance(params, SuspensionParameters):
        return _scalar_ratios(params).peak
    return _batch_ratios(params)[1]


@overload
def isolation_frequency(params: SuspensionParameters) -> float: ...
@overload
def isolation_frequency(params: ParameterArrays) -> FloatArray: ...
def isolation_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Frequency above resonance where ``|H_z|`` falls through 1 [Hz].

    Above it the suspension isolates the body (``|H_z| < 1``).

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Isolation (cross-over) frequency [Hz].
    """
    if isinstance(params, SuspensionParameters):
        return _scalar_ratios(params).isolation * params.natural_circular_frequency / _TWO_PI
    return np.asarray(_batch_ratios(params)[2] * _omega0(params) / _TWO_PI, dtype=np.float64)


@overload
def natural_frequency(params: SuspensionParameters) -> float: ...
@overload
def natural_frequency(params: ParameterArrays) -> FloatArray: ...
def natural_frequency(params: SuspensionParameters | ParameterArrays) -> float | FloatArray:
    """Undamped natural frequency on the static stiffness, ``sqrt(k_e/m) / (2 pi)`` [Hz].

    Parameters
    ----------
    params : SuspensionParameters or ParameterArrays
        The suspension.

    Returns
    -------
    float or ndarray
        Natural frequency [Hz].
    """
    if isinstance(params, SuspensionParameters):
        ratio = _static_ratio(params)
        return math.sqrt(ratio) * params.natural_circular_frequency / _TWO_PI
    root = np.sqrt(np.asarray(equivalent_stiffness_ratio(params)))
    return np.asarray(root * _omega0(params) / _TWO_PI, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class DerivedFigures:
    """The figures an engineer reads off a transmissibility curve.

    Attributes
    ----------
    equivalent_stiffness : float
        Static stiffness ``k_e``, eq. (11) [N/m].
    natural_frequency_hz : float
        ``sqrt(k_e/m) / (2 pi)`` [Hz].
    resonance_frequency_hz : float
        Frequency of the peak of ``|H_z|`` [Hz].
    peak_transmissibility : float
        ``max |H_z|`` [-].
    isolation_frequency_hz : float
        Frequency above resonance where ``|H_z|`` falls through 1 [Hz].
    """

    equivalent_stiffness: float
    natural_frequency_hz: float
    resonance_frequency_hz: float
    peak_transmissibility: float
    isolation_frequency_hz: float

    def as_dict(self) -> dict[str, float]:
        """The figures as a dict (the names of the JSON contract)."""
        return {name: float(getattr(self, name)) for name in _FIGURE_NAMES}


_FIGURE_NAMES = tuple(f.name for f in fields(DerivedFigures))


def derived_figures(params: SuspensionParameters) -> DerivedFigures:
    """All derived figures of one suspension.

    Parameters
    ----------
    params : SuspensionParameters
        The suspension.

    Returns
    -------
    DerivedFigures
        Equivalent stiffness [N/m] and the characteristic frequencies [Hz].
    """
    r = _scalar_ratios(params)
    ratio = _static_ratio(params)
    omega0 = params.natural_circular_frequency
    to_hz = omega0 / _TWO_PI
    return DerivedFigures(
        equivalent_stiffness=ratio * params.stiffness,
        natural_frequency_hz=math.sqrt(ratio) * omega0 / _TWO_PI,
        resonance_frequency_hz=r.resonance * to_hz,
        peak_transmissibility=r.peak,
        isolation_frequency_hz=r.isolation * to_hz,
    )

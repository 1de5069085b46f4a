"""Compiled inner loops of the fit: residuals, Jacobian and Levenberg-Marquardt of one candidate.

The identification spends nearly all its time evaluating the model for a few
candidates at a time and taking small linear-algebra steps. As numpy array
operations those cost a few microseconds of call overhead each, far more than
the arithmetic on 200 frequencies; compiled with numba (``cache=True``: the
machine code is kept beside this file, in ``NUMBA_CACHE_DIR`` if set, or in
the temporary directory when this file's folder is read-only) one
Levenberg-Marquardt iteration of one candidate takes about as long as the
arithmetic it does.

Everything here works on plain arrays; :class:`fitting.problem.Problem` packs
a problem's constants into the tuple ``data`` (see :func:`pack`), and
:mod:`fitting.search` drives :func:`levenberg_marquardt` in chunks of
iterations so that the time budget is checked between them.

The model, in units of ``k`` (see :mod:`model.transfer`): with ``s = j lambda``,
``c = 1 + beta1``, ``D1 = c a0 + 2 c^2 xi1 s``, ``D2 = beta2 + 2 xi2 s``,
``Y = 1/c + 1/D1 + 1/D2`` and ``den = 1 - lambda^2 Y``, ``H = 1 / den``. Every
derivative ``d ln H / d theta = lambda^2 H dY / d theta`` is a combination, with
per-candidate coefficients, of six complex numbers per frequency: ``F =
lambda^2 H``, ``F/D1^2``, ``s F/D1^2``, ``F/D2^2``, ``s F/D2^2`` and ``F Y``.
"""

from __future__ import annotations

import math
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

import numba
import numpy as np
import numpy.typing as npt

__all__ = [
    "cache_dir",
    "compile_all",
    "cost_batch",
    "evaluate_batch",
    "gradient_along",
    "levenberg_marquardt",
    "pack",
]

FloatArray = npt.NDArray[np.float64]
Fn = TypeVar("Fn", bound=Callable[..., Any])

#: Index of each dimensionless parameter in the model's order; -1 marks ``ln k``.
_STIFFNESS = -1


def cache_dir(configured: str, package: Path) -> str | None:
    """Where numba should cache the kernels, or None to leave numba's own choice.

    ``configured`` is ``NUMBA_CACHE_DIR`` (empty when unset), ``package`` the
    folder of this file. numba caches beside the source, else in the user's
    cache folder (``XDG_CACHE_HOME`` or ``~/.cache``). A service user may have
    neither (a read-only installation, no home): then a folder of the user's
    own under the temporary directory, created with mode 0700, keeps the cache
    working across processes. It is used only if this user owns it and nobody
    else may write to it (the cache holds pickled code); otherwise a fresh
    private folder for this process (``tempfile.mkdtemp``): no cache across
    processes, but the kernels still compile, where numba alone would refuse
    to import them.
    """
    if configured or os.access(package, os.W_OK):
        return None
    user_cache = os.environ.get("XDG_CACHE_HOME")
    try:
        home_cache: Path | None = Path(user_cache) if user_cache else Path.home() / ".cache"
    except (RuntimeError, KeyError):  # no HOME and no password entry
        home_cache = None
    if home_cache is not None:
        nearest = home_cache
        while not nearest.exists() and nearest != nearest.parent:
            nearest = nearest.parent  # numba creates the missing folders
        if os.access(nearest, os.W_OK):
            return None
    folder = Path(tempfile.gettempdir()) / f"airspring-numba-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = folder.lstat()
        private = stat.S_ISDIR(info.st_mode) and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        if private and info.st_uid == os.getuid():
            return str(folder)
    except OSError:
        pass
    return tempfile.mkdtemp(prefix="airspring-numba-")


_CACHE_DIR = cache_dir(str(getattr(numba.config, "CACHE_DIR", "") or ""), Path(__file__).parent)
if _CACHE_DIR is not None:
    # numba reads its settings from the environment at import: set the attribute
    setattr(numba.config, "CACHE_DIR", _CACHE_DIR)  # noqa: B010


def _compiled(fn: Fn) -> Fn:
    """``fn`` compiled in nopython mode, its machine code cached on disk."""
    # error_model="numpy": a division by zero gives inf or NaN (a rejected step), as in
    # numpy, instead of raising ZeroDivisionError out of the compiled loop
    return cast(Fn, numba.njit(cache=True, nogil=True, error_model="numpy")(fn))


def pack(
    *,
    lam: FloatArray,
    log_magnitude: FloatArray,
    w_mag: FloatArray,
    h_meas: npt.NDArray[np.complex128] | None,
    w_phase: FloatArray | None,
    full: FloatArray,
    to_full: npt.NDArray[np.int64],
    is_log: npt.NDArray[np.bool_],
    k_col: int,
    k_ref: float,
    prior_col: npt.NDArray[np.int64],
    prior_const: FloatArray,
    prior_mean: FloatArray,
    prior_sd: FloatArray,
) -> tuple[Any, ...]:
    """The constants of one problem as the tuple the kernels take.

    Parameters
    ----------
    lam : ndarray, shape (n,)
        Frequency ratios ``omega / omega0`` at the reference stiffness.
    log_magnitude : ndarray, shape (n,)
        Measured ``ln|H|``.
    w_mag : ndarray, shape (n,)
        Weights of the magnitude rows.
    h_meas : ndarray of complex, shape (n,), or None
        Measured ``H`` (complex data only).
    w_phase : ndarray, shape (n,), or None
        Weights of the phase rows (complex data only).
    full : ndarray, shape (5,)
        Values of the five parameters, the fixed ones in place.
    to_full : ndarray of int, shape (d,)
        For each free coordinate its index among the five, or -1 for ``k``.
    is_log : ndarray of bool, shape (d,)
        Which free coordinates are logarithms.
    k_col : int
        The free coordinate of ``k``, or -1.
    k_ref : float
        The stiffness at which ``lam`` was computed [N/m].
    prior_col, prior_const, prior_mean, prior_sd : ndarray, shape (p,)
        Gaussian priors: the free coordinate of each (-1 when the parameter is
        fixed, whose value ``prior_const`` then gives a constant residual),
        mean and standard deviation.
    """
    if len(to_full) > _MAX_COORDS:  # the workspace's room for one candidate's values
        raise ValueError(f"at most {_MAX_COORDS} free coordinates, not {len(to_full)}")
    empty = np.empty(0, dtype=np.float64)
    c = np.ascontiguousarray
    return (
        c(lam, dtype=np.float64),
        c(log_magnitude, dtype=np.float64),
        c(w_mag, dtype=np.float64),
        empty if h_meas is None else c(h_meas.real, dtype=np.float64),
        empty if h_meas is None else c(h_meas.imag, dtype=np.float64),
        empty if w_phase is None else c(w_phase, dtype=np.float64),
        c(full, dtype=np.float64),
        c(to_full, dtype=np.int64),
        c(is_log, dtype=np.bool_),
        int(k_col),
        float(k_ref),
        c(prior_col, dtype=np.int64),
        c(prior_const, dtype=np.float64),
        c(prior_mean, dtype=np.float64),
        c(prior_sd, dtype=np.float64),
    )


#: Frequencies evaluated at a time: a block's intermediate values stay in the cache.
_BLOCK = 256
# Rows of a block's workspace, each _BLOCK long (see _model_block). The workspace is
# one flat array indexed ``row * _BLOCK + t``: with the row length a constant the
# compiler sees that rows never overlap and runs the loops on vector instructions,
# where an array of two dimensions, its stride unknown, would take checks at run time.
_DR, _DI, _MOD2 = 0, 1, 2
_FR, _FI, _G1R, _G1I, _G2R, _G2I = 3, 4, 5, 6, 7, 8
_LG1R, _LG1I, _LG2R, _LG2I, _B5R, _B5I = 9, 10, 11, 12, 13, 14
_LN_MOD2, _EXPONENT, _MANTISSA = 15, 16, 17  # see _log_row
_WORK_ROWS = 18
# After the rows, a candidate's own values: its parameters (internal coordinates mapped
# back, and all five) and the Jacobian's coefficients, so that an evaluation allocates
# nothing. Room for _MAX_COORDS free coordinates (five and ln k need six).
_MAX_COORDS = 8
_THETA = _WORK_ROWS * _BLOCK
_VALS = _THETA + _MAX_COORDS
_COEF = _VALS + _MAX_COORDS
_WORK_SIZE = _COEF + 6 * _MAX_COORDS


@_compiled
def workspace() -> FloatArray:
    """Scratch memory of :func:`_evaluate_one`: ``_WORK_ROWS`` rows of ``_BLOCK``, then
    a candidate's parameters and coefficients."""
    return np.empty(_WORK_SIZE)


# atan on [-0.21, 0.66] as x + x z P(z)/Q(z), z = x^2: the rational approximation of the
# Cephes library's atan (relative error about 1e-16)
_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
#: pi/2 and pi as the nearest doubles plus what they leave out
_PI_2, _PI_2_LO = 1.5707963267948966, 6.123233995736766e-17
_PI, _PI_LO = 3.141592653589793, 1.2246467991473532e-16


@_compiled
def _atan2(y: float, x: float) -> float:
    """``math.atan2(y, x)`` to 2 units in the last place, in arithmetic a loop can run
    on vector instructions (``math.atan2`` is a call per element).

    The smaller over the larger of ``|x|, |y|`` is reduced to ``[-0.21, 0.66]``,
    the rational approximation taken there, and the octant restored; signed zeros,
    infinities and NaN follow ``math.atan2``.
    """
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    big, small = (ay, ax) if swap else (ax, ay)
    # equal magnitudes (two infinities among them) give exactly 1, both zero 0
    a = 0.0 if big == 0.0 else (1.0 if small == big else small / big)
    reduced = a > 0.66
    v = (a - 1.0) / (a + 1.0) if reduced else a  # atan a = pi/4 + atan v
    z = v * v
    p = (((_ATAN_P[0] * z + _ATAN_P[1]) * z + _ATAN_P[2]) * z + _ATAN_P[3]) * z + _ATAN_P[4]
    q = ((((z + _ATAN_Q[0]) * z + _ATAN_Q[1]) * z + _ATAN_Q[2]) * z + _ATAN_Q[3]) * z + _ATAN_Q[4]
    t = v * (z * p / q) + v
    r = 0.5 * _PI_2 + (t + 0.5 * _PI_2_LO) if reduced else t
    r = (_PI_2 - r) + _PI_2_LO if swap else r
    r = (_PI - r) + _PI_LO if math.copysign(1.0, x) < 0.0 else r
    r = math.copysign(r, y)
    return r if (ax == ax and ay == ay) else math.nan


# ln(1 + f) = f - f^2/2 + s (f^2/2 + R(s^2)), s = f/(2 + f), for 1 + f in [sqrt(1/2), sqrt(2)]:
# the polynomial R of fdlibm's log (error below 1 unit in the last place)
_LOG_R = (
    6.666666666666735130e-01,
    3.999999999940941908e-01,
    2.857142874366239149e-01,
    2.222219843214978396e-01,
    1.818357216161805012e-01,
    1.531383769920937332e-01,
    1.479819860511658591e-01,
)
#: ln 2 as a double with trailing zeros (so that k ln 2 is exact) plus the rest
_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
#: Added to a double's bits, this carries into the exponent exactly when the mantissa
#: is at least sqrt(2)'s (0x3ff6a09e...): the exponent k then leaves 1 + f in
#: [sqrt(1/2), sqrt(2)), whose bits are the low 52 plus sqrt(1/2)'s exponent and high bits.
_LOG_SHIFT = 0x3FF0000000000000 - 0x3FE6A09E00000000
_LOW_52 = 0x000FFFFFFFFFFFFF
_SQRT_HALF_BITS = 0x3FE6A09E00000000
#: The normal doubles: ln of anything else (0, subnormal, infinite, NaN, negative) is
#: left to ``math.log``.
_TINY, _HUGE = 2.2250738585072014e-308, 1.7976931348623157e308


@_compiled
def _log_row(work: FloatArray, src: int, dst: int, m: int) -> None:
    """``ln`` of row ``src`` of a workspace into row ``dst``, first ``m`` entries, to 1
    unit in the last place; rows ``_EXPONENT`` and ``_MANTISSA`` are scratch.

    ``math.log`` is a call per element; this is bit arithmetic on the doubles and a
    polynomial, which a loop runs on vector instructions: ``x = 2^k (1 + f)``,
    ``ln x = k ln 2 + ln(1 + f)``.
    """
    B = _BLOCK
    bits = work.view(np.int64)
    for t in range(m):
        hx = bits[src * B + t] + _LOG_SHIFT
        work[_EXPONENT * B + t] = float((hx >> 52) - 1023)
        bits[_MANTISSA * B + t] = (hx & _LOW_52) + _SQRT_HALF_BITS
    R = _LOG_R
    for t in range(m):
        k = work[_EXPONENT * B + t]
        f = work[_MANTISSA * B + t] - 1.0
        s = f / (2.0 + f)
        z = s * s
        w = z * z
        poly = z * (R[0] + w * (R[2] + w * (R[4] + w * R[6]))) + w * (R[1] + w * (R[3] + w * R[5]))
        half_f2 = 0.5 * f * f
        work[dst * B + t] = k * _LN2_HI - ((half_f2 - (s * (half_f2 + poly) + k * _LN2_LO)) - f)
    for t in range(m):
        x = work[src * B + t]
        if not (x >= _TINY and x <= _HUGE):
            work[dst * B + t] = math.log(x)


@_compiled
def _coefficients(
    to_full: npt.NDArray[np.int64], is_log: npt.NDArray[np.bool_], theta: FloatArray,
    alpha: float, c: float, xi1: float, q1: float, q2: float, coef: FloatArray,
) -> None:  # fmt: skip
    """Per free coordinate, the coefficients of the six basis terms in ``d ln H / d u``,
    into ``coef`` (shape ``(d, 6)``)."""
    d = theta.shape[0]
    for i in range(d):
        for b in range(6):
            coef[i, b] = 0.0
    for i in range(d):
        j = to_full[i]
        if j == 0:
            coef[i, 1] = -c * c
        elif j == 1:
            coef[i, 0] = -1.0 / (c * c)
            coef[i, 1] = -(2.0 * c * (1.0 + alpha) - 1.0)
            coef[i, 2] = -4.0 * c * xi1
        elif j == 2:
            coef[i, 3] = -1.0
        elif j == 3:
            coef[i, 2] = -2.0 * c * c
        elif j == 4:
            coef[i, 4] = -2.0
        else:  # ln k: only lambda moves, d ln lambda / d ln k = -1/2
            coef[i, 5] = -1.0
            coef[i, 2] = 0.5 * q1
            coef[i, 4] = 0.5 * q2
        # d/du: times theta for log coordinates; the ln k column is per unit ln k already
        if j == _STIFFNESS:
            if not is_log[i]:
                for b in range(6):
                    coef[i, b] /= theta[i]
        elif is_log[i]:
            for b in range(6):
                coef[i, b] *= theta[i]


@_compiled
def _inverses(
    lam: float, p1: float, q1: float, beta2: float, q2: float, inv_c: float
) -> tuple[float, float, float, float, float, float]:
    """``1/D1``, ``1/D2`` and ``Y`` at one frequency ratio (real and imaginary parts):
    ``1/D = (p - j w) m`` with ``m = 1/(p^2 + w^2)``."""
    w1 = q1 * lam
    w2 = q2 * lam
    m1 = 1.0 / (p1 * p1 + w1 * w1)
    m2 = 1.0 / (beta2 * beta2 + w2 * w2)
    i1r = p1 * m1
    i1i = -w1 * m1
    i2r = beta2 * m2
    i2i = -w2 * m2
    return i1r, i1i, i2r, i2i, i1r + i2r + inv_c, i1i + i2i


@_compiled
def _terms(
    lam: float, p1: float, q1: float, beta2: float, q2: float, inv_c: float
) -> tuple[float, float, float, float, float, float, float, float, float, float, float]:
    """At one frequency ratio: ``den`` (real, imaginary), its squared modulus, ``F``,
    ``F/D1^2`` and ``F/D2^2`` (real, imaginary each) and ``Y`` (real, imaginary)."""
    l2 = lam * lam
    i1r, i1i, i2r, i2i, yr, yi = _inverses(lam, p1, q1, beta2, q2, inv_c)
    dr = 1.0 - l2 * yr
    di = -l2 * yi
    mod2 = dr * dr + di * di
    inv_mod = l2 / mod2
    fr = dr * inv_mod
    fi = -di * inv_mod
    s1r = i1r * i1r - i1i * i1i
    s1i = 2.0 * i1r * i1i
    s2r = i2r * i2r - i2i * i2i
    s2i = 2.0 * i2r * i2i
    g1r = fr * s1r - fi * s1i
    g1i = fr * s1i + fi * s1r
    g2r = fr * s2r - fi * s2i
    g2i = fr * s2i + fi * s2r
    return dr, di, mod2, fr, fi, g1r, g1i, g2r, g2i, yr, yi


@_compiled
def _model_block(
    lam0: FloatArray, start: int, m: int, k_factor: float, p1: float, q1: float,
    beta2: float, q2: float, inv_c: float, want_jac: bool, phase: bool, work: FloatArray,
) -> None:  # fmt: skip
    """Frequencies ``start .. start + m`` into ``work``: ``den = 1 - lambda^2 Y`` (rows 0-1)
    and its squared modulus (2); with ``want_jac`` also the terms of the Jacobian (3-14):
    ``F = lambda^2 H``, ``F/D1^2``, ``F/D2^2``, the last two times ``lambda`` (``s/j``),
    and ``F Y`` (real and imaginary parts; without ``phase`` only the terms the real
    part of ``d ln H`` takes).

    Real arithmetic only and no calls once :func:`_terms` is inlined, so that each loop
    runs on vector instructions (a branch inside one would keep it scalar). The two
    Jacobian loops repeat their common stores: a helper that writes them, called from
    both, took 10 % more time per evaluation.
    """
    B = _BLOCK
    if not want_jac:
        for t in range(m):
            lam = lam0[start + t] * k_factor
            _, _, _, _, yr, yi = _inverses(lam, p1, q1, beta2, q2, inv_c)
            dr = 1.0 - lam * lam * yr
            di = -lam * lam * yi
            work[_DR * B + t] = dr
            work[_DI * B + t] = di
            work[_MOD2 * B + t] = dr * dr + di * di
    elif not phase:
        for t in range(m):
            lam = lam0[start + t] * k_factor
            dr, di, mod2, fr, fi, g1r, g1i, g2r, g2i, yr, yi = _terms(lam, p1, q1, beta2, q2, inv_c)
            work[_DR * B + t] = dr
            work[_DI * B + t] = di
            work[_MOD2 * B + t] = mod2
            work[_FR * B + t] = fr
            work[_G1R * B + t] = g1r
            work[_G2R * B + t] = g2r
            work[_LG1I * B + t] = lam * g1i
            work[_LG2I * B + t] = lam * g2i
            work[_B5R * B + t] = fr * yr - fi * yi
    else:
        for t in range(m):
            lam = lam0[start + t] * k_factor
            dr, di, mod2, fr, fi, g1r, g1i, g2r, g2i, yr, yi = _terms(lam, p1, q1, beta2, q2, inv_c)
            work[_DR * B + t] = dr
            work[_DI * B + t] = di
            work[_MOD2 * B + t] = mod2
            work[_FR * B + t] = fr
            work[_FI * B + t] = fi
            work[_G1R * B + t] = g1r
            work[_G1I * B + t] = g1i
            work[_G2R * B + t] = g2r
            work[_G2I * B + t] = g2i
            work[_LG1R * B + t] = lam * g1r
            work[_LG1I * B + t] = lam * g1i
            work[_LG2R * B + t] = lam * g2r
            work[_LG2I * B + t] = lam * g2i
            work[_B5R * B + t] = fr * yr - fi * yi
            work[_B5I * B + t] = fr * yi + fi * yr


@_compiled
def _jacobian_block(
    coef: FloatArray, start: int, m: int, n: int, w_mag: FloatArray, w_phase: FloatArray,
    work: FloatArray, Jt: FloatArray, moves: npt.NDArray[np.bool_],
) -> None:  # fmt: skip
    """The block's columns of the transposed Jacobian ``Jt`` (magnitude rows, then phase):
    ``d ln H / d u`` is the sum of the six basis terms times their coefficients. The row
    of a coordinate held (``moves`` False) is zero: the derivative of a fit that holds
    it."""
    B = _BLOCK
    for i in range(coef.shape[0]):
        if not moves[i]:
            for t in range(m):
                Jt[i, start + t] = 0.0
            if w_phase.shape[0] > 0:
                for t in range(m):
                    Jt[i, n + start + t] = 0.0
            continue
        c0, c1, c2 = coef[i, 0], coef[i, 1], coef[i, 2]
        c3, c4, c5 = coef[i, 3], coef[i, 4], coef[i, 5]
        for t in range(m):
            re = (
                c0 * work[_FR * B + t] + c1 * work[_G1R * B + t] - c2 * work[_LG1I * B + t]
                + c3 * work[_G2R * B + t] - c4 * work[_LG2I * B + t] + c5 * work[_B5R * B + t]
            )  # fmt: skip
            Jt[i, start + t] = re * w_mag[start + t]
        if w_phase.shape[0] > 0:
            for t in range(m):
                im = (
                    c0 * work[_FI * B + t] + c1 * work[_G1I * B + t] + c2 * work[_LG1R * B + t]
                    + c3 * work[_G2I * B + t] + c4 * work[_LG2R * B + t] + c5 * work[_B5I * B + t]
                )  # fmt: skip
                Jt[i, n + start + t] = im * w_phase[start + t]


@_compiled
def _residual_block(
    start: int, m: int, n: int, log_mag: FloatArray, w_mag: FloatArray, h_re: FloatArray,
    h_im: FloatArray, w_phase: FloatArray, work: FloatArray, r: FloatArray,
) -> None:  # fmt: skip
    """The block's residuals: ``ln|H|`` against the data; the phase, ``arg(den H_meas)``
    being minus its residual, wrapped to ``(-pi, pi]``."""
    B = _BLOCK
    _log_row(work, _MOD2, _LN_MOD2, m)
    for t in range(m):
        log_modulus = 0.5 * work[_LN_MOD2 * B + t]
        r[start + t] = (-log_modulus - log_mag[start + t]) * w_mag[start + t]
    if w_phase.shape[0] > 0:
        for t in range(m):
            dr, di = work[_DR * B + t], work[_DI * B + t]
            hr, hi = h_re[start + t], h_im[start + t]
            phase = _atan2(dr * hi + di * hr, dr * hr - di * hi)
            r[n + start + t] = -phase * w_phase[start + t]


@_compiled
def _evaluate_one(
    u: FloatArray, data: tuple[Any, ...], r: FloatArray, Jt: FloatArray, want_jac: bool,
    work: FloatArray, moves: npt.NDArray[np.bool_],
) -> None:  # fmt: skip
    """Residuals of candidate ``u`` into ``r`` and, if ``want_jac``, the Jacobian,
    transposed (shape ``(d, R)``), into ``Jt``; ``work`` is a :func:`workspace`. The
    Jacobian's row of a coordinate held (``moves`` False) is zero."""
    (
        lam0,
        log_mag,
        w_mag,
        h_re,
        h_im,
        w_phase,
        full,
        to_full,
        is_log,
        k_col,
        k_ref,
        prior_col,
        prior_const,
        prior_mean,
        prior_sd,
    ) = data
    d = u.shape[0]
    n = lam0.shape[0]
    theta = work[_THETA : _THETA + d]
    vals = work[_VALS : _VALS + 5]
    for j in range(5):
        vals[j] = full[j]
    for i in range(d):
        theta[i] = math.exp(u[i]) if is_log[i] else u[i]
        if to_full[i] >= 0:
            vals[to_full[i]] = theta[i]
    alpha, beta1, beta2, xi1, xi2 = vals[0], vals[1], vals[2], vals[3], vals[4]
    k_factor = 1.0 if k_col < 0 else math.sqrt(k_ref / theta[k_col])
    c = 1.0 + beta1
    p1 = c * (c * (1.0 + alpha) - 1.0)
    q1 = 2.0 * c * c * xi1
    q2 = 2.0 * xi2
    # the Jacobian's coefficients, only where it is wanted (not for a cost or a probe)
    coef = work[_COEF : _COEF + 6 * d].reshape((d, 6))
    phase = w_phase.shape[0] > 0
    if want_jac:
        _coefficients(to_full, is_log, theta, alpha, c, xi1, q1, q2, coef)
    for start in range(0, n, _BLOCK):
        m = min(_BLOCK, n - start)
        _model_block(lam0, start, m, k_factor, p1, q1, beta2, q2, 1.0 / c, want_jac, phase, work)
        _residual_block(start, m, n, log_mag, w_mag, h_re, h_im, w_phase, work, r)
        if want_jac:
            _jacobian_block(coef, start, m, n, w_mag, w_phase, work, Jt, moves)
    base = 2 * n if w_phase.shape[0] > 0 else n
    for p in range(prior_col.shape[0]):
        col = prior_col[p]
        value = theta[col] if col >= 0 else prior_const[p]
        r[base + p] = (value - prior_mean[p]) / prior_sd[p]
        if want_jac:
            for i in range(d):
                Jt[i, base + p] = 0.0
            if col >= 0 and moves[col]:
                Jt[col, base + p] = (theta[col] if is_log[col] else 1.0) / prior_sd[p]


@_compiled
def evaluate_batch(
    U: FloatArray, data: tuple[Any, ...], n_residuals: int, want_jac: bool
) -> tuple[FloatArray, FloatArray]:
    """Residuals ``(K, R)`` and, if ``want_jac``, the Jacobian transposed, ``(K, d, R)``
    (else empty)."""
    k, d = U.shape
    r = np.empty((k, n_residuals))
    Jt = np.empty((k, d, n_residuals if want_jac else 0))
    scratch = np.empty((d, 0))
    work = workspace()
    every = np.ones(d, dtype=np.bool_)
    for c in range(k):
        _evaluate_one(U[c], data, r[c], Jt[c] if want_jac else scratch, want_jac, work, every)
    return r, Jt


@_compiled
def cost_batch(U: FloatArray, data: tuple[Any, ...], n_residuals: int) -> FloatArray:
    """Sum of squared residuals of each candidate, shape ``(K,)``."""
    k, d = U.shape
    r = np.empty(n_residuals)
    scratch = np.empty((d, 0))
    work = workspace()
    every = np.ones(d, dtype=np.bool_)
    out = np.empty(k)
    for c in range(k):
        _evaluate_one(U[c], data, r, scratch, False, work, every)
        out[c] = _dot(r, r)
    return out


@_compiled
def gradient_along(
    U: FloatArray, coordinate: npt.NDArray[np.int64], data: tuple[Any, ...], n_residuals: int
) -> FloatArray:
    """Per candidate ``c``, the derivative of its sum of squared residuals in coordinate
    ``coordinate[c]``, shape ``(K,)``: only that row of the Jacobian is computed."""
    k, d = U.shape
    r = np.empty(n_residuals)
    Jt = np.empty((d, n_residuals))
    work = workspace()
    moves = np.zeros(d, dtype=np.bool_)
    out = np.empty(k)
    for c in range(k):
        i = coordinate[c]
        moves[:] = False
        moves[i] = True
        _evaluate_one(U[c], data, r, Jt, True, work, moves)
        out[c] = 2.0 * _dot(Jt[i], r)
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _dot(a: FloatArray, b: FloatArray) -> float:
    """``a . b``, summed in any order (on vector instructions: a sum of squares of 400
    residuals would otherwise wait on each addition in turn)."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@_compiled
def _solve(A: FloatArray, b: FloatArray, x: FloatArray, M: FloatArray, y: FloatArray) -> bool:
    """``x = A^-1 b`` by Gaussian elimination with partial pivoting; False if singular.

    ``M`` (like ``A``) and ``y`` (like ``b``) are scratch: the copies it eliminates on.
    """
    d = b.shape[0]
    for i in range(d):
        y[i] = b[i]
        for j in range(d):
            M[i, j] = A[i, j]
    for col in range(d):
        piv = col
        big = abs(M[col, col])
        for row in range(col + 1, d):
            if abs(M[row, col]) > big:
                big = abs(M[row, col])
                piv = row
        if not big > 0.0:
            return False
        if piv != col:
            for j in range(d):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
            y[col], y[piv] = y[piv], y[col]
        for row in range(col + 1, d):
            f = M[row, col] / M[col, col]
            if f != 0.0:
                for j in range(col, d):
                    M[row, j] -= f * M[col, j]
                y[row] -= f * y[col]
    for row in range(d - 1, -1, -1):
        s = y[row]
        for j in range(row + 1, d):
            s -= M[row, j] * x[j]
        x[row] = s / M[row, row]
    finite = True  # (a loop: np.isfinite(x).all() would allocate)
    for i in range(d):
        finite = finite and math.isfinite(x[i])
    return finite


@_compiled
def _normal_equations(
    Jt: FloatArray, r: FloatArray, JtJ: FloatArray, Jtr: FloatArray, moves: npt.NDArray[np.bool_]
) -> None:
    """``J^T J`` and ``J^T r`` from the transposed Jacobian ``Jt`` (each entry one dot
    product of two contiguous rows); zero in the rows and columns of coordinates held
    (``moves`` False), whose Jacobian rows are zero."""
    d = Jt.shape[0]
    for a in range(d):
        Jtr[a] = _dot(Jt[a], r) if moves[a] else 0.0
        for b in range(a, d):
            JtJ[a, b] = _dot(Jt[a], Jt[b]) if moves[a] and moves[b] else 0.0
            JtJ[b, a] = JtJ[a, b]


@_compiled
def _second_derivative(
    Jt: FloatArray, r: FloatArray, r_h: FloatArray, step: FloatArray, h: float, out: FloatArray
) -> None:
    """The residuals' second derivative along ``step`` from the probe ``r_h`` at ``h step``:
    ``(2/h) ((r_h - r)/h - J step)``."""
    n = r.shape[0]
    for t in range(n):
        out[t] = (r_h[t] - r[t]) / h
    for i in range(Jt.shape[0]):
        s = step[i]
        for t in range(n):
            out[t] -= Jt[i, t] * s
    for t in range(n):
        out[t] *= 2.0 / h


@_compiled
def _clip_into(x: FloatArray, lower: FloatArray, upper: FloatArray, out: FloatArray) -> None:
    for i in range(x.shape[0]):
        v = x[i]
        if v < lower[i]:
            v = lower[i]
        elif v > upper[i]:
            v = upper[i]
        out[i] = v


@_compiled
def levenberg_marquardt(
    U: FloatArray,
    cost: FloatArray,
    mu: FloatArray,
    nu: FloatArray,
    dmax: FloatArray,
    converged: npt.NDArray[np.bool_],
    iterations: npt.NDArray[np.int64],
    evaluated: npt.NDArray[np.bool_],
    free: npt.NDArray[np.bool_],
    data: tuple[Any, ...],
    n_residuals: int,
    lower: FloatArray,
    upper: FloatArray,
    max_iter: int,
    chunk: int,
    tol: float,
    atol: float,
    geodesic: bool,
    max_nfev: int,
) -> int:
    """Up to ``chunk`` more Levenberg-Marquardt iterations of every unconverged candidate.

    The state (``U``, ``cost``, damping ``mu`` and its growth ``nu``, the
    largest diagonal ``dmax`` of ``J^T J`` seen, ``converged`` and the
    ``iterations`` done) is updated in place, so a caller can run the
    iterations in chunks. A candidate's residuals are evaluated afresh at the
    start of each chunk. Bounds are kept by projection, with an active set: a
    coordinate on a bound whose gradient pushes outward stays there for the
    iteration, so the step runs along the face. ``free[c, i]`` False holds
    coordinate ``i`` of candidate ``c`` (profile likelihood). With
    ``geodesic``, a second-order correction from the directional second
    derivative of the residuals follows curved valleys in far fewer steps (one
    more residual evaluation per iteration). Damping follows Nielsen's rule on
    the gain ratio. A candidate has converged when the Gauss-Newton decrement
    ``g^T A^-1 g`` is below ``max(atol, tol * cost)``, when it stops moving, or
    when the damping exceeds 1e14.

    Returns the number of residual evaluations made. ``max_nfev`` is shared
    out equally among the candidates still iterating (each stops at its share,
    give or take one iteration); a candidate whose share is used up only has
    its cost evaluated, and ``evaluated`` records whose cost is known.
    """
    k, d = U.shape
    r = np.empty(n_residuals)
    J = np.empty((d, n_residuals))  # transposed, as _evaluate_one fills it
    r_t = np.empty(n_residuals)
    J_t = np.empty((d, n_residuals))
    r_h = np.empty(n_residuals)
    rvv = np.empty(n_residuals)
    scratch = np.empty((d, 0))
    work = workspace()
    JtJ = np.empty((d, d))
    Jtr = np.empty(d)
    A = np.empty((d, d))
    lhs = np.empty((d, d))
    gn_lhs = np.empty((d, d))
    M = np.empty((d, d))  # scratch of _solve
    y = np.empty(d)
    g = np.empty(d)
    step = np.empty(d)
    sol = np.empty(d)
    accel = np.empty(d)
    jt_rvv = np.empty(d)
    movable = np.empty(d, dtype=np.bool_)
    u = np.empty(d)
    raw = np.empty(d)
    probe = np.empty(d)
    trial = np.empty(d)
    nfev = 0
    h = 0.1
    waiting = 0
    for c in range(k):
        if not (converged[c] or iterations[c] >= max_iter):
            waiting += 1
    share = max_nfev // max(waiting, 1)
    for c in range(k):
        done = converged[c] or iterations[c] >= max_iter
        if done and evaluated[c]:
            continue  # its cost is known
        u[:] = U[c]
        _evaluate_one(u, data, r, J, True, work, free[c])
        nfev += 1
        own = 1
        cst = _dot(r, r)
        cost[c] = cst
        evaluated[c] = True
        _normal_equations(J, r, JtJ, Jtr, free[c])
        for _ in range(chunk):
            if converged[c] or iterations[c] >= max_iter or own >= share:
                break
            own += 2 if geodesic else 1
            iterations[c] += 1
            for i in range(d):
                at_lower = u[i] <= lower[i] + 1e-12 and Jtr[i] > 0.0
                at_upper = u[i] >= upper[i] - 1e-12 and Jtr[i] < 0.0
                movable[i] = free[c, i] and not at_lower and not at_upper
            for i in range(d):
                g[i] = Jtr[i] if movable[i] else 0.0
                for j in range(d):
                    A[i, j] = JtJ[i, j] if (movable[i] and movable[j]) else 0.0
                if A[i, i] > dmax[c, i]:
                    dmax[c, i] = A[i, i]
            for i in range(d):
                for j in range(d):
                    lhs[i, j] = A[i, j]
                    gn_lhs[i, j] = A[i, j]
                if movable[i]:
                    lhs[i, i] += mu[c] * dmax[c, i]
                    gn_lhs[i, i] += 1e-12 * dmax[c, i]
                else:
                    # a held coordinate: identity row, zero gradient, so its step is 0
                    for j in range(d):
                        lhs[i, j] = 0.0
                        gn_lhs[i, j] = 0.0
                    lhs[i, i] = 1.0
                    gn_lhs[i, i] = 1.0
            if _solve(lhs, g, sol, M, y):
                for i in range(d):
                    step[i] = -sol[i]
                newton = np.inf
                if _solve(gn_lhs, g, sol, M, y):
                    newton = _dot(g, sol)
            else:
                # numerically singular (the damping is tiny against J^T J): a scaled gradient step
                for i in range(d):
                    step[i] = -g[i] / lhs[i, i] if lhs[i, i] > 0.0 else 0.0
                newton = np.inf
            # the Gauss-Newton decrement g^T A^-1 g: what a full step could still gain
            if newton <= max(atol, tol * cst):
                converged[c] = True
            for i in range(d):
                if not movable[i]:
                    step[i] = 0.0
            if geodesic:
                for i in range(d):
                    raw[i] = u[i] + h * step[i]
                _clip_into(raw, lower, upper, probe)
                _evaluate_one(probe, data, r_h, scratch, False, work, free[c])
                nfev += 1
                inside = True
                for i in range(d):
                    if probe[i] != raw[i]:
                        inside = False
                _second_derivative(J, r, r_h, step, h, rvv)
                for i in range(d):
                    jt_rvv[i] = _dot(J[i], rvv) if movable[i] else 0.0
                if _solve(lhs, jt_rvv, accel, M, y):
                    v2 = 0.0
                    a2 = 0.0
                    for i in range(d):
                        if not movable[i]:
                            accel[i] = 0.0
                        accel[i] = -accel[i]
                        v2 += dmax[c, i] * step[i] * step[i]
                        a2 += dmax[c, i] * accel[i] * accel[i]
                    a_norm = math.sqrt(a2)
                    if inside and math.isfinite(a_norm) and a_norm <= 0.75 * math.sqrt(v2):
                        for i in range(d):
                            step[i] += 0.5 * accel[i]
            for i in range(d):
                raw[i] = u[i] + step[i]
            _clip_into(raw, lower, upper, trial)
            _evaluate_one(trial, data, r_t, J_t, True, work, free[c])
            nfev += 1
            cost_t = _dot(r_t, r_t)
            better = math.isfinite(cost_t) and cost_t < cst
            # gain ratio: actual over predicted decrease of the quadratic model
            pred = 0.0
            for i in range(d):
                pred -= 2.0 * step[i] * g[i]
                for j in range(d):
                    pred -= step[i] * A[i, j] * step[j]
            rho = (cst - cost_t) / max(pred, 1e-300)
            moved = 0.0
            for i in range(d):
                moved = max(moved, abs(trial[i] - u[i]))
            if better:
                u[:] = trial
                r, r_t = r_t, r
                J, J_t = J_t, J
                cst = cost_t
                _normal_equations(J, r, JtJ, Jtr, free[c])
                rho_acc = min(max(rho, 0.0), 1.0)
                mu[c] = max(mu[c] * max(1.0 / 3.0, 1.0 - (2.0 * rho_acc - 1.0) ** 3), 1e-15)
                nu[c] = 2.0
            else:
                mu[c] = mu[c] * nu[c]
                nu[c] = nu[c] * 2.0
            if moved < 1e-13 or mu[c] > 1e14:
                converged[c] = True
        U[c] = u
        cost[c] = cst
    return nfev


_compiled_once = False


def compile_all() -> None:
    """Compile (or load from the disk cache) every kernel, once per process.

    The first call after installation compiles for several seconds; later
    processes load the cached machine code in a fraction of a second.
    :func:`fitting.identify` calls this before it starts its time budget, so
    that compiling never counts as fitting time. ``make install`` and the
    container build call it to fill the cache.
    """
    global _compiled_once
    if _compiled_once:
        return
    n, d = 4, 5
    data = pack(
        lam=np.geomspace(0.5, 2.0, n),
        log_magnitude=np.zeros(n),
        w_mag=np.ones(n),
        h_meas=np.ones(n, dtype=np.complex128),
        w_phase=np.ones(n),
        full=np.ones(5),
        to_full=np.arange(d, dtype=np.int64),
        is_log=np.ones(d, dtype=np.bool_),
        k_col=-1,
        k_ref=1.0,
        prior_col=np.zeros(0, dtype=np.int64),
        prior_const=np.zeros(0),
        prior_mean=np.zeros(0),
        prior_sd=np.zeros(0),
    )
    U = np.zeros((1, d))
    evaluate_batch(U, data, 2 * n, True)
    cost_batch(U, data, 2 * n)
    gradient_along(U, np.zeros(1, dtype=np.int64), data, 2 * n)
    levenberg_marquardt(
        U,
        np.full(1, np.nan),
        np.full(1, 1e-3),
        np.full(1, 2.0),
        np.full((1, d), 1e-12),
        np.zeros(1, dtype=np.bool_),
        np.zeros(1, dtype=np.int64),
        np.zeros(1, dtype=np.bool_),
        np.ones((1, d), dtype=np.bool_),
        data,
        2 * n,
        np.full(d, -3.0),
        np.full(d, 3.0),
        2,
        2,
        1e-9,
        0.0,
        True,
        100,
    )
    _compiled_once = True

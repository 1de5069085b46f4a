"""Where a profile crosses the threshold between two of its points.

A profile is traced as points ``(o, d)``: the offset ``o`` of the held
coordinate from the optimum and the rise ``d`` of the sum of squares there.
Its signed root ``s(o) = sqrt(d)`` is linear in ``o`` where the likelihood is
quadratic, so the crossing of ``s = sqrt(threshold)`` is interpolated in ``s``.
Each point also knows the slope of ``s``: at a constrained minimum the
derivative of the rise along the held coordinate is the gradient of the sum
of squares there (the other coordinates are stationary), and at the optimum
``ds/do`` is one over the standard error. With both slopes the crossing is
that of the cubic Hermite interpolant of ``s``, which follows a curved profile
far closer than the chord (measured in ``docs/benchmarks.md``, run 8 of the
speed section); where a slope is unknown, where the two slopes are too far
from the chord's for the cubic to be monotone (the profile kinks between the
points: another constrained minimum at one of them), or where the cubic does
not settle inside the bracket, the chord's crossing is taken.
"""

from __future__ import annotations

import math

__all__ = ["AGREE", "crossing", "crossings", "root_slope", "settled"]

#: A crossing is settled where the cubic's and the chord's agree within this fraction
#: of its offset.
AGREE = 0.005

#: The slopes over the chord's, ``a^2 + b^2``, at most, for the cubic to be used.
_MONOTONE = 9.0
#: Newton steps on the cubic, at most; each halves the bracket where it would leave it.
_STEPS = 30
#: Tolerance on the crossing, as a fraction of the bracket.
_TOL = 1e-10


def root_slope(rise: float, rise_slope: float) -> float:
    """``ds/do`` of the signed root ``s = sqrt(rise)`` from ``d rise / do``; NaN where the
    rise is too small for the ratio to mean anything."""
    if not rise > 1e-9:
        return math.nan
    return rise_slope / (2.0 * math.sqrt(rise))


def settled(cubic: float | None, chord: float) -> bool:
    """Whether a crossing is known without more points, from :func:`crossings`: the cubic
    applies and crosses within :data:`AGREE` of the chord's crossing, relative to the
    crossing's offset (the chord errs by the bend; the cubic, which follows it, by far
    less)."""
    return cubic is not None and abs(cubic - chord) <= AGREE * abs(cubic)


def crossing(
    o0: float, d0: float, m0: float | None, o1: float, d1: float, m1: float | None,
    threshold: float,
) -> float:  # fmt: skip
    """The offset in ``[o0, o1]`` where the rise reaches ``threshold``: the cubic's
    crossing where it applies, else the chord's (:func:`crossings`)."""
    cubic, chord = crossings(o0, d0, m0, o1, d1, m1, threshold)
    return chord if cubic is None else cubic


def crossings(
    o0: float, d0: float, m0: float | None, o1: float, d1: float, m1: float | None,
    threshold: float,
) -> tuple[float | None, float]:  # fmt: skip
    """Where in ``[o0, o1]`` the rise reaches ``threshold``, by the cubic and by the chord.

    Parameters
    ----------
    o0, d0, m0 : float
        The inner point's offset [internal units], rise [chi-square] below the
        threshold, and the slope of the signed root there [1/internal unit]
        (NaN or None where unknown).
    o1, d1, m1 : float
        The outer point's, at or past the threshold.
    threshold : float
        The rise that ends the interval.

    Returns
    -------
    cubic : float or None
        The crossing of the Hermite cubic of the signed root; None where the slopes are
        unknown, not positive or too far from the chord's, or where the cubic does not
        settle inside the bracket.
    chord : float
        The crossing of the chord.
    """
    r0, r1, rt = math.sqrt(max(d0, 0.0)), math.sqrt(d1), math.sqrt(threshold)
    if r1 - r0 <= 1e-12:
        return None, o1
    t_chord = (rt - r0) / (r1 - r0)
    h = o1 - o0
    chord = float(o0 + t_chord * h)
    if m0 is None or m1 is None:
        return None, chord
    # the slopes against the chord's: where they leave the region in which the cubic is
    # monotone (Fritsch and Carlson, SIAM J. Numer. Anal. 17, 1980), the profile bends
    # or kinks between the points (another constrained minimum at one of them)
    a, b = m0 * h / (r1 - r0), m1 * h / (r1 - r0)
    if not (a > 0.0 and b > 0.0 and a * a + b * b <= _MONOTONE):
        return None, chord
    t = _cubic_root(r0 - rt, m0 * h, r1 - rt, m1 * h, t_chord)
    return (None if t is None else float(o0 + t * h)), chord


def _cubic_root(p0: float, v0: float, p1: float, v1: float, t: float) -> float | None:
    """The root in ``(0, 1)`` of the Hermite cubic with values ``p0 < 0 <= p1`` and
    derivatives ``v0, v1`` at 0 and 1, by Newton from ``t`` kept inside a bracket that
    halves where a step would leave it; None where it does not settle."""
    # p(t) = p0 + v0 t + a t^2 + b t^3
    a = 3.0 * (p1 - p0) - 2.0 * v0 - v1
    b = 2.0 * (p0 - p1) + v0 + v1
    lo, hi = 0.0, 1.0
    for _ in range(_STEPS):
        p = p0 + t * (v0 + t * (a + t * b))
        if p == 0.0:
            return t
        if p < 0.0:
            lo = t
        else:
            hi = t
        dp = v0 + t * (2.0 * a + 3.0 * t * b)
        step = p / dp if dp > 0.0 else math.inf
        nxt = t - step
        if not lo < nxt < hi:
            nxt = 0.5 * (lo + hi)
        if abs(nxt - t) <= _TOL or hi - lo <= _TOL:
            return nxt
        t = nxt
    return None

"""Where a profile crosses the threshold between two points: Hermite with slopes, else chord."""

from __future__ import annotations

import math

import pytest

from fitting.profile_crossing import crossing, crossings, root_slope, settled

THRESHOLD = 3.841458820694124


def curved(o: float) -> tuple[float, float]:
    """A signed root that bends, s = o + 0.3 o^2: the rise and the slope of s."""
    s = o + 0.3 * o * o
    return s * s, 1.0 + 0.6 * o


#: Where curved(o)'s rise is the threshold: o + 0.3 o^2 = sqrt(threshold).
TRUE_END = (-1.0 + math.sqrt(1.0 + 1.2 * math.sqrt(THRESHOLD))) / 0.6


def test_a_straight_signed_root_is_crossed_exactly_with_or_without_slopes() -> None:
    # rise = (2 o)^2: s = 2 o, ds/do = 2; the threshold's root at sqrt(3.84)/2
    end = math.sqrt(THRESHOLD) / 2.0
    assert crossing(0.5, 1.0, 2.0, 2.0, 16.0, 2.0, THRESHOLD) == pytest.approx(end, abs=1e-12)
    assert crossing(0.5, 1.0, math.nan, 2.0, 16.0, math.nan, THRESHOLD) == pytest.approx(end)


def test_with_slopes_a_bending_profile_is_crossed_far_closer_than_by_the_chord() -> None:
    (d0, m0), (d1, m1) = curved(0.5), curved(2.0)
    hermite = crossing(0.5, d0, m0, 2.0, d1, m1, THRESHOLD)
    chord = crossing(0.5, d0, math.nan, 2.0, d1, math.nan, THRESHOLD)
    assert abs(chord - TRUE_END) > 0.03
    # a quadratic signed root: the cubic through its values and slopes is exact
    assert abs(hermite - TRUE_END) < 1e-9


def test_from_the_optimum_the_slope_is_one_over_the_standard_error() -> None:
    # at the optimum the rise is 0 and s grows as o / se (here se = 1)
    d1, m1 = curved(2.0)
    assert abs(crossing(0.0, 0.0, 1.0, 2.0, d1, m1, THRESHOLD) - TRUE_END) < 1e-9


@pytest.mark.parametrize("bad", [math.nan, 0.0, -1.0])
def test_an_unknown_or_falling_slope_takes_the_chord(bad: float) -> None:
    (d0, m0), (d1, m1) = curved(0.5), curved(2.0)
    chord = crossing(0.5, d0, math.nan, 2.0, d1, math.nan, THRESHOLD)
    assert crossing(0.5, d0, bad, 2.0, d1, m1, THRESHOLD) == chord
    assert crossing(0.5, d0, m0, 2.0, d1, bad, THRESHOLD) == chord


def test_the_crossing_stays_inside_the_bracket_whatever_the_slopes() -> None:
    # slopes that make the cubic overshoot: still a point of the bracket
    for m0, m1 in [(50.0, 0.01), (0.01, 50.0), (1e-6, 1e-6), (1e6, 1e6)]:
        o = crossing(1.0, 1.0, m0, 3.0, 9.0, m1, 4.0)
        assert 1.0 <= o <= 3.0


def test_root_slope_of_the_rise() -> None:
    # rise = s^2: d rise / do = 2 s ds/do
    assert root_slope(4.0, 2.0 * 2.0 * 0.75) == pytest.approx(0.75)
    assert math.isnan(root_slope(0.0, 1.0))


def test_a_kink_between_the_points_takes_the_chord() -> None:
    # a profile of the benchmark (nominal truth, complex, beta2's lower end): the outer
    # point sits in another constrained minimum, its slope six times the chord's; the
    # cubic would cross at 0.427, 0.13 from the inner point whose rise is 3.66
    inner, outer = (0.2972, 3.66, 3.979), (0.4644, 8.041, 34.547)
    o = crossing(*inner, *outer, THRESHOLD)
    assert o == crossing(inner[0], inner[1], math.nan, outer[0], outer[1], math.nan, THRESHOLD)
    assert o < 0.31


def test_an_end_is_settled_where_the_cubic_and_the_chord_agree() -> None:
    # a straight signed root: both cross at the same offset, settled at once
    assert settled(*crossings(0.5, 1.0, 2.0, 2.0, 16.0, 2.0, THRESHOLD))
    # a bending one: the chord errs by 0.03 of an end at 1.2, not settled
    (d0, m0), (d1, m1) = curved(0.5), curved(2.0)
    assert not settled(*crossings(0.5, d0, m0, 2.0, d1, m1, THRESHOLD))
    # without slopes nothing is settled
    assert not settled(*crossings(0.5, 1.0, math.nan, 2.0, 16.0, math.nan, THRESHOLD))

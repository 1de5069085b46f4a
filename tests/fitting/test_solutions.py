"""Which candidates are one solution."""

from __future__ import annotations

import numpy as np

from fitting.solutions import SAME_SOLUTION, same_solution


def test_points_within_the_rule_in_every_coordinate_are_one_solution() -> None:
    u = np.array([0.1, -2.0, 1.4, -1.6, -1.2])
    assert same_solution(u, u)
    assert same_solution(u, u + 0.9 * SAME_SOLUTION)
    near_but_one_coordinate = u.copy()
    near_but_one_coordinate[3] += 1.1 * SAME_SOLUTION
    assert not same_solution(u, near_but_one_coordinate)
    assert not same_solution(u, u - 1.1 * SAME_SOLUTION)


def test_a_point_that_is_not_a_number_is_no_new_solution() -> None:
    u = np.array([0.1, -2.0, 1.4, -1.6, -1.2])
    broken = u.copy()
    broken[1] = np.nan
    assert same_solution(u, broken)

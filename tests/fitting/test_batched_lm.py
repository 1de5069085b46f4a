"""Levenberg-Marquardt on many starts at once (fitting.batched_lm)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from fitting.batched_lm import minimise
from fitting.search import Budget

FloatArray = np.ndarray


def _rosenbrock(X: FloatArray) -> FloatArray:
    """Residuals of Rosenbrock's valley, (K, 2): the minimum 0 at (1, 1)."""
    return np.stack([10.0 * (X[:, 1] - X[:, 0] ** 2), 1.0 - X[:, 0]], axis=1)


def _evaluate(X: FloatArray) -> tuple[FloatArray, FloatArray]:
    J = np.zeros((X.shape[0], 2, 2))
    J[:, 0, 0], J[:, 0, 1], J[:, 1, 0] = -20.0 * X[:, 0], 10.0, -1.0
    return _rosenbrock(X), J


def _budget() -> Budget:
    return Budget(2**62, math.inf)


def test_every_start_goes_down_the_curved_valley_to_the_minimum() -> None:
    starts = np.array([[-1.2, 1.0], [2.0, -1.0], [0.0, 3.0], [-2.0, -2.0]])
    box = (np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    out = minimise(_evaluate, _rosenbrock, starts, box, _budget())
    assert out.converged.all()
    np.testing.assert_allclose(out.x, 1.0, atol=1e-6)
    assert np.all(out.cost < 1e-12)


def test_a_minimum_on_a_bound_is_found_as_scipy_finds_it() -> None:
    # x0 <= 0.5 keeps the valley's minimum out of reach: the constrained minimum is on it
    box = (np.array([-5.0, -5.0]), np.array([0.5, 5.0]))
    out = minimise(_evaluate, _rosenbrock, np.array([[-1.2, 1.0], [0.0, 4.0]]), box, _budget())
    ref = least_squares(lambda x: _rosenbrock(x[None, :])[0], [-1.2, 1.0], bounds=box)
    assert out.converged.all() and np.all(out.x[:, 0] <= 0.5)
    np.testing.assert_allclose(out.x, np.tile(ref.x, (2, 1)), atol=1e-6)
    np.testing.assert_allclose(out.cost, 2.0 * ref.cost, rtol=1e-8)


def test_a_start_where_the_residuals_are_not_finite_stays_unconverged() -> None:
    def residuals(X: FloatArray) -> FloatArray:
        r = _rosenbrock(X)
        r[X[:, 0] > 4.0] = np.nan  # outside the model's range
        return r

    def evaluate(X: FloatArray) -> tuple[FloatArray, FloatArray]:
        return residuals(X), _evaluate(X)[1]

    box = (np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    out = minimise(evaluate, residuals, np.array([[4.5, 0.0], [-1.2, 1.0]]), box, _budget())
    assert out.converged.tolist() == [False, True]
    np.testing.assert_allclose(out.x[1], 1.0, atol=1e-6)


def test_a_spent_budget_stops_every_start_where_it_is() -> None:
    spent = Budget(2**62, 1e-9)
    spent.left()
    box = (np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    out = minimise(_evaluate, _rosenbrock, np.array([[-1.2, 1.0]]), box, spent)
    assert not out.converged.any()
    np.testing.assert_array_equal(out.x, [[-1.2, 1.0]])

"""Global search: the starts, the batched Levenberg-Marquardt, the staged search."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.optimize import least_squares

from fitting import FitOptions
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt, global_search, sobol_starts
from model import SuspensionParameters
from tests.fitting.conftest import MakeMeasurement

MASS, K = 9600.0, 1.2e6


def test_starts_are_deterministic_and_inside_the_bounds(make_measurement: MakeMeasurement) -> None:
    problem = Problem(make_measurement(), mass=MASS, stiffness=K, options=FitOptions())
    a, b = sobol_starts(problem, 100, seed=7), sobol_starts(problem, 100, seed=7)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (100, 5)
    assert np.all(a >= problem.lower) and np.all(a <= problem.upper)
    assert not np.array_equal(a, sobol_starts(problem, 100, seed=8))
    # the caller may change its copy without touching the next caller's
    a[:] = 0.0
    np.testing.assert_array_equal(sobol_starts(problem, 100, seed=7), b)


def test_batched_lm_reaches_the_minimum_scipy_finds(make_measurement: MakeMeasurement) -> None:
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=3)
    problem = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    u_true = problem.to_internal(SuspensionParameters().dimensionless())
    rng = np.random.default_rng(0)
    U0 = u_true + rng.normal(0.0, 0.2, (6, 5))
    U, cost, conv = batched_levenberg_marquardt(problem, U0, Budget(10**6, 60.0), max_iter=200)
    ref = least_squares(
        lambda u: problem.residuals(u[None, :])[0], u_true, method="lm", xtol=1e-15, ftol=1e-15
    )
    best = 2.0 * float(ref.cost)
    assert conv.all()
    np.testing.assert_allclose(cost, best, rtol=1e-7)
    np.testing.assert_allclose(U, np.broadcast_to(ref.x, U.shape), atol=1e-3)


def test_fixed_coordinates_stay_where_they_were_put(make_measurement: MakeMeasurement) -> None:
    problem = Problem(make_measurement(noise=0.01), mass=MASS, stiffness=K, options=FitOptions())
    U0 = sobol_starts(problem, 4, seed=2)
    mask = np.zeros_like(U0, dtype=bool)
    mask[:, 1] = True
    U, _, _ = batched_levenberg_marquardt(problem, U0, Budget(10**6, 60.0), fixed_mask=mask)
    np.testing.assert_array_equal(U[:, 1], problem.clip(U0)[:, 1])


#: Options of the held-coordinate test: every coordinate its parameter's; and with alpha
#: fixed (coordinates shifted against the parameters), k estimated and priors, one of
#: them on the coordinate held (a constant term of the sum of squares while it is held).
HELD_OPTIONS: dict[str, dict[str, Any]] = {
    "default": {},
    "alpha fixed, k estimated, priors": {
        "fixed": {"alpha": 0.6},
        "estimate_stiffness": True,
        "priors": {"stiffness": (1.2e6, 1e5), "xi1": (0.2, 0.05), "beta2": (4.0, 1.0)},
    },
}


@pytest.mark.parametrize("label", list(HELD_OPTIONS))
@pytest.mark.parametrize("complex_data", [False, True])
def test_a_held_coordinate_fits_as_that_parameter_fixed(
    make_measurement: MakeMeasurement, complex_data: bool, label: str
) -> None:
    """Holding a coordinate (the profile likelihood's fits) is fixing its parameter.

    The kernels skip the held coordinate's Jacobian row; the constrained minimum
    must be the one of the problem without that parameter, from the same start.
    """
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, complex_data=complex_data, seed=3)
    options = HELD_OPTIONS[label]
    problem = Problem(m, mass=MASS, stiffness=K, options=FitOptions(**options))
    U0 = problem.clip(sobol_starts(problem, 6, seed=8))
    held = problem.free.index("beta2")
    mask = np.zeros_like(U0, dtype=bool)
    mask[:, held] = True
    U, cost, _ = batched_levenberg_marquardt(
        problem, U0, Budget(10**6, 60.0), fixed_mask=mask, max_iter=400, tol=1e-12
    )
    for k in range(U0.shape[0]):
        value = problem.value_dict(U0[k])["beta2"]
        priors = dict(options.get("priors", {}))
        mean, sd = priors.pop("beta2", (value, 1.0))
        fixed_options = {**options, "priors": priors,
                         "fixed": {**options.get("fixed", {}), "beta2": value}}  # fmt: skip
        fixed = Problem(m, mass=MASS, stiffness=K, options=FitOptions(**fixed_options))
        u0 = np.delete(U0[k], held)[None, :]
        Uf, cost_f, _ = batched_levenberg_marquardt(
            fixed, u0, Budget(10**6, 60.0), max_iter=400, tol=1e-12
        )
        np.testing.assert_allclose(cost[k], cost_f[0] + ((value - mean) / sd) ** 2, rtol=1e-9)
        # (with k estimated the valley is nearly flat along k, and the held problem's one
        # more, constant, residual changes the last bits of its path: the point along the
        # valley where the tolerance stops it moves by up to 1e-4; the sums agree)
        np.testing.assert_allclose(np.delete(U[k], held), Uf[0], atol=1e-6 if not options else 1e-3)


def test_global_search_finds_noise_free_truth_and_its_twin(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(), mass=MASS, stiffness=K, options=FitOptions())
    result = global_search(problem, n_starts=384, seed=0, budget=Budget(10**6, 60.0))
    assert result.cost[0] < 1e-16
    truth = problem.to_internal(SuspensionParameters().dimensionless())
    twin = problem.to_internal(
        {"alpha": 3.215, "beta1": 0.1, "beta2": 0.836, "xi1": 0.248, "xi2": 0.242}
    )
    found = result.U[result.cost < 1e-12]
    assert np.min(np.max(np.abs(found - truth), axis=1)) < 1e-5
    assert np.min(np.max(np.abs(found - twin), axis=1)) < 2e-3  # the twin, to its 4 printed digits


def test_search_stops_when_the_budget_is_spent(make_measurement: MakeMeasurement) -> None:
    problem = Problem(make_measurement(noise=0.01), mass=MASS, stiffness=K, options=FitOptions())
    budget = Budget(300, 60.0)
    global_search(problem, n_starts=256, seed=0, budget=budget)
    assert budget.exhausted is not None and "evaluation budget" in budget.exhausted

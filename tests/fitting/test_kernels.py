"""The compiled kernels: linear solves, chunked iterations, the evaluation budget."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from fitting import FitOptions, kernels
from fitting import search as search_module
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt, sobol_starts
from tests.fitting.conftest import MakeMeasurement

MASS, K = 9600.0, 1.2e6


@pytest.mark.parametrize("d", [1, 3, 6])
def test_solve_matches_numpy_and_reports_a_singular_matrix(d: int) -> None:
    rng = np.random.default_rng(d)
    A = rng.normal(size=(d, d))
    b = rng.normal(size=d)
    x = np.empty(d)
    assert kernels._solve(A, b, x)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
    singular = A.copy()
    singular[-1] = 0.0
    assert not kernels._solve(singular, b, x)


def test_iterations_in_chunks_give_the_same_minimum(
    make_measurement: MakeMeasurement, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The time budget is checked between chunks; chunking must not change the path.

    Six iterations from Sobol starts are far from converged, so every step (and
    so the damping carried from chunk to chunk) shows in the result.
    """
    problem = Problem(make_measurement(noise=0.01), mass=MASS, stiffness=K, options=FitOptions())
    U0 = sobol_starts(problem, 5, seed=4)
    U, cost, conv = batched_levenberg_marquardt(problem, U0, Budget(10**6, 60.0), max_iter=6)
    monkeypatch.setattr(search_module, "_CHUNK_WORK", 1)  # one iteration per compiled call
    U1, cost1, conv1 = batched_levenberg_marquardt(problem, U0, Budget(10**6, 60.0), max_iter=6)
    np.testing.assert_allclose(U1, U, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cost1, cost, rtol=1e-9)
    np.testing.assert_array_equal(conv1, conv)


def test_evaluation_budget_stops_the_iterations_with_every_cost_known(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(noise=0.01), mass=MASS, stiffness=K, options=FitOptions())
    U0 = sobol_starts(problem, 8, seed=5)
    budget = Budget(30, 60.0)
    U, cost, conv = batched_levenberg_marquardt(problem, U0, budget, max_iter=100)
    assert budget.exhausted is not None and "evaluation budget" in budget.exhausted
    # an iteration started below the cap finishes (2 evaluations); past it, a candidate only
    # has its cost evaluated
    assert budget.nfev <= 30 + 1 + 8
    assert np.all(np.isfinite(cost)) and not conv.all()
    np.testing.assert_allclose(cost, problem.cost(U), rtol=1e-12)


def test_cache_goes_to_a_private_temporary_folder_only_when_needed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert kernels.cache_dir("", tmp_path) is None  # numba caches beside the source
    assert kernels.cache_dir("/somewhere", tmp_path) is None  # NUMBA_CACHE_DIR wins
    # an installation this user cannot write to (os.access, since root can write anywhere)
    monkeypatch.setattr(kernels.os, "access", lambda path, mode: False)
    chosen = kernels.cache_dir("", tmp_path)
    assert chosen is not None
    assert Path(chosen).parent == Path(tempfile.gettempdir())
    assert chosen.endswith(f"airspring-numba-{os.getuid()}")
    assert kernels.cache_dir("/somewhere", tmp_path) is None

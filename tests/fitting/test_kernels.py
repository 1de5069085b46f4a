"""The compiled kernels: linear solves, chunked iterations, the evaluation budget."""

from __future__ import annotations

import os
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
    A0, b0 = A.copy(), b.copy()
    M, y = np.empty((d, d)), np.empty(d)
    assert kernels._solve(A, b, x, M, y)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
    # it eliminates on its scratch, not on the matrix and vector it was given
    np.testing.assert_array_equal(A, A0)
    np.testing.assert_array_equal(b, b0)
    singular = A.copy()
    singular[-1] = 0.0
    assert not kernels._solve(singular, b, x, M, y)


def test_atan2_matches_the_library_to_two_units_in_the_last_place() -> None:
    """The phase residual's arctangent, written for vector instructions, is math.atan2."""
    import math

    rng = np.random.default_rng(0)
    angle = rng.uniform(-math.pi, math.pi, 20_000)
    radius = np.exp(rng.uniform(-40.0, 40.0, angle.size))
    points = list(zip(radius * np.sin(angle), radius * np.cos(angle), strict=True))
    points += [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)]
    points += [(0.0, 0.0), (-0.0, -0.0), (1e-300, 1.0), (5e-324, -1.0), (3.0, 3.0), (-2.0, 2.0)]
    inf = math.inf
    points += [(inf, 1.0), (-inf, -1.0), (1.0, inf), (1.0, -inf), (-0.0, -inf)]
    points += [(inf, inf), (-inf, inf), (inf, -inf), (-inf, -inf)]
    for y, x in points:
        want, got = math.atan2(y, x), kernels._atan2(y, x)
        assert abs(got - want) <= 2.0 * math.ulp(want), (y, x)
        assert math.copysign(1.0, got) == math.copysign(1.0, want), (y, x)
    assert math.isnan(kernels._atan2(math.nan, 1.0))
    assert math.isnan(kernels._atan2(1.0, math.nan))


def test_log_row_matches_the_library_to_one_unit_in_the_last_place() -> None:
    """The magnitude residual's logarithm, bit arithmetic and a polynomial, is math.log."""
    import math

    rng = np.random.default_rng(1)
    values = np.exp(rng.uniform(-700.0, 700.0, 4 * kernels._BLOCK))
    values[:200] = np.exp(rng.uniform(-0.4, 0.4, 200))  # around 1 and sqrt(2), sqrt(1/2)
    special = [0.0, 1.0, 2.0, 0.5, math.sqrt(2.0), math.sqrt(0.5), 1e-310, 5e-324, math.inf]
    special += [math.nan, -1.0, np.nextafter(math.sqrt(2.0), 3.0), 2.2250738585072014e-308]
    values[200 : 200 + len(special)] = special
    work = kernels.workspace()
    B = kernels._BLOCK
    for start in range(0, values.size, B):
        chunk = values[start : start + B]
        work[kernels._MOD2 * B : kernels._MOD2 * B + chunk.size] = chunk
        kernels._log_row(work, kernels._MOD2, kernels._LN_MOD2, chunk.size)
        got = work[kernels._LN_MOD2 * B : kernels._LN_MOD2 * B + chunk.size]
        for x, g in zip(chunk, got, strict=True):
            if math.isnan(x) or x < 0:
                assert math.isnan(g), x
            elif x == 0:
                assert g == -math.inf
            else:
                want = math.log(x)
                assert g == want or abs(g - want) <= math.ulp(want), x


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


def test_an_evaluation_budget_is_shared_by_the_candidates(
    make_measurement: MakeMeasurement,
) -> None:
    problem = Problem(make_measurement(noise=0.01), mass=MASS, stiffness=K, options=FitOptions())
    U0 = problem.clip(sobol_starts(problem, 8, seed=6))
    U, _, _ = batched_levenberg_marquardt(problem, U0, Budget(100, 60.0), max_iter=100)
    moved = np.max(np.abs(U - U0), axis=1) > 0
    assert moved.all(), "every candidate takes steps, not the first ones only"


def test_cache_goes_to_a_private_temporary_folder_only_when_needed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert kernels.cache_dir("", tmp_path) is None  # numba caches beside the source
    assert kernels.cache_dir("/somewhere", tmp_path) is None  # NUMBA_CACHE_DIR wins
    # a read-only installation and no writable home (os.access, since root can write anywhere)
    writable: set[Path] = set()
    monkeypatch.setattr(kernels.os, "access", lambda path, mode: Path(path) in writable)
    monkeypatch.setattr(kernels.tempfile, "gettempdir", lambda: str(tmp_path))
    (tmp_path / "home").mkdir()
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    chosen = kernels.cache_dir("", tmp_path / "site-packages")
    expected = tmp_path / f"airspring-numba-{os.getuid()}"
    assert chosen == str(expected)
    assert expected.stat().st_mode & 0o777 == 0o700  # created private
    assert kernels.cache_dir("/somewhere", tmp_path) is None
    writable.add(tmp_path / "home")  # a home numba can cache under: numba's own choice
    assert kernels.cache_dir("", tmp_path / "site-packages") is None
    writable.clear()
    expected.chmod(0o777)  # a folder others may write to is refused: the cache holds code
    fallback = kernels.cache_dir("", tmp_path / "site-packages")
    assert fallback is not None and Path(fallback) != expected  # a fresh one of its own
    assert Path(fallback).stat().st_mode & 0o777 == 0o700
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    writable.add(tmp_path)  # numba would create xdg/ inside a writable folder
    assert kernels.cache_dir("", tmp_path / "site-packages") is None

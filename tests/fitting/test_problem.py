"""The least-squares problem: residuals from the model itself, the analytic Jacobian, coarsening."""

from __future__ import annotations

import numpy as np
import pytest

from fitting import FitOptions
from fitting.problem import Problem
from fitting.search import sobol_starts
from model import SuspensionParameters, transmissibility
from tests.fitting.conftest import MakeMeasurement

MASS, K = 9600.0, 1.2e6

OPTIONS = {
    "default": FitOptions(),
    "beta2 fixed": FitOptions(fixed={"beta2": 4.0}),
    "k estimated, prior": FitOptions(estimate_stiffness=True, priors={"stiffness": (1.2e6, 1e5)}),
    "linear beta1, prior on alpha": FitOptions(
        bounds={"beta1": (-0.02, 1.0)}, priors={"alpha": (0.6, 0.1)}
    ),
}


def reference_residuals(problem: Problem, u: np.ndarray) -> np.ndarray:
    """Residuals of one candidate computed from ``model.transmissibility`` directly."""
    v = problem.value_dict(u)
    params = SuspensionParameters(
        **{n: v[n] for n in ("alpha", "beta1", "beta2", "xi1", "xi2")},
        mass=MASS,
        stiffness=v["stiffness"],
    )
    h = transmissibility(params, problem.frequency_hz)
    rows = [(np.log(np.abs(h)) - problem.log_magnitude) * problem.w_mag]
    if problem.phase is not None:
        assert problem.w_phase is not None
        d = np.angle(h) - problem.phase
        rows.append(np.angle(np.exp(1j * d)) * problem.w_phase)
    rows.append(np.array([(v[name] - m) / s for name, m, s in problem.priors]))
    return np.concatenate(rows)


#: Point counts: one block of the kernels' evaluation, and several with a partial last one.
POINTS = [200, 600]


@pytest.mark.parametrize("n_points", POINTS)
@pytest.mark.parametrize("complex_data", [False, True])
@pytest.mark.parametrize("label", list(OPTIONS))
def test_residuals_are_the_weighted_log_ratio_of_model_and_data(
    make_measurement: MakeMeasurement, label: str, complex_data: bool, n_points: int
) -> None:
    m = make_measurement(
        noise=0.02, phase_noise_deg=1.0, complex_data=complex_data, seed=4,
        frequency_hz=np.geomspace(0.1, 10.0, n_points),
    )  # fmt: skip
    problem = Problem(m, mass=MASS, stiffness=K, options=OPTIONS[label], noise_scale=0.7)
    U = sobol_starts(problem, 16, seed=3)
    r = problem.residuals(U)
    assert r.shape == (16, problem.n_residuals)
    for k in range(U.shape[0]):
        np.testing.assert_allclose(r[k], reference_residuals(problem, U[k]), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("n_points", POINTS)
@pytest.mark.parametrize("complex_data", [False, True])
@pytest.mark.parametrize("label", list(OPTIONS))
def test_jacobian_matches_central_differences(
    make_measurement: MakeMeasurement, label: str, complex_data: bool, n_points: int
) -> None:
    m = make_measurement(
        noise=0.02, phase_noise_deg=1.0, complex_data=complex_data, seed=5,
        frequency_hz=np.geomspace(0.1, 10.0, n_points),
    )  # fmt: skip
    problem = Problem(m, mass=MASS, stiffness=K, options=OPTIONS[label])
    U = problem.clip(
        sobol_starts(problem, 8, seed=9) * 0.9 + 0.05 * (problem.lower + problem.upper)
    )
    r, J = problem.residuals_and_jacobian(U)
    np.testing.assert_allclose(r, problem.residuals(U), rtol=0, atol=1e-12)
    h = 1e-6
    for i in range(problem.n_free):
        up, dn = U.copy(), U.copy()
        up[:, i] += h
        dn[:, i] -= h
        fd = (problem.residuals(up) - problem.residuals(dn)) / (2 * h)
        # central differences are good to ~1e-9 of the column's size here
        scale = np.max(np.abs(fd)) + 1e-12
        assert np.max(np.abs(J[:, :, i] - fd)) / scale < 1e-6, problem.free[i]


@pytest.mark.parametrize("complex_data", [False, True])
@pytest.mark.parametrize("label", list(OPTIONS))
def test_gradient_along_one_coordinate_is_that_of_the_sum_of_squares(
    make_measurement: MakeMeasurement, label: str, complex_data: bool
) -> None:
    m = make_measurement(noise=0.02, phase_noise_deg=1.0, complex_data=complex_data, seed=5)
    problem = Problem(m, mass=MASS, stiffness=K, options=OPTIONS[label])
    U = problem.clip(
        sobol_starts(problem, 8, seed=9) * 0.9 + 0.05 * (problem.lower + problem.upper)
    )
    coordinate = np.arange(U.shape[0]) % problem.n_free
    r, J = problem.residuals_and_jacobian(U)
    every = 2.0 * np.einsum("km,kmd->kd", r, J)
    expected = every[np.arange(U.shape[0]), coordinate]
    np.testing.assert_allclose(problem.gradient_along(U, coordinate), expected, rtol=1e-12,
                               atol=1e-12 * np.max(np.abs(every)))  # fmt: skip
    with pytest.raises(ValueError, match="one coordinate of"):
        problem.gradient_along(U, np.full(U.shape[0], problem.n_free))
    with pytest.raises(ValueError, match="one coordinate of"):
        problem.gradient_along(U, coordinate[:-1])


def test_coarse_problem_keeps_the_band_ends_and_the_same_residuals(
    make_measurement: MakeMeasurement,
) -> None:
    m = make_measurement(noise=0.01, phase_noise_deg=0.5, seed=2)
    full = Problem(m, mass=MASS, stiffness=K, options=FitOptions(priors={"xi1": (0.2, 0.05)}))
    rough = full.coarse(50)
    n = rough.n_points
    assert n <= 50 and rough.n_residuals == 2 * n + 1
    keep = np.searchsorted(full.frequency_hz, rough.frequency_hz)
    assert keep[0] == 0 and keep[-1] == full.n_points - 1
    U = sobol_starts(full, 8, seed=1)
    r_full, r_rough = full.residuals(U), rough.residuals(U)
    np.testing.assert_allclose(r_rough[:, :n], r_full[:, keep], atol=1e-12)
    np.testing.assert_allclose(r_rough[:, n : 2 * n], r_full[:, full.n_points + keep], atol=1e-12)
    np.testing.assert_allclose(r_rough[:, -1], r_full[:, -1], atol=1e-12)
    # a problem already small enough is its own coarse version
    assert rough.coarse(50) is rough

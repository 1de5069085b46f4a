"""The band of one suspension's curve: the delta method against sampling, and its inputs."""

from __future__ import annotations

import numpy as np
import pytest

from fitting.curve_band import log_covariance, parameter_band
from model import DIMENSIONLESS_NAMES, ParameterError, SuspensionParameters, transmissibility

F = np.geomspace(0.1, 10.0, 30)
NOMINAL = SuspensionParameters(0.6, 0.1, 4.0, 0.2, 0.3, mass=9600.0, stiffness=1.2e6)


def _sampled_sd(params: SuspensionParameters, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent check: the spread of curves of log-parameters drawn from N(theta, C)."""
    theta = np.log([getattr(params, n) for n in DIMENSIONLESS_NAMES])
    draws = np.random.default_rng(2).multivariate_normal(theta, cov, 4000)
    base = transmissibility(params, F)
    logs = np.array(
        [np.log(transmissibility(SuspensionParameters(*np.exp(d), mass=9600.0, stiffness=1.2e6),
                                 F) / base) for d in draws]
    )  # fmt: skip
    return logs.real.std(0), logs.imag.std(0)


def test_the_band_of_a_fits_uncertainty_is_the_spread_of_sampled_curves() -> None:
    stderr = {"alpha": 0.03, "beta1": 0.004, "beta2": 0.1, "xi1": 0.01, "xi2": 0.012}
    names = list(DIMENSIONLESS_NAMES)
    a = np.random.default_rng(1).normal(size=(5, 5))
    s = a @ a.T
    corr = s / np.sqrt(np.outer(np.diag(s), np.diag(s)))
    cov = log_covariance(NOMINAL.dimensionless(), stderr, names, corr.tolist(), order=names)
    sd_mod, sd_arg = parameter_band(NOMINAL, cov, frequency_hz=F)
    mod, arg = _sampled_sd(NOMINAL, cov)
    np.testing.assert_allclose(mod, sd_mod, rtol=0.06)
    np.testing.assert_allclose(arg, sd_arg, rtol=0.06)


def test_a_fixed_parameter_is_exact_and_only_the_named_ones_spread_the_band() -> None:
    names = ["xi1"]
    cov = log_covariance(
        NOMINAL.dimensionless(), {"xi1": 0.02}, names, [[1.0]], order=DIMENSIONLESS_NAMES
    )
    assert cov[3, 3] == pytest.approx((0.02 / 0.2) ** 2) and np.count_nonzero(cov) == 1
    sd_mod, _ = parameter_band(NOMINAL, cov, frequency_hz=F)
    assert sd_mod[0] < 1e-3 < sd_mod.max()  # static end: xi1 does not move it


@pytest.mark.parametrize(
    ("stderr", "names", "matrix", "field"),
    [
        ({"alpha": float("inf")}, ["alpha"], [[1.0]], "stderr.alpha"),
        ({}, ["alpha"], [[1.0]], "stderr.alpha"),
        ({"alpha": 0.1}, ["alpha", "alpha"], [[1.0, 0.0], [0.0, 1.0]], "correlation.names"),
        (
            {"alpha": 0.1, "xi1": 0.1},
            ["alpha", "xi1"],
            [[1.0, 2.0], [2.0, 1.0]],
            "correlation.matrix",
        ),
        ({"alpha": 0.1}, ["alpha"], [[1.0, 0.0]], "correlation.matrix"),
    ],
)
def test_bad_uncertainty_names_the_field(
    stderr: dict[str, float], names: list[str], matrix: list[list[float]], field: str
) -> None:
    with pytest.raises(ParameterError) as info:
        log_covariance(NOMINAL.dimensionless(), stderr, names, matrix, order=DIMENSIONLESS_NAMES)
    assert info.value.field == field

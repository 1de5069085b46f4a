"""The band of the curve at a load: the delta method against sampling, and its inputs."""

from __future__ import annotations

import numpy as np
import pytest

from fitting.load_case_band import curve_band, log_covariance
from model import ParameterError, dynamic_stiffness, transmissibility
from model.load_constants import CONSTANT_NAMES, AirSpringConstants, parameters_at_load
from service.load_case_example import nominal_constants

F = np.geomspace(0.1, 10.0, 30)
LOAD = {"mass": 8000.0, "gauge_pressure_pa": 3.3e5}


def _covariance(seed: int, scale: float) -> np.ndarray:
    a = np.random.default_rng(seed).normal(size=(6, 6))
    return np.asarray(scale**2 * (a @ a.T) / 6.0)


@pytest.mark.parametrize("quantity", ["transmissibility", "dynamic_stiffness"])
def test_the_band_is_the_spread_of_sampled_curves(quantity: str) -> None:
    """Independent check: curves of log-constants drawn from N(theta, C), small C."""
    c = nominal_constants()
    cov = _covariance(1, 1e-3)
    sd_mod, sd_arg = curve_band(c, cov, frequency_hz=F, quantity=quantity, **LOAD)  # type: ignore[arg-type]
    curve = transmissibility if quantity == "transmissibility" else dynamic_stiffness
    theta = np.log([getattr(c, n) for n in CONSTANT_NAMES])
    draws = np.random.default_rng(2).multivariate_normal(theta, cov, 4000)
    base = curve(parameters_at_load(c, **LOAD), F)
    logs = np.array(
        [np.log(curve(parameters_at_load(AirSpringConstants(*np.exp(d)), **LOAD), F) / base)
         for d in draws]
    )  # fmt: skip
    np.testing.assert_allclose(logs.real.std(0), sd_mod, rtol=0.06)
    np.testing.assert_allclose(logs.imag.std(0), sd_arg, rtol=0.06)


def test_a_pressure_scaled_damping_band_is_the_spread_of_sampled_curves() -> None:
    c, cov = nominal_constants(), _covariance(4, 1e-3)
    mode = {"orifice_damping_n_s_per_m": "proportional_to_pressure"}
    sd_mod, sd_arg = curve_band(c, cov, frequency_hz=F, sharing=mode, **LOAD)
    theta = np.log([getattr(c, n) for n in CONSTANT_NAMES])
    draws = np.random.default_rng(5).multivariate_normal(theta, cov, 4000)

    def curve(constants: AirSpringConstants) -> np.ndarray:
        return transmissibility(parameters_at_load(constants, sharing=mode, **LOAD), F)

    base = curve(c)
    logs = np.array([np.log(curve(AirSpringConstants(*np.exp(d))) / base) for d in draws])
    np.testing.assert_allclose(logs.real.std(0), sd_mod, rtol=0.06)
    np.testing.assert_allclose(logs.imag.std(0), sd_arg, rtol=0.06)
    unscaled, _ = curve_band(c, cov, frequency_hz=F, **LOAD)
    assert not np.allclose(unscaled, sd_mod, rtol=1e-3)  # the scaling is carried


def test_no_uncertainty_gives_no_band_and_a_negative_area_slope_is_carried() -> None:
    c = AirSpringConstants(**{**nominal_constants().as_dict(), "area_slope_m": -0.05})
    sd_mod, sd_arg = curve_band(c, np.zeros((6, 6)), frequency_hz=F, **LOAD)
    assert np.all(sd_mod == 0) and np.all(sd_arg == 0)
    only_slope = np.zeros((6, 6))
    only_slope[2, 2] = 0.01
    sd_mod, _ = curve_band(c, only_slope, frequency_hz=F, **LOAD)
    assert np.all(np.isfinite(sd_mod)) and sd_mod.max() > 0


def test_the_covariance_is_rebuilt_from_stderr_and_correlation_in_any_row_order() -> None:
    cov = _covariance(3, 0.1)
    sd = np.sqrt(np.diag(cov))
    values = dict(zip(CONSTANT_NAMES, [2.0, 1.0, -0.3, 4e4, 5e6, 6e4], strict=True))
    stderr = {n: abs(values[n]) * sd[i] for i, n in enumerate(CONSTANT_NAMES)}
    order = [5, 0, 3, 1, 4, 2]
    corr = (cov / np.outer(sd, sd))[np.ix_(order, order)]
    names = [CONSTANT_NAMES[i] for i in order]
    np.testing.assert_allclose(log_covariance(values, stderr, names, corr.tolist()), cov)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"stderr": {"area_slope_m": None}}, "stderr.area_slope_m"),
        ({"names": [*list(CONSTANT_NAMES[:5]), "mass"]}, "correlation.names"),
        ({"matrix": [[1.0] * 6] * 5}, "correlation.matrix"),
        ({"matrix": [[1.0] * 6] * 5 + [[1.0] * 5]}, "correlation.matrix"),
        ({"matrix": (np.eye(6) * -1.0).tolist()}, "correlation.matrix"),
        ({"matrix": (np.eye(6) * 100.0).tolist()}, "correlation.matrix"),
        ({"values": {"area_slope_m": 0.0}}, "stderr.area_slope_m"),
    ],
)
def test_bad_uncertainty_names_its_field(change: dict, field: str) -> None:
    values = nominal_constants().as_dict() | change.pop("values", {})
    args = {"stderr": {n: 0.1 * abs(v) for n, v in values.items()},
            "names": list(CONSTANT_NAMES), "matrix": np.eye(6).tolist()}  # fmt: skip
    if "stderr" in change:
        args["stderr"] = {**args["stderr"], **change["stderr"]}
    else:
        args.update(change)
    with pytest.raises(ParameterError) as caught:
        log_covariance(values, args["stderr"], args["names"], args["matrix"])
    assert caught.value.field == field

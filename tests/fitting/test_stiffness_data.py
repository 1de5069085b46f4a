"""A measured dynamic stiffness: read in each form, fitted through H, with what it cannot tell."""

from __future__ import annotations

import numpy as np
import pytest

from fitting import Measurement, identify, read_measurement
from fitting.load_cases import LoadCase, identify_load_cases
from fitting.stiffness_data import as_transmissibility
from model import MeasurementError, SuspensionParameters, dynamic_stiffness, transmissibility
from model.load_constants import CONSTANT_NAMES, constants_from_parameters, parameters_at_load
from model.twins import twin

F = np.geomspace(0.1, 10.0, 200)
NOMINAL = SuspensionParameters()
K = dynamic_stiffness(NOMINAL, F)


def _noisy(seed: int, params: SuspensionParameters = NOMINAL) -> np.ndarray:
    rng = np.random.default_rng(seed)
    k = dynamic_stiffness(params, F)
    return np.asarray(k * np.exp(rng.normal(0, 0.01, F.size) + 1j * rng.normal(0, 0.01, F.size)))


def test_every_form_gives_the_same_stiffness_and_its_transmissibility() -> None:
    delta = np.degrees(np.angle(K))
    forms = [
        {"dynamic_stiffness_n_per_m": np.abs(K), "loss_angle_deg": delta},
        {"storage_stiffness_n_per_m": K.real, "loss_angle_deg": delta},
        {"real": K.real, "imag": K.imag},
    ]
    for form in forms:
        m = Measurement.from_stiffness(F, **form)
        assert m.quantity == "dynamic_stiffness"
        np.testing.assert_allclose(m.complex_values, K, rtol=1e-12)
        h = as_transmissibility(m, NOMINAL.mass)
        np.testing.assert_allclose(h.complex_values, transmissibility(NOMINAL, F), rtol=1e-12)
        assert h.quantity == "transmissibility" and "H = K / (K - m omega^2)" in h.notes[-1]


def test_a_stiffness_without_its_loss_angle_or_beyond_90_deg_is_refused() -> None:
    with pytest.raises(MeasurementError, match="needs its loss angle"):
        Measurement.from_stiffness(F, dynamic_stiffness_n_per_m=np.abs(K))
    with pytest.raises(MeasurementError, match=r"within \+-90 deg, got 91 at index 3"):
        Measurement.from_stiffness(
            F, dynamic_stiffness_n_per_m=np.abs(K), loss_angle_deg=np.where(F[3] == F, 91.0, 1.0)
        )
    with pytest.raises(MeasurementError, match="give exactly one of"):
        Measurement.from_stiffness(F, dynamic_stiffness_n_per_m=np.abs(K), real=K.real,
                                   imag=K.imag)  # fmt: skip


def test_a_csv_of_stiffness_and_loss_angle_is_read_in_its_units() -> None:
    rows = ["Frequency [Hz],Dynamic stiffness [kN/m],Loss angle [deg]"]
    rows += [
        f"{f:.17g},{abs(k) / 1e3:.17g},{np.degrees(np.angle(k)):.17g}"
        for f, k in zip(F, K, strict=True)
    ]
    m = read_measurement("\n".join(rows) + "\n")
    assert m.quantity == "dynamic_stiffness"
    np.testing.assert_allclose(m.complex_values, K, rtol=1e-12)
    bad = "f [Hz],K' [N/m],loss angle\n" + "".join(f"{f},1,1\n" for f in F[:20])
    with pytest.raises(MeasurementError, match="loss angle without a unit"):
        read_measurement(bad)


def test_identify_fits_a_noisy_stiffness_and_holds_the_truth_or_its_twin() -> None:
    k = _noisy(1)
    m = Measurement.from_stiffness(F, real=k.real, imag=k.imag)
    r = identify(m, mass=NOMINAL.mass, stiffness=NOMINAL.stiffness)
    assert r.statistics["noise_estimated"]
    assert r.statistics["noise_sd"] == pytest.approx(0.01, rel=0.2)  # of ln|K|: relative weights
    assert len(r.alternatives) == 1  # the twin stays: the same K to 6e-16
    truth = NOMINAL.dimensionless()
    held = [all(s[n].ci95[0] <= truth[n] <= s[n].ci95[1] for n in truth)  # type: ignore[operator]
            for s in (r.parameters, r.alternatives[0].parameters)]  # fmt: skip
    assert any(held)
    with_sigma = Measurement.from_stiffness(F, real=k.real, imag=k.imag, sigma=0.01)
    weighted = identify(with_sigma, mass=NOMINAL.mass, stiffness=NOMINAL.stiffness,
                        intervals="wald")  # fmt: skip
    assert weighted.statistics["chi2_reduced"] == pytest.approx(1.0, abs=0.25)
    assert weighted.diagnosis is None


def test_the_stiffness_cannot_tell_k_from_the_five_nor_the_twin() -> None:
    names = ("alpha", "beta1", "beta2", "xi1", "xi2", "stiffness")

    def logs(p: SuspensionParameters) -> np.ndarray:
        v = dynamic_stiffness(p, F)
        return np.concatenate([np.log(np.abs(v)), np.unwrap(np.angle(v))])

    columns = []
    for n in names:
        step = {**NOMINAL.as_dict(), n: getattr(NOMINAL, n) * np.exp(1e-6)}
        back = {**NOMINAL.as_dict(), n: getattr(NOMINAL, n) * np.exp(-1e-6)}
        columns.append(
            (logs(SuspensionParameters(**step)) - logs(SuspensionParameters(**back))) / 2e-6
        )
    s = np.linalg.svd(np.array(columns).T, compute_uv=False)
    assert s[-1] / s[0] < 1e-8 < s[-2] / s[0]  # rank 5 of 6, as for H with the mass known
    other = twin(NOMINAL)
    assert other is not None
    np.testing.assert_allclose(dynamic_stiffness(other, F), K, rtol=1e-13)


def test_load_cases_take_dynamic_stiffness_cases() -> None:
    truth = constants_from_parameters(SuspensionParameters(), gauge_pressure_pa=4e5)
    cases = []
    for mass, pressure in ((9600.0, 4e5), (6000.0, 2.5e5)):
        k = dynamic_stiffness(parameters_at_load(truth, mass=mass, gauge_pressure_pa=pressure), F)
        cases.append(LoadCase(Measurement.from_stiffness(F, real=k.real, imag=k.imag), mass,
                              pressure))  # fmt: skip
    result = identify_load_cases(cases, intervals="wald")
    for name in CONSTANT_NAMES:
        assert result.constants[name].value == pytest.approx(getattr(truth, name), rel=1e-6)


def test_real_and_imaginary_columns_are_a_stiffness_when_the_quantity_says_so() -> None:
    rows = ["f [Hz],Re,Im"] + [
        f"{f:.17g},{k.real:.17g},{k.imag:.17g}" for f, k in zip(F, K, strict=True)
    ]
    text = "\n".join(rows) + "\n"
    m = read_measurement(text, quantity="dynamic_stiffness")
    assert m.quantity == "dynamic_stiffness"
    np.testing.assert_allclose(m.complex_values, K, rtol=1e-12)
    assert read_measurement(text).quantity == "transmissibility"
    stiffness_csv = "f [Hz],|K| [N/m],loss angle [deg]\n" + "".join(f"{f},1e6,5\n" for f in F)
    with pytest.raises(MeasurementError, match="quantity is transmissibility"):
        read_measurement(stiffness_csv, quantity="transmissibility")

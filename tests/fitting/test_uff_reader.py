"""UFF files as measurements: records chosen, units converted or refused, time pairs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from fitting import MeasurementError, OptionError, identify, read_measurement
from fitting.spectral import SpectralOptions
from fitting.uff_reader import UffSelection, read_uff
from fitting.uff_writer import write_uff
from model import SuspensionParameters, transmissibility
from model.time_response import body_response
from tests.fitting.uff_files import as_transmissibility, pyuff_record, write_pyuff

F = np.geomspace(0.1, 10.0, 200)
NOMINAL = SuspensionParameters()
H = transmissibility(NOMINAL, F)


def _file(tmp_path: Path, *records: dict, name: str = "f.uff") -> bytes:
    return as_transmissibility(write_pyuff(tmp_path / name, *records))


def test_a_transmissibility_with_its_coherence(tmp_path: Path) -> None:
    coherence = np.full(F.size, 0.98)
    raw = _file(
        tmp_path,
        pyuff_record(H, F),
        pyuff_record(coherence, F, func_type=6, units=("NONE", "NONE"), specific=(0, 0)),
    )
    m = read_measurement(raw, averages=40)
    np.testing.assert_allclose(m.complex_values, H, rtol=1e-9)
    np.testing.assert_allclose(m.coherence, coherence)
    np.testing.assert_allclose(m.averages, 40)
    assert m.notes[0].startswith("UFF record 0 (transmissibility, response 2:+Z, reference 1:+Z)")
    path = tmp_path / "f.uff"
    path.write_bytes(raw)
    assert read_measurement(path).sha256 == m.sha256  # a path reads the same


def test_several_ratios_are_refused_with_the_records_listed_and_picked(tmp_path: Path) -> None:
    raw = _file(tmp_path, pyuff_record(H, F), pyuff_record(H * 2, F, rsp=(3, 3), name="rear"))
    with pytest.raises(MeasurementError) as err:
        read_uff(raw)
    said = str(err.value)
    assert "2 ratio records" in said and "record 1: type 5 (transmissibility)" in said
    assert "response 3:+Z, reference 1:+Z, 200 points, 'rear'" in said
    np.testing.assert_allclose(read_uff(raw, UffSelection(record=1)).magnitude, np.abs(H) * 2)
    picked = read_uff(raw, UffSelection(response="3:+z", reference="1"))
    np.testing.assert_allclose(picked.magnitude, np.abs(H) * 2)
    with pytest.raises(OptionError, match="record: the file has 2 records"):
        read_uff(raw, UffSelection(record=2))
    with pytest.raises(MeasurementError, match="matches the selection"):
        read_uff(raw, UffSelection(response="9"))
    with pytest.raises(OptionError, match="response: give NODE or NODE:DIR"):
        UffSelection(response="body")


def test_units_are_converted_or_refused_naming_the_record(tmp_path: Path) -> None:
    mm_over_m = _file(tmp_path, pyuff_record(H * 1000, F, units=("mm", "m")), name="a.uff")
    m = read_uff(mm_over_m)
    np.testing.assert_allclose(m.magnitude, np.abs(H), rtol=1e-9)
    assert any("scaled by 0.001" in n for n in m.notes)
    g_over = _file(tmp_path, pyuff_record(H, F, units=("g", "m/s^2"), specific=(12, 12)),
                   name="b.uff")  # fmt: skip
    np.testing.assert_allclose(read_uff(g_over).magnitude, np.abs(H) * 9.80665, rtol=1e-9)
    for units, specific, said in [
        (("m/s^2", "m"), (12, 8), "record 0: the ratio is acceleration over displacement"),
        (("N", "m"), (13, 8), "record 0: a ratio with a force"),
        (("furlong", "m"), (8, 8), "record 0: the ordinate unit 'furlong' is not known"),
    ]:
        raw = _file(tmp_path, pyuff_record(H, F, units=units, specific=specific), name="c.uff")
        (tmp_path / "c.uff").unlink()
        with pytest.raises(MeasurementError, match=said):
            read_uff(raw)


def test_the_abscissa_must_be_a_frequency(tmp_path: Path) -> None:
    omega = _file(tmp_path, pyuff_record(H, 2 * math.pi * F, abscissa=(18, "rad/s")), name="a")
    np.testing.assert_allclose(read_uff(omega).frequency_hz, F, rtol=1e-5)
    seconds = _file(tmp_path, pyuff_record(H, F, abscissa=(17, "s")), name="b")
    with pytest.raises(MeasurementError, match="record 0: the abscissa is not a frequency"):
        read_uff(seconds)


def _time_pair(
    tmp_path: Path, names: tuple[str, str] = ("bogie", "body"), unit: str = "s"
) -> bytes:
    rate, n = 50.0, 15_000
    rng = np.random.default_rng(3)
    fine = signal.sosfilt(signal.butter(8, 12.0, fs=3200.0, output="sos"),
                          rng.standard_normal(n * 64)) * 1e-2  # fmt: skip
    bogie, body = fine[::64], body_response(NOMINAL, fine, 3200.0)[::64]
    t = np.arange(n) / rate * (1000.0 if unit == "ms" else 1.0)
    records = [
        pyuff_record(1000 * bogie, t, func_type=1, rsp=(1, 3), ref=(0, 0), units=("mm", "NONE"),
                     specific=(8, 0), abscissa=(17, unit), even=True, name=names[0]),
        pyuff_record(body, t, func_type=1, rsp=(2, 3), ref=(0, 0), units=("m", "NONE"),
                     specific=(8, 0), abscissa=(17, unit), even=True, name=names[1]),
    ]  # fmt: skip
    return write_pyuff(tmp_path / f"{names[0]}{unit}.uff", *records)


def test_a_pair_of_time_responses_gives_the_transmissibility(tmp_path: Path) -> None:
    raw = _time_pair(tmp_path)
    m = read_measurement(raw, spectral=SpectralOptions(segment_s=40.96))
    assert m.notes[0].startswith("time responses of displacement: bogie UFF record 0, body")
    h = transmissibility(NOMINAL, m.frequency_hz)
    band = m.frequency_hz < 5
    z = np.abs(np.log(m.magnitude[band] / np.abs(h[band]))) / m.sigma_log_magnitude[band]
    assert np.mean(z < 1.96) > 0.85  # within the stated errors (mm converted to m)
    unnamed = _time_pair(tmp_path, ("ch1", "ch2"))
    with pytest.raises(MeasurementError, match="cannot tell the bogie's and the body's"):
        read_uff(unnamed)
    picked = read_uff(unnamed, UffSelection(response="2:+Z", reference="1:+Z"))
    np.testing.assert_allclose(picked.magnitude, read_uff(raw).magnitude, rtol=1e-9)
    with pytest.raises(OptionError, match="reference: give both"):
        read_uff(unnamed, UffSelection(response="2"))


def test_options_for_other_formats_are_refused(tmp_path: Path) -> None:
    raw = write_uff(F, H)
    with pytest.raises(OptionError, match="columns: is for CSV"):
        read_measurement(raw, columns={"magnitude": "m"})
    with pytest.raises(OptionError, match="segment_s: is for time responses"):
        read_measurement(raw, spectral=SpectralOptions(segment_s=10.0))
    csv = b"frequency [Hz],magnitude\n" + b"".join(b"%g,1\n" % f for f in F[:20])
    with pytest.raises(OptionError, match="record: is for UFF files"):
        read_measurement(csv, uff=UffSelection(record=0))


def test_an_identification_from_uff_is_that_of_the_same_data_as_csv(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    noisy = H * np.exp(rng.normal(0, 0.01, F.size) + 1j * rng.normal(0, 0.0087, F.size))
    from_uff = identify(read_measurement(write_uff(F, noisy)), mass=9600, stiffness=1.2e6,
                        intervals="wald")  # fmt: skip
    arrays = read_measurement({"frequency_hz": F.tolist(), "real": noisy.real.tolist(),
                               "imag": noisy.imag.tolist()})  # fmt: skip
    plain = identify(arrays, mass=9600, stiffness=1.2e6, intervals="wald")
    assert from_uff.values() == pytest.approx(plain.values(), rel=1e-4)


def test_a_coherence_of_another_response_is_not_attached(tmp_path: Path) -> None:
    coherence = pyuff_record(np.full(F.size, 0.9), F, func_type=6, rsp=(4, 3),
                             units=("NONE", "NONE"), specific=(0, 0))  # fmt: skip
    m = read_uff(_file(tmp_path, pyuff_record(H, F), coherence))
    assert m.coherence is None


def test_the_dc_line_of_an_analyser_is_left_out(tmp_path: Path) -> None:
    f = np.linspace(0.0, 10.0, 101)
    h = np.concatenate([[1.0 + 0j], transmissibility(NOMINAL, f[1:])])
    m = read_uff(_file(tmp_path, pyuff_record(h, f, even=True)))
    assert m.n_points == 100 and m.frequency_hz[0] == pytest.approx(0.1)
    assert "record 0: the 0 Hz line was left out" in m.notes


def test_time_responses_in_ms_are_read_in_seconds(tmp_path: Path) -> None:
    seconds = read_uff(_time_pair(tmp_path))
    ms = read_uff(_time_pair(tmp_path, unit="ms"))
    np.testing.assert_allclose(ms.frequency_hz, seconds.frequency_hz, rtol=1e-9)
    np.testing.assert_allclose(ms.magnitude, seconds.magnitude, rtol=1e-9)

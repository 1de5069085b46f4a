"""UFF 58 on the command line: predict, fit and frf write it; fit and frf read it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyuff
from typer.testing import CliRunner

from fitting import read_measurement
from fitting.uff_writer import write_uff
from model import SuspensionParameters, transmissibility
from service.cli import app
from tests.service.server import Server
from tests.service.test_cli import assert_error

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "measurement.csv"
FIT = ("--mass", "9600", "--stiffness", "1.2e6", "--intervals", "wald", "--max-starts", "32")
runner = CliRunner()


def test_predict_writes_uff_that_pyuff_reads(tmp_path: Path) -> None:
    out = tmp_path / "h.uff"
    done = runner.invoke(app, ["predict", "--alpha", "0.8", "--points", "30", "-o", str(out)])
    assert done.exit_code == 0, done.stderr
    assert done.stdout == "" and done.stderr == f"wrote {out}\n"
    record = pyuff.UFF(str(out)).read_sets(0)
    assert record["func_type"] == 5
    truth = transmissibility(SuspensionParameters(alpha=0.8), record["x"])
    np.testing.assert_allclose(record["data"], truth, rtol=1e-6)
    bad = runner.invoke(app, ["predict", "-o", str(tmp_path / "h.csv")])
    assert bad.exit_code == 2 and "must end in .uff" in bad.stderr


def test_fit_reads_uff_and_writes_its_model(tmp_path: Path) -> None:
    m = read_measurement(EXAMPLE)
    data = tmp_path / "m.uff"
    data.write_bytes(write_uff(m.frequency_hz, m.complex_values))
    model = tmp_path / "model.uff"
    done = runner.invoke(app, ["fit", str(data), *FIT, "--json", "-o", str(model)])
    assert done.exit_code == 0, done.stderr
    from_csv = runner.invoke(app, ["fit", str(EXAMPLE), *FIT, "--json"])
    got, want = json.loads(done.stdout), json.loads(from_csv.stdout)
    for name, estimate in want["parameters"].items():
        assert np.isclose(got["parameters"][name]["value"], estimate["value"], rtol=1e-5)
    fitted = read_measurement(model)
    assert fitted.n_points == m.n_points
    wrong = runner.invoke(app, ["fit", str(data), *FIT, "--record", "3"])
    assert_error(wrong, 1, "record: the file has 1 records")


def test_frf_writes_uff_with_its_coherence_and_fit_reads_it(tmp_path: Path) -> None:
    records = tmp_path / "records.csv"
    made = runner.invoke(app, ["example", "--records", str(records)])
    assert made.exit_code == 0, made.stderr
    estimate = tmp_path / "estimate.uff"
    done = runner.invoke(app, ["frf", str(records), "-o", str(estimate)])
    assert done.exit_code == 0, done.stderr
    back = read_measurement(estimate)
    direct = read_measurement(records)
    np.testing.assert_allclose(back.magnitude, direct.magnitude, rtol=1e-9)
    np.testing.assert_allclose(back.coherence, direct.coherence, rtol=1e-9)
    fitted = runner.invoke(app, ["fit", str(estimate), *FIT])
    assert fitted.exit_code == 0, fitted.stderr


def test_fit_url_sends_the_uff_file_and_its_selection(server: Server, tmp_path: Path) -> None:
    m = read_measurement(EXAMPLE)
    data = tmp_path / "two.uff"
    data.write_bytes(
        write_uff(m.frequency_hz, m.complex_values) + write_uff([1.0, 2, 3], [1, 1, 1])
    )
    url = ("--url", server.url, "--api-key", server.key)
    ambiguous = runner.invoke(app, ["fit", str(data), *FIT, *url])
    assert_error(ambiguous, 1, "2 ratio records")
    model = tmp_path / "model.uff"
    done = runner.invoke(app, ["fit", str(data), *FIT, *url, "--record", "0", "-o", str(model)])
    assert done.exit_code == 0, done.stderr
    assert read_measurement(model).n_points == m.n_points


def test_uff_of_what_is_no_transmissibility_is_one_error_line(tmp_path: Path) -> None:
    out = tmp_path / "k.uff"
    done = runner.invoke(app, ["predict", "--quantity", "dynamic_stiffness", "-o", str(out)])
    assert_error(done, 1, "--output: UFF 58 is written of a transmissibility")
    ratio = tmp_path / "h.uff"
    ratio.write_bytes(write_uff([1.0, 2.0, 3.0], [1, 1, 1], coherence=[0.9, 0.9, 0.9]))
    assert_error(runner.invoke(app, ["frf", str(ratio)]), 1, "FILE holds no time responses")


def test_fit_reads_re_and_im_as_a_stiffness_with_quantity(tmp_path: Path) -> None:
    from model import dynamic_stiffness

    f = np.geomspace(0.1, 10.0, 120)
    k = dynamic_stiffness(SuspensionParameters(), f)
    path = tmp_path / "k.csv"
    rows = [f"{a!r},{b.real!r},{b.imag!r}" for a, b in zip(f.tolist(), k.tolist(), strict=True)]
    path.write_text("\n".join(["f [Hz],Re,Im", *rows]) + "\n")
    done = runner.invoke(app, ["fit", str(path), *FIT, "--json", "--quantity", "dynamic_stiffness"])
    assert done.exit_code == 0, done.stderr
    out = json.loads(done.stdout)
    assert any(n.startswith("dynamic stiffness converted") for n in out["notes"])

"""``airspring fit``: the table, the JSON, every option, stdin, plots, errors and --url."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from fitting import FitOptions, identify, read_measurement
from model import SuspensionParameters, transmissibility
from service import cli
from service.cli import app
from tests.service.server import Server, free_port
from tests.service.test_cli import assert_error

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = str(ROOT / "examples" / "measurement.csv")
BASE = ("fit", EXAMPLE, "--mass", "9600", "--stiffness", "1.2e6")
QUICK = ("--intervals", "wald", "--max-starts", "32")
TWIN_WARNING = "2 parameter sets fit the data equally well"
runner = CliRunner()


def run(*args: str, **kwargs: Any) -> Any:
    return runner.invoke(app, list(args), **kwargs)


def test_table_by_default() -> None:
    result = run(*BASE)
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""  # no spinner: standard error is not a terminal here
    out = result.stdout
    assert out.startswith("identified 5 parameters from 200 points; 1 alternative(s)")
    assert "solution 1 (reported)" in out and "solution 2: twin of the reported solution" in out
    header = next(line for line in out.splitlines() if "95% interval" in line)
    assert header.split() == ["parameter", "value", "stderr", "95%", "interval", "identifiable"]
    alpha = next(line for line in out.splitlines() if line.strip().startswith("alpha"))
    value, stderr, low, high, flag = alpha.split()[1:]
    assert float(value) == pytest.approx(0.6, rel=0.2) and float(stderr) > 0
    assert float(low.strip("[,")) < float(value) < float(high.strip("]")) and flag == "yes"
    for section in ("statistics", "derived (solution 1)", "warnings", "converged: yes"):
        assert section in out
    assert "equivalent_stiffness" in out and "N/m" in out and "RMS residual" in out
    assert f"  - {TWIN_WARNING}" in out
    assert "alpha and beta1 are strongly correlated" in out


def test_json_is_the_fit_result() -> None:
    result = run(*BASE, *QUICK, "--json")
    assert result.exit_code == 0
    out = json.loads(result.stdout)
    local = identify(
        read_measurement(EXAMPLE), mass=9600, stiffness=1.2e6, intervals="wald", max_starts=32
    ).to_dict()
    assert out.keys() == local.keys()
    for name, p in local["parameters"].items():
        assert out["parameters"][name]["value"] == pytest.approx(p["value"], rel=1e-9)
        assert out["parameters"][name]["ci95"] == pytest.approx(p["ci95"], rel=1e-9)
    assert out["warnings"] == local["warnings"]


def test_standard_input() -> None:
    data = Path(EXAMPLE).read_bytes()
    result = run("fit", "-", "--mass", "9600", "--stiffness", "1.2e6", *QUICK, "--json",
                 input=data)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["provenance"]["input_sha256"] == read_measurement(data).sha256


def test_every_option_reaches_the_fit() -> None:
    result = run(
        *BASE, "--json", "--fix", "beta2=4", "--bounds", "alpha=0.1:2", "--bounds", "xi1=0.01:1",
        "--prior", "xi2=0.3:0.1", "--band", "0.2:8", "--no-weighting", "--robust",
        "--intervals", "wald", "--max-starts", "16", "--time-budget", "5", "--seed", "3",
        "--no-diagnose",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    used = json.loads(result.stdout)["provenance"]["options"]
    assert used == {
        "fixed": {"beta2": 4.0},
        "bounds": {"alpha": [0.1, 2.0], "xi1": [0.01, 1.0]},
        "priors": {"xi2": [0.3, 0.1]},
        "band_hz": [0.2, 8.0],
        "weighting": False,
        "robust": True,
        "estimate_stiffness": False,
        "intervals": "wald",
        "max_starts": 16,
        "max_nfev": FitOptions().max_nfev,
        "time_budget_s": 5.0,
        "seed": 3,
        "diagnose": False,
    }


def test_open_band_and_estimated_stiffness_with_a_prior() -> None:
    result = run(*BASE, *QUICK, "--json", "--band", "0.3:", "--estimate-stiffness",
                 "--prior", "stiffness=1.2e6:1e5")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["provenance"]["options"]["band_hz"] == [0.3, None]
    assert "stiffness" in out["parameters"]


def test_columns_and_averages(tmp_path: Path) -> None:
    f = np.geomspace(0.2, 5.0, 30)
    gain = np.abs(1 / (1 - (f / 1.2) ** 2 + 0.3j))
    rows = "".join(f"{a:.6g}\t{b:.6g}\t0.99\n" for a, b in zip(f, gain, strict=True))
    path = tmp_path / "rig.txt"
    path.write_text("freq\tgain\tcoh\n" + rows)
    result = run("fit", str(path), "--mass", "9600", "--stiffness", "1.2e6", *QUICK, "--json",
                 "--columns", "frequency_hz=freq", "--columns", "magnitude=gain",
                 "--columns", "coherence=coh", "--averages", "20")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["statistics"]["noise_estimated"] is False and out["notes"] == []


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_plot(tmp_path: Path, suffix: str) -> None:
    target = tmp_path / f"fit{suffix}"
    result = run(*BASE, *QUICK, "--plot", str(target))
    assert result.exit_code == 0
    assert result.stderr == f"wrote {target}\n"
    data = target.read_bytes()
    if suffix == ".png":
        assert data.startswith(b"\x89PNG\r\n\x1a\n")
    else:
        assert ET.fromstring(data).tag == "{http://www.w3.org/2000/svg}svg"


def test_data_and_fit_errors_are_one_line_and_exit_1(tmp_path: Path) -> None:
    assert_error(run("fit", str(tmp_path / "nope.csv"), "--mass", "1", "--stiffness", "1"), 1,
                 "file not found")  # fmt: skip
    bad = tmp_path / "bad.csv"
    bad.write_text("f,mag\n" + "".join(f"{i},1.0\n" for i in range(1, 12)) + "12,x\n")
    assert_error(run("fit", str(bad), "--mass", "9600", "--stiffness", "1e6"), 1,
                 "row 13, column 'mag'")  # fmt: skip
    refused = run(*BASE, "--estimate-stiffness")
    assert_error(refused, 1, "stiffness cannot be estimated together with the other")
    assert_error(run(*BASE, "--fix", "alpha=-1"), 1, "alpha: must be positive")
    assert_error(run(*BASE, "--bounds", "alpha=-1:1"), 1, "bounds.alpha: must be positive")
    assert_error(run(*BASE, "--fix", "gamma=1"), 1, "fixed: 'gamma' is not a parameter")
    assert_error(run("fit", "-", "--mass", "9600", "--stiffness", "1e6", input=b""), 1, "empty")


@pytest.mark.parametrize(
    "args",
    [
        ("fit", EXAMPLE, "--stiffness", "1.2e6"),
        ("fit", EXAMPLE, "--mass", "9600"),
        ("fit", "--mass", "9600", "--stiffness", "1.2e6"),
        (*BASE, "--fix", "alpha"),
        (*BASE, "--fix", "alpha=big"),
        (*BASE, "--bounds", "alpha=1"),
        (*BASE, "--prior", "xi1=0.2"),
        (*BASE, "--band", "1-5"),
        (*BASE, "--band", "a:b"),
        (*BASE, "--columns", "frequency_hz"),
        (*BASE, "--intervals", "bootstrap"),
        (*BASE, "--max-starts", "0"),
        (*BASE, "--time-budget", "0"),
        (*BASE, "--averages", "0"),
        (*BASE, "--plot", "fit.pdf"),
        ("fit", EXAMPLE, "--mass", "heavy", "--stiffness", "1e6"),
    ],
)
def test_usage_errors_are_exit_2(args: tuple[str, ...]) -> None:
    result = run(*args)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr


def test_progress_is_shown_on_a_terminal_only(monkeypatch: pytest.MonkeyPatch) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    monkeypatch.setattr(cli.sys, "stderr", terminal)
    with cli._progress("identifying from x.csv ..."):
        pass
    assert "identifying from x.csv" in terminal.getvalue()
    plain = io.StringIO()
    monkeypatch.setattr(cli.sys, "stderr", plain)
    with cli._progress("identifying from x.csv ..."):
        pass
    assert plain.getvalue() == ""


# --- --url -----------------------------------------------------------------------------


def test_url_prints_what_local_prints(server: Server) -> None:
    local = run(*BASE)
    remote = run(*BASE, "--url", server.url, "--api-key", server.key)
    assert remote.exit_code == 0, remote.stderr

    def without_time(text: str) -> list[str]:
        return [line for line in text.splitlines() if not line.startswith("converged:")]

    assert without_time(remote.stdout) == without_time(local.stdout)


def test_url_json_options_and_plot(server: Server, tmp_path: Path) -> None:
    target = tmp_path / "remote.png"
    args = (*BASE, *QUICK, "--json", "--fix", "beta2=4", "--bounds", "alpha=0.1:2",
            "--prior", "xi2=0.3:0.1", "--band", "0.2:", "--seed", "5",
            "--plot", str(target))  # fmt: skip
    result = run(*args, "--url", server.url + "/", env={"AIRSPRING_API_KEY": server.key})
    assert result.exit_code == 0, result.stderr
    used = json.loads(result.stdout)["provenance"]["options"]
    assert used["fixed"] == {"beta2": 4.0} and used["bounds"] == {"alpha": [0.1, 2.0]}
    assert used["priors"] == {"xi2": [0.3, 0.1]} and used["band_hz"] == [0.2, None]
    assert (used["intervals"], used["max_starts"], used["seed"]) == ("wald", 32, 5)
    assert target.read_bytes().startswith(b"\x89PNG")


def test_url_standard_input_and_columns(server: Server) -> None:
    text = Path(EXAMPLE).read_text().replace("Magnitude [-]", "gain")
    result = run("fit", "-", "--mass", "9600", "--stiffness", "1.2e6", *QUICK, "--json",
                 "--columns", "frequency_hz=Frequency (Hz)", "--columns", "magnitude=gain",
                 "--url", server.url, "--api-key", server.key, input=text)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["residuals"]["phase_rad"] is None


def test_url_error_answers_are_exit_1(server: Server, tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("f,mag\n0.5,1\n0.6,-1\n")
    args = ("fit", str(bad), "--mass", "9600", "--stiffness", "1e6", "--url", server.url)
    result = run(*args, "--api-key", server.key)
    assert_error(result, 1, "the service answered 422 (Invalid measurement: row 3, column 'mag'")
    assert_error(run(*BASE, "--url", server.url), 1, "the service answered 401")
    refused = run(*BASE, "--estimate-stiffness", "--url", server.url, "--api-key", server.key)
    assert_error(refused, 1, "the service answered 422 (Not identifiable: stiffness cannot")


def test_url_nobody_listening_is_exit_1() -> None:
    result = run(*BASE, "--url", f"http://127.0.0.1:{free_port()}")
    assert_error(result, 1, "no answer from the service")


def test_url_missing_file_is_exit_1(tmp_path: Path) -> None:
    result = run("fit", str(tmp_path / "no.csv"), "--mass", "1", "--stiffness", "1",
                 "--url", f"http://127.0.0.1:{free_port()}")  # fmt: skip
    assert_error(result, 1, "cannot read")


def test_table_shows_the_interval_within_the_other_bounds() -> None:
    result = run(*BASE, "--bounds", "alpha=0.5:20")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    row = next(i for i, line in enumerate(lines) if line.strip().startswith("xi1"))
    assert lines[row].split()[3] == "[-,"  # the lower end is left open in ci95
    assert lines[row + 1].strip().startswith("within the bounds of the others: [")
    assert "the lower end of xi1's 95% interval" in result.stdout


def test_table_carries_each_alternatives_own_warnings(tmp_path: Path) -> None:
    # soft truth, magnitude only: the twin has open intervals of its own
    f = np.geomspace(0.1, 10.0, 200)
    soft = SuspensionParameters(alpha=0.3, beta1=0.05, beta2=8.0, xi1=0.1, xi2=0.15)
    mag = np.abs(transmissibility(soft, f)) * np.exp(
        np.random.default_rng(20_000).normal(0.0, 0.01, f.size)
    )
    path = tmp_path / "soft.csv"
    path.write_text(
        "f [Hz],|H|\n"
        + "".join(f"{a!r},{b!r}\n" for a, b in zip(f.tolist(), mag.tolist(), strict=True))
    )
    base = ("fit", str(path), "--mass", "9600", "--stiffness", "1.2e6")
    table = run(*base)
    assert table.exit_code == 0, table.stderr
    block = table.stdout.split("solution 2:")[1].split("statistics")[0]
    assert "  - the orifice (reservoir) element has its corner frequency" in block

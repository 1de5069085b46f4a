"""The airspring command line, with Typer's CliRunner."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import uvicorn
from typer.testing import CliRunner

from model import SuspensionParameters, __version__, derived_figures, transmissibility
from service.cli import app
from tests.service.server import Server, free_port

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


def run(*args: str, env: dict[str, str] | None = None) -> Any:
    return runner.invoke(app, list(args), env=env)


def assert_error(result: Any, code: int, text: str) -> None:
    assert result.exit_code == code, (result.stdout, result.stderr)
    assert result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith(f"error: {text}") or text in result.stderr
    assert "Traceback" not in result.stderr


def test_version() -> None:
    result = run("--version")
    assert result.exit_code == 0
    assert result.stdout == f"airspring {__version__}\n"


def test_unknown_command_is_a_usage_error() -> None:
    assert run("fly").exit_code == 2


# --- predict ---------------------------------------------------------------------------


def test_predict_prints_json_by_default() -> None:
    result = run("predict", "--alpha", "1.0", "--points", "50")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    p = SuspensionParameters(alpha=1.0)
    assert out["parameters"] == p.dimensionless()
    f = np.geomspace(0.1, 10, 50)
    np.testing.assert_allclose(out["magnitude"], np.abs(transmissibility(p, f)), rtol=1e-12)
    assert out["derived"]["peak_transmissibility"] == pytest.approx(
        derived_figures(p).peak_transmissibility
    )


def test_predict_options_reach_the_request() -> None:
    result = run(
        "predict",
        *("--beta1", "0.2", "--beta2", "5", "--xi1", "0.3", "--xi2", "0.25"),
        *("--mass", "8000", "--stiffness", "1e6"),
        *("--start", "0", "--stop", "4", "--points", "5", "--spacing", "linear"),
    )
    out = json.loads(result.stdout)
    assert out["parameters"] == {"alpha": 0.6, "beta1": 0.2, "beta2": 5.0, "xi1": 0.3, "xi2": 0.25}
    assert (out["mass"], out["stiffness"]) == (8000.0, 1e6)
    assert out["frequency_hz"] == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_predict_dynamic_stiffness_csv() -> None:
    result = run("predict", "--quantity", "dynamic_stiffness", "--format", "csv", "--points", "4")
    assert result.exit_code == 0
    rows = [line for line in result.stdout.splitlines() if not line.startswith("#")]
    assert rows[0] == "frequency_hz,dynamic_stiffness_n_per_m,loss_angle_deg,real,imag"
    assert len(rows) == 5
    assert "# equivalent_stiffness = " in result.stdout


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_predict_plot_alone_writes_only_the_file(tmp_path: Path, suffix: str) -> None:
    target = tmp_path / f"bode{suffix}"
    result = run("predict", "--points", "30", "--plot", str(target))
    assert result.exit_code == 0
    assert result.stdout == ""
    data = target.read_bytes()
    if suffix == ".png":
        assert data.startswith(b"\x89PNG\r\n\x1a\n")
    else:
        assert ET.fromstring(data).tag == "{http://www.w3.org/2000/svg}svg"


def test_predict_plot_with_format_prints_too(tmp_path: Path) -> None:
    target = tmp_path / "bode.png"
    result = run("predict", "--points", "10", "--plot", str(target), "--format", "json")
    assert json.loads(result.stdout)["frequency_hz"]
    assert target.exists()


def test_predict_refused_parameter_is_exit_1() -> None:
    assert_error(run("predict", "--alpha", "-1"), 1, "parameters.alpha: must be positive")


def test_predict_beta1_too_negative_is_exit_1() -> None:
    assert_error(run("predict", "--beta1", "-0.9"), 1, "parameters.beta1")


@pytest.mark.parametrize(
    "args",
    [
        ("--start", "5", "--stop", "1"),
        ("--start", "0"),
        ("--points", "1"),
        ("--spacing", "cubic"),
        ("--format", "xml"),
        ("--plot", "out.pdf"),
        ("--alpha", "many"),
    ],
)
def test_predict_usage_errors_are_exit_2(args: tuple[str, ...]) -> None:
    result = run("predict", *args)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr


def test_inputs_too_extreme_for_floats_are_one_error_line_not_a_traceback() -> None:
    result = run("predict", "--stiffness", "1e-300", "--start", "1", "--stop", "1e300")
    assert_error(result, 1, "grid: magnitude is not finite for these inputs")


# --- sweep -----------------------------------------------------------------------------


def test_sweep_json() -> None:
    result = run("sweep", "alpha", "0.3", "1.0", "--steps", "3")
    assert result.exit_code == 0
    out = json.loads(result.stdout)
    assert out["values"] == pytest.approx([0.3, 0.65, 1.0])
    peaks = [c["peak_transmissibility"] for c in out["curves"]]
    assert peaks == sorted(peaks)


def test_sweep_stiffness_csv_with_a_base() -> None:
    result = run("sweep", "beta1", "0", "0.5", "--steps", "11", "--kind", "stiffness",
                 "--alpha", "1.0", "--format", "csv")  # fmt: skip
    assert result.exit_code == 0
    assert "# alpha = 1.0" in result.stdout
    rows = [line for line in result.stdout.splitlines() if not line.startswith("#")]
    assert rows[0].startswith("beta1,stiffness_ratio,")
    assert len(rows) == 12


@pytest.mark.parametrize("kind", ["stiffness", "transmissibility"])
def test_sweep_plot(tmp_path: Path, kind: str) -> None:
    target = tmp_path / f"{kind}.png"
    result = run("sweep", "beta2", "2", "8", "--steps", "2", "--kind", kind, "--plot", str(target))
    assert result.exit_code == 0
    assert target.read_bytes().startswith(b"\x89PNG")


def test_sweep_unphysical_value_is_exit_1() -> None:
    assert_error(run("sweep", "xi2", "0", "1"), 1, "start: xi2: must be positive")
    assert_error(run("sweep", "alpha", "--", "-1", "1"), 1, "start: alpha: must be positive")


@pytest.mark.parametrize(
    "args",
    [("mass", "1", "2"), ("alpha", "0.1"), ("alpha", "0.1", "1", "--steps", "201")],
)
def test_sweep_usage_errors_are_exit_2(args: tuple[str, ...]) -> None:
    assert run("sweep", *args).exit_code == 2


# --- --url -----------------------------------------------------------------------------


def _close(a: Any, b: Any) -> None:
    """JSON values equal up to the last bits of floats (two processes may round apart)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _close(a[key], b[key])
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _close(x, y)
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12)
    else:
        assert a == b


def test_predict_url_prints_what_local_prints(server: Server) -> None:
    args = ("predict", "--alpha", "0.8", "--points", "20")
    local = run(*args)
    remote = run(*args, "--url", server.url, "--api-key", server.key)
    assert remote.exit_code == 0, remote.stderr
    _close(json.loads(remote.stdout), json.loads(local.stdout))


def test_predict_url_csv_and_plot(server: Server, tmp_path: Path) -> None:
    target = tmp_path / "remote.svg"
    args = ("predict", "--points", "5", "--format", "csv", "--plot", str(target))
    result = run(*args, "--url", server.url + "/", env={"AIRSPRING_API_KEY": server.key})
    assert result.exit_code == 0, result.stderr
    assert result.stdout.splitlines()[0] == "# quantity = transmissibility"
    assert "frequency_hz,magnitude,magnitude_db,phase_deg" in result.stdout
    assert ET.fromstring(target.read_bytes()).tag == "{http://www.w3.org/2000/svg}svg"


def test_sweep_url(server: Server) -> None:
    args = ("sweep", "xi1", "0.1", "0.4", "--steps", "4", "--format", "csv")
    local = run(*args)
    remote = run(*args, "--url", server.url, "--api-key", server.key)
    assert remote.exit_code == 0
    assert remote.stdout.splitlines()[0] == local.stdout.splitlines()[0] == "# parameter = xi1"
    assert len(remote.stdout.splitlines()) == len(local.stdout.splitlines())


def test_url_without_a_key_is_exit_1(server: Server) -> None:
    result = run("predict", "--url", server.url)
    assert_error(result, 1, "the service answered 401")


def test_url_error_answer_is_exit_1(server: Server) -> None:
    result = run("predict", "--alpha", "-2", "--url", server.url, "--api-key", server.key)
    assert_error(result, 1, "the service answered 422")
    assert "parameters.alpha" in result.stderr


def test_url_nobody_listening_is_exit_1() -> None:
    result = run("predict", "--url", f"http://127.0.0.1:{free_port()}")
    assert_error(result, 1, "no answer from the service")


# --- serve -----------------------------------------------------------------------------


def test_serve_runs_uvicorn_with_the_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[Any, dict[str, Any]]] = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: calls.append((app, kw)))
    result = run("serve", "--host", "0.0.0.0", "--port", "8123", "--workers", "3")
    assert result.exit_code == 0, result.stderr
    ((served, options),) = calls
    assert options["host"] == "0.0.0.0" and options["port"] == 8123
    assert options["access_log"] is False
    assert served.state.settings.workers == 3


def test_serve_refuses_invalid_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: pytest.fail("must not start"))
    result = run("serve", env={"AIRSPRING_MAX_POINTS": "0"})
    assert_error(result, 2, "max_points")


def test_serve_usage_errors() -> None:
    assert run("serve", "--workers", "0").exit_code == 2
    assert run("serve", "--port", "70000").exit_code == 2


# --- example ---------------------------------------------------------------------------


def test_example_file_is_the_command_output() -> None:
    result = run("example")
    assert result.exit_code == 0
    assert (ROOT / "examples" / "measurement.csv").read_text() == result.stdout


def test_example_states_the_truth_and_follows_it() -> None:
    result = run("example", "--noise", "0", "--phase-noise-deg", "0", "--alpha", "1.2",
                 "--points", "50", "--start", "0.2", "--stop", "5")  # fmt: skip
    lines = result.stdout.splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert (
        "# true parameters: alpha = 1.2, beta1 = 0.1, beta2 = 4, xi1 = 0.2, xi2 = 0.3" in comments
    )
    assert "# mass = 9600 kg, stiffness = 1.2e+06 N/m" in comments
    header = lines[len(comments)]
    assert header == "Frequency (Hz),Magnitude [-],Phase (deg)"
    data = np.loadtxt(lines[len(comments) + 1 :], delimiter=",")
    assert data.shape == (50, 3)
    f = np.geomspace(0.2, 5.0, 50)
    np.testing.assert_allclose(data[:, 0], f, rtol=1e-6)
    h = transmissibility(SuspensionParameters(alpha=1.2), f)
    np.testing.assert_allclose(data[:, 1], np.abs(h), rtol=1e-6)
    np.testing.assert_allclose(data[:, 2], np.degrees(np.unwrap(np.angle(h))), atol=1e-4)


def test_example_noise_has_the_stated_size() -> None:
    result = run("example", "--points", "2000", "--seed", "3")
    lines = [line for line in result.stdout.splitlines() if not line.startswith("#")]
    data = np.loadtxt(lines[1:], delimiter=",")
    h = transmissibility(SuspensionParameters(), np.geomspace(0.1, 10.0, 2000))
    assert np.std(np.log(data[:, 1] / np.abs(h))) == pytest.approx(0.01, rel=0.1)
    phase_error = data[:, 2] - np.degrees(np.unwrap(np.angle(h)))
    assert np.std(phase_error) == pytest.approx(0.5, rel=0.1)


def test_example_seed_changes_the_noise() -> None:
    assert run("example", "--seed", "1").stdout != run("example").stdout
    assert run("example", "--seed", "1").stdout == run("example", "--seed", "1").stdout


def test_example_errors() -> None:
    assert_error(run("example", "--xi1", "-0.1"), 1, "xi1: must be positive")
    assert run("example", "--noise", "-1").exit_code == 2
    assert_error(run("example", "--start", "3", "--stop", "2"), 2, "stop_hz")


def test_version_and_help_load_neither_numerics_nor_web() -> None:
    """``--version`` and ``--help`` start quickly: nothing heavy is imported for them."""
    import subprocess
    import sys

    code = (
        "import sys; from service.cli import main; sys.argv = ['airspring', '{}']\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "heavy = ('numpy', 'scipy', 'numba', 'lmfit', 'fastapi', 'httpx', 'pydantic', "
        "'matplotlib', 'fitting.identification', 'model.transfer')\n"
        "print('loaded:', ','.join(m for m in heavy if m in sys.modules))"
    )
    for flag in ("--version", "--help"):
        done = subprocess.run(
            [sys.executable, "-c", code.format(flag)], capture_output=True, text=True, check=True
        )
        assert done.stdout.rstrip().splitlines()[-1] == "loaded:", (flag, done.stdout[-300:])

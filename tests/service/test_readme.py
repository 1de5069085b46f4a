"""Every example in README.md runs, against a server this module starts.

The fenced blocks are read from the README: each line of an ``sh`` block is a
command (curl with the system's curl, ``airspring`` with this environment's),
run with ``bash`` in a scratch directory holding a copy of ``examples/``; each
``python`` block is executed. The port 8000 of the README becomes the test
server's. A ``json`` or ``text`` block right after a command is what the README
says it prints: the real output must agree with it (numbers to the digits
shown, times and model evaluation counts excepted).

Not run: ``make serve`` and ``make test`` (the quick start, which is this
suite), ``docker`` (no engine here) and ``buildah`` (``make image-test`` builds
and runs the image), and ``airspring serve`` (the server started here is that).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from service.config import Settings
from tests.service.server import Server, running_server

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
README_URL = "http://127.0.0.1:8000"
TWIN_WARNING = "2 parameter sets fit the data equally well"
NOT_RUN = {
    "make": "the quick start: `make test` is this suite, `make serve` a server like the one here",
    "docker": "no Docker engine on the test machine (make image-test builds and runs the image)",
    "buildah": "make image-test builds the image this way (scripts/image_test.py)",
    "airspring serve": "the server these examples talk to is started by this module",
}


@dataclass(frozen=True)
class Example:
    """One command or Python block of the README, and the output block after it."""

    kind: str  # "sh" or "python"
    code: str
    output: tuple[str, str] | None  # (language, text) of the block that follows

    @property
    def id(self) -> str:
        first = self.code.strip().splitlines()[0]
        return f"{self.kind}: {first[:60]}"


def _examples() -> list[Example]:
    fences = re.findall(r"^```(\w*)\n(.*?)^```", README, flags=re.M | re.S)
    found: list[Example] = []
    for i, (language, text) in enumerate(fences):
        after = fences[i + 1] if i + 1 < len(fences) else None
        output = after if after and after[0] in ("json", "text") else None
        if language == "python":
            found.append(Example("python", text, output))
        elif language == "sh":
            lines = text.replace("\\\n", " ").splitlines()
            commands = [line for line in lines if line.strip()]
            for j, command in enumerate(commands):
                last = j == len(commands) - 1
                found.append(Example("sh", command, output if last else None))
    return found


EXAMPLES = _examples()


def test_the_readme_has_the_examples_it_should() -> None:
    shell = [e.code for e in EXAMPLES if e.kind == "sh"]
    assert shell[:2] == [
        "make serve   # creates .venv, installs, serves http://127.0.0.1:8000 (API docs at /docs)",
        "make test    # in another terminal: ruff, mypy --strict and the test suite",
    ]
    upload = "curl -F file=@examples/measurement.csv -F mass=9600 -F stiffness=1.2e6 "
    assert f"{upload}{README_URL}/v1/identify/upload" in shell
    assert "airspring fit examples/measurement.csv --mass 9600 --stiffness 1.2e6" in shell
    assert [e for e in EXAMPLES if e.kind == "python" and "httpx" in e.code]


def test_the_configuration_table_lists_every_setting() -> None:
    rows = re.findall(r"^\| `AIRSPRING_(\w+)` \| ([^|]+) \|", README, flags=re.M)
    documented = {name.lower(): cell.strip() for name, cell in rows}
    assert set(documented) == set(Settings.model_fields)
    for name, field in Settings.model_fields.items():
        if field.default_factory is None:
            default = field.default
            shown = f"{default:g}" if isinstance(default, float) else str(default)
            assert documented[name].startswith(f"`{shown}`"), (name, documented[name])


@pytest.fixture(scope="module")
def readme_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """``airspring serve`` as a reader starts it: no API key, the default body limit."""
    settings = {"AIRSPRING_API_KEYS": "", "AIRSPRING_MAX_UPLOAD_BYTES": str(5 * 1024 * 1024)}
    log = tmp_path_factory.mktemp("readme") / "server.log"
    with running_server(log, settings) as server:
        yield server


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    """A scratch directory with ``examples/``, where the commands write their files."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    return tmp_path


def _number(token: str) -> float | None:
    try:
        value = float(token.strip("[],()"))
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _same_number(shown: float, real: float) -> bool:
    return math.isclose(shown, real, rel_tol=2e-3, abs_tol=1e-9)


def _agrees(shown: Any, real: Any, path: str = "") -> None:
    """The README's abridged JSON is part of the real answer, to the digits shown."""
    if isinstance(shown, dict):
        assert isinstance(real, dict), path
        for key, value in shown.items():
            assert key in real, f"{path}.{key} is not in the answer"
            _agrees(value, real[key], f"{path}.{key}")
    elif isinstance(shown, list):
        assert isinstance(real, list) and len(shown) <= len(real), path
        for i, (a, b) in enumerate(zip(shown, real, strict=False)):
            _agrees(a, b, f"{path}[{i}]")
    elif isinstance(shown, bool) or shown is None or isinstance(shown, str):
        assert shown == real, path
    else:
        assert _same_number(float(shown), float(real)), (path, shown, real)


def _same_text(shown: str, real: str) -> None:
    """Printed output as the README shows it: numbers to their digits, timing lines aside."""

    def lines(text: str) -> list[str]:
        return [line for line in text.strip().splitlines() if not line.startswith("converged:")]

    shown_lines, real_lines = lines(shown), lines(real)
    assert len(shown_lines) == len(real_lines), real
    for a, b in zip(shown_lines, real_lines, strict=True):
        ta, tb = a.split(), b.split()
        assert len(ta) == len(tb), (a, b)
        for x, y in zip(ta, tb, strict=True):
            nx, ny = _number(x), _number(y)
            if nx is not None and ny is not None:
                assert _same_number(nx, ny), (a, b)
            else:
                assert x == y, (a, b)


def _check_output(example: Example, stdout: str) -> None:
    if example.output is None:
        return
    language, text = example.output
    if language == "json":
        _agrees(json.loads(text), json.loads(stdout))
    else:
        _same_text(text, stdout)


def _shell_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.pop("AIRSPRING_API_KEY", None)
    return env


def _check_command(command: str, stdout: str, workdir: Path) -> None:
    """What each kind of command must have produced."""
    written = re.search(r"(?:-o|--plot|>)\s+(\S+\.(?:png|svg|csv))", command)
    target = workdir / written.group(1) if written else None
    if target is not None:
        data = target.read_bytes()
        if target.suffix == ".png":
            assert data.startswith(b"\x89PNG\r\n\x1a\n")
        elif target.suffix == ".svg":
            assert ET.fromstring(data).tag == "{http://www.w3.org/2000/svg}svg"
        else:
            assert b"frequency" in data.lower()
    if "/v1/identify/upload" in command and target is None:
        out = json.loads(stdout)
        assert set(out["parameters"]) == {"alpha", "beta1", "beta2", "xi1", "xi2"}
        assert any(w.startswith(TWIN_WARNING) for w in out["warnings"])
    if command.startswith("airspring fit"):
        if "--json" in command:
            out = json.loads(stdout)
            assert out["parameters"]["beta2"]["fixed"] is ("--fix beta2=4" in command)
        else:
            assert "solution 1 (reported)" in stdout and "solution 2: twin" in stdout
            assert TWIN_WARNING in stdout
    elif command.startswith("airspring") and target is None:
        assert stdout.strip()


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.id for e in EXAMPLES])
def test_example_runs(
    example: Example, readme_server: Server, workdir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    code = example.code.replace(README_URL, readme_server.url)
    if example.kind == "python":
        monkeypatch.chdir(workdir)
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
        _check_output(example, printed.getvalue())
        return
    for prefix, reason in NOT_RUN.items():
        if code.startswith(prefix):
            pytest.skip(f"not run: {reason}")
    if code.startswith("curl") and shutil.which("curl") is None:
        pytest.skip("no curl on this machine (tests/service/test_identify.py uses httpx then)")
    done = subprocess.run(
        ["bash", "-c", code],
        cwd=workdir,
        env=_shell_env(),
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    _check_command(code, done.stdout, workdir)
    _check_output(example, done.stdout)

"""What users install is what runs: the sdist and the wheel built, the wheel installed and used.

``python -m build`` builds the sdist and then the wheel from that sdist, so a
file missing from either shows up here. The wheel is installed into a fresh
virtual environment outside the source tree, and the ``airspring`` command of
that environment is run from a folder that holds no source: the version, a fit
of the example, and ``airspring serve`` answering ``/healthz`` and an upload.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
import tomllib
import venv
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
from setuptools import find_packages

from model import __version__
from tests.service.server import running_server

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("model", "fitting", "service")
EXAMPLE = ROOT / "examples" / "measurement.csv"


def _tree_packages() -> set[str]:
    """Every folder with an ``__init__.py`` under the three layers, as a dotted name."""
    found = set()
    for layer in LAYERS:
        for init in (ROOT / layer).rglob("__init__.py"):
            if "__pycache__" not in init.parts:
                found.add(".".join(init.parent.relative_to(ROOT).parts))
    return found


def _tree_files() -> set[str]:
    """The files of the three packages that a wheel must carry, relative to the root."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data_patterns = config["tool"]["setuptools"]["package-data"]["*"]
    files = set()
    for layer in LAYERS:
        for path in (ROOT / layer).rglob("*"):
            if not path.is_file() or "__pycache__" in path.parts:
                continue
            relative = path.relative_to(ROOT)
            package_relative = path.relative_to(_owning_package(path))
            if path.suffix == ".py" or any(package_relative.match(p) for p in data_patterns):
                files.add(relative.as_posix())
    return files


def _owning_package(path: Path) -> Path:
    folder = path.parent
    while not (folder / "__init__.py").exists():
        folder = folder.parent
    return folder


def test_package_discovery_finds_every_package_of_the_tree() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = config["tool"]["setuptools"]["packages"]["find"]["include"]
    assert set(find_packages(where=str(ROOT), include=include)) == _tree_packages()


@dataclass(frozen=True)
class Built:
    """The distributions of one ``python -m build``."""

    wheel: Path
    sdist: Path


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Built:
    out = tmp_path_factory.mktemp("dist")
    done = subprocess.run(
        [sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    (wheel,) = out.glob("*.whl")
    (sdist,) = out.glob("*.tar.gz")
    return Built(wheel=wheel, sdist=sdist)


def test_the_wheel_holds_every_module_and_data_file(built: Built) -> None:
    with zipfile.ZipFile(built.wheel) as wheel:
        names = set(wheel.namelist())
    missing = _tree_files() - names
    assert not missing, sorted(missing)
    assert {f"{layer}/py.typed" for layer in LAYERS} <= names
    strays = {n for n in names if n.split("/")[0] in {"tests", "bench", "scripts", "docs"}}
    assert not strays, sorted(strays)


def test_the_sdist_holds_the_sources_and_the_readme(built: Built) -> None:
    with tarfile.open(built.sdist) as sdist:
        names = {name.split("/", 1)[1] for name in sdist.getnames() if "/" in name}
    assert {"pyproject.toml", "README.md"} <= names
    assert _tree_files() <= names


@dataclass(frozen=True)
class Installed:
    """A fresh virtual environment with the wheel installed, and a folder with no source."""

    airspring: Path
    python: Path
    workdir: Path
    env: dict[str, str]


@pytest.fixture(scope="module")
def installed(built: Built, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Installed]:
    home = tmp_path_factory.mktemp("installed")
    venv.create(home / "venv", with_pip=True)
    python = home / "venv" / "bin" / "python"
    done = subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", str(built.wheel)],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    workdir = home / "work"
    workdir.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "VIRTUAL_ENV"}}
    env.update(XDG_CACHE_HOME=str(home / "cache"), MPLCONFIGDIR=str(home / "mpl"))
    yield Installed(home / "venv" / "bin" / "airspring", python, workdir, env)


def _run(installed: Installed, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(installed.airspring), *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=installed.workdir,
        env=installed.env,
        check=False,
    )


def test_the_installed_packages_come_from_the_wheel_not_the_tree(installed: Installed) -> None:
    code = "import model, fitting, service.routes; print(service.routes.__file__)"
    done = subprocess.run(
        [str(installed.python), "-c", code],
        capture_output=True,
        text=True,
        cwd=installed.workdir,
        env=installed.env,
        check=True,
    )
    where = Path(done.stdout.strip())
    assert where.is_relative_to(installed.python.parents[1]), where
    assert not where.is_relative_to(ROOT)


def test_the_installed_command_prints_its_version(installed: Installed) -> None:
    done = _run(installed, "--version")
    assert done.returncode == 0, done.stderr
    assert __version__ in done.stdout


def test_the_installed_command_fits_the_example(installed: Installed) -> None:
    done = _run(installed, "fit", str(EXAMPLE), "--mass", "9600", "--stiffness", "1.2e6")
    assert done.returncode == 0, done.stderr
    assert "identified 5 parameters from 200 points" in done.stdout


def test_the_installed_server_answers_health_and_an_upload(
    installed: Installed, tmp_path: Path
) -> None:
    command = [str(installed.airspring)]
    with running_server(tmp_path / "server.log", command=command, cwd=installed.workdir) as server:
        assert httpx.get(f"{server.url}/healthz", timeout=5).json()["status"] == "ok"
        page = httpx.get(f"{server.url}/", timeout=5)
        assert page.status_code == 200 and 'src="static/app.js"' in page.text
        for asset in ("app.js", "plot.js", "app.css"):
            assert httpx.get(f"{server.url}/static/{asset}", timeout=5).status_code == 200
        answer = httpx.post(
            f"{server.url}/v1/identify/upload",
            files={"file": ("measurement.csv", EXAMPLE.read_bytes(), "text/csv")},
            data={"mass": "9600", "stiffness": "1.2e6", "options": '{"intervals": "wald"}'},
            headers=server.headers(),
            timeout=120,
        )
    assert answer.status_code == 200, answer.text
    assert answer.json()["converged"] is True

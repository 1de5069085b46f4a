"""A Python client generated from the schema by openapi-python-client works against a server.

The client is generated from ``/openapi.json`` of the running server into a
temporary folder and imported from there; predict, identify and
identify_upload are called through it with the server's API key, and their
answers parsed into the client's own models.
"""

from __future__ import annotations

import importlib
import io
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import httpx
import pytest

from tests.service.server import Server

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "measurement.csv"
PACKAGE = "airspring_generated_client"


@pytest.fixture(scope="module")
def generated(server: Server, tmp_path_factory: pytest.TempPathFactory) -> Iterator[ModuleType]:
    generator = shutil.which("openapi-python-client", path=str(Path(sys.executable).parent))
    if generator is None:
        pytest.fail("openapi-python-client is missing: install the test extras")
    folder = tmp_path_factory.mktemp("client")
    spec = folder / "openapi.json"
    spec.write_bytes(httpx.get(f"{server.url}/openapi.json").content)
    config = folder / "config.yaml"
    config.write_text(f"post_hooks: []\npackage_name_override: {PACKAGE}\n")
    done = subprocess.run(
        [
            *(generator, "generate", "--path", str(spec), "--config", str(config)),
            *("--meta", "none", "--output-path", str(folder / PACKAGE)),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Warning" not in done.stdout + done.stderr, done.stdout + done.stderr
    sys.path.insert(0, str(folder))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(folder))
        for name in [m for m in sys.modules if m.split(".")[0] == PACKAGE]:
            del sys.modules[name]


@pytest.fixture
def client(generated: ModuleType, server: Server) -> Iterator[object]:
    """The generated client, with the server's API key; closed after the test."""
    with generated.AuthenticatedClient(base_url=server.url, token=server.key) as opened:
        yield opened


def test_predict_through_the_generated_client(client: object) -> None:
    predict = importlib.import_module(f"{PACKAGE}.api.predict.predict")
    models = importlib.import_module(f"{PACKAGE}.models")
    answer = predict.sync(client=client, body=models.PredictRequest())
    assert isinstance(answer, models.TransmissibilityResponse)
    assert len(answer.frequency_hz) == len(answer.magnitude) > 0
    assert answer.derived.natural_frequency_hz == pytest.approx(1.159, abs=1e-3)


def test_identify_through_the_generated_client(client: object) -> None:
    identify = importlib.import_module(f"{PACKAGE}.api.identify.identify")
    models = importlib.import_module(f"{PACKAGE}.models")
    rows = [line.split(",") for line in EXAMPLE.read_text().splitlines()]
    data = [r for r in rows if r[0] and not r[0].startswith("#")][1:]
    body = models.IdentifyRequest.from_dict(
        {
            "measurement": {
                "frequency_hz": [float(r[0]) for r in data],
                "magnitude": [float(r[1]) for r in data],
                "phase_deg": [float(r[2]) for r in data],
            },
            "mass": 9600,
            "stiffness": 1.2e6,
            "options": {"intervals": "wald"},
        }
    )
    answer = identify.sync(client=client, body=body)
    assert isinstance(answer, models.IdentifyResponse), answer
    assert answer.converged
    assert answer.parameters["alpha"].value == pytest.approx(0.589, abs=0.01)


def test_identify_upload_through_the_generated_client(client: object) -> None:
    upload = importlib.import_module(f"{PACKAGE}.api.identify.identify_upload")
    models = importlib.import_module(f"{PACKAGE}.models")
    types = importlib.import_module(f"{PACKAGE}.types")
    form = models.IdentifyUploadForm(
        file=types.File(payload=io.BytesIO(EXAMPLE.read_bytes()), file_name="m.csv"),
        mass=9600,
        stiffness=1.2e6,
    )
    answer = upload.sync(client=client, body=form)
    assert isinstance(answer, models.IdentifyResponse), answer
    assert answer.converged and answer.statistics.n_points == 200

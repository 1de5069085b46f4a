"""GET /healthz and GET /v1/model."""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable

from fastapi.routing import APIRoute
from fastapi.testclient import TestClient

from model import __version__
from service.routes import health


def test_healthz(client: TestClient) -> None:
    r = client.get("/healthz")
    assert r.status_code == 200
    assert r.json() == {"status": "ok", "version": __version__}


def test_healthz_is_async_and_depends_on_nothing() -> None:
    (route,) = health.router.routes
    assert isinstance(route, APIRoute)
    assert inspect.iscoroutinefunction(route.endpoint)
    assert route.dependant.dependencies == []


def test_healthz_answers_while_every_worker_is_busy(
    make_client: Callable[..., TestClient],
) -> None:
    client = make_client(workers=1, max_queued_fits=0)
    pool = client.app.state.pool  # type: ignore[attr-defined]
    job = pool.submit(time.sleep, 1.0)
    assert client.get("/healthz").status_code == 200
    assert not job.done()
    job.result(timeout=10)


def test_model_description(client: TestClient) -> None:
    out = client.get("/v1/model").json()
    params = {p["name"]: p for p in out["parameters"]}
    assert list(params) == ["alpha", "beta1", "beta2", "xi1", "xi2", "mass", "stiffness"]
    assert params["alpha"]["bounds"] == [0.05, 20.0]
    assert params["beta1"]["bounds"] == [0.001, 5.0]
    assert params["beta2"]["bounds"] == [0.1, 100.0]
    assert params["xi1"]["bounds"] == params["xi2"]["bounds"] == [0.001, 5.0]
    assert params["mass"]["default"] == 9600.0 and params["mass"]["unit"] == "kg"
    assert params["stiffness"]["default"] == 1.2e6 and params["stiffness"]["unit"] == "N/m"
    assert params["alpha"]["default"] == 0.6
    for p in out["parameters"]:
        assert p["meaning"] and p["unit"] and p["symbol"]
    texts = " | ".join(e["text"] for e in out["equations"])
    assert "1/K = 1/c + 1/(c a0 + 2 c^2 xi1 s) + 1/(beta2 + 2 xi2 s)" in texts
    assert "K/(K + s^2)" in texts
    (k_e,) = [e for e in out["equations"] if e["reference"] == "eq. (11)"]
    assert k_e["text"].startswith("k_e = k beta2 (beta1 + alpha/(1+alpha))")

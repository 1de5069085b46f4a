"""Optional API keys: Authorization: Bearer <key> on every /v1/ route."""

from __future__ import annotations

import hmac
from collections.abc import Callable

import pytest
from fastapi.testclient import TestClient

from tests.service.problem import assert_problem

V1 = [("get", "/v1/model", None), ("post", "/v1/predict", {}), ("post", "/v1/sweep", {})]
"""Method, path and a body of each /v1/ route (the sweep's is completed where it must pass)."""


@pytest.mark.parametrize(("method", "path", "body"), V1)
def test_without_keys_v1_is_open(client: TestClient, method: str, path: str, body: object) -> None:
    if path == "/v1/sweep":
        body = {"parameter": "alpha", "values": [1.0]}
    assert client.request(method, path, json=body).status_code == 200


@pytest.mark.parametrize(("method", "path", "body"), V1)
@pytest.mark.parametrize(
    "authorization", [None, "Bearer wrong-key", "Basic a2V5LW9uZQ==", "Bearer", "key-one"]
)
def test_with_keys_v1_needs_a_valid_key(
    keyed_client: TestClient, method: str, path: str, body: object, authorization: str | None
) -> None:
    headers = {"Authorization": authorization} if authorization else {}
    r = keyed_client.request(method, path, json=body, headers=headers)
    assert_problem(r, 401, type="about:blank", title="Unauthorized")
    assert r.headers["www-authenticate"] == "Bearer"


@pytest.mark.parametrize("key", ["key-one", "key-two"])
def test_any_configured_key_is_accepted(keyed_client: TestClient, key: str) -> None:
    r = keyed_client.post("/v1/predict", json={}, headers={"Authorization": f"Bearer {key}"})
    assert r.status_code == 200
    r = keyed_client.post(
        "/v1/air-spring",
        json={
            "direction": "to_model",
            "effective_area_m2": 0.2,
            "gauge_pressure_pa": 4e5,
            "bag_volume_m3": 0.1,
            "reservoir_volume_m3": 0.1,
            "rubber_stiffness_n_per_m": 4e6,
        },
        headers={"Authorization": f"bearer {key}"},
    )
    assert r.status_code == 200


@pytest.mark.parametrize("path", ["/healthz", "/docs", "/openapi.json", "/problems/busy"])
def test_health_and_docs_stay_open(keyed_client: TestClient, path: str) -> None:
    assert keyed_client.get(path).status_code == 200


def test_authentication_comes_before_validation(keyed_client: TestClient) -> None:
    r = keyed_client.post("/v1/predict", json={"parameters": {"alpha": -1}})
    assert r.status_code == 401


def test_every_key_is_compared(
    make_client: Callable[..., TestClient], monkeypatch: pytest.MonkeyPatch
) -> None:
    client = make_client(api_keys="first,second,third")
    compared: list[bytes] = []
    real = hmac.compare_digest

    def spy(a: bytes, b: bytes) -> bool:
        compared.append(b)
        return real(a, b)

    monkeypatch.setattr(hmac, "compare_digest", spy)
    r = client.get("/v1/model", headers={"Authorization": "Bearer first"})
    assert r.status_code == 200
    assert compared == [b"first", b"second", b"third"]


def test_keys_are_listed_in_openapi_as_bearer(keyed_client: TestClient) -> None:
    spec = keyed_client.get("/openapi.json").json()
    assert spec["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    assert spec["paths"]["/v1/predict"]["post"]["security"] == [{"HTTPBearer": []}]
    assert "security" not in spec["paths"]["/healthz"]["get"]


def test_a_request_without_a_key_is_refused_before_its_body_is_read(
    make_client: Callable[..., TestClient],
) -> None:
    """A 401 for an upload, however large its body: the key is checked first."""
    keyed = make_client(api_keys="key-one", max_upload_bytes=10)
    r = keyed.post("/v1/identify/upload", content=b"x" * 1000)
    assert_problem(r, 401)
    assert r.headers["www-authenticate"] == "Bearer"


def test_a_root_path_does_not_open_the_keyed_routes() -> None:
    """Served under a root path (a proxy's prefix), /api/v1/... still needs the key."""
    from service.app import create_app
    from tests.service.conftest import settings_for

    app = create_app(settings_for(api_keys="key-one"))
    with TestClient(app, root_path="/api") as client:
        assert_problem(client.get("/api/v1/model"), 401)
        assert client.get("/api/v1/model", headers={"Authorization": "Bearer key-one"}).is_success

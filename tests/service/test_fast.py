"""The fast path of a route: taken only where it does all the route's dependencies do."""

from __future__ import annotations

from collections.abc import Callable

from fastapi import APIRouter, Depends, FastAPI, Request, Response
from fastapi.testclient import TestClient

from service.deps import require_api_key
from service.routes._fast import is_plain_json, with_fast_path
from tests.service.problem import assert_problem


def _app(*, router_dependency: Callable[..., object] | None) -> tuple[FastAPI, list[str]]:
    """An app with one route whose fast path records that it answered."""
    seen: list[str] = []

    async def fast(request: Request) -> Response | None:
        seen.append("fast")
        return Response("fast")

    def checked() -> None:
        seen.append("dependency")

    inner = APIRouter(route_class=with_fast_path(fast, handles=[checked]))

    @inner.get("/thing")
    async def thing() -> str:
        seen.append("standard")
        return "standard"

    outer = APIRouter(dependencies=[Depends(router_dependency)] if router_dependency else [])
    outer.include_router(inner)
    app = FastAPI()
    app.include_router(outer)
    return app, seen


def test_the_fast_path_answers_a_route_without_other_dependencies() -> None:
    app, seen = _app(router_dependency=None)
    assert TestClient(app).get("/thing").text == "fast"
    assert seen == ["fast"]


def test_a_dependency_the_fast_path_does_not_handle_keeps_fastapis_path() -> None:
    def audit() -> None:
        pass

    app, seen = _app(router_dependency=audit)
    assert TestClient(app).get("/thing").json() == "standard"
    assert seen == ["standard"]


def test_an_override_of_the_key_check_is_honoured(
    make_client: Callable[..., TestClient],
) -> None:
    """Overriding ``require_api_key`` (to open a keyed app, say) must reach predict too."""
    keyed = make_client(api_keys="key-one")
    assert_problem(keyed.post("/v1/predict", json={}), 401)
    keyed.app.dependency_overrides[require_api_key] = lambda: None  # type: ignore[attr-defined]
    assert keyed.post("/v1/predict", json={}).status_code == 200


def test_plain_json_is_application_json_with_any_parameters() -> None:
    assert is_plain_json("application/json")
    assert is_plain_json("Application/JSON; charset=utf-8")
    assert not is_plain_json(None)
    assert not is_plain_json("application/problem+json")
    assert not is_plain_json("text/plain")


def test_a_route_built_outside_an_app_keeps_fastapis_path() -> None:
    """Without FastAPI's context for the included route its router's dependencies are unknown."""
    from fastapi.routing import APIRoute

    from service.routes._fast import _dependency_calls

    route = APIRoute("/thing", lambda: None)
    assert _dependency_calls(route) is None

"""GET / and /static: the page and its assets, self-contained and small."""

from __future__ import annotations

import re
from importlib.resources import files

from fastapi.testclient import TestClient

from service.app import create_app
from service.routes.web import ASSETS

#: The page's own assets may weigh this much at most [bytes].
MAX_ASSET_BYTES = 300_000
_SVG_NAMESPACE = "http://www.w3.org/2000/svg"


def _assets() -> dict[str, str]:
    folder = files(ASSETS[0]).joinpath(ASSETS[1])
    return {f.name: f.read_text(encoding="utf-8") for f in folder.iterdir() if f.is_file()}


def test_the_page_is_open_even_with_keys_and_loads_only_its_own_assets(
    keyed_client: TestClient,
) -> None:
    page = keyed_client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<base href="/">' in page.text
    policy = page.headers["content-security-policy"]
    assert "default-src 'self'" in policy and "script-src 'self'" in policy
    for asset in re.findall(r'(?:src|href)="(static/[^"]+)"', page.text):
        answer = keyed_client.get(f"/{asset}")
        assert answer.status_code == 200, asset
    assert keyed_client.get("/v1/fits").status_code == 401  # the API still needs the key


def test_the_assets_are_small_and_fetch_nothing_from_elsewhere() -> None:
    assets = _assets()
    assert {"index.html", "app.js", "plot.js", "app.css"} <= set(assets)
    assert sum(len(text.encode()) for text in assets.values()) < MAX_ASSET_BYTES
    for name, text in assets.items():
        outside = set(re.findall(r"https?://[^\s\"'`)]+", text)) - {_SVG_NAMESPACE}
        assert not outside, f"{name} refers to {outside}"


def test_under_a_path_prefix_the_page_calls_the_api_under_it() -> None:
    with TestClient(create_app(), root_path="/airspring") as client:
        page = client.get("/")
    assert '<base href="/airspring/">' in page.text
    escaped = TestClient(create_app(), root_path='/a"><script>')
    with escaped:
        assert "<script>" not in escaped.get("/").text.split("<title>")[0]


def test_the_page_calls_only_relative_api_paths() -> None:
    script = _assets()["app.js"]
    called = re.findall(r'(?:api|call)\(\s*[`"]([^`"]+)', script)
    assert called and all(path.startswith("v1/") for path in called), called

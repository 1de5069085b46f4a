"""``GET /``: the web page, and its assets under ``/static`` (open, like the API docs).

The page (``service/static``: HTML, CSS and JavaScript, nothing fetched from
elsewhere) calls the public API under ``v1/`` relative to its ``<base>``, which is
the ``root_path`` the service is served at (``airspring serve --root-path``), so
that it works behind a reverse proxy under a path prefix.
"""

from __future__ import annotations

import html
from importlib.resources import files

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

__all__ = ["ASSETS", "STATIC_PATH", "assets", "router"]

#: Where the page's assets are served.
STATIC_PATH = "/static"
#: The package folder that holds them.
ASSETS = ("service", "static")
#: What the page may load and call: itself only (no CDN, no inline script).
_POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self'; object-src 'none'; base-uri 'self'; frame-ancestors 'none'"
)

router = APIRouter(include_in_schema=False)


def _template() -> str:
    """The page, read at each request like its assets (7 kB), so that an upgrade in
    place never serves an old page with new scripts."""
    return files(ASSETS[0]).joinpath(ASSETS[1], "index.html").read_text(encoding="utf-8")


def assets() -> StaticFiles:
    """The app mounted at :data:`STATIC_PATH`: the files of :data:`ASSETS`."""
    return StaticFiles(packages=[ASSETS])


@router.get("/", response_class=HTMLResponse)
async def page(request: Request) -> HTMLResponse:
    """The page: identify from a file, predict with sliders, reopen stored fits."""
    root = str(request.scope.get("root_path", "")).rstrip("/")
    body = _template().replace("{{ROOT}}", html.escape(root, quote=True))
    headers = {
        "Cache-Control": "no-cache",
        "Content-Security-Policy": _POLICY,
        "X-Content-Type-Options": "nosniff",
    }
    return HTMLResponse(body, headers=headers)

"""Headless Chromium (Debian's, installed by ``scripts/install_chromium.sh``) driven by
Playwright, for the tests of the web page. Without it the browser tests are skipped,
except under CI, where they fail."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator

import pytest

#: Flags for a closed network, as root: without the networking ones Chromium keeps
#: trying hosts it cannot reach.
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def chromium_path() -> str | None:
    """Where Debian's Chromium is, if it is installed."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    """A headless Chromium; skipped without one, except under CI."""
    path = chromium_path()
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed: run scripts/install_chromium.sh as root")
        pytest.skip("chromium is not installed (scripts/install_chromium.sh)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=path, args=list(CHROMIUM_ARGS))
        try:
            yield launched
        finally:
            launched.close()

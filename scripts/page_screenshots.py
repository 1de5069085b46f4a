"""Screenshots of the web page for the README: a fit of examples/measurement.csv, and
Predict. Starts ``airspring serve`` on a free port with a store in a temporary
folder, and drives Debian's Chromium (``make browser``) with Playwright.

Usage: python scripts/page_screenshots.py docs/figures
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.service.browser import CHROMIUM_ARGS, chromium_path  # noqa: E402
from tests.service.server import running_server  # noqa: E402


def main(out: Path) -> None:
    from playwright.sync_api import sync_playwright

    path = chromium_path()
    if path is None:
        sys.exit("chromium is not installed: run 'make browser' as root")
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder, running_server(
        Path(folder) / "server.log", {"AIRSPRING_API_KEYS": ""}
    ) as server, sync_playwright() as playwright:  # fmt: skip
        browser = playwright.chromium.launch(executable_path=path, args=list(CHROMIUM_ARGS))
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(server.url + "/")
        page.set_input_files("#file", str(ROOT / "examples" / "measurement.csv"))
        page.click("#run")
        page.wait_for_selector("#result:not([hidden])", timeout=60_000)
        page.wait_for_timeout(300)
        shot = out / "web_identify.png"
        page.screenshot(path=str(shot), full_page=True)
        print(shot)
        page.click("#tab-predict")
        page.wait_for_selector("#predict[data-drawn]")
        page.wait_for_timeout(300)
        shot = out / "web_predict.png"
        page.screenshot(path=str(shot), full_page=True)
        print(shot)
        browser.close()


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures"))

"""First render of the web page in headless Chromium (target: under 1 s).

Usage: python bench/bench_web.py [--loads 10]   (or: make bench)

Starts ``airspring serve`` (no API key, a store in a temporary folder) and loads
``/`` ``--loads`` times, each in a new tab of one browser (the first one cold);
prints the first contentful paint and the end of DOMContentLoaded of each load
(the navigation timing), their median and maximum, and the size of the page's
own assets. Needs Debian's Chromium (``make browser``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from importlib.resources import files
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from service.routes.web import ASSETS  # noqa: E402
from tests.service.browser import CHROMIUM_ARGS, chromium_path  # noqa: E402
from tests.service.server import running_server  # noqa: E402

_TIMING = (
    "() => { const n = performance.getEntriesByType('navigation')[0];"
    " const p = performance.getEntriesByName('first-contentful-paint')[0];"
    " return [p.startTime, n.domContentLoadedEventEnd]; }"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loads", type=int, default=10)
    loads = parser.parse_args().loads
    from playwright.sync_api import sync_playwright

    path = chromium_path()
    if path is None:
        sys.exit("chromium is not installed: run 'make browser' as root")
    folder = files(ASSETS[0]).joinpath(ASSETS[1])
    size = sum(len(f.read_bytes()) for f in folder.iterdir() if f.is_file())
    print(f"page assets: {size / 1000:.1f} kB (budget 300 kB)")
    paints, loaded = [], []
    with tempfile.TemporaryDirectory() as tmp, running_server(
        Path(tmp) / "server.log", {"AIRSPRING_API_KEYS": ""}
    ) as server, sync_playwright() as playwright:  # fmt: skip
        browser = playwright.chromium.launch(executable_path=path, args=list(CHROMIUM_ARGS))
        for _ in range(loads):
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(server.url + "/")
            page.wait_for_selector("body[data-ready=true]")
            paint, ready = page.evaluate(_TIMING)
            paints.append(paint)
            loaded.append(ready)
            page.close()
        browser.close()
    print("load  first paint [ms]  DOMContentLoaded [ms]")
    for i, (paint, ready) in enumerate(zip(paints, loaded, strict=True), start=1):
        print(f"{i:4d}  {paint:15.0f}  {ready:21.0f}")
    paint_ms, ready_ms = statistics.median(paints), statistics.median(loaded)
    print(f"median first paint {paint_ms:.0f} ms, max {max(paints):.0f} ms (target < 1000 ms); "
          f"median DOMContentLoaded {ready_ms:.0f} ms")  # fmt: skip


if __name__ == "__main__":
    main()

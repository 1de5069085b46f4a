"""The page at / in headless Chromium, against a real ``airspring serve`` with an API key:
identify from examples/measurement.csv, check the page against the API's JSON, move a
predict slider, reopen a stored fit, and show a bad upload's problem by its field."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from service.load_case_example import write_campaign
from tests.service.browser import browser
from tests.service.server import Server, running_server

__all__ = ["browser"]  # fixture

EXAMPLE = Path(__file__).parents[2] / "examples" / "measurement.csv"


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    with running_server(tmp_path_factory.mktemp("web") / "server.log") as running:
        yield running


@pytest.fixture(scope="module")
def page(browser: Any, served: Server) -> Iterator[Any]:
    """The page, its key given in the dialog; console errors collected on ``page.problems``."""
    # bypass_csp: the page's policy forbids eval, which wait_for_function uses
    context = browser.new_context(
        viewport={"width": 1280, "height": 800}, accept_downloads=True, bypass_csp=True
    )
    tab = context.new_page()
    problems: list[str] = []
    tab.on("pageerror", lambda error: problems.append(f"page error: {error}"))
    tab.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    tab.problems = problems
    tab.goto(served.url + "/")
    tab.wait_for_selector("#key-dialog[open]")  # the first call met a 401
    tab.fill("#key-input", served.key)
    tab.press("#key-input", "Enter")
    tab.wait_for_selector("#key-dialog", state="hidden")
    problems.clear()  # the browser logs the 401 that asked for the key
    yield tab
    context.close()


def _api(
    served: Server, path: str, accept: str = "application/json", **kwargs: Any
) -> httpx.Response:
    headers = {**served.headers(), "accept": accept}
    return httpx.get(served.url + path, headers=headers, timeout=30, **kwargs)


def test_the_page_renders_and_keeps_the_key_for_the_tab(page: Any, served: Server) -> None:
    # how fast it renders (target under 1 s) is measured by bench/bench_web.py, not here:
    # a loaded machine slows a timed test without anything being wrong
    timing = page.evaluate(
        "() => { const n = performance.getEntriesByType('navigation')[0];"
        " const p = performance.getEntriesByName('first-contentful-paint')[0];"
        " return {loaded: n.domContentLoadedEventEnd, paint: p ? p.startTime : null}; }"
    )
    assert timing["paint"] is not None and timing["loaded"] > 0, timing
    assert page.evaluate("() => sessionStorage.getItem('airspring-id.api-key')") == served.key
    assert served.key not in page.url
    unlabelled = page.evaluate(
        "() => [...document.querySelectorAll('input, select')].filter("
        "e => !e.labels.length && !e.getAttribute('aria-label')).map(e => e.id)"
    )
    assert unlabelled == []


def test_a_fit_of_the_example_shows_the_apis_numbers_and_warnings(
    page: Any, served: Server, tmp_path: Path
) -> None:
    page.set_input_files("#file", str(EXAMPLE))
    page.click("summary")
    page.fill("#labels", "specimen=web-test")
    page.focus("#run")
    page.keyboard.press("Enter")  # the form without a mouse
    page.wait_for_selector("#result:not([hidden])", timeout=60_000)
    fit_id = page.text_content("#result-title").split()[-1]
    fit = _api(served, f"/v1/fits/{fit_id}").json()
    assert fit["labels"] == {"specimen": "web-test"}
    result = fit["result"]
    solutions = [result["parameters"], *(a["parameters"] for a in result["alternatives"])]
    tables = page.query_selector_all("#solutions table")
    assert len(tables) == len(solutions) == 2  # the example's twin
    for table, parameters in zip(tables, solutions, strict=True):
        for name, estimate in parameters.items():
            shown = table.query_selector(f"tr[data-name={name}] td[data-value]")
            assert float(shown.get_attribute("data-value")) == estimate["value"]
    warnings = [w.strip() for w in page.locator("#warnings li").all_text_contents()]
    assert set(result["warnings"]) <= set(warnings)
    derived = page.get_attribute("#derived tr[data-name=natural_frequency_hz] td[data-value]",
                                 "data-value")  # fmt: skip
    assert float(derived or "nan") == result["derived"]["natural_frequency_hz"]
    assert page.get_attribute("#fit-magnitude", "data-series") == "3"  # data and two solutions
    assert page.locator("#fit-magnitude path.band").count() == 1
    with page.expect_download() as download:
        page.click("[data-download=csv]")
    saved = tmp_path / "fit.csv"
    download.value.save_as(saved)
    csv = _api(served, f"/v1/fits/{fit_id}", accept="text/csv")
    assert saved.read_text() == csv.text
    assert page.problems == []


def test_a_predict_slider_redraws_the_curve_and_its_figures(page: Any, served: Server) -> None:
    page.click("#tab-predict")
    page.wait_for_selector("#predict[data-drawn]")
    before = page.get_attribute("#predict-magnitude path.line", "d")
    drawn = page.get_attribute("#predict", "data-drawn")
    page.focus("#s-xi1")
    for _ in range(40):
        page.keyboard.press("ArrowRight")
    page.wait_for_function(f"document.querySelector('#predict').dataset.drawn !== '{drawn}'")
    page.wait_for_function(
        "() => { const p = document.querySelector('#predict');"
        " const v = document.querySelector('#s-xi1-value').value;"
        " return JSON.parse(p.dataset.drawn).xi1 === Number(v); }"
    )
    after = page.get_attribute("#predict-magnitude path.line", "d")
    assert after != before
    xi1 = float(page.input_value("#s-xi1-value"))
    assert xi1 > 0.2
    body = {"parameters": {"xi1": xi1}, "mass": 9600.0, "stiffness": 1.2e6}
    peak = httpx.post(served.url + "/v1/predict", json=body, headers=served.headers()).json()
    shown = page.get_attribute(
        "#predict-derived tr[data-name=peak_transmissibility] td[data-value]", "data-value"
    )
    assert math.isclose(float(shown or "nan"), peak["derived"]["peak_transmissibility"],
                        rel_tol=1e-12)  # fmt: skip
    page.fill("#p-mass", "-5")
    page.wait_for_selector("#p-mass-error:not(:empty)")
    assert "mass" in page.text_content("#p-mass-error")
    page.fill("#p-mass", "9600")
    assert page.problems == [] or all("422" in p for p in page.problems)


def test_a_bad_upload_shows_its_problem_by_the_field(page: Any, tmp_path: Path) -> None:
    page.click("#tab-identify")
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,magnitude\n0.1,1.0\n0.2,abc\n0.3,1.1\n")
    page.set_input_files("#file", str(bad))
    page.click("#run")
    page.wait_for_selector("#file-error:not(:empty)")
    message = page.text_content("#file-error")
    assert "row 3" in message and "abc" in message, message
    page.set_input_files("#file", str(EXAMPLE))
    page.fill("#mass", "0")
    page.click("#run")
    page.wait_for_selector("#mass-error:not(:empty)")
    assert page.get_attribute("#mass", "aria-invalid") == "true"
    page.fill("#mass", "9600")


def test_the_history_reopens_a_stored_fit(page: Any, served: Server) -> None:
    listed = _api(served, "/v1/fits", params={"label.specimen": "web-test"}).json()["items"]
    (stored,) = listed
    page.click("#tab-history")
    row = page.wait_for_selector(f"#history-table tr[data-id='{stored['id']}']")
    assert "specimen=web-test" in row.text_content()
    row.query_selector("button").click()
    page.wait_for_function(
        f"document.querySelector('#result-title').textContent.endsWith('{stored['id']}')"
    )
    assert page.is_visible("#identify") and not page.is_visible("#history")


def test_the_page_fits_a_phone_width(page: Any) -> None:
    page.set_viewport_size({"width": 390, "height": 844})
    page.wait_for_timeout(300)  # the plots redraw at the new width
    try:
        overflow = page.evaluate("() => document.documentElement.scrollWidth - innerWidth")
        assert overflow <= 0
    finally:
        page.set_viewport_size({"width": 1280, "height": 800})


def test_the_page_keeps_to_its_own_content_security_policy(browser: Any, served: Server) -> None:
    context = browser.new_context()  # the policy in force, unlike the page fixture's
    try:
        tab = context.new_page()
        violations: list[str] = []
        tab.on("console", lambda m: violations.append(m.text) if "Policy" in m.text else None)
        tab.goto(served.url + "/")
        tab.wait_for_selector("#key-dialog[open]")  # the page's script ran, and met the 401
        assert tab.evaluate("document.body.dataset.ready") == "true"
        assert violations == []
    finally:
        context.close()


def test_load_cases_are_identified_together_and_match_the_api(
    page: Any, served: Server, tmp_path: Path
) -> None:
    manifest = write_campaign(tmp_path)
    rows = list(csv.DictReader(manifest.read_text().splitlines()))
    page.click("#tab-identify")
    page.check("input[name=mode][value=cases]")
    for _ in range(len(rows) - 2):
        page.click("#add-case")
    for i, row in enumerate(rows):
        page.set_input_files(f"#case-{i}-file", str(tmp_path / row["file"]))
        page.fill(f"#case-{i}-mass", row["mass"])
        page.fill(f"#case-{i}-gauge_pressure_pa", row["gauge_pressure_pa"])
        page.fill(f"#case-{i}-label", row["label"])
    page.select_option("#intervals", "wald")
    page.click("#run")
    page.wait_for_selector("#cases-result:not([hidden])", timeout=60_000)
    files = [("file", (r["file"], (tmp_path / r["file"]).read_bytes())) for r in rows]
    direct = httpx.post(
        served.url + "/v1/identify/load-cases/upload",
        files=files,
        data={"cases": manifest.read_text(), "options": '{"intervals": "wald"}'},
        headers=served.headers(),
        timeout=60,
    ).json()
    for name, estimate in direct["constants"].items():
        shown = page.get_attribute(f"#cases-constants tr[data-name={name}] td[data-value]",
                                   "data-value")  # fmt: skip
        assert float(shown or "nan") == estimate["value"], name
    for case in direct["cases"]:
        k = page.get_attribute(f"#cases-table tr[data-label='{case['label']}'] td[data-value]",
                               "data-value")  # fmt: skip
        assert float(k or "nan") == case["stiffness"]["value"]
    assert page.get_attribute("#cases-magnitude", "data-series") == str(2 * len(rows))
    page.fill("#case-1-mass", "-1")
    page.click("#run")
    page.wait_for_selector("#case-1-error:not(:empty)")
    assert "mass" in page.text_content("#case-1-error")
    page.check("input[name=mode][value=single]")
    assert page.problems == [] or all("422" in p for p in page.problems)


def test_a_key_dialog_closed_without_a_key_says_so_and_asks_again(
    browser: Any, served: Server
) -> None:
    context = browser.new_context(bypass_csp=True)
    try:
        tab = context.new_page()
        tab.goto(served.url + "/")
        tab.wait_for_selector("#key-dialog[open]")
        tab.keyboard.press("Escape")
        tab.wait_for_selector("#history-error:not(:empty)", state="attached")
        assert "API key" in tab.text_content("#history-error")
        tab.click("#tab-history")  # the next call asks again
        tab.wait_for_selector("#key-dialog[open]")
        tab.fill("#key-input", served.key)
        tab.press("#key-input", "Enter")
        tab.wait_for_selector("#history-table tbody tr")
        assert tab.text_content("#history-error") == ""
    finally:
        context.close()


def test_zooming_out_with_the_keyboard_stops_at_the_data(page: Any) -> None:
    page.problems.clear()
    page.click("#tab-identify")
    page.check("input[name=mode][value=single]")
    page.wait_for_selector("#result:not([hidden])")
    page.focus("#fit-magnitude")
    for key in ["+", "+", *["-"] * 12, *["ArrowRight"] * 30]:
        page.keyboard.press(key)
    ticks = page.locator("#fit-magnitude .grid text").all_text_contents()
    assert "0.1" in ticks and "10" in ticks and len(ticks) < 40  # the whole band, no further
    page.keyboard.press("+")
    zoomed = page.locator("#fit-magnitude .grid text").all_text_contents()
    assert "10" in zoomed and "0.1" not in zoomed  # zoomed in at the right end of the data
    page.keyboard.press("0")
    assert page.problems == []


def test_a_fixed_parameter_shows_as_fixed(page: Any) -> None:
    page.click("#tab-identify")
    page.set_input_files("#file", str(EXAMPLE))
    page.fill("#fixed", "beta2=4")
    page.select_option("#intervals", "wald")
    page.click("#run")
    page.wait_for_function(
        "document.querySelector('#solutions tr[data-name=beta2] td:nth-child(3)')"
        "?.textContent === 'fixed'"
    )
    cells = page.locator("#solutions table").first.locator("tr[data-name=beta2] td")
    assert cells.all_text_contents()[1:] == ["fixed", "fixed", "fixed"]
    page.fill("#fixed", "")
    page.select_option("#intervals", "profile")

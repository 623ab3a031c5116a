"""A real browser (Playwright driving Debian's Chromium) operates the console: enable, jog +X, see the
feedback readout change, press E-stop, see motion stop and the ES fault lamp lit.

The browser is the system's /usr/bin/chromium, installed by the project's set-up (``apt-get install
chromium``); Playwright never downloads one (``playwright install`` is not run). Screenshots and the
measured E-stop latency go to out/test-artifacts/console/.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(os.environ.get("HEXABAND_TEST_ARTIFACTS", Path(__file__).resolve().parents[2] / "out"
                                / "test-artifacts")) / "console"

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(),
                                reason=f"{CHROMIUM} is absent: install Debian's chromium (apt-get install -y chromium)")
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright Python package is not installed")


@pytest.fixture
def page(server):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=LAUNCH_ARGS, headless=True)
        # bypass_csp: the page forbids eval, which wait_for_function needs; the console itself is unchanged.
        page = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.goto(server.url)
        page.wait_for_selector("#status.on", timeout=10_000)
        page.wait_for_selector('#lamps .lamp[data-axis="0"][data-bit="ES"]')
        yield page
        browser.close()
        assert not errors, errors


def _number(page, selector: str) -> float:
    return float(page.inner_text(selector))


def _lamp(axis: int, bit: str) -> str:
    return f'#lamps .lamp[data-axis="{axis}"][data-bit="{bit}"]'


def test_operator_jogs_and_stops_with_estop(server, page):
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "01-open.png"), full_page=True)
    page.click("#btn-enable")
    page.wait_for_selector(_lamp(0, "enabled") + ".on", timeout=5_000)

    start = _number(page, "#fb-x")
    page.fill("#jog-step", "3")
    page.fill("#jog-speed", "20")
    page.click("#jog-x-plus")
    page.wait_for_function(f"Math.abs(Number(document.getElementById('fb-x').textContent) - {start + 3}) < 0.01",
                           timeout=5_000)
    page.wait_for_function("document.body.dataset.moving === 'false'", timeout=5_000)
    page.screenshot(path=str(ARTIFACTS / "02-jogged.png"), full_page=True)

    # The E-stop stays in view wherever the page is scrolled.
    page.evaluate("window.scrollTo(0, document.body.scrollHeight)")
    box = page.locator("#btn-estop").bounding_box()
    assert box is not None and 0 <= box["y"] and box["y"] + box["height"] <= 1000
    page.evaluate("window.scrollTo(0, 0)")

    # A long jog (40 mm at 20 mm/s), stopped by the E-stop half-way.
    page.fill("#jog-step", "40")
    before = _number(page, "#fb-x")
    page.click("#jog-x-plus")
    page.wait_for_function(f"Number(document.getElementById('fb-x').textContent) > {before + 5}", timeout=5_000)
    clicked = time.perf_counter()
    page.click("#btn-estop")
    page.wait_for_selector(_lamp(0, "ES") + ".on", timeout=5_000)
    page.wait_for_function("document.body.dataset.moving === 'false'", timeout=5_000)
    latency = server.console.estop_at - clicked
    stopped = _number(page, "#fb-x")
    time.sleep(0.5)
    assert _number(page, "#fb-x") == pytest.approx(stopped, abs=0.01)      # motion has stopped
    assert before + 5 < stopped < before + 39                               # short of the jog's end
    for axis in range(6):
        assert page.is_visible(_lamp(axis, "ES") + ".on")
        assert not page.is_visible(_lamp(axis, "enabled") + ".on")
    assert "LATCHED" in page.inner_text("#estop-state")
    with server.host.locked():
        state = server.host.controller.state()
    assert not state.moving and all("ES" in f.names for f in state.faults)
    page.screenshot(path=str(ARTIFACTS / "03-estop.png"), full_page=True)
    (ARTIFACTS / "estop_latency.json").write_text(json.dumps(
        {"estop_click_to_twin_estop_s": latency, "what": "Playwright click on #btn-estop to the twin's E-stop "
         "input raised (server clock), one sample"}, indent=2) + "\n")
    assert 0 < latency < 1.0


def test_operator_uses_every_panel(server, page):
    """One page session: terminal, buffer editor, feed override, frames, teach points, limits, the
    triggered scope with its legend and cursors, the event log across a reload, the E-stop preview."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.click("#btn-enable")
    page.wait_for_selector(_lamp(0, "enabled") + ".on", timeout=5_000)

    # Terminal: a query answered with the twin's value, a bad line with its code and text.
    page.fill("#terminal-line", "?APOS(0)")
    page.press("#terminal-line", "Enter")
    page.wait_for_selector("#terminal-out .reply", timeout=5_000)
    assert abs(float(page.inner_text("#terminal-out .reply"))) < 1e-3
    page.fill("#terminal-line", "?NO_SUCH_VAR_XYZ")
    page.press("#terminal-line", "Enter")
    page.wait_for_selector("#terminal-out .err", timeout=5_000)
    assert "?1064" in page.inner_text("#terminal-out .err")

    # Buffer editor: a compile error at its line and column, then a program that runs.
    page.select_option("#buffer-select", "5")
    page.fill("#buffer-text", "GLOBAL INT K\nK = 1 +\n")
    page.click("#btn-buffer-compile")
    page.wait_for_function("document.getElementById('buffer-error').textContent.includes('line 2')", timeout=5_000)
    page.fill("#buffer-text", "GLOBAL INT K\nK = 0\nLOOP 100000\nK = K + 1\nEND\nSTOP\n")
    page.click("#btn-buffer-compile")
    page.wait_for_function("document.getElementById('buffer-error').textContent === 'compiled'", timeout=5_000)
    page.click("#btn-buffer-start")
    page.wait_for_selector('#buffer-states span[data-buffer="5"].running', timeout=5_000)
    page.click("#btn-buffer-stop")
    page.wait_for_selector('#buffer-states span[data-buffer="5"]:not(.running)', timeout=5_000)

    # Feed override, always in the header.
    page.evaluate("const o = document.getElementById('override'); o.value = '50'; "
                  "o.dispatchEvent(new Event('change'))")
    page.wait_for_function("document.getElementById('override-value').textContent.startsWith('50 %')",
                           timeout=5_000)

    # Pivot and work frame: a pivot jog keeps the pivot point still; the tool pose reads in the work frame.
    page.fill("#pivot-z", "80")
    page.click("#btn-frames")
    page.select_option("#jog-frame", "pivot")
    page.fill("#jog-step", "2")
    page.click("#jog-b-plus")
    page.wait_for_function("Math.abs(Number(document.getElementById('cmd-b').textContent) - 2) < 0.01 && "
                           "document.body.dataset.moving === 'false'", timeout=10_000)
    assert abs(_number(page, "#cmd-x")) > 1.0           # the origin moved so that the pivot stayed
    page.select_option("#jog-frame", "base")

    # Teach points: store, list, go to, export.
    page.fill("#teach-name", "tilted")
    page.click("#btn-teach")
    page.wait_for_selector('#teach-list button[data-teach="tilted"]', timeout=5_000)
    with page.expect_download() as download:
        page.click("#btn-teach-export")
    assert "tilted" in Path(download.value.path()).read_text()

    # Limits in view: a bar per band and limit.
    assert page.locator("#limits .bar").count() == 24

    # The scope: a trigger on APOS(0) captures the start of a move; the legend shows live values.
    page.fill("#scope-channels", "APOS(0), band_force(1)")
    page.click("#btn-scope")
    page.wait_for_function("document.querySelector('#scope-legend .legend-item') && "
                           "document.querySelector('#scope-legend .legend-item').textContent.includes('APOS(0) = ')",
                           timeout=5_000)
    assert "—" not in page.inner_text("#scope-legend")
    page.fill("#trig-channel", "APOS(0)")
    page.fill("#trig-level", "1.5")
    page.fill("#trig-pre", "0.3")
    page.fill("#trig-post", "0.5")
    page.click("#btn-arm")
    page.wait_for_function("document.getElementById('trig-state').dataset.state === 'armed'", timeout=5_000)
    page.evaluate("document.getElementById('override').value = '100'; "
                  "document.getElementById('override').dispatchEvent(new Event('change'))")
    page.fill("#move-x", "6")
    page.select_option("#move-frame", "absolute")
    page.fill("#move-z", "-600")
    page.wait_for_selector("#btn-move:not([disabled])", timeout=5_000)
    page.click("#btn-move")
    page.wait_for_function("document.getElementById('trig-state').dataset.state === 'captured'", timeout=10_000)
    box = page.locator("#scope-plot .u-over").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.2, box["y"] + box["height"] / 2)
    page.keyboard.down("Shift")
    page.mouse.click(box["x"] + box["width"] * 0.8, box["y"] + box["height"] / 2)
    page.keyboard.up("Shift")
    assert "Δt = " in page.inner_text("#scope-cursors")
    page.screenshot(path=str(ARTIFACTS / "04-panels.png"), full_page=True)

    # The event log survives a reload; under a latched E-stop the preview refuses.
    page.reload()
    page.wait_for_selector("#status.on", timeout=10_000)
    page.wait_for_function("document.getElementById('log').textContent.includes('teach_store')", timeout=5_000)
    page.click("#btn-estop")
    page.wait_for_selector(_lamp(0, "ES") + ".on", timeout=5_000)
    page.fill("#move-x", "1")
    page.wait_for_function("document.getElementById('preview').textContent.includes('emergency stop latched')",
                           timeout=5_000)
    page.wait_for_function("document.getElementById('log').textContent.includes('fault')", timeout=5_000)

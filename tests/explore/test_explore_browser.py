"""``vsmlab explore`` in a real browser: the test starts the server on 127.0.0.1, drives the page with Playwright
on the system's Chromium (Debian: ``apt-get install chromium``; Playwright's own browser download is not
used), drags the end-effector, clicks a pose, moves a geometry and a preload slider, types a pose outside the
workspace, downloads the numbers, and checks that what the page shows is the library's for that pose and
geometry.  Screenshots and the measured latencies go into the test's temporary folder.

Without Chromium (or Playwright) the test is skipped, saying why, except under CI (the ``CI`` environment
variable set, as ``.ci/run`` does): there a missing browser is a failure.
"""

from __future__ import annotations

import html
import json
import os
import shutil
import time
from pathlib import Path

import pytest

import vsmlab
from vsmlab.analysis import configure, stiffness_range

IN_CI = bool(os.environ.get("CI"))
CHROMIUM = shutil.which("chromium") or next((p for p in ("/usr/bin/chromium", "/usr/bin/chromium-browser")
                                             if os.path.exists(p)), None)

#: data coordinates -> page pixels of the map (the Bokeh plot named "map").
TO_PIXELS = """([x, y]) => {
  const p = Bokeh.documents[0].get_model_by_name("map");
  const v = Bokeh.index.find_one(p);
  const r = v.el.getBoundingClientRect();
  return [r.left + v.frame.x_scale.compute(x), r.top + v.frame.y_scale.compute(y)];
}"""


def _need(what: str, missing: bool, how: str):
    if missing:
        reason = f"{what} is not available ({how}); the explorer's browser test cannot run"
        if IN_CI:
            pytest.fail(reason + " -- and CI is set, where it must run: .ci/run installs chromium")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    _need("the playwright package", sync_playwright is None, 'pip install "vsmlab[test]"')
    _need("Chromium", CHROMIUM is None, "Debian: apt-get install chromium")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                               args=["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
                                     "--disable-background-networking", "--disable-component-update"])
        yield b
        b.close()


class Page:
    """The explorer's page: its numbers (exact ``data-value`` attributes) and its map's pixels."""

    def __init__(self, page):
        self.page = page

    def value(self, key: str) -> float:
        return float(self.page.locator(f'[data-key="{key}"]').first.get_attribute("data-value"))

    def error(self) -> str:
        loc = self.page.locator('[data-key="error"]')
        return html.unescape(loc.first.inner_text()) if loc.count() else ""

    def pixels(self, x: float, y: float):
        return self.page.evaluate(TO_PIXELS, [x, y])

    def wait_change(self, key: str, old: float, t0: float, timeout: float = 20.0) -> float:
        """Poll until ``key`` differs from ``old``; the seconds since ``t0``."""
        while True:
            v = self.value(key)
            if v != old:
                return time.perf_counter() - t0
            if time.perf_counter() - t0 > timeout:
                raise AssertionError(f"{key} still {old} after {timeout} s; page error: {self.error()!r}")
            time.sleep(0.005)


def _check_numbers(p: Page, design_id: str, solution=(1, 1, 1, 1)):
    """The page's numbers at its pose and geometry equal the library's."""
    r, l, e, x, y = (p.value(k) for k in ("r", "l", "e", "x", "y"))
    cfg = configure(vsmlab.design(design_id, r=r, l=l, e=e), [[x, y]], solution, strict=True)
    rng = stiffness_range(cfg)
    assert p.value("lndet_min") == rng.minimum.lndet[0]
    assert p.value("lndet_max") == rng.maximum.lndet[0]
    assert p.value("sv") == rng.sv[0]
    assert p.value("condition_index") == cfg.condition[0]
    assert p.value("K_max_xy") == rng.maximum.K[0, 0, 1]
    for c, t in zip(cfg.mechanism.actuated, rng.minimum.torque[0]):
        assert p.value(f"cap.{c.label}") == c.joint.torque_capacity() and abs(t) <= 1e-9  # no load, no preload
    return (r, l, e), (x, y)


def test_the_page_in_a_browser(browser, explorer_server, tmp_path, run_cli):
    server = explorer_server("4R^RR")
    context = browser.new_context(viewport={"width": 1480, "height": 960}, accept_downloads=True)
    outside = []

    def offline(route):  # the page must work without network: anything not on 127.0.0.1 is refused
        outside.append(route.request.url)
        route.abort()

    context.route(lambda url: not url.startswith(("http://127.0.0.1", "ws://127.0.0.1")), offline)
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    p = Page(page)
    latency = {}

    t0 = time.perf_counter()
    page.goto(server.url)
    page.wait_for_selector('[data-key="lndet_max"]', timeout=60_000)
    latency["first view s"] = time.perf_counter() - t0
    page.wait_for_timeout(300)
    page.screenshot(path=tmp_path / "first.png")
    _check_numbers(p, "4R^RR")
    assert (p.value("r"), p.value("l"), p.value("e")) == (0.5, 0.25, 0.5)

    # drag the end-effector from where it is to (0.12, 0.06)
    x0, y0 = p.value("x"), p.value("y")
    sx, sy = p.pixels(x0, y0)
    tx, ty = p.pixels(0.12, 0.06)
    page.mouse.move(sx, sy)
    page.mouse.down()
    for k in range(1, 13):
        page.mouse.move(sx + (tx - sx) * k / 12, sy + (ty - sy) * k / 12)
        page.wait_for_timeout(15)
    page.mouse.up()
    deadline = time.perf_counter() + 20
    while abs(p.value("x") - 0.12) > 2e-3 or abs(p.value("y") - 0.06) > 2e-3:
        assert time.perf_counter() < deadline, f"the drag did not arrive: ({p.value('x')}, {p.value('y')})"
        page.wait_for_timeout(20)
    page.wait_for_timeout(300)
    page.screenshot(path=tmp_path / "after_drag.png")
    _check_numbers(p, "4R^RR")

    # click a pose: the latency of a pose change, browser to browser
    times = []
    for target in ((-0.1, 0.04), (0.05, -0.15), (0.0, 0.1)):
        old, old_update = p.value("x"), p.value("update_ms")
        t0 = time.perf_counter()
        page.mouse.click(*p.pixels(*target))
        times.append(p.wait_change("x", old, t0))
        p.wait_change("update_ms", old_update, t0)  # the status line, drawn a frame later
        assert (p.value("x"), p.value("y")) == pytest.approx(target, abs=2e-3)
        _check_numbers(p, "4R^RR")
    latency["pose change s (click to new numbers)"] = times
    latency["pose compute ms (server)"] = p.value("pose_ms")

    # the r slider, one step right: a new map and the pose at the new geometry
    r_handle = page.locator(".noUi-handle").nth(0)
    times, server_ms, map_ms = [], [], []
    for _ in range(3):
        old, old_update = p.value("r"), p.value("update_ms")
        r_handle.focus()
        t0 = time.perf_counter()
        page.keyboard.press("ArrowRight")
        times.append(p.wait_change("r", old, t0))
        p.wait_change("update_ms", old_update, t0)
        server_ms.append(p.value("update_ms"))
        map_ms.append(p.value("map_ms"))
        assert p.value("r") == pytest.approx(old + 0.005, abs=1e-12)
    page.wait_for_timeout(300)
    page.screenshot(path=tmp_path / "after_geometry.png")
    (r, l, e), (x, y) = _check_numbers(p, "4R^RR")
    assert (r, l, e) == (pytest.approx(0.515), 0.25, 0.5)
    latency["geometry change s (key to new numbers)"] = times
    latency["geometry change ms (server: map + pose)"] = server_ms
    latency["map compute ms (server)"] = map_ms

    # a preload slider: its value moves within its range, ln det between the min and the max
    u_handle = page.locator(".noUi-handle").nth(3)
    old = p.value("u1")
    u_handle.focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    p.wait_change("u1", old, time.perf_counter())
    page.wait_for_timeout(300)
    page.screenshot(path=tmp_path / "after_preload.png")
    assert p.value("u1") > old and p.value("lndet_min") < p.value("lndet") < p.value("lndet_max")

    # a pose outside the workspace: the command line's message in the page, and the page goes on
    box = page.locator(".vsm-pose input")
    box.fill("0.9, 0.05")
    box.press("Enter")
    page.wait_for_selector('[data-key="error"]', timeout=20_000)
    _, _, err = run_cli("point", "4R^RR", "--geometry", f"{r!r},{l!r},{e!r}", "--at", "0.9,0.05")
    assert p.error() == err.strip()
    assert (p.value("x"), p.value("y")) == (x, y)  # the last good pose stays
    old = p.value("x")
    page.mouse.click(*p.pixels(0.03, 0.02))
    p.wait_change("x", old, time.perf_counter())
    assert p.error() == ""

    # download the pose's numbers: the same as the page's
    page.locator(".vsm-download-kind select").select_option(label="pose numbers (JSON)")
    page.wait_for_timeout(200)
    with page.expect_download(timeout=20_000) as dl:
        page.locator(".vsm-download button").click()
    data = json.loads(Path(dl.value.path()).read_text(encoding="utf-8"))
    assert dl.value.suggested_filename == "4RhRR_1-1-1-1_pose.json"
    assert data["lndet_max"] == p.value("lndet_max") and data["x"] == p.value("x") and data["r"] == r

    assert outside == [] and errors == []
    (tmp_path / "latency.json").write_text(json.dumps(latency, indent=1) + "\n")
    print("\nexplore latency:", json.dumps(latency), "\nscreenshots:", tmp_path)
    context.close()
    log = server.stop()
    assert "Traceback" not in log, log[-3000:]

"""Take the explorer's screenshots of the user guide (docs/guide/explorer.rst) in headless Chromium.

Run from the repository:  .venv/bin/python docs/screenshots/take_screenshots.py

It starts ``vsmlab explore`` (its own child process, on a free port of 127.0.0.1), drives the page with
Playwright on the system's Chromium (``apt-get install chromium``), as tests/explore/test_explore_browser.py
does, refuses every request that does not go to 127.0.0.1, and writes the PNGs next to this file.  The
screenshots are committed; ``make docs`` does not retake them.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from playwright.sync_api import sync_playwright

HERE = Path(__file__).resolve().parent
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
TO_PIXELS = """([x, y]) => {
  const p = Bokeh.documents[0].get_model_by_name("map");
  const v = Bokeh.index.find_one(p);
  const r = v.el.getBoundingClientRect();
  return [r.left + v.frame.x_scale.compute(x), r.top + v.frame.y_scale.compute(y)];
}"""


def start(*args):
    """``vsmlab explore ARGS --port 0 --no-browser``: (process, URL)."""
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen([sys.executable, "-m", "vsmlab.cli", "explore", "--port", "0", "--no-browser", *args],
                            stdout=subprocess.PIPE, stderr=log, text=True)
    line = []
    t = threading.Thread(target=lambda: line.append(proc.stdout.readline()), daemon=True)
    t.start()
    t.join(90)
    found = re.search(r"(http://127\.0\.0\.1:\d+/)", line[0] if line else "")
    if not found:
        proc.terminate()
        log.seek(0)
        raise SystemExit(f"vsmlab explore printed no URL: {log.read()[-2000:]}")
    return proc, found.group(1)


def main():
    proc, url = start("4R^RR")
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                         args=["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
                                               "--disable-background-networking", "--disable-component-update"])
            context = browser.new_context(viewport={"width": 1480, "height": 960})
            outside = []
            context.route(lambda u: not u.startswith(("http://127.0.0.1", "ws://127.0.0.1")),
                          lambda route: (outside.append(route.request.url), route.abort()))
            page = context.new_page()
            page.goto(url)
            page.wait_for_selector('[data-key="lndet_max"]', timeout=90_000)
            page.wait_for_timeout(800)
            page.screenshot(path=HERE / "explore-first.png")

            def value(key):
                return float(page.locator(f'[data-key="{key}"]').first.get_attribute("data-value"))

            # click a pose in the map, then move the first preload slider to the right
            old = value("x")
            page.mouse.click(*page.evaluate(TO_PIXELS, [0.12, 0.06]))
            while value("x") == old:
                page.wait_for_timeout(20)
            u_handle = page.locator(".noUi-handle").nth(3)
            old = value("u1")
            u_handle.focus()
            for _ in range(25):
                page.keyboard.press("ArrowRight")
            while value("u1") == old:
                page.wait_for_timeout(20)
            page.wait_for_timeout(800)
            page.screenshot(path=HERE / "explore-pose-preload.png")

            # a pose outside the workspace: the command line's one-line message in the page
            box = page.locator(".vsm-pose input")
            box.fill("0.9, 0.05")
            box.press("Enter")
            page.wait_for_selector('[data-key="error"]', timeout=20_000)
            page.wait_for_timeout(500)
            page.screenshot(path=HERE / "explore-error.png")
            browser.close()
            if outside:
                raise SystemExit(f"the page asked for addresses off this machine: {outside}")
    finally:
        proc.terminate()
        proc.wait(10)
    for name in ("explore-first.png", "explore-pose-preload.png", "explore-error.png"):
        print(HERE / name)


if __name__ == "__main__":
    main()

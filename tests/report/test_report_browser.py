"""report.html in a real browser: headless Chromium prints it to PDF with every table column on the page, and
at a 900 px window the page itself never needs to scroll sideways (wide tables scroll in their own box).

Needs the ``chromium`` and ``pdftotext`` binaries (Debian: ``apt-get install chromium poppler-utils``; ``.ci/run``
installs them); without them the tests are skipped, saying so, except under CI (the ``CI`` environment
variable, which ``.ci/run`` sets), where a missing binary fails them.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import subprocess

import pytest

from vsmlab.report import write_report

CHROMIUM = shutil.which("chromium")
PDFTOTEXT = shutil.which("pdftotext")
IN_CI = bool(os.environ.get("CI"))


def _need(binary, reason):
    """Skip without ``binary`` (saying why), but fail under CI, where .ci/run installs it."""
    if binary is None:
        if IN_CI:
            pytest.fail(reason + " -- and CI is set, where it must run: .ci/run installs it")
        pytest.skip(reason)


@pytest.fixture(autouse=True)
def _chromium_available():
    _need(CHROMIUM, "no chromium binary on PATH: install Chromium (Debian: apt-get install chromium "
                    "poppler-utils) to check report.html in a real browser; CI installs it")


#: Flags of a quiet, self-contained headless run (no network, no first-run or sync machinery).
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WINDOW = 900


def _chromium(tmp_path, *args, timeout=90):
    profile = tmp_path / "chromium-profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True,
                          text=True, timeout=timeout, check=False)


def _squeeze(text: str) -> str:
    return re.sub(r"\s+", "", text)


def _header_rows(page: str) -> list:
    """The header cells of every table of the HTML page that has a header row (<thead>), as texts."""
    rows = []
    for head in re.findall(r"<thead>(.*?)</thead>", page, flags=re.S):
        cells = re.findall(r"<th[^>]*>(.*?)</th>", head, flags=re.S)
        rows.append([html.unescape(re.sub(r"<[^>]+>", "", c)).strip() for c in cells])
    return rows


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    # a coarse grid and coarse maps: the layout does not depend on the numbers
    return write_report(tmp_path_factory.mktemp("report"), resolution=21, figure_cells=40)


def test_printed_report_has_every_table_column_on_the_page(report, tmp_path):
    _need(PDFTOTEXT, "no pdftotext binary on PATH (Debian: apt-get install poppler-utils)")
    pdf = tmp_path / "report.pdf"
    proc = _chromium(tmp_path, "--no-pdf-header-footer", f"--print-to-pdf={pdf}", report.html.as_uri())
    assert pdf.is_file() and pdf.stat().st_size > 10_000, proc.stderr[-2000:]
    # raw order: the text in the order the page paints it, one page per form feed; content cut off at the
    # right edge of a page is not in the PDF at all
    text = subprocess.run([PDFTOTEXT, "-raw", str(pdf), "-"], capture_output=True, text=True, check=True,
                          timeout=60).stdout
    pages = [_squeeze(p) for p in text.split("\f")]
    page = report.html.read_text(encoding="utf-8")
    heads = _header_rows(page)
    table1 = heads[0]
    assert table1[:2] == ["design", "numbers"] and table1[-1] == "mean" and len(table1) == 19
    # Table 1 of geometry A: heading, every column header up to "mean", then its first row, on one page
    first = [k for k, p in enumerate(pages) if "GeometryA:" in p]
    assert first, "no heading 'Geometry A' in the PDF"
    p = pages[first[0]]
    at = p.index("GeometryA:")
    header = "".join(_squeeze(c) for c in table1)
    assert header in p[at:], f"Table 1's header is cut on its page: {p[at:at + 300]!r}"
    assert "paper(asprinted)" in p[p.index(header, at):], "the first row of Table 1 is not on its page"
    # every table: all of its column headers, in order, somewhere in the document
    whole = "".join(pages)
    for cells in heads:
        assert "".join(_squeeze(c) for c in cells) in whole, f"a column of the table {cells} is cut off"
    # no heading left alone at the foot of a page: every section heading has text after it on its page
    for level, heading in re.findall(r"<h([23])>(.*?)</h\1>", page):
        h = _squeeze(html.unescape(heading))
        where = [q for q in pages if h in q]
        assert where, f"heading {heading!r} missing from the PDF"
        assert any(len(q) - (q.index(h) + len(h)) > 40 for q in where), f"heading {heading!r} ends a page"


def test_page_fits_a_900_px_window(report, tmp_path):
    # the report itself has no script (it is self-contained and inert); a copy gets one that measures the
    # layout once loaded and writes it into the DOM that --dump-dom prints
    probe = tmp_path / "probe.html"
    script = ('<script>addEventListener("load", () => { const d = document.documentElement; '
              'document.body.dataset.fit = [d.scrollWidth, d.clientWidth].join(","); });</script>')
    probe.write_text(report.html.read_text(encoding="utf-8").replace("</body>", script + "</body>"),
                     encoding="utf-8")
    proc = _chromium(tmp_path, f"--window-size={WINDOW},1200", "--dump-dom", probe.as_uri())
    found = re.search(r'data-fit="(\d+),(\d+)"', proc.stdout)
    assert found, proc.stderr[-2000:]
    scroll, client = map(int, found.groups())
    assert client <= WINDOW and scroll <= client, f"the page is {scroll} px wide in a {client} px window"


def _printed_pages(report, tmp_path) -> list:
    """The report printed by Chromium to PDF, as the raw text of each page (pdftotext -raw)."""
    _need(PDFTOTEXT, "no pdftotext binary on PATH (Debian: apt-get install poppler-utils)")
    pdf = tmp_path / "report.pdf"
    proc = _chromium(tmp_path, "--no-pdf-header-footer", f"--print-to-pdf={pdf}", report.html.as_uri())
    assert pdf.is_file() and pdf.stat().st_size > 10_000, proc.stderr[-2000:]
    text = subprocess.run([PDFTOTEXT, "-raw", str(pdf), "-"], capture_output=True, text=True, check=True,
                          timeout=60).stdout
    return text.split("\f")


def test_print_layout_holds(report, tmp_path):
    pages = _printed_pages(report, tmp_path)
    lines = [line.strip() for p in pages for line in p.splitlines()]
    page = report.html.read_text(encoding="utf-8")
    # Table 1's solution headers each on one line: the header row reads "design numbers 1-1-1-1 ... mean" in
    # one printed line, and no header is split after a hyphen ("1-1-1-" over "1")
    solutions = _header_rows(page)[0][2:-1]
    assert solutions[0] == "1-1-1-1" and len(solutions) == 16
    row = " ".join(["design", "numbers", *solutions, "mean"])
    assert row in lines, f"Table 1's header row is not one printed line: {[ln for ln in lines if 'design' in ln][:3]}"
    assert not any(re.fullmatch(r"(\d-)+", a) and re.match(r"\d\b", b) for a, b in zip(lines, lines[1:])), \
        "a solution header is split after a hyphen"
    # the screen's hint needs a mouse: not printed (it is in the page, for the screen), its print wording is
    assert "hover a cell" in page
    assert not any("hover" in ln.lower() for ln in lines), "a hover hint is printed"
    assert any("the largest differences are listed after the tables" in ln for ln in " ".join(lines).split("\n"))

    # the figures fill their pages: the overview and the base geometry share one, Figure 4 and the sv maps
    # the next (before, Figure 4 stood alone on a page two-thirds blank)
    def page_of(text):
        found = [k for k, p in enumerate(pages) if text in p]
        assert found, f"{text!r} not in the PDF"
        return found[0]

    assert page_of("The six designs (the paper's Figure 1)") == page_of("Base geometry (the paper's Figure 3)")
    assert page_of("Figure 4: minimised and maximised") == page_of("Stiffness variation sv of every design")

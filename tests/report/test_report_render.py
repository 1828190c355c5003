"""Tests of the report's content: the document (vsmlab.report.build_document) and its Markdown and HTML
renderings (vsmlab.report.render_markdown, render_html) as written by write_report."""

from __future__ import annotations

import base64
import html
import io
import math
import re
from collections import Counter
from html.parser import HTMLParser
from importlib import resources

import numpy as np
import pytest
from PIL import Image

from vsmlab.analysis import DIFF_THRESHOLD, OURS_CONSISTENT, OURS_PAPER, PAPER_SOURCE
from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES
from vsmlab.report import build_document, render_html, render_markdown, write_report
from vsmlab.report._document import Cell, Definitions, Document, Figure, ItemList, Paragraph, Row, Section, Span, Table
from vsmlab.report._render import CSS_FILE, md_escape

RES = 21  # fast; the report's logic does not depend on the resolution


# --------------------------------------------------------------------------------------------------
# one real report for the module
# --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return write_report(tmp_path_factory.mktemp("report"), resolution=RES, figure_cells=60)  # coarse maps: fast


@pytest.fixture(scope="module")
def html_text(result):
    return result.html.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def md_text(result):
    return result.markdown.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def document(result):
    """A document of the report's results, with one figure, at a fixed date."""
    figure = Figure("A figure: K_x", "caption with K_x", result.figures[0])
    return build_document(resolution=result.resolution, tables=result.tables, paper=result.paper,
                          conclusions=result.conclusions, differences=result.differences,
                          net_forces=result.net_forces, figures=(figure,), timings=result.timings,
                          total_seconds=result.total_seconds, date="2000-01-02 03:04")


class _Tables(HTMLParser):
    """Collects every <table> with the text of the <h3> before it; cells as (text, class)."""

    def __init__(self):
        super().__init__()
        self.heading, self.in_h3, self.tables = "", False, []
        self.row, self.cell, self.cell_class = None, None, ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "h3":
            self.in_h3, self.heading = True, ""
        elif tag == "table":
            self.tables.append((self.heading, []))
        elif tag == "tr":
            self.row = []
        elif tag in ("td", "th"):
            self.cell, self.cell_class = "", a.get("class") or ""

    def handle_endtag(self, tag):
        if tag == "h3":
            self.in_h3 = False
        elif tag in ("td", "th") and self.cell is not None:
            self.row.append((self.cell.strip(), self.cell_class))
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.tables[-1][1].append(self.row)
            self.row = None

    def handle_data(self, data):
        if self.in_h3:
            self.heading += data
        if self.cell is not None:
            self.cell += data


def _html_table1(html_text, g):
    p = _Tables()
    p.feed(html_text)
    found = [rows for heading, rows in p.tables if heading.startswith(f"Geometry {g}:")]
    assert found, f"no Table 1 of geometry {g} in the HTML"
    return found[0]  # the first table under the heading is Table 1, the second the workspace sizes


def _sources(result):
    return ((PAPER_SOURCE, result.paper, 2), (OURS_CONSISTENT, result.tables["consistent"], 3),
            (OURS_PAPER, result.tables["paper"], 3))


def _marked(result, g, source, design_id, solution, value):
    if source == PAPER_SOURCE:
        return False
    return abs(value - result.paper[g].cell(design_id, solution).wssm) > DIFF_THRESHOLD


def _md_headings(text):
    return [(len(m.group(1)), m.group(2)) for m in re.finditer(r"(?m)^(#{1,3}) (.+)$", text)]


def _html_headings(text):
    return [(int(m.group(1)), html.unescape(m.group(2))) for m in re.finditer(r"<h([1-3])>(.*?)</h\1>", text)]


# --------------------------------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------------------------------
def test_html_is_self_contained(result, html_text):
    assert not re.search(r"(?i)https?://", html_text)
    assert not re.search(r"(?i)<script|<link|@import|url\(|<iframe|<object|<embed", html_text)
    srcs = re.findall(r"""(?i)\bsrc\s*=\s*["']([^"']*)["']""", html_text)
    assert len(srcs) == len(result.figures)
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        with Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1], validate=True))) as im:
            assert im.format == "PNG" and im.size[0] > 300
    assert not re.search(r"(?i)\bhref\s*=", html_text)


def test_html_inlines_the_style_sheet(html_text):
    css = resources.files("vsmlab.report").joinpath("templates", CSS_FILE).read_text(encoding="utf-8")
    assert "td.diff" in css and "http" not in css
    style = html_text.split("<style>", 1)[1].split("</style>", 1)[0]
    assert css.strip() in style
    assert html_text.count("<style>") == 1


def test_html_embeds_the_saved_figures(result, html_text):
    for p in result.figures:
        assert base64.b64encode(p.read_bytes()).decode("ascii") in html_text


@pytest.mark.parametrize("g", list(PAPER_GEOMETRIES))
def test_html_contains_every_table_cell(result, html_text, g):
    rows = _html_table1(html_text, g)
    header = [text for text, _ in rows[0]]
    assert header[:2] == ["design", "numbers"] and header[-1] == "mean" and len(header) == 2 + 16 + 1
    checked = 0
    for source, tables, nd in _sources(result):
        tab = tables[g]
        for d in DESIGN_IDS:
            match = [r for r in rows[1:] if r[0][0].split()[-1] == d and r[1][0] == source]
            assert len(match) == 1, (g, source, d)
            cells = match[0][2:]
            drows = [r for r in tab.rows if r.design == d]
            for i, row in enumerate(drows):
                text, cls = cells[i]
                assert text == f"{row.wssm:.{nd}f}", (g, source, d, row.solution)
                assert ("diff" in cls) == _marked(result, g, source, d, row.solution, row.wssm)
                checked += 1
            assert all(text == "-" for text, _ in cells[len(drows):-1])
            assert cells[-1][0] == f"{np.mean([r.wssm for r in drows]):.{nd}f}"
    assert checked == 3 * 40


def test_html_lists_the_largest_differences(result, html_text):
    for source in (OURS_CONSISTENT, OURS_PAPER):
        worst = [d for d in result.differences if d.source == source][0]
        assert all(abs(worst.delta) >= abs(d.delta) for d in result.differences if d.source == source)
        assert f"<td>{worst.delta:+.3f}</td>" in html_text


def test_html_has_errata_versions_settings_and_net_force(result, html_text):
    import matplotlib
    import scipy
    for heading in ("Errata", "design conclusions", "Net force", "Figures", "Settings", "Versions", "Wall time"):
        assert heading in html_text
    assert np.__version__ in html_text and scipy.__version__ in html_text and matplotlib.__version__ in html_text
    assert f"{math.log((3 * math.pi ** 2 - 5) / 5):.4f}" in html_text  # erratum 1, computed from the law
    for f in result.net_forces:
        assert f"<td>{f.mean:.4g}</td><td>{f.median:.4g}</td><td>{f.max:.4g}</td>" in html_text


# --------------------------------------------------------------------------------------------------
# Markdown
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("g", list(PAPER_GEOMETRIES))
def test_markdown_has_the_tables(result, md_text, g):
    section = md_text.split(f"### Geometry {g}:", 1)[1].split("###", 1)[0]
    lines = [ln for ln in section.splitlines() if ln.startswith("| ")]
    for source, tables, nd in _sources(result):
        for d in DESIGN_IDS:
            esc = md_escape(d)
            match = [ln for ln in lines if ln.startswith(f"| {esc} | {source} |")]
            assert len(match) == 1, (g, source, d)
            cells = [c.strip() for c in match[0].strip("|").split(" | ")][2:]
            for i, row in enumerate(r for r in tables[g].rows if r.design == d):
                want = f"{row.wssm:.{nd}f}"
                bold = _marked(result, g, source, d, row.solution, row.wssm)
                assert cells[i] == (f"**{want}**" if bold else want)


def test_markdown_links_the_figures(result, md_text):
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md_text)
    assert sorted(links) == sorted(p.name for p in result.figures)
    for name in links:
        assert (result.out_dir / name).is_file()


def test_md_escape():
    assert md_escape("a|b*c_d") == "a\\|b\\*c\\_d"
    assert md_escape("R^2RR+R^RR") == "R^2RR+R^RR"


# --------------------------------------------------------------------------------------------------
# one document, two renderings
# --------------------------------------------------------------------------------------------------
def test_both_files_have_the_same_headings_in_the_same_order(md_text, html_text):
    md, ht = _md_headings(md_text), _html_headings(html_text)
    assert md == ht
    assert [h for level, h in md if level == 2] == [
        "Summary", "Table 1: wssm, the paper's and ours", "Table 1 under a load", "3-DOF: a platform with orientation",
        "Errata (SPEC section 9) and what they change",
        "The paper's design conclusions, checked", "Net force left by the paper's preload", "Figures", "Settings",
        "Versions", "Wall time"]


def test_both_renderings_of_one_document_have_its_headings(document):
    md, ht = render_markdown(document), render_html(document)
    want = [(1, document.title)] + document.headings()
    assert _md_headings(md) == _html_headings(ht) == want
    assert "(3, 'A figure: K_x')" in str(want)
    assert "2000-01-02 03:04" in md and "2000-01-02 03:04" in ht
    assert not re.search(r"(?i)https?://", ht)
    assert render_markdown(document) == md and render_html(document) == ht  # deterministic


def test_every_number_of_the_markdown_is_in_the_html(document):
    """Markdown shows the workspace sizes compactly (four columns); otherwise the numbers are the same."""
    md, ht = render_markdown(document), render_html(document)
    text = html.unescape(re.sub(r"<[^>]+>", " ", ht.split("</style>", 1)[1]))
    numbers = re.compile(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?")
    in_md, in_html = Counter(numbers.findall(md)), Counter(numbers.findall(text))
    assert not in_md - in_html
    sizes = re.compile(r"\d+ / \d\.\d{4}")
    assert not Counter(sizes.findall(md)) - Counter(sizes.findall(text))
    assert len(sizes.findall(md)) < len(sizes.findall(text))
    assert not (in_html - in_md) - Counter(n for s in sizes.findall(text) for n in numbers.findall(s))


def test_the_renderers_are_generic():
    doc = Document("T", (Span("intro "), Span("x_y", "code")), (
        Section("S", (
            Paragraph((Span("a|b "), Span("c|d", escape=False), Span(" md", only="md"), Span(" html", only="html"))),
            ItemList(((Span("one"),), (Span("two", "strong"),)), ordered=True),
            Table((Cell((Span("k"),)), Cell((Span("1"),)), Cell((Span("2"),)), Cell((Span("3"),))),
                  (Row((Cell((Span("a_b"),)), Cell((Span("1.0"),), marked=True, title="t"))),
                   Row((Cell((Span("c"),)), Cell((Span("1"),)), Cell((Span("2"),)), Cell((Span("3"),))))),
                  left=1, compact=1),
            Definitions((("key", (Span("v_1"),)), ("raw", (Span("v_2", escape=False),)))),
        ), (Section("Sub", (Paragraph((Span("end"),)),)),)),
    ))
    md = render_markdown(doc)
    assert md == ("# T\n\nintro `x_y`\n\n## S\n\na\\|b c|d md\n\n1. one\n2. **two**\n\n"
                  "| k | 1 | ... |\n|---|---|---|\n| a\\_b | **1.0** | |\n| c | 1 | ... |\n\n"
                  "- key: v\\_1\n- raw: v_2\n\n### Sub\n\nend\n")
    ht = render_html(doc)
    assert "<p>a|b c|d html</p>" in ht and "<ol>\n<li>one</li>\n<li><strong>two</strong></li>\n</ol>" in ht
    assert '<tr><td class="l">a_b</td><td class="diff" title="t">1.0</td><td>-</td><td>-</td></tr>' in ht
    assert "<h3>Sub</h3>" in ht and "<code>x_y</code>" in ht and " md<" not in ht

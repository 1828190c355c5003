"""Tests of the reproduction report (vsmlab.report) and `vsmlab reproduce` (vsmlab.cli_report)."""

from __future__ import annotations

import base64
import dataclasses
import io
import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vsmlab.report import _report as report
from vsmlab.cli import main
from vsmlab.model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, design
from vsmlab.analysis import StiffnessTable
from vsmlab.analysis import stiffness_range
from vsmlab.analysis import workspace

DATA = Path(__file__).parent / "data"
RES = 21  # fast; the report's logic does not depend on the resolution


# --------------------------------------------------------------------------------------------------
# one real report for the module
# --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return report.write_report(tmp_path_factory.mktemp("report"), resolution=RES)


@pytest.fixture(scope="module")
def html_text(result):
    return result.html.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def md_text(result):
    return result.markdown.read_text(encoding="utf-8")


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
    return ((report.PAPER_SOURCE, result.paper, 2), (report.OURS_CONSISTENT, result.tables["consistent"], 3),
            (report.OURS_PAPER, result.tables["paper"], 3))


def _marked(result, g, source, design_id, solution, value):
    if source == report.PAPER_SOURCE:
        return False
    return abs(value - result.paper[g].cell(design_id, solution).wssm) > report.DIFF_THRESHOLD


# --------------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------------
def test_result_lists_the_files(result):
    assert result.markdown.name == "report.md" and result.markdown.is_file()
    assert result.html.name == "report.html" and result.html.is_file()
    assert {p.name for p in result.figures} == {"figure4.png", "design_overview.png", "base_geometry.png",
                                               f"sv_maps_{report.SV_MAP_GEOMETRY}.png"}
    for p in result.figures:
        assert p.parent == result.out_dir
        with Image.open(p) as im:
            im.verify()
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 200
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.resolution = 3


def test_timings_cover_every_step(result):
    names = [name for name, _ in result.timings]
    assert sum(name.startswith("Table 1") for name in names) == 4
    for word in ("net force", "Figure 4", "design overview", "sv maps", "write report"):
        assert any(word in name for name in names), word
    seconds = np.array([t for _, t in result.timings])
    assert np.all(seconds >= 0) and result.total_seconds >= seconds.sum() * 0.999


def test_four_tables_are_computed_at_the_resolution(result):
    for space in ("consistent", "paper"):
        for g, geometry in PAPER_GEOMETRIES.items():
            t = result.tables[space][g]
            assert isinstance(t, StiffnessTable)
            assert t.preload_space == space and t.resolution == RES and t.geometry == geometry
            assert len(t.rows) == sum(2 ** DESIGNS[d].n_legs for d in DESIGN_IDS)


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
    for source in (report.OURS_CONSISTENT, report.OURS_PAPER):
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
            esc = report._md_escape(d)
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


# --------------------------------------------------------------------------------------------------
# the paper's table and the comparison
# --------------------------------------------------------------------------------------------------
def test_packaged_paper_table_is_the_reference_copy():
    ref = json.loads((DATA / "table1_paper.json").read_text())
    tabs = report.paper_table1()
    assert list(tabs) == [g["name"] for g in ref["geometries"]] == list(PAPER_GEOMETRIES)
    for g in ref["geometries"]:
        t = tabs[g["name"]]
        assert t.geometry == PAPER_GEOMETRIES[g["name"]]
        assert [(r.design, r.solution, r.wssm) for r in t.rows] == [
            (r["design"], tuple(r["solution"]), r["wssm"]) for r in g["rows"]]
        assert all(math.isnan(r.area) for r in t.rows)


def _table_with(table, design_id, *, wssm=None, area=None):
    """A copy of a table with one design's cells changed: wssm/area are functions (solution, value) -> value."""
    rows = []
    for r in table.rows:
        if r.design == design_id:
            r = dataclasses.replace(r, wssm=r.wssm if wssm is None else wssm(r.solution, r.wssm),
                                    area=r.area if area is None else area(r.solution, r.area))
        rows.append(r)
    return dataclasses.replace(table, rows=tuple(rows))


def test_compare_tables_orders_and_marks_differences():
    paper = report.paper_table1()
    rng = np.random.default_rng(0)
    noise = {(r.design, r.solution): float(rng.uniform(-0.04, 0.04)) for r in paper["A"].rows}
    ours = {g: dataclasses.replace(t, rows=tuple(dataclasses.replace(r, wssm=r.wssm + noise[(r.design, r.solution)])
                                                 for r in t.rows)) for g, t in paper.items()}
    ours["B"] = _table_with(ours["B"], "3R^RR", wssm=lambda s, w: w + 0.3 if s == (2, 1, 1) else w)
    diffs = report.compare_tables(ours, paper, source="x")
    assert len(diffs) == 80 and all(d.source == "x" for d in diffs)
    top = diffs[0]
    assert (top.geometry, top.design, top.solution) == ("B", "3R^RR", (2, 1, 1))
    assert top.marked and top.delta == pytest.approx(0.3 + noise[("3R^RR", (2, 1, 1))])
    assert not any(d.marked for d in diffs[1:])
    assert [abs(d.delta) for d in diffs] == sorted((abs(d.delta) for d in diffs), reverse=True)


# --------------------------------------------------------------------------------------------------
# the conclusions are computed
# --------------------------------------------------------------------------------------------------
_AREAS = {"R^2RR+R^RR": 0.50, "2R^2RR": 0.50, "R^R^R+R^RR": 0.51, "2R^R^R": 0.51, "3R^RR": 0.40, "4R^RR": 0.30}


@pytest.fixture
def synthetic():
    """The paper's printed numbers with workspace areas for which every conclusion holds."""
    tabs = report.paper_table1()
    for g in tabs:
        for d, a in _AREAS.items():
            tabs[g] = _table_with(tabs[g], d, area=lambda s, _, a=a: a)
    return tabs


def _verdicts(conclusions, geometry=None):
    return {c.key: c.holds for c in conclusions if geometry is None or c.geometry == geometry}


def test_every_conclusion_holds_on_the_synthetic_tables(synthetic):
    cs = report.check_conclusions(synthetic, source="s")
    assert len(cs) == 1 + 7 * len(synthetic)
    assert all(c.holds is True for c in cs), [(c.key, c.geometry, c.numbers) for c in cs if c.holds is not True]
    assert all(c.source == "s" and c.comparison and c.numbers for c in cs)


def test_area_conclusions_are_not_checkable_without_areas():
    cs = report.check_conclusions(report.paper_table1(), source=report.PAPER_SOURCE)
    none = {(c.key, c.geometry) for c in cs if c.holds is None}
    assert none == {(k, g) for k in ("activated-same-workspace", "4RRR-confined") for g in ("A", "B")}


@pytest.mark.parametrize("key, design_id, change", [
    ("via-independent", "2R^2RR", dict(wssm=lambda s, w: w + 0.1 if s == (2, 2) else w)),
    ("via-spring-law", "R^2RR+R^RR", dict(wssm=lambda s, w: w + 0.02)),
    ("via-twice", "2R^2RR", dict(wssm=lambda s, w: 0.9 * w)),
    ("redundancy-two", "2R^2RR", dict(wssm=lambda s, w: 2.0)),
    ("redundancy-two", "4R^RR", dict(wssm=lambda s, w: 4.0)),
    ("redundancy-one", "R^2RR+R^RR", dict(wssm=lambda s, w: 2.5)),
    ("redundancy-one", "3R^RR", dict(wssm=lambda s, w: 1.0)),
    ("activated-varies-more", "R^R^R+R^RR", dict(wssm=lambda s, w: 1.0)),
    ("activated-same-workspace", "R^R^R+R^RR", dict(area=lambda s, a: 1.2 * a)),
    ("4RRR-confined", "4R^RR", dict(area=lambda s, a: 0.9)),
])
def test_a_changed_value_flips_its_conclusion(synthetic, key, design_id, change):
    changed = dict(synthetic, A=_table_with(synthetic["A"], design_id, **change))
    before = report.check_conclusions(synthetic)
    after = report.check_conclusions(changed)
    geometry = "A, B" if key == "via-independent" else "A"
    assert _verdicts(before, geometry)[key] is True
    assert _verdicts(after, geometry)[key] is False
    assert _verdicts(after, "B") == _verdicts(before, "B")  # geometry B untouched


def test_conclusions_match_a_direct_recomputation(result):
    for space, source in (("consistent", report.OURS_CONSISTENT), ("paper", report.OURS_PAPER)):
        for g in PAPER_GEOMETRIES:
            t = result.tables[space][g]
            mean = {d: np.mean([r.wssm for r in t.rows if r.design == d]) for d in DESIGN_IDS}
            area = {d: np.mean([r.area for r in t.rows if r.design == d]) for d in DESIGN_IDS}
            got = {c.key: c.holds for c in result.conclusions if c.source == source and c.geometry == g}
            assert got["redundancy-two"] == bool(mean["2R^2RR"] > max(mean["2R^R^R"], mean["4R^RR"]))
            assert got["redundancy-one"] == bool(mean["R^2RR+R^RR"] < min(mean["R^R^R+R^RR"], mean["3R^RR"]))
            assert got["activated-varies-more"] == bool(mean["R^R^R+R^RR"] > mean["R^2RR+R^RR"])
            assert got["4RRR-confined"] == bool(area["4R^RR"] < min(area["2R^2RR"], area["2R^R^R"]))
            rel = abs(area["R^R^R+R^RR"] - area["R^2RR+R^RR"]) / area["R^2RR+R^RR"]
            assert got["activated-same-workspace"] == bool(rel <= report.SAME_AREA_RTOL)


def test_a_monkeypatched_table_flips_the_report(result, tmp_path, monkeypatch):
    real = report.stiffness_table

    def lowered(designs, **kw):  # 2R^2RR made the least varying design
        return _table_with(real(designs, **kw), "2R^2RR", wssm=lambda s, w: 0.5)

    monkeypatch.setattr(report, "stiffness_table", lowered)
    monkeypatch.setattr(report, "_draw_figures", lambda out, n, clock: [])
    flipped = report.write_report(tmp_path, resolution=RES)
    for source in (report.OURS_CONSISTENT, report.OURS_PAPER):
        for g in PAPER_GEOMETRIES:
            was = {c.key: c.holds for c in result.conclusions if c.source == source and c.geometry == g}
            now = {c.key: c.holds for c in flipped.conclusions if c.source == source and c.geometry == g}
            assert was["redundancy-two"] is True and now["redundancy-two"] is False
            assert was["via-twice"] is True and now["via-twice"] is False
    html_text = flipped.html.read_text(encoding="utf-8")
    claim = [c for c in flipped.conclusions if c.key == "redundancy-two"][0].claim
    block = html_text.split(claim, 1)[1].split("</table>", 1)[0]
    assert "does not hold" in block and "mean 0.500" in block


# --------------------------------------------------------------------------------------------------
# net force of the paper's preload
# --------------------------------------------------------------------------------------------------
def test_net_force_per_design(result):
    nf = {(f.geometry, f.design): f for f in result.net_forces}
    assert set(nf) == {(g, d) for g in PAPER_GEOMETRIES for d in DESIGN_IDS}
    for (g, d), f in nf.items():
        assert f.solution == (1,) * DESIGNS[d].n_legs and f.points > 0
        if DESIGNS[d].p == 2:  # no preload space: nothing left over
            assert f.max < 1e-9
        else:
            assert 0 < f.median <= f.max and 0 < f.mean <= f.max
    # the same number straight from the library
    r, l, e = PAPER_GEOMETRIES["B"]
    ws = workspace(design("3R^RR", r=r, l=l, e=e), (1, 1, 1), RES)
    rf = np.linalg.norm(stiffness_range(ws.config, space="paper").maximum.residual_force, axis=-1)
    assert nf[("B", "3R^RR")].mean == pytest.approx(np.nanmean(rf), rel=1e-12)
    assert nf[("B", "3R^RR")].max == pytest.approx(np.nanmax(rf), rel=1e-12)


# --------------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------------
def _run(argv) -> int:
    """Exit status of the command line, whether it returns or (argparse) exits."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_cli_reproduce_writes_the_report(tmp_path, capsys):
    out = tmp_path / "new" / "out"
    assert main(["reproduce", "--output", str(out), "--resolution", str(RES)]) == 0
    stdout = capsys.readouterr().out
    assert str(out / "report.html") in stdout and str(out / "report.md") in stdout
    names = {p.name for p in out.iterdir()}
    assert {"report.html", "report.md", "figure4.png", "design_overview.png", "base_geometry.png"} <= names
    assert not [n for n in names if n.startswith(".vsmlab-")]  # no temporary file left


@pytest.mark.parametrize("args, words", [
    (["--resolution", "1"], "resolution"),
    (["--resolution", "x"], "invalid int"),
    (["--output", "FILE"], "not a folder"),
])
def test_cli_reproduce_bad_input_is_one_line(tmp_path, capsys, args, words):
    (tmp_path / "FILE").write_text("keep me")
    args = [str(tmp_path / a) if a == "FILE" else a for a in args]
    if "--output" not in args:
        args += ["--output", str(tmp_path / "out")]
    assert _run(["reproduce", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vsmlab: error:") and words in err
    assert "Traceback" not in err
    assert (tmp_path / "FILE").read_text() == "keep me"
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())

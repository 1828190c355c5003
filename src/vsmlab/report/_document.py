"""The reproduction report as one document: a small tree of frozen dataclasses built from analysis results.

:func:`build_document` turns the computed tables, differences, conclusions, net forces, figures and timings
into a :class:`Document`; :mod:`vsmlab.report._render` writes that one document as Markdown and as HTML, so
the two files always have the same sections, tables and numbers.

The tree
--------
Document    title, introduction, sections
Section     heading, blocks, subsections (one level below)
blocks      Paragraph, ItemList, Table (of Row of Cell), Definitions, Conclusions (of ConclusionGroup), Figure
Span        a run of inline text with a style; the few words that differ between the two renderings (how a
            marked cell looks, a minus sign, a Greek letter) are spans shown in one rendering only

Nothing is typed in by hand: every number is taken from the results at the time the document is built.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import re
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import ClassVar

import numpy as np

from .._shared import solution_text
from ..analysis import (CONDITION_CUTOFF, DIFF_THRESHOLD, OURS_CONSISTENT, OURS_PAPER, PAPER_PROVENANCE,
                        PAPER_SOURCE, Difference, summarise_differences, via_variation)
from ..model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, paper_spring, solutions

__all__ = ["Span", "Paragraph", "ItemList", "Cell", "Row", "Table", "Definitions", "ConclusionGroup",
           "Conclusions", "Figure", "Section", "Document", "LoadedTables", "PlatformTables", "build_document",
           "package_versions", "SPAN_STYLES"]

#: Largest differences listed per source.
_N_LARGEST = 10
#: Styles of a :class:`Span`.
SPAN_STYLES = ("", "em", "strong", "code", "sup", "quote", "small", "mark", "screen", "print")


# --------------------------------------------------------------------------------------------------
# the tree
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Span:
    """A run of inline text.

    Parameters
    ----------
    text : str
        The text, unescaped.
    style : str, optional
        One of :data:`SPAN_STYLES`: ``""`` (plain), ``"em"``, ``"strong"``, ``"code"``, ``"sup"``
        (superscript, ``^text`` in Markdown), ``"quote"`` (in quotation marks), ``"small"`` (small print in
        HTML, plain in Markdown), ``"mark"`` (highlighted in HTML, strong in Markdown), ``"screen"`` (HTML on
        a screen only: not printed) or ``"print"`` (HTML in print only).
    escape : bool, optional
        Escape ``|``, ``*`` and ``_`` in Markdown (default True; code spans are never escaped).  False for
        text that is meant literally, such as ``|ours - paper|`` or a platform name.
    only : {None, "md", "html"}, optional
        Show the span in that rendering only (default both).

    See Also
    --------
    Paragraph, Cell : hold spans.
    """

    text: str
    style: str = ""
    escape: bool = True
    only: str | None = None


def _spans(*parts) -> tuple:
    """Inline content from strings (plain spans) and spans."""
    return tuple(p if isinstance(p, Span) else Span(str(p)) for p in parts)


@dataclass(frozen=True)
class Paragraph:
    """A paragraph.

    Parameters
    ----------
    spans : tuple of Span
        The inline content.
    cls : str, optional
        Presentation class in HTML (``"small"`` for small print).

    See Also
    --------
    Section : holds blocks.
    """

    kind: ClassVar[str] = "paragraph"
    spans: tuple
    cls: str = ""


@dataclass(frozen=True)
class ItemList:
    """A bulleted or numbered list.

    Parameters
    ----------
    items : tuple of tuple of Span
        The inline content of each item.
    ordered : bool, optional
        Numbered (True) or bulleted (False, the default).

    See Also
    --------
    Definitions : a list of named values.
    """

    kind: ClassVar[str] = "list"
    items: tuple
    ordered: bool = False


@dataclass(frozen=True)
class Cell:
    """A table cell.

    Parameters
    ----------
    spans : tuple of Span
        The content.
    marked : bool, optional
        Marked as different from the paper (bold in Markdown, highlighted in HTML).
    title : str, optional
        Tooltip in HTML (e.g. the difference to the paper).

    See Also
    --------
    Row, Table : hold cells.
    vsmlab.analysis.Difference.marked : what marks a cell of Table 1.
    """

    spans: tuple
    marked: bool = False
    title: str = ""


def _cells(*parts) -> tuple:
    """Cells from strings and spans, one cell each."""
    return tuple(Cell(_spans(p)) if not isinstance(p, Cell) else p for p in parts)


@dataclass(frozen=True)
class Row:
    """A table row.

    Parameters
    ----------
    cells : tuple of Cell
        At most as many as the header; missing cells at the end are shown as the table's ``fill``.
    cls : str, optional
        Presentation class in HTML: ``"paper first"`` (the paper's numbers, first row of a design),
        ``"total"`` (a total row).

    See Also
    --------
    Table : holds rows.
    """

    cells: tuple
    cls: str = ""


@dataclass(frozen=True)
class Table:
    """A table with one header row.

    Its cells hold spans; a marked cell is highlighted (bold in Markdown).

    Parameters
    ----------
    header : tuple of Cell
        Column headings, shape (C,).
    rows : tuple of Row
        Each with at most C cells.
    left : int, optional
        The first ``left`` columns hold names (left aligned); the others numbers.
    compact : int or None, optional
        Markdown shows only the first ``compact`` columns after the ``left`` ones, then a column with
        ``...`` where a row has more cells (HTML shows every column).
    fill : str, optional
        Shown for the missing cells of a short row.

    See Also
    --------
    Row, Cell : its parts.
    """

    kind: ClassVar[str] = "table"
    header: tuple
    rows: tuple
    left: int = 1
    compact: int | None = None
    fill: str = "-"


@dataclass(frozen=True)
class Definitions:
    """Named values (a bulleted ``name: value`` list in Markdown, a two-column table in HTML).

    Parameters
    ----------
    items : tuple of (str, tuple of Span)
        Name and value.

    See Also
    --------
    ItemList, Table : the two shapes it takes.
    """

    kind: ClassVar[str] = "definitions"
    items: tuple


@dataclass(frozen=True)
class ConclusionGroup:
    """One conclusion of the paper at one geometry, checked on every source.

    Parameters
    ----------
    claim, comparison, geometry : str
        As in :class:`vsmlab.analysis.Conclusion`.
    conclusions : tuple of Conclusion
        The verdict per source, in source order.

    See Also
    --------
    Conclusions : holds the groups.
    vsmlab.analysis.check_conclusions : makes the conclusions.
    """

    claim: str
    comparison: str
    geometry: str
    conclusions: tuple


@dataclass(frozen=True)
class Conclusions:
    """The paper's conclusions with their verdicts, grouped for the report.

    Parameters
    ----------
    groups : tuple of ConclusionGroup
        In the order of :func:`vsmlab.analysis.check_conclusions`, grouped by key and geometry.

    See Also
    --------
    ConclusionGroup : one group.
    """

    kind: ClassVar[str] = "conclusions"
    groups: tuple


@dataclass(frozen=True)
class Figure:
    """A figure file with its title and caption.

    The file is a PNG that :func:`~vsmlab.viz.save_figure` wrote; the HTML embeds it.

    Parameters
    ----------
    title : str
        Shown as the figure's heading, above it.
    caption : str
        The caption.
    path : Path
        The PNG file (linked from Markdown, embedded in HTML).

    See Also
    --------
    vsmlab.report.write_report : draws and saves the figures.
    """

    kind: ClassVar[str] = "figure"
    title: str
    caption: str
    path: Path


@dataclass(frozen=True)
class Section:
    """A section: heading, blocks, then subsections.

    Parameters
    ----------
    heading : str
        Shown as is (not escaped in Markdown).
    blocks : tuple
        Paragraph, ItemList, Table, Definitions, Conclusions or Figure, in order.
    subsections : tuple of Section, optional
        One heading level below, after the blocks.

    See Also
    --------
    Document : holds the top-level sections.
    """

    heading: str
    blocks: tuple = ()
    subsections: tuple = ()


@dataclass(frozen=True)
class Document:
    """The whole report.

    Parameters
    ----------
    title : str
        Top heading (and the HTML page title).
    intro : tuple of Span
        The paragraph below the title.
    sections : tuple of Section
        The top-level sections, in order.

    See Also
    --------
    build_document : makes it.
    vsmlab.report.render_markdown, vsmlab.report.render_html : write it.
    """

    title: str
    intro: tuple
    sections: tuple

    def headings(self) -> list:
        """Every section and figure heading with its level (2 or 3), in reading order.

        Returns
        -------
        list of (int, str)
            ``(level, heading)``: 2 for a section, 3 for a subsection or a figure.

        See Also
        --------
        Section, Figure : where the headings come from.
        """
        out = []
        for s in self.sections:
            out.append((2, s.heading))
            out += [(3, b.title) for b in s.blocks if b.kind == "figure"]
            out += [(3, sub.heading) for sub in s.subsections]
        return out


# --------------------------------------------------------------------------------------------------
# formatting helpers
# --------------------------------------------------------------------------------------------------
def _pretty(design_id: str) -> str:
    """``"R^2RR+R^RR"`` -> ``"R̂²RR+R̂RR"`` (hat = actuated)."""
    return re.sub(r"R\^(2?)", lambda m: "R\u0302" + ("\u00b2" if m.group(1) else ""), design_id)


def _design_cell(design_id: str) -> Cell:
    """A table's design cell: the pretty name (HTML) and the id in small print."""
    return Cell((Span(_pretty(design_id), only="html"), Span(" ", only="html"), Span(design_id, "small")))


def _unbroken_cell(text: str) -> Cell:
    """A cell whose text does not wrap in HTML (its spaces no-break spaces there; plain in Markdown): a load
    ``(0, -5)`` broke after the comma in the narrow columns of print."""
    return Cell((Span(text, only="md"), Span(text.replace(" ", "\u00a0"), only="html")))


def _variant_rows(designs, variants, table_of, label, title, totals) -> tuple:
    """Per design, one row per variant (a load, an orientation) of a Table 1: the variant's label (never
    wrapped in HTML), wssm per solution (``title(row)`` on hover), the mean over the solutions and
    ``totals(rows)`` cells.

    Parameters
    ----------
    designs : sequence of str
    variants : sequence
        One table per variant, ``table_of(variant)``.
    table_of, label, title, totals : callable
        ``variant -> StiffnessTable``, ``variant -> str``, ``TableRow -> str`` and
        ``list of TableRow -> tuple of str`` (the last columns).
    """
    cols = solutions(4)
    rows = []
    for d in designs:
        nl = DESIGNS[d].n_legs
        for i, v in enumerate(variants):
            tab = table_of(v)
            cells, vals, cell_rows = [], [], []
            for col in cols[:2 ** nl]:
                row = tab.cell(d, col[:nl])
                cell_rows.append(row)
                if row.wssm is not None:
                    vals.append(row.wssm)
                cells.append(Cell(_spans(_fmt(row.wssm, 3)), title=title(row)))
            name = _design_cell(d) if i == 0 else Cell(_spans(""))
            mean = _fmt(float(np.mean(vals)) if vals else None, 3)
            rows.append(Row((name, _unbroken_cell(label(v)), *cells,
                             *(Cell(_spans("-")) for _ in range(len(cols) - len(cells))),
                             *_cells(mean, *totals(cell_rows))), "paper first" if i == 0 else ""))
    return tuple(rows)


def _fmt(v, nd=3) -> str:
    return "empty" if v is None else f"{v:.{nd}f}"


def _pkg_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        mod = sys.modules.get(name)
        return getattr(mod, "__version__", "unknown")


def package_versions() -> list:
    """Versions of vsmlab, Python, NumPy, SciPy, Matplotlib and the platform, as printed in the report.

    Returns
    -------
    list of (str, str)
        ``(name, version)``; the last entry is the platform with its number of CPUs.

    See Also
    --------
    build_document : prints them in the section Versions.
    """
    out = [("vsmlab", _pkg_version("vsmlab")), ("python", platform.python_version())]
    for name in ("numpy", "scipy", "matplotlib"):
        out.append((name, _pkg_version(name)))
    out.append(("platform", f"{platform.system()} {platform.release()} {platform.machine()}, "
                            f"{os.cpu_count()} CPUs"))
    return out


def _errata(unit: float) -> list:
    """The errata of SPEC section 9 (and the preload remark of section 5), in our words: (title, text)."""
    s = paper_spring()
    return [
        ("The spring law is a sum, not a product",
         "The paper prints the spring torque as 5 sin(gamma) * gamma^3. That function is even, so it cannot be the "
         "point-symmetric law the text describes; its stiffness is zero at gamma = 0 (ln det K_min would be "
         "-infinity) and it is not convex. We use s(gamma) = 5 sin(gamma) + gamma^3 on |gamma| <= pi, which is odd, "
         f"strictly increasing and has convex stiffness 5 cos(gamma) + 3 gamma^2, minimum {s.stiffness(0.0):g} at 0. "
         f"What it changes: with the sum, a VIA's stiffness ratio is s'(pi)/s'(0) = (3 pi^2 - 5)/5, so one VIA adds "
         f"ln((3 pi^2 - 5)/5) = {unit:.4f} and two add {2 * unit:.4f}, which are the paper's 1.59 and 3.19. "
         "The product form could not give those rows at all."),
        ("The VIA rows are exact and geometry-free",
         "For R^2RR+R^RR and 2R^2RR the only freedom is the co-contraction of each VIA, which scales that joint's "
         "stiffness by the same factor at every pose. The determinant ratio, hence sv, is the same constant at every "
         "point, for every kinematic solution and geometry. What it changes: these rows are a sharp test of an "
         "implementation (they must match to rounding), and say nothing about the geometry."),
        ("The other rows are not reproduced",
         "No reading of the paper we know of reproduces its other rows: an independent search over some 700 "
         "formulation variants (null-space Jacobians, filters, domains, grids, local against global optimisers) "
         "found none within 0.02 of every entry; the differences run from about 0.05 to 0.5. What it changes: this "
         "report shows the paper's numbers beside ours instead of claiming agreement, and checks which of the "
         "paper's design conclusions survive with our numbers. The test suite checks our consistent-model values "
         "against those of an independent implementation of the same model."),
        ("The paper's preload space is not self-equilibrated",
         "The paper takes the preload torques from ker(J) of the constraint Jacobian. In general such torques push "
         "on the end-effector (A^T N u is not zero), so the 'preload' is really an unbalanced force. We default to "
         "ker(A^T), the torques that exert no net force (consistent), and also compute the paper's reading "
         "(paper); the net force it leaves is listed below. What it changes: the two readings give different "
         "tables for every design with a preload space (all except the VIA designs, whose p = 2)."),
    ]


# --------------------------------------------------------------------------------------------------
# the sections
# --------------------------------------------------------------------------------------------------
def _summary(differences, conclusions) -> Section:
    lines = []
    for s in (summarise_differences(differences, source) for source in (OURS_CONSISTENT, OURS_PAPER)):
        lines.append(f"{s.source}: {s.within} of {s.cells} cells within {DIFF_THRESHOLD} of the paper (largest "
                     f"|difference| {s.max_abs:.3f}, mean {s.mean_abs:.3f}); without the VIA rows {s.within_no_via} "
                     f"of {s.cells_no_via} (mean {s.mean_abs_no_via:.3f}).")
    for source in (PAPER_SOURCE, OURS_CONSISTENT, OURS_PAPER):
        cs = [c for c in conclusions if c.source == source]
        h = sum(c.holds is True for c in cs)
        nh = sum(c.holds is False for c in cs)
        nc = sum(c.holds is None for c in cs)
        lines.append(f"Design conclusions with {source}: {h} hold, {nh} do not hold, {nc} not checkable "
                     f"(of {len(cs)}).")
    return Section("Summary", (ItemList(tuple(_spans(s) for s in lines)),))


def _table1_rows(g, tables, paper) -> tuple:
    """The rows of the side-by-side Table 1 of geometry g: per design the paper's, then our two sources."""
    cols = solutions(4)
    rows = []
    for d in DESIGN_IDS:
        nl = DESIGNS[d].n_legs
        for source, tab, nd in ((PAPER_SOURCE, paper.get(g), 2), (OURS_CONSISTENT, tables["consistent"][g], 3),
                                (OURS_PAPER, tables["paper"][g], 3)):
            cells, vals = [], []
            for i, col in enumerate(cols):
                row = None
                if i < 2 ** nl and tab is not None:
                    try:
                        row = tab.cell(d, col[:nl])
                    except KeyError:
                        pass
                if row is None:
                    cells.append(Cell(_spans("-")))
                    continue
                if row.wssm is not None:
                    vals.append(row.wssm)
                marked, title = False, ""
                if source != PAPER_SOURCE and paper.get(g) is not None:
                    try:
                        diff = Difference(g, source, d, row.solution, paper[g].cell(d, col[:nl]).wssm, row.wssm)
                        marked, title = diff.marked, f"ours - paper = {diff.delta:+.3f}"
                    except KeyError:
                        pass
                cells.append(Cell(_spans(_fmt(row.wssm, nd)), marked, title))
            name = _design_cell(d)
            mean = _fmt(float(np.mean(vals)) if vals else None, nd)
            rows.append(Row((name, *_cells(source), *cells, *_cells(mean)),
                            "paper first" if source == PAPER_SOURCE else ""))
    return tuple(rows)


def _geometry(g, r, l, e, n, tables, paper) -> Section:
    cols = [solution_text(c) for c in solutions(4)]
    tab = tables["consistent"][g]
    areas = tuple(Row(_cells(d, *(f"{row.points} / {row.area:.4f}" for row in tab.rows if row.design == d)))
                  for d in DESIGN_IDS)
    return Section(f"Geometry {g}: r = {r:g}, l = {l:g}, e = {e:g}", (
        Table(_cells("design", "numbers", *cols, "mean"), _table1_rows(g, tables, paper), left=2),
        Paragraph(_spans(f"Workspace size (ours; points / area at N = {n}; the same for both preload spaces)",
                         Span(":", only="md")), "small"),
        Table(_cells("design", *cols), areas, left=1, compact=4),
    ))


def _largest(differences) -> Section:
    blocks = []
    minus = Cell((Span("ours - paper", only="md"), Span("ours \u2212 paper", only="html")))
    for source in (OURS_CONSISTENT, OURS_PAPER):
        rows = tuple(Row(_cells(d.geometry, d.design, solution_text(d.solution), f"{d.paper:.2f}", _fmt(d.ours),
                                f"{d.delta:+.3f}"))
                     for d in [d for d in differences if d.source == source][:_N_LARGEST])
        blocks += [Paragraph(_spans(f"{source}:")),
                   Table(_cells("geometry", "design", "solution", "paper", "ours", minus), rows, left=3)]
    return Section("Largest differences", tuple(blocks))


def _table1(n, tables, paper, differences) -> Section:
    legend = Paragraph(_spans(
        "Columns are kinematic solutions, leg 1 first and varying fastest (an n-leg design uses the first 2",
        Span("n", "sup"), f" columns and the first n entries of each). Ours at N = {n}. ",
        Span("Bold", "strong", only="md"), Span("Highlighted", "mark", only="html"),
        Span(f": |ours - paper| > {DIFF_THRESHOLD}. ", escape=False, only="md"),
        Span(f": |ours \u2212 paper| > {DIFF_THRESHOLD}", only="html"),
        Span(" (hover a cell for the difference)", "screen", only="html"),
        Span(" (the largest differences are listed after the tables)", "print", only="html"), Span(". ", only="html"),
        Span("mean", "quote"), " is over the design's solutions.",
        Span(" R\u0302 marks an actuated joint, R\u0302\u00b2 a VIA.", only="html")))
    geometries = tuple(_geometry(g, r, l, e, n, tables, paper) for g, (r, l, e) in PAPER_GEOMETRIES.items())
    return Section("Table 1: wssm, the paper's and ours", (legend,), geometries + (_largest(differences),))


@dataclass(frozen=True)
class LoadedTables:
    """Table 1 under loads, for the report section "Table 1 under a load" (issue 11; not in the paper).

    Parameters
    ----------
    resolution : int
        Grid points per axis of every workspace.
    loads : tuple of (float, float)
        The loads, in order; ``(0, 0)`` first as the reference row.
    tables : dict
        ``tables[load][geometry]`` -> StiffnessTable (consistent preload), ``load`` an entry of ``loads``.
    figure_geometry : str
        The geometry of the figure of sv maps under the first non-zero load.
    """

    resolution: int
    loads: tuple
    tables: dict
    figure_geometry: str = "A"


def _load_text(f) -> str:
    return "none" if not np.any(np.asarray(f) != 0) else f"({f[0]:g}, {f[1]:g})"


def _loaded_rows(g, loaded: LoadedTables) -> tuple:
    """Per design, one row per load: wssm per solution, the mean, the infeasible poses and the worst gap."""
    return _variant_rows(DESIGN_IDS, loaded.loads, lambda f: loaded.tables[f][g], _load_text,
                         lambda row: (f"{row.points} workspace points: {row.infeasible} infeasible, "
                                      f"{row.averaged} averaged"
                                      + (f", {row.unstable} unstable" if row.unstable else "")
                                      + (f", {row.unbounded} unbounded" if row.unbounded else "")),
                         lambda rs: (str(sum(r.infeasible for r in rs)), f"{max([0.0] + [r.gap for r in rs]):.1e}"))


def _loaded_section(loaded: LoadedTables) -> Section:
    n = loaded.resolution
    cols = [solution_text(c) for c in solutions(4)]
    legend = Paragraph(_spans(
        "The paper has no such table; this one is ours. wssm of every design and kinematic solution with a "
        "constant end-effector load f (the springs then also hold f; SPEC section 10), consistent preload, "
        f"no geometric term, N = {n} (the row without a load is computed on the same grid, for comparison). "
        "A pose whose springs cannot hold the load is left out of wssm and "
        "counted as infeasible. ", Span("gap", "quote"), " is the largest certified gap of sv over the averaged "
        "points (the certified branch and bound, tolerance 1e-6 in ln det), so every wssm is exact to within it."))
    subs = []
    for g, (r, l, e) in PAPER_GEOMETRIES.items():
        subs.append(Section(f"Under a load, geometry {g}: r = {r:g}, l = {l:g}, e = {e:g}", (
            Table(_cells("design", "load", *cols, "mean", "infeasible", "gap"), _loaded_rows(g, loaded), left=2,
                  compact=4),)))
    return Section("Table 1 under a load", (legend,), tuple(subs))


@dataclass(frozen=True)
class PlatformTables:
    """wssm of platform designs at several orientations, for the report section "3-DOF" (issue 15; not in the
    paper).

    Parameters
    ----------
    radius : float
        The platform radius ``a`` of every design.
    resolution : int
        Grid points per axis of every constant-orientation workspace.
    orientations : tuple of float
        The orientations ``phi`` in degrees, in order.
    designs : tuple of str
        The design ids of every table.
    tables : dict
        ``tables[phi][geometry]`` -> StiffnessTable (consistent preload), ``phi`` an entry of ``orientations``.
    map_design, map_geometry : str
        The design and geometry of the orientation map among the figures.
    """

    radius: float
    resolution: int
    orientations: tuple
    designs: tuple
    tables: dict
    map_design: str = "4R^RR"
    map_geometry: str = "B"


def _platform_rows(g, pt: PlatformTables) -> tuple:
    """Per design, one row per orientation: wssm per solution, the mean and the workspace points."""
    return _variant_rows(pt.designs, pt.orientations, lambda phi: pt.tables[phi][g], lambda phi: f"{phi:g}\u00b0",
                         lambda row: f"{row.points} points, area {row.area:.4f}",
                         lambda rs: (str(sum(r.points for r in rs)),))


def _platform_section(pt: PlatformTables) -> Section:
    cols = [solution_text(c) for c in solutions(4)]
    legend = Paragraph(_spans(
        "The paper's model applies to general parallel mechanisms; this section is ours (SPEC section 12). Each "
        f"design's legs are attached to a platform of radius a = {pt.radius:g} (leg i at the platform point "
        "in the direction of its base), so the end-effector has the pose (x, y, phi), K_x is 3x3 and the "
        "preload space ker(A", Span("T", "sup"), ") has dimension p - 3 (one for both designs). wssm is the "
        "mean of sv = ln det K_max - ln det K_min over the constant-orientation workspace at phi, on the grid "
        f"of Table 1 (N = {pt.resolution}, the square widened by a), consistent preload, no load; the condition "
        "filter uses A diag(1, 1, 1/a). ", Span("points", "quote"), " is the sum of the workspace points over the "
        "design's solutions. A quarter turn of 4R^RR relabels its legs and keeps phi, so its solutions come in "
        "equal groups at every phi; a mirror flips the elbows and phi, so 1-1-1-1 and 2-2-2-2 agree at phi = 0 "
        "only."))
    subs = []
    for g, (r, l, e) in PAPER_GEOMETRIES.items():
        subs.append(Section(f"3-DOF, geometry {g}: r = {r:g}, l = {l:g}, e = {e:g}, platform a = {pt.radius:g}", (
            Table(_cells("design", "phi", *cols, "mean", "points"), _platform_rows(g, pt), left=2, compact=4),)))
    return Section("3-DOF: a platform with orientation", (legend,), tuple(subs))


def _errata_section() -> Section:
    items = tuple(_spans(Span(f"{title}.", "strong"), " ", text) for title, text in _errata(via_variation()))
    return Section("Errata (SPEC section 9) and what they change", (ItemList(items, ordered=True),))


def _conclusions(conclusions) -> Section:
    groups, order = {}, []
    for c in conclusions:
        if c.key not in order:
            order.append(c.key)
        groups.setdefault((c.key, c.geometry), []).append(c)
    keys = sorted(groups, key=lambda kg: order.index(kg[0]))  # stable: geometries keep their order
    return Section("The paper's design conclusions, checked", (
        Paragraph(_spans("Each statement of the paper's Section 4 is evaluated on the paper's printed numbers and "
                         "on ours (both preload spaces).")),
        Conclusions(tuple(ConclusionGroup(groups[k][0].claim, groups[k][0].comparison, groups[k][0].geometry,
                                          tuple(groups[k])) for k in keys)),
    ))


def _net_force(n, net_forces) -> Section:
    text = Paragraph(_spans(
        Span("|A", escape=False), Span("T", "sup"), Span(" tau|", escape=False, only="md"),
        Span("\u03c4|", only="html"), " at the maximum-stiffness solution with the ", Span("paper", "code"),
        f" preload space (ker(J)), over the workspace of kinematic solution all 1s, N = {n}. Units: spring torque "
        "per unit length (the torque capacity of one spring is s(", Span("pi", only="md"),
        Span("\u03c0", only="html"), f") = {paper_spring().torque_max:.2f}). The consistent preload leaves "
        "exactly zero."))
    rows = tuple(Row(_cells(f.geometry, f.design, f.points, f"{f.mean:.4g}", f"{f.median:.4g}", f"{f.max:.4g}"))
                 for f in net_forces)
    return Section("Net force left by the paper's preload", (
        text, Table(_cells("geometry", "design", "points", "mean", "median", "max"), rows, left=2)))


def _settings(n) -> Section:
    s = paper_spring()
    items = [
        ("grid", f"N = {n} points per axis over [-(e+r+l), e+r+l]^2 (numpy.linspace, both ends)"),
        ("condition cut-off", f"points with 1/cond(A^T A) < {CONDITION_CUTOFF:g} discarded"),
        ("spring law", f"{s.describe()}: s(gamma) = 5 sin(gamma) + gamma^3, |gamma| <= pi, s(pi) = {s.torque_max:.4f}"),
        ("geometries", "; ".join(f"{g}: r = {r:g}, l = {l:g}, e = {e:g}" for g, (r, l, e) in PAPER_GEOMETRIES.items())),
        ("load", "none (f = 0); no geometric stiffness term, as in the paper"),
        ("preload spaces", "consistent: ker(A^T) (default); paper: ker(J) of the constraint Jacobian"),
        ("difference mark", f"|ours - paper| > {DIFF_THRESHOLD}"),
        ("paper's numbers", PAPER_PROVENANCE),
    ]
    return Section("Settings", (Definitions(tuple((k, _spans(v)) for k, v in items)),))


def _wall_time(timings, total) -> Section:
    tabs = sum(t for name, t in timings if name.startswith("Table 1,"))
    loaded = sum(t for name, t in timings if name.startswith("Table 1 under load"))
    rows = tuple(Row(_cells(name, f"{t:.2f}")) for name, t in timings)
    rows += (Row(_cells("total (before writing the files)", f"{total:.2f}"), "total"),)
    blocks = (Table(_cells("step", "seconds"), rows, left=1),)
    if total > 0:
        text = f"The four tables take {tabs:.1f} s of {total:.1f} s ({tabs / total:.0%})"
        if loaded:
            text += f"; the tables under a load {loaded:.1f} s ({loaded / total:.0%})"
        blocks += (Paragraph(_spans(text + ".")),)
    return Section("Wall time", blocks)


def build_document(*, resolution: int, tables: dict, paper: dict, conclusions, differences, net_forces,
                   figures=(), timings=(), total_seconds: float = 0.0, date: str | None = None,
                   versions=None, loaded: LoadedTables | None = None,
                   platform: PlatformTables | None = None, command: str | None = None) -> Document:
    """The reproduction report as one document, from the computed results.

    Parameters
    ----------
    resolution : int
        Grid points per axis the tables were computed at.
    tables : dict
        ``tables[space][geometry]`` -> StiffnessTable, space in ``("consistent", "paper")``, one geometry per
        entry of :data:`vsmlab.model.PAPER_GEOMETRIES`.
    paper : dict of str to StiffnessTable
        The paper's tables (:func:`vsmlab.analysis.paper_table1`).
    conclusions : sequence of Conclusion
        From :func:`vsmlab.analysis.check_conclusions`, every source.
    differences : sequence of Difference
        From :func:`vsmlab.analysis.compare_tables`, both of our sources, each ordered by decreasing size.
    net_forces : sequence of NetForce
        From :func:`vsmlab.analysis.paper_preload_net_force`.
    figures : sequence of Figure, optional
        The saved figures, in order.
    timings : sequence of (str, float), optional
        Wall time in seconds of each step.
    total_seconds : float, optional
        Wall time of everything before the files are written.
    date : str, optional
        Date and time of the report (default now, ``YYYY-mm-dd HH:MM``).
    versions : sequence of (str, str), optional
        Default :func:`package_versions`.
    loaded : LoadedTables, optional
        Table 1 under loads: adds the section "Table 1 under a load" after Table 1.
    platform : PlatformTables, optional
        wssm of platform designs: adds the section "3-DOF: a platform with orientation" after it.
    command : str, optional
        The command that wrote the report, in its first paragraph (default ``vsmlab reproduce --resolution N``).

    Returns
    -------
    Document
        Sections Summary, Table 1 (one subsection per geometry, then the largest differences), Errata, the
        paper's design conclusions, Net force, Figures, Settings, Versions, Wall time.

    Raises
    ------
    KeyError
        If ``tables`` lacks a space or a geometry of :data:`vsmlab.model.PAPER_GEOMETRIES`.

    See Also
    --------
    vsmlab.report.render_markdown, vsmlab.report.render_html : write it.
    vsmlab.report.write_report : computes the results and writes both files.
    """
    n = resolution
    date = _dt.datetime.now().strftime("%Y-%m-%d %H:%M") if date is None else date
    versions = package_versions() if versions is None else versions
    intro = _spans("Stoeffler, Kumar, Müller: ",
                   Span("A Comparative Study on 2-DOF Variable Stiffness Mechanisms", "em"),
                   f", recomputed with vsmlab {_pkg_version('vsmlab')} on {date} (",
                   Span(command or f"vsmlab reproduce --resolution {n}", "code"),
                   "). Every number below is computed when the report is written.")
    return Document("vsmlab reproduction report", intro, (
        _summary(differences, conclusions),
        _table1(n, tables, paper, differences),
        *((_loaded_section(loaded),) if loaded is not None else ()),
        *((_platform_section(platform),) if platform is not None else ()),
        _errata_section(),
        _conclusions(conclusions),
        _net_force(n, net_forces),
        Section("Figures", tuple(figures)),
        _settings(n),
        Section("Versions", (Definitions(tuple((k, (Span(v, escape=False),)) for k, v in versions)),)),
        _wall_time(list(timings), total_seconds),
    ))

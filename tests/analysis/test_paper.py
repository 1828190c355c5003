"""Tests of the comparison with the paper (vsmlab.analysis._paper): its Table 1, the cell differences, the
design conclusions and the net force of its preload."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import vsmlab.report
from vsmlab.analysis import (DIFF_THRESHOLD, OURS_CONSISTENT, PAPER_SOURCE, Difference, compare_tables,
                             check_conclusions, paper_preload_net_force, paper_table1, stiffness_range,
                             summarise_differences, via_count, via_variation, workspace)
from vsmlab.model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, design

RES = 21  # fast; the comparison does not depend on the resolution


def _table_with(table, design_id, *, wssm=None, area=None):
    """A copy of a table with one design's cells changed: wssm/area are functions (solution, value) -> value."""
    rows = []
    for r in table.rows:
        if r.design == design_id:
            r = dataclasses.replace(r, wssm=r.wssm if wssm is None else wssm(r.solution, r.wssm),
                                    area=r.area if area is None else area(r.solution, r.area))
        rows.append(r)
    return dataclasses.replace(table, rows=tuple(rows))


# --------------------------------------------------------------------------------------------------
# the paper's table and the comparison
# --------------------------------------------------------------------------------------------------
def test_packaged_paper_table_is_the_reference_copy(data_dir):
    ref = json.loads((data_dir / "table1_paper.json").read_text())
    tabs = paper_table1()
    assert list(tabs) == [g["name"] for g in ref["geometries"]] == list(PAPER_GEOMETRIES)
    for g in ref["geometries"]:
        t = tabs[g["name"]]
        assert t.geometry == PAPER_GEOMETRIES[g["name"]]
        assert [(r.design, r.solution, r.wssm) for r in t.rows] == [
            (r["design"], tuple(r["solution"]), r["wssm"]) for r in g["rows"]]
        assert all(math.isnan(r.area) for r in t.rows)


def test_compare_tables_orders_and_marks_differences():
    paper = paper_table1()
    rng = np.random.default_rng(0)
    noise = {(r.design, r.solution): float(rng.uniform(-0.04, 0.04)) for r in paper["A"].rows}
    ours = {g: dataclasses.replace(t, rows=tuple(dataclasses.replace(r, wssm=r.wssm + noise[(r.design, r.solution)])
                                                 for r in t.rows)) for g, t in paper.items()}
    ours["B"] = _table_with(ours["B"], "3R^RR", wssm=lambda s, w: w + 0.3 if s == (2, 1, 1) else w)
    diffs = compare_tables(ours, paper, source="x")
    assert len(diffs) == 80 and all(d.source == "x" for d in diffs)
    top = diffs[0]
    assert (top.geometry, top.design, top.solution) == ("B", "3R^RR", (2, 1, 1))
    assert top.marked and top.delta == pytest.approx(0.3 + noise[("3R^RR", (2, 1, 1))])
    assert not any(d.marked for d in diffs[1:])
    assert [abs(d.delta) for d in diffs] == sorted((abs(d.delta) for d in diffs), reverse=True)


def test_an_empty_cell_of_ours_is_marked_and_listed_first():
    paper = paper_table1()
    ours = dict(paper, A=_table_with(paper["A"], "4R^RR", wssm=lambda s, w: None if s == (1, 1, 1, 1) else w))
    diffs = compare_tables(ours, paper)
    assert (diffs[0].design, diffs[0].solution, diffs[0].ours) == ("4R^RR", (1, 1, 1, 1), None)
    assert math.isnan(diffs[0].delta) and diffs[0].marked
    assert not any(d.marked for d in diffs[1:]) and all(d.source == OURS_CONSISTENT for d in diffs)


def test_summarise_differences_counts_within_the_threshold():
    diffs = (Difference("A", "s", "3R^RR", (1, 1, 1), 1.0, 1.0 + DIFF_THRESHOLD / 2),
             Difference("A", "s", "3R^RR", (2, 1, 1), 1.0, 1.5),
             Difference("A", "s", "2R^2RR", (1, 1), 3.19, 3.19),
             Difference("A", "other", "3R^RR", (1, 1, 1), 1.0, 9.0))
    s = summarise_differences(diffs, "s")
    assert (s.source, s.cells, s.within, s.cells_no_via, s.within_no_via) == ("s", 3, 2, 2, 1)
    assert s.max_abs == pytest.approx(0.5)
    assert s.mean_abs == pytest.approx((DIFF_THRESHOLD / 2 + 0.5) / 3)
    assert s.mean_abs_no_via == pytest.approx((DIFF_THRESHOLD / 2 + 0.5) / 2)


def test_via_count_and_variation():
    assert {d: via_count(d) for d in DESIGN_IDS} == {"R^2RR+R^RR": 1, "2R^2RR": 2, "R^R^R+R^RR": 0,
                                                     "2R^R^R": 0, "3R^RR": 0, "4R^RR": 0}
    assert via_variation() == pytest.approx(math.log((3 * math.pi ** 2 - 5) / 5), rel=1e-12)


def test_report_re_exports_the_comparison():
    for name in ("paper_table1", "compare_tables", "check_conclusions", "paper_preload_net_force", "Conclusion",
                 "Difference", "NetForce", "DIFF_THRESHOLD", "PAPER_SOURCE", "OURS_CONSISTENT", "OURS_PAPER",
                 "PAPER_PROVENANCE", "VIA_SPREAD_TOL", "VIA_LAW_TOL", "TWICE_TOL", "SAME_AREA_RTOL"):
        assert getattr(vsmlab.report, name) is getattr(vsmlab.analysis, name), name
    assert "vsmlab/data/table1_paper.json" in vsmlab.analysis.PAPER_PROVENANCE  # the package data it reads


# --------------------------------------------------------------------------------------------------
# the conclusions are computed
# --------------------------------------------------------------------------------------------------
_AREAS = {"R^2RR+R^RR": 0.50, "2R^2RR": 0.50, "R^R^R+R^RR": 0.51, "2R^R^R": 0.51, "3R^RR": 0.40, "4R^RR": 0.30}


@pytest.fixture
def synthetic():
    """The paper's printed numbers with workspace areas for which every conclusion holds."""
    tabs = paper_table1()
    for g in tabs:
        for d, a in _AREAS.items():
            tabs[g] = _table_with(tabs[g], d, area=lambda s, _, a=a: a)
    return tabs


def _verdicts(conclusions, geometry=None):
    return {c.key: c.holds for c in conclusions if geometry is None or c.geometry == geometry}


def test_every_conclusion_holds_on_the_synthetic_tables(synthetic):
    cs = check_conclusions(synthetic, source="s")
    assert len(cs) == 1 + 7 * len(synthetic)
    assert all(c.holds is True for c in cs), [(c.key, c.geometry, c.numbers) for c in cs if c.holds is not True]
    assert all(c.source == "s" and c.comparison and c.numbers for c in cs)
    assert {c.verdict for c in cs} == {"holds"}


def test_area_conclusions_are_not_checkable_without_areas():
    cs = check_conclusions(paper_table1(), source=PAPER_SOURCE)
    none = {(c.key, c.geometry) for c in cs if c.holds is None}
    assert none == {(k, g) for k in ("activated-same-workspace", "4RRR-confined") for g in ("A", "B")}
    assert {c.verdict for c in cs if c.holds is None} == {"not checkable"}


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
    before = check_conclusions(synthetic)
    after = check_conclusions(changed)
    geometry = "A, B" if key == "via-independent" else "A"
    assert _verdicts(before, geometry)[key] is True
    assert _verdicts(after, geometry)[key] is False
    assert _verdicts(after, "B") == _verdicts(before, "B")  # geometry B untouched
    assert [c.verdict for c in after if c.key == key and c.geometry == geometry] == ["does not hold"]


# --------------------------------------------------------------------------------------------------
# net force of the paper's preload
# --------------------------------------------------------------------------------------------------
def test_net_force_per_design():
    nf = {(f.geometry, f.design): f for f in paper_preload_net_force(DESIGN_IDS, resolution=RES)}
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

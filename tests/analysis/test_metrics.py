"""wssm and Table 1: the independent reference (0.01), the VIA rows (exact), symmetric solutions."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES, design
from vsmlab.analysis import stiffness_table, wssm

DATA = Path(__file__).resolve().parents[1] / "data"
CONSISTENT = json.loads((DATA / "table1_consistent.json").read_text())
VIA_VALUE = math.log((3 * math.pi**2 - 5) / 5)


@pytest.fixture(scope="module")
def tables():
    """Our Table 1 at N = 201 for both geometries (the grid of the reference)."""
    return {g: stiffness_table(r=r, l=l, e=e, resolution=201) for g, (r, l, e) in PAPER_GEOMETRIES.items()}


@pytest.mark.parametrize("geometry", CONSISTENT["geometries"], ids=lambda g: g["name"])
def test_table_matches_independent_reference(tables, geometry):
    table = tables[geometry["name"]]
    assert len(table.rows) == 40
    diffs = [abs(table.cell(row["design"], row["solution"]).wssm - row["wssm"]) for row in geometry["rows"]]
    assert max(diffs) < 0.01, f"largest difference {max(diffs):.4f}"


@pytest.mark.parametrize("geometry", ["A", "B"])
def test_via_rows_are_the_papers(tables, geometry):
    t = tables[geometry]
    for row in t.rows:
        if row.design == "R^2RR+R^RR":
            assert row.wssm == pytest.approx(1.59, abs=0.005)
            assert row.wssm == pytest.approx(VIA_VALUE, abs=1e-9)
        if row.design == "2R^2RR":
            assert row.wssm == pytest.approx(3.19, abs=0.005)
            assert row.wssm == pytest.approx(2 * VIA_VALUE, abs=1e-9)


@pytest.mark.parametrize("geometry", ["A", "B"])
def test_symmetric_solutions_have_equal_wssm(tables, geometry):
    t = tables[geometry]
    for d in DESIGN_IDS:
        n = design(d).n_legs
        a = t.cell(d, (1,) * n)
        b = t.cell(d, (2,) * n)  # the mirror image of the all-1 solution
        assert a.points == b.points
        assert a.wssm == pytest.approx(b.wssm, abs=1e-9)
    # 4R^RR: the rotation by 90 degrees maps (2,1,1,1) to (1,2,1,1), (1,1,2,1) and (1,1,1,2)
    cells = [t.cell("4R^RR", s).wssm for s in [(2, 1, 1, 1), (1, 2, 1, 1), (1, 1, 2, 1), (1, 1, 1, 2)]]
    assert max(cells) - min(cells) < 1e-9


def test_points_and_area_are_reported(tables):
    row = tables["B"].cell("4R^RR", (1, 1, 1, 1))
    h = 0.5 + 0.4 + 0.4
    cell = (2 * h / 200) ** 2
    assert row.points > 1000
    assert row.area == pytest.approx(row.points * cell, rel=1e-12)


def test_table_rows_in_paper_column_order(tables):
    t = tables["A"]
    assert [r.solution for r in t.rows if r.design == "2R^R^R"] == [(1, 1), (2, 1), (1, 2), (2, 2)]
    assert [r.design for r in t.rows][:4] == ["R^2RR+R^RR"] * 4
    d = t.as_dict()
    assert d["geometry"] == {"r": 0.5, "l": 0.25, "e": 0.5} and d["resolution"] == 201
    # issue 11 added infeasible (points that cannot hold the load) and gap (the worst certificate gap); issue 21
    # the other counts (points = infeasible + unstable + unbounded + averaged) and whether the cell is certified
    assert set(d["rows"][0]) == {"design", "solution", "wssm", "points", "area", "infeasible", "gap", "unstable",
                                 "unbounded", "averaged", "certified"}
    assert all(r["points"] == r["averaged"] for r in d["rows"])  # no load: every workspace point is averaged
    assert d["rows"][0]["infeasible"] == 0 and d["load"] == [0.0, 0.0] and d["geometric_stiffness"] is False


def test_workers_do_not_change_results():
    a = stiffness_table(["3R^RR", "2R^R^R"], resolution=61, workers=1)
    b = stiffness_table(["3R^RR", "2R^R^R"], resolution=61, workers=2)
    assert [r.wssm for r in a.rows] == [r.wssm for r in b.rows]


def test_a_loaded_table_is_the_same_in_forked_worker_processes():
    """Under a load the certified groups run in forked processes (two workers): the same rows as in-process,
    a VIA design's included (its tables are built before the fork), and a spring law that cannot be pickled
    is no obstacle (nothing but the rows is pickled)."""
    import vsmlab
    from vsmlab.model import CallableSpring

    soft = CallableSpring(lambda g: 5.0 * np.arctan(g), lambda g: 5.0 / (1.0 + g * g), gamma_max=2.0, name="soft")
    mechs = {"3R^RR": vsmlab.design("3R^RR"), "R^2RR+R^RR": vsmlab.design("R^2RR+R^RR"),
             "soft 3R^RR": vsmlab.design("3R^RR").replace_springs(soft)}
    kwargs = dict(mechanisms=mechs, resolution=15, load=(1.0, -4.0))
    one = stiffness_table(workers=1, **kwargs)
    two = stiffness_table(workers=2, **kwargs)
    fields = ("design", "solution", "wssm", "points", "area", "infeasible", "gap")
    assert [[getattr(r, k) for k in fields] for r in one.rows] == [[getattr(r, k) for k in fields] for r in two.rows]


def test_empty_workspace_is_reported_not_averaged():
    mech = design("4R^RR", r=0.1, l=0.1, e=0.5)  # the legs never meet
    res = wssm(mech, (1, 1, 1, 1), resolution=41)
    assert res.wssm is None and res.points == 0 and res.area == 0.0
    t = stiffness_table(["4R^RR"], r=0.1, l=0.1, e=0.5, resolution=41)
    assert all(r.wssm is None and r.points == 0 for r in t.rows)


def test_wssm_is_mean_of_sv():
    res = wssm(design("3R^RR", 0.4, 0.4, 0.5), (1, 1, 1), resolution=61)
    assert res.wssm == pytest.approx(float(np.mean(res.sv)), rel=1e-15)
    assert np.all(res.range.maximum.lndet >= res.range.minimum.lndet)


def test_a_loaded_table_batches_solutions_and_equals_the_cells_one_by_one():
    """On the certified path stiffness_table optimises the solutions of a design in one batch: every cell is
    still exactly what wssm gives it alone (per-pose results do not depend on the batch)."""
    import vsmlab
    table = vsmlab.stiffness_table(["3R^RR"], resolution=21, load=(0.0, -5.0), workers=1)
    assert len(table.rows) == 8
    for row in table.rows:
        alone = vsmlab.wssm(vsmlab.design("3R^RR"), row.solution, resolution=21, load=(0.0, -5.0))
        assert row.wssm == alone.wssm and row.infeasible == alone.infeasible and row.gap == alone.gap
        assert row.points == alone.points - alone.infeasible

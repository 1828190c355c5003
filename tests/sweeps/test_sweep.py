"""Design sweeps in this process (no Dask needed): rows, best and Pareto, resuming, CSV, plot and CLI.

The same on a real Dask LocalCluster: ``test_sweep_dask.py``."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from vsmlab.cli import main
from vsmlab.cli._sweep import parse_range
from vsmlab.model import design
from vsmlab.errors import FileFormatError, OptionError, SolutionError, UnknownDesignError
from vsmlab.io import load_mechanism
from vsmlab.analysis import wssm
from vsmlab.sweeps import CSV_COLUMNS, SweepRow, pareto_front, read_sweep_csv, scaled_mechanism, sweep
from vsmlab.viz import plot_sweep, save_figure

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RES = 21


# --------------------------------------------------------------------------------------------------
# serial sweeps
# --------------------------------------------------------------------------------------------------
def test_serial_sweep_has_one_row_per_geometry_and_solution(serial, grid):
    assert len(serial.rows) == 2 * 2 * (8 + 4) and serial.computed == 48 and serial.skipped == 0
    assert len({r.key for r in serial.rows}) == len(serial.rows)
    assert serial.designs() == list(grid.designs)
    row = next(r for r in serial.rows if r.design == "3R^RR" and r.r == 0.5 and r.l == 0.3 and r.solution == (2, 1, 1))
    ref = wssm(design("3R^RR", r=0.5, l=0.3, e=0.5), (2, 1, 1), resolution=RES)
    assert row.wssm == ref.wssm and row.points == ref.points and row.area == ref.area


def test_best_and_pareto(serial, grid):
    best = serial.best()
    assert set(best) == set(grid.designs)
    for d, b in best.items():
        assert b.wssm == max(r.wssm for r in serial.rows if r.design == d and r.wssm is not None)
    front = serial.pareto("3R^RR")
    assert len(front) >= 1
    areas = [r.area for r in front]
    ws = [r.wssm for r in front]
    assert areas == sorted(areas) and ws == sorted(ws, reverse=True)
    rows = [r for r in serial.rows if r.design == "3R^RR" and r.wssm is not None]
    for r in rows:  # nothing dominates a front row, and every other row is dominated or equal
        assert not any(o.area > f.area and o.wssm > f.wssm for f in front for o in rows)
        assert r in front or any(f.area >= r.area and f.wssm >= r.wssm for f in front)


def test_ties_go_to_the_largest_area():
    """A VIA-only design has one wssm for every geometry (up to round-off): best and front are the largest area."""
    res = sweep("2R^2RR", r=[0.4, 0.5], l=[0.25, 0.3], resolution=RES, scheduler="serial")
    ws = [r.wssm for r in res.rows]
    assert max(ws) - min(ws) < 1e-9
    largest = max(r.area for r in res.rows)
    assert res.best()["2R^2RR"].area == largest
    assert [r.area for r in res.pareto("2R^2RR")] == [largest]


@pytest.mark.parametrize("n_geometries, n_slots, size", [(16, 2, 4), (1, 2, 1), (40, 2, 8), (3, 64, 1)])
def test_batches_group_rows_of_one_geometry(n_geometries, n_slots, size):
    from vsmlab.sweeps._runner import task_batches
    mechs = [design("3R^RR", r=0.3 + 0.01 * k) for k in range(n_geometries)]
    todo = [(("3R^RR", k, s), m, s, None) for k, m in enumerate(mechs) for s in m.solutions()]
    groups = task_batches(todo, n_slots)
    assert [t for g in groups for t in g] == todo  # every row once, in order
    assert max(len(g) for g in groups) == size
    assert all(all(t[1] is g[0][1] for t in g) for g in groups)  # one mechanism per task


def test_pareto_front_of_random_rows():
    rng = np.random.default_rng(0)
    rows = [SweepRow("d", 1.0, 1.0, 1.0, (1, 1), float(w), 10, float(a)) for w, a in rng.uniform(0, 1, (200, 2))]
    front = pareto_front(rows)
    brute = [r for r in rows if not any(o.area >= r.area and o.wssm >= r.wssm and o is not r for o in rows)]
    assert sorted(front, key=lambda r: r.area) == sorted(brute, key=lambda r: r.area)


def test_as_array_is_a_structured_array(serial):
    arr = serial.as_array()
    assert arr.shape == (48,) and set(CSV_COLUMNS[:9]) == set(arr.dtype.names)
    assert arr["design"][0] == "3R^RR" and arr["solution"][0] == "1-1-1"
    np.testing.assert_array_equal(arr["wssm"], [np.nan if r.wssm is None else r.wssm for r in serial.rows])


def test_empty_workspace_rows_have_no_wssm(tmp_path):
    res = sweep("3R^RR", r=[0.2], l=[0.1], resolution=RES, scheduler="serial", output=tmp_path / "e.csv")
    assert all(r.wssm is None and r.points == 0 for r in res.rows)
    back, _ = read_sweep_csv(tmp_path / "e.csv")
    assert [r.wssm for r in back] == [None] * 8
    assert res.best() == {}


def test_mechanism_sweep_scales_the_legs():
    mech = load_mechanism(EXAMPLES / "3RhRR.toml")
    res = sweep(mech, r=[0.8, 1.0], l=[1.2], solutions=[(1, 1, 1)], resolution=RES, scheduler="serial")
    assert [(r.r, r.l, r.e) for r in res.rows] == [(0.8, 1.2, 1.0), (1.0, 1.2, 1.0)]
    ref = wssm(design("3R^RR", r=0.4, l=0.3), (1, 1, 1), resolution=RES)
    assert res.rows[0].wssm == pytest.approx(ref.wssm, abs=1e-12) and res.rows[0].points == ref.points
    scaled = scaled_mechanism(mech, 1.0, 1.0, 0.5)
    np.testing.assert_allclose(scaled.bases, 0.5 * mech.bases, atol=1e-15)


def _factory(r, l, e):
    return design("2R^R^R", r=r, l=l, e=e).transformed(rotation=0.3)


def test_factory_sweep_and_solution_lists():
    res = sweep(_factory, r=[0.5], l=[0.25], solutions="1,1;2,2", resolution=RES, scheduler="serial")
    assert [r.solution for r in res.rows] == [(1, 1), (2, 2)] and res.rows[0].design == "2R^R^R"


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(r=[0.5, -1.0]), OptionError, "positive"),
    (dict(r=["a"]), OptionError, "numbers"),
    (dict(solutions=[(1, 1)]), SolutionError, "3 legs"),
    (dict(space="other"), OptionError, "preload space"),
    (dict(resolution=1), Exception, "resolution"),
])
def test_sweep_rejects_bad_arguments(kwargs, error, match):
    args = dict(r=[0.5], l=[0.25], resolution=RES, scheduler="serial")
    args.update(kwargs)
    with pytest.raises(error, match=match):
        sweep("3R^RR", **args)


def test_unknown_design_fails_before_any_work():
    with pytest.raises(UnknownDesignError, match="allowed"):
        sweep(["3R^RR", "5R^RR"], r=[0.5], l=[0.25], scheduler="serial")


def test_resume_refuses_other_settings_and_foreign_files(tmp_path):
    out = tmp_path / "x.csv"
    sweep("3R^RR", r=[0.5], l=[0.25], resolution=RES, scheduler="serial", output=out)
    with pytest.raises(OptionError, match="resolution 21"):
        sweep("3R^RR", r=[0.5], l=[0.25], resolution=RES + 2, scheduler="serial", output=out)
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(FileFormatError, match="not a vsmlab sweep file"):
        sweep("3R^RR", r=[0.5], l=[0.25], resolution=RES, scheduler="serial", output=other)


# --------------------------------------------------------------------------------------------------
# plot and CLI
# --------------------------------------------------------------------------------------------------
def test_plot_has_a_panel_per_design_and_a_pareto_panel(serial, tmp_path, grid):
    fig = plot_sweep(serial)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[:2] == list(grid.designs) and any("Pareto" in t for t in titles)
    save_figure(fig, tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(OptionError, match="extension"):
        save_figure(fig, tmp_path / "p.bmp")
    assert not (tmp_path / "p.bmp").exists()


@pytest.mark.parametrize("text, values", [
    ("0.3:0.6:4", (0.3, 0.4, 0.5, 0.6)),
    ("0.5", (0.5,)),
    ("0.25,0.5", (0.25, 0.5)),
    ("0.5:0.5:1", (0.5,)),
])
def test_parse_range(text, values):
    np.testing.assert_allclose(parse_range(text, "--r"), values, rtol=1e-15)


@pytest.mark.parametrize("text", ["0.3:0.6", "0.3:0.6:0", "a:b:3", "0.3:0.6:2.5", "-1:1:3", "0.2:0.3:1", ""])
def test_parse_range_rejects(text):
    with pytest.raises(OptionError):
        parse_range(text, "--r")


def test_cli_sweep_with_a_mechanism_file(tmp_path, capsys, csv_keys):
    out = tmp_path / "m.csv"
    assert main(["sweep", "--mechanism", str(EXAMPLES / "3RhRR.toml"), "--r", "1", "--l", "0.8:1.2:2",
                 "--solutions", "1,1,1;2,2,2", "--resolution", str(RES), "--output", str(out), "--scheduler",
                 "serial", "--plot", str(tmp_path / "m.svg")]) == 0
    assert "scale factors" in capsys.readouterr().out
    assert len(csv_keys(out)) == 4 and (tmp_path / "m.svg").exists()


def test_cli_sweep_reads_every_solution_form_and_writes_one(tmp_path, capsys):
    """--solutions entries in any form vsmlab writes (here four), the CSV and the summary in the dashed one."""
    out = tmp_path / "s.csv"
    assert main(["sweep", "4RhRR", "--r", "0.4", "--l", "0.4", "--solutions", "1-1-1-1; 2,1,1,1;1211 ;[2, 2, 1, 1]",
                 "--resolution", str(RES), "--output", str(out), "--scheduler", "serial", "--no-plot"]) == 0
    summary = capsys.readouterr().out
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert [r["solution"] for r in rows] == ["1-1-1-1", "2-1-1-1", "1-2-1-1", "2-2-1-1"]
    assert {r["design"] for r in rows} == {"4R^RR"}
    best = summary.splitlines()[-1].split()
    assert best[0] == "4R^RR" and best[4] in {r["solution"] for r in rows}
    # resuming compares the keys: the same solutions in another spelling are not computed again
    assert main(["sweep", "4R^RR", "--r", "0.4", "--l", "0.4", "--solutions", "[1,1,1,1];2-1-1-1",
                 "--resolution", str(RES), "--output", str(out), "--scheduler", "serial", "--no-plot"]) == 0
    assert "0 computed, 2 resumed" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["sweep", "3R^RR", "--r", "0.3:0.6", "--l", "0.3"], "A:B:N"),
    (["sweep", "3R^RR", "--r", "0.5", "--l", "0.3", "--solutions", "1,1"], "3 legs"),
    (["sweep", "9R^RR", "--r", "0.5", "--l", "0.3"], "unknown design"),
    (["sweep", "--r", "0.5", "--l", "0.3"], "design id is needed"),
    (["sweep", "3R^RR", "--r", "0.5", "--l", "0.3", "--scheduler", "localhost"], "tcp://"),
    (["sweep", "3R^RR", "--r", "0.5", "--l", "0.3", "--plot", "x.jpg"], "extension"),
])
def test_cli_sweep_errors_are_one_line(tmp_path, capsys, argv, match):
    status = main(argv + ["--output", str(tmp_path / "z.csv"), "--resolution", str(RES)])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and err.startswith("vsmlab: error:") and match in err
    assert not (tmp_path / "z.csv").exists()

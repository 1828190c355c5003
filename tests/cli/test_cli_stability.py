"""The command line under the geometric term: stability said plainly, counts in every format (issue 21)."""

from __future__ import annotations

import csv
import io
import json

import pytest

import vsmlab
from vsmlab.io import read_sweep_csv

UNSTABLE = ("point", "3R^RR", "--at", "0.15,0.15", "--load", "0,-5", "--geometric-stiffness")
VIA_UNSTABLE = ("point", "R^2RR+R^RR", "--at=-0.2,-0.25", "--load", "20,0", "--geometric-stiffness")
UNBOUNDED = ("point", "2R^2RR", "--geometry", "0.5536880699859732,0.2320825043766222,0.4379888124828778",
             "--solution", "1-1", "--at=-0.0788049,-0.4838345", "--load=-22.4564,7.8829", "--geometric-stiffness")


def _strict_json(text):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))


@pytest.mark.parametrize("args", [UNSTABLE, VIA_UNSTABLE])
def test_an_unstable_pose_is_said_plainly_and_its_json_has_null_extremes(run_cli, args):
    code, out, err = run_cli(*args)
    assert code == 0 and err.count("\n") == 1 and "unstable" in err and "proved" in err
    assert "min: undefined (unstable)" in out and "max: undefined (unstable)" in out
    assert "sv = undefined" in out and "nan" not in out
    code, out, err = run_cli(*args, "--format", "json")
    assert code == 0
    data = _strict_json(out)
    assert data["stability"] == "unstable" and data["min"] is None and data["max"] is None
    assert data["sv"] is None and data["certified"] is True and "positive definite" in data["reason"]


def test_an_unbounded_minimum_keeps_its_witness(run_cli):
    code, out, err = run_cli(*UNBOUNDED, "--format", "json")
    assert code == 0 and err.count("\n") == 1 and "unbounded" in err
    data = _strict_json(out)
    assert data["stability"] == "unbounded" and data["sv"] is None
    assert data["min"]["lndet"] is None and data["min"]["positive_definite"] is False
    assert data["max"]["positive_definite"] is True and data["max"]["lndet"] == pytest.approx(7.648369, abs=1e-6)
    code, out, _ = run_cli(*UNBOUNDED)
    assert out.splitlines()[-1] == "sv = inf (undefined: K_x not positive definite at the min)"


def test_preload_at_an_unstable_pose_is_one_error_line(run_cli):
    code, out, err = run_cli("preload", "R^2RR+R^RR", "--at=-0.2,-0.25", "--load", "20,0", "--geometric-stiffness",
                             "--target-lndet", "10")
    assert code == 1 and out == "" and err.count("\n") == 1 and "unstable" in err


TABLE = ("table", "--design", "3R^RR", "--geometry", "0.4,0.4,0.5", "--resolution", "17", "--load", "2,-3",
         "--geometric-stiffness")


def test_table_counts_add_up_in_every_format(run_cli):
    code, out, err = run_cli(*TABLE, "--format", "json")
    assert code == 0
    rows = _strict_json(out)["rows"]
    assert "empty workspace" not in err and "unbounded" in err
    for r in rows:
        assert r["points"] == 14 == r["infeasible"] + r["unstable"] + r["unbounded"] + r["averaged"]
    code, out, _ = run_cli(*TABLE, "--format", "csv")
    table = list(csv.DictReader(io.StringIO(out)))
    assert [int(r["averaged"]) for r in table] == [r["averaged"] for r in rows]
    assert all(r["fx"] == "2" and r["fy"] == "-3" and r["geometric"] == "true" for r in table)
    code, out, _ = run_cli(*TABLE)
    lines = out.splitlines()
    grid = next(line for line in lines if line.startswith("3R^RR ") and "none" in line)
    assert "none*" in grid and "empty" not in grid  # full cells without a finite sv are not 'empty'
    assert any(line.split()[:3] == ["3R^RR", "1-1-1", "14"] for line in lines)
    assert "102 unbounded, 10 averaged" in lines[0]
    code, out, _ = run_cli(*TABLE, "--format", "markdown")
    assert "| averaged |" in out.replace("  ", " ") or "averaged" in out


def test_table_json_writes_every_digit(run_cli):
    code, out, _ = run_cli("table", "--design", "3R^RR", "--resolution", "21", "--format", "json")
    rows = _strict_json(out)["rows"]
    res = vsmlab.wssm(vsmlab.design("3R^RR"), (1, 1, 1), resolution=21)
    assert rows[0]["wssm"] == res.wssm and rows[0]["area"] == res.area  # bit for bit, not 6 decimals


def test_unloaded_text_table_is_unchanged(run_cli):
    code, out, err = run_cli("table", "--design", "3R^RR", "--resolution", "21")
    assert code == 0 and err == "" and "*" not in out and "averaged" not in out


def test_sweep_csv_counts_and_the_earlier_layout(run_cli, tmp_path):
    out = tmp_path / "s.csv"
    args = ("sweep", "R^2RR+R^RR", "--r", "0.4", "--l", "0.4", "--resolution", "21", "--load", "20,0",
            "--geometric-stiffness", "--scheduler", "serial", "--no-plot", "--output", str(out))
    code, _, err = run_cli(*args)
    assert code == 0, err
    rows, _ = read_sweep_csv(out)
    assert rows and all(r.points == r.infeasible + r.unstable + r.unbounded + r.averaged for r in rows)
    assert sum(r.unstable for r in rows) > 0
    # a file of the earlier layout (no counts) reads back with them empty, and a resumed sweep rewrites it
    cells = list(csv.reader(io.StringIO(out.read_text())))
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([c[:11] for c in cells[:2]])
    out.write_text(buf.getvalue())
    assert out.read_text().startswith("design,r,l,e,solution,wssm,points,area,seconds,resolution,space\n")
    old, _ = read_sweep_csv(out)
    assert old[0].averaged is None and old[0].wssm == rows[0].wssm
    code, _, err = run_cli(*args)
    assert code == 0, err
    again, _ = read_sweep_csv(out)
    assert out.read_text().splitlines()[0].endswith(",infeasible,unstable,unbounded,averaged,gap")
    assert len(again) == len(rows) and again[0].averaged is None and again[1].averaged is not None


def test_map_under_the_geometric_term_counts_its_classes(run_cli, tmp_path):
    out, data = tmp_path / "m.png", tmp_path / "m.csv"
    code, _, err = run_cli("map", "R^2RR+R^RR", "--geometry", "0.4,0.4,0.5", "--load", "20,0",
                           "--geometric-stiffness", "--cells", "40", "--dpi", "40", "--output", str(out),
                           "--data", str(data))
    assert code == 0, err
    warning = [line for line in err.splitlines() if "warning" in line]
    assert len(warning) == 1 and "unstable" in warning[0] and "unbounded" in warning[0]
    classes = [line.rsplit(",", 1)[1] for line in data.read_text().splitlines()[1:]]
    assert {"finite", "unstable", "unbounded", "infeasible"} == set(classes)
    assert f"{classes.count('unstable'):,} unstable" in warning[0]


def test_table_output_is_checked_before_the_work(run_cli, tmp_path):
    code, out, err = run_cli("table", "--load", "0,-5", "--output", str(tmp_path / "missing" / "t.csv"))
    assert code == 2 and err.count("\n") == 1 and "--output" in err and "(0, -5)" not in err  # no table computed

"""The command line: designs, table, point (formats and contracts)."""

import json
import subprocess
import sys

import pytest



def test_designs_lists_the_six(run_cli):
    code, out, _ = run_cli("designs")
    assert code == 0
    for d in ["R^2RR+R^RR", "2R^2RR", "R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR"]:
        assert d in out
    code, out, _ = run_cli("designs", "--format", "json")
    data = json.loads(out)
    assert [d["p"] for d in data] == [2, 2, 3, 4, 3, 4] and [d["motors"] for d in data] == [3, 4, 3, 4, 3, 4]


def test_version_and_help():
    out = subprocess.run([sys.executable, "-m", "vsmlab.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("vsmlab ")
    out = subprocess.run([sys.executable, "-m", "vsmlab.cli", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for cmd in ("designs", "table", "point"):
        assert cmd in out.stdout


def test_table_json_contract(run_cli):
    code, out, _ = run_cli("table", "--format", "json", "--resolution", "41", "--design", "2R^R^R",
                       "--design", "3R^RR")
    assert code == 0
    data = json.loads(out)
    assert data["geometry"] == {"r": 0.5, "l": 0.25, "e": 0.5}
    assert data["resolution"] == 41 and data["preload_space"] == "consistent"
    assert [r["solution"] for r in data["rows"][:4]] == [[1, 1], [2, 1], [1, 2], [2, 2]]
    assert len(data["rows"]) == 4 + 8
    for r in data["rows"]:
        assert set(r) >= {"design", "solution", "wssm", "points", "area"}
        assert isinstance(r["wssm"], float) and r["points"] > 0


def test_table_text_and_markdown_layout(run_cli):
    code, out, _ = run_cli("table", "--geometry", "0.4,0.4,0.5", "--resolution", "31", "--design", "4R^RR",
                       "--design", "2R^2RR")
    assert code == 0
    lines = out.splitlines()
    header = next(l for l in lines if l.startswith("design"))
    assert header.split()[1:] == ["1111", "2111", "1211", "2211", "1121", "2121", "1221", "2221", "1112", "2112",
                                  "1212", "2212", "1122", "2122", "1222", "2222"]
    via = next(l for l in lines if l.startswith("2R^2RR")).split()
    assert via[1:5] == ["3.187"] * 4 and via[5:] == ["-"] * 12
    code, out, _ = run_cli("table", "--format", "markdown", "--resolution", "31", "--design", "3R^RR")
    assert "| 3R^RR |" in out and out.count("|---") == 9


def test_table_paper_space_and_output_file(run_cli, tmp_path):
    path = tmp_path / "t.csv"
    code, _, err = run_cli("table", "--preload-space", "paper", "--format", "csv", "--resolution", "31",
                       "--design", "R^R^R+R^RR", "--output", str(path))
    assert code == 0 and "wrote" in err
    rows = path.read_text().splitlines()
    assert rows[0] == "design,solution,wssm,points,area" and len(rows) == 5


def test_table_empty_cells_warn_and_are_null(run_cli):
    code, out, err = run_cli("table", "--geometry", "0.1,0.1,0.5", "--design", "3R^RR", "--resolution", "21",
                         "--format", "json")
    assert code == 0
    data = json.loads(out)
    assert all(r["wssm"] is None and r["points"] == 0 for r in data["rows"])
    assert "empty workspace" in err and len(err.strip().splitlines()) >= 1


def test_point_json(run_cli):
    code, out, _ = run_cli("point", "4R^RR", "--geometry", "0.4,0.4,0.5", "--solution", "1,1,1,1",
                       "--at", "0.169,0.247", "--format", "json")
    assert code == 0
    d = json.loads(out)
    assert d["min"]["lndet"] == pytest.approx(9.553524, abs=1e-5)
    assert d["max"]["lndet"] == pytest.approx(11.904886, abs=1e-5)
    assert d["sv"] == pytest.approx(11.904886 - 9.553524, abs=1e-5)
    assert 0 < d["condition_index"] <= 1
    assert len(d["max"]["torque"]) == 4 and len(d["max"]["deflection"]) == 4


def test_point_text_with_load_and_geometric_term(run_cli):
    code, out, _ = run_cli("point", "2R^2RR", "--at", "0.05,0.1", "--solution", "1,2", "--load", "2,1",
                       "--geometric-stiffness")
    assert code == 0
    assert "method general" in out and "geometric term on" in out and "leg1.base.2" in out


def test_point_paper_space_reports_residual_force(run_cli):
    code, out, _ = run_cli("point", "2R^R^R", "--at", "0.0,0.1", "--preload-space", "paper")
    assert code == 0 and "residual end-effector force" in out


EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples"


def test_geometry_with_mechanism_file_is_an_error(run_cli):
    code, out, err = run_cli("point", "--mechanism", str(EXAMPLES / "3RhRR.toml"), "--geometry", "0.4,0.4,0.5",
                         "--at", "0,0.05")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--geometry sets the lengths of a paper design" in err


def test_table_of_mechanism_files_has_no_design_geometry_in_its_title(run_cli):
    code, out, _ = run_cli("table", "--mechanism", str(EXAMPLES / "3RhRR.toml"), "--resolution", "31")
    assert code == 0
    assert out.splitlines()[0].startswith("wssm by design and kinematic solution: mechanism files, N=31")
    assert "r=0.5" not in out.splitlines()[0]

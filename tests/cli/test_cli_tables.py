"""The command line: designs, table, point (formats and contracts)."""

import json
import subprocess
import sys

import numpy as np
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
    assert header.split()[1:] == ["1-1-1-1", "2-1-1-1", "1-2-1-1", "2-2-1-1", "1-1-2-1", "2-1-2-1", "1-2-2-1",
                                  "2-2-2-1", "1-1-1-2", "2-1-1-2", "1-2-1-2", "2-2-1-2", "1-1-2-2", "2-1-2-2",
                                  "1-2-2-2", "2-2-2-2"]
    via = next(l for l in lines if l.startswith("2R^2RR")).split()
    assert via[1:5] == ["3.187"] * 4 and via[5:] == ["-"] * 12
    code, out, _ = run_cli("table", "--format", "markdown", "--resolution", "31", "--design", "3R^RR")
    assert "| 3R^RR  |" in out and "| design | 1-1-1 | 2-1-1 |" in out
    assert "\n| ------ | ----: |" in out and out.count(" ----: |") == 8


def _column_ends(line: str) -> list:
    """Where each blank-separated field of a line ends (its right edge)."""
    import re
    return [m.end() for m in re.finditer(r"\S+", line)]


@pytest.mark.parametrize("designs", [["4R^RR", "2R^2RR"], ["3R^RR"], ["R^R^R+R^RR", "3R^RR"]])
def test_table_text_columns_stay_aligned(run_cli, designs):
    """The dashed headers (1-1-1-1) are wider than the numbers: every cell ends under its header."""
    code, out, _ = run_cli("table", "--resolution", "21", *[a for d in designs for a in ("--design", d)])
    assert code == 0
    lines = out.splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("design"))
    ends = _column_ends(lines[i])
    for row in lines[i + 1:]:
        assert _column_ends(row)[1:] == ends[1:], row  # numbers right-aligned under the headers


def test_table_markdown_columns_stay_aligned(run_cli):
    code, out, _ = run_cli("table", "--format", "markdown", "--resolution", "21", "--design", "4R^RR",
                           "--design", "2R^2RR")
    rows = [l for l in out.splitlines() if l.startswith("|")]
    assert len(rows) == 4 and len({len(r) for r in rows}) == 1
    assert [i for i, c in enumerate(rows[0]) if c == "|"] == [i for i, c in enumerate(rows[-1]) if c == "|"]
    assert rows[0].split("|")[2].strip() == "1-1-1-1" and rows[1].split("|")[2].strip().endswith(":")


def test_solution_notation_is_one_and_reads_back(run_cli):
    """Every solution vsmlab writes as text is 1-2-1, and pasting it back into --solution works."""
    code, out, _ = run_cli("table", "--format", "csv", "--resolution", "21", "--design", "3R^RR")
    written = [line.split(",")[1] for line in out.splitlines()[1:]]
    assert written[:3] == ["1-1-1", "2-1-1", "1-2-1"]
    code, text, _ = run_cli("table", "--resolution", "21", "--design", "3R^RR")
    assert text.splitlines()[3].split()[1:] == written
    for sol in written[:2]:
        code, out, err = run_cli("point", "3R^RR", "--solution", sol, "--at", "0.05,0.02")
        assert code == 0, err
        assert out.startswith(f"3R^RR  solution {sol}  at (0.05, 0.02)")


@pytest.mark.parametrize("form", ["1,2,1,1", "1-2-1-1", "1211", "[1, 2, 1, 1]", "[1,2,1,1]", " 1-2-1-1 ",
                                  "(1, 2, 1, 1)", "1 2 1 1"])
def test_point_reads_every_solution_form(run_cli, form):
    code, out, err = run_cli("point", "4R^RR", "--solution", form, "--at", "0,0", "--format", "json")
    assert code == 0, err
    assert json.loads(out)["solution"] == [1, 2, 1, 1]


@pytest.mark.parametrize("form, said", [("1-1-3", "entry '3' must be 1 or 2"), ("113", "entry '3' must be 1 or 2"),
                                        ("1--1-1", "empty entry"), ("[1,1,1", "entry '[1' must be 1 or 2"),
                                        ("1-1", "needs 3 entries of 1 or 2, e.g. 1-1-1")])
def test_bad_solution_is_one_line_that_says_what_is_allowed(run_cli, form, said):
    code, out, err = run_cli("point", "3R^RR", "--solution", form, "--at", "0,0")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and said in err
    if "entries" not in said:
        assert "write a solution as 1-2-1 (also 1,2,1, 121, [1, 2, 1] or 1 2 1)" in err


def test_designs_text_columns_are_aligned(run_cli):
    code, out, _ = run_cli("designs")
    lines = out.splitlines()
    assert len(lines) == 7
    group = lines[0].index("group")
    joints = lines[0].index("joints")
    for line in lines[1:]:
        assert line[group - 2:group] == "  " and line[group] != " "  # every group starts under its header
        assert line[joints - 2:joints] == "  " and line[joints:joints + 3] in ("via", "sea")
    four = next(l for l in lines if l.startswith("4R^RR"))
    assert four[group:] == "additional legs"
    assert four[joints:group].rstrip() == "  ".join(["sea/passive"] * 4)
    leg2 = joints + len("sea/passive  ")  # every leg's joints start at the same column
    for line in lines[1:]:
        assert line[leg2 - 2:leg2] == "  " and line[leg2:leg2 + 3] in ("via", "sea")


def test_designs_accept_the_file_name_spelling(run_cli):
    code, out, err = run_cli("point", "4RhRR", "--at", "0,0", "--format", "json")
    assert code == 0, err
    assert json.loads(out)["design"] == "4R^RR"
    code, out, err = run_cli("table", "--design", "Rh2RR+RhRR", "--resolution", "21", "--format", "csv")
    assert code == 0 and out.splitlines()[1].startswith("R^2RR+R^RR,1-1,")


@pytest.mark.parametrize("typed", ["4RRR", "4r^rr", "4R^ RR", "4rhrr"])
def test_a_near_miss_gets_a_suggestion(run_cli, typed):
    code, out, err = run_cli("point", typed, "--at", "0,0")
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert f"unknown design {typed!r} (did you mean 4R^RR?); allowed: R^2RR+R^RR, 2R^2RR" in err


def _not_positive_definite_at_the_min(monkeypatch):
    """Make stiffness_range report what it reports where the minimum K_x is not positive definite.

    With the geometric term and a load the optimiser can drive K_x indefinite (``ln det = -inf``); whether a
    given pose does depends on the optimiser, so the case is made explicit here.
    """
    import dataclasses

    import vsmlab.analysis
    real = vsmlab.analysis.stiffness_range

    def indefinite(cfg, **kwargs):
        res = real(cfg, **kwargs)
        K = res.minimum.K.copy()
        K[:, 0, 0] = -abs(K[:, 0, 0])
        return dataclasses.replace(res, minimum=dataclasses.replace(res.minimum, lndet=np.full(cfg.n_poses, -np.inf),
                                                                    K=K))

    monkeypatch.setattr(vsmlab.analysis, "stiffness_range", indefinite)
    return real


def test_api_sv_is_inf_where_the_minimum_is_not_positive_definite(monkeypatch):
    import vsmlab
    _not_positive_definite_at_the_min(monkeypatch)
    import vsmlab.analysis
    cfg = vsmlab.configure(vsmlab.design("4R^RR"), [[0.0, 0.0]], (1, 1, 1, 1))
    res = vsmlab.analysis.stiffness_range(cfg)
    assert res.minimum.lndet[0] == -np.inf and np.isfinite(res.maximum.lndet[0]) and res.sv[0] == np.inf


def test_point_not_positive_definite_has_one_meaning(run_cli, monkeypatch):
    """K_x not positive definite: the library's ln det = -inf and sv = inf, in the text, the warning and JSON."""
    real = _not_positive_definite_at_the_min(monkeypatch)
    import vsmlab
    ref = real(vsmlab.configure(vsmlab.design("4R^RR"), [[0.0, 0.0]], (1, 1, 1, 1)))
    args = ["point", "4R^RR", "--at", "0,0"]
    code, out, err = run_cli(*args)
    assert code == 0
    assert "min: ln det K_x = -inf (K_x not positive definite)" in out
    assert f"max: ln det K_x = {ref.maximum.lndet[0]:.6f}" in out
    assert out.splitlines()[-1] == "sv = inf (undefined: K_x not positive definite at the min)"
    assert err.count("\n") == 1 and "ln det K_x = -inf and sv = inf (null in JSON" in err
    code, out, err = run_cli(*args, "--format", "json")
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert data["min"]["positive_definite"] is False and data["min"]["lndet"] is None and data["sv"] is None
    assert data["max"]["positive_definite"] is True and data["max"]["lndet"] == float(ref.maximum.lndet[0])


def test_point_positive_definite_says_so_in_json(run_cli):
    code, out, err = run_cli("point", "4R^RR", "--at", "0,0", "--format", "json")
    data = json.loads(out)
    assert data["min"]["positive_definite"] is True and data["max"]["positive_definite"] is True
    assert data["sv"] == pytest.approx(3.187333, abs=1e-6) and err == ""
    code, out, err = run_cli("point", "4R^RR", "--at", "0,0")
    assert out.splitlines()[-1] == "sv = 3.187333" and err == ""


def test_help_documents_precision_and_not_positive_definite(run_cli):
    code, out, _ = run_cli("table", "--help")
    assert "wssm to 6 decimals and area to 8" in " ".join(out.split())
    code, out, _ = run_cli("point", "--help")
    text = " ".join(out.split())
    assert "ln det K_x = -inf and sv = inf" in text and '"positive_definite": false' in text


def test_table_paper_space_and_output_file(run_cli, tmp_path):
    path = tmp_path / "t.csv"
    code, _, err = run_cli("table", "--preload-space", "paper", "--format", "csv", "--resolution", "31",
                       "--design", "R^R^R+R^RR", "--output", str(path))
    assert code == 0 and "wrote" in err
    rows = path.read_text().splitlines()
    # the counts, the gap, the load and the geometric term in every row (issue 21)
    assert rows[0] == ("design,solution,wssm,points,area,infeasible,unstable,unbounded,averaged,gap,certified,"
                       "fx,fy,geometric") and len(rows) == 5
    assert rows[1].endswith(",0,0,false")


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

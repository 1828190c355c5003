"""Loads on the command line: ``table``, ``point`` and ``sweep`` with ``--load`` and ``--geometric-stiffness``."""

from __future__ import annotations

import csv
import json

import pytest


def test_table_under_a_load_reports_infeasible_points_and_the_gap(run_cli):
    rc, out, err = run_cli("table", "--design", "3R^RR", "--resolution", "15", "--load", "0,-5", "--format", "json")
    assert rc == 0
    data = json.loads(out)
    assert data["load"] == [0.0, -5.0] and data["geometric_stiffness"] is False
    rows = data["rows"]
    assert all({"infeasible", "gap"} <= set(r) for r in rows)
    assert all(r["gap"] <= 1e-6 * (1 + 1e-6) for r in rows)
    # the load (0, -5) is symmetric about the y axis, and so is 3R^RR: mirrored solutions are equal
    by = {tuple(r["solution"]): r["wssm"] for r in rows}
    assert by[(1, 1, 1)] == pytest.approx(by[(2, 2, 2)], abs=1e-6)


def test_a_load_no_pose_can_hold_gives_null_cells_and_one_warning(run_cli):
    rc, out, err = run_cli("table", "--design", "3R^RR", "--resolution", "15", "--load", "1e6,0", "--format", "json")
    assert rc == 0 and err.count("\n") == 1 and "cannot be held" in err and "hold it nowhere" in err
    for row in json.loads(out)["rows"]:
        # points counts the workspace (issue 21): all of it infeasible, none averaged; the cell is not empty
        assert row["wssm"] is None and row["points"] == row["infeasible"] > 0 and row["averaged"] == 0


@pytest.mark.parametrize("load", ["nan,0", "0,inf", "1,2,3"])
def test_a_bad_load_is_one_line_and_exit_2(run_cli, load):
    rc, out, err = run_cli("table", "--design", "3R^RR", "--resolution", "15", f"--load={load}")
    assert rc == 2 and err.count("\n") == 1 and err.startswith("vsmlab: error: --load") and out == ""


def test_point_reports_its_certificate(run_cli):
    rc, out, err = run_cli("point", "4R^RR", "--at", "0.05,0.02", "--load", "0,-5", "--format", "json")
    data = json.loads(out)
    assert rc == 0 and data["certified"] is True and data["method"] == "general"
    for name in ("min", "max"):
        assert 0 <= data[name]["gap"] <= 1e-6 * (1 + 1e-6)
    assert data["max"]["bound"] >= data["max"]["lndet"] and data["min"]["bound"] <= data["min"]["lndet"]


def test_sweep_under_a_load_keeps_its_settings_in_the_csv(run_cli, tmp_path):
    out = tmp_path / "s.csv"
    base = ["sweep", "3R^RR", "--r", "0.4,0.5", "--l", "0.25", "--resolution", "15", "--scheduler", "serial",
            "--output", str(out), "--no-plot"]
    rc, summary, _ = run_cli(*base, "--load", "0,-5")
    assert rc == 0
    assert "preload space consistent, load (0, -5)" in summary  # the summary says what was computed
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 16 and {r["space"] for r in rows} == {"consistent;load=0,-5"}
    rc, _, err = run_cli(*base)  # the same file without the load: other settings, refused
    assert rc == 2 and "consistent;load=0,-5" in err


def test_the_run_time_note_says_why_and_how_long(capsys, monkeypatch):
    import vsmlab
    from vsmlab.analysis import certified
    from vsmlab.cli._options import warn_if_slow
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: True)  # the compile note has a test of its own
    four, via = vsmlab.design("4R^RR"), vsmlab.design("R^2RR+R^RR")
    warn_if_slow([(four, 16)], 201, None, False, what="this table")  # the exact path: no note
    assert capsys.readouterr().err == ""
    # Table 1's grid under a load: a second or two since the box bounds are compiled, no note
    warn_if_slow([(four, 16), (via, 4)], 201, (0.0, -5.0), False, what="this table")
    assert capsys.readouterr().err == ""
    warn_if_slow([(four, 16), (via, 4)], 801, (0.0, -5.0), False, what="this table")
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vsmlab: note: this table takes the certified branch and bound")
    assert "(a load is applied)" in err and "expect about" in err
    assert "0.3 s of them tabulating the VIA's spring law once" in err


def test_a_run_that_compiles_the_kernels_says_so_first(capsys, monkeypatch):
    import vsmlab
    from vsmlab.analysis import certified
    from vsmlab.cli._options import warn_if_slow
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: False)
    warn_if_slow([(vsmlab.design("4R^RR"), 16)], 201, None, False, what="this table")  # the exact path
    assert capsys.readouterr().err == ""
    warn_if_slow([(vsmlab.design("4R^RR"), 1)], 41, (0.0, -5.0), False, what="this table")
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("vsmlab: note: compiling the certified optimiser's kernels first (about 25 s, once")

def test_the_run_time_note_says_when_the_minimum_has_no_convexity_certificate(capsys, monkeypatch):
    """A rough measured law (issue 11's 41 noisy samples) makes the minimum some 10x slower: the note says why."""
    import vsmlab
    from vsmlab.analysis import certified
    from vsmlab.cli._options import warn_if_slow
    from ..analysis.test_certified import noisy_measured_spring

    monkeypatch.setattr(certified, "kernels_cached", lambda **_: True)
    mech = vsmlab.design("3R^RR").replace_springs(noisy_measured_spring())
    warn_if_slow([(mech, 8)], 401, (0.0, -2.0), False, what="this table")
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the minimum gets no convexity certificate" in err and "expect about" in err
    warn_if_slow([(vsmlab.design("3R^RR"), 8)], 401, (0.0, -2.0), False, what="this table")  # the paper's law
    assert "convexity" not in capsys.readouterr().err

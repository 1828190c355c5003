"""Bad input and numerical edge cases: every one gets a clear, specific answer (issue 6).

Three layers:

* a battery of bad command lines run in-process through :func:`vsmlab.cli.main` (exit status, exactly one
  stderr line ``vsmlab: error: ...``, no traceback, the output folder unchanged);
* a handful of the same through a real subprocess (``python -m vsmlab.cli`` and the ``vsmlab`` console
  script), to prove the console behaviour and that ``--debug`` is the only way to get a traceback;
* a battery of bad API calls: the specific :mod:`vsmlab.errors` class, its built-in base, and a one-line
  message that names what was wrong and what is allowed.

Plus the edge cases that are *not* errors: a geometry whose legs never meet builds fine and gives a table
of null cells with one warning line; an empty workspace raises EmptyWorkspaceError only where a result
needs a point.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vsmlab.analysis
from vsmlab.io import atomic_write
from vsmlab.model import design
from vsmlab.errors import (
    ComputationError,
    EmptyWorkspaceError,
    GeometryError,
    InputError,
    JointError,
    LoadCapacityError,
    OptionError,
    ResolutionError,
    SingularPoseError,
    SolutionError,
    SpringLawError,
    UnknownDesignError,
    UnreachablePoseError,
    VsmlabError,
)
from vsmlab.model import SEA, VIA, Passive, joint_from_name
from vsmlab.analysis import configure, disjoint_legs
from vsmlab.model import Leg, Mechanism, parse_solution, symmetric_bases
from vsmlab.analysis import stiffness_table, wssm
from vsmlab.analysis import stiffness_range
from vsmlab.analysis import preload_space
from vsmlab.model import (
    CallableSpring,
    CubicSpring,
    ExponentialSpring,
    LinearSpring,
    SineCubicSpring,
    paper_spring,
    spring_from_spec,
)
from vsmlab.analysis import check_resolution, workspace

# a geometry whose legs can never meet: bases 2e = 1 apart (n = 2), reach r + l = 0.2 each
SHORT = "0.1,0.1,0.5"
SMALL = ["--resolution", "21", "--design", "4R^RR"]


# --------------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------------
def listing(folder: Path) -> dict:
    """Every file under ``folder`` (hidden ones too) with its size: to prove nothing was left behind."""
    return {str(p.relative_to(folder)): p.stat().st_size for p in folder.rglob("*")}


def assert_one_error_line(err: str, expect: str):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected exactly one stderr line, got {lines!r}"
    assert lines[0].startswith("vsmlab: error: "), lines[0]
    assert "Traceback" not in err
    assert "internal error" not in err, lines[0]
    assert expect.lower() in lines[0].lower(), f"{expect!r} not in {lines[0]!r}"


# --------------------------------------------------------------------------------------------------
# the CLI battery (in-process)
# --------------------------------------------------------------------------------------------------
# (id, argv, exit status, text the one stderr line must contain); "{out}" is replaced by an output path
# in the test's folder, "{dir}" by the folder itself, "{file}" by an existing regular file in it.
CLI_CASES = [
    # lengths: negative, zero, NaN, infinite, non-numeric, wrong count; e <= 0
    ("r-negative", ["point", "4R^RR", "--geometry=-0.5,0.25,0.5", "--at", "0,0"], 2, "r=-0.5 must be positive"),
    ("r-negative-no-equals", ["point", "4R^RR", "--geometry", "-0.5,0.25,0.5", "--at", "0,0"], 2,
     "r=-0.5 must be positive"),
    ("value-looks-like-option", ["point", "4R^RR", "--at", "-x,0"], 2, "e.g. --at=-0.5,0.1"),
    ("r-zero", ["point", "4R^RR", "--geometry", "0,0.25,0.5", "--at", "0,0"], 2, "r=0 must be positive"),
    ("l-zero", ["point", "2R^R^R", "--geometry", "0.5,0,0.5", "--at", "0,0"], 2, "l=0 must be positive"),
    ("l-nan", ["point", "4R^RR", "--geometry", "0.5,nan,0.5", "--at", "0,0"], 2, "must be finite"),
    ("r-inf", ["table", "--geometry", "inf,0.25,0.5", "--output", "{out}"], 2, "must be finite"),
    ("r-non-numeric", ["point", "4R^RR", "--geometry", "abc,0.25,0.5", "--at", "0,0"], 2,
     "must be 3 comma-separated numbers"),
    ("geometry-two-numbers", ["table", "--geometry", "0.5,0.25", "--output", "{out}"], 2, "got 2"),
    ("e-zero", ["point", "4R^RR", "--geometry", "0.5,0.25,0", "--at", "0,0"], 2, "e=0 must be positive"),
    ("e-negative", ["table", "--geometry=0.5,0.25,-0.5", "--output", "{out}"], 2, "e=-0.5 must be positive"),
    # r + l too short for any common workspace: point says it plainly (the table case is below)
    ("legs-never-meet-2", ["point", "2R^R^R", "--geometry", SHORT, "--at", "0,0"], 1, "can never meet"),
    ("legs-never-meet-4", ["point", "4R^RR", "--geometry", SHORT, "--at", "0,0"], 1, "workspace of 4R^RR is empty"),
    # designs
    ("unknown-design", ["point", "5R^RR", "--at", "0,0"], 2,
     "unknown design '5R^RR' (did you mean 4R^RR?); allowed: R^2RR+R^RR"),
    ("design-wrong-case", ["point", "4r^rr", "--at", "0,0"], 2, "unknown design"),
    ("unknown-design-table", ["table", "--design", "nope", "--output", "{out}"], 2, "unknown design 'nope'"),
    ("no-design", ["point", "--at", "0,0"], 2, "a design id is needed"),
    # kinematic solution vectors
    ("solution-too-short", ["point", "4R^RR", "--solution", "1,2", "--at", "0,0"], 2, "needs 4 entries of 1 or 2"),
    ("solution-too-long", ["point", "2R^R^R", "--solution", "1,1,1", "--at", "0,0"], 2, "has 3 entries"),
    ("solution-with-3", ["point", "4R^RR", "--solution", "1,2,3,1", "--at", "0,0"], 2, "entry '3' must be 1 or 2"),
    ("solution-with-0", ["point", "3R^RR", "--solution", "0,1,1", "--at", "0,0"], 2, "must be 1 or 2"),
    ("solution-fraction", ["point", "2R^R^R", "--solution", "1.5,1", "--at", "0,0"], 2, "must be 1 or 2"),
    ("solution-letters", ["point", "2R^R^R", "--solution", "a,b", "--at", "0,0"], 2, "must be 1 or 2"),
    # poses: outside, inside a leg's hole, on the boundary, exactly singular, not finite, malformed
    ("pose-outside", ["point", "4R^RR", "--at", "5,5"], 2, "outside the workspace"),
    ("pose-outside-which-leg", ["point", "2R^R^R", "--at", "0.3,0.1"], 2, "0.0562 too far from it; leg 1 reaches"),
    ("pose-in-hole", ["point", "2R^R^R", "--at", "-0.45,0"], 2, "too close to it"),
    ("pose-on-boundary", ["point", "2R^R^R", "--at", "0.25,0"], 1, "singular: condition index 0"),
    ("pose-singular-inside", ["point", "2R^2RR", "--at", "0,0"], 1, "is below the cut-off 0.0001"),
    ("pose-nan", ["point", "4R^RR", "--at", "nan,0"], 2, "--at 'nan,0' must be finite"),
    ("pose-inf", ["point", "4R^RR", "--at", "0,inf"], 2, "must be finite"),
    ("pose-one-number", ["point", "4R^RR", "--at", "0"], 2, "must be 2 comma-separated numbers, got 1"),
    ("pose-letters", ["point", "4R^RR", "--at", "x,y"], 2, "must be 2 comma-separated numbers"),
    ("pose-missing", ["point", "4R^RR"], 2, "--at"),
    # loads
    ("load-beyond-capacity", ["point", "4R^RR", "--at", "0,0", "--load", "1e6,0"], 1, "capacity (leg1.base 31.0063"),
    ("load-beyond-capacity-via", ["point", "2R^2RR", "--at", "0,0.4", "--load", "0,-1e4"], 1, "beyond"),
    ("load-nan", ["point", "4R^RR", "--at", "0,0", "--load", "nan,0"], 2, "--load 'nan,0' must be finite"),
    ("load-three-numbers", ["point", "4R^RR", "--at", "0,0", "--load", "1,2,3"], 2, "got 3"),
    # resolutions
    ("resolution-0", ["table", "--resolution", "0", "--output", "{out}"], 2, "must be in [2, 4001]"),
    ("resolution-1", ["table", "--resolution", "1", "--output", "{out}"], 2, "resolution 1 is too small"),
    ("resolution-negative", ["table", "--resolution=-5", "--output", "{out}"], 2, "too small"),
    ("resolution-1e6", ["table", "--resolution", "1000000", "--output", "{out}"], 2, "GiB"),
    ("resolution-fraction", ["table", "--resolution", "2.5", "--output", "{out}"], 2, "invalid int value"),
    ("resolution-letters", ["table", "--resolution", "abc", "--output", "{out}"], 2, "invalid int value"),
    # options
    ("preload-space-unknown", ["table", "--preload-space", "foo", "--output", "{out}"], 2, "invalid choice"),
    ("format-unknown", ["point", "4R^RR", "--at", "0,0", "--format", "xml"], 2, "invalid choice"),
    ("unknown-command", ["bogus"], 2, "invalid choice"),
    ("unknown-option", ["table", "--resolutoin", "21"], 2, "unrecognized arguments"),
    ("design-and-mechanism", ["point", "4R^RR", "--mechanism", "{out}", "--at", "0,0"], 2, "not both"),
    # unwritable output paths
    ("output-folder-missing", ["table", *SMALL, "--output", "{dir}/missing/table.txt"], 2, "does not exist"),
    ("output-is-a-folder", ["table", *SMALL, "--output", "{dir}"], 2, "it is a folder"),
    ("output-under-a-file", ["table", *SMALL, "--output", "{file}/table.txt"], 2, "does not exist"),
]


# mechanism files for the --mechanism cases, written into the test's folder
_LEGS = """
[[legs]]
base = [-0.5, 0.0]
r = {r1}
l = {l}
base_joint = "sea"
elbow_joint = "passive"
[[legs]]
base = [0.5, {y2}]
r = {r2}
l = {l}
base_joint = "sea"
elbow_joint = "passive"
"""
FIXTURES = {
    "nan.toml": 'name = "nan"\nspring = { kind = "paper" }\n' + _LEGS.format(r1="nan", r2=0.5, l=0.25, y2=0.0),
    "inf.toml": 'name = "inf"\nspring = { kind = "paper" }\n' + _LEGS.format(r1=0.5, r2=0.5, l=0.25, y2="inf"),
    "far.toml": 'name = "far"\nspring = { kind = "paper" }\n' + _LEGS.format(r1=0.1, r2=0.1, l=0.1, y2=0.0),
    "soft.toml": 'name = "soft"\nspring = { kind = "sine-cubic", a = 5.0, b = 0.0 }\n'
                 + _LEGS.format(r1=0.5, r2=0.5, l=0.25, y2=0.0),
    "broken.toml": "this is = not toml [",
    "existing.txt": "keep me\n",
}

# the commands of the other modules (vsmlab map, draw, sweep; mechanism files)
EXTENSION_CASES = [
    ("map-empty-workspace", ["map", "2R^R^R", "--geometry", SHORT, "--resolution", "21", "--output", "m.png"], 1,
     "no workspace point"),
    ("map-resolution-1", ["map", "2R^R^R", "--resolution", "1", "--output", "m.png"], 2, "too small"),
    ("map-resolution-1e6", ["map", "4R^RR", "--resolution", "1000000", "--output", "m.png"], 2, "GiB"),
    ("map-extension", ["map", "2R^R^R", "--resolution", "21", "--output", "m.gif"], 2, "allowed: .png"),
    ("map-folder-missing", ["map", "2R^R^R", "--resolution", "21", "--output", "nodir/m.png"], 2, "does not exist"),
    ("map-data-extension", ["map", "2R^R^R", "--resolution", "21", "--output", "m.png", "--data", "m.txt"], 2,
     "allowed: .csv, .csv.gz, .npz"),
    ("map-dpi-0", ["map", "2R^R^R", "--resolution", "21", "--dpi", "0", "--output", "m.png"], 2, "positive"),
    ("map-quantity", ["map", "2R^R^R", "--quantity", "volume", "--output", "m.png"], 2, "invalid choice"),
    ("map-solution-3", ["map", "2R^R^R", "--solution", "1,3", "--output", "m.png"], 2, "must be 1 or 2"),
    ("draw-outside", ["draw", "2R^R^R", "--at", "5,5", "--output", "d.png"], 2, "outside the workspace"),
    ("draw-empty-workspace", ["draw", "2R^R^R", "--geometry", SHORT, "--output", "d.png"], 1, "no workspace point"),
    ("draw-extension", ["draw", "2R^R^R", "--output", "d.txt"], 2, "allowed: .png"),
    ("draw-no-design", ["draw", "--output", "d.png"], 2, "a design id is needed"),
    ("sweep-l-zero", ["sweep", "2R^R^R", "--r", "0.5", "--l", "0:1:3", "--scheduler", "serial", "--output", "s.csv",
                      "--no-plot"], 2, "positive finite"),
    ("sweep-l-nan", ["sweep", "2R^R^R", "--r", "0.5", "--l", "nan", "--scheduler", "serial", "--output", "s.csv",
                     "--no-plot"], 2, "positive finite"),
    ("sweep-range-malformed", ["sweep", "2R^R^R", "--r", "1:0.5:x", "--l", "0.25", "--scheduler", "serial",
                               "--output", "s.csv", "--no-plot"], 2, "A:B:N"),
    ("sweep-solution-3", ["sweep", "2R^R^R", "--r", "0.5", "--l", "0.25", "--solutions", "1,3", "--scheduler",
                          "serial", "--output", "s.csv", "--no-plot"], 2, "must be 1 or 2"),
    ("sweep-resolution-1", ["sweep", "2R^R^R", "--r", "0.5", "--l", "0.25", "--resolution", "1", "--scheduler",
                            "serial", "--output", "s.csv", "--no-plot"], 2, "too small"),
    ("sweep-unknown-design", ["sweep", "nope", "--r", "0.5", "--l", "0.25", "--scheduler", "serial", "--output",
                              "s.csv", "--no-plot"], 2, "unknown design"),
    ("file-missing", ["point", "--mechanism", "missing.toml", "--at", "0,0"], 2, "cannot read mechanism file"),
    ("file-is-a-folder", ["table", "--mechanism", ".", "--resolution", "21"], 2, "cannot read mechanism file"),
    ("file-not-toml", ["point", "--mechanism", "broken.toml", "--at", "0,0"], 2, "not valid TOML"),
    ("file-length-nan", ["point", "--mechanism", "nan.toml", "--at", "0,0"], 2, "#1.r"),
    ("file-base-inf", ["map", "--mechanism", "inf.toml", "--output", "m.png"], 2, "finite"),
    ("file-non-monotone-spring", ["point", "--mechanism", "soft.toml", "--at", "0,0.5"], 2, "is not positive"),
    ("file-legs-never-meet", ["point", "--mechanism", "far.toml", "--at", "0,0"], 1, "can never meet"),
    ("file-legs-never-meet-map", ["map", "--mechanism", "far.toml", "--resolution", "21", "--output", "m.png"], 1,
     "no workspace point"),
]


@pytest.mark.parametrize("argv, status, expect", [c[1:] for c in CLI_CASES + EXTENSION_CASES],
                         ids=[c[0] for c in CLI_CASES + EXTENSION_CASES])
def test_cli_bad_input(run_cli, argv, status, expect, tmp_path, monkeypatch):
    for name, text in FIXTURES.items():
        (tmp_path / name).write_text(text)
    existing = tmp_path / "existing.txt"
    subs = {"{out}": str(tmp_path / "out.txt"), "{dir}": str(tmp_path), "{file}": str(existing)}
    argv = [subs.get(a, a) for a in argv]
    argv = [a.replace("{dir}", str(tmp_path)).replace("{file}", str(existing)) for a in argv]
    monkeypatch.chdir(tmp_path)
    before = listing(tmp_path)
    rc, out, err = run_cli(*argv)
    assert rc == status, (rc, err)
    assert_one_error_line(err, expect)
    assert out == ""
    assert listing(tmp_path) == before, "the run left a file behind"
    assert all((tmp_path / name).read_text() == text for name, text in FIXTURES.items())


def test_battery_is_large_enough():
    assert len(CLI_CASES) >= 30 and len(EXTENSION_CASES) >= 20
    assert {c[2] for c in CLI_CASES} == {1, 2}


def test_exit_status_follows_the_error_class():
    assert InputError.exit_status == 2 and ComputationError.exit_status == 1
    for cls in (GeometryError, UnknownDesignError, SolutionError, SpringLawError, JointError,
                UnreachablePoseError, OptionError, ResolutionError):
        assert issubclass(cls, InputError) and issubclass(cls, ValueError) and cls.exit_status == 2
    for cls in (SingularPoseError, LoadCapacityError, EmptyWorkspaceError):
        assert issubclass(cls, ComputationError) and issubclass(cls, RuntimeError) and cls.exit_status == 1
    assert issubclass(UnknownDesignError, KeyError)
    assert str(UnknownDesignError("no such design")) == "no such design"  # not quoted like a KeyError


# --------------------------------------------------------------------------------------------------
# edge cases that are not errors, and atomic output
# --------------------------------------------------------------------------------------------------
def test_table_over_geometry_whose_legs_never_meet(run_cli, tmp_path):
    out = tmp_path / "table.json"
    rc, stdout, err = run_cli(*["table", "--geometry", SHORT, "--design", "2R^R^R", "--design", "3R^RR",
                                "--resolution", "21", "--format", "json", "--output", str(out)])
    assert rc == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("vsmlab:")]
    warnings = [ln for ln in lines if ln.startswith("vsmlab: warning:")]
    assert len(warnings) == 1, lines
    assert "empty workspace" in warnings[0] and "wssm null" in warnings[0] and "12 of 12 cells" in warnings[0]
    import json
    data = json.loads(out.read_text())
    assert len(data["rows"]) == 4 + 8
    assert all(row["wssm"] is None and row["points"] == 0 and row["area"] == 0 for row in data["rows"])
    assert sorted(os.listdir(tmp_path)) == ["table.json"]  # no temporary file left


def test_sweep_over_geometry_whose_legs_never_meet(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_cli(*["sweep", "2R^R^R", "--r", "0.1", "--l", "0.1,0.2", "--resolution", "21",
                             "--scheduler", "serial", "--output", "s.csv", "--no-plot"])
    assert rc == 0 and "Traceback" not in err
    import csv
    with (tmp_path / "s.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8 and all(row["wssm"] == "" and row["points"] == "0" for row in rows)


def test_table_text_says_empty(run_cli):
    rc, stdout, err = run_cli(*["table", "--geometry", SHORT, "--design", "2R^R^R", "--resolution", "21"])
    assert rc == 0
    assert stdout.count("empty") == 4  # one per cell, never a number
    assert err.count("\n") == 1


def test_geometry_that_never_meets_is_one_consistent_behaviour():
    """design() builds it (a table or sweep over geometry needs null cells, not a crash); every result
    that needs a point raises EmptyWorkspaceError saying why; aggregates give None."""
    mech = design("2R^R^R", r=0.1, l=0.1, e=0.5)
    why = disjoint_legs(mech)
    assert why is not None and "legs 1 and 2 can never meet" in why and "0.6 short" in why
    ws = workspace(mech, (1, 1), resolution=21)
    assert ws.n_points == 0 and ws.area == 0.0
    with pytest.raises(EmptyWorkspaceError, match="can never meet"):
        ws.require_points()
    with pytest.raises(EmptyWorkspaceError, match="can never meet"):
        configure(mech, [[0.0, 0.0]], (1, 1), strict=True)
    res = wssm(mech, (1, 1), resolution=21)
    assert res.wssm is None and res.points == 0 and res.sv.shape == (0,)
    table = stiffness_table(["2R^R^R", "4R^RR"], r=0.1, l=0.1, e=0.5, resolution=21)
    assert len(table.rows) == 4 + 16 and all(row.wssm is None and row.points == 0 for row in table.rows)
    # without a configure(strict=True) the unreachable pose is just masked
    cfg = configure(mech, [[0.0, 0.0]], (1, 1))
    assert not cfg.valid[0]


def test_legs_that_meet_have_no_disjoint_pair():
    for d in ("R^2RR+R^RR", "2R^R^R", "3R^RR", "4R^RR"):
        assert disjoint_legs(design(d)) is None
        assert workspace(design(d), design(d).solutions()[0], resolution=21).require_points().n_points > 0


def test_disjoint_when_one_reach_lies_in_the_others_hole():
    # leg 2 (reach <= 0.2 from (0.3, 0)) lies inside the hole |x| < 0.9 of leg 1 (r = 1, l = 0.1)
    mech = Mechanism((Leg((0.0, 0.0), 1.0, 0.1, SEA(), Passive()), Leg((0.3, 0.0), 0.1, 0.1, SEA(), Passive())))
    why = disjoint_legs(mech)
    assert why is not None and "|r-l| = 0.9" in why
    assert workspace(mech, (1, 1), resolution=41).n_points == 0


def test_empty_workspace_by_the_condition_filter_is_explained():
    # both legs reach, but only on a set the grid misses: bases 1 apart, reach exactly 0.5 each
    mech = design("2R^R^R", r=0.25, l=0.25, e=0.5)
    assert disjoint_legs(mech) is None
    ws = workspace(mech, (1, 1), resolution=20)  # even N: no grid point at the single meeting point (0, 0)
    assert ws.n_points == 0
    with pytest.raises(EmptyWorkspaceError, match="passes the condition filter"):
        ws.require_points()


def test_atomic_write_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "result.txt"
    with pytest.raises(ValueError):
        with atomic_write(target) as fh:
            fh.write("half of it")
            raise ValueError("boom")
    assert listing(tmp_path) == {}
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(target) as fh:
            fh.write("half of it")
            raise KeyboardInterrupt
    assert listing(tmp_path) == {}
    with atomic_write(target) as fh:
        fh.write("whole")
    assert listing(tmp_path) == {"result.txt": 5}
    with pytest.raises(RuntimeError):  # a failed rewrite keeps the old file intact
        with atomic_write(target) as fh:
            fh.write("new and longer")
            raise RuntimeError
    assert target.read_text() == "whole" and listing(tmp_path) == {"result.txt": 5}


def test_interrupted_table_leaves_no_file(run_cli, tmp_path, monkeypatch):
    import vsmlab.analysis

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(vsmlab.analysis, "stiffness_table", interrupted)
    rc, out, err = run_cli(*["table", *SMALL, "--output", str(tmp_path / "t.txt")])
    assert rc == 130 and err.strip() == "vsmlab: interrupted"
    assert listing(tmp_path) == {}


def test_internal_error_is_one_line_too(run_cli, monkeypatch, tmp_path):
    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug\nsecond line")

    monkeypatch.setattr(vsmlab.analysis, "stiffness_table", broken)  # a bug in the computation
    rc, out, err = run_cli(*["table", *SMALL, "--output", str(tmp_path / "t.txt")])
    assert rc == 1
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: a bug" in err and "--debug" in err
    assert listing(tmp_path) == {}


def test_point_with_indefinite_stiffness_is_said_plainly(run_cli):
    """With the geometric term a preload can make K_x indefinite: ln det is undefined, never a silent NaN,
    and the JSON stays valid (null, not -Infinity)."""
    import json
    rc, out, err = run_cli(*["point", "4R^RR", "--at", "0,0", "--load", "20,0", "--geometric-stiffness",
                             "--format", "json"])
    assert rc == 0
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    undefined = [name for name in ("min", "max") if data[name]["lndet"] is None]
    for name in ("min", "max"):
        det = np.linalg.det(np.asarray(data[name]["K"]))
        if name in undefined:
            assert det <= 0
        else:
            assert det > 0 and data[name]["lndet"] == pytest.approx(math.log(det), abs=1e-9)
    if undefined:  # what the optimiser gives today: the minimum is indefinite
        assert err.count("\n") == 1 and "not positive definite" in err and data["sv"] is None
    else:
        assert err == "" and data["sv"] == pytest.approx(data["max"]["lndet"] - data["min"]["lndet"])


# --------------------------------------------------------------------------------------------------
# the console: a handful of real subprocesses
# --------------------------------------------------------------------------------------------------
VSMLAB = str(Path(sys.executable).with_name("vsmlab"))
SUBPROCESS_CASES = [
    ("module-geometry", [sys.executable, "-m", "vsmlab.cli", "point", "4R^RR", "--geometry", "0,0.25,0.5",
                         "--at", "0,0"], 2, "r=0 must be positive"),
    ("module-singular", [sys.executable, "-m", "vsmlab.cli", "point", "2R^R^R", "--at", "0.25,0"], 1, "singular"),
    ("module-argparse", [sys.executable, "-m", "vsmlab.cli", "table", "--resolution", "abc"], 2, "invalid int"),
    ("script-unwritable", [VSMLAB, "table", *SMALL, "--output", "missing/t.txt"], 2, "does not exist"),
    ("script-empty-workspace", [VSMLAB, "point", "2R^R^R", "--geometry", SHORT, "--at", "0,0"], 1,
     "can never meet"),
]


@pytest.mark.parametrize("cmd, status, expect", [c[1:] for c in SUBPROCESS_CASES],
                         ids=[c[0] for c in SUBPROCESS_CASES])
def test_console_bad_input(cmd, status, expect, tmp_path):
    before = listing(tmp_path)
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == status, proc.stderr
    assert_one_error_line(proc.stderr, expect)
    assert proc.stdout == ""
    assert listing(tmp_path) == before


def test_console_debug_shows_the_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "vsmlab.cli", "--debug", "point", "2R^R^R", "--at", "5,5"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "UnreachablePoseError" in proc.stderr


# --------------------------------------------------------------------------------------------------
# the API battery
# --------------------------------------------------------------------------------------------------
def _cfg(design_id="4R^RR", x=(0.0, 0.0), sol=None, **geometry):
    mech = design(design_id, **geometry)
    return configure(mech, [x], sol or mech.solutions()[0])


def _raises_inverse_beyond_capacity():
    s = paper_spring()
    s.inverse(1.01 * s.torque_max)


API_CASES = [
    # geometry
    ("r-negative", lambda: design("4R^RR", r=-0.5), GeometryError, "r=-0.5 is not allowed"),
    ("r-zero", lambda: design("2R^R^R", r=0.0), GeometryError, "positive finite"),
    ("l-nan", lambda: design("4R^RR", l=float("nan")), GeometryError, "l=nan"),
    ("l-inf", lambda: design("3R^RR", l=math.inf), GeometryError, "l=inf"),
    ("r-non-numeric", lambda: design("4R^RR", r="abc"), GeometryError, "'abc' is not a number"),
    ("e-zero", lambda: design("4R^RR", e=0.0), GeometryError, "e=0.0"),
    ("e-negative", lambda: design("2R^2RR", e=-1.0), GeometryError, "e=-1.0"),
    ("legs-one", lambda: Mechanism((Leg((0, 0), 1, 1, SEA(), SEA()),)), GeometryError, "at least 2 legs"),
    ("bases-coincide", lambda: Mechanism((Leg((0, 0), 1, 1, SEA()), Leg((0, 0), 1, 1, SEA()))), GeometryError,
     "same base"),
    ("base-nan", lambda: Leg((math.nan, 0.0), 1, 1), GeometryError, "must be finite"),
    ("base-one-number", lambda: Leg((0.0,), 1, 1), GeometryError, "two numbers"),
    ("n-legs-1", lambda: symmetric_bases(1, 0.5), GeometryError, "integer >= 2"),
    ("n-legs-fraction", lambda: symmetric_bases(2.5, 0.5), GeometryError, "integer >= 2"),
    # designs and joints
    ("unknown-design", lambda: design("5R^RR"), UnknownDesignError, "allowed: R^2RR+R^RR, 2R^2RR"),
    ("unknown-design-keyerror", lambda: design("RR"), KeyError, "unknown design"),
    ("no-actuation", lambda: Mechanism((Leg((0, 0), 1, 1), Leg((1, 0), 1, 1))), JointError, "needs at least 2"),
    ("joint-not-a-joint", lambda: Leg((0, 0), 1, 1, "sea"), JointError, "must be a Joint"),
    ("joint-unknown", lambda: joint_from_name("spring"), JointError, "allowed: passive, sea, via"),
    ("joint-passive-spring", lambda: joint_from_name("passive", paper_spring()), JointError, "no spring"),
    ("sea-not-a-law", lambda: SEA("paper"), JointError, "needs a SpringLaw"),
    ("via-not-a-law", lambda: VIA(5.0), JointError, "needs a SpringLaw"),
    # solution vectors
    ("solution-short", lambda: parse_solution([1, 2], 4), SolutionError, "needs 4 entries of 1 or 2"),
    ("solution-with-3", lambda: parse_solution([1, 2, 3, 1], 4), SolutionError, "entry 3 must be 1 or 2"),
    ("solution-fraction", lambda: parse_solution([1.5, 1], 2), SolutionError, "must be 1 or 2"),
    ("solution-string", lambda: parse_solution("1,x", 2), SolutionError, "'x' must be 1 or 2"),
    ("solution-not-a-sequence", lambda: parse_solution(7, 2), SolutionError, "sequence of 1s and 2s"),
    ("solution-in-configure", lambda: configure(design("3R^RR"), [[0, 0]], (1, 1)), SolutionError, "3 legs"),
    # poses
    ("pose-nan", lambda: configure(design("4R^RR"), [[math.nan, 0]], (1, 1, 1, 1)), InputError, "NaN or infinite"),
    ("pose-inf", lambda: configure(design("4R^RR"), [[0, -math.inf]], (1, 1, 1, 1)), InputError, "finite"),
    ("pose-shape", lambda: configure(design("4R^RR"), [0, 0, 0], (1, 1, 1, 1)), InputError, "shape (..., 2)"),
    ("pose-text", lambda: configure(design("4R^RR"), "here", (1, 1, 1, 1)), InputError, "numbers of shape"),
    ("pose-outside", lambda: configure(design("2R^R^R"), [[0.3, 0.1]], (1, 1), strict=True),
     UnreachablePoseError, "0.806226 from the base of leg 1, 0.0562 too far from it; leg 1 reaches distances "
     "[0.25, 0.75]"),
    ("pose-outside-later-leg", lambda: configure(design("4R^RR"), [[-0.6, 0.3]], (1, 1, 1, 1), strict=True),
     UnreachablePoseError, "1 from the base of leg 3, 0.25 too far from it"),
    ("pose-in-hole", lambda: configure(design("2R^R^R"), [[-0.45, 0]], (1, 1), strict=True),
     UnreachablePoseError, "too close to it"),
    ("pose-on-boundary", lambda: configure(design("2R^R^R"), [[0.25, 0]], (1, 1), strict=True),
     SingularPoseError, "condition index 0 is below the cut-off"),
    ("pose-singular-inside", lambda: configure(design("2R^2RR"), [[0, 0]], (1, 1), strict=True),
     SingularPoseError, "singular"),
    ("pose-legs-never-meet", lambda: configure(design("3R^RR", r=0.1, l=0.1), [[0, 0]], (1, 1, 1), strict=True),
     EmptyWorkspaceError, "can never meet"),
    ("cutoff-nan", lambda: configure(design("4R^RR"), [[0, 0]], (1, 1, 1, 1), condition_cutoff=math.nan),
     InputError, "must be a number in [0, 1)"),
    ("cutoff-one", lambda: workspace(design("4R^RR"), (1, 1, 1, 1), resolution=21, condition_cutoff=1.0),
     InputError, "in [0, 1)"),
    # spring laws: non-monotone, even, non-finite, wrong derivative, beyond the domain
    ("law-non-monotone", lambda: SineCubicSpring(a=5.0, b=0.0), SpringLawError, "is not positive"),
    ("law-decreasing", lambda: LinearSpring(k=-1.0), SpringLawError, "strictly increasing"),
    ("law-even", lambda: CallableSpring(lambda g: g**2 + 1e-3 * g, lambda g: 2 * g + 1e-3, gamma_max=1.0),
     SpringLawError, "not odd"),
    ("law-paper-misprint", lambda: CallableSpring(lambda g: 5 * np.sin(g) * g**3,
                                                  lambda g: 5 * np.cos(g) * g**3 + 15 * np.sin(g) * g**2),
     SpringLawError, "not odd"),
    ("law-nan", lambda: CallableSpring(lambda g: g * np.nan, lambda g: g * np.nan), SpringLawError, "not finite"),
    ("law-wrong-derivative", lambda: CallableSpring(lambda g: g**3 + g, lambda g: 2 * g**2 + 1), SpringLawError,
     "not the derivative"),
    ("law-no-callables", lambda: CallableSpring(), SpringLawError, "needs callables"),
    ("law-parameter-nan", lambda: CubicSpring(k1=math.nan), SpringLawError, "k1=nan is not finite"),
    ("law-gamma-max-zero", lambda: SineCubicSpring(gamma_max=0.0), SpringLawError, "gamma_max=0.0 must be a positive"),
    ("law-gamma-max-inf", lambda: LinearSpring(gamma_max=math.inf), SpringLawError, "not finite"),
    ("law-exponential-overflow", lambda: ExponentialSpring(k=1.0, a=1.0, gamma_max=800.0), SpringLawError,
     "not finite at gamma="),
    ("law-cubic-beyond-domain", lambda: CubicSpring(k1=5.0, k3=-1.0, gamma_max=3.0), SpringLawError,
     "on [0, gamma_max]"),
    ("law-sine-beyond-domain", lambda: SineCubicSpring(a=5.0, b=0.2, gamma_max=math.pi), SpringLawError,
     "is not positive"),
    ("law-unknown-kind", lambda: spring_from_spec({"kind": "rubber"}), SpringLawError, "allowed: cubic"),
    ("law-unknown-parameter", lambda: spring_from_spec({"kind": "cubic", "k9": 1}), SpringLawError, "allowed: "),
    ("law-parameter-text", lambda: spring_from_spec({"kind": "linear", "k": "5"}), SpringLawError, "must be a number"),
    ("law-inverse-beyond", _raises_inverse_beyond_capacity, SpringLawError, "exceeds the largest"),
    # resolutions
    ("resolution-0", lambda: check_resolution(0), ResolutionError, "must be in [2, 4001]"),
    ("resolution-1", lambda: workspace(design("4R^RR"), (1, 1, 1, 1), resolution=1), ResolutionError, "too small"),
    ("resolution-1e6", lambda: check_resolution(10**6), ResolutionError, "1,000,000,000,000 grid points"),
    ("resolution-fraction", lambda: check_resolution(20.5), ResolutionError, "must be an integer"),
    ("resolution-text", lambda: wssm(design("2R^R^R"), (1, 1), resolution="fine"), ResolutionError, "integer"),
    ("resolution-nan", lambda: check_resolution(math.nan), ResolutionError, "integer"),
    ("table-resolution-0", lambda: stiffness_table(["4R^RR"], resolution=0), ResolutionError, "too small"),
    ("table-unknown-design", lambda: stiffness_table(["4R^RR", "x"], resolution=21), UnknownDesignError, "'x'"),
    # preload spaces, methods, loads
    ("space-unknown", lambda: preload_space(_cfg(), kind="ker"), OptionError, "allowed: consistent, paper"),
    ("method-unknown", lambda: stiffness_range(_cfg(), method="fast"), OptionError, "allowed: "),
    ("method-exact-with-load", lambda: stiffness_range(_cfg(), load=(1, 0), method="exact"), OptionError, "exact"),
    ("load-nan", lambda: stiffness_range(_cfg(), load=(math.nan, 0)), InputError, "two finite numbers"),
    ("load-three", lambda: stiffness_range(_cfg(), load=(1, 2, 3)), InputError, "two finite numbers"),
    ("load-text", lambda: stiffness_range(_cfg(), load="heavy"), InputError, "two numbers"),
    ("wssm-space-unknown", lambda: wssm(design("2R^R^R"), (1, 1), resolution=21, space="x"), OptionError, "allowed"),
    ("wssm-empty-space-unknown", lambda: wssm(design("2R^R^R", r=0.1, l=0.1), (1, 1), resolution=21, space="x"),
     OptionError, "allowed"),
]


@pytest.mark.parametrize("call, cls, expect", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_api_bad_input(call, cls, expect):
    with pytest.raises(cls) as info:
        call()
    exc = info.value
    assert isinstance(exc, VsmlabError), f"{type(exc).__name__} is not a VsmlabError"
    msg = str(exc)
    assert "\n" not in msg, "a message must fit on the one stderr line"
    assert expect in msg, f"{expect!r} not in {msg!r}"


def test_unreachable_message_numbers_are_right():
    """'which leg, by how much': the distance and the shortfall in the message are the real ones."""
    mech = design("4R^RR")
    x = np.array([0.9, 0.9])
    with pytest.raises(UnreachablePoseError) as info:
        configure(mech, [x], (1, 1, 1, 1), strict=True)
    dist = np.hypot(*(x - mech.bases[0]))
    assert f"{dist:.6g} from the base of leg 1" in str(info.value)
    assert f"{dist - 0.75:.3g} too far" in str(info.value)


def test_load_beyond_capacity_is_flagged_not_averaged():
    """The API marks such poses infeasible with NaN results (the CLI turns that into LoadCapacityError);
    wssm counts them as infeasible and never averages them."""
    cfg = _cfg()
    res = stiffness_range(cfg, load=(1e6, 0.0))
    assert not res.feasible[0]
    assert np.isnan(res.minimum.lndet[0]) and np.isnan(res.maximum.lndet[0])
    w = wssm(design("3R^RR"), (1, 1, 1), resolution=21, load=(1e6, 0.0))
    assert w.wssm is None and w.infeasible == w.points > 0


def test_singular_poses_are_filtered_not_nan():
    """Unreachable and singular poses are masked (valid False) in a batch; the workspace keeps none."""
    mech = design("2R^R^R")
    cfg = configure(mech, [[0.25, 0.0], [0.0, 0.0], [5.0, 5.0]], (1, 1))
    assert cfg.valid.tolist() == [False, True, False]
    assert cfg.condition[0] < 1e-4 and cfg.condition[2] == 0.0
    res = stiffness_range(cfg)
    assert np.isfinite(res.sv[1]) and np.isnan(res.sv[[0, 2]]).all()
    ws = workspace(mech, (1, 1), resolution=41)
    assert np.all(ws.config.condition >= 1e-4)
    assert np.all(np.isfinite(wssm(mech, (1, 1), resolution=41).sv))


@pytest.mark.parametrize("load, geometric", [(None, False), ((10.0, 0.0), True), ((1e6, 0.0), False)])
def test_every_workspace_point_is_accounted_for(load, geometric):
    """No silent NaN in wssm: every point is averaged, infeasible (load beyond capacity) or undefined
    (an extreme K_x not positive definite, with the geometric term)."""
    w = wssm(design("3R^RR"), (1, 1, 1), resolution=15, load=load, geometric=geometric)
    finite = int(np.sum(w.range.feasible & np.isfinite(w.sv)))
    assert finite + w.infeasible + w.undefined == w.points > 0
    assert (w.wssm is None) == (finite == 0)
    if w.wssm is not None:
        assert w.wssm == pytest.approx(float(np.mean(w.sv[np.isfinite(w.sv)])))
    if load is None:
        assert w.undefined == 0 and w.infeasible == 0

"""Task files: what they hold once checked, the candidates they build, and bad files (one line, exit 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsmlab.errors import FileFormatError, InputError, UnknownDesignError
from vsmlab.model import DESIGN_IDS, design
from vsmlab.synthesis import (candidate_mechanism, evaluate_candidate, load_task, region_grid, task_from_text)

from .conftest import SMALL_TASK


def test_the_example_task_reads_as_the_issue_writes_it(examples_dir):
    task = load_task(examples_dir / "pick-and-place.toml")
    assert task.name == "pick and place"
    assert task.designs == ("3R^RR", "4R^RR", "2R^R^R")
    assert [(v.name, v.low, v.high) for v in task.variables] == [("r", 0.2, 0.6), ("l", 0.2, 0.6)]
    assert task.fixed == (("e", 0.5),)
    assert task.region.kind == "workspace" and task.resolution == 101 and task.load == (0.0, -5.0)
    assert task.solution == "best" and task.min_condition == 1e-4
    assert [(g.sense, g.label) for g in task.objectives] == [("maximise", "wssm")]
    assert [(g.label, g.min, g.max) for g in task.constraints] == [("area", 0.25, None)]


def test_the_wide_example_is_the_same_task_in_a_wider_space(examples_dir):
    issue = load_task(examples_dir / "pick-and-place.toml")
    wide = load_task(examples_dir / "pick-and-place-wide.toml")
    assert wide.designs == DESIGN_IDS
    assert [(v.name, v.low, v.high) for v in wide.variables] == [("r", 0.1, 0.6), ("l", 0.2, 0.8)]
    assert wide.fixed == issue.fixed
    # everything that decides an evaluation other than the space: the paper designs' baseline is the same
    for part in ("region", "resolution", "load", "solution", "min_condition", "objectives", "constraints"):
        assert getattr(wide, part) == getattr(issue, part), part
    assert set(issue.designs) < set(wide.designs)
    for d in wide.designs:  # the paper's geometries A and B lie inside the space
        for r, l in ((0.5, 0.25), (0.4, 0.4)):
            assert candidate_mechanism(wide, {"design": d, "r": r, "l": l}) == design(d, r, l, 0.5)


def test_a_candidate_of_a_paper_design_is_that_design():
    task = task_from_text(SMALL_TASK)
    mech = candidate_mechanism(task, {"design": "3R^RR", "r": 0.45, "l": 0.3})
    assert mech == design("3R^RR", 0.45, 0.3, 0.5)


def test_every_kind_of_variable_changes_what_it_names():
    task = task_from_text("""
[design]
designs = ["3R^RR"]
[design.variables]
r = 0.4
l = 0.4
"leg2.r" = [0.3, 0.5]
"leg3.l" = 0.35
e = [0.4, 0.6]
"leg1.angle" = [80, 100]
"springs.paper.a" = [2, 8]
platform = [0.0, 0.2]
[[objectives]]
maximise = "wssm"
""")
    mech = candidate_mechanism(task, {"leg2.r": 0.45, "e": 0.55, "leg1.angle": 95.0, "springs.paper.a": 6.0,
                                      "platform": 0.1})
    assert mech.r.tolist() == [0.4, 0.45, 0.4] and mech.l.tolist() == [0.4, 0.4, 0.35]
    assert np.allclose(np.linalg.norm(mech.bases, axis=1), 0.55)
    assert math.degrees(math.atan2(mech.bases[0, 1], mech.bases[0, 0])) == pytest.approx(95.0)
    assert np.allclose(mech.bases[1:], design("3R^RR", e=0.55).bases[1:])  # the other bases stay on the layout
    assert {c.joint.spring.a for c in mech.actuated} == {6.0}
    assert mech.platform is not None and mech.platform_radius == pytest.approx(0.1)
    assert candidate_mechanism(task, {"platform": 0.0}).platform is None


def test_a_mechanism_file_task_varies_that_file(write_task, examples_dir):
    path = write_task(f"""
[design]
mechanism = "{(examples_dir / 'via-sea-passive.toml').as_posix()}"
variables = {{r = [0.3, 0.6]}}
[task]
resolution = 11
[[objectives]]
minimise = "link-length"
""")
    task = load_task(path)
    assert not task.is_paper and len(task.bases) == 1
    mech = candidate_mechanism(task, {"r": 0.5})
    assert set(mech.r.tolist()) == {0.5}
    ev = evaluate_candidate(task, {"r": 0.5})
    assert ev.state == "complete" and ev.values[0] == pytest.approx(float(np.sum(mech.r + mech.l)))


@pytest.mark.parametrize("region, count", [
    ("{rectangle = [0.0, 0.2, 0.0, 0.1]}", 9 * 9),
    ("{disc = [0.0, 0.0, 0.2]}", None),
    ("{polygon = [[0.0, 0.0], [0.2, 0.0], [0.0, 0.2]]}", 45),  # the triangle's 9 + 8 + ... + 1 grid points
])
def test_region_grids_keep_the_points_inside(region, count):
    task = task_from_text(f"""
[design]
designs = ["3R^RR"]
[task]
region = {region}
resolution = 9
[[objectives]]
maximise = "coverage"
""")
    pts, cell, xs, ys, mask = region_grid(task.region, 9)
    assert pts.shape == (int(mask.sum()), 2) and cell > 0
    if count is not None:
        assert len(pts) == count
    else:  # the disc: every kept point within the radius, every dropped one outside
        gx, gy = np.meshgrid(xs, ys)
        assert np.all(np.hypot(gx, gy)[mask] <= 0.2 + 1e-12) and np.all(np.hypot(gx, gy)[~mask] > 0.2)


BAD = [
    # unknown variable
    ("[design]\ndesigns = ['3R^RR']\nvariables = {x = [0, 1]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, r"design\.variables\.x: unknown variable 'x'; allowed: r, l, e"),
    ("[design]\ndesigns = ['2R^R^R']\nvariables = {'leg3.r' = [0.2, 0.4]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "leg 3 does not exist"),
    ("[design]\ndesigns = ['3R^RR']\nvariables = {'springs.bench.a' = [1, 2]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "no spring law named 'bench'"),
    ("[design]\ndesigns = ['3R^RR']\nvariables = {'springs.paper.k' = [1, 2]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "has no parameter 'k'; allowed: a, b, gamma_max"),
    # bounds reversed
    ("[design]\ndesigns = ['3R^RR']\nvariables = {r = [0.6, 0.2]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, r"design\.variables\.r: the bounds are reversed: got \[0.6, 0.2\], expected \[low, high\]"),
    ("[design]\ndesigns = ['3R^RR']\nvariables = {r = [-0.1, 0.2]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "expected positive bounds"),
    # unknown objective
    ("[design]\ndesigns = ['3R^RR']\n[[objectives]]\nmaximise = 'stiffness'",
     FileFormatError, r"unknown objective 'stiffness'; allowed: wssm, area, coverage, lndet-min"),
    ("[design]\ndesigns = ['3R^RR']\n[[objectives]]\nmaximise = 'kdir-max'",
     FileFormatError, "kdir-max needs direction = DEGREES"),
    ("[design]\ndesigns = ['3R^RR']\n[[constraints]]\nquantity = 'area'\nmin = 0.2\n",
     FileFormatError, r"at least one \[\[objectives\]\] table is needed"),
    ("[design]\ndesigns = ['3R^RR']\n[[objectives]]\nmaximise = 'wssm'\n[[constraints]]\nquantity = 'area'",
     FileFormatError, "a constraint needs min = V, max = V or both"),
    # empty region
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregion = {disc = [0, 0, 0]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, r"task\.region\.disc: the region is empty: the radius 0 must be positive"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregion = {rectangle = [0.2, 0.1, 0, 1]}\n[[objectives]]\n"
     "maximise = 'wssm'", FileFormatError, "the region is empty: expected x0 < x1 and y0 < y1"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregion = {polygon = [[0, 0], [1, 1], [2, 2]]}\n[[objectives]]\n"
     "maximise = 'wssm'", FileFormatError, "the polygon's vertices enclose no area"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregion = {polygon = [[0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5]]}\n"
     "resolution = 2\n[[objectives]]\nmaximise = 'wssm'", FileFormatError, "no point of its 2 x 2 grid lies inside"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregion = 'everywhere'\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "expected \"workspace\" or a table"),
    # the rest of the file
    ("[design]\ndesigns = ['4RRR']\n[[objectives]]\nmaximise = 'wssm'", UnknownDesignError, "did you mean 4R\\^RR"),
    ("[design]\ndesigns = ['3R^RR']\nmechanism = 'x.toml'\n[[objectives]]\nmaximise = 'wssm'", FileFormatError,
     "give either designs"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nsolution = '1-1'\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "task.solution"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nresolution = 1\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "task.resolution"),
    ("[design]\ndesigns = ['3R^RR']\n[task]\nregions = 'workspace'\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, r"task\.regions: unknown key; allowed: region, resolution"),
    ("[design]\ndesigns = ['2R^2RR']\nvariables = {platform = [0.0, 0.1]}\n[[objectives]]\nmaximise = 'wssm'",
     FileFormatError, "2R\\^2RR cannot hold a platform"),
    ("[design\ndesigns = 1", FileFormatError, "not valid TOML"),
    # a platform's eigenvalues are of K' = D K_X D, D following the platform radius: not comparable across candidates
    ("[design]\ndesigns = ['4R^RR']\nvariables = {platform = [0.05, 0.1]}\n[[objectives]]\nmaximise = 'lambda-min-max'",
     FileFormatError, "not a synthesis objective on a platform"),
]


@pytest.mark.parametrize("text, error, match", BAD)
def test_bad_task_files_raise_one_specific_error(text, error, match):
    with pytest.raises(error, match=match) as info:
        task_from_text(text, source="bad.toml")
    assert isinstance(info.value, InputError) and "\n" not in str(info.value)
    assert str(info.value).startswith("bad.toml: ")


@pytest.mark.parametrize("text, error, match", BAD[:4] + BAD[4:5] + BAD[6:7] + BAD[10:11])
def test_bad_task_files_are_one_line_and_exit_2(text, error, match, write_task, run_cli, tmp_path):
    path = write_task(text)
    status, out, err = run_cli("synthesize", path, "--scheduler", "serial", "--output", tmp_path / "out")
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("vsmlab: error: ") and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing started, nothing written

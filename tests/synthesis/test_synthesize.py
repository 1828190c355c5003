"""The synthesis in this process: the optimum of a 1-D task, the round trip of best.toml, failures, seeds,
several objectives, resuming after a kill, and the command line."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from vsmlab import load_mechanism
from vsmlab.synthesis import (STUDY_FILE, evaluate_candidate, evaluate_mechanism, load_task, synthesize,
                              task_from_text, write_outputs)

from .conftest import ONE_D_TASK, SMALL_TASK


def test_the_optimum_of_a_one_variable_task_is_found():
    """Brute force on 41 values of r knows the optimum (inside the interval); 30 evaluations find it."""
    task = task_from_text(ONE_D_TASK)
    rs = np.linspace(0.3, 0.7, 41)
    values = [evaluate_candidate(task, {"r": r}).values[0] for r in rs]
    k = int(np.argmax(values))
    assert 0 < k < len(rs) - 1  # an inside optimum, not an end of the interval
    res = synthesize(task, evaluations=30, seed=3, scheduler="serial", baseline=False)
    assert res.best is not None and res.computed == 30
    assert res.best.values[0] >= values[k] - 1e-3
    assert abs(res.best.params["r"] - rs[k]) <= 0.03


def test_serial_with_a_seed_is_deterministic():
    task = task_from_text(SMALL_TASK)
    runs = [synthesize(task, evaluations=12, seed=5, scheduler="serial", baseline=False) for _ in range(2)]
    assert [e.params for e in runs[0].evaluations] == [e.params for e in runs[1].evaluations]
    assert [e.values for e in runs[0].evaluations] == [e.values for e in runs[1].evaluations]
    other = synthesize(task, evaluations=12, seed=6, scheduler="serial", baseline=False)
    assert [e.params for e in other.evaluations] != [e.params for e in runs[0].evaluations]


def test_the_kernels_are_compiled_before_the_first_probe_is_timed(monkeypatch):
    """Where Numba's cache is stale, the probes would time the compilation: it comes first, with a note."""
    import vsmlab.analysis.certified as certified

    events = []
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: False)
    monkeypatch.setattr(certified, "load_kernels", lambda: events.append("compile"))
    task = task_from_text(SMALL_TASK)
    synthesize(task, evaluations=3, seed=1, scheduler="serial", baseline=False,
               note=lambda text: events.append(text.split(" (")[0]),
               callback=lambda ev, best: events.append("evaluation"))
    assert events[:3] == ["compiling the certified optimiser's kernels first", "compile", "evaluation"]
    assert events.count("compile") == 1
    events.clear()
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: True)
    synthesize(task, evaluations=2, seed=1, scheduler="serial", baseline=False, callback=lambda ev, best: None)
    assert events == []


def test_best_toml_gives_back_the_recorded_objective(tmp_path, run_cli):
    task = task_from_text(SMALL_TASK)
    res = synthesize(task, evaluations=15, seed=1, scheduler="serial", output=tmp_path)
    written = write_outputs(res)
    best = res.best
    assert best is not None and str(tmp_path / "best.toml") in written
    mech = load_mechanism(tmp_path / "best.toml")
    again = evaluate_mechanism(task, mech, solution=best.solution)
    assert again.values == best.values and again.quantities == best.quantities
    # and the table command computes the same wssm in the recorded solution's column
    status, out, err = run_cli("table", "--mechanism", tmp_path / "best.toml", "--resolution", "17", "--load", "0,-5",
                               "--format", "json")
    assert status == 0, err
    rows = {tuple(r["solution"]): r["wssm"] for r in json.loads(out)["rows"]}
    assert rows[best.solution] == best.values[0]


def test_failed_evaluations_are_stored_with_their_reason_and_the_study_goes_on(tmp_path):
    task = task_from_text("""
[design]
designs = ["2R^R^R"]
variables = {r = [0.15, 0.4], l = [0.15, 0.4]}
[task]
resolution = 13
[[objectives]]
maximise = "wssm"
""")
    res = synthesize(task, evaluations=14, seed=2, scheduler="serial", output=tmp_path, baseline=False)
    failed = [e for e in res.evaluations if e.state == "failed"]
    done = [e for e in res.evaluations if e.state == "complete"]
    assert failed and done and len(res.evaluations) == 14
    for e in failed:  # bases 1 apart: r + l < 0.5 can never meet
        assert e.reason.startswith("the legs never meet") and e.params["r"] + e.params["l"] < 0.5
    assert all(e.params["r"] + e.params["l"] >= 0.5 for e in done)
    write_outputs(res)
    text = (tmp_path / "study.csv").read_text().splitlines()
    assert len(text) == 15 and sum(",failed," in line and "never meet" in line for line in text) == len(failed)
    # a value that makes no valid mechanism, and a region no candidate reaches
    bad_spring = task_from_text("[design]\ndesigns = ['3R^RR']\nvariables = {'springs.paper.a' = [-8, 8]}\n"
                                "[task]\nresolution = 9\n[[objectives]]\nmaximise = 'wssm'")
    ev = evaluate_candidate(bad_spring, {"springs.paper.a": -6.0})
    assert ev.state == "failed" and ev.reason.startswith("not a valid mechanism")
    far = task_from_text("[design]\ndesigns = ['3R^RR']\n[task]\nregion = {disc = [5, 5, 0.1]}\nresolution = 5\n"
                         "[[objectives]]\nmaximise = 'wssm'")
    res = synthesize(far, evaluations=2, seed=0, scheduler="serial", baseline=False)
    assert res.best is None and all(e.reason.startswith("empty: no point of the region") for e in res.evaluations)
    # on the workspace: a load no point holds, and lengths whose legs meet at no point of the grid
    heavy = task_from_text("[design]\ndesigns = ['3R^RR']\nvariables = {r = [0.1, 0.6], l = [0.2, 0.8]}\n"
                           "[task]\nresolution = 9\nload = [0, -1e6]\n[[objectives]]\nmaximise = 'wssm'")
    assert evaluate_candidate(heavy, {"r": 0.4, "l": 0.4}).reason == (
        "empty: no workspace point holds the load, for every kinematic solution")
    assert evaluate_candidate(heavy, {"r": 0.2, "l": 0.78}).reason == (
        "empty: the workspace has no point on the grid, for every kinematic solution")


def test_several_objectives_give_a_pareto_front_of_mechanism_files(tmp_path):
    task = task_from_text("""
[design]
designs = ["3R^RR", "2R^R^R"]
variables = {r = [0.25, 0.6], l = [0.25, 0.6]}
[task]
resolution = 13
[[objectives]]
maximise = "wssm"
[[objectives]]
minimise = "link-length"
""")
    res = synthesize(task, evaluations=16, seed=4, scheduler="serial", output=tmp_path, baseline=False)
    front = res.pareto
    assert len(front) >= 2
    ok = [e for e in res.evaluations if e.feasible]
    for e in front:  # nobody is better in both
        assert not any(o.values[0] > e.values[0] and o.values[1] < e.values[1] for o in ok)
    for e in ok:  # and every other evaluation is dominated by (or equal to) one on the front
        assert e in front or any(f.values[0] >= e.values[0] and f.values[1] <= e.values[1] for f in front)
    write_outputs(res)
    assert not (tmp_path / "best.toml").exists()
    files = sorted((tmp_path / "pareto").glob("*.toml"))
    assert len(files) == len(front)
    lines = (tmp_path / "pareto.csv").read_text().splitlines()
    assert len(lines) == len(front) + 1 and lines[0].startswith("file,trial,state,design,r,l,solution,wssm")
    for ev, path in zip(sorted(front, key=lambda e: e.number), files):
        again = evaluate_mechanism(task, load_mechanism(path), solution=ev.solution)
        assert again.values == ev.values


def test_a_stored_study_is_continued_and_never_mixed(tmp_path):
    task = task_from_text(SMALL_TASK)
    first = synthesize(task, evaluations=6, seed=1, scheduler="serial", output=tmp_path, baseline=False)
    more = synthesize(task, evaluations=10, scheduler="serial", output=tmp_path, resume=True, baseline=False)
    assert (first.computed, more.resumed, more.computed, more.seed) == (6, 6, 4, 1)
    assert [e.number for e in more.evaluations] == list(range(10))
    assert more.evaluations[:6] == first.evaluations
    done = synthesize(task, evaluations=10, scheduler="serial", output=tmp_path, baseline=False)
    assert done.computed == 0 and len(done.evaluations) == 10
    other = task_from_text(SMALL_TASK.replace("min = 0.25", "min = 0.3"))
    with pytest.raises(Exception, match="holds a study of another task"):
        synthesize(other, evaluations=10, scheduler="serial", output=tmp_path)
    with pytest.raises(Exception, match="holds no study"):
        synthesize(task, evaluations=10, scheduler="serial", output=tmp_path / "none", resume=True)


def _finished(db):
    if not os.path.exists(db):
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as con:
            return con.execute("select count(*) from trials where state in ('COMPLETE', 'FAIL')").fetchone()[0]
    except sqlite3.OperationalError:  # the schema is being created
        return 0


def test_resume_after_a_kill_ends_with_the_same_evaluations_and_no_duplicates(write_task, tmp_path):
    """SIGKILL the command halfway through, run it again: N evaluations, each stored once."""
    path = write_task(SMALL_TASK.replace("resolution = 17", "resolution = 25"))
    out = tmp_path / "study"
    argv = [sys.executable, "-m", "vsmlab.cli", "synthesize", str(path), "--evaluations", "24", "--seed", "1",
            "--scheduler", "serial", "--output", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and _finished(out / STUDY_FILE) < 8 and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = _finished(out / STUDY_FILE)
    assert 8 <= killed_at < 24  # killed halfway, not after the end
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{24 - killed_at} computed, {killed_at} resumed" in done.stdout
    rows = (out / "study.csv").read_text().splitlines()[1:]
    trials = [int(r.split(",")[0]) for r in rows]
    assert len(rows) == 24 and len(set(trials)) == 24
    params = [tuple(r.split(",")[2:5]) for r in rows]
    assert len(set(params)) == 24  # no candidate evaluated twice
    task = load_task(path)
    best = load_mechanism(out / "best.toml")
    line = [r for r in rows if r.split(",")[0] == best.name.split("trial ")[1].rstrip(")")][0]
    assert line.split(",")[1] == "complete"
    assert evaluate_mechanism(task, best).values[0] >= float(line.split(",")[6]) - 1e-12


def test_cli_writes_every_output_and_continues(write_task, tmp_path, run_cli):
    path = write_task(SMALL_TASK)
    out = tmp_path / "o"
    status, stdout, err = run_cli("synthesize", path, "--evaluations", "8", "--seed", "2", "--scheduler", "serial",
                                  "--output", out)
    assert status == 0, err
    assert "vsmlab: note: 6 evaluations at about" in err and "the first evaluations, one per design" in err
    assert stdout.startswith("synthesize 'small': 8 evaluations (8 computed, 0 resumed")
    assert "best (trial " in stdout and "best paper design on this task: 2R^2RR" in stdout
    for name in ("best.toml", "study.csv", "paper.csv", "convergence.png", "pareto.png", "comparison.png",
                 "study.db"):
        assert (out / name).is_file(), name
    from PIL import Image
    for name in ("convergence.png", "pareto.png", "comparison.png"):
        with Image.open(out / name) as im:
            assert im.size[0] > 500 and im.size[1] > 400
    assert len((out / "paper.csv").read_text().splitlines()) == 13  # six designs at A and B
    status, stdout, err = run_cli("synthesize", path, "--evaluations", "10", "--scheduler", "serial", "--output",
                                  out, "--resume")
    assert status == 0, err
    assert "10 evaluations (2 computed, 8 resumed" in stdout and "seed 2" in stdout
    status, _, err = run_cli("synthesize", path, "--scheduler", "nowhere", "--output", out)
    assert status == 2 and err.count("\n") == 1 and "tcp://host:8786" in err


def test_directional_quantities_are_the_certified_ranges_summarised_over_the_region():
    from vsmlab.analysis import configure, directional_range
    from vsmlab.synthesis import candidate_mechanism, region_grid
    task = task_from_text("""
[design]
designs = ["3R^RR"]
variables = {r = [0.3, 0.6], l = 0.4}
[task]
region = {disc = [0, 0, 0.1]}
resolution = 5
load = [0, -2]
solution = "1-1-1"
[[objectives]]
maximise = "kdir-max"
direction = 90
statistic = "min"
[[constraints]]
quantity = "anisotropy-min"
max = 3
""")
    ev = evaluate_candidate(task, {"r": 0.45})
    assert ev.state == "complete" and ev.points == 13 and ev.quantities["coverage"] == 1.0
    cfg = configure(candidate_mechanism(task, {"r": 0.45}), region_grid(task.region, 5)[0], (1, 1, 1))
    kdir = directional_range(cfg, "kdir", direction=90, load=[0, -2])
    aniso = directional_range(cfg, "anisotropy", load=[0, -2])
    assert ev.values == (float(np.min(kdir.maximum.value)),)
    assert ev.quantities["mean anisotropy-min"] == pytest.approx(float(np.mean(aniso.minimum.value)), rel=1e-12)
    assert ev.violation == (max(0.0, ev.quantities["mean anisotropy-min"] - 3.0),)

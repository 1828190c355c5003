"""The summary of ``bench/run.py``'s control section (issue 23) from a results dict: every goal printed with
its measurement, a subprocess stopped by its timeout shown as ``> T s`` (no timing is measured here)."""

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench"


def _bench():
    spec = importlib.util.spec_from_file_location("vsmlab_bench_run_control", BENCH / "run.py")
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    return run


def _row(seconds, cpu=None, timed_out=False, status=0):
    return {"seconds": seconds, "cpu_seconds": cpu, "timed_out": timed_out, "status": None if timed_out else status,
            "stderr": ""}


def _results(run):
    quantities = {q: {"per_pose_s": 2e-3, "per_pose_cpu_s": 1e-3, "ratio": 10.0, "ratio_cpu": 8.0, "certified": 1.0}
                  for q, _ in run.CONTROL_QUANTITIES}
    per_pose = {"4R^RR": {"design": "4R^RR", "load": None, "poses": 4, "m": 2, "lndet_per_pose_s": 2e-4,
                          "lndet_per_pose_cpu_s": 1e-4, "quantities": quantities}}
    maps = {"sv": _row(10.0, 5.0), "kdir-range": _row(40.0, 30.0), "lambda-min-range": _row(300.0, timed_out=True),
            "lambda-max-range": _row(20.0, 15.0), "anisotropy-range": _row(300.0, timed_out=True)}
    geo = {f"{g} load (5, 0){t}": _row(10.0 * (1 + bool(t)), 5.0) for g in ("A", "B") for t in ("", " geometric term")}
    measured = {f"{d} {k}": _row(5.0 if k == "paper" else 50.0, 2.0) for d in ("3R^RR", "4R^RR")
                for k in ("paper", "measured")}
    control = {"poses": 4, "seed": 0, "timeout": 300.0, "per_pose": per_pose,
               "calibration": {"directional_seconds_per_pose": {q: {"2": 2e-3} for q, _ in run.CONTROL_QUANTITIES},
                               "load_factor_by_quantity": {"kdir": 1.5, "anisotropy": 1.2}, "load_factor": 1.5},
               "maps": {"design": "4R^RR", "geometry": "0.4,0.4,0.5", "cells": None, "rows": maps},
               "geometric": {"resolution": 201, "rows": geo}, "measured": {"resolution": 201, "spring": "s.csv",
                                                                          "rows": measured},
               "table1_commands": {"runs": [{"A": 0.5, "B": 0.7, "both": 1.2, "both_cpu": 1.2}], "both_seconds": 1.2,
                                   "both_cpu_seconds": 1.2}}
    machine = {"date": "today", "git_commit": "abc", "src_modified": False, "cpu_count": 2, "cpus_available": 2,
               "load_average_start": [0.1, 0.1, 0.1], "python": "3", "numpy": "2", "scipy": "1", "vsmlab": "0"}
    return {"machine": machine, "label": None, "config": {"quick": False}, "control": control}


def test_the_control_summary_prints_every_goal_and_the_timeouts():
    run = _bench()
    text = run.summary(_results(run))
    assert "## Control quantities, the geometric term, measured springs (issue 23)" in text
    assert "largest ratio 10x (goal <= 3x: NOT met)" in text
    assert "| kdir-range | 40 s (30 s CPU) | 4x (6x CPU) (met) |" in text
    assert "| lambda-min-range | > 300 s | > 30x (NOT met) |" in text  # stopped by the timeout
    assert "| A | 10 s (5 s CPU) | 20 s (5 s CPU) | 2x (1x CPU) |" in text
    assert "| 4R^RR | 5 s (2 s CPU) | 50 s (2 s CPU) | 10x (1x CPU) |" in text
    assert "1.2 s together (1.2 s CPU)" in text and "goal about 1 s: met" in text
    assert "load factors (the largest over the designs) kdir 1.5, anisotropy 1.2" in text
    flat = run.flat_timings(_results(run))
    assert "control: Table 1 as two commands" in flat
    assert not any("lambda-min-range" in k for k in flat)  # a timed-out run is not a timing to compare

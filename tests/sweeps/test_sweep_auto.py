"""scheduler="auto": rows in this process where a local Dask cluster cannot pay off (issue 25)."""

from __future__ import annotations

import time

import vsmlab
from vsmlab.sweeps import _runner


def test_a_small_sweep_runs_in_this_process_and_says_why():
    auto = vsmlab.sweep("3R^RR", r=[0.4, 0.5], l=[0.25], resolution=21, scheduler="auto")
    serial = vsmlab.sweep("3R^RR", r=[0.4, 0.5], l=[0.25], resolution=21, scheduler="serial")
    assert auto.scheduler == "serial" and "would not have paid off" in auto.scheduler_reason
    assert [r.wssm for r in auto.rows] == [r.wssm for r in serial.rows]
    assert serial.scheduler_reason == ""


def test_auto_hands_the_rest_to_a_cluster_once_it_pays_off(monkeypatch):
    monkeypatch.setattr(_runner, "LOCAL_CLUSTER_SECONDS", 0.05)
    done = []

    def compute(task):
        time.sleep(0.01)
        return task

    todo, scheduler, reason = _runner.auto_rows(list(range(20)), lambda t, v: done.append(t), compute, 2)
    # two rows measured (0.01 s each): 18 left would take 0.18 s here, above 0.05 * 2 / (2 - 1) = 0.1 s
    assert done == [0, 1] and todo == list(range(2, 20)) and scheduler is None and "local Dask cluster" in reason
    todo, scheduler, _ = _runner.auto_rows(list(range(20)), lambda t, v: None, compute, 1)
    assert todo == [] and scheduler == "serial"  # one worker: a cluster never pays off


def test_the_command_line_says_where_the_rows_ran(run_cli, tmp_path):
    code, _, err = run_cli("sweep", "3R^RR", "--r", "0.5", "--l", "0.25", "--resolution", "21", "--no-plot",
                           "--output", str(tmp_path / "s.csv"))
    assert code == 0 and "vsmlab: note: the 8 rows took" in err and "none was started" in err

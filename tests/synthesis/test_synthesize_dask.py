"""The synthesis on a real Dask LocalCluster: the same evaluations as in-process, and a killed worker.

Dask is the optional ``sweep`` extra: these tests need it (CI installs every extra, so none is skipped there).
"""

from __future__ import annotations

import os
import signal

import pytest

distributed = pytest.importorskip("distributed", reason="the sweep extra (Dask) is not installed")

from vsmlab.synthesis import evaluate_candidate, synthesize, task_from_text  # noqa: E402

from .conftest import SMALL_TASK  # noqa: E402
from ..dask_support import client, wait_for_restart, worker_removals  # noqa: E402,F401 (client: a fixture)




def test_evaluations_on_the_cluster_equal_those_in_process(client, tmp_path):
    task = task_from_text(SMALL_TASK)
    res = synthesize(task, evaluations=10, seed=3, scheduler=client, output=tmp_path, baseline=True)
    assert res.scheduler.startswith("client") and len(res.evaluations) == 10 and res.probed == 2
    assert len({e.worker for e in res.evaluations}) >= 2  # the probes here, the rest on the workers
    for ev in res.evaluations:
        again = evaluate_candidate(task, ev.params)
        assert (again.state, again.values, again.solution) == (ev.state, ev.values, ev.solution)
    assert len(res.baseline) == 12 and res.best_paper().design.startswith("2R^2RR")




def test_a_killed_worker_costs_only_its_evaluation(client, tmp_path):
    """SIGKILL one worker after the 4th stored evaluation: the study still ends with every evaluation, once."""
    task = task_from_text(SMALL_TASK.replace("resolution = 17", "resolution = 31"))
    pids = client.run(os.getpid)  # worker address -> process id (processes this test's fixture started)
    victim = sorted(pids.values())[0]
    seen, killed_at = [], []

    def kill_one(ev, best):
        seen.append(ev)
        if len(seen) == 4:
            os.kill(victim, signal.SIGKILL)
            killed_at.append(len(seen))

    removals = worker_removals(client)
    res = synthesize(task, evaluations=14, seed=1, scheduler=client, output=tmp_path, callback=kill_one,
                     baseline=False)
    assert killed_at == [4]
    assert worker_removals(client) == removals + 1  # the scheduler lost a worker
    numbers = [e.number for e in res.evaluations]
    assert len(numbers) == 14 and numbers == sorted(set(numbers))
    assert res.interrupted == 0  # nothing was lost: Dask ran the dead worker's evaluation again elsewhere
    assert all(e.state == "complete" or e.reason.startswith(("the legs never meet", "the evaluation killed"))
               for e in res.evaluations)
    wait_for_restart(client, victim)  # the nanny restarts it: later tests find the cluster whole

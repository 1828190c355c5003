"""What the Dask tests of sweeps and synthesis share: a real local cluster, and the checks around a killed worker.

Imported by those test modules only, after their ``pytest.importorskip("distributed")``.
"""

from __future__ import annotations

import logging
import os
import time

import distributed
import pytest


@pytest.fixture(scope="module")
def client():
    """A real LocalCluster of 2 single-threaded worker processes, shared by the tests of a module."""
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.ERROR)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _removals(dask_scheduler):
    return [e for _, e in dask_scheduler.get_events("all") if isinstance(e, dict)
            and e.get("action") == "remove-worker"]


def worker_removals(client) -> int:
    """How many times the scheduler has removed a worker so far."""
    return len(client.run_on_scheduler(_removals))


def wait_for_restart(client, victim: int, workers: int = 2) -> None:
    """Wait (30 s at most) until the nanny has restarted a killed worker, so that later tests find the cluster
    whole, and check that ``victim``'s process is gone from it."""
    deadline = time.time() + 30
    while time.time() < deadline and len(client.scheduler_info()["workers"]) < workers:
        time.sleep(0.2)
    assert victim not in client.run(os.getpid).values()

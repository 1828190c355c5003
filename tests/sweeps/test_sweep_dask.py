"""Design sweeps on a real Dask LocalCluster: the same rows as in-process, resuming, worker loss, the CLI.

Dask is the optional ``sweep`` extra: these tests need it (CI installs every extra, so none is skipped there).
"""

from __future__ import annotations

import csv
import os
import signal

import pytest

distributed = pytest.importorskip("distributed", reason="the sweep extra (Dask) is not installed")

from vsmlab.cli import main  # noqa: E402
from vsmlab.sweeps import sweep  # noqa: E402
from ..dask_support import client, wait_for_restart, worker_removals  # noqa: E402,F401 (client: a fixture)

RES = 21




# --------------------------------------------------------------------------------------------------
# on a real LocalCluster
# --------------------------------------------------------------------------------------------------
def test_cluster_sweep_equals_the_serial_result(client, serial, grid, csv_keys, tmp_path):
    res = sweep(list(grid.designs), **grid.kw, scheduler=client, output=tmp_path / "s.csv")
    assert res.computed == 48 and res.scheduler.startswith("client")
    assert res.rows == serial.rows  # wssm, points, area and keys, to the last bit
    keys = csv_keys(tmp_path / "s.csv")
    assert sorted(keys) == sorted(r.key for r in serial.rows)


def test_interrupted_sweep_resumes_without_recomputing(client, serial, grid, csv_keys, tmp_path):
    out = tmp_path / "r.csv"

    class Stop(Exception):
        pass

    seen = []

    def stop_after_7(row):
        seen.append(row)
        if len(seen) == 7:
            raise Stop

    with pytest.raises(Stop):
        sweep(list(grid.designs), **grid.kw, scheduler=client, output=out, callback=stop_after_7)
    first = out.read_text()
    assert len(csv_keys(out)) == 7
    with open(out, "a") as fh:  # a run killed while writing its 8th line
        fh.write("3R^RR,0.5,0.3,0.5,1-1")
    recomputed = []
    res = sweep(list(grid.designs), **grid.kw, scheduler=client, output=out, callback=recomputed.append)
    assert res.skipped == 7 and res.computed == 41 and len(recomputed) == 41
    assert not {r.key for r in recomputed} & {r.key for r in seen}
    assert out.read_text().startswith(first)  # the finished rows were kept as they were
    keys = csv_keys(out)
    assert len(keys) == 48 and len(set(keys)) == 48
    assert res.rows == serial.rows
    again = sweep(list(grid.designs), **grid.kw, scheduler="serial", output=out)
    assert again.computed == 0 and again.skipped == 48 and again.rows == serial.rows




def test_sweep_survives_a_killed_worker(client, csv_keys, tmp_path):
    """SIGKILL one worker of the cluster after the 3rd row: every row is still written, exactly once."""
    designs = ["4R^RR", "2R^R^R"]
    kw = dict(r=[0.45, 0.5], l=[0.25, 0.3], resolution=RES)
    reference = sweep(designs, scheduler="serial", **kw)
    out = tmp_path / "k.csv"
    pids = client.run(os.getpid)  # worker address -> process id (processes this test started)
    victim = sorted(pids.values())[0]
    written, killed_at = [], []

    def kill_one(row):
        written.append(row)
        if len(written) == 3:
            os.kill(victim, signal.SIGKILL)
            killed_at.append(len(csv_keys(out)))

    removals = worker_removals(client)
    res = sweep(designs, scheduler=client, output=out, callback=kill_one, **kw)
    total = len(reference.rows)
    assert killed_at and killed_at[0] < total  # the kill happened in the middle of the sweep
    assert worker_removals(client) == removals + 1  # and the scheduler lost a worker
    keys = csv_keys(out)
    assert len(keys) == total and len(set(keys)) == total
    assert res.rows == reference.rows
    wait_for_restart(client, victim)  # the nanny restarts it: later tests find the cluster whole


def test_cli_sweep_writes_csv_and_plot_and_resumes(client, tmp_path, capsys):
    out = tmp_path / "cli.csv"
    argv = ["sweep", "3R^RR", "--r", "0.4,0.5", "--l", "0.3", "--resolution", str(RES), "--output", str(out),
            "--scheduler", client.scheduler.address]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "16 computed, 0 resumed" in text and "best geometry per design" in text
    assert (tmp_path / "cli.png").read_bytes()[:4] == b"\x89PNG"
    with open(out) as fh:
        assert len(list(csv.reader(fh))) == 17
    assert main(argv[:-2] + ["--scheduler", "serial", "--no-plot"]) == 0
    assert "0 computed, 16 resumed" in capsys.readouterr().out

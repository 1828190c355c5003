"""Smoke test of the benchmark's per-pose SLSQP baseline (bench/baseline.py) against vsmlab's optimiser.

A correctness check of both, not a timing check: at a few random workspace poses vsmlab's maximum of
``ln det K_x`` is never below the baseline's, and its minimum never above it, by more than 1e-6.
"""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from vsmlab.model import design
from vsmlab.errors import OptionError
from vsmlab.analysis import configure
from vsmlab.analysis import stiffness_range
from vsmlab.analysis import workspace

BENCH = Path(__file__).resolve().parents[1] / "bench"
TOL = 1e-6


sys.path.insert(0, str(BENCH))  # bench/ is a folder of scripts, not a package
import baseline  # noqa: E402


@pytest.mark.parametrize("design_id,geometry", [("3R^RR", (0.5, 0.25, 0.5)), ("4R^RR", (0.5, 0.25, 0.5)),
                                                ("4R^RR", (0.4, 0.4, 0.5))])
def test_vsmlab_never_below_baseline_optimum(design_id, geometry):
    r, l, e = geometry
    mech = design(design_id, r=r, l=l, e=e)
    sol = (1,) * mech.n_legs
    ws = workspace(mech, sol, 41)
    idx = np.random.default_rng(0).choice(ws.n_points, size=3, replace=False)
    cfg = configure(mech, ws.points[idx], sol)
    base = baseline.baseline_range(cfg, starts=3, seed=0)
    ours = stiffness_range(cfg)
    # the baseline solved every pose, feasibly
    assert np.all(np.isfinite(base.lndet_max)) and np.all(np.isfinite(base.lndet_min))
    assert np.all(base.violation <= baseline.FEASIBILITY_TOL)
    assert np.all(base.lndet_max >= base.lndet_min)
    # vsmlab is at least as good on both extremes
    assert np.all(ours.maximum.lndet - base.lndet_max >= -TOL), ours.maximum.lndet - base.lndet_max
    assert np.all(base.lndet_min - ours.minimum.lndet >= -TOL), base.lndet_min - ours.minimum.lndet


def test_baseline_solves_a_known_pose():
    """At zero preload the minimum is ``ln det(5 A^T A)`` (``s'(0) = 5``); the baseline must find it."""
    mech = design("3R^RR")
    cfg = configure(mech, [[0.05, -0.1]], (1, 1, 1))
    A = cfg.A[0]
    springs = [c.joint.spring for c in mech.actuated]
    res = baseline.solve_pose(A, springs, starts=3, rng=np.random.default_rng(0))
    expected = np.linalg.slogdet(5.0 * A.T @ A)[1]
    assert res.lndet_min == pytest.approx(expected, abs=1e-6)
    assert res.lndet_max > res.lndet_min + 0.1
    assert np.all(np.abs(res.gamma_at_max) <= np.pi + 1e-12)


def test_baseline_rejects_via_designs():
    mech = design("2R^2RR")
    cfg = configure(mech, [[0.0, 0.1]], (1, 1))
    with pytest.raises(OptionError, match="SEA joints only"):
        baseline.baseline_range(cfg)


def test_bench_harness_quick_run(tmp_path, capsys):
    """``bench/run.py`` runs end to end on small sizes and writes valid JSON (no timing is checked)."""
    spec = importlib.util.spec_from_file_location("vsmlab_bench_run", BENCH / "run.py")
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    out = tmp_path / "results.json"
    status = run.main(["--quick", "--only", "per-pose", "--only", "scaling", "--poses", "3", "--no-compare",
                       "--quiet", "--output", str(out)])
    text = capsys.readouterr().out
    assert status == 0
    assert "## Per pose against the SLSQP baseline" in text and "## Scaling" in text and "FLAG" not in text
    data = json.loads(out.read_text())
    assert set(data["per_pose"]["designs"]) == {"3R^RR", "4R^RR"}
    assert all(d["worst_gap"] >= -run.GAP_TOL for d in data["per_pose"]["designs"].values())
    assert [row["resolution"] for row in data["scaling"]["rows"]] == [41, 81, 161]

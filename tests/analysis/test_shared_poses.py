"""``directional_range(workers=N)`` and ``stiffness_range(workers=N)``: the poses shared among forked worker
processes (``analysis._pool.share_poses``) give the result of one process, bit for bit (every pose's search is
its own, budget included), wherever the pool applies and where it falls back to this process."""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import directional_range, stiffness_range, workspace_fitted
from vsmlab.analysis import _pool
from vsmlab.analysis._pool import fork_available
from vsmlab.analysis.certified import _directional
from vsmlab.errors import OptionError

needs_fork = pytest.mark.skipif(not fork_available(), reason="worker processes are forked (Linux)")


def _grid_config(design_id, n, solution=None):
    """The points of the workspace grid of n cells across, every seventh followed by a point outside the workspace."""
    mech = vsmlab.design(design_id, r=0.4, l=0.4, e=0.5)
    solution = solution or (1,) * mech.n_legs
    inside = workspace_fitted(mech, solution, n).points
    outside = np.array([[5.0, 5.0]])
    points = np.concatenate([np.concatenate([p, outside]) if i % 7 == 0 else p
                             for i, p in enumerate(np.split(inside, np.arange(1, len(inside))))])
    return vsmlab.configure(mech, points, solution)


def _same(a, b):
    """Every field of two DirectionalRanges equal, bit for bit (NaN where NaN)."""
    assert a.quantity == b.quantity
    assert np.array_equal(a.x, b.x)
    assert (a.direction_deg is None) == (b.direction_deg is None)
    if a.direction_deg is not None:
        assert np.array_equal(a.direction_deg, b.direction_deg)
    assert np.array_equal(a.feasible, b.feasible)
    assert np.array_equal(a.certified, b.certified)
    for ext in ("minimum", "maximum"):
        for f in ("value", "bound", "gap", "z", "K"):
            x, y = getattr(getattr(a, ext), f), getattr(getattr(b, ext), f)
            assert x.shape == y.shape and x.dtype == y.dtype, (ext, f)
            assert np.array_equal(x, y, equal_nan=True), (ext, f)


@needs_fork
def test_shared_poses_give_one_process_result_bit_for_bit_for_the_anisotropy(monkeypatch):
    # this case's estimate (269 poses at the cost model's 1.3e-3 s) is below the pool's threshold: lowered here
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 0.0)
    cfg = _grid_config("4R^RR", 18)
    valid = int(np.count_nonzero(cfg.valid))
    assert cfg.n_poses > valid >= 150  # poses outside the workspace are dealt to the blocks too
    one = directional_range(cfg, "anisotropy")
    done = []
    shared = directional_range(cfg, "anisotropy", workers=2, progress=lambda d, t, w: done.append((d, t, w)))
    _same(one, shared)
    # the pool ran: progress counts the valid poses up to all of them
    assert done[-1] == (valid, valid, "directional poses") and len(done) >= 3, done


@needs_fork
def test_shared_poses_with_a_load_and_a_direction_per_pose(monkeypatch):
    # below the cost threshold the pool would not fork: lowered here so that this small case takes it
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 0.0)
    cfg = _grid_config("2R^R^R", 22)
    assert int(np.count_nonzero(cfg.valid)) >= 2 * _pool.SHARE_MIN_POSES
    direction = np.linspace(0.0, 170.0, cfg.n_poses)
    one = directional_range(cfg, "kdir", direction=direction, load=(0.0, -5.0))
    for workers in (2, 3):
        done = []
        _same(one, directional_range(cfg, "kdir", direction=direction, load=(0.0, -5.0), workers=workers,
                                     progress=lambda d, t, w: done.append(d)))
        assert len(done) == 1 + min(int(np.count_nonzero(cfg.valid)) // _pool.SHARE_MIN_POSES,
                                    _pool.SHARE_BLOCKS_PER_WORKER * workers)  # 0, then every block


def test_few_or_cheap_poses_run_in_this_process(monkeypatch):
    cfg = _grid_config("3R^RR", 4)
    # too few valid poses to share: no pool is asked for (the function would fail if it were)
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 0.0)
    assert _directional._in_processes(cfg, 2, None, None, quantity="lambda-min", load=None, space="consistent",
                                      geometric=False, tol=1e-6, levels=None, max_boxes=10_000) is None
    big = _grid_config("3R^RR", 20)
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 1e9)  # estimated cheaper than forking
    assert _directional._in_processes(big, 2, None, None, quantity="lambda-min", load=None, space="consistent",
                                      geometric=False, tol=1e-6, levels=None, max_boxes=10_000) is None
    _same(directional_range(cfg, "lambda-min"), directional_range(cfg, "lambda-min", workers=2))


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2", None])
def test_bad_worker_counts_are_option_errors(workers):
    cfg = _grid_config("3R^RR", 3)
    with pytest.raises(OptionError, match="workers"):
        directional_range(cfg, "lambda-max", workers=workers)


def _same_stiffness(a, b):
    """Every field of two StiffnessRanges equal, bit for bit."""
    for f in ("x", "load", "feasible", "certified", "stable", "valid"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert (a.solution, a.preload_space, a.geometric, a.method) == (b.solution, b.preload_space, b.geometric,
                                                                     b.method)
    for ext in ("minimum", "maximum"):
        for f in ("lndet", "K", "torque", "deflection", "preload", "residual_force", "bound", "gap"):
            x, y = getattr(getattr(a, ext), f), getattr(getattr(b, ext), f)
            assert x.shape == y.shape and x.dtype == y.dtype, (ext, f)
            assert np.array_equal(x, y, equal_nan=True), (ext, f)


@needs_fork
@pytest.mark.parametrize("design_id, load, geometric", [("4R^RR", (0.0, -5.0), False), ("2R^R^R", (5.0, 0.0), True),
                                                        ("R^2RR+R^RR", (0.0, -5.0), False)])
def test_shared_poses_give_one_process_stiffness_range_bit_for_bit(monkeypatch, design_id, load, geometric):
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 0.0)  # small cases, shared all the same
    cfg = _grid_config(design_id, 22 if design_id != "4R^RR" else 14)
    assert int(np.count_nonzero(cfg.valid)) >= 2 * _pool.SHARE_MIN_POSES
    one = stiffness_range(cfg, load=load, geometric=geometric)
    done = []
    shared = stiffness_range(cfg, load=load, geometric=geometric, workers=2, progress=lambda d, t, w: done.append(w))
    _same_stiffness(one, shared)
    assert one.method == "general" and done and set(done) == {"stiffness poses"}  # the pool ran


def test_the_exact_path_and_cheap_poses_stay_in_this_process(monkeypatch):
    cfg = _grid_config("4R^RR", 14)
    done = []
    rng = stiffness_range(cfg, workers=2, progress=lambda d, t, w: done.append(w))
    assert rng.method == "exact" and "stiffness poses" not in done
    _same_stiffness(stiffness_range(cfg), rng)
    monkeypatch.setattr(_pool, "SHARE_MIN_SECONDS", 1e9)
    done.clear()
    rng = stiffness_range(cfg, load=(0.0, -5.0), workers=2, progress=lambda d, t, w: done.append(w))
    assert "stiffness poses" not in done
    _same_stiffness(stiffness_range(cfg, load=(0.0, -5.0)), rng)


@pytest.mark.parametrize("workers", [0, 2.0, False, "1"])
def test_bad_worker_counts_of_the_stiffness_range_are_option_errors(workers):
    with pytest.raises(OptionError, match="workers"):
        stiffness_range(_grid_config("3R^RR", 3), workers=workers)

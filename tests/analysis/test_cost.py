"""The certified optimiser's cost model (:func:`vsmlab.analysis.certified.estimate_seconds`)."""

from __future__ import annotations

import os

import pytest

import vsmlab
from vsmlab.analysis import certified, workspace
from vsmlab.analysis.certified import (BRANCH_AND_BOUND_SECONDS_PER_POSE, DIRECTIONAL_LOAD_FACTOR,
                                       DIRECTIONAL_SECONDS_PER_POSE, EXACT_SECONDS_PER_POSE, GEOMETRIC_FACTOR,
                                       NO_CONVEXITY_FACTOR,
                                       PRELOAD_SECONDS_PER_POSE, VIA_TABLE_SECONDS, control_dimension,
                                       estimate_seconds)


@pytest.fixture
def cached(monkeypatch):
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: True)


def test_the_exact_path_costs_its_poses_and_compiles_nothing(monkeypatch):
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: False)  # not even asked: no pose needs the kernels
    four = vsmlab.design("4R^RR")
    cost = estimate_seconds([(four, 16)], 201, None, False)
    assert (cost.poses, cost.search_seconds, cost.reason, cost.compile_needed) == (0, 0.0, "", False)
    n = workspace(four, (1,) * four.n_legs, 201).n_points
    cores = max(1, os.cpu_count() or 1)
    assert cost.exact_poses == 16 * n
    assert cost.seconds == cost.exact_seconds == pytest.approx(16 * n * EXACT_SECONDS_PER_POSE[2] / cores, rel=1e-12)


def test_a_directional_quantity_costs_every_pose_by_its_control_dimension(cached):
    four, via = vsmlab.design("4R^RR"), vsmlab.design("2R^R^R")
    assert (control_dimension(four), control_dimension(via), control_dimension(vsmlab.design("3R^RR"))) == (2, 2, 1)
    cost = estimate_seconds([(four, 1)], 0, None, False, quantity="anisotropy", poses=10, cores=1)
    assert cost.poses == 10 and cost.exact_poses == 0
    assert cost.seconds == pytest.approx(10 * DIRECTIONAL_SECONDS_PER_POSE["anisotropy"][2], rel=1e-12)
    loaded = estimate_seconds([(four, 1)], 0, (0.0, -5.0), False, quantity="anisotropy", poses=10, cores=1)
    assert loaded.seconds == pytest.approx(DIRECTIONAL_LOAD_FACTOR["anisotropy"] * cost.seconds, rel=1e-12)
    # every quantity has its own factor, and a load never makes a range look cheaper
    assert set(DIRECTIONAL_LOAD_FACTOR) == set(DIRECTIONAL_SECONDS_PER_POSE)
    assert all(f >= 1.0 for f in DIRECTIONAL_LOAD_FACTOR.values())
    path = estimate_seconds([(four, 1)], 0, None, False, quantity="preload", poses=31, cores=1)
    assert path.seconds == pytest.approx(31 * PRELOAD_SECONDS_PER_POSE[2], rel=1e-12)
    with pytest.raises(KeyError, match="no cost figure"):
        estimate_seconds([(four, 1)], 0, None, False, quantity="sv", poses=1)


def test_a_map_counts_the_poses_of_its_fitted_grid(cached):
    from vsmlab.analysis import workspace_fitted
    four = vsmlab.design("4R^RR")
    cost = estimate_seconds([(four, 1)], 0, None, False, quantity="kdir", cells=20, cores=1)
    assert cost.poses == workspace_fitted(four, (1,) * 4, 20).n_points


def test_a_load_costs_poses_times_the_per_pose_time_over_the_cores(cached):
    four, via = vsmlab.design("4R^RR"), vsmlab.design("R^2RR+R^RR")
    cost = estimate_seconds([(four, 2), (via, 1)], 41, (0.0, -5.0), False)
    n4 = workspace(four, (1,) * four.n_legs, 41).n_points
    nv = workspace(via, (1,) * via.n_legs, 41).n_points
    assert cost.poses == 2 * n4 + nv
    cores = max(1, os.cpu_count() or 1)
    expected = (2 * n4 * BRANCH_AND_BOUND_SECONDS_PER_POSE[four.null_dim]
                + nv * BRANCH_AND_BOUND_SECONDS_PER_POSE[via.null_dim]) / cores
    assert cost.search_seconds == pytest.approx(expected, rel=1e-12)
    assert cost.table_seconds == VIA_TABLE_SECONDS  # one VIA law, tabulated once
    assert cost.seconds == cost.search_seconds + cost.table_seconds
    assert cost.reason == "a load is applied" and cost.compile_needed is False


def test_the_geometric_term_multiplies_the_search_time(cached):
    four = vsmlab.design("4R^RR")
    plain = estimate_seconds([(four, 2)], 41, (5.0, 0.0), False)
    geometric = estimate_seconds([(four, 2)], 41, (5.0, 0.0), True)
    assert geometric.poses == plain.poses > 0
    assert geometric.search_seconds == pytest.approx(GEOMETRIC_FACTOR * plain.search_seconds, rel=1e-12)


def test_no_convexity_certificate_multiplies_the_time_and_says_why(cached):
    from .test_certified import noisy_measured_spring

    paper = vsmlab.design("3R^RR")
    rough = paper.replace_springs(noisy_measured_spring())
    slow = estimate_seconds([(rough, 1)], 41, (0.0, -2.0), False)
    fast = estimate_seconds([(paper, 1)], 41, (0.0, -2.0), False)
    assert slow.poses == fast.poses > 0
    assert slow.search_seconds == pytest.approx(NO_CONVEXITY_FACTOR * fast.search_seconds, rel=1e-12)
    assert "no convexity certificate" in slow.reason and "convexity" not in fast.reason


def test_an_uncached_kernel_is_a_compile_to_come(monkeypatch):
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: False)
    assert estimate_seconds([(vsmlab.design("4R^RR"), 1)], 41, (0.0, -5.0), False).compile_needed is True
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: None)  # cannot be told: no note
    assert estimate_seconds([(vsmlab.design("4R^RR"), 1)], 41, (0.0, -5.0), False).compile_needed is None


def test_the_estimate_asks_for_the_kernels_its_run_loads(monkeypatch):
    """The ln det range loads its own kernels only (``load_kernels(control=False)``): whether it compiles is
    asked of those; a control quantity's estimate asks of every kernel."""
    asked = []
    monkeypatch.setattr(certified, "kernels_cached", lambda **kw: asked.append(kw["control"]) or True)
    mech = vsmlab.design("4R^RR")
    assert estimate_seconds([(mech, 1)], 41, (0.0, -5.0), False).compile_needed is False
    assert estimate_seconds([(mech, 1)], 41, None, False, quantity="anisotropy", poses=3).compile_needed is False
    assert asked == [False, True]


def test_closed_forms_ask_no_compile_and_import_no_numba(monkeypatch):
    """A measured law that is not stiffening on a 1-D preload space without a load is settled by closed forms in
    NumPy: the estimate does not ask Numba's cache (which imports Numba) and cannot tell whether a pose left open
    will compile; with a load it asks."""
    import subprocess
    import sys

    from vsmlab.analysis.certified import closed_forms_only

    from .test_certified import noisy_measured_spring

    rough = vsmlab.design("3R^RR").replace_springs(noisy_measured_spring())
    asked = []
    monkeypatch.setattr(certified, "kernels_cached", lambda **_: asked.append(1) or True)
    assert closed_forms_only(rough, None, False) and not closed_forms_only(rough, (0.0, -2.0), False)
    assert not closed_forms_only(rough, None, True) and not closed_forms_only(vsmlab.design("3R^RR"), None, False)
    assert not closed_forms_only(vsmlab.design("4R^RR").replace_springs(noisy_measured_spring()), None, False)
    cost = estimate_seconds([(rough, 1)], 41, None, False)
    assert cost.poses > 0 and cost.compile_needed is None and not asked
    assert estimate_seconds([(rough, 1)], 41, (0.0, -2.0), False).compile_needed is False and asked
    code = ("import sys, vsmlab; from vsmlab.analysis.certified import estimate_seconds; "
            "from tests.analysis.test_certified import noisy_measured_spring; "
            "m = vsmlab.design('3R^RR').replace_springs(noisy_measured_spring()); "
            "estimate_seconds([(m, 1)], 41, None, False); print('numba' in sys.modules)")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, check=True)
    assert out.stdout.strip() == "False", out.stderr

"""The certified optimiser's cost model (:func:`vsmlab.analysis.certified.estimate_seconds`)."""

from __future__ import annotations

import os

import pytest

import vsmlab
from vsmlab.analysis import certified, workspace
from vsmlab.analysis.certified import (BRANCH_AND_BOUND_SECONDS_PER_POSE, NO_CONVEXITY_FACTOR, VIA_TABLE_SECONDS,
                                       estimate_seconds)


@pytest.fixture
def cached(monkeypatch):
    monkeypatch.setattr(certified, "kernels_cached", lambda: True)


def test_the_exact_path_costs_nothing_and_compiles_nothing(monkeypatch):
    monkeypatch.setattr(certified, "kernels_cached", lambda: False)  # not even asked: no pose needs the kernels
    cost = estimate_seconds([(vsmlab.design("4R^RR"), 16)], 201, None, False)
    assert (cost.poses, cost.seconds, cost.reason, cost.compile_needed) == (0, 0.0, "", False)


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
    monkeypatch.setattr(certified, "kernels_cached", lambda: False)
    assert estimate_seconds([(vsmlab.design("4R^RR"), 1)], 41, (0.0, -5.0), False).compile_needed is True
    monkeypatch.setattr(certified, "kernels_cached", lambda: None)  # cannot be told: no note
    assert estimate_seconds([(vsmlab.design("4R^RR"), 1)], 41, (0.0, -5.0), False).compile_needed is None

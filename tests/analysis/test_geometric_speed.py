"""The rules that make the search with the geometric term fast (issue 23), each against sampled truth.

- ``det K_x`` at the stiffness ends over a box (2x2 ``K``, :func:`~vsmlab.analysis.certified._kernels.box_bounds`):
  ``det`` is non-decreasing in every joint stiffness on positive definite ``K`` and quadratic in ``u`` at fixed
  stiffness, so it bounds ``ln det`` from above on the box's positive definite points, proves boxes positive
  definite (or not) that the entries' intervals leave open, and bounds ``ln det`` from below on them;
- the maximum's interior search decides at feasible points only: the slope 0 of the clipped torques beyond a cap
  no longer keeps 0 in the gradient of a box across a face, and a box that may hold both kinds of ``K_x`` is
  dropped where ``grad det`` excludes 0;
- the minimum tries the vertices of ``F`` first: one whose ``K_x`` is not positive definite ends a pose whose
  maximum found a positive definite point (its minimum is ``-inf``).
"""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import actuated_hessians, preload_space
from vsmlab.analysis.certified import branch_and_bound, joint_tables
from vsmlab.analysis.certified._driver import _vertex_points
from vsmlab.analysis.certified._problem import LndetProblem

from ._reference_bounds import ReferenceProblem
from .test_certified import random_poses
from .test_kernels import _random_boxes, _value_pd


def _data(name, n=40, seed=1):
    """(cfg, basis, tau0, caps, for_max, for_min, H) of a 2x2 problem with the geometric term."""
    build, solution, load = {
        # Table 1's geometry A under (5, 0): most poses hold both kinds of K_x (the minimum is -inf there)
        "table 1 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.5, l=0.25, e=0.5), (1, 1, 1, 1), (5.0, 0.0)),
        "table 1 2R^R^R": (lambda: vsmlab.design("2R^R^R", r=0.4, l=0.4, e=0.5), (2, 1), (5.0, 0.0)),
        "geometric 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 2, 1), (-6.0, -4.0)),
        "geometric 3R^RR (d = 1)": (lambda: vsmlab.design("3R^RR"), (2, 1, 1), (2.0, -6.0)),
    }[name]
    mech = build()
    cfg = vsmlab.configure(mech, random_poses(mech, solution, n, seed=seed), solution)
    cfg = cfg.subset(cfg.valid)
    space = preload_space(cfg, "consistent", load)
    for_max, for_min, caps = joint_tables(mech)
    return cfg, space.basis, space.particular, caps, for_max, for_min, actuated_hessians(cfg)


CASES = ["table 1 4R^RR", "table 1 2R^R^R", "geometric 4R^RR", "geometric 3R^RR (d = 1)"]


@pytest.mark.parametrize("sense, interior_only", [("max", False), ("max", True), ("min", False)])
@pytest.mark.parametrize("case", CASES)
def test_the_geometric_2x2_bounds_hold_at_sample_points(case, sense, interior_only):
    """At sample points of every box that holds a feasible point: ``ln det K_x`` of the feasible positive definite
    points lies within the box's bounds, a box proved not positive definite holds no positive definite point, one
    whose lower bound is finite (proved positive definite) holds no other, and the bounds are at least as tight
    as the entries' intervals alone (the NumPy reference)."""
    cfg, basis, tau0, caps, for_max, for_min, H = _data(case)
    tables = for_max if sense == "max" else for_min
    prob = LndetProblem(cfg.A, basis, tau0, caps, tables, H)
    ref = ReferenceProblem(cfg.A, basis, tau0, caps, tables, H)
    for q in (prob, ref):
        q.sign = 1.0 if sense == "max" else -1.0
        q.interior_only = interior_only
    rng = np.random.default_rng(23)
    pose, lo, hi = _random_boxes(basis, tau0, caps, 3000, rng)
    s, _ = prob._compiled_bounds(pose, lo.copy(), hi.copy())
    r = ref._numpy_bounds(pose, lo.copy(), hi.copy())
    d = basis.shape[-1]
    checked = {"value": 0, "no_pd": 0, "pd": 0, "tighter": 0}
    for b in np.flatnonzero(r.box.keep)[:800]:
        u = s.box.lo[b] + rng.random((40, d)) * (s.box.hi[b] - s.box.lo[b])
        f, pd, feasible = _value_pd(prob, np.full(len(u), pose[b]), u)
        if s.box.no_pd[b]:
            assert not np.any(pd & feasible), f"box {b}: proved not positive definite"
            checked["no_pd"] += 1
            continue
        if np.isfinite(s.box.f_lo[b]):
            assert np.all(pd[feasible]), f"box {b}: proved positive definite"
            checked["pd"] += feasible.sum()
        ok = pd & feasible
        scale = 1e-9 * np.maximum(1.0, np.abs(f[ok]))
        assert np.all(f[ok] >= s.box.f_lo[b] - scale) and np.all(f[ok] <= s.box.f_hi[b] + scale), f"box {b}: f"
        checked["value"] += ok.sum()
        if not r.box.no_pd[b]:
            assert s.box.f_hi[b] <= r.box.f_hi[b] + 1e-9 and s.box.f_lo[b] >= r.box.f_lo[b] - 1e-9
            checked["tighter"] += int(s.box.f_hi[b] < r.box.f_hi[b] - 1e-6 or s.box.f_lo[b] > r.box.f_lo[b] + 1e-6)
    assert not np.any(r.box.no_pd & r.box.keep & ~s.box.no_pd), "a box proved not positive definite no more"
    assert checked["value"] > 500 and checked["tighter"] > 20, checked
    assert checked["no_pd"] > 5 or case.startswith("geometric"), checked


def _central_gradient(prob, p, u, h):
    """Central differences of ``ln det K_x`` at points ``u`` (R, d) of pose ``p``, steps ``h`` (d,); NaN where a
    side is infeasible or not positive definite."""
    R, d = u.shape
    g = np.full((R, d), np.nan)
    P = np.full(R, p)
    for a in range(d):
        e = np.zeros(d)
        e[a] = h[a]
        fp, pdp, feasp = _value_pd(prob, P, u + e)
        fm, pdm, feasm = _value_pd(prob, P, u - e)
        good = pdp & pdm & feasp & feasm
        g[good, a] = (fp[good] - fm[good]) / (2 * h[a])
    return g


@pytest.mark.parametrize("case", ["table 1 4R^RR", "table 1 2R^R^R", "geometric 4R^RR"])
def test_the_interior_search_drops_no_box_with_an_interior_critical_point(case):
    """The maximum's interior search (``interior_only``) drops more boxes than the entries' intervals allow: those
    across a face (their gradient read at feasible points only) and those that may hold both kinds of ``K_x``
    (``grad det`` excludes 0).  At the feasible positive definite points of every box it drops, some coordinate of
    the gradient (central differences) keeps one sign: no critical point is lost."""
    cfg, basis, tau0, caps, for_max, _, H = _data(case)
    prob = LndetProblem(cfg.A, basis, tau0, caps, for_max, H)
    ref = ReferenceProblem(cfg.A, basis, tau0, caps, for_max, H)
    for q in (prob, ref):
        q.interior_only = True
    rng = np.random.default_rng(29)
    pose, lo, hi = _random_boxes(basis, tau0, caps, 4000, rng)
    got = prob.boxes(pose, lo.copy(), hi.copy())
    want = ref.boxes(pose, lo.copy(), hi.copy())
    assert not np.any(got.keep & ~want.keep), "a box the intervals drop is kept"
    dropped = np.flatnonzero(want.keep & ~got.keep)
    assert dropped.size >= 20, dropped.size
    d = basis.shape[-1]
    seen = 0
    for b in dropped[:400]:
        width = got.hi[b] - got.lo[b]
        u = got.lo[b] + (0.02 + 0.96 * rng.random((40, d))) * width
        g = _central_gradient(prob, pose[b], u, 1e-7 * width)
        g = g[np.all(np.isfinite(g), axis=1)]
        if g.size == 0:
            continue
        seen += len(g)
        # the slope of a coordinate may vanish at a point to the differences' round-off, not change sign
        slack = 1e-6 * (np.abs(g).max(axis=0) + 1e-12)
        one_sign = np.all(g >= -slack, axis=0) | np.all(g <= slack, axis=0)
        assert np.any(one_sign), f"box {b} dropped with gradients of both signs in every coordinate"
    assert seen > 500


@pytest.mark.parametrize("case", ["table 1 4R^RR", "geometric 3R^RR (d = 1)", "geometric 4R^RR"])
def test_the_vertices_of_the_feasible_set(case):
    """:func:`_vertex_points`: every feasible candidate lies in F, on ``d`` of its bounds to within the pull, and
    every pose's feasible candidates span its feasible set (each torque reaches its range over them); a pose alone
    gives the same candidates as in a batch, bit for bit."""
    cfg, basis, tau0, caps, *_ = _data(case)
    u, feasible = _vertex_points(basis, tau0, caps)
    N, p, d = basis.shape
    assert u.shape[:2] == feasible.shape and u.shape[2] == d
    assert np.all(np.any(feasible, axis=1))
    tau = tau0[:, None, :] + np.einsum("npd,nvd->nvp", basis, np.nan_to_num(u))
    assert np.all(np.abs(tau[feasible]) <= caps)
    on = np.abs(tau) >= caps * (1 - 1e-8)
    assert np.all(on[feasible].sum(axis=-1) >= d)
    for n in (0, N // 2, N - 1):
        alone_u, alone_f = _vertex_points(basis[n:n + 1], tau0[n:n + 1], caps)
        np.testing.assert_array_equal(alone_f[0], feasible[n])
        np.testing.assert_array_equal(alone_u[0][alone_f[0]], u[n][feasible[n]])


@pytest.mark.parametrize("case", ["table 1 4R^RR", "table 1 2R^R^R", "geometric 4R^RR"])
def test_an_unbounded_minimum_has_a_witness_and_a_pose_alone_is_the_same(case):
    """The minimum with the geometric term: where it is ``-inf`` its point is feasible and ``K_x`` is not positive
    definite there; every pose's result is the same searched alone as in the batch, bit for bit."""
    cfg, basis, tau0, caps, for_max, for_min, H = _data(case)
    mx = branch_and_bound(cfg.A, basis, tau0, caps, for_max, sense="max", hessians=H)
    known = mx.feasible & np.isfinite(mx.value)
    res = branch_and_bound(cfg.A, basis, tau0, caps, for_min, sense="min", hessians=H, known_pd=known)
    unbounded = np.isneginf(res.value)
    assert unbounded.any() or case == "geometric 4R^RR"
    prob = LndetProblem(cfg.A, basis, tau0, caps, for_min, H)
    rows = np.flatnonzero(unbounded)
    if rows.size:
        _, pd, feasible = _value_pd(prob, rows, res.u[rows])
        assert np.all(feasible) and not np.any(pd)
        assert np.all(res.certified[rows]) and np.all(np.isneginf(res.bound[rows]))
    for n in list(rows[:3]) + list(np.flatnonzero(~unbounded)[:3]):
        one = slice(n, n + 1)
        alone = branch_and_bound(cfg.A[one], basis[one], tau0[one], caps, for_min, sense="min", hessians=H[one],
                                 known_pd=known[one])
        for field in ("value", "u", "bound", "gap", "feasible", "certified"):
            np.testing.assert_array_equal(getattr(alone, field)[0], getattr(res, field)[n], err_msg=field)

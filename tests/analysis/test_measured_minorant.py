"""The closed-form certificates without a load (``_faces.cone_minimum``, ``_faces.ends_maximum``) for the noisy
measured spring ``examples/noisy_spring.csv`` (monotone fit: its stiffness dips just after 0, so ``ln k`` has a
concave kink at ``tau = 0`` and the minimum is not at zero preload): brute force never beats their bounds,
they agree with the branch and bound within the certificate, and a pose gives the same result alone as in a
batch.

The brute force is independent of the optimiser's tables: exact spring inverses, a dense sample of the preload
near ``u = 0`` (where the minimum lies: every joint near the bottom of its dip) and over the feasible set,
refined by Nelder-Mead from the best samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

import vsmlab
from vsmlab.analysis import preload_space
from vsmlab.analysis.certified import branch_and_bound, joint_tables
from vsmlab.analysis.certified._faces import _Majorant, cone_minimum, ends_maximum, majorant_maximum
from vsmlab.analysis.certified._tables import kappa_table
from vsmlab.io import load_spring_csv

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The optimiser's tolerance (its default) and the round-off a sample may pass a certified bound by (exact
#: inverses against the tables' enclosures differ by ~1e-13; a real excess is some 1e-6 or more).
TOL = 1e-6
EPS = 1e-10
#: Random poses per design (each brute-forced by some 10^5 exact evaluations).
POSES = 10


def _law():
    return load_spring_csv(EXAMPLES / "noisy_spring.csv", fit="monotone")


def _config(design_id, legs, n, seed):
    mech = vsmlab.design(design_id, spring=_law())
    sol = (1,) * legs
    ws = vsmlab.workspace(mech, sol, 201)
    idx = np.sort(np.random.default_rng(seed).choice(ws.n_points, size=n, replace=False))
    return mech, vsmlab.configure(mech, ws.points[idx], sol)


@pytest.fixture(scope="module", params=[("3R^RR", 3), ("4R^RR", 4)], ids=["3R^RR", "4R^RR"])
def case(request):
    design_id, legs = request.param
    mech, cfg = _config(design_id, legs, POSES, seed=7 + legs)
    return mech, cfg, vsmlab.stiffness_range(cfg)


def _exact_lndet(mech, A, tau, rtol=0.0):
    """ln det K_x at torques ``tau`` (M, p) with exact spring inverses; NaN where a torque passes its cap (by more
    than ``rtol`` of it)."""
    k = np.empty(tau.shape)
    ok = np.ones(tau.shape[0], dtype=bool)
    for j, c in enumerate(mech.actuated):
        s = c.joint.spring
        ok &= np.abs(tau[:, j]) <= s.torque_max * (1.0 + rtol)
        k[:, j] = s.stiffness(s.inverse(np.clip(tau[:, j], -s.torque_max, s.torque_max), clip=True))
    K = np.einsum("pi,mp,pj->mij", A, k, A)
    det = K[:, 0, 0] * K[:, 1, 1] - K[:, 0, 1] * K[:, 1, 0]
    return np.where(ok, np.log(det), np.nan)


def _brute(mech, A, N, sense):
    """The best exact ln det over the preload (N: the pose's basis, (p, d)) by samples and Nelder-Mead."""
    p, d = N.shape
    caps = np.array([c.joint.spring.torque_max for c in mech.actuated])
    sign = 1.0 if sense == "min" else -1.0

    def f(u):
        u = np.atleast_2d(u)
        v = _exact_lndet(mech, A, u @ N.T)
        return np.where(np.isnan(v), np.inf, sign * v)

    # the whole feasible set (its bounding box) and, for the minimum, the dip's scale near u = 0 (joint torques
    # of some tenths, where every k_j is near its least)
    span = np.min(caps[:, None] / np.maximum(np.abs(N), 1e-300), axis=0)  # (d,)
    near = 0.6 / np.max(np.abs(N), axis=0)
    grids = [np.linspace(-1.0, 1.0, 4001 if d == 1 else 121)]
    pts = []
    for scale in (span, near):
        axes = [grids[0] * scale[i] for i in range(d)]
        pts.append(np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d))
    pts = np.concatenate(pts)
    vals = f(pts)
    best = np.inf
    for i in np.argsort(vals)[:5]:
        r = minimize(lambda u: float(f(u)[0]), pts[i], method="Nelder-Mead",
                     options={"xatol": 1e-11, "fatol": 1e-14, "maxiter": 1500})
        best = min(best, r.fun, vals[i])
    return sign * best


def test_brute_force_never_passes_the_bounds_of_the_noisy_law(case):
    mech, cfg, rng = case
    assert rng.method == "general" and np.all(rng.certified)
    sp = preload_space(cfg)
    for i in range(cfg.n_poses):
        A, N = cfg.A[i], sp.basis[i]
        lo = _brute(mech, A, N, "min")
        hi = _brute(mech, A, N, "max")
        mn, mx = rng.minimum, rng.maximum
        # the certified lower bound of the minimum lies below every sample, and the minimum found is within the
        # tolerance of the best sample; the same for the maximum's upper bound
        assert mn.bound[i] <= lo + EPS, (i, mn.bound[i], lo)
        assert mn.lndet[i] <= lo + TOL + EPS, (i, mn.lndet[i], lo)
        assert mx.bound[i] >= hi - EPS, (i, mx.bound[i], hi)
        assert mx.lndet[i] >= hi - TOL - EPS, (i, mx.lndet[i], hi)
        # the reported extremes are exact values at their preloads (a maximum on a face of F has its binding
        # torque at the cap to round-off)
        for e in (mn, mx):
            assert abs(_exact_lndet(mech, A, (N @ e.preload[i])[None], 1e-12)[0] - e.lndet[i]) < 1e-9


@pytest.mark.parametrize("design_id, legs", [("3R^RR", 3), ("4R^RR", 4)])
def test_the_closed_forms_agree_with_the_branch_and_bound(design_id, legs):
    mech, cfg = _config(design_id, legs, 60, seed=legs)
    sp = preload_space(cfg)
    for_max, for_min, caps = joint_tables(mech)
    tau0 = np.zeros(sp.basis.shape[:2])
    cone = cone_minimum(cfg.A, sp.basis, caps, for_min, TOL)
    bb = branch_and_bound(cfg.A, sp.basis, tau0, caps, for_min, sense="min", tol=TOL)
    # the cones settle nearly every pose of the noisy law (the rest go to the search)
    assert np.mean(cone.certified) >= 0.9
    c = cone.certified
    assert np.all(bb.certified)
    assert np.all(cone.bound[c] <= bb.value[c] + EPS) and np.all(bb.bound[c] <= cone.value[c] + EPS)
    assert np.all(np.abs(cone.value[c] - bb.value[c]) <= TOL + EPS)
    if legs == 3:  # a 1-D preload space: the ends
        ends = ends_maximum(cfg.A, sp.basis, caps, for_max, TOL)
        bx = branch_and_bound(cfg.A, sp.basis, tau0, caps, for_max, sense="max", tol=TOL)
        c = ends.certified
        assert np.mean(c) >= 0.9
        assert np.all(ends.bound[c] >= bx.value[c] - EPS) and np.all(bx.bound[c] >= ends.value[c] - EPS)
        assert np.all(np.abs(ends.value[c] - bx.value[c]) <= TOL + EPS)
    else:  # a 2-D one: the majorant's maximum on the polygon's edges bounds faces and interior at once
        maj = majorant_maximum(cfg.A, sp.basis, caps, for_max, TOL)
        bx = branch_and_bound(cfg.A, sp.basis, tau0, caps, for_max, sense="max", tol=TOL)
        c = maj.certified
        assert np.mean(c) >= 0.9 and np.all(bx.certified)
        assert np.all(maj.bound[c] >= bx.value[c] - EPS) and np.all(bx.bound[c] >= maj.value[c] - EPS)
        assert np.all(np.abs(maj.value[c] - bx.value[c]) <= TOL + EPS)
        assert np.all(maj.bound[c] - maj.value[c] <= TOL)


@pytest.mark.parametrize("design_id, legs", [("3R^RR", 3), ("4R^RR", 4)])
def test_a_pose_alone_gives_the_closed_forms_of_the_batch(design_id, legs):
    mech, cfg = _config(design_id, legs, 12, seed=3)
    sp = preload_space(cfg)
    for_max, for_min, caps = joint_tables(mech)
    runs = [(cone_minimum, for_min), (ends_maximum if legs == 3 else majorant_maximum, for_max)]
    for fn, tables in runs:
        batch = fn(cfg.A, sp.basis, caps, tables, TOL)
        for i in range(cfg.n_poses):
            one = fn(cfg.A[i:i + 1], sp.basis[i:i + 1], caps, tables, TOL)
            for name in ("value", "u", "bound", "certified"):
                np.testing.assert_array_equal(getattr(one, name)[0], getattr(batch, name)[i])


def test_the_running_maximum_bounds_the_law_and_is_tight_past_its_dip():
    table = kappa_table(_law())
    t = np.linspace(0.0, table.cap, 200_001)
    g = table.point(t)[0]
    run = np.maximum.accumulate(g)
    up = table.running_max_upper(t)
    assert np.all(up >= run - 1e-12 * run)
    assert 0.0 < table.rising_from < 0.01 * table.cap  # the dip is the first ~0.1 of 31 torque units
    past = t >= 2.0 * table.rising_from + 0.2
    assert np.max((up - run)[past] / run[past]) < 1e-9


def test_a_law_without_a_convex_range_leaves_every_pose_to_the_search():
    # a softening law: ln k is concave from 0, so no cone is convex and nothing is certified in closed form
    law = vsmlab.model.CallableSpring(lambda g: 5.0 * np.arctan(g), lambda g: 5.0 / (1.0 + g * g),
                                      gamma_max=2.0, name="5 arctan")
    mech = vsmlab.design("3R^RR", spring=law)
    cfg = vsmlab.configure(mech, [[0.0, 0.0], [0.05, 0.1]], (1, 1, 1))
    sp = preload_space(cfg)
    _, for_min, caps = joint_tables(mech)
    res = cone_minimum(cfg.A, sp.basis, caps, for_min, TOL)
    assert not np.any(res.certified)
    assert np.all(vsmlab.stiffness_range(cfg).certified)


def test_the_cones_of_a_whole_workspace_with_nearly_flat_directions():
    # solution (2, 1, 1, 1) of 4R^RR holds cones whose Hessian is some 1e-21 against a gradient of 1e-2 (a nearly
    # flat direction), which once left the Newton step's LU a zero pivot; every pose must come back, nearly all
    # certified, and the certified ones agree with the branch and bound
    mech = vsmlab.design("4R^RR", spring=_law())
    sol = (2, 1, 1, 1)
    ws = vsmlab.workspace(mech, sol, 201)
    cfg = vsmlab.configure(mech, ws.points, sol)
    sp = preload_space(cfg)
    _, for_min, caps = joint_tables(mech)
    cone = cone_minimum(cfg.A, sp.basis, caps, for_min, TOL)
    assert np.mean(cone.certified) >= 0.9
    pick = np.random.default_rng(0).choice(np.flatnonzero(cone.certified), size=40, replace=False)
    bb = branch_and_bound(cfg.A[pick], sp.basis[pick], np.zeros((pick.size, 4)), caps, for_min, sense="min",
                          tol=TOL)
    assert np.all(cone.bound[pick] <= bb.value + EPS) and np.all(bb.bound <= cone.value[pick] + EPS)


def test_the_majorants_enclosures_hold_it_and_its_slopes():
    """_Majorant (the running maximum g^+ of a table with the exact path's table interface): its values are upper
    bounds of g^+ (the running maximum of a dense sample of g), its enclosure over random signed intervals holds
    g^+ there, and its slope enclosure holds g^+'s difference quotients inside the interval."""
    table = kappa_table(_law())
    maj = _Majorant(table)
    t = np.linspace(0.0, table.cap, 400_001)
    g = table.point(t)[0]
    g_plus = np.maximum.accumulate(g)
    assert np.all(maj.value(t) >= g_plus - 1e-12) and np.all(maj.value(-t) >= g_plus - 1e-12)
    rng = np.random.default_rng(11)
    lo = rng.uniform(-table.cap, table.cap, 300)
    hi = np.minimum(lo + rng.uniform(0.0, 0.3, 300) * table.cap * rng.choice([0.01, 0.1, 1.0], 300), table.cap)
    k_lo, k_hi, d_lo, d_hi = maj.enclosure(lo, hi)
    for i in range(lo.size):
        x = np.linspace(lo[i], hi[i], 2001)
        v = np.interp(np.abs(x), t, g_plus)
        assert np.all(v >= k_lo[i] - 1e-9) and np.all(v <= k_hi[i] + 1e-9), i
        q = np.diff(v) / np.diff(x)  # difference quotients of g^+ along the signed torque
        assert np.all(q >= d_lo[i] - 1e-6 * (1 + abs(d_lo[i]))) and np.all(q <= d_hi[i] + 1e-6 * (1 + abs(d_hi[i]))), i


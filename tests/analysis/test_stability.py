"""Stability under the geometric term, counts that add up, platform reach and batch independence (issue 21).

Each defect of the issue's independent check is a regression test here: the commands it quotes, run through
the library, and checked against an independent evaluation (eigenvalues of ``K_x`` over sampled preloads and
co-contractions), not against the optimiser's own numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab import VIA
from vsmlab.analysis import (POINT_CLASSES, actuated_hessians, cell_summary, disjoint_legs, lndet_2x2,
                             point_classes, preload_space)
from vsmlab.analysis.certified import branch_and_bound
from vsmlab.analysis.certified import joint_tables
from vsmlab.analysis._minors import lndet_spd

from .test_certified import noisy_measured_spring, reference_feasible, reference_stiffness


def sampled_eigenvalues(mech, cfg, load, samples=4001, seed=0):
    """The largest ``lambda_min(K_x)`` over sampled feasible preloads and co-contractions at one pose (index 0
    of ``cfg``), with the geometric term; -inf where no sample is feasible.  Independent of the optimiser: exact
    spring inverses, every VIA's first-spring torque drawn over its whole range."""
    sp = preload_space(cfg, "consistent", load)
    H = actuated_hessians(cfg)[0]
    A, basis, tau0 = cfg.A[0], sp.basis[0], sp.particular[0]
    p, d = basis.shape
    rng = np.random.default_rng(seed)
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    Ts = np.array([c.joint.spring.torque_max for c in mech.actuated])
    if d:
        P = np.linalg.pinv(basis)
        u = -P @ tau0 + (2 * rng.random((samples, d)) - 1) * (np.abs(P) @ caps)
        tau = tau0 + u @ basis.T
    else:
        tau = np.broadcast_to(tau0, (samples, p)).copy()
    t1 = (2 * rng.random((samples, p)) - 1) * Ts
    # for a VIA the first spring's torque t1 over all it can be: |t1| <= T and |t1 - t| <= T
    for j, c in enumerate(mech.actuated):
        if isinstance(c.joint, VIA):
            lo, hi = np.maximum(-Ts[j], tau[:, j] - Ts[j]), np.minimum(Ts[j], tau[:, j] + Ts[j])
            t1[:, j] = lo + rng.random(samples) * (hi - lo)
    ok = reference_feasible(mech, tau, t1)
    k = reference_stiffness(mech, tau, t1)
    K = np.einsum("pi,sp,pj->sij", A, k, A) + np.einsum("sp,pij->sij", tau, H)
    lam = np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, 1, 2)))[:, 0]
    return float(np.max(np.where(ok, lam, -np.inf))), int(ok.sum())


def _range(design, at, load, solution=None, **geometry):
    mech = vsmlab.design(design, **geometry)
    sol = solution or (1,) * mech.n_legs
    cfg = vsmlab.configure(mech, [at], sol, strict=True)
    return mech, cfg, vsmlab.stiffness_range(cfg, load=load, geometric=True)


def test_lndet_of_a_negative_definite_matrix_is_minus_inf():
    K = np.array([[[-2078.06, -576.108], [-576.108, -285.601]], [[2.0, 0.5], [0.5, 1.0]]])
    assert np.linalg.det(K[0]) > 0  # det > 0 alone would call it positive definite
    assert np.isneginf(lndet_spd(K)[0]) and np.isneginf(lndet_2x2(K)[0])
    assert lndet_spd(K)[1] == pytest.approx(np.log(1.75))
    K3 = -np.eye(3)[None] * np.array([1.0, 1.0, -1.0])[None, :, None]  # diag(-1, -1, 1): det > 0, indefinite
    assert np.linalg.det(K3[0]) > 0 and np.isneginf(lndet_spd(K3)[0])


def test_no_stable_co_contraction_is_unstable_not_a_certified_extreme():
    # defect 1: R^2RR+R^RR at (-0.2, -0.25) under (20, 0): every co-contraction leaves K_x negative definite
    mech, cfg, res = _range("R^2RR+R^RR", (-0.2, -0.25), (20.0, 0.0))
    best, n = sampled_eigenvalues(mech, cfg, (20.0, 0.0))
    assert n > 1000 and best < 0  # the independent check: no sample is positive definite
    assert res.feasible[0] and not res.stable[0] and res.unstable[0] and res.certified[0]
    assert np.isneginf(res.minimum.lndet[0]) and np.isneginf(res.maximum.lndet[0])
    assert np.isnan(res.sv[0])
    assert np.all(np.isnan(res.maximum.K[0])) and np.all(np.isnan(res.minimum.K[0]))
    assert POINT_CLASSES[res.point_class[0]] == "unstable"


def test_a_minimum_past_the_stability_boundary_is_unbounded():
    # defect 1, second case: the maximum is positive definite, the least co-contraction is not
    geometry = dict(r=0.5536880699859732, l=0.2320825043766222, e=0.4379888124828778)
    load = (-22.4564, 7.8829)
    mech, cfg, res = _range("2R^2RR", (-0.0788049, -0.4838345), load, (1, 1), **geometry)
    assert res.stable[0] and res.unbounded[0] and not res.unstable[0]
    assert np.all(np.linalg.eigvalsh(res.maximum.K[0]) > 0)
    assert np.isfinite(res.maximum.lndet[0])
    assert np.isneginf(res.minimum.lndet[0]) and res.sv[0] == np.inf
    # the minimum's witness: a feasible co-contraction whose K_x is not positive definite
    assert np.linalg.eigvalsh(res.minimum.K[0])[0] <= 0
    assert POINT_CLASSES[res.point_class[0]] == "unbounded"


def test_no_stable_preload_gives_no_made_up_minimum():
    # defect 2: 3R^RR at (0.15, 0.15) under (0, -5): every feasible preload has a negative eigenvalue
    mech, cfg, res = _range("3R^RR", (0.15, 0.15), (0.0, -5.0))
    best, n = sampled_eigenvalues(mech, cfg, (0.0, -5.0))
    assert n > 1000 and best < 0
    assert res.unstable[0] and res.certified[0]
    assert np.isneginf(res.minimum.lndet[0]) and np.isneginf(res.maximum.lndet[0])
    assert np.all(np.isnan(res.minimum.torque[0]))  # not the zero-torque K_x of the old fallback


def test_every_finite_extreme_is_positive_definite_under_the_geometric_term():
    for design, load in (("R^2RR+R^RR", (20.0, 0.0)), ("2R^2RR", (-15.0, 10.0)), ("3R^RR", (0.0, -8.0))):
        mech = vsmlab.design(design, r=0.4, l=0.4)
        sol = (1,) * mech.n_legs
        ws = vsmlab.workspace(mech, sol, 33)
        res = vsmlab.stiffness_range(ws.config, load=load, geometric=True)
        classes = np.bincount(res.point_class, minlength=4)
        assert classes.sum() == ws.n_points
        for ext in (res.minimum, res.maximum):
            fin = np.isfinite(ext.lndet)
            assert np.all(np.linalg.eigvalsh(ext.K[fin])[:, 0] > 0), design
        assert np.all(res.sv[np.isfinite(res.sv)] >= -1e-9), design  # never a negative sv
        assert classes[1] + classes[2] > 0, f"{design}: the case should hold unstable or unbounded points"


def test_point_classes_partition_the_points():
    feasible = np.array([True, True, True, True, False])
    stable = np.array([True, True, False, True, False])
    lo = np.array([1.0, -np.inf, -np.inf, np.nan, np.nan])
    hi = np.array([2.0, 3.0, -np.inf, np.nan, np.nan])
    code = point_classes(feasible, stable, lo, hi, valid=np.array([True, True, True, False, True]))
    assert code.tolist() == [0, 1, 2, -1, 3]
    assert POINT_CLASSES == ("finite", "unbounded", "unstable", "infeasible")


def test_table_counts_add_up_and_full_cells_are_not_empty():
    # defect 3: 3R^RR at geometry (0.4, 0.4, 0.5), N = 17 under (2, -3) with the geometric term
    tab = vsmlab.stiffness_table(["3R^RR"], r=0.4, l=0.4, e=0.5, resolution=17, load=(2.0, -3.0), geometric=True,
                                 workers=1)
    for row in tab.rows:
        assert row.points == 14 and not row.empty
        assert row.points == row.infeasible + row.unstable + row.unbounded + row.averaged
        res = vsmlab.wssm(vsmlab.design("3R^RR", r=0.4, l=0.4, e=0.5), row.solution, resolution=17,
                          load=(2.0, -3.0), geometric=True)
        sv = res.sv[np.isfinite(res.sv)]
        assert row.averaged == sv.size == res.averaged
        assert (row.wssm is None) == (sv.size == 0)
        if sv.size:
            assert row.wssm == pytest.approx(float(np.mean(sv)), abs=1e-6)
        d = row.as_dict()
        assert {"points", "infeasible", "unstable", "unbounded", "averaged", "certified"} <= set(d)
    assert sum(r.unbounded for r in tab.rows) > 0


def test_cell_summary_of_a_via_design_counts_unstable_points():
    mech = vsmlab.design("R^2RR+R^RR")
    ws = vsmlab.workspace(mech, (1, 1), 41)
    res = vsmlab.stiffness_range(ws.config, load=(20.0, 0.0), geometric=True)
    c = cell_summary(res)
    assert c.points == ws.n_points == c.infeasible + c.unstable + c.unbounded + c.averaged
    assert c.unstable > 0
    finite = res.sv[np.isfinite(res.sv)]
    assert c.averaged == finite.size and c.wssm == pytest.approx(float(np.mean(finite)))


def test_platform_reach_counts_the_attachments():
    # defect 4: legs 1 and 3 reach each other only through the platform
    mech = vsmlab.design("4R^RR", r=0.3, l=0.25, e=0.58, platform=0.15)
    assert disjoint_legs(mech) is None
    cfg = vsmlab.configure(mech, [[0.0, 0.0, 0.0]], (1, 1, 1, 1), strict=True)
    assert cfg.valid[0]
    assert disjoint_legs(vsmlab.design("4R^RR", r=0.3, l=0.25, e=0.58)) is not None  # no platform: apart


def test_platform_reach_never_refuses_a_mechanism_with_a_pose():
    # the check is a sufficient one: a mechanism it refuses has no pose at any orientation; and near its
    # threshold it lets through mechanisms that reach only through the platform (defect 4)
    rng = np.random.default_rng(21)
    refused = accepted = 0
    for _ in range(150):
        design = ["3R^RR", "4R^RR", "2R^R^R"][rng.integers(3)]
        r, l = rng.uniform(0.05, 0.45, 2)
        a = rng.uniform(0.02, 0.3)
        mech = vsmlab.design(design, r=r, l=l, e=0.5, platform=a)
        sol = (1,) * mech.n_legs
        without = disjoint_legs(vsmlab.design(design, r=r, l=l, e=0.5)) is not None
        if disjoint_legs(mech) is None:
            if without and any(vsmlab.workspace(mech, sol, 41, orientation=phi).n_points
                               for phi in np.radians(np.arange(0, 360, 30))):
                accepted += 1  # apart without the platform, a pose with it
            continue
        refused += 1
        for phi in np.radians(np.arange(0, 360, 30)):
            assert vsmlab.workspace(mech, sol, 41, orientation=phi).n_points == 0, (design, r, l, a)
    assert refused >= 10 and accepted >= 3, (refused, accepted)


def _problem(design, geometry, load, n, seed):
    mech = vsmlab.design(design, **geometry)
    sol = (1,) * mech.n_legs
    ws = vsmlab.workspace(mech, sol, 41)
    rng = np.random.default_rng(seed)
    cfg = ws.config.subset(np.isin(np.arange(ws.n_points), rng.choice(ws.n_points, n, replace=False)))
    sp = preload_space(cfg, "consistent", load)
    for_max, for_min, caps = joint_tables(mech)
    return cfg, sp, caps, for_max, for_min


@pytest.mark.parametrize("sense", ["max", "min"])
def test_a_pose_alone_equals_the_pose_in_a_batch_when_its_budget_binds(sense):
    # defect 5: a budget shared by the batch made uncertified results depend on the neighbours; the cap is the
    # pose's own now.  A tiny cap makes some searches stop uncertified; chunks of 7 poses split the batch.
    if sense == "max":  # the geometric term under (5, 0)
        cfg, sp, caps, for_max, for_min = _problem("4R^RR", dict(r=0.4, l=0.4), (5.0, 0.0), 24, 5)
        H, cap = actuated_hessians(cfg), 16
    else:  # a measured law without a convexity certificate (the case had noisy measured springs)
        cfg, sp, caps, for_max, for_min = _problem("4R^RR", dict(spring=noisy_measured_spring()), (0.0, -2.0),
                                                   24, 5)
        H, cap = None, 4
    tables = for_max if sense == "max" else for_min
    kw = dict(sense=sense, max_live_per_pose=cap, max_boxes=64 * 4 * 7)
    batch = branch_and_bound(cfg.A, sp.basis, sp.particular, caps, tables, hessians=H, **kw)
    assert not np.all(batch.certified), "the cap should bind at some poses"
    for i in range(cfg.n_poses):
        alone = branch_and_bound(cfg.A[[i]], sp.basis[[i]], sp.particular[[i]], caps, tables,
                                 hessians=None if H is None else H[[i]], **kw)
        for f in ("value", "bound", "gap", "certified"):
            np.testing.assert_array_equal(getattr(alone, f)[0], getattr(batch, f)[i], err_msg=f"pose {i} {f}")
        np.testing.assert_array_equal(alone.u[0], batch.u[i])


def test_the_second_tier_gives_the_full_caps_result():
    # a pose that passes the first tier's cap is searched again with the full cap: the same as one tier
    cfg, sp, caps, for_max, _ = _problem("4R^RR", dict(r=0.4, l=0.4), (5.0, 0.0), 16, 6)
    H = actuated_hessians(cfg)
    two = branch_and_bound(cfg.A, sp.basis, sp.particular, caps, for_max, sense="max", hessians=H,
                           max_live_per_pose=4096)
    one = branch_and_bound(cfg.A, sp.basis, sp.particular, caps, for_max, sense="max", hessians=H,
                           max_live_per_pose=4096, two_tiers=False)
    for f in ("value", "bound", "certified"):
        np.testing.assert_array_equal(getattr(one, f), getattr(two, f))


def test_table_rows_do_not_depend_on_the_worker_count():
    args = dict(r=0.4, l=0.4, e=0.5, resolution=15, load=(5.0, 0.0), geometric=True)
    one = vsmlab.stiffness_table(["3R^RR", "R^2RR+R^RR"], workers=1, **args)
    two = vsmlab.stiffness_table(["3R^RR", "R^2RR+R^RR"], workers=2, **args)
    assert [r.as_dict() for r in one.rows] == [r.as_dict() for r in two.rows]


def test_preload_for_a_direction_is_the_same_alone_and_in_a_batch():
    # defect 6: k_d = d^T K d was a three-operand einsum, whose order of summation depends on the batch
    mech = vsmlab.design("3R^RR")
    ws = vsmlab.workspace(mech, (1, 1, 1), 41)
    rng = np.random.default_rng(6)
    i = int(np.argmin(np.linalg.norm(ws.points - [0.1875, -0.1875], axis=1)))
    sel = np.unique(np.r_[i, rng.choice(ws.n_points, 24, replace=False)])
    target = {"direction_deg": 30.0, "kdir": 60.0}
    batch = vsmlab.preload_for(vsmlab.configure(mech, ws.points[sel], (1, 1, 1)), target=target)
    for k in range(0, sel.size, 4):
        alone = vsmlab.preload_for(vsmlab.configure(mech, ws.points[sel[[k]]], (1, 1, 1)), target=target)
        np.testing.assert_array_equal(alone.K[0], batch.K[k])
        np.testing.assert_array_equal(alone.preload[0], batch.preload[k])


def test_quadratic_form_is_batch_invariant():
    from vsmlab.analysis import quadratic_form
    rng = np.random.default_rng(0)
    d = rng.normal(size=(25, 2))
    K = rng.normal(size=(25, 2, 2)) * 1e3
    whole = quadratic_form(d, K)
    np.testing.assert_allclose(whole, np.einsum("ri,rij,rj->r", d, K, d), rtol=1e-12, atol=1e-9)
    for k in range(25):
        assert quadratic_form(d[[k]], K[[k]])[0] == whole[k]


def test_preload_for_an_lndet_target_at_an_unstable_pose_returns_no_negative_definite_k():
    mech = vsmlab.design("R^2RR+R^RR")
    cfg = vsmlab.configure(mech, [(-0.2, -0.25)], (1, 1))
    res = vsmlab.preload_for(cfg, target={"lndet": 10.0}, load=(20.0, 0.0), geometric=True)
    K = res.K[0]
    assert not res.reachable[0]
    assert np.all(np.isnan(K)) or np.linalg.eigvalsh(K)[0] > 0

"""The compiled box bounds (:mod:`vsmlab.analysis.certified._kernels`) against the NumPy reference.

The NumPy arithmetic they replaced is the reference (:class:`._reference_bounds.ReferenceProblem`, under
tests only): on random boxes of every kind of problem the compiled bounds agree with it to round-off, except
where the compiled path adds a rule of its own (monotone segments, ``d = 1``; the zonotope test, ``d = 2``),
which may only tighten a bound and never below what the truth reaches.  End to end, a search on either
(:class:`._reference_bounds.ReferenceQuantity`) certifies the same extremes: neither one's value passes the
other's bound.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import actuated_hessians, preload_space
from vsmlab.analysis.certified._kernels import hermite_values, via_search
from vsmlab.analysis.certified._problem import kernel_applies
from vsmlab.analysis.certified import branch_and_bound
from vsmlab.analysis.certified._problem import LndetProblem
from vsmlab.analysis.certified import joint_tables, kappa_table

from ._reference_bounds import ReferenceProblem, ReferenceQuantity, reference_via_certificate
from .test_certified import nleg, random_poses, via_in_preload_space


def _measured():
    from .test_certified import noisy_measured_spring

    return noisy_measured_spring()


def three_dof_4leg(cfg, seed=3):
    """A 4-leg configuration given a third, random Jacobian column (as ``test_certified_3dof``): d = 1, 3x3 K."""
    rng = np.random.default_rng(seed)
    A = np.concatenate([cfg.A, 0.3 * rng.normal(size=cfg.A.shape[:2] + (1,))], axis=-1)
    return dataclasses.replace(cfg, A=A)


#: (mechanism, solution, load, geometric term, 3-DOF)
CASES = {
    "load 4R^RR (d = 2)": (lambda: vsmlab.design("4R^RR"), (1, 2, 1, 1), (0.0, -5.0), False, False),
    "load 3R^RR (d = 1)": (lambda: vsmlab.design("3R^RR"), (1, 1, 1), (3.0, -8.0), False, False),
    "load 2R^R^R (d = 2)": (lambda: vsmlab.design("2R^R^R"), (2, 1), (5.0, 0.0), False, False),
    "geometric 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 2, 1), (-6.0, -4.0), True, False),
    "geometric 3R^RR (d = 1)": (lambda: vsmlab.design("3R^RR"), (2, 1, 1), (2.0, -6.0), True, False),
    "VIA in a preload space": (via_in_preload_space, (1, 1, 1), (0.0, -5.0), False, False),
    "3x3 K, 4 legs (d = 1)": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 1, 1), None, False, True),
    # a platform's own kinematics and geometric term (3x3 K with its Hessians), under a load with a moment
    "geometric 3x3 K, platform 4R^RR (d = 1)": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15),
                                                (1, 2, 1, 1), (0.0, -1.0, 0.05), True, "platform"),
    # five legs given a random third Jacobian column and random symmetric Hessians (d = 2: the KKT tests on one
    # and two faces, and the face candidates, compare as well)
    "geometric 3x3 K, 5 legs (d = 2)": (None, (1, 1, 1, 1, 1), (0.0, -2.0, 0.2), True, "5 legs"),
    # d = 3: boxes touching three bounds (the KKT test on three faces, a 3x3 Gram matrix)
    "load 5 legs (d = 3)": (lambda: nleg(5), (1, 1, 1, 1, 1), (0.0, -3.0), False, False),
    "geometric 3x3 K, platform 3R^R^R (d = 3)": (lambda: vsmlab.load_mechanism("examples/3RhRhR-platform.toml"),
                                                 (1, 1, 1), (0.0, -1.0, 0.05), True, "platform"),
    "measured spring 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(_measured()), (1, 1, 1), (0.0, -2.0),
                              False, False),
}


def _problem_data(case, n=40, seed=1):
    build, solution, load, geometric, three = CASES[case]
    if three == "5 legs":
        from .test_certified_3dof import three_dof

        cfg = three_dof(5, poses=min(n, 40), seed=seed)  # (its 41-point workspace grid holds some 60 poses)
        mech = cfg.mechanism
        from vsmlab.analysis import null_space, particular_torque

        basis = null_space(np.swapaxes(cfg.A, 1, 2))
        tau0 = particular_torque(cfg.A, np.array(load))
        rng = np.random.default_rng(seed + 7)
        H = rng.normal(size=(cfg.n_poses, mech.p, 3, 3)) * 0.05
        H = H + np.swapaxes(H, -1, -2)
        for_max, for_min, caps = joint_tables(mech)
        return cfg, basis, tau0, caps, for_max, for_min, H
    mech = build()
    poses = random_poses(mech, solution, n, seed=seed)
    if three == "platform":  # the constant-orientation workspace at phi = 0
        poses = np.concatenate([poses, np.zeros((len(poses), 1))], axis=1)
    cfg = vsmlab.configure(mech, poses, solution)
    cfg = cfg.subset(cfg.valid)
    if three is True:
        cfg = three_dof_4leg(cfg)
        from vsmlab.analysis import null_space, particular_torque

        basis = null_space(np.swapaxes(cfg.A, 1, 2))
        tau0 = particular_torque(cfg.A, np.array([0.0, -2.0, 0.1]))
    else:
        space = preload_space(cfg, "consistent", load)
        basis, tau0 = space.basis, space.particular
    H = actuated_hessians(cfg) if geometric else None
    for_max, for_min, caps = joint_tables(mech)
    return cfg, basis, tau0, caps, for_max, for_min, H


def _random_boxes(basis, tau0, caps, count, rng):
    """Boxes of every size (1e-5 to 1 of the initial box) about random points of the initial box."""
    N, p, d = basis.shape
    P = np.linalg.pinv(basis)  # (N, d, p)
    centre = -np.einsum("nap,np->na", P, tau0)
    half = np.einsum("nap,p->na", np.abs(P), caps)
    pose = rng.integers(0, N, count)
    u = centre[pose] + half[pose] * rng.uniform(-1.0, 1.0, (count, d))
    width = half[pose] * 10.0 ** rng.uniform(-5.0, 0.0, (count, 1)) * rng.uniform(0.1, 1.0, (count, d))
    return pose, u - width, u + width


FIELDS = ("keep", "f_lo", "f_hi", "centre", "f_c", "feas_c", "pd_c", "no_pd", "lo", "hi")


def _same(a, b, rtol=1e-12):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    both_nan = np.isnan(a) & np.isnan(b)
    with np.errstate(invalid="ignore"):  # inf - inf where both are the same infinity (a == b holds)
        return both_nan | (a == b) | (np.abs(a - b) <= rtol * np.maximum(1.0, np.abs(b)))


@pytest.mark.parametrize("sense", ["max", "min"])
@pytest.mark.parametrize("case", list(CASES))
def test_compiled_box_bounds_agree_with_numpy(case, sense):
    cfg, basis, tau0, caps, for_max, for_min, H = _problem_data(case)
    tables = for_max if sense == "max" else for_min
    compiled = LndetProblem(cfg.A, basis, tau0, caps, tables, H)
    reference = ReferenceProblem(cfg.A, basis, tau0, caps, tables, H)
    assert compiled.packed is not None, "the compiled bounds must cover this case"
    assert reference.packed is None
    for prob in (compiled, reference):
        prob.sign = 1.0 if sense == "max" else -1.0
    rng = np.random.default_rng(len(case))
    pose, lo, hi = _random_boxes(basis, tau0, caps, 6000, rng)
    got = compiled.boxes(pose, lo.copy(), hi.copy())
    want = reference.boxes(pose, lo.copy(), hi.copy())
    keep = np.asarray(want[0])
    assert 0.05 < keep.mean() < 1.0, "the random boxes should include both kinds"
    # the compiled path's own rule for monotone segments (d = 1): the box's extreme is at one end
    d = basis.shape[-1]
    if d == 1:
        st = reference._numpy_bounds(pose, lo.copy(), hi.copy())
        g_lo, g_hi, n_active, usable = st.g_lo, st.g_hi, st.n_active, st.usable
        end_rule = usable & np.any((g_lo > 0) | (g_hi < 0), axis=-1) & (n_active > 0)
    else:
        end_rule = np.zeros(pose.size, dtype=bool)
    assert d > 1 or end_rule.sum() > 50
    # boxes are dropped alike, except that the compiled path drops more: the segments whose extreme lies inside
    # F (d = 1), and (d = 2) the boxes where the zonotope sum_j c_j N_j that holds the gradient excludes 0
    got_keep = np.asarray(got[0])
    assert not np.any(got_keep & ~keep)
    zonotope = keep & ~got_keep & ~end_rule
    # with the geometric term the compiled path reads the gradient at the box's feasible points where the tests
    # need no more (the exclusion of 0, the KKT tests, a monotone segment's end, the centred bounds about c' where
    # its segments stay within the caps), and with a 2x2 K it bounds det K_x at the stiffness ends over the box
    # too (exact in the geometric part), so it proves more boxes positive definite (or not) and drops more: its
    # bounds are tighter or equal, and they hold at sample points (tests/analysis/test_geometric_speed.py)
    own_rule = H is not None
    own_det = own_rule and cfg.A.shape[-1] == 2
    if own_rule:
        zonotope = np.zeros_like(zonotope)
    if d != 2 or H is not None:
        assert not zonotope.any(), f"{case}: boxes kept differently"
    if d == 2 and H is None:
        assert zonotope.sum() >= 10, f"{case}: the zonotope test should drop some of these boxes"
    for b in np.flatnonzero(zonotope)[:200]:
        # no critical point: the gradients at points of the box lie in an open half-plane
        u = rng.uniform(got[8][b], got[9][b], (40, 2))
        _, g = reference.point_gradient(np.full(40, pose[b]), u)
        angle = np.sort(np.arctan2(g[:, 1], g[:, 0]))
        gaps = np.diff(np.r_[angle, angle[0] + 2 * np.pi])
        assert gaps.max() > np.pi, f"{case}: box {b} dropped with gradients all around 0"
    rows = keep & got_keep & ~end_rule
    for name, x, y in zip(FIELDS, got[:10], want[:10]):
        x, y = np.asarray(x), np.asarray(y)
        if own_rule and name in ("f_lo", "f_hi", "no_pd"):
            if name == "no_pd":
                assert not np.any(y[rows] & ~x[rows]), f"{case}: a box proved not positive definite no more"
            else:
                tighter = x[rows] >= y[rows] - 1e-9 if name == "f_lo" else x[rows] <= y[rows] + 1e-9
                assert np.all(tighter | (np.isnan(x[rows]) & np.isnan(y[rows]))), f"{case}: {name} looser"
            continue
        # with the geometric term det K = K11 K22 - K12^2 cancels (entries ~1e3, det ~1): the two paths' sums in
        # other orders (or a fused multiply-add) then differ by some 1e-16 * 1e6 relative in det, so the bounds
        # of ln det are compared to 1e-9 there (seen: 9e-12 on one box of 6000); everything else to 1e-12
        rtol = 1e-9 if H is not None and name in ("f_lo", "f_hi") else 1e-12
        assert np.all(_same(x[rows], y[rows], rtol)), f"{case}: {name} differs"
    # on monotone segments: tighter or equal (up to its round-off margin and the tables' error), and never below the value at the end the segment rises to
    kept_mono = keep & end_rule & np.asarray(got[0])
    f_lo, f_hi = np.asarray(got[1]), np.asarray(got[2])
    if sense == "max":
        assert np.all(f_hi[kept_mono] <= np.asarray(want[2])[kept_mono] + 1e-9)
    else:
        assert np.all(f_lo[kept_mono] >= np.asarray(want[1])[kept_mono] - 1e-9)
    if d == 1 and kept_mono.any():
        # the end the segment rises to (max) or falls to (min): the bound must still cover its value
        rising = g_lo[kept_mono, 0] > 0
        at_hi = rising if sense == "max" else ~rising
        end = np.where(at_hi, np.asarray(got[9])[kept_mono, 0], np.asarray(got[8])[kept_mono, 0])
        f_end, _, feasible = reference.value(pose[kept_mono], end[:, None])
        ok = feasible & np.isfinite(f_end)
        assert ok.sum() > 10
        if sense == "max":
            assert np.all(f_hi[kept_mono][ok] >= f_end[ok] - 1e-9)
        else:
            assert np.all(f_lo[kept_mono][ok] <= f_end[ok] + 1e-9)
    # the candidates the compiled path offers are feasible points with their true values
    # (on the active faces, up to the round-off of a projection: 1e-12 of the capacity, as the search allows)
    rows, u, f = got[11]
    # (the minimum with the geometric term on a segment, d = 1, falls to where K_x turns indefinite: few of the
    # ends it falls to are positive definite candidates)
    assert rows.size > 5 or (H is not None and d == 1 and sense == "min")
    tau = reference.torques(pose[rows], u)
    assert np.all(np.abs(tau) <= caps * (1 + 1e-12))
    f_true, pd, _ = reference.value(pose[rows], u)
    assert np.all(pd)
    np.testing.assert_allclose(f, f_true, rtol=0, atol=1e-9)
    if d > 1 and own_det:
        # more boxes proved positive definite take the face tests: the NumPy path's candidates and more
        ref_rows, ref_u, ref_f = want[11]
        assert np.all(np.isin(ref_rows, rows)) and rows.size >= ref_rows.size
    elif d > 1:  # no rule of its own: the same candidates as the NumPy path
        ref_rows, ref_u, ref_f = want[11]
        if d == 2:
            order, ref_order = np.lexsort((f, rows)), np.lexsort((ref_f, ref_rows))
            np.testing.assert_array_equal(rows[order], ref_rows[ref_order])
            np.testing.assert_allclose(f[order], ref_f[ref_order], rtol=1e-12)
        else:
            # d = 3: a few boxes' c' lies on their boundary or a cap to round-off (the kernel's Gauss-Jordan and
            # LAPACK's inverse differ in the last bits), so one of the two may take it and the other not
            common, i, j = np.intersect1d(rows, ref_rows, return_indices=True)
            assert np.setxor1d(rows, ref_rows).size <= max(4, 0.01 * ref_rows.size)
            assert common.size >= 20
            np.testing.assert_allclose(f[i], ref_f[j], rtol=1e-11)


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_search_certifies_the_same_extremes(case):
    cfg, basis, tau0, caps, for_max, for_min, H = _problem_data(case, n=80, seed=2)
    for sense, tables in (("max", for_max), ("min", for_min)):
        a = branch_and_bound(cfg.A, basis, tau0, caps, tables, sense=sense, hessians=H)
        b = branch_and_bound(cfg.A, basis, tau0, caps, tables, sense=sense, hessians=H, quantity=ReferenceQuantity())
        np.testing.assert_array_equal(a.feasible, b.feasible)
        assert np.all(a.certified == b.certified)
        # an unbounded minimum (the geometric term: K_x turns indefinite inside F) is found by both
        np.testing.assert_array_equal(np.isneginf(a.value), np.isneginf(b.value))
        ok = a.feasible & np.isfinite(a.value) & np.isfinite(b.value)
        assert (ok | np.isneginf(a.value)).sum() > 20
        if not ok.any():
            continue
        if sense == "max":
            assert np.all(a.value[ok] <= b.bound[ok] + 1e-9) and np.all(b.value[ok] <= a.bound[ok] + 1e-9)
        else:
            assert np.all(a.value[ok] >= b.bound[ok] - 1e-9) and np.all(b.value[ok] >= a.bound[ok] - 1e-9)
        # (a pose that reached its budget is uncertified in both, alike: its gap is its open boxes')
        assert a.certified[ok].sum() >= 0.5 * ok.sum()
        assert np.nanmax(a.gap[ok & a.certified]) <= 1e-6 * (1 + 1e-6)


def kinked_callable_spring():
    """A user's callable law whose stiffness has a kink (at gamma = 0.7): its table refines the kink's cells."""
    from vsmlab.model import CallableSpring

    return CallableSpring(lambda g: 3.0 * g + np.sign(g) * np.maximum(np.abs(g) - 0.7, 0.0) ** 2,
                          lambda g: 3.0 + 2.0 * np.maximum(np.abs(g) - 0.7, 0.0), gamma_max=1.5, name="kinked")


def test_which_tables_the_compiled_bounds_cover():
    """Every table the builders make: interpolated ones, a measured law's exact point values (its PCHIP,
    compiled too), a user's callable law (interpolated, its kink's cells refined); a 2x2 or 3x3 ``K``, with or
    without the geometric term."""
    from .test_certified import noisy_measured_spring

    measured, _, _ = joint_tables(vsmlab.design("3R^RR").replace_springs(noisy_measured_spring()))
    assert measured[0]._exact is not None and measured[0].pchip is not None
    assert kernel_applies(measured, 2)
    kinked, _, _ = joint_tables(vsmlab.design("3R^RR").replace_springs(kinked_callable_spring()))
    assert not kinked[0].exact_points and kinked[0].refined is not None
    assert kernel_applies(kinked, 2)
    paper = joint_tables(vsmlab.design("3R^RR"))[0]
    assert paper[0].refined is None  # a smooth law: no cell needs refining
    for m in (2, 3):  # with or without the geometric term: the kernel covers both
        assert kernel_applies(paper, m)
    assert not kernel_applies(paper, 4)


def test_a_kinked_laws_refined_cells_in_compiled_code():
    """The refined cells of a kinked callable law: the compiled point values (``value_slope``) equal the table's
    (``point``) at 20,001 torques, and both are within the table's value error of the law's own ``kappa``,
    which the refinement makes small (1e-7 of ``kappa``, where the plain cells leave some 1e-4 at the kink)."""
    from vsmlab.analysis.certified._kernels import value_slope, pack_tables

    spring = kinked_callable_spring()
    table = kappa_table(spring)
    pk = pack_tables([table]).arrays
    t = np.linspace(-table.cap, table.cap, 20001)
    t = np.concatenate([t, table.refined[0] * table.h + 0.37 * table.h])  # points in every refined cell
    got = np.array([value_slope(pk[0], pk[1], pk[2], pk[3], pk[5], pk[6], pk[10], 0, v) for v in t])
    g, dg = table.point(t)
    np.testing.assert_array_equal(got[:, 0], g)
    np.testing.assert_array_equal(got[:, 1], dg)
    exact = spring.stiffness(spring.inverse(np.abs(t), clip=True))
    assert np.all(np.abs(g - exact) <= table.value_error(t) + 1e-12 * exact)
    assert np.max(table.value_error(t)) <= 1e-7 * np.max(exact)
    plain = table.value_and_slope(t)[0]  # the interpolant of the plain cells
    assert np.max(np.abs(plain - exact)) > 1e-5 * np.max(exact)


def test_the_compiled_exact_values_of_a_measured_law():
    """The PCHIP inverse in compiled code against the law's own (``SpringLaw.inverse``) at 20,001 torques."""
    from vsmlab.analysis.certified._kernels import pchip_kappa, pack_tables

    from .test_certified import noisy_measured_spring

    table = kappa_table(noisy_measured_spring())
    pq = pack_tables([table]).arrays[10]
    t = np.linspace(0.0, table.cap, 20001)
    g, dg = table.point(t)
    got = np.array([pchip_kappa(pq, 0, v) for v in t])
    np.testing.assert_allclose(got[:, 0], g, rtol=1e-13)
    # kappa' jumps at the PCHIP's knots (s'' does): away from them the slopes agree
    x, _, torques = table.pchip
    near_knot = np.min(np.abs(t[:, None] - torques[None, :]), axis=1) < 1e-9 * table.cap
    np.testing.assert_allclose(got[~near_knot, 1], dg[~near_knot], rtol=1e-9, atol=1e-12)


def _hermite_reference(table, tau):
    """The Hermite interpolation of ``EvenFunctionTable`` in NumPy, as it was before it was compiled."""
    t = np.minimum(np.abs(tau), table.cap) / table.h
    i = np.minimum(np.floor(t), table.cells - 1).astype(np.intp)
    x = t - i
    x2, x3 = x * x, x * x * x
    g0, g1, m0, m1 = table._g[i], table._g[i + 1], table._dg[i] * table.h, table._dg[i + 1] * table.h
    g = (2 * x3 - 3 * x2 + 1) * g0 + (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) * g1 + (x3 - x2) * m1
    dg = (6 * x2 - 6 * x) * g0 + (3 * x2 - 4 * x + 1) * m0 + (-6 * x2 + 6 * x) * g1 + (3 * x2 - 2 * x) * m1
    return g, dg / table.h * np.sign(tau)


def test_compiled_hermite_interpolation_matches_numpy():
    table = kappa_table(vsmlab.paper_spring())
    rng = np.random.default_rng(0)
    tau = np.concatenate([rng.uniform(-1.2, 1.2, 5000) * table.cap, [0.0, table.cap, -table.cap, 2 * table.cap]])
    g_ref, dg_ref = _hermite_reference(table, tau)
    g = np.empty(tau.size)
    dg = np.empty(tau.size)
    hermite_values(table._g, table._dg, table.h, table.cells, table.cap, tau, g, dg, True)
    np.testing.assert_allclose(g, g_ref, rtol=1e-14, atol=0)
    np.testing.assert_allclose(dg, dg_ref, rtol=1e-13, atol=1e-13 * np.max(np.abs(dg_ref)))
    g2, dg2 = table.value_and_slope(tau.reshape(2, -1))
    assert g2.shape == (2, tau.size // 2)
    np.testing.assert_array_equal(g2.ravel(), g)
    np.testing.assert_array_equal(table.value(tau), g)


@pytest.mark.parametrize("sense", ["max", "min"])
def test_compiled_co_contraction_search_matches_numpy(sense):
    """``via_search`` against the NumPy sampling and golden sections it replaced."""
    table = kappa_table(vsmlab.paper_spring())
    T = table.cap
    t = np.linspace(0.0, 2.0 * T, 301)
    S = 129
    s = np.linspace(0.0, 1.0, S)
    sign = 1.0 if sense == "min" else -1.0
    t1 = (t[:, None] - T) + s[None, :] * (2.0 * T - t)[:, None]

    def total(x, shift):
        return _hermite_reference(table, x)[0] + _hermite_reference(table, x - shift)[0]

    h = total(t1, t[:, None])
    rows = np.arange(t.size)
    j = np.argmin(sign * h, axis=1)
    a, b = t1[rows, np.maximum(j - 1, 0)], t1[rows, np.minimum(j + 1, S - 1)]
    ratio = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(40):
        c, e = b - ratio * (b - a), a + ratio * (b - a)
        left = sign * total(c, t) < sign * total(e, t)
        b, a = np.where(left, e, b), np.where(left, a, c)
    x = 0.5 * (a + b)
    g_ref = np.where(sign * total(x, t) < sign * h[rows, j], total(x, t), h[rows, j])
    h_out, t1_out = np.empty((t.size, S)), np.empty((t.size, S))
    g, xs = np.empty(t.size), np.empty(t.size)
    via_search(table._g, table._dg, table.h, table.cells, 2.0 * T, t, s, sign, 40, h_out, t1_out, g, xs)
    np.testing.assert_allclose(h_out, h, rtol=1e-13)
    np.testing.assert_allclose(t1_out, t1, rtol=0, atol=1e-13 * T)
    np.testing.assert_allclose(g, g_ref, rtol=1e-12)
    # the torque found holds the net torque with both springs in range and gives the stiffness found
    assert np.all(np.abs(xs) <= T * (1 + 1e-12)) and np.all(np.abs(xs - t) <= T * (1 + 1e-12))
    np.testing.assert_allclose(total(xs, t), g, rtol=1e-12)


@pytest.mark.parametrize("case", [c for c in CASES if not CASES[c][3]])
def test_compiled_point_values_agree_with_numpy(case):
    """The minimum's Newton steps and convexity bound read values, gradients and their enclosures at points."""
    cfg, basis, tau0, caps, for_max, for_min, H = _problem_data(case)
    compiled = LndetProblem(cfg.A, basis, tau0, caps, for_min, None)
    reference = ReferenceProblem(cfg.A, basis, tau0, caps, for_min, None)
    rng = np.random.default_rng(5)
    pose, lo, hi = _random_boxes(basis, tau0, caps, 3000, rng)
    u = 0.5 * (lo + hi)
    for got, want in ((compiled.point_gradient(pose, u), reference.point_gradient(pose, u)),
                      (compiled.point_enclosure(pose, u), reference.point_enclosure(pose, u))):
        for x, y in zip(got, want):
            assert np.all(_same(x, y, rtol=1e-11))


@pytest.mark.parametrize("law", ["paper", "measured"])
@pytest.mark.parametrize("sense", ["max", "min"])
def test_compiled_co_contraction_certificate_matches_numpy(sense, law):
    """The table builder's chord certificate, compiled, against the NumPy reference: for interpolated point values
    (the paper's law) and a measured law's exact ones (its PCHIP, packed for the kernel)."""
    from pathlib import Path

    from vsmlab.analysis.certified import _tables as jt
    from vsmlab.io import load_spring_csv

    if law == "paper":
        table = kappa_table(vsmlab.paper_spring())
        assert not table.exact_points
    else:
        csv = Path(__file__).resolve().parents[2] / "examples" / "noisy_spring.csv"
        table = kappa_table(load_spring_csv(csv, fit="monotone"))
        assert table.exact_points
    T = table.cap
    t = np.linspace(0.0, 2.0 * T, 257)
    g, t1, bound = jt.via_optimum(table, t, sense)  # the compiled certificate
    sign = 1.0 if sense == "min" else -1.0
    s = np.linspace(0.0, 1.0, jt.VIA_SAMPLES)
    t1s = (t[:, None] - T) + s[None, :] * (2.0 * T - t)[:, None]
    h = table.point(t1s)[0] + table.point(t1s - t[:, None])[0]
    reference = reference_via_certificate(table, t, t1s, h, g, sign)
    np.testing.assert_allclose(bound, reference, rtol=1e-13, atol=0)
    assert np.all(sign * (g - bound) >= 0)  # a bound on the far side of the best value found


@pytest.mark.parametrize("one_sided", [False, True])
def test_the_minimums_anchor_split_tiles_each_box(one_sided):
    """``anchor_split``: the parts of a cut box cover it exactly (volumes add up, every sample point of the box
    lies in one part, none outside it), and on the part about the incumbent every ``|tau_j|`` stays within
    the range where ``ln k_j`` is convex (``one_sided``: a law convex only on torques of one sign, whose part
    keeps the sign of the incumbent's torques)."""
    from vsmlab.analysis.certified._kernels import anchor_split

    rng = np.random.default_rng(11)
    N, p, d = 30, 4, 2
    basis = rng.normal(size=(N, p, d))
    tau0 = 0.3 * rng.normal(size=(N, p))
    cap = np.full(p, 3.0)
    reach = cap.copy()
    if one_sided:
        cap[:3] = 0.0  # joints 0-2 convex on one sign only
        tau0 += np.sign(tau0) * 1.0  # incumbents' torques away from 0, so that boxes get cut
    lo = rng.uniform(-2.0, 0.0, (N, d))
    hi = lo + rng.uniform(0.5, 3.0, (N, d))
    anchor = lo + rng.uniform(0.05, 0.95, (N, d)) * (hi - lo)
    pose = np.arange(N, dtype=np.int64)
    out_pose, out_lo, out_hi = anchor_split(pose, lo, hi, anchor, basis, tau0, cap, reach)
    cut = np.bincount(out_pose, minlength=N) > 1
    assert cut.sum() >= 5, "some boxes should be cut"
    for n in range(N):
        parts = out_pose == n
        vol = np.prod(out_hi[parts] - out_lo[parts], axis=1)
        assert vol.sum() == pytest.approx(np.prod(hi[n] - lo[n]), rel=1e-12)
        assert np.all(out_lo[parts] >= lo[n]) and np.all(out_hi[parts] <= hi[n])
        u = lo[n] + rng.random((500, d)) * (hi[n] - lo[n])
        inside = np.all((u[:, None] >= out_lo[parts][None]) & (u[:, None] <= out_hi[parts][None]), axis=-1)
        assert np.all(inside.sum(axis=1) >= 1)
        if cut[n]:
            first = np.flatnonzero(parts)[0]  # the part about the incumbent comes first
            assert np.all((out_lo[first] <= anchor[n]) & (anchor[n] <= out_hi[first]))
            c, r = 0.5 * (out_lo[first] + out_hi[first]), 0.5 * (out_hi[first] - out_lo[first])
            tc, tr = tau0[n] + basis[n] @ c, np.abs(basis[n]) @ r
            t_anchor = tau0[n] + basis[n] @ anchor[n]
            even = np.abs(tc) + tr <= cap * (1 + 1e-12)
            one_sign = (np.abs(tc) + tr <= reach * (1 + 1e-12)) & (np.sign(tc - tr) == np.sign(t_anchor)) & (
                np.sign(tc + tr) == np.sign(t_anchor))
            assert np.all(even | one_sign)


def _kinked_case(name):
    """A design with the kinked fitted law of ``examples/noisy_spring.csv`` (its ``ln kappa`` is convex on each
    side of 0 only) and a load, as (mechanism, solution, load)."""
    from .test_certified import kinked_fitted_spring

    law = kinked_fitted_spring()
    return {"4R^RR, no load (d = 2)": (vsmlab.design("4R^RR").replace_springs(law), (1, 2, 1, 1), None),
            "4R^RR under (1, -2) (d = 2)": (vsmlab.design("4R^RR").replace_springs(law), (1, 1, 2, 1), (1.0, -2.0)),
            "3R^RR under (1, -3) (d = 1)": (vsmlab.design("3R^RR").replace_springs(law), (2, 1, 1), (1.0, -3.0))}[name]


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("case", ["4R^RR, no load (d = 2)", "4R^RR under (1, -2) (d = 2)",
                                  "3R^RR under (1, -3) (d = 1)"])
def test_the_minimums_convexity_bounds_hold_on_random_boxes_of_a_kinked_law(case, compiled):
    """The minimum's lower bound of every box (the kernel's, then the convexity bounds of a law whose ln kappa is
    convex on each side of 0 only: the tangent planes of boxes of one sign, and of boxes cut by kinks at a point
    on the kinks) is never above the least ``ln det K_x`` of a dense sample of the box's feasible points; and the
    convexity bounds do bind (they raise some boxes' bounds above the kernel's)."""
    mech, solution, load = _kinked_case(case)
    cfg = vsmlab.configure(mech, random_poses(mech, solution, 30, seed=4), solution)
    cfg = cfg.subset(cfg.valid)
    space = preload_space(cfg, "consistent", load)
    _, for_min, caps = joint_tables(mech)
    prob = (LndetProblem if compiled else ReferenceProblem)(cfg.A, space.basis, space.particular, caps, for_min, None)
    prob.sign = -1.0
    prob.log_convex = np.array([t.log_convex_cap for t in for_min])
    prob.log_convex_reach = np.array([t.log_convex_reach for t in for_min])
    assert np.all(prob.log_convex == 0.0) and np.all(prob.log_convex_reach > 5.0)
    rng = np.random.default_rng(8)
    N, p, d = space.basis.shape
    # small boxes about the small torques where the minimum and the kinks are
    P = np.linalg.pinv(space.basis)
    centre = -np.einsum("nap,np->na", P, space.particular)
    count = 300
    pose = rng.integers(0, N, count)
    u = centre[pose] + rng.uniform(-0.4, 0.4, (count, d))
    width = 10.0 ** rng.uniform(-3.0, -0.3, (count, 1)) * rng.uniform(0.3, 1.0, (count, d))
    lo, hi = u - width, u + width
    # anchors: some inside their boxes, some outside, some missing
    anchor = np.full((N, d), np.nan)
    anchor[: N // 2] = centre[: N // 2] + rng.uniform(-0.2, 0.2, (N // 2, d))
    plain = (LndetProblem if compiled else ReferenceProblem)(cfg.A, space.basis, space.particular, caps, for_min,
                                                              None)
    plain.sign = -1.0
    without = plain.boxes(pose, lo.copy(), hi.copy()).f_lo
    got = prob.boxes(pose, lo.copy(), hi.copy(), anchor[pose])
    assert np.sum(got.f_lo > without + 1e-9) >= 20, "the convexity bounds should bind on some boxes"
    n = 41 if d == 2 else 1601
    axes = np.linspace(0.0, 1.0, n)
    grid = np.stack(np.meshgrid(*[axes] * d, indexing="ij"), axis=-1).reshape(-1, d)
    worst = -np.inf
    for b in np.flatnonzero(got.keep & np.isfinite(got.f_lo)):
        pts = got.lo[b] + grid * (got.hi[b] - got.lo[b])
        f, _, feasible = prob.value(np.full(len(pts), pose[b]), pts)
        if np.any(feasible):
            worst = max(worst, float(got.f_lo[b] - np.min(f[feasible])))
    assert worst <= 1e-10, f"a bound is above a sampled value by {worst:.3g}"


@pytest.mark.parametrize("compiled", [True, False])
def test_boxes_proved_not_positive_definite_hold_no_positive_definite_point(compiled):
    """With the geometric term a box is proved to hold no positive definite ``K_x`` by the interval ``det`` or by
    the form ``v^T K_x v`` (largest over the box at most 0): a dense sample of such boxes finds no positive
    definite point; and the form proves boxes that the interval tests leave open (a design with many unstable
    poses, under a large load)."""
    mech = vsmlab.design("4R^RR", r=0.5, l=0.25, e=0.5)
    solution = (2, 2, 1, 1)
    cfg = vsmlab.configure(mech, random_poses(mech, solution, 40, seed=6), solution)
    cfg = cfg.subset(cfg.valid)
    load = (5.0, 0.0)
    space = preload_space(cfg, "consistent", load)
    H = actuated_hessians(cfg)
    for_max, _, caps = joint_tables(mech)
    prob = (LndetProblem if compiled else ReferenceProblem)(cfg.A, space.basis, space.particular, caps, for_max, H)
    ref = ReferenceProblem(cfg.A, space.basis, space.particular, caps, for_max, H)
    rng = np.random.default_rng(9)
    pose, lo, hi = _random_boxes(space.basis, space.particular, caps, 3000, rng)
    s = prob._compiled_bounds(pose, lo.copy(), hi.copy())[0] if compiled else prob._numpy_bounds(pose, lo, hi)
    rows = np.flatnonzero(s.box.keep & s.box.no_pd)
    assert rows.size >= 50
    # the interval tests alone
    klo, khi = _table_range(prob, s, rows)
    box = s.box
    K = ref._entry_bounds(pose[rows], np.maximum(klo, 0.0), khi, box.centre[rows], 0.5 * (box.hi[rows] - box.lo[rows]))
    sq_lo = np.where((K[0, 1][0] <= 0) & (K[0, 1][1] >= 0), 0.0, np.minimum(K[0, 1][0] ** 2, K[0, 1][1] ** 2))
    interval = (K[0, 0][1] <= 0) | (K[1, 1][1] <= 0) | (K[0, 0][1] * K[1, 1][1] - sq_lo <= 0)
    assert np.sum(~interval) >= 10, "the form should prove boxes that the interval det leaves open"
    n = 25
    axes = np.linspace(0.0, 1.0, n)
    grid = np.stack(np.meshgrid(axes, axes, indexing="ij"), axis=-1).reshape(-1, 2)
    for b in rows:
        pts = s.box.lo[b] + grid * (s.box.hi[b] - s.box.lo[b])
        _, pd, feasible = _pd_at(prob, pose[b], pts)
        assert not np.any(pd & feasible)


def _table_range(prob, s, rows):
    """The joint stiffness enclosures of the boxes ``rows`` of a stage ``s`` (the tables' ranges)."""
    klo = np.empty((rows.size, prob.p))
    khi = np.empty_like(klo)
    for t, cols in prob.groups:
        lo_, hi_, _, _ = t.bounds(s.tl[rows][:, cols], s.th[rows][:, cols])
        klo[:, cols], khi[:, cols] = lo_, hi_
    return klo, khi


def _pd_at(prob, p, pts):
    """``ln det``, positive definiteness and feasibility of ``K_x`` at points ``pts`` of pose ``p``."""
    return _value_pd(prob, np.full(len(pts), p), pts)


def _value_pd(prob, pose, u):
    tau = prob.torques(pose, u)
    feasible = np.all(np.abs(tau) <= prob.caps, axis=-1)
    k = np.empty(tau.shape)
    for t, cols in prob.groups:
        k[:, cols] = t.point(np.clip(tau[:, cols], -prob.caps[cols], prob.caps[cols]))[0]
    f, pd = prob._lndet(pose, k, u)
    return f, pd, feasible


@pytest.mark.parametrize("sense", ["max", "min"])
@pytest.mark.parametrize("case", ["geometric 3x3 K, platform 4R^RR (d = 1)", "geometric 3x3 K, 5 legs (d = 2)"])
def test_the_compiled_3x3_geometric_bounds_hold_at_sample_points(case, sense):
    """A 3x3 ``K_x`` with the geometric term in the kernel: at sample points of every kept box the value of
    ``ln det K_x`` (feasible, positive definite points) lies within the box's bounds, its gradient (central
    differences) within the gradient's enclosure, no point of a box proved not positive definite is positive
    definite, and every point of a box proved positive definite is."""
    cfg, basis, tau0, caps, for_max, for_min, H = _problem_data(case)
    prob = LndetProblem(cfg.A, basis, tau0, caps, for_max if sense == "max" else for_min, H)
    assert prob.packed is not None and prob.m == 3 and prob.geometric
    prob.sign = 1.0 if sense == "max" else -1.0
    rng = np.random.default_rng(17)
    pose, lo, hi = _random_boxes(basis, tau0, caps, 3000, rng)
    s, _ = prob._compiled_bounds(pose, lo.copy(), hi.copy())
    got = prob.boxes(pose, lo.copy(), hi.copy())
    d = basis.shape[-1]
    checked = {"value": 0, "no_pd": 0, "pd": 0, "gradient": 0}
    for b in np.flatnonzero(s.box.keep)[:600]:
        u = s.box.lo[b] + rng.random((30, d)) * (s.box.hi[b] - s.box.lo[b])
        P = np.full(len(u), pose[b])
        f, pd, feasible = _value_pd(prob, P, u)
        if s.box.no_pd[b]:
            assert not np.any(pd & feasible), f"box {b}: proved not positive definite"
            checked["no_pd"] += 1
            continue
        if s.usable[b]:
            assert np.all(pd[feasible]), f"box {b}: proved positive definite"
            checked["pd"] += feasible.sum()
        ok = pd & feasible
        scale = 1e-9 * np.maximum(1.0, np.abs(f[ok]))
        assert np.all(f[ok] >= got.f_lo[b] - scale) and np.all(f[ok] <= got.f_hi[b] + scale), f"box {b}: f"
        checked["value"] += ok.sum()
        if s.usable[b]:
            # central differences of the interpolated value, inside the box (steps 1e-6 of its width)
            h = 1e-6 * (s.box.hi[b] - s.box.lo[b])
            inner = u[np.all((u - h > s.box.lo[b]) & (u + h < s.box.hi[b]), axis=-1)]
            Pi = np.full(len(inner), pose[b])
            for a in range(d):
                e = np.zeros(d)
                e[a] = h[a]
                fp, pdp, feasp = _value_pd(prob, Pi, inner + e)
                fm, pdm, feasm = _value_pd(prob, Pi, inner - e)
                good = pdp & pdm & feasp & feasm
                g = (fp[good] - fm[good]) / (2 * h[a])
                tol = 1e-5 * (np.abs(s.g_lo[b, a]) + np.abs(s.g_hi[b, a]) + 1.0)
                assert np.all(g >= s.g_lo[b, a] - tol) and np.all(g <= s.g_hi[b, a] + tol), f"box {b}: gradient"
                checked["gradient"] += good.sum()
    assert checked["value"] > 500 and checked["no_pd"] > 20 and checked["pd"] > 100 and checked["gradient"] > 100, \
        checked

"""The compiled box arithmetic of the control quantities (``_form_kernels.form_box_bounds`` behind
``FormProblem.form_bounds``) on random boxes of every kind, against the truth and the NumPy reference.

For every case of :data:`FORM_CASES` (1-, 2- and 3-D control spaces, VIAs and their co-contractions, the load
``(0, -5)``, the geometric term, the measured law ``examples/noisy_spring.csv``, a softening law), every quantity
and both senses, on random boxes of random sizes (from the whole initial box down to 1e-4 of it) at random
poses:

- **truth**: the exact ``K_x`` (``spring_state``) at random feasible points of every kept box lies within the
  compiled bounds (to round-off, ``EPS`` relative to the pose's scale);
- **gradients**: central finite differences of the exact quantity at feasible points well inside the box lie
  within the compiled gradient enclosure (to the differences' own error); the enclosures hold at feasible
  points only (the slopes over the feasible torques, SPEC section 11);
- **reference**: the contracted boxes, ``keep``, the feasible centres (but for a centre on a torque bound, by
  round-off), the centre values, every bound and every gradient enclosure equal the NumPy reference's
  (``_reference_forms.py``) to round-off (``REF_EPS``).  The one known difference, the reference skipping the
  anisotropy's zonotope bound for a batch with no box ``s_lo > e``, does not arise in these batches; a box
  alone, where it may, is at least as tight here as there;
- **batches**: a box's compiled results are the same alone and in any batch, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis.certified._forms import FormProblem
from vsmlab.analysis.certified._spring_space import initial_box, spring_space, spring_state

from ._reference_forms import ReferenceFormProblem
from .test_directional_bulk import CASES

QUANTITIES = ("kdir", "lambda-max", "lambda-min", "anisotropy")
#: The cases (control dimension m): 1-D (3R^RR; R^2RR+R^RR, a VIA's co-contraction its one coordinate), 2-D
#: (4R^RR, 2R^R^R; 2R^2RR, two VIAs), 3-D (5R^RR), without and with a load, the geometric term (with two VIAs),
#: the measured law examples/noisy_spring.csv and a softening law.
FORM_CASES = ("3R^RR", "4R^RR", "4R^RR load", "2R^R^R", "2R^R^R load", "2R^2RR", "2R^2RR load", "5R^RR",
              "5R^RR load", "geometric 4R^RR", "geometric 2R^2RR", "measured 3R^RR", "measured 4R^RR load",
              "softening 4R^RR load", "R^2RR+R^RR load")
#: Round-off allowed for the bounds against the truth, relative to the pose's largest ``|lambda|`` (the anisotropy:
#: to its value); the bulk test's margin (``test_directional_bulk.EPS``).
EPS = 1e-10
#: Round-off allowed between the compiled and the reference arithmetic (summation order), relative to the
#: compared numbers and the pose's scale (on these boxes the two differ by at most 2e-14 of the largest value).
REF_EPS = 1e-12
POSES = 12
BOXES_PER_POSE = 12
POINTS_PER_BOX = 6


def _space(case, seed):
    make, solution, load, geometric = CASES[case]
    mech = make()
    rng = np.random.default_rng(seed)
    ws = vsmlab.workspace(mech, solution, 41)
    pts = ws.points[rng.choice(ws.n_points, size=min(4 * POSES, ws.n_points), replace=False)]
    cfg = vsmlab.configure(mech, pts + rng.uniform(-0.002, 0.002, pts.shape), solution)
    cfg = cfg.subset(cfg.valid)
    ss = spring_space(cfg, load=load, geometric=geometric)
    centre, half = initial_box(ss)
    # poses whose polytope is not empty (the load can be held): a feasible point found by rejection sampling
    ok = np.zeros(ss.n_poses, dtype=bool)
    for _ in range(200):
        z = centre + half * rng.uniform(-1, 1, half.shape)
        with np.errstate(invalid="ignore"):
            ok |= np.all(np.isfinite(z), axis=1) & ss.feasible(np.arange(ss.n_poses), np.nan_to_num(z), 0.0)
    rows = np.flatnonzero(ok)[:POSES]
    assert rows.size >= 3, f"{case}: too few feasible poses"
    return ss.subset(rows)


def _boxes(ss, rng):
    """Random boxes at every pose: random centres in the initial box, random sizes (1 down to 1e-4 of it)."""
    centre, half = initial_box(ss)
    pose = np.repeat(np.arange(ss.n_poses), BOXES_PER_POSE)
    n, m = pose.size, ss.m
    size = 10.0 ** rng.uniform(-4, 0, (n, 1)) * rng.uniform(0.3, 1.0, (n, m))
    size[::BOXES_PER_POSE] = 1.0  # the whole initial box
    mid = centre[pose] + half[pose] * rng.uniform(-1, 1, (n, m)) * (1 - size)
    return pose, mid - half[pose] * size, mid + half[pose] * size


def _values(K, quantity, d):
    lam = np.linalg.eigvalsh(K)
    if quantity == "kdir":
        return np.einsum("ri,rij,rj->r", d, K, d)
    if quantity == "lambda-max":
        return lam[:, 1]
    if quantity == "lambda-min":
        return lam[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lam[:, 0] > 0, lam[:, 1] / lam[:, 0], np.inf)


def _truth(ss, quantity, pose, z, d):
    return _values(spring_state(ss, pose, z, energy=False).K, quantity, d)


@pytest.fixture(scope="module", params=FORM_CASES)
def case(request):
    ss = _space(request.param, 1)
    rng = np.random.default_rng(2)
    pose, lo, hi = _boxes(ss, rng)
    a = rng.uniform(0, np.pi, pose.size)
    d = np.stack([np.cos(a), np.sin(a)], axis=-1)
    return request.param, ss, FormProblem(ss), ReferenceFormProblem(ss), pose, lo, hi, d


@pytest.mark.parametrize("quantity", QUANTITIES)
@pytest.mark.parametrize("sense", ["min", "max"])
def test_compiled_form_bounds_hold_the_truth_and_agree_with_the_reference(case, quantity, sense):
    name, ss, prob, ref, pose, lo, hi, d = case
    assert prob.packed is not None, "the compiled loop must serve this case"
    dq = d if quantity == "kdir" else None
    lo0, hi0 = lo.copy(), hi.copy()
    st, f_lo, f_hi, f_c, (g_lo, g_hi) = prob.form_bounds(pose, lo, hi, quantity, dq, gradient=True, sense=sense)
    assert np.array_equal(lo, lo0) and np.array_equal(hi, hi0), "the caller's boxes are contracted in a copy"
    rs, r_lo, r_hi, r_c, (rg_lo, rg_hi) = ref.form_bounds(pose, lo, hi, quantity, dq, gradient=True, sense=sense)
    keep = st["keep"]
    assert np.array_equal(keep, rs["keep"])
    # a centre on a torque bound is feasible or not by the round-off of its torques (summation order): only
    # there may the two differ
    t = ss.torques(pose, rs["c"])
    with np.errstate(invalid="ignore"):
        on_bound = np.any(np.abs(np.abs(t) - ss.caps) <= 1e-12 * ss.caps, axis=1)
    assert np.array_equal(st["feas"][~on_bound], rs["feas"][~on_bound])
    assert keep.sum() > pose.size // 3, f"{name}: too few kept boxes to test"
    for key in ("lo", "hi", "c"):
        np.testing.assert_allclose(st[key][keep], rs[key][keep], rtol=1e-13, atol=1e-13 * np.abs(rs[key]).max())
    K_scale = np.max(np.abs(np.linalg.eigvalsh(spring_state(ss, pose[keep], st["c"][keep], energy=False).K)), axis=1)
    scale = K_scale if quantity != "anisotropy" else np.maximum(np.abs(r_c[keep]), 1.0)
    scale = np.where(np.isfinite(scale), scale, 1.0)

    def close_or_tighter(x, y, side, what):
        """x (compiled) agrees with y (reference) to round-off, or is tighter on its side."""
        x, y = x[keep], y[keep]
        s = scale if x.ndim == 1 else scale[:, None] * np.maximum(1.0, np.abs(y))
        with np.errstate(invalid="ignore"):
            same = (x == y) | (np.abs(x - y) <= REF_EPS * np.where(np.isfinite(y), np.maximum(s, np.abs(y)), 1.0))
            tighter = (x >= y) if side == "lo" else (x <= y)
        bad = ~(same | tighter | (np.isnan(x) & np.isnan(y)))
        assert not bad.any(), f"{name} {quantity} {what}: {x[bad][:4]} vs reference {y[bad][:4]}"
        return same

    np.testing.assert_allclose(f_c[keep], r_c[keep], rtol=1e-10, atol=1e-12)
    same_lo = close_or_tighter(f_lo, r_lo, "lo", "f_lo")
    same_hi = close_or_tighter(f_hi, r_hi, "hi", "f_hi")
    same_glo = close_or_tighter(g_lo, rg_lo, "lo", "g_lo")
    same_ghi = close_or_tighter(g_hi, rg_hi, "hi", "g_hi")
    assert same_lo.all() and same_hi.all() and same_glo.all() and same_ghi.all()

    # the truth at random feasible points of every kept box
    rng = np.random.default_rng(3)
    rows = np.flatnonzero(keep)
    P = np.repeat(rows, POINTS_PER_BOX)
    z = st["lo"][P] + (st["hi"][P] - st["lo"][P]) * rng.uniform(0, 1, (P.size, ss.m))
    ok = ss.feasible(pose[P], z, 0.0)
    P, z = P[ok], z[ok]
    assert P.size > 0
    v = _truth(ss, quantity, pose[P], z, None if dq is None else d[P])
    sP = np.repeat(scale, POINTS_PER_BOX)[ok]
    fin = np.isfinite(v)
    with np.errstate(invalid="ignore"):
        assert np.all(v[fin] >= f_lo[P][fin] - EPS * sP[fin]), f"{name} {quantity}: a point below f_lo"
        assert np.all(v[fin] <= f_hi[P][fin] + EPS * sP[fin]), f"{name} {quantity}: a point above f_hi"
    if quantity == "anisotropy":  # a point without a positive definite K_x: +inf, only where f_hi allows it
        assert np.all(np.isinf(f_hi[P][~fin]))

    # gradients: central differences of the exact quantity at points well inside the box
    width = st["hi"][P] - st["lo"][P]
    h = 1e-5 * np.maximum(width, 1e-300)
    z = st["lo"][P] + width * rng.uniform(0.2, 0.8, (P.size, ss.m))
    for a in range(ss.m):
        e = np.zeros(ss.m)
        e[a] = 1.0
        zp, zm = z + h[:, a:a + 1] * e, z - h[:, a:a + 1] * e
        ok = ss.feasible(pose[P], zp, 0.0) & ss.feasible(pose[P], zm, 0.0) & (width[:, a] > 0)
        dd = None if dq is None else d[P][ok]
        vp = _truth(ss, quantity, pose[P][ok], zp[ok], dd)
        vm = _truth(ss, quantity, pose[P][ok], zm[ok], dd)
        with np.errstate(invalid="ignore"):  # the anisotropy of a point without a positive definite K_x: inf
            fd = (vp - vm) / (2 * h[ok, a])
        lo_a, hi_a = g_lo[P[ok], a], g_hi[P[ok], a]
        fin = np.isfinite(fd)
        # the differences' error: the third derivative times h^2 and the values' round-off over h
        tol = 1e-6 * (np.abs(fd) + np.where(np.isfinite(hi_a - lo_a), hi_a - lo_a, 0.0)) \
            + 1e-13 * sP[ok] / h[ok, a]
        with np.errstate(invalid="ignore"):
            assert np.all(fd[fin] >= lo_a[fin] - tol[fin]), f"{name} {quantity}: d/dz_{a} below its enclosure"
            assert np.all(fd[fin] <= hi_a[fin] + tol[fin]), f"{name} {quantity}: d/dz_{a} above its enclosure"


def test_form_bounds_contract_and_rows():
    """The output rows have names in step with the kernel, and an unknown quantity is an error."""
    from vsmlab.analysis.certified import _form_kernels as fk
    assert [getattr(fk, n) for n in fk.FORM_F_ROWS] == list(range(len(fk.FORM_F_ROWS)))
    assert [getattr(fk, n) for n in fk.FORM_B_ROWS] == list(range(len(fk.FORM_B_ROWS)))
    ss = _space("4R^RR", 1)
    centre, half = initial_box(ss)
    with pytest.raises(ValueError):
        FormProblem(ss).form_bounds(np.arange(ss.n_poses), centre - half, centre + half, "energy")
    # without gradient: four results, the same bounds
    pose = np.arange(ss.n_poses)
    a = FormProblem(ss).form_bounds(pose, centre - half, centre + half, "lambda-min")
    b = FormProblem(ss).form_bounds(pose, centre - half, centre + half, "lambda-min", gradient=True)
    assert len(a) == 4 and len(b) == 5
    for x, y in zip(a[1:], b[1:4]):
        np.testing.assert_array_equal(x, y)
    # degenerate boxes: a point (its bounds hold its exact value), an empty box and a NaN box (nothing kept)
    z = 0.5 * centre + 0.0 * half
    lo3 = np.concatenate([z, centre + half, np.full_like(centre, np.nan)])
    hi3 = np.concatenate([z, centre - half, np.full_like(centre, np.nan)])
    n = ss.n_poses
    pose3 = np.tile(pose, 3)
    for q in QUANTITIES:
        dq = np.tile([0.6, 0.8], (3 * n, 1)) if q == "kdir" else None
        st, f_lo, f_hi, f_c, (g_lo, g_hi) = FormProblem(ss).form_bounds(pose3, lo3, hi3, q, dq, gradient=True)
        assert not st["keep"][n:].any() and np.isnan(f_c[n:]).all()
        ok = st["keep"][:n] & ss.feasible(pose, z, 0.0)
        assert ok.any()
        v = _truth(ss, q, pose[ok], z[ok], None if dq is None else dq[:n][ok])
        scale = np.maximum(np.abs(v), 1.0)
        assert np.all(f_lo[:n][ok] <= v + EPS * scale) and np.all(v <= f_hi[:n][ok] + EPS * scale)


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_a_box_gets_the_same_bounds_alone_and_in_any_batch(case, quantity):
    """The compiled loop bounds box by box: a box's results do not depend on the rest of its batch (the NumPy
    reference's anisotropy did: it skipped the zonotope bound for a batch with no box ``s_lo > e``)."""
    name, ss, prob, ref, pose, lo, hi, d = case
    dq = d if quantity == "kdir" else None
    full = prob.form_bounds(pose, lo, hi, quantity, dq, gradient=True, sense="min")
    order = np.random.default_rng(4).permutation(pose.size)
    for rows in (order, order[:7], order[7:8]):
        part = prob.form_bounds(pose[rows], lo[rows], hi[rows], quantity, None if dq is None else dq[rows],
                                gradient=True, sense="min")
        for key in ("lo", "hi", "c", "keep", "feas"):
            np.testing.assert_array_equal(part[0][key], full[0][key][rows])
        for x, y in zip(part[1:4], full[1:4]):
            np.testing.assert_array_equal(x, y[rows])
        for x, y in zip(part[4], full[4]):
            np.testing.assert_array_equal(x, y[rows])
    if quantity == "anisotropy":
        # boxes alone in the reference: where it skips the zonotope bound the compiled f_lo is as tight or tighter
        keep = full[0]["keep"]
        for i in np.flatnonzero(keep)[:20]:
            r = ref.form_bounds(pose[i:i + 1], lo[i:i + 1], hi[i:i + 1], quantity, None, sense="min")
            with np.errstate(invalid="ignore"):  # inf - inf: a box without a positive definite K_x
                near = np.abs(np.array([full[1][i], full[2][i]]) - np.array([r[1][0], r[2][0]])) \
                    <= REF_EPS * np.maximum(1.0, np.abs(np.array([r[1][0], r[2][0]])))
            assert full[1][i] >= r[1][0] or near[0] or np.isnan(r[1][0])
            assert full[2][i] <= r[2][0] or near[1] or np.isnan(r[2][0])


@pytest.mark.parametrize("sense", ["min", "max"])
def test_skipping_dropped_boxes_leaves_everything_the_search_reads(case, sense):
    """``skip_dropped``: an anisotropy box whose gradient enclosure through ``t`` excludes 0 comes back
    unbounded (NaN bounds, that enclosure); every other output is the one without it, bit for bit, and the boxes
    the search keeps (0 in every coordinate's enclosure) keep their bounds and enclosures bit for bit."""
    name, ss, prob, _, pose, lo, hi, _ = case
    full = prob.form_bounds(pose, lo, hi, "anisotropy", gradient=True, sense=sense)
    fast = prob.form_bounds(pose, lo, hi, "anisotropy", gradient=True, sense=sense, skip_dropped=True)
    for key in ("lo", "hi", "c", "keep", "feas"):
        np.testing.assert_array_equal(fast[0][key], full[0][key])
    np.testing.assert_array_equal(fast[3], full[3])  # the centres' values: the dropped boxes' face points
    keep = full[0]["keep"]

    def critical(g):
        return ~np.any((g[0] > 0) | (g[1] < 0), axis=1)

    np.testing.assert_array_equal(critical(fast[4])[keep], critical(full[4])[keep])
    skipped = keep & np.isnan(fast[1]) & ~np.isnan(full[1])
    assert np.all(~critical(fast[4])[skipped])
    rest = keep & ~skipped
    for x, y in zip(fast[1:3] + fast[4], full[1:3] + full[4]):
        np.testing.assert_array_equal(x[rest], y[rest])
    if ss.hessians is None:
        assert skipped.any(), f"{name}: no box skipped, nothing tested"
    else:
        assert not skipped.any(), "with the geometric term nothing is skipped"


#: The cases whose laws have no curvature enclosure (a measured law, a user's callable law): no second-order form.
FIRST_ORDER_ONLY = ("measured 3R^RR", "measured 4R^RR load", "softening 4R^RR load")


def test_the_anisotropys_second_order_forms_tighten_its_bounds_where_they_apply(case):
    """The anisotropy's bounds take the second-order forms (SPEC section 11) wherever every spring's law has a
    curvature enclosure: against the reference with them turned off, the compiled bounds are as tight or tighter
    on every box and strictly tighter on many (here at least a third of the kept boxes, on both sides); for the
    measured and callable laws they are off, and the two agree."""
    name, ss, prob, ref, pose, lo, hi, _ = case
    st, f_lo, f_hi, _ = prob.form_bounds(pose, lo, hi, "anisotropy", sense="min")
    first = ref._form_state

    def first_order(*args):
        s_ = first(*args)
        s_["taylor"]["ok"][:] = False
        return s_

    ref._form_state = first_order
    try:
        _, r_lo, r_hi, _ = ref.form_bounds(pose, lo, hi, "anisotropy", sense="min")
    finally:
        ref._form_state = first
    keep = st["keep"] & np.isfinite(r_lo) & np.isfinite(r_hi) & np.isfinite(f_lo) & np.isfinite(f_hi)
    tol = REF_EPS * np.maximum(1.0, np.abs(r_hi[keep]))
    assert np.all(f_lo[keep] >= r_lo[keep] - tol) and np.all(f_hi[keep] <= r_hi[keep] + tol)
    lower, upper = f_lo[keep] > r_lo[keep] + tol, f_hi[keep] < r_hi[keep] - tol
    if name in FIRST_ORDER_ONLY:
        assert not lower.any() and not upper.any()
    else:
        assert lower.mean() >= 1 / 3 and upper.mean() >= 1 / 3, (name, lower.mean(), upper.mean())


#: The cases without the quadratic models' bound of the anisotropy: a 3-D control space, laws without a curvature
#: enclosure.
NO_QUADRATIC_MODELS = ("5R^RR", "5R^RR load") + FIRST_ORDER_ONLY


def test_the_anisotropys_quadratic_models_tighten_its_lower_bound_where_they_apply(case):
    """The anisotropy's lower bound takes the quadratic models (SPEC section 11, "Second-order forms") for ``m <= 2``
    where every law has a curvature enclosure: against the reference without them the compiled bound is as tight
    or tighter on every box and strictly tighter on at least a third of them (on the bench's designs, about half
    of the searched boxes); elsewhere they are off and the two agree."""
    import tests.analysis._reference_forms as reference
    name, ss, prob, ref, pose, lo, hi, _ = case
    st, f_lo, _, _ = prob.form_bounds(pose, lo, hi, "anisotropy", sense="min")
    models = reference.quadratic_isotropy_h
    reference.quadratic_isotropy_h = lambda st_, rows, t_c: np.full(rows.size, -np.inf)
    try:
        _, r_lo, _, _ = ref.form_bounds(pose, lo, hi, "anisotropy", sense="min")
    finally:
        reference.quadratic_isotropy_h = models
    keep = st["keep"] & np.isfinite(r_lo) & np.isfinite(f_lo)
    tol = REF_EPS * np.maximum(1.0, np.abs(r_lo[keep]))
    assert np.all(f_lo[keep] >= r_lo[keep] - tol)
    tighter = f_lo[keep] > r_lo[keep] + tol
    if name in NO_QUADRATIC_MODELS:
        assert not tighter.any()
    else:
        assert tighter.mean() >= 1 / 3, (name, tighter.mean())


def test_the_anisotropys_quadratic_models_tighten_its_upper_bound_where_they_apply(case):
    """The anisotropy's upper bound (a maximum's search) takes the upper quadratic models over sub-sectors of
    ``w``'s angle (SPEC section 11): against the reference without them the compiled bound is as tight or tighter on
    every box, strictly on at least a twentieth of these random boxes (a tenth to a third on most cases; with a
    target, as in the search, on far more); where the models do not apply the two agree."""
    name, ss, prob, ref, pose, lo, hi, _ = case
    st, _, f_hi, _ = prob.form_bounds(pose, lo, hi, "anisotropy", sense="max")
    models = type(ref)._isotropy_upper
    type(ref)._isotropy_upper = lambda self, st_: np.full(st_["r"].shape[0], np.inf)
    try:
        _, _, r_hi, _ = ref.form_bounds(pose, lo, hi, "anisotropy", sense="max")
    finally:
        type(ref)._isotropy_upper = models
    keep = st["keep"] & np.isfinite(r_hi) & np.isfinite(f_hi)
    tol = REF_EPS * np.maximum(1.0, np.abs(r_hi[keep]))
    assert np.all(f_hi[keep] <= r_hi[keep] + tol)
    tighter = f_hi[keep] < r_hi[keep] - tol
    if name in NO_QUADRATIC_MODELS:
        assert not tighter.any()
    else:
        assert tighter.mean() >= 1 / 20, (name, tighter.mean())


@pytest.mark.parametrize("quantity", ["lambda-min", "lambda-max", "anisotropy"])
@pytest.mark.parametrize("sense", ["min", "max"])
def test_a_target_keeps_the_bounds_valid_and_drops_at_least_as_many_boxes(case, quantity, sense):
    """With the search's threshold of every box (``target``), the eigenvalues' and the anisotropy's bounds on the
    searched side take the quadratic models at the target (SPEC section 11, "Quadratic models") and stop once they
    reach it: still on their side of the truth at random points of every box, and reaching the target on every box
    the bound without one reaches it (and on more of them where the models apply).  Short of the target a bound
    may be less sharp than without one: only whether it reaches the target matters to the search."""
    name, ss, prob, _, pose, lo, hi, _ = case
    st, free_lo, free_hi, f_c = prob.form_bounds(pose, lo, hi, quantity, sense=sense)
    free = free_lo if sense == "min" else free_hi
    rng = np.random.default_rng(5)
    # targets about the boxes' centre values: some on the near side of their bounds, some beyond
    shift = rng.uniform(-0.05, 0.01, f_c.size) if sense == "min" else rng.uniform(-0.01, 0.05, f_c.size)
    with np.errstate(invalid="ignore"):  # an infinite centre value (no definite K_x there): no target
        target = np.where(np.isfinite(f_c), f_c + np.abs(f_c) * shift, np.nan)
    st2, a_lo, a_hi, _ = prob.form_bounds(pose, lo, hi, quantity, sense=sense, target=target)
    aimed = a_lo if sense == "min" else a_hi
    keep = st["keep"] & np.isfinite(free) & np.isfinite(aimed) & np.isfinite(target)
    assert keep.sum() >= 20, (name, keep.sum())  # with the geometric term most random boxes hold no definite K_x
    if sense == "min":
        reached_free, reached_aimed = free[keep] >= target[keep], aimed[keep] >= target[keep]
    else:
        reached_free, reached_aimed = free[keep] <= target[keep], aimed[keep] <= target[keep]
    assert np.all(reached_aimed[reached_free]), name
    assert reached_free.sum() > 0
    if quantity == "anisotropy" and name not in NO_QUADRATIC_MODELS and not name.startswith("geometric"):
        # targets between the untargeted bound and the centre's value, which that bound cannot reach: the bounds at
        # the target reach some of them (the eigenvalues' models gain on the search's coarse boxes, which these
        # random ones seldom are; with the geometric term few random boxes hold a definite K_x)
        with np.errstate(invalid="ignore"):
            between = np.where(keep, free + rng.uniform(0.0, 1.0, free.size) * (f_c - free), np.nan)
        _, b_lo, b_hi, _ = prob.form_bounds(pose, lo, hi, quantity, sense=sense, target=between)
        gained = (b_lo >= between) if sense == "min" else (b_hi <= between)
        assert np.any(gained[keep] & (between[keep] != free[keep])), name
    rows = np.flatnonzero(keep)
    P = np.repeat(rows, POINTS_PER_BOX)
    z = st2["lo"][P] + (st2["hi"][P] - st2["lo"][P]) * rng.uniform(0, 1, (P.size, ss.m))
    ok = ss.feasible(pose[P], z, 0.0)
    v = _truth(ss, quantity, pose[P][ok], z[ok], None)
    b = aimed[P][ok]
    fin = np.isfinite(v)
    slack = EPS * np.maximum(np.abs(v[fin]), 1.0)
    if sense == "min":
        assert np.all(v[fin] >= b[fin] - slack), f"{name} {quantity}: a point below the targeted bound"
    else:
        assert np.all(v[fin] <= b[fin] + slack), f"{name} {quantity}: a point above the targeted bound"
    with pytest.raises(ValueError, match="one value per box"):
        prob.form_bounds(pose, lo, hi, quantity, sense=sense, target=target[:2])


def _settling_thresholds(ss, prob, quantity, pose, mid, half, steps):
    """For boxes of half-width ``half`` about ``mid``: the smallest relative margin ``delta`` (of ``steps``) below
    the least value on a 9 x 9 grid of each box at which the targeted lower bound reaches the target (``inf``:
    none does), and whether every grid point is feasible; asserts the bound stays below every feasible value."""
    g = np.linspace(-1.0, 1.0, 9)
    grid = np.array([[a, b] for a in g for b in g])
    P = np.repeat(np.arange(pose.size), len(grid))
    z = mid[P] + half[P] * np.tile(grid, (pose.size, 1))
    feasible = ss.feasible(pose[P], z, 0.0).reshape(-1, len(grid)).all(axis=1)
    least = _truth(ss, quantity, pose[P], z, None).reshape(-1, len(grid)).min(axis=1)
    need = np.full(pose.size, np.inf)
    for delta in steps:  # largest first: need ends at the smallest that settles
        target = least * (1.0 - delta)
        _, f_lo, _, _ = prob.form_bounds(pose, mid - half, mid + half, quantity, sense="min", target=target)
        assert not np.any(feasible & (f_lo > least * (1.0 + EPS))), "a bound above a feasible value"
        need = np.where(f_lo >= target, delta, need)
    return need, feasible & np.isfinite(least)


@pytest.mark.parametrize("name", ["4R^RR", "4R^RR load", "2R^R^R load"])
def test_lambda_mins_quadratic_models_are_exact_to_second_order(name):
    """``lambda_min``'s lower bound in its minimum's search (SPEC section 11, "Quadratic models of
    ``lambda_min``") is exact to second order: on boxes about random feasible points, the margin below the box's
    least value at which the bound settles a box shrinks as the cube of the box, so halving the box divides the
    median margin by at least 4.5 (the decoupled bound ``s - max q^2 / (p - s)``, second order, by 1.8-3.2 on these
    boxes; the cube's 8, on a grid of quarter decades).  On 4R^RR under (0, -5) the median margin at a half-width of
    1/400 of the initial box was 1.8e-5 without the models and 5.6e-7 with them."""
    ss = _space(name, 1)
    prob = FormProblem(ss)
    rng = np.random.default_rng(3)
    centre, half = initial_box(ss)
    pose = np.repeat(np.arange(ss.n_poses), 20)
    mid = centre[pose] + half[pose] * rng.uniform(-0.8, 0.8, (pose.size, ss.m))
    inside = ss.feasible(pose, mid, 0.0)
    pose, mid = pose[inside], mid[inside]
    steps = 10.0 ** -np.arange(1.0, 10.01, 0.25)
    medians = []
    for rel in (1e-2, 5e-3, 2.5e-3):
        need, ok = _settling_thresholds(ss, prob, "lambda-min", pose, mid, half[pose] * rel, steps)
        assert ok.sum() >= 100
        medians.append(np.median(need[ok]))
    assert np.all(np.isfinite(medians)), medians
    assert medians[0] / medians[1] >= 4.5 and medians[1] / medians[2] >= 4.5, (name, medians)


def test_load_form_kernels_compiles_the_production_signature():
    """``load_form_kernels`` with the production layout of packed tables leaves the kernel cached."""
    from vsmlab.analysis.certified._form_kernels import form_kernels_cached, load_form_kernels
    ss = _space("3R^RR", 1)
    load_form_kernels(FormProblem(ss).packed)
    assert form_kernels_cached() in (True, None)

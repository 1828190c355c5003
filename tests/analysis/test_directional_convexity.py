"""The control quantities' shortcuts from convexity and monotonicity (SPEC section 11, issue 23).

- the tangent bounds of ``k_d``, ``lambda_max`` and ``lambda_min`` on boxes where every spring's stiffness is
  convex (``_FormBoxes._convex_bound``) hold the truth at random points of random boxes, and are tight at the
  minimiser that Newton steps (``_newton_convex``) find;
- the conditions under which the minimum is at ``z = 0`` and the maximum on the polytope's boundary hold
  exactly where their proof does (no load, no geometric term, stiffening laws; not for the anisotropy);
- the anisotropy's polish from several seeds reaches isotropy where it is reachable, and the poses it skips
  (``isotropy_excluded``) hold no isotropic ``K_x``;
- the anisotropy's incumbents before its interior search: the gradient of ``t = |w| / mu`` against finite
  differences, the start inside the polygon reaching isotropic points the seeds miss, and the Newton steps on
  ``t`` reaching the local minima of an independent search while leaving blocked boundary points alone.
"""

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import workspace
from vsmlab.analysis.certified import _directional as D
from vsmlab.analysis.certified._spring_space import initial_box, spring_space, spring_state

from .test_certified import softening_spring
from .test_directional_overhead import _space as _sample_space

LOAD = (0.0, -5.0)


def _space(did, load, n=60, seed=5, springs=None):
    """:func:`test_directional_overhead._space` with this module's sample."""
    return _sample_space(did, load, n=n, seed=seed, springs=springs)


def _config(did, n=60, seed=5):
    """The configuration behind :func:`_space` (its valid poses are the space's)."""
    mech = vsmlab.design(did)
    sol = (1,) * mech.n_legs
    ws = workspace(mech, sol, 41)
    idx = np.sort(np.random.default_rng(seed).choice(ws.n_points, size=min(n, ws.n_points), replace=False))
    return vsmlab.configure(mech, ws.points[idx], sol)


def _interior_boxes(ss, rng, per_pose=6):
    """Random small boxes about random feasible points, with a random anchor (some inside their box)."""
    c, h = initial_box(ss)
    pose = np.repeat(np.arange(ss.n_poses), per_pose)
    centre = c[pose] + 0.3 * h[pose] * rng.uniform(-1, 1, (pose.size, ss.m))
    half = h[pose] * rng.uniform(0.002, 0.05, (pose.size, 1))
    anchor = centre + half * rng.uniform(-3, 3, (pose.size, ss.m))
    return pose, centre - half, centre + half, anchor


def test_convex_bounds_only_from_two_control_dimensions():
    # a 1-D search ends in a few cheap boxes: the tangent bounds and Newton steps would cost more than they save
    assert D._FormBoxes(_space("3R^RR", LOAD, n=5), "kdir", np.zeros((5, 2)), "min").log_convex is None
    assert D._FormBoxes(_space("4R^RR", LOAD, n=5), "kdir", np.zeros((5, 2)), "min").log_convex is not None


@pytest.mark.parametrize("quantity", ["kdir", "lambda-max", "lambda-min"])
@pytest.mark.parametrize("did", ["4R^RR", "2R^R^R"])
def test_convex_bounds_hold_the_truth(did, quantity):
    ss = _space(did, LOAD)
    rng = np.random.default_rng(11)
    pose, lo, hi, anchor = _interior_boxes(ss, rng)
    a = rng.uniform(0, np.pi, ss.n_poses)
    directions = np.stack([np.cos(a), np.sin(a)], axis=-1) if quantity == "kdir" else None
    boxes = D._FormBoxes(ss, quantity, directions, "min")
    assert boxes.log_convex is not None and np.all(boxes.log_convex > 0), "the paper's law is convex near 0"
    d = None if directions is None else directions[pose]
    st, f_lo, _, _ = boxes.forms.form_bounds(pose, lo, hi, quantity, d, gradient=False, sense="min")
    bound = boxes._convex_bound(pose, anchor, st, np.full(pose.size, -np.inf), d)
    used = np.isfinite(bound)
    assert used.sum() > pose.size // 3, "too few boxes inside the convex range to test"
    # the truth at random points of every box that the bound covers
    rows = np.flatnonzero(used)
    R = np.repeat(rows, 50)
    z = st["lo"][R] + (st["hi"][R] - st["lo"][R]) * rng.uniform(0, 1, (R.size, ss.m))
    K = spring_state(ss, pose[R], z, energy=False, derivatives=False).K
    v = D.quantity_values(K, quantity, None if d is None else d[R])
    worst = np.full(pose.size, np.inf)
    np.minimum.at(worst, R, v)
    assert np.all(bound[rows] <= worst[rows] + 1e-12 * np.abs(worst[rows])), \
        f"{did} {quantity}: a tangent bound above the truth by {np.max(bound[rows] - worst[rows]):.3g}"
    # not vacuous: the bound beats the box bound somewhere
    assert np.any(bound[rows] > f_lo[rows])


@pytest.mark.parametrize("quantity", ["kdir", "lambda-max", "lambda-min"])
@pytest.mark.parametrize("did", ["4R^RR", "2R^R^R", "5R^RR"])
def test_compiled_tangent_bounds_match_the_exact_laws(did, quantity):
    """The compiled tangent bounds (the tables' enclosures at the anchor) against the NumPy ones from the exact
    laws' values and slopes (``_reference_forms.exact_tangent_bounds``): used on the same boxes, equal to within
    the tables' error (1e-9 of the value), and never above the exact ones by more than round-off."""
    from ._reference_forms import exact_tangent_bounds

    ss = _space(did, LOAD, n=30) if did != "5R^RR" else _space_nleg(5, LOAD)
    rng = np.random.default_rng(17)
    pose, lo, hi, anchor = _interior_boxes(ss, rng)
    anchor[::5] = np.nan  # no incumbent: the centre
    a = rng.uniform(0, np.pi, pose.size)
    d = np.stack([np.cos(a), np.sin(a)], axis=-1) if quantity == "kdir" else None
    boxes = D._FormBoxes(ss, quantity, None, "min")
    st, _, _, _ = boxes.forms.form_bounds(pose, lo, hi, quantity, d, gradient=False, sense="min")
    got = boxes.forms.tangent_bounds(pose, st["lo"], st["hi"], st["keep"], anchor, quantity, d, boxes.log_convex)
    ref = exact_tangent_bounds(ss, pose, st["lo"], st["hi"], st["keep"], anchor, quantity, d, boxes.log_convex)
    assert np.array_equal(np.isfinite(got), np.isfinite(ref)) and np.isfinite(got).sum() >= 20
    ok = np.isfinite(ref)
    scale = np.abs(ref[ok]) + 1.0
    assert np.all(got[ok] <= ref[ok] + 1e-12 * scale), "the compiled bound is above the exact one"
    cost = np.max((ref[ok] - got[ok]) / scale)
    assert cost < 1e-9, f"the tables' enclosures cost {cost:.2g}"


def _space_nleg(n, load, count=30, seed=5):
    """The spring space of an ``n``-leg mechanism (control dimension ``n - 2``) at a seeded workspace sample."""
    from .test_certified import nleg

    mech = nleg(n)
    sol = (1,) * mech.n_legs
    ws = workspace(mech, sol, 41)
    idx = np.sort(np.random.default_rng(seed).choice(ws.n_points, size=min(count, ws.n_points), replace=False))
    cfg = vsmlab.configure(mech, ws.points[idx], sol)
    return spring_space(cfg.subset(cfg.valid), load=load)


@pytest.mark.parametrize("quantity", ["kdir", "lambda-max", "lambda-min"])
def test_newton_reaches_the_loaded_minimum_and_its_bound_is_tight(quantity):
    ss = _space("4R^RR", LOAD, n=30)
    N, m = ss.n_poses, ss.m
    d = np.tile([np.cos(0.4), np.sin(0.4)], (N, 1)) if quantity == "kdir" else None
    c, h = initial_box(ss)
    z0 = c + 0.05 * h
    best = -D.quantity_values(spring_state(ss, np.arange(N), z0, energy=False).K, quantity, d)
    b1, z1 = D._newton_convex(ss, quantity, best, z0, np.arange(N), d, steps=8)
    assert np.all(b1 >= best)
    _, g = D._form_value_gradient(ss, np.arange(N), z1, quantity, d)
    f1 = -b1
    # at the polished point the gradient is round-off (relative to the value over the box's size)
    assert np.median(np.max(np.abs(g), axis=1) * np.max(h, axis=1) / np.abs(f1)) < 1e-8
    # the tangent bound of a box about it is the value up to the tolerance of the search (1e-6 relative)
    boxes = D._FormBoxes(ss, quantity, d, "min")
    lo, hi = z1 - 1e-3 * h, z1 + 1e-3 * h
    st, _, _, _ = boxes.forms.form_bounds(np.arange(N), lo, hi, quantity, d, gradient=False, sense="min")
    bound = boxes._convex_bound(np.arange(N), z1, st, np.full(N, -np.inf), d)
    ok = np.isfinite(bound)
    assert ok.mean() > 0.8
    assert np.all(bound[ok] <= f1[ok] * (1 + 1e-12))
    assert np.all(f1[ok] - bound[ok] <= 1e-6 * np.abs(f1[ok]))


def test_zero_and_boundary_conditions_follow_their_proof():
    plain = _space("4R^RR", None, n=5)
    loaded = _space("4R^RR", LOAD, n=5)
    soft = _space("4R^RR", None, n=5, springs=softening_spring())
    for q in ("kdir", "lambda-min", "lambda-max"):
        assert D._minimum_at_zero(plain, q, "min") and D._maximum_on_boundary(plain, q, "max")
        assert not D._minimum_at_zero(plain, q, "max") and not D._maximum_on_boundary(plain, q, "min")
        for ss in (loaded, soft):
            assert not D._minimum_at_zero(ss, q, "min") and not D._maximum_on_boundary(ss, q, "max")
    assert not D._minimum_at_zero(plain, "anisotropy", "min")
    assert not D._maximum_on_boundary(plain, "anisotropy", "max")


def test_zero_minimum_and_boundary_maximum_against_a_dense_grid():
    """Without a load the minimum of every Loewner-monotone quantity is its value at z = 0, and no point of a
    dense grid beats the maximum found on the faces alone."""
    mech = vsmlab.design("4R^RR")
    ws = workspace(mech, (1, 1, 1, 1), 41)
    idx = np.random.default_rng(2).choice(ws.n_points, size=12, replace=False)
    cfg = vsmlab.configure(mech, ws.points[idx], (1, 1, 1, 1))
    ss = spring_space(cfg.subset(cfg.valid))
    from vsmlab.analysis.certified._spring_space import grid_points
    gp, gz = grid_points(ss, 41)
    K = spring_state(ss, gp, gz, energy=False, derivatives=False).K
    K0 = spring_state(ss, np.arange(ss.n_poses), np.zeros((ss.n_poses, 2)), energy=False, derivatives=False).K
    for q in ("lambda-min", "lambda-max"):
        rng = vsmlab.analysis.directional_range(cfg.subset(cfg.valid), q)
        v = D.quantity_values(K, q)
        np.testing.assert_array_equal(rng.minimum.value, D.quantity_values(K0, q))
        assert np.all(v >= rng.minimum.value[gp] * (1 - 1e-12))
        assert np.all(v <= rng.maximum.bound[gp] * (1 + 1e-12))
        assert np.all(rng.certified)


def test_anisotropy_polish_from_several_seeds_reaches_isotropy():
    ss = _space("4R^RR", None, n=40, seed=0)
    N = ss.n_poses
    faces0 = D._faces(ss, 0)
    gp, gz, vals, _ = D._seeds(ss, faces0, "anisotropy", None)
    best, index = D._best(gp, -vals, N)
    bz = gz[index]
    one, _ = D._polish_isotropy(ss, "anisotropy", -1.0, best, bz, np.arange(N))
    score = np.where(np.isnan(vals), -np.inf, -vals)
    order = np.lexsort((-score, gp))
    rank = np.arange(gp.size) - np.searchsorted(gp[order], gp[order])
    pick = order[(rank >= 1) & (rank < D._POLISH_STARTS)]
    many, _ = D._polish_isotropy(ss, "anisotropy", -1.0, best, bz, np.arange(N), starts=(gp[pick], gz[pick],
                                                                                           score[pick]))
    assert np.all(many >= one)
    isotropic = -many <= 1 + 1e-9
    assert isotropic.sum() > (-one <= 1 + 1e-9).sum(), "more starts find more isotropic points"


@pytest.mark.parametrize("did,load", [("4R^RR", None), ("2R^R^R", LOAD), ("3R^RR", None)])
def test_poses_excluded_from_isotropy_reach_none(did, load):
    """The zonotope test is sufficient: at random feasible points of an excluded pose ``w = ((K11 - K22) / 2,
    K12)`` stays away from 0, by at least the least distance of the pose's zonotope from 0 (computed here by
    brute force over 3,600 directions); the poses whose certified minimum of the anisotropy is 1 are never
    excluded; and the test excludes some poses but not all, so that both sides are tested."""
    from vsmlab.analysis.certified._spring_space import grid_points
    ss = _space(did, load, n=80, seed=2)
    out = D.isotropy_excluded(ss)
    assert 0 < out.sum() < ss.n_poses, f"{did}: {out.sum()} of {ss.n_poses} excluded"
    gp, gz = grid_points(ss, 41 if ss.m == 1 else 21, vertices=True)
    K = spring_state(ss, gp, gz, energy=False, derivatives=False).K
    w = np.hypot(0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1])
    # the zonotope's distance from 0, min |c + sum_s x_s wh_s| over |x_s| <= r_s, a bounded least-squares problem
    from scipy.optimize import lsq_linear
    bounds = [t.bounds(np.array([-c]), np.array([c]))[:2] for t, c in zip(ss.tables, ss.caps)]
    lo = np.array([max(float(b[0][0]), 0.0) for b in bounds])
    hi = np.array([float(b[1][0]) for b in bounds])
    a0, a1 = ss.A[..., 0], ss.A[..., 1]
    wh = np.stack([0.5 * (a0 * a0 - a1 * a1), a0 * a1], axis=-1)  # (N, S, 2)
    gap = np.zeros(ss.n_poses)
    for i in np.flatnonzero(out):
        G = wh[i].T  # (2, S)
        fit = lsq_linear(G, -G @ (0.5 * (lo + hi)), bounds=(-0.5 * (hi - lo), 0.5 * (hi - lo)), method="bvls")
        gap[i] = np.linalg.norm(G @ (0.5 * (lo + hi)) + G @ fit.x)
    assert np.all(gap[out] > 0), "an excluded pose whose zonotope holds 0"
    assert np.all(w[out[gp]] >= gap[gp[out[gp]]] * (1 - 1e-9)), "a point of an excluded pose nearer isotropy"
    cfg_rng = D.directional_range(_config(did, n=80, seed=2), "anisotropy", load=load)
    assert cfg_rng.feasible.sum() == ss.n_poses
    isotropic = cfg_rng.minimum.value[_config(did, n=80, seed=2).valid] <= 1 + 1e-6
    assert not np.any(isotropic & out), "a pose with an isotropic K_x was excluded"
    if did != "3R^RR":
        assert isotropic.any(), f"{did}: no isotropic pose, that side untested"
    geometric = spring_space(_config(did, n=80, seed=2).subset(slice(0, 5)), load=LOAD, geometric=True)
    assert not D.isotropy_excluded(geometric).any(), "with the geometric term nothing is excluded"


def test_mirror_symmetry_holds_and_halving_the_faces_keeps_the_ranges(monkeypatch):
    """Without a load K(-z) = K(z) (to round-off) at random feasible points, only then is the space called
    mirror-symmetric, and the ranges with half the faces equal those with all of them within their certificates."""
    plain = _space("4R^RR", None, n=20)
    assert D._mirror_symmetric(plain)
    assert not D._mirror_symmetric(_space("4R^RR", LOAD, n=5))
    from vsmlab.analysis.certified._spring_space import grid_points
    gp, gz = grid_points(plain, 7, vertices=False)
    K1 = spring_state(plain, gp, gz, energy=False, derivatives=False).K
    K2 = spring_state(plain, gp, -gz, energy=False, derivatives=False).K
    np.testing.assert_allclose(K1, K2, rtol=1e-12, atol=0)
    assert D._faces(plain, 1, mirror=True).owner.size * 2 == D._faces(plain, 1).owner.size
    mech = vsmlab.design("2R^R^R")
    ws = workspace(mech, (1, 1), 41)
    idx = np.random.default_rng(4).choice(ws.n_points, size=25, replace=False)
    cfg = vsmlab.configure(mech, ws.points[idx], (1, 1))
    for q in ("lambda-min", "anisotropy"):
        half = vsmlab.analysis.directional_range(cfg, q)
        monkeypatch.setattr(D, "_mirror_symmetric", lambda ss: False)
        full = vsmlab.analysis.directional_range(cfg, q)
        monkeypatch.undo()
        assert np.all(half.certified) and np.all(full.certified)
        for a, b in ((half, full), (full, half)):
            assert np.all(a.minimum.bound <= b.minimum.value * (1 + 1e-12))
            assert np.all(a.maximum.bound >= b.maximum.value * (1 - 1e-12))


@pytest.mark.parametrize("did,load,geometric", [("4R^RR", None, False), ("4R^RR", LOAD, False),
                                                ("2R^R^R", LOAD, False), ("4R^RR", LOAD, True)])
def test_ratio_gradient_matches_finite_differences(did, load, geometric):
    """``_ratio_gradient`` (the gradient of ``t = |w| / mu`` that the Newton steps before the anisotropy's
    interior search read) against central differences of ``t`` itself, at random feasible points."""
    from vsmlab.analysis.certified._spring_space import grid_points
    cfg = _config(did, n=30, seed=4)
    ss = spring_space(cfg.subset(cfg.valid), load=load, geometric=geometric)
    gp, gz = grid_points(ss, 7, vertices=False)
    rng = np.random.default_rng(1)
    pick = rng.choice(gp.size, size=min(150, gp.size), replace=False)
    gp, gz = gp[pick], gz[pick]
    _, half = initial_box(ss)
    h = 1e-5 * half[gp]

    def t_of(z):
        K = spring_state(ss, gp, z, energy=False, derivatives=False).K
        return np.hypot(0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]) / (0.5 * (K[:, 0, 0] + K[:, 1, 1]))

    g = D._ratio_gradient(ss, gp, gz)
    fd = np.empty_like(g)
    inside = np.ones(gp.size, dtype=bool)
    for a in range(ss.m):
        e = np.zeros_like(gz)
        e[:, a] = h[:, a]
        inside &= ss.feasible(gp, gz + e, 0.0) & ss.feasible(gp, gz - e, 0.0)
        fd[:, a] = (t_of(gz + e) - t_of(gz - e)) / (2.0 * h[:, a])
    ok = inside & (t_of(gz) > 1e-3)  # away from isotropy, where t has a gradient
    assert ok.sum() > 50
    scale = np.abs(fd[ok]).max(axis=1, keepdims=True) + 1e-12
    assert np.all(np.abs(g[ok] - fd[ok]) <= 1e-5 * scale), np.abs(g[ok] - fd[ok]).max()


def _ws_space(did, cells, step):
    """Every ``step``-th point of the fitted workspace (``cells`` across) of the default map of ``did`` (geometry
    0.4, 0.4, 0.5), as a spring space without a load."""
    from vsmlab.analysis import workspace_fitted
    mech = vsmlab.design(did, r=0.4, l=0.4, e=0.5)
    ws = workspace_fitted(mech, (1,) * mech.n_legs, cells)
    cfg = ws.config.subset(np.arange(0, ws.n_points, step))
    return spring_space(cfg.subset(cfg.valid))


def _anisotropy_seeds(ss):
    """The anisotropy's seeds of every pose of ``ss`` as ``_extreme`` starts from them: ``gp``, ``gz``, their scores
    ``-r`` (``-inf`` for NaN), the vertex flags, and every pose's best score and its point."""
    gp, gz, vals, vertex = D._seeds(ss, D._faces(ss, 0), "anisotropy", None)
    score = np.where(np.isnan(vals), -np.inf, -vals)
    best, index = D._best(gp, score, ss.n_poses)
    return gp, gz, score, vertex, best, gz[np.maximum(index, 0)]


def test_midpoint_start_finds_isotropy_that_the_seeds_miss():
    """The isotropy polish's start inside the polygon (``_isotropy_midpoints``) reaches isotropic points that the
    four best seeds do not, and never makes an incumbent worse."""
    ss = _ws_space("4R^RR", 120, 7)
    gp, gz, score, vertex, best, bz = _anisotropy_seeds(ss)
    poses = np.flatnonzero(~D.isotropy_excluded(ss))
    order = np.lexsort((-score, gp))
    rank = np.arange(gp.size) - np.searchsorted(gp[order], gp[order])
    pick = order[(rank >= 1) & (rank < D._POLISH_STARTS)]
    seeds = (gp[pick], gz[pick], score[pick])
    four, _ = D._polish_isotropy(ss, "anisotropy", -1.0, best, bz, poses, starts=seeds)
    mid = D._isotropy_midpoints(ss, gp, gz, score, vertex, poses[-best[poses] > 1 + 1e-6])
    assert np.all(ss.feasible(mid[0], mid[1], 1e-12)), "a start outside the polygon"
    both, _ = D._polish_isotropy(ss, "anisotropy", -1.0, best, bz, poses,
                                 starts=tuple(np.concatenate([a, b]) for a, b in zip(seeds, mid)))
    assert np.all(both >= four)
    gained = (-both <= 1 + 1e-9) & ~(-four <= 1 + 1e-9)
    assert gained.sum() >= 3, f"the midpoint start reached {gained.sum()} more isotropic points"


def test_ratio_newton_reaches_local_minima_and_skips_blocked_boundary_points():
    """The Newton steps on ``t`` before the anisotropy's interior search (``_ratio_newton``), from the polished
    incumbents as ``_extreme`` has them: no incumbent gets worse; where the steps moved one to an interior point
    its anisotropy is, for most poses, that of an independent local search from the same start (Nelder-Mead on
    the exact values) to 1e-6, and the gradient of ``t`` fell by orders of magnitude; an incumbent on the
    boundary from which ``t`` decreases only outwards is left as it was."""
    from scipy.optimize import minimize
    ss = _ws_space("4R^RR", 120, 7)
    N = ss.n_poses
    best, bz = _anisotropy_seeds(ss)[4:]
    best, bz = D._polish_isotropy(ss, "anisotropy", -1.0, best, bz, np.flatnonzero(~D.isotropy_excluded(ss)))
    new, nz = D._ratio_newton(ss, best, bz, 1e-6)
    assert np.all(new >= best)
    moved = np.any(nz != bz, axis=1)
    t = ss.torques(np.arange(N), nz)
    interior = np.all(np.abs(t) < ss.caps * (1 - 1e-6), axis=1)
    sel = np.flatnonzero(moved & interior)
    assert sel.size >= 20
    g0 = np.linalg.norm(D._ratio_gradient(ss, sel, bz[sel]), axis=1)
    g1 = np.linalg.norm(D._ratio_gradient(ss, sel, nz[sel]), axis=1)
    assert np.median(g1 / g0) < 1e-3, np.median(g1 / g0)

    def r_of(p, z):
        if not ss.feasible(np.array([p]), z[None], 0.0)[0]:
            return np.inf
        return D.quantity_values(spring_state(ss, np.array([p]), z[None], energy=False, derivatives=False).K,
                                 "anisotropy")[0]

    rng = np.random.default_rng(0)
    check = rng.choice(sel, size=min(40, sel.size), replace=False)
    _, half = initial_box(ss)
    agree = compared = 0
    for p in check:
        fit = minimize(lambda z: r_of(p, z), bz[p], method="Nelder-Mead",
                       options=dict(xatol=1e-10 * half[p].max(), fatol=1e-14, maxiter=4000,
                                    initial_simplex=bz[p] + np.array([[0, 0], [1e-3, 0], [0, 1e-3]]) * half[p]))
        tf = ss.torques(np.array([p]), fit.x[None])[0]
        if not np.all(np.abs(tf) < ss.caps * (1 - 1e-6)):
            continue  # Nelder-Mead slid to the boundary: the edges' search, not these steps, finds that minimum
        compared += 1
        agree += -new[p] <= fit.fun * (1 + 1e-6)
    assert compared >= 10
    assert agree >= 0.8 * compared, f"{agree} of {compared} Newton minima as low as Nelder-Mead's"
    # an incumbent at a vertex or an edge whose descent points out of the polygon: unchanged
    t0 = ss.torques(np.arange(N), bz)
    descent = -D._ratio_gradient(ss, np.arange(N), bz)
    dt = np.einsum("rsm,rm->rs", ss.basis, descent)
    blocked = np.any((np.abs(t0) >= ss.caps * (1 - 1e-9)) & (t0 * dt > 0), axis=1) & (-best > 1 + 1e-6)
    assert blocked.any()
    assert np.array_equal(nz[blocked], bz[blocked]) and np.array_equal(new[blocked], best[blocked])

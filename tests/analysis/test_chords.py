"""The chord search of the control quantities over segments (SPEC section 11, "Chords on segments", issue 23).

- the closed forms it reads (the concave chord's maximum, a rate's range from its ends and a curvature bound)
  against brute force;
- an interval's bound holds the truth: at random points of random intervals of random segments (edges of 2-D
  control spaces with and without a load, a 1-D space under a load) no exact value lies beyond it;
- the ranges with the chords and with the boxes agree: every value of each within the other's bound, both
  certified, on designs, loads and quantities;
- it applies exactly where its premise holds (segments, no geometric term, closed-form laws without a kink at 0).
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import vsmlab
from vsmlab.analysis.certified import _chord_kernels as CK
from vsmlab.analysis.certified import _directional as D
from vsmlab.analysis.certified._kernels import pack_tables
from vsmlab.analysis.certified._spring_space import spring_space, spring_state

from .test_certified import softening_spring
from .test_directional_convexity import _config

LOAD = (0.0, -5.0)
QUANTITIES = ("kdir", "lambda-max", "lambda-min", "anisotropy")


def test_concave_chord_maximum_is_the_brute_force_one():
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, 20001)
    for _ in range(300):
        w1, w2 = rng.normal(size=2) * rng.uniform(0, 3), rng.normal(size=2) * rng.uniform(0, 3)
        if rng.uniform() < 0.2:
            w2 = -w1 * rng.uniform(0.5, 2)  # a chord through (near) w = 0
        mu1, mu2 = rng.uniform(-2, 5, 2)
        def g(x):
            return (1 - x) * mu1 + x * mu2 - np.hypot((1 - x) * w1[0] + x * w2[0], (1 - x) * w1[1] + x * w2[1])
        # g is concave (unimodal, a kink where the chord meets w = 0): the grid's best, refined by Brent's method
        i = int(np.argmax(g(s)))
        fine = minimize_scalar(lambda x: -g(x), bounds=(s[max(i - 1, 0)], s[min(i + 1, s.size - 1)]),
                               method="bounded", options={"xatol": 1e-14})
        dw = w2 - w1
        s0 = np.clip(-(w1 @ dw) / (dw @ dw), 0.0, 1.0)  # where the chord passes nearest to w = 0 (a kink there)
        top = max(g(s).max(), -fine.fun, g(s0))
        got = CK._chord_concave_max(w1[0], w1[1], mu1, w2[0], w2[1], mu2)
        assert got >= top - 1e-12 * (1 + abs(top))
        assert got <= top + 1e-9 * (1 + abs(top))


def test_rate_range_holds_every_function_with_that_curvature():
    rng = np.random.default_rng(1)
    for _ in range(500):
        D_ = rng.uniform(0.1, 2.0)
        M = rng.uniform(0, 3)
        A, B = rng.normal(size=2) * 2
        lo, hi = CK._rate_range(A, B, M, D_)
        # the extreme rates of g' with g'(0) = A, g'(D) = B, |g''| <= M: the two envelopes' crossing
        v = np.linspace(0, D_, 2001)
        low = np.maximum(A - M * v, B - M * (D_ - v))
        high = np.minimum(A + M * v, B + M * (D_ - v))
        if np.abs(A - B) <= M * D_:
            np.testing.assert_allclose(lo, low.min(), atol=1e-3 * (1 + M))
            np.testing.assert_allclose(hi, high.max(), atol=1e-3 * (1 + M))
        else:  # no such g (the ends' rates carry table errors): the conservative range
            assert (lo, hi) == (min(A, B), max(A, B))
        assert lo <= min(A, B) + 1e-12 and hi >= max(A, B) - 1e-12


def _segments(did, load, k, n=30, seed=6):
    """The k-faces of a sample's spring space (segments: k = 1), with the chord kernel's arrays."""
    ss = spring_space(_config(did, n=n, seed=seed).subset(slice(None)), load=load)
    ss = ss.subset(np.all(np.isfinite(ss.offset), axis=1))
    mirror = D._mirror_symmetric(ss)
    f = D._faces(ss, k, mirror=mirror and 0 < k < ss.m)
    sp = f.space
    a0, a1 = sp.A[..., 0], sp.A[..., 1]
    WE = np.ascontiguousarray(np.stack([0.5 * (a0 * a0 - a1 * a1), a0 * a1, 0.5 * (a0 * a0 + a1 * a1)], axis=-1))
    return ss, f, WE


def _feasible_range(sp, face):
    """The feasible coordinates ``[lo, hi]`` of segment ``face`` (``lo > hi``: none)."""
    b, c = sp.basis[face, :, 0], sp.offset[face]
    with np.errstate(divide="ignore", invalid="ignore"):
        x, y = (-sp.caps - c) / b, (sp.caps - c) / b
    free = np.abs(b) > 1e-14
    if np.any(~free & (np.abs(c) > sp.caps * (1 + 1e-12))):
        return 1.0, 0.0
    return np.max(np.minimum(x, y)[free]), np.min(np.maximum(x, y)[free])


@pytest.mark.parametrize("did,load,k", [("4R^RR", None, 1), ("2R^R^R", LOAD, 1), ("3R^RR", LOAD, 1)])
@pytest.mark.parametrize("quantity", QUANTITIES)
def test_interval_bounds_hold_the_truth(did, load, k, quantity):
    ss, f, WE = _segments(did, load, k)
    sp = f.space
    pk = pack_tables(sp.tables).arrays
    rng = np.random.default_rng(7)
    d = np.array([np.cos(0.4), np.sin(0.4)])
    cw = np.ascontiguousarray((sp.A[..., 0] * d[0] + sp.A[..., 1] * d[1]) ** 2)
    basis = np.ascontiguousarray(sp.basis[..., 0])
    offset = np.ascontiguousarray(sp.offset)
    code = CK.QUANTITY_CODES[quantity]
    checked = 0
    for face in np.flatnonzero(f.valid):
        lo, hi = _feasible_range(sp, face)
        if not lo < hi:
            continue
        for _ in range(4):
            L = (hi - lo) * rng.choice([1.0, 0.1, 1e-2, 1e-4])
            v1 = lo + rng.uniform() * (hi - lo - L)
            v2 = v1 + L
            q1, q2 = np.empty(CK.Q_SIZE), np.empty(CK.Q_SIZE)
            CK._point(face, v1, offset, basis, WE, cw, code, pk, q1)
            CK._point(face, v2, offset, basis, WE, cw, code, pk, q2)
            up = CK._interval_bound(face, v1, v2, q1, q2, offset, basis, WE, cw, code, 1.0, pk)[0]
            down = CK._interval_bound(face, v1, v2, q1, q2, offset, basis, WE, cw, code, -1.0, pk)[0]
            v = np.linspace(v1, v2, 201)
            z = f.z0[face] + f.T[face, :, 0] * v[:, None]
            K = spring_state(ss, np.full(v.size, f.owner[face]), z, energy=False, derivatives=False).K
            vals = D.quantity_values(K, quantity, np.tile(d, (v.size, 1)) if quantity == "kdir" else None)
            scale = np.max(np.abs(vals))
            assert np.all(np.isfinite(vals))
            assert np.all(vals <= up + 1e-12 * scale), f"{did} {quantity}: a value above the bound"
            assert np.all(vals >= down - 1e-12 * scale), f"{did} {quantity}: a value below the bound"
            # and the bounds are tight on short intervals: within 1e-6 of the truth at 1/1000 of the segment
            if L <= 1e-3 * (hi - lo):
                assert up - vals.max() <= 1e-6 * scale and vals.min() - down <= 1e-6 * scale
            checked += 1
    assert checked >= 40, f"{did}: only {checked} intervals checked"


@pytest.mark.parametrize("did,load", [("4R^RR", None), ("2R^R^R", None), ("2R^R^R", LOAD), ("3R^RR", LOAD),
                                      ("R^R^R+R^RR", LOAD)])
@pytest.mark.parametrize("quantity", QUANTITIES)
def test_ranges_by_chords_and_by_boxes_agree(monkeypatch, did, load, quantity):
    cfg = _config(did, n=50, seed=8)
    kw = dict(direction=25.0 if quantity == "kdir" else None, load=load)
    chords = D.directional_range(cfg, quantity, **kw)
    monkeypatch.setattr(D, "_CHORDS", False)
    boxes = D.directional_range(cfg, quantity, **kw)
    assert chords.certified.all() and boxes.certified.all()
    np.testing.assert_array_equal(chords.feasible, boxes.feasible)
    ok = chords.feasible
    for a, b in ((chords, boxes), (boxes, chords)):
        s = np.abs(b.maximum.bound[ok])
        assert np.all(a.maximum.value[ok] <= b.maximum.bound[ok] + 1e-12 * s)
        assert np.all(a.minimum.value[ok] >= b.minimum.bound[ok] - 1e-12 * np.abs(b.minimum.bound[ok]))
    np.testing.assert_allclose(chords.maximum.value[ok], boxes.maximum.value[ok], rtol=2e-6)
    np.testing.assert_allclose(chords.minimum.value[ok], boxes.minimum.value[ok], rtol=2e-6)


def test_chords_apply_only_where_their_premise_holds():
    ss = spring_space(_config("4R^RR", n=5, seed=4), load=None)
    edges = D._faces(ss, 1, mirror=True)
    assert all(D._chord_applies(edges, q) for q in QUANTITIES)
    assert not D._chord_applies(D._faces(ss, 2), "kdir"), "the interior of a 2-D space is no segment"
    geo = spring_space(_config("4R^RR", n=5, seed=4), load=LOAD, geometric=True)
    assert not D._chord_applies(D._faces(geo, 1), "kdir"), "the geometric term is affine in z: not in F's chord"
    # a measured law's PCHIP stiffness has kinks at its knots: no curvature enclosure, no chords
    from .test_measured_minorant import _config as measured_config
    _, mcfg = measured_config("4R^RR", 4, 5, 0)
    measured = spring_space(mcfg, load=None)
    assert not D._chord_applies(D._faces(measured, 1), "kdir")
    # a callable law (tabulated, no curvature enclosure either) keeps the boxes too
    x = _config("4R^RR", n=5, seed=4).x
    soft = spring_space(vsmlab.configure(vsmlab.design("4R^RR", spring=softening_spring()), x, (1, 1, 1, 1)), load=None)
    assert D._chord_applies(D._faces(soft, 1), "kdir") == all(t.smooth and t.slopes[0] == 0.0 for t in soft.tables)


def test_a_pose_whose_chords_run_out_of_budget_is_searched_by_the_boxes(monkeypatch):
    """With a budget of 2 live intervals every pose's chords run out (a quantity nearly flat along its segments
    does at 512: make verify's 2 of 680,000 poses): those poses are searched again by the boxes, from the chords'
    incumbents, and come out certified and within the boxes' bounds; the same alone and in a batch."""
    cfg = _config("4R^RR", n=30, seed=9)
    boxes_only = {}
    monkeypatch.setattr(D, "_CHORDS", False)
    for q in QUANTITIES:
        boxes_only[q] = D.directional_range(cfg, q, direction=10.0 if q == "kdir" else None)
    monkeypatch.setattr(D, "_CHORDS", True)
    monkeypatch.setattr(D, "_CHORD_LIVE_PER_POSE", 2)
    calls = []
    face_search = D._face_search

    def counted(f, n, *args, **kwargs):
        calls.append(n)
        return face_search(f, n, *args, **kwargs)

    monkeypatch.setattr(D, "_face_search", counted)
    for q in QUANTITIES:
        calls.clear()
        kw = dict(direction=10.0 if q == "kdir" else None)
        res = D.directional_range(cfg, q, **kw)
        assert calls, f"{q}: no pose went back to the boxes"
        assert res.certified.all()
        ref = boxes_only[q]
        ok = res.feasible
        assert np.all(res.maximum.value[ok] <= ref.maximum.bound[ok] * (1 + 1e-12))
        assert np.all(ref.maximum.value[ok] <= res.maximum.bound[ok] * (1 + 1e-12))
        assert np.all(res.minimum.value[ok] >= ref.minimum.bound[ok] * (1 - 1e-12))
        one = D.directional_range(cfg.subset(np.array([7])), q, **kw)
        np.testing.assert_array_equal(one.maximum.bound, res.maximum.bound[7:8])
        np.testing.assert_array_equal(one.minimum.value, res.minimum.value[7:8])


def _exact_ratio_parts(ss, f, face, v):
    """``|w|`` and ``mu`` of the exact ``K_x`` at points ``v`` of segment ``face``."""
    z = f.z0[face] + f.T[face, :, 0] * np.asarray(v)[:, None]
    K = spring_state(ss, np.full(len(v), f.owner[face]), z, energy=False, derivatives=False).K
    return np.hypot(0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]), 0.5 * (K[:, 0, 0] + K[:, 1, 1])


def _anisotropy_segments(did, load, n):
    """:func:`_segments` (``k = 1``) with the kernel's arrays: ``ss, f, WE, sp, pk, basis, offset``."""
    ss, f, WE = _segments(did, load, 1, n=n)
    sp = f.space
    return (ss, f, WE, sp, pack_tables(sp.tables).arrays, np.ascontiguousarray(sp.basis[..., 0]),
            np.ascontiguousarray(sp.offset))


def _random_intervals(f, sp, rng, per_face=4, lengths=(0.3, 0.05, 1e-2, 1e-3)):
    """Random intervals ``(face, v1, v2)`` inside the feasible part of every valid segment of ``f``."""
    for face in np.flatnonzero(f.valid):
        lo, hi = _feasible_range(sp, face)
        if not lo < hi:
            continue
        for _ in range(per_face):
            L = (hi - lo) * rng.choice(lengths)
            v1 = lo + rng.uniform() * (hi - lo - L)
            yield face, v1, v1 + L


@pytest.mark.parametrize("did,load", [("4R^RR", None), ("2R^R^R", LOAD), ("3R^RR", LOAD), ("3R^RR", None)])
def test_ratio_curvature_encloses_the_second_derivative(did, load):
    """:func:`_chord_kernels._ratio_curvature` encloses ``g''`` of ``g = |w| - t_0 mu`` over its interval for every
    ``t_0`` of its range: against central differences of the exact ``g`` at points of random intervals."""
    ss, f, WE, sp, pk, basis, offset = _anisotropy_segments(did, load, 30)
    cw, code = np.zeros((1, 1)), CK.C_ANISOTROPY
    rng = np.random.default_rng(11)
    checked = 0
    for face, v1, v2 in _random_intervals(f, sp, rng):
        q1, q2 = np.empty(CK.Q_SIZE), np.empty(CK.Q_SIZE)
        CK._point(face, v1, offset, basis, WE, cw, code, pk, q1)
        CK._point(face, v2, offset, basis, WE, cw, code, pk, q2)
        t1, t2 = np.hypot(q1[0], q1[1]) / q1[2], np.hypot(q2[0], q2[1]) / q2[2]
        t_lo, t_hi = sorted((t1, t2))
        t_lo *= 0.9
        M = CK._interval_bound(face, v1, v2, q1, q2, offset, basis, WE, cw, code, 1.0, pk)[1]
        lo, hi = CK._ratio_curvature(face, v1, v2, q1, q2, offset, basis, WE, pk, t_lo, t_hi, M)
        if not np.isfinite(lo):
            continue
        h = 1e-3 * (v2 - v1)
        v = np.linspace(v1 + h, v2 - h, 41)
        pts = np.concatenate([v - h, v, v + h])
        n, mu = _exact_ratio_parts(ss, f, face, pts)
        for t0 in (t_lo, 0.5 * (t_lo + t_hi), t_hi):
            g = (n - t0 * mu).reshape(3, -1)
            d2 = (g[0] - 2 * g[1] + g[2]) / h ** 2
            # the differences' own error: round-off of g over h^2, and the third derivative's h^2 term
            err = 1e-12 * np.max(np.abs(mu)) / h ** 2 + 1e-6 * (np.max(np.abs(d2)) + abs(lo) + abs(hi))
            assert np.all(d2 >= lo - err), f"{did}: g'' below its enclosure"
            assert np.all(d2 <= hi + err), f"{did}: g'' above its enclosure"
        checked += 1
    assert checked >= 30, f"{did}: only {checked} intervals had an enclosure"


@pytest.mark.parametrize("did,load", [("4R^RR", None), ("2R^R^R", None), ("2R^R^R", LOAD), ("3R^RR", LOAD),
                                      ("3R^RR", None)])
def test_closure_bounds_hold_the_truth(did, load):
    """Where :func:`_chord_kernels._closure_bound` closes an interval (about a smooth extreme, or at ``v = 0`` of a
    mirror-symmetric space), no exact anisotropy on a fine grid of it lies beyond its bound, its point lies in the
    interval and its value is the exact anisotropy there, and the bound is that value to 1e-7 (relative)."""
    ss, f, WE, sp, pk, basis, offset = _anisotropy_segments(did, load, 60)
    cw, code = np.zeros((1, 1)), CK.C_ANISOTROPY
    rng = np.random.default_rng(12)
    closed = {1.0: 0, -1.0: 0}
    for face, v1, v2 in _random_intervals(f, sp, rng, per_face=8, lengths=(0.5, 0.2, 0.05, 1e-2)):
        # intervals about the segment's extremes: shrink the random one about the grid's best point
        v = np.linspace(v1, v2, 401)
        n, mu = _exact_ratio_parts(ss, f, face, v)
        r = (1 + n / mu) / (1 - n / mu)
        for sign in (1.0, -1.0):
            k = int(np.argmax(sign * r))
            a, b = v[max(k - rng.integers(1, 60), 0)], v[min(k + rng.integers(1, 60), v.size - 1)]
            if D._mirror_symmetric(ss) and rng.uniform() < 0.3 and v1 <= 0.0 < b:
                a = 0.0  # an interval that starts at v = 0
            q1, q2 = np.empty(CK.Q_SIZE), np.empty(CK.Q_SIZE)
            CK._point(face, a, offset, basis, WE, cw, code, pk, q1)
            CK._point(face, b, offset, basis, WE, cw, code, pk, q2)
            o, M = CK._interval_bound(face, a, b, q1, q2, offset, basis, WE, cw, code, sign, pk)
            o *= sign
            qm, qs = np.empty(CK.Q_SIZE), np.empty(CK.Q_SIZE)
            cb, cv, cr = CK._closure_bound(face, a, b, q1, q2, o, M, offset, basis, WE, cw, pk, sign,
                                           bool(rng.uniform() < 0.5), qm, qs)
            if not np.isfinite(cr):
                continue
            assert a <= cv <= b
            grid = np.linspace(a, b, 2001)
            n2, mu2 = _exact_ratio_parts(ss, f, face, np.concatenate([grid, [cv]]))
            r2 = (1 + n2 / mu2) / (1 - n2 / mu2)
            np.testing.assert_allclose(cr, r2[-1], rtol=1e-9)
            assert np.all(sign * r2 <= sign * cb + 1e-12 * np.abs(cb)), f"{did}: a value beyond the closure's bound"
            # the bound is the extreme's value up to the tables' errors
            assert abs(cb - cr) <= 1e-7 * abs(cr)
            closed[sign] += 1
    assert closed[1.0] >= 10 and closed[-1.0] >= 10, f"{did}: closures {closed}"


@pytest.mark.parametrize("load", [None, LOAD])
def test_a_segment_the_chords_search_takes_no_seed_grid(load):
    """A 1-D control space whose segment the chords search is seeded by its ends alone (the chord search evaluates
    its ends and midpoints itself); without the chords, the grid comes back; the ranges stay certified."""
    ss = spring_space(_config("3R^RR", n=20, seed=5), load=load)
    faces = [D._faces(ss, k) for k in range(2)]
    assert D._chord_applies(faces[1], "anisotropy")
    gp, gz, vals, vertex = D._seeds(ss, faces[0], "anisotropy", None, faces[1])
    assert gp.size and vertex.all(), "only the segments' ends"
    gp2, _, _, vertex2 = D._seeds(ss, faces[0], "anisotropy", None)
    assert (~vertex2).sum() > 0, "the grid where no segment is given"
    res = D.directional_range(_config("3R^RR", n=20, seed=5), "anisotropy", load=load)
    assert res.certified.all()


def test_the_centre_of_3RRR_is_certified_for_the_anisotropy():
    """At the centre of the symmetric 3R^RR every preload keeps the three torques equal, so ``K_x`` is isotropic all
    along the 1-D space (``w = 0``): the chords' sag of ``w``, from ``|w''| <= |sum_s mid_s b_s^2 wh_s| + sum_s rad_s
    b_s^2 mh_s`` (the middles cancel), certifies the anisotropy's range [1, 1] there, and next to it."""
    mech = vsmlab.design("3R^RR")
    cfg = vsmlab.configure(mech, np.array([[0.0, 0.0], [1e-9, 0.0], [0.01, 0.0]]), (1, 1, 1))
    res = D.directional_range(cfg, "anisotropy")
    assert res.certified.all()
    np.testing.assert_allclose(res.minimum.value[0], 1.0, atol=1e-12)
    np.testing.assert_allclose(res.maximum.value[0], 1.0, atol=1e-12)
    assert 1.0 <= res.maximum.bound[0] <= 1.0 + 1e-6

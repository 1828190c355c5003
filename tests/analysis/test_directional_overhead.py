"""The cheaper pieces of directional_range around the compiled box bounds (issue 23) against their plain forms.

- the polygon's vertices by Cramer's rule (:func:`_line_intersections`) against the batched QR of :func:`_faces`
  (the same faces valid, the same points to round-off);
- :func:`_polish_isotropy`, which steps only the rows whose last step was taken, against the plain loop that
  steps every row every time (bit for bit: a row's step depends on its own z alone).
"""

import itertools

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import workspace
from vsmlab.analysis.certified import _directional as D
from vsmlab.analysis.certified._spring_space import feasibility_step, spring_space, spring_state


def _space(did, load, n=80, seed=3, springs=None):
    """The spring space at a seeded sample of ``n`` workspace poses (N = 41) of the solution all 1s (with
    ``springs`` in every actuated joint, if given)."""
    mech = vsmlab.design(did)
    if springs is not None:
        mech = mech.replace_springs(springs)
    sol = (1,) * mech.n_legs
    ws = workspace(mech, sol, 41)
    idx = np.sort(np.random.default_rng(seed).choice(ws.n_points, size=min(n, ws.n_points), replace=False))
    cfg = vsmlab.configure(mech, ws.points[idx], sol)
    return spring_space(cfg.subset(cfg.valid), load=load)


def _qr_faces(ss, k=0, mirror=False):
    """The k-faces as the general QR path of ``_faces`` computes them: z0, T and valid, shape (N * C, 2),
    (N * C, 2, k), (N * C,)."""
    N, S, m = ss.basis.shape
    r = m - k
    combos = [(I, sg) for I in itertools.combinations(range(S), r) for sg in itertools.product((1.0, -1.0), repeat=r)
              if not (mirror and sg[0] < 0)]
    idx = np.array([c[0] for c in combos])
    sgn = np.array([c[1] for c in combos])
    flat = ss.basis[:, idx, :].reshape(-1, r, m)
    b = (sgn[None] * ss.caps[idx][None] - ss.offset[:, idx]).reshape(-1, r)
    ok = np.all(np.isfinite(flat), axis=(1, 2)) & np.all(np.isfinite(b), axis=1)
    Q, R = np.linalg.qr(np.swapaxes(flat[ok], 1, 2), mode="complete")
    diag = np.abs(np.diagonal(R[:, :r, :r], axis1=1, axis2=2))
    ind = np.min(diag, axis=1) > 1e-9 * np.maximum(np.max(diag, axis=1), 1e-300)
    Rt = np.swapaxes(np.where(ind[:, None, None], R[:, :r, :r], np.eye(r)), 1, 2)
    y = np.linalg.solve(Rt, b[ok][..., None])[..., 0]
    z = np.zeros((flat.shape[0], m))
    z[ok] = np.einsum("fmi,fi->fm", Q[:, :, :r], y)
    T = np.zeros((flat.shape[0], m, k))
    T[ok] = Q[:, :, r:]
    valid = ok.copy()
    valid[ok] = ind
    return z, T, valid


def _qr_vertices(ss):
    """The 0-faces as the general QR path of ``_faces`` computes them: z0 and valid, shape (N * C, 2), (N * C,)."""
    z, _, valid = _qr_faces(ss, 0)
    return z, valid


@pytest.mark.parametrize("did", ["4R^RR", "2R^R^R"])
@pytest.mark.parametrize("load", [None, (0.0, -5.0)])
def test_vertices_by_cramer_match_the_qr(did, load):
    ss = _space(did, load)
    assert ss.m == 2
    f = D._faces(ss, 0)
    z, valid = _qr_vertices(ss)
    np.testing.assert_array_equal(f.valid, valid)
    assert np.any(valid)
    np.testing.assert_allclose(f.z0[valid], z[valid], rtol=1e-10, atol=1e-10 * np.max(np.abs(z[valid])))
    # and the feasible ones are the polygon's vertices: each on two capacities
    on = valid & ss.feasible(f.owner, f.z0, 1e-9)
    t = ss.torques(f.owner[on], f.z0[on])
    tight = np.abs(np.abs(t) - ss.caps) <= 1e-9 * ss.caps
    assert np.all(tight.sum(axis=1) >= 2)


@pytest.mark.parametrize("did", ["4R^RR", "2R^R^R"])
@pytest.mark.parametrize("load", [None, (0.0, -5.0)])
def test_edges_in_closed_form_match_the_qr(did, load):
    """A polygon's edges (``_faces`` with k = 1, in closed form) are the general QR path's: the same choices
    valid, the same least-norm points and, where the row's first component is not 0, the same directions, sign
    included (the Householder reflection's); each direction is a unit vector along which the active torque stays
    at its capacity."""
    ss = _space(did, load)
    mirror = D._mirror_symmetric(ss)
    f = D._faces(ss, 1, mirror=mirror)
    z, T, valid = _qr_faces(ss, 1, mirror=mirror)
    np.testing.assert_array_equal(f.valid, valid)
    assert np.any(valid)
    scale = np.max(np.abs(z[valid]))
    np.testing.assert_allclose(f.z0[valid], z[valid], rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(f.T[valid], T[valid], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(f.T[valid, :, 0], axis=1), 1.0, rtol=1e-15)
    # the active spring of every edge keeps its capacity along it (the face space's row is 0, its offset the cap)
    sp = f.space
    assert np.all(np.isnan(sp.offset[~f.valid]))
    S = ss.basis.shape[1]
    active = (np.arange(f.valid.size) % (S if mirror else 2 * S)) // (1 if mirror else 2)  # the choices' order
    rows = np.flatnonzero(valid)
    for step in (0.0, 0.3, -1.7):
        t = ss.torques(f.owner[rows], f.z0[rows] + step * f.T[rows, :, 0])[np.arange(rows.size), active[rows]]
        np.testing.assert_allclose(np.abs(t), ss.caps[active[rows]], rtol=1e-12)


def test_line_intersections_parallel_and_nonfinite_rows_are_no_vertex():
    rows = np.array([[[1.0, 0.0], [0.0, 2.0]], [[1.0, 1.0], [2.0, 2.0]], [[np.nan, 0.0], [0.0, 1.0]]])
    rhs = np.array([[3.0, 4.0], [1.0, 1.0], [0.0, 0.0]])
    ok = np.array([True, True, False])
    z, ind = D._line_intersections(rows, rhs, ok)
    np.testing.assert_array_equal(ind, [True, False, False])
    np.testing.assert_array_equal(z[0], [3.0, 2.0])
    np.testing.assert_array_equal(z[1:], 0.0)


def _plain_polish(ss, quantity, sign, best, best_z, poses, steps=6):
    """The polish written plainly: every row stepped every time, two spring_state calls per step and fraction
    (the anisotropy tries the full step truncated by the ratio test, and its half, quarter and eighth, and keeps
    the first that does best)."""
    fractions = (1.0, 0.5, 0.25, 0.125) if quantity == "anisotropy" else (1.0,)
    poses = poses[np.isfinite(best[poses])]
    z = best_z[poses].copy()
    score = best[poses].copy()
    m = ss.m
    for _ in range(steps):
        st = spring_state(ss, poses, z, energy=False)
        K, dK = st.K, st.dK
        mu = 0.5 * (K[:, 0, 0] + K[:, 1, 1])
        F = np.stack([0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]], axis=-1) / mu[:, None]
        dmu = 0.5 * (dK[:, :, 0, 0] + dK[:, :, 1, 1])
        J = np.stack([0.5 * (dK[:, :, 0, 0] - dK[:, :, 1, 1]), dK[:, :, 0, 1]], axis=1) / mu[:, None, None]
        J = J - F[:, :, None] * (dmu / mu[:, None])[:, None, :]
        JtJ = np.einsum("rim,rin->rmn", J, J)
        damp = 1e-10 * np.trace(JtJ, axis1=1, axis2=2)[:, None, None] * np.eye(m)
        rhs = -np.einsum("rim,ri->rm", J, F)
        ok = np.all(np.isfinite(JtJ), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=1) & (mu > 0)
        step = np.zeros_like(z)
        step[ok] = np.linalg.solve(JtJ[ok] + damp[ok] + 1e-300 * np.eye(m), rhs[ok][..., None])[..., 0]
        alpha = feasibility_step(ss, poses, z, step)
        top = np.full(poses.size, -np.inf)
        top_z = z.copy()
        for frac in fractions:
            cand = z + (frac * alpha)[:, None] * step
            val = sign * D.quantity_values(spring_state(ss, poses, cand, energy=False).K, quantity)
            val = np.where(ok & ss.feasible(poses, cand, 1e-12) & ~np.isnan(val), val, -np.inf)
            gain = val > top
            top = np.where(gain, val, top)
            top_z[gain] = cand[gain]
        better = top > score
        z[better] = top_z[better]
        score = np.where(better, top, score)
    best, best_z = best.copy(), best_z.copy()
    best[poses], best_z[poses] = score, z
    return best, best_z


@pytest.mark.parametrize("quantity,sign", [("anisotropy", -1.0), ("lambda-max", -1.0), ("lambda-min", 1.0)])
@pytest.mark.parametrize("did", ["4R^RR", "2R^R^R"])
def test_polish_steps_only_moving_rows_bit_for_bit(quantity, sign, did):
    ss = _space(did, (0.0, -5.0))
    N = ss.n_poses
    # start from the first feasible grid point of every pose (a poor start: most rows move, some stop early)
    from vsmlab.analysis.certified._spring_space import grid_points
    gp, gz = grid_points(ss, 3, vertices=False)
    first = np.searchsorted(gp, np.arange(N))
    has = np.bincount(gp, minlength=N) > 0
    best_z = np.full((N, ss.m), np.nan)
    best_z[has] = gz[first[has]]
    best = np.full(N, -np.inf)
    best[has] = sign * D.quantity_values(spring_state(ss, np.flatnonzero(has), best_z[has], energy=False).K, quantity)
    poses = np.arange(N)
    b1, z1 = D._polish_isotropy(ss, quantity, sign, best, best_z, poses)
    b2, z2 = _plain_polish(ss, quantity, sign, best, best_z, poses)
    np.testing.assert_array_equal(b1, b2)
    np.testing.assert_array_equal(z1, z2)
    if quantity != "lambda-max":
        # the comparison is not vacuous: rows moved (towards isotropy lambda_max need not fall from these starts)
        assert np.any(b1[has] > best[has])


@pytest.mark.parametrize("did,load,geometric", [("4R^RR", None, False), ("2R^R^R", (0.0, -5.0), False),
                                                ("4R^RR", (0.0, -5.0), True)])
def test_spring_state_without_derivatives_has_the_same_K(did, load, geometric):
    mech = vsmlab.design(did)
    sol = (1,) * mech.n_legs
    ws = workspace(mech, sol, 41)
    cfg = vsmlab.configure(mech, ws.points[::3], sol)
    ss = spring_space(cfg.subset(cfg.valid), load=load, geometric=geometric)
    from vsmlab.analysis.certified._spring_space import grid_points
    gp, gz = grid_points(ss, 4)
    full = spring_state(ss, gp, gz, energy=False)
    bare = spring_state(ss, gp, gz, energy=False, derivatives=False)
    assert gp.size > 50
    np.testing.assert_array_equal(bare.K, full.K)
    np.testing.assert_array_equal(bare.kappa, full.kappa)
    np.testing.assert_array_equal(bare.torque, full.torque)
    assert bare.dK is None and bare.dkappa is None and bare.denergy is None
    assert full.dK.shape == (gp.size, ss.m, 2, 2)

"""Preload spaces (SPEC section 5): the self-equilibrated ``ker(A^T)`` ("consistent"), the paper's ``ker(J)``
("paper"), the minimum-norm particular torques, the net force, the load validation and ``null_space``."""

import functools
import warnings

import numpy as np
import pytest
import scipy.linalg

from vsmlab.analysis import (PRELOAD_SPACES, PreloadSpace, as_load, configure, constraint_jacobian, net_force,
                             null_space, particular_torque, preload_space, workspace)
from vsmlab.errors import InputError, OptionError
from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES, design

GEOMETRIES = ["A", "B"]


@functools.lru_cache(maxsize=None)
def poses(design_id, geometry, solution_index, n=40, seed=0):
    """``n`` random workspace poses (grid points of a coarse workspace, jittered inside their cell)."""
    r, l, e = PAPER_GEOMETRIES[geometry]
    m = design(design_id, r=r, l=l, e=e)
    sol = m.solutions()[solution_index]
    ws = workspace(m, sol, 31)
    rng = np.random.default_rng(seed)
    pick = rng.choice(ws.n_points, size=min(n, ws.n_points), replace=False)
    x = ws.points[pick]
    cfg = configure(m, x, sol)
    assert np.all(cfg.valid)
    return cfg


CASES = [(d, g, k) for d in DESIGN_IDS for g in GEOMETRIES for k in (0, 1)]
CASE_IDS = [f"{d}-{g}-sol{k}" for d, g, k in CASES]


def _orthonormal(basis, tol=1e-12):
    d = basis.shape[-1]
    gram = np.einsum("npi,npj->nij", basis, basis)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(d), gram.shape), rtol=0, atol=tol)


# -- the consistent space ----------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id, geometry, k", CASES, ids=CASE_IDS)
def test_consistent_space_is_ker_At(design_id, geometry, k):
    cfg = poses(design_id, geometry, k)
    p = cfg.mechanism.p
    space = preload_space(cfg, "consistent")
    assert isinstance(space, PreloadSpace)
    assert space.kind == "consistent"
    assert space.basis.shape == (cfg.n_poses, p, p - 2)
    assert space.dim == p - 2 == cfg.mechanism.null_dim
    _orthonormal(space.basis)
    # A^T N = 0, relative to the size of A
    scale = np.linalg.norm(cfg.A, axis=(1, 2))[:, None, None]
    AtN = np.einsum("npi,npd->nid", cfg.A, space.basis)
    assert np.all(np.abs(AtN) <= 1e-12 * scale)
    # it spans all of ker(A^T): the projector agrees with scipy's
    for n in range(cfg.n_poses):
        ref = scipy.linalg.null_space(cfg.A[n].T)
        assert ref.shape[1] == p - 2
        P = space.basis[n] @ space.basis[n].T
        assert np.max(np.abs(P - ref @ ref.T)) < 1e-10
    # no load: zero particular torques, and the preload leaves no net force
    np.testing.assert_array_equal(space.particular, 0.0)
    np.testing.assert_array_equal(space.load, [0.0, 0.0])
    u = np.random.default_rng(1).normal(size=(cfg.n_poses, p - 2)) * 10
    assert np.all(np.abs(net_force(cfg.A, space.torques(u))) <= 1e-11 * scale[:, :, 0])


def test_default_space_is_consistent():
    cfg = poses("3R^RR", "A", 0)
    assert PRELOAD_SPACES == ("consistent", "paper")
    space = preload_space(cfg)
    assert space.kind == "consistent"
    np.testing.assert_array_equal(space.basis, preload_space(cfg, "consistent").basis)


# -- the paper's space ------------------------------------------------------------------------------------
def _constraints(mechanism, x, q):
    """The constraints g(x, q_a) of SPEC section 3, written out again here: a leg with only its base actuated
    gives |x - E_i(theta_i)| - l_i; a leg with base and elbow actuated gives x - F_i(theta_i, phi_i)."""
    col = {(c.leg, c.joint_index): j for j, c in enumerate(mechanism.actuated)}
    g = []
    for i, leg in enumerate(mechanism.legs):
        b = np.asarray(leg.base)
        if (i, 0) in col and (i, 1) in col:
            th, ph = q[col[(i, 0)]], q[col[(i, 1)]]
            F = b + leg.r * np.array([np.cos(th), np.sin(th)]) + leg.l * np.array([np.cos(th + ph),
                                                                                     np.sin(th + ph)])
            g.extend(x - F)
        elif (i, 0) in col:
            th = q[col[(i, 0)]]
            E = b + leg.r * np.array([np.cos(th), np.sin(th)])
            g.append(np.hypot(*(x - E)) - leg.l)
        else:
            assert (i, 1) not in col  # no paper design actuates an elbow alone
    return np.array(g)


def _constraint_jacobian_fd(cfg, n, h=1e-6):
    """``J = -J_x^+ J_q`` at pose n from central differences of the constraints."""
    m = cfg.mechanism
    x, q = cfg.x[n], cfg.q_actuated[n]
    Jx = np.stack([(_constraints(m, x + h * e, q) - _constraints(m, x - h * e, q)) / (2 * h)
                   for e in np.eye(2)], axis=-1)
    Jq = np.stack([(_constraints(m, x, q + h * e) - _constraints(m, x, q - h * e)) / (2 * h)
                   for e in np.eye(m.p)], axis=-1)
    return -np.linalg.pinv(Jx) @ Jq


@pytest.mark.parametrize("design_id, geometry, k", CASES, ids=CASE_IDS)
def test_paper_space_is_ker_J(design_id, geometry, k):
    cfg = poses(design_id, geometry, k, n=12)
    p = cfg.mechanism.p
    space = preload_space(cfg, "paper")
    assert space.kind == "paper"
    assert space.basis.shape == (cfg.n_poses, p, p - 2)
    _orthonormal(space.basis)
    J = constraint_jacobian(cfg)
    assert J.shape == (cfg.n_poses, 2, p)
    scale = np.linalg.norm(J, axis=(1, 2))[:, None, None]
    assert np.all(np.abs(J @ space.basis) <= 1e-12 * scale)
    for n in range(cfg.n_poses):
        # J as SPEC defines it, by finite differences of the constraints; J A = I
        Jfd = _constraint_jacobian_fd(cfg, n)
        np.testing.assert_allclose(Jfd @ cfg.A[n], np.eye(2), atol=1e-6)
        assert np.all(np.abs(Jfd @ space.basis[n]) < 1e-6 * np.linalg.norm(Jfd))
        ref = scipy.linalg.null_space(Jfd)
        assert ref.shape[1] == p - 2
        assert np.all(np.abs(space.basis[n] @ space.basis[n].T - ref @ ref.T) < 1e-6)


@pytest.mark.parametrize("design_id", ["R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR"])
def test_paper_space_leaves_a_net_force(design_id):
    """SPEC section 5: ker(J) is in general not self-equilibrated, A^T N u != 0."""
    cfg = poses(design_id, "A", 0)
    space = preload_space(cfg, "paper")
    nf = np.linalg.norm(np.einsum("npi,npd->nid", cfg.A, space.basis), axis=(1, 2))
    assert np.max(nf) > 1e-3 * np.max(np.linalg.norm(cfg.A, axis=(1, 2)))


@pytest.mark.parametrize("design_id", ["R^2RR+R^RR", "2R^2RR"])
@pytest.mark.parametrize("kind", PRELOAD_SPACES)
def test_two_actuated_coordinates_have_no_preload(design_id, kind):
    cfg = poses(design_id, "B", 1)
    space = preload_space(cfg, kind)
    assert space.basis.shape == (cfg.n_poses, 2, 0) and space.dim == 0
    np.testing.assert_array_equal(space.torques(np.zeros((cfg.n_poses, 0))), 0.0)


def test_unknown_preload_space():
    cfg = poses("3R^RR", "A", 0)
    with pytest.raises(OptionError, match="unknown preload space 'Paper'; allowed: consistent, paper"):
        preload_space(cfg, "Paper")


# -- loads and particular torques -------------------------------------------------------------------------
@pytest.mark.parametrize("design_id, geometry, k", CASES, ids=CASE_IDS)
def test_particular_torque_is_the_minimum_norm_balance(design_id, geometry, k):
    cfg = poses(design_id, geometry, k)
    rng = np.random.default_rng(2)
    f = rng.normal(size=2)
    tau0 = particular_torque(cfg.A, f)
    assert tau0.shape == (cfg.n_poses, cfg.mechanism.p)
    scale = np.linalg.norm(cfg.A, axis=(1, 2))[:, None]
    np.testing.assert_allclose(np.einsum("npi,np->ni", cfg.A, tau0), np.broadcast_to(f, (cfg.n_poses, 2)),
                               rtol=0, atol=1e-12 * np.max(np.abs(tau0)) * np.max(scale))
    # minimum norm: orthogonal to ker(A^T), equal to the pseudo-inverse solution
    N = preload_space(cfg).basis
    assert np.all(np.abs(np.einsum("npd,np->nd", N, tau0)) <= 1e-12 * np.linalg.norm(tau0, axis=1)[:, None])
    ref = np.stack([np.linalg.pinv(cfg.A[n].T) @ f for n in range(cfg.n_poses)])
    np.testing.assert_allclose(tau0, ref, rtol=1e-9, atol=1e-12)
    # any other balancing torque is longer
    if N.shape[-1]:
        other = tau0 + np.einsum("npd,nd->np", N, rng.normal(size=(cfg.n_poses, N.shape[-1])))
        assert np.all(np.linalg.norm(other, axis=1) > np.linalg.norm(tau0, axis=1))


def test_particular_torque_per_pose_loads_and_zero_load():
    cfg = poses("4R^RR", "A", 0)
    rng = np.random.default_rng(3)
    f = rng.normal(size=(cfg.n_poses, 2))
    tau0 = particular_torque(cfg.A, f)
    np.testing.assert_allclose(net_force(cfg.A, tau0), f, atol=1e-10)
    np.testing.assert_array_equal(particular_torque(cfg.A, [0.0, 0.0]), np.zeros((cfg.n_poses, 4)))
    # linear in the load
    np.testing.assert_allclose(particular_torque(cfg.A, 3 * f), 3 * tau0, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("kind", PRELOAD_SPACES)
def test_preload_space_with_load(kind):
    cfg = poses("2R^R^R", "A", 2)
    f = np.array([0.3, -1.2])
    space = preload_space(cfg, kind, load=f)
    np.testing.assert_array_equal(space.load, f)
    np.testing.assert_allclose(space.particular, particular_torque(cfg.A, f), rtol=0, atol=0)
    u = np.random.default_rng(4).normal(size=(cfg.n_poses, 5, space.dim))
    tau = space.torques(u)
    assert tau.shape == (cfg.n_poses, 5, cfg.mechanism.p)
    expected = space.particular[:, None, :] + np.einsum("npd,nkd->nkp", space.basis, u)
    np.testing.assert_allclose(tau, expected, rtol=1e-14, atol=1e-14)
    if kind == "consistent":  # the preload changes nothing in the net force
        np.testing.assert_allclose(net_force(cfg.A, tau), np.broadcast_to(f, tau.shape[:2] + (2,)), atol=1e-10)


def test_net_force_is_At_tau():
    rng = np.random.default_rng(5)
    A = rng.normal(size=(6, 4, 2))
    tau = rng.normal(size=(6, 4))
    np.testing.assert_allclose(net_force(A, tau), np.einsum("npi,np->ni", A, tau), rtol=1e-14)
    for n in range(6):
        np.testing.assert_allclose(net_force(A, tau)[n], A[n].T @ tau[n], rtol=1e-14)
    # extra batch axes between the pose axis and the torque axis
    tau3 = rng.normal(size=(6, 3, 4))
    out = net_force(A, tau3)
    assert out.shape == (6, 3, 2)
    for n in range(6):
        np.testing.assert_allclose(out[n], tau3[n] @ A[n], rtol=1e-13)


# -- as_load -----------------------------------------------------------------------------------------------
def test_as_load_none_is_zero():
    f = as_load(None)
    assert f.shape == (2,) and f.dtype == float
    np.testing.assert_array_equal(f, [0.0, 0.0])


@pytest.mark.parametrize("load", [(1, 2), [1.5, -2.0], np.array([0.0, 3.0]), ("1", "2")])
def test_as_load_accepts_two_numbers(load):
    f = as_load(load)
    assert f.shape == (2,) and f.dtype == float
    np.testing.assert_array_equal(f, np.asarray(load, dtype=float))


@pytest.mark.parametrize("load", [(np.nan, 0.0), (0.0, np.inf), (-np.inf, 1.0), (1.0,), (1.0, 2.0, 3.0), 5.0,
                                  [], "ab", ("x", 1.0), [[1.0, 2.0], [3.0, 4.0]], {"fx": 1}])
def test_as_load_rejects(load):
    """Today a bad load raises InputError itself (not the OptionError subclass)."""
    with pytest.raises(InputError, match=r"load .* must be two") as info:
        as_load(load)
    assert type(info.value) is InputError
    assert not isinstance(info.value, OptionError)


def test_preload_space_rejects_bad_load():
    cfg = poses("3R^RR", "A", 0)
    with pytest.raises(InputError, match="finite"):
        preload_space(cfg, load=(np.nan, 1.0))


# -- singular poses ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", PRELOAD_SPACES)
@pytest.mark.parametrize("load", [None, (1.0, -0.5)])
def test_singular_pose_does_not_break_the_batch(kind, load):
    """A stretched leg (phi = 0 exactly) makes A infinite at that pose; the others must be unaffected."""
    m = design("3R^RR")  # leg 1 at (0, 0.5), r + l = 0.75: fully stretched at (0, -0.25)
    good = poses("3R^RR", "A", 0, n=5)
    x = np.concatenate([[[0.0, -0.25]], good.x])
    cfg = configure(m, x, (1, 1, 1))
    assert not cfg.valid[0] and np.all(cfg.valid[1:])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the singular pose is left out of the arithmetic: no warning arises
        space = preload_space(cfg, kind, load=load)
    assert space.basis.shape == (6, 3, 1)
    ref = preload_space(good, kind, load=load)
    np.testing.assert_allclose(space.basis[1:], ref.basis, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(space.particular[1:], ref.particular, rtol=1e-13, atol=1e-15)


# -- null_space ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id, sol", [("2R^R^R", (1, 1)), ("4R^RR", (1, 1, 1, 1)), ("3R^RR", (1, 1, 1)),
                                            ("R^R^R+R^RR", (1, 1))])
@pytest.mark.parametrize("kind", PRELOAD_SPACES)
def test_invalid_poses_give_nan_bases_without_warnings(design_id, sol, kind):
    """Singular and unreachable poses (A with inf and NaN) in a batch: NaN bases, no floating-point warning, and
    the valid poses get bit for bit what they get in a batch of their own."""
    m = design(design_id)
    b1, c = m.bases[0], m.centroid
    stretched = b1 + (m.r[0] + m.l[0]) * (c - b1) / np.linalg.norm(c - b1)  # leg 1 fully stretched: singular
    bad = [stretched, [5.0, 5.0], [-5.0, 0.0]]  # and two poses no leg reaches: A is NaN
    good = workspace(m, sol, 15).points[::7]
    cfg = configure(m, np.concatenate([bad, good]), sol)
    assert not cfg.valid[: len(bad)].any() and cfg.valid[len(bad):].all()
    M = np.swapaxes(cfg.A, -1, -2) if kind == "consistent" else constraint_jacobian(cfg)
    assert not np.all(np.isfinite(M[: len(bad)]))  # these poses would poison the matmul
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        N = null_space(M)
        space = preload_space(cfg, kind)
    alone = null_space(M[len(bad):])
    assert np.array_equal(N[len(bad):], alone) and np.all(np.isfinite(alone))
    assert np.isnan(N[: len(bad)][~np.all(np.isfinite(M[: len(bad)]), axis=(1, 2))]).all()
    np.testing.assert_array_equal(space.basis, N)


@pytest.mark.parametrize("p", [3, 4, 5])
def test_rank_deficient_matrices_give_nan_without_warnings(p):
    rng = np.random.default_rng(p)
    M = rng.normal(size=(4, 2, p))
    M[1, 1] = 2.0 * M[1, 0]  # rank 1
    M[2] = 0.0  # rank 0
    M[3, 0, 0] = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        N = null_space(M)
    assert np.all(np.isfinite(N[0])) and np.isnan(N[1:]).all()
    np.testing.assert_array_equal(N[0], null_space(M[:1])[0])


@pytest.mark.parametrize("p", [2, 3, 4, 5, 7])
def test_null_space_matches_scipy(p):
    rng = np.random.default_rng(p)
    M = rng.normal(size=(50, 2, p))
    M[0] = [[1.0] + [0.0] * (p - 1), [0.0, 1.0] + [0.0] * (p - 2)]  # the coordinate case
    N = null_space(M)
    assert N.shape == (50, p, p - 2)
    if p == 2:
        return
    _orthonormal(N)
    assert np.max(np.abs(M @ N)) < 1e-12
    for k in range(50):
        ref = scipy.linalg.null_space(M[k])
        assert ref.shape == (p, p - 2)
        assert np.max(np.abs(N[k] @ N[k].T - ref @ ref.T)) < 1e-10


def test_null_space_badly_scaled_rows():
    rng = np.random.default_rng(11)
    M = rng.normal(size=(20, 2, 4))
    M[:, 0] *= 1e3
    M[:, 1] *= 1e-3
    N = null_space(M)
    _orthonormal(N, tol=1e-10)
    for k in range(20):
        ref = scipy.linalg.null_space(M[k])
        assert np.max(np.abs(N[k] @ N[k].T - ref @ ref.T)) < 1e-8

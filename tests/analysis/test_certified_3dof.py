"""The optimisers with a 3-DOF end-effector (a platform, issue 15): ``A`` of shape (N, p, 3), 3x3 ``K``.

These tests do not need the platform kinematics: they take a 2-DOF configuration and give it a third,
random Jacobian column (the orientation), which is all the optimisers read.  The brute force is the batched
one of ``test_certified_bulk`` with a 3x3 ``ln det``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vsmlab
from vsmlab import SEA, Leg, Mechanism, Passive, symmetric_bases
from vsmlab.analysis import null_space, particular_torque, preload_space
from vsmlab.analysis.certified import _range
from vsmlab.analysis._minors import congruence_det, lndet_spd, subset_minors

from . import test_certified_bulk as bulk
from .test_certified import reference_stiffness


def nleg(n):
    B = symmetric_bases(n, 0.5)
    return Mechanism(tuple(Leg(tuple(b), 0.4, 0.4, SEA(vsmlab.paper_spring()), Passive()) for b in B), f"{n}R^RR")


def three_dof(n, poses=60, seed=0):
    """A configuration of an n-leg mechanism whose A has a third (random) column: p = n, d = n - 3."""
    mech = nleg(n)
    sol = (1,) * n
    ws = vsmlab.workspace(mech, sol, 41)
    rng = np.random.default_rng(seed)
    cfg = vsmlab.configure(mech, ws.points[rng.choice(ws.n_points, poses, replace=False)], sol)
    A = np.concatenate([cfg.A, 0.3 * rng.normal(size=cfg.A.shape[:2] + (1,))], axis=-1)
    return dataclasses.replace(cfg, A=A)


def lndet_3(mech, A, tau, t1, H):
    k = reference_stiffness(mech, tau, t1)
    K = np.einsum("mpi,msp,mpj->msij", A, k, A)
    if H is not None:
        K = K + np.einsum("msp,mpij->msij", tau, H)
    ev = np.linalg.eigvalsh(K)
    return np.where(ev[..., 0] > 0, np.sum(np.log(np.abs(ev)), axis=-1), np.nan)


def test_cauchy_binet_in_3x3():
    cfg = three_dof(5, poses=10)
    subsets, m2 = subset_minors(cfg.A)
    assert len(subsets) == 10 and all(len(s) == 3 for s in subsets)
    k = np.random.default_rng(1).uniform(1, 10, size=(cfg.n_poses, 1, 5))
    K = np.einsum("npi,nsp,npj->nsij", cfg.A, k, cfg.A)
    np.testing.assert_allclose(congruence_det(m2, k, subsets), np.linalg.det(K), rtol=1e-12)
    np.testing.assert_allclose(lndet_spd(K), np.log(np.linalg.det(K)), rtol=1e-12)
    assert lndet_spd(-np.eye(3))[()] == -np.inf  # det > 0, not positive definite


def test_preload_space_and_particular_torques_in_3d():
    cfg = three_dof(5, poses=10)
    basis = null_space(np.swapaxes(cfg.A, 1, 2))
    assert basis.shape == (10, 5, 2)
    np.testing.assert_allclose(np.einsum("npm,npd->nmd", cfg.A, basis), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("npd,npe->nde", basis, basis), np.broadcast_to(np.eye(2), (10, 2, 2)),
                               atol=1e-12)
    f = np.array([1.0, -2.0, 0.3])
    tau = particular_torque(cfg.A, f)
    np.testing.assert_allclose(np.einsum("npm,np->nm", cfg.A, tau), np.broadcast_to(f, (10, 3)), atol=1e-12)
    # a 2-number load on a platform means no moment
    sp = preload_space(cfg, load=(1.0, -2.0))
    np.testing.assert_array_equal(sp.load, [1.0, -2.0, 0.0])
    with pytest.raises(vsmlab.VsmlabError, match="two or three"):
        preload_space(cfg, load=(1.0, 2.0, 3.0, 4.0))


@pytest.mark.parametrize("n, load, geometric", [
    (4, None, False),  # 1-D preload space, exact path
    (4, (1.0, -3.0, 0.5), False),
    (5, (0.0, -2.0, 0.2), False),  # 2-D preload space
    (4, (1.0, -2.0, 0.1), True),  # geometric term: 3x3 interval determinant
])
def test_the_3dof_optimum_is_never_beaten_by_brute_force(n, load, geometric, monkeypatch):
    cfg = three_dof(n)
    H = None
    if geometric:  # random symmetric Hessians stand in for the platform's geometric term
        rng = np.random.default_rng(7)
        H = rng.normal(size=(cfg.n_poses, n, 3, 3)) * 0.05
        H = H + np.swapaxes(H, -1, -2)
        monkeypatch.setattr(_range, "actuated_hessians", lambda sub: H[cfg.valid])
    res = vsmlab.stiffness_range(cfg, load=load, geometric=geometric)
    assert res.maximum.K.shape == (cfg.n_poses, 3, 3) and res.maximum.residual_force.shape == (cfg.n_poses, 3)
    assert res.method == ("exact" if load is None else "general")
    keep = res.feasible
    assert keep.sum() >= 0.8 * cfg.n_poses and np.all(res.certified[keep])
    np.testing.assert_allclose(res.maximum.residual_force[keep], 0.0, atol=1e-9)
    # the reported K is the stiffness of the reported torques, and positive definite
    assert np.all(np.linalg.eigvalsh(res.maximum.K[keep])[:, 0] > 0)
    sp = preload_space(cfg, "consistent", load)
    bmax, bmin = bulk.batched_brute_force(cfg.mechanism, cfg.A[keep], sp.basis[keep], sp.particular[keep],
                                          None if H is None else H[keep], np.random.default_rng(3), draws=1500,
                                          lndet=lndet_3)
    assert np.nanmax(bmax - res.maximum.bound[keep]) <= 1e-9
    assert np.nanmax(res.minimum.bound[keep] - bmin) <= 1e-9
    # the values found are as good as the brute force's, up to the certificate's tolerance
    assert np.nanmin(res.maximum.lndet[keep] - bmax) >= -1e-6
    assert np.nanmax(res.minimum.lndet[keep] - bmin) <= 1e-6

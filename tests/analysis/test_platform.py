"""Planar 3-DOF mechanisms: a platform with orientation (issue 15, SPEC section 12).

Jacobians against finite differences of the inverse kinematics, Cauchy-Binet in 3x3, the optimum against brute
force, symmetric solutions equal, the limit a -> 0 of the translational block, and the rotation of the whole
mechanism (``K -> R K R^T``, ``R = diag(rot, 1)``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import vsmlab
from vsmlab import SEA, Leg, Mechanism, symmetric_bases
from vsmlab.analysis import (actuated_hessians, condition_index, configure, constraint_jacobian,
                             leg_forward_kinematics, orientation_map, preload_space, stiffness_range, workspace)
from vsmlab.errors import InputError, OptionError, SingularPoseError, UnreachablePoseError

from . import test_certified_3dof as c3
from . import test_certified_bulk as bulk

PLATFORM_DESIGNS = ("R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR")


def three_rrr_all_seas(a=0.1):
    """A 3-RRR with an SEA at every base and elbow: p = 6, a 3-D preload space."""
    legs = tuple(Leg(tuple(b), 0.5, 0.5, SEA(), SEA()) for b in symmetric_bases(3, 0.5))
    return Mechanism(legs, "3R^R^R", a)


def poses_in(mech, solution, n, phi_deg=(0.0, 20.0, -35.0), seed=0, resolution=31):
    """``n`` well-conditioned poses of the workspaces at the given orientations."""
    rng = np.random.default_rng(seed)
    out = []
    for phi in phi_deg:
        ws = workspace(mech, solution, resolution, orientation=math.radians(phi))
        good = ws.poses[ws.config.condition > 0.05]
        out.append(good[rng.choice(len(good), min(n, len(good)), replace=False)])
    return np.concatenate(out)


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("design_id", PLATFORM_DESIGNS)
def test_jacobian_and_hessians_against_finite_differences(design_id):
    mech = vsmlab.design(design_id, r=0.4, l=0.4, platform=0.12)
    sol = (1,) + (2,) * (mech.n_legs - 1)
    X = poses_in(mech, sol, 4)
    cfg = configure(mech, X, sol)
    assert cfg.A.shape == (len(X), mech.p, 3) and np.all(cfg.valid)
    h = 1e-6
    step = h * np.eye(3)
    q = lambda Y: configure(mech, Y, sol).q_actuated  # noqa: E731
    A_fd = np.stack([wrap(q(X + step[k]) - q(X - step[k])) / (2 * h) for k in range(3)], axis=-1)
    np.testing.assert_allclose(cfg.A, A_fd, atol=1e-7 * np.max(np.abs(cfg.A)))
    H = actuated_hessians(cfg)
    assert H.shape == (len(X), mech.p, 3, 3)
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=1e-12)
    Aof = lambda Y: configure(mech, Y, sol).A  # noqa: E731
    H_fd = np.stack([(Aof(X + step[k]) - Aof(X - step[k])) / (2 * h) for k in range(3)], axis=-1)
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * np.max(np.abs(H)))
    # the legs' forward kinematics lands on the attachment points P_i = (x, y) + R(phi) p_i
    F, _ = leg_forward_kinematics(mech.bases[None], mech.r[None], mech.l[None], cfg.theta, cfg.phi)
    c, s = np.cos(X[:, 2])[:, None], np.sin(X[:, 2])[:, None]
    p = mech.platform.points
    P = X[:, None, :2] + np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=-1)
    np.testing.assert_allclose(F, P, atol=1e-12)
    np.testing.assert_allclose(cfg.leg_ends, P, atol=1e-15)
    # the paper's constraint Jacobian is a left inverse of A
    np.testing.assert_allclose(constraint_jacobian(cfg) @ cfg.A, np.broadcast_to(np.eye(3), (len(X), 3, 3)),
                               atol=1e-9)


def test_condition_index_uses_the_characteristic_length():
    mech = vsmlab.design("4R^RR", platform=0.1)
    X = poses_in(mech, (1, 1, 1, 1), 5)
    cfg = configure(mech, X, (1, 1, 1, 1))
    scaled = cfg.A * [1.0, 1.0, 1 / 0.1]
    want = 1 / np.linalg.cond(np.einsum("npi,npj->nij", scaled, scaled))
    np.testing.assert_allclose(cfg.condition, want, rtol=1e-9)
    other = configure(mech.with_platform(characteristic_length=0.5), X, (1, 1, 1, 1))
    np.testing.assert_allclose(other.condition, condition_index(cfg.A, 0.5), rtol=1e-12)
    assert not np.allclose(other.condition, cfg.condition)
    # at the centre, phi = 0, the 4-RRR is isotropic in the scaled Jacobian's translation block only
    c0 = configure(mech, [[0.0, 0.0, 0.0]], (1, 1, 1, 1))
    K = np.einsum("npi,npj->nij", c0.A, c0.A)[0]
    assert K[0, 1] == pytest.approx(0.0, abs=1e-12) and K[0, 0] == pytest.approx(K[1, 1])


def test_cauchy_binet_in_3x3_on_platform_jacobians():
    for mech in (vsmlab.design("4R^RR", platform=0.1), three_rrr_all_seas()):
        sol = (1,) * mech.n_legs
        cfg = configure(mech, poses_in(mech, sol, 3), sol)
        k = np.random.default_rng(2).uniform(1.0, 20.0, size=(cfg.n_poses, mech.p))
        det = np.linalg.det(vsmlab.cartesian_stiffness(cfg.A, k))
        total = 0.0
        for t in itertools.combinations(range(mech.p), 3):
            minor = np.linalg.det(cfg.A[:, list(t), :])
            total = total + np.prod(k[:, list(t)], axis=1) * minor ** 2
        np.testing.assert_allclose(det, total, rtol=1e-10)


@pytest.mark.parametrize("make, sol, load", [
    (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15), (1, 2, 1, 1), None),  # 1-D: exact path
    (lambda: vsmlab.design("2R^R^R", platform=0.1), (1, 2), (0.5, -1.0, 0.05)),  # 1-D under a load
    (three_rrr_all_seas, (1, 1, 1), None),  # 3-D preload space: branch and bound
])
def test_the_optimum_against_brute_force(make, sol, load):
    mech = make()
    X = poses_in(mech, sol, 2 if mech.null_dim == 3 else 6)
    cfg = configure(mech, X, sol)
    res = stiffness_range(cfg, load=load)
    keep = res.feasible
    assert keep.sum() >= 0.8 * len(X) and np.all(res.certified[keep])
    assert res.maximum.K.shape == (len(X), 3, 3)
    np.testing.assert_allclose(res.maximum.residual_force[keep], 0.0, atol=1e-9)
    sp = preload_space(cfg, "consistent", load)
    bmax, bmin = bulk.batched_brute_force(mech, cfg.A[keep], sp.basis[keep], sp.particular[keep], None,
                                          np.random.default_rng(5), draws=800, lndet=c3.lndet_3)
    assert np.nanmax(bmax - res.maximum.bound[keep]) <= 1e-9
    assert np.nanmax(res.minimum.bound[keep] - bmin) <= 1e-9
    assert np.nanmin(res.maximum.lndet[keep] - bmax) >= -1e-6
    assert np.nanmax(res.minimum.lndet[keep] - bmin) <= 1e-6


def test_symmetric_solutions_have_equal_wssm():
    """4R^RR: a quarter turn relabels the legs (and keeps phi); a mirror flips every elbow and phi."""
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.1)
    phi = math.radians(15)
    w = {s: vsmlab.wssm(mech, s, resolution=41, orientation=phi).wssm for s in [(1, 2, 1, 1), (1, 1, 2, 1)]}
    assert w[(1, 2, 1, 1)] == pytest.approx(w[(1, 1, 2, 1)], abs=1e-9)  # a quarter turn: legs 2 -> 3
    # mirror y -> -y maps leg 1 <-> 3 (2, 4 stay), flips the elbows and phi -> -phi
    a = vsmlab.wssm(mech, (1, 2, 1, 1), resolution=41, orientation=phi)
    b = vsmlab.wssm(mech, (2, 2, 2, 1), resolution=41, orientation=-phi)
    assert a.points == b.points and a.wssm == pytest.approx(b.wssm, abs=1e-9)


def test_small_platforms_tend_to_the_point_end_effector():
    """As a -> 0 the translational block of A and of the unpreloaded K_x tend to the 2-DOF ones (error O(a))."""
    point = vsmlab.design("4R^RR")
    X2 = poses_in(point.with_platform(0.05), (1, 1, 1, 1), 4, phi_deg=(0.0,))[:, :2]
    ref = configure(point, X2, (1, 1, 1, 1))
    k_ref = stiffness_range(ref).minimum.K
    errors = []
    for a in (1e-2, 1e-3, 1e-4):
        mech = vsmlab.design("4R^RR", platform=a)
        cfg = configure(mech, np.column_stack([X2, np.full(len(X2), 0.4)]), (1, 1, 1, 1))
        np.testing.assert_allclose(cfg.A[..., :2], ref.A, atol=50 * a)
        K = stiffness_range(cfg).minimum.K
        errors.append(np.max(np.abs(K[:, :2, :2] - k_ref)) / np.max(np.abs(k_ref)))
    assert errors[0] < 0.2 and errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5, errors


def test_rotating_the_whole_mechanism_rotates_the_stiffness():
    rho = 0.7
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    turned = mech.transformed(rho)
    sol = (1, 2, 1, 1)
    X = poses_in(mech, sol, 4)
    c, s = math.cos(rho), math.sin(rho)
    Xr = np.column_stack([c * X[:, 0] - s * X[:, 1], s * X[:, 0] + c * X[:, 1], X[:, 2] + rho])
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    a, b = configure(mech, X, sol), configure(turned, Xr, sol)
    np.testing.assert_allclose(b.condition, a.condition, rtol=1e-9)
    k = np.random.default_rng(0).uniform(2.0, 9.0, size=(len(X), mech.p))
    np.testing.assert_allclose(vsmlab.cartesian_stiffness(b.A, k), R @ vsmlab.cartesian_stiffness(a.A, k) @ R.T,
                               rtol=1e-9, atol=1e-9)
    ra, rb = stiffness_range(a), stiffness_range(b)
    np.testing.assert_allclose(rb.maximum.lndet, ra.maximum.lndet, rtol=1e-9)
    np.testing.assert_allclose(rb.maximum.K, R @ ra.maximum.K @ R.T, rtol=1e-7, atol=1e-7)
    Ha, Hb = actuated_hessians(a), actuated_hessians(b)
    np.testing.assert_allclose(Hb, R @ Ha @ R.T, atol=1e-8 * np.max(np.abs(Ha)))


def test_constant_orientation_workspace_and_its_grid():
    mech = vsmlab.design("2R^R^R", platform=0.1)
    ws0 = workspace(mech, (1, 2), 41)
    ws30 = workspace(mech, (1, 2), 41, orientation=math.radians(30))
    assert ws0.points.shape == (ws0.n_points, 2) and ws0.poses.shape == (ws0.n_points, 3)
    np.testing.assert_array_equal(ws30.poses[:, 2], math.radians(30))
    assert ws0.n_points != ws30.n_points
    assert ws0.xs[-1] == pytest.approx(0.5 + 0.75 + 0.1)  # h of SPEC section 12: the radius is added
    with pytest.raises(OptionError, match="platform only"):
        workspace(vsmlab.design("2R^R^R"), (1, 2), 41, orientation=0.3)
    with pytest.raises(InputError, match="finite"):
        workspace(mech, (1, 2), 41, orientation=math.nan)


def test_poses_and_errors():
    mech = vsmlab.design("3R^RR", platform=0.1)
    with pytest.raises(InputError, match=r"\(x, y, phi\)"):
        configure(mech, [[0.0, 0.0]], (1, 1, 1))
    with pytest.raises(UnreachablePoseError, match="attachment point of leg") as info:
        configure(mech, [[0.9, 0.0, 0.0]], (1, 1, 1), strict=True)
    assert "phi = 0 deg" in str(info.value)
    x_sing = poses_in(mech, (1, 1, 1), 50, phi_deg=(0.0,), resolution=41)
    cfg = configure(mech, x_sing, (1, 1, 1))
    assert np.all(cfg.valid)
    with pytest.raises(SingularPoseError, match="singular"):
        configure(mech, [[0.0, 0.0, 0.0]], (1, 1, 1), strict=True, condition_cutoff=0.99)


def test_orientation_map():
    mech = vsmlab.design("4R^RR", platform=0.1)
    om = orientation_map(mech, resolution=31, samples=72)
    assert om.count.shape == (31, 31) and om.phis.size == 72
    # the map agrees with the constant-orientation workspaces it samples
    total = np.zeros(om.count.shape, dtype=int)
    for phi in om.phis:
        total += workspace(mech, (1, 1, 1, 1), 31, orientation=float(phi)).mask
    np.testing.assert_array_equal(om.count, total)
    span = om.span[om.reachable]
    assert np.all((span >= 0) & (span <= 2 * math.pi + 1e-12))
    assert np.all(om.measure[om.reachable] >= span - 1e-12)
    assert np.all(np.isnan(om.lo[~om.reachable]))
    lo, hi = om.at(0.0, 0.0)
    assert lo <= 0.0 <= hi
    with pytest.raises(OptionError, match="needs a platform"):
        orientation_map(vsmlab.design("4R^RR"))


def test_geometric_stiffness_is_the_hessian_of_the_spring_energy():
    """With the motors held, K_X = A^T K_q A + sum_j tau_j H_j = d^2 U / dX^2, also in (x, y, phi)."""
    from vsmlab.analysis import joint_stiffness, joint_torque, spring_energy
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    sol = (1, 2, 1, 1)
    X0 = np.array([0.05, -0.03, math.radians(11.5)])
    cfg = configure(mech, [X0], sol)
    gamma = np.array([0.7, -1.1, 1.3, -0.4])
    motors = cfg.q_actuated[0] - gamma

    def energy(X):
        return spring_energy(mech, wrap(configure(mech, [X], sol).q_actuated[0] - motors))

    h, E = 1e-4, np.eye(3)
    H_fd = np.array([[(energy(X0 + h * E[a] + h * E[b]) - energy(X0 + h * E[a] - h * E[b])
                       - energy(X0 - h * E[a] + h * E[b]) + energy(X0 - h * E[a] - h * E[b])) / (4 * h * h)
                      for b in range(3)] for a in range(3)])
    K = vsmlab.cartesian_stiffness(cfg.A, joint_stiffness(mech, gamma[None]), tau=joint_torque(mech, gamma[None]),
                                   hessians=actuated_hessians(cfg))[0]
    np.testing.assert_allclose(K, H_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(K)))

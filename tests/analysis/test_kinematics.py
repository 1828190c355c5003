"""Kinematics: IK/FK round trip, reachability, Jacobians and Hessians against finite differences."""

import numpy as np
import pytest

from vsmlab.model import DESIGN_IDS, design
from vsmlab.analysis import (actuated_hessians, condition_index, configure, constraint_jacobian,
                               leg_forward_kinematics, leg_inverse_kinematics)
from vsmlab.model import SEA, Passive
from vsmlab.model import Leg, Mechanism, solutions, symmetric_bases
from vsmlab.analysis import workspace

GEOMETRIES = [(0.5, 0.25, 0.5), (0.4, 0.4, 0.5)]


def random_poses(mech, solution, n, seed=0, min_condition=0.0):
    """Random valid poses; ``min_condition`` keeps away from singularities, where the finite differences of
    higher derivatives (not the analytic ones) lose their accuracy."""
    ws = workspace(mech, solution, 81)
    rng = np.random.default_rng(seed)
    idx = rng.choice(ws.n_points, size=min(n, ws.n_points), replace=False)
    # jitter inside a cell so that poses are not grid points
    jitter = rng.uniform(-0.3, 0.3, (idx.size, 2)) * (ws.xs[1] - ws.xs[0])
    cfg = configure(mech, ws.points[idx] + jitter, solution)
    return cfg.x[cfg.valid & (cfg.condition >= min_condition)]


@pytest.mark.parametrize("elbow", [1, 2])
def test_fk_of_ik_is_identity(elbow):
    rng = np.random.default_rng(0)
    base = np.array([0.3, -0.2])
    r, l = 0.5, 0.3
    rho = rng.uniform(abs(r - l) + 1e-6, r + l - 1e-6, 5000)
    ang = rng.uniform(-np.pi, np.pi, 5000)
    x = base + rho[:, None] * np.stack([np.cos(ang), np.sin(ang)], -1)
    theta, phi, ok = leg_inverse_kinematics(base, r, l, x, elbow)
    assert ok.all()
    assert np.all(np.sin(phi) >= 0) if elbow == 1 else np.all(np.sin(phi) <= 0)
    xx, _ = leg_forward_kinematics(base, r, l, theta, phi)
    np.testing.assert_allclose(xx, x, atol=1e-12)


def test_unreachable_poses_are_flagged():
    base = np.zeros(2)
    x = np.array([[0.9, 0.0], [0.1, 0.0], [0.5, 0.0], [0.8, 0.0], [0.2, 0.0]])
    _, phi, ok = leg_inverse_kinematics(base, 0.5, 0.3, x, 1)
    np.testing.assert_array_equal(ok, [False, False, True, True, True])
    assert np.isnan(phi[0]) and np.isnan(phi[1])
    cfg = configure(design("4R^RR"), [[2.0, 2.0], [0.0, 0.0]], (1, 1, 1, 1))
    np.testing.assert_array_equal(cfg.reachable, [False, True])
    assert cfg.condition[0] == 0.0 and not cfg.valid[0]


def _ik_q(mech, x, solution):
    return configure(mech, x, solution).q_actuated


@pytest.mark.parametrize("design_id", DESIGN_IDS)
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_leg_jacobian_and_A_against_finite_differences(design_id, geometry):
    mech = design(design_id, *geometry)
    sol = mech.solutions()[1]
    x = random_poses(mech, sol, 40)
    cfg = configure(mech, x, sol)
    h = 1e-6
    # leg Jacobian: derivative of FK with respect to (theta, phi)
    th, ph = cfg.theta, cfg.phi
    fk = lambda t, p: leg_forward_kinematics(mech.bases[None], mech.r[None], mech.l[None], t, p)[0]
    d_th = (fk(th + h, ph) - fk(th - h, ph)) / (2 * h)
    d_ph = (fk(th, ph + h) - fk(th, ph - h)) / (2 * h)
    J = cfg.leg_jacobian
    np.testing.assert_allclose(J[..., 0], d_th, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(J[..., 1], d_ph, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(J), mech.r * mech.l * np.sin(cfg.phi), atol=1e-12)
    # A = d q_a / d x
    fd = np.stack([(_ik_q(mech, x + h * e, sol) - _ik_q(mech, x - h * e, sol)) / (2 * h) for e in np.eye(2)], -1)
    err = np.abs(fd - cfg.A) / np.maximum(np.abs(cfg.A).max(axis=(1, 2), keepdims=True), 1e-12)
    assert err.max() < 1e-6


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_hessians_against_finite_differences(design_id):
    mech = design(design_id, 0.4, 0.4, 0.5)
    sol = mech.solutions()[-1]
    x = random_poses(mech, sol, 60, seed=3, min_condition=0.02)
    assert x.shape[0] >= 10
    H = actuated_hessians(configure(mech, x, sol))
    h = 1e-6  # truncation error falls as h^2 (7e-6 at h = 1e-5, 7e-8 at 1e-6)
    A = lambda xx: configure(mech, xx, sol).A  # (N, p, 2): row j is grad q_j
    fd = np.stack([(A(x + h * e) - A(x - h * e)) / (2 * h) for e in np.eye(2)], -1)  # (N, p, 2, 2)
    scale = np.abs(H).max(axis=(1, 2, 3), keepdims=True)
    assert (np.abs(fd - H) / scale).max() < 1e-6
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=1e-9 * scale.max())


@pytest.mark.parametrize("design_id", DESIGN_IDS)
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_constraint_jacobian_inverts_A(design_id, geometry):
    mech = design(design_id, *geometry)
    for sol in mech.solutions()[:4]:
        x = random_poses(mech, sol, 25)
        cfg = configure(mech, x, sol)
        J = constraint_jacobian(cfg)
        assert J.shape == (x.shape[0], 2, mech.p)
        np.testing.assert_allclose(J @ cfg.A, np.broadcast_to(np.eye(2), (x.shape[0], 2, 2)), atol=1e-9)


def test_constraint_jacobian_of_a_square_design_is_inverse_of_A():
    mech = design("2R^2RR")
    x = random_poses(mech, (1, 1), 20)
    cfg = configure(mech, x, (1, 1))
    np.testing.assert_allclose(constraint_jacobian(cfg), np.linalg.inv(cfg.A), rtol=1e-9, atol=1e-9)


def test_elbow_only_actuation_constraint():
    legs = (Leg((-0.5, 0.0), 0.5, 0.3, SEA(), Passive()), Leg((0.5, 0.0), 0.5, 0.3, Passive(), SEA()),
            Leg((0.0, 0.6), 0.5, 0.4, SEA(), Passive()))
    mech = Mechanism(legs, "elbow-actuated")
    x = random_poses(mech, (1, 1, 1), 20)
    cfg = configure(mech, x, (1, 1, 1))
    np.testing.assert_allclose(constraint_jacobian(cfg) @ cfg.A, np.broadcast_to(np.eye(2), (x.shape[0], 2, 2)),
                               atol=1e-9)


def test_condition_index_closed_form_matches_numpy():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(500, 4, 2))
    M = np.swapaxes(A, 1, 2) @ A
    np.testing.assert_allclose(condition_index(A), 1.0 / np.linalg.cond(M), rtol=1e-10)
    A[0] = np.inf
    A[1, :, 1] = 2 * A[1, :, 0]  # rank one
    c = condition_index(A)
    assert c[0] == 0.0 and c[1] < 1e-12


def test_solutions_order_is_the_papers():
    assert solutions(2) == [(1, 1), (2, 1), (1, 2), (2, 2)]
    s4 = solutions(4)
    assert len(s4) == 16 and s4[5] == (2, 1, 2, 1) and s4[10] == (1, 2, 1, 2)


@pytest.mark.parametrize("n, first", [(2, (-0.5, 0.0)), (3, (0.0, 0.5)), (4, (0.0, 0.5))])
def test_symmetric_bases(n, first):
    b = symmetric_bases(n, 0.5)
    np.testing.assert_allclose(b[0], first, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), 0.5)
    np.testing.assert_allclose(b.mean(axis=0), 0.0, atol=1e-15)


def test_mirroring_flips_elbow_solutions():
    mech = design("3R^RR", 0.4, 0.4, 0.5)
    mirrored = mech.transformed(mirror=True)
    x = random_poses(mech, (1, 2, 1), 30)
    xm = x * np.array([1.0, -1.0])
    a = configure(mech, x, (1, 2, 1))
    b = configure(mirrored, xm, (2, 1, 2))
    np.testing.assert_allclose(b.phi, -a.phi, atol=1e-12)
    assert b.valid.all()
    np.testing.assert_allclose(b.condition, a.condition, rtol=1e-9)

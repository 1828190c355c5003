"""Cartesian stiffness: symmetry, PSD, the geometric term as the Hessian of the spring energy, VIA ratios,
rotation of the base layout."""

import math

import numpy as np
import pytest

from vsmlab.model import DESIGN_IDS, design
from vsmlab.model import VIA
from vsmlab.analysis import actuated_hessians, configure
from vsmlab.model import paper_spring
from vsmlab.analysis import (cartesian_stiffness, det_congruence, joint_stiffness, joint_torque, lndet_2x2,
                              pair_minors, spring_energy)
from vsmlab.analysis import workspace

K_RATIO = (3 * math.pi**2 - 5) / 5


def poses(mech, sol, n=50, seed=0, resolution=61):
    ws = workspace(mech, sol, resolution)
    idx = np.random.default_rng(seed).choice(ws.n_points, size=min(n, ws.n_points), replace=False)
    return ws.points[idx]


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_stiffness_symmetric_positive_semidefinite(design_id):
    mech = design(design_id, 0.4, 0.4, 0.5)
    rng = np.random.default_rng(0)
    for sol in mech.solutions()[:3]:
        cfg = configure(mech, poses(mech, sol), sol)
        k = rng.uniform(0.0, 30.0, (cfg.n_poses, mech.p))
        K = cartesian_stiffness(cfg.A, k)
        np.testing.assert_allclose(K, np.swapaxes(K, 1, 2), atol=1e-12)
        assert np.all(np.linalg.eigvalsh(K) >= -1e-9 * np.abs(K).max())
        # Cauchy-Binet form of the determinant
        pairs, m2 = pair_minors(cfg.A)
        np.testing.assert_allclose(det_congruence(m2, k, pairs), np.linalg.det(K), rtol=1e-9)


def _deflections_and_motors(mech, q, rng):
    """Random spring deflections inside the bounds, and the motor positions that give them at q."""
    gam, motors = [], []
    for j, c in enumerate(mech.actuated):
        gmax = c.joint.spring.gamma_max
        if isinstance(c.joint, VIA):
            g1, g2 = rng.uniform(-0.8, 0.8, 2) * gmax
            gam += [g1, g2]
            motors.append((q[j] - g1, q[j] + g2))  # gamma_1 = q - m_1, gamma_2 = m_2 - q
        else:
            g = rng.uniform(-0.8, 0.8) * gmax
            gam.append(g)
            motors.append((q[j] - g,))
    return np.array(gam), motors


def _energy(mech, x, solution, motors):
    q = configure(mech, x, solution).q_actuated  # (M, p)
    cols = []
    for j, c in enumerate(mech.actuated):
        if isinstance(c.joint, VIA):
            cols += [q[:, j] - motors[j][0], motors[j][1] - q[:, j]]
        else:
            cols.append(q[:, j] - motors[j][0])
    return spring_energy(mech, np.stack(cols, axis=-1))


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_geometric_term_is_hessian_of_spring_energy(design_id):
    """K_x = A^T K_q A + sum tau_j H_j equals d^2 U / dx^2 with the motors held (SPEC section 4)."""
    mech = design(design_id, 0.5, 0.25, 0.5)
    rng = np.random.default_rng(1)
    sol = mech.solutions()[0]
    for x0 in poses(mech, sol, n=5, seed=2):
        cfg = configure(mech, [x0], sol)
        gam, motors = _deflections_and_motors(mech, cfg.q_actuated[0], rng)
        k = joint_stiffness(mech, gam)[None]
        tau = joint_torque(mech, gam)[None]
        K = cartesian_stiffness(cfg.A, k, tau=tau, hessians=actuated_hessians(cfg))[0]
        # force: the gradient of U is A^T tau
        h = 1e-5
        e = np.eye(2)
        grad = np.array([(_energy(mech, [x0 + h * ei], sol, motors) - _energy(mech, [x0 - h * ei], sol, motors))[0]
                         / (2 * h) for ei in e])
        np.testing.assert_allclose(grad, cfg.A[0].T @ tau[0], rtol=1e-6, atol=1e-6)
        hh = 1e-4
        H = np.empty((2, 2))
        for a in range(2):
            for b in range(2):
                f = lambda sa, sb: _energy(mech, [x0 + sa * hh * e[a] + sb * hh * e[b]], sol, motors)[0]
                H[a, b] = (f(1, 1) - f(1, -1) - f(-1, 1) + f(-1, -1)) / (4 * hh * hh)
        np.testing.assert_allclose(K, H, rtol=1e-5, atol=1e-5 * np.abs(K).max())
        # without the geometric term the two differ whenever torques are non-zero
        K0 = cartesian_stiffness(cfg.A, k)[0]
        assert np.abs(K0 - H).max() > 1e-3 * np.abs(H).max()


@pytest.mark.parametrize("design_id, ratio", [("2R^2RR", K_RATIO**2), ("R^2RR+R^RR", K_RATIO)])
@pytest.mark.parametrize("geometry", [(0.5, 0.25, 0.5), (0.4, 0.4, 0.5)])
def test_via_determinant_ratio_is_the_same_everywhere(design_id, ratio, geometry):
    mech = design(design_id, *geometry)
    s = paper_spring()
    k0, k1 = s.stiffness(0.0), s.stiffness(math.pi)
    kmin = np.array([2 * k0 if isinstance(c.joint, VIA) else k0 for c in mech.actuated])
    kmax = np.array([2 * k1 if isinstance(c.joint, VIA) else k0 for c in mech.actuated])
    for sol in mech.solutions():
        cfg = configure(mech, poses(mech, sol, n=200), sol)
        r = np.exp(lndet_2x2(cartesian_stiffness(cfg.A, kmax)) - lndet_2x2(cartesian_stiffness(cfg.A, kmin)))
        np.testing.assert_allclose(r, ratio, rtol=1e-12)


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_rotating_the_base_layout_rotates_K(design_id):
    mech = design(design_id, 0.4, 0.4, 0.5)
    phi = 0.7
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    rotated = mech.transformed(rotation=phi)
    sol = mech.solutions()[1]
    x = poses(mech, sol, n=40)
    k = np.random.default_rng(0).uniform(1.0, 20.0, mech.p)
    K = cartesian_stiffness(configure(mech, x, sol).A, k)
    Kr = cartesian_stiffness(configure(rotated, x @ R.T, sol).A, k)
    np.testing.assert_allclose(Kr, R @ K @ R.T, rtol=1e-9, atol=1e-9 * np.abs(K).max())

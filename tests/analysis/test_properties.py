"""Property-based tests (hypothesis) over random designs, geometries, kinematic solutions and poses.

* ``K_x`` is symmetric positive semi-definite for every feasible preload (and at both extremes);
* the analytic leg Jacobian, ``A = d q_a / d x`` and the Hessians ``d^2 q_a / d x^2`` match central
  finite differences, and the constraint Jacobian inverts ``A``;
* ``max >= min`` and both are finite at every workspace pose;
* the optimum is never beaten by random feasible preloads (and co-contractions) evaluated with the
  public functions only;
* rotating (and mirroring) the base layout rotates ``K_x`` as ``R K R^T`` and leaves ``sv`` and ``wssm``
  unchanged (exactly for quarter turns, within grid error otherwise).

Examples are few and derandomised so the file runs in well under a minute and CI is reproducible.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from vsmlab.model import DESIGN_IDS, design
from vsmlab.model import VIA
from vsmlab.analysis import (
    actuated_hessians,
    configure,
    constraint_jacobian,
    leg_forward_kinematics,
    leg_jacobian,
)
from vsmlab.analysis import wssm
from vsmlab.analysis import stiffness_range
from vsmlab.analysis import preload_space
from vsmlab.analysis import cartesian_stiffness, joint_stiffness, joint_torque, lndet_2x2

FAST = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
SLOW = settings(max_examples=15, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

CANDIDATES = 64  # random poses drawn per example; the valid ones are kept


# --------------------------------------------------------------------------------------------------
# strategies
# --------------------------------------------------------------------------------------------------
@st.composite
def mechanisms(draw, designs=DESIGN_IDS):
    """A paper design with a random geometry and one of its kinematic solutions."""
    design_id = draw(st.sampled_from(designs))
    r = draw(st.floats(0.3, 0.7))
    l = draw(st.floats(0.2, 0.6))
    e = draw(st.floats(0.35, 0.6))
    mech = design(design_id, r=r, l=l, e=e)
    sol = draw(st.sampled_from(mech.solutions()))
    return mech, sol


@st.composite
def configurations(draw, designs=DESIGN_IDS, min_condition=1e-4, max_poses=8):
    """A configuration of valid poses (every leg reaches, condition index >= min_condition)."""
    mech, sol = draw(mechanisms(designs))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    x = mech.centroid + mech.half_width * rng.uniform(-1.0, 1.0, size=(CANDIDATES, 2))
    cfg = configure(mech, x, sol)
    keep = np.flatnonzero(cfg.valid & (cfg.condition >= min_condition))[:max_poses]
    assume(keep.size > 0)
    return cfg.subset(keep)


def rotation(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def assert_spd_symmetric(K, *, definite=True):
    K = np.asarray(K)
    scale = np.max(np.abs(K), axis=(-1, -2), keepdims=True)
    assert np.all(np.abs(K - np.swapaxes(K, -1, -2)) <= 1e-12 * scale)
    w = np.linalg.eigvalsh(K)
    assert np.all(w >= -1e-10 * scale[..., 0]), w
    if definite:
        assert np.all(w > 0), w


def random_feasible_deflections(cfg, space, rng, n):
    """Random spring deflections of ``n`` preloads per pose that satisfy every bound, shape (N, n, n_springs),
    with the joint torques they hold, shape (N, n, p).  Built from the public joint and spring methods only:
    ``tau = tau_0 + N u`` inside the torque capacities, SEA deflection ``s^-1(tau)``, VIA co-contraction
    anywhere in its interval.  A third of the samples lie on the boundary of the feasible set."""
    mech = cfg.mechanism
    N, d = cfg.n_poses, space.dim
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    if d:
        w = rng.normal(size=(N, n, d))
        w /= np.linalg.norm(w, axis=-1, keepdims=True)
        rate = np.abs(np.einsum("npd,nsd->nsp", space.basis, w)) / caps  # torque per unit step / capacity
        t_max = 1.0 / np.max(rate, axis=-1)  # zero load: tau_0 = 0, the set is |N u| <= caps
        frac = rng.random((N, n))
        frac[:, : n // 3] = 1.0
        u = w * (t_max * frac)[..., None]
    else:
        u = np.zeros((N, n, 0))
    tau = space.torques(u)  # (N, n, p)
    tau = np.clip(tau, -caps, caps)  # round-off at the boundary only
    cols = []
    for j, c in enumerate(mech.actuated):
        spring = c.joint.spring
        if isinstance(c.joint, VIA):
            lo, hi = c.joint.cocontraction_interval(tau[..., j])
            lam = rng.random(tau.shape[:2])
            lam[:, : n // 3] = 1.0  # full co-contraction
            g1 = lo + lam * (hi - lo)
            cols += [g1, c.joint.antagonist(tau[..., j], g1)]
        else:
            cols.append(spring.inverse(tau[..., j], clip=True))
    return np.stack(cols, axis=-1), tau


def lndet_of(cfg, deflections):
    """``ln det K_x`` of given deflections, shape (N, S, n_springs) -> (N, S), and the K_x (N, S, 2, 2)."""
    N, S = deflections.shape[:2]
    k = joint_stiffness(cfg.mechanism, deflections)  # (N, S, p)
    A = np.repeat(cfg.A, S, axis=0)
    K = cartesian_stiffness(A, k.reshape(N * S, -1)).reshape(N, S, 2, 2)
    return lndet_2x2(K), K


# --------------------------------------------------------------------------------------------------
# stiffness is symmetric positive (semi-)definite
# --------------------------------------------------------------------------------------------------
@FAST
@given(cfg=configurations(), seed=st.integers(0, 2**16))
def test_stiffness_symmetric_positive_definite(cfg, seed):
    rng = np.random.default_rng(seed)
    space = preload_space(cfg)
    defl, tau = random_feasible_deflections(cfg, space, rng, 12)
    # the deflections hold the torques they were built from, within every bound
    caps = np.array([c.joint.torque_capacity() for c in cfg.mechanism.actuated])
    np.testing.assert_allclose(joint_torque(cfg.mechanism, defl), tau, rtol=1e-9, atol=1e-12 * caps.max())
    gmax = np.array([c.joint.spring.gamma_max for c in cfg.mechanism.actuated
                     for _ in range(c.joint.n_springs)])
    assert np.all(np.abs(defl) <= gmax * (1 + 1e-12))
    _, K = lndet_of(cfg, defl)
    assert_spd_symmetric(K)  # valid poses: A has rank 2 and every k > 0
    res = stiffness_range(cfg)
    assert_spd_symmetric(res.minimum.K)
    assert_spd_symmetric(res.maximum.K)


@SLOW
@given(cfg=configurations(max_poses=2), fx=st.floats(-3, 3), fy=st.floats(-3, 3))
def test_geometric_stiffness_is_symmetric(cfg, fx, fy):
    res = stiffness_range(cfg, load=(fx, fy), geometric=True, starts=1)
    for ext in (res.minimum, res.maximum):
        K = ext.K[res.feasible]
        assert np.allclose(K, np.swapaxes(K, -1, -2), rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(K), initial=0)))


# --------------------------------------------------------------------------------------------------
# analytic Jacobians against central finite differences
# --------------------------------------------------------------------------------------------------
@settings(max_examples=200, deadline=None, derandomize=True)
@given(bx=st.floats(-1, 1), by=st.floats(-1, 1), r=st.floats(0.1, 1.0), l=st.floats(0.1, 1.0),
       theta=st.floats(-math.pi, math.pi), phi=st.floats(-math.pi, math.pi))
def test_leg_jacobian_matches_finite_differences(bx, by, r, l, theta, phi):
    h = 1e-6
    J = leg_jacobian(r, l, theta, phi)
    fd = np.empty((2, 2))
    for k, (dt, dp) in enumerate(((h, 0.0), (0.0, h))):
        xp, _ = leg_forward_kinematics((bx, by), r, l, theta + dt, phi + dp)
        xm, _ = leg_forward_kinematics((bx, by), r, l, theta - dt, phi - dp)
        fd[:, k] = (xp - xm) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=1e-8 * (r + l))
    assert math.isclose(np.linalg.det(J), r * l * math.sin(phi), abs_tol=1e-12 * (r + l) ** 2)


def _wrapped(dq):
    return np.angle(np.exp(1j * dq))


@FAST
@given(cfg=configurations(min_condition=1e-2, max_poses=4))
def test_A_and_hessians_match_finite_differences(cfg):
    mech, sol = cfg.mechanism, cfg.solution
    x = cfg.x
    h = 1e-6
    q = cfg.q_actuated
    # stay clear of the reach boundaries, where the central difference would leave the workspace
    dist = np.linalg.norm(x[:, None, :] - mech.bases[None], axis=-1)
    margin = np.minimum(dist - np.abs(mech.r - mech.l), mech.r + mech.l - dist).min(axis=1)
    keep = margin > 1e-3
    assume(keep.any())
    A_fd = np.empty_like(cfg.A)
    H_fd = np.empty(cfg.A.shape + (2,))
    for b in range(2):
        step = np.zeros(2)
        step[b] = h
        plus = configure(mech, x + step, sol)
        minus = configure(mech, x - step, sol)
        A_fd[..., b] = _wrapped(plus.q_actuated - minus.q_actuated) / (2 * h)
        H_fd[..., b] = (plus.A - minus.A) / (2 * h)  # H_fd[n, j, a, b] = d A_ja / d x_b
    scale = np.max(np.abs(cfg.A), axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(cfg.A[keep], A_fd[keep], rtol=0, atol=(1e-5 * scale)[keep].max())
    H = actuated_hessians(cfg)
    assert np.allclose(H, np.swapaxes(H, -1, -2), atol=1e-9 * np.max(np.abs(H)))
    hscale = np.max(np.abs(H), axis=(1, 2, 3), keepdims=True)
    err = np.abs(H - H_fd).max(axis=(1, 2, 3))
    assert np.all(err[keep] <= 1e-4 * hscale[keep, 0, 0, 0] + 1e-6), err[keep]
    assert np.all(np.isfinite(q))


@FAST
@given(cfg=configurations(min_condition=1e-3))
def test_constraint_jacobian_inverts_A(cfg):
    J = constraint_jacobian(cfg)
    eye = np.einsum("nip,npj->nij", J, cfg.A)
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(2), eye.shape), atol=1e-8)


# --------------------------------------------------------------------------------------------------
# the stiffness range
# --------------------------------------------------------------------------------------------------
@FAST
@given(cfg=configurations(), space=st.sampled_from(["consistent", "paper"]))
def test_range_is_ordered_and_finite_inside_the_workspace(cfg, space):
    res = stiffness_range(cfg, space=space)
    assert res.feasible.all()
    for ext in (res.minimum, res.maximum):
        assert np.all(np.isfinite(ext.lndet)) and np.all(np.isfinite(ext.K))
        assert np.all(np.isfinite(ext.torque)) and np.all(np.isfinite(ext.deflection))
    assert np.all(res.maximum.lndet >= res.minimum.lndet - 1e-9)
    assert np.all(res.sv >= -1e-9) and np.all(np.isfinite(res.sv))


@FAST
@given(cfg=configurations(), seed=st.integers(0, 2**16))
def test_optimum_is_never_beaten_by_random_feasible_preloads(cfg, seed):
    rng = np.random.default_rng(seed)
    res = stiffness_range(cfg)
    space = preload_space(cfg)
    defl, _ = random_feasible_deflections(cfg, space, rng, 300)
    ld, _ = lndet_of(cfg, defl)
    best, worst = ld.max(axis=1), ld.min(axis=1)
    assert np.all(best <= res.maximum.lndet + 1e-9), (best - res.maximum.lndet).max()
    assert np.all(worst >= res.minimum.lndet - 1e-9), (res.minimum.lndet - worst).max()
    # and the reported extremes are themselves feasible preloads with the reported ln det
    for ext in (res.minimum, res.maximum):
        ld_ext, K_ext = lndet_of(cfg, ext.deflection[:, None, :])
        np.testing.assert_allclose(ld_ext[:, 0], ext.lndet, atol=1e-9)
        np.testing.assert_allclose(K_ext[:, 0], ext.K, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(joint_torque(cfg.mechanism, ext.deflection), ext.torque, rtol=1e-9, atol=1e-8)


@SLOW
@given(cfg=configurations(designs=("R^R^R+R^RR", "3R^RR", "R^2RR+R^RR"), max_poses=2),
       fx=st.floats(-4, 4), fy=st.floats(-4, 4), seed=st.integers(0, 2**16))
def test_loaded_optimum_is_never_beaten_by_random_feasible_preloads(cfg, fx, fy, seed):
    """With a load the general path (SLSQP, several starts) must still beat every random feasible preload."""
    rng = np.random.default_rng(seed)
    load = np.array([fx, fy])
    res = stiffness_range(cfg, load=load)
    space = preload_space(cfg, load=load)
    mech = cfg.mechanism
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    n = 400
    u = rng.uniform(-1.0, 1.0, size=(cfg.n_poses, n, space.dim)) * np.sum(caps)
    tau = space.torques(u)
    inside = np.all(np.abs(tau) <= caps, axis=-1)  # (N, n)
    cols = []
    for j, c in enumerate(mech.actuated):
        tj = np.clip(tau[..., j], -caps[j], caps[j])
        if isinstance(c.joint, VIA):
            lo, hi = c.joint.cocontraction_interval(tj)
            g1 = lo + rng.random(tj.shape) * (hi - lo)
            cols += [g1, c.joint.antagonist(tj, g1)]
        else:
            cols.append(c.joint.spring.inverse(tj, clip=True))
    ld, _ = lndet_of(cfg, np.stack(cols, axis=-1))
    for i in range(cfg.n_poses):
        if not inside[i].any():
            continue
        assert res.feasible[i]
        assert ld[i, inside[i]].max() <= res.maximum.lndet[i] + 1e-6
        assert ld[i, inside[i]].min() >= res.minimum.lndet[i] - 1e-6
        np.testing.assert_allclose(res.maximum.residual_force[i], 0.0, atol=1e-8 * max(1.0, np.abs(load).max()))


# --------------------------------------------------------------------------------------------------
# rotating and mirroring the base layout
# --------------------------------------------------------------------------------------------------
@FAST
@given(cfg=configurations(min_condition=1e-3), angle=st.floats(-math.pi, math.pi))
def test_rotating_the_bases_rotates_K(cfg, angle):
    mech, sol = cfg.mechanism, cfg.solution
    R = rotation(angle)
    turned = configure(mech.transformed(rotation=angle), cfg.x @ R.T, sol)
    assert turned.valid.all()
    np.testing.assert_allclose(turned.condition, cfg.condition, rtol=1e-6, atol=1e-10)
    a, b = stiffness_range(cfg), stiffness_range(turned)
    np.testing.assert_allclose(b.sv, a.sv, atol=1e-7)
    for ea, eb in ((a.minimum, b.minimum), (a.maximum, b.maximum)):
        np.testing.assert_allclose(eb.lndet, ea.lndet, atol=1e-7)
        scale = np.max(np.abs(ea.K), axis=(1, 2), keepdims=True)
        RKR = np.einsum("ij,njk,lk->nil", R, ea.K, R)
        assert np.all(np.abs(eb.K - RKR) <= 1e-6 * scale), np.max(np.abs(eb.K - RKR) / scale)


@FAST
@given(cfg=configurations(min_condition=1e-3))
def test_mirroring_the_bases_mirrors_K_and_flips_the_solution(cfg):
    mech, sol = cfg.mechanism, cfg.solution
    M = np.diag([1.0, -1.0])
    flipped = tuple(3 - s for s in sol)
    mirrored = configure(mech.transformed(mirror=True), cfg.x @ M, flipped)
    assert mirrored.valid.all()
    a, b = stiffness_range(cfg), stiffness_range(mirrored)
    np.testing.assert_allclose(b.sv, a.sv, atol=1e-7)
    np.testing.assert_allclose(b.minimum.K, M @ a.minimum.K @ M, rtol=0, atol=1e-7 * np.max(np.abs(a.minimum.K)))


@settings(max_examples=10, deadline=None, derandomize=True)
@given(case=mechanisms(), quarter=st.integers(1, 3))
def test_quarter_turn_leaves_wssm_unchanged(case, quarter):
    """A quarter turn maps the grid (centred on the bases' centroid at the origin) onto itself: wssm is the
    same up to round-off (a boundary point may flip, so the point count may differ by a handful)."""
    mech, sol = case
    base = wssm(mech, sol, resolution=41)
    turned = wssm(mech.transformed(rotation=quarter * math.pi / 2), sol, resolution=41)
    assume(base.points > 20)
    assert abs(turned.points - base.points) <= 4
    assert turned.wssm == pytest.approx(base.wssm, abs=0.02 if turned.points != base.points else 1e-7)


@settings(max_examples=10, deadline=None, derandomize=True)
@given(case=mechanisms(), angle=st.floats(0.05, 2 * math.pi - 0.05))
def test_any_rotation_leaves_wssm_unchanged_within_grid_error(case, angle):
    """An arbitrary rotation moves the grid relative to the workspace, so wssm changes by the grid error.
    The grid error of each layout is estimated by refining its grid (N = 81 -> 161); the two layouts must
    agree within twice the sum of those estimates (plus 0.01): a frame-dependent step (a grid or a filter
    tied to the axes) would make them converge to different values."""
    mech, sol = case
    turned_mech = mech.transformed(rotation=angle)
    coarse = [wssm(m, sol, resolution=81) for m in (mech, turned_mech)]
    assume(min(c.points for c in coarse) > 100)
    fine = [wssm(m, sol, resolution=161) for m in (mech, turned_mech)]
    grid_error = sum(abs(c.wssm - f.wssm) for c, f in zip(coarse, fine))
    assert abs(coarse[1].wssm - coarse[0].wssm) <= 2 * grid_error + 0.01
    assert abs(fine[1].wssm - fine[0].wssm) <= 2 * grid_error + 0.01
    assert fine[1].area == pytest.approx(fine[0].area, rel=0.05)

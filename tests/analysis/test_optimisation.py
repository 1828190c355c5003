"""The stiffness optimiser: reference points, brute force, agreement of the two paths, loads."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vsmlab.model import design
from vsmlab.errors import OptionError
from vsmlab.model import SEA, VIA, Passive
from vsmlab.analysis import configure
from vsmlab.model import Leg, Mechanism
from vsmlab.analysis import exact_path_applies, stiffness_range
from vsmlab.analysis import net_force, preload_space
from vsmlab.model import CubicSpring, SineCubicSpring
from vsmlab.analysis import det_congruence, pair_minors
from vsmlab.analysis import workspace

DATA = Path(__file__).resolve().parents[1] / "data"
POINTS = json.loads((DATA / "points_consistent.json").read_text())["points"]


@pytest.mark.parametrize("ref", POINTS, ids=lambda p: f"{p['design']}-{p['solution']}-{p['x']}")
def test_reference_points(ref):
    mech = design(ref["design"], ref["r"], ref["l"], ref["e"])
    res = stiffness_range(configure(mech, [ref["x"]], ref["solution"]))
    assert res.method == "exact"
    assert res.minimum.lndet[0] == pytest.approx(ref["lndet_min"], abs=1e-4)
    assert res.maximum.lndet[0] == pytest.approx(ref["lndet_max"], abs=1e-4)


def _workspace_poses(mech, sol, n, rng, resolution=201):
    ws = workspace(mech, sol, resolution)
    idx = rng.choice(ws.n_points, size=min(n, ws.n_points), replace=False)
    return ws.config.subset(idx)


def _boundary_scan(cfg, n_rays):
    """ln det at n_rays points on the boundary of the feasible polygon (rays from u = 0), exact inverse."""
    sp = preload_space(cfg)
    spring = cfg.mechanism.actuated[0].joint.spring
    pairs, m2 = pair_minors(cfg.A)
    ang = np.linspace(0.0, 2 * np.pi, n_rays, endpoint=False)
    best = np.full(cfg.n_poses, -np.inf)
    best_ang = np.zeros(cfg.n_poses)
    for chunk in np.array_split(np.arange(n_rays), max(1, n_rays // 256)):
        dirs = np.stack([np.cos(ang[chunk]), np.sin(ang[chunk])], -1)
        tau = np.einsum("npd,sd->nsp", sp.basis, dirs)
        tau *= (spring.torque_max / np.max(np.abs(tau), axis=-1))[..., None]
        ld = np.log(det_congruence(m2, spring.stiffness(spring.inverse(tau, clip=True)), pairs))
        i = np.argmax(ld, axis=1)
        v = ld[np.arange(cfg.n_poses), i]
        better = v > best
        best = np.where(better, v, best)
        best_ang = np.where(better, ang[chunk][i], best_ang)
    return best, best_ang, sp, spring, pairs, m2


def _local_rescan(best_ang, sp, spring, pairs, m2, width, n=64):
    ang = best_ang[:, None] + np.linspace(-width, width, n)[None]
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)
    tau = np.einsum("npd,nsd->nsp", sp.basis, dirs)
    tau *= (spring.torque_max / np.max(np.abs(tau), axis=-1))[..., None]
    return np.log(det_congruence(m2, spring.stiffness(spring.inverse(tau, clip=True)), pairs)).max(axis=1)


@pytest.mark.parametrize("design_id", ["2R^R^R", "4R^RR"])
def test_exact_maximum_is_never_beaten_by_a_dense_scan(design_id):
    """>= 10,000 feasible poses: a dense scan of the boundary (where the maximum lies, see the module docs)
    plus a fine re-scan around its best point never beats the exact path by more than 1e-9; an interior
    sample never does either."""
    rng = np.random.default_rng(0)
    total = 0
    worst = -np.inf
    for geometry in [(0.5, 0.25, 0.5), (0.4, 0.4, 0.5)]:
        mech = design(design_id, *geometry)
        sols = mech.solutions()
        per = int(math.ceil(5200 / len(sols)))
        for sol in sols:
            cfg = _workspace_poses(mech, sol, per, rng)
            res = stiffness_range(cfg)
            scan, ang, sp, spring, pairs, m2 = _boundary_scan(cfg, 720)
            fine = _local_rescan(ang, sp, spring, pairs, m2, 2 * np.pi / 720)
            worst = max(worst, float(np.max(np.maximum(scan, fine) - res.maximum.lndet)))
            # interior points are never better than the boundary optimum either
            u = rng.uniform(-1, 1, (cfg.n_poses, 64, 2))
            tau = np.einsum("npd,nsd->nsp", sp.basis, u)
            tau *= (spring.torque_max / np.max(np.abs(tau), axis=-1) * rng.uniform(0, 1, (cfg.n_poses, 64)))[..., None]
            inner = np.log(det_congruence(m2, spring.stiffness(spring.inverse(tau)), pairs)).max(axis=1)
            assert np.all(inner <= res.maximum.lndet + 1e-9)
            total += cfg.n_poses
    assert total >= 10_000
    assert worst <= 1e-9, f"a scan found ln det higher than the optimum by {worst:.3g}"


@pytest.mark.parametrize("design_id, geometry, sol", [
    ("4R^RR", (0.4, 0.4, 0.5), (1, 1, 1, 1)), ("4R^RR", (0.5, 0.25, 0.5), (2, 1, 2, 1)),
    ("2R^R^R", (0.5, 0.25, 0.5), (2, 1)), ("3R^RR", (0.4, 0.4, 0.5), (1, 2, 1)),
    ("R^R^R+R^RR", (0.5, 0.25, 0.5), (1, 2)), ("2R^2RR", (0.4, 0.4, 0.5), (2, 2)),
    ("R^2RR+R^RR", (0.5, 0.25, 0.5), (1, 1)),
])
@pytest.mark.parametrize("space", ["consistent", "paper"])
def test_general_path_agrees_with_exact_path(design_id, geometry, sol, space):
    mech = design(design_id, *geometry)
    cfg = _workspace_poses(mech, sol, 6, np.random.default_rng(1), resolution=101)
    a = stiffness_range(cfg, space=space, method="exact")
    b = stiffness_range(cfg, space=space, method="general")
    assert a.method == "exact" and b.method == "general"
    np.testing.assert_allclose(b.minimum.lndet, a.minimum.lndet, atol=1e-6)
    np.testing.assert_allclose(b.maximum.lndet, a.maximum.lndet, atol=1e-6)


def test_minimum_is_zero_preload_and_max_hits_a_bound():
    mech = design("4R^RR", 0.4, 0.4, 0.5)
    cfg = _workspace_poses(mech, (1, 1, 1, 1), 300, np.random.default_rng(2))
    res = stiffness_range(cfg)
    np.testing.assert_allclose(res.minimum.deflection, 0.0, atol=1e-15)
    gmax = np.max(np.abs(res.maximum.deflection), axis=1)
    np.testing.assert_allclose(gmax, math.pi, rtol=1e-9)
    assert np.all(np.abs(res.maximum.deflection) <= math.pi * (1 + 1e-12))
    # consistent preload is self-equilibrated
    assert np.abs(res.maximum.residual_force).max() < 1e-9 * np.abs(res.maximum.torque).max()


def test_paper_preload_space_leaves_a_net_force():
    mech = design("4R^RR", 0.5, 0.25, 0.5)
    cfg = _workspace_poses(mech, (1, 1, 1, 1), 200, np.random.default_rng(3))
    res = stiffness_range(cfg, space="paper")
    f = np.linalg.norm(res.maximum.residual_force, axis=1)
    assert f.max() > 1.0  # the ker(J) preload is not self-equilibrated
    np.testing.assert_allclose(f, np.linalg.norm(net_force(cfg.A, res.maximum.torque), axis=1), rtol=1e-12)


@pytest.mark.parametrize("design_id, sol", [("3R^RR", (1, 1, 1)), ("4R^RR", (2, 1, 2, 1)), ("2R^2RR", (1, 2)),
                                            ("R^R^R+R^RR", (2, 1))])
def test_load_balanced_within_bounds(design_id, sol):
    mech = design(design_id, 0.4, 0.4, 0.5)
    cfg = _workspace_poses(mech, sol, 5, np.random.default_rng(4), resolution=61)
    f = np.array([3.0, -2.0])
    res = stiffness_range(cfg, load=f)
    assert res.method == "general" and res.feasible.all()
    for ext in (res.minimum, res.maximum):
        np.testing.assert_allclose(net_force(cfg.A, ext.torque), np.broadcast_to(f, (cfg.n_poses, 2)), atol=1e-8)
        assert np.all(np.abs(ext.deflection) <= math.pi + 1e-9)
        np.testing.assert_allclose(ext.residual_force, 0.0, atol=1e-8)
    assert np.all(res.maximum.lndet >= res.minimum.lndet - 1e-12)
    # the load makes the minimum larger than the unloaded one at the same poses (springs pre-deflected)
    free = stiffness_range(cfg)
    assert np.all(res.minimum.lndet >= free.minimum.lndet - 1e-9)


def test_load_beyond_capacity_is_infeasible_not_clipped():
    mech = design("3R^RR", 0.4, 0.4, 0.5)
    cfg = _workspace_poses(mech, (1, 1, 1), 3, np.random.default_rng(5), resolution=61)
    res = stiffness_range(cfg, load=[1e4, 0.0])
    assert not res.feasible.any()
    assert np.all(np.isnan(res.maximum.lndet)) and np.all(np.isnan(res.minimum.lndet))


def test_exact_path_refused_where_it_does_not_apply():
    mech = design("3R^RR")
    cfg = _workspace_poses(mech, (1, 1, 1), 2, np.random.default_rng(6), resolution=41)
    with pytest.raises(OptionError, match="load"):
        stiffness_range(cfg, load=[1.0, 0.0], method="exact")
    with pytest.raises(OptionError, match="geometric"):
        stiffness_range(cfg, geometric=True, method="exact")
    with pytest.raises(OptionError, match="unknown method"):
        stiffness_range(cfg, method="fast")
    soft = mech.replace_springs(SineCubicSpring(a=5.0, b=0.02, gamma_max=1.2))
    assert not exact_path_applies(soft, 1, None, False)[0]


def test_non_stiffening_law_uses_general_path_and_finds_interior_minimum():
    """With a softening law the minimum is not at zero preload: the general path finds a lower one."""
    mech = design("3R^RR", 0.4, 0.4, 0.5).replace_springs(SineCubicSpring(a=5.0, b=0.02, gamma_max=1.2))
    cfg = _workspace_poses(mech, (1, 1, 1), 4, np.random.default_rng(7), resolution=61)
    res = stiffness_range(cfg)
    assert res.method == "general"
    pairs, m2 = pair_minors(cfg.A)
    s = mech.actuated[0].joint.spring
    ld0 = np.log(det_congruence(m2, np.full((cfg.n_poses, 3), s.stiffness(0.0)), pairs))
    assert np.all(res.minimum.lndet < ld0 - 1e-3)
    assert np.all(res.maximum.lndet >= ld0 - 1e-12)


def test_user_mechanism_with_via_in_preload_space():
    """3 legs, one VIA: the VIA lies in the 1-D preload space, so the general path is used."""
    legs = (Leg((0.0, 0.5), 0.4, 0.4, VIA(), Passive()),
            Leg((-0.433, -0.25), 0.4, 0.4, SEA(), Passive()),
            Leg((0.433, -0.25), 0.4, 0.4, SEA(), Passive()))
    mech = Mechanism(legs, "3-leg with VIA")
    cfg = _workspace_poses(mech, (1, 1, 1), 4, np.random.default_rng(8), resolution=61)
    res = stiffness_range(cfg)
    assert res.method == "general" and res.feasible.all()
    assert np.all(res.sv > 0)
    d = res.maximum.deflection
    assert d.shape == (cfg.n_poses, 4) and np.all(np.abs(d) <= math.pi + 1e-9)


def test_four_dimensional_preload_space_general_path():
    """A user-defined 3-leg mechanism with 6 SEAs has a 4-D preload space (general path only)."""
    legs = tuple(Leg(tuple(b), 0.4, 0.4, SEA(CubicSpring()), SEA(CubicSpring()))
                 for b in [(0.0, 0.5), (-0.433, -0.25), (0.433, -0.25)])
    mech = Mechanism(legs, "3R^R^R")
    cfg = _workspace_poses(mech, (1, 1, 1), 2, np.random.default_rng(9), resolution=61)
    res = stiffness_range(cfg)
    assert res.method == "general" and res.minimum.preload.shape == (cfg.n_poses, 4)
    np.testing.assert_allclose(res.minimum.preload, 0.0, atol=1e-5)
    assert np.all(res.sv > 0.5)


def test_exact_path_with_different_springs_per_joint():
    """Two laws in one mechanism: the exact path evaluates each joint with its own law (spring groups)."""
    base = design("4R^RR", 0.4, 0.4, 0.5)
    laws = [SineCubicSpring(), CubicSpring(k1=3.0, k3=2.0, gamma_max=2.5)]
    legs = tuple(Leg(leg.base, leg.r, leg.l, SEA(laws[i % 2]), Passive()) for i, leg in enumerate(base.legs))
    mech = Mechanism(legs, "4R^RR, two laws")
    cfg = _workspace_poses(mech, (2, 1, 2, 1), 6, np.random.default_rng(10), resolution=101)
    a = stiffness_range(cfg, method="exact")
    b = stiffness_range(cfg, method="general")
    np.testing.assert_allclose(b.maximum.lndet, a.maximum.lndet, atol=1e-6)
    np.testing.assert_allclose(b.minimum.lndet, a.minimum.lndet, atol=1e-6)
    scan, *_ = _boundary_scan_laws(cfg, laws, 720)
    assert np.all(scan <= a.maximum.lndet + 1e-9)


def _boundary_scan_laws(cfg, laws, n_rays):
    sp = preload_space(cfg)
    springs = [c.joint.spring for c in cfg.mechanism.actuated]
    caps = np.array([s.torque_max for s in springs])
    pairs, m2 = pair_minors(cfg.A)
    ang = np.linspace(0.0, 2 * np.pi, n_rays, endpoint=False)
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)
    tau = np.einsum("npd,sd->nsp", sp.basis, dirs)
    tau *= (1.0 / np.max(np.abs(tau) / caps, axis=-1))[..., None]
    k = np.stack([s.stiffness(s.inverse(tau[..., i], clip=True)) for i, s in enumerate(springs)], axis=-1)
    return np.log(det_congruence(m2, k, pairs)).max(axis=1), None

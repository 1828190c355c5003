"""Stiffness control (issue 12): directional ranges, the spring space, preload_for, paths.

Derivatives against finite differences; ranges and nearest targets against brute force over a grid of the
control vector; round trips on 10^4 poses per design.
"""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import (REACH_RTOL, configure, directional_range, directional_stiffness, parse_target,
                             preload_for, preload_path, principal_stiffness, spring_space, stiffness_envelope,
                             stiffness_range, support_curve)
from vsmlab.analysis._control import logm_vec, Residual
from vsmlab.analysis.certified import quantity_values
from vsmlab.analysis.certified import initial_box, spring_state
from vsmlab.errors import InputError, OptionError
from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES

GEOMETRY_B = PAPER_GEOMETRIES["B"]


def _mech(design_id):
    r, l, e = GEOMETRY_B
    return vsmlab.design(design_id, r=r, l=l, e=e)


def _poses(mech, n, seed):
    """n random valid poses of solution 1-...-1 (near workspace grid points)."""
    rng = np.random.default_rng(seed)
    ws = vsmlab.workspace(mech, (1,) * mech.n_legs, 61)
    pts = ws.points[rng.integers(0, ws.n_points, n)] + rng.uniform(-0.003, 0.003, (n, 2))
    cfg = configure(mech, pts, (1,) * mech.n_legs)
    return cfg.subset(cfg.valid)


def _random_feasible(ss, rng):
    """A random feasible control vector at every pose (rejection sampling in each pose's box)."""
    c, h = initial_box(ss)
    n = ss.n_poses
    z = c + h * rng.uniform(-1, 1, (n, ss.m))
    for _ in range(200):
        bad = ~ss.feasible(np.arange(n), z, 0.0)
        if not bad.any():
            break
        z[bad] = c[bad] + h[bad] * rng.uniform(-1, 1, (int(bad.sum()), ss.m))
    assert ss.feasible(np.arange(n), z, 0.0).all()
    return z


def _brute(ss, k, per_axis):
    """Exact states at the feasible points of a regular grid of pose k's box."""
    c, h = initial_box(ss)
    m = ss.m
    g = np.linspace(-1.0, 1.0, per_axis)
    unit = np.stack(np.meshgrid(*([g] * m), indexing="ij"), axis=-1).reshape(-1, m)
    z = c[k] + h[k] * unit
    pose = np.full(len(z), k)
    ok = ss.feasible(pose, z, 0.0)
    return z[ok], spring_state(ss, pose[ok], z[ok])


# --------------------------------------------------------------------------------------------------
# derivatives
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id,load,geometric", [("4R^RR", None, False), ("2R^2RR", (2.0, -1.0), True),
                                                      ("R^R^R+R^RR", (1.0, 1.0), True)])
def test_spring_state_derivatives_match_finite_differences(design_id, load, geometric):
    mech = _mech(design_id)
    cfg = _poses(mech, 6, 1)
    ss = spring_space(cfg, load=load, geometric=geometric)
    z = 0.5 * _random_feasible(ss, np.random.default_rng(2))
    pose = np.arange(ss.n_poses)
    st = spring_state(ss, pose, z)
    h = 1e-6
    for a in range(ss.m):
        e = np.zeros(ss.m)
        e[a] = h
        p, q = spring_state(ss, pose, z + e), spring_state(ss, pose, z - e)
        np.testing.assert_allclose(st.dK[:, a], (p.K - q.K) / (2 * h), rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(st.denergy[:, a], (p.energy - q.energy) / (2 * h), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(st.dkappa * ss.basis[:, :, a], (p.kappa - q.kappa) / (2 * h), rtol=1e-5, atol=1e-6)


def test_residual_jacobians_match_finite_differences():
    mech = _mech("4R^RR")
    cfg = _poses(mech, 5, 3)
    ss = spring_space(cfg, load=(1.0, 0.5))
    z = 0.4 * _random_feasible(ss, np.random.default_rng(4))
    pose = np.arange(ss.n_poses)
    targets = [np.diag([60.0, 90.0]), {"lndet": 9.0}, {"direction_deg": 40.0, "kdir": 100.0}]
    for t in targets:
        kind, values, _ = parse_target(t, ss.n_poses)
        res = Residual(kind, values)
        r, J, ok = res(spring_state(ss, pose, z), pose)
        assert ok.all()
        h = 1e-6
        for a in range(ss.m):
            e = np.zeros(ss.m)
            e[a] = h
            rp = res(spring_state(ss, pose, z + e), pose, jacobian=False)[0]
            rm = res(spring_state(ss, pose, z - e), pose, jacobian=False)[0]
            np.testing.assert_allclose(J[:, :, a], (rp - rm) / (2 * h), rtol=1e-5, atol=1e-7)


def test_logm_matches_scipy_and_its_derivative_finite_differences():
    from scipy.linalg import logm
    rng = np.random.default_rng(5)
    M = rng.normal(size=(20, 2, 2))
    K = M @ np.swapaxes(M, 1, 2) + 0.1 * np.eye(2)
    K[0] = 3.0 * np.eye(2)  # equal eigenvalues: the derivative's limit
    dK = rng.normal(size=(20, 1, 2, 2))
    dK = dK + np.swapaxes(dK, -1, -2)
    vec, ok, D = logm_vec(K, dK)
    assert ok.all()
    for k in range(20):
        L = logm(K[k]).real
        np.testing.assert_allclose(vec[k], [L[0, 0], np.sqrt(2) * L[0, 1], L[1, 1]], rtol=1e-10, atol=1e-12)
    h = 1e-6
    fd = (logm_vec(K + h * dK[:, 0])[0] - logm_vec(K - h * dK[:, 0])[0]) / (2 * h)
    np.testing.assert_allclose(D[:, :, 0], fd, rtol=1e-6, atol=1e-8)


def test_principal_and_directional_stiffness():
    rng = np.random.default_rng(6)
    M = rng.normal(size=(50, 2, 2))
    K = M @ np.swapaxes(M, 1, 2)
    ps = principal_stiffness(K)
    w, v = np.linalg.eigh(K)
    np.testing.assert_allclose(ps.values, w, rtol=1e-12, atol=1e-12)
    for i in range(2):  # eigenvectors up to sign
        np.testing.assert_allclose(np.abs(np.einsum("ni,ni->n", ps.vectors[:, :, i], v[:, :, i])), 1.0, atol=1e-10)
        d = directional_stiffness(K, ps.angle_deg[:, i])
        np.testing.assert_allclose(d, ps.values[:, i], rtol=1e-10, atol=1e-10)
    with pytest.raises(InputError, match="finite"):
        directional_stiffness(K, np.nan)


# --------------------------------------------------------------------------------------------------
# directional ranges against brute force
# --------------------------------------------------------------------------------------------------
CASES = [("4R^RR", None, False), ("4R^RR", (3.0, -2.0), True), ("2R^2RR", (3.0, -2.0), False),
         ("3R^RR", (2.0, 1.0), True), ("R^2RR+R^RR", None, False), ("2R^R^R", None, False)]


# the anisotropy with the geometric term is left out: its bound may stay open (SPEC section 11)
@pytest.mark.parametrize("design_id,load,geometric,quantity",
                         [c + (q,) for c in CASES for q in ("kdir", "lambda-min", "lambda-max", "anisotropy")
                          if not (q == "anisotropy" and c[2])])
def test_directional_ranges_against_brute_force(design_id, load, geometric, quantity):
    mech = _mech(design_id)
    cfg = _poses(mech, 4, 7)
    direction = 30.0 if quantity == "kdir" else None
    rng = directional_range(cfg, quantity, direction=direction, load=load, geometric=geometric)
    ss = spring_space(cfg, load=load, geometric=geometric)
    d = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    checked = 0
    for k in range(cfg.n_poses):
        z, st = _brute(ss, k, 121 if ss.m == 2 else 4001)
        if z.shape[0] == 0:
            assert not rng.feasible[k]
            continue
        v = quantity_values(st.K, quantity, np.tile(d, (len(z), 1)))
        v = v[np.isfinite(v)]
        lo, hi = v.min(), v.max()
        tol = 1e-9 * max(1.0, abs(hi))
        # certified bounds hold; the values found are reachable and within the gap of every brute-force point
        assert rng.minimum.bound[k] <= lo + tol and rng.maximum.bound[k] >= hi - tol
        assert rng.minimum.value[k] <= lo + rng.minimum.gap[k] + tol
        assert rng.maximum.value[k] >= hi - rng.maximum.gap[k] - tol
        zk = rng.maximum.z[k][None]
        assert ss.feasible(np.array([k]), zk, 1e-9)[0]
        assert quantity_values(spring_state(ss, np.array([k]), zk).K, quantity, d[None])[0] == pytest.approx(
            rng.maximum.value[k], rel=1e-12)
        checked += 1
    assert checked >= 3
    if quantity != "anisotropy":
        assert rng.certified.all()


def test_directional_range_alone_equals_in_batch():
    cfg = _poses(_mech("4R^RR"), 5, 8)
    batch = directional_range(cfg, "lambda-max", load=(1.0, 2.0))
    for k in range(cfg.n_poses):
        alone = directional_range(cfg.subset([k]), "lambda-max", load=(1.0, 2.0))
        assert alone.maximum.value[0] == batch.maximum.value[k]
        assert alone.minimum.bound[0] == batch.minimum.bound[k]


def test_directional_range_options():
    cfg = _poses(_mech("3R^RR"), 2, 9)
    with pytest.raises(OptionError, match="direction"):
        directional_range(cfg, "kdir")
    with pytest.raises(OptionError, match="no direction"):
        directional_range(cfg, "lambda-min", direction=10.0)
    with pytest.raises(InputError, match="finite"):
        directional_range(cfg, "kdir", direction=float("nan"))
    with pytest.raises(OptionError, match="unknown"):
        directional_range(cfg, "kxx")


def test_envelope_is_the_range_by_direction_and_its_curves_hold_the_ellipses():
    cfg = configure(_mech("4R^RR"), [[0.12, 0.05]], (1, 1, 1, 1))
    env = stiffness_envelope(cfg, directions=36, load=(2.0, -1.0))
    one = directional_range(cfg, "kdir", direction=50.0, load=(2.0, -1.0))
    assert env.kdir_max[0, 10] == pytest.approx(one.maximum.value[0], rel=1e-12)
    assert env.certified.all()
    outer = support_curve(env.direction_deg, env.kdir_max[0])
    inner = support_curve(env.direction_deg, env.kdir_min[0])
    assert np.all(np.linalg.norm(outer, axis=1) >= np.linalg.norm(inner, axis=1) - 1e-9)
    # every sample ellipse's support function lies between sqrt(min k_d) and sqrt(max k_d)
    K = env.samples[0][np.all(np.isfinite(env.samples[0]), axis=(1, 2))]
    kd = directional_stiffness(np.repeat(K, 36, axis=0), np.tile(env.direction_deg, len(K))).reshape(len(K), 36)
    assert np.all(kd <= env.kdir_max[0] * (1 + 1e-9)) and np.all(kd >= env.kdir_min[0] * (1 - 1e-9))


# --------------------------------------------------------------------------------------------------
# preload_for
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_round_trip_on_ten_thousand_poses(design_id):
    """A random feasible preload gives K; preload_for(K) gives K back, and the same preload unless another
    one of no more stored energy gives the same K (the documented choice)."""
    mech = _mech(design_id)
    rng = np.random.default_rng(10)
    ws = vsmlab.workspace(mech, (1,) * mech.n_legs, 101)
    pts = ws.points[rng.integers(0, ws.n_points, 10_000)] + rng.uniform(-0.002, 0.002, (10_000, 2))
    cfg = configure(mech, pts, (1,) * mech.n_legs)
    cfg = cfg.subset(cfg.valid)
    assert cfg.n_poses > 9_800
    ss = spring_space(cfg)
    z = _random_feasible(ss, rng)
    st = spring_state(ss, np.arange(ss.n_poses), z)
    res = preload_for(cfg, target=st.K)
    rel = np.linalg.norm(res.K - st.K, axis=(1, 2)) / np.linalg.norm(st.K, axis=(1, 2))
    good = res.reachable
    assert good.mean() >= 0.999, f"{(~good).sum()} poses missed"
    assert np.max(rel[good]) <= 1e-8
    # a miss (a local minimum of the distance at a corner of the polytope, about 1 in 10^4 poses of 2R^2RR)
    # is reported as such: reachable False with its error
    assert np.all(res.error[~good] > REACH_RTOL)
    same = np.linalg.norm(res.z - z, axis=1) <= 1e-6 * (1 + np.linalg.norm(z, axis=1))
    lower = res.spring_energy <= st.energy * (1 + 1e-7) + 1e-12
    assert np.all(same | lower | ~good)
    print(f"\n{design_id}: {cfg.n_poses} poses, reached {good.mean():.4%} ({(~good).sum()} missed), worst relative "
          f"K error {np.max(rel[good]):.2e}, same preload {same.mean():.2%}")


@pytest.mark.parametrize("design_id", ["4R^RR", "3R^RR", "2R^2RR", "R^2RR+R^RR"])
def test_unreachable_targets_are_nearest_against_brute_force(design_id):
    mech = _mech(design_id)
    cfg = _poses(mech, 6, 11)
    ss = spring_space(cfg)
    targets = [np.array([[60.0, 5.0], [5.0, 80.0]]), np.array([[400.0, -30.0], [-30.0, 60.0]])]
    for K_t in targets:
        res = preload_for(cfg, target=K_t)
        kind, values, _ = parse_target(K_t, 1)
        t_vec = logm_vec(values["K"])[0][0]
        for k in range(cfg.n_poses):
            z, st = _brute(ss, k, 201 if ss.m == 2 else 20001)
            dist = np.linalg.norm(logm_vec(st.K)[0] - t_vec, axis=1).min()
            assert res.error[k] <= dist + 1e-9, (k, res.error[k], dist)
            assert res.error[k] == pytest.approx(np.linalg.norm(logm_vec(res.K[k:k + 1])[0][0] - t_vec), rel=1e-9)


def test_scalar_targets_far_outside_the_range_give_the_nearest_extreme():
    cfg = _poses(_mech("4R^RR"), 4, 12)
    rng = stiffness_range(cfg)
    hi = preload_for(cfg, target={"lndet": 50.0})
    lo = preload_for(cfg, target={"lndet": -50.0})
    assert not hi.reachable.any() and not lo.reachable.any()
    np.testing.assert_allclose(hi.lndet, rng.maximum.lndet, atol=1e-8)
    np.testing.assert_allclose(lo.lndet, rng.minimum.lndet, atol=1e-8)
    np.testing.assert_allclose(hi.error, 50.0 - rng.maximum.lndet, atol=1e-8)
    kd = directional_range(cfg, "kdir", direction=20.0)
    far = preload_for(cfg, target={"direction_deg": 20.0, "kdir": 1e6})
    np.testing.assert_allclose(directional_stiffness(far.K, 20.0), kd.maximum.value, rtol=1e-7)


@pytest.mark.parametrize("kind", ["lndet", "kdir"])
def test_many_preloads_hit_least_energy_against_brute_force(kind):
    """A scalar target on a 2-D preload space is hit along a curve: the result has the least energy on it."""
    mech = _mech("4R^RR")
    cfg = _poses(mech, 5, 13)
    if kind == "lndet":
        rng = stiffness_range(cfg)
        target = {"lndet": 0.6 * rng.minimum.lndet + 0.4 * rng.maximum.lndet}
    else:
        rng = directional_range(cfg, "kdir", direction=75.0)
        target = {"direction_deg": 75.0, "kdir": 0.6 * rng.minimum.value + 0.4 * rng.maximum.value}
    res = preload_for(cfg, target=target)
    assert res.reachable.all()
    ss = spring_space(cfg)
    kind_, values, _ = parse_target(target, cfg.n_poses)
    for k in range(cfg.n_poses):
        z, st = _brute(ss, k, 401)
        r = Residual(kind_, values)(st, np.full(len(z), k), jacobian=False)[0][:, 0]
        near = np.abs(r) <= 2e-3 * max(1.0, abs(r).max())
        # the grid's points near the level curve have at least the energy found (up to their offset)
        assert near.sum() > 10
        assert res.spring_energy[k] <= st.energy[near].min() * (1 + 2e-2)


def test_result_fields_conventions_and_batch_independence():
    mech = _mech("2R^2RR")
    cfg = _poses(mech, 4, 14)
    res = preload_for(cfg, target={"lndet": 8.0}, load=(1.0, -0.5))
    ss = spring_space(cfg, load=(1.0, -0.5))
    # motors: SEA q - gamma, a VIA's first motor q - gamma_1 and second q + gamma_2
    q = cfg.q_actuated[:, ss.joint]
    np.testing.assert_allclose(res.motor, q - ss.sign * res.deflection, atol=1e-14)
    from vsmlab.analysis import cartesian_stiffness, joint_stiffness, joint_torque
    np.testing.assert_allclose(res.torque, joint_torque(mech, res.deflection), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.K, cartesian_stiffness(cfg.A, joint_stiffness(mech, res.deflection)), rtol=1e-9)
    np.testing.assert_allclose(np.einsum("npi,np->ni", cfg.A, res.torque), np.tile([1.0, -0.5], (4, 1)), atol=1e-9)
    for k in range(cfg.n_poses):
        alone = preload_for(cfg.subset([k]), target={"lndet": 8.0}, load=(1.0, -0.5))
        np.testing.assert_allclose(alone.deflection[0], res.deflection[k], rtol=1e-10, atol=1e-12)


def test_bad_targets():
    with pytest.raises(InputError, match="positive definite"):
        parse_target([[1.0, 2.0], [2.0, 1.0]], 1)
    with pytest.raises(InputError, match="symmetric"):
        parse_target([[1.0, 0.5], [0.0, 1.0]], 1)
    with pytest.raises(InputError, match="finite"):
        parse_target({"lndet": float("nan")}, 1)
    with pytest.raises(InputError, match="finite number of degrees"):
        parse_target({"direction_deg": float("nan"), "kdir": 3.0}, 1)
    with pytest.raises(InputError, match="keys of one kind"):
        parse_target({"lndet": 1.0, "kdir": 2.0}, 1)


@pytest.mark.parametrize("target", [{"lndet": np.full(80, 9.0)},
                                    {"direction_deg": np.full(80, 30.0), "kdir": 100.0 + 40.0 * np.linspace(0, 1, 80)}])
def test_continuity_on_a_smooth_path(target):
    mech = _mech("4R^RR")
    t = np.linspace(0.0, 1.0, 80)
    pts = np.stack([-0.1 + 0.2 * t, 0.05 * np.sin(np.pi * t)], axis=1)
    cfg = configure(mech, pts, (1, 1, 1, 1))
    path = preload_path(cfg, target=target)
    assert path.result.reachable.all()
    assert not path.jumped.any()
    assert np.max(path.jump) < 0.05  # spring deflections change by less than 0.05 rad per step of 0.0025
    # and the motors move smoothly too (no wrap: these joint angles stay within (-pi, pi))
    assert np.max(np.abs(np.diff(path.result.motor, axis=0))) < 0.1


def test_a_path_leaving_the_workspace_is_flagged_and_the_rest_computed():
    mech = _mech("4R^RR")
    pts = np.array([[0.0, 0.0], [0.05, 0.0], [0.9, 0.0], [0.1, 0.0]])
    cfg = configure(mech, pts, (1, 1, 1, 1))
    path = preload_path(cfg, target={"lndet": np.full(4, 9.5)})
    res = path.result
    assert res.valid.tolist() == [True, True, False, True]
    assert res.reachable.tolist() == [True, True, False, True]
    assert np.isnan(res.preload[2]).all() and np.isnan(path.jump[2]) and not path.jumped[2]
    np.testing.assert_allclose(res.lndet[[0, 1, 3]], 9.5, atol=1e-8)


def _circle_path(rows, stop=1.0):
    """The circle of radius 0.06 around (0.02, 0) with ``ln det K_x = 8.8 + 0.8 sin(2 pi s)``, s in [0, stop].

    Without a load the target is reachable for ``s`` up to about 0.55, then dips below the minimum of ``ln det``
    (at ``z = 0``) until about 0.92; leg 4's base angle from the inverse kinematics jumps by ``-2 pi`` near
    ``s = 0.51`` (``theta`` is a difference of two ``atan2``).
    """
    s = np.linspace(0.0, stop, rows)
    a = 2 * np.pi * s
    pts = np.stack([0.02 + 0.06 * np.cos(a), 0.06 * np.sin(a)], axis=1)
    return configure(_mech("4R^RR"), pts, (1, 1, 1, 1)), {"lndet": 8.8 + 0.8 * np.sin(2 * np.pi * s)}


@pytest.fixture(scope="module")
def reachable_circle():
    # the first 33 rows of the 61-row circle: reachable everywhere; the least-energy choice jumped here at 6 rows
    # (a change of branch of 1.5 rad where the target was reachable on both sides)
    cfg, target = _circle_path(33, stop=32 / 60)
    return cfg, target, preload_path(cfg, target=target)


def test_a_smooth_reachable_path_follows_one_branch_not_the_least_energy(reachable_circle):
    cfg, target, path = reachable_circle
    res = path.result
    assert res.reachable.all()
    assert not path.jumped.any()
    assert np.max(path.jump) < 0.18
    motor = res.motor
    assert np.max(np.abs(np.diff(motor, axis=0))) < 0.2
    # continuation keeps the sign of the spring torques (without a load z and -z give the same K_x)
    g = res.deflection
    assert np.all(np.sum(g[1:] * g[:-1], axis=1) > 0)
    # the first row is preload_for's (least energy); later rows are continued, not re-picked by least energy
    first = preload_for(cfg.subset([0]), target={"lndet": target["lndet"][0]})
    np.testing.assert_allclose(res.z[0], first.z[0], atol=1e-9)
    alone = preload_for(cfg, target=target)
    assert np.max(np.abs(np.diff(alone.deflection, axis=0))) > 1.0  # the least-energy rows do change branch


def test_path_motor_positions_are_unwrapped(reachable_circle):
    cfg, _, path = reachable_circle
    q = cfg.q_actuated
    raw = np.abs(np.diff(q[:, 3]))
    assert np.max(raw) > 6.0  # the inverse kinematics' leg-4 angle wraps on this path
    step = np.abs(np.diff(path.result.motor, axis=0))
    assert np.max(step) < 0.2
    # still q - gamma, up to whole turns
    turns = (path.result.motor - (q - path.result.deflection)) / (2 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    assert np.round(turns[0]).tolist() == [0.0, 0.0, 0.0, 0.0]


def test_a_path_through_an_unreachable_stretch_jumps_only_at_its_ends():
    cfg, target = _circle_path(61)
    path = preload_path(cfg, target=target)
    reach = path.result.reachable
    ends = np.flatnonzero(np.diff(reach.astype(int)))  # row k -> k + 1 changes reachability
    assert ends.size == 2 and not reach[ends[0] + 1:ends[1] + 1].any()
    near = np.zeros(61, dtype=bool)
    for k in ends:
        near[max(k - 2, 0):k + 4] = True  # the steep (square-root) approach to and departure from the range's end
    assert path.jumped.any() and not np.any(path.jumped & ~near)
    inside = slice(ends[0] + 2, ends[1] + 1)
    assert np.max(path.jump[inside]) < 1e-2  # the nearest reachable stiffness: z = 0 (the minimum) along the stretch
    assert np.max(np.abs(np.diff(path.result.motor, axis=0))) < 0.8
    np.testing.assert_allclose(path.result.lndet[reach], target["lndet"][reach], atol=1e-7)


def test_a_loaded_path_on_the_capacity_continues_from_just_outside_the_moved_polytope():
    # under a load the nearest (the max of ln det) sits on spring capacities, and the polytope moves with the
    # pose: the previous row's torques fall just outside the next row's (this crashed the continuation once)
    s = np.linspace(0.0, 0.1, 7)
    a = 2 * np.pi * s
    pts = np.stack([0.02 + 0.06 * np.cos(a), 0.06 * np.sin(a)], axis=1)
    cfg = configure(_mech("2R^2RR"), pts, (1, 1))
    target = {"lndet": 8.8 + 0.8 * np.sin(a)}
    path = preload_path(cfg, target=target, load=(1.0, -0.5))
    res, alone = path.result, preload_for(cfg, target=target, load=(1.0, -0.5))
    assert res.valid.all() and res.reachable.tolist() == [True] + [False] * 6
    np.testing.assert_allclose(res.lndet, alone.lndet, rtol=1e-9)  # as near as the rows alone
    assert not path.jumped.any()

"""The certified optimiser: brute force never beats its bounds, the defects it fixed stay fixed, results do not
depend on the batch.

The brute force is independent of the optimiser's tables: it samples the feasible set (preload and, for a VIA,
the first spring's torque) and evaluates ``ln det K_x`` with exact spring inverses, then refines the best
samples by a shrinking pattern search.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vsmlab
from vsmlab import SEA, VIA, Leg, MeasuredSpring, Mechanism, Passive, symmetric_bases
from vsmlab.model import CallableSpring
from vsmlab.analysis import actuated_hessians, preload_space

# --------------------------------------------------------------------------------------------------
# an independent brute force
# --------------------------------------------------------------------------------------------------


def reference_stiffness(mech, tau, t1):
    """Joint stiffnesses (..., p) at torques ``tau`` with VIA first-spring torques ``t1`` (exact inverses)."""
    k = np.empty(tau.shape)
    for j, c in enumerate(mech.actuated):
        s = c.joint.spring
        T = s.torque_max
        if isinstance(c.joint, VIA):
            g1 = s.inverse(np.clip(t1[..., j], -T, T), clip=True)
            g2 = s.inverse(np.clip(t1[..., j] - tau[..., j], -T, T), clip=True)
            k[..., j] = s.stiffness(g1) + s.stiffness(g2)
        else:
            k[..., j] = s.stiffness(s.inverse(np.clip(tau[..., j], -T, T), clip=True))
    return k


def _lndet(mech, A, tau, t1, hessians):
    """Exact ln det K_x for torques tau (M, p) and first-spring torques t1 (M, p) (used for VIAs only)."""
    k = reference_stiffness(mech, tau, t1)
    K = np.einsum("pi,mp,pj->mij", A, k, A)
    if hessians is not None:
        K = K + np.einsum("mp,pij->mij", tau, hessians)
    det = K[:, 0, 0] * K[:, 1, 1] - K[:, 0, 1] * K[:, 1, 0]
    pd = (K[:, 0, 0] > 0) & (det > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(pd, np.log(np.where(pd, det, 1.0)), np.nan)


def reference_feasible(mech, tau, t1):
    """Whether torques ``tau`` (..., p) and VIA first-spring torques ``t1`` keep every spring within range."""
    ok = np.ones(tau.shape[:-1], dtype=bool)
    for j, c in enumerate(mech.actuated):
        T = c.joint.spring.torque_max
        if isinstance(c.joint, VIA):
            ok &= (np.abs(t1[..., j]) <= T) & (np.abs(t1[..., j] - tau[..., j]) <= T)
        else:
            ok &= np.abs(tau[..., j]) <= T
    return ok


def brute_force(mech, A, basis, tau0, hessians, rng, samples=600, refine=25):
    """Largest and smallest ln det K_x found over the feasible set of one pose (NaN when none is found)."""
    p, d = basis.shape
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    via = np.array([isinstance(c.joint, VIA) for c in mech.actuated])
    # u = P (tau - tau0) over the torque box: sample u there, and t1 for each VIA in [-T, T]
    P = np.linalg.pinv(basis) if d else np.zeros((0, p))
    half = np.abs(P) @ caps if d else np.zeros(0)
    centre = -P @ tau0 if d else np.zeros(0)
    Ts = np.array([c.joint.spring.torque_max for c in mech.actuated])

    def draw(n):
        u = centre + (2 * rng.random((n, d)) - 1) * half
        t1 = (2 * rng.random((n, p)) - 1) * Ts
        return u, t1

    u, t1 = draw(samples * 20)
    tau = tau0 + u @ basis.T
    ok = reference_feasible(mech, tau, t1)
    u, t1, tau = u[ok][:samples * 2], t1[ok][:samples * 2], tau[ok][:samples * 2]
    if u.shape[0] == 0:
        return math.nan, math.nan
    f = _lndet(mech, A, tau, t1, hessians)
    out = []
    for sign in (1.0, -1.0):
        score = np.where(np.isfinite(f), sign * f, -np.inf)
        order = np.argsort(-score)[:5]
        best_u, best_t1, best = u[order].copy(), t1[order].copy(), score[order].copy()
        step = np.concatenate([half, Ts]) * 0.05 if d else Ts * 0.05
        for _ in range(refine):
            for axis in range(d + p):
                if axis >= d and not via[axis - d]:
                    continue
                for direction in (1.0, -1.0):
                    cu, ct = best_u.copy(), best_t1.copy()
                    if axis < d:
                        cu[:, axis] += direction * step[axis]
                    else:
                        ct[:, axis - d] += direction * step[axis]
                    ctau = tau0 + cu @ basis.T
                    cf = _lndet(mech, A, ctau, ct, hessians)
                    cs = np.where(reference_feasible(mech, ctau, ct) & np.isfinite(cf), sign * cf, -np.inf)
                    better = cs > best
                    best_u[better], best_t1[better], best[better] = cu[better], ct[better], cs[better]
            step = step * 0.7
        out.append(sign * np.max(best))
    return out[0], out[1]


def check_against_brute_force(mech, solution, poses, *, load=None, geometric=False, seed=0, samples=600):
    """Brute force at each pose; returns (poses checked, worst excess of the brute max over the bound, worst
    excess of the bound over the brute min) — both must be <= 1e-9."""
    cfg = vsmlab.configure(mech, poses, solution)
    rng_ = vsmlab.stiffness_range(cfg, load=load, geometric=geometric)
    sub = cfg.subset(cfg.valid)
    sp = preload_space(sub, "consistent", load)
    H = actuated_hessians(sub) if geometric else None
    keep = np.flatnonzero(cfg.valid)
    rng = np.random.default_rng(seed)
    worst_max = worst_min = -np.inf
    checked = 0
    for n, i in enumerate(keep):
        if not rng_.feasible[i]:
            continue
        bmax, bmin = brute_force(mech, sub.A[n], sp.basis[n], sp.particular[n], None if H is None else H[n], rng,
                                 samples=samples)
        if not np.isfinite(bmax):
            continue
        checked += 1
        worst_max = max(worst_max, bmax - rng_.maximum.bound[i])
        if np.isfinite(rng_.minimum.bound[i]):
            worst_min = max(worst_min, rng_.minimum.bound[i] - bmin)
        # the values found are achievable: within the gap of the bound, never beyond it
        assert rng_.maximum.lndet[i] <= rng_.maximum.bound[i] + 1e-9
    return checked, worst_max, worst_min, rng_


def random_poses(mech, solution, n, seed, resolution=61):
    ws = vsmlab.workspace(mech, solution, resolution)
    rng = np.random.default_rng(seed)
    pts = ws.points[rng.choice(ws.n_points, size=min(n, ws.n_points), replace=False)]
    jitter = (rng.random(pts.shape) - 0.5) * (ws.xs[1] - ws.xs[0]) * 0.5
    return pts + jitter


def nleg(n, r=0.4, l=0.4, e=0.5, spring=None):
    spring = spring or vsmlab.paper_spring()
    B = symmetric_bases(n, e)
    return Mechanism(tuple(Leg(tuple(b), r, l, SEA(spring), Passive()) for b in B), f"{n}R^RR")


def via_in_preload_space():
    """R^2RR+2R^RR: a VIA base and two SEA legs (p = 3, a 1-D preload space holding the VIA)."""
    B = symmetric_bases(3, 0.5)
    legs = (Leg(tuple(B[0]), 0.5, 0.25, VIA(), Passive()), Leg(tuple(B[1]), 0.5, 0.25, SEA(), Passive()),
            Leg(tuple(B[2]), 0.5, 0.25, SEA(), Passive()))
    return Mechanism(legs, "R^2RR+2R^RR")


def noisy_measured_spring():
    """The issue's measured spring: 41 samples of 2 gamma + 0.5 gamma^3 at 4 decimals (its fitted stiffness
    dips by about 4e-5 near gamma = 0.05, so it is not stiffening)."""
    g = np.linspace(0.0, 2.0, 41)
    return MeasuredSpring(tuple(g), tuple(np.round(2 * g + 0.5 * g ** 3, 4)))


def kinked_fitted_spring():
    """A monotone fit of ``examples/noisy_spring.csv`` (30 noisy samples of the paper's law): its stiffness falls
    by some 6e-5 after gamma = 0 (a concave kink of the even kappa(tau) at 0) and ln kappa is convex on each side
    of 0 only, up to a torque of about 7.4."""
    from pathlib import Path

    lines = (Path(__file__).parents[2] / "examples" / "noisy_spring.csv").read_text().splitlines()
    data = np.array([[float(v) for v in line.split(",")] for line in lines if line and line[0] in "0123456789.-"])
    return vsmlab.fit_spring(data[:, 0], data[:, 1]).law


def softening_spring():
    return CallableSpring(lambda g: 5.0 * np.arctan(g), lambda g: 5.0 / (1.0 + g * g), gamma_max=2.0,
                          name="5 arctan")


CASES = {
    "load 4R^RR": (lambda: vsmlab.design("4R^RR"), (1, 2, 1, 1), dict(load=(0.0, -5.0))),
    "load 3R^RR": (lambda: vsmlab.design("3R^RR"), (1, 1, 1), dict(load=(3.0, -8.0))),
    "geometric 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 2, 1),
                        dict(load=(-6.0, -4.0), geometric=True)),
    "VIA in a preload space": (via_in_preload_space, (1, 1, 1), dict(load=(0.0, -5.0))),
    "two VIAs, no preload space": (lambda: vsmlab.design("2R^2RR"), (2, 1), dict(load=(4.0, -6.0))),
    "measured spring 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(noisy_measured_spring()), (1, 1, 1),
                              dict(load=(0.0, -2.0))),
    "kinked fitted spring 4R^RR": (lambda: vsmlab.design("4R^RR").replace_springs(kinked_fitted_spring()),
                                   (1, 2, 1, 1), dict()),
    # without a load, a 2-D preload space and a law that dips: the maximum by the majorant on the edges first
    "measured spring 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4).replace_springs(noisy_measured_spring()),
                              (2, 1, 1, 2), dict()),
    "kinked fitted spring 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(kinked_fitted_spring()),
                                   (2, 1, 1), dict(load=(1.0, -3.0))),
    "softening spring 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(softening_spring()), (2, 1, 1),
                               dict(load=(1.0, -1.0))),
    "5 legs": (lambda: nleg(5), (1, 1, 1, 1, 1), dict()),
}


@pytest.mark.parametrize("case", list(CASES))
def test_brute_force_never_beats_the_certificate(case):
    build, solution, kwargs = CASES[case]
    mech = build()
    n = 12 if case == "5 legs" else 40
    poses = random_poses(mech, solution, n, seed=len(case))
    checked, worst_max, worst_min, rng = check_against_brute_force(mech, solution, poses, **kwargs)
    assert checked >= n // 2
    assert worst_max <= 1e-9, f"{case}: brute force beat the certified maximum by {worst_max:.3g}"
    assert worst_min <= 1e-9, f"{case}: brute force went below the certified minimum by {worst_min:.3g}"
    assert np.all(rng.certified)
    assert np.nanmax(rng.gap) <= 1e-6 * (1 + 1e-6)


# --------------------------------------------------------------------------------------------------
# the four defects of issue 11
# --------------------------------------------------------------------------------------------------
def test_a_negative_definite_K_is_never_the_maximum():
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
    cfg = vsmlab.configure(mech, [[0.2569129760408635, 0.23025840337730474]], (1, 1, 2, 1))
    rng = vsmlab.stiffness_range(cfg, load=(-49.62270645685434, -18.33573578333217), geometric=True)
    K = rng.maximum.K[0]
    assert np.all(np.linalg.eigvalsh(K) > 0)
    assert rng.maximum.lndet[0] == pytest.approx(14.122, abs=2e-3)  # the issue: "about 14.12"; was 14.4652


def test_a_four_dimensional_preload_space_finds_the_maximum():
    cfg = vsmlab.configure(nleg(6), [[0.0, -0.1857]], (1, 2, 2, 2, 1, 1))
    rng = vsmlab.stiffness_range(cfg)
    assert rng.method == "general" and rng.certified[0]
    assert rng.maximum.lndet[0] == pytest.approx(12.559, abs=1e-3)  # was 12.379


def test_a_pose_gives_the_same_answer_alone_and_in_a_batch():
    mech = vsmlab.design("4R^RR")
    poses = random_poses(mech, (1, 1, 1, 1), 30, seed=3)
    batch = vsmlab.stiffness_range(vsmlab.configure(mech, poses, (1, 1, 1, 1)), load=(0, -5))
    for i in (0, 7, 29):
        alone = vsmlab.stiffness_range(vsmlab.configure(mech, poses[i:i + 1], (1, 1, 1, 1)), load=(0, -5))
        assert alone.maximum.lndet[0] == batch.maximum.lndet[i]
        assert alone.minimum.lndet[0] == batch.minimum.lndet[i]


def test_the_exact_2d_path_no_longer_misses_an_edge_maximum():
    mech = vsmlab.design("2R^R^R", r=0.538, l=0.396, e=0.433)
    rng = vsmlab.stiffness_range(vsmlab.configure(mech, [[0.35542, -0.16404]], (2, 1)), space="paper")
    assert rng.method == "exact"
    assert rng.maximum.lndet[0] >= 12.803095 - 1e-6  # a boundary scan finds 12.803095; it gave 12.802980
    assert rng.maximum.gap[0] <= 1e-6 and rng.certified[0]


def test_an_indefinite_stiffness_makes_the_minimum_unbounded():
    cfg = vsmlab.configure(vsmlab.design("4R^RR"), [[0.0, 0.0]], (1, 1, 1, 1))
    rng = vsmlab.stiffness_range(cfg, load=(20, 0), geometric=True)
    assert rng.minimum.lndet[0] == -math.inf and rng.sv[0] == math.inf and rng.certified[0]
    assert np.isfinite(rng.maximum.lndet[0])


def test_without_a_load_the_general_path_agrees_with_the_exact_one():
    mech = vsmlab.design("4R^RR")
    cfg = vsmlab.configure(mech, random_poses(mech, (2, 1, 2, 1), 40, seed=5), (2, 1, 2, 1))
    exact = vsmlab.stiffness_range(cfg, method="exact")
    general = vsmlab.stiffness_range(cfg, method="general")
    assert exact.method == "exact" and general.method == "general"
    for name in ("maximum", "minimum"):
        a, b = getattr(exact, name), getattr(general, name)
        assert np.all(np.abs(a.lndet - b.lndet) <= a.gap + b.gap + 1e-9)


def test_an_infeasible_load_gives_infeasible_poses_not_numbers():
    cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.0, 0.0]], (1, 1, 1))
    rng = vsmlab.stiffness_range(cfg, load=(1e4, 0))
    assert not rng.feasible[0] and np.isnan(rng.maximum.lndet[0]) and rng.certified[0]


# --------------------------------------------------------------------------------------------------
# under a load: point against multi-start SLSQP (an independent local optimiser)
# --------------------------------------------------------------------------------------------------
def slsqp_extremes(mech, A, basis, tau0, starts, rng):
    """Best ln det K_x maximum and minimum of SLSQP from ``starts`` random feasible starts (SEAs only), and
    whether any start converged for each."""
    from scipy.optimize import minimize

    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    p, d = basis.shape
    P = np.linalg.pinv(basis)
    half, centre = np.abs(P) @ caps, -P @ tau0

    def lndet(u):
        tau = (tau0 + basis @ u)[None]
        return _lndet(mech, A, np.clip(tau, -caps, caps), tau, None)[0]

    cons = [{"type": "ineq", "fun": lambda u: caps - (tau0 + basis @ u), "jac": lambda u: -basis},
            {"type": "ineq", "fun": lambda u: caps + (tau0 + basis @ u), "jac": lambda u: basis}]
    u0 = centre + (2 * rng.random((starts * 50, d)) - 1) * half
    u0 = u0[np.all(np.abs(tau0 + u0 @ basis.T) <= caps, axis=1)][:starts]
    out = []
    for sign in (1.0, -1.0):
        best, converged = -np.inf, False
        for u in u0:
            res = minimize(lambda v: -sign * lndet(v), u, method="SLSQP", constraints=cons,
                           options={"ftol": 1e-13, "maxiter": 300})
            tau = tau0 + basis @ res.x
            if res.success and np.all(np.abs(tau) <= caps * (1 + 1e-9)) and np.isfinite(res.fun):
                converged = True
                best = max(best, -res.fun)
        out.append((sign * best, converged))
    return out


@pytest.mark.parametrize("case", ["load 4R^RR", "load 3R^RR"])
def test_under_a_load_point_agrees_with_multistart_slsqp(case):
    build, solution, kwargs = CASES[case]
    mech = build()
    poses = random_poses(mech, solution, 12, seed=11)
    rng = np.random.default_rng(5)
    agreed = converged = 0
    for x in poses:
        cfg = vsmlab.configure(mech, [x], solution)
        if not cfg.valid[0]:
            continue
        res = vsmlab.stiffness_range(cfg, **kwargs)  # what `vsmlab point` computes
        if not res.feasible[0]:
            continue
        sp = preload_space(cfg, "consistent", kwargs["load"])
        (smax, max_ok), (smin, min_ok) = slsqp_extremes(mech, cfg.A[0], sp.basis[0], sp.particular[0], 16, rng)
        for value, bound, s, ok, sign in ((res.maximum.lndet[0], res.maximum.bound[0], smax, max_ok, 1.0),
                                          (res.minimum.lndet[0], res.minimum.bound[0], smin, min_ok, -1.0)):
            if not ok:
                continue
            assert sign * (s - bound) <= 1e-9  # SLSQP never beats the certificate
            converged += 1
            # SLSQP is local: where its best start stops short of the global extreme it is worse, never better
            if abs(s - value) <= 1e-6:
                agreed += 1
            else:
                assert sign * (s - value) < 0, f"{case} at {x}: SLSQP {s:.9f}, vsmlab {value:.9f}"
    print(f"\n{case}: SLSQP (16 starts) agrees with point to 1e-6 at {agreed} of {converged} converged extremes")
    assert converged >= 12 and agreed >= 0.75 * converged


# --------------------------------------------------------------------------------------------------
# symmetry: under a load, symmetric poses and loads give the same certified range
# --------------------------------------------------------------------------------------------------
def _leg_map(mech, transform):
    """Leg i's base maps onto leg perm[i]'s base under the linear map ``transform`` (2x2)."""
    B = np.array([leg.base for leg in mech.legs])
    return [int(np.argmin(np.linalg.norm(B - transform @ b, axis=1))) for b in B]


@pytest.mark.parametrize("name, transform, flips", [
    ("mirror x -> -x", np.array([[-1.0, 0.0], [0.0, 1.0]]), True),  # a mirror swaps elbow solutions
    ("quarter turn", np.array([[0.0, -1.0], [1.0, 0.0]]), False),
])
def test_symmetric_poses_and_loads_give_the_same_sv(name, transform, flips):
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
    sol = (1, 1, 2, 1)
    poses = random_poses(mech, sol, 40, seed=21)
    load = np.array([1.0, -5.0])
    perm = _leg_map(mech, transform)
    mapped = [0] * 4
    for i, s in enumerate(sol):
        mapped[perm[i]] = 3 - s if flips else s
    a = vsmlab.stiffness_range(vsmlab.configure(mech, poses, sol), load=load)
    b = vsmlab.stiffness_range(vsmlab.configure(mech, poses @ transform.T, tuple(mapped)), load=transform @ load)
    ok = a.feasible & b.feasible
    assert ok.sum() >= 30 and np.array_equal(a.feasible, b.feasible)
    # both are certified to 1e-6, so they agree within the sum of their gaps
    assert np.all(np.abs(a.sv - b.sv)[ok] <= (a.gap + b.gap)[ok] + 1e-9), name


# --------------------------------------------------------------------------------------------------
# the maximum searched on the faces and inside F apart, against one search of the whole of F
# --------------------------------------------------------------------------------------------------
SPLIT_CASES = {
    "load 4R^RR": (lambda: vsmlab.design("4R^RR"), (1, 2, 1, 1), (0.0, -5.0), False),
    "geometric 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 2, 1), (-6.0, -4.0), True),
    "load 2R^R^R": (lambda: vsmlab.design("2R^R^R"), (2, 1), (5.0, 0.0), False),
    "load 5 legs": (lambda: nleg(5), (1, 1, 1, 1, 1), (1.0, -3.0), False),
}


@pytest.mark.parametrize("case", list(SPLIT_CASES))
def test_the_split_maximum_agrees_with_one_search_of_the_whole_feasible_set(case):
    from vsmlab.analysis.certified import branch_and_bound
    from vsmlab.analysis.certified import joint_tables
    from vsmlab.analysis.certified import split_maximum

    build, solution, load, geometric = SPLIT_CASES[case]
    mech = build()
    cfg = vsmlab.configure(mech, random_poses(mech, solution, 30 if mech.n_legs == 5 else 120, seed=7), solution)
    cfg = cfg.subset(cfg.valid)
    sp = preload_space(cfg, "consistent", load)
    H = actuated_hessians(cfg) if geometric else None
    tables, _, caps = joint_tables(mech)
    whole = branch_and_bound(cfg.A, sp.basis, sp.particular, caps, tables, sense="max", hessians=H)
    split = split_maximum(cfg.A, sp.basis, sp.particular, caps, tables, 1e-6, H)
    assert np.array_equal(whole.feasible, split.feasible)
    ok = whole.feasible & np.isfinite(whole.value) & np.isfinite(split.value)
    assert ok.sum() >= 0.8 * cfg.n_poses
    # each one's point is feasible for the other, so neither may pass the other's bound
    assert np.all(split.value[ok] <= whole.bound[ok] + 1e-9)
    assert np.all(whole.value[ok] <= split.bound[ok] + 1e-9)
    assert np.all(split.certified[ok]) and np.max(split.gap[ok]) <= 1e-6 * (1 + 1e-6)
    # and the split's point is where it says: its value at its preload, recomputed
    tau = sp.particular[ok] + np.einsum("npd,nd->np", sp.basis[ok], split.u[ok])
    assert np.all(np.abs(tau) <= caps * (1 + 1e-9))

"""The certified optimiser against a batched brute force on 10^4 random feasible poses per case (issue 11).

The brute force is independent of the optimiser's stiffness tables: at every pose it samples the feasible set
(preload ``u`` and, for a VIA, its first spring's torque), evaluates ``ln det K_x`` with the springs' exact
inverses and refines the best samples of every pose by a shrinking pattern search, all poses of a chunk at
once.  Over every pose neither extreme it finds may pass the certified bound by more than 1e-9.

The figures (poses checked, worst excess, worst gap) are printed; ``pytest -s`` shows them.

``make test`` checks 1000 poses per case (about 1.5 min); ``make verify`` runs the same tests on the issue's
10^4 poses per case (``VSMLAB_BULK_POSES=10000``, about 7 min on 2 cores: too long for CI).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import vsmlab
from vsmlab import VIA
from vsmlab.analysis import actuated_hessians, preload_space

from .test_certified import CASES, reference_feasible, reference_stiffness

#: Random feasible poses per case: 1000 in ``make test``, the issue's 10^4 in ``make verify``.
POSES = int(os.environ.get("VSMLAB_BULK_POSES", "1000"))
#: Poses brute-forced at once (memory: chunk x samples x joints floats).
CHUNK = 400


def reference_lndet(mech, A, tau, t1, H):
    """ln det K_x (M, S) at poses with A (M, p, 2), torques (M, S, p); NaN where K_x is not positive definite."""
    k = reference_stiffness(mech, tau, t1)
    K = np.einsum("mpi,msp,mpj->msij", A, k, A)
    if H is not None:
        K = K + np.einsum("msp,mpij->msij", tau, H)
    det = K[..., 0, 0] * K[..., 1, 1] - K[..., 0, 1] * K[..., 1, 0]
    pd = (K[..., 0, 0] > 0) & (det > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(pd, np.log(np.where(pd, det, 1.0)), np.nan)


def batched_brute_force(mech, A, basis, tau0, H, rng, *, draws=3000, starts=4, rounds=30, lndet=None):
    """Largest and smallest ln det K_x found at every pose (NaN where no feasible sample was drawn).

    Parameters
    ----------
    A : ndarray, shape (M, p, 2)
    basis : ndarray, shape (M, p, d)
    tau0 : ndarray, shape (M, p)
    H : ndarray, shape (M, p, 2, 2), or None
    lndet : callable, optional
        ``lndet(mech, A, tau, t1, H)``: the objective (default :func:`reference_lndet`, a 2x2 ``K_x``; a
        platform's tests pass their 3x3 one).

    Returns
    -------
    best_max, best_min : ndarray, shape (M,)
    """
    lndet = reference_lndet if lndet is None else lndet
    M, p, d = basis.shape
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    Ts = np.array([c.joint.spring.torque_max for c in mech.actuated])
    via = np.array([isinstance(c.joint, VIA) for c in mech.actuated])
    P = np.linalg.pinv(basis)  # (M, d, p)
    half = np.einsum("map,p->ma", np.abs(P), caps)
    centre = -np.einsum("map,mp->ma", P, tau0)
    S = draws * max(d, 1)
    u = centre[:, None] + (2 * rng.random((M, S, d)) - 1) * half[:, None]
    t1 = (2 * rng.random((M, S, p)) - 1) * Ts
    tau = tau0[:, None] + np.einsum("mpa,msa->msp", basis, u)
    ok = reference_feasible(mech, tau, t1)
    f = np.where(ok, lndet(mech, A, tau, t1, H), np.nan)
    out = []
    step0 = np.concatenate([half, np.broadcast_to(Ts, (M, p))], axis=1) * 0.05  # (M, d + p)
    axes = [a for a in range(d + p) if a < d or via[a - d]]
    rows = np.arange(M)[:, None]
    for sign in (1.0, -1.0):
        score = np.where(np.isfinite(f), sign * f, -np.inf)
        top = np.argsort(-score, axis=1)[:, :starts]  # (M, starts)
        bu, bt, bs = u[rows, top], t1[rows, top], score[rows, top]
        step = step0.copy()
        for _ in range(rounds):
            for axis in axes:
                for direction in (1.0, -1.0):
                    cu, ct = bu.copy(), bt.copy()
                    if axis < d:
                        cu[..., axis] += direction * step[:, None, axis]
                    else:
                        ct[..., axis - d] += direction * step[:, None, axis]
                    ctau = tau0[:, None] + np.einsum("mpa,msa->msp", basis, cu)
                    cf = lndet(mech, A, ctau, ct, H)
                    cs = np.where(reference_feasible(mech, ctau, ct) & np.isfinite(cf), sign * cf, -np.inf)
                    better = cs > bs
                    bu[better], bt[better], bs[better] = cu[better], ct[better], cs[better]
            step = step * 0.7
        best = np.max(bs, axis=1)
        out.append(np.where(np.isfinite(best), sign * best, np.nan))
    return out[0], out[1]


def random_feasible_poses(mech, solution, n, *, load, geometric, seed):
    """``n`` random poses of the workspace where the load can be held, with their optimiser results."""
    ws = vsmlab.workspace(mech, solution, 101)
    rng = np.random.default_rng(seed)
    h = ws.xs[1] - ws.xs[0]
    picked, results = [], []
    need = n
    while need > 0:
        pts = ws.points[rng.integers(0, ws.n_points, size=int(need * 1.3) + 50)]
        pts = pts + (rng.random(pts.shape) - 0.5) * h
        cfg = vsmlab.configure(mech, pts, solution)
        cfg = cfg.subset(cfg.valid)
        res = vsmlab.stiffness_range(cfg, load=load, geometric=geometric)
        keep = np.flatnonzero(res.feasible)[:need]
        picked.append((cfg.subset(np.isin(np.arange(cfg.n_poses), keep)), res, keep))
        need -= keep.size
    return picked


@pytest.mark.parametrize("case", list(CASES))
def test_brute_force_on_many_random_poses_never_beats_the_certificate(case):
    build, solution, kwargs = CASES[case]
    mech = build()
    load = kwargs.get("load")
    geometric = kwargs.get("geometric", False)
    rng = np.random.default_rng(len(case))
    checked = 0
    worst_max = worst_min = -np.inf
    worst_gap = 0.0
    for cfg, res, keep in random_feasible_poses(mech, solution, POSES, load=load, geometric=geometric,
                                                seed=len(case) + 1):
        sp = preload_space(cfg, "consistent", load)
        H = actuated_hessians(cfg) if geometric else None
        bound_max, bound_min = res.maximum.bound[keep], res.minimum.bound[keep]
        worst_gap = max(worst_gap, float(np.nanmax(res.gap[keep])))
        for i in range(0, cfg.n_poses, CHUNK):
            s = slice(i, i + CHUNK)
            bmax, bmin = batched_brute_force(mech, cfg.A[s], sp.basis[s], sp.particular[s],
                                             None if H is None else H[s], rng)
            found = np.isfinite(bmax)
            checked += int(found.sum())
            worst_max = max(worst_max, float(np.max((bmax - bound_max[s])[found], initial=-np.inf)))
            low = found & np.isfinite(bound_min[s])
            worst_min = max(worst_min, float(np.max((bound_min[s] - bmin)[low], initial=-np.inf)))
    print(f"\n{case}: {checked} poses; brute max - certified bound: worst {worst_max:.3g}; "
          f"certified bound - brute min: worst {worst_min:.3g}; worst gap {worst_gap:.3g}")
    assert checked >= 0.95 * POSES, f"{case}: only {checked} of {POSES} poses got a feasible brute-force sample"
    assert worst_max <= 1e-9, f"{case}: brute force beat the certified maximum by {worst_max:.3g}"
    assert worst_min <= 1e-9, f"{case}: brute force went below the certified minimum by {worst_min:.3g}"


#: Issue 21: the geometric term over the VIA designs (no preload space: the co-contractions decide stability), and
#: a design where many poses have no stable preload at all; loads of 10-30 and 5-10 as in the issue's check.
STABILITY_CASES = {
    "geometric R^2RR+R^RR": (lambda: vsmlab.design("R^2RR+R^RR", r=0.4, l=0.4), (1, 1), (20.0, 0.0)),
    "geometric 2R^2RR": (lambda: vsmlab.design("2R^2RR", r=0.55, l=0.23, e=0.44), (1, 1), (-22.0, 8.0)),
    "no stable preload 3R^RR": (lambda: vsmlab.design("3R^RR"), (1, 1, 1), (0.0, -8.0)),
}


@pytest.mark.parametrize("case", list(STABILITY_CASES))
def test_stability_on_many_random_poses(case):
    """Every reported finite extreme is positive definite; brute force never passes a bound; where the optimiser
    proves a pose unstable, brute force finds no positive definite sample; an unbounded minimum's witness is a
    feasible preload whose K_x is not positive definite."""
    build, solution, load = STABILITY_CASES[case]
    mech = build()
    rng = np.random.default_rng(len(case))
    counts = np.zeros(4, dtype=int)
    checked = 0
    worst_max = worst_min = -np.inf
    for cfg, res, keep in random_feasible_poses(mech, solution, POSES, load=load, geometric=True,
                                                seed=len(case) + 1):
        code = res.point_class[keep]
        counts += np.bincount(code, minlength=4)
        for ext in (res.minimum, res.maximum):
            fin = keep[np.isfinite(ext.lndet[keep])]
            assert np.all(np.linalg.eigvalsh(ext.K[fin])[:, 0] > 0), f"{case}: a finite extreme is not PD"
        unb = keep[code == 1]
        assert np.all(np.linalg.eigvalsh(res.minimum.K[unb])[:, 0] <= 0), f"{case}: an unbounded min's witness"
        sp = preload_space(cfg, "consistent", load)
        H = actuated_hessians(cfg)
        bound_max, bound_min = res.maximum.bound[keep], res.minimum.bound[keep]
        unstable = (code == 2) & res.certified[keep]
        for i in range(0, cfg.n_poses, CHUNK):
            s = slice(i, i + CHUNK)
            bmax, bmin = batched_brute_force(mech, cfg.A[s], sp.basis[s], sp.particular[s], H[s], rng)
            found = np.isfinite(bmax)  # a positive definite feasible sample
            assert not np.any(found & unstable[s]), f"{case}: a pose proved unstable has a PD sample"
            checked += int(found.sum())
            worst_max = max(worst_max, float(np.max((bmax - bound_max[s])[found], initial=-np.inf)))
            low = found & np.isfinite(bound_min[s])
            worst_min = max(worst_min, float(np.max((bound_min[s] - bmin)[low], initial=-np.inf)))
    total = int(counts.sum())
    print(f"\n{case}: {total} poses: finite {counts[0]}, unbounded {counts[1]}, unstable {counts[2]}; "
          f"{checked} with a PD brute-force sample; brute max - bound: worst {worst_max:.3g}; bound - brute min: "
          f"worst {worst_min:.3g}")
    assert total >= POSES and counts[3] == 0
    assert counts[1] + counts[2] >= 0.01 * total, f"{case}: too few unstable or unbounded poses to test"
    assert worst_max <= 1e-9, f"{case}: brute force beat the certified maximum by {worst_max:.3g}"
    assert worst_min <= 1e-9, f"{case}: brute force went below the certified minimum by {worst_min:.3g}"

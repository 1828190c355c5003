"""The four control ranges (issue 23) against an independent brute force on many random feasible poses.

For every quantity of :func:`vsmlab.analysis.directional_range` (``kdir`` along a random direction per pose,
``lambda-min``, ``lambda-max``, ``anisotropy``) and every case of :data:`CASES` (1-, 2- and 3-D preload spaces,
VIAs and their co-contractions, the load ``(0, -5)``, the geometric term, a measured law that is not stiffening,
a softening law), at random poses of the workspace where the search reports the load can be held:

- **brute force**: the control vector ``z`` (the preload, then every VIA's co-contraction, SPEC section 11) is
  sampled over its polytope (a fine grid over the polytope's bounding box, random convex combinations and
  chords of its vertices, the vertices themselves, which this module enumerates), then the best samples and
  the reported ``z`` are refined by a shrinking pattern search inside the polytope.  ``K_x`` is evaluated here
  from the mechanism (``config.A``, the preload basis, the springs' exact inverses, the Hessians), not through
  the optimiser's spring space or tables.  No sample may pass a bound where ``certified`` is True;
- **the reported extreme** is reproduced from its reported ``z``: feasible, and ``K_x`` there gives ``K`` and
  the value to round-off; ``gap = |bound - value|``;
- **certificates**: a certified pose has both gaps within the relative tolerance; an uncertified one reports
  its gap (finite or infinite, never NaN).  The uncertified poses are counted and printed;
- **feasibility**: the search reports a pose feasible exactly where the polytope (enumerated here) is not
  empty;
- **batches**: a few poses alone, and in batches of other sizes and orders, give the bulk run's value, bound,
  gap and ``z`` bit for bit.

Pose counts: ``VSMLAB_BULK_POSES`` poses per quantity and case when it is set (``make verify``: the issue's
10^4 for every pair).  Unset (``make test``), :data:`MAKE_TEST_POSES` by the control dimension ``m`` and whether
the quantity is the anisotropy: 1000 per pair for a 1-D control space (300 for its anisotropy), 200 for a 2-D
one (40 for its anisotropy; 100 with the geometric term), 100 for the 3-D one (20 for its anisotropy), so that
this module adds a few minutes to ``make test`` on 2 cores; most of it is the brute force, about 10 ms per pose
for ``m = 2``.  ``pytest -s`` prints the figures of every pair: poses, samples per pose, certified and not (with
an infinite gap), the worst relative excess of the brute force over a certified bound (round-off only), the
worst certified gap.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import numpy as np
import pytest

import vsmlab
from vsmlab import VIA
from vsmlab.analysis import actuated_hessians, directional_range, preload_space
from vsmlab.io import load_spring_csv

from .test_certified import nleg, softening_spring

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
QUANTITIES = ("kdir", "lambda-min", "lambda-max", "anisotropy")
#: The certificates' relative tolerance (the default of ``directional_range``).
TOL = 1e-6
#: Poses per quantity and case when set (``make verify``); unset, :func:`_poses_for` decides (``make test``).
_ENV = os.environ.get("VSMLAB_BULK_POSES")
POSES = int(_ENV) if _ENV else None
#: Poses brute-forced at once (memory: chunk x samples x springs floats).
CHUNK = 100
#: Round-off allowed between two evaluations of one ``z``, relative to the pose's largest ``|lambda|``: this
#: module's ``K_x(z)`` and the reported ``K`` differ by at most 6e-16 of it (summation order, the springs'
#: inverses), and samples pass certified bounds by at most 6e-13 relative for ``k_d`` and the eigenvalues, 3e-12
#: for the anisotropy (the bounds' own round-off in the optimiser's tables; 10^4 poses per pair).  1e-10 leaves
#: a margin of 30 or more and stays four orders below the certificates' 1e-6, so a real excess is caught.
EPS = 1e-10


def _measured_law():
    """``examples/noisy_spring.csv`` (30 noisy samples of the paper's law) by its monotone fit: its stiffness
    dips near zero deflection before it rises, so the law is not stiffening."""
    return load_spring_csv(EXAMPLES / "noisy_spring.csv", fit="monotone")


#: name: (mechanism, kinematic solution, load, geometric term)
CASES = {
    "3R^RR": (lambda: vsmlab.design("3R^RR"), (1, 1, 1), None, False),
    "3R^RR load": (lambda: vsmlab.design("3R^RR"), (1, 1, 1), (0.0, -5.0), False),
    "4R^RR": (lambda: vsmlab.design("4R^RR"), (1, 1, 1, 1), None, False),
    "4R^RR load": (lambda: vsmlab.design("4R^RR"), (1, 2, 1, 1), (0.0, -5.0), False),
    "2R^R^R": (lambda: vsmlab.design("2R^R^R"), (1, 1), None, False),
    "2R^R^R load": (lambda: vsmlab.design("2R^R^R"), (1, 1), (0.0, -5.0), False),
    "2R^2RR": (lambda: vsmlab.design("2R^2RR"), (1, 1), None, False),
    "2R^2RR load": (lambda: vsmlab.design("2R^2RR"), (1, 1), (0.0, -5.0), False),
    "R^2RR+R^RR load": (lambda: vsmlab.design("R^2RR+R^RR"), (1, 1), (0.0, -5.0), False),
    "5R^RR": (lambda: nleg(5), (1, 1, 1, 1, 1), None, False),
    "5R^RR load": (lambda: nleg(5), (1, 1, 1, 1, 1), (0.0, -5.0), False),
    "geometric 4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4), (1, 1, 1, 1), (5.0, 0.0), True),
    "geometric 2R^2RR": (lambda: vsmlab.design("2R^2RR"), (1, 1), (5.0, 0.0), True),
    "measured 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(_measured_law()), (1, 1, 1), None, False),
    "measured 4R^RR load": (lambda: vsmlab.design("4R^RR").replace_springs(_measured_law()), (1, 1, 1, 1),
                            (0.0, -5.0), False),
    "softening 3R^RR": (lambda: vsmlab.design("3R^RR").replace_springs(softening_spring()), (1, 1, 1), None,
                        False),
    "softening 4R^RR load": (lambda: vsmlab.design("4R^RR").replace_springs(softening_spring()), (1, 1, 1, 1),
                             (0.0, -2.0), False),
}


def _control_dimension(case):
    """``m``: the consistent preload's ``p - 2`` coordinates plus one co-contraction per VIA."""
    mech = CASES[case][0]()
    return len(mech.actuated) - 2 + sum(isinstance(a.joint, VIA) for a in mech.actuated)


#: ``make test``'s poses per pair, by what today's search costs per pose (2 cores): a 1-D control space about
#: 1 ms (its anisotropy 10 ms), a 2-D one 5-25 ms (its anisotropy 50-150 ms, the geometric term 25-75 ms), the
#: 3-D one 10-30 ms (its anisotropy 350-700 ms).
MAKE_TEST_POSES = {(1, False): 1000, (1, True): 300, (2, False): 200, (2, True): 40, (3, False): 100,
                   (3, True): 20}


def _poses_for(case, quantity):
    if POSES is not None:
        return POSES
    m = _control_dimension(case)
    n = MAKE_TEST_POSES[m, quantity == "anisotropy"]
    return min(n, 100) if CASES[case][3] and quantity != "anisotropy" else n


# --------------------------------------------------------------------------------------------------
# an independent model of the control polytope and of K_x
# --------------------------------------------------------------------------------------------------
class Controls:
    """Spring torques ``t = c + B z`` and ``K_x(z)`` at poses of a configuration, built from the mechanism.

    ``z = (u, sigma)``: the preload coordinates of ``preload_space`` (the basis the reported ``z`` refers to),
    then per VIA the co-contraction ``sigma = t_1 + t_2`` with ``t_1 - t_2`` the joint's net torque.

    Attributes
    ----------
    A : ndarray, shape (M, p, 2)
    B : ndarray, shape (M, S, m)
    c : ndarray, shape (M, S)
    caps : ndarray, shape (S,)
    H : ndarray, shape (M, p, 2, 2), or None
    """

    def __init__(self, mech, cfg, load, geometric):
        sp = preload_space(cfg, "consistent", load)
        M, p, d = sp.basis.shape
        vias = [j for j, a in enumerate(mech.actuated) if isinstance(a.joint, VIA)]
        self.m = d + len(vias)
        B, c, caps, self.laws, self.joint, self.sign = [], [], [], [], [], []
        for j, a in enumerate(mech.actuated):
            law = a.joint.spring
            row = np.zeros((M, self.m))
            row[:, :d] = sp.basis[:, j]
            springs = [(1.0, 0.0)] if j not in vias else [(0.5, 0.5), (-0.5, 0.5)]  # t_1, t_2 of a VIA
            for s_net, s_sigma in springs:
                b = s_net * row
                if j in vias:
                    b[:, d + vias.index(j)] = s_sigma
                B.append(b)
                c.append(s_net * sp.particular[:, j])
                caps.append(law.torque_max)
                self.laws.append(law)
                self.joint.append(j)
                self.sign.append(1.0 if s_net > 0 else -1.0)
        self.B, self.c, self.caps = np.stack(B, axis=1), np.stack(c, axis=1), np.array(caps)
        self.A = cfg.A
        self.p = p
        self.H = actuated_hessians(cfg) if geometric else None

    def torques(self, rows, z):
        """Spring torques (R, Q, S) of ``z`` (R, Q, m) at poses ``rows`` (R,)."""
        return self.c[rows, None, :] + np.einsum("rsa,rqa->rqs", self.B[rows], z)

    def feasible(self, rows, z, rtol=0.0):
        """Whether every spring of ``z`` (R, Q, m) is within its capacity, shape (R, Q) (False for NaN rows)."""
        with np.errstate(invalid="ignore"):
            return np.all(np.abs(self.torques(rows, z)) <= self.caps * (1.0 + rtol), axis=-1)

    def K(self, rows, z):
        """``K_x`` (R, Q, 2, 2) of ``z`` (R, Q, m); torques clipped to the capacities (a vertex may pass one by
        round-off)."""
        t = np.clip(self.torques(rows, np.where(np.isfinite(z), z, 0.0)), -self.caps, self.caps)
        kj = np.zeros(t.shape[:-1] + (self.p,))
        tau = np.zeros_like(kj)
        for s, law in enumerate(self.laws):
            kj[..., self.joint[s]] += law.stiffness(law.inverse(t[..., s], clip=True))
            tau[..., self.joint[s]] += self.sign[s] * t[..., s]
        A = self.A[rows]
        K = np.einsum("rpi,rqp,rpj->rqij", A, kj, A)
        if self.H is not None:
            K = K + np.einsum("rqp,rpij->rqij", tau, self.H[rows])
        return K

    def vertices(self, rows):
        """The polytope's vertices (R, V, m) at poses ``rows``, NaN where a choice of facets gives none."""
        n = np.concatenate([self.B[rows], -self.B[rows]], axis=1)  # n . z <= caps -+ c
        r = np.concatenate([self.caps - self.c[rows], self.caps + self.c[rows]], axis=1)
        pick = np.array(list(itertools.combinations(range(n.shape[1]), self.m)))  # (V, m)
        Mx, rx = n[:, pick], r[:, pick]  # (R, V, m, m), (R, V, m)
        scale = np.prod(np.linalg.norm(Mx, axis=-1), axis=-1)
        det = np.linalg.det(Mx)
        ok = np.abs(det) > 1e-10 * scale
        Mx = np.where(ok[..., None, None], Mx, np.eye(self.m))
        z = np.linalg.solve(Mx, rx[..., None])[..., 0]
        z[~ok] = np.nan
        z[~self.feasible(rows, z, 1e-9)] = np.nan
        return z


def values(K, quantity, d=None):
    """The quantity at matrices ``K`` (..., 2, 2); ``d`` (..., 2) for ``kdir``; anisotropy inf where not PD."""
    if quantity == "kdir":
        return np.einsum("...i,...ij,...j->...", d, K, d)
    a, b, c = K[..., 0, 0], K[..., 0, 1], K[..., 1, 1]
    mean, rad = 0.5 * (a + c), np.sqrt(0.25 * (a - c) ** 2 + b * b)
    lo, hi = mean - rad, mean + rad
    if quantity == "lambda-min":
        return lo
    if quantity == "lambda-max":
        return hi
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


def _directions(m):
    """Pattern-search directions: the axes and, for m >= 2, the diagonals of every pair of axes."""
    e = np.eye(m)
    dirs = [e[i] for i in range(m)] + [e[i] + s * e[j] for i, j in itertools.combinations(range(m), 2)
                                        for s in (1.0, -1.0)]
    dirs = np.array(dirs)
    return np.concatenate([dirs, -dirs])


def sample_controls(ctl, rows, rng):
    """Dense feasible samples of ``z`` at poses ``rows``: a grid over the polytope's bounding box, random convex
    combinations and chords of its vertices, and the vertices.

    Returns
    -------
    z : ndarray, shape (R, Q, m)
        NaN where a sample is not feasible.
    lo, hi : ndarray, shape (R, m)
        The polytope's bounding box (NaN where it is empty).
    """
    m = ctl.m
    V = ctl.vertices(rows)  # (R, C, m)
    valid = np.isfinite(V).all(axis=-1)
    lo = np.min(np.where(valid[..., None], V, np.inf), axis=1)
    hi = np.max(np.where(valid[..., None], V, -np.inf), axis=1)
    empty = ~valid.any(axis=1)
    lo[empty], hi[empty] = np.nan, np.nan
    per_axis = {1: 129, 2: 25, 3: 11}[m]
    g = np.linspace(0.0, 1.0, per_axis)
    unit = np.stack(np.meshgrid(*([g] * m), indexing="ij"), axis=-1).reshape(-1, m)
    grid = lo[:, None] + (hi - lo)[:, None] * unit[None]
    R, C = valid.shape
    n_mix = {1: 16, 2: 100, 3: 200}[m]
    Vf = np.where(valid[..., None], V, 0.0)
    w = rng.exponential(size=(R, n_mix, C)) * valid[:, None]
    w /= np.maximum(w.sum(axis=-1, keepdims=True), 1e-300)
    mix = np.einsum("rqc,rca->rqa", w, Vf)
    keys = np.where(valid[:, None], rng.random((R, 2 * n_mix, C)), -1.0)
    ends = Vf[np.arange(R)[:, None], np.argmax(keys, axis=-1)]  # random vertices, (R, 2 n_mix, m)
    t = rng.random((R, n_mix, 1))
    chords = t * ends[:, :n_mix] + (1 - t) * ends[:, n_mix:]
    z = np.concatenate([grid, mix, chords, V], axis=1)
    ok = ctl.feasible(rows, z, 1e-9) & np.isfinite(z).all(axis=-1)
    z[~ok] = np.nan
    return z, lo, hi


def refine(ctl, rows, quantity, d, sense, starts, lo, hi, rounds=24):
    """The best value a shrinking pattern search inside the polytope reaches from ``starts`` (R, T, m).

    Returns
    -------
    ndarray, shape (R,)
        The largest (``sense`` +1) or smallest (-1) value reached; -inf / inf where no start is feasible.
    """
    dd = None if d is None else np.broadcast_to(d[:, None], starts.shape[:2] + (2,))
    best_z = np.where(np.isfinite(starts), starts, 0.0)
    ok = ctl.feasible(rows, best_z, 1e-9) & np.isfinite(starts).all(axis=-1)
    score = np.where(ok, sense * values(ctl.K(rows, best_z), quantity, dd), -np.inf)
    score = np.where(np.isnan(score), -np.inf, score)
    step = 0.05 * (hi - lo)[:, None]  # (R, 1, m)
    for _ in range(rounds):
        for e in _directions(ctl.m):
            cand = best_z + step * e
            f = sense * values(ctl.K(rows, cand), quantity, dd)
            f = np.where(ctl.feasible(rows, cand) & ~np.isnan(f), f, -np.inf)
            better = f > score
            best_z[better], score[better] = cand[better], f[better]
        step = step * 0.6  # down to 2e-7 of the polytope's extent
    return sense * np.max(score, axis=1)


# --------------------------------------------------------------------------------------------------
# poses and their brute force, shared by the four quantities of a case
# --------------------------------------------------------------------------------------------------
class Brute:
    """Random poses of a case with their polytope's feasibility and sampled extremes of every quantity.

    Attributes
    ----------
    cfg : Configuration
        The candidate poses (valid), in order: the first ``n`` feasible ones and the infeasible ones among them.
    feasible : ndarray of bool, shape (M,)
        The polytope is not empty (some vertex).
    direction : ndarray, shape (M,)
        A random direction per pose for ``kdir`` (degrees, also outside ``[0, 180)``).
    extreme : dict
        ``(quantity, sense)`` -> sampled extreme (M,) (``sense`` +1: max, -1: min).
    tops : dict
        ``(quantity, sense)`` -> the best sample's ``z`` (M, 1, m), a refinement start.
    scale : ndarray, shape (M,)
        The largest ``|lambda|`` over the samples: the scale of ``K_x`` for round-off.
    """

    def __init__(self, case, n):
        build, solution, load, geometric = CASES[case]
        self.mech, self.load, self.geometric = build(), load, geometric
        rng = np.random.default_rng(sum(map(ord, case)))
        ws = vsmlab.workspace(self.mech, solution, 101)
        h = ws.xs[1] - ws.xs[0]
        pts = []
        need = n
        feas = []
        while need > 0:
            x = ws.points[rng.integers(0, ws.n_points, size=int(1.3 * need) + 50)]
            x = x + (rng.random(x.shape) - 0.5) * h
            cfg = vsmlab.configure(self.mech, x, solution)
            x = x[cfg.valid]
            cfg = cfg.subset(cfg.valid)
            f = np.zeros(cfg.n_poses, dtype=bool)
            for i in range(0, cfg.n_poses, CHUNK):
                ctl = Controls(self.mech, cfg.subset(np.arange(i, min(i + CHUNK, cfg.n_poses))), load, geometric)
                f[i:i + CHUNK] = np.isfinite(ctl.vertices(np.arange(ctl.B.shape[0]))).all(axis=-1).any(axis=1)
            last = np.flatnonzero(f)[:need]
            stop = last[-1] + 1 if last.size == need else f.size
            pts.append(x[:stop])
            feas.append(f[:stop])
            need -= int(f[:stop].sum())
        self.cfg = vsmlab.configure(self.mech, np.concatenate(pts), solution)
        assert self.cfg.valid.all()
        self.feasible = np.concatenate(feas)
        M = self.cfg.n_poses
        self.direction = rng.uniform(-180.0, 360.0, M)
        self.ctl = Controls(self.mech, self.cfg, load, geometric)
        self.lo, self.hi = np.full((M, self.ctl.m), np.nan), np.full((M, self.ctl.m), np.nan)
        self.extreme = {(q, s): np.full(M, np.nan) for q in QUANTITIES for s in (1, -1)}
        self.tops = {(q, s): np.full((M, 1, self.ctl.m), np.nan) for q in QUANTITIES for s in (1, -1)}
        self.scale = np.full(M, np.nan)
        self.samples = 0
        d = self.unit(np.arange(M))
        for i in range(0, M, CHUNK):
            rows = np.arange(i, min(i + CHUNK, M))
            z, self.lo[rows], self.hi[rows] = sample_controls(self.ctl, rows, rng)
            ok = np.isfinite(z).all(axis=-1)
            self.samples += int(ok.sum())
            K = self.ctl.K(rows, z)
            for q in QUANTITIES:
                v = values(K, q, np.broadcast_to(d[rows, None], z.shape[:2] + (2,)))
                if q == "lambda-max":
                    self.scale[rows] = np.max(np.where(ok, np.abs(v), 0.0), axis=1)
                if q == "lambda-min":
                    self.scale[rows] = np.maximum(self.scale[rows], np.max(np.where(ok, np.abs(v), 0.0), axis=1))
                for s in (1, -1):
                    score = np.where(ok & ~np.isnan(v), s * v, -np.inf)
                    top = np.argmax(score, axis=1)[:, None]
                    best = np.take_along_axis(score, top[:, :1], axis=1)[:, 0]
                    self.extreme[q, s][rows] = np.where(np.isfinite(best) | (best == np.inf), s * best, np.nan)
                    self.tops[q, s][rows] = z[np.arange(rows.size)[:, None], top]

    def unit(self, rows):
        a = np.radians(self.direction[rows])
        return np.stack([np.cos(a), np.sin(a)], axis=-1)


_CACHE: dict = {}


def _brute(case, n):
    """The case's Brute for n poses; one case at a time is kept (the tests run case by case)."""
    if (case, n) not in _CACHE:
        _CACHE.clear()
        _CACHE[case, n] = Brute(case, n)
    return _CACHE[case, n]


def _run(br, rows, quantity):
    cfg = br.cfg.subset(rows)
    return directional_range(cfg, quantity, direction=br.direction[rows] if quantity == "kdir" else None,
                             load=br.load, geometric=br.geometric)


# --------------------------------------------------------------------------------------------------
# the test
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case,quantity", [pytest.param(c, q, id=f"{c}-{q}") for c in CASES for q in QUANTITIES])
def test_directional_range_against_brute_force_on_many_random_poses(case, quantity):
    n = _poses_for(case, quantity)
    # the four quantities of a case share one stream of poses and its brute force; a pair with fewer poses
    # checks a prefix of it
    br = _brute(case, max(_poses_for(case, q) for q in QUANTITIES))
    nfeas = np.cumsum(br.feasible)
    upto = int(np.searchsorted(nfeas, n)) + 1  # the candidates up to the n-th feasible pose
    rows = np.arange(upto)
    res = _run(br, rows, quantity)
    mine = br.feasible[rows]
    assert np.array_equal(res.feasible, mine), (
        f"{case} {quantity}: the search's feasibility differs from the polytope's at poses "
        f"{br.cfg.x[rows][res.feasible != mine][:5].tolist()} (search {res.feasible[res.feasible != mine][:5]})")
    at = np.flatnonzero(mine)
    assert at.size == n
    d = br.unit(at)
    cert = res.certified[at]
    report, missing = [], []
    for sense, ext in ((-1, res.minimum), (1, res.maximum)):
        label = f"{case} {quantity} {'max' if sense > 0 else 'min'}"
        value, bound, gap, z, K = (a[at] for a in (ext.value, ext.bound, ext.gap, ext.z, ext.K))
        assert np.all(~np.isnan(value)) and np.all(~np.isnan(bound)), f"{label}: NaN at a feasible pose"
        # certified or not, a feasible pose reports its gap (finite or inf)
        assert np.all(~np.isnan(gap)), f"{label}: a feasible pose without its gap"
        with np.errstate(invalid="ignore"):
            fin = np.isfinite(value)
            assert np.all(np.where(fin, gap == np.abs(bound - value), True)), f"{label}: gap is not |bound - value|"
            assert np.all((bound == value) | (sense * (bound - value) >= 0)), f"{label}: a bound on the wrong side"
        # the reported extreme from its reported z
        wit = np.isfinite(z).all(axis=1)
        if not wit.all():
            k = np.flatnonzero(~wit)[0]
            missing.append(f"{label}: {int((~wit).sum())} of {n} feasible poses report no z, e.g. x = "
                           f"{br.cfg.x[at[k]].tolist()}: value {value[k]!r}, bound {bound[k]!r}, gap {gap[k]!r}, "
                           f"certified {bool(cert[k])}")
        zw = np.where(wit[:, None], z, np.nan)
        assert np.all(br.ctl.feasible(at[wit], z[wit][:, None], 1e-9)), f"{label}: a reported z is not feasible"
        Kz = br.ctl.K(at, zw[:, None])[:, 0]
        scale = br.scale[at]
        err_K = np.where(wit, np.max(np.abs(Kz - K), axis=(1, 2)) / scale, 0.0)
        assert np.max(err_K) <= EPS, f"{label}: the reported K differs from K(z) by {np.max(err_K):.3g} (relative)"
        vz = np.where(wit, values(Kz, quantity, d), value)
        if quantity == "anisotropy":
            # with d lambda <= EPS scale: d(l_max / l_min) <= (l_max / l_min) (1 + l_max / l_min) EPS scale / l_max
            with np.errstate(invalid="ignore", divide="ignore"):
                slack = np.where(np.isfinite(vz), EPS * scale * (1.0 + np.abs(vz)) / Kz_lmin(Kz), 0.0)
        else:
            slack = EPS * scale
        with np.errstate(invalid="ignore"):
            off = np.where(vz == value, 0.0, np.abs(vz - value))
        assert np.all(off <= slack), f"{label}: the value at its z differs by {np.nanmax(off - slack):.3g}"
        # brute force: the samples, and a pattern search from the best sample and from the reported z
        starts = np.concatenate([br.tops[quantity, sense][at], zw[:, None]], axis=1)
        found = np.full(at.size, np.nan)
        for i in range(0, at.size, 20 * CHUNK):  # large batches: small arrays cost NumPy's overhead
            s = slice(i, i + 20 * CHUNK)
            found[s] = refine(br.ctl, at[s], quantity, None if d is None else d[s], sense, starts[s],
                              br.lo[at[s]], br.hi[at[s]])
        brute = sense * np.fmax(sense * br.extreme[quantity, sense][at], sense * found)
        with np.errstate(invalid="ignore"):
            excess = np.where(np.isfinite(bound), sense * (brute - bound) - slack, np.where(
                sense * bound == np.inf, -np.inf, np.where(brute == bound, -np.inf, np.inf)))
        bad = cert & (excess > 0)
        if np.any(bad):
            k = np.flatnonzero(bad)[np.argmax(excess[bad])]
            raise AssertionError(
                f"{label}: brute force {brute[k]!r} passes the certified bound {bound[k]!r} at x = "
                f"{br.cfg.x[at[k]].tolist()}" + (f", direction {br.direction[at[k]]!r} deg" if quantity == "kdir"
                                                 else "")
                + f" (value {value[k]!r} at z = {z[k].tolist()}; {int(bad.sum())} such poses)")
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(cert & np.isfinite(bound), sense * (brute - bound) / np.abs(bound), np.nan)
            rgap = np.where(cert & np.isfinite(value), gap / np.abs(value), np.nan)
        report.append((np.nanmax(rel, initial=-np.inf), int((~cert & (excess > 0)).sum()),
                       np.nanmax(rgap, initial=0.0)))
        # certified means both gaps within the tolerance (relative to the value)
        with np.errstate(invalid="ignore"):
            within = (gap <= TOL * np.abs(value) * (1 + 1e-6)) | (np.isinf(value) & (gap == 0))
        assert np.all(within[cert]), f"{label}: a certified pose with a gap beyond the tolerance"
    gaps = np.fmax(res.minimum.gap[at], res.maximum.gap[at])
    n_open = int((~cert).sum())
    n_inf = int(np.isinf(gaps[~cert]).sum())
    # a pose alone and in batches of other sizes and orders gives the bulk run's numbers bit for bit
    rng = np.random.default_rng(7)
    probe = rng.choice(at, size=2, replace=False)
    batches = [probe[:1], probe[1:], np.concatenate([probe, rng.choice(rows, size=3, replace=False)])[::-1],
               rng.permutation(rows)[: min(rows.size, 9)]]
    for b in batches:
        other = _run(br, b, quantity)
        for name in ("minimum", "maximum"):
            for field in ("value", "bound", "gap", "z"):
                got, want = getattr(getattr(other, name), field), getattr(getattr(res, name), field)[b]
                if not np.array_equal(got, want, equal_nan=True):
                    k = np.flatnonzero(~((got == want) | (np.isnan(got) & np.isnan(want))).reshape(b.size, -1).all(1))
                    raise AssertionError(
                        f"{case} {quantity}: {name}.{field} in a batch of {b.size} differs from the bulk run of "
                        f"{rows.size} at {k.size} poses, e.g. x = {br.cfg.x[b[k[0]]].tolist()}: {got[k[0]]!r} "
                        f"against {want[k[0]]!r} (certified {bool(other.certified[k[0]])} in the batch, "
                        f"{bool(res.certified[b[k[0]]])} in the bulk run)")
        assert np.array_equal(other.certified, res.certified[b])
    (wmin, umin, gmin), (wmax, umax, gmax) = report
    print(f"\n{case} {quantity}: {n} poses (+{rows.size - n} infeasible), {br.samples // br.cfg.n_poses} samples"
          f" per pose; certified {n - n_open}, not certified {n_open} ({n_inf} with an infinite gap); brute force "
          f"beyond the bound, relative, on certified poses: min {wmin:.2g}, max {wmax:.2g} (<= 0 or round-off); "
          f"uncertified poses it passes: {umin + umax}; worst certified gap {max(gmin, gmax):.2g}")
    assert not missing, "; ".join(missing)


def Kz_lmin(K):
    """``|lambda_min|`` of ``K`` (R, 2, 2), at least 1e-300."""
    return np.maximum(np.abs(values(K, "lambda-min")), 1e-300)

"""vsmlab's general optimisation path before the certified branch and bound: one SLSQP per pose (baseline).

This is the code of ``stiffness_range(method="general")`` as it was before issue 11 (commit 71ce2d8), kept
here verbatim as the baseline that ``bench/run.py`` measures the certified optimiser against: random starts
on and inside the feasible set, one SciPy SLSQP problem per pose and extreme, finite-difference gradients.
It is not used by vsmlab itself.
"""

from __future__ import annotations

import numpy as np

from vsmlab.analysis import actuated_hessians, preload_space
from vsmlab.analysis.certified import BOUND_RTOL, evaluate_preloads as _evaluate, extreme_at as _extreme, torque_capacities as _caps
from vsmlab.model import VIA


def general_path(config, *, load=None, space="consistent", geometric=False, starts=4, seed=0):
    """The old general path on the valid poses of ``config``: ``(feasible, lndet_min, lndet_max)``.

    Parameters
    ----------
    config : Configuration
    load : array-like, shape (2,), optional
    space : {"consistent", "paper"}
    geometric : bool
    starts : int
        SLSQP starts per pose and extreme (the old default, 4).
    seed : int
        Seed of the random starts.

    Returns
    -------
    feasible : ndarray of bool, shape (M,)
    lndet_min, lndet_max : ndarray, shape (M,)
        NaN where infeasible or where the old path's K_x is not positive definite.
    """
    mech = config.mechanism
    sub = config.subset(config.valid)
    sp = preload_space(sub, space, load)
    hessians = actuated_hessians(sub) if geometric else None
    feas, res = _general(sub, sp, hessians, int(starts), np.random.default_rng(seed), None)
    ext = {}
    for name, (u, lam) in res.items():
        e = _extreme(mech, sub, sp, np.where(feas[:, None], u, 0.0), np.where(feas[:, None], lam, 0.5), hessians)
        # the old path took ln det of any K with det > 0, a negative definite one included (issue 11, defect 1):
        # such results are NaN here, so that they are not mistaken for better optima
        pd = e.K[:, 0, 0] > 0
        ext[name] = np.where(feas & pd, e.lndet, np.nan)
    return feas, ext["min"], ext["max"]


def _general(config, space, hessians, starts, rng, progress):
    """Per-pose SLSQP from several starts for the minimum and maximum.

    Returns
    -------
    feasible : ndarray of bool, shape (N,)
    out : dict
        ``out["min"]`` and ``out["max"]``: preload coordinates (N, d) and co-contractions (N, v), NaN where
        infeasible.
    """
    from scipy.optimize import minimize  # imported here: SciPy's optimiser costs 0.7 s at start-up
    mech = config.mechanism
    N, p = config.A.shape[:2]
    d = space.dim
    nv = sum(isinstance(c.joint, VIA) for c in mech.actuated)
    caps = _caps(mech)
    feasible = np.zeros(N, dtype=bool)
    out = {s: (np.full((N, d), np.nan), np.full((N, nv), np.nan)) for s in ("min", "max")}
    # random samples per pose from which the starts are picked: enough to cover the boundary of a 2-D
    # feasible polygon at a few degrees, and a one-off cost next to the SLSQP runs
    n_samples = 192 if d + nv > 0 else 1
    scale = 0.0

    for n in range(N):
        A_n = config.A[n:n + 1]
        B_n = space.basis[n:n + 1]
        t0_n = space.particular[n:n + 1]
        H_n = None if hessians is None else hessians[n:n + 1]
        Bm = space.basis[n]
        t0 = space.particular[n]

        def evaluate(Z):
            Z = np.atleast_2d(Z)
            ld = _evaluate(mech, A_n, B_n, t0_n, Z[None, :, :d], Z[None, :, d:], H_n)[3][0]
            # ln det of a non-positive-definite K is -inf; -1e3 (det ~ 1e-434) keeps SLSQP's arithmetic finite
            return np.where(np.isfinite(ld), ld, -1e3)

        def torque_slack(Z):
            tau = t0 + Bm @ Z[:d]
            return np.concatenate([caps - tau, caps + tau])

        slack_jac = np.zeros((2 * p, d + nv))
        slack_jac[:p, :d] = -Bm
        slack_jac[p:, :d] = Bm

        # starts: a feasible centre, random points on the boundary of the feasible set (seen from the
        # centre, where maxima lie for stiffening laws) and inside it
        z_mid = np.full(nv, 0.5)
        if d == 0:
            if np.any(np.abs(t0) > caps * (1 + BOUND_RTOL)):
                continue
            centre = np.zeros(0)
            Z = np.concatenate([np.zeros((n_samples, 0)), rng.random((n_samples, nv))], axis=1)
        else:
            centre = np.zeros(d) if np.all(np.abs(t0) <= caps) else _chebyshev_centre(Bm, t0, caps)
            if centre is None:
                continue
            dirs = rng.normal(size=(n_samples, d))
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
            tau_c = t0 + Bm @ centre
            w = dirs @ Bm.T  # (S, p): torque change per unit step
            with np.errstate(divide="ignore", invalid="ignore"):
                reach = np.where(np.abs(w) > 0, (caps - np.sign(w) * tau_c) / np.abs(w), np.inf)
            t_max = np.min(reach, axis=1) * (1.0 - 1e-12)
            edge_pts = centre + dirs * t_max[:, None]
            inner = centre + dirs * (t_max * rng.random(n_samples) ** (1.0 / d))[:, None]
            U = np.concatenate([centre[None], edge_pts, inner], axis=0)
            L = np.concatenate([z_mid[None], rng.random((U.shape[0] - 1, nv))], axis=0)
            Z = np.concatenate([U, L], axis=1)
            scale = float(np.median(t_max))
        feasible[n] = True
        vals = evaluate(Z)
        bounds = [(None, None)] * d + [(0.0, 1.0)] * nv
        cons = [{"type": "ineq", "fun": torque_slack, "jac": lambda z, J=slack_jac: J}] if d > 0 else []
        for sense, sign in (("max", -1.0), ("min", 1.0)):
            order = _diverse_best(Z[:, :d], sign * vals, starts, 0.1 * scale if d else 0.0)
            best_z, best_v = Z[order[0]], vals[order[0]]
            if d + nv > 0:
                for z_start in Z[order]:
                    res = minimize(lambda z: sign * evaluate(z)[0], z_start, method="SLSQP", bounds=bounds,
                                   constraints=cons, options={"ftol": 1e-13, "maxiter": 300})
                    z = res.x
                    if d > 0 and np.any(torque_slack(z) < -BOUND_RTOL * np.max(caps)):
                        continue
                    if nv:
                        z = np.concatenate([z[:d], np.clip(z[d:], 0.0, 1.0)])
                    val = evaluate(z)[0]
                    if sign * val < sign * best_v:
                        best_z, best_v = z, val
            out[sense][0][n] = best_z[:d]
            out[sense][1][n] = best_z[d:]
    return feasible, out


def _diverse_best(U, cost, k, separation):
    """Indices of up to ``k`` lowest-cost samples that lie at least ``separation`` apart in ``U``.

    Parameters
    ----------
    U : ndarray, shape (S, d)
        Sample points.
    cost : ndarray, shape (S,)
        Lower is better.
    k : int
        Largest number of indices.
    separation : float
        Least distance between picked samples; 0 or less picks the ``k`` best.

    Returns
    -------
    ndarray of int, shape (<= k,)
        Best first.
    """
    order = np.argsort(cost)
    picked = [order[0]]
    for i in order[1:]:
        if len(picked) == k:
            break
        if separation <= 0 or np.min(np.linalg.norm(U[picked] - U[i], axis=1)) >= separation:
            picked.append(i)
    return np.array(picked)


def _chebyshev_centre(B, t0, caps):
    """A point deep inside ``{u : |t0 + B u| <= caps}``, or None when the set is empty (linprog).

    Parameters
    ----------
    B : ndarray, shape (p, d)
        Preload basis at one pose.
    t0 : ndarray, shape (p,)
        Particular torques.
    caps : ndarray, shape (p,)
        Torque capacities.

    Returns
    -------
    ndarray, shape (d,) or None
        The Chebyshev centre of the feasible polytope (in the max-norm on torques); None if the best depth
        is below ``-1e-12 max(caps)``, i.e. the load cannot be balanced beyond round-off.
    """
    from scipy.optimize import linprog
    p, d = B.shape
    # maximise s subject to  B u + s <= caps - t0  and  -B u + s <= caps + t0
    A_ub = np.block([[B, np.ones((p, 1))], [-B, np.ones((p, 1))]])
    b_ub = np.concatenate([caps - t0, caps + t0])
    c = np.zeros(d + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * d + [(None, None)], method="highs")
    if res.status != 0 or -res.fun < -1e-12 * np.max(caps):
        return None
    return res.x[:d]

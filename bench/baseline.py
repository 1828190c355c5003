"""The per-pose baseline: one SciPy SLSQP problem per pose, written the way a user would.

This is the reference that ``bench/run.py`` times vsmlab's vectorised optimiser against.  It shares no code
with :mod:`vsmlab.optimisation`: it takes only the inverse-kinematics Jacobian ``A`` from
:func:`vsmlab.kinematics.configure` and the spring law of every SEA, and poses the zero-load problem of
SPEC section 6 directly in the spring deflections:

    variables    z = (gamma, u),  gamma in R^p (one deflection per SEA),  u in R^d (d = p - 2)
    constraints  s(gamma) = N u            (N: orthonormal basis of ker(A^T), scipy.linalg.null_space)
                 |gamma_j| <= gamma_max,j  (bounds)
    objective    max and min of  ln det(A^T diag(s'(gamma)) A)

With zero load the torques ``tau = s(gamma)`` must be self-equilibrated, ``A^T tau = 0``, which is the same as
``tau = N u``.  Each pose and each sense (max, min) is solved from ``starts`` random starts (gamma uniform in
its bounds, ``u = N^T s(gamma)``); the best feasible end point is kept.  Objective and constraint gradients are
analytic (``d ln det K / d gamma_j = s''(gamma_j) a_j^T K^-1 a_j``), so the baseline is not handicapped by
finite differences.

Only mechanisms whose actuated joints are all SEAs are handled (``3R^RR``, ``4R^RR``, ``2R^R^R``, ...).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import minimize

from vsmlab.errors import OptionError
from vsmlab.model import SEA

__all__ = ["BaselinePose", "BaselineRange", "solve_pose", "baseline_range", "FEASIBILITY_TOL"]

#: Largest accepted violation of ``s(gamma) = N u``, relative to the largest spring torque.
FEASIBILITY_TOL = 1e-9


@dataclass(frozen=True)
class BaselinePose:
    """Result of the baseline at one pose.

    Attributes
    ----------
    lndet_max, lndet_min : float
        Best ``ln det K_x`` found (NaN if no start ended feasible).
    gamma_at_max, gamma_at_min : ndarray, shape (p,)
        Spring deflections at the extremes.
    violation : float
        Largest ``|s(gamma) - N u|`` of the two kept end points, relative to the largest spring torque.
    failed_starts : int
        Starts (of ``2 * starts``) that ended infeasible or with a non-positive determinant.
    """

    lndet_max: float
    lndet_min: float
    gamma_at_max: np.ndarray
    gamma_at_min: np.ndarray
    violation: float
    failed_starts: int


@dataclass(frozen=True)
class BaselineRange:
    """Baseline results at a batch of poses.

    Attributes
    ----------
    lndet_max, lndet_min : ndarray, shape (N,)
    violation : ndarray, shape (N,)
    failed_starts : ndarray of int, shape (N,)
    seconds : float
        Wall time of the whole batch.
    """

    lndet_max: np.ndarray
    lndet_min: np.ndarray
    violation: np.ndarray
    failed_starts: np.ndarray
    seconds: float

    @property
    def sv(self) -> np.ndarray:
        """Stiffness variation ``lndet_max - lndet_min``, shape (N,)."""
        return self.lndet_max - self.lndet_min


def _sea_springs(mech):
    coords = mech.actuated
    bad = [c.label for c in coords if not isinstance(c.joint, SEA)]
    if bad:
        raise OptionError(f"the baseline handles SEA joints only; {mech.name!r} has other actuated joints: "
                          f"{', '.join(bad)}")
    return [c.joint.spring for c in coords]


def solve_pose(A, springs, *, starts: int = 3, rng=None, ftol: float = 1e-12, maxiter: int = 200) -> BaselinePose:
    """Maximise and minimise ``ln det(A^T diag(s'(gamma)) A)`` at one pose with SLSQP.

    Parameters
    ----------
    A : array-like, shape (p, 2)
        Inverse-kinematics Jacobian of the actuated coordinates at the pose.
    springs : sequence of SpringLaw, length p
        The spring of every SEA (``torque``, ``stiffness``, ``curvature``, ``gamma_max`` are used).
    starts : int, optional
        Random starts per sense (default 3).
    rng : numpy.random.Generator, optional
        Source of the starts (default ``np.random.default_rng(0)``).
    ftol, maxiter : optional
        SLSQP options.

    Returns
    -------
    BaselinePose
    """
    A = np.asarray(A, dtype=float)
    p = A.shape[0]
    if A.shape != (p, 2) or len(springs) != p:
        raise OptionError(f"A must have shape (p, 2) with one spring per row; got {A.shape} and {len(springs)}")
    if int(starts) < 1:
        raise OptionError(f"starts must be a positive integer, got {starts!r}")
    rng = np.random.default_rng(0) if rng is None else rng
    Nb = scipy.linalg.null_space(A.T)  # (p, d)
    d = Nb.shape[1]
    gmax = np.array([s.gamma_max for s in springs])
    tau_scale = float(max(abs(float(s.torque(s.gamma_max))) for s in springs))

    def s(g):
        return np.array([sp.torque(gj) for sp, gj in zip(springs, g)], dtype=float)

    def ds(g):
        return np.array([sp.stiffness(gj) for sp, gj in zip(springs, g)], dtype=float)

    def dds(g):
        return np.array([sp.curvature(gj) for sp, gj in zip(springs, g)], dtype=float)

    def lndet(z):
        K = A.T @ (ds(z[:p])[:, None] * A)
        sign, val = np.linalg.slogdet(K)
        return val if sign > 0 else -np.inf

    def objective(z, sense):
        g = z[:p]
        K = A.T @ (ds(g)[:, None] * A)
        sign, val = np.linalg.slogdet(K)
        if sign <= 0:  # outside the positive-definite region: a steep penalty that points back to gamma = 0
            return 1e3, np.concatenate([2.0 * g, np.zeros(d)])
        w = np.einsum("pi,ij,pj->p", A, np.linalg.inv(K), A)  # a_j^T K^-1 a_j
        grad = np.concatenate([dds(g) * w, np.zeros(d)])
        return -sense * val, -sense * grad

    def c_eq(z):
        return s(z[:p]) - Nb @ z[p:]

    def c_eq_jac(z):
        return np.hstack([np.diag(ds(z[:p])), -Nb])

    bounds = [(-gm, gm) for gm in gmax] + [(None, None)] * d
    cons = [{"type": "eq", "fun": c_eq, "jac": c_eq_jac}] if d > 0 else []
    best = {}
    failed = 0
    for sense in (+1.0, -1.0):  # +1: maximise, -1: minimise
        best_val, best_z, best_viol = np.nan, np.full(p + d, np.nan), np.nan
        for _ in range(int(starts)):
            g0 = rng.uniform(-gmax, gmax)
            z0 = np.concatenate([g0, Nb.T @ s(g0)])
            if d > 0:
                res = minimize(objective, z0, args=(sense,), jac=True, method="SLSQP", bounds=bounds,
                               constraints=cons, options={"ftol": ftol, "maxiter": maxiter})
                z = res.x
            else:  # no preload space: the only feasible torques are zero
                z = np.zeros(p)
            z = np.concatenate([np.clip(z[:p], -gmax, gmax), z[p:]])
            viol = float(np.max(np.abs(c_eq(z)), initial=0.0)) / tau_scale
            val = lndet(z)
            if viol > FEASIBILITY_TOL or not np.isfinite(val):
                failed += 1
                continue
            if np.isnan(best_val) or sense * val > sense * best_val:
                best_val, best_z, best_viol = val, z, viol
        best[sense] = (best_val, best_z[:p], best_viol)
    viols = [best[sense][2] for sense in (1.0, -1.0) if not np.isnan(best[sense][2])]
    return BaselinePose(float(best[1.0][0]), float(best[-1.0][0]), best[1.0][1], best[-1.0][1],
                        float(max(viols)) if viols else np.nan, failed)


def baseline_range(config, *, starts: int = 3, seed: int = 0, **options) -> BaselineRange:
    """Run :func:`solve_pose` at every pose of a configuration, one pose after the other.

    Parameters
    ----------
    config : vsmlab.Configuration
        Poses with ``A`` of shape (N, p, 2); every actuated joint must be an SEA.
    starts : int, optional
        Random starts per pose and sense (default 3).
    seed : int, optional
        Seed of ``np.random.default_rng`` for the starts (one generator for the whole batch).
    **options
        Passed to :func:`solve_pose` (``ftol``, ``maxiter``).

    Returns
    -------
    BaselineRange
        Arrays of shape (N,); ``seconds`` is the wall time of the loop.
    """
    springs = _sea_springs(config.mechanism)
    rng = np.random.default_rng(seed)
    n = config.n_poses
    out = np.full((3, n), np.nan)
    failed = np.zeros(n, dtype=int)
    t0 = time.perf_counter()
    for i in range(n):
        r = solve_pose(config.A[i], springs, starts=starts, rng=rng, **options)
        out[:, i] = (r.lndet_max, r.lndet_min, r.violation)
        failed[i] = r.failed_starts
    seconds = time.perf_counter() - t0
    return BaselineRange(out[0], out[1], out[2], failed, seconds)

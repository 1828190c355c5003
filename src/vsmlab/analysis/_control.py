r"""Stiffness control: the preload (and co-contractions) that give a wanted stiffness at a pose.

The unknown is the control vector ``z = (u, sigma)`` of :mod:`vsmlab.analysis.certified._spring_space` (the preload,
then one co-contraction per VIA), in the feasible polytope ``{z : |t_s(z)| <= s(gamma_max)}``.  A target is
one of

- a full ``K_x`` (``kxx, kxy, kyy``): the residual is ``vec(logm K(z) - logm K_t)`` (log-Euclidean; ``vec``
  scales the off-diagonal by ``sqrt 2`` so that its norm is the Frobenius norm);
- ``ln det K_x = V``: the residual is ``ln det K(z) - V``;
- ``k_d = V`` along a direction: the residual is ``d^T K(z) d - V``.

Every pose is solved at once (rows = pose x start, flat arrays):

1. *starts*: a grid over the feasible polytope and its vertices (and, for a scalar target outside the
   certified range, the extreme that is nearest); the best few per pose;
2. *least squares*: projected Levenberg-Marquardt on ``|r(z)|^2`` (active springs at their capacity that the
   step would push further are held, the rest of the step is cut by a ratio test);
3. *least energy*: where the target leaves freedom (a scalar target and ``m >= 2``), a projected gradient
   descent of the stored spring energy along ``r(z) = 0``, restored by Gauss-Newton after every step;
4. *choice*: per pose the smallest error; among errors within :data:`REACH_RTOL` the least energy; among
   energies within :data:`ENERGY_RTOL` (relative) the largest first control coordinate (then the second, ...).

Along a path (:func:`preload_path`) continuity takes precedence over the least energy: every row after the
first is continued from the previous row, and steps 3 and 4 take the preload whose spring torques are nearest
to the previous row's instead of the least-energy one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._shared import check_progress, report_progress
from ..errors import InputError
from ..model import VIA
from .certified import (SpringSpace, check_direction, directional_range, eig_parts, feasibility_step, grid_points,
                        initial_box, spring_space, spring_state, stiffness_range, unit_direction)
from ._kinematics import Configuration
from ._minors import lndet_spd
from ._stiffness import quadratic_form

__all__ = ["PreloadResult", "preload_for", "PathResult", "preload_path", "JUMP_THRESHOLD", "parse_target", "REACH_RTOL", "ENERGY_RTOL", "TARGET_KINDS"]

#: A target counts as reachable when the achieved error is at most this (relative to the target's scale:
#: ``max(1, |V|)`` for a scalar, 1 for the log-Euclidean distance, which is already relative).
REACH_RTOL = 1e-8
#: The kinds of target, by their columns (CSV) and keys (dict).
TARGET_KINDS = {"K": ("kxx", "kxy", "kyy"), "lndet": ("lndet",), "kdir": ("direction_deg", "kdir")}
#: Energies within this (relative) count as equal; among them the largest control coordinates win (rounded to
#: 1e-6: the nearest point of an unreachable target is determined only to about that where the distance is flat).
ENERGY_RTOL = 1e-7
#: Grid points per control coordinate of the starts, and the starts kept per pose.
_GRID = {1: 33, 2: 9}
_KEEP = 8
_LM_ITERATIONS = 60
_ENERGY_ITERATIONS = 80


@dataclass(frozen=True)
class PreloadResult:
    """The preload that gives a target stiffness at every pose (the fields of ``vsmlab preload``'s JSON).

    Attributes
    ----------
    design : str
    solution : tuple of int
    x : ndarray, shape (N, 2)
    load : ndarray, shape (2,)
    target : dict
        The target as given: ``{"kxx", "kxy", "kyy"}``, ``{"lndet"}`` or ``{"direction_deg", "kdir"}``.
    reachable : ndarray of bool, shape (N,)
        The target is hit to :data:`REACH_RTOL`; otherwise the result is the nearest reachable stiffness.
    K : ndarray, shape (N, 2, 2)
        The achieved ``K_x``.
    lndet : ndarray, shape (N,)
    error : ndarray, shape (N,)
        ``||logm K - logm K_t||_F`` for a full ``K_x`` target, the absolute difference for a scalar one.
    preload : ndarray, shape (N, d)
        The preload coordinates ``u``.
    torque : ndarray, shape (N, p)
        Net joint torques.
    deflection : ndarray, shape (N, n_springs)
        Spring deflections (``Mechanism.spring_labels`` order).
    motor : ndarray, shape (N, n_springs)
        Motor positions: an SEA's ``q - gamma``; a VIA's ``q - gamma_1`` and ``q + gamma_2`` (SPEC section 11).
    spring_energy : ndarray, shape (N,)
        Energy stored in the springs.
    cocontraction : ndarray, shape (N, v)
        Every VIA's ``sigma = t_1 + t_2`` (the sum of its spring torques).
    valid : ndarray of bool, shape (N,)
        The pose is in the workspace and the springs can hold the load (elsewhere every field is NaN).
    """

    design: str
    solution: tuple
    x: np.ndarray
    load: np.ndarray
    target: dict
    reachable: np.ndarray
    K: np.ndarray
    lndet: np.ndarray
    error: np.ndarray
    preload: np.ndarray
    torque: np.ndarray
    deflection: np.ndarray
    motor: np.ndarray
    spring_energy: np.ndarray
    cocontraction: np.ndarray
    valid: np.ndarray

    @property
    def z(self) -> np.ndarray:
        """The control vector ``(preload, cocontraction)``, shape (N, m)."""
        return np.concatenate([self.preload, self.cocontraction], axis=1)


# --------------------------------------------------------------------------------------------------
# targets
# --------------------------------------------------------------------------------------------------
def parse_target(target, n: int):
    """The kind and per-pose values of a target.

    Parameters
    ----------
    target : array-like or dict
        A matrix ``K`` (shape (2, 2) or (n, 2, 2)); or a dict with ``"K"``, or ``"kxx", "kxy", "kyy"``, or
        ``"lndet"``, or ``"direction_deg", "kdir"`` (numbers, or arrays of n).
    n : int
        Number of poses.

    Returns
    -------
    kind : {"K", "lndet", "kdir"}
    values : dict of ndarray
        ``{"K": (n, 2, 2)}``, ``{"lndet": (n,)}`` or ``{"d": (n, 2), "direction_deg": (n,), "kdir": (n,)}``.
    given : dict
        The target as given, with the keys of :data:`TARGET_KINDS`.

    Raises
    ------
    InputError
        For anything else, a non-finite value, or a ``K`` that is not symmetric positive definite.
    """
    if isinstance(target, dict):
        keys = set(target)
        if keys == {"K"}:
            return parse_target(target["K"], n)
        for kind, cols in TARGET_KINDS.items():
            if keys == set(cols):
                break
        else:
            allowed = "; ".join(", ".join(c) for c in TARGET_KINDS.values())
            raise InputError(f"target {sorted(keys)} must have the keys of one kind: {allowed} (or K)")
        vals = {}
        for c in cols:
            try:
                v = np.broadcast_to(np.asarray(target[c], dtype=float), (n,)).copy()
            except (TypeError, ValueError):
                raise InputError(f"target {c}={target[c]!r} must be a number or one per pose ({n})") from None
            if c == "direction_deg":
                check_direction(v)
            elif not np.all(np.isfinite(v)):
                raise InputError(f"target {c}={target[c]!r} must be finite")
            vals[c] = v
        given = {c: target[c] for c in cols}
        if kind == "K":
            K = np.empty((n, 2, 2))
            K[:, 0, 0], K[:, 0, 1], K[:, 1, 0], K[:, 1, 1] = vals["kxx"], vals["kxy"], vals["kxy"], vals["kyy"]
            _check_spd(K, target)
            return "K", {"K": K}, given
        if kind == "lndet":
            return "lndet", {"lndet": vals["lndet"]}, given
        return "kdir", {"d": unit_direction(vals["direction_deg"]), "direction_deg": vals["direction_deg"],
                        "kdir": vals["kdir"]}, given
    try:
        K = np.asarray(target, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"target {target!r} must be a 2x2 stiffness matrix or a dict of a target kind") from None
    if K.shape not in ((2, 2), (n, 2, 2)):
        raise InputError(f"target K must have shape (2, 2) or ({n}, 2, 2), got {K.shape}")
    K = np.broadcast_to(K, (n, 2, 2)).copy()
    if not np.all(np.isfinite(K)):
        raise InputError("target K must be finite")
    if np.any(np.abs(K[:, 0, 1] - K[:, 1, 0]) > 1e-12 * np.max(np.abs(K), axis=(1, 2))):
        raise InputError("target K must be symmetric (kxy = kyx)")
    _check_spd(K, target)
    K[:, 1, 0] = K[:, 0, 1]
    given = {"kxx": K[:, 0, 0] if n > 1 else float(K[0, 0, 0]), "kxy": K[:, 0, 1] if n > 1 else float(K[0, 0, 1]),
             "kyy": K[:, 1, 1] if n > 1 else float(K[0, 1, 1])}
    return "K", {"K": K}, given


def _check_spd(K, target):
    mean, rad = eig_parts(K[:, 0, 0], K[:, 0, 1], K[:, 1, 1])
    if np.any(mean - rad <= 0):
        bad = int(np.argmax(mean - rad <= 0))
        e = (mean - rad)[bad], (mean + rad)[bad]
        raise InputError(f"target K = [[{K[bad, 0, 0]:g}, {K[bad, 0, 1]:g}], [{K[bad, 1, 0]:g}, {K[bad, 1, 1]:g}]] "
                         f"is not positive definite (eigenvalues {e[0]:.6g}, {e[1]:.6g}); a stiffness target must be "
                         "symmetric positive definite (kxx > 0, kxx kyy > kxy^2)")


# --------------------------------------------------------------------------------------------------
# residuals
# --------------------------------------------------------------------------------------------------
def logm_vec(K, dK=None):
    """``vec(logm K)`` of SPD 2x2 matrices (R, 2, 2) and, with ``dK`` (R, m, 2, 2), its derivative (R, 3, m).

    ``vec(M) = (M11, sqrt 2 M12, M22)``.  The derivative is Daleckii-Krein's: ``V (F o (V^T E V)) V^T`` with
    ``F_ii = 1 / lambda_i`` and ``F_12 = (log lambda_1 - log lambda_2) / (lambda_1 - lambda_2)``.
    """
    a, b, c = K[:, 0, 0], K[:, 0, 1], K[:, 1, 1]
    mean, rad = eig_parts(a, b, c)
    lam = np.stack([mean - rad, mean + rad], axis=-1)
    ok = lam[:, 0] > 0
    theta = 0.5 * np.arctan2(2.0 * b, a - c)
    ct, st = np.cos(theta), np.sin(theta)
    V = np.stack([np.stack([-st, ct], axis=-1), np.stack([ct, st], axis=-1)], axis=-1)  # columns: min, max
    with np.errstate(divide="ignore", invalid="ignore"):
        ll = np.log(np.where(ok[:, None], lam, 1.0))
    L = (V * ll[:, None, :]) @ np.swapaxes(V, 1, 2)
    vec = _vec(L)
    if dK is None:
        return vec, ok, None
    with np.errstate(divide="ignore", invalid="ignore"):
        diff = lam[:, 1] - lam[:, 0]
        close = diff <= 1e-9 * np.abs(lam[:, 1])
        f12 = np.where(close, 2.0 / (lam[:, 0] + lam[:, 1]), (ll[:, 1] - ll[:, 0]) / np.where(close, 1.0, diff))
        F = np.stack([np.stack([1.0 / lam[:, 0], f12], -1), np.stack([f12, 1.0 / lam[:, 1]], -1)], -1)
    Vt = np.swapaxes(V, 1, 2)[:, None]
    D = V[:, None] @ (F[:, None] * (Vt @ dK @ V[:, None])) @ Vt
    return vec, ok, np.moveaxis(_vec(D), 1, -1)


def _vec(M):
    return np.stack([M[..., 0, 0], math.sqrt(2.0) * M[..., 0, 1], M[..., 1, 1]], axis=-1)


class Residual:
    """The residual ``r(z)`` of a target and its Jacobian, for rows at poses ``pose``."""

    def __init__(self, kind, values):
        self.kind = kind
        self.values = values
        self.q = 3 if kind == "K" else 1
        if kind == "K":
            self.tvec = logm_vec(values["K"])[0]

    def __call__(self, st, pose, jacobian=True):
        """``(r (R, q), J (R, q, m) or None, ok (R,))``; ``ok`` False where ``r`` is undefined (K not PD)."""
        K, dK = st.K, (st.dK if jacobian else None)
        if self.kind == "K":
            vec, ok, D = logm_vec(K, dK)
            return vec - self.tvec[pose], D, ok
        # a scalar target counts only at an admissible preload: K_x positive definite (Sylvester; always so
        # without the geometric term)
        det = K[:, 0, 0] * K[:, 1, 1] - K[:, 0, 1] ** 2
        ok = (det > 0) & (K[:, 0, 0] > 0)
        if self.kind == "lndet":
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.log(np.where(ok, det, 1.0)) - self.values["lndet"][pose]
                J = None
                if jacobian:
                    inv = np.stack([np.stack([K[:, 1, 1], -K[:, 0, 1]], -1), np.stack([-K[:, 1, 0], K[:, 0, 0]], -1)],
                                   -1) / np.where(ok, det, 1.0)[:, None, None]
                    J = np.einsum("rij,raji->ra", inv, dK)[:, None, :]
            return r[:, None], J, ok
        d = self.values["d"][pose]
        r = quadratic_form(d, K) - self.values["kdir"][pose]  # in one order: the same alone and in a batch
        J = quadratic_form(d[:, None, :], dK)[:, None, :] if jacobian else None
        return r[:, None], J, ok

    def error(self, st, pose):
        """The reported error: log-Euclidean distance or absolute difference, NaN where undefined."""
        r, _, ok = self(st, pose, jacobian=False)
        return np.where(ok, np.linalg.norm(r, axis=-1), np.inf)

    def scale(self, pose):
        """The scale the reach tolerance is relative to, shape (R,)."""
        if self.kind == "K":
            return np.ones(pose.shape)
        v = self.values["lndet" if self.kind == "lndet" else "kdir"][pose]
        return np.maximum(1.0, np.abs(v))


# --------------------------------------------------------------------------------------------------
# solvers (flat rows)
# --------------------------------------------------------------------------------------------------
def _blocking(ss, pose, z, descent):
    """Normals (R, 2S, m) of the springs at their capacity that ``descent`` (R, m) pushes further (others 0)."""
    t = ss.torques(pose, z)
    B = ss.basis[pose]
    normals = np.concatenate([B, -B], axis=1)
    at_cap = np.concatenate([t >= ss.caps * (1 - 1e-10), t <= -ss.caps * (1 - 1e-10)], axis=1)
    pushes = np.einsum("rcm,rm->rc", normals, descent) > 0
    return np.where((at_cap & pushes)[..., None], normals, 0.0)


def _null_projector(N):
    """Projector onto the null space of the rows of ``N`` (R, c, m), shape (R, m, m)."""
    m = N.shape[-1]
    P = np.broadcast_to(np.eye(m), N.shape[:1] + (m, m)).copy()
    busy = np.any(N != 0, axis=(1, 2))
    if np.any(busy):
        Nb = N[busy]
        P[busy] -= np.linalg.pinv(Nb, rcond=1e-10) @ Nb
    return P


def _least_squares(ss, pose, z, res, iterations=_LM_ITERATIONS):
    """Projected Levenberg-Marquardt on ``|r(z)|^2`` from every row of ``z`` (R, m), within the polytope."""
    R, m = z.shape
    if m == 0 or R == 0:
        return z
    z = z.copy()
    st = spring_state(ss, pose, z, energy=False)
    r, J, ok = res(st, pose)
    phi = np.where(ok, np.sum(r * r, axis=-1), np.inf)
    mu = np.full(R, 1e-3)
    live = np.arange(R)
    eye = np.eye(m)
    for _ in range(iterations):
        if live.size == 0:
            break
        rl, Jl, zl, pl = r[live], J[live], z[live], pose[live]
        g = np.einsum("rqm,rq->rm", Jl, rl)
        H = np.einsum("rqa,rqb->rab", Jl, Jl)
        big = phi[live] > 1e-10  # a residual that stays: Newton's Hessian (the Gauss-Newton one is poor there)
        if np.any(big):
            H[big] = _newton_hessian(ss, pl[big], zl[big], g[big], H[big], res)
        P = _null_projector(_blocking(ss, pl, zl, -g))
        Hp = P @ H @ P
        scale = np.maximum(np.trace(H, axis1=1, axis2=2) / m, 1e-300)
        step = -np.linalg.solve(Hp + (mu[live] * scale)[:, None, None] * eye, np.einsum("rab,rb->ra", P, g)[..., None])[..., 0]
        step = np.where(np.isfinite(step), np.einsum("rab,rb->ra", P, step), 0.0)
        alpha = feasibility_step(ss, pl, zl, step)
        zt = zl + alpha[:, None] * step
        stt = spring_state(ss, pl, zt, energy=False)
        rt, Jt, okt = res(stt, pl)
        phit = np.where(okt, np.sum(rt * rt, axis=-1), np.inf)
        acc = phit < phi[live]
        idx = live[acc]
        z[idx], r[idx], J[idx], phi[idx] = zt[acc], rt[acc], Jt[acc], phit[acc]
        mu[idx] = np.maximum(mu[idx] * 0.2, 1e-12)
        mu[live[~acc]] *= 8.0
        size = np.linalg.norm(alpha[:, None] * step, axis=-1)
        tiny = (size <= 1e-14 * (1.0 + np.linalg.norm(zl, axis=-1))) & ~acc
        done = (phi[live] <= 1e-30) | tiny | (mu[live] > 1e12)
        live = live[~done]
    return z


def _newton_hessian(ss, pose, z, g, H_gn, res):
    """The Hessian of ``|r|^2 / 2`` by forward differences of its exact gradient ``J^T r`` where it is positive
    definite, else the Gauss-Newton ``J^T J`` (shapes (R, m, m))."""
    R, m = z.shape
    _, half = initial_box(ss)
    h = 1e-7 * np.maximum(np.max(half[pose], axis=1), 1e-300)
    cols = []
    for a in range(m):
        zp = z.copy()
        zp[:, a] += h
        hs = np.where(ss.feasible(pose, zp, 0.0), h, -h)  # backwards at a spring's capacity
        zp[:, a] = z[:, a] + hs
        st = spring_state(ss, pose, zp, energy=False)
        r, J, ok = res(st, pose)
        with np.errstate(invalid="ignore", over="ignore"):  # rows where r is undefined (ok False) are NaN anyway
            cols.append(np.where(ok[:, None], (np.einsum("rqm,rq->rm", J, r) - g) / hs[:, None], np.nan))
    H = np.stack(cols, axis=-1)
    H = 0.5 * (H + np.swapaxes(H, 1, 2))
    ok = np.all(np.isfinite(H), axis=(1, 2))
    ok[ok] = np.all(np.linalg.eigvalsh(H[ok]) > 0, axis=-1)
    return np.where(ok[:, None, None], H, H_gn)


def _restore(ss, pose, z, res, iterations=6):
    """Gauss-Newton (minimum-norm steps) back onto ``r(z) = 0`` from nearby rows ``z``, within the polytope."""
    for _ in range(iterations):
        st = spring_state(ss, pose, z, energy=False)
        r, J, ok = res(st, pose)
        step = -np.einsum("rmq,rq->rm", np.linalg.pinv(J, rcond=1e-12), r)
        step = np.where(ok[:, None] & np.isfinite(step), step, 0.0)
        z = z + feasibility_step(ss, pose, z, step)[:, None] * step
    return z


class _Energy:
    """The stored spring energy and its gradient in ``z``: the tie-break of :func:`preload_for`."""

    needs_energy = True

    def __call__(self, ss, st, pose):
        return st.energy, st.denergy


class _Distance:
    """``|t(z) - anchor|^2 / 2`` in the spring torques and its gradient: the tie-break along a path (the nearest
    to the previous row).  ``anchor`` (n, S) holds one row of spring torques per pose."""

    needs_energy = False

    def __init__(self, anchor):
        self.anchor = anchor

    def __call__(self, ss, st, pose):
        diff = st.torque - self.anchor[pose]
        return 0.5 * np.sum(diff * diff, axis=-1), np.einsum("rsm,rs->rm", ss.basis[pose], diff)


_ENERGY = _Energy()


def _least_energy(ss, pose, z, res, tol, iterations=_ENERGY_ITERATIONS, objective=_ENERGY):
    """Projected gradient descent of ``objective`` (default the spring energy) along ``r(z) = 0`` (rows that
    hit the target); ``objective(ss, state, pose)`` gives the value (R,) and the gradient (R, m)."""
    R, m = z.shape
    if R == 0:
        return z
    energy = objective.needs_energy
    centre, half = initial_box(ss)
    h = 0.05 * np.max(half[pose], axis=1)
    floor = 1e-11 * np.max(half[pose], axis=1)
    st = spring_state(ss, pose, z, energy=energy)
    U = objective(ss, st, pose)[0]
    live = np.arange(R)
    for _ in range(iterations):
        if live.size == 0:
            break
        pl, zl = pose[live], z[live]
        stl = spring_state(ss, pl, zl, energy=energy)
        _, J, _ = res(stl, pl)
        grad = objective(ss, stl, pl)[1]
        T = _null_projector(J)
        descent = -np.einsum("rab,rb->ra", T, grad)
        T = T @ _null_projector(_blocking(ss, pl, zl, descent))
        descent = -np.einsum("rab,rb->ra", T, grad)
        norm = np.linalg.norm(descent, axis=-1)
        stop = norm <= 1e-14 * (1.0 + np.abs(U[live]))
        step = descent / np.where(stop, 1.0, norm)[:, None] * h[live][:, None]
        zt = zl + feasibility_step(ss, pl, zl, step)[:, None] * step
        zt = _restore(ss, pl, zt, res)
        stt = spring_state(ss, pl, zt, energy=energy)
        err = res.error(stt, pl)
        Ut = objective(ss, stt, pl)[0]
        acc = (Ut < U[live]) & (err <= tol[live]) & ~stop
        idx = live[acc]
        z[idx], U[idx] = zt[acc], Ut[acc]
        h[idx] *= 1.6
        h[live[~acc]] *= 0.3
        live = live[~stop & (h[live] > floor[live])]
    return z


# --------------------------------------------------------------------------------------------------
# the public entry point
# --------------------------------------------------------------------------------------------------
def preload_for(config: Configuration, *, target, load=None, space: str = "consistent", geometric: bool = False,
                start=None, local: bool = False) -> PreloadResult:
    r"""The preload (and VIA co-contractions) that give a target stiffness at every pose (SPEC section 11).

    Parameters
    ----------
    config : Configuration
        Poses (those that are not ``config.valid`` get NaN and ``reachable`` False).
    target : array-like or dict
        A stiffness matrix ``K`` (shape (2, 2), or (N, 2, 2) one per pose), or a dict of one kind:
        ``{"kxx", "kxy", "kyy"}``, ``{"lndet"}``, ``{"direction_deg", "kdir"}`` (numbers, or arrays of N).
    load : array-like, shape (2,), optional
        End-effector load.
    space : {"consistent", "paper"}, optional
    geometric : bool, optional
        Include the geometric term.
    start : array-like, shape (N, m), optional
        A control vector per pose to start from as well (a path's previous row); NaN rows are ignored.
    local : bool, optional
        With ``start``: search from it alone (a continuation: the nearest solution of the branch it is on),
        without the grid of starts and the certified range of a scalar target.

    Returns
    -------
    PreloadResult
        Where the target is reachable it is hit to :data:`REACH_RTOL`; elsewhere the nearest reachable
        stiffness (log-Euclidean distance for ``K``, absolute difference for a scalar).  Where many preloads
        hit the target (or are equally near) the one of least stored spring energy is returned, and among
        equal energies (within :data:`ENERGY_RTOL`, relative) the one with the largest first control coordinate.

    Raises
    ------
    InputError
        For a target that is not one of the kinds, not finite, or (``K``) not symmetric positive definite; a
        NaN direction; a bad load.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> cfg = vsmlab.configure(vsmlab.design("4R^RR"), [[0.0, 0.0]], (1, 1, 1, 1))
    >>> res = vsmlab.preload_for(cfg, target={"lndet": 9.0})
    >>> bool(res.reachable[0]), round(float(res.lndet[0]), 10)
    (True, 9.0)
    """
    return _preload(config, target=target, load=load, space=space, geometric=geometric, start=start, local=local)


def _preload(config, *, target, load=None, space="consistent", geometric=False, start=None, local=False,
             anchor=None):
    """:func:`preload_for`, and with ``anchor`` (N, n_springs spring torques; a path's previous row) the tie-break
    of a path: where many preloads hit the target, the one whose spring torques are nearest to ``anchor``
    (found by a descent of that distance along the target's level set) instead of the least-energy one."""
    mech = config.mechanism
    N = config.n_poses
    kind, values, given = parse_target(target, N)
    valid = config.valid
    idx = np.flatnonzero(valid)
    sub = config.subset(valid)
    ss = spring_space(sub, space=space, load=load, geometric=geometric)
    n, m = ss.n_poses, ss.m
    vals = {k: v[valid] for k, v in values.items()}
    extra_pose, extra_z = np.zeros(0, dtype=np.intp), np.zeros((0, m))
    if local and start is None:
        raise InputError("local=True needs a start (the control vector to continue from)")
    if kind != "K" and n and m and not local:
        # a scalar target: its reachable values form the certified range [min, max]; outside it the nearest is
        # the nearer extreme, which joins the starts
        key = "lndet" if kind == "lndet" else "kdir"
        lo, hi, zlo, zhi = _scalar_range(sub, ss, kind, vals, load, space, geometric)
        V = vals[key]
        vals = dict(vals, **{key: np.clip(V, lo, hi)})
        vals["given"] = V
        extra_pose = np.concatenate([np.arange(n), np.arange(n)])
        extra_z = np.concatenate([zlo, zhi])
    res = Residual(kind, vals)
    pose, z = grid_points(ss, _GRID.get(m, 5)) if not local else (np.zeros(0, dtype=np.intp), np.zeros((0, m)))
    if start is not None and m:
        s = np.asarray(start, dtype=float).reshape(N, m)[valid]
        extra_pose = np.concatenate([extra_pose, np.arange(n)])
        extra_z = np.concatenate([extra_z, s])
    keep = np.all(np.isfinite(extra_z), axis=1)
    keep[keep] = ss.feasible(extra_pose[keep], extra_z[keep], 1e-9)
    pose = np.concatenate([pose, extra_pose[keep]])
    z = np.concatenate([z, extra_z[keep]])
    held = np.zeros(n, dtype=bool)
    held[pose] = True
    if m:
        pose, z = _best_starts(ss, pose, z, res, n)
        z = _least_squares(ss, pose, z, res)
    st = spring_state(ss, pose, z)
    err = res.error(st, pose)
    tol = REACH_RTOL * res.scale(pose)
    hit = err <= tol
    objective = _ENERGY
    if anchor is not None:
        objective = _Distance(np.asarray(anchor, dtype=float).reshape(N, -1)[valid])
    if m > res.q and np.any(hit):
        z[hit] = _least_energy(ss, pose[hit], z[hit], res, tol[hit], objective=objective)
        st = spring_state(ss, pose, z)
        err = res.error(st, pose)
    key = st.energy if anchor is None else objective(ss, st, pose)[0]
    pick = _choose(pose, z, err, key, tol, n)
    out = _result_fields(ss, sub, pick, pose, z, st, held)
    # the error against the target as given (a scalar outside the range: the distance to it)
    has = pick >= 0
    if kind == "K":
        chosen_err = np.where(has, err[np.where(has, pick, 0)], np.nan)
        scale = np.ones(n)
    else:
        V = vals.get("given", vals["lndet" if kind == "lndet" else "kdir"])
        achieved = out["lndet"] if kind == "lndet" else quadratic_form(vals["d"], out["K"])
        chosen_err = np.abs(achieved - V)
        scale = np.maximum(1.0, np.abs(V))
    reach = has & (chosen_err <= REACH_RTOL * scale)
    fields = {}
    for name, arr in dict(out, error=chosen_err, reachable=reach).items():
        dtype = bool if arr.dtype == bool else float
        full = np.zeros((N,) + arr.shape[1:], dtype=bool) if dtype is bool else np.full((N,) + arr.shape[1:], np.nan)
        full[idx] = arr
        fields[name] = full
    fields["valid"] = np.zeros(N, dtype=bool)
    fields["valid"][idx] = held
    return PreloadResult(mech.name, tuple(config.solution), config.x, ss.load, given, fields["reachable"], fields["K"],
                         fields["lndet"], fields["error"], fields["preload"], fields["torque"], fields["deflection"],
                         fields["motor"], fields["spring_energy"], fields["cocontraction"], fields["valid"])


def _scalar_range(sub, ss, kind, vals, load, space, geometric):
    """Certified range of a scalar target's quantity and the control vectors of its extremes."""
    n = ss.n_poses
    if kind == "kdir":
        rng = directional_range(sub, "kdir", direction=vals["direction_deg"], load=load, space=space,
                                geometric=geometric)
        return rng.minimum.value, rng.maximum.value, rng.minimum.z, rng.maximum.z
    rng = stiffness_range(sub, load=load, space=space, geometric=geometric)
    zs = []
    for ext in (rng.minimum, rng.maximum):
        sigma = []
        col = 0
        for c in sub.mechanism.actuated:
            if isinstance(c.joint, VIA):
                t = c.joint.spring.torque(ext.deflection[:, col:col + 2])
                sigma.append(t[:, 0] + t[:, 1])
            col += c.joint.n_springs
        zs.append(np.concatenate([ext.preload, np.stack(sigma, axis=1) if sigma else np.zeros((n, 0))], axis=1))
    lo = np.where(np.isneginf(rng.minimum.lndet), -np.inf, rng.minimum.lndet)
    return lo, rng.maximum.lndet, zs[0], zs[1]


def _best_starts(ss, pose, z, res, n):
    """The :data:`_KEEP` starts of least residual per pose (rows grouped by pose)."""
    st = spring_state(ss, pose, z, energy=False)
    r, _, ok = res(st, pose, jacobian=False)
    phi = np.where(ok, np.sum(r * r, axis=-1), np.inf)
    order = np.lexsort((phi, pose))
    pose, z = pose[order], z[order]
    rank = np.arange(pose.size) - np.searchsorted(pose, pose)
    keep = rank < _KEEP
    return pose[keep], z[keep]


def _choose(pose, z, err, energy, tol, n):
    """Per pose the row of least error; among errors within ``tol`` the least energy (or another key: a path's
    distance to its previous row); then the largest z."""
    best_err = np.full(n, np.inf)
    np.minimum.at(best_err, pose, err)
    # an infinite error is a preload whose K_x is not positive definite (geometric term): never a result, so a
    # pose where no preload is admissible (unstable) gets none
    cand = np.isfinite(err) & (err <= best_err[pose] + tol)
    e = np.where(cand, energy, np.inf)
    best_e = np.full(n, np.inf)
    np.minimum.at(best_e, pose, e)
    cand &= energy <= best_e[pose] + ENERGY_RTOL * np.maximum(np.abs(best_e[pose]), 1e-12)
    zr = np.round(z, 6)
    order = np.lexsort(tuple(-zr[:, a] for a in range(z.shape[1] - 1, -1, -1)) + (~cand, pose))
    first = order[np.r_[True, pose[order][1:] != pose[order][:-1]]] if order.size else order
    first = first[cand[first]]  # a pose whose best row is no candidate has none
    pick = np.full(n, -1)
    pick[pose[first]] = first
    return pick


def _result_fields(ss: SpringSpace, sub, pick, pose, z, st, held):
    """The per-pose arrays of :class:`PreloadResult` from the chosen rows (NaN where none)."""
    n, m, d = ss.n_poses, ss.m, ss.d
    has = pick >= 0
    sel = np.where(has, pick, 0)
    if pose.size == 0 and n:  # no start survived (a continuation from an infeasible point): every pose is empty
        z, st = np.zeros((1, m)), spring_state(ss, np.zeros(1, dtype=np.intp), np.zeros((1, m)))
    zz = np.where(has[:, None], z[sel] if z.size else np.zeros((n, m)), np.nan)
    K = np.where(has[:, None, None], st.K[sel], np.nan)
    t = np.where(has[:, None], st.torque[sel], np.nan)
    g = np.where(has[:, None], st.deflection[sel], np.nan)
    p = sub.mechanism.p
    torque = np.zeros((n, p))
    np.add.at(torque.T, ss.joint, (ss.sign * t).T)
    motor = ss.q[:, ss.joint] - ss.sign * g
    lndet = np.where(has, lndet_spd(K), np.nan)  # -inf where K is not positive definite (also negative definite)
    return {"K": K, "lndet": lndet, "preload": zz[:, :d], "cocontraction": zz[:, d:], "torque": torque,
            "deflection": g, "motor": motor, "spring_energy": np.where(has, st.energy[sel], np.nan)}


# --------------------------------------------------------------------------------------------------
# along a path
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PathResult:
    """The preload along a path: one :class:`PreloadResult` row per path point, and the continuity report.

    Attributes
    ----------
    result : PreloadResult
        At the R path points.  Its ``motor`` positions are *unwrapped* along the path: each valid row's joint
        angles are taken within ``pi`` of the previous valid row's (``numpy.unwrap``), so where a joint angle
        crosses the branch cut of the inverse kinematics the motor goes on continuously instead of jumping by
        ``2 pi``; the first valid row keeps the inverse kinematics' angles.
    jump : ndarray, shape (R,)
        The largest change of a spring deflection from the previous row (rad; 0 for the first row, NaN next
        to a row outside the workspace).  Deflections, not motor positions: the motors also follow the joint
        angles, which the path itself moves; a change of branch shows in the springs.
    jumped : ndarray of bool, shape (R,)
        ``jump`` above the threshold: the solution left its branch here (reported, never hidden).
    threshold : float
    """

    result: PreloadResult
    jump: np.ndarray
    jumped: np.ndarray
    threshold: float


#: Default jump threshold of a path: the largest spring deflection change (rad) between rows that still counts
#: as continuous.
JUMP_THRESHOLD = 0.2

_PATH_FIELDS = ("reachable", "K", "lndet", "error", "preload", "torque", "deflection", "motor", "spring_energy",
                "cocontraction")


def preload_path(config: Configuration, *, target, load=None, space: str = "consistent", geometric: bool = False,
                 threshold: float = JUMP_THRESHOLD, progress=None) -> PathResult:
    """:func:`preload_for` along a path, continuously: every row continues from the previous one.

    The first row (and the first after a row outside the workspace) is :func:`preload_for`'s, of least
    energy.  Every later row is *continued* from its predecessor: from the previous row's spring torques
    (in this row's coordinates: the preload basis is per pose), Levenberg-Marquardt onto the target and, where
    many preloads hit it, a descent along the target's level set to the preload whose spring torques are
    nearest to the previous row's.  Continuity takes precedence over the least energy: the continuation is
    kept wherever it is as good as :func:`preload_for`'s solution of the row alone (its error within
    :data:`REACH_RTOL`), and without a load it keeps the previous row's sign of ``z`` (``z`` and ``-z`` give
    the same ``K_x``).  Where the continued branch cannot reach the target as well (it leaves the feasible set,
    or the target leaves its reachable range) or moves by more than ``threshold``, the row is searched again
    from the whole polytope and takes, among the preloads that reach the target as well, the one nearest to
    the previous row.  A spring deflection change above ``threshold`` is reported in ``jumped``.  The motor
    positions are unwrapped along the path (:class:`PathResult`).

    Parameters
    ----------
    config : Configuration
        The path's poses, in order (rows outside the workspace get NaN and break the continuation).
    target : dict
        As :func:`preload_for`, one value per row.
    load, space, geometric
        As :func:`preload_for`.
    threshold : float, optional
        Spring deflection change (rad) between rows that counts as a jump (default :data:`JUMP_THRESHOLD`).
    progress : callable or bool, optional
        ``progress(done, total, "path rows")``: after every row solved alone (in one batch) as 1 row, then
        after each row continued.  True shows a line on stderr (:class:`vsmlab._shared.TextProgress`).

    Returns
    -------
    PathResult

    Raises
    ------
    InputError
        As :func:`preload_for`, and for a threshold that is not a positive number.
    """
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not threshold > 0:
        raise InputError(f"jump threshold {threshold!r} must be a positive number of radians")
    progress = check_progress(progress)
    kind, values, given = parse_target(target, config.n_poses)
    extra = dict(load=load, space=space, geometric=geometric)
    R = config.n_poses
    report_progress(progress, 0, R, "path rows")
    res = preload_for(config, target=target, **extra)
    report_progress(progress, min(1, R), R, "path rows")
    rows = {name: np.array(getattr(res, name)) for name in _PATH_FIELDS}
    for i in range(1, R):
        if i > 1:
            report_progress(progress, i, R, "path rows")
        if not (res.valid[i] and res.valid[i - 1]):
            continue
        # the previous row's spring torques, and its control vector in this row's coordinates (the preload
        # basis is per pose: its orientation may change between poses, the torques do not)
        cfg_i = config.subset([i])
        ss = spring_space(cfg_i, **extra)
        t_prev = np.array([law.torque(g) for law, g in zip(ss.laws, rows["deflection"][i - 1])])
        prev = np.linalg.lstsq(ss.basis[0], t_prev - ss.offset[0], rcond=None)[0][None]
        here = np.zeros(1, dtype=np.intp)
        if not ss.feasible(here, prev, 1e-9)[0]:
            # under a load the polytope moves with the pose: a previous row on a spring's capacity may fall just
            # outside; start from the feasible point nearest to it on the segment from this row's own solution
            z0 = res.z[i][None]
            prev = z0 + feasibility_step(ss, here, z0, prev - z0)[:, None] * (prev - z0)
        t_i = {k: np.asarray(v, dtype=float).reshape(-1)[i if np.size(v) > 1 else 0] for k, v in given.items()}
        scale = 1.0 if kind == "K" else max(1.0, abs(float(t_i["lndet" if kind == "lndet" else "kdir"])))
        bound = rows["error"][i] + REACH_RTOL * scale  # as good as the row alone

        def step(r):
            return float(np.max(np.abs(r.deflection[0] - rows["deflection"][i - 1])))

        found = []
        loc = _preload(cfg_i, target=t_i, start=prev, local=True, anchor=t_prev[None], **extra)
        if loc.valid[0] and loc.error[0] <= bound:
            found.append((step(loc), 0, loc))
        if not found or found[0][0] > threshold:
            alt = _preload(cfg_i, target=t_i, start=prev, anchor=t_prev[None], **extra)
            if alt.valid[0] and alt.error[0] <= bound:
                found.append((step(alt), 1, alt))
        if found:
            best = min(found, key=lambda f: f[:2])[2]
            for name in rows:
                rows[name][i] = getattr(best, name)[0]
    report_progress(progress, R, R, "path rows")
    # motor positions: unwrap the joint angles along the valid rows (the deflections are not angles mod 2 pi)
    ok = np.flatnonzero(res.valid)
    if ok.size > 1:
        joint = np.repeat(np.arange(config.mechanism.p), [c.joint.n_springs for c in config.mechanism.actuated])
        q = config.q_actuated[ok][:, joint]
        rows["motor"][ok] += np.unwrap(q, axis=0) - q
    jump = np.zeros(R)
    if R > 1:
        jump[1:] = np.max(np.abs(np.diff(rows["deflection"], axis=0)), axis=1)
    jumped = np.where(np.isnan(jump), False, jump > threshold)
    out = PreloadResult(res.design, res.solution, res.x, res.load, res.target, rows["reachable"], rows["K"],
                        rows["lndet"], rows["error"], rows["preload"], rows["torque"], rows["deflection"], rows["motor"],
                        rows["spring_energy"], rows["cocontraction"], res.valid)
    return PathResult(out, jump, jumped, float(threshold))

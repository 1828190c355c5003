"""The certified path of :func:`~vsmlab.analysis.stiffness_range`: both extremes by the branch and bound
(:mod:`._driver`), the maximum split into the faces of the feasible set and its interior where that is
cheaper, and a VIA's state at the found preload.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..._shared import report_progress
from ._driver import BranchAndBoundResult, branch_and_bound
from ._evaluation import BOUND_RTOL, via_choice
from ._results import StiffnessExtreme
from ._tables import joint_tables

__all__ = ["certified_extremes", "split_maximum"]


# --------------------------------------------------------------------------------------------------
# certified path (branch and bound)
# --------------------------------------------------------------------------------------------------
def certified_extremes(config, space, hessians, tol, progress):
    """Both extremes by the certified branch and bound (:mod:`vsmlab.analysis.certified._driver`).

    Returns
    -------
    feasible : ndarray of bool, shape (N,)
    extremes : dict
        ``extremes["min"]``, ``extremes["max"]``: :class:`StiffnessExtreme` at the N poses.
    certified : ndarray of bool, shape (N,)
    stable : ndarray of bool, shape (N,)
        A feasible preload with a positive definite ``K_x`` was found (always, without the geometric term).
    """
    mech = config.mechanism
    N = config.n_poses
    d = space.dim
    for_max, for_min, caps = joint_tables(mech)
    out = {}
    feasible = np.ones(N, dtype=bool)
    certified = np.ones(N, dtype=bool)
    stable = None
    # the maximum first: where it finds no positive definite K_x the pose is unstable, and where it finds one the
    # minimum is -inf as soon as its own search meets a feasible point whose K_x is not positive definite
    for step, (sense, tables) in enumerate((("max", for_max), ("min", for_min))):
        report_progress(progress, step, 2, "extremes")
        if d == 0:
            u = np.zeros((N, 0))
            ok = np.all(np.abs(space.particular) <= caps * (1.0 + BOUND_RTOL), axis=1)
            e = via_choice(mech, config, space, u, sense, hessians, tables, tol)
            # the only feasible point: SEAs are exact there, VIAs' co-contractions are bounded by their tables'
            # enclosures; where a table's enclosure is too wide (near a kink of its optimum) the gap says so
            value, bound = e.lndet, e.bound
            searched = np.ones(N, dtype=bool)  # nothing to search: no budget to run out of
        else:
            # the maximum: searched on the faces of F and inside it apart, since the faces' searches (one
            # dimension less) settle the extremes on faces and vertices, where most maxima are, far sooner than
            # a box search of F can (4R^RR under (0, -5), N = 201: 0.37 s against 0.83 s; with the geometric
            # term 0.72 s against 2.9 s; 5 and 6 legs 1.5x and 1.8x), and inside F only critical points remain.
            # Without a load the maximum lies on the faces alone (radially monotone).
            if sense == "max" and d >= 2 and _radially_monotone(mech, space, hessians):
                res = _boundary_max(config.A, space.basis, caps, tables, tol)
            elif sense == "max" and d >= 2:
                res = split_maximum(config.A, space.basis, space.particular, caps, tables, tol, hessians)
            else:
                res = branch_and_bound(config.A, space.basis, space.particular, caps, tables, sense=sense,
                                       hessians=hessians, tol=tol,
                                       known_pd=stable if sense == "min" and hessians is not None else None)
            ok = res.feasible
            u = np.where(ok[:, None], res.u, 0.0)
            e = via_choice(mech, config, space, u, sense, hessians, tables, tol)
            # the exact value at the incumbent (tables agree to ~1e-10); an unbounded minimum stays -inf (its
            # witness u is a feasible point whose K_x is not positive definite)
            value = np.where(np.isneginf(res.value), -np.inf, e.lndet)
            bound = res.bound
            searched = res.certified
            # a feasible pose whose search found no positive definite incumbent (its value +inf for a minimum):
            # no made-up value from the zero-torque stiffness, and not certified (never seen: the maximum runs
            # first and tells the minimum's search; a guard, not a path)
            lost = ok & ~np.isfinite(res.value) & ~np.isneginf(res.value)
            value = np.where(lost, np.nan, value)
            searched = searched & ~lost
        with np.errstate(invalid="ignore"):
            gap = np.where(np.isneginf(value) & np.isneginf(bound), 0.0, np.abs(bound - value))
        cert = searched & ((gap <= tol * (1.0 + 1e-6)) | ~ok)
        out[sense] = StiffnessExtreme(value, e.K, e.torque, e.deflection, u, e.residual_force, bound, gap)
        if sense == "max":
            # ln det K_x is -inf on the whole feasible set only where no preload gives a positive definite K_x;
            # the maximum's bound -inf proves it (gap 0), a finite bound leaves it open (not certified)
            stable = ok & np.isfinite(value)
            max_cert = cert
        feasible &= ok
        certified &= cert
    unstable = feasible & ~stable
    if np.any(unstable):
        # no admissible preload: both extremes are undefined (ln det -inf, no K_x, no preload), and the
        # maximum's certificate is the pose's (the minimum searched an empty admissible set)
        mx = out["max"]
        for sense in ("max", "min"):
            ext = out[sense]
            nan_rows = {name: np.where(unstable.reshape((-1,) + (1,) * (getattr(ext, name).ndim - 1)), np.nan,
                                       getattr(ext, name))
                        for name in ("K", "torque", "deflection", "preload", "residual_force")}
            out[sense] = replace(ext, lndet=np.where(unstable, -np.inf, ext.lndet),
                                 bound=np.where(unstable, mx.bound, ext.bound),
                                 gap=np.where(unstable, mx.gap, ext.gap), **nan_rows)
        certified = np.where(unstable, max_cert, certified)
    report_progress(progress, 2, 2, "extremes")
    return feasible, out, certified, stable


def _radially_monotone(mech, space, hessians) -> bool:
    """Whether ``ln det K_x`` is non-decreasing along every ray from ``u = 0`` (its maximum then lies on the
    boundary of ``F``): no load, no geometric term, SEAs only, stiffening laws (``|tau_j(t u)| = t |tau_j(u)|``
    and ``det`` is non-decreasing in every ``k_j``, each non-decreasing in ``|tau_j|``)."""
    # no load is tau_0 = A^+T f = 0 (rays then start where every joint torque is 0)
    return (hessians is None and not np.any(space.particular) and not mech.has_via
            and all(c.joint.spring.is_stiffening for c in mech.actuated))


def _boundary_max(A, basis, caps, tables, tol):
    """The certified maximum of a radially monotone problem (:func:`_radially_monotone`) over the faces of F.

    The maximum lies on the boundary of ``F``, the union of its faces ``tau_j = +-cap_j``, and by the
    central symmetry of the objective (even laws) on the faces ``tau_j = +cap_j`` alone
    (:func:`_faces_extreme`).

    Returns
    -------
    BranchAndBoundResult
        Over the N poses, ``u`` in the original coordinates.
    """
    return _faces_extreme(A, basis, np.zeros(basis.shape[:2]), caps, tables, tol, "max", signs=(1.0,))


def _faces_extreme(A, basis, tau0, caps, tables, tol, sense, hessians=None, signs=(1.0, -1.0)):
    """The certified extreme of ``ln det K_x`` over the faces ``tau_j = s cap_j`` of F (``d >= 2``).

    Face ``(j, s)`` is ``u = u_js + T_j v`` (``T_j`` an orthonormal basis of ``N_j``'s complement,
    ``tau_j(u_js) = s cap_j``), a problem of dimension ``d - 1`` in which joint ``j`` holds ``s cap_j``; the
    faces of all poses (``p`` per sign in ``signs``) are searched in one batch, sharing each pose's
    incumbent, and each pose keeps its best face (its bound: the most optimistic of its faces' bounds).

    Returns
    -------
    BranchAndBoundResult
        Over the N poses, ``u`` in the original coordinates.
    """
    N, p, d = basis.shape
    n = basis
    nn = np.sum(n * n, axis=-1)  # (N, p)
    M = np.concatenate([n[..., None], np.broadcast_to(np.eye(d), (N, p, d, d))], axis=-1)
    Q, _ = np.linalg.qr(M.reshape(N * p, d, d + 1))
    T = Q[:, :, 1:d].reshape(N, p, d, d - 1)
    F = p * len(signs)
    T = np.concatenate([T] * len(signs), axis=1)  # (N, F, d, d - 1): the faces of each sign in turn
    target = np.concatenate([s * np.broadcast_to(caps, (N, p)) for s in signs], axis=1)  # (N, F)
    joint = np.tile(np.arange(p), len(signs))
    n2, nn2 = n[:, joint], nn[:, joint]
    with np.errstate(divide="ignore", invalid="ignore"):
        u0 = n2 * ((target - tau0[:, joint]) / nn2)[..., None]  # (N, F, d): the foot of the face on its normal
    face_basis = np.einsum("nqd,njde->njqe", basis, T)  # (N, F faces, p joints, d - 1)
    face_tau0 = tau0[:, None, :] + np.einsum("nqd,njd->njq", basis, u0)  # (N, F, p)
    rows = np.arange(F)
    face_tau0[:, rows, joint] = target  # exactly at the bound (the product carries round-off)
    face_basis[:, rows, joint, :] = 0.0
    ok = np.isfinite(nn2) & (nn2 > 0) & np.all(np.isfinite(face_tau0), axis=-1)
    H = None if hessians is None else np.repeat(hessians, F, axis=0)
    res = branch_and_bound(np.repeat(A, F, axis=0), face_basis.reshape(N * F, p, d - 1),
                           np.where(ok[..., None], face_tau0, np.nan).reshape(N * F, p), caps, tables,
                           sense=sense, tol=tol, hessians=H, group_size=F)
    sign = 1.0 if sense == "max" else -1.0
    value = res.value.reshape(N, F)
    found = res.feasible.reshape(N, F) & np.isfinite(value)
    score = np.where(found, sign * value, -np.inf)
    j = np.argmax(score, axis=1)
    at = np.arange(N)
    v = res.u.reshape(N, F, d - 1)[at, j]
    u = u0[at, j] + np.einsum("nde,ne->nd", T[at, j], v)
    bound = sign * np.max(np.where(res.feasible.reshape(N, F), sign * res.bound.reshape(N, F), -np.inf), axis=1)
    best = sign * score[at, j]
    feasible = np.any(found, axis=1)
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - best), np.nan)
    certified = np.all(res.certified.reshape(N, F), axis=1)
    return BranchAndBoundResult(np.where(feasible, best, np.nan), np.where(feasible[:, None], u, np.nan), bound,
                                gap, feasible, certified, res.boxes)


def split_maximum(A, basis, tau0, caps, tables, tol, hessians=None):
    """The certified maximum as the better of the faces' (:func:`_faces_extreme`) and the interior's.

    A maximum inside F is a critical point, so the interior search drops every box whose gradient enclosure
    excludes 0 (``interior_only``), whichever bounds it touches, starting from the faces' best point; the
    bound is the larger of the two.  (The minimum lies mostly inside F, where this split only adds the faces'
    searches: 0.32 s against 0.28 s for 4R^RR under (0, -5), N = 201.)
    """
    faces = _faces_extreme(A, basis, tau0, caps, tables, tol, "max", hessians)
    inner = branch_and_bound(A, basis, tau0, caps, tables, sense="max", hessians=hessians, tol=tol,
                             interior_only=True, incumbent=(faces.value, faces.u))
    # NaN: nothing feasible found there; -inf: feasible, but no positive definite K_x
    better = ~np.isnan(inner.value) & (np.isnan(faces.value) | (inner.value > faces.value))
    value = np.where(better, inner.value, faces.value)
    u = np.where(better[:, None], inner.u, faces.u)
    bound = np.fmax(inner.bound, faces.bound)
    feasible = faces.feasible | inner.feasible
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - value), np.nan)
    gap = np.where(np.isneginf(value) & np.isneginf(bound), 0.0, gap)
    return BranchAndBoundResult(value, u, bound, gap, feasible, faces.certified & inner.certified,
                                faces.boxes + inner.boxes)

"""The certified path of :func:`~vsmlab.analysis.stiffness_range`: both extremes by the branch and bound
(:mod:`._driver`), the maximum split into the faces of the feasible set and its interior where that is
cheaper, and a VIA's state at the found preload.

Without a load (and without the geometric term or a VIA) a law that is not stiffening first gets closed-form
certificates, and only the poses they leave open are searched: the minimum of a 1-D or 2-D preload space cone
by cone (:func:`cone_minimum`: ``ln det K_x`` is convex on each cone of the lines ``tau_j = 0`` within the
tables' log-convex reach), the maximum of a 1-D one at the ends of ``F`` (:func:`ends_maximum`: the running
maximum of each table is a radially monotone majorant), and where a joint's torque at the end lies in its law's
dip, by bisection of the line with the tables' enclosures (:func:`line_maximum`); the maximum of a 2-D one (a
2x2 ``K_x``) by the same majorant on the polygon's edges (:func:`majorant_maximum`, the exact path's edge search
on the majorants); SPEC section 10.  On a 1-D preload space these run in NumPy: where they settle every pose no
compiled kernel, and no Numba, is loaded.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..._shared import report_progress
from .._minors import congruence_det, subset_minors
from ._evaluation import BOUND_RTOL, via_choice
from ._intervals import table_groups
from ._problem import LndetProblem
from ._results import BranchAndBoundResult, StiffnessExtreme
from ._tables import joint_tables

__all__ = ["certified_extremes", "split_maximum", "cone_minimum", "ends_maximum", "majorant_maximum"]

# The search driver (:mod:`._driver`) and through it the compiled kernels (Numba: some 0.3 s to import, 0.6-0.9 s to
# load on a process's first call) are imported where a search runs: a measured law without a load on a 1-D preload
# space (3R^RR) has both extremes in closed form (ends_maximum; cone_minimum, whose point values are then NumPy's),
# and where those settle every pose, as on the bench's noisy-law 3R^RR table, no Numba is imported.  A pose they
# leave open is searched (the kernels loaded then, in the process that searches it: a worker of a table).


def branch_and_bound(*args, **kwargs):
    """:func:`._driver.branch_and_bound`, imported on first use (see the note on the imports)."""
    from ._driver import branch_and_bound as search
    return search(*args, **kwargs)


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
            # without a load, the geometric term or a VIA (f even in u, F symmetric, a joint's stiffness a
            # function of its torque alone) two searches have a closed-form certificate first, and only the
            # poses it leaves open are searched: the minimum cone by cone where every ln k_j is convex on each
            # side of tau_j = 0 near it (cone_minimum), the maximum of a 1-D preload space at its ends
            # (ends_maximum).  They serve the laws that are not stiffening (a measured law whose stiffness dips
            # after 0: 3R^RR with the noisy law, N = 201, 5.2 s of CPU in the minimum's search, 0.4 s here);
            # stiffening laws keep their paths (the exact one, or for a platform the search, whose minimum is at
            # u = 0), and their results
            unloaded = hessians is None and not np.any(space.particular) and not mech.has_via
            unloaded &= not all(c.joint.spring.is_stiffening for c in mech.actuated)
            if sense == "max" and d >= 2 and _radially_monotone(mech, space, hessians):
                res = _boundary_max(config.A, space.basis, caps, tables, tol)
            elif sense == "max" and d == 2 and unloaded and config.A.shape[2] == 2:
                # the majorant's maximum on the polygon's edges bounds faces and interior at once (the noisy law
                # on 4R^RR, N = 201: 99% of the poses; 5,724 poses, one process: 0.19 s against split_maximum's
                # 0.92 s), and only the poses whose maximiser has a torque in its law's dip are searched
                res = _first_closed_form(majorant_maximum(config.A, space.basis, caps, tables, tol),
                                         lambda i, seed: split_maximum(config.A[i], space.basis[i],
                                                                       space.particular[i], caps, tables, tol,
                                                                       hessians, symmetric=True))
            elif sense == "max" and d >= 2:
                res = split_maximum(config.A, space.basis, space.particular, caps, tables, tol, hessians,
                                    symmetric=unloaded)
            elif sense == "max" and unloaded:
                # the ends first, then the line's bisection in NumPy (line_maximum) where a joint's torque at the
                # end lies in its law's dip (3R^RR's noisy-law table: 112 of 11,078 poses), the search last
                res = _first_closed_form(ends_maximum(config.A, space.basis, caps, tables, tol),
                                         lambda i, seed: _first_closed_form(
                                             line_maximum(config.A[i], space.basis[i], caps, tables, tol, seed),
                                             lambda k, seed2: branch_and_bound(
                                                 config.A[i[k]], space.basis[i[k]], space.particular[i[k]], caps,
                                                 tables, sense="max", tol=tol, incumbent=seed2)))
            elif sense == "min" and unloaded and d <= 2:
                res = _first_closed_form(cone_minimum(config.A, space.basis, caps, tables, tol),
                                         lambda i, seed: branch_and_bound(
                                             config.A[i], space.basis[i], space.particular[i], caps, tables,
                                             sense="min", tol=tol, incumbent=seed))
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
    return type(res)(np.where(feasible, best, np.nan), np.where(feasible[:, None], u, np.nan), bound,
                                gap, feasible, certified, res.boxes)


def split_maximum(A, basis, tau0, caps, tables, tol, hessians=None, symmetric: bool = False):
    """The certified maximum as the better of the faces' (:func:`_faces_extreme`) and the interior's.

    A maximum inside F is a critical point, so the interior search drops every box whose gradient enclosure
    excludes 0 (``interior_only``), whichever bounds it touches, starting from the faces' best point; the
    bound is the larger of the two.  (The minimum lies mostly inside F, where this split only adds the faces'
    searches: 0.32 s against 0.28 s for 4R^RR under (0, -5), N = 201.)

    ``symmetric``: ``f(-u) = f(u)`` and ``F = -F`` (no load, no geometric term: ``tau(-u) = -tau(u)`` and the
    tables are even), so the faces ``tau_j = -cap_j`` are the mirrors of ``tau_j = +cap_j`` and only those are
    searched (half the faces' work).
    """
    faces = _faces_extreme(A, basis, tau0, caps, tables, tol, "max", hessians,
                           signs=(1.0,) if symmetric else (1.0, -1.0))
    floor = None
    if symmetric:  # the interior's half u_0 >= 0 too: a point with u_0 < 0 has its mirror there, of equal value
        floor = np.full(basis.shape[::2], -np.inf)
        floor[:, 0] = 0.0
    inner = branch_and_bound(A, basis, tau0, caps, tables, sense="max", hessians=hessians, tol=tol,
                             interior_only=True, incumbent=(faces.value, faces.u), floor=floor)
    # NaN: nothing feasible found there; -inf: feasible, but no positive definite K_x
    better = ~np.isnan(inner.value) & (np.isnan(faces.value) | (inner.value > faces.value))
    value = np.where(better, inner.value, faces.value)
    u = np.where(better[:, None], inner.u, faces.u)
    bound = np.fmax(inner.bound, faces.bound)
    feasible = faces.feasible | inner.feasible
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - value), np.nan)
    gap = np.where(np.isneginf(value) & np.isneginf(bound), 0.0, gap)
    return type(inner)(value, u, bound, gap, feasible, faces.certified & inner.certified,
                                faces.boxes + inner.boxes)


# --------------------------------------------------------------------------------------------------
# without a load: closed-form certificates before the search (SPEC section 10)
# --------------------------------------------------------------------------------------------------
#: Projected Newton iterations of :func:`cone_minimum` per cone (it converges quadratically from its start
#: inside the cone; a cone it leaves short of the tolerance sends its pose to the branch and bound).
CONE_ITERATIONS = 12
#: Step lengths tried per Newton iteration, one after the other: 1, 1/2, ..., 1/32 (the first that lowers ``f``
#: is taken), then, for the rows none of them lowered, 1/64 down to 2^-24 at once.
_CONE_STEPS = 2.0 ** -np.arange(6)
_CONE_SHORT_STEPS = 2.0 ** -np.arange(6, 25)
#: A row's Newton iterations stop once its free gradient g times the box X sums to under this fraction of the
#: tolerance (the tangent plane's loss over the box).
_CONE_SETTLED = 1e-2
#: Where the cone's Newton iterations start: this fraction of the cone box [0, X] (inside the convex region,
#: near the minimiser of a law whose stiffness dips just after 0).
_CONE_START = 0.01
#: How far a point on a cone's side is moved into the cone, relative to its box: its gradient is then the
#: cone's own one-sided one (the tables' enclosures at tau_j = 0 cover both sides), and the tangent plane loses
#: g X 1e-9 (some 1e-11 in ln det for the noisy measured law).
_CONE_INSIDE = 1e-9
#: A cone stops its Newton iterations once its tangent bound exceeds its pose's best value so far by this
#: fraction of the tolerance (far above the 1e-9 X_i by which its point is moved inside the cone): 4R^RR with the
#: noisy measured law, N = 201, some 70% of the cones after one iteration.
_CONE_PRUNE = 0.1
#: Relative margin on a bound evaluated in closed form (the round-off of ln of a Cauchy-Binet sum, ~1e-15).
_CLOSED_FORM_MARGIN = 1e-12


def _first_closed_form(pre, search):
    """A closed-form certificate's result, with the poses it leaves open searched by ``search(index, seed)``
    (their incumbents seeded with the closed form's points).

    Parameters
    ----------
    pre : BranchAndBoundResult
        Over all N poses (``certified`` where the closed form settles the pose).
    search : callable
        ``search(index, (value, u)) -> BranchAndBoundResult`` over the poses ``index``.

    Returns
    -------
    BranchAndBoundResult
        ``pre`` itself where it settles every pose (no search runs), else the search's type.
    """
    idx = np.flatnonzero(~pre.certified)
    if idx.size == 0:
        return pre
    seed = np.where(np.isfinite(pre.value[idx]), pre.value[idx], np.nan)
    res = search(idx, (seed, pre.u[idx]))
    fields = {}
    for f in ("value", "u", "bound", "gap", "feasible", "certified"):
        v = getattr(pre, f).copy()
        v[idx] = getattr(res, f)
        fields[f] = v
    return type(res)(**fields, boxes=pre.boxes + res.boxes)


def _result(value, u, bound, certified):
    """A :class:`~._results.BranchAndBoundResult` of a closed-form certificate (one evaluation per pose)."""
    feasible = np.isfinite(value)
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - value), np.nan)
    return BranchAndBoundResult(np.where(feasible, value, np.nan), u, bound, gap, feasible,
                                certified & feasible, value.size)


def ends_maximum(A, basis, caps, tables, tol):
    r"""The maximum of ``ln det K_x`` over a 1-D preload space without a load, certified at the ends of ``F``.

    Each table ``g_j`` lies below its least non-decreasing majorant ``g_j^+(t) = max_{s <= t} g_j(s)``
    (:meth:`EvenFunctionTable.running_max_upper`), so ``f <= f^+ = ln det A^T diag(g^+(|tau|)) A``, and
    ``f^+`` is non-decreasing along every ray from ``u = 0`` (``|tau_j(t u)| = t |tau_j(u)|`` with ``tau_0 = 0``,
    ``det`` non-decreasing in every stiffness).  The maximum of ``f`` over ``F = [-u_e, u_e]`` is thus at most
    ``f^+(u_e)`` (``f^+(-u_e)`` is the same: even tables), and at least ``f(u_e)``: where no joint's torque at
    the end lies where ``g_j`` dips below its majorant the two agree to the tables' enclosures.

    Parameters
    ----------
    A : ndarray, shape (N, p, m)
    basis : ndarray, shape (N, p, 1)
    caps : ndarray, shape (p,)
    tables : list of EvenFunctionTable, length p
    tol : float

    Returns
    -------
    BranchAndBoundResult
        ``certified`` where the gap is within ``tol`` (the other poses are for the search).
    """
    N, p, _ = basis.shape
    n = np.abs(basis[..., 0])
    with np.errstate(divide="ignore"):
        u_end = np.min(np.where(n > 0, caps / np.where(n > 0, n, 1.0), np.inf), axis=1)  # (N,)
    ok = np.isfinite(u_end) & (u_end > 0)
    u_end = np.where(ok, u_end, 0.0)
    prob = LndetProblem(A, basis, np.zeros((N, p)), caps, tables, None)
    # the value a hair inside F (the end's binding torque computed at the cap could round past it)
    u = (u_end * (1.0 - 1e-14))[:, None]
    value, _, feasible = prob.value(np.arange(N), u)
    # the bound at the end itself, its torques rounded up (g^+ is non-decreasing) and never past the caps
    t = np.minimum(n * (u_end * (1.0 + 1e-12))[:, None], caps)
    k_up = np.stack([tables[j].running_max_upper(t[:, j]) for j in range(p)], axis=1)
    pairs, m2 = subset_minors(A)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.log(congruence_det(m2, k_up, pairs))
    bound = bound + _CLOSED_FORM_MARGIN * (1.0 + np.abs(bound))
    value = np.where(ok & feasible, value, np.nan)
    with np.errstate(invalid="ignore"):
        certified = ok & feasible & np.isfinite(bound) & (bound - value <= tol)
    return _result(value, np.where(ok[:, None], u, np.nan), bound, certified)


class _Majorant:
    """The least non-decreasing majorant ``g^+(|tau|)`` of an :class:`~._tables.EvenFunctionTable` ``g`` with the
    interface of :class:`~vsmlab.model.TorqueStiffnessTable` that :func:`~._exact._exact_polygon_max` reads.

    Values are upper bounds of ``g^+`` (:meth:`~._tables.EvenFunctionTable.majorant_point`).  The point slope,
    which only tells that search where a local maximum may lie along an edge, is ``g'`` where ``g^+`` follows ``g``
    (past ``rising_from`` and above the dip's cap) and 0 on the flat pieces.  The enclosures over signed intervals:
    :meth:`~._tables.EvenFunctionTable.majorant_bounds`.
    """

    def __init__(self, table):
        self.table = table

    def value(self, tau):
        return self.table.majorant_point(np.abs(tau))[0]

    def __call__(self, tau):
        tau = np.asarray(tau, dtype=float)
        t = np.abs(tau)
        k, g, dg = self.table.majorant_point(t)
        return k, np.where(self.table.follows_majorant(g, t), np.sign(tau) * dg, 0.0)

    def enclosure(self, lo, hi):
        return self.table.majorant_bounds(lo, hi)


def majorant_maximum(A, basis, caps, tables, tol):
    r"""The maximum of ``ln det K_x`` over a 2-D preload space without a load, bounded by its majorant's maximum
    on the boundary of ``F`` (the 2-D :func:`ends_maximum`).

    As there, ``f <= f^+ = ln det A^T diag(g^+(|tau|)) A`` with every ``g_j^+`` the least non-decreasing
    majorant of its table, and ``f^+`` is non-decreasing along every ray from ``u = 0``: the maximum of ``f`` over
    all of ``F`` is at most the maximum of ``f^+`` over its boundary, the polygon's edges.  That maximum is the
    exact path's (:func:`~._exact._exact_polygon_max`, whose bounds need only tables non-decreasing in
    ``|tau|``) on the majorants (:class:`_Majorant`), and ``f`` at its maximiser is the incumbent: where no free
    joint's torque there lies in its law's dip the two agree to the tables' enclosures and the pose is certified,
    faces and interior at once.  The others are for the search.

    Parameters
    ----------
    A : ndarray, shape (N, p, 2)
    basis : ndarray, shape (N, p, 2)
    caps : ndarray, shape (p,)
    tables : list of EvenFunctionTable, length p
        The maximum's tables.
    tol : float

    Returns
    -------
    BranchAndBoundResult
        ``certified`` where the gap is within ``tol``.
    """
    from types import SimpleNamespace

    from ._exact import _exact_polygon_max  # here: the module's other closed forms need none of the exact path

    N, p, d = basis.shape
    groups = [(_Majorant(t), cols) for t, cols in table_groups(tables)]
    k_cap = np.array([float(tables[j].majorant_point(np.array(caps[j]))[0]) for j in range(p)])
    pairs, m2 = subset_minors(A)
    with np.errstate(divide="ignore", invalid="ignore"):
        # the exact path reads only the preload space's basis, and with caps and k_cap given no mechanism
        u, gap, best = _exact_polygon_max(SimpleNamespace(basis=basis), None, groups, pairs, m2, tol,
                                          caps=np.asarray(caps, dtype=float), k_cap=k_cap)
        bound = np.log(best) + gap
    bound = bound + _CLOSED_FORM_MARGIN * (1.0 + np.abs(np.where(np.isfinite(bound), bound, 0.0)))
    # the value a hair inside F (the maximiser lies on an edge, where a torque computed at its cap could round past)
    u_in = u * (1.0 - 1e-14)
    prob = LndetProblem(A, basis, np.zeros((N, p)), caps, tables, None)
    value, _, feasible = prob.value(np.arange(N), u_in)
    ok = feasible & np.isfinite(value) & np.isfinite(bound) & np.all(np.isfinite(u), axis=1)
    value = np.where(ok, value, np.nan)
    with np.errstate(invalid="ignore"):
        certified = ok & (bound - value <= tol)
    return _result(value, np.where(ok[:, None], u_in, np.nan), np.where(ok, bound, np.inf), certified)


#: Bisection levels of :func:`line_maximum` (2^-60 of the line: far below any interval it needs).
_LINE_LEVELS = 60
#: :func:`line_maximum` drops an interval whose bound is within this fraction of the tolerance of its pose's best
#: value (the gaps it leaves: at most this much; 0.1 keeps them near the branch and bound's, some 2.5e-7 on the
#: noisy-law 3R^RR table, for a few levels more).
_LINE_DROP = 0.1


def line_maximum(A, basis, caps, tables, tol, incumbent=None, levels: int = _LINE_LEVELS):
    r"""The maximum of ``ln det K_x`` over a 1-D preload space without a load, certified by bisection in NumPy.

    ``f`` is even (no load: ``tau(-u) = -tau(u)``, even tables) and ``F = [-u_e, u_e]``, so the maximum over ``F``
    is the maximum over ``[0, u_e]``.  Its intervals ``[a, b]`` are bounded from above by the tables' enclosures
    over their torque intervals ``n_j [a, b]`` (:meth:`LndetProblem.interval_enclosure`): the natural bound
    ``ln det`` at the upper stiffnesses (``det`` is non-decreasing in every one) and the centred one
    ``f_hi(c) + max |g| (b - a) / 2`` (``g`` the gradient's enclosure over the interval, ``c`` the midpoint), the
    lesser of the two.  An interval whose bound is within ``_LINE_DROP tol`` of the pose's best value (the value at
    ``u = 0``, the midpoints' values, and ``incumbent``) is dropped, the others halved; the bound of the maximum is
    the largest of the dropped and remaining intervals' bounds (and the best value).  For the poses :func:`ends_maximum` leaves open (a
    joint's torque at the end in its law's dip, where the majorant is not tight).

    Parameters
    ----------
    A : ndarray, shape (N, p, m)
    basis : ndarray, shape (N, p, 1)
    caps : ndarray, shape (p,)
    tables : list of EvenFunctionTable, length p
        The maximum's tables.
    tol : float
    incumbent : (ndarray, ndarray), optional
        Values (N,) (NaN: none) and points (N, 1) already found.
    levels : int, optional

    Returns
    -------
    BranchAndBoundResult
        ``certified`` where the gap is within ``tol`` (the other poses are for the search).
    """
    N, p, _ = basis.shape
    n = basis[..., 0]
    an = np.abs(n)
    with np.errstate(divide="ignore"):
        u_end = np.min(np.where(an > 0, caps / np.where(an > 0, an, 1.0), np.inf), axis=1)  # (N,)
    ok = np.isfinite(u_end) & (u_end > 0)
    prob = LndetProblem(A, basis, np.zeros((N, p)), caps, tables, None)
    prob.numpy_points = True
    best = np.full(N, -np.inf)
    best_u = np.full(N, np.nan)
    if incumbent is not None:
        v, uu = incumbent
        have = np.isfinite(v)
        best[have], best_u[have] = v[have], uu[have, 0]
    closed = np.full(N, -np.inf)  # the largest bound of the intervals dropped (or left at the last level)
    pose = np.flatnonzero(ok)
    lo = np.zeros(pose.size)
    hi = u_end[pose]
    # u = 0, an end of [0, u_e] the midpoints never reach, is a candidate too: a softening law's maximum sits
    # there (the other end, u_e, is ends_maximum's incumbent)
    if pose.size:
        f_0, _, feasible_0 = prob.value(pose, np.zeros((pose.size, 1)))
        better = feasible_0 & np.isfinite(f_0) & (f_0 > best[pose])
        best[pose[better]], best_u[pose[better]] = f_0[better], 0.0
    for level in range(levels):
        if pose.size == 0:
            break
        c = 0.5 * (lo + hi)
        f_c, _, feasible = prob.value(pose, c[:, None])
        f_c = np.where(feasible & np.isfinite(f_c), f_c, -np.inf)
        # the poses' best midpoints (the first that attains each pose's largest)
        top = np.full(N, -np.inf)
        np.maximum.at(top, pose, f_c)
        rows = np.flatnonzero((f_c == top[pose]) & (f_c > best[pose]))
        first_pose, first = np.unique(pose[rows], return_index=True)
        best[first_pose], best_u[first_pose] = f_c[rows[first]], c[rows[first]]
        # the intervals' bounds: torques n_j [a, b] (u >= 0), the lesser of the natural and the centred bound
        ta, tb = n[pose] * lo[:, None], n[pose] * hi[:, None]
        f_lo, f_hi, g_lo, g_hi = prob.interval_enclosure(pose, np.minimum(ta, tb), np.maximum(ta, tb))
        _, fc_hi, _, _ = prob.point_enclosure(pose, c[:, None])
        with np.errstate(invalid="ignore"):
            centred = fc_hi + np.maximum(np.abs(g_lo[:, 0]), np.abs(g_hi[:, 0])) * (0.5 * (hi - lo))
            ub = np.fmin(f_hi, centred)
            ub = ub + _CLOSED_FORM_MARGIN * (1.0 + np.abs(ub))
        ub = np.where(np.isnan(ub), np.inf, ub)
        drop = (ub <= best[pose] + _LINE_DROP * tol) | (level == levels - 1)
        np.maximum.at(closed, pose[drop], ub[drop])
        keep = ~drop
        pose, lo, hi, c = pose[keep], lo[keep], hi[keep], c[keep]
        pose = np.repeat(pose, 2)
        lo, hi = np.stack([lo, c], axis=1).ravel(), np.stack([c, hi], axis=1).ravel()
    value = np.where(ok & np.isfinite(best), best, np.nan)
    bound = np.where(ok, np.fmax(closed, best), np.nan)
    with np.errstate(invalid="ignore"):
        certified = ok & np.isfinite(value) & (bound - value <= tol)
    return _result(value, np.where(ok, best_u, np.nan)[:, None], np.where(ok, bound, np.inf), certified)


def _cones(basis):
    """The cones into which the lines ``tau_j = n_j . u = 0`` cut a 1-D or 2-D preload space, one of each mirror
    pair (those about the angles ``[theta_1, theta_1 + pi]``; the others are their mirrors ``-C``).

    A cone is ``{R x : x >= 0}`` with the rays as the columns of ``R``: in 2-D consecutive lines' directions
    ``r_j = (-n_j2, n_j1)`` (so that ``n_j . r_j`` is exactly 0) by angle, the last cone ending at ``-r_1``.

    Returns
    -------
    R : ndarray, shape (N, C, d, d)
    nonempty : ndarray of bool, shape (N, C)
        The cone has two distinct rays (a repeated line leaves an empty one).
    pointed : ndarray of bool, shape (N,)
        Every cone is less than a half-plane (the pose has two lines that are not parallel).
    """
    N, p, d = basis.shape
    if d == 1:
        return np.ones((N, 1, 1, 1)), np.ones((N, 1), dtype=bool), np.ones(N, dtype=bool)
    r = np.stack([-basis[..., 1], basis[..., 0]], axis=-1)  # (N, p, 2)
    flip = (r[..., 1] < 0) | ((r[..., 1] == 0) & (r[..., 0] < 0))
    r = np.where(flip[..., None], -r, r)  # angles in [0, pi)
    movable = np.any(r != 0, axis=-1)
    theta = np.where(movable, np.arctan2(r[..., 1], r[..., 0]), np.inf)
    order = np.argsort(theta, axis=1, kind="stable")
    th = np.take_along_axis(theta, order, axis=1)
    rs = np.take_along_axis(r, order[..., None], axis=1)
    q = movable.sum(axis=1)  # lines per pose (unmovable joints sort last)
    i = np.arange(p)[None, :]
    inner = i + 1 < q[:, None]
    nxt = np.where(inner, np.minimum(i + 1, p - 1), 0)
    second = np.where(inner[..., None], np.take_along_axis(rs, nxt[..., None], axis=1), -rs[:, :1])
    th2 = np.where(inner, np.take_along_axis(th, nxt, axis=1), th[:, :1] + np.pi)
    nonempty = (i < q[:, None]) & (th2 > th)
    pointed = (q >= 2) & (np.take_along_axis(th, np.maximum(q - 1, 0)[:, None], axis=1)[:, 0] > th[:, 0])
    R = np.stack([rs, second], axis=-1)  # (N, p cones, 2, 2): columns are the rays
    return R, nonempty & pointed[:, None], pointed


def cone_minimum(A, basis, caps, tables, tol, iterations: int = CONE_ITERATIONS, numpy_points: bool | None = None):
    r"""The minimum of ``ln det K_x`` over a 1-D or 2-D preload space without a load, certified cone by cone.

    The lines ``tau_j(u) = 0`` (through ``u = 0``: no load) cut the preload space into cones (:func:`_cones`) on
    each of which every ``tau_j`` keeps its sign.  On a cone ``C`` ``ln k_j(|tau_j|)`` is a convex function of an
    affine one wherever ``|tau_j| <= log_convex_reach_j`` (``ln k_j`` convex on ``[0, reach]`` as a function of
    ``|tau|``: :attr:`EvenFunctionTable.log_convex_reach`), and ``f = ln sum_S exp(sum_{i in S} ln k_i + ln
    m_S^2)`` (Cauchy-Binet) is convex and non-decreasing in every ``ln k_i``: ``f`` is convex on
    ``R_C = {u in C : |tau_j(u)| <= reach_j}``.  In the cone's coordinates ``u = R x``, ``x >= 0``, ``R_C`` lies in
    the box ``[0, X]``, ``X_i = min_j reach_j / |(N R)_ji|`` (every term of ``tau_j = sum_i (N R)_ji x_i`` has
    ``tau_j``'s sign), so the tangent plane at any point ``a`` of ``R_C`` bounds ``f`` on ``R_C`` by its least value
    over the box: ``f(a) + sum_i min(g_i (0 - a_i), g_i (X_i - a_i))``, which is ``f(a)`` up to the gradient's
    residual where ``a`` is the minimiser over the box (``g_i = 0``, or ``g_i >= 0`` at ``x_i = 0``: the KKT
    conditions).  ``a`` comes from projected Newton steps from inside the cone; a point on a side ``x_i = 0``
    is moved ``1e-9 X_i`` into the cone, where the gradient is the cone's one-sided one.  The mirror cone
    ``-C`` has the same values (``f`` even).  Where some ``|tau_j| > reach_j``, ``f`` is at least
    ``ln det`` with ``k_j`` at its least over ``[reach_j, cap_j]`` and every other ``k_i`` at its least over
    ``[0, cap_i]``.  The least of these bounds is a lower bound of the minimum; the best point, an upper one.

    Parameters
    ----------
    A : ndarray, shape (N, p, m)
    basis : ndarray, shape (N, p, d), ``d`` 1 or 2
    caps : ndarray, shape (p,)
    tables : list of EvenFunctionTable, length p
        The minimum's tables.
    tol : float
    iterations : int, optional
        Projected Newton iterations per cone.
    numpy_points : bool, optional
        Point values, gradients and enclosures in NumPy (:attr:`LndetProblem.numpy_points`) instead of the
        compiled loop; by default on a 1-D preload space, whose maximum is in closed form too (:func:`ends_maximum`,
        :func:`line_maximum`), so that no search, and no Numba, may be needed at all; on a 2-D one the maximum's
        search loads the kernels anyway, and the compiled point values are faster (4R^RR's noisy-law workspace,
        one solution, N = 201: 0.09 s of CPU against 0.13 s).  The two agree to round-off (the bounds are valid
        either way).

    Returns
    -------
    BranchAndBoundResult
        ``certified`` where the gap is within ``tol``; the others (a law without a convex range at 0, a
        minimiser beyond it, a degenerate pose, Newton short of the tolerance) are for the search, seeded with
        the best point found.
    """
    N, p, d = basis.shape
    reach = np.array([t.log_convex_reach for t in tables])
    if d > 2 or not np.all(reach > 0):
        nan = np.full(N, np.nan)
        return BranchAndBoundResult(nan, np.full((N, d), np.nan), np.full(N, -np.inf), nan,
                                    np.zeros(N, dtype=bool), np.zeros(N, dtype=bool), 0)
    R, nonempty, pointed = _cones(basis)
    C = R.shape[1]
    Bc = np.einsum("npd,ncde->ncpe", basis, R)  # (N, C, p, d): tau = Bc x on each cone
    # tau_j keeps its sign on x >= 0 where its coefficients have no two of opposite signs (true of the cones by
    # construction; checked, since it is what makes f convex there)
    one_sign = np.all(np.min(Bc, axis=-1) * np.max(Bc, axis=-1) >= 0.0, axis=-1)
    absB = np.abs(Bc)
    with np.errstate(divide="ignore"):
        X = np.min(np.where(absB > 0, reach[:, None] / np.where(absB > 0, absB, 1.0), np.inf), axis=-2)
    good = nonempty & one_sign & np.all(np.isfinite(X), axis=-1)
    pose_ok = pointed & np.all(good | ~nonempty, axis=1)
    rows = np.flatnonzero((good & pose_ok[:, None]).ravel())
    pose = rows // C
    M = rows.size
    Xr = X.reshape(-1, d)[rows]
    prob = LndetProblem(A[pose], np.ascontiguousarray(Bc.reshape(-1, p, d)[rows]), np.zeros((M, p)), caps,
                        tables, None)
    prob.numpy_points = d == 1 if numpy_points is None else bool(numpy_points)
    idx = np.arange(M)
    x = _CONE_START * Xr

    def dominated(live, x, f):
        """The cones whose tangent bound at their current point already passes their pose's best value so far by
        :data:`_CONE_PRUNE` tol.  The bound is a valid one of the cone whatever its point, and iterating on could
        not change the pose's result: the cone's values on its convex region ``R_C`` stay above the bound, hence
        above the best (its point is not the pose's), and its bound is not the pose's least where that matters
        (a certified pose's least bound is within tol of its best value).  (Only a Newton point that left ``R_C``
        would have ended differently: its bound -inf, its pose sent to the search; here the pose keeps this
        finite bound, as valid.)"""
        best = np.full(N, np.inf)
        np.minimum.at(best, pose, f)
        a = np.clip(x[live], _CONE_INSIDE * Xr[live], Xr[live])
        tau = np.einsum("rpd,rd->rp", prob.basis[live], a)
        inside = np.all(np.abs(tau) <= reach * (1.0 - 1e-12), axis=1)
        with np.errstate(invalid="ignore"):
            b = prob._tangent_bound(idx[live], a, np.zeros_like(a), Xr[live])
            stop = inside & (b > best[pose[live]] + _CONE_PRUNE * tol)
        stopped_bound[live[stop]] = b[stop]  # a stopped cone's point stays: its bound is this one
        return stop

    stopped_bound = np.full(M, np.nan)
    if prob.numpy_points:
        x, f = _projected_newton(prob, idx, x, Xr, iterations, tol, prune=dominated)
    else:
        # the same steps and pruning compiled, the cones of a pose together: 4R^RR's noisy-law workspaces, N = 201,
        # 16 solutions, one process: cone_minimum 1.53 -> 1.16 s.  The steps read the tables' interpolated point
        # values (packed_interpolated), the bounds the exact ones: a measured law's exact values, a PCHIP inverted
        # by Newton steps, were most of what was left (the same workspaces in two batches, five runs each:
        # cone_minimum 1.09-1.24 s of CPU with them, 0.86-0.91 s with the interpolant's; the minima within 7e-13
        # of the exact steps' and every pose certified alike)
        from ._kernels import cone_newton  # here: see the note on the imports of _problem
        f = np.empty(M)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            cone_newton(pose.astype(np.int64), x, np.ascontiguousarray(Xr), prob.basis, prob.tau0, prob.caps, prob.m2,
                        prob.subsets, prob.packed, prob.packed_interpolated,
                        np.ascontiguousarray(reach, dtype=float), int(iterations),
                        _CONE_SETTLED * tol, _CONE_STEPS, _CONE_SHORT_STEPS, _CONE_INSIDE, _CONE_PRUNE * tol, f,
                        stopped_bound)
    a = np.clip(x, _CONE_INSIDE * Xr, Xr)
    tau = np.einsum("rpd,rd->rp", prob.basis, a)
    inside = np.all(np.abs(tau) <= reach * (1.0 - 1e-12), axis=1)
    bound_c = stopped_bound.copy()
    rest = np.flatnonzero(np.isnan(stopped_bound) & inside)
    with np.errstate(invalid="ignore"):
        bound_c[rest] = prob._tangent_bound(idx[rest], a[rest], np.zeros_like(Xr[rest]), Xr[rest])
    bound_c = np.where(inside, bound_c, -np.inf)
    value_c, _, feasible = prob.value(idx, a)
    value_c = np.where(feasible & np.isfinite(value_c), value_c, np.inf)
    bound_c = np.where(np.isnan(bound_c), -np.inf, bound_c)
    # per pose: the best cone's point, the least cone bound (a pose without cones keeps -inf / +inf)
    best = np.full(N, np.inf)
    np.minimum.at(best, pose, value_c)
    lower = np.full(N, np.inf)
    np.minimum.at(lower, pose, bound_c)
    lower = np.where(pose_ok, lower, -np.inf)
    # the cone of each pose's best point: the first cone attaining it (rows are in pose, cone order)
    hit = value_c == best[pose]
    first = np.full(N, -1)
    r_hit = np.flatnonzero(hit)[::-1]
    first[pose[r_hit]] = r_hit
    u = np.full((N, d), np.nan)
    have = first >= 0
    u[have] = np.einsum("rde,re->rd", R.reshape(-1, d, d)[rows[first[have]]], a[first[have]])
    lower = np.minimum(lower, _outside_bound(A, caps, tables, reach))
    value = np.where(np.isfinite(best), best, np.nan)
    with np.errstate(invalid="ignore"):
        certified = pose_ok & np.isfinite(best) & (value - lower <= tol)
    return _result(value, u, lower, certified)


def _outside_bound(A, caps, tables, reach):
    """A lower bound of ``f`` where some ``|tau_j| > reach_j`` (see :func:`cone_minimum`), shape (N,)."""
    p = len(tables)
    low = np.array([t.lowest(0.0, t.cap) for t in tables], dtype=float)
    pairs, m2 = subset_minors(A)
    out = np.full(A.shape[0], np.inf)
    for j in range(p):
        if reach[j] >= min(caps[j], tables[j].cap):
            continue  # ln k_j is convex up to the cap: no torque of joint j lies beyond its reach
        k = low.copy()
        k[j] = tables[j].lowest(reach[j], tables[j].cap)
        with np.errstate(divide="ignore", invalid="ignore"):
            b = np.log(congruence_det(m2, np.broadcast_to(k, (A.shape[0], p)), pairs))
        out = np.minimum(out, np.where(np.isnan(b), -np.inf, b))
    return out - _CLOSED_FORM_MARGIN * (1.0 + np.abs(np.where(np.isfinite(out), out, 0.0)))


def _point_values(prob, pose, x):
    """``f`` at rows ``x`` (R, d) by the compiled point values, ``inf`` where a torque passes its cap, shape (R,)."""
    return _point_values_gradients(prob, pose, x)[0]


def _point_values_gradients(prob, pose, x):
    """:func:`_point_values` and the point gradient (R, d) that comes with it (for the next Newton step)."""
    f, g = prob.point_gradient(pose, x)
    feasible = np.all(np.abs(prob.torques(pose, x)) <= prob.caps, axis=-1)
    return np.where(feasible & ~np.isnan(f), f, np.inf), g


def _gradient_hessian(prob, pose, u, h, g_known=None, known=None):
    """:meth:`LndetProblem.gradient_hessian` with the same arithmetic, the gradient at ``u`` taken from
    ``g_known`` (R, d) on the rows ``known`` (R,) where it was computed at this very point already (the accepted
    step's evaluation): the same numbers, one point evaluation less per Newton iteration there.

    Returns
    -------
    g : ndarray, shape (R, d)
    H : ndarray, shape (R, d, d)
    """
    if known is None or not np.any(known):
        g = prob.point_gradient(pose, u)[1]
    else:
        g = np.array(g_known, dtype=float)
        todo = np.flatnonzero(~known)
        if todo.size:
            g[todo] = prob.point_gradient(pose[todo], u[todo])[1]
    return g, prob.hessian(pose, u, h)


def _pseudo_inverse(Hs):
    """``np.linalg.pinv`` of symmetric (R, d, d) matrices; for ``d = 1`` without the SVD where ``1e-130 <= |h| <=
    1e130``: ``1 / h`` is what the SVD's ``v s^-1 u^T`` makes of such a 1x1 matrix, bit for bit (``s = |h|``,
    ``u, v = +-1``; LAPACK rescales a matrix outside about [1e-138, 1e137] first, which can round, so those
    rows keep the SVD)."""
    if Hs.shape[-1] == 2:
        # the shifted Hessians of _projected_newton: symmetric, their least eigenvalue at least 1e-12 of their
        # trace (or the identity), so every one is invertible and the pseudo-inverse is the inverse, in closed
        # form (LAPACK's SVD of 2x2 matrices one by one: a sixth of the noisy law's cone_minimum on 4R^RR);
        # det = a c - b^2 >= 1e-12 trace^2 loses at most some 1e-4 relative to cancellation, and only the
        # Newton step's length in the flat direction comes from it (no bound does)
        a, b, c = Hs[:, 0, 0], 0.5 * (Hs[:, 0, 1] + Hs[:, 1, 0]), Hs[:, 1, 1]
        det = a * c - b * b
        fine = (det > 0) & np.isfinite(det)
        inv = np.empty_like(Hs)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv[:, 0, 0], inv[:, 1, 1] = c / det, a / det
            inv[:, 0, 1] = inv[:, 1, 0] = -b / det
        rest = np.flatnonzero(~fine)
        if rest.size:
            inv[rest] = np.linalg.pinv(Hs[rest])
        return inv
    if Hs.shape[-1] != 1:
        return np.linalg.pinv(Hs)
    a = np.abs(Hs)
    plain = (a >= 1e-130) & (a <= 1e130)
    inv = 1.0 / np.where(plain, a, 1.0)
    out = np.where(Hs < 0.0, -inv, inv)
    rest = np.flatnonzero(~plain[:, 0, 0])
    if rest.size:
        out[rest] = np.linalg.pinv(Hs[rest])
    return out


def _projected_newton(prob, idx, x, hi, iterations, tol, prune=None):
    """Projected Newton steps for the minimum of ``f`` over boxes ``[0, hi]`` (R, d), from ``x`` (R, d).

    A step fixes the coordinates held at a bound (``x_i = 0`` with ``g_i > 0``, ``x_i = hi_i`` with ``g_i < 0``; a
    coordinate within four difference steps of a bound counts as on it),
    takes the Newton step of the others (Hessian by central differences of the point gradient, shifted where it
    is not positive definite), projected onto the box, and the first of :data:`_CONE_STEPS` that lowers ``f``.
    A row stops when no step lowers ``f``, or once its free gradient times the box is under
    ``_CONE_SETTLED * tol`` (what its tangent plane then loses), or where ``prune`` says so.  Only the point of a
    tangent plane comes from here: no bound relies on it being a minimiser.

    Parameters
    ----------
    prune : callable, optional
        ``prune(live, x, f) -> stop``: called after each iteration with the rows still iterating (L,) and all
        rows' points and values; ``stop`` (L,) ends the rows it marks (their points stay where they are).

    Returns
    -------
    x : ndarray, shape (R, d)
    f : ndarray, shape (R,)
    """
    Rn, d = x.shape
    h = 1e-7 * np.max(hi, axis=1)
    live = np.arange(Rn)
    # f and the point gradient at x (g_at: the gradient at each row's current point, from the evaluation that
    # found it; a Newton step whose gradient point is that point reuses it)
    f, g_at = _point_values_gradients(prob, idx, x)
    eye = np.eye(d)
    for _ in range(iterations):
        if live.size == 0:
            break
        xl, hl = x[live], hi[live]
        # the gradient and the Hessian's central differences two steps inside the box: on a side x_i = 0 some
        # tau_j is 0, where the point slope is the signed one's 0, not the cone's one-sided slope
        hl_step = 2.0 * h[live][:, None]
        at = np.clip(xl, hl_step, hl - hl_step)
        g, H = _gradient_hessian(prob, idx[live], at, h[live], g_at[live], np.all(at == xl, axis=1))
        fl = f[live]
        # held: at a bound, or within a few difference steps of it (where a clipped step left it), with the
        # gradient pushing out of the box (an exact-bound test leaves such a row's Newton step on both
        # coordinates, which the clipping bends, and it stalls short of the minimum)
        held = ((xl <= 4.0 * hl_step) & (g > 0.0)) | ((xl >= hl - 4.0 * hl_step) & (g < 0.0))
        free = ~held
        Hf = np.where(free[:, :, None] & free[:, None, :], H, 0.0) + eye * held[:, :, None]
        gf = np.where(free, g, 0.0)
        fine = np.all(np.isfinite(Hf), axis=(1, 2)) & np.all(np.isfinite(gf), axis=1) & np.isfinite(fl)
        Hf = np.where(fine[:, None, None], Hf, eye)
        gf = np.where(fine[:, None], gf, 0.0)
        # settled: the free gradient moves the tangent plane's least value over the box by under
        # _CONE_SETTLED * tol (no step is taken: the point's bound is computed afterwards)
        done = np.sum(np.abs(gf) * hl, axis=1) < _CONE_SETTLED * tol
        # the step of the rows that take one (the matrix functions work matrix by matrix: the same numbers as
        # over all rows)
        need = np.flatnonzero(fine & ~done)
        Hn = Hf[need]
        if d == 2:  # the least eigenvalue of a symmetric 2x2 matrix in closed form (eigvalsh: one LAPACK call each)
            lam = 0.5 * (Hn[:, 0, 0] + Hn[:, 1, 1]) - np.hypot(0.5 * (Hn[:, 0, 0] - Hn[:, 1, 1]), Hn[:, 0, 1])
        else:
            lam = np.linalg.eigvalsh(Hn)[:, 0]
        scale = np.abs(np.trace(Hn, axis1=1, axis2=2))
        shift = np.where(lam > 1e-12 * scale, 0.0, 1e-12 * scale - lam)
        # shifted, the least eigenvalue is 1e-12 of the trace; a Hessian that vanishes (f flat) takes a gradient
        # step instead.  The pseudo-inverse, since a nearly flat direction (a Hessian of 1e-21 against a gradient
        # of 1e-2, seen in 4R^RR's workspace) can still leave LU a zero pivot
        Hs = np.where((scale > 1e-150)[:, None, None], Hn + shift[:, None, None] * eye, eye)
        step = np.zeros_like(gf)
        step[need] = np.einsum("rij,rj->ri", _pseudo_inverse(Hs), gf[need])
        moved = np.zeros(live.size, dtype=bool)
        # the step lengths one at a time for the rows no longer one has lowered (the full step, mostly), then the
        # short ones (a nearly flat direction makes a long Newton step) together
        for lengths in [_CONE_STEPS[k:k + 1] for k in range(_CONE_STEPS.size)] + [_CONE_SHORT_STEPS]:
            rows = np.flatnonzero(~moved & fine & ~done)
            if rows.size == 0:
                break
            K = lengths.size
            cand = np.clip(xl[rows, None, :] - lengths[None, :, None] * step[rows, None, :], 0.0,
                           hl[rows, None, :])
            fc, gc = _point_values_gradients(prob, np.repeat(idx[live[rows]], K), cand.reshape(-1, d))
            fc = fc.reshape(-1, K)
            lower = fc < fl[rows, None]
            take = np.argmax(lower, axis=1)
            ok = np.any(lower, axis=1) & fine[rows]
            sel = np.flatnonzero(ok)
            x[live[rows[sel]]] = cand[sel, take[sel]]
            f[live[rows[sel]]] = fc[sel, take[sel]]
            g_at[live[rows[sel]]] = gc.reshape(-1, K, d)[sel, take[sel]]
            moved[rows[sel]] = True
        # a row stops when no step lowers f (at its minimum to round-off, or stuck: its bound will say)
        live = live[moved]
        if prune is not None and live.size:
            live = live[~prune(live, x, f)]
    return x, f

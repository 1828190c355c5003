r"""A certified, batched branch and bound for the extremes of ``ln det K_x`` over the feasible preload set.

At one pose the joint torques are ``tau = tau_0 + N u`` with ``u`` in ``R^d`` (``d <= 4``), and the feasible
set is the polytope ``F = {u : |tau_j(u)| <= cap_j}``.  Every joint stiffness is a function of its own torque,
``k_j = g_j(tau_j)`` (:mod:`vsmlab.analysis.certified._tables`; a VIA's free co-contraction is already optimised
into ``g_j``), and

.. math:: K_x(u) = A^T \operatorname{diag}(k(u)) A \;\Big(+ \sum_j \tau_j(u) H_j\Big), \qquad
          f(u) = \ln\det K_x(u).

The search keeps boxes of ``u`` for all poses in flat arrays (pose index, lower and upper corners), so that
every level is a few NumPy passes over all boxes of all poses.  Per box:

- the torque range is exact (``tau`` is affine in ``u``); a box that violates a torque bound everywhere holds
  no feasible point and is dropped;
- joint stiffness ranges come from the tables' enclosures;
- *natural bounds*: without the geometric term ``det K = sum_{i<j} k_i k_j m_ij^2`` (Cauchy-Binet) is
  non-decreasing in every ``k_j``, so it lies between its values at the lower and the upper stiffnesses; with
  it, interval arithmetic on the entries of ``K`` bounds ``det K``, and tells boxes where ``K`` is surely
  positive definite, surely not, or may be either;
- *centred bounds*: ``f(u) = f(c) + grad f(xi) . (u - c)`` for some ``xi`` in the box (``c`` its centre), with
  an interval enclosure of ``grad f`` over the box (the tables enclose ``g'`` too).  These shrink with the
  square of the box near a stationary point, where natural bounds shrink only linearly;
- the centre, when feasible, is a candidate: its value updates the pose's incumbent.

A box is dropped once its bound cannot beat the incumbent by more than the tolerance; the others are halved
along their widest side.  A pose stops when no box is left (its gap is then at most the tolerance) or when a
level budget is reached; its *gap* is the largest bound left (or dropped within the tolerance) minus the
incumbent, a certificate that the true extreme lies within it.

The driver is the one search loop of the optimiser: what it searches is a *quantity* (:class:`LndetQuantity`,
the default, or the control quantities' ``_directional.FormQuantity``), which makes the problem that bounds
boxes; the driver keeps the incumbents, settles, caps and splits boxes, and states the gap, the same for all.

With the geometric term ``K_x`` can be indefinite.  Extremes are taken over the positive definite part of
``F``: the maximum ignores the rest; the minimum is ``-inf`` as soon as ``F`` holds both a positive definite
and a not positive definite point (between them ``det K_x`` falls to 0 on positive definite matrices).  The
minimum's search tries the vertices of ``F`` before any box (:func:`_vertex_witnesses`): where the preload is
largest ``K_x`` loses its definiteness first, and one such vertex ends the pose.
"""

from __future__ import annotations

import numpy as np

from ._kernels import anchor_split, split_boxes, update_level
from ._problem import DEFAULT_TOLERANCE, LndetProblem
from ._results import BranchAndBoundResult

__all__ = ["branch_and_bound", "DEFAULT_TOLERANCE", "DEFAULT_LEVELS", "MAX_LIVE_BOXES_PER_POSE",
           "LndetQuantity", "LNDET"]

#: Default budget of halvings per pose and preload dimension: every level halves one side of the surviving
#: boxes, and 40 halvings take a side to 1e-12 of the torque range, below the tables' resolution.
DEFAULT_LEVELS = 40
#: Sets the chunks of poses searched together: about ``_MAX_BOXES / (64 * 2^d)`` poses (memory only).
_MAX_BOXES = 400_000
#: A pose's own budget of live boxes (:func:`branch_and_bound`): a wide margin over what the Table 1 cases under
#: loads and with the geometric term need (``BranchAndBoundResult.boxes`` counts them), while a pose that cannot be
#: certified (a rough measured law) still stops.
MAX_LIVE_BOXES_PER_POSE = 32_768
#: The first tier's cap per unit of ``2^d`` (:func:`branch_and_bound`): 512 * 4 = 2048 live boxes for ``d = 2``.
#: The searches that exceed it are searched again with the full cap, so the work they did in the first tier is
#: lost: at 256 the faces of a few 5-leg poses did, and the 5-leg workspace took 25% longer.  The chunks keep
#: their size, so a batch of poses that all exceed it holds up to ``16 * _MAX_BOXES`` boxes (memory only).
_FIRST_TIER_CAP = 512


_POLISH_LEVELS = (1,)


def _newton_polish(prob, best, best_u, scale, live, steps: int = 3):
    """Newton steps from the minimum's incumbents (score ``-f``) of the poses ``live``, kept where feasible and
    lower.

    The Hessian is the central difference of the tables' point gradient (step 1e-6 of the preload box); a
    step is tried only where it is positive definite.  Only incumbents change: the bounds never use this.
    """
    pose = live[np.isfinite(best[live])]  # poses still searched, with an incumbent
    if pose.size == 0:
        return best, best_u
    u = best_u[pose].copy()
    f_best = -best[pose]
    for _ in range(steps):
        step, ok = prob.newton_step(pose, u, 1e-6 * scale[pose])
        if not np.any(ok):
            break
        cand = u - step
        f_new, _, feasible = prob.value(pose, cand)
        better = ok & feasible & (f_new < f_best)
        u[better] = cand[better]
        f_best = np.where(better, f_new, f_best)
    best = best.copy()
    best_u = best_u.copy()
    best[pose] = -f_best
    best_u[pose] = u
    return best, best_u


def _group_best(best, group_size: int):
    """Each problem's incumbent score shared across its group (the faces of one pose): the group's best."""
    if group_size == 1:
        return best
    return np.repeat(best.reshape(-1, group_size).max(axis=1), group_size)


def _over_cap(pose, N, cap):
    """The poses whose live boxes ``pose`` (their pose indices) would exceed ``cap`` once halved, shape (N,):
    decided per pose from its own boxes alone, so that a pose's result never depends on the other poses of its
    batch."""
    return 2 * np.bincount(pose, minlength=N) > cap


def _cap_poses(pose, lo, hi, opt, over, frozen, is_frozen, capped):
    """Stop the poses ``over`` (:func:`_over_cap`): their boxes' bounds stay in their certificates (``frozen``,
    ``is_frozen`` and ``capped`` are updated in place).

    Returns
    -------
    pose, lo, hi, opt : the boxes of the other poses; stop : no box is left
    """
    halt = over[pose]
    np.maximum.at(frozen, pose[halt], opt[halt])
    is_frozen |= over
    capped |= over
    pose, lo, hi, opt = pose[~halt], lo[~halt], hi[~halt], opt[~halt]
    return pose, lo, hi, opt, pose.size == 0


class LndetQuantity:
    """``ln det K_x``, the quantity :func:`branch_and_bound` searches by default.

    A quantity is what the driver plugs in: ``problem(...)`` makes the object that bounds boxes of one batch of
    poses (``boxes(pose, lo, hi, anchor) -> BoxBounds``, and the attributes ``geometric``, ``log_convex``,
    ``log_convex_reach``, ``basis``, ``tau0``, ``incumbent`` the driver reads or sets), ``take(index)`` the same
    quantity over a subset of the poses (the driver searches chunks of them), ``split_at`` where boxes are cut,
    and ``polish`` improves incumbents at the levels ``polish_levels`` (never a bound); ``infinite_values`` says
    whether an infinite seed is a value, ``vertex_witnesses`` whether the vertices of ``F`` are tried first.  The
    control quantities
    of :mod:`._directional` are the other implementation (``_directional.FormQuantity``).
    """

    polish_levels = _POLISH_LEVELS
    #: Whether an infinite value is a value (a seed, an incumbent); ``ln det``'s ``-inf`` is "no positive definite
    #: ``K_x``", not a value to start from.
    infinite_values = False
    #: Whether the minimum with the geometric term tries the vertices of ``F`` for a point whose ``K_x`` is not
    #: positive definite before any box (:func:`_vertex_witnesses`, which reads ``problem.value``: ``ln det``'s
    #: points).
    vertex_witnesses = True

    def take(self, index):
        return self

    def problem(self, A, basis, tau0, caps, tables, hessians, *, sense, interior_only, tol):
        prob = LndetProblem(A, basis, tau0, caps, tables, hessians)
        prob.interior_only = bool(interior_only)
        prob.sign = 1.0 if sense == "max" else -1.0
        prob.tol = float(tol)
        if sense == "min" and hessians is None:
            # ln k_j is convex for |tau_j| up to log_convex_cap, and for tau_j of one sign up to log_convex_reach
            # (a table whose g'(0+) < 0 has a concave kink at 0: the minimum's certificate then holds on the
            # boxes where that joint's torque keeps its sign)
            reach = np.array([t.log_convex_reach for t in tables])
            if np.any(reach > 0):
                prob.log_convex = np.array([t.log_convex_cap for t in tables])
                prob.log_convex_reach = reach
        return prob

    @staticmethod
    def split_at(sense, interior_only):
        # the initial box is centred on u = 0, the least-norm torques tau0, near which the minimum lies (exactly
        # there without a load): halving would put it on the sides of 2^d boxes, each then refined to the
        # tolerance; cutting at 0.45 leaves it inside one (4R^RR under (0, -5): 17 boxes per pose, not 47).  The
        # maximum inside F (interior_only) gains from it too, for its critical points sit there as well (4R^RR:
        # 14.1 boxes per pose, not 15.3); the faces' searches do not (18.4 at 0.5, 18.5 at 0.45)
        return 0.45 if sense == "min" or interior_only else 0.5

    @staticmethod
    def polish(prob, sense, best, best_u, scale, live):
        if sense == "min" and not prob.geometric:
            return _newton_polish(prob, best, best_u, scale, live)
        return best, best_u


#: The default quantity of :func:`branch_and_bound`.
LNDET = LndetQuantity()


def branch_and_bound(A, basis, tau0, caps, tables, *, sense: str, hessians=None, tol: float = DEFAULT_TOLERANCE,
                     levels: int | None = None, max_boxes: int = _MAX_BOXES, interior_only: bool = False,
                     incumbent=None, group_size: int = 1, known_pd=None,
                     max_live_per_pose: int = MAX_LIVE_BOXES_PER_POSE, quantity=LNDET,
                     rtol: float = 0.0, two_tiers: bool = True, floor=None) -> BranchAndBoundResult:
    """The certified maximum or minimum of ``ln det K_x`` (or of another ``quantity``) over the feasible preload
    set at every pose.

    Parameters
    ----------
    A : ndarray, shape (N, p, 2)
        ``d q_a / d x`` at valid poses.
    basis : ndarray, shape (N, p, d)
        Preload basis ``N``, ``1 <= d``.
    tau0 : ndarray, shape (N, p)
        Particular torques.
    caps : ndarray, shape (p,)
        Torque capacity of every joint.
    tables : list of EvenFunctionTable, length p
        Joint stiffness of every joint as a function of its torque (for this sense).
    sense : {"max", "min"}
    hessians : ndarray, shape (N, p, 2, 2), optional
        The Hessians ``H_j`` of the geometric term, when it is included.
    tol : float, optional
        Gap at which a pose stops (default :data:`DEFAULT_TOLERANCE`).
    rtol : float, optional
        A gap relative to the incumbent added to ``tol`` (the control quantities' certificates are relative).
    levels : int, optional
        Halvings per pose (default :data:`DEFAULT_LEVELS` times ``d``).
    max_boxes : int, optional
        Sets the size of the chunks of poses searched together (memory only: no result depends on it).
    interior_only : bool, optional
        Only the critical points inside the feasible set are sought: a box whose gradient enclosure excludes 0
        is dropped (its extremes lie on the faces, searched apart).
    incumbent : (ndarray, ndarray), shapes (N,), (N, d), optional
        Values found elsewhere and their points (NaN: none) that the search starts from.
    group_size : int, optional
        Consecutive problems that are parts of one pose's feasible set (its faces) share their incumbent.
    max_live_per_pose : int, optional
        A pose's budget: it stops (``certified`` False, its open boxes' bounds in its gap) when its live boxes
        would exceed this once halved, or after ``levels`` halvings.  Both budgets are the pose's own, so its
        result is the same alone, in any batch and in any chunk (default :data:`MAX_LIVE_BOXES_PER_POSE`).
    known_pd : ndarray of bool, shape (N,), optional
        Poses known (from another search, e.g. the maximum's) to hold a feasible point with a positive definite
        ``K_x``.  With the geometric term the minimum of such a pose is ``-inf`` as soon as this search meets a
        feasible point whose ``K_x`` is not positive definite (``F`` is convex: between the two ``det K_x``
        falls to 0 on positive definite matrices), whether or not it met a positive definite one itself.
    quantity : optional
        What is searched (default :data:`LNDET`; see :class:`LndetQuantity` for what a quantity provides).
    two_tiers : bool, optional
        Search every pose with a small cap first and the poses that reach it again with the full one (the
        default, faster); False searches once with the full cap.  The result is the same (tested).
    floor : ndarray, shape (N, d), optional
        Lower ends of the initial boxes where finite (the rest as computed): the search covers only the part
        of the feasible set above them, e.g. one half of a mirror-symmetric problem (``u_0 >= 0``).

    Returns
    -------
    BranchAndBoundResult
    """
    N, p, d = basis.shape
    if N == 0:
        e = np.zeros(0)
        return BranchAndBoundResult(e, np.zeros((0, d)), e, e, e.astype(bool), e.astype(bool), 0)
    per_pose = dict(A=A, basis=basis, tau0=tau0, hessians=hessians, known_pd=known_pd,
                    seed_f=None if incumbent is None else incumbent[0],
                    seed_u=None if incumbent is None else incumbent[1], floor=floor)
    fixed = dict(caps=caps, tables=tables, sense=sense, tol=tol, rtol=rtol, levels=levels,
                 interior_only=interior_only, group_size=group_size)
    # Two tiers, one result: every pose is searched with the cap of the first tier, whose chunks are as large as
    # the typical pose allows (a few hundred boxes per pose at the widest level); the few poses that reach it
    # are searched again, from the start and in small chunks, with the full cap.  A pose's search equals an
    # uncapped one until its cap binds, so the result of every pose is that of a search with the full cap.
    first_cap = min(int(max_live_per_pose), _FIRST_TIER_CAP * 2 ** d) if two_tiers else int(max_live_per_pose)
    chunk = max(1, int(max_boxes // (64 * 2 ** d))) if two_tiers else max(1, int(8 * max_boxes // (2 * first_cap)))
    res, capped = _chunked(per_pose, quantity, fixed, first_cap, chunk)
    if first_cap < max_live_per_pose and np.any(capped):
        # whole groups (the faces of one pose share their incumbent)
        again = np.repeat(capped.reshape(-1, group_size).any(axis=1), group_size)
        idx = np.flatnonzero(again)
        sub = {k: None if v is None else v[idx] for k, v in per_pose.items()}
        chunk = max(1, int(8 * max_boxes // (2 * max_live_per_pose)))
        res2, _ = _chunked(sub, quantity.take(idx), fixed, int(max_live_per_pose), chunk)
        fields = {}
        for f in ("value", "u", "bound", "gap", "feasible", "certified"):
            v = getattr(res, f).copy()
            v[idx] = getattr(res2, f)
            fields[f] = v
        res = BranchAndBoundResult(**fields, boxes=res.boxes + res2.boxes)
    return res


def _chunked(per_pose, quantity, fixed, cap, chunk):
    """:func:`_search` over parts of at most about ``chunk`` poses (whole groups), concatenated; and which poses
    reached ``cap``."""
    N = per_pose["A"].shape[0]
    group_size = fixed["group_size"]
    if N <= chunk:
        return _search(**per_pose, quantity=quantity, **fixed, cap=cap)
    # equal parts: a small last part would pay a whole search's fixed cost (some 60 levels) for few poses
    size = -(-N // -(-N // chunk))
    size = -(-size // group_size) * group_size  # a group stays in one part
    parts = [_search(**{k: None if v is None else v[i:i + size] for k, v in per_pose.items()},
                     quantity=quantity.take(slice(i, i + size)), **fixed, cap=cap)
             for i in range(0, N, size)]
    res = BranchAndBoundResult(*(np.concatenate([getattr(r, f) for r, _ in parts]) for f in
                                 ("value", "u", "bound", "gap", "feasible", "certified")),
                               sum(r.boxes for r, _ in parts))
    return res, np.concatenate([c for _, c in parts])


#: How far the vertices of F are pulled towards ``u = 0`` (:func:`_vertex_witnesses`), relative: far above the
#: round-off of the vertex (some 1e-15 of it), far below anything that changes ``K_x``'s definiteness but at a
#: point where its determinant is within 1e-9 relative of 0.
_VERTEX_PULL = 1e-9


def _vertex_points(basis, tau0, caps):
    """The vertices of every pose's feasible set ``F = {u : |tau0 + N u| <= caps}``, pulled by
    :data:`_VERTEX_PULL` towards ``u = 0``, and which of them are feasible.

    A vertex is where ``d`` of the torque bounds hold with equality: for every ``d`` joints and signs, the
    solution of ``N_S u = s cap_S - tau0_S`` (rows numerically dependent give no point).  At ``u = 0`` the torques
    are ``tau0``; where they are within the caps (the usual case) the pulled vertex has
    ``tau = (1 - pull) tau(v) + pull tau0``, strictly inside the bounds the vertex holds, so that its feasibility
    is decided without a tolerance (a candidate that fails it is dropped, whatever the reason).

    Returns
    -------
    u : ndarray, shape (N, V, d)
        ``V = C(p, d) 2^d`` candidates per pose (NaN where the rows are dependent).
    feasible : ndarray of bool, shape (N, V)
    """
    from itertools import combinations, product

    N, p, d = basis.shape
    subsets = np.array(list(combinations(range(p), d)), dtype=np.intp)  # (S, d)
    signs = np.array(list(product((-1.0, 1.0), repeat=d)))  # (2^d, d)
    M = basis[:, subsets]  # (N, S, d, d): the rows N_j of each subset
    rhs = signs[None, None, :, :] * caps[subsets][None, :, None, :] - tau0[:, subsets][:, :, None, :]  # (N, S, 2^d, d)
    det = np.linalg.det(M)
    scale = np.prod(np.linalg.norm(M, axis=-1), axis=-1)  # Hadamard: |det| <= the product of the row norms
    indep = np.isfinite(det) & (np.abs(det) > 1e-12 * scale)
    M = np.where(indep[..., None, None], M, np.eye(d))
    u = np.linalg.solve(M[:, :, None], rhs[..., None])[..., 0]  # (N, S, 2^d, d)
    u = np.where(indep[:, :, None, None], u * (1.0 - _VERTEX_PULL), np.nan).reshape(N, -1, d)
    tau = tau0[:, None, :] + np.einsum("npd,nvd->nvp", basis, u)
    with np.errstate(invalid="ignore"):
        feasible = np.all(np.abs(tau) <= caps, axis=-1)
    return u, feasible


def _vertex_witnesses(prob, caps, found, found_pd, found_nonpd, nonpd_u):
    """The vertices of F (:func:`_vertex_points`) as feasible points of the minimum's search with the geometric
    term: each pose's first feasible vertex whose ``K_x`` is not positive definite becomes its witness
    ``nonpd_u``, and any feasible one sets ``found`` and (positive definite) ``found_pd``; all updated in place.
    No incumbent changes: the vertices tell only where ``K_x`` is or is not positive definite, which ends the
    search of a pose whose minimum is then ``-inf`` (the module docstring)."""
    N, p, d = prob.basis.shape
    u, feasible = _vertex_points(prob.basis, prob.tau0, caps)
    V = u.shape[1]
    pose = np.repeat(np.arange(N), V)
    pts = np.where(feasible[..., None], u, 0.0).reshape(N * V, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        _, pd, _ = prob.value(pose, pts)
    pd = pd.reshape(N, V) & feasible
    nonpd = ~pd & feasible
    found |= np.any(feasible, axis=1)
    found_pd |= np.any(pd, axis=1)
    first = np.argmax(nonpd, axis=1)
    new = np.any(nonpd, axis=1) & ~found_nonpd
    nonpd_u[new] = u[new, first[new]]
    found_nonpd |= new


def _search(A, basis, tau0, hessians, known_pd, seed_f, seed_u, floor, *, quantity, caps, tables, sense, tol, rtol,
            levels, interior_only, group_size, cap):
    """The search of :func:`branch_and_bound` over one batch of poses with a per-pose cap of live boxes.

    Returns
    -------
    BranchAndBoundResult
    capped : ndarray of bool, shape (N,)
        The poses that stopped at ``cap``.
    """
    N, p, d = basis.shape
    incumbent = None if seed_f is None else (seed_f, seed_u)
    prob = quantity.problem(A, basis, tau0, caps, tables, hessians, sense=sense, interior_only=interior_only,
                            tol=tol)
    sign = 1.0 if sense == "max" else -1.0
    levels = DEFAULT_LEVELS * d if levels is None else int(levels)
    split_at = quantity.split_at(sense, interior_only)
    # the initial box: u = P (tau - tau0) with P = N^+, for tau in the torque box |tau| <= caps
    NtN = np.einsum("npa,npb->nab", basis, basis)
    P = np.linalg.solve(NtN, np.swapaxes(basis, 1, 2))  # (N, d, p)
    centre = -np.einsum("nap,np->na", P, tau0)
    half = np.einsum("nap,p->na", np.abs(P), caps) * (1.0 + 1e-12)
    pose = np.arange(N)
    lo, hi = centre - half, centre + half
    if floor is not None:
        lo = np.where(np.isfinite(floor), np.maximum(lo, floor), lo)
    scale = np.max(half, axis=1)  # for the split rule: widths relative to the initial box

    best = np.full(N, -np.inf)  # incumbent score (sign * f)
    best_u = np.full((N, d), np.nan)
    found = np.zeros(N, dtype=bool)
    found_pd = np.zeros(N, dtype=bool)
    found_nonpd = np.zeros(N, dtype=bool)
    nonpd_u = np.full((N, d), np.nan)  # a feasible point where K_x is not positive definite
    settled = np.full(N, -np.inf)  # largest optimistic score of boxes dropped within the tolerance
    frozen = np.full(N, -np.inf)  # largest optimistic score of boxes left when a pose ran out of budget
    is_frozen = np.zeros(N, dtype=bool)
    capped = np.zeros(N, dtype=bool)
    if known_pd is not None:
        found_pd |= np.asarray(known_pd, dtype=bool)
    if incumbent is not None:  # feasible, positive definite points found elsewhere (NaN: none)
        seed_f, seed_u = incumbent
        seeded = ~np.isnan(seed_f) if quantity.infinite_values else np.isfinite(seed_f)
        best = np.where(seeded, sign * seed_f, best)
        best_u = np.where(seeded[:, None], seed_u, best_u)
        found |= seeded
        found_pd |= seeded
    if prob.geometric and sign < 0 and quantity.vertex_witnesses:
        # the minimum is -inf as soon as F holds a positive definite and a not positive definite point; the
        # latter sit where the preload is large, at the vertices of F first: tried before any box
        _vertex_witnesses(prob, caps, found, found_pd, found_nonpd, nonpd_u)
    evaluated = 0
    contiguous = np.ascontiguousarray
    opt_left = np.zeros(0)
    for level in range(levels + 1):
        if pose.size == 0:
            break
        evaluated += pose.size
        if level in quantity.polish_levels:
            best, best_u = quantity.polish(prob, sense, best, best_u, scale, np.unique(pose))
        anchor = best_u[pose] if prob.log_convex is not None else None
        prob.incumbent = _group_best(best, group_size)
        b = prob.boxes(pose, lo, hi, anchor)
        lo, hi = b.lo, b.hi
        # incumbents, then which boxes are settled, stuck or alive, in one compiled pass
        alive = np.empty(pose.size, dtype=bool)
        opt = np.empty(pose.size)
        n_alive = update_level(
            contiguous(pose, dtype=np.int64), contiguous(b.keep), contiguous(b.f_lo), contiguous(b.f_hi),
            contiguous(b.centre), contiguous(b.f_c), contiguous(b.feasible_centre), contiguous(b.pd_centre),
            contiguous(b.no_pd), contiguous(b.f_c_enclosure[0]), contiguous(b.f_c_enclosure[1]),
            contiguous(b.extra.rows, dtype=np.int64), contiguous(b.extra.u, dtype=float),
            contiguous(b.extra.f, dtype=float), sign, prob.geometric, float(tol), float(rtol), int(group_size), best,
            best_u, found, found_pd, found_nonpd, nonpd_u, settled, frozen, is_frozen, alive, opt)
        if level == levels or n_alive == 0:
            pose, lo, hi, opt_left = pose[alive], lo[alive], hi[alive], opt[alive]
            break
        # some pose may be over its cap: only then are the boxes compacted (none is when all the batch's boxes
        # are within one cap)
        over = _over_cap(pose[alive], N, cap) if 2 * n_alive > cap else None
        if over is not None and np.any(over):
            pose, lo, hi, opt = pose[alive], lo[alive], hi[alive], opt[alive]
            pose, lo, hi, opt_left, stop_now = _cap_poses(pose, lo, hi, opt, over, frozen, is_frozen, capped)
            if stop_now:
                break
            alive, n_alive = np.ones(pose.size, dtype=bool), pose.size
        pose, lo, hi = split_boxes(contiguous(pose, dtype=np.int64), contiguous(lo), contiguous(hi), alive,
                                   n_alive, scale, split_at)
        if prob.log_convex is not None and level >= min(_POLISH_LEVELS):
            # the minimum's box that holds the incumbent: a convex box about it, certified at once by the
            # tangent plane there, and the slabs of the rest (fewer boxes per pose: ``BranchAndBoundResult.boxes``)
            pose, lo, hi = anchor_split(pose, lo, hi, contiguous(best_u), prob.basis, prob.tau0,
                                        contiguous(prob.log_convex, dtype=float),
                                        contiguous(prob.log_convex_reach, dtype=float))
    remaining = np.full(N, -np.inf)
    np.maximum.at(remaining, pose, opt_left)
    open_ = np.zeros(N, dtype=bool)
    open_[pose] = True
    open_ |= is_frozen
    bound_score = np.maximum(np.maximum(np.maximum(settled, remaining), frozen), best)
    value = sign * best
    bound = sign * bound_score
    if prob.geometric and sign < 0:
        unbounded = found_pd & found_nonpd
        # the minimum's witness is a feasible point whose K_x is not positive definite
        best_u = np.where(unbounded[:, None], nonpd_u, best_u)
        value = np.where(unbounded, -np.inf, value)
        bound = np.where(unbounded, -np.inf, bound)
        open_ &= ~unbounded
    feasible = found
    value = np.where(feasible, value, np.nan)
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - value), np.nan)
    gap = np.where(np.isinf(value) & np.isinf(bound), 0.0, gap)
    certified = ~open_ & (feasible | ~open_)
    return BranchAndBoundResult(value, best_u, bound, gap, feasible, certified, evaluated), capped

r"""A certified, batched branch and bound for the extremes of ``ln det K_x`` over the feasible preload set.

At one pose the joint torques are ``tau = tau_0 + N u`` with ``u`` in ``R^d`` (``d <= 4``), and the feasible
set is the polytope ``F = {u : |tau_j(u)| <= cap_j}``.  Every joint stiffness is a function of its own torque,
``k_j = g_j(tau_j)`` (:mod:`vsmlab.analysis._joint_tables`; a VIA's free co-contraction is already optimised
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

With the geometric term ``K_x`` can be indefinite.  Extremes are taken over the positive definite part of
``F``: the maximum ignores the rest; the minimum is ``-inf`` as soon as ``F`` holds both a positive definite
and a not positive definite point (between them ``det K_x`` falls to 0 on positive definite matrices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._box_kernel import anchor_split, box_bounds, kernel_applies, pack_tables, point_values, split_boxes, update_level
from ._minors import congruence_det, matrix_entries, subset_minors

__all__ = ["BranchAndBoundResult", "branch_and_bound", "DEFAULT_TOLERANCE", "DEFAULT_LEVELS", "MAX_LIVE_BOXES_PER_POSE"]

#: Default tolerance of the certificate: the gap in ``ln det K_x`` at which a pose stops.
DEFAULT_TOLERANCE = 1e-6
#: Default budget of halvings per pose and preload dimension: every level halves one side of the surviving
#: boxes, and 40 halvings take a side to 1e-12 of the torque range, below the tables' resolution.
DEFAULT_LEVELS = 40
#: Sets the chunks of poses searched together: about ``_MAX_BOXES / (64 * 2^d)`` poses (memory only).
_MAX_BOXES = 400_000
#: A pose's own budget of live boxes (:func:`branch_and_bound`): the Table 1 cases under loads and with the
#: geometric term need at most a few thousand (measured at N = 101), so 32768 leaves a margin while a pose that
#: cannot be certified (a rough measured law) stops after some 10^5 boxes.
MAX_LIVE_BOXES_PER_POSE = 32_768
#: The first tier's cap per unit of ``2^d`` (:func:`branch_and_bound`): 256 * 4 = 1024 live boxes for ``d = 2``,
#: which some 0.05% of the searches of Table 1 with the geometric term exceed (N = 101).
_FIRST_TIER_CAP = 256


@dataclass(frozen=True)
class BranchAndBoundResult:
    """The certified extreme at every pose of a batch.

    Attributes
    ----------
    value : ndarray, shape (N,)
        The best ``ln det K_x`` found (the incumbent); NaN where no feasible point was found, ``-inf`` for
        a minimum that is unbounded below (see the module docstring) or a maximum with no positive definite
        ``K_x``.
    u : ndarray, shape (N, d)
        Its preload coordinates (NaN where infeasible); for a minimum that is unbounded below, a feasible
        point where ``K_x`` is not positive definite.
    bound : ndarray, shape (N,)
        An upper bound of the true maximum, or a lower bound of the true minimum.
    gap : ndarray, shape (N,)
        ``|bound - value|`` (0 where both are ``-inf``); the true extreme lies within it.
    feasible : ndarray of bool, shape (N,)
        A feasible point was found.
    certified : ndarray of bool, shape (N,)
        The search finished within its budget: the gap is at most the tolerance, or the pose is proved
        infeasible.
    boxes : int
        Boxes evaluated over the whole batch.
    """

    value: np.ndarray
    u: np.ndarray
    bound: np.ndarray
    gap: np.ndarray
    feasible: np.ndarray
    certified: np.ndarray
    boxes: int


def _groups(tables):
    """Columns of each distinct table: ``[(table, cols)]``."""
    seen = {}
    for j, t in enumerate(tables):
        seen.setdefault(id(t), (t, []))[1].append(j)
    return [(t, np.array(cols, dtype=np.intp)) for t, cols in seen.values()]


def _stiffness(groups, shape, fn):
    """Apply ``fn(table, cols)`` -> tuple of arrays (..., len(cols)) per group into full (..., p) arrays."""
    outs = None
    for table, cols in groups:
        vals = fn(table, cols)
        if outs is None:
            outs = [np.empty(shape) for _ in vals]
        for o, v in zip(outs, vals):
            o[..., cols] = v
    return outs


def interval_product(alo, ahi, blo, bhi):
    """Interval product ``[alo, ahi] * [blo, bhi]``."""
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return np.minimum(np.minimum(p1, p2), np.minimum(p3, p4)), np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))


def _isq(lo, hi):
    """Interval square."""
    a, b = lo * lo, hi * hi
    return np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(a, b)), np.maximum(a, b)


def _signed_sum(klo, khi, w):
    """Range of ``sum_j k_j w_j`` for ``k_j`` in ``[klo_j, khi_j]`` and fixed signed weights ``w``."""
    return (np.sum(np.where(w >= 0, klo, khi) * w, axis=-1), np.sum(np.where(w >= 0, khi, klo) * w, axis=-1))


def _det3(K00, K01, K02, K11, K12, K22):
    """Determinant and leading 2x2 minor of symmetric 3x3 matrices from their upper-triangle entries."""
    minor2 = K00 * K11 - K01 * K01
    det = K00 * (K11 * K22 - K12 * K12) - K01 * (K01 * K22 - K12 * K02) + K02 * (K01 * K12 - K11 * K02)
    return det, minor2


class _Problem:
    """The data of one batch of poses, and the evaluation of boxes and points."""

    def __init__(self, A, basis, tau0, caps, tables, hessians, compiled=True):
        self.A = A
        self.basis = basis
        self.abs_basis = np.abs(basis)
        self.movable = np.any(self.abs_basis > 0, axis=-1)  # (N, p)
        self.tau0 = tau0
        self.caps = caps
        self.groups = _groups(tables)
        self.N, self.p, self.d = basis.shape
        self.m = A.shape[-1]  # 2: a point end-effector; 3: a platform (x, y, phi)
        self.entry_index = matrix_entries(self.m)  # (a, b), a <= b: K[a, b] per unit joint stiffness is w[e]
        self.w = tuple(A[..., a] * A[..., b] for a, b in self.entry_index)  # (N, p) each
        self.pairs, self.m2 = subset_minors(A)  # Cauchy-Binet: pairs (m = 2) or triples (m = 3) of joints
        self.geometric = hessians is not None
        # (p,): |tau_j| up to which ln k_j is convex, when the minimum's convexity bound is switched on
        self.log_convex = None
        # only extremes inside F are sought (those on its faces are searched apart): a box whose gradient
        # enclosure excludes 0 holds none, whichever bounds it touches
        self.interior_only = False
        self.sign = 1.0  # 1: the maximum is sought, -1: the minimum (the compiled bounds' rules depend on it)
        # the incumbent score (sign * f) of each pose's group at the start of a level, and the tolerance: the
        # compiled bounds skip what a box needs no more once its natural bounds settle it (None: -inf)
        self.incumbent = None
        self.tol = DEFAULT_TOLERANCE
        if self.geometric:
            H = np.stack([hessians[..., a, b] for a, b in self.entry_index], axis=-1)  # (N, p, E)
            self.G0 = np.einsum("np,npe->ne", tau0, H)  # (N, E)
            self.Gu = np.einsum("npa,npe->nae", basis, H)  # (N, d, E)
        # the compiled box bounds where they apply (interpolated tables; a 2x2 K with the geometric term)
        self.packed = None
        if compiled and kernel_applies(tables, self.m, self.geometric):
            pack = pack_tables(tables)
            self.packed = pack.arrays
            self.subsets = np.array(self.pairs, dtype=np.int64).reshape(-1, self.m)
            self.m2 = np.ascontiguousarray(self.m2, dtype=float)
            self.basis = np.ascontiguousarray(self.basis, dtype=float)
            self.tau0 = np.ascontiguousarray(self.tau0, dtype=float)
            self.caps = np.ascontiguousarray(self.caps, dtype=float)
            self.movable = np.ascontiguousarray(self.movable)
            if self.geometric:
                self.w_stacked = np.ascontiguousarray(np.stack(self.w, axis=-1), dtype=float)  # (N, p, 3)
                self.G0 = np.ascontiguousarray(self.G0, dtype=float)
                self.Gu = np.ascontiguousarray(self.Gu, dtype=float)
            else:
                self.w_stacked, self.G0, self.Gu = np.zeros((1, 1, 3)), np.zeros((1, 3)), np.zeros((1, 1, 3))

    # -- torques --------------------------------------------------------------------------------------
    def torques(self, pose, c):
        return self.tau0[pose] + np.einsum("bpa,ba->bp", self.basis[pose], c)

    # -- points ---------------------------------------------------------------------------------------
    def value(self, pose, u):
        """``ln det K_x`` at points (clipped torques), whether they are feasible, and whether K is PD."""
        tau = self.torques(pose, u)
        feasible = np.all(np.abs(tau) <= self.caps, axis=-1)
        tau_c = np.clip(tau, -self.caps, self.caps)
        k = _stiffness(self.groups, tau.shape, lambda t, cols: (t.point(tau_c[..., cols])[0],))[0]
        return self._lndet(pose, k, u) + (feasible,)

    def _entries(self, pose, k, u):
        K = [np.sum(k * w[pose], axis=-1) for w in self.w]
        if self.geometric:
            G = self.G0[pose] + np.einsum("ba,bae->be", u, self.Gu[pose])
            K = [Ke + G[:, e] for e, Ke in enumerate(K)]
        return K

    def _lndet(self, pose, k, u):
        if not self.geometric:
            D = self._det(pose, k)
            with np.errstate(divide="ignore"):
                return np.log(D), np.ones(D.shape, dtype=bool)
        if self.m == 2:
            K11, K12, K22 = self._entries(pose, k, u)
            det = K11 * K22 - K12 * K12
            pd = (K11 > 0) & (det > 0)
        else:
            K = self._entries(pose, k, u)
            det, minor2 = _det3(*K)
            pd = (K[0] > 0) & (minor2 > 0) & (det > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(pd, np.log(np.where(pd, det, 1.0)), -np.inf), pd

    def _det(self, pose, k):
        """Cauchy-Binet ``det K = sum_S prod_{i in S} k_i m_S^2`` of joint stiffnesses ``k`` (B, p)."""
        return congruence_det(self.m2[pose], k, self.pairs)

    def _natural(self, pose, klo, khi, dk_lo, dk_hi):
        """Without the geometric term: ``ln det`` and its gradient enclosed from joint stiffness enclosures
        ``[klo, khi]`` (B, p) and their rates ``d k_j / d u`` in ``[dk_lo, dk_hi]`` (B, p, d)."""
        D_lo = self._det(pose, klo)
        D_hi = self._det(pose, khi)
        # d D / d k_j = sum_{S containing j} prod_{i in S, i != j} k_i m_S^2, monotone in every k_i
        E_lo = self._det_slopes(pose, klo)
        E_hi = self._det_slopes(pose, khi)
        g_lo, g_hi = interval_product(E_lo[..., None], E_hi[..., None], dk_lo, dk_hi)
        g_lo, g_hi = g_lo.sum(axis=1), g_hi.sum(axis=1)  # d D / d u, (B, d)
        with np.errstate(divide="ignore"):
            inv_lo, inv_hi = 1.0 / D_hi, 1.0 / D_lo
            f_lo, f_hi = np.log(D_lo), np.log(D_hi)
        g_lo, g_hi = interval_product(g_lo, g_hi, inv_lo[:, None], inv_hi[:, None])
        return f_lo, f_hi, g_lo, g_hi

    def point_enclosure(self, pose, u):
        """Enclosures of ``f`` and of its gradient at points ``u`` (B, d) (no geometric term): the tables'
        enclosures over degenerate torque intervals."""
        if self.packed is not None and not self.geometric:
            f, g = self._compiled_points(pose, u, True)
            return f[:, 0], f[:, 1], g[:, 0], g[:, 1]
        tau = np.clip(self.torques(pose, u), -self.caps, self.caps)

        def per_table(t, cols):
            return t.bounds(tau[..., cols], tau[..., cols])

        klo, khi, slo, shi = _stiffness(self.groups, tau.shape, per_table)
        basis = self.basis[pose]
        dk_lo, dk_hi = interval_product(slo[..., None], shi[..., None], basis, basis)
        return self._natural(pose, np.maximum(klo, 0.0), khi, dk_lo, dk_hi)

    def point_gradient(self, pose, u):
        """``f`` and its gradient (B, d) at points ``u`` from the tables' point values (no geometric term)."""
        if self.packed is not None and not self.geometric:
            f, g = self._compiled_points(pose, u, False)
            return f[:, 0], g[:, 0]
        tau = np.clip(self.torques(pose, u), -self.caps, self.caps)
        k, dk = _stiffness(self.groups, tau.shape, lambda t, cols: t.point(tau[..., cols]))
        D = self._det(pose, k)
        E = self._det_slopes(pose, k)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.einsum("bp,bpa->ba", E * dk, self.basis[pose]) / D[:, None]
            return np.log(D), g

    def _compiled_points(self, pose, u, enclose):
        """:meth:`point_gradient` (``enclose`` False) or :meth:`point_enclosure` by the compiled loop."""
        B = pose.size
        out_f = np.empty((B, 2))
        out_g = np.empty((B, 2, self.d))
        with np.errstate(divide="ignore", invalid="ignore"):
            point_values(pose.astype(np.int64), np.ascontiguousarray(u, dtype=float), self.basis, self.tau0,
                         self.caps, self.m2, self.subsets, self.packed, bool(enclose), out_f, out_g)
        return out_f, out_g

    def _det_slopes(self, pose, k):
        """``d det / d k_j = sum_{S containing j} prod_{i in S, i != j} k_i m_S^2``, shape (B, p)."""
        m2 = self.m2[pose]
        E = np.zeros(k.shape)
        for q, sub in enumerate(self.pairs):
            for j in sub:
                term = m2[:, q]
                for i in sub:
                    if i != j:
                        term = term * k[:, i]
                E[:, j] += term
        return E

    # -- boxes ----------------------------------------------------------------------------------------
    def boxes(self, pose, lo, hi, anchor=None):
        """Bounds of ``f`` over boxes; see the module docstring.

        Returns
        -------
        keep : ndarray of bool, shape (B,)
            The box may hold a feasible point.
        f_lo, f_hi : ndarray, shape (B,)
            Bounds of ``f`` over the positive definite feasible points of the box (``-inf`` / ``-inf`` where
            it has none; ``f_lo = -inf`` where it may hold both kinds).
        centre : ndarray, shape (B, d)
        f_c, feas_c, pd_c : ndarray, shape (B,)
            The centre's value, feasibility and definiteness.
        no_pd : ndarray of bool, shape (B,)
            The box surely holds no positive definite point.
        """
        candidates = []  # feasible points on the active faces: (box index, u, f)
        if self.packed is not None:
            # the compiled bounds include the tests of boxes touching one or two bounds (k = 1, 2)
            (lo, hi, keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, f_c_lo, f_c_hi, g_lo, g_hi, tc, tr, tl, th,
             touches, n_active, usable, monotone, found) = self._compiled_bounds(pose, lo, hi)
            candidates.append(found)
            first = 3
        else:
            (lo, hi, keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, f_c_lo, f_c_hi, g_lo, g_hi, tc, tr, tl, th,
             touches, n_active, usable, monotone) = self._numpy_bounds(pose, lo, hi)
            first = 1
        # (an interior-only search drops every box whose gradient excludes 0, which is stronger than these
        # tests, and its faces were searched apart: measured the same boxes in 60% of the time without them)
        for k in ([] if self.interior_only else range(first, min(self.d, self.p) + 1)):
            rows = np.flatnonzero(usable & (n_active == k))
            if rows.size:
                excl, f_lo, f_hi, found = self._active_set_bounds(pose, rows, k, touches, g_lo, g_hi, c, lo, hi,
                                                                  tc, tr, f_lo, f_hi)
                monotone[rows] = excl
                candidates.append(found)
        monotone &= usable
        if anchor is not None and self.log_convex is not None:
            f_lo = self._convex_bound(pose, anchor, lo, hi, c, tl, th, f_lo)
        if candidates:
            extra = tuple(np.concatenate(x) for x in zip(*candidates))
        else:
            extra = (np.zeros(0, dtype=np.intp), np.zeros((0, self.d)), np.zeros(0))
        return keep & ~monotone, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, lo, hi, (f_c_lo, f_c_hi), extra

    def _compiled_bounds(self, pose, lo, hi):
        """:meth:`_numpy_bounds` by the compiled loop over boxes (:func:`~._box_kernel.box_bounds`)."""
        B = pose.size
        p, d = self.p, self.d
        lo = np.array(lo, dtype=float, order="C")
        hi = np.array(hi, dtype=float, order="C")
        out_f = np.empty((6, B))
        out_c = np.empty((B, d))
        out_g = np.empty((2, B, d))
        out_t = np.empty((4, B, p))
        out_b = np.empty((7, B), dtype=np.bool_)
        out_n = np.empty((B, p + 1), dtype=np.int64)
        out_u = np.empty((B, d))
        box_bounds(np.ascontiguousarray(pose, dtype=np.int64), lo, hi, self.basis, self.tau0, self.caps,
                   self.movable, self.m2, self.subsets, self.w_stacked, self.G0, self.Gu, self.geometric,
                   self.interior_only, self.sign,
                   self.incumbent if self.incumbent is not None else np.full(self.N, -np.inf), float(self.tol),
                   self.packed, out_f, out_c, out_g, out_t, out_b, out_n, out_u)
        rows = np.flatnonzero(out_b[6])
        found = (rows, out_u[rows], out_f[5, rows])
        f_lo, f_hi, f_c, f_c_lo, f_c_hi = out_f[0], out_f[1], out_f[2], out_f[3], out_f[4]
        keep, feas_c, pd_c, no_pd, usable, monotone = out_b[0], out_b[1], out_b[2], out_b[3], out_b[4], out_b[5]
        return (lo, hi, keep, f_lo, f_hi, out_c, f_c, feas_c, pd_c, no_pd, f_c_lo, f_c_hi, out_g[0], out_g[1],
                out_t[0], out_t[1], out_t[2], out_t[3], out_n[:, :p].astype(bool), out_n[:, p], usable, monotone,
                found)

    def _numpy_bounds(self, pose, lo, hi):
        """The bounds of :meth:`boxes` before the KKT tests on active faces, in NumPy.

        Returns
        -------
        lo, hi : the contracted boxes (B, d); keep, f_lo, f_hi; c (B, d); f_c, feas_c, pd_c, no_pd, f_c_lo,
        f_c_hi (B,); g_lo, g_hi (B, d); tc, tr, tl, th (B, p); touches (B, p); n_active, usable, monotone (B,)
        """
        caps = self.caps
        lo, hi = self.contract(pose, lo, hi)
        c = 0.5 * (lo + hi)
        r = 0.5 * (hi - lo)
        tc = self.torques(pose, c)
        tr = np.einsum("bpa,ba->bp", self.abs_basis[pose], r)
        keep = ~np.any((tc - tr > caps * (1 + 1e-12)) | (tc + tr < -caps * (1 + 1e-12)), axis=-1) & np.all(lo <= hi, axis=-1)
        clipped = (tc - tr < -caps) | (tc + tr > caps)
        tl = np.maximum(tc - tr, -caps)
        th = np.minimum(tc + tr, caps)
        tcc = np.clip(tc, -caps, caps)
        feas_c = np.all(np.abs(tc) <= caps, axis=-1)
        shape = tc.shape

        def per_table(t, cols):
            klo, khi, slo, shi = t.bounds(tl[..., cols], th[..., cols], clipped[..., cols])
            kc = t.point(tcc[..., cols])[0]
            return klo, khi, slo, shi, kc, t.value_error(tcc[..., cols])

        klo, khi, slo, shi, kc, kerr = _stiffness(self.groups, shape, per_table)
        klo = np.maximum(klo, 0.0)
        f_c, pd_c = self._lndet(pose, kc, c)
        # the centre's value is interpolated: its enclosure (for the centred bounds) covers the tables' error
        f_c_lo, f_c_hi = self._lndet(pose, np.maximum(kc - kerr, 0.0), c)[0], self._lndet(pose, kc + kerr, c)[0]
        basis = self.basis[pose]  # (B, p, d)
        # d k_j / d u_a in [slo_j, shi_j] * N_ja
        dk_lo, dk_hi = interval_product(slo[..., None], shi[..., None], basis, basis)  # (B, p, d)
        if not self.geometric:
            f_lo, f_hi, g_lo, g_hi = self._natural(pose, klo, khi, dk_lo, dk_hi)
            certain_pd = np.ones(shape[0], dtype=bool)
            no_pd = np.zeros(shape[0], dtype=bool)
        else:
            geometric = self._geometric_2 if self.m == 2 else self._geometric_3
            certain_pd, no_pd, f_lo, f_hi, g_lo, g_hi = geometric(pose, klo, khi, dk_lo, dk_hi, c, r)
        slope = np.maximum(np.abs(g_lo), np.abs(g_hi))  # (B, d)
        spread = np.sum(slope * r, axis=-1)
        usable = certain_pd & np.isfinite(f_c_lo) & np.isfinite(f_c_hi) & np.all(np.isfinite(slope), axis=-1)
        with np.errstate(invalid="ignore"):
            f_hi = np.where(usable, np.minimum(f_hi, f_c_hi + spread), f_hi)
            f_lo = np.where(usable, np.maximum(f_lo, f_c_lo - spread), f_lo)
        # monotonicity tests (KKT): at an extreme whose active torque bounds are S' the gradient lies in the span
        # of their rows N_j.  Every point of the closed box has its active bounds among the box's set S (the
        # joints whose bound the box touches), so where the part of the gradient enclosure orthogonal to
        # span(N_S) excludes 0 the box holds no extreme (for S empty: the gradient excludes 0).
        # (B, p): the slack covers the round-off of a contracted corner, which lies on a bound up to a few ulps
        slack = caps * (1.0 - 1e-9)
        # a joint whose torque does not move with u (a zero row of the basis: the joint that holds a face of a
        # face search) bounds nothing in u, so it is never an active bound
        touches = ((tc - tr <= -slack) | (tc + tr >= slack)) & self.movable[pose]
        n_active = np.sum(touches, axis=-1)
        excludes = np.any((g_lo > 0) | (g_hi < 0), axis=-1)
        # interior-only: no critical point where the gradient excludes 0, whichever bounds the box touches
        monotone = excludes if self.interior_only else (n_active == 0) & excludes
        return (lo, hi, keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, f_c_lo, f_c_hi, g_lo, g_hi, tc, tr, tl, th,
                touches, n_active, usable, monotone)

    def _entry_bounds(self, pose, klo, khi, c, r):
        """Enclosures ``K[a, b] = (lo, hi)`` of the entries of ``K`` over boxes, both triangles filled: the
        joint stiffness ranges (signed weights off the diagonal) plus the geometric term (affine in ``u``)."""
        Gc = self.G0[pose] + np.einsum("ba,bae->be", c, self.Gu[pose])
        Gr = np.einsum("ba,bae->be", r, np.abs(self.Gu[pose]))
        K = {}
        for e, (a, b) in enumerate(self.entry_index):
            w = self.w[e][pose]
            if a == b:
                lo_e, hi_e = np.sum(klo * w, axis=-1), np.sum(khi * w, axis=-1)
            else:
                lo_e, hi_e = _signed_sum(klo, khi, w)
            K[a, b] = K[b, a] = (lo_e + Gc[:, e] - Gr[:, e], hi_e + Gc[:, e] + Gr[:, e])
        return K

    def _entry_rates(self, pose, dk_lo, dk_hi):
        """Enclosures of ``d K_ab / d u`` (B, d) over boxes, one ``(lo, hi)`` per entry of ``entry_index``."""
        Gu = self.Gu[pose]  # (B, d, E)
        rates = []
        for e in range(len(self.entry_index)):
            w = self.w[e][pose]
            m_lo, m_hi = interval_product(dk_lo, dk_hi, w[..., None], w[..., None])
            rates.append((m_lo.sum(axis=1) + Gu[..., e], m_hi.sum(axis=1) + Gu[..., e]))
        return rates

    @staticmethod
    def _log_and_gradient(det_lo, det_hi, certain_pd, no_pd, num_lo, num_hi):
        """``ln det`` bounds and the gradient enclosure ``num / det`` on surely positive definite boxes."""
        with np.errstate(divide="ignore", invalid="ignore"):
            f_hi = np.where(no_pd, -np.inf, np.log(np.maximum(det_hi, 0.0)))
            f_lo = np.where(certain_pd, np.log(np.where(certain_pd, det_lo, 1.0)), -np.inf)
            inv = np.where(certain_pd, 1.0 / np.where(certain_pd, det_hi, 1.0), 0.0), \
                np.where(certain_pd, 1.0 / np.where(certain_pd, det_lo, 1.0), 0.0)
        g_lo, g_hi = interval_product(num_lo, num_hi, inv[0][:, None], inv[1][:, None])
        return f_lo, f_hi, g_lo, g_hi

    def _geometric_2(self, pose, klo, khi, dk_lo, dk_hi, c, r):
        """Interval bounds of ``ln det K`` and its gradient over boxes, 2x2 ``K`` with the geometric term:
        ``det = K11 K22 - K12^2`` and ``d ln det / d u_a = (K22 M11 - 2 K12 M12 + K11 M22) / det``."""
        K = self._entry_bounds(pose, klo, khi, c, r)
        K11, K12, K22 = K[0, 0], K[0, 1], K[1, 1]
        P = interval_product(*K11, *K22)
        S = _isq(*K12)
        det_lo, det_hi = P[0] - S[1], P[1] - S[0]
        certain_pd = (K11[0] > 0) & (det_lo > 0)
        no_pd = (K11[1] <= 0) | (K22[1] <= 0) | (det_hi <= 0)
        M = self._entry_rates(pose, dk_lo, dk_hi)
        t1 = interval_product(K22[0][:, None], K22[1][:, None], *M[0])
        t2 = interval_product(K12[0][:, None], K12[1][:, None], *M[1])
        t3 = interval_product(K11[0][:, None], K11[1][:, None], *M[2])
        num_lo, num_hi = t1[0] - 2 * t2[1] + t3[0], t1[1] - 2 * t2[0] + t3[1]
        return (certain_pd, no_pd) + self._log_and_gradient(det_lo, det_hi, certain_pd, no_pd, num_lo, num_hi)

    def _geometric_3(self, pose, klo, khi, dk_lo, dk_hi, c, r):
        """Interval bounds of ``ln det K`` and its gradient over boxes, 3x3 ``K`` with the geometric term.

        ``det K`` by cofactor expansion in interval arithmetic; definiteness by Sylvester's criterion on the
        enclosures; ``d ln det / d u_a = sum_ab C_ab dK_ab / det`` (``C`` the cofactors).
        """
        K = self._entry_bounds(pose, klo, khi, c, r)

        def mul(x, y):
            return interval_product(*x, *y)

        def sub(x, y):
            return x[0] - y[1], x[1] - y[0]

        # cofactors C_ab = (-1)^(a+b) det(K without row a, column b); for symmetric K, C is symmetric
        C00 = sub(mul(K[1, 1], K[2, 2]), _isq(*K[1, 2]))
        C01 = sub(mul(K[0, 2], K[1, 2]), mul(K[0, 1], K[2, 2]))
        C02 = sub(mul(K[0, 1], K[1, 2]), mul(K[0, 2], K[1, 1]))
        C11 = sub(mul(K[0, 0], K[2, 2]), _isq(*K[0, 2]))
        C12 = sub(mul(K[0, 1], K[0, 2]), mul(K[0, 0], K[1, 2]))
        C22 = sub(mul(K[0, 0], K[1, 1]), _isq(*K[0, 1]))
        t0, t1, t2 = mul(K[0, 0], C00), mul(K[0, 1], C01), mul(K[0, 2], C02)
        det_lo, det_hi = t0[0] + t1[0] + t2[0], t0[1] + t1[1] + t2[1]
        certain_pd = (K[0, 0][0] > 0) & (C22[0] > 0) & (det_lo > 0)
        no_pd = (K[0, 0][1] <= 0) | (K[1, 1][1] <= 0) | (K[2, 2][1] <= 0) | (C22[1] <= 0) | (det_hi <= 0)
        cof = {(0, 0): C00, (0, 1): C01, (0, 2): C02, (1, 1): C11, (1, 2): C12, (2, 2): C22}
        num_lo = np.zeros(dk_lo.shape[:1] + dk_lo.shape[2:])
        num_hi = np.zeros_like(num_lo)
        for (a, b), M in zip(self.entry_index, self._entry_rates(pose, dk_lo, dk_hi)):
            Ce = cof[a, b]
            t = interval_product(Ce[0][:, None], Ce[1][:, None], *M)
            mult = 1.0 if a == b else 2.0  # off-diagonal entries appear twice in sum_ab C_ab dK_ab
            num_lo, num_hi = num_lo + mult * t[0], num_hi + mult * t[1]
        return (certain_pd, no_pd) + self._log_and_gradient(det_lo, det_hi, certain_pd, no_pd, num_lo, num_hi)

    def _convex_bound(self, pose, anchor, lo, hi, c, tl, th, f_lo):
        """Lower bounds of ``f`` on boxes where it is convex: ``f(u) >= f(a) + grad f(a) . (u - a)``.

        Without the geometric term ``f = ln sum_S exp(sum_{i in S} ln k_i + ln m_S^2)`` (Cauchy-Binet): a
        log-sum-exp, convex and non-decreasing in every argument, of functions ``ln k_i(tau_i(u))`` that are
        convex in ``u`` where every ``|tau_i|`` stays within the range on which ``ln k_i`` is convex
        (:attr:`EvenFunctionTable.log_convex_cap`, ``tau`` affine in ``u``).  On such a box the tangent plane at
        any point ``a`` of the box bounds ``f`` from below; ``a`` is the point of the box nearest to the pose's
        incumbent (the incumbent itself when the box holds it: the bound is then the incumbent's value up to
        its gradient's residual), or the centre where there is no incumbent yet.
        """
        tmax = np.maximum(np.abs(tl), np.abs(th))
        convex = np.all(tmax <= self.log_convex, axis=-1)
        if not np.any(convex):
            return f_lo
        rows = np.flatnonzero(convex)
        # the point of the box nearest to the incumbent: for a box that does not hold the minimiser the
        # tangent plane there rises into the box (approximately), for one that does it is the incumbent
        a = np.clip(anchor[rows], lo[rows], hi[rows])
        a = np.where(np.isfinite(a), a, c[rows])
        fa_lo, _, ga_lo, ga_hi = self.point_enclosure(pose[rows], a)
        d_lo, d_hi = lo[rows] - a, hi[rows] - a
        lin = np.minimum(np.minimum(ga_lo * d_lo, ga_lo * d_hi), np.minimum(ga_hi * d_lo, ga_hi * d_hi))
        with np.errstate(invalid="ignore"):
            bound = fa_lo + lin.sum(axis=-1)
        f_lo = f_lo.copy()
        f_lo[rows] = np.where(np.isfinite(bound), np.maximum(f_lo[rows], bound), f_lo[rows])
        return f_lo

    def _active_set_bounds(self, pose, rows, k, touches, g_lo, g_hi, c, lo, hi, tc, tr, f_lo, f_hi):
        r"""The KKT test and centred bounds about a point of the active faces, for boxes touching k bounds.

        For the boxes ``rows``, each touching the bounds of the k joints ``S`` (rows ``n_i = N_i`` of the basis,
        sides ``s_i = +-1``): ``c'`` is the projection of the centre onto ``{tau_i = s_i cap_i, i in S}``, used
        where it lies in the box.  With ``w = u - c'`` and the gradient split as
        ``g = sum_i mu_i n_i + P g`` (``P`` the projection orthogonal to ``span(n_S)``),

        .. math:: f(u) - f(c') = g(\xi) \cdot w = \sum_i (s_i \mu_i)(s_i n_i \cdot w) + (P g) \cdot w,

        where ``s_i n_i . w <= 0`` on the feasible side of each face.  Near an extreme on these faces ``g`` lies
        in ``span(n_S)`` with ``s_i mu_i >= 0`` (maximum) or ``<= 0`` (minimum), so the bound shrinks with the
        square of the box, where the plain centred form shrinks only linearly.

        Returns
        -------
        excluded : ndarray of bool, shape (R,)
            ``P g`` excludes 0: no KKT point in the box (only for ``k < d``, and independent rows ``n_S``).
        f_lo, f_hi : ndarray, shape (B,)
            The bounds, tightened where this one is better.
        found : tuple of ndarray
            The points ``c'`` that are feasible with a positive definite ``K``, as incumbent candidates: their
            boxes' indices (R',), ``u`` (R', d) and ``f`` (R',).
        """
        caps = self.caps
        d = self.d
        if k == 1:
            idx = np.argmax(touches[rows], axis=-1)[:, None]  # (R, 1): the touched joint
        else:
            idx = np.argsort(~touches[rows], axis=-1, kind="stable")[:, :k]  # (R, k): the touched joints
        R = rows.size
        at = np.arange(R)[:, None]
        Nb = self.basis[pose[rows]]  # (R, p, d)
        M = Nb[at, idx]  # (R, k, d)
        tcs, trs = tc[rows][at, idx], tr[rows][at, idx]
        cap = caps[idx]
        side = np.where(tcs + trs >= cap * (1.0 - 1e-9), 1.0, -1.0)  # the face each joint may touch
        G = np.einsum("rka,rla->rkl", M, M)
        scale = np.einsum("rkk->r", G)
        # rows of N_S numerically dependent (relative det below 1e-12): no test, no bound for that box
        if k == 1:
            detG = G[:, 0, 0]
            indep = np.isfinite(detG) & (detG > 1e-12 * scale)
            with np.errstate(divide="ignore", invalid="ignore"):
                Ginv = np.where(indep[:, None, None], 1.0 / np.where(indep, detG, 1.0)[:, None, None], np.nan)
        elif k == 2:
            detG = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0]
            indep = np.isfinite(detG) & (detG > 1e-12 * scale ** 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                inv_det = np.where(indep, 1.0 / np.where(indep, detG, 1.0), np.nan)
            Ginv = np.stack([np.stack([G[:, 1, 1], -G[:, 0, 1]], -1), np.stack([-G[:, 1, 0], G[:, 0, 0]], -1)],
                            -2) * inv_det[:, None, None]
        else:
            Ginv = np.full(G.shape, np.nan)
            detG = np.linalg.det(G)
            indep = np.isfinite(detG) & (detG > 1e-12 * scale ** k)
            if np.any(indep):
                Ginv[indep] = np.linalg.inv(G[indep])
        Wmu = np.einsum("rkl,rla->rka", Ginv, M)  # mu = Wmu g, (R, k, d)
        P = np.eye(d)[None] - np.einsum("rka,rkb->rab", M, Wmu)  # (R, d, d)
        gl, gh = g_lo[rows], g_hi[rows]
        t_lo, t_hi = _signed_sum(gl[:, None, :], gh[:, None, :], P)  # P g, (R, d)
        # P has round-off of order 1e-16 where it should vanish (along n_S): the component of g there then
        # looks like a tiny non-zero P g; only a P g beyond 1e-10 of |g| counts
        eps = 1e-10 * np.max(np.maximum(np.abs(gl), np.abs(gh)), axis=-1, keepdims=True)
        excluded = indep & (np.any((t_lo > eps) | (t_hi < -eps), axis=-1) if k < d else np.zeros(R, dtype=bool))
        # c' on the active faces
        over = np.einsum("rka,ra->rk", M, c[rows]) + self.tau0[pose[rows]][at, idx] - side * cap
        cp = c[rows] - np.einsum("rka,rk->ra", Wmu, over)
        lo_r, hi_r = lo[rows], hi[rows]
        inside = indep & np.all((cp >= lo_r) & (cp <= hi_r), axis=-1)
        if not np.any(inside):
            return excluded, f_lo, f_hi, (np.zeros(0, dtype=np.intp), np.zeros((0, d)), np.zeros(0))
        sel = np.flatnonzero(inside)
        rs, cp, M, side, cap = rows[sel], cp[sel], M[sel], side[sel], cap[sel]
        tcs, trs = tcs[sel], trs[sel]
        tau_cp = np.clip(self.torques(pose[rs], cp), -caps, caps)

        def per_table(t, cols):
            return t.point(tau_cp[..., cols])[0], t.value_error(tau_cp[..., cols])

        kk, kerr = _stiffness(self.groups, tau_cp.shape, per_table)
        # c' is itself a candidate for the incumbent: the extreme often sits on these faces, off the centres
        tau_raw = self.torques(pose[rs], cp)
        f_cp, pd_cp = self._lndet(pose[rs], kk, cp)
        feas_cp = np.all(np.abs(tau_raw) <= caps * (1.0 + 1e-12), axis=-1) & pd_cp & np.isfinite(f_cp)
        found = (rs[feas_cp], cp[feas_cp], f_cp[feas_cp])
        fcp_lo = self._lndet(pose[rs], np.maximum(kk - kerr, 0.0), cp)[0]
        fcp_hi = self._lndet(pose[rs], kk + kerr, cp)[0]
        # s_i n_i . w over the box's feasible part: [min over box of s_i tau_i - s_i tau_i(c'), cap_i - s_i tau_i(c')]
        tj_cp = np.einsum("rka,ra->rk", M, cp) + self.tau0[pose[rs]][np.arange(rs.size)[:, None], idx[sel]]
        s_lo = np.where(side > 0, tcs - trs, -(tcs + trs)) - side * tj_cp
        s_hi = np.maximum(cap - side * tj_cp, 0.0)
        s_lo = np.minimum(s_lo, s_hi)
        mu_lo, mu_hi = _signed_sum(gl[sel][:, None, :], gh[sel][:, None, :], Wmu[sel])  # (S, k)
        mu_lo, mu_hi = np.where(side > 0, mu_lo, -mu_hi), np.where(side > 0, mu_hi, -mu_lo)
        n_lo, n_hi = interval_product(mu_lo, mu_hi, s_lo, s_hi)
        wmax = np.maximum(cp - lo[rs], hi[rs] - cp)
        tang = np.sum(np.maximum(np.abs(t_lo[sel]), np.abs(t_hi[sel])) * wmax, axis=-1)
        ok = np.isfinite(fcp_lo) & np.isfinite(fcp_hi)
        with np.errstate(invalid="ignore"):
            hi_new = np.where(ok, fcp_hi + tang + n_hi.sum(axis=-1), np.inf)
            lo_new = np.where(ok, fcp_lo - tang + n_lo.sum(axis=-1), -np.inf)
        f_hi = f_hi.copy()
        f_lo = f_lo.copy()
        f_hi[rs] = np.minimum(f_hi[rs], hi_new)
        f_lo[rs] = np.maximum(f_lo[rs], lo_new)
        return excluded, f_lo, f_hi, found

    def contract(self, pose, lo, hi):
        """Shrink boxes towards their feasible part: each torque bound ``|tau_j| <= cap_j`` limits each
        coordinate given the ranges of the others (one pass, valid for every feasible point of the box).

        Returns
        -------
        lo, hi : ndarray, shape (B, d)
            ``lo > hi`` somewhere where the box holds no feasible point.
        """
        Nb = self.basis[pose]  # (B, p, d)
        c = 0.5 * (lo + hi)
        r = 0.5 * (hi - lo)
        tc = self.torques(pose, c)
        tr = np.einsum("bpa,ba->bp", self.abs_basis[pose], r)
        # the range of tau_j without coordinate a: [tc - tr + |N_ja| r_a - N_ja c_a, ... ]
        own_c = Nb * c[:, None, :]
        own_r = np.abs(Nb) * r[:, None, :]
        rest_lo = (tc - tr)[..., None] + own_r - own_c
        rest_hi = (tc + tr)[..., None] - own_r - own_c
        caps = self.caps[None, :, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            a = (-caps - rest_hi) / Nb  # N_ja u_a >= -cap - rest_hi
            b = (caps - rest_lo) / Nb  # N_ja u_a <= cap - rest_lo
        pos = Nb > 0
        neg = Nb < 0
        new_lo = np.max(np.where(pos, a, np.where(neg, b, -np.inf)), axis=1)
        new_hi = np.min(np.where(pos, b, np.where(neg, a, np.inf)), axis=1)
        return np.maximum(lo, new_lo), np.minimum(hi, new_hi)


#: Levels at which the minimum's incumbents take Newton steps (their tangent planes then certify convex boxes).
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
    d = u.shape[1]
    f_best = -best[pose]
    for _ in range(steps):
        _, g = prob.point_gradient(pose, u)
        h = 1e-6 * scale[pose]
        H = np.empty((pose.size, d, d))
        for b in range(d):
            e = np.zeros(d)
            e[b] = 1.0
            gp = prob.point_gradient(pose, u + h[:, None] * e)[1]
            gm = prob.point_gradient(pose, u - h[:, None] * e)[1]
            H[:, :, b] = (gp - gm) / (2.0 * h[:, None])
        H = 0.5 * (H + np.swapaxes(H, -1, -2))
        ok = np.all(np.isfinite(H), axis=(1, 2)) & np.all(np.isfinite(g), axis=1)
        ok[ok] &= np.all(np.linalg.eigvalsh(H[ok]) > 0, axis=1)
        if not np.any(ok):
            break
        step = np.zeros_like(u)
        step[ok] = np.linalg.solve(H[ok], g[ok][..., None])[..., 0]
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


def _cap_poses(pose, lo, hi, opt, N, cap, frozen, is_frozen, capped):
    """Stop every pose whose live boxes would exceed ``cap`` once halved (``2 count > cap``): its boxes' bounds
    stay in its certificate (``frozen``, ``is_frozen`` and ``capped`` are updated in place).  Decided per pose
    from its own boxes alone, so that a pose's result never depends on the other poses of its batch.

    Returns
    -------
    pose, lo, hi, opt : the boxes of the other poses; stop : no box is left
    """
    count = np.bincount(pose, minlength=N)
    over = 2 * count > cap
    if not np.any(over):
        return pose, lo, hi, opt, False
    halt = over[pose]
    np.maximum.at(frozen, pose[halt], opt[halt])
    is_frozen |= over
    capped |= over
    pose, lo, hi, opt = pose[~halt], lo[~halt], hi[~halt], opt[~halt]
    return pose, lo, hi, opt, pose.size == 0


def branch_and_bound(A, basis, tau0, caps, tables, *, sense: str, hessians=None, tol: float = DEFAULT_TOLERANCE,
                     levels: int | None = None, max_boxes: int = _MAX_BOXES, interior_only: bool = False,
                     incumbent=None, group_size: int = 1, compiled: bool = True,
                     known_pd=None, max_live_per_pose: int = MAX_LIVE_BOXES_PER_POSE) -> BranchAndBoundResult:
    """The certified maximum or minimum of ``ln det K_x`` over the feasible preload set at every pose.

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
        Gap in ``ln det`` at which a pose stops (default :data:`DEFAULT_TOLERANCE`).
    levels : int, optional
        Halvings per pose (default :data:`DEFAULT_LEVELS` times ``d``).
    max_boxes : int, optional
        Sets the size of the chunks of poses searched together (memory only: no result depends on it).
    max_live_per_pose : int, optional
        A pose's budget: it stops (``certified`` False, its open boxes' bounds in its gap) when its live boxes
        would exceed this once halved, or after ``levels`` halvings.  Both budgets are the pose's own, so its
        result is the same alone, in any batch and in any chunk (default :data:`MAX_LIVE_BOXES_PER_POSE`).
    known_pd : ndarray of bool, shape (N,), optional
        Poses known (from another search, e.g. the maximum's) to hold a feasible point with a positive definite
        ``K_x``.  With the geometric term the minimum of such a pose is ``-inf`` as soon as this search meets a
        feasible point whose ``K_x`` is not positive definite (``F`` is convex: between the two ``det K_x``
        falls to 0 on positive definite matrices), whether or not it met a positive definite one itself.
    compiled : bool, optional
        Bound the boxes in the compiled loop (:mod:`~vsmlab.analysis._box_kernel`) where it applies, and keep
        each level's books in one compiled pass (the default); False keeps the NumPy path everywhere, the
        reference that the tests compare it with.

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
                    seed_u=None if incumbent is None else incumbent[1])
    fixed = dict(caps=caps, tables=tables, sense=sense, tol=tol, levels=levels, interior_only=interior_only,
                 group_size=group_size, compiled=compiled)
    # Two tiers, one result: every pose is searched with the cap of the first tier, whose chunks are as large as
    # the typical pose allows (a few hundred boxes per pose at the widest level); the few poses that reach it
    # are searched again, from the start and in small chunks, with the full cap.  A pose's search equals an
    # uncapped one until its cap binds, so the result of every pose is that of a search with the full cap.
    first_cap = min(int(max_live_per_pose), _FIRST_TIER_CAP * 2 ** d)
    chunk = max(1, int(max_boxes // (64 * 2 ** d)))
    res, capped = _chunked(per_pose, fixed, first_cap, chunk)
    if first_cap < max_live_per_pose and np.any(capped):
        # whole groups (the faces of one pose share their incumbent)
        again = np.repeat(capped.reshape(-1, group_size).any(axis=1), group_size)
        idx = np.flatnonzero(again)
        sub = {k: None if v is None else v[idx] for k, v in per_pose.items()}
        chunk = max(1, int(8 * max_boxes // (2 * max_live_per_pose)))
        res2, _ = _chunked(sub, fixed, int(max_live_per_pose), chunk)
        fields = {}
        for f in ("value", "u", "bound", "gap", "feasible", "certified"):
            v = getattr(res, f).copy()
            v[idx] = getattr(res2, f)
            fields[f] = v
        res = BranchAndBoundResult(**fields, boxes=res.boxes + res2.boxes)
    return res


def _chunked(per_pose, fixed, cap, chunk):
    """:func:`_search` over parts of at most about ``chunk`` poses (whole groups), concatenated; and which poses
    reached ``cap``."""
    N = per_pose["A"].shape[0]
    group_size = fixed["group_size"]
    if N <= chunk:
        return _search(**per_pose, **fixed, cap=cap)
    # equal parts: a small last part would pay a whole search's fixed cost (some 60 levels) for few poses
    size = -(-N // -(-N // chunk))
    size = -(-size // group_size) * group_size  # a group stays in one part
    parts = [_search(**{k: None if v is None else v[i:i + size] for k, v in per_pose.items()}, **fixed, cap=cap)
             for i in range(0, N, size)]
    res = BranchAndBoundResult(*(np.concatenate([getattr(r, f) for r, _ in parts]) for f in
                                 ("value", "u", "bound", "gap", "feasible", "certified")),
                               sum(r.boxes for r, _ in parts))
    return res, np.concatenate([c for _, c in parts])


def _search(A, basis, tau0, hessians, known_pd, seed_f, seed_u, *, caps, tables, sense, tol, levels, interior_only,
            group_size, compiled, cap):
    """The search of :func:`branch_and_bound` over one batch of poses with a per-pose cap of live boxes.

    Returns
    -------
    BranchAndBoundResult
    capped : ndarray of bool, shape (N,)
        The poses that stopped at ``cap``.
    """
    N, p, d = basis.shape
    incumbent = None if seed_f is None else (seed_f, seed_u)
    prob = _Problem(A, basis, tau0, caps, tables, hessians, compiled=compiled)
    prob.interior_only = bool(interior_only)
    prob.sign = 1.0 if sense == "max" else -1.0
    prob.tol = float(tol)
    sign = 1.0 if sense == "max" else -1.0
    polish = sense == "min" and hessians is None
    if polish:
        caps_convex = np.array([t.log_convex_cap for t in tables])
        prob.log_convex = caps_convex if np.any(caps_convex > 0) else None
    levels = DEFAULT_LEVELS * d if levels is None else int(levels)
    # the initial box is centred on u = 0, the least-norm torques tau0, near which the minimum lies (exactly
    # there without a load): halving would put it on the sides of 2^d boxes, each then refined to the
    # tolerance; cutting at 0.45 leaves it inside one (4R^RR under (0, -5): 17 boxes per pose, not 47).  The
    # maximum inside F (interior_only) gains from it too, for its critical points sit there as well (4R^RR:
    # 14.1 boxes per pose, not 15.3); the faces' searches do not (18.4 at 0.5, 18.5 at 0.45)
    split_at = 0.45 if sense == "min" or interior_only else 0.5
    # the initial box: u = P (tau - tau0) with P = N^+, for tau in the torque box |tau| <= caps
    NtN = np.einsum("npa,npb->nab", basis, basis)
    P = np.linalg.solve(NtN, np.swapaxes(basis, 1, 2))  # (N, d, p)
    centre = -np.einsum("nap,np->na", P, tau0)
    half = np.einsum("nap,p->na", np.abs(P), caps) * (1.0 + 1e-12)
    pose = np.arange(N)
    lo, hi = centre - half, centre + half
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
        seeded = np.isfinite(seed_f)
        best = np.where(seeded, sign * seed_f, best)
        best_u = np.where(seeded[:, None], seed_u, best_u)
        found |= seeded
        found_pd |= seeded
    evaluated = 0
    for level in range(levels + 1):
        if pose.size == 0:
            break
        evaluated += pose.size
        if polish and level in _POLISH_LEVELS:
            best, best_u = _newton_polish(prob, best, best_u, scale, np.unique(pose))
        anchor = best_u[pose] if prob.log_convex is not None else None
        if compiled:
            prob.incumbent = _group_best(best, group_size)
        keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, lo, hi, f_c_enc, extra = prob.boxes(pose, lo, hi, anchor)
        if compiled:
            # the same bookkeeping as below, in one compiled pass (:func:`._box_kernel.update_level`)
            ex_rows, ex_u, ex_f = extra
            alive = np.empty(pose.size, dtype=bool)
            opt = np.empty(pose.size)
            contiguous = np.ascontiguousarray
            n_alive = update_level(
                contiguous(pose, dtype=np.int64), contiguous(keep), contiguous(f_lo), contiguous(f_hi),
                contiguous(c), contiguous(f_c), contiguous(feas_c), contiguous(pd_c), contiguous(no_pd),
                contiguous(f_c_enc[0]), contiguous(f_c_enc[1]), contiguous(ex_rows, dtype=np.int64),
                contiguous(ex_u, dtype=float), contiguous(ex_f, dtype=float), sign, prob.geometric, float(tol),
                int(group_size), best, best_u, found, found_pd, found_nonpd, nonpd_u, settled, frozen, is_frozen,
                alive, opt)
            if level == levels or n_alive == 0:
                pose, lo, hi, opt_left = pose[alive], lo[alive], hi[alive], opt[alive]
                break
            if 2 * n_alive > cap:  # some pose may be over its cap (none is when all boxes are within one cap)
                pose, lo, hi, opt = pose[alive], lo[alive], hi[alive], opt[alive]
                pose, lo, hi, opt_left, stop_now = _cap_poses(pose, lo, hi, opt, N, cap, frozen, is_frozen,
                                                              capped)
                if stop_now:
                    break
                alive, n_alive = np.ones(pose.size, dtype=bool), pose.size
            pose, lo, hi = split_boxes(contiguous(pose, dtype=np.int64), contiguous(lo), contiguous(hi), alive,
                                       n_alive, scale, split_at)
            if prob.log_convex is not None and level >= min(_POLISH_LEVELS):
                # the minimum's box that holds the incumbent: a convex box about it, certified at once by the
                # tangent plane there, and the slabs of the rest (4R^RR under (0, -5): 11 boxes per pose, not 17)
                pose, lo, hi = anchor_split(pose, lo, hi, contiguous(best_u), prob.basis, prob.tau0,
                                            contiguous(prob.log_convex, dtype=float))
            continue
        # candidates: feasible centres
        fc_ok = feas_c & keep
        found_any = np.zeros(N, dtype=bool)
        found_any[pose[fc_ok]] = True
        found |= found_any
        np.logical_or.at(found_pd, pose[fc_ok & pd_c], True)
        new_nonpd = fc_ok & ~pd_c & ~found_nonpd[pose]
        nonpd_u[pose[new_nonpd]] = c[new_nonpd]
        np.logical_or.at(found_nonpd, pose[fc_ok & ~pd_c], True)
        score = np.where(fc_ok & pd_c, sign * f_c, -np.inf)
        # and the feasible points on the active faces of boxes (positive definite, see Problem.boxes)
        ex_rows, ex_u, ex_f = extra
        cand_pose = np.concatenate([pose, pose[ex_rows]])
        cand_score = np.concatenate([score, sign * ex_f])
        cand_u = np.concatenate([c, ex_u])
        found[pose[ex_rows]] = True
        found_pd[pose[ex_rows]] = True
        upd = np.full(N, -np.inf)
        np.maximum.at(upd, cand_pose, cand_score)
        better = upd > best
        if np.any(better):
            # the candidate of the best new score of each improved pose
            order = np.lexsort((-cand_score, cand_pose))
            first = order[np.r_[True, cand_pose[order][1:] != cand_pose[order][:-1]]]
            win = first[better[cand_pose[first]]]
            best[cand_pose[win]] = cand_score[win]
            best_u[cand_pose[win]] = cand_u[win]
        # optimistic score of each box over its positive definite feasible points
        opt = f_hi if sign > 0 else -f_lo
        if prob.geometric and sign < 0:
            opt = np.where(no_pd, -np.inf, opt)  # no positive definite point: nothing to minimise there
        # +inf stays: a box that may hold both definite and indefinite K_x is searched on (minimum)
        alive = keep & ~np.isnan(opt) & (opt > -np.inf)
        if prob.geometric and sign < 0:
            done = found_pd & found_nonpd  # the minimum is -inf, certified
            alive &= ~done[pose]
        # a box that cannot beat the incumbent by more than tol is settled (the best of its group's problems:
        # the parts of one pose's feasible set)
        shared = _group_best(best, group_size)
        small = alive & (opt <= shared[pose] + tol)
        np.maximum.at(settled, pose[small], opt[small])
        alive &= ~small
        # a box whose bound is already within tol of its centre's own enclosure, where that enclosure (the
        # tables' error) is wider than tol, cannot be refined into a certificate: it stops here, and its bound
        # stays in the pose's gap (which then exceeds the tolerance: not certified)
        with np.errstate(invalid="ignore"):
            point_hi = f_c_enc[1] if sign > 0 else -f_c_enc[0]
            stuck = alive & (f_c_enc[1] - f_c_enc[0] > tol) & (opt <= point_hi + tol)
        if np.any(stuck):
            np.maximum.at(frozen, pose[stuck], opt[stuck])
            is_frozen[pose[stuck]] = True
            alive &= ~stuck
        if level == levels or not np.any(alive):
            pose, lo, hi, opt_left = pose[alive], lo[alive], hi[alive], opt[alive]
            break
        pose, lo, hi, opt = pose[alive], lo[alive], hi[alive], opt[alive]
        if 2 * pose.size > cap:
            pose, lo, hi, opt, stop_now = _cap_poses(pose, lo, hi, opt, N, cap, frozen, is_frozen, capped)
            if stop_now:
                opt_left = opt
                break
        # split along the widest side (relative to the initial box)
        width = (hi - lo) / scale[pose][:, None]
        axis = np.argmax(width, axis=1)
        rows = np.arange(pose.size)
        mid = lo[rows, axis] + split_at * (hi[rows, axis] - lo[rows, axis])
        lo2, hi2 = lo.copy(), hi.copy()
        hi[rows, axis] = mid
        lo2[rows, axis] = mid
        pose = np.concatenate([pose, pose])
        lo = np.concatenate([lo, lo2])
        hi = np.concatenate([hi, hi2])
    else:  # pragma: no cover - the loop always breaks
        opt_left = np.zeros(0)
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

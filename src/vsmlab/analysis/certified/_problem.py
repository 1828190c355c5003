r"""The ``ln det K_x`` problem on boxes of preload coordinates: values at points, bounds over boxes.

:class:`LndetProblem` holds one batch of poses (``A``, the preload basis and particular torques, torque caps,
joint tables, optional Hessians of the geometric term) and answers what the search driver (:mod:`._driver`)
asks of it: the value of ``ln det K_x`` at points, enclosures of it and its gradient over boxes (natural,
centred, KKT and active-face bounds; the minimum's convexity certificate).  The bounds run in the compiled
kernels (:mod:`._kernels`), which cover every problem the builders make (:func:`kernel_applies`; a
problem they do not cover raises): there is no NumPy twin of the box arithmetic here (the enclosures over
torque intervals, :meth:`LndetProblem.interval_enclosure`, serve a 1-D line's bisection, ``_faces.line_maximum``,
and the NumPy point values).  The tests keep an
independent NumPy reference (``tests/analysis/_reference_bounds.py``).

What stays in NumPy here runs on few boxes or points and reads the compiled point values: the minimum's
convexity bound (tangent planes) and its Newton steps; and the point values of the incumbents' polish
(:meth:`LndetProblem.value`).  With :attr:`LndetProblem.numpy_points` the point values and enclosures are NumPy's
(the tables' own :meth:`~._tables.EvenFunctionTable.point` and :meth:`~._tables.EvenFunctionTable.bounds`, the
same formulas: equal to the compiled ones to round-off), for a problem that runs no compiled box bound and so need
not import Numba.  ``compiled=False`` builds a problem that bounds nothing (for the references, which subclass
it).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._minors import congruence_det, matrix_entries, subset_minors
from ._results import DEFAULT_TOLERANCE  # its one definition, in a module the exact path imports without Numba
from ._intervals import det3, interval_product, per_group, table_groups

# The compiled kernels (:mod:`._kernels`: Numba, some 0.3 s to import and 0.6-0.9 s to load on a process's first
# call) are imported by the methods that run them, and the tables packed for them on first use (:attr:`packed`):
# the closed-form certificates of a measured law without a load (``_faces.cone_minimum`` on a 1-D preload space,
# ``_faces.ends_maximum``) read point values only, which :attr:`LndetProblem.numpy_points` computes in NumPy.

__all__ = ["LndetProblem", "DEFAULT_TOLERANCE", "BoxBounds", "BoxStage", "FacePoints", "no_face_points"]


class FacePoints(NamedTuple):
    """Feasible points found on the active faces of boxes (candidates for the incumbent).

    Attributes
    ----------
    rows : ndarray of int, shape (C,)
        The box each point belongs to.
    u : ndarray, shape (C, d)
        The points.
    f : ndarray, shape (C,)
        ``f`` there (positive definite points only).
    """

    rows: np.ndarray
    u: np.ndarray
    f: np.ndarray


class BoxBounds(NamedTuple):
    """What :meth:`LndetProblem.boxes` tells the search driver about each box.

    Attributes
    ----------
    keep : ndarray of bool, shape (B,)
        The box may hold a feasible extreme (not infeasible, not monotone).
    f_lo, f_hi : ndarray, shape (B,)
        Bounds of ``f`` over the positive definite feasible points of the box (``-inf`` / ``-inf`` where it
        has none; ``f_lo = -inf`` where it may hold both kinds).
    centre : ndarray, shape (B, d)
    f_c : ndarray, shape (B,)
    feasible_centre, pd_centre : ndarray of bool, shape (B,)
        The centre's value, feasibility and definiteness.
    no_pd : ndarray of bool, shape (B,)
        The box surely holds no positive definite point.
    lo, hi : ndarray, shape (B, d)
        The contracted boxes.
    f_c_enclosure : (ndarray, ndarray), each shape (B,)
        The enclosure of the centre's value.
    extra : FacePoints
        Feasible points on the boxes' active faces.
    """

    keep: np.ndarray
    f_lo: np.ndarray
    f_hi: np.ndarray
    centre: np.ndarray
    f_c: np.ndarray
    feasible_centre: np.ndarray
    pd_centre: np.ndarray
    no_pd: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    f_c_enclosure: tuple
    extra: FacePoints


class BoxStage(NamedTuple):
    """The bounds over boxes before the active-face tests (what the kernel or the tests' NumPy reference
    computes): the driver's view of them so far, and what those tests and the convexity bound read besides.

    Shapes: ``B`` boxes, ``d`` preload coordinates, ``p`` joints.

    Attributes
    ----------
    box : BoxBounds
        The boxes contracted to their feasible part (``lo``, ``hi``), the natural and centred bounds
        (``f_lo``, ``f_hi``), the centre's value, feasibility and definiteness and its enclosure, ``no_pd``;
        here ``keep`` says only that the box may hold a feasible point, and ``extra`` is empty (the face
        candidates come apart).
    g_lo, g_hi : ndarray, shape (B, d)
        An enclosure of the gradient of ``f`` over the box.
    tc, tr : ndarray, shape (B, p)
        Joint torques at the centre and their radius over the box.
    tl, th : ndarray, shape (B, p)
        The box's torque range within the caps.
    touches : ndarray of bool, shape (B, p)
        The box touches the joint's torque bound.
    n_active : ndarray of int, shape (B,)
        The bounds it touches.
    usable : ndarray of bool, shape (B,)
        The centred bounds and the gradient enclosure are finite (``K_x`` surely positive definite).
    monotone : ndarray of bool, shape (B,)
        The box surely holds no extreme (KKT test).
    """

    box: BoxBounds
    g_lo: np.ndarray
    g_hi: np.ndarray
    tc: np.ndarray
    tr: np.ndarray
    tl: np.ndarray
    th: np.ndarray
    touches: np.ndarray
    n_active: np.ndarray
    usable: np.ndarray
    monotone: np.ndarray


def no_face_points(d: int) -> FacePoints:
    """No candidates (``d`` preload coordinates)."""
    return FacePoints(np.zeros(0, dtype=np.intp), np.zeros((0, d)), np.zeros(0))


def kernel_applies(tables, m: int) -> bool:
    """Whether the compiled box bounds (:func:`._kernels.box_bounds`) cover a problem: point values that are
    interpolated, or exact for a measured law (its PCHIP, ``EvenFunctionTable.pchip``), in every table (not a
    user's callable law with exact point values); a 2x2 or 3x3 ``K``, with or without the geometric term.  Here,
    not in :mod:`._kernels`, so that asking imports no Numba."""
    return all(not t.exact_points or getattr(t, "pchip", None) is not None for t in tables) and m in (2, 3)


def _det_slopes(m2, k, pairs):
    """``d det / d k_j`` of the Cauchy-Binet sum (``_kernels._cb_slopes``), shape (B, p), from ``m2`` (B, Q) and
    ``k`` (B, p)."""
    E = np.zeros(k.shape)
    for q, S in enumerate(pairs):
        for j in S:
            term = m2[:, q]
            for i in S:
                if i != j:
                    term = term * k[:, i]
            E[:, j] += term
    return E


class LndetProblem:
    """The data of one batch of poses, and the evaluation of boxes and points."""

    def __init__(self, A, basis, tau0, caps, tables, hessians, compiled=True):
        self.A = A
        self.basis = basis
        self.abs_basis = np.abs(basis)
        self.movable = np.any(self.abs_basis > 0, axis=-1)  # (N, p)
        self.tau0 = tau0
        self.caps = caps
        self.groups = table_groups(tables)
        self.N, self.p, self.d = basis.shape
        self.m = A.shape[-1]  # 2: a point end-effector; 3: a platform (x, y, phi)
        self.entry_index = matrix_entries(self.m)  # (a, b), a <= b: K[a, b] per unit joint stiffness is w[e]
        self.w = tuple(A[..., a] * A[..., b] for a, b in self.entry_index)  # (N, p) each
        self.pairs, self.m2 = subset_minors(A)  # Cauchy-Binet: pairs (m = 2) or triples (m = 3) of joints
        self.geometric = hessians is not None
        # (p,): |tau_j| up to which ln k_j is convex, when the minimum's convexity bound is switched on
        # (log_convex), and up to which it is convex on torques of one sign (log_convex_reach, at least as far)
        self.log_convex = None
        self.log_convex_reach = None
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
        # the compiled box bounds where they apply (every table the builders make; 2x2 or 3x3 K); the tables are
        # packed for them when a compiled method first runs (packed)
        self._tables = tables
        self._compiled = bool(compiled)
        self._packed = None
        #: point values, gradients and their enclosures in NumPy instead of the compiled loop (see the module
        #: docstring): set by a caller that runs no compiled box bound on this problem
        self.numpy_points = False
        if compiled and not kernel_applies(tables, self.m):
            raise NotImplementedError(f"no compiled box bounds for these joint tables with a {self.m}x{self.m} "
                                      f"K_x (a table with exact point values needs a measured law's PCHIP)")
        if compiled:
            self.subsets = np.array(self.pairs, dtype=np.int64).reshape(-1, self.m)
            self.m2 = np.ascontiguousarray(self.m2, dtype=float)
            self.basis = np.ascontiguousarray(self.basis, dtype=float)
            self.tau0 = np.ascontiguousarray(self.tau0, dtype=float)
            self.caps = np.ascontiguousarray(self.caps, dtype=float)
            self.movable = np.ascontiguousarray(self.movable)
            if self.geometric:
                self.w_stacked = np.ascontiguousarray(np.stack(self.w, axis=-1), dtype=float)  # (N, p, E)
                self.G0 = np.ascontiguousarray(self.G0, dtype=float)
                self.Gu = np.ascontiguousarray(self.Gu, dtype=float)
            else:
                self.w_stacked, self.G0, self.Gu = np.zeros((1, 1, 3)), np.zeros((1, 3)), np.zeros((1, 1, 3))

    @property
    def packed(self):
        """The tables packed for the compiled kernels (:attr:`._kernels.PackedTables.arrays`), packed on first use;
        None for a problem built with ``compiled=False``."""
        if self._packed is None and self._compiled:
            from ._kernels import pack_tables  # here: see the note on the imports
            self._packed = pack_tables(self._tables).arrays
        return self._packed

    @property
    def packed_interpolated(self):
        """:attr:`packed` with every table's point values interpolated
        (:attr:`._kernels.PackedTables.interpolated_arrays`): for Newton steps that only look for a point; None for
        a problem built with ``compiled=False``."""
        if not self._compiled:
            return None
        from ._kernels import pack_tables  # here: see the note on the imports
        return pack_tables(self._tables).interpolated_arrays

    # -- torques --------------------------------------------------------------------------------------
    def torques(self, pose, c):
        return self.tau0[pose] + np.einsum("bpa,ba->bp", self.basis[pose], c)

    # -- points ---------------------------------------------------------------------------------------
    def value(self, pose, u):
        """``ln det K_x`` at points (clipped torques), whether they are feasible, and whether K is PD."""
        tau = self.torques(pose, u)
        feasible = np.all(np.abs(tau) <= self.caps, axis=-1)
        tau_c = np.clip(tau, -self.caps, self.caps)
        k = per_group(self.groups, tau.shape, lambda t, cols: (t.point(tau_c[..., cols])[0],))[0]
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
            det, minor2 = det3(*K)
            pd = (K[0] > 0) & (minor2 > 0) & (det > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(pd, np.log(np.where(pd, det, 1.0)), -np.inf), pd

    def _det(self, pose, k):
        """Cauchy-Binet ``det K = sum_S prod_{i in S} k_i m_S^2`` of joint stiffnesses ``k`` (B, p)."""
        return congruence_det(self.m2[pose], k, self.pairs)

    def point_enclosure(self, pose, u, zero=None):
        """Enclosures of ``f`` and of its gradient at points ``u`` (B, d) (no geometric term): the tables'
        enclosures over degenerate torque intervals; the torques where ``zero`` (B, p) is True are taken as 0,
        with the enclosures of an interval across 0 (their slope enclosures then cover both sides).  Compiled
        (:func:`~._kernels.point_values`); only the minimum's convexity bound asks, never with the geometric
        term."""
        self._points_compiled()
        points = self._numpy_points if self.numpy_points else self._compiled_points
        f, g = points(pose, u, True, zero)
        return f[:, 0], f[:, 1], g[:, 0], g[:, 1]

    def point_gradient(self, pose, u):
        """``f`` and its gradient (B, d) at points ``u`` from the tables' point values (no geometric term),
        compiled (:func:`~._kernels.point_values`); for the minimum's Newton steps."""
        self._points_compiled()
        points = self._numpy_points if self.numpy_points else self._compiled_points
        f, g = points(pose, u, False)
        return f[:, 0], g[:, 0]

    def _points_compiled(self):
        if not self._compiled or self.geometric:
            raise NotImplementedError("point values and gradients are compiled without the geometric term only "
                                      "(the minimum's Newton steps and convexity bound never run with it)")

    def _compiled_points(self, pose, u, enclose, zero=None):
        """:meth:`point_gradient` (``enclose`` False) or :meth:`point_enclosure` by the compiled loop."""
        from ._kernels import point_values  # here: see the note on the imports
        B = pose.size
        out_f = np.empty((B, 2))
        out_g = np.empty((B, 2, self.d))
        zero = np.zeros((1, 1), dtype=bool) if zero is None else np.ascontiguousarray(zero, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            point_values(pose.astype(np.int64), np.ascontiguousarray(u, dtype=float), self.basis, self.tau0,
                         self.caps, self.m2, self.subsets, self.packed, bool(enclose), zero, out_f, out_g)
        return out_f, out_g

    def _numpy_points(self, pose, u, enclose, zero=None):
        """:meth:`_compiled_points` in NumPy: the same formulas (:func:`~._kernels.point_values`), the tables'
        point values and enclosures from :meth:`~._tables.EvenFunctionTable.point` and
        :meth:`~._tables.EvenFunctionTable.bounds`, so equal to the compiled ones to round-off (a measured law's
        exact values by its spring's inverse here, by the PCHIP's Newton iteration there).

        Parameters
        ----------
        pose : ndarray of int, shape (B,)
        u : ndarray, shape (B, d)
        enclose : bool
        zero : ndarray of bool, shape (B, p), optional

        Returns
        -------
        out_f : ndarray, shape (B, 2)
            ``f`` (column 0), or its enclosure (columns 0 and 1) with ``enclose``.
        out_g : ndarray, shape (B, 2, d)
            Likewise the gradient.
        """
        B, d = pose.size, self.d
        Nb = self.basis[pose]  # (B, p, d)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.minimum(np.maximum(self.tau0[pose] + np.einsum("bpa,ba->bp", Nb, u), -self.caps), self.caps)
            m2 = self.m2[pose]
            out_f = np.full((B, 2), np.nan)
            out_g = np.full((B, 2, d), np.nan)
            if not enclose:
                k, s = per_group(self.groups, tau.shape, lambda t, cols: t.point(tau[:, cols]))
                D = congruence_det(m2, k, self.pairs)
                E = _det_slopes(m2, k, self.pairs)
                out_f[:, 0] = np.log(D)
                out_g[:, 0] = np.einsum("bp,bpa->ba", E * s, Nb) / D[:, None]
                return out_f, out_g
            t_lo = tau
            if zero is not None:
                # both sides of 0: the enclosures of an interval across 0 (the one-sided slopes of both)
                t_lo = np.where(zero, -5e-324, tau)
                tau = np.where(zero, 5e-324, tau)
        f_lo, f_hi, g_lo, g_hi = self.interval_enclosure(pose, t_lo, tau)
        out_f[:, 0], out_f[:, 1] = f_lo, f_hi
        out_g[:, 0], out_g[:, 1] = g_lo, g_hi
        return out_f, out_g

    def interval_enclosure(self, pose, t_lo, t_hi):
        """Enclosures of ``f`` and of its gradient where every joint torque lies in ``[t_lo, t_hi]`` (B, p) (no
        geometric term), in NumPy: the tables' enclosures (:meth:`~._tables.EvenFunctionTable.bounds`), the
        Cauchy-Binet sums at their ends (``det`` is non-decreasing in every joint stiffness) and
        ``d ln det / d u_a = sum_j (d det / d k_j) k_j' N_ja / det`` in intervals (``_kernels._natural_slope``).
        Degenerate intervals give :meth:`point_enclosure`'s (``numpy_points``).

        Returns
        -------
        f_lo, f_hi : ndarray, shape (B,)
        g_lo, g_hi : ndarray, shape (B, d)
        """
        Nb = self.basis[pose]
        m2 = self.m2[pose]
        with np.errstate(divide="ignore", invalid="ignore"):
            klo, khi, slo, shi = per_group(self.groups, t_lo.shape,
                                           lambda t, cols: t.bounds(t_lo[:, cols], t_hi[:, cols]))
            klo = np.maximum(klo, 0.0)
            D_lo, D_hi = congruence_det(m2, klo, self.pairs), congruence_det(m2, khi, self.pairs)
            El, Eh = _det_slopes(m2, klo, self.pairs), _det_slopes(m2, khi, self.pairs)
            dl, dh = interval_product(slo[..., None], shi[..., None], Nb, Nb)  # (B, p, d)
            ql, qh = interval_product(El[..., None], Eh[..., None], dl, dh)
            g_lo, g_hi = interval_product(np.sum(ql, axis=1), np.sum(qh, axis=1), (1.0 / D_hi)[:, None],
                                          (1.0 / D_lo)[:, None])
            return np.log(D_lo), np.log(D_hi), g_lo, g_hi

    # -- boxes ----------------------------------------------------------------------------------------
    def boxes(self, pose, lo, hi, anchor=None):
        """Bounds of ``f`` over boxes; see the module docstring.

        Returns
        -------
        BoxBounds
        """
        s, found = self._bounds(pose, lo, hi)
        box = s.box
        candidates = [found]  # feasible points on the active faces: (box index, u, f)
        monotone = s.monotone & s.usable
        f_lo = box.f_lo
        if anchor is not None and self.log_convex is not None:
            f_lo = self._convex_bound(pose, anchor, box.lo, box.hi, box.centre, s.tl, s.th, f_lo, candidates)
        extra = FacePoints(*(np.concatenate(x) for x in zip(*candidates)))
        return box._replace(keep=box.keep & ~monotone, f_lo=f_lo, extra=extra)

    def _bounds(self, pose, lo, hi):
        """The compiled stage and its face candidates (the tests' NumPy reference overrides this)."""
        if not self._compiled:
            raise NotImplementedError("LndetProblem(compiled=False) bounds no boxes: only the tests' reference "
                                      "(tests/analysis/_reference_bounds.py) does")
        return self._compiled_bounds(pose, lo, hi)

    def _compiled_bounds(self, pose, lo, hi):
        """The bounds of :meth:`boxes` before the minimum's convexity bound, by the compiled loop over boxes
        (:func:`~._kernels.box_bounds`, the KKT tests on touched faces included): the stage and the
        candidates on the touched faces."""
        from ._kernels import (B_FEASIBLE_CENTRE, B_FOUND, B_KEEP, B_MONOTONE, B_NO_PD, B_PD_CENTRE, B_USABLE,
                               F_CENTRE, F_CENTRE_HI, F_CENTRE_LO, F_FOUND, F_HI, F_LO, T_CENTRE, T_HIGH, T_LOW,
                               T_RADIUS, box_bounds)  # here: see the note on the imports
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
        rows = np.flatnonzero(out_b[B_FOUND])
        found = (rows, out_u[rows], out_f[F_FOUND, rows])
        box = BoxBounds(out_b[B_KEEP], out_f[F_LO], out_f[F_HI], out_c, out_f[F_CENTRE], out_b[B_FEASIBLE_CENTRE],
                        out_b[B_PD_CENTRE], out_b[B_NO_PD], lo, hi, (out_f[F_CENTRE_LO], out_f[F_CENTRE_HI]),
                        no_face_points(d))
        stage = BoxStage(box, out_g[0], out_g[1], out_t[T_CENTRE], out_t[T_RADIUS], out_t[T_LOW], out_t[T_HIGH],
                         out_n[:, :p].astype(bool), out_n[:, p], out_b[B_USABLE], out_b[B_MONOTONE])
        return stage, found

    def _convex_bound(self, pose, anchor, lo, hi, c, tl, th, f_lo, candidates=None):
        """Lower bounds of ``f`` on boxes where it is convex, or convex on each side of its kinks:
        ``f(u) >= f(a) + grad f(a) . (u - a)``.

        Without the geometric term ``f = ln sum_S exp(sum_{i in S} ln k_i + ln m_S^2)`` (Cauchy-Binet): a
        log-sum-exp, convex and non-decreasing in every argument, of functions ``ln k_i(tau_i(u))`` that are
        convex in ``u`` where every ``|tau_i|`` stays within the range on which ``ln k_i`` is convex
        (:attr:`EvenFunctionTable.log_convex_cap`, ``tau`` affine in ``u``), or where ``tau_i`` keeps one sign and
        ``|tau_i|`` stays within the range on which ``ln k_i`` is convex as a function of ``|tau_i|``
        (``log_convex_reach``: ``ln k_i(|tau_i|) = ln k_i(+-tau_i)``, convex of affine).  On such a box the
        tangent plane at any point ``a`` of the box bounds ``f`` from below; ``a`` is the point of the box
        nearest to the pose's incumbent (the incumbent itself when the box holds it: the bound is then the
        incumbent's value up to its gradient's residual), or the centre where there is no incumbent yet; on a
        box away from the incumbent also the end of a few Newton steps from the centre, kept in the box (near
        the box's own minimiser, where the plane is tight), whose point is also an incumbent candidate.

        A box across which some ``tau_j`` changes sign, ``ln k_j`` being convex on each side only (a concave kink
        at 0), is cut by the hyperplanes ``tau_j = 0`` into parts on each of which ``f`` is convex.  At a point
        ``a`` of the box on all of them, the plane with the enclosure of the gradients of every part (the slope
        enclosure of ``k_j`` at ``tau_j = 0`` covers both one-sided slopes) bounds ``f`` on each part, so on the
        box: SPEC section 10.  ``a`` is the point of those hyperplanes nearest to the centre.
        """
        tmax = np.maximum(np.abs(tl), np.abs(th))
        even = tmax <= self.log_convex
        within = tmax <= self.log_convex_reach
        one_sign = (tl >= 0.0) | (th <= 0.0)
        kinked = ~even & within & ~one_sign  # convex on each side of tau_j = 0 only
        convex = np.all(even | (within & one_sign) | kinked, axis=-1)
        if not np.any(convex):
            return f_lo
        f_lo = f_lo.copy()
        crossing = np.any(kinked, axis=-1)
        rows = np.flatnonzero(convex & ~crossing)
        if rows.size:
            # the point of the box nearest to the incumbent: for a box that does not hold the minimiser the
            # tangent plane there rises into the box (approximately), for one that does it is the incumbent
            a = np.clip(anchor[rows], lo[rows], hi[rows])
            a = np.where(np.isfinite(a), a, c[rows])
            bound = self._tangent_bound(pose[rows], a, lo[rows], hi[rows])
            if np.any(self.log_convex_reach > self.log_convex):
                away = np.flatnonzero(~np.all((anchor[rows] >= lo[rows]) & (anchor[rows] <= hi[rows]), axis=-1))
                if away.size:
                    sub = rows[away]
                    a2 = self._box_newton(pose[sub], c[sub], lo[sub], hi[sub])
                    bound[away] = np.fmax(bound[away], self._tangent_bound(pose[sub], a2, lo[sub], hi[sub]))
                    if candidates is not None:
                        fv, _, feasible = self.value(pose[sub], a2)
                        ok = feasible & np.isfinite(fv)
                        candidates.append((sub[ok], a2[ok], fv[ok]))
            f_lo[rows] = np.where(np.isfinite(bound), np.maximum(f_lo[rows], bound), f_lo[rows])
        rows = np.flatnonzero(convex & crossing)
        if rows.size:
            # the plane at the point of the box on all its kinks, where they meet in it
            a, on = self._on_kinks(pose[rows], c[rows], kinked[rows])
            on &= np.all((a >= lo[rows]) & (a <= hi[rows]), axis=-1)
            rows, a = rows[on], a[on]
            if rows.size:
                bound = self._tangent_bound(pose[rows], a, lo[rows], hi[rows], kinked[rows])
                f_lo[rows] = np.where(np.isfinite(bound), np.maximum(f_lo[rows], bound), f_lo[rows])
        return f_lo

    def _on_kinks(self, pose, c, kinked):
        """The points nearest to ``c`` (R, d) on the hyperplanes ``tau_j = 0`` of the joints ``kinked`` (R, p),
        and whether they exist (the hyperplanes meet, to round-off)."""
        Nb = self.basis[pose]  # (R, p, d)
        M = np.where(kinked[..., None], Nb, 0.0)
        rhs = np.where(kinked, -self.torques(pose, c), 0.0)  # N_J (a - c) = -tau_J(c)
        x = np.einsum("rdp,rp->rd", np.linalg.pinv(M), rhs)  # the least-norm solution (other rows are zero)
        a = c + x
        resid = np.abs(np.einsum("rpd,rd->rp", M, x) - rhs)
        scale = np.einsum("rpd,rd->rp", np.abs(Nb), np.abs(a)) + np.abs(self.tau0[pose]) + 1e-300
        on = np.all(~kinked | (resid <= 1e-9 * scale), axis=-1) & np.all(np.isfinite(a), axis=-1)
        return a, on

    def _tangent_bound(self, pose, a, lo, hi, zero=None):
        """``f(a) + min over the box of g . (u - a)`` for ``g`` in the gradient's enclosure at ``a`` (the torques
        of ``zero`` taken as 0), shape (R,): a lower bound of ``f`` on boxes where it is convex (see
        :meth:`_convex_bound`)."""
        fa_lo, _, ga_lo, ga_hi = self.point_enclosure(pose, a, zero)
        d_lo, d_hi = lo - a, hi - a
        lin = np.minimum(np.minimum(ga_lo * d_lo, ga_lo * d_hi), np.minimum(ga_hi * d_lo, ga_hi * d_hi))
        with np.errstate(invalid="ignore"):
            return fa_lo + lin.sum(axis=-1)

    def _box_newton(self, pose, u, lo, hi, steps: int = 3):
        """A few Newton steps for the minimum of ``f`` from ``u`` (R, d), each kept in its box ``[lo, hi]``
        (the Hessian by central differences of the point gradient, a step only where it is positive definite).
        Only the point of a tangent plane comes from here: the bounds never rely on it being a minimiser."""
        u = u.copy()
        h = 1e-6 * np.max(hi - lo, axis=1) + 1e-300
        for _ in range(steps):
            step, ok = self.newton_step(pose, u, h)
            if not np.any(ok):
                break
            u = np.clip(u - step, lo, hi)
        return u

    def gradient_hessian(self, pose, u, h):
        """``f``, its gradient and its Hessian at rows ``u`` (R, d) from the tables' point values (no geometric
        term): the Hessian is the central difference (steps ``h``, shape (R,)) of the point gradient, symmetrised.

        Returns
        -------
        f : ndarray, shape (R,)
        g : ndarray, shape (R, d)
        H : ndarray, shape (R, d, d)
        """
        f, g = self.point_gradient(pose, u)
        return f, g, self.hessian(pose, u, h)

    def hessian(self, pose, u, h):
        """The Hessian of :meth:`gradient_hessian` alone, shape (R, d, d): the central difference (steps ``h``,
        shape (R,)) of the point gradient along every coordinate, symmetrised."""
        d = u.shape[1]
        H = np.empty((pose.size, d, d))
        for b in range(d):
            e = np.zeros(d)
            e[b] = 1.0
            gp = self.point_gradient(pose, u + h[:, None] * e)[1]
            gm = self.point_gradient(pose, u - h[:, None] * e)[1]
            H[:, :, b] = (gp - gm) / (2.0 * h[:, None])
        return 0.5 * (H + np.swapaxes(H, -1, -2))

    def newton_step(self, pose, u, h):
        """The Newton step ``H^-1 grad f`` of rows ``u`` (R, d), the Hessian ``H`` the central difference (steps
        ``h``, shape (R,)) of the point gradient, symmetrised; only where ``H`` is positive definite.

        Returns
        -------
        step : ndarray, shape (R, d)
            Zero where ``ok`` is False.
        ok : ndarray of bool, shape (R,)
        """
        _, g, H = self.gradient_hessian(pose, u, h)
        ok = np.all(np.isfinite(H), axis=(1, 2)) & np.all(np.isfinite(g), axis=1)
        ok[ok] &= np.all(np.linalg.eigvalsh(H[ok]) > 0, axis=1)
        step = np.zeros_like(u)
        if np.any(ok):
            step[ok] = np.linalg.solve(H[ok], g[ok][..., None])[..., 0]
        return step, ok


#: Levels at which the minimum's incumbents take Newton steps (their tangent planes then certify convex boxes).

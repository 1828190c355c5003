r"""The NumPy box arithmetic of ``ln det K_x``: the tests' independent reference for the compiled
:func:`vsmlab.analysis.certified._kernels.box_bounds` and :func:`~vsmlab.analysis.certified._kernels.point_values`.

This is :class:`~vsmlab.analysis.certified._problem.LndetProblem`'s NumPy arithmetic as it ran in production
before the kernels covered every problem (commit 2113d6a; issue 22): the natural bounds (Cauchy-Binet), the
interval bounds of the entries of a 2x2 or 3x3 ``K`` with the geometric term, the centred bounds, the
monotonicity tests, and the values and gradient enclosures at points.  :class:`ReferenceProblem` is an
``LndetProblem`` whose box bounds and point values come from here (the KKT tests on active faces are
``LndetProblem._active_set_bounds`` for every k here, where the kernel does k = 1, 2 itself), and
:class:`ReferenceQuantity` plugs it into the search driver (``branch_and_bound(..., quantity=...)``), so that a
whole search runs on this arithmetic.  ``tests/analysis/test_kernels.py`` compares both on random boxes and
end to end.  A new pruning rule in the kernel needs nothing here unless it changes what a stage reports.
"""

from __future__ import annotations

import numpy as np

from vsmlab.analysis.certified._driver import LndetQuantity
from vsmlab.analysis.certified._intervals import interval_product, interval_square, per_group, signed_sum
from vsmlab.analysis.certified._tables import VIA_CERTIFICATE_ROUNDS
from vsmlab.analysis.certified._problem import BoxBounds, BoxStage, LndetProblem, no_face_points

__all__ = ["ReferenceProblem", "ReferenceQuantity"]


class ReferenceProblem(LndetProblem):
    """:class:`LndetProblem` with its box bounds and point values in NumPy (no kernel runs)."""

    def __init__(self, A, basis, tau0, caps, tables, hessians):
        super().__init__(A, basis, tau0, caps, tables, hessians, compiled=False)

    def contract(self, pose, lo, hi):
        """The boxes shrunk towards their feasible part, in NumPy (:func:`reference_contract`)."""
        return reference_contract(self, pose, lo, hi)

    def _bounds(self, pose, lo, hi):
        """The stage of :meth:`LndetProblem.boxes` in NumPy, the KKT tests on the touched faces included, and
        the candidates on those faces."""
        s = self._numpy_bounds(pose, lo, hi)
        box = s.box
        f_lo, f_hi, monotone = box.f_lo, box.f_hi, s.monotone.copy()
        candidates = []
        # (an interior-only search drops every box whose gradient excludes 0, which is stronger than these
        # tests, and its faces were searched apart: it keeps the same boxes faster without them)
        for k in ([] if self.interior_only else range(1, min(self.d, self.p) + 1)):
            rows = np.flatnonzero(s.usable & (s.n_active == k))
            if rows.size:
                excl, f_lo, f_hi, found = self._active_set_bounds(pose, rows, k, s.touches, s.g_lo, s.g_hi,
                                                                  box.centre, box.lo, box.hi, s.tc, s.tr, f_lo,
                                                                  f_hi)
                monotone[rows] = excl
                candidates.append(found)
        if candidates:
            found = tuple(np.concatenate(x) for x in zip(*candidates))
        else:
            found = tuple(no_face_points(self.d))
        return s._replace(box=box._replace(f_lo=f_lo, f_hi=f_hi), monotone=monotone), found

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

    def point_enclosure(self, pose, u, zero=None):
        """Enclosures of ``f`` and of its gradient at points ``u`` (B, d) (no geometric term): the tables'
        enclosures over degenerate torque intervals; the torques where ``zero`` (B, p) is True are taken as 0,
        with the enclosures of an interval across 0 (their slope enclosures then cover both sides)."""
        tau = np.clip(self.torques(pose, u), -self.caps, self.caps)
        tau_lo = tau
        if zero is not None:  # an interval across 0, as the compiled loop takes it
            tau_lo, tau = np.where(zero, -5e-324, tau), np.where(zero, 5e-324, tau)

        def per_table(t, cols):
            return t.bounds(tau_lo[..., cols], tau[..., cols])

        klo, khi, slo, shi = per_group(self.groups, tau.shape, per_table)
        basis = self.basis[pose]
        dk_lo, dk_hi = interval_product(slo[..., None], shi[..., None], basis, basis)
        return self._natural(pose, np.maximum(klo, 0.0), khi, dk_lo, dk_hi)

    def point_gradient(self, pose, u):
        """``f`` and its gradient (B, d) at points ``u`` from the tables' point values (no geometric term)."""
        tau = np.clip(self.torques(pose, u), -self.caps, self.caps)
        k, dk = per_group(self.groups, tau.shape, lambda t, cols: t.point(tau[..., cols]))
        D = self._det(pose, k)
        E = self._det_slopes(pose, k)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.einsum("bp,bpa->ba", E * dk, self.basis[pose]) / D[:, None]
            return np.log(D), g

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

    def _numpy_bounds(self, pose, lo, hi):
        """The bounds of :meth:`boxes` before the KKT tests on active faces, in NumPy.

        Returns
        -------
        BoxStage
        """
        caps = self.caps
        lo, hi = self.contract(pose, lo, hi)
        c = 0.5 * (lo + hi)
        r = 0.5 * (hi - lo)
        tc = self.torques(pose, c)
        tr = np.einsum("bpa,ba->bp", self.abs_basis[pose], r)
        keep = (~np.any((tc - tr > caps * (1 + 1e-12)) | (tc + tr < -caps * (1 + 1e-12)), axis=-1)
                & np.all(lo <= hi, axis=-1))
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

        klo, khi, slo, shi, kc, kerr = per_group(self.groups, shape, per_table)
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
        box = BoxBounds(keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, lo, hi, (f_c_lo, f_c_hi), no_face_points(self.d))
        return BoxStage(box, g_lo, g_hi, tc, tr, tl, th, touches, n_active, usable, monotone)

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
                lo_e, hi_e = signed_sum(klo, khi, w)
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
        S = interval_square(*K12)
        det_lo, det_hi = P[0] - S[1], P[1] - S[0]
        certain_pd = (K11[0] > 0) & (det_lo > 0)
        no_pd = (K11[1] <= 0) | (K22[1] <= 0) | (det_hi <= 0)
        no_pd |= ~no_pd & ~certain_pd & self._form_not_pd(pose, khi, K, c, r)
        M = self._entry_rates(pose, dk_lo, dk_hi)
        t1 = interval_product(K22[0][:, None], K22[1][:, None], *M[0])
        t2 = interval_product(K12[0][:, None], K12[1][:, None], *M[1])
        t3 = interval_product(K11[0][:, None], K11[1][:, None], *M[2])
        num_lo, num_hi = t1[0] - 2 * t2[1] + t3[0], t1[1] - 2 * t2[0] + t3[1]
        return (certain_pd, no_pd) + self._log_and_gradient(det_lo, det_hi, certain_pd, no_pd, num_lo, num_hi)

    def _form_not_pd(self, pose, khi, K, c, r):
        r"""Boxes on which ``v^T K_x v <= 0`` everywhere, for ``v`` the eigenvector of the least eigenvalue of the
        midpoint of the entry enclosures ``K`` (2x2, with the geometric term): no point of them is positive
        definite.

        .. math:: v^T K_x(u) v = \sum_j k_j (a_j \cdot v)^2 + v^T G(u) v

        is linear in the joint stiffnesses (non-negative weights) and affine in ``u``, so its largest value over
        the box, ``sum_j k_j^{hi} (a_j . v)^2 + v^T G(c) v + sum_a r_a |v^T G_a v|``, is exact up to round-off (a
        margin of 1e-10 of the terms' sizes), where the interval ``det`` loses the entries' dependence.
        """
        m0 = 0.5 * (K[0, 0][0] + K[0, 0][1])
        m1 = 0.5 * (K[0, 1][0] + K[0, 1][1])
        m2 = 0.5 * (K[1, 1][0] + K[1, 1][1])
        theta = 0.5 * np.arctan2(2.0 * m1, m0 - m2)
        v0, v1 = -np.sin(theta), np.cos(theta)
        w0, w1, w2 = (self.w[e][pose] for e in range(3))
        aj = v0[:, None] ** 2 * w0 + 2.0 * (v0 * v1)[:, None] * w1 + v1[:, None] ** 2 * w2
        q = np.sum(khi * np.maximum(aj, 0.0), axis=-1)
        size = np.sum(khi * (np.abs(w0) + 2.0 * np.abs(w1) + np.abs(w2)), axis=-1)
        G0, Gu = self.G0[pose], self.Gu[pose]  # (B, 3), (B, d, 3)
        g = v0 * v0 * G0[:, 0] + 2.0 * v0 * v1 * G0[:, 1] + v1 * v1 * G0[:, 2]
        size = size + np.abs(G0[:, 0]) + 2.0 * np.abs(G0[:, 1]) + np.abs(G0[:, 2])
        ga = v0[:, None] ** 2 * Gu[..., 0] + 2.0 * (v0 * v1)[:, None] * Gu[..., 1] + v1[:, None] ** 2 * Gu[..., 2]
        g = g + np.sum(c * ga, axis=-1)
        q = q + np.sum(r * np.abs(ga), axis=-1)
        size = size + np.sum((np.abs(c) + r) * (np.abs(Gu[..., 0]) + 2.0 * np.abs(Gu[..., 1]) + np.abs(Gu[..., 2])),
                             axis=-1)
        return q + g + 1e-10 * size <= 0.0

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
        C00 = sub(mul(K[1, 1], K[2, 2]), interval_square(*K[1, 2]))
        C01 = sub(mul(K[0, 2], K[1, 2]), mul(K[0, 1], K[2, 2]))
        C02 = sub(mul(K[0, 1], K[1, 2]), mul(K[0, 2], K[1, 1]))
        C11 = sub(mul(K[0, 0], K[2, 2]), interval_square(*K[0, 2]))
        C12 = sub(mul(K[0, 1], K[0, 2]), mul(K[0, 0], K[1, 2]))
        C22 = sub(mul(K[0, 0], K[1, 1]), interval_square(*K[0, 1]))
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
        t_lo, t_hi = signed_sum(gl[:, None, :], gh[:, None, :], P)  # P g, (R, d)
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

        kk, kerr = per_group(self.groups, tau_cp.shape, per_table)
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
        mu_lo, mu_hi = signed_sum(gl[sel][:, None, :], gh[sel][:, None, :], Wmu[sel])  # (S, k)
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


class ReferenceQuantity(LndetQuantity):
    """``ln det K_x`` searched on :class:`ReferenceProblem`'s bounds (the driver's bookkeeping unchanged)."""

    def problem(self, A, basis, tau0, caps, tables, hessians, *, sense, interior_only, tol):
        prob = super().problem(A, basis, tau0, caps, tables, hessians, sense=sense, interior_only=interior_only,
                               tol=tol)
        ref = ReferenceProblem(A, basis, tau0, caps, tables, hessians)
        for name in ("interior_only", "sign", "tol", "log_convex", "log_convex_reach"):
            setattr(ref, name, getattr(prob, name))
        return ref


def reference_via_certificate(kappa_table, t, t1, h, g, sign):
    """The NumPy version of the compiled ``_kernels.via_certificate`` (the tests' reference).

    A bound that no co-contraction passes: the least chord bound of the sum over intervals of ``t_1``,
    halving the intervals whose bound is not yet within 1e-12 (relative) of the best value ``g``.

    Near a smooth optimum a chord bound falls short by about ``|h''| w^2 / 4`` on an interval of width ``w``,
    so every halving gains a factor 4; the offending intervals are the few around the optimum.
    """
    n, S = h.shape
    row = np.repeat(np.arange(n), S - 1)
    a, b = t1[:, :-1].ravel(), t1[:, 1:].ravel()
    ha, hb = h[:, :-1].ravel(), h[:, 1:].ravel()
    shift = t[row]
    target = 1e-12 * np.abs(g)
    bound = np.full(n, np.inf) if sign > 0 else np.full(n, -np.inf)

    def chord(a, b, ha, hb, shift):
        _, _, d1lo, d1hi = kappa_table.bounds(a, b)
        _, _, d2lo, d2hi = kappa_table.bounds(a - shift, b - shift)
        delta = 0.25 * (b - a) * ((d1hi + d2hi) - (d1lo + d2lo))
        return np.minimum(ha, hb) - delta if sign > 0 else np.maximum(ha, hb) + delta

    # a cheap first pass (cells' slope ranges only) settles the intervals far from the optimum
    coarse = 0.25 * (b - a) * (kappa_table.slope_spread(a, b) + kappa_table.slope_spread(a - shift, b - shift))
    c = np.minimum(ha, hb) - coarse if sign > 0 else np.maximum(ha, hb) + coarse
    far = sign * (g[row] - c) <= target[row]
    if sign > 0:
        np.minimum.at(bound, row[far], c[far])
    else:
        np.maximum.at(bound, row[far], c[far])
    row, a, b, ha, hb, shift = row[~far], a[~far], b[~far], ha[~far], hb[~far], shift[~far]
    for _ in range(VIA_CERTIFICATE_ROUNDS):
        c = chord(a, b, ha, hb, shift)
        short = sign * (g[row] - c) > target[row]  # the bound falls short of g: halve it
        settled = ~short
        if sign > 0:
            np.minimum.at(bound, row[settled], c[settled])
        else:
            np.maximum.at(bound, row[settled], c[settled])
        if not np.any(short):
            break
        row, a, b, ha, hb, shift = row[short], a[short], b[short], ha[short], hb[short], shift[short]
        m = 0.5 * (a + b)
        hm = kappa_table.point(m)[0] + kappa_table.point(m - shift)[0]
        row = np.concatenate([row, row])
        a, b = np.concatenate([a, m]), np.concatenate([m, b])
        ha, hb = np.concatenate([ha, hm]), np.concatenate([hm, hb])
        shift = np.concatenate([shift, shift])
    else:
        c = chord(a, b, ha, hb, shift)
        if sign > 0:
            np.minimum.at(bound, row, c)
        else:
            np.maximum.at(bound, row, c)
    # the best value itself bounds the optimum on the other side
    return np.minimum(bound, g) if sign > 0 else np.maximum(bound, g)


def reference_contract(self, pose, lo, hi):
    """The NumPy version of the compiled ``_kernels.contract_box`` (the tests' reference), on ``self``, a
``LndetProblem``: shrink boxes towards their feasible part: each torque bound ``|tau_j| <= cap_j`` limits each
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

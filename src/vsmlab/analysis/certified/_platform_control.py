r"""Certified ranges of the control quantities of a platform: its 3x3 ``K_X`` (SPEC section 12).

A platform's stiffness has rows ``x, y, phi`` of different units, so its eigenvalues are those of the scaled

.. math:: K' = D K_X D, \qquad D = \mathrm{diag}(1, 1, 1 / L),

``L`` the characteristic length (the condition index's ``A' = A D``).  ``k_d = d^T K_X d`` takes the direction
``d = (cos a, sin a, 0)``: the stiffness of a translation along ``d`` at a fixed orientation (``D d = d``).
``K' = sum_s kappa_s(t_s) a'_s a'_s^T (+ sum_s t_s H'_s)`` with ``a'_s = D a_s`` and ``H'_s = D H_s D``, each
spring torque ``t_s`` affine in the control vector ``z`` (:mod:`._spring_space`).

The search is a branch and bound over boxes of ``z`` in NumPy, all poses at once.  A box's bounds:

- **natural (Loewner).**  Over the box every ``kappa_s`` lies in the tables' enclosure ``[k_s^-, k_s^+]`` on the
  box's torque interval, and the geometric term within ``G(c) -+ rho I`` (``rho = sum_i r_i ||G_i||_2``, Weyl),
  so ``K_L <= K' <= K_U`` (Loewner).  ``k_d``, ``lambda_min`` and ``lambda_max`` are Loewner-monotone and the
  anisotropy lies in ``[lambda_max(K_L) / lambda_min(K_U), lambda_max(K_U) / lambda_min(K_L)]``.
- **Taylor** (a box inside the feasible set, every law smooth on its torque intervals).  For a fixed unit
  vector ``u`` the form ``f_u(z) = u^T K'(z) u`` is a sum of functions of one torque each, so along
  ``z = c + delta``

  .. math:: f_u(z) = f_u(c) + \nabla f_u(c) \cdot \delta + \tfrac12 \sum_s \kappa_s''(\xi_s)
            (B_s \cdot \delta)^2 (u \cdot a'_s)^2,

  with ``kappa_s''`` in the tables' curvature enclosure.  ``k_d`` is ``f_d``.  By Rayleigh,
  ``lambda_min(z) <= f_{v_1}(z)`` and ``lambda_max(z) >= f_{v_3}(z)`` (``v_1``, ``v_3`` the extreme eigenvectors
  at the centre): the upper bound of ``lambda_min`` and the lower bound of ``lambda_max``.  The other sides use
  the eigenvalue's second derivative along the segment, ``lambda_1'' >= v^T K'' v - 2 ||K'||^2 / g`` and
  ``lambda_3'' <= v^T K'' v + 2 ||K'||^2 / g``, ``g`` a lower bound of the eigenvalue's gap over the box (its
  gap at the centre less twice the largest change of ``K'`` over the box, Weyl), where ``g > 0``.  The
  anisotropy's minimum is at least ``t0`` on a box where ``f_{v_3} - t0 f_{v_1} > 0`` (again a sum of functions
  of one torque each), its maximum at most ``t0`` where ``lambda_3 - t0 lambda_1 < 0``; ``t0`` is the pose's
  target (its incumbent moved by the tolerance).
- **mean value** (every law, every box): the same forms with the slopes' enclosures instead of the curvature's,
  spring by spring (:meth:`_Boxes._mean_value`).
- **clusters** (the far sides, :meth:`_Boxes.cluster_upper`): the centre's eigenvectors split into a top and a
  bottom cluster; the Schur complement of a cluster's block bounds its coupling to the rest, and
  ``lambda_max(Q_T) - t0 lambda_min(Q_B)`` is the top eigenvalue of the Kronecker sum
  ``Q_T (x) I - t0 I (x) Q_B``, linear in ``K'``.  A double eigenvalue (a symmetric pose) does not break them.
- **ties** (:func:`spring_ties`): springs of one law whose torques are (nearly) equal or opposite share their
  stiffness's change over a box, less a correction for what sets them apart.

Beyond a capacity the tables hold the capacity's stiffness: a box across the feasible set's boundary is bounded
as that extension, equal to ``K'`` on the box's feasible part (not by the Taylor forms, which need ``kappa''``).
Every bound is widened by ``1e-12`` of the box's stiffness scale for round-off.  A pose stops when its best value
and its bound are within ``tol`` relative, or when its budget of levels or live boxes is spent (not certified).
The search is per pose (its budget too), so a pose gives the same result alone or in a batch.  It is not compiled:
a platform's control range costs some milliseconds per pose (``estimate_seconds``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._spring_space import SpringSpace, grid_points, initial_box, spring_state, _interval

__all__ = ["scaled_space", "platform_values", "platform_extremes", "spring_ties", "live_budget",
           "PLATFORM_MAX_LIVE_PER_POSE"]

#: A pose's budget of live boxes for a 1-D control space: beyond it the pose stops, not certified (decided per
#: pose).  Each further dimension multiplies it by 4, up to 32,768: a 5-leg platform (m = 2), 36 poses at 10 deg,
#: certified 97% / 75% (lambda_min / anisotropy) with 4,096 and all of them with 16,384, in 2.6 s / 16.4 s against
#: 1.7 s / 14.8 s.
PLATFORM_MAX_LIVE_PER_POSE = 4096


def live_budget(m: int) -> int:
    """A pose's budget of live boxes in a control space of dimension ``m``."""
    return min(PLATFORM_MAX_LIVE_PER_POSE * 4 ** max(0, m - 1), 32_768)
#: Round-off allowance of every bound, relative to the box's stiffness scale: eigvalsh and the sums of a few
#: springs lose some 1e-15 relative; 1e-12 keeps a margin of 100 and stays six orders below the certificates.
_ROUNDOFF = 1e-12


def scaled_space(ss: SpringSpace, length: float) -> SpringSpace:
    """The spring space of ``K' = D K_X D``, ``D = diag(1, 1, 1 / length)``: ``a'_s = D a_s``, ``H'_s = D H_s D``."""
    D = np.array([1.0, 1.0, 1.0 / float(length)])
    h = None if ss.hessians is None else ss.hessians * D[:, None] * D[None, :]
    return replace(ss, A=ss.A * D, hessians=h)


def platform_values(K, quantity, d=None):
    """The quantity at exact scaled matrices ``K'`` (R, 3, 3); ``d`` (R, 3) the directions of ``kdir``: shape (R,).

    The anisotropy is ``+inf`` where ``K'`` is not positive definite."""
    if quantity == "kdir":
        return np.einsum("ri,rij,rj->r", d, K, d)
    lam = np.linalg.eigvalsh(K)
    if quantity == "lambda-min":
        return lam[:, 0]
    if quantity == "lambda-max":
        return lam[:, -1]
    lo, hi = lam[:, 0], lam[:, -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


def _spectral_norm(M):
    """``||M||_2`` of symmetric matrices (..., 3, 3)."""
    return np.max(np.abs(np.linalg.eigvalsh(M)), axis=-1)


def _law_bounds(ss: SpringSpace, tables, tlo, thi, clipped):
    """Enclosures over torque intervals (R, S) of every spring's ``kappa``, ``kappa'`` and ``kappa''``.

    Returns
    -------
    klo, khi, dlo, dhi, clo, chi : ndarray, shape (R, S)
    smooth : ndarray of bool, shape (R, S)
        ``kappa`` is twice differentiable on the interval with ``kappa''`` in ``[clo, chi]``.
    """
    out = [np.empty_like(tlo) for _ in range(6)]
    smooth = np.empty(tlo.shape, dtype=bool)
    for s, table in enumerate(tables):
        a, b = tlo[:, s], thi[:, s]
        k_lo, k_hi, d_lo, d_hi = table.bounds(a, b, clipped[:, s])
        c_lo, c_hi, ok = table.curvature_bounds(a, b)
        for arr, v in zip(out, (k_lo, k_hi, d_lo, d_hi, c_lo, c_hi)):
            arr[:, s] = v
        smooth[:, s] = ok
    return (*out, smooth)


def _sum_springs(weights, aa):
    """``sum_s weights_s aa_s`` (R, S) x (R, S, 3, 3) -> (R, 3, 3), spring by spring (elementwise in the rows)."""
    out = np.zeros(aa.shape[:1] + (3, 3))
    for s in range(aa.shape[1]):
        out = out + weights[:, s, None, None] * aa[:, s]
    return out


class _Boxes:
    """The bounds of boxes ``[lo, hi]`` (B, m) at poses ``pose`` (B,) of a scaled platform space."""

    def __init__(self, ss: SpringSpace, tables, pose, lo, hi, ties):
        self.pose = pose
        self.ties = ties[0][pose]  # (R, S)
        self.tie_sign = ties[1][pose]
        B = self.B = ss.basis[pose]  # (R, S, m)
        self.c = 0.5 * (lo + hi)
        self.r = 0.5 * (hi - lo)
        tc = ss.offset[pose] + np.einsum("rsm,rm->rs", B, self.c)
        tr = np.einsum("rsm,rm->rs", np.abs(B), self.r)
        caps = ss.caps
        self.empty = np.any((tc - tr > caps * (1 + 1e-12)) | (tc + tr < -caps * (1 + 1e-12)), axis=1)
        self.inside = np.all((tc - tr >= -caps) & (tc + tr <= caps), axis=1)
        # beyond a capacity the tables hold the stiffness at the capacity's: the bounds are those of that
        # extension, equal to K' on the feasible part of a box (the slopes' enclosures then take in 0)
        clipped = (tc - tr < -caps) | (tc + tr > caps)
        tlo, thi = np.maximum(tc - tr, -caps), np.minimum(tc + tr, caps)
        thi = np.maximum(thi, tlo)
        (self.klo, self.khi, self.dlo, self.dhi, self.clo, self.chi, smooth) = _law_bounds(ss, tables, tlo, thi,
                                                                                          clipped)
        # the Taylor bounds need kappa'' on the whole segment: not across a capacity, where the extension kinks
        self.smooth = np.all(smooth, axis=1) & self.inside
        self.tables, self.tlo, self.thi = tables, tlo, thi
        self.tr = tr
        self.tc = tc
        A = ss.A[pose]
        self.A = A
        self.aa = A[..., :, None] * A[..., None, :]  # (R, S, 3, 3)
        self.a2 = np.sum(A * A, axis=-1)  # |a_s|^2
        self.KL = _sum_springs(self.klo, self.aa)
        self.KU = _sum_springs(self.khi, self.aa)
        self.geometric = ss.hessians is not None
        if self.geometric:
            H = ss.hessians[pose]  # (R, S, 3, 3)
            self.Gc = _sum_springs(tc, H)
            self.Gu = np.einsum("rsm,rsij->rmij", B, H)  # (R, m, 3, 3)
            self.rho = np.einsum("rm,rm->r", self.r, _spectral_norm(self.Gu))
            eye = np.eye(3)
            self.KL = self.KL + self.Gc - self.rho[:, None, None] * eye
            self.KU = self.KU + self.Gc + self.rho[:, None, None] * eye
        else:
            self.Gc = np.zeros(self.KL.shape)
            self.Gu = np.zeros(self.KL.shape[:1] + (B.shape[-1], 3, 3))
            self.rho = np.zeros(len(pose))
        self.lamL, self.lamU = np.linalg.eigvalsh(self.KL), np.linalg.eigvalsh(self.KU)
        self.scale = np.max(np.abs(self.lamU), axis=1) + np.sum(self.khi * self.a2, axis=1) + self.rho
        self.eps = _ROUNDOFF * self.scale

    def take(self, rows) -> "_Boxes":
        """The same boxes' state at some of their rows (every row-indexed array sliced; the centre's state too)."""
        out = object.__new__(_Boxes)
        for name, value in self.__dict__.items():
            if name == "_st":
                st, lam, vec = value
                fields = {f: (None if getattr(st, f) is None or np.ndim(getattr(st, f)) == 0 else getattr(st, f)[rows])
                          for f in st.__dataclass_fields__}
                value = (type(st)(**fields), lam[rows], vec[rows])
            elif isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == len(self.pose):
                value = value[rows]
            setattr(out, name, value)
        return out

    def clusters(self, st, lam, vec, t0, sides):
        """The least of :meth:`cluster_upper` over the clusters worth trying at each box, shape (B,).

        ``sides`` is ``"top"`` (``lambda_max``), ``"bottom"`` (``-lambda_min``, ``t0 = 1``) or ``"both"`` (the
        anisotropy's ``lambda_max - t0 lambda_min``).  Where the largest (smallest) eigenvalue stands apart from
        the next by over 100 times the box's change of ``K'`` its own cluster is taken; else also the pair's, and
        all three where the three lie within 4 times that change (near isotropy)."""
        B = len(self.pose)
        _, Delta, _, _ = self._spread(st)
        spread = lam[:, 2] - lam[:, 0]

        def options(gap):
            opts = np.zeros((B, 3), dtype=bool)
            opts[:, 0] = gap > 2.0 * Delta
            opts[:, 1] = (gap <= 100.0 * Delta) & (spread > 2.0 * Delta)
            opts[:, 2] = spread <= 4.0 * Delta
            opts[~opts.any(axis=1), 2] = True
            return opts

        tops = options(lam[:, 2] - lam[:, 1]) if sides in ("top", "both") else None
        bottoms = options(lam[:, 1] - lam[:, 0]) if sides in ("bottom", "both") else None
        best = np.full(B, np.nan)
        combos = []
        for i in range(3):
            for j in range(3):
                if sides == "top" and j == 0:
                    combos.append((i, None, tops[:, i]))
                elif sides == "bottom" and i == 0:
                    combos.append((None, j, bottoms[:, j]))
                elif sides == "both":
                    combos.append((i, j, tops[:, i] & bottoms[:, j]))
        for i, j, want in combos:
            rows = np.flatnonzero(want)
            if rows.size == 0:
                continue
            sub = self.take(rows) if rows.size < B else self
            sst, slam, svec = sub._centre(None)
            top = _TOPS[i] if i is not None else ()
            bottom = _BOTTOMS[j] if j is not None else ()
            best[rows] = np.fmin(best[rows], sub.cluster_upper(sst, slam, svec, top, bottom, t0[rows]))
        return best

    # -- natural bounds ---------------------------------------------------------------------------
    def natural(self, quantity, d):
        """Lower and upper bounds over every box from ``K_L <= K' <= K_U``, shape (B,) each."""
        if quantity == "kdir":
            lo = np.einsum("ri,rij,rj->r", d, self.KL, d)
            hi = np.einsum("ri,rij,rj->r", d, self.KU, d)
            return lo - self.eps, hi + self.eps
        lamL, lamU = self.lamL, self.lamU
        if quantity == "lambda-min":
            return lamL[:, 0] - self.eps, lamU[:, 0] + self.eps
        if quantity == "lambda-max":
            return lamL[:, -1] - self.eps, lamU[:, -1] + self.eps
        l1L, l1U = lamL[:, 0] - self.eps, lamU[:, 0] + self.eps
        l3L, l3U = lamL[:, -1] - self.eps, lamU[:, -1] + self.eps
        with np.errstate(divide="ignore", invalid="ignore"):
            # t >= 1; where every K' of the box is indefinite (lambda_1(K_U) <= 0) the anisotropy is +inf
            lo = np.where(l1U <= 0, np.inf, np.maximum(1.0, np.where(l3L > 0, l3L / np.maximum(l1U, 1e-300), 1.0)))
            hi = np.where(l1L > 0, l3U / np.where(l1L > 0, l1L, 1.0), np.inf)
        return lo, hi

    # -- second-order bounds ----------------------------------------------------------------------
    def _centre(self, ss):
        """The state at the boxes' centres (of the extension beyond the capacities: the stiffness clipped there,
        the geometric term of the torques themselves), with ``K'``'s eigenvalues and eigenvectors."""
        if not hasattr(self, "_st"):
            st = spring_state(ss, self.pose, self.c, energy=False, derivatives=True)
            if self.geometric:
                # spring_state's geometric term holds the clipped torques; the extension's holds t itself
                K = st.K + _sum_springs(self.tc - st.torque, ss.hessians[self.pose])
                st = replace(st, K=K)
            lam, vec = np.linalg.eigh(st.K)
            self._st = (st, lam, vec)
        return self._st

    def _form(self, st, u):
        """``f_u(c)``, its gradient ``g`` (B, m), ``sum_i |g_i| r_i``, the Taylor remainder's enclosure ``[lo, hi]``,
        and what the mean-value form reads: the springs' weights ``w_s = (u . a'_s)^2`` (B, S) and the geometric
        term's rates ``u^T G_i u`` (B, m), for unit ``u``."""
        w = np.einsum("rsi,ri->rs", self.A, u) ** 2  # (u . a'_s)^2
        val = np.sum(st.kappa * w, axis=1) + np.einsum("ri,rij,rj->r", u, self.Gc, u)
        gu = np.einsum("ri,rmij,rj->rm", u, self.Gu, u)
        g = np.einsum("rs,rsm->rm", st.dkappa * w, self.B) + gu
        lin = np.sum(np.abs(g) * self.r, axis=1)
        R2 = self.tr ** 2
        rem_lo = 0.5 * np.sum(np.minimum(self.clo, 0.0) * R2 * w, axis=1)
        rem_hi = 0.5 * np.sum(np.maximum(self.chi, 0.0) * R2 * w, axis=1)
        return val, g, lin, rem_lo, rem_hi, w, gu

    def _spread(self, st):
        """``P1 >= ||dK'/dt||`` along every segment from the centre, ``Delta >= ||K'(z) - K'(c)||`` over the box,
        and the curvature sums ``sum_s min(kappa'', 0) R_s^2 |a_s|^2``, ``sum_s max(kappa'', 0) R_s^2 |a_s|^2``;
        computed once (every cluster pair reads them), kept as row arrays that :meth:`take` slices."""
        if not hasattr(self, "_P1"):
            slope = np.maximum(np.abs(self.dlo), np.abs(self.dhi))
            grho = self.rho
            self._P1 = np.sum(slope * self.tr * self.a2, axis=1) + grho
            kc = st.kappa
            self._Delta = np.sum(np.maximum(self.khi - kc, kc - self.klo) * self.a2, axis=1) + grho
            R2 = self.tr ** 2
            self._c_neg = np.sum(np.minimum(self.clo, 0.0) * R2 * self.a2, axis=1)
            self._c_pos = np.sum(np.maximum(self.chi, 0.0) * R2 * self.a2, axis=1)
        return self._P1, self._Delta, self._c_neg, self._c_pos

    def _tied(self):
        """What the ties cost: per spring the bound ``L_s (2 |t_s(c) -+ t_q(c)| + sum_i |B_si -+ B_qi| r_i)`` of how far
        its stiffness's change over the box can differ from its tie ``q``'s (``L_s`` the larger slope enclosure
        of the two; 0 for a spring tied to itself), shape (R, S)."""
        if not hasattr(self, "_tie_cost"):
            R, S = self.ties.shape
            rows = np.arange(R)[:, None]
            q = self.ties
            sg = self.tie_sign
            # the slopes over the hull of the spring's interval and its tie's (mirrored by the sign)
            qlo = np.where(sg > 0, self.tlo[rows, q], -self.thi[rows, q])
            qhi = np.where(sg > 0, self.thi[rows, q], -self.tlo[rows, q])
            L = np.zeros((R, S))
            for s, table in enumerate(self.tables):
                tied = q[:, s] != s
                if np.any(tied):
                    lo = np.minimum(self.tlo[tied, s], qlo[tied, s])
                    hi = np.maximum(self.thi[tied, s], qhi[tied, s])
                    _, _, d_lo, d_hi = table.bounds(lo, hi, np.ones(lo.shape, dtype=bool))
                    L[tied, s] = np.maximum(np.abs(d_lo), np.abs(d_hi))
            dt = np.abs(self.tc - sg * self.tc[rows, q])
            dB = np.sum(np.abs(self.B - sg[..., None] * self.B[rows, q]) * self.r[:, None, :], axis=-1)
            self._tie_cost = np.where(q == np.arange(S), 0.0, L * (2.0 * dt + dB))
        return self._tie_cost

    def _group(self, x):
        """``x`` (R, S, ...) summed onto every spring's tie (the ties' rows; the others 0)."""
        S = x.shape[1]
        shape = (-1,) + (1,) * (x.ndim - 2)
        out = np.zeros_like(x)
        for s in range(S):
            for q in range(s + 1):  # a tie is an earlier spring, or the spring itself
                hit = (self.ties[:, s] == q).reshape(shape)
                out[:, q] += np.where(hit, x[:, s], 0.0)
        return out

    def _mean_value(self, coef, gu):
        """``max over the box of sum_s coef_s (kappa_s(t_s(z)) - kappa_s(t_s(c))) + gu . delta``: the slopes'
        enclosures ``[dlo, dhi]`` (mean value theorem spring by spring; tied springs share their tie's),
        midpoints and radii, shape (B,).

        ``coef`` (B, S), ``gu`` (B, m); the lower side is the negative of the same figure (it is symmetric)."""
        mid = 0.5 * (self.dlo + self.dhi)
        rad = 0.5 * (self.dhi - self.dlo)
        cg = self._group(coef)
        g = np.einsum("rs,rsm->rm", cg * mid, self.B) + gu
        return (np.sum(np.abs(g) * self.r, axis=1) + np.sum(np.abs(cg) * rad * self.tr, axis=1)
                + np.sum(np.abs(coef) * self._tied(), axis=1))

    def _coupling(self, st, vec, cluster, rest):
        """A bound over the box of ``||V_C^T K'(z) V_R||`` (0 at the centre, whose eigenvectors ``V`` are): the
        tied springs' stiffness changes with their groups' blocks ``V_C^T (sum_s a_s a_s^T) V_R`` (0 where the
        group's sum shares the centre's eigenvectors, as at a symmetric pose), what the ties cost, and the
        geometric term's rates (Frobenius norms, which bound the spectral ones), shape (B,)."""
        VC, VR = vec[:, :, list(cluster)], vec[:, :, list(rest)]
        blocks = np.einsum("rik,rsij,rjl->rskl", VC, self._group(self.aa), VR)
        change = np.maximum(self.khi - st.kappa, st.kappa - self.klo)
        out = np.sum(change * np.sqrt(np.sum(blocks ** 2, axis=(-1, -2))), axis=1)
        out = out + np.sum(self._tied() * self.a2, axis=1)
        if self.geometric:
            gb = np.einsum("rik,rmij,rjl->rmkl", VC, self.Gu, VR)
            out = out + np.sum(self.r * np.sqrt(np.sum(gb ** 2, axis=(-1, -2))), axis=1)
        return out

    def cluster_upper(self, st, lam, vec, top, bottom, t0):
        """An upper bound over every box of ``lambda_max(K') - t0 lambda_min(K')`` from eigenvector clusters at the
        centre: ``top`` (the indices of the largest eigenvalues kept together, e.g. ``(2,)`` or ``(1, 2)``; ``()``
        for no ``lambda_max`` term) and ``bottom`` (``(0,)``, ``(0, 1)``, ...; ``()`` for no ``lambda_min`` term).

        With ``Q_T = V_T^T K' V_T`` and ``Q_B = V_B^T K' V_B``, ``lambda_max(K') <= lambda_max(Q_T) + Delta^2 / g_T``
        and ``lambda_min(K') >= lambda_min(Q_B) - Delta^2 / g_B`` (the Schur complement of the cluster's block;
        ``g_T`` the lower bound over the box of ``lambda_max(Q_T)`` less the largest eigenvalue outside, ``Delta >=
        ||K'(z) - K'(c)||``), and ``lambda_max(Q_T) - t0 lambda_min(Q_B)`` is the largest eigenvalue of the
        Kronecker sum ``S = Q_T (x) I - t0 I (x) Q_B``, linear in ``K'``: over the box it is at most
        ``lambda_max(S(c))`` plus the mean-value bound of ``S``'s change, whose terms keep the numerator's and the
        denominator's rates together (a ratio constant along the box is then proved so).  NaN where a gap is not
        positive.
        """
        R = len(self.pose)
        P1, Delta, _, _ = self._spread(st)
        corr = np.zeros(R)
        ok = np.ones(R, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            if top and len(top) < 3:
                rest = [i for i in range(3) if i not in top]
                g = lam[:, 2] - lam[:, max(rest)] - 2.0 * Delta
                ok &= g > 0
                corr = corr + self._coupling(st, vec, top, rest) ** 2 / g
            if bottom and len(bottom) < 3:
                rest = [i for i in range(3) if i not in bottom]
                g = lam[:, min(rest)] - lam[:, 0] - 2.0 * Delta
                ok &= g > 0
                corr = corr + t0 * self._coupling(st, vec, bottom, rest) ** 2 / g
        VT = vec[:, :, list(top)] if top else None
        VB = vec[:, :, list(bottom)] if bottom else None

        def kron_sum(M):
            """``S`` of symmetric matrices ``M`` (..., 3, 3) in the boxes' rows (the leading axis)."""
            parts = []
            if VT is not None:
                QT = _congruence(VT, M)
                parts.append(QT if VB is None else _kron_left(QT, len(bottom)))
            if VB is not None:
                QB = _congruence(VB, M)
                term = -_expand_t0(t0, QB) if VT is None else -_expand_t0(t0, _kron_right(QB, len(top)))
                parts.append(term)
            return parts[0] if len(parts) == 1 else parts[0] + parts[1]

        S0 = kron_sum(st.K)
        top_c = np.linalg.eigvalsh(S0)[:, -1]
        mid = 0.5 * (self.dlo + self.dhi)
        rad = 0.5 * (self.dhi - self.dlo)
        # the rate of S along every coordinate at the slopes' midpoints, and the radii's part spring by spring
        Ns = kron_sum(self.aa)  # (R, S, n, n)
        Ng = self._group(Ns)  # tied springs' together on their ties
        rate = np.einsum("rs,rsm,rsij->rmij", mid, self.B, Ng)
        if self.geometric:
            rate = rate + kron_sum(self.Gu)
        lin = np.sum(self.r * np.max(np.abs(np.linalg.eigvalsh(rate)), axis=-1), axis=1)
        wT = np.sum(np.einsum("rsi,rik->rsk", self.A, VT) ** 2, axis=-1) if VT is not None else 0.0
        wB = np.sum(np.einsum("rsi,rik->rsk", self.A, VB) ** 2, axis=-1) if VB is not None else 0.0
        norm_s = wT + np.abs(t0)[:, None] * wB  # >= ||N_s||
        norm_g = np.sqrt(np.sum(Ng ** 2, axis=(-1, -2)))  # Frobenius: >= the spectral norm, without eigvalsh
        spread = np.sum(rad * self.tr * norm_g, axis=1) + np.sum(self._tied() * norm_s, axis=1)
        return np.where(ok, top_c + lin + spread + corr, np.nan)

    def second_order(self, ss, quantity, d, sense, target):
        """The second-order bound on the searched side of ``sense`` over every box (``NaN`` where none applies):
        an upper bound for ``"max"``, a lower bound for ``"min"``.  For the anisotropy the bound is the target
        ``t0`` where the box is proved beyond it, else NaN.

        Each is the tighter of a Taylor bound with the tables' curvature enclosures (where every law is smooth on
        the box) and a mean-value bound with their slope enclosures (every law).  The eigenvalues' far sides use,
        besides, the Schur-complement bound ``lambda_1(K + E) >= lambda_1(K) + v_1^T E v_1 - ||E||^2 / g`` (and its
        mirror for ``lambda_3``), ``g = lambda_2 - lambda_1 - 2 ||E|| > 0``.
        """
        B = len(self.pose)
        out = np.full(B, np.nan)
        ok = ~self.empty
        if not np.any(ok):
            return out
        smooth = self.smooth
        st, lam, vec = self._centre(ss)
        eps = self.eps
        up = sense == "max"

        def rayleigh(u):
            """Bounds of ``f_u`` on the searched side: Taylor where smooth, mean value everywhere, the tighter."""
            val, g, lin, rlo, rhi, w, gu = self._form(st, u)
            mv = self._mean_value(w, gu)
            if up:
                return np.fmin(np.where(smooth, val + lin + rhi, np.inf), val + mv) + eps
            return np.fmax(np.where(smooth, val - lin + rlo, -np.inf), val - mv) - eps

        if quantity == "kdir":
            return np.where(ok, rayleigh(d), np.nan)
        v1, v3 = vec[:, :, 0], vec[:, :, -1]
        if quantity == "lambda-min" and up:
            return np.where(ok, rayleigh(v1), np.nan)
        if quantity == "lambda-max" and not up:
            return np.where(ok, rayleigh(v3), np.nan)
        P1, Delta, c_neg, c_pos = self._spread(st)
        gap1 = lam[:, 1] - lam[:, 0] - 2.0 * Delta
        gap3 = lam[:, 2] - lam[:, 1] - 2.0 * Delta
        with np.errstate(divide="ignore", invalid="ignore"):
            if quantity == "lambda-min":  # sense "min"
                lin = self._form(st, v1)[2]
                taylor = np.where(smooth & (gap1 > 0), lam[:, 0] - lin + 0.5 * (c_neg - 2.0 * P1 ** 2 / gap1),
                                  np.nan)
                taylor = np.fmax(taylor, -self.clusters(st, lam, vec, np.ones(B), "bottom"))
                return np.where(ok, taylor - eps, np.nan)
            if quantity == "lambda-max":  # sense "max"
                lin = self._form(st, v3)[2]
                taylor = np.where(smooth & (gap3 > 0), lam[:, 2] + lin + 0.5 * (c_pos + 2.0 * P1 ** 2 / gap3),
                                  np.nan)
                taylor = np.fmin(taylor, self.clusters(st, lam, vec, np.zeros(B), "top"))
                return np.where(ok, taylor + eps, np.nan)
            # the anisotropy: a test against the target t0 of the forms' combination h = f_3 - t0 f_1 (one
            # coefficient per spring: the gradients cancel near a critical point of the ratio)
            t0 = target
            has = ok & np.isfinite(t0) & (lam[:, 0] > 0)
            _, g1, _, _, _, w1, gu1 = self._form(st, v1)
            _, g3, _, _, _, w3, gu3 = self._form(st, v3)
            tt = t0[:, None]
            lin = np.sum(np.abs(g3 - tt * g1) * self.r, axis=1)
            coef = w3 - tt * w1
            mv = self._mean_value(coef, gu3 - tt * gu1)
            slack = eps * (1.0 + np.abs(t0))
            if not up:
                curv = np.minimum(np.minimum(coef * self.clo, coef * self.chi), 0.0)
                rem = 0.5 * np.sum(np.where(coef == 0.0, 0.0, curv) * self.tr ** 2, axis=1)
                h = np.fmax(np.where(smooth, lam[:, 2] - t0 * lam[:, 0] - lin + rem, -np.inf),
                            lam[:, 2] - t0 * lam[:, 0] - mv) - slack
                return np.where(has & (h > 0), t0, np.nan)
            h = np.where(smooth & (gap1 > 0) & (gap3 > 0),
                         lam[:, 2] - t0 * lam[:, 0] + lin
                         + 0.5 * (c_pos + 2.0 * P1 ** 2 / gap3 + t0 * (-c_neg + 2.0 * P1 ** 2 / gap1)), np.nan)
            tz = np.where(has, t0, 0.0)
            h = np.fmin(h, self.clusters(st, lam, vec, tz, "both"))
            h = h + slack
            return np.where(has & (h < 0), t0, np.nan)


def _congruence(V, M):
    """``V^T M V`` of bases ``V`` (R, 3, k) and matrices ``M`` (R, ..., 3, 3): shape (R, ..., k, k)."""
    extra = M.ndim - 3
    Vx = V.reshape(V.shape[:1] + (1,) * extra + V.shape[1:])
    return np.swapaxes(Vx, -1, -2) @ M @ Vx


def _kron_left(Q, k: int):
    """``Q (x) I_k`` of matrices (..., a, a)."""
    if k == 1:
        return Q
    return np.einsum("...ij,kl->...ikjl", Q, np.eye(k)).reshape(Q.shape[:-2] + (Q.shape[-1] * k,) * 2)


def _kron_right(Q, k: int):
    """``I_k (x) Q`` of matrices (..., b, b)."""
    if k == 1:
        return Q
    return np.einsum("ij,...kl->...ikjl", np.eye(k), Q).reshape(Q.shape[:-2] + (Q.shape[-1] * k,) * 2)


def _expand_t0(t0, M):
    """``t0 * M`` with ``t0`` (R,) over matrices (R, ..., n, n)."""
    return t0.reshape((-1,) + (1,) * (M.ndim - 1)) * M


#: The eigenvector clusters whose bounds are tried (the tightest is kept): the largest eigenvalue alone, the two
#: largest, all three; the smallest alone, the two smallest, all three.
_TOPS = ((2,), (1, 2), (0, 1, 2))
_BOTTOMS = ((0,), (0, 1), (0, 1, 2))


def spring_ties(ss: SpringSpace) -> np.ndarray:
    """For every pose and spring the first spring of the same law with (nearly) the same torque function
    ``t = c + B z`` or its negative (itself where none), and that sign: shape (N, S) each.

    Tied springs share their stiffness's variation over a box, less a correction for what sets their torques
    apart (:meth:`_Boxes._tied`): at a symmetric pose (the centre of a symmetric platform, where every spring
    holds the same torque along the preload and the anisotropy is constant) the bounds then keep the springs'
    rates together.  Any tie is valid; the tolerance only decides where one helps."""
    N, S = ss.offset.shape
    ref = np.tile(np.arange(S), (N, 1))
    sign = np.ones((N, S))
    scale = np.max(np.abs(ss.basis), axis=(1, 2)) + 1e-300
    for s in range(1, S):
        for q in range(s):
            if ss.laws[q] != ss.laws[s]:
                continue
            # every spring's stiffness is even in its torque (the tables are functions of |t|): a torque
            # function and its negative tie too
            for sg in (1.0, -1.0):
                near = ((np.abs(ss.offset[:, s] - sg * ss.offset[:, q]) <= 1e-9 * ss.caps[s])
                        & np.all(np.abs(ss.basis[:, s] - sg * ss.basis[:, q]) <= 1e-9 * scale[:, None], axis=1))
                free = (ref[:, s] == s) & (ref[:, q] == q) & near
                ref[:, s] = np.where(free, q, ref[:, s])
                sign[:, s] = np.where(free, sg, sign[:, s])
    return ref, sign


def _seeds(ss: SpringSpace):
    """Feasible points of every pose (grouped by pose): ``z = 0`` where feasible, the vertices (``m = 2``) or the
    interval's ends (``m = 1``), and a grid of 3 points per coordinate."""
    return grid_points(ss, 3, vertices=True)


def platform_extremes(ss: SpringSpace, quantity, sense, d, tol, levels: int, max_live: int | None = None):
    """The certified extreme of ``quantity`` over ``z`` at every pose of a scaled platform space ``ss``.

    Parameters
    ----------
    ss : SpringSpace
        :func:`scaled_space`'s, ``m >= 1`` control coordinates.
    quantity : {"kdir", "lambda-min", "lambda-max", "anisotropy"}
    sense : {"min", "max"}
    d : ndarray, shape (N, 3), or None
        ``kdir``'s directions.
    tol : float
        Relative gap at which a pose stops.
    levels : int
        Halvings per pose.
    max_live : int, optional
        A pose's budget of live boxes (default :func:`live_budget`).

    Returns
    -------
    best_z : ndarray, shape (N, m)
        NaN where no feasible point was found.
    bound : ndarray, shape (N,)
        Certified lower (``"min"``) or upper (``"max"``) bound of the extreme.
    feasible, certified : ndarray of bool, shape (N,)
    boxes : int
    """
    N, m = ss.n_poses, ss.m
    max_live = live_budget(m) if max_live is None else int(max_live)
    sign = 1.0 if sense == "max" else -1.0
    tables = ss.tables
    best = np.full(N, -np.inf)
    best_z = np.full((N, m), np.nan)
    found = np.zeros(N, dtype=bool)

    def offer(pose, z, values):
        nonlocal best, best_z
        score = sign * values
        score = np.where(np.isnan(score), -np.inf, score)
        found[pose] = True
        top = np.full(N, -np.inf)
        np.maximum.at(top, pose, score)
        better = top > best
        # the first row of each pose that reaches its top (rows are grouped in a fixed order per pose)
        hit = np.flatnonzero((score == top[pose]) & better[pose])
        first = np.full(N, -1)
        first[pose[hit][::-1]] = hit[::-1]
        take = first >= 0
        best = np.where(take, top, best)
        best_z[take] = z[first[take]]
        # a witness where no value scores (the anisotropy's minimum where every K' is indefinite: +inf)
        lost = np.zeros(N, dtype=bool)
        lost[pose] = True
        lost &= np.isnan(best_z[:, 0])
        if np.any(lost):
            rows = np.flatnonzero(lost[pose])
            firsts = np.full(N, -1)
            firsts[pose[rows][::-1]] = rows[::-1]
            best_z[lost] = z[firsts[lost]]

    ties = spring_ties(ss)
    gp, gz = _seeds(ss)
    if gp.size:
        K = spring_state(ss, gp, gz, energy=False, derivatives=False).K
        offer(gp, gz, platform_values(K, quantity, None if d is None else d[gp]))
    # without a load and the geometric term every torque is linear in z, and with stiffening laws K'(alpha z) >=
    # K'(z) (Loewner) for alpha >= 1: k_d and the eigenvalues are least at z = 0 and greatest on the boundary
    # (SPEC section 11's argument, which holds for any size of K'), here the interval's ends for m = 1; both are
    # seeds, evaluated exactly
    structural = (quantity != "anisotropy" and ss.hessians is None and bool(np.all(ss.offset == 0.0))
                  and all(law.is_stiffening for law in ss.laws))
    if structural and (sense == "min" or m == 1):
        return best_z, sign * best, found.copy(), np.ones(N, dtype=bool), 0
    if m == 1:
        lo, hi = _interval(ss)
        pose = np.flatnonzero(lo <= hi)
        lo, hi = lo[pose, None], hi[pose, None]
    else:
        centre, half = initial_box(ss)
        pose = np.flatnonzero(np.all(np.isfinite(centre), axis=1))
        lo, hi = centre[pose] - half[pose], centre[pose] + half[pose]
    width0 = np.ones((N, m))
    width0[pose] = np.maximum(hi - lo, 1e-300)
    settled = np.full(N, -np.inf)
    open_ = np.zeros(N, dtype=bool)
    boxes = 0
    for level in range(int(levels) + 1):
        if pose.size == 0:
            break
        bx = _Boxes(ss, tables, pose, lo, hi, ties)
        keep = ~bx.empty
        boxes += int(np.count_nonzero(keep))
        # incumbents: the feasible centres
        inside = keep & ss.feasible(pose, bx.c, 0.0)
        if np.any(inside):
            st, _, _ = bx._centre(ss)
            vals = platform_values(st.K[inside], quantity, None if d is None else d[pose[inside]])
            offer(pose[inside], bx.c[inside], vals)
        nat_lo, nat_hi = bx.natural(quantity, None if d is None else d[pose])
        ub = sign * (nat_hi if sense == "max" else nat_lo)  # an upper bound of sign * f
        b = best[pose]
        with np.errstate(invalid="ignore"):
            target_s = b + tol * np.abs(b)  # NaN where a pose has no incumbent yet
            target = np.where(np.isfinite(target_s), sign * target_s, np.nan)
        second = bx.second_order(ss, quantity, None if d is None else d[pose], sense, target)
        with np.errstate(invalid="ignore"):
            ub = np.where(np.isnan(second), ub, np.minimum(ub, sign * second))
            done = keep & (ub <= target_s)
        # a pose whose best is +inf (an indefinite K' for the anisotropy's maximum) is settled as it stands, and
        # a box that can hold nothing better than -inf (the anisotropy's minimum where every K' is indefinite:
        # +inf throughout) too
        done |= keep & (np.isposinf(b) | np.isneginf(ub))
        np.maximum.at(settled, pose[done], np.where(np.isposinf(b[done]), b[done], ub[done]))
        rest = keep & ~done
        if level == levels:
            np.maximum.at(settled, pose[rest], ub[rest])
            open_[pose[rest]] = True
            break
        # a pose over its budget stops: its open boxes' bounds stay in its gap
        count = np.bincount(pose[rest], minlength=N)
        over = count[pose] * 2 > max_live
        if np.any(rest & over):
            np.maximum.at(settled, pose[rest & over], ub[rest & over])
            open_[pose[rest & over]] = True
            rest &= ~over
        p, l, h = pose[rest], lo[rest], hi[rest]
        axis = np.argmax((h - l) / width0[p], axis=1)
        mid = 0.5 * (l[np.arange(p.size), axis] + h[np.arange(p.size), axis])
        h1, l2 = h.copy(), l.copy()
        h1[np.arange(p.size), axis] = mid
        l2[np.arange(p.size), axis] = mid
        # each parent's two halves side by side: a pose's boxes keep their order whatever the batch
        pose = np.repeat(p, 2)
        lo = np.stack([l, l2], axis=1).reshape(-1, m)
        hi = np.stack([h1, h], axis=1).reshape(-1, m)
    bound = sign * np.maximum(settled, best)
    feasible = found.copy()
    return best_z, bound, feasible, ~open_, boxes

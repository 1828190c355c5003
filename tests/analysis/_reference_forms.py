r"""The NumPy box arithmetic of the control quantities (SPEC section 11): the tests' independent reference for
the compiled loop :func:`vsmlab.analysis.certified._form_kernels.form_box_bounds`.

This is ``FormProblem``'s arithmetic as it ran in production before it was compiled (commit aa34bca), kept
here (changed since only with the compiled loop, in the same operations: the gradients' slopes over the
feasible torques, the anisotropy's gradient through ``t = |w| / mu``) so that ``tests/analysis/test_forms.py``
can compare the two on random boxes: the compiled bounds must agree with these to round-off, or be tighter with the truth still inside.  One difference is
known and allowed: this version skips the anisotropy's zonotope bound for a whole batch in which no box has
``s_lo > e`` (so a box's bound here depends on its batch); the compiled loop applies it to every box.
"""

from __future__ import annotations

import itertools

import numpy as np

from vsmlab.analysis.certified._intervals import interval_product, per_group, signed_sum
from vsmlab.analysis.certified._problem import LndetProblem
from vsmlab.analysis.certified._spring_space import SpringSpace

from ._reference_bounds import reference_contract

__all__ = ["ReferenceFormProblem", "form_coefficients", "eig_parts", "exact_tangent_bounds"]


def eig_parts(a, b, c):
    """Mean ``(a + c) / 2`` and radius ``sqrt(((a - c) / 2)^2 + b^2)`` of the eigenvalues of ``[[a, b], [b, c]]``."""
    return 0.5 * (a + c), np.hypot(0.5 * (a - c), b)
# --------------------------------------------------------------------------------------------------
# bounds over boxes
# --------------------------------------------------------------------------------------------------
def form_coefficients(v1, v2):
    """Coefficients of ``(K11, K12, K22)`` in ``v1^T K v2`` (symmetrised), shape (B, 3)."""
    return np.stack([v1[:, 0] * v2[:, 0], v1[:, 0] * v2[:, 1] + v1[:, 1] * v2[:, 0], v1[:, 1] * v2[:, 1]], axis=-1)


class ReferenceFormProblem(LndetProblem):
    """The box arithmetic of :class:`~vsmlab.analysis.certified._problem.LndetProblem` over ``z``, with forms."""

    def __init__(self, ss: SpringSpace):
        # compiled=False: LndetProblem keeps its arrays as given (this class never calls a kernel)
        super().__init__(ss.A, ss.basis, ss.offset, ss.caps, ss.tables, ss.hessians, compiled=False)
        self._fW = np.stack(self.w, axis=-1)  # (N, S, 3)
        self._fGn = None
        if self.geometric:  # spectral norms of the geometric term's rate along every coordinate
            g = self.Gu
            self._fGn = np.hypot(0.5 * (g[..., 0] - g[..., 2]), g[..., 1]) + 0.5 * np.abs(g[..., 0] + g[..., 2])

    def contract(self, pose, lo, hi):
        """The boxes shrunk towards their feasible part, in NumPy (:func:`reference_contract`)."""
        return reference_contract(self, pose, lo, hi)

    def _form_state(self, pose, lo, hi):
        """Contracted boxes, their centres, and the spring stiffness and slope enclosures over them."""
        lo, hi = self.contract(pose, lo, hi)
        c = 0.5 * (lo + hi)
        r = np.maximum(0.5 * (hi - lo), 0.0)
        caps = self.caps
        tc = self.torques(pose, c)
        tr = np.einsum("bpa,ba->bp", self.abs_basis[pose], r)
        keep = np.all(lo <= hi, axis=-1) & ~np.any((tc - tr > caps * (1 + 1e-12)) | (tc + tr < -caps * (1 + 1e-12)),
                                                    axis=-1)
        clipped = (tc - tr < -caps) | (tc + tr > caps)
        tl, th, tcc = np.maximum(tc - tr, -caps), np.minimum(tc + tr, caps), np.clip(tc, -caps, caps)

        def per_table(t, cols):
            klo, khi, slo, shi = t.bounds(tl[..., cols], th[..., cols])
            g, dg = t.point(tcc[..., cols])
            c_lo, c_hi, smooth = t.curvature_bounds(tl[..., cols], th[..., cols])
            return (klo, khi, slo, shi, g, t.value_error(tcc[..., cols]), dg, t.slope_error(tcc[..., cols]), c_lo,
                    c_hi, smooth)

        klo, khi, gslo, gshi, kc, kerr, kp, serr, c_lo, c_hi, smooth = per_group(self.groups, tc.shape, per_table)
        # the bounds' mean-value forms: 0 joins the slopes where the box reaches past a capacity (the tables'
        # rule for a clipped interval); the gradient enclosures: the slopes at the feasible torques
        slo, shi = np.where(clipped, np.minimum(gslo, 0.0), gslo), np.where(clipped, np.maximum(gshi, 0.0), gshi)
        B = self.basis[pose]
        st = dict(pose=pose, lo=lo, hi=hi, c=c, r=r, keep=keep, feas=np.all(np.abs(tc) <= caps, axis=-1),
                  klo=np.maximum(klo, 0.0), khi=khi, kc=kc, kerr=kerr, W=self._fW[pose])
        st["dk"] = interval_product(slo[..., None], shi[..., None], B, B)  # d kappa_s / d z_a, (B, S, m)
        # the second-order form (read by the anisotropy's bounds, "taylor_on"): kappa_s(t) = a_s + b_s (t - t_s) +
        # R_s on the feasible torques about t_s, the centre's torque clipped (the compiled _second_order_data)
        D = np.maximum(tcc - tl, th - tcc)
        with np.errstate(invalid="ignore"):
            ok = np.all((smooth > 0) & (D >= 0), axis=-1)
            e = kerr + serr * D
            st["taylor"] = dict(ok=ok, a=kc + kp * (tc - tcc), b=kp, B=B, r_lo=np.minimum(0.0, c_lo) * 0.5 * D * D - e,
                                r_hi=np.maximum(0.0, c_hi) * 0.5 * D * D + e,
                                # the quadratic models' pieces apart (_quadratic_isotropy_h of the compiled loop)
                                kc=kc, o=tc - tcc, c_lo=c_lo, c_hi=c_hi, e=e)
        st["gdk"] = interval_product(gslo[..., None], gshi[..., None], B, B)
        if self.geometric:
            st["Gc"] = self.G0[pose] + np.einsum("ba,bae->be", c, self.Gu[pose])
            st["Gu"] = self.Gu[pose]
            st["rho"] = np.einsum("ba,ba->b", r, self._fGn[pose])  # Weyl: |lambda change| of the geometric part
        return st

    @staticmethod
    def _form_entries(st, k):
        """Entries ``(K11, K12, K22)`` at the spring stiffnesses ``k`` and the geometric term at the centre."""
        e = np.einsum("bs,bse->be", k, st["W"])
        return e + st["Gc"] if "Gc" in st else e

    @staticmethod
    def _form(st, mu):
        """Bounds and centre value of ``f = mu . (K11, K12, K22)`` over the boxes.

        Returns
        -------
        lo, hi : ndarray, shape (B,)
        fc, err : ndarray, shape (B,)
            The centre's value from the tables and a bound of its error.
        gradient : tuple of ndarray, shape (B, m) each
            An enclosure of ``grad f`` over the box.
        """
        omega = np.einsum("bse,be->bs", st["W"], mu)  # weight of every spring stiffness
        fc = np.sum(omega * st["kc"], axis=-1)
        err = np.sum(np.abs(omega) * st["kerr"], axis=-1)
        nat_lo, nat_hi = signed_sum(st["klo"], st["khi"], omega)
        g_lo, g_hi = interval_product(st["dk"][0], st["dk"][1], omega[..., None], omega[..., None])
        g_lo, g_hi = g_lo.sum(axis=1), g_hi.sum(axis=1)
        if "Gc" in st:
            gc = np.einsum("be,be->b", st["Gc"], mu)
            gu = np.einsum("bae,be->ba", st["Gu"], mu)
            fc = fc + gc
            wiggle = np.einsum("ba,ba->b", st["r"], np.abs(gu))
            nat_lo, nat_hi = nat_lo + gc - wiggle, nat_hi + gc + wiggle
            g_lo, g_hi = g_lo + gu, g_hi + gu
        spread = np.sum(np.maximum(np.abs(g_lo), np.abs(g_hi)) * st["r"], axis=-1) + err
        lo, hi = np.maximum(nat_lo, fc - spread), np.minimum(nat_hi, fc + spread)
        if st.get("taylor_on"):
            # f = c_f + g . (z - c) + R: the exact slopes at the centre, R the springs' remainders' interval
            ty = st["taylor"]
            with np.errstate(invalid="ignore"):  # a box whose ok is False may hold infinite remainders
                const = np.sum(omega * ty["a"], axis=-1)
                r_lo, r_hi = signed_sum(ty["r_lo"], ty["r_hi"], omega)
                g = np.einsum("bs,bsa->ba", omega * ty["b"], ty["B"])
                if "Gc" in st:
                    const = const + gc
                    g = g + gu
                spread2 = np.sum(np.abs(g) * st["r"], axis=-1)
                slack = 1e-12 * (np.abs(const) + spread2 + np.abs(r_lo) + np.abs(r_hi))
                ok = ty["ok"]
                lo = np.where(ok, np.maximum(lo, const - spread2 + r_lo - slack), lo)
                hi = np.where(ok, np.minimum(hi, const + spread2 + r_hi + slack), hi)
                st["taylor_last"] = (const + 0.5 * (r_lo + r_hi), 0.5 * (r_hi - r_lo) + slack, g)
        return lo, hi, fc, err, (g_lo, g_hi)

    @staticmethod
    def _form_gradient(st, mu):
        """The enclosure of ``grad f``, ``f = mu . (K11, K12, K22)``, at the boxes' feasible points (the slopes
        ``st["gdk"]``), shapes (B, m)."""
        omega = np.einsum("bse,be->bs", st["W"], mu)
        g_lo, g_hi = interval_product(st["gdk"][0], st["gdk"][1], omega[..., None], omega[..., None])
        g_lo, g_hi = g_lo.sum(axis=1), g_hi.sum(axis=1)
        if "Gc" in st:
            gu = np.einsum("bae,be->ba", st["Gu"], mu)
            g_lo, g_hi = g_lo + gu, g_hi + gu
        return g_lo, g_hi

    def form_bounds(self, pose, lo, hi, quantity, d=None, gradient: bool = False, sense: str | None = None):
        """:meth:`vsmlab.analysis.certified._forms.FormProblem.form_bounds` in NumPy: the same arguments and
        returns (``st`` also holds the box state the NumPy formulas below read)."""
        st = self._form_state(pose, lo, hi)
        st["taylor_on"] = quantity == "anisotropy"
        if quantity == "kdir":
            mu = form_coefficients(d, d)
            f_lo, f_hi, f_c, _, _ = self._form(st, mu)
            return (st, f_lo, f_hi, f_c) + ((_widen(*self._form_gradient(st, mu)),) if gradient else ())
        Kc = self._form_entries(st, st["kc"])
        theta = 0.5 * np.arctan2(2.0 * Kc[:, 1], Kc[:, 0] - Kc[:, 2])
        v = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        w = np.stack([-v[:, 1], v[:, 0]], axis=-1)
        p_lo, p_hi, p_c, p_err, _ = self._form(st, form_coefficients(v, v))
        s_lo, s_hi, s_c, s_err, _ = self._form(st, form_coefficients(w, w))
        q_lo, q_hi = self._form(st, form_coefficients(v, w))[:2]
        ps_lo = self._form(st, form_coefficients(v, v) - form_coefficients(w, w))[0]
        q2 = np.maximum(q_lo * q_lo, q_hi * q_hi)
        split = ps_lo > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            e = np.where(split, q2 / np.where(split, ps_lo, 1.0), np.inf)
        rho = st.get("rho", 0.0)
        lmin_lo, lmax_lo = self._form_eig(self._form_entries(st, st["klo"]))
        lmin_hi, lmax_hi = self._form_eig(self._form_entries(st, st["khi"]))
        lmax = np.maximum(p_lo, lmax_lo - rho), np.minimum(lmax_hi + rho, p_hi + e)
        lmin = np.maximum(lmin_lo - rho, s_lo - e), np.minimum(s_hi, lmin_hi + rho)
        if quantity == "lambda-max":
            out = (st, lmax[0], lmax[1], p_c)
        elif quantity == "lambda-min":
            out = (st, lmin[0], lmin[1], s_c)
        else:
            out = (st,) + self._form_anisotropy(st, v, w, lmin, lmax, (p_lo, p_hi, p_c, p_err),
                                                (s_lo, s_hi, s_c, s_err), e, lower=sense != "max")
        if not gradient:
            return out
        return out + (self._eig_gradient(st, quantity, lmin, out[1], out[2], out[3]),)

    def _eig_gradient(self, st, quantity, lmin, f_lo, f_hi, f_c):
        r"""An enclosure of the gradient of ``lambda_max``, ``lambda_min`` or their ratio over boxes.

        Where ``lambda_max > lambda_min`` the eigenvalues are differentiable, with
        ``d lambda / d z_a = v^T (d K / d z_a) v`` (``v`` the unit eigenvector), and
        ``d K / d z_a = sum_s kappa_s'(t_s) B_sa a_s a_s^T (+ G_a)``.  ``v`` lies at the angle ``theta`` with
        ``2 theta = atan2(2 K_12, K_11 - K_22)``; over a box whose enclosure of ``(K_11 - K_22, 2 K_12)``
        excludes the origin ``2 theta`` lies in an interval, and

        .. math:: (a_s \cdot v)^2 = \tfrac12 |a_s|^2 (1 + \cos(2\theta - 2\varphi_s)),

        ``varphi_s`` the angle of ``a_s`` (for ``lambda_min``, ``w`` perpendicular to ``v``: the minus sign).
        Boxes whose enclosure holds the origin may hold an isotropic ``K_x``, where neither eigenvalue is
        differentiable: their gradient is left unknown.
        """
        B = st["c"].shape[0]
        x_lo, x_hi = self._form(st, np.broadcast_to([1.0, 0.0, -1.0], (B, 3)))[:2]
        y_lo, y_hi = self._form(st, np.broadcast_to([0.0, 2.0, 0.0], (B, 3)))[:2]
        ok, a_lo, a_hi = _angle_range(x_lo, x_hi, y_lo, y_hi)
        a_lo, a_hi = a_lo - 1e-12, a_hi + 1e-12  # the round-off of atan2
        W = st["W"]
        nrm = W[..., 0] + W[..., 2]  # |a_s|^2, (B, S)
        phi2 = np.arctan2(2.0 * W[..., 1], W[..., 0] - W[..., 2])
        c_lo, c_hi = _cos_range(a_lo[:, None] - phi2, a_hi[:, None] - phi2)
        dk_lo, dk_hi = st["gdk"]

        def one(upper):
            if upper:
                w_lo, w_hi = 0.5 * nrm * (1.0 + c_lo), 0.5 * nrm * (1.0 + c_hi)
            else:
                w_lo, w_hi = 0.5 * nrm * (1.0 - c_hi), 0.5 * nrm * (1.0 - c_lo)
            g_lo, g_hi = interval_product(dk_lo, dk_hi, w_lo[..., None], w_hi[..., None])
            g_lo, g_hi = g_lo.sum(axis=1), g_hi.sum(axis=1)
            if "Gu" in st:  # v^T G_a v = mean_a + R_a cos(2 theta - psi_a)
                G = st["Gu"]
                mean, half = 0.5 * (G[..., 0] + G[..., 2]), 0.5 * (G[..., 0] - G[..., 2])
                R, psi = np.hypot(half, G[..., 1]), np.arctan2(G[..., 1], half)
                r_lo, r_hi = _cos_range(a_lo[:, None] - psi, a_hi[:, None] - psi)
                if upper:
                    g_lo, g_hi = g_lo + mean + R * r_lo, g_hi + mean + R * r_hi
                else:
                    g_lo, g_hi = g_lo + mean - R * r_hi, g_hi + mean - R * r_lo
            return _widen(g_lo, g_hi)

        if quantity == "lambda-max":
            g_lo, g_hi = one(True)
        elif quantity == "lambda-min":
            g_lo, g_hi = one(False)
        else:
            # grad (l_max / l_min) = (grad l_max - r grad l_min) / l_min
            #                      = (grad l_max - R_c grad l_min - (r - R_c) grad l_min) / l_min
            # for any constant R_c (the centre's ratio): the first two terms together per spring,
            # (a.v)^2 - R_c (a.w)^2 = |a|^2 ((1 - R_c) + (1 + R_c) cos(2 theta - 2 phi)) / 2, keep their
            # dependence, and r - R_c is small over a small box
            R_c = np.where(np.isfinite(f_c), f_c, 1.0)[:, None]
            d_lo = 0.5 * nrm * ((1.0 - R_c) + (1.0 + R_c) * c_lo)
            d_hi = 0.5 * nrm * ((1.0 - R_c) + (1.0 + R_c) * c_hi)
            n_lo, n_hi = interval_product(dk_lo, dk_hi, d_lo[..., None], d_hi[..., None])
            n_lo, n_hi = n_lo.sum(axis=1), n_hi.sum(axis=1)
            if "Gu" in st:  # v^T G v - R_c w^T G w = (1 - R_c) mean + (1 + R_c) R cos(2 theta - psi)
                G = st["Gu"]
                mean, half = 0.5 * (G[..., 0] + G[..., 2]), 0.5 * (G[..., 0] - G[..., 2])
                R, psi = np.hypot(half, G[..., 1]), np.arctan2(G[..., 1], half)
                r_lo, r_hi = _cos_range(a_lo[:, None] - psi, a_hi[:, None] - psi)
                n_lo = n_lo + (1.0 - R_c) * mean + (1.0 + R_c) * R * r_lo
                n_hi = n_hi + (1.0 - R_c) * mean + (1.0 + R_c) * R * r_hi
            m_lo, m_hi = one(False)
            pos = lmin[0] > 0
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                x_lo, x_hi = interval_product(f_lo[:, None] - R_c, f_hi[:, None] - R_c, m_lo, m_hi)
                inv_lo = np.where(pos, 1.0 / np.where(pos, lmin[1], 1.0), np.inf)
                inv_hi = np.where(pos, 1.0 / np.where(pos, lmin[0], 1.0), np.inf)
                g_lo, g_hi = interval_product(*_widen(n_lo - x_hi, n_hi - x_lo), inv_lo[:, None], inv_hi[:, None])
            ok &= pos & np.isfinite(f_hi)
            if "Gu" not in st:
                # the same gradient through t = |w| / mu (no eigenvectors): the intersection where both apply
                ok_t, t_lo, t_hi = _ratio_gradient_t(st, pos)
                both = ok_t[:, None] & ok[:, None]
                x = np.where(both, np.maximum(g_lo, t_lo), t_lo)
                y = np.where(both, np.minimum(g_hi, t_hi), t_hi)
                apart = ~(x <= y)
                x, y = np.where(apart, t_lo, x), np.where(apart, t_hi, y)
                g_lo = np.where(ok_t[:, None], x, g_lo)
                g_hi = np.where(ok_t[:, None], y, g_hi)
                ok = ok | ok_t
        unknown = ~ok[:, None] | np.isnan(g_lo) | np.isnan(g_hi)
        return np.where(unknown, -np.inf, g_lo), np.where(unknown, np.inf, g_hi)

    def _isotropy_bound(self, st):
        """:func:`_zonotope_isotropy_lower` with this problem's forms."""
        return _zonotope_isotropy_lower(st, self._form)

    def _isotropy_upper(self, st):
        r"""An upper bound of the anisotropy from the quadratic models (the compiled ``_isotropy_upper``): ``w``'s
        angle sector from the enclosures of ``K_11 - K_22`` and ``2 K_12``, ``|w| - t_c mu <= h`` over it
        (:func:`quadratic_isotropy_hi`), then ``t <= t_c + h / mu_lo`` (``h >= 0``) or ``t_c + h / mu_hi``;
        ``+inf`` where it does not apply."""
        B, m = st["r"].shape
        out = np.full(B, np.inf)
        if not st.get("taylor_on") or m > 2:
            return out
        x_lo, x_hi = self._form(st, np.broadcast_to([1.0, 0.0, -1.0], (B, 3)))[:2]
        y_lo, y_hi = self._form(st, np.broadcast_to([0.0, 2.0, 0.0], (B, 3)))[:2]
        ok, a_lo, a_hi = _angle_range(x_lo, x_hi, y_lo, y_hi)
        a_lo, a_hi = a_lo - 1e-12, a_hi + 1e-12
        mu_lo, mu_hi, mu_c = self._form(st, np.broadcast_to([0.5, 0.0, 0.5], (B, 3)))[:3]
        W = st["W"]
        wc = np.stack([np.sum(st["kc"] * 0.5 * (W[..., 0] - W[..., 2]), axis=1), np.sum(st["kc"] * W[..., 1], axis=1)],
                      axis=-1)
        if "Gc" in st:
            wc = wc + np.stack([0.5 * (st["Gc"][:, 0] - st["Gc"][:, 2]), st["Gc"][:, 1]], axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            t0 = np.where(mu_c > 0, np.hypot(wc[:, 0], wc[:, 1]) / mu_c, 1.0)
        use = st["taylor"]["ok"] & ok & (a_hi - a_lo < 0.9 * np.pi) & (mu_lo > 0) & (t0 < 1.0)
        rows = np.flatnonzero(use)
        if rows.size == 0:
            return out
        h = quadratic_isotropy_hi(st, rows, t0[rows], a_lo[rows], a_hi[rows])
        with np.errstate(divide="ignore", invalid="ignore"):
            t_hi = t0[rows] + np.where(h >= 0, h / mu_lo[rows], h / mu_hi[rows])
            t_hi = t_hi + 1e-12 * np.abs(t_hi)
            out[rows] = np.where(t_hi < 1.0, (1.0 + t_hi) / (1.0 - t_hi), np.inf)
        return out

    @staticmethod
    def _form_eig(e):
        mean, rad = eig_parts(e[:, 0], e[:, 1], e[:, 2])
        return mean - rad, mean + rad

    def _form_anisotropy(self, st, v, w, lmin, lmax, p, s, e, lower: bool = True):
        """Bounds and centre value of ``lambda_max / lambda_min`` (see the module docstring)."""
        p_lo, p_hi, p_c, p_err = p
        s_lo, s_hi, s_c, s_err = s
        pos = lmin[0] > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            nat_lo = np.where(lmin[1] > 0, np.maximum(lmax[0], 0.0) / lmin[1], 1.0)
            nat_hi = np.where(pos, lmax[1] / np.where(pos, lmin[0], 1.0), np.inf)
            f_c = np.where(s_c > 0, p_c / s_c, np.inf)
        ok = s_lo > np.maximum(e, 0.0)
        if not np.any(ok):
            none_pd = ~(lmin[1] > 0)
            f_hi = nat_hi if lower else np.minimum(nat_hi, self._isotropy_upper(st))
            return np.where(none_pd, np.inf, np.maximum(nat_lo, 1.0)), np.where(none_pd, np.inf, f_hi), f_c
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = 1.0 / np.where(ok, s_hi, 1.0), 1.0 / np.where(ok, s_lo, 1.0)
            R = interval_product(p_lo, p_hi, *inv)  # p / s over the box
            Rc = interval_product(p_c - p_err, p_c + p_err, 1.0 / np.where(ok, s_c + s_err, 1.0),
                                  1.0 / np.where(ok, s_c - s_err, 1.0))
            # grad (p / s) = (grad p - R grad s) / s, with R over the box
            mu_p, mu_s = form_coefficients(v, v), form_coefficients(w, w)
            om_p = np.einsum("bse,be->bs", st["W"], mu_p)
            om_s = np.einsum("bse,be->bs", st["W"], mu_s)
            x_lo, x_hi = interval_product(R[0][:, None], R[1][:, None], om_s, om_s)
            n_lo, n_hi = interval_product((om_p - x_hi)[..., None], (om_p - x_lo)[..., None], st["dk"][0], st["dk"][1])
            n_lo, n_hi = n_lo.sum(axis=1), n_hi.sum(axis=1)
            if "Gu" in st:
                gp = np.einsum("bae,be->ba", st["Gu"], mu_p)
                gs = np.einsum("bae,be->ba", st["Gu"], mu_s)
                y_lo, y_hi = interval_product(R[0][:, None], R[1][:, None], gs, gs)
                n_lo, n_hi = n_lo + gp - y_hi, n_hi + gp - y_lo
            g_lo, g_hi = interval_product(n_lo, n_hi, inv[0][:, None], inv[1][:, None])
            spread = np.sum(np.maximum(np.abs(g_lo), np.abs(g_hi)) * st["r"], axis=-1)
            corr = e * (s_hi + p_hi) / (s_lo * (s_lo - e))
            cen_lo = Rc[0] - spread
            cen_hi = np.where(ok & np.isfinite(corr), Rc[1] + spread + corr, np.inf)
            # the ratio as a form: p / s - R_c = h / s with h = p - R_c s, a form for any constant R_c; at the
            # centre's ratio h(c) = 0 and grad h = s grad (p / s), so h's bounds (natural and centred) are tight
            # to second order near a critical point, where the quotient rule above loses the dependence between
            # p / s and s
            R_c = np.where(np.isfinite(f_c), f_c, 1.0)
            h_lo, h_hi = self._form(st, mu_p - R_c[:, None] * mu_s)[:2]
            lo2 = R_c + np.where(h_lo >= 0, h_lo / s_hi, h_lo / s_lo)
            # lambda_max / lambda_min <= (p + e) / (s - e) = R_c + (h + e (1 + R_c)) / (s - e)
            num = h_hi + e * (1.0 + R_c)
            hi2 = R_c + np.where(num >= 0, num / (s_lo - e), num / s_hi)
            cen_lo = np.where(ok, np.maximum(cen_lo, lo2), cen_lo)
            cen_hi = np.where(ok & np.isfinite(hi2), np.minimum(cen_hi, hi2), cen_hi)
        f_lo = np.where(ok, np.maximum(nat_lo, cen_lo), nat_lo)
        f_hi = np.where(ok, np.minimum(nat_hi, cen_hi), nat_hi)
        if lower:
            f_lo = np.maximum(f_lo, self._isotropy_bound(st))
        else:
            f_hi = np.minimum(f_hi, self._isotropy_upper(st))
        # a box without a positive definite K_x: its anisotropy is +inf by convention (nothing for a minimum)
        none_pd = ~(lmin[1] > 0)
        return np.where(none_pd, np.inf, np.maximum(f_lo, 1.0)), np.where(none_pd, np.inf, f_hi), f_c


def _zonotope_isotropy_lower(st, form):
    r"""A lower bound of the anisotropy over boxes from a zonotope of ``(w, mu)``, ``w = ((K11 - K22) / 2, K12)``.

    ``lambda_max / lambda_min = (1 + t) / (1 - t)`` with ``t = |w| / mu``, ``mu = (K11 + K22) / 2``.  The three forms
    over a box are ``f_i(z) = f_i(c) + g_i(xi) . (z - c)``, so ``(w, mu)`` lies in the zonotope of centre
    ``f(c)`` and generators ``gm_a r_a`` (the gradient enclosures' midpoints along every coordinate) and
    ``eps_i e_i`` (the enclosures' radii times ``r`` and the tables' error).  For a unit ``u`` in the plane,
    ``|w| - t_c mu >= u . w - t_c mu``, linear, whose minimum over the zonotope is exact; ``u`` is taken
    towards the zonotope's nearest point to 0 in the ``w`` plane among its vertices, its edges' normals and its
    centre (each is valid, the best is kept).  Unlike ``p / s`` with the centre's eigenvectors, this follows the
    rotation of the eigenvectors across the box, which near an isotropic ``K_x`` is fast.
    Then ``t - t_c = (|w| - t_c mu) / mu``.
    """
    B, m = st["r"].shape
    forms, second = [], []
    for mu in ([0.5, 0.0, -0.5], [0.0, 1.0, 0.0], [0.5, 0.0, 0.5]):
        forms.append(form(st, np.broadcast_to(mu, (B, 3))))
        second.append(st.get("taylor_last"))
    centre = np.stack([f[2] for f in forms], axis=-1)  # (B, 3)
    r = st["r"]
    gm = np.stack([0.5 * (f[4][0] + f[4][1]) for f in forms], axis=1)  # (B, 3, m)
    eps = np.stack([f[3] + np.sum(0.5 * (f[4][1] - f[4][0]) * r, axis=-1) for f in forms], axis=-1)  # (B, 3)
    if st.get("taylor_on"):
        # the second-order forms' zonotope where it is the narrower (the compiled _isotropy_lower)
        ok = st["taylor"]["ok"]
        for i, (mid, rad, g) in enumerate(second):
            use = ok & (rad < eps[:, i])
            centre[:, i] = np.where(use, mid, centre[:, i])
            gm[:, i] = np.where(use[:, None], g, gm[:, i])
            eps[:, i] = np.where(use, rad, eps[:, i])
    gens = np.concatenate([gm * r[:, None, :], eps[:, :, None] * np.eye(3)[None]], axis=2)  # (B, 3, m + 3)
    mu_lo, mu_hi = forms[2][0], forms[2][1]
    cw = centre[:, :2]
    t_c = np.hypot(cw[:, 0], cw[:, 1]) / np.where(centre[:, 2] > 0, centre[:, 2], 1.0)
    gw = gens[:, :2, :m + 2]  # (B, 2, n): mu's own error generator has no w part
    n = m + 2
    # candidate directions: the centre, the generators' normals, the vertices of the w zonotope
    cands = [cw]
    for j in range(n):
        cands.append(np.stack([-gw[:, 1, j], gw[:, 0, j]], axis=-1))
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=n)))  # (2^n, n)
    verts = cw[:, None, :] + np.einsum("vn,bin->bvi", signs, gw)  # (B, 2^n, 2)
    U = np.concatenate([np.stack(cands, axis=1), verts], axis=1)  # (B, C, 2)
    norm = np.hypot(U[..., 0], U[..., 1])
    U = U / np.where(norm > 0, norm, 1.0)[..., None]
    flip = np.einsum("bci,bi->bc", U, cw) < 0  # normals may point either way: towards the centre
    U = np.where(flip[..., None], -U, U)
    # phi(u) = u . w_c - t_c mu_c - sum_j |u . gw_j - t_c gmu_j| is concave and piecewise linear, a bound for
    # every |u| <= 1: its maximum over the disk is where two lines u . gw_j = t_c gmu_j meet inside the disk, where
    # one meets the circle, or along a piece's gradient on the circle (the vertex directions above)
    gmu = gens[:, 2, :n]  # (B, n)
    cj = t_c[:, None] * gmu
    nj = np.hypot(gw[:, 0], gw[:, 1])  # (B, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        along = np.where(nj > 0, cj / np.where(nj > 0, nj, 1.0), 2.0)  # 2: no such point
    across = np.sqrt(np.maximum(1.0 - along ** 2, 0.0))
    unit = gw / np.where(nj > 0, nj, 1.0)[:, None, :]  # (B, 2, n)
    perp = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    extra = []
    for sg in (-1.0, 1.0):
        u = along[:, None, :] * unit + sg * across[:, None, :] * perp  # (B, 2, n)
        ok = np.abs(along) <= 1.0
        extra.append(np.where(ok[:, None, :], u, 0.0).transpose(0, 2, 1))  # (B, n, 2); invalid: u = 0, valid too
    for i, k in itertools.combinations(range(n), 2):
        M = np.stack([gw[:, :, i], gw[:, :, k]], axis=1)  # (B, 2, 2): rows gw_i, gw_k
        det = np.linalg.det(M)
        good = np.abs(det) > 1e-14 * nj[:, i] * nj[:, k]
        rhs = np.stack([cj[:, i], cj[:, k]], axis=-1)
        u = np.linalg.solve(np.where(good[:, None, None], M, np.eye(2)), rhs[..., None])[..., 0]
        inside = good & (np.hypot(u[:, 0], u[:, 1]) <= 1.0)
        extra.append(np.where(inside[:, None], u, 0.0)[:, None, :])
    U = np.concatenate([U] + extra, axis=1)
    lin_c = np.einsum("bci,bi->bc", U, cw) - t_c[:, None] * centre[:, None, 2]
    lin_g = np.einsum("bci,bin->bcn", U, gw) - t_c[:, None, None] * gens[:, None, 2, :n]
    mu_err = t_c * eps[:, 2]  # mu's own error generator: |u . 0 - t_c eps_mu|
    h_lo = np.max(lin_c - np.sum(np.abs(lin_g), axis=-1), axis=1) - mu_err  # |w| - t_c mu >= h_lo on the box
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = t_c + np.where(h_lo >= 0, h_lo / mu_hi, h_lo / mu_lo)
        if st.get("taylor_on") and m <= 2:
            # the quadratic models' bound of |w| - t_c mu (the compiled _quadratic_isotropy_h), the larger kept
            use = st["taylor"]["ok"] & (mu_lo > 0) & (t_c < 1.0) & ~(t_lo >= t_c)
            if np.any(use):
                h_q = np.full(B, -np.inf)
                h_q[use] = quadratic_isotropy_h(st, np.flatnonzero(use), t_c[use])
                t_lo = np.where(use, np.maximum(t_lo, t_c + np.where(h_q >= 0, h_q / mu_hi, h_q / mu_lo)), t_lo)
        t_lo = np.maximum(t_lo - 1e-12 * np.abs(t_lo), 0.0)
        out = np.where(t_lo < 1.0, (1.0 + t_lo) / (1.0 - t_lo), np.inf)
    return np.where((mu_lo > 0) & np.isfinite(out) | (t_lo >= 1.0) & (mu_lo > 0), out, 1.0)


#: The compiled loop's angles after the centre's (``_form_kernels._QUADRATIC_STEPS``).
QUADRATIC_STEPS = 8


def _box_quadratic_min(const, g, H, r):
    """The least value of ``const + g . d + d^T H d / 2`` over boxes ``|d_a| <= r_a`` (rows; ``m`` 1 or 2) and a point
    attaining it: the corners, the edges' minima and the interior's stationary point, in the compiled order (the
    first strictly lower candidate wins)."""
    R, m = r.shape
    best = np.full(R, np.inf)
    at = np.zeros((R, m))

    def offer(v, d):
        nonlocal best
        better = v < best
        best = np.where(better, v, best)
        at[better] = d[better]

    if m == 1:
        for d0 in (-r[:, 0], r[:, 0]):
            offer(const + g[:, 0] * d0 + 0.5 * H[:, 0, 0] * d0 * d0, d0[:, None])
        with np.errstate(divide="ignore", invalid="ignore"):
            d0 = np.clip(-g[:, 0] / H[:, 0, 0], -r[:, 0], r[:, 0])
            v = np.where(H[:, 0, 0] > 0, const + g[:, 0] * d0 + 0.5 * H[:, 0, 0] * d0 * d0, np.inf)
        offer(v, d0[:, None])
        return best, at
    for k in range(4):
        d0 = -r[:, 0] if k & 1 else r[:, 0]
        d1 = -r[:, 1] if k & 2 else r[:, 1]
        v = const + g[:, 0] * d0 + g[:, 1] * d1 + 0.5 * (H[:, 0, 0] * d0 * d0 + 2.0 * H[:, 0, 1] * d0 * d1
                                                        + H[:, 1, 1] * d1 * d1)
        offer(v, np.stack([d0, d1], axis=-1))
    for a in range(2):
        o = 1 - a
        hoo = H[:, o, o]
        for k in range(2):
            da = -r[:, a] if k == 0 else r[:, a]
            lin = g[:, o] + H[:, a, o] * da
            with np.errstate(divide="ignore", invalid="ignore"):
                x = np.clip(-lin / hoo, -r[:, o], r[:, o])
                v = const + lin * x + 0.5 * hoo * x * x + g[:, a] * da + 0.5 * H[:, a, a] * da * da
            d = np.zeros((R, 2))
            d[:, a], d[:, o] = da, x
            offer(np.where(hoo > 0, v, np.inf), d)
    det = H[:, 0, 0] * H[:, 1, 1] - H[:, 0, 1] * H[:, 0, 1]
    pd = (H[:, 0, 0] > 0) & (det > 0)
    well = pd & (det > 1e-10 * H[:, 0, 0] * H[:, 1, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x0 = -(H[:, 1, 1] * g[:, 0] - H[:, 0, 1] * g[:, 1]) / det
        x1 = -(H[:, 0, 0] * g[:, 1] - H[:, 0, 1] * g[:, 0]) / det
        v = const + g[:, 0] * x0 + g[:, 1] * x1 + 0.5 * (H[:, 0, 0] * x0 * x0 + 2.0 * H[:, 0, 1] * x0 * x1
                                                        + H[:, 1, 1] * x1 * x1)
    inside = well & (np.abs(x0) <= r[:, 0]) & (np.abs(x1) <= r[:, 1])
    offer(np.where(inside, v, np.inf), np.stack([x0, x1], axis=-1))
    v = const - np.abs(g[:, 0]) * r[:, 0] - np.abs(g[:, 1]) * r[:, 1]
    offer(np.where(pd & ~well, v, np.inf), np.zeros((R, 2)))
    return best, at


def _rel_angle(y, x, centre):
    t = np.arctan2(y, x) - centre + np.pi
    return t - np.floor(t / (2 * np.pi)) * (2 * np.pi) - np.pi


def quadratic_isotropy_h(st, rows, t_c):
    r"""A lower bound of ``|w| - t_c mu`` over the boxes ``rows`` from quadratic models in ``z`` (SPEC section 11): for a
    unit ``u``, ``u . w - t_c mu = sum_s c_s kappa_s`` with ``kappa_s(t) >= kc_s + b_s (t - t_s) + kappa''(xi) (t -
    t_s)^2 / 2 - err_s``, the curvature at the end of its enclosure that the sign of ``c_s`` asks for, least over the
    box exactly; ``u`` from the centre's direction, then secant steps on the derivative (Danskin) within a bracket
    (the compiled ``_quadratic_isotropy_h``, without its early stops, which need a target)."""
    d_, scale = _model_data(st, rows, t_c)
    v, kc, kp, o, e, B, r = d_["v"], d_["kc"], d_["kp"], d_["o"], d_["e"], d_["B"], d_["r"]
    R, S, m = B.shape
    wc = np.einsum("rs,rsi->ri", kc, v[..., :2])
    if d_["geo"] is not None:
        gcw, guw = d_["geo"]
        wc = wc + gcw[:, :2]
    slack = 1e-12 * scale

    def at_angle(alpha):
        u = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
        const, g, H, cj, kq = _model_at(d_, u, t_c, upper=False)
        val, d = _box_quadratic_min(const, g, H, r)
        dt = np.einsum("rsa,ra->rs", B, d)
        t = o + dt
        ke = d_["A"] + kp * dt + 0.5 * kq * t * t - np.where(cj >= 0, e, -e)
        we = np.einsum("rs,rsi->ri", ke, v[..., :2])
        if d_["geo"] is not None:
            we = we + gcw[:, :2] + np.einsum("ra,rai->ri", d, guw[..., :2])
        return val, -u[:, 1] * we[:, 0] + u[:, 0] * we[:, 1], np.arctan2(we[:, 1], we[:, 0])

    centre = np.arctan2(wc[:, 1], wc[:, 0])
    best, slope, nxt = at_angle(centre)
    spread = np.zeros(R)
    for k in range(1 << m):
        dk = np.stack([np.where((k >> a) & 1, -r[:, a], r[:, a]) for a in range(m)], axis=-1)
        x = wc + np.einsum("rs,rsi->ri", kp * np.einsum("rsa,ra->rs", B, dk), v[..., :2])
        if d_["geo"] is not None:
            x = x + np.einsum("ra,rai->ri", dk, guw[..., :2])
        spread = np.maximum(spread, np.abs(_rel_angle(x[:, 1], x[:, 0], centre)))
    half = np.minimum(0.5 * np.pi, 1.5 * spread + 1e-3)
    up = slope > 0
    a_lo, s_lo = np.where(up, centre, centre - half), np.where(up, slope, np.nan)
    a_hi, s_hi = np.where(up, centre + half, centre), np.where(up, np.nan, slope)
    trial = centre + _rel_angle(np.sin(nxt), np.cos(nxt), centre)
    for _ in range(QUADRATIC_STEPS):
        trial = np.where((trial > a_lo) & (trial < a_hi), trial, 0.5 * (a_lo + a_hi))
        val, slope, nxt = at_angle(trial)
        best = np.maximum(best, val)
        up = slope > 0
        a_lo, s_lo = np.where(up, trial, a_lo), np.where(up, slope, s_lo)
        a_hi, s_hi = np.where(up, a_hi, trial), np.where(up, s_hi, slope)
        sec = np.isfinite(s_lo) & np.isfinite(s_hi) & (s_lo > s_hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            secant = a_lo + (a_hi - a_lo) * s_lo / (s_lo - s_hi)
        towards = np.where(up, a_lo + _rel_angle(np.sin(nxt), np.cos(nxt), a_lo),
                           a_hi + _rel_angle(np.sin(nxt), np.cos(nxt), a_hi))
        trial = np.where(sec, secant, towards)
    return best - slack


#: The compiled loop's sub-sectors of ``w``'s angle (``_form_kernels._SECTOR_WIDTH``, ``_MAX_SECTORS``).
SECTOR_WIDTH = 0.04
MAX_SECTORS = 12


def _model_data(st, rows, t):
    """The quadratic models' per-spring pieces of the boxes ``rows`` and their round-off scale at ratio ``t``."""
    ty = st["taylor"]
    W = st["W"][rows]
    v = np.stack([0.5 * (W[..., 0] - W[..., 2]), W[..., 1], 0.5 * (W[..., 0] + W[..., 2])], axis=-1)  # (R, S, 3)
    kc, kp, o, e = st["kc"][rows], ty["b"][rows], ty["o"][rows], ty["e"][rows]
    c_lo, c_hi, B, r = ty["c_lo"][rows], ty["c_hi"][rows], ty["B"][rows], st["r"][rows]
    T = np.abs(o) + np.einsum("rsa,ra->rs", np.abs(B), r)
    scale = np.sum((np.abs(v[..., 0]) + np.abs(v[..., 1]) + np.abs(t)[:, None] * np.abs(v[..., 2]))
                   * (np.abs(kc) + np.abs(kp) * T + 0.5 * np.maximum(np.abs(c_lo), np.abs(c_hi)) * T * T + e), axis=1)
    geo = None
    if "Gc" in st:
        Gc, Gu = st["Gc"][rows], st["Gu"][rows]
        gcw = np.stack([0.5 * (Gc[:, 0] - Gc[:, 2]), Gc[:, 1], 0.5 * (Gc[:, 0] + Gc[:, 2])], axis=-1)  # (R, 3)
        guw = np.stack([0.5 * (Gu[..., 0] - Gu[..., 2]), Gu[..., 1], 0.5 * (Gu[..., 0] + Gu[..., 2])], axis=-1)
        scale = scale + np.sum(np.abs(Gc), axis=1) + np.einsum("ra,rae->r", r, np.abs(Gu))
        geo = (gcw, guw)
    return dict(v=v, kc=kc, kp=kp, o=o, e=e, c_lo=c_lo, c_hi=c_hi, B=B, r=r, A=kc + kp * o, geo=geo), scale


def _model_at(d, u, t, upper):
    """``const, g, H`` of the quadratic model of ``u . w - t mu`` (rows), the lower one (``upper`` False: every ``c
    kappa''`` at its least, the errors subtracted) or the upper one, and the curvature each spring took."""
    v, o, e, B = d["v"], d["o"], d["e"], d["B"]
    cj = np.einsum("rsi,ri->rs", v[..., :2], u) - t[:, None] * v[..., 2]
    kq = np.where(cj >= 0, d["c_hi"], d["c_lo"]) if upper else np.where(cj >= 0, d["c_lo"], d["c_hi"])
    gam = cj * kq
    sgn = 1.0 if upper else -1.0
    const = np.sum(cj * d["A"] + 0.5 * gam * o * o + sgn * np.abs(cj) * e, axis=1)
    g = np.einsum("rs,rsa->ra", cj * d["kp"] + gam * o, B)
    H = np.einsum("rs,rsa,rsb->rab", gam, B, B)
    if d["geo"] is not None:
        gcw, guw = d["geo"]
        const = const + gcw[:, 0] * u[:, 0] + gcw[:, 1] * u[:, 1] - t * gcw[:, 2]
        g = g + guw[..., 0] * u[:, None, 0] + guw[..., 1] * u[:, None, 1] - t[:, None] * guw[..., 2]
    return const, g, H, cj, kq


def quadratic_isotropy_hi(st, rows, t, a_lo, a_hi):
    r"""An upper bound of ``|w| - t mu`` over the boxes ``rows`` whose ``w`` has its angle in ``[a_lo, a_hi]``: the
    sector cut into ``n`` equal ones, on each ``|w| <= u_j . w`` with ``u_j`` its middle direction over the cosine
    of its half-width, and the upper quadratic model of ``u_j . w - t mu`` largest over the box exactly (the
    compiled ``_quadratic_isotropy_hi``, without its early stop)."""
    d, scale = _model_data(st, rows, t)
    R = rows.size
    width = a_hi - a_lo
    n = np.clip(np.ceil(width / SECTOR_WIDTH).astype(int), 1, MAX_SECTORS)
    step = width / n
    stretch = 1.0 / np.cos(0.5 * step)
    top = np.full(R, -np.inf)
    for k in range(MAX_SECTORS):
        alpha = a_lo + (k + 0.5) * step
        u = np.stack([np.cos(alpha) * stretch, np.sin(alpha) * stretch], axis=-1)
        const, g, H, _, _ = _model_at(d, u, t, upper=True)
        val = -_box_quadratic_min(-const, -g, -H, d["r"])[0]
        top = np.where(k < n, np.maximum(top, val), top)
    return top + 1e-12 * scale * stretch


def _weighted(lo, hi, w):
    """``[lo, hi] * w`` for fixed weights ``w`` of either sign."""
    return np.where(w >= 0, lo * w, hi * w), np.where(w >= 0, hi * w, lo * w)


def _ratio_gradient_t(st, pos):
    r"""The anisotropy's gradient through ``t = |w| / mu`` (``_form_kernels._ratio_gradient_t`` in NumPy, the same
    operations in the same order): ``d (lambda_max / lambda_min) / d z_a = 2 G_a / ((1 - t)^2 t mu^3)`` with
    ``G_a = sum_j (d k_j / d z_a) Q_j``, ``Q_j = mu (w . wh_j) - |w|^2 mh_j`` enclosed by its centred form in ``z``.

    Returns ``ok`` (B,) (``pos``: ``lambda_min > 0`` on the box) and the enclosure (B, m) each: where ``t``
    may reach 0 or 1 on the box, only the sign of ``G_a`` (one infinite end, or both).
    """
    W, klo, khi, kc, kerr, r = st["W"], st["klo"], st["khi"], st["kc"], st["kerr"], st["r"]
    dkl, dkh = st["dk"]
    gdkl, gdkh = st["gdk"]
    Bn, S = kc.shape
    m = r.shape[1]
    mh = 0.5 * (W[..., 0] + W[..., 2])
    x0 = 0.5 * (W[..., 0] - W[..., 2])
    x1 = W[..., 1]
    mul = muh = muc = wc0 = wc1 = w0l = w0h = w1l = w1h = np.zeros(Bn)
    for i in range(S):
        mul = mul + klo[:, i] * mh[:, i]
        muh = muh + khi[:, i] * mh[:, i]
        muc = muc + kc[:, i] * mh[:, i]
        wc0 = wc0 + kc[:, i] * x0[:, i]
        wc1 = wc1 + kc[:, i] * x1[:, i]
        lo_, hi_ = _weighted(klo[:, i], khi[:, i], x0[:, i])
        w0l, w0h = w0l + lo_, w0h + hi_
        lo_, hi_ = _weighted(klo[:, i], khi[:, i], x1[:, i])
        w1l, w1h = w1l + lo_, w1h + hi_
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dmin = np.hypot(np.minimum(np.maximum(0.0, w0l), w0h), np.minimum(np.maximum(0.0, w1l), w1h))
        dmax = np.hypot(np.maximum(np.abs(w0l), np.abs(w0h)), np.maximum(np.abs(w1l), np.abs(w1h)))
        t_lo = dmin / muh
        t_hi = dmax / mul
        ok = (mul > 0) & pos & (t_lo < 1)
        wwl, wwh = np.zeros((Bn, S)), np.zeros((Bn, S))
        for j in range(S):
            for i in range(S):
                gij = x0[:, i] * x0[:, j] + x1[:, i] * x1[:, j]
                x, y = _weighted(klo[:, i], khi[:, i], gij)
                wwl[:, j] += x
                wwh[:, j] += y
        Gl, Gh = np.zeros((Bn, m)), np.zeros((Bn, m))
        for j in range(S):
            Qc = muc * (wc0 * x0[:, j] + wc1 * x1[:, j]) - (wc0 * wc0 + wc1 * wc1) * mh[:, j]
            err = np.zeros(Bn)
            Sl, Sh = np.zeros((Bn, m)), np.zeros((Bn, m))
            for i in range(S):
                gij = x0[:, i] * x0[:, j] + x1[:, i] * x1[:, j]
                x, y = _weighted(mul, muh, gij)
                Dl = mh[:, i] * wwl[:, j] + x - 2.0 * mh[:, j] * wwh[:, i]
                Dh = mh[:, i] * wwh[:, j] + y - 2.0 * mh[:, j] * wwl[:, i]
                err = err + np.maximum(np.abs(Dl), np.abs(Dh)) * kerr[:, i]
                x, y = interval_product(Dl[:, None], Dh[:, None], dkl[:, i], dkh[:, i])
                Sl, Sh = Sl + x, Sh + y
            spread = err
            for a in range(m):
                spread = spread + np.maximum(np.abs(Sl[:, a]), np.abs(Sh[:, a])) * r[:, a]
            x, y = interval_product(gdkl[:, j], gdkh[:, j], (Qc - spread)[:, None], (Qc + spread)[:, None])
            Gl, Gh = Gl + x, Gh + y
        F_lo = 2.0 / ((1.0 - t_lo) * (1.0 - t_lo) * np.minimum(t_hi, 1.0) * muh * muh * muh)
        bounded = (t_lo > 0) & (t_hi < 1)
        F_hi = np.where(bounded, 2.0 / ((1.0 - t_hi) * (1.0 - t_hi) * t_lo * mul * mul * mul), 1.0)
        x, y = _widen(*interval_product(Gl, Gh, F_lo[:, None], F_hi[:, None]))
        b = bounded[:, None]
        x = np.where(b, x, np.where(Gl > 0, Gl * F_lo[:, None] * (1.0 - 1e-10), -np.inf))
        y = np.where(b, y, np.where(Gh < 0, Gh * F_lo[:, None] * (1.0 - 1e-10), np.inf))
    return ok, x, y


def _widen(g_lo, g_hi):
    """A gradient enclosure widened by its round-off (1e-10 of its size), so that a true gradient of 0 stays
    inside."""
    slack = 1e-10 * np.maximum(np.abs(g_lo), np.abs(g_hi))
    return g_lo - slack, g_hi + slack


def _cos_range(lo, hi):
    """The range of ``cos`` over ``[lo, hi]`` (``hi - lo < 2 pi``), elementwise."""
    c1, c2 = np.cos(lo), np.cos(hi)
    two_pi = 2.0 * np.pi
    top = np.ceil(lo / two_pi) * two_pi <= hi  # a multiple of 2 pi inside: cos reaches 1
    bottom = np.ceil((lo - np.pi) / two_pi) * two_pi + np.pi <= hi  # an odd multiple of pi: -1
    return np.where(bottom, -1.0, np.minimum(c1, c2)), np.where(top, 1.0, np.maximum(c1, c2))


def _angle_range(x_lo, x_hi, y_lo, y_hi):
    """The range of ``atan2(y, x)`` over a rectangle that excludes the origin (``ok``), else ``(-inf, inf)``.

    The rectangle is convex and misses the origin, so its angles span less than ``pi`` about the angle of its
    centre, and its corners attain the extremes.
    """
    ok = (x_lo > 0) | (x_hi < 0) | (y_lo > 0) | (y_hi < 0)
    centre = np.arctan2(0.5 * (y_lo + y_hi), 0.5 * (x_lo + x_hi))
    rel = [(np.arctan2(y, x) - centre + np.pi) % (2.0 * np.pi) - np.pi
           for x, y in ((x_lo, y_lo), (x_lo, y_hi), (x_hi, y_lo), (x_hi, y_hi))]
    a_lo = centre + np.minimum(np.minimum(rel[0], rel[1]), np.minimum(rel[2], rel[3]))
    a_hi = centre + np.maximum(np.maximum(rel[0], rel[1]), np.maximum(rel[2], rel[3]))
    return ok, a_lo, a_hi




# --------------------------------------------------------------------------------------------------
# the tangent bounds where every spring is convex, from the exact laws
# --------------------------------------------------------------------------------------------------
def exact_tangent_bounds(space: SpringSpace, pose, lo, hi, keep, anchor, quantity, d, convex_cap):
    r"""``_FormBoxes._convex_bound``'s arithmetic as it ran in NumPy before it was compiled (commit 5c2f7d3), with
    the exact laws' values and slopes at the anchor (``spring_state``) instead of the tables' enclosures: the
    reference of :func:`vsmlab.analysis.certified._form_kernels.form_tangent_bounds`, shape (B,), NaN where a box
    is not kept or leaves the convex range."""
    from vsmlab.analysis.certified._directional import _form_value_gradient
    from vsmlab.analysis.certified._spring_space import spring_state

    c = 0.5 * (lo + hi)
    r = 0.5 * (hi - lo)
    Bp = space.basis[pose]
    m = c.shape[1]
    out = np.full(len(pose), np.nan)
    with np.errstate(invalid="ignore"):
        # the torques' range over the box in torque_ranges' order: the coordinates' sum, then the offset
        s = np.zeros_like(space.offset[pose])
        tr = np.zeros_like(s)
        for k in range(m):
            s += Bp[:, :, k] * c[:, k, None]
            tr += np.abs(Bp[:, :, k]) * r[:, k, None]
        tc = space.offset[pose] + s
        rows = np.flatnonzero(keep & np.all(np.abs(tc) + tr <= convex_cap, axis=1))
    if rows.size == 0:
        return out
    a = np.clip(anchor[rows], lo[rows], hi[rows])
    a = np.where(np.isfinite(a), a, c[rows])
    dlo, dhi = lo[rows] - a, hi[rows] - a
    if quantity == "lambda-min":
        st_a = spring_state(space, pose[rows], a, energy=False)
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=m)))  # (2^m, m)
        step = dlo[:, None, :] + corners[None] * (dhi - dlo)[:, None, :]  # (R, 2^m, m)
        L = np.broadcast_to(st_a.K[:, None], step.shape[:2] + (2, 2)).copy()
        size = np.abs(st_a.K).max(axis=(1, 2))
        for k in range(m):
            L += step[:, :, k, None, None] * st_a.dK[:, None, k]
            size = size + np.abs(dhi - dlo)[:, k] * np.abs(st_a.dK[:, k]).max(axis=(1, 2))
        mean, rad = eig_parts(L[..., 0, 0], L[..., 0, 1], L[..., 1, 1])
        out[rows] = np.min(mean - rad, axis=1) - 1e-12 * size
    else:
        q, g = _form_value_gradient(space, pose[rows], a, quantity, None if d is None else d[rows])
        lin = np.minimum(g * dlo, g * dhi).sum(axis=1)
        out[rows] = q + lin - 1e-12 * (np.abs(q) + np.sum(np.abs(g) * (dhi - dlo), axis=1))
    return out

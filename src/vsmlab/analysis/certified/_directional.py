r"""Stiffness by direction: principal stiffnesses, ``k_d = d^T K_x d`` and their certified ranges over the preload.

The range at a pose is taken over the control vector ``z = (u, sigma)`` of
:mod:`vsmlab.analysis.certified._spring_space` (the preload and every VIA's co-contraction), whose feasible set is a
polytope.  Four objectives:

- ``kdir``: ``k_d = d^T K_x d`` for a unit direction ``d = (cos a, sin a)``;
- ``lambda-min``, ``lambda-max``: the eigenvalues (principal stiffnesses) of ``K_x``;
- ``anisotropy``: ``lambda_max / lambda_min`` (where ``K_x`` is positive definite).

A certified branch and bound over boxes of ``z``, for all poses (and directions) at once in flat arrays, as
the one of ``ln det K_x`` (:mod:`vsmlab.analysis.certified._driver`, whose box arithmetic it reuses through a
subclass of its problem class).  It searches the polytope face by face (SPEC section 11, "faces and critical
points"): every vertex is evaluated exactly, and each face of dimension ``k = 1 .. m`` (the interior last) is
searched for the critical points of the objective along it only: a box whose gradient enclosure along the face
excludes 0 is dropped, for its extremes lie on lower-dimensional faces.  The bounds of a box come from *forms*
``f_M(z) = tr(M K_x(z))`` (``M``
symmetric): ``f_M`` is linear in the spring stiffnesses and (geometric term) in ``z``, so

- a natural bound takes every spring stiffness at the end of its enclosure that the sign of its weight
  ``a_s^T M a_s`` asks for;
- a centred bound ``f_M(c) + grad f_M(xi) . (z - c)`` encloses the gradient with the tables' slope
  enclosures; it shrinks with the square of the box near a stationary point.

``k_d`` is the form of ``M = d d^T``.  Let ``v, w`` be the unit eigenvectors of ``K_x`` at the box's centre
(largest, smallest eigenvalue), and ``p = v^T K v``, ``s = w^T K w``, ``q = v^T K w`` forms over the box.  Then
with ``e = q^2 / (p - s)`` (where ``p - s > 0`` on the box)

.. math:: p \le \lambda_{\max} \le p + e, \qquad s - e \le \lambda_{\min} \le s,

and ``q = 0`` at the centre, so ``e`` is of second order.  Without the geometric term ``K_x`` is
Loewner-monotone in every spring stiffness, so the eigenvalues at the lower and upper stiffnesses bound
them too (with it, Weyl's inequality adds the spectral norm of the geometric term's variation over the box).
The anisotropy lies between ``p / s`` and ``(p + e) / (s - e)``; ``p / s`` has a centred bound (a ratio of
forms), and the natural ``lambda_max`` / ``lambda_min`` bounds are kept as well.

A pose stops when the gap between its best value and its bound is within ``tol`` relative, or when its
budget of levels or boxes is spent (``certified`` False then).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..._shared import check_progress, report_progress
from ...errors import InputError, OptionError
from ._driver import DEFAULT_LEVELS
from ._intervals import interval_product, per_group, signed_sum
from ._problem import LndetProblem
from .._kinematics import Configuration
from ._spring_space import SpringSpace, feasibility_step, grid_points, initial_box, spring_space, spring_state
from .._stiffness import quadratic_form

__all__ = ["DIRECTIONAL_QUANTITIES", "DirectionalExtreme", "DirectionalRange", "PrincipalStiffness",
           "principal_stiffness", "directional_stiffness", "directional_range", "unit_direction",
           "check_direction", "DEFAULT_RTOL", "StiffnessEnvelope", "stiffness_envelope", "support_curve",
           "eig_parts"]

#: The objectives of :func:`directional_range`.
DIRECTIONAL_QUANTITIES = ("kdir", "lambda-min", "lambda-max", "anisotropy")
#: Default relative tolerance of the certificates: the gap at which a pose stops, relative to its value.
DEFAULT_RTOL = 1e-6
#: Live boxes per batch; more rows are searched in chunks.
_MAX_BOXES = 200_000
#: Grid points per control coordinate that seed the incumbents (the polytope's vertices are added; the faces'
#: searches find the extremes, the seeds only prune sooner).
_SEED_POINTS = 5
#: A pose's budget of live boxes in one face dimension's search: beyond it the pose stops, not certified (its
#: open boxes' bounds stay in its gap).  Decided per pose, so that a pose's result is the same alone or in a batch.
_MAX_LIVE_PER_POSE = 8192


# --------------------------------------------------------------------------------------------------
# pointwise quantities
# --------------------------------------------------------------------------------------------------
def check_direction(direction_deg):
    """Directions in degrees as a float array; an :class:`~vsmlab.errors.InputError` for NaN or infinity.

    Parameters
    ----------
    direction_deg : float or array-like, shape (N,)

    Returns
    -------
    ndarray, shape () or (N,)
    """
    try:
        a = np.asarray(direction_deg, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"direction {direction_deg!r} must be a number of degrees from the x axis") from None
    if not np.all(np.isfinite(a)):
        raise InputError(f"direction {direction_deg!r} must be a finite number of degrees from the x axis "
                         "(e.g. 30)")
    return a


def unit_direction(direction_deg):
    """``d = (cos a, sin a)`` for angles ``a`` in degrees from the x axis, shape ``(..., 2)``.

    Raises
    ------
    InputError
        For a NaN or infinite angle.
    """
    a = np.radians(check_direction(direction_deg))
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


@dataclass(frozen=True)
class PrincipalStiffness:
    """Principal stiffnesses and directions of symmetric 2x2 stiffness matrices.

    Attributes
    ----------
    values : ndarray, shape (..., 2)
        ``lambda_min``, ``lambda_max``.
    vectors : ndarray, shape (..., 2, 2)
        Unit eigenvectors as columns, ``vectors[..., :, i]`` for ``values[..., i]``.
    angle_deg : ndarray, shape (..., 2)
        Their directions in degrees from the x axis, in ``[0, 180)``.
    """

    values: np.ndarray
    vectors: np.ndarray
    angle_deg: np.ndarray

    @property
    def anisotropy(self) -> np.ndarray:
        """``lambda_max / lambda_min`` (``inf`` where ``lambda_min <= 0``), shape (...)."""
        lo, hi = self.values[..., 0], self.values[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


def principal_stiffness(K) -> PrincipalStiffness:
    """Eigenvalues and eigenvectors of symmetric 2x2 matrices in closed form.

    The eigenvector of the largest eigenvalue of ``[[a, b], [b, c]]`` lies at the angle
    ``0.5 atan2(2 b, a - c)``; the other is perpendicular.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)

    Returns
    -------
    PrincipalStiffness

    Examples
    --------
    >>> import numpy as np
    >>> ps = principal_stiffness(np.array([[2.0, 0.0], [0.0, 8.0]]))
    >>> ps.values.tolist(), ps.angle_deg.tolist(), float(ps.anisotropy)
    ([2.0, 8.0], [0.0, 90.0], 4.0)
    """
    K = np.asarray(K, dtype=float)
    a, b, c = K[..., 0, 0], 0.5 * (K[..., 0, 1] + K[..., 1, 0]), K[..., 1, 1]
    mean, rad = eig_parts(a, b, c)
    theta = 0.5 * np.arctan2(2.0 * b, a - c)
    ct, st = np.cos(theta), np.sin(theta)
    vectors = np.stack([np.stack([-st, ct], axis=-1), np.stack([ct, st], axis=-1)], axis=-1)
    big = np.degrees(theta) % 180.0
    angle = np.stack([(big + 90.0) % 180.0, big], axis=-1)
    return PrincipalStiffness(np.stack([mean - rad, mean + rad], axis=-1), vectors, angle)


def eig_parts(a, b, c):
    """Mean ``(a + c) / 2`` and radius ``sqrt(((a - c) / 2)^2 + b^2)`` of the eigenvalues of ``[[a, b], [b, c]]``."""
    return 0.5 * (a + c), np.hypot(0.5 * (a - c), b)


def directional_stiffness(K, direction_deg):
    """``k_d = d^T K d`` for ``d = (cos a, sin a)``, ``a`` in degrees from the x axis.

    Parameters
    ----------
    K : array-like, shape (N, 2, 2) or (2, 2)
    direction_deg : float or array-like, shape (N,)

    Returns
    -------
    ndarray, shape (N,) (or () for one matrix and one angle)

    Raises
    ------
    InputError
        For a NaN or infinite direction.

    Examples
    --------
    >>> import numpy as np
    >>> float(directional_stiffness(np.array([[2.0, 0.0], [0.0, 8.0]]), 90.0))
    8.0
    """
    d = unit_direction(direction_deg)
    return quadratic_form(d, K)


def _values(K, quantity, d=None):
    """The objective at exact matrices ``K`` (R, 2, 2); ``d`` (R, 2) for ``kdir``."""
    if quantity == "kdir":
        return quadratic_form(d, K)
    mean, rad = eig_parts(K[:, 0, 0], K[:, 0, 1], K[:, 1, 1])
    lo, hi = mean - rad, mean + rad
    if quantity == "lambda-min":
        return lo
    if quantity == "lambda-max":
        return hi
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


# --------------------------------------------------------------------------------------------------
# bounds over boxes
# --------------------------------------------------------------------------------------------------
def _mu(v1, v2):
    """Coefficients of ``(K11, K12, K22)`` in ``v1^T K v2`` (symmetrised), shape (B, 3)."""
    return np.stack([v1[:, 0] * v2[:, 0], v1[:, 0] * v2[:, 1] + v1[:, 1] * v2[:, 0], v1[:, 1] * v2[:, 1]], axis=-1)


class _FormProblem(LndetProblem):
    """The box arithmetic of :class:`~vsmlab.analysis.certified._problem.LndetProblem` over ``z``, with forms."""

    def __init__(self, ss: SpringSpace):
        super().__init__(ss.A, ss.basis, ss.offset, ss.caps, ss.tables, ss.hessians)
        self._fW = np.stack(self.w, axis=-1)  # (N, S, 3)
        self._fGn = None
        if self.geometric:  # spectral norms of the geometric term's rate along every coordinate
            g = self.Gu
            self._fGn = np.hypot(0.5 * (g[..., 0] - g[..., 2]), g[..., 1]) + 0.5 * np.abs(g[..., 0] + g[..., 2])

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
            klo, khi, slo, shi = t.bounds(tl[..., cols], th[..., cols], clipped[..., cols])
            return klo, khi, slo, shi, t.point(tcc[..., cols])[0], t.value_error(tcc[..., cols])

        klo, khi, slo, shi, kc, kerr = per_group(self.groups, tc.shape, per_table)
        B = self.basis[pose]
        st = dict(pose=pose, lo=lo, hi=hi, c=c, r=r, keep=keep, feas=np.all(np.abs(tc) <= caps, axis=-1),
                  klo=np.maximum(klo, 0.0), khi=khi, kc=kc, kerr=kerr, W=self._fW[pose])
        st["dk"] = interval_product(slo[..., None], shi[..., None], B, B)  # d kappa_s / d z_a, (B, S, m)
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
        return np.maximum(nat_lo, fc - spread), np.minimum(nat_hi, fc + spread), fc, err, (g_lo, g_hi)

    def form_bounds(self, pose, lo, hi, quantity, d=None, gradient: bool = False, sense: str | None = None):
        """Bounds of the objective over boxes, and the value at their centres.

        Returns
        -------
        st : dict
            The box state (contracted ``lo``, ``hi``, centres ``c``, ``keep``, ``feas``).
        f_lo, f_hi, f_c : ndarray, shape (B,)
        grad : tuple of ndarray, shape (B, m) each
            With ``gradient``: an enclosure of the objective's gradient over the box (``(-inf, inf)`` where it
            may not be differentiable there).

        With ``sense="max"`` the bounds that only sharpen ``f_lo`` (a minimum's) are skipped.
        """
        st = self._form_state(pose, lo, hi)
        if quantity == "kdir":
            f_lo, f_hi, f_c, _, g = self._form(st, _mu(d, d))
            return (st, f_lo, f_hi, f_c) + ((_widen(*g),) if gradient else ())
        Kc = self._form_entries(st, st["kc"])
        theta = 0.5 * np.arctan2(2.0 * Kc[:, 1], Kc[:, 0] - Kc[:, 2])
        v = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        w = np.stack([-v[:, 1], v[:, 0]], axis=-1)
        p_lo, p_hi, p_c, p_err, _ = self._form(st, _mu(v, v))
        s_lo, s_hi, s_c, s_err, _ = self._form(st, _mu(w, w))
        q_lo, q_hi = self._form(st, _mu(v, w))[:2]
        ps_lo = self._form(st, _mu(v, v) - _mu(w, w))[0]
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
        dk_lo, dk_hi = st["dk"]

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
        unknown = ~ok[:, None] | np.isnan(g_lo) | np.isnan(g_hi)
        return np.where(unknown, -np.inf, g_lo), np.where(unknown, np.inf, g_hi)

    def _isotropy_bound(self, st):
        """:func:`_zonotope_isotropy_lower` with this problem's forms."""
        return _zonotope_isotropy_lower(st, self._form)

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
            return np.where(none_pd, np.inf, np.maximum(nat_lo, 1.0)), np.where(none_pd, np.inf, nat_hi), f_c
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = 1.0 / np.where(ok, s_hi, 1.0), 1.0 / np.where(ok, s_lo, 1.0)
            R = interval_product(p_lo, p_hi, *inv)  # p / s over the box
            Rc = interval_product(p_c - p_err, p_c + p_err, 1.0 / np.where(ok, s_c + s_err, 1.0),
                                  1.0 / np.where(ok, s_c - s_err, 1.0))
            # grad (p / s) = (grad p - R grad s) / s, with R over the box
            mu_p, mu_s = _mu(v, v), _mu(w, w)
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
    forms = [form(st, np.broadcast_to(mu, (B, 3))) for mu in ([0.5, 0.0, -0.5], [0.0, 1.0, 0.0], [0.5, 0.0, 0.5])]
    centre = np.stack([f[2] for f in forms], axis=-1)  # (B, 3)
    r = st["r"]
    gm = np.stack([0.5 * (f[4][0] + f[4][1]) for f in forms], axis=1)  # (B, 3, m)
    eps = np.stack([f[3] + np.sum(0.5 * (f[4][1] - f[4][0]) * r, axis=-1) for f in forms], axis=-1)  # (B, 3)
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
    lin_c = np.einsum("bci,bi->bc", U, cw) - t_c[:, None] * centre[:, None, 2]
    lin_g = np.einsum("bci,bin->bcn", U, gw) - t_c[:, None, None] * gens[:, None, 2, :n]
    mu_err = t_c * eps[:, 2]  # mu's own error generator: |u . 0 - t_c eps_mu|
    h_lo = np.max(lin_c - np.sum(np.abs(lin_g), axis=-1), axis=1) - mu_err  # |w| - t_c mu >= h_lo on the box
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = t_c + np.where(h_lo >= 0, h_lo / mu_hi, h_lo / mu_lo)
        t_lo = np.maximum(t_lo - 1e-12 * np.abs(t_lo), 0.0)
        out = np.where(t_lo < 1.0, (1.0 + t_lo) / (1.0 - t_lo), np.inf)
    return np.where((mu_lo > 0) & np.isfinite(out) | (t_lo >= 1.0) & (mu_lo > 0), out, 1.0)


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
# the search
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DirectionalExtreme:
    """One extreme (min or max) of a directional quantity at every pose.

    Attributes
    ----------
    value : ndarray, shape (N,)
        The extreme found (exact, at ``z``); NaN where infeasible.
    bound : ndarray, shape (N,)
        A certified lower bound of the true minimum, or upper bound of the true maximum.
    gap : ndarray, shape (N,)
        ``|bound - value|``.
    z : ndarray, shape (N, m)
        Its control vector (the preload, then every VIA's co-contraction ``sigma = t_1 + t_2``).
    K : ndarray, shape (N, 2, 2)
        ``K_x`` there.
    """

    value: np.ndarray
    bound: np.ndarray
    gap: np.ndarray
    z: np.ndarray
    K: np.ndarray


@dataclass(frozen=True)
class DirectionalRange:
    """The range of a directional quantity over the preload (and co-contractions) at a batch of poses.

    Attributes
    ----------
    quantity : str
        One of :data:`DIRECTIONAL_QUANTITIES`.
    x : ndarray, shape (N, 2)
    direction_deg : ndarray, shape (N,) or None
        The direction of ``kdir`` (degrees from the x axis).
    feasible : ndarray of bool, shape (N,)
        The pose is in the workspace and can hold the load.
    minimum, maximum : DirectionalExtreme
    certified : ndarray of bool, shape (N,)
        Both gaps are within the tolerance (relative to the value).
    """

    quantity: str
    x: np.ndarray
    direction_deg: np.ndarray | None
    feasible: np.ndarray
    minimum: DirectionalExtreme
    maximum: DirectionalExtreme
    certified: np.ndarray

    @property
    def gap(self) -> np.ndarray:
        """The larger of the two gaps at every pose, shape (N,)."""
        return np.fmax(self.minimum.gap, self.maximum.gap)


def _best(groups, score, n):
    """Per group the largest score and the index of an item that has it (-1 where a group has none)."""
    top = np.full(n, -np.inf)
    np.maximum.at(top, groups, score)
    # +inf is a value (the anisotropy of a K_x that is not positive definite), -inf none
    hit = np.flatnonzero((score == top[groups]) & (score > -np.inf))
    index = np.full(n, -1)
    index[groups[hit][::-1]] = hit[::-1]  # the first item of each group that attains its best
    return top, index


# --------------------------------------------------------------------------------------------------
# the search: the faces of the polytope, each for its critical points
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Faces:
    """The ``k``-dimensional faces of every pose's polytope, each a spring space of its own.

    A face holds ``m - k`` springs at a capacity, ``t_s = s cap_s`` for ``s`` in ``I``; on it
    ``z = z0 + T v`` with ``T`` an orthonormal basis of the null space of ``B_I`` (``v`` in ``R^k``).

    Attributes
    ----------
    space : SpringSpace
        Over the faces (its poses are the faces): torques ``offset + basis v``, the active ones exactly at
        their capacities and with zero rows.
    owner : ndarray of int, shape (F,)
        The pose of every face.
    z0 : ndarray, shape (F, m)
    T : ndarray, shape (F, m, k)
    """

    space: SpringSpace
    owner: np.ndarray
    z0: np.ndarray
    T: np.ndarray

    def z(self, face, v):
        """Control vectors ``z0 + T v`` of rows ``v`` (R, k) on faces ``face`` (R,): shape (R, m)."""
        return self.z0[face] + np.einsum("rmk,rk->rm", self.T[face], v)


def _faces(ss: SpringSpace, k: int) -> _Faces:
    """Every ``k``-face candidate of every pose: each choice of ``m - k`` springs and of their signs whose
    constraint rows are independent (a dependent choice gives a face that an independent subset gives too);
    empty faces are found empty by the search."""
    N, S, m = ss.basis.shape
    r = m - k
    if r == 0:
        return _Faces(ss, np.arange(N), np.zeros((N, m)), np.broadcast_to(np.eye(m), (N, m, m)).copy())
    combos = [(I, sg) for I in itertools.combinations(range(S), r) for sg in itertools.product((1.0, -1.0), repeat=r)]
    idx = np.array([c[0] for c in combos], dtype=np.intp)  # (C, r)
    sgn = np.array([c[1] for c in combos])  # (C, r)
    C = len(combos)
    BI = ss.basis[:, idx, :]  # (N, C, r, m)
    rhs = sgn[None] * ss.caps[idx][None] - ss.offset[:, idx]  # (N, C, r)
    flat = BI.reshape(N * C, r, m)
    b = rhs.reshape(N * C, r)
    ok = np.all(np.isfinite(flat), axis=(1, 2)) & np.all(np.isfinite(b), axis=1)
    z0 = np.zeros((N * C, m))
    T = np.zeros((N * C, m, k))
    if np.any(ok):
        # B_I^T = Q R (complete): Q's first r columns span the rows of B_I, the others its null space
        Q, R = np.linalg.qr(np.swapaxes(flat[ok], 1, 2), mode="complete")
        diag = np.abs(np.diagonal(R[:, :r, :r], axis1=1, axis2=2))
        # independent rows: no pivot lost in the round-off of the largest
        ind = np.min(diag, axis=1) > 1e-9 * np.maximum(np.max(diag, axis=1), 1e-300)
        Rt = np.swapaxes(R[:, :r, :r], 1, 2)
        Rt = np.where(ind[:, None, None], Rt, np.eye(r))
        y = np.linalg.solve(Rt, b[ok][..., None])[..., 0]  # R^T y = rhs, z0 = Q_r y: the least-norm point
        z0[ok] = np.einsum("fmi,fi->fm", Q[:, :, :r], y)
        T[ok] = Q[:, :, r:]
        ok[ok] = ind
    owner = np.repeat(np.arange(N), C)
    keep = np.flatnonzero(ok)
    owner, z0, T = owner[keep], z0[keep], T[keep]
    B = ss.basis[owner]  # (F, S, m)
    offset = ss.offset[owner] + np.einsum("fsm,fm->fs", B, z0)
    basis = np.einsum("fsm,fmk->fsk", B, T)
    rows = np.arange(keep.size)[:, None]
    which = np.tile(np.arange(C), N)[keep]
    offset[rows, idx[which]] = (sgn[which] * ss.caps[idx[which]])  # exactly at the capacities
    basis[rows, idx[which], :] = 0.0
    h = None if ss.hessians is None else ss.hessians[owner]
    space = SpringSpace(ss.mechanism, ss.kind, ss.load, ss.A[owner], basis, offset, ss.caps, ss.laws, ss.joint,
                        ss.sign, h, ss.d, ss.q[owner])
    return _Faces(space, owner, z0, T)


def _vertex_points(ss: SpringSpace, f: _Faces):
    """The vertices of every pose's polytope (the 0-faces ``f`` that are feasible): pose and ``z``."""
    z = f.z0
    ok = ss.feasible(f.owner, z, 1e-9) if z.shape[0] else np.zeros(0, dtype=bool)
    return f.owner[ok], z[ok]



#: Levels of a face search after which the incumbents are polished (:func:`_polish_isotropy`).
_POLISH_LEVELS = (4, 10, 16)


def _polish_isotropy(ss: SpringSpace, quantity, sign, best, best_z, poses, steps: int = 6):
    """Levenberg-Marquardt steps from the incumbents of ``poses`` towards an isotropic ``K_x``; kept where feasible
    and better.

    Where an isotropic stiffness is reachable the smallest anisotropy (1), and often the smallest ``lambda_max``
    and the largest ``lambda_min``, sit at it, a cone-shaped extreme: boxes about it keep bounds near the extreme
    until a centre falls within the tolerance of it, some 20 halvings per coordinate.  The residual
    ``((K11 - K22) / 2, K12) / mu`` (``mu = (K11 + K22) / 2``) vanishes exactly there, and Gauss-Newton finds it in
    a few steps.  Only incumbents change: the bounds never use this.
    """
    poses = poses[np.isfinite(best[poses])]
    if poses.size == 0 or ss.m == 0:
        return best, best_z
    z = best_z[poses].copy()
    score = best[poses].copy()
    m = ss.m
    for _ in range(steps):
        st = spring_state(ss, poses, z, energy=False)
        K, dK = st.K, st.dK
        mu = 0.5 * (K[:, 0, 0] + K[:, 1, 1])
        F = np.stack([0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]], axis=-1) / mu[:, None]
        dmu = 0.5 * (dK[:, :, 0, 0] + dK[:, :, 1, 1])
        J = np.stack([0.5 * (dK[:, :, 0, 0] - dK[:, :, 1, 1]), dK[:, :, 0, 1]], axis=1) / mu[:, None, None]
        J = J - F[:, :, None] * (dmu / mu[:, None])[:, None, :]
        JtJ = np.einsum("rim,rin->rmn", J, J)
        damp = 1e-10 * np.trace(JtJ, axis1=1, axis2=2)[:, None, None] * np.eye(m)
        rhs = -np.einsum("rim,ri->rm", J, F)
        ok = np.all(np.isfinite(JtJ), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=1) & (mu > 0)
        step = np.zeros_like(z)
        if np.any(ok):
            try:
                step[ok] = np.linalg.solve(JtJ[ok] + damp[ok] + 1e-300 * np.eye(m), rhs[ok][..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
        alpha = feasibility_step(ss, poses, z, step)
        cand = z + alpha[:, None] * step
        val = sign * _values(spring_state(ss, poses, cand, energy=False).K, quantity)
        better = ok & ss.feasible(poses, cand, 1e-12) & (val > score)
        z[better] = cand[better]
        score = np.where(better, val, score)
    best, best_z = best.copy(), best_z.copy()
    best[poses], best_z[poses] = score, z
    return best, best_z


def _face_search(f: _Faces, n, quantity, sign, d, tol, levels, cap, best, best_z, polish=None):
    """The search over the ``k``-faces ``f`` (``k >= 1``) of ``n`` poses, sharing each pose's incumbent.

    A box is dropped when the quantity has no critical point in it: where the enclosure of its gradient along
    the face excludes 0 in some coordinate, an extreme of the quantity over the face's points in the box lies on
    the face's relative boundary, which the lower-dimensional faces hold (SPEC section 11).  The others are
    dropped once their bound cannot beat the incumbent by more than ``tol`` (relative), or halved.

    Returns
    -------
    best, best_z : ndarray, shape (n,), (n, m)
        The incumbents (score ``sign * f``) and their control vectors, updated.
    settled : ndarray, shape (n,)
        The largest optimistic score of the boxes dropped within the tolerance or left open.
    open_ : ndarray of bool, shape (n,)
        The pose's budget (``levels`` halvings, ``cap`` live boxes) ran out: its bound is not certified.
    feasible : ndarray of bool, shape (n,)
        A feasible centre was met.
    boxes : int
        Boxes bounded.
    """
    space = f.space
    prob = _FormProblem(space)
    centre, half = initial_box(space)
    row = np.arange(space.n_poses)
    lo, hi = centre - half, centre + half
    scale = np.maximum(np.max(half, axis=1), 1e-300)
    settled = np.full(n, -np.inf)
    open_ = np.zeros(n, dtype=bool)
    feasible = np.zeros(n, dtype=bool)
    boxes = 0
    for level in range(levels + 1):
        if row.size == 0:
            break
        boxes += row.size
        g = f.owner[row]
        st, f_lo, f_hi, f_c, grad = prob.form_bounds(row, lo, hi, quantity, None if d is None else d[g],
                                                     gradient=True, sense="max" if sign > 0 else "min")
        lo, hi, keep = st["lo"], st["hi"], st["keep"]
        cand = keep & st["feas"]
        feasible[g[cand]] = True
        score = np.where(cand & ~np.isnan(f_c), sign * f_c, -np.inf)
        top, index = _best(g, score, n)
        better = top > best
        if np.any(better):
            at = index[better]
            best_z[better] = f.z(row[at], st["c"][at])
            best = np.maximum(best, top)
        opt = sign * f_hi if sign > 0 else -f_lo
        alive = keep & ~np.isnan(opt) & (opt > -np.inf)
        alive &= ~np.any((grad[0] > 0) | (grad[1] < 0), axis=1)  # no critical point inside
        with np.errstate(invalid="ignore"):
            margin = np.where(np.isfinite(best), tol * np.abs(best), np.inf)
            small = alive & (opt <= best[g] + margin[g])
        np.maximum.at(settled, g[small], opt[small])
        alive &= ~small
        row, lo, hi, opt = row[alive], lo[alive], hi[alive], opt[alive]
        g = f.owner[row]
        if polish is not None and level in _POLISH_LEVELS and row.size:
            best, best_z = polish(best, best_z, np.unique(g))
        if level == levels:
            np.maximum.at(settled, g, opt)  # budget spent: what is left stays in the bound
            open_[g] = True
            break
        over = 2 * np.bincount(g, minlength=n) > cap  # each pose's own count: the same alone or in a batch
        if np.any(over):
            halt = over[g]
            np.maximum.at(settled, g[halt], opt[halt])
            open_ |= over
            row, lo, hi = row[~halt], lo[~halt], hi[~halt]
        axis = np.argmax((hi - lo) / scale[row][:, None], axis=1)
        at = np.arange(row.size)
        mid = 0.5 * (lo[at, axis] + hi[at, axis])
        lo2, hi2 = lo.copy(), hi.copy()
        hi[at, axis] = mid
        lo2[at, axis] = mid
        row, lo, hi = np.concatenate([row, row]), np.concatenate([lo, lo2]), np.concatenate([hi, hi2])
    return best, best_z, settled, open_, feasible, boxes


def _extreme(ss: SpringSpace, faces, quantity, sense, d, tol, levels, cap):
    """The certified extreme of every pose of ``ss``: over its vertices (exact values) and then the critical
    points of its faces of every dimension, up to the interior, each pose's incumbent carried along.

    Returns
    -------
    best_z : ndarray, shape (N, m)
    bound : ndarray, shape (N,)
    feasible, certified : ndarray of bool, shape (N,)
    boxes : int
    """
    N, m = ss.n_poses, ss.m
    sign = 1.0 if sense == "max" else -1.0
    best = np.full(N, -np.inf)
    best_z = np.full((N, m), np.nan)
    # seeds: a grid over the box and the polytope's vertices, evaluated exactly; the vertices are the 0-faces
    gp, gz = grid_points(ss, _SEED_POINTS, vertices=False)  # the vertices come from the 0-faces
    vp, vz = _vertex_points(ss, faces[0])
    order = np.argsort(np.concatenate([gp, vp]), kind="stable")
    gp, gz = np.concatenate([gp, vp])[order], np.concatenate([gz, vz])[order]
    if gp.size:
        K = spring_state(ss, gp, gz, energy=False).K
        score = sign * _values(K, quantity, None if d is None else d[gp])
        score = np.where(np.isnan(score), -np.inf, score)
        best, index = _best(gp, score, N)
        found = index >= 0
        best_z[found] = gz[index[found]]
        # a pose whose every seed scores -inf (a minimum of the anisotropy where no K_x is positive definite:
        # +inf everywhere) still has a witness: its first feasible seed
        lost = ~found & (np.bincount(gp, minlength=N) > 0)
        if np.any(lost):
            first = np.searchsorted(gp, np.flatnonzero(lost))
            best_z[lost] = gz[first]
    feasible = np.zeros(N, dtype=bool)
    feasible[gp] = True
    settled = np.full(N, -np.inf)
    open_ = np.zeros(N, dtype=bool)
    boxes = 0
    # the extremes that an isotropic K_x may hold (see _polish_isotropy)
    iso = (quantity, sense) in (("anisotropy", "min"), ("lambda-max", "min"), ("lambda-min", "max"))
    polish = None
    if iso:
        def polish(b, bz, poses):
            return _polish_isotropy(ss, quantity, sign, b, bz, poses)
        best, best_z = polish(best, best_z, np.arange(N))
    for k in range(1, m + 1):
        f = faces[k]
        best, best_z, s_k, o_k, feas_k, b_k = _face_search(f, N, quantity, sign, d, tol, levels, cap, best, best_z,
                                                           polish)
        settled = np.maximum(settled, s_k)
        open_ |= o_k
        feasible |= feas_k
        boxes += b_k
    bound = sign * np.maximum(settled, best)
    return best_z, bound, feasible, ~open_, boxes


def directional_range(config: Configuration, quantity: str = "kdir", *, direction=None, load=None,
                      space: str = "consistent", geometric: bool = False, tol: float = DEFAULT_RTOL,
                      levels: int | None = None, max_boxes: int = _MAX_BOXES, progress=None) -> DirectionalRange:
    r"""Certified minimum and maximum of a directional stiffness quantity over the preload at every pose.

    The search runs over the preload and every VIA's co-contraction (SPEC section 11), subject to every
    spring within ``|gamma| <= gamma_max``.

    Parameters
    ----------
    config : Configuration
        Poses (those that are not ``config.valid`` get NaN).
    quantity : {"kdir", "lambda-min", "lambda-max", "anisotropy"}, optional
        ``k_d = d^T K_x d`` (default), an eigenvalue of ``K_x``, or ``lambda_max / lambda_min``.
    direction : float or array-like, shape (N,)
        For ``kdir``: the direction ``d = (cos a, sin a)``, ``a`` in degrees from the x axis; one for all
        poses or one per pose.
    load : array-like, shape (2,), optional
        End-effector load.
    space : {"consistent", "paper"}, optional
    geometric : bool, optional
        Include the geometric term.
    tol : float, optional
        Relative gap at which a pose stops (default :data:`DEFAULT_RTOL`).
    levels : int, optional
        Halvings per pose (default 40 per control coordinate).
    max_boxes : int, optional
        Live boxes per batch.
    progress : callable, optional
        ``progress(done, total, what)``, called as chunks of poses finish (``what`` is
        ``"directional poses"``, ``total`` the valid poses).

    Returns
    -------
    DirectionalRange

    Raises
    ------
    OptionError
        For an unknown quantity, a missing or superfluous ``direction``, or a bad ``tol``.
    InputError
        For a NaN direction or a bad load.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> from vsmlab.analysis import directional_range
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.0, 0.0]], (1, 1, 1))
    >>> rng = directional_range(cfg, "kdir", direction=0.0)
    >>> print(np.round(rng.minimum.value, 3), np.round(rng.maximum.value, 3), rng.certified)
    [32.] [157.496] [ True]
    """
    if quantity not in DIRECTIONAL_QUANTITIES:
        raise OptionError(f"unknown directional quantity {quantity!r}; allowed: {', '.join(DIRECTIONAL_QUANTITIES)}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise OptionError(f"tol={tol!r} must be a number in (0, 1): the certificate's relative gap")
    progress = check_progress(progress)
    N = config.n_poses
    if quantity == "kdir":
        if direction is None:
            raise OptionError("kdir needs a direction (degrees from the x axis)")
        ang = np.broadcast_to(check_direction(direction), (N,)).astype(float)
        dvec = unit_direction(ang)
    else:
        if direction is not None:
            raise OptionError(f"{quantity} takes no direction (only kdir does)")
        ang, dvec = None, None
    valid = config.valid
    ss = spring_space(config.subset(valid), space=space, load=load, geometric=geometric)
    n = ss.n_poses
    m = ss.m
    levels = DEFAULT_LEVELS * max(m, 1) if levels is None else int(levels)
    dsub = None if dvec is None else dvec[valid]
    out = {}
    feasible = np.ones(n, dtype=bool)
    certified = np.ones(n, dtype=bool)
    searched = {"min": [], "max": []}
    if m > 0:
        # chunks of poses (memory only: every pose's search is its own, budget included); the faces of a chunk
        # serve both extremes
        chunk = max(1, int(max_boxes // (16 * 2 ** m)))
        for i in range(0, n, chunk):
            sub = ss.subset(slice(i, i + chunk))
            faces = [_faces(sub, k) for k in range(m + 1)]
            for sense in ("min", "max"):
                searched[sense].append(_extreme(sub, faces, quantity, sense, None if dsub is None else dsub[i:i + chunk],
                                                tol, levels, _MAX_LIVE_PER_POSE))
            report_progress(progress, min(i + chunk, n), n, "directional poses")
    for sense in ("min", "max"):
        if m == 0:
            z = np.zeros((n, 0))
            feas = ss.feasible(np.arange(n), z, 1e-9)
            bound, cert = None, np.ones(n, dtype=bool)
        else:
            parts = searched[sense]
            z, bound, feas, cert = (np.concatenate([p[k] for p in parts]) if parts else
                                    np.zeros((0, m) if k == 0 else (0,), dtype=bool if k >= 2 else float)
                                    for k in range(4))
        zz = np.where(np.isfinite(z), z, 0.0)
        K = spring_state(ss, np.arange(n), zz, energy=False).K if n else np.zeros((0, 2, 2))
        value = _values(K, quantity, dsub) if n else np.zeros(0)
        if bound is None:
            bound = value
        value = np.where(feas, value, np.nan)
        with np.errstate(invalid="ignore"):
            gap = np.where(np.isinf(value) & (bound == value), 0.0, np.abs(bound - value))
        if sense == "min":
            bound = np.minimum(bound, value)
        else:
            bound = np.maximum(bound, value)
        cert &= ~feas | (gap <= tol * np.abs(value) * (1 + 1e-6)) | (np.isinf(value) & (gap == 0))
        out[sense] = (value, bound, np.where(feas, gap, np.nan), z, K)
        feasible &= feas
        certified &= cert
    extremes = {}
    for sense, (value, bound, gap, z, K) in out.items():
        fields = []
        for a in (value, bound, gap, z, K):
            full = np.full((N,) + a.shape[1:], np.nan)
            full[valid] = a
            full[valid & ~_expand(valid, feasible)] = np.nan
            fields.append(full)
        extremes[sense] = DirectionalExtreme(*fields)
    cert_all = np.ones(N, dtype=bool)
    cert_all[valid] = certified
    return DirectionalRange(quantity, config.x, ang, _expand(valid, feasible), extremes["min"], extremes["max"],
                            cert_all)


def _expand(valid, sub):
    out = np.zeros(valid.shape, dtype=bool)
    out[valid] = sub
    return out


# --------------------------------------------------------------------------------------------------
# the reachable set at a pose
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StiffnessEnvelope:
    """For every direction the certified min and max of ``k_d`` over the preload, and sample ellipses.

    ``k_d = d^T K d`` is the square of the support function of the stiffness ellipse of ``K`` (semi-axes
    ``sqrt(lambda)`` along the eigenvectors), so ``sqrt(max k_d)`` is the support function of the convex hull
    of every reachable ellipse, and every reachable ellipse contains the convex set
    ``{y : y . d <= sqrt(min k_d) for all d}`` (:func:`support_curve` draws both).

    Attributes
    ----------
    x : ndarray, shape (N, 2)
    direction_deg : ndarray, shape (D,)
        Directions in ``[0, 180)`` (``k_d`` has period 180 degrees).
    kdir_min, kdir_max : ndarray, shape (N, D)
    bound_min, bound_max : ndarray, shape (N, D)
        Their certificates.
    certified : ndarray of bool, shape (N, D)
    samples : ndarray, shape (N, S, 2, 2)
        Reachable ``K_x`` at feasible points of a grid over the preload (NaN where a pose has fewer).
    """

    x: np.ndarray
    direction_deg: np.ndarray
    kdir_min: np.ndarray
    kdir_max: np.ndarray
    bound_min: np.ndarray
    bound_max: np.ndarray
    certified: np.ndarray
    samples: np.ndarray


def stiffness_envelope(config: Configuration, *, directions: int = 180, samples: int = 5, load=None,
                       space: str = "consistent", geometric: bool = False, tol: float = DEFAULT_RTOL,
                       progress=None):
    """The envelope of the reachable stiffness ellipses at every pose of a configuration.

    Parameters
    ----------
    config : Configuration
    directions : int, optional
        Directions in ``[0, 180)`` (default 180, one per degree).
    samples : int, optional
        Grid points per control coordinate of the sample ellipses (default 5).
    load, space, geometric, tol
        As :func:`directional_range`.
    progress : callable, optional
        ``progress(done, total, "directional poses")``, passed on to :func:`directional_range` (every pose
        times every direction).

    Returns
    -------
    StiffnessEnvelope

    Raises
    ------
    OptionError
        For ``directions`` or ``samples`` below 2.
    """
    for name, v in (("directions", directions), ("samples", samples)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise OptionError(f"{name}={v!r} must be an integer >= 2")
    N = config.n_poses
    ang = np.arange(directions) * (180.0 / directions)
    rows = np.repeat(np.arange(N), directions)
    rng = directional_range(config.subset(rows), "kdir", direction=np.tile(ang, N), load=load, space=space,
                            geometric=geometric, tol=tol, progress=progress)
    shape = (N, directions)
    ss = spring_space(config.subset(config.valid), space=space, load=load, geometric=geometric)
    gp, gz = grid_points(ss, samples)
    Ks = spring_state(ss, gp, gz, energy=False).K if gp.size else np.zeros((0, 2, 2))
    count = np.bincount(gp, minlength=ss.n_poses)
    S = int(count.max(initial=0))
    out = np.full((N, max(S, 1), 2, 2), np.nan)
    where = np.flatnonzero(config.valid)
    slot = np.arange(gp.size) - np.searchsorted(gp, gp)
    out[where[gp], slot] = Ks
    return StiffnessEnvelope(config.x, ang, rng.minimum.value.reshape(shape), rng.maximum.value.reshape(shape),
                             rng.minimum.bound.reshape(shape), rng.maximum.bound.reshape(shape),
                             rng.certified.reshape(shape), out)


def support_curve(direction_deg, kdir, points: int = 720):
    """The boundary of ``{y : y . d(a) <= sqrt(k_d(a)) for every sampled a}``, a closed convex curve.

    Parameters
    ----------
    direction_deg : array-like, shape (D,)
        Directions in ``[0, 180)``; ``k_d`` is extended by its period of 180 degrees.
    kdir : array-like, shape (D,)
        ``k_d >= 0`` along them.
    points : int, optional
        Points of the curve (polar angles), default 720.

    Returns
    -------
    ndarray, shape (points + 1, 2)
        Closed (the last point is the first).
    """
    a = np.radians(np.concatenate([np.asarray(direction_deg, float), np.asarray(direction_deg, float) + 180.0]))
    h = np.sqrt(np.maximum(np.concatenate([kdir, kdir]), 0.0))
    phi = np.linspace(0.0, 2.0 * np.pi, points + 1)
    c = np.cos(phi[:, None] - a[None, :])
    with np.errstate(divide="ignore"):
        rho = np.min(np.where(c > 1e-9, h[None, :] / np.where(c > 1e-9, c, 1.0), np.inf), axis=1)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=-1)

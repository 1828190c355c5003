r"""The compiled box arithmetic of the control quantities (SPEC section 11): :func:`form_box_bounds`, one loop over
boxes of a spring space's ``z`` that bounds ``k_d``, ``lambda_max``, ``lambda_min`` or the anisotropy and
encloses its gradient, for :meth:`vsmlab.analysis.certified._forms.FormProblem.form_bounds`; and
:func:`form_tangent_bounds`, the tangent bounds of ``k_d`` and the eigenvalues where every spring is convex
(:meth:`~vsmlab.analysis.certified._forms.FormProblem.tangent_bounds`).

Per box, in order (every formula that of :mod:`._forms`' docstrings, operation for operation):

- the contraction of the box to its feasible part (:func:`~._kernels.contract_box`, the one ``box_bounds``
  calls), the torques' range over it, its feasibility;
- the spring stiffness and slope enclosures from the packed tables (:func:`~._kernels.table_bounds`, the ones
  the ``ln det`` kernel uses) and the centre's stiffnesses with their interpolation error;
- the forms ``f_mu = mu . (K11, K12, K22)`` (:func:`_form`): natural bounds (signed weights), the centred bound
  and the gradient enclosure, with the geometric term's parts (affine in ``z``);
- ``k_d``: the form of ``d d^T``; the eigenvalues: the forms ``p, s, q`` in the centre's eigenvectors, the
  second-order term ``e = q^2 / (p - s)_lo``, the Loewner (and Weyl) bounds at the stiffness enclosure's ends;
- the anisotropy: the natural ratio, the quotient rule's centred bound, the form ``h = p - R_c s``, and the
  zonotope bound of isotropy (:func:`_isotropy_lower`); where every spring's table has a curvature enclosure
  (a closed-form law), each of its forms is also bounded by its second-order form (:func:`_second_order_data`,
  :func:`_taylor_form`: the exact first-order part and a Taylor remainder) and takes the tighter bounds, and
  the zonotope the narrower of the two constructions; for ``m <= 2`` the quadratic models of ``|w| - t mu``
  (:func:`_quadratic_isotropy_h` below, :func:`_quadratic_isotropy_hi` above), exact to second order over the
  whole box; with a ``target`` (the search's threshold of the box) these are taken at its ratio and stop once
  they reach it, and a minimum's box they settle ends there (``lambda_min``'s minimum takes them too);
- with ``gradient``: the eigenvalues' gradient enclosures through the angle range of the eigenvectors
  (:func:`_angle_range`, :func:`~._kernels.cos_range`), the anisotropy's with the centre's ratio kept per spring, each
  widened by its round-off (:func:`_widen`).

Outputs go to preallocated arrays whose rows have names (``F_*``, ``B_*``, ``G_*`` below).  A box that holds
no feasible point (``keep`` False) gets NaN bounds and centre value (nothing of it is read).

The anisotropy's bounds are decided box by box: the NumPy version (``tests/analysis/_reference_forms.py``)
skipped the isotropy bound for a whole batch in which no box had ``s_lo > e``; here every box gets it, so a
bound may be tighter than the reference's (never looser), and a box's bounds no longer depend on its batch.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import (cell_errors, cell_value_error, contract_box, contract_scratch, cos_range, curvature_bounds, imul,
                       mn, mx, rel_angle, table_bounds, table_scratch, torque_ranges, value_slope, weighted)

__all__ = ["form_box_bounds", "form_tangent_bounds", "QUANTITY_CODES", "Q_KDIR", "Q_LAMBDA_MAX", "Q_LAMBDA_MIN",
           "Q_ANISOTROPY", "F_LO", "F_HI", "F_CENTRE", "B_KEEP", "B_FEASIBLE_CENTRE", "G_LO", "G_HI", "FORM_F_ROWS",
           "FORM_B_ROWS", "load_form_kernels", "form_kernels_cached"]

#: The quantities, as the kernel takes them.
Q_KDIR, Q_LAMBDA_MAX, Q_LAMBDA_MIN, Q_ANISOTROPY = range(4)
QUANTITY_CODES = {"kdir": Q_KDIR, "lambda-max": Q_LAMBDA_MAX, "lambda-min": Q_LAMBDA_MIN, "anisotropy": Q_ANISOTROPY}
#: ``out_f`` (3, B): the bounds of the quantity over the box and its value at the centre (tables).
F_LO, F_HI, F_CENTRE = range(3)
#: ``out_b`` (2, B): the box may hold a feasible point; its centre is feasible.
B_KEEP, B_FEASIBLE_CENTRE = range(2)
#: ``out_g`` (2, B, m): the gradient enclosure's lower and upper ends.
G_LO, G_HI = range(2)
#: The row names of each output, in row order (for tests and readers).
FORM_F_ROWS = ("F_LO", "F_HI", "F_CENTRE")
FORM_B_ROWS = ("B_KEEP", "B_FEASIBLE_CENTRE")

_TWO_PI = 2.0 * np.pi


# -- small pieces ------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", _nrt=False)
def _widen(lo, hi):
    """A gradient enclosure widened by its round-off (1e-10 of its size), so that a true 0 stays inside."""
    slack = 1e-10 * mx(np.abs(lo), np.abs(hi))
    return lo - slack, hi + slack


@njit(cache=True, error_model="numpy", _nrt=False)
def _angle_range(x_lo, x_hi, y_lo, y_hi):
    """The range of ``atan2(y, x)`` over a rectangle that excludes the origin (``ok``).

    The rectangle is convex and misses the origin, so its angles span less than ``pi`` about the angle of its
    centre, and its corners attain the extremes.
    """
    ok = (x_lo > 0) or (x_hi < 0) or (y_lo > 0) or (y_hi < 0)
    centre = np.arctan2(0.5 * (y_lo + y_hi), 0.5 * (x_lo + x_hi))
    r0 = rel_angle(y_lo, x_lo, centre)
    r1 = rel_angle(y_hi, x_lo, centre)
    r2 = rel_angle(y_lo, x_hi, centre)
    r3 = rel_angle(y_hi, x_hi, centre)
    return ok, centre + mn(mn(r0, r1), mn(r2, r3)), centre + mx(mx(r0, r1), mx(r2, r3))


@njit(cache=True, error_model="numpy", _nrt=False)
def _eig(a, b, c):
    """``lambda_min, lambda_max`` of ``[[a, b], [b, c]]`` (mean minus and plus radius)."""
    mean = 0.5 * (a + c)
    rad = np.hypot(0.5 * (a - c), b)
    return mean - rad, mean + rad


@njit(cache=True, error_model="numpy", _nrt=False)
def _entries(P, W, k, geometric, Gc, out):
    """``(K11, K12, K22)`` at the spring stiffnesses ``k`` (S,), plus the geometric term at the centre."""
    for e in range(3):
        s = 0.0
        for j in range(k.size):
            s += k[j] * W[P, j, e]
        out[e] = s + Gc[e] if geometric else s


@njit(cache=True, error_model="numpy", _nrt=False)
def _taylor_form(P, mu0, mu1, mu2, W, basis, ty, geometric, Gc, Gu, r, g):
    r"""The second-order form of ``f = mu . (K11, K12, K22)`` over the box: per spring ``kappa_s(t) = a_s + b_s (t -
    t_s) + R_s`` on its feasible torques (``R_s`` within the curvature enclosure times ``(t - t_s)^2 / 2``, plus the
    tables' errors), so ``f = c_f + g . (z - c) + R`` with ``g`` the exact slope at the centre (into ``g`` (m,)).

    Returns
    -------
    lo, hi : float
        The bounds over the box (``c_f -+ sum_a |g_a| r_a`` plus ``R``'s interval).
    mid, rad : float
        ``c_f`` plus the middle of ``R``'s interval, and its half-width (a zonotope's centre and error generator).
    """
    tflag, tcn, tsl, trl, trh = ty
    S = tcn.size
    m = r.size
    const = 0.0
    rlo = 0.0
    rhi = 0.0
    for a in range(m):
        g[a] = 0.0
    for j in range(S):
        om = W[P, j, 0] * mu0 + W[P, j, 1] * mu1 + W[P, j, 2] * mu2
        const += om * tcn[j]
        x, y = weighted(trl[j], trh[j], om)
        rlo += x
        rhi += y
        for a in range(m):
            g[a] += om * tsl[j] * basis[P, j, a]
    if geometric:
        const += Gc[0] * mu0 + Gc[1] * mu1 + Gc[2] * mu2
        for a in range(m):
            g[a] += Gu[P, a, 0] * mu0 + Gu[P, a, 1] * mu1 + Gu[P, a, 2] * mu2
    spread = 0.0
    for a in range(m):
        spread += np.abs(g[a]) * r[a]
    # round-off of the sums: 1e-12 of their size
    slack = 1e-12 * (np.abs(const) + spread + np.abs(rlo) + np.abs(rhi))
    return (const - spread + rlo - slack, const + spread + rhi + slack, const + 0.5 * (rlo + rhi),
            0.5 * (rhi - rlo) + slack)


@njit(cache=True, error_model="numpy", _nrt=False)
def _second_order_data(P, cap_t, h_t, cells_t, soff, sp, log2, slopes, voff, joint, caps, tc, tr, kc, kerr, serr,
                       ty, tq):
    r"""Every spring's data for :func:`_taylor_form` on a box, into ``ty = (flag, a, b, R_lo, R_hi)``: on its
    feasible torques ``[t_lo, t_hi]`` (the box's range clipped to the capacity) about ``t_s``, the centre's torque
    clipped, ``kappa_s(t) = kc_s + b_s (t - t_s) + R_s`` with ``b_s`` the slope at ``t_s`` (``ty[2]``, set by the
    caller, with its error ``serr``) and ``R_s`` within ``[min(0, k''_lo), max(0, k''_hi)] D^2 / 2`` (Taylor,
    ``D = max(t_s - t_lo, t_hi - t_s)``) widened by the value's and the slope's errors (``kerr + serr D``); ``a_s =
    kc_s + b_s (t_c - t_s)`` so that ``t - t_s = B_s . (z - c) + t_c - t_s``.  ``flag`` is False where some spring's
    table has no curvature enclosure (not a closed-form law) or its range crosses the kink of an even ``kappa`` at 0.
    The quadratic models (:func:`_quadratic_isotropy_h`) read the same pieces apart, into ``tq = (k''_lo, k''_hi,
    error, offset)``: the curvature enclosure, ``kerr + serr D`` and ``t_c - t_s``.
    """
    tflag, tcn, tsl, trl, trh = ty
    tql, tqh, terr, toff = tq
    tflag[0] = True
    for j in range(tc.size):
        tb = joint[j]
        ta = mx(tc[j] - tr[j], -caps[j])
        tb_ = mn(tc[j] + tr[j], caps[j])
        tcc = mn(mx(tc[j], -caps[j]), caps[j])
        c2l, c2h, smooth = curvature_bounds(cap_t, h_t, cells_t, voff, soff, slopes, sp, log2, tb, ta, tb_)
        D = mx(tcc - ta, tb_ - tcc)
        if not (smooth and D >= 0.0):
            tflag[0] = False
            return
        kp = tsl[j]
        tcn[j] = kc[j] + kp * (tc[j] - tcc)
        e_ = kerr[j] + serr[j] * D
        trl[j] = mn(0.0, c2l) * 0.5 * D * D - e_
        trh[j] = mx(0.0, c2h) * 0.5 * D * D + e_
        tql[j] = c2l
        tqh[j] = c2h
        terr[j] = e_
        toff[j] = tc[j] - tcc


@njit(cache=True, error_model="numpy", _nrt=False)
def _tighten(P, mu0, mu1, mu2, W, basis, ty, geometric, Gc, Gu, r, tg, lo, hi):
    """``[lo, hi]`` intersected with the second-order form's bounds of ``mu . (K11, K12, K22)``."""
    t_lo, t_hi, _, _ = _taylor_form(P, mu0, mu1, mu2, W, basis, ty, geometric, Gc, Gu, r, tg)
    return mx(lo, t_lo), mn(hi, t_hi)


@njit(cache=True, error_model="numpy", _nrt=False)
def _form(P, mu0, mu1, mu2, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh):
    """Bounds and centre value of ``f = mu . (K11, K12, K22)`` over the box, and its gradient enclosure.

    Parameters
    ----------
    P : int
        The pose.
    mu0, mu1, mu2 : float
        ``mu``.
    W : ndarray, shape (N, S, 3)
        ``(a_1^2, a_1 a_2, a_2^2)`` of every spring's row ``a``.
    kc, kerr, klo, khi : ndarray, shape (S,)
        The centre's spring stiffnesses and their error; the stiffness enclosure over the box.
    dkl, dkh : ndarray, shape (S, m)
        The enclosure of ``d kappa_s / d z_a`` over the box.
    Gc : ndarray, shape (3,)
        The geometric term at the centre; ``Gu`` (N, m, 3) its rate along every coordinate.
    r : ndarray, shape (m,)
        The box's half-widths.
    gl, gh : ndarray, shape (m,)
        Out: the gradient enclosure.

    Returns
    -------
    lo, hi, fc, err : float
        The bounds, the centre's value from the tables and a bound of its error.
    """
    S = kc.size
    m = r.size
    fc = 0.0
    err = 0.0
    nat_lo = 0.0
    nat_hi = 0.0
    for a in range(m):
        gl[a] = 0.0
        gh[a] = 0.0
    for j in range(S):
        om = W[P, j, 0] * mu0 + W[P, j, 1] * mu1 + W[P, j, 2] * mu2  # the weight of spring j's stiffness
        fc += om * kc[j]
        err += np.abs(om) * kerr[j]
        x, y = weighted(klo[j], khi[j], om)
        nat_lo += x
        nat_hi += y
        for a in range(m):
            x, y = imul(dkl[j, a], dkh[j, a], om, om)
            gl[a] += x
            gh[a] += y
    if geometric:
        gc = Gc[0] * mu0 + Gc[1] * mu1 + Gc[2] * mu2
        fc = fc + gc
        wiggle = 0.0
        for a in range(m):
            gu = Gu[P, a, 0] * mu0 + Gu[P, a, 1] * mu1 + Gu[P, a, 2] * mu2
            wiggle += r[a] * np.abs(gu)
            gl[a] += gu
            gh[a] += gu
        nat_lo = nat_lo + gc - wiggle
        nat_hi = nat_hi + gc + wiggle
    spread = 0.0
    for a in range(m):
        spread += mx(np.abs(gl[a]), np.abs(gh[a])) * r[a]
    spread += err
    return mx(nat_lo, fc - spread), mn(nat_hi, fc + spread), fc, err


@njit(cache=True, error_model="numpy", _nrt=False)
def _w_sector(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, ty, tg):
    """The range of the angle of ``w`` (that of ``(K11 - K22, 2 K12)``) over the box, from the two forms'
    enclosures (the second-order forms' too where ``ty[0]``) and :func:`_angle_range`, widened by the round-off of
    ``atan2``: ``(ok, a_lo, a_hi)``, ``ok`` False where the rectangle may hold 0."""
    x_lo, x_hi = _form(P, 1.0, 0.0, -1.0, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)[:2]
    y_lo, y_hi = _form(P, 0.0, 2.0, 0.0, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)[:2]
    if ty[0][0]:
        x_lo, x_hi = _tighten(P, 1.0, 0.0, -1.0, W, basis, ty, geometric, Gc, Gu, r, tg, x_lo, x_hi)
        y_lo, y_hi = _tighten(P, 0.0, 2.0, 0.0, W, basis, ty, geometric, Gc, Gu, r, tg, y_lo, y_hi)
    ok, a_lo, a_hi = _angle_range(x_lo, x_hi, y_lo, y_hi)
    return ok, a_lo - 1e-12, a_hi + 1e-12  # the round-off of atan2


@njit(cache=True, error_model="numpy", _nrt=False)
def _target_ratio(target, raise_):
    """``t = |w| / mu`` at the anisotropy ``target`` (``(R - 1) / (R + 1)``), raised (``raise_``) or lowered by
    ``1e-13`` relative, so that a bound at it passes the target after its own round-off margins."""
    return (target - 1.0) / (target + 1.0) * (1.0 + 1e-13 if raise_ else 1.0 - 1e-13)


@njit(cache=True, error_model="numpy", _nrt=False)
def _ratio_of(t):
    """The anisotropy ``(1 + t) / (1 - t)`` at ``t = |w| / mu`` (``+inf`` from ``t >= 1``: no definite ``K_x``)."""
    return (1.0 + t) / (1.0 - t) if t < 1.0 else np.inf


#: Evaluations of the angle of ``u`` in :func:`_quadratic_isotropy_h` after the centre's (a safeguarded secant search
#: on the derivative): every angle gives a valid bound.  On 4R^RR's searched boxes 8 bisection steps came within 1e-6
#: of the best of 1441 angles on nine boxes in ten; with these 8 secant steps the search of its interior minima (400
#: poses, before the bounds took the search's target) took 34,104 boxes, with 5 of them 35,802, with 8 bisection steps
#: 33,592; in the search most boxes stop sooner, at their target.
_QUADRATIC_STEPS = 8
#: Columns of the quadratic models' per-spring data (:func:`_quadratic_data`), then the curvature and the error's
#: rate in ``c_s`` that the last model took (:func:`_quadratic_model`).
_QV0, _QV1, _QV2, _QA, _QKP, _QO, _QE, _QLO, _QHI, _QK, _QS = range(11)
_QCOLS = 11


@njit(cache=True, error_model="numpy", _nrt=False)
def _box_quadratic_min(const, g, H, r, at):
    r"""The least value of ``const + g . d + d^T H d / 2`` over the box ``|d_a| <= r_a`` (``m = 1`` or ``2``), and a
    point that attains it (into ``at``): the least over the corners, the edges' own minima and the interior's
    stationary point (the global minimum of a quadratic over a box is a stationary point on a face on which it is
    convex: these cover every face).  Where ``H`` is positive definite but so ill-conditioned (``det H <= 1e-10
    H_00 H_11``) that the stationary point's round-off may matter, the interior takes the bound ``const - sum |g_a|
    r_a`` instead (``d^T H d >= 0``), which holds wherever the point lies."""
    m = r.size
    best = np.inf
    if m == 1:
        for k in range(3):
            if k < 2:
                d0 = -r[0] if k == 0 else r[0]
            elif H[0, 0] > 0.0:
                d0 = mn(mx(-g[0] / H[0, 0], -r[0]), r[0])
            else:
                continue
            v = const + g[0] * d0 + 0.5 * H[0, 0] * d0 * d0
            if v < best:
                best = v
                at[0] = d0
        return best
    for k in range(4):
        d0 = -r[0] if k & 1 else r[0]
        d1 = -r[1] if k & 2 else r[1]
        v = const + g[0] * d0 + g[1] * d1 + 0.5 * (H[0, 0] * d0 * d0 + 2.0 * H[0, 1] * d0 * d1 + H[1, 1] * d1 * d1)
        if v < best:
            best = v
            at[0] = d0
            at[1] = d1
    for a in range(2):
        o = 1 - a
        hoo = H[o, o]
        if not (hoo > 0.0):
            continue  # concave or flat along the edge: its least values are at its corners
        for k in range(2):
            da = -r[a] if k == 0 else r[a]
            lin = g[o] + H[a, o] * da
            x = mn(mx(-lin / hoo, -r[o]), r[o])
            v = const + lin * x + 0.5 * hoo * x * x + g[a] * da + 0.5 * H[a, a] * da * da
            if v < best:
                best = v
                at[a] = da
                at[o] = x
    det = H[0, 0] * H[1, 1] - H[0, 1] * H[0, 1]
    if H[0, 0] > 0.0 and det > 0.0:
        if det > 1e-10 * H[0, 0] * H[1, 1]:
            x0 = -(H[1, 1] * g[0] - H[0, 1] * g[1]) / det
            x1 = -(H[0, 0] * g[1] - H[0, 1] * g[0]) / det
            if np.abs(x0) <= r[0] and np.abs(x1) <= r[1]:
                v = const + g[0] * x0 + g[1] * x1 + 0.5 * (H[0, 0] * x0 * x0 + 2.0 * H[0, 1] * x0 * x1
                                                           + H[1, 1] * x1 * x1)
                if v < best:
                    best = v
                    at[0] = x0
                    at[1] = x1
        else:
            v = const - np.abs(g[0]) * r[0] - np.abs(g[1]) * r[1]
            if v < best:
                best = v
                at[0] = 0.0
                at[1] = 0.0
    return best


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_data(P, W, kc, ty, tq, qv):
    """Every spring's data of the quadratic models on the box into ``qv`` (S, :data:`_QCOLS`): its ``(w, mu)``
    direction ``v = ((W_0 - W_2) / 2, W_1, (W_0 + W_2) / 2)``, ``kc + b o``, the slope ``b``, the offset ``o = t_c -
    t_s``, the error and the curvature enclosure (from :func:`_second_order_data`)."""
    tsl = ty[2]
    tql, tqh, terr, toff = tq
    for j in range(kc.size):
        qv[j, _QV0] = 0.5 * (W[P, j, 0] - W[P, j, 2])
        qv[j, _QV1] = W[P, j, 1]
        qv[j, _QV2] = 0.5 * (W[P, j, 0] + W[P, j, 2])
        qv[j, _QA] = kc[j] + tsl[j] * toff[j]
        qv[j, _QKP] = tsl[j]
        qv[j, _QO] = toff[j]
        qv[j, _QE] = terr[j]
        qv[j, _QLO] = tql[j]
        qv[j, _QHI] = tqh[j]


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_scale(P, kc, basis, qv, geometric, Gc, Gu, r, t):
    """The size of the quadratic models' terms of ``u . w - t mu`` over the box (``|u| <= 1``), for their round-off
    margin: per spring ``(|v_1| + |v_2| + |t| |v_3|)`` times its model's largest term, plus the geometric term's."""
    m = r.size
    scale = 0.0
    for j in range(kc.size):
        T = np.abs(qv[j, _QO])
        for a in range(m):
            T += np.abs(basis[P, j, a]) * r[a]
        scale += (np.abs(qv[j, _QV0]) + np.abs(qv[j, _QV1]) + np.abs(t) * np.abs(qv[j, _QV2])) * (
            np.abs(kc[j]) + np.abs(qv[j, _QKP]) * T + 0.5 * mx(np.abs(qv[j, _QLO]), np.abs(qv[j, _QHI])) * T * T
            + qv[j, _QE])
    if geometric:
        scale += np.abs(Gc[0]) + np.abs(Gc[1]) + np.abs(Gc[2])
        for a in range(m):
            scale += r[a] * (np.abs(Gu[P, a, 0]) + np.abs(Gu[P, a, 1]) + np.abs(Gu[P, a, 2]))
    return scale


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_model(u0, u1, t, upper, P, qv, basis, geometric, Gc, Gu, m, g, H):
    r"""The quadratic model in ``z - c`` of ``u . w - t mu`` over the box for ``u = (u0, u1)`` (any length): its
    constant (returned), gradient (into ``g``) and Hessian (into ``H``).  The lower model (``upper`` False) takes
    every ``c_s kappa''`` at the end of its curvature enclosure that its sign asks for from below and subtracts
    the errors, the upper one the other ends and adds them (:func:`_quadratic_isotropy_h`,
    :func:`_quadratic_isotropy_hi`).  Every spring's curvature taken and the rate of its error term in ``c_s``
    (``+-err_s``) go to ``qv``'s columns ``_QK`` and ``_QS``."""
    const = 0.0
    g0 = 0.0
    g1 = 0.0
    h00 = 0.0
    h01 = 0.0
    h11 = 0.0
    for j in range(qv.shape[0]):
        cj = u0 * qv[j, _QV0] + u1 * qv[j, _QV1] - t * qv[j, _QV2]
        # c_j kappa''(xi) >= c_j kq (lower) or <= (upper) whatever xi in the enclosure
        kq = qv[j, _QHI if upper else _QLO] if cj >= 0.0 else qv[j, _QLO if upper else _QHI]
        qv[j, _QK] = kq
        qv[j, _QS] = (qv[j, _QE] if upper else -qv[j, _QE]) if cj >= 0.0 else (-qv[j, _QE] if upper else qv[j, _QE])
        gam = cj * kq
        o = qv[j, _QO]
        err = np.abs(cj) * qv[j, _QE]
        const += cj * qv[j, _QA] + 0.5 * gam * o * o + (err if upper else -err)
        lin = cj * qv[j, _QKP] + gam * o
        b0 = basis[P, j, 0]
        g0 += lin * b0
        h00 += gam * b0 * b0
        if m == 2:
            b1 = basis[P, j, 1]
            g1 += lin * b1
            h01 += gam * b0 * b1
            h11 += gam * b1 * b1
    if geometric:
        const += u0 * 0.5 * (Gc[0] - Gc[2]) + u1 * Gc[1] - t * 0.5 * (Gc[0] + Gc[2])
        g0 += u0 * 0.5 * (Gu[P, 0, 0] - Gu[P, 0, 2]) + u1 * Gu[P, 0, 1] - t * 0.5 * (Gu[P, 0, 0] + Gu[P, 0, 2])
        if m == 2:
            g1 += u0 * 0.5 * (Gu[P, 1, 0] - Gu[P, 1, 2]) + u1 * Gu[P, 1, 1] - t * 0.5 * (Gu[P, 1, 0] + Gu[P, 1, 2])
    g[0] = g0
    H[0, 0] = h00
    if m == 2:
        g[1] = g1
        H[0, 1] = h01
        H[1, 0] = h01
        H[1, 1] = h11
    return const


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_h_at(alpha, P, qv, basis, geometric, Gc, Gu, r, t_c, g, H, at):
    r"""``psi(u) = min over the box of Q_u``, the quadratic model of ``u . w - t_c mu`` for ``u = (cos alpha, sin
    alpha)`` (:func:`_quadratic_isotropy_h`), its derivative in ``alpha`` (Danskin: ``u' . w_e`` at the minimiser
    ``at``, ``w_e`` the model's ``w`` there with every spring's curvature and error at the ends ``Q_u`` took) and the
    angle of ``w_e`` (where ``psi``'s derivative would vanish)."""
    S = qv.shape[0]
    m = r.size
    u0 = np.cos(alpha)
    u1 = np.sin(alpha)
    const = _quadratic_model(u0, u1, t_c, False, P, qv, basis, geometric, Gc, Gu, m, g, H)
    val = _box_quadratic_min(const, g, H, r, at)
    # w_e at the minimiser: the derivative of psi along the circle
    we0 = 0.0
    we1 = 0.0
    for j in range(S):
        d = basis[P, j, 0] * at[0]
        if m == 2:
            d += basis[P, j, 1] * at[1]
        t = qv[j, _QO] + d
        ke = qv[j, _QA] + qv[j, _QKP] * d + 0.5 * qv[j, _QK] * t * t + qv[j, _QS]
        we0 += ke * qv[j, _QV0]
        we1 += ke * qv[j, _QV1]
    if geometric:
        we0 += 0.5 * (Gc[0] - Gc[2])
        we1 += Gc[1]
        for a in range(m):
            we0 += at[a] * 0.5 * (Gu[P, a, 0] - Gu[P, a, 2])
            we1 += at[a] * Gu[P, a, 1]
    return val, -u1 * we0 + u0 * we1, np.arctan2(we1, we0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_ceiling(P, qv, basis, geometric, Gc, Gu, t_c, at):
    r"""An upper bound of every angle's bound in :func:`_quadratic_isotropy_h`: at any fixed point ``z`` of the box
    (``at``, the centre's direction's minimiser), ``psi(u) <= Q_u(z) <= u . w_m(z) - t_c mu_m(z) <= |w_m(z)| - t_c
    mu_m(z)``, with every spring's model at the middle of its curvature enclosure (``min(c k''_lo, c k''_hi) <= c
    (k''_lo + k''_hi) / 2``, and the errors only lower ``Q_u``)."""
    m = at.size
    w0 = 0.0
    w1 = 0.0
    mu = 0.0
    for j in range(qv.shape[0]):
        d = 0.0
        for a in range(m):
            d += basis[P, j, a] * at[a]
        t = qv[j, _QO] + d
        km = qv[j, _QA] + qv[j, _QKP] * d + 0.25 * (qv[j, _QLO] + qv[j, _QHI]) * t * t
        w0 += km * qv[j, _QV0]
        w1 += km * qv[j, _QV1]
        mu += km * qv[j, _QV2]
    if geometric:
        e0 = Gc[0]
        e1 = Gc[1]
        e2 = Gc[2]
        for a in range(m):
            e0 += at[a] * Gu[P, a, 0]
            e1 += at[a] * Gu[P, a, 1]
            e2 += at[a] * Gu[P, a, 2]
        w0 += 0.5 * (e0 - e2)
        w1 += e1
        mu += 0.5 * (e0 + e2)
    return np.hypot(w0, w1) - t_c * mu


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_isotropy_h(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, t_c, g, H, at, qv, goal):
    r"""A lower bound of ``|w| - t_c mu`` over the box from quadratic models (SPEC section 11, "Second-order forms"),
    for ``m <= 2`` where every spring has a curvature enclosure (``ty[0]``); ``-inf`` otherwise.

    Per spring ``kappa_s(t) >= kc_s + b_s (t - t_s) + kappa''(xi) (t - t_s)^2 / 2 - err_s`` with ``t - t_s = B_s . (z
    - c) + o_s`` (:func:`_second_order_data`), so for a unit ``u``, ``|w| - t_c mu >= u . w - t_c mu = sum_s c_s
    kappa_s (+ the geometric term's affine part) >= Q_u(z)``, a quadratic in ``z`` whose curvature takes every
    ``c_s kappa''`` at the end of its enclosure that its sign asks for, least over the box exactly
    (:func:`_box_quadratic_min`).  Unlike the zonotope's, these models keep each spring's remainder tied to its own
    torque and to ``(w, mu)`` together, so the bound is exact to second order over the whole box: on the coarse
    boxes of a flat valley of the anisotropy it is several times tighter.  ``u`` starts at the centre's direction
    and takes :data:`_QUADRATIC_STEPS` more angles, secant steps on the derivative within a bracket that holds the
    directions of the corners' linear models (bisection where a step would leave it); each angle gives a valid
    bound, the best is kept, less ``1e-12`` of the terms' size for round-off.  The search stops once the bound
    reaches ``goal`` (the search's threshold for dropping the box, :func:`form_box_bounds`' ``target``; NaN:
    none), or at once where no angle can (:func:`_quadratic_ceiling`): more would not change what the search does.
    ``g`` (m,), ``H`` (m, m), ``at`` (m,) and ``qv`` (S, :data:`_QCOLS`) are scratch.
    """
    m = r.size
    if not ty[0][0] or m > 2:
        return -np.inf
    _quadratic_data(P, W, kc, ty, tq, qv)
    S = kc.size
    wc0 = 0.0
    wc1 = 0.0
    for j in range(S):
        wc0 += kc[j] * qv[j, _QV0]
        wc1 += kc[j] * qv[j, _QV1]
    if geometric:
        wc0 += 0.5 * (Gc[0] - Gc[2])
        wc1 += Gc[1]
    scale = _quadratic_scale(P, kc, basis, qv, geometric, Gc, Gu, r, t_c)
    if not np.isfinite(scale):
        return -np.inf
    slack = 1e-12 * scale
    centre = np.arctan2(wc1, wc0)
    best, slope, nxt = _quadratic_h_at(centre, P, qv, basis, geometric, Gc, Gu, r, t_c, g, H, at)
    if best - slack >= goal:
        return best - slack
    if _quadratic_ceiling(P, qv, basis, geometric, Gc, Gu, t_c, at) < goal:
        return best - slack  # no angle can reach the goal: the search splits the box whatever this bound
    # the bracket: the directions of w at the box's corners by its linear models, about the centre's, widened
    spread = 0.0
    for k in range(1 << m):
        x0 = wc0
        x1 = wc1
        for j in range(S):
            tj = 0.0
            for a in range(m):
                tj += basis[P, j, a] * (-r[a] if (k >> a) & 1 else r[a])
            x0 += qv[j, _QKP] * tj * qv[j, _QV0]
            x1 += qv[j, _QKP] * tj * qv[j, _QV1]
        if geometric:
            for a in range(m):
                da = -r[a] if (k >> a) & 1 else r[a]
                x0 += da * 0.5 * (Gu[P, a, 0] - Gu[P, a, 2])
                x1 += da * Gu[P, a, 1]
        spread = mx(spread, np.abs(rel_angle(x1, x0, centre)))
    half = mn(0.5 * np.pi, 1.5 * spread + 1e-3)
    # psi is concave in u: along the arc its derivative falls through 0 once near the best angle.  The bracket
    # [a_lo, a_hi] has slope > 0 at a_lo and < 0 at a_hi where known (s_lo, s_hi; NaN: an end not evaluated)
    if slope > 0.0:
        a_lo, s_lo, a_hi, s_hi = centre, slope, centre + half, np.nan
    else:
        a_lo, s_lo, a_hi, s_hi = centre - half, np.nan, centre, slope
    # the first step: towards the direction of w_e at the minimiser (where the derivative would vanish)
    trial = centre + rel_angle(np.sin(nxt), np.cos(nxt), centre)
    for _ in range(_QUADRATIC_STEPS):
        if not (trial > a_lo and trial < a_hi):
            trial = 0.5 * (a_lo + a_hi)
        val, slope, nxt = _quadratic_h_at(trial, P, qv, basis, geometric, Gc, Gu, r, t_c, g, H, at)
        best = mx(best, val)
        if best - slack >= goal:
            break
        if slope > 0.0:
            a_lo, s_lo = trial, slope
        else:
            a_hi, s_hi = trial, slope
        if np.isfinite(s_lo) and np.isfinite(s_hi) and s_lo > s_hi:
            trial = a_lo + (a_hi - a_lo) * s_lo / (s_lo - s_hi)  # the secant's zero of the derivative
        else:
            trial = a_lo + rel_angle(np.sin(nxt), np.cos(nxt), a_lo) if slope > 0.0 else \
                a_hi + rel_angle(np.sin(nxt), np.cos(nxt), a_hi)
    return best - slack


#: The widest angle of ``u``'s sub-sectors in :func:`_quadratic_isotropy_hi` (radians): on each ``|w| <= u . w`` with
#: ``|u| = 1 / cos(half its width)``, which loses at most ``1 - cos 0.02 = 2e-4`` of ``|w|``.
_SECTOR_WIDTH = 0.04
#: At most this many sub-sectors (a wider sector's loses more).
_MAX_SECTORS = 12


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic_isotropy_hi(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, t, a_lo, a_hi, g, H, at, qv, goal):
    r"""An upper bound of ``|w| - t mu`` over the box from quadratic models (SPEC section 11, "Quadratic models"),
    where ``w``'s angle lies in ``[a_lo, a_hi]`` (less than a half turn) over the box; ``+inf`` where they do not
    apply (``m > 2``, a spring without a curvature enclosure).

    The sector is cut into ``n`` equal ones (:data:`_SECTOR_WIDTH`); a ``w`` in sub-sector ``j`` (half-width
    ``beta``, middle direction ``n_j``) has ``|w| = n_j . w / cos(angle to n_j) <= u_j . w`` with ``u_j = n_j / cos
    beta``, so ``|w| - t mu <= max_j (u_j . w - t mu)`` everywhere on the box, and each term is at most the largest
    value over the box of ``Q^+_{u_j}``, the upper quadratic model (every ``c_s kappa''`` at the end of its
    enclosure that its sign asks for, the errors added), found exactly (:func:`_box_quadratic_min` of its
    negative).  It stops at the first sub-sector above ``goal`` (the search's threshold; NaN: none), where the box
    is split whatever this bound.  ``g``, ``H``, ``at``, ``qv`` are scratch as in :func:`_quadratic_isotropy_h`.
    """
    m = r.size
    if not ty[0][0] or m > 2:
        return np.inf
    _quadratic_data(P, W, kc, ty, tq, qv)
    scale = _quadratic_scale(P, kc, basis, qv, geometric, Gc, Gu, r, t)
    if not np.isfinite(scale):
        return np.inf
    # the sectors' widths are a function of the sector alone (not of a round-off's side of a ceiling)
    width = a_hi - a_lo
    n = int(np.ceil(width / _SECTOR_WIDTH))
    n = 1 if n < 1 else (_MAX_SECTORS if n > _MAX_SECTORS else n)
    step = width / n
    stretch = 1.0 / np.cos(0.5 * step)
    top = -np.inf
    for k in range(n):
        alpha = a_lo + (k + 0.5) * step
        u0 = np.cos(alpha) * stretch
        u1 = np.sin(alpha) * stretch
        # the upper model's largest value: the least of its negative (negation is exact)
        const = -_quadratic_model(u0, u1, t, True, P, qv, basis, geometric, Gc, Gu, m, g, H)
        for a in range(m):
            g[a] = -g[a]
            for c_ in range(m):
                H[a, c_] = -H[a, c_]
        top = mx(top, -_box_quadratic_min(const, g, H, r, at))
        if top + 1e-12 * scale * stretch > goal:
            break
    return top + 1e-12 * scale * stretch


@njit(cache=True, error_model="numpy", _nrt=False)
def _isotropy_upper(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, ty, tg, tq, qg, qH, qat,
                    qv, target):
    r"""An upper bound of the anisotropy over the box from the quadratic models (:func:`_quadratic_isotropy_hi`):
    ``r = (1 + t) / (1 - t)``, ``t = |w| / mu``; with ``|w| - t_0 mu <= h`` on the box, ``t <= t_0 + h / mu_lo`` (``h
    >= 0``) or ``t_0 + h / mu_hi``.  ``t_0`` is the target's ratio (a hair below it, so that a bound that passes
    below it stays there after the round-off margins) where the search passes its threshold ``target`` (NaN:
    none), else the centre's.  The sector of ``w``'s angle comes from the enclosures of ``K_11 - K_22`` and ``2
    K_12`` (their rectangle must miss 0, and span less than ``0.9 pi``); ``mu``'s from its form.  ``+inf`` where
    any of this fails."""
    ok, a_lo, a_hi = _w_sector(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, ty, tg)
    if not ok or not (a_hi - a_lo < 0.9 * np.pi):
        return np.inf
    mu_lo, mu_hi, mu_c, _ = _form(P, 0.5, 0.0, 0.5, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)
    mu_lo, mu_hi = _tighten(P, 0.5, 0.0, 0.5, W, basis, ty, geometric, Gc, Gu, r, tg, mu_lo, mu_hi)
    if not (mu_lo > 0):
        return np.inf
    targeted = target > 1.0 and np.isfinite(target)
    if targeted:
        t0 = _target_ratio(target, False)
        goal = -4e-12 * t0 * mu_hi
    else:
        wc0 = 0.0
        wc1 = 0.0
        for j in range(kc.size):
            wc0 += kc[j] * 0.5 * (W[P, j, 0] - W[P, j, 2])
            wc1 += kc[j] * W[P, j, 1]
        if geometric:
            wc0 += 0.5 * (Gc[0] - Gc[2])
            wc1 += Gc[1]
        t0 = np.hypot(wc0, wc1) / mu_c if mu_c > 0 else 1.0
        goal = np.nan
    if not (t0 < 1.0):
        return np.inf
    h = _quadratic_isotropy_hi(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, t0, a_lo, a_hi, qg, qH, qat, qv, goal)
    if targeted and h > goal:
        return np.inf  # short of the target: the box is split whatever this bound
    t_hi = t0 + (h / mu_lo if h >= 0 else h / mu_hi)
    return _ratio_of(t_hi + 1e-12 * np.abs(t_hi))


@njit(cache=True, error_model="numpy", _nrt=False)
def _model_parts(u0, u1, t, upper, P, qv, basis, geometric, Gc, Gu, r, g, H):
    """One quadratic model of ``u . w - t mu`` (:func:`_quadratic_model`, lower or ``upper``): its constant, its
    gradient ``(g0, g1)`` and the largest size of its curvature term over the box, ``sum |H_ab| r_a r_b / 2``."""
    m = r.size
    const = _quadratic_model(u0, u1, t, upper, P, qv, basis, geometric, Gc, Gu, m, g, H)
    curv = np.abs(H[0, 0]) * r[0] * r[0]
    if m == 2:
        curv += 2.0 * np.abs(H[0, 1]) * r[0] * r[1] + np.abs(H[1, 1]) * r[1] * r[1]
    return const, g[0], g[1] if m == 2 else 0.0, 0.5 * curv


@njit(cache=True, error_model="numpy", _nrt=False)
def _model_linear_part(u0, u1, t, P, qv, basis, geometric, Gc, Gu, r, g, H):
    r"""The mean of the lower and upper quadratic models of ``u . w - t mu`` (:func:`_quadratic_model`) without
    their curvature: ``(const, g0, g1)``, and ``R``, the largest distance of either model from that affine part
    over the box, so that ``u . w - t mu`` lies within ``R`` of it everywhere on the box."""
    cl, gl0, gl1, hl = _model_parts(u0, u1, t, False, P, qv, basis, geometric, Gc, Gu, r, g, H)
    cu, gu0, gu1, hu = _model_parts(u0, u1, t, True, P, qv, basis, geometric, Gc, Gu, r, g, H)
    R = 0.5 * (cu - cl) + 0.5 * np.abs(gu0 - gl0) * r[0] + mx(hl, hu)
    if r.size == 2:
        R += 0.5 * np.abs(gu1 - gl1) * r[1]
    return 0.5 * (cl + cu), 0.5 * (gl0 + gu0), 0.5 * (gl1 + gu1), R


@njit(cache=True, error_model="numpy", _nrt=False)
def _lambda_min_quadratic(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, v0, v1, gap_lo, g, H, at, qv):
    r"""A lower bound of ``lambda_min`` over the box, exact to second order (SPEC section 11, "Quadratic models of
    ``lambda_min``"), for ``m <= 2`` where every spring has a curvature enclosure (``ty[0]``); ``-inf`` otherwise.

    With ``v = (v0, v1)`` the centre's top eigenvector, ``w`` the other, ``s = w^T K w``, ``q = v^T K w`` and
    ``p - s >= gap_lo > 0`` on the box, ``lambda_min >= s - q^2 / (p - s) >= s - q^2 / gap_lo``.  ``s`` is bounded
    below by its lower quadratic model (:func:`_quadratic_model`), and ``q`` lies within ``R`` of the mean ``q_l``
    of its two models' linear parts, so ``q^2 <= q_l^2 + 2 R max|q_l| + R^2``: the bound is the least value over
    the box (:func:`_box_quadratic_min`) of the quadratic ``s_lo(z) - q_l(z)^2 / gap_lo`` less ``(2 R max|q_l| +
    R^2) / gap_lo`` and a round-off margin.  Where the decoupled ``s_lo - max q^2 / (p - s)_lo`` loses the first
    order of ``q`` times itself (second order), this loses only the product of ``q``'s remainder and its linear
    part, and ``gap_lo``'s first-order spread times ``q^2`` (third order).  ``g``, ``H``, ``at`` and ``qv`` are
    scratch as in :func:`_quadratic_isotropy_h`."""
    m = r.size
    if not ty[0][0] or m > 2 or not (gap_lo > 0.0):
        return -np.inf
    _quadratic_data(P, W, kc, ty, tq, qv)
    w0 = -v1
    w1 = v0
    # a form M . (K11, K12, K22) is u . w - t mu with u = (M0 - M2, M1), t = -(M0 + M2)
    s0, s1, s2 = w0 * w0, 2.0 * w0 * w1, w1 * w1
    q0, q1, q2 = v0 * w0, v0 * w1 + v1 * w0, v1 * w1
    # q within R of the mean affine part q_l of its two models
    qc, qg0, qg1, R = _model_linear_part(q0 - q2, q1, -(q0 + q2), P, qv, basis, geometric, Gc, Gu, r, g, H)
    qmax = np.abs(qc) + np.abs(qg0) * r[0]
    if m == 2:
        qmax += np.abs(qg1) * r[1]
    if not (np.isfinite(R) and np.isfinite(qmax)):
        return -np.inf
    cs = _quadratic_model(s0 - s2, s1, -(s0 + s2), False, P, qv, basis, geometric, Gc, Gu, m, g, H)
    inv = 1.0 / gap_lo
    const = cs - inv * (qc * qc + 2.0 * R * qmax + R * R)
    g[0] -= 2.0 * inv * qc * qg0
    H[0, 0] -= 2.0 * inv * qg0 * qg0
    if m == 2:
        g[1] -= 2.0 * inv * qc * qg1
        H[0, 1] -= 2.0 * inv * qg0 * qg1
        H[1, 0] = H[0, 1]
        H[1, 1] -= 2.0 * inv * qg1 * qg1
    # round-off: 1e-12 of the terms' size (s's models and q^2 / gap_lo)
    scale = _quadratic_scale(P, kc, basis, qv, geometric, Gc, Gu, r, 1.0) + inv * (qmax + R) * (qmax + R)
    if not np.isfinite(scale):
        return -np.inf
    return _box_quadratic_min(const, g, H, r, at) - 1e-12 * scale


@njit(cache=True, error_model="numpy", _nrt=False)
def _lambda_min_models(target, f_lo, P, cap_t, h_t, cells_t, soff, sp, log2, slopes, voff, joint, caps, tc, tr, W, kc,
                       kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, tse, ty, tg, tq, qg, qH, qat,
                       qv, v0, v1, gap_lo):
    r"""``lambda_min``'s lower bound from the quadratic models, in its minimum's search (with its threshold
    ``target``): first the models of ``s`` and ``q`` together (:func:`_lambda_min_quadratic`, with the centre's top
    eigenvector ``(v0, v1)`` and ``gap_lo <= p - s`` on the box); where that falls short of the target, ``lambda_min
    = mu - |w| = -(|w| - 1 mu)``, so the sub-sectors' upper models of ``|w| - t mu`` at ``t = 1``
    (:func:`_quadratic_isotropy_hi`) bound it from below, used only where every sub-sector passes the target.
    Returns ``f_lo``, tightened where that applies (every spring with a curvature enclosure; the sub-sectors also
    need ``w``'s sector)."""
    _second_order_data(P, cap_t, h_t, cells_t, soff, sp, log2, slopes, voff, joint, caps, tc, tr, kc, kerr, tse, ty,
                       tq)
    if not ty[0][0]:
        return f_lo
    f_lo = mx(f_lo, _lambda_min_quadratic(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, v0, v1, gap_lo, qg, qH, qat,
                                          qv))
    if f_lo >= target:
        return f_lo
    ok, a_lo, a_hi = _w_sector(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, ty, tg)
    if not ok or not (a_hi - a_lo < 0.9 * np.pi):
        return f_lo
    goal = -target  # the value of |w| - mu at which lambda_min reaches the target
    h = _quadratic_isotropy_hi(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, 1.0, a_lo, a_hi, qg, qH, qat, qv, goal)
    if h > goal:
        return f_lo  # stopped at a sub-sector short of the target: no bound
    return mx(f_lo, -h)


@njit(cache=True, error_model="numpy", _nrt=False)
def _isotropy_lower(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, gm, eps, gw, gmu, basis, ty,
                    tg, tq, qg, qH, qat, qv, target, h_models):
    r"""A lower bound of the anisotropy over the box from a zonotope of ``(w, mu)``, ``w = ((K11 - K22) / 2, K12)``,
    ``mu = (K11 + K22) / 2`` (SPEC section 11; ``_zonotope_isotropy_lower`` of the NumPy reference).

    ``gm`` (3, m), ``eps`` (3,), ``gw`` (2, m + 2), ``gmu`` (m + 2,) are scratch; so are ``qg`` (m,), ``qH`` (m, m),
    ``qat`` (m,) and ``qv`` (S, 9) of the quadratic models' bound (:func:`_quadratic_isotropy_h`), whose lower bound
    of ``|w| - t_c mu`` the zonotope's is compared with (the larger kept).  With ``target`` (the search's threshold
    for dropping the box; NaN: none) the caller has taken the models at the target's ratio first
    (:func:`form_box_bounds`), and ``h_models`` is their bound, short of the target (``-inf``: none).
    """
    m = r.size
    n = m + 2
    centre0 = 0.0
    centre1 = 0.0
    centre2 = 0.0
    mu_lo = 0.0
    mu_hi = 0.0
    for i in range(3):
        if i == 0:
            lo_, hi_, fc, err = _form(P, 0.5, 0.0, -0.5, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)
            centre0 = fc
        elif i == 1:
            lo_, hi_, fc, err = _form(P, 0.0, 1.0, 0.0, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)
            centre1 = fc
        else:
            lo_, hi_, fc, err = _form(P, 0.5, 0.0, 0.5, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh)
            centre2 = fc
            mu_lo = lo_
            mu_hi = hi_
        rad = 0.0
        for a in range(m):
            gm[i, a] = 0.5 * (gl[a] + gh[a])
            rad += 0.5 * (gh[a] - gl[a]) * r[a]
        eps[i] = err + rad
        if ty[0][0]:
            # the second-order form's zonotope: the exact slopes at the centre and the remainder's interval
            mu_i = (0.5, 0.0, 0.5) if i == 2 else ((0.5, 0.0, -0.5) if i == 0 else (0.0, 1.0, 0.0))
            t_lo, t_hi, mid, rad2 = _taylor_form(P, mu_i[0], mu_i[1], mu_i[2], W, basis, ty, geometric, Gc, Gu, r, tg)
            if i == 2:
                mu_lo = mx(mu_lo, t_lo)
                mu_hi = mn(mu_hi, t_hi)
            if rad2 < eps[i]:
                for a in range(m):
                    gm[i, a] = tg[a]
                eps[i] = rad2
                if i == 0:
                    centre0 = mid
                elif i == 1:
                    centre1 = mid
                else:
                    centre2 = mid
    # the generators of the w plane: gm r per coordinate, then the errors of w_1 and w_2 (mu's own error
    # generator has no w part); gmu: their mu parts
    for j in range(n):
        if j < m:
            gw[0, j] = gm[0, j] * r[j]
            gw[1, j] = gm[1, j] * r[j]
            gmu[j] = gm[2, j] * r[j]
        else:
            gw[0, j] = eps[0] if j == m else 0.0
            gw[1, j] = eps[1] if j == m + 1 else 0.0
            gmu[j] = 0.0
    t_c = np.hypot(centre0, centre1) / (centre2 if centre2 > 0 else 1.0)
    # with a target R the bounds below are taken at its t = (R - 1) / (R + 1) (a hair above it, so that the bound
    # passes R after its round-off margins): where |w| - t mu >= 0 on the box is the drop itself, and no
    # linearisation about the centre's ratio loses to mu's variation over the box
    targeted = target > 1.0 and np.isfinite(target)
    if targeted:
        t_c = _target_ratio(target, True)
    models = ty[0][0] and m <= 2 and mu_lo > 0 and t_c < 1.0
    best = -np.inf
    # candidate directions: the centre, the generators' normals, the vertices of the w zonotope
    n_cand = 1 + n + (1 << n)
    for q in range(n_cand):
        if q == 0:
            u0 = centre0
            u1 = centre1
        elif q <= n:
            u0 = -gw[1, q - 1]
            u1 = gw[0, q - 1]
        else:
            bits = q - 1 - n
            u0 = centre0
            u1 = centre1
            for j in range(n):
                sg = 1.0 if (bits >> (n - 1 - j)) & 1 else -1.0
                u0 += sg * gw[0, j]
                u1 += sg * gw[1, j]
        norm = np.hypot(u0, u1)
        if norm > 0:
            u0 = u0 / norm
            u1 = u1 / norm
        if u0 * centre0 + u1 * centre1 < 0:  # normals may point either way: towards the centre
            u0 = -u0
            u1 = -u1
        val = u0 * centre0 + u1 * centre1 - t_c * centre2
        for j in range(n):
            val -= np.abs(u0 * gw[0, j] + u1 * gw[1, j] - t_c * gmu[j])
        best = mx(best, val) if q > 0 else val
    # phi(u) = u . w_c - t_c mu_c - sum_j |u . gw_j - t_c gmu_j| is concave and piecewise linear in u, and a bound
    # for every |u| <= 1: its maximum over the disk sits where two of the lines u . gw_j = t_c gmu_j meet (inside
    # the disk), where one meets the circle, or on the circle along a piece's gradient (the vertex directions
    # above).  Without these, the candidates above are the optimum only where mu is constant on the box, and the
    # bound falls short of the relaxation's by a first-order term (t_c |gmu| r), which costs the near-isotropic
    # minima most of their boxes
    for i in range(n):
        gi0 = gw[0, i]
        gi1 = gw[1, i]
        ni = np.hypot(gi0, gi1)
        if not (ni > 0):
            continue
        ci = t_c * gmu[i]
        along = ci / ni
        if np.abs(along) <= 1.0:
            across = np.sqrt(1.0 - along * along)
            for sg in (-1.0, 1.0):
                u0 = (along * gi0 - sg * across * gi1) / ni
                u1 = (along * gi1 + sg * across * gi0) / ni
                val = u0 * centre0 + u1 * centre1 - t_c * centre2
                for j in range(n):
                    val -= np.abs(u0 * gw[0, j] + u1 * gw[1, j] - t_c * gmu[j])
                best = mx(best, val)
        for k in range(i + 1, n):
            det = gi0 * gw[1, k] - gi1 * gw[0, k]
            if not (np.abs(det) > 1e-14 * ni * np.hypot(gw[0, k], gw[1, k])):
                continue
            ck = t_c * gmu[k]
            u0 = (ci * gw[1, k] - gi1 * ck) / det
            u1 = (gi0 * ck - ci * gw[0, k]) / det
            nu = np.hypot(u0, u1)
            if not (nu <= 1.0):
                continue
            val = u0 * centre0 + u1 * centre1 - t_c * centre2
            for j in range(n):
                val -= np.abs(u0 * gw[0, j] + u1 * gw[1, j] - t_c * gmu[j])
            best = mx(best, val)
    h_lo = best - t_c * eps[2]  # |w| - t_c mu >= h_lo on the box (mu's own error generator last)
    t_lo = t_c + (h_lo / mu_hi if h_lo >= 0 else h_lo / mu_lo)
    if models:
        # the quadratic models: the caller's at the target (short of it), else here at the centre's ratio
        h_q = h_models if targeted else (_quadratic_isotropy_h(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, t_c,
                                                              qg, qH, qat, qv, np.nan) if not (t_lo >= t_c) else -np.inf)
        t_lo = mx(t_lo, t_c + (h_q / mu_hi if h_q >= 0 else h_q / mu_lo))
    t_lo = mx(t_lo - 1e-12 * np.abs(t_lo), 0.0)
    out = _ratio_of(t_lo)
    if (mu_lo > 0 and np.isfinite(out)) or (t_lo >= 1.0 and mu_lo > 0):
        return out
    return 1.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _eig_gradient_one(P, upper, W, dkl, dkh, geometric, Gang, cl, ch, rl, rh, gl, gh):
    """The gradient enclosure of ``lambda_max`` (``upper``) or ``lambda_min`` over the box:
    ``d lambda / d z_a = sum_s kappa_s' B_sa (a_s . v)^2 (+ v^T G_a v)``, widened.

    ``cl, ch`` (S,): the range of ``cos(2 theta - 2 phi_s)`` over the box's angles ``2 theta`` (``phi_s`` the
    angle of ``a_s``); ``rl, rh`` (m,): that of ``cos(2 theta - psi_a)``, with ``Gang[P, a] = (mean_a, R_a,
    psi_a)`` of the geometric term's rate, ``v^T G_a v = mean_a + R_a cos(2 theta - psi_a)``.
    """
    S, m = dkl.shape
    for a in range(m):
        gl[a] = 0.0
        gh[a] = 0.0
    for j in range(S):
        nrm = W[P, j, 0] + W[P, j, 2]  # |a_s|^2
        if upper:
            w_lo, w_hi = 0.5 * nrm * (1.0 + cl[j]), 0.5 * nrm * (1.0 + ch[j])
        else:
            w_lo, w_hi = 0.5 * nrm * (1.0 - ch[j]), 0.5 * nrm * (1.0 - cl[j])
        for a in range(m):
            x, y = imul(dkl[j, a], dkh[j, a], w_lo, w_hi)
            gl[a] += x
            gh[a] += y
    for a in range(m):
        if geometric:
            mean = Gang[P, a, 0]
            R = Gang[P, a, 1]
            if upper:
                gl[a], gh[a] = gl[a] + mean + R * rl[a], gh[a] + mean + R * rh[a]
            else:
                gl[a], gh[a] = gl[a] + mean - R * rh[a], gh[a] + mean - R * rl[a]
        gl[a], gh[a] = _widen(gl[a], gh[a])


@njit(cache=True, error_model="numpy", _nrt=False)
def _ratio_gradient_t(P, W, kc, kerr, klo, khi, dkl, dkh, gdkl, gdkh, r, pos, wwl, wwh, Gl, Gh, Sl, Sh):
    r"""An enclosure of the anisotropy's gradient through ``t = |w| / mu`` (no eigenvectors), into ``Gl``, ``Gh``
    (m,); False where it does not apply (``pos`` False: ``K_x`` may not be positive definite on the box).

    With ``w = sum_i k_i wh_i``, ``wh_i = ((W_i0 - W_i2) / 2, W_i1)``, and ``mu = sum_i k_i mh_i``, ``mh_i = (W_i0 +
    W_i2) / 2``: ``lambda_max / lambda_min = (1 + t) / (1 - t)``, so ``d/dz_a = 2 G_a / ((1 - t)^2 t mu^3)`` with
    ``G_a = mu w . d_a w - |w|^2 d_a mu = sum_j (d k_j / d z_a) Q_j``, ``Q_j = mu (w . wh_j) - |w|^2 mh_j``.  ``Q_j``
    over the box by its centred form in ``z`` (``d Q_j / d k_i = mh_i (w . wh_j) + mu (wh_i . wh_j) - 2 mh_j (w .
    wh_i)`` over the box's stiffness enclosure, times ``d k_i / d z_a``), plus the centre's table error; the
    positive factor by its ends (``dkl``, ``dkh``: the slopes of the bounds' mean-value forms, ``gdkl``,
    ``gdkh``: at the feasible torques, for ``G_a`` itself), ``t`` within ``[t_lo, min(t_hi, 1)]``
    (``lambda_min > 0``: ``t < 1``).  Where ``t_lo`` is 0 or ``t_hi`` reaches 1 the factor has no finite upper end and only the sign of ``G_a`` is told
    (an isotropic point has ``w = 0``, so ``G = 0``: a box where ``G_a`` excludes 0 holds none).  ``wwl``, ``wwh``
    (S,) and ``Sl``, ``Sh`` (m,) are scratch.
    """
    S = kc.size
    m = r.size
    mul = 0.0
    muh = 0.0
    muc = 0.0
    wc0 = 0.0
    wc1 = 0.0
    w0l = 0.0
    w0h = 0.0
    w1l = 0.0
    w1h = 0.0
    for i in range(S):
        mh = 0.5 * (W[P, i, 0] + W[P, i, 2])
        x0 = 0.5 * (W[P, i, 0] - W[P, i, 2])
        x1 = W[P, i, 1]
        mul += klo[i] * mh
        muh += khi[i] * mh
        muc += kc[i] * mh
        wc0 += kc[i] * x0
        wc1 += kc[i] * x1
        lo_, hi_ = weighted(klo[i], khi[i], x0)
        w0l += lo_
        w0h += hi_
        lo_, hi_ = weighted(klo[i], khi[i], x1)
        w1l += lo_
        w1h += hi_
    if not (mul > 0.0 and pos):
        return False
    # |w| over the box's rectangle of w: its nearest and farthest points to the origin
    dmin = np.hypot(mn(mx(0.0, w0l), w0h), mn(mx(0.0, w1l), w1h))
    dmax = np.hypot(mx(np.abs(w0l), np.abs(w0h)), mx(np.abs(w1l), np.abs(w1h)))
    t_lo = dmin / muh
    t_hi = dmax / mul
    for j in range(S):
        lo_ = 0.0
        hi_ = 0.0
        for i in range(S):
            gij = 0.5 * (W[P, i, 0] - W[P, i, 2]) * 0.5 * (W[P, j, 0] - W[P, j, 2]) + W[P, i, 1] * W[P, j, 1]
            x, y = weighted(klo[i], khi[i], gij)
            lo_ += x
            hi_ += y
        wwl[j] = lo_
        wwh[j] = hi_
    for a in range(m):
        Gl[a] = 0.0
        Gh[a] = 0.0
    for j in range(S):
        mhj = 0.5 * (W[P, j, 0] + W[P, j, 2])
        xj0 = 0.5 * (W[P, j, 0] - W[P, j, 2])
        xj1 = W[P, j, 1]
        Qc = muc * (wc0 * xj0 + wc1 * xj1) - (wc0 * wc0 + wc1 * wc1) * mhj
        err = 0.0
        for a in range(m):
            Sl[a] = 0.0
            Sh[a] = 0.0
        for i in range(S):
            mhi = 0.5 * (W[P, i, 0] + W[P, i, 2])
            gij = 0.5 * (W[P, i, 0] - W[P, i, 2]) * xj0 + W[P, i, 1] * xj1
            x, y = weighted(mul, muh, gij)
            Dl = mhi * wwl[j] + x - 2.0 * mhj * wwh[i]
            Dh = mhi * wwh[j] + y - 2.0 * mhj * wwl[i]
            err += mx(np.abs(Dl), np.abs(Dh)) * kerr[i]
            for a in range(m):
                x, y = imul(Dl, Dh, dkl[i, a], dkh[i, a])
                Sl[a] += x
                Sh[a] += y
        spread = err
        for a in range(m):
            spread += mx(np.abs(Sl[a]), np.abs(Sh[a])) * r[a]
        for a in range(m):
            x, y = imul(gdkl[j, a], gdkh[j, a], Qc - spread, Qc + spread)
            Gl[a] += x
            Gh[a] += y
    if not (t_lo < 1.0):
        return False
    F_lo = 2.0 / ((1.0 - t_lo) * (1.0 - t_lo) * mn(t_hi, 1.0) * muh * muh * muh)
    bounded = t_lo > 0.0 and t_hi < 1.0
    F_hi = 2.0 / ((1.0 - t_hi) * (1.0 - t_hi) * t_lo * mul * mul * mul) if bounded else np.inf
    for a in range(m):
        if bounded:
            x, y = imul(Gl[a], Gh[a], F_lo, F_hi)
            Gl[a], Gh[a] = _widen(x, y)
        elif Gl[a] > 0.0:
            Gl[a], Gh[a] = Gl[a] * F_lo * (1.0 - 1e-10), np.inf
        elif Gh[a] < 0.0:
            Gl[a], Gh[a] = -np.inf, Gh[a] * F_lo * (1.0 - 1e-10)
        else:
            Gl[a], Gh[a] = -np.inf, np.inf
    return True


@njit(cache=True, error_model="numpy", nogil=True)
def form_box_bounds(pose, lo, hi, quantity, dirs, gradient, lower, skip, basis, tau0, caps, W, phi2, geometric, G0,
                    Gu, Gn, Gang, pk, target, out_c, out_f, out_b, out_g):
    """Bounds of a control quantity over boxes ``[lo, hi]`` (B, m) of the poses ``pose`` (B,) of a spring space.

    Parameters
    ----------
    pose : ndarray of int, shape (B,)
    lo, hi : ndarray, shape (B, m)
        The boxes; contracted in place to their feasible part.
    quantity : int
        ``Q_KDIR``, ``Q_LAMBDA_MAX``, ``Q_LAMBDA_MIN`` or ``Q_ANISOTROPY``.
    dirs : ndarray, shape (B, 2)
        The unit direction of every box (``Q_KDIR``; else unread).
    gradient : bool
        Enclose the quantity's gradient too (``out_g``; else unwritten).
    lower : bool
        The anisotropy's zonotope bound of isotropy, which only sharpens ``f_lo`` (off for a maximum).
    skip : bool
        With ``gradient``, for the anisotropy without the geometric term: where the enclosure of its gradient
        through ``t = |w| / mu`` alone excludes 0 in some coordinate (the box holds no critical point, and the
        search drops it whatever its bounds: SPEC section 11), leave ``F_LO``, ``F_HI`` NaN and ``G_*`` that
        enclosure, and bound nothing more (the centre's value, ``keep`` and the feasible centre as always).
        The search's boxes then come out as without it (the other enclosure, intersected with this one, excludes
        0 there too); a box whose bounds are asked for keeps its bounds and enclosure bit for bit.
    basis : ndarray, shape (N, S, m)
        ``d t_s / d z``; ``tau0`` (N, S) the torques at ``z = 0``; ``caps`` (S,) their bounds.
    W : ndarray, shape (N, S, 3)
        ``(a_1^2, a_1 a_2, a_2^2)`` of every spring's row of ``A``; ``phi2`` (N, S) twice the angle of the row,
        ``atan2(2 W_1, W_0 - W_2)``.
    geometric : bool
        With the geometric term ``G(z) = G0 + sum_a z_a Gu[a]`` (``G0`` (N, 3), ``Gu`` (N, m, 3); ``Gn``
        (N, m) the spectral norm of every ``Gu[a]``; ``Gang`` (N, m, 3) its ``(mean, R, psi)``:
        ``v^T Gu[a] v = mean + R cos(2 theta - psi)`` for ``v`` at the angle ``theta``); else those arrays are
        unread.
    pk : tuple
        The packed tables (``PackedTables.arrays``).
    target : ndarray, shape (B,) or (1,)
        Where it has a row per box, the bound on the searched side at which the search drops the box (its pose's
        incumbent beyond it by the tolerance; NaN: none).  The anisotropy: a bound that reaches it already skips
        the zonotope's and the quadratic models' (:func:`_isotropy_lower`, :func:`_isotropy_upper`); those are
        then taken at the target's ratio instead of the centre's (where ``|w| - t mu >= 0``, or ``<= 0`` for a
        maximum, is the drop itself) and stop once they reach it, and a minimum's box the models settle ends
        there.  ``lambda_min``'s minimum on a 2-D space takes the models at it too (:func:`_lambda_min_models`).
        Every bound is valid either way; a box's bound depends on its target (its pose's incumbent, the same
        alone or in a batch).
    out_c : ndarray, shape (B, m)
        The contracted boxes' centres.
    out_f : ndarray, shape (3, B)
        Rows ``F_LO``, ``F_HI``, ``F_CENTRE``.
    out_b : ndarray of bool, shape (2, B)
        Rows ``B_KEEP``, ``B_FEASIBLE_CENTRE``.
    out_g : ndarray, shape (2, B, m)
        Rows ``G_LO``, ``G_HI`` (with ``gradient``): ``(-inf, inf)`` where the quantity may not be
        differentiable on the box.
    """
    B, m = lo.shape
    S = caps.size
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    c, r, tc, tr = contract_scratch(m, S)
    klo, khi, _, _, kc, kerr = table_scratch(S)  # the slopes go to dkl, dkh: per coordinate
    dkl = np.empty((S, m))
    dkh = np.empty((S, m))
    gdkl = np.empty((S, m))  # the slopes at the box's feasible torques only: the gradient enclosures'
    gdkh = np.empty((S, m))
    Gc = np.zeros(3)
    Kx = np.empty(3)
    gl = np.empty(m)
    gh = np.empty(m)
    ml = np.empty(m)
    mh = np.empty(m)
    gm = np.empty((3, m))
    eps = np.empty(3)
    gw = np.empty((2, m + 2))
    gmu = np.empty(m + 2)
    cl = np.empty(S)
    ch = np.empty(S)
    rl = np.empty(m)
    rh = np.empty(m)
    wwl = np.empty(S)
    wwh = np.empty(S)
    tl = np.empty(m)
    th = np.empty(m)
    sl_ = np.empty(m)
    sh_ = np.empty(m)
    tflag = np.zeros(1, dtype=np.bool_)
    tcn = np.empty(S)
    tsl = np.empty(S)
    trl = np.empty(S)
    trh = np.empty(S)
    tse = np.empty(S)  # the slopes' errors at the centre's torques
    tg = np.empty(m)
    ty = (tflag, tcn, tsl, trl, trh)
    tq = (np.empty(S), np.empty(S), np.empty(S), np.empty(S))  # the quadratic models' (_second_order_data)
    qg = np.empty(m)
    qH = np.empty((m, m))
    qat = np.empty(m)
    qv = np.empty((S, _QCOLS))
    for b in range(B):
        P = pose[b]
        out_f[F_LO, b] = np.nan
        out_f[F_HI, b] = np.nan
        out_f[F_CENTRE, b] = np.nan
        out_b[B_KEEP, b] = False
        out_b[B_FEASIBLE_CENTRE, b] = False
        if gradient:
            for a in range(m):
                out_g[G_LO, b, a] = np.nan
                out_g[G_HI, b, a] = np.nan
        # -- contract (``LndetProblem.contract``: each torque bound limits each coordinate given the others) --
        contract_box(P, b, lo, hi, basis, tau0, caps, c, r, tc, tr)
        keep = True
        for a in range(m):
            c[a] = 0.5 * (lo[b, a] + hi[b, a])
            r[a] = mx(0.5 * (hi[b, a] - lo[b, a]), 0.0)
            out_c[b, a] = c[a]
            if not (lo[b, a] <= hi[b, a]):
                keep = False
        torque_ranges(P, basis, tau0, c, r, tc, tr)
        feas = True
        for j in range(S):
            if (tc[j] - tr[j] > caps[j] * (1 + 1e-12)) or (tc[j] + tr[j] < -caps[j] * (1 + 1e-12)):
                keep = False
            if not (np.abs(tc[j]) <= caps[j]):
                feas = False
        out_b[B_KEEP, b] = keep
        out_b[B_FEASIBLE_CENTRE, b] = feas
        if not keep:
            continue  # no feasible point: nothing of this box is read
        # -- spring stiffness and slope enclosures over the box, the centre's stiffnesses and their error --
        # The bounds' mean-value forms run along segments from the centre, through torques beyond a capacity
        # where the box reaches past it (the tables are flat there: a slope of 0 joins the enclosure); the
        # gradient enclosures are read at feasible points only (a box without a critical point there is
        # dropped: SPEC section 11), so theirs are the slopes over the feasible torques (gdkl, gdkh)
        any_clipped = False
        tflag[0] = False
        for j in range(S):
            tb = joint[j]
            clipped = (tc[j] - tr[j] < -caps[j]) or (tc[j] + tr[j] > caps[j])
            l_, h_, s_, S_ = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, tb,
                                           mx(tc[j] - tr[j], -caps[j]), mn(tc[j] + tr[j], caps[j]), False)
            klo[j] = mx(l_, 0.0)
            khi[j] = h_
            for a in range(m):
                gdkl[j, a], gdkh[j, a] = imul(s_, S_, basis[P, j, a], basis[P, j, a])
            if clipped:  # table_bounds' own rule for a clipped interval
                any_clipped = True
                s_ = mn(s_, 0.0)
                S_ = mx(S_, 0.0)
            for a in range(m):
                dkl[j, a], dkh[j, a] = imul(s_, S_, basis[P, j, a], basis[P, j, a])
            tcc = mn(mx(tc[j], -caps[j]), caps[j])
            kc[j], kp = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, tb, tcc)
            if quantity != Q_KDIR:
                # the second-order form's slope and its error (_second_order_data), if the box gets that far
                kerr[j], tse[j] = cell_errors(cap_t, h_t, cells_t, soff, sp, log2, tb, tcc)
                tsl[j] = kp
            else:
                kerr[j] = cell_value_error(cap_t, h_t, cells_t, soff, sp, log2, tb, tcc)
        rho = 0.0
        if geometric:
            for e in range(3):
                g = G0[P, e]
                for a in range(m):
                    g += c[a] * Gu[P, a, e]
                Gc[e] = g
            for a in range(m):
                rho += r[a] * Gn[P, a]  # Weyl: |lambda change| of the geometric part over the box
        # -- k_d --
        if quantity == Q_KDIR:
            d0 = dirs[b, 0]
            d1 = dirs[b, 1]
            f_lo, f_hi, f_c, _ = _form(P, d0 * d0, 2.0 * d0 * d1, d1 * d1, W, kc, kerr, klo, khi, dkl, dkh,
                                       geometric, Gc, Gu, r, gl, gh)
            out_f[F_LO, b] = f_lo
            out_f[F_HI, b] = f_hi
            out_f[F_CENTRE, b] = f_c
            if gradient:
                if any_clipped:  # the form's gradient (as in _form) with the feasible torques' slopes
                    for a in range(m):
                        gl[a] = 0.0
                        gh[a] = 0.0
                    mu0, mu1, mu2 = d0 * d0, 2.0 * d0 * d1, d1 * d1
                    for j in range(S):
                        om = W[P, j, 0] * mu0 + W[P, j, 1] * mu1 + W[P, j, 2] * mu2
                        for a in range(m):
                            x, y = imul(gdkl[j, a], gdkh[j, a], om, om)
                            gl[a] += x
                            gh[a] += y
                    if geometric:
                        for a in range(m):
                            gu = Gu[P, a, 0] * mu0 + Gu[P, a, 1] * mu1 + Gu[P, a, 2] * mu2
                            gl[a] += gu
                            gh[a] += gu
                for a in range(m):
                    out_g[G_LO, b, a], out_g[G_HI, b, a] = _widen(gl[a], gh[a])
            continue
        # -- the eigenvalues: forms in the centre's eigenvectors v, w --
        _entries(P, W, kc, geometric, Gc, Kx)
        theta = 0.5 * np.arctan2(2.0 * Kx[1], Kx[0] - Kx[2])
        v0 = np.cos(theta)
        v1 = np.sin(theta)
        w0 = -v1
        w1 = v0
        pp0, pp1, pp2 = v0 * v0, 2.0 * v0 * v1, v1 * v1  # mu of p = v^T K v
        ss0, ss1, ss2 = w0 * w0, 2.0 * w0 * w1, w1 * w1  # mu of s = w^T K w
        p_lo, p_hi, p_c, p_err = _form(P, pp0, pp1, pp2, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r,
                                       gl, gh)
        s_lo, s_hi, s_c, s_err = _form(P, ss0, ss1, ss2, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r,
                                       gl, gh)
        t_done = False
        t_ok = False
        if skip and gradient and quantity == Q_ANISOTROPY and not geometric:
            # the gradient's enclosure through t first: where it excludes 0 the box is dropped (no critical point),
            # so its bounds (the other forms, the zonotope bound of isotropy: some two thirds of a box's time) are
            # never read.  It applies where lambda_min > 0 on the box; lambda_min(K(klo)) > 0 implies the
            # full path's lambda_min bound is positive too (it is the larger of it and s_lo - e), so there the
            # enclosure is the one that path would intersect with the eigenvectors'
            _entries(P, W, klo, geometric, Gc, Kx)
            if _eig(Kx[0], Kx[1], Kx[2])[0] > 0:
                t_done = True  # the full path below reads this enclosure instead of computing it again
                t_ok = _ratio_gradient_t(P, W, kc, kerr, klo, khi, dkl, dkh, gdkl, gdkh, r, True, wwl, wwh, tl, th,
                                         sl_, sh_)
            if t_ok:
                excluded = False
                for a in range(m):
                    if tl[a] > 0.0 or th[a] < 0.0:
                        excluded = True
                if excluded:
                    out_f[F_CENTRE, b] = p_c / s_c if s_c > 0 else np.inf
                    for a in range(m):
                        out_g[G_LO, b, a] = tl[a]
                        out_g[G_HI, b, a] = th[a]
                    continue
        h_models = -np.inf  # the quadratic models' bound at the target, short of it (_isotropy_lower reads it)
        if quantity == Q_ANISOTROPY:
            # the anisotropy's bounds take the second-order forms too (SPEC section 11): p's and s's are tightened
            # here, past the skip above, which read only their centre values, and every later form after its _form
            _second_order_data(P, cap_t, h_t, cells_t, soff, sp, log2, slopes, voff, joint, caps, tc, tr, kc, kerr,
                               tse, ty, tq)
            tgt = target[b] if target.size == B else np.nan
            if lower and tflag[0] and m <= 2 and tgt > 1.0 and np.isfinite(tgt):
                # the minimum's search: the quadratic models at the target first, and where they reach it the box
                # is settled with that bound alone (the driver reads only f_lo and the centre's value of a minimum's
                # box; f_hi is +inf and the gradient unknown, both valid), which skips the rest of its arithmetic
                mu_lo, mu_hi = _form(P, 0.5, 0.0, 0.5, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl,
                                     gh)[:2]
                mu_lo, mu_hi = _tighten(P, 0.5, 0.0, 0.5, W, basis, ty, geometric, Gc, Gu, r, tg, mu_lo, mu_hi)
                t_t = _target_ratio(tgt, True)
                if mu_lo > 0 and t_t < 1.0:
                    goal = 4e-12 * t_t * mu_hi  # above 0 by more than the round-off margin below takes off
                    h_models = _quadratic_isotropy_h(P, W, kc, basis, ty, tq, geometric, Gc, Gu, r, t_t, qg, qH, qat,
                                                     qv, goal)
                    if h_models >= goal:
                        t_lo = t_t + h_models / mu_hi
                        out_f[F_LO, b] = _ratio_of(mx(t_lo - 1e-12 * np.abs(t_lo), 0.0))
                        out_f[F_HI, b] = np.inf
                        out_f[F_CENTRE, b] = p_c / s_c if s_c > 0 else np.inf
                        if gradient:
                            for a in range(m):
                                out_g[G_LO, b, a] = -np.inf
                                out_g[G_HI, b, a] = np.inf
                        continue
            if tflag[0]:
                p_lo, p_hi = _tighten(P, pp0, pp1, pp2, W, basis, ty, geometric, Gc, Gu, r, tg, p_lo, p_hi)
                s_lo, s_hi = _tighten(P, ss0, ss1, ss2, W, basis, ty, geometric, Gc, Gu, r, tg, s_lo, s_hi)
        q_lo, q_hi = _form(P, v0 * w0, v0 * w1 + v1 * w0, v1 * w1, W, kc, kerr, klo, khi, dkl, dkh, geometric,
                           Gc, Gu, r, gl, gh)[:2]
        ps_lo, ps_hi = _form(P, pp0 - ss0, pp1 - ss1, pp2 - ss2, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu,
                             r, gl, gh)[:2]
        if tflag[0]:
            q_lo, q_hi = _tighten(P, v0 * w0, v0 * w1 + v1 * w0, v1 * w1, W, basis, ty, geometric, Gc, Gu, r, tg, q_lo,
                                  q_hi)
            ps_lo = _tighten(P, pp0 - ss0, pp1 - ss1, pp2 - ss2, W, basis, ty, geometric, Gc, Gu, r, tg, ps_lo,
                             ps_hi)[0]
        q2 = mx(q_lo * q_lo, q_hi * q_hi)
        e_ = q2 / ps_lo if ps_lo > 0 else np.inf  # lambda_max - p and s - lambda_min are at most q^2 / (p - s)
        _entries(P, W, klo, geometric, Gc, Kx)
        lmin_lo, lmax_lo = _eig(Kx[0], Kx[1], Kx[2])
        _entries(P, W, khi, geometric, Gc, Kx)
        lmin_hi, lmax_hi = _eig(Kx[0], Kx[1], Kx[2])
        lmax_l = mx(p_lo, lmax_lo - rho)
        lmax_h = mn(lmax_hi + rho, p_hi + e_)
        lmin_l = mx(lmin_lo - rho, s_lo - e_)
        lmin_h = mn(s_hi, lmin_hi + rho)
        if quantity == Q_LAMBDA_MAX or quantity == Q_LAMBDA_MIN:
            if quantity == Q_LAMBDA_MAX:
                f_lo, f_hi, f_c = lmax_l, lmax_h, p_c
            else:
                f_lo, f_hi, f_c = lmin_l, lmin_h, s_c
            # lambda_min's minimum on a 2-D control space only: the other searches end in few boxes, and the models
            # cost them more than they saved (400 poses: lambda_min's maximum without a load 30 -> 36 ms of CPU,
            # lambda_max's under (0, -5) 108 -> 116 ms), while lambda_min's minimum of 4R^RR under (0, -5) took
            # 29,902 -> 18,998 boxes (226 -> 199 ms)
            tgt = target[b] if target.size == B and quantity == Q_LAMBDA_MIN and lower and m == 2 else np.nan
            if np.isfinite(tgt) and not (f_lo >= tgt):
                f_lo = _lambda_min_models(tgt, f_lo, P, cap_t, h_t, cells_t, soff, sp, log2, slopes, voff, joint,
                                          caps, tc, tr, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh,
                                          basis, tse, ty, tg, tq, qg, qH, qat, qv, v0, v1, ps_lo)
        else:
            # -- the anisotropy (``FormProblem._form_anisotropy`` of the reference) --
            nat_lo = mx(lmax_l, 0.0) / lmin_h if lmin_h > 0 else 1.0
            nat_hi = lmax_h / lmin_l if lmin_l > 0 else np.inf
            f_c = p_c / s_c if s_c > 0 else np.inf
            ok = s_lo > mx(e_, 0.0)
            f_lo = nat_lo
            f_hi = nat_hi
            if ok:
                inv_lo = 1.0 / s_hi
                inv_hi = 1.0 / s_lo
                R_lo, R_hi = imul(p_lo, p_hi, inv_lo, inv_hi)  # p / s over the box
                Rc_lo, Rc_hi = imul(p_c - p_err, p_c + p_err, 1.0 / (s_c + s_err), 1.0 / (s_c - s_err))
                # grad (p / s) = (grad p - R grad s) / s, with R over the box
                spread = 0.0
                for a in range(m):
                    n_lo = 0.0
                    n_hi = 0.0
                    for j in range(S):
                        om_p = W[P, j, 0] * pp0 + W[P, j, 1] * pp1 + W[P, j, 2] * pp2
                        om_s = W[P, j, 0] * ss0 + W[P, j, 1] * ss1 + W[P, j, 2] * ss2
                        x_lo, x_hi = imul(R_lo, R_hi, om_s, om_s)
                        y_lo, y_hi = imul(om_p - x_hi, om_p - x_lo, dkl[j, a], dkh[j, a])
                        n_lo += y_lo
                        n_hi += y_hi
                    if geometric:
                        gp = Gu[P, a, 0] * pp0 + Gu[P, a, 1] * pp1 + Gu[P, a, 2] * pp2
                        gs = Gu[P, a, 0] * ss0 + Gu[P, a, 1] * ss1 + Gu[P, a, 2] * ss2
                        y_lo, y_hi = imul(R_lo, R_hi, gs, gs)
                        n_lo, n_hi = n_lo + gp - y_hi, n_hi + gp - y_lo
                    g_lo, g_hi = imul(n_lo, n_hi, inv_lo, inv_hi)
                    spread += mx(np.abs(g_lo), np.abs(g_hi)) * r[a]
                corr = e_ * (s_hi + p_hi) / (s_lo * (s_lo - e_))
                cen_lo = Rc_lo - spread
                cen_hi = Rc_hi + spread + corr if np.isfinite(corr) else np.inf
                # the ratio as a form: p / s - R_c = h / s with h = p - R_c s (see the module docstring of
                # _forms): tight to second order near a critical point of p / s
                R_c = f_c if np.isfinite(f_c) else 1.0
                h_lo, h_hi = _form(P, pp0 - R_c * ss0, pp1 - R_c * ss1, pp2 - R_c * ss2, W, kc, kerr, klo, khi, dkl,
                                   dkh, geometric, Gc, Gu, r, gl, gh)[:2]
                if tflag[0]:
                    h_lo, h_hi = _tighten(P, pp0 - R_c * ss0, pp1 - R_c * ss1, pp2 - R_c * ss2, W, basis, ty, geometric,
                                          Gc, Gu, r, tg, h_lo, h_hi)
                lo2 = R_c + (h_lo / s_hi if h_lo >= 0 else h_lo / s_lo)
                # lambda_max / lambda_min <= (p + e) / (s - e) = R_c + (h + e (1 + R_c)) / (s - e)
                num = h_hi + e_ * (1.0 + R_c)
                hi2 = R_c + (num / (s_lo - e_) if num >= 0 else num / s_hi)
                cen_lo = mx(cen_lo, lo2)
                if np.isfinite(hi2):
                    cen_hi = mn(cen_hi, hi2)
                f_lo = mx(nat_lo, cen_lo)
                f_hi = mn(nat_hi, cen_hi)
            tgt = target[b] if target.size == B else np.nan
            if lower and not (f_lo >= tgt):
                f_lo = mx(f_lo, _isotropy_lower(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh,
                                                 gm, eps, gw, gmu, basis, ty, tg, tq, qg, qH, qat, qv,
                                                 tgt, h_models))
            if not lower and tflag[0] and m <= 2 and not (f_hi <= tgt):
                f_hi = mn(f_hi, _isotropy_upper(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh,
                                                basis, ty, tg, tq, qg, qH, qat, qv, tgt))
            # a box without a positive definite K_x: its anisotropy is +inf by convention
            if not (lmin_h > 0):
                f_lo = np.inf
                f_hi = np.inf
            else:
                f_lo = mx(f_lo, 1.0)
        out_f[F_LO, b] = f_lo
        out_f[F_HI, b] = f_hi
        out_f[F_CENTRE, b] = f_c
        if not gradient:
            continue
        # -- the eigenvalues' gradients (``FormProblem._eig_gradient`` of the reference): 2 theta within the
        # angle range of the box's enclosure of (K11 - K22, 2 K12) --
        ok, a_lo, a_hi = _w_sector(P, W, kc, kerr, klo, khi, dkl, dkh, geometric, Gc, Gu, r, gl, gh, basis, ty, tg)
        for j in range(S):
            cl[j], ch[j] = cos_range(a_lo - phi2[P, j], a_hi - phi2[P, j])
        if geometric:
            for a in range(m):
                rl[a], rh[a] = cos_range(a_lo - Gang[P, a, 2], a_hi - Gang[P, a, 2])
        if quantity == Q_LAMBDA_MAX:
            _eig_gradient_one(P, True, W, gdkl, gdkh, geometric, Gang, cl, ch, rl, rh, gl, gh)
        elif quantity == Q_LAMBDA_MIN:
            _eig_gradient_one(P, False, W, gdkl, gdkh, geometric, Gang, cl, ch, rl, rh, gl, gh)
        else:
            # grad (l_max / l_min) = (grad l_max - R_c grad l_min - (r - R_c) grad l_min) / l_min for the
            # centre's ratio R_c: the first two terms together per spring keep their dependence,
            # (a.v)^2 - R_c (a.w)^2 = |a|^2 ((1 - R_c) + (1 + R_c) cos(2 theta - 2 phi)) / 2
            R_c = f_c if np.isfinite(f_c) else 1.0
            _eig_gradient_one(P, False, W, gdkl, gdkh, geometric, Gang, cl, ch, rl, rh, ml, mh)
            pos = lmin_l > 0
            inv_lo = 1.0 / lmin_h if pos else np.inf
            inv_hi = 1.0 / lmin_l if pos else np.inf
            for a in range(m):
                gl[a] = 0.0
                gh[a] = 0.0
            for j in range(S):
                nrm = W[P, j, 0] + W[P, j, 2]
                d_lo = 0.5 * nrm * ((1.0 - R_c) + (1.0 + R_c) * cl[j])
                d_hi = 0.5 * nrm * ((1.0 - R_c) + (1.0 + R_c) * ch[j])
                for a in range(m):
                    x, y = imul(gdkl[j, a], gdkh[j, a], d_lo, d_hi)
                    gl[a] += x
                    gh[a] += y
            for a in range(m):
                n_lo = gl[a]
                n_hi = gh[a]
                if geometric:  # v^T G v - R_c w^T G w = (1 - R_c) mean + (1 + R_c) R cos(2 theta - psi)
                    mean = Gang[P, a, 0]
                    R = Gang[P, a, 1]
                    n_lo = n_lo + (1.0 - R_c) * mean + (1.0 + R_c) * R * rl[a]
                    n_hi = n_hi + (1.0 - R_c) * mean + (1.0 + R_c) * R * rh[a]
                x_lo, x_hi = imul(f_lo - R_c, f_hi - R_c, ml[a], mh[a])
                u_lo, u_hi = _widen(n_lo - x_hi, n_hi - x_lo)
                gl[a], gh[a] = imul(u_lo, u_hi, inv_lo, inv_hi)
            ok = ok and pos and np.isfinite(f_hi)
            # the same gradient through t = |w| / mu, without the eigenvectors' angle range (which widens with
            # the box near isotropy): where both apply, their intersection
            if not t_done and not geometric:
                t_ok = _ratio_gradient_t(P, W, kc, kerr, klo, khi, dkl, dkh, gdkl, gdkh, r, pos, wwl, wwh, tl, th,
                                         sl_, sh_)
            if t_ok:
                for a in range(m):
                    x = mx(gl[a], tl[a]) if ok else tl[a]
                    y = mn(gh[a], th[a]) if ok else th[a]
                    if not (x <= y):  # disjoint by round-off: the second alone
                        x = tl[a]
                        y = th[a]
                    gl[a] = x
                    gh[a] = y
                ok = True
        for a in range(m):
            unknown = (not ok) or np.isnan(gl[a]) or np.isnan(gh[a])
            out_g[G_LO, b, a] = -np.inf if unknown else gl[a]
            out_g[G_HI, b, a] = np.inf if unknown else gh[a]


@njit(cache=True, error_model="numpy", nogil=True)
def form_tangent_bounds(pose, lo, hi, keep, anchor, quantity, dirs, basis, tau0, convex_cap, W, pk, out):
    r"""Lower bounds of ``k_d``, ``lambda_max`` or ``lambda_min`` over boxes on which every spring's stiffness is
    convex, from its tangent at a point ``a`` of the box (``_FormBoxes._convex_bound``; SPEC section 11).

    Where every ``|t_s|`` stays within ``convex_cap_s`` over the box, ``kappa_s`` is convex along the torque, so
    ``kappa_s(t_s(z)) >= kappa_s(t_s(a)) + kappa_s'(t_s(a)) (t_s(z) - t_s(a))`` and ``K(z) >= L(z) =
    sum_s [kappa_s(a) + kappa_s'(a) (B_s . (z - a))] a_s a_s^T`` (Loewner).  The point values come from the
    tables' enclosures at ``t_s(a)`` (value in ``[l_s, h_s]``, slope in ``[s_s, S_s]``): with the slope's
    midpoint ``sb_s`` and half-width ``sd_s``, and ``|B_s . (z - a)| <= reach_s`` on the box,

    - ``k_d = q_d`` and ``lambda_max >= q_v`` (``v`` the top eigenvector of the midpoint ``K(a)``): ``q_v(z) >=
      sum_s w_s l_s + g . (z - a) - sum_s w_s sd_s reach_s`` with ``w_s = (a_s . v)^2`` and ``g_a = sum_s w_s
      sb_s B_sa``, least over the box coordinate by coordinate;
    - ``lambda_min(K(z)) >= lambda_min(L_l(z)) - sum_s sd_s reach_s |a_s|^2`` with ``L_l(z) = sum_s [l_s + sb_s
      (B_s . (z - a))] a_s a_s^T`` (Weyl), affine in ``z``: its ``lambda_min`` is concave, least at a corner.

    Each bound less ``1e-12`` of its terms' size for round-off.

    Parameters
    ----------
    pose : ndarray of int, shape (B,)
    lo, hi : ndarray, shape (B, m)
        The boxes (contracted: :func:`form_box_bounds`' ``lo``, ``hi``).
    keep : ndarray of bool, shape (B,)
        The boxes with a feasible point.
    anchor : ndarray, shape (B, m)
        Every box's pose's incumbent: ``a`` is its nearest point of the box (the box's centre where it is NaN).
    quantity : int
        ``Q_KDIR``, ``Q_LAMBDA_MAX`` or ``Q_LAMBDA_MIN``.
    dirs : ndarray, shape (B, 2)
        ``Q_KDIR``'s directions (else unread).
    basis, tau0, W, pk
        As :func:`form_box_bounds`.
    convex_cap : ndarray, shape (S,)
        The torque magnitude up to which each spring's ``ln kappa`` (so ``kappa``) is convex.
    out : ndarray, shape (B,)
        The bounds; NaN where a box is not kept or leaves the convex range.
    """
    B, m = lo.shape
    S = convex_cap.size
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    c, r, tc, tr = contract_scratch(m, S)
    a = np.empty(m)
    dlo = np.empty(m)
    dhi = np.empty(m)
    g = np.empty(m)
    kl = np.empty(S)
    km = np.empty(S)
    sb = np.empty(S)
    sd = np.empty(S)
    reach = np.empty(S)
    E = np.empty(3)
    dE = np.empty((m, 3))
    for b in range(B):
        out[b] = np.nan
        if not keep[b]:
            continue
        P = pose[b]
        # the torques' largest magnitude over the box (form_box_bounds' centre and half-widths)
        for k in range(m):
            c[k] = 0.5 * (lo[b, k] + hi[b, k])
            r[k] = 0.5 * (hi[b, k] - lo[b, k])
        torque_ranges(P, basis, tau0, c, r, tc, tr)
        inside = True
        for j in range(S):
            if not (np.abs(tc[j]) + tr[j] <= convex_cap[j]):
                inside = False
        if not inside:
            continue
        for k in range(m):
            x = mn(mx(anchor[b, k], lo[b, k]), hi[b, k])
            a[k] = x if np.isfinite(anchor[b, k]) else c[k]
            dlo[k] = lo[b, k] - a[k]
            dhi[k] = hi[b, k] - a[k]
        for j in range(S):
            t = tau0[P, j]
            rj = 0.0
            for k in range(m):
                t += basis[P, j, k] * a[k]
                rj += np.abs(basis[P, j, k]) * mx(np.abs(dlo[k]), np.abs(dhi[k]))
            l_, h_, s_, S_ = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, joint[j],
                                          t, t, False)
            kl[j] = mx(l_, 0.0)
            km[j] = 0.5 * (l_ + h_)
            sb[j] = 0.5 * (s_ + S_)
            sd[j] = 0.5 * (S_ - s_)
            reach[j] = rj
        if quantity == Q_LAMBDA_MIN:
            for e in range(3):
                E[e] = 0.0
                for k in range(m):
                    dE[k, e] = 0.0
            err = 0.0
            for j in range(S):
                for e in range(3):
                    E[e] += kl[j] * W[P, j, e]
                    for k in range(m):
                        dE[k, e] += sb[j] * basis[P, j, k] * W[P, j, e]
                err += sd[j] * reach[j] * (W[P, j, 0] + W[P, j, 2])
            size = mx(mx(np.abs(E[0]), np.abs(E[1])), np.abs(E[2]))
            for k in range(m):
                size += (dhi[k] - dlo[k]) * mx(mx(np.abs(dE[k, 0]), np.abs(dE[k, 1])), np.abs(dE[k, 2]))
            least = np.inf
            for corner in range(1 << m):
                e0 = E[0]
                e1 = E[1]
                e2 = E[2]
                for k in range(m):
                    step = dhi[k] if (corner >> k) & 1 else dlo[k]
                    e0 += step * dE[k, 0]
                    e1 += step * dE[k, 1]
                    e2 += step * dE[k, 2]
                least = mn(least, 0.5 * (e0 + e2) - np.hypot(0.5 * (e0 - e2), e1))
            out[b] = least - err - 1e-12 * size
            continue
        if quantity == Q_KDIR:
            v0 = dirs[b, 0]
            v1 = dirs[b, 1]
        else:
            e0 = 0.0
            e1 = 0.0
            e2 = 0.0
            for j in range(S):
                e0 += km[j] * W[P, j, 0]
                e1 += km[j] * W[P, j, 1]
                e2 += km[j] * W[P, j, 2]
            theta = 0.5 * np.arctan2(2.0 * e1, e0 - e2)  # the top eigenvector's angle
            v0 = np.cos(theta)
            v1 = np.sin(theta)
        q = 0.0
        err = 0.0
        for k in range(m):
            g[k] = 0.0
        for j in range(S):
            w = W[P, j, 0] * v0 * v0 + 2.0 * W[P, j, 1] * v0 * v1 + W[P, j, 2] * v1 * v1
            q += w * kl[j]
            err += w * sd[j] * reach[j]
            for k in range(m):
                g[k] += w * sb[j] * basis[P, j, k]
        lin = 0.0
        size = np.abs(q)
        for k in range(m):
            lin += mn(g[k] * dlo[k], g[k] * dhi[k])
            size += np.abs(g[k]) * (dhi[k] - dlo[k])
        out[b] = q + lin - err - 1e-12 * size


def load_form_kernels(pk) -> None:
    """Compile (or load from Numba's cache) :func:`form_box_bounds`, :func:`form_tangent_bounds` and the chord
    search (:func:`._chord_kernels.chord_face_search`) with the argument types vsmlab uses.

    ``pk``: packed tables of the production layout (``PackedTables.arrays``, or the small stand-in that
    ``_kernels.load_kernels`` builds), so that this signature is the one ``FormProblem`` calls; the first call
    in a process otherwise compiles it (some 15 s).
    """
    N, S, m, B = 1, 2, 1, 2
    form_box_bounds(np.zeros(B, dtype=np.int64), np.full((B, m), -0.5), np.full((B, m), 0.5), Q_KDIR,
                    np.zeros((B, 2)), True, True, False, np.ones((N, S, m)), np.zeros((N, S)), np.ones(S),
                    np.ones((N, S, 3)), np.zeros((N, S)), False, np.zeros((1, 3)), np.zeros((1, 1, 3)),
                    np.zeros((1, 1)), np.zeros((1, 1, 3)), pk, np.full(1, np.nan), np.empty((B, m)), np.empty((3, B)),
                    np.empty((2, B), dtype=np.bool_), np.empty((2, B, m)))
    form_tangent_bounds(np.zeros(B, dtype=np.int64), np.full((B, m), -0.5), np.full((B, m), 0.5),
                        np.ones(B, dtype=np.bool_), np.zeros((B, m)), Q_KDIR, np.zeros((B, 2)), np.ones((N, S, m)),
                        np.zeros((N, S)), np.ones(S), np.ones((N, S, 3)), pk, np.empty(B))
    # the chord search of the segments (the same layer, its own module)
    from ._chord_kernels import load_chord_kernels
    load_chord_kernels(pk)


def form_kernels_cached():
    """Whether :func:`form_box_bounds`, :func:`form_tangent_bounds` and the chord search are in Numba's cache for
    their current source (as ``_kernels.kernels_cached``); None where that cannot be told."""
    from ._chord_kernels import chord_kernels_cached
    try:
        forms = all(len(k._cache._cache_file._load_index()) > 0 for k in (form_box_bounds, form_tangent_bounds))
    except (AttributeError, OSError):  # another Numba cache layout: unknown
        return None
    chords = chord_kernels_cached()
    return None if chords is None else forms and chords

r"""The compiled chord search of the control quantities over 1-D faces (SPEC section 11, "Chords on
segments"): :func:`chord_face_search`, the certified extreme of a control quantity over every segment of a pose
(the edges of a polygon, or a 1-D control space), by halving intervals whose bound comes from the chord between
their ends.

Along a segment ``z = z_0 + T v`` every spring torque is affine in ``v``, ``t_s = c_s + b_s v``, and the
entries ``F = (w_1, w_2, mu) = sum_s kappa_s(t_s) (wh_s, mh_s)`` (``wh_s = ((a_1^2 - a_2^2) / 2, a_1 a_2)``,
``mh_s = (a_1^2 + a_2^2) / 2`` of spring ``s``'s row ``a``) are a ``C^1`` curve with ``F'' = sum_s kappa_s''
b_s^2 (wh_s, mh_s)``, so ``|F''| <= sqrt(2) sum_s |kappa_s''| b_s^2 mh_s`` (``|wh_s| = mh_s``).  On an interval of
length ``D`` the curve stays within ``M D^2 / 8`` of the chord between its ends, ``M`` that bound over the
interval (the linear interpolant's error, for every component along any unit vector), and
``lambda = mu -+ |w|`` moves by at most ``sqrt(2)`` times the distance in ``F``.  The quantity over the
interval is then bounded by its extreme over the chord, plus ``sum_s |kappa_s''| b_s^2 mh_s D^2 / 4`` and the
tables' value errors at the ends:

- ``k_d = sum_s kappa_s (a_s . d)^2`` is linear in ``kappa``: the larger (smaller) end, ``sum_s |kappa_s''| b_s^2
  (a_s . d)^2 D^2 / 8`` off;
- ``lambda_max = mu + |w|`` is convex along the chord (its maximum at an end, its minimum in closed form) and
  ``lambda_min = mu - |w|`` concave (its maximum in closed form, :func:`_chord_concave_max`);
- the anisotropy through ``t = |w| / mu``, quasi-convex along the chord, with ``w`` and ``mu`` each within ``M D^2 /
  8`` of it (:func:`_anisotropy_bound`).

``kappa_s''`` is enclosed over the interval's torques by the table's curvature enclosure
(:func:`~._kernels.curvature_bounds`: closed-form laws only; the caller checks).  The bound is second order in
the interval's length whatever the quantity's slope, so no gradient rule is needed.  Near a smooth extreme of the
anisotropy, where that second order alone would halve the intervals until their sag fell within the tolerance, an
interval on which ``|w| - t_0 mu`` is convex (a minimum) or concave (a maximum) closes at once about the extreme's
point (:func:`_closure`: secant steps to it, then the tangent there).  Each pose's intervals are
searched level by level (bounded, then dropped within the tolerance of the pose's incumbent or halved, the new
midpoints evaluated), as the box search does; the pose's own budget (``levels`` halvings, ``cap`` live
intervals) makes it the same alone or in a batch.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import cell_errors, cos_range, curvature_bounds, imul, mn, mx, rel_angle, table_bounds, value_slope

__all__ = ["chord_face_search", "load_chord_kernels", "chord_kernels_cached", "QUANTITY_CODES", "C_KDIR",
           "C_LAMBDA_MAX", "C_LAMBDA_MIN", "C_ANISOTROPY"]

#: The quantities, as the kernel takes them (the codes of ``_form_kernels.QUANTITY_CODES``).
C_KDIR, C_LAMBDA_MAX, C_LAMBDA_MIN, C_ANISOTROPY = 0, 1, 2, 3


@njit(cache=True, error_model="numpy", _nrt=False)
def _chord_concave_max(w10, w11, mu1, w20, w21, mu2):
    r"""The maximum over ``s`` in ``[0, 1]`` of ``g(s) = mu(s) - |w(s)|`` along the chord ``(w, mu)(s) = (1 - s)
    (w_1, mu_1) + s (w_2, mu_2)``: ``g`` is concave; with ``s_0`` the point of the line ``w(s)`` nearest to 0 and
    ``d`` that distance, ``g'(s) = 0`` at ``s_0 + dmu d / (|dw| sqrt(|dw|^2 - dmu^2))`` when ``|dmu| < |dw|``
    (else ``g`` is monotone).  The value at the clipped stationary point and at both ends, the largest."""
    g1 = mu1 - np.hypot(w10, w11)
    g2 = mu2 - np.hypot(w20, w21)
    best = mx(g1, g2)
    d0 = w20 - w10
    d1 = w21 - w11
    dmu = mu2 - mu1
    a = d0 * d0 + d1 * d1
    if a > 0.0 and dmu * dmu < a:
        s0 = -(w10 * d0 + w11 * d1) / a
        p0 = w10 + s0 * d0
        p1 = w11 + s0 * d1
        dist = np.hypot(p0, p1)
        s = s0 + dmu * dist / (np.sqrt(a) * np.sqrt(a - dmu * dmu))
        if s > 0.0 and s < 1.0:
            best = mx(best, mu1 + s * dmu - np.hypot(w10 + s * d0, w11 + s * d1))
    return best


#: The entries of a point (``_point``'s ``out``): ``w``, ``mu``, ``k_d``, their rates along the segment, the
#: quantity's value error and its rate's error.
Q_W0, Q_W1, Q_MU, Q_KD, Q_DW0, Q_DW1, Q_DMU, Q_DKD, Q_ERR, Q_DERR = range(10)
Q_SIZE = 10


@njit(cache=True, error_model="numpy", _nrt=False)
def _point(f, v, offset, basis, WE, cw, quantity, pk, out):
    """The quantity's entries at ``v`` on face ``f`` from the tables, into ``out`` (``Q_SIZE``,): ``(w_1, w_2,
    mu)``, ``k_d`` (only it for ``C_KDIR``), their rates ``d / dv`` and the error bounds of the quantity and of
    its rate (the tables' value and slope errors: ``sum_s kerr_s (a_s . d)^2`` for ``k_d``, ``2 sum_s kerr_s
    mh_s`` for an eigenvalue, and ``|b_s|`` times the slope errors); returns the quantity's value."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    S = offset.shape[1]
    for i in range(Q_SIZE):
        out[i] = 0.0
    for j in range(S):
        tb = joint[j]
        b = basis[f, j]
        t = offset[f, j] + b * v
        t = mn(mx(t, -cap_t[tb]), cap_t[tb])
        k, dk = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, tb, t)
        ke, se = cell_errors(cap_t, h_t, cells_t, soff, sp, log2, tb, t)
        if quantity == C_KDIR:
            out[Q_KD] += k * cw[f, j]
            out[Q_DKD] += dk * b * cw[f, j]
            out[Q_ERR] += ke * cw[f, j]
            out[Q_DERR] += se * np.abs(b) * cw[f, j]
        else:
            out[Q_W0] += k * WE[f, j, 0]
            out[Q_W1] += k * WE[f, j, 1]
            out[Q_MU] += k * WE[f, j, 2]
            out[Q_DW0] += dk * b * WE[f, j, 0]
            out[Q_DW1] += dk * b * WE[f, j, 1]
            out[Q_DMU] += dk * b * WE[f, j, 2]
            out[Q_ERR] += 2.0 * ke * WE[f, j, 2]
            out[Q_DERR] += 2.0 * se * np.abs(b) * WE[f, j, 2]
    return _value(out, quantity)


@njit(cache=True, error_model="numpy", _nrt=False)
def _value(q, quantity):
    """The quantity at a point's entries ``q``."""
    if quantity == C_KDIR:
        return q[Q_KD]
    if quantity == C_LAMBDA_MAX:
        return q[Q_MU] + np.hypot(q[Q_W0], q[Q_W1])
    if quantity == C_LAMBDA_MIN:
        return q[Q_MU] - np.hypot(q[Q_W0], q[Q_W1])
    return _ratio(np.hypot(q[Q_W0], q[Q_W1]) / q[Q_MU])


@njit(cache=True, error_model="numpy", _nrt=False)
def _ratio(t):
    """The anisotropy ``(1 + t) / (1 - t)`` at ``t = |w| / mu`` (``+inf`` from ``t >= 1``: no definite ``K_x``)."""
    return (1.0 + t) / (1.0 - t) if t < 1.0 else np.inf


@njit(cache=True, error_model="numpy", _nrt=False)
def _rate(q, quantity):
    """The quantity's rate ``d / dv`` at a point's entries ``q`` (an eigenvalue's: ``mu' -+ w . w' / |w|``; the
    anisotropy's through ``t = |w| / mu``: ``t' = (w . w' / |w| mu - |w| mu') / mu^2``, of its sign; NaN where ``w =
    0``, an isotropic ``K_x``, where it has none)."""
    if quantity == C_KDIR:
        return q[Q_DKD]
    r = np.hypot(q[Q_W0], q[Q_W1])
    if not (r > 0.0):
        return np.nan
    dr = (q[Q_W0] * q[Q_DW0] + q[Q_W1] * q[Q_DW1]) / r
    if quantity == C_ANISOTROPY:  # the rate of t = |w| / mu, of the anisotropy's sign
        mu = q[Q_MU]
        return (dr * mu - r * q[Q_DMU]) / (mu * mu)
    return q[Q_DMU] + dr if quantity == C_LAMBDA_MAX else q[Q_DMU] - dr


@njit(cache=True, error_model="numpy", _nrt=False)
def _rate_range(A, B, M, D):
    """Bounds of ``g'`` over an interval of length ``D`` from its ends' rates ``A``, ``B`` and ``|g''| <= M``:
    ``g'(v) >= max(A - M (v - v_1), B - M (v_2 - v))``, least where the two meet, and likewise from above.  Rates
    further apart than ``M D`` (their table errors: no such ``g``) give ``[min(A, B), max(A, B)]``: the true rates,
    within ``de`` of them and at most ``M D`` apart, have ``(A' + B' - M D) / 2 >= min(A, B) - de`` (the caller
    widens by ``de``)."""
    if np.abs(A - B) <= M * D:
        return 0.5 * (A + B - M * D), 0.5 * (A + B + M * D)
    return mn(A, B), mx(A, B)


@njit(cache=True, error_model="numpy", _nrt=False)
def _chord_nearest(q1, q2):
    """The distance from ``w = 0`` of the chord between the ends' ``w`` (its nearest point, clipped to the chord),
    with the chord's ``dw = w_2 - w_1`` (two components), ``|dw|^2`` and ``w_1 . dw``."""
    d0 = q2[Q_W0] - q1[Q_W0]
    d1 = q2[Q_W1] - q1[Q_W1]
    a = d0 * d0 + d1 * d1
    b = q1[Q_W0] * d0 + q1[Q_W1] * d1
    s = mn(mx(-b / a, 0.0), 1.0) if a > 0.0 else 0.0
    return np.hypot(q1[Q_W0] + s * d0, q1[Q_W1] + s * d1), d0, d1, a, b


@njit(cache=True, error_model="numpy", _nrt=False)
def _torque_curvature(f, j, v1, v2, offset, basis, pk):
    """Spring ``j``'s torque range ``[lo, hi]`` over ``[v1, v2]`` on face ``f`` and its table's enclosure of
    ``kappa''`` there (:func:`~._kernels.curvature_bounds`): ``lo, hi, c_lo, c_hi, smooth``."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    b = basis[f, j]
    ta = offset[f, j] + b * v1
    tz = offset[f, j] + b * v2
    lo = mn(ta, tz)
    hi = mx(ta, tz)
    c_lo, c_hi, smooth = curvature_bounds(cap_t, h_t, cells_t, voff, soff, slopes, sp, log2, joint[j], lo, hi)
    return lo, hi, c_lo, c_hi, smooth


@njit(cache=True, error_model="numpy", _nrt=False)
def _interval_bound(f, v1, v2, q1, q2, offset, basis, WE, cw, quantity, sign, pk):
    """The bound on the searched side (``sign`` +1: above, -1: below) of the quantity over ``[v1, v2]`` on face
    ``f``, from the chord of the ends' entries ``q1``, ``q2`` (``Q_SIZE``,); where the quantity's rate keeps its
    sign over the interval, its extreme there is an end's value.  Returns the bound and ``M``, the springs'
    curvature bounds summed with the quantity's weights (``mh_s`` for the eigenvalues and the anisotropy: what
    :func:`_closure_bound` reads; NaN where a torque range crosses a kink and the bound is infinite)."""
    S = offset.shape[1]
    D = v2 - v1
    # lambda_min's maximum and lambda_max's minimum: the eigenvalue is concave (convex) in K, so at every point it is
    # at most (least) v^T K v for the chord point's eigenvector v, that is the chord's eigenvalue plus sum_s (kappa_s -
    # its chord) (a_s . v)^2, each spring within |kappa_s''| b_s^2 D^2 / 8 of its chord.  (a_s . v)^2 = mh_s -+ wh_s .
    # u for u = w / |w| (-: the bottom eigenvector, +: the top one), and u sweeps the arc between the ends' directions
    # along the chord (where it keeps off w = 0): each spring's weight is its largest over that arc
    one_sided = (quantity == C_LAMBDA_MIN and sign > 0) or (quantity == C_LAMBDA_MAX and sign < 0)
    eigen = quantity == C_LAMBDA_MIN or quantity == C_LAMBDA_MAX
    w_near = _chord_nearest(q1, q2)[0] if eigen else 0.0  # the chord's least |w|
    arc = False
    u10 = u11 = u20 = u21 = turn = 0.0
    if one_sided:
        r1 = np.hypot(q1[Q_W0], q1[Q_W1])
        r2 = np.hypot(q2[Q_W0], q2[Q_W1])
        # off w = 0 by more than the round-off of the ends' directions (1e-9 of |w|): the arc is the shorter one
        if w_near > 1e-9 * mx(r1, r2):
            arc = True
            u10, u11 = q1[Q_W0] / r1, q1[Q_W1] / r1
            u20, u21 = q2[Q_W0] / r2, q2[Q_W1] / r2
            turn = u10 * u21 - u11 * u20  # > 0: counter-clockwise from u1 to u2
    side = -1.0 if quantity == C_LAMBDA_MIN else 1.0
    M = 0.0
    # each spring's kappa_s(t_s(v)) leaves its chord by (v - v1) (v2 - v) / 2 times -kappa_s'' b_s^2: above it by at
    # most max(0, -c_lo) b_s^2 D^2 / 8, below by max(0, c_hi) b_s^2 D^2 / 8 (a convex stiffness stays below its chord);
    # the sums of these, weighted as the quantity reads the stiffnesses on the searched side
    up = sign > 0
    sag = 0.0
    # the anisotropy's: w'' = sum_s kappa_s'' b_s^2 wh_s and mu'' with every kappa_s'' its enclosure's middle plus at
    # most its half-width, so |w''| <= |sum_s mid_s b_s^2 wh_s| + sum_s rad_s b_s^2 mh_s (<= M): where the middles
    # cancel (an isotropic K_x all along the segment, the centre of 3R^RR) the sag of w is third order
    wm0 = 0.0
    wm1 = 0.0
    mm = 0.0
    rad = 0.0
    for j in range(S):
        b = basis[f, j]
        if b == 0.0:
            continue
        c_lo, c_hi, smooth = _torque_curvature(f, j, v1, v2, offset, basis, pk)[2:]
        if not smooth:
            return (np.inf if sign > 0 else -np.inf), np.nan
        curv = mx(np.abs(c_lo), np.abs(c_hi))
        wgt = cw[f, j] if quantity == C_KDIR else WE[f, j, 2]
        M += curv * b * b * wgt
        if quantity == C_ANISOTROPY:
            mid = 0.5 * (c_lo + c_hi) * b * b
            wm0 += mid * WE[f, j, 0]
            wm1 += mid * WE[f, j, 1]
            mm += mid * WE[f, j, 2]
            rad += 0.5 * (c_hi - c_lo) * b * b * WE[f, j, 2]
        dev = (mx(0.0, -c_lo) if up else mx(0.0, c_hi)) * b * b * (D * D * 0.125)
        if quantity == C_KDIR:
            sag += dev * cw[f, j]  # k_d is linear in the stiffnesses, with weights (a_s . d)^2 >= 0
            continue
        mh = WE[f, j, 2]
        # Weyl: an eigenvalue moves by at most the spectral norm, sum_s |dev_s| |a_s|^2; on the one-sided side each
        # spring by its eigenvector weight
        weight = 2.0 * mh
        if arc and mh > 0.0:  # (only on the one-sided side)
            # the largest of side * wh . u over the arc: an end's, or mh where the arc holds wh's direction (side
            # +1) or its opposite (side -1)
            g0 = side * WE[f, j, 0] / mh
            g1 = side * WE[f, j, 1] / mh
            inside = (turn * (u10 * g1 - u11 * g0) >= 0.0) and (turn * (g0 * u21 - g1 * u20) >= 0.0) and \
                (g0 * (u10 + u20) + g1 * (u11 + u21) >= 0.0)
            top = 1.0 if inside else mx(g0 * u10 + g1 * u11, g0 * u20 + g1 * u21)
            weight = mn(mh * (1.0 + top) * (1.0 + 1e-12), 2.0 * mh)
        sag += dev * weight
    e1 = q1[Q_ERR]
    e2 = q2[Q_ERR]
    f1 = _value(q1, quantity)
    f2 = _value(q2, quantity)
    # the rate's bounds over the interval from the ends' rates and a bound of |g''|: k_d's is M (linear in kappa);
    # an eigenvalue's |mu''| + |w''| + |w'|^2 / |w| (the curvature of |w|), with |w''|, |mu''| <= M and |w| and
    # |w'| bounded over the interval by the chord's
    if quantity == C_ANISOTROPY:
        # widened by 1e-12 of M for the round-off of the middles' sums
        Mw = mn(M, np.hypot(wm0, wm1) + rad + 1e-12 * M)
        Mmu = mn(M, np.abs(mm) + rad + 1e-12 * M)
        return _anisotropy_bound(v1, v2, q1, q2, M, Mw, Mmu, sign), M
    ue = 0.0  # an eigenvalue's rate reads w / |w| at the ends: its error from w's moves it by |w'| e / |w|
    if quantity == C_KDIR:
        Mg = M
    else:
        sag_w = M * D * D * 0.125 + mx(e1, e2)
        w_min = w_near - sag_w
        dw_max = mx(np.hypot(q1[Q_DW0], q1[Q_DW1]), np.hypot(q2[Q_DW0], q2[Q_DW1])) + M * D + \
            mx(q1[Q_DERR], q2[Q_DERR])
        Mg = 2.0 * M + dw_max * dw_max / w_min if w_min > 0.0 else np.inf
        ue = dw_max * mx(e1, e2) / w_min if w_min > 0.0 else np.inf
    A = _rate(q1, quantity)
    B = _rate(q2, quantity)
    if np.isfinite(Mg) and np.isfinite(A) and np.isfinite(B):
        lo, hi = _rate_range(A, B, Mg, D)
        de = mx(q1[Q_DERR], q2[Q_DERR])
        # widened by the slopes' table errors and 1e-12 of the rates for round-off
        wide = de + ue + 1e-12 * (np.abs(A) + np.abs(B) + Mg * D)
        if lo - wide > 0.0 or hi + wide < 0.0:
            up = lo - wide > 0.0  # increasing: the maximum at v2, the minimum at v1
            if (sign > 0) == up:
                return f2 + sign * (e2 + 1e-12 * np.abs(f2)), M
            return f1 + sign * (e1 + 1e-12 * np.abs(f1)), M
    # the quantity's move off the chord's (the signed sags above), and the ends' table errors
    err = sag + mx(e1, e2)
    if quantity == C_KDIR:
        ext = mx(f1, f2) if sign > 0 else mn(f1, f2)
        scale = np.abs(f1) + np.abs(f2)
    else:
        r1 = np.hypot(q1[Q_W0], q1[Q_W1])
        r2 = np.hypot(q2[Q_W0], q2[Q_W1])
        scale = np.abs(q1[Q_MU]) + np.abs(q2[Q_MU]) + r1 + r2
        if quantity == C_LAMBDA_MAX:
            if sign > 0:
                ext = mx(f1, f2)  # convex along the chord: an end
            else:
                ext = -_chord_concave_max(q1[Q_W0], q1[Q_W1], -q1[Q_MU], q2[Q_W0], q2[Q_W1], -q2[Q_MU])
        else:
            if sign > 0:
                ext = _chord_concave_max(q1[Q_W0], q1[Q_W1], q1[Q_MU], q2[Q_W0], q2[Q_W1], q2[Q_MU])
            else:
                ext = mn(f1, f2)  # concave along the chord: an end
    # widened by 1e-12 of the terms for the round-off of the chord's extreme
    return ext + sign * (err + 1e-12 * scale), M


@njit(cache=True, error_model="numpy", _nrt=False)
def _anisotropy_bound(v1, v2, q1, q2, M, Mw, Mmu, sign):
    r"""The anisotropy's bound over ``[v1, v2]`` (``sign`` as :func:`_interval_bound`'s) from the chord of the ends'
    ``F = (w, mu)``, ``M = sum_s |kappa_s''| b_s^2 mh_s`` over it, ``Mw`` and ``Mmu`` (at most ``M``) bounds of
    ``|w''|`` and ``|mu''|`` over it.

    ``|w''|`` and ``|mu''|`` are at most ``M`` (``|wh_s| = mh_s``), so at each point ``w`` and ``mu`` are within
    ``delta_w = Mw D^2 / 8 + e / 2`` and ``delta_mu = Mmu D^2 / 8 + e / 2`` of the chord's (``e / 2 = sum_s kerr_s
    mh_s``: the ends' table errors).  Then ``t = |w| / mu <= (|w_L| + delta_w) / (mu_L - delta_mu)``, quasi-convex
    along the chord (``|w_L| + delta_w <= tau (mu_L - delta_mu)`` is convex): its largest at an end; and ``t >= (|w_L|
    - delta_w) / (mu_L + delta_mu) >= (t_L mu_min - delta_w) / (mu_min + delta_mu)`` (increasing in ``t_L`` and
    ``mu_L``), with ``t_L`` at the chord's least: ``t`` is quasi-convex
    along the chord, least at an end or where ``d t^2 / ds = 0``, ``s = (c dmu - b mu_1) / (a mu_1 - b dmu)`` (``a =
    |dw|^2``, ``b = w_1 . dw``, ``c = |w_1|^2``).  Where ``t``'s rate keeps its sign over the interval (from the ends'
    rates and ``|t''| <= (2 M + |w'|^2 / |w|) / mu + 4 |F'|^2 / mu^2``, with ``|w|``, ``mu`` at their least and
    ``|w'|``, ``|mu'|`` at their largest over the interval) the extreme is an end's value, within its table error."""
    D = v2 - v1
    e = 0.5 * mx(q1[Q_ERR], q2[Q_ERR])
    delta = M * D * D * 0.125 + e  # the rate test's, as before
    delta_w = Mw * D * D * 0.125 + e
    delta_mu = Mmu * D * D * 0.125 + e
    w10, w11, mu1 = q1[Q_W0], q1[Q_W1], q1[Q_MU]
    w20, w21, mu2 = q2[Q_W0], q2[Q_W1], q2[Q_MU]
    r1 = np.hypot(w10, w11)
    r2 = np.hypot(w20, w21)
    mu_min = mn(mu1, mu2)
    if not (mu_min - delta > 0.0):
        return np.inf if sign > 0 else 1.0
    dmu = mu2 - mu1
    c = w10 * w10 + w11 * w11
    # the chord's least |w| (the rate test's |w|_min)
    near, d0, d1, a, b = _chord_nearest(q1, q2)
    rho_min = near - delta
    if rho_min > 0.0:
        dmax = mx(mx(np.hypot(q1[Q_DW0], q1[Q_DW1]), np.hypot(q2[Q_DW0], q2[Q_DW1])),
                  mx(np.abs(q1[Q_DMU]), np.abs(q2[Q_DMU]))) + M * D + mx(q1[Q_DERR], q2[Q_DERR])
        lo_mu = mu_min - delta
        Mt = (2.0 * M + dmax * dmax / rho_min) / lo_mu + 4.0 * dmax * dmax / (lo_mu * lo_mu)
        A = _rate(q1, C_ANISOTROPY)
        B = _rate(q2, C_ANISOTROPY)
        if np.isfinite(Mt) and np.isfinite(A) and np.isfinite(B):
            lo, hi = _rate_range(A, B, Mt, D)
            # the ends' rates' errors: their slopes' (mu and |w|'s rates, over mu) and their values' (w / |w|, the
            # quotient), generously
            wide = 2.0 * (mx(q1[Q_DERR], q2[Q_DERR]) + dmax * e / mn(rho_min, lo_mu)) / lo_mu + \
                1e-12 * (np.abs(A) + np.abs(B) + Mt * D)
            if lo - wide > 0.0 or hi + wide < 0.0:
                up = lo - wide > 0.0
                rr, mm = (r2, mu2) if (sign > 0) == up else (r1, mu1)
                if sign > 0:
                    return _ratio((rr + e) / (mm - e) * (1.0 + 1e-12))
                return _ratio(mx((rr - e) / (mm + e) * (1.0 - 1e-12), 0.0))
    if not (mu_min - delta_mu > 0.0):
        return np.inf if sign > 0 else 1.0
    if sign > 0:
        t_hi = mx((r1 + delta_w) / (mu1 - delta_mu), (r2 + delta_w) / (mu2 - delta_mu))
        return _ratio(t_hi * (1.0 + 1e-12))
    t_min = mn(r1 / mu1, r2 / mu2)
    den = a * mu1 - b * dmu
    if den != 0.0:
        s = (c * dmu - b * mu1) / den
        if s > 0.0 and s < 1.0:
            t_min = mn(t_min, np.hypot(w10 + s * d0, w11 + s * d1) / (mu1 + s * dmu))
    return _ratio(mx((t_min * mu_min - delta_w) / (mu_min + delta_mu) * (1.0 - 1e-12), 0.0))


#: Secant steps (Illinois) on ``t'`` in :func:`_closure`: from the bracket of an interval on which ``|w| - t_0 mu`` is
#: convex (concave) they reach the critical point to round-off in some 5 to 8 steps.
_CLOSURE_STEPS = 12
#: From this halving of a pose's segments on, an interval whose rate at an end points away from the extreme (its
#: extreme at that end, where the rate test could not tell) is closed about that end too (:func:`_closure_bound`):
#: the intervals that border a closed extreme, halved otherwise until their sag fell within the tolerance.  Before
#: it the attempts cost more than they saved (200 poses of geometry A, the anisotropy's segments, both extremes:
#: 3R^RR 8,393 -> 6,928 intervals and 8.3 -> 7.8 ms without a load, 15,349 -> 11,035 and 13.9 -> 12.6 ms under (0,
#: -5); the edges of 4R^RR and 2R^R^R 3-10% fewer, the same time; from the first halving on, the intervals fell
#: further but the time rose by 10-25%).
_CLOSURE_END_LEVEL = 4


@njit(cache=True, error_model="numpy", _nrt=False)
def _ratio_curvature(f, v1, v2, q1, q2, offset, basis, WE, pk, t_lo, t_hi, M):
    r"""An enclosure of ``g''`` over ``[v1, v2]`` on face ``f`` for ``g = |w| - t_0 mu`` and every ``t_0`` in ``[t_lo,
    t_hi]``, from the ends' entries ``q1``, ``q2`` (``M = sum_s |kappa_s''| b_s^2 mh_s`` over the interval); NaN, NaN
    where it is not known (``w`` may vanish on the interval, or a torque range crosses a kink of a law).

    With ``theta`` the angle of ``w`` and ``phi_s`` that of ``wh_s``, ``|w|'' = w^ . w'' + (w^_perp . w')^2 / |w|``,
    ``w'' = sum_s kappa_s'' b_s^2 wh_s`` and ``mu'' = sum_s kappa_s'' b_s^2 mh_s``, so

    .. math:: g'' = \sum_s \kappa_s'' b_s^2 m_s (\cos(\theta - \phi_s) - t_0)
              + \frac{(\sum_s \kappa_s' b_s m_s \sin(\phi_s - \theta))^2}{|w|}

    (``m_s = mh_s = |wh_s|``).  ``kappa_s''`` and ``kappa_s'`` are enclosed over the spring's torques by its table
    (:func:`~._kernels.curvature_bounds`, :func:`~._kernels.table_bounds`); ``theta`` lies within ``asin(delta /
    near)`` of the chord's angles (``w`` is within ``delta = M D^2 / 8 + e`` of the chord between the ends' ``w``,
    whose angles run monotonically between the ends' where it misses 0, ``near`` its least ``|w|``), and ``|w|`` in
    ``[near - delta, max |w_end| + delta]``.  Widened by ``1e-10`` of the terms for round-off."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    S = offset.shape[1]
    D = v2 - v1
    e = 0.5 * mx(q1[Q_ERR], q2[Q_ERR])
    delta = M * D * D * 0.125 + e
    near = _chord_nearest(q1, q2)[0]
    if not (near - delta > 0.0):
        return np.nan, np.nan
    th1 = np.arctan2(q1[Q_W1], q1[Q_W0])
    dth = rel_angle(q2[Q_W1], q2[Q_W0], th1)  # the shorter arc (the chord misses w = 0)
    beta = np.arcsin(mn(delta / near, 1.0)) * (1.0 + 1e-12) + 1e-15
    a_lo = mn(th1, th1 + dth) - beta
    a_hi = mx(th1, th1 + dth) + beta
    if not (a_hi - a_lo < np.pi):
        return np.nan, np.nan
    w_lo = near - delta
    w_hi = mx(np.hypot(q1[Q_W0], q1[Q_W1]), np.hypot(q2[Q_W0], q2[Q_W1])) + delta
    g_lo = 0.0
    g_hi = 0.0
    p_lo = 0.0
    p_hi = 0.0
    scale = 0.0
    for j in range(S):
        b = basis[f, j]
        if b == 0.0:
            continue
        lo_t, hi_t, c_lo, c_hi, smooth = _torque_curvature(f, j, v1, v2, offset, basis, pk)
        if not smooth:
            return np.nan, np.nan
        s_lo, s_hi = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, joint[j], lo_t, hi_t,
                                  False)[2:]
        mh = WE[f, j, 2]
        phi = np.arctan2(WE[f, j, 1], WE[f, j, 0])
        cl, ch = cos_range(a_lo - phi, a_hi - phi)
        x_lo, x_hi = imul(c_lo, c_hi, mh * (cl - t_hi), mh * (ch - t_lo))
        g_lo += x_lo * b * b
        g_hi += x_hi * b * b
        # sin(phi - theta) = cos(phi - theta - pi / 2), with phi - theta in [phi - a_hi, phi - a_lo]
        sl, sh = cos_range(phi - a_hi - 0.5 * np.pi, phi - a_lo - 0.5 * np.pi)
        k_lo, k_hi = imul(s_lo, s_hi, b * mh, b * mh)
        y_lo, y_hi = imul(k_lo, k_hi, sl, sh)
        p_lo += y_lo
        p_hi += y_hi
        scale += (mx(np.abs(c_lo), np.abs(c_hi)) * b * b + mx(np.abs(s_lo), np.abs(s_hi)) * np.abs(b)) * mh * 2.0
    r_lo = mx(mx(p_lo, -p_hi), 0.0)  # the least |w^_perp . w'|
    r_hi = mx(p_lo * p_lo, p_hi * p_hi)
    wide = 1e-10 * (scale * (1.0 + t_hi) + r_hi / w_lo)
    return g_lo + r_lo * r_lo / w_hi - wide, g_hi + r_hi / w_lo + wide


@njit(cache=True, error_model="numpy", _nrt=False)
def _closure(f, v1, v2, q1, q2, A, B, offset, basis, WE, cw, pk, sign, M, t_lo, t_hi, mode, qm, qs):
    r"""The anisotropy's bound over ``[v1, v2]`` on face ``f`` (``sign`` -1: from below, for a minimum; +1: from
    above) where ``g = |w| - t_0 mu`` is convex (a minimum) or concave (a maximum) over the interval for every ``t_0``
    in ``[t_lo, t_hi]`` (:func:`_ratio_curvature`), about the point ``v*`` where the extreme of ``t = |w| / mu`` over
    the interval lies: an end (``mode`` 1: ``v1``, 2: ``v2``) whose rate is 0 (``v = 0`` of a mirror-symmetric space,
    where ``t`` is even) or points away from the extreme (its tangent then only helps the bound), or (``mode`` 0) the
    critical point between ends whose rates ``A``, ``B`` have the signs of a minimum (``A < 0 < B``) or a maximum,
    found by secant steps on ``t'`` (``qm`` scratch, ``qs`` its entries).

    With ``t_0 = t* = t(v*)`` in ``[t_lo, t_hi]``, ``g(v*) = 0`` and ``g'(v*) = mu t'(v*)``; convexity gives ``g(v) >= g(v*)
    + g'(v*) (v - v*)`` on the interval (concavity the reverse), and with the tables' errors of ``g(v*)`` (``E = e (1
    + t*)``) and of ``g'(v*)`` (``G``: ``w'``'s and ``mu'``'s slope errors, and ``w^``'s from ``w``'s error ``e``),
    ``t = t* + g / mu`` lies beyond ``t* -+ (E + max over the interval of -+(g'(v*) +- G)(v - v*)) / mu_lo``, ``mu_lo``
    the least ``mu`` over it (the chord's, less ``delta``).  Returns that bound and ``v*`` and the anisotropy there,
    each ``(1 + t) / (1 - t)``; NaN, NaN, NaN where it does not apply (the bound is then the chord's)."""
    r_lo, r_hi = _ratio_curvature(f, v1, v2, q1, q2, offset, basis, WE, pk, t_lo, t_hi, M)
    if not ((sign < 0 and r_lo > 0.0) or (sign > 0 and r_hi < 0.0)):
        return np.nan, np.nan, np.nan
    vs = np.nan
    steps = _CLOSURE_STEPS
    if mode != 0:  # the extreme at an end: no steps
        vs = v1 if mode == 1 else v2
        for i in range(Q_SIZE):
            qs[i] = q1[i] if mode == 1 else q2[i]
        steps = 0
    a = v1
    fa = A
    b = v2
    fb = B
    best = np.inf
    side = 0
    for _ in range(steps):
        v = b - fb * (b - a) / (fb - fa)
        if not (v > a and v < b):
            v = 0.5 * (a + b)
        _point(f, v, offset, basis, WE, cw, C_ANISOTROPY, pk, qm)
        rv = _rate(qm, C_ANISOTROPY)
        if not np.isfinite(rv):
            return np.nan, np.nan, np.nan
        if np.abs(rv) < best:
            best = np.abs(rv)
            vs = v
            for i in range(Q_SIZE):
                qs[i] = qm[i]
        if rv == 0.0:
            break
        if (rv > 0.0) == (fb > 0.0):
            b = v
            fb = rv
            if side == -1:
                fa *= 0.5  # Illinois: the end kept twice has its rate halved
            side = -1
        else:
            a = v
            fa = rv
            if side == 1:
                fb *= 0.5
            side = 1
        if not (b - a > 1e-15 * (np.abs(v1) + np.abs(v2) + (v2 - v1))):
            break
    if not np.isfinite(vs):
        return np.nan, np.nan, np.nan
    w = np.hypot(qs[Q_W0], qs[Q_W1])
    mu = qs[Q_MU]
    e = 0.5 * qs[Q_ERR]
    de = 0.5 * qs[Q_DERR]
    if not (mu > 0.0 and w - e > 0.0):
        return np.nan, np.nan, np.nan
    ts = w / mu
    if not (ts >= t_lo and ts <= t_hi):
        return np.nan, np.nan, np.nan
    D = v2 - v1
    mu_lo = mn(q1[Q_MU], q2[Q_MU]) - M * D * D * 0.125 - 0.5 * mx(q1[Q_ERR], q2[Q_ERR])
    if not (mu_lo > 0.0):
        return np.nan, np.nan, np.nan
    gp = mu * _rate(qs, C_ANISOTROPY)  # g'(v*) by the tables
    G = de * (1.0 + ts) + 2.0 * e * (np.hypot(qs[Q_DW0], qs[Q_DW1]) + de) / (w - e)
    x_lo, x_hi = imul(gp - G, gp + G, v1 - vs, v2 - vs)
    shift = (e * (1.0 + ts) + (mx(-x_lo, 0.0) if sign < 0 else mx(x_hi, 0.0))) / mu_lo + 1e-12 * ts
    if sign < 0:
        return _ratio(mx(ts - shift, 0.0)), vs, _ratio(ts)
    return _ratio(ts + shift), vs, _ratio(ts)


@njit(cache=True, error_model="numpy", _nrt=False)
def _closure_bound(f, v1, v2, q1, q2, o, M, offset, basis, WE, cw, pk, sign, ends, qm, qs):
    """:func:`_closure` of the anisotropy's interval ``[v1, v2]`` whose chord bound ``o`` (the optimistic score,
    ``sign`` times the anisotropy) did not settle it, with ``M`` as :func:`_interval_bound` gave it: where its extreme
    lies if ``|w| - t_0 mu`` is convex (concave) over it (the critical point between ends whose rates bracket one; an
    end whose rate is 0 or, with ``ends``, points away from the extreme) and the range of ``t`` there; NaN, NaN, NaN
    where it does not apply."""
    A = _rate(q1, C_ANISOTROPY)
    B = _rate(q2, C_ANISOTROPY)
    if not (np.isfinite(A) and np.isfinite(B)):
        return np.nan, np.nan, np.nan
    r1 = np.hypot(q1[Q_W0], q1[Q_W1]) / q1[Q_MU]
    r2 = np.hypot(q2[Q_W0], q2[Q_W1]) / q2[Q_MU]
    mode = -1
    t_lo = 0.0
    t_hi = 0.0
    if (sign < 0 and A >= 0.0) or (sign > 0 and A <= 0.0):
        if A == 0.0 or ends:
            mode = 1
            t_lo = r1
            t_hi = r1
    elif (sign < 0 and B <= 0.0) or (sign > 0 and B >= 0.0):
        if B == 0.0 or ends:
            mode = 2
            t_lo = r2
            t_hi = r2
    else:
        # a critical point inside: t there beyond the chord's bound (o, converted to t) on the searched side, within
        # the ends' values on the other
        mode = 0
        ob = sign * o
        tb = (ob - 1.0) / (ob + 1.0) if np.isfinite(ob) else 1.0
        if sign < 0:
            t_lo = mx(tb, 0.0)
            t_hi = mn(r1, r2)
        else:
            t_lo = mx(r1, r2)
            t_hi = mn(tb, 1.0)
    if mode < 0 or not (t_lo <= t_hi) or not np.isfinite(M):
        return np.nan, np.nan, np.nan
    return _closure(f, v1, v2, q1, q2, A, B, offset, basis, WE, cw, pk, sign, M, t_lo, t_hi, mode, qm, qs)


@njit(cache=True, error_model="numpy", nogil=True)
def chord_face_search(C, valid, offset, basis, caps, WE, cw, quantity, sign, floor0, pk, tol, levels, cap,
                      best, best_face, best_v, settled, open_, feasible, counts):
    """The certified extreme of a quantity over every pose's ``C`` segments (faces ``P C .. P C + C - 1``).

    Parameters
    ----------
    C : int
        Segments per pose; ``valid`` (F,) which of them are faces (``F = N C``).
    offset, basis : ndarray, shape (F, S)
        Spring torques ``offset + basis v`` along each segment; ``caps`` (S,) their bounds.
    WE : ndarray, shape (F, S, 3)
        ``(wh_s, mh_s)`` of every segment's springs; ``cw`` (F, S) the weights ``(a_s . d)^2`` of ``k_d``.
    quantity : int
        ``C_KDIR``, ``C_LAMBDA_MAX`` or ``C_LAMBDA_MIN``; ``sign`` +1 for a maximum, -1 for a minimum.
    floor0 : bool
        Only ``v >= 0`` (a mirror-symmetric 1-D space: the other half holds the same values).
    pk : tuple
        The packed tables (``PackedTables.arrays``).
    tol : float
        Relative: an interval is dropped once its bound is within ``tol |incumbent|`` of its pose's incumbent.
    levels, cap : int
        The budget of every pose: halvings, and live intervals.
    best : ndarray, shape (N,)
        In and out: every pose's incumbent score (``sign * f``, ``-inf``: none).
    best_face, best_v : ndarray, shape (N,)
        Out: the segment and coordinate of a new incumbent (``best_face`` -1: the incumbent did not change).
    settled : ndarray, shape (N,)
        Out: the largest optimistic score of the intervals dropped or left open.
    open_, feasible : ndarray of bool, shape (N,)
        Out: the pose's budget ran out (its bound is not certified); the pose has a feasible segment.
    counts : ndarray of int, shape (N,)
        Out: intervals bounded per pose.
    """
    N = best.size
    S = offset.shape[1]
    n_max = 2 * cap + 2 * C
    fa = np.empty(n_max, dtype=np.int64)
    va = np.empty(n_max)
    vb = np.empty(n_max)
    qa = np.empty((n_max, Q_SIZE))
    qb = np.empty((n_max, Q_SIZE))
    fa2 = np.empty(n_max, dtype=np.int64)
    va2 = np.empty(n_max)
    vb2 = np.empty(n_max)
    qa2 = np.empty((n_max, Q_SIZE))
    qb2 = np.empty((n_max, Q_SIZE))
    qm = np.empty(Q_SIZE)
    qs = np.empty(Q_SIZE)
    keep = np.empty(n_max, dtype=np.bool_)
    for P in range(N):
        best_face[P] = -1
        best_v[P] = np.nan
        settled[P] = -np.inf
        open_[P] = False
        feasible[P] = False
        counts[P] = 0
        n = 0
        for c in range(C):
            f = P * C + c
            if not valid[f]:
                continue
            lo = -np.inf
            hi = np.inf
            ok = True
            for j in range(S):
                b = basis[f, j]
                o = offset[f, j]
                if not np.isfinite(o) or not np.isfinite(b):
                    ok = False
                    break
                if np.abs(b) <= 1e-14:
                    # parallel to the segment: holds along all of it or nowhere (1e-12 slack, as the vertices')
                    if np.abs(o) > caps[j] * (1.0 + 1e-12):
                        ok = False
                        break
                    continue
                x = (-caps[j] - o) / b
                y = (caps[j] - o) / b
                lo = mx(lo, mn(x, y))
                hi = mn(hi, mx(x, y))
            if floor0:
                lo = mx(lo, 0.0)
            if not ok or not (lo <= hi) or not np.isfinite(lo) or not np.isfinite(hi):
                continue
            feasible[P] = True
            fa[n] = f
            va[n] = lo
            vb[n] = hi
            for end in range(2):
                v = lo if end == 0 else hi
                val = _point(f, v, offset, basis, WE, cw, quantity, pk, qm)
                for i in range(Q_SIZE):
                    if end == 0:
                        qa[n, i] = qm[i]
                    else:
                        qb[n, i] = qm[i]
                score = sign * val
                if score > best[P]:
                    best[P] = score
                    best_face[P] = f
                    best_v[P] = v
            n += 1
        for level in range(levels + 1):
            if n == 0:
                break
            s_best = best[P]
            margin = tol * np.abs(s_best) if (s_best - s_best) == 0.0 else np.inf
            alive = 0
            for i in range(n):
                o, M = _interval_bound(fa[i], va[i], vb[i], qa[i], qb[i], offset, basis, WE, cw, quantity, sign, pk)
                o *= sign
                counts[P] += 1
                if quantity == C_ANISOTROPY and not (o <= s_best + margin):
                    # an interval about a smooth extreme on which |w| - t mu is convex (concave) closes at once
                    # (_closure), where the chord's second-order bound would halve it until its sag fell within the
                    # tolerance; its point is feasible, a candidate
                    cb, cv, cr = _closure_bound(fa[i], va[i], vb[i], qa[i], qb[i], o, M, offset, basis, WE, cw, pk,
                                                sign, level >= _CLOSURE_END_LEVEL, qm, qs)
                    if np.isfinite(cr):
                        counts[P] += 1
                        if sign * cr > best[P]:
                            best[P] = sign * cr
                            best_face[P] = fa[i]
                            best_v[P] = cv
                            s_best = best[P]
                            margin = tol * np.abs(s_best)
                        o = mn(o, sign * cb)
                if o <= s_best + margin:
                    settled[P] = mx(settled[P], o)
                    keep[i] = False
                elif level == levels or 2 * (alive + 1) > cap:
                    settled[P] = mx(settled[P], o)  # out of budget: its bound stays in the pose's gap
                    open_[P] = True
                    keep[i] = False
                else:
                    keep[i] = True
                    alive += 1
            m = 0
            for i in range(n):
                if not keep[i]:
                    continue
                f = fa[i]
                vm = 0.5 * (va[i] + vb[i])
                val = _point(f, vm, offset, basis, WE, cw, quantity, pk, qm)
                score = sign * val
                if score > best[P]:
                    best[P] = score
                    best_face[P] = f
                    best_v[P] = vm
                for half in range(2):
                    fa2[m] = f
                    if half == 0:
                        va2[m] = va[i]
                        vb2[m] = vm
                        for k in range(Q_SIZE):
                            qa2[m, k] = qa[i, k]
                            qb2[m, k] = qm[k]
                    else:
                        va2[m] = vm
                        vb2[m] = vb[i]
                        for k in range(Q_SIZE):
                            qa2[m, k] = qm[k]
                            qb2[m, k] = qb[i, k]
                    m += 1
            # the children become the next level's intervals
            for i in range(m):
                fa[i] = fa2[i]
                va[i] = va2[i]
                vb[i] = vb2[i]
                for k in range(Q_SIZE):
                    qa[i, k] = qa2[i, k]
                    qb[i, k] = qb2[i, k]
            n = m


def load_chord_kernels(pk) -> None:
    """Compile (or load from Numba's cache) :func:`chord_face_search` with the argument types vsmlab uses
    (``pk``: packed tables of the production layout, as for ``_form_kernels.load_form_kernels``)."""
    N, C, S = 1, 1, 2
    F = N * C
    out_f = np.full(N, -np.inf)
    chord_face_search(C, np.ones(F, dtype=np.bool_), np.zeros((F, S)), np.ones((F, S)), np.ones(S),
                      np.ones((F, S, 3)), np.ones((F, S)), C_KDIR, 1.0, False, pk, 1e-6, 2, 8, out_f,
                      np.empty(N, dtype=np.int64), np.empty(N), np.empty(N), np.empty(N, dtype=np.bool_),
                      np.empty(N, dtype=np.bool_), np.empty(N, dtype=np.int64))


def chord_kernels_cached():
    """Whether :func:`chord_face_search` is in Numba's cache for its current source; None where that cannot be
    told."""
    try:
        return len(chord_face_search._cache._cache_file._load_index()) > 0
    except (AttributeError, OSError):  # another Numba cache layout: unknown
        return None


#: The kernel's quantity codes by name.
QUANTITY_CODES = {"kdir": C_KDIR, "lambda-max": C_LAMBDA_MAX, "lambda-min": C_LAMBDA_MIN, "anisotropy": C_ANISOTROPY}

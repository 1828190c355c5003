r"""The certified optimiser's compiled loops (Numba): box bounds, point values, each level's bookkeeping, and the
joint tables' interpolation and VIA co-contraction search.

:meth:`vsmlab.analysis.certified._problem.LndetProblem.boxes` bounds ``ln det K_x`` and its gradient over every
live box of a level.  In NumPy that is some hundred passes over arrays of shape (B, p) or (B, p, d), each
short, and a box costs 3-5 us (4R^RR under (0, -5)); most of it is per-call overhead and temporaries.  Here the
same arithmetic runs box by box in compiled code (:func:`box_bounds`, some 0.6 us a box): the contraction of
the box to its feasible part, the torque ranges, the joint tables' enclosures
(:class:`~vsmlab.analysis.certified._tables.EvenFunctionTable`), the natural bounds (Cauchy-Binet) or, with the
geometric term, the interval bounds of the entries of a 2x2 or 3x3 ``K`` (its determinant by cofactors,
Sylvester's criterion), the centred bounds, the monotonicity tests and the KKT tests on the touched faces
(any number up to ``d``).  The minimum's convexity bound stays in NumPy (it reads :func:`point_values`): it runs on a small part
of the boxes.
:func:`update_level` and :func:`split_boxes` keep a level's books; :func:`hermite_values`, :func:`via_search`
and :func:`via_certificate` serve the joint tables, whose VIA tables sample some 10^7 points when built.

These kernels are the one implementation of the box arithmetic in production: they cover every problem the
builders make (interpolated tables, a user's callable law's included, whose cells at a kink are refined,
:func:`refined_values`; a measured law's exact values from its PCHIP, :func:`pchip_kappa`; 2x2 and 3x3 ``K``
with or without the geometric term).  The tests keep an independent NumPy reference of the same formulas
(``tests/analysis/_reference_bounds.py``) and compare both on random boxes.  The kernels release the GIL, so
threads run them in parallel where processes cannot be forked.

The tables of a problem are packed side by side (:func:`pack_tables`): flat node values and slopes, and the
flat sparse tables of :class:`EvenFunctionTable` (levels, cells, 7), with each table's offsets.  Numba caches
the compiled code next to this file (:func:`load_kernels` fills the cache; :func:`kernels_cached` tells whether
it is filled for the current source); importing this module drops the cache of every kernel module when any of
their sources changed (:mod:`._kernel_cache`: Numba itself checks only a kernel's own file).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernel_cache import keep_current

__all__ = ["PackedTables", "pack_tables", "box_bounds", "point_values", "hermite_values",
           "refined_values", "cone_newton", "contract_box", "contract_scratch", "table_scratch", "torque_ranges", "table_bounds",
           "value_slope", "cell_value_error", "pchip_kappa", "weighted", "imul", "cos_range", "rel_angle", "mn", "mx", "via_search",
           "via_certificate", "update_level", "split_boxes", "anchor_split", "load_kernels", "kernels_cached",
           "BOX_F_ROWS", "BOX_B_ROWS", "BOX_T_ROWS"]

# The rows of box_bounds' outputs, by name: the kernel writes them and LndetProblem._compiled_bounds reads them
# (a new per-box result is a new name here, not a bare index to keep in step on both sides).
#: ``out_f`` (6, B): the bounds of ``f``, the centre's value and its enclosure, a face candidate's value.
F_LO, F_HI, F_CENTRE, F_CENTRE_LO, F_CENTRE_HI, F_FOUND = range(6)
#: ``out_b`` (7, B): kept, centre feasible, centre positive definite, surely no positive definite point,
#: the centred bounds usable, monotone (no extreme inside), ``out_u`` holds a face candidate.
B_KEEP, B_FEASIBLE_CENTRE, B_PD_CENTRE, B_NO_PD, B_USABLE, B_MONOTONE, B_FOUND = range(7)
#: Columns of a table's sparse range tables (``EvenFunctionTable._stacked``): value, slope, value error,
#: curvature bound, slope error and the curvature enclosure's ends
TABLE_COLUMNS = 9
#: ``out_t`` (4, B, p): torque at the centre, its radius over the box, the box's torque range within the caps.
T_CENTRE, T_RADIUS, T_LOW, T_HIGH = range(4)
#: The row names of each output, in row order (for tests and readers).
BOX_F_ROWS = ("F_LO", "F_HI", "F_CENTRE", "F_CENTRE_LO", "F_CENTRE_HI", "F_FOUND")
BOX_B_ROWS = ("B_KEEP", "B_FEASIBLE_CENTRE", "B_PD_CENTRE", "B_NO_PD", "B_USABLE", "B_MONOTONE", "B_FOUND")
BOX_T_ROWS = ("T_CENTRE", "T_RADIUS", "T_LOW", "T_HIGH")


class PackedTables:
    """The joint tables of a problem in flat arrays, for :func:`box_bounds`.

    Attributes
    ----------
    joint : ndarray of int, shape (p,)
        The table of every joint (an index into the per-table arrays).
    h, cap : ndarray, shape (T,)
        Cell width and largest ``|tau|`` of every table.
    cells, value_offset, sparse_offset : ndarray of int, shape (T,)
        Cells, and where each table's nodes and sparse tables start in ``values`` / ``sparse``.
    values, slopes : ndarray, shape (sum of cells + 1,)
    sparse : ndarray, shape (sum of levels * cells * 7,)
    log2 : ndarray of int, shape (max cells + 1,)
        ``floor(log2(n))`` (0 for n < 2).
    pchip : tuple of ndarray
        A measured law's exact point values: per table its kind (1: PCHIP, 0: interpolated), the offset and
        number of its pieces; flat breaks, coefficients (4 per piece, highest power first) and torques at the
        breaks (:func:`pchip_kappa`).  Then the refined cells of interpolated tables
        (``EvenFunctionTable.refined``): per cell (at the tables' value offsets) its block of sub-cells or -1,
        the blocks' flat node values and slopes, and per table the sub-cells of a block (0: none).
    arrays : tuple
        All of these in the order the kernels take them.
    interpolated_arrays : tuple
        ``arrays`` with every table's point values interpolated (no table of kind 1): a measured law's exact ones
        invert its PCHIP by Newton steps per torque, some 3 times the interpolant's cost, for values the
        interpolant has to some 2e-9 (relative; the noisy 30-sample law's table, 4096 cells).  For steps that only
        look for a point (:func:`cone_newton`'s); ``arrays`` itself where no table has exact point values.
    """

    def __init__(self, tables):
        distinct = []
        joint = []
        for t in tables:
            for i, s in enumerate(distinct):
                if s is t:
                    joint.append(i)
                    break
            else:
                joint.append(len(distinct))
                distinct.append(t)
        self.tables = distinct  # keeps the tables (and so their ids) alive while the pack is cached
        self.joint = np.array(joint, dtype=np.int64)
        self.h = np.array([t.h for t in distinct])
        self.cap = np.array([t.cap for t in distinct])
        self.cells = np.array([t.cells for t in distinct], dtype=np.int64)
        sizes = np.array([t.values.size for t in distinct], dtype=np.int64)
        self.value_offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.values = np.concatenate([t.values for t in distinct])
        self.slopes = np.concatenate([t.slopes for t in distinct])
        flat = [np.ascontiguousarray(t.sparse).ravel() for t in distinct]
        self.sparse_offset = np.concatenate([[0], np.cumsum([f.size for f in flat])[:-1]]).astype(np.int64)
        self.sparse = np.concatenate(flat)
        self.log2 = np.ascontiguousarray(distinct[0].levels if len(distinct) == 1 else
                                         max((t.levels for t in distinct), key=len)).astype(np.int64)
        # a measured law's exact point values: its PCHIP pieces (breaks, coefficients, torques at the breaks)
        kind, poff, pn, px, pc, ps = [], [], [], [], [], []
        start = 0
        for t in distinct:
            pchip = getattr(t, "pchip", None) if t.exact_points else None
            if pchip is None:
                kind.append(0)
                poff.append(0)
                pn.append(0)
                continue
            x, c, torques = pchip
            kind.append(1)
            poff.append(start)
            pn.append(c.shape[1])
            px.append(np.asarray(x, dtype=float))
            pc.append(np.ascontiguousarray(np.asarray(c, dtype=float).T).ravel())  # 4 per piece, highest first
            ps.append(np.asarray(torques, dtype=float))
            # x and S have one entry more than pieces: the next table starts after it (c is padded by 4)
            pc.append(np.zeros(4))
            start += c.shape[1] + 1
        # the refined cells of interpolated tables: a block of sub-cells per refined cell
        rmap = np.full(self.values.size, -1, dtype=np.int64)
        rvals, rslopes, rsize = [], [], []
        blocks = 0
        for t, o in zip(distinct, self.value_offset):
            refined = getattr(t, "refined", None)
            if refined is None or t.exact_points:
                rsize.append(0)
                continue
            cells_r, g_r, dg_r = refined
            rmap[o + cells_r] = blocks + np.arange(cells_r.size)
            blocks += cells_r.size
            rvals.append(g_r.ravel())
            rslopes.append(dg_r.ravel())
            rsize.append(g_r.shape[1] - 1)
        self.pchip = (np.array(kind, dtype=np.int64), np.array(poff, dtype=np.int64), np.array(pn, dtype=np.int64),
                      np.concatenate(px) if px else np.zeros(1), np.concatenate(pc) if pc else np.zeros(4),
                      np.concatenate(ps) if ps else np.zeros(1), rmap,
                      np.concatenate(rvals) if rvals else np.zeros(1),
                      np.concatenate(rslopes) if rslopes else np.zeros(1), np.array(rsize, dtype=np.int64))
        #: the arrays in the order the kernels take them
        self.arrays = (self.cap, self.h, self.cells, self.value_offset, self.sparse_offset, self.values,
                       self.slopes, self.sparse, self.log2, self.joint, self.pchip)
        kind = self.pchip[0]
        self.interpolated_arrays = (self.arrays if not np.any(kind) else
                                    self.arrays[:-1] + ((np.zeros_like(kind),) + self.pchip[1:],))


_PACKS: dict = {}


def pack_tables(tables) -> PackedTables:
    """The :class:`PackedTables` of a list of joint tables, cached by the tables' identities (a table is
    immutable once built)."""
    key = tuple(id(t) for t in tables)
    pack = _PACKS.get(key)
    if pack is None:
        if len(_PACKS) > 64:
            _PACKS.clear()
        pack = _PACKS[key] = PackedTables(tables)
    return pack


# -- scalar helpers (NumPy's semantics: NaN propagates through minimum and maximum) ---------------------
@njit(cache=True, inline="always")
def mn(a, b):
    """``np.minimum`` of two floats (NaN if either is)."""
    return a if (a < b or a != a) else b


@njit(cache=True, inline="always")
def mx(a, b):
    """``np.maximum`` of two floats (NaN if either is)."""
    return a if (a > b or a != a) else b


@njit(cache=True, error_model="numpy", _nrt=False)
def weighted(lo, hi, w):
    """The interval ``[lo, hi] * w`` for a fixed weight ``w`` (``_signed_sum``'s term)."""
    return (lo * w, hi * w) if w >= 0.0 else (hi * w, lo * w)


@njit(cache=True, error_model="numpy", _nrt=False)
def cos_range(lo, hi):
    """The range of ``cos`` over ``[lo, hi]`` (``hi - lo < 2 pi``)."""
    c1 = np.cos(lo)
    c2 = np.cos(hi)
    two_pi = 2.0 * np.pi
    top = np.ceil(lo / two_pi) * two_pi <= hi  # a multiple of 2 pi inside: cos reaches 1
    bottom = np.ceil((lo - np.pi) / two_pi) * two_pi + np.pi <= hi  # an odd multiple of pi: -1
    return (-1.0 if bottom else mn(c1, c2)), (1.0 if top else mx(c1, c2))


@njit(cache=True, error_model="numpy", _nrt=False)
def rel_angle(y, x, centre):
    """The angle of ``(x, y)`` relative to ``centre``, in ``[-pi, pi)`` (NumPy's ``%``: the divisor's sign)."""
    two_pi = 2.0 * np.pi
    t = np.arctan2(y, x) - centre + np.pi
    return t - np.floor(t / two_pi) * two_pi - np.pi


@njit(cache=True, error_model="numpy", _nrt=False)
def imul(alo, ahi, blo, bhi):
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return (mn(mn(p1, p2), mn(p3, p4)),
            mx(mx(p1, p2), mx(p3, p4)))


@njit(cache=True, error_model="numpy", _nrt=False)
def _hermite(values, slopes, o, h, cells, cap, tau):
    """``g(|tau|)`` and ``dg/d|tau|`` by cubic Hermite interpolation between the nodes ``values[o:]``,
    ``slopes[o:]`` of a table of ``cells`` cells of width ``h`` (``|tau|`` clipped to ``cap``): the arithmetic
    of ``EvenFunctionTable.value_and_slope``."""
    t = mn(np.abs(tau), cap) / h
    i = int(np.floor(t)) if t >= 0.0 else 0
    if i > cells - 1:
        i = cells - 1
    x = t - i
    k = o + i
    g0, g1 = values[k], values[k + 1]
    m0, m1 = slopes[k] * h, slopes[k + 1] * h
    x2 = x * x
    x3 = x2 * x
    g = (2 * x3 - 3 * x2 + 1) * g0 + (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) * g1 + (x3 - x2) * m1
    dg = ((6 * x2 - 6 * x) * g0 + (3 * x2 - 4 * x + 1) * m0 + (-6 * x2 + 6 * x) * g1 + (3 * x2 - 2 * x) * m1)
    return g, dg / h


@njit(cache=True, error_model="numpy", _nrt=False)
def pchip_kappa(pq, tb, a):
    """``kappa(a) = s'(s^-1(a))`` and ``kappa'(a) = s''(gamma) / s'(gamma)`` for a measured law (its PCHIP
    ``s``, piecewise cubic in ``gamma``), ``0 <= a``: the table's exact point values (``_kappa_exact``)."""
    off = pq[1][tb]
    n = pq[2][tb]
    x = pq[3]
    c = pq[4]
    S = pq[5]
    # the piece holding torque a (S, the torque at the breaks, increases): the last k with S_k <= a
    lo_k = 0
    hi_k = n - 1
    while lo_k < hi_k:
        mid = (lo_k + hi_k + 1) // 2
        if S[off + mid] <= a:
            lo_k = mid
        else:
            hi_k = mid - 1
    k = off + lo_k
    width = x[k + 1] - x[k]
    c0, c1, c2, c3 = c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]
    # safeguarded Newton for s(x_k + t) = a on [0, width] (s increases: bisection keeps a bracket)
    t_lo = 0.0
    t_hi = width
    span = S[k + 1] - S[k]
    t = (a - S[k]) / span * width if span > 0.0 else 0.0
    t = mn(mx(t, 0.0), width)
    for _ in range(60):
        f = ((c0 * t + c1) * t + c2) * t + c3 - a
        if f > 0.0:
            t_hi = t
        else:
            t_lo = t
        d = (3.0 * c0 * t + 2.0 * c1) * t + c2
        step = f / d if d > 0.0 else 0.0
        t_new = t - step
        if d > 0.0 and np.abs(step) <= 1e-15 * (np.abs(x[k]) + width):
            # converged (to round-off): the last step lands on an end of the bracket, which the safeguard
            # below would answer with a bisection of the whole bracket, some 20 steps more
            t = mn(mx(t_new, 0.0), width)
            break
        if not (t_new > t_lo and t_new < t_hi):
            t_new = 0.5 * (t_lo + t_hi)
        if np.abs(t_new - t) <= 1e-16 * (np.abs(x[k]) + width):
            t = t_new
            break
        t = t_new
    ds = (3.0 * c0 * t + 2.0 * c1) * t + c2
    d2s = 6.0 * c0 * t + 2.0 * c1
    return ds, d2s / ds


@njit(cache=True, error_model="numpy", _nrt=False)
def value_slope(cap, h_, cells, voff, vals, slopes, pq, tb, tau):
    """``g(tau)`` and ``dg/dtau`` at a point (``EvenFunctionTable.point``): by Hermite interpolation
    (``value_and_slope``), between the sub-cells' nodes in a refined cell, or exactly for a measured law's
    table (``pq``: see :class:`PackedTables`)."""
    if pq[0][tb] == 1:
        g, dg = pchip_kappa(pq, tb, mn(np.abs(tau), cap[tb]))
    else:
        R = pq[9][tb]
        block = -1
        t = 0.0
        i = 0
        if R > 0:
            t = mn(np.abs(tau), cap[tb])
            i = int(np.floor(t / h_[tb]))
            if i > cells[tb] - 1:
                i = cells[tb] - 1
            block = pq[6][voff[tb] + i]
        if block >= 0:
            h = h_[tb]
            g, dg = _hermite(pq[7], pq[8], block * (R + 1), h / R, R, h, t - i * h)
        else:
            g, dg = _hermite(vals, slopes, voff[tb], h_[tb], cells[tb], cap[tb], tau)
    return g, dg * np.sign(tau)


@njit(cache=True, error_model="numpy", _nrt=False)
def _query_index(h_, cells_, soff, log2, tb, a, b):
    """Offsets of the two sparse-table rows covering the cells of ``[a, b]`` (``EvenFunctionTable._query``)."""
    h = h_[tb]
    cells = cells_[tb]
    ia = int(a / h) if a >= 0.0 else 0
    ib = int(b / h) if b >= 0.0 else 0
    if ia > cells - 1:
        ia = cells - 1
    if ib > cells - 1:
        ib = cells - 1
    n = ib - ia + 1
    level = log2[n] if n >= 1 else 0
    base = soff[tb] + level * cells * TABLE_COLUMNS
    return base + ia * TABLE_COLUMNS, base + (ib - (1 << level) + 1) * TABLE_COLUMNS


@njit(cache=True, error_model="numpy", _nrt=False)
def abs_interval(cap, lo, hi):
    """A signed interval clipped to ``[-cap, cap]``, whether it crosses 0, and the range ``[a, b]`` of ``|tau|`` over
    it (``EvenFunctionTable._abs_interval``)."""
    lo = mn(mx(lo, -cap), cap)
    hi = mn(mx(hi, -cap), cap)
    cross = (lo <= 0.0) and (hi >= 0.0)
    return lo, hi, cross, (0.0 if cross else mn(np.abs(lo), np.abs(hi))), mx(np.abs(lo), np.abs(hi))


@njit(cache=True, error_model="numpy", _nrt=False)
def table_bounds(cap_, h, cells, voff, soff, vals, slopes, sp, log2, pq, tb, lo, hi, clipped):
    """``EvenFunctionTable.bounds`` of one signed torque interval: ``g`` and ``dg/dtau`` enclosures."""
    lo, hi, cross, a, b = abs_interval(cap_[tb], lo, hi)
    ga, sa = value_slope(cap_, h, cells, voff, vals, slopes, pq, tb, a)
    gb, sb = value_slope(cap_, h, cells, voff, vals, slopes, pq, tb, b)
    if a == 0.0:
        sa = slopes[voff[tb]]  # the slope in t = |tau| at 0 is g'(0+), not the signed slope's 0
    if b == 0.0:
        sb = slopes[voff[tb]]
    x, y = _query_index(h, cells, soff, log2, tb, a, b)
    q0 = mn(sp[x], sp[y])
    q1 = mx(sp[x + 1], sp[y + 1])
    q2 = mn(sp[x + 2], sp[y + 2])
    q3 = mx(sp[x + 3], sp[y + 3])
    q4 = mx(sp[x + 4], sp[y + 4])
    q5 = mx(sp[x + 5], sp[y + 5])
    q6 = mx(sp[x + 6], sp[y + 6])
    spread = q5 * (b - a) + q6
    s_lo = mx(q2, mn(sa, sb) - spread)
    s_hi = mn(q3, mx(sa, sb) + spread)
    delta = 0.25 * (b - a) * (s_hi - s_lo) + q4
    glo = mx(q0, mn(ga, gb) - delta)
    ghi = mn(q1, mx(ga, gb) + delta)
    if lo >= 0.0:
        dlo, dhi = s_lo, s_hi
    elif hi <= 0.0:
        dlo, dhi = -s_hi, -s_lo
    else:
        dlo, dhi = mn(-s_hi, s_lo), mx(s_hi, -s_lo)
    if clipped:
        dlo = mn(dlo, 0.0)
        dhi = mx(dhi, 0.0)
    return glo, ghi, dlo, dhi


@njit(cache=True, error_model="numpy", _nrt=False)
def cell_value_error(cap, h, cells, soff, sp, log2, tb, tau):
    """``EvenFunctionTable.value_error``: the largest interpolation error of the cell of ``|tau|``."""
    t = mn(np.abs(tau), cap[tb])
    x, y = _query_index(h, cells, soff, log2, tb, t, t)
    return mx(sp[x + 4], sp[y + 4])


@njit(cache=True, error_model="numpy", _nrt=False)
def curvature_bounds(cap_, h, cells, voff, soff, slopes, sp, log2, tb, lo, hi):
    """``EvenFunctionTable.curvature_bounds`` of one signed torque interval ``[lo, hi]`` (within the caps): an
    enclosure of ``g''`` over it (``(-inf, inf)`` for a table without one), and whether the enclosure applies:
    finite, and ``g`` differentiable across the interval (not where it crosses 0 and the even ``g`` has a kink
    there, ``g'(0+) != 0``)."""
    lo, hi, cross, a, b = abs_interval(cap_[tb], lo, hi)
    x, y = _query_index(h, cells, soff, log2, tb, a, b)
    c_lo = mn(sp[x + 7], sp[y + 7])
    c_hi = mx(sp[x + 8], sp[y + 8])
    smooth = np.isfinite(c_lo) and np.isfinite(c_hi) and not (cross and slopes[voff[tb]] != 0.0)
    return c_lo, c_hi, smooth


@njit(cache=True, error_model="numpy", _nrt=False)
def cell_errors(cap, h, cells, soff, sp, log2, tb, tau):
    """:func:`cell_value_error` and the largest slope error of the same cell (``EvenFunctionTable.slope_error``)."""
    t = mn(np.abs(tau), cap[tb])
    x, y = _query_index(h, cells, soff, log2, tb, t, t)
    return mx(sp[x + 4], sp[y + 4]), mx(sp[x + 6], sp[y + 6])


@njit(cache=True, error_model="numpy", _nrt=False)
def _cb_det(m2, P, subsets, k):
    """Cauchy-Binet ``det K = sum_S m_S^2 prod_{i in S} k_i`` (``congruence_det``)."""
    out = 0.0
    for q in range(subsets.shape[0]):
        term = k[subsets[q, 0]]
        for s in range(1, subsets.shape[1]):
            term = term * k[subsets[q, s]]
        out = out + term * m2[P, q]
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def _cb_slopes(m2, P, subsets, k, E):
    """``d det / d k_j`` into ``E`` (the reference's ``_det_slopes``)."""
    for j in range(k.size):
        E[j] = 0.0
    for q in range(subsets.shape[0]):
        for s in range(subsets.shape[1]):
            j = subsets[q, s]
            term = m2[P, q]
            for t in range(subsets.shape[1]):
                i = subsets[q, t]
                if i != j:
                    term = term * k[i]
            E[j] += term


@njit(cache=True, error_model="numpy", _nrt=False)
def _entry_at(w, G0, Gu, P, k, c, e):
    """The entry ``e`` (of ``matrix_entries``) of ``K_x`` at a point: ``sum_j k_j w_je + G0_e + sum_a c_a Gu_ae``
    (``LndetProblem._entries``)."""
    s = 0.0
    for j in range(k.size):
        s += k[j] * w[P, j, e]
    g = G0[P, e]
    for a in range(c.size):
        g += c[a] * Gu[P, a, e]
    return s + g


@njit(cache=True, error_model="numpy", _nrt=False)
def _lndet2(w, G0, Gu, P, k, c, geometric, m2, subsets):
    """``ln det K_x`` at a point and whether ``K_x`` is positive definite (``LndetProblem._lndet``): 2x2 or 3x3
    ``K_x`` (3 or 6 entries in ``w``), Sylvester's criterion with the geometric term."""
    if not geometric:
        return np.log(_cb_det(m2, P, subsets, k)), True
    if w.shape[2] == 3:
        K0 = _entry_at(w, G0, Gu, P, k, c, 0)
        K1 = _entry_at(w, G0, Gu, P, k, c, 1)
        K2 = _entry_at(w, G0, Gu, P, k, c, 2)
        det = K0 * K2 - K1 * K1
        if K0 > 0.0 and det > 0.0:
            return np.log(det), True
        return -np.inf, False
    # 3x3: entries (0,0), (0,1), (0,2), (1,1), (1,2), (2,2); ``det3``'s formula, operation for operation
    K00 = _entry_at(w, G0, Gu, P, k, c, 0)
    K01 = _entry_at(w, G0, Gu, P, k, c, 1)
    K02 = _entry_at(w, G0, Gu, P, k, c, 2)
    K11 = _entry_at(w, G0, Gu, P, k, c, 3)
    K12 = _entry_at(w, G0, Gu, P, k, c, 4)
    K22 = _entry_at(w, G0, Gu, P, k, c, 5)
    minor2 = K00 * K11 - K01 * K01
    det = K00 * (K11 * K22 - K12 * K12) - K01 * (K01 * K22 - K12 * K02) + K02 * (K01 * K12 - K11 * K02)
    if K00 > 0.0 and minor2 > 0.0 and det > 0.0:
        return np.log(det), True
    return -np.inf, False


@njit(cache=True, error_model="numpy", _nrt=False)
def _isq(lo, hi):
    """The interval square of ``[lo, hi]`` (``interval_square``)."""
    a = lo * lo
    b = hi * hi
    return (0.0 if (lo <= 0.0 and hi >= 0.0) else mn(a, b)), mx(a, b)


@njit(cache=True, error_model="numpy", _nrt=False)
def _minor(Klo, Khi, i, j, k, l):
    """The enclosure of ``K_i K_j - K_k K_l`` from entry enclosures (the interval square where ``k == l``, which
    knows that a square is not negative)."""
    p_l, p_h = imul(Klo[i], Khi[i], Klo[j], Khi[j])
    if k == l:
        s_l, s_h = _isq(Klo[k], Khi[k])
    else:
        s_l, s_h = imul(Klo[k], Khi[k], Klo[l], Khi[l])
    return p_l - s_h, p_h - s_l


@njit(cache=True, error_model="numpy", _nrt=False)
def _cofactors3(Klo, Khi, Cl, Ch):
    """Enclosures of the cofactors ``C_ab`` of a symmetric 3x3 ``K`` from its entry enclosures (``Klo``,
    ``Khi``, order of ``matrix_entries``: 0 = (0,0), 1 = (0,1), 2 = (0,2), 3 = (1,1), 4 = (1,2), 5 = (2,2)) into
    ``Cl``, ``Ch`` (same order; ``C`` is symmetric), and of ``det K = K00 C00 + K01 C01 + K02 C02`` (the tests'
    reference ``ReferenceProblem._geometric_3``, operation for operation)."""
    # C_ab = (-1)^(a+b) det(K without row a, column b)
    Cl[0], Ch[0] = _minor(Klo, Khi, 3, 5, 4, 4)  # C00 = K11 K22 - K12^2
    Cl[1], Ch[1] = _minor(Klo, Khi, 2, 4, 1, 5)  # C01 = K02 K12 - K01 K22
    Cl[2], Ch[2] = _minor(Klo, Khi, 1, 4, 2, 3)  # C02 = K01 K12 - K02 K11
    Cl[3], Ch[3] = _minor(Klo, Khi, 0, 5, 2, 2)  # C11 = K00 K22 - K02^2
    Cl[4], Ch[4] = _minor(Klo, Khi, 1, 2, 0, 4)  # C12 = K01 K02 - K00 K12
    Cl[5], Ch[5] = _minor(Klo, Khi, 0, 3, 1, 1)  # C22 = K00 K11 - K01^2
    det_lo = 0.0
    det_hi = 0.0
    for e in range(3):
        t_l, t_h = imul(Klo[e], Khi[e], Cl[e], Ch[e])
        det_lo = det_lo + t_l
        det_hi = det_hi + t_h
    return det_lo, det_hi


@njit(cache=True, error_model="numpy", _nrt=False)
def _lndet_enclosure(w, G0, Gu, P, k, kerr, kq, x, geometric, m2, subsets):
    """``ln det K_x`` at a point from interpolated joint stiffnesses ``k``, whether ``K_x`` is positive
    definite, and the enclosure of ``ln det`` from the tables' error ``kerr`` (``det`` is non-decreasing in
    every joint stiffness; ``kq`` is scratch)."""
    f, pd = _lndet2(w, G0, Gu, P, k, x, geometric, m2, subsets)
    for j in range(k.size):
        kq[j] = mx(k[j] - kerr[j], 0.0)
    f_lo = _lndet2(w, G0, Gu, P, kq, x, geometric, m2, subsets)[0]
    for j in range(k.size):
        kq[j] = k[j] + kerr[j]
    f_hi = _lndet2(w, G0, Gu, P, kq, x, geometric, m2, subsets)[0]
    return f, pd, f_lo, f_hi


@njit(cache=True, error_model="numpy", _nrt=False)
def _natural_slope(P, a, basis, slo, shi, El, Eh, inv_lo, inv_hi):
    """Enclosure of ``d ln det / d u_a = sum_j (d det / d k_j) k_j' N_ja / det`` from the enclosures of the
    table slopes ``k_j'`` in ``[slo, shi]``, of ``d det / d k_j`` in ``[El, Eh]`` and of ``1 / det``
    (the reference's ``_natural``)."""
    sl = 0.0
    sh = 0.0
    for j in range(slo.size):
        dl, dh = imul(slo[j], shi[j], basis[P, j, a], basis[P, j, a])
        ql, qh = imul(El[j], Eh[j], dl, dh)
        sl += ql
        sh += qh
    return imul(sl, sh, inv_lo, inv_hi)


@njit(cache=True, error_model="numpy", _nrt=False)
def torque_ranges(P, basis, tau0, c, r, tc, tr):
    """The torques at a box's centre ``c`` and their half-ranges over it (``r`` its half-widths) into ``tc``,
    ``tr``: ``tau`` is affine in ``u``, so the range is exact."""
    for j in range(tc.size):
        s = 0.0
        t = 0.0
        for a in range(c.size):
            s += basis[P, j, a] * c[a]
            t += np.abs(basis[P, j, a]) * r[a]
        tc[j] = tau0[P, j] + s
        tr[j] = t


@njit(cache=True)
def contract_scratch(d, p):
    """The scratch of :func:`contract_box` for a box loop: ``c``, ``r`` (d,) and ``tc``, ``tr`` (p,)."""
    return np.empty(d), np.empty(d), np.empty(p), np.empty(p)


@njit(cache=True)
def table_scratch(p):
    """The scratch of the joint tables' enclosures in a box loop, one entry per joint (p,): ``klo``, ``khi``
    (stiffness), ``slo``, ``shi`` (slope), ``kc``, ``kerr`` (the centre's stiffness and its error)."""
    return np.empty(p), np.empty(p), np.empty(p), np.empty(p), np.empty(p), np.empty(p)


@njit(cache=True, error_model="numpy", _nrt=False)
def contract_box(P, b, lo, hi, basis, tau0, caps, c, r, tc, tr):
    """Shrink box ``b`` of ``lo``, ``hi`` (B, d) in place towards its feasible part (``LndetProblem.contract``):
    each torque bound ``|tau_j| <= cap_j`` limits each coordinate given the ranges of the others (one pass,
    valid for every feasible point of the box; ``lo > hi`` after it where the box holds none).  ``c``, ``r``
    (d,) and ``tc``, ``tr`` (p,) are scratch; they hold the box's centre, half-widths and torque ranges
    before the contraction.  (The form kernels' boxes are contracted alike.)"""
    d = c.size
    for a in range(d):
        c[a] = 0.5 * (lo[b, a] + hi[b, a])
        r[a] = 0.5 * (hi[b, a] - lo[b, a])
    torque_ranges(P, basis, tau0, c, r, tc, tr)
    for a in range(d):
        new_lo = -np.inf
        new_hi = np.inf
        for j in range(tc.size):
            n = basis[P, j, a]
            if n == 0.0:
                continue
            own_c = n * c[a]
            own_r = np.abs(n) * r[a]
            rest_lo = (tc[j] - tr[j]) + own_r - own_c
            rest_hi = (tc[j] + tr[j]) - own_r - own_c
            x = (-caps[j] - rest_hi) / n
            y = (caps[j] - rest_lo) / n
            if n > 0.0:
                new_lo = mx(new_lo, x)
                new_hi = mn(new_hi, y)
            else:
                new_lo = mx(new_lo, y)
                new_hi = mn(new_hi, x)
        lo[b, a] = mx(lo[b, a], new_lo)
        hi[b, a] = mn(hi[b, a], new_hi)


@njit(cache=True, error_model="numpy", _nrt=False)
def _face_point(P, cp, basis, tau0, caps, pk, w, G0, Gu, geometric, m2, subsets, tcp, kc, kerr, kq):
    """The point ``c'`` of a box on its touched faces: whether it is feasible (to 1e-12 of the capacities, the
    round-off of the projection), ``f`` there, whether ``K`` is positive definite there, and the enclosure of
    ``f`` from the tables' error (``tcp``, ``kc``, ``kerr``, ``kq``: scratch of length p)."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    p = caps.size
    feasible = True
    for j in range(p):
        t = 0.0
        for a in range(cp.size):
            t += basis[P, j, a] * cp[a]
        t = tau0[P, j] + t
        if not (np.abs(t) <= caps[j] * (1.0 + 1e-12)):
            feasible = False
        tcp[j] = mn(mx(t, -caps[j]), caps[j])
    for j in range(p):
        tb = joint[j]
        kc[j] = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, tb, tcp[j])[0]
        kerr[j] = cell_value_error(cap_t, h_t, cells_t, soff, sp, log2, tb, tcp[j])
    f, pd, f_lo, f_hi = _lndet_enclosure(w, G0, Gu, P, kc, kerr, kq, cp, geometric, m2, subsets)
    return feasible, f, pd, f_lo, f_hi


@njit(cache=True, error_model="numpy", _nrt=False)
def _form_not_pd(P, klo, khi, Klo, Khi, w, G0, Gu, c, r):
    """Whether ``v^T K_x v <= 0`` on the whole box for ``v`` the eigenvector of the least eigenvalue of the
    midpoint of the box's entry enclosures (2x2 ``K`` with the geometric term): ``v^T K v = sum_j k_j (a_j . v)^2
    + v^T G(u) v`` is linear in the joint stiffnesses and affine in ``u``, so its largest value over the box is
    exact up to round-off, where the interval ``det`` loses the dependence of the entries
    (the reference's ``_form_not_pd``)."""
    m0 = 0.5 * (Klo[0] + Khi[0])
    m1 = 0.5 * (Klo[1] + Khi[1])
    m2 = 0.5 * (Klo[2] + Khi[2])
    theta = 0.5 * np.arctan2(2.0 * m1, m0 - m2)  # the largest eigenvalue's direction; v is perpendicular
    v0 = -np.sin(theta)
    v1 = np.cos(theta)
    q = 0.0
    size = 0.0
    for j in range(klo.size):
        aj = v0 * v0 * w[P, j, 0] + 2.0 * v0 * v1 * w[P, j, 1] + v1 * v1 * w[P, j, 2]
        q += khi[j] * mx(aj, 0.0)
        size += khi[j] * (np.abs(w[P, j, 0]) + 2.0 * np.abs(w[P, j, 1]) + np.abs(w[P, j, 2]))
    g = v0 * v0 * G0[P, 0] + 2.0 * v0 * v1 * G0[P, 1] + v1 * v1 * G0[P, 2]
    size += np.abs(G0[P, 0]) + 2.0 * np.abs(G0[P, 1]) + np.abs(G0[P, 2])
    for a in range(c.size):
        ga = v0 * v0 * Gu[P, a, 0] + 2.0 * v0 * v1 * Gu[P, a, 1] + v1 * v1 * Gu[P, a, 2]
        g += c[a] * ga
        q += r[a] * np.abs(ga)
        size += (np.abs(c[a]) + r[a]) * (np.abs(Gu[P, a, 0]) + 2.0 * np.abs(Gu[P, a, 1]) + np.abs(Gu[P, a, 2]))
    # a margin of 1e-10 of the terms' sizes for round-off
    return q + g + 1e-10 * size <= 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _gauss_jordan(G, work, inv, k):
    """The determinant of the leading ``k x k`` block of ``G`` and its inverse into ``inv`` (Gauss-Jordan with
    partial pivoting; ``work`` is scratch of ``G``'s shape).  A zero pivot gives det 0 (``inv`` is then not
    set: the caller tests the determinant first)."""
    for i in range(k):
        for j in range(k):
            work[i, j] = G[i, j]
            inv[i, j] = 1.0 if i == j else 0.0
    det = 1.0
    for col in range(k):
        piv = col
        for i in range(col + 1, k):
            if np.abs(work[i, col]) > np.abs(work[piv, col]):
                piv = i
        if work[piv, col] == 0.0:
            return 0.0
        if piv != col:
            det = -det
            for j in range(k):
                work[col, j], work[piv, j] = work[piv, j], work[col, j]
                inv[col, j], inv[piv, j] = inv[piv, j], inv[col, j]
        d = work[col, col]
        det *= d
        for j in range(k):
            work[col, j] /= d
            inv[col, j] /= d
        for i in range(k):
            if i != col:
                f = work[i, col]
                if f != 0.0:
                    for j in range(k):
                        work[i, j] -= f * work[col, j]
                        inv[i, j] -= f * inv[col, j]
    return det


@njit(cache=True, error_model="numpy", _nrt=False)
def _geometric_rate(P, a, basis, w, Gu, slo, shi, Klo, Khi, Cl, Ch, Ml, Mh):
    """Enclosure of ``d det K_x / d u_a = tr(adj(K) dK/du_a)`` with the geometric term, from the enclosures of
    the table slopes ``k_j'`` in ``[slo, shi]`` (p,), of the entries of ``K`` (``Klo``, ``Khi``, ``E`` = 3 or 6 of
    them) and of the cofactors (``Cl``, ``Ch``, 3x3 only); ``Ml``, ``Mh`` (E,) are scratch
    (``dK/du_a = sum_j k_j' N_ja w_j + Gu_a``, exact in the geometric part)."""
    E = Klo.size
    for e in range(E):
        sl = 0.0
        sh = 0.0
        for j in range(slo.size):
            dl, dh = imul(slo[j], shi[j], basis[P, j, a], basis[P, j, a])
            ql, qh = imul(dl, dh, w[P, j, e], w[P, j, e])
            sl += ql
            sh += qh
        Ml[e] = sl + Gu[P, a, e]
        Mh[e] = sh + Gu[P, a, e]
    if E == 3:
        # d det / d u_a = K22 M11 - 2 K12 M12 + K11 M22
        t1l, t1h = imul(Klo[2], Khi[2], Ml[0], Mh[0])
        t2l, t2h = imul(Klo[1], Khi[1], Ml[1], Mh[1])
        t3l, t3h = imul(Klo[0], Khi[0], Ml[2], Mh[2])
        num_lo = t1l - 2 * t2h + t3l
        num_hi = t1h - 2 * t2l + t3h
    else:
        # d det / d u_a = sum_ab C_ab dK_ab / d u_a, the off-diagonal entries twice
        num_lo = 0.0
        num_hi = 0.0
        for e in range(6):
            tl_, th_ = imul(Cl[e], Ch[e], Ml[e], Mh[e])
            mult = 1.0 if (e == 0 or e == 3 or e == 5) else 2.0
            num_lo = num_lo + mult * tl_
            num_hi = num_hi + mult * th_
    return num_lo, num_hi


@njit(cache=True, error_model="numpy", _nrt=False)
def _geometric_slope(P, a, basis, w, Gu, slo, shi, Klo, Khi, Cl, Ch, Ml, Mh, inv_lo, inv_hi):
    """Enclosure of ``d ln det K_x / d u_a = tr(adj(K) dK/du_a) / det K`` with the geometric term: the rate of
    :func:`_geometric_rate` times the enclosure of ``1 / det``."""
    num_lo, num_hi = _geometric_rate(P, a, basis, w, Gu, slo, shi, Klo, Khi, Cl, Ch, Ml, Mh)
    return imul(num_lo, num_hi, inv_lo, inv_hi)


@njit(cache=True, error_model="numpy", _nrt=False)
def _det2_at_stiffness(P, k, w, G0, Gu, c, r, side):
    """A bound of ``q(u) = det(A^T diag(k) A + G(u))`` (2x2 ``K``, joint stiffnesses ``k`` (p,) fixed) over the
    box of centre ``c`` and half-widths ``r`` (d,): its largest value for ``side`` 1, its least for -1.

    ``G(u) = G0 + sum_a u_a Gu_a`` is affine, so with ``u = c + delta`` and ``X = K(c)``
    ``q = det X + sum_a (X00 Gu_a11 + X11 Gu_a00 - 2 X01 Gu_a01) delta_a + s_0 s_2 - s_1^2``, ``s_e = Gu_e . delta``
    in ``[-R_e, R_e]`` (``R_e = sum_a |Gu_ae| r_a``): the linear part's range is exact and the quadratic's lies
    in ``[-R_0 R_2 - R_1^2, R_0 R_2]``; and the entries' interval product at fixed ``k`` bounds it too, the better
    of the two is taken.  A margin of 1e-12 of the products of the entries' sizes covers the round-off (some
    10^4 units of the last place of the terms, which is what a float det of a 2x2 can lose to cancellation).
    """
    X0 = G0[P, 0]
    X1 = G0[P, 1]
    X2 = G0[P, 2]
    S0 = np.abs(X0)
    S1 = np.abs(X1)
    S2 = np.abs(X2)
    for j in range(k.size):
        t0 = k[j] * w[P, j, 0]
        t1 = k[j] * w[P, j, 1]
        t2 = k[j] * w[P, j, 2]
        X0 += t0
        X1 += t1
        X2 += t2
        S0 += np.abs(t0)
        S1 += np.abs(t1)
        S2 += np.abs(t2)
    R0 = 0.0
    R1 = 0.0
    R2 = 0.0
    for a in range(c.size):
        X0 += c[a] * Gu[P, a, 0]
        X1 += c[a] * Gu[P, a, 1]
        X2 += c[a] * Gu[P, a, 2]
        S0 += np.abs(c[a] * Gu[P, a, 0])
        S1 += np.abs(c[a] * Gu[P, a, 1])
        S2 += np.abs(c[a] * Gu[P, a, 2])
        R0 += np.abs(Gu[P, a, 0]) * r[a]
        R1 += np.abs(Gu[P, a, 1]) * r[a]
        R2 += np.abs(Gu[P, a, 2]) * r[a]
    lin = 0.0
    for a in range(c.size):
        lin += np.abs(X0 * Gu[P, a, 2] + X2 * Gu[P, a, 0] - 2.0 * X1 * Gu[P, a, 1]) * r[a]
    q = X0 * X2 - X1 * X1
    margin = 1e-12 * ((S0 + R0) * (S2 + R2) + (S1 + R1) * (S1 + R1))
    if side > 0:
        # the interval product at fixed k: K00 K11 at most the largest corner product, K01^2 at least the least
        # square over [X1 - R1, X1 + R1]
        centred = q + lin + R0 * R2
        lo1 = X1 - R1
        hi1 = X1 + R1
        sq = 0.0 if (lo1 <= 0.0 and hi1 >= 0.0) else mn(lo1 * lo1, hi1 * hi1)
        prod = mx(mx((X0 + R0) * (X2 + R2), (X0 - R0) * (X2 - R2)), mx((X0 + R0) * (X2 - R2), (X0 - R0) * (X2 + R2)))
        return mn(centred, prod - sq) + margin
    centred = q - lin - R0 * R2 - R1 * R1
    lo1 = X1 - R1
    hi1 = X1 + R1
    sq = mx(lo1 * lo1, hi1 * hi1)
    prod = mn(mn((X0 + R0) * (X2 + R2), (X0 - R0) * (X2 - R2)), mn((X0 + R0) * (X2 - R2), (X0 - R0) * (X2 + R2)))
    return mx(centred, prod - sq) - margin


@njit(cache=True, error_model="numpy", nogil=True)
def box_bounds(pose, lo, hi, basis, tau0, caps, movable, m2, subsets, w, G0, Gu, geometric, interior_only, sign,
               incumbent, tol, pk, out_f, out_c, out_g, out_t, out_b, out_n, out_u):
    """Bounds over boxes ``[lo, hi]`` (B, d) of the poses ``pose`` (B,); see ``LndetProblem.boxes``.

    ``w`` (N, p, E), ``G0`` (N, E), ``Gu`` (N, d, E): the entries of ``K_x`` per unit joint stiffness and the
    geometric term's, ``E = 3`` (2x2 ``K``) or 6 (3x3), in the order of ``matrix_entries`` (read only with
    ``geometric``).  ``lo`` and ``hi`` are contracted in place.  Outputs (filled for every box):

    - ``out_f`` (6, B): ``f_lo, f_hi, f_c, f_c_lo, f_c_hi`` and the candidate's value (rows ``F_*``);
    - ``out_c`` (B, d): the centre; ``out_g`` (2, B, d): ``g_lo, g_hi``;
    - ``out_t`` (4, B, p): ``tc, tr, tl, th`` (rows ``T_*``);
    - ``out_b`` (7, B) bool: ``keep, feas_c, pd_c, no_pd, usable, monotone`` and whether ``out_u`` holds a
      candidate (rows ``B_*``);
    - ``out_n`` (B, p + 1) int: ``touches`` (0/1) and the number touched;
    - ``out_u`` (B, d): the candidate point ``c'`` of a box touching bounds (its value in ``out_f[F_FOUND]``).

    (Each output is its own contiguous block, ready for NumPy without copies.)

    A box whose natural bounds already settle it (within ``tol`` of ``incumbent``, (N,), the score
    ``sign * f`` of its pose's group at the start of the level) gets nothing else: ``keep``, ``f_lo``, ``f_hi``
    and ``no_pd``, and no candidate (``feas_c`` False).

    Boxes that touch ``k`` bounds, ``1 <= k <= d``, get the KKT test and the centred bounds about ``c'`` (the
    tests' reference ``_active_set_bounds``) here, unless ``interior_only``: ``monotone`` is then that test's
    result, and ``out_u`` holds ``c'`` where it is a feasible positive definite point.

    With the geometric term and a 2x2 ``K`` the interval ``det`` is intersected with the determinant at the
    stiffness ends (:func:`_det2_at_stiffness`).  With ``interior_only`` (the maximum's interior search) the
    gradient's exclusion of 0 is read at the box's feasible points (without the clipped torques' slope 0), and a
    box that may hold both kinds of ``K_x`` gets ``keep`` False where ``grad det`` excludes 0 there.
    """
    B, d = lo.shape
    p = caps.size
    klo, khi, slo, shi, kc, kerr = table_scratch(p)
    c, r, tc, tr = contract_scratch(d, p)
    kq = np.empty(p)
    El = np.empty(p)
    Eh = np.empty(p)
    sfl = np.empty(p)
    sfh = np.empty(p)
    clp = np.empty(p, dtype=np.bool_)
    glo = np.empty(d)
    gfl = np.empty(d)
    gfh = np.empty(d)
    E = w.shape[2]  # the entries of K_x with the geometric term: 3 (2x2) or 6 (3x3)
    Klo = np.empty(E)
    Khi = np.empty(E)
    Ml = np.empty(E)
    Mh = np.empty(E)
    Cl = np.empty(6)  # the cofactors' enclosures (3x3)
    Ch = np.empty(6)
    cl = np.empty(p)
    ch = np.empty(p)
    cp = np.empty(d)
    tcp = np.empty(p)
    kmax = max(min(d, p), 2)  # the most touched faces a box gets the KKT test for (k <= d)
    face = np.empty(kmax, dtype=np.int64)
    side = np.empty(kmax)
    gram = np.empty((kmax, kmax))
    gram_inv = np.empty((kmax, kmax))
    lu = np.empty((kmax, kmax))
    wmu = np.empty((kmax, d))
    over = np.empty(kmax)
    ghi = np.empty(d)
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    for b in range(B):
        P = pose[b]
        # the defaults of a box that holds no feasible point
        out_f[F_LO, b] = np.nan
        out_f[F_HI, b] = np.nan
        out_f[F_CENTRE, b] = np.nan
        out_f[F_CENTRE_LO, b] = np.nan
        out_f[F_CENTRE_HI, b] = np.nan
        out_f[F_FOUND, b] = 0.0
        for k in range(7):
            out_b[k, b] = False
        for j in range(p + 1):
            out_n[b, j] = 0
        for a in range(d):
            out_g[0, b, a] = np.nan
            out_g[1, b, a] = np.nan
        bad = False
        for j in range(p):
            if not np.isfinite(tau0[P, j]):
                bad = True
        for a in range(d):
            if not (lo[b, a] <= hi[b, a]):
                bad = True
        if bad:
            for a in range(d):
                out_c[b, a] = 0.5 * (lo[b, a] + hi[b, a])
            for j in range(p):
                for k in range(4):
                    out_t[k, b, j] = np.nan
            continue
        # -- contract (``LndetProblem.contract``) --
        contract_box(P, b, lo, hi, basis, tau0, caps, c, r, tc, tr)
        ordered = True
        for a in range(d):
            c[a] = 0.5 * (lo[b, a] + hi[b, a])
            r[a] = 0.5 * (hi[b, a] - lo[b, a])
            out_c[b, a] = c[a]
            if not (lo[b, a] <= hi[b, a]):
                ordered = False
        keep = ordered
        feas_c = True
        torque_ranges(P, basis, tau0, c, r, tc, tr)
        for j in range(p):
            if (tc[j] - tr[j] > caps[j] * (1 + 1e-12)) or (tc[j] + tr[j] < -caps[j] * (1 + 1e-12)):
                keep = False
            if not (np.abs(tc[j]) <= caps[j]):
                feas_c = False
            out_t[T_CENTRE, b, j] = tc[j]
            out_t[T_RADIUS, b, j] = tr[j]
            out_t[T_LOW, b, j] = mx(tc[j] - tr[j], -caps[j])
            out_t[T_HIGH, b, j] = mn(tc[j] + tr[j], caps[j])
        out_b[B_KEEP, b] = keep
        out_b[B_FEASIBLE_CENTRE, b] = feas_c
        if not keep:
            # no feasible point: nothing of this box is used (its centre is not a candidate)
            continue
        # -- joint stiffness enclosures (``EvenFunctionTable.bounds``) --
        any_clipped = False
        for j in range(p):
            tb = joint[j]
            clipped = (tc[j] - tr[j] < -caps[j]) or (tc[j] + tr[j] > caps[j])
            l_, h_, s_, S_ = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, tb,
                                           out_t[T_LOW, b, j], out_t[T_HIGH, b, j], False)
            klo[j] = mx(l_, 0.0)
            khi[j] = h_
            # the slopes at the box's feasible points (sfl, sfh), and over the whole box (slo, shi), where the
            # clipped torques beyond a cap have slope 0 (``table_bounds``' ``clipped``): the centred bounds follow
            # segments from the centre, which may leave F; the exclusion tests read feasible points only
            sfl[j] = s_
            sfh[j] = S_
            clp[j] = clipped
            if clipped:
                any_clipped = True
                s_ = mn(s_, 0.0)
                S_ = mx(S_, 0.0)
            slo[j] = s_
            shi[j] = S_
        # -- natural bounds of f --
        if not geometric:
            D_lo = _cb_det(m2, P, subsets, klo)
            D_hi = _cb_det(m2, P, subsets, khi)
            f_lo = np.log(D_lo)
            f_hi = np.log(D_hi)
            inv_lo = 1.0 / D_hi
            inv_hi = 1.0 / D_lo
            certain_pd = True
            no_pd = False
        else:
            # entries of K over the box: joint stiffness ranges plus the geometric term (affine in u); the
            # weights of the diagonal are squares (>= 0), so the signed rule is the plain sum there
            for e in range(E):
                sl = 0.0
                sh = 0.0
                for j in range(p):
                    x, y = weighted(klo[j], khi[j], w[P, j, e])
                    sl += x
                    sh += y
                gc = G0[P, e]
                gr = 0.0
                for a in range(d):
                    gc += c[a] * Gu[P, a, e]
                    gr += r[a] * np.abs(Gu[P, a, e])
                Klo[e] = sl + gc - gr
                Khi[e] = sh + gc + gr
            if E == 3:
                P_lo, P_hi = imul(Klo[0], Khi[0], Klo[2], Khi[2])
                S_lo, S_hi = _isq(Klo[1], Khi[1])
                det_lo, det_hi = P_lo - S_hi, P_hi - S_lo
                # the interval det loses that every entry depends on the same k and u: det K is non-decreasing
                # in every k_j on positive definite K, and quadratic in u at fixed k (SPEC section 10), so the
                # determinant at the stiffness ends over the box bounds it from above on the box's positive
                # definite points, and from below on a box where it proves K positive definite
                det_hi = mn(det_hi, _det2_at_stiffness(P, khi, w, G0, Gu, c, r, 1.0))
                if Klo[0] > 0.0:
                    det_lo = mx(det_lo, _det2_at_stiffness(P, klo, w, G0, Gu, c, r, -1.0))
                certain_pd = (Klo[0] > 0.0) and (det_lo > 0.0)
                no_pd = (Khi[0] <= 0.0) or (Khi[2] <= 0.0) or (det_hi <= 0.0)
                if not no_pd and not certain_pd:
                    no_pd = _form_not_pd(P, klo, khi, Klo, Khi, w, G0, Gu, c, r)
            else:
                # 3x3: det by cofactor expansion; Sylvester's criterion on the enclosures (K00, the leading 2x2
                # minor C22, det), and no positive definite point where a diagonal entry, C22 or det is <= 0
                det_lo, det_hi = _cofactors3(Klo, Khi, Cl, Ch)
                certain_pd = (Klo[0] > 0.0) and (Cl[5] > 0.0) and (det_lo > 0.0)
                no_pd = ((Khi[0] <= 0.0) or (Khi[3] <= 0.0) or (Khi[5] <= 0.0) or (Ch[5] <= 0.0)
                         or (det_hi <= 0.0))
            f_hi = -np.inf if no_pd else np.log(mx(det_hi, 0.0))
            f_lo = np.log(det_lo) if certain_pd else -np.inf
            inv_lo = 1.0 / det_hi if certain_pd else 0.0
            inv_hi = 1.0 / det_lo if certain_pd else 0.0
        out_b[B_NO_PD, b] = no_pd
        # a box these bounds settle (it cannot beat the incumbent of the level's start by more than tol) needs
        # nothing else: it is settled after the level, and its centre could add at most tol to the incumbent
        if certain_pd and ((sign > 0 and f_hi <= incumbent[P] + tol) or (sign < 0 and -f_lo <= incumbent[P] + tol)):
            out_f[F_LO, b] = f_lo
            out_f[F_HI, b] = f_hi
            out_b[B_FEASIBLE_CENTRE, b] = False  # not a candidate
            continue
        # -- the centre's value and its enclosure (``point``, ``value_error``) --
        for j in range(p):
            tb = joint[j]
            tcc = mn(mx(tc[j], -caps[j]), caps[j])
            kc[j] = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, tb, tcc)[0]
            kerr[j] = cell_value_error(cap_t, h_t, cells_t, soff, sp, log2, tb, tcc)
        f_c, pd_c, f_c_lo, f_c_hi = _lndet_enclosure(w, G0, Gu, P, kc, kerr, kq, c, geometric, m2, subsets)
        # -- the gradient's enclosure --
        if not geometric:
            _cb_slopes(m2, P, subsets, klo, El)
            _cb_slopes(m2, P, subsets, khi, Eh)
            for a in range(d):
                glo[a], ghi[a] = _natural_slope(P, a, basis, slo, shi, El, Eh, inv_lo, inv_hi)
            # the gradient is sum_j c_j N_j with c_j = (d det / d k_j) k_j' / det in [cl_j, ch_j]
            for j in range(p):
                ql, qh = imul(El[j], Eh[j], slo[j], shi[j])
                cl[j], ch[j] = imul(ql, qh, inv_lo, inv_hi)
        else:
            for a in range(d):
                glo[a], ghi[a] = _geometric_slope(P, a, basis, w, Gu, slo, shi, Klo, Khi, Cl, Ch, Ml, Mh, inv_lo,
                                                  inv_hi)
        # the gradient at the box's feasible points (gfl, gfh): with the geometric term and a box beyond a cap, the
        # enclosure without the slope 0 of the clipped torques there (glo, ghi hold it, for the centred bounds,
        # whose segments from the centre may leave F).  The tests that read the gradient at feasible points only
        # take it: the exclusion of 0 (no critical point, KKT), a monotone segment's direction, and the centred
        # bounds about c' where every segment from c' stays within the caps (SPEC section 10).  Without the
        # geometric term both are the same (the results stay bit for bit those of the search before)
        for a in range(d):
            gfl[a] = glo[a]
            gfh[a] = ghi[a]
        if geometric and any_clipped and certain_pd:
            for a in range(d):
                gfl[a], gfh[a] = _geometric_slope(P, a, basis, w, Gu, sfl, sfh, Klo, Khi, Cl, Ch, Ml, Mh, inv_lo,
                                                  inv_hi)
        # -- centred bounds --
        spread = 0.0
        finite = True
        excludes = False
        for a in range(d):
            sl = mx(np.abs(glo[a]), np.abs(ghi[a]))
            if not np.isfinite(sl):
                finite = False
            spread += sl * r[a]
            out_g[0, b, a] = glo[a]
            out_g[1, b, a] = ghi[a]
            if gfl[a] > 0.0 or gfh[a] < 0.0:
                excludes = True
        if geometric and interior_only and not certain_pd and not no_pd:
            # a box that may hold both kinds of K_x (across the curve det K_x = 0): at a positive definite point
            # grad ln det = grad det / det with det > 0, so where the enclosure of grad det at the box's feasible
            # points excludes 0 the box holds no interior critical point of the maximum, the only extremes the
            # interior search seeks (SPEC section 10).  LndetProblem.boxes drops monotone boxes only where the
            # centred bounds are usable (positive definite boxes), so such a box is not kept
            for a in range(d):
                gl, gh = _geometric_rate(P, a, basis, w, Gu, sfl, sfh, Klo, Khi, Cl, Ch, Ml, Mh)
                if gl > 0.0 or gh < 0.0:
                    out_b[B_KEEP, b] = False
                    break
        if not excludes and not geometric and d == 2 and finite:
            # 0 outside the zonotope {sum_j c_j N_j}: a facet normal (perpendicular to a generator N_i)
            # separates it from 0 (exact in 2-D), where the coordinate enclosure of the gradient, a box around
            # the zonotope, still holds 0
            for i in range(p):
                v0 = -basis[P, i, 1]
                v1 = basis[P, i, 0]
                if v0 == 0.0 and v1 == 0.0:
                    continue
                s_lo = 0.0
                s_hi = 0.0
                for j in range(p):
                    vn = v0 * basis[P, j, 0] + v1 * basis[P, j, 1]
                    ql, qh = imul(cl[j], ch[j], vn, vn)
                    s_lo += ql
                    s_hi += qh
                if s_lo > 0.0 or s_hi < 0.0:
                    excludes = True
                    break
        usable = certain_pd and np.isfinite(f_c_lo) and np.isfinite(f_c_hi) and finite
        if usable:
            f_hi = mn(f_hi, f_c_hi + spread)
            f_lo = mx(f_lo, f_c_lo - spread)
        n_active = 0
        for j in range(p):
            slack = caps[j] * (1.0 - 1e-9)
            touch = ((tc[j] - tr[j] <= -slack) or (tc[j] + tr[j] >= slack)) and movable[P, j]
            out_n[b, j] = 1 if touch else 0
            n_active += 1 if touch else 0
        out_n[b, p] = n_active
        monotone = (n_active == 0) and excludes
        if interior_only:
            monotone = monotone or excludes
        end_rule = d == 1 and usable and excludes and n_active > 0 and not interior_only
        if end_rule:
            # -- a monotone segment (d = 1): its extreme over F is at the end it rises (max) or falls (min) to,
            # and only if that end lies on a torque bound (KKT: elsewhere the gradient would have to vanish);
            # the box is contracted, so its ends are the ends of its feasible part (up to round-off) --
            rising = gfl[0] > 0.0
            at_hi = rising if sign > 0 else not rising
            cp[0] = hi[b, 0] if at_hi else lo[b, 0]
            on_bound = False
            feas_cp = True
            for j in range(p):
                t = tau0[P, j] + basis[P, j, 0] * cp[0]
                if movable[P, j] and np.abs(t) >= caps[j] * (1.0 - 1e-9):
                    on_bound = True
                if not (np.abs(t) <= caps[j] * (1.0 + 1e-12)):
                    feas_cp = False
                tcp[j] = mn(mx(t, -caps[j]), caps[j])
            if not on_bound:
                monotone = True
            else:
                for j in range(p):
                    tb = joint[j]
                    kc[j] = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, tb, tcp[j])[0]
                    kerr[j] = cell_value_error(cap_t, h_t, cells_t, soff, sp, log2, tb, tcp[j])
                f_cp, pd_cp = _lndet2(w, G0, Gu, P, kc, cp, geometric, m2, subsets)
                if feas_cp and pd_cp and np.isfinite(f_cp):
                    out_b[B_FOUND, b] = True
                    out_f[F_FOUND, b] = f_cp
                    out_u[b, 0] = cp[0]
                # the end's enclosure, plus the slope over a few ulps of the end (its round-off)
                margin = mx(np.abs(glo[0]), np.abs(ghi[0])) * 1e-12 * (np.abs(lo[b, 0]) + np.abs(hi[b, 0]) + r[0])
                if sign > 0:
                    for j in range(p):
                        kq[j] = kc[j] + kerr[j]
                    fe = _lndet2(w, G0, Gu, P, kq, cp, geometric, m2, subsets)[0]
                    if np.isfinite(fe):
                        f_hi = mn(f_hi, fe + margin)
                else:
                    for j in range(p):
                        kq[j] = mx(kc[j] - kerr[j], 0.0)
                    fe = _lndet2(w, G0, Gu, P, kq, cp, geometric, m2, subsets)[0]
                    if np.isfinite(fe):
                        f_lo = mx(f_lo, fe - margin)
        out_f[F_LO, b] = f_lo
        out_f[F_HI, b] = f_hi
        out_f[F_CENTRE, b] = f_c
        out_f[F_CENTRE_LO, b] = f_c_lo
        out_f[F_CENTRE_HI, b] = f_c_hi
        out_b[B_PD_CENTRE, b] = pd_c
        out_b[B_NO_PD, b] = no_pd
        out_b[B_USABLE, b] = usable
        if usable and 1 <= n_active <= d and not interior_only and not end_rule:
            # -- the KKT test and the centred bounds about c' on the k touched faces (1 <= k <= d; the tests'
            # reference ``_active_set_bounds``): c' is the point of their intersection nearest the centre --
            k = n_active
            q = 0
            for j in range(p):
                if out_n[b, j] == 1:
                    face[q] = j
                    side[q] = 1.0 if tc[j] + tr[j] >= caps[j] * (1.0 - 1e-9) else -1.0
                    q += 1
            # the Gram matrix of the touched rows N_q and its inverse (rows numerically dependent, relative
            # det below 1e-12: no test, no bound for that box)
            for q in range(k):
                for q2 in range(k):
                    g = 0.0
                    for a in range(d):
                        g += basis[P, face[q], a] * basis[P, face[q2], a]
                    gram[q, q2] = g
            if k == 1:
                detG = gram[0, 0]
                indep = np.isfinite(detG) and detG > 1e-12 * detG
                gram_inv[0, 0] = 1.0 / detG if indep else np.nan
            elif k == 2:
                scale = gram[0, 0] + gram[1, 1]
                detG = gram[0, 0] * gram[1, 1] - gram[0, 1] * gram[1, 0]
                indep = np.isfinite(detG) and detG > 1e-12 * scale ** 2
                inv_det = 1.0 / detG if indep else np.nan
                gram_inv[0, 0], gram_inv[0, 1] = gram[1, 1] * inv_det, -gram[0, 1] * inv_det
                gram_inv[1, 0], gram_inv[1, 1] = -gram[1, 0] * inv_det, gram[0, 0] * inv_det
            else:
                scale = 0.0
                for q in range(k):
                    scale += gram[q, q]
                detG = _gauss_jordan(gram, lu, gram_inv, k)
                indep = np.isfinite(detG) and detG > 1e-12 * scale ** k
                if not indep:
                    for q in range(k):
                        for q2 in range(k):
                            gram_inv[q, q2] = np.nan
            # W = G^-1 N_S (mu = W g), c' = c - W^T (N_S c + tau0_S - s cap_S)
            for q in range(k):
                for a in range(d):
                    wq = 0.0
                    for q2 in range(k):
                        wq += gram_inv[q, q2] * basis[P, face[q2], a]
                    wmu[q, a] = wq
            for q in range(k):
                o = 0.0
                for a in range(d):
                    o += basis[P, face[q], a] * c[a]
                over[q] = o + tau0[P, face[q]] - side[q] * caps[face[q]]
            inside = indep
            for a in range(d):
                shift = 0.0
                for q in range(k):
                    shift += wmu[q, a] * over[q]
                cp[a] = c[a] - shift
                if not (cp[a] >= lo[b, a] and cp[a] <= hi[b, a]):
                    inside = False
            # the segments from c' to the box's feasible points stay within every cap where c' is within the caps
            # of the touched joints and no other joint's torque range passes its cap (then the feasible
            # gradient serves the centred bounds about c' as well)
            within = True
            for j in range(p):
                if out_n[b, j] == 1:
                    t = tau0[P, j]
                    for a in range(d):
                        t += basis[P, j, a] * cp[a]
                    if not (np.abs(t) <= caps[j]):
                        within = False
                elif clp[j]:
                    within = False
            # P g with P = I - N_S^T W, its components beyond 1e-10 of |g| (P's round-off)
            gmax = 0.0
            for a in range(d):
                gmax = mx(gmax, mx(np.abs(glo[a]), np.abs(ghi[a])))
            eps = 1e-10 * gmax
            excluded = False
            tang_w = 0.0
            for a in range(d):
                tl_a = 0.0
                th_a = 0.0
                tb_lo = 0.0
                tb_hi = 0.0
                for e in range(d):
                    proj = 0.0
                    for q in range(k):
                        proj += basis[P, face[q], a] * wmu[q, e]
                    ql, qh = weighted(gfl[e], gfh[e], (1.0 if a == e else 0.0) - proj)
                    tl_a += ql
                    th_a += qh
                    if not within:
                        ql, qh = weighted(glo[e], ghi[e], (1.0 if a == e else 0.0) - proj)
                        tb_lo += ql
                        tb_hi += qh
                if d > k and (tl_a > eps or th_a < -eps):
                    excluded = True
                if within:
                    tb_lo = tl_a
                    tb_hi = th_a
                if inside:
                    wmax = mx(cp[a] - lo[b, a], hi[b, a] - cp[a])
                    tang_w += mx(np.abs(tb_lo), np.abs(tb_hi)) * wmax
            monotone = indep and excluded
            if inside:
                feas_cp, f_cp, pd_cp, fcp_lo, fcp_hi = _face_point(P, cp, basis, tau0, caps, pk, w, G0, Gu,
                                                                   geometric, m2, subsets, tcp, kc, kerr, kq)
                if feas_cp and pd_cp and np.isfinite(f_cp):
                    out_b[B_FOUND, b] = True
                    out_f[F_FOUND, b] = f_cp
                    for a in range(d):
                        out_u[b, a] = cp[a]
                # f(u) - f(c') = sum_q (s_q mu_q)(s_q N_q . w) + (P g) . w, with s_q N_q . w over the box's
                # feasible part in [s_lo, s_hi] (<= 0)
                n_lo_sum = 0.0
                n_hi_sum = 0.0
                for q in range(k):
                    jq = face[q]
                    sq = side[q]
                    tj_cp = 0.0
                    for a in range(d):
                        tj_cp += basis[P, jq, a] * cp[a]
                    tj_cp = tj_cp + tau0[P, jq]
                    s_lo = ((tc[jq] - tr[jq]) if sq > 0 else -(tc[jq] + tr[jq])) - sq * tj_cp
                    s_hi = mx(caps[jq] - sq * tj_cp, 0.0)
                    s_lo = mn(s_lo, s_hi)
                    mu_lo = 0.0
                    mu_hi = 0.0
                    for a in range(d):
                        if within:
                            ql, qh = weighted(gfl[a], gfh[a], wmu[q, a])
                        else:
                            ql, qh = weighted(glo[a], ghi[a], wmu[q, a])
                        mu_lo += ql
                        mu_hi += qh
                    if sq < 0:
                        mu_lo, mu_hi = -mu_hi, -mu_lo
                    n_lo, n_hi = imul(mu_lo, mu_hi, s_lo, s_hi)
                    n_lo_sum += n_lo
                    n_hi_sum += n_hi
                if np.isfinite(fcp_lo) and np.isfinite(fcp_hi):
                    f_hi = mn(f_hi, fcp_hi + tang_w + n_hi_sum)
                    f_lo = mx(f_lo, fcp_lo - tang_w + n_lo_sum)
                out_f[F_LO, b] = f_lo
                out_f[F_HI, b] = f_hi
        out_b[B_MONOTONE, b] = monotone


@njit(cache=True, error_model="numpy", _nrt=False)
def _point_gradient(P, u, basis, tau0, caps, m2, subsets, pk, k, s, E, g):
    """:func:`point_values` without ``enclose`` at one point ``u`` (d,) of pose ``P``: ``f`` from the tables'
    point values at the torques clipped to the caps (returned), its gradient into ``g`` (d,), and whether every
    torque is within its cap (returned second).  ``k``, ``s``, ``E`` (p,) are scratch."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    p = caps.size
    d = u.size
    feasible = True
    for j in range(p):
        t = 0.0
        for a in range(d):
            t += basis[P, j, a] * u[a]
        t = tau0[P, j] + t
        if not (np.abs(t) <= caps[j]):
            feasible = False
        t = mn(mx(t, -caps[j]), caps[j])
        k[j], s[j] = value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, joint[j], t)
    D = _cb_det(m2, P, subsets, k)
    _cb_slopes(m2, P, subsets, k, E)
    for a in range(d):
        ga = 0.0
        for j in range(p):
            ga += E[j] * s[j] * basis[P, j, a]
        g[a] = ga / D
    return np.log(D), feasible


@njit(cache=True, error_model="numpy", _nrt=False)
def _point_enclosure(P, u, basis, tau0, caps, m2, subsets, pk, zero, b, klo, khi, slo, shi, El, Eh, out_f, out_g):
    """:func:`point_values` with ``enclose`` at one point ``u`` (d,) of pose ``P``: the enclosures of ``f`` into
    ``out_f`` (2,) and of its gradient into ``out_g`` (2, d), the torques of ``zero[b]`` taken as 0 (where
    ``zero`` has a row per point).  ``klo`` ... ``Eh`` (p,) are scratch."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    p = caps.size
    d = u.size
    for j in range(p):
        t = 0.0
        for a in range(d):
            t += basis[P, j, a] * u[a]
        t = mn(mx(tau0[P, j] + t, -caps[j]), caps[j])
        t_lo = t
        if zero.shape[1] == p and zero[b, j]:
            # both sides of 0: the slope enclosure of an interval across 0 (the one-sided slopes of both)
            t_lo = -5e-324
            t = 5e-324
        l_, h_, s_, S_ = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, joint[j], t_lo, t,
                                       False)
        klo[j] = mx(l_, 0.0)
        khi[j] = h_
        slo[j] = s_
        shi[j] = S_
    D_lo = _cb_det(m2, P, subsets, klo)
    D_hi = _cb_det(m2, P, subsets, khi)
    _cb_slopes(m2, P, subsets, klo, El)
    _cb_slopes(m2, P, subsets, khi, Eh)
    inv_lo = 1.0 / D_hi
    inv_hi = 1.0 / D_lo
    out_f[0] = np.log(D_lo)
    out_f[1] = np.log(D_hi)
    for a in range(d):
        out_g[0, a], out_g[1, a] = _natural_slope(P, a, basis, slo, shi, El, Eh, inv_lo, inv_hi)


@njit(cache=True, error_model="numpy", nogil=True)
def point_values(pose, u, basis, tau0, caps, m2, subsets, pk, enclose, zero, out_f, out_g):
    """``f`` and its gradient at points ``u`` (B, d) without the geometric term (torques clipped to the caps).

    Without ``enclose``: ``LndetProblem.point_gradient`` (``out_f[:, 0]`` the value, ``out_g[:, 0]`` the gradient
    from the tables' point values: :func:`_point_gradient`).  With it: ``LndetProblem.point_enclosure``, the
    tables' enclosures over degenerate torque intervals (``out_f[:, 0:2]`` and ``out_g[:, 0:2]``: lower and upper
    ends; :func:`_point_enclosure`); the torques of ``zero`` (B, p) bool (or shape (1, 1): none) are taken as 0,
    with the enclosures of an interval across 0 (the slope enclosure then covers the one-sided slopes of both
    sides).
    """
    B = u.shape[0]
    p = caps.size
    k, khi, s, shi, _, _ = table_scratch(p)
    El = np.empty(p)
    Eh = np.empty(p)
    for b in range(B):
        if enclose:
            _point_enclosure(pose[b], u[b], basis, tau0, caps, m2, subsets, pk, zero, b, k, khi, s, shi, El, Eh,
                             out_f[b], out_g[b])
        else:
            out_f[b, 0] = _point_gradient(pose[b], u[b], basis, tau0, caps, m2, subsets, pk, k, s, El, out_g[b, 0])[0]


@njit(cache=True, error_model="numpy", _nrt=False)
def _point_fg(P, u, basis, tau0, caps, m2, subsets, pk, k, s, E, g):
    """:func:`_point_gradient`, ``+inf`` where a torque passes its cap or ``f`` is NaN (``_faces``'
    ``_point_values_gradients``); the gradient as computed either way."""
    f, feasible = _point_gradient(P, u, basis, tau0, caps, m2, subsets, pk, k, s, E, g)
    return f if feasible and not np.isnan(f) else np.inf


@njit(cache=True, error_model="numpy", _nrt=False)
def _cone_tangent(P, a, X, basis, tau0, caps, m2, subsets, pk, no_zero, klo, khi, slo, shi, El, Eh, fe, ge):
    """``LndetProblem._tangent_bound`` of one cone row at ``a`` (d,) over its box ``[0, X]`` (``no_zero`` of
    shape (1, 1): no torque taken as 0): ``f``'s lower end at ``a`` from the tables' enclosures
    (:func:`_point_enclosure`, into the scratch ``fe`` (2,), ``ge`` (2, d)) plus the least of ``g . (u - a)``
    over the box for ``g`` in the gradient's enclosure."""
    _point_enclosure(P, a, basis, tau0, caps, m2, subsets, pk, no_zero, 0, klo, khi, slo, shi, El, Eh, fe, ge)
    out = fe[0]
    for q in range(a.size):
        d_lo = -a[q]
        d_hi = X[q] - a[q]
        out += mn(mn(ge[0, q] * d_lo, ge[0, q] * d_hi), mn(ge[1, q] * d_lo, ge[1, q] * d_hi))
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def _cone_step(P, xr, X, h, f, g_at, basis, tau0, caps, m2, subsets, pk, settle, steps, short, k, s, E, g, gp, gm,
               gc, gf, at, cand, H, Hs, inv, step, held):
    """One projected Newton iteration of a cone row (:func:`cone_newton`) from ``xr`` (d,), in place, with its
    value ``f`` and gradient ``g_at`` there and its difference step ``h``; returns ``(moved, f)``."""
    d = xr.size
    hl_step = 2.0 * h
    same = True
    for q in range(d):
        at[q] = mn(mx(xr[q], hl_step), X[q] - hl_step)
        if at[q] != xr[q]:
            same = False
    if same:
        for q in range(d):
            g[q] = g_at[q]
    else:
        _point_fg(P, at, basis, tau0, caps, m2, subsets, pk, k, s, E, g)
    for b in range(d):
        at[b] += h
        _point_fg(P, at, basis, tau0, caps, m2, subsets, pk, k, s, E, gp)
        at[b] -= 2.0 * h
        _point_fg(P, at, basis, tau0, caps, m2, subsets, pk, k, s, E, gm)
        at[b] += h
        for q in range(d):
            H[q, b] = (gp[q] - gm[q]) / (2.0 * h)
    for q in range(d):
        for b in range(q + 1, d):
            sym = 0.5 * (H[q, b] + H[b, q])
            H[q, b] = sym
            H[b, q] = sym
    fine = not (np.isinf(f) or np.isnan(f))
    for q in range(d):
        held[q] = ((xr[q] <= 4.0 * hl_step) and (g[q] > 0.0)) or ((xr[q] >= X[q] - 4.0 * hl_step) and (g[q] < 0.0))
    total = 0.0
    for q in range(d):
        gf[q] = 0.0 if held[q] else g[q]
        if not np.isfinite(gf[q]):
            fine = False
        total += np.abs(gf[q]) * X[q]
        for b in range(d):
            Hs[q, b] = (1.0 if q == b else 0.0) if (held[q] or held[b]) else H[q, b]
            if not np.isfinite(Hs[q, b]):
                fine = False
    if not fine or total < settle:
        return False, f  # no step is tried: the row stays where it is
    # the shifted Hessian (_faces._projected_newton): its least eigenvalue at least 1e-12 of its trace
    if d == 2:
        lam = 0.5 * (Hs[0, 0] + Hs[1, 1]) - np.hypot(0.5 * (Hs[0, 0] - Hs[1, 1]), Hs[0, 1])
        scale = np.abs(Hs[0, 0] + Hs[1, 1])
    else:
        lam = Hs[0, 0]
        scale = np.abs(Hs[0, 0])
    shift = 0.0 if lam > 1e-12 * scale else 1e-12 * scale - lam
    for q in range(d):
        for b in range(d):
            if scale > 1e-150:
                Hs[q, b] = Hs[q, b] + (shift if q == b else 0.0)
            else:
                Hs[q, b] = 1.0 if q == b else 0.0
    # its (pseudo-)inverse as _faces._pseudo_inverse takes it
    if d == 2:
        a_, b_, c_ = Hs[0, 0], 0.5 * (Hs[0, 1] + Hs[1, 0]), Hs[1, 1]
        det = a_ * c_ - b_ * b_
        if det > 0 and np.isfinite(det):
            inv[0, 0] = c_ / det
            inv[1, 1] = a_ / det
            inv[0, 1] = -b_ / det
            inv[1, 0] = -b_ / det
        else:
            # (round-off only: the shift leaves det >= 1e-12 trace^2) the pseudo-inverse of the symmetric matrix by
            # its eigenvalues in closed form, an eigenvalue under 1e-15 of the other's magnitude taken as 0
            half = np.hypot(0.5 * (a_ - c_), b_)
            for q in range(2):
                inv[q, 0] = 0.0
                inv[q, 1] = 0.0
            for sg in (1.0, -1.0):
                lam_e = 0.5 * (a_ + c_) + sg * half
                if np.abs(lam_e) > 1e-15 * (np.abs(0.5 * (a_ + c_)) + half):
                    # its eigenvector (b, lam - a) or (lam - c, b), whichever is longer
                    e0, e1 = b_, lam_e - a_
                    if np.hypot(e0, e1) < np.hypot(lam_e - c_, b_):
                        e0, e1 = lam_e - c_, b_
                    n2 = e0 * e0 + e1 * e1
                    if n2 > 0.0:
                        inv[0, 0] += e0 * e0 / (n2 * lam_e)
                        inv[0, 1] += e0 * e1 / (n2 * lam_e)
                        inv[1, 0] += e0 * e1 / (n2 * lam_e)
                        inv[1, 1] += e1 * e1 / (n2 * lam_e)
    else:
        # 1 / h, as the SVD's v s^-1 u^T of a 1x1 matrix (0 for h = 0)
        inv[0, 0] = 1.0 / Hs[0, 0] if Hs[0, 0] != 0.0 else 0.0
    for q in range(d):
        v = 0.0
        for b in range(d):
            v += inv[q, b] * gf[b]
        step[q] = v
    # the first step length whose projected point lowers f
    for i in range(steps.size + short.size):
        length = steps[i] if i < steps.size else short[i - steps.size]
        for q in range(d):
            cand[q] = mn(mx(xr[q] - length * step[q], 0.0), X[q])
        fc = _point_fg(P, cand, basis, tau0, caps, m2, subsets, pk, k, s, E, gc)
        if fc < f:
            for q in range(d):
                xr[q] = cand[q]
                g_at[q] = gc[q]
            return True, fc
    return False, f


@njit(cache=True, error_model="numpy", nogil=True)
def cone_newton(group, x, hi, basis, tau0, caps, m2, subsets, pk, pk_steps, reach, iterations, settle, steps, short,
                inside, prune, f_out, stopped):
    """``_faces._projected_newton`` with ``cone_minimum``'s pruning, compiled: projected Newton steps for the
    minimum of ``f`` (:func:`_point_fg`, row ``r`` the problem's pose ``r``) over the boxes ``[0, hi]`` (R, d),
    ``d`` 1 or 2, from ``x`` (R, d), which ends at each row's last point; ``f_out`` (R,) its value.

    The rows of one pose of ``cone_minimum`` (``group`` (R,), non-decreasing) step together, iteration by
    iteration.  Each iteration of a row: the gradient two difference steps ``h = 1e-7 max(hi[r])`` inside the
    box and the Hessian by central differences of it, symmetrised; the coordinates held at a bound (within four
    such steps of it with the gradient pushing out) fixed; the Hessian shifted to a least eigenvalue of ``1e-12``
    of its trace (the identity where it vanishes); the first of the step lengths ``steps``, then of ``short``,
    whose projected point lowers ``f``.  A row ends once no step lowers ``f``, its free gradient times the box
    sums to under ``settle``, or after ``iterations``; or once, after an iteration, its tangent bound at its
    point moved ``inside`` (times ``hi``) into the cone (:func:`_cone_tangent`), with every torque within
    ``reach (1 - 1e-12)``, passes its pose's best value by ``prune``: that bound into ``stopped`` (NaN for the
    other rows).  Only the point of a tangent plane comes from the steps: no bound relies on it.  The steps read
    their point values from ``pk_steps``, the bounds from ``pk`` (the same tables; ``cone_minimum`` passes a
    measured law's interpolated values for the steps, its exact ones for the bounds).
    """
    R, d = x.shape
    p = caps.size
    k = np.empty(p)
    s = np.empty(p)
    E = np.empty(p)
    khi = np.empty(p)
    shi = np.empty(p)
    Eh = np.empty(p)
    g = np.empty(d)
    gp = np.empty(d)
    gm = np.empty(d)
    gc = np.empty(d)
    gf = np.empty(d)
    at = np.empty(d)
    cand = np.empty(d)
    a = np.empty(d)
    fe = np.empty(2)
    ge = np.empty((2, d))
    no_zero = np.zeros((1, 1), dtype=np.bool_)
    H = np.empty((d, d))
    Hs = np.empty((d, d))
    inv = np.empty((d, d))
    step = np.empty(d)
    held = np.empty(d, dtype=np.bool_)
    g_at = np.empty((R, d))
    h = np.empty(R)
    live = np.empty(R, dtype=np.bool_)
    r0 = 0
    while r0 < R:
        r1 = r0
        while r1 < R and group[r1] == group[r0]:
            r1 += 1
        for r in range(r0, r1):
            h[r] = hi[r, 0]
            for q in range(1, d):
                h[r] = mx(h[r], hi[r, q])
            h[r] *= 1e-7
            f_out[r] = _point_fg(r, x[r], basis, tau0, caps, m2, subsets, pk_steps, k, s, E, g_at[r])
            stopped[r] = np.nan
            live[r] = True
        for _ in range(iterations):
            any_live = False
            for r in range(r0, r1):
                if live[r]:
                    moved, f_out[r] = _cone_step(r, x[r], hi[r], h[r], f_out[r], g_at[r], basis, tau0, caps, m2,
                                                 subsets, pk_steps, settle, steps, short, k, s, E, g, gp, gm, gc, gf, at,
                                                 cand, H, Hs, inv, step, held)
                    live[r] = moved
                    any_live = any_live or moved
            if not any_live:
                break
            best = np.inf
            for r in range(r0, r1):
                best = mn(best, f_out[r])
            for r in range(r0, r1):
                if not live[r]:
                    continue
                ok = True
                for q in range(d):
                    a[q] = mn(mx(x[r, q], inside * hi[r, q]), hi[r, q])
                for j in range(p):
                    t = 0.0
                    for q in range(d):
                        t += basis[r, j, q] * a[q]
                    if not (np.abs(t) <= reach[j] * (1.0 - 1e-12)):
                        ok = False
                if not ok:
                    continue
                b = _cone_tangent(r, a, hi[r], basis, tau0, caps, m2, subsets, pk, no_zero, k, khi, s, shi, E, Eh, fe,
                                  ge)
                if b > best + prune:
                    stopped[r] = b
                    live[r] = False
        r0 = r1


@njit(cache=True, error_model="numpy", nogil=True)
def refined_values(values, slopes, R, which, local, h, g_out, dg_out):
    """``g`` and ``dg/dt`` (``t = |tau|``) in refined cells of width ``h`` (``EvenFunctionTable.refined``):
    Hermite interpolation between the nodes of block ``which[n]`` (``R`` sub-cells, ``R + 1`` nodes at offset
    ``which[n] (R + 1)`` of the flat ``values``, ``slopes``) at the distance ``local[n]`` from the cell's left
    edge; the arithmetic of :func:`value_slope` in a refined cell."""
    for n in range(local.size):
        g, dg = _hermite(values, slopes, which[n] * (R + 1), h / R, R, h, local[n])
        g_out[n] = g
        dg_out[n] = dg


@njit(cache=True, error_model="numpy", nogil=True)
def hermite_values(values, slopes, h, cells, cap, tau, g_out, dg_out, with_slopes):
    """``EvenFunctionTable.value_and_slope`` (``value`` without ``with_slopes``) of a flat array ``tau``.

    The VIA tables sample their co-contraction at some 10^7 points when they are built: in NumPy each point
    costs about 90 ns of gathers and temporaries, here a few.
    """
    for n in range(tau.size):
        g, dg = _hermite(values, slopes, 0, h, cells, cap, tau[n])
        g_out[n] = g
        if with_slopes:
            dg_out[n] = dg * np.sign(tau[n])


@njit(cache=True, error_model="numpy", _nrt=False)
def _via_sum(values, slopes, h, cells, cap, t1, t):
    """A VIA's stiffness ``kappa(t_1) + kappa(t_1 - t)`` at net torque ``t`` and first-spring torque ``t_1``
    (``kappa`` the spring's table, interpolated as ``EvenFunctionTable.value``)."""
    return _hermite(values, slopes, 0, h, cells, cap, t1)[0] + _hermite(values, slopes, 0, h, cells, cap, t1 - t)[0]


@njit(cache=True, error_model="numpy", nogil=True)
def via_search(values, slopes, h, cells, cap, t, s, sign, golden, h_out, t1_out, g_out, x_out):
    """The sampled and refined co-contraction of ``via_optimum`` at every net torque ``t`` (n,).

    ``s`` (S,) are the sample positions in ``[0, 1]``; ``sign`` is 1 for the minimum, -1 for the maximum.
    The sums at the samples go to ``h_out`` (n, S) and the samples to ``t1_out`` (n, S) where those have rows
    (the table builder's certificate uses them); the best stiffness and first-spring torque go to ``g_out``
    and ``x_out``.
    """
    T = 0.5 * cap  # the spring's torque limit: the VIA table covers |tau| <= 2 T
    S = s.size
    store = h_out.shape[0] > 0
    for n in range(t.size):
        tn = t[n]
        best = np.inf
        jbest = 0
        t1best = 0.0
        hbest = 0.0
        t1a = 0.0
        t1b = 0.0
        prev = 0.0
        for k in range(S):
            x = (tn - T) + s[k] * (2.0 * T - tn)
            hk = _via_sum(values, slopes, h, cells, cap, x, tn)
            if store:
                h_out[n, k] = hk
                t1_out[n, k] = x
            if sign * hk < best:
                best = sign * hk
                jbest = k
                t1best = x
                hbest = hk
                t1a = prev if k > 0 else x
            if k == jbest + 1:
                t1b = x
            prev = x
        if jbest == S - 1:
            t1b = t1best
        a = t1a
        b = t1b
        ratio = 0.5 * (np.sqrt(5.0) - 1.0)
        for _ in range(golden):
            c = b - ratio * (b - a)
            e = a + ratio * (b - a)
            fc = _via_sum(values, slopes, h, cells, cap, c, tn)
            fe = _via_sum(values, slopes, h, cells, cap, e, tn)
            if sign * fc < sign * fe:
                b = e
            else:
                a = c
        x = 0.5 * (a + b)
        g = _via_sum(values, slopes, h, cells, cap, x, tn)
        if sign * g < sign * hbest:
            g_out[n] = g
            x_out[n] = x
        else:
            g_out[n] = hbest
            x_out[n] = t1best


@njit(cache=True, error_model="numpy")
def _slope_spread(cap_t, h_t, cells_t, soff, sp, log2, lo, hi):
    """``EvenFunctionTable.slope_spread`` of one signed interval (cells' slope ranges only)."""
    cap = cap_t[0]
    lo = mn(mx(lo, -cap), cap)
    hi = mn(mx(hi, -cap), cap)
    cross = (lo <= 0.0) and (hi >= 0.0)
    a = 0.0 if cross else mn(np.abs(lo), np.abs(hi))
    b = mx(np.abs(lo), np.abs(hi))
    x, y = _query_index(h_t, cells_t, soff, log2, 0, a, b)
    s_lo = mn(sp[x + 2], sp[y + 2])
    s_hi = mx(sp[x + 3], sp[y + 3])
    return 2.0 * mx(np.abs(s_lo), np.abs(s_hi)) if cross else s_hi - s_lo


@njit(cache=True, error_model="numpy")
def _chord(pk, a, b, ha, hb, shift, sign):
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    _, _, d1lo, d1hi = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, 0, a, b, False)
    _, _, d2lo, d2hi = table_bounds(cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, pq, 0, a - shift,
                                     b - shift, False)
    delta = 0.25 * (b - a) * ((d1hi + d2hi) - (d1lo + d2lo))
    return mn(ha, hb) - delta if sign > 0 else mx(ha, hb) + delta


@njit(cache=True, error_model="numpy", nogil=True)
def via_certificate(pk, t, t1, h, g, sign, rounds, out):
    """``_tables._via_certificate`` (the chord bounds of a VIA's co-contraction) for a table whose point
    values are interpolated: the same intervals, halved depth first instead of breadth first (the bound is a
    minimum or maximum over them, whatever the order)."""
    cap_t, h_t, cells_t, voff, soff, vals, slopes, sp, log2, joint, pq = pk
    n, S = h.shape
    stack_a = np.empty(rounds + 2)
    stack_b = np.empty(rounds + 2)
    stack_ha = np.empty(rounds + 2)
    stack_hb = np.empty(rounds + 2)
    stack_depth = np.empty(rounds + 2, dtype=np.int64)
    for row in range(n):
        shift = t[row]
        target = 1e-12 * np.abs(g[row])
        bound = np.inf if sign > 0 else -np.inf
        for k in range(S - 1):
            a = t1[row, k]
            b = t1[row, k + 1]
            ha = h[row, k]
            hb = h[row, k + 1]
            coarse = 0.25 * (b - a) * (_slope_spread(cap_t, h_t, cells_t, soff, sp, log2, a, b)
                                       + _slope_spread(cap_t, h_t, cells_t, soff, sp, log2, a - shift, b - shift))
            c = mn(ha, hb) - coarse if sign > 0 else mx(ha, hb) + coarse
            if sign * (g[row] - c) <= target:
                bound = mn(bound, c) if sign > 0 else mx(bound, c)
                continue
            # the intervals near the optimum: halved until their chord bound is within the target
            top = 0
            stack_a[0], stack_b[0], stack_ha[0], stack_hb[0], stack_depth[0] = a, b, ha, hb, 0
            top = 1
            while top > 0:
                top -= 1
                a, b, ha, hb, depth = stack_a[top], stack_b[top], stack_ha[top], stack_hb[top], stack_depth[top]
                c = _chord(pk, a, b, ha, hb, shift, sign)
                if depth < rounds and sign * (g[row] - c) > target:
                    m = 0.5 * (a + b)
                    hm = (value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, 0, m)[0]
                          + value_slope(cap_t, h_t, cells_t, voff, vals, slopes, pq, 0, m - shift)[0])
                    stack_a[top], stack_b[top], stack_ha[top], stack_hb[top] = m, b, hm, hb
                    stack_depth[top] = depth + 1
                    top += 1
                    stack_a[top], stack_b[top], stack_ha[top], stack_hb[top] = a, m, ha, hm
                    stack_depth[top] = depth + 1
                    top += 1
                else:
                    bound = mn(bound, c) if sign > 0 else mx(bound, c)
        # the best value itself bounds the optimum on the other side
        out[row] = mn(bound, g[row]) if sign > 0 else mx(bound, g[row])


@njit(cache=True, error_model="numpy", nogil=True)
def update_level(pose, keep, f_lo, f_hi, c, f_c, feas_c, pd_c, no_pd, fce_lo, fce_hi, ex_rows, ex_u, ex_f, sign,
                 geometric, tol, rtol, group_size, best, best_u, found, found_pd, found_nonpd, nonpd_u, settled, frozen,
                 is_frozen, alive, opt):
    """One level's bookkeeping of ``branch_and_bound`` after its boxes are bounded (the loop body in NumPy
    before): incumbents from the feasible centres and the face points ``ex_*``, then which boxes are settled
    (within ``tol + rtol |incumbent|`` of the incumbent of their group; with ``rtol > 0`` an infinite incumbent
    settles every box that cannot beat it), stuck (their centre's enclosure is wider than ``tol``) or alive.
    The per-pose arrays are updated in place; returns the number of boxes alive.
    """
    B = pose.size
    N = best.size
    d = c.shape[1]
    upd = np.full(N, -np.inf)
    win = np.full(N, -1, dtype=np.int64)  # the winning candidate: a box (b) or a face point (B + e)
    nonpd_new = np.zeros(N, dtype=np.bool_)
    touched = np.empty(B + ex_rows.size, dtype=np.int64)
    n_touched = 0
    for b in range(B):
        P = pose[b]
        if not (feas_c[b] and keep[b]):
            continue
        found[P] = True
        if pd_c[b]:
            found_pd[P] = True
            score = sign * f_c[b]
            if score > upd[P]:  # strictly: the first of equal scores wins, as in order
                if win[P] < 0:
                    touched[n_touched] = P
                    n_touched += 1
                upd[P] = score
                win[P] = b
        else:
            if not found_nonpd[P]:
                for a in range(d):
                    nonpd_u[P, a] = c[b, a]  # the last such centre of the level
            nonpd_new[P] = True
    for e in range(ex_rows.size):
        P = pose[ex_rows[e]]
        found[P] = True
        found_pd[P] = True
        score = sign * ex_f[e]
        if score > upd[P]:
            if win[P] < 0:
                touched[n_touched] = P
                n_touched += 1
            upd[P] = score
            win[P] = B + e
    for i in range(n_touched):
        P = touched[i]
        if upd[P] > best[P]:
            best[P] = upd[P]
            w = win[P]
            for a in range(d):
                best_u[P, a] = c[w, a] if w < B else ex_u[w - B, a]
    for P in range(N):
        if nonpd_new[P]:
            found_nonpd[P] = True
    # the incumbent shared by the group of each pose (the parts of one pose's feasible set)
    shared = best.copy()
    if group_size > 1:
        for g0 in range(0, N, group_size):
            m = -np.inf
            for P in range(g0, g0 + group_size):
                m = mx(m, best[P])
            for P in range(g0, g0 + group_size):
                shared[P] = m
    n_alive = 0
    for b in range(B):
        P = pose[b]
        o = f_hi[b] if sign > 0 else -f_lo[b]
        if geometric and sign < 0 and no_pd[b]:
            o = -np.inf  # no positive definite point: nothing to minimise there
        opt[b] = o
        # +inf stays: a box that may hold both definite and indefinite K_x is searched on (minimum)
        live = keep[b] and not np.isnan(o) and o > -np.inf
        if live and geometric and sign < 0 and found_pd[P] and found_nonpd[P]:
            live = False  # the minimum is -inf, certified
        margin = tol
        if rtol > 0.0:
            s = shared[P]
            margin = tol + rtol * abs(s) if (s - s) == 0.0 else np.inf  # s - s: 0 unless s is infinite or NaN
        if live and o <= shared[P] + margin:
            settled[P] = mx(settled[P], o)
            live = False
        if live:
            point_hi = fce_hi[b] if sign > 0 else -fce_lo[b]
            if fce_hi[b] - fce_lo[b] > tol and o <= point_hi + tol:
                frozen[P] = mx(frozen[P], o)
                is_frozen[P] = True
                live = False
        alive[b] = live
        n_alive += 1 if live else 0
    return n_alive


@njit(cache=True, error_model="numpy", nogil=True)
def split_boxes(pose, lo, hi, alive, n_alive, scale, split_at):
    """The live boxes cut in two along their widest side relative to ``scale`` (per pose), at ``split_at`` of
    it: the lower parts first, then the upper ones, each in the boxes' order."""
    d = lo.shape[1]
    out_pose = np.empty(2 * n_alive, dtype=np.int64)
    out_lo = np.empty((2 * n_alive, d))
    out_hi = np.empty((2 * n_alive, d))
    i = 0
    for b in range(pose.size):
        if not alive[b]:
            continue
        P = pose[b]
        axis = 0
        widest = (hi[b, 0] - lo[b, 0]) / scale[P]
        for a in range(1, d):
            wa = (hi[b, a] - lo[b, a]) / scale[P]
            if wa > widest:
                widest = wa
                axis = a
        mid = lo[b, axis] + split_at * (hi[b, axis] - lo[b, axis])
        out_pose[i] = P
        out_pose[n_alive + i] = P
        for a in range(d):
            out_lo[i, a] = lo[b, a]
            out_hi[i, a] = hi[b, a]
            out_lo[n_alive + i, a] = lo[b, a]
            out_hi[n_alive + i, a] = hi[b, a]
        out_hi[i, axis] = mid
        out_lo[n_alive + i, axis] = mid
        i += 1
    return out_pose, out_lo, out_hi


@njit(cache=True, error_model="numpy", nogil=True)
def anchor_split(pose, lo, hi, best_u, basis, tau0, convex_cap, convex_reach):
    """The minimum's boxes that hold their pose's incumbent ``best_u``, cut into the largest box about it on
    which every ``|tau_j|`` stays within ``convex_cap_j``, or keeps the incumbent's sign and stays within
    ``convex_reach_j`` (where ``ln k_j`` is convex, so that the tangent plane there certifies it at once), and the
    ``2 d`` slabs of the rest; the other boxes as they are.

    Returns
    -------
    pose, lo, hi : the boxes, the cut ones' parts in place of them (empty slabs left out)
    """
    B, d = lo.shape
    p = convex_cap.size
    out_pose = np.empty(B * (2 * d + 1), dtype=np.int64)
    out_lo = np.empty((B * (2 * d + 1), d))
    out_hi = np.empty((B * (2 * d + 1), d))
    alo = np.empty(d)
    ahi = np.empty(d)
    n = 0
    for b in range(B):
        P = pose[b]
        inside = True
        for a in range(d):
            x = best_u[P, a]
            if not (x > lo[b, a] and x < hi[b, a]):
                inside = False
        t = 0.0
        if inside:
            # the largest t with |tau_j(a)| + sum_a |N_ja| t (hi_a - lo_a) <= convex_cap_j for every j
            t = np.inf
            for j in range(p):
                tj = tau0[P, j]
                reach = 0.0
                for a in range(d):
                    tj += basis[P, j, a] * best_u[P, a]
                    reach += np.abs(basis[P, j, a]) * (hi[b, a] - lo[b, a])
                room = 0.999 * convex_cap[j] - np.abs(tj)
                if convex_reach[j] > convex_cap[j]:
                    # convex on one sign only: tau_j keeps the incumbent's, within the reach, if that is wider
                    room = mx(room, mn(0.999 * convex_reach[j] - np.abs(tj), 0.999 * np.abs(tj)))
                if reach > 0.0:
                    t = mn(t, room / reach)
                elif room < 0.0:
                    t = 0.0
        # worth it between a thousandth of the box and a half of it (beyond, halving gets there as soon)
        if not (t > 1e-3 and t < 0.5):
            out_pose[n] = P
            for a in range(d):
                out_lo[n, a] = lo[b, a]
                out_hi[n, a] = hi[b, a]
            n += 1
            continue
        for a in range(d):
            half = t * (hi[b, a] - lo[b, a])
            alo[a] = mx(lo[b, a], best_u[P, a] - half)
            ahi[a] = mn(hi[b, a], best_u[P, a] + half)
        out_pose[n] = P
        for a in range(d):
            out_lo[n, a] = alo[a]
            out_hi[n, a] = ahi[a]
        n += 1
        # B minus A: for each axis i, the slabs below and above A along i, over A's range on the axes
        # before i and the whole box on those after it
        for i in range(d):
            for upper in range(2):
                lo_i = ahi[i] if upper else lo[b, i]
                hi_i = hi[b, i] if upper else alo[i]
                if not (hi_i > lo_i):
                    continue
                out_pose[n] = P
                for a in range(d):
                    if a < i:
                        out_lo[n, a] = alo[a]
                        out_hi[n, a] = ahi[a]
                    elif a == i:
                        out_lo[n, a] = lo_i
                        out_hi[n, a] = hi_i
                    else:
                        out_lo[n, a] = lo[b, a]
                        out_hi[n, a] = hi[b, a]
                n += 1
    return out_pose[:n].copy(), out_lo[:n].copy(), out_hi[:n].copy()


def load_kernels(*, control: bool = True) -> None:
    """Compile (or load from Numba's cache) every kernel of this module and, with ``control``, the control
    quantities' (:func:`._form_kernels.load_form_kernels`, which loads the chords' too), with the argument
    types vsmlab uses.

    The first call of a kernel in a process compiles it (some 20-25 s for all of them) or, once that has been
    cached next to this file, loads it (some 0.3 s, most of it Numba's own start).  ``stiffness_table`` calls
    this before it forks its workers, so that they inherit the compiled code instead of each compiling it;
    ``make install`` calls it to fill the cache.

    Parameters
    ----------
    control : bool, optional
        Load the control quantities' kernels too (default).  The ``ln det`` range never calls them: its
        tables and pose-sharing runs pass False, and do not load what they will not use (some 0.15 s of a
        command's start; a process that later asks for a control range loads them at its first call).
    """
    cells = 4
    values = np.linspace(1.0, 2.0, cells + 1)
    slopes = np.full(cells + 1, 1.0)
    out = np.empty(3)
    hermite_values(values, slopes, 0.25, cells, 1.0, np.zeros(3), out, out.copy(), True)
    via_search(values, slopes, 0.25, cells, 1.0, np.zeros(2), np.linspace(0.0, 1.0, 3), 1.0, 2,
               np.empty((0, 3)), np.empty((0, 3)), np.empty(2), np.empty(2))
    levels = 3
    pq = (np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(1),
          np.zeros(4), np.zeros(1), np.full(cells + 1, -1, dtype=np.int64), np.zeros(1), np.zeros(1),
          np.zeros(1, dtype=np.int64))
    refined_values(values, slopes, cells, np.zeros(2, dtype=np.int64), np.zeros(2), 1.0, np.empty(2), np.empty(2))
    pk = (np.ones(1), np.full(1, 0.25), np.full(1, cells, dtype=np.int64), np.zeros(1, dtype=np.int64),
          np.zeros(1, dtype=np.int64), values, slopes, np.zeros(levels * cells * TABLE_COLUMNS),
          np.array([0, 0, 1, 1, 2], dtype=np.int64), np.zeros(2, dtype=np.int64), pq)
    N, p, d = 1, 2, 1
    B = 2
    box_bounds(np.zeros(B, dtype=np.int64), np.full((B, d), -0.5), np.full((B, d), 0.5), np.ones((N, p, d)),
               np.zeros((N, p)), np.ones(p), np.ones((N, p), dtype=np.bool_), np.ones((N, 1)),
               np.array([[0, 1]], dtype=np.int64), np.zeros((1, 1, 3)), np.zeros((1, 3)), np.zeros((1, 1, 3)),
               False, False, 1.0, np.full(N, -np.inf), 1e-6, pk, np.empty((6, B)), np.empty((B, d)),
               np.empty((2, B, d)), np.empty((4, B, p)), np.empty((7, B), dtype=np.bool_),
               np.empty((B, p + 1), dtype=np.int64), np.empty((B, d)))
    via_certificate(pk, np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3)), np.ones(1), 1.0, 2, np.empty(1))
    z = np.zeros(B)
    f = np.zeros(B, dtype=np.bool_)
    t = np.ones(B, dtype=np.bool_)
    state = (np.full(N, -np.inf), np.zeros((N, d)), np.zeros(N, dtype=np.bool_), np.zeros(N, dtype=np.bool_),
             np.zeros(N, dtype=np.bool_), np.zeros((N, d)), np.zeros(N), np.zeros(N), np.zeros(N, dtype=np.bool_))
    update_level(np.zeros(B, dtype=np.int64), t, z, z, np.zeros((B, d)), z, t, t, f, z, z,
                 np.zeros(0, dtype=np.int64), np.zeros((0, d)), np.zeros(0), 1.0, False, 1e-6, 0.0, 1, *state, t.copy(),
                 np.empty(B))
    split_boxes(np.zeros(B, dtype=np.int64), np.zeros((B, d)), np.ones((B, d)), t, B, np.ones(N), 0.5)
    anchor_split(np.zeros(B, dtype=np.int64), np.zeros((B, d)), np.ones((B, d)), np.full((N, d), 0.5),
                 np.ones((N, p, d)), np.zeros((N, p)), np.ones(p), np.ones(p))
    for enclose in (False, True):
        point_values(np.zeros(B, dtype=np.int64), np.zeros((B, d)), np.ones((N, p, d)), np.zeros((N, p)), np.ones(p),
                     np.ones((N, 1)), np.array([[0, 1]], dtype=np.int64), pk, enclose, np.zeros((1, 1), dtype=np.bool_),
                     np.empty((B, 2)), np.empty((B, 2, d)))
    cone_newton(np.zeros(B, dtype=np.int64), np.full((B, d), 0.5), np.ones((B, d)), np.ones((B, p, d)),
                np.zeros((B, p)), np.ones(p), np.ones((B, 1)), np.array([[0, 1]], dtype=np.int64), pk, pk, np.ones(p), 2,
                1e-8, np.ones(1), np.full(1, 0.5), 1e-9, 1e-7, np.empty(B), np.empty(B))
    if not control:
        return
    # the control quantities' kernel, which imports this module's helpers (so imported here, not at the top)
    from ._form_kernels import load_form_kernels
    load_form_kernels(pk)


def kernels_cached(*, control: bool = True):
    """Whether every kernel of this module and, with ``control``, of :mod:`._form_kernels` and the chords' is in
    Numba's cache for its current source (so that the first call loads it instead of compiling it): the kernels
    :func:`load_kernels` loads with the same ``control``; None where that cannot be told (another Numba cache
    layout)."""
    kernels = (box_bounds, point_values, cone_newton, hermite_values, refined_values, via_search, via_certificate,
               update_level, split_boxes, anchor_split)
    try:
        cached = all(len(k._cache._cache_file._load_index()) > 0 for k in kernels)
    except (AttributeError, OSError):
        return None
    if not control:
        return cached
    from ._form_kernels import form_kernels_cached
    forms = form_kernels_cached()
    return None if forms is None else cached and forms


# Numba drops a kernel's cache when its own file changes, not when a helper that it inlines from this module does:
# before any kernel of this module, _form_kernels or _chord_kernels is compiled or loaded (at its first call), the
# caches of all three go if any of their sources changed since the last check (_kernel_cache)
keep_current(hermite_values)

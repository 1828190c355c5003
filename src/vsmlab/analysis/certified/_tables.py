r"""Joint stiffness as a function of joint torque, tabulated with enclosures for certified bounds.

The certified optimiser (:mod:`vsmlab.analysis.certified._driver`) needs, for every actuated joint, its
stiffness ``g(tau)`` as a function of the net joint torque, its slope ``g'(tau)``, and *enclosures*: for any
torque interval, a lower and an upper bound of ``g`` and of ``g'`` over it.  Spring laws are odd, so every
``g`` here is even in ``tau``; a table covers ``t = |tau|`` in ``[0, cap]``:

- an SEA: ``g = kappa(t) = s'(s^{-1}(t))``, ``cap = s(gamma_max)``;
- a VIA, whose co-contraction is free: the largest and the smallest stiffness that it can have while holding
  net torque ``t`` with both springs within ``gamma_max``,

  .. math:: g_{\max}(t) = \max_{t_1} \kappa(t_1) + \kappa(t_1 - t), \qquad
            g_{\min}(t) = \min_{t_1} \kappa(t_1) + \kappa(t_1 - t), \qquad |t_1|, |t_1 - t| \le s(\gamma_{max}),

  ``cap = 2 s(gamma_max)``.  ``det K_x`` is non-decreasing in every joint stiffness (and so is it on positive
  definite ``K_x`` with the geometric term), so the maximum of ``ln det K_x`` takes ``g_max`` and the minimum
  ``g_min``: the co-contraction leaves the search.

Node values and slopes are exact (spring inverses by Newton).  A cell's enclosure is the range of its two
node values widened by a bound of how far the function can leave the chord between them,
``h max|g''| / 8`` per unit slope change; ``|g''|`` is estimated from the slope changes of the cell and its
neighbours with a factor 2 of safety, and every enclosure is checked at build time against exact values at
four points inside every cell (widened further where one falls outside).  Queries over a torque interval take
the minimum and maximum over the cells it covers, in O(1) with sparse tables.
"""

from __future__ import annotations

import numpy as np

from ...model import VIA, CubicSpring, ExponentialSpring, LinearSpring, MeasuredSpring, SineCubicSpring

#: The laws whose ``kappa(tau)`` is C^1 with a bounded second derivative on ``[0, cap]`` (closed forms): their
#: tables carry curvature enclosures (``EvenFunctionTable(smooth=True)``)
_SMOOTH_LAWS = (SineCubicSpring, LinearSpring, CubicSpring, ExponentialSpring)

# The compiled kernels (:mod:`._kernels`, Numba: some 0.3 s to import and 0.6 s to load on first call) are imported
# where they run: a VIA's co-contraction search and certificate, and a refined cell's points.  The tables of an
# SEA are built and evaluated in NumPy (:meth:`EvenFunctionTable._hermite`), so that a problem every pose of which
# is settled in closed form (a measured law without a load, SPEC section 10) imports no Numba.

__all__ = ["EvenFunctionTable", "joint_tables", "kappa_table", "via_optimum", "via_tables", "TABLE_CELLS",
           "VIA_SAMPLES", "VIA_CERTIFICATE_ROUNDS"]

#: Cells of every table on ``[0, cap]``.  With 4096 cells the enclosures of the paper's law are about
#: 1e-7 wide (relative), far inside the optimiser's default tolerance of 1e-6 in ``ln det``.
TABLE_CELLS = 4096
#: Check points inside every cell when a table is built (exact evaluations): 16 for a spring's kappa, 4 for
#: the sampled VIA tables (each of their evaluations samples the co-contraction).
_CHECKS = 16
_VIA_CHECKS = 4
#: Samples of the co-contraction ``t_1`` per torque node for a VIA law that is not stiffening.
VIA_SAMPLES = 513
#: Cells of a VIA table found by sampling (each node costs a sample of the co-contraction).
_VIA_CELLS = 1024
#: Halvings of a sample interval of the co-contraction in the chord certificate (30: 1e-9 of the interval).
VIA_CERTIFICATE_ROUNDS = 30
#: A law's cells whose interpolation error exceeds 1e-11 of its largest value (the level below which the
#: interpolant counts as exact, as for a smooth law) are refined into this many sub-cells of exact nodes, at most
#: :data:`_REFINE_MAX_CELLS` of them (the worst): a kink of the stiffness (a slope jump J) leaves an error of
#: about h J / 8 in its cell, some 1e-4 of kappa with 4096 cells, which no box can shrink; 8192 sub-cells make it
#: some 1e-8, well inside the default tolerance of 1e-6 in ln det.
_REFINE_CELLS = 8192
_REFINE_MAX_CELLS = 32


class EvenFunctionTable:
    """An even function ``g(tau)`` tabulated on ``|tau|`` in ``[0, cap]``, with value and slope enclosures.

    Parameters
    ----------
    cap : float
        Largest ``|tau|`` of the table (torques beyond are clipped to it).
    values : ndarray, shape (M + 1,)
        ``g`` at the nodes ``t_i = i cap / M``.
    slopes : ndarray, shape (M + 1,)
        ``g'`` at the nodes (derivative with respect to ``t = |tau|``).
    exact : callable, optional
        ``exact(t) -> (g, g')`` for arrays of ``t`` in ``[0, cap]``: used to check the enclosures at
        :data:`_CHECKS` points inside every cell when the table is built.
    slack : ndarray, shape (M + 1,), optional
        How far the true function may lie beyond the node values (for values found by sampling): the value
        enclosures are widened by it.
    checks : int, optional
        Check points per cell for ``exact``.
    refine : bool, optional
        Refine the cells where the interpolant's error (seen at the check points) exceeds 1e-11 relative into
        :data:`_REFINE_CELLS` sub-cells of exact nodes (:attr:`refined`), at most :data:`_REFINE_MAX_CELLS` of
        them: point values there interpolate between the sub-cells' nodes, with their own error (checked the
        same way).  Needs ``exact``; for a law without exact point values (a user's callable law).
    exact_points : bool, optional
        Evaluate point values (:meth:`point`) with ``exact`` instead of the interpolant where the interpolant's
        error (seen at the check points) exceeds 1e-11 relative: a measured law's kinks make it ~1e-7, and the
        optimiser's bounds start from point values; smooth laws keep the faster interpolant.  Only a measured
        law asks for it (:func:`kappa_table`), whose exact values the compiled loops evaluate too (its PCHIP,
        :attr:`pchip`); every other law's point values are the interpolant's, with :meth:`value_error`.
    smooth : bool, optional
        ``g`` is C^1 on ``[0, cap]`` with a bounded ``g''`` (a closed-form law, ``_SMOOTH_LAWS``): the table then
        keeps an enclosure of ``g''`` on every cell (:meth:`curvature_bounds`; from the check points' slopes as
        ``log_convex_reach``'s, widened by their spread there, within ``-+`` the cell's ``|g''|`` bound), which
        the second-order forms of the control quantities read.  Not for a measured law (its PCHIP's stiffness
        has kinks at the knots), a VIA's optimum (kinks where it switches) or a user's callable law (unknown).
    """

    def __init__(self, cap: float, values, slopes, exact=None, slack=None, checks: int = _CHECKS,
                 exact_points: bool = False, refine: bool = False, smooth: bool = False):
        self.cap = float(cap)
        g = np.asarray(values, dtype=float)
        dg = np.asarray(slopes, dtype=float)
        M = g.size - 1
        self.cells = M
        self.h = self.cap / M
        self._g, self._dg = g, dg
        self._exact = exact if exact_points else None
        # a measured law's PCHIP (breaks, coefficients, torques at the breaks), which lets the compiled loops
        # evaluate the exact point values too (set by the builder; None: they interpolate, or cannot run)
        self.pchip = None
        jump = np.abs(np.diff(dg))  # slope change over each cell, (M,)
        near = np.maximum(jump, np.maximum(np.r_[jump[1:], 0.0], np.r_[0.0, jump[:-1]]))
        # a function whose slope changes by J over a cell of width h leaves its chord by at most h J / 8 when
        # g'' is constant; 2 near (the largest change of the cell and its neighbours) allows g'' to vary
        wid_g = 2.0 * self.h * near / 8.0
        wid_dg = 2.0 * near / 2.0
        # a bound of |g''| on the smooth pieces of each cell, for slope bounds of intervals below a cell
        m2 = 2.0 * near / self.h
        cell_slack = np.zeros(M)
        if slack is not None:
            slack = np.asarray(slack, dtype=float)
            cell_slack = np.maximum(slack[:-1], slack[1:])
            wid_g = wid_g + cell_slack
        lo_g = np.minimum(g[:-1], g[1:]) - wid_g
        hi_g = np.maximum(g[:-1], g[1:]) + wid_g
        lo_dg = np.minimum(dg[:-1], dg[1:]) - wid_dg
        hi_dg = np.maximum(dg[:-1], dg[1:]) + wid_dg
        herr = np.zeros(M)
        dherr = np.zeros(M)
        # g'' on each cell: the slope's chord, less the slope's change near the cell as a margin
        g2_lo = np.diff(dg) / self.h - 2.0 * near / self.h
        g2_hi = np.diff(dg) / self.h + 2.0 * near / self.h
        if exact is not None:
            frac = (np.arange(1, checks + 1) / (checks + 1.0))
            t = (np.arange(M)[:, None] + frac[None, :]) * self.h
            ge, dge = exact(np.minimum(t, self.cap))
            ge, dge = np.asarray(ge), np.asarray(dge)
            # where a check point falls outside, widen that cell's enclosure to twice the excess
            lo_g = np.minimum(lo_g, np.min(ge, axis=1) - np.maximum(0.0, lo_g - np.min(ge, axis=1)))
            hi_g = np.maximum(hi_g, np.max(ge, axis=1) + np.maximum(0.0, np.max(ge, axis=1) - hi_g))
            lo_dg = np.minimum(lo_dg, np.min(dge, axis=1) - np.maximum(0.0, lo_dg - np.min(dge, axis=1)))
            hi_dg = np.maximum(hi_dg, np.max(dge, axis=1) + np.maximum(0.0, np.max(dge, axis=1) - hi_dg))
            # the Hermite interpolant's error inside each cell, from the same points (twice the largest seen)
            gi, dgi = self.value_and_slope(t)
            # 4 times the largest error seen: a measured law's kinks (PCHIP's s'' jumps at its knots) put the
            # interpolation's largest error between check points
            herr = 4.0 * np.max(np.abs(gi - ge), axis=1)
            dherr = 4.0 * np.max(np.abs(dgi - dge), axis=1)
            # |g''| seen between the check points (and the nodes), doubled
            tt = np.concatenate([np.arange(M)[:, None] * self.h, t, (np.arange(M)[:, None] + 1) * self.h], axis=1)
            dd = np.concatenate([dg[:-1, None], dge, dg[1:, None]], axis=1)
            m2 = np.maximum(m2, 2.0 * np.max(np.abs(np.diff(dd, axis=1)) / np.diff(tt, axis=1), axis=1))
            # g'' between the check points: the least seen, less the spread seen on the cell
            g2 = np.diff(dd, axis=1) / np.diff(tt, axis=1)
            g2_lo = np.min(g2, axis=1) - (np.max(g2, axis=1) - np.min(g2, axis=1))
            g2_hi = np.max(g2, axis=1) + (np.max(g2, axis=1) - np.min(g2, axis=1))
        if self._exact is not None and np.max(herr) <= 1e-11 * np.max(np.abs(g)):
            self._exact = None  # a smooth law: the interpolant is as good as exact (its error is in herr)
        # the Hermite interpolant's own error (value_and_slope's, before a refinement or exact points replace it
        # in value_error): what majorant_point adds to its interpolated values
        interp_herr = herr
        if self._exact is not None:
            herr = np.zeros(M)  # points are evaluated exactly
        #: the refined cells (``refine``): their indices (R,), and the sub-cells' node values and slopes
        #: (R, _REFINE_CELLS + 1), or None
        self.refined = None
        if refine and exact is not None and self._exact is None:
            herr, dherr = self._refine(exact, herr, dherr, np.max(np.abs(g)), checks)
        # plus round-off of the interpolation formula itself (and of the spring inverse, ~1e-13)
        self._herr = herr + cell_slack + 1e-13 * np.maximum(np.abs(g[:-1]), np.abs(g[1:]))
        self._interp_herr = interp_herr + cell_slack + 1e-13 * np.maximum(np.abs(g[:-1]), np.abs(g[1:]))
        self._dherr = dherr + 1e-13 * np.maximum(np.abs(dg[:-1]), np.abs(dg[1:])) + 1e-13 * np.max(np.abs(dg))
        # an enclosure of g'' on each cell, for the second-order forms of the compiled loops: only where g is
        # C^1 with a bounded g'' (a closed-form law: ``smooth``), else (-inf, inf)
        self.smooth = bool(smooth)
        if self.smooth:
            curv_lo, curv_hi = np.maximum(g2_lo, -m2), np.minimum(g2_hi, m2)
        else:
            curv_lo, curv_hi = np.full(M, -np.inf), np.full(M, np.inf)
        self._tables = tuple(_sparse(a, fn) for a, fn in ((lo_g, np.minimum), (hi_g, np.maximum),
                                                            (lo_dg, np.minimum), (hi_dg, np.maximum),
                                                            (self._herr, np.maximum), (m2, np.maximum),
                                                            (self._dherr, np.maximum), (curv_lo, np.minimum),
                                                            (curv_hi, np.maximum)))
        # ln g is convex on a cell where g g'' >= g'^2 everywhere on it (from the enclosures above): on
        # [0, log_convex_reach] as a function of t = |tau| >= 0, and on [-log_convex_cap, log_convex_cap] for the
        # even extension too when g'(0+) >= 0 (else the even extension has a concave kink at 0, and ln g(|tau|)
        # is convex only on intervals of tau of one sign)
        convex = lo_g * g2_lo - np.maximum(lo_dg * lo_dg, hi_dg * hi_dg) > 0
        first_bad = int(np.argmin(convex)) if not np.all(convex) else M
        self.log_convex_reach = first_bad * self.h if lo_g[0] > 0 else 0.0
        self.log_convex_cap = self.log_convex_reach if dg[0] >= 0 else 0.0
        # g is non-decreasing on [rising_from, cap] (every cell's slope enclosure there is >= 0), and
        # _rise_cap bounds g on [0, rising_from] (-inf where it is 0): running_max_upper reads both
        falling = np.flatnonzero(lo_dg < 0.0)
        first = int(falling[-1]) + 1 if falling.size else 0
        self.rising_from = first * self.h
        self._rise_cap = float(np.max(hi_g[:first])) if first else -np.inf
        # the same 9 tables side by side, (levels, M, 9): bounds() gathers all 9 of a cell range in one index
        self._stacked = np.ascontiguousarray(np.stack(self._tables, axis=-1))
        self._log2 = np.zeros(M + 1, dtype=np.intp)
        self._log2[2:] = np.floor(np.log2(np.arange(2, M + 1))).astype(np.intp)

    def _refine(self, exact, herr, dherr, scale, checks):
        """Refine the cells whose interpolation error exceeds 1e-11 of ``scale`` (see ``refine``); returns the
        cells' value and slope errors with the refined cells' replaced by their sub-cells' largest."""
        rough = np.flatnonzero(herr > 1e-11 * scale)
        if rough.size == 0:
            return herr, dherr
        rough = np.sort(rough[np.argsort(-herr[rough], kind="stable")[:_REFINE_MAX_CELLS]])
        R = _REFINE_CELLS
        hs = self.h / R
        # nodes and check points in each cell's own coordinate (the distance from its left edge), as the
        # compiled loops and :meth:`point` evaluate them
        nodes = np.arange(R + 1) * hs
        frac = np.arange(1, checks + 1) / (checks + 1.0)
        local = (np.arange(R)[:, None] + frac[None, :]).ravel() * hs  # (R * checks,)
        edge = rough * self.h
        g, dg = exact(np.minimum(edge[:, None] + nodes[None, :], self.cap))
        g, dg = np.asarray(g, dtype=float), np.asarray(dg, dtype=float)
        self.refined = (rough.astype(np.int64), np.ascontiguousarray(g), np.ascontiguousarray(dg))
        ge, dge = exact(np.minimum(edge[:, None] + local[None, :], self.cap))
        gi, dgi = _refined_points(self.refined, self.h, np.repeat(np.arange(rough.size), local.size),
                                  np.tile(local, rough.size))
        # 4 times the largest error seen, as for the cells (a kink's sub-cell has it between check points)
        e = 4.0 * np.max(np.abs(gi.reshape(rough.size, -1) - ge), axis=1)
        de = 4.0 * np.max(np.abs(dgi.reshape(rough.size, -1) - dge), axis=1)
        herr, dherr = herr.copy(), dherr.copy()
        herr[rough], dherr[rough] = e, de
        return herr, dherr

    # -- values -------------------------------------------------------------------------------------
    def value_and_slope(self, tau):
        """``g(tau)`` and ``dg/dtau`` by cubic Hermite interpolation between the exact nodes.

        Parameters
        ----------
        tau : ndarray, shape (...)
            Signed torques; ``|tau|`` beyond ``cap`` is clipped.

        Returns
        -------
        g, dg : ndarray, shape (...)
            ``dg`` is with respect to the signed ``tau`` (odd).
        """
        return self._hermite(tau, True)

    def value(self, tau):
        """``g(tau)`` alone, as :meth:`value_and_slope` gives it (the same arithmetic, without the slope)."""
        return self._hermite(tau, False)[0]

    def _hermite(self, tau, with_slopes: bool):
        """Cubic Hermite interpolation in the cell of each ``|tau|``, in NumPy.

        .. math:: g = (2 x^3 - 3 x^2 + 1) g_0 + (x^3 - 2 x^2 + x) h g'_0 + (3 x^2 - 2 x^3) g_1 + (x^3 - x^2) h g'_1

        with ``x`` the position of ``|tau|`` in its cell of width ``h``: the operations of the compiled loops'
        ``_kernels._hermite`` in their order, so the same numbers bit for bit (tested against
        :func:`._kernels.hermite_values`), without importing Numba (a table is built on some 65,000 points: about
        3 ms here).

        Parameters
        ----------
        tau : ndarray, shape (...)
        with_slopes : bool

        Returns
        -------
        g : ndarray, shape (...)
        dg : ndarray, shape (...), or None without ``with_slopes``
            With respect to the signed ``tau``.
        """
        tau = np.asarray(tau, dtype=float)
        t = np.minimum(np.abs(tau), self.cap) / self.h
        with np.errstate(invalid="ignore"):
            # the compiled loop's int(floor(t)) for t >= 0, else 0 (NaN too), at most the last cell
            i = np.minimum(np.where(t >= 0.0, np.floor(np.where(t >= 0.0, t, 0.0)), 0.0), self.cells - 1)
        x = t - i
        k = i.astype(np.intp)
        g0, g1 = self._g[k], self._g[k + 1]
        m0, m1 = self._dg[k] * self.h, self._dg[k + 1] * self.h
        x2 = x * x
        x3 = x2 * x
        g = (2 * x3 - 3 * x2 + 1) * g0 + (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) * g1 + (x3 - x2) * m1
        if not with_slopes:
            return g, None
        dg = ((6 * x2 - 6 * x) * g0 + (3 * x2 - 4 * x + 1) * m0 + (-6 * x2 + 6 * x) * g1 + (3 * x2 - 2 * x) * m1)
        # the compiled sign of a zero is that zero (NumPy's of -0.0 is +0.0): the same signed zero slope there
        return g, dg / self.h * np.where(tau == 0.0, tau, np.sign(tau))

    # -- what the compiled kernels read (:class:`~._kernels.PackedTables`), as read-only views --
    @property
    def values(self) -> np.ndarray:
        """``g`` at the cell edges, shape (cells + 1,)."""
        return self._g

    @property
    def slopes(self) -> np.ndarray:
        """``g'`` at the cell edges, shape (cells + 1,)."""
        return self._dg

    @property
    def sparse(self) -> np.ndarray:
        """The range-query table of the enclosures (stacked levels of ``(min, max)`` over blocks of cells)."""
        return self._stacked

    @property
    def levels(self) -> np.ndarray:
        """``floor(log2(n))`` for every query length ``n`` of :attr:`sparse`, shape (cells + 1,)."""
        return self._log2

    @property
    def exact_points(self) -> bool:
        """Whether point values come from the law itself (not the interpolant)."""
        return self._exact is not None

    def point(self, tau):
        """``g(tau)`` and ``dg/dtau`` at points, exactly where the table was built with ``exact_points``,
        else :meth:`value_and_slope`; :meth:`value_error` bounds the error either way."""
        if self._exact is None:
            g, dg = self.value_and_slope(tau)
            if self.refined is None:
                return g, dg
            # the refined cells: between their sub-cells' nodes (the arithmetic of the compiled loops)
            tau = np.asarray(tau, dtype=float)
            t = np.minimum(np.abs(tau), self.cap)
            cell = np.minimum(np.floor(t / self.h), self.cells - 1).astype(np.intp)
            rough = self.refined[0]
            where = np.searchsorted(rough, cell)
            hit = (where < rough.size) & (rough[np.minimum(where, rough.size - 1)] == cell)
            if np.any(hit):
                g, dg = g.copy(), dg.copy()
                gr, dgr = _refined_points(self.refined, self.h, where[hit], t[hit] - cell[hit] * self.h)
                g[hit], dg[hit] = gr, dgr * np.sign(tau[hit])
            return g, dg
        tau = np.asarray(tau, dtype=float)
        g, dg = self._exact(np.minimum(np.abs(tau), self.cap))
        return g, dg * np.sign(tau)

    def value_error(self, tau):
        """A bound of the error of :meth:`point`'s value at ``tau``, shape of ``tau``: of the interpolant
        (:meth:`value_and_slope`, or the refined cells' sub-cells) where the table has no exact points, of their
        round-off where it has them (a measured law's table, whose interpolant can be some 1e-8 off at the law's
        knots: :meth:`majorant_point` adds the interpolant's own bound)."""
        t = np.minimum(np.abs(tau), self.cap)
        return self._query(4, t, t)

    def _abs_interval(self, lo, hi):
        """Signed intervals clipped to ``[-cap, cap]``, whether they cross 0, and the range ``[a, b]`` of ``|tau|``
        over them."""
        lo = np.clip(lo, -self.cap, self.cap)
        hi = np.clip(hi, -self.cap, self.cap)
        cross = (lo <= 0) & (hi >= 0)
        a = np.where(cross, 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        return lo, hi, cross, a, np.maximum(np.abs(lo), np.abs(hi))

    def slope_error(self, tau):
        """A bound of the error of :meth:`point`'s slope at ``tau``, shape of ``tau``."""
        t = np.minimum(np.abs(tau), self.cap)
        return self._query(6, t, t)

    def curvature_bounds(self, lo, hi):
        """An enclosure of ``g''`` over signed torque intervals ``[lo, hi]`` (clipped to ``[-cap, cap]``), for the
        second-order forms of the compiled loops (``_kernels.curvature_bounds``).

        Returns
        -------
        c_lo, c_hi : ndarray, shape (...)
            ``(-inf, inf)`` where the table has none (not :attr:`smooth`).
        smooth : ndarray of bool, shape (...)
            ``g`` is differentiable across the interval: not where it crosses 0 and the even extension has a kink
            there (``g'(0+) != 0``), nor for a table without a curvature enclosure.
        """
        lo, hi, cross, a, b = self._abs_interval(lo, hi)
        c_lo, c_hi = self._query(7, a, b), self._query(8, a, b)
        smooth = np.isfinite(c_lo) & np.isfinite(c_hi) & ~(cross & (self._dg[0] != 0.0))
        return c_lo, c_hi, smooth

    # -- enclosures ---------------------------------------------------------------------------------
    def _query(self, which: int, a, b):
        """Min (tables 0, 2, 7) or max (the others) of a cell table over the cells covering ``[a, b]``,
        ``0 <= a <= b``."""
        ia = np.minimum((a / self.h).astype(np.intp), self.cells - 1)
        ib = np.minimum((b / self.h).astype(np.intp), self.cells - 1)
        level = self._log2[ib - ia + 1]
        table = self._tables[which]
        x, y = table[level, ia], table[level, ib - (1 << level) + 1]
        return np.minimum(x, y) if which in (0, 2, 7) else np.maximum(x, y)

    def _query_all(self, a, b):
        """All 9 cell tables over the cells covering ``[a, b]`` at once, shape ``a.shape + (9,)``: the same
        values as :meth:`_query` of each (min for 0, 2 and 7, max for the others)."""
        ia = np.minimum((a / self.h).astype(np.intp), self.cells - 1)
        ib = np.minimum((b / self.h).astype(np.intp), self.cells - 1)
        level = self._log2[ib - ia + 1]
        x, y = self._stacked[level, ia], self._stacked[level, ib - (1 << level) + 1]
        out = np.maximum(x, y)
        out[..., 0] = np.minimum(x[..., 0], y[..., 0])
        out[..., 2] = np.minimum(x[..., 2], y[..., 2])
        out[..., 7] = np.minimum(x[..., 7], y[..., 7])
        return out

    def lowest(self, a, b):
        """A lower bound of ``g`` over ``[a, b]`` (``0 <= a <= b <= cap``): the least of the cells' lower
        enclosures over the cells covering it, shape of ``a``."""
        return self._query(0, np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def running_max_upper(self, t):
        r"""An upper bound of ``g^+(t) = max_{0 <= s <= t} g(s)``, the least non-decreasing majorant of ``g`` on
        ``[0, cap]``, at ``t`` (``0 <= t <= cap``), shape of ``t``.

        ``g`` is non-decreasing on ``[rising_from, cap]`` (its cells' slope enclosures are ``>= 0`` there), so for
        ``t >= rising_from`` ``g^+(t) = max(max_{[0, rising_from]} g, g(t))``: the larger of the cells' upper
        enclosures on ``[0, rising_from]`` and the upper enclosure of ``g(t)``, which is as tight as a point value
        where ``g(t)`` is the larger (a stiffening law everywhere; a measured law's stiffness past its dip at 0).
        Below ``rising_from``: the cells' upper enclosures over ``[0, t]``.
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.cap)
        hi_t = self.bounds(t, t)[1]
        below = self._query(1, np.zeros_like(t), t)
        return np.where(t >= self.rising_from, np.maximum(self._rise_cap, hi_t), below)

    def majorant_point(self, t):
        """:meth:`running_max_upper` at ``t`` (``0 <= t <= cap``) together with the interpolated ``g`` and ``g'``
        there (:meth:`value_and_slope`: a measured law's exact :meth:`point` inverts the law, some 3 times the
        cost), from one evaluation: past ``rising_from`` the upper bound is ``max(_rise_cap, g(t) + e)``, ``e`` the
        interpolant's own error bound on the cell (measured as :meth:`value_error`'s, which is the exact points'
        round-off where the table has them), below it the cells' upper enclosures over ``[0, t]``.

        Returns
        -------
        upper, g, dg : ndarray, shape of ``t``
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.cap)
        g, dg = self.value_and_slope(t)
        # the interpolant's error on the cell of t (on a node, the larger of its two cells': the node is exact,
        # and either cell's bound holds there)
        i = np.minimum(np.floor(t / self.h), self.cells - 1).astype(np.intp)
        err = np.maximum(self._interp_herr[i], self._interp_herr[np.maximum(i - 1, 0)])
        upper = np.array(np.maximum(self._rise_cap, g + err), dtype=float)
        below = t < self.rising_from  # in the dip: the cells' range query, only there
        if np.any(below):
            upper[below] = self._query(1, np.zeros_like(t[below]), t[below])
        return upper, g, dg

    def follows_majorant(self, g, t):
        """Where ``g^+ = g`` at ``t`` for the values ``g = g(t)``: past ``rising_from`` and at least the dip's cap."""
        return (t >= self.rising_from) & (g >= self._rise_cap)

    def majorant_bounds(self, lo, hi):
        """Enclosures of ``g^+(|tau|)`` and of its slope in the signed torque over signed intervals ``[lo, hi]``.

        Values from ``g``'s lower enclosure (``g <= g^+``) to ``g^+`` at the interval's largest ``|tau|`` (``g^+``
        is non-decreasing); slopes in ``t = |tau|`` within ``[0, max(0, g'_max)]`` (``g^+`` is flat or follows a
        rising ``g``), signed as ``tau``'s; where ``g`` rises past the dip's cap over the whole interval ``g^+`` is
        ``g`` there, and ``g``'s own enclosures (:meth:`bounds`) hold, whose slopes shrink with the interval.

        Returns
        -------
        glo, ghi, dlo, dhi : ndarray, shape (...)
        """
        lo, hi, cross, a, b = self._abs_interval(lo, hi)
        k_lo, k_hi_g, s_lo, s_hi = self.bounds(lo, hi)
        own = ~cross & (a >= self.rising_from) & (k_lo >= self._rise_cap)
        k_hi = np.array(k_hi_g, dtype=float, copy=True)
        rest = ~own
        if np.any(rest):
            k_hi[rest] = self.majorant_point(b[rest])[0]
        # g's slope enclosure in t = |tau| over [a, b]: the signed one mirrored back where tau <= 0
        s_abs = np.where(hi <= 0.0, -s_lo, s_hi)
        s_abs = np.where(cross, np.maximum(s_hi, -s_lo), s_abs)
        top = np.maximum(s_abs, 0.0)
        dk_lo = np.where(own, s_lo, np.where(lo >= 0.0, 0.0, -top))
        dk_hi = np.where(own, s_hi, np.where(hi <= 0.0, 0.0, top))
        return np.maximum(k_lo, 0.0), k_hi, dk_lo, dk_hi

    def slope_spread(self, lo, hi):
        """Width of an enclosure of ``dg/dtau`` over signed intervals ``[lo, hi]`` (cells' ranges only)."""
        lo, hi, cross, a, b = self._abs_interval(lo, hi)
        s_lo, s_hi = self._query(2, a, b), self._query(3, a, b)
        # across 0 the signed slope spans [-max, max] of both sides
        return np.where(cross, 2.0 * np.maximum(np.abs(s_lo), np.abs(s_hi)), s_hi - s_lo)

    @staticmethod
    def _slope_range(a, b, ga_slope, gb_slope, q):
        """Enclosure of ``g'`` over ``[a, b]`` (``0 <= a <= b``): cells' ranges, tightened below a cell's width by
        the interpolated slopes at the ends and the pieces' curvature bound; ``q`` is :meth:`_query_all`."""
        spread = q[..., 5] * (b - a) + q[..., 6]
        lo = np.maximum(q[..., 2], np.minimum(ga_slope, gb_slope) - spread)
        hi = np.minimum(q[..., 3], np.maximum(ga_slope, gb_slope) + spread)
        return lo, hi

    def bounds(self, lo, hi, clipped=None):
        """Enclosures of ``g`` and of ``dg/dtau`` over signed torque intervals ``[lo, hi]``.

        Values: the tighter of the cells' ranges over ``|tau|`` and the chord bound from the interpolated
        values at the interval's ends, ``[min(g_a, g_b) - delta, max(g_a, g_b) + delta]`` with
        ``delta = (b - a) (g'_max - g'_min) / 4`` (a function whose slope stays within ``[g'_min, g'_max]``
        leaves its chord by at most that) plus the interpolation error; the second keeps shrinking below a
        cell's width.  Slopes: likewise from the ends' slopes and a bound of ``|g''|`` on each cell.

        Parameters
        ----------
        lo, hi : ndarray, shape (...)
            ``lo <= hi``; clipped to ``[-cap, cap]``.
        clipped : ndarray of bool, shape (...), optional
            Where the unclipped interval reached beyond ``cap``: the clipped function is flat there, so 0 is
            added to the slope enclosure.

        Returns
        -------
        glo, ghi, dlo, dhi : ndarray, shape (...)
        """
        lo, hi, cross, a, b = self._abs_interval(lo, hi)
        ga, sa = self.point(a)
        gb, sb = self.point(b)
        # the slope in t = |tau| at t = 0 is g'(0+), the first node's, not the signed slope's 0 (they differ
        # where g has a kink at 0: a measured law whose stiffness falls or rises after 0)
        sa = np.where(a == 0.0, self._dg[0], sa)
        sb = np.where(b == 0.0, self._dg[0], sb)
        q = self._query_all(a, b)
        s_lo, s_hi = self._slope_range(a, b, sa, sb, q)  # slopes with respect to t = |tau| over [a, b]
        delta = 0.25 * (b - a) * (s_hi - s_lo) + q[..., 4]
        glo = np.maximum(q[..., 0], np.minimum(ga, gb) - delta)
        ghi = np.minimum(q[..., 1], np.maximum(ga, gb) + delta)
        # d g / d tau = sign(tau) g'(|tau|): the enclosure over [a, b] maps to the positive or negative side
        pos = lo >= 0
        neg = hi <= 0
        # an interval across 0 covers [0, -lo] on the left and [0, hi] on the right: the union of both signs
        # of g' over [0, b] is within [-max|g'|, max|g'|]; use the enclosure over [0, b] for both
        dlo = np.where(pos, s_lo, np.where(neg, -s_hi, np.minimum(-s_hi, s_lo)))
        dhi = np.where(pos, s_hi, np.where(neg, -s_lo, np.maximum(s_hi, -s_lo)))
        if clipped is not None:
            dlo = np.where(clipped, np.minimum(dlo, 0.0), dlo)
            dhi = np.where(clipped, np.maximum(dhi, 0.0), dhi)
        return glo, ghi, dlo, dhi


def _refined_points(refined, h, which, local):
    """``g`` and ``dg/dt`` between the sub-cells' nodes of the refined cells ``which`` (n,) at the distances
    ``local`` (n,) from their left edges (compiled: :func:`._kernels.refined_values`)."""
    from ._kernels import refined_values  # here: only a refined table (a user's callable law with a kink) asks
    g = np.empty(local.size)
    dg = np.empty(local.size)
    refined_values(refined[1].ravel(), refined[2].ravel(), refined[1].shape[1] - 1,
                   np.ascontiguousarray(which, dtype=np.int64), np.ascontiguousarray(local, dtype=float), h, g, dg)
    return g, dg


def _sparse(values, fn):
    """Sparse table for range-min (``fn = np.minimum``) or range-max queries, shape (levels, M)."""
    M = values.size
    levels = [values]
    step = 1
    while 2 * step <= M:
        prev = levels[-1]
        nxt = prev.copy()
        nxt[:M - step] = fn(prev[:M - step], prev[step:])
        levels.append(nxt)
        step *= 2
    return np.stack(levels)


# --------------------------------------------------------------------------------------------------
# builders
# --------------------------------------------------------------------------------------------------
def _kappa_exact(spring):
    """``t -> (kappa(t), kappa'(t))`` with exact spring inverses, for ``0 <= t <= s(gamma_max)``."""

    def exact(t):
        gamma = spring.inverse(np.asarray(t, dtype=float), clip=True)
        k = spring.stiffness(gamma)
        return k, spring.curvature(gamma) / k

    if not (isinstance(spring, MeasuredSpring) and spring.odd_extended):
        return exact

    def one_sided(t):
        # at t = 0 the right derivative g'(0+) = s''(0+) / s'(0): an odd-extended law's s'' jumps at 0 unless
        # its interpolant leaves 0 with zero curvature, and its curvature(0) is 0, the mean of the two sides (a
        # stiffness that falls after 0 is a concave kink of the even g, which the table's slope at its first
        # node, its convexity test and the enclosures of slopes at 0 must see; the compiled PCHIP gives the same)
        k, dk = exact(t)
        at_zero = np.asarray(t) == 0.0
        if np.any(at_zero):
            k0 = spring.stiffness(0.0)
            dk = np.where(at_zero, float(spring.curvature(np.nextafter(0.0, 1.0))) / k0, dk)
        return k, dk

    return one_sided


def _sea_table(spring, cells):
    cap = spring.torque_max
    exact = _kappa_exact(spring)
    t = np.linspace(0.0, cap, cells + 1)
    g, dg = exact(t)
    # exact point values only for a measured law, which the compiled loops evaluate exactly too (its PCHIP);
    # any other law, a user's callable one included, takes the interpolant's points with their certified error
    # (value_error: 4 times the largest seen at the check points), so that the one compiled box arithmetic
    # covers it; the reported extremes are evaluated on the spring itself afterwards (extreme_at)
    measured = isinstance(spring, MeasuredSpring)
    table = EvenFunctionTable(cap, g, dg, exact, exact_points=measured, refine=not measured,
                              smooth=isinstance(spring, _SMOOTH_LAWS))
    if table.exact_points and measured:
        # the same exact values in compiled code (_kernels.pchip_kappa): the PCHIP's pieces on gamma >= 0
        # (breaks, coefficients highest power first, torques at the breaks)
        p = spring._pchip[0]
        table.pchip = (np.asarray(p.x, dtype=float), np.asarray(p.c, dtype=float),
                       np.asarray(spring.torque(np.asarray(p.x, dtype=float)), dtype=float))
    return table


def via_optimum(kappa_table, tau, sense: str, *, certify: bool = True, samples: int | None = None):
    """The largest or smallest stiffness of a VIA holding net torque ``tau``, and the first spring's torque.

    The first spring's torque ``t_1`` ranges over ``[|tau| - T, T]`` (both springs within ``gamma_max``);
    the sum ``kappa(t_1) + kappa(t_1 - |tau|)`` is sampled at :data:`VIA_SAMPLES` points and the best sample
    refined by golden sections.  (No closed form holds in general: for the paper's law ``kappa`` is concave
    near ``T``, so near ``|tau| = 2T`` the largest sum is inside the interval, not at an end.)

    Parameters
    ----------
    kappa_table : EvenFunctionTable
        ``kappa`` of the VIA's spring law.
    tau : ndarray, shape (n,)
        Net joint torques, ``|tau| <= 2 T``.
    sense : {"max", "min"}
    samples : int, optional
        Samples of ``t_1`` before the golden sections (default :data:`VIA_SAMPLES`).
    certify : bool, optional
        Also return ``seg_bound`` (default).  It costs about twice the search itself, and only the table
        builder uses it: a VIA's state at a found preload needs ``t1`` alone.

    Returns
    -------
    g : ndarray, shape (n,)
        The stiffness (achievable: it is the sum at ``t_1``).
    t1 : ndarray, shape (n,)
        The first spring's torque for ``tau >= 0``; for ``tau < 0`` the mirror ``-t1`` holds ``-tau``.
    seg_bound : ndarray, shape (n,) or None
        A bound that no ``t_1`` passes: the least (``min``) or largest (``max``) chord bound over the sample
        intervals; None without ``certify``.
    """
    from ._kernels import pack_tables, via_certificate, via_search  # here: see the note on the imports
    T = kappa_table.cap
    t = np.minimum(np.abs(np.asarray(tau, dtype=float)), 2.0 * T)
    sign = 1.0 if sense == "min" else -1.0
    S = VIA_SAMPLES if samples is None else int(samples)
    s = np.linspace(0.0, 1.0, S)
    shape = t.shape
    t = np.ascontiguousarray(t).ravel()
    # the samples' sums are kept for the certificate only; 40 golden sections shrink the bracket by 1e-8
    h = np.empty((t.size, S) if certify else (0, S))
    t1 = np.empty_like(h)
    g = np.empty(t.size)
    x = np.empty(t.size)
    via_search(kappa_table.values, kappa_table.slopes, kappa_table.h, kappa_table.cells, 2.0 * T, t, s, sign, 40, h, t1,
               g, x)
    bound = None
    if certify:  # compiled, for interpolated point values and a measured law's exact ones (its packed PCHIP) alike
        bound = np.empty(t.size)
        via_certificate(pack_tables([kappa_table]).arrays, t, t1, h, g, sign, VIA_CERTIFICATE_ROUNDS, bound)
        bound = bound.reshape(shape)
    return g.reshape(shape), x.reshape(shape), bound


def _via_slope(kappa_table, t, t1):
    """``d g / d t`` of a VIA's optimal stiffness ``g(t) = kappa(t_1) + kappa(t_1 - t)`` at its optimum ``t_1``.

    By the envelope theorem the optimum moves with ``t`` as the objective does at fixed ``t_1``, except where
    ``t_1`` sits on the bound ``t_1 = t - T`` that moves with ``t`` (the second spring at ``-T``): there
    ``g = kappa(t - T) + kappa(-T)`` and the slope is ``kappa'(t_1)``.  Elsewhere (inside, where
    ``kappa'(t_1) = -kappa'(t_1 - t)``, or on the fixed bound ``t_1 = T``) it is ``-kappa'(t_1 - t)``.
    (The second alone is wrong on the moving bound: for the paper's law it gave the maximum a slope of
    ``+kappa'(T)`` where the true one is about ``-kappa'(T)``.)

    Parameters
    ----------
    kappa_table : EvenFunctionTable
    t, t1 : ndarray, shape (n,)
        Net torques ``0 <= t <= 2 T`` and their optimal first-spring torques.

    Returns
    -------
    ndarray, shape (n,)
    """
    T = kappa_table.cap
    # 1e-9 T: the optimum found by sampling lands exactly on a bound (its sample) or some 1e-8 T inside it,
    # where both formulas agree to that order
    on_moving_bound = np.abs(t1 - (t - T)) <= 1e-9 * T
    return np.where(on_moving_bound, kappa_table.value_and_slope(t1)[1],
                    -kappa_table.value_and_slope(t1 - t)[1])


def via_tables(spring, cells, kappa_table):
    """The ``g_max`` and ``g_min`` tables of a VIA with law ``spring`` (see :func:`via_optimum`).

    Node values are achievable optima; the enclosures are widened by the slack between a node's value and
    the chord bound over all sample intervals, and checked at points inside every cell against
    :func:`via_optimum` itself (the optimum can switch between an end and the inside of the interval, a
    kink the interpolation does not follow).
    """
    T = spring.torque_max
    cap = 2.0 * T
    t = np.linspace(0.0, cap, min(cells, _VIA_CELLS) + 1)
    out = []
    for sense in ("max", "min"):
        g, t1, seg = via_optimum(kappa_table, t, sense)
        slack = np.abs(seg - g)
        slope = _via_slope(kappa_table, t, t1)

        def exact(tt, sense=sense):
            tt = np.asarray(tt, dtype=float)
            gg, x, _ = via_optimum(kappa_table, tt.ravel(), sense, certify=False)
            dd = _via_slope(kappa_table, tt.ravel(), x)
            return gg.reshape(tt.shape), dd.reshape(tt.shape)

        out.append(EvenFunctionTable(cap, g, slope, exact, slack=slack, checks=_VIA_CHECKS))
    return out[0], out[1]


def joint_tables(mech, cells: int = TABLE_CELLS):
    """The stiffness tables of every actuated coordinate of a mechanism, for the maximum and the minimum.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    cells : int, optional
        Cells per table (default :data:`TABLE_CELLS`).

    Returns
    -------
    for_max, for_min : list of EvenFunctionTable, length p
        One table per actuated coordinate (shared between coordinates with the same joint type and law);
        an SEA has the same table in both lists.
    caps : ndarray, shape (p,)
        Torque capacity of every coordinate.
    """
    built = _LAW_TABLES.setdefault(cells, {})
    for_max, for_min = [], []
    for c in mech.actuated:
        spring = c.joint.spring
        kappa = kappa_table(spring, cells)
        if isinstance(c.joint, VIA):
            via_key = ("via", spring)
            if via_key not in built:
                built[via_key] = via_tables(spring, cells, kappa)
            gmax, gmin = built[via_key]
            for_max.append(gmax)
            for_min.append(gmin)
        else:
            for_max.append(kappa)
            for_min.append(kappa)
    return for_max, for_min, np.array([c.joint.torque_capacity() for c in mech.actuated])


def kappa_table(spring, cells: int = TABLE_CELLS) -> EvenFunctionTable:
    """The table of an SEA's stiffness ``kappa(tau) = s'(s^-1(tau))`` for a spring law, built once per law.

    Parameters
    ----------
    spring : SpringLaw
    cells : int, optional

    Returns
    -------
    EvenFunctionTable
    """
    built = _LAW_TABLES.setdefault(cells, {})
    key = ("sea", spring)
    if key not in built:
        built[key] = _sea_table(spring, cells)
    return built[key]


#: Tables by spring law (laws are frozen dataclasses, equal by value): built once per process and law.
_LAW_TABLES: dict = {}

"""Fast tables of spring laws: a uniform cubic Hermite interpolant and ``kappa(tau) = s'(s^-1(tau))``."""

from __future__ import annotations

import numpy as np

__all__ = ["UniformHermite", "TorqueStiffnessTable", "ENCLOSURE_CHECKS", "ENCLOSURE_MARGIN"]

#: Check points per cell at which :meth:`TorqueStiffnessTable.errors` measures the table against the law
#: itself (``s^-1`` by Newton), evenly inside every cell.
ENCLOSURE_CHECKS = 16
#: The factor on the largest error seen at the check points that :meth:`TorqueStiffnessTable.enclosure`
#: allows for.
ENCLOSURE_MARGIN = 4.0


class UniformHermite:
    """A cubic Hermite interpolant with values and slopes on uniform nodes starting at 0.

    Evaluated at ``a >= 0``; arguments beyond the last node are clamped to it.  On each cell the interpolant
    is the cubic with the given end values and slopes, so it is C1 with error ``O(h^4)`` for a smooth function.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Uniform nodes with ``x[0] = 0`` (only ``x[1] - x[0]`` and ``n`` are used), ``n >= 2``.
    y : ndarray, shape (n,)
        Values at the nodes.
    m : ndarray, shape (n,)
        Slopes ``dy / dx`` at the nodes.

    Notes
    -----
    Negative arguments are not checked and give wrong values (they index the last cell): callers pass
    magnitudes.
    """

    def __init__(self, x, y, m):
        h = x[1] - x[0]
        y0, y1, m0, m1 = y[:-1], y[1:], h * m[:-1], h * m[1:]
        # coefficients of y(t) = c0 + c1 t + c2 t^2 + c3 t^3 on each interval, t in [0, 1], and the slope's
        # 2 c2, 3 c3: separate contiguous arrays for np.take
        c2 = 3.0 * (y1 - y0) - 2.0 * m0 - m1
        c3 = 2.0 * (y0 - y1) + m0 + m1
        self._coef = (y0, m0, c2, c3, 2.0 * c2, 3.0 * c3)
        self._inv_h = 1.0 / h
        self._last = x.size - 2

    def _locate(self, a):
        """Cell index and position in the cell, in [0, 1]; float arithmetic avoids slow int/float casts."""
        a = np.asarray(a, dtype=float)
        # worked on in place: a 0-d input would make NumPy return scalars, which cannot be written in place,
        # so the work is done on a 1-d view and the input's shape restored at the end
        t = a.reshape(-1) * self._inv_h
        np.minimum(t, self._last + 1.0, out=t)
        cell = np.floor(t)
        np.minimum(cell, float(self._last), out=cell)
        t -= cell
        return cell.astype(np.intp).reshape(a.shape), t.reshape(a.shape)

    def __call__(self, a):
        """Values of the interpolant at ``a >= 0``, an array of any shape (the result has its shape)."""
        i, t = self._locate(a)
        c0, c1, c2, c3 = self._coef[:4]
        return np.take(c0, i) + t * (np.take(c1, i) + t * (np.take(c2, i) + t * np.take(c3, i)))

    def value(self, a):
        """The value of :meth:`value_and_slope` alone (the same operations in the same order, in place), for
        callers that need no slope.

        Parameters
        ----------
        a : ndarray, shape (...)
            Arguments, ``a >= 0``.

        Returns
        -------
        ndarray, shape (...)
        """
        return self._value_at(*self._locate(a))

    def _value_at(self, i, t):
        """The value at cells ``i`` and positions ``t`` (from :meth:`_locate`), Horner's scheme in place."""
        c0, c1, c2, c3 = self._coef[:4]
        y = np.take(c3, i)
        y *= t
        y += np.take(c2, i)
        y *= t
        y += np.take(c1, i)
        y *= t
        y += np.take(c0, i)
        return y

    def value_and_slope(self, a):
        """Value and derivative at ``a``, Horner's scheme in place.

        Parameters
        ----------
        a : ndarray, shape (...)
            Arguments, ``a >= 0``.

        Returns
        -------
        y, dy : ndarray, shape (...)
            Values and derivatives ``dy / da``.
        """
        return self._value_and_slope_at(*self._locate(a))

    def _value_and_slope_at(self, i, t):
        """:meth:`value_and_slope` at cells ``i`` and positions ``t`` (from :meth:`_locate`)."""
        c0, c1, c2, c3, c2x2, c3x3 = self._coef
        y = np.take(c3, i)
        y *= t
        y += np.take(c2, i)
        y *= t
        c1i = np.take(c1, i)
        y += c1i
        y *= t
        y += np.take(c0, i)
        dy = np.take(c3x3, i)
        dy *= t
        dy += np.take(c2x2, i)
        dy *= t
        dy += c1i
        dy *= self._inv_h
        return y, dy

    def curvature_bounds(self) -> np.ndarray:
        """The largest ``|y''|`` of the interpolant on each cell, shape (n - 1,).

        On a cell ``y''`` is linear in the position, so its largest magnitude is at an end of the cell:
        ``|2 c_2|`` or ``|2 c_2 + 6 c_3|`` (over ``h^2``).  The slope is continuous across nodes (C1), so on any
        interval it moves by at most the largest of these over the cells the interval meets, times its length.

        Returns
        -------
        ndarray, shape (n - 1,)
        """
        c2, c3 = self._coef[2], self._coef[3]
        return np.maximum(np.abs(2.0 * c2), np.abs(2.0 * c2 + 6.0 * c3)) * self._inv_h ** 2

    def cell_range(self, a, b):
        """The first and last cell that ``[a, b]`` meets (``0 <= a <= b``; arguments beyond the last node are
        in the last cell), as :meth:`__call__` locates them."""
        return self._locate(a)[0], self._locate(b)[0]


def _range_max_levels(values) -> np.ndarray:
    """The sparse table of running maxima of ``values``: row ``k`` holds ``max(values[i:i + 2**k])`` at ``i``.

    Any range ``[i, j]`` is then the union of two blocks of length ``2**k`` (``k = floor(log2(j - i + 1))``)
    starting at ``i`` and ending at ``j``, so its maximum is the larger of two entries
    (:func:`_range_max`): the same value as a reduction over the range, since a maximum does not round.

    Parameters
    ----------
    values : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (K, n)
        ``K = floor(log2 n) + 1`` rows; entries whose block would run past the end are not used (they hold
        the maximum of what is left).
    """
    n = values.size
    levels = [np.asarray(values, dtype=float)]
    width = 1
    while 2 * width <= n:
        prev = levels[-1]
        row = prev.copy()
        np.maximum(prev[:n - width], prev[width:], out=row[:n - width])
        levels.append(row)
        width *= 2
    return np.stack(levels)


def _range_max(levels, first, last):
    """``max(values[first:last + 1])`` of every pair, from :func:`_range_max_levels` (``first <= last``).

    Parameters
    ----------
    levels : ndarray, shape (K, n)
    first, last : ndarray of int, shape (...)

    Returns
    -------
    ndarray, shape (...)
    """
    # floor(log2(length)) exactly: frexp writes length = m 2^e with m in [0.5, 1)
    k = np.frexp((last - first + 1).astype(float))[1] - 1
    flat = levels.reshape(-1)
    row = k * levels.shape[1]
    return np.maximum(np.take(flat, row + first), np.take(flat, row + last + 1 - np.left_shift(1, k)))


class TorqueStiffnessTable:
    """Piecewise cubic Hermite table of ``kappa(tau) = s'(s^-1(tau))`` on ``[0, torque_max]``.

    Node values are exact (``s^-1`` by Newton) and node slopes are ``d kappa / d tau = s''(gamma) / s'(gamma)``,
    so the interpolant is C1 with error ``O(h^4)``; with the default 4097 nodes it is below 1e-10 relative for
    the paper's law (checked in the tests).  The law is odd, so ``kappa`` is even and ``d kappa / d tau`` odd.

    Parameters
    ----------
    spring : SpringLaw
        The law to tabulate.
    nodes : int, optional
        Uniform torque nodes on ``[0, torque_max]``, both ends included (default 4097: 4096 cells, the error
        bound above).

    Attributes
    ----------
    torque_max : float
        ``spring.torque_max``; torques are clamped to it.

    See Also
    --------
    SpringLaw.stiffness_at_torque : The exact (slower) ``kappa``.
    """

    def __init__(self, spring, nodes: int = 4097):
        self.torque_max = spring.torque_max
        tau = np.linspace(0.0, self.torque_max, nodes)
        gamma = spring.inverse(tau, clip=True)
        k = spring.stiffness(gamma)
        self._table = UniformHermite(tau, k, spring.curvature(gamma) / k)
        self._spring = spring
        self._nodes = nodes
        self._errors = None  # (value error, slope error, cell curvature bounds): measured on first use

    def __call__(self, tau):
        """``kappa(tau)`` and ``d kappa / d tau``.

        Parameters
        ----------
        tau : ndarray, shape (...)
            Joint torques; ``|tau|`` is clamped to ``torque_max``.

        Returns
        -------
        k, dk : ndarray, shape (...)
            ``kappa(tau)`` and ``d kappa / d tau``.
        """
        k, dk = self._table.value_and_slope(np.abs(tau))
        dk *= np.sign(tau)  # kappa is even, so its slope is odd (and 0 at tau = 0)
        return k, dk

    def value(self, tau):
        """``kappa(tau)`` alone: the first result of :meth:`__call__`, bit for bit, without the slope.

        Parameters
        ----------
        tau : ndarray, shape (...)
            Joint torques; ``|tau|`` is clamped to ``torque_max``.

        Returns
        -------
        ndarray, shape (...)
        """
        return self._table.value(np.abs(tau))

    def errors(self) -> tuple:
        """Bounds of the table's error, measured against the law once (then kept).

        Returns
        -------
        value_error : float
            A bound of ``|table - kappa|`` on ``[0, torque_max]``.
        slope_error : float
            A bound of ``|table' - kappa'|`` (slopes with respect to ``|tau|``).

        Notes
        -----
        Each is :data:`ENCLOSURE_MARGIN` times the largest error seen at :data:`ENCLOSURE_CHECKS` points inside
        every cell (the law's ``kappa = s'(s^-1(tau))`` and ``kappa' = s''/s'`` with ``s^-1`` by Newton), plus
        round-off (1e-13 of the largest value or slope).  For a smooth law the errors of a cubic Hermite cell
        are the law's fourth derivative over 24 times a fixed kernel of the position in the cell (largest at
        the middle for the value, at ``1/2 +- 1/(2 sqrt 3)`` for the slope), and with 4096 cells the fourth
        derivative barely changes over one, so the points see the largest error to within a few per cent; the
        margin covers that and a measured law's kinks (whose errors spread over their cell).  For the paper's
        law they are some 3e-12 and 9e-11 (of ``kappa`` about 25 and ``kappa'`` at most 0.8).
        """
        if self._errors is None:
            spring = self._spring
            cells = self._nodes - 1
            h = self.torque_max / cells
            frac = np.arange(1, ENCLOSURE_CHECKS + 1) / (ENCLOSURE_CHECKS + 1.0)
            t = np.minimum(((np.arange(cells)[:, None] + frac[None, :]) * h).ravel(), self.torque_max)
            gamma = spring.inverse(t, clip=True)
            k = spring.stiffness(gamma)
            dk = spring.curvature(gamma) / k
            kt, dkt = self._table.value_and_slope(t)
            value_error = ENCLOSURE_MARGIN * float(np.max(np.abs(kt - k))) + 1e-13 * float(np.max(np.abs(k)))
            slope_error = ENCLOSURE_MARGIN * float(np.max(np.abs(dkt - dk))) + 1e-13 * float(np.max(np.abs(dk)))
            # each cell's largest |table''| as a sparse table of range maxima (enclosure: the largest over the
            # cells an interval meets, in two look-ups however many cells it spans)
            self._errors = (value_error, slope_error, _range_max_levels(self._table.curvature_bounds()))
        return self._errors[:2]

    def enclosure(self, lo, hi):
        r"""Bounds of ``kappa`` and of ``d kappa / d tau`` over signed torque intervals ``[lo, hi]``.

        For ``t = |tau|`` over ``[a, b]`` (``a = 0`` where the interval holds 0) the table's slope ``p'`` is
        continuous and moves by at most ``L`` per unit torque, ``L`` the largest ``|p''|`` of the cells that
        ``[a, b]`` meets (:meth:`UniformHermite.curvature_bounds`), so on ``[a, b]``

        .. math:: p'(t) \in \tfrac12 (p'(a) + p'(b)) \pm \tfrac12 L (b - a)

        (the cones ``p'(a) +- L (t - a)`` and ``p'(b) -+ L (b - t)`` meet there), and the law's slope is
        within the table's slope error of ``p'`` (:meth:`errors`).  A function whose slope stays in
        ``[s_lo, s_hi]`` leaves the chord between its ends by at most ``(b - a)(s_hi - s_lo) / 4``, which bounds
        the values, widened by the value error; a stiffening law (``kappa`` non-decreasing in ``t``,
        :attr:`SpringLaw.is_stiffening`) also has them within ``[kappa(a), kappa(b)]`` and its slope at least 0.

        Parameters
        ----------
        lo, hi : ndarray, shape (...)
            ``lo <= hi``; clipped to ``[-torque_max, torque_max]`` (the table is flat beyond).

        Returns
        -------
        k_lo, k_hi, dk_lo, dk_hi : ndarray, shape (...)
            ``k_lo <= kappa <= k_hi`` and ``dk_lo <= d kappa / d tau <= dk_hi`` (the slope with respect to the
            signed torque, odd in ``tau``) everywhere on ``[lo, hi]``.
        """
        value_error, slope_error = self.errors()
        curvature = self._errors[2]
        cap = self.torque_max
        # np.clip's values by two ufuncs, without its dispatch (a few microseconds a call, in a loop of them)
        lo = np.minimum(np.maximum(np.asarray(lo, dtype=float), -cap), cap)
        hi = np.minimum(np.maximum(np.asarray(hi, dtype=float), -cap), cap)
        cross = (lo <= 0) & (hi >= 0)
        abs_lo, abs_hi = np.abs(lo), np.abs(hi)
        a = np.where(cross, 0.0, np.minimum(abs_lo, abs_hi))
        b = np.maximum(abs_lo, abs_hi)
        # both ends at once (one array: half the NumPy calls, the same values), each located once for the
        # values, the slopes and the curvature bound
        i, t = self._table._locate(np.stack((a, b)))
        (ka, kb), (sa, sb) = self._table._value_and_slope_at(i, t)
        L = _range_max(curvature, i[0], i[1])  # the largest |p''| over the cells ia..ib of every interval
        mid, half = 0.5 * (sa + sb), 0.5 * L * (b - a) + slope_error
        s_lo, s_hi = mid - half, mid + half  # slopes with respect to t = |tau| over [a, b]
        chord = 0.25 * (b - a) * (s_hi - s_lo) + value_error
        k_lo = np.minimum(ka, kb) - chord
        k_hi = np.maximum(ka, kb) + chord
        if self._spring.is_stiffening:
            k_lo = np.maximum(k_lo, ka - value_error)
            k_hi = np.minimum(k_hi, kb + value_error)
            s_lo = np.maximum(s_lo, 0.0)
        # d kappa / d tau = sign(tau) kappa'(|tau|): [a, b] maps to the positive side, its mirror to the
        # negative one, and an interval across 0 holds both
        pos, neg = lo >= 0, hi <= 0
        dk_lo = np.where(pos, s_lo, np.where(neg, -s_hi, np.minimum(-s_hi, s_lo)))
        dk_hi = np.where(pos, s_hi, np.where(neg, -s_lo, np.maximum(s_hi, -s_lo)))
        return k_lo, k_hi, dk_lo, dk_hi

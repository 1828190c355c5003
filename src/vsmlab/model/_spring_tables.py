"""Fast tables of spring laws: a uniform cubic Hermite interpolant and ``kappa(tau) = s'(s^-1(tau))``."""

from __future__ import annotations

import numpy as np

__all__ = ["UniformHermite", "TorqueStiffnessTable"]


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
        i, t = self._locate(a)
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

"""Spring laws from noisy measurements: a shape-constrained least-squares spline fit (odd, strictly increasing,
optionally stiffening).

The stiffness of the fitted law is a quadratic B-spline on uniform breaks of ``[0, gamma_max]``,
``s'(gamma) = sum_j c_j B_j(gamma)``, and its torque the integral from 0 (a C2 cubic spline with ``s(0) = 0``),
odd-extended.  The coefficients solve a bounded linear least-squares problem on the measurements folded onto
``gamma >= 0`` (:func:`_bounded_lsq`, an active-set solver in NumPy: it has the solution of
:func:`scipy.optimize.lsq_linear`'s BVLS to round-off, without importing SciPy, some 0.5 s of a command's
start-up; the B-splines are evaluated in NumPy too, :func:`_bspline_basis`):

* ``monotone``: every ``c_j >= c_min`` (a B-spline is at least its smallest coefficient), so ``s' >= c_min > 0``;
* ``stiffening``: also ``c_0 <= c_1 <= ...`` (a B-spline with non-decreasing coefficients is non-decreasing),
  written ``c = L d`` with ``d_0 >= c_min``, ``d_i >= 0``: still only bounds.

``c_min`` is 1e-3 of the mean stiffness ``max torque / gamma_max``: strictly increasing by a margin that keeps the
law's inverse well conditioned.  The number of spline pieces is chosen by the Bayesian information criterion
(BIC) among 1 to ``max(1, min(14, m // 2 - 2))`` pieces, unless given.  The law is delivered as a
:class:`~vsmlab.model.MeasuredSpring` of the spline's values and slopes at 201 or more samples (a refinement of
its breaks), which its cubic Hermite interpolant reproduces exactly: the same law reads back from its CSV file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SpringLawError
from ._measured_spring import MeasuredSpring

__all__ = ["SpringFit", "fit_spring", "FIT_KINDS", "check_fit_kind"]

#: The shape constraints a fit can have, as written in mechanism files (``fit = "monotone"``) and by the CLI.
FIT_KINDS = ("monotone", "stiffening")


def check_fit_kind(value) -> str:
    """``value`` if it names a fit of :data:`FIT_KINDS` (``"monotone"``, ``"stiffening"``).

    Parameters
    ----------
    value : str

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    SpringLawError
        For any other value, saying what the two fits are.
    """
    if value not in FIT_KINDS:
        raise SpringLawError(f"fit = {value!r}: allowed are 'monotone' (odd, strictly increasing) and "
                             "'stiffening' (also a stiffness non-decreasing in |deflection|)")
    return value


#: Smallest stiffness of a fit relative to the mean stiffness ``max torque / gamma_max``.
_MIN_STIFFNESS = 1e-3
#: Most spline pieces the automatic choice tries.
_MAX_PIECES = 14
#: At least this many samples of the fitted law (rounded up to a multiple of the number of pieces, plus 1).
_LAW_SAMPLES = 201
_DEGREE = 2


@dataclass(frozen=True)
class SpringFit:
    """A spring law fitted to measurements, with its residuals.

    Attributes
    ----------
    law : MeasuredSpring
        The fitted law (values and slopes of the spline at ``samples`` deflections, ``fit`` set).
    gamma, torque : ndarray, shape (m,)
        The measurements as given (any order, either sign).
    residuals : ndarray, shape (m,)
        ``torque - law.torque(gamma)`` (NaN for a sample beyond ``gamma_max``, which the fit leaves out).
    rms, max_residual : float
        Root mean square and largest magnitude of the residuals.
    pieces : int
        Number of spline pieces on ``[0, gamma_max]``.
    kind : str
        ``"monotone"`` or ``"stiffening"``.
    """

    law: MeasuredSpring
    gamma: np.ndarray
    torque: np.ndarray
    residuals: np.ndarray
    rms: float
    max_residual: float
    pieces: int
    kind: str

    def summary(self) -> str:
        """One line: the kind of fit, pieces, samples, RMS and max residual, whether it is stiffening.

        Returns
        -------
        str
        """
        stiff = "stiffening" if self.law.is_stiffening else "stiffness not monotone in |deflection|"
        return (f"{self.kind} fit of {self.gamma.size} samples: {self.pieces} spline pieces on "
                f"[0, {self.law.gamma_max:.6g}], residual RMS {self.rms:.4g}, max {self.max_residual:.4g} "
                f"(torque units); {stiff}")


def _basis(pieces: int, gmax: float):
    """Knots of the quadratic B-spline stiffness with ``pieces`` uniform pieces, and its number of coefficients."""
    breaks = np.linspace(0.0, gmax, pieces + 1)
    knots = np.concatenate([[0.0] * _DEGREE, breaks, [gmax] * _DEGREE])
    return knots, pieces + _DEGREE


def _bspline_basis(knots, k: int, x):
    """Matrix of shape (m, n): the ``n = len(knots) - k - 1`` B-splines of degree ``k`` at ``x`` (m,).

    De Boor's triangular recurrence on the knot interval ``knots[mu] <= x < knots[mu + 1]`` of each point (the
    last one closed on the right, as :class:`scipy.interpolate.BSpline` evaluates), for ``x`` in
    ``[knots[k], knots[n]]``.
    """
    x = np.asarray(x, dtype=float)
    n = knots.size - k - 1
    mu = np.clip(np.searchsorted(knots, x, side="right") - 1, k, n - 1)
    B = np.zeros((x.size, k + 1))
    B[:, 0] = 1.0
    for j in range(1, k + 1):
        saved = np.zeros(x.size)
        for r in range(j):
            right = knots[mu + r + 1] - x
            left = x - knots[mu + 1 - j + r]
            temp = B[:, r] / (right + left)
            B[:, r] = saved + right * temp
            saved = left * temp
        B[:, j] = saved
    out = np.zeros((x.size, n))
    rows = np.arange(x.size)
    for r in range(k + 1):
        out[rows, mu - k + r] = B[:, r]
    return out


def _antiderivative(knots, k: int):
    """Knots of the antiderivative of a degree-``k`` spline on ``knots`` and the matrix ``C`` of shape
    (n + 1, n) that maps its coefficients ``c`` to the antiderivative's (``scipy.interpolate.splantider``:
    ``[0, cumsum(c dt) / (k + 1)]``, ``dt`` the knot spans of the basis functions), which is 0 at ``knots[0]``."""
    n = knots.size - k - 1
    dt = knots[k + 1:] - knots[:-k - 1]
    C = np.tril(np.ones((n + 1, n)), -1) * (dt / (k + 1))[None, :]
    return np.concatenate([[knots[0]], knots, [knots[-1]]]), C


def _torque_design(knots, n: int, gamma):
    """Matrix of shape (m, n): the integral from 0 of every B-spline basis function, at ``gamma``."""
    t3, C = _antiderivative(knots, _DEGREE)
    return _bspline_basis(t3, _DEGREE + 1, gamma) @ C - _bspline_basis(t3, _DEGREE + 1, [0.0]) @ C


def _nnls(A, b):
    """``argmin ||A x - b||`` over ``x >= 0`` (Lawson and Hanson's active-set method), shape (n,).

    Each step frees the bound variable whose gradient most wants to grow, solves the least squares on the free
    set and, where that leaves a free variable negative, steps back to the bound it crosses first.  The
    problems here are small (at most 16 variables, a few dozen samples); the loops are capped far above the
    few steps they take.

    Raises
    ------
    SpringLawError
        If the caps are reached (never seen: it would be a degenerate problem, not a slow one).
    """
    m, n = A.shape
    x = np.zeros(n)
    free = np.zeros(n, dtype=bool)
    w = A.T @ (b - A @ x)
    tol = 10.0 * np.finfo(float).eps * np.linalg.norm(A, 1) * max(m, n) * max(1.0, float(np.max(np.abs(b))))
    for _ in range(10 * n + 10):
        if free.all() or not np.any(w[~free] > tol):
            return x
        free[np.argmax(np.where(free, -np.inf, w))] = True
        for _ in range(10 * n + 10):
            z = np.zeros(n)
            z[free] = np.linalg.lstsq(A[:, free], b, rcond=None)[0]
            if np.all(z[free] > 0.0):
                break
            cross = free & (z <= 0.0)
            alpha = float(np.min(x[cross] / (x[cross] - z[cross])))
            x = x + alpha * (z - x)
            free &= x > 0.0
            x[~free] = 0.0
        else:
            break
        x = z
        w = A.T @ (b - A @ x)
    raise SpringLawError("fit_spring: the bounded least squares did not converge (a degenerate set of samples)")


def _bounded_lsq(A, b, lower):
    """``argmin ||A x - b||`` over ``x >= lower``, shape (n,): :func:`_nnls` of ``x - lower``."""
    return lower + _nnls(A, b - A @ lower)


def _solve(g, t, pieces, gmax, stiffening, cmin):
    """Coefficients, knots and residual sum of squares of one constrained fit."""
    knots, n = _basis(pieces, gmax)
    X = _torque_design(knots, n, g)
    if stiffening:
        L = np.tril(np.ones((n, n)))
        lower = np.concatenate([[cmin], np.zeros(n - 1)])
        d = _bounded_lsq(X @ L, t, lower)
        c = L @ d
    else:
        c = _bounded_lsq(X, t, np.full(n, cmin))
        c = np.maximum(c, cmin)
    r = t - X @ c
    return c, knots, float(r @ r)


def fit_spring(gamma, torque, *, stiffening: bool = False, pieces: int | None = None,
               gamma_max: float | None = None, source: str = "") -> SpringFit:
    """Fit an odd, strictly increasing (optionally stiffening) spring law to measured torques.

    Parameters
    ----------
    gamma, torque : array-like, shape (m,)
        Measured deflections (rad) and torques, in any order, one-sided (``gamma >= 0``) or on both sides
        (folded onto ``gamma >= 0`` as ``(|gamma|, sign(gamma) torque)``: the law is odd); repeated
        deflections are fine.  Not necessarily monotone: that is what the fit is for.
    stiffening : bool, optional
        Also make the stiffness non-decreasing in ``|gamma|`` (then the minimum Cartesian stiffness is at zero
        preload and the exact optimiser applies, SPEC section 6).
    pieces : int, optional
        Number of uniform spline pieces on ``[0, gamma_max]``, 1 to ``m``; default chosen by BIC.
    gamma_max : float, optional
        Largest deflection of the law, in ``(0, max |gamma|]``; default ``max |gamma|`` (no extrapolation).
    source : str, optional
        Where the measurements came from (a CSV path), kept in the law for messages and files.

    Returns
    -------
    SpringFit
        The law and its residuals.

    Raises
    ------
    SpringLawError
        If the arrays are not 1-D of one length with finite numbers, there are fewer than 3 samples with
        ``gamma != 0``, the folded torques are not positive on the whole (the law would not rise), ``pieces``
        or ``gamma_max`` is out of range.

    See Also
    --------
    MeasuredSpring : The law a fit delivers.
    vsmlab.io.load_spring_csv : Reads measurements (``fit=...``) or a law from CSV.

    Examples
    --------
    >>> import numpy as np
    >>> from vsmlab.model import fit_spring
    >>> g = np.linspace(0.1, 1.0, 30)
    >>> noise = 0.2 * np.sin(37 * g)                    # a non-monotone measurement of 5 g + g^3
    >>> fit = fit_spring(g, 5 * g + g ** 3 + noise, stiffening=True)
    >>> bool(np.all(np.diff(5 * g + g ** 3 + noise) > 0)), fit.law.is_stiffening, round(fit.rms, 3)
    (False, True, 0.139)
    """
    try:
        g = np.asarray(gamma, dtype=float)
        t = np.asarray(torque, dtype=float)
    except (TypeError, ValueError):
        raise SpringLawError("fit_spring: gamma and torque must be sequences of numbers") from None
    where = f" ({source})" if source else ""
    if g.ndim != 1 or t.shape != g.shape:
        raise SpringLawError(f"fit_spring{where}: gamma and torque must be 1-D of one length, got shapes "
                             f"{g.shape} and {t.shape}")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(t))):
        raise SpringLawError(f"fit_spring{where}: every deflection and torque must be a finite number")
    fg, ft = np.abs(g), np.sign(g) * t
    nonzero = int(np.count_nonzero(fg > 0.0))
    if nonzero < 3:
        raise SpringLawError(f"fit_spring{where}: needs at least 3 samples with a deflection other than 0, "
                             f"got {nonzero}")
    g_end = float(np.max(fg))
    gmax = g_end if gamma_max is None else gamma_max
    if isinstance(gmax, bool) or not isinstance(gmax, (int, float)) or not (0.0 < gmax <= g_end * (1 + 1e-12)):
        raise SpringLawError(f"fit_spring{where}: gamma_max={gmax!r} must be a number in (0, {g_end:.6g}], the "
                             "largest measured |deflection|: a fit is not extrapolated")
    gmax = float(min(gmax, g_end))
    keep = fg <= gmax
    fg, ft = fg[keep], ft[keep]
    scale = float(np.max(ft)) if ft.size else 0.0
    if not scale > 0.0 or float(np.sum(ft * fg)) <= 0.0:
        raise SpringLawError(f"fit_spring{where}: the torques do not rise with the deflection (largest torque "
                             f"{scale:.6g} on the folded samples); a spring law's torque has the sign of its "
                             "deflection")
    cmin = _MIN_STIFFNESS * scale / gmax
    kind = "stiffening" if stiffening else "monotone"
    m = fg.size
    if pieces is None:
        top = max(1, min(_MAX_PIECES, m // 2 - 2))
        best = None
        for n_p in range(1, top + 1):
            c, knots, rss = _solve(fg, ft, n_p, gmax, stiffening, cmin)
            bic = m * math.log(max(rss, 1e-300 * scale * scale) / m) + (n_p + _DEGREE) * math.log(m)
            if best is None or bic < best[0] - 1e-9:
                best = (bic, n_p, c, knots)
        _, pieces, c, knots = best
    else:
        if isinstance(pieces, bool) or not isinstance(pieces, (int, np.integer)) or not 1 <= pieces <= m:
            raise SpringLawError(f"fit_spring{where}: pieces={pieces!r} must be a whole number from 1 to the "
                                 f"number of samples ({m})")
        pieces = int(pieces)
        c, knots, _ = _solve(fg, ft, pieces, gmax, stiffening, cmin)
    law = _law_of(c, knots, pieces, gmax, kind, source)
    res = t - np.asarray(law.torque(np.clip(g, -gmax, gmax)), dtype=float)
    res = np.where(np.abs(g) <= gmax, res, np.nan)
    finite = res[np.isfinite(res)]
    return SpringFit(law=law, gamma=g, torque=t, residuals=res, rms=float(np.sqrt(np.mean(finite ** 2))),
                     max_residual=float(np.max(np.abs(finite))), pieces=pieces, kind=check_fit_kind(kind))


def _law_of(c, knots, pieces, gmax, kind, source) -> MeasuredSpring:
    """The spline with stiffness coefficients ``c`` as a :class:`MeasuredSpring` of values and slopes."""
    t3, C = _antiderivative(knots, _DEGREE)
    per = -(-(_LAW_SAMPLES - 1) // pieces)  # samples per piece, so that every break is a sample
    x = np.linspace(0.0, gmax, pieces * per + 1)
    x[::per] = np.linspace(0.0, gmax, pieces + 1)  # the breaks exactly as the spline has them
    a = C @ c  # the torque's coefficients (the stiffness's antiderivative, 0 at 0)
    tq = _bspline_basis(t3, _DEGREE + 1, x) @ a - _bspline_basis(t3, _DEGREE + 1, [0.0]) @ a
    tq[0] = 0.0
    return MeasuredSpring(x, tq, gmax, source=source, stiffness_data=_bspline_basis(knots, _DEGREE, x) @ c, fit=kind)

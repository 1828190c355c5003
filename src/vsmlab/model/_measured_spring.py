"""Measured spring laws: samples of deflection and torque, interpolated monotonically (PCHIP), or samples with
their slopes, interpolated by cubic Hermite pieces (the exact form of a fitted law, :func:`fit_spring`).

The interpolants are built and evaluated here in NumPy (:class:`_Cubic`), with SciPy's formulas and in SciPy's
order of operations (``PchipInterpolator``, ``CubicHermiteSpline``, ``PPoly``): the same numbers bit for bit
(tests/model/test_spring_numpy_pchip.py compares them), without importing ``scipy.interpolate``, which costs a
command with a measured law some 0.3 to 0.6 s of start-up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SpringLawError
from ._spring_law import SpringLaw

__all__ = ["MeasuredSpring"]


class _Cubic:
    """A piecewise polynomial ``sum_k c[k, i] (x - x_i)^(K-1-k)`` on the breaks ``x`` (as ``scipy.interpolate.PPoly``).

    Evaluation, derivatives and the antiderivative follow SciPy's ``PPoly`` (1.17) operation for operation: the
    piece ``i`` with ``x_i <= v < x_{i+1}`` (the last piece closed on the right, the end pieces extrapolated),
    and its terms summed from the constant one up with powers built by repeated products
    (``_ppoly.evaluate_poly1``), so that the values are SciPy's bit for bit.

    Parameters
    ----------
    x : ndarray, shape (n + 1,)
        Strictly increasing breaks.
    c : ndarray, shape (K, n)
        Coefficients, highest power first.
    """

    def __init__(self, x, c):
        self.x = x
        self.c = c

    def __call__(self, v):
        """Values at ``v`` (any shape), NaN where ``v`` is NaN.

        Parameters
        ----------
        v : array-like, shape (...)

        Returns
        -------
        ndarray, shape (...)
        """
        v = np.asarray(v, dtype=float)
        flat = v.ravel()
        n = self.c.shape[1]
        i = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, n - 1)
        s = flat - self.x[i]
        K = self.c.shape[0]
        res = 0.0 + self.c[K - 1, i]
        z = s
        for kp in range(1, K):
            res = res + self.c[K - 1 - kp, i] * z
            if kp < K - 1:
                z = z * s
        return res.reshape(v.shape)

    def derivative(self, nu: int = 1) -> "_Cubic":
        """The ``nu``-th derivative (``PPoly.derivative``: the coefficients times rising factorials)."""
        c2 = self.c[:-nu].copy()
        K2 = c2.shape[0]
        # scipy.special.poch(k, nu) = k (k + 1) ... (k + nu - 1) for k = K2, ..., 1, exact in floating point
        factor = np.array([float(math.prod(range(k, k + nu))) for k in range(K2, 0, -1)])
        c2 *= factor[:, None]
        return _Cubic(self.x, c2)

    def antiderivative(self) -> "_Cubic":
        """The antiderivative that is 0 at ``x_0`` and continuous (``PPoly.antiderivative`` with
        ``_ppoly.fix_continuity``: each piece's constant is the previous piece's value at its right end)."""
        K, n = self.c.shape
        c = np.zeros((K + 1, n))
        c[:-1] = self.c
        c[:-1] /= np.arange(K, 0, -1, dtype=float)[:, None]
        for ip in range(1, n):
            c[K, ip] = _Cubic(self.x[ip - 1:ip + 1], c[:, ip - 1:ip])(self.x[ip])
        return _Cubic(self.x, c)


def _hermite(x, y, dydx) -> _Cubic:
    """The cubic Hermite interpolant of values ``y`` and slopes ``dydx`` at ``x`` (``CubicHermiteSpline``)."""
    dx = np.diff(x)
    slope = np.diff(y) / dx
    t = (dydx[:-1] + dydx[1:] - 2 * slope) / dx
    return _Cubic(x, np.stack((t / dx, (slope - dydx[:-1]) / dx - t, dydx[:-1], y[:-1])))


def _pchip_edge(h0, h1, m0, m1):
    """PCHIP's one-sided three-point end slope, shape-preserving (``PchipInterpolator._edge_case``)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if (np.sign(m0) != np.sign(m1)) and (np.abs(d) > 3.0 * np.abs(m0)):
        return 3.0 * m0
    return d


def _pchip(x, y) -> _Cubic:
    """The monotone PCHIP interpolant of ``y`` at ``x`` (``PchipInterpolator``: Fritsch-Butland slopes, the
    weighted harmonic mean of the neighbouring chords, 0 where they differ in sign or one is 0)."""
    hk = np.diff(x)
    mk = np.diff(y) / hk
    if y.size == 2:  # two points: the chord
        return _hermite(x, y, np.array([mk[0], mk[0]]))
    smk = np.sign(mk)
    condition = (smk[1:] != smk[:-1]) | (mk[1:] == 0) | (mk[:-1] == 0)
    w1 = 2 * hk[1:] + hk[:-1]
    w2 = hk[1:] + 2 * hk[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        whmean = (w1 / mk[:-1] + w2 / mk[1:]) / (w1 + w2)
    dk = np.zeros_like(y)
    dk[1:-1][~condition] = 1.0 / whmean[~condition]
    dk[0] = _pchip_edge(hk[0], hk[1], mk[0], mk[1])
    dk[-1] = _pchip_edge(hk[-1], hk[-2], mk[-1], mk[-2])
    return _hermite(x, y, dk)


@dataclass(frozen=True)
class MeasuredSpring(SpringLaw):
    """A law measured at sample deflections, interpolated monotonically with SciPy's PCHIP.

    ``torque`` is the PCHIP of the samples (SciPy's :class:`~scipy.interpolate.PchipInterpolator`, computed in
    NumPy: :class:`_Cubic`), ``stiffness`` and
    ``curvature`` are its first and second derivatives (C1, piecewise quadratic and piecewise linear).  PCHIP
    keeps strictly increasing samples strictly increasing and never overshoots them.  If every sample has
    ``gamma >= 0`` the law is odd-extended, ``s(-gamma) = -s(gamma)``: the interpolant is built on
    ``[0, gamma_max]`` (``(0, 0)`` is added if ``gamma = 0`` is not sampled) and mirrored, which keeps
    ``s'`` even and C1 at 0 (and keeps a stiffening law stiffening, which PCHIP through mirrored samples
    would not quite do at 0).  Two-sided samples with mirrored deflections and opposite torques are treated
    as their ``gamma >= 0`` half; other two-sided samples are interpolated as given and must then be odd
    themselves (checked by :meth:`SpringLaw.validate`).  The law is validated like every other law.

    With ``stiffness_data`` (the slopes at the samples, one-sided samples from ``gamma = 0``) the law is the
    cubic Hermite interpolant of values and slopes (SciPy's :class:`~scipy.interpolate.CubicHermiteSpline`) instead of
    the PCHIP: the exact form of a piecewise cubic law sampled at (a refinement of) its breaks, which is how
    :func:`~vsmlab.model.fit_spring` delivers a fit and how its CSV file reads back unchanged.

    Parameters
    ----------
    gamma_data : sequence of float, shape (m,)
        Sample deflections (rad), strictly increasing, ``m >= 2``.
    torque_data : sequence of float, shape (m,)
        Torques at the samples, strictly increasing (0 at ``gamma = 0``).
    gamma_max : float, optional
        Largest admissible ``|gamma|``; default and upper bound the largest sampled ``|gamma|`` (for
        two-sided samples the smaller of the two ends): a measured law is never extrapolated.
    source : str, optional
        Where the samples came from (e.g. a CSV path), for messages and files; not compared.
    stiffness_data : sequence of float, shape (m,), optional
        Slopes ``s'`` at the samples, all positive; then ``gamma_data`` must start at 0 and be non-negative.
    fit : str, optional
        ``"monotone"`` or ``"stiffening"`` if the samples are a shape-constrained fit of the measurements in
        ``source`` (:func:`~vsmlab.model.fit_spring`; a mechanism file then records the fit, not the
        samples); ``""`` otherwise.  Not compared.

    Raises
    ------
    SpringLawError
        If the samples are not 1-D of one length, fewer than 2, not finite, not strictly increasing in
        deflection or torque, one-sided with ``s(0) != 0`` or a non-positive first torque, two-sided without
        spanning 0, if ``gamma_max`` is outside ``(0, largest sampled |gamma|]``, or if the interpolant is not
        a valid law (e.g. two-sided samples that are not odd).  A torque that is not strictly increasing
        says that noisy measurements need a fit (:func:`~vsmlab.model.fit_spring`, ``vsmlab spring fit``).

    See Also
    --------
    vsmlab.io.load_spring_csv : A measured law from a CSV file.
    scipy.interpolate.PchipInterpolator : The interpolant (the same numbers).

    Examples
    --------
    >>> import numpy as np
    >>> from vsmlab import MeasuredSpring
    >>> g = np.linspace(0.0, 1.0, 11)
    >>> s = MeasuredSpring(g, 5 * g + g ** 3, source="bench")
    >>> s.odd_extended, s.gamma_max, s.describe()
    (True, 1.0, 'measured(bench, 11 samples, gamma_max=1)')
    >>> print(np.round(s.torque([-0.5, 0.5]), 4))
    [-2.625  2.625]
    """

    gamma_data: tuple = ()
    torque_data: tuple = ()
    gamma_max: float = None
    source: str = field(default="", compare=False)
    stiffness_data: tuple = ()
    fit: str = field(default="", compare=False)
    kind = "measured"

    def __post_init__(self):
        """Check and normalise the samples, build the PCHIP, then validate the law (see the class)."""
        try:
            g = np.asarray(self.gamma_data, dtype=float)
            t = np.asarray(self.torque_data, dtype=float)
        except (TypeError, ValueError):
            raise SpringLawError("MeasuredSpring: gamma_data and torque_data must be sequences of numbers") from None
        where = f" (from {self.source})" if self.source else ""
        if g.ndim != 1 or t.shape != g.shape:
            raise SpringLawError(
                f"MeasuredSpring{where}: gamma_data and torque_data must be 1-D of one length, got shapes "
                f"{g.shape} and {t.shape}")
        if g.size < 2 or not (np.all(np.isfinite(g)) and np.all(np.isfinite(t))):
            raise SpringLawError(f"MeasuredSpring{where}: needs at least 2 finite samples, got {g.size}")
        if np.any(np.diff(g) <= 0):
            i = int(np.argmax(np.diff(g) <= 0)) + 1
            raise SpringLawError(
                f"MeasuredSpring{where}: deflections must be strictly increasing; sample {i + 1} "
                f"(gamma={g[i]:.6g}) does not exceed sample {i} (gamma={g[i - 1]:.6g})")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0)) + 1
            raise SpringLawError(
                f"MeasuredSpring{where}: the torque is not monotone: sample {i + 1} (gamma={g[i]:.6g}, "
                f"torque={t[i]:.6g}) does not exceed sample {i} (torque={t[i - 1]:.6g}); a spring law must "
                "be strictly increasing (for noisy measurements fit a monotone law first: vsmlab.fit_spring, "
                "'vsmlab spring fit DATA.csv', or fit = \"monotone\" in a mechanism file)")
        object.__setattr__(self, "gamma_data", tuple(float(v) for v in g))
        object.__setattr__(self, "torque_data", tuple(float(v) for v in t))
        if self.fit not in ("", "monotone", "stiffening"):
            raise SpringLawError(f"MeasuredSpring{where}: fit={self.fit!r} must be 'monotone', 'stiffening' or ''")
        slopes = None
        if self.stiffness_data is not None and len(self.stiffness_data):
            try:
                slopes = np.asarray(self.stiffness_data, dtype=float)
            except (TypeError, ValueError):
                raise SpringLawError(f"MeasuredSpring{where}: stiffness_data must be a sequence of numbers") from None
            if slopes.shape != g.shape or not np.all(np.isfinite(slopes)) or np.any(slopes <= 0.0):
                raise SpringLawError(
                    f"MeasuredSpring{where}: stiffness_data must hold one positive finite slope per sample "
                    f"({g.size}), got shape {slopes.shape}")
            if g[0] != 0.0 or t[0] != 0.0:
                raise SpringLawError(
                    f"MeasuredSpring{where}: samples with slopes must start at gamma = 0 with torque 0 (the law "
                    f"is odd-extended), got ({g[0]:.6g}, {t[0]:.6g})")
            object.__setattr__(self, "stiffness_data", tuple(float(v) for v in slopes))
        else:
            object.__setattr__(self, "stiffness_data", ())
        if slopes is None and g[0] < 0.0 and g.size % 2 == 1 and np.allclose(
                -g[::-1], g, rtol=0, atol=1e-12 * float(np.max(np.abs(g)))) and np.allclose(
                -t[::-1], t, rtol=0, atol=1e-12 * float(np.max(np.abs(t)))):
            # odd samples on both sides (to round-off): interpolate the gamma >= 0 half and odd-extend it
            g, t = g[g.size // 2:].copy(), t[t.size // 2:].copy()
            g[0], t[0] = 0.0, 0.0
        one_sided = bool(g[0] >= 0.0)
        if one_sided:
            if g[0] == 0.0 and t[0] != 0.0:
                raise SpringLawError(
                    f"MeasuredSpring{where}: the torque at gamma=0 is {t[0]:.6g}; an odd law has s(0) = 0")
            if g[0] > 0.0:
                g, t = np.concatenate([[0.0], g]), np.concatenate([[0.0], t])
                if t[1] <= 0.0:
                    raise SpringLawError(
                        f"MeasuredSpring{where}: the first torque {t[1]:.6g} must be positive: the law is "
                        "odd-extended through s(0) = 0 and must be strictly increasing")
            if g.size < 2:
                raise SpringLawError(f"MeasuredSpring{where}: needs a sample with gamma > 0")
            g_end = float(g[-1])
        else:
            g_end = float(min(-g[0], g[-1]))
            if g_end <= 0.0:
                raise SpringLawError(
                    f"MeasuredSpring{where}: two-sided samples must span gamma = 0, got [{g[0]:.6g}, {g[-1]:.6g}]")
        gmax = g_end if self.gamma_max is None else self.gamma_max
        if isinstance(gmax, bool) or not isinstance(gmax, (int, float)) or not (0.0 < gmax <= g_end * (1 + 1e-12)):
            raise SpringLawError(
                f"MeasuredSpring{where}: gamma_max={gmax!r} must be a number in (0, {g_end:.6g}], the largest "
                "sampled |gamma|: a measured law is not extrapolated")
        object.__setattr__(self, "gamma_max", float(min(gmax, g_end)))
        g = np.ascontiguousarray(g, dtype=float)
        t = np.ascontiguousarray(t, dtype=float)
        p = _pchip(g, t) if slopes is None else _hermite(g, t, slopes)
        object.__setattr__(self, "_one_sided", one_sided)
        # the antiderivative (energy only) on first use: a loop over the pieces
        object.__setattr__(self, "_pchip", (p, p.derivative(1), p.derivative(2), None))
        super().__post_init__()

    @classmethod
    def from_spec(cls, spec: dict) -> "MeasuredSpring":
        """Build a measured law from a spec dict, as :func:`spring_from_spec` passes for ``kind = "measured"``.

        Parameters
        ----------
        spec : dict
            ``{"gamma": [...], "torque": [...], "gamma_max": g, "source": s, "stiffness": [...], "fit": f}``;
            all but ``gamma`` and ``torque`` optional, ``kind`` must already be removed.  With ``fit``
            (``"monotone"`` or ``"stiffening"``) the samples are measurements, fitted by :func:`fit_spring`.

        Returns
        -------
        MeasuredSpring

        Raises
        ------
        SpringLawError
            For a missing ``gamma`` or ``torque``, an unknown key, or samples that do not make a valid law.
        """
        spec = dict(spec)
        allowed = {"gamma", "torque", "gamma_max", "source", "stiffness", "fit"}
        unknown = set(spec) - allowed
        if unknown or "gamma" not in spec or "torque" not in spec:
            raise SpringLawError(
                "a measured spring needs keys gamma and torque (sample lists) and may have gamma_max, source, "
                f"stiffness (slopes) and fit ('monotone' or 'stiffening'); got {', '.join(sorted(spec)) or 'none'}")
        if spec.get("fit"):
            if "stiffness" in spec:
                raise SpringLawError("a measured spring takes fit (to fit measurements) or stiffness (slopes "
                                     "of exact samples), not both")
            from ._spring_fit import check_fit_kind, fit_spring
            return fit_spring(spec["gamma"], spec["torque"], stiffening=check_fit_kind(spec["fit"]) == "stiffening",
                              gamma_max=spec.get("gamma_max"), source=spec.get("source", "")).law
        return cls(spec["gamma"], spec["torque"], spec.get("gamma_max"), spec.get("source", ""),
                   spec.get("stiffness", ()))

    def _eval(self, which: int, gamma, odd: bool):
        """PCHIP piece ``which`` (0 value, 1 slope) at ``gamma``, mirrored (odd or even) if one-sided."""
        gamma = np.asarray(gamma, dtype=float)
        f = self._pchip[which]
        if not self._one_sided:
            return np.asarray(f(gamma), dtype=float)
        v = np.asarray(f(np.abs(gamma)), dtype=float)
        return np.sign(gamma) * v if odd else v

    def torque(self, gamma):
        """Torque: the PCHIP of the samples (odd-extended if one-sided); see :meth:`SpringLaw.torque` for the arrays."""
        return self._eval(0, gamma, odd=True)

    def stiffness(self, gamma):
        """Stiffness: the PCHIP's first derivative (even, C0 piecewise quadratic).

        See :meth:`SpringLaw.stiffness` for the arrays.
        """
        return self._eval(1, gamma, odd=False)

    def curvature(self, gamma):
        """Curvature: the PCHIP's second derivative (odd, piecewise linear, may jump at samples).

        See :meth:`SpringLaw.curvature` for the arrays.
        """
        gamma = np.asarray(gamma, dtype=float)
        if not self._one_sided:
            return np.asarray(self._pchip[2](gamma), dtype=float)
        return np.sign(gamma) * np.asarray(self._pchip[2](np.abs(gamma)), dtype=float)

    def energy(self, gamma):
        """Exact energy from the PCHIP's antiderivative, ``U(0) = 0`` (even for odd-extended laws).

        See :meth:`SpringLaw.energy` for the arrays.
        """
        gamma = np.asarray(gamma, dtype=float)
        P = self._pchip[3]
        if P is None:
            P = self._pchip[0].antiderivative()
            object.__setattr__(self, "_pchip", self._pchip[:3] + (P,))
        x = np.abs(gamma) if self._one_sided else gamma
        return np.asarray(P(x) - P(0.0), dtype=float)

    @property
    def odd_extended(self) -> bool:
        """Whether the law is the odd extension of the PCHIP through the samples with ``gamma >= 0``."""
        return self._one_sided

    def params(self) -> dict:
        """Kind, source, number of samples and ``gamma_max`` (for descriptions, not a spec to rebuild from).

        Returns
        -------
        dict
        """
        out = {"kind": self.kind, "source": self.source, "samples": len(self.gamma_data),
               "gamma_max": self.gamma_max}
        if self.fit:
            out["fit"] = self.fit
        return out

    def describe(self) -> str:
        """One-line description, ``measured(SOURCE, M samples, gamma_max=G)``.

        Returns
        -------
        str
        """
        src = f"{self.source}, " if self.source else ""
        how = f"{self.fit} fit, " if self.fit else ""
        return f"measured({src}{how}{len(self.gamma_data)} samples, gamma_max={self.gamma_max:g})"

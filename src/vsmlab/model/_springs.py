"""Nonlinear spring laws: torque, stiffness, energy and exact inverse, all vectorised.

A spring law maps a deflection ``gamma`` to a torque ``s(gamma)``.  vsmlab needs laws that are *odd*
(``s(-gamma) = -s(gamma)``), *strictly increasing* with positive stiffness ``s'(gamma) > 0`` and finite on
``[-gamma_max, gamma_max]``.  Every law is checked when it is built (:meth:`SpringLaw.validate`), so an
invalid law fails at once with a message that names the property it violates.

The inverse ``s^-1(tau)`` is computed by interpolation in a table of the law (2049 nodes on
``[0, gamma_max]``) followed by safeguarded Newton steps; it is exact to about 1e-13 relative and has no
Python loop over elements.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from ..errors import SpringLawError

__all__ = [
    "SpringLaw",
    "SineCubicSpring",
    "LinearSpring",
    "CubicSpring",
    "ExponentialSpring",
    "CallableSpring",
    "MeasuredSpring",
    "paper_spring",
    "spring_from_spec",
    "SPRING_KINDS",
]

#: Number of deflection samples used to validate a law and to seed its inverse.
_TABLE_SIZE = 2049
#: Relative tolerance of the oddness check ``|s(-g) + s(g)| <= tol * max|s|``.
_ODD_RTOL = 1e-9
#: Relative tolerance of the check that ``stiffness`` is the derivative of ``torque``.
_DERIVATIVE_RTOL = 1e-4
#: Nodes of the Hermite table of ``s^-1`` on uniform torques that seeds Newton's method.
_INVERSE_NODES = 4097
#: Relative slack of the stiffening check (``s'`` non-decreasing in ``|gamma|``).
_STIFFENING_RTOL = 1e-10

# 20-point Gauss-Legendre rule on [0, 1], for the energy of laws without a closed form.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(20)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS


class SpringLaw(ABC):
    """Base class of an odd, strictly increasing spring law ``tau = s(gamma)``.

    Subclasses are frozen dataclasses that hold their parameters and ``gamma_max``; they implement
    :meth:`torque` and :meth:`stiffness` and may override :meth:`curvature`, :meth:`energy` and
    :meth:`inverse` with closed forms.

    Attributes
    ----------
    gamma_max : float
        Largest admissible deflection magnitude (rad), ``|gamma| <= gamma_max``.
    """

    gamma_max: float
    #: Short name of the law's kind, used in files and on the command line.
    kind: str = "custom"

    # -- construction -------------------------------------------------------------------------------
    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                if not math.isfinite(value):
                    raise SpringLawError(
                        f"{type(self).__name__}: parameter {f.name}={value!r} is not finite; "
                        "every spring parameter must be a finite number")
        if not (isinstance(self.gamma_max, (int, float)) and self.gamma_max > 0):
            raise SpringLawError(
                f"{type(self).__name__}: gamma_max={self.gamma_max!r} must be a positive finite number")
        self.validate()
        g = np.linspace(0.0, float(self.gamma_max), _TABLE_SIZE)
        object.__setattr__(self, "_table_gamma", g)
        object.__setattr__(self, "_table_torque", np.asarray(self.torque(g), dtype=float))
        k = np.asarray(self.stiffness(g), dtype=float)
        stiffening = bool(np.all(np.diff(k) >= -_STIFFENING_RTOL * np.max(np.abs(k))))
        object.__setattr__(self, "_stiffening", stiffening)
        # Newton's error after a step of size h is about (|s''| / 2 s') h^2: bound the factor on the table
        curv = np.abs(np.asarray(self.curvature(g), dtype=float))
        object.__setattr__(self, "_newton_factor", float(np.max(curv) / (2.0 * np.min(k))))
        # a cubic Hermite table of s^-1 on uniform torques seeds Newton to ~1e-12, so one step suffices
        tau_u = np.linspace(0.0, self.torque_max, _INVERSE_NODES)
        g_u = self._newton(tau_u, np.interp(tau_u, self._table_torque, g))
        object.__setattr__(self, "_inverse_table", _UniformHermite(tau_u, g_u, 1.0 / self.stiffness(g_u)))

    def validate(self) -> None:
        """Check that the law is finite, odd, strictly increasing and that ``stiffness = d torque``.

        Raises
        ------
        SpringLawError
            Naming the first property that fails and where.
        """
        name = type(self).__name__
        gmax = float(self.gamma_max)
        g = np.linspace(0.0, gmax, _TABLE_SIZE)
        with np.errstate(all="ignore"):
            s = np.asarray(self.torque(g), dtype=float)
            s_neg = np.asarray(self.torque(-g), dtype=float)
            k = np.asarray(self.stiffness(g), dtype=float)
        if s.shape != g.shape or k.shape != g.shape:
            raise SpringLawError(f"{name}: torque and stiffness must return arrays of the input's shape")
        bad = ~(np.isfinite(s) & np.isfinite(s_neg) & np.isfinite(k))
        if bad.any():
            raise SpringLawError(
                f"{name}: torque or stiffness is not finite at gamma={g[np.argmax(bad)]:.6g}; "
                f"the law must be finite on [-gamma_max, gamma_max] = [-{gmax:.6g}, {gmax:.6g}]")
        scale = max(float(np.max(np.abs(s))), 1e-300)
        odd_err = np.abs(s + s_neg)
        if np.max(odd_err) > _ODD_RTOL * scale:
            i = int(np.argmax(odd_err))
            raise SpringLawError(
                f"{name}: the law is not odd: s({g[i]:.6g}) = {s[i]:.6g} but s({-g[i]:.6g}) = {s_neg[i]:.6g}; "
                "a spring law must satisfy s(-gamma) = -s(gamma)")
        if np.any(k <= 0.0):
            i = int(np.argmax(k <= 0.0))
            raise SpringLawError(
                f"{name}: the stiffness s'(gamma) = {k[i]:.6g} at gamma={g[i]:.6g} is not positive; "
                "a spring law must be strictly increasing with s' > 0 on [0, gamma_max]")
        if np.any(np.diff(s) <= 0.0):
            i = int(np.argmax(np.diff(s) <= 0.0))
            raise SpringLawError(
                f"{name}: the law is not strictly increasing near gamma={g[i]:.6g}; "
                "a spring law must be strictly increasing on [0, gamma_max]")
        # stiffness must be the derivative of torque: compare with a central difference
        h = gmax * 1e-6
        gm = g[1:-1]
        with np.errstate(all="ignore"):
            fd = (np.asarray(self.torque(gm + h)) - np.asarray(self.torque(gm - h))) / (2 * h)
        kk = k[1:-1]
        rel = np.abs(fd - kk) / np.maximum(np.abs(kk), 1e-300)
        if rel.size and np.max(rel) > _DERIVATIVE_RTOL:
            i = int(np.argmax(rel))
            raise SpringLawError(
                f"{name}: stiffness({gm[i]:.6g}) = {kk[i]:.6g} is not the derivative of torque "
                f"(finite difference {fd[i]:.6g}); stiffness must be d torque / d gamma")

    # -- the law ------------------------------------------------------------------------------------
    @abstractmethod
    def torque(self, gamma):
        """Spring torque ``s(gamma)``.

        Parameters
        ----------
        gamma : array-like, shape (...)
            Deflections (rad).

        Returns
        -------
        tau : ndarray, shape (...)
        """

    @abstractmethod
    def stiffness(self, gamma):
        """Spring stiffness ``s'(gamma)``.

        Parameters
        ----------
        gamma : array-like, shape (...)

        Returns
        -------
        k : ndarray, shape (...)
        """

    def curvature(self, gamma):
        """Second derivative ``s''(gamma)`` (central difference of :meth:`stiffness` by default).

        Parameters
        ----------
        gamma : array-like, shape (...)

        Returns
        -------
        ndarray, shape (...)
        """
        gamma = np.asarray(gamma, dtype=float)
        h = 1e-5 * float(self.gamma_max)
        return (self.stiffness(gamma + h) - self.stiffness(gamma - h)) / (2 * h)

    def energy(self, gamma):
        """Spring energy ``U(gamma) = integral_0^gamma s``, with ``U(0) = 0``.

        The default is a 20-point Gauss-Legendre rule, exact for polynomial laws up to degree 39.

        Parameters
        ----------
        gamma : array-like, shape (...)

        Returns
        -------
        ndarray, shape (...)
        """
        gamma = np.asarray(gamma, dtype=float)
        t = gamma[..., None] * _GL_NODES
        return gamma * np.sum(self.torque(t) * _GL_WEIGHTS, axis=-1)

    @property
    def torque_max(self) -> float:
        """``s(gamma_max)``: the largest torque magnitude one spring can hold."""
        return float(self._table_torque[-1])

    @property
    def is_stiffening(self) -> bool:
        """Whether ``s'`` is non-decreasing in ``|gamma|`` on ``[0, gamma_max]`` (sampled check).

        For such laws with zero load the minimum Cartesian stiffness is at zero preload and the
        maximum is on the boundary of the feasible set, which the exact optimiser relies on.
        """
        return self._stiffening

    def inverse(self, tau, *, clip: bool = False):
        """Deflection ``gamma = s^-1(tau)``.

        Parameters
        ----------
        tau : array-like, shape (...)
            Torques; ``|tau| <= torque_max``.
        clip : bool, optional
            Clip ``|tau|`` to ``torque_max`` instead of raising (for values that overshoot by round-off).

        Returns
        -------
        gamma : ndarray, shape (...)

        Raises
        ------
        SpringLawError
            If some ``|tau|`` exceeds ``torque_max`` (by more than a relative 1e-12) and ``clip`` is False.
        """
        tau = np.asarray(tau, dtype=float)
        a = np.abs(tau)
        tmax = self.torque_max
        if not clip:
            if np.any(~np.isfinite(tau)):
                raise SpringLawError(f"{type(self).__name__}.inverse: torque is not finite")
            if np.any(a > tmax * (1 + 1e-12)):
                raise SpringLawError(
                    f"{type(self).__name__}.inverse: torque {float(np.max(a)):.6g} exceeds the largest the "
                    f"spring can hold, s(gamma_max) = {tmax:.6g}")
        a = np.minimum(a, tmax)
        g = self._inverse_abs(a)
        return np.copysign(g, tau)

    def stiffness_at_torque(self, tau):
        """Stiffness ``kappa(tau) = s'(s^-1(tau))`` of the spring while it holds torque ``tau`` (exact).

        Parameters
        ----------
        tau : array-like, shape (...)
            ``|tau| <= torque_max``.

        Returns
        -------
        ndarray, shape (...)
        """
        return self.stiffness(self.inverse(tau))

    def torque_stiffness_table(self) -> "TorqueStiffnessTable":
        """A fast cubic-Hermite table of ``kappa(tau)`` and ``d kappa / d tau`` (built once, then cached).

        Used by the optimiser's inner search; see :class:`TorqueStiffnessTable` for its accuracy.
        """
        table = self.__dict__.get("_kappa_table")
        if table is None:
            table = TorqueStiffnessTable(self)
            object.__setattr__(self, "_kappa_table", table)
        return table

    def _inverse_abs(self, a):
        """``s^-1`` for ``0 <= a <= torque_max``: Hermite table, then safeguarded Newton."""
        return self._newton(a, self._inverse_table(a))

    def _newton(self, a, g):
        """Newton iterations for ``s(g) = a`` from ``g``, until the next error (estimated from the last
        step and the law's curvature) is below 1e-16 gamma_max."""
        gmax = float(self.gamma_max)
        for _ in range(50):
            step = (self.torque(g) - a) / self.stiffness(g)
            g = np.clip(g - step, 0.0, gmax)
            h = float(np.max(np.abs(step))) if step.size else 0.0
            if h <= 1e-15 * gmax or self._newton_factor * h * h <= 1e-16 * gmax:
                break
        return g

    # -- description ---------------------------------------------------------------------------------
    def params(self) -> dict:
        """Parameters of the law as a plain dict (``kind`` plus the dataclass fields)."""
        out = {"kind": self.kind}
        for f in fields(self):
            out[f.name] = getattr(self, f.name)
        return out

    def describe(self) -> str:
        """One-line human description of the law."""
        return f"{self.kind}({', '.join(f'{k}={v:g}' for k, v in self.params().items() if k != 'kind')})"


@dataclass(frozen=True)
class SineCubicSpring(SpringLaw):
    """``s(gamma) = a sin(gamma) + b gamma^3``: the paper's law for ``a = 5, b = 1, gamma_max = pi``.

    See SPEC section 8 and erratum 9.1: the paper prints a product, the sum is what it means.
    """

    a: float = 5.0
    b: float = 1.0
    gamma_max: float = math.pi
    kind = "sine-cubic"

    def torque(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return self.a * np.sin(gamma) + self.b * gamma**3

    def stiffness(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return self.a * np.cos(gamma) + 3.0 * self.b * gamma**2

    def curvature(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return -self.a * np.sin(gamma) + 6.0 * self.b * gamma

    def energy(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return self.a * (1.0 - np.cos(gamma)) + 0.25 * self.b * gamma**4


@dataclass(frozen=True)
class LinearSpring(SpringLaw):
    """``s(gamma) = k gamma``: a linear spring (its joint stiffness cannot be varied)."""

    k: float = 5.0
    gamma_max: float = math.pi
    kind = "linear"

    def torque(self, gamma):
        return self.k * np.asarray(gamma, dtype=float)

    def stiffness(self, gamma):
        return np.full_like(np.asarray(gamma, dtype=float), self.k)

    def curvature(self, gamma):
        return np.zeros_like(np.asarray(gamma, dtype=float))

    def energy(self, gamma):
        return 0.5 * self.k * np.asarray(gamma, dtype=float) ** 2

    def _inverse_abs(self, a):
        return a / self.k


@dataclass(frozen=True)
class CubicSpring(SpringLaw):
    """``s(gamma) = k1 gamma + k3 gamma^3``: a polynomial hardening spring."""

    k1: float = 5.0
    k3: float = 1.0
    gamma_max: float = math.pi
    kind = "cubic"

    def torque(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return self.k1 * gamma + self.k3 * gamma**3

    def stiffness(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return self.k1 + 3.0 * self.k3 * gamma**2

    def curvature(self, gamma):
        return 6.0 * self.k3 * np.asarray(gamma, dtype=float)

    def energy(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        return 0.5 * self.k1 * gamma**2 + 0.25 * self.k3 * gamma**4


@dataclass(frozen=True)
class ExponentialSpring(SpringLaw):
    """``s(gamma) = k sinh(a gamma)``: an exponentially hardening spring (qbmove-type VIA element)."""

    k: float = 1.0
    a: float = 1.0
    gamma_max: float = math.pi
    kind = "exponential"

    def torque(self, gamma):
        return self.k * np.sinh(self.a * np.asarray(gamma, dtype=float))

    def stiffness(self, gamma):
        return self.k * self.a * np.cosh(self.a * np.asarray(gamma, dtype=float))

    def curvature(self, gamma):
        return self.k * self.a**2 * np.sinh(self.a * np.asarray(gamma, dtype=float))

    def energy(self, gamma):
        return self.k / self.a * (np.cosh(self.a * np.asarray(gamma, dtype=float)) - 1.0)

    def _inverse_abs(self, a):
        return np.arcsinh(a / self.k) / self.a


@dataclass(frozen=True)
class CallableSpring(SpringLaw):
    """A law given by Python callables (vectorised NumPy functions), validated like the built-ins.

    Parameters
    ----------
    torque_fn : callable
        ``torque_fn(gamma) -> tau``, vectorised.
    stiffness_fn : callable
        ``stiffness_fn(gamma) -> d tau / d gamma``, vectorised.
    gamma_max : float
    name : str, optional
    """

    torque_fn: Callable = None
    stiffness_fn: Callable = None
    gamma_max: float = math.pi
    name: str = "callable"
    kind = "callable"

    def __post_init__(self):
        if not callable(self.torque_fn) or not callable(self.stiffness_fn):
            raise SpringLawError("CallableSpring needs callables torque_fn and stiffness_fn")
        super().__post_init__()

    def torque(self, gamma):
        return np.asarray(self.torque_fn(np.asarray(gamma, dtype=float)), dtype=float)

    def stiffness(self, gamma):
        return np.asarray(self.stiffness_fn(np.asarray(gamma, dtype=float)), dtype=float)

    def params(self) -> dict:
        return {"kind": self.kind, "name": self.name, "gamma_max": self.gamma_max}

    def describe(self) -> str:
        return f"callable({self.name}, gamma_max={self.gamma_max:g})"


def paper_spring() -> SineCubicSpring:
    """The paper's spring law (SPEC section 8): ``s = 5 sin(gamma) + gamma^3``, ``gamma_max = pi``."""
    return SineCubicSpring(a=5.0, b=1.0, gamma_max=math.pi)


#: Built-in law kinds by name, as used in mechanism files and on the command line.
SPRING_KINDS = {
    "sine-cubic": SineCubicSpring,
    "paper": SineCubicSpring,
    "linear": LinearSpring,
    "cubic": CubicSpring,
    "exponential": ExponentialSpring,
}


def spring_from_spec(spec: dict) -> SpringLaw:
    """Build a built-in law from a dict such as ``{"kind": "cubic", "k1": 5, "k3": 1, "gamma_max": 3}``.

    Raises
    ------
    SpringLawError
        For an unknown kind, unknown or non-numeric parameters, or an invalid law.
    """
    spec = dict(spec)
    kind = spec.pop("kind", "sine-cubic")
    if kind not in SPRING_KINDS:
        raise SpringLawError(
            f"unknown spring kind {kind!r}; allowed: {', '.join(sorted(SPRING_KINDS))}")
    cls = SPRING_KINDS[kind]
    if hasattr(cls, "from_spec"):  # laws with non-numeric parameters (MeasuredSpring)
        return cls.from_spec(spec)
    allowed = {f.name for f in fields(cls)}
    unknown = set(spec) - allowed
    if unknown:
        raise SpringLawError(
            f"spring kind {kind!r} has no parameter(s) {', '.join(sorted(unknown))}; "
            f"allowed: {', '.join(sorted(allowed))}")
    for key, value in spec.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpringLawError(f"spring parameter {key}={value!r} must be a number")
    return cls(**{k: float(v) for k, v in spec.items()})


class _UniformHermite:
    """A cubic Hermite interpolant with values ``y`` and slopes ``m`` on uniform nodes ``x`` (x[0] = 0),
    evaluated at ``0 <= a`` (clipped to the last node)."""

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
        t = np.asarray(a, dtype=float) * self._inv_h  # a new array, then worked on in place
        np.minimum(t, self._last + 1.0, out=t)
        cell = np.floor(t)
        np.minimum(cell, float(self._last), out=cell)
        t -= cell
        return cell.astype(np.intp), t

    def __call__(self, a):
        i, t = self._locate(a)
        c0, c1, c2, c3 = self._coef[:4]
        return np.take(c0, i) + t * (np.take(c1, i) + t * (np.take(c2, i) + t * np.take(c3, i)))

    def value_and_slope(self, a):
        """Value and derivative at ``a``, Horner's scheme in place."""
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
    nodes : int, optional
    """

    def __init__(self, spring: SpringLaw, nodes: int = 4097):
        self.torque_max = spring.torque_max
        tau = np.linspace(0.0, self.torque_max, nodes)
        gamma = spring.inverse(tau, clip=True)
        k = spring.stiffness(gamma)
        self._table = _UniformHermite(tau, k, spring.curvature(gamma) / k)

    def __call__(self, tau):
        """``kappa(tau)`` and ``d kappa / d tau``.

        Parameters
        ----------
        tau : ndarray, shape (...)
            Clipped to ``|tau| <= torque_max``.

        Returns
        -------
        k, dk : ndarray, shape (...)
        """
        k, dk = self._table.value_and_slope(np.abs(tau))
        dk *= np.sign(tau)  # kappa is even, so its slope is odd (and 0 at tau = 0)
        return k, dk


@dataclass(frozen=True)
class MeasuredSpring(SpringLaw):
    """A law measured at sample deflections, interpolated monotonically with SciPy's PCHIP.

    ``torque`` is the :class:`scipy.interpolate.PchipInterpolator` of the samples, ``stiffness`` and
    ``curvature`` are its first and second derivatives (C1, piecewise quadratic and piecewise linear).  PCHIP
    keeps strictly increasing samples strictly increasing and never overshoots them.  If every sample has
    ``gamma >= 0`` the law is odd-extended, ``s(-gamma) = -s(gamma)``: the interpolant is built on
    ``[0, gamma_max]`` (``(0, 0)`` is added if ``gamma = 0`` is not sampled) and mirrored, which keeps
    ``s'`` even and C1 at 0 (and keeps a stiffening law stiffening, which PCHIP through mirrored samples
    would not quite do at 0).  Two-sided samples with mirrored deflections and opposite torques are treated
    as their ``gamma >= 0`` half; other two-sided samples are interpolated as given and must then be odd
    themselves (checked by :meth:`SpringLaw.validate`).  The law is validated like every other law.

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
    """

    gamma_data: tuple = ()
    torque_data: tuple = ()
    gamma_max: float = None
    source: str = field(default="", compare=False)
    kind = "measured"

    def __post_init__(self):
        from scipy.interpolate import PchipInterpolator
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
                "be strictly increasing")
        object.__setattr__(self, "gamma_data", tuple(float(v) for v in g))
        object.__setattr__(self, "torque_data", tuple(float(v) for v in t))
        if g[0] < 0.0 and g.size % 2 == 1 and np.allclose(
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
        p = PchipInterpolator(g, t, extrapolate=True)
        object.__setattr__(self, "_one_sided", one_sided)
        object.__setattr__(self, "_pchip", (p, p.derivative(1), p.derivative(2), p.antiderivative()))
        super().__post_init__()

    @classmethod
    def from_spec(cls, spec: dict) -> "MeasuredSpring":
        """Build from ``{"gamma": [...], "torque": [...], "gamma_max": g, "source": s}`` (gamma_max, source
        optional), as :func:`spring_from_spec` passes for ``kind = "measured"``."""
        spec = dict(spec)
        allowed = {"gamma", "torque", "gamma_max", "source"}
        unknown = set(spec) - allowed
        if unknown or "gamma" not in spec or "torque" not in spec:
            raise SpringLawError(
                "a measured spring needs keys gamma and torque (sample lists) and may have gamma_max and "
                f"source; got {', '.join(sorted(spec)) or 'none'}")
        return cls(spec["gamma"], spec["torque"], spec.get("gamma_max"), spec.get("source", ""))

    def _eval(self, which: int, gamma, odd: bool):
        gamma = np.asarray(gamma, dtype=float)
        f = self._pchip[which]
        if not self._one_sided:
            return np.asarray(f(gamma), dtype=float)
        v = np.asarray(f(np.abs(gamma)), dtype=float)
        return np.sign(gamma) * v if odd else v

    def torque(self, gamma):
        return self._eval(0, gamma, odd=True)

    def stiffness(self, gamma):
        return self._eval(1, gamma, odd=False)

    def curvature(self, gamma):
        gamma = np.asarray(gamma, dtype=float)
        if not self._one_sided:
            return np.asarray(self._pchip[2](gamma), dtype=float)
        return np.sign(gamma) * np.asarray(self._pchip[2](np.abs(gamma)), dtype=float)

    def energy(self, gamma):
        """Exact energy from the PCHIP's antiderivative, ``U(0) = 0`` (even for odd-extended laws)."""
        gamma = np.asarray(gamma, dtype=float)
        P = self._pchip[3]
        x = np.abs(gamma) if self._one_sided else gamma
        return np.asarray(P(x) - P(0.0), dtype=float)

    @property
    def odd_extended(self) -> bool:
        """Whether the law is the odd extension of the PCHIP through the samples with ``gamma >= 0``."""
        return self._one_sided

    def params(self) -> dict:
        return {"kind": self.kind, "source": self.source, "samples": len(self.gamma_data),
                "gamma_max": self.gamma_max}

    def describe(self) -> str:
        src = f"{self.source}, " if self.source else ""
        return f"measured({src}{len(self.gamma_data)} samples, gamma_max={self.gamma_max:g})"


SPRING_KINDS["measured"] = MeasuredSpring

"""Closed-form spring laws: the paper's sine-cubic law, linear, cubic, exponential, and Python callables.

The paper's law is ``s(gamma) = a sin(gamma) + b gamma^3`` with ``a = 5, b = 1, gamma_max = pi``
(:func:`paper_spring`).  Every law here is a frozen dataclass validated on construction
(:class:`SpringLaw`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import SpringLawError
from ._spring_law import SpringLaw

__all__ = ["SineCubicSpring", "LinearSpring", "CubicSpring", "ExponentialSpring", "CallableSpring", "paper_spring"]


@dataclass(frozen=True)
class SineCubicSpring(SpringLaw):
    r"""The sine-cubic law ``s(gamma) = a sin(gamma) + b gamma^3``; the paper's for ``a = 5, b = 1``.

    .. math::

        s(\gamma) = a \sin\gamma + b \gamma^3, \qquad
        s'(\gamma) = a \cos\gamma + 3 b \gamma^2, \qquad
        U(\gamma) = a (1 - \cos\gamma) + \tfrac{1}{4} b \gamma^4

    With the defaults (the paper's law, SPEC section 8) the stiffness is convex with minimum ``s'(0) = 5``
    and ``s(pi) = pi^3``.  See erratum 9.1 of the SPEC: the paper prints a product, the sum is what it means.

    Parameters
    ----------
    a : float, optional
        Coefficient of ``sin(gamma)`` (default 5).
    b : float, optional
        Coefficient of ``gamma^3`` (default 1).
    gamma_max : float, optional
        Largest admissible ``|gamma|`` in rad (default ``pi``).

    Raises
    ------
    SpringLawError
        If the parameters are not finite or do not make an odd, strictly increasing law on
        ``[-gamma_max, gamma_max]`` (e.g. ``a < 0``, or ``a > 0, b = 0`` with ``gamma_max > pi / 2``).

    See Also
    --------
    paper_spring : The paper's instance.
    SpringLaw : The methods every law has (inverse, energy, ...).

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> s = vsmlab.SineCubicSpring()  # the paper's law
    >>> float(s.stiffness(0.0)), round(s.torque_max, 4), round(float(np.pi ** 3), 4)
    (5.0, 31.0063, 31.0063)
    >>> print(np.round(s.inverse([0.0, 10.0, s.torque_max]), 6))
    [0.       1.715949 3.141593]
    >>> vsmlab.SineCubicSpring(a=2.0, b=0.5, gamma_max=2.0).describe()
    'sine-cubic(a=2, b=0.5, gamma_max=2)'
    >>> try:
    ...     vsmlab.SineCubicSpring(a=-5.0)  # s'(0) = -5: not increasing
    ... except vsmlab.VsmlabError as exc:
    ...     print(type(exc).__name__)
    SpringLawError
    """

    a: float = 5.0
    b: float = 1.0
    gamma_max: float = math.pi
    kind = "sine-cubic"

    def torque(self, gamma):
        """Torque ``a sin(gamma) + b gamma^3``; see :meth:`SpringLaw.torque` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return self.a * np.sin(gamma) + self.b * gamma**3

    def stiffness(self, gamma):
        """Stiffness ``a cos(gamma) + 3 b gamma^2``; see :meth:`SpringLaw.stiffness` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return self.a * np.cos(gamma) + 3.0 * self.b * gamma**2

    def curvature(self, gamma):
        """Curvature ``-a sin(gamma) + 6 b gamma`` (closed form); see :meth:`SpringLaw.curvature` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return -self.a * np.sin(gamma) + 6.0 * self.b * gamma

    def energy(self, gamma):
        """Energy ``a (1 - cos(gamma)) + b gamma^4 / 4`` (closed form); see :meth:`SpringLaw.energy` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return self.a * (1.0 - np.cos(gamma)) + 0.25 * self.b * gamma**4


@dataclass(frozen=True)
class LinearSpring(SpringLaw):
    """The linear law ``s(gamma) = k gamma``: a spring whose joint stiffness cannot be varied.

    With linear springs ``K_x`` does not depend on the preload, so ``sv = 0`` everywhere; it is not
    stiffening in the strict sense but ``is_stiffening`` is True (``s'`` is constant).

    Parameters
    ----------
    k : float, optional
        Stiffness (default 5, the paper's ``s'(0)``); positive.
    gamma_max : float, optional
        Largest admissible ``|gamma|`` in rad (default ``pi``).

    Raises
    ------
    SpringLawError
        If ``k <= 0`` or a parameter is not finite.
    """

    k: float = 5.0
    gamma_max: float = math.pi
    kind = "linear"

    def torque(self, gamma):
        """Torque ``k gamma``; see :meth:`SpringLaw.torque` for the arrays."""
        return self.k * np.asarray(gamma, dtype=float)

    def stiffness(self, gamma):
        """Stiffness ``k``, broadcast to the shape of ``gamma``; see :meth:`SpringLaw.stiffness` for the arrays."""
        return np.full_like(np.asarray(gamma, dtype=float), self.k)

    def curvature(self, gamma):
        """Curvature, zero; see :meth:`SpringLaw.curvature` for the arrays."""
        return np.zeros_like(np.asarray(gamma, dtype=float))

    def energy(self, gamma):
        """Energy ``k gamma^2 / 2``; see :meth:`SpringLaw.energy` for the arrays."""
        return 0.5 * self.k * np.asarray(gamma, dtype=float) ** 2

    def _inverse_abs(self, a):
        """Closed-form inverse ``a / k`` (no table, works on scalars)."""
        return a / self.k


@dataclass(frozen=True)
class CubicSpring(SpringLaw):
    """The cubic law ``s(gamma) = k1 gamma + k3 gamma^3``: a polynomial hardening spring.

    Parameters
    ----------
    k1 : float, optional
        Linear coefficient, the stiffness at ``gamma = 0`` (default 5); positive.
    k3 : float, optional
        Cubic coefficient (default 1); ``k3 >= 0`` makes the law stiffening.
    gamma_max : float, optional
        Largest admissible ``|gamma|`` in rad (default ``pi``).

    Raises
    ------
    SpringLawError
        If a parameter is not finite or the stiffness ``k1 + 3 k3 gamma^2`` is not positive on
        ``[0, gamma_max]``.
    """

    kind = "cubic"
    k1: float = 5.0
    k3: float = 1.0
    gamma_max: float = math.pi

    def torque(self, gamma):
        """Torque ``k1 gamma + k3 gamma^3``; see :meth:`SpringLaw.torque` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return gamma * (self.k1 + self.k3 * gamma * gamma)

    def stiffness(self, gamma):
        """Stiffness ``k1 + 3 k3 gamma^2``; see :meth:`SpringLaw.stiffness` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return self.k1 + 3.0 * self.k3 * gamma**2

    def curvature(self, gamma):
        """Curvature ``6 k3 gamma``; see :meth:`SpringLaw.curvature` for the arrays."""
        return 6.0 * self.k3 * np.asarray(gamma, dtype=float)

    def energy(self, gamma):
        """Energy ``k1 gamma^2 / 2 + k3 gamma^4 / 4``; see :meth:`SpringLaw.energy` for the arrays."""
        gamma = np.asarray(gamma, dtype=float)
        return 0.5 * self.k1 * gamma**2 + 0.25 * self.k3 * gamma**4


@dataclass(frozen=True)
class ExponentialSpring(SpringLaw):
    """The exponential law ``s(gamma) = k sinh(a gamma)``: a hardening spring (qbmove-type VIA element).

    Parameters
    ----------
    k : float, optional
        Torque scale (default 1); positive.
    a : float, optional
        Hardening rate in 1/rad (default 1); positive.  The stiffness at 0 is ``k a``.
    gamma_max : float, optional
        Largest admissible ``|gamma|`` in rad (default ``pi``).

    Raises
    ------
    SpringLawError
        If a parameter is not finite or the law is not strictly increasing (``k a <= 0``).
    """

    k: float = 1.0
    a: float = 1.0
    gamma_max: float = math.pi
    kind = "exponential"

    def torque(self, gamma):
        """Torque ``k sinh(a gamma)``; see :meth:`SpringLaw.torque` for the arrays."""
        return self.k * np.sinh(self.a * np.asarray(gamma, dtype=float))

    def stiffness(self, gamma):
        """Stiffness ``k a cosh(a gamma)``; see :meth:`SpringLaw.stiffness` for the arrays."""
        return self.k * self.a * np.cosh(self.a * np.asarray(gamma, dtype=float))

    def curvature(self, gamma):
        """Curvature ``k a^2 sinh(a gamma)``; see :meth:`SpringLaw.curvature` for the arrays."""
        return self.k * self.a**2 * np.sinh(self.a * np.asarray(gamma, dtype=float))

    def energy(self, gamma):
        """Energy ``(k / a) (cosh(a gamma) - 1)``; see :meth:`SpringLaw.energy` for the arrays."""
        return self.k / self.a * (np.cosh(self.a * np.asarray(gamma, dtype=float)) - 1.0)

    def _inverse_abs(self, a):
        """Closed-form inverse ``arcsinh(a / k) / a`` (no table, works on scalars)."""
        return np.arcsinh(a / self.k) / self.a


@dataclass(frozen=True)
class CallableSpring(SpringLaw):
    """A law given by Python callables (vectorised NumPy functions), validated like the built-ins.

    Such a law cannot be written to a mechanism file (:func:`vsmlab.dump_mechanism` raises
    :class:`~vsmlab.errors.FileFormatError`).  Its curvature is a central difference and its energy a
    Gauss-Legendre rule (the :class:`SpringLaw` defaults); its inverse uses the Hermite table.

    Parameters
    ----------
    torque_fn : callable
        ``torque_fn(gamma) -> tau``, vectorised: an ndarray of shape (m,) in, one of shape (m,) out.
    stiffness_fn : callable
        ``stiffness_fn(gamma) -> d tau / d gamma``, vectorised like ``torque_fn``.
    gamma_max : float, optional
        Largest admissible ``|gamma|`` in rad (default ``pi``).
    name : str, optional
        Name used in :meth:`describe` and messages (default ``"callable"``).

    Raises
    ------
    SpringLawError
        If ``torque_fn`` or ``stiffness_fn`` is not callable, or they do not make a valid law (not odd,
        not increasing, ``stiffness_fn`` not the derivative of ``torque_fn``, wrong output shape, ...).
    """

    torque_fn: Callable = None
    stiffness_fn: Callable = None
    gamma_max: float = math.pi
    name: str = "callable"
    kind = "callable"

    def __post_init__(self):
        """Check that both functions are callable, then validate the law like every other."""
        if not callable(self.torque_fn) or not callable(self.stiffness_fn):
            raise SpringLawError("CallableSpring needs callables torque_fn and stiffness_fn")
        super().__post_init__()

    def torque(self, gamma):
        """Torque ``torque_fn(gamma)`` as a float array; see :meth:`SpringLaw.torque` for the arrays."""
        return np.asarray(self.torque_fn(np.asarray(gamma, dtype=float)), dtype=float)

    def stiffness(self, gamma):
        """Stiffness ``stiffness_fn(gamma)`` as a float array; see :meth:`SpringLaw.stiffness` for the arrays."""
        return np.asarray(self.stiffness_fn(np.asarray(gamma, dtype=float)), dtype=float)

    def params(self) -> dict:
        """Kind, name and ``gamma_max`` (the callables are not parameters that can be stored).

        Returns
        -------
        dict
        """
        return {"kind": self.kind, "name": self.name, "gamma_max": self.gamma_max}

    def describe(self) -> str:
        """One-line description, ``callable(NAME, gamma_max=G)``.

        Returns
        -------
        str
        """
        return f"callable({self.name}, gamma_max={self.gamma_max:g})"


def paper_spring() -> SineCubicSpring:
    r"""The paper's spring law (SPEC section 8): ``s = 5 sin(gamma) + gamma^3``, ``gamma_max = pi``.

    .. math:: s(\gamma) = 5 \sin\gamma + \gamma^3, \qquad |\gamma| \le \pi

    Returns
    -------
    SineCubicSpring
        ``SineCubicSpring(a=5, b=1, gamma_max=pi)``, the default law of :class:`SEA`, :class:`VIA` and
        :func:`design`.

    See Also
    --------
    SineCubicSpring : The family with other coefficients.

    Notes
    -----
    The law is odd and strictly increasing; its stiffness ``s' = 5 cos(gamma) + 3 gamma^2`` is even and
    convex with minimum 5 at 0, so a VIA ranges from co-contraction-free ``2 s'(0) = 10`` to
    ``2 s'(pi) = 2 (3 pi^2 - 5)``: hence the VIA rows of Table 1, ``ln((3 pi^2 - 5) / 5)`` per VIA.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> s = vsmlab.paper_spring()
    >>> s == vsmlab.SineCubicSpring()
    True
    >>> float(s.stiffness(0.0)), round(float(s.stiffness(np.pi)), 4), round(float(s.energy(np.pi)), 4)
    (5.0, 24.6088, 34.3523)
    >>> round(float(np.log(s.stiffness(np.pi) / s.stiffness(0.0))), 4)  # sv of one VIA
    1.5937
    """
    return SineCubicSpring(a=5.0, b=1.0, gamma_max=math.pi)

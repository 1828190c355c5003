"""The base class of spring laws: torque, stiffness, energy and an exact, vectorised inverse.

A spring law maps a deflection ``gamma`` to a torque ``s(gamma)``.  vsmlab needs laws that are *odd*
(``s(-gamma) = -s(gamma)``), *strictly increasing* with positive stiffness ``s'(gamma) > 0`` and finite on
``[-gamma_max, gamma_max]``.  Every law is checked when it is built (:func:`validate_spring_law`), so an
invalid law fails at once with a message that names the property it violates.

The inverse ``s^-1(tau)`` is computed by interpolation in a table of the law followed by safeguarded Newton
steps; it is exact to about 1e-13 relative and has no Python loop over elements.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import fields

import numpy as np

from ..errors import SpringLawError
from ._spring_tables import TorqueStiffnessTable, UniformHermite
from ._spring_validation import VALIDATION_SAMPLES, check_spring_parameters, is_stiffening, validate_spring_law

__all__ = ["SpringLaw"]

#: Nodes of the Hermite table of ``s^-1`` on uniform torques that seeds Newton's method.  A cubic Hermite
#: table with node spacing ``h`` has error ``O(h^4)``: 4096 cells put the seed within about 1e-12 of the root
#: for the paper's law, so one Newton step reaches round-off.
_INVERSE_NODES = 4097

#: The 20-point Gauss-Legendre rule on [0, 1], ``(nodes, weights)``, for the energy of laws without a closed
#: form: computed on first use (:func:`_gauss_legendre`), since importing ``numpy.polynomial`` costs every
#: command a few milliseconds and only :meth:`SpringLaw.energy` needs it.
_GAUSS_LEGENDRE: list = []


def _gauss_legendre():
    """The nodes and weights of :data:`_GAUSS_LEGENDRE`, each shape (20,), made on the first call."""
    if not _GAUSS_LEGENDRE:  # two threads may both make it: the same values, the first is used
        from numpy.polynomial.legendre import leggauss

        nodes, weights = leggauss(20)
        _GAUSS_LEGENDRE.append((0.5 * (nodes + 1.0), 0.5 * weights))
    return _GAUSS_LEGENDRE[0]


class SpringLaw(ABC):
    """Base class of an odd, strictly increasing spring law ``tau = s(gamma)``.

    Subclasses are frozen dataclasses that hold their parameters and ``gamma_max``; they implement
    :meth:`torque` and :meth:`stiffness` and may override :meth:`curvature`, :meth:`energy` and
    :meth:`inverse` with closed forms.  The law is validated when it is built (``__post_init__`` calls
    :meth:`validate`), so an instance is always a valid law.

    Attributes
    ----------
    gamma_max : float
        Largest admissible deflection magnitude (rad), ``|gamma| <= gamma_max``.
    kind : str
        Short name of the law's kind (class attribute), as in mechanism files: ``"sine-cubic"``,
        ``"linear"``, ``"cubic"``, ``"exponential"``, ``"measured"``, ``"callable"``.

    Raises
    ------
    SpringLawError
        On construction, if a parameter is not finite, ``gamma_max`` is not positive, or the law is not
        finite, odd and strictly increasing on ``[-gamma_max, gamma_max]`` with ``stiffness = d torque``.

    See Also
    --------
    SineCubicSpring, LinearSpring, CubicSpring, ExponentialSpring : Closed-form laws.
    MeasuredSpring : A law from measured samples.
    CallableSpring : A law from Python callables.
    validate_spring_law : The checks run on construction.

    Notes
    -----
    The sign convention is that of SPEC section 1: a spring's deflection is joint coordinate minus motor
    position, ``gamma = q - m``, and its energy ``U`` has ``U' = s``.
    """

    gamma_max: float
    #: Short name of the law's kind, used in files and on the command line.
    kind: str = "custom"

    # -- construction -------------------------------------------------------------------------------
    def __post_init__(self):
        """Validate the law and build its tables (torque samples, stiffening flag, inverse table).

        Raises
        ------
        SpringLawError
            From :func:`check_spring_parameters` or :meth:`validate`.
        """
        check_spring_parameters(self)
        self.validate()
        g = np.linspace(0.0, float(self.gamma_max), VALIDATION_SAMPLES)
        object.__setattr__(self, "_table_gamma", g)
        object.__setattr__(self, "_table_torque", np.asarray(self.torque(g), dtype=float))
        k = np.asarray(self.stiffness(g), dtype=float)
        object.__setattr__(self, "_stiffening", is_stiffening(k))
        # Newton's error after a step of size h is about (|s''| / 2 s') h^2: bound the factor on the table
        curv = np.abs(np.asarray(self.curvature(g), dtype=float))
        object.__setattr__(self, "_newton_factor", float(np.max(curv) / (2.0 * np.min(k))))
        # a cubic Hermite table of s^-1 on uniform torques seeds Newton to ~1e-12, so one step suffices
        tau_u = np.linspace(0.0, self.torque_max, _INVERSE_NODES)
        g_u = self._newton(tau_u, np.interp(tau_u, self._table_torque, g))
        object.__setattr__(self, "_inverse_table", UniformHermite(tau_u, g_u, 1.0 / self.stiffness(g_u)))

    def validate(self) -> None:
        """Check that the law is finite, odd, strictly increasing and that ``stiffness = d torque``.

        Raises
        ------
        SpringLawError
            From :func:`validate_spring_law`, which does the checks.
        """
        validate_spring_law(self)

    # -- the law ------------------------------------------------------------------------------------
    @abstractmethod
    def torque(self, gamma):
        """Spring torque ``s(gamma)``.

        Parameters
        ----------
        gamma : array-like, shape (...)
            Deflections (rad), normally within ``[-gamma_max, gamma_max]`` (not checked).

        Returns
        -------
        tau : ndarray, shape (...)
            Torques, odd in ``gamma``.
        """

    @abstractmethod
    def stiffness(self, gamma):
        """Spring stiffness ``s'(gamma) = d s / d gamma``.

        Parameters
        ----------
        gamma : array-like, shape (...)
            Deflections (rad).

        Returns
        -------
        k : ndarray, shape (...)
            Stiffnesses, positive and even in ``gamma``.
        """

    def curvature(self, gamma):
        """Second derivative ``s''(gamma)`` (central difference of :meth:`stiffness` by default).

        The default step is ``1e-5 gamma_max``, which balances truncation error (``O(h^2)``) against
        round-off (``O(eps / h)``) for laws of unit scale; subclasses with a closed form override it.

        Parameters
        ----------
        gamma : array-like, shape (...)
            Deflections (rad), as for :meth:`torque`.

        Returns
        -------
        ndarray, shape (...)
            ``s''(gamma)``, odd in ``gamma``.
        """
        gamma = np.asarray(gamma, dtype=float)
        h = 1e-5 * float(self.gamma_max)
        return (self.stiffness(gamma + h) - self.stiffness(gamma - h)) / (2 * h)

    def energy(self, gamma):
        r"""Spring energy ``U(gamma)``, with ``U(0) = 0``.

        .. math:: U(\gamma) = \int_0^\gamma s(t) \, dt

        The default is a 20-point Gauss-Legendre rule, exact for polynomial laws up to degree 39.

        Parameters
        ----------
        gamma : array-like, shape (...)
            Deflections in radians.

        Returns
        -------
        U : ndarray, shape (...)
            Energies, even in ``gamma`` and non-negative.
        """
        gamma = np.asarray(gamma, dtype=float)
        nodes, weights = _gauss_legendre()
        t = gamma[..., None] * nodes
        return gamma * np.sum(self.torque(t) * weights, axis=-1)

    @property
    def torque_max(self) -> float:
        """The largest torque magnitude one spring can hold, ``s(gamma_max)``."""
        return float(self._table_torque[-1])

    @property
    def is_stiffening(self) -> bool:
        """Whether ``s'`` is non-decreasing in ``|gamma|`` on ``[0, gamma_max]`` (sampled check).

        For such laws with zero load the minimum Cartesian stiffness is at zero preload and the
        maximum is on the boundary of the feasible set, which the exact optimiser relies on.

        Returns
        -------
        bool
            From :func:`is_stiffening` on the law's validation samples.

        See Also
        --------
        vsmlab.analysis.exact_path_applies : Where this property is required.
        """
        return self._stiffening

    def inverse(self, tau, *, clip: bool = False):
        """Deflection ``gamma = s^-1(tau)``.

        Computed from a cubic Hermite table of ``s^-1`` followed by safeguarded Newton steps; exact to
        about 1e-13 relative, vectorised.

        Parameters
        ----------
        tau : array-like, shape (...)
            Torques; ``|tau| <= torque_max``.
        clip : bool, optional
            Clip ``|tau|`` to ``torque_max`` instead of raising (for values that overshoot by round-off).

        Returns
        -------
        gamma : ndarray, shape (...)
            Deflections in ``[-gamma_max, gamma_max]`` with ``s(gamma) = tau``.

        Raises
        ------
        SpringLawError
            If ``clip`` is False and some ``tau`` is not finite, or some ``|tau|`` exceeds ``torque_max`` by more
            than a relative 1e-12 (the slack absorbs round-off of torques computed as ``s(gamma_max)``).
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
            Torques, ``|tau| <= torque_max``.

        Returns
        -------
        ndarray, shape (...)
            ``kappa(tau)``, even in ``tau``.

        Raises
        ------
        SpringLawError
            If some ``|tau|`` exceeds ``torque_max`` (see :meth:`inverse`).

        See Also
        --------
        torque_stiffness_table : A fast tabulated ``kappa`` for inner loops.
        """
        return self.stiffness(self.inverse(tau))

    def torque_stiffness_table(self) -> "TorqueStiffnessTable":
        """A fast cubic-Hermite table of ``kappa(tau)`` and ``d kappa / d tau`` (built once, then cached).

        Used by the optimiser's inner search; see :class:`TorqueStiffnessTable` for its accuracy.

        Returns
        -------
        TorqueStiffnessTable
            The same object on every call for this law.
        """
        table = self.__dict__.get("_kappa_table")
        if table is None:
            table = TorqueStiffnessTable(self)
            object.__setattr__(self, "_kappa_table", table)
        return table

    def _inverse_abs(self, a):
        """``s^-1`` for ``0 <= a <= torque_max``: Hermite table, then safeguarded Newton.

        Parameters
        ----------
        a : ndarray, shape (...)
            Torque magnitudes.

        Returns
        -------
        ndarray, shape (...)
            Deflections in ``[0, gamma_max]``.
        """
        return self._newton(a, self._inverse_table(a))

    def _newton(self, a, g):
        """Newton iterations for ``s(g) = a`` from ``g``.

        Iterates until the next error (estimated from the last step and the law's curvature) is below
        ``1e-16 gamma_max``, i.e. below round-off of the deflection, or the step itself is below
        ``1e-15 gamma_max``; at most 50 steps (the estimate makes 1 or 2 the norm).

        Parameters
        ----------
        a : ndarray, shape (...)
            Torque magnitudes, ``0 <= a <= torque_max``.
        g : ndarray, shape (...)
            Starting deflections.

        Returns
        -------
        ndarray, shape (...)
            Deflections, clipped to ``[0, gamma_max]`` after each step.
        """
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
        """Parameters of the law as a plain dict (``kind`` plus the dataclass fields).

        Returns
        -------
        dict
            E.g. ``{"kind": "sine-cubic", "a": 5.0, "b": 1.0, "gamma_max": 3.14...}``; what a mechanism file
            stores for a built-in law.
        """
        out = {"kind": self.kind}
        for f in fields(self):
            out[f.name] = getattr(self, f.name)
        return out

    def describe(self) -> str:
        """One-line human description of the law.

        Returns
        -------
        str
            E.g. ``"sine-cubic(a=5, b=1, gamma_max=3.14159)"``.
        """
        return f"{self.kind}({', '.join(f'{k}={v:g}' for k, v in self.params().items() if k != 'kind')})"

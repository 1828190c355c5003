"""Joint types: passive, series elastic (SEA) and antagonistic variable impedance (VIA).

Sign conventions (SPEC section 1): a spring's deflection is joint coordinate minus motor position,
``gamma = q - m``.  An SEA has one spring: torque ``s(gamma)``, stiffness ``s'(gamma)``.  A VIA has two
antagonistic springs with deflections ``gamma_1 = q - m_1`` and ``gamma_2 = m_2 - q``: net torque
``s(gamma_1) - s(gamma_2)``, stiffness ``s'(gamma_1) + s'(gamma_2)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import JointError
from ._closed_form_springs import paper_spring
from ._spring_law import SpringLaw

__all__ = ["Joint", "Passive", "SEA", "VIA", "joint_from_name", "JOINT_KINDS"]


class Joint:
    """Base class of joint types.

    Attributes
    ----------
    kind : str
        ``"passive"``, ``"sea"`` or ``"via"``.
    actuated : bool
        Whether the joint carries a motor-spring module (contributes a row to ``A``).
    n_springs : int
        Number of springs in the joint (0, 1 or 2).
    symbol : str
        The paper's hat notation in ASCII: ``""``, ``"^"`` or ``"^2"``.
    """

    kind = "joint"
    actuated = False
    n_springs = 0
    symbol = ""

    def torque_capacity(self) -> float:
        """Largest net torque magnitude the joint can hold within the deflection bounds.

        Returns
        -------
        float
            0 for a passive joint, ``s(gamma_max)`` for an SEA, ``2 s(gamma_max)`` for a VIA.
        """
        return 0.0


@dataclass(frozen=True)
class Passive(Joint):
    """An unactuated revolute joint: no torque, zero stiffness.

    It contributes no row to ``A``: only actuated joints are coordinates of the stiffness model.
    """

    kind = "passive"


@dataclass(frozen=True)
class _SprungJoint(Joint):
    """An actuated joint with one spring law (an SEA's spring, both springs of a VIA), checked when built."""

    spring: SpringLaw = field(default_factory=paper_spring)
    actuated = True

    def __post_init__(self):
        """Check that ``spring`` is a :class:`SpringLaw`."""
        if not isinstance(self.spring, SpringLaw):
            raise JointError(f"{type(self).__name__} needs a SpringLaw, got {type(self.spring).__name__}")


@dataclass(frozen=True)
class SEA(_SprungJoint):
    """A series elastic actuator: motor in series with one spring.

    The spring's deflection is ``gamma = q - m`` (joint coordinate minus motor position); the joint holds
    torque ``tau = s(gamma)`` with stiffness ``k = s'(gamma)``, ``|gamma| <= gamma_max``.

    Parameters
    ----------
    spring : SpringLaw, optional
        The spring law (default: the paper's law, :func:`paper_spring`).

    Raises
    ------
    JointError
        If ``spring`` is not a :class:`SpringLaw`.

    See Also
    --------
    VIA : Two antagonistic springs on one joint.
    Leg : Where joints are used.
    """

    kind = "sea"
    n_springs = 1
    symbol = "^"

    def torque(self, gamma):
        """Joint torque ``s(gamma)`` at spring deflections ``gamma`` (rad, any shape; the result has its shape)."""
        return self.spring.torque(gamma)

    def stiffness(self, gamma):
        """Joint stiffness ``s'(gamma)`` at spring deflections ``gamma`` (rad, any shape)."""
        return self.spring.stiffness(gamma)

    def torque_capacity(self) -> float:
        """Largest torque magnitude the joint can hold, ``s(gamma_max)``.

        Returns
        -------
        float
        """
        return self.spring.torque_max


@dataclass(frozen=True)
class VIA(_SprungJoint):
    r"""A variable impedance actuator: two antagonistic SEAs on one joint, both with the same law.

    Deflections ``gamma_1 = q - m_1`` and ``gamma_2 = m_2 - q``; net torque and stiffness

    .. math:: \tau = s(\gamma_1) - s(\gamma_2), \qquad k = s'(\gamma_1) + s'(\gamma_2),

    each ``|gamma_k| <= gamma_max``.  At a given net torque the co-contraction (``gamma_1`` within
    :meth:`cocontraction_interval`) sets the stiffness; at zero torque the springs co-contract,
    ``gamma_1 = gamma_2``.

    Parameters
    ----------
    spring : SpringLaw, optional
        The law of both springs (default: the paper's law, :func:`paper_spring`); a
        :class:`~vsmlab.errors.JointError` if it is not a :class:`SpringLaw`.

    See Also
    --------
    SEA : One spring.
    """

    kind = "via"
    n_springs = 2
    symbol = "^2"

    def torque(self, gamma1, gamma2):
        """Net joint torque ``s(gamma1) - s(gamma2)``.

        Parameters
        ----------
        gamma1, gamma2 : array-like, shape (...)
            Deflections of the first and second spring (rad), broadcast together.

        Returns
        -------
        ndarray, shape (...)
        """
        return self.spring.torque(gamma1) - self.spring.torque(gamma2)

    def stiffness(self, gamma1, gamma2):
        """Joint stiffness ``s'(gamma1) + s'(gamma2)``, with the deflections as in :meth:`torque`."""
        return self.spring.stiffness(gamma1) + self.spring.stiffness(gamma2)

    def torque_capacity(self) -> float:
        """Largest net torque magnitude the joint can hold, ``2 s(gamma_max)``.

        Returns
        -------
        float
        """
        return 2.0 * self.spring.torque_max

    def cocontraction_interval(self, tau):
        """Range of ``gamma1`` that holds net torque ``tau`` with both ``|gamma_k| <= gamma_max``.

        Parameters
        ----------
        tau : array-like, shape (...)
            Net joint torques, ``|tau| <= 2 s(gamma_max)``.

        Returns
        -------
        lo, hi : ndarray, shape (...)
            Smallest and largest ``gamma1``: ``s(gamma1) - tau`` must lie in ``[-s(gamma_max), s(gamma_max)]``,
            so ``lo = s^-1(max(-s(gamma_max), tau - s(gamma_max)))`` and
            ``hi = s^-1(min(s(gamma_max), tau + s(gamma_max)))``.

        See Also
        --------
        antagonist : The matching ``gamma2``.
        """
        tau = np.asarray(tau, dtype=float)
        tmax = self.spring.torque_max
        lo = self.spring.inverse(np.maximum(-tmax, tau - tmax), clip=True)
        hi = self.spring.inverse(np.minimum(tmax, tau + tmax), clip=True)
        return lo, hi

    def antagonist(self, tau, gamma1):
        """Deflection ``gamma2`` of the second spring for net torque ``tau`` and ``gamma1``.

        Parameters
        ----------
        tau : array-like, shape (...)
            Net joint torques.
        gamma1 : array-like, shape (...)
            Deflections of the first spring, within :meth:`cocontraction_interval` of ``tau``.

        Returns
        -------
        gamma2 : ndarray, shape (...)
            ``s^-1(s(gamma1) - tau)``, clipped to ``[-gamma_max, gamma_max]``.
        """
        return self.spring.inverse(self.spring.torque(gamma1) - np.asarray(tau, dtype=float), clip=True)


#: Joint kinds by name, as used in mechanism files.
JOINT_KINDS = {"passive": Passive, "sea": SEA, "via": VIA}


def joint_from_name(kind: str, spring: SpringLaw | None = None) -> Joint:
    """Build a joint from its kind name (``passive``, ``sea``, ``via``) and, if actuated, its spring.

    Parameters
    ----------
    kind : str
        ``"passive"``, ``"sea"`` or ``"via"``; case and surrounding blanks are ignored.
    spring : SpringLaw, optional
        Law of an SEA or VIA (default the paper's); must be None for a passive joint.

    Returns
    -------
    Joint
        A :class:`Passive`, :class:`SEA` or :class:`VIA`.

    Raises
    ------
    JointError
        For an unknown kind, or a spring given to a passive joint.
    """
    key = str(kind).strip().lower()
    if key not in JOINT_KINDS:
        raise JointError(f"unknown joint type {kind!r}; allowed: passive, sea, via")
    if key == "passive":
        if spring is not None:
            raise JointError("a passive joint has no spring")
        return Passive()
    return JOINT_KINDS[key](spring if spring is not None else paper_spring())

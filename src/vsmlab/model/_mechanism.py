"""Legs, platforms and mechanisms as frozen dataclasses; symmetric base layouts; kinematic solutions.

A mechanism is a planar parallel machine of ``n >= 2`` legs meeting at a point end-effector (2 degrees of
freedom, ``x = (x, y)``), or attached to a rigid platform (3 degrees of freedom, ``X = (x, y, phi)``, SPEC
section 12).  Each leg is a 2R chain (base joint at ``base``, proximal link ``r``, elbow, distal link ``l``)
with a passive joint at the end-effector or at its attachment point on the platform.  The actuated
coordinates ``q_a`` are ordered leg by leg, base joint before elbow joint.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import GeometryError, JointError, SolutionError
from ._joints import SEA, VIA, Joint, Passive

__all__ = ["Leg", "Platform", "Mechanism", "ActuatedCoordinate", "symmetric_bases", "radial_attachments", "solutions",
           "parse_solution"]


def _check_length(name: str, value) -> float:
    """``value`` as a float if it is a positive finite number, else a :class:`GeometryError` naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise GeometryError(f"{name}={value!r} is not a number; lengths must be positive finite numbers") from None
    if not math.isfinite(v) or v <= 0.0:
        raise GeometryError(f"{name}={value!r} is not allowed; lengths must be positive finite numbers")
    return v


@dataclass(frozen=True)
class Leg:
    r"""One 2R leg: base joint, proximal link, elbow joint, distal link, passive joint at the end-effector.

    With ``theta`` the absolute angle of the proximal link and ``phi`` the elbow angle relative to it,

    .. math:: x = B + r (\cos\theta, \sin\theta) + l (\cos(\theta + \phi), \sin(\theta + \phi)).

    Parameters
    ----------
    base : sequence of float, shape (2,)
        Position of the base joint ``B_i``; stored as a tuple of two floats.
    r, l : float
        Proximal and distal link lengths, positive and finite.
    base_joint, elbow_joint : Joint, optional
        Joint types: :class:`Passive` (default), :class:`SEA` or :class:`VIA`.

    Raises
    ------
    GeometryError
        If ``base`` is not two finite numbers or a length is not a positive finite number.
    JointError
        If a joint is not a :class:`Joint`.

    See Also
    --------
    Mechanism : Legs that meet at one end-effector.

    Examples
    --------
    >>> from vsmlab import SEA, VIA, Leg
    >>> Leg((0.0, 0.8), 0.5, 0.5, SEA(), SEA()).symbol
    'R^R^R'
    >>> Leg((-0.5, 0.0), 0.5, 0.25, base_joint=VIA()).symbol
    'R^2RR'
    """

    base: tuple
    r: float
    l: float
    base_joint: Joint = field(default_factory=Passive)
    elbow_joint: Joint = field(default_factory=Passive)

    def __post_init__(self):
        """Check and normalise the base, the lengths and the joints (see the class)."""
        try:
            bx, by = (float(v) for v in self.base)
        except (TypeError, ValueError):
            raise GeometryError(f"leg base {self.base!r} must be two numbers [x, y]") from None
        if not (math.isfinite(bx) and math.isfinite(by)):
            raise GeometryError(f"leg base {self.base!r} must be finite")
        object.__setattr__(self, "base", (bx, by))
        object.__setattr__(self, "r", _check_length("r", self.r))
        object.__setattr__(self, "l", _check_length("l", self.l))
        for name in ("base_joint", "elbow_joint"):
            if not isinstance(getattr(self, name), Joint):
                raise JointError(f"{name} must be a Joint (Passive, SEA or VIA), got {getattr(self, name)!r}")

    @property
    def joints(self) -> tuple:
        """The leg's two joints, ``(base_joint, elbow_joint)``."""
        return (self.base_joint, self.elbow_joint)

    @property
    def symbol(self) -> str:
        """The leg in the paper's notation, e.g. ``R^RR`` or ``R^2RR``."""
        return f"R{self.base_joint.symbol}R{self.elbow_joint.symbol}R"


def radial_attachments(bases, radius: float) -> np.ndarray:
    """Attachment points of a platform of radius ``a``, each in the direction of its leg's base.

    ``p_i = a (cos alpha_i, sin alpha_i)`` in the platform frame, ``alpha_i`` the angle of base ``i`` about
    the centroid of the bases (SPEC section 12): for the paper's layouts ``pi`` and ``0`` for two legs and
    ``pi/2 + 2 pi (i - 1) / n`` for three and four, the angles of the bases themselves.

    Parameters
    ----------
    bases : array-like, shape (n, 2)
        Base points ``B_i``.
    radius : float
        Platform radius ``a``, positive and finite.

    Returns
    -------
    ndarray, shape (n, 2)
        ``p_i``; entries below ``1e-15 a`` are exact zeros (``cos(pi/2) = 6e-17``).

    Raises
    ------
    GeometryError
        If ``radius`` is not a positive finite number, or a base coincides with the centroid (no angle).

    Examples
    --------
    >>> import numpy as np
    >>> from vsmlab.model import radial_attachments, symmetric_bases
    >>> print(np.round(radial_attachments(symmetric_bases(4, 0.5), 0.1), 4))
    [[ 0.   0.1]
     [-0.1  0. ]
     [ 0.  -0.1]
     [ 0.1  0. ]]
    """
    a = _check_length("platform radius", radius)
    b = np.asarray(bases, dtype=float)
    d = b - b.mean(axis=0)
    if np.any(np.hypot(d[:, 0], d[:, 1]) < 1e-12):
        raise GeometryError("a base lies at the centroid of the bases, so its attachment angle alpha_i is not "
                            "defined; give the platform's attachment points explicitly")
    alpha = np.arctan2(d[:, 1], d[:, 0])
    p = a * np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
    p[np.abs(p) < 1e-15 * a] = 0.0
    return p


@dataclass(frozen=True)
class Platform:
    r"""A rigid platform with one attachment point per leg (SPEC section 12).

    Leg ``i``'s distal end is attached by a passive revolute joint to the platform point

    .. math:: P_i = (x, y) + R(\phi)\, p_i,

    where ``(x, y, phi)`` is the platform's pose and ``p_i`` the attachment point in the platform frame.
    A platform of radius ``a`` (:meth:`radial`) has ``p_i = a (cos alpha_i, sin alpha_i)``, ``alpha_i`` the
    angle of base ``i``.

    Parameters
    ----------
    attachments : sequence of (float, float)
        ``p_i`` of every leg, in the platform frame; stored as a tuple of float pairs.  They must not all
        coincide (the platform would be a point).
    characteristic_length : float, optional
        The length ``L`` that makes the orientation column of ``A`` commensurate with the positions in the
        condition index, ``A' = A diag(1, 1, 1/L)``; default the platform's :attr:`radius`.

    Raises
    ------
    GeometryError
        For an attachment that is not two finite numbers, attachments that all coincide, or a
        characteristic length that is not a positive finite number.

    Examples
    --------
    >>> from vsmlab.model import Platform
    >>> plat = Platform(((-0.1, 0.0), (0.1, 0.0), (0.0, 0.1)))
    >>> plat.radius, plat.characteristic_length, plat.n
    (0.1, 0.1, 3)
    """

    attachments: tuple
    characteristic_length: float | None = None

    def __post_init__(self):
        """Check and normalise the attachments and the characteristic length (see the class)."""
        pts = []
        try:
            items = list(self.attachments)
        except TypeError:
            raise GeometryError(f"platform attachments {self.attachments!r} must be a list of points [x, y]") from None
        for k, pt in enumerate(items, start=1):
            try:
                px, py = (float(v) for v in pt)
            except (TypeError, ValueError):
                raise GeometryError(f"platform attachment {k} {pt!r} must be two numbers [x, y]") from None
            if not (math.isfinite(px) and math.isfinite(py)):
                raise GeometryError(f"platform attachment {k} {pt!r} must be finite")
            pts.append((px, py))
        if len(pts) < 2:
            raise GeometryError(f"a platform needs an attachment point per leg (at least 2), got {len(pts)}")
        arr = np.array(pts)
        if float(np.max(np.hypot(*(arr - arr[0]).T))) < 1e-12:
            raise GeometryError("the platform's attachment points all coincide; a platform needs at least two "
                                "distinct points (for a point end-effector give no platform)")
        object.__setattr__(self, "attachments", tuple(pts))
        if self.characteristic_length is not None:
            object.__setattr__(self, "characteristic_length",
                               _check_length("characteristic length", self.characteristic_length))
        else:
            object.__setattr__(self, "characteristic_length", self.radius)

    @classmethod
    def radial(cls, bases, radius: float, characteristic_length: float | None = None) -> "Platform":
        """The platform of radius ``a`` whose points face the bases (:func:`radial_attachments`).

        Parameters
        ----------
        bases : array-like, shape (n, 2)
        radius : float
        characteristic_length : float, optional
            Default ``radius``.

        Returns
        -------
        Platform
        """
        return cls(tuple(map(tuple, radial_attachments(bases, radius))), characteristic_length)

    @property
    def points(self) -> np.ndarray:
        """The attachment points ``p_i`` in the platform frame, shape (n, 2)."""
        return np.array(self.attachments, dtype=float)

    @property
    def n(self) -> int:
        """Number of attachment points (one per leg)."""
        return len(self.attachments)

    @property
    def radius(self) -> float:
        """The largest distance ``max_i |p_i|`` of an attachment point from the platform's centre."""
        return float(np.max(np.hypot(*self.points.T)))

    def is_radial(self, bases) -> bool:
        """Whether the points are exactly :func:`radial_attachments` of ``bases`` at :attr:`radius`.

        Parameters
        ----------
        bases : array-like, shape (n, 2)

        Returns
        -------
        bool
        """
        try:
            return bool(np.array_equal(radial_attachments(bases, self.radius), self.points))
        except GeometryError:
            return False

    def mirrored(self) -> "Platform":
        """The platform mirrored about its x-axis (``p_y -> -p_y``), as :meth:`Mechanism.transformed` needs.

        Rotating a whole mechanism carries its platform frame along, so the attachment points in that frame
        stay as they are; mirroring the mechanism mirrors them.

        Returns
        -------
        Platform
        """
        return Platform(tuple((px, -py) for px, py in self.attachments), self.characteristic_length)

@dataclass(frozen=True)
class ActuatedCoordinate:
    """One actuated joint coordinate: which leg, which joint (0 = base, 1 = elbow) and the joint.

    Attributes
    ----------
    leg : int
        Index of the leg, from 0.
    joint_index : int
        0 for the base joint (coordinate ``theta``), 1 for the elbow (coordinate ``phi``).
    joint : Joint
        The actuated joint (:class:`SEA` or :class:`VIA`).
    """

    leg: int
    joint_index: int
    joint: Joint

    @property
    def label(self) -> str:
        """Label of the coordinate, e.g. ``leg1.base`` or ``leg2.elbow`` (legs counted from 1)."""
        return f"leg{self.leg + 1}.{'base' if self.joint_index == 0 else 'elbow'}"


@dataclass(frozen=True)
class Mechanism:
    """A planar parallel mechanism of ``n >= 2`` legs with a point end-effector or a platform.

    The actuated coordinates ``q_a`` (:attr:`actuated`) are ordered leg by leg, base joint before elbow; a
    VIA is one coordinate with two springs.  Their count ``p`` sets the preload space dimension ``p - m``,
    ``m`` (:attr:`dof`) = 2 for a point end-effector and 3 for a platform.

    Parameters
    ----------
    legs : sequence of Leg
        At least two legs, with pairwise different bases (stored as a tuple).
    name : str, optional
        Name used in tables, files and messages (default ``"custom"``).
    platform : Platform or float, optional
        A rigid platform (pose ``(x, y, phi)``, SPEC section 12): a :class:`Platform`, or its radius ``a``
        (:meth:`Platform.radial`, each attachment point in the direction of its leg's base).  ``None`` or
        ``0`` (the default) is the point end-effector of the paper.

    Raises
    ------
    GeometryError
        For fewer than 2 legs, an entry that is not a :class:`Leg`, two bases closer than 1e-12, a platform
        radius that is negative or not finite, or a platform with another number of points than legs.
    JointError
        For fewer actuated joints than degrees of freedom: 2 for a point end-effector, 3 for a platform.

    See Also
    --------
    design : The paper's six mechanisms.
    vsmlab.load_mechanism : A mechanism from a TOML file.
    vsmlab.configure : Kinematics of a mechanism at a batch of poses.
    vsmlab.wssm : Its stiffness variation metric.

    Notes
    -----
    A geometry whose legs can never share a point is accepted; results that need a pose raise
    :class:`~vsmlab.errors.EmptyWorkspaceError` (see :func:`vsmlab.analysis.disjoint_legs`).

    Examples
    --------
    A user-defined 3-leg mechanism: two legs actuated at the base, one at base and elbow (``p = 4``, a
    2-D preload space).

    >>> import vsmlab
    >>> from vsmlab import SEA, Leg, Mechanism
    >>> tripod = Mechanism([Leg((-0.5, 0.0), 0.6, 0.6, SEA()),
    ...                     Leg((0.5, 0.0), 0.6, 0.6, SEA()),
    ...                     Leg((0.0, 0.8), 0.5, 0.5, SEA(), SEA())], name="tripod")
    >>> tripod.symbol, tripod.n_legs, tripod.p, tripod.null_dim
    ('2R^RR+R^R^R', 3, 4, 2)
    >>> tripod.spring_labels
    ('leg1.base', 'leg2.base', 'leg3.base', 'leg3.elbow')
    >>> res = vsmlab.wssm(tripod, (1, 2, 1), resolution=21)
    >>> res.points, round(res.wssm, 4)
    (39, 2.3338)
    """

    legs: tuple
    name: str = "custom"
    platform: Platform | None = None

    def __post_init__(self):
        """Check the legs, bases and platform, and collect the actuated coordinates (see the class)."""
        legs = tuple(self.legs)
        if len(legs) < 2:
            raise GeometryError(f"a mechanism needs at least 2 legs, got {len(legs)}")
        if not all(isinstance(leg, Leg) for leg in legs):
            raise GeometryError("every leg of a Mechanism must be a Leg")
        object.__setattr__(self, "legs", legs)
        bases = np.array([leg.base for leg in legs])
        d = np.linalg.norm(bases[:, None, :] - bases[None, :, :], axis=-1)
        d[np.diag_indices(len(legs))] = np.inf
        if np.min(d) < 1e-12:  # lengths are of order 1: coincident to round-off
            i, j = np.unravel_index(np.argmin(d), d.shape)
            raise GeometryError(f"legs {i + 1} and {j + 1} have the same base {tuple(bases[i])}; bases must differ")
        coords = tuple(
            ActuatedCoordinate(i, j, joint)
            for i, leg in enumerate(legs)
            for j, joint in enumerate(leg.joints)
            if joint.actuated
        )
        object.__setattr__(self, "platform", _as_platform(self.platform, bases))
        if self.platform is not None:
            if self.platform.n != len(legs):
                raise GeometryError(f"the platform has {self.platform.n} attachment points for {len(legs)} legs; "
                                    "give one point per leg")
            if len(coords) < 3:
                raise JointError(
                    f"mechanism {self.name!r} has {len(coords)} actuated coordinate(s); a platform (x, y, phi) "
                    "has 3 degrees of freedom and needs at least 3 (R^2RR+R^RR and 2R^2RR have 2: they cannot "
                    "hold a platform)")
        if len(coords) < 2:
            raise JointError(
                f"mechanism {self.name!r} has {len(coords)} actuated joint(s); a 2-DOF mechanism needs at "
                "least 2 to hold its end-effector")
        object.__setattr__(self, "_coords", coords)

    # -- geometry -----------------------------------------------------------------------------------
    @property
    def n_legs(self) -> int:
        """Number of legs ``n``."""
        return len(self.legs)

    @property
    def bases(self) -> np.ndarray:
        """Base points ``B_i`` of the legs."""
        return np.array([leg.base for leg in self.legs], dtype=float)

    @property
    def r(self) -> np.ndarray:
        """Proximal link lengths ``r_i``."""
        return np.array([leg.r for leg in self.legs], dtype=float)

    @property
    def l(self) -> np.ndarray:
        """Distal link lengths ``l_i``."""
        return np.array([leg.l for leg in self.legs], dtype=float)

    @property
    def centroid(self) -> np.ndarray:
        """Centroid ``c`` of the bases, the centre of the workspace grid."""
        return self.bases.mean(axis=0)

    @property
    def half_width(self) -> float:
        """Half-width ``h = max_i(|B_i - c| + r_i + l_i)`` of the workspace square (SPEC section 7).

        With a platform the legs hold the platform's centre up to ``r_i + l_i + |p_i|`` from their bases, so
        ``h = max_i(|B_i - c| + r_i + l_i + |p_i|)`` (SPEC section 12): the square holds the workspace at
        every orientation.
        """
        reach = np.linalg.norm(self.bases - self.centroid, axis=1) + self.r + self.l
        if self.platform is not None:
            reach = reach + np.hypot(*self.platform.points.T)
        return float(np.max(reach))

    # -- platform -----------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        """Degrees of freedom ``m`` of the end-effector: 2 (a point, ``(x, y)``) or 3 (a platform, ``(x, y, phi)``)."""
        return 2 if self.platform is None else 3

    @property
    def platform_radius(self) -> float:
        """The platform's radius ``a`` (:attr:`Platform.radius`), 0 for a point end-effector."""
        return 0.0 if self.platform is None else self.platform.radius

    @property
    def characteristic_length(self) -> float:
        """The length ``L`` of the condition index of a platform (:attr:`Platform.characteristic_length`).

        1 for a point end-effector, where it plays no part.
        """
        return 1.0 if self.platform is None else self.platform.characteristic_length

    # -- actuation ----------------------------------------------------------------------------------
    @property
    def actuated(self) -> tuple:
        """The actuated coordinates in order (leg by leg, base before elbow)."""
        return self._coords

    @property
    def p(self) -> int:
        """Number of actuated coordinates ``p`` (a VIA counts once)."""
        return len(self._coords)

    @property
    def null_dim(self) -> int:
        """Dimension ``p - m`` of the self-equilibrated preload space (``m`` = :attr:`dof`, 2 or 3)."""
        return self.p - self.dof

    @property
    def n_motors(self) -> int:
        """Number of motor-spring modules (a VIA counts twice)."""
        return sum(c.joint.n_springs for c in self._coords)

    @property
    def has_via(self) -> bool:
        """Whether any actuated joint is a VIA."""
        return any(isinstance(c.joint, VIA) for c in self._coords)

    @property
    def spring_labels(self) -> tuple:
        """One label per spring, in the order of deflection arrays (a VIA gives ``.1`` and ``.2``)."""
        out = []
        for c in self._coords:
            if isinstance(c.joint, VIA):
                out += [c.label + ".1", c.label + ".2"]
            else:
                out.append(c.label)
        return tuple(out)

    @property
    def symbol(self) -> str:
        """The mechanism in the paper's notation with grouped equal legs, e.g. ``2R^R^R`` or ``R^2RR+R^RR``.

        Consecutive legs with the same joints are grouped (``3R^RR``); the link lengths are not part of it.
        """
        groups = []
        for sym, it in itertools.groupby(leg.symbol for leg in self.legs):
            k = len(list(it))
            groups.append(f"{k}{sym}" if k > 1 else sym)
        return "+".join(groups)

    def solutions(self) -> list:
        """All ``2^n`` kinematic solutions in the paper's order (see :func:`solutions`).

        Returns
        -------
        list of tuple of int
        """
        return solutions(self.n_legs)

    def replace_springs(self, spring) -> "Mechanism":
        """The same mechanism with every SEA and VIA spring replaced by ``spring``.

        Parameters
        ----------
        spring : SpringLaw
            The new law of every spring.

        Returns
        -------
        Mechanism
            Same legs, joint kinds and name.

        Raises
        ------
        JointError
            If ``spring`` is not a :class:`SpringLaw`.
        """
        def swap(j):
            return type(j)(spring) if isinstance(j, (SEA, VIA)) else j
        legs = tuple(Leg(leg.base, leg.r, leg.l, swap(leg.base_joint), swap(leg.elbow_joint)) for leg in self.legs)
        return Mechanism(legs, self.name, self.platform)

    def transformed(self, rotation: float = 0.0, mirror: bool = False) -> "Mechanism":
        """The mechanism with its bases rotated about the origin, optionally mirrored first.

        Parameters
        ----------
        rotation : float, optional
            Counter-clockwise rotation of the bases about the origin (rad).
        mirror : bool, optional
            Mirror the bases about the x-axis (``y -> -y``) before rotating.

        Returns
        -------
        Mechanism
            Same links, joints and name; only the bases move.  Mirroring swaps the roles of the elbow
            solutions 1 and 2.  A platform's attachment points are in its own frame, which turns with the
            mechanism (a pose ``(x, y, phi)`` becomes ``(R (x, y), phi + rotation)``), so they stay; mirroring
            mirrors them.
        """
        c, s = math.cos(rotation), math.sin(rotation)
        legs = []
        for leg in self.legs:
            bx, by = leg.base
            if mirror:
                by = -by
            legs.append(Leg((c * bx - s * by, s * bx + c * by), leg.r, leg.l, leg.base_joint, leg.elbow_joint))
        platform = self.platform.mirrored() if (self.platform is not None and mirror) else self.platform
        return Mechanism(tuple(legs), self.name, platform)

    def with_platform(self, platform=None, *, characteristic_length: float | None = None) -> "Mechanism":
        """The same legs with another platform, or another characteristic length.

        Parameters
        ----------
        platform : Platform or float, optional
            As for :class:`Mechanism`; default the mechanism's own.
        characteristic_length : float, optional
            The length ``L`` of the condition index (default: the platform's own, its radius unless set).

        Returns
        -------
        Mechanism

        Raises
        ------
        GeometryError
            If ``characteristic_length`` is given without a platform, or is not a positive finite number.
        """
        plat = _as_platform(self.platform if platform is None else platform, self.bases)
        if characteristic_length is not None:
            if plat is None:
                raise GeometryError("a characteristic length applies to a platform only; this mechanism has a "
                                    "point end-effector (give a platform radius too)")
            plat = Platform(plat.attachments, characteristic_length)
        return Mechanism(self.legs, self.name, plat)


def _as_platform(platform, bases):
    """A :class:`Platform` from a platform, a radius (0 or None: no platform) or raise GeometryError."""
    if platform is None or isinstance(platform, Platform):
        return platform
    if isinstance(platform, bool):
        raise GeometryError(f"platform={platform!r} must be a Platform or a radius (a number >= 0)")
    try:
        a = float(platform)
    except (TypeError, ValueError):
        raise GeometryError(f"platform={platform!r} must be a Platform or a radius (a number >= 0)") from None
    if not math.isfinite(a) or a < 0:
        raise GeometryError(f"platform radius {platform!r} is not allowed; it must be a finite number >= 0 "
                            "(0: a point end-effector)")
    return None if a == 0.0 else Platform.radial(bases, a)


def symmetric_bases(n: int, e: float, first_angle: float | None = None) -> np.ndarray:
    """Bases equally spaced on a circle of radius ``e`` about the origin (the paper's Fig. 3).

    Parameters
    ----------
    n : int
        Number of legs, ``n >= 2``.
    e : float
        Circle radius, positive.
    first_angle : float, optional
        Angle ``a_1`` of leg 1; default ``pi`` for ``n = 2`` and ``pi/2`` otherwise (SPEC section 1).

    Returns
    -------
    bases : ndarray, shape (n, 2)
        ``B_i = e (cos a_i, sin a_i)``, ``a_i = a_1 + 2 pi (i - 1) / n``, counter-clockwise.

    Raises
    ------
    GeometryError
        If ``n`` is not an integer >= 2 or ``e`` is not a positive finite number.

    Examples
    --------
    >>> import numpy as np
    >>> from vsmlab import symmetric_bases
    >>> print(np.round(symmetric_bases(4, 0.5), 4))
    [[ 0.   0.5]
     [-0.5  0. ]
     [ 0.  -0.5]
     [ 0.5  0. ]]
    """
    if int(n) != n or n < 2:
        raise GeometryError(f"number of legs n={n!r} must be an integer >= 2")
    e = _check_length("e", e)
    a1 = (math.pi if n == 2 else math.pi / 2) if first_angle is None else float(first_angle)
    a = a1 + 2.0 * math.pi * np.arange(n) / n
    b = e * np.stack([np.cos(a), np.sin(a)], axis=-1)
    b[np.abs(b) < 1e-15 * e] = 0.0  # exact zeros where the layout has them (cos(pi/2) = 6e-17 etc.)
    return b


def solutions(n_legs: int) -> list:
    """The ``2^n`` kinematic solutions ``(s_1, ..., s_n)``, ``s_i in {1, 2}``, ``s_1`` varying fastest.

    This is the column order of the paper's Table 1: ``(1,1), (2,1), (1,2), (2,2)`` for two legs.

    Parameters
    ----------
    n_legs : int
        Number of legs ``n``.

    Returns
    -------
    list of tuple of int
        ``2^n`` tuples of length ``n``; ``s_i = 1`` is the elbow with ``sin phi_i >= 0``.

    Examples
    --------
    >>> from vsmlab import solutions
    >>> solutions(2)
    [(1, 1), (2, 1), (1, 2), (2, 2)]
    """
    return [tuple(1 + ((k >> i) & 1) for i in range(n_legs)) for k in range(2**n_legs)]


#: What a solution written as text may look like, for error messages: every form vsmlab writes or reads.
SOLUTION_FORMS = "1-2-1 (also 1,2,1, 121, [1, 2, 1] or 1 2 1)"

_BRACKETS = {"[": "]", "(": ")"}
_SEPARATORS = re.compile(r"\s*[,-]\s*|\s+")


def _solution_parts(text: str) -> list:
    """The entries of a solution written as text, not yet checked: ``1-2-1``, ``1,2,1``, ``121``, ``[1, 2, 1]``.

    Surrounding blanks and one pair of brackets (``[...]`` or ``(...)``) are dropped; entries are separated by
    commas, dashes or blanks (each with optional blanks around it); a run of digits without any separator is
    one entry per digit (the compact form ``121``).
    """
    inner = text.strip()
    if inner[:1] in _BRACKETS and inner[-1:] == _BRACKETS[inner[:1]]:
        inner = inner[1:-1].strip()
    if inner == "":
        return []
    if inner.isdigit():
        return list(inner)
    return _SEPARATORS.split(inner)


def parse_solution(solution, n_legs: int) -> tuple:
    """Validate a kinematic solution for a mechanism of ``n_legs`` legs, from a sequence or from text.

    Every form that vsmlab writes is read back: ``"1-2-1"`` (the canonical text form, see
    :func:`vsmlab._shared.solution_text`), ``"1,2,1"``, ``"121"``, ``"[1, 2, 1]"``, ``"[1,2,1]"`` and
    ``"1 2 1"``, with surrounding blanks.

    Parameters
    ----------
    solution : sequence of int or str
        Elbow solution of each leg, 1 or 2, leg 1 first.  A string separates entries by commas, dashes or
        blanks, or has one digit per leg; it may be in brackets.  Integral floats (``2.0``) are accepted in a
        sequence, booleans are not.
    n_legs : int
        Number of legs of the mechanism.

    Returns
    -------
    tuple of int
        Length ``n_legs``.

    Raises
    ------
    SolutionError
        If ``solution`` is not a sequence, the length is not ``n_legs`` or an entry is not 1 or 2.  The
        message is one line and says which forms are allowed.

    Examples
    --------
    >>> from vsmlab.model import parse_solution
    >>> parse_solution("1,2,1", 3), parse_solution([2, 2], 2)
    ((1, 2, 1), (2, 2))
    >>> parse_solution("1-2-1", 3) == parse_solution("121", 3) == parse_solution(" [1, 2, 1] ", 3)
    True
    """
    if isinstance(solution, str):
        parts = _solution_parts(solution)
    else:
        try:
            parts = list(solution)
        except TypeError:
            raise SolutionError(f"solution {solution!r} must be a sequence of 1s and 2s, e.g. "
                                f"{SOLUTION_FORMS}") from None
    out = []
    for p in parts:
        what = ("has an empty entry (two separators in a row, or one at an end)" if isinstance(p, str) and p == ""
                else f"entry {p!r} must be 1 or 2 (elbow solution of a leg)")
        bad = SolutionError(f"solution {solution!r}: {what}; write a solution as {SOLUTION_FORMS}")
        if isinstance(p, (bool, np.bool_)):
            raise bad
        try:
            v = int(p)
            ok = float(p) == v
        except (TypeError, ValueError):
            ok = False
        if not ok or v not in (1, 2):
            raise bad
        out.append(v)
    if len(out) != n_legs:
        raise SolutionError(
            f"solution {solution!r} has {len(out)} entries; this mechanism has {n_legs} legs, so it needs "
            f"{n_legs} entries of 1 or 2, e.g. {'-'.join(['1'] * n_legs)}")
    return tuple(out)

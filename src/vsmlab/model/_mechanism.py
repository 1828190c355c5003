"""Legs and mechanisms as frozen dataclasses; symmetric base layouts; kinematic solutions.

A mechanism is a planar parallel machine of ``n >= 2`` legs meeting at a point end-effector.  Each leg is a
2R chain (base joint at ``base``, proximal link ``r``, elbow, distal link ``l``) with a passive joint at the
end-effector.  The actuated coordinates ``q_a`` are ordered leg by leg, base joint before elbow joint.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import GeometryError, JointError, SolutionError
from ._joints import SEA, VIA, Joint, Passive

__all__ = ["Leg", "Mechanism", "ActuatedCoordinate", "symmetric_bases", "solutions", "parse_solution"]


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
    """A planar parallel mechanism of ``n >= 2`` legs with a point end-effector.

    The actuated coordinates ``q_a`` (:attr:`actuated`) are ordered leg by leg, base joint before elbow; a
    VIA is one coordinate with two springs.  Their count ``p`` sets the preload space dimension ``p - 2``.

    Parameters
    ----------
    legs : sequence of Leg
        At least two legs, with pairwise different bases (stored as a tuple).
    name : str, optional
        Name used in tables, files and messages (default ``"custom"``).

    Raises
    ------
    GeometryError
        For fewer than 2 legs, an entry that is not a :class:`Leg`, or two bases closer than 1e-12.
    JointError
        For fewer than 2 actuated joints (the end-effector has 2 degrees of freedom).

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

    def __post_init__(self):
        """Check the legs and bases, and collect the actuated coordinates (see the class)."""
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
        """Half-width ``h = max_i(|B_i - c| + r_i + l_i)`` of the workspace square (SPEC section 7)."""
        return float(np.max(np.linalg.norm(self.bases - self.centroid, axis=1) + self.r + self.l))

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
        """Dimension ``p - 2`` of the self-equilibrated preload space."""
        return self.p - 2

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
        return Mechanism(legs, self.name)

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
            solutions 1 and 2.
        """
        c, s = math.cos(rotation), math.sin(rotation)
        legs = []
        for leg in self.legs:
            bx, by = leg.base
            if mirror:
                by = -by
            legs.append(Leg((c * bx - s * by, s * bx + c * by), leg.r, leg.l, leg.base_joint, leg.elbow_joint))
        return Mechanism(tuple(legs), self.name)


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

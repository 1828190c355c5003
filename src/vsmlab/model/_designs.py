"""The six planar 2-DOF designs of the paper, by id (SPEC section 1), and their platform variants.

Ids are ASCII: ``^`` is the paper's hat (actuated joint) and ``^2`` a joint with two antagonistic springs
(VIA).  All legs of a paper design share ``r`` and ``l``; bases lie on a circle of radius ``e``.  A design
with ``platform=a`` attaches its legs to a platform of radius ``a`` (SPEC section 12): a 3-DOF mechanism.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from .._constants import DEFAULT_GEOMETRY, DEFAULT_RESOLUTION, DESIGN_IDS, PAPER_GEOMETRIES
from ..errors import GeometryError, JointError, UnknownDesignError
from ._joints import SEA, VIA, Passive
from ._mechanism import Leg, Mechanism, symmetric_bases
from ._closed_form_springs import paper_spring
from ._spring_law import SpringLaw

__all__ = ["DEFAULT_GEOMETRY", "DEFAULT_RESOLUTION", "DESIGN_IDS", "DESIGN_ALIASES", "DesignInfo", "DESIGNS", "design",
           "design_info", "PAPER_GEOMETRIES"]


@dataclass(frozen=True)
class DesignInfo:
    r"""Description of a paper design: id, LaTeX name, joint kinds per leg, and the paper's group.

    Attributes
    ----------
    id : str
        ASCII id, one of :data:`DESIGN_IDS` (``^`` is the paper's hat, ``^2`` a VIA).
    latex : str
        The name in LaTeX math, e.g. ``$2\hat{R}^2RR$``, for figures.
    legs : tuple of (str, str)
        Per leg, the kinds of base and elbow joint: ``"passive"``, ``"sea"`` or ``"via"``.
    group : str
        The paper's grouping of designs: ``"VIA in the base"``, ``"activated passive joints"`` or
        ``"additional legs"``.
    """

    id: str
    latex: str
    legs: tuple  # per leg: (base kind, elbow kind)
    group: str

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.legs)

    @property
    def p(self) -> int:
        """Number of actuated coordinates (a VIA counts once)."""
        return sum(k != "passive" for leg in self.legs for k in leg)

    @property
    def n_motors(self) -> int:
        """Number of motors (a VIA counts twice)."""
        return sum({"passive": 0, "sea": 1, "via": 2}[k] for leg in self.legs for k in leg)


#: The paper's six designs by id, in the paper's row order (SPEC section 1; the ids are
#: :data:`DESIGN_IDS`, defined in :mod:`vsmlab._constants`).
DESIGNS = {
    d.id: d
    for d in (
        DesignInfo("R^2RR+R^RR", r"$\hat{R}^2RR+\hat{R}RR$", (("via", "passive"), ("sea", "passive")), "VIA in the base"),
        DesignInfo("2R^2RR", r"$2\hat{R}^2RR$", (("via", "passive"), ("via", "passive")), "VIA in the base"),
        DesignInfo("R^R^R+R^RR", r"$\hat{R}\hat{R}R+\hat{R}RR$", (("sea", "sea"), ("sea", "passive")), "activated passive joints"),
        DesignInfo("2R^R^R", r"$2\hat{R}\hat{R}R$", (("sea", "sea"), ("sea", "sea")), "activated passive joints"),
        DesignInfo("3R^RR", r"$3\hat{R}RR$", (("sea", "passive"),) * 3, "additional legs"),
        DesignInfo("4R^RR", r"$4\hat{R}RR$", (("sea", "passive"),) * 4, "additional legs"),
    )
}

if tuple(DESIGNS) != DESIGN_IDS:  # pragma: no cover - a guard for whoever edits one list and not the other
    raise ImportError(f"vsmlab.model.DESIGNS {tuple(DESIGNS)} and vsmlab._constants.DESIGN_IDS {DESIGN_IDS} differ")

# DESIGN_IDS, PAPER_GEOMETRIES, DEFAULT_GEOMETRY and DEFAULT_RESOLUTION are defined in vsmlab._constants (free
# of NumPy, so that the command line starts fast) and re-exported here and by vsmlab.model.

#: The file-name spelling of each id, ``h`` for the hat ``^`` (``4RhRR``, as in ``examples/``): accepted as an
#: alias of the id everywhere an id is read.
DESIGN_ALIASES = {i.replace("^", "h"): i for i in DESIGN_IDS}


def _normalised_id(text: str) -> str:
    """An id as compared for suggestions: blanks removed, upper case, ``H`` (the file-name hat) as ``^``."""
    return "".join(str(text).split()).upper().replace("H", "^")


def _suggestion(text: str):
    """The id closest to ``text`` (difflib on :func:`_normalised_id`), or None when none is close."""
    import difflib  # here: only a mistyped id needs it (imported at start-up it costs every command)

    key = _normalised_id(text)
    by_key = {_normalised_id(i): i for i in DESIGN_IDS}
    if key in by_key:
        return by_key[key]
    close = difflib.get_close_matches(key, list(by_key), n=1, cutoff=0.6)
    return by_key[close[0]] if close else None


def design_info(design_id: str) -> DesignInfo:
    """The :class:`DesignInfo` of a paper design.

    Parameters
    ----------
    design_id : str
        One of :data:`DESIGN_IDS`, or its file-name spelling with ``h`` for ``^`` (``4RhRR``,
        :data:`DESIGN_ALIASES`); surrounding blanks are ignored.

    Returns
    -------
    DesignInfo

    Raises
    ------
    UnknownDesignError
        For any other id.  The message (one line) suggests the closest id when there is one (``4RRR``,
        ``4r^rr``: "did you mean 4R^RR?") and lists the allowed ids.

    Examples
    --------
    >>> from vsmlab.model import design_info
    >>> info = design_info("2R^2RR")
    >>> info.n_legs, info.p, info.n_motors, info.group
    (2, 2, 4, 'VIA in the base')
    """
    key = str(design_id).strip()
    key = DESIGN_ALIASES.get(key, key)
    if key not in DESIGNS:
        close = _suggestion(design_id)
        hint = f" (did you mean {close}?)" if close else ""
        raise UnknownDesignError(f"unknown design {design_id!r}{hint}; allowed: {', '.join(DESIGN_IDS)} "
                                 "(or with h for ^, e.g. 4RhRR)")
    return DESIGNS[key]


#: The default law of :func:`design`, built (and so validated and tabulated) once per process by
#: :func:`_default_spring`: a law is a frozen value (its parameters and the tables its construction derives from
#: them), so every design may share one instead of each building the same again (some 3 ms each).
_DEFAULT_SPRING: list = []
_DEFAULT_SPRING_LOCK = threading.Lock()


def _default_spring() -> SpringLaw:
    """:func:`~vsmlab.model.paper_spring`, built on the first call and the same object after."""
    with _DEFAULT_SPRING_LOCK:
        if not _DEFAULT_SPRING:
            _DEFAULT_SPRING.append(paper_spring())
        return _DEFAULT_SPRING[0]


def design(design_id: str, r: float = DEFAULT_GEOMETRY[0], l: float = DEFAULT_GEOMETRY[1],
           e: float = DEFAULT_GEOMETRY[2],
           spring: SpringLaw | None = None, *, platform: float = 0.0,
           characteristic_length: float | None = None) -> Mechanism:
    """Build one of the paper's six designs, with a point end-effector or a platform.

    Parameters
    ----------
    design_id : str
        One of :data:`DESIGN_IDS`: ``"R^2RR+R^RR"``, ``"2R^2RR"``, ``"R^R^R+R^RR"``, ``"2R^R^R"``,
        ``"3R^RR"``, ``"4R^RR"`` (or the file-name spelling with ``h`` for ``^``, ``"4RhRR"``).
    r, l : float, optional
        Proximal and distal link lengths of every leg (default: the paper's geometry A, ``r = 0.5``,
        ``l = 0.25``; geometry B is ``r = l = 0.4``, see :data:`PAPER_GEOMETRIES`).
    e : float, optional
        Radius of the base circle (default 0.5: lengths are normalised to the circle's diameter).
    spring : SpringLaw, optional
        Law of every spring (default :func:`~vsmlab.model.paper_spring`, one law object shared by every
        design built without a law: laws are frozen values).
    platform : float, optional
        Radius ``a`` of a platform (SPEC section 12): leg ``i`` is attached at
        ``P_i = (x, y) + a (cos(alpha_i + phi), sin(alpha_i + phi))``, ``alpha_i`` the angle of base ``i``.
        0 (the default) is the paper's point end-effector.
    characteristic_length : float, optional
        The length ``L`` of the platform's condition index, ``A' = A diag(1, 1, 1/L)`` (default ``a``).

    Returns
    -------
    Mechanism
        Named ``design_id``, with bases from :func:`symmetric_bases` (leg 1 at ``(-e, 0)`` for two legs,
        at ``(0, e)`` for three or four).

    Raises
    ------
    UnknownDesignError
        For an id not in :data:`DESIGN_IDS` (nor its ``h`` spelling); the message suggests the closest id.
    GeometryError
        For a length or radius that is not a positive finite number, a negative platform radius, or a
        characteristic length without a platform.
    JointError
        For a platform on a design with fewer than 3 actuated coordinates (``R^2RR+R^RR``, ``2R^2RR``).

    See Also
    --------
    Mechanism : A mechanism of your own.
    vsmlab.configure : Kinematics at a batch of poses.
    vsmlab.wssm : The stiffness variation metric of one kinematic solution.

    Notes
    -----
    A geometry whose legs can never share a point (e.g. ``r + l < e`` for two legs) is *built*: tables and
    sweeps over geometry then give null cells instead of failing.  Every result that needs a pose raises
    :class:`~vsmlab.errors.EmptyWorkspaceError` saying which legs cannot meet
    (:func:`vsmlab.analysis.disjoint_legs`, ``configure(..., strict=True)``,
    :meth:`vsmlab.analysis.Workspace.require_points`).

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> mech = vsmlab.design("3R^RR")
    >>> mech.n_legs, mech.p, mech.n_motors, mech.null_dim
    (3, 3, 3, 1)
    >>> print(np.round(mech.bases, 4))
    [[ 0.     0.5  ]
     [-0.433 -0.25 ]
     [ 0.433 -0.25 ]]
    >>> via = vsmlab.design("R^2RR+R^RR", r=0.4, l=0.4)  # geometry B
    >>> via.spring_labels
    ('leg1.base.1', 'leg1.base.2', 'leg2.base')

    A 4-RRR with a platform of radius 0.1: three degrees of freedom, a 1-D preload space.

    >>> plat = vsmlab.design("4R^RR", platform=0.1)
    >>> plat.dof, plat.null_dim, plat.platform_radius
    (3, 1, 0.1)
    """
    info = design_info(design_id)
    spring = _default_spring() if spring is None else spring
    make = {"passive": lambda: Passive(), "sea": lambda: SEA(spring), "via": lambda: VIA(spring)}
    bases = symmetric_bases(info.n_legs, e)
    legs = tuple(
        Leg(tuple(b), r, l, make[bk](), make[ek]())
        for b, (bk, ek) in zip(bases, info.legs)
    )
    if isinstance(platform, bool):
        raise GeometryError(f"platform={platform!r} must be a radius, a number >= 0")
    if info.p < 3 and platform not in (0, 0.0, None):
        raise JointError(f"design {info.id} has {info.p} actuated coordinates and cannot hold a platform, which "
                         "has 3 degrees of freedom (x, y, phi); platform designs: "
                         f"{', '.join(d.id for d in DESIGNS.values() if d.p >= 3)}")
    mech = Mechanism(legs, name=info.id, platform=platform or None)
    if characteristic_length is not None:
        mech = mech.with_platform(characteristic_length=characteristic_length)
    return mech

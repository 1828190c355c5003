"""The six planar 2-DOF designs of the paper, by id (SPEC section 1).

Ids are ASCII: ``^`` is the paper's hat (actuated joint) and ``^2`` a joint with two antagonistic springs
(VIA).  All legs of a paper design share ``r`` and ``l``; bases lie on a circle of radius ``e``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import UnknownDesignError
from ._joints import SEA, VIA, Passive
from ._mechanism import Leg, Mechanism, symmetric_bases
from ._springs import SpringLaw, paper_spring

__all__ = ["DESIGN_IDS", "DesignInfo", "DESIGNS", "design", "design_info", "PAPER_GEOMETRIES"]


@dataclass(frozen=True)
class DesignInfo:
    """Description of a paper design: id, LaTeX name, joint kinds per leg, and the paper's group."""

    id: str
    latex: str
    legs: tuple  # per leg: (base kind, elbow kind)
    group: str

    @property
    def n_legs(self) -> int:
        return len(self.legs)

    @property
    def p(self) -> int:
        return sum(k != "passive" for leg in self.legs for k in leg)

    @property
    def n_motors(self) -> int:
        return sum({"passive": 0, "sea": 1, "via": 2}[k] for leg in self.legs for k in leg)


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

#: The six design ids in the paper's row order.
DESIGN_IDS = tuple(DESIGNS)

#: The two geometries of the paper's Table 1: name -> (r, l, e).
PAPER_GEOMETRIES = {"A": (0.5, 0.25, 0.5), "B": (0.4, 0.4, 0.5)}


def design_info(design_id: str) -> DesignInfo:
    """The :class:`DesignInfo` of a paper design.

    Raises
    ------
    UnknownDesignError
        For an id that is not one of :data:`DESIGN_IDS`.
    """
    key = str(design_id).strip()
    if key not in DESIGNS:
        raise UnknownDesignError(f"unknown design {design_id!r}; allowed: {', '.join(DESIGN_IDS)}")
    return DESIGNS[key]


def design(design_id: str, r: float = 0.5, l: float = 0.25, e: float = 0.5,
           spring: SpringLaw | None = None) -> Mechanism:
    """Build one of the paper's six designs.

    Parameters
    ----------
    design_id : str
        One of :data:`DESIGN_IDS`.
    r, l : float, optional
        Proximal and distal link lengths of every leg (default: the paper's geometry A).
    e : float, optional
        Radius of the base circle.
    spring : SpringLaw, optional
        Law of every spring (default :func:`~vsmlab.springs.paper_spring`).

    Returns
    -------
    Mechanism

    Raises
    ------
    UnknownDesignError
        For an id not in :data:`DESIGN_IDS`.
    GeometryError
        For a length or radius that is not a positive finite number.

    Notes
    -----
    A geometry whose legs can never share a point (e.g. ``r + l < e`` for two legs) is *built*: tables and
    sweeps over geometry then give null cells instead of failing.  Every result that needs a pose raises
    :class:`~vsmlab.errors.EmptyWorkspaceError` saying which legs cannot meet
    (:func:`vsmlab.kinematics.disjoint_legs`, ``configure(..., strict=True)``,
    :meth:`vsmlab.workspace.Workspace.require_points`).
    """
    info = design_info(design_id)
    spring = paper_spring() if spring is None else spring
    make = {"passive": lambda: Passive(), "sea": lambda: SEA(spring), "via": lambda: VIA(spring)}
    bases = symmetric_bases(info.n_legs, e)
    legs = tuple(
        Leg(tuple(b), r, l, make[bk](), make[ek]())
        for b, (bk, ek) in zip(bases, info.legs)
    )
    return Mechanism(legs, name=info.id)

"""The names and defaults every layer shares, defined once and free of dependencies.

This module sits at the bottom of the package, beside :mod:`vsmlab._shared` and :mod:`vsmlab.errors`: it
imports nothing (no NumPy), so that the command line can build its parser, and answer ``--help`` and
``--version``, without importing the numerical code.  The subpackages re-export these names from their
facades (:data:`vsmlab.model.DESIGN_IDS`, :data:`vsmlab.analysis.PRELOAD_SPACES`, ...); this is their one
definition.
"""

from collections import namedtuple  # already imported by argparse (via functools): free for the parser

__all__ = ["POINT_CLASSES", "DESIGN_IDS", "PAPER_GEOMETRIES", "DEFAULT_GEOMETRY", "DEFAULT_RESOLUTION", "PRELOAD_SPACES",
           "MAP_QUANTITIES", "CONTROL_MAP_QUANTITIES", "PLATFORM_MAP_QUANTITIES", "MapQuantity", "QUANTITY_REGISTRY",
           "DIRECTION_QUANTITIES"]

#: The paper's six design ids in its row order (SPEC section 1): ``^`` is the paper's hat (an actuated
#: joint), ``^2`` a joint with two antagonistic springs (a VIA).  :data:`vsmlab.model.DESIGNS` describes them.
DESIGN_IDS = ("R^2RR+R^RR", "2R^2RR", "R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR")

#: The two geometries of the paper's Table 1: name -> (r, l, e).
PAPER_GEOMETRIES = {"A": (0.5, 0.25, 0.5), "B": (0.4, 0.4, 0.5)}

#: The geometry ``(r, l, e)`` of a design when none is given, everywhere: the paper's geometry A.
DEFAULT_GEOMETRY = PAPER_GEOMETRIES["A"]

#: Workspace grid points per axis when none is given, as in the paper's tables (SPEC section 7).
DEFAULT_RESOLUTION = 201

#: The preload spaces by name: ``consistent`` (``ker(A^T)``, the default) and ``paper`` (``ker(J)``).
PRELOAD_SPACES = ("consistent", "paper")

class MapQuantity(namedtuple("MapQuantity", "name group label text unit direction two_dof",
                             defaults=("", False, False))):
    """The plain facts of one map quantity, declared once in :data:`QUANTITY_REGISTRY`.

    How a quantity is computed (which analysis function, which field of its result) is bound in
    :mod:`vsmlab.analysis` (``map_quantity`` reads the binding); everything here is plain text and flags, so
    that the command line's parser can read it without importing NumPy.

    Attributes
    ----------
    name : str
        The name on the command line, in files and on the explorer's menu (``"sv"``, ``"kdir-range"``, ...).
    group : {"stiffness", "control", "platform"}
        ``stiffness``: from the certified range of ``ln det K_x`` (:data:`MAP_QUANTITIES`); ``control``: a span
        over the preload of stiffness control (:data:`CONTROL_MAP_QUANTITIES`); ``platform``: of a platform's
        orientations (:data:`PLATFORM_MAP_QUANTITIES`).
    label : str
        The colour-bar label (Matplotlib mathtext).
    text : str
        The same in plain text, for the explorer's menu and colour bar (the page has no LaTeX).
    unit : str, optional
        The unit, in the spring law's units (SPEC section 10, "Units"); ``""`` (the default) for a dimensionless
        quantity.
    direction : bool, optional
        Whether the quantity needs a direction ``d`` (degrees from the x axis); default False.
    two_dof : bool, optional
        Whether it is defined for 2-DOF mechanisms (a point end-effector) only; default False.
    """

    __slots__ = ()


_LNDET_UNIT = "ln of (force/length)^m"  # ln det of an m x m stiffness matrix
_STIFFNESS_UNIT = "force/length"


#: Every map quantity, declared once, by name, in the order of ``vsmlab map --quantity``'s choices.  The
#: tuples below and the label tables of :mod:`vsmlab.analysis` and :mod:`vsmlab.explore` are views of it.
QUANTITY_REGISTRY = {q.name: q for q in (
    MapQuantity("lndet-min", "stiffness", r"minimised $\ln\det K_x$", "min ln det K_x", unit=_LNDET_UNIT),
    MapQuantity("lndet-max", "stiffness", r"maximised $\ln\det K_x$", "max ln det K_x", unit=_LNDET_UNIT),
    MapQuantity("sv", "stiffness", r"stiffness variation $sv = \ln\det K_{x,\max} - \ln\det K_{x,\min}$",
                "sv = ln det K_max - ln det K_min"),
    MapQuantity("condition", "stiffness", r"condition index $1/\mathrm{cond}(A^T A)$",
                "condition index 1/cond(A^T A)"),
    MapQuantity("kdir-range", "control",
                r"span of $k_d = d^T K_x d$ over the preload ($k_{d,\max} - k_{d,\min}$)",
                "span of k_d = d^T K_x d over the preload", unit=_STIFFNESS_UNIT, direction=True),
    MapQuantity("lambda-min-range", "control", r"span of $\lambda_{\min}(K_x)$ over the preload",
                "span of lambda_min(K_x) over the preload", unit=_STIFFNESS_UNIT),
    MapQuantity("lambda-max-range", "control", r"span of $\lambda_{\max}(K_x)$ over the preload",
                "span of lambda_max(K_x) over the preload", unit=_STIFFNESS_UNIT),
    MapQuantity("anisotropy-range", "control",
                r"span of the anisotropy $\lambda_{\max} / \lambda_{\min}$ over the preload",
                "span of lambda_max/lambda_min over the preload"),
    MapQuantity("orientation-range", "platform", r"span of the reachable orientations $\varphi$ (degrees)",
                "span of the reachable orientations phi", unit="deg"),
)}

#: Per-point quantities that maps show: minimised / maximised ``ln det K_x``, ``sv``, condition index.
MAP_QUANTITIES = tuple(q.name for q in QUANTITY_REGISTRY.values() if q.group == "stiffness")

#: Per-point quantities of stiffness control that maps also show: the span (max - min over the preload) of
#: ``k_d = d^T K_x d`` along a direction, of either eigenvalue of ``K_x`` and of the anisotropy (issue 12).
CONTROL_MAP_QUANTITIES = tuple(q.name for q in QUANTITY_REGISTRY.values() if q.group == "control")

#: Per-point quantities of a platform mechanism only (issue 15): the range of orientations ``phi`` that the
#: platform can reach at each position (the orientation map).
PLATFORM_MAP_QUANTITIES = tuple(q.name for q in QUANTITY_REGISTRY.values() if q.group == "platform")

#: The map quantities that need a direction (``--direction DEG``): ``kdir-range``.
DIRECTION_QUANTITIES = tuple(q.name for q in QUANTITY_REGISTRY.values() if q.direction)

#: The classes of a workspace point (issue 21), in the order of their codes 0-3
#: (:attr:`vsmlab.analysis.StiffnessRange.point_class`): ``sv`` finite (averaged by ``wssm``); ``sv = +inf`` (the
#: minimum is unbounded: some preload reaches the stability boundary); no preload gives a positive definite
#: ``K_x``; the load cannot be held at all.
POINT_CLASSES = ("finite", "unbounded", "unstable", "infeasible")


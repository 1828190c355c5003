"""The names and defaults every layer shares, defined once and free of dependencies.

This module sits at the bottom of the package, beside :mod:`vsmlab._shared` and :mod:`vsmlab.errors`: it
imports nothing (no NumPy), so that the command line can build its parser, and answer ``--help`` and
``--version``, without importing the numerical code.  The subpackages re-export these names from their
facades (:data:`vsmlab.model.DESIGN_IDS`, :data:`vsmlab.analysis.PRELOAD_SPACES`, ...); this is their one
definition.
"""

__all__ = ["POINT_CLASSES", "DESIGN_IDS", "PAPER_GEOMETRIES", "DEFAULT_GEOMETRY", "DEFAULT_RESOLUTION", "PRELOAD_SPACES",
           "MAP_QUANTITIES", "CONTROL_MAP_QUANTITIES", "PLATFORM_MAP_QUANTITIES"]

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

#: Per-point quantities that maps show: minimised / maximised ``ln det K_x``, ``sv``, condition index.
MAP_QUANTITIES = ("lndet-min", "lndet-max", "sv", "condition")

#: Per-point quantities of stiffness control that maps also show: the span (max - min over the preload) of
#: ``k_d = d^T K_x d`` along a direction, of either eigenvalue of ``K_x`` and of the anisotropy (issue 12).
CONTROL_MAP_QUANTITIES = ("kdir-range", "lambda-min-range", "lambda-max-range", "anisotropy-range")

#: Per-point quantities of a platform mechanism only (issue 15): the range of orientations ``phi`` that the
#: platform can reach at each position (the orientation map).
PLATFORM_MAP_QUANTITIES = ("orientation-range",)

#: The classes of a workspace point (issue 21), in the order of their codes 0-3
#: (:attr:`vsmlab.analysis.StiffnessRange.point_class`): ``sv`` finite (averaged by ``wssm``); ``sv = +inf`` (the
#: minimum is unbounded: some preload reaches the stability boundary); no preload gives a positive definite
#: ``K_x``; the load cannot be held at all.
POINT_CLASSES = ("finite", "unbounded", "unstable", "infeasible")


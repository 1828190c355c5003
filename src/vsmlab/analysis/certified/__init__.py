r"""The certified optimiser: extremes of stiffness over the preload, with a certificate (SPEC sections 6, 10, 11).

The one method goes by one name, *certified*: a batched branch and bound on boxes of preload coordinates
whose bounds are enclosures (interval arithmetic on tables of joint stiffness), plus the exact path of the
cases where monotonicity puts the extremes on known points.  The modules follow the algorithm:

``_range``
    :func:`stiffness_range`, the entry point: picks the exact or the certified path and scatters the results.
``_results``
    what it returns: :class:`StiffnessExtreme`, :class:`StiffnessRange`, :func:`point_classes`.
``_exact``
    the exact path (minimum at ``u = 0``, maximum on the boundary, certified along the polygon's edges).
``_faces``
    the certified path: the maximum split into the feasible set's faces and its interior, the minimum.
``_evaluation``
    a preload choice evaluated exactly on the springs (torques, deflections, ``K_x``, a VIA's state).
``_driver``
    the search loop (:func:`branch_and_bound`): levels of boxes, incumbents, pruning, splitting, the gap.
``_problem``
    :class:`LndetProblem`, ``ln det K_x`` on boxes: values at points and bounds over boxes.
``_kernels``
    the compiled (Numba) loops of the bounds, the tables and each level's bookkeeping.
``_tables``
    joint stiffness as a function of joint torque (SEA; a VIA's best co-contraction), with enclosures.
``_intervals``
    interval arithmetic on arrays.
``_spring_space``
    every spring torque affine in ``z = (preload, co-contractions)``: the space of the directional searches.
``_directional``
    principal stiffness and ``k_d``, their certified ranges over ``z``, the reachable envelope.
``_cost``
    the cost model: how long a run of the certified path will take, before it runs (:func:`estimate_seconds`).

Code outside this package imports from here only (an import-linter contract in ``pyproject.toml``).
"""

from ._cost import (BRANCH_AND_BOUND_SECONDS_PER_POSE, COMPILE_SECONDS, NO_CONVEXITY_FACTOR, VIA_TABLE_SECONDS,
                    CostEstimate, estimate_seconds)
from ._directional import (DEFAULT_RTOL, DIRECTIONAL_QUANTITIES, DirectionalExtreme, DirectionalRange,
                           PrincipalStiffness, StiffnessEnvelope, check_direction, directional_range,
                           directional_stiffness, eig_parts, principal_stiffness, stiffness_envelope,
                           support_curve, unit_direction)
from ._driver import (DEFAULT_LEVELS, DEFAULT_TOLERANCE, MAX_LIVE_BOXES_PER_POSE, BranchAndBoundResult,
                      branch_and_bound)
from ._evaluation import BOUND_RTOL, evaluate_preloads, extreme_at, torque_capacities
from ._kernels import kernels_cached, load_kernels
from ._range import METHODS, stiffness_range
from ._exact import exact_path_applies
from ._results import POINT_CLASSES, StiffnessExtreme, StiffnessRange, point_classes
from ._spring_space import (SpringSpace, SpringState, feasibility_step, grid_points, initial_box, spring_space,
                            spring_state)
from ._tables import TABLE_CELLS, EvenFunctionTable, joint_tables, kappa_table, via_optimum

__all__ = [
    # the stiffness range (ln det K_x)
    "stiffness_range", "StiffnessExtreme", "StiffnessRange", "exact_path_applies", "METHODS", "POINT_CLASSES",
    "point_classes",
    # the search and its building blocks
    "branch_and_bound", "BranchAndBoundResult", "DEFAULT_TOLERANCE", "DEFAULT_LEVELS", "MAX_LIVE_BOXES_PER_POSE",
    "BOUND_RTOL", "torque_capacities", "evaluate_preloads", "extreme_at",
    "EvenFunctionTable", "joint_tables", "kappa_table", "via_optimum", "TABLE_CELLS",
    "load_kernels", "kernels_cached",
    # the cost model
    "estimate_seconds", "CostEstimate", "BRANCH_AND_BOUND_SECONDS_PER_POSE", "VIA_TABLE_SECONDS", "NO_CONVEXITY_FACTOR",
    "COMPILE_SECONDS",
    # directional quantities over the spring space
    "SpringSpace", "SpringState", "spring_space", "spring_state", "initial_box", "grid_points", "feasibility_step",
    "DIRECTIONAL_QUANTITIES", "DirectionalExtreme", "DirectionalRange", "PrincipalStiffness", "principal_stiffness",
    "directional_stiffness", "directional_range", "unit_direction", "check_direction", "DEFAULT_RTOL",
    "StiffnessEnvelope", "stiffness_envelope", "support_curve", "eig_parts",
]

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
    the one search loop (:func:`branch_and_bound`): levels of boxes, incumbents, pruning, splitting, the gap,
    for any quantity (:class:`LndetQuantity`, the default; the control quantities' :class:`FormQuantity`).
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
``_forms``
    the control quantities' box arithmetic: ``k_d``, eigenvalue and anisotropy bounds over boxes of ``z``.
``_directional``
    principal stiffness and ``k_d``, their certified ranges over ``z`` (face by face, on the driver), the
    reachable envelope.
``_cost``
    the cost model: how long a run of the certified path will take, before it runs (:func:`estimate_seconds`).

Code outside this package imports from here only (an import-linter contract in ``pyproject.toml``).

The facade is lazy: a name's module is imported when the name is first used, so that what needs no compiled
kernel (the exact path, the cost model, the result types) does not import Numba.
"""

from .._lazy import lazy_exports

#: Every public name of the package, by the module that defines it.
_NAMES = {
    # the stiffness range (ln det K_x)
    "_range": ("stiffness_range", "METHODS"),
    "_results": ("StiffnessExtreme", "StiffnessRange", "BranchAndBoundResult", "POINT_CLASSES", "point_classes"),
    "_exact": ("exact_path_applies",),
    # the search and its building blocks
    "_faces": ("split_maximum",),
    "_driver": ("branch_and_bound", "DEFAULT_TOLERANCE", "DEFAULT_LEVELS",
                "MAX_LIVE_BOXES_PER_POSE", "LndetQuantity", "LNDET"),
    "_evaluation": ("BOUND_RTOL", "torque_capacities", "evaluate_preloads", "extreme_at"),
    "_tables": ("EvenFunctionTable", "joint_tables", "kappa_table", "via_optimum", "TABLE_CELLS"),
    "_kernels": ("load_kernels", "kernels_cached"),
    # the cost model
    "_cost": ("estimate_seconds", "CostEstimate", "closed_forms_only", "BRANCH_AND_BOUND_SECONDS_PER_POSE",
              "VIA_TABLE_SECONDS", "NO_CONVEXITY_FACTOR", "GEOMETRIC_FACTOR", "COMPILE_SECONDS",
              "EXACT_SECONDS_PER_POSE", "DIRECTIONAL_SECONDS_PER_POSE",
              "DIRECTIONAL_LOAD_FACTOR", "DIRECTIONAL_DIMENSION_FACTOR", "PRELOAD_SECONDS_PER_POSE",
              "control_dimension"),
    # directional quantities over the spring space
    "_spring_space": ("SpringSpace", "SpringState", "spring_space", "spring_state", "initial_box", "grid_points",
                      "feasibility_step"),
    "_directional": ("DIRECTIONAL_QUANTITIES", "DirectionalExtreme", "DirectionalRange", "PrincipalStiffness",
                     "principal_stiffness", "directional_stiffness", "directional_range", "unit_direction",
                     "check_direction", "DEFAULT_RTOL", "StiffnessEnvelope", "stiffness_envelope", "support_curve",
                     "eig_parts", "quantity_values", "FormQuantity"),
}
__all__ = [name for names in _NAMES.values() for name in names]


__getattr__, __dir__ = lazy_exports(__name__, _NAMES, globals())

"""What a mechanism does: kinematics, workspace, Cartesian stiffness, preload spaces, the stiffness
optimum, metrics (sv, wssm, Table 1).
"""

from ._kinematics import (CONDITION_CUTOFF, Configuration, configure, leg_inverse_kinematics, leg_forward_kinematics, leg_jacobian, inverse_2x2, condition_index, constraint_jacobian, actuated_hessians, as_poses, disjoint_legs)
from .._constants import MAP_QUANTITIES  # its one definition, dependency-free (the CLI's parser reads it)
from ._metrics import (WssmResult, wssm, stiffness_table, TableRow, StiffnessTable)
from .certified import (StiffnessExtreme, StiffnessRange, exact_path_applies)
from ._preload import (PRELOAD_SPACES, PreloadSpace, preload_space, null_space, particular_torque, net_force, as_load)
from ._stiffness import (cartesian_stiffness, det_2x2, lndet_2x2, det_congruence, pair_minors, joint_torque, joint_stiffness, spring_energy, eig_2x2)
from ._workspace import (Workspace, workspace, Grid, reachable_grid, grid_axes, check_resolution, MIN_RESOLUTION, MAX_RESOLUTION, DEFAULT_RESOLUTION)

__all__ = ['CONDITION_CUTOFF', 'Configuration', 'configure', 'leg_inverse_kinematics', 'leg_forward_kinematics', 'leg_jacobian', 'inverse_2x2', 'condition_index', 'constraint_jacobian', 'actuated_hessians', 'as_poses', 'disjoint_legs', 'MAP_QUANTITIES', 'WssmResult', 'wssm', 'stiffness_table', 'TableRow', 'StiffnessTable', 'StiffnessExtreme', 'StiffnessRange', 'stiffness_range', 'exact_path_applies', 'METHODS', 'PRELOAD_SPACES', 'PreloadSpace', 'preload_space', 'null_space', 'particular_torque', 'net_force', 'as_load', 'cartesian_stiffness', 'det_2x2', 'lndet_2x2', 'det_congruence', 'pair_minors', 'joint_torque', 'joint_stiffness', 'spring_energy', 'eig_2x2', 'Workspace', 'workspace', 'Grid', 'reachable_grid', 'grid_axes', 'check_resolution', 'MIN_RESOLUTION', 'MAX_RESOLUTION', 'DEFAULT_RESOLUTION', 'QUANTITY_LABELS', 'check_quantity', 'map_quantity', 'well_conditioned_pose', 'require_two_dof']
__all__ += ['Conclusion', 'Difference', 'DifferenceSummary', 'NetForce', 'paper_table1', 'compare_tables', 'summarise_differences', 'check_conclusions', 'paper_preload_net_force', 'via_count', 'via_variation', 'DIFF_THRESHOLD', 'PAPER_SOURCE', 'OURS_CONSISTENT', 'OURS_PAPER', 'PAPER_PROVENANCE', 'VIA_DESIGNS', 'VIA_SPREAD_TOL', 'VIA_LAW_TOL', 'TWICE_TOL', 'SAME_AREA_RTOL']
from ._workspace import (FIGURE_CELLS, fitted_grid, workspace_fitted, check_cells, check_orientation)
__all__ += ['FIGURE_CELLS', 'fitted_grid', 'workspace_fitted', 'check_cells', 'check_orientation']
from ._kinematics import (leg_ends, inverse_3x3)
__all__ += ['leg_ends', 'inverse_3x3', 'OrientationMap', 'orientation_map', 'ORIENTATION_SAMPLES', 'ORIENTATION_RESOLUTION']
__all__ += ['DIRECTIONAL_QUANTITIES', 'DirectionalExtreme', 'DirectionalRange', 'PrincipalStiffness', 'principal_stiffness', 'directional_stiffness', 'directional_range', 'unit_direction', 'check_direction', 'StiffnessEnvelope', 'stiffness_envelope', 'support_curve', 'SpringSpace', 'spring_space', 'PreloadResult', 'preload_for', 'PathResult', 'preload_path', 'JUMP_THRESHOLD', 'parse_target', 'REACH_RTOL', 'TARGET_KINDS']
from .certified import (POINT_CLASSES, point_classes)
from ._metrics import (CellSummary, cell_summary)
__all__ += ['POINT_CLASSES', 'point_classes', 'CellSummary', 'cell_summary']
from ._stiffness import quadratic_form
__all__ += ['quadratic_form']
from .._constants import (MapQuantity, QUANTITY_REGISTRY)
__all__ += ['MapQuantity', 'QUANTITY_REGISTRY', 'QuantityBinding', 'QUANTITY_BINDINGS']

# Imported on first use (PEP 562): the certified search and stiffness control import the compiled kernels
# (Numba), which the exact path, the kinematics and the registry of quantities do not need; the maps, the
# orientation maps and the comparison with the paper (importlib.resources) are not needed by a table, whose
# command should not import them.
_LAZY = {
    "_maps": ("QUANTITY_LABELS", "check_quantity", "map_quantity", "well_conditioned_pose", "require_two_dof"),
    "_paper": ("Conclusion", "Difference", "DifferenceSummary", "NetForce", "paper_table1", "compare_tables",
               "summarise_differences", "check_conclusions", "paper_preload_net_force", "via_count", "via_variation",
               "DIFF_THRESHOLD", "PAPER_SOURCE", "OURS_CONSISTENT", "OURS_PAPER", "PAPER_PROVENANCE", "VIA_DESIGNS",
               "VIA_SPREAD_TOL", "VIA_LAW_TOL", "TWICE_TOL", "SAME_AREA_RTOL"),
    "_orientation": ("OrientationMap", "orientation_map", "ORIENTATION_SAMPLES", "ORIENTATION_RESOLUTION"),
    "_quantities": ("QuantityBinding", "QUANTITY_BINDINGS"),
    "certified": ("stiffness_range", "METHODS", "DIRECTIONAL_QUANTITIES", "DirectionalExtreme", "DirectionalRange",
                  "PrincipalStiffness", "principal_stiffness", "directional_stiffness", "directional_range",
                  "unit_direction", "check_direction", "StiffnessEnvelope", "stiffness_envelope", "support_curve",
                  "SpringSpace", "spring_space"),
    "_control": ("PreloadResult", "preload_for", "PathResult", "preload_path", "JUMP_THRESHOLD", "parse_target",
                 "REACH_RTOL", "TARGET_KINDS"),
}
from ._lazy import lazy_exports  # noqa: E402

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())

"""The certified optimiser's cost model: how long a table or a map will take, told before it runs.

The figures below are rough per-pose times of the branch and bound; they serve only to warn before long runs
(the CLI prints the estimate, :func:`estimate_seconds` computes it).  They drift with the code and the
machine, so they are measured, not argued: ``make bench`` (``bench/run.py``: ``per_pose_s`` of its table,
loaded and scaling sections) prints the current ones, and these constants are updated from it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ...model import VIA
from .._workspace import workspace
from ._exact import exact_path_applies
from ._tables import joint_tables

__all__ = ["CostEstimate", "estimate_seconds", "BRANCH_AND_BOUND_SECONDS_PER_POSE", "VIA_TABLE_SECONDS",
           "NO_CONVEXITY_FACTOR", "COMPILE_SECONDS"]

#: Seconds of the certified branch and bound per pose (both extremes, one core) by preload dimension; a
#: dimension not listed takes 0.3 s.  From ``make bench`` (see the module docstring).
BRANCH_AND_BOUND_SECONDS_PER_POSE = {0: 3e-5, 1: 3e-5, 2: 6e-5, 3: 1e-3, 4: 1.5e-2}
#: Seconds to tabulate a VIA's largest and smallest stiffness for one spring law (once per process).
VIA_TABLE_SECONDS = 0.3
#: How much longer the search takes where the minimum has no convexity certificate (SPEC section 10): its
#: boxes near the minimum are then only halved, never closed by the convexity bound.
NO_CONVEXITY_FACTOR = 10.0
#: Seconds to compile the kernels when Numba has not cached them yet (once).
COMPILE_SECONDS = 25.0


@dataclass(frozen=True)
class CostEstimate:
    """What a run of the certified path over some workspaces will cost.

    Attributes
    ----------
    search_seconds : float
        The branch and bound's time on ``cores`` cores (0 where the exact path applies everywhere).
    table_seconds : float
        Time to tabulate the VIAs' spring laws (once per law and process).
    poses : int
        Poses that take the certified path.
    cores : int
        Cores the table's workers use (the search time is divided by them).
    reason : str
        Why the first mechanism that needs it takes the certified path (empty if none does), with what makes
        it slower (no convexity certificate for the minimum).
    compile_needed : bool or None
        Whether the kernels will be compiled first (not in Numba's cache); None where that cannot be told;
        False where no pose takes the certified path.
    compile_seconds : float
        The time that compile takes, when it is needed.
    """

    search_seconds: float
    table_seconds: float
    poses: int
    cores: int
    reason: str
    compile_needed: bool | None
    compile_seconds: float = COMPILE_SECONDS

    @property
    def seconds(self) -> float:
        """The whole expected time, compile excluded: search and tables."""
        return self.search_seconds + self.table_seconds


def estimate_seconds(mechanisms, resolution: int, load, geometric: bool) -> CostEstimate:
    """Estimate the certified path's time over the workspaces of some mechanisms.

    Parameters
    ----------
    mechanisms : list of (Mechanism, int)
        Each mechanism with the number of kinematic solutions to compute.
    resolution : int
        Grid points per axis.
    load : array-like, shape (2,), or None
    geometric : bool
        Whether the geometric term is included.

    Returns
    -------
    CostEstimate
    """
    seconds, poses, why = 0.0, 0, ""
    via_laws = set()
    for mech, n_solutions in mechanisms:
        d = mech.null_dim
        ok, reason = exact_path_applies(mech, d, load, geometric)
        if ok:
            continue
        # a VIA's stiffness tables (its best co-contraction at every torque) are built once per law and process
        via_laws |= {c.joint.spring for c in mech.actuated if isinstance(c.joint, VIA)}
        # the workspace of one solution (cheap next to the search) times the solutions
        n = workspace(mech, (1,) * mech.n_legs, resolution).n_points * n_solutions
        poses += n
        per_pose = BRANCH_AND_BOUND_SECONDS_PER_POSE.get(d, 0.3)
        if d and not geometric and _min_without_convexity(mech):
            per_pose *= NO_CONVEXITY_FACTOR
            reason = (f"{reason}; the spring law's ln kappa is not convex near 0, so the minimum gets no "
                      "convexity certificate")
        seconds += n * per_pose
        why = why or reason
    cores = max(1, os.cpu_count() or 1)  # stiffness_table's workers, one per core
    compile_needed = False
    if poses:
        # looked up on the package's facade at call time, where a test can stand in for Numba's cache
        from . import kernels_cached

        cached = kernels_cached()
        compile_needed = None if cached is None else not cached
    return CostEstimate(seconds / cores, VIA_TABLE_SECONDS * len(via_laws), poses, cores, why, compile_needed)


def _min_without_convexity(mech) -> bool:
    """Whether a mechanism's minimum lacks the convexity certificate (SPEC section 10): some table for the
    minimum is not log-convex near 0 (rough measured laws, softening laws)."""
    _, for_min, _ = joint_tables(mech)
    return any(t.log_convex_cap <= 0.0 for t in for_min)

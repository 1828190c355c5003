"""The certified optimiser's cost model: how long a table, a map or a search will take, told before it runs.

The figures below are rough per-pose times; they serve only to warn before long runs (the CLI prints the
estimate, :func:`estimate_seconds` computes it).  They drift with the code and the machine, so they are
measured, not argued: ``make bench`` (``bench/run.py``: ``per_pose_s`` of its table, loaded, scaling and
control sections) prints the current ones, and these constants are updated from it.

Nothing here imports the compiled kernels (Numba): an estimate of a run that needs none costs none.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ...model import VIA
from .._workspace import workspace_fitted, workspace_size
from ._exact import exact_path_applies

__all__ = ["CostEstimate", "estimate_seconds", "BRANCH_AND_BOUND_SECONDS_PER_POSE", "VIA_TABLE_SECONDS",
           "NO_CONVEXITY_FACTOR", "GEOMETRIC_FACTOR", "COMPILE_SECONDS", "EXACT_SECONDS_PER_POSE",
           "DIRECTIONAL_SECONDS_PER_POSE",
           "DIRECTIONAL_LOAD_FACTOR", "DIRECTIONAL_DIMENSION_FACTOR", "PRELOAD_SECONDS_PER_POSE",
           "PLATFORM_DIRECTIONAL_SECONDS_PER_POSE", "PLATFORM_CLOSED_SECONDS_PER_POSE",
           "control_dimension"]

#: Seconds of the certified branch and bound per pose (both extremes, one core) by preload dimension; a
#: dimension not listed takes 0.3 s.  From ``make bench`` (see the module docstring).
BRANCH_AND_BOUND_SECONDS_PER_POSE = {0: 3e-5, 1: 3e-5, 2: 6e-5, 3: 1e-3, 4: 1.5e-2}
#: Seconds of the exact path per pose (both extremes, one core) by preload dimension (0, 1 or 2): Table 1 at
#: N = 201 is some 1e5 poses.  From ``make bench`` (``per_pose_s`` of its table section).
EXACT_SECONDS_PER_POSE = {0: 2e-6, 1: 4e-6, 2: 3e-5}
#: Seconds to tabulate a VIA's largest and smallest stiffness for one spring law (once per process).
VIA_TABLE_SECONDS = 0.3
#: How much longer the search takes where the minimum has no convexity certificate (SPEC section 10): its
#: boxes near the minimum are then only halved, never closed by the convexity bound.
NO_CONVEXITY_FACTOR = 10.0
#: How much longer the search takes with the geometric term (its 2x2 ``K_x`` is no longer a non-negative sum
#: of rank-one terms): Table 1 under (5, 0), N = 201, took 1.43x (geometry B) and 1.82x (A) the CPU time without
#: it in ``make bench``'s control section of 2026-12-21 (commit f2f38e9; 3.1x and 5.3x before issue 23's
#: bounds of the geometric term).
GEOMETRIC_FACTOR = 2.0
#: Seconds to compile the kernels when Numba has not cached them yet (once).
COMPILE_SECONDS = 25.0
#: Seconds per pose of the certified range (both extremes, one core) of each directional quantity of
#: :func:`~vsmlab.analysis.certified.directional_range`, by the dimension ``m`` of the control space (preload
#: and co-contractions, :func:`control_dimension`), without a load.  From ``make bench``: its ``control``
#: section measures them on a sample of workspace poses and prints the figures to put here
#: (``calibration``), since the directional search changes.  These: its control section at 3b29b8e (2026-12-21,
#: the segments by chords), CPU per pose of the slowest design: k_d 1.1e-5 / 3.3e-5 s (m = 1 / 2), lambda_min
#: 1.1e-5 / 5.1e-5, lambda_max 1.0e-5 / 3.8e-5, the anisotropy 1.1e-4 / 9.4e-4; some 1.5 times that here (a third
#: for the anisotropy, whose map's estimate was already above its time: 49 s said for 31 s at 2.5 times less),
#: never hiding a slow run.  The anisotropy's m = 1 figure at 927a7d7 (2026-12-22, its segments' intervals closed
#: about smooth extremes): 5.8e-5 s, some 1.5 times that here.
DIRECTIONAL_SECONDS_PER_POSE = {
    "kdir": {0: 2e-5, 1: 1.7e-5, 2: 5e-5},
    "lambda-min": {0: 2e-5, 1: 1.7e-5, 2: 7.5e-5},
    "lambda-max": {0: 2e-5, 1: 1.5e-5, 2: 5.5e-5},
    "anisotropy": {0: 2e-5, 1: 9e-5, 2: 1.2e-3},
}
#: Seconds per pose of :func:`~vsmlab.analysis.preload_for` (and per row of
#: :func:`~vsmlab.analysis.preload_path`), by the dimension ``m`` of the control space, whatever the target.
#: Measured by hand (not yet in ``make bench``) on 11-row paths of ``3R^RR``, ``4R^RR`` and ``2R^R^R``, targets
#: ``ln det``, ``k_d`` and ``K_x``, with and without the load (0, -5): 10-100 ms a row for m = 1, 60-420 ms for
#: m = 2.
PRELOAD_SECONDS_PER_POSE = {0: 5e-3, 1: 3e-2, 2: 3e-1}
#: How much longer each directional range takes under a load (or with the geometric term): measured as above, per
#: quantity the largest over the designs of loaded / unloaded CPU time per pose (``make bench``'s control section at
#: 3b29b8e: k_d 7.1, lambda_min 11, lambda_max 8.1, the anisotropy 1.5; without a load k_d and the eigenvalues skip
#: their minimum's search, the maximum's interior and the grid's seeds, and their segments' chords are fastest
#: there, so a load costs them more than the anisotropy, which searches every face either way).  On the high side
#: (the largest design's factor on the largest design's time), never hiding a slow run: one factor for all four
#: (5.9 at first) had made a loaded anisotropy map's estimate 6x its time (4R^RR, 120 cells: 88 s said, 14.8 s
#: taken).
DIRECTIONAL_LOAD_FACTOR = {"kdir": 7.5, "lambda-min": 11.0, "lambda-max": 8.5, "anisotropy": 1.8}
#: How much longer each control dimension beyond the largest listed makes a directional range.
DIRECTIONAL_DIMENSION_FACTOR = 10.0


@dataclass(frozen=True)
class CostEstimate:
    """What a run over some workspaces (or poses) will cost.

    Attributes
    ----------
    search_seconds : float
        The certified search's time on ``cores`` cores (0 where the exact path applies everywhere); a platform's
        control range runs in one process, so its part is not divided.
    table_seconds : float
        Time to tabulate the VIAs' spring laws (once per law and process).
    poses : int
        Poses that take the certified search.
    cores : int
        Cores the work is divided over.
    reason : str
        Why the first mechanism that needs it takes the certified search (empty if none does), with what makes
        it slower (no convexity certificate for the minimum).
    compile_needed : bool or None
        Whether the kernels will be compiled first (not in Numba's cache); None where that cannot be told;
        False where no pose takes the certified search.
    compile_seconds : float
        The time that compile takes, when it is needed.
    exact_seconds : float
        The exact path's time on ``cores`` cores.
    exact_poses : int
        Poses where the exact path applies.
    """

    search_seconds: float
    table_seconds: float
    poses: int
    cores: int
    reason: str
    compile_needed: bool | None
    compile_seconds: float = COMPILE_SECONDS
    exact_seconds: float = 0.0
    exact_poses: int = 0

    @property
    def seconds(self) -> float:
        """The whole expected time, compile excluded: exact path, search and tables."""
        return self.exact_seconds + self.search_seconds + self.table_seconds


def control_dimension(mech) -> int:
    """The dimension ``m`` of a mechanism's control space: its preload space and one co-contraction per VIA.

    Parameters
    ----------
    mech : Mechanism

    Returns
    -------
    int
    """
    return int(mech.null_dim) + sum(isinstance(c.joint, VIA) for c in mech.actuated)


def closed_forms_only(mech, load, geometric: bool) -> bool:
    """Whether the certified path settles ``mech``'s extremes by closed forms without a compiled kernel
    (``_faces.certified_extremes``): no load, no geometric term, no VIA, a law that is not stiffening (a measured
    law's dip at 0), a 1-D preload space: the maximum at the ends of ``F`` (or by bisection of ``[0, u_e]``) and
    the minimum cone by cone, both in NumPy.  Only a pose they leave open is searched, by the compiled branch and
    bound (loaded then).  The rule of ``certified_extremes`` in the mechanism's terms (a load gives the preload
    space a particular solution there): where they disagree, a run only loads the kernels when it need not, or
    in each worker instead of once, never with a different result.

    Parameters
    ----------
    mech : Mechanism
    load : array-like or None
    geometric : bool

    Returns
    -------
    bool
    """
    return (mech.null_dim == 1 and (load is None or not np.any(np.asarray(load, dtype=float)))
            and not geometric and not mech.has_via
            and not all(c.joint.spring.is_stiffening for c in mech.actuated))


#: Seconds per pose of a platform's directional range (:mod:`._platform_control`, NumPy in one process, both
#: extremes) by control dimension ``m``, under a load (the slower case; without one ``k_d`` and the eigenvalues of
#: a 1-D space are closed forms).  Measured on 2026-12-22 (``4R^RR``, ``2R^R^R`` with a platform: m = 1; a 5-leg
#: platform: m = 2; ``3R^R^R`` with every joint sprung: m = 3), rounded up.
PLATFORM_DIRECTIONAL_SECONDS_PER_POSE = {
    "kdir": {0: 1e-5, 1: 1e-3, 2: 5e-3, 3: 0.2},
    "lambda-min": {0: 1e-5, 1: 2e-3, 2: 6e-2, 3: 0.2},
    "lambda-max": {0: 1e-5, 1: 1.5e-3, 2: 5e-3, 3: 0.4},
    "anisotropy": {0: 1e-5, 1: 8e-3, 2: 0.4, 3: 2.0},
}


#: The same for ``k_d`` and the eigenvalues of a 1-D space without a load: its ends and ``z = 0``, evaluated
#: (some 0.15 ms per pose measured: a 120-cell map of ``4R^RR`` with a platform, 11,405 poses, took 2.1 s).
PLATFORM_CLOSED_SECONDS_PER_POSE = 3e-4


def _platform_per_pose(quantity: str, m: int, loaded: bool) -> float:
    """Seconds per pose of a platform's directional range (:data:`PLATFORM_DIRECTIONAL_SECONDS_PER_POSE`)."""
    if not loaded and m <= 1 and quantity != "anisotropy":
        return PLATFORM_CLOSED_SECONDS_PER_POSE
    table = PLATFORM_DIRECTIONAL_SECONDS_PER_POSE[quantity]
    top = max(table)
    return table[m] if m in table else table[top] * DIRECTIONAL_DIMENSION_FACTOR ** max(0, m - top)


def _per_pose(quantity: str, m: int, loaded: bool) -> float:
    """Seconds per pose of one directional range (:data:`DIRECTIONAL_SECONDS_PER_POSE`) or of ``preload_for``
    (``quantity="preload"``, :data:`PRELOAD_SECONDS_PER_POSE`, load or not)."""
    if quantity == "preload":
        table, factor = PRELOAD_SECONDS_PER_POSE, 1.0
    else:
        table = DIRECTIONAL_SECONDS_PER_POSE[quantity]
        factor = DIRECTIONAL_LOAD_FACTOR[quantity] if loaded else 1.0
    top = max(table)
    per_pose = table[m] if m in table else table[top] * DIRECTIONAL_DIMENSION_FACTOR ** max(0, m - top)
    return per_pose * factor


def estimate_seconds(mechanisms, resolution: int, load, geometric: bool, *, quantity: str | None = None,
                     cells: int | None = None, poses: int | None = None, cores: int | None = None) -> CostEstimate:
    """Estimate the time of the stiffness ranges over the workspaces of some mechanisms (or over some poses).

    Parameters
    ----------
    mechanisms : list of (Mechanism, int)
        Each mechanism with the number of kinematic solutions to compute.
    resolution : int
        Grid points per axis of the paper's grid (SPEC section 7).
    load : array-like, shape (2,), or None
    geometric : bool
        Whether the geometric term is included.
    quantity : str, optional
        None (default) for the range of ``ln det K_x`` (:func:`~vsmlab.analysis.certified.stiffness_range`); one
        of :data:`DIRECTIONAL_SECONDS_PER_POSE` (``"kdir"``, ``"lambda-min"``, ``"lambda-max"``,
        ``"anisotropy"``) for that range of :func:`~vsmlab.analysis.certified.directional_range`; ``"preload"``
        for :func:`~vsmlab.analysis.preload_for` at every pose (a row of a path).
    cells : int, optional
        Count the poses on the grid fitted to the workspace with this many cells across (the maps' grid,
        :func:`~vsmlab.analysis.workspace_fitted`) instead of the paper's grid.
    poses : int, optional
        Poses per kinematic solution, given (one pose, the rows of a path, a pose times its directions):
        no workspace is computed.
    cores : int, optional
        Cores the work is divided over (default all: :func:`~vsmlab.analysis.stiffness_table`'s workers, and
        ``vsmlab map``'s where the branch and bound shares its poses; one search in one process runs on one).

    Returns
    -------
    CostEstimate

    Raises
    ------
    KeyError
        For a ``quantity`` that is none of these.
    """
    if quantity is not None and quantity != "preload" and quantity not in DIRECTIONAL_SECONDS_PER_POSE:
        raise KeyError(f"no cost figure for quantity {quantity!r}; known: preload, "
                       f"{', '.join(DIRECTIONAL_SECONDS_PER_POSE)}")
    loaded = bool(geometric) or (load is not None and bool(np.any(np.asarray(load, dtype=float) != 0)))
    search, exact_s, n_search, n_exact, why = 0.0, 0.0, 0, 0, ""
    single = 0.0  # seconds of work that runs in one process whatever the cores (a platform's control range)
    compiled = False  # some pose takes a compiled kernel (not the closed forms alone)
    via_laws = set()
    for mech, n_solutions in mechanisms:
        sol = (1,) * mech.n_legs
        if poses is not None:
            n = int(poses) * n_solutions
        elif cells is not None:
            n = workspace_fitted(mech, sol, cells).n_points * n_solutions
        else:
            # the workspace of one solution times the solutions: computed on the grid the table that follows
            # shares (reachable_grid), and kept for its first cell, which is this workspace
            n = workspace_size(mech, sol, resolution) * n_solutions
        d = mech.null_dim
        if quantity is not None and quantity != "preload" and mech.platform is not None:
            n_search += n
            single += n * _platform_per_pose(quantity, control_dimension(mech), loaded)
            why = why or "a platform's 3x3 K_X has no compiled search: its branch and bound runs in NumPy, in one process"
            continue
        if quantity is not None:
            n_search += n
            compiled = True
            search += n * _per_pose(quantity, control_dimension(mech), loaded)
            why = why or ("a load is applied" if loaded else "")
            continue
        ok, reason = exact_path_applies(mech, d, load, geometric)
        if ok:
            exact_s += n * EXACT_SECONDS_PER_POSE.get(d, EXACT_SECONDS_PER_POSE[2])
            n_exact += n
            continue
        # a VIA's stiffness tables (its best co-contraction at every torque) are built once per law and process
        via_laws |= {c.joint.spring for c in mech.actuated if isinstance(c.joint, VIA)}
        n_search += n
        compiled = compiled or not closed_forms_only(mech, load, geometric)
        per_pose = BRANCH_AND_BOUND_SECONDS_PER_POSE.get(d, 0.3) * (GEOMETRIC_FACTOR if geometric else 1.0)
        if d and not geometric and _min_without_convexity(mech):
            per_pose *= NO_CONVEXITY_FACTOR
            reason = (f"{reason}; the spring law's ln kappa is not convex near 0, so the minimum gets no "
                      "convexity certificate")
        search += n * per_pose
        why = why or reason
    cores = max(1, int(cores) if cores is not None else (os.cpu_count() or 1))
    compile_needed = False
    if n_search and not compiled:
        # closed forms in NumPy: asking Numba's cache would import Numba (about 0.3 s) for nothing; only a pose
        # they leave open loads the kernels, so whether a compile is needed cannot be told
        compile_needed = None
    elif n_search:
        # looked up on the package's facade at call time, where a test can stand in for Numba's cache
        from . import kernels_cached

        # the ln det range (quantity None) loads the kernels without the control quantities' (load_kernels'
        # control=False): their cache does not decide whether it compiles
        cached = kernels_cached(control=quantity is not None)
        compile_needed = None if cached is None else not cached
    # work that runs in one process alone (a platform's control range) is told as on one core
    told = 1 if single and not search else cores
    return CostEstimate(search / cores + single, VIA_TABLE_SECONDS * len(via_laws), n_search, told, why, compile_needed,
                        exact_seconds=exact_s / cores, exact_poses=n_exact)


def _min_without_convexity(mech) -> bool:
    """Whether a mechanism's minimum lacks the convexity certificate (SPEC section 10): some table for the
    minimum is not log-convex near 0 on either side (``log_convex_reach``: a kink at 0 keeps the certificate on
    each side of it; rough measured laws, softening laws lose it)."""
    from ._tables import joint_tables  # the tables the certified search builds anyway (compiled kernels)

    _, for_min, _ = joint_tables(mech)
    return any(t.log_convex_reach <= 0.0 for t in for_min)

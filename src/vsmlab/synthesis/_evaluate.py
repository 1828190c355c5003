"""The evaluation of one candidate of a task: its objectives and constraints, or why it failed.

Everything here is computed with vsmlab's public analysis functions (:func:`~vsmlab.analysis.workspace`,
:func:`~vsmlab.analysis.configure`, :func:`~vsmlab.analysis.stiffness_range`,
:func:`~vsmlab.analysis.directional_range`), exactly as ``vsmlab table`` computes ``wssm``: on the region
``"workspace"`` the paper's grid of the candidate (SPEC section 7), elsewhere a fixed grid over the region
(``resolution`` points per axis across its bounding box, the points inside it), so that every candidate is
judged on the same points.

:func:`evaluate_candidate` runs on a Dask worker; it never raises for a candidate that cannot be evaluated
(legs that never meet, a region outside the workspace, values that make no valid mechanism): it returns a
failed :class:`Evaluation` with the reason.
"""

from __future__ import annotations

import math
import os
import socket
import time
from dataclasses import dataclass, field

import numpy as np

from .._shared import solution_text
from ..analysis import (Workspace, configure, directional_range, disjoint_legs, reachable_grid, stiffness_range,
                        workspace)
from ..errors import VsmlabError
from ..model import Mechanism, parse_solution
from ._space import candidate_label, candidate_mechanism
from ._task import POINT_QUANTITIES, Region, Task

__all__ = ["Evaluation", "SolutionDetail", "evaluate_candidate", "evaluate_mechanism", "region_grid",
           "solution_detail", "COMPLETE", "FAILED"]

COMPLETE = "complete"
FAILED = "failed"

#: The directional range and the extreme behind each directional quantity.
_DIRECTIONAL = {"kdir-min": ("kdir", "minimum"), "kdir-max": ("kdir", "maximum"),
                "lambda-min-max": ("lambda-min", "maximum"), "lambda-max-min": ("lambda-max", "minimum"),
                "anisotropy-min": ("anisotropy", "minimum")}


@dataclass(frozen=True)
class Evaluation:
    """The result of one candidate.

    Attributes
    ----------
    params : dict
        The optimiser's parameters (``design`` and one value per variable).
    design : str
        The paper design (or the mechanism file's name).
    state : str
        ``"complete"`` or ``"failed"``.
    reason : str
        Why it failed (empty when complete).
    solution : tuple of int or None
        The kinematic solution the values are for (the best one for ``solution = "best"``).
    values : tuple of float
        The objectives, in the task's order (empty when failed).
    quantities : dict
        Every objective's and constraint's value by its label (``wssm``, ``mean lndet-max``, ...).
    violation : tuple of float
        Per constraint, how far it is missed (0 when met).
    points : int
        Region points in the workspace of ``solution`` that hold the load.
    seconds : float
        Wall time of the evaluation.
    worker : str
        ``host:pid`` of the process that computed it.
    number : int
        The trial's number in the study (-1 before it is stored).
    """

    params: dict
    design: str
    state: str
    reason: str = ""
    solution: tuple | None = None
    values: tuple = ()
    quantities: dict = field(default_factory=dict)
    violation: tuple = ()
    points: int = 0
    seconds: float = 0.0
    worker: str = ""
    number: int = -1

    @property
    def feasible(self) -> bool:
        """Complete and every constraint met."""
        return self.state == COMPLETE and all(v <= 0.0 for v in self.violation)


@dataclass(frozen=True)
class SolutionDetail:
    """One kinematic solution of a mechanism on a task, with the per-point numbers (for maps).

    Attributes
    ----------
    solution : tuple of int
    quantities : dict
        By label; None where undefined (no point of the region in the workspace holds the load).
    workspace : Workspace
        The points judged: the workspace on the paper's grid, or the region's points in the workspace (on
        the region's grid).
    sv : ndarray, shape (M,)
        ``sv`` at ``workspace.points`` (NaN where the load cannot be held).
    region_points : int
        Points of the region (of the workspace for the region ``"workspace"``).
    ok : int
        Points with a finite ``sv`` (in the workspace, holding the load).
    """

    solution: tuple
    quantities: dict
    workspace: Workspace = field(repr=False)
    sv: np.ndarray = field(repr=False)
    region_points: int = 0
    ok: int = 0


def region_grid(region: Region, resolution: int):
    """The grid of a fixed region: ``resolution`` points per axis across its bounding box, those inside.

    Parameters
    ----------
    region : Region
        Not ``"workspace"`` (its grid is the candidate's own).
    resolution : int

    Returns
    -------
    points : ndarray, shape (M, 2)
        In row-major order of ``mask``.
    cell_area : float
    xs, ys : ndarray, shape (resolution,)
    mask : ndarray of bool, shape (resolution, resolution)
        ``mask[iy, ix]``: the point ``(xs[ix], ys[iy])`` is in the region (boundary included).
    """
    v = region.values
    if region.kind == "disc":
        x0, x1, y0, y1 = v[0] - v[2], v[0] + v[2], v[1] - v[2], v[1] + v[2]
    elif region.kind == "rectangle":
        x0, x1, y0, y1 = v
    else:
        arr = np.asarray(v, dtype=float)
        x0, x1, y0, y1 = arr[:, 0].min(), arr[:, 0].max(), arr[:, 1].min(), arr[:, 1].max()
    xs, ys = np.linspace(x0, x1, resolution), np.linspace(y0, y1, resolution)
    gx, gy = np.meshgrid(xs, ys)
    tol = 1e-12 * max(1.0, x1 - x0, y1 - y0)
    if region.kind == "disc":
        mask = (gx - v[0]) ** 2 + (gy - v[1]) ** 2 <= v[2] ** 2 * (1 + 1e-12)
    elif region.kind == "rectangle":
        mask = np.ones(gx.shape, dtype=bool)
    else:
        mask = _in_polygon(gx, gy, np.asarray(v, dtype=float), tol)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0]) if resolution > 1 else 0.0
    return np.stack([gx[mask], gy[mask]], axis=-1), float(cell), xs, ys, mask


def _in_polygon(gx, gy, poly, tol):
    """Points inside a polygon (even-odd rule) or within ``tol`` of its edges."""
    inside = np.zeros(gx.shape, dtype=bool)
    near = np.zeros(gx.shape, dtype=bool)
    for (ax, ay), (bx, by) in zip(poly, np.roll(poly, -1, axis=0)):
        crosses = (ay > gy) != (by > gy)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = ax + (gy - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (gx < xcross)
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        t = np.clip(((gx - ax) * ex + (gy - ay) * ey) / L2, 0.0, 1.0) if L2 > 0 else 0.0
        near |= np.hypot(gx - (ax + t * ex), gy - (ay + t * ey)) <= tol
    return inside | near


def _statistic(values, statistic):
    vals = np.asarray(values, dtype=float)
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        return None
    return float(np.mean(vals)) if statistic == "mean" else float(np.min(vals))


def solution_detail(task: Task, mech: Mechanism, solution, *, grid=None) -> SolutionDetail:
    """Every objective and constraint of one kinematic solution of ``mech`` on the task.

    Parameters
    ----------
    task : Task
    mech : Mechanism
    solution : sequence of int or str
    grid : Grid, optional
        ``reachable_grid(mech, task.resolution)``, shared between solutions (region ``"workspace"``).

    Returns
    -------
    SolutionDetail
    """
    sol = parse_solution(solution, mech.n_legs)
    load = None if task.load is None else np.asarray(task.load, dtype=float)
    if load is not None and mech.dof == 3 and load.size == 2:
        load = np.append(load, 0.0)
    if task.region.kind == "workspace":
        ws = workspace(mech, sol, task.resolution, condition_cutoff=task.min_condition, grid=grid)
        n_region = ws.n_points
    else:
        pts, cell, xs, ys, mask = region_grid(task.region, task.resolution)
        poses = pts if mech.dof == 2 else np.column_stack([pts, np.zeros(len(pts))])
        probe = configure(mech, poses, sol, condition_cutoff=task.min_condition)
        inside = np.asarray(probe.valid, dtype=bool)
        kept = mask.copy()
        kept[mask] = inside
        cfg = configure(mech, poses[inside], sol, condition_cutoff=task.min_condition)
        ws = Workspace(mech, sol, xs, ys, kept, cfg, cell)
        n_region = len(pts)
    q = {}
    if ws.n_points:
        rng = stiffness_range(ws.config, load=load)
        sv = np.asarray(rng.sv, dtype=float)
        ok = np.asarray(rng.feasible, dtype=bool) & np.isfinite(sv)
        lndet = {"lndet-min": rng.minimum.lndet, "lndet-max": rng.maximum.lndet}
    else:
        sv = np.zeros(0)
        ok = np.zeros(0, dtype=bool)
        lndet = {}
    n_ok = int(np.sum(ok))
    sv = np.where(ok, sv, np.nan)
    q["wssm"] = float(np.mean(sv[ok])) if n_ok else None
    q["area"] = float(ws.area)
    q["coverage"] = n_ok / n_region if n_region else 0.0
    q["link-length"] = float(np.sum(mech.r) + np.sum(mech.l))
    q["actuators"] = float(mech.n_motors)
    directional = {}
    sub = None
    for g in task.objectives + task.constraints:
        if g.quantity not in POINT_QUANTITIES or g.label in q:
            continue
        if not n_ok:
            q[g.label] = None
        elif g.quantity in lndet:
            q[g.label] = _statistic(np.asarray(lndet[g.quantity])[ok], g.statistic)
        else:
            kind, side = _DIRECTIONAL[g.quantity]
            key = (kind, g.direction)
            if key not in directional:
                if sub is None:  # only the points that count (directional ranges are the slow part)
                    sub = configure(mech, ws.config.x[ok], sol, condition_cutoff=task.min_condition)
                directional[key] = directional_range(sub, kind, direction=g.direction, load=load)
            dr = directional[key]
            vals = getattr(dr, side).value
            good = np.asarray(dr.feasible, dtype=bool)
            q[g.label] = _statistic(vals[good], g.statistic) if np.all(good) else None
    return SolutionDetail(sol, q, ws, sv, n_region, n_ok)


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def evaluate_mechanism(task: Task, mech: Mechanism, *, params: dict | None = None, label: str | None = None,
                       solution=None) -> Evaluation:
    """Evaluate a mechanism on a task: every kinematic solution (or the task's one), and the best chosen.

    ``solution = "best"`` takes, among the solutions with defined values, one that meets every constraint and
    has the best first objective; if none meets them all, the one that misses them least.

    Parameters
    ----------
    task : Task
    mech : Mechanism
    params : dict, optional
        Stored with the result.
    label : str, optional
        The design's label (default ``mech.name``).
    solution : sequence of int, optional
        Evaluate this solution only (default the task's rule).

    Returns
    -------
    Evaluation
        Failed (with the reason) when no solution has defined values.
    """
    t0 = time.perf_counter()
    label = mech.name if label is None else label
    params = {} if params is None else dict(params)

    def failed(reason):
        return Evaluation(params, label, FAILED, reason, seconds=time.perf_counter() - t0, worker=_worker())

    why = disjoint_legs(mech)
    if why is not None:
        return failed(f"the legs never meet ({why})")
    if solution is not None:
        sols = [parse_solution(solution, mech.n_legs)]
    elif task.solution == "best":
        sols = mech.solutions()
    else:
        sols = [parse_solution(task.solution, mech.n_legs)]
    grid = reachable_grid(mech, task.resolution) if task.region.kind == "workspace" else None
    best, best_key = None, None
    inside = False
    for sol in sols:
        d = solution_detail(task, mech, sol, grid=grid)
        inside = inside or d.workspace.n_points > 0
        values = [d.quantities.get(g.label) for g in task.objectives]
        cons = [d.quantities.get(g.label) for g in task.constraints]
        if any(v is None or not math.isfinite(v) for v in values + cons):
            continue
        violation = tuple(g.violation(v) for g, v in zip(task.constraints, cons))
        first = values[0] if task.objectives[0].sense == "maximise" else -values[0]
        key = (sum(violation) > 0, sum(violation), -first)
        if best_key is None or key < best_key:
            best, best_key = (d, tuple(values), violation), key
    if best is None:
        # the two causes ask for different changes (other lengths, or a smaller load), so the reason tells them
        if task.region.kind == "workspace":
            why = "no workspace point holds the load" if inside else "the workspace has no point on the grid"
        else:
            why = ("no point of the region in the workspace holds the load" if inside
                   else "no point of the region is in the workspace")
        what = "every kinematic solution" if len(sols) > 1 else f"solution {solution_text(sols[0])}"
        return failed(f"empty: {why}, for {what}")
    d, values, violation = best
    return Evaluation(params, label, COMPLETE, "", d.solution, values, dict(d.quantities), violation, d.ok,
                      time.perf_counter() - t0, _worker())


def evaluate_candidate(task: Task, params: dict) -> Evaluation:
    """Evaluate one candidate (runs on a Dask worker, or in this process).

    Parameters
    ----------
    task : Task
    params : dict
        As :func:`~vsmlab.synthesis.suggest` returns them.

    Returns
    -------
    Evaluation
        Never raises for a candidate that cannot be evaluated: the result is failed, with the reason.
    """
    t0 = time.perf_counter()
    label = candidate_label(task, params)
    try:
        mech = candidate_mechanism(task, params)
    except VsmlabError as exc:
        return Evaluation(dict(params), label, FAILED, f"not a valid mechanism: {exc}",
                          seconds=time.perf_counter() - t0, worker=_worker())
    try:
        return evaluate_mechanism(task, mech, params=params, label=label)
    except VsmlabError as exc:
        return Evaluation(dict(params), label, FAILED, f"{type(exc).__name__}: {exc}",
                          seconds=time.perf_counter() - t0, worker=_worker())
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:  # a candidate the numerics cannot take
        return Evaluation(dict(params), label, FAILED, f"{type(exc).__name__}: {exc}",
                          seconds=time.perf_counter() - t0, worker=_worker())


def evaluate_paper_design(task: Task, design_id: str, geometry: str) -> Evaluation:
    """A paper design at one of the paper's geometries (``"A"`` or ``"B"``) on the task: the baseline.

    The design is the paper's (its spring law, its bases), on the task's platform when the task fixes one.

    Parameters
    ----------
    task : Task
    design_id : str
    geometry : {"A", "B"}

    Returns
    -------
    Evaluation
        Labelled ``"4R^RR A"``, with ``params`` ``{"design": id, "r": r, "l": l, "e": e}``; failed (with the
        reason) where the design cannot be built or evaluated.
    """
    from ..model import PAPER_GEOMETRIES, design
    r, l, e = PAPER_GEOMETRIES[geometry]
    platform = dict(task.fixed).get("platform", 0.0)
    label = f"{design_id} {geometry}"
    params = {"design": design_id, "r": r, "l": l, "e": e}
    t0 = time.perf_counter()
    try:
        mech = design(design_id, r, l, e, platform=platform)
        return evaluate_mechanism(task, mech, params=params, label=label)
    except VsmlabError as exc:
        return Evaluation(params, label, FAILED, f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0,
                          worker=_worker())

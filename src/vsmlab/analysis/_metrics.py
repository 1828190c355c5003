"""Stiffness metrics: the stiffness variation ``sv``, the work space stiffness metric ``wssm`` and whole
tables over designs and kinematic solutions (SPEC section 7).

``sv(x) = ln det K_max - ln det K_min`` (natural log).  ``wssm`` is the mean of ``sv`` over the workspace
of one kinematic solution: on the uniform grid the integral ratio of the paper is the mean.  A cell whose
workspace is empty has ``wssm = None`` and 0 points: it is never averaged.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .._shared import check_progress, report_progress
from ..model import DEFAULT_GEOMETRY, DESIGN_IDS, design
from ..model import Mechanism, parse_solution
from ._optimisation import StiffnessRange, stiffness_range
from ._workspace import DEFAULT_RESOLUTION, Grid, Workspace, reachable_grid, workspace

#: Per-point quantities that maps show: minimised / maximised ``ln det K_x``, ``sv``, condition index.
MAP_QUANTITIES = ("lndet-min", "lndet-max", "sv", "condition")

__all__ = ["MAP_QUANTITIES", "WssmResult", "wssm", "stiffness_table", "TableRow", "StiffnessTable"]


@dataclass(frozen=True)
class WssmResult:
    """The work space stiffness metric of one mechanism and kinematic solution.

    Attributes
    ----------
    mechanism : Mechanism
    solution : tuple of int
    wssm : float or None
        Mean of ``sv`` over the workspace; None when the workspace is empty.
    points : int
        Number of workspace grid points.
    area : float
        Workspace area (points times cell area).
    workspace : Workspace
    range : StiffnessRange
        Per-point minimum and maximum stiffness.
    infeasible : int
        Points where the springs cannot balance the load (excluded from the mean).
    undefined : int
        Feasible points where ``sv`` is not finite because an extreme ``K_x`` is not positive definite
        (possible with the geometric term); excluded from the mean and counted here, never silent.
    """

    mechanism: Mechanism
    solution: tuple
    wssm: float | None
    points: int
    area: float
    workspace: Workspace = field(repr=False)
    range: StiffnessRange = field(repr=False)
    infeasible: int = 0
    undefined: int = 0

    @property
    def sv(self) -> np.ndarray:
        """``sv`` at the workspace points, shape (M,)."""
        return self.range.sv


def wssm(mechanism: Mechanism, solution, *, resolution: int = DEFAULT_RESOLUTION, space: str = "consistent",
         load=None, geometric: bool = False, method: str = "auto", progress=None,
         grid: Grid | None = None) -> WssmResult:
    """The work space stiffness metric of one kinematic solution.

    Parameters
    ----------
    mechanism : Mechanism
    solution : sequence of int
    resolution : int, optional
        Grid points per axis (default 201).
    space : {"consistent", "paper"}
    load : array-like, shape (2,), optional
    geometric : bool, optional
    method : {"auto", "exact", "general"}
    progress : callable, optional
        ``progress(done, total, what)``, passed on to :func:`stiffness_range`.
    grid : Grid, optional
        The mechanism's :func:`~vsmlab.workspace.reachable_grid`, shared between solutions.

    Returns
    -------
    WssmResult
    """
    sol = parse_solution(solution, mechanism.n_legs)
    ws = workspace(mechanism, sol, resolution, grid=grid)
    # an empty workspace is a valid answer (wssm None, 0 points), never averaged
    rng = stiffness_range(ws.config, load=load, space=space, geometric=geometric, method=method, progress=progress)
    ok = rng.feasible & np.isfinite(rng.sv)
    value = float(np.mean(rng.sv[ok])) if np.any(ok) else None
    return WssmResult(mechanism, sol, value, ws.n_points, ws.area, ws, rng, int(np.sum(~rng.feasible)),
                      int(np.sum(rng.feasible & ~np.isfinite(rng.sv))))


@dataclass(frozen=True)
class TableRow:
    """One cell of a stiffness table: a design and a kinematic solution."""

    design: str
    solution: tuple
    wssm: float | None
    points: int
    area: float
    seconds: float = 0.0

    def as_dict(self) -> dict:
        return {"design": self.design, "solution": list(self.solution),
                "wssm": None if self.wssm is None else round(float(self.wssm), 6),
                "points": int(self.points), "area": round(float(self.area), 8)}


@dataclass(frozen=True)
class StiffnessTable:
    """A table of ``wssm`` over designs and kinematic solutions (the paper's Table 1 layout).

    Attributes
    ----------
    geometry : tuple of float
        ``(r, l, e)``.
    resolution : int
    preload_space : str
    rows : tuple of TableRow
        Designs in the given order, solutions in the paper's column order.
    seconds : float
        Wall time of the whole table.
    """

    geometry: tuple
    resolution: int
    preload_space: str
    rows: tuple
    seconds: float

    def cell(self, design_id: str, solution) -> TableRow:
        sol = tuple(int(s) for s in solution)
        for row in self.rows:
            if row.design == design_id and row.solution == sol:
                return row
        raise KeyError(f"no cell {design_id} {sol}")

    def designs(self) -> list:
        return list(dict.fromkeys(r.design for r in self.rows))

    def as_dict(self) -> dict:
        r, l, e = self.geometry
        return {"geometry": {"r": r, "l": l, "e": e}, "resolution": self.resolution,
                "preload_space": self.preload_space, "rows": [row.as_dict() for row in self.rows]}


def stiffness_table(designs=DESIGN_IDS, *, r: float = DEFAULT_GEOMETRY[0], l: float = DEFAULT_GEOMETRY[1],
                    e: float = DEFAULT_GEOMETRY[2],
                    resolution: int = DEFAULT_RESOLUTION, space: str = "consistent", spring=None,
                    mechanisms: dict | None = None, progress=None,
                    workers: int | None = None) -> StiffnessTable:
    """``wssm`` for every design and kinematic solution: the paper's Table 1 for one geometry.

    Parameters
    ----------
    designs : sequence of str, optional
        Design ids (default all six, in the paper's order).
    r, l, e : float, optional
        Geometry (default the paper's geometry A).
    resolution : int, optional
    space : {"consistent", "paper"}
    spring : SpringLaw, optional
        Law of every spring (default the paper's).
    mechanisms : dict of str to Mechanism, optional
        Use these mechanisms instead of building designs (keys become the row names).
    progress : callable, optional
        ``progress(done, total, "wssm cells")``, called before the first cell and after each one.
    workers : int, optional
        Threads computing cells at once (default: the number of cores).  NumPy releases the GIL in its
        array loops, so cells run in parallel; the results do not depend on the number of workers.

    Returns
    -------
    StiffnessTable
    """
    t_start = time.perf_counter()
    progress = check_progress(progress)
    mechs = dict(mechanisms) if mechanisms is not None else {
        d: design(d, r=r, l=l, e=e, spring=spring) for d in designs}
    grids = {name: reachable_grid(m, resolution) for name, m in mechs.items()}
    cells = [(name, m, sol) for name, m in mechs.items() for sol in m.solutions()]

    def cell(item):
        name, m, sol = item
        t0 = time.perf_counter()
        res = wssm(m, sol, resolution=resolution, space=space, grid=grids[name])
        return TableRow(name, sol, res.wssm, res.points, res.area, time.perf_counter() - t0)

    n_workers = max(1, int(workers if workers is not None else (os.cpu_count() or 1)))
    with ThreadPoolExecutor(max_workers=n_workers) as pool:
        rows = []
        report_progress(progress, 0, len(cells), "wssm cells")
        for row in pool.map(cell, cells):  # in order of the cells
            rows.append(row)
            report_progress(progress, len(rows), len(cells), "wssm cells")
    return StiffnessTable((float(r), float(l), float(e)), int(resolution), space, tuple(rows),
                          time.perf_counter() - t_start)

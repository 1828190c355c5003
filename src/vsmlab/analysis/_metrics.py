"""Stiffness metrics: the stiffness variation ``sv``, the work space stiffness metric ``wssm``, Table 1.

Whole tables run over designs and kinematic solutions (SPEC section 7).

``sv(x) = ln det K_max - ln det K_min`` (natural log).  ``wssm`` is the mean of ``sv`` over the workspace
of one kinematic solution: on the uniform grid the integral ratio of the paper is the mean.  A cell whose
workspace is empty has ``wssm = None`` and 0 points: it is never averaged.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, fields

import numpy as np

from .._constants import MAP_QUANTITIES  # its one definition, a view of the registry of quantities
from .._shared import check_progress, report_progress
from ..model import DEFAULT_GEOMETRY, DESIGN_IDS, design
from ..model import Mechanism, parse_solution
from ._kinematics import Configuration
# the optimiser's light modules only (no compiled kernels); stiffness_range and the kernels where they run
from .certified import POINT_CLASSES, StiffnessRange, closed_forms_only, exact_path_applies, point_classes
from ._pool import worker_pool
from ._preload import as_load
from ._workspace import DEFAULT_RESOLUTION, Grid, Workspace, reachable_grid, workspace

__all__ = ["MAP_QUANTITIES", "WssmResult", "wssm", "stiffness_table", "TableRow", "StiffnessTable", "CellSummary",
           "cell_summary"]


@dataclass(frozen=True)
class WssmResult:
    """The work space stiffness metric of one mechanism and kinematic solution.

    Attributes
    ----------
    mechanism : Mechanism
        The mechanism, as given to :func:`wssm`.
    solution : tuple of int
        Elbow of each leg, 1 or 2, leg 1 first.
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
        Feasible points where ``sv`` is not finite (``unstable + unbounded``; possible with the geometric
        term); excluded from the mean and counted, never silent.
    gap : float
        The largest certificate gap of ``sv`` over the averaged points (see
        :attr:`~vsmlab.analysis.StiffnessRange.gap`): ``wssm`` is within it of the true mean.
    certified : bool
        Every feasible point's extremes are certified to the optimiser's tolerance (or its instability proved).
    unstable : int
        Points where no preload gives a positive definite ``K_x``.
    unbounded : int
        Points where the minimum is ``-inf`` (``sv = +inf``).
    averaged : int
        Points in the mean: ``points = infeasible + unstable + unbounded + averaged``.

    See Also
    --------
    wssm : Builds it.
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
    gap: float = 0.0
    certified: bool = True
    unstable: int = 0
    unbounded: int = 0

    @property
    def averaged(self) -> int:
        """Points in the mean: ``points - infeasible - unstable - unbounded``."""
        return self.points - self.infeasible - self.unstable - self.unbounded

    @property
    def sv(self) -> np.ndarray:
        """``sv`` at the workspace points, in the order of ``workspace.points``."""
        return self.range.sv


def wssm(mechanism: Mechanism, solution, *, resolution: int = DEFAULT_RESOLUTION, space: str = "consistent",
         load=None, geometric: bool = False, method: str = "auto", progress=None,
         grid: Grid | None = None, orientation: float = 0.0) -> WssmResult:
    r"""The work space stiffness metric of one kinematic solution.

    .. math::

        \mathrm{wssm} = \frac{\int_W sv \, dV}{\int_W dV}, \qquad
        sv(x) = \ln\det K_{x,\max} - \ln\det K_{x,\min}

    over the workspace ``W`` of the solution (:func:`workspace`).  On the uniform grid the ratio of
    integrals is the mean of ``sv`` over the workspace points.  For a platform, ``W`` is the
    constant-orientation workspace at ``orientation`` and ``K_x`` is 3x3 (SPEC section 12).

    Parameters
    ----------
    mechanism : Mechanism
        A paper :func:`~vsmlab.model.design` or a mechanism of your own.
    solution : sequence of int or str
        Kinematic solution ``(s_1, ..., s_n)``, entries 1 or 2.
    resolution : int, optional
        Grid points per axis (default 201; entries move by about 0.01 between 201 and 301).
    space : {"consistent", "paper"}, optional
        Preload space (SPEC section 5), default ``consistent``.
    load : array-like, shape (m,), optional
        External force on the end-effector (default zero); a platform takes ``(fx, fy[, mz])``.
    geometric : bool, optional
        Include the geometric stiffness term (default False, as in the paper).
    method : {"auto", "exact", "general"}, optional
        Optimisation path of :func:`stiffness_range`.
    progress : callable or bool, optional
        ``progress(done, total, what)``, passed on to :func:`stiffness_range`. True shows a line on stderr
        (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.
    grid : Grid, optional
        The mechanism's :func:`~vsmlab.analysis.reachable_grid`, shared between solutions (it has its own
        orientation).
    orientation : float, optional
        For a platform: the orientation ``phi`` (radians) of the workspace (default 0).

    Returns
    -------
    WssmResult
        ``wssm`` (None for an empty workspace, which is not an error), the number of points, the area, and
        the per-point workspace and stiffness range.

    Raises
    ------
    SolutionError
        If ``solution`` does not have ``n`` entries of 1 or 2.
    ResolutionError
        For a resolution outside ``[2, 4001]``.
    OptionError
        For an unknown ``space`` or ``method``, or ``method="exact"`` where it does not apply.
    InputError
        If ``load`` is not two finite numbers.

    See Also
    --------
    stiffness_table : ``wssm`` over designs and solutions (Table 1).
    stiffness_range : The per-pose extremes.

    Examples
    --------
    >>> import vsmlab
    >>> res = vsmlab.wssm(vsmlab.design("3R^RR"), (1, 1, 1), resolution=21)
    >>> round(res.wssm, 4), res.points, round(res.area, 4)
    (1.8721, 13, 0.2031)
    >>> res.sv.shape, res.infeasible, res.undefined
    ((13,), 0, 0)

    Legs that cannot meet give an empty workspace, not an error:

    >>> empty = vsmlab.wssm(vsmlab.design("2R^R^R", r=0.2, l=0.2), (1, 1), resolution=21)
    >>> empty.wssm, empty.points
    (None, 0)
    """
    sol = parse_solution(solution, mechanism.n_legs)
    ws = workspace(mechanism, sol, resolution, grid=grid, orientation=orientation)
    # an empty workspace is a valid answer (wssm None, 0 points), never averaged
    from .certified import stiffness_range
    rng = stiffness_range(ws.config, load=load, space=space, geometric=geometric, method=method, progress=progress)
    c = cell_summary(rng)
    return WssmResult(mechanism, sol, c.wssm, ws.n_points, ws.area, ws, rng, c.infeasible, c.unstable + c.unbounded,
                      c.gap, c.certified, c.unstable, c.unbounded)


@dataclass(frozen=True)
class CellSummary:
    """The counts and mean of one cell's workspace points (one mechanism and kinematic solution).

    The four counts partition the workspace: ``points = infeasible + unstable + unbounded + averaged``
    (:data:`~vsmlab.analysis.POINT_CLASSES`).

    Attributes
    ----------
    wssm : float or None
        Mean ``sv`` over the ``averaged`` points; None where there is none.
    points : int
        Workspace grid points.
    infeasible : int
        Points where the springs cannot hold the load.
    unstable : int
        Points where no preload gives a positive definite ``K_x`` (with the geometric term).
    unbounded : int
        Points where the minimum is ``-inf`` and ``sv = +inf`` (with the geometric term).
    gap : float
        The largest certificate gap of ``sv`` over the averaged points.
    certified : bool
        The extremes of every averaged point are certified, and every unstable point's instability proved (an
        unbounded point's ``sv = inf`` is proved by its witness).
    """

    wssm: float | None
    points: int
    infeasible: int
    unstable: int
    unbounded: int
    gap: float
    certified: bool

    @property
    def averaged(self) -> int:
        """Points whose ``sv`` is finite, those in ``wssm``: ``points - infeasible - unstable - unbounded``."""
        return self.points - self.infeasible - self.unstable - self.unbounded


def cell_summary(rng, part=slice(None)) -> CellSummary:
    """The :class:`CellSummary` of the poses ``part`` of a :class:`~vsmlab.analysis.StiffnessRange`.

    Parameters
    ----------
    rng : StiffnessRange
        At workspace points (every pose valid).
    part : slice, optional
        The poses of one cell (default all).

    Returns
    -------
    CellSummary
    """
    code = point_classes(rng.feasible[part], rng.stable[part], rng.minimum.lndet[part], rng.maximum.lndet[part])
    counts = np.bincount(code.astype(np.intp), minlength=len(POINT_CLASSES))
    ok = code == 0
    sv, gap = rng.sv[part], rng.gap[part]
    # what the cell's numbers rest on: the averaged points' extremes and the unstable points' proofs (an
    # unbounded point's sv = inf is proved by its witness, whatever its maximum's gap)
    certified = bool(np.all(rng.certified[part][(code == 0) | (code == 2)]))
    if not np.any(ok):
        return CellSummary(None, int(code.size), int(counts[3]), int(counts[2]), int(counts[1]), 0.0, certified)
    return CellSummary(float(np.mean(sv[ok])), int(code.size), int(counts[3]), int(counts[2]), int(counts[1]),
                       float(np.max(gap[ok])), certified)


@dataclass(frozen=True)
class TableRow:
    """One cell of a stiffness table: a design and a kinematic solution.

    The counts partition the workspace points: ``points = infeasible + unstable + unbounded + averaged``.

    Attributes
    ----------
    design : str
        Design id (or the key of a user mechanism).
    solution : tuple of int
        Kinematic solution.
    wssm : float or None
        Mean ``sv`` over the ``averaged`` points; None where there is none.
    points : int
        Workspace grid points.  The cell is empty only when this is 0.
    area : float
        Workspace area.
    seconds : float
        Wall time of the cell.
    infeasible : int
        Workspace points where the springs cannot hold the load (left out of ``wssm``).
    gap : float
        The largest certificate gap of ``sv`` over the averaged points: ``wssm`` is within it.
    unstable : int
        Points where no preload gives a positive definite ``K_x`` (geometric term; left out of ``wssm``).
    unbounded : int
        Points where ``sv = +inf`` (the minimum is ``-inf``; geometric term; left out of ``wssm``).
    certified : bool
        The extremes of every averaged point are certified, and every unstable point's instability proved
        (:class:`CellSummary`).
    """

    design: str
    solution: tuple
    wssm: float | None
    points: int
    area: float
    seconds: float = 0.0
    infeasible: int = 0
    gap: float = 0.0
    unstable: int = 0
    unbounded: int = 0
    certified: bool = True

    @property
    def averaged(self) -> int:
        """Points in ``wssm``: ``points - infeasible - unstable - unbounded``."""
        return self.points - self.infeasible - self.unstable - self.unbounded

    @property
    def empty(self) -> bool:
        """No workspace point (not: no averaged point)."""
        return self.points == 0

    def as_dict(self) -> dict:
        """The cell as JSON-ready values, every digit (no timing).

        Returns
        -------
        dict
            Keys ``design``, ``solution`` (a list), ``wssm`` (the mean over ``averaged`` points; None where
            there is none), ``points`` (workspace points), ``area``, ``infeasible`` (the load cannot be held),
            ``unstable`` (no positive definite ``K_x``), ``unbounded`` (``sv = inf``), ``averaged``
            (``points`` less the three before), ``gap`` (the worst certificate gap of the averaged points) and
            ``certified``.
        """
        return {"design": self.design, "solution": list(self.solution),
                "wssm": None if self.wssm is None else float(self.wssm),
                "points": int(self.points), "area": float(self.area),
                "infeasible": int(self.infeasible), "unstable": int(self.unstable),
                "unbounded": int(self.unbounded), "averaged": int(self.averaged), "gap": float(self.gap),
                "certified": bool(self.certified)}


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
    load : tuple of float
        The end-effector load of every cell.
    geometric : bool
        Whether the geometric term is included.
    platform : float
        The platform radius of the designs (0: the paper's point end-effector).
    orientation : float
        The platform's orientation (radians) of every constant-orientation workspace.

    See Also
    --------
    stiffness_table : Builds it.
    """

    geometry: tuple
    resolution: int
    preload_space: str
    rows: tuple
    seconds: float
    load: tuple = (0.0, 0.0)
    geometric: bool = False
    platform: float = 0.0
    orientation: float = 0.0

    def cell(self, design_id: str, solution) -> TableRow:
        """The cell of one design and kinematic solution.

        Parameters
        ----------
        design_id : str
            A row name of the table.
        solution : sequence of int
            Kinematic solution.

        Returns
        -------
        TableRow

        Raises
        ------
        KeyError
            If the table has no such cell (a plain ``KeyError``).
        """
        sol = tuple(int(s) for s in solution)
        for row in self.rows:
            if row.design == design_id and row.solution == sol:
                return row
        raise KeyError(f"no cell {design_id} {sol}")

    def designs(self) -> list:
        """The design names of the table, in order, each once.

        Returns
        -------
        list of str
        """
        return list(dict.fromkeys(r.design for r in self.rows))

    def as_dict(self) -> dict:
        """The table as JSON-ready values (no timings), as the command line writes tables to JSON.

        Returns
        -------
        dict
            Keys ``geometry`` (``r``, ``l``, ``e``), ``resolution``, ``preload_space``, ``load``,
            ``geometric_stiffness``, for a platform ``platform`` (its ``radius`` and ``orientation_deg``), and
            ``rows`` (:meth:`TableRow.as_dict` of each cell).
        """
        r, l, e = self.geometry
        out = {"geometry": {"r": r, "l": l, "e": e}, "resolution": self.resolution,
               "preload_space": self.preload_space, "load": [float(v) for v in self.load],
               "geometric_stiffness": bool(self.geometric)}
        if self.platform:
            out["platform"] = {"radius": float(self.platform), "orientation_deg": math.degrees(self.orientation)}
        out["rows"] = [row.as_dict() for row in self.rows]
        return out


def _row_values(rows) -> list:
    """Each :class:`TableRow` of ``rows`` as the tuple of its fields: what a forked worker sends back (plain
    values unpickle whichever copy of this module made them)."""
    return [tuple(getattr(row, f.name) for f in fields(row)) for row in rows]


def stiffness_table(designs=DESIGN_IDS, *, r: float = DEFAULT_GEOMETRY[0], l: float = DEFAULT_GEOMETRY[1],
                    e: float = DEFAULT_GEOMETRY[2],
                    resolution: int = DEFAULT_RESOLUTION, space: str = "consistent", spring=None,
                    mechanisms: dict | None = None, progress=None, workers: int | None = None, load=None,
                    geometric: bool = False, platform: float = 0.0, orientation: float = 0.0,
                    characteristic_length: float | None = None) -> StiffnessTable:
    """``wssm`` for every design and kinematic solution: the paper's Table 1 for one geometry.

    Parameters
    ----------
    designs : sequence of str, optional
        Design ids (default all six, in the paper's order).
    r, l, e : float, optional
        Geometry (default the paper's geometry A, ``r = 0.5, l = 0.25, e = 0.5``).
    resolution : int, optional
        Grid points per axis (default 201).
    space : {"consistent", "paper"}, optional
        Preload space (default ``consistent``).
    spring : SpringLaw, optional
        Law of every spring (default the paper's).
    mechanisms : dict of str to Mechanism, optional
        Use these mechanisms instead of building designs (keys become the row names); ``designs``,
        ``r``, ``l``, ``e`` and ``spring`` are then not used, though ``(r, l, e)`` is still recorded as the
        table's ``geometry``.
    progress : callable or bool, optional
        ``progress(done, total, "wssm cells")``, called before the first cell and as each group of cells ends (a
        mechanism's solutions are computed in ``workers`` batches: see ``workers``). True shows a line on stderr
        (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.
    load : array-like, shape (2,), optional
        End-effector load of every cell (default none); poses where the springs cannot hold it are left out
        of ``wssm`` and counted in :attr:`TableRow.infeasible`.
    geometric : bool, optional
        Include the geometric stiffness term.
    platform : float, optional
        Radius of a platform on every design (SPEC section 12; default 0, the paper's point end-effector).
        Designs with fewer than 3 actuated coordinates cannot hold one (:func:`~vsmlab.model.design` raises).
    orientation : float, optional
        The platform's orientation ``phi`` in radians: every cell is the constant-orientation workspace
        there (default 0).  Also applies to platform mechanisms given in ``mechanisms``.
    characteristic_length : float, optional
        The platform's characteristic length ``L`` of the condition index (default its radius).
    workers : int, optional
        Cells computed at once (default: the number of cores); the results do not depend on the number of
        workers.  The solutions of each mechanism are dealt to ``workers`` groups, each computed in one batch,
        in forked worker processes where ``fork`` exists (Linux), elsewhere in threads: both paths are many
        NumPy calls on arrays of some thousand poses, which hold the GIL for much of their time (Table 1 at
        N = 201 took as long in two threads as in one).  From a program whose other threads hold locks, pass
        ``workers=1``.

    Returns
    -------
    StiffnessTable
        One :class:`TableRow` per design and kinematic solution, designs in the given order, solutions in
        the paper's column order (``s_1`` fastest).

    Raises
    ------
    UnknownDesignError, GeometryError
        For a design id that is not one of :data:`~vsmlab.model.DESIGN_IDS`, or a length that is not a
        positive finite number.
    ResolutionError
        For a resolution outside ``[2, 4001]``.
    OptionError
        For an unknown ``space``.
    TypeError
        If ``progress`` is neither None, a bool nor callable.

    See Also
    --------
    wssm : One cell.
    vsmlab.sweep : The same over grids of geometries.

    Examples
    --------
    The VIA rows do not depend on the solution (SPEC erratum 9.2); the paper prints 1.59 and 3.19:

    >>> import vsmlab
    >>> table = vsmlab.stiffness_table(["R^2RR+R^RR", "2R^2RR"], resolution=21, workers=1)
    >>> for row in table.rows:
    ...     print(row.design, row.solution, round(row.wssm, 4), row.points)
    R^2RR+R^RR (1, 1) 1.5937 22
    R^2RR+R^RR (2, 1) 1.5937 20
    R^2RR+R^RR (1, 2) 1.5937 20
    R^2RR+R^RR (2, 2) 1.5937 22
    2R^2RR (1, 1) 3.1873 22
    2R^2RR (2, 1) 3.1873 20
    2R^2RR (1, 2) 3.1873 20
    2R^2RR (2, 2) 3.1873 22
    >>> round(table.cell("2R^2RR", (2, 1)).wssm, 4)
    3.1873
    """
    from .certified import stiffness_range
    t_start = time.perf_counter()
    progress = check_progress(progress)
    mechs = dict(mechanisms) if mechanisms is not None else {
        d: design(d, r=r, l=l, e=e, spring=spring, platform=platform, characteristic_length=characteristic_length)
        for d in designs}
    f = as_load(load, max([m.dof for m in mechs.values()] + [2]))
    grids = {name: reachable_grid(m, resolution, orientation=orientation if m.platform is not None else 0.0)
             for name, m in mechs.items()}
    n_workers = max(1, int(workers if workers is not None else (os.cpu_count() or 1)))
    # work items: the solutions of a mechanism in n_workers groups, each computed in one batch, since a batch's
    # fixed cost (the NumPy calls of the exact path's edges, of every level of the search's boxes) is then paid
    # once per group, not per cell (4R^RR's 16 cells of geometry B, one process: 0.37 s one by one, 0.24 s in
    # two batches)
    items = []
    certified = []  # the mechanisms on the certified path
    for name, m in mechs.items():
        sols = m.solutions()
        exact, _ = exact_path_applies(m, m.null_dim, f, geometric)
        if not exact:
            certified.append(m)
        size = -(-len(sols) // n_workers)
        items += [(name, m, tuple(sols[i:i + size])) for i in range(0, len(sols), size)]
    n_cells = sum(len(item[2]) for item in items)

    def cells(item):
        """The :class:`TableRow` of each ``(name, mechanism, solutions)``, timed (a group shares its time)."""
        name, m, sols = item
        t0 = time.perf_counter()
        if len(sols) == 1:
            res = wssm(m, sols[0], resolution=resolution, space=space, grid=grids[name], load=f,
                       geometric=geometric)
            return [TableRow(name, sols[0], res.wssm, res.points, res.area, time.perf_counter() - t0,
                             res.infeasible, res.gap, res.unstable, res.unbounded, res.certified)]
        spaces = [workspace(m, sol, resolution, grid=grids[name]) for sol in sols]  # the grid has its orientation
        rng = stiffness_range(Configuration.concatenate([ws.config for ws in spaces]), load=f, space=space,
                              geometric=geometric)
        seconds = (time.perf_counter() - t0) / len(sols)
        out, start = [], 0
        for sol, ws in zip(sols, spaces):
            part = slice(start, start + ws.n_points)
            start += ws.n_points
            c = cell_summary(rng, part)
            out.append(TableRow(name, sol, c.wssm, c.points, ws.area, seconds, c.infeasible, c.gap, c.unstable,
                                c.unbounded, c.certified))
        return out

    # the groups run in forked processes (vsmlab.analysis._pool), which inherit the items and the SEA tables built
    # here first (threads ran Table 1's exact path no faster than one: Table 1 as the two commands 1.40-1.65 s
    # with threads, 1.10-1.35 s forked, alternating runs); the VIA tables (built in the worker) go to the one
    # worker that takes every item with a VIA, first, while the other starts on the rest
    on_certified_path = {id(m) for m in certified}
    via_items = [i for i, (_, m, _) in enumerate(items) if id(m) in on_certified_path and m.has_via]

    def before_fork():
        if not certified:
            return  # the exact path builds no joint table and loads no kernel
        from .certified import joint_tables  # here: the exact path needs no table
        for m in certified:
            if not m.has_via:
                joint_tables(m)
        if not all(closed_forms_only(m, f, geometric) for m in certified):
            # compiled once here (or loaded from the cache) and inherited, not once per worker; a table whose
            # certified cells all have closed forms imports no Numba (a pose they leave open loads the kernels in
            # the worker that searches it)
            from .certified import load_kernels
            load_kernels(control=False)

    with worker_pool(cells, items, workers=n_workers, processes=True, together=via_items,
                     before_fork=before_fork, pack=_row_values) as results:
        done = [None] * len(items)
        n_done = 0
        report_progress(progress, 0, n_cells, "wssm cells")
        for indices, groups in results:
            for i, group in zip(indices, groups):
                done[i] = [row if isinstance(row, TableRow) else TableRow(*row) for row in group]
                n_done += len(group)
            report_progress(progress, n_done, n_cells, "wssm cells")
        rows = [row for group in done for row in group]  # in order of the cells
    return StiffnessTable((float(r), float(l), float(e)), int(resolution), space, tuple(rows),
                          time.perf_counter() - t_start, tuple(float(v) for v in f), bool(geometric),
                          float(platform), float(orientation))

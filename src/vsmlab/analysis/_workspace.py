"""The workspace grid of SPEC section 7 and its mask.

The grid is the square of half-width ``h = max_i(|B_i - c| + r_i + l_i)`` about the centroid ``c`` of the
bases, with ``resolution`` points per axis including both ends (``numpy.linspace``).  The workspace of a
kinematic solution keeps the grid points that every leg reaches and that pass the condition filter.  For a
platform (SPEC section 12) it is the constant-orientation workspace: the platform centres ``(x, y)`` of the
grid at one orientation ``phi`` (``h`` then adds the platform's radius).

Pictures use a second grid, fitted to the workspace (:func:`workspace_fitted`): square cells over the
workspace's bounding box, about :data:`FIGURE_CELLS` across.  ``wssm`` and Table 1 keep the paper's grid.
"""

from __future__ import annotations

import dataclasses
import threading
import weakref
from dataclasses import dataclass

import numpy as np

from .._shared import solution_text
from ..errors import EmptyWorkspaceError, InputError, OptionError, ResolutionError
from ._kinematics import CONDITION_CUTOFF, Configuration, LegSolutions, configure, solve_legs
from ..model import DEFAULT_RESOLUTION, Mechanism, parse_solution

__all__ = ["Workspace", "workspace", "Grid", "reachable_grid", "grid_axes", "check_resolution", "MIN_RESOLUTION", "MAX_RESOLUTION",
           "DEFAULT_RESOLUTION", "FIGURE_CELLS", "fitted_grid", "workspace_fitted", "check_cells", "check_orientation",
           "reach_centres"]

#: Smallest grid resolution per axis: both ends of each axis (a grid cell needs two points per axis).
MIN_RESOLUTION = 2
#: Largest grid resolution per axis (16 million grid points).  Beyond it memory runs out on a laptop.
MAX_RESOLUTION = 4001
#: Bytes per reachable pose held while computing (Jacobians, Hessian-free), for the estimate in errors:
#: 150 float64 values per pose (leg angles, Jacobians and inverses of both elbow solutions, ``A``, work
#: arrays).  Only the message uses it; the limit is :data:`MAX_RESOLUTION`.
_BYTES_PER_POSE = 1200
#: Cells across the longer side of the workspace's bounding box on the grid of a picture (:func:`fitted_grid`).
FIGURE_CELLS = 300
#: Points per axis of the coarse paper grids on which :func:`fitted_grid` looks for the bounding box, in turn
#: (a finer one only if the workspace has no point on the coarser).
_COARSE_RESOLUTIONS = (101, 401)


def check_resolution(resolution) -> int:
    """Validate a grid resolution: an integer in ``[MIN_RESOLUTION, MAX_RESOLUTION]``.

    Parameters
    ----------
    resolution : int
        Grid points per axis, both ends included; an integral float (``41.0``) is accepted.

    Returns
    -------
    int

    Raises
    ------
    ResolutionError
        If it is not an integer, or is outside ``[2, 4001]``: with the allowed range and, for large values,
        the memory the grid would need.
    """
    try:
        n = int(resolution)
        ok = float(resolution) == n
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ResolutionError(f"resolution {resolution!r} must be an integer points-per-axis count")
    if n < MIN_RESOLUTION:
        raise ResolutionError(
            f"resolution {n} is too small; it is points per axis including both ends and must be in "
            f"[{MIN_RESOLUTION}, {MAX_RESOLUTION}]")
    if n > MAX_RESOLUTION:
        gib = n * n * _BYTES_PER_POSE / 2**30
        raise ResolutionError(
            f"resolution {n} gives {n * n:,} grid points and would need about {gib:,.0f} GiB; the largest "
            f"allowed is {MAX_RESOLUTION} ({MAX_RESOLUTION**2:,} points)")
    return n


def check_orientation(mechanism: Mechanism, orientation) -> float:
    """Validate a platform orientation ``phi`` (radians) for a mechanism.

    Parameters
    ----------
    mechanism : Mechanism
    orientation : float
        The platform's orientation in radians; must be 0 for a point end-effector.

    Returns
    -------
    float

    Raises
    ------
    InputError
        If it is not a finite number.
    OptionError
        If it is not 0 for a mechanism without a platform (a point has no orientation).
    """
    try:
        phi = float(orientation)
    except (TypeError, ValueError):
        raise InputError(f"orientation {orientation!r} must be a number (radians)") from None
    if isinstance(orientation, bool) or not np.isfinite(phi):
        raise InputError(f"orientation {orientation!r} must be a finite number (radians)")
    if phi != 0.0 and mechanism.platform is None:
        raise OptionError(f"an orientation applies to a platform only; {mechanism.name} has a point end-effector "
                          "(give it a platform radius, e.g. --platform 0.1)")
    return phi


def grid_axes(mechanism: Mechanism, resolution: int = DEFAULT_RESOLUTION):
    """The x and y axes of the workspace grid.

    Parameters
    ----------
    mechanism : Mechanism
        Sets the centre (the bases' centroid ``c``) and half-width ``h`` (:attr:`Mechanism.half_width`).
    resolution : int, optional
        Points per axis, both ends included (default 201).

    Returns
    -------
    xs, ys : ndarray, shape (resolution,)
        ``numpy.linspace(c - h, c + h, resolution)`` in x and in y.

    Raises
    ------
    ResolutionError
        For a resolution outside ``[MIN_RESOLUTION, MAX_RESOLUTION]``.
    """
    n = check_resolution(resolution)
    c = mechanism.centroid
    h = mechanism.half_width
    return np.linspace(c[0] - h, c[0] + h, n), np.linspace(c[1] - h, c[1] + h, n)


@dataclass(frozen=True)
class Workspace:
    """The workspace of one kinematic solution on the grid.

    Attributes
    ----------
    mechanism : Mechanism
    solution : tuple of int
    xs, ys : ndarray, shape (R,)
        Grid axes.
    mask : ndarray of bool, shape (R, R)
        ``mask[iy, ix]``: the grid point ``(xs[ix], ys[iy])`` is in the workspace.
    config : Configuration
        The kept points (``config.x`` has shape (M, m), in row-major order of ``mask``; ``m = 3`` for a
        platform, all at :attr:`orientation`).
    cell_area : float
        Area of one grid cell.
    reachable : ndarray of bool, shape (R, R), optional
        ``reachable[iy, ix]``: every leg reaches the grid point (before the condition filter); the points
        that the filter dropped are :attr:`filtered`.  None for a workspace made without it.
    fitted : bool, optional
        The grid is fitted to the workspace (:func:`workspace_fitted`), not the paper's grid of SPEC
        section 7 (default False).
    orientation : float, optional
        For a platform, the orientation ``phi`` (radians) of this constant-orientation workspace (default 0).

    With a fitted grid ``xs`` and ``ys`` may differ in length: ``mask`` has shape ``(ys.size, xs.size)``.

    See Also
    --------
    workspace : Builds it on the paper's grid.
    workspace_fitted : Builds it on a grid fitted to the workspace (for pictures).
    """

    mechanism: Mechanism
    solution: tuple
    xs: np.ndarray
    ys: np.ndarray
    mask: np.ndarray
    config: Configuration
    cell_area: float
    reachable: np.ndarray | None = None
    fitted: bool = False
    orientation: float = 0.0

    @property
    def points(self) -> np.ndarray:
        """The kept positions ``(x, y)``, shape (M, 2) (for a platform, its centre; :attr:`poses` adds phi)."""
        return self.config.position

    @property
    def poses(self) -> np.ndarray:
        """The kept poses, shape (M, m): ``points``, with the orientation as a third column for a platform."""
        return self.config.x

    @property
    def n_points(self) -> int:
        """Number of kept grid points ``M``."""
        return int(self.config.n_poses)

    @property
    def area(self) -> float:
        """Workspace area: points times cell area."""
        return self.n_points * self.cell_area

    @property
    def resolution(self) -> int:
        """Grid points per axis ``R`` (along x for a fitted grid, whose axes may differ in length)."""
        return int(self.xs.size)

    @property
    def cell_size(self) -> float:
        """Side of one grid cell along x (the cells of a fitted grid are square)."""
        return float(self.xs[1] - self.xs[0])

    @property
    def filtered(self) -> np.ndarray:
        """Grid points that every leg reaches but the condition filter dropped (singular), shape of ``mask``.

        All False when :attr:`reachable` is unknown.
        """
        if self.reachable is None:
            return np.zeros_like(self.mask)
        return self.reachable & ~self.mask

    def grid_text(self) -> str:
        """Which grid the workspace is on, for figure titles and captions.

        Returns
        -------
        str
            ``"fitted grid, cell side 0.00213"`` or ``"paper grid N=201"``.

        Examples
        --------
        >>> import vsmlab
        >>> vsmlab.workspace(vsmlab.design("2R^R^R"), (1, 2), resolution=41).grid_text()
        'paper grid N=41'
        """
        if self.fitted:
            return f"fitted grid, cell side {self.cell_size:.3g}"
        return f"paper grid N={self.resolution}"

    def _grid_shape_text(self) -> str:
        ny, nx = self.mask.shape
        return f"{nx}x{ny}"

    def require_points(self) -> "Workspace":
        """Return ``self`` if the workspace has a point; for results that need one (maps, drawings).

        Returns
        -------
        Workspace
            ``self``.

        Raises
        ------
        EmptyWorkspaceError
            Saying plainly that the workspace is empty and why (legs that can never meet, or every
            common point filtered as singular), with the geometry to change.
        """
        if self.n_points > 0:
            return self
        from ._kinematics import disjoint_legs
        why = disjoint_legs(self.mechanism)
        if why is None:
            why = (f"no point of the {self._grid_shape_text()} grid is reached by every leg with "
                   f"solution {solution_text(self.solution)} and passes the condition filter")
        raise EmptyWorkspaceError(
            f"the workspace of {self.mechanism.name} with solution {solution_text(self.solution)} is empty: {why}; "
            "there is nothing to compute or draw (try another solution, a finer grid or other lengths)")

    def to_grid(self, values, fill=np.nan) -> np.ndarray:
        """Scatter per-point values back onto the grid.

        Parameters
        ----------
        values : array-like, shape (M, ...)
            One value (or array) per kept point, in the order of :attr:`points`.
        fill : float, optional
            Value of grid points outside the workspace (default NaN).

        Returns
        -------
        ndarray, shape (R, R, ...)
            Float array indexed ``[iy, ix]`` like :attr:`mask`.
        """
        values = np.asarray(values)
        out = np.full(self.mask.shape + values.shape[1:], fill, dtype=float)
        out[self.mask] = values
        return out


@dataclass(frozen=True)
class Grid:
    """The workspace grid of a mechanism and which of its points every leg reaches (any solution).

    Attributes
    ----------
    xs, ys : ndarray, shape (R,)
    points : ndarray, shape (R * R, 2)
        Row-major: ``points[iy * R + ix] = (xs[ix], ys[iy])``.
    reachable : ndarray of bool, shape (R * R,)
        ``|r_i - l_i| <= |P_i - B_i| <= r_i + l_i`` for every leg (the same for every kinematic solution),
        ``P_i`` the point itself or, for a platform, leg ``i``'s attachment point.
    legs : LegSolutions
        Both elbow solutions of every leg at the reachable points, shared by all kinematic solutions.
    orientation : float, optional
        The platform's orientation ``phi`` (radians) at every point (0 for a point end-effector).
    """

    xs: np.ndarray
    ys: np.ndarray
    points: np.ndarray
    reachable: np.ndarray
    legs: LegSolutions
    orientation: float = 0.0


def reachable_grid(mechanism: Mechanism, resolution: int = DEFAULT_RESOLUTION, *, orientation: float = 0.0) -> Grid:
    """The grid of SPEC section 7 with the annulus test of every leg, shared by all kinematic solutions.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism.
    resolution : int, optional
        Points per axis, both ends included (default 201).
    orientation : float, optional
        A platform's orientation ``phi`` in radians (default 0; must be 0 without a platform).

    Returns
    -------
    Grid
        The grid points, which of them every leg reaches, and both elbow solutions of every leg there.

    Raises
    ------
    ResolutionError
        For a resolution outside ``[MIN_RESOLUTION, MAX_RESOLUTION]``.
    InputError, OptionError
        For an orientation that is not finite, or not 0 without a platform.
    """
    phi = check_orientation(mechanism, orientation)
    xs, ys = grid_axes(mechanism, resolution)
    key = (id(mechanism), xs.size, float(phi))
    with _GRIDS_LOCK:
        kept = _GRIDS.get(key)
    if kept is not None and kept[0]() is mechanism:
        return kept[1]
    grid = _grid_on_axes(mechanism, xs, ys, phi)
    if xs.size <= _GRID_KEEP_RESOLUTION:
        try:
            ref = weakref.ref(mechanism, lambda _, key=key: _forget_grid(key))
        except TypeError:  # a mechanism that cannot be referred to weakly is not kept
            return grid
        dropped = []  # released after the lock: see _GRIDS_LOCK
        with _GRIDS_LOCK:
            _GRIDS[key] = (ref, grid)
            while len(_GRIDS) > _GRIDS_KEPT:  # the oldest first, with the workspaces kept on it
                dropped.append(_GRIDS.pop(next(iter(_GRIDS))))
                dropped += _drop_kept_workspaces(dropped[-1][1])
        del dropped
    return grid


#: The grids last computed, by mechanism (its identity, while it lives), resolution and orientation: the
#: command line's cost estimate (:func:`~vsmlab.analysis.certified.estimate_seconds`) and the table after it
#: ask for the same grids of the same mechanisms, and a grid is the same for the same mechanism (frozen) and
#: axes.  A :class:`Grid` is read only by its users (workspaces index it, nothing writes to it).
_GRIDS: dict = {}
#: Guards :data:`_GRIDS` and :data:`_KEPT_WORKSPACES`.  Nothing is let go while it is held (what leaves them is
#: released after it): a kept workspace holds its mechanism, whose end calls :func:`_forget_grid`, which takes
#: the lock.  Re-entrant all the same, for a mechanism that the garbage collector ends inside it.
_GRIDS_LOCK = threading.RLock()
#: Grids kept at most (the designs of a table, with room); the oldest goes first.
_GRIDS_KEPT = 16
#: Grids of more points per axis are not kept: the memory (about 40 bytes per grid point and 1.2 kB per
#: reachable one: some 7 MB at 501) is not worth it for a grid that takes long to use anyway.
_GRID_KEEP_RESOLUTION = 501


def _forget_grid(key) -> None:
    """Drop a kept grid whose mechanism is gone (a weak reference's callback)."""
    with _GRIDS_LOCK:
        kept = _GRIDS.pop(key, None)
        dropped = _drop_kept_workspaces(kept[1]) if kept is not None else []
    del kept, dropped  # after the lock


def reach_centres(mechanism: Mechanism, orientation: float) -> np.ndarray:
    """Per leg, the point that a reachable position lies within ``[|r-l|, r+l]`` of.

    ``B_i``, or for a platform at orientation ``phi`` ``B_i - R(phi) p_i`` (leg ``i`` reaches
    ``P_i = x + R(phi) p_i``): the centres of the annuli whose intersection is the workspace's reach.

    Parameters
    ----------
    mechanism : Mechanism
        With ``n`` legs.
    orientation : float
        A platform's orientation ``phi`` in radians (not used without a platform).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    if mechanism.platform is None:
        return mechanism.bases
    c, s = np.cos(orientation), np.sin(orientation)
    p = mechanism.platform.points
    return mechanism.bases - np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=-1)


def _grid_on_axes(mechanism: Mechanism, xs, ys, orientation: float = 0.0) -> Grid:
    """The :class:`Grid` of the axes ``xs``, ``ys`` (any lengths): the annulus test of every leg."""
    nx, ny = xs.size, ys.size
    pts = np.empty((ny * nx, 2))  # row-major: pts[iy * nx + ix] = (xs[ix], ys[iy])
    pts[:, 0] = np.tile(xs, ny)
    pts[:, 1] = np.repeat(ys, nx)
    # a relative slack of 1e-12 keeps points on the boundary circles despite round-off (cf. REACH_TOL)
    lo = np.abs(mechanism.r - mechanism.l) * (1 - 1e-12)
    hi = (mechanism.r + mechanism.l) * (1 + 1e-12)
    near = np.ones((ny, nx), dtype=bool)
    for (bx, by), a, b in zip(reach_centres(mechanism, orientation), lo, hi):  # a loop over legs, not points
        # the squared distance of every point, from the squares along each axis (the same sums, bit for bit, as
        # on the points: a grid is an outer sum)
        d2 = ((ys - by) ** 2)[:, None] + ((xs - bx) ** 2)[None, :]
        near &= (d2 >= a * a) & (d2 <= b * b)
    near = near.ravel()
    poses = pts[near]
    if mechanism.platform is not None:
        poses = np.column_stack([poses, np.full(poses.shape[0], orientation)])
    return Grid(xs, ys, pts, near, solve_legs(mechanism, poses), float(orientation))


def workspace(mechanism: Mechanism, solution, resolution: int = DEFAULT_RESOLUTION, *,
              condition_cutoff: float = CONDITION_CUTOFF, grid: Grid | None = None,
              orientation: float = 0.0) -> Workspace:
    """Grid points of the workspace of one kinematic solution (SPEC section 7; section 12 for a platform).

    The grid is the square of half-width ``h = max_i(|B_i - c| + r_i + l_i)`` about the bases' centroid ``c``,
    ``resolution`` points per axis; the workspace keeps the points that every leg reaches and whose
    condition index is at least ``condition_cutoff``.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism.
    solution : sequence of int or str
        Kinematic solution ``(s_1, ..., s_n)``, entries 1 or 2.
    resolution : int, optional
        Points per axis, both ends included (default 201).
    condition_cutoff : float, optional
        Threshold of the singularity filter (default :data:`~vsmlab.analysis.CONDITION_CUTOFF`, 1e-4).
    grid : Grid, optional
        The mechanism's :func:`reachable_grid` at this resolution, to share between solutions; when given,
        ``resolution`` and ``orientation`` are ignored (the grid has its own).
    orientation : float, optional
        For a platform: the orientation ``phi`` in radians of the constant-orientation workspace (default 0).

    Returns
    -------
    Workspace
        Possibly empty (``n_points == 0``); :meth:`Workspace.require_points` raises for an empty one.

    Raises
    ------
    SolutionError
        If ``solution`` does not have ``n`` entries of 1 or 2.
    ResolutionError
        For a resolution outside ``[MIN_RESOLUTION, MAX_RESOLUTION]``.
    InputError
        If ``condition_cutoff`` is not in ``[0, 1)``.

    See Also
    --------
    vsmlab.stiffness_range : The stiffness range at ``Workspace.config``.
    vsmlab.wssm : The mean stiffness variation over the workspace.

    Examples
    --------
    >>> import vsmlab
    >>> ws = vsmlab.workspace(vsmlab.design("2R^R^R"), (1, 2), resolution=41)
    >>> ws.mask.shape, ws.n_points, ws.points.shape
    ((41, 41), 91, (91, 2))
    >>> round(ws.cell_area, 6), round(ws.area, 4)
    (0.003906, 0.3555)
    >>> ws.to_grid(ws.config.condition).shape  # per-point values back on the grid, NaN outside
    (41, 41)

    A platform's workspace at one orientation:

    >>> import math
    >>> plat = vsmlab.workspace(vsmlab.design("2R^R^R", platform=0.1), (1, 2), 41, orientation=math.radians(30))
    >>> plat.points.shape[1], plat.poses.shape[1], round(math.degrees(plat.orientation))
    (2, 3, 30)
    """
    sol = parse_solution(solution, mechanism.n_legs)
    if grid is None:
        grid = reachable_grid(mechanism, resolution, orientation=orientation)
    kept = _take_kept_workspace(grid, sol, condition_cutoff)
    if kept is not None:
        return kept
    return _workspace_on_grid(mechanism, sol, grid, condition_cutoff)


def _workspace_on_grid(mechanism: Mechanism, sol: tuple, grid: Grid, condition_cutoff) -> Workspace:
    """The :class:`Workspace` of the parsed solution ``sol`` on ``grid`` (the work of :func:`workspace`)."""
    xs, ys = grid.xs, grid.ys
    # Jacobians are only computed where every leg reaches
    cfg = configure(mechanism, grid.legs.x, sol, condition_cutoff=condition_cutoff, legs=grid.legs)
    keep = np.flatnonzero(grid.reachable)[cfg.valid]
    mask = np.zeros(grid.points.shape[0], dtype=bool)
    mask[keep] = True
    dx = xs[1] - xs[0]
    dy = ys[1] - ys[0]
    shape = (ys.size, xs.size)
    return Workspace(mechanism, sol, xs, ys, mask.reshape(shape), cfg.subset(cfg.valid), float(dx * dy),
                     grid.reachable.reshape(shape), orientation=grid.orientation)


def workspace_size(mechanism: Mechanism, solution, resolution: int = DEFAULT_RESOLUTION) -> int:
    """The number of points of :func:`workspace` ``(mechanism, solution, resolution)``, for a cost estimate.

    The workspace is computed (its condition filter needs the Jacobians) and kept for the first
    :func:`workspace` call that asks for it again, on the same grid (the :func:`reachable_grid` kept for the
    mechanism) with the default condition cutoff: the command line estimates a table's cost from the first
    solution of each design and then computes that same workspace in the table.  It is handed over once (the
    table then owns it: nothing else holds it), so no caller ever shares a :class:`Workspace` with another.

    Parameters
    ----------
    mechanism : Mechanism
    solution : sequence of int or str
        Kinematic solution, entries 1 or 2.
    resolution : int, optional
        Points per axis of the paper's grid (default 201).

    Returns
    -------
    int
        ``workspace(mechanism, solution, resolution).n_points``.

    Raises
    ------
    SolutionError, ResolutionError
        As :func:`workspace`.
    """
    sol = parse_solution(solution, mechanism.n_legs)
    grid = reachable_grid(mechanism, resolution)
    ws = _take_kept_workspace(grid, sol, CONDITION_CUTOFF)
    if ws is None:
        ws = _workspace_on_grid(mechanism, sol, grid, CONDITION_CUTOFF)
    key, dropped = (id(grid), sol), []  # released after the lock: see _GRIDS_LOCK
    with _GRIDS_LOCK:
        # only on a grid that reachable_grid keeps (and so gives the table too): not one too fine or of a
        # mechanism that cannot be referred to weakly
        if any(g is grid for _, g in list(_GRIDS.values())):
            dropped.append(_KEPT_WORKSPACES.pop(key, None))
            _KEPT_WORKSPACES[key] = (weakref.ref(grid), ws)
            while (len(_KEPT_WORKSPACES) > _GRIDS_KEPT
                   or sum(w.n_points for _, w in list(_KEPT_WORKSPACES.values())) > _KEPT_POINTS):
                dropped.append(_KEPT_WORKSPACES.pop(next(iter(_KEPT_WORKSPACES))))  # the oldest first
    del dropped
    return ws.n_points


#: The workspaces :func:`workspace_size` computed, by grid (its identity, while it lives) and solution, each
#: waiting for the one :func:`workspace` call that takes it (at the default condition cutoff).  A kept workspace
#: holds its mechanism, so the kept ones are few: at most :data:`_GRIDS_KEPT`, of :data:`_KEPT_POINTS` points in
#: all (a Table 1 at N = 201 keeps some 16,000), the oldest dropped first, and those of a grid no longer kept
#: (no later call could ask for them on it) dropped with it.  Guarded by ``_GRIDS_LOCK``.
_KEPT_WORKSPACES: dict = {}
#: Workspace points kept at most (some 250 to 400 bytes each: the Jacobians and condition of every pose).
_KEPT_POINTS = 100_000


def _drop_kept_workspaces(grid: Grid) -> list:
    """Remove the workspaces kept on ``grid`` (the caller holds ``_GRIDS_LOCK``) and return them, for the caller
    to let go after the lock."""
    return [_KEPT_WORKSPACES.pop(k, None) for k, (ref, _) in list(_KEPT_WORKSPACES.items()) if ref() is grid]


def _take_kept_workspace(grid: Grid, sol: tuple, condition_cutoff) -> Workspace | None:
    """The workspace :func:`workspace_size` kept for ``grid`` and ``sol``, removed from the kept ones; None if
    there is none, or for a condition cutoff other than the default (the one it was computed with)."""
    if type(condition_cutoff) is not float or condition_cutoff != CONDITION_CUTOFF:
        return None
    with _GRIDS_LOCK:
        if not _KEPT_WORKSPACES:
            return None
        kept = _KEPT_WORKSPACES.pop((id(grid), sol), None)
    if kept is None or kept[0]() is not grid:  # another grid that happens to have the same identity
        return None
    return kept[1]


def check_cells(cells) -> int:
    """Validate the number of cells across a fitted grid: an integer in ``[2, MAX_RESOLUTION - 1]``.

    Parameters
    ----------
    cells : int
        Cells across the longer side of the workspace's bounding box.

    Returns
    -------
    int
        ``cells``, checked.

    Raises
    ------
    ResolutionError
        If it is not an integer or out of range.
    """
    try:
        n = int(cells)
        ok = float(cells) == n
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or not MIN_RESOLUTION <= n <= MAX_RESOLUTION - 1:
        raise ResolutionError(f"cells {cells!r} must be an integer number of grid cells across the workspace in "
                              f"[{MIN_RESOLUTION}, {MAX_RESOLUTION - 1}]")
    return n


def _fitted_axes(lo, hi, cells: int):
    """Axes with square cells over the box ``[lo, hi]``: ``cells`` cells along its longer side, the box centred."""
    size = hi - lo
    h = float(np.max(size)) / cells
    n = np.ceil(size / h - 1e-9).astype(int) + 1  # points per axis, at least the box
    centre = (lo + hi) / 2
    return tuple(centre[k] + h * (np.arange(n[k]) - (n[k] - 1) / 2) for k in range(2))


def fitted_grid(mechanism: Mechanism, solution, cells: int = FIGURE_CELLS, *,
                condition_cutoff: float = CONDITION_CUTOFF, orientation: float = 0.0) -> Grid | None:
    """A grid of square cells fitted to the bounding box of the workspace of one kinematic solution.

    The bounding box is found on a coarse paper grid (101 points per axis, or 401 if the workspace has no
    point on it) and padded by one coarse cell on every side, so the true workspace lies inside it; its
    longer side is then divided into ``cells`` cells, and the shorter side gets as many cells of the same
    size as cover it (centred).

    Parameters
    ----------
    mechanism : Mechanism
    solution : sequence of int or str
        Kinematic solution, entries 1 or 2.
    cells : int, optional
        Cells across the longer side of the box (default :data:`FIGURE_CELLS`, 300).
    condition_cutoff : float, optional
        Threshold of the singularity filter (default 1e-4).
    orientation : float, optional
        A platform's orientation in radians (default 0).

    Returns
    -------
    Grid or None
        None if the workspace has no point on the coarse grids (it is empty, or smaller than their cells).

    Raises
    ------
    SolutionError, ResolutionError, InputError
        As :func:`workspace`, and for ``cells`` outside ``[2, 4000]``.

    See Also
    --------
    workspace_fitted : The workspace on this grid.
    """
    n_cells = check_cells(cells)
    sol = parse_solution(solution, mechanism.n_legs)
    phi = check_orientation(mechanism, orientation)
    for coarse in _COARSE_RESOLUTIONS:
        ws = workspace(mechanism, sol, coarse, condition_cutoff=condition_cutoff, orientation=phi)
        if ws.n_points:
            break
    else:
        return None
    step = np.array([ws.xs[1] - ws.xs[0], ws.ys[1] - ws.ys[0]])
    lo = ws.points.min(axis=0) - step
    hi = ws.points.max(axis=0) + step
    xs, ys = _fitted_axes(lo, hi, n_cells)
    return _grid_on_axes(mechanism, xs, ys, phi)


def workspace_fitted(mechanism: Mechanism, solution, cells: int = FIGURE_CELLS, *,
                     condition_cutoff: float = CONDITION_CUTOFF, orientation: float = 0.0) -> Workspace:
    """The workspace of one kinematic solution on a grid fitted to it, for pictures.

    The paper's grid (:func:`workspace`, SPEC section 7) spans ``±(e + r + l)``, so a small workspace gets
    few cells (``4R^RR`` at geometry A about 45 across at N = 201).  This grid has square cells,
    ``cells`` across the longer side of the workspace's bounding box (:func:`fitted_grid`), and the same
    reach and condition filter.  Use it for figures; ``wssm`` and Table 1 are defined on the paper's grid.

    Parameters
    ----------
    mechanism, solution, cells, condition_cutoff, orientation
        As :func:`fitted_grid`, which places the grid.

    Returns
    -------
    Workspace
        With ``fitted=True``; ``xs`` and ``ys`` may differ in length.  If the workspace has no point on
        the coarse grids, the empty workspace on the paper grid of 401 points per axis (``fitted=False``),
        for which :meth:`Workspace.require_points` raises.

    Raises
    ------
    SolutionError, ResolutionError, InputError
        As :func:`fitted_grid`.

    See Also
    --------
    workspace : The paper's grid.

    Examples
    --------
    >>> import vsmlab
    >>> from vsmlab.analysis import workspace_fitted
    >>> ws = workspace_fitted(vsmlab.design("4R^RR"), (1, 1, 1, 1))
    >>> ws.mask.shape, ws.grid_text()
    ((301, 301), 'fitted grid, cell side 0.00167')
    >>> ws.n_points > 20 * vsmlab.workspace(vsmlab.design("4R^RR"), (1, 1, 1, 1)).n_points
    True
    """
    sol = parse_solution(solution, mechanism.n_legs)
    grid = fitted_grid(mechanism, sol, cells, condition_cutoff=condition_cutoff, orientation=orientation)
    if grid is None:
        return workspace(mechanism, sol, _COARSE_RESOLUTIONS[-1], condition_cutoff=condition_cutoff,
                         orientation=orientation)
    ws = workspace(mechanism, sol, condition_cutoff=condition_cutoff, grid=grid)
    return dataclasses.replace(ws, fitted=True)

"""The workspace grid of SPEC section 7 and its mask.

The grid is the square of half-width ``h = max_i(|B_i - c| + r_i + l_i)`` about the centroid ``c`` of the
bases, with ``resolution`` points per axis including both ends (``numpy.linspace``).  The workspace of a
kinematic solution keeps the grid points that every leg reaches and that pass the condition filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ResolutionError
from .kinematics import CONDITION_CUTOFF, Configuration, configure
from .mechanism import Mechanism, parse_solution

__all__ = ["Workspace", "workspace", "grid_axes", "check_resolution", "MIN_RESOLUTION", "MAX_RESOLUTION",
           "DEFAULT_RESOLUTION"]

DEFAULT_RESOLUTION = 201
MIN_RESOLUTION = 2
#: Largest grid resolution per axis (16 million grid points).  Beyond it memory runs out on a laptop.
MAX_RESOLUTION = 4001
#: Bytes per reachable pose held while computing (Jacobians, Hessian-free), for the estimate in errors.
_BYTES_PER_POSE = 1200


def check_resolution(resolution) -> int:
    """Validate a grid resolution: an integer in ``[MIN_RESOLUTION, MAX_RESOLUTION]``.

    Raises
    ------
    ResolutionError
        With the allowed range and, for large values, the memory the grid would need.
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


def grid_axes(mechanism: Mechanism, resolution: int = DEFAULT_RESOLUTION):
    """The x and y axes of the workspace grid.

    Returns
    -------
    xs, ys : ndarray, shape (resolution,)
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
        The kept points (``config.x`` has shape (M, 2), in row-major order of ``mask``).
    cell_area : float
        Area of one grid cell.
    """

    mechanism: Mechanism
    solution: tuple
    xs: np.ndarray
    ys: np.ndarray
    mask: np.ndarray
    config: Configuration
    cell_area: float

    @property
    def points(self) -> np.ndarray:
        """The kept poses, shape (M, 2)."""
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
        return int(self.xs.size)

    def to_grid(self, values, fill=np.nan) -> np.ndarray:
        """Scatter per-point values, shape (M, ...), back onto the grid, shape (R, R, ...)."""
        values = np.asarray(values)
        out = np.full(self.mask.shape + values.shape[1:], fill, dtype=float)
        out[self.mask] = values
        return out


def workspace(mechanism: Mechanism, solution, resolution: int = DEFAULT_RESOLUTION, *,
              condition_cutoff: float = CONDITION_CUTOFF) -> Workspace:
    """Grid points of the workspace of one kinematic solution (SPEC section 7).

    Parameters
    ----------
    mechanism : Mechanism
    solution : sequence of int
    resolution : int, optional
        Points per axis, both ends included (default 201).
    condition_cutoff : float, optional

    Returns
    -------
    Workspace
    """
    sol = parse_solution(solution, mechanism.n_legs)
    xs, ys = grid_axes(mechanism, resolution)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel()], axis=-1)
    # cheap annulus test first, so that Jacobians are only computed where every leg reaches
    d = np.linalg.norm(pts[:, None, :] - mechanism.bases[None], axis=-1)
    lo = np.abs(mechanism.r - mechanism.l)
    hi = mechanism.r + mechanism.l
    near = np.all((d >= lo * (1 - 1e-12)) & (d <= hi * (1 + 1e-12)), axis=1)
    cfg = configure(mechanism, pts[near], sol, condition_cutoff=condition_cutoff)
    keep = np.flatnonzero(near)[cfg.valid]
    mask = np.zeros(pts.shape[0], dtype=bool)
    mask[keep] = True
    dx = xs[1] - xs[0]
    dy = ys[1] - ys[0]
    return Workspace(mechanism, sol, xs, ys, mask.reshape(X.shape), cfg.subset(cfg.valid), float(dx * dy))

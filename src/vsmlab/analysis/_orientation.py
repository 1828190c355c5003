"""The orientations a platform can reach at each position: the orientation map (SPEC section 12).

For a platform mechanism and one kinematic solution, a pose ``(x, y, phi)`` is reachable when it is in the
constant-orientation workspace at ``phi`` (every leg reaches its attachment point and the condition index
passes the filter).  :func:`orientation_map` samples ``phi`` over the circle at every point of the workspace
grid of SPEC section 7 and reports, per ``(x, y)``, the reachable orientations: their sampled measure and
the longest interval of them (its ends and span).

Public names
------------
OrientationMap   the result: per grid point the span, ends and measure of the reachable orientations
orientation_map  computes it, batched over (point, orientation) pairs in chunks
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, OptionError
from ..model import Mechanism, parse_solution
from ._kinematics import CONDITION_CUTOFF, configure
from ._workspace import check_resolution, grid_axes, reach_centres

__all__ = ["OrientationMap", "orientation_map", "ORIENTATION_SAMPLES", "ORIENTATION_RESOLUTION"]

#: Orientation samples over the circle (2 degree steps).
ORIENTATION_SAMPLES = 180
#: Grid points per axis of an orientation map when none is given (samples times points is the cost).
ORIENTATION_RESOLUTION = 101
#: Poses per batch of the kinematics (bounds the memory: about 1 kB per pose).
_CHUNK = 200_000


@dataclass(frozen=True)
class OrientationMap:
    """The reachable orientations of a platform at every point of a grid, for one kinematic solution.

    Attributes
    ----------
    mechanism : Mechanism
    solution : tuple of int
    xs, ys : ndarray, shape (R,)
        Grid axes (the grid of SPEC section 7).
    phis : ndarray, shape (S,)
        The sampled orientations (radians), ``-pi + 2 pi k / S``.
    count : ndarray of int, shape (R, R)
        Reachable samples at each point, indexed ``[iy, ix]``.
    lo, hi : ndarray, shape (R, R)
        First and last sample (radians) of the longest run of consecutive reachable samples (around the
        circle; ``hi`` may exceed pi when the run wraps); NaN where no orientation is reachable.
    """

    mechanism: Mechanism
    solution: tuple
    xs: np.ndarray
    ys: np.ndarray
    phis: np.ndarray
    count: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @property
    def step(self) -> float:
        """Spacing of the orientation samples (radians)."""
        return 2.0 * math.pi / self.phis.size

    @property
    def reachable(self) -> np.ndarray:
        """Points where some orientation is reachable, shape (R, R)."""
        return self.count > 0

    @property
    def full(self) -> np.ndarray:
        """Points where every sampled orientation is reachable (the platform can turn all the way round)."""
        return self.count == self.phis.size

    @property
    def span(self) -> np.ndarray:
        """``hi - lo`` (radians): the range of the longest interval of reachable orientations, NaN where none.

        Sampled: the true interval is longer by less than two :attr:`step`.  A full circle is ``2 pi``.
        """
        out = self.hi - self.lo
        return np.where(self.full, 2.0 * math.pi, out)

    @property
    def measure(self) -> np.ndarray:
        """Sampled measure of all reachable orientations (radians, ``count * step``), 0 where none."""
        return self.count * self.step

    def at(self, x: float, y: float) -> tuple:
        """``(lo, hi)`` in radians at the grid point nearest ``(x, y)`` (NaN, NaN where none is reachable).

        Parameters
        ----------
        x, y : float

        Returns
        -------
        tuple of float
        """
        ix = int(np.argmin(np.abs(self.xs - x)))
        iy = int(np.argmin(np.abs(self.ys - y)))
        return float(self.lo[iy, ix]), float(self.hi[iy, ix])


def _check_samples(samples) -> int:
    try:
        n = int(samples)
        ok = float(samples) == n and not isinstance(samples, bool)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or not 4 <= n <= 3600:
        raise InputError(f"samples {samples!r} must be an integer number of orientations in [4, 3600]")
    return n


def _longest_runs(ok):
    """Per row of ``ok`` (P, S), the longest circular run of True: its length and its first index."""
    P, S = ok.shape
    doubled = np.concatenate([ok, ok], axis=1)
    run = np.zeros(P, dtype=np.int64)
    best = np.zeros(P, dtype=np.int64)
    best_end = np.zeros(P, dtype=np.int64)
    for j in range(2 * S):  # a loop over orientation samples, each vectorised over every point
        run = np.where(doubled[:, j], run + 1, 0)
        better = run > best
        best = np.where(better, run, best)
        best_end = np.where(better, j, best_end)
    best = np.minimum(best, S)
    start = (best_end - best + 1) % S
    return best, start


def orientation_map(mechanism: Mechanism, solution=None, resolution: int = ORIENTATION_RESOLUTION, *,
                    samples: int = ORIENTATION_SAMPLES, condition_cutoff: float = CONDITION_CUTOFF) -> OrientationMap:
    """For every grid point ``(x, y)``, the orientations ``phi`` at which the platform is in the workspace.

    ``phi`` is sampled at ``samples`` orientations over the circle; at each sample the constant-orientation
    workspace of :func:`~vsmlab.analysis.workspace` decides (every leg reaches its attachment point with the
    elbows of ``solution``, condition index at least ``condition_cutoff``).  The kinematics runs over all
    (point, orientation) pairs that pass the legs' annulus test, batched.

    Parameters
    ----------
    mechanism : Mechanism
        A mechanism with a platform.
    solution : sequence of int or str, optional
        Kinematic solution (default all 1).
    resolution : int, optional
        Grid points per axis (default :data:`ORIENTATION_RESOLUTION`, 101); the grid of SPEC section 7.
    samples : int, optional
        Orientations sampled over the circle (default :data:`ORIENTATION_SAMPLES`, 180: 2 degree steps).
    condition_cutoff : float, optional
        The singularity filter (default 1e-4).

    Returns
    -------
    OrientationMap

    Raises
    ------
    OptionError
        For a mechanism without a platform (a point has no orientation).
    SolutionError, ResolutionError, InputError
        For a bad solution, resolution, number of samples or cut-off.

    Examples
    --------
    >>> import math
    >>> import vsmlab
    >>> from vsmlab.analysis import orientation_map
    >>> om = orientation_map(vsmlab.design("4R^RR", platform=0.1), resolution=21, samples=36)
    >>> om.count.shape, int(om.reachable.sum()) > 0
    ((21, 21), True)
    >>> lo, hi = om.at(0.0, 0.0)
    >>> lo <= 0.0 <= hi
    True
    """
    if mechanism.platform is None:
        raise OptionError(f"an orientation map needs a platform; {mechanism.name} has a point end-effector "
                          "(give it a platform radius, e.g. --platform 0.1)")
    sol = parse_solution([1] * mechanism.n_legs if solution is None else solution, mechanism.n_legs)
    n = check_resolution(resolution)
    S = _check_samples(samples)
    xs, ys = grid_axes(mechanism, n)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel()], axis=-1)  # (P, 2)
    phis = -math.pi + 2.0 * math.pi * np.arange(S) / S
    # the annulus test of every leg for every (point, orientation) pair: (P, S)
    lo_r = np.abs(mechanism.r - mechanism.l) * (1 - 1e-12)
    hi_r = (mechanism.r + mechanism.l) * (1 + 1e-12)
    near = np.ones((pts.shape[0], S), dtype=bool)
    centres = np.stack([reach_centres(mechanism, float(phi)) for phi in phis], axis=0)  # (S, n, 2), a few per leg
    for i in range(mechanism.n_legs):
        d2 = (pts[:, None, 0] - centres[None, :, i, 0]) ** 2 + (pts[:, None, 1] - centres[None, :, i, 1]) ** 2
        near &= (d2 >= lo_r[i] ** 2) & (d2 <= hi_r[i] ** 2)
    ip, js = np.nonzero(near)
    ok = np.zeros_like(near)
    for start in range(0, ip.size, _CHUNK):  # batches of poses, to bound the memory
        sl = slice(start, start + _CHUNK)
        poses = np.column_stack([pts[ip[sl]], phis[js[sl]]])
        cfg = configure(mechanism, poses, sol, condition_cutoff=condition_cutoff)
        ok[ip[sl], js[sl]] = cfg.valid
    count = ok.sum(axis=1)
    length, first = _longest_runs(ok)
    lo = np.where(length > 0, phis[first], np.nan)
    hi = lo + (length - 1) * (2.0 * math.pi / S)
    shape = (ys.size, xs.size)
    return OrientationMap(mechanism, sol, xs, ys, phis, count.reshape(shape), lo.reshape(shape), hi.reshape(shape))

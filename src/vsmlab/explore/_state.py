"""What the explorer computes, as plain functions of plain values (no Bokeh here).

The page's callbacks (:mod:`vsmlab.explore._app`) only read widgets, call these functions and copy their
results into the page, so everything the page shows can be tested without a browser:

- :func:`explorer_mechanism`: a paper design at ``r, l, e``, or a mechanism file scaled by factors;
- :func:`compute_map`: a map quantity over the workspace of one solution (the library's batched
  :func:`~vsmlab.analysis.map_quantity`, timed);
- :func:`compute_pose`: everything at one pose: the inverse kinematics (strict, as ``vsmlab point``), the
  stiffness range, the feasible set of the preload and the slider ranges it gives, the current preload's
  torques, deflections and ``K_x``;
- :func:`error_line`: the one line the command line prints for an error.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog  # here, not at the first pose: its import takes a few tenths of a second

from .._constants import CONTROL_MAP_QUANTITIES, DIRECTION_QUANTITIES, QUANTITY_REGISTRY
from .._shared import solution_text
from ..analysis import (MAP_QUANTITIES, as_load, cartesian_stiffness, configure, joint_stiffness, lndet_2x2,
                        map_quantity, preload_space, stiffness_range, well_conditioned_pose)
from ..errors import InputError, LoadCapacityError, OptionError, VsmlabError
from ..model import DESIGN_IDS, VIA, Mechanism, design, parse_solution, scaled_mechanism

__all__ = ["FILE_DESIGN", "GRIDS", "DEFAULT_N", "MapResult", "PoseState", "explorer_mechanism", "compute_map",
           "compute_pose", "initial_pose", "error_line", "quantities", "QUANTITY_TEXT", "load_capacity_message",
           "design_choices", "canonical_basis", "preload_ranges", "is_slow", "LIVE_SECONDS", "check_explorable",
           "preview_points", "PREVIEW_STRIDE", "PREVIEW_MIN_N"]

#: The design-selector entry of a mechanism file given on the command line.
FILE_DESIGN = "file"
#: Map grids: fitted to the workspace (``N`` points across its bounding box) or the paper's (``N`` per axis).
GRIDS = ("fitted", "paper")
#: Points per axis of the map.
DEFAULT_N = 101

#: Plain-text names of the map quantities (the page has no LaTeX): a view of
#: :data:`~vsmlab._constants.QUANTITY_REGISTRY`.
QUANTITY_TEXT = {q: QUANTITY_REGISTRY[q].text for q in MAP_QUANTITIES + CONTROL_MAP_QUANTITIES}


#: The longest estimated time of a map computed at once, while the page waits; a longer one is computed in the
#: background.  The goal is "live, like ``sv``": 0.2 s to 1 s (issue 23).  The cost model's figures are the slowest
#: of the bench's sampled designs, and overestimate the explorer's default designs: ``4R^RR`` at 101 points
#: across (geometry A), ``compute_map`` took 0.21 s (``k_d``), 0.24 s (``lambda_max``) and 0.33 s (``lambda_min``)
#: at 3b29b8e (0.33, 0.42 and 0.66 s at fef3ce7; 0.14 s for ``sv``); its anisotropy, 6.5 s (7.7 to 9.0 s in
#: Chromium at dc03b73), stays in the background, previewed at 25 points across (0.72 s measured at dc03b73).
LIVE_SECONDS = 2.0

#: A map computed in the background (:func:`is_slow`) first shows a preview on every ``PREVIEW_STRIDE``-th of its
#: points across (a sixteenth of its points: 4R^RR's anisotropy at 101 across, some 11 s, previewed at 25 across
#: in some 0.7 s), certified like every map, then the map itself; a map of fewer than :data:`PREVIEW_MIN_N`
#: points across has none (its preview would be coarser than :data:`PREVIEW_MIN_N` / ``PREVIEW_STRIDE``).
PREVIEW_STRIDE = 4
PREVIEW_MIN_N = 41


def preview_points(n: int) -> int | None:
    """Points across of the preview of a background map of ``n`` points across (None: no preview).

    Parameters
    ----------
    n : int

    Returns
    -------
    int or None
    """
    return int(n) // PREVIEW_STRIDE if int(n) >= PREVIEW_MIN_N else None


def is_slow(quantity: str, load=None, *, mech: Mechanism | None = None, grid: str = "fitted",
            n: int = DEFAULT_N) -> bool:
    """Whether a map is computed in the background: under a load (the certified branch and bound at every point:
    seconds to minutes), or a control quantity whose estimated time on one core exceeds :data:`LIVE_SECONDS`
    (the cost model of :func:`~vsmlab.analysis.certified.estimate_seconds`, on the map's own grid; it counts the
    workspace of the all-``1`` solution, within 1% of the others' for the paper's designs).

    Parameters
    ----------
    quantity : str
        A map quantity (:func:`quantities`).
    load : pair, optional
    mech : Mechanism, optional
        The mechanism, for the estimate; without it every control quantity counts as slow.
    grid, n : as :func:`compute_map`
    """
    if bool(np.any(as_load(load) != 0)):
        return True
    if quantity not in CONTROL_MAP_QUANTITIES:
        return False
    if mech is None:
        return True
    from ..analysis import QUANTITY_BINDINGS
    from ..analysis.certified import estimate_seconds

    cost = estimate_seconds([(mech, 1)], int(n), None, False, quantity=QUANTITY_BINDINGS[quantity].argument,
                            cells=int(n) - 1 if grid == "fitted" else None, cores=1)
    return cost.seconds > LIVE_SECONDS


def quantities() -> tuple:
    """The map quantities the explorer offers: every one of :data:`vsmlab.analysis.MAP_QUANTITIES` and the
    directional ones of stiffness control (``kdir-range``, ``lambda-min-range``, ...)."""
    return tuple(MAP_QUANTITIES) + tuple(q for q in CONTROL_MAP_QUANTITIES if q not in MAP_QUANTITIES)


def error_line(exc: BaseException) -> str:
    """The one line ``vsmlab`` prints on stderr for ``exc`` (:func:`vsmlab.cli.main`), for the page.

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    str
        ``vsmlab: error: MESSAGE`` for a :class:`~vsmlab.errors.VsmlabError`, ``vsmlab: internal error: TYPE:
        FIRST LINE`` for anything else (a bug; the page stays usable).
    """
    if isinstance(exc, VsmlabError):
        return f"vsmlab: error: {exc}"
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return f"vsmlab: internal error: {type(exc).__name__}: {msg}"


def load_capacity_message(mech: Mechanism, load, x) -> str:
    """The message of ``vsmlab point`` for a load no preload can balance at the pose ``x``."""
    caps = ", ".join(f"{c.label} {c.joint.torque_capacity():.6g}" for c in mech.actuated)
    return (f"load {list(load)} at pose {list(x)} is beyond what the springs can balance within "
            f"|gamma| <= gamma_max: no preload keeps every joint torque within its capacity ({caps}); "
            "reduce the load or choose another pose")


# --------------------------------------------------------------------------------------------------
# mechanism
# --------------------------------------------------------------------------------------------------
def explorer_mechanism(design_id: str, r: float, l: float, e: float, base: Mechanism | None = None) -> Mechanism:
    """The mechanism the page shows.

    Parameters
    ----------
    design_id : str
        A paper design id, or :data:`FILE_DESIGN` for ``base``.
    r, l, e : float
        Link lengths and base radius of a design; for a file, scale factors of every leg's ``r`` and ``l``
        and of the bases' distance from their centroid (:func:`~vsmlab.model.scaled_mechanism`).
    base : Mechanism, optional
        The mechanism of ``--mechanism FILE``.

    Returns
    -------
    Mechanism

    Raises
    ------
    GeometryError, OptionError
        For a non-positive length or factor, or a file entry without a file.
    """
    if design_id == FILE_DESIGN:
        if base is None:
            raise OptionError("no mechanism file was given (vsmlab explore --mechanism FILE)")
        check_explorable(base)
        if (r, l, e) == (1.0, 1.0, 1.0):
            return base
        return scaled_mechanism(base, float(r), float(l), float(e))
    return design(design_id, r=float(r), l=float(l), e=float(e))


def check_explorable(mech: Mechanism) -> Mechanism:
    """``mech`` if the explorer can show it: a point end-effector (2 degrees of freedom).

    Raises
    ------
    OptionError
        For a mechanism with a platform (3 degrees of freedom, ``x, y, phi``), which the page does not draw.
    """
    if getattr(mech, "dof", 2) != 2:
        raise OptionError(f"vsmlab explore shows mechanisms whose legs meet at a point end-effector (2 degrees of "
                          f"freedom); {mech.name} has a platform ({mech.dof} degrees of freedom): use vsmlab map "
                          "and vsmlab point for it")
    return mech


def design_choices(base: Mechanism | None = None) -> list:
    """``(value, label)`` of the design selector: the six designs, and the file's mechanism first if given."""
    out = [(d, d) for d in DESIGN_IDS]
    if base is not None:
        out.insert(0, (FILE_DESIGN, f"{base.name} (file)"))
    return out


# --------------------------------------------------------------------------------------------------
# map
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MapResult:
    """A map quantity over a workspace and how long it took.

    Attributes
    ----------
    ws : Workspace
    values : ndarray, shape (M,)
    rng : StiffnessRange
        At ``ws.points``.
    quantity : str
    image : ndarray, shape (ny, nx)
        ``values`` on the grid, NaN outside the workspace (row 0 at the bottom).
    x0, y0, dw, dh : float
        Where the image lies: lower-left corner of its first cell, width and height.
    seconds : float
        Wall time of the computation (workspace and stiffness range).
    load : ndarray, shape (2,)
    """

    ws: object
    values: np.ndarray
    rng: object
    quantity: str
    image: np.ndarray
    x0: float
    y0: float
    dw: float
    dh: float
    seconds: float
    load: np.ndarray

    @property
    def finite(self) -> np.ndarray:
        """The finite values."""
        return self.values[np.isfinite(self.values)]

    @property
    def mean(self) -> float:
        """Mean of the finite values (NaN if none)."""
        f = self.finite
        return float(np.mean(f)) if f.size else math.nan

    @property
    def grid_text(self) -> str:
        """``fitted grid, cell side 0.00213`` or ``paper grid N=101``, with the grid's shape and points."""
        ny, nx = self.ws.mask.shape
        return f"{self.ws.grid_text()}, {nx}x{ny}, {self.ws.n_points:,} points"


def compute_map(mech: Mechanism, solution, quantity: str = "sv", *, grid: str = "fitted", n: int = DEFAULT_N,
                load=None, direction=None) -> MapResult:
    """A map quantity over the workspace of one solution, as ``vsmlab map`` computes it, timed.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int
    quantity : str
        One of :func:`quantities`.
    grid : {"fitted", "paper"}
        ``fitted``: ``n - 1`` square cells across the workspace's bounding box (``vsmlab map --cells``);
        ``paper``: the grid of Table 1 with ``n`` points per axis (``vsmlab map --resolution``).
    n : int
        Points across.
    load : pair, optional
        End-effector load of the map (every point then takes the certified branch and bound).
    direction : float, optional
        The direction of ``kdir-range`` in degrees from the x axis (ignored by the other quantities).

    Returns
    -------
    MapResult
        ``rng`` is a :class:`~vsmlab.analysis.DirectionalRange` for a control quantity.

    Raises
    ------
    EmptyWorkspaceError
        If the workspace has no grid point (the message of ``vsmlab map``).
    OptionError, ResolutionError
        For an unknown quantity or grid, or a bad ``n``.
    """
    if grid not in GRIDS:
        raise OptionError(f"unknown grid {grid!r}; allowed: {', '.join(GRIDS)}")
    f = as_load(load)
    loaded = f if np.any(f != 0) else None
    extra = {"load": loaded,
             "direction": (None if direction is None else float(direction)) if quantity in DIRECTION_QUANTITIES else None}
    t = time.perf_counter()
    if grid == "fitted":
        ws, values, _, rng = map_quantity(mech, solution, quantity, cells=int(n) - 1, **extra)
    else:
        ws, values, _, rng = map_quantity(mech, solution, quantity, int(n), **extra)
    seconds = time.perf_counter() - t
    dx, dy = ws.xs[1] - ws.xs[0], ws.ys[1] - ws.ys[0]
    image = ws.to_grid(values)
    image[~np.isfinite(image)] = np.nan
    return MapResult(ws, values, rng, quantity, image, float(ws.xs[0] - dx / 2), float(ws.ys[0] - dy / 2),
                     float(ws.xs.size * dx), float(ws.ys.size * dy), seconds, f)


# --------------------------------------------------------------------------------------------------
# preload: a basis that does not depend on the SVD's choice, and the feasible set
# --------------------------------------------------------------------------------------------------
def canonical_basis(basis) -> np.ndarray:
    """An orthonormal basis of the span of ``basis`` (p x d) that depends on the span only.

    Gram-Schmidt on the columns of the projector ``P = N N^T`` in joint order: for ``d = 1`` the preload
    direction that raises the first joint's torque (where it has one), so a slider keeps its meaning as the
    pose moves, whatever sign the SVD of the library chose.
    """
    N = np.asarray(basis, dtype=float)
    p, d = N.shape
    if d == 0:
        return N.copy()
    P = N @ N.T
    cols = []
    for j in range(p):
        v = P[:, j].copy()
        for c in cols:
            v -= (c @ v) * c
        norm = float(np.linalg.norm(v))
        if norm > 0.3 * math.sqrt(max(P[j, j], 0.0)) and norm > 1e-6:
            cols.append(v / norm)
        if len(cols) == d:
            break
    return np.stack(cols, axis=1)


def _interval(b, t0, caps):
    """``{s : |t0_j + b_j s| <= caps_j for all j}`` as ``(lo, hi)``; ``lo > hi`` if empty."""
    lo, hi = -math.inf, math.inf
    for bj, tj, cj in zip(b, t0, caps):
        if abs(bj) < 1e-12:
            if abs(tj) > cj * (1 + 1e-9):
                return math.inf, -math.inf
            continue
        a, c = (-cj - tj) / bj, (cj - tj) / bj
        lo, hi = max(lo, min(a, c)), min(hi, max(a, c))
    return lo, hi


def _projection(B, t0, caps, k):
    """Range of coordinate ``k`` of ``u`` over ``{u : |t0 + B u| <= caps}`` (a linear programme)."""
    d = B.shape[1]
    A_ub = np.vstack([B, -B])
    b_ub = np.concatenate([caps - t0, caps + t0])
    out = []
    for sign in (1.0, -1.0):
        c = np.zeros(d)
        c[k] = sign
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * d, method="highs")
        if res.status != 0:
            return math.inf, -math.inf
        out.append(float(res.x[k]))
    return out[0], out[1]


def preload_ranges(B, t0, caps, u):
    """Slider ranges of the preload coordinates at a pose, and ``u`` moved into them.

    Coordinate 1 ranges over the projection of the feasible set ``F = {u : |t0 + B u| <= caps}``; coordinate
    ``k`` over the projection of the slice of ``F`` where the coordinates before it are fixed; the last one
    over an interval.  Taking each coordinate of ``u`` into its range in turn gives a point of ``F``.

    Parameters
    ----------
    B : ndarray, shape (p, d)
    t0 : ndarray, shape (p,)
    caps : ndarray, shape (p,)
    u : array-like, shape (d,)
        The wanted preload.

    Returns
    -------
    u : ndarray, shape (d,)
        Feasible.
    ranges : list of (lo, hi)

    Raises
    ------
    LoadCapacityError
        If ``F`` is empty.
    """
    B = np.asarray(B, dtype=float)
    t0 = np.asarray(t0, dtype=float)
    d = B.shape[1]
    u = np.array(u, dtype=float).reshape(d)
    ranges = []
    for k in range(d):
        t = t0 + B[:, :k] @ u[:k]
        lo, hi = _interval(B[:, k], t, caps) if k == d - 1 else _projection(B[:, k:], t, caps, 0)
        if not lo <= hi + 1e-12:
            raise LoadCapacityError("the preload's feasible set is empty at this pose")
        hi = max(lo, hi)
        ranges.append((float(lo), float(hi)))
        u[k] = min(max(u[k], lo), hi)
    return u, ranges


def _deflections(mech: Mechanism, tau, lam):
    """Spring deflections (in ``mech.spring_labels`` order) at torques ``tau`` (p,), VIA co-contractions ``lam``.

    A VIA at net torque ``t`` has spring torques ``t_1 = t/2 + m`` and ``t_2 = m - t/2`` (``t_1 - t_2 = t``), both
    within ``T = s(gamma_max)``: the common part ``m`` ranges over ``|m| <= T - |t|/2``.  Its co-contraction
    ``lam`` in ``[0, 1]`` sets ``m = lam (T - |t|/2)``: 0 none (the springs share the torque), 1 the most.  (A
    negative ``m`` gives the same stiffness: spring laws are odd, so their stiffness is even.)
    """
    out, v = [], 0
    for j, c in enumerate(mech.actuated):
        spring = c.joint.spring
        if isinstance(c.joint, VIA):
            T = float(spring.torque_max)
            t = float(np.clip(tau[j], -2 * T, 2 * T))
            m = float(lam[v]) * max(T - abs(t) / 2, 0.0)
            t1, t2 = np.clip([t / 2 + m, m - t / 2], -T, T)
            out += [float(spring.inverse(np.array(t1), clip=True)), float(spring.inverse(np.array(t2), clip=True))]
            v += 1
        else:
            out.append(float(spring.inverse(np.array(tau[j]), clip=True)))
    return np.array(out)


def _cocontraction_of(mech: Mechanism, tau, gamma):
    """The co-contraction in ``[0, 1]`` of each VIA (see :func:`_deflections`) at torques ``tau``, deflections
    ``gamma``."""
    lam, col = [], 0
    for j, c in enumerate(mech.actuated):
        if isinstance(c.joint, VIA):
            spring = c.joint.spring
            T = float(spring.torque_max)
            m = 0.5 * float(spring.torque(gamma[col]) + spring.torque(gamma[col + 1]))
            room = max(T - abs(float(tau[j])) / 2, 0.0)
            lam.append(0.0 if room <= 1e-15 else float(np.clip(abs(m) / room, 0.0, 1.0)))
        col += c.joint.n_springs
    return np.array(lam)


# --------------------------------------------------------------------------------------------------
# pose
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PoseState:
    """Everything the page shows at one pose.

    Attributes
    ----------
    mechanism : Mechanism
    solution : tuple of int
    x : ndarray, shape (2,)
    load : ndarray, shape (2,)
    config : Configuration
        One pose.
    rng : StiffnessRange
        One pose: the min and max over the preload.
    basis : ndarray, shape (p, d)
        The preload directions of the sliders (:func:`canonical_basis`).
    particular : ndarray, shape (p,)
        ``tau_0 = A^+T f``.
    caps : ndarray, shape (p,)
        Torque capacity of every actuated joint.
    gamma_max : ndarray, shape (n_springs,)
    preload : ndarray, shape (d,)
        The current preload (feasible).
    preload_ranges : list of (lo, hi)
    cocontraction : ndarray, shape (v,)
        The current co-contraction of each VIA in ``[0, 1]``.
    torque, deflection : ndarray, shape (p,), (n_springs,)
        At the current preload.
    K : ndarray, shape (2, 2)
        ``K_x`` at the current preload.
    preload_min, preload_max : ndarray, shape (d,)
        The preload of the minimum and of the maximum, in the sliders' coordinates.
    cocontraction_min, cocontraction_max : ndarray, shape (v,)
    seconds : float
        Wall time of the computation.
    """

    mechanism: Mechanism
    solution: tuple
    x: np.ndarray
    load: np.ndarray
    config: object
    rng: object
    basis: np.ndarray
    particular: np.ndarray
    caps: np.ndarray
    gamma_max: np.ndarray
    preload: np.ndarray
    preload_ranges: list
    cocontraction: np.ndarray
    torque: np.ndarray
    deflection: np.ndarray
    K: np.ndarray
    preload_min: np.ndarray
    preload_max: np.ndarray
    cocontraction_min: np.ndarray
    cocontraction_max: np.ndarray
    seconds: float

    @property
    def lndet(self) -> float:
        """``ln det K_x`` at the current preload."""
        return float(lndet_2x2(self.K[None])[0])

    @property
    def lndet_min(self) -> float:
        return float(self.rng.minimum.lndet[0])

    @property
    def lndet_max(self) -> float:
        return float(self.rng.maximum.lndet[0])

    @property
    def sv(self) -> float:
        return float(self.rng.sv[0])

    @property
    def condition(self) -> float:
        return float(self.config.condition[0])

    @property
    def n_via(self) -> int:
        return sum(isinstance(c.joint, VIA) for c in self.mechanism.actuated)

    def numbers(self) -> dict:
        """The numbers of the pose as plain Python values (the page's table, the JSON download).

        Returns
        -------
        dict
            Keys ``design``, ``solution`` (text), ``r``, ``l`` (of leg 1), ``e`` (its base's distance from the
            bases' centroid), ``x``, ``y``, ``load``, ``condition_index``, ``lndet_min``,
            ``lndet_max``, ``lndet``, ``sv``, ``K_min``, ``K_max``, ``K``, ``preload``, ``cocontraction``,
            ``torque`` and ``deflection`` (dicts by joint and spring label), ``torque_capacity``,
            ``gamma_max``; non-finite numbers are None.
        """
        mech = self.mechanism
        coords = [c.label for c in mech.actuated]

        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "design": mech.name, "solution": solution_text(self.solution),
            "r": num(mech.r[0]), "l": num(mech.l[0]), "e": num(np.linalg.norm(mech.bases[0] - mech.centroid)),
            "x": num(self.x[0]), "y": num(self.x[1]), "load": [num(v) for v in self.load],
            "condition_index": num(self.condition), "lndet_min": num(self.lndet_min),
            "lndet_max": num(self.lndet_max), "lndet": num(self.lndet), "sv": num(self.sv),
            "K_min": [[num(v) for v in row] for row in self.rng.minimum.K[0]],
            "K_max": [[num(v) for v in row] for row in self.rng.maximum.K[0]],
            "K": [[num(v) for v in row] for row in self.K],
            "preload": [num(v) for v in self.preload], "cocontraction": [num(v) for v in self.cocontraction],
            "torque": {c: num(t) for c, t in zip(coords, self.torque)},
            "torque_capacity": {c: num(t) for c, t in zip(coords, self.caps)},
            "deflection": {s: num(g) for s, g in zip(mech.spring_labels, self.deflection)},
            "gamma_max": {s: num(g) for s, g in zip(mech.spring_labels, self.gamma_max)},
        }


def initial_pose(mech: Mechanism, solution) -> np.ndarray:
    """The pose the page starts at: :func:`~vsmlab.analysis.well_conditioned_pose` (as ``vsmlab draw``)."""
    return well_conditioned_pose(mech, solution)


def _check_fraction(values, n: int, what: str) -> np.ndarray:
    lam = np.zeros(n) if values is None else np.asarray(values, dtype=float).reshape(-1)
    if lam.size != n:
        raise InputError(f"{what}: expected {n} values, got {lam.size}")
    return np.clip(np.nan_to_num(lam, nan=0.0), 0.0, 1.0)


def compute_pose(mech: Mechanism, solution, x, *, load=None, preload=None, cocontraction=None,
                 reuse: PoseState | None = None) -> PoseState:
    """Everything at one pose, as ``vsmlab point`` computes it, and the state of the current preload.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int
    x : pair
        The end-effector pose.
    load : pair, optional
        End-effector load (default none).
    preload : array-like, shape (d,), optional
        The wanted preload in the sliders' coordinates (default zero); moved into the feasible set.
    cocontraction : array-like, shape (v,), optional
        The wanted co-contraction of each VIA in ``[0, 1]`` (0: none, the default; 1: the most the torque
        leaves room for).
    reuse : PoseState, optional
        A state of the same mechanism (the same object), solution, pose and load: its kinematics and
        stiffness range are taken over, and only the preload's state is computed (a preload slider moved).

    Returns
    -------
    PoseState

    Raises
    ------
    UnreachablePoseError, SingularPoseError
        For a pose outside the workspace (the messages of ``vsmlab point --at``).
    LoadCapacityError
        If no preload balances the load at the pose (the message of ``vsmlab point --load``).
    """
    t = time.perf_counter()
    sol = parse_solution(solution, mech.n_legs)
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.shape != (2,) or not np.all(np.isfinite(x)):
        raise InputError(f"the pose must be two finite numbers x, y, got {x.tolist()}")
    f = as_load(load)
    loaded = f if np.any(f != 0) else None
    if (reuse is not None and reuse.mechanism is mech and reuse.solution == sol and np.array_equal(reuse.x, x)
            and np.array_equal(reuse.load, f)):
        cfg, rng, B, t0 = reuse.config, reuse.rng, reuse.basis, reuse.particular
    else:
        cfg = configure(mech, x[None], sol, strict=True)
        rng = stiffness_range(cfg, load=loaded)
        if not rng.feasible[0]:
            raise LoadCapacityError(load_capacity_message(mech, [float(v) for v in f], [float(v) for v in x]))
        space = preload_space(cfg, "consistent", f)
        B = canonical_basis(space.basis[0])
        t0 = space.particular[0]
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    d = B.shape[1]
    u = np.zeros(d) if preload is None else np.nan_to_num(np.asarray(preload, dtype=float).reshape(-1), nan=0.0)
    if u.size != d:
        raise InputError(f"the preload has {d} coordinates at this mechanism, got {u.size}")
    u, ranges = preload_ranges(B, t0, caps, u)
    n_via = sum(isinstance(c.joint, VIA) for c in mech.actuated)
    lam = _check_fraction(cocontraction, n_via, "co-contraction")
    tau = t0 + B @ u
    gamma = _deflections(mech, tau, lam)
    K = cartesian_stiffness(cfg.A, joint_stiffness(mech, gamma)[None])[0]
    extremes = []
    for e in (rng.minimum, rng.maximum):
        tau_e = e.torque[0]
        extremes += [B.T @ (tau_e - t0), _cocontraction_of(mech, tau_e, e.deflection[0])]
    gmax = np.array([c.joint.spring.gamma_max for c in mech.actuated for _ in range(c.joint.n_springs)])
    return PoseState(mech, sol, x, f, cfg, rng, B, t0, caps, gmax, u, ranges, lam, tau, gamma, K,
                     extremes[0], extremes[2], extremes[1], extremes[3], time.perf_counter() - t)

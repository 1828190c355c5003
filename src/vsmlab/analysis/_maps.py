"""Per-point quantities over a workspace, the numbers behind the maps of :mod:`vsmlab.viz`.

Public functions
----------------
check_quantity         the canonical name of a map quantity, or OptionError
map_quantity           ``lndet-min``, ``lndet-max``, ``sv``, ``condition`` or a control quantity
                       (``kdir-range``, ``lambda-min-range``, ...) over a workspace
well_conditioned_pose  a well-conditioned pose near the workspace centre (the default pose of a schematic)

No Matplotlib here: this module only computes.
"""

from __future__ import annotations

import numpy as np

from .._constants import DIRECTION_QUANTITIES, MAP_QUANTITIES
from .._shared import check_progress, solution_text
from ..errors import EmptyWorkspaceError, OptionError
from ..model import Mechanism, parse_solution
from ._kinematics import leg_forward_kinematics
from ._quantities import QUANTITY_BINDINGS
from ._workspace import DEFAULT_RESOLUTION, check_resolution, workspace, workspace_fitted

__all__ = ["QUANTITY_LABELS", "check_quantity", "map_quantity", "well_conditioned_pose", "require_two_dof"]

#: Colour-bar labels of the quantities of :data:`MAP_QUANTITIES` and
#: :data:`~vsmlab._constants.CONTROL_MAP_QUANTITIES`: a view of :data:`~vsmlab._constants.QUANTITY_REGISTRY`.
QUANTITY_LABELS = {name: b.quantity.label for name, b in QUANTITY_BINDINGS.items()}


def check_quantity(quantity) -> str:
    """The canonical name of a map quantity (case and surrounding blanks ignored).

    Parameters
    ----------
    quantity : str
        One of :data:`MAP_QUANTITIES` (``"lndet-min"``, ``"lndet-max"``, ``"sv"``, ``"condition"``) or of
        :data:`~vsmlab._constants.CONTROL_MAP_QUANTITIES` (``"kdir-range"``, ``"lambda-min-range"``,
        ``"lambda-max-range"``, ``"anisotropy-range"``).

    Returns
    -------
    str
        The quantity, lower case and stripped.

    Raises
    ------
    OptionError
        For any other value, listing the allowed ones.
    """
    q = str(quantity).strip().lower()
    if q not in QUANTITY_BINDINGS:
        raise OptionError(f"unknown quantity {quantity!r}; allowed: {', '.join(QUANTITY_BINDINGS)}")
    return q


def map_quantity(mech: Mechanism, solution, quantity: str, resolution: int = DEFAULT_RESOLUTION,
                 space: str = "consistent", *, cells: int | None = None, load=None, geometric: bool = False,
                 direction=None, orientation: float = 0.0, progress=None, workers: int = 1):
    """A quantity over the workspace of one kinematic solution.

    On the paper's grid of ``resolution`` points per axis (SPEC section 7, the grid of ``wssm``), or, with
    ``cells``, on a grid fitted to the workspace (:func:`~vsmlab.analysis.workspace_fitted`), as pictures use.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,)
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}
        Minimised or maximised ``ln det K_x``, the stiffness variation ``sv`` or the condition index
        ``1 / cond(A^T A)`` (``ws.config.condition``).
    resolution : int, optional
        Grid points per axis of the paper's grid (default 201); ignored with ``cells``.
    space : {"consistent", "paper"}
        Preload space of the optimisation.
    cells : int, optional
        Use the fitted grid with this many square cells across the workspace's bounding box (e.g.
        :data:`~vsmlab.analysis.FIGURE_CELLS`, 300) instead of the paper's grid.

    load : array-like, shape (2,), optional
        End-effector load (default none); points that cannot hold it get NaN.
    geometric : bool, optional
        Include the geometric stiffness term.
    direction : float, optional
        For ``kdir-range`` (and only for it): the direction in degrees from the x axis.
    orientation : float, optional
        For a platform: the orientation ``phi`` in radians of the constant-orientation workspace (default 0).
        A platform's control quantities are those of its scaled ``K' = D K_X D`` (SPEC section 12).
    progress : callable or bool, optional
        ``progress(done, total, what)`` as the computation proceeds: ``"extremes"`` (0 to 2) of the
        ``ln det`` range, ``"directional poses"`` of a control quantity's range (both extremes of every pose).
        True shows a line on stderr (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.
    workers : int, optional
        Forked worker processes that share the poses of the certified branch and bound (``directional_range``'s
        and ``stiffness_range``'s ``workers``; default 1; the same map for any count).  The exact path of
        ``ln det`` runs in this process.

    Returns
    -------
    ws : Workspace
        With ``M`` points: ``ws.points`` has shape (M, 2).
    values : ndarray, shape (M,)
        The quantity at ``ws.points``.
    label : str
        Colour-bar label of the quantity (:data:`QUANTITY_LABELS`).
    range : StiffnessRange or DirectionalRange
        The stiffness range at ``ws.points`` (also for ``condition``, so ellipses can be drawn); for a control
        quantity its certified :class:`~vsmlab.analysis.DirectionalRange` (the span is
        ``maximum.value - minimum.value``).

    Raises
    ------
    OptionError
        For an unknown quantity, or a direction missing (``kdir-range``) or given to another quantity.
    InputError
        For a NaN direction.
    EmptyWorkspaceError
        If no grid point is in the workspace.
    """
    q = check_quantity(quantity)
    binding = QUANTITY_BINDINGS[q]
    if binding.quantity.direction:
        if direction is None:
            raise OptionError(f"{q} needs a direction: degrees from the x axis (--direction DEG)")
        from .certified import check_direction
        check_direction(direction)
    elif direction is not None:
        raise OptionError(f"a direction applies to {', '.join(DIRECTION_QUANTITIES)} only, not to {q}")
    if binding.quantity.two_dof:
        require_two_dof(mech, q)
    sol = parse_solution(solution, mech.n_legs)
    if cells is None:
        ws = workspace(mech, sol, check_resolution(resolution), orientation=orientation)
    else:
        ws = workspace_fitted(mech, sol, cells, orientation=orientation)
    if ws.n_points == 0:
        raise EmptyWorkspaceError(
            f"{mech.name} solution {solution_text(sol)} has no workspace point on the "
            f"{ws.resolution}x{ws.resolution} grid; try another solution, other link lengths or a finer resolution")
    values, rng = binding.compute(ws, space=space, load=load, geometric=geometric, direction=direction,
                                  progress=check_progress(progress), workers=workers)
    return ws, values, binding.quantity.label, rng


def require_two_dof(mech: Mechanism, what: str) -> None:
    """Raise unless ``mech`` has a point end-effector: ``what`` (a quantity) is defined for 2-DOF mechanisms only.

    Parameters
    ----------
    mech : Mechanism
    what : str
        What was asked for, for the message (``"kdir-range"``, ``"--direction"``).

    Raises
    ------
    OptionError
        For a platform mechanism.
    """
    if mech.platform is not None:
        raise OptionError(f"{what} is defined for 2-DOF mechanisms only; {mech.name} has a platform (3-DOF): "
                          "its control ranges (vsmlab map --quantity kdir-range, ..., vsmlab point --direction, "
                          "vsmlab reach) are computed, the inverse problem (vsmlab preload) is not")


def well_conditioned_pose(mech: Mechanism, solution=None, resolution: int = 41, *,
                          orientation: float = 0.0) -> np.ndarray:
    """A well-conditioned pose near the workspace centre, the default pose of :func:`vsmlab.viz.draw_mechanism`.

    Among the points of a coarse workspace grid whose condition index is at least half the best (and, where
    there are such points, whose joints are at least ``0.6 min(r, l)`` apart, so the drawing is legible),
    the one closest to the centroid of the bases.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,), optional
        Default all 1.
    resolution : int, optional
        Points per axis of the coarse grid (default 41).
    orientation : float, optional
        For a platform: its orientation in radians (default 0).

    Returns
    -------
    x : ndarray, shape (m,)
        ``(x, y)``, or ``(x, y, phi)`` for a platform.

    Raises
    ------
    EmptyWorkspaceError
        If the coarse grid has no workspace point.
    """
    sol = parse_solution([1] * mech.n_legs if solution is None else solution, mech.n_legs)
    ws = workspace(mech, sol, resolution, orientation=orientation)
    if ws.n_points == 0:
        raise EmptyWorkspaceError(
            f"{mech.name} solution {solution_text(sol)} has no workspace point on a "
            f"{resolution}x{resolution} grid; give the pose explicitly")
    cfg = ws.config
    good = cfg.condition >= 0.5 * cfg.condition.max()
    # keep the drawing legible: no two joints (elbows, end-effector or attachment points, bases) nearly on top
    # of each other
    _, elbows = leg_forward_kinematics(mech.bases[None], mech.r[None], mech.l[None], cfg.theta, cfg.phi)
    ends = cfg.position[:, None, :] if cfg.ends is None else cfg.ends
    joints = np.concatenate([elbows, ends, np.broadcast_to(mech.bases, elbows.shape)], axis=1)
    d = np.linalg.norm(joints[:, :, None, :] - joints[:, None, :, :], axis=-1)
    d[:, np.arange(d.shape[1]), np.arange(d.shape[1])] = np.inf
    clear = np.min(d, axis=(1, 2)) >= 0.6 * float(min(mech.r.min(), mech.l.min()))
    if np.any(good & clear):
        good &= clear
    pts = ws.poses[good]
    k = int(np.argmin(np.linalg.norm(pts[:, :2] - mech.centroid, axis=1)))
    return pts[k].copy()

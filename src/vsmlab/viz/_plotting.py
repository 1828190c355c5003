"""Matplotlib figures: workspace maps, stiffness ellipses, mechanism schematics and the paper's Figures 1, 3, 4.

Every function builds :class:`matplotlib.figure.Figure` objects directly (no ``pyplot`` and its global
state), so it works headless and never changes the backend a user chose.  A function that takes ``ax=``
draws into that axes and returns the figure it belongs to; without it, a new figure is made.

Public functions
----------------
plot_map            heat map of per-point values over a workspace (bases, base circle, outline, ellipses)
map_quantity        compute ``lndet-min``, ``lndet-max``, ``sv`` or ``condition`` over a workspace
map_figure          the two above in one call, with a descriptive title
figure4             the paper's Figure 4: min and max ``ln det K_x`` of ``4R^RR`` on one colour scale
draw_mechanism      a schematic at a pose: ground, links, joints, SEA (single) and VIA (double) arrows
well_conditioned_pose  the default pose of a schematic: well conditioned, near the workspace centre
design_overview     the paper's Figure 1: all six designs, grouped like the paper
base_geometry_figure  the paper's Figure 3: bases on the circle of radius ``e`` for 2, 3 and 4 legs
save_figure         write a figure atomically as PNG, SVG or PDF (format from the extension)
"""

from __future__ import annotations

import math
import os

import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerBase
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon
from matplotlib.path import Path

from ..model._designs import DESIGN_IDS, DESIGNS, design
from ..errors import EmptyWorkspaceError, InputError, OptionError
from ..model._joints import SEA, VIA
from ..analysis._kinematics import as_poses, configure, leg_forward_kinematics
from ..model._mechanism import Mechanism, parse_solution, symmetric_bases
from ..analysis._metrics import MAP_QUANTITIES
from ..analysis._optimisation import StiffnessRange, stiffness_range
from ..analysis._stiffness import eig_2x2
from ..analysis._workspace import DEFAULT_RESOLUTION, Workspace, check_resolution, workspace

__all__ = [
    "QUANTITIES", "QUANTITY_LABELS", "FIGURE_FORMATS", "plot_map", "map_quantity", "map_figure", "figure4",
    "draw_mechanism", "well_conditioned_pose", "design_overview", "base_geometry_figure", "save_figure",
    "figure_format", "map_title",
]

#: Quantities that :func:`map_quantity` can map.
QUANTITIES = MAP_QUANTITIES
#: Colour-bar labels of the quantities.
QUANTITY_LABELS = {
    "lndet-min": r"minimised $\ln\det K_x$",
    "lndet-max": r"maximised $\ln\det K_x$",
    "sv": r"stiffness variation $sv = \ln\det K_{x,\max} - \ln\det K_{x,\min}$",
    "condition": r"condition index $1/\mathrm{cond}(A^T A)$",
}
#: File formats of :func:`save_figure`, by extension.
FIGURE_FORMATS = ("png", "svg", "pdf")
#: Points per axis of the coarse sub-grid on which stiffness ellipses are drawn.
ELLIPSE_GRID = 10
#: Ellipse scale: the :data:`ELLIPSE_PERCENTILE` of the semi-major axes (pooled over the min and max
#: ellipses) is drawn as this fraction of the sub-grid spacing.
ELLIPSE_FILL = 0.4
ELLIPSE_PERCENTILE = 90.0
#: Largest drawn semi-major axis as a fraction of the sub-grid spacing; bigger ellipses are shrunk to it
#: (shape kept) and drawn dashed.
ELLIPSE_CAP = 0.5
#: Percentiles of the pooled values that bound the shared colour scale of :func:`figure4`.
FIGURE4_PERCENTILES = (0.5, 99.5)

_SEA_COLOUR = "tab:blue"
_VIA_COLOUR = "tab:red"
_LINK_COLOUR = "0.15"
_EE_COLOUR = "tab:orange"
_GROUPS = ("VIA in the base", "activated passive joints", "additional legs")


# --------------------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------------------
def _root_figure(ax) -> Figure:
    """The top-level Figure of an axes (also when it sits in a SubFigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # Matplotlib < 3.10
        fig = ax.figure
        while getattr(fig, "_parent", None) is not None:
            fig = fig._parent
        return fig


def _figure_axes(ax, figsize):
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    return _root_figure(ax), ax


def _check_quantity(quantity) -> str:
    q = str(quantity).strip().lower()
    if q not in QUANTITIES:
        raise OptionError(f"unknown quantity {quantity!r}; allowed: {', '.join(QUANTITIES)}")
    return q


def figure_format(path) -> str:
    """The figure format named by a file's extension.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    str
        One of :data:`FIGURE_FORMATS`.

    Raises
    ------
    OptionError
        For any other extension, listing the allowed ones.
    """
    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        allowed = ", ".join("." + f for f in FIGURE_FORMATS)
        got = f"extension '.{ext}'" if ext else "no extension"
        raise OptionError(f"cannot write a figure to {os.fspath(path)!r}: {got}; allowed: {allowed}")
    return ext


def _base_circle(mech: Mechanism):
    """Centre, shape (2,), and radius of the circle through the bases (mean distance from the centroid)."""
    c = mech.centroid
    return c, float(np.mean(np.linalg.norm(mech.bases - c, axis=1)))


def _geometry_text(mech: Mechanism) -> str:
    """``r=0.5, l=0.25, e=0.5`` for a mechanism with equal legs on a circle, else its leg count."""
    c, e = _base_circle(mech)
    equal = (np.ptp(mech.r) < 1e-12 and np.ptp(mech.l) < 1e-12
             and np.ptp(np.linalg.norm(mech.bases - c, axis=1)) < 1e-9)
    if equal:
        return f"r={mech.r[0]:g}, l={mech.l[0]:g}, e={e:g}"
    return f"{mech.n_legs} legs"


def _solution_text(solution) -> str:
    return "[" + ",".join(str(int(s)) for s in solution) + "]"


def _display_name(mech: Mechanism) -> str:
    info = DESIGNS.get(mech.name)
    return f"{mech.name} ({info.latex})" if info is not None else mech.name


# --------------------------------------------------------------------------------------------------
# maps
# --------------------------------------------------------------------------------------------------
def plot_map(ws: Workspace, values, *, label: str, ax=None, cmap: str = "viridis", vmin: float | None = None,
             vmax: float | None = None, title: str | None = None, ellipses: StiffnessRange | None = None,
             colorbar: bool = True, legend: bool = True) -> Figure:
    """Heat map of per-point values over a workspace.

    Draws the values on the grid cells of the workspace (cells outside it are blank), the workspace
    outline (the 0.5-contour of ``ws.mask``, i.e. along the cell edges between kept and dropped points),
    the bases (black dots), the circle through the bases (dashed), equal axes and a labelled colour bar.

    Parameters
    ----------
    ws : Workspace
        The workspace; ``ws.points`` has shape (M, 2).
    values : array-like, shape (M,)
        One value per workspace point, aligned with ``ws.points``; NaN and infinite values are blank.
    label : str
        Colour-bar label.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes (default: a new figure).
    cmap : str, optional
    vmin, vmax : float, optional
        Colour limits (default: the range of the finite values).
    title : str, optional
    ellipses : StiffnessRange, optional
        Per-point stiffness range of the same points (``ellipses.x`` equal to ``ws.points``): its minimum
        and maximum ``K_x`` are drawn as stiffness ellipses on a coarse sub-grid of about
        :data:`ELLIPSE_GRID` points per axis.  Semi-axes lie along the eigenvectors with lengths
        proportional to the square roots of the eigenvalues, on one scale for all ellipses: the
        :data:`ELLIPSE_PERCENTILE` percentile of the semi-major axes is drawn as :data:`ELLIPSE_FILL` of the
        sub-grid spacing.  The few ellipses (near singular poses) that would then exceed
        :data:`ELLIPSE_CAP` of the spacing are shrunk to it, shape kept, and drawn dashed.
    colorbar : bool, optional
        Add the colour bar (default True; :func:`figure4` adds one shared bar instead).
    legend : bool, optional
        Add a small legend of the overlays (bases, base circle, outline, ellipses).

    Returns
    -------
    Figure
        The figure drawn into; the heat map is ``ax.images[0]``.

    Raises
    ------
    InputError
        If ``values`` does not have shape (M,) or ``ellipses`` does not belong to ``ws``.
    """
    if not isinstance(ws, Workspace):
        raise InputError(f"plot_map needs a vsmlab Workspace, got {type(ws).__name__}")
    values = np.asarray(values, dtype=float)
    if values.shape != (ws.n_points,):
        raise InputError(f"values must have shape ({ws.n_points},), one per workspace point, got {values.shape}")
    fig, ax = _figure_axes(ax, (6.4, 5.4))
    xs, ys = ws.xs, ws.ys
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    grid = np.ma.masked_invalid(ws.to_grid(values))
    finite = values[np.isfinite(values)]
    if finite.size:
        vmin = float(np.min(finite)) if vmin is None else vmin
        vmax = float(np.max(finite)) if vmax is None else vmax
    else:
        vmin, vmax = (0.0, 1.0) if vmin is None or vmax is None else (vmin, vmax)
    if vmax - vmin <= 1e-9 * max(1.0, abs(vmax)):  # constant up to round-off (e.g. a VIA-only design's sv)
        half = max(0.01 * abs(vmax), 1e-3)
        vmin, vmax = vmin - half, vmax + half
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    im = ax.imshow(grid, origin="lower", extent=extent, cmap=cmap, vmin=vmin, vmax=vmax,
                   interpolation="nearest", zorder=1)
    handles = []
    if np.any(ws.mask):
        # pad with a ring of dropped points so the outline closes at the edge of the grid
        px = np.concatenate([[xs[0] - dx], xs, [xs[-1] + dx]])
        py = np.concatenate([[ys[0] - dy], ys, [ys[-1] + dy]])
        pm = np.pad(ws.mask.astype(float), 1)
        ax.contour(px, py, pm, levels=[0.5], colors="k", linewidths=1.1, zorder=3)
        handles.append(Line2D([], [], color="k", lw=1.1, label="workspace outline"))
    mech = ws.mechanism
    c, radius = _base_circle(mech)
    ax.add_patch(Circle(c, radius, fill=False, ls="--", lw=1.0, color="0.35", zorder=4))
    handles.append(Line2D([], [], color="0.35", ls="--", lw=1.0, label="base circle"))
    b = mech.bases
    ax.plot(b[:, 0], b[:, 1], "o", color="k", mec="w", ms=7, zorder=6)
    handles.append(Line2D([], [], ls="", marker="o", color="k", mec="w", ms=7, label="bases"))
    if ellipses is not None:
        handles += _draw_ellipses(ax, ws, ellipses)
    # view: the workspace, the bases and the base circle, with a margin (the grid square is often much bigger)
    corners = [b, c - radius, c + radius]
    if ws.n_points:
        corners += [ws.points - [dx, dy], ws.points + [dx, dy]]
    allp = np.vstack([np.reshape(p, (-1, 2)) for p in corners])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.07 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title is not None:
        ax.set_title(title)
    if legend:
        ax.legend(handles=handles, loc="upper right", fontsize="x-small", framealpha=0.9, facecolor="0.82")
    if colorbar:
        cb = fig.colorbar(im, ax=ax, label=label, shrink=0.9)
        cb.formatter.set_useOffset(False)
    return fig


def _ellipse_points(ws: Workspace, n_sub: int = ELLIPSE_GRID):
    """Indices into ``ws.points`` of a coarse sub-grid over the workspace's bounding box, and its spacing."""
    iy, ix = np.nonzero(ws.mask)
    span = max(int(ix.max() - ix.min()), int(iy.max() - iy.min()))
    step = max(1, -(-span // (n_sub - 1)))  # one regular step on both axes, about n_sub points per axis

    def centred(lo, hi):
        start = lo + ((hi - lo) % step) // 2
        return np.arange(start, hi + 1, step)

    cols, rows = centred(int(ix.min()), int(ix.max())), centred(int(iy.min()), int(iy.max()))
    index = np.full(ws.mask.shape, -1)
    index[ws.mask] = np.arange(ws.n_points)
    sel = index[np.ix_(rows, cols)].ravel()
    sel = sel[sel >= 0]
    steps = []
    if cols.size > 1:
        steps.append(np.min(np.diff(ws.xs[cols])))
    if rows.size > 1:
        steps.append(np.min(np.diff(ws.ys[rows])))
    spacing = float(min(steps)) if steps else float(ws.xs[-1] - ws.xs[0]) / n_sub
    return sel, spacing


def _ellipse_axes(K):
    """Semi-axis lengths ``sqrt(eigenvalues)`` and major-axis angles (degrees) of K, shape (S, 2, 2).

    Returns (major (S,), minor (S,), angle (S,), ok (S,)); ``ok`` is False where K is not finite or not
    positive definite.
    """
    K = np.asarray(K, dtype=float)
    ok = np.all(np.isfinite(K), axis=(1, 2))
    w = np.zeros((K.shape[0], 2))
    v = np.tile(np.eye(2), (K.shape[0], 1, 1))
    if np.any(ok):
        w[ok], v[ok] = eig_2x2(K[ok])
    ok &= w[:, 0] > 0
    root = np.sqrt(np.where(ok[:, None], w, 0.0))
    angle = np.degrees(np.arctan2(v[:, 1, 1], v[:, 0, 1]))
    return root[:, 1], root[:, 0], angle, ok


def _draw_ellipses(ax, ws: Workspace, rng: StiffnessRange):
    if not isinstance(rng, StiffnessRange):
        raise InputError(f"ellipses must be a StiffnessRange, got {type(rng).__name__}")
    if rng.x.shape != ws.points.shape or not np.allclose(rng.x, ws.points):
        raise InputError("ellipses: the StiffnessRange must be computed at the workspace points "
                         f"(ws.points, shape {ws.points.shape}), got poses of shape {rng.x.shape}")
    if ws.n_points == 0:
        return []
    sel, spacing = _ellipse_points(ws)
    pts = ws.points[sel]
    sets = []
    for ext, colour, name in ((rng.minimum, "white", "min"), (rng.maximum, "red", "max")):
        major, minor, angle, ok = _ellipse_axes(ext.K[sel])
        sets.append((major, minor, angle, ok, colour, name))
    pooled = np.concatenate([s[0][s[3]] for s in sets])
    if pooled.size == 0 or np.max(pooled) <= 0:
        return []
    # one scale for all ellipses, set by a high percentile so that a few near-singular poses do not shrink
    # the rest to dots; the few that would exceed the cap are shrunk to it (shape kept) and drawn dashed
    scale = ELLIPSE_FILL * spacing / float(np.percentile(pooled, ELLIPSE_PERCENTILE))
    cap = ELLIPSE_CAP * spacing
    handles = []
    any_shrunk = False
    for major, minor, angle, ok, colour, name in sets:
        w, h = 2 * scale * major, 2 * scale * minor
        shrink = np.minimum(1.0, 2 * cap / np.where(w > 0, w, 1.0))
        for part, style in ((ok & (shrink == 1.0), "solid"), (ok & (shrink < 1.0), "dashed")):
            if not np.any(part):
                continue
            coll = EllipseCollection(w[part] * shrink[part], h[part] * shrink[part], angle[part], units="xy",
                                     offsets=pts[part], offset_transform=ax.transData, facecolors="none",
                                     edgecolors=colour, linewidths=1.0, linestyles=style, zorder=5)
            coll.set_gid(f"ellipses-{name}" + ("-shrunk" if style == "dashed" else ""))
            ax.add_collection(coll)
            any_shrunk |= style == "dashed"
        handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec=colour, ms=8,
                              label=f"{name} $K_x$ ellipse"))
    if any_shrunk:
        handles.append(Line2D([], [], color="0.2", ls="--", lw=1.0, label="ellipse shrunk to fit"))
    ax.plot(pts[:, 0], pts[:, 1], ".", color="k", ms=1.5, zorder=5)
    return handles


def map_quantity(mech: Mechanism, solution, quantity: str, resolution: int = DEFAULT_RESOLUTION,
                 space: str = "consistent"):
    """A quantity over the workspace of one kinematic solution.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}
        Minimised or maximised ``ln det K_x``, the stiffness variation ``sv`` or the condition index
        ``1 / cond(A^T A)`` (``ws.config.condition``).
    resolution : int, optional
        Grid points per axis (default 201).
    space : {"consistent", "paper"}
        Preload space of the optimisation.

    Returns
    -------
    ws : Workspace
        With ``M`` points.
    values : ndarray, shape (M,)
        The quantity at ``ws.points``.
    label : str
        Colour-bar label of the quantity.
    range : StiffnessRange
        The stiffness range at ``ws.points`` (also for ``condition``, so ellipses can be drawn).

    Raises
    ------
    OptionError
        For an unknown quantity.
    EmptyWorkspaceError
        If no grid point is in the workspace.
    """
    q = _check_quantity(quantity)
    sol = parse_solution(solution, mech.n_legs)
    ws = workspace(mech, sol, check_resolution(resolution))
    if ws.n_points == 0:
        raise EmptyWorkspaceError(
            f"{mech.name} solution {_solution_text(sol)} has no workspace point on the {ws.resolution}x"
            f"{ws.resolution} grid; try another solution, other link lengths or a finer resolution")
    rng = stiffness_range(ws.config, space=space)
    values = {"lndet-min": rng.minimum.lndet, "lndet-max": rng.maximum.lndet, "sv": rng.sv,
              "condition": ws.config.condition}[q]
    return ws, np.array(values, dtype=float), QUANTITY_LABELS[q], rng


def map_title(mech: Mechanism, solution, quantity: str, values) -> str:
    """A title for a map: design, geometry, solution, and for ``sv`` the mean (``wssm``)."""
    q = _check_quantity(quantity)
    text = f"{mech.name}: {_geometry_text(mech)}, solution {_solution_text(solution)}"
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    if q == "sv" and np.any(ok):
        text += f"\nwssm = mean sv = {float(np.mean(values[ok])):.3f}"
    return text


def map_figure(mech: Mechanism, solution, quantity: str = "sv", *, resolution: int = DEFAULT_RESOLUTION,
               space: str = "consistent", ellipses: bool = False, title: str | None = None) -> Figure:
    """:func:`map_quantity` drawn by :func:`plot_map`, titled with :func:`map_title` unless ``title``."""
    ws, values, label, rng = map_quantity(mech, solution, quantity, resolution, space)
    return plot_map(ws, values, label=label, title=title or map_title(mech, ws.solution, quantity, values),
                    ellipses=rng if ellipses else None)


def figure4(r: float = 0.4, l: float = 0.4, e: float = 0.5, solution=(1, 1, 1, 1),
            resolution: int = DEFAULT_RESOLUTION) -> Figure:
    """The paper's Figure 4: minimised (left) and maximised (right) ``ln det K_x`` of ``4R^RR``.

    Both panels share one colour scale and one colour bar.  The scale spans the central
    :data:`FIGURE4_PERCENTILES` of the values of both panels (a few poses at the workspace boundary, where a
    leg is stretched, are far stiffer and would wash out the rest); the pointed ends of the colour bar mark
    the clipped tails.

    Parameters
    ----------
    r, l, e : float, optional
        Geometry (default the paper's: 0.4, 0.4, 0.5).
    solution : sequence of 4 int, optional
    resolution : int, optional

    Returns
    -------
    Figure
    """
    mech = design("4R^RR", r=r, l=l, e=e)
    ws, lo, _, rng = map_quantity(mech, solution, "lndet-min", resolution)
    hi = rng.maximum.lndet
    both = np.concatenate([lo, hi])
    both = both[np.isfinite(both)]
    # a few poses with a stretched leg are far stiffer than the rest: the scale spans the central
    # FIGURE4_PERCENTILES of both panels' values, and the colour bar's pointed ends show the clipped tails
    vmin, vmax = ((float(np.percentile(both, FIGURE4_PERCENTILES[0])),
                   float(np.percentile(both, FIGURE4_PERCENTILES[1]))) if both.size else (None, None))
    extend = "neither"
    if both.size:
        extend = {(False, False): "neither", (True, False): "min", (False, True): "max",
                  (True, True): "both"}[(bool(both.min() < vmin), bool(both.max() > vmax))]
    fig = Figure(figsize=(11.5, 5.0), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    for ax, vals, name in ((axes[0], lo, "minimised"), (axes[1], hi, "maximised")):
        plot_map(ws, vals, label="", ax=ax, vmin=vmin, vmax=vmax, colorbar=False, legend=ax is axes[1],
                 title=f"{name} $\\ln\\det K_x$ (mean {np.nanmean(vals[np.isfinite(vals)]):.2f})")
    axes[1].set_ylabel("")
    fig.colorbar(axes[0].images[0], ax=list(axes), label=r"$\ln\det K_x$ (one scale for both panels)",
                 shrink=0.92, extend=extend)
    fig.suptitle(f"4R^RR ({DESIGNS['4R^RR'].latex}): r={r:g}, l={l:g}, e={e:g}, solution "
                 f"{_solution_text(ws.solution)} of 16, N={ws.resolution}")
    return fig


# --------------------------------------------------------------------------------------------------
# schematics
# --------------------------------------------------------------------------------------------------
def _unit(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def _ground_artists(c, direction, u, transform=None):
    """The ground symbol of a base joint at ``c``: a triangle pointing at the joint and a hatched bar.

    ``direction`` is the unit vector from the joint towards the ground, ``u`` the drawing unit.
    """
    d = np.asarray(direction, dtype=float)
    n = np.array([-d[1], d[0]])
    c = np.asarray(c, dtype=float)
    foot = c + 1.5 * u * d
    kw = {} if transform is None else {"transform": transform}
    tri = Polygon([c, foot + 0.8 * u * n, foot - 0.8 * u * n], closed=True, fc="0.85", ec="k", lw=1.0,
                  zorder=3, **kw)
    arts = [tri, Line2D(*np.stack([foot + 1.3 * u * n, foot - 1.3 * u * n]).T, color="k", lw=1.4, zorder=3, **kw)]
    for t in np.linspace(-1.1, 1.1, 5):
        a = foot + t * u * n
        b = a + 0.55 * u * d - 0.4 * u * n
        arts.append(Line2D([a[0], b[0]], [a[1], b[1]], color="k", lw=0.9, zorder=3, **kw))
    return arts


def _arc(c, radius, a0, a1, n=40):
    t = np.linspace(a0, a1, n)
    return np.asarray(c, dtype=float) + radius * np.stack([np.cos(t), np.sin(t)], axis=-1)


def _arrow_artists(c, alpha, rho, kind, transform=None, span=math.radians(64), mutation=9.0, lw=1.5):
    """Curved arrows around a joint at ``c``: one for an SEA, two opposed concentric ones for a VIA.

    The arcs are centred on the direction ``alpha`` (rad) and span ``2 * span``; ``rho`` is the radius of
    the inner arc.  Each arrow gets ``gid`` ``"sea-arrow"`` or ``"via-arrow"``.
    """
    colour = _SEA_COLOUR if kind == "sea" else _VIA_COLOUR
    kw = {} if transform is None else {"transform": transform}
    style = f"-|>,head_length={0.55:g},head_width={0.3:g}"
    arcs = [(rho, alpha - span, alpha + span)]
    if kind == "via":
        arcs.append((rho * 1.55, alpha + span, alpha - span))  # the opposed one, outside
    arts = []
    for radius, a0, a1 in arcs:
        pts = _arc(c, radius, a0, a1)
        p = FancyArrowPatch(path=Path(pts), arrowstyle=style, mutation_scale=mutation, color=colour, lw=lw,
                            zorder=7, **kw)
        p.set_gid(f"{kind}-arrow")
        arts.append(p)
    return arts


def _free_direction(link_angles, prefer=None):
    """Bisector of the largest angular gap between the link directions at a joint (rad).

    With one link, the gap is the whole circle bar the link; the side closest to ``prefer`` (rad) is
    taken from the two perpendiculars.
    """
    a = np.sort(np.mod(np.asarray(link_angles, dtype=float), 2 * math.pi))
    if a.size == 1:
        cands = [a[0] + math.pi / 2, a[0] - math.pi / 2]
        if prefer is None:
            return cands[0]
        return min(cands, key=lambda t: abs(math.remainder(t - prefer, 2 * math.pi)))
    gaps = np.diff(np.concatenate([a, [a[0] + 2 * math.pi]]))
    k = int(np.argmax(gaps))
    return float(a[k] + gaps[k] / 2)


class _Symbol:
    """A legend entry drawn by :class:`_SymbolHandler`: ``kind`` in {"sea", "via", "ground"}."""

    def __init__(self, kind):
        self.kind = kind


class _SymbolHandler(HandlerBase):
    def create_artists(self, legend, orig_handle, xdescent, ydescent, width, height, fontsize, trans):
        cx, cy = -xdescent + width / 2, -ydescent + height / 2
        if orig_handle.kind == "ground":
            u = height * 0.45
            arts = _ground_artists((cx, cy + 1.0 * u), (0.0, -1.0), u, transform=trans)
            arts.append(Circle((cx, cy + 1.0 * u), 0.45 * u, fc="w", ec="k", lw=1.0, zorder=8, transform=trans))
            return arts
        rho = height * (0.55 if orig_handle.kind == "via" else 0.75)
        c = (cx, cy - (0.55 * rho if orig_handle.kind == "sea" else 0.3 * rho))
        arts = _arrow_artists(c, math.pi / 2, rho, orig_handle.kind, transform=trans, span=math.radians(70),
                              mutation=7.0, lw=1.2)
        arts.append(Circle(c, 0.28 * rho, fc="w", ec="k", lw=1.0, transform=trans))
        return arts


def _legend_entries():
    handles = [
        Line2D([], [], color=_LINK_COLOUR, lw=3.0, solid_capstyle="round", label="link"),
        Line2D([], [], ls="", marker="o", mfc="w", mec="k", ms=7, label="passive joint"),
        _Symbol("sea"), _Symbol("via"), _Symbol("ground"),
        Line2D([], [], ls="", marker="o", mfc=_EE_COLOUR, mec="k", ms=9, label="end-effector"),
    ]
    labels = ["link", "passive joint", "SEA (single arrow)", "VIA (double arrow)", "base (ground)",
              "end-effector"]
    return handles, labels, {_Symbol: _SymbolHandler()}


def well_conditioned_pose(mech: Mechanism, solution=None, resolution: int = 41) -> np.ndarray:
    """A well-conditioned pose near the workspace centre, the default pose of :func:`draw_mechanism`.

    Among the points of a coarse workspace grid whose condition index is at least half the best (and, where
    there are such points, whose joints are at least ``0.6 min(r, l)`` apart, so the drawing is legible),
    the one closest to the centroid of the bases.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, optional
        Default all 1.
    resolution : int, optional
        Points per axis of the coarse grid (default 41).

    Returns
    -------
    x : ndarray, shape (2,)

    Raises
    ------
    EmptyWorkspaceError
        If the coarse grid has no workspace point.
    """
    sol = parse_solution([1] * mech.n_legs if solution is None else solution, mech.n_legs)
    ws = workspace(mech, sol, resolution)
    if ws.n_points == 0:
        raise EmptyWorkspaceError(
            f"{mech.name} solution {_solution_text(sol)} has no workspace point on a {resolution}x{resolution} "
            "grid; give a pose with --at / x=")
    cfg = ws.config
    good = cfg.condition >= 0.5 * cfg.condition.max()
    # keep the drawing legible: no two joints (elbows, end-effector, bases) nearly on top of each other
    _, elbows = leg_forward_kinematics(mech.bases[None], mech.r[None], mech.l[None], cfg.theta, cfg.phi)
    joints = np.concatenate([elbows, cfg.x[:, None, :], np.broadcast_to(mech.bases, elbows.shape)], axis=1)
    d = np.linalg.norm(joints[:, :, None, :] - joints[:, None, :, :], axis=-1)
    d[:, np.arange(d.shape[1]), np.arange(d.shape[1])] = np.inf
    clear = np.min(d, axis=(1, 2)) >= 0.6 * float(min(mech.r.min(), mech.l.min()))
    if np.any(good & clear):
        good &= clear
    pts = ws.points[good]
    k = int(np.argmin(np.linalg.norm(pts - mech.centroid, axis=1)))
    return pts[k].copy()


def draw_mechanism(mech: Mechanism, solution=None, x=None, ax=None, title: str | None = None, *,
                   legend: bool = True) -> Figure:
    """A schematic of a mechanism at a pose, in the style of the paper's Figure 1.

    Bases with a ground symbol, proximal and distal links, joints as circles, the end-effector (orange), an
    SEA joint marked by a single curved arrow around it (blue), a VIA joint by two opposed curved arrows
    (red); passive joints are plain circles.  Arrows sit in the largest gap between the links at the joint.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, optional
        Kinematic solution (default all 1).
    x : array-like, shape (2,), optional
        End-effector position (default :func:`well_conditioned_pose`).
    ax : matplotlib.axes.Axes, optional
    title : str, optional
        Default: the design, its paper name, the solution and the pose.
    legend : bool, optional
        Add the legend of the symbols (default True).

    Returns
    -------
    Figure

    Raises
    ------
    UnreachablePoseError
        If a leg cannot reach ``x``.
    """
    if not isinstance(mech, Mechanism):
        raise InputError(f"draw_mechanism needs a vsmlab Mechanism, got {type(mech).__name__}")
    sol = parse_solution([1] * mech.n_legs if solution is None else solution, mech.n_legs)
    if x is None:
        x = well_conditioned_pose(mech, sol)
    x = as_poses(x).reshape(-1)
    if x.shape != (2,):
        raise InputError(f"x must be one pose (x, y), got {x.size} numbers")
    cfg = configure(mech, x[None], sol)
    if not cfg.reachable[0]:
        configure(mech, x[None], sol, strict=True)  # raises UnreachablePoseError naming the leg
    bases = mech.bases
    _, elbows = leg_forward_kinematics(bases, mech.r, mech.l, cfg.theta[0], cfg.phi[0])
    allp = np.concatenate([bases, elbows, x[None]])
    size = float(np.max(np.abs(allp - mech.centroid)))
    u = 0.05 * max(size, 1e-9)
    lo, hi = allp.min(axis=0) - 5 * u, allp.max(axis=0) + 5 * u
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    fig, ax = _figure_axes(ax, (6.4, min(9.0, max(3.0, 6.4 * aspect)) + (1.9 if legend else 0.9)))
    for i, leg in enumerate(mech.legs):
        B, E = bases[i], elbows[i]
        th = float(cfg.theta[0, i])
        tp = th + float(cfg.phi[0, i])
        ax.plot([B[0], E[0], x[0]], [B[1], E[1], x[1]], color=_LINK_COLOUR, lw=3.0, solid_capstyle="round",
                zorder=2)
        out = B - mech.centroid
        out_angle = math.atan2(out[1], out[0]) if np.hypot(*out) > 1e-12 else -math.pi / 2
        for art in _ground_artists(B, -_unit(th), u):  # ground on the side opposite the proximal link
            ax.add_artist(art) if isinstance(art, Line2D) else ax.add_patch(art)
        label_at = B - 3.4 * u * _unit(th)
        ax.text(label_at[0], label_at[1], f"$B_{{{i + 1}}}$", ha="center", va="center", fontsize=9, zorder=8)
        joints = ((B, leg.base_joint, [th], out_angle), (E, leg.elbow_joint, [th + math.pi, tp], None))
        for pos, joint, links, prefer in joints:
            ax.add_patch(Circle(pos, 0.55 * u, fc="w", ec="k", lw=1.2, zorder=6))
            if isinstance(joint, (SEA, VIA)):
                alpha = _free_direction(links, prefer)
                span = math.radians(52 if prefer is not None else 64)  # base joints: keep clear of the ground
                for art in _arrow_artists(pos, alpha, 1.6 * u, "via" if isinstance(joint, VIA) else "sea",
                                          span=span):
                    ax.add_patch(art)
    ax.add_patch(Circle(x, 0.8 * u, fc=_EE_COLOUR, ec="k", lw=1.2, zorder=7))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    if title is None:
        title = (f"{_display_name(mech)}\n{_geometry_text(mech)}, solution {_solution_text(sol)}, "
                 f"x = ({x[0]:.3g}, {x[1]:.3g})")
    ax.set_title(title, fontsize=10)
    if legend:
        handles, labels, hmap = _legend_entries()
        ax.legend(handles, labels, handler_map=hmap, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=3,
                  fontsize="small", frameon=False, handlelength=3.0, handleheight=2.2)
    return fig


def design_overview(r: float = 0.5, l: float = 0.25, e: float = 0.5) -> Figure:
    """The paper's Figure 1: the six designs in three boxes (VIA in the base, activated passive joints,
    additional legs), two designs per box, each drawn by :func:`draw_mechanism` at its default pose.

    Parameters
    ----------
    r, l, e : float, optional
        Geometry of every design (default the paper's geometry A).

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(12.5, 9.0), layout="constrained")
    subfigs = fig.subfigures(1, 3, wspace=0.03)
    for sf, group in zip(subfigs, _GROUPS):
        ids = [d for d in DESIGN_IDS if DESIGNS[d].group == group]
        sf.set_edgecolor("0.5")
        sf.set_linewidth(1.0)
        sf.suptitle(group, fontsize=12, fontweight="bold")
        axes = sf.subplots(len(ids), 1)
        for ax, d in zip(np.atleast_1d(axes), ids):
            info = DESIGNS[d]
            mech = design(d, r=r, l=l, e=e)
            draw_mechanism(mech, ax=ax, legend=False,
                           title=f"{d}   {info.latex}\np = {info.p} actuated coordinates, {info.n_motors} motors")
    handles, labels, hmap = _legend_entries()
    fig.legend(handles, labels, handler_map=hmap, loc="outside lower center", ncol=6, fontsize="medium",
               frameon=False, handlelength=3.0, handleheight=2.2)
    fig.suptitle(f"Six planar 2-DOF variable stiffness mechanisms (r={r:g}, l={l:g}, e={e:g}, solution all 1)",
                 fontsize=13)
    return fig


def base_geometry_figure(e: float = 0.5, r: float | None = None, l: float | None = None) -> Figure:
    """The paper's Figure 3: base joints on the circle of radius ``e`` for 2, 3 and 4 legs.

    Each panel shows the bases (dots, numbered), the circle, the radius ``e`` to base 1, the workspace
    origin with its x and y axes, and a sketch of leg 1 with its links ``r`` and ``l``.

    Parameters
    ----------
    e : float, optional
        Base circle radius (default 0.5: lengths normalised to the circle's diameter).
    r, l : float, optional
        Link lengths of the sketched leg (default ``e`` and ``e / 2``, the paper's geometry A).

    Returns
    -------
    Figure
    """
    bases_by_n = {n: symmetric_bases(n, e) for n in (2, 3, 4)}  # validates e
    r = float(e) if r is None else float(r)
    l = float(e) / 2 if l is None else float(l)
    fig = Figure(figsize=(12.0, 4.8), layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, (n, b) in zip(axes, bases_by_n.items()):
        ax.add_patch(Circle((0, 0), e, fill=False, ls="--", lw=1.0, color="0.45"))
        # sketch of leg 1: proximal link towards the centre, turned 35 degrees, distal link bent back
        a = math.atan2(b[0, 1], b[0, 0])
        th = a + math.pi - math.radians(35)
        E = b[0] + r * _unit(th)
        F = E + l * _unit(th + math.radians(80))
        ax.plot([b[0, 0], E[0], F[0]], [b[0, 1], E[1], F[1]], color="tab:green", lw=2.2, zorder=2,
                solid_capstyle="round")
        ax.add_patch(Circle(E, 0.025 * e, fc="w", ec="tab:green", lw=1.2, zorder=3))
        for P, Q, name in ((b[0], E, "r"), (E, F, "l")):
            mid = (P + Q) / 2
            nrm = np.array([-(Q - P)[1], (Q - P)[0]]) / np.linalg.norm(Q - P)
            at = mid + 0.09 * e * nrm
            ax.text(at[0], at[1], f"${name}$", color="tab:green", fontsize=13, ha="center", va="center")
        # radius e to the base farthest in angle from the positive x and y axes and from the sketched leg
        busy = np.array([0.0, 90.0] + [math.degrees(math.atan2(P[1], P[0])) for P in (E, F)])
        angles = np.degrees(np.arctan2(b[:, 1], b[:, 0]))
        gap = np.abs((angles[:, None] - busy[None, :] + 180.0) % 360.0 - 180.0).min(axis=1)
        k = int(np.argmax(gap))
        ax.annotate("", xy=b[k], xytext=(0, 0), arrowprops=dict(arrowstyle="<->", color="tab:purple", lw=1.3,
                                                                 shrinkA=0, shrinkB=4))
        mid = b[k] / 2
        nrm = np.array([-b[k, 1], b[k, 0]]) / e
        at = mid - 0.1 * e * nrm
        ax.text(at[0], at[1], "$e$", color="tab:purple", fontsize=14, ha="center", va="center")
        # workspace origin and axes
        L = 0.45 * e
        for vec, name in (((L, 0), "$x$"), ((0, L), "$y$")):
            ax.annotate("", xy=vec, xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="k", lw=1.4,
                                                                    shrinkA=0, shrinkB=0))
            ax.text(vec[0] * 1.18 + (0.0 if vec[0] else 0.06 * e), vec[1] * 1.12 + (0.0 if vec[1] else 0.06 * e),
                    name, fontsize=12, ha="center", va="center")
        ax.plot([0], [0], "o", color="k", ms=3.5)
        ax.text(-0.07 * e, -0.09 * e, "$O$", fontsize=11, ha="center", va="center")
        ax.plot(b[:, 0], b[:, 1], "o", color="k", ms=9, zorder=5)
        for i, p in enumerate(b):
            at = p * (1 + 0.2 * e / np.linalg.norm(p))
            ax.text(at[0], at[1], f"$B_{{{i + 1}}}$", fontsize=12, ha="center", va="center")
        lim = 1.38 * e
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"n = {n} legs: bases at angles " +
                     ", ".join(f"{math.degrees(math.atan2(p[1], p[0])) % 360:.0f}°" for p in b), fontsize=10)
    fig.suptitle(f"Base joints (dots) on a circle of radius e = {e:g} about the workspace origin O; lengths "
                 f"normalised to its diameter 2e = {2 * e:g} (sketched leg: r = {r:g}, l = {l:g})", fontsize=11)
    return fig


# --------------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------------
_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}, "png": None}


def save_figure(fig: Figure, path, dpi: int = 150):
    """Write a figure atomically; the format comes from the extension (.png, .svg or .pdf).

    The figure is rendered to a temporary file in the same folder, which is renamed to ``path`` only when
    complete, so a failure leaves no half-written file.  SVG and PDF carry no date, so equal figures give
    equal files.

    Parameters
    ----------
    fig : Figure
    path : str or os.PathLike
    dpi : int, optional
        Resolution of PNG output (and of rasterised parts of SVG/PDF), default 150.

    Returns
    -------
    str
        The path written.

    Raises
    ------
    OptionError
        For an extension other than .png, .svg, .pdf, a non-positive dpi, or a folder that does not exist.
    """
    fmt = figure_format(path)
    try:
        dpi_ok = float(dpi) > 0 and math.isfinite(float(dpi))
    except (TypeError, ValueError):
        dpi_ok = False
    if not dpi_ok:
        raise OptionError(f"dpi {dpi!r} must be a positive number")
    from ..io._atomic import atomic_write  # the one atomic writer of the package
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=float(dpi), metadata=_METADATA[fmt])
    return os.fspath(path)

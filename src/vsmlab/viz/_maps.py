"""Workspace maps: heat maps of per-point values with the bases, the base circle, the workspace outline
and optionally the stiffness ellipses.

Public functions
----------------
plot_map    heat map of per-point values over a workspace (bases, base circle, outline, ellipses)
map_title   a descriptive title of a map: design, geometry, solution, and for ``sv`` the mean (``wssm``)
map_figure  :func:`vsmlab.analysis.map_quantity` drawn by :func:`plot_map`, with :func:`map_title`
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import patheffects
from matplotlib.collections import EllipseCollection
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from scipy.ndimage import binary_closing, binary_fill_holes

from ..analysis import FIGURE_CELLS, StiffnessRange, Workspace, check_quantity, eig_2x2, map_quantity
from ..errors import InputError
from ..model import Mechanism
from .._shared import MAP_PERCENTILES, ROBUST_SPAN, clipped_label, robust_limits, solution_text
from ._figure import figure_axes
from ._labels import base_circle, geometry_label, length_label

__all__ = ["ELLIPSE_GRID", "ELLIPSE_FILL", "ELLIPSE_PERCENTILE", "ELLIPSE_CAP", "ELLIPSE_MIN_COLOUR",
           "ELLIPSE_MAX_COLOUR", "ELLIPSE_SCALE_COLOUR", "SINGULAR_COLOUR", "MAP_PERCENTILES", "ROBUST_SPAN",
           "CLASS_COLOURS",
           "plot_map", "map_title", "map_figure", "map_axes", "figure_legend", "clipped_label", "ellipse_axes"]

#: Points per axis of the coarse sub-grid on which stiffness ellipses are drawn.
ELLIPSE_GRID = 10
#: Ellipse scale: the :data:`ELLIPSE_PERCENTILE` of the semi-major axes (pooled over the min and max
#: ellipses) is drawn as this fraction of the sub-grid spacing.
ELLIPSE_FILL = 0.4
ELLIPSE_PERCENTILE = 90.0
#: Largest drawn semi-major axis as a fraction of the sub-grid spacing; bigger ellipses are shrunk to it
#: (shape kept) and drawn dashed.
ELLIPSE_CAP = 0.5
#: Colours of the min and max ellipses: white with a dark outline (visible on every colour of a map) and red
#: (not in viridis).
ELLIPSE_MIN_COLOUR = "white"
ELLIPSE_MAX_COLOUR = "red"
#: Colour of the scale circle of the ellipses.
ELLIPSE_SCALE_COLOUR = "black"
#: Colour of the points inside the workspace that the condition filter dropped (a singular curve).
SINGULAR_COLOUR = "0.55"
#: Colours and legend texts of the workspace points without a finite value, by class (codes of
#: :data:`~vsmlab.analysis.POINT_CLASSES`): none is in viridis, nor the singular grey.
CLASS_COLOURS = {1: ("#f28e2b", "unbounded: sv = inf"),
                 2: ("#8b0a1a", "unstable: no PD $K_x$"),
                 3: ("#f1b6da", "infeasible: load not held")}
#: Path effects of the ellipses: the white ones get a dark outline.
_OUTLINE = {"min": [patheffects.withStroke(linewidth=2.4, foreground="0.1")], "max": []}


def plot_map(ws: Workspace, values, *, label: str, ax=None, cmap: str = "viridis", vmin: float | None = None,
             vmax: float | None = None, title: str | None = None, ellipses: StiffnessRange | None = None,
             colorbar: bool = True, legend: bool = True, robust: bool = True, classes=None) -> Figure:
    """Heat map of per-point values over a workspace.

    Draws the values on the grid cells of the workspace (cells outside it are blank), the workspace
    outline (the 0.5-contour of ``ws.mask`` with its interior holes filled, i.e. along the cell edges
    between kept and dropped points), the points inside the workspace that the condition filter dropped
    (a singular curve, in grey: :data:`SINGULAR_COLOUR`), the bases (black dots), the circle through the
    bases (dashed), equal axes labelled with their unit (base-circle diameters) and a labelled colour bar.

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
        Colour limits (default: the range of the finite values, or the robust range, see ``robust``).
    title : str, optional
    ellipses : StiffnessRange, optional
        Per-point stiffness range of the same points (``ellipses.x`` equal to ``ws.points``): its minimum
        and maximum ``K_x`` are drawn as stiffness ellipses on a coarse sub-grid of about
        :data:`ELLIPSE_GRID` points per axis.  Semi-axes lie along the eigenvectors with lengths
        proportional to the square roots of the eigenvalues, on one scale for all ellipses: the
        :data:`ELLIPSE_PERCENTILE` percentile of the semi-major axes is drawn as :data:`ELLIPSE_FILL` of the
        sub-grid spacing.  The few ellipses (near singular poses) that would then exceed
        :data:`ELLIPSE_CAP` of the spacing are shrunk to it, shape kept, and drawn dashed.  The min ellipses
        are white with a dark outline, the max ones red; a black scale circle in the lower left corner is
        the ellipse of an isotropic ``K_x = k I`` with a round ``k`` (1, 2 or 5 times a power of ten) near
        the median largest eigenvalue, labelled with ``k`` there and in the legend.
    colorbar : bool, optional
        Add the colour bar (default True; :func:`figure4` adds one shared bar instead).
    legend : bool, optional
        Add a small legend of the overlays (outline, singular points, bases, base circle, ellipses and their
        scale): below the axes in a new figure, inside the upper right corner of a given ``ax``.
    robust : bool, optional
        Without ``vmin`` and ``vmax``: if a few points stretch the colour scale (the central
        :data:`MAP_PERCENTILES` of the values span less than :data:`ROBUST_SPAN` of their range), bound it by
        those percentiles, give the colour bar pointed ends for the clipped tails and say so in its label
        (default True).
    classes : array-like of int, shape (M,), optional
        Each point's class (:attr:`~vsmlab.analysis.StiffnessRange.point_class`): the points of classes
        ``unbounded``, ``unstable`` and ``infeasible`` are drawn in their own colours
        (:data:`CLASS_COLOURS`), each with a legend entry that counts them; without it such points are blank.
        Where no point has a finite value the colour bar is left out.

    Returns
    -------
    Figure
        The figure drawn into; the heat map is ``ax.images[0]``.

    Raises
    ------
    InputError
        If ``values`` does not have shape (M,) or ``ellipses`` does not belong to ``ws``.
    """
    new = ax is None
    fig, ax, handles = map_axes(ws, values, label=label, ax=ax, cmap=cmap, vmin=vmin, vmax=vmax, title=title,
                                ellipses=ellipses, colorbar=colorbar, robust=robust, classes=classes)
    if legend and new:
        figure_legend(fig, handles, ncol=2 if any(isinstance(h, Patch) for h in handles) else 3)
    elif legend:
        ax.legend(handles=handles, loc="upper right", fontsize="x-small", framealpha=0.9, facecolor="0.82")
    return fig


def figure_legend(fig, handles, ncol: int = 3):
    """One legend of map overlays below the axes of ``fig`` (a constrained-layout figure), each label once."""
    seen, unique = set(), []
    for h in handles:
        if h.get_label() not in seen:
            seen.add(h.get_label())
            unique.append(h)
    return fig.legend(handles=unique, loc="outside lower center", ncol=ncol, fontsize="small", frameon=False)


def map_axes(ws: Workspace, values, *, label: str, ax=None, cmap: str = "viridis", vmin: float | None = None,
             vmax: float | None = None, title: str | None = None, ellipses: StiffnessRange | None = None,
             colorbar: bool = True, robust: bool = False, classes=None):
    """:func:`plot_map` without its legend: returns ``(figure, axes, legend handles)``.

    ``robust`` (:func:`robust_limits`) is off here: the figures of several panels pool their values first."""
    if not isinstance(ws, Workspace):
        raise InputError(f"plot_map needs a vsmlab Workspace, got {type(ws).__name__}")
    values = np.asarray(values, dtype=float)
    if values.shape != (ws.n_points,):
        raise InputError(f"values must have shape ({ws.n_points},), one per workspace point, got {values.shape}")
    fig, ax = figure_axes(ax, (6.4, 5.4))
    xs, ys = ws.xs, ws.ys
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    grid = np.ma.masked_invalid(ws.to_grid(values))
    vmin, vmax, extend, clipped = robust_limits(values, vmin, vmax, robust=robust)
    if vmax - vmin <= 1e-9 * max(1.0, abs(vmax)):  # constant up to round-off (e.g. a VIA-only design's sv)
        half = max(0.01 * abs(vmax), 1e-3)
        vmin, vmax = vmin - half, vmax + half
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    im = ax.imshow(grid, origin="lower", extent=extent, cmap=cmap, vmin=vmin, vmax=vmax,
                   interpolation="nearest", zorder=1)
    handles = []
    if classes is not None:
        classes = np.asarray(classes)
        if classes.shape != (ws.n_points,):
            raise InputError(f"classes must have shape ({ws.n_points},), one per workspace point, got {classes.shape}")
        for code, (colour, text) in CLASS_COLOURS.items():
            here = (classes == code) & ~np.isfinite(values)
            if np.any(here):
                layer = np.ma.masked_invalid(ws.to_grid(np.where(here, 1.0, np.nan)))
                ax.imshow(layer, origin="lower", extent=extent, cmap=ListedColormap([colour]), vmin=0, vmax=1,
                          interpolation="nearest", zorder=1.5)
                handles.append(Patch(facecolor=colour, edgecolor="none", label=f"{text} ({int(here.sum()):,})"))
    if np.any(ws.mask):
        # the points the condition filter dropped inside the workspace (a singular curve crossing it) are
        # drawn as one grey band, not outlined one by one as holes
        filled = _interior(ws.mask, ws.filtered)
        singular = filled & ws.filtered
        # pad with a ring of dropped points so the outline closes at the edge of the grid
        px = np.concatenate([[xs[0] - dx], xs, [xs[-1] + dx]])
        py = np.concatenate([[ys[0] - dy], ys, [ys[-1] + dy]])
        pm = np.pad(filled.astype(float), 1)
        ax.contour(px, py, pm, levels=[0.5], colors="k", linewidths=1.1, zorder=3)
        handles.append(Line2D([], [], color="k", lw=1.1, label="workspace outline"))
        if np.any(singular):
            handles.append(_draw_singular(ax, ws, singular, extent))
    mech = ws.mechanism
    c, radius = base_circle(mech)
    ax.add_patch(Circle(c, radius, fill=False, ls="--", lw=1.0, color="0.35", zorder=4))
    handles.append(Line2D([], [], color="0.35", ls="--", lw=1.0, label="base circle"))
    b = mech.bases
    ax.plot(b[:, 0], b[:, 1], "o", color="k", mec="w", ms=7, zorder=6)
    handles.append(Line2D([], [], ls="", marker="o", color="k", mec="w", ms=7, label="bases"))
    scale = None
    if ellipses is not None:
        more, scale = _draw_ellipses(ax, ws, ellipses)
        handles += more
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
    ax.set_xlabel(length_label("x", mech))
    ax.set_ylabel(length_label("y", mech))
    if scale is not None:
        handles.append(_draw_scale(ax, *scale))
    if title is not None:
        ax.set_title(title)
    if colorbar and np.any(np.isfinite(values)):  # no finite value: no scale to show
        cb = fig.colorbar(im, ax=ax, label=clipped_label(label) if clipped else label, shrink=0.9, extend=extend)
        cb.formatter.set_useOffset(False)
    return fig, ax, handles


def _interior(mask, filtered):
    """The workspace with the singular points inside it: ``mask`` plus the ``filtered`` points that closing
    it by a 3 x 3 square adds (a narrow singular band, also where it reaches the boundary), then with its
    enclosed singular holes filled (holes that a leg cannot reach stay holes)."""
    padded = np.pad(mask, 2)
    closed = binary_closing(padded, structure=np.ones((3, 3), dtype=bool))[2:-2, 2:-2]
    return mask | (binary_fill_holes(mask | (closed & filtered)) & filtered)


def _cutoff_text(cutoff: float) -> str:
    """``1e-4`` for 0.0001; other numbers as ``%g``."""
    if cutoff > 0:
        k = round(math.log10(cutoff))
        if math.isclose(cutoff, 10.0 ** k, rel_tol=1e-9):
            return f"1e{k}"
    return f"{cutoff:g}"


def _draw_singular(ax, ws: Workspace, singular, extent):
    """Draw the points inside the workspace that the condition filter dropped as a grey layer.

    Returns its legend handle.
    """
    layer = np.ma.masked_where(~singular, np.ones(singular.shape))
    ax.imshow(layer, origin="lower", extent=extent, cmap=ListedColormap([SINGULAR_COLOUR]), vmin=0, vmax=1,
              interpolation="nearest", zorder=2)
    cutoff = ws.config.condition_cutoff
    return Line2D([], [], color=SINGULAR_COLOUR, lw=2.5, label=f"singular (condition index < {_cutoff_text(cutoff)})")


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


def ellipse_axes(K):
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
    """Draw the min (white) and max (red) ``K_x`` ellipses of ``rng`` on a coarse sub-grid of ``ws``.

    Returns the legend handles of what was drawn.
    """
    if not isinstance(rng, StiffnessRange):
        raise InputError(f"ellipses must be a StiffnessRange, got {type(rng).__name__}")
    if rng.x.shape != ws.poses.shape or not np.allclose(rng.x, ws.poses):
        raise InputError("ellipses: the StiffnessRange must be computed at the workspace points "
                         f"(ws.poses, shape {ws.poses.shape}), got poses of shape {rng.x.shape}")
    if ws.n_points == 0:
        return [], None
    sel, spacing = _ellipse_points(ws)
    pts = ws.points[sel]
    sets = []
    block = "" if rng.x.shape[1] == 2 else " (translation)"  # a platform's 3x3 K_x: its x, y block
    for ext, colour, name in ((rng.minimum, ELLIPSE_MIN_COLOUR, "min"), (rng.maximum, ELLIPSE_MAX_COLOUR, "max")):
        major, minor, angle, ok = ellipse_axes(ext.K[sel][:, :2, :2])
        sets.append((major, minor, angle, ok, colour, name))
    pooled = np.concatenate([s[0][s[3]] for s in sets])
    if pooled.size == 0 or np.max(pooled) <= 0:
        return [], None
    # one scale for all ellipses, set by a high percentile so that a few near-singular poses do not shrink
    # the rest to dots; the few that would exceed the cap are shrunk to it (shape kept) and drawn dashed
    reference = float(np.percentile(pooled, ELLIPSE_PERCENTILE))
    scale = ELLIPSE_FILL * spacing / reference
    typical = float(np.median(pooled)) ** 2  # the scale circle shows a round k near the median eigenvalue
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
            coll.set_path_effects(_OUTLINE[name])
            ax.add_collection(coll)
            any_shrunk |= style == "dashed"
        handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec=colour, ms=8, mew=1.0,
                              path_effects=_OUTLINE[name], label=f"{name} $K_x$ ellipse{block}"))
    if any_shrunk:
        handles.append(Line2D([], [], color="0.2", ls="--", lw=1.0, label="ellipse shrunk to fit"))
    ax.plot(pts[:, 0], pts[:, 1], ".", color="k", ms=1.5, zorder=5)
    return handles, (scale, typical)


def _nice(value: float) -> float:
    """The number of the form 1, 2 or 5 times a power of ten nearest to ``value > 0`` (in ratio)."""
    exp = math.floor(math.log10(value))
    cands = [m * 10.0 ** k for k in (exp, exp + 1) for m in (1.0, 2.0, 5.0)]
    return min(cands, key=lambda c: abs(math.log(c / value)))


def _draw_scale(ax, scale: float, typical: float):
    """The scale of the ellipses: a circle, the ellipse of an isotropic ``K_x = k I`` with a round ``k`` near
    ``typical`` (the reference eigenvalue), in the lower left corner of the view, labelled with ``k``.

    Returns its legend handle.
    """
    k = _nice(typical)
    radius = scale * math.sqrt(k)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    margin = 0.03 * max(x1 - x0, y1 - y0)
    centre = (x0 + margin + radius, y0 + margin + radius)
    circle = Circle(centre, radius, fill=False, ec=ELLIPSE_SCALE_COLOUR, lw=1.2, zorder=7)
    circle.set_gid("ellipse-scale")
    ax.add_patch(circle)
    ax.text(centre[0] + radius + 0.6 * margin, centre[1], f"$k$ = {k:g}", ha="left", va="center",
            fontsize="x-small", color=ELLIPSE_SCALE_COLOUR, zorder=7, gid="ellipse-scale-label",
            bbox=dict(boxstyle="round,pad=0.15", fc="w", ec="none", alpha=0.8))
    return Line2D([], [], ls="", marker="o", mfc="none", mec=ELLIPSE_SCALE_COLOUR, ms=8, mew=1.2,
                  label=f"scale: ellipse of $K_x$ = {k:g} $I$")


def map_title(mech: Mechanism, solution, quantity: str, values, *, ws: Workspace | None = None) -> str:
    """A title for a map: design, geometry, solution, for ``sv`` the mean, and the grid.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,)
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}
    values : array-like, shape (M,)
        The mapped values; for ``sv`` their finite mean is added, as ``wssm`` on the paper's grid (where it
        is the metric of Table 1) and as ``mean sv`` on a fitted grid.
    ws : Workspace, optional
        The workspace of the map: the title then says which grid it is on (:meth:`Workspace.grid_text`).

    Returns
    -------
    str

    Raises
    ------
    OptionError
        For an unknown quantity.
    """
    q = check_quantity(quantity)
    text = f"{mech.name}: {geometry_label(mech)}, solution {solution_text(solution)}"
    if mech.platform is not None:
        phi = 0.0 if ws is None else ws.orientation
        text += f"\nplatform a = {mech.platform_radius:g} at phi = {math.degrees(phi):g} deg"
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    lines = []
    if q == "sv" and np.any(ok):
        mean = float(np.mean(values[ok]))
        lines.append(f"mean sv = {mean:.3f}" if ws is not None and ws.fitted else f"wssm = mean sv = {mean:.3f}")
    if ws is not None:
        lines.append(ws.grid_text())
    return "\n".join([text, ", ".join(lines)]) if lines else text


def map_figure(mech: Mechanism, solution, quantity: str = "sv", *, resolution: int | None = None,
               space: str = "consistent", ellipses: bool = False, title: str | None = None,
               cells: int = FIGURE_CELLS) -> Figure:
    """:func:`~vsmlab.analysis.map_quantity` drawn by :func:`plot_map`, titled with :func:`map_title`.

    By default on a grid fitted to the workspace (:func:`~vsmlab.analysis.workspace_fitted`, ``cells``
    square cells across its bounding box); with ``resolution``, on the paper's grid of ``wssm``.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,)
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}, optional
        Default ``"sv"``.
    resolution : int, optional
        Use the paper's grid with this many points per axis (SPEC section 7); default the fitted grid.
    space : {"consistent", "paper"}, optional
        Preload space of the optimisation.
    ellipses : bool, optional
        Overlay the min and max stiffness ellipses (default False).
    title : str, optional
        Default :func:`map_title`, which names the grid.
    cells : int, optional
        Cells across the fitted grid (default :data:`~vsmlab.analysis.FIGURE_CELLS`, 300).

    Returns
    -------
    Figure

    Raises
    ------
    OptionError, EmptyWorkspaceError
        As :func:`~vsmlab.analysis.map_quantity`.
    """
    if resolution is None:
        ws, values, label, rng = map_quantity(mech, solution, quantity, space=space, cells=cells)
    else:
        ws, values, label, rng = map_quantity(mech, solution, quantity, resolution, space)
    return plot_map(ws, values, label=label, title=title or map_title(mech, ws.solution, quantity, values, ws=ws),
                    ellipses=rng if ellipses else None)

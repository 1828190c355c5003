"""Workspace maps: heat maps of per-point values with the bases, the base circle, the workspace outline
and optionally the stiffness ellipses.

Public functions
----------------
plot_map    heat map of per-point values over a workspace (bases, base circle, outline, ellipses)
map_title   a descriptive title of a map: design, geometry, solution, and for ``sv`` the mean (``wssm``)
map_figure  :func:`vsmlab.analysis.map_quantity` drawn by :func:`plot_map`, with :func:`map_title`
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from ..analysis import (DEFAULT_RESOLUTION, StiffnessRange, Workspace, check_quantity, eig_2x2,
                        map_quantity)
from ..errors import InputError
from ..model import Mechanism
from ._figure import _figure_axes
from ._labels import _base_circle, _geometry_text, _solution_text

__all__ = ["ELLIPSE_GRID", "ELLIPSE_FILL", "ELLIPSE_PERCENTILE", "ELLIPSE_CAP", "plot_map", "map_title",
           "map_figure"]

#: Points per axis of the coarse sub-grid on which stiffness ellipses are drawn.
ELLIPSE_GRID = 10
#: Ellipse scale: the :data:`ELLIPSE_PERCENTILE` of the semi-major axes (pooled over the min and max
#: ellipses) is drawn as this fraction of the sub-grid spacing.
ELLIPSE_FILL = 0.4
ELLIPSE_PERCENTILE = 90.0
#: Largest drawn semi-major axis as a fraction of the sub-grid spacing; bigger ellipses are shrunk to it
#: (shape kept) and drawn dashed.
ELLIPSE_CAP = 0.5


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
    """Draw the min (white) and max (red) ``K_x`` ellipses of ``rng`` on a coarse sub-grid of ``ws``.

    Returns the legend handles of what was drawn.
    """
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


def map_title(mech: Mechanism, solution, quantity: str, values) -> str:
    """A title for a map: design, geometry, solution, and for ``sv`` the mean (``wssm``).

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,)
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}
    values : array-like, shape (M,)
        The mapped values; for ``sv`` their finite mean is added as ``wssm``.

    Returns
    -------
    str

    Raises
    ------
    OptionError
        For an unknown quantity.
    """
    q = check_quantity(quantity)
    text = f"{mech.name}: {_geometry_text(mech)}, solution {_solution_text(solution)}"
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    if q == "sv" and np.any(ok):
        text += f"\nwssm = mean sv = {float(np.mean(values[ok])):.3f}"
    return text


def map_figure(mech: Mechanism, solution, quantity: str = "sv", *, resolution: int = DEFAULT_RESOLUTION,
               space: str = "consistent", ellipses: bool = False, title: str | None = None) -> Figure:
    """:func:`~vsmlab.analysis.map_quantity` drawn by :func:`plot_map`, titled with :func:`map_title`.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, shape (n_legs,)
    quantity : {"lndet-min", "lndet-max", "sv", "condition"}, optional
        Default ``"sv"``.
    resolution : int, optional
        Grid points per axis (default 201).
    space : {"consistent", "paper"}, optional
        Preload space of the optimisation.
    ellipses : bool, optional
        Overlay the min and max stiffness ellipses (default False).
    title : str, optional
        Default :func:`map_title`.

    Returns
    -------
    Figure

    Raises
    ------
    OptionError, EmptyWorkspaceError
        As :func:`~vsmlab.analysis.map_quantity`.
    """
    ws, values, label, rng = map_quantity(mech, solution, quantity, resolution, space)
    return plot_map(ws, values, label=label, title=title or map_title(mech, ws.solution, quantity, values),
                    ellipses=rng if ellipses else None)

"""The figure of a design sweep (:func:`vsmlab.sweeps.sweep`): ``wssm`` over ``(r, l)`` per design and the
Pareto front of ``wssm`` against workspace area.

Only the result's rows and methods are used: this module does not import :mod:`vsmlab.sweeps`.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

__all__ = ["plot_sweep"]

#: Colour of the cells whose workspace is empty (no ``wssm``).
_EMPTY_COLOUR = "0.82"


def plot_sweep(result, *, title: str | None = None) -> Figure:
    """A figure of a sweep: ``wssm`` over ``(r, l)`` per design and the Pareto front of ``wssm`` against area.

    Each design panel shows, for every ``(r, l)``, the *best* kinematic solution's ``wssm`` (the largest
    over solutions and, if several ``e`` were swept, over ``e``); the cell of
    :meth:`~vsmlab.sweeps.SweepResult.best` is starred in its cell (ties go to the larger area) and grey cells
    have empty workspaces (both in the legend).  All design panels share one colour scale; they sit on an even
    grid of their own, the colour bar beside them and the Pareto panel to the right.  The last panel shows every row as a
    point (area, ``wssm``) and, per design, the Pareto front (no other row of the design has both a larger
    area and a larger ``wssm``).

    Parameters
    ----------
    result : vsmlab.sweeps.SweepResult
        The sweep: ``result.rows`` (one :class:`~vsmlab.sweeps.SweepRow` per design, geometry and solution),
        :meth:`~vsmlab.sweeps.SweepResult.best` and :meth:`~vsmlab.sweeps.SweepResult.pareto` are used.
    title : str, optional
        Default: the resolution, the preload space and the swept ``e``.

    Returns
    -------
    Figure
        One panel per design (a (len(l), len(r)) grid of cells) and the Pareto panel (the last of
        ``fig.axes`` but the colour bar); write it with :func:`~vsmlab.viz.save_figure` (150 dpi by default).
    """
    designs = result.designs()
    ncols = max(1, min(len(designs), 3))
    nrows = max(1, math.ceil(len(designs) / ncols))
    fig = Figure(figsize=(4.0 * ncols + 5.4, 3.5 * nrows + 0.6), layout="constrained")
    left, right = fig.subfigures(1, 2, width_ratios=(4.0 * ncols + 0.9, 4.5))
    grid_axes = left.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in grid_axes[len(designs):]:
        ax.set_axis_off()
    pareto_ax = right.subplots()
    axes = list(grid_axes[:len(designs)]) + [pareto_ax]
    vals = [r.wssm for r in result.rows if r.wssm is not None]
    vmin, vmax = (min(vals), max(vals)) if vals else (0.0, 1.0)
    if vmax <= vmin:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    mesh = None
    empty_cells = False
    best = result.best()
    es = sorted({r.e for r in result.rows})
    # lengths are in units of the base-circle diameter when every swept e is the paper's 0.5
    unit = " (base-circle diameters)" if es and all(abs(e - 0.5) < 1e-9 for e in es) else " (dimensionless)"
    for ax, d in zip(axes, designs):
        rows = [r for r in result.rows if r.design == d]
        rs = sorted({r.r for r in rows})
        ls = sorted({r.l for r in rows})
        grid = np.full((len(ls), len(rs)), np.nan)
        for row in rows:
            if row.wssm is None:
                continue
            i, j = ls.index(row.l), rs.index(row.r)
            if not (grid[i, j] >= row.wssm):
                grid[i, j] = row.wssm
        ax.set_facecolor(_EMPTY_COLOUR)  # cells without a wssm (empty workspaces) show the axes' colour
        mesh = ax.pcolormesh(np.arange(len(rs) + 1) - 0.5, np.arange(len(ls) + 1) - 0.5, grid, vmin=vmin,
                             vmax=vmax, cmap="viridis", shading="flat")
        empty_cells = empty_cells or bool(np.any(np.isnan(grid)))
        ax.set_xticks(range(len(rs)), [f"{v:.3g}" for v in rs])
        ax.set_yticks(range(len(ls)), [f"{v:.3g}" for v in ls])
        ax.set_xlabel(f"r{unit}")
        ax.set_ylabel(f"l{unit}")
        ax.set_title(d, fontsize=10)
        if d in best:
            i, j = ls.index(best[d].l), rs.index(best[d].r)
            # in the cell, above its number (not on a corner shared with three other cells)
            ax.plot([j], [i + (0.25 if grid.size <= 64 else 0.0)], marker="*", color="white",
                    markeredgecolor="black", markersize=11, zorder=3)
        if grid.size <= 64:
            for (ii, jj), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    ax.text(jj, ii - 0.12, f"{v:.2f}", ha="center", va="center", fontsize=7,
                            color="white" if v < vmin + 0.6 * (vmax - vmin) else "black")
    if mesh is not None:
        left.colorbar(mesh, ax=list(grid_axes), label="wssm of the best solution", shrink=0.9)
        marks = [Line2D([], [], ls="", marker="*", color="white", markeredgecolor="black", markersize=11,
                        label="best geometry of the design")]
        if empty_cells:
            marks.append(Patch(facecolor=_EMPTY_COLOUR, edgecolor="0.5", label="empty workspace (no wssm)"))
        left.legend(handles=marks, loc="outside lower center", ncols=len(marks), fontsize=8, frameon=False)
    ax = pareto_ax
    for k, d in enumerate(designs):
        rows = [r for r in result.rows if r.design == d and r.wssm is not None]
        if not rows:
            continue
        color = f"C{k % 10}"
        ax.scatter([r.area for r in rows], [r.wssm for r in rows], s=10, alpha=0.35, color=color, linewidths=0)
        front = result.pareto(d)
        ax.plot([r.area for r in front], [r.wssm for r in front], "-o", color=color, markersize=4,
                drawstyle="steps-pre", label=d)
    ax.set_xlabel("workspace area" + (" (base-circle diameters²)" if unit.startswith(" (base") else
                                      " (dimensionless)"))
    ax.set_ylabel("wssm")
    ax.set_title("Pareto front: wssm against area", fontsize=10)
    if designs:
        # outside the axes, so it keeps the points visible
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle(title or (f"sweep, N = {result.resolution}, preload space {result.space}, "
                           f"e = {', '.join(f'{v:.3g}' for v in es)}"), fontsize=11)
    return fig

"""The figure of a design sweep (:func:`vsmlab.sweeps.sweep`): ``wssm`` over ``(r, l)`` per design and the
Pareto front of ``wssm`` against workspace area.

Only the result's rows and methods are used: this module does not import :mod:`vsmlab.sweeps`.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_sweep"]


def plot_sweep(result, *, title: str | None = None) -> Figure:
    """A figure of a sweep: ``wssm`` over ``(r, l)`` per design and the Pareto front of ``wssm`` against area.

    Each design panel shows, for every ``(r, l)``, the *best* kinematic solution's ``wssm`` (the largest
    over solutions and, if several ``e`` were swept, over ``e``); the cell of
    :meth:`~vsmlab.sweeps.SweepResult.best` is starred (ties go to the larger area) and blank cells have
    empty workspaces.  All design panels share one colour scale.  The last panel shows every row as a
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
        One panel per design (a (len(l), len(r)) grid of cells) and the Pareto panel; write it with
        :func:`~vsmlab.viz.save_figure` (150 dpi by default).
    """
    designs = result.designs()
    n = len(designs) + 1
    ncols = min(n, 4)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.6 * nrows), layout="constrained")
    axes = [fig.add_subplot(nrows, ncols, k + 1) for k in range(n)]
    vals = [r.wssm for r in result.rows if r.wssm is not None]
    vmin, vmax = (min(vals), max(vals)) if vals else (0.0, 1.0)
    if vmax <= vmin:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    mesh = None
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
        mesh = ax.pcolormesh(np.arange(len(rs) + 1) - 0.5, np.arange(len(ls) + 1) - 0.5, grid, vmin=vmin,
                             vmax=vmax, cmap="viridis", shading="flat")
        ax.set_xticks(range(len(rs)), [f"{v:.3g}" for v in rs])
        ax.set_yticks(range(len(ls)), [f"{v:.3g}" for v in ls])
        ax.set_xlabel(f"r{unit}")
        ax.set_ylabel(f"l{unit}")
        ax.set_title(d, fontsize=10)
        if d in best:
            i, j = ls.index(best[d].l), rs.index(best[d].r)
            ax.plot([j + 0.32], [i + 0.3], marker="*", color="white", markeredgecolor="black", markersize=11)
            if grid.size <= 64:
                for (ii, jj), v in np.ndenumerate(grid):
                    if np.isfinite(v):
                        ax.text(jj, ii, f"{v:.2f}", ha="center", va="center", fontsize=7,
                                color="white" if v < vmin + 0.6 * (vmax - vmin) else "black")
    if mesh is not None:
        fig.colorbar(mesh, ax=axes[:-1], label="wssm of the best solution", shrink=0.9)
    ax = axes[-1]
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

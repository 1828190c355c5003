"""The paper's Figure 4: minimised and maximised ``ln det K_x`` of ``4R^RR`` on one colour scale.

(Figures 1 and 3, the schematics, are in :mod:`vsmlab.viz._schematics`.)
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis import FIGURE_CELLS, map_quantity
from ..model import design
from .._shared import solution_text
from ._labels import latex_name
from ._maps import figure_legend, map_axes

__all__ = ["FIGURE4_PERCENTILES", "figure4"]

#: Percentiles of the pooled values that bound the shared colour scale of :func:`figure4`.
FIGURE4_PERCENTILES = (0.5, 99.5)


def figure4(r: float = 0.4, l: float = 0.4, e: float = 0.5, solution=(1, 1, 1, 1),
            resolution: int | None = None, *, cells: int = FIGURE_CELLS) -> Figure:
    """The paper's Figure 4: minimised (left) and maximised (right) ``ln det K_x`` of ``4R^RR``.

    Both panels share one colour scale and one colour bar.  The scale spans the central
    :data:`FIGURE4_PERCENTILES` of the values of both panels (a few poses at the workspace boundary, where a
    leg is stretched, are far stiffer and would wash out the rest); the pointed ends of the colour bar mark
    the clipped tails.  The title says which grid the figure used.

    Parameters
    ----------
    r, l, e : float, optional
        Geometry (default the paper's: 0.4, 0.4, 0.5).
    solution : sequence of 4 int, optional
    resolution : int, optional
        Use the paper's grid with this many points per axis; default a grid fitted to the workspace
        (:func:`~vsmlab.analysis.workspace_fitted`).
    cells : int, optional
        Cells across the fitted grid (default :data:`~vsmlab.analysis.FIGURE_CELLS`, 300).

    Returns
    -------
    Figure
    """
    mech = design("4R^RR", r=r, l=l, e=e)
    if resolution is None:
        ws, lo, _, rng = map_quantity(mech, solution, "lndet-min", cells=cells)
    else:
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
    handles = []
    for ax, vals, name in ((axes[0], lo, "minimised"), (axes[1], hi, "maximised")):
        handles += map_axes(ws, vals, label="", ax=ax, vmin=vmin, vmax=vmax, colorbar=False,
                            title=f"{name} $\\ln\\det K_x$ (mean {np.nanmean(vals[np.isfinite(vals)]):.2f})")[2]
    axes[1].set_ylabel("")
    fig.colorbar(axes[0].images[0], ax=list(axes), label=r"$\ln\det K_x$ (one scale for both panels)",
                 shrink=0.92, extend=extend)
    figure_legend(fig, handles, ncol=4)
    fig.suptitle(f"4R^RR ({latex_name('4R^RR')}): r={r:g}, l={l:g}, e={e:g}, solution "
                 f"{solution_text(ws.solution)} of 16, {ws.grid_text()}")
    return fig

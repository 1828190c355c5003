"""The stiffness variation ``sv`` of several designs side by side, on one colour scale (a report figure).

Public functions
----------------
sv_maps_figure  a grid of ``sv`` maps, one panel per design, one shared colour bar
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from scipy.ndimage import binary_dilation

from .._shared import solution_text
from ..analysis import FIGURE_CELLS
from ..errors import InputError

__all__ = ["sv_maps_figure"]

#: Panels per row of :func:`sv_maps_figure` and the size of one panel in inches (width, height): three panels
#: and the colour bar make a figure 9.9 inches wide, so that printed at the width of an A4 page (7.5 inches)
#: its text keeps three quarters of its size (ticks about 7.5 pt).
_COLUMNS = 3
_PANEL_SIZE = (3.3, 3.2)
#: Cells from a singular curve within which a point below the colour scale counts as beside it.
_BESIDE_SINGULAR = 3


def sv_maps_figure(design_ids, *, r: float, l: float, e: float, resolution: int | None = None,
                   space: str = "consistent", geometry: str | None = None, cells: int = FIGURE_CELLS,
                   load=None):
    """Maps of ``sv`` over the workspace of several designs at one geometry, on one colour scale.

    Each design is mapped at its kinematic solution all 1s; the panels are laid out three per row, each
    titled with its design and mean ``sv`` (``wssm`` on the paper's grid), and share one colour bar whose
    range is that of all finite values of all panels, and one legend below them.  By default every
    workspace is on a grid fitted to it (:func:`~vsmlab.analysis.workspace_fitted`); the title says which.

    Parameters
    ----------
    design_ids : sequence of str
        The designs (ids of :data:`vsmlab.model.DESIGN_IDS`), one panel each, in order.
    r, l, e : float
        Geometry: link lengths and base radius.
    resolution : int, optional
        Use the paper's grid with this many points per axis for every workspace; default fitted grids.
    space : {"consistent", "paper"}, optional
        Preload space of the optimisation.
    geometry : str, optional
        Name of the geometry (e.g. ``"A"``), shown in the figure title.
    cells : int, optional
        Cells across each fitted grid (default :data:`~vsmlab.analysis.FIGURE_CELLS`, 300).
    load : array-like, shape (2,), optional
        End-effector load (default none); poses where the springs cannot hold it are left blank.

    Returns
    -------
    fig : Figure
        The figure; panel ``i`` is ``fig.axes[i]`` and its heat map ``fig.axes[i].images[0]``.
    vmin, vmax : float
        The shared colour range (0, 1 when no panel has a finite value): the range of the pooled values, or
        their 1st-99th percentiles when a few points stretch it (:func:`~vsmlab.viz._maps.robust_limits`; the
        colour bar then has pointed ends and says so).

    Raises
    ------
    InputError
        If ``design_ids`` is empty.
    UnknownDesignError
        For an unknown design id.
    EmptyWorkspaceError
        If a design has no workspace point at solution all 1s.
    ResolutionError
        If ``resolution`` is out of range.

    See Also
    --------
    vsmlab.analysis.map_quantity : the values of one panel.
    plot_map : draws one panel.
    """
    from ..analysis import map_quantity
    from ..model import design
    from ._figure import fit_title
    from ._maps import clipped_label, figure_legend, map_axes, robust_limits

    ids = list(design_ids)
    if not ids:
        raise InputError("sv_maps_figure needs at least one design")
    maps = []
    for d in ids:
        mech = design(d, r=r, l=l, e=e)
        if resolution is None:
            ws, values, label, rng = map_quantity(mech, (1,) * mech.n_legs, "sv", space=space, cells=cells,
                                                  load=load)
        else:
            ws, values, label, rng = map_quantity(mech, (1,) * mech.n_legs, "sv", resolution=resolution,
                                                  space=space, load=load)
        maps.append((d, ws, values, label, rng.point_class))
    pooled = np.concatenate([np.asarray(m[2], dtype=float) for m in maps])
    vmin, vmax, extend, clipped = robust_limits(pooled)  # one robust scale for every panel
    ncols = min(_COLUMNS, len(maps))
    nrows = math.ceil(len(maps) / _COLUMNS)
    fig = Figure(figsize=(_PANEL_SIZE[0] * ncols, _PANEL_SIZE[1] * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    used = list(axes[:len(maps)])
    for ax in axes[len(maps):]:
        ax.set_axis_off()
    handles = []
    f = np.zeros(2) if load is None else np.asarray(load, dtype=float)
    beside = 0  # points below the colour scale next to a singular curve (under a load)
    for k, (ax, (d, ws, values, label, classes)) in enumerate(zip(used, maps)):
        wssm_txt = f"{float(np.mean(values[np.isfinite(values)])):.3f}" if np.any(np.isfinite(values)) else "-"
        handles += map_axes(ws, values, label=label, ax=ax, vmin=vmin, vmax=vmax, colorbar=False,
                            classes=classes)[2]
        fit_title(ax, f"{d}, solution {solution_text(ws.solution)}\nmean sv {wssm_txt}", fontsize=10)
        if k % ncols:  # one y label per row, one x label per column
            ax.set_ylabel("")
        if k + ncols < len(maps):
            ax.set_xlabel("")
        if np.any(f != 0) and np.any(ws.filtered):
            grid = np.asarray(ws.to_grid(np.asarray(values, dtype=float)))
            near = binary_dilation(ws.filtered, iterations=_BESIDE_SINGULAR)
            beside += int(np.sum(np.isfinite(grid) & (grid < vmin) & near))
    handles = _merged_counts(handles)
    if beside:
        handles.append(Patch(facecolor=used[0].images[0].cmap(0.0), edgecolor="none",
                             label=f"below the scale, beside a singular curve: holding the load takes large "
                                   f"joint torques there ({beside:,})"))
    shared = f" (one scale for all {_count_word(len(maps))})" if len(maps) > 1 else ""
    label = maps[0][3] + shared
    fig.colorbar(used[0].images[0], ax=used, label=clipped_label(label) if clipped else label, shrink=0.9,
                 extend=extend)
    figure_legend(fig, handles, ncol=2 if any(isinstance(h, Patch) for h in handles) else 4)
    name = f", geometry {geometry}" if geometry else ""
    under = f", load ({f[0]:g}, {f[1]:g})" if np.any(f != 0) else ""
    fig.suptitle(f"sv over the workspace{name}: r={r:g}, l={l:g}, e={e:g}, solution all 1s, {space} preload"
                 f"{under},\n{_grids_text([m[1] for m in maps])}", fontsize=10)
    return fig, vmin, vmax


def _grids_text(workspaces) -> str:
    """The grids of several workspaces: ``paper grid N=201``, or the fitted grids' range of cell sizes."""
    if not any(ws.fitted for ws in workspaces):
        return ", ".join(sorted({ws.grid_text() for ws in workspaces}))
    sizes = [ws.cell_size for ws in workspaces if ws.fitted]
    n = max(int(max(ws.mask.shape)) - 1 for ws in workspaces if ws.fitted)
    span = f"{min(sizes):.2g} to {max(sizes):.2g}" if max(sizes) > min(sizes) * 1.005 else f"{sizes[0]:.2g}"
    return f"grids fitted to each workspace ({n} cells across, cell side {span})"


def _merged_counts(handles) -> list:
    """The legend handles with the entries of one point class (``"text (n)"``, one per panel) merged into
    one entry that counts the points of every panel."""
    out, at = [], {}
    for h in handles:
        text, _, count = h.get_label().rpartition(" (")
        if isinstance(h, Patch) and text and count.endswith(")") and count[:-1].replace(",", "").isdigit():
            n = int(count[:-1].replace(",", ""))
            if text in at:
                h0, n0 = at[text]
                at[text] = (h0, n0 + n)
                h0.set_label(f"{text} ({n0 + n:,})")
                continue
            at[text] = (h, n)
        out.append(h)
    return out


def _count_word(n: int) -> str:
    """``6`` -> ``"six"`` (up to twelve), otherwise the digits."""
    words = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven",
             "twelve")
    return words[n] if 0 <= n < len(words) else str(n)

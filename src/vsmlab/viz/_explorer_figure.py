"""The figure that ``vsmlab explore`` downloads: its map with the pose and its ellipses, and the mechanism.

Public functions
----------------
pose_figure   a map (:func:`plot_map`) with the pose and its min, max and current stiffness ellipses, beside
              the schematic of the mechanism at the pose (:func:`draw_mechanism`)
figure_bytes  a figure as PNG or SVG bytes, for a download
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse

from ..analysis import Workspace, eig_2x2
from ..errors import OptionError
from ._figure import SAVE_METADATA
from ._maps import ELLIPSE_MAX_COLOUR, map_axes
from ._schematics import draw_mechanism

__all__ = ["pose_figure", "figure_bytes", "POSE_ELLIPSE_COLOURS"]

#: Colours of the ellipses at the pose: min, max (as the map's ellipses) and the current preload.
POSE_ELLIPSE_COLOURS = {"min": "white", "max": ELLIPSE_MAX_COLOUR, "current": "tab:orange"}


def pose_figure(ws: Workspace, values, x, ellipses: dict, *, label: str, title: str | None = None,
                size: float | None = None) -> Figure:
    """A map with a pose and its stiffness ellipses, beside the mechanism drawn at the pose.

    Parameters
    ----------
    ws : Workspace
    values : array-like, shape (M,)
        The mapped quantity at ``ws.points``.
    x : pair
        The pose.
    ellipses : dict
        ``{"min": K, "max": K, "current": K}`` (any of them), each ``K`` a 2x2 stiffness; drawn with semi-axes
        proportional to the square roots of the eigenvalues, on one scale.
    label : str
        Colour-bar label.
    title : str, optional
        Title of the map.
    size : float, optional
        Semi-major axis of the largest ellipse, in lengths (default a tenth of the workspace's extent).

    Returns
    -------
    Figure
    """
    x = np.asarray(x, dtype=float).reshape(2)
    fig = Figure(figsize=(12.0, 5.6), layout="constrained")
    ax_map, ax_mech = fig.subplots(1, 2, width_ratios=[1.15, 1.0])
    _, _, handles = map_axes(ws, values, label=label, ax=ax_map, title=title)
    Ks = {k: np.asarray(v, dtype=float) for k, v in ellipses.items()
          if v is not None and np.all(np.isfinite(v))}
    if Ks:
        w = {k: eig_2x2(K[None]) for k, K in Ks.items()}
        big = max(float(np.sqrt(max(ev[0][0, 1], 0.0))) for ev in w.values())
        if size is None:
            span = float(np.ptp(ws.points, axis=0).max()) if ws.n_points > 1 else 1.0
            size = 0.1 * span
        scale = size / big if big > 0 else 0.0
        for name, (ev, vec) in w.items():
            if ev[0, 0] <= 0:
                continue
            major, minor = np.sqrt(ev[0, 1]), np.sqrt(ev[0, 0])
            angle = float(np.degrees(np.arctan2(vec[0, 1, 1], vec[0, 0, 1])))
            colour = POSE_ELLIPSE_COLOURS.get(name, "k")
            ax_map.add_patch(Ellipse(x, 2 * scale * major, 2 * scale * minor, angle=angle, fill=False,
                                     ec=colour, lw=1.8, zorder=8, gid=f"pose-ellipse-{name}"))
            handles.append(Line2D([], [], color=colour, lw=1.8, label=f"{name} $K_x$ at the pose"))
    ax_map.plot([x[0]], [x[1]], "o", mfc="tab:orange", mec="k", ms=7, zorder=9)
    ax_map.legend(handles=handles, loc="upper right", fontsize="x-small", framealpha=0.9, facecolor="0.82")
    draw_mechanism(ws.mechanism, ws.solution, x=x, ax=ax_mech, legend=True)
    return fig


def figure_bytes(fig: Figure, fmt: str, dpi: int = 150) -> bytes:
    """The figure rendered as ``png`` or ``svg`` bytes (SVG without a date, as :func:`save_figure`).

    Raises
    ------
    OptionError
        For another format.
    """
    fmt = str(fmt).lower()
    if fmt not in ("png", "svg"):
        raise OptionError(f"unknown figure format {fmt!r}; allowed: png, svg")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, metadata=SAVE_METADATA[fmt])
    return buf.getvalue()

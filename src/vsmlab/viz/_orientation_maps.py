"""The orientation map of a platform mechanism: at each position, the range of orientations it can reach.

Public functions
----------------
plot_orientation_map   two panels from an :class:`~vsmlab.analysis.OrientationMap`: the span of the longest
                       interval of reachable orientations, and its centre (on a cyclic colour map)
singular_splits        the points whose reachable orientations a near-singular orientation splits (a class
                       of their own in both panels)
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import rc_context
from matplotlib.collections import PatchCollection
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from ..analysis import CONDITION_CUTOFF, OrientationMap, configure
from ..errors import InputError
from .._shared import solution_text
from ._labels import base_circle, geometry_label, length_label

__all__ = ["plot_orientation_map", "singular_splits", "FULL_TURN_COLOUR", "FULL_TURN_HATCH", "SPLIT_COLOUR"]

#: Colour of the points where every sampled orientation is reachable (the platform turns all the way round),
#: in the panel of the interval's centre, where the centre is not defined.
FULL_TURN_COLOUR = "0.32"
#: Hatching of the full-turn cells: a dark hatched grey is told apart from the pale centres near 0 degrees and
#: the dark ones near +-180 of the cyclic colour map (a flat light grey looked like a centre near 0).
FULL_TURN_HATCH = "xx"
#: Colour of the points where a near-singular orientation splits the reachable range (:func:`singular_splits`):
#: a red that neither viridis nor the cyclic map of the centres has.  Drawn as values, these points were
#: isolated bright or dark pixels: a span cut short and the centre of one piece of the range.
SPLIT_COLOUR = "#e8000b"


def singular_splits(om: OrientationMap, condition_cutoff: float = CONDITION_CUTOFF) -> np.ndarray:
    """The points where a run of near-singular orientations splits the reachable ones, shape (R, R).

    At such a point some sampled orientations, between two reachable ones, are reached by every leg but fail
    the condition filter (condition index below ``condition_cutoff``): a singular orientation of the
    mechanism lies there, and the map's longest interval (SPEC section 12) is one piece of the range.  The
    singular set is a thin tube about curves in ``(x, y, phi)``, so a 2-degree sampling hits it at scattered
    points along their projections, which a finer grid turns into dotted lines.

    The candidates are the points whose reachable samples are not one run, and those whose one run is followed
    by a sample that every leg reaches but the filter drops (a gap of such samples closing the circle begins
    with one; one pose per point decides); a candidate's samples are solved again
    (:func:`~vsmlab.analysis.configure`, ``S`` poses per candidate).  A candidate whose count of valid samples
    does not match ``om.count`` (a map computed with another cut-off) is not marked.

    Parameters
    ----------
    om : OrientationMap
    condition_cutoff : float, optional
        The cut-off the map was computed with (default 1e-4).

    Returns
    -------
    ndarray of bool, shape (R, R)
        Indexed ``[iy, ix]`` as ``om.count``.

    Raises
    ------
    InputError
        If ``om`` is not an :class:`~vsmlab.analysis.OrientationMap`.
    """
    if not isinstance(om, OrientationMap):
        raise InputError(f"singular_splits needs an OrientationMap, got {type(om).__name__}")
    S = om.phis.size
    partial = om.reachable & ~om.full
    length = np.where(partial, np.rint(np.nan_to_num(om.hi - om.lo) / om.step) + 1, 0).astype(np.int64)
    candidate = partial & (om.count > length)
    iy, ix = np.nonzero(partial & (om.count == length))
    if iy.size:
        first = np.rint((om.lo[iy, ix] - om.phis[0]) / om.step).astype(np.int64)
        after = om.phis[(first + length[iy, ix]) % S]
        cfg = configure(om.mechanism, np.column_stack([om.xs[ix], om.ys[iy], after]), om.solution,
                        condition_cutoff=condition_cutoff)
        opens = cfg.leg_reachable.all(axis=1) & ~cfg.valid
        candidate[iy[opens], ix[opens]] = True
    out = np.zeros(om.count.shape, dtype=bool)
    iy, ix = np.nonzero(candidate)
    if iy.size == 0:
        return out
    P = iy.size
    poses = np.column_stack([np.repeat(om.xs[ix], S), np.repeat(om.ys[iy], S), np.tile(om.phis, P)])
    cfg = configure(om.mechanism, poses, om.solution, condition_cutoff=condition_cutoff)
    valid = cfg.valid.reshape(P, S)
    singular = cfg.leg_reachable.all(axis=1).reshape(P, S) & ~valid
    # Walk twice round the circle (so that a gap across -pi is seen whole): state 1 after a valid sample,
    # 2 inside a gap of singular samples that followed one, 0 otherwise; a valid sample in state 2 closes
    # such a gap.
    state = np.zeros(P, dtype=np.int8)
    split = np.zeros(P, dtype=bool)
    for j in range(2 * S):  # a loop over orientation samples, each vectorised over the candidates
        v, s = valid[:, j % S], singular[:, j % S]
        split |= v & (state == 2)
        state = np.where(v, 1, np.where(s & (state > 0), 2, 0)).astype(np.int8)
    out[iy, ix] = split & (valid.sum(axis=1) == om.count[iy, ix])
    return out


def plot_orientation_map(om: OrientationMap, *, title: str | None = None) -> Figure:
    """The orientation map: for each ``(x, y)``, the range of ``phi`` the platform can reach.

    Left: the span ``hi - lo`` of the longest interval of reachable orientations (degrees; 360 where the
    platform turns all the way round).  Right: the interval's centre ``(lo + hi) / 2`` in degrees, on a cyclic
    colour map; points that reach every orientation are hatched grey.  Points where a near-singular
    orientation splits the reachable range (:func:`singular_splits`) are red in both panels: there the span
    is one piece of the range and its centre says nothing of the range.  Both panels show the bases and the
    circle through them; points where no orientation is reachable are blank.  Each grid point is drawn as one
    square cell (the title gives its side): a finer picture needs a finer grid (``resolution`` of
    :func:`~vsmlab.analysis.orientation_map`; the cost grows with its square).

    Parameters
    ----------
    om : OrientationMap
        From :func:`~vsmlab.analysis.orientation_map`.
    title : str, optional
        Default: the mechanism, its geometry and platform, the solution, the grid and the sampling.

    Returns
    -------
    Figure
        The span and the centre panels, one colour bar each.

    Raises
    ------
    InputError
        If ``om`` is not an :class:`~vsmlab.analysis.OrientationMap` or no point reaches any orientation.
    """
    if not isinstance(om, OrientationMap):
        raise InputError(f"plot_orientation_map needs an OrientationMap, got {type(om).__name__}")
    if not np.any(om.reachable):
        raise InputError("the orientation map has no reachable point: nothing to draw (try another solution, a "
                         "finer grid or other lengths)")
    mech = om.mechanism
    fig = Figure(figsize=(12.0, 5.6), layout="constrained")
    axes = fig.subplots(1, 2)
    xs, ys = om.xs, om.ys
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    split = singular_splits(om)
    span = np.degrees(np.where(split, np.nan, om.span))
    centre = np.degrees(np.where(om.full | split, np.nan, (om.lo + om.hi) / 2))
    centre = (centre + 180.0) % 360.0 - 180.0
    im = axes[0].imshow(np.ma.masked_invalid(span), origin="lower", extent=extent, cmap="viridis", vmin=0.0,
                        vmax=360.0, interpolation="nearest")
    fig.colorbar(im, ax=axes[0], shrink=0.85, label="span of reachable phi (longest interval), degrees")
    full = np.where(om.full, 1.0, np.nan)
    axes[1].imshow(np.ma.masked_invalid(full), origin="lower", extent=extent, cmap=ListedColormap([FULL_TURN_COLOUR]),
                   vmin=0.0, vmax=1.0, interpolation="nearest")
    if np.any(om.full):  # hatch the full-turn cells: one rectangle per cell, no edges
        iy, ix = np.nonzero(om.full)
        cells = [Rectangle((xs[j] - dx / 2, ys[i] - dy / 2), dx, dy) for i, j in zip(iy, ix)]
        with rc_context({"hatch.color": "0.8", "hatch.linewidth": 0.5}):
            axes[1].add_collection(PatchCollection(cells, facecolor="none", edgecolor="none", linewidth=0.0,
                                                   hatch=FULL_TURN_HATCH, zorder=2))
    im = axes[1].imshow(np.ma.masked_invalid(centre), origin="lower", extent=extent, cmap="twilight_shifted",
                        vmin=-180.0, vmax=180.0, interpolation="nearest")
    fig.colorbar(im, ax=axes[1], shrink=0.85, label="centre of that interval, degrees")
    if np.any(split):
        for ax in axes:
            ax.imshow(np.ma.masked_invalid(np.where(split, 1.0, np.nan)), origin="lower", extent=extent,
                      cmap=ListedColormap([SPLIT_COLOUR]), vmin=0.0, vmax=1.0, interpolation="nearest", zorder=3)
    c, radius = base_circle(mech)
    ok = np.argwhere(om.reachable)
    pts = np.stack([xs[ok[:, 1]], ys[ok[:, 0]]], axis=-1)
    allp = np.vstack([mech.bases, pts - [dx, dy], pts + [dx, dy], c - radius, c + radius])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.06 * float(np.max(hi - lo))
    for ax, name in zip(axes, ("span", "centre")):
        ax.add_patch(Circle(c, radius, fill=False, ls="--", lw=1.0, color="0.35", zorder=4))
        ax.plot(mech.bases[:, 0], mech.bases[:, 1], "o", color="k", mec="w", ms=7, zorder=6)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_xlabel(length_label("x", mech))
        ax.set_ylabel(length_label("y", mech))
    axes[0].set_title("range of reachable orientations phi")
    axes[1].set_title("where that range is centred")
    handles = [Line2D([], [], ls="", marker="o", color="k", mec="w", ms=7, label="bases"),
               Line2D([], [], color="0.35", ls="--", lw=1.0, label="base circle"),
               Patch(fc=FULL_TURN_COLOUR, ec="0.85", hatch=FULL_TURN_HATCH, lw=0.0,
                     label="every orientation reachable (full turn)")]
    if np.any(split):
        handles.append(Patch(fc=SPLIT_COLOUR, lw=0.0, label=f"a near-singular orientation splits the range "
                                                            f"({int(np.sum(split))} points)"))
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=10, frameon=False,
               columnspacing=1.2, handlelength=1.6)
    if title is None:
        n_full = int(np.sum(om.full))
        title = (f"Orientation map of {mech.name}: {geometry_label(mech)}, platform a = {mech.platform_radius:g}, "
                 f"solution {solution_text(om.solution)}\npaper grid N={xs.size} (cell side {dx:.3g}), phi sampled "
                 f"every {math.degrees(om.step):g} deg; {int(np.sum(om.reachable))} positions reach some orientation, "
                 f"{n_full} every one")
    fig.suptitle(title, fontsize=11)
    return fig

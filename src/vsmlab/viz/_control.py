"""Figures of stiffness control: the reachable stiffness ellipses at a pose, and a preload path.

Public functions
----------------
reach_figure  the envelope of the reachable stiffness ellipses at a pose, sample ellipses, ``k_d`` by direction
path_figure   motor positions and achieved against target stiffness along a path
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..analysis import StiffnessEnvelope, support_curve
from ..errors import InputError
from .._shared import solution_text
from ._labels import geometry_label
from ._maps import ellipse_axes

__all__ = ["reach_figure", "path_figure", "REACH_MAX_COLOUR", "REACH_MIN_COLOUR", "REACH_SAMPLE_COLOUR"]

#: Colours of the outer envelope (max of ``k_d``), the inner one (min of ``k_d``) and the sample ellipses.
REACH_MAX_COLOUR = "tab:red"
REACH_MIN_COLOUR = "tab:blue"
REACH_SAMPLE_COLOUR = "0.6"


def reach_figure(env: StiffnessEnvelope, *, mechanism=None, solution=None, index: int = 0, title: str | None = None,
                 load=None) -> Figure:
    """The reachable stiffness ellipses at one pose of a :class:`~vsmlab.analysis.StiffnessEnvelope`.

    Left: the ellipses of sample reachable ``K_x`` (semi-axes ``sqrt(lambda)`` along the eigenvectors, grey),
    the boundary of the convex hull of every reachable ellipse (support function ``sqrt(max k_d)``, red) and
    the convex set that every reachable ellipse contains (``sqrt(min k_d)``, blue), in units of
    ``sqrt(stiffness)``.  Right: the min and max of ``k_d`` against the direction.

    Parameters
    ----------
    env : StiffnessEnvelope
    mechanism : Mechanism, optional
        For the title.
    solution : sequence of int, optional
        For the title.
    index : int, optional
        Which pose of ``env`` (default the first).
    title : str, optional
    load : array-like, shape (2,), optional
        For the title.

    Returns
    -------
    Figure
        Two panels, the ellipses and ``k_d`` against the direction; not saved (:func:`~vsmlab.viz.save_figure` does).

    Raises
    ------
    InputError
        If ``index`` is not a pose of ``env`` or the pose has no reachable stiffness (infeasible).
    """
    if not isinstance(env, StiffnessEnvelope):
        raise InputError(f"reach_figure needs a StiffnessEnvelope, got {type(env).__name__}")
    if not 0 <= index < env.x.shape[0]:
        raise InputError(f"index {index} is not a pose of the envelope ({env.x.shape[0]} poses)")
    kmin, kmax = env.kdir_min[index], env.kdir_max[index]
    if not np.all(np.isfinite(kmin)) or not np.all(np.isfinite(kmax)):
        raise InputError(f"pose {env.x[index].tolist()} has no reachable stiffness (outside the workspace, or the "
                         "springs cannot hold the load)")
    fig = Figure(figsize=(11.0, 5.2), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=(1.0, 1.15))
    K = env.samples[index]
    K = K[np.all(np.isfinite(K), axis=(1, 2))]
    major, minor, angle, ok = ellipse_axes(K)
    if np.any(ok):
        coll = EllipseCollection(2 * major[ok], 2 * minor[ok], angle[ok], units="xy", offsets=np.zeros((ok.sum(), 2)),
                                 offset_transform=ax.transData, facecolors="none", edgecolors=REACH_SAMPLE_COLOUR,
                                 linewidths=0.6, zorder=2)
        coll.set_gid("reach-samples")
        ax.add_collection(coll)
    outer = support_curve(env.direction_deg, kmax)
    inner = support_curve(env.direction_deg, kmin)
    ax.plot(outer[:, 0], outer[:, 1], color=REACH_MAX_COLOUR, lw=2.0, zorder=3, gid="reach-outer")
    ax.plot(inner[:, 0], inner[:, 1], color=REACH_MIN_COLOUR, lw=2.0, zorder=3, gid="reach-inner")
    span = 1.08 * float(np.max(np.abs(outer)))
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.set_xlabel(r"$x$ component ($\sqrt{\mathrm{stiffness}}$)")
    ax.set_ylabel(r"$y$ component ($\sqrt{\mathrm{stiffness}}$)")
    ax.set_title("reachable stiffness ellipses", fontsize=10)
    ax.legend(handles=[Line2D([], [], color=REACH_MAX_COLOUR, lw=2, label=r"hull of all: $\sqrt{\max k_d}$"),
                       Line2D([], [], color=REACH_MIN_COLOUR, lw=2, label=r"inside all: $\sqrt{\min k_d}$"),
                       Line2D([], [], color=REACH_SAMPLE_COLOUR, lw=0.8,
                              label=f"{int(ok.sum())} sample reachable ellipses")],
              loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, fontsize="small", frameon=False)
    # (below the axes: inside, the legend covered the hull curve, which fills the square view)
    a = np.concatenate([env.direction_deg, [180.0]])
    bx.fill_between(a, np.r_[kmin, kmin[:1]], np.r_[kmax, kmax[:1]], color="0.9", zorder=1, label="reachable")
    bx.plot(a, np.r_[kmax, kmax[:1]], color=REACH_MAX_COLOUR, lw=1.8, label=r"max $k_d$", gid="kdir-max")
    bx.plot(a, np.r_[kmin, kmin[:1]], color=REACH_MIN_COLOUR, lw=1.8, label=r"min $k_d$", gid="kdir-min")
    bx.set_xlim(0.0, 180.0)
    bx.set_xticks(np.arange(0, 181, 30))
    bx.set_ylim(0.0, 1.05 * float(np.max(kmax)))
    bx.set_xlabel("direction $d$ (degrees from the x axis)")
    bx.set_ylabel(r"$k_d = d^T K_x d$ over the preload")
    cert = bool(np.all(env.certified[index]))
    bx.set_title("stiffness along each direction" + ("" if cert else " (some directions NOT certified)"),
                 fontsize=10)
    bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=3, fontsize="small", frameon=False)
    bx.grid(True, color="0.9", lw=0.6)
    if title is None:
        x = env.x[index]
        at = f"({x[0]:g}, {x[1]:g})" if len(x) == 2 else f"({x[0]:g}, {x[1]:g}, phi = {np.degrees(x[2]):g} deg)"
        title = f"reachable stiffness at {at}"
        if mechanism is not None:
            title = f"{mechanism.name}: {geometry_label(mechanism)}" + (
                f", solution {solution_text(solution)}" if solution is not None else "") + (
                f", platform a = {mechanism.platform_radius:g}" if mechanism.platform is not None else "") + "\n" + title
        if load is not None and np.any(np.asarray(load) != 0):
            title += f", load ({load[0]:g}, {load[1]:g})"
    fig.suptitle(title, fontsize=11)
    return fig


def path_figure(s, motor, motor_labels, achieved, target, *, target_label: str, jumps=None, reachable=None,
                title: str | None = None) -> Figure:
    """Motor positions and achieved against target stiffness along a path.

    Parameters
    ----------
    s : array-like, shape (R,)
        Path parameter of every row (e.g. the arc length).
    motor : array-like, shape (R, n_springs)
        Motor positions (rad), plotted as given: unwrapped along the path, as :class:`~vsmlab.analysis.PathResult`
        gives them.
    motor_labels : sequence of str, length n_springs
    achieved, target : array-like, shape (R, c)
        Achieved and target values of the target's ``c`` columns (``kxx, kxy, kyy``; ``lndet``; ``kdir``).
    target_label : str
        Names of the columns, comma-separated (the legend); one name is also the y label of the lower panel
        (``ln det K_x``, ``k_d``), several are labelled as the entries of ``K_x``.
    jumps : array-like of bool, shape (R,), optional
        Rows where the solution jumped (marked by vertical lines).
    reachable : array-like of bool, shape (R,), optional
        Rows where the target was reached (the others are marked).
    title : str, optional

    Returns
    -------
    Figure
    """
    s = np.asarray(s, dtype=float)
    motor = np.asarray(motor, dtype=float)
    achieved = np.atleast_2d(np.asarray(achieved, dtype=float).T).T
    target = np.atleast_2d(np.asarray(target, dtype=float).T).T
    if motor.shape[0] != s.size or achieved.shape[0] != s.size or target.shape != achieved.shape:
        raise InputError("path_figure: motor, achieved and target need one row per path point")
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax, bx = fig.subplots(2, 1, sharex=True)
    for k, label in enumerate(motor_labels):
        ax.plot(s, motor[:, k], lw=1.6, label=label)
    ax.set_ylabel("motor position (rad)")
    ax.grid(True, color="0.9", lw=0.6)
    names = [t.strip() for t in target_label.split(",")]
    for k in range(achieved.shape[1]):
        line = bx.plot(s, achieved[:, k], lw=1.8, label=f"achieved {names[k] if k < len(names) else k}")[0]
        bx.plot(s, target[:, k], lw=1.0, ls="--", color=line.get_color(),
                label=f"target {names[k] if k < len(names) else k}")
    if reachable is not None:
        miss = ~np.asarray(reachable, dtype=bool)
        if np.any(miss):
            for k in range(achieved.shape[1]):
                bx.plot(s[miss], achieved[miss, k], "x", color="k", ms=5,
                        label="not reachable (nearest)" if k == 0 else None)
    jumped = np.zeros(s.size, dtype=bool) if jumps is None else np.asarray(jumps, dtype=bool)
    for ax_ in (ax, bx):
        for x0 in s[jumped]:
            ax_.axvline(x0, color="tab:red", lw=0.8, ls=":")
    bx.set_xlabel("path length")
    if len(names) == 1:
        unit = {"ln det K_x": r"$\ln\det K_x$", "k_d": r"$k_d = d^T K_x d$"}
        bx.set_ylabel(unit.get(names[0], names[0]))
    else:
        bx.set_ylabel(r"entries of $K_x$ (stiffness)")
    bx.grid(True, color="0.9", lw=0.6)
    # the legends beside the panels, never over the data; the jump lines in both
    jump = Line2D([], [], color="tab:red", lw=0.8, ls=":", label=f"solution jumps ({int(jumped.sum())})")
    for ax_ in (ax, bx):
        handles = ax_.get_legend_handles_labels()[0] + ([jump] if jumped.any() else [])
        ax_.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="x-small",
                   frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig

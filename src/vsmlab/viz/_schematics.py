"""Schematics of mechanisms in the style of the paper's Figure 1, and its Figures 1 and 3.

Public functions
----------------
draw_mechanism        a schematic at a pose: ground, links, joints, SEA (single) and VIA (double) arrows
design_overview       the paper's Figure 1: all six designs, grouped like the paper
base_geometry_figure  the paper's Figure 3: bases on the circle of radius ``e`` for 2, 3 and 4 legs
"""

from __future__ import annotations

import math

import numpy as np

from .._shared import free_direction
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerBase
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon
from matplotlib.path import Path

from ..analysis import as_poses, configure, leg_forward_kinematics, well_conditioned_pose
from ..errors import InputError
from ..model import DESIGN_IDS, DESIGNS, SEA, VIA, Mechanism, design, parse_solution, symmetric_bases
from .._shared import solution_text
from ._figure import figure_axes, fit_title
from ._labels import display_name, geometry_label, latex_name

__all__ = ["draw_mechanism", "design_overview", "base_geometry_figure", "OVERVIEW_LABEL_SIZE"]

_SEA_COLOUR = "tab:blue"
_VIA_COLOUR = "tab:red"
_LINK_COLOUR = "0.15"
_EE_COLOUR = "tab:orange"
_GROUPS = ("VIA in the base", "activated passive joints", "additional legs")
#: Font size of the base labels in :func:`design_overview`: the report draws it 10.5 inches wide and prints it
#: 7.5 wide, so 11 pt prints at 7.9 (the 9 pt of a single schematic printed at 6.4).
OVERVIEW_LABEL_SIZE = 11.0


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


def _base_label(ax, c, direction, u, text, fontsize):
    """The label of the base at ``c`` beyond its ground symbol (``direction``, unit vector towards the ground):
    the text's centre is offset, in points, from the hatching's far edge by half its box along ``direction``,
    so that no font size puts it on the hatching (at a fixed 3.4 ``u`` a larger font did)."""
    d = np.asarray(direction, dtype=float)
    edge = np.asarray(c, dtype=float) + 2.1 * u * d  # the hatching ends 2.05 u from the joint
    half = (0.75 * abs(d[0]) + 0.6 * abs(d[1])) * fontsize + 1.5  # "B_1" is some 1.5 x 1.2 font sizes
    ax.annotate(text, xy=edge, xytext=(half * d[0], half * d[1]), textcoords="offset points", ha="center",
                va="center", fontsize=fontsize, zorder=8)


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


def _legend_entries(platform: bool = False):
    last = (Line2D([], [], ls="", marker="s", mfc=_EE_COLOUR, mec="k", ms=9, alpha=0.7, label="platform")
            if platform else Line2D([], [], ls="", marker="o", mfc=_EE_COLOUR, mec="k", ms=9, label="end-effector"))
    handles = [
        Line2D([], [], color=_LINK_COLOUR, lw=3.0, solid_capstyle="round", label="link"),
        Line2D([], [], ls="", marker="o", mfc="w", mec="k", ms=7, label="passive joint"),
        _Symbol("sea"), _Symbol("via"), _Symbol("ground"), last,
    ]
    labels = ["link", "passive joint", "SEA (single arrow)", "VIA (double arrow)", "base (ground)",
              "platform (arrow: orientation phi)" if platform else "end-effector"]
    return handles, labels, {_Symbol: _SymbolHandler()}


def draw_mechanism(mech: Mechanism, solution=None, x=None, ax=None, title: str | None = None, *,
                   legend: bool = True, label_size: float = 9.0) -> Figure:
    """A schematic of a mechanism at a pose, in the style of the paper's Figure 1.

    Bases with a ground symbol, proximal and distal links, joints as circles, the end-effector (orange), an
    SEA joint marked by a single curved arrow around it (blue), a VIA joint by two opposed curved arrows
    (red); passive joints are plain circles.  Arrows sit in the largest gap between the links at the joint.

    Parameters
    ----------
    mech : Mechanism
    solution : sequence of int, optional
        Kinematic solution (default all 1).
    x : array-like, shape (m,), optional
        End-effector position ``(x, y)``; for a platform its pose ``(x, y, phi)``, ``phi`` in radians (default
        :func:`~vsmlab.analysis.well_conditioned_pose`).  A platform is drawn as the polygon of its attachment
        points (passive joints) with its centre and a tick along its orientation.
    ax : matplotlib.axes.Axes, optional
    title : str, optional
        Default: the design, its paper name, the solution and the pose.
    legend : bool, optional
        Add the legend of the symbols (default True).
    label_size : float, optional
        Font size in points of the base labels ``B_i`` (default 9), each set beyond its ground symbol.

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
    m = mech.dof
    if x is None:
        x = well_conditioned_pose(mech, sol)
    x = np.asarray(x, dtype=float) if np.ndim(x) else x
    if np.size(x) != m:
        what = "(x, y)" if m == 2 else "(x, y, phi) of the platform, phi in radians"
        raise InputError(f"x must be one pose {what}, got {np.size(x)} numbers")
    x = as_poses(x, m).reshape(-1)
    cfg = configure(mech, x[None], sol)
    if not cfg.reachable[0]:
        configure(mech, x[None], sol, strict=True)  # raises UnreachablePoseError naming the leg
    bases = mech.bases
    ends = cfg.leg_ends[0]  # (n, 2): the end-effector, or the platform's attachment points
    _, elbows = leg_forward_kinematics(bases, mech.r, mech.l, cfg.theta[0], cfg.phi[0])
    allp = np.concatenate([bases, elbows, ends, x[None, :2]])
    size = float(np.max(np.abs(allp - mech.centroid)))
    u = 0.05 * max(size, 1e-9)
    lo, hi = allp.min(axis=0) - 5 * u, allp.max(axis=0) + 5 * u
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    given_ax = ax is not None
    fig, ax = figure_axes(ax, (6.4, min(9.0, max(3.0, 6.4 * aspect)) + (1.9 if legend else 0.9)))
    for i, leg in enumerate(mech.legs):
        B, E = bases[i], elbows[i]
        th = float(cfg.theta[0, i])
        tp = th + float(cfg.phi[0, i])
        P = ends[i]
        ax.plot([B[0], E[0], P[0]], [B[1], E[1], P[1]], color=_LINK_COLOUR, lw=3.0, solid_capstyle="round",
                zorder=2)
        out = B - mech.centroid
        out_angle = math.atan2(out[1], out[0]) if np.hypot(*out) > 1e-12 else -math.pi / 2
        for art in _ground_artists(B, -_unit(th), u):  # ground on the side opposite the proximal link
            ax.add_artist(art) if isinstance(art, Line2D) else ax.add_patch(art)
        _base_label(ax, B, -_unit(th), u, f"$B_{{{i + 1}}}$", label_size)
        joints = ((B, leg.base_joint, [th], out_angle), (E, leg.elbow_joint, [th + math.pi, tp], None))
        for pos, joint, links, prefer in joints:
            ax.add_patch(Circle(pos, 0.55 * u, fc="w", ec="k", lw=1.2, zorder=6))
            if isinstance(joint, (SEA, VIA)):
                alpha = free_direction(links, prefer)
                span = math.radians(52 if prefer is not None else 64)  # base joints: keep clear of the ground
                for art in _arrow_artists(pos, alpha, 1.6 * u, "via" if isinstance(joint, VIA) else "sea",
                                          span=span):
                    ax.add_patch(art)
    if mech.platform is None:
        ax.add_patch(Circle(x, 0.8 * u, fc=_EE_COLOUR, ec="k", lw=1.2, zorder=7))
    else:
        _draw_platform(ax, x, ends, u)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    if title is None:
        where = (f"x = ({x[0]:.3g}, {x[1]:.3g})" if m == 2 else
                 f"\nplatform a = {mech.platform_radius:g} at (x, y, phi) = ({x[0]:.3g}, {x[1]:.3g}, "
                 f"{math.degrees(x[2]):.3g} deg)")
        title = f"{display_name(mech)}\n{geometry_label(mech)}, solution {solution_text(sol)}, {where}"
    if given_ax:  # in someone's grid of axes: wrap or shrink the title so it keeps out of its neighbours
        fit_title(ax, title, fontsize=10)
    else:
        ax.set_title(title, fontsize=10)
    if legend:
        handles, labels, hmap = _legend_entries(platform=mech.platform is not None)
        ax.legend(handles, labels, handler_map=hmap, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=3,
                  fontsize="small", frameon=False, handlelength=3.0, handleheight=2.2)
    return fig


def _draw_platform(ax, x, ends, u):
    """A platform at pose ``x`` (3,): the polygon of its attachment points ``ends`` (n, 2) around its centre,
    passive joints at the points, the centre and a tick along the orientation."""
    centre = np.asarray(x[:2])
    order = np.argsort(np.arctan2(ends[:, 1] - centre[1], ends[:, 0] - centre[0]))
    poly = Polygon(ends[order], closed=True, fc=_EE_COLOUR, ec="k", lw=1.4, alpha=0.55, zorder=5)
    poly.set_gid("platform")
    ax.add_patch(poly)
    for P in ends:
        ax.add_patch(Circle(P, 0.55 * u, fc="w", ec="k", lw=1.2, zorder=6))
    reach = float(np.max(np.linalg.norm(ends - centre, axis=1)))
    tip = centre + 0.6 * reach * _unit(float(x[2]))
    ax.annotate("", xy=tip, xytext=centre, zorder=7,
                arrowprops=dict(arrowstyle="-|>", color="k", lw=1.2, shrinkA=0, shrinkB=0, mutation_scale=10))
    ax.add_patch(Circle(centre, 0.35 * u, fc="k", ec="k", zorder=7))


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
            draw_mechanism(mech, ax=ax, legend=False, label_size=OVERVIEW_LABEL_SIZE,
                           title=f"{d}   {latex_name(d)}\np = {info.p} actuated coordinates, {info.n_motors} motors")
    handles, labels, hmap = _legend_entries()
    fig.legend(handles, labels, handler_map=hmap, loc="outside lower center", ncol=6, fontsize="medium",
               frameon=False, handlelength=3.0, handleheight=2.2)
    fig.suptitle(f"Six planar 2-DOF variable stiffness mechanisms (r={r:g}, l={l:g}, e={e:g}, solution all 1)",
                 fontsize=13)
    return fig


def _sketch_end(E, th, l, e):
    """End of the distal link of the sketched leg from the elbow ``E`` (proximal link at angle ``th``): bent
    back by 80 degrees to the left, or to the right when that keeps it clear of the origin and its axes."""
    axes = [np.linspace([0.0, 0.0], [0.5 * e, 0.0], 20), np.linspace([0.0, 0.0], [0.0, 0.5 * e], 20)]
    marks = np.concatenate(axes)

    def end(sign):
        return E + l * _unit(th + sign * math.radians(80))

    def clearance(F):
        link = np.linspace(E, F, 30)
        return float(np.min(np.linalg.norm(link[:, None, :] - marks[None, :, :], axis=-1)))

    left, right = end(1.0), end(-1.0)
    if clearance(left) >= 0.15 * e or clearance(left) >= clearance(right):
        return left
    return right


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
        F = _sketch_end(E, th, l, e)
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
        lim = max(1.38 * e, float(np.max(np.abs(np.concatenate([E, F])))) + 0.2 * e)  # the sketched leg too
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"n = {n} legs: bases at angles " +
                     ", ".join(f"{math.degrees(math.atan2(p[1], p[0])) % 360:.0f}°" for p in b), fontsize=10)
    fig.suptitle(f"Base joints (dots) on a circle of radius e = {e:g} about the workspace origin O;\nlengths "
                 f"normalised to its diameter 2e = {2 * e:g} (sketched leg: r = {r:g}, l = {l:g})", fontsize=11)
    return fig

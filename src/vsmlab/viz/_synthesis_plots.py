"""The figures of a design synthesis (:func:`vsmlab.synthesize`): convergence, trade-off (Pareto) and the best
design beside the best paper design.

Only the result's fields are used (evaluations with ``number``, ``state``, ``values``, ``quantities``,
``feasible``; the task's objectives and constraints): this module does not import :mod:`vsmlab.synthesis`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .._shared import solution_text
from ._maps import plot_map
from ._schematics import draw_mechanism

__all__ = ["synthesis_convergence_figure", "synthesis_pareto_figure", "synthesis_comparison_figure"]

_FEASIBLE = "tab:blue"
_MISSED = "0.6"
_FAILED = "tab:red"
_BEST = "black"
_PAPER = "tab:orange"


def _signed(goal, v):
    return v if goal.sense == "maximise" else -v


def synthesis_convergence_figure(result) -> Figure:
    """Every evaluation's objective by trial, and the best so far, one panel per objective.

    Evaluations meeting the constraints are blue dots, those missing one grey, failed ones red ticks along the
    bottom; the black steps are the best so far (meeting the constraints); the dashed orange line is the best
    paper design on the same task (``result.baseline``).

    Parameters
    ----------
    result : vsmlab.synthesis.SynthesisResult

    Returns
    -------
    Figure
    """
    task = result.task
    goals = task.objectives
    fig = Figure(figsize=(7.0, 3.2 * len(goals)), layout="constrained")
    evs = sorted(result.evaluations, key=lambda e: e.number)
    paper = result.best_paper() if result.baseline else None
    for k, goal in enumerate(goals):
        ax = fig.add_subplot(len(goals), 1, k + 1)
        done = [e for e in evs if e.state == "complete"]
        ok = [e for e in done if e.feasible]
        missed = [e for e in done if not e.feasible]
        ax.scatter([e.number for e in ok], [e.values[k] for e in ok], s=14, color=_FEASIBLE,
                   label="meets the constraints" if task.constraints else "evaluation", zorder=3)
        if missed:
            ax.scatter([e.number for e in missed], [e.values[k] for e in missed], s=14, facecolors="none",
                       edgecolors=_MISSED, label="misses a constraint", zorder=2)
        xs, ys, best = [], [], None
        for e in evs:
            if e.feasible and (best is None or _signed(goal, e.values[k]) > _signed(goal, best)):
                best = e.values[k]
            if best is not None:
                xs.append(e.number)
                ys.append(best)
        if xs:
            ax.step(xs, ys, where="post", color=_BEST, lw=1.6, label="best so far", zorder=4)
        failed = [e for e in evs if e.state == "failed"]
        if failed:
            ax.plot([e.number for e in failed], [0.0] * len(failed), "|", color=_FAILED, ms=10,
                    transform=ax.get_xaxis_transform(), label=f"failed ({len(failed)})", zorder=5)
        if paper is not None and len(paper.values) > k:
            ax.axhline(paper.values[k], color=_PAPER, ls="--", lw=1.2,
                       label=f"best paper design ({paper.design}): {paper.values[k]:.4g}")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"{goal.label} ({'max' if goal.sense == 'maximise' else 'min'})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right" if goal.sense == "maximise" else "upper right")
    fig.suptitle(f"{task.name}: {len(evs)} evaluations ({result.failed} failed)", fontsize=10)
    return fig


def synthesis_pareto_figure(result) -> Figure | None:
    """The trade-off of a synthesis: the first two objectives with the Pareto front, or, for one objective,
    the objective against the first constraint's quantity with its bounds.

    The paper designs at geometries A and B (``result.baseline``) are labelled orange squares.

    Parameters
    ----------
    result : vsmlab.synthesis.SynthesisResult

    Returns
    -------
    Figure or None
        None for one objective without constraints (the convergence figure says everything).
    """
    task = result.task
    if len(task.objectives) >= 2:
        gx, gy = task.objectives[0], task.objectives[1]
        kx, ky = gx.label, gy.label
        front = result.pareto
    elif task.constraints:
        gx, gy = task.constraints[0], task.objectives[0]
        kx, ky = gx.label, gy.label
        front = () if result.best is None else (result.best,)
    else:
        return None
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()

    def xy(evs):
        pts = [(e.quantities.get(kx), e.quantities.get(ky)) for e in evs]
        return [(a, b) for a, b in pts if a is not None and b is not None]

    done = [e for e in result.evaluations if e.state == "complete"]
    for evs, style in (([e for e in done if e.feasible], dict(s=14, color=_FEASIBLE, label="meets the constraints")),
                       ([e for e in done if not e.feasible], dict(s=14, facecolors="none", edgecolors=_MISSED,
                                                                    label="misses a constraint"))):
        pts = xy(evs)
        if pts:
            ax.scatter(*zip(*pts), zorder=2, **style)
    if front:
        pts = sorted(xy(front))
        ax.plot(*zip(*pts), "-o", color=_BEST, ms=5, lw=1.4, zorder=4,
                label="Pareto front" if len(task.objectives) >= 2 else f"best (trial {front[0].number})")
    base = [e for e in result.baseline if e.state == "complete"]
    for e in base:
        p = xy([e])
        if p:
            ax.scatter(*p[0], marker="s", s=28, color=_PAPER, zorder=5)
            left = e.design.endswith(" A")  # geometry A labelled to the left, B to the right: no overlaps
            ax.annotate(e.design, p[0], fontsize=6, xytext=(-4 if left else 4, 3), textcoords="offset points",
                        color="0.25", ha="right" if left else "left")
    if base:
        ax.scatter([], [], marker="s", s=28, color=_PAPER, label="paper designs at geometries A and B")
    if len(task.objectives) == 1:
        for bound in (gx.min, gx.max):
            if bound is not None:
                ax.axvline(bound, color="0.3", ls=":", lw=1.2)
        xlim = ax.get_xlim()
        lo = gx.min if gx.min is not None else xlim[0] - (xlim[1] - xlim[0])
        hi = gx.max if gx.max is not None else xlim[1] + (xlim[1] - xlim[0])
        ax.axvspan(lo, hi, color=_FEASIBLE, alpha=0.06, label=f"meets the constraint on {kx}")
        ax.set_xlim(xlim)
    ax.set_xlabel(kx + ("" if gx.sense is None else f" ({'max' if gx.sense == 'maximise' else 'min'})"))
    ax.set_ylabel(f"{ky} ({'max' if gy.sense == 'maximise' else 'min'})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    what = "Pareto front" if len(task.objectives) >= 2 else "objective against the first constraint"
    ax.set_title(f"{task.name}: {what}", fontsize=10)
    return fig


def synthesis_comparison_figure(details, *, load=None) -> Figure:
    """The best design beside the best paper design on the same task: drawings above, ``sv`` maps below.

    Parameters
    ----------
    details : sequence of (str, Evaluation, SolutionDetail)
        As :func:`vsmlab.synthesis.comparison_details` returns them (one or two).
    load : sequence of float, optional
        The task's load, for the title.

    Returns
    -------
    Figure
        The maps share one colour scale.
    """
    n = len(details)
    fig = Figure(figsize=(5.2 * n, 9.4), layout="constrained")
    vals = [d.sv[np.isfinite(d.sv)] for _, _, d in details]
    vals = np.concatenate(vals) if vals else np.zeros(0)
    vmin, vmax = (float(vals.min()), float(vals.max())) if vals.size else (0.0, 1.0)
    if vmax <= vmin:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    for k, (title, ev, d) in enumerate(details):
        ax = fig.add_subplot(2, n, k + 1)
        mech = d.workspace.mechanism
        x = None
        if d.workspace.n_points:
            finite = np.isfinite(d.sv)
            pts = d.workspace.poses[finite] if np.any(finite) else d.workspace.poses
            centre = np.mean(d.workspace.points, axis=0)
            x = pts[int(np.argmin(np.linalg.norm(pts[:, :2] - centre, axis=1)))]
        draw_mechanism(mech, d.solution, x=x, ax=ax, title=f"{title}\nsolution {solution_text(d.solution)}",
                       legend=(k == 0))
        ax2 = fig.add_subplot(2, n, n + k + 1)
        quantities = ", ".join(f"{key} {v:.4g}" for key, v in ev.quantities.items()
                               if v is not None and key not in ("link-length", "actuators"))
        plot_map(d.workspace, d.sv, label="sv = ln det K_max - ln det K_min", ax=ax2, vmin=vmin, vmax=vmax,
                 title=_wrap(quantities), colorbar=(k == n - 1), legend=(k == 0))
    if load is not None:
        fig.suptitle(f"on the same task, under the load ({', '.join(f'{v:g}' for v in load)})", fontsize=10)
    return fig


def _wrap(text: str, width: int = 48) -> str:
    words, lines, line = text.split(", "), [], ""
    for w in words:
        if line and len(line) + len(w) + 2 > width:
            lines.append(line + ",")
            line = w
        else:
            line = f"{line}, {w}" if line else w
    lines.append(line)
    return "\n".join(lines)


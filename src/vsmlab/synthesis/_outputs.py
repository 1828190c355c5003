"""The files of a synthesis: the best design (or the Pareto front) as mechanism files, and the tables.

In the output folder, every file written atomically (:func:`vsmlab.io.atomic_write`):

- ``best.toml`` (one objective): the best design, a mechanism file every command reads
  (``vsmlab table --mechanism DIR/best.toml`` gives the study's ``wssm`` in the recorded solution's column);
- ``pareto/NNNN.toml`` and ``pareto.csv`` (several objectives): the front, one file per design, by trial;
- ``study.csv``: one row per evaluation (state, reason, design, variables, solution, every quantity);
- ``paper.csv``: the paper's designs at geometries A and B on the same task.

The figures are drawn by :mod:`vsmlab.viz` (``synthesis_*_figure``); :func:`comparison_details` gives what
the comparison figure shows.
"""

from __future__ import annotations

import csv
import io
import os

from .._shared import solution_text
from ..errors import OptionError
from ..io import atomic_write, dump_mechanism
from ..model import Mechanism
from ._driver import SynthesisResult
from ._evaluate import Evaluation, solution_detail
from ._space import DESIGN_PARAM, candidate_mechanism
from ._task import Task

__all__ = ["write_outputs", "best_mechanism", "comparison_details", "study_rows", "STUDY_CSV", "PARETO_CSV",
           "PAPER_CSV", "BEST_TOML", "PARETO_DIR"]

STUDY_CSV = "study.csv"
PARETO_CSV = "pareto.csv"
PAPER_CSV = "paper.csv"
BEST_TOML = "best.toml"
PARETO_DIR = "pareto"


def _num(v) -> str:
    return "" if v is None else repr(float(v))


def _labels(task: Task) -> list:
    out = []
    for g in task.objectives + task.constraints:
        if g.label not in out:
            out.append(g.label)
    return out


def study_rows(task: Task, evaluations) -> tuple:
    """The header and rows of ``study.csv`` (also of ``pareto.csv`` and ``paper.csv``).

    Parameters
    ----------
    task : Task
    evaluations : sequence of Evaluation
        One row each, in the given order.

    Returns
    -------
    header : list of str
        ``trial, state, design``, the variables, ``solution``, the objectives' and constraints' labels,
        ``feasible, points, seconds, worker, reason``.
    rows : list of list of str
    """
    names = [v.name for v in task.variables]
    extra = sorted({k for e in evaluations for k in e.params if k != DESIGN_PARAM and k not in names})
    labels = _labels(task)
    header = ["trial", "state", "design"] + names + extra + ["solution"] + labels + ["feasible", "points", "seconds",
                                                                                    "worker", "reason"]
    rows = []
    for e in evaluations:
        rows.append([str(e.number) if e.number >= 0 else "", e.state, e.design]
                    + [_num(e.params.get(n)) for n in names + extra]
                    + ["" if e.solution is None else solution_text(e.solution)]
                    + [_num(e.quantities.get(k)) for k in labels]
                    + [str(e.feasible).lower(), str(e.points), f"{e.seconds:.4f}", e.worker, e.reason])
    return header, rows


def _write_csv(path, header, rows):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    with atomic_write(path) as fh:
        fh.write(buf.getvalue())


def best_mechanism(task: Task, ev: Evaluation) -> Mechanism:
    """The mechanism of an evaluation, named after the task and the trial.

    Parameters
    ----------
    task : Task
    ev : Evaluation
        A study's evaluation (its ``params``).

    Returns
    -------
    Mechanism
    """
    mech = candidate_mechanism(task, ev.params)
    return Mechanism(mech.legs, f"{ev.design} (trial {ev.number})", mech.platform)


def _description(task, ev):
    vals = ", ".join(f"{k} = {v:.6g}" for k, v in ev.quantities.items() if v is not None)
    check = ""
    if task.region.kind == "workspace" and any(g.quantity == "wssm" for g in task.objectives):
        load = "" if task.load is None else f" --load {','.join(f'{v:g}' for v in task.load)}"
        check = (f"; vsmlab table --mechanism best.toml --resolution {task.resolution}{load} gives wssm in column "
                 f"{solution_text(ev.solution)}")
        if task.min_condition != 1e-4:
            check = ""
    return (f"vsmlab synthesize: task {task.name!r}, trial {ev.number}, solution {solution_text(ev.solution)}: "
            f"{vals}{check}")


def write_outputs(result: SynthesisResult, folder=None) -> tuple:
    """Write the mechanism files and tables of a synthesis (see the module docstring).

    Parameters
    ----------
    result : SynthesisResult
    folder : str or path-like, optional
        Default the study's folder (``result.output``).

    Returns
    -------
    tuple of str
        The files written.

    Raises
    ------
    OptionError
        Without a folder (a study kept in memory and none given).
    """
    folder = result.output if folder is None else os.fspath(folder)
    if folder is None:
        raise OptionError("write_outputs needs a folder: the study was kept in memory")
    os.makedirs(folder, exist_ok=True)
    task = result.task
    written = []
    header, rows = study_rows(task, result.evaluations)
    path = os.path.join(folder, STUDY_CSV)
    _write_csv(path, header, rows)
    written.append(path)
    if result.baseline:
        header, rows = study_rows(task, result.baseline)
        path = os.path.join(folder, PAPER_CSV)
        _write_csv(path, header, rows)
        written.append(path)
    if len(task.objectives) == 1:
        if result.best is not None:
            path = os.path.join(folder, BEST_TOML)
            dump_mechanism(best_mechanism(task, result.best), path, description=_description(task, result.best))
            written.append(path)
    elif result.pareto:
        pdir = os.path.join(folder, PARETO_DIR)
        os.makedirs(pdir, exist_ok=True)
        keep = set()
        for ev in result.pareto:
            name = f"{ev.number:04d}.toml"
            keep.add(name)
            dump_mechanism(best_mechanism(task, ev), os.path.join(pdir, name), description=_description(task, ev))
            written.append(os.path.join(pdir, name))
        for old in os.listdir(pdir):  # a front of an earlier run that this one has improved on
            if old.endswith(".toml") and old not in keep:
                os.remove(os.path.join(pdir, old))
        header, rows = study_rows(task, result.pareto)
        path = os.path.join(folder, PARETO_CSV)
        _write_csv(path, ["file"] + header, [[f"{PARETO_DIR}/{ev.number:04d}.toml"] + row
                                              for ev, row in zip(result.pareto, rows)])
        written.append(path)
    return tuple(written)


def comparison_details(result: SynthesisResult) -> tuple:
    """The best design and the best paper design on the task, each with its per-point ``sv``, for the figure.

    Parameters
    ----------
    result : SynthesisResult

    Returns
    -------
    tuple of (str, Evaluation, SolutionDetail)
        ``(title, evaluation, detail)`` of the best design (the first of the Pareto front for several
        objectives) and of the best paper design; empty when the study has no design meeting the constraints.
    """
    task = result.task
    out = []
    best = result.best if result.best is not None else (result.pareto[0] if result.pareto else None)
    if best is None:
        return ()
    mech = best_mechanism(task, best)
    out.append((f"synthesised: {best.design}, trial {best.number}", best, solution_detail(task, mech, best.solution)))
    paper = result.best_paper()
    if paper is not None and paper.solution is not None:
        from ..model import design
        p = paper.params
        pm = design(p["design"], p["r"], p["l"], p["e"], platform=dict(task.fixed).get("platform", 0.0))
        out.append((f"best paper design: {paper.design}", paper, solution_detail(task, pm, paper.solution)))
    return tuple(out)

"""The ``vsmlab synthesize`` sub-command: a mechanism optimised for a task file (see :mod:`vsmlab.synthesis`)."""

from __future__ import annotations

import os
import sys

from .._shared import solution_text
from ..errors import OptionError
from ._options import add_cluster_args, require_extra, scheduler_from_args

__all__ = ["register"]


class _Progress:
    """A tqdm bar of the evaluations with the best so far (only on a terminal, after a second)."""

    def __init__(self):
        self._bar = None

    def __call__(self, done, total, what):
        if self._bar is None:
            from tqdm import tqdm
            self._bar = tqdm(total=total, desc=what, unit="eval", disable=None, delay=1.0, leave=False,
                             file=sys.stderr)
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def best(self, ev, best):
        if self._bar is not None and best is not None:
            self._bar.set_postfix_str(f"best {best.values[0]:.4g} ({best.design}, trial {best.number})",
                                      refresh=False)

    def close(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _note(text):
    print(f"vsmlab: note: {text}", file=sys.stderr)


def _params_text(ev, task) -> str:
    parts = [f"{k} = {v:.4g}" for k, v in ev.params.items() if k != "design"]
    return ", ".join(parts)


def _summary(ev, task) -> str:
    vals = ", ".join(f"{g.label} {v:.4f}" for g, v in zip(task.objectives, ev.values))
    cons = ", ".join(f"{g.label} {ev.quantities.get(g.label):.4g}" for g in task.constraints
                     if ev.quantities.get(g.label) is not None and g.label not in [o.label for o in task.objectives])
    sol = "" if ev.solution is None else f", solution {solution_text(ev.solution)}"
    return f"{ev.design}{sol}: {vals}" + (f" ({cons})" if cons else "")


def _cmd_synthesize(args):
    require_extra("optuna", command="synthesize", what="Optuna", extra="synthesis")
    scheduler = scheduler_from_args(args)
    if args.workers is not None and scheduler is not None:
        raise OptionError("--workers sets the size of the local cluster; it does not apply with --scheduler")
    if args.evaluations < 1:
        raise OptionError(f"--evaluations {args.evaluations} must be a positive integer")
    from ..synthesis import load_task
    task = load_task(args.task)  # a bad task fails here, before Dask or Optuna start
    if scheduler != "serial":
        require_extra("distributed", command="synthesize", what="Dask (or use --scheduler serial)", extra="sweep")
    output = args.output or os.path.splitext(os.path.basename(args.task))[0] + "-synthesis"
    from ..synthesis import comparison_details, synthesize, write_outputs
    from ..viz import (save_figure, synthesis_comparison_figure, synthesis_convergence_figure,
                       synthesis_pareto_figure)
    bar = _Progress()
    try:
        result = synthesize(task, evaluations=args.evaluations, seed=args.seed, scheduler=scheduler,
                            n_workers=args.workers, output=output, resume=args.resume, progress=bar,
                            callback=bar.best, note=_note)
    except KeyboardInterrupt:
        bar.close()
        print(f"vsmlab: synthesize interrupted; the finished evaluations are in {output}/study.db, run the same "
              "command again to continue", file=sys.stderr)
        return 130
    finally:
        bar.close()
    written = list(write_outputs(result))
    figures = [("convergence.png", synthesis_convergence_figure(result)), ("pareto.png", synthesis_pareto_figure(result))]
    details = comparison_details(result)
    if details:
        figures.append(("comparison.png", synthesis_comparison_figure(details, load=task.load)))
    for name, fig in figures:
        if fig is not None:
            path = os.path.join(output, name)
            save_figure(fig, path)
            written.append(path)
    lines = [f"synthesize {task.name!r}: {len(result.evaluations)} evaluations ({result.computed} computed, "
             f"{result.resumed} resumed from {output}/study.db; {result.failed} failed) in {result.seconds:.1f} s on "
             f"{result.scheduler}, seed {result.seed}"]
    if result.interrupted:
        lines.append(f"{result.interrupted} evaluation(s) lost in flight by killed runs were computed again")
    if len(task.objectives) == 1:
        if result.best is None:
            lines.append("no evaluation meets every constraint: no best.toml")
        else:
            b = result.best
            lines.append(f"best (trial {b.number}): {_summary(b, task)}; {_params_text(b, task)}")
    else:
        lines.append(f"Pareto front: {len(result.pareto)} designs (pareto.csv, pareto/*.toml)")
        for ev in result.pareto[:10]:
            lines.append(f"  trial {ev.number}: {_summary(ev, task)}; {_params_text(ev, task)}")
    paper = result.best_paper()
    if paper is not None:
        lines.append(f"best paper design on this task: {_summary(paper, task)}"
                     + ("" if paper.feasible else " (misses a constraint)"))
    lines.append("wrote " + ", ".join(written))
    sys.stdout.write("\n".join(lines) + "\n")
    return 0 if (result.best is not None or result.pareto) else 1


def register(sub) -> None:
    """Add the ``synthesize`` sub-command to an argparse sub-parsers object."""
    p = sub.add_parser(
        "synthesize", help="a mechanism optimised for a task file (design, link lengths, bases, springs), on Dask",
        description="Optimise a mechanism for the task in TASK.toml (SPEC section 13): Optuna's TPE sampler asks "
        "for candidates, Dask evaluates them (a local cluster by default), and every evaluation is stored in "
        "DIR/study.db as it finishes; running the command again (or --resume) continues the study.  Writes "
        "DIR/best.toml (or pareto/*.toml and pareto.csv for several objectives), study.csv, paper.csv (the "
        "paper's designs on the same task), convergence.png, pareto.png and comparison.png.")
    p.add_argument("task", metavar="TASK.toml", help="the task file (examples/pick-and-place.toml)")
    p.add_argument("--evaluations", type=int, default=200, metavar="N",
                   help="evaluations the study should hold (default 200; a stored study is continued up to N)")
    p.add_argument("--seed", type=int, metavar="S", help="the sampler's seed (default: the stored study's, or random)")
    add_cluster_args(p, metavar="serial|tcp://host:port", scheduler_help="'serial' (in this process, deterministic "
                     "with --seed) or the address of a running Dask scheduler; default a new local cluster")
    p.add_argument("--output", metavar="DIR", help="the study's folder (default TASK-synthesis)")
    p.add_argument("--resume", action="store_true",
                   help="continue the study in DIR (an error if there is none); without it a study of the same "
                   "task in DIR is continued too, one of another task is an error")
    p.set_defaults(func=_cmd_synthesize)

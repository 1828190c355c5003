"""Design synthesis: a mechanism optimised for a task (``vsmlab synthesize``, SPEC section 13).

A task file names the candidates (a choice among the paper's designs, or a mechanism file), the design
variables, the region the end-effector must cover, the load, and the objectives and constraints
(:func:`load_task`).  :func:`synthesize` asks Optuna's TPE sampler for candidates, evaluates them on Dask (or
in this process) with vsmlab's certified analysis (:func:`evaluate_candidate`), and keeps every evaluation in
a study that survives a kill (:class:`StudyStore`, SQLite).  :func:`write_outputs` writes ``best.toml`` (or
``pareto/*.toml`` and ``pareto.csv``), ``study.csv`` and ``paper.csv``; the figures are :mod:`vsmlab.viz`'s
(:func:`comparison_details` gives what the comparison figure draws).
"""

from ._task import (QUANTITIES, POINT_QUANTITIES, DESIGN_QUANTITIES, DIRECTIONAL, STATISTICS, REGION_KINDS, Variable,
                    Goal, Region, Task, load_task, task_from_dict, task_from_text)
from ._space import DESIGN_PARAM, candidate_mechanism, candidate_label, suggest, centre_params
from ._evaluate import (Evaluation, SolutionDetail, evaluate_candidate, evaluate_mechanism, evaluate_paper_design,
                        region_grid, solution_detail, COMPLETE, FAILED)
from ._store import STUDY_FILE, STUDY_NAME, StudyStore
from ._driver import SynthesisResult, synthesize, best_evaluation, pareto_evaluations, PAPER_BASELINE
from ._outputs import (write_outputs, best_mechanism, comparison_details, study_rows, STUDY_CSV, PARETO_CSV, PAPER_CSV,
                       BEST_TOML, PARETO_DIR)

__all__ = ["QUANTITIES", "POINT_QUANTITIES", "DESIGN_QUANTITIES", "DIRECTIONAL", "STATISTICS", "REGION_KINDS",
           "Variable", "Goal", "Region", "Task", "load_task", "task_from_dict", "task_from_text", "DESIGN_PARAM",
           "candidate_mechanism", "candidate_label", "suggest", "centre_params", "Evaluation", "SolutionDetail",
           "evaluate_candidate", "evaluate_mechanism", "evaluate_paper_design", "region_grid", "solution_detail",
           "COMPLETE", "FAILED", "STUDY_FILE", "STUDY_NAME", "StudyStore", "SynthesisResult", "synthesize",
           "best_evaluation", "pareto_evaluations", "PAPER_BASELINE", "write_outputs", "best_mechanism",
           "comparison_details", "study_rows", "STUDY_CSV", "PARETO_CSV", "PAPER_CSV", "BEST_TOML", "PARETO_DIR"]

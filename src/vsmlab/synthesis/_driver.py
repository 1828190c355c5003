"""The synthesis driver: Optuna's sampler asked and told from vsmlab, evaluations on Dask or in this process.

The loop keeps as many evaluations in flight as the cluster has worker threads, plus one queued (so that a
worker never waits for the sampler); each is stored as it finishes (:class:`~vsmlab.synthesis.StudyStore`),
then the sampler is asked for the next.  ``scheduler="serial"`` runs one evaluation at a time in this process:
with a seed, the same study every time.  A worker that dies takes only its evaluation: Dask runs it again
on another worker, and one that keeps killing workers (``KilledWorker``) is stored as failed.

Why Optuna: a maintained library whose TPE sampler takes a categorical design choice and continuous
variables together, several objectives (a Pareto front) and constraints, driven with ask and tell from our
own loop (so Dask, not Optuna, runs the evaluations), and whose study lives in SQLite, one transaction per
trial, so it survives a kill.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from .._shared import check_progress, duration_text, report_progress
from .._cluster import dask_client, dask_setup  # dask_setup: the hook of the workers preloading this module
from ..errors import OptionError
from ..model import DESIGN_IDS
from ._evaluate import COMPLETE, FAILED, Evaluation, evaluate_candidate, evaluate_paper_design
from ._space import centre_params, suggest
from ._store import StudyStore, import_optuna, quiet_optuna
from ._task import Task, load_task

__all__ = ["SynthesisResult", "synthesize", "best_evaluation", "pareto_evaluations", "dask_setup",
           "PAPER_BASELINE"]

#: The paper's designs at its two geometries, evaluated on every task as the baseline.
PAPER_BASELINE = tuple((d, g) for g in ("A", "B") for d in DESIGN_IDS)


@dataclass(frozen=True)
class SynthesisResult:
    """A synthesis study and how this run went.

    Attributes
    ----------
    task : Task
    evaluations : tuple of Evaluation
        Every finished evaluation of the study, by trial number (this run's and earlier runs').
    best : Evaluation or None
        The best evaluation meeting every constraint (one objective); None if none meets them.
    pareto : tuple of Evaluation
        The evaluations meeting every constraint that no other one dominates (several objectives; the best
        alone for one), by the first objective.
    baseline : tuple of Evaluation
        The paper's designs at geometries A and B on the same task (:data:`PAPER_BASELINE`).
    computed : int
        Evaluations this run.
    resumed : int
        Evaluations found in the store.
    interrupted : int
        Evaluations lost in flight by killed runs (computed again, not counted).
    seed : int
    seconds : float
        Wall time of this run.
    loop_seconds : float
        Wall time of the evaluation loop alone, after the probes and the cluster's start (throughput:
        ``(computed - probed) / loop_seconds``).
    scheduler : str
        ``serial``, ``LocalCluster(2 workers)`` or the scheduler's address.
    output : str or None
    estimate : str
        The estimate given before the evaluations.
    probed : int
        Evaluations of this run computed in this process first, for the estimate (the first of a new study).
    """

    task: Task
    evaluations: tuple
    best: Evaluation | None
    pareto: tuple
    baseline: tuple
    computed: int
    resumed: int
    interrupted: int
    seed: int
    seconds: float
    loop_seconds: float
    scheduler: str
    output: str | None = None
    estimate: str = field(default="", repr=False)
    probed: int = 0

    @property
    def failed(self) -> int:
        """Failed evaluations (legs that never meet, an empty region, ...)."""
        return sum(e.state == FAILED for e in self.evaluations)

    def best_paper(self) -> Evaluation | None:
        """The best of :attr:`baseline` by the first objective, meeting the constraints if any does."""
        return best_evaluation(self.task, self.baseline, require_feasible=False)


def _signed(task, ev, k=0):
    v = ev.values[k]
    return v if task.objectives[k].sense == "maximise" else -v


def best_evaluation(task: Task, evaluations, *, require_feasible: bool = True) -> Evaluation | None:
    """The best complete evaluation by the first objective among those meeting every constraint.

    Parameters
    ----------
    task : Task
    evaluations : sequence of Evaluation
    require_feasible : bool, optional
        If False and none meets the constraints, the one missing them least.

    Returns
    -------
    Evaluation or None
        Ties go to the earlier evaluation.
    """
    done = [e for e in evaluations if e.state == COMPLETE]
    ok = [e for e in done if e.feasible]
    if not ok and not require_feasible:
        if not done:
            return None
        least = min(sum(e.violation) for e in done)
        ok = [e for e in done if sum(e.violation) == least]
    if not ok:
        return None
    return max(ok, key=lambda e: (_signed(task, e), -e.number))


def pareto_evaluations(task: Task, evaluations) -> tuple:
    """The evaluations meeting every constraint that no other one dominates (by the objectives' senses).

    Parameters
    ----------
    task : Task
    evaluations : sequence of Evaluation
        The candidates, failed and infeasible ones included (they are left out).

    Returns
    -------
    tuple of Evaluation
        Sorted by the first objective, best first; of equal objective vectors only the earliest is kept.
    """
    ok = [e for e in evaluations if e.feasible]
    vals = [tuple(_signed(task, e, k) for k in range(len(task.objectives))) for e in ok]
    front, seen = [], set()
    for i, (e, v) in enumerate(zip(ok, vals)):
        if v in seen:
            continue
        dominated = any(all(a >= b for a, b in zip(w, v)) and any(a > b for a, b in zip(w, v))
                        for j, w in enumerate(vals) if j != i)
        if not dominated:
            front.append(e)
            seen.add(v)
    return tuple(sorted(front, key=lambda e: (-_signed(task, e), e.number)))


def _client_for(scheduler, n_workers):
    """``(client, cluster or None, label, owned)`` for a scheduler option (:func:`vsmlab._cluster.dask_client`);
    the caller closes what it owns."""
    return dask_client(scheduler, n_workers, preload="vsmlab.synthesis._driver",
                       missing='synthesis on Dask needs Dask: pip install "vsmlab[sweep]" (or use '
                       "scheduler='serial')")


def _slots(client) -> int:
    return max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))


def _compile_kernels(note):
    """Compile the certified optimiser's kernels (or load them from Numba's cache) before a probe is timed.

    Otherwise the first probes time Numba's compilation (17 and 33 s for the first two of the wide example
    after a change to the kernels, against about 1 s), the estimate comes out ten times too long, and those
    seconds are stored as the evaluations' own.
    """
    from ..analysis.certified import COMPILE_SECONDS, kernels_cached, load_kernels

    if kernels_cached() is False:
        if note is not None:
            note(f"compiling the certified optimiser's kernels first (about {COMPILE_SECONDS:.0f} s, once: Numba "
                 "caches them; `make install` does it ahead)")
        load_kernels()


def _estimate(task, study, stored, recovered, remaining, slots, label, record, note=None):
    """``(text, probed)``: the expected time of the evaluations left.

    From the stored evaluations' mean time when there are a few; else the first evaluations of a new study,
    one per design at the centre of the box, are computed here first (stored like any other: ``probed`` of
    them) and timed, after the kernels are compiled.
    """
    done = [e.seconds for e in stored if e.state == COMPLETE]
    probed = 0
    if len(done) >= 3:
        per, how = sum(done) / len(done), f"the mean of {len(done)} stored evaluations"
    else:
        _compile_kernels(note)
        times = []
        fresh = not stored and not recovered  # a new study: the probes are its first trials
        for lab, _ in task.bases[:remaining]:
            params = centre_params(task, lab)
            if fresh:
                with quiet_optuna():
                    study.enqueue_trial(params)
                    trial = study.ask()
                    params = suggest(trial, task)  # the enqueued values
            ev = evaluate_candidate(task, params)
            if fresh:
                record(trial, ev)
                probed += 1
            times.append(ev.seconds)
        per = sum(times) / len(times)
        how = ("the first evaluations, one per design at the centre of the box, computed here: "
               + ", ".join(f"{lab} {t:.2f} s" for (lab, _), t in zip(task.bases, times)))
    left = remaining - probed
    text = (f"{left} evaluations at about {per:.2f} s each ({how}) on {label}: expect about "
            f"{duration_text(left * per / max(1, slots))}")
    if task.directional:
        text += ("; the directional quantities (kdir, lambda, anisotropy) run the directional branch and bound at "
                 "every point, slow today")
    return text, probed


def synthesize(task, *, evaluations: int = 200, seed: int | None = None, scheduler=None,
               n_workers: int | None = None, output=None, resume: bool = False, progress=None, callback=None,
               note=None, baseline: bool = True, sampler=None) -> SynthesisResult:
    """Optimise a mechanism for a task: Optuna's TPE sampler, evaluations on Dask, a study that survives.

    Parameters
    ----------
    task : Task, str or path-like
        A :class:`Task` or a task file (:func:`load_task`; SPEC section 13).
    evaluations : int, optional
        The number of evaluations the study should hold (default 200); a stored study is continued up to it.
    seed : int, optional
        The sampler's seed (default: the stored study's, or a new random one, kept in the study).
    scheduler : None, "serial", str or distributed.Client, optional
        None: a new LocalCluster of ``n_workers`` single-threaded processes; ``"serial"``: in this process,
        one evaluation at a time (deterministic with a seed); ``"tcp://host:port"``: an existing scheduler; or a
        connected Client.
    n_workers : int, optional
        Workers of the new LocalCluster (default: the number of cores).
    output : str or path-like, optional
        The folder of the study (``study.db``); None keeps it in memory.  :func:`write_outputs` writes the
        result files there.
    resume : bool, optional
        Require a stored study in ``output``.  Without it a stored study of the same task is continued too.
    progress : callable or bool, optional
        ``progress(done, total, "evaluations")``, called after the estimate with the evaluations stored so far,
        then after each.
    callback : callable, optional
        ``callback(evaluation, best)`` after each evaluation is stored (``best``: the best so far, or None).
    note : callable, optional
        ``note(text)`` with the estimate, before the evaluations, and a line about recovered trials.
    baseline : bool, optional
        Evaluate the paper's designs at geometries A and B on the task too (once per study; default True).
    sampler : optuna.samplers.BaseSampler, optional
        Another sampler (default Optuna's TPE with the seed; ``make bench`` gives a ``RandomSampler`` so that
        runs on one and two workers evaluate the same candidates).

    Returns
    -------
    SynthesisResult

    Raises
    ------
    OptionError
        For a bad number of evaluations or workers, a folder holding another task's study, or an unreachable
        scheduler.
    MissingDependencyError
        Without Optuna (the ``synthesis`` extra), or without Dask for a scheduler other than ``"serial"``.

    Examples
    --------
    >>> import vsmlab
    >>> from vsmlab.synthesis import task_from_text
    >>> task = task_from_text('''
    ... [design]
    ... designs = ["2R^2RR", "3R^RR"]
    ... [task]
    ... resolution = 15
    ... [[objectives]]
    ... maximise = "wssm"
    ... ''')
    >>> res = vsmlab.synthesize(task, evaluations=3, seed=1, scheduler="serial", baseline=False)
    >>> res.best.design, round(res.best.values[0], 4), len(res.evaluations)
    ('2R^2RR', 3.1873, 3)
    """
    t_start = time.perf_counter()
    optuna = import_optuna()
    if not isinstance(task, Task):
        task = load_task(task)
    if isinstance(evaluations, bool) or int(evaluations) != evaluations or evaluations < 1:
        raise OptionError(f"evaluations={evaluations!r} must be a positive integer")
    evaluations = int(evaluations)
    if n_workers is not None and (int(n_workers) != n_workers or n_workers < 1):
        raise OptionError(f"workers={n_workers!r} must be a positive integer")
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed):
        raise OptionError(f"seed={seed!r} must be an integer")
    progress = check_progress(progress)
    store = StudyStore(task, output, seed, resume=resume)
    client = cluster = None
    owned = False
    label = "serial"
    try:
        recovered = store.recover()
        if recovered and note is not None:
            note(f"{recovered} evaluation(s) in flight when an earlier run was killed: they are computed again")
        stored = store.evaluations()
        resumed = len(stored)
        remaining = max(0, evaluations - resumed)
        # a resumed study gets its own stream of random numbers (the same one would repeat the first run's)
        sampler_seed = (store.seed + 7919 * resumed) % (2 ** 32)
        if sampler is None:
            sampler = optuna.samplers.TPESampler(seed=sampler_seed,
                                                 n_startup_trials=max(10, min(25, evaluations // 10)))
        study = store.study(sampler)
        records = list(stored)
        best = [best_evaluation(task, records)]

        def record(trial, ev, report=True):
            ev = store.tell(study, trial, ev)
            records.append(ev)
            if ev.feasible and (best[0] is None or _signed(task, ev) > _signed(task, best[0])):
                best[0] = ev
            if report:  # not during the probes: the estimate comes first, then the progress
                report_progress(progress, min(len(records), evaluations), evaluations, "evaluations")
            if callback is not None:
                callback(ev, best[0])

        slots = 1
        if remaining and scheduler != "serial":
            if scheduler is None:  # our own cluster: start it after the estimate
                slots = int(n_workers) if n_workers else (os.cpu_count() or 1)
                label = f"LocalCluster({slots} workers)"
            else:
                client, cluster, label, owned = _client_for(scheduler, n_workers)
                slots = _slots(client)
        estimate, probed = "", 0
        if remaining:
            estimate, probed = _estimate(task, study, stored, recovered, remaining, slots, label,
                                         lambda trial, ev: record(trial, ev, report=False), note)
            remaining -= probed
            if note is not None:
                note(estimate)
        report_progress(progress, min(len(records), evaluations), evaluations, "evaluations")
        if remaining and scheduler is None:
            client, cluster, label, owned = _client_for(scheduler, n_workers)
            slots = _slots(client)

        t_loop = time.perf_counter()

        def ask():
            with quiet_optuna():
                trial = study.ask()
                return trial, suggest(trial, task)

        if remaining and client is None:
            for _ in range(remaining):
                trial, params = ask()
                record(trial, evaluate_candidate(task, params))
        elif remaining:
            _dask_loop(client, task, remaining, slots + 1, ask, record)
        loop_seconds = time.perf_counter() - t_loop
        base = ()
        if baseline:
            base = _baseline(store, task, client)
        records.sort(key=lambda e: e.number)
        return SynthesisResult(task, tuple(records), best_evaluation(task, records),
                               pareto_evaluations(task, records), base, len(records) - resumed, resumed,
                               store.interrupted(), store.seed, time.perf_counter() - t_start, loop_seconds, label,
                               store.folder, estimate, probed)
    finally:
        if owned:
            client.close()
            if cluster is not None:
                cluster.close()
        store.close()


def _dask_loop(client, task, remaining, depth, ask, record):
    """Keep ``depth`` evaluations in flight until ``remaining`` are stored."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    submitted = 0
    trial_of = {}
    pending = as_completed()

    def submit():
        nonlocal submitted
        trial, params = ask()
        fut = client.submit(evaluate_candidate, task, params, pure=False)
        trial_of[fut.key] = (trial, params)
        pending.add(fut)
        submitted += 1

    try:
        while submitted < min(depth, remaining):
            submit()
        for fut in pending:
            trial, params = trial_of.pop(fut.key)
            try:
                ev = fut.result()
            except KilledWorker as exc:
                ev = Evaluation(dict(params), params.get("design", task.bases[0][0]), FAILED,
                                f"the evaluation killed its workers ({exc})")
            record(trial, ev)
            fut.release()
            if submitted < remaining:
                submit()
    finally:
        left = [f for f in pending.futures] if hasattr(pending, "futures") else []
        if left:
            client.cancel(left)


def _baseline(store, task, client) -> tuple:
    """The paper designs at A and B on the task: stored in the study once, computed on the cluster."""
    stored = store.get_attr("paper")
    if stored is None:
        if client is None:
            evs = [evaluate_paper_design(task, d, g) for d, g in PAPER_BASELINE]
        else:
            futs = [client.submit(evaluate_paper_design, task, d, g, pure=False) for d, g in PAPER_BASELINE]
            evs = client.gather(futs)
        stored = [{"params": e.params, "design": e.design, "state": e.state, "reason": e.reason,
                   "solution": None if e.solution is None else list(e.solution), "values": list(e.values),
                   "quantities": e.quantities, "violation": list(e.violation), "points": e.points,
                   "seconds": e.seconds} for e in evs]
        if all(all(math.isfinite(v) for v in s["values"]) for s in stored):
            store.set_attr("paper", stored)
    return tuple(Evaluation(s["params"], s["design"], s["state"], s["reason"],
                            None if s["solution"] is None else tuple(s["solution"]), tuple(s["values"]),
                            s["quantities"], tuple(s["violation"]), s["points"], s["seconds"])
                 for s in stored)

"""Design sweeps: ``wssm`` and workspace area over a grid of geometries, on Dask or serially.

One row per design, geometry ``(r, l, e)`` and kinematic solution.  Rows are computed in independent
tasks (a few solutions of one geometry each) on a :mod:`dask.distributed` cluster (by default a
``LocalCluster`` with one single-threaded worker process per core, or an existing cluster given by its
scheduler address) and appended to a CSV file as their task finishes, one flushed line each.  A re-run with the same output file resumes: rows already in the file
(keyed by design, r, l, e and solution) are read back instead of computed.  If a worker dies, the
scheduler re-runs its tasks elsewhere; each row is still written once.

For a user-defined :class:`~vsmlab.mechanism.Mechanism` the swept ``r`` and ``l`` are *factors* that
multiply every leg's link lengths, and ``e`` a factor that scales the base positions about their centroid
(1 = the mechanism as given).  For a paper design id they are the lengths themselves.
"""


from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import numpy as np

from .._shared import check_progress, report_progress, solution_text
from ..analysis import PRELOAD_SPACES, as_load, check_resolution, wssm
from .._cluster import dask_client, dask_setup  # dask_setup: the hook of the workers preloading this module
from ..errors import OptionError
from ..io import SweepRow, geometry_text, open_sweep_output, write_sweep_csv
from ..model import (DEFAULT_GEOMETRY, DEFAULT_RESOLUTION, DESIGN_IDS, Mechanism, design, design_info, parse_solution,
                     scaled_mechanism)

__all__ = ["LOCAL_CLUSTER_SECONDS", "SweepResult", "sweep", "pareto_front", "TIE", "task_batches"]

#: ``wssm`` values closer than this count as equal when picking the best row and the Pareto front.
TIE = 1e-9


def _dashed(sol) -> str:
    return solution_text(sol)


@dataclass(frozen=True)
class SweepResult:
    """The rows of a sweep and how they were obtained.

    Attributes
    ----------
    rows : tuple of SweepRow
        In sweep order: designs as given, then e, r, l, then solutions in the paper's order.
    resolution : int
    space : str
        Preload space.
    computed : int
        Rows computed in this run.
    skipped : int
        Rows read back from ``output`` (finished by an earlier run).
    seconds : float
        Wall time of this run.
    output : str or None
    scheduler : str
        Where the rows were computed (``"serial"``, ``"LocalCluster(2 workers)"`` or an address).
    scheduler_reason : str
        Why ``scheduler="auto"`` chose what it did (empty otherwise).
    """

    rows: tuple
    resolution: int
    space: str
    computed: int
    skipped: int
    seconds: float
    output: str | None = None
    scheduler: str = "serial"
    scheduler_reason: str = ""

    def designs(self) -> list:
        """Design names in sweep order.

        Returns
        -------
        list of str
        """
        return list(dict.fromkeys(r.design for r in self.rows))

    def as_array(self) -> np.ndarray:
        """The rows as a NumPy structured array, shape (n_rows,); ``wssm`` is NaN where empty.

        Returns
        -------
        ndarray, shape (n_rows,)
            Fields ``design`` (str), ``r``, ``l``, ``e`` (float), ``solution`` (str such as ``"1-2-1"``),
            ``wssm``, ``area``, ``seconds`` (float), ``points`` (int).
        """
        width = max([len(r.design) for r in self.rows] + [1])
        swidth = max([len(_dashed(r.solution)) for r in self.rows] + [1])
        dtype = [("design", f"U{width}"), ("r", "f8"), ("l", "f8"), ("e", "f8"), ("solution", f"U{swidth}"),
                 ("wssm", "f8"), ("points", "i8"), ("area", "f8"), ("seconds", "f8")]
        return np.array([(r.design, r.r, r.l, r.e, _dashed(r.solution),
                          np.nan if r.wssm is None else r.wssm, r.points, r.area, r.seconds)
                         for r in self.rows], dtype=dtype)

    def best(self) -> dict:
        """The row of largest ``wssm`` per design (over geometries and solutions); designs without any
        non-empty workspace are left out.

        ``wssm`` values within :data:`TIE` of the largest count as equal (a VIA-only design has the same
        ``wssm`` for every geometry, up to round-off); among them the row with the largest area wins.

        Returns
        -------
        dict of str to SweepRow
        """
        top = {}
        for row in self.rows:
            if row.wssm is not None:
                top[row.design] = max(top.get(row.design, -math.inf), row.wssm)
        out = {}
        for row in self.rows:
            if row.wssm is None or row.wssm < top[row.design] - TIE:
                continue
            if row.design not in out or row.area > out[row.design].area:
                out[row.design] = row
        return out

    def pareto(self, design_name: str | None = None) -> tuple:
        """Rows on the Pareto front of ``wssm`` against ``area`` (both maximised), by increasing area.

        Parameters
        ----------
        design_name : str, optional
            Only this design's rows (default all rows together).

        Returns
        -------
        tuple of SweepRow
            See :func:`pareto_front`.
        """
        rows = [r for r in self.rows if r.wssm is not None and (design_name is None or r.design == design_name)]
        return pareto_front(rows)

    def to_csv(self, path) -> None:
        """Write all rows (in sweep order) atomically.

        Parameters
        ----------
        path : str or path-like
            The CSV file (:func:`~vsmlab.io.write_sweep_csv`).
        """
        write_sweep_csv(self.rows, path, self.resolution, self.space)


def pareto_front(rows) -> tuple:
    """The non-dominated rows when both ``area`` and ``wssm`` are maximised, by increasing area.

    ``wssm`` values closer than :data:`TIE` count as equal.

    Parameters
    ----------
    rows : sequence of SweepRow
        Rows with a ``wssm`` (not None).

    Returns
    -------
    tuple of SweepRow
    """
    rows = sorted(rows, key=lambda r: (-r.area, -r.wssm))
    front, best = [], -math.inf
    for r in rows:  # by decreasing area: keep a row if its wssm beats every larger-area row by > TIE
        if r.wssm > best + TIE:
            front.append(r)
            best = r.wssm
    return tuple(reversed(front))


# --------------------------------------------------------------------------------------------------
# building the mechanisms of a sweep
# --------------------------------------------------------------------------------------------------
def _as_values(name: str, values, default) -> tuple:
    if values is None:
        values = default
    arr = np.atleast_1d(np.asarray(values, dtype=object))
    out = []
    for v in arr.ravel():
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise OptionError(f"{name} values must be numbers, got {v!r}")
        if not (math.isfinite(v) and v > 0):
            raise OptionError(f"{name} value {v!r} must be a positive finite number")
        out.append(float(v))
    if not out:
        raise OptionError(f"{name} needs at least one value")
    return tuple(dict.fromkeys(out))  # drop repeats, keep order


def _makers(design_or_mechanism_factory) -> list:
    """``[(kind, object)]`` with kind ``"design"`` (an id), ``"mechanism"`` or ``"factory"``."""
    obj = design_or_mechanism_factory
    if isinstance(obj, str):
        if obj.strip() == "all":
            return [("design", d) for d in DESIGN_IDS]
        return [("design", design_info(obj).id)]
    if isinstance(obj, Mechanism):
        return [("mechanism", obj)]
    if callable(obj):
        return [("factory", obj)]
    try:
        items = list(obj)
    except TypeError:
        raise OptionError(
            f"sweep needs a design id, a Mechanism, a factory f(r=, l=, e=) -> Mechanism or a list of these; "
            f"got {type(obj).__name__}") from None
    if not items:
        raise OptionError("sweep needs at least one design or mechanism")
    return [m for item in items for m in _makers(item)]


def _build(kind, obj, r, l, e, platform=0.0) -> Mechanism:
    if kind == "design":
        return design(obj, r=r, l=l, e=e, platform=platform)
    if kind == "mechanism":
        return scaled_mechanism(obj, r, l, e)
    mech = obj(r=r, l=l, e=e)
    if not isinstance(mech, Mechanism):
        raise OptionError(f"the mechanism factory returned {type(mech).__name__}, not a Mechanism")
    return mech


def _solutions_for(mech: Mechanism, solutions) -> list:
    if isinstance(solutions, str) and solutions.strip() == "all":
        return mech.solutions()
    if isinstance(solutions, str):
        solutions = [s for s in solutions.split(";") if s.strip()]
    out = [parse_solution(s, mech.n_legs) for s in solutions]
    if not out:
        raise OptionError("solutions needs 'all' or at least one solution")
    return list(dict.fromkeys(out))


# --------------------------------------------------------------------------------------------------
# computing
# --------------------------------------------------------------------------------------------------
#: Seconds that starting (and closing) a local Dask cluster costs before it computes anything: a one-row sweep at
#: N = 41 took 12.1 s on a new LocalCluster and 3.6 s serially (2-core machine, busy); ``scheduler="auto"``
#: starts one only for rows that would take longer than this in this process.
LOCAL_CLUSTER_SECONDS = 8.0


def auto_rows(todo, record, compute, workers: int) -> tuple:
    """``scheduler="auto"``: compute rows in this process while the rest, at the mean time of the rows so far,
    would take less than a local cluster of ``workers`` workers saves: it runs them in ``1 / workers`` of the
    time after :data:`LOCAL_CLUSTER_SECONDS` to start, so it pays off above ``LOCAL_CLUSTER_SECONDS * workers /
    (workers - 1)``.  The first row, which pays the process's warm-up, counts only until there is a second.

    Returns
    -------
    todo : list
        The rows left for a local cluster (empty: all computed here).
    scheduler : str or None
        ``"serial"`` when every row was computed here, else None (a new local cluster).
    reason : str
        Why, for ``SweepResult.scheduler_reason``.
    """
    pays_off = LOCAL_CLUSTER_SECONDS * workers / max(1, workers - 1)
    times = []
    while todo:
        t0 = time.perf_counter()
        record(todo[0], compute(todo[0]))
        times.append(time.perf_counter() - t0)
        todo = todo[1:]
        per_row = float(np.mean(times[1:] if len(times) > 1 else times))
        if todo and workers > 1 and len(times) >= 2 and len(todo) * per_row >= pays_off:
            return todo, None, (f"{len(times)} rows in this process took about {per_row:.2g} s each: the {len(todo)} "
                                f"left (about {len(todo) * per_row:.2g} s here) go to a local Dask cluster")
    return todo, "serial", (f"the {len(times)} rows took {sum(times):.2g} s in this process; a local Dask cluster "
                            f"(some {LOCAL_CLUSTER_SECONDS:g} s to start) would not have paid off, so none was "
                            "started (give --workers N or --scheduler ADDRESS for Dask)")


def _compute(mech: Mechanism, solution: tuple, resolution: int, space: str, load=None, geometric=False,
             orientation=0.0) -> tuple:
    """One row's numbers: ``(wssm or None, points, area, seconds, infeasible, unstable, unbounded, averaged,
    gap)``."""
    t0 = time.perf_counter()
    res = wssm(mech, solution, resolution=resolution, space=space, load=load, geometric=geometric,
               orientation=orientation if mech.platform is not None else 0.0)
    return (res.wssm, int(res.points), float(res.area), time.perf_counter() - t0, int(res.infeasible),
            int(res.unstable), int(res.unbounded), int(res.averaged), float(res.gap))


def _compute_many(mech: Mechanism, solutions: list, resolution: int, space: str, load=None,
                  geometric=False, orientation=0.0) -> list:
    """One Dask task: the rows of several solutions of one mechanism (runs on a worker)."""
    return [_compute(mech, sol, resolution, space, load, geometric, orientation) for sol in solutions]


def task_batches(todo: list, n_slots: int) -> list:
    """Group the rows to compute into Dask tasks: consecutive rows of one mechanism (geometry).

    At most ``ceil(rows / (16 n_slots))`` rows a task, so that a big sweep has few tasks (each costs Dask a
    scheduling overhead that is small against a row, not negligible) and a small one still spreads over every
    worker.

    Parameters
    ----------
    todo : list of tuple
        The rows to compute, in order: ``(key, mechanism, solution, ...)``.
    n_slots : int
        Worker threads of the cluster.

    Returns
    -------
    list of list of tuple
        The rows of ``todo``, each once and in order, in groups of one mechanism each.
    """
    size = max(1, math.ceil(len(todo) / (16 * max(1, n_slots))))
    groups = []
    for task in todo:
        if groups and groups[-1][-1][1] is task[1] and len(groups[-1]) < size:
            groups[-1].append(task)
        else:
            groups.append([task])
    return groups


def _client_for(scheduler, n_workers):
    """``(client, cluster or None, label, owned)`` for a scheduler option (:func:`vsmlab._cluster.dask_client`)."""
    return dask_client(scheduler, n_workers, preload="vsmlab.sweeps._runner",
                       missing='sweeps on Dask need Dask: pip install "vsmlab[sweep]" (or use scheduler=\'serial\')')


def sweep(design_or_mechanism_factory, *, r=None, l=None, e=None, solutions="all",
          resolution: int = DEFAULT_RESOLUTION, space: str = "consistent", load=None, geometric: bool = False,
          output=None, scheduler=None,
          n_workers: int | None = None, progress=None, callback=None, platform: float = 0.0,
          orientation: float = 0.0) -> SweepResult:
    """``wssm`` and workspace area for every geometry and kinematic solution of one or more designs.

    Parameters
    ----------
    design_or_mechanism_factory : str, Mechanism, callable or sequence of these
        A paper design id (or ``"all"``); a :class:`~vsmlab.mechanism.Mechanism`, whose legs are scaled
        (``r`` and ``l`` multiply every leg's link lengths, ``e`` scales the bases about their centroid); or
        a factory ``f(r=, l=, e=) -> Mechanism`` (called here; the mechanisms are sent to the workers).
    r, l, e : float or array-like of float, shape (n_r,), (n_l,), (n_e,), optional
        Values swept (every combination).  Defaults: the paper's geometry A (``DEFAULT_GEOMETRY``) for design ids
        and factories, 1 (the mechanism as given) for a Mechanism.
    solutions : "all" or sequence of solutions, optional
        ``"all"`` (every ``2^n`` solution), or solutions such as ``[(1, 1, 1), (2, 1, 1)]`` or
        ``"1,1,1;2,1,1"``; each must fit every design's number of legs.
    resolution : int, optional
        Workspace grid points per axis.
    space : {"consistent", "paper"}, optional
        Preload space.
    load : array-like, shape (2,), optional
        End-effector load of every row (default none): poses that cannot hold it are left out of ``wssm``.
        The CSV's ``space`` column then reads e.g. ``consistent;load=0,-5`` (and ``;geometric``), so that a
        resumed file never mixes settings.
    geometric : bool, optional
        Include the geometric stiffness term.
    platform : float, optional
        Radius of a platform on every paper design swept by id (SPEC section 12; default 0, the point
        end-effector).  Mechanisms and factories bring their own.
    orientation : float, optional
        The orientation ``phi`` (radians) of every platform's constant-orientation workspace (default 0).
        With a platform or an orientation the CSV's ``space`` column adds ``;platform=A;phi=DEG``.
    output : str or path-like, optional
        CSV file the rows are appended to as they finish (one flushed line each).  If it exists, its rows
        (same resolution and space) are kept and not computed again.
    scheduler : None, "auto", "serial", str or distributed.Client, optional
        None: a new ``LocalCluster`` with ``n_workers`` single-threaded worker processes (closed at the
        end); ``"serial"``: in this process, no Dask; ``"auto"``: rows in this process while the rest would take
        less than :data:`LOCAL_CLUSTER_SECONDS` (what starting a local cluster costs) at the pace of the rows so
        far, the rest on a new ``LocalCluster`` (``SweepResult.scheduler_reason`` says which and why);
        ``"tcp://host:port"``: an existing Dask scheduler; or a connected ``Client``.
    n_workers : int, optional
        Workers of the new LocalCluster (default: the number of cores).
    progress : callable or bool, optional
        ``progress(done, total, "sweep rows")``, called once with the rows resumed from ``output`` and after
        every row computed. True shows a line on stderr
        (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.
    callback : callable, optional
        Called as ``callback(row)`` with each newly computed :class:`SweepRow` after it is written.  An
        exception raised by it stops the sweep (the rows written so far stay in ``output``).

    Returns
    -------
    SweepResult
        Every requested row in sweep order, including those read back from ``output``.

    Notes
    -----
    A new LocalCluster starts its workers with ``multiprocessing``'s *spawn*, which imports the calling
    script's ``__main__`` in every worker: call :func:`sweep` from a script under
    ``if __name__ == "__main__":`` (not from a script piped to ``python -``).

    Raises
    ------
    OptionError
        For bad values, solutions that do not fit a design, an output written with other settings, or an
        unreachable scheduler.
    UnknownDesignError
        For an unknown design id.
    """
    t_start = time.perf_counter()
    progress = check_progress(progress)
    resolution = check_resolution(resolution)
    if space not in PRELOAD_SPACES:
        raise OptionError(f"preload space {space!r} is not one of {', '.join(PRELOAD_SPACES)}")
    geometric = bool(geometric)
    makers = _makers(design_or_mechanism_factory)
    if platform and any(kind != "design" for kind, _ in makers):
        raise OptionError("platform applies to paper designs swept by id; a Mechanism or factory has its own")
    orientation = float(orientation)
    if not math.isfinite(orientation):
        raise OptionError(f"orientation {orientation!r} must be a finite number (radians)")
    tasks, keys = [], set()
    for kind, obj in makers:
        dr, dl, de = (1.0, 1.0, 1.0) if kind == "mechanism" else DEFAULT_GEOMETRY
        rv, lv, ev = _as_values("r", r, dr), _as_values("l", l, dl), _as_values("e", e, de)
        for ee in ev:
            for rr in rv:
                for ll in lv:
                    mech = _build(kind, obj, rr, ll, ee, platform)
                    for sol in _solutions_for(mech, solutions):
                        row_key = (mech.name, geometry_text(rr), geometry_text(ll), geometry_text(ee), _dashed(sol))
                        if row_key in keys:
                            raise OptionError(
                                f"two sweep rows have the same key {row_key}: give the mechanisms different "
                                "names")
                        keys.add(row_key)
                        tasks.append((row_key, mech, sol, (rr, ll, ee)))
    dof = max([t[1].dof for t in tasks] + [2])
    if orientation and dof == 2:
        raise OptionError("an orientation applies to a platform; give platform=A (--platform A)")
    f = as_load(load, dof)
    # the CSV's settings column: the preload space, and the load, the geometric term and the platform when given,
    # so that a resumed file never mixes rows of other settings (zero-load 2-DOF files are as before)
    settings = (space + (f";load={','.join(f'{v:g}' for v in f)}" if np.any(f != 0) else "")
                + (";geometric" if geometric else "") + (f";platform={platform:g}" if platform else "")
                + (f";phi={math.degrees(orientation):g}" if dof == 3 else ""))
    done, fh = ({}, None)
    output = None if output is None else os.fspath(output)
    if output is not None:
        done, fh = open_sweep_output(output, resolution, settings)
    rows = {t[0]: done[t[0]] for t in tasks if t[0] in done}
    todo = [t for t in tasks if t[0] not in done]
    label = "serial"
    reason = ""
    report_progress(progress, len(rows), len(tasks), "sweep rows")
    try:

        def record(task, values):
            row_key, mech, sol, (rr, ll, ee) = task
            if row_key in rows:  # never write a row twice
                return
            row = SweepRow(mech.name, rr, ll, ee, sol, *values)
            rows[row_key] = row
            if fh is not None:
                fh.write(row.csv_line(resolution, settings))
                fh.flush()
            report_progress(progress, len(rows), len(tasks), "sweep rows")
            if callback is not None:
                callback(row)

        if scheduler == "auto":
            todo, scheduler, reason = auto_rows(todo, record, lambda task: _compute(
                task[1], task[2], resolution, space, f, geometric, orientation), n_workers or os.cpu_count() or 1)
        if todo and scheduler == "serial":
            for task in todo:
                record(task, _compute(task[1], task[2], resolution, space, f, geometric, orientation))
        elif todo:
            client, cluster, label, owned = _client_for(scheduler, n_workers)
            futures, group_of = [], {}
            try:
                slots = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
                for group in task_batches(todo, slots):
                    fut = client.submit(_compute_many, group[0][1], [t[2] for t in group], resolution, space, f,
                                        geometric, orientation,
                                        pure=False)
                    futures.append(fut)
                    group_of[fut.key] = group
                from distributed import as_completed
                for fut in as_completed(futures):
                    for task, values in zip(group_of[fut.key], fut.result()):
                        record(task, values)
            finally:
                pending = [f for f in futures if not f.done()]
                if pending and not owned:
                    client.cancel(pending)
                del futures, pending
                if owned:
                    client.close()
                    if cluster is not None:
                        cluster.close()
    finally:
        if fh is not None:
            fh.close()
    ordered = tuple(rows[t[0]] for t in tasks)
    skipped = sum(t[0] in done for t in tasks)
    return SweepResult(ordered, resolution, space, computed=len(ordered) - skipped, skipped=skipped,
                       seconds=time.perf_counter() - t_start, output=output, scheduler=label,
                       scheduler_reason=reason)

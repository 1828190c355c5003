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

import csv
import io
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..model._designs import DESIGN_IDS, design, design_info
from ..errors import FileFormatError, OptionError
from ..model._mechanism import Leg, Mechanism, parse_solution
from ..analysis._preload import PRELOAD_SPACES
from ..analysis._workspace import DEFAULT_RESOLUTION, check_resolution

__all__ = ["SweepRow", "SweepResult", "sweep", "scaled_mechanism", "read_sweep_csv", "plot_sweep",
           "save_figure", "pareto_front", "CSV_COLUMNS"]

#: ``wssm`` values closer than this count as equal when picking the best row and the Pareto front.
TIE = 1e-9

#: Columns of a sweep CSV file, in order.
CSV_COLUMNS = ("design", "r", "l", "e", "solution", "wssm", "points", "area", "seconds", "resolution", "space")


def _fmt(v: float) -> str:
    """Geometry values as written to the CSV and compared when resuming (10 significant digits)."""
    return f"{float(v):.10g}"


def _sol_text(sol) -> str:
    return "-".join(str(int(s)) for s in sol)


@dataclass(frozen=True)
class SweepRow:
    """One row of a sweep: a design, a geometry and a kinematic solution.

    Attributes
    ----------
    design : str
        Design id or mechanism name.
    r, l, e : float
        Geometry (lengths for a paper design; scale factors for a user-defined mechanism).
    solution : tuple of int
    wssm : float or None
        None when the workspace of the solution is empty.
    points : int
        Workspace grid points.
    area : float
        Workspace area.
    seconds : float
        Compute time of the row on its worker.
    """

    design: str
    r: float
    l: float
    e: float
    solution: tuple
    wssm: float | None
    points: int
    area: float
    seconds: float = field(default=0.0, compare=False)

    @property
    def key(self) -> tuple:
        """``(design, r, l, e, solution)`` as compared when resuming (geometry to 10 significant digits)."""
        return (self.design, _fmt(self.r), _fmt(self.l), _fmt(self.e), _sol_text(self.solution))

    def csv_line(self, resolution: int, space: str) -> str:
        """The row as one CSV line (with its newline); floats are written exactly (``repr``)."""
        w = "" if self.wssm is None else repr(float(self.wssm))
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(
            [self.design, _fmt(self.r), _fmt(self.l), _fmt(self.e), _sol_text(self.solution), w, int(self.points),
             repr(float(self.area)), f"{self.seconds:.4f}", int(resolution), space])
        return buf.getvalue()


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
    """

    rows: tuple
    resolution: int
    space: str
    computed: int
    skipped: int
    seconds: float
    output: str | None = None
    scheduler: str = "serial"

    def designs(self) -> list:
        """Design names in sweep order."""
        return list(dict.fromkeys(r.design for r in self.rows))

    def as_array(self) -> np.ndarray:
        """The rows as a NumPy structured array, shape (n_rows,); ``wssm`` is NaN where empty.

        Fields: ``design`` (str), ``r``, ``l``, ``e`` (float), ``solution`` (str such as ``"1-2-1"``),
        ``wssm``, ``area``, ``seconds`` (float), ``points`` (int).
        """
        width = max([len(r.design) for r in self.rows] + [1])
        swidth = max([len(_sol_text(r.solution)) for r in self.rows] + [1])
        dtype = [("design", f"U{width}"), ("r", "f8"), ("l", "f8"), ("e", "f8"), ("solution", f"U{swidth}"),
                 ("wssm", "f8"), ("points", "i8"), ("area", "f8"), ("seconds", "f8")]
        return np.array([(r.design, r.r, r.l, r.e, _sol_text(r.solution),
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
        """
        rows = [r for r in self.rows if r.wssm is not None and (design_name is None or r.design == design_name)]
        return pareto_front(rows)

    def to_csv(self, path) -> None:
        """Write all rows (in sweep order) to ``path`` atomically."""
        from ..io._atomic import atomic_write
        with atomic_write(path) as fh:
            fh.write(",".join(CSV_COLUMNS) + "\n")
            for row in self.rows:
                fh.write(row.csv_line(self.resolution, self.space))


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
def scaled_mechanism(mech: Mechanism, r: float = 1.0, l: float = 1.0, e: float = 1.0) -> Mechanism:
    """``mech`` with every leg's ``r`` and ``l`` multiplied by the factors ``r`` and ``l`` and the bases
    moved away from their centroid by the factor ``e``.

    Parameters
    ----------
    mech : Mechanism
    r, l, e : float
        Positive scale factors.

    Returns
    -------
    Mechanism
    """
    for name, v in (("r", r), ("l", l), ("e", e)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not (math.isfinite(v) and v > 0):
            raise OptionError(f"scale factor {name}={v!r} must be a positive finite number")
    c = mech.centroid
    legs = tuple(Leg(tuple(c + e * (np.asarray(leg.base) - c)), leg.r * r, leg.l * l, leg.base_joint,
                     leg.elbow_joint) for leg in mech.legs)
    return Mechanism(legs, mech.name)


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


def _build(kind, obj, r, l, e) -> Mechanism:
    if kind == "design":
        return design(obj, r=r, l=l, e=e)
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
# the CSV file
# --------------------------------------------------------------------------------------------------
def read_sweep_csv(path) -> tuple:
    """Read a sweep CSV file.

    A last line without its newline (a run killed while writing it) is ignored.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    rows : list of SweepRow
    settings : set of tuple
        The distinct ``(resolution, space)`` of the rows.

    Raises
    ------
    FileFormatError
        If the header is not that of a sweep file or a complete line is malformed.
    """
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except OSError as exc:
        raise FileFormatError(f"cannot read sweep file {path!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise FileFormatError(f"{path}: not a sweep CSV file (not UTF-8 text)") from None
    lines = text.split("\n")
    if lines and lines[-1] != "":
        lines = lines[:-1]  # an unfinished last line
    lines = [ln for ln in lines if ln.strip()]
    if not lines:
        return [], set()
    header = tuple(c.strip() for c in next(csv.reader([lines[0]])))
    if header != CSV_COLUMNS:
        raise FileFormatError(
            f"{path}: not a vsmlab sweep file: the header is {lines[0]!r}, expected {','.join(CSV_COLUMNS)!r}; "
            "give another --output")
    rows, settings = [], set()
    for i, cells in enumerate(csv.reader(io.StringIO("\n".join(lines[1:]))), start=2):
        if len(cells) != len(CSV_COLUMNS):
            raise FileFormatError(f"{path}: line {i}: expected {len(CSV_COLUMNS)} columns, got {len(cells)}")
        try:
            d, r, l, e, sol, w, pts, area, sec, res, space = cells
            rows.append(SweepRow(d, float(r), float(l), float(e), tuple(int(s) for s in sol.split("-")),
                                 None if w == "" else float(w), int(pts), float(area), float(sec)))
            settings.add((int(res), space))
        except ValueError as exc:
            raise FileFormatError(f"{path}: line {i}: malformed sweep row ({exc})") from None
    return rows, settings


def _open_output(output, resolution, space):
    """Existing rows by key, and the output file opened for appending (header written if new)."""
    done = {}
    if os.path.exists(output):
        rows, settings = read_sweep_csv(output)
        other = settings - {(resolution, space)}
        if other:
            res, sp = sorted(other)[0]
            raise OptionError(
                f"{output} holds rows computed at resolution {res} with preload space {sp}; this sweep uses "
                f"resolution {resolution} with {space}: give another output file or the same settings")
        done = {row.key: row for row in rows}
        with open(output, "rb+") as fh:  # drop an unfinished last line left by a killed run
            data = fh.read()
            if data and not data.endswith(b"\n"):
                fh.truncate(data.rfind(b"\n") + 1)
    else:
        folder = os.path.dirname(os.path.abspath(output))
        if not os.path.isdir(folder):
            raise OptionError(f"cannot write {output!r}: folder {folder!r} does not exist")
    try:
        fh = open(output, "a", encoding="utf-8", newline="")
    except OSError as exc:
        raise OptionError(f"cannot write {output!r}: {exc.strerror}") from None
    if fh.tell() == 0:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        fh.flush()
    return done, fh


# --------------------------------------------------------------------------------------------------
# computing
# --------------------------------------------------------------------------------------------------
def _compute(mech: Mechanism, solution: tuple, resolution: int, space: str) -> tuple:
    """One row's numbers: ``(wssm or None, points, area, seconds)``."""
    from ..analysis._metrics import wssm
    t0 = time.perf_counter()
    res = wssm(mech, solution, resolution=resolution, space=space)
    return res.wssm, int(res.points), float(res.area), time.perf_counter() - t0


def _compute_many(mech: Mechanism, solutions: list, resolution: int, space: str) -> list:
    """One Dask task: the rows of several solutions of one mechanism (runs on a worker)."""
    return [_compute(mech, sol, resolution, space) for sol in solutions]


def _batches(todo: list, n_slots: int) -> list:
    """Group the rows to compute into tasks: consecutive rows of one mechanism (geometry), at most
    ``ceil(rows / (16 n_slots))`` per task, so that a big sweep has few tasks (Dask costs about a
    millisecond a task, a row at N = 101 about ten) and a small one still spreads over every worker."""
    size = max(1, math.ceil(len(todo) / (16 * max(1, n_slots))))
    groups = []
    for task in todo:
        if groups and groups[-1][-1][1] is task[1] and len(groups[-1]) < size:
            groups[-1].append(task)
        else:
            groups.append([task])
    return groups


def dask_setup(worker) -> None:
    """Dask preload hook of the workers of our own LocalCluster: ignore SIGINT.

    Ctrl-C in a terminal reaches the whole process group; the client then stops the sweep and closes the
    cluster, instead of every worker printing a KeyboardInterrupt traceback.
    """
    import signal
    import threading
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _client_for(scheduler, n_workers):
    """``(client, cluster or None, label, owned)`` for a scheduler option."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the sweep extra is missing
        raise OptionError("sweeps on Dask need dask.distributed: pip install 'vsmlab[sweep]' "
                          "(or use scheduler='serial')") from None
    if isinstance(scheduler, Client):
        return scheduler, None, f"client {scheduler.scheduler.address}", False
    if isinstance(scheduler, str):
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise OptionError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from None
        return client, None, scheduler, True
    import logging
    n = int(n_workers) if n_workers else (os.cpu_count() or 1)
    if n < 1:
        raise OptionError(f"n_workers={n_workers!r} must be a positive integer")
    import dask
    # Dask starts workers with MALLOC_TRIM_THRESHOLD_=65536, which returns memory to the OS after every
    # large temporary; for these NumPy-heavy rows that made a worker about 40 % slower than the same code
    # in-process (4R^RR, N = 201).  Our own workers keep glibc's default.
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR, preload=["vsmlab.sweeps._sweep"])
    return Client(cluster), cluster, f"LocalCluster({n} workers)", True


def sweep(design_or_mechanism_factory, *, r=None, l=None, e=None, solutions="all",
          resolution: int = DEFAULT_RESOLUTION, space: str = "consistent", output=None, scheduler=None,
          n_workers: int | None = None, progress: bool = False, callback=None) -> SweepResult:
    """``wssm`` and workspace area for every geometry and kinematic solution of one or more designs.

    Parameters
    ----------
    design_or_mechanism_factory : str, Mechanism, callable or sequence of these
        A paper design id (or ``"all"``); a :class:`~vsmlab.mechanism.Mechanism`, whose legs are scaled
        (``r`` and ``l`` multiply every leg's link lengths, ``e`` scales the bases about their centroid); or
        a factory ``f(r=, l=, e=) -> Mechanism`` (called here; the mechanisms are sent to the workers).
    r, l, e : float or array-like of float, shape (n_r,), (n_l,), (n_e,), optional
        Values swept (every combination).  Defaults: the paper's geometry A (0.5, 0.25, 0.5) for design ids
        and factories, 1 (the mechanism as given) for a Mechanism.
    solutions : "all" or sequence of solutions, optional
        ``"all"`` (every ``2^n`` solution), or solutions such as ``[(1, 1, 1), (2, 1, 1)]`` or
        ``"1,1,1;2,1,1"``; each must fit every design's number of legs.
    resolution : int, optional
        Workspace grid points per axis.
    space : {"consistent", "paper"}, optional
        Preload space.
    output : str or path-like, optional
        CSV file the rows are appended to as they finish (one flushed line each).  If it exists, its rows
        (same resolution and space) are kept and not computed again.
    scheduler : None, "serial", str or distributed.Client, optional
        None: a new ``LocalCluster`` with ``n_workers`` single-threaded worker processes (closed at the
        end); ``"serial"``: in this process, no Dask; ``"tcp://host:port"``: an existing Dask scheduler; or
        a connected ``Client``.
    n_workers : int, optional
        Workers of the new LocalCluster (default: the number of cores).
    progress : bool, optional
        tqdm progress bar on stderr (only on a terminal).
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
    resolution = check_resolution(resolution)
    if space not in PRELOAD_SPACES:
        raise OptionError(f"preload space {space!r} is not one of {', '.join(PRELOAD_SPACES)}")
    makers = _makers(design_or_mechanism_factory)
    tasks, keys = [], set()
    for kind, obj in makers:
        dr, dl, de = (1.0, 1.0, 1.0) if kind == "mechanism" else (0.5, 0.25, 0.5)
        rv, lv, ev = _as_values("r", r, dr), _as_values("l", l, dl), _as_values("e", e, de)
        for ee in ev:
            for rr in rv:
                for ll in lv:
                    mech = _build(kind, obj, rr, ll, ee)
                    for sol in _solutions_for(mech, solutions):
                        row_key = (mech.name, _fmt(rr), _fmt(ll), _fmt(ee), _sol_text(sol))
                        if row_key in keys:
                            raise OptionError(
                                f"two sweep rows have the same key {row_key}: give the mechanisms different "
                                "names")
                        keys.add(row_key)
                        tasks.append((row_key, mech, sol, (rr, ll, ee)))
    done, fh = ({}, None)
    output = None if output is None else os.fspath(output)
    if output is not None:
        done, fh = _open_output(output, resolution, space)
    rows = {t[0]: done[t[0]] for t in tasks if t[0] in done}
    todo = [t for t in tasks if t[0] not in done]
    label = "serial"
    from tqdm import tqdm
    bar = tqdm(total=len(tasks), initial=len(rows), desc="sweep", unit="row", disable=None if progress else True,
               leave=False, file=sys.stderr)
    try:

        def record(task, values):
            row_key, mech, sol, (rr, ll, ee) = task
            if row_key in rows:  # never write a row twice
                return
            w, pts, area, sec = values
            row = SweepRow(mech.name, rr, ll, ee, sol, w, pts, area, sec)
            rows[row_key] = row
            if fh is not None:
                fh.write(row.csv_line(resolution, space))
                fh.flush()
            bar.update(1)
            if callback is not None:
                callback(row)

        if todo and scheduler == "serial":
            for task in todo:
                record(task, _compute(task[1], task[2], resolution, space))
        elif todo:
            from distributed import as_completed
            client, cluster, label, owned = _client_for(scheduler, n_workers)
            futures, group_of = [], {}
            try:
                slots = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
                for group in _batches(todo, slots):
                    fut = client.submit(_compute_many, group[0][1], [t[2] for t in group], resolution, space,
                                        pure=False)
                    futures.append(fut)
                    group_of[fut.key] = group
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
        bar.close()
        if fh is not None:
            fh.close()
    ordered = tuple(rows[t[0]] for t in tasks)
    skipped = sum(t[0] in done for t in tasks)
    return SweepResult(ordered, resolution, space, computed=len(ordered) - skipped, skipped=skipped,
                       seconds=time.perf_counter() - t_start, output=output, scheduler=label)


# --------------------------------------------------------------------------------------------------
# plot
# --------------------------------------------------------------------------------------------------
def plot_sweep(result: SweepResult, *, title: str | None = None):
    """A figure of a sweep: ``wssm`` over ``(r, l)`` per design and the Pareto front of ``wssm`` against area.

    Each design panel shows, for every ``(r, l)``, the *best* kinematic solution's ``wssm`` (the largest
    over solutions and, if several ``e`` were swept, over ``e``); the cell of :meth:`SweepResult.best` is
    starred (ties go to the larger area) and blank cells have empty workspaces.  All design panels share
    one colour scale.  The last panel shows every row as a point (area, ``wssm``) and, per design, the
    Pareto front (no other row of the design has both a larger area and a larger ``wssm``).

    Parameters
    ----------
    result : SweepResult
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    designs = result.designs()
    n = len(designs) + 1
    ncols = min(n, 4)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.6 * nrows), layout="constrained")
    axes = [fig.add_subplot(nrows, ncols, k + 1) for k in range(n)]
    vals = [r.wssm for r in result.rows if r.wssm is not None]
    vmin, vmax = (min(vals), max(vals)) if vals else (0.0, 1.0)
    if vmax <= vmin:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    mesh = None
    best = result.best()
    for ax, d in zip(axes, designs):
        rows = [r for r in result.rows if r.design == d]
        rs = sorted({r.r for r in rows})
        ls = sorted({r.l for r in rows})
        grid = np.full((len(ls), len(rs)), np.nan)
        for row in rows:
            if row.wssm is None:
                continue
            i, j = ls.index(row.l), rs.index(row.r)
            if not (grid[i, j] >= row.wssm):
                grid[i, j] = row.wssm
        mesh = ax.pcolormesh(np.arange(len(rs) + 1) - 0.5, np.arange(len(ls) + 1) - 0.5, grid, vmin=vmin,
                             vmax=vmax, cmap="viridis", shading="flat")
        ax.set_xticks(range(len(rs)), [f"{v:.3g}" for v in rs])
        ax.set_yticks(range(len(ls)), [f"{v:.3g}" for v in ls])
        ax.set_xlabel("r")
        ax.set_ylabel("l")
        ax.set_title(d, fontsize=10)
        if d in best:
            i, j = ls.index(best[d].l), rs.index(best[d].r)
            ax.plot([j + 0.32], [i + 0.3], marker="*", color="white", markeredgecolor="black", markersize=11)
            if grid.size <= 64:
                for (ii, jj), v in np.ndenumerate(grid):
                    if np.isfinite(v):
                        ax.text(jj, ii, f"{v:.2f}", ha="center", va="center", fontsize=7,
                                color="white" if v < vmin + 0.6 * (vmax - vmin) else "black")
    if mesh is not None:
        fig.colorbar(mesh, ax=axes[:-1], label="wssm of the best solution", shrink=0.9)
    ax = axes[-1]
    for k, d in enumerate(designs):
        rows = [r for r in result.rows if r.design == d and r.wssm is not None]
        if not rows:
            continue
        color = f"C{k % 10}"
        ax.scatter([r.area for r in rows], [r.wssm for r in rows], s=10, alpha=0.35, color=color, linewidths=0)
        front = result.pareto(d)
        ax.plot([r.area for r in front], [r.wssm for r in front], "-o", color=color, markersize=4,
                drawstyle="steps-pre", label=d)
    ax.set_xlabel("workspace area")
    ax.set_ylabel("wssm")
    ax.set_title("Pareto front: wssm against area", fontsize=10)
    if designs:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)  # keeps the points visible
    es = sorted({r.e for r in result.rows})
    fig.suptitle(title or (f"sweep, N = {result.resolution}, preload space {result.space}, "
                           f"e = {', '.join(f'{v:.3g}' for v in es)}"), fontsize=11)
    return fig


def save_figure(fig, path) -> None:
    """Write a Matplotlib figure atomically; the format comes from the extension (png, pdf, svg)."""
    from ..io._atomic import atomic_write
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in ("png", "pdf", "svg"):
        raise OptionError(f"plot file {path!r}: the extension must be .png, .pdf or .svg")
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=ext, dpi=150)

"""The worker pool of a whole table, or of the poses of one search: work items run in threads, or in forked
processes that inherit them.

Public functions
----------------
worker_pool    a context manager: every work item of a list computed by a pool, the results in order
share_poses    a batch of poses dealt to blocks in forked workers, each pose's results put back in place
fork_available whether this platform can fork worker processes (Linux; not Windows, not macOS by default)
forked_work    what forked workers would inherit now (empty outside a :func:`worker_pool` that forks)

Why two kinds of worker: forked processes where the platform can fork, since both of a table's paths are
many NumPy calls that hold the GIL for much of their time (two threads measured no faster than one on a loaded
Table 1, and on the unloaded one's exact path); threads elsewhere, and for one worker.  A forked worker inherits the items,
the function and everything built before the fork (a mechanism's joint tables, the compiled kernels) instead
of receiving them pickled, so a spring law that cannot be pickled is no obstacle: only the results cross back,
as plain values.
"""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager

__all__ = ["worker_pool", "share_poses", "fork_available", "forked_work"]

#: ``[function, items, pack]`` of the :func:`worker_pool` forking now, for the processes it forks (which
#: inherit it: nothing is pickled but what ``pack`` returns).
_FORKED_WORK: list = []


def fork_available() -> bool:
    """Whether worker processes can be forked here (the ``fork`` start method exists).

    Returns
    -------
    bool
    """
    import multiprocessing  # here: a table of threads (the exact path) needs no process machinery

    return "fork" in multiprocessing.get_all_start_methods()


def forked_work() -> tuple:
    """What a forked worker would inherit now: ``(function, items, pack)`` inside a :func:`worker_pool` that
    forks, ``()`` otherwise (so a finished pool leaves nothing behind for the next).

    Returns
    -------
    tuple
    """
    return tuple(sys.modules[__name__]._FORKED_WORK)


def _run_forked(indices):
    """``pack(function(items[i]))`` for every ``i`` of ``indices``, in a forked worker process.

    The results are pickled back; ``pack`` makes them plain values, which unpickle whichever copy of a
    module defined their classes.
    """
    function, items, pack = _FORKED_WORK
    return [pack(function(items[i])) for i in indices]


@contextmanager
def worker_pool(function, items, *, workers: int, processes: bool = False, together=(), before_fork=None,
                pack=None):
    """Compute ``function(item)`` for every work item, in ``workers`` threads or forked processes.

    The pool forks processes when ``processes`` is true, there are at least two workers and two items, and
    :func:`fork_available`; otherwise it runs threads (one thread: in order, as a loop would).

    Parameters
    ----------
    function : callable
        ``function(item)``, the result of one work item (called in a thread, or in a forked process).
    items : sequence
        The work items, ``n`` of them.
    workers : int
        Items computed at once (at least 1).
    processes : bool, optional
        Prefer forked processes (for work that holds the GIL).
    together : sequence of int, optional
        Indices of items that one forked worker computes first, as one task (work that shares a costly set-up
        built in the worker, e.g. the VIA tables); ignored with threads.
    before_fork : callable, optional
        Called once, before the fork, with no argument: what the workers should inherit rather than each
        build again.
    pack : callable, optional
        Applied in a forked worker to each result before it is pickled back (default: the result as it is);
        ignored with threads.

    Yields
    ------
    results : iterator of (list of int, list)
        Per task, in the order of the items (the ``together`` task first): the indices of its items and their
        results (``pack``-ed when forked).  The iterator submits the tasks at its first step.
    """
    here = sys.modules[__name__]  # the worker function is pickled by name: take it and its work from this
    # module as sys.modules has it (a test runner that imports the file a second time would otherwise split them)
    fork = workers > 1 and len(items) > 1 and processes and fork_available()
    if fork:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        if before_fork is not None:
            before_fork()
        here._FORKED_WORK[:] = [function, items, pack if pack is not None else _same]
        executor = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"))
        first = list(together)
        rest = sorted(set(range(len(items))) - set(first))
        tasks = ([first] if first else []) + [[i] for i in rest]
        run = here._run_forked
    else:
        executor = _Threads(workers)
        tasks = [[i] for i in range(len(items))]

        def run(indices):
            return [function(items[i]) for i in indices]

    def results():
        yield from zip(tasks, executor.map(run, tasks))

    try:
        with executor:
            yield results()
    finally:
        here._FORKED_WORK[:] = []


class _Threads:
    """What :func:`worker_pool` uses of ``concurrent.futures.ThreadPoolExecutor``, on :mod:`threading` alone.

    ``map(run, tasks)`` (once) starts up to ``workers`` threads that take the tasks in order and returns an
    iterator of their results in the order of the tasks; a task's exception is raised there, in its place.
    Leaving the ``with`` block (or the iterator ending early) lets no thread take another task and waits for
    the running ones.  ``concurrent.futures`` imports ``logging``, some 5 to 15 ms of a table's start-up that
    these few lines do not cost.
    """

    def __init__(self, workers: int):
        self._workers = max(1, int(workers))
        self._threads: list = []
        self._stop = threading.Event()

    def map(self, run, tasks):
        """The results of ``run(task)`` for every task, in order (an iterator; the threads start here)."""
        tasks = list(tasks)
        n = len(tasks)
        results, errors = [None] * n, [None] * n
        done = [threading.Event() for _ in range(n)]
        taken = iter(range(n))
        lock = threading.Lock()

        def work():
            while not self._stop.is_set():
                with lock:
                    i = next(taken, None)
                if i is None:
                    return
                try:
                    results[i] = run(tasks[i])
                except BaseException as exc:  # raised in the consumer's thread, as a future's result() does
                    errors[i] = exc
                finally:
                    done[i].set()

        self._threads = [threading.Thread(target=work, name=f"vsmlab-worker-{k}", daemon=True)
                         for k in range(min(self._workers, n))]
        for thread in self._threads:
            thread.start()

        def ordered():
            try:
                for i in range(n):
                    done[i].wait()
                    if errors[i] is not None:
                        raise errors[i]
                    yield results[i]
            finally:
                self._stop.set()

        return ordered()

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self._stop.set()
        for thread in self._threads:
            thread.join()
        return False


def _same(value):
    """``value`` itself (the default ``pack``)."""
    return value


#: The fewest valid poses a worker of :func:`share_poses` is given: below it forking and gathering the results
#: cost more than the searches they share.
SHARE_MIN_POSES = 64
#: Blocks of poses per worker of :func:`share_poses`: more than one, so that a worker whose block ends first
#: takes another.
SHARE_BLOCKS_PER_WORKER = 2
#: The least estimated time (the cost model's, on one core) of a batch that :func:`share_poses` forks for: a fork,
#: the kernels' loading and the results' way back cost some 0.05-0.1 s (4R^RR, k_d over 2,985 poses: 0.13 s in
#: one process, 0.19 s shared between two).
SHARE_MIN_SECONDS = 0.5


def share_poses(compute, valid, workers: int, *, estimate: float, before_fork=None, progress=None,
                what: str = "poses"):
    """Per-pose results of a batch of poses computed in blocks by ``workers`` forked processes.

    The poses are dealt to ``n = min(V // SHARE_MIN_POSES, SHARE_BLOCKS_PER_WORKER * workers)`` blocks in turn
    (pose ``i`` to block ``i mod n``; ``V`` the valid poses): neighbouring poses of a map cost alike, so every
    block gets its share of the slow ones.  For a computation in which every pose's result depends on that pose
    alone, the columns put back in place are those of one batch, bit for bit, whatever ``workers``.

    Parameters
    ----------
    compute : callable
        ``compute(rows) -> tuple of ndarray``, each of shape ``(len(rows), ...)``: the per-pose results of the
        poses ``rows`` (int array), run in a forked worker (its result pickled back: plain arrays only).
    valid : ndarray of bool, shape (N,)
        The poses that are searched (the others are dealt too, and cost nothing).
    workers : int
    estimate : float
        The batch's estimated seconds on one core (``estimate_seconds``): under :data:`SHARE_MIN_SECONDS` it is
        not shared.
    before_fork : callable, optional
        Called once before the fork (what every worker should inherit, e.g. the compiled kernels).
    progress : callable, optional
        ``progress(done, total, what)`` as blocks finish, ``total`` the valid poses.
    what : str, optional

    Returns
    -------
    list of ndarray or None
        Every column over all N poses; None where sharing does not apply (fewer than two workers' worth of valid
        poses, fewer than two workers, an estimate under :data:`SHARE_MIN_SECONDS`, or no fork on this
        platform): the caller computes the batch itself.
    """
    import numpy as np  # here: the table's pool itself needs no NumPy at import

    N = valid.shape[0]
    n_valid = int(np.count_nonzero(valid))
    if workers < 2 or n_valid < 2 * SHARE_MIN_POSES or estimate < SHARE_MIN_SECONDS or not fork_available():
        return None
    n_blocks = int(min(n_valid // SHARE_MIN_POSES, SHARE_BLOCKS_PER_WORKER * workers))
    items = [np.arange(k, N, n_blocks) for k in range(n_blocks)]
    counts = [int(np.count_nonzero(valid[rows])) for rows in items]
    parts = [None] * n_blocks
    done = 0
    with worker_pool(compute, items, workers=workers, processes=True, before_fork=before_fork) as results:
        if progress is not None:
            progress(0, n_valid, what)
        for indices, rows in results:
            for i, row in zip(indices, rows):
                parts[i] = row
                done += counts[i]
            if progress is not None:
                progress(done, n_valid, what)
    order = np.concatenate(items)
    columns = []
    for column in zip(*parts):
        joined = np.concatenate(column)
        out = np.empty_like(joined)
        out[order] = joined
        columns.append(out)
    return columns

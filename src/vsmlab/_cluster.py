"""The Dask client of a scheduler option, shared by :mod:`vsmlab.sweeps` and :mod:`vsmlab.synthesis`.

Both run their work on Dask in the same way: an existing client, the address of a scheduler, or a local
cluster of single-threaded worker processes started here.  This module sits beside :mod:`vsmlab.model`, above
:mod:`vsmlab.errors` only, so both siblings may import it; it imports Dask (the ``sweep`` extra) when called,
never at import.
"""

from __future__ import annotations

import os

from .errors import MissingDependencyError, OptionError

__all__ = ["dask_client", "dask_setup"]


def dask_client(scheduler, n_workers, *, preload: str, missing: str):
    """A Dask client for a scheduler option, and whether the caller owns (closes) it.

    Parameters
    ----------
    scheduler : distributed.Client, str or None
        An existing client (used as it is, not owned), a scheduler address such as ``"tcp://host:8786"``, or
        None for a local cluster started here.
    n_workers : int or None
        Worker processes of a local cluster (default: the number of cores).
    preload : str
        The module a local cluster's workers import when they start (their set-up, e.g. ignoring SIGINT).
    missing : str
        The message of the :class:`~vsmlab.errors.MissingDependencyError` when Dask is not installed.

    Returns
    -------
    client : distributed.Client
    cluster : distributed.LocalCluster or None
        The local cluster started here, if any.
    label : str
        What the client is, for messages: ``"LocalCluster(2 workers)"``, the address, ``"client ..."``.
    owned : bool
        Whether the caller closes ``client`` (and ``cluster``): not for a client it passed in.

    Raises
    ------
    MissingDependencyError
        Without Dask.
    OptionError
        If the scheduler cannot be reached, or ``n_workers`` is not a positive integer.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the sweep extra is missing
        raise MissingDependencyError(missing) from None
    if isinstance(scheduler, Client):
        return scheduler, None, f"client {scheduler.scheduler.address}", False
    if isinstance(scheduler, str):
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise OptionError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from None
        return client, None, scheduler, True
    import logging

    import dask
    n = int(n_workers) if n_workers else (os.cpu_count() or 1)
    if n < 1:
        raise OptionError(f"n_workers={n_workers!r} must be a positive integer")
    # Dask starts workers with MALLOC_TRIM_THRESHOLD_=65536, which returns memory to the OS after every large
    # temporary; that made these NumPy-heavy workers markedly slower than the same code in-process, so the
    # workers keep glibc's default
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR, preload=[preload])
    return Client(cluster), cluster, f"LocalCluster({n} workers)", True


def dask_setup(worker) -> None:
    """Dask preload hook of the workers of a local cluster of :func:`dask_client`: ignore SIGINT.

    Ctrl-C in a terminal reaches the whole process group; the client then stops the work and closes the
    cluster, instead of every worker printing a KeyboardInterrupt traceback.  Dask calls the ``dask_setup`` of
    the preload module, so each module named as ``preload`` binds this function under that name.

    Parameters
    ----------
    worker : distributed.Worker
        Not used.
    """
    import signal
    import threading
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

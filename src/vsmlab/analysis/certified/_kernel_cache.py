"""Numba's cache of the certified optimiser's kernels, kept in step with the sources of all of them.

Numba drops a cached kernel when the file that defines it changes (its index holds that file's modification time
and size), not when a function it calls from another module does.  The kernels of ``_form_kernels`` and
``_chord_kernels`` inline helpers of ``_kernels`` (``mx``, ``imul``, ``table_bounds``, ``cell_errors``, ...): after
an edit of ``_kernels.py`` alone, or a ``git pull`` that brings one into a clone whose ``__pycache__`` holds
compiled kernels, they would load the old machine code and compute with the old helpers, silently.  (Measured
at b9e9625: a copy of the tree whose ``mx`` returned ``max(a, b) + 1`` gave ``lambda_min``'s box bounds equal to
the unchanged tree's, bit for bit, until its ``_form_kernels`` cache files were removed.)

:func:`keep_current` runs when ``_kernels`` is imported, before any kernel is compiled or loaded (that happens
at a kernel's first call): it hashes the source of every kernel module (:data:`KERNEL_MODULES`) and, where the
digest differs from the one stamped in the cache directory by the last check (or there is no stamp), removes the
cache files of all of them, so that each kernel is compiled again from the current sources (some 20-25 s, once),
and stamps the new digest.  A process started before an edit that compiles a kernel after it can still write a
stale entry; a new check cannot tell it apart (the stamp is current).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import warnings
from pathlib import Path

__all__ = ["KERNEL_MODULES", "STAMP_NAME", "sources_digest", "drop_stale", "keep_current"]

#: The modules in this package whose functions Numba compiles and caches, and that call one another's.
KERNEL_MODULES = ("_kernels", "_form_kernels", "_chord_kernels")
#: The file in the cache directory that holds the digest of the sources its kernels were compiled from.
STAMP_NAME = "vsmlab-kernels.sha256"
#: Numba's cache files: an index per function (``.nbi``) and one object file per compiled signature (``.nbc``).
_CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_digest(paths) -> str:
    """The SHA-256 of the files ``paths``, in the order given (each file's name and bytes).

    Parameters
    ----------
    paths : sequence of path-like

    Returns
    -------
    str
        Hexadecimal digest.
    """
    h = hashlib.sha256()
    for p in paths:
        p = Path(p)
        data = p.read_bytes()
        h.update(p.name.encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def _is_module_cache(name: str, modules) -> bool:
    """Whether ``name`` is a Numba cache file of a function of one of ``modules`` (``<module>.<qualname>-<line>.
    <python tag>.nbi`` or ``... .<n>.nbc``)."""
    return name.endswith(_CACHE_SUFFIXES) and any(name.startswith(m + ".") for m in modules)


def drop_stale(cache_dir, digest: str, modules=KERNEL_MODULES) -> list[Path]:
    """Remove the cache files of ``modules`` in ``cache_dir`` unless its stamp holds ``digest``; then stamp it.

    Parameters
    ----------
    cache_dir : path-like
        Numba's cache directory of the modules (it may not exist yet: nothing to drop).
    digest : str
        The current sources' digest (:func:`sources_digest`).
    modules : sequence of str, optional
        Module names whose cache files go (default :data:`KERNEL_MODULES`).

    Returns
    -------
    list of Path
        The files removed (empty where the stamp was current).

    Raises
    ------
    OSError
        Where the directory cannot be listed or the stamp not written (a file that another process removed
        meanwhile is not an error).
    """
    cache_dir = Path(cache_dir)
    stamp = cache_dir / STAMP_NAME
    if not cache_dir.is_dir():
        return []
    try:
        if stamp.read_text().strip() == digest:
            return []
    except FileNotFoundError:
        pass  # no stamp: caches from before this check, or none; either way not known to be current
    removed = []
    for entry in os.scandir(cache_dir):
        if entry.is_file() and _is_module_cache(entry.name, modules):
            try:
                os.remove(entry.path)
            except FileNotFoundError:  # a concurrent check (another test worker) removed it first
                continue
            removed.append(Path(entry.path))
    # written whole or not at all: a concurrent reader sees the old stamp or the new one
    fd, tmp = tempfile.mkstemp(dir=cache_dir, prefix=STAMP_NAME + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(digest + "\n")
        os.replace(tmp, stamp)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return removed


def keep_current(dispatcher) -> list[Path]:
    """Drop the kernel modules' caches if their sources changed since the last check (:func:`drop_stale`).

    Parameters
    ----------
    dispatcher : numba Dispatcher
        A ``cache=True`` kernel of this package: its cache directory is every kernel module's (they are files of
        one directory, which Numba's locators map to one cache directory).

    Returns
    -------
    list of Path
        The files removed.

    Warns
    -----
    RuntimeWarning
        Where the cache directory cannot be located (a Numba whose cache layout differs) or not cleaned (no
        permission): kernels compiled from older sources may then be loaded.
    """
    here = Path(__file__).resolve().parent
    try:
        cache_dir = dispatcher._cache._cache_path
    except AttributeError:
        warnings.warn("vsmlab cannot locate Numba's cache of its kernels (another Numba cache layout); after an "
                      "update of vsmlab's kernel sources, remove their cache files (*.nbi, *.nbc) by hand",
                      RuntimeWarning, stacklevel=2)
        return []
    digest = sources_digest([here / f"{m}.py" for m in KERNEL_MODULES])
    try:
        return drop_stale(cache_dir, digest)
    except OSError as e:
        warnings.warn(f"vsmlab could not check Numba's cache of its kernels in {cache_dir} ({e}); kernels compiled "
                      "from older sources may be loaded", RuntimeWarning, stacklevel=2)
        return []

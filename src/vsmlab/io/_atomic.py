"""Atomic file writes: a temporary file in the same folder, renamed over the target only on success.

:func:`atomic_group` makes several writes one: inside it every :func:`atomic_write` keeps its temporary file
until the block ends, then all are renamed (or, on an exception, all removed), so a command that writes a
figure and its data writes both or neither.  :func:`check_writable` checks an output path before the work.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile

from ..errors import OptionError

__all__ = ["atomic_write", "atomic_group", "check_writable"]

#: The pending renames ``[(temporary, path), ...]`` of the innermost :func:`atomic_group`, or None.
_GROUP = contextvars.ContextVar("vsmlab_atomic_group", default=None)


def _temporary_beside(path: str, what: str, failure) -> tuple:
    """A new empty temporary file in the folder of ``path``, after the checks every write of a file makes.

    Parameters
    ----------
    path : str
        The file to be written.
    what : str
        The start of every message (``"cannot write 'x.png'"``, ``"--output 'x.png'"``).
    failure : callable
        ``failure(folder, exc)``: the rest of the message when the temporary file cannot be created.

    Returns
    -------
    fd : int
        Its open file descriptor (the caller closes it).
    tmp : str
        Its path.

    Raises
    ------
    OptionError
        If the folder does not exist, ``path`` is a folder, or the folder takes no new file.
    """
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OptionError(f"{what}: folder {folder!r} does not exist")
    if os.path.isdir(path):
        raise OptionError(f"{what}: it is a folder; give a file name")
    try:
        return tempfile.mkstemp(prefix=".vsmlab-", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise OptionError(f"{what}: {failure(folder, exc)}") from None


def check_writable(path, option: str | None = None) -> str:
    """Check, before any work, that a file can be written at ``path``.

    The folder must exist, ``path`` must not be a folder, and a file can be created in the folder (tried with
    a temporary file, removed at once: this catches read-only file systems and missing permissions alike).

    Parameters
    ----------
    path : str or path-like
        The file to be written.
    option : str, optional
        The command-line option that named it (``"--output"``), for the message.

    Returns
    -------
    str
        ``path`` as a string.

    Raises
    ------
    OptionError
        Saying which of the three fails.

    Examples
    --------
    >>> import tempfile, os
    >>> from vsmlab.io import check_writable
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     check_writable(os.path.join(folder, "map.png")) == os.path.join(folder, "map.png")
    True
    """
    path = os.fspath(path)
    what = f"{option} {path!r}" if option else f"cannot write {path!r}"
    fd, tmp = _temporary_beside(path, what, lambda folder, exc: f"cannot write in folder {folder!r} ({exc.strerror})")
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return path


@contextlib.contextmanager
def atomic_group():
    """Write several files all or none: renames of the :func:`atomic_write` calls inside wait for the block.

    When the block ends without an exception every temporary file is renamed to its target, in the order
    written; on an exception every temporary file is removed and no target is touched.  Groups nest (the
    innermost collects).

    Yields
    ------
    None

    Raises
    ------
    OptionError
        If a rename fails at the end (the files not yet renamed are removed).

    Examples
    --------
    >>> import os, tempfile
    >>> from vsmlab.io import atomic_group, atomic_write
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     try:
    ...         with atomic_group():
    ...             with atomic_write(os.path.join(folder, "a.txt")) as fh:
    ...                 _ = fh.write("a")
    ...             raise RuntimeError("the second file failed")
    ...     except RuntimeError:
    ...         pass
    ...     os.listdir(folder)
    []
    """
    pending = []
    token = _GROUP.set(pending)
    try:
        yield
    except BaseException:
        _GROUP.reset(token)
        for tmp, _ in pending:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise
    _GROUP.reset(token)
    for i, (tmp, path) in enumerate(pending):
        try:
            os.replace(tmp, path)
        except OSError as exc:
            for rest, _ in pending[i:]:
                with contextlib.suppress(OSError):
                    os.unlink(rest)
            raise OptionError(f"cannot write {path!r}: {exc.strerror}") from None


@contextlib.contextmanager
def atomic_write(path, mode: str = "w"):
    r"""Open a temporary file next to ``path`` for writing; rename it to ``path`` only on success.

    A reader never sees a half-written file: the data goes to a hidden ``.vsmlab-*.tmp`` file in the same
    folder, which replaces ``path`` (``os.replace``) when the ``with`` block ends without an exception and is
    removed otherwise.  The new file gets the permissions ``open`` would give it (``0o666`` minus the umask).
    Inside an :func:`atomic_group` the rename waits for the group's end.

    Parameters
    ----------
    path : str or path-like
        The file to write.
    mode : str, optional
        Mode for :func:`os.fdopen`: ``"w"`` (text, default) or ``"wb"`` (binary).

    Yields
    ------
    file object
        The open temporary file.

    Raises
    ------
    OptionError
        If the folder of ``path`` does not exist, ``path`` is a folder, or the temporary file cannot be
        created or renamed (e.g. the folder is not writable).

    Examples
    --------
    >>> import os, tempfile
    >>> from vsmlab.io import atomic_write
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "out.txt")
    ...     with atomic_write(path) as fh:
    ...         _ = fh.write("done\n")
    ...     with open(path) as back:
    ...         print(back.read().strip(), os.listdir(folder))
    done ['out.txt']
    """
    path = os.fspath(path)
    fd, tmp = _temporary_beside(path, f"cannot write {path!r}", lambda folder, exc: exc.strerror)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the permissions open() would
        with os.fdopen(fd, mode) as fh:
            yield fh
        group = _GROUP.get()
        if group is not None:
            group.append((tmp, path))
            return
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise OptionError(f"cannot write {path!r}: {exc.strerror}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise

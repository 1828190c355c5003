"""Atomic file writes: a temporary file in the same folder, renamed over the target only on success."""

from __future__ import annotations

import contextlib
import os
import tempfile

from ..errors import OptionError

__all__ = ["atomic_write"]


@contextlib.contextmanager
def atomic_write(path, mode: str = "w"):
    r"""Open a temporary file next to ``path`` for writing; rename it to ``path`` only on success.

    A reader never sees a half-written file: the data goes to a hidden ``.vsmlab-*.tmp`` file in the same
    folder, which replaces ``path`` (``os.replace``) when the ``with`` block ends without an exception and is
    removed otherwise.  The new file gets the permissions ``open`` would give it (``0o666`` minus the umask).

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
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OptionError(f"cannot write {path!r}: folder {folder!r} does not exist")
    if os.path.isdir(path):
        raise OptionError(f"cannot write {path!r}: it is a folder; give a file name")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".vsmlab-", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise OptionError(f"cannot write {path!r}: {exc.strerror}") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the permissions open() would
        with os.fdopen(fd, mode) as fh:
            yield fh
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise OptionError(f"cannot write {path!r}: {exc.strerror}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise

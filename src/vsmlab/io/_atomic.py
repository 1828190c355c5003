"""Atomic file writes: a temporary file in the same folder, renamed over the target only on success."""

from __future__ import annotations

import contextlib
import os
import tempfile

from ..errors import OptionError

__all__ = ["atomic_write"]


@contextlib.contextmanager
def atomic_write(path, mode: str = "w"):
    """Open a temporary file next to ``path`` for writing; rename it to ``path`` only on success.

    Raises
    ------
    OptionError
        If the folder of ``path`` does not exist or is not writable.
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

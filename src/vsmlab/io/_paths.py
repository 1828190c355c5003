"""File names: the format a file's extension names."""

from __future__ import annotations

import os

from ..errors import OptionError

__all__ = ["check_extension"]


def check_extension(path, allowed, what: str) -> str:
    """The format named by a file's extension, if it is one of ``allowed``.

    Parameters
    ----------
    path : str or os.PathLike
    allowed : sequence of str
        Extensions without the dot, lower case, e.g. ``("png", "svg", "pdf")``.
    what : str
        What the file holds, for the message: ``"a figure"``, ``"map data"``.

    Returns
    -------
    str
        The extension, lower case, without the dot.

    Raises
    ------
    OptionError
        For any other extension (or none), listing the allowed ones.

    Examples
    --------
    >>> check_extension("map.PNG", ("png", "svg"), "a figure")
    'png'
    """
    name = os.path.basename(os.fspath(path)).lower()
    # the longest allowed extension that the name ends with (".csv.gz" before ".gz")
    match = [f for f in allowed if name.endswith("." + f) and len(name) > len(f) + 1]
    if match:
        return max(match, key=len)
    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if ext not in allowed:
        got = f"extension '.{ext}'" if ext else "no extension"
        raise OptionError(f"cannot write {what} to {os.fspath(path)!r}: {got}; allowed: "
                          + ", ".join("." + f for f in allowed))
    return ext
